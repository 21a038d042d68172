"""Bandwidth search for mixed-sensitivity weights: scale the crossover of a weight set and bisect on the scale.

The robust counterpart of :func:`weights.tune.tune` asks for the *highest bandwidth* for which an expensive
feasibility test passes (one controller certified over a parameter box, margins and step specs met).  With the
shapes of :class:`weights.tune.SearchSpace` the bandwidth is set by the crossover of ``W1``
(``|S| <= γ/|W1|``) and ``W3``'s crossover is a fixed multiple of it (Skogestad and Postlethwaite, *Multivariable
Feedback Control*, 2nd ed., Sec. 3.4.6 and 9.3.6): multiplying ``w1_crossover`` by a scale ``s`` moves the
whole bandwidth demand by ``s`` and leaves the low- and high-frequency levels alone (:func:`scale_bandwidth`).

A higher bandwidth is a harder demand, so feasibility is taken to be monotone in ``s`` and the largest feasible
scale in ``[lower, upper]`` is located by bisection in ``log s`` (:func:`bisect_bandwidth`): ``upper`` first
(feasible: done), then ``lower`` (infeasible: nothing in the range is), then ``steps`` geometric midpoints, so at
most ``steps + 2`` evaluations and a bracket ``[s_feasible, s_infeasible]`` whose ratio is
``(upper/lower)^(2^-steps)``.  If the test is not monotone the result is still a scale that *was* found feasible
(a lower bound on the best one), never a guess.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from hinf_lmi.errors import HinfLmiError, InputError

__all__ = ["BandwidthSearch", "ScaleTrial", "bisect_bandwidth", "scale_bandwidth"]

#: Most bisection steps accepted (each evaluation of a robust design costs seconds to minutes).
MAX_STEPS = 20


def scale_bandwidth(params: Mapping[str, Any], scale: float, *, w3_follows: bool = True) -> dict:
    """A copy of the weight parameters (see :class:`weights.tune.SearchSpace`) with ``w1_crossover`` times ``scale``.

    With ``w3_follows`` (default) ``W3 = makeweight(w3_dc, w3_ratio * w1_crossover, w3_hf)`` follows (its crossover
    is a multiple of W1's): the whole loop shape moves.  With ``w3_follows=False`` ``w3_ratio`` is divided by
    ``scale`` so that W3's crossover — the roll-off demanded of T, i.e. the robustness to high-frequency
    multiplicative uncertainty — stays where it was and only the performance bandwidth moves.  The DC and
    high-frequency gains and ``W2`` are unchanged.

    Raises
    ------
    InputError
        ``w1_crossover`` missing or not positive, ``w3_ratio`` missing with ``w3_follows=False``, or ``scale`` not
        a positive finite number.

    Examples
    --------
    >>> p = scale_bandwidth({"w1_crossover": 10.0, "w3_ratio": 8.0, "w2": 1e-6}, 0.5)
    >>> p["w1_crossover"], p["w3_ratio"], p["w2"]
    (5.0, 8.0, 1e-06)
    >>> scale_bandwidth({"w1_crossover": 10.0, "w3_ratio": 8.0}, 0.5, w3_follows=False)["w3_ratio"]
    16.0
    """
    if not isinstance(params, Mapping) or "w1_crossover" not in params:
        raise InputError("scale_bandwidth: params must be a mapping with 'w1_crossover' (see SearchSpace)")
    wc = params["w1_crossover"]
    if isinstance(wc, bool) or not isinstance(wc, (int, float)) or not (math.isfinite(wc) and wc > 0):
        raise InputError(f"scale_bandwidth: w1_crossover = {wc!r} must be a positive number (rad/s)")
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not (math.isfinite(scale) and scale > 0):
        raise InputError(f"scale_bandwidth: scale = {scale!r} must be a positive finite number")
    out = dict(params)
    out["w1_crossover"] = float(wc) * float(scale)
    if not w3_follows:
        if "w3_ratio" not in params:
            raise InputError("scale_bandwidth: w3_follows=False needs 'w3_ratio' (W3's crossover / W1's)")
        out["w3_ratio"] = float(params["w3_ratio"]) / float(scale)
    return out


@dataclass(frozen=True)
class ScaleTrial:
    """One evaluation of the search: the scale, whether the test passed, and the evaluator's record."""

    scale: float
    feasible: bool
    record: Mapping


@dataclass(frozen=True)
class BandwidthSearch:
    """Result of :func:`bisect_bandwidth`.

    Attributes
    ----------
    trials : tuple of ScaleTrial
        Every evaluation, in the order made.
    best : int or None
        Index in :attr:`trials` of the largest feasible scale (``None``: no scale tried was feasible).
    bracket : tuple of float
        ``(largest feasible scale, smallest infeasible scale above it)``; ``nan`` for a side not found
        (``(nan, lower)``: even the lower end failed; ``(upper, nan)``: the upper end passed).
    """

    trials: tuple
    best: int | None
    bracket: tuple

    @property
    def feasible(self) -> bool:
        """True when some scale passed."""
        return self.best is not None

    @property
    def scale(self) -> float:
        """The largest feasible scale found (``nan`` if none)."""
        return self.trials[self.best].scale if self.best is not None else math.nan


def bisect_bandwidth(evaluate: Callable[[float], tuple[bool, Mapping]], lower: float, upper: float, steps: int = 3
                     ) -> BandwidthSearch:
    """Largest scale in ``[lower, upper]`` with ``evaluate(scale)`` feasible, by bisection in ``log(scale)``.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(scale) -> (feasible, record)``; a :class:`hinf_lmi.errors.HinfLmiError` it raises counts as
        infeasible, with the record ``{"error": "<type>: <message>"}``.
    lower, upper : float
        The scale range, ``0 < lower <= upper``.
    steps : int
        Bisection steps after the two ends (0 .. :data:`MAX_STEPS`); at most ``steps + 2`` evaluations.

    Returns
    -------
    BandwidthSearch

    Raises
    ------
    InputError
        A bad range, ``steps`` or ``evaluate``, or an evaluator that does not return ``(bool, mapping)``.

    Examples
    --------
    >>> res = bisect_bandwidth(lambda s: (s <= 3.0, {"s": s}), 1.0, 16.0, steps=4)
    >>> round(res.scale, 3), len(res.trials), [round(b, 3) for b in res.bracket]
    (2.828, 6, [2.828, 3.364])
    """
    if not callable(evaluate):
        raise InputError("bisect_bandwidth: evaluate must be a callable scale -> (feasible, record)")
    for name, v in (("lower", lower), ("upper", upper)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise InputError(f"bisect_bandwidth: {name} = {v!r} must be a positive finite number")
    if lower > upper:
        raise InputError(f"bisect_bandwidth: the range [{lower:g}, {upper:g}] is inverted; give lower <= upper")
    if isinstance(steps, bool) or not isinstance(steps, int) or not 0 <= steps <= MAX_STEPS:
        raise InputError(f"bisect_bandwidth: steps = {steps!r} must be an integer in [0, {MAX_STEPS}]")
    trials: list[ScaleTrial] = []

    def run(s: float) -> bool:
        try:
            out = evaluate(float(s))
        except HinfLmiError as exc:
            trials.append(ScaleTrial(float(s), False, {"error": f"{type(exc).__name__}: {exc}"}))
            return False
        if not (isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], Mapping)):
            raise InputError(f"bisect_bandwidth: evaluate({s:g}) returned {type(out).__name__}; it must return "
                             "(feasible, record) with a mapping as record")
        trials.append(ScaleTrial(float(s), bool(out[0]), out[1]))
        return bool(out[0])

    if run(upper):
        return BandwidthSearch(trials=tuple(trials), best=0, bracket=(float(upper), math.nan))
    if lower == upper or not run(lower):
        return BandwidthSearch(trials=tuple(trials), best=None, bracket=(math.nan, float(lower)))
    lo, hi = float(lower), float(upper)
    for _ in range(steps):
        mid = math.sqrt(lo * hi)
        if run(mid):
            lo = mid
        else:
            hi = mid
    best = max((i for i, t in enumerate(trials) if t.feasible), key=lambda i: trials[i].scale)
    return BandwidthSearch(trials=tuple(trials), best=best, bracket=(lo, hi))
