"""Certification of γ outside the solver: the R-inequality of Gahinet & Apkarian (1994, Thm 4.3) in numpy.

A γ returned by the LMI route is *certified*: the smallest γ at which the solver's R (made positive definite)
satisfies the R-inequality, decided by eigenvalues here, not by the solver's own report.  With the normalised
plant (``D12 = [0; I]``, :mod:`hinf_lmi.methods.lmi.scaling`) and ``z = [z_a; z_b]``, the R-inequality is

    [Ar R + R Arᵀ − γ Q,  R C1aᵀ,  B1r;  C1a R,  −γ I,  D11a;  B1rᵀ,  D11aᵀ,  −γ I] ≺ 0,

``Ar = A − B2 C1b``, ``Q = B2 B2ᵀ``, ``B1r = B1 − B2 D11b`` (:func:`gamma_data`).
"""

from __future__ import annotations

import numpy as np

from ..._linalg import block, eigh, eigvalsh, sym
from .scaling import Normalized

__all__ = ["CERTIFY_FLOORS", "RECENTER_GAP", "certify_gamma", "certify_gamma_r", "certify_gamma_x", "gamma_data",
           "newton_root", "r_lmi", "self_certified"]

#: A solve is self-certified when the certified γ exceeds the solver's γ by at most this (relative); one that is not
#: is recentred and re-solved, keeping the best certified γ.  (The aim for γ_opt is 1e-6, the acceptance bound
#: 1e-4.)
RECENTER_GAP = 1e-7
#: Eigenvalue floors (relative to λ_max(R)) tried when certifying γ from a solver's R.
CERTIFY_FLOORS = (1e-12, 1e-10, 1e-8, 1e-6)


def r_lmi(Ar: np.ndarray, Q: np.ndarray, C1a: np.ndarray, B1r: np.ndarray, D11a: np.ndarray, R: np.ndarray,
          g: float) -> np.ndarray:
    """The (symmetrised) R-inequality matrix at ``R`` and ``γ = g``; negative definite when satisfied."""
    n, nw = B1r.shape
    nza = C1a.shape[0]
    k = n + nza
    M = np.zeros((k + nw, k + nw))
    M[:n, :n] = Ar @ R + R @ Ar.T - g * Q
    M[:n, n:k] = R @ C1a.T
    M[n:k, :n] = C1a @ R
    M[:n, k:] = B1r
    M[k:, :n] = B1r.T
    M[n:k, k:] = D11a
    M[k:, n:k] = D11a.T
    M[n:, n:] -= g * np.eye(nza + nw)
    return sym(M)


def self_certified(gc: float, g: float) -> bool:
    """Whether the γ ``gc`` a solve's R certifies lies within :data:`RECENTER_GAP` of the solver's γ ``g``.

    Examples
    --------
    >>> self_certified(2.0 * (1 + 1e-8), 2.0), self_certified(2.0 * (1 + 1e-6), 2.0), self_certified(np.inf, 2.0)
    (True, False, False)
    """
    return bool(np.isfinite(gc) and abs(gc - g) <= RECENTER_GAP * abs(gc))


def certify_gamma(data: dict, R: np.ndarray, g_hint: float) -> float:
    """Smallest γ certified by ``R`` or by a slightly regularised ``R`` (see :func:`certify_gamma_r`)."""
    return certify_gamma_r(data, R, g_hint)[0]


def certify_gamma_r(data: dict, R: np.ndarray, g_hint: float) -> tuple[float, np.ndarray | None]:
    """Smallest γ certified by ``R`` or by a slightly regularised ``R``, and the matrix that certifies it.

    An interior-point solution near the optimum has eigenvalues of R at round-off level (R → singular as
    γ → γ_opt); how they are lifted to make R positive definite decides how well the solver's γ can be
    certified, so the floors ``1e-12 … 1e-6 × λ_max(R)`` are tried and the smallest certified γ is kept.
    Returns ``(inf, None)`` when no floor certifies anything.
    """
    R = sym(R)
    w, U = eigh(R)
    if w[-1] <= 0:
        return np.inf, None
    best: tuple[float, np.ndarray | None] = (np.inf, None)
    for floor in CERTIFY_FLOORS:
        Rf = (U * np.maximum(w, floor * w[-1])) @ U.T
        g = _certify_pd(data, Rf, g_hint)
        if g < best[0]:
            best = (g, Rf)
        if best[0] <= g_hint * (1 + RECENTER_GAP):
            break
    return best


def certify_gamma_x(data: dict, X: np.ndarray, g_hint: float) -> float:
    """Smallest γ at which ``R = X⁻¹`` satisfies the R-inequality, decided without inverting X.

    For ``X ≻ 0`` the congruence ``blkdiag(X, I, I)`` maps the R-inequality at ``R = X⁻¹`` to
    ``[X Ar + Arᵀ X − γ X Q X,  C1aᵀ,  X B1r;  C1a,  −γ I,  D11a;  B1rᵀ X,  D11aᵀ,  −γ I] ≺ 0`` (the Riccati
    inequality in matrix form), again ``L0 − γ J`` with ``J = blkdiag(X Q X, I, I) ⪰ 0``; its root is found by
    :func:`newton_root`.  Near γ_opt X is finite while R = X⁻¹ is numerically singular, so this decides γ where
    the R-form cannot.  Returns ``inf`` when X is not positive definite or certifies nothing.
    """
    X = sym(X)
    if not np.linalg.eigvalsh(X)[0] > 0:
        return np.inf
    Ar, Q, C1a, B1r, D11a = data["Ar"], data["Q"], data["C1a"], data["B1r"], data["D11a"]
    n, nw = B1r.shape
    nza = C1a.shape[0]
    Z = np.zeros
    L0 = sym(block([[X @ Ar + Ar.T @ X, C1a.T, X @ B1r], [C1a, Z((nza, nza)), D11a],
                    [B1r.T @ X, D11a.T, Z((nw, nw))]]))
    J = np.eye(n + nza + nw)
    J[:n, :n] = sym(X @ Q @ X)
    return newton_root(L0, J, g_hint)


def _certify_pd(data: dict, R: np.ndarray, g_hint: float) -> float:
    """Smallest γ (to ~1e-12 relative) at which the positive definite ``R`` satisfies the R-inequality.

    The R-inequality is ``L(γ) = L0 − γ J ⪯ 0`` with ``J ⪰ 0``; its root is found by :func:`newton_root`.
    Returns ``inf`` when ``R`` certifies no γ (a direction the inequality cannot satisfy for any γ).
    """
    L0 = r_lmi(data["Ar"], data["Q"], data["C1a"], data["B1r"], data["D11a"], R, 0.0)
    # L(γ) = L0 − γ J with J = blkdiag(Q, I, I) (the γ-terms of the R-inequality)
    n = R.shape[0]
    J = np.eye(L0.shape[0])
    J[:n, :n] = data["Q"]
    return newton_root(L0, J, g_hint)


#: Eigenvalues of J below this fraction of its largest count as zero in :func:`_pencil_root` (J is a Gram matrix
#: ``B2 B2ᵀ`` padded with identities: its zero eigenvalues come out at rounding level, about 1e-16 relative).
PENCIL_ZERO_RTOL = 1e-12
#: First relative step, doubled at each try, by which :func:`_pencil_root` raises a computed root that rounding left
#: just infeasible; it gives up (and Newton's method runs) past :data:`PENCIL_MAX_RAISE`.
PENCIL_RAISE = 1e-12
PENCIL_MAX_RAISE = 1e-8
#: The root from the pencil is kept only when it is the smallest feasible γ to this relative accuracy (infeasible
#: this far below it, as computed); otherwise Newton's method decides.
PENCIL_TIGHT = 1e-11


def newton_root(L0: np.ndarray, J: np.ndarray, g_hint: float) -> float:
    """Smallest γ ≥ ``g_hint (1 − 1e-4)`` (to ~1e-12 relative) with ``λ_max(L0 − γ J) ≤ 0``, for ``J ⪰ 0``; ``inf``
    if none.

    First from the pencil directly (:func:`_pencil_root`: a Schur complement on the kernel of J and one symmetric
    eigenvalue problem).  Where that is undecided, by Newton's method: ``f(γ) = λ_max(L0 − γ J)`` is convex and
    non-increasing, so Newton's method (``f' = −vᵀ J v``, v the top eigenvector) started left of the root converges
    monotonically without overshooting.  Either way the returned γ is checked to satisfy ``f(γ) ≤ 0``.

    Examples
    --------
    >>> L0, J = np.diag([2.0, -1.0]), np.diag([1.0, 0.0])
    >>> abs(newton_root(L0, J, 2.0) - 2.0) < 1e-10
    True
    """
    g = max(g_hint, 1e-300) * (1 - 1e-4)
    root = _pencil_root(L0, J, g)
    if root is not None:
        return root

    def top(gv: float) -> tuple[float, np.ndarray]:
        ew, ev = eigh(L0 - gv * J)
        return ew[-1], ev[:, -1]

    f, v = top(g)
    if f <= 0:
        return g
    scale = max(1.0, float(np.max(np.abs(L0))))
    for _ in range(60):
        slope = float(v @ J @ v)
        if slope <= 1e-14 * scale:
            return np.inf
        step = f / slope
        g += step
        f, v = top(g)
        if step <= 1e-13 * g or f <= 0:
            break
    for _ in range(40):
        if f <= 0:
            return g
        g *= 1 + 1e-11
        f, v = top(g)
    return np.inf


def _pencil_root(L0: np.ndarray, J: np.ndarray, g_min: float) -> float | None:
    """The smallest ``γ ≥ g_min`` with ``L0 − γ J ⪯ 0``, checked by eigenvalues; None when this cannot decide.

    In the eigenbasis ``[U1 U0]`` of ``J`` (``J U1 = U1 Λ``, Λ ≻ 0, ``J U0 = 0``) and with ``L_bb = U0ᵀ L0 U0 ≺ 0``,
    ``L0 − γ J ⪯ 0`` iff its Schur complement ``S − γ Λ ⪯ 0``, ``S = L_aa − L_ab L_bb⁻¹ L_ba``, i.e. iff
    ``γ ≥ λ_max(Λ^{-1/2} S Λ^{-1/2})``.  The computed root is raised by :data:`PENCIL_RAISE` (doubled up to
    :data:`PENCIL_MAX_RAISE`) until ``λ_max(L0 − γ J) ≤ 0`` holds as computed, and kept only if it is infeasible
    :data:`PENCIL_TIGHT` below (rounding in the Schur complement of a nearly singular ``L_bb`` can place the root too
    high or too low).
    """
    if L0.shape[0] == 0:
        return None
    wj, U = eigh(J)
    if not wj[-1] > 0:
        return None
    pos = wj > PENCIL_ZERO_RTOL * wj[-1]
    L = sym(U.T @ L0 @ U)
    if pos.all():
        S = L
    else:
        zero = ~pos
        Lbb = L[np.ix_(zero, zero)]
        wb, Vb = eigh(Lbb)
        if not wb[-1] < 0:
            return None
        Lba = L[np.ix_(zero, pos)]
        Wb = Vb.T @ Lba
        S = L[np.ix_(pos, pos)] - Wb.T @ (Wb / wb[:, None])
    d = 1.0 / np.sqrt(wj[pos])
    root = float(eigvalsh(sym(S * d[:, None] * d[None, :]))[-1])
    if not np.isfinite(root):
        return None
    base = max(root, g_min)       # g_min > 0
    g, below, step = base, None, PENCIL_RAISE
    while not _feasible(L0, J, g):
        if step > PENCIL_MAX_RAISE:
            return None
        below, g = g, base * (1 + step)
        step *= 2
    if g == g_min or (below is not None and g - below <= PENCIL_TIGHT * g):
        return g
    # a root that rounding placed too high would be feasible a little below: then it is not the smallest
    return None if _feasible(L0, J, g * (1 - PENCIL_TIGHT)) else g


def _feasible(L0: np.ndarray, J: np.ndarray, g: float) -> bool:
    """Whether ``λ_max(L0 − g J) ≤ 0`` as computed."""
    return bool(eigh(L0 - g * J)[0][-1] <= 0)


def gamma_data(N: Normalized, T: np.ndarray) -> dict:
    """The R-inequality's data (``Ar, Q, C1a, B1r, D11a``) of the normalised plant in the state basis ``x = T x̃``."""
    Ti = np.linalg.inv(T)
    A, B1, B2, C1 = Ti @ N.A @ T, Ti @ N.B1, Ti @ N.B2, N.C1 @ T
    nza = C1.shape[0] - N.nu
    C1a, C1b = C1[:nza], C1[nza:]
    D11a, D11b = N.D11[:nza], N.D11[nza:]
    return {"Ar": A - B2 @ C1b, "Q": sym(B2 @ B2.T), "C1a": C1a, "B1r": B1 - B2 @ D11b, "D11a": D11a}
