"""Output of a paper reproduction: figures (PNG + PDF), ``REPORT.md`` and ``metrics.json``.

Everything here is I/O on a :class:`experiments.studies.reproduction.ReproductionResult` (the seed paper's
Sec. 5 Figs. 7-14, its Sec. 4.4 sensitivity picture, and the claim-by-claim comparison).  Every
number written into ``REPORT.md`` is read from :meth:`ReproductionResult.to_dict` (the same dict that
is dumped to ``metrics.json``); none is typed in.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from experiments.studies.reproduction import CONTROLLER_LABELS, CONTROLLERS, ReproductionResult
from hinf_lmi.errors import InputError, OutputError
from weights.plots import plot_sigma, plot_weights

__all__ = [
    "FIGURES",
    "figure_names",
    "make_figures",
    "render_report",
    "write_figures",
    "write_report",
]

#: Figure stems written by :func:`write_figures` (each as .png and .pdf).
FIGURES = (
    "fig07_step_lti", "fig08_sawtooth_lti", "fig09_sine_lti", "fig10_step_nonlinear",
    "fig11_sawtooth_nonlinear", "fig12_sine_nonlinear", "fig13_square_disturbance",
    "fig14_sine_disturbance", "sigma_published", "sigma_tuned", "weights", "lmi_vs_riccati",
)
_STYLE = {"published": {"color": "tab:red", "ls": "-"}, "tuned": {"color": "tab:blue", "ls": "-"},
          "pid": {"color": "tab:green", "ls": "--"}}
_DPI = 100  # the standards cap committed PNGs at 100 dpi


def figure_names(result: ReproductionResult) -> tuple[str, ...]:
    """The figure stems this result can draw (``sigma_tuned`` needs the tuned design)."""
    return tuple(f for f in FIGURES if f != "sigma_tuned" or "tuned" in result.cases)


# ---------------------------------------------------------------------------------- figures


#: Unit of the valve command u of the paper's plant (Eq. 11; see experiments.models.ehss.EHSSParams.paper_calibrated:
#: one unit moves the spool 1.27e-14 m, about 0.13 nV on a 0.1 mm/V valve driver).
U_UNIT = "Eq. 11 units, ≈0.13 nV"


def _time_figure(result: ReproductionResult, key: str) -> Figure:
    s = result.scenario(key)
    step = s.reference.kind == "step"
    # a step figure also shows the valve command u(t): what the controller asks of the valve
    fig = Figure(figsize=(8.4, 6.6 if step else 5.2))
    ratios = [3, 1.4, 1.6] if step else [3, 1.4]
    axes = fig.subplots(len(ratios), 1, sharex=True, gridspec_kw={"height_ratios": ratios})
    ax, axe = axes[0], axes[1]
    axu = axes[2] if step else None
    ref_drawn = False
    for c in CONTROLLERS:
        res = result.runs.get((key, c))
        if res is None:
            continue
        if not ref_drawn:
            ax.plot(res.t, res.r, color="k", lw=1.0, ls=":", label="reference")
            ref_drawn = True
        ax.plot(res.t, res.F, lw=1.4, label=CONTROLLER_LABELS[c], **_STYLE[c])
        axe.plot(res.t, res.r - res.F, lw=1.2, **_STYLE[c])
        if axu is not None:  # |u| on a log axis: the published and tuned commands differ by 1e6
            axu.semilogy(res.t, np.maximum(np.abs(res.u), 1e-12), lw=1.2, **_STYLE[c])
    for c in CONTROLLERS:
        if (key, c) in result.errors:
            ax.plot([], [], " ", label=f"{CONTROLLER_LABELS[c]}: failed")
    if s.disturbance is not None:
        for a in axes:
            a.axvline(s.disturbance.state_time, color="0.5", lw=0.8, ls="-.")
        ax.plot([], [], color="0.5", lw=0.8, ls="-.", label="disturbance on")
    ax.set_ylabel("Force F (N)")
    axe.set_ylabel("Error r − F (N)")
    if axu is not None:
        axu.set_ylabel(f"Valve command |u|\n({U_UNIT})", fontsize=8)
        umax = max((float(np.max(np.abs(r.u))) for (k, _c), r in result.runs.items() if k == key), default=1.0)
        axu.set_ylim(bottom=max(umax * 1e-9, 1e-12))  # u(0) = 0 would stretch the log axis to the floor
    axes[-1].set_xlabel("Time (s)")
    ax.set_title(f"Reproduction of paper {s.figure}: {s.title}", fontsize=10)
    for a in axes:
        a.grid(True, alpha=0.3)
    # outside the axes, right: inside, it covered the curves of the sawtooth and square-wave figures
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    return fig


def _sigma_figure(result: ReproductionResult, name: str) -> Figure:
    c = result.cases[name]
    w = c.weights
    title = ("Published weights (paper Sec. 4.4)" if name == "published" else "Tuned weights")
    fig = plot_sigma(result.plant, c.K, w["W1"], w["W2"], w["W3"], gamma=float(c.design.gamma),
                     title=f"{title}: σ(S), σ(KS), σ(T) against γ/|W|, γ = {c.design.gamma:.4g}")
    fig.set_size_inches(11.0, 4.0)
    ks = fig.axes[1]
    ks.set_ylabel(f"|K S| (dB of u per N; u in {U_UNIT})", fontsize=8)
    return fig


def _weights_figure(result: ReproductionResult) -> Figure:
    fig = Figure(figsize=(7.0, 4.4))
    ax = fig.add_subplot(1, 1, 1)
    ws: dict[str, Any] = {}
    for name, tag in (("published", "published"), ("tuned", "tuned")):
        if name in result.cases:
            for k, v in result.cases[name].weights.items():
                if v is not None:
                    ws[f"{k} {tag}"] = v
    plot_weights(ws, ax=ax)
    colors = {"W1": "tab:blue", "W2": "tab:orange", "W3": "tab:green"}
    for line in ax.get_lines():
        lab = line.get_label()
        line.set_color(colors.get(lab.split()[0], "k"))
        if "tuned" in lab:
            line.set_linestyle("--")
    ax.legend(fontsize=8, ncol=2)
    ax.set_title("Weight magnitudes: published (solid) and tuned (dashed)")
    fig.tight_layout()
    return fig


def _lmi_riccati_figure(result: ReproductionResult, data: dict) -> Figure:
    a, b = result.cases["published"], result.cases["published_riccati"]
    lv = data["lmi_vs_riccati"]
    w = np.logspace(-4, 5, 600)
    fig = Figure(figsize=(7.0, 5.6))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for c, style in ((a, {"color": "tab:red"}), (b, {"color": "tab:purple", "ls": "--"})):
        resp = np.asarray(c.K(1j * w)).reshape(-1)
        lab = f"{c.label}: γ_opt = {c.design.gamma_opt:.6f}"
        ax1.semilogx(w, 20 * np.log10(np.abs(resp)), label=lab, **style)
        ax2.semilogx(w, np.degrees(np.unwrap(np.angle(resp))), **style)
    ax1.set_ylabel("|K(jω)| (dB)")
    ax2.set_ylabel("∠K(jω) (deg)")
    ax2.set_xlabel("Frequency (rad/s)")
    rel = lv["controller_difference_hinf"]["rel"]
    ax1.set_title("Published problem: LMI vs Riccati controllers\n"
                  f"relative γ_opt difference {lv['relative_difference']:.2e}; achieved γ "
                  f"{lv['gamma_lmi']:.5f} (LMI), {lv['gamma_riccati']:.5f} (Riccati)\n"
                  f"‖K_lmi − K_ric‖∞/‖K_ric‖∞ = {_fmt(rel, '.2e')}", fontsize=9)
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    fig.tight_layout()
    return fig


def make_figures(result: ReproductionResult) -> dict[str, Figure]:
    """Build every figure (not registered with pyplot) by stem; no files written."""
    data = result.to_dict()
    figs: dict[str, Figure] = {}
    for key in FIGURES[:8]:
        figs[key] = _time_figure(result, key)
    figs["sigma_published"] = _sigma_figure(result, "published")
    if "tuned" in result.cases:
        figs["sigma_tuned"] = _sigma_figure(result, "tuned")
    figs["weights"] = _weights_figure(result)
    figs["lmi_vs_riccati"] = _lmi_riccati_figure(result, data)
    return figs


def write_figures(result: ReproductionResult, out_dir: str | os.PathLike, *,
                  progress: Callable[[str], None] | None = None) -> list[Path]:
    """Write every figure as ``<stem>.png`` and ``<stem>.pdf`` into ``out_dir``; return the paths."""
    say = progress or (lambda _m: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: list[Path] = []
    for stem in figure_names(result):
        fig = _build_one(result, stem)
        for ext in ("png", "pdf"):
            p = out / f"{stem}.{ext}"
            # no creation date in the files: regenerating unchanged figures leaves them byte-identical
            meta = {"CreationDate": None} if ext == "pdf" else {"Software": None}
            with _writing(p):
                fig.savefig(p, dpi=_DPI, metadata=meta)
            paths.append(p)
        say(f"wrote {stem}.png/.pdf")
    return paths


def _build_one(result: ReproductionResult, stem: str) -> Figure:
    if stem in FIGURES[:8]:
        return _time_figure(result, stem)
    if stem == "sigma_published":
        return _sigma_figure(result, "published")
    if stem == "sigma_tuned":
        return _sigma_figure(result, "tuned")
    if stem == "weights":
        return _weights_figure(result)
    if stem == "lmi_vs_riccati":
        return _lmi_riccati_figure(result, result.to_dict())
    raise InputError(f"unknown figure {stem!r}; use one of {FIGURES}")


# ---------------------------------------------------------------------------------- report


def _fmt(v: Any, spec: str = ".4g") -> str:
    if v is None:
        return "—"
    if isinstance(v, str):
        return "∞" if v == "inf" else ("−∞" if v == "-inf" else v)
    if isinstance(v, bool):
        return "yes" if v else "no"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isinf(f):
        return "∞" if f > 0 else "−∞"
    if math.isnan(f):
        return "—"
    return format(f, spec)


def _num(v: Any) -> float:
    if v is None:
        return float("nan")
    if v == "inf":
        return float("inf")
    if v == "-inf":
        return float("-inf")
    return float(v)


def _verdict(ok: bool) -> str:
    return "holds" if ok else "**does not hold**"


def _tf_text(w: dict | None) -> str:
    """A transfer function {"num", "den"} as text, e.g. ``2.522/(s + 0.23)``."""
    if w is None:
        return "—"

    def poly(c: list) -> str:
        n = len(c) - 1
        terms = []
        for i, a in enumerate(c):
            p = n - i
            if a == 0:
                continue
            s = "s" if p == 1 else (f"s^{p}" if p > 1 else "")
            coef = "" if (a == 1 and s) else _fmt(a, ".4g")
            terms.append(f"{coef}{s}" if coef else s)
        return " + ".join(terms) or "0"

    num, den = poly(w["num"]), poly(w["den"])
    wrap = (lambda t: f"({t})" if "+" in t else t)
    return wrap(num) if den == "1" else f"{wrap(num)}/{wrap(den)}"


def _design_section(d: dict, name: str, heading: str) -> list[str]:
    c = d["controllers"][name]
    gm, pm = _num(c["gm_db"]), _num(c["pm_deg"])
    g = _num(c["gamma"])
    sp = d["spec"]
    lines = [f"### {heading}", "",
             "| Paper claim | Measured | Verdict |", "|---|---|---|",
             (f"| ‖[W1 S; W2 KS; W3 T]‖∞ ≤ {_fmt(d['paper_gamma_claim'])} (Sec. 4.4) | "
             f"γ_opt = {_fmt(c['gamma_opt'], '.6f')}, achieved γ = {_fmt(c['gamma'], '.6f')} "
             f"(status {c['status']}) | {_verdict(g <= d['paper_gamma_claim'])} |"),
             f"| \"desirable gain and phase margin\" (abstract) | GM = {_fmt(c['gm_db'])} dB, "
             f"PM = {_fmt(c['pm_deg'])}°, disk margin α = {_fmt(c['disk_margin'])} | "
             + ("**vacuous**: no gain crossover, so no phase margin exists |" if not c["gain_crossovers"]
                else f"{_verdict(gm >= sp['gm_min_db'] and pm >= sp['pm_min_deg'])} "
                     f"(GM ≥ {_fmt(sp['gm_min_db'])} dB and PM ≥ {_fmt(sp['pm_min_deg'])}° needed) |"),
             (f"| fast tracking needs a crossover | gain crossover "
             f"{_fmt(c['wc_gain'])} rad/s, max \\|L(jω)\\| = {_fmt(c['loop_gain_max'])}, "
             f"bandwidth of T = {_fmt(c['bandwidth'])} rad/s | "
             f"{_verdict(bool(c['gain_crossovers']))} |"),
             (f"| tracks a constant reference | \\|S(0)\\| = {_fmt(c['S0'], '.4g')} "
             f"(fraction of a step left as error) | {_verdict(_num(c['S0']) <= sp['s0_max'])} "
             f"(≤ {_fmt(sp['s0_max'])} needed) |"),
             f"| control effort (not claimed) | ‖KS‖∞ = {_fmt(c['ks_peak'], '.4g')} units of u per N | — |",
             (f"| stable closed loop | {_fmt(c['stable'])}, ‖S‖∞ = {_fmt(c['peak_S'])}, "
             f"‖T‖∞ = {_fmt(c['peak_T'])} | {_verdict(bool(c['stable']))} |"), ""]
    return lines


def _tracking_table(d: dict) -> list[str]:
    lines = [("| Figure | Scenario | Controller | RMS error (N) | rel. RMS | IAE (N·s) | "
             "Overshoot (%) | Settling 2 % (s) | Steady-state error (N) | peak \\|u\\| |"),
             "|---|---|---|---|---|---|---|---|---|---|"]
    for s in d["simulations"].values():
        if not s["figure"]:
            continue
        for c in CONTROLLERS:
            m = s["controllers"].get(c)
            if m is None:
                continue
            if "error" in m:
                lines.append(f"| {s['figure']} | {s['title']} | {CONTROLLER_LABELS[c]} | "
                             f"failed: {m['error']} | | | | | | |")
                continue
            lines.append(
                f"| {s['figure']} | {s['title']} | {CONTROLLER_LABELS[c]} | {_fmt(m['rms_error'])} | "
                f"{_fmt(m['relative_rms_error'], '.3f')} | {_fmt(m['iae'])} | {_fmt(m['overshoot'], '.3g')} | "
                f"{_fmt(m['settling_time'], '.3g')} | {_fmt(m['steady_state_error'])} | "
                f"{_fmt(m['peak_u'], '.3g')} |")
    lines.append("")
    lines.append("Steady-state error: r_final − F(T) for steps; RMS error over the last period for "
                 "periodic references.")
    return lines


def render_report(result: ReproductionResult, figures: list[str] | tuple[str, ...] = ()) -> str:
    """The text of ``REPORT.md``; every number comes from ``result.to_dict()``."""
    d = result.to_dict()
    pub = d["controllers"]["published"]
    ric = d["controllers"]["published_riccati"]
    ev = d["inconsistencies"]
    lv = d["lmi_vs_riccati"]
    amp = d["force_amplitude_N"]
    L: list[str] = ["# Reproduction of the seed paper (Eq. 11 plant, Sec. 4.4 weights, Figs. 7–14)", ""]
    if d["quick"]:
        L += ["> **Quick run** (`--quick`): shorter horizons; numbers differ from the full run.", ""]
    L += [("Generated by `hinf-lmi reproduce`. Every number below is computed in the same run "
          "as the figures and is also in `metrics.json`."), ""]
    # ---- summary
    w = ev.get("weights", {})
    L += ["## Summary", "",
          (f"* The published design (paper weights on Eq. 11) has optimal γ = "
          f"{_fmt(pub['gamma_opt'], '.6f')} (LMI) / {_fmt(ric['gamma_opt'], '.6f')} (Riccati), "
          f"not ≤ {_fmt(d['paper_gamma_claim'])} as the paper states."),
          (f"* That controller barely acts: \\|S(0)\\| = {_fmt(pub['S0'], '.4f')}, the loop gain never "
          f"exceeds {_fmt(pub['loop_gain_max'], '.3g')}, so there is no gain crossover and "
          f"{_fmt(100 * _num(pub['S0']), '.3g')} % of a constant reference remains as error."),
          ]
    if "tuned" in d["controllers"]:
        t = d["controllers"]["tuned"]
        L.append(f"* The tuned weights on the same plant give γ = {_fmt(t['gamma'], '.4f')}, "
                 f"GM = {_fmt(t['gm_db'], '.3g')} dB, PM = {_fmt(t['pm_deg'], '.3g')}°, crossover "
                 f"{_fmt(t['wc_gain'], '.3g')} rad/s, \\|S(0)\\| = {_fmt(t['S0'], '.3g')}.")
    if "pid" in d["controllers"]:
        p = d["controllers"]["pid"]
        L.append(f"* The PID baseline: GM = {_fmt(p['gm_db'], '.3g')} dB, PM = "
                 f"{_fmt(p['pm_deg'], '.3g')}°, crossover {_fmt(p['wc_gain'], '.3g')} rad/s.")
    L.append(f"* All references have amplitude {_fmt(amp)} N. The Sec. 5.3 disturbance (the paper "
             "gives no formula) is d = κ F / G(0) added to the valve command, κ = "
             f"{_fmt(d['simulations']['fig13_square_disturbance']['disturbance']['fraction'])}, "
             f"switched on at t = "
             f"{_fmt(d['simulations']['fig13_square_disturbance']['disturbance']['state_time'])} s.")
    L.append("* u is in the units of the paper's Eq. 11 (one unit moves the spool "
             f"{_fmt(ev['constants']['paper_calibrated_valve_gain_m_per_u'], '.3g')} m, see "
             "`EHSSParams.paper_calibrated`), which is why peak \\|u\\| values below are large.")
    L.append("")
    # ---- claims
    L += ["## Paper claims against measurements", ""]
    L += _design_section(d, "published", "Published design (paper weights, LMI)")
    if "tuned" in d["controllers"]:
        L += _design_section(d, "tuned", "Tuned design (weights from `weights.tune`, LMI)")
    if "pid" in d["controllers"]:
        p = d["controllers"]["pid"]
        L += ["### PID baseline", "",
              (f"GM = {_fmt(p['gm_db'])} dB, PM = {_fmt(p['pm_deg'])}°, crossover "
              f"{_fmt(p['wc_gain'])} rad/s, bandwidth {_fmt(p['bandwidth'])} rad/s, "
              f"\\|S(0)\\| = {_fmt(p['S0'], '.3g')}, ‖S‖∞ = {_fmt(p['peak_S'])}."), ""]
        if p.get("tuning"):
            L.append("Tuning result: " + ", ".join(f"{k} = {_fmt(v)}" for k, v in p["tuning"].items()))
            L.append("")
    L += ["### LMI against Riccati (published problem)", "",
          (f"γ_opt: LMI {_fmt(lv['gamma_opt_lmi'], '.8f')}, Riccati {_fmt(lv['gamma_opt_riccati'], '.8f')} "
          f"(relative difference {_fmt(lv['relative_difference'], '.2e')}); achieved γ: LMI "
          f"{_fmt(lv['gamma_lmi'], '.6f')}, Riccati {_fmt(lv['gamma_riccati'], '.6f')}; "
          f"‖K_lmi − K_ric‖∞ / ‖K_ric‖∞ = {_fmt(lv['controller_difference_hinf']['rel'], '.2e')}. "
          "The two methods agree on γ_opt; their controllers differ because a suboptimal H∞ "
          "controller (designed for 1.01 γ_opt) is not unique — both are verified."), ""]
    # ---- tracking
    L += [("### Tracking (paper Sec. 5: \"fast tracking of step changes, with little or no "
          "overshoot\")"), ""]
    L += _tracking_table(d)
    L.append("")
    # ---- disturbance
    L += ["### Disturbance rejection (paper Sec. 5.3: \"robust in the presence of disturbance\")", "",
          ("| Figure | Controller | RMS error with disturbance (N) | without (N) | increase (N) | ratio | "
          "max \\|F_with − F_without\\| (N) | peak \\|d\\| (units of u) |"),
          "|---|---|---|---|---|---|---|---|"]
    for key, row in d["disturbance_rejection"].items():
        fig = d["simulations"][key]["figure"]
        for c, v in row.items():
            L.append(f"| {fig} | {CONTROLLER_LABELS[c]} | {_fmt(v['rms_with'])} | "
                     f"{_fmt(v['rms_without'])} | {_fmt(v['rms_increase'])} | {_fmt(v['ratio'], '.4f')} | "
                     f"{_fmt(v['max_force_deviation'], '.3g')} | {_fmt(v['peak_d'], '.3g')} |")
    L.append("")
    # ---- hinf vs pid
    if d["hinf_over_pid_rms"]:
        L += ["### H∞ against PID (paper: \"the performance of H∞ controller is dominant\")", "",
              "RMS tracking error of each H∞ design divided by the PID's (< 1: H∞ better).", "",
              "| Scenario | published / PID | tuned / PID |", "|---|---|---|"]
        for key, row in d["hinf_over_pid_rms"].items():
            s = d["simulations"][key]
            name = f"{s['figure']}: {s['title']}" if s["figure"] else s["title"]
            L.append(f"| {name} | {_fmt(row.get('published'), '.4g')} | "
                     f"{_fmt(row.get('tuned'), '.4g')} |")
        L.append("")
        for c in ("published", "tuned"):
            vals = [row[c] for row in d["hinf_over_pid_rms"].values() if row.get(c) is not None]
            if vals:
                better = sum(1 for v in vals if v < 1.0)
                L.append(f"* {CONTROLLER_LABELS[c]}: lower RMS error than the PID in {better} of "
                         f"{len(vals)} scenarios (ratio {_fmt(min(vals), '.3g')} to "
                         f"{_fmt(max(vals), '.3g')}).")
        L.append("")
    # ---- inconsistencies
    c = ev["constants"]
    o = ev["output_matrix"]
    L += ["## Inconsistencies of the seed", "",
          "### Nonphysical flow constants", "",
          (f"* The paper prints α = 4A βe/Vt = {_fmt(c['paper_alpha'])} Pa/m; the physical value "
          f"(Alleyne & Hedrick) is {_fmt(c['physical_alpha'])} Pa/m, "
          f"{_fmt(c['alpha_ratio_physical_over_paper'], '.3g')}"
          f" times larger. With the same βe and A, the paper's α implies a volume Vt = "
          f"{_fmt(c['implied_Vt_m3'], '.3g')} m³ (physical: {_fmt(c['physical_Vt_m3'], '.3g')} m³)."),
          (f"* It prints β = 4 Ctm βe/Vt = {_fmt(c['paper_beta'])} 1/s, a pressure time constant of "
          f"{_fmt(c['paper_beta_time_constant_s'], '.3g')} s; the physical β is "
          f"{_fmt(c['physical_beta'])} 1/s. Together with its α it implies a leakage Ctm = "
          f"{_fmt(c['implied_Ctm_m3_per_s_Pa'], '.3g')} m³/(s·Pa) (physical: "
          f"{_fmt(c['physical_Ctm_m3_per_s_Pa'], '.3g')}). Its own Eq. 11 has a slow pole at "
          f"{_fmt(c['eq11_slow_pole'], '.5g')} 1/s, {_fmt(c['beta_over_eq11_slow_pole'], '.3g')} times smaller "
          f"than that β; the paper-calibrated model needs β = {_fmt(c['paper_calibrated_beta'], '.5g')} 1/s."),
          "",
          "### The output matrix y = [1 0 1 0] x", "",
          (f"At a steady {_fmt(o['force_N'])} N on the physical (mass-load) model, x1 = "
          f"{_fmt(o['x1_position_m'], '.4g')} m and x3 = {_fmt(o['x3_pressure_Pa'], '.4g')} Pa: the paper's "
          "y = x1 + x3 = "
          f"{_fmt(o['paper_y_value'], '.6g')} adds metres to pascals (the pressure term is "
          f"{_fmt(o['pressure_over_position_term'], '.3g')} times the position term) and is "
          f"{_fmt(o['paper_y_over_force'], '.4g')} times the force F = A x3 = {_fmt(o['true_force_N'], '.6g')} N. "
          "The models here use y = F = A x3."), "",
          ]
    if w:
        L += ["### The published weights cannot reach crossover", "",
              (f"* W1(0) = {_fmt(w['W1_dc'])}, so a controller achieving γ has \\|S(0)\\| ≤ γ/W1(0): "
              f"{_fmt(w['S0_bound'], '.4f')} for the delivered one (γ = {_fmt(w['gamma_achieved'], '.4f')}; measured "
              f"\\|S(0)\\| = {_fmt(w['S0_measured'], '.4f')}), {_fmt(w['S0_bound_optimum'], '.4f')} at the optimum. "
              "With γ ≈ 5 the performance weight asks for almost nothing."),
              (f"* The delivered controller is designed at 1.01·γ_opt and is one of many in that suboptimal set; the "
              f"controller at {_fmt(w['near_optimal_backoff'], '.4f')}·γ_opt (status {w['near_optimal_status']}) has "
              f"\\|S(0)\\| = {_fmt(w['S0_near_optimal'], '.4f')} and a loop gain of at most "
              f"{_fmt(w['loop_gain_max_near_optimal'], '.3g')}."),
              (f"* W2 = {_fmt(w['W2'])} bounds \\|KS\\| ≤ γ/W2 = {_fmt(w['KS_bound'], '.4g')}, while the plant's DC "
              f"gain is only {_fmt(w['plant_dc_gain'], '.4g')} N per unit of u; the loop gain reaches at most "
              f"{_fmt(w['loop_gain_max'], '.3g')} (crossover found: {_fmt(w['has_gain_crossover'])})."),
              (f"* W3 = {_tf_text(d['controllers']['published']['weights']['W3'])} is low-pass "
               f"(\\|W3(0)\\| = {_fmt(w['W3_dc'], '.4g')}, \\|W3(∞)\\| = "
              f"{_fmt(w['W3_hf_gain'])}): a weight on T must grow at high frequency to bound T there."), ""]
    # ---- figures
    if figures:
        L += ["## Figures", ""]
        for stem in figures:
            L.append(f"* [`{stem}`]({stem}.png) ([pdf]({stem}.pdf))")
        L.append("")
        L.append("![Step response on the nonlinear model](fig10_step_nonlinear.png)")
        L.append("")
    L += ["## Run", "",
          "Wall times of the run (which change from run to run and machine to machine) are written to "
          "`timings.json` beside this report, not into it.", ""]
    return "\n".join(L)


def write_report(result: ReproductionResult, out_dir: str | os.PathLike, *, figures: bool = True,
                 progress: Callable[[str], None] | None = None) -> Path:
    """Write the figures, ``metrics.json``, ``REPORT.md`` and ``timings.json`` into ``out_dir``; return the
    report path.

    ``metrics.json`` and ``REPORT.md`` hold computed numbers only, so that a second run writes them
    byte-identical; the run's wall times go to ``timings.json`` (not committed).

    Raises
    ------
    OutputError
        If ``out_dir`` cannot be created or a file cannot be written (a full disk, no permission), naming the
        file.
    """
    say = progress or (lambda _m: None)
    out = Path(out_dir)
    with _writing(out):
        out.mkdir(parents=True, exist_ok=True)
    stems: tuple[str, ...] = ()
    if figures:
        write_figures(result, out, progress=say)
        stems = figure_names(result)
    for name, text in (("metrics.json", json.dumps(result.to_dict(), indent=2) + "\n"),
                       ("REPORT.md", render_report(result, stems) + further_studies(out)),
                       ("timings.json", json.dumps(result.timings_dict(), indent=2) + "\n")):
        with _writing(out / name):
            (out / name).write_text(text)
        say(f"wrote {name}")
    return out / "REPORT.md"


@contextlib.contextmanager
def _writing(path: Path):
    """Turn a failed write of ``path`` (OSError, or zlib.error from the PNG encoder) into one OutputError."""
    try:
        yield
    except (OSError, zlib.error) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise OutputError(f"cannot write {path}: {reason}; free disk space or choose another --out") from None


#: The studies whose summaries ``REPORT.md`` includes when their output is present beside it: (directory under
#: the report's folder, the command that writes it).
FURTHER_STUDIES = (
    ("pid_vs_hinf", "pid-vs-hinf"),
    ("robust_box", "robust --tune"),
    ("pole_region", "pole-region"),
    ("sampling", "sampling"),
)


def _included(text: str, folder: str) -> str:
    """A study's ``summary.md`` as a section of ``REPORT.md``: its headings shifted so that the first level is
    ``##``, and its relative links pointed into its folder."""
    import re

    lines = text.strip().splitlines()
    levels = [len(m.group(1)) for m in (re.match(r"^(#+) ", ln) for ln in lines) if m]
    shift = 2 - min(levels) if levels else 0
    out = []
    for ln in lines:
        m = re.match(r"^(#+) ", ln)
        if m:
            ln = "#" * max(1, len(m.group(1)) + shift) + ln[len(m.group(1)):]
        out.append(re.sub(r"\]\((?!https?:|/|#)([^)]+)\)", lambda mm: f"]({folder}/{mm.group(1)})", ln))
    return "\n".join(out)


def further_studies(out_dir: str | os.PathLike) -> str:
    """The sections of ``REPORT.md`` taken from the studies' own summaries (each written, from its results, by its
    command into ``out_dir/<study>/summary.md``); empty when none is present."""
    parts = []
    for folder, command in FURTHER_STUDIES:
        summary = Path(out_dir) / folder / "summary.md"
        if summary.is_file():
            parts.append(f"*From `hinf-lmi {command} --config experiments/configs/{folder}.toml --out "
                         f"paper_figures/{folder}`; its files are in [{folder}/]({folder}/).*\n\n"
                         + _included(summary.read_text(), folder))
    if not parts:
        return ""
    return "\n\n# Further studies\n\n" + "\n\n".join(parts) + "\n"
