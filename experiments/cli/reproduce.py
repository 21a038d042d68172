"""``hinf-lmi reproduce``: the seed paper's design, Figs. 7-14 and an honest reproduction report.

Computation in :mod:`experiments.studies.reproduction`, output in :mod:`experiments.studies.reproduction_report`.
"""

from __future__ import annotations

import argparse
import sys
import time

from experiments.cli.args import out_dir_arg

__all__ = ["register"]

#: Default output folder (relative to the working directory).
DEFAULT_OUT = "paper_figures"


def _cmd_reproduce(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from experiments.studies.reproduction import reproduce
    from experiments.studies.reproduction_report import write_report

    t0 = time.perf_counter()

    def say(msg: str) -> None:
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    say(f"reproducing the paper ({'quick' if args.quick else 'full'} run)")
    result = reproduce(quick=args.quick, progress=say)
    path = write_report(result, args.out, progress=say)
    say("done")
    print(path)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``reproduce`` sub-command."""
    p = subparsers.add_parser(
        "reproduce", help="reproduce the paper: designs, Figs. 7-14, REPORT.md, metrics.json",
        description="Design the paper's controller (LMI and Riccati), the tuned controller and a "
        "PID on the paper's plant, simulate them on the linear and nonlinear models, and write "
        "the figures (PNG + PDF), REPORT.md and metrics.json.")
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR", type=out_dir_arg,
                   help=f"output folder (default: {DEFAULT_OUT}/)")
    p.add_argument("--quick", action="store_true",
                   help="shorter horizons and coarser output grids (for tests; <= 30 s)")
    p.set_defaults(func=_cmd_reproduce)
