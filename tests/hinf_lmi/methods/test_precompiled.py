"""The LMI problems compiled ahead of time and shipped with the package (:mod:`hinf_lmi.methods.lmi.precompile`) are the
ones cvxpy compiles now: same cones, and the same conic data for any parameter values and any point."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

import hinf_lmi.methods.lmi.compiled as L
from hinf_lmi.methods.lmi.precompile import shipped_problems

#: Two compilations of the same formulation give the same sparse mat-vec up to summation order.
CONIC_DATA_ATOL = 1e-12


def _point(amap: L.AffineMap, values: dict) -> np.ndarray:
    """The solver vector of ``amap`` holding the named (upper-triangular for symmetric) variable values."""
    x = np.zeros(amap.nvar)
    for name, (col, size, _shape, _sym) in amap.vars.items():
        x[col:col + size] = values[name]
    return x


def test_shipped_set_is_complete_and_current():
    shipped = {p.name for p in L.PRECOMPILED_DIR.glob("*.npz")}
    assert shipped == {p.file_name for p in shipped_problems()}, \
        "the shipped maps are out of date: run python -m hinf_lmi.methods.lmi.precompile"


@pytest.mark.parametrize("prob", shipped_problems(), ids=lambda p: p.file_name)
def test_shipped_map_equals_fresh_cvxpy_compile(prob):
    with np.load(L.PRECOMPILED_DIR / prob.file_name, allow_pickle=False) as arrs:
        shipped = L.AffineMap.from_arrays(arrs)
    fresh = prob.compile_now()
    assert shipped.dims == fresh.dims and shipped.m == fresh.m and shipped.nvar == fresh.nvar
    assert shipped.cols.keys() == fresh.cols.keys() and shipped.vars.keys() == fresh.vars.keys()
    rng = np.random.default_rng(zlib.crc32(prob.file_name.encode()))  # reproducible across processes
    for _ in range(2):
        params = {name: rng.standard_normal(size) for name, (_col, size) in fresh.cols.items()}
        point = {name: rng.standard_normal(size) for name, (_col, size, _s, _y) in fresh.vars.items()}
        slack, obj = [], []
        for amap in (shipped, fresh):
            c, d, A, b = amap.apply(params)
            x = _point(amap, point)
            slack.append(b - A @ x)
            obj.append(c @ x + d)
        np.testing.assert_allclose(slack[0], slack[1], atol=CONIC_DATA_ATOL)
        assert obj[0] == pytest.approx(obj[1], abs=CONIC_DATA_ATOL)


def test_stale_formulation_is_refused(tmp_path, monkeypatch):
    """A stored map from another formulation version is refused, and _Compiled then compiles with cvxpy."""
    prob = shipped_problems()[0]
    prob.param_prog = prob.compile_now()
    path = prob.write(tmp_path)
    monkeypatch.setattr(L, "FORMULATION_VERSION", L.FORMULATION_VERSION + 1)
    with np.load(path, allow_pickle=False) as arrs, pytest.raises(ValueError, match="formulation"):
        L.AffineMap.from_arrays(arrs)
    # the same bytes under the current version's name: read, refused, recompiled
    path.rename(tmp_path / prob.file_name)
    monkeypatch.setenv("HINF_LMI_CACHE", str(tmp_path))
    monkeypatch.setenv("HINF_LMI_PRECOMPILED", "0")
    fresh = L.CompiledProblem(prob.key, prob.builder)
    fresh._compile()
    assert fresh.source == "cvxpy"
