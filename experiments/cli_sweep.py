"""Sub-commands ``hinf-lmi sweep`` (parameter sweeps, :mod:`experiments.sweep`) and ``hinf-lmi compare``
(LMI versus Riccati on a problem file, :mod:`experiments.compare`).

Heavy modules are imported inside the handlers so that ``hinf-lmi --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import sys

from .cli import backoff_arg, out_dir_arg, out_file_arg


def _cmd_sweep(args: argparse.Namespace) -> int:
    from experiments.sweep import load_config, run_sweep

    config = load_config(args.config)
    problems = None
    if args.compare:  # read (and validate) the problem file before the sweep, not after it
        from experiments.compare import load_problems

        problems = load_problems(args.compare)
    res = run_sweep(config, args.out, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
                    chunk_size=args.chunk_size, progress=not args.no_progress)
    if problems is not None:
        from pathlib import Path

        from experiments.compare import compare, format_markdown

        result = compare(problems, backoff=config.backoff)
        summary = Path(args.out) / "summary.md"
        with open(summary, "a", encoding="utf-8") as fh:
            fh.write("\n" + format_markdown(result, title=f"LMI versus Riccati on `{args.compare}`"))
    print(f"sweep: {res.points_done}/{res.points_total} points stored ({res.points_computed} computed now, "
          f"{res.points_failed} with errors) in {res.wall_time_s:.1f} s; results in {res.out_dir}",
          file=sys.stderr)
    if args.json:
        print(json.dumps(res.to_json()))
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from experiments.compare import compare, format_table, load_problems

    result = compare(load_problems(args.problem), backoff=args.backoff)
    if args.markdown:
        from experiments.compare import format_markdown

        with open(args.markdown, "w", encoding="utf-8") as fh:
            fh.write(format_markdown(result))
    if args.json:
        for name, per in result.by_problem().items():
            line = {"name": name, **{m: r.to_dict() for m, r in per.items()}}
            print(json.dumps(line))
        print(json.dumps({"summary": result.summary.to_dict()}))
    else:
        print(format_table(result))
    fails = result.summary.failures
    both = sorted(set(fails.get("lmi", ())) & set(fails.get("riccati", ())))
    if both:  # a problem neither method could design is a bad problem, as in `hinf-lmi design`
        print(f"hinf-lmi compare: {len(both)} problem(s) failed with both methods: {', '.join(both)}",
              file=sys.stderr)
        return 1
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` and ``compare`` sub-commands."""
    p = subparsers.add_parser(
        "sweep",
        help="sweep bulk modulus and leakage: redesign and evaluate the nominal controller at every point",
        description="Run a parameter sweep described by a TOML file (see experiments/configs/bulk_leakage.toml). "
        "Every finished point is stored at once in DIR/sweep.sqlite; --resume continues an interrupted sweep.",
    )
    p.add_argument("--config", required=True, metavar="FILE.toml", help="sweep configuration")
    p.add_argument("--out", required=True, metavar="DIR", type=out_dir_arg,
                   help="output directory (store, CSV, heatmaps, summary)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="dask.distributed scheduler, e.g. tcp://host:8786")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: all cores; "
                   "0: in this process)")
    p.add_argument("--resume", action="store_true", help="continue the sweep stored in DIR (same config)")
    p.add_argument("--chunk-size", type=int, metavar="N", help="points per task (default: automatic)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print a final JSON line with the run's figures")
    p.add_argument("--compare", metavar="PROBLEMS.json", help="also compare LMI and Riccati on this problem file "
                   "(e.g. ../shared/reference/problems.json) and add the findings to DIR/summary.md")
    p.set_defaults(func=_cmd_sweep)

    c = subparsers.add_parser(
        "compare",
        help="design problems with both LMI and Riccati and compare them",
        description="For each problem of FILE (JSON: one problem or a list, as ../shared/reference/problems.json) "
        "design with both methods and report gamma_opt, achieved gamma, status, controller order, fastest "
        "pole and time side by side, with agreement statistics.",
    )
    c.add_argument("--problem", required=True, metavar="FILE", help="problem file (JSON)")
    c.add_argument("--backoff", type=backoff_arg, default=1.01,
                   help="design at backoff x gamma_opt (> 1; default 1.01)")
    c.add_argument("--json", action="store_true", help="one JSON line per problem, then a summary line")
    c.add_argument("--markdown", metavar="FILE.md", type=out_file_arg,
                   help="also write the comparison as a Markdown section")
    c.set_defaults(func=_cmd_compare)
