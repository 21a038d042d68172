"""H∞ synthesis by the Riccati (Glover–Doyle 1988 / DGKF 1989) route, through SLICOT via slycot.

γ_opt comes from SB10AD's γ-iteration, started from a *finite* upper bound rather than python-control's
1e100 (that huge start costs dozens of wasted bisection steps).  SB10AD's γ is not trusted blindly: where the
Glover–Doyle conditions, decided with error margins (:func:`hinf_lmi.lower_bound.riccati_conditions`), fail just
above it by a wide margin, it lies below the optimum (COMPleib EB2; one in 200 badly scaled random problems), and
γ_opt is where those failures end (``diagnostics["gamma_check"]``).  The delivered
controller is the central suboptimal controller of SB10FD at ``γ_b = backoff × γ_opt``, so that both routes of
hinf-lmi deliver comparable controllers; SB10AD's own controller at the optimum (poles at 1e6–1e10 rad/s, see
``tests/data/README.md``) is never returned.  The caller verifies every controller independently.
"""

from __future__ import annotations

import time

import control as ct
import numpy as np

from .._search import bisect_threshold
from ..errors import HinfLmiError, SolverError
from ..lower_bound import riccati_decider
from ..norms import hinf_norm, is_stable
from .base import GammaStep, Problem, Solution, SynthesisMethod

__all__ = ["RiccatiMethod", "GAMMA_TOL"]

#: Relative γ tolerance handed to SB10AD's bisection.
GAMMA_TOL = 1e-9
#: The start of SB10AD's γ iteration when no finite bound is known (unstable plant) or the first start failed.
FALLBACK_START = 1e8
#: SB10AD's γ is checked at γ·(1 + CHECK_RTOL): if the Riccati conditions are decided to fail there clearly (by a
#: wide margin), SB10AD's γ lies below the optimum (its own controller does not achieve it) and γ_opt is searched
#: again.
CHECK_RTOL = 1e-6
#: That search steps γ up by these factors, then doubles it at most CHECK_DOUBLINGS times, until the conditions no
#: longer fail clearly, ...
CHECK_STEPS = (1 + 1e-4, 1 + 1e-3, 1.01, 1.1)
CHECK_DOUBLINGS = 40
#: ... then bisects to this relative width (the returned γ_opt is the upper end).
CHECK_BISECTION_RTOL = 1e-9
#: A failure of the coupling condition ρ(X∞Y∞) < γ² counts as clear when ρ − γ² exceeds this many times its error
#: bound and this fraction of γ².
COUPLING_CLEAR_FACTOR = 1e3
COUPLING_CLEAR_RTOL = 1e-8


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


def _clear_failure(v: dict, g: float) -> bool:
    """Whether a verdict of :func:`hinf_lmi.lower_bound.riccati_conditions` at ``g`` is a failure by a wide margin:
    flagged clear (conditions (ii), (iii)), or the coupling condition (iv) violated by more than
    :data:`COUPLING_CLEAR_FACTOR` times its error bound and :data:`COUPLING_CLEAR_RTOL` of γ²."""
    if v.get("verdict") != "fail":
        return False
    if v.get("clear", False):
        return True
    rho, err = v.get("rho"), v.get("rho_error")
    if rho is None or err is None:
        return False
    return bool(rho - g * g > max(COUPLING_CLEAR_FACTOR * err, COUPLING_CLEAR_RTOL * g * g))


def _checked_gamma(problem: Problem, g_est: float) -> tuple[float, dict]:
    """SB10AD's γ checked by our own decision of the Glover–Doyle conditions (:func:`hinf_lmi.lower_bound
    .riccati_conditions`, decided with error margins): unchanged unless the conditions are decided to fail clearly
    at ``g_est·(1 + CHECK_RTOL)``; then SB10AD's γ lies below the optimum, and γ_opt is the end of the clear
    failures: the first γ above them found (steps of :data:`CHECK_STEPS`, then doubling) where the conditions are
    not decided to fail, bisected against the last failure to :data:`CHECK_BISECTION_RTOL`.  With the record of the
    search."""
    deciders: dict = {}

    def decide(g: float, preconditioned: bool) -> dict:
        # the plant is split, preconditioned and normalised once per basis (None: that failed), then decided at
        # every γ of the search
        if preconditioned not in deciders:
            try:
                deciders[preconditioned] = riccati_decider(problem.P, problem.nmeas, problem.ncon,
                                                           preconditioned=preconditioned)
            except (HinfLmiError, np.linalg.LinAlgError, ValueError):
                deciders[preconditioned] = None
        decider = deciders[preconditioned]
        if decider is None:
            return {"verdict": "undecided"}
        try:
            return decider(g)
        except (np.linalg.LinAlgError, ValueError):
            return {"verdict": "undecided"}

    def fails(g: float) -> bool:
        # decided in the LQR basis first (as the lower bound), then in the plant's.  A failure counts only when it
        # is clear (its margin wide against the first-order error bound) and the other basis does not decide that
        # the conditions hold: just above an optimum X∞ is nearly singular, and failures by a hair (λ_min(Y∞) =
        # −1e-10 on a stiff plant, 3e-5 above its certified optimum) are rounding
        verdicts = [decide(g, True)]
        if verdicts[0]["verdict"] == "pass":
            return False
        verdicts.append(decide(g, False))
        if verdicts[1]["verdict"] == "pass":
            return False
        return any(_clear_failure(v, g) for v in verdicts)

    lo = g_est * (1 + CHECK_RTOL)
    if not fails(lo):
        return g_est, {"refuted": False}
    trials = [lo * f for f in CHECK_STEPS] + [lo * CHECK_STEPS[-1] * 2.0 ** (k + 1) for k in range(CHECK_DOUBLINGS)]
    hi = None
    for g in trials:
        if not fails(g):
            hi = g
            break
        lo = g                      # the last clear failure
    if hi is None:
        return g_est, {"refuted": True, "search": f"the conditions fail up to {lo:.6g}: SB10AD's γ is kept"}
    hi, steps = bisect_threshold(lambda x: not fails(x), lo, hi, CHECK_BISECTION_RTOL)
    return hi, {"refuted": True, "bisection_steps": steps,
                "search": f"SB10AD's γ = {g_est:.10g} lies below the optimum: the Riccati conditions are decided to "
                          f"fail clearly up to γ_opt = {hi:.10g} (bisected to {CHECK_BISECTION_RTOL:g})"}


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
        estimate = gamma_opt
        gamma_opt, check = _checked_gamma(problem, estimate)
        t2 = time.perf_counter()
        return GammaStep(gamma_opt=gamma_opt, diagnostics={"gamma_start": g0, "slycot_gamma_est": estimate,
                                                           "gamma_check": check},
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
