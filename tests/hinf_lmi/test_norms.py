"""Tests of hinf_lmi.norms: Bruinsma-Steinbuch H-infinity norm, stability test, helpers.

References are closed forms, SLICOT AB13DD through ``control.linfnorm`` (tol 1e-12) and an
independent dense-grid evaluation of the frequency response (gebal-balanced, with permutation).
"""

from __future__ import annotations

import dataclasses
import warnings

import control
import numpy as np
import pytest
import scipy.linalg

from hinf_lmi.errors import DiscreteTimeError, ImproperWeightError, InputError
from hinf_lmi.norms import (
    HinfNormResult,
    StabilityResult,
    hinf_norm,
    hinf_norm_result,
    is_stable,
    spectral_abscissa,
    stability,
)

#: Agreement with control.linfnorm(tol=1e-12): both are within 2e-10 of the norm by construction.
LINFNORM_RTOL = 1e-9
#: Closed-form norms: our result is within 2*tol = 2e-10 of the peak (default tol 1e-10).
ANALYTIC_RTOL = 3e-10
#: A backward-stable evaluation perturbs the decay rate zeta*wn of a resonance by ~eps*wn, i.e.
#: the peak 1/(2 zeta) by a relative eps/zeta; allow 4 eps/zeta on top of ANALYTIC_RTOL.
RESONANCE_ROUNDOFF = 4 * np.finfo(float).eps
#: Peak frequency of a resonance: sigma is flat at the peak, so a 2e-10 value tolerance only fixes
#: the frequency to ~sqrt(2e-10 / curvature); 1e-5 covers damping ratios down to 1e-6.
PEAK_FREQ_RTOL = 1e-5
#: Independent evaluation of sigma_max(G(jw)) on the gebal-balanced realisation vs ours: round-off
#: of two backward-stable solves on balanced data (observed <= 5e-13, also on badly scaled ones).
EVAL_RTOL = 1e-11
#: The dense-grid maximum can never exceed the certified upper bound beyond round-off.
GRID_SLACK = 1e-12
#: Reference closed loops whose accuracy estimate is below this determine the norm to better
#: than LINFNORM_RTOL, so the 1e-9 comparison with AB13DD is meaningful.
WELL_CONDITIONED = 1e-11
#: accuracy_estimate is an order-of-magnitude estimate (observed errors against 40-digit
#: evaluation: up to 16x the estimate); ill-conditioned comparisons allow 100x it.
ACCURACY_SLACK = 100.0
#: Stability/imaginary-axis verdicts must not depend on time scaling by these factors.
TIME_SCALES = (1e-6, 1e-3, 1.0, 1e3, 1e6)


# ----------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------


def _reference_realisation(sys: control.StateSpace):
    """The realisation balanced by LAPACK gebal *with* permutation (scipy), as explicit matrices.

    gebal's similarity T = P diag(2^k) is exact in floating point, so this is the same system;
    it is evaluated by plain LU solves, a code path independent of hinf_lmi.norms (which balances
    without permutation and rescales B and C).  Unbalanced evaluation (e.g. control's own
    ``sys(1j w)``) loses up to 1e-5 relative accuracy on the badly scaled systems below.
    """
    a, b, c, d = (np.atleast_2d(np.asarray(x, float)) for x in (sys.A, sys.B, sys.C, sys.D))
    ab, (scale, perm) = scipy.linalg.matrix_balance(a, permute=True, separate=True)
    return ab, b[perm] / scale[:, None], c[:, perm] * scale[None, :], d


def sigma_max_reference(sys: control.StateSpace, w: np.ndarray | float) -> np.ndarray | float:
    """sigma_max(G(jw)) by the independent reference evaluation (w = inf gives sigma_max(D))."""
    a, b, c, d = _reference_realisation(sys)
    ws = np.atleast_1d(np.asarray(w, float))
    out = np.full(ws.shape, np.linalg.norm(d, 2))
    fin = np.isfinite(ws)
    if fin.any():
        mats = (1j * ws[fin])[:, None, None] * np.eye(a.shape[0]) - a
        g = c @ np.linalg.solve(mats, b.astype(complex)) + d
        out[fin] = np.linalg.svd(g, compute_uv=False)[:, 0]
    return float(out[0]) if np.ndim(w) == 0 else out


def agrees_or_arbitrated(
    sys: control.StateSpace, res: HinfNormResult, ref: float, w_ref: float, eval_rtol: float
) -> bool:
    """True if ours agrees with AB13DD to LINFNORM_RTOL; else assert that AB13DD is the one off.

    Arbitration by the independent evaluator: our value must be attained (sigma_max at our peak
    frequency) and at least the value at AB13DD's peak frequency; then AB13DD either missed the
    peak or mis-evaluated it.  Returns False when arbitration was needed.
    """
    if abs(res.norm - ref) <= LINFNORM_RTOL * ref:
        return True
    assert sigma_max_reference(sys, res.peak_frequency) == pytest.approx(res.norm, rel=eval_rtol)
    assert res.norm >= sigma_max_reference(sys, w_ref) * (1 - eval_rtol)
    return False


def random_stable(rng: np.random.Generator, n: int, p: int, m: int, badly_scaled: bool):
    """Random stable system from modal sections (real poles, complex pairs, some lightly damped).

    Sections are series-coupled (upper block-triangular).  Well-scaled systems have poles in
    0.1..10 rad/s and a random well-conditioned similarity; badly scaled ones have poles in
    1e-3..1e6 rad/s, states rescaled by 1e-3..1e3 (units), input/output gains 1e-3..1e3 and
    a random state permutation (so the realisation is not visibly triangular).
    """
    mags = 10 ** rng.uniform(-3, 6, n) if badly_scaled else 10 ** rng.uniform(-1, 1, n)
    a = np.zeros((n, n))
    starts = []
    i = 0
    while i < n:
        if i + 1 < n and rng.random() < 0.5:
            zeta = 10 ** rng.uniform(-4, 0) if rng.random() < 0.3 else rng.uniform(0.05, 0.9)
            wd = mags[i] * np.sqrt(1 - zeta**2)
            a[i : i + 2, i : i + 2] = [[-zeta * mags[i], wd], [-wd, -zeta * mags[i]]]
            starts.append((i, 2))
            i += 2
        else:
            a[i, i] = -mags[i]
            starts.append((i, 1))
            i += 1
    diag = np.abs(np.diag(a))
    for (o1, k1), (o2, k2) in zip(starts[:-1], starts[1:]):
        coupling = np.sqrt(np.outer(diag[o1 : o1 + k1], diag[o2 : o2 + k2]))
        a[o1 : o1 + k1, o2 : o2 + k2] = 0.5 * rng.standard_normal((k1, k2)) * coupling
    b = rng.standard_normal((n, m))
    c = rng.standard_normal((p, n))
    d = rng.standard_normal((p, m)) if rng.random() < 0.5 else np.zeros((p, m))
    if badly_scaled:
        t = 10 ** rng.uniform(-3, 3, n)
        a = a * (1 / t)[:, None] * t[None, :]
        b = b / t[:, None] * 10 ** rng.uniform(-3, 3, (1, m))
        c = c * t[None, :] * 10 ** rng.uniform(-3, 3, (p, 1))
        d = d * 10 ** rng.uniform(-3, 3)
        perm = rng.permutation(n)
        a, b, c = a[np.ix_(perm, perm)], b[perm], c[:, perm]
    else:
        q, _ = np.linalg.qr(rng.standard_normal((n, n)))
        t = q * 10 ** rng.uniform(-0.5, 0.5, n)
        ti = np.linalg.inv(t)
        a, b, c = ti @ a @ t, ti @ b, c @ t
    return control.ss(a, b, c, d)


def tf_of(entry: dict) -> control.TransferFunction:
    return control.tf(entry["num"], entry["den"])


# ----------------------------------------------------------------------------------------
# closed forms and special cases
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("zeta", [0.5, 0.1, 1e-2, 1e-4, 1e-6])
@pytest.mark.parametrize("wn", [1e-3, 1.0, 1e6])
def test_second_order_resonance_matches_closed_form(zeta: float, wn: float) -> None:
    """Modal realisation: G = g wd / ((s + sigma)^2 + wd^2) peaks at g / (2 sigma) exactly."""
    gain = 3.7
    sigma, wd = zeta * wn, wn * np.sqrt(1 - zeta**2)
    g = control.ss([[-sigma, wd], [-wd, -sigma]], [[0.0], [gain]], [[1.0, 0.0]], [[0.0]])
    norm, w = hinf_norm(g)
    assert norm == pytest.approx(gain / (2 * sigma), rel=ANALYTIC_RTOL + RESONANCE_ROUNDOFF / zeta)
    assert w == pytest.approx(np.sqrt(wd**2 - sigma**2), rel=PEAK_FREQ_RTOL)


@pytest.mark.parametrize("zeta", [1e-2, 1e-4, 1e-6])
def test_lightly_damped_transfer_function_against_linfnorm(zeta: float) -> None:
    s = control.tf("s")
    g = (s + 2.0) / ((s**2 + 2 * zeta * 30.0 * s + 900.0) * (s + 0.5))
    ref = float(control.linfnorm(g, tol=1e-12)[0])
    assert hinf_norm(g)[0] == pytest.approx(ref, rel=LINFNORM_RTOL)


def test_peak_at_zero_frequency() -> None:
    g = control.tf([5.0], [1.0, 0.25])  # |G| decreasing, peak 20 at w = 0
    norm, w = hinf_norm(g)
    assert norm == pytest.approx(20.0, rel=ANALYTIC_RTOL)
    assert w == 0.0


def test_peak_at_infinity_is_feedthrough() -> None:
    g = control.tf([2.0, 1.0], [1.0, 1.0])  # |G(0)| = 1 rising to |D| = 2 as w -> inf
    norm, w = hinf_norm(g)
    assert norm == pytest.approx(2.0, rel=ANALYTIC_RTOL)
    assert w == np.inf


def test_static_gain_matches_svd_and_linfnorm() -> None:
    d = np.array([[1.0, -2.0, 0.5], [3.0, 0.0, 1.0]])
    g = control.ss(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((2, 0)), d)
    norm, w = hinf_norm(g)
    assert norm == pytest.approx(np.linalg.svd(d, compute_uv=False)[0], rel=1e-15)
    assert (norm, w) == pytest.approx(tuple(float(x) for x in control.linfnorm(g)), rel=1e-15)
    assert hinf_norm(np.array([[-4.0]])) == (4.0, 0.0)  # bare static gain


def test_zero_system_has_zero_norm() -> None:
    g = control.ss([[-1.0]], [[0.0]], [[1.0]], [[0.0]])
    assert hinf_norm(g) == (0.0, 0.0)


def test_mimo_nonsquare_with_feedthrough_against_linfnorm() -> None:
    s = control.tf("s")
    g = control.ss(
        control.tf(
            [[[1.0], [2.0, 1.0], [1.0, 0.0]], [[0.5, 3.0], [1.0], [1.0, 1.0, 1.0]]],
            [
                [[1.0, 1.0], [1.0, 3.0], [1.0, 0.4, 4.0]],
                [[1.0, 2.0], [1.0, 0.1, 1.0], [1.0, 5.0, 6.0]],
            ],
        )
    )
    assert g.noutputs == 2 and g.ninputs == 3 and np.any(g.D)
    ref = float(control.linfnorm(g, tol=1e-12)[0])
    assert hinf_norm(g)[0] == pytest.approx(ref, rel=LINFNORM_RTOL)
    assert hinf_norm(control.ss(g.A, g.B, g.C, 0 * g.D))[0] == pytest.approx(
        float(control.linfnorm(control.ss(g.A, g.B, g.C, 0 * g.D), tol=1e-12)[0]),
        rel=LINFNORM_RTOL,
    )
    del s


def test_norm_is_invariant_under_state_scaling_and_scales_with_gain() -> None:
    g = control.ss(control.tf([1e3, 2e5], [1.0, 1e3 + 1e-2, 10.0 + 1e3 * 1e-2, 10.0]))
    base = hinf_norm(g)[0]
    t = np.diag(10.0 ** np.linspace(-6, 6, g.nstates))
    ti = np.linalg.inv(t)
    scaled = control.ss(ti @ g.A @ t, ti @ g.B, g.C @ t, g.D)
    assert hinf_norm(scaled)[0] == pytest.approx(base, rel=ANALYTIC_RTOL)
    for k in (1e-3, 1e3):
        assert hinf_norm(k * g)[0] == pytest.approx(k * base, rel=ANALYTIC_RTOL)


# ----------------------------------------------------------------------------------------
# unstable systems
# ----------------------------------------------------------------------------------------


def test_unstable_system_has_infinite_norm_unlike_linfnorm() -> None:
    g = control.tf([1.0], [1.0, -2.0, 5.0])  # poles 1 +- 2j
    norm, w = hinf_norm(g)
    assert norm == np.inf
    assert w == pytest.approx(2.0, rel=1e-12)
    assert np.isfinite(control.linfnorm(g, tol=1e-12)[0])  # the L-infinity norm is finite


@pytest.mark.parametrize(
    "den, w_pole",
    [([1.0, 0.0], 0.0), ([1.0, 0.0, 4.0], 2.0), ([1.0, 1.0, 0.0], 0.0)],
    ids=["integrator", "undamped", "integrator-and-lag"],
)
def test_imaginary_axis_poles_are_unstable(den: list[float], w_pole: float) -> None:
    norm, w = hinf_norm(control.tf([1.0], den))
    assert norm == np.inf
    assert w == pytest.approx(w_pole, abs=1e-12)


# ----------------------------------------------------------------------------------------
# random systems against SLICOT AB13DD and a dense grid
# ----------------------------------------------------------------------------------------


def test_random_systems_against_linfnorm_and_grid() -> None:
    """200 seeded systems, n 1..10, p, m 1..3, a third badly scaled.

    Where AB13DD and we differ by more than LINFNORM_RTOL (only on badly scaled systems), the
    values are arbitrated: ours must be attained (independent evaluation at our frequency) and
    at least the independently evaluated value at AB13DD's frequency, i.e. AB13DD either missed
    the peak or mis-evaluated it.  Offline 50-digit checks (mpmath) confirmed this in all cases.
    """
    rng = np.random.default_rng(20240613)
    n_bad = n_arbitrated = 0
    for k in range(200):
        n, p, m = int(rng.integers(1, 11)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
        bad = k % 3 == 0
        n_bad += bad
        sys = random_stable(rng, n, p, m, bad)
        res = hinf_norm_result(sys)
        ref, w_ref = (float(x) for x in control.linfnorm(sys, tol=1e-12))
        assert res.stable and res.iterations >= 1
        assert res.norm <= res.upper_bound <= res.norm * (1 + 2e-10) * (1 + 1e-15)
        # attained: the norm is sigma_max at the reported frequency
        assert sigma_max_reference(sys, res.peak_frequency) == pytest.approx(
            res.norm, rel=EVAL_RTOL
        ), f"system {k}"
        # certified upper bound: no grid point (log grid over the poles + AB13DD's peak) exceeds it
        poles = np.abs(np.linalg.eigvals(sys.A))
        w = np.concatenate(
            (np.logspace(np.log10(poles.min()) - 2, np.log10(poles.max()) + 2, 400), [w_ref])
        )
        assert sigma_max_reference(sys, w).max() <= res.upper_bound * (1 + GRID_SLACK), k
        if not agrees_or_arbitrated(sys, res, ref, w_ref, EVAL_RTOL):
            assert bad, f"well-scaled system {k}: ours {res.norm!r} vs AB13DD {ref!r}"
            n_arbitrated += 1
    # AB13DD is inaccurate on a few of the badly scaled systems only
    assert n_arbitrated <= 0.1 * n_bad


@pytest.mark.slow
def test_reference_problem_closed_loops(reference_problems) -> None:
    """Closed loops of control.mixsyn (SLICOT SB10AD) controllers on the reference problems.

    These controllers have poles at 1e6..1e10 rad/s, so most closed loops are ill-conditioned:
    perturbing A by one roundoff moves the norm by up to 1e-2 (``accuracy_estimate``).  There,
    AB13DD (``control.linfnorm``) is off by up to 3.5 % and a 1e-9 comparison is meaningless
    (checked offline by 40-digit evaluation of the same float matrices: our values are within
    the estimate, AB13DD's are not).  Where the data determine the norm to better than 1e-11,
    we must agree with AB13DD to 1e-9 or win the arbitration (case12: AB13DD is 1.2e-9 high at a
    frequency where the 40-digit value is lower); elsewhere the arbitration tolerance is the
    accuracy estimate (we are consistent and miss no peak AB13DD found).
    """
    problems = reference_problems
    n_well = n_agree = n_agree_stored = 0
    for prob in problems:
        w3 = tf_of(prob["W3"]) if prob["W3"] else None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _, cl, _ = control.mixsyn(tf_of(prob["G"]), tf_of(prob["W1"]), tf_of(prob["W2"]), w3)
        name = prob["name"]
        res = hinf_norm_result(cl)
        achieved = prob["gamma_slycot_achieved"]
        if achieved is None:
            # "numerically unstable" in the reference data: eigenvalue condition numbers reach
            # 1e14, so double precision cannot decide; we must never certify these loops.  (Their
            # 80-digit eigenvalues are all stable: the instability is a round-off artefact.)
            assert not stability(cl).certified, name
            continue
        assert res.stable, name
        ref, w_ref = (float(x) for x in control.linfnorm(cl, tol=1e-12))
        if res.accuracy_estimate <= WELL_CONDITIONED:
            n_well += 1
            assert stability(cl).certified, name
            n_agree += agrees_or_arbitrated(cl, res, ref, w_ref, EVAL_RTOL)
            n_agree_stored += abs(res.norm - achieved) <= LINFNORM_RTOL * achieved
        else:
            slack = ACCURACY_SLACK * res.accuracy_estimate
            agrees_or_arbitrated(cl, res, ref, w_ref, slack)
        if name == "paper":  # the seed problem: well-conditioned, AB13DD agrees
            assert res.norm == pytest.approx(ref, rel=LINFNORM_RTOL)
            assert res.norm == pytest.approx(achieved, rel=LINFNORM_RTOL)
    assert n_well >= 3 and n_agree >= n_well - 1 and n_agree_stored >= n_well - 1


# ----------------------------------------------------------------------------------------
# stability test and helpers
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("scale", TIME_SCALES)
def test_is_stable_is_invariant_under_time_scaling(scale: float) -> None:
    slow_fast = np.diag([-1e-5, -1.0, -1e9])  # slow weight pole beside a fast controller pole
    light = np.array([[-1e-8, 1.0], [-1.0, -1e-8]])  # zeta = 1e-8
    integ = np.array([[0.0, 1.0], [0.0, -3.0]])
    assert is_stable(scale * slow_fast)
    assert is_stable(scale * light)
    assert not is_stable(scale * integ)
    assert not is_stable(scale * np.array([[0.0, 1.0], [-1.0, 0.0]]))  # undamped


def test_is_stable_accepts_systems_and_margin() -> None:
    g = control.tf([1.0], [1.0, 3.0, 2.0])  # poles -1, -2
    assert is_stable(g) and is_stable(control.ss(g))
    assert is_stable(g, margin=0.5)
    assert not is_stable(g, margin=1.0)
    assert is_stable(control.ss([], [], [], [[2.0]]))  # static gain
    assert spectral_abscissa(g) == pytest.approx(-1.0, rel=1e-12)
    assert spectral_abscissa(np.diag([-3.0, 2.0])) == 2.0
    assert spectral_abscissa(np.zeros((0, 0))) == -np.inf


def test_stability_certificate() -> None:
    jordan = np.array([[-2.0, 1.0, 0.0], [0.0, -2.0, 1.0], [0.0, 0.0, -2.0]])
    res = stability(jordan)  # defective: eigenvalue bounds useless, the Lyapunov test certifies
    assert isinstance(res, StabilityResult)
    assert res.stable and res.certified and res.lyapunov_margin > 0.0
    res = stability(np.diag([-1e-5, -1.0, -1e9]))  # well-conditioned stiff: eigenvalue bounds
    assert res.certified and res.abscissa_bound < 0.0
    res = stability(np.array([[0.0, 1.0], [0.0, -3.0]]))  # integrator
    assert not res.stable and not res.certified
    assert res.worst_pole == 0.0
    res = stability(control.tf([1.0], [1.0, 1.0]), margin=2.0)
    assert not res.stable and not res.certified
    # an ill-conditioned stable matrix: computed eigenvalues are stable, but cannot be certified
    t = np.array([[1.0, 1e8], [0.0, 1.0]])
    ill = t @ np.diag([-1.0, -2.0]) @ np.linalg.inv(t) + np.array([[0.0, 0.0], [1e-9, 0.0]])
    res = stability(ill)
    assert res.stable == is_stable(ill)
    assert res.abscissa_bound > res.spectral_abscissa


def test_accuracy_estimate_is_roundoff_level_for_well_conditioned_models() -> None:
    res = hinf_norm_result(control.tf([1.0, 2.0], [1.0, 0.5, 4.0]))
    assert 0.0 <= res.accuracy_estimate < 1e-13
    assert np.isnan(hinf_norm_result(control.tf([1.0], [1.0, -1.0])).accuracy_estimate)


def test_result_object_is_frozen() -> None:
    res = hinf_norm_result(control.tf([1.0], [1.0, 1.0]))
    assert isinstance(res, HinfNormResult)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.norm = 0.0  # type: ignore[misc]


# ----------------------------------------------------------------------------------------
# input errors
# ----------------------------------------------------------------------------------------


def test_bad_inputs_raise_typed_errors() -> None:
    with pytest.raises(InputError, match="StateSpace"):
        hinf_norm("not a system")
    with pytest.raises(DiscreteTimeError, match="discrete-time"):
        hinf_norm(control.tf([1.0], [1.0, -0.5], 0.1))
    with pytest.raises(DiscreteTimeError, match="discrete-time"):
        hinf_norm(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1))
    with pytest.raises(ImproperWeightError, match="proper"):
        hinf_norm(control.tf([1.0, 0.0, 0.0], [1.0, 1.0]))
    with pytest.raises(InputError, match="non-finite"):
        hinf_norm(control.ss([[-1.0]], [[np.nan]], [[1.0]], [[0.0]]))
    with pytest.raises(InputError, match="tol"):
        hinf_norm(control.tf([1.0], [1.0, 1.0]), tol=0.0)
    with pytest.raises(InputError, match="margin"):
        is_stable(np.eye(2), margin=-1.0)
    with pytest.raises(InputError, match="square"):
        is_stable(np.ones((2, 3)))
    assert issubclass(InputError, ValueError)


def test_fast_block_matches_numpy_block_including_empty_blocks():
    from hinf_lmi._linalg import block

    rng = np.random.default_rng(3)
    for n, k, m in ((3, 2, 1), (4, 0, 2), (0, 2, 3), (1, 1, 0)):
        a, b, c = rng.normal(size=(n, n)), rng.normal(size=(n, k)), rng.normal(size=(n, m))
        d, e, f = rng.normal(size=(k, k)), rng.normal(size=(k, m)), rng.normal(size=(m, m))
        rows = [[a, b, c], [b.T, d, e], [c.T, e.T, f]]
        np.testing.assert_array_equal(block(rows), np.block(rows))
    with pytest.raises(ValueError, match="block of shape"):
        block([[np.ones((2, 2)), np.ones((3, 1))]])


def test_stability_and_norm_equals_the_separate_routines():
    from hinf_lmi.norms import stability_and_norm

    sys = control.ss([[-1.0, 2.0], [0.0, -3.0]], [[1.0], [1.0]], [[1.0, 0.0]], [[0.1]])
    stab, g = stability_and_norm(sys)
    assert stab == stability(sys) and g == hinf_norm(sys)[0]
    unstable = control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]])
    stab, g = stability_and_norm(unstable)
    assert not stab.stable and g == float("inf")


def test_lyapunov_first_gives_the_same_verdict():
    """The verification tries the Lyapunov certificate first: the verdict (stable, certified) and the abscissa are
    those of the default order on isolated, clustered (a weight pole repeated by the controller), ill-conditioned
    and unstable state matrices; only the eigenvector bound is skipped when the Lyapunov matrix decides."""
    from hinf_lmi.norms import stability_and_norm_result

    mats = [np.array([[-1.0, 2.0], [0.0, -3.0]]),
            np.array([[-0.2, 1.0, 0.0], [0.0, -0.2 + 1e-9, 1.0], [0.0, 0.0, -563.0]]),   # clustered pair
            np.array([[-1e-3, 1e4], [0.0, -1e-3]]),                                        # Jordan-like, non-normal
            np.array([[0.5, 0.0], [1.0, -2.0]])]                                           # unstable
    for A in mats:
        n = A.shape[0]
        sys = control.ss(A, np.ones((n, 1)), np.ones((1, n)), np.zeros((1, 1)))
        default, g0 = stability_and_norm_result(sys)
        first, g1 = stability_and_norm_result(sys, lyapunov_first=True)
        assert (first.stable, first.certified, first.spectral_abscissa) == (
            default.stable, default.certified, default.spectral_abscissa)
        assert g1.norm == g0.norm
        if first.certified and first.lyapunov_margin > 0.0:
            assert np.isnan(first.abscissa_bound) or first.abscissa_bound == default.abscissa_bound
