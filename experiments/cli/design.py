"""``hinf-lmi design``: H∞ designs of problems read from a JSON file.

The file holds one problem or a list of them: mixed-sensitivity entries in the format of
``tests/data/reference_problems.json`` (``G``, ``W1``, ``W2``, ``W3`` as ``{"num": [...], "den": [...]}``;
``W2``/``W3`` may be null; other fields are ignored; seed paper §4.4), and general plants
``{"name", "A", "B", "C", "D", "nmeas", "ncon"}`` (matrices as lists of rows, :mod:`experiments.problems`).  Each
problem is designed by the LMI route, the Riccati route or both; every record carries ``gamma_lower`` (the
independent lower bound on the optimum), ``gamma_gap`` (its relative gap to ``gamma_opt``) and
``gamma_opt_source`` (where ``gamma_opt`` comes from when that is not simply the method's optimum: the projected
LMIs of the general route, or a verified controller whose norm proved the optimum lower; null otherwise).

``--region "alpha=…,damping=…,radius=…,center=…"`` (:meth:`hinf_lmi.PoleRegion.parse`) keeps every closed-loop
pole in that LMI region (Chilali & Gahinet 1996).  A pole region is an LMI constraint: it is refused with
``--method riccati`` or ``both`` (exit 2, nothing designed) rather than silently dropped for the Riccati route.  A
malformed region is one line naming it on stderr, exit 2, like the other argument errors.  Every record and table
row carries ``region`` (the region's parameters, null without one) and ``poles_in_region`` (the membership test of
the closed-loop poles, null without a region).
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
from experiments.problems import general_problem_from_dict, is_general_entry
from experiments.studies.lmi_vs_riccati import problem_from_dict, read_problem_file
from hinf_lmi.errors import HinfLmiError, InputError, UnsupportedProblemError

#: ``design --help`` text (the module docstring without its reStructuredText markup).
DESCRIPTION = (
    "Design problems read from a JSON file: one problem or a list, each a mixed-sensitivity entry with G, W1, W2, "
    'W3 as {"num": [...], "den": [...]} (W2/W3 may be null; other fields are ignored) or a general plant '
    '{"name", "A", "B", "C", "D", "nmeas", "ncon"} (matrices as lists of rows), by the LMI route, the Riccati '
    "route or both (seed paper Sec. 4.4); every record carries gamma_lower and gamma_gap. Exit status 1 when any "
    "design fails or is not verified."
)


def region_arg(text: str | None) -> Any:
    """The :class:`hinf_lmi.PoleRegion` of ``--region`` (None without one).

    Raises
    ------
    InputError
        The text is not a region (the message names ``--region``, the culprit and the accepted keys).
    """
    from hinf_lmi import PoleRegion

    if text is None:
        return None
    try:
        return PoleRegion.parse(text)
    except InputError as exc:
        raise InputError(f"--region {text!r}: {exc}") from None


def region_json(region: Any) -> dict | None:
    """``{"alpha", "radius", "center", "damping"}`` of a pole region (null entries for absent constraints)."""
    if region is None:
        return None
    return {"alpha": json_number(region.alpha), "radius": json_number(region.radius),
            "center": json_number(region.center), "damping": json_number(region.damping)}


def design_record(name: str, d: Any, region: Any = None) -> dict:
    """The JSON record of one design (keys documented in the README); ``region`` and ``poles_in_region`` are
    null for a design without a pole region."""
    K = d.K
    in_region = d.diagnostics.get("poles_in_region") if region is not None else None
    return {
        "name": name,
        "method": d.method,
        "status": d.status,
        "gamma_opt": json_number(d.gamma_opt),
        "gamma_lower": json_number(d.gamma_lower),
        "gamma_gap": json_number(d.gamma_gap),
        "gamma_opt_source": d.diagnostics.get("gamma_opt_source"),
        "gamma": json_number(d.gamma),
        "stable": bool(d.stable),
        "controller": statespace_json(K),
        "controller_order": int(d.controller_order),
        "max_controller_pole": float(d.max_controller_pole),
        "time_s": {"setup": d.timings.get("setup", 0.0), "solve": d.timings.get("solve", 0.0),
                   "total": d.timings.get("total", 0.0)},
        "region": region_json(region),
        "poles_in_region": None if in_region is None else bool(in_region),
    }


def _run(args: argparse.Namespace) -> int:
    from hinf_lmi import hinfsyn, mixsyn

    region = region_arg(args.region)
    if region is not None and args.method != "lmi":
        raise InputError(f"--region applies to the LMI method only (a pole region is an LMI constraint); "
                         f"got --method {args.method}: use --method lmi, or drop --region")
    items = read_problem_file(args.problem)
    methods = ["lmi", "riccati"] if args.method == "both" else [args.method]
    failed = 0
    if not args.json:
        print(f"{'problem':12s} {'method':8s} {'status':10s} {'gamma_opt':>12s} {'gamma':>12s} "
              f"{'order':>5s} {'max pole':>10s} {'time ms':>8s} {'in region':>9s}  region")
    for i, raw in enumerate(items):
        name = str(raw.get("name", f"problem{i}")) if isinstance(raw, dict) else f"problem{i}"
        general = is_general_entry(raw)
        if general and region is not None:
            print(f"hinf-lmi design: {name}: --region applies to mixed-sensitivity entries (G, W1, W2, W3), not "
                  "to a general plant", file=sys.stderr)
            failed += 1
            continue
        try:
            prob = general_problem_from_dict(raw, default_name=name) if general else \
                problem_from_dict(raw, default_name=name)
        except HinfLmiError as exc:
            print(f"hinf-lmi design: {name}: {exc}", file=sys.stderr)
            failed += 1
            continue
        for m in methods:
            try:
                with warnings.catch_warnings(), np.errstate(all="ignore"):
                    # numerical warnings of a bad problem would add stderr lines; its error says it all
                    warnings.simplefilter("ignore", RuntimeWarning)
                    if general:
                        d = hinfsyn(prob.P, prob.nmeas, prob.ncon, method=m, backoff=args.backoff)
                    else:
                        d = mixsyn(prob.G, prob.W1, prob.W2, prob.W3, method=m, backoff=args.backoff,
                                   region=region)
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
                print(json.dumps(jsonable(design_record(name, d, region))))
            else:
                rec = design_record(name, d, region)
                flag = {None: "-", True: "yes", False: "no"}[rec["poles_in_region"]]
                print(f"{name:12s} {m:8s} {d.status:10s} {d.gamma_opt:12.7g} {d.gamma:12.7g} "
                      f"{d.controller_order:5d} {d.max_controller_pole:10.3g} {d.timings['total'] * 1e3:8.1f} "
                      f"{flag:>9s}  {'-' if region is None else region.describe()}")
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
    p.add_argument("--region", default=None, metavar="SPEC",
                   help='closed-loop pole region, e.g. "alpha=1,damping=0.7,radius=3141.6" (keys alpha, radius, '
                        'center, damping; LMI method only)')
    p.add_argument("--json", action="store_true", help="one JSON object per problem and method")
    p.set_defaults(func=_run)
