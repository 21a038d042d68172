"""Argument types and output helpers shared by the ``hinf-lmi`` sub-commands (argparse ``type=`` callables
check their value before any work is done)."""

from __future__ import annotations

import argparse
import math
from typing import Any

__all__ = [
    "backoff_arg",
    "checked_arg",
    "design_plant",
    "model_params",
    "out_dir_arg",
    "out_file_arg",
    "positive_arg",
    "positive_int_arg",
    "statespace_json",
    "study_arguments",
]


def backoff_arg(text: str) -> float:
    """argparse type of ``--backoff``: a finite number > 1 (the optimal γ itself is not attained)."""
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


def study_arguments(p: argparse.ArgumentParser, *, config: str | None, config_help: str, out_help: str,
                    json_help: str) -> None:
    """The options every study command takes: ``--config FILE.toml`` (required when ``config`` is None, else its
    default), ``--out DIR`` (required) and ``--json``."""
    if config is None:
        p.add_argument("--config", required=True, metavar="FILE.toml", help=config_help)
    else:
        p.add_argument("--config", default=config, metavar="FILE.toml", help=f"{config_help} (default: {config})")
    p.add_argument("--out", required=True, metavar="DIR", type=out_dir_arg, help=out_help)
    p.add_argument("--json", action="store_true", help=json_help)


def statespace_json(sys_: Any) -> dict:
    """``{"A", "B", "C", "D"}`` of a state-space model as nested lists of floats (empty A, B, C without states)."""
    import numpy as np

    n = int(getattr(sys_, "nstates", 0))
    mats = {k: np.atleast_2d(np.asarray(getattr(sys_, k), dtype=float)) for k in ("A", "B", "C", "D")}
    return {k: ([] if n == 0 and k != "D" else [[float(v) for v in row] for row in m]) for k, m in mats.items()}


def checked_arg(name: str, cast: Any, ok: Any, what: str):
    """argparse type: ``cast(text)`` that satisfies ``ok``, else an error saying ``name must be what``."""
    def conv(text: str):
        try:
            v = cast(text)
        except ValueError:
            v = None
        if v is None or not ok(v):
            raise argparse.ArgumentTypeError(f"{name} must be {what}, got {text!r}")
        return v
    return conv


def positive_int_arg(name: str):
    return checked_arg(name, int, lambda v: v >= 1, "an integer >= 1")


def positive_arg(name: str):
    return checked_arg(name, float, lambda v: v > 0 and math.isfinite(v), "a positive number")


def model_params(model: str):
    """The EHSS parameter set of ``--model``/``--plant``: ``paper`` (paper-calibrated) or ``physical``."""
    from experiments.models.ehss import EHSSParams

    return EHSSParams.paper_calibrated() if model == "paper" else EHSSParams.alleyne_hedrick()


def design_plant(model: str, params: Any):
    """The LTI plant the controllers are designed on: Eq. 11 for ``paper``, else the linearization."""
    from experiments.models.ehss import linearize
    from experiments.models.paper import paper_plant

    return paper_plant() if model == "paper" else linearize(params)
