"""H∞ synthesis by linear matrix inequalities (cvxpy + Clarabel).

Method
------
The LMI characterisation is Gahinet & Apkarian, "A linear matrix inequality approach to H∞ control",
Int. J. Robust Nonlinear Control 4 (1994) 421–448, Theorem 4.3: a γ-suboptimal controller exists iff there are
``R, S > 0`` with

    N_Rᵀ [A R + R Aᵀ, R C1ᵀ, B1; C1 R, −γI, D11; B1ᵀ, D11ᵀ, −γI] N_R < 0,   N_R = ker [B2ᵀ D12ᵀ] ⊕ I,
    N_Sᵀ [Aᵀ S + S A, S B1, C1ᵀ; B1ᵀ S, −γI, D11ᵀ; C1, D11, −γI] N_S < 0,   N_S = ker [C2 D21] ⊕ I,
    [R I; I S] ≥ 0.

For the mixed-sensitivity problems of the seed paper (§4.4, ``T_y1u1 = [W1 S; W2 K S; W3 T]``) the measurement
``e = w − G u`` makes ``D21 = I`` square and invertible, and ``Ã = A − B1 D21⁻¹ C2`` has the poles of G and the
weights.  When Ã is Hurwitz (stable plant and weights) the S-inequality is a Lyapunov inequality that any
``S = λ P`` with λ → ∞ satisfies, the coupling constraint drops out, and the optimal γ is that of the
*full-information* problem, given by the R-inequality alone.  This is also exactly why a textbook coupled LMI is
inaccurate on these problems: its optimal S is unbounded.  We therefore solve

1. ``min γ`` subject to the (normalised) R-inequality — for γ_opt;
2. at ``γ_b = backoff × γ_opt`` a full-information gain ``u = F x + L w``.  With ``W = −C1b R − γ B2ᵀ`` and
   ``L = −D11b`` the full-information LMI in ``(R, W, L)`` *is* step 1's R-inequality, whose Riccati equation
   (a Schur complement and ``X = R⁻¹``) has a stabilising solution for γ_b > γ_opt: the central gain
   ``F = −C1b − γ_b B2ᵀ X`` (:func:`central_fi_gain`, no second conic solve).  When that controller would have
   poles faster than ``CENTRAL_POLE_FACTOR × ω_max`` (the central gain grows as γ_b nears γ_opt), the
   full-information LMI is solved instead for the well-conditioned solution that bounds ``F R Fᵀ``;
3. the controller: an observer that reconstructs ``w`` exactly from the measurement, ``ŵ = D21⁻¹(e − C2 x̂)``,
   ``x̂' = (A + B2 F) x̂ + (B1 + B2 L) ŵ``, ``u = F x̂ + L ŵ``; the closed loop equals the full-information one and
   its unobservable error dynamics are Ã.

Numerical conditioning (the job, per the seed's badly scaled plant): frequency scaling ``s → ω0 s``, ``D12``
normalised to ``[0; I]`` by an orthogonal rotation of z and a scaling of u, and state coordinates in which the
H2 (LQR) cost-to-go matrix is the identity, so that R is O(1).  The γ returned is *certified*: the smallest γ
for which the returned R satisfies the R-inequality, checked by eigenvalues outside the solver.  A solve is
trusted only when Clarabel reports it Solved at the requested tolerance and its own γ is certified; otherwise
the problem is re-solved in coordinates recentred on the solution, then in block-balanced coordinates, and the
best certified γ is kept and polished (:func:`_polish_gamma`: bisection with R from the R-inequality's Riccati
equation, each trial certified like a solver R).  When the κ-bounded controller LMI fails, the central controller
is delivered (subject to the same verification).

Both conic problems are built once per problem structure with cvxpy DPP parameters and cached; re-designs with
new numbers apply the parameters to the compiled cone program and call Clarabel directly.  The common
single-input single-output structures are compiled by cvxpy ahead of time and shipped with the package
(:mod:`hinf_lmi.precompile`), because cvxpy's canonicalisation (10–15 ms) costs more than the rest of a design.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import clarabel
import cvxpy as cp
import numpy as np
import scipy.sparse as sp
from cvxpy.atoms.affine.upper_tri import upper_tri_to_full

from ._blocks import block as _block
from .errors import InfeasibleError, InputError, SolverError, UnsupportedProblemError

#: Clarabel tolerances for the γ minimisation (relative gap and feasibility).
SOLVER_TOL = 1e-9
#: Relative margin of strictness used in the controller LMI (LMI ≤ −margin·γ_b·I).
STRICT_MARGIN = 1e-7
#: A solve is self-certified when the certified γ exceeds the solver's γ by at most this (relative); one that is not
#: (or is not trusted, see lmi_synthesis) is recentred and re-solved, keeping the best certified γ.  (The aim for
#: γ_opt is 1e-6, the acceptance bound 1e-4.)
RECENTER_GAP = 1e-7
#: A γ solve is trusted only if its primal and dual objectives agree to this (relative to max(1, γ)).
TRUST_GAP = 1e-7
#: The tolerance a failed γ solve is retried with.
LOOSE_TOL = 1e-6
#: Eigenvalue floors (relative to λ_max(R)) tried when certifying γ from a solver's R.
CERTIFY_FLOORS = (1e-12, 1e-10, 1e-8, 1e-6)
#: Bumped whenever a compiled formulation changes, so stale disk caches are ignored (then regenerate the shipped
#: problems: ``python -m hinf_lmi.precompile``).
FORMULATION_VERSION = 3


@dataclass(frozen=True)
class _Normalized:
    """The scaled generalized plant and the maps needed to undo the scaling."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    w0: float            # frequency scale: P_scaled(s) = P(w0 s)
    Su: np.ndarray       # u = Su ũ
    Theta: np.ndarray    # z̃ = Θ z  (orthogonal)
    nu: int


def require_invertible_d21(D21: np.ndarray) -> None:
    """The LMI route's scope: ``D21`` square and invertible (every mixed-sensitivity problem has ``D21 = I``).

    Raises
    ------
    UnsupportedProblemError
        Otherwise (such a plant is handled by ``method="riccati"``).
    """
    if D21.shape[0] != D21.shape[1] or np.linalg.matrix_rank(D21) < D21.shape[0]:
        raise UnsupportedProblemError(
            f"the LMI route needs D21 square and invertible (as in every mixed-sensitivity problem); this plant "
            f"has D21 of shape {D21.shape}: use method='riccati'")


def split_lmi_plant(P: Any, nmeas: int, ncon: int) -> tuple[tuple, np.ndarray]:
    """The blocks of :func:`split_plant`, checked against the LMI route's scope
    (:func:`require_invertible_d21`), and the eigenvalues of ``Ã = A − B1 D21⁻¹ C2`` (which decide the route)."""
    blocks = split_plant(P, nmeas, ncon)
    A, B1, C2, D21 = blocks[0], blocks[1], blocks[4], blocks[7]
    require_invertible_d21(D21)
    ea = np.linalg.eigvals(A - B1 @ np.linalg.solve(D21, C2)) if A.shape[0] else np.zeros(0)
    return blocks, ea


def split_plant(P: Any, nmeas: int, ncon: int):
    """Partition a generalized plant into A, B1, B2, C1, C2, D11, D12, D21, D22."""
    A = np.asarray(P.A, dtype=float)
    B = np.asarray(P.B, dtype=float)
    C = np.asarray(P.C, dtype=float)
    D = np.asarray(P.D, dtype=float)
    nw = B.shape[1] - ncon
    nz = C.shape[0] - nmeas
    if nw < 0 or nz < 0:
        raise InputError(f"nmeas={nmeas}, ncon={ncon} exceed the plant's {C.shape[0]} outputs / {B.shape[1]} inputs")
    return (A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw], D[nz:, nw:])


def normalize(A, B1, B2, C1, C2, D11, D12, D21) -> _Normalized:
    """Frequency-scale the plant and bring D12 to ``[0; I]``."""
    n = A.shape[0]
    nu = B2.shape[1]
    ev = np.abs(np.linalg.eigvals(A)) if n else np.array([1.0])
    ev = ev[ev > 0]
    w0 = float(np.sqrt(ev.max() * ev.min())) if ev.size else 1.0
    if not np.isfinite(w0) or w0 <= 0:
        w0 = 1.0
    sw = np.sqrt(w0)
    A = A / w0
    B1, B2 = B1 / sw, B2 / sw
    C1, C2 = C1 / sw, C2 / sw
    # D12 = U [Σ; 0] Vᵀ  ->  ũ = Σ Vᵀ u,  z̃ = [U2ᵀ; U1ᵀ] z  so that D̃12 = [0; I]
    U, s, Vt = np.linalg.svd(D12)
    Su = Vt.T @ np.diag(1.0 / s)
    nz = D12.shape[0]
    Theta = np.vstack([U[:, nu:].T, U[:, :nu].T]) if nz > nu else U[:, :nu].T
    return _Normalized(A=A, B1=B1, B2=B2 @ Su, C1=Theta @ C1, C2=C2, D11=Theta @ D11,
                       D12=Theta @ D12 @ Su, D21=D21, w0=w0, Su=Su, Theta=Theta, nu=nu)


# ----------------------------------------------------------------------------------------------------------
# compiled problems
# ----------------------------------------------------------------------------------------------------------
class _AffineMap:
    """The map from parameter values to Clarabel's data, extracted from cvxpy's compiled ``ParamConeProg``.

    cvxpy's DPP compilation produces a sparse tensor ``T`` with ``data = T @ [params; 1]`` for the non-zeros of
    the conic data ``[A b]`` (fixed sparsity pattern) and a tensor for the objective.  Keeping only these arrays
    (not cvxpy's problem objects) makes applying parameters a sparse mat-vec, and the stored form plain arrays
    (:meth:`to_arrays`, :meth:`from_arrays`): a conic program in Clarabel's convention.  Reading a stored map
    back only relies on cvxpy's upper-triangular vectorisation of symmetric variables (:meth:`split`);
    ``tests/test_precompiled.py`` checks the shipped maps against the installed cvxpy.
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

    @classmethod
    def from_param_prog(cls, pp: Any, param_ids: dict, variables: dict, dims: Any) -> "_AffineMap":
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
    def from_arrays(cls, arrs: Any) -> "_AffineMap":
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
        data = self.red @ pv
        k = self._k
        A = sp.csc_matrix((-data[:k], self._A_indices, self._A_indptr), shape=(self.m, self.nvar))
        b = np.zeros(self.m)
        b[self._b_rows] = data[k:]
        qd = self.qt @ pv
        return np.asarray(qd[:self.nvar]).ravel(), float(qd[self.nvar]), A, b

    def split(self, x: np.ndarray) -> dict:
        out = {}
        for name, (col, size, shape, symmetric) in self.vars.items():
            v = np.asarray(x[col:col + size], dtype=float)
            if shape and symmetric and v.size != int(np.prod(shape)):
                v = _upper_tri_to_full(shape[0]) @ v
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


#: Where the compiled problems shipped with the package live (``python -m hinf_lmi.precompile`` writes them).
PRECOMPILED_DIR = Path(__file__).parent / "precompiled"


def _user_cache_dir() -> Path:
    return Path(os.environ.get("HINF_LMI_CACHE", Path.home() / ".cache" / "hinf-lmi"))


class _Compiled:
    """A DPP cvxpy problem compiled once per structure; solved by applying parameters and calling Clarabel.

    The compiled cone program (the affine map from parameter values to Clarabel's data, :class:`_AffineMap`) is
    looked up, in order, among the problems compiled by cvxpy ahead of time and shipped with the package
    (:data:`PRECOMPILED_DIR`, the common single-input single-output structures; ``HINF_LMI_PRECOMPILED=0``
    disables them), in the user's disk cache (``$HINF_LMI_CACHE`` or ``~/.cache/hinf-lmi``), and otherwise
    compiled by cvxpy now and written to the disk cache.  Files are keyed by the formulation and the problem
    dimensions; one that cannot be read, or is from another formulation version, is ignored.  ``source`` says
    which of "shipped", "disk" or "cvxpy" supplied the map.
    """

    def __init__(self, key: tuple, builder):
        self.key = key
        self._builder = builder
        self.param_prog = None
        self.compile_time = 0.0
        self.source = None

    @property
    def file_name(self) -> str:
        return "-".join(str(k) for k in self.key) + f"-f{FORMULATION_VERSION}.npz"

    def compile_now(self) -> _AffineMap:
        """Build the problem and compile it with cvxpy (no cache involved)."""
        problem, params, variables = self._builder()
        rng = np.random.default_rng(0)
        for p in params.values():  # cvxpy needs values to pick its reductions; DPP makes the map value-free
            p.value = np.abs(rng.standard_normal(p.shape)) + 1.0 if p.is_nonneg() else rng.standard_normal(p.shape)
        data, _chain, _inv = problem.get_problem_data(cp.CLARABEL)
        return _AffineMap.from_param_prog(data[cp.settings.PARAM_PROB], {n: p.id for n, p in params.items()},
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
        dirs = [("disk", _user_cache_dir())]
        if os.environ.get("HINF_LMI_PRECOMPILED", "1") != "0":
            dirs.insert(0, ("shipped", PRECOMPILED_DIR))
        for source, directory in dirs:
            try:
                with np.load(directory / self.file_name, allow_pickle=False) as arrs:
                    self.param_prog = _AffineMap.from_arrays(arrs)
                self.source = source
                break
            except Exception:  # absent, unreadable or from another formulation: try the next source
                continue
        else:
            self.param_prog = self.compile_now()
            self.source = "cvxpy"
            try:
                self.write(_user_cache_dir())
            except OSError:  # a read-only home directory only costs the compile next time
                pass
        self._cones = self.param_prog.clarabel_cones()
        self.compile_time = time.perf_counter() - t

    def solve(self, values: dict, tol: float = SOLVER_TOL, max_iter: int = 200) -> tuple[dict, dict]:
        """Apply ``values`` (name → array) to the compiled program and solve with Clarabel.

        Returns the variables by name (empty dict when the solver did not reach Solved/AlmostSolved) and
        the solver information (status, iterations, time, primal and dual objectives).
        """
        compile_time = 0.0
        if self.param_prog is None:
            self._compile()
            compile_time = self.compile_time
        c, d, A, b = self.param_prog.apply(values)
        nvar = c.shape[0]
        solver = clarabel.DefaultSolver(_zero_quadratic(nvar), c, A, b, self._cones, _settings(tol, max_iter))
        sol = solver.solve()
        status = str(sol.status)
        info = {"status": status, "iterations": int(sol.iterations), "solve_time": float(sol.solve_time),
                "obj_primal": float(sol.obj_val) + float(d), "obj_dual": float(sol.obj_val_dual) + float(d),
                "compile_time": compile_time, "compile_source": self.source}
        x = np.asarray(sol.x)
        if not np.all(np.isfinite(x)) or status not in ("Solved", "AlmostSolved"):
            return {}, info
        return self.param_prog.split(x), info


@lru_cache(maxsize=32)
def _zero_quadratic(nvar: int) -> sp.csc_matrix:
    """The (empty) quadratic term of Clarabel's objective: every problem here is a linear SDP."""
    return sp.csc_matrix((nvar, nvar))


@lru_cache(maxsize=32)
def _settings(tol: float, max_iter: int) -> Any:
    """Clarabel settings for a tolerance (built once; Clarabel copies them into each solver)."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = tol
    settings.tol_gap_rel = tol
    settings.tol_feas = tol
    settings.max_iter = max_iter
    return settings


@lru_cache(maxsize=32)
def _upper_tri_to_full(n: int):
    """cvxpy's map from the reduced (upper-triangular) vector of a symmetric variable to its full matrix."""
    return upper_tri_to_full(n).tocsr()


def _sym(M):
    return (M + M.T) / 2


def _build_gamma(n: int, nza: int, nu: int, nw: int):
    """min γ s.t. the normalised R-inequality (D12 = [0; I]), R ≥ 0."""
    Ar = cp.Parameter((n, n), name="Ar")        # A − B2 C1b
    Q = cp.Parameter((n, n), name="Q")  # B2 B2ᵀ
    C1a = cp.Parameter((nza, n), name="C1a")
    B1r = cp.Parameter((n, nw), name="B1r")     # B1 − B2 D11b
    D11a = cp.Parameter((nza, nw), name="D11a")
    R = cp.Variable((n, n), symmetric=True, name="R")
    g = cp.Variable(name="g")
    blocks = [[Ar @ R + R @ Ar.T - g * Q, R @ C1a.T, B1r],
              [C1a @ R, -g * np.eye(nza), D11a],
              [B1r.T, D11a.T, -g * np.eye(nw)]] if nza else \
             [[Ar @ R + R @ Ar.T - g * Q, B1r], [B1r.T, -g * np.eye(nw)]]
    M = cp.bmat(blocks)
    prob = cp.Problem(cp.Minimize(g), [_sym(M) << 0, R >> 0])
    params = {"Ar": Ar, "Q": Q, "C1a": C1a, "B1r": B1r, "D11a": D11a}
    if not nza:
        params.pop("C1a")
        params.pop("D11a")
    return prob, params, {"R": R, "g": g}


def _plant_parameters(n: int, nz: int, nu: int, nw: int) -> tuple:
    """cvxpy parameters A, B1, B2, C1, D11, D12 of a generalized plant (without the measurement rows)."""
    return (cp.Parameter((n, n), name="A"), cp.Parameter((n, nw), name="B1"), cp.Parameter((n, nu), name="B2"),
            cp.Parameter((nz, n), name="C1"), cp.Parameter((nz, nw), name="D11"),
            cp.Parameter((nz, nu), name="D12"))


def _build_controller(n: int, nz: int, nu: int, nw: int):
    """Full-information LMI at fixed γ_b (``u = F x + L w``, ``F = W R⁻¹``) with a bound κ on F R Fᵀ: min κ."""
    A, B1, B2, C1, D11, D12 = _plant_parameters(n, nz, nu, nw)
    gb = cp.Parameter(nonneg=True, name="gb")
    marg = cp.Parameter(nonneg=True, name="marg")
    rho = cp.Parameter(nonneg=True, name="rho")
    R = cp.Variable((n, n), symmetric=True, name="R")
    W = cp.Variable((nu, n), name="W")
    Lw = cp.Variable((nu, nw), name="L")
    kappa = cp.Variable(name="kappa")
    X = A @ R + B2 @ W
    Z = C1 @ R + D12 @ W
    Bw = B1 + B2 @ Lw
    Dw = D11 + D12 @ Lw
    M = cp.bmat([[X + X.T, Bw, Z.T], [Bw.T, -gb * np.eye(nw), Dw.T], [Z, Dw, -gb * np.eye(nz)]])
    N = cp.bmat([[kappa * np.eye(nu), W], [W.T, R]])
    # R ⪰ 0 follows from N ⪰ 0; the trace bound keeps the problem bounded (κ falls as R grows) at the cost
    # of one linear inequality instead of a PSD cone
    cons = [_sym(M) << -marg * np.eye(n + nw + nz), _sym(N) >> 0, cp.trace(R) <= rho * n]
    prob = cp.Problem(cp.Minimize(kappa), cons)
    params = {"A": A, "B1": B1, "B2": B2, "C1": C1, "D11": D11, "D12": D12, "gb": gb, "marg": marg,
              "rho": rho}
    return prob, params, {"R": R, "W": W, "L": Lw, "kappa": kappa}


def _build_gamma_sf(n: int, nz: int, nu: int, nw: int):
    """min γ over the state-feedback LMI in (R, W): the fallback when B2 is so large (cheap control) that the
    normalised R-inequality is badly conditioned; by the elimination lemma it has the same optimum."""
    A, B1, B2, C1, D11, D12 = _plant_parameters(n, nz, nu, nw)
    R = cp.Variable((n, n), symmetric=True, name="R")
    W = cp.Variable((nu, n), name="W")
    g = cp.Variable(name="g")
    X = A @ R + B2 @ W
    Z = C1 @ R + D12 @ W
    M = cp.bmat([[X + X.T, B1, Z.T], [B1.T, -g * np.eye(nw), D11.T], [Z, D11, -g * np.eye(nz)]])
    prob = cp.Problem(cp.Minimize(g), [_sym(M) << 0, R >> 0])
    return prob, {"A": A, "B1": B1, "B2": B2, "C1": C1, "D11": D11, "D12": D12}, {"R": R, "W": W, "g": g}


@lru_cache(maxsize=64)
def _gamma_problem(n: int, nza: int, nu: int, nw: int) -> _Compiled:
    return _Compiled(("gamma", n, nza, nu, nw), lambda: _build_gamma(n, nza, nu, nw))


@lru_cache(maxsize=64)
def _gamma_problem_sf(n: int, nz: int, nu: int, nw: int) -> _Compiled:
    return _Compiled(("gamma_sf", n, nz, nu, nw), lambda: _build_gamma_sf(n, nz, nu, nw))


@lru_cache(maxsize=64)
def _controller_problem(n: int, nz: int, nu: int, nw: int) -> _Compiled:
    return _Compiled(("controller", n, nz, nu, nw), lambda: _build_controller(n, nz, nu, nw))


# ----------------------------------------------------------------------------------------------------------
# the R-inequality as a numpy function (for certification)
# ----------------------------------------------------------------------------------------------------------
def _r_lmi(Ar, Q, C1a, B1r, D11a, R, g):
    n, nw = B1r.shape
    nza = C1a.shape[0]
    top = [Ar @ R + R @ Ar.T - g * Q, R @ C1a.T, B1r]
    M = _block([top, [C1a @ R, -g * np.eye(nza), D11a], [B1r.T, D11a.T, -g * np.eye(nw)]])
    return _sym(M)


def certify_gamma(data: dict, R: np.ndarray, g_hint: float) -> float:
    """Smallest γ certified by ``R`` or by a slightly regularised ``R`` (see :func:`certify_gamma_r`)."""
    return certify_gamma_r(data, R, g_hint)[0]


def certify_gamma_r(data: dict, R: np.ndarray, g_hint: float) -> tuple[float, np.ndarray | None]:
    """Smallest γ certified by ``R`` or by a slightly regularised ``R``, and the matrix that certifies it.

    An interior-point solution near the optimum has eigenvalues of R at round-off level (R → singular as
    γ → γ_opt); how they are lifted to make R positive definite decides how well the solver's γ can be
    certified, so the floors ``1e-12 … 1e-6 × λ_max(R)`` are tried and the smallest certified γ is kept.
    Returns ``(inf, None)`` when no floor certifies anything.
    """
    R = _sym(R)
    w, U = np.linalg.eigh(R)
    if w[-1] <= 0:
        return np.inf, None
    best: tuple[float, np.ndarray | None] = (np.inf, None)
    for floor in CERTIFY_FLOORS:
        Rf = (U * np.maximum(w, floor * w[-1])) @ U.T
        g = _certify_pd(data, Rf, g_hint)
        if g < best[0]:
            best = (g, Rf)
        if best[0] <= g_hint * (1 + RECENTER_GAP):
            break
    return best


def _certify_pd(data: dict, R: np.ndarray, g_hint: float) -> float:
    """Smallest γ (to ~1e-12 relative) at which the positive definite ``R`` satisfies the R-inequality.

    The R-inequality is ``L(γ) = L0 − γ J ⪯ 0`` with ``J ⪰ 0``; its root is found by :func:`newton_root`.
    Returns ``inf`` when ``R`` certifies no γ (a direction the inequality cannot satisfy for any γ).
    """
    L0 = _r_lmi(data["Ar"], data["Q"], data["C1a"], data["B1r"], data["D11a"], R, 0.0)
    # L(γ) = L0 − γ J with J = blkdiag(Q, I, I) (the γ-terms of the R-inequality)
    n = R.shape[0]
    J = np.eye(L0.shape[0])
    J[:n, :n] = data["Q"]
    return newton_root(L0, J, g_hint)


def newton_root(L0: np.ndarray, J: np.ndarray, g_hint: float) -> float:
    """Smallest γ (to ~1e-12 relative) with ``λ_max(L0 − γ J) ≤ 0``, for ``J ⪰ 0``; ``inf`` if none.

    ``f(γ) = λ_max(L0 − γ J)`` is convex and non-increasing, so Newton's method (``f' = −vᵀ J v``, v the top
    eigenvector) started left of the root converges monotonically without overshooting; the returned γ is
    checked to satisfy ``f(γ) ≤ 0``.  Starts just below ``g_hint``.
    """
    g = max(g_hint, 1e-300) * (1 - 1e-4)

    def top(gv: float) -> tuple[float, np.ndarray]:
        ew, ev = np.linalg.eigh(L0 - gv * J)
        return ew[-1], ev[:, -1]

    f, v = top(g)
    if f <= 0:
        return g
    scale = max(1.0, float(np.max(np.abs(L0))))
    for _ in range(60):
        slope = float(v @ J @ v)
        if slope <= 1e-14 * scale:
            return np.inf
        step = f / slope
        g += step
        f, v = top(g)
        if step <= 1e-13 * g or f <= 0:
            break
    for _ in range(40):
        if f <= 0:
            return g
        g *= 1 + 1e-11
        f, v = top(g)
    return np.inf


def _lqr_coordinates(A, B2, C1, D12) -> np.ndarray:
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
        H = _block([[Ah, -B2 @ Ri @ B2.T], [-(Qc - Sc @ Ri @ Sc.T), -Ah.T]])
        w, V = np.linalg.eig(H)
        stable = np.argsort(w.real)[:n]
        if np.any(w.real[stable] >= 0):
            raise np.linalg.LinAlgError("no stabilizing solution")
        V1, V2 = V[:n, stable], V[n:, stable]
        X = np.real(np.linalg.solve(V1.T, V2.T)).T
        w, U = np.linalg.eigh(_sym(X))
        if w[0] <= 0 or not np.all(np.isfinite(w)):
            raise np.linalg.LinAlgError("not positive definite")
        return U / np.sqrt(w)
    except (np.linalg.LinAlgError, ValueError):
        return np.eye(n)


#: Relative regularisation of the central full-information Riccati equation (its solution then satisfies the
#: R-inequality strictly, by this margin relative to the equation's scale).
CENTRAL_EPS = 1e-9


def central_fi_gain(A: np.ndarray, B1: np.ndarray, B2: np.ndarray, C1: np.ndarray, D11: np.ndarray, nza: int,
                    gb: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float] | None:
    """The central full-information gain ``u = F x + L w`` at ``γ_b``, from the R-inequality itself.

    In the normalised coordinates (``D12 = [0; I]``, z = [z_a; z_b]) the choice ``W = −C1b R − γ B2ᵀ``,
    ``L = −D11b`` turns the full-information LMI (the bounded-real LMI of the closed loop) *exactly* into the
    R-inequality of the γ minimisation (complete the square in the z_b block).  A Schur complement on its
    ``[−γI D11a; D11aᵀ −γI]`` block and ``X = R⁻¹`` make that the Riccati inequality
    ``Âᵀ X + X Â + X Ŵ X + Ĝ ≺ 0`` with ``Â = Ar + B1r N21 C1a``, ``Ĝ = C1aᵀ N11 C1a``,
    ``Ŵ = B1r N22 B1rᵀ − γ B2 B2ᵀ`` and ``N = −[−γI D11a; D11aᵀ −γI]⁻¹``.  With ``X = c·Y`` and
    ``c = sqrt(‖Ĝ‖/‖Ŵ‖)`` (balancing), the stabilising solution of Y's equation with weights ``c·Ŵ`` and
    ``Ĝ/c + ε I`` (from the stable invariant subspace of its Hamiltonian) satisfies the inequality strictly, and
    ``F = W R⁻¹ = −C1b − γ B2ᵀ X`` needs no inverse.  This is the full-information part of the central H∞
    controller (Doyle–Glover–Khargonekar–Francis), here derived from and certified by the LMI.

    Returns ``(F, L, X, margin)`` (``margin``: smallest eigenvalue of minus the Riccati inequality's left side,
    positive when it holds strictly), or None when γ_b is too small for a stabilising solution or the computation is
    numerically unreliable (the controller step then solves the controller LMI instead; :func:`_polish_gamma`
    takes γ_b as below the optimum).
    """
    n, nw = B1.shape
    nu = B2.shape[1]
    C1a, C1b = C1[:nza], C1[nza:]
    D11a, D11b = D11[:nza], D11[nza:]
    Ar = A - B2 @ C1b
    B1r = B1 - B2 @ D11b
    M = _block([[-gb * np.eye(nza), D11a], [D11a.T, -gb * np.eye(nw)]])
    try:
        if np.linalg.eigvalsh(M)[-1] >= 0:       # ‖D11a‖ ≥ γ_b: no solution at this γ
            return None
        Nm = -np.linalg.inv(M)
        N11, N12, N22 = Nm[:nza, :nza], Nm[:nza, nza:], Nm[nza:, nza:]
        Ah = Ar + B1r @ N12.T @ C1a
        G = _sym(C1a.T @ N11 @ C1a)
        Wm = _sym(B1r @ N22 @ B1r.T - gb * B2 @ B2.T)
        # balance the equation: X = c·Y with c = sqrt(‖Ĝ‖/‖Ŵ‖) gives Y's equation the weights c·Ŵ and Ĝ/c of
        # equal size (a symplectic similarity of the Hamiltonian; with cheap control ‖Ŵ‖/‖Ĝ‖ reaches 1e8 and the
        # unbalanced Hamiltonian's eigenvalues near the imaginary axis come out with the wrong sign)
        gmax, wmax = float(np.max(np.abs(G))), float(np.max(np.abs(Wm)))
        c = float(np.sqrt(gmax / wmax)) if gmax > 0 and wmax > 0 else 1.0
        Wc, Gc = c * Wm, G / c
        scale = max(1.0, float(np.max(np.abs(Gc))), float(np.max(np.abs(Wc))))
        reg = CENTRAL_EPS * scale * np.eye(n)
        H = _block([[Ah, Wc], [-(Gc + reg), -Ah.T]])
        w, V = np.linalg.eig(H)
        order = np.argsort(w.real)
        stable = order[:n]
        if not (np.all(w.real[stable] < 0) and np.all(w.real[order[n:]] > 0)):
            return None                          # eigenvalues on the imaginary axis: γ_b ≤ γ_opt
        V1, V2 = V[:n, stable], V[n:, stable]
        Y = _sym(np.real(np.linalg.solve(V1.T, V2.T)).T)     # an ill-conditioned V1 shows in the residual
        if np.linalg.eigvalsh(Y)[0] < -1e-9 * max(1.0, float(np.max(np.abs(Y)))):
            return None
        res = Ah.T @ Y + Y @ Ah + Y @ Wc @ Y + Gc
        if not np.all(np.isfinite(res)) or np.max(np.abs(res + reg)) > 1e-6 * scale * max(1.0, np.max(np.abs(Y))) ** 2:
            return None
        X = c * Y
        # margin of the Riccati inequality of X (unregularised Ĝ): ≈ c·ε·scale > 0 when it holds strictly
        margin = float(c * np.linalg.eigvalsh(-_sym(res))[0]) if n else 0.0
    except (np.linalg.LinAlgError, ValueError):
        return None
    F = -C1b - gb * B2.T @ X
    L = -D11b.reshape(nu, nw)
    return F, L, X, margin


#: The central gain is kept only if its controller's fastest pole is within this factor of ω_max; otherwise the
#: κ-bounded controller LMI is solved (on the reference set its controllers' poles stay below 8·ω_max, while the
#: central one reaches 750·ω_max on a few problems: within the 1e3 limit, but needlessly fast).
CENTRAL_POLE_FACTOR = 10.0


def _observer_controller(N: _Normalized, Tc, Ac, B1c, B2c, F, Lc) -> tuple:
    """The output-feedback controller (original units) that runs the full-information gain on reconstructed w.

    In the scaled coordinates: ``ŵ = D21⁻¹ (e − C2 x̂)``, ``x̂' = (A + B2 F) x̂ + (B1 + B2 L) ŵ``,
    ``ũ = F x̂ + L ŵ``; its closed loop equals the full-information one, plus the unobservable error dynamics Ã.
    """
    Bw = B1c + B2c @ Lc
    D21i = np.linalg.inv(N.D21)
    C2c = N.C2 @ Tc
    AK = Ac + B2c @ F - Bw @ D21i @ C2c
    BK = Bw @ D21i
    CK = F - Lc @ D21i @ C2c
    DK = Lc @ D21i
    # undo scaling: K(s) = Su · Ks(s / w0)
    sw = np.sqrt(N.w0)
    return AK * N.w0, BK * sw, N.Su @ CK * sw, N.Su @ DK


@dataclass(frozen=True)
class LmiSolution:
    """Raw result of the LMI route (before verification)."""

    gamma_opt: float
    K: tuple  # (AK, BK, CK, DK) for the *original* plant (D22 = 0 assumed)
    diagnostics: dict
    timings: dict


def _gamma_data(N: _Normalized, T: np.ndarray) -> dict:
    Ti = np.linalg.inv(T)
    A, B1, B2, C1 = Ti @ N.A @ T, Ti @ N.B1, Ti @ N.B2, N.C1 @ T
    nza = C1.shape[0] - N.nu
    C1a, C1b = C1[:nza], C1[nza:]
    D11a, D11b = N.D11[:nza], N.D11[nza:]
    return {"Ar": A - B2 @ C1b, "Q": _sym(B2 @ B2.T), "C1a": C1a, "B1r": B1 - B2 @ D11b, "D11a": D11a}


#: Relative width of the bracket at which :func:`_polish_gamma` stops, and how many trials in a row with a Riccati
#: solution that certifies nothing better it makes before giving up.
POLISH_RTOL = 1e-9
POLISH_MAX_MISSES = 6


def _polish_gamma(N: _Normalized, T: np.ndarray, nza: int, g_hi: float, g_lo: float) -> tuple:
    """Lower a certified upper bound ``g_hi`` on γ_opt when no solve was trusted (AlmostSolved, loosened
    tolerance or the state-feedback form, whose R can certify a γ up to ~1e-5 above the optimum).

    Bisection on γ in ``[g_lo, g_hi]``: at each trial γ the stabilising solution X of the R-inequality's
    Riccati equation (:func:`central_fi_gain`, in the coordinates T of the best solve) gives ``R = X⁻¹``, which
    is certified in the R-inequality by eigenvalues like any solver R (:func:`certify_gamma_r`).  No stabilising
    solution raises the lower end; one that exists lowers the search's upper end (γ_opt is below it), and the
    certified bound whenever its R certifies a lower γ.  Stops when the bracket is narrower than
    :data:`POLISH_RTOL` or after :data:`POLISH_MAX_MISSES` trials in a row that certify nothing new.
    Returns ``(γ, R, steps)``: the best certified γ and its R (``None`` if nothing improved).
    """
    Ti = np.linalg.inv(T)
    Ac, B1c, B2c, C1c = Ti @ N.A @ T, Ti @ N.B1, Ti @ N.B2, N.C1 @ T
    data = _gamma_data(N, T)
    lo, up, hi, R_best, steps, misses = g_lo, g_hi, g_hi, None, 0, 0
    while up - lo > POLISH_RTOL * up and misses < POLISH_MAX_MISSES:
        gt = 0.5 * (lo + up)
        steps += 1
        cen = central_fi_gain(Ac, B1c, B2c, C1c, N.D11, nza, gt)
        if cen is None:
            lo = gt
            continue
        up = gt
        try:
            gc, Rc = certify_gamma_r(data, np.linalg.inv(cen[2]), gt)
        except np.linalg.LinAlgError:
            gc, Rc = np.inf, None
        if gc < hi:
            hi, R_best, misses = gc, Rc, 0
        else:
            misses += 1
    return hi, R_best, steps


def lmi_synthesis(P: Any, nmeas: int, ncon: int, *, backoff: float = 1.01, tol: float = SOLVER_TOL,
                  gamma: float | None = None, omega_max: float | None = None,
                  controller: str = "central") -> LmiSolution:
    """Optimal γ and a controller at ``backoff × γ_opt`` by the LMI route described in the module docstring.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant with ``D22 = 0`` (the caller applies the loop shift).
    nmeas, ncon : int
        Number of measurements and controls.
    backoff : float
        The controller is designed at ``backoff × γ_opt``.
    tol : float
        Clarabel's gap and feasibility tolerances.
    gamma : float, optional
        Design the controller at this γ instead (it must be ≥ γ_opt).
    omega_max : float, optional
        Bandwidth scale of the fast-pole test; used to choose among candidate controllers when
        ``A − B1 D21⁻¹ C2`` is unstable (:func:`hinf_lmi.lmi_unstable.lmi_synthesis_general`).
    controller : {"central", "lmi"}
        How the full-information gain at γ_b is obtained: ``"central"`` from the Riccati equation of the
        R-inequality (:func:`central_fi_gain`; no second conic solve), falling back to the controller LMI when
        that is unreliable; ``"lmi"`` from the κ-bounded controller LMI directly.

    Returns
    -------
    LmiSolution

    Raises
    ------
    UnsupportedProblemError
        D21 not square invertible (the LMI route's scope; use Riccati).
    ImaginaryAxisZeroError
        ``A − B1 D21⁻¹ C2`` with an eigenvalue on the imaginary axis (P21 has an imaginary-axis zero).
    SolverError, InfeasibleError
    """
    t0 = time.perf_counter()
    if controller not in ("central", "lmi"):
        raise InputError(f"controller = {controller!r}; use 'central' or 'lmi'")
    (A, B1, B2, C1, C2, D11, D12, D21, _D22), ea = split_lmi_plant(P, nmeas, ncon)
    n = A.shape[0]
    nw, nz, nu = B1.shape[1], C1.shape[0], B2.shape[1]
    if n and np.max(ea.real) >= -1e-12 * max(1.0, np.max(np.abs(ea))):
        # an unstable plant (or weight): the S-inequality matters on the unstable part of Ã
        from .lmi_unstable import lmi_synthesis_general

        return lmi_synthesis_general(P, nmeas, ncon, backoff=backoff, omega_max=omega_max, gamma=gamma, tol=tol)
    N = normalize(A, B1, B2, C1, C2, D11, D12, D21)
    nza = nz - nu
    T = _lqr_coordinates(N.A, N.B2, N.C1, N.D12)
    t_setup = time.perf_counter() - t0
    gprob = _gamma_problem(n, nza, nu, nw)
    diag: dict = {"path": "full-information", "w0": N.w0, "cond_T": float(np.linalg.cond(T))}
    solves = []
    best = (np.inf, None, None)
    t1 = time.perf_counter()
    # Documented remedy for a failed or inaccurate solve: loosen the tolerance once; recentre on the returned R
    # (coordinates in which it is the identity) and re-solve; failing that, restart from the block-balanced
    # coordinates of the generalized plant.
    g_solver = np.inf   # smallest γ any solve returned (the lower end of the polishing bracket)
    converged = polish_now = False
    for T0 in (T, np.eye(n)):
        T = T0
        for _attempt in range(3):
            data = _gamma_data(N, T)
            vals = dict(data)
            if not nza:
                vals.pop("C1a")
                vals.pop("D11a")
            for stol in dict.fromkeys((tol, max(tol, LOOSE_TOL))):
                sol, info = gprob.solve(vals, tol=stol)
                solves.append(dict(info, tol=stol))
                if sol:
                    break
            if not sol:
                Ti = np.linalg.inv(T)
                sfp = _gamma_problem_sf(n, nz, nu, nw)
                sol, info = sfp.solve({"A": Ti @ N.A @ T, "B1": Ti @ N.B1, "B2": Ti @ N.B2, "C1": N.C1 @ T,
                                       "D11": N.D11, "D12": N.D12}, tol=tol)
                solves.append(dict(info, tol=tol, form="state-feedback"))
            if not sol:
                break
            gc, Rc = certify_gamma_r(data, sol["R"], sol["g"])
            g_solver = min(g_solver, sol["g"])
            if gc < best[0]:
                best = (gc, T, Rc)
            last = solves[-1]
            self_certified = np.isfinite(gc) and abs(gc - sol["g"]) <= RECENTER_GAP * abs(gc) and gc <= best[0]
            # Trusted (converged): a solve of the normalised R-inequality at the requested tolerance whose γ is
            # itself certified (its R satisfies the inequality at that γ), with primal and dual objectives
            # agreeing, and no other solve certifying a lower γ.  The state-feedback fallback is never trusted
            # (on badly scaled problems its Solved γ was 3e-5 high although self-certified): its certified γ is
            # polished instead (_polish_gamma).  Anything else is re-solved in recentred coordinates (then, if
            # nothing was certified, in the block-balanced ones), and the best certified γ is polished.
            if (self_certified and "form" not in last and last["tol"] == tol
                    and abs(last["obj_primal"] - last["obj_dual"]) <= TRUST_GAP * max(1.0, abs(gc))):
                converged = True
                break
            if self_certified and "form" in last:
                polish_now = True
                break
            w, U = np.linalg.eigh(_sym(sol["R"]))
            w = np.maximum(w, 1e-6 * w[-1])
            T = T @ (U * np.sqrt(w))
        if converged or polish_now or np.isfinite(best[0]):
            break   # the block-balanced coordinates only when these certified nothing; otherwise polish
    if not converged and np.isfinite(best[0]):
        # documented remedy for inaccurate solves: polish the certified γ (see _polish_gamma)
        g_new, R_new, steps = _polish_gamma(N, best[1], nza, best[0], min(g_solver, best[0]) * (1 - 1e-4))
        diag["gamma_polish"] = {"gamma_before": best[0], "gamma_after": g_new, "steps": steps}
        if R_new is not None:
            best = (g_new, best[1], R_new)
    t_gamma = time.perf_counter() - t1
    gamma_opt = best[0]
    diag["gamma_solves"] = solves
    diag["solver_iterations"] = sum(s["iterations"] for s in solves)
    if not np.isfinite(gamma_opt):
        status = solves[-1]["status"] if solves else "no solve"
        raise SolverError(f"Clarabel could not solve the γ-minimisation LMI (status {status}) even after "
                          "loosening the tolerance and recentring; try method='riccati'")
    # the solver's (uncertified) lower estimate: dual objectives of the solves Clarabel reports as Solved
    duals = [s["obj_dual"] for s in solves if s["status"] == "Solved"]
    diag["gamma_dual_bound"] = max(duals) if duals else float("nan")
    diag["lmi_min_eig_gamma"] = float(np.linalg.eigvalsh(-_r_lmi(**_gamma_data(N, best[1]), R=_sym(best[2]),
                                                                   g=gamma_opt))[0])
    # ---- controller at γ_b
    gb = backoff * gamma_opt if gamma is None else float(gamma)
    if gb < gamma_opt * (1 - 1e-9):
        raise InfeasibleError(f"γ = {gb:.6g} is below the optimal γ = {gamma_opt:.6g}: no controller achieves it")
    t2 = time.perf_counter()
    w, U = np.linalg.eigh(_sym(best[2]))
    w = np.maximum(w, 1e-6 * w[-1])
    Tr = best[1] @ (U * np.sqrt(w))      # coordinates in which the γ solve's R is (nearly) the identity
    F = None
    compile_ctrl = 0.0
    central = None      # (K, F, L, X, margin) of the central controller, when it exists
    if controller == "central":
        Tc = Tr
        Ti = np.linalg.inv(Tc)
        Ac, B1c, B2c, C1c = Ti @ N.A @ Tc, Ti @ N.B1, Ti @ N.B2, N.C1 @ Tc
        cen = central_fi_gain(Ac, B1c, B2c, C1c, N.D11, nza, gb)
        if cen is not None:
            central = (_observer_controller(N, Tc, Ac, B1c, B2c, cen[0], cen[1]),) + cen
            om = float(max(1.0, np.max(np.abs(np.linalg.eigvals(A))))) if omega_max is None else float(omega_max)
            fastest = float(np.max(np.abs(np.linalg.eigvals(central[0][0])))) if n else 0.0
            diag["central_fastest_pole"] = fastest
            if fastest <= CENTRAL_POLE_FACTOR * om:
                K, F, Lc, X, margin = central
                diag["controller_form"] = "central (Riccati equation of the R-inequality)"
    if F is None:
        cprob = _controller_problem(n, nz, nu, nw)
        # Documented remedy for a failed controller solve: relax the bound on R and the tolerance, then retry in
        # the coordinates of the γ solve (not recentred) and in the plant's block-balanced coordinates; failing
        # all of them, deliver the central controller (its poles are then only held to the 1e3·ω_max limit of
        # the verification).
        attempts = [(Tr, 1e4, 1e-8), (Tr, 1e8, 1e-7), (best[1], 1e4, 1e-8), (np.eye(n), 1e6, 1e-7)]
        for Tc, rho, ctol in attempts:
            Ti = np.linalg.inv(Tc)
            Ac, B1c, B2c, C1c = Ti @ N.A @ Tc, Ti @ N.B1, Ti @ N.B2, N.C1 @ Tc
            vals = {"A": Ac, "B1": B1c, "B2": B2c, "C1": C1c, "D11": N.D11, "D12": N.D12, "gb": gb,
                    "marg": STRICT_MARGIN * gb, "rho": rho}
            csol, cinfo = cprob.solve(vals, tol=ctol)
            compile_ctrl += cinfo["compile_time"]
            diag["solver_iterations"] += cinfo["iterations"]
            if csol:
                break
        cinfo["compile_time"] = compile_ctrl
        diag["controller_solve"] = cinfo
        if not csol and central is not None:
            K, F, Lc, X, margin = central
            diag["controller_form"] = (f"central (Riccati equation of the R-inequality; the controller LMI "
                                       f"failed with status {cinfo['status']})")
        elif not csol:
            raise SolverError(f"Clarabel could not solve the controller LMI at γ = {gb:.6g} "
                              f"(status {cinfo['status']}); try a larger backoff or method='riccati'")
    if F is not None:  # the central controller
        diag["cond_R"] = float(np.linalg.cond(X)) if n else 1.0     # R = X⁻¹: the same condition number
        diag["lmi_min_eig_controller"] = margin
    else:
        Rc, Wc, Lc = _sym(csol["R"]), csol["W"], np.atleast_2d(csol["L"]).reshape(nu, nw)
        diag["controller_form"] = "controller LMI (κ-bounded full information)"
        diag["cond_R"] = float(np.linalg.cond(Rc))
        F = np.linalg.solve(Rc, Wc.T).T  # F = W R⁻¹
        Bw, Dw = B1c + B2c @ Lc, N.D11 + N.D12 @ Lc
        Xc = Ac @ Rc + B2c @ Wc
        Zc = C1c @ Rc + N.D12 @ Wc
        Ms = _block([[Xc + Xc.T, Bw, Zc.T], [Bw.T, -gb * np.eye(nw), Dw.T], [Zc, Dw, -gb * np.eye(nz)]])
        diag["lmi_min_eig_controller"] = float(np.linalg.eigvalsh(-_sym(Ms))[0])
        K = _observer_controller(N, Tc, Ac, B1c, B2c, F, Lc)
    t_ctrl = time.perf_counter() - t2
    diag["gamma_b"] = gb
    t_compile = sum(s["compile_time"] for s in solves) + compile_ctrl
    diag["compile_time"] = t_compile
    # cvxpy compilation (or loading it from the disk cache) counts as setup, not as solve time
    timings = {"setup": t_setup + t_compile, "gamma_solve": t_gamma - sum(s["compile_time"] for s in solves),
               "controller_solve": t_ctrl - compile_ctrl}
    return LmiSolution(gamma_opt=float(gamma_opt), K=K, diagnostics=diag, timings=timings)
