"""Agreement of two synthesis methods on a set of problems: the statistics that the LMI-versus-Riccati study
(:mod:`experiments.studies.lmi_vs_riccati`) and the bulk-modulus × leakage sweep's export
(:mod:`experiments.sweeps.export`) both report.

What one method delivered on one problem (:class:`MethodResult`) and, over a set of problems, the relative γ_opt
difference ``|γ_lmi − γ_ric| / γ_ric`` where both are "ok", who failed where, and the speed ratio
(:func:`summarize`, :class:`CompareSummary`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from experiments.jsonsafe import json_number

__all__ = ["METHODS", "MethodResult", "CompareSummary", "summarize"]

#: The two synthesis routes compared, in the order they are reported.
METHODS = ("lmi", "riccati")


@dataclass(frozen=True)
class MethodResult:
    """What one method delivered on one problem.

    Attributes
    ----------
    name : str
        The problem's name.
    method : str
        ``"lmi"`` or ``"riccati"``.
    status : str
        The design's verification status (``"ok"`` only when verified), or ``"error"`` when the design raised.
    gamma_opt, gamma : float
        The optimal γ found and the verified closed-loop H∞ norm achieved (NaN on error).
    controller_order : int
        Number of controller states (-1 on error).
    max_controller_pole : float
        Largest |pole| of the controller, rad/s (NaN on error).
    time_s : float
        Total synthesis wall time reported by the design (measured around the call on error).
    error : str
        The exception's type and message when ``status == "error"``, else ``""``.
    """

    name: str
    method: str
    status: str
    gamma_opt: float
    gamma: float
    controller_order: int
    max_controller_pole: float
    time_s: float
    error: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Return the fields as a JSON-friendly dict."""
        return {
            "status": self.status,
            "gamma_opt": json_number(self.gamma_opt),
            "gamma": json_number(self.gamma),
            "controller_order": self.controller_order,
            "max_controller_pole": json_number(self.max_controller_pole),
            "time_s": self.time_s,
            "error": self.error,
        }


@dataclass(frozen=True)
class CompareSummary:
    """Agreement statistics of two methods over a set of problems.

    Attributes
    ----------
    n_problems : int
        Problems compared.
    n_both_ok : int
        Problems on which both methods returned status ``"ok"``.
    median_rel_gamma_opt_diff, max_rel_gamma_opt_diff : float
        Median and maximum of ``|γ_opt,lmi − γ_opt,riccati| / γ_opt,riccati`` where both are ok (NaN if none).
    worst_problem : str
        Name of the problem with the largest relative difference (``""`` if none).
    median_rel_gamma_diff : float
        The same median for the achieved (verified) γ.
    lmi_below_riccati : int
        Both-ok problems where the LMI's γ_opt is strictly the smaller one.
    failures : dict of str to tuple of str
        For each method, the names of the problems where its status was not ``"ok"``.
    median_time_s : dict of str to float
        Median synthesis time per method over all problems.
    speed_ratio : float
        ``median_time_s["riccati"] / median_time_s["lmi"]`` (> 1: the LMI route is faster).
    """

    n_problems: int
    n_both_ok: int
    median_rel_gamma_opt_diff: float
    max_rel_gamma_opt_diff: float
    worst_problem: str
    median_rel_gamma_diff: float
    lmi_below_riccati: int
    failures: dict[str, tuple[str, ...]] = field(default_factory=dict)
    median_time_s: dict[str, float] = field(default_factory=dict)
    speed_ratio: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        """Return the summary as a JSON-friendly dict."""
        return {
            "n_problems": self.n_problems,
            "n_both_ok": self.n_both_ok,
            "median_rel_gamma_opt_diff": json_number(self.median_rel_gamma_opt_diff),
            "max_rel_gamma_opt_diff": json_number(self.max_rel_gamma_opt_diff),
            "worst_problem": self.worst_problem,
            "median_rel_gamma_diff": json_number(self.median_rel_gamma_diff),
            "lmi_below_riccati": self.lmi_below_riccati,
            "failures": {m: list(v) for m, v in self.failures.items()},
            "median_time_s": {m: json_number(v) for m, v in self.median_time_s.items()},
            "speed_ratio": json_number(self.speed_ratio),
        }


def summarize(results: Iterable[MethodResult | Mapping[str, Any]]) -> CompareSummary:
    """Agreement statistics of the two methods.

    Parameters
    ----------
    results : iterable of MethodResult or mapping
        Entries with ``name`` (the problem, or any key identifying it), ``method``, ``status``, ``gamma_opt``,
        ``gamma`` and ``time_s``; mappings may use ``synth_time_s`` for the time (sweep rows).

    Returns
    -------
    CompareSummary
    """
    table: dict[str, dict[str, dict[str, Any]]] = {}
    for r in results:
        d = asdict(r) if isinstance(r, MethodResult) else dict(r)
        if "time_s" not in d:
            d["time_s"] = d.get("synth_time_s")
        table.setdefault(str(d["name"]), {})[d["method"]] = d

    def num(x: Any) -> float:
        return math.nan if x is None else float(x)

    rel_opt, rel_ach, names, lmi_lower = [], [], [], 0
    failures: dict[str, list[str]] = {m: [] for m in METHODS}
    times: dict[str, list[float]] = {m: [] for m in METHODS}
    for name, per in table.items():
        for m in METHODS:
            if m not in per:
                continue
            if per[m]["status"] != "ok":
                failures[m].append(name)
            t = num(per[m]["time_s"])
            if math.isfinite(t):
                times[m].append(t)
        if all(m in per and per[m]["status"] == "ok" for m in METHODS):
            g_l, g_r = num(per["lmi"]["gamma_opt"]), num(per["riccati"]["gamma_opt"])
            rel_opt.append(abs(g_l - g_r) / abs(g_r))
            names.append(name)
            lmi_lower += g_l < g_r
            a_l, a_r = num(per["lmi"]["gamma"]), num(per["riccati"]["gamma"])
            rel_ach.append(abs(a_l - a_r) / abs(a_r))
    med_t = {m: (float(np.median(v)) if v else math.nan) for m, v in times.items()}
    worst = names[int(np.argmax(rel_opt))] if rel_opt else ""
    return CompareSummary(
        n_problems=len(table),
        n_both_ok=len(rel_opt),
        median_rel_gamma_opt_diff=float(np.median(rel_opt)) if rel_opt else math.nan,
        max_rel_gamma_opt_diff=float(np.max(rel_opt)) if rel_opt else math.nan,
        worst_problem=worst,
        median_rel_gamma_diff=float(np.median(rel_ach)) if rel_ach else math.nan,
        lmi_below_riccati=int(lmi_lower),
        failures={m: tuple(v) for m, v in failures.items()},
        median_time_s=med_t,
        speed_ratio=med_t["riccati"] / med_t["lmi"] if med_t["lmi"] > 0 else math.nan,
    )
