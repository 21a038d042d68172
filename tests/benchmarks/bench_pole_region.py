"""Benchmark: ``hinf_lmi.mixsyn`` with a pole region against the plain LMI design, measured in the same run.

Problems: the seed paper's (Eq. 11 plant, Sec. 4.4 published weights) and the pole-region study's (tuned weights
with the re-tuned W3, :mod:`experiments.studies.pole_region`), each with the study's region
``damping > 0.7, |s| < π·1000``.  Medians over :data:`REPEATS` calls after one warm-up call (the compiled cvxpy
problems are then cached); the ratio region / plain is the figure of merit (target: within 5×).
Run:  python tests/benchmarks/bench_pole_region.py
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import math
import statistics
import time

import hinf_lmi
from experiments.models.paper import paper_plant_tf, paper_weights, tuned_weights
from experiments.studies.pole_region import PoleRegionConfig, retuned_w3
from hinf_lmi import PoleRegion

REPEATS = 15
#: The study's region (experiments/configs/pole_region.toml): a 1 kHz target's Nyquist disk, damping 0.7.
REGION = PoleRegion(damping=0.7, radius=math.pi * 1000)
#: Target of the ratio (region design time / plain LMI design time).
TARGET_RATIO = 5.0


def median_ms(f, repeats: int = REPEATS) -> float:
    f()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def main() -> None:
    G = paper_plant_tf()
    pw, tw = paper_weights(), tuned_weights()
    w3 = retuned_w3(PoleRegionConfig().w3_pole_fraction * REGION.radius)
    problems = {"paper (published weights)": (pw["W1"], pw["W2"], pw["W3"]),
                "study (re-tuned W3)": (tw["W1"], tw["W2"], w3)}
    for name, (W1, W2, W3) in problems.items():
        plain = hinf_lmi.mixsyn(G, W1, W2, W3, method="lmi")
        reg = hinf_lmi.mixsyn(G, W1, W2, W3, method="lmi", region=REGION)
        t_plain = median_ms(lambda W=(W1, W2, W3): hinf_lmi.mixsyn(G, *W, method="lmi"))
        t_reg = median_ms(lambda W=(W1, W2, W3): hinf_lmi.mixsyn(G, *W, method="lmi", region=REGION))
        ratio = t_reg / t_plain
        print(f"{name}: plain {t_plain:.1f} ms (gamma_opt {plain.gamma_opt:.6g}, {plain.status}); region "
              f"{t_reg:.1f} ms (gamma_opt {reg.gamma_opt:.6g}, {reg.status}, poles in region "
              f"{reg.diagnostics['poles_in_region']}); ratio {ratio:.1f}x "
              f"({'within' if ratio <= TARGET_RATIO else 'above'} the {TARGET_RATIO:g}x target)")


if __name__ == "__main__":
    main()
