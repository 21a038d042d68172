"""Tests of weights.bandwidth: the log-bisection on the bandwidth scale and the crossover scaling of weight sets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hinf_lmi.errors import InputError, SolverError
from weights import bisect_bandwidth, scale_bandwidth
from weights.tune import build_weights

#: The weights are rational in s: the crossover of |W| = 1 is found by bisection on a log grid to this accuracy.
CROSSOVER_RTOL = 1e-6

PARAMS = {"w1_dc": 8092.0, "w1_crossover": 14.52, "w1_hf": 0.5456, "w3_dc": 0.3904, "w3_ratio": 8.511,
          "w3_hf": 47.83, "w2": 6.523e-07, "order": 1}


def _crossover(W, lo: float, hi: float) -> float:
    """Frequency where |W(jω)| = 1 (monotone W), by bisection in log ω."""
    f = lambda w: abs(complex(np.squeeze(W(1j * w)))) - 1.0  # noqa: E731
    a, b = lo, hi
    assert f(a) * f(b) < 0
    while b / a > 1 + CROSSOVER_RTOL:
        m = math.sqrt(a * b)
        a, b = (m, b) if f(m) * f(a) > 0 else (a, m)
    return math.sqrt(a * b)


@pytest.mark.parametrize("threshold", [1.3, 2.0, 7.9, 15.0])
def test_bisection_brackets_the_threshold(threshold: float) -> None:
    calls = []

    def ev(s):
        calls.append(s)
        return s <= threshold, {"s": s}

    res = bisect_bandwidth(ev, 1.0, 16.0, steps=5)
    assert res.feasible and len(calls) <= 7
    lo, hi = res.bracket
    assert lo <= threshold < hi and hi / lo <= 16.0 ** (2.0 ** -5) * (1 + 1e-12)
    assert res.scale == lo == max(t.scale for t in res.trials if t.feasible)
    assert all(t.feasible == (t.scale <= threshold) for t in res.trials)


def test_bisection_ends() -> None:
    res = bisect_bandwidth(lambda s: (True, {}), 0.5, 4.0, steps=3)
    assert res.feasible and res.scale == 4.0 and len(res.trials) == 1 and math.isnan(res.bracket[1])
    res = bisect_bandwidth(lambda s: (False, {}), 0.5, 4.0, steps=3)
    assert not res.feasible and res.best is None and len(res.trials) == 2 and math.isnan(res.scale)
    assert res.bracket[1] == 0.5


def test_bisection_records_errors_as_infeasible() -> None:
    def ev(s):
        if s > 2.0:
            raise SolverError("no convergence")
        return True, {"s": s}

    res = bisect_bandwidth(ev, 1.0, 4.0, steps=2)
    assert res.trials[0].record == {"error": "SolverError: no convergence"} and not res.trials[0].feasible
    assert res.feasible and res.scale <= 2.0


@pytest.mark.parametrize("kwargs, match", [
    ({"lower": 2.0, "upper": 1.0}, "inverted"), ({"lower": 0.0, "upper": 1.0}, "lower"),
    ({"lower": 1.0, "upper": math.inf}, "upper"), ({"steps": -1}, "steps"), ({"steps": 2.5}, "steps"),
])
def test_bisection_rejects_bad_arguments(kwargs, match) -> None:
    args = {"lower": 1.0, "upper": 2.0, "steps": 1, **kwargs}
    with pytest.raises(InputError, match=match):
        bisect_bandwidth(lambda s: (True, {}), args["lower"], args["upper"], args["steps"])


def test_bisection_rejects_a_bad_evaluator() -> None:
    with pytest.raises(InputError, match="callable"):
        bisect_bandwidth(3, 1.0, 2.0)
    with pytest.raises(InputError, match="must return"):
        bisect_bandwidth(lambda s: True, 1.0, 2.0)


def test_scale_bandwidth_moves_w1_and_optionally_w3() -> None:
    w0 = build_weights(PARAMS)
    c1, c3 = _crossover(w0["W1"], 1e-2, 1e4), _crossover(w0["W3"], 1e-2, 1e5)
    moved = build_weights(scale_bandwidth(PARAMS, 0.25))
    assert _crossover(moved["W1"], 1e-2, 1e4) == pytest.approx(0.25 * c1, rel=10 * CROSSOVER_RTOL)
    assert _crossover(moved["W3"], 1e-2, 1e5) == pytest.approx(0.25 * c3, rel=10 * CROSSOVER_RTOL)
    kept = build_weights(scale_bandwidth(PARAMS, 0.25, w3_follows=False))
    assert _crossover(kept["W1"], 1e-2, 1e4) == pytest.approx(0.25 * c1, rel=10 * CROSSOVER_RTOL)
    assert _crossover(kept["W3"], 1e-2, 1e5) == pytest.approx(c3, rel=10 * CROSSOVER_RTOL)
    # the levels do not move
    for W in ("W1", "W3"):
        for w in (1e-6, 1e7):
            assert abs(complex(np.squeeze(kept[W](1j * w)))) == pytest.approx(
                abs(complex(np.squeeze(w0[W](1j * w)))), rel=1e-3)
    assert scale_bandwidth(PARAMS, 0.25)["w2"] == PARAMS["w2"]


@pytest.mark.parametrize("params, scale", [({"w3_ratio": 1.0}, 1.0), ({"w1_crossover": -1.0}, 1.0),
                                           (PARAMS, 0.0), (PARAMS, math.nan), (PARAMS, True)])
def test_scale_bandwidth_rejects_bad_input(params, scale) -> None:
    with pytest.raises(InputError):
        scale_bandwidth(params, scale)
    with pytest.raises(InputError, match="w3_ratio"):
        scale_bandwidth({"w1_crossover": 1.0}, 0.5, w3_follows=False)
