"""Tests of experiments.sweeps.engine: single-threaded BLAS in the workers."""

from __future__ import annotations

import pytest

from experiments.sweeps import engine as sweep_engine


def test_blas_threads_are_limited_and_restored():
    import scipy.linalg  # noqa: F401  (loads scipy's own OpenBLAS next to numpy's)

    before = sweep_engine.limit_blas_threads(1)
    if not before:
        pytest.skip("no OpenBLAS found in /proc/self/maps (not Linux, or another BLAS)")
    try:
        assert set(sweep_engine.limit_blas_threads(1).values()) == {1}
    finally:
        sweep_engine.restore_blas_threads(before)
    assert sweep_engine.limit_blas_threads(1) == before
    sweep_engine.restore_blas_threads(before)
