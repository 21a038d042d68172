"""A one-dimensional threshold search shared by the synthesis modules (an internal module of hinf_lmi).

:func:`bisect_threshold` narrows a bracket ``[lo, hi]`` of a monotone test (false at ``lo``, true at ``hi``) by
bisection: the γ at which an LMI certificate starts to hold (:mod:`hinf_lmi.methods.lmi.general`), the robust
analysis' bounded-real level (:mod:`hinf_lmi.robust`), the end of the Riccati conditions' decided failures
(:mod:`hinf_lmi.methods.riccati`).
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["bisect_threshold"]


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
