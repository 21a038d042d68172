"""The ``hinf-lmi`` command line: the parser of every sub-command and the dispatch.

Each sub-command lives in its own module of :mod:`experiments.cli` (``design``, ``linearize``, ``simulate``,
``tune``, ``reproduce``, ``sweep``, ``compare``, ``pole-region``, ``sampling``, ``export``, ``pid-vs-hinf``,
``robust``), which adds its parser through ``register(subparsers)`` and
sets ``func`` (a callable taking the parsed arguments and returning an exit status); they share only
:mod:`experiments.cli.args`.  Any :class:`hinf_lmi.errors.HinfLmiError` (or other ``ValueError``/``OSError``
caused by user input) becomes one line on stderr and a non-zero exit.  A closed standard output (``hinf-lmi
design --json | head -1``) ends the command quietly with exit status 0, as ``yes | head -1`` does for the
reader: the output was delivered to whoever still wanted it.  The single-threaded BLAS set-up is in
the package ``__init__`` (it must precede the first numpy import).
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


def _version() -> str:
    """The installed package's version (its metadata), else the source tree's ``hinf_lmi.__version__``."""
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("hinf-lmi")
    except PackageNotFoundError:
        import hinf_lmi

        return hinf_lmi.__version__


def _quiet_broken_pipe() -> int:
    """Standard output was closed by its reader: point it at /dev/null (so that the interpreter's final flush
    does not raise again) and report success."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every sub-command."""
    parser = argparse.ArgumentParser(
        prog="hinf-lmi",
        description="Mixed-sensitivity H-infinity design by LMI, verified against Riccati, "
        "with the electro-hydraulic force-control case study.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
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
        status = int(args.func(args) or 0)
        sys.stdout.flush()
        return status
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except (HinfLmiError, ValueError, OSError) as exc:
        print(f"hinf-lmi {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hinf-lmi {args.command}: interrupted", file=sys.stderr)
        return 130
