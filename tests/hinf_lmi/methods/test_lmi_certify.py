"""The root of ``λ_max(L0 − γ J) = 0`` that certifies every γ of the LMI route (:func:`newton_root`): from the
pencil's Schur complement, checked by eigenvalues, with Newton's method where the pencil cannot decide."""

from __future__ import annotations

import numpy as np
import pytest

from hinf_lmi.methods.lmi import certify
from hinf_lmi.methods.lmi.certify import newton_root

#: A root built from exact data in a random orthogonal basis is known to the rounding of that construction, a few
#: units of 1e-16 times the pencil's condition (below 1e3 here), and the root is raised by at most PENCIL_RAISE
#: doublings before it checks.
KNOWN_ROOT_RTOL = 1e-11
#: The pencil root and Newton's method both stop within ~1e-11 of the root as computed.
METHODS_AGREE_RTOL = 1e-9
#: The start ``g_hint·(1 − 1e-4)`` is one rounded product.
START_RTOL = 1e-15


def _orthogonal(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.linalg.qr(rng.standard_normal((n, n)))[0]


def _known_pencil(seed: int, n_pos: int, n_zero: int, root: float) -> tuple[np.ndarray, np.ndarray]:
    """``(L0, J)`` with ``J ⪰ 0`` of rank ``n_pos`` and the smallest γ with ``L0 − γ J ⪯ 0`` equal to ``root``.

    In the basis ``U``: ``J = diag(Λ, 0)`` and ``L0 = diag(Λ^{1/2} M Λ^{1/2}, −N)`` with ``λ_max(M) = root`` and
    ``N ≻ 0``, so the condition is ``M ⪯ γ I``."""
    rng = np.random.default_rng(seed)
    lam = 10.0 ** rng.uniform(-1, 1, n_pos)
    mu = np.sort(rng.uniform(-3.0, 1.0, n_pos) * root)
    mu[-1] = root
    V = _orthogonal(rng, n_pos)
    M = (V * mu) @ V.T
    sq = np.sqrt(lam)
    W = rng.standard_normal((n_zero, n_zero))
    L0_u = np.zeros((n_pos + n_zero,) * 2)
    L0_u[:n_pos, :n_pos] = sq[:, None] * M * sq[None, :]
    L0_u[n_pos:, n_pos:] = -(W @ W.T + np.eye(n_zero))
    J_u = np.zeros_like(L0_u)
    J_u[:n_pos, :n_pos] = np.diag(lam)
    U = _orthogonal(rng, n_pos + n_zero)
    sym = lambda X: (X + X.T) / 2      # noqa: E731
    return sym(U @ L0_u @ U.T), sym(U @ J_u @ U.T)


@pytest.mark.parametrize("seed, n_pos, n_zero", [(0, 3, 0), (1, 3, 2), (2, 5, 4), (3, 1, 6)])
def test_root_of_a_known_pencil(seed, n_pos, n_zero):
    root = 4.97
    L0, J = _known_pencil(seed, n_pos, n_zero, root)
    g = newton_root(L0, J, root * (1 + 1e-5))     # Newton would start 9e-5 below the root
    assert abs(g - root) <= KNOWN_ROOT_RTOL * root
    assert np.linalg.eigh(L0 - g * J)[0][-1] <= 0 or certify.eigh(L0 - g * J)[0][-1] <= 0
    assert certify._pencil_root(L0, J, root * (1 - 1e-4)) is not None      # the pencil decided it


@pytest.mark.parametrize("seed", range(6))
def test_pencil_root_agrees_with_newton(monkeypatch, seed):
    """Random pencils with a coupled kernel block (L_ab ≠ 0): the same root with the pencil and with Newton's
    method alone."""
    rng = np.random.default_rng(100 + seed)
    n, k, m = 5, 2, 2
    B = rng.standard_normal((n, k))
    J = np.eye(n + m)
    J[:n, :n] = B @ B.T
    X = rng.standard_normal((n + m, n + m))
    L0 = (X + X.T) / 2 - 4.0 * np.eye(n + m)
    hint = 1.0
    g_pencil = newton_root(L0, J, hint)
    monkeypatch.setattr(certify, "_pencil_root", lambda *args: None)
    g_newton = newton_root(L0, J, hint)
    if np.isinf(g_newton):
        assert np.isinf(g_pencil)
    else:
        assert abs(g_pencil - g_newton) <= METHODS_AGREE_RTOL * g_newton


def test_no_gamma_certifies_an_indefinite_kernel_block():
    """``L0`` positive on the kernel of J: no γ satisfies the inequality, whichever method decides."""
    L0 = np.diag([1.0, 0.5])
    J = np.diag([1.0, 0.0])
    assert certify._pencil_root(L0, J, 0.9) is None
    assert newton_root(L0, J, 1.0) == np.inf


def test_root_below_the_start_returns_the_start():
    """Like Newton's method started at ``g_hint (1 − 1e-4)``: a root below that start returns the start."""
    L0, J = np.diag([-1.0, -2.0]), np.eye(2)        # feasible for every γ ≥ −1
    assert newton_root(L0, J, 2.0) == pytest.approx(2.0 * (1 - 1e-4), rel=START_RTOL)
