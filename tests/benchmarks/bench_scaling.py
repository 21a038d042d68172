"""How both synthesis routes grow with the order: random SISO mixed-sensitivity plants of order 4 to 48.

Fixed seeds; plant poles spread over 2.5 decades (real and lightly to well damped complex pairs, unit DC gain);
weights W1 = (0.5 s + 10)/(s + 0.01), W2 = 0.01, W3 = (s + 10)/(0.01 s + 100).  For each order and method it prints
the status, γ_opt, the independent lower bound and the gap, the achieved γ, how stability was certified, and the
wall time (median over ``--repeats``), then the LMI/Riccati time ratio and γ_opt agreement per order.  A method
that exceeds ``--timeout`` seconds on a plant is stopped and reported as such.

Run:  python tests/benchmarks/bench_scaling.py [--orders 4 8 16 24 32 48] [--seeds 2] [--timeout 120]
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import multiprocessing as mp
import statistics
import time
import warnings

import control as ct
import numpy as np

warnings.filterwarnings("ignore")

W1 = ct.tf([0.5, 10], [1, 0.01])
W2 = 0.01
W3 = ct.tf([1, 10], [0.01, 100])


def poles_of(n: int, seed: int) -> list[complex]:
    """The n poles of the random plant: moduli 10^[-1, 1.5], real or (probability 0.4) complex pairs."""
    rng = np.random.default_rng(1000 * n + seed)
    poles: list[complex] = []
    while len(poles) < n:
        mag = 10 ** rng.uniform(-1, 1.5)
        if rng.random() < 0.4 and len(poles) <= n - 2:
            z = rng.uniform(0.1, 0.9)
            poles += [complex(-z * mag, mag * np.sqrt(1 - z * z)), complex(-z * mag, -mag * np.sqrt(1 - z * z))]
        else:
            poles.append(complex(-mag))
    return poles


def plant(n: int, seed: int) -> ct.TransferFunction:
    """A stable order-n plant with poles of modulus 10^[-1, 1.5] and unit DC gain (a transfer function)."""
    den = np.real(np.poly(poles_of(n, seed)))
    return ct.tf([den[-1]], den)


def plant_cascade(n: int, seed: int) -> ct.StateSpace:
    """The same transfer function realised as a cascade of unit-DC-gain first- and second-order sections: a
    well-conditioned user realization, which the plant builder keeps at full order n."""
    poles = poles_of(n, seed)
    secs = []
    i = 0
    while i < n:
        p = poles[i]
        if abs(p.imag) > 0:
            w2, tr = abs(p) ** 2, 2 * p.real
            secs.append((np.array([[0.0, 1.0], [-w2, tr]]), np.array([[0.0], [1.0]]), np.array([[w2, 0.0]])))
            i += 2
        else:
            secs.append((np.array([[p.real]]), np.array([[1.0]]), np.array([[-p.real]])))
            i += 1
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    k = 0
    prev = None
    for As, Bs, Cs in secs:
        m = As.shape[0]
        A[k:k + m, k:k + m] = As
        if prev is None:
            B[k:k + m] = Bs
        else:
            pk, pC = prev
            A[k:k + m, pk:pk + pC.shape[1]] = Bs @ pC
        prev = (k, Cs)
        k += m
    C = np.zeros((1, n))
    C[:, prev[0]:prev[0] + prev[1].shape[1]] = prev[1]
    return ct.ss(A, B, C, 0)


def _design(args: tuple) -> dict:
    n, seed, method, cascade = args
    from hinf_lmi import mixsyn

    G = plant_cascade(n, seed) if cascade else plant(n, seed)
    t = time.perf_counter()
    try:
        d = mixsyn(G, W1, W2, W3, method=method)
    except Exception as exc:  # noqa: BLE001 - a benchmark reports every failure as a row
        return {"status": type(exc).__name__, "time": time.perf_counter() - t, "message": str(exc)[:120]}
    return {"status": d.status, "time": time.perf_counter() - t, "gamma_opt": d.gamma_opt, "gamma": d.gamma,
            "gamma_lower": d.gamma_lower, "gap": d.gamma_gap, "states": d.controller_order,
            "certificate": d.diagnostics.get("stability_certificate"),
            "abscissa": d.diagnostics.get("closed_loop_spectral_abscissa")}


def run(n: int, seed: int, method: str, timeout: float, cascade: bool = False) -> dict:
    """One design in a child process, stopped after ``timeout`` seconds."""
    with mp.get_context("fork").Pool(1) as pool:
        res = pool.apply_async(_design, ((n, seed, method, cascade),))
        try:
            return res.get(timeout=timeout)
        except mp.TimeoutError:
            return {"status": "timeout", "time": timeout}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--orders", type=int, nargs="+", default=[4, 8, 12, 16, 24, 32, 48])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--cascade", action="store_true",
                    help="give G as a full-order cascade StateSpace (kept at order n) instead of a transfer "
                         "function (realised minimal: its numerically non-minimal states are removed)")
    args = ap.parse_args()
    print(f"{'n':>3} {'seed':>4} {'method':>8} {'status':>22} {'γ_opt':>12} {'γ_lower':>12} {'gap':>9} "
          f"{'γ':>12} {'certificate':>12} {'states':>6} {'time s':>8}")
    per_order: dict[int, dict[str, list]] = {}
    for n in args.orders:
        per_order[n] = {"lmi": [], "riccati": []}
        for seed in range(args.seeds):
            rows = {m: run(n, seed, m, args.timeout, args.cascade) for m in ("riccati", "lmi")}
            for m, r in rows.items():
                per_order[n][m].append(r)
                g = r.get("gamma_opt", float("nan"))
                lo = r.get("gamma_lower", float("nan"))
                print(f"{n:>3} {seed:>4} {m:>8} {r['status']:>22} {g:>12.6g} {lo:>12.6g} "
                      f"{r.get('gap', float('nan')):>9.2e} {r.get('gamma', float('nan')):>12.6g} "
                      f"{str(r.get('certificate')):>12} {r.get('states', -1):>6} {r['time']:>8.2f}", flush=True)
            if all("gamma_opt" in r for r in rows.values()):
                a, b = rows["lmi"]["gamma_opt"], rows["riccati"]["gamma_opt"]
                print(f"    γ_opt LMI vs Riccati: relative difference {abs(a - b) / b:.2e}")
    print("\nmedian time per order (s), LMI / Riccati:")
    for n, per in per_order.items():
        tl = statistics.median(r["time"] for r in per["lmi"])
        tr = statistics.median(r["time"] for r in per["riccati"])
        print(f"  n = {n:>2}: LMI {tl:8.2f}  Riccati {tr:8.2f}  ratio {tl / tr:6.1f}")


if __name__ == "__main__":
    main()
