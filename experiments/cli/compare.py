"""Sub-command ``hinf-lmi compare``: LMI versus Riccati on a problem file
(:mod:`experiments.studies.lmi_vs_riccati`).

Heavy modules are imported inside the handler so that ``hinf-lmi --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import sys

from experiments.cli.args import backoff_arg, out_file_arg
from experiments.jsonsafe import jsonable

__all__ = ["register"]


def _cmd_compare(args: argparse.Namespace) -> int:
    from experiments.studies.lmi_vs_riccati import compare, format_table, load_problems

    result = compare(load_problems(args.problem), backoff=args.backoff)
    if args.markdown:
        from experiments.studies.lmi_vs_riccati import format_markdown

        with open(args.markdown, "w", encoding="utf-8") as fh:
            fh.write(format_markdown(result))
    if args.json:
        for name, per in result.by_problem().items():
            line = {"name": name, **{m: r.to_dict() for m, r in per.items()}}
            print(json.dumps(jsonable(line)))
        print(json.dumps(jsonable({"summary": result.summary.to_dict()})))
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
    """Add the ``compare`` sub-command."""
    c = subparsers.add_parser(
        "compare",
        help="design problems with both LMI and Riccati and compare them",
        description="For each problem of FILE (JSON: one problem or a list, as tests/data/reference_problems.json) "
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
