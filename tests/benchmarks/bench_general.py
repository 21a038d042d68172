"""Benchmark of both synthesis routes (``hinf_lmi.hinfsyn``, method "lmi" and "riccati") on COMPleib plants.

COMPleib (F. Leibfritz, "COMPleib: COnstrained Matrix-optimization Problem library — a collection of test examples
for nonlinear semidefinite programs, control system design and related problems", Tech. report, Univ. Trier, 2004)
is a MATLAB file, ``COMPleib.m`` (version 1.1), not shipped here: pass its path.  The plants whose definition
uses only literal matrices and elementary functions are read by a small evaluator of that MATLAB subset (those that
``load`` a .mat file or use other constructs are skipped and listed).

For each plant with ``n ≤ --max-n`` and each route it prints γ_opt, the lower bound γ_lower, the achieved γ of the
verified controller, the design's status and the time — each design in a child process killed after ``--timeout``
seconds — beside ``control.hinfsyn`` (SLICOT SB10AD; only on regular plants, in a child process killed after
20 s — SB10AD hangs on some plants —, ``inf`` then), and a tally of "ok" per route on regular and singular plants.

Run:  python tests/benchmarks/bench_general.py /path/to/COMPleib.m [--max-n 12] [NAME ...]
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import multiprocessing
import re
import sys
import time
import warnings
from typing import ClassVar

import control as ct
import numpy as np

import hinf_lmi
from hinf_lmi.errors import HinfLmiError

_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<id>[A-Za-z_]\w*)|"
                    r"(?P<op>\.\*|\./|\.\^|\.'|[-+*/^'(),;:=\[\]]))")


class Unsupported(Exception):
    """A construct outside the evaluated MATLAB subset."""


def _tokens(stmt: str) -> list[tuple[str, str, bool]]:
    """(kind, text, preceded_by_space) tokens of one statement."""
    out, pos = [], 0
    while pos < len(stmt):
        m = _TOKEN.match(stmt, pos)
        if not m or m.end() == pos:
            if stmt[pos:].strip() == "":
                break
            raise Unsupported(f"cannot tokenise {stmt[pos:pos + 20]!r}")
        space = m.start(m.lastgroup) > pos
        kind = m.lastgroup
        out.append((kind, m.group(kind), space))
        pos = m.end()
    return out


class _Parser:
    """Recursive-descent evaluator of MATLAB expressions (numbers, variables, + − * / ^ ', [ ], indexing, a few
    functions).  Inside brackets a space followed by an unspaced unary sign separates elements, as in MATLAB."""

    FUNCS: ClassVar[dict] = {"zeros": lambda *a: np.zeros(_dims(a)), "ones": lambda *a: np.ones(_dims(a)),
             "eye": lambda *a: np.eye(*[int(x) for x in _dims(a)]), "sqrt": np.sqrt, "exp": np.exp,
             "sin": np.sin, "cos": np.cos, "abs": np.abs, "diag": lambda x: np.diag(np.ravel(x)) if np.ndim(x) < 2
             or 1 in np.shape(x) else np.diag(x).reshape(-1, 1), "inv": np.linalg.inv, "pi": lambda: np.pi}

    def __init__(self, toks, env):
        self.t, self.i, self.env, self.depth = toks, 0, env, 0

    def peek(self, k=0):
        return self.t[self.i + k] if self.i + k < len(self.t) else ("end", "", False)

    def take(self, text=None):
        tok = self.peek()
        if text is not None and tok[1] != text:
            raise Unsupported(f"expected {text!r}, got {tok[1]!r}")
        self.i += 1
        return tok

    def expr(self):
        v = self.term()
        while self.peek()[1] in ("+", "-") and not self._separator():
            op = self.take()[1]
            w = self.term()
            v = v + w if op == "+" else v - w
        return v

    def _separator(self) -> bool:
        """Inside brackets: ``a -b`` (space before the sign, none after) separates two elements."""
        if self.depth == 0:
            return False
        tok, nxt = self.peek(), self.peek(1)
        return tok[2] and not nxt[2]

    def term(self):
        v = self.unary()
        while self.peek()[1] in ("*", "/", ".*", "./"):
            op = self.take()[1]
            w = self.unary()
            if op == "*":
                v = v * w if np.ndim(v) == 0 or np.ndim(w) == 0 else np.asarray(v) @ np.asarray(w)
            elif op == "/":
                if np.ndim(w) != 0:
                    raise Unsupported("matrix right division")
                v = v / w
            elif op == ".*":
                v = v * w
            else:
                v = v / w
        return v

    def unary(self):
        if self.peek()[1] in ("-", "+"):
            op = self.take()[1]
            v = self.unary()
            return -v if op == "-" else v
        return self.power()

    def power(self):
        v = self.postfix()
        if self.peek()[1] in ("^", ".^"):
            self.take()
            w = self.unary()
            if np.ndim(v) != 0:
                raise Unsupported("matrix power")
            v = v ** w
        return v

    def postfix(self):
        v = self.primary()
        while True:
            tok = self.peek()
            if tok[1] in ("'", ".'") and not tok[2]:
                self.take()
                v = np.transpose(np.atleast_2d(v)) if np.ndim(v) else v
            else:
                return v

    def args(self):
        self.take("(")
        saved, self.depth = self.depth, 0
        out = []
        while self.peek()[1] != ")":
            if self.peek()[1] == ":" and self.peek(1)[1] in (",", ")"):
                self.take()
                out.append(slice(None))
            else:
                a = self.expr()
                if self.peek()[1] == ":":
                    self.take()
                    b = self.expr()
                    a = ("range", a, b)
                out.append(a)
            if self.peek()[1] == ",":
                self.take()
        self.take(")")
        self.depth = saved
        return out

    def primary(self):
        kind, text, _sp = self.peek()
        if kind == "num":
            self.take()
            return float(text)
        if text == "(":
            self.take()
            saved, self.depth = self.depth, 0
            v = self.expr()
            self.depth = saved
            self.take(")")
            return v
        if text == "[":
            return self.matrix()
        if kind == "id":
            self.take()
            if text in self.env:
                v = self.env[text]
                if self.peek()[1] == "(" and not self.peek()[2]:
                    return _index(v, self.args())
                return v
            if text in self.FUNCS:
                a = self.args() if self.peek()[1] == "(" else []
                return self.FUNCS[text](*a)
            if text == "size":
                a = self.args()
                return float(np.atleast_2d(a[0]).shape[int(a[1]) - 1])
            raise Unsupported(f"unknown name {text!r}")
        raise Unsupported(f"unexpected {text!r}")

    def matrix(self):
        self.take("[")
        self.depth += 1
        rows, row = [], []
        while True:
            tok = self.peek()
            if tok[1] == "]":
                self.take()
                break
            if tok[1] == ";":
                self.take()
                rows.append(row)
                row = []
                continue
            if tok[1] == ",":
                self.take()
                continue
            if tok[0] == "end":
                raise Unsupported("unterminated bracket")
            row.append(self.expr())
        rows.append(row)
        self.depth -= 1
        blocks = [[np.atleast_2d(np.asarray(x, dtype=float)) for x in r] for r in rows if r]
        blocks = [[b for b in r if b.size] for r in blocks]
        blocks = [r for r in blocks if r]
        if not blocks:
            return np.zeros((0, 0))
        return np.vstack([np.hstack(r) for r in blocks])


def _dims(a):
    if len(a) == 1:
        return (int(a[0]), int(a[0]))
    return tuple(int(x) for x in a)


def _index(v, args):
    v = np.atleast_2d(v)

    def conv(a):
        if isinstance(a, slice):
            return a
        if isinstance(a, tuple):
            return slice(int(a[1]) - 1, int(a[2]))
        return np.atleast_1d(np.asarray(a, dtype=int)).ravel() - 1

    if len(args) == 1:
        return v.ravel(order="F")[conv(args[0])]
    r, c = conv(args[0]), conv(args[1])
    out = v[r][:, c] if not isinstance(r, slice) and not isinstance(c, slice) else v[r, c] if isinstance(
        r, slice) and isinstance(c, slice) else (v[r, :][:, c] if isinstance(c, slice) else v[r][:, c])
    return np.atleast_2d(out)


def _statements(block: str):
    text = re.sub(r"%[^\n]*", "", block)
    text = re.sub(r"\.\.\.[^\n]*\n", " ", text)
    depth, paren, cur = 0, 0, []
    for ch in text:
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "(":
            paren += 1
        elif ch == ")":
            paren -= 1
        if depth == 0 and paren == 0 and ch in ";\n,":
            if "".join(cur).strip():
                yield "".join(cur)
            cur = []
            continue
        cur.append(";" if depth > 0 and ch == "\n" else ch)
    if "".join(cur).strip():
        yield "".join(cur)


def _execute(block: str, env: dict) -> None:
    for stmt in _statements(block):
        s = stmt.strip()
        m = re.match(r"\[\s*(\w+)\s*,\s*(\w+)\s*\]\s*=\s*size\((\w+)\)$", s)
        if m:
            shape = np.atleast_2d(env[m.group(3)]).shape
            env[m.group(1)], env[m.group(2)] = float(shape[0]), float(shape[1])
            continue
        if re.match(r"(load|if|for|while|end|else|disp|save|clear)\b", s):
            raise Unsupported(f"statement {s[:30]!r}")
        m = re.match(r"(\w+)\s*=(?!=)(.*)$", s, re.DOTALL)
        if not m:
            raise Unsupported(f"statement {s[:30]!r}")
        p = _Parser(_tokens(m.group(2)), env)
        val = p.expr()
        if p.peek()[0] != "end":
            raise Unsupported(f"trailing tokens in {s[:30]!r}")
        env[m.group(1)] = val


def read_compleib(path: str) -> tuple[dict, dict]:
    """The plants of COMPleib.m that the evaluator can read: ``{name: (A, B1, B2, C1, C2, D11, D12, D21)}``, and
    ``{name: reason}`` for the others."""
    with open(path) as fh:
        src = fh.read()
    heads = list(re.finditer(r"if\s*\(\s*strmatch\('(\w+)',\s*ex\s*,\s*'exact'\)\s*\)", src))
    tail_at = src.rfind("%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%")   # the defaults section after the last plant
    plants, skipped = {}, {}
    for k, h in enumerate(heads):
        end = heads[k + 1].start() if k + 1 < len(heads) else tail_at
        body = src[h.end():end]
        body = body[:body.rfind("end")]
        env = {"B1": np.zeros((0, 0)), "C1": np.zeros((0, 0)), "D11": np.zeros((0, 0)), "D12": np.zeros((0, 0)),
               "D21": np.zeros((0, 0))}
        try:
            _execute(body, env)
            nx = np.atleast_2d(env["A"]).shape[0]
            if np.atleast_2d(env["B1"]).size == 0:     # COMPleib's defaults for plants without performance data
                nu = np.atleast_2d(env["B"]).shape[1]
                env["B1"], env["C1"] = np.eye(nx), np.eye(nx)
                env["D12"] = np.vstack([np.zeros((nx - nu, nu)), np.eye(nu)])
                ny = np.atleast_2d(env["C"]).shape[0]
                env["D11"], env["D21"] = np.zeros((nx, nx)), np.zeros((ny, nx))
            mats = tuple(np.atleast_2d(np.asarray(env[k2], dtype=float))
                         for k2 in ("A", "B1", "B", "C1", "C", "D11", "D12", "D21"))
            plants[h.group(1)] = mats
        except (Unsupported, KeyError, ValueError, IndexError, TypeError, np.linalg.LinAlgError) as exc:
            skipped[h.group(1)] = str(exc)[:60]
    return plants, skipped


def _hinfsyn_gamma(abcd, ny, nu) -> float:
    try:
        return float(ct.hinfsyn(ct.ss(*abcd), ny, nu)[2])
    except Exception:  # noqa: BLE001 - any failure of the reference is reported as nan
        return float("nan")


def _slycot_gamma(P, ny, nu, timeout: float = 20.0) -> float:
    """``control.hinfsyn``'s γ in a child process (SLICOT SB10AD hangs on some plants, e.g. unstabilizable ones)."""
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as pool:
        abcd = tuple(np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))   # StateSpace does not pickle
        res = pool.apply_async(_hinfsyn_gamma, (abcd, ny, nu))
        try:
            return res.get(timeout=timeout)
        except multiprocessing.TimeoutError:
            pool.terminate()
            return float("inf")


def _regular(m) -> bool:
    """D12 of full column rank and D21 of full row rank."""
    D12, D21 = m[6], m[7]
    return (np.linalg.matrix_rank(D12, tol=1e-10) == D12.shape[1]
            and np.linalg.matrix_rank(D21, tol=1e-10) == D21.shape[0])


def _plant(m):
    A, B1, B2, C1, C2, D11, D12, D21 = m
    ny, nu = C2.shape[0], B2.shape[1]
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, np.zeros((ny, nu))]]))


def _design(abcd, ny, nu, method) -> tuple:
    """``hinf_lmi.hinfsyn`` by one route: (γ_opt, γ_lower, achieved γ, status, attained) or the error class."""
    try:
        d = hinf_lmi.hinfsyn(ct.ss(*abcd), ny, nu, method=method)
    except HinfLmiError as exc:
        return (np.nan, np.nan, np.nan, type(exc).__name__, True)
    return (d.gamma_opt, d.gamma_lower, d.gamma, d.status, bool(d.diagnostics.get("attained", True)))


def _bounded(fn, args, timeout: float):
    """``fn(*args)`` in a child process, ``None`` after ``timeout`` seconds (the child is killed)."""
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as pool:
        res = pool.apply_async(fn, args)
        try:
            return res.get(timeout=timeout)
        except multiprocessing.TimeoutError:
            pool.terminate()
            return None


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("compleib", help="path to COMPleib.m (version 1.1)")
    ap.add_argument("names", nargs="*", help="plants to run (default: all readable with n <= --max-n)")
    ap.add_argument("--max-n", type=int, default=12)
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per design and route (default 120)")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore")
    plants, skipped = read_compleib(args.compleib)
    names = args.names or [k for k, m in plants.items() if m[0].shape[0] <= args.max_n]
    print(f"read {len(plants)} plants, skipped {len(skipped)}: {sorted(skipped)}")
    print(f"{'plant':8s} {'n':>3s} {'reg':>3s} {'route':>7s} {'gamma_opt':>12s} {'gamma_low':>12s} {'achieved':>12s} "
          f"{'status':>22s} {'t[s]':>7s}")
    tally: dict = {}
    for name in names:
        m = plants[name]
        P = _plant(m)
        ny, nu = m[4].shape[0], m[2].shape[1]
        abcd = tuple(np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))   # StateSpace does not pickle
        reg = _regular(m)
        for method in ("lmi", "riccati"):
            t0 = time.perf_counter()
            r = _bounded(_design, (abcd, ny, nu, method), args.timeout)
            dt = time.perf_counter() - t0
            g, gl, ga, status, attained = r if r is not None else (np.nan, np.nan, np.nan, "timeout", True)
            label = status + ("*" if not attained else "")
            tally.setdefault((method, reg), []).append(status)
            print(f"{name:8s} {m[0].shape[0]:3d} {'y' if reg else 'n':>3s} {method:>7s} {g:12.6g} {gl:12.6g} "
                  f"{ga:12.6g} {label:>22s} {dt:7.2f}")
            sys.stdout.flush()
        t0 = time.perf_counter()
        gs = _slycot_gamma(P, ny, nu) if reg else np.nan
        print(f"{name:8s} {'':3s} {'':3s} {'slycot':>7s} {float(gs):12.6g} {'':12s} {'':12s} {'':22s} "
              f"{time.perf_counter() - t0:7.2f}")
    print("status: the HinfDesign status (ok = certified stable, achieved γ within γ_b, γ_opt within 1e-4 of the "
          "lower bound; gamma_gap = not proved near the optimum; unverified / unstable / fast_poles), an error class "
          "name when the route raised it, or timeout; * = infimum not attained (singular problem)")
    for (method, reg), st in sorted(tally.items()):
        print(f"{method:8s} {'regular' if reg else 'singular':9s}: {st.count('ok')} ok of {len(st)}  "
              f"({', '.join(f'{k} {st.count(k)}' for k in sorted(set(st)) if k != 'ok')})")


if __name__ == "__main__":
    main()
