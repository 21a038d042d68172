"""Multi-objective (H∞ / H2 / pole region) output-feedback synthesis by LMI optimisation.

Reference: C. Scherer, P. Gahinet and M. Chilali, "Multiobjective output-feedback control via LMI optimization",
IEEE Trans. Automatic Control 42(7), 1997, 896–911 (SGC).  For the plant

    ẋ = A x + B1 w + B2 u,   z = C1 x + D11 w + D12 u,   y = C2 x + D21 w + D22 u

and a full-order controller ``(AK, BK, CK, DK)``, the change of variables of SGC Sec. IV (eq. 26–27)

    𝐀 = N AK Mᵀ + N BK C2 X + Y B2 CK Mᵀ + Y (A + B2 DK C2) X,   𝐁 = N BK + Y B2 DK,
    𝐂 = CK Mᵀ + DK C2 X,   𝐃 = DK,   M Nᵀ = I − X Y

turns the closed-loop Lyapunov conditions with one *common* Lyapunov matrix into LMIs in
``v = (X, Y, 𝐀, 𝐁, 𝐂, 𝐃)``, with (eq. 29–30)

    X(v) = [X I; I Y],   A(v) = [A X + B2 𝐂,  A + B2 𝐃 C2;  𝐀,  Y A + 𝐁 C2],
    B(v) = [B1 + B2 𝐃 D21;  Y B1 + 𝐁 D21],   C(v) = [C1 X + D12 𝐂,  C1 + D12 𝐃 C2],   D(v) = D11 + D12 𝐃 D21,

(``B1, D21`` restricted to the channel's inputs, ``C1, D11, D12`` to its outputs), and the specifications

* H∞ (channel ``w∞ → z∞``, ‖T‖∞ < γ):  ``[He A(v), B(v), C(v)ᵀ; B(v)ᵀ, −γI, D(v)ᵀ; C(v), D(v), −γI] < 0``;
* H2 (channel ``w2 → z2``, ‖T‖₂ < ν):  ``[He A(v), B(v); B(v)ᵀ, −I] < 0``, ``[X(v), C(v)ᵀ; C(v), Q] > 0``,
  ``trace Q < ν²``, ``D(v) = 0``;
* pole region (Chilali & Gahinet 1996, see :mod:`hinf_lmi.regions`):  ``L ⊗ X(v) + M ⊗ A(v) + Mᵀ ⊗ A(v)ᵀ < 0``;
* ``X(v) > 0``.

Because all specifications share one Lyapunov matrix, the method is **conservative**: the optimum of the LMI
problem is an upper bound of the true multi-objective optimum (it is exact for a single H∞ or H2 objective
without a region).  With an H2 channel the controller is strictly proper (``𝐃 = 0``), so the H2 channel's
feedthrough ``D11 + D12 DK D21`` vanishes exactly; this restriction is a further source of conservatism.

Full-information form.  When ``D21`` is square and invertible and ``Ã = A − B1 D21⁻¹ C2`` is stable (the
mixed-sensitivity problems of the seed paper: Ã has the poles of G and the weights), the optimal ``Y`` of the
coupled LMIs is unbounded (the states are estimated exactly), which makes them numerically hard.  Then
(``form="auto"``) the specifications are imposed on the *full-information* closed loop ``u = F x + L w``
(``A + B2 F``, ``B1 + B2 L``, ``C1 + D12 F``, ``D11 + D12 L``) with one Lyapunov matrix ``P`` and ``Z = F P``
(Chilali & Gahinet's and SGC's state-feedback LMIs), and the controller is the observer that reconstructs ``w``
exactly, ``ŵ = D21⁻¹ (y − C2 x̂)``: the closed loop ``w → z`` is the full-information one, its other poles are the
eigenvalues of Ã, which must lie in the region (checked; otherwise the SGC form is used).  Otherwise (``"sgc"``)
the general SGC LMIs are solved with ``‖X‖, ‖Y‖ ≤ KAPPA``; where the optimal ``Y`` is unbounded (e.g. SGC's
Example 7, where D21 is square but Ã unstable) this bound makes the result conservative: on Example 7 the pure H2
and H∞ optima are still reproduced (to 1e-6 relative), but the mixed problem "min ν s.t. γ ≤ γ_max" is infeasible
up to γ_max ≈ 60 although the H2-optimal controller itself achieves γ = 24.9.

The products ``𝐃 C2``, ``L S`` and ``cot θ · A(v)`` (parameter–variable–parameter) are carried by auxiliary
variables so that every cvxpy problem is DPP: each problem structure is compiled once (cached) and re-solved
with new numbers.

Numerical conditioning (:func:`scale_plant`): the plant is frequency-scaled (``s = ω0 s̃``; a pole region is mapped
with it, and ``ν`` picks up ``√ω0``), ``u`` and ``y`` are scaled to unit-norm columns/rows, and a diagonal state
coordinate change balances ``[A B; C 0]``.  Two frequency scales are tried (the largest ``|eig A|`` and the
geometric mean of the extreme ones: the seed paper's problem is accurate with the latter, its tuned-weights variant
only with the former) and stage 1 is re-solved once in coordinates centred on its solution (``P = I``, or X and Y
balanced); the best objective wins.

Design procedure: stage 1 solves the optimisation (``gamma_opt``, ``nu_opt``); stage 2 fixes the objective at
``backoff`` times its optimum and maximises the smallest eigenvalue of the Lyapunov matrix (capped at
``T_CAP``), so that the controller reconstruction is well conditioned.  Both stages use a region tightened by
:data:`hinf_lmi.regions.DESIGN_MARGIN` and impose every LMI with the margin ``STRICT``, so that rounding cannot push a
pole out of the region nor a norm above its bound.  The controller is then verified outside the method
(closed-loop stability by ``hinf_lmi.is_stable``, H∞ by ``hinf_lmi.hinf_norm``, H2 by
:func:`hinf_lmi.gramian.h2norm`, poles by :meth:`PoleRegion.contains`).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import control as ct
import cvxpy as cp
import numpy as np

from .errors import DiscreteTimeError, InfeasibleError, InputError, SolverError
from .gramian import h2norm
from .norms import hinf_norm, is_stable
from .plant import PlantBlocks, split_plant
from .regions import DESIGN_MARGIN, PoleRegion
from .verify import closed_loop

__all__ = [
    "OBJECTIVES",
    "VERIFY_RTOL",
    "MultiObjectiveDesign",
    "ScaledPlant",
    "clear_compiled_cache",
    "h2hinfsyn",
    "hinfsyn_region",
    "multiobjective_lmi",
    "scale_plant",
    "split_generalized_plant",
]

#: Relative slack between an achieved norm and its LMI bound (the acceptance bound of the specification).
VERIFY_RTOL = 1e-6
#: Bound on ‖X‖ and ‖Y‖ in the scaled coordinates (keeps the solver away from unbounded optimal Lyapunov matrices).
KAPPA = 1e4
#: Strictness margin of every LMI (absolute, in the scaled coordinates where the data are O(1)).
STRICT = 1e-7
#: Cap on the smallest eigenvalue of X(v) that stage 2 maximises (then X, Y need not grow further).
T_CAP = 1.0
#: Clarabel tolerances (gap and feasibility).
SOLVER_TOL = 1e-8
#: Print Clarabel's iteration log (debugging aid).
VERBOSE = False
#: Re-solves of stage 1 in coordinates centred on the previous solution (an LMI solution with a badly conditioned
#: Lyapunov matrix loses accuracy); stop when the objective improves by less than RECENTER_GAIN (relative).
RECENTER_MAX = 1
RECENTER_GAIN = 1e-6
#: Largest condition number of D21 for the full-information form.
FI_COND_MAX = 1e8
#: Forms of the LMI problem: "sgc" (SGC change of variables), "fi" (full information + exact observer), "auto".
FORMS = ("auto", "sgc", "fi")
#: Clarabel tolerance of the screening solves that pick the frequency scale (the winner is re-solved at SOLVER_TOL
#: by the recentring step) and of stage 2 (a feasibility problem with the objective capped at backoff × optimum).
SCREEN_TOL = 1e-6
STAGE2_TOL = 1e-7
#: A solve that fails numerically is retried once with this tolerance (the design is verified either way).
RETRY_TOL = 1e-6
#: Objectives of :func:`h2hinfsyn`.
OBJECTIVES = ("min_gamma", "min_nu", "weighted")


# ----------------------------------------------------------------------------------------------------------
# plant data
# ----------------------------------------------------------------------------------------------------------
def _is_int(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


def split_generalized_plant(P: Any, nmeas: int, ncon: int) -> PlantBlocks:
    """Validate a continuous-time generalized plant and split it into its blocks.

    Raises
    ------
    InputError
        ``P`` is not a state-space/transfer-function model, has non-finite entries, or ``nmeas``/``ncon`` are not
        integers leaving at least one exogenous input and one performance output.
    DiscreteTimeError
        ``P`` is discrete-time.
    """
    if isinstance(P, ct.TransferFunction):
        P = ct.ss(P)
    if not isinstance(P, ct.StateSpace):
        raise InputError(f"P is a {type(P).__name__}, not a control.StateSpace: give the generalized plant")
    if ct.isdtime(P, strict=True):
        raise DiscreteTimeError("P is discrete-time; the multi-objective LMIs here are for continuous time")
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (P.A, P.B, P.C, P.D))
    n = P.nstates
    A, B, C, D = A.reshape(n, n), B.reshape(n, P.ninputs), C.reshape(P.noutputs, n), D.reshape(P.noutputs, P.ninputs)
    if not all(np.all(np.isfinite(M)) for M in (A, B, C, D)):
        raise InputError("P has non-finite (NaN/inf) entries in A, B, C or D")
    for name, v, total in (("nmeas", nmeas, P.noutputs), ("ncon", ncon, P.ninputs)):
        if not _is_int(v) or not 1 <= v < total:
            kind = "outputs" if name == "nmeas" else "inputs"
            raise InputError(f"{name}={v!r} is invalid: it must be an integer in [1, {total - 1}] (P has {total} "
                             f"{kind}, and at least one must be left for w/z)")
    return split_plant(ct.ss(A, B, C, D), nmeas, ncon)


def _channel(channel: Any, name: str, nw: int, nz: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Normalise ``(w_idx, z_idx)``: each an int, a slice or a sequence of ints, all in range."""
    if not isinstance(channel, (tuple, list)) or len(channel) != 2:
        raise InputError(f"{name}={channel!r} is not a pair (w_idx, z_idx) of input and output indices")
    out = []
    for idx, kind, size in ((channel[0], "w", nw), (channel[1], "z", nz)):
        if isinstance(idx, slice):
            sel = tuple(range(size))[idx]
        elif _is_int(idx):
            sel = (int(idx),)
        elif isinstance(idx, (tuple, list, range, np.ndarray)) and all(_is_int(i) for i in idx):
            sel = tuple(int(i) for i in idx)
        else:
            raise InputError(f"{name} {kind} index {idx!r} is not an int, a slice or a sequence of ints")
        if not sel:
            raise InputError(f"{name} selects no {kind} signal: give at least one index")
        bad = [i for i in sel if not 0 <= i < size]
        if bad:
            raise InputError(f"{name} {kind} index {bad[0]} is out of range: the plant has {size} "
                             f"{'exogenous inputs' if kind == 'w' else 'performance outputs'} (indices 0..{size - 1})")
        if len(set(sel)) != len(sel):
            raise InputError(f"{name} {kind} indices {sel} repeat a signal")
        out.append(sel)
    return out[0], out[1]


# ----------------------------------------------------------------------------------------------------------
# scaling
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ScaledPlant:
    """A plant in well-conditioned coordinates: ``s = omega0·s̃``, ``x = diag(t) x̃``, ``u = diag(su) ũ``,
    ``y = diag(sy) ỹ``.  ``data`` holds the scaled blocks (with ``D22`` scaled as well)."""

    data: PlantBlocks
    omega0: float
    t: np.ndarray
    su: np.ndarray
    sy: np.ndarray


def _pow2(x: np.ndarray) -> np.ndarray:
    return np.exp2(np.round(np.log2(x)))


def scale_plant(p: PlantBlocks, omega0: float | None = None) -> ScaledPlant:
    """Frequency, input/output and diagonal state scaling of a plant (see the module docstring).

    ``omega0`` defaults to the largest ``|eig(A)|`` rounded to a power of 2 (the scaled poles then lie in the unit
    disk; on the seed paper's problems this scale, not the geometric mean of the poles, lets the bounded Lyapunov
    matrices reach the optimum).
    """
    n = p.A.shape[0]
    if omega0 is None:
        mags = np.abs(np.linalg.eigvals(p.A)) if n else np.zeros(0)
        mags = mags[mags > 1e-12 * max(1.0, mags.max(initial=0.0))]
        omega0 = float(_pow2(mags.max())) if mags.size else 1.0
    A, B1, B2 = p.A / omega0, p.B1 / omega0, p.B2 / omega0
    C1, C2, D11, D12, D21, D22 = p.C1, p.C2, p.D11, p.D12, p.D21, p.D22
    cn = np.linalg.norm(np.vstack([B2, D12]), axis=0)
    su = _pow2(1.0 / np.where(cn > 0, cn, 1.0))
    rn = np.linalg.norm(np.hstack([C2, D21]), axis=1)
    sy = _pow2(np.where(rn > 0, rn, 1.0))
    B2, D12, D22 = B2 * su, D12 * su, D22 * su / sy[:, None]
    C2, D21 = C2 / sy[:, None], D21 / sy[:, None]
    # diagonal state scaling (Osborne-style on [A B; C 0], states only)
    t = np.ones(n)
    Bf, Cf = np.hstack([B1, B2]), np.vstack([C1, C2])
    for _ in range(30):
        At = A * (1 / t)[:, None] * t[None, :]
        Bt, Ct = Bf / t[:, None], Cf * t[None, :]
        off = At - np.diag(np.diag(At))
        rows = np.sqrt(np.sum(off ** 2, axis=1) + np.sum(Bt ** 2, axis=1))
        cols = np.sqrt(np.sum(off ** 2, axis=0) + np.sum(Ct ** 2, axis=0))
        ok = (rows > 0) & (cols > 0)
        f = np.ones(n)
        f[ok] = _pow2(np.sqrt(rows[ok] / cols[ok]))
        if np.all(f == 1.0):
            break
        t = t * f
    Ti, T = (1 / t), t
    A = A * Ti[:, None] * T[None, :]
    B1, B2 = B1 * Ti[:, None], B2 * Ti[:, None]
    C1, C2 = C1 * T[None, :], C2 * T[None, :]
    data = PlantBlocks(A=A, B1=B1, B2=B2, C1=C1, C2=C2, D11=D11, D12=D12, D21=D21, D22=D22)
    return ScaledPlant(data=data, omega0=float(omega0), t=t, su=su, sy=sy)


def _unscale_controller(sp: ScaledPlant, Kt: tuple) -> tuple:
    """Controller of the scaled plant (with its D22) → controller of the original plant."""
    AK, BK, CK, DK = Kt
    w0 = sp.omega0
    return (w0 * AK, w0 * BK / sp.sy[None, :], sp.su[:, None] * CK, sp.su[:, None] * DK / sp.sy[None, :])


def _d22_loop(Kt: tuple, D22: np.ndarray) -> tuple:
    """Controller for ``y`` from the controller ``K̃`` designed for ``ỹ = y − D22 u`` (plant with D22 = 0)."""
    AK, BK, CK, DK = Kt
    if not np.any(D22):
        return Kt
    E = np.eye(DK.shape[0]) + DK @ D22
    if np.linalg.cond(E) > 1e12:
        raise SolverError("the designed controller makes the loop ill-posed with D22 (I + DK·D22 is singular)")
    Ei = np.linalg.inv(E)
    CKn, DKn = Ei @ CK, Ei @ DK
    return (AK - BK @ D22 @ CKn, BK - BK @ D22 @ DKn, CKn, DKn)


# ----------------------------------------------------------------------------------------------------------
# the LMI problem (compiled once per structure)
# ----------------------------------------------------------------------------------------------------------
def _sym(M):
    return 0.5 * (M + M.T)


@dataclass
class _Compiled:
    problem: cp.Problem
    params: dict
    vars: dict


def _region_structure(region: PoleRegion | None) -> tuple[bool, bool, bool]:
    if region is None:
        return (False, False, False)
    return (region.alpha is not None, region.radius is not None, region.damping is not None)


@lru_cache(maxsize=64)
def _build(n: int, nw: int, nu: int, nz: int, ny: int, hinf: tuple | None, h2: tuple | None,
           region: tuple[bool, bool, bool], caps: tuple[bool, bool], stage: int) -> _Compiled:
    """cvxpy problem for one structure; ``hinf``/``h2`` are ``(len w_idx, len z_idx)`` or None."""
    P = {k: cp.Parameter(s, name=k) for k, s in (("A", (n, n)), ("B2", (n, nu)), ("C2", (ny, n)))}
    X = cp.Variable((n, n), symmetric=True, name="X")
    Y = cp.Variable((n, n), symmetric=True, name="Y")
    Ah = cp.Variable((n, n), name="Ahat")
    Bh = cp.Variable((n, ny), name="Bhat")
    Ch = cp.Variable((nu, n), name="Chat")
    Dh = cp.Variable((nu, ny), name="Dhat")
    eps = cp.Parameter(nonneg=True, name="eps")
    kappa = cp.Parameter(pos=True, name="kappa")
    In, I2n = np.eye(n), np.eye(2 * n)
    A, B2, C2 = P["A"], P["B2"], P["C2"]
    Wx = cp.Variable((nu, n), name="Wx")  # = Dhat C2
    cons = [Wx == Dh @ C2]
    Av = cp.bmat([[A @ X + B2 @ Ch, A + B2 @ Wx], [Ah, Y @ A + Bh @ C2]])
    HeA = Av + Av.T
    Xv = cp.bmat([[X, In], [In, Y]])
    cons += [_sym(Xv) >> eps * I2n, X << kappa * In, Y << kappa * In]
    V = {"X": X, "Y": Y, "Ah": Ah, "Bh": Bh, "Ch": Ch, "Dh": Dh}
    objective_terms = []

    def channel_blocks(tag: str, mw: int, mz: int):
        B1 = cp.Parameter((n, mw), name=f"B1_{tag}")
        D21 = cp.Parameter((ny, mw), name=f"D21_{tag}")
        C1 = cp.Parameter((mz, n), name=f"C1_{tag}")
        D12 = cp.Parameter((mz, nu), name=f"D12_{tag}")
        D11 = cp.Parameter((mz, mw), name=f"D11_{tag}")
        Ww = cp.Variable((nu, mw), name=f"Ww_{tag}")  # = Dhat D21
        P.update({f"B1_{tag}": B1, f"D21_{tag}": D21, f"C1_{tag}": C1, f"D12_{tag}": D12, f"D11_{tag}": D11})
        cons.append(Ww == Dh @ D21)
        Bv = cp.vstack([B1 + B2 @ Ww, Y @ B1 + Bh @ D21])
        Cv = cp.hstack([C1 @ X + D12 @ Ch, C1 + D12 @ Wx])
        Dv = D11 + D12 @ Ww
        return Bv, Cv, Dv

    cg = cp.Parameter(nonneg=True, name="c_gamma")
    cq = cp.Parameter(nonneg=True, name="c_q")
    P["c_gamma"], P["c_q"] = cg, cq
    if hinf is not None:
        mw, mz = hinf
        Bv, Cv, Dv = channel_blocks("inf", mw, mz)
        g = cp.Variable(nonneg=True, name="gamma")
        M = cp.bmat([[HeA, Bv, Cv.T], [Bv.T, -g * np.eye(mw), Dv.T], [Cv, Dv, -g * np.eye(mz)]])
        cons.append(_sym(M) << -eps * np.eye(2 * n + mw + mz))
        if caps[0]:
            P["gamma_cap"] = cp.Parameter(pos=True, name="gamma_cap")
            cons.append(g <= P["gamma_cap"])
        V["gamma"] = g
        objective_terms.append(cg * g)
    if h2 is not None:
        mw, mz = h2
        Bv, Cv, _ = channel_blocks("2", mw, mz)
        Q = cp.Variable((mz, mz), symmetric=True, name="Q")
        M1 = cp.bmat([[HeA, Bv], [Bv.T, -np.eye(mw)]])
        M2 = cp.bmat([[Xv, Cv.T], [Cv, Q]])
        # DK = 0 on an H2 design: D(v) = D11 = 0 holds exactly (not only to the solver's tolerance)
        cons += [_sym(M1) << -eps * np.eye(2 * n + mw), _sym(M2) >> eps * np.eye(2 * n + mz), Dh == 0]
        if caps[1]:
            P["q_cap"] = cp.Parameter(pos=True, name="q_cap")
            cons.append(cp.trace(Q) <= P["q_cap"])
        V["Q"] = Q
        objective_terms.append(cq * cp.trace(Q))
    _region_lmis(cons, P, region, Xv, Av, HeA, eps, 2 * n)
    P["eps"], P["kappa"] = eps, kappa
    return _finish(cons, P, V, objective_terms, Xv, 2 * n, stage)


@lru_cache(maxsize=64)
def _build_fi(n: int, nw: int, nu: int, hinf: tuple | None, h2: tuple | None, region: tuple[bool, bool, bool],
              caps: tuple[bool, bool], stage: int) -> _Compiled:
    """Full-information form (D21 square invertible, Ã = A − B1 D21⁻¹ C2 in the region): ``u = F x + L w``.

    Closed loop ``A + B2 F``, ``B1 + B2 L``, ``C1 + D12 F``, ``D11 + D12 L``; with ``P > 0`` and ``Z = F P`` the
    specifications are LMIs in ``(P, Z, L)`` (controllability form: ``Acl P + P Aclᵀ``).  ``L = 0`` with an H2
    channel (its feedthrough must vanish).
    """
    Pm = {k: cp.Parameter(s, name=k) for k, s in (("A", (n, n)), ("B2", (n, nu)))}
    A, B2 = Pm["A"], Pm["B2"]
    Pv = cp.Variable((n, n), symmetric=True, name="P")
    Z = cp.Variable((nu, n), name="Z")
    Lw = cp.Variable((nu, nw), name="L")
    eps = cp.Parameter(nonneg=True, name="eps")
    kappa = cp.Parameter(pos=True, name="kappa")
    In = np.eye(n)
    Av = A @ Pv + B2 @ Z
    HeA = Av + Av.T
    cons = [Pv >> eps * In, Pv << kappa * In]
    V = {"P": Pv, "Z": Z, "L": Lw}
    terms = []
    cg = cp.Parameter(nonneg=True, name="c_gamma")
    cq = cp.Parameter(nonneg=True, name="c_q")
    Pm["c_gamma"], Pm["c_q"] = cg, cq

    def blocks(tag: str, mw: int, mz: int):
        B1 = cp.Parameter((n, mw), name=f"B1_{tag}")
        C1 = cp.Parameter((mz, n), name=f"C1_{tag}")
        D12 = cp.Parameter((mz, nu), name=f"D12_{tag}")
        D11 = cp.Parameter((mz, mw), name=f"D11_{tag}")
        S = cp.Parameter((nw, mw), name=f"Sel_{tag}")  # selects the channel's columns of L
        Pm.update({f"B1_{tag}": B1, f"C1_{tag}": C1, f"D12_{tag}": D12, f"D11_{tag}": D11, f"Sel_{tag}": S})
        Lc = cp.Variable((nu, mw), name=f"L_{tag}")  # = L S, a variable so that B2 Lc stays DPP
        cons.append(Lc == Lw @ S)
        return B1 + B2 @ Lc, C1 @ Pv + D12 @ Z, D11 + D12 @ Lc

    if h2 is not None:
        cons.append(Lw == 0)
    if hinf is not None:
        mw, mz = hinf
        Bv, Cv, Dv = blocks("inf", mw, mz)
        g = cp.Variable(nonneg=True, name="gamma")
        M = cp.bmat([[HeA, Bv, Cv.T], [Bv.T, -g * np.eye(mw), Dv.T], [Cv, Dv, -g * np.eye(mz)]])
        cons.append(_sym(M) << -eps * np.eye(n + mw + mz))
        if caps[0]:
            Pm["gamma_cap"] = cp.Parameter(pos=True, name="gamma_cap")
            cons.append(g <= Pm["gamma_cap"])
        V["gamma"] = g
        terms.append(cg * g)
    if h2 is not None:
        mw, mz = h2
        Bv, Cv, _ = blocks("2", mw, mz)
        Q = cp.Variable((mz, mz), symmetric=True, name="Q")
        M1 = cp.bmat([[HeA, Bv], [Bv.T, -np.eye(mw)]])
        M2 = cp.bmat([[Pv, Cv.T], [Cv, Q]])
        cons += [_sym(M1) << -eps * np.eye(n + mw), _sym(M2) >> eps * np.eye(n + mz)]
        if caps[1]:
            Pm["q_cap"] = cp.Parameter(pos=True, name="q_cap")
            cons.append(cp.trace(Q) <= Pm["q_cap"])
        V["Q"] = Q
        terms.append(cq * cp.trace(Q))
    _region_lmis(cons, Pm, region, Pv, Av, HeA, eps, n)
    Pm["eps"], Pm["kappa"] = eps, kappa
    return _finish(cons, Pm, V, terms, Pv, n, stage)


def _region_lmis(cons: list, Pm: dict, region: tuple[bool, bool, bool], Xv, Av, HeA, eps, m: int) -> None:
    """Chilali–Gahinet region LMIs ``L ⊗ Xv + M ⊗ Av + Mᵀ ⊗ Avᵀ < 0`` for the present elementary regions."""
    has_alpha, has_disk, has_sector = region
    if has_alpha:
        Pm["two_alpha"] = cp.Parameter(nonneg=True, name="two_alpha")
        cons.append(_sym(Pm["two_alpha"] * Xv + HeA) << -eps * np.eye(m))
    if has_disk:
        r = Pm["radius"] = cp.Parameter(pos=True, name="radius")
        q = Pm["center"] = cp.Parameter(name="center")
        Md = cp.bmat([[-r * Xv, q * Xv + Av], [q * Xv + Av.T, -r * Xv]])
        cons.append(_sym(Md) << -eps * np.eye(2 * m))
    if has_sector:
        # divided by sin θ > 0; Av is parameter-dependent, so a variable copy keeps cot θ · Av DPP
        ct_ = Pm["cot_theta"] = cp.Parameter(nonneg=True, name="cot_theta")
        Aaux = cp.Variable(Av.shape, name="A_copy")
        cons.append(Aaux == Av)
        Ms = cp.bmat([[HeA, ct_ * (Aaux - Aaux.T)], [ct_ * (Aaux.T - Aaux), HeA]])
        cons.append(_sym(Ms) << -eps * np.eye(2 * m))


def _finish(cons: list, Pm: dict, V: dict, terms: list, Xv, m: int, stage: int) -> _Compiled:
    """Stage 1: minimise the objective; stage 2: objective capped, maximise ``t`` with ``Xv ≥ t I``, ``t ≤ t_cap``."""
    obj_expr = sum(terms) if terms else cp.Constant(0.0)
    if stage == 1:
        prob = cp.Problem(cp.Minimize(obj_expr), cons)
    else:
        Pm["objective_cap"] = cp.Parameter(pos=True, name="objective_cap")
        Pm["t_cap"] = cp.Parameter(pos=True, name="t_cap")
        t = cp.Variable(name="t")
        cons = cons + [obj_expr <= Pm["objective_cap"], _sym(Xv) >> t * np.eye(m), t <= Pm["t_cap"]]
        prob = cp.Problem(cp.Maximize(t), cons)
        V["t"] = t
    if not prob.is_dpp():  # pragma: no cover - a formulation error, not a user error
        raise SolverError("internal: the LMI problem is not DPP (it would be recompiled at every solve)")
    return _Compiled(problem=prob, params=Pm, vars=V)


def clear_compiled_cache() -> None:
    """Forget the compiled cvxpy problems (the next design compiles afresh; for timing a cold start)."""
    _build.cache_clear()
    _build_fi.cache_clear()


def _solve(comp: _Compiled, tol: float = SOLVER_TOL) -> dict:
    prob = comp.problem
    try:
        with warnings.catch_warnings():
            # cvxpy warns on "optimal_inaccurate"; the status is handled below and every design is verified
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=cp.CLARABEL, verbose=VERBOSE, tol_gap_abs=tol, tol_gap_rel=tol, tol_feas=tol,
                       max_iter=200)
    except cp.error.SolverError as exc:
        if tol < RETRY_TOL:
            return _solve(comp, RETRY_TOL)
        raise SolverError(f"Clarabel failed on the multi-objective LMI problem: {exc}") from None
    st = prob.status
    if st not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE, cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE) and tol < RETRY_TOL:
        return _solve(comp, RETRY_TOL)
    if st in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        raise InfeasibleError("the multi-objective LMI problem is infeasible: no controller meets all "
                              "specifications with a common Lyapunov matrix (loosen the region or the bounds)")
    if st not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise SolverError(f"Clarabel returned status {st!r} on the multi-objective LMI problem")
    out = {k: (None if v.value is None else np.array(v.value, dtype=float)) for k, v in comp.vars.items()}
    out["status"] = st
    stats = prob.solver_stats
    out["iterations"] = int(stats.num_iters) if stats is not None and stats.num_iters is not None else -1
    out["solve_time"] = float(stats.solve_time) if stats is not None and stats.solve_time is not None else math.nan
    return out


def _set_params(comp: _Compiled, d: PlantBlocks, hinf, h2, region: PoleRegion | None, values: dict) -> None:
    P = comp.params
    P["A"].value, P["B2"].value = d.A, d.B2
    if "C2" in P:
        P["C2"].value = d.C2
    for tag, ch in (("inf", hinf), ("2", h2)):
        if ch is None:
            continue
        wi, zi = list(ch[0]), list(ch[1])
        P[f"B1_{tag}"].value = d.B1[:, wi]
        if f"D21_{tag}" in P:
            P[f"D21_{tag}"].value = d.D21[:, wi]
        if f"Sel_{tag}" in P:
            P[f"Sel_{tag}"].value = np.eye(d.B1.shape[1])[:, wi]
        P[f"C1_{tag}"].value = d.C1[zi]
        P[f"D12_{tag}"].value = d.D12[zi]
        P[f"D11_{tag}"].value = d.D11[np.ix_(zi, wi)]
    if region is not None:
        if region.alpha is not None:
            P["two_alpha"].value = 2 * region.alpha
        if region.radius is not None:
            P["radius"].value, P["center"].value = region.radius, region.center
        if region.damping is not None:
            P["cot_theta"].value = 1.0 / math.tan(region.theta)
    for k, v in values.items():
        if k in P:
            P[k].value = v


def _reconstruct(d: PlantBlocks, sol: dict) -> tuple:
    """Controller ``(AK, BK, CK, DK)`` from the LMI variables (SGC eq. 27 inverted, M, N from an SVD)."""
    X, Y, Ah, Bh, Ch, DK = (sol[k] for k in ("X", "Y", "Ah", "Bh", "Ch", "Dh"))
    X, Y = _sym(X), _sym(Y)
    n = X.shape[0]
    U, s, Vt = np.linalg.svd(np.eye(n) - X @ Y)
    if s[-1] <= 1e-13 * max(1.0, s[0]):
        raise SolverError("I − X·Y is singular: the LMI solution gives no controller (try a larger backoff)")
    M = U * np.sqrt(s)[None, :]  # M Nᵀ = I − X Y
    N = Vt.T * np.sqrt(s)[None, :]
    A, B2, C2 = d.A, d.B2, d.C2
    CK = np.linalg.solve(M, (Ch - DK @ C2 @ X).T).T  # (Ch − DK C2 X) M^{-T}
    BK = np.linalg.solve(N, Bh - Y @ B2 @ DK)
    inner = Ah - N @ BK @ C2 @ X - Y @ B2 @ CK @ M.T - Y @ (A + B2 @ DK @ C2) @ X
    AK = np.linalg.solve(M, np.linalg.solve(N, inner).T).T
    return AK, BK, CK, DK, float(s[0] / s[-1])


def _reconstruct_fi(d: PlantBlocks, sol: dict) -> tuple:
    """Observer-based controller realising the full-information gain ``u = F x + L w`` exactly.

    ``ŵ = D21⁻¹ (y − C2 x̂)``, ``x̂' = A x̂ + B1 ŵ + B2 u``, ``u = F x̂ + L ŵ``: the estimation error obeys
    ``ė = Ã e`` and is not excited by w, so the closed loop w → z is the full-information one.
    """
    Pv, Z, L = _sym(sol["P"]), sol["Z"], sol["L"]
    F = np.linalg.solve(Pv, Z.T).T
    Di = np.linalg.inv(d.D21)
    LD = L @ Di
    CK = F - LD @ d.C2
    DK = LD
    BK = (d.B1 + d.B2 @ L) @ Di
    AK = d.A - d.B1 @ Di @ d.C2 + d.B2 @ CK
    return AK, BK, CK, DK, float(np.linalg.cond(Pv))


def _centring_transform(sol: dict, fi: bool) -> np.ndarray | None:
    """State transformation ``x = T x̃`` in which the stage-1 Lyapunov matrices are centred.

    Full information: ``P = T Tᵀ`` (then ``P̃ = I``).  SGC: the balancing transformation of ``(X, Y)``,
    ``T⁻¹ X T⁻ᵀ = Tᵀ Y T = Σ`` (Cholesky ``X = R Rᵀ``, ``Rᵀ Y R = U Σ² Uᵀ``, ``T = R U Σ^{-1/2}``).
    """
    try:
        if fi:
            return np.linalg.cholesky(_sym(sol["P"]))
        R = np.linalg.cholesky(_sym(sol["X"]))
        w, U = np.linalg.eigh(_sym(R.T @ sol["Y"] @ R))
        if w.min() <= 0:
            return None
        return R @ U / np.sqrt(np.sqrt(w))[None, :]
    except np.linalg.LinAlgError:
        return None


def _transform_states(d: PlantBlocks, T: np.ndarray) -> PlantBlocks:
    """The plant in the coordinates ``x = T x̃``."""
    Ti = np.linalg.inv(T)
    return PlantBlocks(A=Ti @ d.A @ T, B1=Ti @ d.B1, B2=Ti @ d.B2, C1=d.C1 @ T, C2=d.C2 @ T, D11=d.D11, D12=d.D12,
                     D21=d.D21, D22=d.D22)


def _fi_applicable(d: PlantBlocks, region: PoleRegion | None) -> tuple[bool, str]:
    """Whether the full-information form is exact: D21 square and invertible, Ã stable and in the region."""
    ny, nw = d.D21.shape
    if ny != nw:
        return False, f"D21 is {ny}x{nw} (not square)"
    if np.linalg.cond(d.D21) > FI_COND_MAX:
        return False, "D21 is (nearly) singular"
    At = d.A - d.B1 @ np.linalg.solve(d.D21, d.C2)
    ev = np.linalg.eigvals(At) if At.size else np.zeros(0)
    if ev.size and not is_stable(At):
        return False, "A − B1·D21⁻¹·C2 is not stable"
    if region is not None and not region.contains(ev):
        return False, "an eigenvalue of A − B1·D21⁻¹·C2 lies outside the design region"
    return True, "D21 invertible and A − B1·D21⁻¹·C2 stable (in the region)"


# ----------------------------------------------------------------------------------------------------------
# result
# ----------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MultiObjectiveDesign:
    """A multi-objective (H∞ / H2 / pole region) design, verified outside the LMI method.

    Attributes
    ----------
    K : control.StateSpace
        The controller, ``u = K y``.
    gamma_opt, nu_opt : float
        Stage-1 optimum of the LMI problem (``nan`` for a channel that is absent).  For ``min_nu`` (``min_gamma``)
        the optimum of the other quantity is its value at the optimum.
    gamma_bound, nu_bound : float
        The LMI bounds the controller was designed for (stage 2): ``‖T∞‖∞ < gamma_bound``, ``‖T2‖₂ < nu_bound``.
    gamma, nu : float
        Achieved values: ``hinf_lmi.hinf_norm`` of the H∞ channel, :func:`hinf_lmi.gramian.h2norm` of the H2 channel.
    closed_loop : control.StateSpace
        The whole closed loop ``w → z``.
    poles : numpy.ndarray
        Closed-loop poles.
    poles_in_region : bool
        ``region.contains(poles)`` (True without a region).
    stable : bool
        ``hinf_lmi.is_stable(closed_loop)``.
    status : str
        ``"ok"`` only when stable, every achieved value ≤ its bound·(1 + VERIFY_RTOL) and the poles are in the region;
        otherwise ``"unstable"``, ``"bound_violated"`` or ``"poles_outside_region"``.
    region : PoleRegion or None
    objective : str
    diagnostics : dict
        ``form`` ("fi" or "sgc") and ``form_reason``, ``design_region`` (the tightened region), ``stage1`` (per
        frequency scale tried: objectives before/after recentring, status, iterations), the chosen scaling
        (``omega0``, ``state_scaling``, ``u_scaling``, ``y_scaling``), ``stage2`` (status, ``t``, or the error that
        made the design fall back to the stage-1 solution), ``cond_P`` or ``cond_I_minus_XY`` (reconstruction),
        and ``verification`` (why the status is not "ok").
    timings : dict
        ``setup`` (scaling and parameters), ``solve`` (both cvxpy/Clarabel stages), ``verify``, ``total`` seconds.
    """

    K: ct.StateSpace
    gamma_opt: float
    nu_opt: float
    gamma_bound: float
    nu_bound: float
    gamma: float
    nu: float
    closed_loop: ct.StateSpace
    poles: np.ndarray
    poles_in_region: bool
    stable: bool
    status: str
    region: PoleRegion | None = None
    objective: str = "min_gamma"
    diagnostics: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when the design passed verification."""
        return self.status == "ok"


def _subsystem(cl: ct.StateSpace, ch: tuple) -> ct.StateSpace:
    wi, zi = list(ch[0]), list(ch[1])
    return ct.ss(cl.A, np.asarray(cl.B)[:, wi], np.asarray(cl.C)[zi], np.asarray(cl.D)[np.ix_(zi, wi)])


def _positive(v: Any, name: str, *, allow_none: bool = True) -> float | None:
    if v is None and allow_none:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v) \
            or v <= 0:
        raise InputError(f"{name}={v!r} must be a finite positive number")
    return float(v)


def multiobjective_lmi(P: Any, nmeas: int, ncon: int, *, hinf_channel: Any = None, h2_channel: Any = None,
                       region: PoleRegion | None = None, objective: str | None = None,
                       weights: tuple[float, float] = (1.0, 1.0), gamma_max: float | None = None,
                       nu_max: float | None = None, backoff: float = 1.01, form: str = "auto",
                       omega0: float | None = None, recentre: int = RECENTER_MAX) -> MultiObjectiveDesign:
    """The common engine of :func:`h2hinfsyn`, :func:`hinfsyn_region` and ``h2syn(method="lmi")``.

    See :func:`h2hinfsyn` for the parameters; ``omega0`` overrides the frequency scale of :func:`scale_plant`
    (default: the better of the largest |eig(A)| and the geometric mean of the extreme ones), ``recentre`` is the
    number of stage-1 re-solves in centred coordinates (0 for speed).
    """
    t0 = time.perf_counter()
    data = split_generalized_plant(P, nmeas, ncon)
    if isinstance(P, ct.TransferFunction):
        P = ct.ss(P)
    n, nw, nu, nz, ny = data.dims
    if hinf_channel is None and h2_channel is None:
        raise InputError("no objective: give hinf_channel and/or h2_channel")
    hinf = None if hinf_channel is None else _channel(hinf_channel, "hinf_channel", nw, nz)
    h2 = None if h2_channel is None else _channel(h2_channel, "h2_channel", nw, nz)
    if region is not None and not isinstance(region, PoleRegion):
        raise InputError(f"region is a {type(region).__name__}, not a PoleRegion (or None)")
    if h2 is not None:
        D11 = data.D11[np.ix_(list(h2[1]), list(h2[0]))]
        if np.any(D11 != 0):
            i, j = np.argwhere(D11 != 0)[0]
            raise InputError(f"h2_channel has a direct feedthrough D11[z{h2[1][i]}, w{h2[0][j]}] = "
                             f"{D11[i, j]:g}: its H2 norm is infinite; choose outputs without feedthrough from w "
                             "(or make the weight strictly proper)")
    if objective is None:
        objective = "min_gamma" if hinf is not None else "min_nu"
    if objective not in OBJECTIVES:
        raise InputError(f"objective={objective!r} is unknown: use one of {OBJECTIVES}")
    if objective == "min_gamma" and hinf is None:
        raise InputError("objective='min_gamma' needs hinf_channel")
    if objective == "min_nu" and h2 is None:
        raise InputError("objective='min_nu' needs h2_channel")
    gamma_max = _positive(gamma_max, "gamma_max")
    nu_max = _positive(nu_max, "nu_max")
    if gamma_max is not None and hinf is None:
        raise InputError("gamma_max is given without hinf_channel")
    if nu_max is not None and h2 is None:
        raise InputError("nu_max is given without h2_channel")
    if objective == "weighted":
        if hinf is None or h2 is None:
            raise InputError("objective='weighted' needs both hinf_channel and h2_channel")
        if not isinstance(weights, (tuple, list)) or len(weights) != 2:
            raise InputError(f"weights={weights!r} must be a pair (alpha, beta) of the objective alpha·γ + beta·ν²")
        wa, wb = (_positive(w, "weights entry", allow_none=False) for w in weights)
    if isinstance(backoff, bool) or not isinstance(backoff, (int, float)) or not 1.0 <= backoff <= 2.0:
        raise InputError(f"backoff={backoff!r} must be a number in [1, 2] (the design is at backoff × optimum)")
    if omega0 is not None:
        omega0 = _positive(omega0, "omega0", allow_none=False)
    if not _is_int(recentre) or not 0 <= recentre <= 10:
        raise InputError(f"recentre={recentre!r} must be an integer in [0, 10]")
    if form not in FORMS:
        raise InputError(f"form={form!r} is unknown: use one of {FORMS}")

    key_inf = None if hinf is None else (len(hinf[0]), len(hinf[1]))
    key_2 = None if h2 is None else (len(h2[0]), len(h2[1]))
    slow = _slowest_scale(data.A)
    design_region = None if region is None else region.shrunk(DESIGN_MARGIN, scale=slow)
    cg = {"min_gamma": 1.0, "min_nu": 0.0, "weighted": 0.0 if objective != "weighted" else wa}[objective]
    cq0 = {"min_gamma": 0.0, "min_nu": 1.0, "weighted": 0.0 if objective != "weighted" else wb}[objective]
    caps = (gamma_max is not None, nu_max is not None)
    fi_ok, fi_why = _fi_applicable(data, design_region)
    if form == "fi" and not fi_ok:
        raise InputError(f"form='fi' does not apply: {fi_why}; use form='sgc' or 'auto'")
    use_fi = fi_ok if form == "auto" else form == "fi"
    rstruct = _region_structure(design_region)
    t_setup = time.perf_counter() - t0
    diag: dict = {"design_region": None if design_region is None else design_region.describe(), "backoff": backoff,
                  "form": "fi" if use_fi else "sgc", "form_reason": fi_why}

    def build(stage: int) -> _Compiled:
        if use_fi:
            return _build_fi(n, nw, nu, key_inf, key_2, rstruct, caps, stage)
        return _build(n, nw, nu, nz, ny, key_inf, key_2, rstruct, caps, stage)

    def objective_value(sol: dict, w0: float) -> float:
        """The objective in the original frequency scale: cg·γ + cq0·ν² (ν² = ω0·trace Q)."""
        return (cg * float(sol["gamma"]) if hinf is not None else 0.0) + \
            (cq0 * w0 * float(np.trace(sol["Q"])) if h2 is not None else 0.0)

    t1 = time.perf_counter()
    c1 = build(1)
    candidates = [omega0] if omega0 is not None else _omega0_candidates(data.A)
    best = None
    tried = []
    last_error: Exception | None = None
    for w0c in candidates:
        sp = scale_plant(data, w0c)
        w0 = sp.omega0
        d = sp.data
        sregion = None if design_region is None else design_region.scaled(w0)
        values = {"eps": STRICT, "kappa": KAPPA, "c_gamma": cg, "c_q": cq0 * w0}
        if gamma_max is not None:
            values["gamma_cap"] = gamma_max
        if nu_max is not None:
            values["q_cap"] = nu_max ** 2 / w0
        _set_params(c1, d, hinf, h2, sregion, values)
        try:
            s1 = _solve(c1, SCREEN_TOL if recentre and len(candidates) > 1 else SOLVER_TOL)
        except (SolverError, InfeasibleError) as exc:
            last_error = exc
            tried.append({"omega0": w0, "error": str(exc)})
            continue
        obj = objective_value(s1, w0)
        tried.append({"omega0": w0, "objective": obj, "status": s1["status"], "iterations": s1["iterations"]})
        if best is None or obj < best[0]:
            best = (obj, sp, d, s1, sregion, values)
    if best is None:
        raise last_error if last_error is not None else SolverError("no stage-1 solve succeeded")
    obj, sp, d, s1, sregion, values = best
    # re-solve the winner in coordinates centred on its solution
    _set_params(c1, d, hinf, h2, sregion, values)
    history = [obj]
    screened = bool(recentre and len(candidates) > 1)  # the winner's solve was at SCREEN_TOL only
    for _ in range(recentre):
        T = _centring_transform(s1, use_fi)
        if T is None:
            break
        d_new = _transform_states(d, T)
        _set_params(c1, d_new, hinf, h2, sregion, values)
        try:
            s_new = _solve(c1)
        except (SolverError, InfeasibleError):
            break
        old, new_obj = history[-1], objective_value(s_new, sp.omega0)
        history.append(new_obj)
        if new_obj <= old or screened:
            d, s1 = d_new, s_new
        if screened:
            screened = False
            continue
        if not new_obj < old * (1 - RECENTER_GAIN):
            break
    diag["stage1"] = tried
    diag["recentred_objectives"] = history
    w0 = sp.omega0
    diag.update({"omega0": w0, "state_scaling": sp.t.tolist(), "u_scaling": sp.su.tolist(),
                 "y_scaling": sp.sy.tolist()})
    cq = values["c_q"]
    g_opt = float(s1["gamma"]) if hinf is not None else math.nan
    q_opt = float(np.trace(s1["Q"])) if h2 is not None else math.nan
    nu_opt = math.sqrt(max(q_opt, 0.0) * w0) if h2 is not None else math.nan
    sol = s1
    if backoff > 1.0:
        obj = cg * (g_opt if hinf is not None else 0.0) + cq * (q_opt if h2 is not None else 0.0)
        v2 = dict(values)
        # ν is backed off by `backoff`, so ν² (the objective) by backoff² for min_nu
        v2["objective_cap"] = obj * (backoff ** 2 if objective == "min_nu" else backoff) + 1e-12
        v2["t_cap"] = T_CAP
        c2 = build(2)
        _set_params(c2, d, hinf, h2, sregion, v2)
        try:
            sol = _solve(c2, STAGE2_TOL)
            diag["stage2"] = {"status": sol["status"], "iterations": sol["iterations"], "t": float(sol["t"])}
        except (SolverError, InfeasibleError) as exc:
            diag["stage2"] = {"error": str(exc)}
            sol = s1
    t_solve = time.perf_counter() - t1

    t2 = time.perf_counter()
    if use_fi:
        if h2 is not None:
            sol = dict(sol, L=np.zeros((nu, nw)))  # imposed as L == 0; remove the solver's residue
        AK, BK, CK, DK, cond_m = _reconstruct_fi(d, sol)
        diag["cond_P"] = cond_m
    else:
        if h2 is not None:
            sol = dict(sol, Dh=np.zeros((nu, ny)))  # imposed as Dh == 0; remove the solver's residue
        AK, BK, CK, DK, cond_m = _reconstruct(d, sol)
        diag["cond_I_minus_XY"] = cond_m
    Kt = _unscale_controller(sp, _d22_loop((AK, BK, CK, DK), d.D22))
    K = ct.ss(*Kt)
    g_bound = float(sol["gamma"]) if hinf is not None else math.nan
    nu_bound = math.sqrt(max(float(np.trace(sol["Q"])), 0.0) * w0) if h2 is not None else math.nan
    cl = closed_loop(P, K, nmeas, ncon)
    poles = np.linalg.eigvals(np.asarray(cl.A)) if cl.nstates else np.zeros(0, dtype=complex)
    stable = bool(is_stable(cl))
    gamma = hinf_norm(_subsystem(cl, hinf))[0] if hinf is not None else math.nan
    nu = h2norm(_subsystem(cl, h2)) if h2 is not None else math.nan
    in_region = True if region is None else region.contains(poles)
    failures = []
    if not stable:
        status = "unstable"
    else:
        if hinf is not None and not gamma <= g_bound * (1 + VERIFY_RTOL):
            failures.append(f"H∞ {gamma:.6g} > bound {g_bound:.6g}")
        if h2 is not None and not nu <= nu_bound * (1 + VERIFY_RTOL):
            failures.append(f"H2 {nu:.6g} > bound {nu_bound:.6g}")
        if failures:
            status = "bound_violated"
        elif not in_region:
            status = "poles_outside_region"
            failures.append("closed-loop poles outside the region")
        else:
            status = "ok"
    if failures:
        diag["verification"] = "; ".join(failures)
    t_verify = time.perf_counter() - t2
    timings = {"setup": t_setup, "solve": t_solve, "verify": t_verify, "total": time.perf_counter() - t0}
    return MultiObjectiveDesign(K=K, gamma_opt=g_opt, nu_opt=nu_opt, gamma_bound=g_bound, nu_bound=nu_bound,
                                gamma=float(gamma), nu=float(nu), closed_loop=cl, poles=poles,
                                poles_in_region=bool(in_region), stable=stable, status=status, region=region,
                                objective=objective, diagnostics=diag, timings=timings)


def _omega0_candidates(A: np.ndarray) -> list[float]:
    """Frequency scales tried for stage 1: the largest |eig(A)| and the geometric mean of the largest and smallest
    nonzero |eig(A)| (powers of 2); the better certified objective wins."""
    mags = np.abs(np.linalg.eigvals(A)) if A.size else np.zeros(0)
    mags = mags[mags > 1e-12 * max(1.0, mags.max(initial=0.0))]
    if not mags.size:
        return [1.0]
    out = [float(_pow2(mags.max())), float(_pow2(np.sqrt(mags.max() * mags.min())))]
    return sorted(set(out), key=out.index)


def _slowest_scale(A: np.ndarray) -> float:
    """Smallest nonzero |eigenvalue| of A (1 if none): the scale of the stability margin of a region's shrinking."""
    mags = np.abs(np.linalg.eigvals(A)) if A.size else np.zeros(0)
    mags = mags[mags > 1e-12 * max(1.0, mags.max(initial=0.0))]
    return float(min(1.0, mags.min())) if mags.size else 1.0


# ----------------------------------------------------------------------------------------------------------
# public entry points
# ----------------------------------------------------------------------------------------------------------
def h2hinfsyn(P: Any, nmeas: int, ncon: int, *, hinf_channel: Any = None, h2_channel: Any = None,
              region: PoleRegion | None = None, objective: str | None = None,
              weights: tuple[float, float] = (1.0, 1.0), gamma_max: float | None = None,
              nu_max: float | None = None, backoff: float = 1.01, form: str = "auto") -> MultiObjectiveDesign:
    """Mixed H2/H∞ output-feedback synthesis with a pole region (SGC 1997), MATLAB's ``h2hinfsyn``.

    One common Lyapunov matrix serves all specifications, so the result is **conservative**: the bounds are
    guaranteed, the optimum is only an upper bound of the best achievable trade-off.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]`` (continuous time, ``D22`` allowed).
    nmeas, ncon : int
        Numbers of measurements (last outputs) and controls (last inputs).
    hinf_channel, h2_channel : (w_idx, z_idx) or None
        Indices (int, slice or sequence) into ``w`` and ``z`` of the H∞ and H2 channels.  The H2 channel must have
        no direct feedthrough ``D11`` (its H2 norm would be infinite); the controller then satisfies
        ``D12 DK D21 = 0`` on it.
    region : PoleRegion or None
        Closed-loop pole region.
    objective : {"min_gamma", "min_nu", "weighted"}, optional
        ``"min_gamma"``: minimise γ (subject to ``ν ≤ nu_max`` if given); ``"min_nu"``: minimise ν (subject to
        ``γ ≤ gamma_max`` if given); ``"weighted"``: minimise ``weights[0]·γ + weights[1]·ν²``.  Default:
        ``min_gamma`` when there is an H∞ channel, else ``min_nu``.
    weights : (float, float)
        ``(α, β)`` of the weighted objective.
    gamma_max, nu_max : float, optional
        Hard bounds on γ and ν.
    backoff : float
        The controller is designed with the objective at ``backoff`` × its optimum (ν: ``backoff·ν_opt``); in
        ``[1, 2]``.  ``1`` skips the second (conditioning) stage.

    Returns
    -------
    MultiObjectiveDesign

    Raises
    ------
    InputError
        Bad plant, channel index out of range, H2 channel with feedthrough, inconsistent objective/bounds.
    InfeasibleError
        The LMIs are infeasible (region too tight, bounds too small, or the common-Lyapunov conservatism).
    SolverError
        Clarabel failed.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0, 0], [0, 1.0], [1.0, 0]])
    >>> d = h2hinfsyn(P, 1, 1, hinf_channel=(0, [0, 1]), h2_channel=(0, 0), objective="min_nu", gamma_max=2.0)
    >>> d.status, d.gamma <= d.gamma_bound <= 2.0 * (1 + 1e-6)
    ('ok', True)
    """
    return multiobjective_lmi(P, nmeas, ncon, hinf_channel=hinf_channel, h2_channel=h2_channel, region=region,
                              objective=objective, weights=weights, gamma_max=gamma_max, nu_max=nu_max,
                              backoff=backoff, form=form)


def hinfsyn_region(P: Any, nmeas: int, ncon: int, region: PoleRegion | None = None, *,
                   backoff: float = 1.01, form: str = "auto") -> MultiObjectiveDesign:
    """H∞ synthesis of the whole channel ``w → z`` with closed-loop poles in ``region`` (Chilali & Gahinet 1996).

    Without a region this is the plain H∞ LMI problem in the SGC variables (``gamma_opt`` is then the H∞ optimum up
    to the solver tolerance and the ``KAPPA`` bound on X, Y).

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0, 0], [0, 1.0], [1.0, 0]])
    >>> d = hinfsyn_region(P, 1, 1, PoleRegion(alpha=2.0))
    >>> d.status, bool(max(d.poles.real) < -2)
    ('ok', True)
    """
    split_generalized_plant(P, nmeas, ncon)  # validates P, nmeas and ncon (w and z are then non-empty)
    return multiobjective_lmi(P, nmeas, ncon, hinf_channel=(slice(None), slice(None)), region=region,
                              objective="min_gamma", backoff=backoff, form=form)
