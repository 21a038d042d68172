"""Small linear-algebra helpers shared by the synthesis modules (an internal module of hinf_lmi).

:func:`block` is a fast ``numpy.block`` for 2-D float blocks (the synthesis path assembles many tiny block
matrices); :func:`sym` is the symmetric part used wherever an LMI is evaluated.

``numpy.block`` spends about 15 µs on bookkeeping for a 3×3 arrangement of small arrays; preallocating the result
from the block shapes takes about 3 µs.  Used on the re-design path of :mod:`hinf_lmi.lmi` and
:mod:`hinf_lmi.verify`, whose budget is a few milliseconds per design.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np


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


def trim_leading_zeros(a: np.ndarray) -> np.ndarray:
    """``numpy.trim_zeros(a, "f")`` for a 1-D array (a polynomial's coefficients), about six times faster.

    Examples
    --------
    >>> trim_leading_zeros(np.array([0.0, 0.0, 1.0, 0.0]))
    array([1., 0.])
    """
    nz = np.flatnonzero(a)
    return a[nz[0]:] if nz.size else a[:0]
