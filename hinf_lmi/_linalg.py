"""Small linear-algebra helpers shared by the synthesis modules (an internal module of hinf_lmi).

:func:`block` is a fast ``numpy.block`` for 2-D float blocks (the synthesis path assembles many tiny block
matrices); :func:`sym` is the symmetric part used wherever an LMI is evaluated; :func:`hinf_hamiltonian` is the
Hamiltonian of the H∞ Riccati equation of a full-information problem, used by the lower bound's existence test and
by the Riccati starting point of the general LMI route; :func:`lqr_coordinates` is the LQR state basis in which the
LMI routes and the lower bound precondition a plant, and :func:`regularised_lqr_basis` the same for a rank-deficient
D12 (the general route's bases, the dual bound's), both from :func:`regularised_lqr`; :func:`norm2` and
:func:`log_span` serve the lower bounds' frequency responses and their grids.  :func:`gebal`, :func:`eigvals`,
:func:`eigh` and :func:`lyap` are LAPACK's ``dgebal``, ``dgeev``, ``dsyevd`` and Bartels–Stewart (``dgees`` +
``dtrsyl``) called directly, for the small matrices of the re-design path; :func:`cond_sym` and
:func:`cond_orthogonal_columns` are condition numbers without an SVD.

``numpy.block`` spends about 15 µs on bookkeeping for a 3×3 arrangement of small arrays; preallocating the result
from the block shapes takes about 3 µs.  Used on the re-design path of :mod:`hinf_lmi.lmi` and
:mod:`hinf_lmi.verify`, whose budget is a few milliseconds per design.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.linalg
from scipy.linalg import lapack


def block(rows: Sequence[Sequence[np.ndarray]]) -> np.ndarray:
    """Assemble a 2-D block matrix from a list of rows of 2-D arrays (same semantics as ``numpy.block``).

    Parameters
    ----------
    rows : sequence of sequences of array_like
        Every block is (or converts to) a 2-D float array; blocks in a row share their height, blocks in a
        column their width.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ValueError
        If the block shapes are inconsistent.
    """
    mats = [[np.atleast_2d(np.asarray(b, dtype=float)) for b in row] for row in rows]
    heights = [row[0].shape[0] for row in mats]
    widths = [b.shape[1] for b in mats[0]]
    out = np.empty((sum(heights), sum(widths)))
    r0 = 0
    for row, h in zip(mats, heights):
        if len(row) != len(widths):
            raise ValueError("every block row needs the same number of blocks")
        c0 = 0
        for b, w in zip(row, widths):
            if b.shape != (h, w):
                raise ValueError(f"block of shape {b.shape} where ({h}, {w}) is needed")
            out[r0:r0 + h, c0:c0 + w] = b
            c0 += w
        r0 += h
    return out


def sym(M: Any) -> Any:
    """The symmetric part ``(M + Mᵀ)/2`` (numpy arrays and cvxpy expressions alike)."""
    return (M + M.T) / 2


def hinf_hamiltonian(A: np.ndarray, B: np.ndarray, C1: np.ndarray, D1: np.ndarray, nw: int,
                     g: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The H∞ Hamiltonian ``H = [A_R, −G_R; −Q_R, −A_Rᵀ]`` of the full-information problem ``x' = Ax + B[w; u]``,
    ``z = C1 x + D1 [w; u]`` at level γ = ``g``, as its pieces ``(A_R, Q_R, G_R)``.

    With ``R = D1ᵀD1 − diag(γ²I_nw, 0)``: ``A_R = A − B R⁻¹D1ᵀC1``, ``G_R = B R⁻¹Bᵀ``,
    ``Q_R = C1ᵀ(I − D1 R⁻¹D1ᵀ)C1`` (Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, §17.3, the general
    case); its stabilising solution X solves ``A_RᵀX + XA_R − XG_RX + Q_R = 0``.  The dual (filter) Hamiltonian is
    this one of the transposed data.

    Parameters
    ----------
    A, B, C1, D1 : numpy.ndarray
        State matrix, ``[B1 B2]``, ``C1`` and ``[D11 D12]`` (D12 of full column rank, so that R is invertible).
    nw : int
        Number of disturbance inputs (the first columns of B and D1).
    g : float
        The level γ.

    Returns
    -------
    tuple of numpy.ndarray
        ``(A_R, Q_R, G_R)``, Q_R and G_R symmetric.

    Raises
    ------
    numpy.linalg.LinAlgError
        R is singular (γ equals a singular value of the feedthrough or D12 lacks full column rank).

    Examples
    --------
    >>> import numpy as np
    >>> AR, QR, GR = hinf_hamiltonian(np.array([[-1.0]]), np.array([[1.0, 1.0]]), np.array([[1.0], [0.0]]),
    ...                               np.array([[0.0, 0.0], [0.0, 1.0]]), 1, 2.0)
    >>> float(AR[0, 0]), float(QR[0, 0]), float(GR[0, 0])
    (-1.0, 1.0, 0.75)
    """
    m = B.shape[1]
    J = np.zeros((m, m))
    J[:nw, :nw] = g * g * np.eye(nw)
    R = D1.T @ D1 - J
    n = A.shape[0]
    Ri = np.linalg.solve(R, np.hstack([D1.T @ C1, B.T]))
    Ri_D1tC1, Ri_Bt = Ri[:, :n], Ri[:, n:]
    AR = A - B @ Ri_D1tC1
    GR = B @ Ri_Bt
    QR = C1.T @ C1 - C1.T @ D1 @ Ri_D1tC1
    return AR, 0.5 * (QR + QR.T), 0.5 * (GR + GR.T)


def trim_leading_zeros(a: np.ndarray) -> np.ndarray:
    """``numpy.trim_zeros(a, "f")`` for a 1-D array (a polynomial's coefficients), about six times faster.

    Examples
    --------
    >>> trim_leading_zeros(np.array([0.0, 0.0, 1.0, 0.0]))
    array([1., 0.])
    """
    nz = np.flatnonzero(a)
    return a[nz[0]:] if nz.size else a[:0]


def lqr_coordinates(A: np.ndarray, B2: np.ndarray, C1: np.ndarray, D12: np.ndarray) -> np.ndarray:
    """T with Tᵀ X2 T = I, X2 the LQR (H2 state-feedback) Riccati solution; identity if it fails.

    X2 comes from the stable invariant subspace of the Hamiltonian matrix, by an eigendecomposition (numpy
    only): it is only a preconditioner, so speed matters more than the last digits, and scipy's
    ``solve_continuous_are`` is slow on tiny matrices.
    """
    n = A.shape[0]
    Qc = C1.T @ C1
    Qc = Qc + 1e-10 * max(np.trace(Qc) / max(n, 1), 1e-300) * np.eye(n)
    Rr = D12.T @ D12
    Sc = C1.T @ D12
    try:
        Ri = np.linalg.inv(Rr)
        Ah = A - B2 @ Ri @ Sc.T
        H = block([[Ah, -B2 @ Ri @ B2.T], [-(Qc - Sc @ Ri @ Sc.T), -Ah.T]])
        w, V = np.linalg.eig(H)
        stable = np.argsort(w.real)[:n]
        if np.any(w.real[stable] >= 0):
            raise np.linalg.LinAlgError("no stabilizing solution")
        V1, V2 = V[:n, stable], V[n:, stable]
        X = np.real(np.linalg.solve(V1.T, V2.T)).T
        w, U = eigh(sym(X))
        if w[0] <= 0 or not np.isfinite(w).all():
            raise np.linalg.LinAlgError("not positive definite")
        return U / np.sqrt(w)
    except (np.linalg.LinAlgError, ValueError):
        return np.eye(n)


def regularised_lqr_basis(A: np.ndarray, B2: np.ndarray, C1: np.ndarray, D12: np.ndarray, q_reg: float,
                          r_reg: float) -> np.ndarray | None:
    """T with ``TᵀXT = I``, X the stabilising solution of the LQR Riccati equation with state weight
    ``C1ᵀC1 + q_reg·I``, control weight ``D12ᵀD12 + r_reg·I`` and cross term ``C1ᵀD12`` (any D12: the
    regularisation makes the control weight definite); None when scipy's solver fails or X is not positive
    definite.  A preconditioner only: any invertible T leaves γ_opt unchanged.

    Examples
    --------
    >>> T = regularised_lqr_basis(-np.eye(1), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)), 0.0, 1.0)
    >>> round(float(T[0, 0]), 6)    # X = √2 − 1 for x' = −x + u, cost x² + u²
    1.553774
    """
    try:
        X = regularised_lqr(A, B2, C1.T @ C1, D12.T @ D12, C1.T @ D12, q_reg, r_reg)
    except (np.linalg.LinAlgError, ValueError):
        return None
    w, U = np.linalg.eigh(sym(X))
    if not (np.isfinite(w).all() and w[0] > 0):
        return None
    return U / np.sqrt(w)[None, :]


def regularised_lqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, S: np.ndarray, q_reg: float,
                    r_reg: float) -> np.ndarray:
    """The stabilising solution X of the LQR Riccati equation with weights ``Q + q_reg·I``, ``R + r_reg·I`` and
    cross term S (scipy's ``solve_continuous_are``): the basis of :func:`regularised_lqr_basis`, the gains of the
    interpolation bound's Youla factors.

    Raises
    ------
    numpy.linalg.LinAlgError, ValueError
        scipy's solver fails (no stabilising solution, or too ill-conditioned).

    Examples
    --------
    >>> round(float(regularised_lqr(-np.eye(1), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)),
    ...                             np.zeros((1, 1)), 0.0, 1.0)[0, 0]), 6)    # √2 − 1
    0.414214
    """
    n, m = B.shape
    return scipy.linalg.solve_continuous_are(A, B, sym(Q) + q_reg * np.eye(n), R + r_reg * np.eye(m), s=S)


def norm2(M: np.ndarray) -> float:
    """Spectral norm, without an SVD for a vector (0 for an empty matrix).

    Examples
    --------
    >>> norm2(np.array([[3.0], [4.0]])), norm2(np.zeros((0, 2)))
    (5.0, 0.0)
    """
    if M.size == 0:
        return 0.0
    if min(M.shape) == 1:
        return float(np.sqrt(np.sum(np.abs(M) ** 2)))
    return float(np.linalg.norm(M, 2))


def log_span(magnitudes: Any, decades: float, count: int) -> np.ndarray:
    """``count`` logarithmically spaced values from ``decades`` below the smallest to ``decades`` above the largest
    of the finite positive ``magnitudes`` (around 1 when there are none): the frequencies or radii that span a
    plant's poles and zeros.

    Examples
    --------
    >>> log_span([0.1, 10.0], 1.0, 5)
    array([1.e-02, 1.e-01, 1.e+00, 1.e+01, 1.e+02])
    """
    r = np.asarray(magnitudes, dtype=float).ravel()
    r = r[np.isfinite(r) & (r > 0)]
    lo, hi = (np.log10(r.min()), np.log10(r.max())) if r.size else (0.0, 0.0)
    return np.logspace(lo - decades, hi + decades, count)


def _finite_square(a: np.ndarray, what: str) -> np.ndarray:
    """``a`` as a float array, checked square and finite (``LinAlgError`` naming ``what`` otherwise)."""
    a = np.asarray(a, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise np.linalg.LinAlgError(f"{what} needs a square matrix, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise np.linalg.LinAlgError(f"{what}: the matrix has non-finite entries")
    return a


def gebal(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """LAPACK ``dgebal``, scaling only (no permutation): ``(T⁻¹ A T, diag(T))`` with T a diagonal of powers of 2
    (``scipy.linalg.matrix_balance(a, permute=False)`` without its input handling).

    Examples
    --------
    >>> a = np.array([[1.0, 1024.0], [1.0 / 1024.0, 1.0]])
    >>> ab, t = gebal(a)
    >>> bool(np.array_equal(ab, a * t[None, :] / t[:, None])), bool(np.ptp(np.abs(ab)) < np.ptp(np.abs(a)))
    (True, True)
    """
    if a.shape[0] == 0:
        return a, np.ones(0)
    ba, _, _, scale, info = lapack.dgebal(a, scale=1, permute=0)
    if info != 0:  # pragma: no cover - dgebal only fails on invalid arguments
        return a, np.ones(a.shape[0])
    return ba, scale


def eigvals(a: np.ndarray) -> np.ndarray:
    """The eigenvalues of a square matrix, as ``numpy.linalg.eigvals`` (a real array when they are all real, else
    complex): for real data LAPACK ``dgeev`` called directly, a third of numpy's time on a 6×6 matrix (8 against
    22 µs); complex data goes to numpy.

    Raises
    ------
    numpy.linalg.LinAlgError
        Non-finite entries, a non-square matrix, or no convergence.

    Examples
    --------
    >>> np.sort(eigvals(np.array([[0.0, 1.0], [-2.0, -3.0]])).real).tolist()
    [-2.0, -1.0]
    """
    if np.iscomplexobj(a):      # complex data: numpy's routine (zgeev)
        return np.linalg.eigvals(a)
    a = _finite_square(a, "eigvals")
    if a.shape[0] == 0:
        return np.zeros(0)
    wr, wi, _vl, _vr, info = lapack.dgeev(a, compute_vl=0, compute_vr=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"eigvals: dgeev did not converge (info {info})")
    return wr + 1j * wi if wi.any() else wr


def eigh(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and orthonormal eigenvectors of a symmetric (Hermitian) matrix from its lower
    triangle, as ``numpy.linalg.eigh``: for real data LAPACK ``dsyevd`` called directly (5 against 12 µs on a 6×6
    matrix); complex data goes to numpy.  Like numpy's, it
    does not check the entries for NaN (non-finite entries give non-finite results).

    Raises
    ------
    numpy.linalg.LinAlgError
        A non-square matrix, or no convergence.

    Examples
    --------
    >>> w, v = eigh(np.array([[2.0, 1.0], [1.0, 2.0]]))
    >>> w.tolist()
    [1.0, 3.0]
    """
    if np.iscomplexobj(a):      # Hermitian data: numpy's routine (zheevd)
        return np.linalg.eigh(a)
    return _dsyevd(a, "eigh", vectors=True)


def eigvalsh(a: np.ndarray) -> np.ndarray:
    """Eigenvalues (ascending) of a symmetric matrix from its lower triangle, as ``numpy.linalg.eigvalsh``: :func:`eigh`
    without the eigenvectors (the same ``dsyevd`` call, the same eigenvalues and the same errors).

    Examples
    --------
    >>> eigvalsh(np.array([[2.0, 1.0], [1.0, 2.0]])).tolist()
    [1.0, 3.0]
    """
    if np.iscomplexobj(a):
        return np.linalg.eigvalsh(a)
    return _dsyevd(a, "eigvalsh", vectors=False)


def _dsyevd(a: Any, what: str, *, vectors: bool) -> Any:
    """LAPACK ``dsyevd`` on the lower triangle of a real square matrix: ``(w, v)`` with ``vectors``, else ``w``."""
    a = np.asarray(a, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise np.linalg.LinAlgError(f"{what} needs a square matrix, got shape {a.shape}")
    if a.shape[0] == 0:
        return (np.zeros(0), np.zeros((0, 0))) if vectors else np.zeros(0)
    w, v, info = lapack.dsyevd(a, compute_v=int(vectors), lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"{what}: dsyevd did not converge (info {info})")
    return (w, v) if vectors else w


def lyap(A: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """The solution X of ``A X + X Aᵀ = Q`` (real data), as ``scipy.linalg.solve_continuous_lyapunov``: the same
    Bartels–Stewart algorithm (real Schur form of A by ``dgees``, the triangular equation by ``dtrsyl``) without
    its input handling, a quarter of its time on small matrices (20 against 76 µs).

    Where A and −A have (nearly) common eigenvalues LAPACK perturbs them and returns an approximate solution, as
    scipy's function does (scipy also warns); the callers check the residual.

    Raises
    ------
    numpy.linalg.LinAlgError
        Non-finite entries, a Q not of A's shape, or a Schur form that did not converge.

    Examples
    --------
    >>> X = lyap(np.array([[-1.0, 0.0], [0.0, -2.0]]), -np.eye(2))
    >>> np.round(X, 12).tolist()
    [[0.5, 0.0], [0.0, 0.25]]
    """
    A = _finite_square(A, "lyap")
    Q = np.asarray(Q, dtype=float)
    if Q.shape != A.shape or not np.isfinite(Q).all():
        raise np.linalg.LinAlgError(f"lyap: Q must be finite and of A's shape {A.shape}, got {Q.shape}")
    if A.shape[0] == 0:
        return np.zeros_like(A)
    T, _sdim, _wr, _wi, Z, _work, info = lapack.dgees(lambda x, y: None, A, compute_v=1, sort_t=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"lyap: dgees did not converge (info {info})")
    Y, scale, info = lapack.dtrsyl(T, T, Z.T @ Q @ Z, tranb="T")
    if info < 0 or not scale > 0:
        raise np.linalg.LinAlgError(f"lyap: dtrsyl failed (info {info})")
    return (Z @ Y @ Z.T) / scale


def cond_sym(X: np.ndarray) -> float:
    """The 2-norm condition number of a real symmetric matrix, ``max |λ| / min |λ|`` (its singular values are the
    moduli of its eigenvalues), from ``eigvalsh`` instead of ``numpy.linalg.cond``'s SVD; ``inf`` when singular.

    Examples
    --------
    >>> cond_sym(np.array([[4.0, 0.0], [0.0, -0.5]]))
    8.0
    """
    m = np.abs(eigvalsh(X))
    return float(m.max() / m.min()) if m.size and m.min() > 0 else (1.0 if not m.size else float("inf"))


def cond_orthogonal_columns(T: np.ndarray) -> float:
    """The 2-norm condition number of a matrix whose columns are mutually orthogonal (``U·diag(d)`` with U
    orthogonal, as :func:`lqr_coordinates` returns): its singular values are the column norms.

    Examples
    --------
    >>> cond_orthogonal_columns(np.array([[0.0, 2.0], [-0.5, 0.0]]))
    4.0
    """
    if not T.size:
        return 1.0
    norms = np.sqrt((T * T).sum(axis=0))
    return float(norms.max() / norms.min()) if norms.min() > 0 else float("inf")


def poly_roots(p: np.ndarray) -> np.ndarray:
    """The roots of the polynomial with coefficients ``p`` (highest power first), as ``numpy.roots``: the
    eigenvalues of its companion matrix, by :func:`eigvals` (a fifth of ``numpy.roots``'s time on a quadratic).

    Examples
    --------
    >>> np.sort(poly_roots(np.array([1.0, -3.0, 2.0, 0.0]))).tolist()
    [0.0, 1.0, 2.0]
    """
    p = np.atleast_1d(np.asarray(p, dtype=float))
    nz = np.flatnonzero(p)
    if nz.size == 0:
        return np.zeros(0)
    trailing = p.size - 1 - nz[-1]
    p = p[nz[0]:nz[-1] + 1]
    k = p.size - 1
    if k == 0:
        return np.zeros(trailing)
    comp = np.zeros((k, k))
    comp[0] = -p[1:] / p[0]
    comp[1:, :-1] = np.eye(k - 1)
    r = eigvals(comp)
    return np.concatenate([r, np.zeros(trailing)]) if trailing else r
