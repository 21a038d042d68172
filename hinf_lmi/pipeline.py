"""The continuous-time H∞ synthesis pipeline behind :func:`hinf_lmi.hinfsyn` and :func:`hinf_lmi.mixsyn`.

In small steps (after RobustAndOptimalControl.jl's ``hinfsynthesize``): check the arguments; check the standard
assumptions (:mod:`hinf_lmi.assumptions`); remove ``D22`` by the loop shift; let the chosen method of the registry
(:mod:`hinf_lmi.methods`: LMI by cvxpy + Clarabel, Riccati by SLICOT) check its scope and compute γ_opt; compute the
design γ once (:func:`design_gamma`, ``γ_b = backoff × γ_opt`` or the requested γ); let the method deliver a
controller at γ_b; undo the loop shift; verify the controller on the original plant outside the method
(:mod:`hinf_lmi.verify`); if it fails and the method names a fallback form, try that at the same γ_b (a fallback
that proves γ_opt higher — the Riccati route's upward γ search — moves γ_b with it).  A controller
certified stable whose norm is below the method's γ_opt (by more than ``GAMMA_UPPER_MIN_RTOL``) proves the optimum
lower: γ_opt becomes that norm (``diagnostics["gamma_opt_source"]``); then the lower bound is computed.  A pole region
(seed paper §4.4 problem with a closed-loop pole constraint) goes to :func:`region_design` instead.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import control as ct
import numpy as np

from .assumptions import check_assumptions
from .errors import DiscreteTimeError, HinfLmiError, InfeasibleError, InputError, SolverError
from .lower_bound import gamma_lower_bound
from .methods import get_method, method_names
from .methods.base import Problem, Solution
from .multiobjective import hinfsyn_region
from .plant import GeneralizedPlant, check_plant_arguments, split_plant
from .regions import PoleRegion
from .tolerances import (
    GAMMA_B_RAISED_RTOL,
    GAMMA_BELOW_OPT_RTOL,
    GAMMA_GAP_MAX,
    GAMMA_UPPER_MIN_RTOL,
)
from .verify import HinfDesign, Verification, norm_upper_bound, verify_controller

__all__ = ["continuous_hinfsyn", "check_arguments", "design_gamma", "region_design", "METHODS",
           "SOLVER_OPTS_KEYS", "MAX_SOLVER_TOL"]

#: The registered synthesis methods (see :mod:`hinf_lmi.methods`).
METHODS = method_names()


#: Keys of ``solver_opts`` (the LMI route's Clarabel options) and the largest accepted tolerance: γ_opt is a
#: certified upper bound whatever the tolerance, but above 1e-3 it is no longer worth calling optimal.
SOLVER_OPTS_KEYS = ("tol",)
MAX_SOLVER_TOL = 1e-3


def _real(x: Any) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)


def check_arguments(method: Any, backoff: Any, solver: Any, solver_opts: Any, gamma: Any) -> None:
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
    if not (D22 != 0).any():
        return Kt
    AK, BK, CK, DK = Kt
    E = np.linalg.inv(np.eye(ncon) + DK @ D22)
    F = np.linalg.inv(np.eye(nmeas) + D22 @ DK)
    return (AK - BK @ D22 @ E @ CK, BK @ F, E @ CK, DK @ F)


def continuous_hinfsyn(P: Any, nmeas: int, ncon: int, *, method: str = "lmi", backoff: float = 1.01,
                       solver: str = "CLARABEL", solver_opts: dict | None = None, gamma: float | None = None,
                       check: bool = True, omega_max: float | None = None, extra_setup: float = 0.0,
                       lower_bound: bool = True) -> HinfDesign:
    """:func:`hinf_lmi.hinfsyn` of a continuous-time plant, with ``extra_setup`` seconds (mixsyn's augmentation)
    counted in setup and total.  ``lower_bound=False`` skips the lower bound on γ_opt (``gamma_lower`` and
    ``gamma_gap`` are then NaN and the status is the verification's alone) for a caller that bounds γ_opt itself,
    as the discrete route does for the Cayley image it designs through this pipeline."""
    check_arguments(method, backoff, solver, solver_opts, gamma)
    if not isinstance(P, ct.StateSpace):
        raise InputError(f"P must be a control.StateSpace generalized plant, not {type(P).__name__}")
    if getattr(P, "dt", 0) not in (0, None):
        raise DiscreteTimeError(f"P is discrete-time (dt={P.dt}): "
                                "this pipeline is continuous-time: hinf_lmi.hinfsyn designs discrete-time plants by "
                                "the discrete route")
    check_plant_arguments(P, nmeas, ncon)
    t0 = time.perf_counter()
    m = get_method(method)
    diag: dict = check_assumptions(P, nmeas, ncon, regular=m.needs_regular) if check else {}
    # loop shift: design for P with D22 = 0, then K = K0 (I + D22 K0)^-1
    D22 = split_plant(P, nmeas, ncon).D22
    P0 = P
    if (D22 != 0).any():
        D0 = np.asarray(P.D, dtype=float).copy()
        D0[-nmeas:, -ncon:] = 0.0
        P0 = ct.ss(P.A, P.B, P.C, D0)
    tol = (solver_opts or {}).get("tol", None)
    om = _omega_max_of(P) if omega_max is None else float(omega_max)
    # the lower bound the design's status is judged by, offered to the method to stop its search once γ_opt is
    # proved near the optimum (not when the caller bounds γ_opt itself)
    bound = ((lambda g, bases=(): gamma_lower_bound(P0, nmeas, ncon, g, extra_bases=bases).gamma_lower)
             if lower_bound else None)
    problem = Problem(P=P0, nmeas=nmeas, ncon=ncon, blocks=split_plant(P0, nmeas, ncon), omega_max=om,
                      tol=None if tol is None else float(tol), gamma_lower=bound)
    m.accepts(problem)
    t_checks = time.perf_counter() - t0
    step = m.optimal_gamma(problem)
    gb = design_gamma(step.gamma_opt, backoff, gamma)
    sol = m.controller(problem, step, gb)
    gb = _requested_gamma(sol, gb, backoff, gamma)
    ver, t_verify = _verify(P, nmeas, ncon, sol, om, D22)
    extra: dict = {}
    tried: set = set()
    while not ver.ok and sol.fallback is not None and sol.fallback not in tried:
        # the method's documented remedy: a controller in its fallback form at the same γ_b (for the LMI method,
        # SB10FD's central controller, then the κ-bounded controller LMI, when the central gain did not
        # verify; for the Riccati method, the upward γ search); the last design tried is returned, with its
        # (non-"ok") status if none verified
        variant = sol.fallback
        tried.add(variant)
        try:
            retry = m.controller(problem, step, gb, variant=variant)
        except SolverError as exc:
            extra[m.fallback_error_key] = str(exc)
            break
        attempt = {"status": ver.status, "gamma": ver.gamma, "max_controller_pole": ver.max_controller_pole,
                   "controller_form": sol.diagnostics.get("controller_form")}
        extra.setdefault("central_attempt", attempt)
        extra.setdefault("rejected_attempts", []).append(attempt)
        sol = retry
        gb = _requested_gamma(sol, gb, backoff, gamma)
        ver, t_verify = _verify(P, nmeas, ncon, retry, om, D22)
    gamma_opt = float(step.gamma_opt if sol.gamma_opt is None else sol.gamma_opt)
    if sol.gamma_opt is not None:
        extra["gamma_opt_method"] = float(step.gamma_opt)
    upper = np.inf
    if ver.stable and ver.certified and ver.gamma < gamma_opt * (1 - GAMMA_UPPER_MIN_RTOL):
        try:
            upper = norm_upper_bound(ver.closed_loop)
        except (HinfLmiError, np.linalg.LinAlgError, ValueError):
            upper = np.inf       # the norm routine did not converge on this loop: γ_opt stays the method's
    if upper < gamma_opt * (1 - GAMMA_UPPER_MIN_RTOL):
        # the delivered controller proves the optimum lower than the method's γ_opt (a singular plant's
        # unattained infimum, where the method's certificate stops short of it)
        extra["gamma_opt_source"] = (f"verified controller (norm {ver.gamma:.10g}; the method's γ_opt was "
                                     f"{gamma_opt:.10g})")
        extra["gamma_opt_method"] = gamma_opt
        gamma_opt = upper
    t_lb = time.perf_counter()
    if lower_bound and gamma_opt == 0:
        # no norm is below 0: a verified controller of norm 0 is optimal
        gamma_lower, lower_method = 0.0, "zero optimum"
    elif lower_bound:
        lower = gamma_lower_bound(P0, nmeas, ncon, gamma_opt, frequencies=(ver.peak_frequency,),
                                  basis=step.state_basis, extra_bases=step.extra_bases)
        gamma_lower, lower_method = float(lower.gamma_lower), lower.method
    else:
        gamma_lower, lower_method = float("nan"), "not computed"
    gap = (gamma_opt - gamma_lower) / gamma_opt if gamma_opt > 0 else 0.0
    status = ver.status
    diag.update(step.diagnostics)
    diag.update(sol.diagnostics)
    diag.update(ver.diagnostics())
    diag.update(extra)
    diag["gamma_lower_method"] = lower_method
    if lower_bound and status == "ok" and not gap <= GAMMA_GAP_MAX:
        status = "gamma_gap"
        diag["verification"] = (f"γ_opt = {gamma_opt:.10g} is not proved near the optimum: the lower bound "
                                f"{gamma_lower:.10g} ({lower_method}) leaves a relative gap {gap:.3g} > "
                                f"{GAMMA_GAP_MAX:g}")
    if status == "ok" and sol.gamma_b > gb * (1 + GAMMA_B_RAISED_RTOL):
        # verified, but at a larger γ than the one asked for (backoff·γ_opt or the given gamma): not "ok"
        status = "gamma_b_raised"
        times = f"{sol.gamma_b / gb:.4g}× " if gb > 0 else "above "
        diag["verification"] = (f"the controller is verified at γ_b = {sol.gamma_b:.10g}, {times}the requested "
                                f"{gb:.10g}: no controller designed at the requested γ passed the verification")
    timings = {"setup": extra_setup + t_checks + step.timings.get("setup", 0.0) + sol.timings.get("setup", 0.0),
               "solve": step.timings.get("gamma_solve", 0.0) + sol.timings.get("controller_solve", 0.0)}
    timings.update({k: v for k, v in step.timings.items() if k != "setup"})
    timings.update({k: v for k, v in sol.timings.items() if k != "setup"})
    timings["verify"] = t_verify
    timings["lower_bound"] = time.perf_counter() - t_lb
    timings["total"] = extra_setup + time.perf_counter() - t0
    return HinfDesign(K=ver.K, gamma_opt=gamma_opt, gamma=float(ver.gamma), closed_loop=ver.closed_loop,
                      method=method, status=status, timings=timings, diagnostics=diag, gamma_b=float(sol.gamma_b),
                      stable=ver.stable, controller_order=ver.K.nstates, max_controller_pole=ver.max_controller_pole,
                      omega_max=float(om), gamma_lower=gamma_lower, gamma_gap=float(gap))


def region_design(gp: GeneralizedPlant, region: PoleRegion, backoff: float, t_aug: float) -> HinfDesign:
    """A mixed-sensitivity design with a pole region, as a :class:`HinfDesign` (the region design's own
    verification — stability, achieved norm ≤ bound, poles in the region — plus the fast-pole rule).

    The unconstrained LMI design comes first: when it is "ok" and its closed-loop poles pass the region's
    membership test, it is also optimal for the region-constrained problem (whose optimum is never below the
    unconstrained one) and is returned as is, with ``diagnostics["path"]`` saying that the region is inactive.
    Otherwise the region-constrained LMIs are solved (:func:`hinf_lmi.multiobjective.hinfsyn_region`).
    """
    t0 = time.perf_counter()
    plain = continuous_hinfsyn(gp.P, gp.nmeas, gp.ncon, method="lmi", backoff=backoff, omega_max=gp.omega_max,
                               extra_setup=t_aug)
    if plain.status == "ok" and region.contains(np.linalg.eigvals(np.asarray(plain.closed_loop.A))):
        diag = {**plain.diagnostics, "region": region.describe(), "poles_in_region": True,
                "path": f"pole region inactive (the unconstrained design's poles are inside); "
                        f"{plain.diagnostics.get('path')}"}
        return dataclasses.replace(plain, diagnostics=diag)
    check = check_assumptions(gp.P, gp.nmeas, gp.ncon)
    md = hinfsyn_region(gp.P, gp.nmeas, gp.ncon, region, backoff=backoff)
    ver = verify_controller(gp.P, gp.nmeas, gp.ncon, md.K, md.gamma_bound, gp.omega_max)
    status = md.status if md.status != "ok" else ver.status
    # a lower bound of the unconstrained optimum bounds the region-constrained one too; the gap then also measures
    # what the region costs, so it does not decide the status
    lower = gamma_lower_bound(gp.P, gp.nmeas, gp.ncon, float(md.gamma_opt), frequencies=(ver.peak_frequency,))
    diag = {**check, **md.diagnostics, **ver.diagnostics(), "region": region.describe(),
            "poles_in_region": bool(md.poles_in_region), "path": f"pole region ({md.diagnostics.get('form')})",
            "gamma_lower_method": lower.method}
    timings = {**md.timings, "setup": t_aug + md.timings.get("setup", 0.0),
               "total": t_aug + time.perf_counter() - t0}
    return HinfDesign(K=md.K, gamma_opt=float(md.gamma_opt), gamma=float(md.gamma), closed_loop=md.closed_loop,
                      method="lmi", status=status, timings=timings, diagnostics=diag, gamma_b=float(md.gamma_bound),
                      stable=bool(md.stable), controller_order=md.K.nstates,
                      max_controller_pole=ver.max_controller_pole, omega_max=float(gp.omega_max),
                      gamma_lower=float(lower.gamma_lower),
                      gamma_gap=float((md.gamma_opt - lower.gamma_lower) / md.gamma_opt))


def _requested_gamma(sol: Solution, gb: float, backoff: float, gamma: float | None) -> float:
    """The γ_b asked for once a solution may have revised γ_opt: ``backoff`` times the revised γ_opt unless the
    caller gave ``gamma`` (which stays what was asked for)."""
    if sol.gamma_opt is None or gamma is not None:
        return gb
    return backoff * float(sol.gamma_opt)


def _verify(P: Any, nmeas: int, ncon: int, sol: Solution, omega_max: float,
            D22: np.ndarray) -> tuple[Verification, float]:
    """The verification of a method's controller on the original plant, and its time (s)."""
    t = time.perf_counter()
    ver = verify_controller(P, nmeas, ncon, _unshift(sol.K, D22, nmeas, ncon), sol.gamma_b, omega_max)
    return ver, time.perf_counter() - t


