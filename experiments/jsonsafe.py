"""The one JSON convention of the package for numbers JSON cannot hold (RFC 8259 has no NaN or infinity).

NaN (and ``None``) becomes ``null``; +inf and -inf become the strings ``"inf"`` and ``"-inf"``; every finite
number is written as the Python ``float``/``int`` it is.  The command line's ``--json`` output, ``metrics.json``
of the paper reproduction and the records of the comparisons all go through :func:`json_number` and
:func:`jsonable`.

Examples
--------
>>> import json
>>> json.dumps(jsonable({"gamma": 0.5, "gm_db": float("inf"), "pm": float("nan"), "n": 3}))
'{"gamma": 0.5, "gm_db": "inf", "pm": null, "n": 3}'
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["json_number", "jsonable"]


def json_number(x: Any) -> float | str | None:
    """A real number as JSON can hold it: NaN/None -> None, ±inf -> "inf"/"-inf", else ``float(x)``.

    Examples
    --------
    >>> [json_number(v) for v in (1, 2.5, float("nan"), float("-inf"), None)]
    [1.0, 2.5, None, '-inf', None]
    """
    if x is None:
        return None
    f = float(x)
    if math.isnan(f):
        return None
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    return f


def jsonable(v: Any) -> Any:
    """``v`` with every float (numpy scalars included) through :func:`json_number`, recursively.

    Dicts (keys as ``str``), lists and tuples (as lists) are walked; booleans and integers stay what they are;
    anything else is returned unchanged.
    """
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return json_number(v)
    return v
