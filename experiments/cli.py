"""The ``hinf-lmi`` command line.

Each sub-command lives in the module that owns the computation and registers itself through a
``register(subparsers)`` function that adds its parser and sets ``func`` (a callable taking the parsed
arguments and returning an exit status).  Any :class:`hinf_lmi.errors.HinfLmiError` (or other
``ValueError``/``OSError`` caused by user input) becomes one line on stderr and a non-zero exit.
"""

from __future__ import annotations

import os

# Every matrix here is tiny (tens of states): multithreaded BLAS only adds thread wake-ups, and with two
# sweep workers on two cores it oversubscribes the machine (scipy's triangular solves went from 10 µs to
# 10 ms).  Single-threaded BLAS unless the user asked otherwise; must precede the first numpy import.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import importlib
import sys
import warnings
from typing import Any, Sequence

# Modules that contribute sub-commands, in the order they appear in ``--help``.
_COMMAND_MODULES = (
    "experiments.cli_design",   # design
    "experiments.cli_plant",    # linearize, simulate
    "experiments.cli_tune",     # tune
    "experiments.cli_reproduce",  # reproduce
    "experiments.cli_sweep",    # sweep, compare
)


def backoff_arg(text: str) -> float:
    """argparse type of ``--backoff``: a finite number > 1 (the optimal γ itself is not attained)."""
    import math

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 1.0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 1 (e.g. 1.01), got {text}")
    return value


def out_file_arg(text: str) -> str:
    """argparse type of an output file: its directory must exist (checked before any work is done)."""
    from pathlib import Path

    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a directory: give a file name")
    if not path.parent.is_dir():
        raise argparse.ArgumentTypeError(f"directory {str(path.parent)!r} does not exist: create it first")
    return text


def out_dir_arg(text: str) -> str:
    """argparse type of an output directory: it may not exist yet, but must not be a file."""
    from pathlib import Path

    if Path(text).exists() and not Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"{text} exists and is not a directory: choose another directory")
    return text


def statespace_json(sys_: Any) -> dict:
    """``{"A", "B", "C", "D"}`` of a state-space model as nested lists of floats (empty A, B, C without states)."""
    import numpy as np

    n = int(getattr(sys_, "nstates", 0))
    mats = {k: np.atleast_2d(np.asarray(getattr(sys_, k), dtype=float)) for k in ("A", "B", "C", "D")}
    return {k: ([] if n == 0 and k != "D" else [[float(v) for v in row] for row in m]) for k, m in mats.items()}


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser with every available sub-command."""
    parser = argparse.ArgumentParser(
        prog="hinf-lmi",
        description="Mixed-sensitivity H-infinity design by LMI, verified against Riccati, "
        "with the electro-hydraulic force-control case study.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:  # a sub-command module not written yet
            if exc.name == name:
                continue
            raise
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
