"""Certification of γ outside the solver: the R-inequality of Gahinet & Apkarian (1994, Thm 4.3) in numpy.

A γ returned by the LMI route is *certified*: the smallest γ at which the solver's R (made positive definite)
satisfies the R-inequality, decided by eigenvalues here, not by the solver's own report.  With the normalised
plant (``D12 = [0; I]``, :mod:`hinf_lmi.methods.lmi.scaling`) and ``z = [z_a; z_b]``, the R-inequality is

    [Ar R + R Arᵀ − γ Q,  R C1aᵀ,  B1r;  C1a R,  −γ I,  D11a;  B1rᵀ,  D11aᵀ,  −γ I] ≺ 0,

``Ar = A − B2 C1b``, ``Q = B2 B2ᵀ``, ``B1r = B1 − B2 D11b`` (:func:`gamma_data`).
"""

from __future__ import annotations

import numpy as np

from ..._linalg import block, eigh, sym
from .scaling import Normalized

__all__ = ["CERTIFY_FLOORS", "RECENTER_GAP", "certify_gamma", "certify_gamma_r", "certify_gamma_x", "gamma_data",
           "newton_root", "r_lmi"]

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
    top = [Ar @ R + R @ Ar.T - g * Q, R @ C1a.T, B1r]
    M = block([top, [C1a @ R, -g * np.eye(nza), D11a], [B1r.T, D11a.T, -g * np.eye(nw)]])
    return sym(M)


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


def newton_root(L0: np.ndarray, J: np.ndarray, g_hint: float) -> float:
    """Smallest γ (to ~1e-12 relative) with ``λ_max(L0 − γ J) ≤ 0``, for ``J ⪰ 0``; ``inf`` if none.

    ``f(γ) = λ_max(L0 − γ J)`` is convex and non-increasing, so Newton's method (``f' = −vᵀ J v``, v the top
    eigenvector) started left of the root converges monotonically without overshooting; the returned γ is
    checked to satisfy ``f(γ) ≤ 0``.  Starts just below ``g_hint``.
    """
    g = max(g_hint, 1e-300) * (1 - 1e-4)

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



def gamma_data(N: Normalized, T: np.ndarray) -> dict:
    """The R-inequality's data (``Ar, Q, C1a, B1r, D11a``) of the normalised plant in the state basis ``x = T x̃``."""
    Ti = np.linalg.inv(T)
    A, B1, B2, C1 = Ti @ N.A @ T, Ti @ N.B1, Ti @ N.B2, N.C1 @ T
    nza = C1.shape[0] - N.nu
    C1a, C1b = C1[:nza], C1[nza:]
    D11a, D11b = N.D11[:nza], N.D11[nza:]
    return {"Ar": A - B2 @ C1b, "Q": sym(B2 @ B2.T), "C1a": C1a, "B1r": B1 - B2 @ D11b, "D11a": D11a}
