"""Lower bound on the optimal H∞ level from Lagrange multipliers of the projected LMIs — regular or singular plants.

Method
------
Gahinet & Apkarian (1994, "A linear matrix inequality approach to H∞ control", *Int. J. Robust Nonlinear Control*
4, 421–448, Theorem 4.3; :mod:`hinf_lmi.methods.lmi.general`): a controller of order n with ``‖F_l(P, K)‖∞ < γ``
exists iff there are symmetric R, S with

* ``F_R(R, γ) = N_Rᵀ [[AR + RAᵀ, RC1ᵀ, B1], [C1R, −γI, D11], [B1ᵀ, D11ᵀ, −γI]] N_R ≺ 0``,
  ``N_R = diag(N12, I)``, ``N12`` a basis of ``ker [B2ᵀ D12ᵀ]``;
* ``F_S(S, γ) = N_Sᵀ [[AᵀS + SA, SB1, C1ᵀ], [B1ᵀS, −γI, D11ᵀ], [C1, D11, −γI]] N_S ≺ 0``,
  ``N_S = diag(N21, I)``, ``N21`` a basis of ``ker [C2 D21]``;
* ``[[R, I], [I, S]] ⪰ 0``.

No rank condition on D12 or D21 is needed, and γ_opt is the infimum of γ over these inequalities, attained or not.

**Weak duality.**  For multipliers ``Z_R ⪰ 0``, ``Z_S ⪰ 0`` and ``W = [[W11, W12], [W12ᵀ, W22]] ⪰ 0`` the Lagrangian
``γ + tr(Z_R F_R) + tr(Z_S F_S) − tr(W [[R, I], [I, S]])`` is at most γ at every feasible (R, S, γ).  It does not
depend on (R, S, γ) when ``W11 = 𝒲_R(Z_R)``, ``W22 = 𝒲_S(Z_S)`` (the adjoints of the R- and S-linear parts:
``𝒲_R(Z) = M_xx A + Aᵀ M_xx + M_xz C1 + C1ᵀ M_zx`` with ``M = N_R Z N_Rᵀ``, and dually) and
``tr(Z_R G_R) + tr(Z_S G_S) = 1`` (``G = −∂F/∂γ``).  It then equals its constant part, and so

    ``γ_opt ≥ c(Z_R, Z_S) + 2 ‖W11^½ W22^½‖_*``,   ``c = tr(Z_R F_R(0, 0)) + tr(Z_S F_S(0, 0))``,

where the nuclear-norm term is the best ``−2 tr(W12)`` over the W12 that keep W ⪰ 0 (``W12 = −W11^½ K W22^½``,
``‖K‖ ≤ 1``).  So any ``Z_R ⪰ 0``, ``Z_S ⪰ 0`` whose ``𝒲_R(Z_R)`` and ``𝒲_S(Z_S)`` are PSD bound γ_opt from
below, whatever their origin: the equalities hold by construction (W11, W22 are *computed* from Z, the γ-equality
by scaling), only the semidefiniteness of four matrices is to be checked.  The bound is independent of any
controller and of how Z was found (here: Clarabel on the dual SDP).  Strong duality holds (the primal is strictly
feasible for large γ), so the best multipliers reach γ_opt.

**Facial reduction.**  For a singular plant the dual has no strictly feasible point: where D12 has too low a rank
the x-components of ``ker [B2ᵀ D12ᵀ]`` do not span the state space, and for ``v ⊥ range(E_x)`` (``E_x`` the
x-rows of N_R) ``vᵀ 𝒲_R(Z) v = 0`` for every Z.  A PSD W11 then needs ``𝒲_R(Z) v = 0``, i.e. ``E_x Z q = 0`` for
``q = E_xᵀ A v + E_zᵀ C1 v``.  :func:`_face` imposes the sufficient ``Z q = 0``: Z is confined to a face
``Z = U Z' Uᵀ``, which may shrink ``range(E_x U)`` and start over (the recursion of the plant's infinite zero
structure).  Where E_x has a kernel this face may be smaller than needed, which can only lose value.  On the face
𝒲(Z) vanishes on V for *every* symmetric Z' (computed ~1e-18, zero in exact arithmetic) and is checked on its
complement T.  Numbers from an interior-point solver sit on the boundary only to its tolerance
(λ_min(W) ≈ −1e-9); such multipliers are not used as they are: the dual SDP is re-solved with a margin on W
(fractions :data:`MARGINS` of the largest margin the face allows), and where that is still not certified the
solution is blended with each certified multiplier found so far (λ_min is concave), by bisection on the blend
weight.  A margin μ costs about μ·tr([[R, I], [I, S]]) at the primal optimum, which near a singular plant's
unattained infimum is large: the bound stays 1e-5–1e-3 below γ_opt on some plants for that reason.

A multiplier counts only when λ_min of 𝒲 on T exceeds :data:`ROUNDING_FACTOR` × n × u × (its scale), the V-part
of 𝒲 is below that, and Z ⪰ 0 after its eigenvalues below zero (rounding) are clipped.  The result is exact in
exact arithmetic up to those rounding-level quantities; it is not a machine-checked proof.

Where the largest margin on that face is 0 (it is not the minimal face: e.g. R may grow without bound along a
stable direction, which forces 𝒲 to vanish there), the modes that z does not see and that are stable or on the
imaginary axis are cut from Z first (:func:`_stable_unobservable`: for a PSD P on them ``L(P)`` is ⪯ 0, so every
dual feasible Z avoids the stable ones and 𝒲 vanishes on them; on the imaginary-axis ones the cut is sufficient
for that).  If the margin is still 0, the solver's multipliers of ``Z ⪰ 0`` in the largest-margin problem expose
a smaller face (Permenter & Parrilo's facial reduction, "Partial facial reduction", *Math.
Programming* 171 (2018) 1–54): ``λ = 0`` there means ``𝒲*(Y) = −Q`` with Q ⪰ 0, so every dual feasible Z has
``Z Q = 0``.  Their eigenvectors of large eigenvalue are cut from U (:data:`EXPOSE_STEPS`, :data:`EXPOSE_RTOL`)
and the structural reduction resumes from there.  Any face gives a valid bound (the certificate is checked on
it); a wrong rank decision only loses value.  Where no face with a positive margin is found no multiplier
certifies and the bound is −∞ (``details["reason"]`` says so).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np
import scipy.linalg

from ._linalg import sym

__all__ = ["DualBound", "dual_lower_bound"]

#: Singular values of ``[B2; D12]`` (``[C2ᵀ; D21ᵀ]``) above this fraction of the largest count as nonzero.  The rank
#: is decided *high* on purpose: a kernel taken too large would add constraints and bound a harder problem.
KERNEL_RTOL = 1e-13
#: Rank decisions of the facial reduction (range of ``E_x U``, of the constraint vectors q).  Deciding too much as
#: zero only shrinks the face (a weaker but valid bound), the check of 𝒲 on V then rejects what does not vanish.
FACE_RTOL = 1e-10
#: Modes with real part below −STABLE_RTOL·max(1, ‖A‖) count as stable (the unobservable ones are cut from the face).
STABLE_RTOL = 1e-9
#: The face is final when ‖q‖ is below this fraction of ‖A‖ + ‖C1‖.
FACE_STOP = 1e-12
#: A multiplier certifies when λ_min(𝒲|T) exceeds ROUNDING_FACTOR·n·u·scale (scale = ‖N_R U‖²‖Z‖(‖A‖ + ‖C1‖), a
#: bound of the rounding errors of forming 𝒲), and ‖𝒲 V‖ is below that.
ROUNDING_FACTOR = 100.0
#: The dual SDP is re-solved with ``𝒲|T ⪰ m·t0·I`` for m here (t0 the largest margin on the face), in order: the
#: larger margins certify, the smaller ones come closer to the optimum and are blended with the certified ones.
MARGINS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
#: Where the largest margin is 0, at most this many smaller faces are exposed by the multipliers of ``Z ⪰ 0``
#: (their eigenvectors with eigenvalues above EXPOSE_RTOL times the largest entry of both sides' are cut).
EXPOSE_STEPS = 4
EXPOSE_RTOL = 1e-6
#: Bisection steps on the blend weight θ of ``(1 − θ) Z + θ Z0``.
BLEND_STEPS = 40
#: Clarabel's time limit per solve, and the time after which no further margin is tried (s): the bound stays
#: bounded in time on large plants (the margins tried by then still give a valid bound).
TIME_LIMIT = 20.0
TIME_BUDGET = 40.0
#: Unit roundoff of IEEE double precision.
UNIT_ROUNDOFF = 2.0 ** -53
#: Clarabel's tolerances, tighter than its defaults (1e-8): the multipliers are certified only beyond their errors.
SOLVER_OPTIONS = {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-11, "max_iter": 400}


@dataclass(frozen=True)
class DualBound:
    """A lower bound on γ_opt from certified Lagrange multipliers of the projected LMIs.

    Attributes
    ----------
    gamma_lower : float
        ``γ_lower ≤ γ_opt``, or ``-inf`` when no multiplier certifies.
    details : dict
        ``reason``; ``face`` (dimensions of the multiplier faces and of the forced null spaces V of 𝒲_R, 𝒲_S);
        ``exposed`` (the dimensions cut from each side's face at each facial-reduction step);
        ``margin`` (the largest margin t0 of 𝒲 on the face); ``solves`` (status and bound of each SDP tried);
        ``which`` (the multipliers that gave the bound: ``"margin m"``, ``"blend θ"`` or ``"largest margin"``);
        ``time``.
    """

    gamma_lower: float
    details: dict = field(default_factory=dict)


def _complement(M: np.ndarray, n: int, rtol: float) -> np.ndarray:
    """Orthonormal basis of ``range(M)⊥`` in ℝⁿ: the trailing left singular vectors of M.  (``null_space(M.T)``
    spans the same space in another basis; the dual SDP's numbers, not its value, depend on the basis.)"""
    if M.size == 0:
        return np.eye(n)
    u, s, _ = np.linalg.svd(M)
    r = int(np.sum(s > rtol * s[0])) if s.size and s[0] > 0 else 0
    return u[:, r:]


@dataclass(frozen=True)
class _Side:
    """One side's data: the multiplier face ``N U`` (Z = U Z' Uᵀ in N's coordinates), the null space V of 𝒲 and
    its complement T, the constant part F0 and ``G = −∂F/∂γ`` on the face."""

    NU: np.ndarray
    V: np.ndarray
    T: np.ndarray
    F0: np.ndarray
    G: np.ndarray
    A: np.ndarray
    C1: np.ndarray
    steps: int
    #: The face in N's coordinates (NU = N @ U).
    U: np.ndarray

    def w(self, Z):
        """𝒲(U Z Uᵀ) (numpy arrays or cvxpy expressions)."""
        n, p1 = self.A.shape[0], self.C1.shape[0]
        M = self.NU @ Z @ self.NU.T
        Wh = M[:n, :n] @ self.A + M[:n, n:n + p1] @ self.C1
        return Wh + Wh.T


def _stable_unobservable(A: np.ndarray, C1: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the largest A-invariant subspace in ker C1 on which A has no eigenvalue with real part
    above STABLE_RTOL·max(1, ‖A‖) (stable and imaginary-axis modes that C1 does not see)."""
    n = A.shape[0]
    Nk = _complement(C1.T, n, FACE_RTOL)          # ker C1
    for _ in range(n):
        if not Nk.shape[1]:
            return Nk
        M = A @ Nk - Nk @ (Nk.T @ A @ Nk)          # the part of A·ker leaving it
        c = _complement(M.T, Nk.shape[1], FACE_RTOL)
        if c.shape[1] == Nk.shape[1]:
            break
        Nk = Nk @ c
    if not Nk.shape[1]:
        return Nk
    An = Nk.T @ A @ Nk
    lim = STABLE_RTOL * max(1.0, float(np.linalg.norm(A)))
    _T, Zs, k = scipy.linalg.schur(An, output="real", sort=lambda re, im: re <= lim)
    return Nk @ Zs[:, :k]


def _face(A: np.ndarray, B1: np.ndarray, B2: np.ndarray, C1: np.ndarray, D11: np.ndarray,
          D12: np.ndarray, U0: np.ndarray | None = None, unobservable: bool = False) -> _Side:
    """The R side of the plant (the S side is the R side of the transposed plant) on its reduced face, starting
    from the face ``U0`` (N's coordinates; default: all of them), with the stable and imaginary-axis modes that C1
    does not see cut from it first when ``unobservable``."""
    n, p1, m1 = A.shape[0], C1.shape[0], B1.shape[1]
    N12 = _complement(np.vstack([B2, D12]), n + p1, KERNEL_RTOL)
    N = scipy.linalg.block_diag(N12, np.eye(m1))
    Ex, Ez = N[:n], N[n:n + p1]
    U = np.eye(N.shape[1]) if U0 is None else U0
    if unobservable:
        # R may grow without bound along stable modes that z does not see: there 𝒲 must vanish and Z avoid them
        # (on imaginary-axis modes the cut is only sufficient for 𝒲 to vanish; any face is valid)
        Sb = _stable_unobservable(A, C1)
        if Sb.shape[1]:
            U = U @ _complement(U.T @ Ex.T @ Sb, U.shape[1], FACE_RTOL)
    scale = np.linalg.norm(A) + np.linalg.norm(C1)
    steps = 0
    for _ in range(N.shape[1] + 1):
        V = _complement(Ex @ U, n, FACE_RTOL)
        if not V.shape[1] or not U.shape[1]:
            break
        Q = U.T @ (Ex.T @ A @ V + Ez.T @ C1 @ V)
        if np.linalg.norm(Q) <= FACE_STOP * max(1.0, scale):
            break
        U = U @ _complement(Q, U.shape[1], FACE_RTOL)
        steps += 1
    V = _complement(Ex @ U, n, FACE_RTOL)
    T = _complement(V, n, FACE_RTOL) if V.shape[1] else np.eye(n)
    L0 = np.zeros((n + p1 + m1,) * 2)
    L0[:n, n + p1:] = B1
    L0[n:n + p1, n + p1:] = D11
    L0 = L0 + L0.T
    G = np.zeros_like(L0)
    G[n:, n:] = np.eye(p1 + m1)
    NU = N @ U
    return _Side(NU=NU, V=V, T=T, F0=NU.T @ L0 @ NU, G=NU.T @ G @ NU, A=A, C1=C1, steps=steps, U=U)


def _psd_sqrt(W: np.ndarray) -> np.ndarray:
    w, v = np.linalg.eigh(sym(W))
    return (v * np.sqrt(np.clip(w, 0.0, None))) @ v.T


def _certify(sides: tuple[_Side, _Side], Zs: list) -> tuple[float, float]:
    """The bound of multipliers ``Zs`` (face coordinates; None for a side without one) and their certification
    margin (positive: certified)."""
    c = g = 0.0
    Ws, margin = [], np.inf
    for s, Z in zip(sides, Zs):
        n = s.A.shape[0]
        if Z is None:
            Ws.append(np.zeros((n, n)))
            continue
        w, v = np.linalg.eigh(sym(Z))
        Z = (v * np.clip(w, 0.0, None)) @ v.T
        W = s.w(Z)
        scale = np.linalg.norm(s.NU) ** 2 * np.linalg.norm(Z) * (np.linalg.norm(s.A) + np.linalg.norm(s.C1))
        tol = ROUNDING_FACTOR * n * UNIT_ROUNDOFF * max(scale, np.finfo(float).tiny)
        if s.V.shape[1] and np.linalg.norm(W @ s.V) > tol:
            margin = min(margin, -np.linalg.norm(W @ s.V))
        Wt = s.T.T @ W @ s.T
        if Wt.size:
            margin = min(margin, float(np.linalg.eigvalsh(sym(Wt))[0]) - tol)
        Ws.append(s.T @ Wt @ s.T.T)
        c += float(np.trace(s.F0 @ Z))
        g += float(np.trace(s.G @ Z))
    if not g > 0:
        return -np.inf, -np.inf
    fid = float(np.linalg.svd(_psd_sqrt(Ws[0]) @ _psd_sqrt(Ws[1]), compute_uv=False).sum())
    return (c + 2.0 * fid) / g, margin


def _solve(sides: tuple[_Side, _Side], mode: str, mu: float = 0.0,
           time_limit: float = TIME_LIMIT) -> tuple[list | None, str, float, list]:
    """The dual SDP on the face: ``mode="bound"`` maximises the bound with ``𝒲|T ⪰ mu·I``; ``mode="margin"``
    maximises the margin t of ``𝒲|T ⪰ t·I`` (t ≤ 1).  Returns the multipliers (or None), the status, t and the
    solver's multipliers of ``Z ⪰ 0`` (exposing vectors of a face of Z where the margin is 0)."""
    Zs, Wt, cons, psd = [], [], [], []
    obj, norm = 0, 0
    for s in sides:
        k = s.NU.shape[1]
        if not k:
            Zs.append(None)
            Wt.append(None)
            continue
        Z = cp.Variable((k, k), symmetric=True)
        psd.append(Z >> 0)
        Zs.append(Z)
        if s.T.shape[1]:
            W = s.T.T @ s.w(Z) @ s.T
            Wt.append(sym(W))
        else:
            Wt.append(None)
        obj = obj + cp.trace(s.F0 @ Z)
        norm = norm + cp.trace(s.G @ Z)
    if all(Z is None for Z in Zs):
        return None, "no multipliers", 0.0, []
    cons.append(norm == 1)
    cons += psd
    t = cp.Variable()
    if mode == "margin":
        cons += [W >> t * np.eye(W.shape[0]) for W in Wt if W is not None] + [t <= 1.0]
        prob = cp.Problem(cp.Maximize(t), cons)
    else:
        cons += [W >> mu * np.eye(W.shape[0]) for W in Wt if W is not None]
        if Wt[0] is not None and Wt[1] is not None:
            X = cp.Variable((Wt[0].shape[0], Wt[1].shape[0]))
            J = cp.bmat([[Wt[0], X], [X.T, Wt[1]]])
            cons.append(sym(J) >> 0)
            obj = obj - 2 * cp.trace(X @ (sides[1].T.T @ sides[0].T))
        prob = cp.Problem(cp.Maximize(obj), cons)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            prob.solve(solver="CLARABEL", time_limit=time_limit, **SOLVER_OPTIONS)
    except (cp.SolverError, ValueError, ArithmeticError) as exc:
        return None, f"solver error ({type(exc).__name__})", 0.0, []
    if any(Z is not None and Z.value is None for Z in Zs):
        return None, str(prob.status), 0.0, []
    tval = float(t.value) if mode == "margin" and t.value is not None else 0.0
    duals, j = [], 0
    for Z in Zs:
        if Z is None:
            duals.append(None)
        else:
            duals.append(None if psd[j].dual_value is None else np.array(psd[j].dual_value))
            j += 1
    return [None if Z is None else np.array(Z.value) for Z in Zs], str(prob.status), tval, duals


def _blend(sides, Z1: list, Z0: list) -> tuple[float, float, list | None]:
    """The smallest blend weight θ (bisection) at which ``(1 − θ) Z1 + θ Z0`` certifies (``Z0`` does), its bound
    and multipliers."""
    def mix(th):
        return [None if a is None else (1 - th) * a + th * b for a, b in zip(Z1, Z0)]

    lo, hi = 0.0, 1.0
    best = _certify(sides, mix(hi))
    if not best[1] > 0:
        return -np.inf, 1.0, None
    for _ in range(BLEND_STEPS):
        mid = 0.5 * (lo + hi)
        r = _certify(sides, mix(mid))
        if r[1] > 0:
            hi, best = mid, r
        else:
            lo = mid
        if hi - lo <= 1e-3 * hi:
            break
    return best[0], hi, mix(hi)


def _largest_margin(data: tuple) -> tuple:
    """The faces of both sides (structural, then exposed while the largest margin is 0), the largest-margin
    multipliers on them, that margin, their (bound, certification margin) and the diagnostics."""
    sides = tuple(_face(*d) for d in data)
    details: dict = {"solves": [], "exposed": []}
    unobservable_cut = False
    for _ in range(EXPOSE_STEPS + 2):
        Z0, st0, t_max, duals = _solve(sides, "margin")
        details["solves"].append({"mode": "margin", "status": st0, "t": t_max})
        m0 = _certify(sides, Z0) if Z0 is not None else (-np.inf, -np.inf)
        if m0[1] > 0 or Z0 is None:
            break
        if not unobservable_cut:
            unobservable_cut = True
            smaller = tuple(_face(*d, unobservable=True) for d in data)
            if any(a.U.shape != b.U.shape for a, b in zip(smaller, sides)):
                details["exposed"].append("unobservable modes")
                sides = smaller
                continue
        # no margin on this face: the multipliers of Z ⪰ 0 expose a smaller face of Z; any face is valid (the
        # certificate is checked on it), so the rank decision only decides how much of the optimum is kept
        new, counts = [], []
        top = max([float(np.abs(Q).max()) for Q in duals if Q is not None and Q.size] + [np.finfo(float).tiny])
        for s, d, Q in zip(sides, data, duals):
            if Q is None or not s.U.shape[1]:
                new.append(s)
                counts.append(0)
                continue
            w, v = np.linalg.eigh(sym(Q))
            big = w > EXPOSE_RTOL * top
            counts.append(int(big.sum()))
            new.append(_face(*d, U0=s.U @ v[:, ~big], unobservable=True) if big.any() else s)
        details["exposed"].append(tuple(counts))
        if not any(counts):
            break
        sides = tuple(new)
    details["face"] = {"R": (sides[0].NU.shape[1], sides[0].V.shape[1]),
                       "S": (sides[1].NU.shape[1], sides[1].V.shape[1])}
    details["margin"] = t_max
    return sides, Z0, t_max, m0, details


def dual_lower_bound(A: np.ndarray, B1: np.ndarray, B2: np.ndarray, C1: np.ndarray, C2: np.ndarray,
                     D11: np.ndarray, D12: np.ndarray, D21: np.ndarray) -> DualBound:
    """A lower bound on γ_opt of the plant blocks from certified multipliers of the projected LMIs (module
    docstring).

    Parameters
    ----------
    A, B1, B2, C1, C2, D11, D12, D21 : numpy.ndarray
        The plant blocks (continuous time; D22 does not change γ_opt).  D12 and D21 may have any shape and rank.

    Returns
    -------
    DualBound
        ``gamma_lower`` (``-inf`` when no multiplier certifies) and the diagnostics.

    Examples
    --------
    ``x' = −x + w``, ``z = x``, measured ``y = x`` with no control (``B2 = 0``, ``D12 = 0``): γ_opt = 1, the
    plant's own norm, and the problem is singular (D12 and D21 are zero):

    >>> import numpy as np
    >>> one, zero = np.ones((1, 1)), np.zeros((1, 1))
    >>> b = dual_lower_bound(-one, one, zero, one, one, zero, zero, zero)
    >>> 1 - 1e-6 < b.gamma_lower <= 1 + 1e-9
    True
    """
    t0 = time.perf_counter()
    A, B1, B2, C1, C2, D11, D12, D21 = (np.atleast_2d(np.asarray(M, dtype=float)) for M in
                                        (A, B1, B2, C1, C2, D11, D12, D21))
    data = ((A, B1, B2, C1, D11, D12), (A.T, C1.T, C2.T, B1.T, D11.T, D21.T))
    sides, Z0, t_max, m0, details = _largest_margin(data)
    if not m0[1] > 0:
        reason = ("no multiplier with a positive margin on the face found (the face is not the minimal one, or the "
                  f"solve failed: {details['solves'][-1]['status']})")
        return DualBound(gamma_lower=-np.inf, details={**details, "reason": reason,
                                                       "time": time.perf_counter() - t0})
    best, which = m0[0], "largest margin"
    certified = [Z0]
    for m in MARGINS:
        left = TIME_BUDGET - (time.perf_counter() - t0)
        if left <= 0:
            details["solves"].append({"mode": f"margin {m:g}", "status": "not tried: time budget spent"})
            break
        Z1, st1, _, _ = _solve(sides, "bound", m * t_max, min(TIME_LIMIT, left))
        r = _certify(sides, Z1) if Z1 is not None else (-np.inf, -np.inf)
        details["solves"].append({"mode": f"margin {m:g}", "status": st1, "bound": r[0], "certified": r[1] > 0})
        if Z1 is None:
            continue
        if r[1] > 0:
            certified.append(Z1)
            if r[0] > best:
                best, which = r[0], f"margin {m:g}"
            continue
        # not certified (the solver's tolerance): blend it with each certified multiplier found so far
        blends = [_blend(sides, Z1, cz) for cz in certified]
        b, th, Zb = max(blends, key=lambda x: x[0])
        if Zb is not None:
            certified.append(Zb)
        if b > best:
            best, which = b, f"blend {th:.3g} of margin {m:g}"
    return DualBound(gamma_lower=float(best), details={**details, "which": which, "reason": "certified multipliers",
                                                       "time": time.perf_counter() - t0})
