"""Sub-command ``hinf-lmi sampling``: the sampling study (:mod:`experiments.studies.sampling`).

Reads the TOML configuration (``experiments/configs/sampling.toml``), runs
:func:`experiments.studies.sampling.run_sampling_study` and writes ``summary.md``, ``results.json`` and the figures
into ``--out`` (:func:`~experiments.studies.sampling.write_sampling_study`); ``--json`` also prints the results on
stdout.  Heavy modules are imported inside the handler so that ``hinf-lmi --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from experiments.cli.args import study_arguments


def _run(args: argparse.Namespace) -> int:
    from experiments.jsonsafe import jsonable
    from experiments.studies.sampling import load_config, run_sampling_study, write_sampling_study

    cfg = load_config(args.config)
    result = run_sampling_study(cfg)
    paths = write_sampling_study(result, args.out)
    if args.json:
        print(json.dumps(jsonable(result.to_dict()), allow_nan=False))
    else:
        for name, rates in result.lowest_rates.items():
            cells = ", ".join(f"{route} {f'{r:.4g} Hz' if r else 'none'}" for route, r in rates.items())
            print(f"{name}: lowest rate within {100 * cfg.gamma_loss:g} % of γ: {cells}")
        for name, table in result.reductions.items():
            print(f"{name}: lowest order within 5 % of γ: {table.lowest_order_within}")
    print(f"hinf-lmi sampling: wrote {', '.join(str(p) for p in paths)}", file=sys.stderr)
    return 0


def register(subparsers: Any) -> None:
    """Add the ``sampling`` sub-command."""
    p = subparsers.add_parser("sampling", help="sampling study: discretised vs discrete designs against the rate",
                              description=__doc__)
    study_arguments(p, config=None, config_help="TOML file (see experiments/configs/sampling.toml)",
                    out_help="output directory (created if needed)", json_help="print the results as JSON on stdout")
    p.set_defaults(func=_run)
