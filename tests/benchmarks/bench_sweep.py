"""Benchmark of ``hinf-lmi sweep``: throughput with 1 and 2 workers, cost growth with grid
size, and the full 50 x 50 grid (both methods + the nominal-controller evaluation) against its 120 s target.

Run: ``python tests/benchmarks/bench_sweep.py [--repeats 3] [--no-full]``.  Every figure is measured in this
run: medians over ``--repeats`` runs (the full grid runs once), and the 2-worker speed-up is the ratio against
the 1-worker baseline measured here.  Wall times are end to end (worker start-up, imports, the nominal design,
storing every point, export), as a user sees them.
"""

from __future__ import annotations

import os

# Tiny matrices: single-threaded BLAS for every contender (multithreaded OpenBLAS made control.mixsyn take
# 8.7 s instead of 27 ms on this 2-core machine).  Must precede the first numpy import.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import copy
import os
import resource
import shutil
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from experiments.studies import bulk_leakage as sweep
from experiments.sweeps import config as sweep_config
from experiments.sweeps import engine as sweep_engine

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

FULL_TARGET_S = 120.0


def _config(n_bulk: int, n_leak: int, base: dict) -> sweep_config.SweepConfig:
    data = copy.deepcopy(base)
    data["grid"]["bulk_modulus"]["num"] = n_bulk
    data["grid"]["leakage"]["num"] = n_leak
    return sweep_config.parse_config(data, source=f"bench {n_bulk}x{n_leak}")


def _run(cfg: sweep_config.SweepConfig, workers: int, tmp: Path, export: bool = True) -> sweep.SweepResult:
    out = tmp / f"run{time.perf_counter_ns()}"
    try:
        return sweep.run_sweep(cfg, out, workers=workers, progress=False, export_files=export)
    finally:
        shutil.rmtree(out, ignore_errors=True)


def _cores_used(fn):
    """Run fn(); return (its result, CPU seconds of the reaped worker processes / wall seconds)."""
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = fn()
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    return res, cpu / wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--size", type=int, default=10, help="n for the n x n grid of the per-point profile")
    ap.add_argument("--scaling-size", type=int, default=20, help="n for the n x n grid of the worker comparison")
    ap.add_argument("--no-full", action="store_true", help="skip the full 50 x 50 grid")
    ap.add_argument("--config", default=str(REPO / "experiments" / "configs" / "bulk_leakage.toml"))
    args = ap.parse_args()
    warnings.filterwarnings("ignore", category=FutureWarning, module="control")

    base = tomllib.loads(Path(args.config).read_text())
    try:
        sweep_config.parse_config(base)
    except sweep_config.ConfigError as exc:  # e.g. tuned weights not available yet
        print(f"note: {exc}; benchmarking with the paper's weights instead")
        base["design"]["weights"] = "paper"
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)

        # 1. per-point cost in this process (no pool; single-threaded BLAS, as in the workers)
        cfg = _config(args.size, args.size, base)
        sweep.sweep_context(cfg)  # nominal design and imports out of the timing
        blas = sweep_engine.limit_blas_threads(1)
        pts = sweep_config.grid_points(cfg)
        per_point, synth = [], {m: [] for m in cfg.methods}
        for p in pts:
            t = time.perf_counter()
            rows = sweep.evaluate_chunk([p], cfg)[0]
            per_point.append(time.perf_counter() - t)
            for r in rows:
                if r.get("synth_time_s") is not None:
                    synth[r["method"]].append(r["synth_time_s"])
        sweep_engine.restore_blas_threads(blas)
        med = statistics.median(per_point)
        med_synth = {m: statistics.median(v) for m, v in synth.items()}
        rest = med - sum(med_synth.values())
        print(f"grid {args.size}x{args.size}, in-process evaluate_point: median {1e3 * med:.1f} ms per point "
              + "(" + ", ".join(f"{m} synthesis {1e3 * t:.1f} ms" for m, t in med_synth.items())
              + f"; linearization + nominal evaluation + overhead {1e3 * rest:.1f} ms)")
        print(f"  budget for 2500 points in {FULL_TARGET_S:.0f} s on 2 cores: {1e3 * 2 * FULL_TARGET_S / 2500:.0f} ms"
              " per point per core")

        # 2. points per second with 1 and 2 workers (computing and storing; pool start-up included, export not)
        cfg = _config(args.scaling_size, args.scaling_size, base)
        # The machine is shared: "cores used" (worker CPU time / wall time) shows how much of it the workers
        # actually got; a 2-worker run that got ~1 core cannot scale.
        runs: dict[int, list[tuple[sweep.SweepResult, float]]] = {1: [], 2: []}
        for _ in range(args.repeats):  # interleaved, so that a change of machine load hits both alike
            for w in (1, 2):
                runs[w].append(_cores_used(lambda w=w: _run(cfg, w, tmp, export=False)))
        rates = {}
        for w in (1, 2):
            rates[w] = statistics.median(r.points_per_s for r, _ in runs[w])
            walls = statistics.median(r.wall_time_s for r, _ in runs[w])
            print(f"{cfg.n_points} points, {w} worker{'s' if w > 1 else ''}: median {rates[w]:.1f} points/s "
                  f"(wall {walls:.2f} s; {args.repeats} runs: "
                  + ", ".join(f"{r.points_per_s:.0f} points/s on {c:.2f} cores" for r, c in runs[w]) + ")")
        print(f"  speed-up 2 vs 1 workers: {rates[2] / rates[1]:.2f}x (ideal 2.00x); "
              f"load average now {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")

        # 3. cost growth with grid size (2 workers, end to end with export): wall = fixed + per_point * N
        sizes = (5, 10, 20, 30)
        ns, walls = [], []
        for n in sizes:
            c = _config(n, n, base)
            w = statistics.median(_run(c, 2, tmp).wall_time_s for _ in range(args.repeats))
            ns.append(c.n_points)
            walls.append(w)
            print(f"grid {n}x{n} ({c.n_points} points), 2 workers: median wall {w:.2f} s "
                  f"({c.n_points / w:.1f} points/s)")
        slope, intercept = np.polyfit(ns, walls, 1)
        print(f"  linear fit: wall = {intercept:.2f} s + {1e3 * slope:.2f} ms x points "
              f"(extrapolated 2500 points: {intercept + 2500 * slope:.1f} s)")

        # 4. the full grid
        if not args.no_full:
            c = _config(50, 50, base)
            r, cores = _cores_used(lambda: _run(c, 2, tmp))
            verdict = "meets" if r.wall_time_s <= FULL_TARGET_S else "MISSES"
            print(f"full 50x50 grid ({r.points_computed} points, methods {', '.join(c.methods)}, nominal "
                  f"evaluation), 2 workers on {cores:.2f} cores: wall {r.wall_time_s:.1f} s, "
                  f"{r.points_per_s:.1f} points/s, "
                  f"{r.points_failed} failed points -> {verdict} the {FULL_TARGET_S:.0f} s target (1 run)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
