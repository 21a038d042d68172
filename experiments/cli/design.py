"""``hinf-lmi design``: mixed-sensitivity designs of problems read from a JSON file.

The file holds one problem or a list of them in the format of ``tests/data/reference_problems.json``
(``G``, ``W1``, ``W2``, ``W3`` as ``{"num": [...], "den": [...]}``; ``W2``/``W3`` may be null; other fields are
ignored).  Each problem is designed by the LMI route, the Riccati route or both (seed paper §4.4).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from typing import Any

import numpy as np

from experiments.cli.args import backoff_arg, statespace_json
from experiments.jsonsafe import json_number, jsonable
from experiments.studies.lmi_vs_riccati import problem_from_dict, read_problem_file
from hinf_lmi.errors import HinfLmiError, InputError, UnsupportedProblemError

#: ``design --help`` text (the module docstring without its reStructuredText markup).
DESCRIPTION = (
    "Design mixed-sensitivity problems read from a JSON file: one problem or a list, each with G, W1, W2, W3 as "
    '{"num": [...], "den": [...]} (W2/W3 may be null; other fields are ignored), by the LMI route, the Riccati '
    "route or both (seed paper Sec. 4.4). Exit status 1 when any design fails or is not verified."
)


def design_record(name: str, d: Any) -> dict:
    """The JSON record of one design (keys documented in the README)."""
    K = d.K
    return {
        "name": name,
        "method": d.method,
        "status": d.status,
        "gamma_opt": json_number(d.gamma_opt),
        "gamma": json_number(d.gamma),
        "stable": bool(d.stable),
        "controller": statespace_json(K),
        "controller_order": int(d.controller_order),
        "max_controller_pole": float(d.max_controller_pole),
        "time_s": {"setup": d.timings.get("setup", 0.0), "solve": d.timings.get("solve", 0.0),
                   "total": d.timings.get("total", 0.0)},
    }


def _run(args: argparse.Namespace) -> int:
    from hinf_lmi import mixsyn

    items = read_problem_file(args.problem)
    methods = ["lmi", "riccati"] if args.method == "both" else [args.method]
    failed = 0
    if not args.json:
        print(f"{'problem':12s} {'method':8s} {'status':10s} {'gamma_opt':>12s} {'gamma':>12s} "
              f"{'order':>5s} {'max pole':>10s} {'time ms':>8s}")
    for i, raw in enumerate(items):
        name = str(raw.get("name", f"problem{i}")) if isinstance(raw, dict) else f"problem{i}"
        try:
            prob = problem_from_dict(raw, default_name=name)
        except HinfLmiError as exc:
            print(f"hinf-lmi design: {name}: {exc}", file=sys.stderr)
            failed += 1
            continue
        G, W1, W2, W3 = prob.G, prob.W1, prob.W2, prob.W3
        for m in methods:
            try:
                with warnings.catch_warnings(), np.errstate(all="ignore"):
                    # numerical warnings of a bad problem would add stderr lines; its error says it all
                    warnings.simplefilter("ignore", RuntimeWarning)
                    d = mixsyn(G, W1, W2, W3, method=m, backoff=args.backoff)
            except UnsupportedProblemError as exc:  # outside this method's scope: the other may handle it
                print(f"hinf-lmi design: {name} ({m}): {exc}", file=sys.stderr)
                failed += 1
                continue
            except InputError as exc:  # the problem itself is bad: one line, whichever the method
                print(f"hinf-lmi design: {name}: {exc}", file=sys.stderr)
                failed += 1
                break
            except (HinfLmiError, ValueError, np.linalg.LinAlgError) as exc:
                print(f"hinf-lmi design: {name} ({m}): {exc}", file=sys.stderr)
                failed += 1
                continue
            if d.status != "ok":
                failed += 1
                print(f"hinf-lmi design: {name} ({m}): controller failed verification ({d.status}): "
                      f"{d.diagnostics.get('verification', '')}", file=sys.stderr)
            if args.json:
                print(json.dumps(jsonable(design_record(name, d))))
            else:
                print(f"{name:12s} {m:8s} {d.status:10s} {d.gamma_opt:12.7g} {d.gamma:12.7g} "
                      f"{d.controller_order:5d} {d.max_controller_pole:10.3g} {d.timings['total'] * 1e3:8.1f}")
    return 1 if failed else 0


def register(subparsers: Any) -> None:
    """Add the ``design`` sub-command."""
    p = subparsers.add_parser("design", help="design mixed-sensitivity problems from a JSON file",
                              description=DESCRIPTION)
    p.add_argument("--problem", required=True, help="JSON file: one problem or a list (problems.json format, "
                   "e.g. tests/data/reference_problems.json)")
    p.add_argument("--method", choices=["lmi", "riccati", "both"], default="lmi",
                   help="synthesis route: lmi (cvxpy + Clarabel), riccati (SLICOT), or both "
                   "(choices: %(choices)s; default: %(default)s)")
    p.add_argument("--backoff", type=backoff_arg, default=1.01, help="design at backoff × γ_opt (> 1; default 1.01)")
    p.add_argument("--json", action="store_true", help="one JSON object per problem and method")
    p.set_defaults(func=_run)
