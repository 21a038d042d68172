"""Benchmark of both synthesis routes (``hinf_lmi.hinfsyn``, method "lmi" and "riccati") on COMPleib plants.

COMPleib (F. Leibfritz, "COMPleib: COnstrained Matrix-optimization Problem library — a collection of test examples
for nonlinear semidefinite programs, control system design and related problems", Tech. report, Univ. Trier, 2004)
is a MATLAB file, ``COMPleib.m`` (version 1.1, sha256 ``ac65f268…4bc5``; a copy is ``COMPlib_r1_1/COMPleib.m`` of
the public GitHub repository xi1ngang/Hinf-structured-output-Feedback), not shipped here: pass its path.  The plants
whose definition uses literal matrices, elementary functions (``zeros``, ``eye``, ``diag``, ``blkdiag``,
``spdiags``, ``size`` …), ranges ``a:b`` and ``a:s:b``, indexed assignments ``X(i, j:k) = …`` and ``for`` loops are
read by a small evaluator of that MATLAB subset (81 of the 168; the others ``load`` .mat data files that COMPleib.m
does not contain and are skipped and listed).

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
import scipy.linalg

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
             "full": lambda x: np.asarray(x, dtype=float), "spdiags": lambda *a: _spdiags(*a),
             "blkdiag": lambda *a: scipy.linalg.block_diag(*[np.atleast_2d(x) for x in a]),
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

    def rexpr(self):
        """An expression or a range ``a:b`` / ``a:step:b`` (the colon binds loosest, as in MATLAB)."""
        a = self.expr()
        if self.peek()[1] != ":":
            return a
        self.take()
        b = self.expr()
        if self.peek()[1] == ":":
            self.take()
            return _range(a, self.expr(), b)
        return _range(a, b)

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
            op = self.take()[1]
            w = self.unary()
            if np.size(v) == 1:        # a 1×1 result of indexing is a scalar
                v = float(np.ravel(v)[0])
            if np.ndim(v) != 0 and op == "^":
                raise Unsupported("matrix power")
            v = np.asarray(v, dtype=float) ** w if np.ndim(v) else v ** w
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
                out.append(self.rexpr())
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
            v = self.rexpr()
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
                shape = np.atleast_2d(a[0]).shape
                return float(shape[int(a[1]) - 1]) if len(a) > 1 else np.array([[float(shape[0]), float(shape[1])]])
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
            row.append(self.rexpr())
        rows.append(row)
        self.depth -= 1
        blocks = [[np.atleast_2d(np.asarray(x, dtype=float)) for x in r] for r in rows if r]
        blocks = [[b for b in r if b.size] for r in blocks]
        blocks = [r for r in blocks if r]
        if not blocks:
            return np.zeros((0, 0))
        return np.vstack([np.hstack(r) for r in blocks])


def _dims(a):
    if len(a) == 1 and np.size(a[0]) == 2:      # zeros(size(A))
        return tuple(int(x) for x in np.ravel(a[0]))
    if len(a) == 1:
        return (int(a[0]), int(a[0]))
    return tuple(int(x) for x in a)


def _spdiags(cols, diags, m, n):
    """MATLAB's ``spdiags(B, d, m, n)`` as a dense matrix: column k of B on diagonal d[k] (m ≥ n convention: the
    element of row j of B goes to column j)."""
    cols = np.atleast_2d(cols)
    if cols.shape[0] == 1 and np.size(diags) > 1:
        cols = cols.T
    out = np.zeros((int(m), int(n)))
    for k, d in enumerate(np.ravel(diags)):
        d = int(d)
        for j in range(int(n)):
            i = j - d
            if 0 <= i < int(m) and j < cols.shape[0]:
                out[i, j] = cols[j, k]
    return out


def _range(a, b, step=1.0):
    """MATLAB's ``a:step:b`` as a row vector."""
    a, b, step = float(a), float(b), float(step)
    if step == 0 or (b - a) / step < 0:
        return np.zeros((1, 0))
    k = int(np.floor((b - a) / step + 1e-10))
    return (a + step * np.arange(k + 1)).reshape(1, -1)


def _index(v, args):
    v = np.atleast_2d(v)

    def conv(a):
        if isinstance(a, slice):
            return a
        return np.atleast_1d(np.rint(np.asarray(a, dtype=float)).astype(int)).ravel() - 1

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


def _value(text: str, env: dict, s: str):
    p = _Parser(_tokens(text), env)
    val = p.rexpr()
    if p.peek()[0] != "end":
        raise Unsupported(f"trailing tokens in {s[:30]!r}")
    return val


def _assign_indexed(env: dict, name: str, index_text: str, val, s: str) -> None:
    """``X(i, j) = val`` (scalars, index vectors, ranges or ``:``), growing X with zeros as MATLAB does."""
    p = _Parser(_tokens(index_text), env)
    args = p.args()
    if p.peek()[0] != "end":
        raise Unsupported(f"trailing tokens in {s[:30]!r}")
    X = np.atleast_2d(np.asarray(env.get(name, np.zeros((0, 0))), dtype=float)).copy()
    v = np.asarray(val, dtype=float)
    if len(args) == 1:       # linear index of a vector
        if isinstance(args[0], slice):
            raise Unsupported(f"statement {s[:30]!r}")
        idx = np.rint(np.ravel(args[0])).astype(int) - 1
        flat = X.ravel(order="F") if X.size else np.zeros(0)
        if idx.max() >= flat.size:
            flat = np.concatenate([flat, np.zeros(idx.max() + 1 - flat.size)])
        flat[idx] = np.ravel(v)
        env[name] = flat.reshape(-1, 1) if X.shape[1] <= 1 else flat.reshape(1, -1)
        return
    if len(args) != 2:
        raise Unsupported(f"statement {s[:30]!r}")
    idx = []
    for k, a in enumerate(args):
        if isinstance(a, slice):
            size = X.shape[k] if X.size else (np.atleast_2d(v).shape[k] if v.ndim else 1)
            idx.append(np.arange(size))
        else:
            idx.append(np.rint(np.ravel(a)).astype(int) - 1)
    rows, cols = idx
    need = (max(X.shape[0], rows.max() + 1 if rows.size else 0), max(X.shape[1], cols.max() + 1 if cols.size else 0))
    if need != X.shape:
        G = np.zeros(need)
        G[:X.shape[0], :X.shape[1]] = X
        X = G
    X[np.ix_(rows, cols)] = v if v.ndim == 0 else np.atleast_2d(v).reshape(rows.size, cols.size)
    env[name] = X


def _block_end(stmts: list[str], start: int) -> int:
    """Index of the ``end`` closing the ``for``/``if``/``while`` opened at ``stmts[start]``."""
    depth = 0
    for k in range(start, len(stmts)):
        s = stmts[k].strip()
        if re.match(r"(for|if|while)\b", s):
            depth += 1
        elif re.fullmatch(r"end", s):
            depth -= 1
            if depth == 0:
                return k
    raise Unsupported("unterminated block")


def _run(stmts: list[str], env: dict) -> None:
    k = 0
    while k < len(stmts):
        s = stmts[k].strip()
        k += 1
        m = re.match(r"\[\s*(\w+)\s*,\s*(\w+)\s*\]\s*=\s*size\((\w+)\)$", s)
        if m:
            shape = np.atleast_2d(env[m.group(3)]).shape
            env[m.group(1)], env[m.group(2)] = float(shape[0]), float(shape[1])
            continue
        m = re.match(r"for\s+(\w+)\s*=(.*)$", s)
        if m:
            end = _block_end(stmts, k - 1)
            for value in np.ravel(_value(m.group(2), env, s)):
                env[m.group(1)] = float(value)
                _run(stmts[k:end], env)
            k = end + 1
            continue
        if s == "end":            # closes an enclosing block of the file (the plant sections are not nested)
            continue
        if re.match(r"(load|if|while|else|disp|save|clear)\b", s):
            raise Unsupported(f"statement {s[:30]!r}")
        m = re.match(r"(\w+)\s*(\([^=]*\))\s*=(?!=)(.*)$", s, re.DOTALL)
        if m:
            _assign_indexed(env, m.group(1), m.group(2), _value(m.group(3), env, s), s)
            continue
        m = re.match(r"(\w+)\s*=(?!=)(.*)$", s, re.DOTALL)
        if not m:
            raise Unsupported(f"statement {s[:30]!r}")
        env[m.group(1)] = _value(m.group(2), env, s)


def _execute(block: str, env: dict) -> None:
    _run(list(_statements(block)), env)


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
