"""Benchmark: 10 s of the paper-calibrated nonlinear EHSS loop with the paper's H-infinity controller.

Measures, in one run:

1. wall time of :func:`experiments.simulation.closed_loop.simulate` at default settings (median of repeats; the
   whole call and the compiled integration alone) -- target <= 100 ms;
2. its force error against a reference solution (``solve_ivp``, Radau, rtol = 1e-10), relative
   RMS -- target <= 1e-6;
3. the speed-up over ``solve_ivp`` with a plain-Python right-hand side (and Jacobian) at the same
   accuracy -- target >= 10x.  "Same accuracy" is evaluated four ways, all printed: (a) the cheapest
   solve_ivp run (Radau/BDF/LSODA, rtol 1e-3 ... 3e-11 in half decades) whose error is at most ours at
   the default tolerance; (b) the cheapest one that meets the 1e-6 requirement, against ours at its
   default (more accurate) tolerance; (c) the same method (Radau) in solve_ivp at an error at most ours,
   which isolates the compiled right-hand side; (d) symmetric: each integrator at its cheapest tolerance
   on the same grid that meets 1e-6.  Baseline times count the integration only (its Python setup and
   post-processing are excluded, which favours the baseline).

Also printed: the first-call cost (numba cache load in this process, and a cold compile in a
subprocess with an empty cache, unless ``--no-compile``), and the same three figures for a stiff,
strongly driven loop (a tuned PID pushing the actuator to 87 % of its stall force with a square
wave), which shows where the compiled integrator matters.

Run: ``python tests/benchmarks/bench_simulate.py [--repeats N] [--no-compile]``.
"""

from __future__ import annotations

import os

# Tiny matrices: single-threaded BLAS for every contender (multithreaded OpenBLAS made control.mixsyn take
# 8.7 s instead of 27 ms on this 2-core machine).  Must precede the first numpy import.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=FutureWarning)

T_FINAL = 10.0
ACCURACY_TARGET = 1e-6
TIME_TARGET_S = 0.100
SPEEDUP_TARGET = 10.0
BASELINE_METHODS = ("Radau", "BDF", "LSODA")
#: Baseline tolerances: half-decade steps, so that "the cheapest baseline at least as accurate as ours" is not
#: favoured by a coarse grid.
BASELINE_RTOLS = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10,
                  3e-11)


def paper_controller():
    """The paper's H-infinity controller: hinf_lmi.mixsyn if available, else control.mixsyn."""
    import control

    from experiments.models.paper import paper_plant

    G = paper_plant()
    W1 = control.tf([0.09, 1.0], [1.0, 0.2])
    W2 = control.tf([0.1], [1.0])
    W3 = control.tf([2.522], [1.0, 0.23])
    try:
        from hinf_lmi import mixsyn  # type: ignore[attr-defined]

        design = mixsyn(G, W1, W2, W3)
        return design.K, f"hinf_lmi.mixsyn (status {design.status}, gamma {design.gamma:.6g})"
    except ImportError:
        K, _, info = control.mixsyn(G, W1, W2, W3)
        return K, f"control.mixsyn (gamma {info[0]:.6g}; hinf_lmi.mixsyn not available yet)"


def rel_rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2)))


def cold_compile_seconds() -> float:
    """First call in a fresh interpreter with an empty numba cache (compilation included)."""
    code = (
        "import time, warnings; warnings.simplefilter('ignore'); t0 = time.perf_counter();\n"
        "import control; from experiments.models.ehss import EHSSParams;\n"
        "from experiments.simulation.closed_loop import simulate;\n"
        "K = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]);\n"
        "t1 = time.perf_counter(); simulate(EHSSParams.paper_calibrated(), K, 'step', 0.01);\n"
        "print(time.perf_counter() - t1)\n"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def run_case(title: str, params, K, ref, t_final: float, repeats: int, rtols, methods,
             baseline_repeats: int, rank_rtol: float = 1e-10) -> dict:
    """Print the three figures for one loop; return them.

    [2] is measured against the reference (Radau, rtol 1e-10); the errors that rank the baselines in
    [3] (and ours, for that comparison) against a reference at ``rank_rtol``, accurate enough to tell apart
    errors near 1e-10.
    """
    from experiments.simulation.closed_loop import DEFAULT_RTOL, simulate
    from experiments.simulation.reference import simulate_reference

    print(f"\n=== {title} ===")
    walls, kernels = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = simulate(params, K, ref, t_final)
        walls.append(time.perf_counter() - t0)
        kernels.append(res.sim_time_s)
    wall, kern = statistics.median(walls), statistics.median(kernels)
    t0 = time.perf_counter()
    ref_sol = simulate_reference(params, K, ref, t_final, rtol=1e-10, method="Radau")
    t_ref = time.perf_counter() - t0
    err = rel_rms(res.F, ref_sol.F)
    print(f"[1] simulate(), {t_final:g} s, default rtol {DEFAULT_RTOL:g}: median over {repeats} "
          f"runs: {wall * 1e3:.2f} ms whole call, {kern * 1e3:.2f} ms integration "
          f"({res.n_steps} steps, {res.n_rejected} rejected, {res.n_rhs} RHS, {res.n_lu} LU)  "
          f"target <= {TIME_TARGET_S * 1e3:.0f} ms: {'PASS' if wall <= TIME_TARGET_S else 'FAIL'}")
    print(f"[2] force error vs solve_ivp Radau rtol=1e-10 (took {t_ref:.2f} s): relative RMS "
          f"{err:.3e}  target <= {ACCURACY_TARGET:g}: {'PASS' if err <= ACCURACY_TARGET else 'FAIL'}")
    if rank_rtol != 1e-10:
        ref_sol = simulate_reference(params, K, ref, t_final, rtol=rank_rtol, method="Radau")
        err = rel_rms(res.F, ref_sol.F)
        print(f"    errors below (ours: {err:.3e}) are against solve_ivp Radau rtol={rank_rtol:g}")
    rows = []
    for method in methods:
        for rtol in rtols:
            try:
                runs = [simulate_reference(params, K, ref, t_final, rtol=rtol, method=method)
                        for _ in range(baseline_repeats)]
            except Exception as exc:  # a method that fails at this tolerance is simply skipped
                print(f"    baseline {method} rtol={rtol:g}: failed ({exc})")
                continue
            t_med = statistics.median(r.sim_time_s for r in runs)
            rows.append((method, rtol, t_med, rel_rms(runs[0].F, ref_sol.F), runs[0].n_rhs))
    print("    baseline solve_ivp (plain-Python RHS + Jacobian), integration time:")
    for method, rtol, t_med, e, nfev in rows:
        print(f"      {method:6s} rtol={rtol:7.0e}: {t_med * 1e3:9.2f} ms  error {e:.2e}  "
              f"nfev {nfev}")
    out = {"wall": wall, "kernel": kern, "error": err}
    for tag, label, limit, pool in (
            ("a", "error <= ours", max(err, 1e-16), rows),
            ("b", "error <= 1e-6", ACCURACY_TARGET, rows),
            ("c", "same method (Radau), error <= ours", max(err, 1e-16),
             [r for r in rows if r[0] == "Radau"])):
        ok = [r for r in pool if r[3] <= limit]
        if not ok:
            print(f"[3{tag}] no baseline run reached {label}")
            continue
        method, rtol, t_med, e, _ = min(ok, key=lambda r: r[2])
        ratio_wall, ratio_kern = t_med / wall, t_med / kern
        out[f"speedup_{tag}"] = ratio_wall
        print(f"[3{tag}] {label}: cheapest baseline {method} rtol={rtol:g} {t_med * 1e3:.2f} ms "
              f"(error {e:.2e}); speed-up {ratio_wall:.1f}x on the whole call, {ratio_kern:.1f}x "
              f"on integration alone  target >= {SPEEDUP_TARGET:g}x: "
              f"{'PASS' if ratio_wall >= SPEEDUP_TARGET else 'FAIL'}")
    # (d) symmetric: each integrator at its cheapest tolerance (same half-decade grid) that meets the requirement
    ours = []
    for rtol in rtols:
        if rtol < 1e-12 or rtol >= 1e-1:
            continue
        try:
            rr = [simulate(params, K, ref, t_final, rtol=rtol) for _ in range(max(3, repeats // 3))]
        except Exception:  # too loose to integrate: skip
            continue
        ours.append((rtol, statistics.median(r.sim_time_s for r in rr), rel_rms(rr[0].F, ref_sol.F)))
    ok_ours = [o for o in ours if o[2] <= ACCURACY_TARGET]
    ok_base = [r for r in rows if r[3] <= ACCURACY_TARGET]
    if ok_ours and ok_base:
        rtol_o, t_o, e_o = min(ok_ours, key=lambda o: o[1])
        # whole-call time at that tolerance (the loop above timed the integration)
        walls_o = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            simulate(params, K, ref, t_final, rtol=rtol_o)
            walls_o.append(time.perf_counter() - t0)
        w_o = statistics.median(walls_o)
        method, rtol_b, t_b, e_b, _ = min(ok_base, key=lambda r: r[2])
        out["speedup_d"] = t_b / w_o
        print(f"[3d] each at its cheapest tolerance meeting error <= {ACCURACY_TARGET:g}: ours rtol={rtol_o:g} "
              f"{w_o * 1e3:.2f} ms whole call (error {e_o:.2e}), baseline {method} rtol={rtol_b:g} "
              f"{t_b * 1e3:.2f} ms (error {e_b:.2e}); speed-up {t_b / w_o:.1f}x  target >= {SPEEDUP_TARGET:g}x: "
              f"{'PASS' if t_b / w_o >= SPEEDUP_TARGET else 'FAIL'}")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=21)
    parser.add_argument("--no-compile", action="store_true", help="skip the cold-compile run")
    parser.add_argument("--case", choices=("paper", "stiff", "all"), default="all",
                        help="paper: the paper's loop; stiff: a tuned PID driving the actuator "
                        "near its stall force (where compiled integration pays off)")
    args = parser.parse_args(argv)

    t_import = time.perf_counter()
    from experiments.models.ehss import EHSSParams
    from experiments.models.paper import paper_plant
    from experiments.models.pid import tune_pid
    from experiments.simulation.closed_loop import Reference, simulate
    t_import = time.perf_counter() - t_import

    params = EHSSParams.paper_calibrated()
    K, origin = paper_controller()
    print(f"paper controller: {origin}; order {K.nstates}, fastest pole "
          f"{np.max(np.abs(np.linalg.eigvals(np.asarray(K.A)))):.6g} rad/s")
    t0 = time.perf_counter()
    simulate(params, K, "step", T_FINAL)
    first_call = time.perf_counter() - t0
    print(f"first call in this process (numba cache load + run): {first_call * 1e3:.1f} ms "
          f"(module import {t_import * 1e3:.0f} ms)")
    if not args.no_compile:
        print(f"cold first call (empty numba cache, compile included): "
              f"{cold_compile_seconds():.1f} s")
    if args.case in ("paper", "all"):
        run_case("paper-calibrated nonlinear loop, paper H-infinity controller, unit step, 10 s",
                 params, K, Reference("step", 1.0), T_FINAL, args.repeats, BASELINE_RTOLS,
                 BASELINE_METHODS, 3, rank_rtol=1e-12)
    if args.case in ("stiff", "all"):
        pid = tune_pid(paper_plant())
        run_case(f"paper-calibrated nonlinear loop, tuned PID (crossover {pid.crossover:.4g} "
                 "rad/s), square wave +/-3000 N (87 % of stall), period 0.2 s, 2 s",
                 params, pid, Reference("square", 3000.0, 0.2), 2.0, max(3, args.repeats // 4),
                 (1e-6, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10), ("Radau", "LSODA"), 1,
                 rank_rtol=1e-11)
    return 0


if __name__ == "__main__":
    sys.exit(main())
