"""Candidates (R, S, γ) for the general route's projected LMIs from the Riccati equations of a regularised plant.

Method
------
The projected LMIs of Gahinet & Apkarian (1994, Theorem 4.3; :mod:`hinf_lmi.methods.lmi.general`) have, for a
regular plant at γ above the optimum, the solutions ``R = γ X∞⁻¹``, ``S = γ Y∞⁻¹`` built from the stabilising
solutions of the two H∞ Riccati equations (Gahinet & Apkarian 1994, §5; Glover & Doyle, *Systems & Control
Letters* 11 (1988) 167–172, Theorem 3: X∞ ⪰ 0, Y∞ ⪰ 0, ρ(X∞Y∞) < γ²).  Solving two Riccati equations costs
milliseconds where one γ minimisation by Clarabel costs seconds from n ≈ 20, and reaches the optimum to rounding
where the interior-point solution stops at its tolerance.

The Riccati solutions only hold the LMIs with equality in some directions; they are made strict, and a singular
plant made regular, by a **regularised plant** ``P_ε``: ``z_ε = [z; ε x; ε_u u]`` and ``w_ε = [w; ε w_x; ε_y w_y]``
with ``x' = … + ε w_x`` and ``y = … + ε_y w_y`` (``ε_u = ε_y = ε`` on a singular plant, 0 on a regular one).
P's projected inequalities are compressions of P_ε's (P's kernel vectors are P_ε's with zero extra components), so
every (R, S, γ) that holds P_ε's LMIs holds P's; and ``B1`` of P_ε has full row rank, so at ``γ > γ'`` the Riccati
solutions of level γ' hold P_ε's inequalities strictly.  γ_opt(P_ε) decreases to P's infimum as ε → 0
(a singular plant's infimum is approached, never attained, like the γ minimisation's with its bound on R, S).

For each ε of :data:`EPSILONS`, the smallest γ at which the Riccati conditions hold for P_ε is found by bisection
(:data:`BISECTION_RTOL`); the candidates are the solutions at ``γ' = γ_ε (1 + δ)``, δ in :data:`DELTAS`.  Nothing
here is trusted: the caller certifies each candidate on P's own inequalities, with its eigenvalue test, and keeps
the smallest certified γ.  The Riccati decisions are made on rounded numbers and may be wrong on ill-conditioned
plants (a γ_ε below the true optimum gives a candidate that does not certify).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..._linalg import hinf_hamiltonian

__all__ = ["RiccatiCandidate", "pencil_central_controller", "riccati_candidates", "regularised_blocks",
           "regularised_threshold"]

#: Regularisation levels ε tried, in order (relative to the scaled plant's unit-norm input and output columns); the
#: larger ones give a higher γ but better conditioned solutions and controllers of smaller gain.
EPSILONS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
#: Relative steps above the bisected γ_ε at which the Riccati solutions are taken (a larger step gives strictly
#: feasible solutions with more margin, a smaller one a lower γ).
DELTAS = (1e-7, 1e-6, 1e-5)
#: Relative width at which the bisection of the Riccati conditions in γ stops.
BISECTION_RTOL = 1e-10
#: Bisection steps at most, and factors by which the upper end is raised (from 1) until the conditions hold.
BISECTION_STEPS = 80
RAISE_STEPS = 40
RAISE_FACTOR = 4.0
#: X∞ (or Y∞) counts as positive semidefinite when λ_min ≥ −PSD_RTOL·max(1, ‖X‖).
PSD_RTOL = 1e-9
#: The stable invariant subspace's X1 block must have a condition number below this for X = X2 X1⁻¹ to be formed.
X1_MAX_COND = 1e12


@dataclass(frozen=True)
class RiccatiCandidate:
    """One candidate: ``R = γ X∞⁻¹``, ``S = γ Y∞⁻¹`` of ``P_ε`` at level ``gamma``.

    Attributes
    ----------
    epsilon : float
        The regularisation level ε.
    gamma_riccati : float
        The bisected threshold γ_ε of the Riccati conditions of P_ε (rounded numbers: not a proof).
    gamma : float
        ``γ' = γ_ε (1 + δ)``, the level of the solutions.
    R, S : numpy.ndarray
        The candidate LMI variables (scaled coordinates of the caller's plant).
    """

    epsilon: float
    gamma_riccati: float
    gamma: float
    R: np.ndarray
    S: np.ndarray


def regularised_blocks(A: np.ndarray, B1: np.ndarray, B2: np.ndarray, C1: np.ndarray, C2: np.ndarray,
                       D11: np.ndarray, D12: np.ndarray, D21: np.ndarray, eps: float, eps_u: float,
                       eps_y: float) -> tuple:
    """The blocks of ``P_ε`` (module docstring): ``z_ε = [z; ε x; ε_u u]``, ``w_ε = [w; ε w_x; ε_y w_y]``.

    Examples
    --------
    >>> import numpy as np
    >>> b = regularised_blocks(np.array([[-1.0]]), np.ones((1, 1)), np.ones((1, 1)), np.ones((1, 1)),
    ...                        np.ones((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), 0.1, 0.1, 0.1)
    >>> [m.shape for m in b]
    [(1, 1), (1, 3), (1, 1), (3, 1), (1, 1), (3, 3), (3, 1), (1, 3)]
    """
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    nu, ny = B2.shape[1], C2.shape[0]
    B1e = np.hstack([B1, eps * np.eye(n), np.zeros((n, ny))])
    C1e = np.vstack([C1, eps * np.eye(n), np.zeros((nu, n))])
    D11e = np.zeros((nz + n + nu, nw + n + ny))
    D11e[:nz, :nw] = D11
    D12e = np.vstack([D12, np.zeros((n, nu)), eps_u * np.eye(nu)])
    D21e = np.hstack([D21, np.zeros((ny, n)), eps_y * np.eye(ny)])
    return A, B1e, B2, C1e, C2, D11e, D12e, D21e


def _stabilising(AR: np.ndarray, QR: np.ndarray, GR: np.ndarray) -> np.ndarray | None:
    """Stabilising solution of ``A_RᵀX + XA_R − XG_RX + Q_R = 0`` from the ordered real Schur form of its
    Hamiltonian; None when the Hamiltonian has eigenvalues on (or numerically at) the axis or X1 is singular."""
    n = AR.shape[0]
    H = np.block([[AR, -GR], [-QR, -AR.T]])
    try:
        _T, Z, sdim = scipy.linalg.schur(H, output="real", sort="lhp")
    except (ValueError, np.linalg.LinAlgError):
        return None
    if sdim != n:
        return None
    X1, X2 = Z[:n, :n], Z[n:, :n]
    if not np.linalg.cond(X1) < X1_MAX_COND:
        return None
    X = np.linalg.solve(X1.T, X2.T).T
    return 0.5 * (X + X.T)


def _stabilising_pencil(A: np.ndarray, B: np.ndarray, C1: np.ndarray, D1: np.ndarray, nw: int,
                        g: float) -> np.ndarray | None:
    """The stabilising solution of the Riccati equation of :func:`hinf_lmi._linalg.hinf_hamiltonian` from the
    balanced extended Hamiltonian pencil of order ``2n + m`` (scipy's ``solve_continuous_are`` with the cross term
    ``C1ᵀD1`` and the indefinite ``R = D1ᵀD1 − diag(γ²I, 0)``), which never forms ``R⁻¹``: on a singular plant's
    ``P_ε`` at small ε, R has eigenvalues of order ε², the Hamiltonian's ``G_R = B R⁻¹ Bᵀ`` entries of order 1/ε²,
    and its Schur form (:func:`_stabilising`) no longer separates the stable subspace.  The inputs after the first
    ``nw`` are scaled to unit columns of ``D1`` (``B → BΣ``, ``D1 → D1Σ``: X is unchanged, ``F → Σ⁻¹F``), so that R
    stays well conditioned as ε → 0 (scipy refuses an R of condition number above 1/u, which ε² reaches at
    ε = 1e-8).  None when the solver fails or ``A + BF``, ``F = −R⁻¹(BᵀX + D1ᵀC1)``, is not stable."""
    m = B.shape[1]
    norms = np.linalg.norm(D1[:, nw:], axis=0)
    scale = np.ones(m)
    scale[nw:] = 1.0 / np.where(norms > 0, norms, 1.0)
    B, D1 = B * scale, D1 * scale
    J = np.zeros((m, m))
    J[:nw, :nw] = g * g * np.eye(nw)
    R = D1.T @ D1 - J
    try:
        X = scipy.linalg.solve_continuous_are(A, B, C1.T @ C1, R, s=C1.T @ D1, balanced=True)
        F = -np.linalg.solve(R, B.T @ X + D1.T @ C1)
    except (ValueError, np.linalg.LinAlgError):
        return None
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(F))):
        return None
    if not float(np.max(np.linalg.eigvals(A + B @ F).real)) < 0:
        return None
    return 0.5 * (X + X.T)


def _schur_solution(A: np.ndarray, B: np.ndarray, C1: np.ndarray, D1: np.ndarray, nw: int,
                    g: float) -> np.ndarray | None:
    """:func:`_stabilising` of :func:`hinf_lmi._linalg.hinf_hamiltonian`'s Hamiltonian; None where its R is
    singular."""
    try:
        return _stabilising(*hinf_hamiltonian(A, B, C1, D1, nw, g))
    except np.linalg.LinAlgError:
        return None


def _solutions(blocks: tuple, g: float, pencil: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
    """``(X∞, Y∞)`` when the Riccati conditions hold at γ = ``g`` (X∞, Y∞ ⪰ 0 stabilising, ρ(X∞Y∞) < γ², and γ
    above the feedthrough part that makes the Hamiltonians' R matrices invertible), else None; the stabilising
    solutions from the Hamiltonians' Schur forms, or from the extended pencils when ``pencil``
    (:func:`_stabilising_pencil`)."""
    A, B1, B2, C1, C2, D11, D12, D21 = blocks
    nw, nz = B1.shape[1], C1.shape[0]
    solve = _stabilising_pencil if pencil else _schur_solution
    X = solve(A, np.hstack([B1, B2]), C1, np.hstack([D11, D12]), nw, g)
    if X is None:
        return None
    Y = solve(A.T, np.vstack([C1, C2]).T, B1.T, np.vstack([D11, D21]).T, nz, g)
    if Y is None:
        return None
    for M in (X, Y):
        if np.linalg.eigvalsh(M)[0] < -PSD_RTOL * max(1.0, float(np.linalg.norm(M, 2))):
            return None
    if not float(np.max(np.abs(np.linalg.eigvals(X @ Y)))) < g * g:
        return None
    return X, Y


def pencil_central_controller(blocks: tuple, g: float) -> tuple[np.ndarray, ...] | None:
    """The central H∞ controller ``(AK, BK, CK, DK)`` at level ``g`` of a regular plant with ``D11 = 0`` (e.g.
    P_ε of :func:`regularised_blocks` for a plant with D11 = 0), from the stabilising Riccati solutions of the
    extended pencils (:func:`_stabilising_pencil`); None when ``D11 ≠ 0`` or the Riccati conditions fail at ``g``.

    With ``F = −(D12ᵀD12)⁻¹(B2ᵀX∞ + D12ᵀC1)``, ``L = −(Y∞C2ᵀ + B1D21ᵀ)(D21D21ᵀ)⁻¹`` and
    ``Z = (I − γ⁻²Y∞X∞)⁻¹``: ``AK = A + γ⁻²B1B1ᵀX∞ + B2F + ZL(C2 + γ⁻²D21B1ᵀX∞)``, ``BK = −ZL``, ``CK = F``,
    ``DK = 0`` (Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, §17.2, with the cross terms D12ᵀC1 and
    B1D21ᵀ kept).  Where SLICOT SB10FD's own Riccati solvers fail on a singular plant's P_ε at small ε, this one
    can still be formed; like any controller it proves nothing until its closed loop is checked.

    Examples
    --------
    ``x' = x + w1 + u``, ``z = [x; u]``, ``y = x + w2`` (γ_opt = 1 + √3), at γ = 3: the loop is stable.

    >>> import numpy as np
    >>> one = np.ones((1, 1))
    >>> blocks = (one, np.array([[1.0, 0.0]]), one, np.array([[1.0], [0.0]]), one, np.zeros((2, 2)),
    ...           np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]))
    >>> AK, BK, CK, DK = pencil_central_controller(blocks, 3.0)
    >>> acl = np.block([[one, one @ CK], [BK, AK]])
    >>> bool(np.max(np.linalg.eigvals(acl).real) < 0)
    True
    """
    A, B1, B2, C1, C2, D11, D12, D21 = blocks
    if np.any(D11 != 0):
        return None
    sol = _solutions(blocks, g, pencil=True)
    if sol is None:
        return None
    X, Y = sol
    n = A.shape[0]
    try:
        F = -np.linalg.solve(D12.T @ D12, B2.T @ X + D12.T @ C1)
        L = -np.linalg.solve(D21 @ D21.T, C2 @ Y + D21 @ B1.T).T
        Z = np.linalg.inv(np.eye(n) - Y @ X / (g * g))
    except np.linalg.LinAlgError:
        return None
    AK = A + B1 @ B1.T @ X / (g * g) + B2 @ F + Z @ L @ (C2 + D21 @ B1.T @ X / (g * g))
    out = (AK, -Z @ L, F, np.zeros((B2.shape[1], C2.shape[0])))
    return out if all(np.all(np.isfinite(M)) for M in out) else None


def _threshold(blocks: tuple, hi: float, pencil: bool = False) -> float | None:
    """The smallest γ at which :func:`_solutions` (with ``pencil``) holds, by bisection from ``[0, hi]`` (``hi``
    raised by :data:`RAISE_FACTOR` until the conditions hold); None when they hold nowhere tried."""
    for _ in range(RAISE_STEPS):
        if _solutions(blocks, hi, pencil) is not None:
            break
        hi *= RAISE_FACTOR
    else:
        return None
    lo = 0.0
    for _ in range(BISECTION_STEPS):
        if hi - lo <= BISECTION_RTOL * hi:
            break
        mid = 0.5 * (lo + hi)
        if _solutions(blocks, mid, pencil) is not None:
            hi = mid
        else:
            lo = mid
    return hi


def regularised_threshold(A: np.ndarray, B1: np.ndarray, B2: np.ndarray, C1: np.ndarray, C2: np.ndarray,
                          D11: np.ndarray, D12: np.ndarray, D21: np.ndarray, eps: float, *, regular: bool,
                          hi: float = 1.0, pencil: bool = False) -> float | None:
    """The Riccati threshold γ_ε of the regularised plant ``P_ε`` (the smallest γ at which its Riccati conditions
    hold, bisected to :data:`BISECTION_RTOL`) from the upper end ``hi`` (raised until they hold), as
    :func:`riccati_candidates` finds it for each of its ε, without forming the candidates; None when the conditions
    hold at no γ tried.  ``pencil`` solves the Riccati equations from their extended Hamiltonian pencils
    (:func:`_stabilising_pencil`) instead of the Hamiltonians' Schur forms.

    Examples
    --------
    ``x' = x + w1 + u``, ``z = [x; u]``, ``y = x + w2`` (γ_opt = 1 + √3):

    >>> import numpy as np
    >>> one = np.ones((1, 1))
    >>> g = regularised_threshold(one, np.array([[1.0, 0.0]]), one, np.array([[1.0], [0.0]]), one, np.zeros((2, 2)),
    ...                           np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), 1e-6, regular=True)
    >>> abs(g - (1 + 3 ** 0.5)) < 1e-5
    True

    The extended pencils give the same threshold here:

    >>> gp = regularised_threshold(one, np.array([[1.0, 0.0]]), one, np.array([[1.0], [0.0]]), one,
    ...                            np.zeros((2, 2)), np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), 1e-6,
    ...                            regular=True, pencil=True)
    >>> abs(gp - g) < 1e-8 * g
    True
    """
    e_uy = 0.0 if regular else eps
    return _threshold(regularised_blocks(A, B1, B2, C1, C2, D11, D12, D21, eps, e_uy, e_uy), hi, pencil)


def riccati_candidates(A: np.ndarray, B1: np.ndarray, B2: np.ndarray, C1: np.ndarray, C2: np.ndarray,
                       D11: np.ndarray, D12: np.ndarray, D21: np.ndarray, *, regular: bool) -> list[RiccatiCandidate]:
    """Candidates (R, S, γ) for the projected LMIs of the plant blocks, for every ε of :data:`EPSILONS` and δ of
    :data:`DELTAS` at which the Riccati conditions of ``P_ε`` hold (module docstring).

    Parameters
    ----------
    A, B1, B2, C1, C2, D11, D12, D21 : numpy.ndarray
        The (scaled) plant blocks.
    regular : bool
        D12 of full column rank and D21 of full row rank: then only the strictness terms ``ε x``, ``ε w_x`` are
        added (``ε_u = ε_y = 0``).

    Returns
    -------
    list of RiccatiCandidate
        In the order tried (possibly empty); to be certified by the caller.

    Examples
    --------
    ``x' = x + w1 + u``, ``z = [x; u]``, ``y = x + w2`` (γ_opt = 1 + √3):

    >>> import numpy as np
    >>> one, zero = np.ones((1, 1)), np.zeros((1, 1))
    >>> c = riccati_candidates(one, np.array([[1.0, 0.0]]), one, np.array([[1.0], [0.0]]), one,
    ...                        np.zeros((2, 2)), np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), regular=True)
    >>> abs(c[-1].gamma_riccati - (1 + 3 ** 0.5)) < 1e-5
    True
    """
    blocks0 = (A, B1, B2, C1, C2, D11, D12, D21)
    out: list[RiccatiCandidate] = []
    hi = 1.0
    for eps in EPSILONS:
        e_uy = 0.0 if regular else eps
        blocks = regularised_blocks(*blocks0, eps, e_uy, e_uy)
        g_eps = _threshold(blocks, hi)
        if g_eps is None:
            continue
        hi = g_eps * (1 + 1e-6)
        for delta in DELTAS:
            g = g_eps * (1 + delta)
            sol = _solutions(blocks, g)
            if sol is None:
                continue
            X, Y = sol
            try:
                R, S = g * np.linalg.inv(X), g * np.linalg.inv(Y)
            except np.linalg.LinAlgError:
                continue
            if np.all(np.isfinite(R)) and np.all(np.isfinite(S)):
                out.append(RiccatiCandidate(epsilon=eps, gamma_riccati=g_eps, gamma=g, R=0.5 * (R + R.T),
                                            S=0.5 * (S + S.T)))
    return out
