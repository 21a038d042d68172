"""The ``hinf-lmi`` command line: the parser of every sub-command and the dispatch.

Each sub-command lives in its own module of :mod:`experiments.cli` (``design``, ``linearize``, ``simulate``,
``tune``, ``reproduce``, ``sweep``, ``compare``, ``sampling``, ``export``), which adds its parser through
``register(subparsers)`` and sets ``func`` (a callable taking the parsed arguments and returning an exit
status); they share only :mod:`experiments.cli.args`.  Any :class:`hinf_lmi.errors.HinfLmiError` (or other
``ValueError``/``OSError`` caused by user input) becomes one line on stderr and a non-zero exit.  The
single-threaded BLAS set-up is in the package ``__init__`` (it must precede the first numpy import).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence

from experiments.cli import (
    compare,
    design,
    export,
    linearize,
    pid_vs_hinf,
    pole_region,
    reproduce,
    robust,
    sampling,
    simulate,
    sweep,
    tune,
)

__all__ = ["build_parser", "main"]

#: Modules that contribute sub-commands, in the order they appear in ``--help``.
COMMAND_MODULES = (design, linearize, simulate, tune, reproduce, sweep, compare, pole_region, sampling, export,
                   pid_vs_hinf, robust)


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every sub-command."""
    parser = argparse.ArgumentParser(
        prog="hinf-lmi",
        description="Mixed-sensitivity H-infinity design by LMI, verified against Riccati, "
        "with the electro-hydraulic force-control case study.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hinf-lmi`` console script."""
    warnings.filterwarnings("ignore", category=FutureWarning, module="control")
    from hinf_lmi.errors import HinfLmiError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except (HinfLmiError, ValueError, OSError) as exc:
        print(f"hinf-lmi {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hinf-lmi {args.command}: interrupted", file=sys.stderr)
        return 130
