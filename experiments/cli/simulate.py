"""Sub-command ``hinf-lmi simulate``: the force loop u = K (r - F) (paper Eq. 13) on the EHSS model.

``--model paper`` is :meth:`experiments.models.ehss.EHSSParams.paper_calibrated`, ``--model physical``
:meth:`~experiments.models.ehss.EHSSParams.alleyne_hedrick`.  ``--controller hinf`` designs with
:func:`hinf_lmi.mixsyn` and the paper's weights (:func:`experiments.models.paper.paper_weights`, Sec. 4.4) on
the model's zero-force linearization (Eq. 11 itself for ``paper``); ``--controller pid`` uses
:func:`experiments.models.pid.tune_pid` on the same linearization.  ``--discrete METHOD`` (with ``--sample-time``)
hands ``simulate`` a discrete-time controller, which it runs as given at its own rate: the controller discretised
by :func:`hinf_lmi.discretize_controller` (``tustin``, ``prewarp`` at the loop's gain crossover, ``zoh``), or
(``direct``, H∞ only) designed in discrete time by :func:`hinf_lmi.mixsyn_discrete` on the ZOH-sampled plant with
the Tustin-sampled weights (:func:`experiments.studies.sampling.sampled_problem`).  Without it a sampled run
discretises the continuous controller inside ``simulate`` (``--discretization``).  Heavy modules are imported
inside the handlers so that ``hinf-lmi --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Any

from experiments.cli.args import (
    design_plant,
    model_params,
    out_file_arg,
    positive_arg,
    positive_int_arg,
    statespace_json,
)
from experiments.jsonsafe import json_number, jsonable

__all__ = ["DISCRETE_METHODS", "design_controller", "discrete_controller", "register", "run_simulation",
           "write_csv"]

#: ``--discrete`` choices: hinf_lmi.discretize_controller's methods, and the direct discrete H∞ design.
DISCRETE_METHODS = ("tustin", "prewarp", "zoh", "direct")

#: Default reference amplitude [N] per model: the paper's figures are normalised (unit step);
#: on the physical actuator 1 kN (29 % of its stall force) exercises the nonlinearity.
DEFAULT_AMPLITUDE = {"paper": 1.0, "physical": 1000.0}
#: Default fraction kappa of the Sec. 5.3 disturbance selected by ``--disturbance paper``.
PAPER_DISTURBANCE_FRACTION = 0.2
#: Default limit of ``--points`` (output samples per simulation; ``--max-points`` raises it): every sample holds
#: the states, r, F, u and d (about 150 bytes), and 1e8 samples took 17.6 GB and a minute before any output.
MAX_POINTS = 1_000_000
#: Longest ``--duration`` [s]: the loop's time constants are milliseconds and the integrator stops after
#: ``experiments.simulation.closed_loop.MAX_STEPS`` steps, so a longer horizon cannot finish.
MAX_DURATION = 1e4
#: Most reference switching instants or controller samples over the horizon (``--duration`` over
#: ``--period`` or ``--sample-time``): each one is an integration stop held in memory.
MAX_STOPS = 2_000_000


def _parse_disturbance(specs: list[str] | None, plant_for_dc: Any, duration: float):
    """``load=F[@T]``, ``state=KAPPA[@T]``, ``paper[@T]`` (kappa 0.2, default T = duration/2)."""
    from experiments.simulation.closed_loop import Disturbance, section53_disturbance
    from hinf_lmi.errors import InputError

    if not specs:
        return None
    load, load_t, kappa, kappa_t = 0.0, 0.0, 0.0, 0.0
    for spec in specs:
        body, _, at = spec.partition("@")
        try:
            t_at = float(at) if at else None
            if body == "paper":
                kappa, kappa_t = PAPER_DISTURBANCE_FRACTION, (duration / 2 if t_at is None else t_at)
            elif body.startswith("load="):
                load, load_t = float(body[5:]), (0.0 if t_at is None else t_at)
            elif body.startswith("state="):
                kappa, kappa_t = float(body[6:]), (0.0 if t_at is None else t_at)
            else:
                raise ValueError
        except ValueError:
            raise InputError(f"--disturbance {spec!r}: use load=F[@T] (step load force [N] at T s), "
                             "state=KAPPA[@T] (Sec. 5.3 state-dependent input disturbance) or "
                             "paper[@T]") from None
        if t_at is not None and not (math.isfinite(t_at) and 0.0 <= t_at < duration):
            raise InputError(f"--disturbance {spec!r}: the switch-on time {t_at:g} s must lie in [0, --duration = "
                             f"{duration:g} s)")
    if kappa != 0.0:
        d = section53_disturbance(plant_for_dc, fraction=kappa, start_time=kappa_t)
        return Disturbance(load_force=load, load_time=load_t, state_gain=d.state_gain,
                           state_time=d.state_time)
    return Disturbance(load_force=load, load_time=load_t)


def design_controller(kind: str, G: Any) -> tuple[Any, dict[str, Any]]:
    """The H-infinity (paper weights) or PID controller for plant ``G`` and a JSON-able summary."""

    from hinf_lmi.errors import VerificationError

    if kind == "pid":
        from experiments.models.pid import tune_pid

        res = tune_pid(G)
        info = {"type": "pid", "Kp": res.Kp, "Ki": res.Ki, "Kd": res.Kd, "Tf": res.Tf,
                "crossover": json_number(res.crossover), "phase_margin": json_number(res.phase_margin),
                "gain_margin_db": json_number(res.gain_margin_db), "limited_by": res.limited_by,
                "rule": res.rule}
        return res.controller, info
    from experiments.models.paper import paper_weights
    from hinf_lmi import mixsyn

    W = paper_weights()
    d = mixsyn(G, W["W1"], W["W2"], W["W3"])
    if d.status != "ok":
        raise VerificationError(f"the H-infinity design with the paper's weights is not verified "
                                f"(status {d.status!r}); use --controller pid or another model")
    return d.K, {"type": "hinf", "weights": "paper", "gamma": float(d.gamma),
                 "gamma_opt": float(d.gamma_opt), "status": d.status}


def discrete_controller(method: str, kind: str, G: Any, K: Any, sample_time: float) -> tuple[Any, dict[str, Any]]:
    """The discrete controller of ``--discrete method`` at ``1/sample_time`` and a JSON-able summary.

    Raises
    ------
    InputError
        ``direct`` with a PID controller, or a rate the discretisation refuses (below twice the crossover).
    VerificationError
        The direct discrete design is not verified.
    """
    from hinf_lmi import discretize_controller, margins
    from hinf_lmi.errors import InputError, VerificationError

    rate = 1.0 / float(sample_time)
    if method == "direct":
        if kind != "hinf":
            raise InputError("--discrete direct designs an H-infinity controller in discrete time: use it with "
                             "--controller hinf")
        from experiments.models.paper import paper_weights
        from experiments.studies.sampling import sampled_problem
        from hinf_lmi import mixsyn_discrete

        Gd, Wd, _ = sampled_problem(G, paper_weights(), rate)
        d = mixsyn_discrete(Gd, Wd.get("W1"), Wd.get("W2"), Wd.get("W3"))
        if d.status not in ("ok", "gamma_gap"):     # gamma_gap: verified controller, γ_opt not proved optimal
            raise VerificationError(f"the direct discrete H-infinity design at {rate:g} Hz is not verified "
                                    f"(status {d.status!r}); use --discrete tustin or another --sample-time")
        return d.K, {"discrete": "direct", "dt": float(d.K.dt), "gamma_discrete": float(d.gamma),
                     "gamma_opt_discrete": float(d.gamma_opt), "status_discrete": d.status}
    wc = float(margins(G, K).wc_gain)
    has_wc = math.isfinite(wc) and wc > 0
    if method == "prewarp" and not has_wc:
        raise InputError("--discrete prewarp: the loop has no gain crossover to prewarp at; use --discrete tustin "
                         "or direct")
    # the rate is checked against the loop's crossover, else against the controller's fastest pole or zero
    Kd = discretize_controller(K, rate, method, prewarp_frequency=wc if method == "prewarp" else None,
                               bandwidth=wc if has_wc else None)
    return Kd, {"discrete": method, "dt": float(Kd.dt), "crossover_rad_s": wc if has_wc else None}


def check_limits(args: argparse.Namespace) -> None:
    """Refuse a simulation that cannot finish or means nothing, before any design (one line each)."""
    from hinf_lmi.errors import InputError

    if args.points > args.max_points:
        raise InputError(f"--points {args.points} exceeds the limit of {args.max_points} output samples per "
                         "simulation; raise it with --max-points N (about 150 bytes of memory a sample)")
    if args.duration > MAX_DURATION:
        raise InputError(f"--duration {args.duration:g} s exceeds the limit of {MAX_DURATION:g} s of simulated "
                         "time (the integrator takes at most 2e6 steps); simulate a shorter horizon")
    if args.delay < 0 or args.delay >= args.duration:
        raise InputError(f"--delay {args.delay:g} s must lie in [0, --duration = {args.duration:g} s): a reference "
                         "that starts after the horizon leaves nothing to track")
    stops = [args.duration / args.sample_time] if args.sample_time else []
    if args.reference in ("sawtooth", "square"):
        stops.append(2 * args.duration / args.period)
    if args.discrete is not None and args.sample_time is None:
        raise InputError(f"--discrete {args.discrete} needs --sample-time: the period of the discrete controller")
    if args.discrete is not None and args.discretization is not None:
        raise InputError("--discretization applies to a continuous controller that simulate discretises; with "
                         f"--discrete {args.discrete} the controller is already discrete: drop one of them")
    if stops and max(stops) > MAX_STOPS:
        raise InputError(f"--duration {args.duration:g} s holds more than {MAX_STOPS} reference switches or "
                         "controller samples; lengthen --period/--sample-time or shorten --duration")


def run_simulation(args: argparse.Namespace) -> tuple[Any, dict[str, Any], float, float]:
    """Design and simulate as the ``simulate`` sub-command does; returns
    ``(result, controller info, wall time of simulate(), one-time kernel load time)``."""
    from experiments.simulation import closed_loop as sim

    check_limits(args)
    amp = DEFAULT_AMPLITUDE[args.model] if args.amplitude is None else args.amplitude
    ref = sim.Reference(args.reference, amplitude=amp, period=args.period, offset=args.offset,
                        delay=args.delay, lead=args.lead)
    params = model_params(args.model)
    G = design_plant(args.model, params)
    K, info = design_controller(args.controller, G)
    if args.discrete is not None:
        K, dinfo = discrete_controller(args.discrete, args.controller, G, K, args.sample_time)
        info = {**info, **dinfo}
    dist = _parse_disturbance(args.disturbance, G, args.duration)
    plant = params
    t0 = time.perf_counter()
    sim.warm_up()
    jit = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = sim.simulate(plant, K, ref, args.duration, linear=args.linear, disturbance=dist,
                       sample_time=args.sample_time, saturation=args.saturation, rtol=args.rtol,
                       n_points=args.points, discretization=args.discretization)
    wall = time.perf_counter() - t0
    info = dict(info)
    Kss = sim.controller_statespace(K, allow_discrete=True)
    info.update(statespace_json(Kss))
    return res, info, wall, jit


def write_csv(result: Any, path: str) -> None:
    """Write columns t, r, F, u of a :class:`experiments.simulation.closed_loop.SimulationResult`."""
    import numpy as np

    data = np.column_stack([result.t, result.r, result.F, result.u])
    np.savetxt(path, data, delimiter=",", header="t,r,F,u", comments="", fmt="%.17g")


def _cmd_simulate(args: argparse.Namespace) -> int:
    from hinf_lmi.errors import SimulationError

    res, info, wall, jit = run_simulation(args)
    m = res.metrics
    for name, value in m.as_dict().items():
        # NaN (null) marks a metric undefined for the reference kind, and an infinite settling time a
        # response that does not settle; any other non-finite metric is a broken simulation
        if isinstance(value, str) and name != "settling_time":
            raise SimulationError(f"metric {name} is {value}: the simulation did not produce finite signals; "
                                  "shorten --duration or change the reference")
    if args.out:
        write_csv(res, args.out)
    summary = {
        "model": args.model, "linear": bool(res.linear), "duration": float(args.duration),
        "reference": {"kind": args.reference, "amplitude": float(res.settings["reference"].amplitude),
                      "period": args.period, "offset": args.offset, "delay": args.delay, "lead": args.lead},
        "disturbance": {k: float(getattr(res.settings["disturbance"], k)) for k in
                        ("load_force", "load_time", "state_gain", "state_time")},
        "sample_time": res.sample_time, "saturation": res.settings["saturation"],
        "metrics": m.as_dict(),
        "metric_notes": ({"settling_time": "inf: the response does not settle within the horizon"}
                         if math.isinf(m.settling_time) else {}),
        "sim_time_s": wall, "integration_time_s": res.sim_time_s, "jit_load_s": jit,
        "n_steps": res.n_steps, "n_rejected": res.n_rejected,
        "flow_saturation": {"steps": res.n_flow_saturated_steps,
                            "first_time": res.first_flow_saturation},
        "input_saturated_steps": res.n_input_saturated_steps,
        "controller": info,
        "out": args.out,
    }
    if args.json:
        print(json.dumps(jsonable(summary), indent=2))
        return 0
    print(f"{args.model} model ({'linearized' if res.linear else 'nonlinear'}), "
          f"{info['type']} controller"
          + (f" (discrete: {info['discrete']}, dt {info['dt']:g} s)" if "discrete" in info else "")
          + f", {args.reference} reference, {args.duration:g} s")
    print(f"  IAE {m.iae:.6g}  ITAE {m.itae:.6g}  RMS error {m.rms_error:.6g}  overshoot "
          f"{m.overshoot:.4g} %  settling {m.settling_time:.4g} s  steady-state error "
          f"{m.steady_state_error:.6g}  peak |u| {m.peak_u:.6g}")
    print(f"  simulated in {wall * 1e3:.2f} ms ({res.n_steps} steps; kernel load {jit * 1e3:.0f} ms); "
          f"flow saturation in {res.n_flow_saturated_steps} steps"
          + (f"; CSV written to {args.out}" if args.out else ""))
    return 0


def register(subparsers: Any) -> None:
    """Add the ``simulate`` sub-command."""
    s = subparsers.add_parser(
        "simulate", help="simulate the force loop (H-infinity or PID) on the EHSS model",
        description="Closed-loop force tracking u = K (r - F) on the nonlinear EHSS model (or its "
        "linearization with --linear), with the paper's H-infinity design or a tuned PID.")
    s.add_argument("--model", choices=("paper", "physical"), default="paper",
                   help="paper: paper-calibrated parameters (Eq. 11); physical: Alleyne & Hedrick's servo "
                   "(choices: %(choices)s; default: %(default)s)")
    s.add_argument("--controller", choices=("hinf", "pid"), default="hinf",
                   help="hinf: hinf_lmi.mixsyn with the paper's weights; pid: experiments.models.pid.tune_pid "
                   "(default: %(default)s)")
    s.add_argument("--reference", choices=("step", "sawtooth", "sine", "square", "filtered_step"), default="step",
                   help="reference signal r(t); filtered_step: the step through the prefilter "
                   "(lead*period*s + 1)/(period*s + 1) (choices: %(choices)s; default: %(default)s)")
    s.add_argument("--amplitude", type=float, default=None,
                   help="reference amplitude [N] (default 1 for paper, 1000 for physical)")
    s.add_argument("--period", type=positive_arg("--period"), default=1.0,
                   help="period [s]; for filtered_step the prefilter's time constant (default 1)")
    s.add_argument("--lead", type=float, default=0.0,
                   help="filtered_step only: the prefilter's zero as a fraction of its time constant, in [0, 1) "
                   "(default 0: the lag 1/(period*s + 1))")
    s.add_argument("--offset", type=float, default=0.0, help="reference offset [N]")
    s.add_argument("--delay", type=float, default=0.0,
                   help="reference start time [s], in [0, --duration) (default: %(default)s)")
    s.add_argument("--duration", type=positive_arg("--duration"), default=10.0,
                   help=f"horizon [s] (default 10; at most {MAX_DURATION:g})")
    s.add_argument("--linear", action="store_true", help="simulate the zero-force linearization")
    s.add_argument("--disturbance", action="append", metavar="SPEC",
                   help="load=F[@T]: step load force F [N] at T; state=KAPPA[@T]: Sec. 5.3 "
                   "disturbance d = KAPPA*F/G(0) at the valve input from T on; paper[@T]: "
                   f"state={PAPER_DISTURBANCE_FRACTION} from T (default duration/2). Repeatable.")
    s.add_argument("--sample-time", type=positive_arg("--sample-time"), default=None,
                   help="run the controller digitally with this period [s]")
    s.add_argument("--discretization", choices=("tustin", "zoh"), default=None,
                   help="how simulate discretises the continuous controller with --sample-time (default: tustin)")
    s.add_argument("--discrete", choices=DISCRETE_METHODS, default=None,
                   help="with --sample-time: run a discrete-time controller at that rate, the controller "
                   "discretised (tustin, prewarp at the crossover, zoh) or designed in discrete time (direct, "
                   "H-infinity only); choices: %(choices)s")
    s.add_argument("--saturation", type=positive_arg("--saturation"), default=None,
                   help="valve command limit |u| <= U")
    s.add_argument("--rtol", type=float, default=None,
                   help="integrator relative tolerance, in [1e-14, 0.1) (default: 1e-8, "
                   "experiments.simulation.closed_loop.DEFAULT_RTOL)")
    s.add_argument("--points", type=positive_int_arg("--points"), default=2001,
                   help="output samples (default: %(default)s; at most --max-points)")
    s.add_argument("--max-points", type=positive_int_arg("--max-points"), default=MAX_POINTS,
                   help="limit of --points (default: %(default)s)")
    s.add_argument("--out", metavar="FILE.csv", type=out_file_arg, default=None, help="write t, r, F, u as CSV")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.set_defaults(func=_run_simulate_cmd)




def _run_simulate_cmd(args: argparse.Namespace) -> int:
    from experiments.simulation.closed_loop import DEFAULT_RTOL

    if args.rtol is None:
        args.rtol = DEFAULT_RTOL
    return _cmd_simulate(args)
