"""H∞ synthesis by LMIs for any continuous-time generalized plant (D11 ≠ 0, D12/D21 of any shape and rank).

Method
------
**γ_opt** — Gahinet & Apkarian, "A linear matrix inequality approach to H∞ control", *Int. J. Robust Nonlinear
Control* 4 (1994) 421–448, Theorem 4.3 (projection lemma): a γ-suboptimal controller of order n exists iff there are
symmetric R, S with

    N_Rᵀ [A R + R Aᵀ, R C1ᵀ, B1; C1 R, −γI, D11; B1ᵀ, D11ᵀ, −γI] N_R ≺ 0,   N_R = blkdiag(ker [B2ᵀ D12ᵀ], I),
    N_Sᵀ [Aᵀ S + S A, S B1, C1ᵀ; B1ᵀ S, −γI, D11ᵀ; C1, D11, −γI] N_S ≺ 0,   N_S = blkdiag(ker [C2 D21], I),
    [R I; I S] ⪰ 0,

no rank assumption on D12, D21 (the kernels are computed by SVD).  We minimise γ subject to these (non-strict,
with ``R, S ⪯ ρI`` so that the SDP stays bounded when the infimum is not attained) and **certify** the γ outside
the solver: at the returned R, S (made strictly coupled if needed by a small shift of S) the smallest γ at which
both projected inequalities hold with eigenvalues below ``−CERT_TOL·‖M‖`` is found by bisection — affine in γ,
nonincreasing λ_max — on eigenvalues computed with numpy, not by the solver.  ``attained`` is False when the
bound ρ binds (R or S reaches ρ/2 in one of the solves; then γ_opt is a certified upper bound of the infimum,
approached as ρ → ∞).  The minimisation is solved for each ρ of :data:`RHOS` (Clarabel fails or is
inaccurate on some singular problems at one bound and not at another) and the smallest certified γ kept.  When the
first solve's γ cannot be certified to within 1e-7 of the solver's, the state basis is recentred on its (R, S)
(``T⁻¹RT⁻ᵀ = TᵀST`` diagonal) and the minimisation repeated; each solve is polished by maximal-margin solves at
``γ_solver·(1 + δ)``, certified the same way.

**Riccati start** (:mod:`hinf_lmi.methods.lmi.riccati_start`): before any SDP, candidates ``R = γ X∞⁻¹``,
``S = γ Y∞⁻¹`` from the Riccati equations of a regularised plant ``P_ε`` (regular and strictly feasible whatever
P's ranks; P's inequalities are compressions of P_ε's) are certified like a solver's R, S, each in the state basis
balanced on it.  They cost milliseconds and reach the optimum (regular plants) or the infimum as ε → 0 (singular
ones) to rounding where Clarabel's solutions stop at its tolerance; the best certified one is a stage of the γ step
like the solves (basis ``"riccati"``).  After the search, convex combinations of the best certified stage with the
candidates are certified too (:func:`_blended_stage`: the projected inequalities and the coupling are affine
jointly in (R, S, γ), so a candidate that holds them only to rounding, blended with a strictly feasible solve,
holds them strictly).

**Fast path** (regular plants, when the caller supplies a lower bound on γ_opt, as :func:`hinf_lmi.hinfsyn` does
with :func:`hinf_lmi.lower_bound.gamma_lower_bound`; at a singular plant's unattained infimum R or S is unbounded and
the margin solve would only add time): each of these SDPs costs Clarabel seconds at n = 20 (dense KKT
blocks of the 2n × 2n coupling), so the γ minimisation is first solved once with a small margin (projected
inequalities ``⪯ −εγI``, coupling ``⪰ εγI``: the solver's R, S then certify a γ at once), in the LQR basis, then
in the scaled plant's.  Its certified γ is γ_opt when the bound proves it within :data:`FAST_ACCEPT_RTOL` of the
optimum with R and S below ``ATTAIN_FRACTION·ρ`` (the search below could improve it by no more than that);
otherwise the search below runs as without a bound.  After the fast path the controller comes first from the
largest-margin controller LMI below with ``K̂`` eliminated (:func:`_eliminated_controller_sdp`: a Schur complement
on its (w, z) block splits the bounded-real inequality into two of order n + nw + nz, and K̂ follows in closed
form), kept when its variables are within the first size bound and it passes the check; else the controller LMI is
solved without its size bounds (a solution within them is feasible for the bounded LMI with a margin at least the
bounded optimum, hence optimal for it too); else the search below.

**Controller** at ``γ_b = backoff·γ_opt`` — the change of variables of Scherer, Gahinet & Chilali,
"Multiobjective output-feedback control via LMI optimization", *IEEE TAC* 42 (1997) 896–911, §IV (H∞ LMI with
``X, Y, K̂, L̂, M̂, N̂``), solved for the largest margin with ``‖[K̂ L̂; M̂ N̂]‖`` and ``X, Y`` bounded (a
controller of bounded size); ``N̂ = DK`` is a free variable, so ``D_K`` is chosen for ``D11 ≠ 0``.  The controller
is recovered from ``M Nᵀ = I − X Y`` (SVD split) by the paper's formulae.  ``D22 ≠ 0`` is handled by the loop shift
``K = K0 (I + D22 K0)⁻¹``.

**Central controller of P_ε**: P's closed loop with any controller is a sub-block of P_ε's, so the central H∞
controller of P_ε at γ_b (SLICOT SB10FD; Glover & Doyle 1988), which exists when the Riccati threshold γ_ε of P_ε is
below γ_b, holds P's norm below γ_b too.  On a singular plant it is tried first (largest ε first: smaller gains),
on a regular one after the largest-margin controller LMI fails, and at each raised γ before the bounded-size LMI;
it is checked like the LMI controllers.

**Upper bound from a verified controller** (singular plants, and regular ones whose fast path was not proved near
the optimum): the SDP's certified γ can stop well above the unattained infimum (its R, S are bounded by ρ, and
Clarabel is inaccurate there), and on a regular plant Clarabel can stop with a numerical error in every basis
(COMPleib HE5: the searched solves certify 3e-3 above SB10AD's optimum).  Any controller whose closed loop on P is
certified stable proves the optimum at most its norm, so the γ step also forms the central controllers of P_ε at
``γ_ε (1 + δ)`` (:func:`_controller_upper_bound`; for the ε of the Riccati stage and, on a singular plant, for smaller
ε where the thresholds settle, :func:`_settled_thresholds`, and where they do not, for the thresholds that the
Riccati equations' extended pencils give, :func:`_pencil_thresholds`) and, where one certifies a norm more than
``GAMMA_UPPER_MIN_RTOL`` below the LMIs' γ, that norm is γ_opt (``diagnostics["gamma_opt_source"]``); the controller
is then a candidate at γ_b like the others.  The bound is formed before the SDP search, whose solves more than
:data:`POLISH_SKIP_RTOL` above it are not polished (``diagnostics["gamma_unpolished"]``).

**Singular plants** (rank-deficient D12/D21, infimum not attained): close to γ_opt the controller's X, Y and gains
grow without bound, the largest-margin LMI drives them to their bounds and Clarabel's answer is inaccurate (a
negative margin).  Each controller is therefore checked here (certified closed-loop stability, achieved norm,
fast-pole rule of :mod:`hinf_lmi.verify`); when the one at γ_b fails, the same LMI is solved on the γ-normalised
plant (w and z scaled by ``1/√γ``, so that its γ blocks are ``−I``) with a fixed margin ε, minimising a common bound η
on ``X, Y`` and ``‖[K̂ L̂; M̂ N̂]‖`` (the smallest controller with a margin, in the variables of Scherer,
Gahinet & Chilali 1997 §IV), in the best γ solve's basis, the basis balanced on its
certifying (R, S) and the other bases.  A controller whose only fault is modes faster than the fast-pole bound
(near-cancelled modes of an ill-conditioned ``I − XY``) is reduced by singular-perturbation approximation of those
modes (Liu & Anderson, "Singular perturbation approximation of balanced systems", *Int. J. Control* 50 (1989)
1379–1405) and checked again.  When nothing passes at γ_b, γ_b is raised by the factors of :data:`GAMMA_RAISE`; the γ
used, whether it was raised, and every attempt are in the diagnostics (``gamma_b``, ``gamma_b_raised``,
``controller_search``).  Between two factors the central controllers of P_ε are also tried at each Riccati
threshold γ_ε times the design's backoff, and a raised γ_b is refined by bisecting between the last γ that failed
and the one that passed.

Conditioning: frequency scaling ``s → ω0 s`` (ω0 the geometric mean of the nonzero |eig(A)|) and unit-norm columns
of ``[B2; D12]`` and rows of ``[C2 D21]`` by rescaling u and y (γ is unchanged by both; the controller is mapped
back).  Clarabel fails or stalls on some badly scaled instances in one state basis and not in another, so the γ
minimisation is solved in three bases — the scaled plant's, the one in which the regularised H2 cost-to-go is the
identity, and LAPACK ``dgebal``'s diagonal scaling — for each bound ρ of :data:`RHOS`; the two best certified
solves are polished and re-solved in the basis recentred on their solution; the best certified γ is γ_opt.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import control as ct
import cvxpy as cp
import numpy as np
import scipy.linalg

from ..._linalg import regularised_lqr_basis
from ..._search import bisect_geometric, bisect_threshold
from ...assumptions import rank
from ...errors import HinfLmiError, InputError, SolverError, StabilizabilityError
from ...tolerances import FAST_POLE_FACTOR, GAMMA_UPPER_MIN_RTOL
from ...verify import Verification, norm_upper_bound, verify_controller
from .riccati_start import (
    EPSILONS,
    pencil_central_controller,
    regularised_blocks,
    regularised_threshold,
    riccati_candidates,
)

__all__ = ["GeneralSolution", "lmi_general_synthesis"]

#: Bounds ρ on the eigenvalues of R and S (scaled coordinates) tried in the γ minimisation (Clarabel fails or is
#: inaccurate on some singular problems at one of them but not at the others); the smallest certified γ is kept.
RHOS = (1e5, 1e7, 1e9)
#: An eigenvalue of a projected inequality counts as negative when below ``−CERT_TOL·‖M‖_F``.
CERT_TOL = 1e-11
#: A coupling matrix is "strict" when its smallest eigenvalue exceeds this fraction of its norm.
COUPLING_TOL = 1e-12
#: The infimum counts as not attained when, in one of the solves in the scaled plant's basis, the optimal R or S
#: reaches ATTAIN_FRACTION·ρ.
ATTAIN_FRACTION = 0.5
#: Bounds b on the controller LMI's variables (scaled coordinates), tried in order: ``X, Y ⪯ b I`` and
#: ``‖[K̂ L̂; M̂ N̂]‖ ≤ b`` (a controller of bounded size; a larger bound when the optimal X or Y is unbounded).
CTRL_BOUNDS = (1e6, 1e9)
#: Cap on the margin maximised by the controller LMI (beyond it nothing is gained).
MARGIN_CAP = 1.0
#: Factors of ``γ_b`` (= backoff·γ_opt) at which the bounded-size controller LMI is solved, in order, when no controller
#: at γ_b passes the check (close to an unattained infimum the controller's gains and poles grow without bound, so
#: a somewhat larger γ buys a controller of moderate size); the γ used is reported as the result's γ_b.  The
#: largest factors serve infima that are zero or nearly so, far below what a controller of moderate size achieves
#: (COMPleib AC12: γ_opt 4.6e-6, the first controller that passes the fast-pole rule is found near 0.04).
GAMMA_RAISE = (1.0, 1.05, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0, 100.0, 1000.0, 1e4, 1e5)
#: The central controller of a regularised plant P_ε is tried at γ_b only for the ε whose Riccati threshold γ_ε is
#: below ``γ_b / (1 + CENTRAL_MARGIN)`` (closer to γ_ε the controller's gains grow without bound).
CENTRAL_MARGIN = 1e-3
#: Weights θ on a Riccati candidate in its convex combinations with a certified stage, tried in order until one
#: does not certify.
BLEND_WEIGHTS = (0.5, 0.9, 0.99, 0.999)
#: From this raise factor on, every basis is tried at each factor, also after one gave a controller that is verified
#: but too fast (below it, a larger γ slows the controller down more than another basis does): near a zero infimum
#: the basis decides the controller's size (COMPleib AC12 at γ = 0.046: 0.206 from the next threshold's central
#: controller with the first basis alone, 0.0134 with the others).
ALL_BASES_FACTOR = 1000.0
#: Bisection steps of the raise factor between the last failing and the first passing factor of GAMMA_RAISE.
RAISE_BISECTIONS = 2
#: Margins ε of the bounded-size controller LMI (γ-normalised, so relative to its −I blocks), tried in order; the
#: smaller one only after a solve whose controller failed the check (not after a failed solve).
SIZE_MARGINS = (1e-4, 1e-6)
#: Number of the best γ solves that are polished and re-solved in a recentred basis.
REFINE_BEST = 2
#: Regularisation (relative to 1, scaled coordinates) of the H2 Riccati equation that defines the second basis.
LQR_REG = 1e-8
#: Relative steps above the solver's γ at which a maximal-margin (R, S) is sought when the solver's own R, S do not
#: certify a γ that close (the first certified one is γ_opt).
POLISH_STEPS = (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3)
#: Relative steps above a regularised plant's Riccati threshold γ_ε at which its central controller is formed for
#: the upper bound on the optimum (:func:`_controller_upper_bound`): every one whose closed loop is
#: certified stable counts (closer to γ_ε the controller's gains grow and its loop becomes stiff, its computed
#: norm less accurate and the bound's accuracy slack larger; the half-decades matter where the threshold itself is
#: too low for P, e.g. COMPleib TF1 at ε = 1e-5: P's loop unstable up to δ = 1e-5, norm γ_ε (1 + 3e-5) at 3e-5).
UPPER_DELTAS = (1e-6, 3e-6, 1e-5, 3e-5, 1e-4, 1e-3)
#: Regularisation levels below the Riccati stage's (:data:`hinf_lmi.methods.lmi.riccati_start.EPSILONS`) at which a
#: singular plant's P_ε threshold γ_ε alone is bisected, for the central controllers of P_ε (the upper bound and the
#: controller step) where the thresholds settle (:func:`_settled_thresholds`): COMPleib CSE1's falls from 0.0220834
#: at ε = 1e-6 to 0.0198813 at 1e-7 and 1e-8, the optimum its lower bound proves.
UPPER_EPSILONS = (1e-7, 1e-8)
#: A P_ε threshold from the extended pencils (:func:`_pencil_thresholds`) this close (relative) to the Schur forms'
#: one at the same ε adds no controller to the upper bound.
PENCIL_SAME_RTOL = 1e-6
#: Successive P_ε thresholds within this relative distance have settled (the gap within which a lower bound proves
#: γ_opt, :data:`hinf_lmi.tolerances.GAMMA_GAP_MAX`).
THRESHOLD_SETTLED_RTOL = 1e-4
#: A γ solve whose solver γ lies this far (relative) above a verified controller's norm is not polished
#: (:func:`_searched_stages`).
POLISH_SKIP_RTOL = 1e-2
#: Relative bracket width at which the γ certification's bisection stops.
BISECT_RTOL = 1e-12
#: Margin of the single γ minimisation tried first when a lower bound on γ_opt is available: the projected
#: inequalities ``⪯ −FAST_MARGIN·γ I`` and the coupling ``⪰ FAST_MARGIN·γ I``, so that the solver's R, S hold
#: strictly and certify a γ within about this fraction of the solver's.
FAST_MARGIN = 1e-8
#: That solve's certified γ is γ_opt when a lower bound proves it within this fraction of the optimum and R, S stay
#: below ATTAIN_FRACTION·ρ; otherwise the full search of the bases and bounds ρ follows, as without a lower bound.
#: A fifth of the gap :data:`hinf_lmi.tolerances.GAMMA_GAP_MAX` allowed for an "ok" design; the lower bound of
#: :func:`hinf_lmi.lower_bound.gamma_lower_bound` steps down from its hint by 1e-6, 3e-6, 1e-5, 3e-5, …, so this
#: accepts a bound at 1e-5 below the certified γ whatever the rounding.
FAST_ACCEPT_RTOL = 2e-5
#: The bases of that solve, in order (the next one only when the previous one's γ is not accepted): the LQR basis,
#: in which R is O(1), then the scaled plant's.
FAST_BASES = ("lqr", "scaled")
#: No further basis is tried when the lower bound leaves a gap above this (the certified γ of the bases differ by far
#: less: the lower bound is weak or the solve far from the optimum, which the full search then handles).
FAST_RETRY_GAP = 1e-3


@dataclass(frozen=True)
class GeneralSolution:
    """Result of :func:`lmi_general_synthesis` (not yet verified by :mod:`hinf_lmi`'s verification).

    Attributes
    ----------
    K : tuple
        ``(AK, BK, CK, DK)`` for the original plant, ``u = K y``.
    gamma_opt : float
        Certified upper bound on the optimal γ (the infimum when ``attained``).
    gamma_b : float
        The γ the controller was designed and checked for: ``backoff · gamma_opt``, or larger when no controller
        passed the check there (``diagnostics["gamma_b_raised"]``).
    attained : bool
        False when the bound ρ on R and S binds (in one of the solves in the scaled plant's state basis, R or S
        reaches half of it): the infimum is
        approached with R or S unbounded (singular problems, or a stable part of ``A − B1 D21⁻¹ C2``); γ_opt is
        then the best certified γ.  A numerical indicator: an inaccurate solve may miss the bound.
    timings : dict
        ``scaling``, ``gamma_solve`` (with certification and polishing), ``controller_solve``, ``total`` seconds.
    diagnostics : dict
        Solver statuses, the solver's γ, the certified γ, norms of R and S, margins, kernel dimensions, the
        scaling, and the controller LMI's margin and the condition number of ``I − XY``.
    """

    K: tuple
    gamma_opt: float
    gamma_b: float
    attained: bool
    timings: dict = field(default_factory=dict)
    diagnostics: dict = field(default_factory=dict)


def _sym(M):
    return 0.5 * (M + M.T)


def _check(P: Any, nmeas: Any, ncon: Any, backoff: Any, tol: Any):
    if not isinstance(P, ct.StateSpace):
        raise InputError(f"P must be a control.StateSpace generalized plant, not {type(P).__name__}")
    if getattr(P, "dt", 0) not in (0, None):
        raise InputError(f"P is discrete-time (dt={P.dt}): the LMIs here are for continuous-time plants")
    for label, k in (("nmeas", nmeas), ("ncon", ncon)):
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise InputError(f"{label} must be an integer (number of measurements / controls), got {k!r}")
    if not (0 < ncon < P.ninputs and 0 < nmeas < P.noutputs):
        raise InputError(f"need 0 < ncon < {P.ninputs} and 0 < nmeas < {P.noutputs}; got ncon={ncon}, "
                         f"nmeas={nmeas}")
    for name, x, lo, hi in (("backoff", backoff, 1.0, np.inf), ("tol", tol, 0.0, 1e-3)):
        if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)) or not (lo < x <= hi) \
                or not np.isfinite(x):
            raise InputError(f"{name} must be a number in ({lo:g}, {hi:g}], got {x!r}")
    mats = [np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D)]
    if not all(np.all(np.isfinite(M)) for M in mats):
        raise InputError("P has non-finite entries: give finite numbers")
    A, B, C, D = mats
    n = A.shape[0]
    if n == 0:
        raise InputError("P is a static gain: nothing to synthesise by LMIs (use a static controller)")
    B, C = B.reshape(n, -1), C.reshape(-1, n)
    nw, nz = B.shape[1] - ncon, C.shape[0] - nmeas
    return (A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw], D[nz:, nw:])


def _pbh(A: np.ndarray, M: np.ndarray, *, left: bool) -> complex | None:
    """An unstable (closed right half-plane) mode not controllable (left=False) / observable (left=True)."""
    n = A.shape[0]
    for lam in np.linalg.eigvals(A):
        if lam.real < -1e-9 * max(1.0, abs(lam)):
            continue
        Z = A - lam * np.eye(n)
        T = np.vstack([Z, M]) if left else np.hstack([Z, M])
        s = np.linalg.svd(T, compute_uv=False)
        if s[-1] <= 1e-9 * max(1.0, s[0]):
            return lam
    return None


@dataclass(frozen=True)
class _Scaled:
    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    w0: float
    su: np.ndarray     # u = diag(su) ũ
    sy: np.ndarray     # ỹ = diag(sy) y
    T: np.ndarray | None = None    # this basis is x = T x' of the scaled plant's (None: the scaled plant's own)


def _scale(A, B1, B2, C1, C2, D11, D12, D21) -> _Scaled:
    ev = np.abs(np.linalg.eigvals(A))
    ev = ev[ev > 1e-300]
    w0 = float(np.sqrt(ev.max() * ev.min())) if ev.size else 1.0
    if not np.isfinite(w0) or w0 <= 0:
        w0 = 1.0
    sw = np.sqrt(w0)
    A, B1, B2, C1, C2 = A / w0, B1 / sw, B2 / sw, C1 / sw, C2 / sw
    cu = np.linalg.norm(np.vstack([B2, D12]), axis=0)
    su = 1.0 / np.where(cu > 0, cu, 1.0)
    ry = np.linalg.norm(np.hstack([C2, D21]), axis=1)
    sy = 1.0 / np.where(ry > 0, ry, 1.0)
    return _Scaled(A=A, B1=B1, B2=B2 * su, C1=C1, C2=C2 * sy[:, None], D11=D11, D12=D12 * su,
                   D21=D21 * sy[:, None], w0=w0, su=su, sy=sy)


def _kernels(N: _Scaled) -> tuple[np.ndarray, np.ndarray]:
    n, nz, nw = N.A.shape[0], N.C1.shape[0], N.B1.shape[1]
    K12 = scipy.linalg.null_space(np.hstack([N.B2.T, N.D12.T]))
    K21 = scipy.linalg.null_space(np.hstack([N.C2, N.D21]))
    NR = scipy.linalg.block_diag(K12, np.eye(nw))
    NS = scipy.linalg.block_diag(K21, np.eye(nz))
    assert NR.shape[0] == n + nz + nw and NS.shape[0] == n + nw + nz
    return NR, NS


def _r_parts(N: _Scaled, NR: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``NRᵀ L(R, γ) NR = M0 − γ J`` (numbers)."""
    n, nz, nw = N.A.shape[0], N.C1.shape[0], N.B1.shape[1]
    L0 = np.block([[N.A @ R + R @ N.A.T, R @ N.C1.T, N.B1],
                   [N.C1 @ R, np.zeros((nz, nz)), N.D11],
                   [N.B1.T, N.D11.T, np.zeros((nw, nw))]])
    E = scipy.linalg.block_diag(np.zeros((n, n)), np.eye(nz + nw))
    return _sym(NR.T @ L0 @ NR), _sym(NR.T @ E @ NR)


def _s_parts(N: _Scaled, NS: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n, nz, nw = N.A.shape[0], N.C1.shape[0], N.B1.shape[1]
    L0 = np.block([[N.A.T @ S + S @ N.A, S @ N.B1, N.C1.T],
                   [N.B1.T @ S, np.zeros((nw, nw)), N.D11.T],
                   [N.C1, N.D11, np.zeros((nz, nz))]])
    E = scipy.linalg.block_diag(np.zeros((n, n)), np.eye(nw + nz))
    return _sym(NS.T @ L0 @ NS), _sym(NS.T @ E @ NS)


def _gamma_at(M0: np.ndarray, J: np.ndarray, g_lo: float, g_hi: float) -> float:
    """Smallest γ in [g_lo, g_hi] with λ_max(M0 − γJ) < −CERT_TOL·‖M0 − γJ‖_F (bisection; inf if none)."""
    if M0.shape[0] == 0:
        return 0.0

    def ok(g: float) -> bool:
        M = M0 - g * J
        return float(np.linalg.eigvalsh(M)[-1]) < -CERT_TOL * float(np.linalg.norm(M))

    if not ok(g_hi):
        return np.inf
    if ok(g_lo):
        return g_lo
    return bisect_threshold(ok, g_lo, g_hi, BISECT_RTOL)[0]


def _certify(N: _Scaled, NR, NS, R, S, g_solver: float) -> tuple[float, np.ndarray, np.ndarray, float]:
    """Certified γ at (a strictly coupled modification of) the solver's R, S: ``(γ, R, S, shift)``."""
    n = R.shape[0]
    R, S = _sym(R), _sym(S)
    best = (np.inf, R, S, 0.0)
    for shift in (0.0, 1e-10, 1e-8, 1e-6, 1e-4):
        Sx = S + shift * max(1.0, float(np.linalg.norm(S, 2))) * np.eye(n)
        Cp = np.block([[R, np.eye(n)], [np.eye(n), Sx]])
        if float(np.linalg.eigvalsh(Cp)[0]) <= COUPLING_TOL * float(np.linalg.norm(Cp, 2)):
            continue
        MR0, JR = _r_parts(N, NR, R)
        MS0, JS = _s_parts(N, NS, Sx)
        lo, hi = g_solver * (1 - 1e-6), g_solver * (1 + 1e-2) + 1e-12
        g = max(_gamma_at(MR0, JR, lo, hi), _gamma_at(MS0, JS, lo, hi))
        if g < best[0]:
            best = (g, R, Sx, shift)
        if g <= g_solver * (1 + 1e-9):
            break
    return best


def _solve(prob: cp.Problem, tol: float, *, search: bool = False) -> str:
    """Solve by Clarabel at ``tol``, retried without equilibration and then at a looser tolerance (Clarabel's
    documented remedy for its numerical failures); the status of the last attempt.  ``search``: an SDP of the
    controller search, where many attempts are infeasible or do not converge (γ too close to the optimum, a basis
    that does not suit) and the search moves on: a certificate of infeasibility ends the attempts, and an attempt
    that ran out of iterations goes straight to the looser tolerance."""
    base = {"tol_gap_abs": tol, "tol_gap_rel": tol, "tol_feas": tol, "max_iter": 500}
    # documented remedy: Clarabel's equilibration fails on some badly scaled LMIs that it solves without it
    attempts = (base, dict(base, equilibrate_enable=False),
                dict(base, equilibrate_enable=False, **{k: max(tol, 1e-7) for k in ("tol_gap_abs", "tol_gap_rel",
                                                                                      "tol_feas")}))
    status = "not solved"
    with warnings.catch_warnings():
        # an inaccurate solution is reported in the status and certified (or rejected) outside the solver
        warnings.simplefilter("ignore", UserWarning)
        k = 0
        while k < len(attempts):
            try:
                prob.solve(solver=cp.CLARABEL, **attempts[k])
            except cp.error.SolverError as exc:
                status = f"error: {exc}"
                k += 1
                continue
            status = str(prob.status)
            if status in ("optimal", "optimal_inaccurate") or (search and status.startswith("infeasible")):
                break
            k = max(k + 1, len(attempts) - 1) if search and status == "user_limit" else k + 1
    return status


def _projected_lmis(N: _Scaled, NR: np.ndarray, NS: np.ndarray, R: Any, S: Any, g: Any) -> tuple[Any, Any, Any]:
    """The projected inequalities ``M_R(R, γ)``, ``M_S(S, γ)`` and the coupling ``[R I; I S]`` (cvxpy, symmetric)."""
    n, nz, nw = N.A.shape[0], N.C1.shape[0], N.B1.shape[1]
    LR = cp.bmat([[N.A @ R + R @ N.A.T, R @ N.C1.T, N.B1],
                  [N.C1 @ R, -g * np.eye(nz), N.D11],
                  [N.B1.T, N.D11.T, -g * np.eye(nw)]])
    LS = cp.bmat([[N.A.T @ S + S @ N.A, S @ N.B1, N.C1.T],
                  [N.B1.T @ S, -g * np.eye(nw), N.D11.T],
                  [N.C1, N.D11, -g * np.eye(nz)]])
    Cp = cp.bmat([[R, np.eye(n)], [np.eye(n), S]])
    return _sym(NR.T @ LR @ NR), _sym(NS.T @ LS @ NS), _sym(Cp)


def _gamma_sdp(N: _Scaled, NR: np.ndarray, NS: np.ndarray, tol: float, rho: float,
               margin: float = 0.0) -> tuple[dict, str]:
    """``min γ`` subject to the projected inequalities ``⪯ −margin·γ I``, the coupling ``⪰ margin·γ I`` and
    ``R, S ⪯ ρI``."""
    n = N.A.shape[0]
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    MR, MS, Cp = _projected_lmis(N, NR, NS, R, S, g)
    if margin > 0:
        cons = [MR << -margin * g * np.eye(MR.shape[0]), MS << -margin * g * np.eye(MS.shape[0]),
                Cp >> margin * g * np.eye(2 * n)]
    else:
        cons = [MR << 0, MS << 0, Cp >> 0]
    cons += [R << rho * np.eye(n), S << rho * np.eye(n)]
    prob = cp.Problem(cp.Minimize(g), cons)
    status = _solve(prob, tol)
    if R.value is None or g.value is None:
        return {}, status
    return {"R": np.asarray(R.value), "S": np.asarray(S.value), "g": float(g.value)}, status


def _margin_sdp(N: _Scaled, NR: np.ndarray, NS: np.ndarray, g: float, tol: float, rho: float) -> tuple[dict, str]:
    """At fixed γ: R, S with the largest common margin ``t`` (``M_R, M_S ⪯ −tI``, ``[R I; I S] ⪰ tI``)."""
    n = N.A.shape[0]
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    MR, MS, Cp = _projected_lmis(N, NR, NS, R, S, g)
    cons = [MR << -t * np.eye(MR.shape[0]), MS << -t * np.eye(MS.shape[0]), Cp >> t * np.eye(2 * n),
            R << rho * np.eye(n), S << rho * np.eye(n), t <= MARGIN_CAP]
    prob = cp.Problem(cp.Maximize(t), cons)
    status = _solve(prob, tol)
    if R.value is None or t.value is None:
        return {}, status
    return {"R": np.asarray(R.value), "S": np.asarray(S.value), "t": float(t.value)}, status


def _holds(N: _Scaled, NR, NS, R, S, g: float) -> bool:
    """The projected inequalities hold strictly at γ = g (eigenvalues below −CERT_TOL·‖M‖_F) and the coupling
    matrix is positive definite (smallest eigenvalue above COUPLING_TOL·‖·‖)."""
    n = R.shape[0]
    R, S = _sym(R), _sym(S)
    Cp = np.block([[R, np.eye(n)], [np.eye(n), S]])
    if not float(np.linalg.eigvalsh(Cp)[0]) > COUPLING_TOL * float(np.linalg.norm(Cp, 2)):
        return False
    for M0, J in (_r_parts(N, NR, R), _s_parts(N, NS, S)):
        M = M0 - g * J
        if M.shape[0] and not float(np.linalg.eigvalsh(M)[-1]) < -CERT_TOL * float(np.linalg.norm(M)):
            return False
    return True


def _scg_lmi(N: _Scaled, gb: float) -> tuple:
    """Variables and matrices of the Scherer–Gahinet–Chilali H∞ LMI at γ_b: ``X, Y, Θ = [K̂ L̂; M̂ N̂]``, the
    bounded-real matrix (⪯ 0 wanted), the coupling ``[Y I; I X]`` and the variables by name."""
    A, B1, B2, C1, C2, D11, D12, D21 = N.A, N.B1, N.B2, N.C1, N.C2, N.D11, N.D12, N.D21
    n, nz, nw, nu, ny = A.shape[0], C1.shape[0], B1.shape[1], B2.shape[1], C2.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Kh = cp.Variable((n, n))
    Lh = cp.Variable((n, ny))
    Mh = cp.Variable((nu, n))
    Nh = cp.Variable((nu, ny))
    a11 = A @ Y + B2 @ Mh
    a22 = X @ A + Lh @ C2
    big = cp.bmat([
        [a11 + a11.T, (Kh + (A + B2 @ Nh @ C2).T).T, B1 + B2 @ Nh @ D21, (C1 @ Y + D12 @ Mh).T],
        [Kh + (A + B2 @ Nh @ C2).T, a22 + a22.T, X @ B1 + Lh @ D21, (C1 + D12 @ Nh @ C2).T],
        [(B1 + B2 @ Nh @ D21).T, (X @ B1 + Lh @ D21).T, -gb * np.eye(nw), (D11 + D12 @ Nh @ D21).T],
        [C1 @ Y + D12 @ Mh, C1 + D12 @ Nh @ C2, D11 + D12 @ Nh @ D21, -gb * np.eye(nz)]])
    Cp = cp.bmat([[Y, np.eye(n)], [np.eye(n), X]])
    Th = cp.bmat([[Kh, Lh], [Mh, Nh]])
    return X, Y, Th, big, Cp, {"X": X, "Y": Y, "Kh": Kh, "Lh": Lh, "Mh": Mh, "Nh": Nh}


def _controller_sdp(N: _Scaled, gb: float, tol: float, bound: float | None) -> tuple[dict, str]:
    """Scherer–Gahinet–Chilali H∞ LMI at γ_b, largest margin with bounded variables (``bound`` None: without the
    bounds on X, Y and Θ)."""
    X, Y, Th, big, Cp, parts = _scg_lmi(N, gb)
    n, m = X.shape[0], big.shape[0]
    t = cp.Variable()
    cons = [_sym(big) << -t * np.eye(m), _sym(Cp) >> t * np.eye(2 * n), t <= MARGIN_CAP]
    if bound is not None:
        cons += [X << bound * np.eye(n), Y << bound * np.eye(n), cp.sigma_max(Th) <= bound]
    prob = cp.Problem(cp.Maximize(t), cons)
    status = _solve(prob, tol, search=True)
    if X.value is None or t.value is None:
        return {}, status
    return {k: np.asarray(v.value, dtype=float) for k, v in parts.items()} | {"t": float(t.value)}, status


def _ga_controller(N: _Scaled, gb: float, tol: float, rho: float, bound: float,
                   RS: tuple | None = None) -> tuple[tuple | None, dict]:
    """Gahinet–Apkarian reconstruction at γ_b: the maximal-margin (R, S) of the projected LMIs (or the given
    ``RS``, e.g. the pair that certified γ_opt, which satisfies them strictly at γ_b > γ_opt), the closed-loop
    Lyapunov matrix ``X_cl = Π2 Π1⁻¹`` (``Π1 = [R I; Mᵀ 0]``, ``Π2 = [I S; 0 Nᵀ]``, ``N Mᵀ = I − S R``), and Θ from
    the closed-loop bounded-real LMI, affine in Θ once X_cl is fixed (largest margin, ``‖Θ‖ ≤ bound``)."""
    A, B1, B2, C1, C2, D11, D12, D21 = N.A, N.B1, N.B2, N.C1, N.C2, N.D11, N.D12, N.D21
    n, nz, nw, nu, ny = A.shape[0], C1.shape[0], B1.shape[1], B2.shape[1], C2.shape[0]
    if RS is None:
        NR, NS = _kernels(N)
        msol, mstatus = _margin_sdp(N, NR, NS, gb, tol, rho)
        info: dict = {"analysis_status": mstatus, "analysis_margin": msol.get("t", float("nan"))}
        if not msol or not msol["t"] > 0:
            return None, info
        R, S = _sym(msol["R"]), _sym(msol["S"])
    else:
        R, S = _sym(RS[0]), _sym(RS[1])
        info = {"analysis": "the certifying (R, S) of γ_opt"}
    U, sv, Vt = np.linalg.svd(np.eye(n) - S @ R)
    Nm, Mm = U * np.sqrt(sv), Vt.T * np.sqrt(sv)
    P1 = np.block([[R, np.eye(n)], [Mm.T, np.zeros((n, n))]])
    P2 = np.block([[np.eye(n), S], [np.zeros((n, n)), Nm.T]])
    Xcl = _sym(np.linalg.solve(P1.T, P2.T).T)
    info["cond_Xcl"] = float(np.linalg.cond(Xcl))
    Z = np.zeros
    A0 = np.block([[A, Z((n, n))], [Z((n, n)), Z((n, n))]])
    Bb = np.block([[Z((n, n)), B2], [np.eye(n), Z((n, nu))]])
    Cb = np.block([[Z((n, n)), np.eye(n)], [C2, Z((ny, n))]])
    B0 = np.vstack([B1, Z((n, nw))])
    D21b = np.vstack([Z((n, nw)), D21])
    C0 = np.hstack([C1, Z((nz, n))])
    D12b = np.hstack([Z((nz, n)), D12])
    # closed-loop basis in which X_cl = I (T = L⁻ᵀ, X_cl = LLᵀ): the LMI stays affine in Θ and is better conditioned
    try:
        L = np.linalg.cholesky(Xcl)
    except np.linalg.LinAlgError:
        return None, dict(info, theta_status="X_cl not positive definite")
    Ti = L.T                                   # T⁻¹ with T = L⁻ᵀ
    Tm = np.linalg.inv(L.T)
    A0, Bb, B0 = Ti @ A0 @ Tm, Ti @ Bb, Ti @ B0
    Cb, C0 = Cb @ Tm, C0 @ Tm
    Th = cp.Variable((n + nu, n + ny))
    t = cp.Variable()
    Acl = A0 + Bb @ Th @ Cb
    Bcl = B0 + Bb @ Th @ D21b
    Ccl = C0 + D12b @ Th @ Cb
    Dcl = D11 + D12b @ Th @ D21b
    M = cp.bmat([[Acl + Acl.T, Bcl, Ccl.T], [Bcl.T, -gb * np.eye(nw), Dcl.T],
                 [Ccl, Dcl, -gb * np.eye(nz)]])
    prob = cp.Problem(cp.Maximize(t), [_sym(M) << -t * np.eye(M.shape[0]), cp.sigma_max(Th) <= bound,
                                      t <= MARGIN_CAP])
    info["theta_status"] = _solve(prob, tol, search=True)
    if Th.value is None or t.value is None or not t.value > 0:
        info["theta_margin"] = float("nan") if t.value is None else float(t.value)
        return None, info
    info["theta_margin"] = float(t.value)
    Tv = np.asarray(Th.value, dtype=float)
    return (Tv[:n, :n], Tv[:n, n:], Tv[n:, :n], Tv[n:, n:]), info


def _recover(N: _Scaled, sol: dict) -> tuple[tuple, float]:
    """Controller (scaled coordinates) from the change of variables; returns it and cond(I − XY)."""
    A, B2, C2 = N.A, N.B2, N.C2
    n = A.shape[0]
    X, Y = _sym(sol["X"]), _sym(sol["Y"])
    Kh, Lh, Mh, Nh = sol["Kh"], sol["Lh"], sol["Mh"], sol["Nh"]
    U, s, Vt = np.linalg.svd(np.eye(n) - X @ Y)
    Nm = U * np.sqrt(s)            # N Mᵀ = I − X Y
    Mm = Vt.T * np.sqrt(s)
    DK = Nh
    CK = np.linalg.solve(Mm, (Mh - DK @ C2 @ Y).T).T                       # (M̂ − DK C2 Y) M⁻ᵀ
    BK = np.linalg.solve(Nm, Lh - X @ B2 @ DK)                              # N⁻¹ (L̂ − X B2 DK)
    inner = Kh - Nm @ BK @ C2 @ Y - X @ B2 @ CK @ Mm.T - X @ (A + B2 @ DK @ C2) @ Y
    AK = np.linalg.solve(Nm, np.linalg.solve(Mm, inner.T).T)
    return (AK, BK, CK, DK), float(s[0] / s[-1]) if s[-1] > 0 else np.inf


def _unscale(N: _Scaled, K: tuple) -> tuple:
    """``K(s) = diag(su) K̃(s/ω0) diag(sy)`` in original units."""
    AK, BK, CK, DK = K
    sw = np.sqrt(N.w0)
    return (AK * N.w0, BK * N.sy[None, :] * sw, N.su[:, None] * CK * sw, N.su[:, None] * DK * N.sy[None, :])


def _transform(N: _Scaled, T: np.ndarray) -> _Scaled:
    """The scaled plant in the state basis ``x = T x'`` (the controller is unchanged)."""
    Ti = np.linalg.inv(T)
    return _Scaled(A=Ti @ N.A @ T, B1=Ti @ N.B1, B2=Ti @ N.B2, C1=N.C1 @ T, C2=N.C2 @ T, D11=N.D11, D12=N.D12,
                   D21=N.D21, w0=N.w0, su=N.su, sy=N.sy, T=T if N.T is None else N.T @ T)


def _balancing(R: np.ndarray, S: np.ndarray) -> np.ndarray | None:
    """T with ``T⁻¹ R T⁻ᵀ = TᵀS T = Σ`` diagonal (R = LLᵀ, LᵀSL = UΣ²Uᵀ, T = L U Σ^{-1/2}); None if R ⊁ 0."""
    try:
        L = np.linalg.cholesky(_sym(R))
    except np.linalg.LinAlgError:
        return None
    w, U = np.linalg.eigh(_sym(L.T @ _sym(S) @ L))
    if not w[0] > 0:
        return None
    return L @ U / np.sqrt(np.sqrt(w))[None, :]


def _lqr_basis(N: _Scaled) -> np.ndarray | None:
    """State basis in which the (regularised) H2 control cost-to-go ``X2`` is the identity (R = O(1) there)."""
    return regularised_lqr_basis(N.A, N.B2, N.C1, N.D12, LQR_REG, LQR_REG)


def _gamma_stage(N: _Scaled, tol: float, rho: float, basis: str, margin: float = 0.0) -> dict:
    """γ minimisation in the basis of N with the bound ρ (and the relative margin of :func:`_gamma_sdp`), and the
    certified γ of its solution."""
    NR, NS = _kernels(N)
    kd = (NR.shape[1] - N.B1.shape[1], NS.shape[1] - N.C1.shape[0])
    sol, status = _gamma_sdp(N, NR, NS, tol, rho=rho, margin=margin)
    if not sol:
        return {"R": None, "S": None, "N": N, "g": np.nan, "g_cert": np.inf, "status": status, "kernel_dims": kd,
                "rho": rho, "basis": basis}
    g_cert, Rc, Sc, shift = _certify(N, NR, NS, sol["R"], sol["S"], sol["g"])
    rs = max(float(np.linalg.eigvalsh(_sym(sol["R"]))[-1]), float(np.linalg.eigvalsh(_sym(sol["S"]))[-1]))
    return {"R": sol["R"], "S": sol["S"], "Rc": Rc, "Sc": Sc, "N": N, "g": sol["g"], "g_cert": g_cert,
            "status": status, "shift": shift, "kernel_dims": kd, "rho": rho, "basis": basis, "rs_max_eig": rs,
            "bound_active": rs >= ATTAIN_FRACTION * rho}


def _polish(st: dict, tol: float) -> dict:
    """Documented remedy for an inaccurate optimum (the solver's R, S violate an inequality slightly, which raising
    γ repairs only slowly): at γ = γ_solver·(1 + δ) find the R, S of largest margin and certify them."""
    N, rho = st["N"], st["rho"]
    NR, NS = _kernels(N)
    g_cert, polish, Rc, Sc = st["g_cert"], [], st["Rc"], st["Sc"]
    for delta in POLISH_STEPS:
        gt = st["g"] * (1 + delta)
        if gt >= g_cert:
            break
        msol, mstatus = _margin_sdp(N, NR, NS, gt, tol, rho)
        gm, Rm, Sm, _shift = _certify(N, NR, NS, msol["R"], msol["S"], gt) if msol else (np.inf, None, None, 0)
        polish.append({"delta": delta, "status": mstatus, "margin": msol.get("t", float("nan")), "certified": gm})
        if gm < g_cert:
            g_cert, Rc, Sc = gm, Rm, Sm
        if gm <= gt * (1 + 1e-7):
            break
    return dict(st, g_cert=g_cert, polish=polish, Rc=Rc, Sc=Sc)


def _searched_stages(bases: list, tol: float, upper: float = np.inf) -> tuple[list, dict, list]:
    """The γ minimisation in every basis for every bound ρ of :data:`RHOS`; the :data:`REFINE_BEST` best certified
    solves polished and, if still not close to the solver's γ, re-solved in the basis recentred on their solution:
    ``(stages, best, unpolished)``.  A solve whose solver γ lies more than :data:`POLISH_SKIP_RTOL` above ``upper``
    (a verified controller's norm) is not polished (polishing certifies no γ below the solver's, so γ_opt would be
    ``upper`` anyway); ``unpolished`` names those solves."""
    stages = [_gamma_stage(Nb, tol, rho, name) for name, Nb in bases for rho in RHOS]
    unpolished: list = []

    def polish(st: dict) -> tuple[dict, bool]:
        if st["g"] <= upper * (1 + POLISH_SKIP_RTOL):
            return _polish(st, tol), True
        unpolished.append(f"{st['basis']}, ρ = {st['rho']:g}")
        return st, False

    best = min(stages, key=lambda st: st["g_cert"])
    for cand in sorted([st for st in stages if st["R"] is not None], key=lambda st: st["g_cert"])[:REFINE_BEST]:
        if cand["g_cert"] <= cand["g"] * (1 + 1e-7):
            continue
        cand, polished = polish(cand)
        if polished:
            stages.append(cand)
        if cand["g_cert"] < best["g_cert"]:
            best = cand
        if cand["g_cert"] <= cand["g"] * (1 + 1e-7):
            continue
        T = _balancing(cand["R"], cand["S"])
        if T is None:
            continue
        again = _gamma_stage(_transform(cand["N"], T), tol, cand["rho"], cand["basis"] + "+recentred")
        if again["R"] is not None and not again["g_cert"] <= again["g"] * (1 + 1e-7):
            again = polish(again)[0]
        stages.append(again)
        if again["g_cert"] < best["g_cert"]:
            best = again
    return stages, best, unpolished


def _regular(N: _Scaled) -> bool:
    """D12 of full column rank and D21 of full row rank (:func:`hinf_lmi.assumptions.rank`)."""
    return rank(N.D12) == N.D12.shape[1] and rank(N.D21) == N.D21.shape[0]


def _balanced_certificate(N: _Scaled, R: np.ndarray, S: np.ndarray, g: float) -> tuple | None:
    """:func:`_certify` of (R, S) near γ = ``g`` in the basis balanced on them (:func:`_balancing`):
    ``(γ_cert, Rc, Sc, shift, Nb, Rb, Sb)`` with ``Nb`` the plant and ``Rb, Sb`` the matrices in that basis; None
    when R or S is not positive definite."""
    T = _balancing(R, S)
    if T is None:
        return None
    Ti = np.linalg.inv(T)
    Nb = _transform(N, T)
    Rb, Sb = _sym(Ti @ R @ Ti.T), _sym(T.T @ S @ T)
    NR, NS = _kernels(Nb)
    return (*_certify(Nb, NR, NS, Rb, Sb, g), Nb, Rb, Sb)


def _riccati_stage(N: _Scaled, regular: bool) -> tuple[dict | None, dict]:
    """The candidates of :func:`hinf_lmi.methods.lmi.riccati_start.riccati_candidates` certified on the projected
    inequalities like a solver's (R, S), each in the basis balanced on it (:func:`_balancing`; the Riccati R and S
    are badly scaled where X∞ or Y∞ is nearly singular): the stage of the smallest certified γ, None when no
    candidate certifies, and what the central controller of P_ε needs (:func:`_central_controller`: the scaled
    plant ``N0``, ``regular`` and all ``candidates``, certified or not, for their thresholds (ε, γ_ε) — a
    controller is checked on its own), and ``bases``: the state bases balanced on the best certified candidate
    and on the first candidate (largest ε), for the lower bound's Riccati conditions.  The stage's ``rs_max_eig`` is
    measured in the scaled plant's basis, like the solves'; as R and S are bounded by ``γ/λ_min(X∞)`` and
    ``γ/λ_min(Y∞)`` (about ``γ/ε²`` where a state is not penalised, not a sign of an unattained infimum) the
    bound counts as active only from ``ATTAIN_FRACTION·RHOS[-1]``."""
    best: dict | None = None
    count = 0
    cands = riccati_candidates(N.A, N.B1, N.B2, N.C1, N.C2, N.D11, N.D12, N.D21, regular=regular)
    NR, NS = _kernels(N)
    kd = (NR.shape[1] - N.B1.shape[1], NS.shape[1] - N.C1.shape[0])
    certified: set = set()
    for cand in cands:
        if cand.epsilon in certified:
            continue     # this ε's smaller δ already certified (a lower γ)
        balanced = _balanced_certificate(N, cand.R, cand.S, cand.gamma)
        if balanced is None:
            continue
        count += 1
        g_cert, Rc, Sc, shift, Nb, Rb, Sb = balanced
        if np.isfinite(g_cert):
            certified.add(cand.epsilon)
        if not np.isfinite(g_cert) or (best is not None and g_cert >= best["g_cert"]):
            continue
        rs = max(float(np.linalg.eigvalsh(cand.R)[-1]), float(np.linalg.eigvalsh(cand.S)[-1]))
        sigma = float(np.max(np.abs(np.diag(Rb))))
        best = {"R": Rb, "S": Sb, "Rc": Rc, "Sc": Sc, "N": Nb, "g": cand.gamma, "g_cert": g_cert,
                "status": "riccati", "shift": shift, "kernel_dims": kd,
                "rho": next((r for r in RHOS if r >= 2 * sigma), RHOS[-1]), "basis": "riccati", "rs_max_eig": rs,
                "bound_active": rs >= ATTAIN_FRACTION * RHOS[-1], "epsilon": cand.epsilon,
                "gamma_riccati": cand.gamma_riccati}
    bases = [] if best is None else [best["N"].T]
    first = next((T for T in (_balancing(c.R, c.S) for c in cands) if T is not None), None)
    if first is not None and (best is None or best["epsilon"] != cands[0].epsilon):
        bases.append(first)
    if best is not None:
        best["candidates"] = count
    thresholds = sorted({(c.epsilon, c.gamma_riccati) for c in cands}, reverse=True)
    pencil: tuple | None = None          # formed only where the Schur forms' thresholds do not settle
    if not regular and thresholds:
        settled = _settled_thresholds(N, min(g for _, g in thresholds))
        thresholds += settled
        if not settled:
            pencil = tuple(_pencil_thresholds(N, thresholds))
    return best, {"N0": N, "regular": regular, "candidates": cands, "bases": tuple(bases),
                  "thresholds": tuple(thresholds), "pencil_thresholds": pencil}


def _pencil_thresholds(N: _Scaled, known: list) -> list:
    """A singular plant's P_ε thresholds ``(ε, γ_ε)`` at the ε of the Riccati stage and of :data:`UPPER_EPSILONS`
    with the Riccati equations solved from their extended Hamiltonian pencils
    (:func:`hinf_lmi.methods.lmi.riccati_start.regularised_threshold` with ``pencil=True``), for the upper bound's
    central controllers (:func:`_controller_upper_bound`) where the thresholds from the Hamiltonians' Schur forms do
    not settle: at small ε those lose P_ε's stable subspace (its ``R`` has eigenvalues of order ε²) and the bisection
    fails or stops high (COMPleib ROC9: 2.478 at ε = 1e-6 and none at 1e-7; the pencils give 2.319 and 2.265).  Only
    the thresholds that differ from the known one at the same ε by more than :data:`PENCIL_SAME_RTOL` are kept;
    they do not enter the controller step's own search (its candidates are those of the Schur forms)."""
    at = dict(known)
    out: list = []
    last = 1.0
    for eps in (*EPSILONS, *UPPER_EPSILONS):
        # from just above the Schur forms' threshold at this ε where there is one (the bisection then looks below
        # it), else from just above the pencils' threshold at the larger ε
        hi = (at[eps] if eps in at else last) * (1 + 1e-6)
        g = regularised_threshold(N.A, N.B1, N.B2, N.C1, N.C2, N.D11, N.D12, N.D21, eps, regular=False, hi=hi,
                                  pencil=True)
        if g is None:
            continue
        last = g
        if eps in at and abs(g - at[eps]) <= PENCIL_SAME_RTOL * at[eps]:
            continue
        out.append((eps, g))
    return out


def _settled_thresholds(N: _Scaled, last: float) -> list:
    """A singular plant's P_ε thresholds ``(ε, γ_ε)`` at the ε of :data:`UPPER_EPSILONS` (bisections only, each from
    the threshold before, the Riccati stage's smallest being ``last``), kept only when the sequence settles: the last
    one within :data:`THRESHOLD_SETTLED_RTOL` of the one before (it has reached the infimum).  Empty when it still
    falls at the smallest ε (the central controllers at smaller ε then only grow in gain: COMPleib UWV, 9.1e-3 at
    ε = 1e-6, 4.8e-3 at 1e-7, none at 1e-8), or when a threshold lies above the one before by more than that
    tolerance (P_ε's optimum falls with ε: its bisection failed)."""
    extra: list = []
    for eps in UPPER_EPSILONS:
        g = regularised_threshold(N.A, N.B1, N.B2, N.C1, N.C2, N.D11, N.D12, N.D21, eps, regular=False,
                                  hi=last * (1 + 1e-6))
        if g is None or g > last * (1 + THRESHOLD_SETTLED_RTOL):
            return []
        extra.append((eps, g))
        if g >= last * (1 - THRESHOLD_SETTLED_RTOL):
            return extra
        last = g
    return []


def _blended_stage(st: dict, cands: list) -> dict | None:
    """Convex combinations of a certified stage's ``(Rc, Sc, γ_cert)`` with the Riccati candidates below its γ:
    the projected inequalities and the coupling are affine jointly in (R, S, γ), so where the candidate holds them
    (not strictly, or only to rounding) and the stage strictly, ``θ·candidate + (1 − θ)·stage`` holds them strictly
    at ``θ γ_cand + (1 − θ) γ_cert``.  Each combination (weights :data:`BLEND_WEIGHTS` in turn, until one does not
    certify) is certified like a solver's R, S, in the stage's basis, else in the basis balanced on it: the stage
    of the smallest certified γ below the stage's, None if none."""
    Nb = st["N"]
    T = np.eye(Nb.A.shape[0]) if Nb.T is None else Nb.T
    Ti = np.linalg.inv(T)
    NR, NS = _kernels(Nb)
    g0, R0, S0 = st["g_cert"], st["Rc"], st["Sc"]
    best: dict | None = None
    for cand in sorted((c for c in cands if c.gamma < g0), key=lambda c: c.gamma):
        Rb, Sb = _sym(Ti @ cand.R @ Ti.T), _sym(T.T @ cand.S @ T)
        for theta in BLEND_WEIGHTS:
            g = theta * cand.gamma + (1 - theta) * g0
            R, S = theta * Rb + (1 - theta) * R0, theta * Sb + (1 - theta) * S0
            Nc = Nb
            gc, Rc, Sc, shift = _certify(Nb, NR, NS, R, S, g)
            if not np.isfinite(gc):
                balanced = _balanced_certificate(Nb, R, S, g)
                if balanced is None:
                    break
                gc, Rc, Sc, shift, Nc, R, S = balanced
            if not np.isfinite(gc):
                break        # a larger weight on the candidate only moves further from the strict stage
            if gc < (g0 if best is None else best["g_cert"]):
                best = {"R": R, "S": S, "Rc": Rc, "Sc": Sc, "N": Nc, "g": g, "g_cert": gc, "status": "blend",
                        "shift": shift, "kernel_dims": st["kernel_dims"], "rho": st["rho"],
                        "basis": f"{st['basis']}+riccati", "rs_max_eig": st.get("rs_max_eig", float("nan")),
                        "bound_active": st.get("bound_active", False), "weight": theta,
                        "epsilon": cand.epsilon}
    return best


def _fast_stage(bases: list, tol: float, gamma_lower: Callable[[float, tuple], float],
                riccati: dict | None = None, lower_bases: tuple = ()) -> tuple[dict | None, list]:
    """The certified Riccati candidate ``riccati`` (:func:`_riccati_stage`), then the γ minimisation with the
    margin :data:`FAST_MARGIN` at ``ρ = RHOS[0]`` in the bases of :data:`FAST_BASES` in turn (stopping after a gap
    above :data:`FAST_RETRY_GAP`): the first stage whose certified γ the lower bound ``gamma_lower(γ, lower_bases)``
    proves
    within :data:`FAST_ACCEPT_RTOL` of the optimum, with R, S below ``ATTAIN_FRACTION·ρ`` (None if none), and what
    each attempt found."""
    tried = []
    named = [("riccati", riccati)] if riccati is not None else []
    for name in FAST_BASES:
        Nb = next((Nx for b, Nx in bases if b == name), None)
        if Nb is not None:
            named.append((name, Nb))
    for name, item in named:
        st = item if name == "riccati" else _gamma_stage(item, tol, RHOS[0], name, margin=FAST_MARGIN)
        info: dict = {"basis": name, "rho": st["rho"], "margin": 0.0 if name == "riccati" else FAST_MARGIN,
                      "status": st["status"], "gamma_solver": st["g"], "gamma_certified": st["g_cert"],
                      "bound_active": st.get("bound_active"), "accepted": False}
        tried.append(info)
        if st["R"] is None or not np.isfinite(st["g_cert"]) or st["bound_active"]:
            continue
        try:
            lower = float(gamma_lower(float(st["g_cert"]), lower_bases))
        except (HinfLmiError, np.linalg.LinAlgError, ValueError) as exc:
            info["gamma_lower_error"] = f"{type(exc).__name__}: {exc}"
            continue
        gap = (st["g_cert"] - lower) / st["g_cert"]
        info.update(gamma_lower=lower, gap=gap)
        if gap <= FAST_ACCEPT_RTOL:
            info["accepted"] = True
            return dict(st, fast_path=True), tried
        if name != "riccati" and not gap <= FAST_RETRY_GAP:
            break        # the bound, not this solve's accuracy, is what is missing: another basis cannot close it
    return None, tried


def lmi_general_synthesis(P: Any, nmeas: int, ncon: int, *, backoff: float = 1.01,
                          tol: float = 1e-9) -> GeneralSolution:
    """Optimal γ and a controller at ``backoff·γ_opt`` for any continuous-time generalized plant (module docstring).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``; D11, D12, D21, D22 arbitrary.  (A, B2) must be
        stabilizable and (C2, A) detectable.
    nmeas, ncon : int
        Numbers of measurements (last outputs) and controls (last inputs).
    backoff : float
        The controller is designed at ``backoff × γ_opt`` (> 1).
    tol : float
        Clarabel's gap and feasibility tolerances (at most 1e-3).

    Returns
    -------
    GeneralSolution

    Raises
    ------
    InputError
        Bad arguments or a static plant.
    StabilizabilityError
        (A, B2) not stabilizable or (C2, A) not detectable.
    SolverError
        Clarabel fails on the γ minimisation, no γ could be certified, or no controller LMI attempt (at γ_b or the
        raised γ of :data:`GAMMA_RAISE`) gave a stable controller within its γ (the message lists the attempts).

    Examples
    --------
    An unstable first-order plant ``x' = x + w1 + u``, ``z = [x; u]``, ``y = x + w2`` (γ_opt = 1 + √3):

    >>> import control as ct
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    >>> sol = lmi_general_synthesis(P, 1, 1)
    >>> round(sol.gamma_opt, 5), sol.attained
    (2.73205, True)
    """
    sol_state, gdiag, gtimings = general_gamma_step(P, nmeas, ncon, tol=tol, backoff=backoff)
    gb = float(backoff) * sol_state.gamma_opt
    K0, cdiag, ctimings = general_controller_step(sol_state, gb, tol=tol)
    return GeneralSolution(K=K0, gamma_opt=sol_state.gamma_opt, gamma_b=cdiag["gamma_b"], attained=sol_state.attained,
                           timings={**gtimings, **ctimings, "total": gtimings["scaling"] + gtimings["gamma_solve"]
                                    + ctimings["controller_solve"]},
                           diagnostics={**gdiag, **cdiag})


@dataclass(frozen=True)
class GeneralState:
    """What :func:`general_gamma_step` hands to :func:`general_controller_step`."""

    gamma_opt: float
    attained: bool
    best: dict
    bases: list
    D22: np.ndarray
    nmeas: int
    ncon: int
    P: ct.StateSpace
    regularised: dict | None = None
    #: The verified controller (``control.StateSpace``) whose norm is γ_opt, when that is below the LMIs' γ.
    upper_controller: Any = None

    @property
    def lower_bases(self) -> tuple:
        """State bases balanced on Riccati candidates, for the lower bound's Riccati conditions (may be empty)."""
        return () if self.regularised is None else tuple(self.regularised["bases"])


def general_gamma_step(P: Any, nmeas: int, ncon: int, *, tol: float = 1e-9, backoff: float = 1.01,
                       gamma_lower: Callable[[float, tuple], float] | None = None
                       ) -> tuple[GeneralState, dict, dict]:
    """Certified γ_opt of the projected LMIs (any plant); ``backoff`` is only validated here.

    ``gamma_lower``, when given, maps a certified γ and a tuple of state bases to a lower bound on the optimal γ
    of ``P`` (e.g. :func:`hinf_lmi.lower_bound.gamma_lower_bound` with those as its ``extra_bases``; the bases are
    the ones balanced on Riccati candidates, ``GeneralState.lower_bases``): then, for a regular plant (D12 of full
    column rank, D21 of full row rank), a γ minimisation with the margin :data:`FAST_MARGIN` is
    solved first, in the bases of :data:`FAST_BASES` in turn, and the first certified γ that the bound proves
    within :data:`FAST_ACCEPT_RTOL` of the optimum, with R, S below ``ATTAIN_FRACTION·ρ``, is γ_opt
    (``diagnostics["gamma_fast_path"]`` lists the attempts; ``attained`` is then True, on the evidence of that
    solve's R and S within the bound); otherwise, and without ``gamma_lower``, the search of the module docstring
    runs, as if the fast solves had not been made.

    Raises
    ------
    InputError, StabilizabilityError, SolverError
        As :func:`lmi_general_synthesis`.
    """
    t0 = time.perf_counter()
    A, B1, B2, C1, C2, D11, D12, D21, D22 = _check(P, nmeas, ncon, backoff, tol)
    lam = _pbh(A, B2, left=False)
    if lam is not None:
        raise StabilizabilityError(f"(A, B2) is not stabilizable: the mode at {lam:.4g} cannot be moved by u; no "
                                   "controller stabilises the plant (remove the mode or add an actuator)")
    lam = _pbh(A, C2, left=True)
    if lam is not None:
        raise StabilizabilityError(f"(C2, A) is not detectable: the mode at {lam:.4g} is not seen by y; no "
                                   "controller stabilises the plant (remove the mode or add a sensor)")
    N = _scale(A, B1, B2, C1, C2, D11, D12, D21)
    t1 = time.perf_counter()
    bases = [("scaled", N)]
    T = _lqr_basis(N)
    if T is not None:
        bases.append(("lqr", _transform(N, T)))
    _ba, _lo, _hi, dg, info = scipy.linalg.lapack.dgebal(N.A, scale=1, permute=0)
    if info == 0 and not np.all(np.asarray(dg) == 1.0):
        bases.append(("dgebal", _transform(N, np.diag(np.asarray(dg, dtype=float)))))
    # documented remedy for Clarabel failing or stalling on a badly scaled instance: several state bases and
    # bounds ρ; the best certified γ is polished and, if still not close to the solver's γ, re-solved in the basis
    # recentred on its solution
    # the fast path only for a regular plant: at a singular plant's (unattained) infimum R or S grows without bound
    regular = _regular(N)
    riccati, regularised = _riccati_stage(N, regular)
    # a singular plant's SDP stops short of its unattained infimum (R, S unbounded), and Clarabel can fail on a
    # regular plant's searched solves (numerical errors in every basis): a verified controller of a regularised plant
    # can prove a lower γ, and then polishing the solves far above it is not needed
    upper_state = GeneralState(gamma_opt=np.inf, attained=False, best={}, bases=bases, D22=D22, nmeas=nmeas,
                               ncon=ncon, P=P, regularised=regularised)
    upper = None if regular else _controller_upper_bound(upper_state)
    fast, fast_diag = (_fast_stage(bases, tol, gamma_lower, riccati, regularised["bases"])
                       if gamma_lower is not None and regular else (None, None))
    unpolished: list = []
    if fast is not None:
        stages, best = [fast], fast
    else:
        if regular:
            upper = _controller_upper_bound(upper_state)
        stages, best, unpolished = _searched_stages(bases, tol, np.inf if upper is None else upper["gamma_upper"])
        if riccati is not None:
            stages.append(riccati)
            if riccati["g_cert"] < best["g_cert"]:
                best = riccati
        blend = _blended_stage(best, regularised["candidates"]) if np.isfinite(best["g_cert"]) else None
        if blend is not None:
            stages.append(blend)
            best = blend
    if best["R"] is None:
        raise SolverError(f"Clarabel could not solve the γ-minimisation LMI (status {best['status']}); check that "
                          "the plant is stabilizable/detectable, or loosen tol")
    g_cert = best["g_cert"]
    if not np.isfinite(g_cert):
        raise SolverError(f"the γ-minimisation LMI's solution (status {best['status']}, γ = {best['g']:.6g}) could "
                          "not be certified within 1 % of the solver's γ; loosen tol or rescale the plant")
    rmax = float(np.linalg.eigvalsh(_sym(best["R"]))[-1])
    smax = float(np.linalg.eigvalsh(_sym(best["S"]))[-1])
    # not attained: in some solve the optimal R or S reached the bound ρ (R, S grow without bound at the infimum)
    # (the fast path is taken only when its R and S stay below the bound)
    attained = fast is not None or not any(st.get("bound_active", False) for st in stages
                                            if st["basis"] == "scaled")
    diag = {"gamma_stages": [{k: v for k, v in st.items() if k not in ("R", "S", "N", "Rc", "Sc")}
                             for st in stages],
            "gamma_solver": best["g"], "gamma_certified": g_cert, "R_max_eig": rmax,
            "S_max_eig": smax, "rho": best["rho"], "kernel_dims": best["kernel_dims"], "w0": N.w0,
            "basis": best["basis"], "attained": bool(attained), "path": "general projected LMIs"}
    if fast_diag is not None:
        diag["gamma_fast_path"] = fast_diag
    if unpolished:
        diag["gamma_unpolished"] = unpolished
    state = GeneralState(gamma_opt=float(g_cert), attained=bool(attained), best=best, bases=bases, D22=D22,
                         nmeas=nmeas, ncon=ncon, P=P, regularised=regularised)
    diag["gamma_opt_source"] = "projected LMIs (certified R, S)"
    if upper is not None and upper["gamma_upper"] < g_cert * (1 - GAMMA_UPPER_MIN_RTOL):
        state = replace(state, gamma_opt=upper["gamma_upper"], upper_controller=upper["K"])
        diag["gamma_opt_source"] = (f"verified central controller of P_ε, ε = {upper['epsilon']:g} ({upper['form']}; "
                                    f"norm {upper['achieved']:.10g}; the projected LMIs certified {g_cert:.10g})")
    if upper is not None:
        diag["gamma_upper_controller"] = {k: v for k, v in upper.items() if k != "K"}
    t2 = time.perf_counter()
    return state, diag, {"scaling": t1 - t0, "gamma_solve": t2 - t1}


def general_controller_step(state: GeneralState, gb: float, *, tol: float = 1e-9,
                            omega_max: float | None = None, central: bool = True) -> tuple[tuple, dict, dict]:
    """A verified controller at ``gb`` or, when none verifies there, at the smallest γ of ``gb × GAMMA_RAISE`` at
    which one does.

    After the γ step's fast path, first the largest-margin LMI with ``K̂`` eliminated
    (:func:`_eliminated_controller_sdp`), kept when it passes the check below. Then the largest-margin
    Scherer–Gahinet–Chilali LMI (else the Gahinet–Apkarian reconstruction) at ``gb``, in each state basis of the γ
    step in turn (after the fast path, first without the size bounds). Its controller is checked here
    (:func:`hinf_lmi.verify.verify_controller` on the plant of the γ step: certified stability, achieved norm ≤ γ,
    no controller pole above ``FAST_POLE_FACTOR × omega_max``); when it fails or no margin is positive, the
    bounded-size controller LMI (:func:`_sized_controller_sdp`, γ-normalised plant) is solved at ``gb × f`` for
    ``f`` in :data:`GAMMA_RAISE`, in the bases of :func:`_controller_bases` and with the margins of
    :data:`SIZE_MARGINS`, until a controller passes (then :data:`RAISE_BISECTIONS` geometric bisections of the
    factor between the last failing and that one, with the passing basis and margin). The γ used is
    ``diagnostics["gamma_b"]`` (``"gamma_b_raised"`` says whether it exceeds ``gb``) and every attempt is listed in
    ``diagnostics["controller_search"]``. When no attempt passes, the stable controller whose norm is within its γ
    (too fast poles) at the smallest γ is returned, so that the caller's verification reports it.  The central
    controller of a regularised plant (:func:`_central_controller`) is tried first on a singular plant, after the
    largest-margin LMI on a regular one and at each raised γ, also at the Riccati thresholds' backoff between two
    factors (:func:`_threshold_raises`; a passing one is refined by :func:`_refine_central`); ``central=False``
    leaves it out (the caller's remedy
    when it fails a check this step cannot make, e.g. after the caller's loop shift for ``D22 ≠ 0``).

    Raises
    ------
    SolverError
        No attempt gave a stable controller within its γ (the message lists what was tried).
    """
    t2 = time.perf_counter()
    if omega_max is None:
        omega_max = float(max(1.0, np.max(np.abs(np.linalg.eigvals(np.asarray(state.P.A, dtype=float))))))
    search: list = []
    reduced_try: list = []
    if not central:
        state = replace(state, regularised=None)      # no regularised plant: _central_controller finds nothing
    singular = state.regularised is not None and not state.regularised["regular"]
    upper_fallback: tuple | None = None
    if singular:
        found = _central_controller(state, gb, omega_max, search)
        if found is None:
            found, upper_fallback = _upper_controller(state, gb, omega_max, search)
        if found is not None:
            return _result(found[0], dict(found[1], controller_search=search), gb, gb, t2)
    if state.best.get("fast_path"):
        quick = _eliminated_controller(state, gb, tol, omega_max, reduced_try)
        if quick is not None:
            return _result(quick[0], dict(quick[1], controller_search=search), gb, gb, t2)
    first = _margin_controller(state, gb, tol)
    first["controller_tries"] = reduced_try + first["controller_tries"]
    diag = {k: v for k, v in first.items() if k not in ("K", "N")}
    fallback: tuple | None = upper_fallback
    if first["K"] is not None:
        K0 = _finish(state, first["N"], first["K"])
        ver = _check_controller(state, K0, gb, omega_max)
        search.append({"gamma": gb, "form": first["controller_form"], "verification": _describe(ver, gb)})
        if ver is not None and ver.status == "ok":
            return _result(K0, dict(diag, controller_search=search), gb, gb, t2)
        if _within_bound(ver):
            red = _reduced_candidates(state, K0, gb, omega_max)
            if red is not None:
                search[-1]["reduced"] = dict(red[2], verification=_describe(red[1], gb))
                return _result(red[0], dict(diag, controller_search=search, controller_reduction=red[2]), gb, gb,
                               t2)
            fallback = (K0, dict(diag), gb)
    if not singular:
        found = _central_controller(state, gb, omega_max, search)
        if found is not None:
            return _result(found[0], dict(diag, **found[1], controller_search=search), gb, gb, t2)
    bases = _controller_bases(state)
    ctx = {"state": state, "tol": tol, "omega_max": omega_max, "search": search, "diag": diag}
    # γ_b = 0 cannot be normalised: the raised γ then starts from the projected LMIs' certified γ (γ_opt = 0 comes
    # from a controller of norm 0, and one of those may have faster poles than allowed); when that is 0 too, only
    # the largest-margin attempt applies
    base = gb if gb > 0 else float(state.best["g_cert"])
    factors = GAMMA_RAISE if base > 0 else ()
    for k, factor in enumerate(factors):
        prev = base * factors[k - 1] if k > 0 else None
        raises = _threshold_raises(state, gb, prev, base * factor) if prev is not None else []
        central_gammas = [*raises, base * factor] if factor > 1 or base != gb else []
        for g in central_gammas:
            found = _central_controller(state, g, omega_max, search)
            if found is not None:
                if prev is not None:
                    found, g = _refine_central(state, found, prev, g, omega_max, search)
                return _result(found[0], dict(diag, **found[1], controller_search=search), gb, g, t2)
            prev = g
        for bname, Nb in bases:
            done = False
            for eps in SIZE_MARGINS:
                out, ver, cand = _sized_attempt(ctx, bname, Nb, base, factor, eps)
                if out is None and cand is None:
                    break            # a smaller margin only helps a solve that gave a controller failing the check
                if out is not None:
                    if k > 0:
                        out = _refine(ctx, bname, Nb, base, factors[k - 1], factor, eps, out)
                    K0, cdiag, g = out
                    return _result(K0, dict(cdiag, controller_search=search), gb, g, t2)
                if _within_bound(ver):
                    if fallback is None:
                        fallback = cand
                    # verified but too fast: a larger γ, not another basis, slows it down (but near a zero
                    # infimum the basis decides the controller's size)
                    done = factor < ALL_BASES_FACTOR
                    break
            if done:
                break
    if fallback is not None:
        K0, cdiag, g = fallback
        return _result(K0, dict(cdiag, controller_search=search), gb, g, t2)
    outcomes = sorted({str(e.get("verification", {}).get("status", e.get("status"))) for e in search})
    raise SolverError(f"no controller at γ_b = {gb:.6g} passed the check (certified stable, norm within γ_b): "
                      f"tried the largest-margin controller LMI in every state basis and the Gahinet-Apkarian "
                      f"reconstruction ({diag.get('controller_tries')}; {diag.get('reconstruction')}), then the "
                      f"bounded-size controller LMI at γ = γ_b × {list(GAMMA_RAISE)} in the bases "
                      f"{[b for b, _ in bases]} with margins {list(SIZE_MARGINS)} ({len(search)} attempts, outcomes "
                      f"{outcomes}); loosen tol or give a larger backoff")


def _threshold_raises(state: GeneralState, gb: float, lo: float, hi: float) -> list:
    """The raised γ at which central controllers are tried between the raise factors' γ ``lo`` and ``hi``: each
    P_ε threshold γ_ε of the Riccati stage times the design's backoff ``gb / γ_opt`` (at least
    ``1 + 2·CENTRAL_MARGIN``), where that lies strictly between them, in increasing order.  Close to an
    unattained infimum the central controllers of the smaller ε fail the fast-pole rule; the one of a larger ε at
    its own threshold's backoff can pass well below the next factor (COMPleib ROC10: γ_ε = 0.07617 at ε = 1e-4,
    between γ_b × 1.05 = 0.0759 and γ_b × 1.2 = 0.0868)."""
    st = state.regularised
    if st is None or not state.gamma_opt > 0:
        return []
    ratio = max(gb / state.gamma_opt, 1 + 2 * CENTRAL_MARGIN)
    return sorted(g_eps * ratio for _eps, g_eps in st["thresholds"] if lo < g_eps * ratio < hi)


def _refine_central(state: GeneralState, found: tuple, g_lo: float, g_hi: float, omega_max: float,
                    search: list) -> tuple[tuple, float]:
    """Bisection (geometric, :data:`RAISE_BISECTIONS` steps) of the raised γ between ``g_lo``, at which no
    controller passed, and ``g_hi``, at which the central controller ``found`` of one P_ε did, with that ε alone:
    the passing controller at the smallest γ tried and that γ."""
    eps = found[1]["controller_epsilon"]
    return bisect_geometric(lambda g: _central_controller(state, g, omega_max, search, epsilon=eps), g_lo, g_hi,
                            found, RAISE_BISECTIONS)


def _central_controller(state: GeneralState, gb: float, omega_max: float, search: list,
                        epsilon: float | None = None) -> tuple | None:
    """The central H∞ controller (SLICOT SB10FD) at ``gb`` of a regularised plant ``P_ε`` of the Riccati stage
    (:func:`hinf_lmi.methods.lmi.riccati_start.regularised_blocks`, in the scaled plant's basis), for the ε of its
    candidates whose Riccati threshold lies below ``gb / (1 + CENTRAL_MARGIN)``, largest ε first (smaller gains);
    only ``epsilon``'s when given.

    P_ε is regular whatever P's ranks, and P's closed loop with any controller is a sub-block of P_ε's, so a
    controller with ``‖T_zw(P_ε)‖ < gb`` holds ``‖T_zw(P)‖ < gb``; it is checked on P like any other
    (:func:`_check_controller`; a controller whose only fault is too fast modes is residualised,
    :func:`_reduced_candidates`).  ``(K, diagnostics)`` of the first that passes, else None; every attempt is
    appended to ``search``."""
    st = state.regularised
    if st is None or not gb > 0:
        return None
    N = st["N0"]
    for eps, g_eps in sorted(st["thresholds"], reverse=True):
        if not g_eps * (1 + CENTRAL_MARGIN) < gb or epsilon not in (None, eps):
            continue
        entry: dict = {"gamma": gb, "form": "central controller of P_ε (SB10FD)", "epsilon": eps,
                       "gamma_epsilon": g_eps}
        search.append(entry)
        Ks = _central_gain(st, eps, gb)
        if isinstance(Ks, str):
            entry["verification"] = {"status": f"SB10FD failed: {Ks}"}
            continue
        K0 = _finish(state, N, Ks)
        ver = _check_controller(state, K0, gb, omega_max)
        entry["verification"] = _describe(ver, gb)
        cdiag = {"controller_form": f"central controller of the regularised plant P_ε, ε = {eps:g} (SLICOT "
                                    "SB10FD)", "controller_epsilon": eps}
        if ver is not None and ver.status == "ok":
            return K0, cdiag
        if _within_bound(ver):
            red = _reduced_candidates(state, K0, gb, omega_max)
            if red is not None:
                entry["reduced"] = dict(red[2], verification=_describe(red[1], gb))
                return red[0], dict(cdiag, controller_reduction=red[2])
    return None


def _upper_controller(state: GeneralState, gb: float, omega_max: float,
                      search: list) -> tuple[tuple | None, tuple | None]:
    """The controller whose verified norm is γ_opt (``GeneralState.upper_controller``), checked at ``gb`` like
    any other (a controller whose only fault is too fast modes is residualised, :func:`_reduced_candidates`):
    ``(passing, fallback)``, ``passing = (K, diagnostics)`` when it passes, ``fallback = (K, diagnostics, gb)`` when
    only the fast-pole rule failed; the attempt is appended to ``search``."""
    K = state.upper_controller
    if K is None:
        return None, None
    K0 = tuple(np.asarray(M, dtype=float) for M in ct.ssdata(K))
    ver = _check_controller(state, K0, gb, omega_max)
    entry = {"gamma": gb, "form": "the central controller of P_ε that bounds γ_opt",
             "verification": _describe(ver, gb)}
    search.append(entry)
    cdiag = {"controller_form": "central controller of the regularised plant P_ε whose verified norm is γ_opt "
                                "(SLICOT SB10FD)"}
    if ver is not None and ver.status == "ok":
        return (K0, cdiag), None
    if not _within_bound(ver):
        return None, None
    red = _reduced_candidates(state, K0, gb, omega_max)
    if red is not None:
        entry["reduced"] = dict(red[2], verification=_describe(red[1], gb))
        return (red[0], dict(cdiag, controller_reduction=red[2])), None
    return None, (K0, cdiag, gb)


def _central_gain(st: dict, eps: float, g: float) -> tuple | str:
    """SLICOT SB10FD's central controller ``(AK, BK, CK, DK)`` at γ = ``g`` of the regularised plant P_ε of the γ
    step's Riccati stage (``st``: ``GeneralState.regularised``), in its scaled plant's coordinates; the first line
    of SB10FD's error when it fails."""
    from slycot import sb10fd
    from slycot.exceptions import SlycotArithmeticError, SlycotError

    N = st["N0"]
    nu, ny = N.B2.shape[1], N.C2.shape[0]
    A, B1, B2, C1, C2, D11, D12, D21 = _regularised_plant(st, eps)
    B, C = np.hstack([B1, B2]), np.vstack([C1, C2])
    D = np.block([[D11, D12], [D21, np.zeros((ny, nu))]])
    try:
        AK, BK, CK, DK, _rcond = sb10fd(A.shape[0], B.shape[1], C.shape[0], nu, ny, g, A, B, C, D)
    except (SlycotArithmeticError, SlycotError, ValueError) as exc:
        return (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    return AK, BK, CK, DK


def _controller_upper_bound(state: GeneralState) -> dict | None:
    """An upper bound on the infimum from verified central controllers of the regularised plants P_ε: for each
    threshold ``(ε, γ_ε)`` of the Riccati stage, its pencils' ones included (whatever γ_ε: P's norm is not P_ε's
    design γ), and each δ in :data:`UPPER_DELTAS`, SLICOT SB10FD's controller at ``γ_ε (1 + δ)``
    (:func:`_central_gain`) and, where the Schur forms' thresholds do not settle (``pencil_thresholds`` not None) and
    D11 = 0, the one from the extended pencils' Riccati solutions
    (:func:`hinf_lmi.methods.lmi.riccati_start.pencil_central_controller`; at small ε SB10FD's Riccati solvers
    fail or its loops are unstable, COMPleib TF3 from ε = 1e-5); each closed loop on P that is certified stable
    (:func:`_check_controller` without a γ bound or fast-pole rule) bounds the infimum from above by its norm with
    the slack of :func:`hinf_lmi.verify.norm_upper_bound`, whatever the LMIs certify.  The best bound with the ε,
    γ_ε, design γ, norm, controller form and fastest controller pole (``max_pole``) it came from and its
    controller ``K`` (None if no loop is certified); of equal bounds, the one with the slower poles."""
    st = state.regularised
    if st is None:
        return None
    best: dict | None = None
    tried = 0
    pencil = st.get("pencil_thresholds")
    for eps, g_eps in sorted((*st["thresholds"], *(pencil or ())), key=lambda c: c[1]):
        for delta in UPPER_DELTAS:
            g = g_eps * (1 + delta)
            gains = [("SB10FD", _central_gain(st, eps, g))]
            if pencil is not None:
                gains.append(("extended pencils", _pencil_gain(st, eps, g)))
            for form, Ks in gains:
                if Ks is None or isinstance(Ks, str):
                    continue
                tried += 1
                ver = _check_controller(state, _finish(state, st["N0"], Ks), np.inf, np.inf)
                if ver is None or ver.status != "ok" or not np.isfinite(ver.gamma):
                    continue
                try:
                    upper = norm_upper_bound(ver.closed_loop)
                except (HinfLmiError, np.linalg.LinAlgError, ValueError):
                    continue         # the norm routine did not converge on this loop: no bound from it
                # equal bounds (a zero optimum) go to the controller with the slower poles, the one more likely
                # to pass the fast-pole rule when it is delivered
                if best is None or (upper, ver.max_controller_pole) < (best["gamma_upper"], best["max_pole"]):
                    best = {"gamma_upper": upper, "epsilon": eps, "gamma_epsilon": g_eps, "gamma_design": g,
                            "achieved": float(ver.gamma), "form": form, "K": ver.K,
                            "max_pole": ver.max_controller_pole}
    if best is not None:
        best["controllers_tried"] = tried
    return best


def _pencil_gain(st: dict, eps: float, g: float) -> tuple | None:
    """:func:`hinf_lmi.methods.lmi.riccati_start.pencil_central_controller` at γ = ``g`` of the singular plant's
    P_ε (``st``: ``GeneralState.regularised``), in its scaled plant's coordinates; None where it cannot be formed."""
    return pencil_central_controller(_regularised_plant(st, eps), g)


def _regularised_plant(st: dict, eps: float) -> tuple:
    """The blocks of the γ step's regularised plant P_ε (``st``: ``GeneralState.regularised``) in its scaled
    plant's coordinates: ``ε_u = ε_y = ε`` on a singular plant, 0 on a regular one."""
    N = st["N0"]
    e_uy = 0.0 if st["regular"] else eps
    return regularised_blocks(N.A, N.B1, N.B2, N.C1, N.C2, N.D11, N.D12, N.D21, eps, e_uy, e_uy)


def _sized_attempt(ctx: dict, bname: str, Nb: _Scaled, gb: float, factor: float,
                   eps: float) -> tuple[tuple | None, Verification | None, tuple | None]:
    """One bounded-size controller LMI at ``γ = gb·factor`` in basis ``Nb``, recorded in ``ctx["search"]``:
    ``(passing, verification, candidate)`` with ``passing = (K, diagnostics, γ)`` when the controller (or its
    residualised fast modes) passes the check, ``candidate`` the same for any recovered controller (None when the
    solve or the recovery failed)."""
    state, search, g = ctx["state"], ctx["search"], gb * factor
    t0 = time.perf_counter()
    csol, cstatus = _sized_controller_sdp(_gamma_normalised(Nb, g), eps, ctx["tol"])
    entry = {"gamma": g, "factor": factor, "basis": bname, "margin": eps, "status": cstatus,
             "size": csol.get("eta", float("nan")), "time": time.perf_counter() - t0}
    search.append(entry)
    if not csol:
        return None, None, None
    try:
        Ks, cond_ixy = _recover(Nb, csol)
        K0 = _finish(state, Nb, Ks)
    except np.linalg.LinAlgError:
        entry["verification"] = {"status": "not recovered (I − XY or I + DK·D22 singular)"}
        return None, None, None
    ver = _check_controller(state, K0, g, ctx["omega_max"])
    entry["verification"] = _describe(ver, g)
    cdiag = {"controller_form": "bounded-size Scherer-Gahinet-Chilali controller LMI", "cond_I_minus_XY": cond_ixy,
             "controller_basis": bname, "controller_tries": ctx["diag"].get("controller_tries", []),
             "reconstruction": ctx["diag"].get("reconstruction", {})}
    cand = (K0, cdiag, g)
    if ver is not None and ver.status == "ok":
        return cand, ver, cand
    if _within_bound(ver):
        red = _reduced_candidates(state, K0, g, ctx["omega_max"])
        if red is not None:
            entry["reduced"] = dict(red[2], verification=_describe(red[1], g))
            return (red[0], dict(cdiag, controller_reduction=red[2]), g), ver, cand
    return None, ver, cand


def _refine(ctx: dict, bname: str, Nb: _Scaled, gb: float, f_lo: float, f_hi: float, eps: float,
            best: tuple) -> tuple:
    """Bisection (geometric, :data:`RAISE_BISECTIONS` steps) of the raise factor between the last factor that gave
    no passing controller and the first that did, with the basis and margin that passed: the passing controller
    at the smallest factor tried."""
    return bisect_geometric(lambda f: _sized_attempt(ctx, bname, Nb, gb, f, eps)[0], f_lo, f_hi, best,
                            RAISE_BISECTIONS)[0]


def _margin_controller(state: GeneralState, gb: float, tol: float) -> dict:
    """The largest-margin controller LMI at ``gb`` in each basis of the γ step (first positive margin), else the
    Gahinet–Apkarian reconstruction: ``K`` (scaled coordinates of basis ``N``) or None, and what was tried."""
    best, bases = state.best, state.bases
    ctrl_tries = []
    csol: dict = {}
    Nb = best["N"]
    if best.get("fast_path"):
        # without the bounds the LMI has the same constraints but fewer cones (Clarabel takes half the time); a
        # solution within the first bounds is feasible for the bounded LMI with a margin at least its optimal one,
        # hence optimal for it too
        csol, cstatus = _controller_sdp(Nb, gb, tol, None)
        size = _controller_size(csol) if csol else float("nan")
        ctrl_tries.append({"bound": None, "status": cstatus, "margin": csol.get("t", float("nan")),
                           "size": size})
        if csol and csol["t"] > 0 and size <= CTRL_BOUNDS[0]:
            Ks, cond_ixy = _recover(Nb, csol)
            return {"K": Ks, "N": Nb, "controller_form": "Scherer-Gahinet-Chilali change of variables",
                    "controller_tries": ctrl_tries, "reconstruction": {}, "cond_I_minus_XY": cond_ixy}
        csol = {}
    for bound in CTRL_BOUNDS:
        for Nb in [best["N"]] + [Nx for _, Nx in bases if Nx is not best["N"]]:
            csol, cstatus = _controller_sdp(Nb, gb, tol, bound)
            ctrl_tries.append({"bound": bound, "status": cstatus, "margin": csol.get("t", float("nan"))})
            if csol and csol["t"] > 0:
                break
        if csol and csol["t"] > 0:
            break
    if csol and csol["t"] > 0:
        Ks, cond_ixy = _recover(Nb, csol)
        return {"K": Ks, "N": Nb, "controller_form": "Scherer-Gahinet-Chilali change of variables",
                "controller_tries": ctrl_tries, "reconstruction": {}, "cond_I_minus_XY": cond_ixy}
    # documented remedy: Gahinet–Apkarian reconstruction (analysis LMI at γ_b, then Θ with X_cl fixed)
    Nb = best["N"]
    Ks, ga_info = _ga_controller(Nb, gb, tol, best["rho"], CTRL_BOUNDS[-1], RS=(best["Rc"], best["Sc"]))
    if Ks is None:
        for Nb in [best["N"]] + [Nx for _, Nx in bases if Nx is not best["N"]]:
            Ks, ga_info = _ga_controller(Nb, gb, tol, best["rho"], CTRL_BOUNDS[-1])
            if Ks is not None:
                break
    return {"K": Ks, "N": Nb, "controller_form": "Gahinet-Apkarian reconstruction", "controller_tries": ctrl_tries,
            "reconstruction": ga_info, "cond_I_minus_XY": float("nan")}


def _eliminated_controller(state: GeneralState, gb: float, tol: float, omega_max: float,
                           tries: list) -> tuple | None:
    """The controller of :func:`_eliminated_controller_sdp` in the fast path's basis, when its variables are within
    the first bound of :data:`CTRL_BOUNDS` and it passes the check (:func:`_check_controller`): ``(K, diagnostics)``,
    else None; the attempt is appended to ``tries``."""
    Nb = state.best["N"]
    csol, cstatus = _eliminated_controller_sdp(Nb, gb, tol)
    size = _controller_size(csol) if csol else float("nan")
    entry = {"bound": None, "form": "K̂ eliminated", "status": cstatus, "margin": csol.get("t", float("nan")),
             "size": size}
    tries.append(entry)
    if not (csol and csol["t"] > 0 and size <= CTRL_BOUNDS[0]):
        return None
    try:
        Ks, cond_ixy = _recover(Nb, csol)
        K0 = _finish(state, Nb, Ks)
    except np.linalg.LinAlgError:
        entry["verification"] = {"status": "not recovered (I − XY or I + DK·D22 singular)"}
        return None
    ver = _check_controller(state, K0, gb, omega_max)
    entry["verification"] = _describe(ver, gb)
    if ver is None or ver.status != "ok":
        return None
    return K0, {"controller_form": "Scherer-Gahinet-Chilali change of variables, K̂ eliminated",
                "controller_tries": list(tries), "reconstruction": {}, "cond_I_minus_XY": cond_ixy}


def _eliminated_controller_sdp(N: _Scaled, gb: float, tol: float) -> tuple[dict, str]:
    """The largest-margin Scherer–Gahinet–Chilali LMI at γ_b with ``K̂`` eliminated, without size bounds.

    ``K̂`` enters the bounded-real matrix only through its free (x_Y, x_X) block ``Z = K̂ + (A + B2 N̂ C2)ᵀ``.  With
    ``r1``, ``r2`` the (x_Y, [w z]) and (x_X, [w z]) blocks and ``Γ`` the ([w z], [w z]) block, a Schur complement on
    ``Γ`` shows that the matrix is ``≺ 0`` with ``Z = r2 Γ⁻¹ r1ᵀ`` iff ``[M11 r1; r1ᵀ Γ] ≺ 0`` and
    ``[M22 r2; r2ᵀ Γ] ≺ 0`` (the off-diagonal block of the complement vanishes; for any other Z the matrix can only
    be ≺ 0 when these hold, as they are its principal submatrices).  Two inequalities of order n + nw + nz replace
    one of order 2n + nw + nz and the n² entries of K̂ leave the problem; K̂ is then ``Z − (A + B2 N̂ C2)ᵀ``."""
    A, B1, B2, C1, C2, D11, D12, D21 = N.A, N.B1, N.B2, N.C1, N.C2, N.D11, N.D12, N.D21
    n, nz, nw, nu, ny = A.shape[0], C1.shape[0], B1.shape[1], B2.shape[1], C2.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Lh = cp.Variable((n, ny))
    Mh = cp.Variable((nu, n))
    Nh = cp.Variable((nu, ny))
    t = cp.Variable()
    a11 = A @ Y + B2 @ Mh
    a22 = X @ A + Lh @ C2
    r1 = cp.hstack([B1 + B2 @ Nh @ D21, (C1 @ Y + D12 @ Mh).T])
    r2 = cp.hstack([X @ B1 + Lh @ D21, (C1 + D12 @ Nh @ C2).T])
    dcl = D11 + D12 @ Nh @ D21
    gam = cp.bmat([[-gb * np.eye(nw), dcl.T], [dcl, -gb * np.eye(nz)]])
    L1 = cp.bmat([[a11 + a11.T, r1], [r1.T, gam]])
    L2 = cp.bmat([[a22 + a22.T, r2], [r2.T, gam]])
    Cp = cp.bmat([[Y, np.eye(n)], [np.eye(n), X]])
    m = n + nw + nz
    cons = [_sym(L1) << -t * np.eye(m), _sym(L2) << -t * np.eye(m), _sym(Cp) >> t * np.eye(2 * n),
            t <= MARGIN_CAP]
    prob = cp.Problem(cp.Maximize(t), cons)
    status = _solve(prob, tol, search=True)
    if X.value is None or t.value is None:
        return {}, status
    sol = {k: np.asarray(v.value, dtype=float) for k, v in (("X", X), ("Y", Y), ("Lh", Lh), ("Mh", Mh), ("Nh", Nh))}
    Xv, Yv, Lv, Mv, Nv = (sol[k] for k in ("X", "Y", "Lh", "Mh", "Nh"))
    r1v = np.hstack([B1 + B2 @ Nv @ D21, (C1 @ Yv + D12 @ Mv).T])
    r2v = np.hstack([Xv @ B1 + Lv @ D21, (C1 + D12 @ Nv @ C2).T])
    dv = D11 + D12 @ Nv @ D21
    gv = np.block([[-gb * np.eye(nw), dv.T], [dv, -gb * np.eye(nz)]])
    try:
        Z = r2v @ np.linalg.solve(gv, r1v.T)
    except np.linalg.LinAlgError:
        return {}, status + " (Γ singular)"
    sol["Kh"] = Z - (A + B2 @ Nv @ C2).T
    sol["t"] = float(t.value)
    return sol, status


def _controller_size(csol: dict) -> float:
    """The smallest bound b of the controller LMI that the solution satisfies: ``X, Y ⪯ bI``, ``‖[K̂ L̂; M̂ N̂]‖ ≤ b``."""
    theta = np.block([[csol["Kh"], csol["Lh"]], [csol["Mh"], csol["Nh"]]])
    return max(float(np.linalg.eigvalsh(_sym(csol["X"]))[-1]), float(np.linalg.eigvalsh(_sym(csol["Y"]))[-1]),
               float(np.linalg.norm(theta, 2)))


def _controller_bases(state: GeneralState) -> list:
    """State bases for the bounded-size controller LMI: the best γ solve's, the one recentred on its certifying
    (R, S) (``T⁻¹RT⁻ᵀ = TᵀST``), then the γ step's other bases."""
    best = state.best
    out = [(best["basis"], best["N"])]
    T = _balancing(best["Rc"], best["Sc"]) if best.get("Rc") is not None else None
    if T is not None and np.all(np.isfinite(T)) and np.linalg.cond(T) < 1e12:
        out.append((best["basis"] + "+recentred on the certificate", _transform(best["N"], T)))
    out += [(name, Nx) for name, Nx in state.bases if Nx is not best["N"]]
    return out


def _gamma_normalised(N: _Scaled, g: float) -> _Scaled:
    """The plant with w and z scaled by ``1/√g`` (``‖T_zw‖ < g`` ⟺ ``‖T_z̃w̃‖ < 1``; the controller is unchanged)."""
    s = np.sqrt(g)
    return _Scaled(A=N.A, B1=N.B1 / s, B2=N.B2, C1=N.C1 / s, C2=N.C2, D11=N.D11 / g, D12=N.D12 / s,
                   D21=N.D21 / s, w0=N.w0, su=N.su, sy=N.sy, T=N.T)


def _sized_controller_sdp(N: _Scaled, eps: float, tol: float) -> tuple[dict, str]:
    """Scherer–Gahinet–Chilali H∞ LMI at γ = 1 (a γ-normalised plant) with the fixed margin ``eps`` (the LMI
    ``⪯ −eps I``, ``[Y I; I X] ⪰ eps I``), minimising the bound ``η`` on ``X, Y ⪯ ηI`` and ``‖[K̂ L̂; M̂ N̂]‖ ≤ η``.

    The standard remedy for a near-singular ``I − XY`` and huge controller matrices close to an unattained
    infimum: the smallest variables that satisfy the inequality with a margin, instead of the largest margin (which
    drives X, Y to their bounds, where the solver is inaccurate)."""
    X, Y, Th, big, Cp, parts = _scg_lmi(N, 1.0)
    n, m = X.shape[0], big.shape[0]
    eta = cp.Variable()
    cons = [_sym(big) << -eps * np.eye(m), _sym(Cp) >> eps * np.eye(2 * n), X << eta * np.eye(n),
            Y << eta * np.eye(n), cp.sigma_max(Th) <= eta]
    prob = cp.Problem(cp.Minimize(eta), cons)
    status = _solve(prob, tol, search=True)
    if X.value is None or eta.value is None:
        return {}, status
    return {k: np.asarray(v.value, dtype=float) for k, v in parts.items()} | {"eta": float(eta.value)}, status


def _finish(state: GeneralState, Nb: _Scaled, Ks: tuple) -> tuple:
    """The controller in original units, with the loop shift for ``D22 ≠ 0``."""
    K0 = _unscale(Nb, Ks)
    if np.any(state.D22 != 0):
        AK, BK, CK, DK = K0
        E = np.linalg.inv(np.eye(state.ncon) + DK @ state.D22)
        F = np.linalg.inv(np.eye(state.nmeas) + state.D22 @ DK)
        K0 = (AK - BK @ state.D22 @ E @ CK, BK @ F, E @ CK, DK @ F)
    return tuple(np.asarray(M, dtype=float) for M in K0)


def _check_controller(state: GeneralState, K0: tuple, g: float, omega_max: float) -> Verification | None:
    """:func:`verify_controller` on the plant of the γ step (None when the loop is ill-posed or K not finite)."""
    if not all(np.all(np.isfinite(M)) for M in K0):
        return None
    try:
        return verify_controller(state.P, state.nmeas, state.ncon, K0, g, omega_max)
    except (InputError, np.linalg.LinAlgError, ValueError):
        return None


def _residualize(K0: tuple, wcut: float) -> tuple[tuple, int] | None:
    """Singular-perturbation approximation of the controller's modes faster than ``wcut`` (``ẋ_f = 0``: exact at
    DC, close below ``wcut``): the modes are separated by an ordered real Schur form and a Sylvester equation
    (block diagonalisation).  Returns ``(K, number of modes removed)``, or None when no mode is that fast or the
    separation fails."""
    AK, BK, CK, DK = K0
    nk = AK.shape[0]
    if nk == 0:
        return None
    try:
        Ts, U, k = scipy.linalg.schur(AK, output="real", sort=lambda x, y: abs(complex(x, y)) <= wcut)
        if k == nk:
            return None
        A, B, C = Ts, U.T @ BK, CK @ U
        Xs = scipy.linalg.solve_sylvester(A[:k, :k], -A[k:, k:], -A[:k, k:])
        # x = [I Xs; 0 I] x' block-diagonalises A
        B = np.vstack([B[:k] - Xs @ B[k:], B[k:]])
        C = np.hstack([C[:, :k], C[:, :k] @ Xs + C[:, k:]])
        Af = A[k:, k:]
        D = DK - C[:, k:] @ np.linalg.solve(Af, B[k:])
    except (np.linalg.LinAlgError, ValueError, scipy.linalg.LinAlgError):
        return None
    Kr = (A[:k, :k], B[:k], C[:, :k], D)
    if not all(np.all(np.isfinite(M)) for M in Kr):
        return None
    return Kr, nk - k


def _reduced_candidates(state: GeneralState, K0: tuple, g: float, omega_max: float) -> tuple | None:
    """When only the fast-pole rule fails: the controller with its modes above ``FAST_POLE_FACTOR × ω_max`` (then
    above a tenth of that) residualised, if it passes the check at the same γ: ``(K, Verification, info)``."""
    for cut in (FAST_POLE_FACTOR * omega_max, 0.1 * FAST_POLE_FACTOR * omega_max):
        red = _residualize(K0, cut)
        if red is None:
            continue
        Kr, removed = red
        ver = _check_controller(state, Kr, g, omega_max)
        if ver is not None and ver.status == "ok":
            return Kr, ver, {"removed_fast_modes": removed, "cut_rad_s": float(cut), "order": Kr[0].shape[0]}
    return None


def _within_bound(ver: Verification | None) -> bool:
    """Stable (certified) with the achieved norm within its γ: only the fast-pole rule failed."""
    return ver is not None and ver.status == "fast_poles"


def _describe(ver: Verification | None, g: float) -> dict:
    if ver is None:
        return {"status": "not checked (ill-posed loop or non-finite controller)"}
    ratio = float(ver.gamma / g) if g > 0 else (0.0 if ver.gamma == 0 else float("inf"))
    return {"status": ver.status, "achieved_over_gamma": ratio, "max_controller_pole": ver.max_controller_pole}


def _result(K0: tuple, diag: dict, gb: float, g: float, t2: float) -> tuple[tuple, dict, dict]:
    diag = dict(diag, gamma_b=float(g), gamma_b_requested=float(gb), gamma_b_raised=bool(g > gb))
    return K0, diag, {"controller_solve": time.perf_counter() - t2}
