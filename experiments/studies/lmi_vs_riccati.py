"""LMI versus Riccati: both synthesis routes side by side on a set of mixed-sensitivity problems.

For every problem, :func:`compare` designs the controller with ``hinf_lmi.mixsyn(..., method="lmi")`` (the
projected-LMI / change-of-variables route of Gahinet & Apkarian 1994 as implemented in :mod:`hinf_lmi`) and
``method="riccati"`` (the two-Riccati γ-iteration of Doyle, Glover, Khargonekar & Francis 1989 through SLICOT
SB10AD), records what each delivers — γ_opt, the verified achieved γ, the verification status, the controller
order and fastest pole, the synthesis time — and summarizes the agreement: the relative γ_opt difference
``|γ_lmi − γ_ric| / γ_ric`` over the problems both methods solved ("ok"), who failed where, and the speed ratio
(median Riccati time over median LMI time).

The problem file format is that of ``../shared/reference/problems.json``: one problem or a list, each with
``G``, ``W1``, ``W2``, ``W3`` as ``{"num": [...], "den": [...]}`` (descending powers of s; ``W2``/``W3`` may be
null) and an optional ``name``; other fields are ignored.  The sweep (:mod:`experiments.studies.bulk_leakage`) uses
:func:`summarize` on its grid points too.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import control
import numpy as np

from experiments.agreement import METHODS, CompareSummary, MethodResult, summarize
from hinf_lmi.errors import InputError

__all__ = ["METHODS", "Problem", "MethodResult", "CompareSummary", "CompareResult", "problem_from_dict",
           "read_problem_file", "load_problems", "design_one", "summarize", "compare", "format_table",
           "format_markdown"]


@dataclass(frozen=True)
class Problem:
    """One mixed-sensitivity problem: plant G and weights W1 (on e), W2 (on u), W3 (on y).

    Attributes
    ----------
    name : str
    G, W1 : control.TransferFunction
    W2, W3 : control.TransferFunction or None
    """

    name: str
    G: control.TransferFunction
    W1: control.TransferFunction
    W2: control.TransferFunction | None = None
    W3: control.TransferFunction | None = None


@dataclass(frozen=True)
class CompareResult:
    """Both methods on every problem, and the summary.

    Attributes
    ----------
    results : tuple of MethodResult
        One entry per problem and method, problems in input order, methods in :data:`METHODS` order.
    summary : CompareSummary
    """

    results: tuple[MethodResult, ...]
    summary: CompareSummary

    def by_problem(self) -> dict[str, dict[str, MethodResult]]:
        """Return ``{problem name: {method: MethodResult}}``."""
        out: dict[str, dict[str, MethodResult]] = {}
        for r in self.results:
            out.setdefault(r.name, {})[r.method] = r
        return out


# -- problem files ---------------------------------------------------------------------------------------
#: Largest problem file read: the reference set is a few kB; a larger file is a mistake, not a problem set.
MAX_PROBLEM_FILE_BYTES = 10_000_000
#: Deepest nesting of JSON arrays/objects accepted (a problem file nests 4 deep; Python's parser recurses).
MAX_JSON_DEPTH = 64


def _json_depth_ok(text: str) -> bool:
    """Whether the bracket nesting of a JSON text stays within :data:`MAX_JSON_DEPTH` (strings skipped)."""
    depth, in_str, esc = 0, False, False
    for ch in text:
        if in_str:
            if esc:
                esc = False
            elif ch == "\\":
                esc = True
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in "[{":
            depth += 1
            if depth > MAX_JSON_DEPTH:
                return False
        elif ch in "]}":
            depth -= 1
    return True


def _coefficients(value: Any, where: str) -> np.ndarray:
    """A flat, non-empty list of finite numbers (JSON ``true``/``false`` refused) as a float array."""
    if not isinstance(value, list) or not value:
        raise InputError(f"{where} must be a non-empty flat list of numbers, got {value!r:.80}")
    out = []
    for i, c in enumerate(value):
        if isinstance(c, bool) or not isinstance(c, (int, float)):
            raise InputError(f"{where}[{i}] is {c!r:.40}: coefficients must be numbers (not true/false/text)")
        try:
            c = float(c)
        except OverflowError:
            c = math.inf
        if not math.isfinite(c):
            raise InputError(f"{where}[{i}]: coefficients must be finite")
        out.append(c)
    return np.array(out)


def _tf(spec: Any, where: str) -> control.TransferFunction:
    if not isinstance(spec, Mapping) or set(spec) - {"num", "den"} or not {"num", "den"} <= set(spec):
        raise InputError(f"{where}: expected {{\"num\": [...], \"den\": [...]}}, got {spec!r:.80}")
    num = _coefficients(spec["num"], f"{where}.num")
    den = _coefficients(spec["den"], f"{where}.den")
    if den[0] == 0:
        raise InputError(f"{where}: the leading denominator coefficient is zero; drop leading zeros")
    return control.tf(num, den)


def problem_from_dict(data: Mapping[str, Any], default_name: str = "problem") -> Problem:
    """Build a :class:`Problem` from one entry of a problem file.

    Parameters
    ----------
    data : mapping
        ``{"name"?, "G", "W1", "W2"?, "W3"?}``; transfer functions as ``{"num", "den"}``; other keys ignored.
    default_name : str
        Name used when ``data`` has none.

    Returns
    -------
    Problem

    Raises
    ------
    InputError
        Naming the problem and the field that is missing or malformed.
    """
    if not isinstance(data, Mapping):
        raise InputError(f"{default_name}: a problem must be a JSON object, got {type(data).__name__}")
    name = str(data.get("name", default_name))
    for key in ("G", "W1"):
        if data.get(key) is None:
            raise InputError(f"problem {name!r}: field {key!r} is missing")
    w = {k: (None if data.get(k) is None else _tf(data[k], f"problem {name!r}, field {k!r}"))
         for k in ("W2", "W3")}
    return Problem(
        name=name,
        G=_tf(data["G"], f"problem {name!r}, field 'G'"),
        W1=_tf(data["W1"], f"problem {name!r}, field 'W1'"),
        W2=w["W2"],
        W3=w["W3"],
    )


def read_problem_file(path: str | os.PathLike) -> list:
    """Read a problem file's raw entries: a JSON object (one problem) or a list of them.

    Raises
    ------
    InputError
        If the file is missing, is not JSON or holds no problem.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_PROBLEM_FILE_BYTES:
            raise InputError(f"problem file {path} has {size} bytes, above the limit of {MAX_PROBLEM_FILE_BYTES}: "
                             "split it into smaller files")
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read problem file {path}: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"problem file {path} is not UTF-8 text (byte {exc.start}): save it as UTF-8 JSON") from None
    if not _json_depth_ok(text):
        raise InputError(f"{path}: JSON nested deeper than {MAX_JSON_DEPTH} levels; a problem file nests 4 deep")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})") from None
    except RecursionError:
        raise InputError(f"{path}: JSON nested too deeply; a problem file nests 4 deep") from None
    items = data if isinstance(data, list) else [data]
    if not items:
        raise InputError(f"{path}: the problem list is empty")
    return items


def load_problems(path: str | os.PathLike) -> list[Problem]:
    """Read a problem file: a JSON object (one problem) or a list of them.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    list of Problem

    Raises
    ------
    InputError
        If the file is missing, is not JSON, or holds a malformed problem (the message names which).
    """
    return [problem_from_dict(d, default_name=f"problem{i}") for i, d in enumerate(read_problem_file(path))]


# -- comparison ------------------------------------------------------------------------------------------
def design_one(problem: Problem, method: str, *, backoff: float = 1.01) -> MethodResult:
    """Design one problem with one method; an exception becomes status ``"error"`` with its message.

    Parameters
    ----------
    problem : Problem
    method : {"lmi", "riccati"}
    backoff : float
        Passed to ``hinf_lmi.mixsyn``.

    Returns
    -------
    MethodResult
    """
    from hinf_lmi import mixsyn

    t0 = time.perf_counter()
    try:
        d = mixsyn(problem.G, problem.W1, problem.W2, problem.W3, method=method, backoff=backoff)
    except Exception as exc:  # noqa: BLE001 - a failing problem is a result of the comparison, not its end
        return MethodResult(problem.name, method, "error", math.nan, math.nan, -1, math.nan,
                            time.perf_counter() - t0, f"{type(exc).__name__}: {exc}")
    return MethodResult(
        name=problem.name,
        method=method,
        status=str(d.status),
        gamma_opt=float(d.gamma_opt),
        gamma=float(d.gamma),
        controller_order=int(d.controller_order),
        max_controller_pole=float(d.max_controller_pole),
        time_s=float(d.timings["total"]),
    )


def compare(problems: Sequence[Problem | Mapping[str, Any]], *, backoff: float = 1.01) -> CompareResult:
    """Design every problem with both methods and summarize how they compare.

    Parameters
    ----------
    problems : sequence of Problem or mapping
        Problems (mappings in the problem-file format are converted with :func:`problem_from_dict`).
    backoff : float
        Passed to ``hinf_lmi.mixsyn`` for both methods.

    Returns
    -------
    CompareResult

    Raises
    ------
    InputError
        If ``problems`` is empty or holds a malformed problem, or two problems share a name.

    Examples
    --------
    The paper's Eq. 11 plant with its published weights (Sec. 4.4), in the problem-file format:

    >>> paper = {"name": "paper", "G": {"num": [0.0119], "den": [1, 563.33, 1.809]},
    ...          "W1": {"num": [0.09, 1], "den": [1, 0.2]}, "W2": {"num": [0.1], "den": [1]},
    ...          "W3": {"num": [2.522], "den": [1, 0.23]}}
    >>> res = compare([paper])
    >>> [(r.method, r.status, round(r.gamma_opt, 4)) for r in res.results]
    [('lmi', 'ok', 4.9748), ('riccati', 'ok', 4.9748)]
    >>> bool(res.summary.max_rel_gamma_opt_diff < 1e-6)
    True
    """
    probs = [p if isinstance(p, Problem) else problem_from_dict(p, default_name=f"problem{i}")
             for i, p in enumerate(problems)]
    if not probs:
        raise InputError("compare: no problems given")
    names = [p.name for p in probs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"compare: problem names must be unique, repeated: {dup}")
    results = tuple(design_one(p, m, backoff=backoff) for p in probs for m in METHODS)
    return CompareResult(results=results, summary=summarize(results))


def format_table(result: CompareResult) -> str:
    """Render a :class:`CompareResult` as a readable text table with the summary below it."""
    head = (f"{'problem':<12} {'method':<8} {'status':<12} {'gamma_opt':>12} {'gamma':>12} "
            f"{'order':>5} {'max pole':>10} {'time ms':>9}")
    lines = [head, "-" * len(head)]
    for r in result.results:
        lines.append(
            f"{r.name:<12} {r.method:<8} {r.status:<12} {r.gamma_opt:>12.7g} {r.gamma:>12.7g} "
            f"{r.controller_order:>5d} {r.max_controller_pole:>10.3g} {1e3 * r.time_s:>9.2f}"
            + (f"  {r.error}" if r.error else "")
        )
    s = result.summary
    lines += [
        "",
        f"both ok on {s.n_both_ok}/{s.n_problems} problems; relative gamma_opt difference: "
        f"median {s.median_rel_gamma_opt_diff:.3g}, max {s.max_rel_gamma_opt_diff:.3g}"
        + (f" ({s.worst_problem})" if s.worst_problem else ""),
        (f"LMI gamma_opt lower on {s.lmi_below_riccati}; achieved gamma median relative difference "
        f"{s.median_rel_gamma_diff:.3g}"),
        "failures: " + "; ".join(f"{m}: {', '.join(v) if v else 'none'}" for m, v in s.failures.items()),
        "median time: " + ", ".join(f"{m} {1e3 * t:.2f} ms" for m, t in s.median_time_s.items())
        + f"; speed ratio riccati/lmi {s.speed_ratio:.2f}",
    ]
    return "\n".join(lines)


def format_markdown(result: CompareResult, *, title: str = "LMI versus Riccati") -> str:
    """Render a :class:`CompareResult` as a Markdown section (table of both methods and the findings)."""
    s = result.summary
    lines = [f"## {title}", "",
             ("| problem | LMI status | LMI γ_opt | LMI γ | Riccati status | Riccati γ_opt | Riccati γ | "
             "fastest pole LMI / Riccati (rad/s) |"),
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, per in result.by_problem().items():
        lm, rc = per.get("lmi"), per.get("riccati")
        cells = []
        for r in (lm, rc):
            cells += ([r.status, f"{r.gamma_opt:.8g}", f"{r.gamma:.6g}"] if r else ["—", "—", "—"])
        poles = " / ".join(f"{r.max_controller_pole:.3g}" if r else "—" for r in (lm, rc))
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {poles} |")
    lines += [
        "",
        f"- both methods verified (\"ok\") on {s.n_both_ok} of {s.n_problems} problems",
        f"- relative γ_opt difference where both are ok: median {s.median_rel_gamma_opt_diff:.3g}, "
        f"max {s.max_rel_gamma_opt_diff:.3g}" + (f" ({s.worst_problem})" if s.worst_problem else ""),
        (f"- LMI γ_opt strictly lower on {s.lmi_below_riccati}; achieved γ median relative difference "
        f"{s.median_rel_gamma_diff:.3g}"),
        "- not verified: " + "; ".join(f"{m}: {', '.join(v) if v else 'none'}" for m, v in s.failures.items()),
        "- median synthesis time: " + ", ".join(f"{m} {1e3 * t:.2f} ms" for m, t in s.median_time_s.items())
        + f" (Riccati/LMI time ratio {s.speed_ratio:.2f})",
        "",
    ]
    return "\n".join(lines)
