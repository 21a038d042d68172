"""Benchmark of the discrete-time tools: synthesis at 1 kHz against the continuous design, export + compile.

Prints medians over interleaved repeats (same run, same process, warm):
  * the seed paper's problem, continuous (``hinf_lmi.mixsyn``) and sampled at 1 kHz (ZOH plant, Tustin weights,
    ``hinf_lmi.discrete.mixsyn_discrete``), by each route, with γ_opt;
  * the SB10DD documentation example by each discrete route;
  * C export of the 4th-order paper controller including the compile (``cc -O2``).
Run:  python tests/benchmarks/bench_discrete.py
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import control as ct

warnings.filterwarnings("ignore")
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import hinf_lmi
from hinf_lmi.discrete import hinfsyn_discrete, mixsyn_discrete
from hinf_lmi.export import discretize_controller, export_c, write_export
from tests.hinf_lmi.test_discrete import read_sb10dd

REPEATS = 21


def main() -> None:
    G, W1, W2, W3 = ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), 0.1, ct.tf([2.522], [1, 0.23])
    Ts = 1e-3
    Gd, W1d, W3d = ct.c2d(G, Ts, "zoh"), ct.c2d(W1, Ts, "tustin"), ct.c2d(W3, Ts, "tustin")
    (_, _, _, ncon, nmeas), (A, B, C, D), _, _, _ = read_sb10dd()
    P = ct.ss(A, B, C, D, 1.0)
    cases = {
        "paper continuous riccati": lambda: hinf_lmi.mixsyn(G, W1, W2, W3, method="riccati"),
        "paper 1 kHz riccati": lambda: mixsyn_discrete(Gd, W1d, W2, W3d, method="riccati"),
        "paper continuous lmi": lambda: hinf_lmi.mixsyn(G, W1, W2, W3, method="lmi"),
        "paper 1 kHz lmi": lambda: mixsyn_discrete(Gd, W1d, W2, W3d, method="lmi"),
        "SB10DD example riccati": lambda: hinfsyn_discrete(P, nmeas, ncon, method="riccati"),
        "SB10DD example lmi (z form)": lambda: hinfsyn_discrete(P, nmeas, ncon, method="lmi"),
    }
    times: dict[str, list[float]] = {k: [] for k in cases}
    gam: dict[str, float] = {}
    for f in cases.values():  # warm-up (imports, cvxpy compilation caches)
        f()
    for _ in range(REPEATS):
        for k, f in cases.items():
            t0 = time.perf_counter()
            d = f()
            times[k].append(time.perf_counter() - t0)
            gam[k] = d.gamma_opt
    for k in cases:
        print(f"{k:32s} median {statistics.median(times[k]) * 1e3:8.1f} ms   γ_opt = {gam[k]:.8f}")
    for m in ("riccati", "lmi"):
        r = statistics.median(times[f"paper 1 kHz {m}"]) / statistics.median(times[f"paper continuous {m}"])
        print(f"discrete / continuous ({m}): {r:.2f}×")
    cc = shutil.which("cc")
    if cc:
        K = hinf_lmi.mixsyn(G, W1, W2, W3).K
        ts = []
        for _ in range(5):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                files = export_c(discretize_controller(K, 1000.0), name="hinf_ctrl")
                write_export(files, tmp)
                subprocess.run([cc, "-std=c99", "-O2", "-c", "-o", f"{tmp}/hinf_ctrl.o", f"{tmp}/hinf_ctrl.c"],
                               check=True)
                ts.append(time.perf_counter() - t0)
        print(f"export + compile of the {K.nstates}th-order controller: median {statistics.median(ts) * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
