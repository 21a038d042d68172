"""Benchmark of the synthesis core.

Prints medians over repeats, measured in the same run:
  * the paper problem designed by LMI end to end as the first design of a *fresh* process, against
    ``control.mixsyn`` on the same problem (also a fresh process): as installed (the LMI problems compiled by
    cvxpy ahead of time and shipped with the package, :mod:`hinf_lmi.methods.lmi.precompile`), then with the shipped
    problems switched off, once loading the compiled problem from the user's disk cache and once with an
    empty cache (cvxpy's build and canonicalisation at run time);
  * a re-design of a same-structure plant with new numbers (compiled problem reused);
  * the Riccati route of hinf-lmi.
Run:  python tests/benchmarks/bench_synthesis.py
"""

from __future__ import annotations

import os

# Tiny matrices: single-threaded BLAS for every contender (multithreaded OpenBLAS made control.mixsyn take
# 8.7 s instead of 27 ms on this 2-core machine).  Must precede the first numpy import.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import statistics
import subprocess
import sys
import time
import warnings

import control as ct
import numpy as np

warnings.filterwarnings("ignore")

PAPER = "ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), 0.1, ct.tf([2.522], [1, 0.23])"

_COLD = f"""
import time, warnings; warnings.filterwarnings('ignore')
import control as ct
from hinf_lmi import mixsyn
args = ({PAPER})
t = time.perf_counter(); d = mixsyn(*args, method='lmi'); t_lmi = time.perf_counter() - t
t = time.perf_counter(); ct.mixsyn(args[0], args[1], ct.tf(0.1, 1), args[3]); t_ct = time.perf_counter() - t
print(t_lmi, t_ct, d.status, d.diagnostics['gamma_solves'][0]['compile_source'])
"""


def main(repeats: int = 7) -> None:
    import tempfile

    from hinf_lmi import mixsyn

    configs = (
        ("as installed: compiled problems shipped with the package, empty user cache", True, True),
        ("shipped problems off, compiled problem from the user's disk cache", False, False),
        ("shipped problems off, empty cache: cvxpy build + compile at run time", False, True),
    )
    warm_cache = tempfile.mkdtemp(prefix="hinf-lmi-bench-")
    for label, shipped, empty_cache in configs:
        cold = []
        for i in range(repeats + (0 if empty_cache else 1)):
            env = dict(os.environ)
            env["HINF_LMI_PRECOMPILED"] = "1" if shipped else "0"
            env["HINF_LMI_CACHE"] = tempfile.mkdtemp(prefix="hinf-lmi-bench-") if empty_cache else warm_cache
            out = subprocess.run([sys.executable, "-c", _COLD], capture_output=True, text=True, check=True,
                                 env=env)
            t_lmi, t_ct, status, source = out.stdout.split()
            if not empty_cache and i == 0:
                continue  # this run filled the disk cache
            assert source == ("shipped" if shipped else "disk" if not empty_cache else "cvxpy"), source
            cold.append((float(t_lmi), float(t_ct)))
        med_lmi = statistics.median(c[0] for c in cold)
        med_ct = statistics.median(c[1] for c in cold)
        print(f"paper problem, first design in a fresh process ({label}):")
        print(f"  hinf-lmi LMI       median {med_lmi * 1e3:8.2f} ms")
        print(f"  control.mixsyn     median {med_ct * 1e3:8.2f} ms   ratio LMI / mixsyn = {med_lmi / med_ct:.2f}"
              f"  (target <= 0.5)")

    G = ct.tf([0.0119], [1, 563.33, 1.809])
    W1, W2, W3 = ct.tf([0.09, 1], [1, 0.2]), 0.1, ct.tf([2.522], [1, 0.23])
    mixsyn(G, W1, W2, W3)  # warm: compiled problem cached
    rng = np.random.default_rng(0)
    warm, warm_ct, ric, solve_only = [], [], [], []
    for _ in range(repeats * 3):
        a, b = 563.33 * (1 + 0.2 * rng.standard_normal()), 1.809 * (1 + 0.2 * rng.standard_normal())
        Gi = ct.tf([0.0119 * (1 + 0.1 * rng.standard_normal())], [1, abs(a), abs(b)])
        t = time.perf_counter()
        d = mixsyn(Gi, W1, W2, W3)
        warm.append(time.perf_counter() - t)
        solve_only.append(d.timings["solve"])
        t = time.perf_counter()
        ct.mixsyn(Gi, W1, ct.tf(0.1, 1), W3)
        warm_ct.append(time.perf_counter() - t)
        t = time.perf_counter()
        mixsyn(Gi, W1, W2, W3, method="riccati")
        ric.append(time.perf_counter() - t)
    m_warm, m_ct, m_ric = (statistics.median(x) for x in (warm, warm_ct, ric))
    print("re-design of a same-structure plant with new numbers (compiled problem reused):")
    print(f"  hinf-lmi LMI       median {m_warm * 1e3:8.2f} ms  (target <= 5 ms; of which LMI solves "
          f"{statistics.median(solve_only) * 1e3:.2f} ms)")
    print(f"  hinf-lmi Riccati   median {m_ric * 1e3:8.2f} ms")
    print(f"  control.mixsyn     median {m_ct * 1e3:8.2f} ms   ratio LMI / mixsyn = {m_warm / m_ct:.2f}")


if __name__ == "__main__":
    main()
