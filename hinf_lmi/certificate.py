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

When no Lyapunov candidate is certified, the eigenvectors are tried (:func:`_eigenvector_certificate`): a
loop whose modes are each well conditioned but whose eigenvector basis as a whole is not (a non-minimal
cascade realisation: eigenvalue condition numbers up to 1e7, ``‖A‖`` 5e6, a mode at −0.01) has no Lyapunov
matrix that survives the rounding bound ``γ_n |X||A|``, while each mode's own perturbation is 1e4 times smaller
than its decay rate.  With ``V`` the computed eigenvectors (unit columns), ``Λ`` the computed eigenvalues (given
numbers, no error) and ``W`` a computed inverse of ``V``:

1. ``R = ÂV − VΛ`` is evaluated in extended precision (``numpy.longdouble``, 64-bit significand on x86-64; its
   unit roundoff is read at run time and checked, so a platform without it only loosens the bound) with the
   bound ``γ_{n+3}(|Â||V| + 2|V||Λ|)``; ``G = I − WV`` likewise, and ``α = ‖|G|‖_∞ < 1`` proves ``V``
   invertible.
2. ``V⁻¹ÂV = Λ + E`` with ``E = V⁻¹R = (I − G)⁻¹WR``, so ``|E| ≤ |F| + |G||E|`` with ``F = WR`` (evaluated with
   its bound ``γ_{2n}|W||R|``).  For any positive ``s`` and ``ψ = |E|s``: ``ψ ≤ |F|s + g‖ψ‖_∞`` with ``g`` the row
   sums of ``|G|``, and ``‖ψ‖_∞ ≤ ‖|F|s‖_∞/(1 − α)``.
3. Gershgorin's theorem for ``S⁻¹(Λ + E)S``, ``S = diag(s)``: every eigenvalue of ``Â`` lies in a disc of centre
   ``λ_i`` and radius ``ψ_i/s_i``.  ``s`` solves ``(diag(−Re λ) − |F|)s = 1`` (the M-matrix test; its accuracy
   does not matter, only ``s > 0``).  ``certified`` is ``Re λ_i + ψ_i/s_i < −margin`` for every ``i``.

A defective or nearly defective eigenvalue makes ``V`` singular to working precision: then ``α ≥ 1`` or the
discs reach the axis, and nothing is certified.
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
        ``True`` only if ``A + margin·I`` is proven Hurwitz (a Lyapunov matrix or Gershgorin discs in the eigenvector
        basis, with rigorous rounding bounds).
    abscissa : float
        Spectral abscissa of ``A`` computed by the QR algorithm (an estimate, not certified).
    bound : float
        The rigorous bound ``η`` on the floating-point error of ``AᵀX̂ + X̂A`` (scaled coordinates); for
        ``"eigenvector-gershgorin"`` the largest Gershgorin radius.
    method : str
        ``"lyapunov"``, ``"lyapunov-refined"``, ``"lyapunov-blockdiag"``, ``"eigenvector-gershgorin"`` or
        ``"none"`` (the computed eigenvalues already fail).
    residual : float
        ``‖ÂᵀX̂ + X̂Â + I‖_F`` of the certificate candidate (scaled coordinates); for ``"eigenvector-gershgorin"``
        the bound ``α`` on ``‖I − WV‖_∞``.
    x_min_eig : float
        Rigorous lower bound on ``λ_min(X̂)`` (``-inf`` when none was found), in units of ``λ_max(X̂)``; ``nan``
        for ``"eigenvector-gershgorin"``.
    lyap_max_eig : float
        Rigorous upper bound on ``λ_max(ÂᵀX̂ + X̂Â)`` (negative certifies; ``+inf`` when none was found); for
        ``"eigenvector-gershgorin"`` the proved bound on ``max Re λ + margin`` (scaled coordinates).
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


def _longdouble_roundoff() -> float:
    """Unit roundoff of ``numpy.longdouble`` as the arithmetic delivers it, checked by one addition."""
    one = np.longdouble(1)
    u = float(np.finfo(np.longdouble).eps) / 2
    while u < UNIT_ROUNDOFF and (one + np.longdouble(2 * u)) - one != np.longdouble(2 * u):
        u *= 2.0
    return max(u, 2.0 ** -113)


#: Unit roundoff of ``numpy.longdouble``: 2⁻⁶⁴ for x87 extended precision, 2⁻⁵³ where long double is double (or
#: where the x87 precision control rounds to 53 bits).
LONGDOUBLE_ROUNDOFF = _longdouble_roundoff()


def _gamma_ld(k: int) -> float:
    """``γ_k`` of long-double arithmetic."""
    ku = k * LONGDOUBLE_ROUNDOFF
    return np.inf if ku >= 0.5 else ku / (1.0 - ku)


#: Largest order at which the eigenvector certificate is tried: its extended-precision products run without BLAS
#: (about 0.1 s at n = 240, 2 s at n = 400, growing as n³).
EIGENVECTOR_MAX_ORDER = 400


def _eigenvector_certificate(ab: np.ndarray, m: float) -> tuple[bool, float, float, float]:
    """Gershgorin discs of ``V⁻¹ÂV`` with rigorous bounds (module docstring): ``(ok, α, largest radius, proved
    bound on max Re λ + margin)``; ``ok`` proves every eigenvalue of ``ab`` has real part ``< −m``."""
    n = ab.shape[0]
    fail = (False, np.inf, np.inf, np.inf)
    if n > EIGENVECTOR_MAX_ORDER:
        return fail
    try:
        w, V = scipy.linalg.eig(ab, check_finite=False)
    except (np.linalg.LinAlgError, ValueError):
        return fail
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(V))):
        return fail
    norms = np.linalg.norm(V, axis=0)
    if not np.all(norms > 0):
        return fail
    V = V / norms
    try:
        W = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return fail
    if not np.all(np.isfinite(W)):
        return fail
    LD = np.longdouble
    gl = _gamma_ld(2 * n + 4)
    aL = ab.astype(LD)
    Vr, Vi = V.real.astype(LD), V.imag.astype(LD)
    lr, li = w.real.astype(LD), w.imag.astype(LD)
    absV = np.abs(Vr) + np.abs(Vi)
    # R = ÂV − VΛ: each entry a sum of n + 2 products, one subtraction
    Rr = aL @ Vr - (Vr * lr - Vi * li)
    Ri = aL @ Vi - (Vr * li + Vi * lr)
    dR = gl * (np.abs(aL) @ absV + 2.0 * absV * (np.abs(lr) + np.abs(li)))
    Rr_d, Ri_d = Rr.astype(float), Ri.astype(float)
    # rounding to double, and the evaluation of the (non-negative) bound itself
    dR = _up(1.0, 4 * n) * (dR.astype(float) + UNIT_ROUNDOFF * (np.abs(Rr_d) + np.abs(Ri_d))) + TINY
    # G = I − WV: each entry a sum of 2n products and the identity
    Wr, Wi = W.real.astype(LD), W.imag.astype(LD)
    absW = np.abs(Wr) + np.abs(Wi)
    Gr = np.eye(n, dtype=LD) - (Wr @ Vr - Wi @ Vi)
    Gi = -(Wr @ Vi + Wi @ Vr)
    dG = gl * (absW @ absV + np.eye(n, dtype=LD))
    Gabs = _up(1.0, 4 * n) * (np.abs(Gr) + np.abs(Gi) + dG).astype(float) + TINY
    g = _up(1.0, n) * Gabs.sum(axis=1)
    alpha = float(np.max(g))
    if not alpha < 1.0:
        return (False, alpha, np.inf, np.inf)
    # F = W R in double, each part one dot product of length 2n: [Wr, −Wi]·[Rr; Ri] and [Wr, Wi]·[Ri; Rr]
    Wd_r, Wd_i = W.real, W.imag
    Fr = np.hstack([Wd_r, -Wd_i]) @ np.vstack([Rr_d, Ri_d])
    Fi = np.hstack([Wd_r, Wd_i]) @ np.vstack([Ri_d, Rr_d])
    absWd = np.abs(Wd_r) + np.abs(Wd_i)
    absR = np.abs(Rr_d) + np.abs(Ri_d)
    dF = _gamma(2 * n + 2) * (absWd @ absR) + absWd @ dR
    Fabs = _up(1.0, 4 * n) * (np.abs(Fr) + np.abs(Fi) + dF) + TINY
    # decay rates −Re λ − m, rounded down
    d = (-w.real - m) * (1.0 - 4.0 * UNIT_ROUNDOFF)
    if not np.all(d > 0):
        return (False, alpha, np.inf, float(np.max(w.real)) + m)
    try:
        s = np.linalg.solve(np.diag(d) - Fabs, np.ones(n))
    except np.linalg.LinAlgError:
        s = None
    if s is None or not np.all(np.isfinite(s)) or not np.all(s > 0):
        s = 1.0 / d
    phi = _up(1.0, n) * (Fabs @ s)
    psi = _up(1.0, 4) * (phi + g * (_up(float(np.max(phi)), 2) / ((1.0 - alpha) * (1.0 - UNIT_ROUNDOFF))))
    radius = _up(1.0, 2) * psi / s
    ok = bool(np.all(d * s * (1.0 - 2.0 * UNIT_ROUNDOFF) > psi))
    return ok, alpha, float(np.max(radius)), float(np.max(-d + radius))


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


#: The candidates :func:`certify_hurwitz` tries, in this order.
CERTIFICATE_METHODS = ("lyapunov", "eigenvectors")


def certify_hurwitz(A: Any, *, margin: float = 0.0,
                    methods: tuple[str, ...] = CERTIFICATE_METHODS) -> StabilityCertificate:
    """Prove that every eigenvalue of ``A`` has real part ``< −margin``, rigorously in floating point.

    Parameters
    ----------
    A : array_like or control.StateSpace
        Square real matrix (or a system, whose A matrix is used).
    margin : float, optional
        Required decay rate, finite and ``≥ 0`` (default 0: plain Hurwitz stability).
    methods : tuple of str, optional
        The certificates to try, in order: ``"lyapunov"`` (the Lyapunov matrix, refined, then block-diagonal) and
        ``"eigenvectors"`` (Gershgorin discs in the eigenvector basis, up to order
        :data:`EIGENVECTOR_MAX_ORDER`); default both.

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
    >>> certify_hurwitz(np.array([[-1.0, 100.0], [0.0, -2.0]]), methods=("eigenvectors",)).method
    'eigenvector-gershgorin'
    """
    t0 = time.perf_counter()
    if isinstance(margin, bool) or not isinstance(margin, (int, float, np.integer, np.floating)):
        raise InputError(f"margin must be a finite number >= 0, got {margin!r}")
    margin = float(margin)
    if not np.isfinite(margin) or margin < 0:
        raise InputError(f"margin must be a finite number >= 0, got {margin!r}")
    if isinstance(methods, str) or not methods or any(x not in CERTIFICATE_METHODS for x in methods):
        raise InputError(f"methods must be a non-empty tuple of {CERTIFICATE_METHODS}, got {methods!r}")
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
    best = (False, np.nan, np.nan, -np.inf, np.inf, "none")
    for method in methods:
        found = _lyapunov_certificates(ab, am, m) if method == "lyapunov" else _eigenvector_result(ab, m)
        if found[0]:
            return result(*found)
        if best[5] == "none":
            best = found
    return result(*best)


def _eigenvector_result(ab: np.ndarray, m: float) -> tuple:
    """:func:`_eigenvector_certificate` in the fields of :class:`StabilityCertificate`."""
    ok, alpha, radius, absc_bound = _eigenvector_certificate(ab, m)
    return ok, radius, alpha, np.nan, absc_bound, "eigenvector-gershgorin"


def _lyapunov_certificates(ab: np.ndarray, am: np.ndarray, m: float) -> tuple:
    """The Lyapunov candidates in turn (module docstring): the first certified one, else the failed candidate with
    the smaller bound on ``λ_max(ÂᵀX̂ + X̂Â)``; ``(ok, η, residual, λ_min(X) bound, λ_max(M) bound, method)``."""
    # a candidate whose bounds overflow proves nothing (η = inf): no warning for it
    with np.errstate(over="ignore", invalid="ignore"):
        return _lyapunov_candidates(ab, am, m)


def _lyapunov_candidates(ab: np.ndarray, am: np.ndarray, m: float) -> tuple:
    n = ab.shape[0]
    none = (False, np.nan, np.nan, -np.inf, np.inf, "none")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)   # eigenvalue pairs summing to ~0: no proof anyway
            X = scipy.linalg.solve_continuous_lyapunov(am.T, -np.eye(n))
    except (np.linalg.LinAlgError, ValueError):
        return none
    if not np.all(np.isfinite(X)):
        return none
    X = 0.5 * (X + X.T)
    first = _try(ab, X, m) + ("lyapunov",)
    if first[0]:
        return first
    # one step of iterative refinement on the computed residual
    Rm = am.T @ X + X @ am + np.eye(n)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            dX = scipy.linalg.solve_continuous_lyapunov(am.T, -Rm)
    except (np.linalg.LinAlgError, ValueError):
        return first
    X2 = 0.5 * ((X + dX) + (X + dX).T)
    refined = _try(ab, X2, m) + ("lyapunov-refined",)
    if refined[0]:
        return refined
    for ratio in BLOCK_SPLIT_RATIOS:
        try:
            Xb = _block_candidate(am, ratio)
        except (np.linalg.LinAlgError, ValueError):
            continue
        if not np.all(np.isfinite(Xb)):
            continue
        block = _try(ab, Xb, m) + ("lyapunov-blockdiag",)
        if block[0]:
            return block
    return refined if refined[4] < first[4] else first
