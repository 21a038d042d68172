"""Verified H∞ synthesis: ``hinfsyn`` (any generalized plant) and ``mixsyn`` (the seed paper's §4.4 problem).

Both routes — LMI (:mod:`hinf_lmi.lmi`, cvxpy + Clarabel) and Riccati (:mod:`hinf_lmi.riccati`, SLICOT) —
deliver a controller designed at ``backoff × γ_opt`` and every controller is verified the same way, outside
the method that produced it: the closed loop is formed from the *original* generalized plant, its stability is
checked on its A matrix and certified against rounding (:func:`hinf_lmi.norms.stability`) and its H∞ norm is computed by our own
Bruinsma–Steinbuch routine (:func:`hinf_lmi.norms.hinf_norm`).  ``status == "ok"`` only when the loop is stable,
the achieved norm satisfies ``γ ≤ backoff × γ_opt × (1 + 1e-6)`` and the fastest controller pole is at most
``1e3 × ω_max``.  Assumption checks follow the style of RobustAndOptimalControl.jl's ``hinfsynthesize``:
each standard assumption is tested up front and reported with the culprit and the remedy.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from ._blocks import block as _block
from .errors import (DiscreteTimeError, ImaginaryAxisZeroError, InputError, RankConditionError, SolverError,
                     StabilizabilityError)
from .lmi import lmi_synthesis, split_plant
from .norms import stability_and_norm
from .plant import GeneralizedPlant, generalized_plant

#: Relative slack allowed between the achieved norm and backoff × γ_opt (the issue's acceptance bound).
GAMMA_VERIFY_RTOL = 1e-6
#: A controller pole faster than this multiple of ω_max is "needlessly fast".
FAST_POLE_FACTOR = 1e3
#: Rank decisions use this relative tolerance on singular values.
RANK_RTOL = 1e-10
#: Invariant zeros with |Re z| ≤ this × max(1, |z|) are on the imaginary axis.
ZERO_AXIS_RTOL = 1e-8

METHODS = ("lmi", "riccati")


@dataclass(frozen=True)
class HinfDesign:
    """A verified H∞ design.

    Attributes
    ----------
    K : control.StateSpace
        The controller, ``u = K y`` (for ``mixsyn``: ``u = K e``, ``e = r − y``).
    gamma_opt : float
        The optimal γ found by the method (LMI: certified upper bound of the infimum; Riccati: SB10AD).
    gamma : float
        The closed-loop H∞ norm that ``K`` achieves (our own norm routine; ``inf`` if unstable).
    closed_loop : control.StateSpace
        The closed loop from w to z.
    method : str
        ``"lmi"`` or ``"riccati"``.
    status : str
        ``"ok"`` only for a verified design; otherwise ``"unstable"``, ``"unverified"`` (norm above the
        bound) or ``"fast_poles"``.
    timings : dict
        ``setup``, ``solve`` and ``total`` seconds (plus method-specific parts).
    diagnostics : dict
        LMI minimum eigenvalues (``lmi_min_eig_gamma``, ``lmi_min_eig_controller``), condition numbers of the
        reconstruction (``cond_T``, ``cond_R``), fastest controller pole, solver iterations and statuses
        (``gamma_solves``), ``controller_form`` (central Riccati gain or controller LMI), ``path`` (the
        full-information reduction, or the reduced problem of an unstable plant with ``n_unstable``),
        ``gamma_polish`` (when no γ solve was trusted: the certified γ before and after polishing),
        ``central_attempt`` / ``controller_lmi_error`` (see :func:`hinfsyn`), and on failure ``verification``
        (why the design is not "ok").
    gamma_b : float
        The γ the controller was designed for (``backoff × gamma_opt``).
    """

    K: ct.StateSpace
    gamma_opt: float
    gamma: float
    closed_loop: ct.StateSpace
    method: str
    status: str
    timings: dict = field(default_factory=dict)
    diagnostics: dict = field(default_factory=dict)
    gamma_b: float = float("nan")
    stable: bool = False
    controller_order: int = 0
    max_controller_pole: float = 0.0
    omega_max: float = 1.0

    @property
    def ok(self) -> bool:
        """True when the design passed verification."""
        return self.status == "ok"


# ----------------------------------------------------------------------------------------------------------
# assumption checks
# ----------------------------------------------------------------------------------------------------------
def _rank(M: np.ndarray) -> int:
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > RANK_RTOL * max(1.0, s[0])))


def _unstable_modes_ok(A: np.ndarray, M: np.ndarray, *, left: bool) -> tuple[bool, complex | None]:
    """PBH test on the closed-RHP eigenvalues: rank [A − λI, B] = n (left=False) or [A − λI; C] (left=True)."""
    n = A.shape[0]
    for lam in np.linalg.eigvals(A) if n else []:
        if lam.real < -1e-9 * max(1.0, abs(lam)):
            continue
        Z = A - lam * np.eye(n)
        test = np.vstack([Z, M]) if left else np.hstack([Z, M])
        s = np.linalg.svd(test, compute_uv=False)
        if s[-1] <= 1e-9 * max(1.0, s[0]):
            return False, lam
    return True, None


def _axis_zeros(A, B, C, D) -> np.ndarray:
    """Invariant zeros on (or near) the imaginary axis of (A, B, C, D) with D of full column or row rank.

    With D of full column rank, λ is an invariant zero iff it is an unobservable mode of
    ``(A − B D⁺ C, (I − D D⁺) C)``; with full row rank, iff it is an uncontrollable mode of
    ``(A − B D⁺ C, B (I − D⁺ D))``.  Only modes near the imaginary axis are tested (PBH rank test).
    """
    n = A.shape[0]
    if n == 0:
        return np.zeros(0, dtype=complex)
    Dp = np.linalg.pinv(D)
    At = A - B @ Dp @ C
    tall = D.shape[0] >= D.shape[1]
    M = (np.eye(D.shape[0]) - D @ Dp) @ C if tall else B @ (np.eye(D.shape[1]) - Dp @ D)
    found = []
    for lam in np.linalg.eigvals(At):
        if abs(lam.real) > 1e-6 * max(1.0, abs(lam)):
            continue
        Z = At - lam * np.eye(n)
        test = np.vstack([Z, M]) if tall else np.hstack([Z, M])
        sv = np.linalg.svd(test, compute_uv=False)
        if sv[-1] <= 1e-9 * max(1.0, sv[0]):
            found.append(lam)
    return np.asarray(found, dtype=complex)


def check_assumptions(P: Any, nmeas: int, ncon: int) -> dict:
    """Check the standard H∞ assumptions on a generalized plant; raise a typed error naming the remedy.

    Returns
    -------
    dict
        Diagnostics of the checks (ranks, zeros closest to the imaginary axis).

    Raises
    ------
    RankConditionError, StabilizabilityError, ImaginaryAxisZeroError, InputError
    """
    A, B1, B2, C1, C2, D11, D12, D21, D22 = split_plant(P, nmeas, ncon)
    if _rank(D12) < D12.shape[1]:
        raise RankConditionError(
            "D12 does not have full column rank: there is no penalty on u at high frequency: give W2 "
            "(a constant or biproper weight on the control signal)")
    if _rank(D21) < D21.shape[0]:
        raise RankConditionError(
            "D21 does not have full row rank: the measurement is not corrupted by every disturbance at high "
            "frequency: add measurement noise to w (a small identity feedthrough)")
    ok, lam = _unstable_modes_ok(A, B2, left=False)
    if not ok:
        raise StabilizabilityError(
            f"(A, B2) is not stabilizable: the mode at {lam.real:+.4g}{lam.imag:+.4g}j cannot be moved by u, so "
            "no controller can stabilise it.  An unstable pole-zero cancellation in G does this (its realisation "
            "is then not minimal): remove the cancelled factor from G (control.minreal) if it is exact in the "
            "physical system; otherwise remove the mode from the model")
    ok, lam = _unstable_modes_ok(A, C2, left=True)
    if not ok:
        on_axis = abs(lam.real) <= 1e-6 * max(1.0, abs(lam))
        cause = ("a weight pole on the imaginary axis (e.g. an integrator in W1) does this: use "
                 "integrator_shift=eps" if on_axis else
                 "no controller can stabilise it.  An unstable pole-zero cancellation in G does this (its "
                 "realisation is then not minimal): remove the cancelled factor from G (control.minreal) if it "
                 "is exact in the physical system")
        raise StabilizabilityError(
            f"(A, C2) is not detectable: the mode at {lam.real:+.4g}{lam.imag:+.4g}j is not seen by the "
            f"measurement; {cause}")
    diag = {}
    for name, (Bx, Cx, Dx) in {"P12": (B2, C1, D12), "P21": (B1, C2, D21)}.items():
        z = _axis_zeros(A, Bx, Cx, Dx)
        on = z[np.abs(z.real) <= ZERO_AXIS_RTOL * np.maximum(1.0, np.abs(z))] if z.size else z
        if on.size:
            zz = on[0]
            hint = ("a plant zero on the imaginary axis (G(s) has a zero at %+.4g%+.4gj)" % (zz.real, zz.imag)
                    if name == "P12" else "a weight or plant pole on the imaginary axis")
            raise ImaginaryAxisZeroError(
                f"{name} has an invariant zero on the imaginary axis at {zz.real:+.4g}{zz.imag:+.4g}j ({hint}): "
                "the H∞ problem is singular; shift it slightly into the left half-plane")
    return diag


# ----------------------------------------------------------------------------------------------------------
# closed loop and verification
# ----------------------------------------------------------------------------------------------------------
def closed_loop(P: Any, K: ct.StateSpace, nmeas: int, ncon: int) -> ct.StateSpace:
    """Lower LFT ``F_l(P, K)`` for ``u = K y`` (handles D22 ≠ 0 and DK ≠ 0).

    Raises
    ------
    InputError
        If ``I − D22 DK`` is singular (the loop is ill-posed).
    """
    A, B1, B2, C1, C2, D11, D12, D21, D22 = split_plant(P, nmeas, ncon)
    AK, BK, CK, DK = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    nk = AK.shape[0]
    BK = BK.reshape(nk, nmeas)
    CK = CK.reshape(ncon, nk)
    E = np.eye(nmeas) - D22 @ DK
    if np.linalg.cond(E) > 1e12:
        raise InputError("the feedback loop is ill-posed: I − D22·DK is singular")
    Ei = np.linalg.inv(E)  # y = Ei (C2 x + D21 w + D22 CK xk)
    Fi = np.eye(ncon) + DK @ Ei @ D22  # u = CK xk + DK y
    # u = Fi CK xk + DK Ei (C2 x + D21 w)
    Uu_x = DK @ Ei @ C2
    Uu_k = Fi @ CK
    Uu_w = DK @ Ei @ D21
    Yx, Yk, Yw = Ei @ C2, Ei @ D22 @ CK, Ei @ D21
    Acl = _block([[A + B2 @ Uu_x, B2 @ Uu_k], [BK @ Yx, AK + BK @ Yk]])
    Bcl = np.vstack([B1 + B2 @ Uu_w, BK @ Yw])
    Ccl = np.hstack([C1 + D12 @ Uu_x, D12 @ Uu_k])
    Dcl = D11 + D12 @ Uu_w
    return ct.ss(Acl, Bcl, Ccl, Dcl)


def _verify(P, nmeas, ncon, Kt: tuple, method: str, gamma_opt: float, gamma_b: float, backoff: float,
            omega_max: float, timings: dict, diag: dict) -> HinfDesign:
    t0 = time.perf_counter()
    AK, BK, CK, DK = (np.atleast_2d(np.asarray(M, dtype=float)) for M in Kt)
    nk = AK.shape[0] if AK.size else 0
    K = ct.ss(AK.reshape(nk, nk), BK.reshape(nk, nmeas), CK.reshape(ncon, nk), DK.reshape(ncon, nmeas))
    cl = closed_loop(P, K, nmeas, ncon)
    stab, gamma = stability_and_norm(cl)
    stable = bool(stab.stable)
    gamma = gamma if stable else float("inf")
    poles = np.linalg.eigvals(K.A) if nk else np.zeros(0)
    fastest = float(np.max(np.abs(poles))) if poles.size else 0.0
    diag = dict(diag)
    diag["max_controller_pole"] = fastest
    diag["closed_loop_spectral_abscissa"] = float(stab.spectral_abscissa) if cl.nstates else 0.0
    diag["stability_certified"] = bool(stab.certified)
    bound = gamma_b * (1 + GAMMA_VERIFY_RTOL)
    if not stable:
        status = "unstable"
    elif not stab.certified:
        status = "unverified"
        diag["verification"] = ("closed-loop stability cannot be certified in floating point (poles too close "
                                "to the imaginary axis for the conditioning of the closed-loop A matrix)")
    elif not gamma <= bound:
        status = "unverified"
        diag["verification"] = f"achieved γ = {gamma:.10g} exceeds the design bound {bound:.10g}"
    elif fastest > FAST_POLE_FACTOR * omega_max:
        status = "fast_poles"
        diag["verification"] = (f"fastest controller pole {fastest:.3g} rad/s exceeds "
                                f"{FAST_POLE_FACTOR:g} × ω_max = {FAST_POLE_FACTOR * omega_max:.3g} rad/s")
    else:
        status = "ok"
    timings = dict(timings)
    timings["verify"] = time.perf_counter() - t0
    return HinfDesign(K=K, gamma_opt=float(gamma_opt), gamma=float(gamma), closed_loop=cl, method=method,
                      status=status, timings=timings, diagnostics=diag, gamma_b=float(gamma_b), stable=stable,
                      controller_order=nk, max_controller_pole=fastest, omega_max=float(omega_max))


def _omega_max_of(P: Any) -> float:
    A = np.asarray(P.A)
    if A.size == 0:
        return 1.0
    return float(max(1.0, np.max(np.abs(np.linalg.eigvals(A)))))


#: Keys of ``solver_opts`` (the LMI route's Clarabel options) and the largest accepted tolerance: γ_opt is a
#: certified upper bound whatever the tolerance, but above 1e-3 it is no longer worth calling optimal.
SOLVER_OPTS_KEYS = ("tol",)
MAX_SOLVER_TOL = 1e-3


def _real(x: Any) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)


def _check_arguments(method: Any, backoff: Any, solver: Any, solver_opts: Any, gamma: Any) -> None:
    """Validate the options shared by :func:`hinfsyn` and :func:`mixsyn` (typed errors naming the fix)."""
    if not isinstance(method, str) or method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    if not (_real(backoff) and np.isfinite(backoff) and backoff > 1.0):
        raise InputError(f"backoff must be a finite number > 1 (e.g. 1.01): the optimal γ is an infimum that no "
                         f"controller attains; got {backoff!r}")
    if str(solver).upper() != "CLARABEL":
        raise InputError(f"solver {solver!r} is not supported: the LMI route uses CLARABEL (SCS is not accurate "
                         "enough for γ to 1e-6)")
    if gamma is not None and not (_real(gamma) and np.isfinite(gamma) and gamma > 0):
        raise InputError(f"gamma must be a finite positive number (the γ to design the controller at), "
                         f"got {gamma!r}")
    if solver_opts is None:
        return
    if not isinstance(solver_opts, dict):
        raise InputError(f"solver_opts must be a dict such as {{'tol': 1e-9}}, got {type(solver_opts).__name__}")
    if solver_opts and method == "riccati":
        raise InputError("solver_opts apply to the LMI route's Clarabel solver; method='riccati' (SLICOT) "
                         "takes none")
    unknown = sorted(set(solver_opts) - set(SOLVER_OPTS_KEYS))
    if unknown:
        raise InputError(f"solver_opts has unknown key(s) {unknown}: the supported ones are {list(SOLVER_OPTS_KEYS)}")
    tol = solver_opts.get("tol")
    if tol is not None and not (_real(tol) and 0 < tol <= MAX_SOLVER_TOL):
        raise InputError(f"solver_opts['tol'] must be a number in (0, {MAX_SOLVER_TOL:g}] (default 1e-9), "
                         f"got {tol!r}")


def hinfsyn(P: Any, nmeas: int, ncon: int, *, method: str = "lmi", backoff: float = 1.01,
            solver: str = "CLARABEL", solver_opts: dict | None = None, gamma: float | None = None,
            check: bool = True, omega_max: float | None = None) -> HinfDesign:
    """H∞ synthesis for a generalized plant, with independent verification of the controller.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.  ``D22 ≠ 0`` is handled by the loop shift.
    nmeas, ncon : int
        Numbers of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    method : {"lmi", "riccati"}
        ``"lmi"``: cvxpy + Clarabel (see :mod:`hinf_lmi.lmi`); ``"riccati"``: SLICOT SB10AD/SB10FD.  The LMI
        route's full-information gain at γ_b is the central one from the R-inequality's Riccati equation; if that
        controller has needlessly fast poles or does not verify, the κ-bounded controller LMI is solved instead,
        and if Clarabel fails on that, the central controller is kept (``diagnostics["controller_form"]`` says
        which; ``diagnostics["central_attempt"]`` records a rejected central design and
        ``diagnostics["controller_lmi_error"]`` a failed retry, the design then keeping its non-"ok" status).
    backoff : float
        The controller is designed at ``backoff × γ_opt`` (> 1; default 1 % above the optimum).
    solver : str
        Conic solver for the LMI route; only ``"CLARABEL"`` is supported (SCS is not accurate enough).
    solver_opts : dict, optional
        Options of the LMI route's solver: ``{"tol": 1e-9}`` overrides Clarabel's gap/feasibility tolerance
        (at most 1e-3).  Unknown keys, and any options with ``method="riccati"``, are rejected.
    gamma : float, optional
        Design the controller at this γ instead of ``backoff × γ_opt``.
    check : bool
        Run the assumption checks first.
    omega_max : float, optional
        Bandwidth scale for the fast-pole test (``mixsyn`` passes the plant's and weights'); default
        ``max(1, spectral radius of A)``.

    Returns
    -------
    HinfDesign
        ``status == "ok"`` only for a verified design.

    Raises
    ------
    InputError and subclasses
        Bad arguments or violated assumptions (message names the culprit and the fix).
    SolverError
        The solver failed even after its documented remedies.
    InfeasibleError
        ``gamma`` below the optimum.

    Examples
    --------
    >>> import control as ct
    >>> from hinf_lmi import generalized_plant, hinfsyn
    >>> gp = generalized_plant(ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), 0.1,
    ...                        ct.tf([2.522], [1, 0.23]))
    >>> d = hinfsyn(gp.P, gp.nmeas, gp.ncon)
    >>> round(d.gamma_opt, 4), d.status
    (4.9748, 'ok')
    """
    _check_arguments(method, backoff, solver, solver_opts, gamma)
    if not isinstance(P, ct.StateSpace):
        raise InputError(f"P must be a control.StateSpace generalized plant, not {type(P).__name__}")
    if not (getattr(P, "dt", 0) in (0, None)):
        raise DiscreteTimeError(f"P is discrete-time (dt={P.dt}): hinf-lmi designs continuous-time controllers; "
                                "convert with control.d2c or build the model in continuous time")
    for M in (P.A, P.B, P.C, P.D):
        if not np.all(np.isfinite(np.asarray(M, dtype=float))):
            raise InputError("P has non-finite entries: give finite numbers")
    for label, k in (("nmeas", nmeas), ("ncon", ncon)):
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise InputError(f"{label} must be an integer (the number of measurements / controls), got {k!r}")
    if not (0 < ncon < P.ninputs and 0 < nmeas < P.noutputs):
        raise InputError(f"need 0 < ncon < {P.ninputs} and 0 < nmeas < {P.noutputs}; got ncon={ncon}, "
                         f"nmeas={nmeas}")
    t0 = time.perf_counter()
    diag: dict = {}
    if check:
        diag.update(check_assumptions(P, nmeas, ncon))
    # loop shift: design for P with D22 = 0, then K = K0 (I + D22 K0)^-1
    A, B1, B2, C1, C2, D11, D12, D21, D22 = split_plant(P, nmeas, ncon)
    P0 = P
    if np.any(D22 != 0):
        D0 = np.asarray(P.D, dtype=float).copy()
        D0[-nmeas:, -ncon:] = 0.0
        P0 = ct.ss(P.A, P.B, P.C, D0)
    t_checks = time.perf_counter() - t0
    tol = (solver_opts or {}).get("tol", None)
    om = _omega_max_of(P) if omega_max is None else float(omega_max)

    def design_with(controller: str) -> HinfDesign:
        if method == "lmi":
            kw = {} if tol is None else {"tol": float(tol)}
            sol = lmi_synthesis(P0, nmeas, ncon, backoff=backoff, gamma=gamma, omega_max=om,
                                controller=controller, **kw)
        else:
            from .riccati import riccati_synthesis

            sol = riccati_synthesis(P0, nmeas, ncon, backoff=backoff, gamma=gamma)
        Kt = sol.K
        if np.any(D22 != 0):
            AK, BK, CK, DK = Kt
            E = np.linalg.inv(np.eye(ncon) + DK @ D22)
            # K = K0 (I + D22 K0)^-1  realised as a feedback of K0 around D22
            F = np.linalg.inv(np.eye(nmeas) + D22 @ DK)
            Kt = (AK - BK @ D22 @ E @ CK, BK @ F, E @ CK, DK @ F)
        dg = dict(diag)
        dg.update(sol.diagnostics)
        gb = sol.diagnostics.get("gamma_b", backoff * sol.gamma_opt)
        timings = {"setup": t_checks + sol.timings.get("setup", 0.0),
                   "solve": sol.timings.get("gamma_solve", 0.0) + sol.timings.get("controller_solve", 0.0)}
        timings.update({k: v for k, v in sol.timings.items() if k != "setup"})
        return _verify(P, nmeas, ncon, Kt, method, sol.gamma_opt, gb, backoff, om, timings, dg)

    design = design_with("central")
    if (method == "lmi" and design.status != "ok" and "controller_solve" not in design.diagnostics
            and str(design.diagnostics.get("controller_form", "")).startswith("central")):
        # documented remedy: the central gain did not verify (e.g. needlessly fast poles) and the κ-bounded
        # controller LMI was not tried yet: solve it instead; if Clarabel fails on it, the central design is
        # returned with its (non-"ok") status
        try:
            retry = design_with("lmi")
        except SolverError as exc:
            design.diagnostics["controller_lmi_error"] = str(exc)
        else:
            retry.diagnostics["central_attempt"] = {"status": design.status, "gamma": design.gamma,
                                                    "max_controller_pole": design.max_controller_pole}
            design = retry
    total = time.perf_counter() - t0
    design.timings["total"] = total
    return design


def mixsyn(G: Any, W1: Any, W2: Any = None, W3: Any = None, *, method: str = "lmi", backoff: float = 1.01,
           solver: str = "CLARABEL", solver_opts: dict | None = None, gamma: float | None = None,
           integrator_shift: float | None = None) -> HinfDesign:
    """Mixed-sensitivity H∞ design, minimising ``‖[W1 S; W2 K S; W3 T]‖∞`` (seed paper §4.4, Fig. 5).

    Parameters
    ----------
    G : TransferFunction or StateSpace
        The plant (e.g. the paper's Eq. 11, ``0.0119/(s² + 563.33 s + 1.809)``).
    W1, W2, W3 : TransferFunction, StateSpace, scalar or None
        Weights on S, K·S and T (W2, W3 optional), stable and proper; see :func:`generalized_plant`.
    method, backoff, solver, solver_opts, gamma
        As for :func:`hinfsyn`.
    integrator_shift : float, optional
        Move imaginary-axis weight poles to ``-integrator_shift``.

    Returns
    -------
    HinfDesign
        ``K`` acts as ``u = K e`` with ``e = r − y``.

    Examples
    --------
    >>> import control as ct
    >>> d = mixsyn(ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), 0.1,
    ...            ct.tf([2.522], [1, 0.23]))
    >>> round(d.gamma_opt, 4), d.status
    (4.9748, 'ok')
    """
    _check_arguments(method, backoff, solver, solver_opts, gamma)
    t0 = time.perf_counter()
    gp: GeneralizedPlant = generalized_plant(G, W1, W2, W3, integrator_shift=integrator_shift)
    t_aug = time.perf_counter() - t0
    d = hinfsyn(gp.P, gp.nmeas, gp.ncon, method=method, backoff=backoff, solver=solver,
                solver_opts=solver_opts, gamma=gamma, omega_max=gp.omega_max)
    d.timings["setup"] += t_aug
    d.timings["total"] += t_aug
    return d
