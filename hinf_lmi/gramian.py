"""H2 norm of a continuous-time system from its controllability Gramian.

For a stable ``G = (A, B, C, D)`` with ``D = 0`` the H2 norm is (Zhou, Doyle & Glover, "Robust and Optimal
Control", 1996, Lemma 4.4)

    ‖G‖₂² = (1/2π) ∫ trace G(jω)* G(jω) dω = trace(C W Cᵀ),     A W + W Aᵀ + B Bᵀ = 0,

``W`` the controllability Gramian.  ``D ≠ 0`` makes the integral diverge (``‖G‖₂ = inf``), and so does an
unstable ``A`` (the H2 norm of an unstable system is defined here as ``inf``, as ``hinf_lmi.hinf_norm`` does
for H∞).  The Lyapunov equation is solved by Bartels–Stewart (``scipy.linalg.solve_continuous_lyapunov``) on a
diagonally balanced realisation, and its relative residual is checked.
"""

from __future__ import annotations

import math
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from .errors import DiscreteTimeError, InputError, SolverError
from .norms import is_stable

__all__ = ["LYAPUNOV_RESIDUAL_TOL", "h2norm"]

#: Largest accepted relative residual ‖A W + W Aᵀ + B Bᵀ‖ / (2‖A‖‖W‖ + ‖B‖²) of the Gramian (backward-stable
#: Bartels–Stewart gives about n·eps; 1e-8 leaves room for non-normal A).
LYAPUNOV_RESIDUAL_TOL = 1e-8


def _as_ss(sys: Any) -> ct.StateSpace:
    if isinstance(sys, ct.TransferFunction):
        sys = ct.ss(sys)
    if not isinstance(sys, ct.StateSpace):
        raise InputError(f"h2norm: sys is a {type(sys).__name__}, not a control.StateSpace/TransferFunction")
    if ct.isdtime(sys, strict=True):
        raise DiscreteTimeError("h2norm: sys is discrete-time; only continuous-time systems are supported")
    mats = [np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D)]
    if not all(np.all(np.isfinite(M)) for M in mats):
        raise InputError("h2norm: sys has non-finite (NaN/inf) entries in A, B, C or D")
    return sys


def _balance(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Diagonal similarity (powers of 2, no permutation) balancing A; B and C are transformed consistently."""
    _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
    return A * (1.0 / scale)[:, None] * scale[None, :], B / scale[:, None], C * scale[None, :]


def h2norm(sys: Any) -> float:
    """H2 norm ``‖G‖₂ = sqrt(trace(C W Cᵀ))`` of a continuous-time system (``W`` its controllability Gramian).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous-time system, any number of inputs and outputs.

    Returns
    -------
    float
        ``‖G‖₂`` (not its square); ``inf`` if ``D ≠ 0`` or if the realisation's ``A`` (hidden modes included) is
        not stable by ``hinf_lmi.is_stable``; ``0.0`` for a zero static gain.

    Raises
    ------
    InputError
        ``sys`` is not a state-space or transfer-function model or has non-finite entries.
    DiscreteTimeError
        ``sys`` is discrete-time.
    SolverError
        The Lyapunov equation's residual exceeds ``LYAPUNOV_RESIDUAL_TOL`` (the Gramian cannot be trusted).

    Examples
    --------
    >>> import control as ct
    >>> round(h2norm(ct.tf([1], [1, 1])), 6)   # ‖1/(s+1)‖₂ = 1/√2
    0.707107
    >>> h2norm(ct.tf([1, 0], [1, 1]))           # s/(s+1) has D = 1
    inf
    """
    sys = _as_ss(sys)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    if np.any(D != 0):
        return math.inf
    if n == 0 or B.size == 0 or C.size == 0:
        return 0.0
    if not is_stable(A):
        return math.inf
    A, B, C = _balance(A, B, C)
    BB = B @ B.T
    W = sla.solve_continuous_lyapunov(A, -BB)
    W = 0.5 * (W + W.T)
    res = np.linalg.norm(A @ W + W @ A.T + BB, 2)
    den = 2 * np.linalg.norm(A, 2) * np.linalg.norm(W, 2) + np.linalg.norm(BB, 2)
    if not np.all(np.isfinite(W)) or res > LYAPUNOV_RESIDUAL_TOL * den:
        raise SolverError(f"h2norm: the controllability Gramian is inaccurate (relative residual {res / den:.1e} > "
                          f"{LYAPUNOV_RESIDUAL_TOL:g}); the system is too close to instability or badly scaled")
    val = float(np.trace(C @ W @ C.T))
    if val < 0:
        # a negative trace means the Gramian lost definiteness to rounding: recompute from the observability side
        Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
        val = float(np.trace(B.T @ (0.5 * (Wo + Wo.T)) @ B))
    return math.sqrt(max(val, 0.0))
