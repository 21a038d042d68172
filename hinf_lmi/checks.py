"""Input checks of transfer-function models, shared by every entry point of hinf-lmi.

A transfer function reaches a state-space realisation (slycot's TB04AD/TD04AD through python-control) before any
computation; a NaN coefficient makes that realisation loop for ever, a coefficient of 1e300 makes SLICOT fail with
its raw documentation as the message, and a polynomial of degree 200 gives a realisation whose conditioning hides
every result.  These checks run first and raise one typed error naming the model and the fix.  The limits are
module constants; a larger model is given as a ``control.StateSpace`` (which needs no polynomial conversion).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._linalg import trim_leading_zeros
from .errors import InputError

__all__ = ["MAX_TF_DEGREE", "MAX_COEFFICIENT", "check_tf", "check_finite_tf"]

#: Largest polynomial degree of a transfer-function entry: realisations of higher-degree polynomials lose every
#: digit (Kalman's companion forms), and the synthesis routes are validated up to 60 states.
MAX_TF_DEGREE = 60
#: Largest coefficient magnitude after dividing by the denominator's leading coefficient: beyond it the
#: realisation (and every product of two coefficients) overflows double precision.
MAX_COEFFICIENT = 1e150


def _entries(sys: Any) -> list[tuple[int, int, np.ndarray, np.ndarray]]:
    return [(i, j, np.atleast_1d(np.asarray(sys.num[i][j])), np.atleast_1d(np.asarray(sys.den[i][j])))
            for i in range(sys.noutputs) for j in range(sys.ninputs)]


def check_finite_tf(sys: Any, name: str) -> None:
    """Raise :class:`InputError` naming ``name`` if a numerator or denominator coefficient is not finite.

    Call it before any state-space conversion: slycot's realisation of a NaN polynomial does not return.

    Examples
    --------
    >>> import control as ct
    >>> check_finite_tf(ct.tf([float("nan")], [1, 1]), "G")
    Traceback (most recent call last):
    ...
    hinf_lmi.errors.InputError: G has non-finite coefficients: give finite numbers
    """
    for _i, _j, num, den in _entries(sys):
        if not (np.isfinite(num.astype(float)).all() and np.isfinite(den.astype(float)).all()):
            raise InputError(f"{name} has non-finite coefficients: give finite numbers")


def check_tf(sys: Any, name: str) -> None:
    """All the checks a transfer function needs before it is realised.

    Finite coefficients (:func:`check_finite_tf`), numbers rather than booleans, a non-zero denominator, degree at
    most :data:`MAX_TF_DEGREE` and coefficients (relative to the denominator's leading one) at most
    :data:`MAX_COEFFICIENT` in magnitude.

    Raises
    ------
    InputError
        Naming the model, the entry and the limit.

    Examples
    --------
    >>> import control as ct
    >>> check_tf(ct.tf([1], [1, 2, 1]), "G")
    >>> check_tf(ct.tf([1e300], [1, 1]), "G")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    hinf_lmi.errors.InputError: G's state-space realisation overflows: ... rescale G ...
    """
    check_finite_tf(sys, name)
    for i, j, num, den in _entries(sys):
        where = f"{name}" if sys.noutputs == sys.ninputs == 1 else f"{name}[{i}][{j}]"
        if num.dtype == bool or den.dtype == bool:
            raise InputError(f"{where} has boolean coefficients: give numbers")
        num = trim_leading_zeros(num.astype(float))
        den = trim_leading_zeros(den.astype(float))
        if den.size == 0:
            raise InputError(f"{where} has a zero denominator: give a valid transfer function")
        degree = max(num.size, den.size) - 1
        if degree > MAX_TF_DEGREE:
            raise InputError(
                f"{where} has polynomial degree {degree}, above the limit of {MAX_TF_DEGREE}: give the model as a "
                "control.StateSpace (a balanced or modal realisation), which needs no polynomial conversion")
        big = float(max(np.max(np.abs(num)) if num.size else 0.0, np.max(np.abs(den)))) / abs(float(den[0]))
        if big > MAX_COEFFICIENT:
            raise InputError(
                f"{where}'s state-space realisation overflows: its coefficients span too many orders of magnitude "
                f"for floating point; rescale {name} (change the time, force or length units)")
