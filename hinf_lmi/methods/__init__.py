"""The registry of H∞ synthesis methods (one module each; the contract is :mod:`hinf_lmi.methods.base`).

``METHODS`` maps the ``method=`` names of :func:`hinf_lmi.hinfsyn` and :func:`hinf_lmi.mixsyn` to the method
objects, in the spirit of scipy's ``solve_ivp`` ``METHODS`` and cvxpy's solver registry.  A new method is one
module implementing :class:`~hinf_lmi.methods.base.SynthesisMethod` plus one line here; the command line, the
sweeps and the comparisons list their choices from :func:`method_names`.

Examples
--------
>>> from hinf_lmi.methods import METHODS, method_names
>>> method_names()
('lmi', 'riccati')
>>> METHODS["lmi"].takes_solver_opts
True
"""

from __future__ import annotations

from ..errors import InputError
from .base import GammaStep, Problem, Solution, SynthesisMethod
from .lmi import LmiMethod
from .riccati import RiccatiMethod

__all__ = ["METHODS", "GammaStep", "Problem", "Solution", "SynthesisMethod", "get_method", "method_names"]

#: Registry name → method.  Order: the default method first.
METHODS: dict[str, SynthesisMethod] = {
    "lmi": LmiMethod(),
    "riccati": RiccatiMethod(),
}


def method_names() -> tuple[str, ...]:
    """The registered method names, the default first."""
    return tuple(METHODS)


def get_method(name: object) -> SynthesisMethod:
    """The method registered under ``name``.

    Raises
    ------
    InputError
        ``name`` is not a registered method (the message lists them).
    """
    if not isinstance(name, str) or name not in METHODS:
        raise InputError(f"method must be one of {method_names()}, got {name!r}")
    return METHODS[name]
