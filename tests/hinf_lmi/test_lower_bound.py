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
    # below the optimum the conditions never pass; in the plant's own basis the Hamiltonian's eigenvalues near the
    # axis can leave them undecided (whether a rounded eigenvalue falls inside the axis tolerance depends on the
    # BLAS); in the LQR basis the failure is decided (measured: λ_min(X1ᵀX2) = −6e-3 against an error bound of 2e-9)
    assert riccati_conditions(gp.P, gp.nmeas, gp.ncon, 0.999 * d.gamma_opt)["verdict"] != "pass"
    below = riccati_conditions(gp.P, gp.nmeas, gp.ncon, 0.999 * d.gamma_opt, preconditioned=True)
    assert below["verdict"] == "fail"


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


@pytest.mark.slow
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


@pytest.mark.slow
def test_singular_problem_gets_the_frequency_wise_bound():
    """Rank-deficient D12: the Riccati conditions are not necessary; the bound is the frequency-wise one or, where
    larger, the full-control condition's (D21 has full rank)."""
    P = _singular_plant()
    lb = gamma_lower_bound(P, 1, 1, 1.0)
    fb, _w = frequency_bound(P, 1, 1)
    assert np.isfinite(fb) and fb >= 0.0
    assert lb.method in ("frequency-wise", "feedthrough", "riccati-full-control")
    assert lb.gamma_lower >= max(fb, 0.0) * (1 - 1e-12)
    if lb.method == "frequency-wise":
        assert lb.gamma_lower == pytest.approx(max(fb, 0.0))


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


def test_quick_path_agrees_with_the_full_search(paper_problem, reference_problems):
    """The cheap first pass (a few Riccati tests, frequency points only as a confirmation needs) never claims more
    than the full search, which computes every frequency-wise bound and all EPSILONS: on the paper problem and the
    reference set its bound is within GAP_REQUIRED of the full one and below every achieved norm."""
    cases = [paper_problem] + [tuple(_tf(p.get(k)) for k in ("G", "W1", "W2", "W3")) for p in reference_problems[:8]]
    for G, W1, W2, W3 in cases:
        gp = hinf_lmi.generalized_plant(G, W1, W2, W3)
        d = hinf_lmi.mixsyn(G, W1, W2, W3, method="lmi")
        quick = gamma_lower_bound(gp.P, gp.nmeas, gp.ncon, d.gamma_opt, frequencies=(1.0,))
        full = gamma_lower_bound(gp.P, gp.nmeas, gp.ncon, d.gamma_opt, frequency=True)
        assert quick.gamma_lower <= d.gamma and full.gamma_lower <= d.gamma
        assert abs(quick.gamma_lower - full.gamma_lower) <= GAP_REQUIRED * d.gamma_opt


def test_confirmation_only_for_narrow_failures(paper_problem):
    """A failure decided with a wide margin over the first-order error bound is accepted as it is; one within
    CLEAR_FACTOR of it must persist at the CONFIRM points (monotonicity)."""
    from hinf_lmi import lower_bound as lbm

    gp = hinf_lmi.generalized_plant(*paper_problem)
    raw = lbm._split(gp.P, gp.nmeas, gp.ncon)
    data = lbm._normalise(*lbm._preconditioned(raw))
    r = lbm._conditions(*data, GAMMA_PAPER * (1 - 1e-7))
    assert r["verdict"] == "fail" and r["clear"]
    calls = []

    def below(x):
        calls.append(x)
        return False

    g, _r, tests, _h = lbm._riccati_bound(data, GAMMA_PAPER, below, {}, lbm.EPSILONS[:1])
    assert g == pytest.approx(GAMMA_PAPER * (1 - 1e-7)) and tests[0]["confirmed"] and not calls
    # the same verdict marked narrow: the confirmation points are now tested (and the one at 10 % below, where the
    # Riccati test is undecided, needs the frequency-wise bound, which this `below` refuses)
    cache = {g0: dict(v, clear=False) for g0, v in [(GAMMA_PAPER * (1 - 1e-7), r)]}
    g2, _r2, tests2, _h2 = lbm._riccati_bound(data, GAMMA_PAPER, below, cache, lbm.EPSILONS[:1])
    assert calls and not tests2[0]["confirmed"] and g2 == -np.inf


def test_frequency_points_stop_when_a_question_is_answered(paper_problem):
    from hinf_lmi import lower_bound as lbm

    gp = hinf_lmi.generalized_plant(*paper_problem)
    pts = lbm._FrequencyPoints(lbm._split(gp.P, gp.nmeas, gp.ncon), (3.0, 30.0))
    assert pts.exceeds(0.5 * GAMMA_PAPER)          # ω = 0 alone answers it
    assert pts._pending == [3.0, 30.0]
    value, _w = pts.evaluate_all()
    full, _ = frequency_bound(gp.P, gp.nmeas, gp.ncon)
    assert not pts._pending and 0.5 * GAMMA_PAPER < value <= full * (1 + 1e-12)


def _random_singular_plant(kind: str, seed: int) -> ct.StateSpace:
    """Random 4-state unstable plant without measurement noise (D21 = 0) or without control penalty (D12 = 0)."""
    rng = np.random.default_rng(seed)
    n = 4
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() - 0.5) * np.eye(n)
    B1, B2 = rng.standard_normal((n, 2)), rng.standard_normal((n, 1))
    C1, C2 = rng.standard_normal((2, n)), rng.standard_normal((1, n))
    D12 = np.zeros((2, 1)) if kind == "noD12" else np.array([[0.0], [1.0]])
    D21 = np.zeros((1, 2)) if kind == "noD21" else np.array([[0.0, 1.0]])
    D = np.block([[np.zeros((2, 2)), D12], [D21, np.zeros((1, 1))]])
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), D)


@pytest.mark.slow
@pytest.mark.parametrize("kind, side", [("noD21", "full-information"), ("noD12", "full-control")])
def test_singular_problem_one_sided_riccati_bound(kind, side):
    """D21 = 0 (or D12 = 0): the Riccati conditions as a whole are not necessary, but the full-information (or
    full-control) condition of the regular side is: its bound is below every achieved norm and above the
    frequency-wise bound.  Where the dual bound of the projected LMIs or the interpolation bound is larger it is
    used, and it too stays below the achieved norm."""
    for seed in (1, 2, 3):
        P = _random_singular_plant(kind, seed)
        d = hinf_lmi.hinfsyn(P, 1, 1, method="lmi")
        lb = gamma_lower_bound(P, 1, 1, d.gamma_opt)
        assert lb.gamma_lower <= d.gamma, (seed, lb.gamma_lower, d.gamma)
        if lb.method in (f"riccati-{side}", "lmi-dual"):
            assert lb.gamma_lower >= lb.details["frequency_bound"]
        if lb.method == "lmi-dual":
            assert lb.gamma_lower > lb.details["riccati_bound"]
        if lb.method == "interpolation":
            assert lb.gamma_lower >= max(lb.details["frequency_bound"], lb.details["riccati_bound"])
        assert lb.method in (f"riccati-{side}", "frequency-wise", "feedthrough", "lmi-dual", "interpolation")
    assert d.gamma_lower == pytest.approx(lb.gamma_lower, rel=1e-12)


@pytest.mark.slow
def test_riccati_verdicts_not_refuted_on_the_reference_set(reference_problems):
    """Above a norm a verified controller achieves the conditions hold, so no verdict there may say "fail": on every
    reference problem and both routes, the check of ``achieved`` finds none (λ_min of X1ᵀX2 and of X∞ at noise level
    no longer counts as negative: W_FLOOR, X_FLOOR)."""
    for p in reference_problems:
        G, W1, W2, W3 = (_tf(p.get(k)) for k in ("G", "W1", "W2", "W3"))
        gp = hinf_lmi.generalized_plant(G, W1, W2, W3)
        for method in ("lmi", "riccati"):
            d = hinf_lmi.mixsyn(G, W1, W2, W3, method=method)
            if not d.stable:
                continue
            lb = gamma_lower_bound(gp.P, gp.nmeas, gp.ncon, d.gamma_opt, achieved=d.gamma)
            assert not lb.details["riccati_refuted"], (p["name"], method, lb.details["reason"])
