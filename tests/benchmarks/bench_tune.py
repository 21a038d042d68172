"""Benchmark of the weight search ``weights.tune.tune`` (target: >= 400 candidates in <= 10 s).

Plain script (not collected by pytest): ``python tests/benchmarks/bench_tune.py [--candidates N] [--repeats R]``.
Prints candidates per second (median over repeats), the split between synthesis, verification (margins,
|S(0)|, peak |KS|) and step metrics, and, as a baseline measured in the same run, the median time per candidate
of python-control's Riccati ``control.mixsyn`` alone (synthesis only, no verification) on the same weights.
"""

from __future__ import annotations

import os

# Tiny matrices: single-threaded BLAS for every contender (multithreaded OpenBLAS made control.mixsyn take
# 8.7 s instead of 27 ms on this 2-core machine).  Must precede the first numpy import.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import statistics
import time
import warnings

import control


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--candidates", type=int, default=400)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--baseline", type=int, default=40, help="candidates timed with control.mixsyn")
    ap.add_argument("--workers", type=int, default=None, help="tune's worker processes (default: all cores)")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore")

    from weights.tune import SearchSpace, TuneSpec, build_weights, tune

    G = control.tf([0.0119], [1.0, 563.33, 1.809])
    search = SearchSpace(n_candidates=args.candidates)
    # warm-up: compile the LMI problem of this structure once
    tune(G, TuneSpec(), search=SearchSpace(n_candidates=2), seed=99)
    walls, splits, nfeas = [], [], []
    for r in range(args.repeats):
        t0 = time.perf_counter()
        res = tune(G, TuneSpec(), search=search, seed=r, workers=args.workers)
        walls.append(time.perf_counter() - t0)
        splits.append(res.timings)
        nfeas.append(res.n_feasible)
    wall = statistics.median(walls)
    n = args.candidates
    print(f"tune: {n} candidates, median wall {wall:.2f} s over {args.repeats} repeat(s) -> "
          f"{n / wall:.1f} candidates/s "
          f"({1e3 * wall / n:.1f} ms/candidate); feasible {nfeas}")
    parts = {k: statistics.median(s[k] for s in splits) for k in ("synthesis", "verification", "step")}
    busy = sum(parts.values())
    print("  time split (CPU seconds summed over the worker processes):")
    for k, v in parts.items():
        print(f"  {k:<12s} {v:7.2f} s  ({100 * v / busy:5.1f} % of evaluation)  {1e3 * v / n:6.2f} ms/candidate")

    times = []
    for p in search.sample(0)[: args.baseline]:
        w = build_weights(p)
        t0 = time.perf_counter()
        try:
            control.mixsyn(G, w["W1"], w["W2"], w["W3"])
        except Exception:  # noqa: BLE001 - the baseline only times the call
            pass
        times.append(time.perf_counter() - t0)
    base = statistics.median(times)
    per = wall / n
    print(f"baseline control.mixsyn (Riccati, synthesis only): median {1e3 * base:.2f} ms/candidate; "
          f"tune per candidate / baseline = {per / base:.2f}")
    print(f"target 400 candidates in <= 10 s: {'met' if 400 * per <= 10 else 'NOT met'} "
          f"(projected {400 * per:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
