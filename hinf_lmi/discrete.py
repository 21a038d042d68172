"""Discrete-time H∞ synthesis: Riccati (SLICOT SB10DD) and LMI (discrete bounded-real lemma) routes.

Riccati route
    SB10DD (Green & Limebeer, *Linear Robust Control*, 1995, ch. 8; Petkov, Gu & Konstantinov, Leicester
    report 99-8, 1999) computes the suboptimal controller for a given γ; it has no γ-iteration.  The bilinear
    map ``z = (1 + s)/(1 − s)`` turns the discrete problem into a continuous one with the same closed-loop norms
    and stability for every controller (:mod:`.discrete_norm`), hence the same γ_opt, which SLICOT SB10AD's
    γ-iteration gives in one call (the *estimate*).  γ_opt is then, in this order:

    1. ``est·(1 + w)`` for the first ``w`` of :data:`CONFIRM_RTOLS` (5e-8 … 1e-4) at which SB10DD is feasible
       (it succeeds, its controller gives a Schur-stable loop, and X, Z ⪰ 0 or the loop's norm is ≤ γ), unless
       SB10DD verifies ``est·(1 − w)`` too (controller norm checked ≤ γ): 2–5 SB10DD calls;
    2. ``est`` itself when SB10DD cannot decide anywhere in ``(est, est·(1 + 1e-4)]`` — on plants with poles
       within 1e-6 of ``z = 1`` or badly scaled units (the physical EHSS design sampled at 1931 Hz,
       ``tests/hinf_lmi/test_discrete_scaling.py``) SB10DD returns "Riccati equation not solved" (INFO 6/7),
       indefinite solutions or controllers that miss γ there, although its γ_opt is the LMI route's to 2e-8;
    3. otherwise — the estimate missing, not optimal (SB10DD verified below it), or rejected because no controller
       verifies at its ``γ_b`` — a bisection on verified SB10DD feasibility (norm checked: near the optimum
       SB10DD returns PSD solutions whose controllers miss γ), in which undecided points (INFO 6/7/9) never move
       the lower end, and a stabilising controller that misses γ still lowers the upper end to its own norm.

    ``diagnostics["gamma_opt_source"]`` says which (``"sb10dd"``, ``"sb10ad-bilinear"``, ``"sb10dd-bisection"``);
    a bisection that ends away from the estimate, or had to stop, is reported in
    ``diagnostics["gamma_opt_warning"]``.  The delivered controller is SB10DD's at ``γ_b``, or — where that
    fails or does not verify — at γ between γ_opt and γ_b, or else the central controller of the continuous
    problem (SB10FD on the Tustin image) at γ_b mapped back (``diagnostics["controller_source"]``); whichever,
    it is verified on the discrete plant, and ``gamma_lower`` (:mod:`.lower_bound` on the Tustin image) proves how
    close γ_opt is to the optimum.  On the 25 reference problems sampled at 1 kHz
    (``tests/hinf_lmi/test_discrete_reference.py``) 21 agree with the LMI route to 1 % and 15 Riccati designs are
    "ok"; SB10DD fails on one and is suboptimal (flagged) on one; on two the LMI controller does not verify
    ("unverified").

LMI route
    The discrete bounded-real lemma: ``A_cl`` is Schur-stable and ``‖T_zw‖∞ < γ`` iff some ``𝒫 > 0`` gives
    ``[𝒫⁻¹, A_cl, B_cl, 0; A_clᵀ, 𝒫, 0, C_clᵀ; B_clᵀ, 0, γI, D_clᵀ; 0, C_cl, D_cl, γI] > 0``.  With the
    linearising change of variables of Scherer, Gahinet & Chilali (IEEE TAC 42(7), 1997, §IV; discrete form as
    in de Oliveira, Geromel & Bernussou, IJC 75(9), 2002) — ``𝒫 = [X, N; Nᵀ, ·]``, ``𝒫⁻¹ = [Y, M; Mᵀ, ·]``,
    ``NMᵀ = I − XY`` and the new controller variables ``Â, B̂, Ĉ, D̂`` — the condition becomes one LMI in
    ``(X, Y, Â, B̂, Ĉ, D̂, γ)``, linear in γ:

    .. math::

        \\begin{bmatrix} \\mathbf{X} & \\mathcal{A} & \\mathcal{B} & 0 \\\\
        \\mathcal{A}^T & \\mathbf{X} & 0 & \\mathcal{C}^T \\\\
        \\mathcal{B}^T & 0 & \\gamma I & \\mathcal{D}^T \\\\
        0 & \\mathcal{C} & \\mathcal{D} & \\gamma I \\end{bmatrix} \\succ 0,\\qquad
        \\mathbf{X} = \\begin{bmatrix} Y & I \\\\ I & X\\end{bmatrix},

    ``𝒜 = [AY + B₂Ĉ, A + B₂D̂C₂; Â, XA + B̂C₂]``, ``ℬ = [B₁ + B₂D̂D₂₁; XB₁ + B̂D₂₁]``,
    ``𝒞 = [C₁Y + D₁₂Ĉ, C₁ + D₁₂D̂C₂]``, ``𝒟 = D₁₁ + D₁₂D̂D₂₁``.  γ_opt is the minimum of γ (one SDP, no
    bisection) — computed in the equivalent projected form of Gahinet & Apkarian (IJRNC 4(4), 1994, Thm 5.3)
    in ``(R, S, γ)`` only, which is smaller and better conditioned; ``diagnostics["gamma_certified"]`` says
    whether those LMIs hold at the returned ``(R, S, γ)`` in double precision.  The controller is rebuilt from
    a second SDP at ``γ_b = backoff·γ_opt`` that maximises α in ``[Y, αI; αI, X] ⪰ 0`` under a trace bound,
    which keeps ``I − XY`` away from singular; then
    ``D_K = D̂``, ``C_K = (Ĉ − D_K C₂Y) M⁻ᵀ``, ``B_K = N⁻¹(B̂ − XB₂D_K)`` and
    ``A_K = N⁻¹(Â − X(A + B₂D_KC₂)Y − NB_KC₂Y − XB₂C_KMᵀ) M⁻ᵀ``.  A plant with ``D22 ≠ 0`` is handled by the
    loop shift ``K = K₀(I + D₂₂K₀)⁻¹``.

    Fast sampling puts plant poles near ``z = 1``, where ``A R Aᵀ − R`` cancels and the z-domain SDP is badly
    conditioned (the seed paper's problem at 1 kHz, poles at ``1 − 3·10⁻⁶``: Clarabel stops at γ = 5.0000, 0.5 %
    above the optimum 4.9748, uncertified).  The *bilinear form* solves the same bounded-real lemma in Cayley
    coordinates: the plant mapped by ``z = (1 + s)/(1 − s)`` (:func:`hinf_lmi.discrete_norm.bilinear_to_continuous`)
    satisfies the continuous BRL with the same Lyapunov matrix, so :func:`hinf_lmi.hinfsyn` (LMI route) on it
    gives the discrete γ_opt and a controller that :func:`bilinear_to_discrete` maps back; exact, well
    conditioned, but limited to square ``D21`` (the continuous LMI route's scope).  ``lmi_form="auto"`` picks the
    form by the distance of the poles from ``z = 1`` and falls back to the other one.

Every controller is verified outside the method that produced it (as :func:`hinf_lmi.hinfsyn` does): the closed
loop is formed from the original plant, its Schur stability is checked and its discrete H∞ norm computed by
:func:`hinf_lmi.discrete_norm.hinf_norm_discrete`; ``status == "ok"`` only when the loop is stable, the
achieved norm is ``≤ γ_b·(1 + 1e-6)`` and the lower bound on γ_opt of the Tustin image
(:func:`hinf_lmi.lower_bound.gamma_lower_bound`, tried first at the closed loop's peak frequency) is within 1e-4
of γ_opt.  The delivered controller's norm is handed to the lower bound as ``achieved``: Riccati-condition
verdicts that fail above it are wrong on that plant and are not used (on the physical EHSS design sampled at
100 Hz they "proved" γ_opt ≥ 0.6788711 although an LMI controller achieves 0.678866).
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla
import scipy.signal as sig

from .discrete_norm import bilinear_to_continuous, hinf_norm_discrete, spectral_radius
from .errors import (
    DimensionError,
    DiscreteTimeError,
    HinfLmiError,
    InfeasibleError,
    InputError,
    RankConditionError,
    SolverError,
    UnsupportedProblemError,
)
from .loops import margins
from .lower_bound import gamma_lower_bound
from .pipeline import continuous_hinfsyn
from .plant import GeneralizedPlant, check_plant_arguments
from .tolerances import GAMMA_GAP_MAX, GAMMA_VERIFY_RTOL
from .verify import HinfDesign, closed_loop

#: Relative width at which the γ bisection on SB10DD feasibility stops (γ_opt is its verified upper end).
BISECTION_RTOL = 1e-7
#: SB10DD is asked to confirm the Tustin/SB10AD estimate at est·(1 + w) for these w in turn (SB10AD stops at
#: SB10AD_GTOL; the largest w is the agreement promised between the routes).
CONFIRM_RTOLS = (5e-8, 1e-6, 1e-5, 1e-4)
SB10AD_GTOL = 1e-9
#: SB10DD INFO codes that do not decide feasibility (Riccati equation not solved, SVD failure).
AMBIGUOUS_INFO = (6, 7, 9)
#: Points lo + u·(hi − lo) tried in turn by the bisection until SB10DD decides one of them.
PROBE_FRACTIONS = (0.5, 0.45, 0.55, 0.3, 0.7, 0.15, 0.85)
#: Budget of SB10DD calls of one bisection.
MAX_SB10DD_CALLS = 400
#: Bisection and Cayley/SB10AD γ_opt further apart than this (relative) are flagged in the diagnostics.
CAYLEY_AGREE_RTOL = 1e-4
#: Upper limit of the bisection's bracket search (γ beyond this is treated as "no stabilising controller").
GAMMA_MAX = 1e12
#: Riccati solutions X, Z count as positive semidefinite when λ_min ≥ −PSD_RTOL·max(1, ‖·‖).
PSD_RTOL = 1e-9
#: Rank decisions on D12, D21 use this relative tolerance on singular values.
RANK_RTOL = 1e-10
#: Clarabel tolerance of the LMI route (gap and feasibility).
LMI_TOL = 1e-9
#: "auto" LMI form: the z-domain LMIs are used only when every plant pole is at least this far from z = 1
#: (fast sampling puts poles near 1, where A·R·Aᵀ − R cancels and Clarabel fails on the z-domain SDP).
Z_FORM_MIN_DISTANCE = 1e-2
LMI_FORMS = ("auto", "z", "bilinear")
#: The controller SDP keeps trace(X) + trace(Y) below this multiple of its value at the γ-optimum.
TRACE_FACTOR = 10.0

METHODS = ("riccati", "lmi")

__all__ = [
    "bilinear_to_discrete",
    "closed_loop_discrete",
    "continuous_to_tustin",
    "discrete_generalized_plant",
    "hinfsyn_discrete",
    "margins_discrete",
    "mixsyn_discrete",
    "sb10dd_feasible",
    "tustin_to_continuous",
]


# ----------------------------------------------------------------------------------------------------------
# input checks and plumbing
# ----------------------------------------------------------------------------------------------------------
def _is_discrete(sys: Any) -> bool:
    dt = getattr(sys, "dt", None)
    return dt is not None and dt is not True and dt is not False and float(dt) > 0


def _check_plant(P: Any, nmeas: Any, ncon: Any) -> float:
    if not isinstance(P, ct.StateSpace):
        raise InputError(f"P must be a discrete-time control.StateSpace generalized plant, not {type(P).__name__}")
    if P.dt is True:
        raise InputError("P is discrete with an unspecified sample time (dt=True): give dt in seconds (the "
                         "controller runs at that rate)")
    if not _is_discrete(P):
        raise DiscreteTimeError(f"P is continuous-time (dt={P.dt!r}): hinfsyn_discrete needs a sampled plant; "
                                "discretise it (control.c2d(P, Ts, 'zoh')) or use hinf_lmi.hinfsyn")
    if not np.isfinite(float(P.dt)):
        raise InputError(f"P.dt must be a finite sample time, got {P.dt!r}")
    check_plant_arguments(P, nmeas, ncon)
    return float(P.dt)


def _split(P: ct.StateSpace, nmeas: int, ncon: int) -> tuple[np.ndarray, ...]:
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    nw = B.shape[1] - ncon
    nz = C.shape[0] - nmeas
    return A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw], D[nz:, nw:]


def _rank(M: np.ndarray) -> int:
    s = np.linalg.svd(M, compute_uv=False) if M.size else np.zeros(0)
    return int(np.sum(s > RANK_RTOL * max(1.0, s[0]))) if s.size else 0


def _check_ranks(D12: np.ndarray, D21: np.ndarray) -> None:
    if _rank(D12) < D12.shape[1]:
        raise RankConditionError("D12 does not have full column rank (no direct penalty on every control input): "
                                 "add a weight on u (W2 with a nonzero feedthrough)")
    if _rank(D21) < D21.shape[0]:
        raise RankConditionError("D21 does not have full row rank (a measurement without direct noise): add "
                                 "measurement noise to w (a small identity feedthrough)")


def closed_loop_discrete(P: ct.StateSpace, K: ct.StateSpace, nmeas: int, ncon: int) -> ct.StateSpace:
    """Lower LFT ``F_l(P, K)`` of a discrete plant and controller with the same sample time.

    Raises
    ------
    InputError
        ``P`` and ``K`` have different sample times (or one of them is continuous).

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[0.5]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]], 0.1)
    >>> cl = closed_loop_discrete(P, ct.ss([], [], [], [[-0.25]], 0.1), 1, 1)
    >>> round(float(cl.A[0, 0]), 6), cl.dt
    (0.25, 0.1)
    """
    if not isinstance(K, ct.StateSpace):
        raise InputError(f"K must be a control.StateSpace, not {type(K).__name__}")
    if not (_is_discrete(P) and _is_discrete(K)) or not np.isclose(float(P.dt), float(K.dt), rtol=1e-12):
        raise InputError(f"plant and controller have different sample times (P.dt={P.dt!r}, K.dt={K.dt!r}): "
                         "discretise both at the same rate")
    cl = closed_loop(P, K, nmeas, ncon)
    return ct.ss(cl.A, cl.B, cl.C, cl.D, P.dt)


def _ss(AK, BK, CK, DK, dt, nmeas, ncon) -> ct.StateSpace:
    AK = np.atleast_2d(np.asarray(AK, dtype=float))
    nk = AK.shape[0] if AK.size else 0
    return ct.ss(AK.reshape(nk, nk), np.asarray(BK, dtype=float).reshape(nk, nmeas),
                 np.asarray(CK, dtype=float).reshape(ncon, nk), np.asarray(DK, dtype=float).reshape(ncon, nmeas),
                 dt)


def _closed_loop_a(P: ct.StateSpace, nmeas: int, ncon: int, AK, BK, CK, DK) -> np.ndarray:
    """The A matrix of ``F_l(P, K)`` (numpy only; the bisection's stability test), D22 ≠ 0 included."""
    A, _, B2, _, C2, _, _, _, D22 = _split(P, nmeas, ncon)
    AK, BK, CK, DK = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (AK, BK, CK, DK))
    nk = AK.shape[0] if AK.size else 0
    BK, CK, DK = BK.reshape(nk, nmeas), CK.reshape(ncon, nk), DK.reshape(ncon, nmeas)
    Ei = np.linalg.inv(np.eye(nmeas) - D22 @ DK)
    Fi = np.eye(ncon) + DK @ Ei @ D22
    return np.block([[A + B2 @ DK @ Ei @ C2, B2 @ Fi @ CK], [BK @ Ei @ C2, AK + BK @ Ei @ D22 @ CK]])


def _norm_of_loop(P, K, nmeas, ncon) -> tuple[bool, float, ct.StateSpace, float]:
    """The independent verification of ``K`` on ``P``: (Schur-stable, discrete H∞ norm, closed loop, peak
    frequency)."""
    cl = closed_loop_discrete(P, K, nmeas, ncon)
    try:
        g, w = hinf_norm_discrete(cl)
    except InputError:
        # a closed-loop pole at z = −1 (the bilinear map behind the norm is undefined there): on the unit circle,
        # so not Schur-stable
        return False, float("inf"), cl, float("nan")
    return bool(np.isfinite(g)), float(g), cl, float(w)


def tustin_to_continuous(P: ct.StateSpace) -> ct.StateSpace:
    """The continuous image of a discrete system under Tustin's map ``z = (1 + sT/2)/(1 − sT/2)``, ``T = P.dt``.

    :func:`hinf_lmi.discrete_norm.bilinear_to_continuous` followed by the frequency scaling ``s → s·T/2``: the H∞
    norm, stability and γ_opt of a generalized plant are those of ``P``, and the image of a plant sampled at
    ``T`` is close to the continuous plant it samples (poles ``(2/T)(λ − 1)/(λ + 1)``), hence as well scaled.

    Examples
    --------
    >>> import control as ct
    >>> Pc = tustin_to_continuous(ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1))
    >>> round(float(Pc.A[0, 0]), 6), Pc.dt
    (-6.666667, 0)
    """
    Pc = bilinear_to_continuous(P)
    a = 2.0 / float(P.dt)
    return ct.ss(np.asarray(Pc.A) * a, np.asarray(Pc.B) * np.sqrt(a), np.asarray(Pc.C) * np.sqrt(a),
                 np.asarray(Pc.D))


def continuous_to_tustin(K: ct.StateSpace, dt: float) -> ct.StateSpace:
    """Inverse of :func:`tustin_to_continuous`: ``K_d(z) = K_c((2/dt)(z − 1)/(z + 1))``.

    Examples
    --------
    >>> import control as ct
    >>> Kd = continuous_to_tustin(ct.ss([[-20.0 / 3.0]], [[1.0]], [[1.0]], [[0.0]]), 0.1)
    >>> round(float(Kd.A[0, 0]), 6), Kd.dt
    (0.5, 0.1)
    """
    a = 2.0 / float(dt)
    K1 = ct.ss(np.asarray(K.A) / a, np.asarray(K.B) / np.sqrt(a), np.asarray(K.C) / np.sqrt(a), np.asarray(K.D))
    return bilinear_to_discrete(K1, dt)


# ----------------------------------------------------------------------------------------------------------
# Riccati route (SB10DD)
# ----------------------------------------------------------------------------------------------------------
def _sb10dd(P: ct.StateSpace, nmeas: int, ncon: int, gamma: float):
    from slycot import sb10dd
    from slycot.exceptions import SlycotArithmeticError, SlycotParameterError

    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    n, m = B.shape
    p = C.shape[0]
    try:
        out = sb10dd(n, m, p, ncon, nmeas, float(gamma), A, B, C, D)
    except SlycotArithmeticError as exc:
        msg = " ".join(str(exc).split()) or "SB10DD failed"
        return None, f"SB10DD INFO={getattr(exc, 'info', '?')}: {msg}"
    except SlycotParameterError as exc:  # pragma: no cover - argument checks are done before
        raise InputError(f"SB10DD rejected the plant: {exc}") from exc
    return out, ""


def _psd(M: np.ndarray) -> bool:
    if M.size == 0:
        return True
    S = 0.5 * (M + M.T)
    ev = np.linalg.eigvalsh(S)
    return bool(ev[0] >= -PSD_RTOL * max(1.0, float(np.max(np.abs(ev)))))


def sb10dd_feasible(P: ct.StateSpace, nmeas: int, ncon: int, gamma: float, *,
                    check_norm: bool = True) -> tuple[bool, dict]:
    """Verified feasibility of γ for SB10DD: SB10DD succeeds, its controller gives a Schur-stable closed loop,
    and either ``X, Z ⪰ 0`` (within :data:`PSD_RTOL`) or the closed-loop norm is ≤ γ.

    With ``check_norm=True`` (default) the norm is always computed and must be ≤ γ; with ``False`` (the
    bisection's test) it is computed only when X or Z is not certified ⪰ 0.  The delivered controller is
    always verified in full.

    Returns
    -------
    feasible : bool
    info : dict
        ``reason`` (why not), ``controller`` (the SB10DD matrices when it returned any), ``norm`` and
        ``rcond``.

    Examples
    --------
    >>> import control as ct
    >>> Ts = 1e-3                               # the seed paper's problem sampled at 1 kHz
    >>> gp = discrete_generalized_plant(ct.c2d(ct.tf([0.0119], [1, 563.33, 1.809]), Ts),
    ...                                 ct.c2d(ct.tf([0.09, 1], [1, 0.2]), Ts, "tustin"), 0.1,
    ...                                 ct.c2d(ct.tf([2.522], [1, 0.23]), Ts, "tustin"))
    >>> sb10dd_feasible(gp.P, 1, 1, 5.0)[0], sb10dd_feasible(gp.P, 1, 1, 4.9)[0]
    (True, False)
    """
    out, why = _sb10dd(P, nmeas, ncon, gamma)
    if out is None:
        return False, {"reason": why, "ambiguous": any(f"INFO={k}:" in why for k in AMBIGUOUS_INFO)}
    _, AK, BK, CK, DK, X, Z, rcond = out
    info = {"controller": (AK, BK, CK, DK), "rcond": np.asarray(rcond).tolist()}
    psd = _psd(X) and _psd(Z)
    info["riccati_psd"] = psd
    indefinite = "" if psd else "SB10DD returned an indefinite Riccati solution (X or Z not ⪰ 0) and "
    if spectral_radius(_closed_loop_a(P, nmeas, ncon, AK, BK, CK, DK)) >= 1.0:
        info["reason"] = f"{indefinite}the SB10DD controller does not stabilise the loop"
        return False, info
    if psd and not check_norm:
        return True, info
    # the norm decides when asked for, and when X, Z are not certified ⪰ 0 (an ill-conditioned Riccati
    # equation returns solutions at rounding level with either sign)
    K = _ss(AK, BK, CK, DK, P.dt, nmeas, ncon)
    stable, g, *_ = _norm_of_loop(P, K, nmeas, ncon)
    info["norm"] = g
    if not stable:
        info["reason"] = f"{indefinite}the SB10DD controller does not stabilise the loop"
        return False, info
    if g > gamma * (1 + GAMMA_VERIFY_RTOL):
        info["reason"] = f"{indefinite}the SB10DD controller achieves {g:.10g} > γ"
        return False, info
    return True, info


def _p11_bound(P: ct.StateSpace, nmeas: int, ncon: int) -> float | None:
    """``2‖P11‖∞`` (γ of K = 0, with margin) for a Schur-stable plant, else ``None``."""
    A = np.asarray(P.A, dtype=float)
    if A.size and spectral_radius(A) >= 1.0:
        return None
    nw, nz = P.ninputs - ncon, P.noutputs - nmeas
    P11 = ct.ss(A, np.asarray(P.B)[:, :nw], np.asarray(P.C)[:nz], np.asarray(P.D)[:nz, :nw], P.dt)
    g = hinf_norm_discrete(P11)[0]
    return float(max(2.0 * g, 1e-6)) if np.isfinite(g) else None


def _cayley_estimate(P: ct.StateSpace, nmeas: int, ncon: int, start: float | None) -> float | None:
    """γ_opt of the Cayley-mapped continuous problem by SLICOT SB10AD (its γ-iteration).

    The map preserves the closed-loop norm and stability for every controller (:mod:`.discrete_norm`), so this
    is the discrete γ_opt; D22 is set to zero first (the loop shift ``K ↦ K(I + D22 K)⁻¹`` is a bijection of
    the controllers and does not change γ_opt).  ``None`` if SB10AD does not apply to the mapped plant.
    """
    from slycot import sb10ad
    from slycot.exceptions import SlycotError

    try:
        Pc = bilinear_to_continuous(P)
        A, B, C, D = (np.asarray(M, dtype=float) for M in (Pc.A, Pc.B, Pc.C, Pc.D))
        D = D.copy()
        D[-nmeas:, -ncon:] = 0.0
        n, m, p = A.shape[0], B.shape[1], C.shape[0]
        out = sb10ad(n, m, p, ncon, nmeas, float(start if start is not None else 1e8), A, B, C, D, job=1,
                     gtol=SB10AD_GTOL)
    except (SlycotError, InputError, ValueError, np.linalg.LinAlgError):
        return None  # SLICOT failed or the mapped plant is out of SB10AD's scope: the bisection runs unbracketed
    g = float(out[0])
    return g if np.isfinite(g) and g > 0 else None


def _tustin_riccati_controller(P: ct.StateSpace, nmeas: int, ncon: int, gamma: float) -> tuple[tuple | None, str]:
    """The continuous Riccati route's controller (SB10FD) at ``gamma`` for the Tustin image of ``P``
    (:func:`tustin_to_continuous`), mapped back to discrete time; ``(None, reason)`` when it cannot be built."""
    try:
        d = continuous_hinfsyn(tustin_to_continuous(P), nmeas, ncon, method="riccati", gamma=float(gamma),
                               lower_bound=False)
        K = continuous_to_tustin(d.K, float(P.dt))
    except (HinfLmiError, np.linalg.LinAlgError) as exc:
        return None, f"{type(exc).__name__}: {exc}"
    return (np.asarray(K.A), np.asarray(K.B), np.asarray(K.C), np.asarray(K.D)), ""


def _riccati_controller(P: ct.StateSpace, nmeas: int, ncon: int, gamma_opt: float, gb: float) -> dict:
    """The Riccati route's controller for the design bound ``gb``: SB10DD at ``gb``; where it fails ("numerical
    difficulties" is not monotone in γ) or its controller does not verify, at γ closer to the optimum (still
    ≤ ``gb``, so the design bound is unchanged), last at ``gamma_opt``; then the central controller of the
    equivalent continuous problem (SLICOT SB10FD on the Tustin image of P, through the continuous Riccati route)
    at ``gb``, mapped back.  The first controller that verifies (Schur-stable, discrete norm ≤ ``gb``) is kept,
    else the first one SB10DD gave (``verified`` False).

    Raises
    ------
    SolverError
        Neither SB10DD nor the continuous route gave any controller.
    """
    dt = float(P.dt)
    first, chosen, rejected, calls, source, loop = None, None, [], 0, "sb10dd", None
    for g in (gb, *(gamma_opt + f * (gb - gamma_opt) for f in (0.5, 0.25, 0.1)), gamma_opt):
        calls += 1
        out, why = _sb10dd(P, nmeas, ncon, g)
        if out is None:
            rejected.append((float(g), why))
            continue
        if first is None:
            first = (g, out)
        v = _norm_of_loop(P, _ss(*out[1:5], dt, nmeas, ncon), nmeas, ncon)
        if v[0] and v[1] <= gb * (1 + GAMMA_VERIFY_RTOL):
            chosen, loop = (g, out), v
            break
        rejected.append((float(g), f"controller achieves {v[1]:.8g} (bound {gb:.8g})"))
    if chosen is None:
        Kc, why = _tustin_riccati_controller(P, nmeas, ncon, gb)
        if Kc is not None:
            v = _norm_of_loop(P, _ss(*Kc, dt, nmeas, ncon), nmeas, ncon)
            stable_c, norm_c = v[0], v[1]
            if stable_c and norm_c <= gb * (1 + GAMMA_VERIFY_RTOL):
                chosen, source, loop = (gb, (None, *Kc, None, None, None)), "sb10fd-tustin", v
            else:
                rejected.append((float(gb), f"SB10FD on the Tustin image: controller achieves {norm_c:.8g} "
                                            f"(bound {gb:.8g})"))
        else:
            rejected.append((float(gb), f"SB10FD on the Tustin image: {why}"))
    if first is None and chosen is None:
        raise SolverError(f"SB10DD failed at γ_b = {gb:.10g} and at every γ down to γ_opt = {gamma_opt:.10g}, "
                          f"and so did the continuous Riccati route on the Tustin image: {rejected[-1][1]}; "
                          "try method='lmi'")
    g, out = chosen if chosen is not None else first
    return {"K": out[1:5], "gamma_design": float(g), "verified": chosen is not None, "source": source,
            "rejected": rejected, "calls": calls, "rcond": None if out[7] is None else np.asarray(out[7]).tolist(),
            "loop": loop}


def _gamma_search(P, nmeas, ncon, use_estimate: bool = True) -> tuple[float, int, dict]:
    """γ_opt of the Riccati route (module docstring): the SB10AD estimate on the Cayley image, confirmed by SB10DD
    just above it, or taken as it is where SB10DD cannot decide there; a bisection on verified SB10DD feasibility
    where the estimate is missing, not optimal, or (``use_estimate=False``) was rejected by the caller."""
    calls = 0
    info: dict = {}

    def feasible(g: float) -> bool:
        nonlocal calls
        calls += 1
        return sb10dd_feasible(P, nmeas, ncon, g, check_norm=False)[0]

    def decide(g: float) -> bool | None:
        """True (feasible: its controller's closed-loop norm checked ≤ γ), False (definitely infeasible) or None
        (SB10DD failed for numerical reasons only: INFO 6, 7 or 9, which is not monotone in γ).  The norm is
        checked because near the optimum SB10DD can return PSD solutions whose controller misses γ."""
        nonlocal calls
        calls += 1
        ok, why = sb10dd_feasible(P, nmeas, ncon, g, check_norm=True)
        if ok:
            return True
        achieved = why.get("norm")
        if achieved is not None and np.isfinite(achieved):
            # a stabilising controller that misses γ still proves its own norm achievable
            best_achieved[0] = min(best_achieved[0], float(achieved))
        return None if why.get("ambiguous") else False

    best_achieved = [np.inf]
    lo, hi = 0.0, None
    start = _p11_bound(P, nmeas, ncon)
    est = _cayley_estimate(P, nmeas, ncon, start) if use_estimate else None
    info["cayley_sb10ad_estimate"] = est
    info["gamma_opt_source"] = "sb10dd-bisection"
    if est is not None:
        unconfirmed = []
        for w in CONFIRM_RTOLS:
            calls += 1
            ok, why = sb10dd_feasible(P, nmeas, ncon, est * (1 + w), check_norm=False)
            if ok:
                hi = est * (1 + w)
                break
            unconfirmed.append((float(est * (1 + w)), why.get("reason", "")))
        if hi is None:
            # SB10DD fails (numerical difficulties, an indefinite or non-verifying solution) just above the
            # estimate: γ_opt is the SB10AD γ-iteration of the equivalent continuous problem, which the delivered
            # controller and the lower bound then verify
            info["gamma_opt_source"] = "sb10ad-bilinear"
            info["sb10dd_unconfirmed"] = unconfirmed
            return float(est), calls, info
        below = decide(est * (1 - w))
        if below is not True:
            # SB10DD verifies est·(1 + w) and does not verify est·(1 − w): no bisection inside that bracket (the
            # lower bound proves γ_opt to within about w)
            info["gamma_opt_source"] = "sb10dd"
            info["sb10dd_bracket"] = (float(est * (1 - w)) if below is False else None, float(hi))
            return float(hi), calls, info
        # SB10DD verifies a γ below the estimate: the estimate is not optimal, bisect below it
        hi = est * (1 - w)
    if hi is None:
        # SB10DD can fail with "numerical difficulties" at large γ on an ill-conditioned plant while it works
        # nearer the optimum: search a bounded geometric grid around the start in both directions
        g0 = start if start is not None else (est if est is not None else 1.0)
        grid = [g0 * 10.0 ** k for k in (0, 1, -1, 2, -2, 3, -3, 4, -4, 6, -6, 8)]
        for g in grid:
            if g <= GAMMA_MAX and feasible(g):
                hi = g
                break
        if hi is None:
            raise InfeasibleError(f"SB10DD found no feasible γ on the grid {g0:.3g}·10^k (k = −6 … 8): the plant "
                                  "has no stabilising controller, violates the H∞ assumptions (stabilizability, "
                                  "no unit-circle zeros of P12 / P21), or is too ill-conditioned for SB10DD "
                                  "(try method='lmi')")
    while hi - lo > BISECTION_RTOL * hi:
        # geometric steps while the lower end is 0, then halving; where SB10DD is undecided at the midpoint,
        # other points of (lo, hi) are tried; the lower end only moves on a definite infeasibility
        if lo > 0:
            points = [lo + u * (hi - lo) for u in PROBE_FRACTIONS]
        else:
            points = [float(np.sqrt(1e-3) * hi), 0.1 * hi, 0.5 * hi]
        for q in points:
            verdict = decide(q)
            if verdict is None:
                info["ambiguous_failures"] = info.get("ambiguous_failures", 0) + 1
                continue
            if verdict:
                hi = q
            else:
                lo = q
            if best_achieved[0] < hi:
                hi = best_achieved[0]
                info["upper_end_from_achieved_norm"] = hi
            break
        else:
            info["bisection_stopped"] = (f"SB10DD undecided (numerical failures) everywhere tried in ({lo:.8g}, "
                                         f"{hi:.8g}); γ_opt is the verified upper end")
            break
        if calls > MAX_SB10DD_CALLS:
            info["bisection_stopped"] = f"more than {MAX_SB10DD_CALLS} SB10DD calls; bracket ({lo:.8g}, {hi:.8g})"
            break
    return float(hi), calls, info


# ----------------------------------------------------------------------------------------------------------
# LMI route (discrete bounded-real lemma, change of variables)
# ----------------------------------------------------------------------------------------------------------
def _gamma_problem(A, B1, B2, C1, C2, D11, D12, D21):
    """Gahinet–Apkarian's projected LMIs (discrete form, IJRNC 4, 1994, Thm 5.3) in (R, S, γ): minimise γ."""
    import cvxpy as cp

    n = A.shape[0]
    nw, nz = B1.shape[1], C1.shape[0]
    NR = sla.null_space(np.hstack([B2.T, D12.T]))
    NS = sla.null_space(np.hstack([C2, D21]))
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    TR = sla.block_diag(NR, np.eye(nw))
    TS = sla.block_diag(NS, np.eye(nz))
    MR = cp.bmat([[A @ R @ A.T - R, A @ R @ C1.T, B1],
                  [C1 @ R @ A.T, -g * np.eye(nz) + C1 @ R @ C1.T, D11],
                  [B1.T, D11.T, -g * np.eye(nw)]])
    MS = cp.bmat([[A.T @ S @ A - S, A.T @ S @ B1, C1.T],
                  [B1.T @ S @ A, -g * np.eye(nw) + B1.T @ S @ B1, D11.T],
                  [C1, D11, -g * np.eye(nz)]])
    LR = TR.T @ MR @ TR
    LS = TS.T @ MS @ TS
    LRs, LSs = 0.5 * (LR + LR.T), 0.5 * (LS + LS.T)
    RS = cp.bmat([[R, np.eye(n)], [np.eye(n), S]])
    cons = [LRs << 0, LSs << 0, RS >> 0]
    return cp.Problem(cp.Minimize(g), cons), {"R": R, "S": S, "g": g, "lmis": (LRs, LSs, -RS)}


def _controller_problem(A, B1, B2, C1, C2, D11, D12, D21, gamma: float, trace_bound: float):
    """The change-of-variables BRL at fixed γ, maximising α in [Y, αI; αI, X] ⪰ 0 (module docstring)."""
    import cvxpy as cp

    n = A.shape[0]
    nw, nu = B1.shape[1], B2.shape[1]
    nz, ny = C1.shape[0], C2.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((n, n), symmetric=True)
    Ah = cp.Variable((n, n))
    Bh = cp.Variable((n, ny))
    Ch = cp.Variable((nu, n))
    Dh = cp.Variable((nu, ny))
    alpha = cp.Variable()
    In = np.eye(n)
    XX = cp.bmat([[Y, In], [In, X]])
    AA = cp.bmat([[A @ Y + B2 @ Ch, A + B2 @ Dh @ C2], [Ah, X @ A + Bh @ C2]])
    BB = cp.vstack([B1 + B2 @ Dh @ D21, X @ B1 + Bh @ D21])
    CC = cp.hstack([C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2])
    DD = D11 + D12 @ Dh @ D21
    Z2nz = np.zeros((2 * n, nz))
    M = cp.bmat([[XX, AA, BB, Z2nz],
                 [AA.T, XX, np.zeros((2 * n, nw)), CC.T],
                 [BB.T, np.zeros((nw, 2 * n)), gamma * np.eye(nw), DD.T],
                 [Z2nz.T, CC, DD, gamma * np.eye(nz)]])
    cons = [0.5 * (M + M.T) >> 0, cp.bmat([[Y, alpha * In], [alpha * In, X]]) >> 0, alpha >= 1.0,
            cp.trace(X) + cp.trace(Y) <= trace_bound]
    prob = cp.Problem(cp.Maximize(alpha), cons)
    return prob, {"X": X, "Y": Y, "Ah": Ah, "Bh": Bh, "Ch": Ch, "Dh": Dh, "alpha": alpha}


def _solve(prob, what: str) -> None:
    import cvxpy as cp

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "solution may be inaccurate": the status is recorded
            prob.solve(solver=cp.CLARABEL, tol_gap_abs=LMI_TOL, tol_gap_rel=LMI_TOL, tol_feas=LMI_TOL)
    except cp.error.SolverError as exc:
        raise SolverError(f"Clarabel failed on the {what} SDP: {exc}") from exc
    if prob.status not in ("optimal", "optimal_inaccurate"):
        raise SolverError(f"Clarabel returned {prob.status!r} on the {what} SDP; the problem may be badly scaled "
                          "(balance the plant realisation) or infeasible")


def _state_scaling(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Diagonal state scaling ``s`` (x = diag(s) x̃) balancing |A| + b cᵀ, b, c the row/column sums of |B|, |C|."""
    if A.size == 0:
        return np.ones(0)
    M = np.abs(A) + np.outer(np.abs(B).sum(axis=1), np.abs(C).sum(axis=0))
    _, (sc, _) = sla.matrix_balance(M, permute=False, separate=True)
    return np.asarray(sc, dtype=float)


def _lmi_design(P0: ct.StateSpace, nmeas: int, ncon: int, backoff: float, gamma: float | None) -> dict:
    A, B1, B2, C1, C2, D11, D12, D21, _ = _split(P0, nmeas, ncon)
    n = A.shape[0]
    s = _state_scaling(A, np.hstack([B1, B2]), np.vstack([C1, C2]))
    Ti, T = np.diag(1.0 / s), np.diag(s)
    A, B1, B2, C1, C2 = Ti @ A @ T, Ti @ B1, Ti @ B2, C1 @ T, C2 @ T
    t0 = time.perf_counter()
    prob, v = _gamma_problem(A, B1, B2, C1, C2, D11, D12, D21)
    _solve(prob, "γ-minimisation")
    gamma_opt = float(v["g"].value)
    # certificate of the returned γ: the three LMIs evaluated at the returned (R, S, γ) in double precision
    lmi_max_eig = max(float(np.max(np.linalg.eigvalsh(np.asarray(M.value)))) for M in v["lmis"])
    t_gamma = time.perf_counter() - t0
    tr0 = float(np.trace(v["R"].value) + np.trace(v["S"].value))
    gb = backoff * gamma_opt if gamma is None else float(gamma)
    if gamma is not None and gamma < gamma_opt * (1 - 1e-6):
        raise InfeasibleError(f"gamma={gamma:.6g} is below the LMI optimum γ_opt={gamma_opt:.6g}: "
                              "choose gamma ≥ γ_opt")
    t1 = time.perf_counter()
    prob2, w = _controller_problem(A, B1, B2, C1, C2, D11, D12, D21, gb, TRACE_FACTOR * max(tr0, 2.0 * n))
    _solve(prob2, f"controller (γ_b = {gb:.6g})")
    X, Y = w["X"].value, w["Y"].value
    X, Y = 0.5 * (X + X.T), 0.5 * (Y + Y.T)
    Ah, Bh, Ch, Dh = (np.asarray(w[k].value) for k in ("Ah", "Bh", "Ch", "Dh"))
    U, sv, Vt = np.linalg.svd(np.eye(n) - X @ Y)
    N = U * np.sqrt(sv)          # N Mᵀ = I − XY
    Mm = Vt.T * np.sqrt(sv)
    DK = Dh
    CK = np.linalg.solve(Mm, (Ch - DK @ C2 @ Y).T).T
    BK = np.linalg.solve(N, Bh - X @ B2 @ DK)
    inner = Ah - X @ (A + B2 @ DK @ C2) @ Y - N @ BK @ C2 @ Y - X @ B2 @ CK @ Mm.T
    AK = np.linalg.solve(Mm, np.linalg.solve(N, inner).T).T
    t_ctrl = time.perf_counter() - t1
    return {"gamma_opt": gamma_opt, "gamma_b": gb, "K": (AK, BK, CK, DK),
            "timings": {"gamma_solve": t_gamma, "controller_solve": t_ctrl},
            "diagnostics": {"alpha": float(w["alpha"].value), "cond_I_minus_XY": float(sv[0] / sv[-1]),
                            "gamma_lmi_max_eig": lmi_max_eig, "gamma_certified": lmi_max_eig <= 0.0,
                            "solver_status": (prob.status, prob2.status)}}


def bilinear_to_discrete(sys: ct.StateSpace, dt: float) -> ct.StateSpace:
    """Inverse of :func:`hinf_lmi.discrete_norm.bilinear_to_continuous`: ``H_d(z) = H_c((z − 1)/(z + 1))``.

    ``A = (I − A_c)⁻¹(I + A_c)``, ``B = √2 (I − A_c)⁻¹B_c``, ``C = √2 C_c(I − A_c)⁻¹``,
    ``D = D_c + C_c(I − A_c)⁻¹B_c``; defined unless ``A_c`` has an eigenvalue at ``s = 1``.

    Examples
    --------
    >>> import control as ct
    >>> Hd = bilinear_to_discrete(ct.ss([[-1.0 / 3.0]], [[1.0]], [[1.0]], [[0.0]]), 0.1)
    >>> round(float(Hd.A[0, 0]), 6), Hd.dt
    (0.5, 0.1)
    """
    Ac, Bc, Cc, Dc = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = Ac.shape[0]
    if n == 0:
        return ct.ss([], [], [], Dc, dt)
    E = np.eye(n) - Ac
    if 1.0 / np.linalg.cond(E) < 1e-14:
        raise InputError("the continuous system has a pole at s = 1 (it maps to z = ∞): no proper discrete image")
    EiB = np.linalg.solve(E, Bc)
    CEi = np.linalg.solve(E.T, Cc.T).T
    return ct.ss(np.linalg.solve(E, np.eye(n) + Ac), np.sqrt(2.0) * EiB, np.sqrt(2.0) * CEi, Dc + Cc @ EiB, dt)


def _bilinear_design(P: ct.StateSpace, nmeas: int, ncon: int, backoff: float, gamma: float | None) -> dict:
    """The discrete BRL in Cayley coordinates: the plant mapped by ``z = (1 + s)/(1 − s)`` satisfies the continuous
    BRL with the same Lyapunov matrix, so γ_opt and the controller come from :func:`hinf_lmi.hinfsyn`
    (LMI route) on the mapped plant and the controller is mapped back by :func:`bilinear_to_discrete`."""
    Pc = bilinear_to_continuous(P)
    t0 = time.perf_counter()
    d = continuous_hinfsyn(Pc, nmeas, ncon, method="lmi", backoff=backoff, gamma=gamma, lower_bound=False)
    K = bilinear_to_discrete(d.K, float(P.dt))
    return {"gamma_opt": d.gamma_opt, "gamma_b": d.gamma_b, "K": (K.A, K.B, K.C, K.D),
            "timings": {"gamma_solve": d.timings.get("gamma_solve", d.timings.get("solve", 0.0)),
                        "controller_solve": d.timings.get("controller_solve", 0.0),
                        "continuous_total": time.perf_counter() - t0},
            "diagnostics": {"continuous_status": d.status, "continuous_gamma": d.gamma}}


def margins_discrete(G: Any, K: Any, *, disk: bool = True) -> Any:
    """Gain, phase and disk margins of a sampled SISO loop ``L(z) = G(z) K(z)`` (frequencies in rad/s).

    The bilinear map ``z = (1 + s)/(1 − s)`` takes the unit circle onto the imaginary axis and preserves every
    value of ``L`` (and closed-loop stability), so the margins of the mapped loop (:func:`hinf_lmi.margins`)
    are those of the sampled loop; only the frequencies are warped, ``ω = 2 atan(ω_c) / dt``, which is undone
    here.  The result is a :class:`hinf_lmi.LoopMargins`; its ``spectral_abscissa`` is that of the mapped
    closed loop (negative iff the sampled loop is Schur-stable).

    Raises
    ------
    InputError
        ``G`` and ``K`` have different sample times, or one of them is continuous.

    Examples
    --------
    >>> import control as ct
    >>> m = margins_discrete(ct.c2d(ct.tf([1.0], [1.0, 1.0, 0.0]), 0.01), ct.ss([], [], [], [[1.0]], 0.01))
    >>> round(m.pm_deg, 1), round(m.wc_gain, 3)
    (51.6, 0.786)
    """
    G = ct.ss(G) if isinstance(G, ct.TransferFunction) else G
    K = ct.ss(K) if isinstance(K, ct.TransferFunction) else K
    if not (isinstance(G, ct.StateSpace) and isinstance(K, ct.StateSpace)):
        raise InputError("G and K must be control.StateSpace or TransferFunction models")
    if not (_is_discrete(G) and _is_discrete(K)) or not np.isclose(float(G.dt), float(K.dt), rtol=1e-12):
        raise InputError(f"G and K have different sample times (G.dt={G.dt!r}, K.dt={K.dt!r}): margins_discrete "
                         "needs both sampled at the same rate (use hinf_lmi.margins for continuous loops)")
    dt = float(G.dt)
    m = margins(bilinear_to_continuous(G), bilinear_to_continuous(K), disk=disk)

    def warp(w: float) -> float:
        return float(2.0 * np.arctan(w) / dt) if np.isfinite(w) else (np.pi / dt if w > 0 else float(w))

    return dataclasses.replace(
        m, wc_gain=warp(m.wc_gain), wc_phase=warp(m.wc_phase), w_peak_S=warp(m.w_peak_S),
        w_peak_T=warp(m.w_peak_T), bandwidth=warp(m.bandwidth), w_disk=warp(m.w_disk),
        gain_crossovers=tuple(warp(w) for w in m.gain_crossovers),
        phase_crossovers=tuple(warp(w) for w in m.phase_crossovers))


def _loop_shift(Kt: tuple, D22: np.ndarray, nmeas: int, ncon: int) -> tuple:
    """``K = K₀(I + D₂₂K₀)⁻¹`` for a controller designed on the plant with D22 set to zero."""
    AK, BK, CK, DK = Kt
    E = np.linalg.inv(np.eye(ncon) + DK @ D22)
    F = np.linalg.inv(np.eye(nmeas) + D22 @ DK)
    return AK - BK @ D22 @ E @ CK, BK @ F, E @ CK, DK @ F


# ----------------------------------------------------------------------------------------------------------
# public synthesis
# ----------------------------------------------------------------------------------------------------------
def _check_options(method: Any, backoff: Any, gamma: Any) -> None:
    if not isinstance(method, str) or method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    if isinstance(backoff, bool) or not isinstance(backoff, (int, float, np.floating)) or not (
            np.isfinite(backoff) and backoff > 1.0):
        raise InputError(f"backoff must be a finite number > 1 (e.g. 1.01), got {backoff!r}")
    if gamma is not None and (isinstance(gamma, bool) or not isinstance(gamma, (int, float, np.floating))
                              or not (np.isfinite(gamma) and gamma > 0)):
        raise InputError(f"gamma must be a finite positive number, got {gamma!r}")


def hinfsyn_discrete(P: ct.StateSpace, nmeas: int, ncon: int, method: str = "riccati", backoff: float = 1.01,
                     *, gamma: float | None = None, lmi_form: str = "auto") -> HinfDesign:
    """Discrete-time H∞ synthesis with independent verification of the controller.

    Parameters
    ----------
    P : control.StateSpace
        Discrete-time generalized plant (``dt > 0``), inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Numbers of measurements (last outputs) and controls (last inputs).
    method : {"riccati", "lmi"}
        ``"riccati"``: γ_opt by bisection on verified SB10DD feasibility, controller from SB10DD at γ_b.
        ``"lmi"``: γ_opt minimised in one SDP (discrete bounded-real lemma, change of variables), controller
        from a second SDP at γ_b (see the module docstring).
    backoff : float
        The controller is designed at ``γ_b = backoff × γ_opt`` (> 1).
    gamma : float, optional
        Design at this γ instead (γ_opt is still computed; it must be ≥ γ_opt).
    lmi_form : {"auto", "z", "bilinear"}
        LMI route only.  ``"z"``: the z-domain LMIs of the module docstring.  ``"bilinear"``: the same discrete
        bounded-real lemma written in Cayley coordinates (the plant mapped by ``z = (1 + s)/(1 − s)`` has the
        same Lyapunov matrix in the continuous BRL), solved by :func:`hinf_lmi.hinfsyn` and mapped back — exact,
        and well conditioned for fast sampling where plant poles crowd ``z = 1``; it needs ``D21`` square (the
        continuous LMI route's scope).  ``"auto"`` (default): ``"z"`` first when every pole is at least
        :data:`Z_FORM_MIN_DISTANCE` from ``z = 1``, else ``"bilinear"`` first; a Clarabel failure, an
        out-of-scope plant or a controller that does not verify falls back to the other form
        (``diagnostics["lmi_form"]``, ``["lmi_form_errors"]``).

    Returns
    -------
    hinf_lmi.HinfDesign
        ``K`` is a discrete ``StateSpace`` with the plant's ``dt``; ``gamma`` the achieved discrete H∞ norm;
        ``status`` ``"ok"`` (stable, ``gamma ≤ gamma_b·(1+1e-6)``), ``"unstable"`` or ``"unverified"``.

    Raises
    ------
    DiscreteTimeError
        ``P`` is continuous-time.
    InputError, RankConditionError
        Bad arguments, rank-deficient D12 / D21.
    InfeasibleError
        ``gamma`` below γ_opt, or no finite γ is feasible.
    SolverError
        Clarabel failed (LMI route).

    Examples
    --------
    >>> import control as ct
    >>> Ts = 1e-3                               # the seed paper's problem sampled at 1 kHz
    >>> gp = discrete_generalized_plant(ct.c2d(ct.tf([0.0119], [1, 563.33, 1.809]), Ts),
    ...                                 ct.c2d(ct.tf([0.09, 1], [1, 0.2]), Ts, "tustin"), 0.1,
    ...                                 ct.c2d(ct.tf([2.522], [1, 0.23]), Ts, "tustin"))
    >>> d = hinfsyn_discrete(gp.P, gp.nmeas, gp.ncon)
    >>> round(d.gamma_opt, 4), d.status, d.K.dt
    (4.9748, 'ok', 0.001)
    """
    _check_options(method, backoff, gamma)
    if lmi_form not in LMI_FORMS:
        raise InputError(f"lmi_form must be one of {LMI_FORMS}, got {lmi_form!r}")
    dt = _check_plant(P, nmeas, ncon)
    t0 = time.perf_counter()
    *_, D12, D21, D22 = _split(P, nmeas, ncon)
    _check_ranks(D12, D21)
    diag: dict = {}
    timings: dict = {"setup": time.perf_counter() - t0}
    if method == "riccati":
        t1 = time.perf_counter()
        gamma_opt, calls, binfo = _gamma_search(P, nmeas, ncon)
        timings["gamma_solve"] = time.perf_counter() - t1
        diag["sb10dd_calls"] = calls
        diag.update(binfo)
        est = binfo.get("cayley_sb10ad_estimate")
        if gamma is not None and gamma < gamma_opt * (1 - 1e-6):
            raise InfeasibleError(f"gamma={gamma:.6g} is below γ_opt={gamma_opt:.6g} (SB10DD): choose gamma ≥ "
                                  "γ_opt")
        gb = backoff * gamma_opt if gamma is None else float(gamma)
        t2 = time.perf_counter()
        ctrl = _riccati_controller(P, nmeas, ncon, gamma_opt, gb)
        if not ctrl["verified"] and binfo["gamma_opt_source"] == "sb10ad-bilinear":
            # no controller verifies at γ_b of the unconfirmed SB10AD estimate: the estimate is rejected and the
            # γ search is redone on SB10DD alone
            t3 = time.perf_counter()
            g2, calls2, binfo2 = _gamma_search(P, nmeas, ncon, use_estimate=False)
            timings["gamma_solve"] += time.perf_counter() - t3
            gb2 = backoff * g2 if gamma is None else float(gamma)
            ctrl2 = _riccati_controller(P, nmeas, ncon, g2, gb2) if gamma is None or gamma >= g2 * (1 - 1e-6) \
                else None
            rejected_estimate = {"gamma_opt": float(gamma_opt), "gamma_b": float(gb),
                                 "reason": ctrl["rejected"][-1][1] if ctrl["rejected"] else "no controller verifies"}
            if ctrl2 is not None and ctrl2["verified"]:
                gamma_opt, gb, ctrl = g2, gb2, ctrl2
                diag.update(binfo2)
                diag["cayley_sb10ad_estimate"] = binfo["cayley_sb10ad_estimate"]
            diag["sb10ad_estimate_rejected"] = rejected_estimate
            diag["sb10dd_calls"] = calls + calls2
            diag["sb10dd_controller_calls"] = ctrl["calls"] + (ctrl2["calls"] if ctrl2 is not None else 0)
        diag.setdefault("sb10dd_controller_calls", ctrl["calls"])
        if "bisection_stopped" in diag:
            diag["gamma_opt_warning"] = (f"{diag['bisection_stopped']}: γ_opt may lie well above the optimum; "
                                         "compare with method='lmi'")
        elif est is not None and abs(gamma_opt - est) > CAYLEY_AGREE_RTOL * est:
            diag["gamma_opt_warning"] = (f"SB10DD bisection γ_opt = {gamma_opt:.8g} disagrees with SB10AD on the "
                                         f"Cayley-mapped plant ({est:.8g}): SB10DD is unreliable on this plant; "
                                         "compare with method='lmi'")
        diag["gamma_design"] = ctrl["gamma_design"]
        diag["controller_source"] = ctrl["source"]
        if ctrl["rejected"]:
            diag["sb10dd_rejected"] = ctrl["rejected"]
        Kt, verified_loop = ctrl["K"], ctrl["loop"]
        if ctrl["rcond"] is not None:
            diag["rcond"] = ctrl["rcond"]
        timings["controller_solve"] = time.perf_counter() - t2
    else:
        P0 = P
        if np.any(D22 != 0):
            D0 = np.asarray(P.D, dtype=float).copy()
            D0[-nmeas:, -ncon:] = 0.0
            P0 = ct.ss(P.A, P.B, P.C, D0, dt)
        if lmi_form == "auto":
            lam = np.linalg.eigvals(np.asarray(P.A, dtype=float)) if P.nstates else np.zeros(0)
            near_one = lam.size > 0 and np.min(np.abs(1.0 - lam)) < Z_FORM_MIN_DISTANCE
            forms = ["bilinear", "z"] if near_one else ["z", "bilinear"]
        else:
            forms = [lmi_form]
        # each form in turn until one gives a controller that verifies (a form out of scope, a Clarabel
        # failure or a controller that does not verify moves on to the other form in "auto" mode)
        first, chosen, errors, verified_loop = None, None, {}, None
        for form in forms:
            try:
                sol = (_lmi_design if form == "z" else _bilinear_design)(P0, nmeas, ncon, backoff, gamma)
            except (SolverError, UnsupportedProblemError) as exc:
                if len(forms) == 1:
                    raise
                errors[form] = str(exc)
                continue
            Kf = _loop_shift(sol["K"], D22, nmeas, ncon) if np.any(D22 != 0) else sol["K"]
            entry = (form, sol, Kf)
            first = first or entry
            v = _norm_of_loop(P, _ss(*Kf, dt, nmeas, ncon), nmeas, ncon)
            stable_f, g_f = v[0], v[1]
            if stable_f and g_f <= sol["gamma_b"] * (1 + GAMMA_VERIFY_RTOL):
                chosen, verified_loop = entry, v
                break
            errors[form] = f"controller does not verify (achieved γ = {g_f:.8g}, bound {sol['gamma_b']:.8g})"
        if first is None:
            raise SolverError("both LMI forms failed: " + "; ".join(f"{k}: {v}" for k, v in errors.items()))
        form, sol, Kt = chosen if chosen is not None else first
        if errors:
            diag["lmi_form_errors"] = errors
        diag["lmi_form"] = form
        gamma_opt, gb = sol["gamma_opt"], sol["gamma_b"]
        timings.update(sol["timings"])
        diag.update(sol["diagnostics"])
    timings["solve"] = timings.get("gamma_solve", 0.0) + timings.get("controller_solve", 0.0)
    t3 = time.perf_counter()
    K = _ss(*Kt, dt, nmeas, ncon)
    # the verification the controller stage did for this very controller, else now
    stable, g, cl, w_peak = verified_loop if verified_loop is not None else _norm_of_loop(P, K, nmeas, ncon)
    bound = gb * (1 + GAMMA_VERIFY_RTOL)
    if not stable:
        status = "unstable"
        diag["verification"] = "the closed loop is not Schur-stable"
    elif not g <= bound:
        status = "unverified"
        diag["verification"] = f"achieved γ = {g:.10g} exceeds the design bound {bound:.10g}"
    else:
        status = "ok"
    # the lower bound on γ_opt of the bilinear-mapped continuous plant (the H∞ norm, hence γ_opt, is invariant
    # under z = (1 + s)/(1 − s) and under the frequency scaling s → s·dt/2 that makes the map Tustin's: the mapped
    # plant is then close to the continuous plant the discrete one samples, and as well scaled); the frequency-wise
    # bound is tried first at the closed loop's peak, mapped there (ω ↦ (2/dt) tan(ω dt/2)), as in continuous time
    # (the delivered controller's norm, when it verifies, refutes Riccati-condition verdicts that fail above it)
    t_lb = time.perf_counter()
    Pc = tustin_to_continuous(P)
    w_c = 2.0 / dt * np.tan(w_peak * dt / 2.0) if stable and 0.0 < w_peak * dt < np.pi * (1 - 1e-9) else None
    lower = gamma_lower_bound(Pc, nmeas, ncon, float(gamma_opt), frequencies=None if w_c is None else (w_c,),
                              achieved=float(g) if status == "ok" else None)
    gamma_lower, diag["gamma_lower_method"] = float(lower.gamma_lower), lower.method
    if lower.details.get("riccati_refuted"):
        diag["gamma_lower_note"] = lower.details["reason"] if lower.method == "riccati-conditions" else \
            "Riccati conditions refuted on this plant (they fail above the delivered controller's norm)"
    gap = (float(gamma_opt) - gamma_lower) / float(gamma_opt)
    if status == "ok" and not gap <= GAMMA_GAP_MAX:
        status = "gamma_gap"
        diag["verification"] = (f"γ_opt = {gamma_opt:.10g} is not proved near the optimum: the lower bound "
                                f"{gamma_lower:.10g} ({diag['gamma_lower_method']}) leaves a relative gap {gap:.3g} "
                                f"> {GAMMA_GAP_MAX:g}")
    timings["lower_bound"] = time.perf_counter() - t_lb
    poles = np.linalg.eigvals(K.A) if K.nstates else np.zeros(0)
    fastest = float(np.max(np.abs(np.log(poles + 0j)))) / dt if poles.size and np.all(poles != 0) else 0.0
    diag["closed_loop_spectral_radius"] = spectral_radius(cl.A)
    diag["max_controller_pole"] = fastest
    timings["verify"] = time.perf_counter() - t3
    timings["total"] = time.perf_counter() - t0
    return HinfDesign(K=K, gamma_opt=float(gamma_opt), gamma=float(g), closed_loop=cl, method=method,
                               status=status, timings=timings, diagnostics=diag, gamma_b=float(gb), stable=stable,
                               controller_order=K.nstates, max_controller_pole=fastest, omega_max=np.pi / dt,
                               gamma_lower=gamma_lower, gamma_gap=float(gap))


# ----------------------------------------------------------------------------------------------------------
# mixed sensitivity
# ----------------------------------------------------------------------------------------------------------
def _as_dss(W: Any, name: str, dt: float | None, *, weight: bool = True) -> ct.StateSpace | None:
    if W is None:
        return None
    if isinstance(W, (int, float, np.integer, np.floating)) and not isinstance(W, bool):
        if dt is None:
            raise InputError(f"{name} is a number but G gives no sample time")
        return ct.ss([], [], [], [[float(W)]], dt)
    if isinstance(W, ct.TransferFunction):
        if not _is_discrete(W) and all(len(np.atleast_1d(np.squeeze(d))) == 1 for d in W.den[0]) and all(
                len(np.atleast_1d(np.squeeze(nn))) == 1 for nn in W.num[0]):
            # a static gain given as a continuous TransferFunction: take it at the plant's rate
            return ct.ss([], [], [], [[float(np.squeeze(W.num[0][0]) / np.squeeze(W.den[0][0]))]], dt)
        if W.ninputs == 1 and W.noutputs == 1 and _is_discrete(W):
            # SISO: scipy's controllable-canonical realisation (much faster than control.ss's SLICOT TD04AD)
            num, den = np.atleast_1d(np.squeeze(W.num[0][0])), np.atleast_1d(np.squeeze(W.den[0][0]))
            num = np.trim_zeros(num, "f") if np.any(num) else np.zeros(1)
            if num.size > den.size:
                raise InputError(f"{name} is improper (more zeros than poles)")
            k = num[0] / den[0] if num.size == den.size else 0.0
            if num.size == den.size and np.allclose(num, k * den, rtol=1e-13, atol=0.0):
                # a static gain written with common factors, e.g. control.c2d of a constant: (a z − a)/(z − 1)
                W = ct.ss([], [], [], [[float(k)]], W.dt)
            else:
                W = ct.ss(*sig.tf2ss(num, den), W.dt)
        else:
            W = ct.ss(W)
    if not isinstance(W, ct.StateSpace):
        raise InputError(f"{name} must be a discrete control.TransferFunction/StateSpace or a number, "
                         f"not {type(W).__name__}")
    if not _is_discrete(W):
        raise DiscreteTimeError(f"{name} is continuous-time (dt={W.dt!r}): mixsyn_discrete needs every weight "
                                "sampled at the plant's rate (control.c2d(W, Ts, 'tustin'))")
    if dt is not None and not np.isclose(float(W.dt), dt, rtol=1e-12):
        raise InputError(f"{name} has sample time {W.dt} but the plant has {dt}: discretise all at the same rate")
    for M in (W.A, W.B, W.C, W.D):
        if not np.all(np.isfinite(np.asarray(M, dtype=float))):
            raise InputError(f"{name} has non-finite entries")
    if weight and W.nstates and spectral_radius(W.A) >= 1.0:
        raise InputError(f"{name} has a pole on or outside the unit circle (|z| = {spectral_radius(W.A):.6g}): "
                         "weights must be stable")
    return W


def _balanced_blocks(S: ct.StateSpace) -> tuple[np.ndarray, ...]:
    A, B, C, D = (np.asarray(M, dtype=float) for M in (S.A, S.B, S.C, S.D))
    if A.size == 0:
        return np.zeros((0, 0)), np.zeros((0, B.shape[1] if B.ndim == 2 else D.shape[1])), \
            np.zeros((D.shape[0], 0)), D
    sc = _state_scaling(A, B, C)
    return A / sc[:, None] * sc[None, :], B / sc[:, None], C * sc[None, :], D


def discrete_generalized_plant(G: Any, W1: Any, W2: Any = None, W3: Any = None) -> Any:
    """The discrete augmented plant of ``‖[W1 S; W2 K S; W3 T]‖∞`` (MATLAB ``augw`` convention).

    ``z = [W1 e; W2 u; W3 y]``, ``e = r − G u``, ``u = K e``; inputs ``[r; u]``, outputs ``[z; e]``, states
    ``[G, W1, W2, W3]`` (each block diagonally balanced).

    Returns
    -------
    GeneralizedPlant-like
        A :class:`hinf_lmi.GeneralizedPlant` with ``P``, ``nmeas``, ``ncon`` (``omega_max = π/dt``).

    Examples
    --------
    >>> import control as ct
    >>> G = ct.c2d(ct.tf([1.0], [1.0, 1.0]), 0.01)
    >>> gp = discrete_generalized_plant(G, ct.c2d(ct.tf([1.0], [1.0, 0.1]), 0.01, "tustin"), 0.1)
    >>> gp.P.nstates, gp.nmeas, gp.ncon, gp.P.dt
    (2, 1, 1, 0.01)
    """
    if isinstance(G, ct.TransferFunction):
        G = ct.ss(G)
    if not isinstance(G, ct.StateSpace):
        raise InputError(f"G must be a discrete control.TransferFunction or StateSpace, not {type(G).__name__}")
    if not _is_discrete(G):
        raise DiscreteTimeError(f"G is continuous-time (dt={G.dt!r}): discretise it (control.c2d(G, Ts, 'zoh')) "
                                "or use hinf_lmi.mixsyn")
    dt = float(G.dt)
    G = _as_dss(G, "G", dt, weight=False)
    Ws = {k: _as_dss(W, k, dt) for k, W in (("W1", W1), ("W2", W2), ("W3", W3))}
    if Ws["W1"] is None:
        raise InputError("W1 is required (the weight on S)")
    ny, nu = G.noutputs, G.ninputs
    Ag, Bg, Cg, Dg = _balanced_blocks(G)
    blocks = []
    for k, nin in (("W1", ny), ("W2", nu), ("W3", ny)):
        W = Ws[k]
        if W is None:
            continue
        if W.ninputs != nin:
            raise DimensionError(f"{k} has {W.ninputs} inputs, expected {nin}")
        blocks.append((k, *_balanced_blocks(W)))
    ng = Ag.shape[0]
    n = ng + sum(b[1].shape[0] for b in blocks)
    nz = sum(b[4].shape[0] for b in blocks)
    A = np.zeros((n, n))
    B = np.zeros((n, ny + nu))
    C = np.zeros((nz + ny, n))
    D = np.zeros((nz + ny, ny + nu))
    A[:ng, :ng], B[:ng, ny:] = Ag, Bg
    # signals as (state map, r map, u map): e = r − Cg xg − Dg u, y = Cg xg + Dg u, u = u
    eX, eR, eU = -Cg, np.eye(ny), -Dg
    yX, yR, yU = Cg, np.zeros((ny, ny)), Dg
    uX, uR, uU = np.zeros((nu, ng)), np.zeros((nu, ny)), np.eye(nu)
    sig = {"W1": (eX, eR, eU), "W2": (uX, uR, uU), "W3": (yX, yR, yU)}
    i, r = ng, 0
    sizes = {}
    for k, Aw, Bw, Cw, Dw in blocks:
        sX, sR, sU = sig[k]
        ni, nzi = Aw.shape[0], Dw.shape[0]
        A[i:i + ni, i:i + ni] = Aw
        A[i:i + ni, :ng] = Bw @ sX
        B[i:i + ni, :ny] = Bw @ sR
        B[i:i + ni, ny:] = Bw @ sU
        C[r:r + nzi, i:i + ni] = Cw
        C[r:r + nzi, :ng] = Dw @ sX
        D[r:r + nzi, :ny] = Dw @ sR
        D[r:r + nzi, ny:] = Dw @ sU
        sizes[k] = ni
        i += ni
        r += nzi
    C[nz:, :ng], D[nz:, :ny], D[nz:, ny:] = eX, eR, eU
    P = ct.ss(A, B, C, D, dt)
    return GeneralizedPlant(P=P, nmeas=ny, ncon=nu, G=G, W1=Ws["W1"], W2=Ws["W2"], W3=Ws["W3"],
                                     omega_max=np.pi / dt, state_blocks={"G": ng, **sizes})


def mixsyn_discrete(G: Any, W1: Any, W2: Any = None, W3: Any = None, *, method: str = "riccati",
                    backoff: float = 1.01, gamma: float | None = None, lmi_form: str = "auto") -> HinfDesign:
    """Discrete mixed-sensitivity design, minimising ``‖[W1 S; W2 K S; W3 T]‖∞`` over the unit circle.

    Parameters
    ----------
    G : discrete TransferFunction or StateSpace
        The sampled plant (e.g. ``control.c2d(G, Ts, "zoh")``).
    W1, W2, W3 : discrete TransferFunction / StateSpace, number, or None
        Stable weights with the plant's sample time (numbers and static gains are taken at that rate).
    method, backoff, gamma, lmi_form
        As for :func:`hinfsyn_discrete`.

    Returns
    -------
    hinf_lmi.HinfDesign
        ``K`` acts as ``u = K e``, ``e = r − y``, with the plant's ``dt``.

    Examples
    --------
    >>> import control as ct
    >>> Ts = 0.01
    >>> G = ct.c2d(ct.tf([1.0], [1.0, 1.0]), Ts)
    >>> d = mixsyn_discrete(G, ct.c2d(ct.tf([1.0], [1.0, 0.1]), Ts, "tustin"), 0.1)
    >>> d.status, d.K.dt
    ('ok', 0.01)
    """
    t0 = time.perf_counter()
    _check_options(method, backoff, gamma)
    gp = discrete_generalized_plant(G, W1, W2, W3)
    t_aug = time.perf_counter() - t0
    d = hinfsyn_discrete(gp.P, gp.nmeas, gp.ncon, method=method, backoff=backoff, gamma=gamma,
                         lmi_form=lmi_form)
    timings = dict(d.timings)
    timings["setup"] += t_aug
    timings["total"] += t_aug
    return HinfDesign(K=d.K, gamma_opt=d.gamma_opt, gamma=d.gamma, closed_loop=d.closed_loop,
                               method=d.method, status=d.status, timings=timings, diagnostics=d.diagnostics,
                               gamma_b=d.gamma_b, stable=d.stable, controller_order=d.controller_order,
                               max_controller_pole=d.max_controller_pole, omega_max=d.omega_max,
                               gamma_lower=d.gamma_lower, gamma_gap=d.gamma_gap)
