"""The full-information route of the LMI method: plants with ``D21`` invertible and ``A − B1 D21⁻¹ C2`` Hurwitz.

Gahinet & Apkarian, "A linear matrix inequality approach to H∞ control", Int. J. Robust Nonlinear Control 4
(1994) 421–448, Thm 4.3, for the mixed-sensitivity problems of the seed paper (§4.4): ``D21 = I`` and, with a
stable plant and weights, ``Ã = A − B1 D21⁻¹ C2`` is Hurwitz, so the S-inequality is a Lyapunov inequality that
any ``S = λ P`` with λ → ∞ satisfies, the coupling drops out, and the optimal γ is that of the full-information
problem, given by the R-inequality alone (:func:`gamma_step`).  The controller at γ_b (:func:`controller_step`)
is an observer that reconstructs w exactly from the measurement, running a full-information gain: the central
one from the R-inequality's Riccati equation (:func:`central_fi_gain`), or that of the κ-bounded controller LMI.
See :mod:`hinf_lmi.methods.lmi` for the whole route.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache

import cvxpy as cp
import numpy as np
import scipy.linalg

from ..._linalg import block, cond_orthogonal_columns, cond_sym, eigh, eigvals, eigvalsh, sym
from ...errors import InputError, SolverError
from ...plant import PlantBlocks
from .certify import RECENTER_GAP, certify_gamma_r, certify_gamma_x, gamma_data, r_lmi, self_certified
from .compiled import SOLVER_TOL, CompiledProblem
from .scaling import Normalized, lqr_coordinates, normalize_blocks

__all__ = ["CENTRAL_EPS", "CENTRAL_POLE_FACTOR", "FullInformationState", "central_fi_gain", "controller_problem",
           "controller_step", "gamma_problem", "gamma_problem_sf", "gamma_step", "new_controller_problem",
           "new_gamma_problem", "new_gamma_problem_sf"]

#: Relative margin of strictness used in the controller LMI (LMI ≤ −margin·γ_b·I).
STRICT_MARGIN = 1e-7
#: A γ solve is trusted only if its primal and dual objectives agree to this (relative to max(1, γ)).
TRUST_GAP = 1e-7
#: The tolerance a failed γ solve is retried with.
LOOSE_TOL = 1e-6
#: Iteration limit of a γ solve.  Solves converge in 15–40 iterations; on ill-conditioned high-order plants the
#: duality gap reaches 1e-12 by iteration 30 while the feasibility residual stalls at 1e-8 and Clarabel wanders on
#: to 95 iterations (1 s each at n = 50).  The iterate at the limit is kept: its γ is certified (or polished)
#: outside the solver like any other.
GAMMA_MAX_ITER = 50
#: From this many states on, the γ solve runs at tolerance :data:`COARSE_TOL` (at n = 50 an interior-point iteration
#: costs about a second; 1e-6 takes ~16 iterations where 1e-9 takes 25–50) and its γ is certified and polished by the
#: Riccati bisection (:func:`_polish_gamma`, certified in the LMI), which gives γ_opt to ~1e-7 either way.
COARSE_STATES = 30
COARSE_TOL = 1e-6
#: Up to this many states the first γ solve runs without Clarabel's iterative refinement (a quarter of a
#: millisecond-long solve) and is kept only when it passes the test of a trusted solve; otherwise it is discarded
#: and the search runs as if it had not been made (:func:`_unrefined_solve`).
UNREFINED_STATES = 12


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
    prob = cp.Problem(cp.Minimize(g), [sym(M) << 0, R >> 0])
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
    cons = [sym(M) << -marg * np.eye(n + nw + nz), sym(N) >> 0, cp.trace(R) <= rho * n]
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
    prob = cp.Problem(cp.Minimize(g), [sym(M) << 0, R >> 0])
    return prob, {"A": A, "B1": B1, "B2": B2, "C1": C1, "D11": D11, "D12": D12}, {"R": R, "W": W, "g": g}


def new_gamma_problem(n: int, nza: int, nu: int, nw: int) -> CompiledProblem:
    """A fresh (not yet compiled) γ problem of the normalised R-inequality for these dimensions."""
    return CompiledProblem(("gamma", n, nza, nu, nw), lambda: _build_gamma(n, nza, nu, nw))


def new_gamma_problem_sf(n: int, nz: int, nu: int, nw: int) -> CompiledProblem:
    """A fresh γ problem of the state-feedback form (the fallback for cheap control)."""
    return CompiledProblem(("gamma_sf", n, nz, nu, nw), lambda: _build_gamma_sf(n, nz, nu, nw))


def new_controller_problem(n: int, nz: int, nu: int, nw: int) -> CompiledProblem:
    """A fresh κ-bounded full-information controller LMI."""
    return CompiledProblem(("controller", n, nz, nu, nw), lambda: _build_controller(n, nz, nu, nw))


#: The problems of a process, compiled (or loaded) once per structure and reused by every re-design.
gamma_problem = lru_cache(maxsize=64)(new_gamma_problem)
gamma_problem_sf = lru_cache(maxsize=64)(new_gamma_problem_sf)
controller_problem = lru_cache(maxsize=64)(new_controller_problem)


#: Relative regularisation of the central full-information Riccati equation (its solution then satisfies the
#: R-inequality strictly, by this margin relative to the equation's scale).
CENTRAL_EPS = 1e-9


def central_fi_gain(A: np.ndarray, B1: np.ndarray, B2: np.ndarray, C1: np.ndarray, D11: np.ndarray, nza: int,
                    gb: float, *, schur: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, float] | None:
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

    The stable invariant subspace comes from the Hamiltonian's eigenvectors (fast), or with ``schur`` from its
    ordered real Schur form (orthonormal basis, Laub 1979: accurate where the eigenvectors are nearly dependent,
    as when γ is within 1e-5 of γ_opt; the γ polishing uses it).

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
    M = block([[-gb * np.eye(nza), D11a], [D11a.T, -gb * np.eye(nw)]])
    try:
        if eigvalsh(M)[-1] >= 0:       # ‖D11a‖ ≥ γ_b: no solution at this γ
            return None
        Nm = -np.linalg.inv(M)
        N11, N12, N22 = Nm[:nza, :nza], Nm[:nza, nza:], Nm[nza:, nza:]
        Ah = Ar + B1r @ N12.T @ C1a
        G = sym(C1a.T @ N11 @ C1a)
        Wm = sym(B1r @ N22 @ B1r.T - gb * B2 @ B2.T)
        # balance the equation: X = c·Y with c = sqrt(‖Ĝ‖/‖Ŵ‖) gives Y's equation the weights c·Ŵ and Ĝ/c of
        # equal size (a symplectic similarity of the Hamiltonian; with cheap control ‖Ŵ‖/‖Ĝ‖ reaches 1e8 and the
        # unbalanced Hamiltonian's eigenvalues near the imaginary axis come out with the wrong sign)
        gmax, wmax = float(np.max(np.abs(G))), float(np.max(np.abs(Wm)))
        c = float(np.sqrt(gmax / wmax)) if gmax > 0 and wmax > 0 else 1.0
        Wc, Gc = c * Wm, G / c
        scale = max(1.0, float(np.max(np.abs(Gc))), float(np.max(np.abs(Wc))))
        reg = CENTRAL_EPS * scale * np.eye(n)
        H = block([[Ah, Wc], [-(Gc + reg), -Ah.T]])
        if schur:
            Ts, Zs, sdim = scipy.linalg.schur(H, output="real", sort="lhp")
            w = scipy.linalg.eigvals(Ts)
            if sdim != n or not np.all(np.abs(w.real) > 0):
                return None                      # eigenvalues on the imaginary axis: γ_b ≤ γ_opt
            V1, V2 = Zs[:n, :n], Zs[n:, :n]
        else:
            w, V = np.linalg.eig(H)
            order = np.argsort(w.real)
            stable = order[:n]
            if not (np.all(w.real[stable] < 0) and np.all(w.real[order[n:]] > 0)):
                return None                      # eigenvalues on the imaginary axis: γ_b ≤ γ_opt
            V1, V2 = V[:n, stable], V[n:, stable]
        Y = sym(np.real(np.linalg.solve(V1.T, V2.T)).T)     # an ill-conditioned V1 shows in the residual
        if eigvalsh(Y)[0] < -1e-9 * max(1.0, float(np.max(np.abs(Y)))):
            return None
        res = Ah.T @ Y + Y @ Ah + Y @ Wc @ Y + Gc
        if not np.isfinite(res).all() or np.max(np.abs(res + reg)) > 1e-6 * scale * max(1.0, np.max(np.abs(Y))) ** 2:
            return None
        X = c * Y
        # margin of the Riccati inequality of X (unregularised Ĝ): ≈ c·ε·scale > 0 when it holds strictly
        margin = float(c * eigvalsh(-sym(res))[0]) if n else 0.0
    except (np.linalg.LinAlgError, ValueError):
        return None
    F = -C1b - gb * B2.T @ X
    L = -D11b.reshape(nu, nw)
    return F, L, X, margin


#: The central gain is kept only if its controller's fastest pole is within this factor of ω_max; otherwise the
#: κ-bounded controller LMI is solved (on the reference set its controllers' poles stay below 8·ω_max, while the
#: central one reaches 750·ω_max on a few problems: within the 1e3 limit, but needlessly fast).
CENTRAL_POLE_FACTOR = 10.0


def _observer_controller(N: Normalized, Tc: np.ndarray, Ac: np.ndarray, B1c: np.ndarray, B2c: np.ndarray,
                         F: np.ndarray, Lc: np.ndarray) -> tuple:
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



#: Relative width of the bracket at which :func:`_polish_gamma` stops, and how many trials in a row with a Riccati
#: solution that certifies nothing better it makes before giving up.
POLISH_RTOL = 1e-9
POLISH_MAX_MISSES = 6


def _polish_gamma(N: Normalized, T: np.ndarray, nza: int, g_hi: float, g_lo: float) -> tuple:
    """Lower a certified upper bound ``g_hi`` on γ_opt when no solve was trusted (AlmostSolved, loosened
    tolerance or the state-feedback form, whose R can certify a γ up to ~1e-5 above the optimum).

    Bisection on γ in ``[g_lo, g_hi]``: at each trial γ the stabilising solution X of the R-inequality's
    Riccati equation (:func:`central_fi_gain`, in the coordinates T of the best solve) gives ``R = X⁻¹``, which
    is certified in the R-inequality by eigenvalues like any solver R (:func:`certify_gamma_r`).  No stabilising
    solution raises the lower end; one that exists lowers the search's upper end (γ_opt is below it), and the
    certified bound whenever its R certifies a lower γ.  Stops when the bracket is narrower than
    :data:`POLISH_RTOL` or after :data:`POLISH_MAX_MISSES` trials in a row that certify nothing new.
    Returns ``(γ, R, steps, γ_no)``: the best certified γ and its R (``None`` if nothing improved), and the largest
    trial γ without a stabilising solution (the bracket's lower end; ``g_lo`` if none).
    """
    Ti = np.linalg.inv(T)
    Ac, B1c, B2c, C1c = Ti @ N.A @ T, Ti @ N.B1, Ti @ N.B2, N.C1 @ T
    data = gamma_data(N, T)
    lo, up, hi, R_best, steps, misses = g_lo, g_hi, g_hi, None, 0, 0
    while up - lo > POLISH_RTOL * up and misses < POLISH_MAX_MISSES:
        gt = 0.5 * (lo + up)
        steps += 1
        cen = central_fi_gain(Ac, B1c, B2c, C1c, N.D11, nza, gt, schur=True)
        if cen is None:
            lo = gt
            continue
        up = gt
        gc, Rc = _certify_riccati(data, cen[2], gt)
        if gc < hi:
            hi, R_best, misses = gc, Rc, 0
        else:
            misses += 1
    return hi, R_best, steps, lo


def _certify_riccati(data: dict, X: np.ndarray, g: float) -> tuple[float, np.ndarray | None]:
    """Certified γ of ``R = X⁻¹`` (X a stabilising Riccati solution at γ = g): the better of the R-form
    (:func:`certify_gamma_r` of the computed inverse) and the X-form (:func:`certify_gamma_x`, no inverse)."""
    try:
        R = np.linalg.inv(X)
        gr, Rr = certify_gamma_r(data, R, g)
    except np.linalg.LinAlgError:
        return np.inf, None
    if gr <= g * (1 + RECENTER_GAP):
        return gr, Rr
    gx = certify_gamma_x(data, X, g)
    return (gx, sym(R)) if gx < gr else (gr, Rr)


#: A γ certified by the Riccati polishing is accepted without further conic solves when within this of the solver's
#: γ, of a γ without a stabilising Riccati solution and of any solve reported Solved (a tenth of the acceptance gap
#: ``GAMMA_GAP_MAX``).
POLISH_ACCEPT = 1e-5
#: Relative steps above the solver's γ at which :func:`_riccati_upper` looks for a certified upper bound.
UPPER_STEPS = (1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1)


def _riccati_upper(N: Normalized, T: np.ndarray, nza: int, g_solver: float) -> tuple[tuple, list]:
    """A certified upper bound on γ_opt near the solver's γ when no solver R certified one.

    At ``γ = g_solver·(1 + δ)`` for δ in :data:`UPPER_STEPS` the stabilising solution X of the R-inequality's
    Riccati equation (:func:`central_fi_gain` from the Hamiltonian's Schur form, in the coordinates T) gives
    ``R = X⁻¹``, certified in the R-inequality by eigenvalues (:func:`_certify_riccati`: the R-form, else the
    X-form); the first certified γ is returned as
    ``((γ, T, R), tried)`` (``γ = inf`` when none certifies).
    """
    Ti = np.linalg.inv(T)
    Ac, B1c, B2c, C1c = Ti @ N.A @ T, Ti @ N.B1, Ti @ N.B2, N.C1 @ T
    data = gamma_data(N, T)
    tried = []
    for delta in UPPER_STEPS:
        gt = g_solver * (1 + delta)
        cen = central_fi_gain(Ac, B1c, B2c, C1c, N.D11, nza, gt, schur=True)
        gc, Rc = _certify_riccati(data, cen[2], gt) if cen is not None else (np.inf, None)
        tried.append({"gamma": gt, "riccati_solution": cen is not None, "certified": gc})
        if np.isfinite(gc):
            return (gc, T, Rc), tried
    return (np.inf, None, None), tried


@dataclass(frozen=True)
class FullInformationState:
    """What :func:`gamma_step` hands to :func:`controller_step`: the normalised plant and the best γ solve."""

    N: Normalized
    nza: int
    T: np.ndarray      # state basis of the best solve
    R: np.ndarray      # its (regularised) certifying R
    lqr_basis: np.ndarray  # the LQR basis the first solve ran in (Tᵀ X2 T = I)


def _tried(solves: list) -> str:
    """The γ solves in a message: form, tolerance and Clarabel's status of each."""
    return "; ".join(f"{s.get('form', 'R-inequality')} at tol {s['tol']:g}: {s['status']}" for s in solves)


def _gamma_values(data: dict, nza: int) -> dict:
    """The compiled γ problem's parameter values from :func:`gamma_data` (without the z_a blocks when nza = 0)."""
    vals = dict(data)
    if not nza:
        vals.pop("C1a")
        vals.pop("D11a")
    return vals


def _objectives_agree(info: dict, g: float) -> bool:
    """Whether a solve's primal and dual objectives agree to :data:`TRUST_GAP` (relative to max(1, γ))."""
    return bool(abs(info["obj_primal"] - info["obj_dual"]) <= TRUST_GAP * max(1.0, abs(g)))


def _unrefined_solve(gprob: CompiledProblem, N: Normalized, T: np.ndarray, nza: int,
                     tol: float) -> tuple[tuple, dict, dict]:
    """The γ solve in the coordinates ``T`` without Clarabel's iterative refinement: ``((γ, T, R), data, info)``
    when it is trusted — Solved at ``tol``, its γ certified (:func:`~hinf_lmi.methods.lmi.certify.certify_gamma_r`)
    within :data:`RECENTER_GAP` and its primal and dual objectives within :data:`TRUST_GAP`, the test
    :func:`gamma_step` applies to its own first solve — else ``((inf, None, None), data, info)`` with the reason
    in ``info["rejected"]``."""
    data = gamma_data(N, T)
    sol, info = gprob.solve(_gamma_values(data, nza), tol=tol, max_iter=GAMMA_MAX_ITER, decompose=False,
                            refine=False)
    info = dict(info, tol=tol)
    if not sol or info["status"] != "Solved":
        return (np.inf, None, None), data, dict(info, rejected=f"status {info['status']}")
    gc, Rc = certify_gamma_r(data, sol["R"], sol["g"])
    if not self_certified(gc, sol["g"]):
        return (np.inf, None, None), data, dict(info, rejected=f"certified γ {gc:.10g}, solver's {sol['g']:.10g}")
    if not _objectives_agree(info, sol["g"]):
        return (np.inf, None, None), data, dict(info, rejected="primal and dual objectives differ")
    return (gc, T, Rc), data, info


def gamma_step(b: PlantBlocks, tol: float = SOLVER_TOL,
               scaled: bool = False) -> tuple[float, FullInformationState, dict, dict]:
    """Certified γ_opt of the full-information problem (the R-inequality alone).

    A solve is trusted only when Clarabel reports it Solved at the requested tolerance and its own γ is
    certified (:func:`~hinf_lmi.methods.lmi.certify.certify_gamma_r`), with primal and dual objectives agreeing,
    and no Solved solve reached a lower γ.  A solve whose R certifies nothing (R near-singular at the
    optimum) is certified from the R-inequality's Riccati equation just above its γ (:func:`_riccati_upper`) and
    polished (:func:`_polish_gamma`), accepted within :data:`POLISH_ACCEPT` of the solver's γ, of the γ where the
    Riccati equation stops having a stabilising solution and of any Solved γ; otherwise
    the problem is re-solved in coordinates recentred on the solution, then in block-balanced coordinates, and
    the best certified γ is polished.  Where that certifies nothing and Clarabel stopped with a numerical error,
    the whole search is repeated with every solve in variables scaled to unit column norms (``scaled``).
    Up to :data:`UNREFINED_STATES` states a first solve without Clarabel's iterative refinement is tried and kept
    only when it passes the same test (:func:`_unrefined_solve`).

    Returns
    -------
    (gamma_opt, state, diagnostics, timings)

    Raises
    ------
    SolverError
        No solve certified any γ after loosening the tolerance and recentring.
    """
    t0 = time.perf_counter()
    n, nw, nz, nu = b.n, b.nw, b.nz, b.nu
    N = normalize_blocks(b)
    nza = nz - nu
    T = T_lqr = lqr_coordinates(N.A, N.B2, N.C1, N.D12)
    t_setup = time.perf_counter() - t0
    gprob = gamma_problem(n, nza, nu, nw)
    diag: dict = {"path": "full-information", "w0": N.w0, "cond_T": cond_orthogonal_columns(T)}
    solves = []
    best = (np.inf, None, None)
    t1 = time.perf_counter()
    # Documented remedy for a failed or inaccurate solve: loosen the tolerance once; recentre on the returned R
    # (coordinates in which it is the identity) and re-solve; failing that, restart from the block-balanced
    # coordinates of the generalized plant.
    g_solver = np.inf   # smallest γ any solve returned (the lower end of the polishing bracket)
    g_trusted = np.inf  # smallest γ of a solve reported Solved
    # large problems: a coarse conic solve (each interior-point iteration costs O(n⁶)), its γ polished by the
    # certified Riccati bisection
    tol0 = max(tol, COARSE_TOL) if n >= COARSE_STATES else tol
    T_solver = T        # coordinates of the solve that returned g_solver
    converged = polish_now = False
    if n <= UNREFINED_STATES and not scaled:
        quick, data, info = _unrefined_solve(gprob, N, T, nza, tol0)
        data_T = T
        if np.isfinite(quick[0]):
            best, converged = quick, True
            solves.append(info)
        else:
            diag["gamma_unrefined_solve"] = info   # discarded: the search below runs as without it
    for T0 in () if converged else (T, np.eye(n)):
        T = T0
        for _attempt in range(3):
            data, data_T = gamma_data(N, T), T
            vals = _gamma_values(data, nza)
            for stol in dict.fromkeys((tol0, max(tol0, LOOSE_TOL))):
                sol, info = gprob.solve(vals, tol=stol, max_iter=GAMMA_MAX_ITER, accept_max_iter=True,
                                        decompose=False, scaled=scaled)  # the R-inequality is dense in R
                solves.append(dict(info, tol=stol))
                if sol:
                    break
            if not sol:
                Ti = np.linalg.inv(T)
                sfp = gamma_problem_sf(n, nz, nu, nw)
                sol, info = sfp.solve({"A": Ti @ N.A @ T, "B1": Ti @ N.B1, "B2": Ti @ N.B2, "C1": N.C1 @ T,
                                       "D11": N.D11, "D12": N.D12}, tol=tol, scaled=scaled)
                solves.append(dict(info, tol=tol, form="state-feedback"))
            if not sol:
                break
            gc, Rc = certify_gamma_r(data, sol["R"], sol["g"])
            if sol["g"] < g_solver:
                g_solver, T_solver = sol["g"], T
            if solves[-1]["status"] == "Solved" and "form" not in solves[-1]:
                g_trusted = min(g_trusted, sol["g"])
            if gc < best[0]:
                best = (gc, T, Rc)
            last = solves[-1]
            own_certified = self_certified(gc, sol["g"]) and gc <= best[0]
            # Trusted (converged): a solve of the normalised R-inequality at the requested tolerance whose γ is
            # itself certified (its R satisfies the inequality at that γ), with primal and dual objectives
            # agreeing, and no other solve certifying a lower γ.  The state-feedback fallback is never trusted
            # (on badly scaled problems its Solved γ was 3e-5 high although self-certified): its certified γ is
            # polished instead (_polish_gamma).  A solve reported Solved at a lower γ than the one certified
            # here also sends it to polishing.  A solve (objectives agreeing to its tolerance) whose R
            # certifies nothing (R near-singular) is first certified from the R-inequality's Riccati equation
            # and polished, in coordinates recentred on its R (milliseconds, where more conic solves cost a
            # second at n = 50 and often fail): accepted when within POLISH_ACCEPT of this solve's γ, of a γ at
            # which the Riccati equation has no stabilising solution and of any Solved γ.  Anything else is re-solved in
            # recentred coordinates (then, if nothing was certified, in the block-balanced ones), and the best
            # certified γ is polished.
            agree = _objectives_agree(last, sol["g"])
            if (own_certified and "form" not in last and last["tol"] == tol0 and agree
                    and gc <= g_trusted * (1 + RECENTER_GAP)):
                converged = True
                break
            if own_certified and "form" in last:
                polish_now = True
                break
            near = (abs(last["obj_primal"] - last["obj_dual"])
                    <= max(TRUST_GAP, 10 * last["tol"]) * max(1.0, abs(sol["g"])))
            if not own_certified and "form" not in last and near:
                # in the coordinates recentred on the solver's R (where R ≈ I) the Riccati solution is best
                # conditioned
                wq, Uq = eigh(sym(sol["R"]))
                Tq = T @ (Uq * np.sqrt(np.maximum(wq, 1e-6 * wq[-1])))
                quick, bracket = _riccati_upper(N, Tq, nza, sol["g"])
                if np.isfinite(quick[0]):
                    g_new, R_new, steps, g_no = _polish_gamma(N, Tq, nza, quick[0], sol["g"] * (1 - 1e-4))
                    if R_new is not None:
                        quick = (g_new, Tq, R_new)
                    diag["gamma_riccati_bracket"] = bracket
                    diag["gamma_polish"] = {"gamma_before": bracket[-1]["certified"], "gamma_after": quick[0],
                                            "steps": steps, "gamma_no_riccati_solution": g_no}
                    if quick[0] < best[0]:
                        best = quick
                    if (best[0] <= min(g_trusted, g_no, sol["g"]) * (1 + POLISH_ACCEPT)
                            and g_no > sol["g"] * (1 - 1e-4)):
                        converged = True
                        break
            w, U = eigh(sym(sol["R"]))
            w = np.maximum(w, 1e-6 * w[-1])
            T = T @ (U * np.sqrt(w))
        if converged or polish_now or np.isfinite(best[0]):
            break   # the block-balanced coordinates only when these certified nothing; otherwise polish
    if not converged and not np.isfinite(best[0]) and np.isfinite(g_solver):
        # documented remedy when a solve returned a γ but no R certified one (near-singular R whose floored
        # eigenvalues leave a direction the γ-terms do not reach): an upper bracket from the R-inequality's
        # Riccati equation above the solver's γ, certified like a solver R, then polished
        best, bracket = _riccati_upper(N, T_solver, nza, g_solver)
        diag["gamma_riccati_bracket"] = bracket
    if not converged and np.isfinite(best[0]):
        # documented remedy for inaccurate solves: polish the certified γ (see _polish_gamma)
        g_new, R_new, steps, _g_no = _polish_gamma(N, best[1], nza, best[0], min(g_solver, best[0]) * (1 - 1e-4))
        diag["gamma_polish"] = {"gamma_before": best[0], "gamma_after": g_new, "steps": steps}
        if R_new is not None:
            best = (g_new, best[1], R_new)
    t_gamma = time.perf_counter() - t1
    gamma_opt = best[0]
    diag["gamma_solves"] = solves
    diag["solver_iterations"] = sum(s["iterations"] for s in solves)
    if not np.isfinite(gamma_opt) and not scaled and any(s["status"] == "NumericalError" for s in solves):
        # documented remedy for Clarabel's numerical errors: the whole search again in variables scaled to unit
        # column norms (its own equilibration does not always recover), the failed solves kept in the record
        try:
            g2, state2, diag2, timings2 = gamma_step(b, tol, scaled=True)
        except SolverError as exc:
            raise SolverError(f"{exc} (unscaled: {_tried(solves)})") from None
        diag2["gamma_solves"] = solves + diag2["gamma_solves"]
        diag2["solver_iterations"] += diag["solver_iterations"]
        timings2["gamma_solve"] += t_gamma       # the unscaled search's time too
        return g2, state2, diag2, timings2
    if not np.isfinite(gamma_opt):
        tried = _tried(solves)
        bracket = diag.get("gamma_riccati_bracket")
        extra = (f"; the Riccati equation of the R-inequality certified no γ up to {bracket[-1]['gamma']:.6g}"
                 if bracket else "")
        again = ", then all again in variables scaled to unit column norms" if scaled else ""
        raise SolverError(f"Clarabel could not solve the γ-minimisation LMI: no γ was certified after "
                          f"{len(solves)} solves in the LQR, recentred and block-balanced coordinates{again} "
                          f"({tried}){extra}; try method='riccati'")
    # the solver's (uncertified) lower estimate: dual objectives of the solves Clarabel reports as Solved
    duals = [s["obj_dual"] for s in solves if s["status"] == "Solved"]
    diag["gamma_dual_bound"] = max(duals) if duals else float("nan")
    best_data = data if best[1] is data_T else gamma_data(N, best[1])
    diag["lmi_min_eig_gamma"] = float(eigvalsh(-r_lmi(**best_data, R=sym(best[2]), g=gamma_opt))[0])
    t_compile = sum(s["compile_time"] for s in solves)
    diag["compile_time"] = t_compile
    # cvxpy compilation (or loading it from the disk cache) counts as setup, not as solve time
    timings = {"setup": t_setup + t_compile, "gamma_solve": t_gamma - t_compile}
    return (float(gamma_opt), FullInformationState(N=N, nza=nza, T=best[1], R=best[2], lqr_basis=T_lqr), diag,
            timings)


def controller_step(b: PlantBlocks, state: FullInformationState, gb: float, *, omega_max: float,
                    controller: str = "central") -> tuple[tuple, dict, dict, bool]:
    """The output-feedback controller at ``γ_b`` (original units) from the γ step's normalised plant and R.

    Parameters
    ----------
    b : PlantBlocks
        The plant (``D22 = 0``).
    state : FullInformationState
        From :func:`gamma_step`.
    gb : float
        The design γ (≥ γ_opt).
    omega_max : float
        Bandwidth scale: the central gain is kept only if its controller's poles stay below
        ``CENTRAL_POLE_FACTOR × omega_max``.
    controller : {"central", "lmi"}
        ``"central"``: the central gain of the R-inequality's Riccati equation (no conic solve), falling back to
        the κ-bounded controller LMI when that gain is unreliable or needlessly fast; ``"lmi"``: the controller LMI
        directly.

    Returns
    -------
    (K, diagnostics, timings, lmi_untried)
        ``K = (AK, BK, CK, DK)``; ``lmi_untried`` is True when the central gain was delivered without trying the
        controller LMI (which a caller may then try if the central controller does not verify).

    Raises
    ------
    SolverError
        The controller LMI failed and no central controller exists.
    """
    if controller not in ("central", "lmi"):
        raise InputError(f"controller = {controller!r}; use 'central' or 'lmi'")
    N, nza, n = state.N, state.nza, b.n
    nw, nz, nu = b.nw, b.nz, b.nu
    diag: dict = {}
    t2 = time.perf_counter()
    w, U = eigh(sym(state.R))
    w = np.maximum(w, 1e-6 * w[-1])
    Tr = state.T @ (U * np.sqrt(w))      # coordinates in which the γ solve's R is (nearly) the identity
    F = None
    compile_ctrl = 0.0
    iterations = 0
    central = None      # (K, F, L, X, margin) of the central controller, when it exists
    if controller == "central":
        Tc = Tr
        Ti = np.linalg.inv(Tc)
        Ac, B1c, B2c, C1c = Ti @ N.A @ Tc, Ti @ N.B1, Ti @ N.B2, N.C1 @ Tc
        cen = central_fi_gain(Ac, B1c, B2c, C1c, N.D11, nza, gb)
        if cen is None:
            # the Hamiltonian's eigenvectors are nearly dependent (high-order, ill-conditioned plants): its
            # ordered Schur form instead, before the (much costlier) controller LMI
            cen = central_fi_gain(Ac, B1c, B2c, C1c, N.D11, nza, gb, schur=True)
        if cen is not None:
            central = (_observer_controller(N, Tc, Ac, B1c, B2c, cen[0], cen[1]),) + cen
            fastest = float(np.max(np.abs(eigvals(central[0][0])))) if n else 0.0
            diag["central_fastest_pole"] = fastest
            if fastest <= CENTRAL_POLE_FACTOR * omega_max:
                K, F, Lc, X, margin = central
                diag["controller_form"] = "central (Riccati equation of the R-inequality)"
    lmi_untried = F is not None
    if F is None:
        cprob = controller_problem(n, nz, nu, nw)
        # Documented remedy for a failed controller solve: relax the bound on R and the tolerance, then retry in
        # the coordinates of the γ solve (not recentred) and in the plant's block-balanced coordinates; failing
        # all of them, deliver the central controller (its poles are then only held to the 1e3·ω_max limit of
        # the verification).
        attempts = [(Tr, 1e4, 1e-8), (Tr, 1e8, 1e-7), (state.T, 1e4, 1e-8), (np.eye(n), 1e6, 1e-7)]
        for Tc, rho, ctol in attempts:
            Ti = np.linalg.inv(Tc)
            Ac, B1c, B2c, C1c = Ti @ N.A @ Tc, Ti @ N.B1, Ti @ N.B2, N.C1 @ Tc
            vals = {"A": Ac, "B1": B1c, "B2": B2c, "C1": C1c, "D11": N.D11, "D12": N.D12, "gb": gb,
                    "marg": STRICT_MARGIN * gb, "rho": rho}
            csol, cinfo = cprob.solve(vals, tol=ctol)
            compile_ctrl += cinfo["compile_time"]
            iterations += cinfo["iterations"]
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
        diag["cond_R"] = cond_sym(X) if n else 1.0     # R = X⁻¹: the same condition number
        diag["lmi_min_eig_controller"] = margin
    else:
        Rc, Wc, Lc = sym(csol["R"]), csol["W"], np.atleast_2d(csol["L"]).reshape(nu, nw)
        diag["controller_form"] = "controller LMI (κ-bounded full information)"
        diag["cond_R"] = float(np.linalg.cond(Rc))
        F = np.linalg.solve(Rc, Wc.T).T  # F = W R⁻¹
        Bw, Dw = B1c + B2c @ Lc, N.D11 + N.D12 @ Lc
        Xc = Ac @ Rc + B2c @ Wc
        Zc = C1c @ Rc + N.D12 @ Wc
        Ms = block([[Xc + Xc.T, Bw, Zc.T], [Bw.T, -gb * np.eye(nw), Dw.T], [Zc, Dw, -gb * np.eye(nz)]])
        diag["lmi_min_eig_controller"] = float(np.linalg.eigvalsh(-sym(Ms))[0])
        K = _observer_controller(N, Tc, Ac, B1c, B2c, F, Lc)
    t_ctrl = time.perf_counter() - t2
    diag["controller_iterations"] = iterations
    diag["controller_compile_time"] = compile_ctrl
    timings = {"setup": compile_ctrl, "controller_solve": t_ctrl - compile_ctrl}
    return K, diag, timings, lmi_untried
