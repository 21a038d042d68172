"""Tests of the rigorous Hurwitz certificate (hinf_lmi.certificate).

Unstable matrices are built so that their instability is exact for the stored floating-point numbers:
block-triangular matrices with exact diagonal blocks, Laplacian-type matrices with exactly representable row sums
(``A·1 = λ·1`` holds exactly), and similarities by permutations and powers of two (exact in binary arithmetic).
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
import scipy.linalg

import hinf_lmi
from hinf_lmi.certificate import StabilityCertificate, certify_hurwitz, pd_lower_bound
from hinf_lmi.errors import InputError

#: Abscissa (relative to the spectral radius) at which every test matrix must be certified (the requirement).
CERTIFY_REL_ABSCISSA = 1e-6
#: Largest order at which certification is required.
N_MAX = 60
#: Strength of the random triangular coupling of the non-normal test matrices.  At 0.5 their distance to instability
#: min σ_min(A − jωI) is 4e-8·‖A‖ or more; at 1.0 it drops to 1e-9·‖A‖ for n ≥ 48 and the Lyapunov matrix of
#: AᵀX + XA = −I becomes too ill-conditioned (cond > 1e14) for a double-precision proof.
COUPLING = 0.5


def _exact_similarity(T: np.ndarray, rng: np.random.Generator, spread: int = 6) -> np.ndarray:
    """``P D⁻¹ T D Pᵀ`` with P a random permutation and D random powers of two: computed exactly."""
    n = T.shape[0]
    d = 2.0 ** rng.integers(-spread, spread + 1, size=n)
    A = T / d[:, None] * d[None, :]
    p = rng.permutation(n)
    return A[np.ix_(p, p)]


def _random_stable(n: int, rel: float, rng: np.random.Generator, coupling: float) -> np.ndarray:
    """Dense random matrix with spectral abscissa −rel·ρ: V (T) V⁻¹, T quasi-triangular with a random coupling."""
    blocks = []
    while sum(b.shape[0] for b in blocks) < n:
        w = 10 ** rng.uniform(-1, 1)
        if n - sum(b.shape[0] for b in blocks) >= 2 and rng.random() < 0.5:
            z = rng.uniform(0.0, 0.5)
            blocks.append(np.array([[-z * w, w], [-w, -z * w]]))
        else:
            blocks.append(np.array([[-w]]))
    T = scipy.linalg.block_diag(*blocks)
    T = T + coupling * np.triu(rng.standard_normal((n, n)), 2) / np.sqrt(n)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    V = Q * 10 ** rng.uniform(-1, 1, size=n)
    A = V @ T @ np.linalg.inv(V)
    ev = np.linalg.eigvals(A)
    return A - (ev.real.max() + rel * np.abs(ev).max()) * np.eye(n)


@pytest.mark.parametrize("n", [1, 2, 5, 12, 20, 33, 48, 60])
@pytest.mark.parametrize("coupling", [0.0, COUPLING])
def test_random_stable_matrices_certified(n, coupling):
    rng = np.random.default_rng(1000 * n + int(10 * coupling))
    for _ in range(3):
        A = _random_stable(n, CERTIFY_REL_ABSCISSA, rng, coupling)
        c = certify_hurwitz(A)
        assert isinstance(c, StabilityCertificate)
        assert c.certified, (n, coupling, c)
        assert c.lyap_max_eig < 0 and c.x_min_eig > 0


def _siso_mixsyn_loops():
    """Closed loops of random SISO mixed-sensitivity designs (SLICOT Riccati controllers), orders 12 to 48."""
    rng = np.random.default_rng(7)
    loops = []
    for k in (2, 6, 10, 14, 18, 22):
        blocks = []
        while sum(b.shape[0] for b in blocks) < k:
            w = 10 ** rng.uniform(-1, 2)
            if k - sum(b.shape[0] for b in blocks) >= 2 and rng.random() < 0.6:
                z = rng.uniform(0.05, 0.9)
                s = w * np.sqrt(1 - z * z)
                blocks.append(np.array([[-z * w, s], [-s, -z * w]]))
            else:
                blocks.append(np.array([[-w]]))
        G = ct.ss(scipy.linalg.block_diag(*blocks), rng.standard_normal((k, 1)), rng.standard_normal((1, k)), 0)
        d = hinf_lmi.mixsyn(G, ct.tf([1, 10], [10, 0.1]), 0.1, ct.tf([1, 1], [0.01, 10]), method="riccati")
        loops.append(np.asarray(d.closed_loop.A))
    return loops


def test_mixsyn_closed_loops_certified_at_the_margin():
    loops = _siso_mixsyn_loops()
    assert max(L.shape[0] for L in loops) == 48
    for L in loops:
        ev = np.linalg.eigvals(L)
        assert certify_hurwitz(L).certified
        # moved to abscissa −1e-6·ρ, keeping the closed loop's non-normality
        Ls = L - (ev.real.max() + CERTIFY_REL_ABSCISSA * np.abs(ev).max()) * np.eye(L.shape[0])
        c = certify_hurwitz(Ls)
        assert c.certified, (L.shape[0], c)


def _laplacian(n: int, lam: float, rng: np.random.Generator) -> np.ndarray:
    """``λ I − L`` with L a directed-graph Laplacian of dyadic weights: ``A·1 = λ·1`` exactly, abscissa λ."""
    W = rng.integers(0, 1025, size=(n, n)) * 2.0 ** -10 * (rng.random((n, n)) < 0.3)
    W[np.arange(n), (np.arange(n) + 1) % n] += 0.5          # a cycle: strongly connected, 0 a simple root of L
    np.fill_diagonal(W, 0.0)
    A = W.copy()
    A[np.diag_indices(n)] = lam - W.sum(axis=1)
    assert np.all(A.sum(axis=1) == lam)                      # the row sums are exact
    return A


@pytest.mark.parametrize("n", [3, 10, 30, 60])
@pytest.mark.parametrize("rel", [1e-9, 1e-12])
def test_laplacian_just_unstable_never_certified(n, rel):
    rng = np.random.default_rng(n)
    for _ in range(3):
        A0 = _laplacian(n, 0.0, rng)
        rho = float(np.abs(np.linalg.eigvals(A0)).max())
        lam = 2.0 ** np.round(np.log2(rel * rho))
        A = _laplacian(n, lam, rng)
        assert not certify_hurwitz(A).certified
        assert not certify_hurwitz(_exact_similarity(A, rng)).certified
        # the eigenvalue 0 (λ = 0) is not Hurwitz either
        assert not certify_hurwitz(A0).certified


@pytest.mark.parametrize("n", [10, 60])
def test_laplacian_stable_side(n):
    rng = np.random.default_rng(100 + n)
    A0 = _laplacian(n, 0.0, rng)
    rho = float(np.abs(np.linalg.eigvals(A0)).max())
    lam = -(2.0 ** np.ceil(np.log2(CERTIFY_REL_ABSCISSA * rho)))
    A = _laplacian(n, lam, rng)
    assert certify_hurwitz(A).certified
    assert certify_hurwitz(_exact_similarity(A, rng)).certified


def _block_triangular(diag_blocks, rng, coupling=1.0):
    T = scipy.linalg.block_diag(*diag_blocks)
    n = T.shape[0]
    mask = np.triu(np.ones((n, n)), 1).astype(bool)
    mask &= ~scipy.linalg.block_diag(*[np.ones(b.shape, bool) for b in diag_blocks])
    T[mask] = coupling * np.round(rng.standard_normal(mask.sum()) * 2 ** 10) * 2.0 ** -10
    return T


def _stable_filler(k, rng):
    return [np.array([[-(1 + np.round(rng.random() * 2 ** 10) * 2.0 ** -10)]]) for _ in range(k)]


@pytest.mark.parametrize("size", [2, 4, 8])
@pytest.mark.parametrize("lam", [0.0, 2.0 ** -30, 2.0 ** -40])
def test_jordan_blocks_not_certified(size, lam):
    rng = np.random.default_rng(size)
    J = lam * np.eye(size) + np.eye(size, k=1)
    for filler in (0, 10, 40):
        A = _exact_similarity(_block_triangular([J] + _stable_filler(filler, rng), rng), rng)
        assert not certify_hurwitz(A).certified


@pytest.mark.parametrize("a", [2.0 ** -30, 2.0 ** -40])
def test_nearly_defective_pairs(a):
    """``[[−a, 1], [δ, −a]]``: eigenvalues −a ± √δ, unstable iff δ > a² (decided exactly)."""
    rng = np.random.default_rng(3)
    for delta, unstable in ((4 * a * a, True), (a * a, True), (a * a / 4, False)):
        pair = np.array([[-a, 1.0], [delta, -a]])
        for filler in (0, 20, 58):
            A = _exact_similarity(_block_triangular([pair] + _stable_filler(filler, rng), rng), rng)
            c = certify_hurwitz(A)
            if unstable:
                assert not c.certified
    # the stable pair has abscissa −a/2 ≈ 1e-9·ρ or less: not required to certify, but never "certified" wrongly


@pytest.mark.parametrize("rel", [1e-9, 1e-12])
def test_complex_pair_on_either_side(rel):
    """2×2 blocks ``[[σ, ω], [−ω, σ]]`` (eigenvalues exactly σ ± jω) inside dense exact similarities."""
    rng = np.random.default_rng(11)
    for sign in (+1, -1):
        sigma = sign * 2.0 ** np.round(np.log2(rel * 4.0))
        blk = np.array([[sigma, 4.0], [-4.0, sigma]])
        A = _exact_similarity(_block_triangular([blk] + _stable_filler(40, rng), rng), rng)
        c = certify_hurwitz(A)
        if sign > 0:
            assert not c.certified


def test_margin():
    A = np.array([[-1.0, 3.0], [0.0, -2.0]])
    assert certify_hurwitz(A, margin=0.5).certified
    assert not certify_hurwitz(A, margin=1.0).certified     # A + I is singular
    assert not certify_hurwitz(A, margin=2.0).certified
    assert certify_hurwitz(A * 1e6, margin=0.5e6).certified   # scale invariant


def test_certified_at_n60_near_the_axis():
    """A strongly coupled stable matrix of the largest order, its abscissa at −1e-6·ρ, is certified (its time is
    printed by ``bench_norms.py``)."""
    rng = np.random.default_rng(60)
    A = _random_stable(N_MAX, CERTIFY_REL_ABSCISSA, rng, COUPLING)
    assert certify_hurwitz(A).certified


def test_pd_lower_bound():
    rng = np.random.default_rng(5)
    Q, _ = np.linalg.qr(rng.standard_normal((30, 30)))
    w = np.logspace(-8, 0, 30)
    S = (Q * w) @ Q.T
    S = np.triu(S) + np.triu(S, 1).T
    lb = pd_lower_bound(S)
    assert 0 < lb <= np.linalg.eigvalsh(S)[0]
    S2 = S - 2e-8 * np.eye(30)
    assert not pd_lower_bound(S2) > 0
    with pytest.raises(InputError):
        pd_lower_bound(np.array([[1.0, 0.5], [0.4, 1.0]]))


def test_input_errors():
    with pytest.raises(InputError, match="square"):
        certify_hurwitz(np.ones((2, 3)))
    with pytest.raises(InputError, match="non-finite"):
        certify_hurwitz(np.array([[np.nan]]))
    with pytest.raises(InputError, match="margin"):
        certify_hurwitz(-np.eye(2), margin=-1.0)
    with pytest.raises(InputError, match="square real matrix"):
        certify_hurwitz("abc")
    assert certify_hurwitz(np.zeros((0, 0))).certified
    assert certify_hurwitz(ct.ss(ct.tf([1], [1, 2, 3]))).certified


def _bordered(L: np.ndarray, lam: float, rng: np.random.Generator) -> np.ndarray:
    """``[[L, c], [0, λ]]`` (dyadic random c): its eigenvalues are exactly those of L and λ (block triangular)."""
    n = L.shape[0]
    c = np.round(rng.standard_normal((n, 1)) * 2.0 ** 10) * 2.0 ** -10 * float(np.max(np.abs(L)))
    return np.block([[L, c], [np.zeros((1, n)), np.array([[lam]])]])


@pytest.mark.parametrize("n, seed", [(32, 0), (48, 0)])
def test_stiff_mixsyn_loop_certified_by_block_diagonalisation(scaling_problem, n, seed):
    """Riccati closed loops of the scaling benchmark: a weight pole at −0.01 beside controller poles at −1e4
    (spectral radius 1e4); the Lyapunov matrix of ``AᵀX + XA = −I`` is too ill-conditioned for a proof (x_min
    below zero at 1e-14), the block-diagonal candidate is certified.  Bordered by an exact eigenvalue just right
    of the axis the loop is never certified; just left of it (−1e-6·ρ), it is."""
    plant, W1, W2, W3 = scaling_problem
    d = hinf_lmi.mixsyn(plant(n, seed), W1, W2, W3, method="riccati")
    L = np.asarray(d.closed_loop.A)
    c = certify_hurwitz(L)
    assert c.certified and c.method == "lyapunov-blockdiag", c
    assert d.status == "ok" and d.diagnostics["stability_certificate"] == "lyapunov"
    _check_borders(L, np.random.default_rng(n), stable_border=True)


def _check_borders(L: np.ndarray, rng: np.random.Generator, stable_border: bool) -> None:
    """``L`` bordered by an exact eigenvalue just right of the axis (1e-9·ρ, 1e-12·ρ) or on it is never certified,
    nor its exact similarity; bordered just left of it (−1e-6·ρ) it is, when ``stable_border``."""
    rho = float(np.abs(np.linalg.eigvals(L)).max())
    for lam in (2.0 ** np.round(np.log2(1e-9 * rho)), 2.0 ** np.round(np.log2(1e-12 * rho)), 0.0):
        A = _bordered(L, lam, rng)
        assert not certify_hurwitz(A).certified
        assert not certify_hurwitz(_exact_similarity(A, rng)).certified
    if stable_border:
        A = _bordered(L, -(2.0 ** np.ceil(np.log2(CERTIFY_REL_ABSCISSA * rho))), rng)
        assert certify_hurwitz(A).certified


EIGENVECTORS = ("eigenvectors",)


def test_longdouble_roundoff_is_measured():
    """The residuals' extended precision: its unit roundoff is never assumed finer than the arithmetic gives."""
    from hinf_lmi.certificate import LONGDOUBLE_ROUNDOFF
    assert 2.0 ** -113 <= LONGDOUBLE_ROUNDOFF <= 2.0 ** -53
    one, u = np.longdouble(1), np.longdouble(LONGDOUBLE_ROUNDOFF)
    assert (one + 2 * u) - one == 2 * u


def test_methods_argument():
    A = np.array([[-1.0, 100.0], [0.0, -2.0]])
    c = certify_hurwitz(A, methods=EIGENVECTORS)
    assert c.certified and c.method == "eigenvector-gershgorin"
    assert c.lyap_max_eig < 0 and c.residual < 1     # the proved abscissa bound, ‖I − WV‖_∞
    assert certify_hurwitz(A, methods=("lyapunov",)).method == "lyapunov"
    for bad in ((), "lyapunov", ("schur",)):
        with pytest.raises(InputError, match="methods"):
            certify_hurwitz(A, methods=bad)


@pytest.mark.parametrize("n", [3, 10, 30, 60])
@pytest.mark.parametrize("rel", [1e-9, 1e-12])
def test_eigenvectors_never_certify_a_just_unstable_laplacian(n, rel):
    rng = np.random.default_rng(7 * n)
    for _ in range(3):
        A0 = _laplacian(n, 0.0, rng)
        rho = float(np.abs(np.linalg.eigvals(A0)).max())
        A = _laplacian(n, 2.0 ** np.round(np.log2(rel * rho)), rng)
        for M in (A, _exact_similarity(A, rng), A0):
            assert not certify_hurwitz(M, methods=EIGENVECTORS).certified


@pytest.mark.parametrize("size", [2, 4, 8])
@pytest.mark.parametrize("lam", [0.0, 2.0 ** -30, 2.0 ** -40])
def test_eigenvectors_never_certify_unstable_jordan_blocks(size, lam):
    rng = np.random.default_rng(50 + size)
    J = lam * np.eye(size) + np.eye(size, k=1)
    for filler in (0, 10, 40):
        A = _exact_similarity(_block_triangular([J] + _stable_filler(filler, rng), rng), rng)
        assert not certify_hurwitz(A, methods=EIGENVECTORS).certified


@pytest.mark.parametrize("a", [2.0 ** -30, 2.0 ** -40])
def test_eigenvectors_on_nearly_defective_pairs(a):
    """``[[−a, 1], [δ, −a]]``, eigenvalues −a ± √δ: never certified when δ ≥ a² (unstable or on the axis)."""
    rng = np.random.default_rng(9)
    for delta in (4 * a * a, a * a):
        pair = np.array([[-a, 1.0], [delta, -a]])
        for filler in (0, 20, 58):
            A = _exact_similarity(_block_triangular([pair] + _stable_filler(filler, rng), rng), rng)
            assert not certify_hurwitz(A, methods=EIGENVECTORS).certified


@pytest.mark.parametrize("rel", [1e-9, 1e-12])
def test_eigenvectors_on_a_complex_pair_on_either_side(rel):
    """``[[σ, 4], [−4, σ]]`` (eigenvalues exactly σ ± 4j) in dense exact similarities: the unstable side is never
    certified, the stable side at σ = −1e-9·ρ is (each mode well conditioned)."""
    rng = np.random.default_rng(12)
    for sign in (+1, -1):
        sigma = sign * 2.0 ** np.round(np.log2(rel * 4.0))
        blk = np.array([[sigma, 4.0], [-4.0, sigma]])
        A = _exact_similarity(_block_triangular([blk] + _stable_filler(40, rng), rng), rng)
        c = certify_hurwitz(A, methods=EIGENVECTORS)
        if sign > 0:
            assert not c.certified, c
        elif rel == 1e-9:
            assert c.certified, c


#: Abscissa (relative to ρ) of the strongly coupled matrices certified by the eigenvector discs: 100 times closer
#: to the axis than the requirement.
EIGENVECTOR_REL_ABSCISSA = 1e-8


@pytest.mark.parametrize("n", [12, 48, 60])
@pytest.mark.parametrize("coupling", [COUPLING, 1.0, 2.0])
def test_eigenvectors_certify_strongly_coupled_stable_matrices(n, coupling):
    """Five seeds each.  At coupling 2 (abscissa −1e-8·ρ) the Lyapunov candidates certify 2 of 5 at n = 24, 48
    and 60; the eigenvector discs certify every one."""
    for seed in range(5):
        A = _random_stable(n, EIGENVECTOR_REL_ABSCISSA, np.random.default_rng(100 * n + seed), coupling)
        assert certify_hurwitz(A, methods=EIGENVECTORS).certified, (n, coupling, seed)
        assert certify_hurwitz(A).certified


def test_eigenvector_margin():
    A = np.array([[-1.0, 3.0], [0.0, -2.0]])
    assert certify_hurwitz(A, margin=0.5, methods=EIGENVECTORS).certified
    assert not certify_hurwitz(A, margin=1.0, methods=EIGENVECTORS).certified
    assert certify_hurwitz(A * 1e6, margin=0.5e6, methods=EIGENVECTORS).certified


@pytest.mark.parametrize("n, stable_border", [(32, True), (48, False)])
def test_non_minimal_cascade_loop_certified_by_eigenvectors(cascade_problem, n, stable_border):
    """The Riccati closed loop of a full-order cascade plant (``bench_scaling.py --cascade``, seed 0): ‖A‖ ≈ 4e6,
    a weight mode at −0.01, eigenvalue condition numbers up to 5e6.  No Lyapunov candidate survives its rounding
    bound; the eigenvector discs do.  Bordered by an exact eigenvalue just right of the axis (or on it) the loop
    is never certified; just left of it (−1e-6·ρ) it is at n = 32.  At n = 48 the border's random coupling
    (entries up to max|A|) raises the slow modes' condition numbers to 2e10 and the eigenvector basis is
    singular to working precision (‖I − WV‖_∞ bound 0.99): not certified, and not required to be."""
    plant, W1, W2, W3 = cascade_problem
    d = hinf_lmi.mixsyn(plant(n, 0), W1, W2, W3, method="riccati")
    assert d.status == "ok" and d.diagnostics["stability_certificate"] == "eigenvector-gershgorin"
    L = np.asarray(d.closed_loop.A)
    assert not certify_hurwitz(L, methods=("lyapunov",)).certified
    c = certify_hurwitz(L)
    assert c.certified and c.method == "eigenvector-gershgorin" and c.lyap_max_eig < 0
    _check_borders(L, np.random.default_rng(n), stable_border)


def test_eigenvectors_not_tried_above_their_order_limit(monkeypatch):
    import hinf_lmi.certificate as certificate
    A = np.array([[-1.0, 100.0], [0.0, -2.0]])
    monkeypatch.setattr(certificate, "EIGENVECTOR_MAX_ORDER", 1)
    assert not certify_hurwitz(A, methods=EIGENVECTORS).certified


def test_overflowing_lyapunov_bounds_warn_nothing():
    """A strongly coupled stable matrix (coupling 128, modes over 20 octaves) whose Lyapunov candidates' rounding
    bounds overflow: the bound is then ∞ and proves nothing, without a RuntimeWarning."""
    import warnings

    rng = np.random.default_rng(0)
    blocks = [np.array([[-(2.0 ** float(k))]]) for k in rng.integers(-10, 10, size=54)]
    A = _exact_similarity(_block_triangular(blocks, rng, coupling=128.0), rng)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        c = certify_hurwitz(A)
    assert isinstance(c, StabilityCertificate) and c.abscissa < 0
