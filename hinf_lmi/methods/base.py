"""The contract every H∞ synthesis method of hinf-lmi fulfils (the registry is :mod:`hinf_lmi.methods`).

A method turns a generalized plant (seed paper §4.4 for ``mixsyn``; any plant for :func:`hinf_lmi.hinfsyn`) into
a controller in three steps, each a small contract in the spirit of cvxpy's reductions:

1. :meth:`SynthesisMethod.accepts` — raise :class:`~hinf_lmi.errors.UnsupportedProblemError` with the reason (and
   the method that does handle the plant) when the plant is outside the method's scope;
2. :meth:`SynthesisMethod.optimal_gamma` — γ_opt, as a :class:`GammaStep` carrying whatever the controller step
   needs (the method's own state, opaque to the caller);
3. :meth:`SynthesisMethod.controller` — a controller at the γ_b the caller computed once
   (:func:`hinf_lmi.synthesis.design_gamma`), as a :class:`Solution`.

The caller (:func:`hinf_lmi.hinfsyn`) applies the loop shift for ``D22 ≠ 0`` before and after, verifies the
controller on the original plant (:mod:`hinf_lmi.verify`), and — when the solution names a ``fallback`` variant
and the controller did not verify — asks the same method for that variant at the same γ_b.  A solution that
revises γ_opt (``Solution.gamma_opt``) moves the requested γ_b with it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..plant import PlantBlocks

__all__ = ["Problem", "GammaStep", "Solution", "SynthesisMethod"]


@dataclass(frozen=True)
class Problem:
    """A synthesis problem as the methods see it.

    Attributes
    ----------
    P : control.StateSpace
        Generalized plant with ``D22 = 0`` (the caller's loop shift).
    nmeas, ncon : int
        Numbers of measurements and controls.
    blocks : PlantBlocks
        The partition of ``P``.
    omega_max : float
        Bandwidth scale of the fast-pole test (rad/s).
    tol : float or None
        Solver tolerance requested by the user (None: the method's default).
    gamma_lower : callable or None
        ``(γ, bases) ↦`` a lower bound on the optimal γ of ``P`` (the caller's :func:`hinf_lmi.lower_bound
        .gamma_lower_bound`, with γ as its hint and ``bases`` as its ``extra_bases``), or None: a method may use it
        to stop searching once its γ_opt is proved near the optimum.
    """

    P: Any
    nmeas: int
    ncon: int
    blocks: PlantBlocks
    omega_max: float
    tol: float | None = None
    gamma_lower: Callable[[float, tuple], float] | None = None


@dataclass(frozen=True)
class GammaStep:
    """γ_opt from :meth:`SynthesisMethod.optimal_gamma`, with the method's state for the controller step."""

    gamma_opt: float
    diagnostics: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    state: Any = None
    #: A well-conditioned state basis ``T`` (``x = T x̃``) of the plant the method found on the way, or None: the
    #: pipeline's lower bound preconditions in it instead of computing its own (any invertible T is valid).
    state_basis: Any = None
    #: Further state bases in which the lower bound tries the Riccati conditions while it leaves a gap (e.g. the
    #: ones balanced on candidate LMI solutions); any invertible T is valid.
    extra_bases: tuple = ()


@dataclass(frozen=True)
class Solution:
    """A controller from :meth:`SynthesisMethod.controller` (before verification).

    Attributes
    ----------
    K : tuple
        ``(AK, BK, CK, DK)`` for the plant the method was given (``D22 = 0``).
    gamma_b : float
        The γ the controller was designed for.
    diagnostics, timings : dict
        The method's diagnostics and timings (seconds) of the controller step.
    fallback : str or None
        A variant of the same method to try at the same γ_b if this controller does not verify.
    gamma_opt : float or None
        A revised γ_opt, or None: the controller step found the method's γ_opt below what its controllers achieve
        and proved this larger one (a verified controller at it); ``gamma_b`` is then scaled by the same factor.
    """

    K: tuple
    gamma_b: float
    diagnostics: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    fallback: str | None = None
    gamma_opt: float | None = None


class SynthesisMethod(ABC):
    """An H∞ synthesis method: scope check, γ_opt, then the controller at a given γ_b."""

    #: Registry name (the ``method=`` argument of :func:`hinf_lmi.hinfsyn`).
    name: str = ""
    #: The software that does the numerical work (named in messages).
    backend: str = ""
    #: Whether the method needs a regular problem (D12 full column rank, D21 full row rank).
    needs_regular: bool = True
    #: Whether ``solver_opts`` (a ``tol``) apply to this method.
    takes_solver_opts: bool = False
    #: The diagnostics key of the message of a fallback variant that raised ``SolverError``.
    fallback_error_key: str = "fallback_error"

    @abstractmethod
    def accepts(self, problem: Problem) -> None:
        """Raise ``UnsupportedProblemError`` (naming the reason and the alternative) if out of scope."""

    @abstractmethod
    def optimal_gamma(self, problem: Problem) -> GammaStep:
        """The optimal γ of the problem."""

    @abstractmethod
    def controller(self, problem: Problem, step: GammaStep, gamma_b: float, variant: str | None = None) -> Solution:
        """A controller at ``gamma_b`` (≥ ``step.gamma_opt``); ``variant`` names a fallback form."""
