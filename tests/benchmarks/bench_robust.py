"""Benchmark of hinf_lmi.robust on the EHSS box (experiments.robust_box): certificate times, synthesis, study numbers.

Plain script (not collected by pytest)::

    PYTHONPATH=. /work/main/.venv/bin/python tests/benchmarks/bench_robust.py [--repeats 3] [--iterations 3]

Prints medians over ``repeats`` of

* the quadratic certificate of a 4th-order controller (the worst-corner Riccati design) over the default box,
  target <= 1 s; the parameter-dependent ones (``pdlf``: Gahinet et al. on the bounding box; ``polytopic``: vertex
  Lyapunov matrices), target <= 5 s; the 50 x 50 (+ corners) grid evaluation that gives the lower bound;
* one robust synthesis (target <= 60 s),

and the default study's numbers: the nominal tuned controller's certified γ_wc (quadratic, PDLF, polytopic) and
grid worst, the worst-corner design's grid worst, the robust γ_wc (piecewise certificate), its grid worst, LB and
γ_wc / LB (requirement <= 1.25, aim 1.1).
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

from experiments.ehss import linearize, operating_point

import hinf_lmi
from experiments.robust_box import box_grid, box_pieces, ehss_family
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
    args = ap.parse_args()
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
    t0 = time.perf_counter()
    rd = synthesize(fam, 1, 1, K0=K4, iterations=args.iterations, maxfev=args.maxfev, pieces=pcs, grid=3,
                    lb_grid=box_grid(ef, 5)[2], final_methods=("polytopic",))
    t_syn = time.perf_counter() - t0
    flag = "ok" if t_syn <= TARGETS["synthesis"] else "OVER TARGET"
    print(f"\nsynthesize {t_syn:7.2f} s (target {TARGETS['synthesis']:.0f} s, {flag}); history {rd.history}")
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
    print(f"  robust γ_wc < nominal certified γ_wc ({nq.gamma_wc:.6g}): {gwc < nq.gamma_wc}; "
          f"< worst-corner design's grid worst ({wgrid.worst:.6g}): {gwc < wgrid.worst}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
