"""``hinf-lmi pid-vs-hinf``: H∞ against PID, each tuned for the paper's scenarios under the same limits.

Computation and output in :mod:`experiments.studies.pid_vs_hinf` (its ``run_pid_vs_hinf`` and
``write_pid_vs_hinf``); heavy modules are imported inside the handler.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from experiments.cli.args import positive_int_arg, study_arguments

__all__ = ["register"]

#: Default configuration file (relative to the working directory).
DEFAULT_CONFIG = "experiments/configs/pid_vs_hinf.toml"


def _cmd(args: argparse.Namespace) -> int:
    from experiments.studies.pid_vs_hinf import load_config, run_pid_vs_hinf, write_pid_vs_hinf

    cfg = load_config(args.config)
    t0 = time.perf_counter()

    def say(msg: str) -> None:
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    result = run_pid_vs_hinf(cfg, workers=args.workers, progress=say)
    paths = write_pid_vs_hinf(result, args.out)
    if args.json:
        out = result.to_dict()
        out["files"] = {k: str(v) for k, v in paths.items()}
        print(json.dumps(out, allow_nan=False))
    else:
        print(result.verdict)
        print(paths["summary"])
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``pid-vs-hinf`` sub-command."""
    p = subparsers.add_parser(
        "pid-vs-hinf", help="tune H-infinity weights and a PID for the paper's scenarios under the same limits",
        description="Search H-infinity weights (verified LMI designs) and PID gains for the lowest RMS tracking "
        "error over the paper's nonlinear-EHSS scenarios, under the same limits on peak valve command, margins, "
        "high-frequency |KS| and damping; write summary.md, results.json and a figure.")
    study_arguments(p, config=DEFAULT_CONFIG, config_help="study configuration", out_help="output folder",
                    json_help="print the results as one JSON object")
    p.add_argument("--workers", default=2, type=positive_int_arg("--workers"),
                   help="worker processes (default 2; 1: in this process)")
    p.set_defaults(func=_cmd)
