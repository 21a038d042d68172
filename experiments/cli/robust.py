"""Sub-command ``hinf-lmi robust``: the certified-robustness study over a (βe, Ctm) box
(:mod:`experiments.studies.robust_box`).

Heavy modules are imported inside the handler so that ``hinf-lmi --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from experiments.cli.args import study_arguments

__all__ = ["register"]


def _cmd_robust(args: argparse.Namespace) -> int:
    from experiments.jsonsafe import jsonable
    from experiments.studies.robust_box import load_robust_config, study_from_config, write_robust_report

    config = load_robust_config(args.config)   # validated before any work is done

    def say(msg: str) -> None:
        print(f"robust: {msg}", file=sys.stderr)

    with warnings.catch_warnings():
        # Clarabel's "inaccurate" notes: every certificate is re-checked in floating point, whatever the solver says
        warnings.filterwarnings("ignore", message="Solution may be inaccurate", category=UserWarning)
        result = study_from_config(config, progress=say, tune=True if args.tune else None)
    paths = write_robust_report(result, args.out)
    rd = result.robust
    print(f"robust: γ_wc = {result.gamma_wc:.4g} (robust K, certified), LB = {rd.lower_bound:.4g}, "
          f"γ_wc/LB = {result.gamma_wc / rd.lower_bound:.3f}, nominal grid worst "
          f"{result.nominal_certificates['polytopic'].grid_worst:.4g}; {result.timings['total']:.1f} s; "
          f"results in {args.out}", file=sys.stderr)
    if result.tuning is not None:
        print(f"robust: weight tuning: {result.tuning.message}", file=sys.stderr)
    if args.json:
        print(json.dumps(jsonable({
            "gamma_wc": result.gamma_wc, "status": rd.status, "lower_bound": rd.lower_bound,
            "ratio_to_lb": result.gamma_wc / rd.lower_bound, "robust_grid_worst": result.robust_grid_worst,
            "nominal_grid_worst": result.nominal_certificates["polytopic"].grid_worst,
            "nominal_gamma_wc": min(c.gamma_wc for c in result.nominal_certificates.values()),
            "worst_corner_grid_worst": result.worst_corner_grid_worst, "widened": result.widened,
            "time_s": result.timings["total"], "files": {k: str(v) for k, v in paths.items()},
            "tuning": None if result.tuning is None else {
                k: getattr(result.tuning, k) for k in ("feasible", "scale", "w1_crossover", "gamma_wc", "gm_min_db",
                                                       "pm_min_deg", "bandwidth_min", "message")}})))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``robust`` sub-command."""
    p = subparsers.add_parser(
        "robust",
        help="certify the nominal controller over a bulk-modulus x leakage box and synthesise a robust one",
        description="Certified worst-case H-infinity performance over the (beta_e, Ctm) box of a TOML file (see "
        "experiments/configs/robust_box.toml): certificates of the nominal controller, a robust controller with "
        "its certificate and lower bound, heatmaps, nonlinear corner steps and DIR/summary.md; with --tune also the "
        "robust weight tuning (the highest bandwidth one certified controller can guarantee).",
    )
    study_arguments(p, config=None, config_help="study configuration",
                    out_help="output directory (certificate.json, controller.json, PNGs, summary.md)",
                    json_help="print a final JSON line with the study's figures")
    p.add_argument("--tune", action="store_true",
                   help="also run the robust weight tuning of the [tune] table (whatever its 'enabled' says)")
    p.set_defaults(func=_cmd_robust)
