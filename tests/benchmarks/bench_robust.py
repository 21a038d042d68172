"""Benchmark of hinf_lmi.robust on the EHSS box (experiments.studies.robust_box): certificates, synthesis, study.

Plain script (not collected by pytest)::

    PYTHONPATH=. /work/main/.venv/bin/python tests/benchmarks/bench_robust.py [--repeats 3] [--study] [--dense] [--tune]

Prints medians over ``repeats`` of

* the quadratic certificate of a 4th-order controller (the worst-corner Riccati design) over the default box,
  target <= 1 s; the parameter-dependent ones (``pdlf``: Gahinet et al. on the bounding box; ``polytopic``: vertex
  Lyapunov matrices), target <= 5 s; the 50 x 50 (+ corners) grid evaluation that gives the lower bound;
* one robust synthesis (target <= 60 s),

and the default study's numbers: the nominal tuned controller's certified γ_wc (quadratic, PDLF, polytopic) and
grid worst, the worst-corner design's grid worst, the robust γ_wc (piecewise certificate), its grid worst, LB and
γ_wc / LB (requirement <= 1.25, aim 1.1), with the checks robust γ_wc < the nominal controller's certified γ_wc,
< the worst-corner design's grid worst, γ_wc / LB <= 1.25.  ``--study`` also times the whole default study
(experiments/configs/robust_box.toml, ``run`` of ``hinf-lmi robust`` without the files); ``--dense`` runs the
soundness check of ten controllers against the 50 × 50 (+ corners) grid (every certificate issued must be >= the
grid worst; about 1-3 minutes), which the test suite runs on a 12 × 12 grid with three controllers; ``--tune``
runs the default robust weight tuning (the ``[tune]`` table of experiments/configs/robust_box.toml, about 3-5
minutes) and prints the bandwidth found, its certified γ_wc, the margins over the grid and the worst step metrics
(one run, not a median: it is several robust syntheses).
Exit status 1 if a check fails.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import numpy as np

import hinf_lmi
from experiments.models.ehss import linearize, operating_point
from experiments.studies.robust_box import (
    box_grid,
    box_pieces,
    ehss_family,
    load_robust_config,
    study_from_config,
    tune_from_config,
)
from hinf_lmi.robust import certify, certify_union, grid_worst_case, synthesize

TARGETS = {"quadratic": 1.0, "pdlf": 5.0, "polytopic": 5.0, "synthesis": 60.0}


def _median(fn, repeats: int):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--iterations", type=int, default=2)
    ap.add_argument("--maxfev", type=int, default=1500)
    ap.add_argument("--refine", type=int, default=4, help="n of the n x n sub-boxes of the final certificate")
    ap.add_argument("--grid", type=int, default=50)
    ap.add_argument("--heavy-repeats", type=int, default=1, help="repeats of the synthesis and of the study")
    ap.add_argument("--study", action="store_true", help="also time the default study (about 2-3 min)")
    ap.add_argument("--dense", action="store_true", help="soundness of 10 controllers on the 50 x 50 grid")
    ap.add_argument("--tune", action="store_true", help="also run the default robust weight tuning (3-5 min)")
    args = ap.parse_args()
    failures = []
    warnings.filterwarnings("ignore")
    ef = ehss_family()
    fam = ef.family
    corner = (ef.beta_range[0], ef.ctm_range[1])
    K4 = hinf_lmi.hinfsyn(ef.generalized(*corner), 1, 1, method="riccati").K
    print(f"controller order {K4.nstates}; box βe {ef.beta_range} Pa, Ctm {ef.ctm_range} m^3/(s Pa)")
    verts_only = fam.vertices[:0]
    for m in ("quadratic", "pdlf", "polytopic"):
        t, c = _median(lambda m=m: certify(K4, fam, 1, 1, method=m, grid=verts_only), args.repeats)
        flag = "ok" if t <= TARGETS[m] else "OVER TARGET"
        print(f"certify {m:10s} median {t:7.3f} s (target {TARGETS[m]:.0f} s, {flag}): γ_wc = {c.gamma_wc:.6g}")
    _, _, pts = box_grid(ef, args.grid)
    t, ev = _median(lambda: grid_worst_case(K4, fam, 1, 1, pts), args.repeats)
    print(f"grid {args.grid}x{args.grid} (+corners, {len(pts)} pts) median {t:7.3f} s: worst {ev.worst:.6g}")

    # nominal tuned controller (paper plant, tuned weights)
    w = ef.weights
    G0 = linearize(ef.params, *operating_point(ef.params))
    nominal = hinf_lmi.mixsyn(G0, w["W1"], w["W2"], w["W3"])
    print(f"\nnominal tuned controller: γ at the paper plant {nominal.gamma:.6g}")
    for m in ("quadratic", "pdlf", "polytopic"):
        c = certify(nominal.K, fam, 1, 1, method=m, grid=pts)
        print(f"  {m:10s} {c.status:14s} γ_wc = {c.gamma_wc:.6g}  grid worst = {c.grid_worst:.6g}  "
              f"conservatism = {c.conservatism:.4g}  ({c.timings['total']:.2f} s)")
    wgrid = grid_worst_case(K4, fam, 1, 1, pts)
    print(f"worst-corner design {corner}: grid worst {wgrid.worst:.6g}")

    # robust synthesis
    pcs = box_pieces(ef, 2)
    t_syn, rd = _median(lambda: synthesize(fam, 1, 1, K0=K4, iterations=args.iterations, maxfev=args.maxfev,
                                           pieces=pcs, grid=3, lb_grid=box_grid(ef, 5)[2],
                                           final_methods=("polytopic",)), args.heavy_repeats)
    flag = "ok" if t_syn <= TARGETS["synthesis"] else "OVER TARGET"
    print(f"\nsynthesize median of {args.heavy_repeats} {t_syn:7.2f} s (target {TARGETS['synthesis']:.0f} s, "
          f"{flag}); history {rd.history}")
    rgrid = grid_worst_case(rd.K, fam, 1, 1, pts)
    t0 = time.perf_counter()
    u3 = certify_union(rd.K, box_pieces(ef, args.refine), 1, 1, method="polytopic", grid=3)
    t_ref = time.perf_counter() - t0
    gwc = min(rd.gamma_wc, u3.gamma_wc)
    print(f"robust: γ_wc (2x2 pieces) = {rd.gamma_wc:.6g}, ({args.refine}x{args.refine} pieces, {t_ref:.1f} s) = "
          f"{u3.gamma_wc:.6g}, grid worst = {rgrid.worst:.6g}, LB = {rd.lower_bound:.6g}")
    print(f"  γ_wc / LB = {gwc / rd.lower_bound:.4f} (requirement <= 1.25, aim 1.1); "
          f"γ_wc / grid worst = {gwc / rgrid.worst:.4f}")
    nq = certify(nominal.K, fam, 1, 1, method="polytopic", grid=verts_only)
    checks = {f"robust γ_wc < nominal certified γ_wc ({nq.gamma_wc:.6g})": gwc < nq.gamma_wc,
              f"robust γ_wc < worst-corner design's grid worst ({wgrid.worst:.6g})": gwc < wgrid.worst,
              f"γ_wc / LB = {gwc / rd.lower_bound:.4f} <= 1.25": gwc / rd.lower_bound <= 1.25}
    for text, ok in checks.items():
        print(f"  check {text}: {'ok' if ok else 'FAILED'}")
        if not ok:
            failures.append(text)
    if args.dense:
        failures += _dense(ef, pts)
    if args.study:
        cfg = load_robust_config(ROOT / "experiments" / "configs" / "robust_box.toml")
        t_study, r = _median(lambda: study_from_config(cfg), args.heavy_repeats)
        print(f"\ndefault study median of {args.heavy_repeats} {t_study:.1f} s (target 180 s): "
              f"γ_wc = {r.gamma_wc:.6g}, grid worst "
              f"{r.robust_grid_worst:.6g}, LB = {r.robust.lower_bound:.6g}, γ_wc / LB = "
              f"{r.gamma_wc / r.robust.lower_bound:.4f}")
        print("  stages: " + ", ".join(f"{k} {v:.1f} s" for k, v in r.timings.items()))
    if args.tune:
        failures += _tune()
    print("\nall checks passed" if not failures else f"\nFAILED: {failures}")
    return 1 if failures else 0


#: The ten box-stabilising controllers of the soundness check (also run by the test suite): Riccati designs at
#: these (βe, Ctm) points of the default box with these backoffs.
SOUNDNESS_DESIGNS = (((0.2e9, 1e-12), 1.01), ((0.2e9, 1e-12), 1.2), ((0.2e9, 1e-12), 2.0), ((0.2e9, 1e-14), 1.01),
                     ((2e9, 1e-12), 1.01), ((2e9, 1e-12), 1.5), ((5e8, 1e-13), 1.01), ((5e8, 3e-13), 1.3),
                     ((1e9, 5e-13), 1.01), ((0.3e9, 6e-13), 1.1))


def _dense(ef, pts) -> list[str]:
    """Every certificate issued for ten box-stabilising controllers is >= their worst case on the dense grid."""
    certified = {"quadratic": 0, "polytopic": 0}
    bad = []
    t0 = time.perf_counter()
    for (b, c), backoff in SOUNDNESS_DESIGNS:
        K = hinf_lmi.hinfsyn(ef.generalized(b, c), 1, 1, method="riccati", backoff=backoff).K
        ev = grid_worst_case(K, ef.family, 1, 1, pts)
        if not np.isfinite(ev.worst):
            continue
        for m in certified:
            cert = certify(K, ef.family, 1, 1, method=m, grid=ef.family.vertices[:0])
            if cert.certified:
                certified[m] += 1
                if cert.gamma_wc < ev.worst * (1 - 1e-9):
                    bad.append(f"{m} certificate {cert.gamma_wc:.9g} below the grid worst {ev.worst:.9g}")
    # measured 7 of 10 polytopic and 2 of 10 quadratic certificates
    if certified["polytopic"] < 6 or certified["quadratic"] < 1:
        bad.append(f"dense soundness check nearly vacuous: {certified}")
    print(f"\ndense soundness ({len(pts)} points, 10 controllers, {time.perf_counter() - t0:.0f} s): certified "
          f"{certified}, {'every certificate >= the grid worst' if not bad else bad}")
    return bad


def _tune() -> list[str]:
    """The default robust weight tuning: bandwidth found, certified γ_wc, margins and steps; every candidate."""
    cfg = load_robust_config(ROOT / "experiments" / "configs" / "robust_box.toml")
    t0 = time.perf_counter()
    t = tune_from_config(cfg)
    dt = time.perf_counter() - t0
    ok = [s for s in t.steps if "error" not in s]
    print(f"\nrobust weight tuning ({len(t.candidates)} candidates, {dt:.0f} s): feasible = {t.feasible}; scale "
          f"{t.scale:.4g}, W1 crossover {t.w1_crossover:.4g} rad/s, certified γ_wc = {t.gamma_wc:.6g} (LB "
          f"{t.lower_bound:.4g}), min GM {t.gm_min_db:.3g} dB, min PM {t.pm_min_deg:.3g}° "
          f"({cfg.tune.margin_n}x{cfg.tune.margin_n} grid), closed-loop bandwidth >= {t.bandwidth_min:.3g} rad/s; "
          f"steps: max overshoot {max(s['overshoot'] for s in ok):.3g} %, max |final error| "
          f"{max(abs(s['steady_state_error']) for s in ok):.3g} N")
    for c in t.candidates:
        print(f"  s = {c['scale']:.4g}: LB {c.get('lower_bound', float('nan')):.4g}, γ_wc "
              f"{c.get('gamma_wc', float('inf')):.4g}, {c.get('time_s', float('nan')):.0f} s: "
              f"{'; '.join(c['reasons']) or 'meets the spec'}")
    print(f"  {t.message}")
    # whenever a candidate passed the robust part, the chosen one must be certified below gamma_max
    if any(c["robust_ok"] for c in t.candidates) and not t.gamma_wc <= cfg.tune.gamma_max:
        return [f"tuning chose an uncertified candidate (γ_wc = {t.gamma_wc:.6g})"]
    return []


if __name__ == "__main__":
    raise SystemExit(main())
