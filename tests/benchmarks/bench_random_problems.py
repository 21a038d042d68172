"""Benchmark: the LMI route on random problems, against SLICOT SB10AD.

Two families of random mixed-sensitivity problems (fixed seed):

* ``--kind unstable``: plants with one or two right-half-plane poles (orders 1-3, W1 low-pass, W2 constant or
  high-pass biproper, W3 optional);
* ``--kind extreme``: stable plants of order 1-4 with badly scaled data (poles spread over up to 7.5 decades,
  complex pairs with damping down to 0.01, gains from 1e-3 to 1e3), the stress test of the scaling.

For the chosen family it prints in one run:

* how often the certified LMI γ_opt agrees with SB10AD's to 1e-5 (where SB10AD's own controller verifies) and the
  worst relative difference;
* how many LMI and Riccati designs are verified ("ok"), and what the others report;
* median and maximum design time of both routes.

Run: ``python tests/benchmarks/bench_random_problems.py [--kind unstable|extreme] [--n 60] [--seed 20240611]``.
"""

from __future__ import annotations

import os

# Tiny matrices: single-threaded BLAS for every contender.  Must precede the first numpy import.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import collections
import statistics
import sys
import time
import warnings

import control as ct
import numpy as np

warnings.filterwarnings("ignore")

AGREEMENT_RTOL = 1e-5


def _low_pass_w1(rng: np.random.Generator, scale: float, lo: float, hi: float) -> tuple:
    """W1 = (s/M + wb)/(s + wb·A) with wb = scale·10^U(lo, hi); returns (W1, wb)."""
    M, Aw = rng.uniform(1.5, 3.0), 10 ** rng.uniform(-4, -2)
    wb = scale * 10 ** rng.uniform(lo, hi)
    return ct.tf([1 / M, wb], [1, wb * Aw]), wb


def _optional_w3(rng: np.random.Generator, wb: float):
    """Half of the time a high-pass W3 = (s + wt/M)/(s/100 + wt) above wb, else None."""
    if rng.random() < 0.5:
        wt, Mt = wb * 10 ** rng.uniform(0.5, 1.5), rng.uniform(1.5, 3.0)
        return ct.tf([1.0, wt / Mt], [1e-2, wt])
    return None


def random_unstable_problem(rng: np.random.Generator) -> tuple:
    """A random mixed-sensitivity problem (G, W1, W2, W3) with an unstable plant."""
    order = int(rng.integers(1, 4))
    n_rhp = 1 if order == 1 else int(rng.integers(1, 3))
    scale = 10 ** rng.uniform(-1, 1)
    poles: list[complex] = []
    if n_rhp == 2 and rng.random() < 0.4:  # complex right-half-plane pair
        wn, zeta = scale * 10 ** rng.uniform(-0.3, 0.3), rng.uniform(0.05, 0.7)
        poles += [complex(zeta * wn, wn * np.sqrt(1 - zeta ** 2)), complex(zeta * wn, -wn * np.sqrt(1 - zeta ** 2))]
    else:
        poles += [scale * 10 ** rng.uniform(-0.5, 0.5) for _ in range(n_rhp)]
    while len(poles) < order:
        poles.append(-scale * 10 ** rng.uniform(-1, 1.5))
    den = np.real(np.poly(poles))
    num = [1.0]
    if order >= 2 and rng.random() < 0.4:  # a left-half-plane zero
        num = [1.0, scale * 10 ** rng.uniform(-1, 1)]
    G = ct.tf(10 ** rng.uniform(-1, 1) * abs(den[-1]) / abs(num[-1]) * np.asarray(num), den)
    W1, wb = _low_pass_w1(rng, scale, 0.0, 1.0)       # bandwidth above the unstable poles
    if rng.random() < 0.5:
        W2 = float(10 ** rng.uniform(-2, -0.5))
    else:  # high-pass biproper k (s + wc)/(s/100 + wc)
        wc, k = wb * 10 ** rng.uniform(0.5, 1.5), 10 ** rng.uniform(-2, -0.5)
        W2 = ct.tf([k, k * wc], [0.01, wc])
    return G, W1, W2, _optional_w3(rng, wb)


def random_extreme_problem(rng: np.random.Generator) -> tuple:
    """A random mixed-sensitivity problem (G, W1, W2, W3) with a stable, badly scaled plant."""
    order = int(rng.integers(1, 5))
    lo, spread = rng.uniform(-3.5, 1.0), rng.uniform(0.0, 7.5)
    poles: list[complex] = []
    while len(poles) < order:
        wn = 10 ** rng.uniform(lo, lo + spread)
        if order - len(poles) >= 2 and rng.random() < 0.4:  # lightly damped complex pair
            zeta = 10 ** rng.uniform(-2, -0.2)
            poles += [complex(-zeta * wn, wn * np.sqrt(1 - zeta ** 2)),
                      complex(-zeta * wn, -wn * np.sqrt(1 - zeta ** 2))]
        else:
            poles.append(-wn)
    den = np.real(np.poly(poles))
    num = [1.0]
    if order >= 2 and rng.random() < 0.4:  # a left-half-plane zero
        num = [1.0, 10 ** rng.uniform(lo, lo + spread)]
    G = ct.tf(10 ** rng.uniform(-3, 3) * abs(den[-1]) / abs(num[-1]) * np.asarray(num), den)
    W1, wb = _low_pass_w1(rng, 1.0, lo - 1, lo + spread)
    W2 = float(10 ** rng.uniform(-3, 0))
    if rng.random() < 0.3:  # high-pass biproper k (s + wc)/(s/100 + wc)
        wc = wb * 10 ** rng.uniform(0.5, 1.5)
        W2 = ct.tf([W2, W2 * wc], [0.01, wc])
    return G, W1, W2, _optional_w3(rng, wb)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", choices=("unstable", "extreme"), default="unstable")
    parser.add_argument("--n", type=int, default=60)
    parser.add_argument("--seed", type=int, default=20240611)
    parser.add_argument("--verbose", action="store_true", help="print every typed failure")
    args = parser.parse_args(argv)

    from hinf_lmi import mixsyn
    from hinf_lmi.errors import HinfLmiError

    rng = np.random.default_rng(args.seed)
    generate = random_unstable_problem if args.kind == "unstable" else random_extreme_problem
    problems = [generate(rng) for _ in range(args.n)]
    mixsyn(*problems[0], method="lmi")  # compile (or load) the conic problems of the first structure
    outcome: dict[str, collections.Counter] = {"lmi": collections.Counter(), "riccati": collections.Counter()}
    times: dict[str, list[float]] = {"lmi": [], "riccati": []}
    agree, compared, worst = 0, 0, 0.0
    for prob in problems:
        res = {}
        for method in ("lmi", "riccati"):
            t0 = time.perf_counter()
            try:
                res[method] = mixsyn(*prob, method=method)
                outcome[method][res[method].status] += 1
            except HinfLmiError as exc:  # typed failures are counted, anything else propagates
                outcome[method][type(exc).__name__] += 1
                if args.verbose:
                    print(f"  problem {len(times[method])} {method}: {exc}")
            times[method].append(time.perf_counter() - t0)
        if "lmi" in res and "riccati" in res and res["riccati"].status == "ok":
            compared += 1
            rel = abs(res["lmi"].gamma_opt - res["riccati"].gamma_opt) / res["riccati"].gamma_opt
            worst = max(worst, rel)
            agree += rel <= AGREEMENT_RTOL
    print(f"{args.n} random {args.kind} problems (seed {args.seed})")
    print(f"  γ_opt LMI vs SB10AD within {AGREEMENT_RTOL:g} where SB10AD verifies: {agree}/{compared} "
          f"(worst relative difference {worst:.2e})")
    for method in ("lmi", "riccati"):
        counts = ", ".join(f"{k}: {v}" for k, v in outcome[method].most_common())
        print(f"  {method:8s} {counts};  time median {statistics.median(times[method]) * 1e3:.1f} ms, "
              f"max {max(times[method]) * 1e3:.0f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
