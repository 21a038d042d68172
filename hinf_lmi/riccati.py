"""H∞ synthesis by the Riccati (Glover–Doyle 1988 / DGKF 1989) route, through SLICOT via slycot.

γ_opt comes from SB10AD's γ-iteration, started from a *finite* upper bound rather than python-control's
1e100 (python-control issue 152: the huge start costs dozens of wasted bisection steps).  The delivered
controller is the central suboptimal controller of SB10FD at ``backoff × γ_opt``, so that both routes of
hinf-lmi deliver comparable controllers; SB10AD's own controller at the optimum (poles at 1e6–1e10 rad/s, see
``../shared/reference/README.md``) is never returned.  The caller verifies every controller independently.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InfeasibleError, SolverError
from .norms import hinf_norm, is_stable

#: Relative γ tolerance handed to SB10AD's bisection.
GAMMA_TOL = 1e-9


@dataclass(frozen=True)
class RiccatiSolution:
    """Raw result of the Riccati route (before verification)."""

    gamma_opt: float
    K: tuple
    diagnostics: dict
    timings: dict


def _upper_bound(P: Any, nmeas: int, ncon: int) -> float:
    """A finite γ known to be feasible when P is stable: the norm of P11 (K = 0), with margin."""
    A = np.asarray(P.A)
    nw = P.ninputs - ncon
    nz = P.noutputs - nmeas
    if A.shape[0] and not is_stable(A):
        return 1e8
    import control as ct

    P11 = ct.ss(A, np.asarray(P.B)[:, :nw], np.asarray(P.C)[:nz], np.asarray(P.D)[:nz, :nw])
    g = hinf_norm(P11)[0]
    return float(max(2.0 * g, 1e-6)) if np.isfinite(g) else 1e8


def riccati_synthesis(P: Any, nmeas: int, ncon: int, *, backoff: float = 1.01,
                      gamma: float | None = None) -> RiccatiSolution:
    """γ_opt by SB10AD (finite start) and the central controller at ``backoff × γ_opt`` by SB10FD.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (D22 = 0; the caller applies the loop shift).
    nmeas, ncon : int
        Numbers of measurements and controls.
    backoff : float
        Design the delivered controller at ``backoff × γ_opt``.
    gamma : float, optional
        Design at this γ instead of ``backoff × γ_opt``.

    Returns
    -------
    RiccatiSolution

    Raises
    ------
    SolverError
        SLICOT reports a failure (its INFO code and meaning are in the message).
    """
    from slycot import sb10ad, sb10fd
    from slycot.exceptions import SlycotArithmeticError, SlycotError

    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    n, m, np_ = A.shape[0], B.shape[1], C.shape[0]
    t0 = time.perf_counter()
    g0 = _upper_bound(P, nmeas, ncon)
    t1 = time.perf_counter()
    gamma_opt = None
    for start in (g0, 1e8):
        try:
            out = sb10ad(n, m, np_, ncon, nmeas, start, A, B, C, D, job=1, gtol=GAMMA_TOL)
            gamma_opt = float(out[0])
            break
        except (SlycotArithmeticError, SlycotError, ValueError) as exc:
            err = exc
    if gamma_opt is None:
        raise SolverError(f"SLICOT SB10AD failed: {err}")
    t2 = time.perf_counter()
    gb = backoff * gamma_opt if gamma is None else float(gamma)
    if gb < gamma_opt * (1 - 1e-9):
        raise InfeasibleError(f"γ = {gb:.6g} is below the optimal γ = {gamma_opt:.6g}: no controller achieves it")
    try:
        AK, BK, CK, DK, rcond = sb10fd(n, m, np_, ncon, nmeas, gb, A, B, C, D)
    except (SlycotArithmeticError, SlycotError, ValueError) as exc:
        raise SolverError(f"SLICOT SB10FD failed at γ = {gb:.6g}: {exc}") from exc
    t3 = time.perf_counter()
    diag = {"gamma_start": g0, "gamma_b": gb, "rcond": [float(x) for x in np.atleast_1d(rcond)],
            "slycot_gamma_est": gamma_opt}
    timings = {"setup": t1 - t0, "gamma_solve": t2 - t1, "controller_solve": t3 - t2}
    return RiccatiSolution(gamma_opt=gamma_opt, K=(AK, BK, CK, DK), diagnostics=diag, timings=timings)
