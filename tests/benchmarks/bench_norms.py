"""Benchmark of hinf_lmi.norms.hinf_norm and hinf_lmi.loops.margins against python-control.

Plain script (not collected by pytest)::

    /work/venv/bin/python tests/benchmarks/bench_norms.py [--repeats 7] [--systems 40]

Prints the median time per call over ``repeats`` passes through a fixed, seeded set of systems,
for our implementation and for the python-control baseline measured in the same run:

* ``hinf_norm(sys)`` vs ``control.linfnorm(sys, tol=1e-12)`` (SLICOT AB13DD) on 8-state systems
  (SISO, 2x2, 3x3, badly scaled) and the closed loop of the seed paper's design;
* ``margins(G, K)`` (with and without the disk margin) on 8-state loops (5-state plant, 3-state
  controller) vs the python-control equivalent: ``stability_margins(G K)`` + ``linfnorm`` of S
  and T + ``bandwidth(T)``;
* ``loop_functions(G, K)`` vs ``control.feedback``-based S, T, KS, L;
* ``certify_hurwitz(A)`` (the rigorous stability certificate) on coupled stable 60 × 60 matrices whose abscissa
  is −1e-6 of their spectral radius, with the share that is certified (no baseline: python-control has none),
  and each of its two certificates alone (Lyapunov candidates, eigenvector discs).

Targets: hinf_norm <= 1 ms and margins <= 2 ms on 8-state systems.
"""

from __future__ import annotations

import os

# single-threaded BLAS for tiny matrices, as in experiments/cli/__init__.py and tests/conftest.py
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import control  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from hinf_lmi.certificate import certify_hurwitz  # noqa: E402
from hinf_lmi.loops import loop_functions, margins  # noqa: E402
from hinf_lmi.norms import hinf_norm  # noqa: E402
from tests.hinf_lmi.test_norms import random_stable  # noqa: E402


def median_call_time(func: Callable[[object], object], items: list, repeats: int) -> float:
    """Median over ``repeats`` passes of the mean time per call (seconds)."""
    for item in items[: min(3, len(items))]:  # warm-up
        func(item)
    per_pass = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for item in items:
            func(item)
        per_pass.append((time.perf_counter() - t0) / len(items))
    return statistics.median(per_pass)


def paper_closed_loop() -> control.StateSpace | None:
    """Closed loop of control.mixsyn on the seed paper's problem (8 states), if data exist."""
    path = ROOT / "tests" / "data" / "reference_problems.json"
    if not path.is_file():
        return None
    import json

    prob = next(p for p in json.loads(path.read_text()) if p["name"] == "paper")
    tf = {k: control.tf(prob[k]["num"], prob[k]["den"]) for k in ("G", "W1", "W2", "W3")}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, cl, _ = control.mixsyn(tf["G"], tf["W1"], tf["W2"], tf["W3"])
    return cl


def stable_loops(count: int, seed: int) -> list[tuple[control.StateSpace, control.StateSpace]]:
    """Seeded 8-state SISO loops (5-state plant, 3-state PI-lead controller) that are stable."""
    rng = np.random.default_rng(seed)
    loops = []
    while len(loops) < count:
        g = random_stable(rng, 5, 1, 1, badly_scaled=False)
        z, p = 10 ** rng.uniform(-1, 0), 10 ** rng.uniform(0.5, 1.5)
        k = control.ss(rng.uniform(0.1, 1.0) * control.tf([1.0, z], [1.0, 0.0])
                       * control.tf([1.0, 1.0], [1.0 / p, 1.0]) * control.tf([1.0], [0.01, 1.0]))
        if k.nstates != 3:  # pragma: no cover - defensive
            continue
        if np.all(np.real(control.feedback(g * k, 1).poles()) < 0):
            loops.append((g, k))
    return loops


def python_control_margins(gk: tuple) -> tuple:
    g, k = gk
    loop = g * k
    cl_s = control.feedback(control.ss([], [], [], 1.0), loop)
    cl_t = control.feedback(loop, 1)
    return (
        control.stability_margins(loop),
        control.linfnorm(cl_s, tol=1e-12),
        control.linfnorm(cl_t, tol=1e-12),
        control.bandwidth(cl_t),
    )


def python_control_loop_functions(gk: tuple) -> tuple:
    g, k = gk
    loop = g * k
    eye = control.ss([], [], [], 1.0)
    s_fun = control.feedback(eye, loop)
    return s_fun, control.feedback(loop, 1), k * s_fun, loop


def near_axis_matrices(count: int, n: int, seed: int) -> list[np.ndarray]:
    """Stable n × n matrices ``Q (D + N) Qᵀ``: eigenvalues from −1e-6·ρ to −ρ (ρ = 1e3), a strictly upper
    triangular coupling N of half the eigenvalues' size, and a random orthogonal Q."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        d = -np.logspace(-3, 3, n)
        d[0] = -1e-6 * 1e3
        N = np.triu(rng.standard_normal((n, n)), 1) * 0.5 * np.sqrt(np.abs(d)[:, None] * np.abs(d)[None, :])
        Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
        out.append(Q @ (np.diag(d) + N) @ Q.T)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--systems", type=int, default=40)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")

    rng = np.random.default_rng(2024)
    groups: dict[str, list] = {
        "n=8 SISO": [random_stable(rng, 8, 1, 1, False) for _ in range(args.systems)],
        "n=8 2x2": [random_stable(rng, 8, 2, 2, False) for _ in range(args.systems)],
        "n=8 3x3": [random_stable(rng, 8, 3, 3, False) for _ in range(args.systems)],
        "n=8 badly scaled": [random_stable(rng, 8, 2, 2, True) for _ in range(args.systems)],
    }
    cl = paper_closed_loop()
    if cl is not None:
        groups[f"paper closed loop (n={cl.nstates})"] = [cl]

    print(f"median over {args.repeats} passes, time per call")
    print(f"{'hinf_norm':<34}{'ours [ms]':>11}{'linfnorm [ms]':>15}{'ratio':>8}")
    for name, items in groups.items():
        ours = median_call_time(hinf_norm, items, args.repeats)
        base = median_call_time(lambda x: control.linfnorm(x, tol=1e-12), items, args.repeats)
        print(f"{name:<34}{ours * 1e3:>11.3f}{base * 1e3:>15.3f}{ours / base:>8.2f}")

    loops = stable_loops(args.systems, seed=11)
    print()
    print(f"{'loops (n_G=5, n_K=3)':<34}{'ours [ms]':>11}{'python-control':>15}{'ratio':>8}")
    ours = median_call_time(lambda gk: margins(*gk), loops, args.repeats)
    base = median_call_time(python_control_margins, loops, args.repeats)
    print(f"{'margins':<34}{ours * 1e3:>11.3f}{base * 1e3:>15.3f}{ours / base:>8.2f}")
    ours = median_call_time(lambda gk: margins(*gk, disk=False), loops, args.repeats)
    print(f"{'margins(disk=False)':<34}{ours * 1e3:>11.3f}{base * 1e3:>15.3f}{ours / base:>8.2f}")
    ours = median_call_time(lambda gk: loop_functions(*gk), loops, args.repeats)
    base = median_call_time(python_control_loop_functions, loops, args.repeats)
    print(f"{'loop_functions':<34}{ours * 1e3:>11.3f}{base * 1e3:>15.3f}{ours / base:>8.2f}")

    mats = near_axis_matrices(10, 60, seed=60)
    ours = median_call_time(certify_hurwitz, mats, args.repeats)
    certified = sum(certify_hurwitz(A).certified for A in mats)
    print()
    print(f"{'certify_hurwitz, n = 60 near axis':<34}{ours * 1e3:>11.3f} ms   certified {certified} of {len(mats)}")
    for name, methods in (("Lyapunov candidates only", ("lyapunov",)), ("eigenvector discs only", ("eigenvectors",))):
        def call(A, methods=methods):
            return certify_hurwitz(A, methods=methods)
        t = median_call_time(call, mats, args.repeats)
        k = sum(call(A).certified for A in mats)
        print(f"{'  ' + name:<34}{t * 1e3:>11.3f} ms   certified {k} of {len(mats)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
