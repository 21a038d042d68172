"""Rigorous certificate that a real matrix is Hurwitz, valid in floating point at any order.

Method
------
Lyapunov's theorem: ``A`` is Hurwitz iff there is ``X = Xᵀ ≻ 0`` with ``AᵀX + XA ≺ 0``.  The candidate
``X̂`` is the computed solution of ``AᵀX + XA = −I`` (Bartels–Stewart, ``scipy.linalg.solve_continuous_lyapunov``);
it need not be accurate, only *proved* to satisfy both inequalities for the exact floating-point matrix ``A``:

1. ``A`` is brought to ``Â = 2^k D⁻¹ A D`` with ``D`` a diagonal of powers of two (LAPACK ``dgebal`` scaling,
   no permutation) — a similarity and a positive scaling computed *exactly* in binary floating point, so
   ``Â`` is Hurwitz iff ``A`` is (and ``Â + 2^k m I`` iff ``A + m I``).
2. ``M̂ = fl(G) + fl(G)ᵀ`` with ``G = X̂Â`` (exactly symmetric).  By the standard dot-product bound
   (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., 2002, Eq. (3.5) and §3.5)
   ``|fl(X̂Â) − X̂Â| ≤ γ_n |X̂||Â|`` entrywise with ``γ_k = k u / (1 − k u)``, ``u = 2⁻⁵³``, and the final sum
   adds at most ``u |M̂| / (1 − u)``; the bound matrix itself is evaluated in floating point and inflated by
   ``1 / (1 − γ_{n+2})`` (sums of non-negative terms).  Its Frobenius norm ``η`` bounds ``‖M̂ − M‖₂``
   (``M = AᵀX̂ + X̂A`` exactly, Weyl: ``|λ_i(M̂) − λ_i(M)| ≤ ‖M̂ − M‖₂ ≤ ‖·‖_F``).
3. Lower bounds on ``λ_min(X̂)`` and ``λ_min(−M̂)`` by a floating-point Cholesky factorisation of a shifted
   matrix (Rump, "Verification of positive definiteness", *BIT* 46 (2006) 433–452; Demmel's bound
   ``R̂ᵀR̂ = B + ΔB``, ``|ΔB| ≤ γ_{n+1} |R̂ᵀ||R̂|`` (Higham Thm 10.3), hence ``λ_min(B) ≥ −γ_{n+1} ‖R̂‖_F²``):
   :func:`pd_lower_bound`.  The constant is taken as ``γ_{3(n+1)}`` to cover blocked LAPACK factorisations,
   whose inner products are evaluated in a different order (the bound's form is order-independent).

``certified`` is ``λ_min(X̂) > 0`` and ``λ_min(−M̂) − η > 0``, both from these bounds: then ``X̂ ≻ 0`` and
``AᵀX̂ + X̂A ≺ 0`` for the exact data, and ``A`` is Hurwitz.  Underflow is covered by an absolute term of
``n²`` times the smallest normal number.  A failed certificate is *not* a proof of instability: it means the
Lyapunov matrix was too ill-conditioned (eigenvalues very close to the axis relative to the non-normality of A).
When the first candidate fails with negative computed eigenvalues, it is refined once (one step of iterative
refinement of the Lyapunov equation on the computed residual) and certified again.

When both fail — typically a closed loop with modes spread over many decades and coupled non-normally (a weight
pole at −0.01 beside controller poles at −1e4): the solution of ``AᵀX + XA = −I`` then has a condition number
beyond 1e14 — a better-conditioned candidate is built by block diagonalisation (Bavely & Stewart, "An algorithm
for computing reducing subspaces by block diagonalization", *SIAM J. Numer. Anal.* 16 (1979) 359–367): the
eigenvalues are split at the widest gap of ``log|λ|`` (at least :data:`BLOCK_SPLIT_RATIOS`), an ordered real
Schur form and a Sylvester equation give ``T⁻¹ A T = blkdiag(A₁, A₂)``, each block gets its own Lyapunov matrix
(recursively), scaled by ``1/sqrt(λ_max λ_min)``, and ``X = T⁻ᵀ blkdiag(c₁X₁, c₂X₂) T⁻¹``.  Only the candidate
changes: it is certified by the same rigorous test, so an unstable matrix is never certified.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg
import scipy.linalg.lapack

from .errors import InputError

__all__ = ["StabilityCertificate", "certify_hurwitz", "pd_lower_bound"]

#: Unit roundoff of IEEE double precision (round to nearest).
UNIT_ROUNDOFF = 2.0 ** -53
#: Smallest positive normal double: the absolute error per operation allowed for gradual underflow.
TINY = float(np.finfo(float).tiny)


def _gamma(k: int) -> float:
    """Higham's ``γ_k = k u / (1 − k u)``."""
    ku = k * UNIT_ROUNDOFF
    if ku >= 0.5:
        return np.inf
    return ku / (1.0 - ku)


def _up(x: float, n: int = 1) -> float:
    """``x`` inflated past the rounding error of the ``n`` floating-point operations that produced it (x ≥ 0)."""
    return float(x) * (1.0 + 2.0 * (n + 2) * UNIT_ROUNDOFF) + TINY


@dataclass(frozen=True)
class StabilityCertificate:
    """Outcome of :func:`certify_hurwitz`.

    Attributes
    ----------
    certified : bool
        ``True`` only if ``A + margin·I`` is proven Hurwitz (Lyapunov certificate with rigorous rounding bounds).
    abscissa : float
        Spectral abscissa of ``A`` computed by the QR algorithm (an estimate, not certified).
    bound : float
        The rigorous bound ``η`` on the floating-point error of ``AᵀX̂ + X̂A`` (scaled coordinates).
    method : str
        ``"lyapunov"``, ``"lyapunov-refined"``, ``"lyapunov-blockdiag"`` or ``"none"`` (the computed eigenvalues
        already fail).
    residual : float
        ``‖ÂᵀX̂ + X̂Â + I‖_F`` of the certificate candidate (scaled coordinates).
    x_min_eig : float
        Rigorous lower bound on ``λ_min(X̂)`` (``-inf`` when none was found), in units of ``λ_max(X̂)``.
    lyap_max_eig : float
        Rigorous upper bound on ``λ_max(ÂᵀX̂ + X̂Â)`` (negative certifies; ``+inf`` when none was found).
    margin : float
        The decay rate that was certified: ``Re λ < −margin``.
    time : float
        Seconds spent.
    """

    certified: bool
    abscissa: float
    bound: float
    method: str
    residual: float
    x_min_eig: float
    lyap_max_eig: float
    margin: float
    time: float


def pd_lower_bound(S: np.ndarray) -> float:
    """A rigorous lower bound on ``λ_min(S)`` for an exactly symmetric floating-point matrix ``S``.

    A shift ``c`` (a floating-point number, half the computed ``λ_min``) is subtracted and the floating-point
    Cholesky factor ``R̂`` of ``B̂ = fl(S − cI)`` is computed; then ``R̂ᵀR̂ = B̂ + ΔB`` with
    ``‖ΔB‖₂ ≤ γ ‖R̂‖_F²`` and ``|B̂ − (S − cI)| ≤ u |B̂|/(1 − u)`` on the diagonal, so
    ``λ_min(S) ≥ c − γ ‖R̂‖_F² − u max|B̂_ii|/(1 − u)`` (see the module docstring).  Returns ``-inf`` when the
    factorisation fails for every shift tried.

    Parameters
    ----------
    S : ndarray
        Square, symmetric (``S == S.T`` exactly), finite.

    Returns
    -------
    float

    Examples
    --------
    >>> import numpy as np
    >>> lb = pd_lower_bound(np.diag([1.0, 2.0, 3.0]))
    >>> 0.49 < lb <= 1.0
    True
    """
    S = np.asarray(S, dtype=float)
    n = S.shape[0]
    if n == 0:
        return np.inf
    if not np.array_equal(S, S.T):
        raise InputError("pd_lower_bound needs an exactly symmetric matrix: pass (S + S.T) / 2 or np.triu mirrored")
    lam = float(np.linalg.eigvalsh(S)[0])
    if not lam > 0:
        return -np.inf
    g = _gamma(3 * (n + 1))
    for frac in (0.5, 0.25, 0.0625):
        c = frac * lam
        B = S.copy()
        B[np.diag_indices(n)] -= c
        try:
            Rf = scipy.linalg.cholesky(B, lower=False, check_finite=False)
        except np.linalg.LinAlgError:
            continue
        if not np.all(np.isfinite(Rf)):
            continue
        fro2 = _up(float(np.sum(Rf * Rf)), n * n)
        diag_err = _up(float(np.max(np.abs(np.diag(B)))) * UNIT_ROUNDOFF / (1 - UNIT_ROUNDOFF))
        err = _up(g * fro2 + diag_err + n * n * TINY, 4)
        lower = c * (1 - 4 * UNIT_ROUNDOFF) - err
        return float(lower)
    return -np.inf


def _as_square(A: Any) -> np.ndarray:
    if isinstance(A, (control.StateSpace, control.TransferFunction)):
        A = control.ss(A).A
    try:
        a = np.array(A, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"A must be a square real matrix or a StateSpace, got {type(A).__name__}") from None
    if a.ndim == 0:
        a = a.reshape(1, 1)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise InputError(f"A must be a square matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError("A has non-finite entries (NaN or inf): give finite numbers")
    return a


def _exact_scaling(a: np.ndarray, margin: float) -> tuple[np.ndarray, float, float]:
    """``2^k D⁻¹ (A) D`` with D from dgebal (powers of two) and the margin scaled by ``2^k``; exact."""
    n = a.shape[0]
    _ba, _lo, _hi, scale, info = scipy.linalg.lapack.dgebal(a, scale=1, permute=0)
    d = np.asarray(scale, dtype=float)
    if info != 0 or d.shape != (n,) or not np.all(np.frexp(d)[0] == 0.5):
        d = np.ones(n)      # not powers of two: keep the identity (exactness first)
    ab = a / d[:, None] * d[None, :]
    if not np.array_equal(ab / d[None, :] * d[:, None], a):
        ab = a.copy()       # over/underflow in the scaling: use A itself
    amax = float(np.max(np.abs(ab)))
    k = -int(np.frexp(amax)[1]) if amax > 0 else 0
    s = 2.0 ** k
    ab2, m2 = ab * s, margin * s
    if not np.array_equal(ab2 / s, ab) or (margin and m2 / s != margin):
        return ab, margin, 1.0
    return ab2, m2, s


def _try(ab: np.ndarray, X: np.ndarray, m: float) -> tuple[bool, float, float, float, float]:
    """Certify ``X`` as a Lyapunov matrix of ``ab + m I``: (ok, η, residual, λ_min(X) bound, λ_max(M) bound)."""
    n = ab.shape[0]
    X = np.triu(X) + np.triu(X, 1).T           # exactly symmetric
    G = X @ ab
    M = G + G.T
    if m:
        M = M + (2.0 * m) * X
    absX = np.abs(X)
    Gb = absX @ np.abs(ab)
    Eb = Gb + Gb.T
    if m:
        Eb = Eb + (2.0 * abs(m)) * absX
    # entrywise: γ_{n+2}·(|X||A| + |A|ᵀ|X| + 2|m||X|) (products and the two additions), inflated for the
    # floating-point evaluation of this non-negative bound, plus the rounding of the final additions
    gam = _gamma(n + 3)
    eta_mat = _up(gam / (1 - _gamma(n + 2)), 3) * Eb + (2 * UNIT_ROUNDOFF / (1 - UNIT_ROUNDOFF)) * np.abs(M)
    eta = _up(float(np.sqrt(np.sum(eta_mat * eta_mat))), n * n + 2) + n * n * TINY
    resid = float(np.linalg.norm(M + np.eye(n)))
    xmax = float(np.max(np.abs(np.diag(X)))) if n else 1.0
    xlb = pd_lower_bound(X)
    mlb = pd_lower_bound(-M)
    lyap_ub = -(mlb - eta) if np.isfinite(mlb) else np.inf
    ok = bool(xlb > 0 and np.isfinite(mlb) and mlb - eta > 0)
    return ok, eta, resid, (xlb / xmax if xmax > 0 else xlb), lyap_ub


#: Smallest ratio of consecutive eigenvalue moduli at which the block-diagonal candidate splits the spectrum, tried
#: in turn (a wide gap first: its Sylvester equation is well conditioned).
BLOCK_SPLIT_RATIOS = (100.0, 10.0)
#: Largest ‖Y‖_F of a block-diagonalising Sylvester solution (cond(T) ≈ ‖Y‖²) for which the split is used.
BLOCK_MAX_COUPLING = 1e8
#: Depth limit of the recursive splitting.
BLOCK_MAX_DEPTH = 8


def _block_candidate(a: np.ndarray, ratio: float, depth: int = 0) -> np.ndarray:
    """Lyapunov matrix candidate for the Hurwitz matrix ``a`` by recursive block diagonalisation (module docstring).

    Returns the solution of ``aᵀX + Xa = −I`` when no gap of at least ``ratio`` separates the eigenvalue moduli
    (or the split is ill-conditioned); otherwise ``T⁻ᵀ blkdiag(c₁X₁, c₂X₂) T⁻¹`` from the two blocks.
    """
    n = a.shape[0]
    if n >= 2 and depth < BLOCK_MAX_DEPTH:
        mods = np.sort(np.abs(np.linalg.eigvals(a)))
        lg = np.log(np.maximum(mods, TINY))
        gaps = np.diff(lg)
        i = int(np.argmax(gaps))
        if gaps[i] >= np.log(ratio):
            thr = float(np.sqrt(mods[i] * mods[i + 1]))
            S, Z, k = scipy.linalg.schur(a, output="real", sort=lambda re, im: np.hypot(re, im) < thr)
            if 0 < k < n:
                Y = scipy.linalg.solve_sylvester(S[:k, :k], -S[k:, k:], -S[:k, k:])
                if np.all(np.isfinite(Y)) and np.linalg.norm(Y) < BLOCK_MAX_COUPLING:
                    parts = []
                    for blk in (S[:k, :k], S[k:, k:]):
                        Xb = _block_candidate(blk, ratio, depth + 1)
                        wb = np.linalg.eigvalsh(Xb)
                        if not (wb[0] > 0 and np.all(np.isfinite(wb))):
                            break
                        parts.append(Xb / np.sqrt(wb[0] * wb[-1]))
                    else:
                        Ti = np.block([[np.eye(k), -Y], [np.zeros((n - k, k)), np.eye(n - k)]]) @ Z.T
                        X = Ti.T @ scipy.linalg.block_diag(*parts) @ Ti
                        return 0.5 * (X + X.T)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        X = scipy.linalg.solve_continuous_lyapunov(a.T, -np.eye(n))
    return 0.5 * (X + X.T)


def certify_hurwitz(A: Any, *, margin: float = 0.0) -> StabilityCertificate:
    """Prove that every eigenvalue of ``A`` has real part ``< −margin``, rigorously in floating point.

    Parameters
    ----------
    A : array_like or control.StateSpace
        Square real matrix (or a system, whose A matrix is used).
    margin : float, optional
        Required decay rate, finite and ``≥ 0`` (default 0: plain Hurwitz stability).

    Returns
    -------
    StabilityCertificate
        ``certified`` is a proof (see the module docstring); ``False`` proves nothing either way.

    Raises
    ------
    InputError
        A not square, not finite, or a bad margin.

    Examples
    --------
    >>> import numpy as np
    >>> certify_hurwitz(np.array([[-1.0, 100.0], [0.0, -2.0]])).certified
    True
    >>> certify_hurwitz(np.array([[0.0, 1.0], [0.0, 0.0]])).certified
    False
    """
    t0 = time.perf_counter()
    if isinstance(margin, bool) or not isinstance(margin, (int, float, np.integer, np.floating)):
        raise InputError(f"margin must be a finite number >= 0, got {margin!r}")
    margin = float(margin)
    if not np.isfinite(margin) or margin < 0:
        raise InputError(f"margin must be a finite number >= 0, got {margin!r}")
    a = _as_square(A)
    n = a.shape[0]
    if n == 0:
        return StabilityCertificate(True, -np.inf, 0.0, "empty", 0.0, np.inf, -np.inf, margin,
                                    time.perf_counter() - t0)
    ab, m, s = _exact_scaling(a, margin)
    am = ab + m * np.eye(n) if m else ab       # only used to compute the candidate
    ev = np.linalg.eigvals(ab)
    absc = float(np.max(ev.real))

    def result(ok, eta, res, xl, lu, method):
        return StabilityCertificate(bool(ok), absc / s, float(eta), method, float(res), float(xl), float(lu),
                                    margin, time.perf_counter() - t0)

    if absc + m >= 0:
        return result(False, np.nan, np.nan, -np.inf, np.inf, "none")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)   # eigenvalue pairs summing to ~0: no proof anyway
            X = scipy.linalg.solve_continuous_lyapunov(am.T, -np.eye(n))
    except (np.linalg.LinAlgError, ValueError):
        return result(False, np.nan, np.nan, -np.inf, np.inf, "none")
    if not np.all(np.isfinite(X)):
        return result(False, np.nan, np.nan, -np.inf, np.inf, "none")
    X = 0.5 * (X + X.T)
    ok, eta, res, xl, lu = _try(ab, X, m)
    if ok:
        return result(ok, eta, res, xl, lu, "lyapunov")
    # one step of iterative refinement on the computed residual
    Rm = am.T @ X + X @ am + np.eye(n)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            dX = scipy.linalg.solve_continuous_lyapunov(am.T, -Rm)
    except (np.linalg.LinAlgError, ValueError):
        return result(ok, eta, res, xl, lu, "lyapunov")
    X2 = 0.5 * ((X + dX) + (X + dX).T)
    ok2, eta2, res2, xl2, lu2 = _try(ab, X2, m)
    if ok2:
        return result(ok2, eta2, res2, xl2, lu2, "lyapunov-refined")
    for ratio in BLOCK_SPLIT_RATIOS:
        try:
            Xb = _block_candidate(am, ratio)
        except (np.linalg.LinAlgError, ValueError):
            continue
        if not np.all(np.isfinite(Xb)):
            continue
        okb, etab, resb, xlb, lub = _try(ab, Xb, m)
        if okb:
            return result(okb, etab, resb, xlb, lub, "lyapunov-blockdiag")
    if lu2 < lu:
        return result(ok2, eta2, res2, xl2, lu2, "lyapunov-refined")
    return result(ok, eta, res, xl, lu, "lyapunov")
