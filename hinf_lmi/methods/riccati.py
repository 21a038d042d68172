"""H∞ synthesis by the Riccati (Glover–Doyle 1988 / DGKF 1989) route, through SLICOT via slycot.

γ_opt comes from SB10AD's γ-iteration, started from a *finite* upper bound rather than python-control's
1e100 (that huge start costs dozens of wasted bisection steps).  The delivered
controller is the central suboptimal controller of SB10FD at ``γ_b = backoff × γ_opt``, so that both routes of
hinf-lmi deliver comparable controllers; SB10AD's own controller at the optimum (poles at 1e6–1e10 rad/s, see
``tests/data/README.md``) is never returned.  The caller verifies every controller independently.
"""

from __future__ import annotations

import time

import control as ct
import numpy as np

from ..errors import SolverError
from ..norms import hinf_norm, is_stable
from .base import GammaStep, Problem, Solution, SynthesisMethod

__all__ = ["RiccatiMethod", "GAMMA_TOL"]

#: Relative γ tolerance handed to SB10AD's bisection.
GAMMA_TOL = 1e-9
#: The start of SB10AD's γ iteration when no finite bound is known (unstable plant) or the first start failed.
FALLBACK_START = 1e8


def _upper_bound(problem: Problem) -> float:
    """A finite γ known to be feasible when P is stable: the norm of P11 (K = 0), with margin."""
    b = problem.blocks
    if b.n and not is_stable(b.A):
        return FALLBACK_START
    g = hinf_norm(ct.ss(b.A, b.B1, b.C1, b.D11))[0]
    return float(max(2.0 * g, 1e-6)) if np.isfinite(g) else FALLBACK_START


def _slicot_reason(exc: Exception) -> str:
    """What SLICOT reported, never empty: its message (first line, without the routine's documentation) or the
    exception type and INFO code."""
    text = str(exc).strip().splitlines()[0].strip() if str(exc).strip() else ""
    info = getattr(exc, "info", None)
    if not text:
        text = f"{type(exc).__name__} without a message"
    return text if info is None else f"{text} (INFO = {info})"


def _matrices(problem: Problem) -> tuple:
    P = problem.P
    return tuple(np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))


class RiccatiMethod(SynthesisMethod):
    """SLICOT SB10AD (γ_opt from a finite start) and SB10FD (the central controller at γ_b)."""

    name = "riccati"
    backend = "SLICOT"

    def accepts(self, problem: Problem) -> None:
        """Every plant that passes the assumption checks (the Riccati route's scope is the regular problem)."""

    def optimal_gamma(self, problem: Problem) -> GammaStep:
        """γ_opt by SB10AD's γ-iteration.

        Raises
        ------
        SolverError
            SLICOT reports a failure (its INFO code and meaning are in the message).
        """
        from slycot import sb10ad
        from slycot.exceptions import SlycotArithmeticError, SlycotError

        A, B, C, D = _matrices(problem)
        n, m, np_ = A.shape[0], B.shape[1], C.shape[0]
        t0 = time.perf_counter()
        g0 = _upper_bound(problem)
        t1 = time.perf_counter()
        gamma_opt = None
        for start in (g0, FALLBACK_START):
            try:
                out = sb10ad(n, m, np_, problem.ncon, problem.nmeas, start, A, B, C, D, job=1, gtol=GAMMA_TOL)
                gamma_opt = float(out[0])
                break
            except (SlycotArithmeticError, SlycotError, ValueError) as exc:
                err = exc
        if gamma_opt is None:
            raise SolverError(f"SLICOT SB10AD failed from the starts γ = {g0:.6g} and {FALLBACK_START:.3g}: "
                              f"{_slicot_reason(err)}; try method='lmi'")
        t2 = time.perf_counter()
        return GammaStep(gamma_opt=gamma_opt, diagnostics={"gamma_start": g0, "slycot_gamma_est": gamma_opt},
                         timings={"setup": t1 - t0, "gamma_solve": t2 - t1})

    def controller(self, problem: Problem, step: GammaStep, gamma_b: float, variant: str | None = None) -> Solution:
        """The central controller of SB10FD at ``gamma_b``.

        Raises
        ------
        SolverError
            SB10FD fails at ``gamma_b``.
        """
        from slycot import sb10fd
        from slycot.exceptions import SlycotArithmeticError, SlycotError

        A, B, C, D = _matrices(problem)
        n, m, np_ = A.shape[0], B.shape[1], C.shape[0]
        t0 = time.perf_counter()
        try:
            AK, BK, CK, DK, rcond = sb10fd(n, m, np_, problem.ncon, problem.nmeas, gamma_b, A, B, C, D)
        except (SlycotArithmeticError, SlycotError, ValueError) as exc:
            raise SolverError(f"SLICOT SB10FD failed at γ_b = {gamma_b:.6g} (γ_opt = {step.gamma_opt:.6g} from "
                              f"SB10AD): {_slicot_reason(exc)}; SB10AD's γ_opt can lie below what its own "
                              "controller achieves: design with a larger backoff or with method='lmi'") from exc
        diag = {"gamma_b": gamma_b, "rcond": [float(x) for x in np.atleast_1d(rcond)]}
        return Solution(K=(AK, BK, CK, DK), gamma_b=gamma_b, diagnostics=diag,
                        timings={"controller_solve": time.perf_counter() - t0})
