"""The lower LFT ``F_l(P, K)`` of :func:`hinf_lmi.verify.closed_loop` against the textbook formulas, with and without
D22 (the loop every verification builds)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from hinf_lmi.plant import split_plant
from hinf_lmi.verify import closed_loop, closed_loop_matrices

#: The same products in the same order, or (with D22) the inverse of a well-conditioned ``I − D22 DK``.
LFT_RTOL = 1e-12


def _random_loop(seed: int, d22: bool):
    rng = np.random.default_rng(seed)
    n, nk, nw, nz, ny, nu = 4, 3, 2, 3, 2, 1
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = rng.standard_normal((nz + ny, nw + nu))
    if not d22:
        D[nz:, nw:] = 0.0
    else:
        D[nz:, nw:] *= 0.1
    P = ct.ss(A, B, C, D)
    K = ct.ss(rng.standard_normal((nk, nk)), rng.standard_normal((nk, ny)), rng.standard_normal((nu, nk)),
              rng.standard_normal((nu, ny)))
    return P, K, ny, nu


def _textbook(P, K, ny, nu):
    b = split_plant(P, ny, nu)
    AK, BK, CK, DK = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    Ei = np.linalg.inv(np.eye(ny) - b.D22 @ DK)          # y = Ei (C2 x + D21 w + D22 CK xk)
    Y = Ei @ np.hstack([b.C2, b.D22 @ CK])               # y in terms of [x; xk] (w part separately)
    U = np.hstack([np.zeros((nu, b.n)), CK]) + DK @ Y    # u in terms of [x; xk]
    Acl = np.block([[b.A, np.zeros((b.n, AK.shape[0]))], [np.zeros((AK.shape[0], b.n)), AK]])
    Acl += np.vstack([b.B2, np.zeros((AK.shape[0], nu))]) @ U + np.vstack([np.zeros((b.n, ny)), BK]) @ Y
    Yw, Uw = Ei @ b.D21, DK @ Ei @ b.D21
    Bcl = np.vstack([b.B1 + b.B2 @ Uw, BK @ Yw])
    Ccl = np.hstack([b.C1, np.zeros((b.C1.shape[0], AK.shape[0]))]) + b.D12 @ U
    return Acl, Bcl, Ccl, b.D11 + b.D12 @ Uw


@pytest.mark.parametrize("d22", [False, True])
@pytest.mark.parametrize("seed", range(4))
def test_closed_loop_matches_the_textbook_lft(seed, d22):
    P, K, ny, nu = _random_loop(seed, d22)
    ours = closed_loop_matrices(split_plant(P, ny, nu), (K.A, K.B, K.C, K.D))
    for M, R in zip(ours, _textbook(P, K, ny, nu)):
        assert M.shape == R.shape
        assert np.max(np.abs(M - R)) <= LFT_RTOL * max(1.0, np.max(np.abs(R)))
    cl = closed_loop(P, K, ny, nu)
    assert np.array_equal(np.asarray(cl.A), ours[0]) and np.array_equal(np.asarray(cl.D), ours[3])
