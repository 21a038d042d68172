"""LMI H∞ synthesis for plants with D21 invertible and ``Ã = A − B1 D21⁻¹ C2`` unstable (an unstable plant).

The LMI method (:mod:`hinf_lmi.methods.lmi`) takes this route when Ã is not Hurwitz (otherwise
:mod:`hinf_lmi.methods.lmi.full_information`): mixed-sensitivity design (seed paper §4.4) of an unstable plant G,
whose poles are eigenvalues of Ã.

Formulation (γ_opt)
-------------------
Gahinet & Apkarian, Int. J. Robust Nonlinear Control 4 (1994) 421–448, Thm 4.3, with ``D21`` square and
invertible: ``ker [C2 D21] = range [I; −Ĉ]``, ``Ĉ = D21⁻¹ C2``, so the projected S-inequality is

    [Ãᵀ S + S Ã − γ ĈᵀĈ,  C̃1ᵀ;  C̃1,  −γ I] ≺ 0,     C̃1 = C1 − D11 Ĉ.

Let ``V_u`` (orthonormal, n × n_u) span the unstable right-invariant subspace of Ã (ordered real Schur form,
``Ã V_u = V_u Ã_u``).  The problem in (R, S, γ) is *exactly* equivalent (same infimum) to the reduced problem in
``(R, S_u, γ)``:

    R-inequality (unchanged),
    [Ã_uᵀ S_u + S_u Ã_u − γ Ĉ_uᵀĈ_u,  C̃1,uᵀ;  C̃1,u,  −γ I] ≺ 0,      Ĉ_u = Ĉ V_u,  C̃1,u = C̃1 V_u,
    [R  V_u;  V_uᵀ  S_u] ⪰ 0.

Necessity: ``S_u = V_uᵀ S V_u`` satisfies the reduced S-inequality (restrict the full one to ``x ∈ range V_u``)
and ``V_u (V_uᵀ S V_u)⁻¹ V_uᵀ ⪯ S⁻¹ ⪯ R`` (``S^{1/2} V_u (V_uᵀ S V_u)⁻¹ V_uᵀ S^{1/2}`` is an orthogonal
projector).  Sufficiency: with ``W = [V_u V_s]`` block-diagonalising Ã and ``S = W⁻ᵀ blkdiag(S_u, λ P_s) W⁻¹``
(``A_sᵀ P_s + P_s A_s = −I``) the full S-inequality holds for λ large (Schur complement) and
``S⁻¹ = V_u S_u⁻¹ V_uᵀ + V_s P_s⁻¹ V_sᵀ / λ``, so a *strict* reduced coupling gives a strict full one for λ large.
With ``n_u = 0`` it is the full-information problem of :mod:`hinf_lmi.methods.lmi.full_information`.

The γ returned is certified outside the solver: the solver's ``S_u`` and ``R`` are made positive definite /
strictly coupled (``R ← V_u S_u⁻¹ V_uᵀ + ⌊R − V_u S_u⁻¹ V_uᵀ⌋``, eigenvalues floored at a small multiple of
``λ_max``) and the smallest γ at which both inequalities hold is found by Newton's method on
``λ_max(L0 − γ J)`` (convex, non-increasing; ``J ⪰ 0``) for each of the two inequalities.

Controller
----------
(With Ã Hurwitz :mod:`hinf_lmi.methods.lmi.full_information` uses its exact-w observer instead.)  ``K = K_a`` closed
around an open-loop copy ``η_s' = A_s η_s + V_⊥ᵀ B1 D21⁻¹ y + V_⊥ᵀ B2 u`` of the stable part (``V_⊥`` the
orthonormal complement of ``V_u`` from the same Schur form; the error obeys ``ε' = A_s ε``, stable and
uncontrollable from w, so the closed-loop transfer is that of the augmented loop), where ``K_a`` is a
controller of the plant *augmented* with the exact measurement ``ξ_s = V_⊥ᵀ x``.  For the augmented plant
``ker [C2a D21a] = range [V_u; −Ĉ V_u]``, so its projected S-inequality only sees ``V_uᵀ X V_u``: the limit
``S → ∞`` on the stable block is realised exactly by the copy, and no LMI variable has to become large.

``K_a`` has order n_u (:func:`_controller_reduced`): an analysis SDP at γ_b gives the maximal-margin
``(R, S_u)``; with ``D = S_u − V_uᵀ R⁻¹ V_u ≻ 0`` the matrix ``X = R⁻¹ + V_u D V_uᵀ`` satisfies the augmented
S-inequality strictly and ``X − R⁻¹`` has rank n_u, so ``X_cl = [X, V_u D^{1/2}; D^{1/2} V_uᵀ, I]`` (≻ 0, the
leading block of ``X_cl⁻¹`` is R) is the Lyapunov matrix of a closed loop with an order-n_u controller
(Gahinet–Apkarian 1994, Thm 4.3, rank condition).  With ``X_cl`` fixed the bounded-real LMI is affine in
``Θ = [AK BK; CK DK]`` and strictly feasible by the projection lemma; it is solved (equilibrated, compiled
once per dimension) for the largest margin, then for the smallest ‖Θ‖ at a fraction of it.  Θ is the
controller: there is no reconstruction step that inverts ``I − XY``.  Total controller order n.

The Θ-LMI is posed in the orthonormal Schur basis of Ã in the balanced plant coordinates, not in the analysis
basis (``R_b = I``) where ``X_cl`` was built: a plant basis change ``x = H x'`` is a congruence
``blkdiag(Hᵀ, I) · blkdiag(H, I)`` of the LMI that leaves the set of Θ unchanged, but the analysis basis
(LQR coordinates recentred on R) can have cond(H) ~ 1e6 and ``‖A‖`` a thousand times its spectral radius, so
``‖Ψ‖`` reached 1e8 against an analysis margin of 1e-3 and the equilibrated margin vanished below the solver's
resolution (10 of 60 random problems failed there; none fails in the Schur basis).  The analysis basis is
kept as a fallback.

Tried first and dropped: a finite ``S = W⁻ᵀ blkdiag(S_u, λ P_s) W⁻¹`` in the Gahinet–Apkarian reconstruction (the
λ needed scales with ``γ‖Ĉ V_s‖²`` and made ``X_cl`` numerically singular, cond > 1e17), and a full-order
Scherer–Gahinet–Chilali LMI with X, Y free (verified 42 of 60 random unstable problems against 50 of 60 for
the route above, and ten times slower).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.linalg

from ..._linalg import sym
from ...errors import ImaginaryAxisZeroError, SolverError
from ...plant import PlantBlocks
from ...tolerances import on_imaginary_axis
from ...verify import verify_controller
from .certify import CERTIFY_FLOORS, RECENTER_GAP, gamma_data, newton_root, r_lmi, self_certified
from .compiled import SOLVER_TOL, CompiledProblem
from .scaling import Normalized, lqr_coordinates, normalize_blocks, tilde_a_eigenvalues

__all__ = ["UnstableState", "analysis_problem", "certify_gamma_u", "controller_step", "gamma_problem_u",
           "gamma_step", "new_analysis_problem", "new_gamma_problem_u", "new_theta_problem", "theta_dims",
           "theta_problem"]

#: Version tag of the compiled formulations below (part of the disk-cache key).
FORMULATION_TAG = "u1"


# ----------------------------------------------------------------------------------------------------------
# problem data in a given state basis
# ----------------------------------------------------------------------------------------------------------
def _split_unstable(At: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Ordered real Schur form ``At = U Tu Uᵀ`` with the right-half-plane eigenvalues first.

    Returns ``(U, Tu, n_u)``: ``V_u = U[:, :n_u]`` is an orthonormal basis of the unstable invariant subspace
    and ``Ã_u = Tu[:n_u, :n_u]``.
    """
    Tu, U, nun = scipy.linalg.schur(At, output="real", sort="rhp")
    return U, Tu, int(nun)


def _s_data(N: Normalized, T: np.ndarray) -> dict:
    """Data of the reduced S-inequality in the state basis ``x = T x̃`` (normalised plant ``N``)."""
    Ti = np.linalg.inv(T)
    A, B1, C1, C2 = Ti @ N.A @ T, Ti @ N.B1, N.C1 @ T, N.C2 @ T
    Ch = np.linalg.solve(N.D21, C2)
    At = A - B1 @ Ch
    C1t = C1 - N.D11 @ Ch
    U, Tu, nun = _split_unstable(At)
    Vu = U[:, :nun]
    return {"Au": Tu[:nun, :nun], "Chu": Ch @ Vu, "C1tu": C1t @ Vu, "Vu": Vu,
            "At": At, "Ch": Ch, "C1t": C1t, "U": U, "Tschur": Tu, "nu_unst": nun}


def _s_lmi(Au, Chu, C1tu, Su, g) -> np.ndarray:
    """The reduced S-inequality matrix (negative definite when satisfied)."""
    nz = C1tu.shape[0]
    M = np.block([[Au.T @ Su + Su @ Au - g * Chu.T @ Chu, C1tu.T], [C1tu, -g * np.eye(nz)]])
    return sym(M)


# ----------------------------------------------------------------------------------------------------------
# compiled conic problems
# ----------------------------------------------------------------------------------------------------------
def _r_block(Ar, Q, C1a, B1r, D11a, R, g, nza: int, nw: int):
    if nza:
        return cp.bmat([[Ar @ R + R @ Ar.T - g * Q, R @ C1a.T, B1r],
                        [C1a @ R, -g * np.eye(nza), D11a],
                        [B1r.T, D11a.T, -g * np.eye(nw)]])
    return cp.bmat([[Ar @ R + R @ Ar.T - g * Q, B1r], [B1r.T, -g * np.eye(nw)]])


def _common_parameters(n: int, nza: int, nu: int, nw: int, nun: int, nz: int, ny: int) -> dict:
    p = {"Ar": cp.Parameter((n, n), name="Ar"), "Q": cp.Parameter((n, n), name="Q"),
         "B1r": cp.Parameter((n, nw), name="B1r"),
         "Au": cp.Parameter((nun, nun), name="Au"), "CCu": cp.Parameter((nun, nun), name="CCu"),
         "C1tu": cp.Parameter((nz, nun), name="C1tu"), "Vu": cp.Parameter((n, nun), name="Vu")}
    if nza:
        p["C1a"] = cp.Parameter((nza, n), name="C1a")
        p["D11a"] = cp.Parameter((nza, nw), name="D11a")
    return p


def _build_gamma_u(n: int, nza: int, nu: int, nw: int, nun: int, nz: int, ny: int):
    """min γ s.t. the R-inequality, the reduced S-inequality and the reduced coupling."""
    p = _common_parameters(n, nza, nu, nw, nun, nz, ny)
    R = cp.Variable((n, n), symmetric=True, name="R")
    Su = cp.Variable((nun, nun), symmetric=True, name="Su")
    g = cp.Variable(name="g")
    MR = _r_block(p["Ar"], p["Q"], p.get("C1a"), p["B1r"], p.get("D11a"), R, g, nza, nw)
    MS = cp.bmat([[p["Au"].T @ Su + Su @ p["Au"] - g * p["CCu"], p["C1tu"].T],
                  [p["C1tu"], -g * np.eye(nz)]])
    Cpl = cp.bmat([[R, p["Vu"]], [p["Vu"].T, Su]])
    prob = cp.Problem(cp.Minimize(g), [sym(MR) << 0, sym(MS) << 0, sym(Cpl) >> 0])
    return prob, p, {"R": R, "Su": Su, "g": g}


def new_gamma_problem_u(*dims: int) -> CompiledProblem:
    """A fresh reduced γ problem (R-inequality, reduced S-inequality, reduced coupling) for these dimensions."""
    return CompiledProblem(("gamma", FORMULATION_TAG) + dims, lambda: _build_gamma_u(*dims))


gamma_problem_u = lru_cache(maxsize=64)(new_gamma_problem_u)


# ----------------------------------------------------------------------------------------------------------
# certification
# ----------------------------------------------------------------------------------------------------------
def _floor_psd(M: np.ndarray, floor: float) -> np.ndarray:
    w, U = np.linalg.eigh(sym(M))
    return (U * np.maximum(w, floor)) @ U.T


def _regularize(R: np.ndarray, Su: np.ndarray, Vu: np.ndarray, floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Positive definite ``S_u`` and ``R`` with ``R − V_u S_u⁻¹ V_uᵀ ≻ 0``, close to the given ones."""
    nun = Su.shape[0]
    rmax = max(float(np.linalg.eigvalsh(sym(R))[-1]), 1e-300)
    if nun == 0:
        return _floor_psd(R, floor * rmax), Su
    smax = max(float(np.linalg.eigvalsh(sym(Su))[-1]), 1e-300)
    Su = _floor_psd(Su, floor * smax)
    P = Vu @ np.linalg.solve(Su, Vu.T)
    E = _floor_psd(R - P, floor * rmax)
    return sym(P + E), Su


def certify_gamma_u(dR: dict, dS: dict, R: np.ndarray, Su: np.ndarray, g_hint: float) -> float:
    """Smallest γ certified by (a regularisation of) ``(R, S_u)`` for the reduced problem.

    For each eigenvalue floor in :data:`hinf_lmi.methods.lmi.certify.CERTIFY_FLOORS` (relative to ``λ_max``),
    ``S_u`` is made positive definite and ``R`` strictly coupled (:func:`_regularize`); the certified γ is the
    larger of the two Newton roots of the R- and S-inequalities.  The smallest over the floors is returned.
    """
    best = np.inf
    for floor in CERTIFY_FLOORS:
        Rf, Sf = _regularize(R, Su, dS["Vu"], floor)
        L0 = r_lmi(dR["Ar"], dR["Q"], dR["C1a"], dR["B1r"], dR["D11a"], Rf, 0.0)
        J = L0 - r_lmi(dR["Ar"], dR["Q"], dR["C1a"], dR["B1r"], dR["D11a"], Rf, 1.0)
        gR = newton_root(L0, J, g_hint)
        gS = 0.0
        if Sf.shape[0]:
            L0s = _s_lmi(dS["Au"], dS["Chu"], dS["C1tu"], Sf, 0.0)
            Js = L0s - _s_lmi(dS["Au"], dS["Chu"], dS["C1tu"], Sf, 1.0)
            gS = newton_root(L0s, Js, g_hint)
        best = min(best, max(gR, gS))
        if best <= g_hint * (1 + RECENTER_GAP):
            break
    return best


# ----------------------------------------------------------------------------------------------------------
# γ_opt
# ----------------------------------------------------------------------------------------------------------
def _solve_gamma(N: Normalized, T0: np.ndarray, dims: tuple, tol: float) -> tuple[float, dict]:
    """min γ of the reduced problem with recentring; returns the certified γ and the best solve's data."""
    n, nza, nu, nw, nun, nz, ny = dims
    prob = gamma_problem_u(*dims)
    best: dict = {"g": np.inf}
    solves = []
    for Tstart in (T0, np.eye(n)):
        T = Tstart
        for _attempt in range(3):
            dR = gamma_data(N, T)
            dS = _s_data(N, T)
            vals = {k: dR[k] for k in ("Ar", "Q", "B1r")}
            if nza:
                vals.update(C1a=dR["C1a"], D11a=dR["D11a"])
            vals.update({k: dS[k] for k in ("Au", "C1tu", "Vu")})
            vals["CCu"] = sym(dS["Chu"].T @ dS["Chu"])
            sol, info = prob.solve(vals, tol=tol)
            if not sol:
                sol, info = prob.solve(vals, tol=1e-6)
            solves.append(info)
            if not sol:
                break
            R, Su = sym(sol["R"]), sym(np.atleast_2d(sol["Su"]).reshape(nun, nun))
            gc = certify_gamma_u(dR, dS, R, Su, sol["g"])
            info["certified"] = gc
            if gc < best["g"]:
                best = {"g": gc, "T": T, "R": R, "Su": Su, "dR": dR, "dS": dS, "g_solver": sol["g"]}
            if self_certified(gc, sol["g"]):
                return best["g"], {**best, "solves": solves}
            w, U = np.linalg.eigh(R)
            w = np.maximum(w, 1e-6 * w[-1])
            T = T @ (U * np.sqrt(w))
        if np.isfinite(best["g"]):
            break
    return best["g"], {**best, "solves": solves}


@dataclass(frozen=True)
class UnstableState:
    """What :func:`gamma_step` hands to :func:`controller_step`: the normalised plant, the dimensions and the
    best γ solve (state basis, R, S_u and their data)."""

    N: Normalized
    dims: tuple
    info: dict


def gamma_step(b: PlantBlocks, *, tol: float = SOLVER_TOL) -> tuple[float, UnstableState, dict, dict]:
    """Certified optimal γ of the reduced LMI problem (see the module docstring).

    Returns
    -------
    (gamma_opt, state, diagnostics, timings)

    Raises
    ------
    ImaginaryAxisZeroError
        Ã with an eigenvalue on the imaginary axis.
    SolverError
        The γ minimisation failed after its remedies.
    """
    t0 = time.perf_counter()
    ea = tilde_a_eigenvalues(b)
    n = b.n
    nw, nz, nu = b.nw, b.nz, b.nu
    if n and np.any(on_imaginary_axis(ea)):
        worst = ea[np.argmax(on_imaginary_axis(ea))]
        raise ImaginaryAxisZeroError(
            f"A − B1·D21⁻¹·C2 has an eigenvalue on the imaginary axis ({worst:.4g}): P21 has an imaginary-axis "
            "zero (a weight or plant pole on the axis) and the problem is singular; shift it slightly into the "
            "left half-plane")
    N = normalize_blocks(b)
    T = lqr_coordinates(N.A, N.B2, N.C1, N.D12)
    nun = int(np.sum(np.linalg.eigvals(N.A - N.B1 @ np.linalg.solve(N.D21, N.C2)).real > 0))
    dims = (n, nz - nu, nu, nw, nun, nz, b.ny)
    g, info = _solve_gamma(N, T, dims, tol)
    if not np.isfinite(g):
        st = info["solves"][-1]["status"] if info["solves"] else "no solve"
        raise SolverError(f"Clarabel could not solve the reduced γ-minimisation LMI (status {st})")
    diag = {"gamma_solves": info["solves"], "n_unstable": nun, "w0": N.w0,
            "path": "reduced LMI (unstable Ã) + order-n_u controller from a fixed closed-loop Lyapunov matrix, "
                    "closed around the stable-part copy",
            "solver_iterations": sum(s["iterations"] for s in info["solves"])}
    return float(g), UnstableState(N=N, dims=dims, info=info), diag, {"setup": 0.0,
                                                                       "gamma_solve": time.perf_counter() - t0}


# ----------------------------------------------------------------------------------------------------------
# controller
# ----------------------------------------------------------------------------------------------------------
#: Version tag of the compiled controller formulations (part of the disk-cache key).
CONTROLLER_TAG = "u2c1"


def _check_candidate(P: Any, nmeas: int, ncon: int, K: tuple, gb: float, omega_max: float) -> dict:
    """Closed loop with the original plant: stability, achieved norm and fastest controller pole
    (:func:`hinf_lmi.verify.verify_controller`)."""
    v = verify_controller(P, nmeas, ncon, K, gb, omega_max)
    return {"ok": v.ok, "stable": v.stable, "gamma": v.gamma, "fastest_pole": v.max_controller_pole}


def _build_analysis(n: int, nza: int, nu: int, nw: int, nun: int, nz: int, ny: int):
    """max t s.t. R-inequality ⪯ −t I, reduced S-inequality ⪯ −t I, coupling ⪰ t I, tr R + tr S_u ≤ ρ (γ_b fixed).

    γ_b enters through the parameters ``gQ = γ_b Q``, ``gCCu = γ_b Ĉ_uᵀĈ_u`` and ``gb`` (DPP: no products of
    parameters).
    """
    Ar, B1r = cp.Parameter((n, n), name="Ar"), cp.Parameter((n, nw), name="B1r")
    gQ = cp.Parameter((n, n), name="gQ")
    Au, gCCu = cp.Parameter((nun, nun), name="Au"), cp.Parameter((nun, nun), name="gCCu")
    C1tu, Vu = cp.Parameter((nz, nun), name="C1tu"), cp.Parameter((n, nun), name="Vu")
    gb, rho = cp.Parameter(nonneg=True, name="gb"), cp.Parameter(nonneg=True, name="rho")
    p = {"Ar": Ar, "B1r": B1r, "gQ": gQ, "Au": Au, "gCCu": gCCu, "C1tu": C1tu, "Vu": Vu, "gb": gb, "rho": rho}
    R = cp.Variable((n, n), symmetric=True, name="R")
    Su = cp.Variable((nun, nun), symmetric=True, name="Su")
    t = cp.Variable(name="t")
    if nza:
        C1a, D11a = cp.Parameter((nza, n), name="C1a"), cp.Parameter((nza, nw), name="D11a")
        p.update(C1a=C1a, D11a=D11a)
        MR = cp.bmat([[Ar @ R + R @ Ar.T - gQ, R @ C1a.T, B1r],
                      [C1a @ R, -gb * np.eye(nza), D11a],
                      [B1r.T, D11a.T, -gb * np.eye(nw)]])
    else:
        MR = cp.bmat([[Ar @ R + R @ Ar.T - gQ, B1r], [B1r.T, -gb * np.eye(nw)]])
    MS = cp.bmat([[Au.T @ Su + Su @ Au - gCCu, C1tu.T], [C1tu, -gb * np.eye(nz)]])
    Cpl = cp.bmat([[R, Vu], [Vu.T, Su]])
    cons = [sym(MR) << -t * np.eye(MR.shape[0]), sym(MS) << -t * np.eye(MS.shape[0]),
            sym(Cpl) >> t * np.eye(n + nun), cp.trace(R) + cp.trace(Su) <= rho]
    return cp.Problem(cp.Maximize(t), cons), p, {"R": R, "Su": Su, "t": t}


def new_analysis_problem(*dims: int) -> CompiledProblem:
    """A fresh maximal-margin analysis SDP at fixed γ_b for these dimensions."""
    return CompiledProblem(("analysis", CONTROLLER_TAG) + dims, lambda: _build_analysis(*dims))


analysis_problem = lru_cache(maxsize=64)(new_analysis_problem)


def _solve_analysis(N: Normalized, Tc: np.ndarray, dims: tuple, gb: float, rho: float) -> tuple[dict | None, dict]:
    """Maximal-margin ``(R, S_u)`` at γ_b in the state basis ``Tc``."""
    n, nza, nu, nw, nun, nz, ny = dims
    dR, dS = gamma_data(N, Tc), _s_data(N, Tc)
    vals = {"Ar": dR["Ar"], "B1r": dR["B1r"], "gQ": gb * dR["Q"], "Au": dS["Au"],
            "gCCu": gb * sym(dS["Chu"].T @ dS["Chu"]), "C1tu": dS["C1tu"], "Vu": dS["Vu"], "gb": gb, "rho": rho}
    if nza:
        vals.update(C1a=dR["C1a"], D11a=dR["D11a"])
    sol, info = analysis_problem(*dims).solve(vals, tol=1e-8)
    if not sol or sol["t"] <= 0:
        return None, info
    R = sym(sol["R"])
    Su = sym(np.atleast_2d(sol["Su"]).reshape(nun, nun))
    info["t"] = float(sol["t"])
    return {"R": R, "Su": Su, "dS": dS, "t": float(sol["t"])}, info


def _augmented(N: Normalized, T: np.ndarray, nun: int) -> tuple[tuple, dict, dict]:
    """Plant in basis T, augmented with the exact measurement of the stable part, and the copy's data."""
    dS = _s_data(N, T)
    Ti = np.linalg.inv(T)
    A_, B1_, B2_, C1_, C2_ = Ti @ N.A @ T, Ti @ N.B1, Ti @ N.B2, N.C1 @ T, N.C2 @ T
    n = A_.shape[0]
    ny, nw = C2_.shape[0], B1_.shape[1]
    U = dS["U"]
    Vu, Vp = U[:, :nun], U[:, nun:]
    ns = n - nun
    C2a = np.vstack([C2_ @ Vu @ Vu.T, Vp.T])
    D21a = np.vstack([N.D21, np.zeros((ns, nw))])
    Tm = np.block([[np.eye(ny), -C2_ @ Vp], [np.zeros((ns, ny)), np.eye(ns)]])
    plant = (A_, B1_, B2_, C1_, C2a, N.D11, N.D12, D21a)
    copy = {"As": dS["Tschur"][nun:, nun:], "Gy": Vp.T @ B1_ @ np.linalg.inv(N.D21), "Gu": Vp.T @ B2_, "Tm": Tm}
    return plant, copy, dS


def _close_copy(N: Normalized, Ka: tuple, copy: dict, ny: int) -> tuple:
    """K = K_a closed around the stable-part copy, unscaled to the original plant."""
    AKa, BKa, CKa, DKa = Ka
    Tm, As, Gy, Gu = copy["Tm"], copy["As"], copy["Gy"], copy["Gu"]
    DKa, BKa = DKa @ Tm, BKa @ Tm
    Dy, De = DKa[:, :ny], DKa[:, ny:]
    By, Be = BKa[:, :ny], BKa[:, ny:]
    AK = np.block([[AKa, Be], [Gu @ CKa, As + Gu @ De]])
    BK = np.vstack([By, Gy + Gu @ Dy])
    CK = np.hstack([CKa, De])
    DK = Dy
    sw = np.sqrt(N.w0)
    return AK * N.w0, BK * sw, N.Su @ CK * sw, N.Su @ DK


def _build_theta_gen(m: int, r: int, c: int):
    """The LMI ``Ψ + 𝒫ᵀ Θ 𝒬 + 𝒬ᵀ Θᵀ 𝒫 ⪯ −t I`` in Θ (r×c) only, with Ψ (m×m), 𝒫ᵀ, 𝒬 as parameters.

    Objective ``min a τ − b t`` with ``‖Θ‖₂ ≤ τ ≤ τ_max`` and ``t ≥ t_min`` (parameters a, b, τ_max, t_min), so
    the same compiled problem does stage 1 (max t: a = 0, b = 1) and stage 2 (min τ at t ≥ t_min: a = 1, b = 0).
    ``W = Θ 𝒬`` is an auxiliary variable so that every product is parameter × variable (DPP).
    """
    Psi = cp.Parameter((m, m), name="Psi")
    Pt = cp.Parameter((m, r), name="Pt")
    Qm = cp.Parameter((c, m), name="Q")
    a, b = cp.Parameter(nonneg=True, name="a"), cp.Parameter(nonneg=True, name="b")
    taumax, tmin = cp.Parameter(nonneg=True, name="taumax"), cp.Parameter(name="tmin")
    Th = cp.Variable((r, c), name="Th")
    W = cp.Variable((r, m), name="W")
    t, tau = cp.Variable(name="t"), cp.Variable(name="tau")
    PW = Pt @ W
    cons = [W == Th @ Qm, sym(Psi + PW + PW.T) << -t * np.eye(m),
            sym(cp.bmat([[tau * np.eye(r), Th], [Th.T, tau * np.eye(c)]])) >> 0, tau <= taumax, t >= tmin]
    prob = cp.Problem(cp.Minimize(a * tau - b * t), cons)
    return prob, {"Psi": Psi, "Pt": Pt, "Q": Qm, "a": a, "b": b, "taumax": taumax, "tmin": tmin}, \
        {"Th": Th, "t": t, "tau": tau}


def theta_dims(n: int, nza: int, nu: int, nw: int, nun: int, nz: int, ny: int) -> tuple[int, int, int]:
    """``(m, r, c)`` of the Θ-LMI for a plant of these dimensions: an order-n_u controller (Θ is
    (n_u + nu) × (n_u + ny + n − n_u)) on the plant augmented with the n − n_u stable-part measurements."""
    return n + nun + nw + nz, nun + nu, n + ny


def new_theta_problem(m: int, r: int, c: int) -> CompiledProblem:
    """A fresh Θ-LMI (controller with the closed-loop Lyapunov matrix fixed) of these dimensions."""
    return CompiledProblem(("thetag", CONTROLLER_TAG, m, r, c), lambda: _build_theta_gen(m, r, c))


theta_problem = lru_cache(maxsize=64)(new_theta_problem)


def _reduced_order_data(plant: tuple, Xcl: np.ndarray, k: int, gb: float) -> tuple:
    """``(Ψ, 𝒫ᵀ, 𝒬)`` of the bounded-real LMI of the closed loop with an order-k controller
    ``Θ = [AK BK; CK DK]`` and the Lyapunov matrix ``X_cl`` fixed (blocks n + k, n_w, n_z)."""
    A, B1, B2, C1, C2, D11, D12, D21 = plant
    n, nu, ny, nw, nz = A.shape[0], B2.shape[1], C2.shape[0], B1.shape[1], C1.shape[0]
    Z = np.zeros
    A0 = np.block([[A, Z((n, k))], [Z((k, n)), Z((k, k))]])
    B0 = np.vstack([B1, Z((k, nw))])
    C0 = np.hstack([C1, Z((nz, k))])
    Bb = np.block([[Z((n, k)), B2], [np.eye(k), Z((k, nu))]])
    Cb = np.block([[Z((k, n)), np.eye(k)], [C2, Z((ny, k))]])
    D12b = np.hstack([Z((nz, k)), D12])
    D21b = np.vstack([Z((k, nw)), D21])
    XA = Xcl @ A0
    Psi = np.block([[XA + XA.T, Xcl @ B0, C0.T], [B0.T @ Xcl, -gb * np.eye(nw), D11.T], [C0, D11, -gb * np.eye(nz)]])
    Pt = np.vstack([Xcl @ Bb, Z((nw, k + nu)), D12b])
    Q = np.hstack([Cb, D21b, Z((k + ny, nz))])
    return sym(Psi), Pt, Q


#: (X₂ scale, stage-2 margin fraction, τ_max of the scaled Θ) tried by the reduced-order controller step.
REDUCED_ATTEMPTS = ((1.0, 0.5, 1e2), (1.0, 0.5, 1e4), (1.0, 0.2, 1e6), (1e4, 0.5, 1e4), (1e-2, 0.5, 1e4))
#: Plant state bases of the Θ-LMI, in order: ``"schur"`` (orthonormal Schur vectors of Ã in the balanced plant
#: coordinates: ``‖A‖`` ≈ its spectral radius, V_u = the first n_u axes) and ``"recentred"`` (the analysis
#: basis, ``R_b = I``; its cond can reach 1e6 and ``‖A‖`` 1e3 × the spectral radius, burying the margin in ‖Ψ‖).
CONTROLLER_BASES = ("schur", "recentred")
#: Stage-1 margins (equilibrated units, ``‖Ψ‖ ≈ 1``) down to this value still give a candidate: the true margin
#: is often below the solver's resolution, and the verification on the original plant is the judge.
THETA_MARGIN_FLOOR = -1e-8


def _theta_lmi(plant: tuple, Xcl: np.ndarray, k: int, gb: float, frac: float, taumax: float,
               rec: dict) -> np.ndarray | None:
    """Θ = [AK BK; CK DK] of an order-k controller from the bounded-real LMI with ``X_cl`` fixed.

    The LMI is equilibrated (a diagonal congruence of Ψ, and Θ scaled so that the columns of 𝒫ᵀ and the rows
    of 𝒬 have unit norm), solved for the largest margin t₁ (stage 1), then for the smallest ‖Θ‖ at margin
    ``frac·t₁`` (stage 2).  Returns the unscaled Θ, or None when stage 1 failed or ``t₁`` is below
    :data:`THETA_MARGIN_FLOOR`; ``rec`` receives the stage statuses.
    """
    Psi, Pt, Q = _reduced_order_data(plant, Xcl, k, gb)
    dg = 1.0 / np.sqrt(np.maximum(np.linalg.norm(Psi, axis=1), 1e-12))
    Psi_s, Pt_s, Q_s = Psi * dg[:, None] * dg[None, :], Pt * dg[:, None], Q * dg[None, :]
    dr = 1.0 / np.maximum(np.linalg.norm(Pt_s, axis=0), 1e-12)
    dc = 1.0 / np.maximum(np.linalg.norm(Q_s, axis=1), 1e-12)
    Pt_s, Q_s = Pt_s * dr[None, :], Q_s * dc[:, None]
    m, r, c = Psi.shape[0], Pt.shape[1], Q.shape[0]
    prob = theta_problem(m, r, c)
    vals = {"Psi": Psi_s, "Pt": Pt_s, "Q": Q_s, "taumax": taumax}
    s1, i1 = prob.solve({**vals, "a": 0.0, "b": 1.0, "tmin": -1e3}, tol=1e-8)
    rec["stage1"], rec["t1"] = i1["status"], (s1["t"] if s1 else None)
    if not s1 or s1["t"] < THETA_MARGIN_FLOOR:
        return None
    s2, i2 = prob.solve({**vals, "a": 1.0, "b": 0.0, "tmin": frac * s1["t"]}, tol=1e-8)
    rec["stage2"] = i2["status"]
    sol = s2 if s2 else s1
    rec["tau"] = float(sol["tau"])
    return np.asarray(sol["Th"]).reshape(r, c) * dr[:, None] * dc[None, :]


def _controller_reduced(P: Any, nmeas: int, ncon: int, N: Normalized, info: dict, dims: tuple, gb: float,
                        omega_max: float, attempts: list) -> tuple[tuple, dict] | None:
    """Order-n_u controller K_a for the augmented plant from a fixed closed-loop Lyapunov matrix.

    At γ_b the maximal-margin ``(R, S_u)`` gives ``X = R⁻¹ + V_u D V_uᵀ`` (``D = S_u − V_uᵀR⁻¹V_u ≻ 0``):
    the augmented plant's projected S-inequality holds strictly (it only sees ``V_uᵀ X V_u = S_u``), the
    R-inequality holds strictly with ``Y = R = X_cl⁻¹``'s leading block, and ``X − Y⁻¹`` has rank n_u, so
    ``X_cl = [X  V_u D^{1/2}; D^{1/2} V_uᵀ  I]`` (≻ 0, Schur complement ``R⁻¹``) is the Lyapunov matrix of an
    order-n_u closed loop (Gahinet–Apkarian 1994, Thm 4.3 rank condition).  The bounded-real LMI with
    ``X_cl`` fixed is affine in ``Θ = [AK BK; CK DK]`` and strictly feasible by the projection lemma.

    A plant state-basis change ``x = H x'`` maps ``X_cl`` to ``blkdiag(Hᵀ, I) X_cl blkdiag(H, I)`` and leaves
    the feasible set of Θ unchanged (Θ only meets the plant through ``C2 H``, ``H⁻¹ B2``), but not the
    numerics: the LMI is solved in each basis of :data:`CONTROLLER_BASES` in turn.
    """
    n, nza, nu, nw, nun, nz, ny = dims
    best = None
    w, U = np.linalg.eigh(sym(info["R"]))
    w = np.maximum(w, 1e-8 * w[-1])
    Tc = info["T"] @ (U * np.sqrt(w))          # recentred: R(γ_opt) = I
    rho0 = 4.0 * (n + float(np.trace(info["Su"])))
    U0 = _s_data(N, np.eye(n))["U"]            # Schur vectors of Ã, balanced plant coordinates
    for rho_f in (1.0, 10.0):
        an, ainfo = _solve_analysis(N, Tc, dims, gb, rho0 * rho_f)
        rec = {"route": "reduced", "analysis": ainfo.get("status"), "analysis_t": ainfo.get("t"),
               "rho": rho0 * rho_f}
        if an is None:
            attempts.append(rec)
            continue
        Rb, Sub, Vu = an["R"], an["Su"], an["dS"]["Vu"]
        Ri = np.linalg.inv(Rb)
        D = sym(Sub - Vu.T @ Ri @ Vu)
        dw, Ud = np.linalg.eigh(D)
        if dw[0] <= 0:
            rec["error"] = "coupling not strict"
            attempts.append(rec)
            continue
        Dh = (Ud * np.sqrt(dw)) @ Ud.T
        wr, Ur = np.linalg.eigh(Rb)
        for basis in CONTROLLER_BASES:
            H = Ur * np.sqrt(wr) if basis == "recentred" else np.linalg.solve(Tc, U0)
            plant, copy, _dS2 = _augmented(N, Tc @ H, nun)
            X = sym(H.T @ (Ri + Vu @ D @ Vu.T) @ H)
            Ucl = H.T @ Vu @ Dh
            for x2, frac, tau_rel in REDUCED_ATTEMPTS:
                r2 = dict(rec, basis=basis, x2=x2, frac=frac, tau_rel=tau_rel)
                attempts.append(r2)
                Xcl = sym(np.block([[X, Ucl * np.sqrt(x2)], [Ucl.T * np.sqrt(x2), x2 * np.eye(nun)]]))
                Th = _theta_lmi(plant, Xcl, nun, gb, frac, tau_rel, r2)
                if Th is None:
                    continue
                k = nun
                Ka = (Th[:k, :k], Th[:k, k:], Th[k:, :k], Th[k:, k:])
                K = _close_copy(N, Ka, copy, ny)
                if not all(np.all(np.isfinite(kk)) for kk in K):
                    r2["error"] = "non-finite controller"
                    continue
                ver = _check_candidate(P, nmeas, ncon, K, gb, omega_max)
                r2["verification"] = ver
                if best is None or (ver["ok"], -ver["gamma"]) > (best[1]["ok"], -best[1]["gamma"]):
                    best = (K, ver)
                if ver["ok"]:
                    return best
        if best is not None and best[1]["stable"]:
            break
    return best


def controller_step(P: Any, nmeas: int, ncon: int, state: UnstableState, gb: float, *,
                    omega_max: float) -> tuple[tuple, dict, dict]:
    """An order-n_u controller from a fixed closed-loop Lyapunov matrix, closed around the stable-part copy.

    Several plant bases and scalings of its LMI are tried (:data:`CONTROLLER_BASES`, :data:`REDUCED_ATTEMPTS`,
    two bounds on the analysis SDP); the first controller that verifies on the original plant ``P`` (D22 = 0) is
    returned, else the best one (the caller's verification then reports it).

    Returns
    -------
    (K, diagnostics, timings)
        ``K = (AK, BK, CK, DK)`` for the original plant; the diagnostics include the internal verification of
        the returned controller and every attempt.

    Raises
    ------
    SolverError
        No controller LMI was strictly feasible (the message gives the certified γ_opt).
    """
    t1 = time.perf_counter()
    gamma_opt = state.info["g"]
    attempts: list = []
    best = _controller_reduced(P, nmeas, ncon, state.N, state.info, state.dims, gb, omega_max, attempts)
    if best is None:
        raise SolverError(f"γ_opt = {gamma_opt:.10g} (certified), but the controller LMI at γ_b = {gb:.6g} had "
                          f"no strictly feasible solution in any of {len(attempts)} attempts (unstable plant); "
                          "try a larger backoff or method='riccati'")
    diag = {"controller_attempts": attempts, "verification": best[1]}
    return best[0], diag, {"controller_solve": time.perf_counter() - t1}
