"""Robust H∞ analysis and synthesis for plants that depend affinely on parameters ranging over a polytope.

The family is :math:`P(\\theta) = P_0 + \\sum_i \\theta_i P_i` (state-space data ``A, B, C, D`` affine in
:math:`\\theta`), :math:`\\theta` in the convex hull of given vertices.  For a fixed controller ``K`` the closed
loop ``F_l(P(θ), K)`` is affine in θ as long as no product of two θ-dependent plant blocks appears in it (checked:
see :func:`certify`), so two guaranteed bounds on :math:`\\sup_\\theta \\|F_l(P(\\theta), K)\\|_\\infty` follow
from the bounded-real lemma (BRL)

.. math::

    \\mathcal L(X, \\gamma) = \\begin{bmatrix} A^T X + X A & X B & C^T \\\\ B^T X & -\\gamma I & D^T \\\\
    C & D & -\\gamma I\\end{bmatrix} \\prec 0,\\quad X \\succ 0
    \\;\\Rightarrow\\; A \\text{ Hurwitz},\\ \\|C (sI - A)^{-1} B + D\\|_\\infty < \\gamma .

* ``method="quadratic"`` (quadratic H∞ performance; Boyd, El Ghaoui, Feron & Balakrishnan, *Linear Matrix
  Inequalities in System and Control Theory*, SIAM 1994, §6.3.2): one X for all θ.  For fixed X and γ the BRL
  matrix is affine in the closed-loop data, hence in θ, so the vertex LMIs imply it on the convex hull of the
  vertices.  **Certified set: the polytope itself.**
* ``method="pdlf"`` (affine parameter-dependent Lyapunov function, P. Gahinet, P. Apkarian & M. Chilali, "Affine
  parameter-dependent Lyapunov functions and real parametric uncertainty", *IEEE TAC* 41(3):436-442, 1996):
  :math:`X(\\theta) = X_0 + \\sum_i \\delta_i X_i` in the normalised coordinates :math:`\\delta \\in [-1, 1]^k` of the
  axis-aligned *bounding box* of the polytope.  The BRL matrix is then quadratic in δ; its coefficient of
  :math:`\\delta_i^2` is :math:`Q_i = \\begin{bmatrix} A_i^T X_i + X_i A_i & X_i B_i & 0 \\\\ B_i^T X_i & 0 & 0 \\\\
  0 & 0 & 0\\end{bmatrix}`.  With :math:`M_i \\succeq 0`, :math:`Q_i + M_i \\succeq 0` (multi-convexity) the map
  :math:`g(\\delta) = \\mathcal L(\\delta) + \\sum_i \\delta_i^2 M_i` is convex along every coordinate, so
  :math:`g \\prec 0` at the :math:`2^k` box corners gives :math:`g \\prec 0` on the box and
  :math:`\\mathcal L(\\delta) = g(\\delta) - \\sum_i \\delta_i^2 M_i \\preceq g(\\delta) \\prec 0`
  (their Theorem 3.4 with the relaxation of their Sec. 3.3, applied to the BRL as in their Sec. 4).  Multi-convexity
  arguments need a box, so **the certified set is the bounding box of the polytope**, which contains it
  (an over-bound: the affine family is evaluated outside the polytope too, which is conservative but sound);
  when the polytope is a box the two coincide.

* ``method="polytopic"`` (vertex Lyapunov matrices, R. C. L. F. Oliveira & P. L. D. Peres, "Parameter-dependent
  LMIs in robust analysis: characterization of homogeneous polynomially parameter-dependent solutions via LMI
  relaxations", *IEEE TAC* 52(7):1334-1340, 2007, degree 1, i.e. Ramos & Peres, *IEEE TAC* 47(4), 2002, extended to
  the BRL): :math:`X(\\alpha) = \\sum_v \\alpha_v X_v` over the barycentric coordinates α of the polytope.  With the
  closed-loop data also :math:`\\sum_v \\alpha_v (A_v, B_v, C_v, D_v)`, the homogenised BRL is
  :math:`\\sum_{v,w} \\alpha_v\\alpha_w L_{vw}`, :math:`L_{vw}` the BRL matrix of the data of v with :math:`X_w`;
  :math:`L_{vv} \\prec 0` and :math:`L_{vw} + L_{wv} \\prec 0` (v < w) make it negative for every α ≥ 0.  Every θ of
  the polytope is some Σ α_v θ_v, the parameters are constant, so **certified set: the polytope**, with a
  parameter-dependent Lyapunov function (exact on the polytope, no over-bound).
* :func:`certify_union` — piecewise certificates over a partition supplied by the caller (the EHSS study uses
  sub-boxes): valid for constant parameters, and nearly tight on the EHSS box already with 2×2 pieces.

Rigour with respect to solver inaccuracy.  The SDPs are solved (Clarabel) in well-conditioned coordinates —
``x̃ = D Vᵀ x`` with ``V D² Vᵀ`` the BRL Riccati solution of the worst vertex (or of the centre, or another vertex),
eigenvalues floored and rounded to powers of two — after an exact power-of-two I/O normalisation of the closed loop
(B, C by 2^k, D by 4^k) and an exact power-of-two diagonal state scaling.  The returned Lyapunov matrices are then
mapped back to the exactly scaled coordinates, where the data are the floating-point closed loops themselves, and
every LMI is re-checked there: a matrix counts as negative (positive) definite only if its exactly equilibrated
copy ``P L P`` (P a power-of-two diagonal) has ``λ_max < −(‖P E P‖₂ + EIG_TOL_FACTOR·N·eps·‖P L P‖₂)`` (resp.
``λ_min >`` that), E an elementwise bound on the rounding of forming L (γ_n bounds of the matrix products, which
are formed in extended precision — 80-bit ``long double`` on x86-64 — and rounded once to double, plus the
rounding of the PDLF corner data).  With the Lyapunov matrices fixed, γ_wc is the smallest γ passing the
re-check (bisection, rounded up); the PDLF's ``M_i`` are replaced by PSD matrices that pass it.  Since every LMI is
affine jointly in the Lyapunov matrices and γ, the solver's matrices are also blended with stabilising BRL Riccati
solutions at the vertices, nearly optimal but only marginally feasible (:func:`_polish`); a blend is kept only if it
passes the same re-check at a lower γ.  What remains
unproven: the affine closed-loop model of ``pdlf`` is built from floating-point closed loops (rounding ~1e-16
relative), and the eigensolver's backward error is taken as the standard LAPACK bound with a safety factor.
The quadratic and polytopic SDPs reach Clarabel as conic data assembled directly from the LMI data — the arrays
cvxpy's canonicalisation of the same formulation produces, bit for bit (:data:`SDP_ASSEMBLY`) — so the solver's
answers are cvxpy's without its compilation time; the PDLF SDP is compiled by cvxpy.

Beside the bound, :func:`certify` evaluates the closed loop on a grid of the polytope with
:func:`hinf_lmi.hinf_norm` (a lower bound on the true worst case) and reports the ratio γ_wc / grid worst.  A
closed loop unstable at a vertex or grid point is a result (``status="not_robustly_stable"``), not an exception;
an SDP that Clarabel cannot solve in any of the coordinates tried is ``status="solver_failed"``, its message listing
every coordinate system tried with the solver's status; a failed quadratic certificate also runs a bounded
quadratic-stability test of the vertices, which tells an intrinsic failure (no common Lyapunov matrix: use a
parameter-dependent certificate) from a numerical one.

Robust synthesis (:func:`synthesize`): see its docstring (multi-model minimax over a growing set of design points,
each iterate certified; γ_wc never increases).
"""

from __future__ import annotations

import functools
import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import clarabel
import control as ct
import cvxpy as cp
import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.sparse as sp
import scipy.spatial

from ._search import bisect_threshold
from .errors import InputError, UnsupportedProblemError
from .norms import hinf_abcd, hinf_norm
from .plant import PlantBlocks, plant_blocks, split_plant
from .synthesis import hinfsyn
from .verify import closed_loop, closed_loop_matrices

__all__ = [
    "AffinePlantFamily",
    "GridEvaluation",
    "RobustCertificate",
    "RobustDesign",
    "box_vertices",
    "certify",
    "certify_union",
    "grid_worst_case",
    "lattice_points",
    "synthesize",
]

#: Factor of the eigenvalue re-check tolerance τ = factor · N · eps · ‖·‖ (Weyl bound for the rounding of forming an
#: N×N LMI matrix and of a backward-stable symmetric eigensolver, with a safety factor).
EIG_TOL_FACTOR = 64.0
#: Strictness margin imposed in the SDPs, relative to the γ scale (keeps the solution interior so that the
#: floating-point re-check, which is far stricter than the solver's tolerance, can pass).
SDP_MARGIN = 1e-7
#: Strictness margin on the state block of the SDPs, relative to the largest ‖A_cl‖ in LMI coordinates (must exceed
#: the rounding bound of the similarity, about 1e-11·‖A‖·‖X‖ with COORD_FLOOR below).
STATE_MARGIN = 1e-11
#: Eigenvalue floor (relative) of the Riccati matrix defining the LMI coordinates (bounds their condition number by
#: 1/sqrt(COORD_FLOOR)).
COORD_FLOOR = 1e-6
#: Tolerance of the closed-loop H∞ norms of the grid evaluation and the minimax step (hinf_norm's default).
NORM_TOL = 1e-10
#: Relative accuracy of the bisection on γ with the Lyapunov matrices fixed.
GAMMA_BISECT_RTOL = 1e-9
#: Relative size of the quadratic-in-θ part of the closed loop accepted as zero (rounding of the products).
AFFINE_RTOL = 1e-12
#: Relative tolerance for a grid point to count as inside the polytope (rounding of the hull equations).
HULL_RTOL = 1e-9
#: The search over LMI coordinates stops at the first certificate within this factor of the grid worst case, or of
#: the solver's own optimum when Clarabel reports it accurate; otherwise the best over all coordinates is kept.
ACCEPT_CONSERVATISM = 1.0001
#: A certificate more than this (relative) below the grid worst case contradicts an attained value and is rejected
#: (status ``"unverified"``): every certified γ_wc is >= (1 − this) × its grid worst.
GRID_CONSISTENCY_RTOL = 1e-6
#: Once a certificate is found, at most this many coordinate systems are tried in all.
MAX_ATTEMPTS = 3
#: Clarabel settings of the retry after a numerical failure.
LOOSE_SETTINGS = {"tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6, "tol_feas": 1e-6, "max_iter": 400}
#: Largest condition number of the common Lyapunov matrix of the quadratic-stability test run when the quadratic
#: certificate fails (the reciprocal of the eigenvalue floor COORD_FLOOR of the LMI coordinates; larger bounds make
#: the test itself fail numerically on the EHSS box).
QSTAB_COND = 1e6
#: Margins of that test (relative to the largest ‖A_v‖) within this of 0 are inconclusive (the solver's accuracy).
QSTAB_TOL = 1e-6
#: Level, relative to a vertex's closed-loop norm, of the BRL Riccati solution blended into the solver's Lyapunov
#: matrices, and the weights of the solver's matrices tried (:func:`_polish`).  Measured on the near-optimal loop
#: (backoff 1.01) of the one-point EHSS box at 1 GPa, 1e-13: the solver's matrices alone certify 1.7e-4 above the
#: norm, their blends 6.9e-6 (weight 0.003), by all three methods.
POLISH_LEVEL = 1e-6
POLISH_WEIGHTS = (0.5, 0.2, 0.05, 0.01, 0.003)
#: Certificate methods of :func:`certify`.
METHODS = ("quadratic", "polytopic", "pdlf")
#: Default resolution of the barycentric lattice used as grid (points = C(level + nv - 1, nv - 1)).
DEFAULT_GRID_LEVEL = 8
#: How the quadratic and polytopic SDPs reach Clarabel: ``"direct"`` assembles Clarabel's conic data from the LMI
#: data — the same arrays, bit for bit, as cvxpy's canonicalisation of the cvxpy formulation (checked by
#: tests/hinf_lmi/test_robust.py), so the same solver answer without cvxpy's compilation time; ``"cvxpy"`` builds
#: and compiles the cvxpy problem (the reference formulation; the PDLF SDP always takes this route).
SDP_ASSEMBLY = "direct"

_EPS = np.finfo(float).eps
#: Precision in which the re-checks form their matrix products (80-bit on x86-64; where ``long double`` is double,
#: the bounds simply use double's roundoff).
_EXT = np.longdouble


def _extended_eps() -> float:
    """The machine epsilon of :data:`_EXT` as numpy's matrix product actually rounds (a probe of its arithmetic, so
    that an FPU set to a narrower precision than the type's cannot make the bounds unsound): finfo's value when a
    product of that precision resolves it, else double's."""
    e = np.finfo(_EXT).eps
    probe = np.array([[1.0, e]], dtype=_EXT) @ np.array([[1.0], [1.0]], dtype=_EXT)
    return float(e) if probe[0, 0] - _EXT(1.0) == e else float(_EPS)


_EPS_EXT = _extended_eps()


# ======================================================================================================================
# the family
# ======================================================================================================================
def _matrices(sys: Any, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    if not isinstance(sys, ct.StateSpace):
        raise InputError(f"{name} must be a control.StateSpace, got {type(sys).__name__}")
    if not sys.isctime():
        raise InputError(f"{name} must be continuous-time (dt = {sys.dt}); robust.py treats continuous time only")
    mats = tuple(np.array(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    for M in mats:
        if not np.all(np.isfinite(M)):
            raise InputError(f"{name} has non-finite state-space entries; give finite numbers")
    n = mats[0].shape[0]
    return (mats[0].reshape(n, n), mats[1].reshape(n, sys.ninputs), mats[2].reshape(sys.noutputs, n),
            mats[3].reshape(sys.noutputs, sys.ninputs))


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def box_vertices(lower: Sequence[float], upper: Sequence[float]) -> np.ndarray:
    """The distinct corners of the box ``lower <= θ <= upper`` (a coordinate with ``lower == upper`` is fixed).

    Parameters
    ----------
    lower, upper : sequence of float
        Bounds, same length ``k >= 1``, finite, ``lower[i] <= upper[i]``.

    Returns
    -------
    numpy.ndarray, shape (2**m, k)
        ``m`` = number of coordinates with ``lower < upper``; rows in lexicographic order (lower bound first).

    Raises
    ------
    InputError
        Different lengths, empty, non-finite, or an inverted (empty) box ``lower[i] > upper[i]``.

    Examples
    --------
    >>> box_vertices([0, 1], [1, 1]).tolist()
    [[0.0, 1.0], [1.0, 1.0]]
    """
    try:
        lo = np.asarray(lower, dtype=float).reshape(-1)
        hi = np.asarray(upper, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"box bounds must be sequences of numbers, got {lower!r} and {upper!r}") from None
    if lo.size == 0 or lo.shape != hi.shape:
        raise InputError(f"box bounds need the same nonzero length, got {lo.size} and {hi.size}")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise InputError(f"box bounds must be finite, got lower={lo.tolist()}, upper={hi.tolist()}")
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        i = int(bad[0])
        raise InputError(f"the box is empty: lower[{i}] = {lo[i]!r} > upper[{i}] = {hi[i]!r}; swap the bounds")
    axes = [(lo[i],) if lo[i] == hi[i] else (lo[i], hi[i]) for i in range(lo.size)]
    return np.array(list(itertools.product(*axes)), dtype=float)


def lattice_points(vertices: np.ndarray, level: int) -> np.ndarray:
    """Barycentric lattice of the polytope: every ``Σ (n_v / level) · vertex_v`` with integers ``n_v >= 0``.

    Deterministic; contains the vertices and is dense as ``level`` grows.  Duplicates (repeated points) removed.

    Examples
    --------
    >>> lattice_points(np.array([[0.0], [1.0]]), 4).ravel().tolist()
    [1.0, 0.75, 0.5, 0.25, 0.0]
    """
    v = np.asarray(vertices, dtype=float)
    if int(level) != level or level < 1:
        raise InputError(f"the grid level must be a positive integer, got {level!r}")
    level = int(level)
    nv = v.shape[0]
    pts = []
    for comp in itertools.product(range(level + 1), repeat=nv - 1):
        s = sum(comp)
        if s <= level:
            w = np.array((*comp, level - s), dtype=float) / level
            pts.append(w @ v)
    pts = np.array(pts)
    _, idx = np.unique(np.round(pts / np.maximum(np.abs(pts).max(axis=0), 1e-300), 12), axis=0, return_index=True)
    return pts[np.sort(idx)]


@dataclass(frozen=True)
class AffinePlantFamily:
    """A plant family ``P(θ) = P0 + Σ θ_i P_i`` over the polytope ``conv(vertices)`` in θ.

    Parameters
    ----------
    nominal : control.StateSpace
        ``P0``, the data at ``θ = 0`` (``θ = 0`` need not lie in the polytope).
    coefficients : sequence of control.StateSpace
        ``P_i``, one per parameter, same dimensions as ``P0`` (their ``A, B, C, D`` multiply θ_i).
    vertices : array_like, shape (nv, k)
        The polytope's vertices in θ (``k = len(coefficients)``); a single vertex is a one-point family.
    names : sequence of str, optional
        Parameter names for reports (default ``θ1, θ2, ...``).

    Raises
    ------
    InputError
        Non-StateSpace data, mismatched dimensions, no vertex, a vertex count/shape that does not match the
        parameters, non-finite or repeated vertices (a degenerate description).

    Examples
    --------
    >>> import control as ct
    >>> fam = AffinePlantFamily(ct.ss(-1, 1, 1, 0), [ct.ss(-1, 0, 0, 0)], [[0.0], [1.0]])
    >>> fam.at([0.5]).A.item()
    -1.5
    """

    nominal: ct.StateSpace
    coefficients: tuple
    vertices: np.ndarray
    names: tuple = ()

    def __post_init__(self) -> None:
        base = _matrices(self.nominal, "nominal")
        try:
            coefs = tuple(self.coefficients)
        except TypeError:
            raise InputError("coefficients must be a sequence of control.StateSpace (one per parameter)") from None
        if not coefs:
            raise InputError("coefficients is empty: give one StateSpace per parameter θ_i")
        cmats = []
        for i, c in enumerate(coefs):
            m = _matrices(c, f"coefficients[{i}]")
            for M, M0, lab in zip(m, base, "ABCD"):
                if M.shape != M0.shape:
                    raise InputError(f"coefficients[{i}].{lab} has shape {M.shape}, nominal.{lab} has {M0.shape}; "
                                     "every coefficient must have the nominal plant's dimensions")
            cmats.append(m)
        try:
            v = np.array(self.vertices, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"vertices must be a 2-D array of numbers, got {self.vertices!r}") from None
        k = len(coefs)
        if v.ndim == 1 and k == 1:
            v = v.reshape(-1, 1)
        if v.ndim != 2 or v.shape[0] == 0:
            raise InputError(f"vertices must be a non-empty array of shape (nv, {k}), got shape {v.shape}: "
                             "an empty polytope cannot be certified")
        if v.shape[1] != k:
            raise InputError(f"vertices have {v.shape[1]} coordinates but there are {k} coefficients; "
                             "give one coordinate per parameter")
        if not np.all(np.isfinite(v)):
            raise InputError("vertices must be finite")
        scale = np.maximum(np.abs(v).max(axis=0), 1e-300)
        for i, j in itertools.combinations(range(v.shape[0]), 2):
            if np.all(np.abs(v[i] - v[j]) <= 1e-14 * scale):
                raise InputError(f"the polytope is degenerate: vertex {j} repeats vertex {i} ({v[i].tolist()}); "
                                 "list each vertex once (box_vertices does)")
        names = tuple(self.names) if self.names else tuple(f"θ{i + 1}" for i in range(k))
        if len(names) != k:
            raise InputError(f"names has {len(names)} entries for {k} parameters")
        object.__setattr__(self, "coefficients", coefs)
        object.__setattr__(self, "vertices", _frozen(v))
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "_data", (base, tuple(cmats)))

    # ------------------------------------------------------------------------------------------------------ access
    @property
    def nparams(self) -> int:
        """Number of parameters k."""
        return len(self.coefficients)

    @property
    def nstates(self) -> int:
        """Number of plant states."""
        return self._data[0][0].shape[0]

    def matrices(self, theta: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` of ``P(θ)`` (any θ, inside the polytope or not)."""
        th = self._theta(theta)
        base, coefs = self._data
        return tuple(M0 + sum(t * c[j] for t, c in zip(th, coefs)) for j, M0 in enumerate(base))

    def at(self, theta: Any) -> ct.StateSpace:
        """``P(θ)`` as a ``control.StateSpace`` (inputs/outputs labelled as the nominal)."""
        return ct.ss(*self.matrices(theta), inputs=self.nominal.input_labels, outputs=self.nominal.output_labels)

    def vertices_plants(self) -> list[ct.StateSpace]:
        """The plants at the vertices, in the order of :attr:`vertices`."""
        return [self.at(v) for v in self.vertices]

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)``: the smallest axis-aligned box containing the polytope."""
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def contains(self, points: Any) -> np.ndarray:
        """Boolean mask: which rows of ``points`` (shape (N, k)) lie in the polytope (tolerance :data:`HULL_RTOL`)."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if pts.shape[1] != self.nparams:
            raise InputError(f"points need {self.nparams} coordinates, got shape {pts.shape}")
        lo, hi = self.bounding_box()
        span = np.where(hi > lo, hi - lo, np.maximum(np.abs(hi), 1.0))
        vn = (self.vertices - lo) / span
        pn = (pts - lo) / span
        nv = vn.shape[0]
        k = self.nparams
        if nv > k and np.linalg.matrix_rank(vn[1:] - vn[0]) == k:
            # full-dimensional: the facet inequalities of the hull (Qhull)
            eq = scipy.spatial.ConvexHull(vn).equations
            return np.all(pn @ eq[:, :-1].T + eq[:, -1] <= HULL_RTOL, axis=1)
        # lower-dimensional polytope: membership by the LP  Σ λ_v v = p, λ >= 0, Σ λ = 1
        aeq = np.vstack([vn.T, np.ones((1, nv))])
        out = np.zeros(pts.shape[0], dtype=bool)
        for i, p in enumerate(pn):
            res = scipy.optimize.linprog(np.zeros(nv), A_eq=aeq, b_eq=np.append(p, 1.0), bounds=(0, None),
                                         method="highs")
            out[i] = res.status == 0 and np.max(np.abs(aeq @ res.x - np.append(p, 1.0))) <= HULL_RTOL
        return out

    def _theta(self, theta: Any) -> np.ndarray:
        try:
            th = np.asarray(theta, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError(f"θ must be a vector of {self.nparams} numbers, got {theta!r}") from None
        if th.size != self.nparams or not np.all(np.isfinite(th)):
            raise InputError(f"θ must be {self.nparams} finite numbers ({', '.join(self.names)}), got {theta!r}")
        return th

    # -------------------------------------------------------------------------------------------------- building
    @classmethod
    def fit(cls, plant_of: Callable[[np.ndarray], ct.StateSpace], vertices: Any, *, names: Sequence[str] = (),
            check_points: Any = None, rtol: float = 1e-10) -> AffinePlantFamily:
        """Identify ``P0, P_i`` of a plant known to be affine in θ from evaluations, and check the claim.

        ``plant_of(θ)`` is evaluated at the centre of the bounding box and one step (half the box width, or 1 for
        a fixed coordinate) along each axis; the affine model is then compared with ``plant_of`` at every vertex
        and at ``check_points``.

        Raises
        ------
        InputError
            If ``plant_of`` disagrees with the affine model by more than ``rtol`` (relative to the largest entry of
            each matrix): the plant is not affine in θ, or its realisation changes with θ.
        """
        v = np.atleast_2d(np.asarray(vertices, dtype=float))
        lo, hi = v.min(axis=0), v.max(axis=0)
        c = (lo + hi) / 2.0
        h = np.where(hi > lo, (hi - lo) / 2.0, 1.0)
        m0 = _matrices(plant_of(c), "plant_of(centre)")
        coefs = []
        for i in range(v.shape[1]):
            ti = c.copy()
            ti[i] += h[i]
            mi = _matrices(plant_of(ti), f"plant_of(centre + step {i})")
            coefs.append(tuple((a - b) / h[i] for a, b in zip(mi, m0)))
        nominal = tuple(m0[j] - sum(c[i] * coefs[i][j] for i in range(len(coefs))) for j in range(4))
        ref = plant_of(c)
        fam = cls(ct.ss(*nominal, inputs=ref.input_labels, outputs=ref.output_labels),
                  tuple(ct.ss(*m) for m in coefs), v, names=tuple(names))
        pts = v if check_points is None else np.vstack([v, np.atleast_2d(np.asarray(check_points, dtype=float))])
        for p in pts:
            err = _relative_mismatch(fam.matrices(p), _matrices(plant_of(p), "plant_of(point)"))
            if err > rtol:
                raise InputError(f"the plant is not affine in θ: at θ = {p.tolist()} the affine model differs by "
                                 f"{err:.3g} (relative) > {rtol:g}; use parameters in which the state-space data is "
                                 "affine, and a realisation that does not change with θ")
        return fam


def _relative_mismatch(m1: Sequence[np.ndarray], m2: Sequence[np.ndarray]) -> float:
    worst = 0.0
    for a, b in zip(m1, m2):
        if a.shape != b.shape:
            return math.inf
        if a.size:
            worst = max(worst, float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)))
    return worst


# ======================================================================================================================
# closed loop, normalised coordinates, scaling
# ======================================================================================================================
def _check_controller(K: Any, P0: tuple, nmeas: int, ncon: int) -> tuple:
    if isinstance(K, ct.TransferFunction):
        K = ct.ss(K)
    mats = _matrices(K, "K")
    for name, val in (("nmeas", nmeas), ("ncon", ncon)):
        if isinstance(val, bool) or int(val) != val or val < 1:
            raise InputError(f"{name} must be a positive integer, got {val!r}")
    nin, nout = P0[1].shape[1], P0[2].shape[0]
    if nmeas >= nout or ncon >= nin:
        raise InputError(f"nmeas = {nmeas}, ncon = {ncon} leave no performance channel in a plant with {nin} "
                         f"inputs and {nout} outputs")
    if mats[1].shape[1] != nmeas or mats[2].shape[0] != ncon:
        raise InputError(f"K has {mats[1].shape[1]} inputs and {mats[2].shape[0]} outputs; it must map the "
                         f"{nmeas} measurements to the {ncon} controls")
    return mats


class _Normalized:
    """Closed-loop data in the normalised parameters δ = (θ − c) / r and in power-of-two scaled coordinates."""

    def __init__(self, family: AffinePlantFamily, K: tuple, nmeas: int, ncon: int):
        lo, hi = family.bounding_box()
        self.c = (lo + hi) / 2.0
        self.r = (hi - lo) / 2.0
        self.active = np.flatnonzero(self.r > 0)
        base, coefs = family._data
        n = base[0].shape[0]
        nw, nz = base[1].shape[1] - ncon, base[2].shape[0] - nmeas
        self.dims = (n, K[0].shape[0], nw, nz)
        # D22 must not depend on θ (then the loop's (I - D22 DK)^-1 is constant)
        for i, cm in enumerate(coefs):
            if np.any(cm[3][nz:, nw:] != 0.0):
                raise UnsupportedProblemError(
                    f"D22 depends on parameter {family.names[i]}: the closed loop is then rational in θ; remove the "
                    "dependence (a loop shift with a constant D22) before robust analysis")
        Pc = ct.ss(*family.matrices(self.c))
        # the quadratic-in-θ part of F_l(P(θ), K): products of the θ-parts of [B2; D12] and [C2, D21]
        D22 = base[3][nz:, nw:]
        DK = K[3]
        Ei = np.linalg.inv(np.eye(nmeas) - D22 @ DK) if DK.size else np.eye(nmeas)
        U = [np.vstack([cm[1][:, nw:], cm[3][:nz, nw:]]) * self.r[i] for i, cm in enumerate(coefs)]
        V = [np.hstack([cm[2][nz:, :], cm[3][nz:, :nw]]) * self.r[i] for i, cm in enumerate(coefs)]
        Uc = np.vstack([Pc.B[:, nw:], Pc.D[:nz, nw:]])
        Vc = np.hstack([Pc.C[nz:, :], Pc.D[nz:, :nw]])
        ref = np.linalg.norm(Uc) * np.linalg.norm(DK @ Ei) * np.linalg.norm(Vc)
        ref += sum(np.linalg.norm(u) for u in U) * np.linalg.norm(DK @ Ei) * sum(np.linalg.norm(w) for w in V)
        for i in range(len(U)):
            for j in range(i, len(U)):
                q = U[i] @ DK @ Ei @ V[j] + (U[j] @ DK @ Ei @ V[i] if j != i else 0.0)
                if np.linalg.norm(q) > AFFINE_RTOL * max(ref, 1e-300):
                    raise UnsupportedProblemError(
                        f"the closed loop is not affine in θ: the control channel [B2; D12] and the measurement "
                        f"channel [C2, D21] both depend on {family.names[i]}"
                        f"{'' if i == j else ' / ' + family.names[j]} and K has feedthrough; make one of them "
                        "parameter-independent (e.g. filter the measurement) or use a strictly proper K")
        Kss = _as_ss(K)
        cl0 = _cl_mats(Pc, Kss, nmeas, ncon)
        dl = []
        for i in self.active:
            th = self.c.copy()
            th[i] += self.r[i]
            cli = _cl_mats(ct.ss(*family.matrices(th)), Kss, nmeas, ncon)
            dl.append(tuple(a - b for a, b in zip(cli, cl0)))
        self.cl0 = cl0
        self.dcl = dl
        # common power-of-two diagonal scaling of the closed-loop states
        sc = _common_scaling([cl0] + [tuple(a + b for a, b in zip(cl0, d)) for d in dl])
        self.scale = sc
        self.cl0s = _scale_mats(cl0, sc)
        self.dcls = [_scale_mats(d, sc) for d in dl]

    def theta(self, delta: np.ndarray) -> np.ndarray:
        th = self.c.copy()
        th[self.active] += self.r[self.active] * delta
        return th

    def delta(self, theta: np.ndarray) -> np.ndarray:
        return (np.asarray(theta, dtype=float)[self.active] - self.c[self.active]) / self.r[self.active]

    def scaled_at(self, delta: np.ndarray) -> tuple:
        return tuple(m0 + sum(d * dm[j] for d, dm in zip(delta, self.dcls)) for j, m0 in enumerate(self.cl0s))


def _cl_mats(P: ct.StateSpace, K: ct.StateSpace, nmeas: int, ncon: int) -> tuple:
    cl = closed_loop(P, K, nmeas, ncon)
    n = cl.nstates
    return (np.asarray(cl.A, dtype=float).reshape(n, n), np.asarray(cl.B, dtype=float).reshape(n, cl.ninputs),
            np.asarray(cl.C, dtype=float).reshape(cl.noutputs, n),
            np.asarray(cl.D, dtype=float).reshape(cl.noutputs, cl.ninputs))


def _common_scaling(systems: Sequence[tuple]) -> np.ndarray:
    """Power-of-two state scaling balancing Σ|A| against the aggregated |B| column and |C| row (LAPACK gebal on
    ``[[Σ|A|, Σ|B|1], [1ᵀΣ|C|, 0]]``, the input/output scale then normalised to 1)."""
    n = systems[0][0].shape[0]
    if n == 0:
        return np.ones(0)
    M = np.zeros((n + 1, n + 1))
    for A, B, C, _ in systems:
        M[:n, :n] += np.abs(A)
        M[:n, n] += np.abs(B).sum(axis=1)
        M[n, :n] += np.abs(C).sum(axis=0)
    _, (sc, _) = scipy.linalg.matrix_balance(M, permute=False, separate=True)
    return sc[:n] / sc[n]


def _scale_mats(m: tuple, sc: np.ndarray) -> tuple:
    A, B, C, D = m
    return (A / sc[:, None] * sc[None, :], B / sc[:, None], C * sc[None, :], D)


# ======================================================================================================================
# LMI matrices and the floating-point re-check
# ======================================================================================================================
def _brl(A, B, C, D, X, g) -> np.ndarray:
    """The BRL matrix at (X, γ = g); its products X A and X B are formed in extended precision (:data:`_EXT`) and
    rounded once to double, which :func:`_brl_bound` bounds."""
    Xe = X.astype(_EXT)
    XAe = Xe @ A.astype(_EXT)
    XB = (Xe @ B.astype(_EXT)).astype(float)
    n, nw, nz = A.shape[0], B.shape[1], C.shape[0]
    L = np.empty((n + nw + nz, n + nw + nz))
    L[:n, :n] = (XAe + XAe.T).astype(float)
    L[:n, n:n + nw] = XB
    L[:n, n + nw:] = C.T
    L[n:n + nw, :n] = XB.T
    L[n:n + nw, n:n + nw] = -g * np.eye(nw)
    L[n:n + nw, n + nw:] = D.T
    L[n + nw:, :n] = C
    L[n + nw:, n:n + nw] = D
    L[n + nw:, n + nw:] = -g * np.eye(nz)
    return L


class _GammaLMI:
    """An LMI matrix of the re-checks as a function of γ, whose only γ-dependent entries are its −γI blocks.

    ``L1`` is the matrix formed at any γ (a sum of ``terms`` BRL matrices :func:`_brl`, plus ``add``), ``E`` the
    rounding bound, plus ``ε|L|`` when ``relative``.  :meth:`margin` rebuilds L(γ) and E(γ) from the γ-independent
    entries formed once, repeating for the γ blocks the floating-point operations of the full formation (so the
    result is that of forming everything at γ) and returns :func:`_negdef_margin`."""

    def __init__(self, L1: np.ndarray, E: np.ndarray, n: int, nw: int, terms: int = 1,
                 add: np.ndarray | None = None, relative: bool = False):
        N = L1.shape[0]
        self.L0 = L1
        self.E = E
        self.E0 = E + _EPS * np.abs(L1) if relative else E
        self.relative = relative
        self.terms = terms
        self.blocks = [(slice(n, n + nw), np.eye(nw)), (slice(n + nw, N), np.eye(N - n - nw))]
        self.add = None if add is None else [add[s, s] for s, _ in self.blocks]

    def margin(self, g: float) -> float:
        L = self.L0.copy()
        E = self.E0.copy() if self.relative else self.E0
        for b, (s, eye) in enumerate(self.blocks):
            blk = -g * eye
            for _ in range(self.terms - 1):
                blk = blk + -g * eye
            if self.add is not None:
                blk = blk + self.add[b]
            L[s, s] = blk
            if self.relative:
                E[s, s] = self.E[s, s] + _EPS * np.abs(blk)
        return _negdef_margin(L, E)


def _passes(lmis: list, order: list, g: float, first_nan_fails: bool = False) -> bool:
    """Whether every LMI of ``lmis`` passes at γ = g (margin < 0), stopping at the first that fails and moving it to
    the front of ``order`` (the evaluation order of the next call; the answer does not depend on it).  A NaN margin
    is ignored like the ``max`` of the full margin ignores it, except at ``lmis[0]`` when ``first_nan_fails`` (the
    ``max`` of a sequence keeps a NaN first element)."""
    for pos, i in enumerate(order):
        v = lmis[i].margin(g)
        if v >= 0 or (first_nan_fails and i == 0 and v != v):
            order.insert(0, order.pop(pos))
            return False
    return True


def _brl_tol(A, B, C, D, X, g) -> float:
    """Rounding bound τ for the eigenvalues of the floating-point BRL matrix (see the module docstring)."""
    N = A.shape[0] + B.shape[1] + C.shape[0]
    nrm = (2.0 * np.linalg.norm(X, 2) * (np.linalg.norm(A, 2) + np.linalg.norm(B, 2)) + np.linalg.norm(C, 2)
           + np.linalg.norm(D, 2) + g)
    return EIG_TOL_FACTOR * N * _EPS * nrm


def _sym_max_eig(M: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(0.5 * (M + M.T))[-1])


def _sym_min_eig(M: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(0.5 * (M + M.T))[0])


def _pos_tol(M: np.ndarray) -> float:
    return EIG_TOL_FACTOR * M.shape[0] * _EPS * float(np.linalg.norm(M, 2)) if M.size else 0.0


def _brl_bound(m: tuple, X: np.ndarray, Em: tuple | None = None, EX: np.ndarray | None = None, *,
               extended: bool = True) -> np.ndarray:
    """Elementwise bound on |L(exact) − fl(L)| for the BRL matrix :func:`_brl` formed in floating point.

    ``Em`` bounds the error of the data ``(A, B, C, D)`` (elementwise), ``EX`` that of X; the products carry the
    standard bound ``γ_n |X||A|`` (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., §3.5) with
    the unit roundoff of the precision they were formed in — extended (:func:`_brl`) or, with
    ``extended=False``, double — plus one rounding to double of each entry.
    """
    A, B, C = m[0], m[1], m[2]
    n, nw, nz = A.shape[0], B.shape[1], C.shape[0]
    cn = 1.01 * (n + 2) * (_EPS_EXT if extended else _EPS)
    aX, aA, aB = np.abs(X), np.abs(A), np.abs(B)
    XA = X @ A
    E11 = cn * (aX @ aA + aA.T @ aX) + _EPS * np.abs(XA + XA.T)
    E12 = cn * (aX @ aB) + (_EPS * np.abs(X @ B) if extended else 0.0)
    E13 = np.zeros((n, nz))
    E23 = np.zeros((nw, nz))
    if EX is not None:
        E11 = E11 + EX @ aA + aA.T @ EX
        E12 = E12 + EX @ aB
    if Em is not None:
        EA, EB, EC, ED = Em
        aXe = aX + (EX if EX is not None else 0.0)
        E11 = E11 + aXe @ EA + EA.T @ aXe
        E12 = E12 + aXe @ EB
        E13 = EC.T
        E23 = ED.T
    return np.block([[E11, E12, E13], [E12.T, np.zeros((nw, nw)), E23], [E13.T, E23.T, np.zeros((nz, nz))]])


def _equilibrator(M: np.ndarray) -> np.ndarray:
    """Power-of-two diagonal p with p_i ≈ |M_ii|^(-1/2) (an exact congruence that equilibrates M)."""
    dg = np.abs(np.diag(M))
    dg = np.where(dg > 0, dg, 1.0)
    return 2.0 ** np.round(-0.5 * np.log2(dg))


def _negdef_margin(L: np.ndarray, E: np.ndarray) -> float:
    """A number that is < 0 only if every symmetric matrix within the elementwise bound E of L is negative definite.

    The test runs on the exactly equilibrated ``P L P`` (P a power-of-two diagonal): Weyl's inequality with
    ``‖P E P‖₂`` and the backward error ``EIG_TOL_FACTOR·N·eps·‖P L P‖₂`` of the symmetric eigensolver."""
    p = _equilibrator(L)
    M = L * p[:, None] * p[None, :]
    M = 0.5 * (M + M.T)
    Eb = E * p[:, None] * p[None, :]
    return float(np.linalg.eigvalsh(M)[-1]) + 1.01 * _svd_norm2(Eb) + EIG_TOL_FACTOR * M.shape[0] * _EPS * _svd_norm2(M)


def _posdef_margin(S: np.ndarray, E: np.ndarray | None = None) -> float:
    """A number that is > 0 only if every symmetric matrix within the elementwise bound E of S is positive definite."""
    p = _equilibrator(S)
    M = S * p[:, None] * p[None, :]
    M = 0.5 * (M + M.T)
    bound = EIG_TOL_FACTOR * M.shape[0] * _EPS * _norm2(M)
    if E is not None:
        bound += 1.01 * _norm2(E * p[:, None] * p[None, :])
    return float(np.linalg.eigvalsh(M)[0]) - bound


def _bisect_gamma(passes: Callable[[float], bool], g_hint: float) -> float:
    """Smallest γ (to :data:`GAMMA_BISECT_RTOL`, rounded up) with ``passes(γ)``; ``inf`` if none up to 1e3·hint."""
    hi = max(g_hint, 1e-12) * (1.0 + 1e-6)
    k = 0
    while not passes(hi):
        hi *= 2.0 if k > 3 else 1.0 + 10.0 ** (k - 5)
        k += 1
        if hi > 1e3 * max(g_hint, 1e-12):
            return math.inf
    hi = bisect_threshold(passes, 0.0, hi, GAMMA_BISECT_RTOL)[0]
    return float(np.nextafter(hi, math.inf))


# ======================================================================================================================
# results
# ======================================================================================================================
@dataclass(frozen=True)
class RobustCertificate:
    """Result of :func:`certify`.

    Attributes
    ----------
    certified : bool
        True iff the LMIs passed the floating-point re-check: every plant of :attr:`certified_set` gives a stable
        closed loop with H∞ norm ``< gamma_wc``.
    status : str
        ``"ok"`` (certified, consistent with the grid), ``"not_robustly_stable"`` (the closed loop is unstable at a
        vertex or grid point: see :attr:`unstable_points`), ``"infeasible"`` (every evaluated point is stable but
        the LMIs found no certificate), ``"unverified"`` (the solver's answer failed the re-check) or
        ``"solver_failed"``.
    method : str
        ``"quadratic"`` or ``"pdlf"``.
    gamma_wc : float
        The certified bound (``inf`` unless certified).
    certified_set : str
        What was certified: ``"polytope"`` (quadratic) or ``"bounding box [lo, hi]"`` (pdlf).
    grid_worst : float
        ``max`` over the grid (vertices included) of the closed-loop H∞ norm: a lower bound on the true worst case
        (``inf`` if some grid point is unstable).
    grid_worst_theta : numpy.ndarray
        The θ where it is attained.
    conservatism : float
        ``gamma_wc / grid_worst`` (≥ 1 for a sound certificate; ``nan`` when not certified).
    n_grid : int
        Number of grid points evaluated.
    unstable_points : numpy.ndarray
        θ of the vertices/grid points where the closed loop is unstable (shape (m, k)).
    lyapunov : tuple of numpy.ndarray
        ``(X0,)`` or ``(X0, X1, ..., Xk)`` (PDLF, in the normalised coordinates δ of the bounding box), in the
        scaled closed-loop coordinates ``x_s = diag(1/scale) x``.
    scale : numpy.ndarray
        The power-of-two state scaling.
    margins : dict
        Re-check margins: the largest ``λ_max + τ`` over the negative-definite LMIs (< 0) and the smallest
        ``λ_min − τ`` over the positive ones (> 0); ``attempts`` (every coordinate system tried, its solver status
        and bound); for a failed quadratic certificate ``quadratic_stability_margin``, the largest t with
        ``A_vᵀX + X A_v ≼ −t I`` at every vertex for some ``I ≼ X ≼ QSTAB_COND·I`` (A_v normalised to unit norm;
        explained in :attr:`message`).
    timings : dict
        Seconds: ``setup``, ``solve``, ``check``, ``grid``, ``total``.
    message : str
        A sentence on the outcome.
    """

    certified: bool
    status: str
    method: str
    gamma_wc: float
    certified_set: str
    grid_worst: float
    grid_worst_theta: np.ndarray
    conservatism: float
    n_grid: int
    unstable_points: np.ndarray
    lyapunov: tuple
    scale: np.ndarray
    coordinates: dict = field(default_factory=dict)
    margins: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    message: str = ""

    @property
    def ok(self) -> bool:
        """True when certified."""
        return self.status == "ok"


@dataclass(frozen=True)
class GridEvaluation:
    """Closed-loop H∞ norms over a set of θ points (:func:`grid_worst_case`)."""

    points: np.ndarray
    norms: np.ndarray
    worst: float
    worst_theta: np.ndarray
    unstable: np.ndarray


def grid_worst_case(K: Any, family: AffinePlantFamily, nmeas: int, ncon: int, points: Any = None) -> GridEvaluation:
    """H∞ norm of ``F_l(P(θ), K)`` (by :func:`hinf_lmi.hinf_norm`, ``inf`` if unstable) at each θ in ``points``.

    ``points`` default: the polytope's barycentric lattice of level :data:`DEFAULT_GRID_LEVEL` (vertices
    included).  The worst value is a lower bound on the true worst case over the polytope.
    """
    if not isinstance(family, AffinePlantFamily):
        raise InputError(f"family must be an AffinePlantFamily, got {type(family).__name__}")
    Km = _check_controller(K, family._data[0], nmeas, ncon)
    return _evaluate(_as_ss(Km), family, nmeas, ncon, _grid_points(family, points))


def _as_ss(Km: tuple) -> ct.StateSpace:
    return ct.ss(*Km) if Km[0].size else ct.ss(np.zeros((0, 0)), np.zeros((0, Km[3].shape[1])),
                                               np.zeros((Km[3].shape[0], 0)), Km[3])


def _closed_loop_norm(b: PlantBlocks, Km: tuple, plant: Callable[[], ct.StateSpace], nmeas: int, ncon: int,
                      tol: float = NORM_TOL) -> float:
    """``hinf_norm(closed_loop(P, K))[0]`` from the plant's blocks ``b`` and the controller's matrices ``Km``,
    without the ``StateSpace`` objects (the same matrices, the same norm routine); ``plant()`` builds P only to
    raise the norm routine's error when the closed loop has non-finite entries."""
    m = closed_loop_matrices(b, Km)
    if not all(np.all(np.isfinite(M)) for M in m):
        return hinf_norm(closed_loop(plant(), _as_ss(Km), nmeas, ncon))[0]   # its error message
    return hinf_abcd(*(np.array(M, dtype=float) for M in m), tol, accuracy=False).norm


def _evaluate(Kss: ct.StateSpace, family: AffinePlantFamily, nmeas: int, ncon: int, pts: np.ndarray
              ) -> GridEvaluation:
    norms = np.empty(pts.shape[0])
    Km = tuple(np.asarray(M, dtype=float) for M in (Kss.A, Kss.B, Kss.C, Kss.D))
    for i, th in enumerate(pts):
        b = plant_blocks(*family.matrices(th), nmeas, ncon)
        norms[i] = _closed_loop_norm(b, Km, functools.partial(family.at, th), nmeas, ncon)
    j = int(np.argmax(norms))
    return GridEvaluation(points=_frozen(pts), norms=_frozen(norms), worst=float(norms[j]),
                          worst_theta=_frozen(pts[j]), unstable=_frozen(pts[~np.isfinite(norms)]))


def _grid_points(family: AffinePlantFamily, points: Any) -> np.ndarray:
    if points is None:
        return lattice_points(family.vertices, DEFAULT_GRID_LEVEL)
    if isinstance(points, (int, np.integer)) and not isinstance(points, bool):
        return lattice_points(family.vertices, int(points))
    pts = np.asarray(points, dtype=float)
    if pts.size == 0:
        return family.vertices.copy()
    pts = np.atleast_2d(pts)
    if pts.ndim != 2 or pts.shape[1] != family.nparams or not np.all(np.isfinite(pts)):
        raise InputError(f"grid must be a level (int) or finite points of shape (N, {family.nparams}), got shape "
                         f"{pts.shape}")
    # points outside the polytope say nothing about it: keep those inside (a global grid serves every piece)
    return np.vstack([family.vertices, pts[family.contains(pts)]])


# ======================================================================================================================
# analysis
# ======================================================================================================================
def _solve(prob: cp.Problem) -> str:
    """Solve with Clarabel; after a numerical failure retry with the looser :data:`LOOSE_SETTINGS` (every answer is
    re-checked outside the solver, so a less accurate one is still useful).  A failure of both is reported as the
    status ``"solver_error"``, never raised."""
    for opts in ({}, LOOSE_SETTINGS):
        try:
            prob.solve(solver=cp.CLARABEL, **opts)
        except cp.error.SolverError:
            continue
        return str(prob.status)
    return "solver_error"


#: Clarabel's status → cvxpy's (``cvxpy.reductions.solvers.conic_solvers.clarabel_conif``), for the direct route.
_CLARABEL_STATUS = {"Solved": "optimal", "PrimalInfeasible": "infeasible", "DualInfeasible": "unbounded",
                    "AlmostSolved": "optimal_inaccurate", "AlmostPrimalInfeasible": "infeasible_inaccurate",
                    "AlmostDualInfeasible": "unbounded_inaccurate", "MaxIterations": "user_limit",
                    "MaxTime": "user_limit"}
_SQRT2 = np.sqrt(2.0)


@functools.cache
def _svec_index(s: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Row i, column j and scale (1 on the diagonal, √2 off it) of the entries of Clarabel's PSD triangle cone of
    size s: the upper triangle, column by column."""
    j, i = np.tril_indices(s)
    for a in (i, j):
        a.setflags(write=False)
    return i, j, _frozen(np.where(i == j, 1.0, _SQRT2))


def _brl_coefficients(A: np.ndarray, B: np.ndarray, N: int) -> np.ndarray:
    """Coefficients of the entries ``X_kl`` (k <= l, row by row: cvxpy's order of a symmetric variable) in the
    BRL matrix ``[[XA + AᵀX, XB, 0], [BᵀX, 0, 0], [0, 0, 0]]`` of size N: shape (n(n+1)/2, N, N)."""
    n, nw = B.shape
    k, l = np.triu_indices(n)
    t = np.arange(k.size)
    EA = np.zeros((k.size, n, n))
    EA[t, k, :] = A[l, :]
    EA[t, l, :] = A[k, :]
    EB = np.zeros((k.size, n, nw))
    EB[t, k, :] = B[l, :]
    EB[t, l, :] = B[k, :]
    M = np.zeros((k.size, N, N))
    M[:, :n, :n] = EA + EA.transpose(0, 2, 1)
    M[:, :n, n:n + nw] = EB
    M[:, n:n + nw, :n] = EB.transpose(0, 2, 1)
    return M


def _brl_sdp_data(verts: list, margin_x: float, polytopic: bool) -> tuple:
    """Clarabel's data ``(A, b, q, cone sizes)`` of :func:`_polytopic_sdp` (``polytopic``) or :func:`_quadratic_sdp`
    (one X): the columns are γ, then the upper triangles (row by row) of the X's, the rows the PSD cones in the order
    of the constraints, in Clarabel's convention ``b − A x ∈ K`` with the √2-scaled upper triangle."""
    n = verts[0][0].shape[0]
    nw, nz = verts[0][1].shape[1], verts[0][2].shape[0]
    N = n + nw + nz
    nv = len(verts)
    m = n * (n + 1) // 2
    nX = nv if polytopic else 1
    si, sj, ssc = _svec_index(n)
    li, lj, lsc = _svec_index(N)
    lmis = [(i, None) for i in range(nv)]
    if polytopic:
        lmis = [c for i in range(nv) for c in [(i, None)] + [(i, j) for j in range(i + 1, nv)]]
    rows = nX * si.size + len(lmis) * li.size
    Ad = np.zeros((rows, 1 + nX * m))
    b = np.zeros(rows)
    # X_v >= SDP_MARGIN I
    pos = {(int(a), int(c)): r for r, (a, c) in enumerate(zip(si, sj))}
    tri = [pos[(int(a), int(c))] for a, c in zip(*np.triu_indices(n))]
    state_b = ssc * (-SDP_MARGIN * np.eye(n))[si, sj]
    for v in range(nX):
        r0 = v * si.size
        Ad[r0 + np.array(tri), 1 + v * m + np.arange(m)] = -ssc[tri]
        b[r0:r0 + si.size] = state_b
    marg = np.diag(np.r_[np.full(n, margin_x), np.full(nw + nz, SDP_MARGIN)])
    G = np.zeros((N, N))
    G[n:, n:] = -np.eye(nw + nz)

    def const(C, D):
        M = np.zeros((N, N))
        M[n + nw:, :n] = C
        M[:n, n + nw:] = C.T
        M[n + nw:, n:n + nw] = D
        M[n:n + nw, n + nw:] = D.T
        return M

    coef = {}
    r0 = nX * si.size
    for i, j in lmis:
        rs = slice(r0, r0 + li.size)
        A, B, C, D = verts[i]
        xi = i if polytopic else 0
        if j is None:
            blocks = [(xi, (i, xi))]
            Ad[rs, 0] = lsc * G[li, lj]
            b[rs] = lsc * (-marg - const(C, D))[li, lj]
        else:
            blocks = [(j, (i, j)), (i, (j, i))]
            Ad[rs, 0] = lsc * (2 * G)[li, lj]
            b[rs] = lsc * (-2.0 * marg - (const(C, D) + const(*verts[j][2:])))[li, lj]
        for x, (d, _) in blocks:
            if d not in coef:
                coef[d] = _brl_coefficients(verts[d][0], verts[d][1], N)[:, li, lj].T
            Ad[rs, 1 + x * m:1 + (x + 1) * m] = lsc[:, None] * coef[d]
        r0 += li.size
    b[b == 0.0] = 0.0   # cvxpy's zeros are +0
    q = np.zeros(1 + nX * m)
    q[0] = 1.0
    return sp.csc_array(Ad), b, q, [n] * nX + [N] * len(lmis)


def _clarabel_solve(data: tuple) -> tuple[str, np.ndarray | None]:
    """Solve Clarabel's data as cvxpy does (default settings, not verbose; after a numerical failure the same solver
    updated with :data:`LOOSE_SETTINGS`, as cvxpy's warm start of a re-solved problem): the status in cvxpy's words
    (``"solver_error"`` after two failures) and x when the status is optimal (accurate or not)."""
    A, b, q, sizes = data
    nx = q.size
    P = sp.triu(sp.csc_array((nx, nx))).tocsc()
    cones = [clarabel.PSDTriangleConeT(k) for k in sizes]
    solver = None
    for opts in ({}, LOOSE_SETTINGS):
        if solver is not None and solver.is_data_update_allowed():
            settings = solver.get_settings()
            settings.verbose = False
            for key, val in opts.items():
                setattr(settings, key, val)
            try:
                solver.update(P=P, q=q, A=A, b=b, settings=settings)
            except Exception:
                solver = None
        else:
            solver = None
        if solver is None:
            settings = clarabel.DefaultSettings()
            settings.verbose = False
            for key, val in opts.items():
                setattr(settings, key, val)
            solver = clarabel.DefaultSolver(P, q, A, b, cones, settings)
        sol = solver.solve()
        status = _CLARABEL_STATUS.get(str(sol.status), "solver_error")
        if status == "solver_error":
            continue
        return status, np.asarray(sol.x, dtype=float) if status in ("optimal", "optimal_inaccurate") else None
    return "solver_error", None


def _sym_from_triu(x: np.ndarray, n: int) -> np.ndarray:
    """The symmetric matrix of its upper triangle given row by row (as cvxpy recovers a symmetric variable)."""
    value = np.zeros((n, n))
    value[np.triu_indices(n)] = x
    out = value + value.T
    d = np.arange(n)
    out[d, d] -= value[d, d]
    return out


def _norm2(M: np.ndarray) -> float:
    return float(np.linalg.norm(M, 2)) if M.size else 0.0


def _svd_norm2(M: np.ndarray) -> float:
    """:func:`_norm2` of a non-empty matrix without ``numpy.linalg.norm``'s wrapping (the same singular values)."""
    return float(np.linalg.svd(M, compute_uv=False)[0])


class _Coordinates:
    """Well-conditioned LMI coordinates ``x̃ = D Vᵀ x`` (V from an eigendecomposition, nearly orthogonal; D a
    power-of-two diagonal, exact), with a rigorous bound on the rounding of the similarity.

    The exact transformed data are ``Z⁻¹ A Z, Z⁻¹ B, C Z`` with ``Z = V D⁻¹``; the computed ones are
    ``D fl(Vᵀ A V) D⁻¹, D fl(Vᵀ B), fl(C V) D⁻¹``.  With ``g = ‖I − VᵀV‖`` (plus its rounding),
    ``‖V⁻¹ − Vᵀ‖ ≤ ‖V‖ g / (1 − g)``; the D scalings are exact and amplify the errors at most by ``cond(D)``
    (:meth:`apply`).  ``V = None`` is the identity (exact).
    """

    def __init__(self, V: np.ndarray | None, d: np.ndarray | None = None):
        self.V = V
        if V is None:
            return
        n = V.shape[0]
        self.d = d
        self.nV = _norm2(V)
        g = _norm2(np.eye(n) - V.T @ V) + 2.0 * n * _EPS * self.nV ** 2
        if g >= 0.5:
            self.V = None
            return
        self.F = self.nV * g / (1.0 - g)
        self.cond = float(d.max() / d.min())

    def to_scaled(self, X: np.ndarray, extra: int = 0) -> np.ndarray:
        """Map a matrix of the LMI coordinates back by the congruence with ``blkdiag(S, I_extra)``, ``S = D Vᵀ``
        (the result is simply a floating-point matrix; the re-check treats it as exact)."""
        if self.V is None:
            return 0.5 * (X + X.T)
        n = self.V.shape[0]
        S = self.d[:, None] * self.V.T
        T = scipy.linalg.block_diag(S, np.eye(extra)) if extra else S
        Y = T.T @ X @ T
        del n
        return 0.5 * (Y + Y.T)

    def apply(self, m: tuple) -> tuple[tuple, tuple[float, float, float]]:
        """Transformed ``(A, B, C, D)`` and bounds ``(dA, dB, dC)`` on their deviation from the exact similarity."""
        A, B, C, D = m
        if self.V is None:
            return m, (0.0, 0.0, 0.0)
        V, d = self.V, self.d
        n = A.shape[0]
        rnd = 2.0 * n * _EPS
        nA, nB, nC = _norm2(A), _norm2(B), _norm2(C)
        At = (V.T @ A @ V) * d[:, None] / d[None, :]
        Bt = (V.T @ B) * d[:, None]
        Ct = (C @ V) / d[None, :]
        dA = self.cond * (self.F * nA * self.nV + 2.0 * rnd * self.nV ** 2 * nA)
        dB = float(d.max()) * (self.F * nB + rnd * self.nV * nB)
        dC = rnd * nC * self.nV / float(d.min())
        return (At, Bt, Ct, D), (dA, dB, dC)


def _brl_riccati(m: tuple, g: float) -> np.ndarray | None:
    """The stabilising solution X of the BRL Riccati equation of ``m`` at level g (the X of the BRL at γ = g), or
    None when it does not exist (g below the norm) or the solver fails."""
    A, B, C, D = m
    nw = B.shape[1]
    Q = C.T @ C
    try:
        Rm = -(g * g * np.eye(nw) - D.T @ D)
        Y = scipy.linalg.solve_continuous_are(A, B, Q, Rm, s=C.T @ D)
    except (np.linalg.LinAlgError, ValueError):
        return None
    X = 0.5 * (Y + Y.T) / g
    return X if np.all(np.isfinite(X)) else None


def _riccati_coordinates(m: tuple, g: float) -> _Coordinates | None:
    """Coordinates in which X_c, the stabilising solution of the BRL Riccati equation of the closed loop ``m`` at
    level ``g``, becomes O(1) (eigenvalues floored at :data:`COORD_FLOOR` × max, rounded to powers of two)."""
    Xc = _brl_riccati(m, g)
    if Xc is None:
        return None
    w, V = np.linalg.eigh(Xc)
    if not np.all(np.isfinite(w)) or w[-1] <= 0:
        return None
    w = np.maximum(w, COORD_FLOOR * w[-1])
    d = 2.0 ** np.round(np.log2(np.sqrt(w)))
    return _Coordinates(V, d)


def _perturbation(pert: tuple[float, float, float], X: np.ndarray) -> float:
    """Bound on ‖L(exact data) − L(computed data)‖ for the BRL matrix at X."""
    dA, dB, dC = pert
    nX = _norm2(X)
    return 2.0 * nX * dA + nX * dB + dC


def _quadratic_sdp(verts: list, margin_x: float) -> tuple[np.ndarray | None, float, str]:
    n = verts[0][0].shape[0]
    if SDP_ASSEMBLY == "direct":
        status, x = _clarabel_solve(_brl_sdp_data(verts, margin_x, polytopic=False))
        if x is None:
            return None, math.inf, status
        X = _sym_from_triu(x[1:], n)
        return 0.5 * (X + X.T), float(x[0]), status
    X = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    cons = [X >> SDP_MARGIN * np.eye(n)]
    for A, B, C, D in verts:
        nw, nz = B.shape[1], C.shape[0]
        XA = X @ A
        L = cp.bmat([[XA + XA.T, X @ B, C.T], [B.T @ X, -g * np.eye(nw), D.T], [C, D, -g * np.eye(nz)]])
        marg = np.diag(np.r_[np.full(n, margin_x), np.full(nw + nz, SDP_MARGIN)])
        cons.append(0.5 * (L + L.T) << -marg)
    prob = cp.Problem(cp.Minimize(g), cons)
    status = _solve(prob)
    if X.value is None or status not in ("optimal", "optimal_inaccurate"):
        return None, math.inf, status
    return 0.5 * (X.value + X.value.T), float(g.value), status


def _check_quadratic(verts: list, X: np.ndarray, g_hint: float) -> tuple[float, dict]:
    """Re-check in the scaled coordinates (exact data): smallest γ passing every vertex BRL, and the margins."""
    px = _posdef_margin(X)
    if px <= 0:
        return math.inf, {"min_pos": px}
    n, nw = X.shape[0], verts[0][1].shape[1]
    lmis = [_GammaLMI(_brl(*v, X, 1.0), _brl_bound(v, X), n, nw) for v in verts]

    def margin(gm: float) -> float:
        return max(lmi.margin(gm) for lmi in lmis)

    order = list(range(len(lmis)))
    gwc = _bisect_gamma(lambda gm: _passes(lmis, order, gm, first_nan_fails=True), g_hint)
    return gwc, {"max_neg": margin(gwc) if np.isfinite(gwc) else math.nan, "min_pos": px}


def _quadratic_stability_margin(verts: list) -> tuple[float, str]:
    """Largest t with ``A_vᵀX + X A_v ≼ −t I`` at every vertex for some ``I ≼ X ≼ QSTAB_COND·I`` (A_v divided by the
    largest ‖A_v‖), the diagnostic of a failed quadratic certificate: t > 0 means the vertices are quadratically
    stable, t < 0 that no common Lyapunov matrix of that condition number exists (Boyd, El Ghaoui, Feron &
    Balakrishnan 1994, §5.1: quadratic stability of a polytopic system).  Bounded, with a strictly feasible point
    (X = I, t small enough), so the solver answers where the bounded-real LMIs of a (nearly) infeasible quadratic
    certificate fail numerically.  A solver answer, not a proof: it only explains the failure."""
    n = verts[0][0].shape[0]
    sc = max(_norm2(v[0]) for v in verts) or 1.0
    X = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    cons = [X >> np.eye(n), X << QSTAB_COND * np.eye(n), t <= 1.0]
    for v in verts:
        A = v[0] / sc
        M = X @ A
        cons.append(M + M.T << -t * np.eye(n))
    prob = cp.Problem(cp.Maximize(t), cons)
    status = _solve(prob)
    if t.value is None or status not in ("optimal", "optimal_inaccurate"):
        return math.nan, status
    return float(t.value), status


def _pdlf_blocks(dm: tuple, Xi: Any, cvx: bool):
    """The δ_i² coefficient Q_i of the BRL with X(δ) (see the module docstring)."""
    Ai, Bi = dm[0], dm[1]
    n, nw, nz = Ai.shape[0], Bi.shape[1], dm[2].shape[0]
    XA = Xi @ Ai
    XB = Xi @ Bi
    if cvx:
        return cp.bmat([[XA + XA.T, XB, np.zeros((n, nz))], [XB.T, np.zeros((nw, nw)), np.zeros((nw, nz))],
                        [np.zeros((nz, n)), np.zeros((nz, nw)), np.zeros((nz, nz))]])
    Q = np.zeros((n + nw + nz, n + nw + nz))
    Q[:n, :n] = XA + XA.T
    Q[:n, n:n + nw] = XB
    Q[n:n + nw, :n] = XB.T
    return Q


def _pdlf_sdp(coef: list, corners: np.ndarray, margin_x: float):
    """coef = [M0, M1, ..., Mk] (affine closed-loop data in δ, LMI coordinates)."""
    M0 = coef[0]
    n = M0[0].shape[0]
    nw, nz = M0[1].shape[1], M0[2].shape[0]
    nl = n + nw + nz
    k = len(coef) - 1
    Xs = [cp.Variable((n, n), symmetric=True) for _ in range(k + 1)]
    Ms = [cp.Variable((nl, nl), symmetric=True) for _ in range(k)]
    g = cp.Variable()
    cons = []
    for i in range(k):
        Q = _pdlf_blocks(coef[i + 1], Xs[i + 1], True)
        cons += [Ms[i] >> SDP_MARGIN * np.eye(nl), 0.5 * (Q + Q.T) + Ms[i] >> SDP_MARGIN * np.eye(nl)]
    marg = np.diag(np.r_[np.full(n, margin_x), np.full(nw + nz, SDP_MARGIN)])
    for d in corners:
        A, B, C, D = (coef[0][j] + sum(di * cm[j] for di, cm in zip(d, coef[1:])) for j in range(4))
        X = Xs[0] + sum(di * Xi for di, Xi in zip(d, Xs[1:]))
        XA = X @ A
        L = cp.bmat([[XA + XA.T, X @ B, C.T], [B.T @ X, -g * np.eye(nw), D.T], [C, D, -g * np.eye(nz)]])
        L = L + sum(di * di * Mi for di, Mi in zip(d, Ms))
        cons += [X >> SDP_MARGIN * np.eye(n), 0.5 * (L + L.T) << -marg]
    prob = cp.Problem(cp.Minimize(g), cons)
    status = _solve(prob)
    if g.value is None or status not in ("optimal", "optimal_inaccurate"):
        return None, None, math.inf, status
    Xv = [0.5 * (x.value + x.value.T) for x in Xs]
    Mv = [0.5 * (m.value + m.value.T) for m in Ms]
    return Xv, Mv, float(g.value), status


def _check_pdlf(coef: list, corners: np.ndarray, Xv: list, Mv: list, g_hint: float) -> tuple[float, dict]:
    """Re-check the PDLF certificate in the scaled coordinates (the M_i replaced by verified PSD matrices)."""
    k = len(coef) - 1
    M_used = []
    min_pos = math.inf
    for i in range(k):
        Q = _pdlf_blocks(coef[i + 1], Xv[i + 1], False)
        EQ = _brl_bound(coef[i + 1], Xv[i + 1], extended=False)
        nx = coef[0][0].shape[0]
        EQ[nx:, :] = 0.0
        EQ[:, nx + coef[0][1].shape[1]:] = 0.0   # Q_i has only the XA and XB blocks
        w, V = np.linalg.eigh(Mv[i])
        Mp = (V * np.clip(w, 0.0, None)) @ V.T
        Mp = 0.5 * (Mp + Mp.T)
        Mi = Mp
        for _ in range(30):
            pm = min(_posdef_margin(Mi), _posdef_margin(Q + Mi, EQ + _EPS * np.abs(Q + Mi)))
            if pm > 0:
                break
            Mi = Mi + (abs(pm) * 2.0 + EIG_TOL_FACTOR * Q.shape[0] * _EPS * _norm2(Q + Mi)) * np.eye(Q.shape[0])
        min_pos = min(min_pos, pm)
        M_used.append(Mi)
    if min_pos <= 0:
        return math.inf, {"min_pos": min_pos}
    data = []
    for d in corners:
        m = tuple(coef[0][j] + sum(di * cm[j] for di, cm in zip(d, coef[1:])) for j in range(4))
        # sums of k + 1 terms with exact products (d_i = ±1): error <= γ_k Σ|terms| < k·eps Σ|terms|
        Em = tuple(k * _EPS * (np.abs(coef[0][j]) + sum(np.abs(cm[j]) for cm in coef[1:])) for j in range(4))
        X = Xv[0] + sum(di * Xi for di, Xi in zip(d, Xv[1:]))
        EX = k * _EPS * (np.abs(Xv[0]) + sum(np.abs(Xi) for Xi in Xv[1:]))
        min_pos = min(min_pos, _posdef_margin(X, EX))
        nl = X.shape[0] + m[1].shape[1] + m[2].shape[0]
        Msum = sum(di * di * Mi for di, Mi in zip(d, M_used)) if k else np.zeros((nl, nl))
        EM = (k + 1) * _EPS * sum(np.abs(Mi) for Mi in M_used) if k else np.zeros((nl, nl))
        data.append(_GammaLMI(_brl(*m, X, 1.0) + Msum, _brl_bound(m, X, Em, EX) + EM, X.shape[0], m[1].shape[1],
                              add=Msum, relative=True))
    if min_pos <= 0:
        return math.inf, {"min_pos": min_pos}

    def margin(gm: float) -> float:
        worst = -math.inf
        for lmi in data:
            worst = max(worst, lmi.margin(gm))
        return worst

    order = list(range(len(data)))
    gwc = _bisect_gamma(lambda gm: _passes(data, order, gm), g_hint)
    return gwc, {"max_neg": margin(gwc) if np.isfinite(gwc) else math.nan, "min_pos": min_pos}


def _pair_brl(mi: tuple, mj: tuple, Xi: Any, Xj: Any, g: Any, cvx: bool):
    """``L_ij + L_ji`` (or ``L_ii`` when ``mj is None``) of the homogenised polytopic BRL, with
    ``L_ij = [[A_iᵀX_j + X_jA_i, X_jB_i, C_iᵀ], [B_iᵀX_j, −γI, D_iᵀ], [C_i, D_i, −γI]]``."""
    Ai, Bi, Ci, Di = mi
    nw, nz = Bi.shape[1], Ci.shape[0]
    if cvx:
        def term(A, B, C, D, X):
            XA = X @ A
            return cp.bmat([[XA + XA.T, X @ B, C.T], [B.T @ X, -g * np.eye(nw), D.T], [C, D, -g * np.eye(nz)]])
    else:
        def term(A, B, C, D, X):
            return _brl(A, B, C, D, X, g)
    if mj is None:
        return term(Ai, Bi, Ci, Di, Xi)
    return term(Ai, Bi, Ci, Di, Xj) + term(*mj, Xi)


def _polytopic_sdp(verts: list, margin_x: float):
    n = verts[0][0].shape[0]
    nw, nz = verts[0][1].shape[1], verts[0][2].shape[0]
    nv = len(verts)
    if SDP_ASSEMBLY == "direct":
        status, x = _clarabel_solve(_brl_sdp_data(verts, margin_x, polytopic=True))
        if x is None:
            return None, math.inf, status
        m = n * (n + 1) // 2
        Xs = [_sym_from_triu(x[1 + v * m:1 + (v + 1) * m], n) for v in range(nv)]
        return [0.5 * (X + X.T) for X in Xs], float(x[0]), status
    Xs = [cp.Variable((n, n), symmetric=True) for _ in range(nv)]
    g = cp.Variable()
    marg = np.diag(np.r_[np.full(n, margin_x), np.full(nw + nz, SDP_MARGIN)])
    cons = [X >> SDP_MARGIN * np.eye(n) for X in Xs]
    for i in range(nv):
        L = _pair_brl(verts[i], None, Xs[i], None, g, True)
        cons.append(0.5 * (L + L.T) << -marg)
        for j in range(i + 1, nv):
            L = _pair_brl(verts[i], verts[j], Xs[i], Xs[j], g, True)
            cons.append(0.5 * (L + L.T) << -2.0 * marg)
    prob = cp.Problem(cp.Minimize(g), cons)
    status = _solve(prob)
    if g.value is None or status not in ("optimal", "optimal_inaccurate"):
        return None, math.inf, status
    return [0.5 * (x.value + x.value.T) for x in Xs], float(g.value), status


def _check_polytopic(verts: list, Xs: list, g_hint: float) -> tuple[float, dict]:
    """Re-check the polytopic certificate in the scaled coordinates: ``L_ii ≺ 0``, ``L_ij + L_ji ≺ 0``."""
    px = min(_posdef_margin(X) for X in Xs)
    if px <= 0:
        return math.inf, {"min_pos": px}
    nv = len(verts)
    items = [(i, None) for i in range(nv)] + [(i, j) for i in range(nv) for j in range(i + 1, nv)]
    n, nw = Xs[0].shape[0], verts[0][1].shape[1]
    lmis = []
    for i, j in items:
        if j is None:
            lmis.append(_GammaLMI(_pair_brl(verts[i], None, Xs[i], None, 1.0, False),
                                  _brl_bound(verts[i], Xs[i]) + 0.0, n, nw))
        else:
            lmis.append(_GammaLMI(_pair_brl(verts[i], verts[j], Xs[i], Xs[j], 1.0, False),
                                  _brl_bound(verts[i], Xs[j]) + _brl_bound(verts[j], Xs[i]), n, nw, terms=2,
                                  relative=True))

    def margin(gm: float) -> float:
        worst = -math.inf
        for lmi in lmis:
            worst = max(worst, lmi.margin(gm))
        return worst

    order = list(range(len(lmis)))
    gwc = _bisect_gamma(lambda gm: _passes(lmis, order, gm), g_hint)
    return gwc, {"max_neg": margin(gwc) if np.isfinite(gwc) else math.nan, "min_pos": px}


def _polish_anchors(method: str, nvert: list, ncoef: list, g_vert: list, g_centre: float) -> tuple:
    """The stabilising BRL Riccati solutions that :func:`_polish` blends in, with their levels: at
    :data:`POLISH_LEVEL` above the H∞ norm (``g_vert``, ``g_centre``: the norms of ``nvert`` and ``ncoef[0]``) of
    the worst vertex (``quadratic``), of each vertex (``polytopic``) or of the centre (``pdlf``); empty where one
    does not exist.  They depend on the closed loop only, not on the LMI coordinates of an attempt."""
    if method == "quadratic":
        worst = max(range(len(nvert)), key=lambda i: g_vert[i])
        pairs = [(nvert[worst], g_vert[worst])]
    elif method == "polytopic":
        pairs = list(zip(nvert, g_vert))
    else:
        pairs = [(ncoef[0], g_centre)]
    anchors = []
    for m, g in pairs:
        level = g * (1.0 + POLISH_LEVEL)
        X = _brl_riccati(m, level) if np.isfinite(level) else None
        if X is None:
            return ()
        anchors.append((X, level))
    return tuple(anchors)


def _polish(method: str, nvert: list, ncoef: list, corners: np.ndarray, lyap: tuple, Ms: list, gq: float,
            anchors: tuple) -> tuple[float, tuple, dict] | None:
    """The solver's Lyapunov matrices blended with stabilising BRL Riccati solutions, the best re-checked one.

    Every LMI of the certificates is affine jointly in the Lyapunov matrices (and multipliers) and γ.  The solver's
    point is strictly feasible but, on ill-conditioned loops, 1e-4 or more above the optimum; the Riccati solution
    at :data:`POLISH_LEVEL` above a vertex's norm is nearly optimal there but only marginally feasible.  Their convex
    combinations ``α X_solver + (1 − α) X_Riccati`` (α in :data:`POLISH_WEIGHTS`; per vertex for ``polytopic``, for
    the centre's X₀ for ``pdlf``, whose X_i and M_i are scaled by α) keep part of the strictness at a γ close to the
    optimum.  Each candidate passes or fails the same rigorous re-check, so a candidate can only lower a valid
    bound.  ``anchors``: :func:`_polish_anchors`.  Returns ``(γ, Lyapunov matrices, margins)`` of the best
    candidate below ``gq``, or None."""
    if not anchors:
        return None
    g_anchor = max(g for _, g in anchors)
    best = None
    for a in POLISH_WEIGHTS:
        hint = a * gq + (1.0 - a) * g_anchor
        if method == "quadratic":
            X = [a * lyap[0] + (1.0 - a) * anchors[0][0]]
            g, marg = _check_quadratic(nvert, X[0], hint)
        elif method == "polytopic":
            X = [a * Xv + (1.0 - a) * Xr for Xv, (Xr, _) in zip(lyap, anchors)]
            g, marg = _check_polytopic(nvert, X, hint)
        else:
            X = [a * lyap[0] + (1.0 - a) * anchors[0][0]] + [a * Xi for Xi in lyap[1:]]
            g, marg = _check_pdlf(ncoef, corners, X, [a * M for M in Ms], hint)
        if g < gq and (best is None or g < best[0]):
            best = (g, tuple(X), dict(marg, polish_weight=a, polish_level=POLISH_LEVEL))
    return best


def _io_normalisation(g: float) -> tuple[float, float]:
    """``(q, r)`` with q = 4^k ≈ g and r = 2^k = √q: B/r, C/r, D/q divide the H∞ norm by q exactly."""
    k = round(math.log(max(g, 1e-300)) / math.log(4.0))
    return 4.0 ** k, 2.0 ** k


def _coordinates_of(X: np.ndarray) -> _Coordinates:
    """Coordinates in which the (scaled-coordinate) Lyapunov matrix X becomes O(1) (as :func:`_riccati_coordinates`)."""
    w, V = np.linalg.eigh(0.5 * (X + X.T))
    w = np.maximum(w, COORD_FLOOR * max(w[-1], 1e-300))
    return _Coordinates(V, 2.0 ** np.round(np.log2(np.sqrt(w))))


def _initial_coordinates(norm: list, gi: list, c0n: tuple, g0: float) -> list:
    """Coordinates to try, lazily: Riccati coordinates of the worst vertex at two levels, of the centre, of the other
    vertices, then the plain scaled ones (the first that certifies close to the grid worst case ends the search).
    ``norm``, ``c0n``: the I/O-normalised vertex and centre closed loops; ``gi``, ``g0``: their H∞ norms."""
    order = list(np.argsort(gi)[::-1])
    cands = [("riccati_worst_vertex", norm[order[0]], 1.05 * gi[order[0]]),
             ("riccati_worst_vertex_1.5", norm[order[0]], 1.5 * gi[order[0]])]
    if np.isfinite(g0):
        cands.append(("riccati_centre", c0n, 1.05 * g0))
    cands += [(f"riccati_vertex_{int(j)}", norm[j], 1.05 * gi[j]) for j in order[1:]]
    for name, m, g in cands:
        c = _riccati_coordinates(m, g)
        if c is not None:
            yield name, c
    yield "scaled", _Coordinates(None)


def certify(K: Any, family: AffinePlantFamily, nmeas: int, ncon: int, *, method: str = "quadratic",
            grid: Any = None, max_attempts: int | None = MAX_ATTEMPTS) -> RobustCertificate:
    """Guaranteed bound on the closed-loop H∞ norm of ``F_l(P(θ), K)`` over the family, and robust stability.

    Parameters
    ----------
    K : control.StateSpace
        The controller, ``u = K y`` (fixed).
    family : AffinePlantFamily
        The plant family (generalized plant, inputs ``[w; u]``, outputs ``[z; y]``).
    nmeas, ncon : int
        Numbers of measurements (last outputs) and controls (last inputs).
    method : {"quadratic", "pdlf"}
        Quadratic performance (one X; certifies the polytope) or the affine parameter-dependent Lyapunov function
        of Gahinet, Apkarian & Chilali (1996) (certifies the polytope's bounding box); see the module docstring.
    grid : int or array_like, optional
        Grid for the lower bound: a lattice level (int) or θ points of shape (N, k) (the vertices are always
        added; points outside the polytope are dropped).  Default: lattice level :data:`DEFAULT_GRID_LEVEL`.
    max_attempts : int or None
        Once a certificate is found, at most this many LMI coordinate systems are tried (None: all of them, as long
        as the bound is not within :data:`ACCEPT_CONSERVATISM` of the grid worst case).

    Returns
    -------
    RobustCertificate
        Unstable loops are a result (``certified=False``, ``status="not_robustly_stable"``), not an exception.

    Raises
    ------
    InputError
        Bad arguments; :class:`~hinf_lmi.errors.UnsupportedProblemError` when the closed loop is not affine in θ
        (D22 depends on θ, or both the control and the measurement channels do while K has feedthrough).
    SolverError
        Clarabel failed.

    Examples
    --------
    >>> import control as ct
    >>> P0 = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> Pa = ct.ss([[-1.0]], [[0.0, 0.0]], [[0.0], [0.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> fam = AffinePlantFamily(P0, [Pa], [[0.0], [1.0]])
    >>> cert = certify(ct.ss([], [], [], [[-1.0]]), fam, 1, 1, grid=4)
    >>> cert.status, round(cert.gamma_wc, 4), round(cert.grid_worst, 4)
    ('ok', 0.5, 0.5)
    """
    t0 = time.perf_counter()
    if not isinstance(family, AffinePlantFamily):
        raise InputError(f"family must be an AffinePlantFamily, got {type(family).__name__}")
    if method not in METHODS:
        raise InputError(f"method = {method!r}; use one of {', '.join(METHODS)}")
    Km = _check_controller(K, family._data[0], nmeas, ncon)
    Kss = _as_ss(Km)
    N = _Normalized(family, Km, nmeas, ncon)
    pts = _grid_points(family, grid)
    t_setup = time.perf_counter() - t0
    # 1. grid (vertices first): stability and norms
    t1 = time.perf_counter()
    ev = _evaluate(Kss, family, nmeas, ncon, pts)
    t_grid = time.perf_counter() - t1
    lo, hi = family.bounding_box()
    cset = "polytope" if method != "pdlf" else f"bounding box {lo.tolist()} .. {hi.tolist()}"
    common = {"method": method, "certified_set": cset, "grid_worst": ev.worst, "grid_worst_theta": ev.worst_theta,
              "n_grid": int(ev.points.shape[0]), "unstable_points": ev.unstable, "scale": _frozen(N.scale)}
    if ev.unstable.shape[0]:
        return RobustCertificate(
            certified=False, status="not_robustly_stable", gamma_wc=math.inf, conservatism=math.nan, lyapunov=(),
            timings={"setup": t_setup, "solve": 0.0, "check": 0.0, "grid": t_grid,
                     "total": time.perf_counter() - t0},
            message=f"the closed loop is unstable at {ev.unstable.shape[0]} of {ev.points.shape[0]} grid points "
                    f"(first θ = {ev.unstable[0].tolist()}): not robustly stable", **common)
    vert_mats = [_scale_mats(_cl_mats(family.at(v), Kss, nmeas, ncon), N.scale) for v in family.vertices]
    k = len(N.dcls)
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=k))) if k else np.zeros((1, 0))
    best = None
    attempts = []
    t_solve = 0.0
    t_check = 0.0
    q, r = _io_normalisation(max(ev.worst, 1e-12))
    nvert = [(A, B / r, C / r, D / q) for A, B, C, D in vert_mats]      # exact (powers of two)
    ncoef = [(A, B / r, C / r, D / q) for A, B, C, D in [N.cl0s] + list(N.dcls)]
    nw_, nz_ = nvert[0][1].shape[1], nvert[0][2].shape[0]
    g_vert = [hinf_norm(ct.ss(*m))[0] for m in nvert]
    g_centre = hinf_norm(ct.ss(*ncoef[0]))[0]
    anchors = None      # of the Riccati blend, computed once when first needed
    for cname, coords in _initial_coordinates(nvert, g_vert, ncoef[0], g_centre):
        ts = time.perf_counter()
        lyap_lmi: tuple = ()
        Ms: list = []
        if method in ("polytopic", "quadratic"):
            verts = [coords.apply(m)[0] for m in nvert]
            margin_x = STATE_MARGIN * max(_norm2(m[0]) for m in verts)
            if method == "polytopic":
                Xs, g_sdp, sstat = _polytopic_sdp(verts, margin_x)
            else:
                X1, g_sdp, sstat = _quadratic_sdp(verts, margin_x)
                Xs = None if X1 is None else [X1]
            t_solve += time.perf_counter() - ts
            tc = time.perf_counter()
            if Xs is None:
                gq, marg, lyap = math.inf, {}, ()
            else:
                lyap_lmi = tuple(Xs)
                lyap = tuple(coords.to_scaled(X) for X in Xs)
                if method == "polytopic":
                    gq, marg = _check_polytopic(nvert, list(lyap), g_sdp)
                else:
                    gq, marg = _check_quadratic(nvert, lyap[0], g_sdp)
        else:
            coef = [coords.apply(m)[0] for m in ncoef]
            margin_x = STATE_MARGIN * _norm2(coef[0][0])
            Xv, Mv, g_sdp, sstat = _pdlf_sdp(coef, corners, margin_x)
            t_solve += time.perf_counter() - ts
            tc = time.perf_counter()
            if Xv is None:
                gq, marg, lyap = math.inf, {}, ()
            else:
                lyap_lmi = tuple(Xv)
                lyap = tuple(coords.to_scaled(X) for X in Xv)
                Ms = [coords.to_scaled(M, extra=nw_ + nz_) for M in Mv]
                gq, marg = _check_pdlf(ncoef, corners, list(lyap), Ms, g_sdp)
        polished = None
        if lyap and np.isfinite(gq) and gq * q > ACCEPT_CONSERVATISM * ev.worst:
            if anchors is None:
                anchors = _polish_anchors(method, nvert, ncoef, g_vert, g_centre)
            polished = _polish(method, nvert, ncoef, corners, lyap, Ms, gq, anchors)
            if polished is not None:
                gq, lyap, marg = polished
        t_check += time.perf_counter() - tc
        gwc_try = gq * q if np.isfinite(gq) else math.inf
        attempts.append({"coordinates": cname, "sdp_status": sstat, "sdp_gamma": g_sdp * q if np.isfinite(g_sdp)
                         else math.inf, "gamma_wc": gwc_try, "polished": polished is not None, **marg})
        if best is None or gwc_try < best[0] or (not best[2] and lyap):
            best = (gwc_try, cname, lyap, sstat, g_sdp * q if np.isfinite(g_sdp) else math.inf, marg,
                    {"name": cname, "V": None if coords.V is None else _frozen(coords.V),
                     "d": None if coords.V is None else _frozen(coords.d), "io_scale": q,
                     "lyapunov_lmi": tuple(_frozen(x) for x in lyap_lmi), "polished": polished is not None})
        sdp_q = g_sdp * q if np.isfinite(g_sdp) else math.inf
        if gwc_try <= ACCEPT_CONSERVATISM * ev.worst or (sstat == "optimal" and gwc_try <= sdp_q * ACCEPT_CONSERVATISM):
            break
        if max_attempts is not None and np.isfinite(best[0]) and len(attempts) >= max_attempts:
            break
    gwc, cname, lyap, sstat, g_sdp, marg, coord_info = best
    lyap = tuple(_frozen(x) for x in lyap)
    timings = {"setup": t_setup, "solve": t_solve, "check": t_check, "grid": t_grid,
               "total": time.perf_counter() - t0}
    marg = dict(marg, sdp_status=sstat, sdp_gamma=g_sdp, coordinates=cname, attempts=tuple(attempts))
    if not lyap:
        status = "infeasible" if sstat in ("infeasible", "infeasible_inaccurate") else "solver_failed"
        tried = ", ".join(f"{a['coordinates']}: {a['sdp_status']}" for a in attempts)
        msg = (f"the {method} LMIs have no solution in the {len(attempts)} coordinate systems tried ({tried}; each "
               f"with Clarabel's default settings, then {LOOSE_SETTINGS} after a numerical failure); the grid is "
               f"stable (worst {ev.worst:.6g})")
        if method == "quadratic":
            t_q, q_stat = _quadratic_stability_margin(nvert)
            marg = dict(marg, quadratic_stability_margin=t_q)
            if np.isfinite(t_q) and t_q < -QSTAB_TOL:
                msg += (f"; Clarabel finds no common Lyapunov matrix I <= X <= {QSTAB_COND:g} I of the vertices "
                        f"(best margin {t_q:.3g} < 0, {q_stat}): the vertices are not quadratically stable with a "
                        "Lyapunov matrix of that condition number, which the quadratic certificate needs — use "
                        "method='polytopic' or 'pdlf', or certify_union on pieces")
            elif np.isfinite(t_q) and t_q > QSTAB_TOL:
                msg += (f"; the vertices are quadratically stable (common X with margin {t_q:.3g}, {q_stat}), so the "
                        "failure is the solver's on the bounded-real LMIs: try certify_union on pieces")
            else:
                msg += (f"; the quadratic-stability test of the vertices is inconclusive (margin {t_q:.3g}, Clarabel: "
                        f"{q_stat}) — try method='polytopic' or 'pdlf'")
    elif not np.isfinite(gwc):
        status, msg = "unverified", (f"the {method} certificate from the solver (γ = {g_sdp:.6g}) failed the "
                                     f"floating-point re-check ({marg})")
    elif gwc < ev.worst * (1.0 - GRID_CONSISTENCY_RTOL):
        # a sound certificate can never be below an attained value: refuse it loudly
        status, msg = "unverified", (f"inconsistent: certified {gwc:.9g} < grid worst {ev.worst:.9g}; the certificate "
                                     "is rejected")
    else:
        status, msg = "ok", f"certified γ_wc = {gwc:.6g} on the {cset} (grid worst {ev.worst:.6g})"
    certified = status == "ok"
    return RobustCertificate(certified=certified, status=status, gamma_wc=gwc if certified else math.inf,
                             conservatism=gwc / ev.worst if certified else math.nan, lyapunov=lyap, margins=marg,
                             coordinates=coord_info,
                             timings=timings, message=msg, **common)


# ======================================================================================================================
# synthesis
# ======================================================================================================================
@dataclass(frozen=True)
class RobustDesign:
    """Result of :func:`synthesize`.

    Attributes
    ----------
    K : control.StateSpace
        The best certified controller (the start controller if no iterate improved it).
    gamma_wc : float
        Its certified worst-case bound: the smallest of its certificates (all methods of :data:`METHODS`).
    certificate : RobustCertificate
        The certificate attaining :attr:`gamma_wc` (grid worst case included).
    certificates : dict
        ``{method: RobustCertificate}`` of the final ``K``.
    history : tuple of float
        Certified γ_wc (synthesis method) after each accepted iteration, starting with K0's; non-increasing.
    lower_bound : float
        ``max`` over the LB grid of the per-point optimal γ (no single controller can beat it at that point).
    lower_bound_theta : numpy.ndarray
        Where it is attained.
    ratio : float
        ``gamma_wc / lower_bound``.
    status : str
        ``"ok"`` if the final K is certified, otherwise the certificate's status.
    iterations : int
        Iterations run.
    timings : dict
        Seconds: ``iterations``, ``lower_bound``, ``total``.
    diagnostics : dict
        Per-iteration records (γ of the controller step, certified γ — ``nan`` when the certification stopped early,
        then ``rejected_by`` says why —, grid worst, accepted).
    """

    K: ct.StateSpace
    gamma_wc: float
    certificate: RobustCertificate
    certificates: dict
    history: tuple
    lower_bound: float
    lower_bound_theta: np.ndarray
    ratio: float
    status: str
    iterations: int
    timings: dict = field(default_factory=dict)
    diagnostics: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when the final controller is certified."""
        return self.status == "ok"


def certify_union(K: Any, pieces: Sequence[AffinePlantFamily], nmeas: int, ncon: int, *,
                  method: str = "polytopic", grid: Any = None) -> RobustCertificate:
    """Certify ``K`` on each piece of a partition and combine: a piecewise Lyapunov certificate.

    The parameters are constant (time-invariant), so a Lyapunov certificate per piece is enough: every θ of the
    union is covered by the certificate of a piece containing it.  **The caller guarantees that the pieces cover the
    set of interest** (for a box, e.g., the images of a grid of sub-boxes).  ``gamma_wc`` is the largest piece bound,
    ``certified`` holds iff every piece is certified; the grid worst case is the largest over the pieces' grids.

    Returns
    -------
    RobustCertificate
        ``method = "<method>_union"``, ``certified_set = "union of N pieces"``; ``lyapunov`` is empty and
        ``margins["pieces"]`` holds the per-piece certificates.
    """
    t0 = time.perf_counter()
    try:
        pcs = list(pieces)
    except TypeError:
        raise InputError("pieces must be a sequence of AffinePlantFamily") from None
    if not pcs or not all(isinstance(pc, AffinePlantFamily) for pc in pcs):
        raise InputError("pieces must be a non-empty sequence of AffinePlantFamily")
    certs = [certify(K, pc, nmeas, ncon, method=method, grid=grid, max_attempts=None) for pc in pcs]
    return _union(certs, pcs, method, t0)


def _union(certs: list, pcs: list, method: str, t0: float) -> RobustCertificate:
    """The union certificate of :func:`certify_union` from the pieces' certificates (in the order of the pieces)."""
    bad = [c for c in certs if not c.certified]
    worst_grid = max(certs, key=lambda c: c.grid_worst)
    unstable = np.vstack([c.unstable_points for c in certs]) if certs else np.zeros((0, pcs[0].nparams))
    if bad:
        first = bad[0]
        status, gwc, msg = first.status, math.inf, f"{len(bad)} of {len(pcs)} pieces not certified: {first.message}"
    else:
        status, gwc = "ok", max(c.gamma_wc for c in certs)
        msg = f"certified γ_wc = {gwc:.6g} on the union of {len(pcs)} pieces (grid worst {worst_grid.grid_worst:.6g})"
    return RobustCertificate(
        certified=not bad, status=status, method=f"{method}_union", gamma_wc=gwc,
        certified_set=f"union of {len(pcs)} pieces", grid_worst=worst_grid.grid_worst,
        grid_worst_theta=worst_grid.grid_worst_theta, conservatism=gwc / worst_grid.grid_worst if not bad else math.nan,
        n_grid=sum(c.n_grid for c in certs), unstable_points=_frozen(unstable), lyapunov=(), scale=_frozen(np.ones(0)),
        margins={"pieces": tuple(certs)}, timings={"total": time.perf_counter() - t0}, message=msg)


def _modal_form(K: tuple, plant_poles: np.ndarray) -> tuple[list, np.ndarray, np.ndarray, np.ndarray, list]:
    """Real modal form of K: blocks (real poles, and complex pairs as [[σ, ω], [−ω, σ]]), B, C, D, and which blocks
    are frozen: controller poles equal (to 1e-6 relative) to poles of the plant family (the cancellations the
    central H∞ controller makes with weight modes; perturbing them would leave near-cancelled, badly conditioned
    modes)."""
    AK, BK, CK, DK = K
    w, V = np.linalg.eig(AK)
    blocks, cols = [], []
    used = np.zeros(w.size, dtype=bool)
    for i in np.argsort(w.real):
        if used[i]:
            continue
        used[i] = True
        if abs(w[i].imag) <= 1e-12 * max(abs(w[i]), 1.0):
            blocks.append(("real", float(w[i].real)))
            cols.append(np.real(V[:, i:i + 1]))
        else:
            j = int(np.argmin(np.abs(w - np.conj(w[i])) + used * 1e300))
            used[j] = True
            blocks.append(("pair", float(w[i].real), float(abs(w[i].imag))))
            cols.append(np.hstack([np.real(V[:, i:i + 1]), np.imag(V[:, i:i + 1])]))
    T = np.hstack(cols) if cols else np.zeros((0, 0))
    Ti = np.linalg.inv(T) if T.size else T
    Bm, Cm = Ti @ BK, CK @ T
    frozen = []
    for b in blocks:
        pole = complex(b[1], 0.0 if b[0] == "real" else b[2])
        frozen.append(bool(plant_poles.size and np.min(np.abs(plant_poles - pole)) <= 1e-6 * max(abs(pole), 1e-300)))
    return blocks, Bm, Cm, DK.copy(), frozen


def _minimax_step(family: AffinePlantFamily, K: tuple, nmeas: int, ncon: int, points: np.ndarray, maxfev: int
                  ) -> tuple[tuple, float, int]:
    """Minimise ``max_{θ ∈ points} ‖F_l(P(θ), K)‖∞`` over the controller's real modal parameters (poles by relative
    perturbation, B, C, D entries by relative perturbation; frozen modes keep their pole), derivative-free
    (Nelder-Mead with adaptive parameters)."""
    plants = [family.at(p) for p in points]
    plant_poles = np.linalg.eigvals(family.at(family.vertices.mean(axis=0)).A)
    blocks, Bm, Cm, Dm, frozen = _modal_form(K, plant_poles)
    nk = K[0].shape[0]
    free_poles = [i for i, fz in enumerate(frozen) if not fz]
    npole = sum(1 if blocks[i][0] == "real" else 2 for i in free_poles)
    maskB, maskC, maskD = Bm != 0, Cm != 0, Dm != 0
    sizes = (npole, int(maskB.sum()), int(maskC.sum()), int(maskD.sum()))

    def kof(x: np.ndarray) -> tuple:
        xp, xb, xc, xd = np.split(x, np.cumsum(sizes)[:-1])
        A = np.zeros((nk, nk))
        k = 0
        pos = 0
        for i, b in enumerate(blocks):
            if b[0] == "real":
                p = b[1] * (1.0 + xp[k]) if i in free_poles else b[1]
                k += i in free_poles
                A[pos, pos] = p
                pos += 1
            else:
                sg, om = b[1], b[2]
                if i in free_poles:
                    sg, om = sg * (1.0 + xp[k]), om * (1.0 + xp[k + 1])
                    k += 2
                A[pos:pos + 2, pos:pos + 2] = [[sg, om], [-om, sg]]
                pos += 2
        B, C, D = Bm.copy(), Cm.copy(), Dm.copy()
        B[maskB] *= 1.0 + xb
        C[maskC] *= 1.0 + xc
        D[maskD] *= 1.0 + xd
        return A, B, C, D

    blocks_of = [split_plant(P, nmeas, ncon) for P in plants]

    def f(x: np.ndarray) -> float:
        Km = kof(x)
        worst = 0.0
        for P, b in zip(plants, blocks_of):
            worst = max(worst, _closed_loop_norm(b, Km, lambda P=P: P, nmeas, ncon))
            if not np.isfinite(worst):
                return 1e300
        return worst

    x0 = np.zeros(sum(sizes))
    f0 = f(x0)
    res = scipy.optimize.minimize(f, x0, method="Nelder-Mead",
                                  options={"maxfev": int(maxfev), "xatol": 1e-7, "fatol": 1e-7, "adaptive": True})
    x = res.x if res.fun <= f0 else x0
    return kof(x), float(min(res.fun, f0)), int(res.nfev)


def synthesize(family: AffinePlantFamily, nmeas: int, ncon: int, *, K0: Any, iterations: int = 4,
               pieces: Sequence[AffinePlantFamily] | None = None, method: str = "polytopic", grid: Any = None,
               design_points: Any = None, lb_grid: Any = None, maxfev: int = 1500, rtol: float = 1e-4,
               final_methods: Sequence[str] = METHODS) -> RobustDesign:
    """One controller for the whole polytope, minimising the certified γ_wc (multi-model minimax + certification).

    Scheme.  Output feedback with an uncertain A is not convex in the controller.  Each round (i) minimises the
    worst closed-loop H∞ norm over a finite *design set* of plants — the multi-model H∞ problem of P. Apkarian &
    D. Noll, "Nonsmooth H∞ synthesis", *IEEE TAC* 51(1):71-86, 2006 — here derivative-free (Nelder-Mead with
    adaptive parameters, Gao & Han, *Comput. Optim. Appl.* 51, 2012) over the controller's real modal form
    (relative perturbations of its poles and of the entries of B, C, D; controller poles that cancel poles of the
    plant family — weight modes, as in central H∞ controllers — are kept; the order is K0's); (ii) certifies
    the result over the whole set (:func:`certify` with ``method``, or :func:`certify_union` over ``pieces``);
    (iii) accepts it only if the certified γ_wc decreased, and adds the worst point of the certificate's grid to the
    design set (an outer-approximation / cutting-plane loop).  γ_wc never increases; every accepted iterate is
    certified.  Step (ii) stops as soon as the candidate is known not to improve: when its grid worst case on the
    set (or on a piece) is at or above the incumbent's γ_wc — every certificate :func:`certify` issues is at least
    its grid worst case, to :data:`GRID_CONSISTENCY_RTOL` — or when a piece (the incumbent's worst pieces first) is
    not certified or certified at or above it; the decision and the design set are those of the full certificate.
    (An alternating LMI scheme — Lyapunov step / controller step — was tried first and stalled here: the controller
    step cannot move off the boundary of the Lyapunov step's optimum.)

    Parameters
    ----------
    family : AffinePlantFamily
        Generalized plant family.
    nmeas, ncon : int
    K0 : control.StateSpace
        Start controller; it must be certified on the set (e.g. a design at the worst vertex).
    iterations : int
        Rounds (<= 50).
    pieces : sequence of AffinePlantFamily, optional
        A partition covering the polytope (the caller's guarantee); certificates are then piecewise
        (:func:`certify_union`), much less conservative on wide parameter ranges.
    method : {"polytopic", "quadratic", "pdlf"}
        Certificate of the rounds.
    grid : int or array_like, optional
        Grid of the certificates (see :func:`certify`).
    design_points : array_like, optional
        Initial design set (default: the vertices and the centroid).
    lb_grid : int or array_like, optional
        θ points of LB = max of the per-point optimal γ (``hinfsyn(..., method="riccati")``); default: the vertices.
    maxfev : int
        Function evaluations of each minimax round.
    rtol : float
        Stop when a round improves γ_wc by less than this (relative).
    final_methods : sequence of str
        Certificates of the final controller on the whole polytope (besides the union one).

    Returns
    -------
    RobustDesign

    Raises
    ------
    InputError
        Bad arguments, or K0 not certified (the message gives its certificate status).
    """
    t0 = time.perf_counter()
    if not isinstance(family, AffinePlantFamily):
        raise InputError(f"family must be an AffinePlantFamily, got {type(family).__name__}")
    if isinstance(iterations, bool) or int(iterations) != iterations or not 0 <= iterations <= 50:
        raise InputError(f"iterations must be an integer in [0, 50], got {iterations!r}")
    if isinstance(maxfev, bool) or int(maxfev) != maxfev or maxfev < 1:
        raise InputError(f"maxfev must be a positive integer, got {maxfev!r}")
    if not (np.isfinite(rtol) and rtol >= 0):
        raise InputError(f"rtol must be >= 0, got {rtol!r}")
    if method not in METHODS:
        raise InputError(f"method = {method!r}; use one of {', '.join(METHODS)}")
    if any(m not in METHODS for m in final_methods):
        raise InputError(f"final_methods = {final_methods!r}; choose among {', '.join(METHODS)}")
    if pieces is None and not final_methods:
        raise InputError("final_methods is empty and no pieces are given: the final controller would not be certified")
    base, _ = family._data
    K = _check_controller(K0, base, nmeas, ncon)

    def cert_of(Km: tuple) -> RobustCertificate:
        if pieces is None:
            return certify(_as_ss(Km), family, nmeas, ncon, method=method, grid=grid)
        return certify_union(_as_ss(Km), pieces, nmeas, ncon, method=method, grid=grid)

    def candidate_cert(Km: tuple, incumbent: RobustCertificate) -> tuple[RobustCertificate | None, dict]:
        """``cert_of(Km)`` when it may be below the incumbent's γ_wc, else None and the evidence that it is not: a
        grid worst case at or above it (any certificate issued is >= (1 − GRID_CONSISTENCY_RTOL) × its grid worst),
        or a piece not certified or certified at or above it (pieces in decreasing order of the incumbent's piece
        bounds, the likeliest to refute first).  The grid worst over the whole set is returned either way."""
        Kss = _as_ss(Km)
        fams = [family] if pieces is None else list(pieces)
        evs = [grid_worst_case(Kss, pc, nmeas, ncon, grid) for pc in fams]
        jw = max(range(len(evs)), key=lambda i: evs[i].worst)
        info = {"grid_worst": evs[jw].worst, "grid_worst_theta": evs[jw].worst_theta}
        bound = incumbent.gamma_wc
        for i, ev in enumerate(evs):
            if not ev.worst * (1.0 - GRID_CONSISTENCY_RTOL) < bound:
                where = f"piece {i}" if pieces is not None else "the set"
                return None, dict(info, rejected_by=f"grid worst {ev.worst:.9g} on {where} >= γ_wc {bound:.9g}")
        if pieces is None:
            return cert_of(Km), info
        t0 = time.perf_counter()
        prev = incumbent.margins.get("pieces", ())
        order = (sorted(range(len(fams)), key=lambda i: -prev[i].gamma_wc) if len(prev) == len(fams)
                 else range(len(fams)))
        certs: list = [None] * len(fams)
        for i in order:
            certs[i] = certify(Kss, fams[i], nmeas, ncon, method=method, grid=grid, max_attempts=None)
            if not certs[i].certified or not certs[i].gamma_wc < bound:
                what = (f"certified {certs[i].gamma_wc:.9g}" if certs[i].certified else f"not certified "
                        f"({certs[i].status})")
                return None, dict(info, rejected_by=f"piece {i} {what}, γ_wc to beat {bound:.9g}")
        return _union(certs, fams, method, t0), info

    cert = cert_of(K)
    if not cert.certified:
        raise InputError(f"K0 is not certified on the set (status {cert.status!r}: {cert.message}); start from a "
                         "controller that robustly stabilises the family, e.g. a design at the worst vertex")
    pts = (np.vstack([family.vertices, family.vertices.mean(axis=0)]) if design_points is None
           else _grid_points(family, design_points))
    history = [cert.gamma_wc]
    records = []
    best_K, best_cert = K, cert
    t_it = time.perf_counter()
    it = 0
    for it in range(1, int(iterations) + 1):
        newK, g_design, nfev = _minimax_step(family, best_K, nmeas, ncon, pts, maxfev)
        c_new, info = candidate_cert(newK, best_cert)
        rec = {"iteration": it, "design_points": int(pts.shape[0]), "design_gamma": g_design, "nfev": nfev,
               "certified_gamma": c_new.gamma_wc if c_new is not None else math.nan,
               "grid_worst": info["grid_worst"], "accepted": False}
        if c_new is None:
            rec["rejected_by"] = info["rejected_by"]
        pts = np.vstack([pts, info["grid_worst_theta"]]) if np.isfinite(info["grid_worst"]) else pts
        if c_new is not None and c_new.certified and c_new.gamma_wc < best_cert.gamma_wc:
            improvement = (best_cert.gamma_wc - c_new.gamma_wc) / best_cert.gamma_wc
            best_K, best_cert = newK, c_new
            history.append(c_new.gamma_wc)
            rec["accepted"] = True
            records.append(rec)
            if improvement < rtol:
                break
            continue
        records.append(rec)
    t_iter = time.perf_counter() - t_it
    Kf = _as_ss(best_K)
    t_c = time.perf_counter()
    finals = {m: certify(Kf, family, nmeas, ncon, method=m, grid=grid) for m in final_methods}
    if pieces is not None:
        finals[f"{method}_union"] = best_cert
    best_m = min(finals, key=lambda m: finals[m].gamma_wc)
    gwc = finals[best_m].gamma_wc
    t_c = time.perf_counter() - t_c
    t_lb = time.perf_counter()
    lb_pts = family.vertices if lb_grid is None else _grid_points(family, lb_grid)
    lbs = [hinfsyn(family.at(th), nmeas, ncon, method="riccati").gamma_opt for th in lb_pts]
    j = int(np.argmax(lbs))
    lb = float(lbs[j])
    t_lb = time.perf_counter() - t_lb
    status = "ok" if finals[best_m].certified else finals[best_m].status
    return RobustDesign(K=Kf, gamma_wc=gwc, certificate=finals[best_m], certificates=finals, history=tuple(history),
                        lower_bound=lb, lower_bound_theta=_frozen(lb_pts[j]), ratio=gwc / lb, status=status,
                        iterations=it, timings={"iterations": t_iter, "final_certificates": t_c, "lower_bound": t_lb,
                                                "total": time.perf_counter() - t0},
                        diagnostics={"records": tuple(records), "lb_values": _frozen(np.array(lbs)),
                                     "design_points": _frozen(pts)})
