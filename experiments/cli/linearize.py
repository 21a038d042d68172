"""Sub-command ``hinf-lmi linearize``: the EHSS model's linearization at a steady force (paper Eq. 6 -> Eq. 11).

``--model paper`` is :meth:`experiments.models.ehss.EHSSParams.paper_calibrated` (its linearization at zero
force is the paper's Eq. 11); ``--model physical`` is
:meth:`~experiments.models.ehss.EHSSParams.alleyne_hedrick`.  Heavy modules are imported inside the handler so
that ``hinf-lmi --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from experiments.cli.args import model_params, positive_int_arg, statespace_json
from experiments.jsonsafe import jsonable

__all__ = ["linearize_report", "register"]


def _pairs(values: Any) -> list[list[float]]:
    import numpy as np

    return [[float(np.real(v)), float(np.imag(v))] for v in np.atleast_1d(values)]


def linearize_report(model: str, force: float = 0.0, order: int = 2) -> dict[str, Any]:
    """Compute everything ``hinf-lmi linearize`` prints (no I/O)."""
    import control
    import numpy as np

    from experiments.models.ehss import linearize, operating_point, reduce_model, scaled_realization
    from experiments.models.paper import PAPER_DEN, PAPER_NUM, paper_plant

    p = model_params(model)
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
    except Exception as exc:  # noqa: BLE001 - reduction is informative only (e.g. an unstable linearization)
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
        print(json.dumps(jsonable(rep), indent=2))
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


def register(subparsers: Any) -> None:
    """Add the ``linearize`` sub-command."""
    p = subparsers.add_parser(
        "linearize", help="linearize the EHSS model at a steady force",
        description="Operating point, A, B, C, D, poles, zeros and DC gain of the EHSS model's "
        "linearization, its balanced reduction and the paper's Eq. 11 side by side.")
    p.add_argument("--model", choices=("paper", "physical"), default="paper",
                   help="paper: paper-calibrated set (rigid load, Eq. 11 at zero force); "
                   "physical: Alleyne & Hedrick set (mass load)")
    p.add_argument("--force", type=float, default=0.0, help="held actuator force [N] (default 0)")
    p.add_argument("--order", type=positive_int_arg("--order"), default=2,
                   help="order of the balanced reduction (>= 1; default 2)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_linearize)
