"""Sub-command ``hinf-lmi sweep``: the bulk-modulus × leakage study (:mod:`experiments.studies.bulk_leakage`).

Heavy modules are imported inside the handler so that ``hinf-lmi --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import sys

from experiments.cli.args import positive_arg, study_arguments

#: Defaults of the Dask time limits (experiments.sweeps.engine.TASK_TIMEOUT / NO_WORKER_TIMEOUT; repeated here
#: so that ``hinf-lmi --help`` imports no numerical module).
TASK_TIMEOUT = 300.0
NO_WORKER_TIMEOUT = 20.0

__all__ = ["register"]


def _cmd_sweep(args: argparse.Namespace) -> int:
    from experiments.studies.bulk_leakage import run_sweep
    from experiments.sweeps.config import load_config

    config = load_config(args.config)
    problems = None
    if args.compare:  # read (and validate) the problem file before the sweep, not after it
        from experiments.studies.lmi_vs_riccati import load_problems

        problems = load_problems(args.compare)
    res = run_sweep(config, args.out, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                    chunk_size=args.chunk_size, progress=not args.no_progress, task_timeout=args.task_timeout)
    if problems is not None:
        from pathlib import Path

        from experiments.studies.lmi_vs_riccati import compare, format_markdown

        result = compare(problems, backoff=config.backoff)
        summary = Path(args.out) / "summary.md"
        with open(summary, "a", encoding="utf-8") as fh:
            fh.write("\n" + format_markdown(result, title=f"LMI versus Riccati on `{args.compare}`"))
    print(f"sweep: {res.points_done}/{res.points_total} points stored ({res.points_computed} computed now, "
          f"{res.points_failed} with errors) in {res.wall_time_s:.1f} s; results in {res.out_dir}",
          file=sys.stderr)
    if args.json:
        print(json.dumps(res.to_json()))
    if res.all_failed:
        print(f"hinf-lmi sweep: error: every one of the {res.points_total} points failed (first: "
              f"{res.first_error}); the errors are stored in {res.out_dir}", file=sys.stderr)
        return 1
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` sub-command."""
    p = subparsers.add_parser(
        "sweep",
        help="sweep bulk modulus and leakage: redesign and evaluate the nominal controller at every point",
        description="Run a parameter sweep described by a TOML file (see experiments/configs/bulk_leakage.toml). "
        "Every finished point is stored at once in DIR/sweep.sqlite; --resume continues an interrupted sweep. "
        "Exit status 1 when every point failed (each point's error is stored).",
    )
    study_arguments(p, config=None, config_help="sweep configuration",
                    out_help="output directory (store, CSV, heatmaps, summary)",
                    json_help="print a final JSON line with the run's figures")
    p.add_argument("--scheduler", metavar="ADDRESS", help="dask.distributed scheduler, e.g. tcp://host:8786")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: all cores; "
                   "0: in this process)")
    p.add_argument("--resume", action="store_true", help="continue the sweep stored in DIR (same config)")
    p.add_argument("--chunk-size", type=int, metavar="N", help="points per task (default: automatic)")
    p.add_argument("--task-timeout", type=positive_arg("--task-timeout"), metavar="S", default=TASK_TIMEOUT,
                   help="with --scheduler: fail when no task finishes for S seconds (default: %(default)g); "
                   f"the sweep also fails after {NO_WORKER_TIMEOUT:g} s without any worker. The finished points "
                   "stay stored for --resume")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--compare", metavar="PROBLEMS.json", help="also compare LMI and Riccati on this problem file "
                   "(e.g. tests/data/reference_problems.json) and add the findings to DIR/summary.md")
    p.set_defaults(func=_cmd_sweep)
