"""Tests of weights.magshape: recovery of known weights, stability/minimum phase, the paper's W1 and W3, bounds."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.optimize

from hinf_lmi.errors import InfeasibleError, InputError
from weights import MagshapeResult, magshape, makeweight
from weights.magshape import ZERO_SHIFT, _grid_cuts, _repair_axis_roots

#: Acceptance criterion of the fit: a weight is recovered from its own samples to 0.1 dB.
RECOVERY_DB = 0.1
#: Realisable data are fitted to LP precision: Clarabel's 1e-8 tolerance, bisection stopped at 1e-5 dB.
EXACT_DB = 1e-2
#: Coefficients of a recovered first-order weight (an exact fit to ~1e-6 dB moves them by ~1e-6 relative).
COEF_TOL = 1e-4
#: Hard bounds hold to the LP's feasibility tolerance (scaled rows 1e-8, i.e. ~1e-7 dB), with margin.
BOUND_TOL_DB = 1e-5
#: The error measured on W may exceed the LP's certified bound only by rounding in the spectral factorisation
#: (root finding of polynomials whose roots span up to 10 decades: ~1e-5 relative, i.e. ~1e-4 dB).
FACTOR_TOL_DB = 1e-3
#: A fitted exact notch keeps its zeros within this of +-j (the fit error is ~1e-6 dB; the notch is a double root).
NOTCH_TOL = 1e-3
#: Order-1 fit against a derivative-free minimax search: bisection stops at 1e-5 dB, Nelder-Mead at ~1e-6 dB.
OPTIMALITY_TOL_DB = 1e-4
#: Nested orders: a higher order can do at least as well, up to the bisection resolution.
NESTED_TOL_DB = 1e-3

W1_PAPER = control.tf([0.09, 1.0], [1.0, 0.2])
W3_PAPER = control.tf([2.522], [1.0, 0.23])


def _mag(W: control.TransferFunction, w: np.ndarray) -> np.ndarray:
    jw = 1j * np.asarray(w, dtype=float)
    return np.abs(np.polyval(W.num[0][0], jw) / np.polyval(W.den[0][0], jw))


def _max_err_db(W: control.TransferFunction, w: np.ndarray, mags: np.ndarray) -> float:
    return float(np.max(np.abs(20.0 * np.log10(_mag(W, w) / mags))))


def _assert_stable_minimum_phase(W: control.TransferFunction) -> None:
    assert np.all(np.isfinite(W.num[0][0])) and np.all(np.isfinite(W.den[0][0]))
    assert np.all(W.poles().real < 0.0), f"unstable poles {W.poles()}"
    zeros = W.zeros()
    assert np.all(zeros.real < 0.0), f"non-minimum-phase zeros {zeros}"
    assert np.trim_zeros(W.num[0][0], "f").size <= W.den[0][0].size, "improper weight"


def _random_weight(seed: int, order: int, n_zeros: int) -> control.TransferFunction:
    """Stable minimum-phase weight, poles/zeros log-uniform over 3 decades (0.03..30 rad/s), real or complex."""
    rng = np.random.default_rng(seed)

    def roots(k: int) -> list[complex]:
        out: list[complex] = []
        while len(out) < k:
            r = 10.0 ** rng.uniform(-1.5, 1.5)
            if k - len(out) >= 2 and rng.random() < 0.4:
                zeta = rng.uniform(0.3, 0.9)
                out += [complex(-zeta * r, r * math.sqrt(1 - zeta**2)), complex(-zeta * r, -r * math.sqrt(1 - zeta**2))]
            else:
                out.append(complex(-r, 0.0))
        return out

    return control.zpk(roots(n_zeros), roots(order), 10.0 ** rng.uniform(-1.0, 1.0))


SAMPLES = np.logspace(-3, 3, 50)  # 50 points over 6 decades, 1.5 decades beyond the dynamics


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_recovers_biproper_weight(order: int, seed: int) -> None:
    W = _random_weight(100 * order + seed, order, order)
    mags = _mag(W, SAMPLES)
    fit = magshape(SAMPLES, mags, order)
    assert isinstance(fit, MagshapeResult)
    _assert_stable_minimum_phase(fit.W)
    err = _max_err_db(fit.W, SAMPLES, mags)
    assert err <= RECOVERY_DB
    assert err <= EXACT_DB
    assert fit.max_error_db == pytest.approx(err, abs=1e-9)
    assert fit.W.den[0][0].size - 1 == order
    assert fit.bisection_iterations > 1
    assert fit.moved_zeros == 0


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("order, n_zeros", [(1, 0), (2, 1), (3, 1), (4, 2)])
def test_recovers_strictly_proper_weight(order: int, n_zeros: int, seed: int) -> None:
    W = _random_weight(1000 * order + 10 * n_zeros + seed, order, n_zeros)
    mags = _mag(W, SAMPLES)
    fit = magshape(SAMPLES, mags, order, relative_degree=order - n_zeros)
    _assert_stable_minimum_phase(fit.W)
    assert np.trim_zeros(fit.W.num[0][0], "f").size - 1 == n_zeros
    assert _max_err_db(fit.W, SAMPLES, mags) <= RECOVERY_DB


def test_recovers_makeweight_butterworth() -> None:
    W = makeweight(100.0, (2.0, 1.0), 0.01, order=3)
    mags = _mag(W, SAMPLES)
    fit = magshape(SAMPLES, mags, 3)
    _assert_stable_minimum_phase(fit.W)
    assert _max_err_db(fit.W, SAMPLES, mags) <= EXACT_DB


def test_paper_w1_recovered() -> None:
    w = np.logspace(-3, 2, 30)
    fit = magshape(w, _mag(W1_PAPER, w), 1)
    np.testing.assert_allclose(fit.W.num[0][0], [0.09, 1.0], rtol=COEF_TOL)
    np.testing.assert_allclose(fit.W.den[0][0], [1.0, 0.2], rtol=COEF_TOL)


def test_paper_w3_recovered() -> None:
    w = np.logspace(-3, 2, 30)
    mags = _mag(W3_PAPER, w)
    fit = magshape(w, mags, 1, relative_degree=1)
    np.testing.assert_allclose(fit.W.num[0][0], [2.522], rtol=COEF_TOL)
    np.testing.assert_allclose(fit.W.den[0][0], [1.0, 0.23], rtol=COEF_TOL)
    # a biproper first-order fit must push its zero beyond the data and still match
    fit0 = magshape(w, mags, 1)
    _assert_stable_minimum_phase(fit0.W)
    assert _max_err_db(fit0.W, w, mags) <= EXACT_DB
    assert np.all(np.abs(fit0.W.zeros()) > 10.0 * w.max())


def test_order_zero_is_geometric_mid_level() -> None:
    """The best constant in the log-Chebyshev sense sits halfway (in dB) between the extreme samples."""
    w = np.logspace(-1, 1, 7)
    mags = np.array([1.0, 3.0, 0.5, 2.0, 8.0, 4.0, 1.0])
    fit = magshape(w, mags, 0)
    half_range_db = 10.0 * math.log10(mags.max() / mags.min())
    assert fit.max_error_db == pytest.approx(half_range_db, abs=NESTED_TOL_DB)
    assert float(np.abs(fit.W.num[0][0][0] / fit.W.den[0][0][0])) == pytest.approx(
        math.sqrt(mags.max() * mags.min()), rel=1e-3
    )


@pytest.mark.parametrize("seed", [10, 11])
def test_first_order_fit_is_globally_optimal(seed: int) -> None:
    """Order 1 has two free corners: a grid over (z, p) refined by Nelder-Mead finds the same minimax error."""
    rng = np.random.default_rng(seed)
    w = np.logspace(-2, 2, 30)
    mags = 10.0 ** np.cumsum(rng.normal(0.0, 0.08, w.size))
    fit = magshape(w, mags, 1)
    log_m, jw = 20.0 * np.log10(mags), 1j * w

    def minimax_db(v: np.ndarray) -> float:  # best gain for given (z, p) sits mid-way between the extreme errors
        e = 20.0 * np.log10(np.abs((jw + 10.0 ** v[0]) / (jw + 10.0 ** v[1]))) - log_m
        return float(e.max() - e.min()) / 2.0

    grid = np.linspace(-5.0, 5.0, 81)
    starts = sorted((minimax_db(np.array([z, p])), z, p) for z in grid for p in grid)[:4]
    best = min(
        scipy.optimize.minimize(
            minimax_db, [z, p], method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 2000}
        ).fun
        for _, z, p in starts
    )
    assert fit.max_error_db == pytest.approx(best, abs=OPTIMALITY_TOL_DB)


@pytest.mark.parametrize("seed", [3, 4])
def test_unrealisable_data_stable_minimum_phase_nested(seed: int) -> None:
    """Random-walk magnitudes: every fit is stable and minimum phase, and errors do not grow with the order."""
    rng = np.random.default_rng(seed)
    w = np.logspace(-2, 4, 40)
    mags = 10.0 ** np.cumsum(rng.normal(0.0, 0.1, w.size))
    errors = []
    for order in range(0, 5):
        fit = magshape(w, mags, order)
        _assert_stable_minimum_phase(fit.W)
        assert fit.max_error_db <= fit.lp_error_db + FACTOR_TOL_DB
        errors.append(fit.max_error_db)
    assert all(b <= a + NESTED_TOL_DB for a, b in zip(errors, errors[1:]))
    assert errors[-1] < errors[0]


def test_bounds_respected() -> None:
    w = np.logspace(-2, 2, 30)
    mags = _mag(control.tf([1.0, 2.0], [1.0, 0.1]), w) * 10.0 ** (0.05 * np.sin(3.0 * np.log(w)))
    free = magshape(w, mags, 1)
    upper = [(0.01, 15.0), (1.0, 1.9)]
    lower = [(100.0, 1.02)]
    # the bounds are active: the unconstrained fit breaks each of them
    assert float(_mag(free.W, np.array([0.01]))[0]) > 15.0
    assert float(_mag(free.W, np.array([1.0]))[0]) > 1.9
    assert float(_mag(free.W, np.array([100.0]))[0]) < 1.02
    fit = magshape(w, mags, 1, upper=upper, lower=lower)
    _assert_stable_minimum_phase(fit.W)
    for f, ub in upper:
        assert 20.0 * math.log10(float(_mag(fit.W, np.array([f]))[0]) / ub) <= BOUND_TOL_DB
    for f, lb in lower:
        assert 20.0 * math.log10(lb / float(_mag(fit.W, np.array([f]))[0])) <= BOUND_TOL_DB
    assert fit.upper_violation_db <= BOUND_TOL_DB and fit.lower_violation_db <= BOUND_TOL_DB
    assert fit.max_error_db >= free.max_error_db - NESTED_TOL_DB  # constraints cannot improve the fit
    assert free.upper_violation_db == -math.inf


def test_contradicting_bounds() -> None:
    w = np.logspace(-1, 1, 10)
    with pytest.raises(InfeasibleError, match="bounds"):
        magshape(w, np.ones(10), 1, upper=[(1.0, 1.0)], lower=[(1.0, 2.0)])


def test_notch_fitted_minimum_phase() -> None:
    """An exact notch (zeros on the imaginary axis) is fitted with zeros just inside the left half-plane."""
    notch = control.tf([1.0, 0.0, 1.0], [1.0, 0.5, 1.0])
    w = np.logspace(-1, 1, 40)  # even count: 1 rad/s itself is not sampled
    mags = _mag(notch, w)
    fit = magshape(w, mags, 2)
    _assert_stable_minimum_phase(fit.W)
    np.testing.assert_allclose(np.sort_complex(fit.W.zeros()), [-0.0 - 1.0j, -0.0 + 1.0j], atol=NOTCH_TOL)
    assert _max_err_db(fit.W, w, mags) <= RECOVERY_DB


def test_axis_roots_repaired_and_counted() -> None:
    """Roots of N(-s^2) on the imaginary axis are moved into the LHP (damping >= ZERO_SHIFT) and counted."""
    # an exact double root of N(x) at x = 1: zeros at +-j
    xr, moved = _repair_axis_roots(np.array([1.0 + 0j, 1.0 - 0j]), x_min=1e-6)
    zeros = -np.sqrt(-xr)
    assert moved == 2
    assert np.all(zeros.real < 0.0)
    np.testing.assert_allclose(np.abs(zeros), 1.0, rtol=1e-10)
    np.testing.assert_allclose(-zeros.real / np.abs(zeros), ZERO_SHIFT, rtol=1e-6)
    # split roots 0.9 and 1.1 (N < 0 between): a conjugate pair, |N| unchanged away from x = 1 to second order
    xr, moved = _repair_axis_roots(np.array([0.9 + 0j, 1.1 + 0j, -3.0 + 0j]), x_min=1e-6)
    assert moved == 2 and np.all((-np.sqrt(-xr)).real < 0.0)
    x_far = 30.0
    before = abs((x_far - 0.9) * (x_far - 1.1) * (x_far + 3.0))
    after = abs(np.prod(x_far - xr))
    assert after == pytest.approx(before, rel=1e-3)
    # N(0) = 0 (a zero at s = 0) and a lone root: moved and reflected
    xr, moved = _repair_axis_roots(np.array([0.0 + 0j, 4.0 + 0j]), x_min=1e-6)
    assert moved == 2 and np.all((-np.sqrt(-xr)).real < 0.0)
    assert np.any(np.isclose(xr, -4.0))


def test_grid_cut_where_numerator_dips() -> None:
    """Two distinct real positive roots of N mean N < 0 between them: both and their midpoint become grid cuts."""
    a = np.poly([4.0, 1.0])[::-1]  # N(x) = (x - 1)(x - 4), ascending coefficients
    np.testing.assert_allclose(_grid_cuts(a, np.array([1.0, 1.0]), 1e-6, 1e6), [1.0, 2.0, 4.0], rtol=1e-12)
    a_double = np.poly([1.0, 1.0])[::-1]  # an exact notch: no cut
    assert _grid_cuts(a_double, np.array([1.0, 1.0]), 1e-6, 1e6).size == 0
    assert _grid_cuts(a, np.array([1.0, 1.0]), 1e-6, 0.5).size == 0  # beyond the grid: left to the factorisation
    b = np.poly([9.0, 16.0])[::-1]  # D < 0 between 9 and 16: cuts
    np.testing.assert_allclose(_grid_cuts(np.array([1.0]), b, 1e-6, 1e6), [9.0, 12.0, 16.0], rtol=1e-12)


W_OK = np.logspace(-1, 1, 5)
M_OK = np.ones(5)


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        ((W_OK, [1, 1, 0, 1, 1], 1), {}, "mags"),
        ((W_OK, [1, 1, -2, 1, 1], 1), {}, "mags"),
        ((W_OK, [1, 1, math.nan, 1, 1], 1), {}, "mags"),
        (([0.1, 0.0, 1, 2, 3], M_OK, 1), {}, "freqs"),
        (([0.1, math.inf, 1, 2, 3], M_OK, 1), {}, "freqs"),
        (([0.1, math.nan, 1, 2, 3], M_OK, 1), {}, "freqs"),
        ((W_OK, M_OK[:4], 1), {}, "same length"),
        (([], [], 1), {}, "freqs"),
        ((W_OK, M_OK, -1), {}, "order"),
        ((W_OK, M_OK, 1.5), {}, "order"),
        ((W_OK, M_OK, 2), {"relative_degree": 3}, "relative_degree"),
        ((W_OK, M_OK, 2), {"relative_degree": -1}, "relative_degree"),
        ((W_OK, M_OK, 1), {"upper": [(1.0, -1.0)]}, "upper magnitudes"),
        ((W_OK, M_OK, 1), {"lower": [(math.nan, 1.0)]}, "lower frequencies"),
        ((W_OK, M_OK, 1), {"upper": [(1.0, 2.0, 3.0)]}, "upper"),
        ((W_OK, ["a"] * 5, 1), {}, "mags"),
    ],
)
def test_bad_input(args: tuple, kwargs: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        magshape(*args, **kwargs)
