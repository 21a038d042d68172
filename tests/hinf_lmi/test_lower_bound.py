"""Tests of the lower bound on γ_opt (hinf_lmi.lower_bound) on the seed paper's problem and the reference set."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

import hinf_lmi
from hinf_lmi.errors import InputError
from hinf_lmi.lower_bound import LowerBound, frequency_bound, gamma_lower_bound, riccati_conditions

#: Required relative gap (γ_opt − γ_lower)/γ_opt on every reference problem (the acceptance bound).
GAP_REQUIRED = 1e-4
#: Gap on the seed paper's problem (the aim; measured 1e-7).
GAP_PAPER = 1e-6
#: The seed paper's optimal γ (SLICOT SB10AD and the LMI route agree to 1e-9).
GAMMA_PAPER = 4.9748323


def _tf(d):
    return None if d is None else ct.tf(d["num"], d["den"])


def test_paper_problem(paper_problem):
    G, W1, W2, W3 = paper_problem
    gp = hinf_lmi.generalized_plant(G, W1, W2, W3)
    d = hinf_lmi.mixsyn(G, W1, W2, W3, method="lmi")
    lb = gamma_lower_bound(gp.P, gp.nmeas, gp.ncon, d.gamma_opt)
    assert isinstance(lb, LowerBound)
    assert lb.gamma_lower <= d.gamma
    assert lb.gamma_lower <= GAMMA_PAPER * (1 + 1e-7)
    assert (d.gamma_opt - lb.gamma_lower) / d.gamma_opt <= GAP_PAPER
    assert riccati_conditions(gp.P, gp.nmeas, gp.ncon, 1.001 * d.gamma_opt)["verdict"] == "pass"
    assert riccati_conditions(gp.P, gp.nmeas, gp.ncon, 0.999 * d.gamma_opt)["verdict"] == "fail"


def test_reference_problems(reference_problems):
    gaps = {}
    for p in reference_problems:
        G, W1, W2, W3 = (_tf(p.get(k)) for k in ("G", "W1", "W2", "W3"))
        gp = hinf_lmi.generalized_plant(G, W1, W2, W3)
        d = hinf_lmi.mixsyn(G, W1, W2, W3, method="lmi")
        lb = gamma_lower_bound(gp.P, gp.nmeas, gp.ncon, d.gamma_opt)
        achieved = [d.gamma] if d.ok else []
        if p.get("gamma_slycot_achieved") is not None:
            achieved.append(p["gamma_slycot_achieved"])
        assert achieved, p["name"]
        assert lb.gamma_lower <= min(achieved), p["name"]
        assert lb.details["frequency_bound"] <= min(achieved), p["name"]
        gaps[p["name"]] = (d.gamma_opt - lb.gamma_lower) / d.gamma_opt
    worst = max(gaps, key=gaps.get)
    assert gaps[worst] <= GAP_REQUIRED, (worst, gaps[worst])


def test_hint_above_the_optimum(paper_problem):
    gp = hinf_lmi.generalized_plant(*paper_problem)
    lb = gamma_lower_bound(gp.P, gp.nmeas, gp.ncon, 1.05 * GAMMA_PAPER)
    assert lb.details["hint_passes"]
    assert lb.gamma_lower <= GAMMA_PAPER * (1 + 1e-7)


def _singular_plant():
    """A plant with D12 = 0 (no control penalty at high frequency): z = [x1; ...], y = x1 + w2."""
    A = np.array([[0.0, 1.0], [-2.0, -1.0]])
    B1 = np.array([[0.0, 0.0], [1.0, 0.0]])
    B2 = np.array([[0.0], [1.0]])
    C1 = np.array([[1.0, 0.0], [0.0, 0.0]])
    C2 = np.array([[1.0, 0.0]])
    D11 = np.zeros((2, 2))
    D12 = np.zeros((2, 1))
    D21 = np.array([[0.0, 1.0]])
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, np.zeros((1, 1))]]))


def test_singular_problem_gets_the_frequency_wise_bound():
    """Rank-deficient D12: the Riccati conditions are not necessary, so the bound is the frequency-wise one."""
    P = _singular_plant()
    lb = gamma_lower_bound(P, 1, 1, 1.0)
    fb, _w = frequency_bound(P, 1, 1)
    assert np.isfinite(fb) and fb >= 0.0
    assert lb.method in ("frequency-wise", "feedthrough") and lb.gamma_lower == pytest.approx(max(fb, 0.0))
    assert "singular" in lb.details["reason"] or lb.method == "frequency-wise"


def test_frequency_bound_with_a_pole_at_the_origin():
    """A plant with an integrator: ω = 0 is skipped (P(0) is infinite), the bound stays finite."""
    P = _singular_plant()
    A = np.array(P.A)
    A[1, 0] = 0.0                       # eigenvalues 0 and −1
    fb, w = frequency_bound(ct.ss(A, P.B, P.C, P.D), 1, 1)
    assert np.isfinite(fb) and w > 0


def test_input_errors(paper_problem):
    gp = hinf_lmi.generalized_plant(*paper_problem)
    with pytest.raises(InputError, match="gamma_opt"):
        gamma_lower_bound(gp.P, gp.nmeas, gp.ncon, -1.0)
    with pytest.raises(InputError, match="StateSpace"):
        gamma_lower_bound("P", 1, 1, 1.0)
    with pytest.raises(InputError, match="ncon"):
        gamma_lower_bound(gp.P, gp.nmeas, 5, 1.0)
