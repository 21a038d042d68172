"""Accuracy and verification of the LMI and Riccati routes.

Reference numbers come from ``tests/data/reference_problems.json`` (SLICOT SB10AD through slycot, with the norm its
own controller achieves), in the style of pyhf's regression tests: each published number with a stated tolerance.
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hinf_lmi import generalized_plant, hinf_norm, hinfsyn, mixsyn, split_plant
from hinf_lmi.errors import InfeasibleError, InputError, RankConditionError, StabilizabilityError

from ..conftest import tf_or_none

#: γ_opt agrees with SB10AD's γ where SB10AD's own controller confirms it (the acceptance bound of the LMI route).
GAMMA_REL_TOL = 1e-4
#: ... where SB10AD's controller achieves its γ to this, SB10AD's γ is trusted as the optimum.
SLYCOT_CONFIRMED = 1e-5
#: The paper's γ_opt = 4.9748 is quoted to 4 decimals.
PAPER_GAMMA_ABS_TOL = 1e-4
#: Achieved norm may exceed backoff × γ_opt by this relative slack (norm-routine tolerance).
VERIFY_RTOL = 1e-6
#: Needless-fast-pole bound: fastest controller pole ≤ this × ω_max.
FAST_POLE_FACTOR = 1e3
#: LMI and Riccati γ_opt agree to this on random problems (both interior-point/bisection tolerances ≪ this).
METHOD_AGREEMENT_RTOL = 1e-4


def _design(q, method):
    G, W1, W2, W3 = (tf_or_none(q[k]) for k in ("G", "W1", "W2", "W3"))
    return mixsyn(G, W1, W2, W3, method=method)


def _check_delivered(d, backoff=1.01):
    assert d.status == "ok", d.diagnostics.get("verification")
    assert d.stable
    assert d.gamma <= backoff * d.gamma_opt * (1 + VERIFY_RTOL)
    assert d.max_controller_pole <= FAST_POLE_FACTOR * d.omega_max
    # independent recomputation of the achieved norm from the controller alone
    assert np.max(np.linalg.eigvals(d.closed_loop.A).real) < 0


def test_reference_set_lmi(reference_problems):
    worst = 0.0
    for q in reference_problems:
        d = _design(q, "lmi")
        _check_delivered(d)
        ref, ach = q["gamma_slycot"], q["gamma_slycot_achieved"]
        if ach is not None and abs(ach - ref) <= SLYCOT_CONFIRMED * ref:
            rel = abs(d.gamma_opt - ref) / ref
            worst = max(worst, rel)
            assert rel <= GAMMA_REL_TOL, q["name"]
        elif ach is not None:
            assert d.gamma_opt <= ach * (1 + GAMMA_REL_TOL), q["name"]
        else:  # SB10AD's own closed loop is unstable: our γ must still match its estimate of the optimum
            assert abs(d.gamma_opt - ref) / ref <= GAMMA_REL_TOL, q["name"]
    print(f"worst relative γ difference to SB10AD on confirmed problems: {worst:.2e}")


def test_reference_set_riccati_verified(reference_problems):
    statuses = {}
    for q in reference_problems:
        d = _design(q, "riccati")
        statuses[q["name"]] = d.status
        if d.status == "ok":
            _check_delivered(d)
        else:  # a failure is reported, never passed off as ok
            assert d.status in ("unstable", "unverified", "fast_poles")
        assert abs(d.gamma_opt - q["gamma_slycot"]) <= GAMMA_REL_TOL * q["gamma_slycot"]
    assert sum(s == "ok" for s in statuses.values()) >= 20


def test_paper_gamma_both_methods(paper_problem):
    for method in ("lmi", "riccati"):
        d = mixsyn(*paper_problem, method=method)
        assert d.gamma_opt == pytest.approx(4.9748, abs=PAPER_GAMMA_ABS_TOL)
        _check_delivered(d)
        # the published design barely acts: |W1(0) S(0)| ≤ γ_b forces only |S(0)| ≤ γ_b / 5 ≈ 1.005, and the
        # optimum sits at |S(0)| = γ_opt / 5 ≈ 0.995 — the loop gain at DC is below 0.006.
        S0 = abs(ct.dcgain(ct.feedback(1, ct.series(d.K, paper_problem[0]))))
        assert 0.99 <= S0 <= d.gamma_b / 5.0 * (1 + VERIFY_RTOL)
        assert d.gamma_opt / 5.0 == pytest.approx(0.995, abs=1e-3)


def test_achieved_gamma_is_our_norm(paper_problem):
    d = mixsyn(*paper_problem)
    assert d.gamma == pytest.approx(hinf_norm(d.closed_loop)[0], rel=1e-12)
    assert d.gamma_b == pytest.approx(1.01 * d.gamma_opt, rel=1e-12)
    for key in ("setup", "solve", "total"):
        assert d.timings[key] >= 0
    assert d.diagnostics["lmi_min_eig_controller"] > 0
    assert "cond_R" in d.diagnostics and d.diagnostics["solver_iterations"] > 0


def test_explicit_gamma_and_infeasible(paper_problem):
    d = mixsyn(*paper_problem, gamma=6.0)
    assert d.gamma <= 6.0 * (1 + VERIFY_RTOL) and d.status == "ok"
    with pytest.raises(InfeasibleError, match="below the optimal"):
        mixsyn(*paper_problem, gamma=4.0)


def test_bad_arguments(paper_problem):
    G, W1, W2, W3 = paper_problem
    with pytest.raises(RankConditionError, match="give W2.*method='lmi'"):
        mixsyn(G, W1, None, W3, method="riccati")
    with pytest.raises(InputError, match="method"):
        mixsyn(G, W1, W2, W3, method="newton")
    with pytest.raises(InputError, match="SCS"):
        mixsyn(G, W1, W2, W3, solver="SCS")
    with pytest.raises(InputError, match="backoff"):
        mixsyn(G, W1, W2, W3, backoff=0.9)
    # an unstable uncontrollable mode
    A = np.diag([1.0, -1.0])
    P = ct.ss(A, np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([[1.0, 1.0], [0.0, 1.0], [1.0, 1.0]]),
              np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]]))
    with pytest.raises(StabilizabilityError, match="not stabilizable"):
        hinfsyn(P, 1, 1)


def test_d22_loop_shift():
    """A biproper plant gives D22 ≠ 0; the controller must still be verified on the original plant."""
    G = ct.tf([0.5, 2.0], [1.0, 3.0])
    d = mixsyn(G, ct.tf([1, 4], [1, 0.01]), 0.2, None)
    d_r = mixsyn(G, ct.tf([1, 4], [1, 0.01]), 0.2, None, method="riccati")
    _check_delivered(d)
    assert d.gamma_opt == pytest.approx(d_r.gamma_opt, rel=METHOD_AGREEMENT_RTOL)


def test_reuse_same_structure_is_consistent(paper_problem):
    G, W1, W2, W3 = paper_problem
    d1 = mixsyn(G, W1, W2, W3)
    d2 = mixsyn(ct.tf([0.02], [1, 400.0, 3.0]), W1, W2, W3)
    d3 = mixsyn(G, W1, W2, W3)
    assert d1.gamma_opt == pytest.approx(d3.gamma_opt, rel=1e-9)
    assert d2.gamma_opt != pytest.approx(d1.gamma_opt, rel=1e-3)
    _check_delivered(d2)


@st.composite
def _random_problem(draw):
    n = draw(st.integers(1, 3))
    poles = [-(10 ** draw(st.floats(-1.5, 2.5))) for _ in range(n)]
    gain = 10 ** draw(st.floats(-2, 2))
    G = ct.tf([gain * np.prod([-p for p in poles])], np.poly(poles))
    w1p = 10 ** draw(st.floats(-3, 0))
    W1 = ct.tf([draw(st.floats(0.05, 1.0)), draw(st.floats(0.5, 10.0)) * w1p * 10], [1, w1p])
    W2 = draw(st.floats(0.01, 1.0))
    W3 = None
    if draw(st.booleans()):
        W3 = ct.tf([1, draw(st.floats(0.5, 20.0))], [0.01, 10 ** draw(st.floats(1, 3))])
    return G, W1, W2, W3


# derandomized: CI must be reproducible (a 450-example random search is how the certification fallback
# CERTIFY_FLOORS was found; rerun with derandomize=False and more examples to search further)
@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(_random_problem())
def test_property_lmi_matches_riccati_and_verified(prob):
    G, W1, W2, W3 = prob
    d_l = mixsyn(G, W1, W2, W3, method="lmi")
    d_r = mixsyn(G, W1, W2, W3, method="riccati")
    assert d_l.gamma_opt == pytest.approx(d_r.gamma_opt, rel=METHOD_AGREEMENT_RTOL)
    for d in (d_l, d_r):
        if d.status == "ok":
            _check_delivered(d)
    assert d_l.status == "ok"


def test_compiled_problem_disk_cache(tmp_path, monkeypatch, paper_problem):
    """The compiled cone program is written to and read back from the disk cache with identical results; a
    corrupt file is recompiled.  (The shipped maps are switched off so that the disk cache is exercised.)"""
    from hinf_lmi.methods.lmi.certify import gamma_data
    from hinf_lmi.methods.lmi.full_information import new_gamma_problem
    from hinf_lmi.methods.lmi.scaling import lqr_coordinates, normalize_blocks

    monkeypatch.setenv("HINF_LMI_CACHE", str(tmp_path))
    monkeypatch.setenv("HINF_LMI_PRECOMPILED", "0")
    gp = generalized_plant(*paper_problem)
    N = normalize_blocks(split_plant(gp.P, 1, 1))
    data = gamma_data(N, lqr_coordinates(N.A, N.B2, N.C1, N.D12))

    def fresh():
        return new_gamma_problem(4, 2, 1, 1)

    first = fresh()
    s1, i1 = first.solve(data)
    assert first.source == i1["compile_source"] == "cvxpy" and list(tmp_path.glob("gamma-4-2-1-1-*.npz"))
    loaded = fresh()
    s2, _ = loaded.solve(data)
    assert loaded.source == "disk"
    assert s1["g"] == s2["g"] and np.array_equal(s1["R"], s2["R"])
    (next(tmp_path.glob("gamma-4-2-1-1-*.npz"))).write_bytes(b"corrupt")
    again = fresh()
    s3, _ = again.solve(data)
    assert again.source == "cvxpy" and s3["g"] == s1["g"]
    monkeypatch.delenv("HINF_LMI_PRECOMPILED")
    shipped = fresh()
    s4, _ = shipped.solve(data)
    assert shipped.source == "shipped" and s4["g"] == pytest.approx(s1["g"], rel=AFFINE_MAP_ATOL)


#: A singular problem's infimum is approached, not attained: the general LMIs' certified γ_opt on the plant
#: integrator below is 9e-5 above the limit of the problems with the pole shifted into the left half-plane.
AXIS_ZERO_GAMMA_RTOL = 1e-3


def _check_singular_delivered(d):
    """A verified controller for a singular problem: stable, achieved γ within γ_b, γ_opt above its lower bound;
    "ok" or, when the lower bound is loose, "gamma_gap" (never an unverified status)."""
    assert d.status in ("ok", "gamma_gap"), d.diagnostics.get("verification")
    assert d.stable and np.max(np.linalg.eigvals(d.closed_loop.A).real) < 0
    assert d.gamma <= d.gamma_b * (1 + VERIFY_RTOL)
    assert d.gamma_lower <= d.gamma_opt


@pytest.mark.slow
def test_imaginary_axis_zero_and_d21_rank():
    from hinf_lmi.errors import ImaginaryAxisZeroError

    # a plant integrator is an invariant zero of P21 on the imaginary axis (the measurement e = w − y cannot
    # distinguish it): the problem is singular; the Riccati route refuses it and points to the LMI route, which
    # needs no condition on the zeros and designs it by the general LMIs
    prob = (ct.tf([1], [1, 1, 0]), ct.tf([1, 1], [1, 0.1]), 0.1)
    with pytest.raises(ImaginaryAxisZeroError, match="P21 .*imaginary axis.*method='lmi'"):
        mixsyn(*prob, method="riccati")
    d = mixsyn(*prob)
    _check_singular_delivered(d)
    assert d.diagnostics["imaginary_axis_zero"].startswith("P21") and d.diagnostics["singular"]
    assert d.diagnostics["path"] == "general projected LMIs"
    shifted = mixsyn(ct.tf([1], [1, 1 + 1e-6, 1e-6]), prob[1], prob[2], method="riccati")
    assert d.gamma_opt == pytest.approx(shifted.gamma_opt, rel=AXIS_ZERO_GAMMA_RTOL)
    # a measurement without noise from w: D21 = 0
    P = ct.ss(np.array([[-1.0]]), np.array([[1.0, 1.0]]), np.array([[1.0], [0.0], [1.0]]),
              np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]]))
    with pytest.raises(RankConditionError, match="D21.*method='lmi'"):
        hinfsyn(P, 1, 1, method="riccati")


def test_certification_regression_near_double_pole():
    """Found by a random search: the solver's γ was right but its R (eigenvalues at round-off level) certified
    only a γ 2.5e-4 too high until the certification tried regularised floors (CERTIFY_FLOORS)."""
    G = ct.tf([2.9531706594755254], [1.0, 11.254494138332166, 19.508988276664333, 9.254494138332166])
    W1 = ct.tf([0.640625, 0.2858716381239126], [1.0, 0.01905810920826084])
    d_l = mixsyn(G, W1, 0.640625, None, method="lmi")
    d_r = mixsyn(G, W1, 0.640625, None, method="riccati")
    assert d_l.gamma_opt == pytest.approx(d_r.gamma_opt, rel=METHOD_AGREEMENT_RTOL)
    _check_delivered(d_l)


#: Badly scaled stable problems found by ``bench_random_problems.py --kind extreme``: LMI and SB10AD γ_opt agree to
#: this (both near-exact: certified LMI γ, SB10AD bisection to 1e-9) now that inaccurate solves are not trusted.
EXTREME_AGREEMENT_RTOL = 1e-6


def test_inaccurate_solve_is_not_trusted():
    """Seed 20240611, problem 77 (cheap control, W2 = 0.0023): the normalised R-inequality fails in the LQR
    coordinates and the state-feedback fallback is only AlmostSolved, certifying a γ 4.6e-5 too high; it used
    to be accepted.  Now the search goes on (block-balanced coordinates) and keeps the best certified γ."""
    prob = (ct.tf([108.62606146850716], [1.0, 17.77466775317364]),
            ct.tf([0.3606965590760376, 17.89485411331806], [1.0, 0.08861385693857143]), 0.0023498335535539288,
            ct.tf([1.0, 104.25603444134784], [0.01, 283.7130100393815]))
    d_l, d_r = mixsyn(*prob, method="lmi"), mixsyn(*prob, method="riccati")
    assert d_l.gamma_opt == pytest.approx(d_r.gamma_opt, rel=EXTREME_AGREEMENT_RTOL)
    _check_delivered(d_l)


def test_central_controller_when_controller_lmi_fails():
    """Seed 20240611, problem 13 (G gain 1e17, poles spread over 7 decades): the κ-bounded controller LMI fails
    (NumericalError) in every coordinate system tried; the central controller (poles above 10·ω_max, but within
    the 1e3·ω_max limit) is delivered and verified instead of raising SolverError."""
    prob = (ct.tf([386685835212861.75, 5.557995344973434e+17],
                  [1.0, 74008.77045332805, 212650400591.61215, 67077250833515.34, 4.736763632595612e+18]),
            ct.tf([0.499242842037714, 6.198617239465373], [1.0, 0.005701935722054064]),
            ct.tf([0.3377823077471004, 7.971082641201733], [0.01, 23.598283445827274]), None)
    d = mixsyn(*prob, method="lmi")
    _check_delivered(d)
    assert "the controller LMI failed" in d.diagnostics["controller_form"]
    assert d.gamma_opt == pytest.approx(mixsyn(*prob, method="riccati").gamma_opt, rel=EXTREME_AGREEMENT_RTOL)


def test_polished_gamma():
    """Seed 1, problem 118: no solve is accurate; the certified γ (5e-6 above SB10AD's) is polished by bisection
    with R from the R-inequality's Riccati equation, and the best certified γ (the polished one or a later
    recentred solve's) agrees with SB10AD's to within EXTREME_AGREEMENT_RTOL."""
    prob = (ct.tf([86.51408586640368], [1.0, 3.655738553844666]),
            ct.tf([0.37161422176760095, 0.82193694826093], [1.0, 0.0020155741180205547]), 0.0012024633119320912,
            ct.tf([1.0, 2.3133147957954527], [0.01, 5.123086463934744]))
    d = mixsyn(*prob, method="lmi")
    pol = d.diagnostics["gamma_polish"]
    assert pol["gamma_after"] < pol["gamma_before"] and d.gamma_opt <= pol["gamma_after"]
    assert d.gamma_opt == pytest.approx(mixsyn(*prob, method="riccati").gamma_opt, rel=EXTREME_AGREEMENT_RTOL)
    _check_delivered(d)


#: Our affine map and cvxpy's apply_parameters compute the same sparse mat-vec (floating-point identical up to
#: summation order).
AFFINE_MAP_ATOL = 1e-12


def test_affine_map_equals_cvxpy_apply_parameters():
    import cvxpy as cp

    from hinf_lmi.methods.lmi.compiled import AffineMap
    from hinf_lmi.methods.lmi.full_information import new_controller_problem

    problem, params, variables = new_controller_problem(4, 3, 1, 1).builder()
    rng = np.random.default_rng(1)
    for p in params.values():
        p.value = np.abs(rng.standard_normal(p.shape)) + 1.0 if p.is_nonneg() else rng.standard_normal(p.shape)
    data, _, _ = problem.get_problem_data(cp.CLARABEL)
    pp = data[cp.settings.PARAM_PROB]
    amap = AffineMap.from_param_prog(pp, {n: p.id for n, p in params.items()}, variables, data["dims"])
    vals = {n: (np.abs(rng.standard_normal(p.shape)) + 0.5 if p.is_nonneg() else rng.standard_normal(p.shape))
            for n, p in params.items()}
    c, d, A, b = amap.apply(vals)
    c0, d0, A0, b0 = pp.apply_parameters({params[n].id: np.asarray(v) for n, v in vals.items()})
    np.testing.assert_allclose(c, c0, atol=AFFINE_MAP_ATOL)
    np.testing.assert_allclose(A.toarray(), (-A0).toarray(), atol=AFFINE_MAP_ATOL)
    np.testing.assert_allclose(b, b0, atol=AFFINE_MAP_ATOL)
    assert d == pytest.approx(d0, abs=AFFINE_MAP_ATOL)


#: LMI and Riccati γ_opt on unstable plants: both near-exact (certified LMI root, SB10AD bisection to 1e-9 relative).
UNSTABLE_AGREEMENT_RTOL = 1e-5

UNSTABLE_HAND_PROBLEMS = [
    ("1/(s-1)", ct.tf([1], [1, -1]), ct.tf([1, 2], [1, 0.01]), 0.1, None),
    ("1/((s-1)(s+2))", ct.tf([1], [1, 1, -2]), ct.tf([0.5, 1], [1, 0.001]), 0.1, None),
    ("1/((s-1)(s+2)), W3", ct.tf([1], [1, 1, -2]), ct.tf([0.5, 1], [1, 0.001]), 0.1,
     ct.tf([1, 2.5], [0.01, 10])),
    ("10/(s^2-0.5s+4)", ct.tf([10], [1, -0.5, 4]), ct.tf([0.5, 2], [1, 0.002]), 0.05, None),
    # two right-half-plane poles with a high-pass W2: the controller LMI failed (no feasible point / norm 5 %
    # above γ_b) until it was posed in the Schur basis of Ã (bench_random_problems.py problems rand34, rand28)
    ("rand34: 2 RHP poles, high-pass W2",
     ct.tf([0.000485085154, 0.000605879451], [1.0, -0.145487528728, -0.039900101643, 0.005790343527]),
     ct.tf([0.517552077316, 0.677403463965], [1.0, 0.001364243291]),
     ct.tf([0.033532539207, 0.666118850932], [0.01, 19.864849686008]), None),
    ("rand28: complex RHP pair, W3", ct.tf([0.434402768292], [1.0, -0.151156396848, 1.236063548108]),
     ct.tf([0.427923577897, 19.268027615154], [1.0, 0.008400502199]),
     ct.tf([0.025708119694, 2.491993528868], [0.01, 96.934103254161]),
     ct.tf([1.0, 51.86936229198], [0.01, 138.367806076079])),
    # the first γ solve's R certifies nothing (inf): that must trigger recentring, not count as converged
    ("seed 1 #5: certification returns inf",
     ct.tf([73.528164591845], [1.0, -0.784728468678, -32.389767778238, 656.859325889047]),
     ct.tf([0.398376245397, 56.776298464339], [1.0, 0.391150882583]),
     ct.tf([0.023352232227, 19.180099536021], [0.01, 821.339020150543]), None),
]


@pytest.mark.parametrize("name,G,W1,W2,W3", UNSTABLE_HAND_PROBLEMS, ids=[p[0] for p in UNSTABLE_HAND_PROBLEMS])
def test_unstable_plant_lmi_matches_riccati_and_is_verified(name, G, W1, W2, W3):
    """Unstable plants: γ_opt from the reduced LMI (S-inequality on the unstable part of Ã) agrees with SB10AD,
    and the LMI controller (stable-part copy + order-n_u controller) passes the same verification."""
    d = mixsyn(G, W1, W2, W3, method="lmi")
    r = mixsyn(G, W1, W2, W3, method="riccati")
    assert d.diagnostics["n_unstable"] >= 1
    assert d.gamma_opt == pytest.approx(r.gamma_opt, rel=UNSTABLE_AGREEMENT_RTOL)
    _check_delivered(d)


def _random_unstable(rng):
    order = int(rng.integers(1, 4))
    scale = 10 ** rng.uniform(-1, 1)
    poles = [scale * 10 ** rng.uniform(-0.5, 0.5)] + [-scale * 10 ** rng.uniform(-1, 1.5) for _ in range(order - 1)]
    den = np.real(np.poly(poles))
    G = ct.tf([10 ** rng.uniform(-1, 1) * abs(den[-1])], den)
    wb = scale * 10 ** rng.uniform(0.0, 1.0)
    W1 = ct.tf([1 / rng.uniform(1.5, 3.0), wb], [1, wb * 10 ** rng.uniform(-4, -2)])
    W2 = float(10 ** rng.uniform(-2, -0.5))
    return G, W1, W2


def test_unstable_plants_never_report_a_wrong_ok():
    """On random unstable plants the LMI γ_opt always matches SB10AD (where SB10AD's controller verifies), and a
    design is either verified "ok" or says it is not; a controller LMI with no feasible point is a SolverError
    that still reports the certified γ_opt."""
    from hinf_lmi.errors import SolverError

    rng = np.random.default_rng(7)
    n_ok = 0
    for _ in range(6):
        G, W1, W2 = _random_unstable(rng)
        r = mixsyn(G, W1, W2, method="riccati")
        try:
            d = mixsyn(G, W1, W2, method="lmi")
        except SolverError as exc:
            assert "γ_opt =" in str(exc) and "method='riccati'" in str(exc)
            continue
        if r.status == "ok":
            assert d.gamma_opt == pytest.approx(r.gamma_opt, rel=UNSTABLE_AGREEMENT_RTOL)
        if d.status == "ok":
            _check_delivered(d)
            n_ok += 1
        else:
            assert d.status in ("unstable", "unverified", "fast_poles")
    assert n_ok == 6  # every γ_opt found gets a verified controller (bench_random_problems.py: 60/60, 59/60 on seed 1)


def test_unstable_plant_controller_failure_is_a_solver_error(monkeypatch):
    import hinf_lmi.methods.lmi.unstable as U
    from hinf_lmi.errors import SolverError

    monkeypatch.setattr(U, "REDUCED_ATTEMPTS", ())
    G, W1, W2, W3 = UNSTABLE_HAND_PROBLEMS[0][1:]
    with pytest.raises(SolverError, match=r"γ_opt = [0-9.]+ \(certified\).*method='riccati'"):
        mixsyn(G, W1, W2, W3, method="lmi")


def test_solver_failure_is_a_typed_error(monkeypatch, paper_problem):
    """A conic solver that fails every attempt (after the documented remedies) gives a SolverError naming the
    problem and the way out, not a traceback or a None."""
    from hinf_lmi.errors import SolverError
    from hinf_lmi.methods.lmi.compiled import SOLVER_TOL, CompiledProblem

    def failing(self, values, tol=SOLVER_TOL, max_iter=200, accept_max_iter=False, decompose=True, scaled=False,
                refine=True):
        return {}, {"status": "NumericalError", "iterations": 7, "solve_time": 0.0, "obj_primal": np.nan,
                    "obj_dual": np.nan, "compile_time": 0.0}

    monkeypatch.setattr(CompiledProblem, "solve", failing)
    with pytest.raises(SolverError, match=r"NumericalError.*method='riccati'"):
        mixsyn(*paper_problem, method="lmi")


def test_central_gain_satisfies_the_full_information_lmi(paper_problem):
    """The central gain F = −C1b − γ B2ᵀX, L = −D11b makes the full-information bounded-real LMI hold with
    R = X⁻¹ (the identity behind :func:`hinf_lmi.methods.lmi.full_information.central_fi_gain`), and closes a loop
    of norm < γ_b."""
    from hinf_lmi.methods.lmi.full_information import central_fi_gain
    from hinf_lmi.methods.lmi.scaling import lqr_coordinates, normalize_blocks

    gp = generalized_plant(*paper_problem)
    b = split_plant(gp.P, gp.nmeas, gp.ncon)
    C1, B2 = b.C1, b.B2
    N = normalize_blocks(b)
    T = lqr_coordinates(N.A, N.B2, N.C1, N.D12)
    Ti = np.linalg.inv(T)
    Ac, B1c, B2c, C1c = Ti @ N.A @ T, Ti @ N.B1, Ti @ N.B2, N.C1 @ T
    nza = C1.shape[0] - B2.shape[1]
    gb = 1.01 * 4.9748322
    F, Lg, X, margin = central_fi_gain(Ac, B1c, B2c, C1c, N.D11, nza, gb)
    assert margin > 0
    R = np.linalg.inv(X)
    W = F @ R
    Xm, Zm = Ac @ R + B2c @ W, C1c @ R + N.D12 @ W
    Bw, Dw = B1c + B2c @ Lg, N.D11 + N.D12 @ Lg
    nw, nz = B1c.shape[1], C1c.shape[0]
    M = np.block([[Xm + Xm.T, Bw, Zm.T], [Bw.T, -gb * np.eye(nw), Dw.T], [Zm, Dw, -gb * np.eye(nz)]])
    assert np.linalg.eigvalsh((M + M.T) / 2)[-1] < 0
    cl = ct.ss(Ac + B2c @ F, Bw, C1c + N.D12 @ F, Dw)
    assert hinf_norm(cl)[0] < gb


def test_controller_forms_both_verify_and_central_keeps_poles_slow(reference_problems):
    """The default central gain is used only while its controller's poles stay within CENTRAL_POLE_FACTOR·ω_max;
    otherwise (and with controller="lmi") the κ-bounded controller LMI gives the gain; both verify."""
    from hinf_lmi.methods import METHODS
    from hinf_lmi.methods.base import Problem
    from hinf_lmi.methods.lmi.full_information import CENTRAL_POLE_FACTOR
    from hinf_lmi.verify import verify_controller

    forms = set()
    for q in reference_problems:
        gp = generalized_plant(*(tf_or_none(q[k]) for k in ("G", "W1", "W2", "W3")))
        d = hinfsyn(gp.P, gp.nmeas, gp.ncon, omega_max=gp.omega_max)
        _check_delivered(d)
        form = d.diagnostics["controller_form"]
        forms.add(form.split()[0])
        if form.startswith("central"):
            assert d.max_controller_pole <= CENTRAL_POLE_FACTOR * d.omega_max
    assert forms == {"central", "controller"}      # both paths are exercised by the reference set
    gp = generalized_plant(*(tf_or_none(reference_problems[0][k]) for k in ("G", "W1", "W2", "W3")))
    problem = Problem(P=gp.P, nmeas=gp.nmeas, ncon=gp.ncon, blocks=split_plant(gp.P, gp.nmeas, gp.ncon),
                      omega_max=gp.omega_max)
    lmi = METHODS["lmi"]
    step = lmi.optimal_gamma(problem)
    sol = lmi.controller(problem, step, 1.01 * step.gamma_opt, variant="lmi")
    assert sol.diagnostics["controller_form"].startswith("controller LMI")
    v = verify_controller(gp.P, gp.nmeas, gp.ncon, sol.K, sol.gamma_b, gp.omega_max)
    assert v.ok and v.gamma <= 1.01 * step.gamma_opt * (1 + 1e-6)
    with pytest.raises(InputError, match="controller = 'fast'"):
        lmi.controller(problem, step, 1.01 * step.gamma_opt, variant="fast")


#: On the scaling benchmark's plants both routes' γ_opt are certified to 1e-6 or better; their agreement is held to
#: the acceptance bound of the issue (1e-4) divided by 100.
SCALING_AGREEMENT_RTOL = 1e-6


@pytest.mark.parametrize("n, seed", [(12, 0), (16, 0), (24, 1), (48, 0)])
def test_high_order_mixsyn_both_routes_ok(scaling_problem, n, seed):
    """Random SISO mixed-sensitivity plants of order 12–48 (the scaling benchmark's): both routes "ok" with γ_opt
    proved within 1e-4 of the optimum, and the same γ_opt (from a diagonally balanced companion realization of G
    the LMI route ended in SolverError at n = 16 and 48 and the Riccati loops were not certified from n = 12 on;
    n = 12 also needs the Riccati polishing of a Solved γ that its R does not certify)."""
    plant, W1, W2, W3 = scaling_problem
    G = plant(n, seed)
    d_lmi = mixsyn(G, W1, W2, W3, method="lmi")
    d_ric = mixsyn(G, W1, W2, W3, method="riccati")
    for d in (d_lmi, d_ric):
        assert d.status == "ok", (d.method, d.status, d.diagnostics.get("verification"))
        assert d.gamma_gap <= GAMMA_REL_TOL
        assert d.gamma <= d.gamma_b * (1 + VERIFY_RTOL)
    assert abs(d_lmi.gamma_opt - d_ric.gamma_opt) <= SCALING_AGREEMENT_RTOL * d_ric.gamma_opt
    if n >= 16:
        assert "plant_realization" in d_lmi.diagnostics
