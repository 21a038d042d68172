"""H∞ synthesis by the Riccati (Glover–Doyle 1988 / DGKF 1989) route, through SLICOT via slycot.

γ_opt comes from SB10AD's γ-iteration, started from a *finite* upper bound rather than python-control's
1e100 (that huge start costs dozens of wasted bisection steps).  SB10AD's γ is not trusted blindly: where the
Glover–Doyle conditions, decided with error margins (:func:`hinf_lmi.lower_bound.riccati_conditions`), fail just
above it by a wide margin, it lies below the optimum (COMPleib EB2; one in 200 badly scaled random problems), and
γ_opt is where those failures end (``diagnostics["gamma_check"]``).  The delivered
controller is the central suboptimal controller of SB10FD at ``γ_b = backoff × γ_opt``, so that both routes of
hinf-lmi deliver comparable controllers; SB10AD's own controller at the optimum (poles at 1e6–1e10 rad/s, see
``tests/data/README.md``) is never returned.  The caller verifies every controller independently.

Where SB10FD fails at γ_b, or its controller does not verify (the caller's fallback ``"gamma-search"``), γ_opt
lies below what SB10FD's controllers achieve although the conditions could not refute it (COMPleib EB1, whose
Riccati solutions have error bounds of 1e14; EB5): γ is then searched upward — the smallest γ at which SB10FD's
controller at γ is certified stable with norm ≤ γ (:func:`hinf_lmi.verify.verify_controller`), by steps, doubling
and bisection, as MATLAB's ``hinfsyn`` bisects on the existence of its controller.  That γ is a certified upper
bound of the optimum and becomes γ_opt (``Solution.gamma_opt``, ``diagnostics["gamma_search"]``); the controller is
SB10FD's at the same backoff above it.
"""

from __future__ import annotations

import time

import control as ct
import numpy as np

from .._search import search_upward
from ..errors import HinfLmiError, SolverError
from ..lower_bound import riccati_decider
from ..norms import hinf_norm, is_stable
from ..verify import verify_controller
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
#: The upward search of the smallest γ whose SB10FD controller verifies: steps above γ_opt by these factors, then
#: at most SEARCH_DOUBLINGS doublings, then bisection to SEARCH_RTOL (the returned γ is the upper end, verified).
SEARCH_STEPS = (1 + 1e-4, 1 + 1e-3, 1.01, 1.1)
SEARCH_DOUBLINGS = 30
SEARCH_RTOL = 1e-6
#: The fallback variant of a Riccati design that did not verify.
GAMMA_SEARCH = "gamma-search"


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

    start = g_est * (1 + CHECK_RTOL)
    if not fails(start):
        return g_est, {"refuted": False}
    hi, lo, _, steps = search_upward(lambda x: not fails(x), start, CHECK_STEPS, CHECK_DOUBLINGS,
                                     CHECK_BISECTION_RTOL)
    if hi is None:
        return g_est, {"refuted": True, "search": f"the conditions fail up to {lo:.6g}: SB10AD's γ is kept"}
    return hi, {"refuted": True, "bisection_steps": steps,
                "search": f"SB10AD's γ = {g_est:.10g} lies below the optimum: the Riccati conditions are decided to "
                          f"fail clearly up to γ_opt = {hi:.10g} (bisected to {CHECK_BISECTION_RTOL:g})"}


def _sb10fd(problem: Problem, gamma: float) -> tuple:
    """SB10FD's central controller ``(AK, BK, CK, DK)`` at ``gamma`` and its reciprocal condition numbers (raises
    SLICOT's exceptions)."""
    from slycot import sb10fd

    A, B, C, D = _matrices(problem)
    n, m, np_ = A.shape[0], B.shape[1], C.shape[0]
    AK, BK, CK, DK, rcond = sb10fd(n, m, np_, problem.ncon, problem.nmeas, gamma, A, B, C, D)
    return (AK, BK, CK, DK), [float(x) for x in np.atleast_1d(rcond)]


def _verified_at(problem: Problem, gamma: float) -> bool:
    """Whether SB10FD's controller at ``gamma`` exists and is verified: closed loop certified stable, norm ≤ γ (up
    to ``GAMMA_VERIFY_RTOL``).  Fast controller poles do not matter here (they are judged on the delivered one)."""
    from slycot.exceptions import SlycotArithmeticError, SlycotError

    try:
        K, _ = _sb10fd(problem, gamma)
    except (SlycotArithmeticError, SlycotError, ValueError, np.linalg.LinAlgError):
        return False
    try:
        ver = verify_controller(problem.P, problem.nmeas, problem.ncon, K, gamma, problem.omega_max)
    except (HinfLmiError, np.linalg.LinAlgError, ValueError):
        return False
    return bool(ver.stable and ver.certified and ver.gamma <= ver.bound)


def _searched_gamma(problem: Problem, gamma_opt: float) -> tuple[float | None, dict]:
    """The smallest γ above ``gamma_opt`` whose SB10FD controller is verified (:func:`_verified_at`): steps of
    :data:`SEARCH_STEPS`, then doubling, then bisection against the last failure to :data:`SEARCH_RTOL`.  None when
    no γ up to the last doubling is verified.  With the record of the search."""
    hi, lo, count, steps = search_upward(lambda x: _verified_at(problem, x), gamma_opt, SEARCH_STEPS,
                                         SEARCH_DOUBLINGS, SEARCH_RTOL)
    if hi is None:
        return None, {"from": gamma_opt, "trials": count,
                      "search": f"no SB10FD controller verified at any γ from {gamma_opt * SEARCH_STEPS[0]:.6g} to "
                                f"{lo:.6g}"}
    return hi, {"from": gamma_opt, "gamma": hi, "trials": count, "bisection_steps": steps,
                "search": f"no SB10FD controller verified at γ ≤ {lo:.10g}; the smallest γ whose controller is "
                          f"certified stable with norm ≤ γ is {hi:.10g} (bisected to {SEARCH_RTOL:g}): it is γ_opt"}


class _Sb10fdFailure(SolverError):
    """SB10FD failed at the γ_b asked for: the message adds the remedies to what failed (``failure``)."""

    def __init__(self, failure: str):
        self.failure = failure
        super().__init__(f"{failure}; γ_opt can lie below what SB10FD's controllers achieve: design with a larger "
                         "backoff or with method='lmi'")


def _matrices(problem: Problem) -> tuple:
    P = problem.P
    return tuple(np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))


class RiccatiMethod(SynthesisMethod):
    """SLICOT SB10AD (γ_opt from a finite start) and SB10FD (the central controller at γ_b)."""

    name = "riccati"
    backend = "SLICOT"
    fallback_error_key = "gamma_search_error"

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

    def central_controller(self, problem: Problem, gamma_b: float, gamma_opt: float) -> Solution:
        """SB10FD's central controller at ``gamma_b`` as it is, without the γ search (``gamma_opt`` names the
        optimum it was designed above, in messages).

        Raises
        ------
        SolverError
            SB10FD fails at ``gamma_b``.
        """
        from slycot.exceptions import SlycotArithmeticError, SlycotError

        t0 = time.perf_counter()
        try:
            K, rcond = _sb10fd(problem, gamma_b)
        except (SlycotArithmeticError, SlycotError, ValueError) as exc:
            raise _Sb10fdFailure(f"SLICOT SB10FD failed at γ_b = {gamma_b:.6g} (γ_opt = {gamma_opt:.6g}): "
                                 f"{_slicot_reason(exc)}") from exc
        return Solution(K=K, gamma_b=gamma_b, diagnostics={"gamma_b": gamma_b, "rcond": rcond},
                        timings={"controller_solve": time.perf_counter() - t0}, fallback=GAMMA_SEARCH)

    def controller(self, problem: Problem, step: GammaStep, gamma_b: float, variant: str | None = None) -> Solution:
        """The central controller of SB10FD at ``gamma_b`` (:meth:`central_controller`), naming the upward γ
        search as its fallback; the search itself (``variant="gamma-search"``, or when SB10FD fails at
        ``gamma_b``), whose Solution carries the revised γ_opt and SB10FD's controller at ``gamma_b`` scaled by
        the same factor.

        Raises
        ------
        SolverError
            SB10FD fails at ``gamma_b`` and no γ of the search gives a verified controller; or the search is asked
            for although SB10FD's controller at ``gamma_b`` is stable within ``gamma_b`` (rejected for its fast
            poles, which a larger γ does not cure).
        """
        t0 = time.perf_counter()
        failure = None
        if variant is None:
            try:
                return self.central_controller(problem, gamma_b, step.gamma_opt)
            except _Sb10fdFailure as exc:
                failure = exc.failure
        elif variant != GAMMA_SEARCH:
            raise ValueError(f"unknown Riccati controller variant {variant!r}: the only one is {GAMMA_SEARCH!r}")
        elif _verified_at(problem, gamma_b):
            # rejected for what a larger γ does not cure (its fast poles): γ_opt stands
            raise SolverError(f"no γ search: SB10FD's controller at γ_b = {gamma_b:.6g} is certified stable with "
                              "norm ≤ γ_b, so γ_opt is not below what it achieves")
        g_new, record = _searched_gamma(problem, step.gamma_opt)
        if failure is not None:
            record["sb10fd_error"] = failure
        if g_new is None:
            head = failure if failure is not None else f"SB10FD's controller at γ_b = {gamma_b:.6g} did not verify"
            raise SolverError(f"{head}; then {record['search']}: design with method='lmi'")
        sol = self.central_controller(problem, gamma_b * g_new / step.gamma_opt, g_new)
        diag = {**sol.diagnostics, "gamma_search": record,
                "gamma_opt_source": f"upward γ search: the smallest γ whose SB10FD controller verified (SB10AD's "
                                    f"checked γ was {step.gamma_opt:.10g})"}
        return Solution(K=sol.K, gamma_b=sol.gamma_b, diagnostics=diag,
                        timings={"controller_solve": time.perf_counter() - t0}, gamma_opt=g_new)
