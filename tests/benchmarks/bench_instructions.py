"""Instructions executed per re-design of the paper problem, counted by valgrind (callgrind).

The re-design target of ``bench_synthesis.py`` is a wall-clock time, and on a shared 2-core machine the same tree's
re-design moves from 6 to 12 ms within minutes.  The number of instructions does not move with the machine's load:
it compares two trees, or two changes, without interleaving runs.  It is counted as
``(Ir(N_LONG) − Ir(N_SHORT)) / (N_LONG − N_SHORT)`` over two processes that each import the package, make one first
design and then ``N_SHORT`` or ``N_LONG`` re-designs of same-structure plants with new numbers (the loop of
``bench_synthesis.py``), so that imports and the first design cancel.

Needs ``valgrind`` on the PATH (it is not a dependency of hinf-lmi; the script says so and exits when it is absent).
With ``--other PATH`` it also counts the checkout at PATH (e.g. a ``git worktree`` of the previous commit) in the
same run and prints the ratio.  Takes about a minute per tree on this 2-core machine (the two processes of a tree
run in parallel).

Run:  python tests/benchmarks/bench_instructions.py [--other /path/to/other/checkout]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

N_SHORT, N_LONG = 5, 25

_LOOP = """
import os, sys
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import warnings; warnings.filterwarnings("ignore")
import control as ct, numpy as np
from hinf_lmi import mixsyn
G = ct.tf([0.0119], [1, 563.33, 1.809]); W1, W2, W3 = ct.tf([0.09, 1], [1, 0.2]), 0.1, ct.tf([2.522], [1, 0.23])
mixsyn(G, W1, W2, W3)
rng = np.random.default_rng(0)
for _ in range(int(sys.argv[1])):
    a, b = 563.33 * (1 + 0.2 * rng.standard_normal()), 1.809 * (1 + 0.2 * rng.standard_normal())
    mixsyn(ct.tf([0.0119 * (1 + 0.1 * rng.standard_normal())], [1, abs(a), abs(b)]), W1, W2, W3)
"""


def _total(out: Path) -> int:
    """The program's total instruction count from a callgrind output file."""
    for line in out.read_text().splitlines():
        if line.startswith(("summary:", "totals:")):
            return int(line.split()[1])
    raise RuntimeError(f"no instruction total in {out}")


def instructions_per_redesign(tree: Path) -> float:
    """Instructions per re-design of the checkout ``tree`` (its ``hinf_lmi`` first on the path)."""
    with tempfile.TemporaryDirectory(prefix="hinf-lmi-ir-") as tmp:
        script = Path(tmp) / "loop.py"
        script.write_text(_LOOP)
        env = dict(os.environ, PYTHONPATH=str(tree), PYTHONHASHSEED="0")   # same dict layouts in every run
        procs, outs = [], []
        for n in (N_SHORT, N_LONG):
            out = Path(tmp) / f"callgrind.{n}"
            outs.append(out)
            procs.append(subprocess.Popen(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                                           sys.executable, str(script), str(n)], cwd=tree, env=env,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        for p in procs:
            if p.wait() != 0:
                raise RuntimeError(f"valgrind run failed in {tree} (exit {p.returncode})")
        short, long_ = (_total(o) for o in outs)
    return (long_ - short) / (N_LONG - N_SHORT)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--other", type=Path, help="another checkout to count in the same run (ratio printed)")
    args = parser.parse_args()
    if shutil.which("valgrind") is None:
        print("valgrind is not installed: this benchmark counts instructions with valgrind's callgrind tool",
              file=sys.stderr)
        return 1
    here = Path(__file__).resolve().parents[2]
    ir = instructions_per_redesign(here)
    print(f"this tree ({here}): {ir / 1e6:.2f} M instructions per re-design")
    if args.other is not None:
        other = args.other.resolve()
        if not (other / "hinf_lmi" / "__init__.py").is_file():
            print(f"--other {other} is not a checkout of hinf-lmi (no hinf_lmi/__init__.py)", file=sys.stderr)
            return 2
        ir_other = instructions_per_redesign(other)
        print(f"other tree ({other}): {ir_other / 1e6:.2f} M instructions per re-design")
        print(f"ratio this / other = {ir / ir_other:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
