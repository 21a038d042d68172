"""Benchmark of the H2 / multi-objective LMI syntheses (:mod:`hinf_lmi.h2`, :mod:`hinf_lmi.multiobjective`).

Prints medians over repeats, measured in the same run:
  * ``h2syn(method="lmi")`` on Scherer, Gahinet & Chilali's Example 7: first call after clearing the compiled-problem
    cache (cvxpy canonicalisation included) and re-solves (the DPP problem is reused), and the SB10HD route;
  * ``hinfsyn_region`` on the seed paper's problem without a region and with ``damping ≥ 0.7, |s| < 2π·500``,
    against ``hinf_lmi.mixsyn(..., method="lmi")``.
Run:  python tests/benchmarks/bench_multiobjective.py
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import json
import statistics
import time
from pathlib import Path

import control as ct
import numpy as np

import hinf_lmi
from hinf_lmi.h2 import h2syn
from hinf_lmi.multiobjective import clear_compiled_cache, hinfsyn_region
from hinf_lmi.regions import PoleRegion

DATA = Path(__file__).resolve().parents[1] / "data" / "scherer_ex7.json"
REPEATS = 9


def _ex7_h2() -> ct.StateSpace:
    d = json.loads(DATA.read_text())
    A, B1, B2, C2, D21, D22 = (np.array(d[k], dtype=float) for k in ("A", "B1", "B2", "C2", "D21", "D22"))
    C1, D11, D12 = (np.array(d["h2"][k], dtype=float) for k in ("C1", "D11", "D12"))
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, D22]]))


def median_ms(f, repeats: int = REPEATS) -> float:
    f()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main() -> None:
    P2 = _ex7_h2()
    clear_compiled_cache()
    t0 = time.perf_counter()
    d = h2syn(P2, 1, 1)
    first = 1e3 * (time.perf_counter() - t0)
    print(f"h2syn(lmi) Ex. 7: nu_opt = {d.nu_opt:.6f}, first call {first:.1f} ms, "
          f"re-solve {median_ms(lambda: h2syn(P2, 1, 1)):.1f} ms; riccati "
          f"{median_ms(lambda: h2syn(P2, 1, 1, method='riccati')):.1f} ms")
    G, W1, W2, W3 = ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), 0.1, ct.tf([2.522], [1, 0.23])
    P = hinf_lmi.generalized_plant(G, W1, W2, W3).P
    region = PoleRegion(damping=0.7, radius=2 * np.pi * 500)
    t_mix = median_ms(lambda: hinf_lmi.mixsyn(G, W1, W2, W3, method="lmi"))
    t_none = median_ms(lambda: hinfsyn_region(P, 1, 1))
    t_reg = median_ms(lambda: hinfsyn_region(P, 1, 1, region))
    print(f"paper problem: mixsyn(lmi) {t_mix:.1f} ms; hinfsyn_region no region {t_none:.1f} ms "
          f"({t_none / t_mix:.1f}x), with region {t_reg:.1f} ms ({t_reg / t_mix:.1f}x)")


if __name__ == "__main__":
    main()
