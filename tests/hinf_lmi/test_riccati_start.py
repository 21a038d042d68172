"""The general LMI route's Riccati starting point (:mod:`hinf_lmi.methods.lmi.riccati_start`): candidates (R, S, γ)
from the Riccati equations of a regularised plant, certified on the plant's own projected inequalities.

Regular COMPleib plants (tests/data/compleib_regular.json) against SLICOT SB10AD's optimum, computed here (checked
by the Riccati route where the LMI route is compared with it); a deliberately wrong candidate must be rejected by
the certification; the regularised plant is a super-problem of the plant (its projected inequalities compress to
the plant's)."""

from __future__ import annotations

import json
from pathlib import Path

import control as ct
import numpy as np
import pytest
from slycot import sb10ad

import hinf_lmi
from hinf_lmi import hinfsyn
from hinf_lmi.certificate import certify_hurwitz
from hinf_lmi.methods.lmi import general
from hinf_lmi.methods.lmi.riccati_start import RiccatiCandidate, regularised_blocks, riccati_candidates

DATA = json.loads((Path(__file__).resolve().parents[1] / "data" / "compleib_regular.json").read_text())
#: Agreement of the certified γ_opt with SB10AD's (bisection to 1e-10 relative; the Riccati candidate is taken
#: at γ_ε (1 + 1e-7 … 1e-5) with ε ≤ 1e-3 on the state only, and certified within about 1e-6 of it).
GAMMA_SB10AD_RTOL = 1e-5
#: Slack allowed between the achieved norm and γ_b (as in hinf_lmi's verification).
GAMMA_VERIFY_RTOL = 1e-6
#: HE5's bound in the X∞/Y∞-balanced basis from SB10AD's γ: the conditions fail at the grid's third step, 1e-6.
BALANCED_GAP = 1e-6 * (1 + 1e-9)
#: Relative distance below SB10AD's optimum of the wrong candidate's γ.
WRONG_FACTOR = 0.98


def _plant(d):
    return ct.ss(*(np.array(d[k], dtype=float) for k in "ABCD"))


def _sb10ad_gamma(P, nmeas, ncon) -> float:
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    return float(sb10ad(A.shape[0], B.shape[1], C.shape[0], ncon, nmeas, 1e4, A, B, C, D, job=1,
                        gtol=1e-12)[0])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["AC8", "EB4"])
def test_regular_compleib_plant_is_ok_at_the_riccati_optimum(name):
    d_ = DATA[name]
    P = _plant(d_)
    ny, nu = d_["nmeas"], d_["ncon"]
    # SB10AD's γ as the Riccati route checks it (with some BLAS SB10AD returns 1.1252 on EB4, whose optimum is
    # 1.79729; the Riccati route refutes it and searches upward)
    ref = hinfsyn(P, ny, nu, method="riccati")
    assert ref.status == "ok"
    g_ref = ref.gamma_opt
    d = hinfsyn(P, ny, nu, method="lmi")
    assert d.status == "ok", d.diagnostics.get("verification")
    assert abs(d.gamma_opt - g_ref) <= GAMMA_SB10AD_RTOL * g_ref, (d.gamma_opt, g_ref)
    # the certified Riccati candidate, or its blend with a solve's strict solution ("riccati+riccati"), which
    # rounding can make slightly lower
    assert d.diagnostics["basis"].startswith("riccati")
    assert d.gamma_lower <= d.gamma_opt and d.gamma_gap <= hinf_lmi.tolerances.GAMMA_GAP_MAX
    cl = hinf_lmi.closed_loop(P, d.K, ny, nu)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert hinf_lmi.hinf_norm(cl)[0] <= d.gamma_b * (1 + GAMMA_VERIFY_RTOL)


@pytest.mark.slow
def test_riccati_stage_ends_the_gamma_search_when_the_bound_proves_it():
    """On EB4 the certified Riccati candidate is within the fast path's acceptance of the lower bound: no γ
    minimisation is solved."""
    d_ = DATA["EB4"]
    d = hinfsyn(_plant(d_), d_["nmeas"], d_["ncon"], method="lmi")
    fast = d.diagnostics["gamma_fast_path"]
    assert [f["basis"] for f in fast] == ["riccati"] and fast[0]["accepted"]
    assert fast[0]["gap"] <= general.FAST_ACCEPT_RTOL
    assert [st["status"] for st in d.diagnostics["gamma_stages"]] == ["riccati"]


@pytest.mark.slow
def test_wrong_candidate_is_not_certified(monkeypatch):
    """A candidate at a γ below the optimum (R, S of a feasible level, relabelled) fails the certification: the
    route's γ_opt stays above SB10AD's optimum and comes from the γ minimisation."""
    d_ = DATA["AC8"]
    P = _plant(d_)
    g_ref = _sb10ad_gamma(P, d_["nmeas"], d_["ncon"])
    real = riccati_candidates

    def wrong(*blocks, regular):
        return [RiccatiCandidate(epsilon=c.epsilon, gamma_riccati=WRONG_FACTOR * g_ref, gamma=WRONG_FACTOR * g_ref,
                                 R=c.R, S=c.S) for c in real(*blocks, regular=regular)]

    monkeypatch.setattr(general, "riccati_candidates", wrong)
    sol = general.lmi_general_synthesis(P, d_["nmeas"], d_["ncon"])
    assert sol.gamma_opt >= g_ref * (1 - GAMMA_SB10AD_RTOL)
    stages = sol.diagnostics["gamma_stages"]
    assert all(st["status"] != "riccati" for st in stages)
    assert sol.diagnostics["basis"] != "riccati"


def test_regularised_plant_is_a_super_problem():
    """P's projected inequalities are compressions of P_ε's: a candidate of P_ε certified on P_ε's own inequalities
    holds P's at the same γ (checked on the singular plant whose D12 and D21 are zero)."""
    rng = np.random.default_rng(3)
    n = 4
    A = rng.standard_normal((n, n)) - 2 * np.eye(n)
    B1, B2 = rng.standard_normal((n, 2)), rng.standard_normal((n, 1))
    C1, C2 = rng.standard_normal((2, n)), rng.standard_normal((1, n))
    D11, D12, D21 = np.zeros((2, 2)), np.zeros((2, 1)), np.zeros((1, 2))
    cands = riccati_candidates(A, B1, B2, C1, C2, D11, D12, D21, regular=False)
    assert cands
    c = cands[0]
    blocks = regularised_blocks(A, B1, B2, C1, C2, D11, D12, D21, c.epsilon, c.epsilon, c.epsilon)
    Ne = general._Scaled(*blocks, w0=1.0, su=np.ones(1), sy=np.ones(1))
    N = general._Scaled(A, B1, B2, C1, C2, D11, D12, D21, w0=1.0, su=np.ones(1), sy=np.ones(1))
    g = c.gamma * (1 + 1e-3)
    assert general._holds(Ne, *general._kernels(Ne), c.R, c.S, g)
    assert general._holds(N, *general._kernels(N), c.R, c.S, g)
    # and below the regularised threshold P_ε's inequalities fail at these R, S
    assert not general._holds(Ne, *general._kernels(Ne), c.R, c.S, c.gamma_riccati * WRONG_FACTOR)


def test_no_candidate_on_a_plant_the_riccati_conditions_never_hold():
    """An unstabilizable mode (x2' = x2, not reached by u): the Riccati conditions hold at no γ tried."""
    A = np.diag([-1.0, 1.0])
    B1, B2 = np.array([[1.0], [1.0]]), np.array([[1.0], [0.0]])
    C1, C2 = np.array([[1.0, 1.0], [0.0, 0.0]]), np.array([[1.0, 1.0]])
    D11, D12, D21 = np.zeros((2, 1)), np.array([[0.0], [1.0]]), np.array([[1.0]])
    assert riccati_candidates(A, B1, B2, C1, C2, D11, D12, D21, regular=True) == []


def _zero_feedthrough_plant(seed: int = 3):
    rng = np.random.default_rng(seed)
    n = 4
    A = rng.standard_normal((n, n)) - 2 * np.eye(n)
    B1, B2 = rng.standard_normal((n, 2)), rng.standard_normal((n, 1))
    C1, C2 = rng.standard_normal((2, n)), rng.standard_normal((1, n))
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.zeros((3, 3)))


def test_singular_plant_gets_the_regularised_central_controller_at_backoff():
    """D12 = 0 and D21 = 0: the central controller of a regularised plant P_ε at γ_b = backoff·γ_opt holds P's
    norm below γ_b (checked here independently); only ε whose Riccati threshold lies below γ_b were tried."""
    P = _zero_feedthrough_plant(4)
    sol = general.lmi_general_synthesis(P, 1, 1)
    assert sol.diagnostics["controller_form"].startswith("central controller of the regularised plant")
    assert not sol.diagnostics["gamma_b_raised"] and sol.gamma_b == pytest.approx(1.01 * sol.gamma_opt)
    for entry in sol.diagnostics["controller_search"]:
        if entry.get("form", "").startswith("central"):
            assert entry["gamma_epsilon"] * (1 + general.CENTRAL_MARGIN) < entry["gamma"]
    cl = hinf_lmi.closed_loop(P, ct.ss(*sol.K), 1, 1)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert hinf_lmi.hinf_norm(cl)[0] <= sol.gamma_b * (1 + GAMMA_VERIFY_RTOL)


def _scaled(name: str):
    """The plant ``name`` of the data file, its nmeas, ncon and the general route's scaled blocks."""
    d_ = DATA[name]
    P = _plant(d_)
    ny, nu = d_["nmeas"], d_["ncon"]
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    nw, nz = B.shape[1] - nu, C.shape[0] - ny
    N = general._scale(A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw])
    return P, ny, nu, N


def test_blend_of_a_solve_and_riccati_candidates_is_certified_and_sound():
    """The convex combinations of a γ minimisation's certified (R, S) with the Riccati candidates certify a γ
    below the solve's (AC8: the solve stops 1.2e-4 above the optimum) that their R, S hold; combinations with a
    candidate relabelled below the optimum never certify a γ below it."""
    P, ny, nu, N = _scaled("AC8")
    g_ref = _sb10ad_gamma(P, ny, nu)
    st = general._gamma_stage(N, 1e-9, general.RHOS[0], "scaled")
    assert np.isfinite(st["g_cert"]) and st["g_cert"] > g_ref * (1 + GAMMA_SB10AD_RTOL)
    cands = riccati_candidates(N.A, N.B1, N.B2, N.C1, N.C2, N.D11, N.D12, N.D21, regular=True)
    blend = general._blended_stage(st, cands)
    assert blend is not None and blend["g_cert"] < st["g_cert"]
    assert abs(blend["g_cert"] - g_ref) <= GAMMA_SB10AD_RTOL * g_ref
    Nb = blend["N"]
    assert general._holds(Nb, *general._kernels(Nb), blend["Rc"], blend["Sc"], blend["g_cert"] * (1 + 1e-9))
    wrong = [RiccatiCandidate(epsilon=c.epsilon, gamma_riccati=WRONG_FACTOR * g_ref, gamma=WRONG_FACTOR * g_ref,
                              R=c.R, S=c.S) for c in cands]
    bad = general._blended_stage(st, wrong)
    assert bad is None or bad["g_cert"] >= g_ref * (1 - GAMMA_SB10AD_RTOL)


def test_central_controller_failing_after_the_loop_shift_falls_back_to_the_lmi_controller():
    """With D22 ≠ 0 the caller's loop shift moves the central controller's poles (its D_K is large): the pipeline
    then asks for the LMI controllers (variant "lmi"), and the design is verified on the plant with D22."""
    P0 = _zero_feedthrough_plant(4)
    D = np.array(P0.D)
    D[2, 2] = 0.7
    P = ct.ss(P0.A, P0.B, P0.C, D)
    d = hinfsyn(P, 1, 1, method="lmi")
    assert d.status == "ok"
    assert not d.diagnostics["controller_form"].startswith("central")
    assert d.diagnostics["central_attempt"]["status"] == "fast_poles"
    cl = hinf_lmi.closed_loop(P, d.K, 1, 1)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert hinf_lmi.hinf_norm(cl)[0] <= d.gamma_b * (1 + GAMMA_VERIFY_RTOL)


@pytest.mark.slow
def test_lower_bound_in_a_basis_balanced_on_a_riccati_candidate(monkeypatch):
    """HE5: in the LQR basis the Riccati conditions' coupling test stays undecided far below the optimum; in the
    basis balanced on a Riccati candidate (``extra_bases``), and in the one the lower bound balances on X∞ and Y∞
    itself, the bound comes within 1e-4 (1e-6) of SB10AD's optimum, and stays below it (a state similarity leaves
    γ_opt unchanged)."""
    import hinf_lmi.lower_bound as lower_bound
    from hinf_lmi.lower_bound import gamma_lower_bound

    P, ny, nu, N = _scaled("HE5")
    g_ref = _sb10ad_gamma(P, ny, nu)
    balanced = gamma_lower_bound(P, ny, nu, g_ref)
    assert balanced.details["basis"] == "X∞/Y∞-balanced"
    assert g_ref * (1 - BALANCED_GAP) <= balanced.gamma_lower <= g_ref
    monkeypatch.setattr(lower_bound, "_riccati_balanced_basis", lambda raw, g0: None)
    # the interpolation bound with its sampled points proves it too (3e-7 below); without it, the LQR basis alone
    # leaves the gap
    assert gamma_lower_bound(P, ny, nu, g_ref).gamma_lower >= g_ref * (1 - hinf_lmi.tolerances.GAMMA_GAP_MAX)
    monkeypatch.setattr(lower_bound, "_with_interpolation", lambda best, *args, **kwargs: best)
    plain = gamma_lower_bound(P, ny, nu, g_ref).gamma_lower
    assert plain < g_ref * (1 - hinf_lmi.tolerances.GAMMA_GAP_MAX)
    cands = riccati_candidates(N.A, N.B1, N.B2, N.C1, N.C2, N.D11, N.D12, N.D21, regular=True)
    T = general._balancing(cands[0].R, cands[0].S)
    better = gamma_lower_bound(P, ny, nu, g_ref, extra_bases=(T,)).gamma_lower
    assert g_ref * (1 - hinf_lmi.tolerances.GAMMA_GAP_MAX) <= better <= g_ref
    # the design's own bound (from its γ_opt, all bounds on) comes within the acceptance gap of SB10AD's optimum,
    # and so does its γ_opt: what the γ minimisation certifies (7e-5 above SB10AD's with one BLAS, where Clarabel
    # solves the plant's scaled basis) or, where the searched solves stop short (3e-3 above with another BLAS, where
    # Clarabel stops with a numerical error), the norm of a verified central controller of P_ε
    monkeypatch.undo()
    d = hinfsyn(P, ny, nu, method="lmi")
    assert g_ref * (1 - hinf_lmi.tolerances.GAMMA_GAP_MAX) <= d.gamma_lower <= g_ref
    assert g_ref * (1 - GAMMA_SB10AD_RTOL) <= d.gamma_opt <= g_ref * (1 + hinf_lmi.tolerances.GAMMA_GAP_MAX)
    assert d.status == "ok", d.diagnostics.get("verification")


@pytest.mark.slow
def test_regular_plant_searched_solves_bounded_by_a_verified_controller(monkeypatch):
    """HE5 with the fast path off (the searched solves run, as where the fast path is not proved near the optimum):
    the verified central controllers of P_ε bound γ_opt within 1e-5 of SB10AD's optimum whatever the searched solves
    certify (3e-3 above it where Clarabel stops with numerical errors in the plant's scaled and dgebal bases), the
    bound's controller is checked outside the route (Lyapunov certificate, SLICOT AB13DD), and the design is "ok"."""
    monkeypatch.setattr(general, "_fast_stage", lambda *args, **kwargs: (None, None))
    P, ny, nu, _N = _scaled("HE5")
    g_ref = _sb10ad_gamma(P, ny, nu)
    state, diag, _ = general.general_gamma_step(P, ny, nu)
    assert diag["gamma_opt_source"].startswith("verified central controller of P_ε")
    assert state.gamma_opt < diag["gamma_certified"] * (1 - hinf_lmi.tolerances.GAMMA_UPPER_MIN_RTOL)
    assert g_ref * (1 - GAMMA_SB10AD_RTOL) <= state.gamma_opt <= g_ref * (1 + GAMMA_SB10AD_RTOL)
    cl = hinf_lmi.closed_loop(P, state.upper_controller, ny, nu)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert float(ct.linfnorm(cl)[0]) <= state.gamma_opt * (1 + GAMMA_VERIFY_RTOL)
    d = hinfsyn(P, ny, nu, method="lmi")
    assert d.status == "ok", d.diagnostics.get("verification")
    assert d.gamma_opt == pytest.approx(state.gamma_opt, rel=GAMMA_VERIFY_RTOL)
    assert d.gamma_gap <= hinf_lmi.tolerances.GAMMA_GAP_MAX
