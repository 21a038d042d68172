"""Benchmark of the H∞ search of the H∞-against-PID study (target: >= 200 candidates in <= 60 s on 2 workers).

Plain script (not collected by pytest):
``python tests/benchmarks/bench_pid_vs_hinf.py [--candidates N] [--repeats R] [--workers W]``.
Each candidate is an LMI design (:func:`hinf_lmi.mixsyn`) measured on the loop checks and simulated on every
scenario of ``experiments/configs/pid_vs_hinf.toml`` (the paper's 10 s horizons, nonlinear EHSS); the
compass refinement is switched off so that exactly N candidates are timed.  Prints the median wall time over the
repeats, the per-candidate time, the split (per-candidate CPU time summed over the workers) and the machine load,
since the project's machines are shared.
"""

from __future__ import annotations

import os

# Tiny matrices: single-threaded BLAS (must precede the first numpy import).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import dataclasses
import statistics
import time
import warnings


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--config", default="experiments/configs/pid_vs_hinf.toml")
    ap.add_argument("--candidates", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore")

    from experiments.studies.pid_vs_hinf import load_config, run_search

    cfg = load_config(args.config)
    hinf = dataclasses.replace(cfg.hinf, n_candidates=args.candidates, refine_iterations=0, include_baseline=False)
    cfg = dataclasses.replace(cfg, hinf=hinf)
    # warm-up: load the compiled simulator and compile the LMI problem structure once
    run_search(dataclasses.replace(cfg, hinf=dataclasses.replace(hinf, n_candidates=2)), "hinf", workers=1)
    walls, per_cand, n_ok = [], [], []
    for r in range(args.repeats):
        run_cfg = dataclasses.replace(cfg, hinf=dataclasses.replace(hinf, seed=r))
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        res = run_search(run_cfg, "hinf", workers=args.workers)
        walls.append(time.perf_counter() - t0)
        per_cand.append(statistics.median(c["time_s"] for c in res.candidates))
        n_ok.append((res.n_verified, res.n_feasible))
        print(f"  repeat {r}: {walls[-1]:.2f} s, verified/feasible {n_ok[-1]}, load average before {load0:.2f}")
    wall = statistics.median(walls)
    n = args.candidates
    print(f"H∞ search: {n} candidates x {len(cfg.scenarios.keys)} scenarios on {args.workers} worker(s): "
          f"median wall {wall:.2f} s over {args.repeats} repeat(s) ({1e3 * wall / n:.1f} ms/candidate wall; "
          f"median candidate CPU {1e3 * statistics.median(per_cand):.1f} ms)")
    print(f"target {n} candidates in <= 60 s: {'met' if wall <= 60 else 'NOT met'}; "
          f"load average now {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
