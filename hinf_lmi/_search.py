"""A one-dimensional threshold search shared by the synthesis modules (an internal module of hinf_lmi).

:func:`bisect_threshold` narrows a bracket ``[lo, hi]`` of a monotone test (false at ``lo``, true at ``hi``) by
bisection: the γ at which an LMI certificate starts to hold (:mod:`hinf_lmi.methods.lmi.general`), the robust
analysis' bounded-real level (:mod:`hinf_lmi.robust`), the end of the Riccati conditions' decided failures
(:mod:`hinf_lmi.methods.riccati`).  :func:`search_upward` first finds such a bracket above a point where the test
fails, by steps and doubling (the Riccati route's check of SB10AD's γ and its search of a verified controller).
:func:`bisect_geometric` refines, by a fixed number of geometric steps, the smallest point at which an attempt
passes (the general LMI route's raised γ_b).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TypeVar

__all__ = ["bisect_geometric", "bisect_threshold", "search_upward"]

T = TypeVar("T")


def bisect_threshold(holds: Callable[[float], bool], lo: float, hi: float, rtol: float) -> tuple[float, int]:
    """Bisection of ``[lo, hi]`` until ``hi − lo ≤ rtol·hi``, keeping ``holds(hi)`` true where it was.

    Parameters
    ----------
    holds : callable
        The test, called only at interior points; taken as monotone (false below the threshold, true above).
    lo, hi : float
        The bracket (``holds(hi)`` is assumed true, ``holds(lo)`` false; neither is evaluated).
    rtol : float
        Relative width at which the bisection stops (> 0).

    Returns
    -------
    (hi, steps) : (float, int)
        The upper end of the final bracket and the number of tests made.

    Examples
    --------
    >>> hi, steps = bisect_threshold(lambda x: x * x >= 2.0, 1.0, 2.0, 1e-12)
    >>> abs(hi - 2.0 ** 0.5) < 1e-11, steps
    (True, 40)
    """
    steps = 0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if holds(mid):
            hi = mid
        else:
            lo = mid
        steps += 1
    return hi, steps


def search_upward(holds: Callable[[float], bool], start: float, factors: tuple[float, ...], doublings: int,
                  rtol: float) -> tuple[float | None, float, int, int]:
    """The threshold of a monotone test above ``start`` (where it is taken to fail): ``holds`` is tried at
    ``start·f`` for ``f`` in ``factors``, then at the last of those doubled up to ``doublings`` times, and the first
    point where it holds is bisected against the last failure (:func:`bisect_threshold`).

    Returns
    -------
    (x, lo, trials, steps) : (float or None, float, int, int)
        The upper end of the final bracket (None when no trial holds), the last point where the test failed, the
        number of trials and of bisection steps.

    Examples
    --------
    >>> x, lo, trials, steps = search_upward(lambda x: x >= 3.0, 1.0, (1.5, 2.0), 4, 1e-9)
    >>> abs(x - 3.0) < 1e-8, lo, trials
    (True, 2.0, 3)
    """
    points = [start * f for f in factors]
    points += [points[-1] * 2.0 ** (k + 1) for k in range(doublings)]
    lo = start
    for count, x in enumerate(points, start=1):
        if holds(x):
            hi, steps = bisect_threshold(holds, lo, x, rtol)
            return hi, lo, count, steps
        lo = x
    return None, lo, len(points), 0


def bisect_geometric(attempt: Callable[[float], T | None], lo: float, hi: float, best: T,
                     steps: int) -> tuple[T, float]:
    """``steps`` geometric bisection steps of ``[lo, hi]``, where the attempt failed at ``lo`` and passed at ``hi``
    with the result ``best``: ``attempt(x)`` returns a result where it passes, None where it fails.

    Returns
    -------
    (result, x) : (object, float)
        The result at the smallest point tried that passed, and that point.

    Examples
    --------
    >>> bisect_geometric(lambda x: x if x >= 3.0 else None, 1.0, 16.0, 16.0, 2)
    (4.0, 4.0)
    """
    for _ in range(steps):
        mid = math.sqrt(lo * hi)
        out = attempt(mid)
        if out is not None:
            best, hi = out, mid
        else:
            lo = mid
    return best, hi
