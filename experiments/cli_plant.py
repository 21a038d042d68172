"""Sub-commands ``hinf-lmi linearize`` and ``hinf-lmi simulate`` (issue 3, item 7).

``--model paper`` is :meth:`experiments.ehss.EHSSParams.paper_calibrated` (its linearization at zero
force is the paper's Eq. 11); ``--model physical`` is :meth:`~experiments.ehss.EHSSParams.alleyne_hedrick`.
``simulate --controller hinf`` designs with :func:`hinf_lmi.mixsyn` and the paper's weights
(W1 = (0.09 s + 1)/(s + 0.2), W2 = 0.1, W3 = 2.522/(s + 0.23)) on the model's zero-force
linearization (Eq. 11 itself for ``paper``); ``--controller pid`` uses
:func:`experiments.pid.tune_pid` on the same linearization.  Heavy modules are imported inside the
handlers so that ``hinf-lmi --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Any

from .cli import out_file_arg, statespace_json

#: Default reference amplitude [N] per model: the paper's figures are normalised (unit step);
#: on the physical actuator 1 kN (29 % of its stall force) exercises the nonlinearity.
DEFAULT_AMPLITUDE = {"paper": 1.0, "physical": 1000.0}
#: The paper's Sec. 4.4 weights as (num, den).
PAPER_WEIGHTS = {"W1": ([0.09, 1.0], [1.0, 0.2]), "W2": ([0.1], [1.0]), "W3": ([2.522], [1.0, 0.23])}
#: Default fraction kappa of the Sec. 5.3 disturbance selected by ``--disturbance paper``.
PAPER_DISTURBANCE_FRACTION = 0.2


def _num(x: float) -> float | str | None:
    x = float(x)
    if math.isnan(x):
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def _pairs(values: Any) -> list[list[float]]:
    import numpy as np

    return [[float(np.real(v)), float(np.imag(v))] for v in np.atleast_1d(values)]


def _params(model: str):
    from experiments.ehss import EHSSParams

    return EHSSParams.paper_calibrated() if model == "paper" else EHSSParams.alleyne_hedrick()


def _design_plant(model: str, params: Any):
    """The LTI plant the controllers are designed on."""
    from experiments.ehss import linearize, paper_plant

    return paper_plant() if model == "paper" else linearize(params)


# ------------------------------------------------------------------------------ linearize


def linearize_report(model: str, force: float = 0.0, order: int = 2) -> dict[str, Any]:
    """Compute everything ``hinf-lmi linearize`` prints (no I/O)."""
    import control
    import numpy as np

    from experiments.ehss import (PAPER_DEN, PAPER_NUM, linearize, operating_point, paper_plant,
                                  reduce_model, scaled_realization)

    p = _params(model)
    op = operating_point(p, force)
    G = linearize(p, op.x, op.u)
    poles = np.linalg.eigvals(np.asarray(G.A, dtype=float))
    zeros = np.asarray(control.zeros(scaled_realization(G)))
    dc = float(np.real(control.dcgain(G)))
    out: dict[str, Any] = {
        "model": model,
        "params": p.name,
        "load": p.load,
        "force": float(force),
        "operating_point": {"x": [float(v) for v in op.x], "u": float(op.u),
                            "state_names": ["x_p", "v_p", "P_L", "x_v"], "Kq": float(op.Kq),
                            "Kc": float(op.Kc), "valve_branch": int(op.valve_branch)},
        "state_names": list(G.state_labels),
        **statespace_json(G),
        "poles": _pairs(np.sort_complex(poles)), "zeros": _pairs(np.sort_complex(zeros)),
        "dc_gain": dc,
    }
    try:
        red = reduce_model(G, order)
        tf = control.ss2tf(scaled_realization(red.reduced))
        out["reduced"] = {
            "order": red.order, "method": red.method,
            "num": [float(v) for v in np.atleast_1d(tf.num[0][0])],
            "den": [float(v) for v in np.atleast_1d(tf.den[0][0])],
            "poles": _pairs(np.sort_complex(np.linalg.eigvals(np.asarray(red.reduced.A, float))
                                            if red.reduced.nstates else [])),
            "dc_gain": float(np.real(control.dcgain(red.reduced))),
            "hankel_singular_values": [float(v) for v in red.hankel_singular_values],
            "error_bound": red.error_bound, "hinf_error": red.hinf_error,
            "relative_hinf_error": red.relative_hinf_error,
        }
    except Exception as exc:  # reduction is informative only (e.g. an unstable linearization)
        out["reduced"] = {"error": f"{type(exc).__name__}: {exc}"}
    pp = paper_plant()
    out["paper_eq11"] = {"num": list(PAPER_NUM), "den": list(PAPER_DEN),
                         "poles": _pairs(np.sort_complex(np.roots(PAPER_DEN))),
                         "dc_gain": float(np.real(control.dcgain(pp)))}
    return out


def _fmt_matrix(name: str, m: list[list[float]]) -> str:
    rows = ["  [" + ", ".join(f"{v: .6e}" for v in row) + "]" for row in m]
    return f"{name} =\n" + "\n".join(rows)


def _cmd_linearize(args: argparse.Namespace) -> int:
    rep = linearize_report(args.model, args.force, args.order)
    if args.json:
        print(json.dumps(rep, indent=2))
        return 0
    op = rep["operating_point"]
    lines = [
        f"model {rep['model']} ({rep['params']}, {rep['load']} load) at force {rep['force']:g} N",
        "operating point: " + ", ".join(f"{n}={v:.6g}" for n, v in zip(op["state_names"], op["x"]))
        + f", u={op['u']:.6g}  (Kq={op['Kq']:.6g} m^2/s, Kc={op['Kc']:.6g} m^3/(s Pa))",
        f"states: {', '.join(rep['state_names'])}",
        _fmt_matrix("A", rep["A"]), _fmt_matrix("B", rep["B"]), _fmt_matrix("C", rep["C"]),
        _fmt_matrix("D", rep["D"]),
        "poles: " + ", ".join(f"{re:.6g}{im:+.6g}j" for re, im in rep["poles"]),
        "zeros: " + (", ".join(f"{re:.6g}{im:+.6g}j" for re, im in rep["zeros"]) or "none"),
        f"DC gain F/u: {rep['dc_gain']:.9g}",
    ]
    red = rep["reduced"]
    if "error" in red:
        lines.append(f"reduction: not available ({red['error']})")
    else:
        lines.append(f"order-{red['order']} balanced {red['method']}: num {red['num']}, den "
                     f"{red['den']}, DC gain {red['dc_gain']:.6g}; error bound "
                     f"{red['error_bound']:.3g}, actual H-inf error {red['hinf_error']:.3g} "
                     f"({100 * red['relative_hinf_error']:.2g} % of |G|inf)")
    pe = rep["paper_eq11"]
    lines.append(f"paper Eq. 11: num {pe['num']}, den {pe['den']}, poles "
                 + ", ".join(f"{re:.6g}" for re, _ in pe["poles"]) + f", DC gain {pe['dc_gain']:.9g}")
    print("\n".join(lines))
    return 0


# ------------------------------------------------------------------------------ simulate


def _parse_disturbance(specs: list[str] | None, plant_for_dc: Any, duration: float):
    """``load=F[@T]``, ``state=KAPPA[@T]``, ``paper[@T]`` (kappa 0.2, default T = duration/2)."""
    from hinf_lmi.errors import InputError

    from experiments.simulate import Disturbance, section53_disturbance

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
    import control

    from hinf_lmi.errors import VerificationError

    if kind == "pid":
        from experiments.pid import tune_pid

        res = tune_pid(G)
        info = {"type": "pid", "Kp": res.Kp, "Ki": res.Ki, "Kd": res.Kd, "Tf": res.Tf,
                "crossover": _num(res.crossover), "phase_margin": _num(res.phase_margin),
                "gain_margin_db": _num(res.gain_margin_db), "limited_by": res.limited_by,
                "rule": res.rule}
        return res.controller, info
    from hinf_lmi import mixsyn

    W = {k: control.tf(*v) for k, v in PAPER_WEIGHTS.items()}
    d = mixsyn(G, W["W1"], W["W2"], W["W3"])
    if d.status != "ok":
        raise VerificationError(f"the H-infinity design with the paper's weights is not verified "
                                f"(status {d.status!r}); use --controller pid or another model")
    return d.K, {"type": "hinf", "weights": "paper", "gamma": float(d.gamma),
                 "gamma_opt": float(d.gamma_opt), "status": d.status}


def run_simulation(args: argparse.Namespace) -> tuple[Any, dict[str, Any], float, float]:
    """Design and simulate as the ``simulate`` sub-command does; returns
    ``(result, controller info, wall time of simulate(), one-time kernel load time)``."""
    from experiments import simulate as sim

    params = _params(args.model)
    G = _design_plant(args.model, params)
    K, info = design_controller(args.controller, G)
    amp = DEFAULT_AMPLITUDE[args.model] if args.amplitude is None else args.amplitude
    ref = sim.Reference(args.reference, amplitude=amp, period=args.period, offset=args.offset,
                        delay=args.delay)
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
    Kss = sim.controller_statespace(K)
    info.update(statespace_json(Kss))
    return res, info, wall, jit


def write_csv(result: Any, path: str) -> None:
    """Write columns t, r, F, u of a :class:`experiments.simulate.SimulationResult`."""
    import numpy as np

    data = np.column_stack([result.t, result.r, result.F, result.u])
    np.savetxt(path, data, delimiter=",", header="t,r,F,u", comments="", fmt="%.17g")


def _cmd_simulate(args: argparse.Namespace) -> int:
    res, info, wall, jit = run_simulation(args)
    if args.out:
        write_csv(res, args.out)
    summary = {
        "model": args.model, "linear": bool(res.linear), "duration": float(args.duration),
        "reference": {"kind": args.reference, "amplitude": float(res.settings["reference"].amplitude),
                      "period": args.period, "offset": args.offset, "delay": args.delay},
        "disturbance": {k: float(getattr(res.settings["disturbance"], k)) for k in
                        ("load_force", "load_time", "state_gain", "state_time")},
        "sample_time": res.sample_time, "saturation": res.settings["saturation"],
        "metrics": res.metrics.as_dict(),
        "sim_time_s": wall, "integration_time_s": res.sim_time_s, "jit_load_s": jit,
        "n_steps": res.n_steps, "n_rejected": res.n_rejected,
        "flow_saturation": {"steps": res.n_flow_saturated_steps,
                            "first_time": res.first_flow_saturation},
        "input_saturated_steps": res.n_input_saturated_steps,
        "controller": info,
        "out": args.out,
    }
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    m = res.metrics
    print(f"{args.model} model ({'linearized' if res.linear else 'nonlinear'}), "
          f"{info['type']} controller, {args.reference} reference, {args.duration:g} s")
    print(f"  IAE {m.iae:.6g}  ITAE {m.itae:.6g}  RMS error {m.rms_error:.6g}  overshoot "
          f"{m.overshoot:.4g} %  settling {m.settling_time:.4g} s  steady-state error "
          f"{m.steady_state_error:.6g}  peak |u| {m.peak_u:.6g}")
    print(f"  simulated in {wall * 1e3:.2f} ms ({res.n_steps} steps; kernel load {jit * 1e3:.0f} ms); "
          f"flow saturation in {res.n_flow_saturated_steps} steps"
          + (f"; CSV written to {args.out}" if args.out else ""))
    return 0


def _checked(name: str, cast: Any, ok: Any, what: str):
    """argparse type: ``cast(text)`` that satisfies ``ok``, else an error saying ``name must be what``."""
    def conv(text: str):
        try:
            v = cast(text)
        except ValueError:
            v = None
        if v is None or not ok(v):
            raise argparse.ArgumentTypeError(f"{name} must be {what}, got {text!r}")
        return v
    return conv


def _positive_int(name: str):
    return _checked(name, int, lambda v: v >= 1, "an integer >= 1")


def _positive(name: str):
    return _checked(name, float, lambda v: v > 0 and math.isfinite(v), "a positive number")


def register(subparsers: Any) -> None:
    """Add the ``linearize`` and ``simulate`` sub-commands."""
    p = subparsers.add_parser(
        "linearize", help="linearize the EHSS model at a steady force",
        description="Operating point, A, B, C, D, poles, zeros and DC gain of the EHSS model's "
        "linearization, its balanced reduction and the paper's Eq. 11 side by side.")
    p.add_argument("--model", choices=("paper", "physical"), default="paper",
                   help="paper: paper-calibrated set (rigid load, Eq. 11 at zero force); "
                   "physical: Alleyne & Hedrick set (mass load)")
    p.add_argument("--force", type=float, default=0.0, help="held actuator force [N] (default 0)")
    p.add_argument("--order", type=_positive_int("--order"), default=2,
                   help="order of the balanced reduction (>= 1; default 2)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_linearize)

    s = subparsers.add_parser(
        "simulate", help="simulate the force loop (H-infinity or PID) on the EHSS model",
        description="Closed-loop force tracking u = K (r - F) on the nonlinear EHSS model (or its "
        "linearization with --linear), with the paper's H-infinity design or a tuned PID.")
    s.add_argument("--model", choices=("paper", "physical"), default="paper")
    s.add_argument("--controller", choices=("hinf", "pid"), default="hinf",
                   help="hinf: hinf_lmi.mixsyn with the paper's weights; pid: experiments.pid.tune_pid")
    s.add_argument("--reference", choices=("step", "sawtooth", "sine", "square"), default="step")
    s.add_argument("--amplitude", type=float, default=None,
                   help="reference amplitude [N] (default 1 for paper, 1000 for physical)")
    s.add_argument("--period", type=_positive("--period"), default=1.0, help="period [s] (default 1)")
    s.add_argument("--offset", type=float, default=0.0, help="reference offset [N]")
    s.add_argument("--delay", type=float, default=0.0, help="reference start time [s]")
    s.add_argument("--duration", type=_positive("--duration"), default=10.0,
                   help="horizon [s] (default 10)")
    s.add_argument("--linear", action="store_true", help="simulate the zero-force linearization")
    s.add_argument("--disturbance", action="append", metavar="SPEC",
                   help="load=F[@T]: step load force F [N] at T; state=KAPPA[@T]: Sec. 5.3 "
                   "disturbance d = KAPPA*F/G(0) at the valve input from T on; paper[@T]: "
                   f"state={PAPER_DISTURBANCE_FRACTION} from T (default duration/2). Repeatable.")
    s.add_argument("--sample-time", type=_positive("--sample-time"), default=None,
                   help="run the controller digitally with this period [s]")
    s.add_argument("--discretization", choices=("tustin", "zoh"), default="tustin")
    s.add_argument("--saturation", type=_positive("--saturation"), default=None,
                   help="valve command limit |u| <= U")
    s.add_argument("--rtol", type=float, default=None, help="integrator relative tolerance")
    s.add_argument("--points", type=int, default=2001, help="output samples (default 2001)")
    s.add_argument("--out", metavar="FILE.csv", type=out_file_arg, default=None, help="write t, r, F, u as CSV")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.set_defaults(func=_run_simulate_cmd)


def _run_simulate_cmd(args: argparse.Namespace) -> int:
    from experiments.simulate import DEFAULT_RTOL

    if args.rtol is None:
        args.rtol = DEFAULT_RTOL
    return _cmd_simulate(args)

