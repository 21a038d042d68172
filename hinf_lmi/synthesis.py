"""Verified H∞ synthesis: ``hinfsyn`` (any generalized plant) and ``mixsyn`` (the seed paper's §4.4 problem).

The pipeline, in small steps (after RobustAndOptimalControl.jl's ``hinfsynthesize``): check the arguments; check
the standard assumptions (:mod:`hinf_lmi.assumptions`); remove ``D22`` by the loop shift; let the chosen method of
the registry (:mod:`hinf_lmi.methods`: LMI by cvxpy + Clarabel, Riccati by SLICOT) check its scope and compute
γ_opt; compute the design γ once (:func:`design_gamma`, ``γ_b = backoff × γ_opt`` or the requested γ); let the
method deliver a controller at γ_b; undo the loop shift; verify the controller on the original plant outside the
method (:mod:`hinf_lmi.verify`); if it fails and the method names a fallback form, try that at the same γ_b.
"""

from __future__ import annotations

import time
from typing import Any

import control as ct
import numpy as np

from .assumptions import check_assumptions
from .errors import DiscreteTimeError, InfeasibleError, InputError, SolverError
from .methods import get_method, method_names
from .methods.base import Problem, Solution
from .multiobjective import hinfsyn_region
from .plant import GeneralizedPlant, generalized_plant, split_plant
from .regions import PoleRegion
from .tolerances import GAMMA_BELOW_OPT_RTOL
from .verify import HinfDesign, Verification, verify_controller

__all__ = ["hinfsyn", "mixsyn", "design_gamma", "METHODS", "SOLVER_OPTS_KEYS", "MAX_SOLVER_TOL"]

#: The registered synthesis methods (see :mod:`hinf_lmi.methods`).
METHODS = method_names()


#: Keys of ``solver_opts`` (the LMI route's Clarabel options) and the largest accepted tolerance: γ_opt is a
#: certified upper bound whatever the tolerance, but above 1e-3 it is no longer worth calling optimal.
SOLVER_OPTS_KEYS = ("tol",)
MAX_SOLVER_TOL = 1e-3


def _real(x: Any) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)


def _check_arguments(method: Any, backoff: Any, solver: Any, solver_opts: Any, gamma: Any) -> None:
    """Validate the options shared by :func:`hinfsyn` and :func:`mixsyn` (typed errors naming the fix)."""
    m = get_method(method)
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
    if solver_opts and not m.takes_solver_opts:
        raise InputError(f"solver_opts apply to the LMI route's Clarabel solver; method={method!r} "
                         f"({m.backend}) takes none")
    unknown = sorted(set(solver_opts) - set(SOLVER_OPTS_KEYS))
    if unknown:
        raise InputError(f"solver_opts has unknown key(s) {unknown}: the supported ones are {list(SOLVER_OPTS_KEYS)}")
    tol = solver_opts.get("tol")
    if tol is not None and not (_real(tol) and 0 < tol <= MAX_SOLVER_TOL):
        raise InputError(f"solver_opts['tol'] must be a number in (0, {MAX_SOLVER_TOL:g}] (default 1e-9), "
                         f"got {tol!r}")


def design_gamma(gamma_opt: float, backoff: float, gamma: float | None = None) -> float:
    """The γ the controller is designed for: ``backoff × γ_opt``, or the requested ``gamma``.

    Raises
    ------
    InfeasibleError
        ``gamma`` is below γ_opt (by more than ``GAMMA_BELOW_OPT_RTOL``): no controller achieves it.

    Examples
    --------
    >>> design_gamma(2.0, 1.01)
    2.02
    """
    gb = backoff * gamma_opt if gamma is None else float(gamma)
    if gb < gamma_opt * (1 - GAMMA_BELOW_OPT_RTOL):
        raise InfeasibleError(f"γ = {gb:.6g} is below the optimal γ = {gamma_opt:.6g}: no controller achieves it")
    return gb


def _omega_max_of(P: Any) -> float:
    A = np.asarray(P.A)
    if A.size == 0:
        return 1.0
    return float(max(1.0, np.max(np.abs(np.linalg.eigvals(A)))))


def _unshift(Kt: tuple, D22: np.ndarray, nmeas: int, ncon: int) -> tuple:
    """Undo the loop shift: ``K = K0 (I + D22 K0)⁻¹`` realised as a feedback of K0 around D22."""
    if not np.any(D22 != 0):
        return Kt
    AK, BK, CK, DK = Kt
    E = np.linalg.inv(np.eye(ncon) + DK @ D22)
    F = np.linalg.inv(np.eye(nmeas) + D22 @ DK)
    return (AK - BK @ D22 @ E @ CK, BK @ F, E @ CK, DK @ F)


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
        ``"lmi"``: cvxpy + Clarabel (see :mod:`hinf_lmi.methods.lmi`); ``"riccati"``: SLICOT SB10AD/SB10FD.  The LMI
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
    return _hinfsyn(P, nmeas, ncon, method=method, backoff=backoff, solver=solver, solver_opts=solver_opts,
                    gamma=gamma, check=check, omega_max=omega_max)


def _hinfsyn(P: Any, nmeas: int, ncon: int, *, method: str, backoff: float, solver: str, solver_opts: dict | None,
             gamma: float | None, check: bool, omega_max: float | None, extra_setup: float = 0.0) -> HinfDesign:
    """:func:`hinfsyn`, with ``extra_setup`` seconds (mixsyn's augmentation) counted in setup and total."""
    _check_arguments(method, backoff, solver, solver_opts, gamma)
    if not isinstance(P, ct.StateSpace):
        raise InputError(f"P must be a control.StateSpace generalized plant, not {type(P).__name__}")
    if getattr(P, "dt", 0) not in (0, None):
        raise DiscreteTimeError(f"P is discrete-time (dt={P.dt}): hinf-lmi designs continuous-time controllers; "
                                "give the continuous-time model (dt=0): python-control has no d2c; discretise the "
                                "controller after design")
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
    diag: dict = check_assumptions(P, nmeas, ncon) if check else {}
    # loop shift: design for P with D22 = 0, then K = K0 (I + D22 K0)^-1
    D22 = split_plant(P, nmeas, ncon).D22
    P0 = P
    if np.any(D22 != 0):
        D0 = np.asarray(P.D, dtype=float).copy()
        D0[-nmeas:, -ncon:] = 0.0
        P0 = ct.ss(P.A, P.B, P.C, D0)
    tol = (solver_opts or {}).get("tol", None)
    om = _omega_max_of(P) if omega_max is None else float(omega_max)
    problem = Problem(P=P0, nmeas=nmeas, ncon=ncon, blocks=split_plant(P0, nmeas, ncon), omega_max=om,
                      tol=None if tol is None else float(tol))
    m = get_method(method)
    m.accepts(problem)
    t_checks = time.perf_counter() - t0
    step = m.optimal_gamma(problem)
    gb = design_gamma(step.gamma_opt, backoff, gamma)
    sol = m.controller(problem, step, gb)
    ver, t_verify = _verify(P, nmeas, ncon, sol, om, D22)
    extra: dict = {}
    if not ver.ok and sol.fallback is not None:
        # the method's documented remedy: a controller in its fallback form at the same γ_b (for the LMI method,
        # the κ-bounded controller LMI when the central gain did not verify); if that fails, the first design is
        # returned with its (non-"ok") status
        try:
            retry = m.controller(problem, step, gb, variant=sol.fallback)
        except SolverError as exc:
            extra["controller_lmi_error"] = str(exc)
        else:
            extra["central_attempt"] = {"status": ver.status, "gamma": ver.gamma,
                                        "max_controller_pole": ver.max_controller_pole}
            sol = retry
            ver, t_verify = _verify(P, nmeas, ncon, retry, om, D22)
    diag.update(step.diagnostics)
    diag.update(sol.diagnostics)
    diag.update(ver.diagnostics())
    diag.update(extra)
    timings = {"setup": extra_setup + t_checks + step.timings.get("setup", 0.0) + sol.timings.get("setup", 0.0),
               "solve": step.timings.get("gamma_solve", 0.0) + sol.timings.get("controller_solve", 0.0)}
    timings.update({k: v for k, v in step.timings.items() if k != "setup"})
    timings.update({k: v for k, v in sol.timings.items() if k != "setup"})
    timings["verify"] = t_verify
    timings["total"] = extra_setup + time.perf_counter() - t0
    return HinfDesign(K=ver.K, gamma_opt=float(step.gamma_opt), gamma=float(ver.gamma), closed_loop=ver.closed_loop,
                      method=method, status=ver.status, timings=timings, diagnostics=diag, gamma_b=float(gb),
                      stable=ver.stable, controller_order=ver.K.nstates, max_controller_pole=ver.max_controller_pole,
                      omega_max=float(om))


def _region_design(gp: GeneralizedPlant, region: PoleRegion, backoff: float, t_aug: float) -> HinfDesign:
    """A mixed-sensitivity design with a pole region, as a :class:`HinfDesign` (the region design's own
    verification — stability, achieved norm ≤ bound, poles in the region — plus the fast-pole rule)."""
    t0 = time.perf_counter()
    check = check_assumptions(gp.P, gp.nmeas, gp.ncon)
    md = hinfsyn_region(gp.P, gp.nmeas, gp.ncon, region, backoff=backoff)
    ver = verify_controller(gp.P, gp.nmeas, gp.ncon, md.K, md.gamma_bound, gp.omega_max)
    status = md.status if md.status != "ok" else ver.status
    diag = {**check, **md.diagnostics, **ver.diagnostics(), "region": region.describe(),
            "poles_in_region": bool(md.poles_in_region), "path": f"pole region ({md.diagnostics.get('form')})"}
    timings = {**md.timings, "setup": t_aug + md.timings.get("setup", 0.0),
               "total": t_aug + time.perf_counter() - t0}
    return HinfDesign(K=md.K, gamma_opt=float(md.gamma_opt), gamma=float(md.gamma), closed_loop=md.closed_loop,
                      method="lmi", status=status, timings=timings, diagnostics=diag, gamma_b=float(md.gamma_bound),
                      stable=bool(md.stable), controller_order=md.K.nstates,
                      max_controller_pole=ver.max_controller_pole, omega_max=float(gp.omega_max))


def _verify(P: Any, nmeas: int, ncon: int, sol: Solution, omega_max: float,
            D22: np.ndarray) -> tuple[Verification, float]:
    """The verification of a method's controller on the original plant, and its time (s)."""
    t = time.perf_counter()
    ver = verify_controller(P, nmeas, ncon, _unshift(sol.K, D22, nmeas, ncon), sol.gamma_b, omega_max)
    return ver, time.perf_counter() - t


def mixsyn(G: Any, W1: Any, W2: Any = None, W3: Any = None, *, method: str = "lmi", backoff: float = 1.01,
           solver: str = "CLARABEL", solver_opts: dict | None = None, gamma: float | None = None,
           integrator_shift: float | None = None, region: PoleRegion | None = None) -> HinfDesign:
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
    region : PoleRegion, optional
        Keep every closed-loop pole in this LMI region (Chilali & Gahinet 1996; ``method="lmi"`` only): the design
        is then :func:`hinf_lmi.multiobjective.hinfsyn_region`, with one common Lyapunov matrix for the H∞ bound
        and the region (conservative: γ_opt is an upper bound of the region-constrained optimum).
        ``diagnostics["poles_in_region"]`` reports the membership test and ``status`` is "ok" only when it holds.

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
    if region is not None and not isinstance(region, PoleRegion):
        raise InputError(f"region must be a hinf_lmi.PoleRegion (e.g. PoleRegion.parse('damping=0.7')), "
                         f"got {type(region).__name__}")
    if region is not None and (method != "lmi" or gamma is not None or solver_opts):
        raise InputError("a pole region is an LMI constraint: use method='lmi' without gamma or solver_opts "
                         "(the region design chooses its own γ)")
    t0 = time.perf_counter()
    gp: GeneralizedPlant = generalized_plant(G, W1, W2, W3, integrator_shift=integrator_shift)
    t_aug = time.perf_counter() - t0
    if region is not None:
        return _region_design(gp, region, backoff, t_aug)
    return _hinfsyn(gp.P, gp.nmeas, gp.ncon, method=method, backoff=backoff, solver=solver,
                    solver_opts=solver_opts, gamma=gamma, check=True, omega_max=gp.omega_max, extra_setup=t_aug)
