"""General generalized-plant entries of a problem file: ``{"name", "A", "B", "C", "D", "nmeas", "ncon"}``.

A problem file (``hinf-lmi design --problem FILE``) holds mixed-sensitivity entries — ``G``, ``W1``, ``W2``, ``W3``
of the seed paper's §4.4 problem, read by :func:`experiments.studies.lmi_vs_riccati.problem_from_dict` — and, beside
them, general plants given by their state-space matrices (lists of rows), the numbers of measurements (the last
outputs) and of controls (the last inputs): the form in which published benchmark plants (SLICOT's examples,
COMPleib) come.  :func:`is_general_entry` tells the two apart; :func:`general_problem_from_dict` checks an entry
and builds the ``control.StateSpace``.

Examples
--------
>>> p = general_problem_from_dict({"name": "first-order", "A": [[1.0]], "B": [[1.0, 0.0, 1.0]],
...                                "C": [[1.0], [0.0], [1.0]], "D": [[0, 0, 0], [0, 0, 1], [0, 1, 0]],
...                                "nmeas": 1, "ncon": 1})
>>> p.name, p.P.nstates, p.nmeas, p.ncon
('first-order', 1, 1, 1)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from hinf_lmi.errors import InputError

__all__ = ["GeneralProblem", "GENERAL_KEYS", "is_general_entry", "general_problem_from_dict"]

#: The keys of a general entry (``name`` optional).
GENERAL_KEYS = ("A", "B", "C", "D", "nmeas", "ncon")


@dataclass(frozen=True)
class GeneralProblem:
    """One general H∞ problem: the generalized plant ``P`` (inputs ``[w; u]``, outputs ``[z; y]``)."""

    name: str
    P: control.StateSpace
    nmeas: int
    ncon: int


def is_general_entry(data: Any) -> bool:
    """Whether a problem-file entry is a general plant (it has an ``"A"`` matrix) rather than a mixsyn problem."""
    return isinstance(data, Mapping) and "A" in data


def _matrix(value: Any, where: str, rows: int | None, cols: int | None) -> np.ndarray:
    if not isinstance(value, list) or any(not isinstance(r, list) for r in value):
        raise InputError(f"{where} must be a list of rows (lists of numbers)")
    for r in value:
        for x in r:
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                raise InputError(f"{where} has the entry {x!r}: give numbers")
    if len({len(r) for r in value}) > 1:
        raise InputError(f"{where} has rows of different lengths")
    M = np.array(value, dtype=float).reshape(len(value), len(value[0]) if value else 0)
    if rows is not None and M.shape[0] != rows or cols is not None and M.shape[1] != cols:
        raise InputError(f"{where} has shape {M.shape}, expected ({rows}, {cols}) from A and the other matrices")
    if not np.all(np.isfinite(M)):
        raise InputError(f"{where} has non-finite entries: give finite numbers")
    return M


def general_problem_from_dict(data: Mapping[str, Any], default_name: str = "problem") -> GeneralProblem:
    """Check a general entry and build its plant.

    Raises
    ------
    InputError
        Naming the problem and the field that is missing, malformed or of inconsistent shape.
    """
    name = str(data.get("name", default_name))
    missing = [k for k in GENERAL_KEYS if k not in data]
    if missing:
        raise InputError(f"problem {name!r}: a general plant needs {list(GENERAL_KEYS)}; missing {missing}")
    for key in ("nmeas", "ncon"):
        v = data[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InputError(f"problem {name!r}: {key!r} must be a positive integer, got {v!r}")
    A = _matrix(data["A"], f"problem {name!r}, field 'A'", None, None)
    n = A.shape[0]
    if A.shape != (n, n):
        raise InputError(f"problem {name!r}, field 'A' has shape {A.shape}: it must be square")
    B = _matrix(data["B"], f"problem {name!r}, field 'B'", n, None)
    C = _matrix(data["C"], f"problem {name!r}, field 'C'", None, n)
    D = _matrix(data["D"], f"problem {name!r}, field 'D'", C.shape[0], B.shape[1])
    nmeas, ncon = int(data["nmeas"]), int(data["ncon"])
    if not (ncon < B.shape[1] and nmeas < C.shape[0]):
        raise InputError(f"problem {name!r}: need ncon < {B.shape[1]} inputs and nmeas < {C.shape[0]} outputs "
                         f"(w and z must not be empty); got ncon={ncon}, nmeas={nmeas}")
    return GeneralProblem(name=name, P=control.ss(A, B, C, D), nmeas=nmeas, ncon=ncon)
