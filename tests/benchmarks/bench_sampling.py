"""Benchmark of the sampling tools on the study's paper design (Eq. 11, tuned weights).

Prints medians over interleaved repeats (same run, same process, warm):
  * continuous synthesis (``hinf_lmi.mixsyn``) against discrete synthesis at 1 kHz (ZOH plant, Tustin weights:
    :func:`experiments.studies.sampling.sampled_problem`, ``hinf_lmi.mixsyn_discrete``), by each route, with
    the ratio discrete / continuous (target ≤ 2);
  * ``hinf-lmi export --format c`` of the 4th-order controller at 1 kHz from a design JSON, including the C
    compile (``cc -std=c99 -O2``) (target < 1 s).
Run:  python tests/benchmarks/bench_sampling.py
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import contextlib
import io
import json
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

warnings.filterwarnings("ignore")
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import hinf_lmi
from experiments.cli import main as cli_main
from experiments.cli.design import design_record
from experiments.models.paper import paper_plant_tf, tuned_weights
from experiments.studies.sampling import sampled_problem

REPEATS = 15
EXPORT_REPEATS = 5
RATIO_TARGET = 2.0
EXPORT_TARGET_S = 1.0


def main() -> None:
    G, W = paper_plant_tf(), tuned_weights()
    Gd, Wd, _ = sampled_problem(G, W, 1000.0)
    cases = {}
    for m in ("riccati", "lmi"):
        cases[f"continuous {m}"] = (lambda m=m: hinf_lmi.mixsyn(G, W["W1"], W["W2"], W["W3"], method=m))
        cases[f"1 kHz {m}"] = (lambda m=m: hinf_lmi.mixsyn_discrete(Gd, Wd["W1"], Wd["W2"], Wd["W3"], method=m))
    for f in cases.values():  # warm-up (imports, cvxpy compilation caches)
        f()
    times: dict[str, list[float]] = {k: [] for k in cases}
    res = {}
    for _ in range(REPEATS):
        for k, f in cases.items():
            t0 = time.perf_counter()
            res[k] = f()
            times[k].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"synthesis of the paper problem (tuned weights), median of {REPEATS}:")
    for k in cases:
        print(f"  {k:18s} {med[k] * 1e3:8.2f} ms   γ = {res[k].gamma:.6f}  status {res[k].status}")
    for m in ("riccati", "lmi"):
        r = med[f"1 kHz {m}"] / med[f"continuous {m}"]
        print(f"  {m}: discrete / continuous = {r:.2f} (target ≤ {RATIO_TARGET:g}: "
              f"{'met' if r <= RATIO_TARGET else 'MISSED'})")
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        print("export: no C compiler on PATH, skipped")
        return
    d = res["continuous lmi"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        dj = tmp / "design.json"
        dj.write_text(json.dumps(design_record("paper_tuned", d)))
        drv = tmp / "main.c"
        drv.write_text('#include "hinf_ctrl.h"\nint main(void){hinf_ctrl_state_t s; hinf_ctrl_init(&s);'
                       'return hinf_ctrl_step(&s, 1.0) != hinf_ctrl_step(&s, 1.0) ? 0 : 1;}\n')
        et = []
        for i in range(EXPORT_REPEATS):
            out = tmp / f"o{i}"
            t0 = time.perf_counter()
            with contextlib.redirect_stdout(io.StringIO()):
                rc = cli_main(["export", "--design", str(dj), "--rate", "1000", "--format", "c",
                               "--bandwidth", "100", "--out", str(out)])
            subprocess.run([cc, "-std=c99", "-O2", "-o", str(out / "prog"), str(drv), str(out / "hinf_ctrl.c"),
                            f"-I{out}"], check=True, capture_output=True)
            et.append(time.perf_counter() - t0)
            assert rc == 0
        m = statistics.median(et)
        print(f"export (CLI, {d.K.nstates}th order, 1 kHz) + compile, median of {EXPORT_REPEATS}: {m * 1e3:.0f} ms "
              f"(target < {EXPORT_TARGET_S:g} s: {'met' if m < EXPORT_TARGET_S else 'MISSED'})")


if __name__ == "__main__":
    main()
