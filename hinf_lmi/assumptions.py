"""The standard assumptions of H∞ synthesis, checked up front with the culprit and the remedy.

For a generalized plant ``P`` (seed paper §4.4: the mixed-sensitivity plant of Fig. 5, or any plant given to
:func:`hinf_lmi.hinfsyn`) the Riccati characterisation (Doyle, Glover, Khargonekar & Francis, IEEE TAC 34(8),
1989) needs

(A1) ``(A, B2)`` stabilizable and ``(C2, A)`` detectable — necessary for any stabilizing controller;
(A2) ``D12`` of full column rank and ``D21`` of full row rank (a *regular* problem);
(A3) ``P12`` and ``P21`` without invariant zeros on the imaginary axis.

The style follows RobustAndOptimalControl.jl's ``hinfsynthesize``: each assumption is tested and, when it fails,
reported by a typed error naming the block and the fix.  What was measured is returned as diagnostics.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._linalg import eigvals, norm2
from .errors import ImaginaryAxisZeroError, RankConditionError, StabilizabilityError
from .plant import split_plant
from .tolerances import AXIS_CANDIDATE_RTOL, IMAG_AXIS_RTOL, PBH_RTOL, RANK_RTOL, not_left_of_axis, on_imaginary_axis

__all__ = ["check_assumptions", "rank", "uncontrollable_mode", "axis_zeros"]


def rank(M: np.ndarray) -> int:
    """Numerical rank (singular values above ``RANK_RTOL · max(1, σ_max)``)."""
    if M.size == 0:
        return 0
    if min(M.shape) == 1:    # a row or column: its one singular value is its Euclidean norm
        s0 = norm2(M)
        return int(s0 > RANK_RTOL * max(1.0, s0))
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > RANK_RTOL * max(1.0, s[0])))


def uncontrollable_mode(A: np.ndarray, M: np.ndarray, *, left: bool,
                        eigenvalues: np.ndarray | None = None) -> complex | None:
    """A closed-right-half-plane mode that fails the PBH test, or None.

    ``left=False``: rank ``[A − λI, M] < n`` (λ uncontrollable from M); ``left=True``: rank ``[A − λI; M] < n``
    (λ unobservable by M).  Only eigenvalues with ``Re λ ≥ −IMAG_AXIS_RTOL · max(1, |λ|)`` are tested;
    ``eigenvalues`` are those of A when the caller has them.
    """
    n = A.shape[0]
    if eigenvalues is None:
        eigenvalues = eigvals(A) if n else np.zeros(0)
    for lam in eigenvalues:
        if lam.real < -IMAG_AXIS_RTOL * max(1.0, abs(lam)):
            continue
        Z = A - lam * np.eye(n)
        test = np.vstack([Z, M]) if left else np.hstack([Z, M])
        s = np.linalg.svd(test, compute_uv=False)
        if s[-1] <= PBH_RTOL * max(1.0, s[0]):
            return complex(lam)
    return None


def axis_zeros(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Invariant zeros near the imaginary axis of ``(A, B, C, D)`` with D of full column or row rank.

    With D of full column rank, λ is an invariant zero iff it is an unobservable mode of
    ``(A − B D⁺ C, (I − D D⁺) C)``; with full row rank, iff it is an uncontrollable mode of
    ``(A − B D⁺ C, B (I − D⁺ D))``.  Only modes within ``AXIS_CANDIDATE_RTOL`` of the axis are tested
    (PBH rank test).
    """
    n = A.shape[0]
    if n == 0:
        return np.zeros(0, dtype=complex)
    # a nonzero row or column: D⁺ = Dᵀ / ‖D‖², no SVD needed
    d2 = float(np.sum(D * D)) if min(D.shape) == 1 else 0.0
    Dp = D.T / d2 if d2 > 0.0 else np.linalg.pinv(D)
    At = A - B @ Dp @ C
    tall = D.shape[0] >= D.shape[1]
    M = (np.eye(D.shape[0]) - D @ Dp) @ C if tall else B @ (np.eye(D.shape[1]) - Dp @ D)
    found = []
    for lam in eigvals(At):
        if abs(lam.real) > AXIS_CANDIDATE_RTOL * max(1.0, abs(lam)):
            continue
        Z = At - lam * np.eye(n)
        test = np.vstack([Z, M]) if tall else np.hstack([Z, M])
        sv = np.linalg.svd(test, compute_uv=False)
        if sv[-1] <= PBH_RTOL * max(1.0, sv[0]):
            found.append(lam)
    return np.asarray(found, dtype=complex)


def _closest_to_axis(z: np.ndarray) -> float | None:
    """Smallest relative distance ``|Re z| / max(1, |z|)`` of the given zeros from the axis (None if none)."""
    if not z.size:
        return None
    return float(np.min(np.abs(z.real) / np.maximum(1.0, np.abs(z))))


def check_assumptions(P: Any, nmeas: int, ncon: int, *, regular: bool = True) -> dict:
    """Check the standard H∞ assumptions on a generalized plant; raise a typed error naming the remedy.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Numbers of measurements and controls.
    regular : bool
        Require the conditions of a regular problem: D12 and D21 of full rank, and P12 and P21 without invariant
        zeros on the imaginary axis (the Riccati method needs them).  The LMI method does not; for it a
        rank-deficient D12 or D21 and an imaginary-axis zero are only recorded (the problem is then singular: its
        infimum need not be attained).

    Returns
    -------
    dict
        What the checks measured: ``rank_D12`` and ``rank_D21`` (with the full ranks ``ncon`` and ``nmeas``),
        ``n_unstable_modes`` (eigenvalues of A in the closed right half-plane, all stabilizable and detectable),
        ``P12_axis_distance`` / ``P21_axis_distance``: the smallest relative distance from the axis of the
        near-axis invariant-zero candidates of P12 / P21 (None when there is none), ``imaginary_axis_zero``: the
        block and zero on the axis (None when there is none; only with ``regular=False``) and ``singular``
        (rank-deficient D12 or D21, or an imaginary-axis zero).

    Raises
    ------
    RankConditionError
        D12 or D21 rank deficient (a singular problem).
    StabilizabilityError
        ``(A, B2)`` not stabilizable or ``(C2, A)`` not detectable.
    ImaginaryAxisZeroError
        P12 or P21 with an invariant zero on the imaginary axis (``regular=True``).

    Examples
    --------
    >>> import control as ct
    >>> from hinf_lmi import generalized_plant
    >>> gp = generalized_plant(ct.tf([1], [1, 1]), ct.tf([1], [1, 0.1]), 0.1)
    >>> d = check_assumptions(gp.P, gp.nmeas, gp.ncon)
    >>> d["rank_D12"], d["rank_D21"], d["n_unstable_modes"], d["singular"]
    (1, 1, 0, False)
    """
    b = split_plant(P, nmeas, ncon)
    A, B1, B2, C1, C2, D12, D21 = b.A, b.B1, b.B2, b.C1, b.C2, b.D12, b.D21
    r12, r21 = rank(D12), rank(D21)
    if regular and r12 < D12.shape[1]:
        raise RankConditionError(
            "D12 does not have full column rank: there is no penalty on u at high frequency: give W2 "
            "(a constant or biproper weight on the control signal), or design this singular problem with "
            "method='lmi', which needs no rank condition")
    if regular and r21 < D21.shape[0]:
        raise RankConditionError(
            "D21 does not have full row rank: the measurement is not corrupted by every disturbance at high "
            "frequency: add measurement noise to w (a small identity feedthrough), or design this singular problem "
            "with method='lmi', which needs no rank condition")
    ev = eigvals(A) if b.n else np.zeros(0)
    lam = uncontrollable_mode(A, B2, left=False, eigenvalues=ev)
    if lam is not None:
        raise StabilizabilityError(
            f"(A, B2) is not stabilizable: the mode at {lam.real:+.4g}{lam.imag:+.4g}j cannot be moved by u, so "
            "no controller can stabilise it.  An unstable pole-zero cancellation in G does this (its realisation "
            "is then not minimal): remove the cancelled factor from G (control.minreal) if it is exact in the "
            "physical system; otherwise remove the mode from the model")
    lam = uncontrollable_mode(A, C2, left=True, eigenvalues=ev)
    if lam is not None:
        on_axis = abs(lam.real) <= IMAG_AXIS_RTOL * max(1.0, abs(lam))
        cause = ("a weight pole on the imaginary axis (e.g. an integrator in W1) does this: use "
                 "integrator_shift=eps" if on_axis else
                 "no controller can stabilise it.  An unstable pole-zero cancellation in G does this (its "
                 "realisation is then not minimal): remove the cancelled factor from G (control.minreal) if it "
                 "is exact in the physical system")
        raise StabilizabilityError(
            f"(A, C2) is not detectable: the mode at {lam.real:+.4g}{lam.imag:+.4g}j is not seen by the "
            f"measurement; {cause}")
    diag: dict = {"rank_D12": r12, "rank_D21": r21, "singular": bool(r12 < D12.shape[1] or r21 < D21.shape[0]),
                  "n_unstable_modes": int(np.sum(not_left_of_axis(ev)))}
    diag["imaginary_axis_zero"] = None
    full = {"P12": r12 == D12.shape[1], "P21": r21 == D21.shape[0]}
    for name, (Bx, Cx, Dx) in {"P12": (B2, C1, D12), "P21": (B1, C2, D21)}.items():
        if not full[name]:   # the zero test below needs D of full rank; a singular block is recorded above
            diag[f"{name}_axis_distance"] = None
            continue
        z = axis_zeros(A, Bx, Cx, Dx)
        diag[f"{name}_axis_distance"] = _closest_to_axis(z)
        on = z[on_imaginary_axis(z)] if z.size else z
        if on.size:
            zz = on[0]
            if not regular:
                diag["singular"] = True
                diag["imaginary_axis_zero"] = diag["imaginary_axis_zero"] or f"{name} at {zz.real:+.4g}{zz.imag:+.4g}j"
                continue
            hint = (f"a plant zero on the imaginary axis (G(s) has a zero at {zz.real:+.4g}{zz.imag:+.4g}j)"
                    if name == "P12" else "a weight or plant pole on the imaginary axis")
            raise ImaginaryAxisZeroError(
                f"{name} has an invariant zero on the imaginary axis at {zz.real:+.4g}{zz.imag:+.4g}j ({hint}): "
                "the H∞ problem is singular; shift it slightly into the left half-plane, or design it with "
                "method='lmi', which needs no condition on the zeros")
    return diag
