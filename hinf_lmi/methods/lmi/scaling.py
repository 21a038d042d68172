"""Scaling of the generalized plant for the LMI route, and the route's scope.

Numerical conditioning (the seed paper's plant, Eq. 11, has poles at −563 and −0.0032 and gain 0.0119): frequency
scaling ``s → ω0 s``, ``D12`` normalised to ``[0; I]`` by an orthogonal rotation of z and a scaling of u
(:func:`normalize`), and state coordinates in which the H2 (LQR) cost-to-go matrix is the identity
(:func:`lqr_coordinates`), so that the LMI variable R of Gahinet & Apkarian (1994) is O(1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..._linalg import eigvals, lqr_coordinates
from ...errors import UnsupportedProblemError
from ...plant import PlantBlocks

__all__ = ["Normalized", "normalize", "normalize_blocks", "lqr_coordinates", "require_invertible_d21",
           "tilde_a_eigenvalues"]


@dataclass(frozen=True)
class Normalized:
    """The scaled generalized plant and the maps needed to undo the scaling."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    w0: float            # frequency scale: P_scaled(s) = P(w0 s)
    Su: np.ndarray       # u = Su ũ
    Theta: np.ndarray    # z̃ = Θ z  (orthogonal)
    nu: int


def require_invertible_d21(D21: np.ndarray) -> None:
    """The LMI route's scope: ``D21`` square and invertible (every mixed-sensitivity problem has ``D21 = I``).

    Raises
    ------
    UnsupportedProblemError
        Otherwise (such a plant is handled by ``method="riccati"``).
    """
    if D21.shape[0] != D21.shape[1] or np.linalg.matrix_rank(D21) < D21.shape[0]:
        raise UnsupportedProblemError(
            f"the LMI route needs D21 square and invertible (as in every mixed-sensitivity problem); this plant "
            f"has D21 of shape {D21.shape}: use method='riccati'")


def tilde_a_eigenvalues(b: PlantBlocks) -> np.ndarray:
    """Eigenvalues of ``Ã = A − B1 D21⁻¹ C2`` (D21 invertible): they decide between the full-information route
    (Ã Hurwitz) and the unstable-plant route."""
    if not b.n:
        return np.zeros(0)
    return eigvals(b.A - b.B1 @ np.linalg.solve(b.D21, b.C2))


def normalize_blocks(b: PlantBlocks) -> Normalized:
    """:func:`normalize` of a plant's blocks."""
    return normalize(b.A, b.B1, b.B2, b.C1, b.C2, b.D11, b.D12, b.D21)


def normalize(A: np.ndarray, B1: np.ndarray, B2: np.ndarray, C1: np.ndarray, C2: np.ndarray, D11: np.ndarray,
              D12: np.ndarray, D21: np.ndarray) -> Normalized:
    """Frequency-scale the plant and bring D12 to ``[0; I]``."""
    n = A.shape[0]
    nu = B2.shape[1]
    ev = np.abs(eigvals(A)) if n else np.array([1.0])
    ev = ev[ev > 0]
    w0 = float(np.sqrt(ev.max() * ev.min())) if ev.size else 1.0
    if not np.isfinite(w0) or w0 <= 0:
        w0 = 1.0
    sw = np.sqrt(w0)
    A = A / w0
    B1, B2 = B1 / sw, B2 / sw
    C1, C2 = C1 / sw, C2 / sw
    # D12 = U [Σ; 0] Vᵀ  ->  ũ = Σ Vᵀ u,  z̃ = [U2ᵀ; U1ᵀ] z  so that D̃12 = [0; I]
    U, s, Vt = np.linalg.svd(D12)
    Su = Vt.T @ np.diag(1.0 / s)
    nz = D12.shape[0]
    Theta = np.vstack([U[:, nu:].T, U[:, :nu].T]) if nz > nu else U[:, :nu].T
    return Normalized(A=A, B1=B1, B2=B2 @ Su, C1=Theta @ C1, C2=C2, D11=Theta @ D11,
                       D12=Theta @ D12 @ Su, D21=D21, w0=w0, Su=Su, Theta=Theta, nu=nu)


