"""Export of a stored sweep: ``results.csv`` (and Parquet when pyarrow is installed), heatmaps over the
(βe, Ctm) grid and ``summary.md`` with the LMI-versus-Riccati statistics (:mod:`experiments.studies.lmi_vs_riccati`).

Computation (:func:`summarize_sweep`) is kept apart from the writers (``write_*``).
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from experiments.agreement import CompareSummary, summarize
from experiments.sweeps.config import COLUMN_NAMES, ROW_COLUMNS, SweepConfig, point_failed

#: Columns of ``results.csv`` (the store's, without the internal ordering column).
EXPORT_COLUMNS = tuple(c for c in COLUMN_NAMES if c != "method_order")


def export(rows: Sequence[Mapping[str, Any]], config: SweepConfig, out_dir: str | os.PathLike, *,
           nominal: Any = None) -> dict[str, str]:
    """Write ``results.csv`` (+ ``results.parquet`` if pyarrow is importable), heatmaps and ``summary.md``.

    Parameters
    ----------
    rows : sequence of mapping
        The stored rows (:meth:`experiments.sweeps.store.SweepStore.rows`).
    config : SweepConfig
    out_dir : path-like
    nominal : hinf_lmi.HinfDesign, optional
        The nominal design, reported in the summary.

    Returns
    -------
    dict of str to str
        Paths written, by kind.
    """
    out = Path(out_dir)
    files = {"csv": str(write_csv(rows, out / "results.csv"))}
    parquet = write_parquet(rows, out / "results.parquet")
    if parquet is not None:
        files["parquet"] = str(parquet)
    for kind, path in write_heatmaps(rows, config, out).items():
        files[f"heatmap_{kind}"] = str(path)
    summary = summarize_sweep(rows, config)
    files["summary"] = str(write_summary(summary, config, out / "summary.md", nominal=nominal,
                                         heatmaps=[Path(p).name for k, p in files.items()
                                                   if k.startswith("heatmap_")]))
    return files


def write_csv(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """Write rows to CSV with :data:`EXPORT_COLUMNS` (missing values empty, floats exact)."""
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(EXPORT_COLUMNS)
        for r in rows:
            w.writerow(["" if r.get(c) is None else r.get(c) for c in EXPORT_COLUMNS])
    os.replace(tmp, path)
    return path


def write_parquet(rows: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """Write rows to Parquet if pyarrow is importable; return the path, or None without pyarrow."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    types = {"INTEGER": pa.int64(), "REAL": pa.float64(), "TEXT": pa.string()}
    schema = pa.schema([(n, types[t]) for n, t in ROW_COLUMNS if n != "method_order"])
    table = pa.Table.from_pylist([{c: r.get(c) for c in EXPORT_COLUMNS} for r in rows], schema=schema)
    pq.write_table(table, path)
    return path


def _grid_array(rows: Iterable[Mapping[str, Any]], config: SweepConfig, value: Callable[[Mapping], float],
                method: str | None = None) -> np.ndarray:
    """Z[i_leak, i_bulk] of value(row) for the rows of one method (NaN where missing)."""
    Z = np.full((len(config.leakage), len(config.bulk_modulus)), np.nan)
    for r in rows:
        if method is not None and r["method"] != method:
            continue
        v = value(r)
        if v is not None:
            Z[r["i_leak"], r["i_bulk"]] = v
    return Z


def _ok_value(key: str) -> Callable[[Mapping], float | None]:
    return lambda r: r[key] if r["status"] == "ok" and r[key] is not None else None


def _edges(c: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around ascending grid values: midpoints (geometric on a log axis), half a step beyond."""
    c = np.log(c) if log else c
    if c.size == 1:
        half = 0.1 if log else 0.05 * (abs(c[0]) or 1.0)
        e = np.array([c[0] - half, c[0] + half])
    else:
        mid = 0.5 * (c[1:] + c[:-1])
        e = np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
    return np.exp(e) if log else e


def _plot_panel(fig, ax, config: SweepConfig, Z: np.ndarray, title: str, label: str, *, cmap="viridis",
                symmetric=False, log_color=False, marks: np.ndarray | None = None,
                scale_of: np.ndarray | None = None) -> None:
    """One heatmap panel; ``scale_of`` (default ``Z``) gives the values the colour scale spans, so that panels
    drawn with the same ``scale_of`` share one scale."""
    x = np.asarray(config.bulk_modulus) / 1e9
    y = np.asarray(config.leakage)
    S = Z if scale_of is None else scale_of
    finite = np.isfinite(S)
    kw: dict[str, Any] = {"cmap": cmap, "shading": "flat"}
    if symmetric and finite.any():
        vmax = float(np.max(np.abs(S[finite]))) or 1.0
        kw.update(vmin=-vmax, vmax=vmax)
    elif log_color and finite.any() and np.min(S[finite]) > 0 and np.max(S[finite]) > 10 * np.min(S[finite]):
        from matplotlib.colors import LogNorm

        kw["norm"] = LogNorm(vmin=float(np.min(S[finite])), vmax=float(np.max(S[finite])))
    elif finite.any():
        kw.update(vmin=float(np.min(S[finite])), vmax=float(np.max(S[finite])))
    mesh = ax.pcolormesh(_edges(x, config.bulk_log), _edges(y, config.leakage_log), np.ma.masked_invalid(Z),
                         **kw)
    ax.set_facecolor("0.85")  # missing / not ok points show grey
    fig.colorbar(mesh, ax=ax, label=label)
    if marks is not None and marks.any():
        jj, ii = np.nonzero(marks)
        ax.plot(x[ii], y[jj], "rx", ms=5, label="unstable")
        ax.legend(loc="upper right", fontsize=7)
    if config.leakage_log:
        ax.set_yscale("log")
    if config.bulk_log:
        ax.set_xscale("log")
    ax.set_xlabel("bulk modulus βe [GPa]")
    ax.set_ylabel("leakage Ctm [m³/(s·Pa)]")
    ax.set_title(title, fontsize=10)


def write_heatmaps(rows: Sequence[Mapping[str, Any]], config: SweepConfig, out_dir: Path) -> dict[str, Path]:
    """Write PNG heatmaps over the grid; return their paths by kind.

    Kinds: ``gamma_opt`` (one panel per method, status "ok" only), ``gamma_diff`` (relative LMI − Riccati
    γ_opt difference, both methods ok), ``nominal_pm`` (nominal controller's phase margin; unstable points
    crossed; grey where no crossover), ``nonlinear_error`` (RMS step-tracking error of the nominal loop).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out: dict[str, Path] = {}

    def save(fig, kind: str) -> None:
        path = out_dir / f"heatmap_{kind}.png"
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
        out[kind] = path

    methods = list(config.methods)
    fig, axes = plt.subplots(1, len(methods), figsize=(5.2 * len(methods), 4.2), squeeze=False)
    gammas = [_grid_array(rows, config, _ok_value("gamma_opt"), m) for m in methods]
    every = np.concatenate([g.ravel() for g in gammas])  # one colour scale for every method's panel
    for ax, m, g in zip(axes[0], methods, gammas):
        _plot_panel(fig, ax, config, g, f"γ_opt, {m} redesign at each point", "γ_opt", log_color=True,
                    scale_of=every)
    save(fig, "gamma_opt")

    if {"lmi", "riccati"} <= set(methods):
        g_l = _grid_array(rows, config, _ok_value("gamma_opt"), "lmi")
        g_r = _grid_array(rows, config, _ok_value("gamma_opt"), "riccati")
        fig, ax = plt.subplots(figsize=(5.8, 4.4))
        _plot_panel(fig, ax, config, (g_l - g_r) / g_r, "(γ_opt,LMI − γ_opt,Riccati) / γ_opt,Riccati",
                    "relative difference", cmap="RdBu_r", symmetric=True)
        save(fig, "gamma_diff")

    if config.nominal_controller:
        first = methods[0]
        pm = _grid_array(rows, config, lambda r: r["nominal_pm_deg"], first)
        pm[~np.isfinite(pm)] = np.nan
        unstable = _grid_array(rows, config, lambda r: None if r["nominal_stable"] is None
                               else float(not r["nominal_stable"]), first) == 1.0
        fig, ax = plt.subplots(figsize=(5.8, 4.4))
        _plot_panel(fig, ax, config, pm, "nominal controller: phase margin (grey: no crossover)",
                    "PM [deg]", marks=unstable)
        save(fig, "nominal_pm")

    if config.nonlinear:
        err = _grid_array(rows, config, lambda r: r["nl_rms_error"], methods[0])
        fig, ax = plt.subplots(figsize=(5.8, 4.4))
        _plot_panel(fig, ax, config, err / abs(config.step_amplitude),
                    "nominal loop, nonlinear step: RMS error / step", "relative RMS error", cmap="magma",
                    log_color=True)
        save(fig, "nonlinear_error")
    return out


@dataclass(frozen=True)
class SweepSummary:
    """Statistics of a stored sweep (:func:`summarize_sweep`).

    Attributes
    ----------
    points_total, points_done, points_failed : int
    status_counts : dict of str to dict of str to int
        Per method, how many points got each status.
    gamma_opt_range : dict of str to tuple of float
        Per method, (min, median, max) of γ_opt over "ok" points.
    median_synth_time_s : dict of str to float
    comparison : CompareSummary or None
        LMI versus Riccati over the grid points (both methods requested).
    nominal_stable : int
        Points where the nominal controller's closed loop is stable.
    nominal_pm_range : tuple of float
        (min, median, max) phase margin over points with a finite margin.
    nominal_no_crossover : int
        Points without a gain crossover (infinite phase margin).
    nonlinear_rms_range : tuple of float
        (min, median, max) nonlinear RMS tracking error (NaN if not computed).
    errors : tuple of str
        Up to 10 messages of failed points, with their coordinates.
    """

    points_total: int
    points_done: int
    points_failed: int
    status_counts: dict[str, dict[str, int]]
    gamma_opt_range: dict[str, tuple[float, float, float]]
    median_synth_time_s: dict[str, float]
    comparison: CompareSummary | None
    nominal_stable: int
    nominal_pm_range: tuple[float, float, float]
    nominal_no_crossover: int
    nonlinear_rms_range: tuple[float, float, float]
    errors: tuple[str, ...]


def _range(values: Sequence[float]) -> tuple[float, float, float]:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return (math.nan, math.nan, math.nan)
    return (float(v.min()), float(np.median(v)), float(v.max()))


def summarize_sweep(rows: Sequence[Mapping[str, Any]], config: SweepConfig) -> SweepSummary:
    """Summarize stored rows: statuses, γ ranges, LMI/Riccati agreement, nominal robustness, failures."""
    by_point: dict[int, list[Mapping[str, Any]]] = {}
    for r in rows:
        by_point.setdefault(r["point"], []).append(r)
    counts: dict[str, dict[str, int]] = {m: {} for m in config.methods}
    gam: dict[str, list[float]] = {m: [] for m in config.methods}
    times: dict[str, list[float]] = {m: [] for m in config.methods}
    for r in rows:
        m = r["method"]
        counts[m][r["status"]] = counts[m].get(r["status"], 0) + 1
        if r["status"] == "ok":
            gam[m].append(r["gamma_opt"])
        if r["synth_time_s"] is not None:
            times[m].append(r["synth_time_s"])
    comparison = None
    if {"lmi", "riccati"} <= set(config.methods):
        comparison = summarize(dict(r, name=r["point"]) for r in rows)
    first = [rs[0] for rs in by_point.values()]
    pms = [r["nominal_pm_deg"] for r in first if r["nominal_pm_deg"] is not None]
    errors = []
    for p, rs in sorted(by_point.items()):
        if point_failed(rs) and len(errors) < 10:
            msg = next(x for r in rs for x in (r["error"], r["nominal_error"], r["nl_error"]) if x)
            errors.append(f"point {p} (βe = {rs[0]['bulk_modulus']:.4g} Pa, Ctm = {rs[0]['leakage']:.4g}): {msg}")
    return SweepSummary(
        points_total=config.n_points,
        points_done=len(by_point),
        points_failed=sum(point_failed(rs) for rs in by_point.values()),
        status_counts=counts,
        gamma_opt_range={m: _range(v) for m, v in gam.items()},
        median_synth_time_s={m: float(np.median(v)) if v else math.nan for m, v in times.items()},
        comparison=comparison,
        nominal_stable=sum(bool(r["nominal_stable"]) for r in first),
        nominal_pm_range=_range(pms),
        nominal_no_crossover=sum(math.isinf(x) for x in pms),
        nonlinear_rms_range=_range([r["nl_rms_error"] for r in first]),
        errors=tuple(errors),
    )


def _fmt3(t: tuple[float, float, float], fmt: str = ".6g") -> str:
    return " / ".join(format(x, fmt) for x in t)


def write_summary(s: SweepSummary, config: SweepConfig, path: Path, *, nominal: Any = None,
                  heatmaps: Sequence[str] = ()) -> Path:
    """Write the readable ``summary.md`` of a sweep."""
    nb, nl = config.shape
    n_leak = len(config.leakage)

    def _where(point: str) -> str:
        i, j = divmod(int(point), n_leak)
        return f"{point}: βe = {config.bulk_modulus[i]:.4g} Pa, Ctm = {config.leakage[j]:.4g}"

    lines = [
        "# Sweep summary",
        "",
        f"- configuration: `{config.source or '<dict>'}` (hash `{config.hash}`)",
        (f"- grid: {nb} bulk-modulus values × {nl} leakage values = {config.n_points} points; "
        f"βe {min(config.bulk_modulus):.4g}–{max(config.bulk_modulus):.4g} Pa, "
        f"Ctm {min(config.leakage):.4g}–{max(config.leakage):.4g} m³/(s·Pa); base `{config.plant_base}`"),
        (f"- design: methods {', '.join(config.methods)}; weights `{config.weights_name}`; "
        f"backoff {config.backoff}"),
        f"- points done: {s.points_done} of {s.points_total}; points with an error: {s.points_failed}",
        "",
        "## Redesign at each point",
        "",
        "| method | statuses | γ_opt min / median / max (ok) | median synthesis time |",
        "| --- | --- | --- | --- |",
    ]
    for m in config.methods:
        st = ", ".join(f"{k}: {v}" for k, v in sorted(s.status_counts[m].items())) or "—"
        lines.append(f"| {m} | {st} | {_fmt3(s.gamma_opt_range[m])} | "
                     f"{1e3 * s.median_synth_time_s[m]:.2f} ms |")
    c = s.comparison
    if c is not None:
        lines += [
            "",
            "## LMI versus Riccati over the grid",
            "",
            f"- both verified (\"ok\") at {c.n_both_ok} of {c.n_problems} points",
            "- relative γ_opt difference |γ_LMI − γ_Riccati| / γ_Riccati: "
            f"median {c.median_rel_gamma_opt_diff:.3g}, max {c.max_rel_gamma_opt_diff:.3g}"
            + (f" (point {_where(c.worst_problem)})" if c.worst_problem else ""),
            (f"- achieved γ, median relative difference: {c.median_rel_gamma_diff:.3g}; "
            f"LMI γ_opt lower at {c.lmi_below_riccati} points"),
            "- not ok: " + "; ".join(f"{m} at {len(v)} points" for m, v in c.failures.items()),
            (f"- speed: median LMI {1e3 * c.median_time_s['lmi']:.2f} ms, Riccati "
            f"{1e3 * c.median_time_s['riccati']:.2f} ms (ratio Riccati/LMI {c.speed_ratio:.2f})"),
        ]
    if config.nominal_controller:
        lines += ["", "## Nominal controller on every point", ""]
        if nominal is not None:
            lines.append(f"- designed by {nominal.method} at the base parameters: γ_opt {nominal.gamma_opt:.6g}, "
                         f"achieved γ {nominal.gamma:.6g}, order {nominal.controller_order}")
        lines += [
            f"- closed loop stable at {s.nominal_stable} of {s.points_done} points",
            (f"- phase margin min / median / max (finite): {_fmt3(s.nominal_pm_range, '.4g')} deg; "
            f"no gain crossover (infinite margin) at {s.nominal_no_crossover} points"),
        ]
        if config.nonlinear:
            lines.append(f"- nonlinear step of {config.step_amplitude:g} N over {config.t_final:g} s: RMS error "
                         f"min / median / max {_fmt3(s.nonlinear_rms_range, '.4g')} N")
    if heatmaps:
        lines += ["", "## Heatmaps", ""] + [f"![{h}]({h})" for h in heatmaps]
    if s.errors:
        lines += ["", "## Failures (first 10)", ""] + [f"- {e}" for e in s.errors]
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, path)
    return path

