"""Input checks shared by the case study's modules (typed errors of :mod:`hinf_lmi.errors`).

:func:`check_finite_tf` guards every transfer function before its state-space realisation: slycot's
realisation of a NaN polynomial does not return.  (The synthesis core has its own copy among its internals;
experiments uses only the public names of :mod:`hinf_lmi`.)

Examples
--------
>>> import control
>>> check_finite_tf(control.tf([1.0], [1.0, 2.0]), "G")
>>> check_finite_tf(control.tf([float("nan")], [1.0, 2.0]), "G")
Traceback (most recent call last):
    ...
hinf_lmi.errors.InputError: G has non-finite coefficients: give finite numbers
"""

from __future__ import annotations

import control
import numpy as np

from hinf_lmi.errors import InputError

__all__ = ["check_finite_tf"]


def check_finite_tf(sys: control.TransferFunction, name: str) -> None:
    """Raise :class:`hinf_lmi.errors.InputError` naming ``name`` if a numerator or denominator coefficient of
    ``sys`` is not finite."""
    for i in range(sys.noutputs):
        for j in range(sys.ninputs):
            if not (np.all(np.isfinite(np.asarray(sys.num[i][j], dtype=float)))
                    and np.all(np.isfinite(np.asarray(sys.den[i][j], dtype=float)))):
                raise InputError(f"{name} has non-finite coefficients: give finite numbers")
