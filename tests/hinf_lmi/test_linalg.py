"""The direct LAPACK helpers of :mod:`hinf_lmi._linalg` against numpy's and scipy's functions they replace on the
re-design path."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from hinf_lmi._linalg import cond_orthogonal_columns, cond_sym, eigh, eigvals, eigvalsh, gebal, lyap, poly_roots

#: Both sides run the same LAPACK algorithm (dgeev, dsyevd, Bartels–Stewart) possibly from different OpenBLAS
#: builds: they agree to rounding, a few units of 1e-16 relative to the matrix norm, times the order.
SAME_ALGORITHM_RTOL = 1e-12
#: A Lyapunov solution's residual relative to ‖A‖‖X‖ (backward stable solver).
LYAP_RESIDUAL_RTOL = 1e-12

SIZES = (1, 2, 5, 9, 16)


def _rng(n: int) -> np.random.Generator:
    return np.random.default_rng(1000 + n)


@pytest.mark.parametrize("n", SIZES)
def test_eigvals_matches_numpy(n):
    a = _rng(n).standard_normal((n, n))
    ours, ref = np.sort_complex(eigvals(a)), np.sort_complex(np.linalg.eigvals(a))
    assert ours.shape == ref.shape
    assert np.max(np.abs(ours - ref)) <= SAME_ALGORITHM_RTOL * n * np.linalg.norm(a)
    # real eigenvalues come back as a real array, as numpy's do
    sym = a + a.T
    assert eigvals(sym).dtype == np.linalg.eigvals(sym).dtype == np.float64


@pytest.mark.parametrize("n", SIZES)
def test_eigh_matches_numpy(n):
    a = _rng(n).standard_normal((n, n))
    s = a + a.T
    w, v = eigh(s)
    w_ref = np.linalg.eigh(s)[0]
    assert np.all(np.diff(w) >= 0)
    assert np.max(np.abs(w - w_ref)) <= SAME_ALGORITHM_RTOL * n * np.linalg.norm(s)
    assert np.max(np.abs(s @ v - v * w)) <= SAME_ALGORITHM_RTOL * n * np.linalg.norm(s)
    assert np.max(np.abs(v.T @ v - np.eye(n))) <= SAME_ALGORITHM_RTOL * n


@pytest.mark.parametrize("n", SIZES)
def test_eigvalsh_matches_numpy(n):
    a = _rng(n).standard_normal((n, n))
    s = a + a.T
    w = eigvalsh(s)
    assert np.all(np.diff(w) >= 0)
    assert np.max(np.abs(w - np.linalg.eigvalsh(s))) <= SAME_ALGORITHM_RTOL * n * np.linalg.norm(s)
    # the same eigenvalues as eigh's (one LAPACK routine, with and without the vectors)
    assert np.max(np.abs(w - eigh(s)[0])) <= SAME_ALGORITHM_RTOL * n * np.linalg.norm(s)


@pytest.mark.parametrize("n", SIZES)
def test_lyap_matches_scipy(n):
    rng = _rng(n)
    A = rng.standard_normal((n, n)) - (n + 1) * np.eye(n)
    Q = rng.standard_normal((n, n))
    Q = Q + Q.T
    X = lyap(A, Q)
    ref = scipy.linalg.solve_continuous_lyapunov(A, Q)
    scale = np.linalg.norm(A) * np.linalg.norm(X)
    assert np.max(np.abs(A @ X + X @ A.T - Q)) <= LYAP_RESIDUAL_RTOL * n * scale
    assert np.max(np.abs(X - ref)) <= SAME_ALGORITHM_RTOL * n * np.linalg.norm(ref) * np.linalg.cond(A)


def test_gebal_is_a_diagonal_similarity():
    a = np.array([[1.0, 1e6, 0.0], [1e-6, 2.0, 1e3], [0.0, 1e-3, 3.0]])
    ab, t = gebal(a)
    assert np.array_equal(ab, a * t[None, :] / t[:, None])   # powers of two: exact
    assert np.all(np.log2(t) == np.round(np.log2(t)))
    assert np.max(np.abs(ab)) < np.max(np.abs(a))
    assert gebal(np.zeros((0, 0)))[1].shape == (0,)


@pytest.mark.parametrize("p", [[1.0, -3.0, 2.0], [2.0, 0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0], [3.0], [0.0, 5.0]])
def test_poly_roots_matches_numpy(p):
    ours, ref = np.sort_complex(poly_roots(np.array(p))), np.sort_complex(np.roots(p))
    assert ours.shape == ref.shape
    assert np.max(np.abs(ours - ref), initial=0.0) <= SAME_ALGORITHM_RTOL * 10


def test_condition_numbers_match_numpy():
    rng = _rng(6)
    s = rng.standard_normal((6, 6))
    s = s + s.T
    assert cond_sym(s) == pytest.approx(np.linalg.cond(s), rel=1e-10)
    q, _ = np.linalg.qr(rng.standard_normal((6, 6)))
    T = q * np.array([1e-3, 1.0, 2.0, 5.0, 7.0, 30.0])
    assert cond_orthogonal_columns(T) == pytest.approx(np.linalg.cond(T), rel=1e-10)
    assert cond_sym(np.zeros((2, 2))) == np.inf and cond_sym(np.zeros((0, 0))) == 1.0


@pytest.mark.parametrize("bad", [np.array([[1.0, np.nan], [0.0, 1.0]]), np.ones((2, 3))])
def test_bad_matrices_raise_linalg_errors(bad):
    with pytest.raises(np.linalg.LinAlgError):
        eigvals(bad)
    with pytest.raises(np.linalg.LinAlgError):
        lyap(bad, np.eye(bad.shape[0]))
    if bad.shape[0] != bad.shape[1]:
        with pytest.raises(np.linalg.LinAlgError):
            eigh(bad)
        with pytest.raises(np.linalg.LinAlgError):
            eigvalsh(bad)


def test_lqr_coordinates_have_orthogonal_columns(paper_problem):
    """The γ step reports cond(T) of its LQR basis from the column norms: exact because the basis is U·diag(d)."""
    from hinf_lmi import generalized_plant, split_plant
    from hinf_lmi._linalg import lqr_coordinates

    P, nmeas, ncon = generalized_plant(*paper_problem)
    b = split_plant(P, nmeas, ncon)
    T = lqr_coordinates(b.A, b.B2, b.C1, b.D12)
    assert not np.allclose(T, np.eye(T.shape[0]))      # the LQR solution exists here: not the identity fallback
    assert cond_orthogonal_columns(T) == pytest.approx(np.linalg.cond(T), rel=1e-10)


def test_complex_data_keeps_its_imaginary_part():
    """Complex matrices go to numpy's complex routines (a real LAPACK call would drop the imaginary part)."""
    a = np.array([[0.0, 1.0j], [1.0j, 0.0]])
    assert np.allclose(np.sort_complex(eigvals(a)), np.sort_complex(np.linalg.eigvals(a)))
    h = np.array([[2.0, 1.0j], [-1.0j, 2.0]])
    w, v = eigh(h)
    assert np.allclose(w, [1.0, 3.0]) and np.allclose(h @ v, v * w)
    assert np.allclose(eigvalsh(h), [1.0, 3.0])
