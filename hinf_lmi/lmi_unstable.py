"""LMI H∞ synthesis for plants with D21 invertible and ``Ã = A − B1 D21⁻¹ C2`` unstable (an unstable plant).

Used by :func:`hinf_lmi.lmi.lmi_synthesis` when Ã is not Hurwitz: mixed-sensitivity design (seed paper §4.4)
of an unstable plant G, whose poles are eigenvalues of Ã.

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
With ``n_u = 0`` it is the full-information problem of :func:`hinf_lmi.lmi.lmi_synthesis`.

The γ returned is certified outside the solver: the solver's ``S_u`` and ``R`` are made positive definite /
strictly coupled (``R ← V_u S_u⁻¹ V_uᵀ + ⌊R − V_u S_u⁻¹ V_uᵀ⌋``, eigenvalues floored at a small multiple of
``λ_max``) and the smallest γ at which both inequalities hold is found by Newton's method on
``λ_max(L0 − γ J)`` (convex, non-increasing; ``J ⪰ 0``) for each of the two inequalities.

Controller
----------
(With Ã Hurwitz :func:`hinf_lmi.lmi.lmi_synthesis` uses its exact-w observer instead.)  The controller is a
full-order controller ``K_a`` for the plant *augmented* with the exact measurement ``ξ_s = V_⊥ᵀ x``
(``V_⊥`` the orthonormal complement of ``V_u`` from the same Schur form), closed around an open-loop copy
``η_s' = A_s η_s + V_⊥ᵀ B1 D21⁻¹ y + V_⊥ᵀ B2 u`` that rebuilds ξ_s (the error obeys ``ε' = A_s ε``: stable
and uncontrollable from w, so the closed-loop transfer is that of the augmented loop).  For the augmented plant
``ker [C2a D21a] = range [V_u; −Ĉ V_u]``, so its projected S-inequality *is* the reduced one: the limit
``S → ∞`` on the stable block is realised exactly by the copy, and no LMI variable has to become large.
``K_a`` comes from the Scherer–Gahinet–Chilali change of variables (IEEE TAC 42 (1997) 896–911) at fixed
``γ_b`` (see :func:`_sgc_solve`).  The controller order is ``2n − n_u``.  (The Gahinet–Apkarian route with a
finite ``S = W⁻ᵀ blkdiag(S_u, λ P_s) W⁻¹`` was tried first: the λ needed scales with ``γ‖Ĉ V_s‖²`` and made
``X_cl`` numerically singular, cond > 1e17, on the first hand problem.)
"""

from __future__ import annotations

import time
from functools import lru_cache
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.linalg
import scipy.linalg.lapack

from .errors import InfeasibleError, InputError, SolverError
from .lmi import (
    CERTIFY_FLOORS,
    RECENTER_GAP,
    SOLVER_TOL,
    LmiSolution,
    _Compiled,
    _gamma_data,
    _lqr_coordinates,
    _r_lmi,
    _sym,
    normalize,
    split_plant,
)

#: Version tag of the compiled formulations below (part of the disk-cache key).
FORMULATION_TAG = "u1"
#: Bound on ‖Θ‖ (normalised coordinates) in the controller SDP.
TAUMAX = 1e6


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


def _s_data(N, T: np.ndarray) -> dict:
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
    return _sym(M)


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
    prob = cp.Problem(cp.Minimize(g), [_sym(MR) << 0, _sym(MS) << 0, _sym(Cpl) >> 0])
    return prob, p, {"R": R, "Su": Su, "g": g}


@lru_cache(maxsize=64)
def _gamma_problem_u(*dims: int) -> _Compiled:
    return _Compiled(("gamma", FORMULATION_TAG) + dims, lambda: _build_gamma_u(*dims))


# ----------------------------------------------------------------------------------------------------------
# certification
# ----------------------------------------------------------------------------------------------------------
def _newton_root(L0: np.ndarray, J: np.ndarray, g_hint: float) -> float:
    """Smallest γ (to ~1e-12 relative) with ``λ_max(L0 − γ J) ≤ 0``, for ``J ⪰ 0``; ``inf`` if none.

    ``f(γ) = λ_max(L0 − γ J)`` is convex and non-increasing, so Newton's method started left of the root
    converges monotonically from the left; the returned γ is checked to satisfy ``f(γ) ≤ 0``.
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


def _floor_psd(M: np.ndarray, floor: float) -> np.ndarray:
    w, U = np.linalg.eigh(_sym(M))
    return (U * np.maximum(w, floor)) @ U.T


def _regularize(R: np.ndarray, Su: np.ndarray, Vu: np.ndarray, floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Positive definite ``S_u`` and ``R`` with ``R − V_u S_u⁻¹ V_uᵀ ≻ 0``, close to the given ones."""
    nun = Su.shape[0]
    rmax = max(float(np.linalg.eigvalsh(_sym(R))[-1]), 1e-300)
    if nun == 0:
        return _floor_psd(R, floor * rmax), Su
    smax = max(float(np.linalg.eigvalsh(_sym(Su))[-1]), 1e-300)
    Su = _floor_psd(Su, floor * smax)
    P = Vu @ np.linalg.solve(Su, Vu.T)
    E = _floor_psd(R - P, floor * rmax)
    return _sym(P + E), Su


def certify_gamma_u(dR: dict, dS: dict, R: np.ndarray, Su: np.ndarray, g_hint: float) -> float:
    """Smallest γ certified by (a regularisation of) ``(R, S_u)`` for the reduced problem.

    For each eigenvalue floor in :data:`hinf_lmi.lmi.CERTIFY_FLOORS` (relative to ``λ_max``), ``S_u`` is made
    positive definite and ``R`` strictly coupled (:func:`_regularize`); the certified γ is the larger of the
    two Newton roots of the R- and S-inequalities.  The smallest over the floors is returned.
    """
    best = np.inf
    for floor in CERTIFY_FLOORS:
        Rf, Sf = _regularize(R, Su, dS["Vu"], floor)
        L0 = _r_lmi(dR["Ar"], dR["Q"], dR["C1a"], dR["B1r"], dR["D11a"], Rf, 0.0)
        J = L0 - _r_lmi(dR["Ar"], dR["Q"], dR["C1a"], dR["B1r"], dR["D11a"], Rf, 1.0)
        gR = _newton_root(L0, J, g_hint)
        gS = 0.0
        if Sf.shape[0]:
            L0s = _s_lmi(dS["Au"], dS["Chu"], dS["C1tu"], Sf, 0.0)
            Js = L0s - _s_lmi(dS["Au"], dS["Chu"], dS["C1tu"], Sf, 1.0)
            gS = _newton_root(L0s, Js, g_hint)
        best = min(best, max(gR, gS))
        if best <= g_hint * (1 + RECENTER_GAP):
            break
    return best


# ----------------------------------------------------------------------------------------------------------
# γ_opt
# ----------------------------------------------------------------------------------------------------------
def _solve_gamma(N, T0: np.ndarray, dims: tuple, tol: float) -> tuple[float, dict]:
    """min γ of the reduced problem with recentring; returns the certified γ and the best solve's data."""
    n, nza, nu, nw, nun, nz, ny = dims
    prob = _gamma_problem_u(*dims)
    best: dict = {"g": np.inf}
    solves = []
    for Tstart in (T0, np.eye(n)):
        T = Tstart
        for _attempt in range(3):
            dR = _gamma_data(N, T)
            dS = _s_data(N, T)
            vals = {k: dR[k] for k in ("Ar", "Q", "B1r")}
            if nza:
                vals.update(C1a=dR["C1a"], D11a=dR["D11a"])
            vals.update({k: dS[k] for k in ("Au", "C1tu", "Vu")})
            vals["CCu"] = _sym(dS["Chu"].T @ dS["Chu"])
            sol, info = prob.solve(vals, tol=tol)
            if not sol:
                sol, info = prob.solve(vals, tol=1e-6)
            solves.append(info)
            if not sol:
                break
            R, Su = _sym(sol["R"]), _sym(np.atleast_2d(sol["Su"]).reshape(nun, nun))
            gc = certify_gamma_u(dR, dS, R, Su, sol["g"])
            info["certified"] = gc
            if gc < best["g"]:
                best = {"g": gc, "T": T, "R": R, "Su": Su, "dR": dR, "dS": dS, "g_solver": sol["g"]}
            if abs(gc - sol["g"]) <= RECENTER_GAP * abs(gc):
                return best["g"], {**best, "solves": solves}
            w, U = np.linalg.eigh(R)
            w = np.maximum(w, 1e-6 * w[-1])
            T = T @ (U * np.sqrt(w))
        if np.isfinite(best["g"]):
            break
    return best["g"], {**best, "solves": solves}


def lmi_gamma_general(P: Any, nmeas: int, ncon: int, *, tol: float = SOLVER_TOL) -> tuple[float, dict]:
    """Certified optimal γ of the reduced LMI problem (see the module docstring).

    Returns
    -------
    gamma_opt : float
    info : dict
        The normalised plant, state basis and solver solution (used by the controller step).
    """
    A, B1, B2, C1, C2, D11, D12, D21, _D22 = split_plant(P, nmeas, ncon)
    n = A.shape[0]
    nw, nz, nu = B1.shape[1], C1.shape[0], B2.shape[1]
    if D21.shape[0] != D21.shape[1] or np.linalg.matrix_rank(D21) < D21.shape[0]:
        raise InputError(f"the LMI route needs D21 square and invertible; D21 has shape {D21.shape}: "
                         "use method='riccati'")
    Atil = A - B1 @ np.linalg.solve(D21, C2)
    ea = np.linalg.eigvals(Atil) if n else np.zeros(0)
    if n and np.min(np.abs(ea.real)) <= 1e-9 * max(1.0, np.max(np.abs(ea))):
        worst = ea[np.argmin(np.abs(ea.real))]
        raise InputError(f"A − B1·D21⁻¹·C2 has an eigenvalue on the imaginary axis ({worst:.4g}): P21 has an "
                         "imaginary-axis zero and the problem is singular")
    N = normalize(A, B1, B2, C1, C2, D11, D12, D21)
    T = _lqr_coordinates(N.A, N.B2, N.C1, N.D12)
    nun = int(np.sum(np.linalg.eigvals(N.A - N.B1 @ np.linalg.solve(N.D21, N.C2)).real > 0))
    dims = (n, nz - nu, nu, nw, nun, nz, nmeas)
    g, info = _solve_gamma(N, T, dims, tol)
    if not np.isfinite(g):
        st = info["solves"][-1]["status"] if info["solves"] else "no solve"
        raise SolverError(f"Clarabel could not solve the reduced γ-minimisation LMI (status {st})")
    info.update(N=N, dims=dims)
    return g, info


# ----------------------------------------------------------------------------------------------------------
# controller
# ----------------------------------------------------------------------------------------------------------
def _sgc_solve(plant: tuple, gb: float, rho: float, taumax: float, frac: float) -> tuple[tuple | None, dict]:
    """Scherer–Gahinet–Chilali (1997) change of variables at fixed γ_b; a full-order controller for ``plant``.

    Variables ``X, Y`` (Lyapunov blocks: X ↔ S, Y ↔ R) and ``Â, B̂, Ĉ, D̂``.  Stage 1 maximises the common
    margin t of the H∞ LMI and of ``[Y I; I X] ⪰ t I`` under ``‖[Â B̂; Ĉ D̂]‖ ≤ τ_max`` and
    ``tr X + tr Y ≤ ρ``; stage 2 keeps the H∞ LMI ⪯ −frac·t₁·I and maximises κ in ``X − κ I ⪰ Y⁻¹``, which keeps
    ``I − XY`` well conditioned and so the controller poles slow.  Reconstruction with ``M = I``,
    ``N = I − XY`` (``N Mᵀ = I − XY``):

        DK = D̂,  CK = Ĉ − DK C2 Y,  BK = N⁻¹ (B̂ − X B2 DK),
        AK = N⁻¹ (Â − N BK C2 Y − X B2 CK − X (A + B2 DK C2) Y).
    """
    A, B1, B2, C1, C2, D11, D12, D21 = plant
    n, nu, ny, nw, nz = A.shape[0], B2.shape[1], C2.shape[0], B1.shape[1], C1.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Ah, Bh = cp.Variable((n, n)), cp.Variable((n, ny))
    Ch, Dh = cp.Variable((nu, n)), cp.Variable((nu, ny))
    t, tau, kap = cp.Variable(), cp.Variable(), cp.Variable()
    AY = A @ Y + B2 @ Ch
    XA = X @ A + Bh @ C2
    Acl0 = A + B2 @ Dh @ C2
    M = cp.bmat([[AY + AY.T, Ah.T + Acl0, B1 + B2 @ Dh @ D21, (C1 @ Y + D12 @ Ch).T],
                 [Ah + Acl0.T, XA + XA.T, X @ B1 + Bh @ D21, (C1 + D12 @ Dh @ C2).T],
                 [(B1 + B2 @ Dh @ D21).T, (X @ B1 + Bh @ D21).T, -gb * np.eye(nw), (D11 + D12 @ Dh @ D21).T],
                 [C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2, D11 + D12 @ Dh @ D21, -gb * np.eye(nz)]])
    m = M.shape[0]
    Th = cp.bmat([[Ah, Bh], [Ch, Dh]])
    bounds = [_sym(cp.bmat([[tau * np.eye(n + nu), Th], [Th.T, tau * np.eye(n + ny)]])) >> 0, tau <= taumax,
              cp.trace(X) + cp.trace(Y) <= rho]
    I = np.eye(n)
    info: dict = {}
    p1 = cp.Problem(cp.Maximize(t), [_sym(M) << -t * np.eye(m), _sym(cp.bmat([[Y, I], [I, X]])) >> t * np.eye(2 * n),
                                     t <= gb] + bounds)
    try:
        p1.solve(solver="CLARABEL")
    except cp.error.SolverError:
        return None, {"stage1": "solver error"}
    info["stage1"] = p1.status
    if p1.status not in ("optimal", "optimal_inaccurate") or t.value is None or t.value <= 0:
        info["t1"] = None if t.value is None else float(t.value)
        return None, info
    t1 = float(t.value)
    info["t1"] = t1
    p2 = cp.Problem(cp.Maximize(kap), [_sym(M) << -frac * t1 * np.eye(m),
                                       _sym(cp.bmat([[Y, I], [I, X - kap * I]])) >> 0] + bounds)
    try:
        p2.solve(solver="CLARABEL")
        ok2 = p2.status in ("optimal", "optimal_inaccurate") and X.value is not None
    except cp.error.SolverError:
        ok2 = False
    info["stage2"] = p2.status if ok2 else "failed"
    if not ok2:  # fall back to the stage-1 solution
        p1.solve(solver="CLARABEL")
    info["kappa"] = float(kap.value) if ok2 else None
    Xv, Yv = _sym(X.value), _sym(Y.value)
    Nn = np.eye(n) - Xv @ Yv
    info["cond_N"] = float(np.linalg.cond(Nn))
    DK = np.atleast_2d(Dh.value).reshape(nu, ny)
    CK = np.atleast_2d(Ch.value).reshape(nu, n) - DK @ C2 @ Yv
    BK = np.linalg.solve(Nn, np.atleast_2d(Bh.value).reshape(n, ny) - Xv @ B2 @ DK)
    AK = np.linalg.solve(Nn, Ah.value - Nn @ BK @ C2 @ Yv - Xv @ B2 @ CK - Xv @ (A + B2 @ DK @ C2) @ Yv)
    return (AK, BK, CK, DK), info


def _controller_bases(N, T_lqr: np.ndarray):
    """State bases tried for the controller LMI: the LQR basis of the γ step, the normalised plant's own
    basis, and the diagonally balanced basis of A (LAPACK ``gebal``, scaling only)."""
    n = N.A.shape[0]
    yield "lqr", T_lqr
    yield "plant", np.eye(n)
    try:
        _ba, _lo, _hi, sc, info = scipy.linalg.lapack.dgebal(np.asarray(N.A, dtype=float), scale=1)
    except Exception:  # balancing is only a fallback
        return
    if info == 0 and np.all(np.isfinite(sc)) and np.any(sc != 1.0):
        yield "gebal", np.diag(np.asarray(sc, dtype=float))  # D⁻¹ A D balanced


#: (τ_max, ρ factor, stage-2 margin fraction) tried in turn for the controller SDP; the first controller that
#: verifies is returned.
CONTROLLER_ATTEMPTS = ((1e3, 20.0, 0.3), (1e4, 200.0, 0.3), (1e3, 20.0, 0.6), (1e5, 2e3, 0.3), (1e2, 20.0, 0.3))


def _verify_controller(P: Any, nmeas: int, ncon: int, K: tuple, bound: float, pole_limit: float) -> dict:
    """Closed loop with the original plant: stability, achieved norm and fastest controller pole."""
    import control as ct

    from .norms import hinf_norm, stability
    from .synthesis import closed_loop

    cl = closed_loop(P, ct.ss(*K), nmeas, ncon)
    st = stability(cl.A)
    g = hinf_norm(cl)[0] if st.stable else np.inf
    fast = float(np.max(np.abs(np.linalg.eigvals(K[0])))) if K[0].size else 0.0
    ok = bool(st.stable and st.certified and g <= bound and fast <= pole_limit)
    return {"ok": ok, "stable": bool(st.stable), "gamma": float(g), "fastest_pole": fast}


def lmi_synthesis_general(P: Any, nmeas: int, ncon: int, *, backoff: float = 1.01,
                          omega_max: float | None = None, gamma: float | None = None,
                          tol: float = SOLVER_TOL) -> LmiSolution:
    """Optimal γ and a controller at ``backoff × γ_opt`` for D21 invertible and Ã unstable.

    The controller is ``K = K_a`` closed around an open-loop copy of the stable part,
    ``η_s' = A_s η_s + V_⊥ᵀ B1 D21⁻¹ y + V_⊥ᵀ B2 u`` (``η_s − V_⊥ᵀ x`` then obeys ``ε' = A_s ε``, uncontrollable
    from w), where ``K_a`` is a full-order controller of the plant *augmented* with the exact measurement
    ``ξ_s = V_⊥ᵀ x``, designed at γ_b by the Scherer–Gahinet–Chilali LMI (see :func:`_sgc_solve`).  For the
    augmented plant the projected S-inequality is exactly the reduced one (only ``V_uᵀ X V_u`` enters), so no
    variable has to grow unboundedly.  Controller order ``2n − n_u``.  Several scalings of the controller LMI
    are tried (:data:`CONTROLLER_ATTEMPTS` in three state bases); the first controller that verifies on the
    original plant is returned, else the best one (the caller's verification then reports it).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant with ``D22 = 0``, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Numbers of measurements and controls.
    backoff : float
        The controller is designed at ``backoff × γ_opt`` (> 1).
    omega_max : float, optional
        Bandwidth scale of the fast-pole test used to choose among candidate controllers (mixsyn's
        ``GeneralizedPlant.omega_max``); default ``max(1, spectral radius of A)``.
    gamma : float, optional
        Design the controller at this γ (≥ γ_opt) instead of ``backoff × γ_opt``.
    tol : float
        Clarabel's tolerances for the γ minimisation.

    Returns
    -------
    LmiSolution
        ``gamma_opt`` (certified), ``K = (AK, BK, CK, DK)`` for the original plant, diagnostics (including
        the internal verification of the returned controller), timings.

    Raises
    ------
    InputError
        D21 not square invertible, or Ã with an eigenvalue on the imaginary axis.
    InfeasibleError
        ``gamma`` below γ_opt.
    SolverError
        The γ minimisation failed after its remedies, or no controller LMI was strictly feasible (the message
        gives the certified γ_opt).
    """
    t0 = time.perf_counter()
    A = np.asarray(P.A, dtype=float)
    n = A.shape[0]
    if omega_max is None:
        omega_max = float(max(1.0, np.max(np.abs(np.linalg.eigvals(A))))) if n else 1.0
    pole_limit = 1e3 * omega_max
    gamma_opt, info = lmi_gamma_general(P, nmeas, ncon, tol=tol)
    t1 = time.perf_counter()
    N, dims = info["N"], info["dims"]
    n, nza, nu, nw, nun, nz, ny = dims
    gb = backoff * gamma_opt if gamma is None else float(gamma)
    if gb < gamma_opt * (1 - 1e-9):
        raise InfeasibleError(f"γ = {gb:.6g} is below the optimal γ = {gamma_opt:.6g}: no controller achieves it")
    diag: dict = {"gamma_solves": info["solves"], "n_unstable": nun, "w0": N.w0, "gamma_b": gb,
                  "path": "reduced LMI (unstable Ã) + SGC controller on the plant augmented with the stable-part copy",
                  "solver_iterations": sum(s["iterations"] for s in info["solves"])}
    attempts = []
    best = None
    sw = np.sqrt(N.w0)
    for basis_name, Tc in _controller_bases(N, info["T"]):
        dS = _s_data(N, Tc)
        Ti = np.linalg.inv(Tc)
        A_, B1_, B2_, C1_, C2_ = Ti @ N.A @ Tc, Ti @ N.B1, Ti @ N.B2, N.C1 @ Tc, N.C2 @ Tc
        U = dS["U"]
        Vu, Vp = U[:, :nun], U[:, nun:]
        ns = n - nun
        # augmented measurement  [y − C2 V_⊥ ξ_s; ξ_s] = [C2 V_u V_uᵀ; V_⊥ᵀ] x + [D21; 0] w  (an invertible
        # recombination of [y; ξ_s] that keeps large entries of C2 on the stable directions out of the LMI)
        C2a = np.vstack([C2_ @ Vu @ Vu.T, Vp.T])
        D21a = np.vstack([N.D21, np.zeros((ns, nw))])
        Tm = np.block([[np.eye(ny), -C2_ @ Vp], [np.zeros((ns, ny)), np.eye(ns)]])
        plant = (A_, B1_, B2_, C1_, C2a, N.D11, N.D12, D21a)
        As = dS["Tschur"][nun:, nun:]
        Gy = Vp.T @ B1_ @ np.linalg.inv(N.D21)
        Gu = Vp.T @ B2_
        M = np.linalg.solve(Tc, info["T"])
        size = float(np.trace(M @ info["R"] @ M.T)) + float(np.trace(info["Su"])) + n
        for taumax, rho_f, frac in CONTROLLER_ATTEMPTS:
            Ka, sinfo = _sgc_solve(plant, gb, rho_f * size, taumax, frac)
            sinfo.update(basis=basis_name, taumax=taumax, rho_factor=rho_f, frac=frac)
            attempts.append(sinfo)
            if Ka is None:
                continue
            AKa, BKa, CKa, DKa = Ka
            DKa, BKa = DKa @ Tm, BKa @ Tm
            Dy, De = DKa[:, :ny], DKa[:, ny:]
            By, Be = BKa[:, :ny], BKa[:, ny:]
            # close the copy  η_s' = A_s η_s + V_⊥ᵀ B1 D21⁻¹ y + V_⊥ᵀ B2 u  around K_a (inputs [y; η_s])
            AK = np.block([[AKa, Be], [Gu @ CKa, As + Gu @ De]])
            BK = np.vstack([By, Gy + Gu @ Dy])
            CK = np.hstack([CKa, De])
            DK = Dy
            # undo the scaling: K(s) = Su · Ks(s / w0)
            K = (AK * N.w0, BK * sw, N.Su @ CK * sw, N.Su @ DK)
            ver = _verify_controller(P, nmeas, ncon, K, gb * (1 + 1e-6), pole_limit)
            sinfo["verification"] = ver
            if best is None or (ver["ok"], -ver["gamma"]) > (best[1]["ok"], -best[1]["gamma"]):
                best = (K, ver)
            if ver["ok"]:
                break
        if best is not None and best[1]["ok"]:
            break
    diag["controller_attempts"] = attempts
    if best is None:
        raise SolverError(f"γ_opt = {gamma_opt:.10g} (certified), but the controller LMI at γ_b = {gb:.6g} had "
                          f"no strictly feasible solution in any of {len(attempts)} attempts (unstable plant); "
                          "try a larger backoff or method='riccati'")
    diag["verification"] = best[1]
    t2 = time.perf_counter()
    return LmiSolution(gamma_opt=float(gamma_opt), K=best[0], diagnostics=diag,
                       timings={"setup": 0.0, "gamma_solve": t1 - t0, "controller_solve": t2 - t1})
