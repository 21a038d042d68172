"""Compiled LMI problems of the LMI route: cvxpy DPP problems compiled once per structure, solved by Clarabel.

The LMIs of Gahinet & Apkarian (Int. J. Robust Nonlinear Control 4 (1994) 421–448) that the route solves
(:mod:`hinf_lmi.methods.lmi.full_information`, :mod:`hinf_lmi.methods.lmi.unstable`) are built once per problem
structure with cvxpy parameters; re-designs with new numbers apply the parameters to the compiled cone program
(:class:`AffineMap`) and call Clarabel directly.  The maps come, in order, from the problems compiled ahead of
time and shipped with the package (:data:`PRECOMPILED_DIR`, written by :mod:`hinf_lmi.methods.lmi.precompile`),
from the user's disk cache, or from cvxpy now (then written to the disk cache).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import clarabel
import cvxpy as cp
import numpy as np
import scipy.sparse as sp
from cvxpy.atoms.affine.upper_tri import upper_tri_to_full

__all__ = ["AffineMap", "CompiledProblem", "PRECOMPILED_DIR", "SOLVER_TOL", "FORMULATION_VERSION",
           "user_cache_dir"]

#: Clarabel tolerances for the γ minimisation (relative gap and feasibility).
SOLVER_TOL = 1e-9
#: Affine maps with at most this many entries (parameters × data) are also kept dense (a few hundred kB at most).
DENSE_MAP_MAX_ENTRIES = 40_000
#: Bumped whenever a compiled formulation changes, so stale disk caches are ignored (then regenerate the shipped
#: problems: ``python -m hinf_lmi.methods.lmi.precompile``).
FORMULATION_VERSION = 3


class AffineMap:
    """The map from parameter values to Clarabel's data, extracted from cvxpy's compiled ``ParamConeProg``.

    cvxpy's DPP compilation produces a sparse tensor ``T`` with ``data = T @ [params; 1]`` for the non-zeros of
    the conic data ``[A b]`` (fixed sparsity pattern) and a tensor for the objective.  Keeping only these arrays
    (not cvxpy's problem objects) makes applying parameters a sparse mat-vec, and the stored form plain arrays
    (:meth:`to_arrays`, :meth:`from_arrays`): a conic program in Clarabel's convention.  Reading a stored map
    back only relies on cvxpy's upper-triangular vectorisation of symmetric variables (:meth:`split`);
    ``tests/hinf_lmi/methods/test_precompiled.py`` checks the shipped maps against the installed cvxpy.
    """

    def __init__(self, *, red: sp.csr_matrix, indices: np.ndarray, indptr: np.ndarray, m: int,
                 qt: sp.csr_matrix, const_col: int, cols: dict, vars: dict, dims: dict):
        self.red, self.qt = red, qt
        self.indices = np.asarray(indices, dtype=np.int64)
        self.indptr = np.asarray(indptr, dtype=np.int64)
        self.m = int(m)
        self.nvar = len(self.indptr) - 2
        self.p = red.shape[1] - 1
        self.const_col = int(const_col)
        self.cols = {k: (int(c), int(z)) for k, (c, z) in cols.items()}
        self.vars = {k: (int(c), int(z), tuple(shape), bool(sym)) for k, (c, z, shape, sym) in vars.items()}
        self.dims = dims
        k = self.indptr[-2]
        self._k = k
        self._b_rows = self.indices[k:]
        self._A_indices = self.indices[:k]
        self._A_indptr = self.indptr[:-1]
        # small maps applied as dense products and A filled into a copy of its pattern: on a millisecond-long
        # re-design scipy.sparse's per-call overhead (mat-vec dispatch, format checks) is what applying costs
        small = red.shape[0] * red.shape[1] <= DENSE_MAP_MAX_ENTRIES
        self._red_dense = red.toarray() if small else None
        self._qt_dense = qt.toarray() if small else None
        self._A_pattern = sp.csc_matrix((np.zeros(k), self._A_indices, self._A_indptr), shape=(self.m, self.nvar))

    @classmethod
    def from_param_prog(cls, pp: Any, param_ids: dict, variables: dict, dims: Any) -> AffineMap:
        """Extract the map from cvxpy's ``ParamConeProg`` (``param_ids``: name → cvxpy id; ``variables``:
        name → cvxpy Variable; ``dims``: cvxpy's cone dimensions)."""
        from cvxpy.lin_ops import lin_op as lo

        pp.reduced_A.cache(False)
        indices, indptr, _shape = pp.reduced_A.problem_data_index
        if dims.exp or getattr(dims, "p3d", None):
            raise ValueError("only zero, nonnegative, second-order and PSD cones are supported")
        var_cols = {}
        for name, v in variables.items():
            symmetric = bool(v.attributes.get("symmetric")) and bool(v.shape)
            size = v.shape[0] * (v.shape[0] + 1) // 2 if symmetric else v.size
            var_cols[name] = (pp.var_id_to_col[v.id], size, v.shape, symmetric)
        return cls(red=sp.csr_matrix(pp.reduced_A.reduced_mat), indices=indices, indptr=indptr,
                   m=_shape[0], qt=sp.csr_matrix(pp.q), const_col=pp.param_id_to_col[lo.CONSTANT_ID],
                   cols={name: (pp.param_id_to_col[pid], pp.param_id_to_size[pid])
                         for name, pid in param_ids.items() if pid in pp.param_id_to_col},
                   vars=var_cols,
                   dims={"zero": int(dims.zero), "nonneg": int(dims.nonneg), "soc": [int(q) for q in dims.soc],
                         "psd": [int(k) for k in dims.psd]})

    #: Integer arrays of the stored form, in order (concatenated into one array; their lengths go in the metadata).
    _INT_FIELDS = ("indices", "indptr", "red_indices", "red_indptr", "qt_indices", "qt_indptr")

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Three plain arrays (``np.savez``-able, no pickle; few members load fast) for :meth:`from_arrays`:
        the metadata as JSON, the integer arrays and the floating-point arrays, each concatenated."""
        import json

        ints = {"indices": self.indices, "indptr": self.indptr, "red_indices": self.red.indices,
                "red_indptr": self.red.indptr, "qt_indices": self.qt.indices, "qt_indptr": self.qt.indptr}
        meta = {"m": self.m, "const_col": self.const_col, "cols": self.cols, "dims": self.dims,
                "vars": {k: [c, z, list(shape), sym] for k, (c, z, shape, sym) in self.vars.items()},
                "lengths": [len(ints[f]) for f in self._INT_FIELDS], "n_red": len(self.red.data),
                "red_shape": list(self.red.shape), "qt_shape": list(self.qt.shape),
                "formulation_version": FORMULATION_VERSION, "cvxpy": cp.__version__}
        return {"meta": np.array(json.dumps(meta)),
                "ints": np.concatenate([np.asarray(ints[f], dtype=np.int64) for f in self._INT_FIELDS]),
                "floats": np.concatenate([self.red.data, self.qt.data]).astype(float)}

    @classmethod
    def from_arrays(cls, arrs: Any) -> AffineMap:
        import json

        meta = json.loads(str(arrs["meta"]))
        if meta["formulation_version"] != FORMULATION_VERSION:
            raise ValueError(f"compiled for formulation {meta['formulation_version']}, not {FORMULATION_VERSION}")
        parts = np.split(arrs["ints"], np.cumsum(meta["lengths"])[:-1])
        f = dict(zip(cls._INT_FIELDS, parts))
        fl = arrs["floats"]
        red = sp.csr_matrix((fl[:meta["n_red"]], f["red_indices"], f["red_indptr"]), shape=tuple(meta["red_shape"]))
        qt = sp.csr_matrix((fl[meta["n_red"]:], f["qt_indices"], f["qt_indptr"]), shape=tuple(meta["qt_shape"]))
        return cls(red=red, qt=qt, indices=f["indices"], indptr=f["indptr"], m=meta["m"],
                   const_col=meta["const_col"], cols=meta["cols"], vars=meta["vars"], dims=meta["dims"])

    def apply(self, values: dict) -> tuple[np.ndarray, float, sp.csc_matrix, np.ndarray]:
        """``(c, d, A, b)`` in Clarabel's convention ``A x + s = b`` for the given parameter values."""
        pv = np.zeros(self.p + 1)
        pv[self.const_col] = 1.0
        for name, val in values.items():
            col, size = self.cols[name]
            pv[col:col + size] = np.asarray(val, dtype=float).ravel(order="F")
        data = (self.red if self._red_dense is None else self._red_dense) @ pv
        k = self._k
        A = self._A_pattern.copy()
        A.data = -data[:k]
        b = np.zeros(self.m)
        b[self._b_rows] = data[k:]
        qd = (self.qt if self._qt_dense is None else self._qt_dense) @ pv
        return np.asarray(qd[:self.nvar]).ravel(), float(qd[self.nvar]), A, b

    def split(self, x: np.ndarray) -> dict:
        out = {}
        for name, (col, size, shape, symmetric) in self.vars.items():
            v = np.asarray(x[col:col + size], dtype=float)
            if shape and symmetric and v.size != int(np.prod(shape)):
                v = v[_upper_tri_index(shape[0])]
            out[name] = v.reshape(shape, order="F") if shape else float(v[0])
        return out

    def clarabel_cones(self) -> list:
        d = self.dims
        cones = []
        if d["zero"]:
            cones.append(clarabel.ZeroConeT(d["zero"]))
        if d["nonneg"]:
            cones.append(clarabel.NonnegativeConeT(d["nonneg"]))
        cones += [clarabel.SecondOrderConeT(q) for q in d["soc"]]
        cones += [clarabel.PSDTriangleConeT(k) for k in d["psd"]]
        return cones


#: Where the compiled problems shipped with the package live (``python -m hinf_lmi.methods.lmi.precompile`` writes
#: them).
PRECOMPILED_DIR = Path(__file__).parent / "precompiled"


def user_cache_dir() -> Path:
    """The user's disk cache of compiled problems: ``$HINF_LMI_CACHE`` or ``~/.cache/hinf-lmi``."""
    return Path(os.environ.get("HINF_LMI_CACHE", Path.home() / ".cache" / "hinf-lmi"))


class CompiledProblem:
    """A DPP cvxpy problem compiled once per structure; solved by applying parameters and calling Clarabel.

    The compiled cone program (the affine map from parameter values to Clarabel's data, :class:`AffineMap`) is
    looked up, in order, among the problems compiled by cvxpy ahead of time and shipped with the package
    (:data:`PRECOMPILED_DIR`, the common single-input single-output structures; ``HINF_LMI_PRECOMPILED=0``
    disables them), in the user's disk cache (``$HINF_LMI_CACHE`` or ``~/.cache/hinf-lmi``), and otherwise
    compiled by cvxpy now and written to the disk cache.  Files are keyed by the formulation and the problem
    dimensions; one that cannot be read, or is from another formulation version, is ignored.  ``source`` says
    which of "shipped", "disk" or "cvxpy" supplied the map.
    """

    def __init__(self, key: tuple, builder: Callable[[], tuple]):
        self.key = key
        self.builder = builder
        self.param_prog = None
        self.compile_time = 0.0
        self.source = None

    @property
    def file_name(self) -> str:
        return "-".join(str(k) for k in self.key) + f"-f{FORMULATION_VERSION}.npz"

    def compile_now(self) -> AffineMap:
        """Build the problem and compile it with cvxpy (no cache involved)."""
        problem, params, variables = self.builder()
        rng = np.random.default_rng(0)
        for p in params.values():  # cvxpy needs values to pick its reductions; DPP makes the map value-free
            p.value = np.abs(rng.standard_normal(p.shape)) + 1.0 if p.is_nonneg() else rng.standard_normal(p.shape)
        data, _chain, _inv = problem.get_problem_data(cp.CLARABEL)
        return AffineMap.from_param_prog(data[cp.settings.PARAM_PROB], {n: p.id for n, p in params.items()},
                                          variables, data["dims"])

    def write(self, directory: Path, mode: int | None = None) -> Path:
        """Write the compiled map into ``directory`` (atomically) and return the file's path; ``mode`` sets the
        file's permissions (the shipped files must be readable by every user; the cache keeps tempfile's)."""
        import tempfile

        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("wb", dir=directory, delete=False) as fh:
            tmp = fh.name
            try:
                np.savez_compressed(fh, **self.param_prog.to_arrays())
            except BaseException:
                fh.close()
                os.unlink(tmp)
                raise
        if mode is not None:
            os.chmod(tmp, mode)
        path = directory / self.file_name
        os.replace(tmp, path)
        return path

    def _compile(self) -> None:
        t = time.perf_counter()
        dirs = [("disk", user_cache_dir())]
        if os.environ.get("HINF_LMI_PRECOMPILED", "1") != "0":
            dirs.insert(0, ("shipped", PRECOMPILED_DIR))
        for source, directory in dirs:
            try:
                with np.load(directory / self.file_name, allow_pickle=False) as arrs:
                    self.param_prog = AffineMap.from_arrays(arrs)
                self.source = source
                break
            except Exception:  # absent, unreadable or from another formulation: try the next source
                continue
        else:
            self.param_prog = self.compile_now()
            self.source = "cvxpy"
            try:
                self.write(user_cache_dir())
            except OSError:  # a read-only home directory only costs the compile next time
                pass
        self._cones = self.param_prog.clarabel_cones()
        self.compile_time = time.perf_counter() - t

    def solve(self, values: dict, tol: float = SOLVER_TOL, max_iter: int = 200,
              accept_max_iter: bool = False, decompose: bool = True, scaled: bool = False,
              refine: bool = True) -> tuple[dict, dict]:
        """Apply ``values`` (name → array) to the compiled program and solve with Clarabel.

        ``decompose=False`` turns off Clarabel's chordal decomposition of the PSD cones: for a problem whose LMI
        matrices are dense in the variables (nothing to decompose) its analysis only costs time — about a fifth
        of a millisecond-long solve.

        ``scaled=True`` solves in variables scaled to unit column norms (:func:`_solve_scaled`), the remedy for a
        problem Clarabel stops on with a numerical error.

        ``refine=False`` turns off Clarabel's iterative refinement of each KKT solve: on a small, well-conditioned
        problem a quarter of the solve time (0.3 of 1.3 ms on the paper problem), at the cost of accuracy on
        ill-conditioned ones; for a caller that checks the result itself and solves again with refinement when the
        check fails.

        Returns the variables by name (empty dict when the solver did not reach Solved/AlmostSolved, or, with
        ``accept_max_iter``, MaxIterations: for callers that certify the iterate themselves) and the solver
        information (status, iterations, time, primal and dual objectives; ``rescaled`` for a scaled solve).
        """
        compile_time = 0.0
        if self.param_prog is None:
            self._compile()
            compile_time = self.compile_time
        c, d, A, b = self.param_prog.apply(values)
        sol, x = _solve_scaled(c, A, b, self._cones, _settings(tol, max_iter, decompose, refine), scaled)
        status = str(sol.status)
        info = {"status": status, "iterations": int(sol.iterations), "solve_time": float(sol.solve_time),
                "obj_primal": float(sol.obj_val) + float(d), "obj_dual": float(sol.obj_val_dual) + float(d),
                "compile_time": compile_time, "compile_source": self.source}
        if scaled:
            info["rescaled"] = True
        if not refine:
            info["refinement"] = False
        accepted = ("Solved", "AlmostSolved", "MaxIterations") if accept_max_iter else ("Solved", "AlmostSolved")
        if not np.isfinite(x).all() or status not in accepted:
            return {}, info
        return self.param_prog.split(x), info


def _column_scaling(A: Any) -> np.ndarray:
    """``d`` with the columns of ``A · diag(d)`` of unit Euclidean norm (1 for a zero column).

    Examples
    --------
    >>> import scipy.sparse as sp
    >>> _column_scaling(sp.csc_matrix([[3.0, 0.0], [4.0, 0.0]])).tolist()
    [0.2, 1.0]
    """
    A = sp.csc_matrix(A)
    norms = np.sqrt(np.asarray(A.multiply(A).sum(axis=0)).ravel())
    return 1.0 / np.where(norms > 0, norms, 1.0)


def _solve_scaled(c: np.ndarray, A: sp.csc_matrix, b: np.ndarray, cones: list, settings: Any,
                  scaled: bool) -> tuple:
    """Clarabel on ``min cᵀx, Ax + s = b, s ∈ cones``; with ``scaled``, in the variables ``x = D y`` with ``D``
    scaling A's columns to unit norm, where it stopped with a numerical error (Clarabel's own equilibration does
    not always recover: a badly scaled random mixed-sensitivity problem, columns of norm 6e3 to 4e6, stopped at its
    first iteration with every setting, and solved in 33 iterations so scaled).  ``(solution, x)``."""
    nvar = c.shape[0]
    if not scaled:
        sol = clarabel.DefaultSolver(_zero_quadratic(nvar), c, A, b, cones, settings).solve()
        return sol, np.asarray(sol.x)
    D = _column_scaling(A)
    sol = clarabel.DefaultSolver(_zero_quadratic(nvar), c * D, sp.csc_matrix(A @ sp.diags(D)), b, cones,
                                 settings).solve()
    return sol, D * np.asarray(sol.x)


@lru_cache(maxsize=32)
def _zero_quadratic(nvar: int) -> sp.csc_matrix:
    """The (empty) quadratic term of Clarabel's objective: every problem here is a linear SDP."""
    return sp.csc_matrix((nvar, nvar))


@lru_cache(maxsize=32)
def _settings(tol: float, max_iter: int, decompose: bool = True, refine: bool = True) -> Any:
    """Clarabel settings for a tolerance (built once; Clarabel copies them into each solver)."""
    settings = clarabel.DefaultSettings()
    settings.chordal_decomposition_enable = decompose
    settings.iterative_refinement_enable = refine
    settings.verbose = False
    settings.tol_gap_abs = tol
    settings.tol_gap_rel = tol
    settings.tol_feas = tol
    settings.max_iter = max_iter
    return settings


@lru_cache(maxsize=32)
def _upper_tri_index(n: int) -> np.ndarray:
    """cvxpy's map from the reduced (upper-triangular) vector of a symmetric variable to its full matrix
    (column-major), as the index of each full entry in the reduced vector: ``upper_tri_to_full(n)`` has one unit
    entry per row."""
    M = upper_tri_to_full(n).tocsr()
    if not (np.all(np.diff(M.indptr) == 1) and np.all(M.data == 1)):
        raise ValueError("cvxpy's upper_tri_to_full is not a selection matrix")
    return M.indices.copy()

