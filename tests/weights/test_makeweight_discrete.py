"""Discrete weights: makeweight(..., Ts=...) with MATLAB semantics (W(1) = dc, W(−1) = hf, |W(e^{jωTs})| = mag)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from hinf_lmi.errors import InputError
from weights.makeweight import makeweight

#: The three constraints hold exactly in exact arithmetic; the Butterworth polynomial and c2d round at ~1e-12.
EXACT_RTOL = 1e-9


@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("dc, crossover, hf, Ts", [(5.0, 0.984, 0.09, 1e-3),           # the paper's W1 at 1 kHz
                                                    (0.01, (50.0, 1.0), 10.0, 1e-2),    # high-pass, near Nyquist
                                                    (100.0, (2.0, 3.0), 0.5, 0.1),
                                                    (8092.0, 14.52, 0.5456, 1e-3)])     # the tuned W1
def test_three_magnitudes(dc, crossover, hf, Ts, order):
    W = makeweight(dc, crossover, hf, order=order, Ts=Ts)
    freq, mag = crossover if isinstance(crossover, tuple) else (crossover, 1.0)
    assert W.dt == Ts
    assert abs(W(1.0)) == pytest.approx(dc, rel=EXACT_RTOL)
    assert abs(W(np.exp(1j * freq * Ts))) == pytest.approx(mag, rel=EXACT_RTOL)
    assert abs(W(-1.0)) == pytest.approx(hf, rel=EXACT_RTOL)
    # near Nyquist (99.9 % of π/Ts) the gain is close to hf, and the gain is monotonic on the unit circle
    th = np.linspace(1e-6, np.pi, 4001)
    g = np.abs(W(np.exp(1j * th)))
    assert abs(g[-2] - hf) <= 0.05 * abs(dc - hf)
    d = np.diff(g)
    assert np.all(d <= 1e-9 * max(dc, hf)) or np.all(d >= -1e-9 * max(dc, hf))
    # stable and minimum phase
    assert np.all(np.abs(W.poles()) < 1)
    assert np.all(np.abs(ct.zeros(W)) < 1)


def test_strictly_proper_low_pass():
    W = makeweight(10.0, (20.0, 1.0), 0.0, Ts=1e-2)
    assert abs(W(-1.0)) <= 1e-12
    assert abs(W(np.exp(20j * 1e-2))) == pytest.approx(1.0, rel=EXACT_RTOL)


def test_continuous_unchanged_without_ts():
    assert makeweight(5, 0.984, 0.09).dt == 0


@pytest.mark.parametrize("Ts, msg", [(0.0, "positive sample time"), (-1e-3, "positive sample time"),
                                     (np.inf, "finite"), (1.0, "below the Nyquist")])
def test_bad_sample_time(Ts, msg):
    with pytest.raises(InputError, match=msg):
        makeweight(5.0, 4.0, 0.09, Ts=Ts)
