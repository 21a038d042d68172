"""``hinf-lmi pole-region``: the pole-region study of the EHSS force loop for a 1 kHz target and the H2/H∞
trade-off.

Computation and output in :mod:`experiments.studies.pole_region` (``run_pole_region_study``,
``write_pole_region_study``); the configuration is ``experiments/configs/pole_region.toml``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from experiments.cli.args import study_arguments

__all__ = ["register"]

#: Default configuration file (relative to the working directory).
DEFAULT_CONFIG = "experiments/configs/pole_region.toml"


def _cmd_pole_region(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from experiments.studies.pole_region import load_config, run_pole_region_study, write_pole_region_study

    cfg = load_config(args.config)
    t0 = time.perf_counter()
    result = run_pole_region_study(cfg)
    files = write_pole_region_study(result, args.out)
    print(f"hinf-lmi pole-region: {len(files)} files in {args.out} ({time.perf_counter() - t0:.1f} s)",
          file=sys.stderr)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        for f in files:
            print(f)
    bad = [p for p in result.pareto if p.status != "ok"]
    bad += [d for d in (*result.designs.values(), *result.tightening) if d.status not in ("ok", "infeasible")]
    if bad:
        print(f"hinf-lmi pole-region: {len(bad)} design(s) failed verification (see results.json)", file=sys.stderr)
        return 1
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``pole-region`` sub-command."""
    p = subparsers.add_parser(
        "pole-region", help="pole-region designs for a 1 kHz target and the H2/H-infinity trade-off",
        description="Design the tuned EHSS problem with a closed-loop pole region tied to the sample rate, "
        "simulate Figs. 10 and 12 on the nonlinear model, trace the H2/H-infinity Pareto curve, and write "
        "summary.md, results.json and PNG figures.")
    study_arguments(p, config=DEFAULT_CONFIG, config_help="TOML configuration", out_help="output folder",
                    json_help="print the results (results.json) on stdout")
    p.set_defaults(func=_cmd_pole_region)
