"""Tests of the general LMI route (hinf_lmi.methods.lmi.general) on SLICOT's SB10FD example, Scherer et al.'s Example 7,
the seed paper's problem and singular plants (checked against the limit of regularised Riccati problems)."""

from __future__ import annotations

import json
from pathlib import Path

import control as ct
import numpy as np
import pytest
from slycot import sb10ad

import hinf_lmi
from hinf_lmi.certificate import certify_hurwitz
from hinf_lmi.errors import InputError, StabilizabilityError
from hinf_lmi.methods.lmi.general import (
    GeneralSolution,
    general_controller_step,
    general_gamma_step,
    lmi_general_synthesis,
)

DATA = json.loads((Path(__file__).resolve().parents[1] / "data" / "general_plants.json").read_text())
#: Required agreement of γ_opt with the published optimum (the acceptance bound).
GAMMA_RTOL = 1e-4
#: Slack allowed between the achieved norm and γ_b (as in hinf_lmi's verification).
GAMMA_VERIFY_RTOL = 1e-6
#: Regularisation of the singular plants' Riccati reference: γ(ε) decreases to the infimum as ε → 0; at 1e-5 it is
#: within 1e-5 of its limit on the plants below (γ(1e-4) − γ(1e-5) ≤ 4e-5).
EPS_REG = 1e-5
#: The seed paper's optimal γ.
GAMMA_PAPER = 4.9748323


def _plant(d):
    return ct.ss(*(np.array(d[k], dtype=float) for k in "ABCD"))


def _verify(P, nmeas, ncon, sol: GeneralSolution) -> float:
    cl = hinf_lmi.closed_loop(P, ct.ss(*sol.K), nmeas, ncon)
    assert certify_hurwitz(cl.A).certified
    g = hinf_lmi.hinf_norm(cl)[0]
    assert g <= sol.gamma_b * (1 + GAMMA_VERIFY_RTOL)
    return g


@pytest.mark.slow
def test_sb10fd_example():
    d = DATA["sb10fd_example"]
    P = _plant(d)
    sol = lmi_general_synthesis(P, d["nmeas"], d["ncon"])
    assert abs(sol.gamma_opt - d["gamma_opt_sb10ad"]) <= GAMMA_RTOL * d["gamma_opt_sb10ad"]
    assert sol.attained
    assert sol.gamma_b == pytest.approx(1.01 * sol.gamma_opt)
    _verify(P, d["nmeas"], d["ncon"], sol)


@pytest.mark.slow
def test_sb10fd_example_with_d22():
    """D22 ≠ 0 does not change γ_opt (loop shift); the controller is verified on the plant with D22."""
    d = DATA["sb10fd_example"]
    P = _plant(d)
    D = np.array(P.D)
    D[-d["nmeas"]:, -d["ncon"]:] = [[0.3, -0.1], [0.2, 0.4]]
    P22 = ct.ss(P.A, P.B, P.C, D)
    sol = lmi_general_synthesis(P22, d["nmeas"], d["ncon"])
    assert abs(sol.gamma_opt - d["gamma_opt_sb10ad"]) <= GAMMA_RTOL * d["gamma_opt_sb10ad"]
    _verify(P22, d["nmeas"], d["ncon"], sol)


@pytest.mark.slow
def test_scherer_example_7():
    d = DATA["scherer_ex7"]
    P = _plant(d)
    sol = lmi_general_synthesis(P, d["nmeas"], d["ncon"])
    assert abs(sol.gamma_opt - d["gamma_opt"]) <= GAMMA_RTOL * d["gamma_opt"]
    _verify(P, d["nmeas"], d["ncon"], sol)


def test_paper_problem(paper_problem):
    gp = hinf_lmi.generalized_plant(*paper_problem)
    sol = lmi_general_synthesis(gp.P, gp.nmeas, gp.ncon)
    assert abs(sol.gamma_opt - GAMMA_PAPER) <= GAMMA_RTOL * GAMMA_PAPER
    _verify(gp.P, gp.nmeas, gp.ncon, sol)


def _singular(kind: str, seed: int):
    """Random 4-state plant without measurement noise (D21 = 0), without control penalty (D12 = 0), or both."""
    rng = np.random.default_rng(seed)
    n = 4
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() - 0.5) * np.eye(n)          # abscissa +0.5: unstable
    B1, B2 = rng.standard_normal((n, 2)), rng.standard_normal((n, 1))
    C1, C2 = rng.standard_normal((2, n)), rng.standard_normal((1, n))
    D11 = 0.1 * rng.standard_normal((2, 2)) if seed % 2 else np.zeros((2, 2))
    D12 = np.zeros((2, 1)) if kind in ("noD12", "both") else np.array([[0.0], [1.0]])
    D21 = np.zeros((1, 2)) if kind in ("noD21", "both") else np.array([[0.0, 1.0]])
    return A, B1, B2, C1, C2, D11, D12, D21


def _regularised_gamma(A, B1, B2, C1, C2, D11, D12, D21, eps: float) -> float:
    """SB10AD's γ_opt after adding measurement noise ε·v (y) and a control penalty ε·u (z)."""
    n, nw, nz, ny, nu = A.shape[0], B1.shape[1], C1.shape[0], C2.shape[0], B2.shape[1]
    B = np.hstack([B1, np.zeros((n, ny)), B2])
    C = np.vstack([C1, np.zeros((nu, n)), C2])
    D = np.block([[D11, np.zeros((nz, ny)), D12],
                  [np.zeros((nu, nw + ny)), eps * np.eye(nu)],
                  [D21, eps * np.eye(ny), np.zeros((ny, nu))]])
    return float(sb10ad(n, B.shape[1], C.shape[0], nu, ny, 1e4, A, B, C, D, job=1, gtol=1e-10)[0])


@pytest.mark.parametrize("kind, seed", [("noD21", 1), ("noD21", 2), ("noD12", 1), ("noD12", 2), ("both", 1),
                                        ("both", 2)])
@pytest.mark.slow
def test_singular_plants_against_regularised_riccati(kind, seed):
    blocks = _singular(kind, seed)
    A, B1, B2, C1, C2, D11, D12, D21 = blocks
    P = ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, np.zeros((1, 1))]]))
    sol = lmi_general_synthesis(P, 1, 1)
    g_reg = _regularised_gamma(*blocks, EPS_REG)
    assert abs(sol.gamma_opt - g_reg) <= GAMMA_RTOL * g_reg, (sol.gamma_opt, g_reg)
    _verify(P, 1, 1, sol)


def test_input_errors():
    d = DATA["scherer_ex7"]
    P = _plant(d)
    with pytest.raises(InputError, match="StateSpace"):
        lmi_general_synthesis("P", 1, 1)
    with pytest.raises(InputError, match="backoff"):
        lmi_general_synthesis(P, 1, 1, backoff=1.0)
    with pytest.raises(InputError, match="tol"):
        lmi_general_synthesis(P, 1, 1, tol=0.1)
    with pytest.raises(InputError, match="ncon"):
        lmi_general_synthesis(P, 1, 3)
    with pytest.raises(InputError, match="static"):
        lmi_general_synthesis(ct.ss([], [], [], np.ones((3, 2))), 1, 1)
    # an unstable mode that u cannot move
    A = np.diag([1.0, -1.0])
    Pn = ct.ss(A, [[0.0, 0.0], [1.0, 1.0]], [[1.0, 0.0], [1.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(StabilizabilityError, match="stabilizable"):
        lmi_general_synthesis(Pn, 1, 1)


def _never_close(g: float, bases: tuple = ()) -> float:
    """A lower bound that never proves the fast path's γ near the optimum."""
    return 0.5 * g


def _raises(g: float, bases: tuple = ()) -> float:
    raise InputError("no bound here")


@pytest.mark.slow
@pytest.mark.parametrize("bound", [_never_close, _raises])
def test_rejected_fast_path_runs_the_full_search(bound):
    """When the lower bound does not prove the fast γ near the optimum (or fails), γ_opt, the basis and the solves
    are those of the search without a bound."""
    d = DATA["sb10fd_example"]
    P = _plant(d)
    plain, pdiag, _ = general_gamma_step(P, d["nmeas"], d["ncon"])
    state, diag, _ = general_gamma_step(P, d["nmeas"], d["ncon"], gamma_lower=bound)
    assert not any(t["accepted"] for t in diag["gamma_fast_path"])
    assert "gamma_fast_path" not in pdiag
    assert state.gamma_opt == plain.gamma_opt
    assert diag["basis"] == pdiag["basis"]
    assert len(diag["gamma_stages"]) == len(pdiag["gamma_stages"])
    assert state.attained == plain.attained
    if bound is _raises:
        assert all("gamma_lower_error" in t for t in diag["gamma_fast_path"] if not t["bound_active"])
    else:       # a gap above FAST_RETRY_GAP: no second basis of the γ minimisation after the Riccati candidate
        solves = [t for t in diag["gamma_fast_path"] if t["basis"] != "riccati"]
        assert len(solves) == 1 or solves[0]["bound_active"]



def test_fast_path_controller_with_d22():
    """γ step with a lower bound (fast path), then the controller with K̂ eliminated on the plant with D22 ≠ 0:
    certified stable with the achieved norm within γ_b (the loop shift is undone by the caller of the step)."""
    from hinf_lmi.lower_bound import gamma_lower_bound

    d = DATA["sb10fd_example"]
    P = _plant(d)
    D = np.array(P.D)
    D[-d["nmeas"]:, -d["ncon"]:] = [[0.3, -0.1], [0.2, 0.4]]
    P22 = ct.ss(P.A, P.B, P.C, D)
    state, diag, _ = general_gamma_step(P22, d["nmeas"], d["ncon"],
                                        gamma_lower=lambda g, bases: gamma_lower_bound(P, d["nmeas"], d["ncon"], g,
                                                                                extra_bases=bases)
                                        .gamma_lower)
    assert diag["gamma_fast_path"][-1]["accepted"]
    assert abs(state.gamma_opt - d["gamma_opt_sb10ad"]) <= GAMMA_RTOL * d["gamma_opt_sb10ad"]
    gb = 1.01 * state.gamma_opt
    K, cdiag, _ = general_controller_step(state, gb)
    assert cdiag["controller_form"].endswith("K̂ eliminated") and not cdiag["gamma_b_raised"]
    sol = GeneralSolution(K=K, gamma_opt=state.gamma_opt, gamma_b=cdiag["gamma_b"], attained=state.attained)
    _verify(P22, d["nmeas"], d["ncon"], sol)


@pytest.mark.slow
def test_no_fast_path_on_a_singular_plant():
    """A singular plant (D21 = 0) goes straight to the search, whatever the bound offered."""
    A, B1, B2, C1, C2, D11, D12, D21 = _singular("noD21", 1)
    P = ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, np.zeros((1, 1))]]))
    calls = []

    def bound(g: float, bases: tuple = ()) -> float:
        calls.append(g)
        return g

    plain, _, _ = general_gamma_step(P, 1, 1)
    state, diag, _ = general_gamma_step(P, 1, 1, gamma_lower=bound)
    assert "gamma_fast_path" not in diag and not calls
    assert state.gamma_opt == plain.gamma_opt


class _ScriptedProblem:
    """A stand-in for a cvxpy problem whose solves end with the given statuses, recording the options of each."""

    def __init__(self, statuses):
        self.statuses, self.calls, self.status = list(statuses), [], None

    def solve(self, **opts):
        self.calls.append(opts)
        self.status = self.statuses.pop(0)


@pytest.mark.parametrize(("statuses", "search", "expected"), [
    (["user_limit", "user_limit", "user_limit"], False, 3),
    (["user_limit", "optimal"], True, 2),          # straight to the looser tolerance
    (["infeasible"], True, 1),                     # a certificate ends the attempts
    (["infeasible", "optimal", "optimal"], False, 2),
    (["numerical_error", "optimal"], True, 2),     # the equilibration remedy is kept for numerical failures
])
def test_solve_attempts(statuses, search, expected):
    from hinf_lmi.methods.lmi import general

    prob = _ScriptedProblem(statuses)
    status = general._solve(prob, 1e-9, search=search)
    assert len(prob.calls) == expected and status == statuses[expected - 1]
    if search and statuses[0] == "user_limit":
        assert prob.calls[1]["tol_feas"] == 1e-7 and prob.calls[1]["equilibrate_enable"] is False
    if statuses[0] == "numerical_error":
        assert prob.calls[1]["tol_feas"] == 1e-9 and prob.calls[1]["equilibrate_enable"] is False
