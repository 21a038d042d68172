"""Automatic search of mixed-sensitivity weights that meet margin and tracking specs.

This is the automatic version of the MAGSHAPE loop the seed paper ran by hand (its Sec. 4.4: weights tuned
"so that desirable gain and phase margin could be achieved").  Candidate weight sets are drawn
deterministically by Latin-hypercube sampling in log coordinates (McKay, Beckman and Conover, "A comparison
of three methods for selecting values of input variables", *Technometrics* 21(2):239-245, 1979;
``scipy.stats.qmc.LatinHypercube``) over the corners of the standard mixed-sensitivity shapes
(Skogestad and Postlethwaite, *Multivariable Feedback Control*, 2nd ed., Sec. 3.4.6 and 9.3.6):

* ``W1 = makeweight(dc1, wb, hf1)`` -- low-pass on S: ``|S(0)| <= gamma/dc1``, bandwidth about ``wb``;
* ``W2 = w2`` -- constant on KS: ``|KS| <= gamma/w2`` (the control-effort limit);
* ``W3 = makeweight(dc3, r3*wb, hf3)`` -- high-pass on T (small at low, large at high frequency),
  crossing 1 at ``r3`` times the bandwidth: roll-off and robustness to multiplicative uncertainty.

Each candidate is synthesised by :func:`hinf_lmi.mixsyn` (LMI method; all candidates share one structure so
the compiled cvxpy problem is reused), and only verified designs (``status == "ok"``) are measured: gain
and phase margins and bandwidth by :func:`hinf_lmi.margins`, ``|S(0)|`` and the peak of ``|KS|`` by
:func:`hinf_lmi.hinf_norm`, and step overshoot and 2 % settling time of ``T`` from the closed-form modal
step response ``y(t) = D + sum_i r_i (exp(lambda_i t) - 1)``.  The feasible candidate of highest bandwidth
(or shortest settling, see :attr:`TuneSpec.objective`) is returned, with every candidate and the Pareto
front of bandwidth against robustness.
"""

from __future__ import annotations

import dataclasses
import math
import time

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser, packaged as tomli
    import tomli as tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control
import numpy as np
import scipy.stats.qmc

from hinf_lmi import HinfDesign, hinf_norm, loop_functions, margins, mixsyn
from hinf_lmi.errors import ConfigError, HinfLmiError, InfeasibleError, InputError
from hinf_lmi.parallel import worker_initializer
from hinf_lmi.plant import as_statespace

from .makeweight import makeweight

__all__ = [
    "TuneSpec",
    "SearchSpace",
    "TuneResult",
    "TuneInfeasibleError",
    "tune",
    "evaluate_weights",
    "build_weights",
    "step_metrics",
    "REQUIREMENTS",
]

#: Settling band of the step response (fraction of the final value), the usual 2 % criterion.
SETTLING_BAND = 0.02
#: Number of time samples of the step response.
STEP_SAMPLES = 2000
#: Modes whose step residue is below this fraction of the final value do not set the step horizon.
MODE_RESIDUE_RTOL = 1e-4
#: Eigenvector condition number above which the modal step formula is replaced by exact ZOH stepping.
MODAL_COND_MAX = 1e8

#: The requirements checked for every candidate, in the order they are reported.
REQUIREMENTS = ("verified", "gamma", "gm", "pm", "s0", "overshoot", "ks", "settling", "bandwidth")


class TuneInfeasibleError(InfeasibleError):
    """No candidate of the weight search met the spec.

    Attributes
    ----------
    closest_requirement : str
        The requirement that the best candidate violated (the one "failed closest").
    best : dict or None
        The best candidate found (smallest worst normalised violation), as in :attr:`TuneResult.candidates`.
    candidates : list of dict
        Every candidate tried.
    """

    def __init__(self, message: str, closest_requirement: str, best: dict | None, candidates: list[dict]):
        super().__init__(message)
        self.closest_requirement = closest_requirement
        self.best = best
        self.candidates = candidates


# --------------------------------------------------------------------------------------------- spec
@dataclass(frozen=True)
class TuneSpec:
    """Closed-loop requirements of the weight search.

    Attributes
    ----------
    gamma_max : float
        Largest verified closed-loop H-infinity norm ``gamma`` accepted (1: every weighted bound holds).
    gm_min_db : float
        Smallest gain margin in dB.
    pm_min_deg : float
        Smallest phase margin in degrees.
    s0_max : float
        Largest ``|S(0)|``, the steady-state error of a unit step (0.01 = 1 %).
    overshoot_max : float
        Largest step overshoot of ``T`` as a fraction of the final value (0.05 = 5 %).
    ks_max : float
        Largest peak ``|K S|`` (control effort per unit reference, the peak-``|u|`` proxy).  The paper plant
        has DC gain 0.0119/1.809 = 0.0066 and a pole at 563 rad/s, so a loop of bandwidth ``wb`` needs
        ``|K| ~ 4.7e4 wb``; the default 1e6 allows bandwidths up to about 20 rad/s.
    settling_max : float
        Largest 2 % settling time in seconds (``inf``: no limit).
    objective : str
        ``"bandwidth"`` (highest closed-loop bandwidth, default) or ``"settling"`` (shortest settling time)
        among the feasible candidates.
    """

    gamma_max: float = 1.0
    gm_min_db: float = 6.0
    pm_min_deg: float = 45.0
    s0_max: float = 0.01
    overshoot_max: float = 0.05
    ks_max: float = 1e6
    settling_max: float = math.inf
    objective: str = "bandwidth"

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "objective":
                if v not in ("bandwidth", "settling"):
                    raise ConfigError(f"TuneSpec.objective = {v!r}; use 'bandwidth' or 'settling'")
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(float(v)):
                raise ConfigError(f"TuneSpec.{f.name} = {v!r} must be a number")
            if f.name in ("gamma_max", "s0_max", "overshoot_max", "ks_max", "settling_max") and v <= 0:
                raise ConfigError(f"TuneSpec.{f.name} = {v!r} must be > 0")
            if f.name != "settling_max" and not math.isfinite(float(v)):
                raise ConfigError(f"TuneSpec.{f.name} = {v!r} must be finite (only settling_max may be inf: "
                                  "no settling requirement)")
            object.__setattr__(self, f.name, float(v))

    @classmethod
    def from_dict(cls, data: dict) -> TuneSpec:
        """Build a spec from a mapping; an unknown key raises :class:`ConfigError` naming it."""
        if not isinstance(data, dict):
            raise ConfigError(f"tune spec must be a table/mapping, got {type(data).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        for key in data:
            if key not in known:
                raise ConfigError(f"tune spec: unknown key {key!r}; known keys are {sorted(known)}")
        return cls(**data)

    @classmethod
    def from_toml(cls, path: str | Path) -> TuneSpec:
        """Read a spec from a TOML file (keys at top level or under a ``[spec]`` table).

        Raises
        ------
        ConfigError
            If the file is missing, is not valid TOML, or has an unknown key or a bad value.
        """
        p = Path(path)
        try:
            data = tomllib.loads(p.read_text())
        except FileNotFoundError as exc:
            raise ConfigError(f"tune spec file {str(p)!r} does not exist") from exc
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(f"cannot read tune spec file {str(p)!r}: {exc}") from exc
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"tune spec file {str(p)!r} is not valid TOML: {exc}") from exc
        if set(data) == {"spec"} and isinstance(data["spec"], dict):
            data = data["spec"]
        return cls.from_dict(data)


def _range(name: str, r: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(r[0]), float(r[1]))
    except (TypeError, ValueError, IndexError) as exc:
        raise InputError(f"SearchSpace.{name} must be a (low, high) pair, got {r!r}") from exc
    if not (0 < lo <= hi < math.inf):
        raise InputError(f"SearchSpace.{name} = {r!r} must satisfy 0 < low <= high < inf")
    return lo, hi


@dataclass(frozen=True)
class SearchSpace:
    """Ranges (sampled log-uniformly) of the weight parameters searched by :func:`tune`.

    Attributes
    ----------
    w1_dc, w1_crossover, w1_hf : (float, float)
        ``W1 = makeweight(dc, crossover, hf)``: DC gain (>= 1/s0_max to ask for the steady-state error),
        crossover = desired bandwidth in rad/s, high-frequency gain (< 1: allowed peak of S is gamma/hf).
    w3_dc, w3_ratio, w3_hf : (float, float)
        ``W3 = makeweight(dc, ratio * w1_crossover, hf)``: a high-pass on T, ``dc < 1 < hf``.
    w2 : (float, float)
        Constant ``W2`` level, ``|KS| <= gamma/W2``.
    n_candidates : int
        Number of Latin-hypercube samples.
    order : int
        Order of W1 and W3 (``makeweight(order=...)``).
    """

    w1_dc: tuple[float, float] = (100.0, 1e4)
    w1_crossover: tuple[float, float] = (0.3, 30.0)
    w1_hf: tuple[float, float] = (0.3, 0.7)
    w3_dc: tuple[float, float] = (0.1, 0.7)
    w3_ratio: tuple[float, float] = (3.0, 30.0)
    w3_hf: tuple[float, float] = (10.0, 1000.0)
    w2: tuple[float, float] = (1e-7, 1e-5)
    n_candidates: int = 64
    order: int = 1

    def __post_init__(self) -> None:
        for name in ("w1_dc", "w1_crossover", "w1_hf", "w3_dc", "w3_ratio", "w3_hf", "w2"):
            object.__setattr__(self, name, _range(name, getattr(self, name)))
        if self.w3_dc[1] >= 1 or self.w3_hf[0] <= 1:
            raise InputError("SearchSpace: W3 must be high-pass (w3_dc < 1 < w3_hf); "
                             f"got w3_dc={self.w3_dc}, w3_hf={self.w3_hf}")
        if self.w1_hf[1] >= 1 or self.w1_dc[0] <= 1:
            raise InputError("SearchSpace: W1 must be low-pass (w1_hf < 1 < w1_dc); "
                             f"got w1_dc={self.w1_dc}, w1_hf={self.w1_hf}")
        if isinstance(self.n_candidates, bool) or not isinstance(self.n_candidates, int) or self.n_candidates < 1:
            raise InputError(f"SearchSpace.n_candidates = {self.n_candidates!r} must be a positive integer")
        if isinstance(self.order, bool) or not isinstance(self.order, int) or self.order < 1:
            raise InputError(f"SearchSpace.order = {self.order!r} must be a positive integer")

    _DIMS = ("w1_dc", "w1_crossover", "w1_hf", "w3_dc", "w3_ratio", "w3_hf", "w2")

    def sample(self, seed: int = 0) -> list[dict]:
        """Deterministic Latin-hypercube sample (log coordinates) of weight parameter sets."""
        lhs = scipy.stats.qmc.LatinHypercube(d=len(self._DIMS), seed=np.random.default_rng(seed))
        u = lhs.random(self.n_candidates)
        out = []
        for row in u:
            p = {}
            for k, name in enumerate(self._DIMS):
                lo, hi = getattr(self, name)
                p[name] = float(math.exp(math.log(lo) + row[k] * (math.log(hi) - math.log(lo))))
            p["order"] = self.order
            out.append(p)
        return out


def build_weights(params: dict) -> dict[str, Any]:
    """The weights ``{"W1", "W2", "W3"}`` of one parameter set (see :class:`SearchSpace`).

    ``params`` has keys ``w1_dc, w1_crossover, w1_hf, w3_dc, w3_ratio, w3_hf, w2`` and optional ``order``.
    """
    missing = sorted({"w1_dc", "w1_crossover", "w1_hf", "w3_dc", "w3_ratio", "w3_hf", "w2"} - set(params))
    if missing:
        raise InputError(f"build_weights: parameters {missing} are missing (see SearchSpace for their meaning)")
    order = int(params.get("order", 1))
    W1 = makeweight(params["w1_dc"], params["w1_crossover"], params["w1_hf"], order=order)
    W3 = makeweight(params["w3_dc"], params["w3_ratio"] * params["w1_crossover"], params["w3_hf"], order=order)
    W2 = control.tf([params["w2"]], [1.0])
    return {"W1": W1, "W2": W2, "W3": W3}


# ---------------------------------------------------------------------------------------- step metrics
def step_metrics(T: Any) -> dict[str, float]:
    """Overshoot (fraction), 2 % settling time and final value of the unit-step response of a stable SISO ``T``.

    Modal closed form ``y(t) = D + sum_i r_i (exp(lambda_i t) - 1)``, ``r_i = (C v_i)(w_i^H B)/lambda_i``,
    on a uniform grid up to eight time constants of the slowest mode with a non-negligible residue; exact
    zero-order-hold stepping is used instead when the eigenvectors are ill conditioned.
    """
    ss = control.ss(T)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (ss.A, ss.B, ss.C, ss.D))
    d = float(D[0, 0])
    if A.shape[0] == 0:
        return {"overshoot": 0.0, "settling_time": 0.0, "final_value": d}
    lam, V = np.linalg.eig(A)
    if np.max(lam.real) >= 0:
        return {"overshoot": math.inf, "settling_time": math.inf, "final_value": math.nan}
    final = float((D - C @ np.linalg.solve(A, B))[0, 0])
    modal = np.linalg.cond(V) < MODAL_COND_MAX
    if modal:
        r = (C @ V).ravel() * np.linalg.solve(V, B).ravel() / lam
        big = np.abs(r) > MODE_RESIDUE_RTOL * max(abs(final), 1e-300)
        slow = np.min(-lam.real[big]) if np.any(big) else np.min(-lam.real)
    else:
        slow = np.min(-lam.real)
    t_end = 8.0 / slow
    t = np.linspace(0.0, t_end, STEP_SAMPLES)
    if modal:
        y = d + np.real(np.exp(np.outer(t, lam)) @ r - np.sum(r))
    else:
        import scipy.linalg
        n = A.shape[0]
        dt = t[1] - t[0]
        M = scipy.linalg.expm(np.block([[A, B], [np.zeros((1, n + 1))]]) * dt)
        Ad, Bd = M[:n, :n], M[:n, n:]
        x = np.zeros((n, 1))
        y = np.empty_like(t)
        for k in range(t.size):
            y[k] = (C @ x)[0, 0] + d
            x = Ad @ x + Bd
    if final == 0:
        return {"overshoot": math.inf, "settling_time": math.inf, "final_value": 0.0}
    yn = y / final
    overshoot = max(0.0, float(np.max(yn)) - 1.0)
    outside = np.nonzero(np.abs(yn - 1.0) > SETTLING_BAND)[0]
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == t.size - 1:
        settling = math.inf
    else:
        settling = float(t[outside[-1] + 1])
    return {"overshoot": overshoot, "settling_time": settling, "final_value": final}


# ------------------------------------------------------------------------------------------ evaluation
def _violations(m: dict, spec: TuneSpec) -> dict[str, float]:
    """Normalised violation of each requirement (<= 0: met)."""
    def rel(value: float, limit: float, upper: bool) -> float:
        if math.isnan(value):
            return math.inf
        scale = abs(limit) if limit != 0 else 1.0   # a zero limit (e.g. pm_min_deg = 0): absolute units
        return (value - limit) / scale if upper else (limit - value) / scale
    return {
        "gamma": rel(m["gamma"], spec.gamma_max, True),
        "gm": rel(m["gm_db"], spec.gm_min_db, False),
        "pm": rel(m["pm_deg"], spec.pm_min_deg, False),
        "s0": rel(m["s0"], spec.s0_max, True),
        "overshoot": (m["overshoot"] - spec.overshoot_max) / max(spec.overshoot_max, 1e-3),
        "ks": rel(m["ks_peak"], spec.ks_max, True),
        "settling": rel(m["settling_time"], spec.settling_max, True) if math.isfinite(spec.settling_max) else -1.0,
        # the objective needs a measured bandwidth: finite and positive
        "bandwidth": -1.0 if (math.isfinite(m["bandwidth"]) and m["bandwidth"] > 0) else math.inf,
    }


def evaluate_weights(G: Any, W1: Any, W2: Any, W3: Any, spec: TuneSpec | None = None) -> tuple[HinfDesign, dict]:
    """Synthesise one mixed-sensitivity design by LMI and measure it against ``spec``.

    Returns
    -------
    (HinfDesign, dict)
        The design and its metrics: ``gamma_opt, gamma, gm_db, pm_deg, bandwidth, s0, ks_peak, overshoot,
        settling_time, final_value``, plus ``violations`` (normalised, <= 0 means met), ``feasible``,
        ``failed`` (the most violated requirement or None) and ``timings``
        (``synthesis, verification, step`` seconds).

    Raises
    ------
    hinf_lmi.errors.HinfLmiError
        If the synthesis itself raises (bad weights, solver failure).
    """
    spec = spec or TuneSpec()
    t0 = time.perf_counter()
    d = mixsyn(G, W1, W2, W3, method="lmi")
    t1 = time.perf_counter()
    m: dict[str, Any] = {"gamma_opt": float(d.gamma_opt), "gamma": float(d.gamma), "status": d.status}
    timings = {"synthesis": t1 - t0, "verification": 0.0, "step": 0.0}
    if d.status != "ok":
        m.update(feasible=False, failed="verified", violations={"verified": math.inf}, timings=timings)
        return d, m
    mg = margins(G, d.K)
    lf = loop_functions(G, d.K)
    s0 = abs(float(np.real(control.dcgain(lf.S))))
    ks_peak = float(hinf_norm(lf.KS)[0])
    t2 = time.perf_counter()
    st = step_metrics(lf.T)
    t3 = time.perf_counter()
    timings["verification"] = t2 - t1
    timings["step"] = t3 - t2
    m.update(gm_db=float(mg.gm_db), pm_deg=float(mg.pm_deg), bandwidth=float(mg.bandwidth), s0=s0,
             ks_peak=ks_peak, **st)
    v = _violations(m, spec)
    worst = max(v, key=v.get)
    m.update(violations=v, feasible=bool(v[worst] <= 0 and mg.stable), failed=None if v[worst] <= 0 else worst,
             timings=timings)
    return d, m


# --------------------------------------------------------------------------------------------- result
@dataclass(frozen=True)
class TuneResult:
    """Outcome of :func:`tune`.

    Attributes
    ----------
    W1, W2, W3 : control.TransferFunction
        The chosen weights.
    params : dict
        Their parameters (:func:`build_weights` reproduces them).
    design : HinfDesign
        The verified controller of the chosen weights.
    metrics : dict
        Its metrics (see :func:`evaluate_weights`).
    candidates : list of dict
        Every candidate: ``index, params, status, metrics, feasible, failed`` (``failed`` names the most
        violated requirement, or the exception for a synthesis that raised).
    pareto : list of dict
        Feasible candidates not dominated in (bandwidth, robustness), by increasing bandwidth; robustness is
        ``min(pm_deg/pm_min_deg, gm_db/gm_min_db)``.
    timings : dict
        Total seconds in ``synthesis``, ``verification``, ``step`` and ``total``.
    spec : TuneSpec
    search : SearchSpace
    seed : int
    """

    W1: Any
    W2: Any
    W3: Any
    params: dict
    design: HinfDesign
    metrics: dict
    candidates: list = field(repr=False)
    pareto: list = field(repr=False)
    timings: dict
    spec: TuneSpec
    search: SearchSpace
    seed: int

    @property
    def n_feasible(self) -> int:
        """Number of feasible candidates."""
        return sum(1 for c in self.candidates if c["feasible"])


def _robustness(m: dict, spec: TuneSpec) -> float:
    pm = m["pm_deg"] / spec.pm_min_deg if spec.pm_min_deg > 0 else math.inf
    gm = m["gm_db"] / spec.gm_min_db if spec.gm_min_db > 0 else math.inf
    return float(min(pm, gm))


def _pareto(feasible: list[dict], spec: TuneSpec) -> list[dict]:
    pts = [(c["metrics"]["bandwidth"], _robustness(c["metrics"], spec), c) for c in feasible]
    front = []
    for b, r, c in pts:
        dominated = any((b2 >= b and r2 >= r) and (b2 > b or r2 > r) for b2, r2, _ in pts)
        if not dominated:
            front.append({"index": c["index"], "bandwidth": b, "robustness": r, "params": c["params"]})
    return sorted(front, key=lambda e: e["bandwidth"])


_REQ_TEXT = {
    "verified": "a verified design (status 'ok')",
    "gamma": "gamma <= gamma_max",
    "gm": "gain margin >= gm_min_db",
    "pm": "phase margin >= pm_min_deg",
    "s0": "|S(0)| <= s0_max",
    "overshoot": "overshoot <= overshoot_max",
    "ks": "peak |KS| <= ks_max",
    "settling": "settling time <= settling_max",
    "bandwidth": "a finite closed-loop bandwidth",
}


def _evaluate_candidate(G: Any, spec: TuneSpec, i: int, p: dict) -> tuple[dict, HinfDesign | None]:
    """One candidate of the search: its record (index, params, status, metrics, feasibility) and design."""
    try:
        w = build_weights(p)
        d, m = evaluate_weights(G, w["W1"], w["W2"], w["W3"], spec)
    except HinfLmiError as exc:
        return ({"index": i, "params": p, "status": "error", "metrics": {}, "feasible": False,
                 "failed": "verified", "error": f"{type(exc).__name__}: {exc}"}, None)
    return ({"index": i, "params": p, "status": d.status, "metrics": m, "feasible": m["feasible"],
             "failed": m["failed"]}, d)


def _plant_payload(G: Any) -> tuple:
    """A picklable description of G (python-control's StateSpace objects do not pickle)."""
    if isinstance(G, control.TransferFunction):
        return ("tf", G.num, G.den)
    return ("ss", np.asarray(G.A), np.asarray(G.B), np.asarray(G.C), np.asarray(G.D))


def _plant_from_payload(payload: tuple) -> Any:
    if payload[0] == "tf":
        return control.tf(payload[1], payload[2])
    return control.ss(*payload[1:])


def _evaluate_chunk(args: tuple) -> list[dict]:
    """Worker-process entry: evaluate a chunk of candidates, return their records (designs stay behind)."""
    payload, spec, chunk = args
    G = _plant_from_payload(payload)
    return [_evaluate_candidate(G, spec, i, p)[0] for i, p in chunk]


def _default_workers() -> int:
    import os

    return max(1, min(2, os.cpu_count() or 1))


def tune(G: Any, spec: TuneSpec | None = None, *, search: SearchSpace | None = None, seed: int = 0,
         workers: int | None = None) -> TuneResult:
    """Search W1, W2, W3 for a verified H-infinity design meeting ``spec`` with the best objective.

    Parameters
    ----------
    G : control.TransferFunction or control.StateSpace
        The SISO plant (e.g. the paper's Eq. 11).
    spec : TuneSpec, optional
        Requirements (default :class:`TuneSpec()`).
    search : SearchSpace, optional
        Ranges and number of candidates (default :class:`SearchSpace()`).
    seed : int
        Seed of the Latin-hypercube sample; the result is deterministic for a given seed (and independent of
        ``workers``: every candidate is evaluated, then the best is chosen).
    workers : int, optional
        Processes evaluating candidates in parallel (forked, so the compiled LMI problems are shared);
        default: the number of cores (at most 2 on this project's machines). ``1`` evaluates in-process.

    Returns
    -------
    TuneResult

    Raises
    ------
    TuneInfeasibleError
        If no candidate meets every requirement; the message names the requirement the best candidate
        failed (the one failed closest) and that candidate's parameters and metrics.
    InputError
        If ``G`` is not a SISO LTI system or ``spec``/``search`` have the wrong type.
    """
    spec = TuneSpec() if spec is None else spec
    search = SearchSpace() if search is None else search
    if not isinstance(spec, TuneSpec):
        raise InputError(f"tune: spec must be a TuneSpec, got {type(spec).__name__}")
    if not isinstance(search, SearchSpace):
        raise InputError(f"tune: search must be a SearchSpace, got {type(search).__name__}")
    if not isinstance(G, (control.TransferFunction, control.StateSpace)) or G.ninputs != 1 or G.noutputs != 1:
        raise InputError("tune: G must be a SISO control.TransferFunction or control.StateSpace")
    as_statespace(G, "G", weight=False)  # the plant's errors (discrete time, NaN, ...) before any worker starts
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"tune: seed must be a non-negative integer, got {seed!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer))
                                or workers < 1):
        raise InputError(f"tune: workers must be an integer >= 1 (1 = in this process), got {workers!r}")
    t_start = time.perf_counter()
    tot = {"synthesis": 0.0, "verification": 0.0, "step": 0.0}
    candidates: list[dict] = []
    designs: dict[int, HinfDesign] = {}
    sample = list(enumerate(search.sample(seed)))
    workers = _default_workers() if workers is None else int(workers)
    if workers > 1 and len(sample) >= 4 * workers:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else mp.get_context("spawn")
        n_chunks = 4 * workers
        chunks = [sample[k::n_chunks] for k in range(n_chunks)]
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=worker_initializer) as pool:
            payload = _plant_payload(G)
            for records in pool.map(_evaluate_chunk, [(payload, spec, ch) for ch in chunks]):
                candidates.extend(records)
        candidates.sort(key=lambda c: c["index"])
    else:
        for i, p in sample:
            rec, d = _evaluate_candidate(G, spec, i, p)
            candidates.append(rec)
            if d is not None:
                designs[i] = d
    for c in candidates:
        for k in tot:
            tot[k] += c["metrics"].get("timings", {}).get(k, 0.0)
    tot["total"] = time.perf_counter() - t_start
    feasible = [c for c in candidates if c["feasible"]]
    if not feasible:
        raise _infeasible(candidates, spec)
    if spec.objective == "bandwidth":
        best = max(feasible, key=lambda c: (c["metrics"]["bandwidth"], -c["index"]))
    else:
        best = min(feasible, key=lambda c: (c["metrics"]["settling_time"], c["index"]))
    w = build_weights(best["params"])
    if best["index"] not in designs:  # evaluated in a worker: design it again here (deterministic)
        designs[best["index"]] = evaluate_weights(G, w["W1"], w["W2"], w["W3"], spec)[0]
    return TuneResult(W1=w["W1"], W2=w["W2"], W3=w["W3"], params=dict(best["params"]), design=designs[best["index"]],
                      metrics=best["metrics"], candidates=candidates, pareto=_pareto(feasible, spec), timings=tot,
                      spec=spec, search=search, seed=seed)


def _fmt_metrics(m: dict) -> str:
    keys = ("gamma", "gm_db", "pm_deg", "bandwidth", "s0", "overshoot", "ks_peak")
    return ", ".join(f"{k}={m[k]:.4g}" for k in keys if k in m)


def _infeasible(candidates: list[dict], spec: TuneSpec) -> TuneInfeasibleError:
    measured = [c for c in candidates if c["metrics"].get("violations") and "gamma" in c["metrics"]["violations"]]
    if not measured:
        first = candidates[0] if candidates else None
        why = first.get("error", first["status"]) if first else "no candidates"
        return TuneInfeasibleError(
            f"tune: none of the {len(candidates)} candidates gave a verified design (first: {why}); "
            "widen the SearchSpace ranges or check the plant", "verified", first, candidates)
    best = min(measured, key=lambda c: (max(c["metrics"]["violations"].values()), c["index"]))
    req = best["failed"]
    v = best["metrics"]["violations"][req]
    n_fail = {r: sum(1 for c in measured if c["metrics"]["violations"].get(r, 0) > 0) for r in REQUIREMENTS}
    counts = ", ".join(f"{r}: {n}" for r, n in n_fail.items() if n)
    params = ", ".join(f"{k}={val:.4g}" for k, val in best["params"].items())
    msg = (f"tune: no candidate of {len(candidates)} meets the spec; the closest failed requirement is "
           f"{_REQ_TEXT[req]} (missed by {100 * v:.3g} % of the limit) in candidate #{best['index']} "
           f"({params}; {_fmt_metrics(best['metrics'])}); failures per requirement: {counts}. "
           "Relax that requirement or widen the search ranges.")
    return TuneInfeasibleError(msg, req, best, candidates)
