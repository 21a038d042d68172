"""Tests of weights.makeweight: MATLAB semantics, the Butterworth closed form, the paper's W1, input checks."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from hinf_lmi.errors import InputError
from weights import makeweight

#: The three defining magnitudes are met by a closed form: only rounding errors of a few flops remain.
MAG_TOL = 1e-10
#: Coefficients of the closed form against the textbook first-order formula (same arithmetic, reordered).
COEF_TOL = 1e-12
#: Published coefficients are rounded to 3 significant digits (seed paper Sec. 4.4, MATLAB documentation example).
PRINTED_TOL = 1e-3

# (dc_gain, (freq, mag), hf_gain): low-pass and high-pass profiles, one of them strictly proper
PROFILES = [
    (5.0, (2.0, 1.5), 0.1),  # low-pass
    (0.01, (3.0, 0.5), 20.0),  # high-pass
    (100.0, (0.05, 1.0), 0.5),  # low-pass, crossover well below the corner
    (10.0, (3.0, 2.0), 0.0),  # strictly proper low-pass
]


def _dc(W: control.TransferFunction) -> float:
    return float(np.polyval(W.num[0][0], 0.0) / np.polyval(W.den[0][0], 0.0))


def _hf(W: control.TransferFunction) -> float:
    num, den = np.trim_zeros(W.num[0][0], "f"), np.trim_zeros(W.den[0][0], "f")
    if num.size < den.size:
        return 0.0
    assert num.size == den.size, "a weight must be proper"
    return float(num[0] / den[0])


def _mag(W: control.TransferFunction, w: float | np.ndarray) -> np.ndarray:
    jw = 1j * np.asarray(w, dtype=float)
    return np.abs(np.polyval(W.num[0][0], jw) / np.polyval(W.den[0][0], jw))


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("dc, crossover, hf", PROFILES)
def test_three_defining_magnitudes(dc: float, crossover: tuple[float, float], hf: float, order: int) -> None:
    W = makeweight(dc, crossover, hf, order=order)
    freq, mag = crossover
    assert _dc(W) == pytest.approx(dc, rel=MAG_TOL)
    assert _hf(W) == pytest.approx(hf, rel=MAG_TOL, abs=0.0)
    assert float(_mag(W, freq)) == pytest.approx(mag, rel=MAG_TOL)
    assert W.den[0][0].size - 1 == order


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("dc, crossover, hf", PROFILES)
def test_stable_minimum_phase_and_monotonic(dc: float, crossover: tuple[float, float], hf: float, order: int) -> None:
    W = makeweight(dc, crossover, hf, order=order)
    assert np.all(W.poles().real < 0.0)
    assert np.all(W.zeros().real < 0.0)
    mags = _mag(W, np.logspace(-4, 4, 801))
    steps = np.diff(mags) * (1.0 if dc < hf else -1.0)  # >= 0 for a monotonic profile
    assert np.all(steps >= -MAG_TOL * mags[1:])  # flat asymptotes: rounding-level wiggles only


@pytest.mark.parametrize("order", [1, 2, 3, 4])
@pytest.mark.parametrize("dc, crossover, hf", PROFILES)
def test_butterworth_closed_form(dc: float, crossover: tuple[float, float], hf: float, order: int) -> None:
    """|W|^2 = (dc^2 + hf^2 r^2n)/(1 + r^2n), r = w/w0; poles on a circle at Butterworth angles."""
    W = makeweight(dc, crossover, hf, order=order)
    freq, mag = crossover
    w0 = freq * ((mag**2 - hf**2) / (dc**2 - mag**2)) ** (1.0 / (2 * order))
    w = np.logspace(-3, 3, 61)
    r = (w / w0) ** (2 * order)
    expected = np.sqrt((dc**2 + hf**2 * r) / (1.0 + r))
    np.testing.assert_allclose(_mag(W, w), expected, rtol=MAG_TOL)
    poles = W.poles()
    np.testing.assert_allclose(np.abs(poles), w0, rtol=MAG_TOL)
    k = np.arange(1, order + 1)
    angles = np.sort(np.angle(np.exp(1j * np.pi * (2 * k + order - 1) / (2 * order))))
    np.testing.assert_allclose(np.sort(np.angle(poles)), angles, atol=MAG_TOL)


@pytest.mark.parametrize("dc, crossover, hf", PROFILES)
def test_first_order_is_textbook_formula(dc: float, crossover: tuple[float, float], hf: float) -> None:
    """W = (hf s + wc' dc)/(s + wc') with wc' chosen so that |W(j freq)| = mag."""
    freq, mag = crossover
    wc = freq * math.sqrt((mag**2 - hf**2) / (dc**2 - mag**2))
    W = makeweight(dc, crossover, hf)
    num = np.trim_zeros(W.num[0][0], "f")
    expected_num = [hf, wc * dc] if hf > 0.0 else [wc * dc]
    np.testing.assert_allclose(num, expected_num, rtol=COEF_TOL)
    np.testing.assert_allclose(W.den[0][0], [1.0, wc], rtol=COEF_TOL)


def test_paper_w1() -> None:
    """makeweight(5, 0.984, 0.09) is the seed paper's W1 = (0.09 s + 1)/(s + 0.2) (crossover |W1(j 0.984)| = 1)."""
    W = makeweight(5, 0.984, 0.09)
    np.testing.assert_allclose(W.num[0][0], [0.09, 1.0], rtol=PRINTED_TOL)
    np.testing.assert_allclose(W.den[0][0], [1.0, 0.2], rtol=PRINTED_TOL)
    # the paper's rounded W1 indeed crosses 1 at 0.984 rad/s, to its rounding
    paper = control.tf([0.09, 1.0], [1.0, 0.2])
    assert float(_mag(paper, 0.984)) == pytest.approx(1.0, rel=PRINTED_TOL)
    # the scalar crossover means (freq, 1): both spellings give the same weight
    W_pair = makeweight(5, (0.984, 1.0), 0.09)
    np.testing.assert_array_equal(W_pair.num[0][0], W.num[0][0])
    np.testing.assert_array_equal(W_pair.den[0][0], W.den[0][0])


def test_matlab_documentation_example() -> None:
    """MathWorks: makeweight(100, 10, 0.1) is (0.1 s + 9.95)/(s + 0.0995)."""
    W = makeweight(100, 10, 0.1)
    np.testing.assert_allclose(W.num[0][0], [0.1, 9.95], rtol=PRINTED_TOL)
    np.testing.assert_allclose(W.den[0][0], [1.0, 0.0995], rtol=PRINTED_TOL)


def test_higher_order_is_steeper() -> None:
    """At a frequency past the crossover, a higher order is closer to the high-frequency gain."""
    mags = [float(_mag(makeweight(100.0, 1.0, 0.01, order=n), 10.0)) for n in (1, 2, 3)]
    assert mags[0] > mags[1] > mags[2] > 0.01


def test_numpy_scalars_accepted() -> None:
    W = makeweight(np.float64(5.0), np.array([0.984, 1.0]), np.float32(0.09), order=np.int64(2))
    assert _dc(W) == pytest.approx(5.0, rel=MAG_TOL)


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        ((0.0, 1.0, 0.1), {}, "dc_gain"),
        ((-5.0, 1.0, 0.1), {}, "dc_gain"),
        ((math.inf, 1.0, 0.1), {}, "dc_gain"),
        ((math.nan, 1.0, 0.1), {}, "dc_gain"),
        (("5", 1.0, 0.1), {}, "dc_gain"),
        ((5.0, 1.0, -0.1), {}, "hf_gain"),
        ((5.0, 1.0, math.nan), {}, "hf_gain"),
        ((5.0, 1.0, 5.0), {}, "dc_gain == hf_gain"),
        ((5.0, 0.0, 0.1), {}, "crossover frequency"),
        ((5.0, -1.0, 0.1), {}, "crossover frequency"),
        ((5.0, (1.0, 0.0), 0.1), {}, "crossover magnitude"),
        ((5.0, (1.0, 2.0, 3.0), 0.1), {}, "crossover"),
        ((5.0, "fast", 0.1), {}, "crossover"),
        ((5.0, (1.0, 6.0), 0.1), {}, "strictly between"),  # mag above both gains
        ((5.0, (1.0, 0.05), 0.1), {}, "strictly between"),  # mag below both gains
        ((0.1, (1.0, 0.1), 5.0), {}, "strictly between"),  # mag equal to a gain
        ((0.1, (1.0, 1.0), 0.0), {}, "hf_gain = 0 needs dc_gain > mag"),  # hf = 0 only for a low-pass
        ((5.0, 1.0, 0.1), {"order": 0}, "order"),
        ((5.0, 1.0, 0.1), {"order": 1.5}, "order"),
        ((5.0, 1.0, 0.1), {"order": True}, "order"),
    ],
)
def test_bad_input(args: tuple, kwargs: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        makeweight(*args, **kwargs)
