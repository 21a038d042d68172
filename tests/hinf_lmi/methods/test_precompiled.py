"""The LMI problems compiled ahead of time and shipped with the package (:mod:`hinf_lmi.methods.lmi.precompile`) are the
ones cvxpy compiles now: same cones, and the same conic data for any parameter values and any point.  A solve in
variables scaled to unit column norms (the remedy for Clarabel's numerical errors) maps back to the same optimum."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

import hinf_lmi.methods.lmi.compiled as L
from hinf_lmi.methods.lmi.precompile import shipped_problems

#: Two compilations of the same formulation give the same sparse mat-vec up to summation order.
CONIC_DATA_ATOL = 1e-12
#: The direct and the rescaled solve of the same small SDP stop within Clarabel's tolerance (1e-9) of the same
#: optimum; their iterates agree to this.
RESCALED_RTOL = 1e-6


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


def _small_sdp():
    """``min t`` subject to ``[[t, 1e3], [1e3, x]] ⪰ 0``, ``[[1 − x]] ⪰ 0``, variables (t, x) with columns of
    norm 1 and ~1.4 in Clarabel's form ``Ax + s = b`` (optimum t = 1e6 at x = 1)."""
    import scipy.sparse as sp

    # s = b − A z for z = (t, x): the 2×2 block as the svec (t, √2·1e3, x), then 1 − x
    A = sp.csc_matrix(np.array([[-1.0, 0.0], [0.0, 0.0], [0.0, -1.0], [0.0, 1.0]]))
    b = np.array([0.0, np.sqrt(2.0) * 1e3, 0.0, 1.0])
    c = np.array([1.0, 0.0])
    import clarabel

    return c, A, b, [clarabel.PSDTriangleConeT(2), clarabel.PSDTriangleConeT(1)]


def test_scaled_solve_maps_back(monkeypatch):
    """The solve in variables scaled to unit column norms (the remedy for Clarabel's numerical errors) gives
    Clarabel the scaled columns and maps its solution back: the same optimum as the direct solve."""
    c, A, b, cones = _small_sdp()
    settings = L._settings(1e-9, 200)
    direct, x_direct = L._solve_scaled(c, A, b, cones, settings, False)
    assert str(direct.status) == "Solved"
    real = L.clarabel.DefaultSolver
    calls = []

    def recording(P, q, A_, b_, cones_, settings_):
        calls.append(A_.toarray())
        return real(P, q, A_, b_, cones_, settings_)

    monkeypatch.setattr(L.clarabel, "DefaultSolver", recording)
    sol, x = L._solve_scaled(c, A, b, cones, settings, True)
    assert len(calls) == 1 and str(sol.status) == "Solved"
    np.testing.assert_allclose(np.linalg.norm(calls[0], axis=0), 1.0, rtol=1e-15)
    np.testing.assert_allclose(x, x_direct, rtol=RESCALED_RTOL)
