"""The independent reference integrator of the closed loop: the loop of
:func:`experiments.simulation.closed_loop.simulate` solved by :func:`scipy.integrate.solve_ivp`.

The plant is evaluated by the model's own plain-Python functions (:func:`experiments.models.ehss.eq6_derivatives`,
:func:`~experiments.models.ehss.eq6_jacobian`, :func:`~experiments.models.ehss.orifice_root`) and the reference
by :func:`experiments.simulation.signals.reference_value`: the same definitions the compiled kernels compile,
integrated by a different method.  It is the accuracy reference of the tests (Radau, rtol = 1e-10) and the
speed baseline of ``tests/benchmarks/bench_simulate.py``.
"""

from __future__ import annotations

import time
from typing import Any

import control
import numpy as np

from experiments.models.ehss import EHSSParams, eq6_derivatives, eq6_jacobian, orifice_root
from experiments.simulation.closed_loop import (
    ATOL_FACTOR,
    DEFAULT_POINTS,
    SimulationResult,
    as_reference,
    check_common,
    compute_metrics,
    flow_clamped,
    loop_prologue,
    state_scales,
    stop_grid,
)
from experiments.simulation.layout import MODE_NONLINEAR, SAT_HIGH, SAT_LOW, SAT_ON
from experiments.simulation.signals import Disturbance, Reference, reference_value
from hinf_lmi.errors import SimulationError

__all__ = ["simulate_reference"]


def simulate_reference(params: EHSSParams | control.LTI, controller: Any,
                       reference: Reference | str, t_final: float, *, linear: bool = False,
                       disturbance: Disturbance | None = None,
                       saturation: float | tuple[float, float] | None = None,
                       rtol: float = 1e-10, atol_factor: float = ATOL_FACTOR,
                       n_points: int = DEFAULT_POINTS, method: str = "Radau",
                       analytic_jacobian: bool = True, dense: bool = True) -> SimulationResult:
    """The same continuous-time loop as :func:`simulate`, solved by :func:`scipy.integrate.solve_ivp`
    with a plain-Python right-hand side (and, for implicit methods, a plain-Python analytic
    Jacobian), segment by segment on the same grid.

    It is the accuracy reference (Radau, rtol = 1e-10) and the speed baseline of the benchmark.
    Digital controllers are not supported here.  The controller gets the same well-conditioned
    realization as in :func:`simulate`.  ``dense=True`` integrates each smooth piece (between
    discontinuities) in one call and reads the outputs from solve_ivp's dense output
    (``t_eval``), the natural way to use it; ``dense=False`` stops at every output time.

    Returns
    -------
    SimulationResult
        ``method`` is ``"solve_ivp-<method>"``; step counters hold solve_ivp's nfev/njev/nlu.
    """
    from scipy.integrate import solve_ivp

    ref = as_reference(reference)
    dist = disturbance if disturbance is not None else Disturbance()
    check_common(t_final, rtol, n_points, None)
    t_final, rtol = float(t_final), float(rtol)
    k, t_map, lin, setup, satp, npl, nk, ak, bk, ck, dk = loop_prologue(params, controller, linear, saturation)
    scales = state_scales(setup, k, ref.peak, dist.load_force)
    atol = atol_factor * float(rtol) * scales
    breaks = np.unique(np.concatenate([ref.breakpoints(t_final), dist.breakpoints(t_final)]))
    stops, _flags, t_rec = stop_grid(float(t_final), int(n_points), breaks, None)
    p = setup.params
    nonlinear = setup.mode == MODE_NONLINEAR
    i3, i4 = npl - 2, npl - 1     # P_L and x_v in the nonlinear model's state vector
    if nonlinear:
        coef = p.coefficients     # Eq. 6 coefficients, read by the model's functions
        A, ps, rigid = p.A, p.Ps, p.rigid
    ap, bu, bl, cp = setup.Ap, setup.Bu, setup.Bl, setup.Cp
    on_output = setup.load_on_output
    lo, hi, sat_on = satp[SAT_LOW], satp[SAT_HIGH], satp[SAT_ON] > 0.5

    def signals(t, z, tmid):
        if nonlinear:
            f_true = A * z[i3]
        else:
            f_true = float(cp @ z[:npl])
        fload = dist.load_force if (dist.load_force != 0.0 and tmid >= dist.load_time) else 0.0
        f_meas = f_true + (fload if on_output else 0.0)
        r = reference_value(ref.code, ref.amplitude, ref.period, ref.offset, ref.delay, ref.lead, t, tmid)
        e = r - f_meas
        uc = dk * e + (float(ck @ z[npl:]) if nk else 0.0)
        sat_hit = sat_on and (uc < lo or uc > hi)
        us = min(max(uc, lo), hi) if sat_on else uc
        st_on = dist.state_gain != 0.0 and tmid >= dist.state_time
        d = dist.state_gain * f_true if st_on else 0.0
        return r, f_true, f_meas, e, us, d, sat_hit, st_on, (0.0 if on_output else fload)

    def make_fun(tmid):
        def fun(t, z):
            _, _, _, e, us, d, _, _, pfl = signals(t, z, tmid)
            up = us + d
            dz = np.empty(npl + nk)
            if nonlinear:
                x3, x4 = z[i3], z[i4]
                s = 1.0 if x4 > 0 else (-1.0 if x4 < 0 else 0.0)
                root = orifice_root(ps - s * x3, ps)[0]
                if rigid:       # the clamped piston states are left out of the ODE
                    _, _, dz[0], dz[i4] = eq6_derivatives(coef, 0, 0.0, 0.0, x3, x4, up, pfl, root)
                else:
                    dz[0], dz[1], dz[2], dz[i4] = eq6_derivatives(coef, 0, z[0], z[1], x3, x4, up, pfl, root)
            else:
                dz[:npl] = ap @ z[:npl] + bu * up + bl * pfl
            if nk:
                dz[npl:] = ak @ z[npl:] + bk * e
            return dz

        def jac(t, z):
            _, _, _, _, _, _, sat_hit, st_on, _ = signals(t, z, tmid)
            n = npl + nk
            J = np.zeros((n, n))
            if nonlinear:
                c = np.zeros(npl)
                c[i3] = A
                ju = np.zeros(npl)
                x3, x4 = z[i3], z[i4]
                s = 1.0 if x4 > 0 else (-1.0 if x4 < 0 else 0.0)
                root, droot = orifice_root(ps - s * x3, ps)
                j12, j21, j22, j23, j32, J[i3, i3], J[i3, i4], J[i4, i4], ju[i4] = eq6_jacobian(coef, 0, x4, root,
                                                                                                  droot)
                if not rigid:
                    J[0, 1], J[1, 0], J[1, 1], J[1, 2], J[2, 1] = j12, j21, j22, j23, j32
            else:
                c, ju = cp, bu
                J[:npl, :npl] = ap
            dup = np.zeros(npl)
            if st_on:
                dup += dist.state_gain * c
            if not sat_hit:
                dup += -dk * c
            J[:npl, :npl] += np.outer(ju, dup)
            if nk:
                if not sat_hit:
                    J[:npl, npl:] = np.outer(ju, ck)
                J[npl:, :npl] = -np.outer(bk, c)
                J[npl:, npl:] = ak
            return J

        return fun, jac

    z = np.zeros(npl + nk)
    n_out = t_rec.size
    out_z = np.zeros((n_out, npl + nk))
    out_sig = np.zeros((n_out, 4))
    nfev = njev = nlu = 0
    implicit = method in ("Radau", "BDF", "LSODA")
    t0 = time.perf_counter()

    def run(ta, tb, z, t_eval):
        tmid = 0.5 * (ta + tb)
        fun, jac = make_fun(tmid)
        kwargs = {"jac": jac} if (implicit and analytic_jacobian) else {}
        sol = solve_ivp(fun, (ta, tb), z, method=method, rtol=rtol, atol=atol, t_eval=t_eval,
                        **kwargs)
        if sol.status != 0 or not np.all(np.isfinite(sol.y)):
            raise SimulationError(
                f"solve_ivp ({method}) failed at t = {sol.t[-1]:.9g} s: {sol.message}; state "
                f"{sol.y[:, -1].tolist()}")
        return sol

    if dense:
        # one solve_ivp call per smooth piece, outputs from its dense output (t_eval)
        edges = np.concatenate([[0.0], breaks, [float(t_final)]])
        for i in range(edges.size - 1):
            ta, tb = edges[i], edges[i + 1]
            last_piece = i == edges.size - 2
            sel = (t_rec >= ta) & ((t_rec < tb) | last_piece)
            t_eval = t_rec[sel]
            if t_eval.size == 0 or t_eval[-1] < tb:
                t_eval = np.append(t_eval, tb)
            sol = run(ta, tb, z, t_eval)
            out_z[sel] = sol.y[:, :int(sel.sum())].T
            nfev, njev, nlu = nfev + sol.nfev, njev + sol.njev, nlu + sol.nlu
            z = sol.y[:, -1].copy()
    else:
        grid = np.union1d(stops, t_rec)
        pos = {float(tv): j for j, tv in enumerate(t_rec)}
        for i in range(grid.size - 1):
            ta, tb = grid[i], grid[i + 1]
            if float(ta) in pos:
                out_z[pos[float(ta)]] = z
            sol = run(ta, tb, z, None)
            nfev, njev, nlu = nfev + sol.nfev, njev + sol.njev, nlu + sol.nlu
            z = sol.y[:, -1].copy()
        out_z[pos[float(grid[-1])]] = z
    wall = time.perf_counter() - t0      # integration only, as sim_time_s of simulate()
    # signals at the outputs, with the right-continuous piece (as the kernel records them)
    piece_edges = np.concatenate([[0.0], breaks, [float(t_final)]])
    for j in range(n_out):
        tj = t_rec[j]
        kpiece = min(int(np.searchsorted(piece_edges, tj, side="right")) - 1, piece_edges.size - 2)
        tmid = 0.5 * (piece_edges[kpiece] + piece_edges[kpiece + 1])
        r, _, f_meas, _, us, d, _, _, _ = signals(tj, out_z[j], tmid)
        out_sig[j] = (r, f_meas, us, d)
    metrics = compute_metrics(t_rec, out_sig[:, 0], out_sig[:, 1], out_sig[:, 2], ref)
    names = setup.state_names
    flow_sat = flow_clamped(setup, out_z)
    return SimulationResult(
        t=t_rec, r=out_sig[:, 0].copy(), F=out_sig[:, 1].copy(), u=out_sig[:, 2].copy(),
        d=out_sig[:, 3].copy(), x=out_z[:, :npl].copy(), xk=out_z[:, npl:] @ t_map.T,
        state_names=tuple(names), flow_saturated=flow_sat, metrics=metrics, linear=lin,
        sample_time=None, n_steps=0, n_rejected=0, n_rhs=int(nfev), n_jac=int(njev),
        n_lu=int(nlu), n_flow_saturated_steps=int(flow_sat.sum()), n_input_saturated_steps=0,
        first_flow_saturation=float(t_rec[flow_sat][0]) if flow_sat.any() else None,
        min_step=float("nan"), max_step=float("nan"), sim_time_s=wall,
        method=f"solve_ivp-{method}", settings={"rtol": float(rtol), "reference": ref,
                                               "disturbance": dist},
    )
