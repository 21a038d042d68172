"""Pole-region designs of the EHSS force loop for a 1 kHz digital target, and the H2/H∞ trade-off.

The seed paper's Eq. 11 plant ``G = 0.0119/(s² + 563.33 s + 1.809)`` with the tuned weights of
:func:`experiments.models.paper.tuned_weights` (its Sec. 4.4 mixed-sensitivity problem
``‖[W1 S; W2 K S; W3 T]‖∞ < γ``) is designed with every closed-loop pole in the LMI region (Chilali & Gahinet
1996, :class:`hinf_lmi.PoleRegion`)

    {damping ratio > ζ} ∩ {|s| < r},   r = radius_fraction · π · fs  (the Nyquist frequency of the target),

through ``hinf_lmi.mixsyn(..., region=...)``.  In mixed sensitivity the weights' poles are closed-loop poles
whatever the controller; the tuned W3's pole (≈ −6419 rad/s) lies outside the disk, so the tuned problem with
this region is infeasible, and the study says so (a pre-check names the pole, and the LMI solver's verdict is
recorded).  The *re-tuned* W3 keeps the tuned W3's DC gain and unit-gain crossover (``makeweight``) and lowers
its high-frequency gain until its pole sits at ``w3_pole_fraction · r``; with it the designs with and without the
region are compared (γ, the controller's fastest pole, the paper's Figs. 10 and 12 on the paper-calibrated
nonlinear model, simulated as in :mod:`experiments.studies.reproduction`, and the step with the controller
sampled at fs), and a series of ever tighter damping bounds shows what the region costs in γ.

The trade-off (Scherer, Gahinet & Chilali 1997, :func:`hinf_lmi.h2hinfsyn`): the generalized plant of
:func:`noise_plant` has one exogenous input ``w`` and the outputs

* ``z1 = W1 e``, ``z2 = W2 u``, ``z3 = W3 F``: the mixed-sensitivity channel ``w → z1..3`` (``w`` the reference
  ``r``), the H∞ robustness bound γ;
* ``z4 = √S_n · F``: the force caused by white force-sensor noise ``n`` of intensity ``S_n`` (N²·s).  The
  measured force is ``F + n`` and the controller sees ``e = r − F − n``, so ``r`` and ``−n`` enter the loop as one
  signal: ``w → F`` is ``T`` for both, and ``‖w → z4‖₂ = √S_n ‖T‖₂`` is the RMS force error the noise causes
  (the H2 cost ν, in N);
* ``y = e = w − F``: the measurement.

``h2hinfsyn(objective="min_nu", gamma_max=γmax)`` over a γmax grid gives the Pareto curve.  One common Lyapunov
matrix serves both specifications (and the region), so the LMI optimum is an upper bound: the study reports the
bound and the achieved ‖·‖∞ and ‖·‖₂ of each design side by side.

:func:`run_pole_region_study` computes (no I/O); :func:`write_pole_region_study` writes ``summary.md``,
``results.json`` and the figures.  The configuration is ``experiments/configs/pole_region.toml``.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import control
import numpy as np

from experiments.jsonsafe import json_number, jsonable
from experiments.models.ehss import EHSSParams
from experiments.models.paper import paper_plant_tf, tuned_params, tuned_weights
from experiments.simulation.closed_loop import simulate
from experiments.studies.reproduction import scenarios
from hinf_lmi import PoleRegion, h2hinfsyn, mixsyn
from hinf_lmi.errors import ConfigError, HinfLmiError, InfeasibleError, InputError
from weights.makeweight import makeweight

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "DesignCase",
    "ParetoPoint",
    "PoleRegionConfig",
    "PoleRegionStudy",
    "SimulationCase",
    "load_config",
    "noise_plant",
    "parse_config",
    "render_summary",
    "retuned_w3",
    "run_pole_region_study",
    "write_pole_region_study",
]

#: The reproduction's scenarios of the paper's Figs. 10 and 12 (step and sine, nonlinear model).
SIM_SCENARIOS = ("fig10_step_nonlinear", "fig12_sine_nonlinear")
#: Design cases simulated (and drawn), in legend order.
SIMULATED = ("tuned", "retuned", "retuned_region")
CASE_LABELS = {
    "tuned": "tuned weights, no region",
    "tuned_region": "tuned weights, with region",
    "retuned": "re-tuned W3, no region",
    "retuned_region": "re-tuned W3, with region",
}
#: Figures written by :func:`write_pole_region_study` (PNG, dpi :data:`DPI`).
FIGURES = ("step_nonlinear", "sine_nonlinear", "step_sampled", "pareto")
DPI = 100
#: Time window [s] of the step figures (the transient; the 1000 N step settles in about 0.26 s).
STEP_WINDOW = 1.0


# ---------------------------------------------------------------------------------- configuration


@dataclass(frozen=True)
class PoleRegionConfig:
    """The study's parameters (see ``experiments/configs/pole_region.toml`` for each key's meaning)."""

    sample_rate_hz: float = 1000.0
    radius_fraction: float = 1.0
    damping: float = 0.7
    damping_series: tuple[float, ...] = (0.5, 0.7, 0.8, 0.9, 0.95)
    w3_pole_fraction: float = 0.6
    backoff: float = 1.01
    points: int = 12
    gamma_factor_min: float = 2.0
    gamma_factor_max: float = 25.0
    noise_intensity: float = 5.0e-4
    with_region: bool = True
    simulate: bool = True
    quick: bool = False
    sampled_step: bool = True

    @property
    def radius(self) -> float:
        """The disk radius ``radius_fraction · π · fs`` [rad/s]."""
        return self.radius_fraction * math.pi * self.sample_rate_hz

    @property
    def region(self) -> PoleRegion:
        """The design region: damping ratio > ``damping`` and ``|s| < radius``."""
        return PoleRegion(damping=self.damping, radius=self.radius)


_SECTIONS = {
    "region": ("sample_rate_hz", "radius_fraction", "damping", "damping_series"),
    "weights": ("w3_pole_fraction", "backoff"),
    "pareto": ("points", "gamma_factor_min", "gamma_factor_max", "noise_intensity", "with_region"),
    "simulation": ("enabled", "quick", "sampled_step"),
}


def _num(v: Any, where: str, lo: float | None = None, hi: float | None = None, *, lo_open: bool = True,
         hi_open: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(f"pole-region config {where} = {v!r} must be a finite number")
    v = float(v)
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise ConfigError(f"pole-region config {where} = {v:g} must be {'>' if lo_open else '>='} {lo:g}")
    if hi is not None and (v >= hi if hi_open else v > hi):
        raise ConfigError(f"pole-region config {where} = {v:g} must be {'<' if hi_open else '<='} {hi:g}")
    return v


def _flag(v: Any, where: str) -> bool:
    if not isinstance(v, bool):
        raise ConfigError(f"pole-region config {where} = {v!r} must be true or false")
    return v


def parse_config(data: Mapping[str, Any], source: str = "<dict>") -> PoleRegionConfig:
    """A :class:`PoleRegionConfig` from the TOML tables ``[region]``, ``[weights]``, ``[pareto]``,
    ``[simulation]`` (every key optional).

    Raises
    ------
    ConfigError
        Unknown table or key, or a value of the wrong type or out of range (one line naming it).

    Examples
    --------
    >>> parse_config({"region": {"damping": 0.8}}).damping
    0.8
    >>> round(parse_config({}).radius, 1)
    3141.6
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"pole-region config {source} must be a table, got {type(data).__name__}")
    kw: dict[str, Any] = {}
    for sect, table in data.items():
        if sect not in _SECTIONS:
            raise ConfigError(f"pole-region config {source}: unknown table [{sect}]; use {sorted(_SECTIONS)}")
        if not isinstance(table, Mapping):
            raise ConfigError(f"pole-region config {source}: [{sect}] must be a table")
        for key, v in table.items():
            where = f"{sect}.{key}"
            if key not in _SECTIONS[sect]:
                raise ConfigError(f"pole-region config {source}: unknown key {where!r}; [{sect}] has "
                                  f"{list(_SECTIONS[sect])}")
            if key in ("with_region", "enabled", "quick", "sampled_step"):
                kw["simulate" if key == "enabled" else key] = _flag(v, where)
            elif key == "points":
                if isinstance(v, bool) or not isinstance(v, int) or not 2 <= v <= 40:
                    raise ConfigError(f"pole-region config {where} = {v!r} must be an integer in [2, 40]")
                kw[key] = v
            elif key == "damping_series":
                if not isinstance(v, list) or not v:
                    raise ConfigError(f"pole-region config {where} = {v!r} must be a non-empty list of numbers")
                ser = tuple(_num(x, where, 0.0, 1.0, lo_open=False, hi_open=True) for x in v)
                if any(b < a for a, b in zip(ser, ser[1:])):
                    raise ConfigError(f"pole-region config {where} = {list(ser)} must be non-decreasing "
                                      "(each region at least as tight as the previous one)")
                kw[key] = ser
            elif key == "damping":
                kw[key] = _num(v, where, 0.0, 1.0, lo_open=False, hi_open=True)
            elif key in ("radius_fraction", "w3_pole_fraction"):
                kw[key] = _num(v, where, 0.0, 1.0, hi_open=key == "w3_pole_fraction")
            elif key == "backoff":
                kw[key] = _num(v, where, 1.0, 2.0)
            elif key == "gamma_factor_min":
                kw[key] = _num(v, where, 1.0)
            else:  # sample_rate_hz, gamma_factor_max, noise_intensity
                kw[key] = _num(v, where, 0.0)
    cfg = PoleRegionConfig(**kw)
    if cfg.gamma_factor_max <= cfg.gamma_factor_min:
        raise ConfigError(f"pole-region config {source}: pareto.gamma_factor_max = {cfg.gamma_factor_max:g} must "
                          f"exceed pareto.gamma_factor_min = {cfg.gamma_factor_min:g}")
    return cfg


def load_config(path: str | os.PathLike) -> PoleRegionConfig:
    """Read a TOML configuration file (see :func:`parse_config`).

    Raises
    ------
    ConfigError
        The file is missing, unreadable, not TOML, or its content is invalid.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"pole-region config file {str(p)!r} does not exist") from None
    except OSError as exc:
        raise ConfigError(f"cannot read pole-region config file {str(p)!r}: {exc.strerror}") from None
    try:
        data = tomllib.loads(raw.decode())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"pole-region config file {str(p)!r} is not valid TOML: {exc}") from None
    return parse_config(data, str(p))


# ---------------------------------------------------------------------------------- models


def retuned_w3(pole: float) -> control.TransferFunction:
    """The tuned W3 with its pole moved to ``−pole``: same DC gain and unit-gain crossover ``ωc``, lower
    high-frequency gain ``h``.

    For the first-order ``makeweight(d, ωc, h) = (h s + d p)/(s + p)``, ``|W(jωc)| = 1`` gives
    ``p² = ωc² (h² − 1)/(1 − d²)``, so ``h = √(1 + (p/ωc)² (1 − d²))``.

    Raises
    ------
    InputError
        ``pole`` is not above the crossover (then ``h`` would not exceed 1: no high-pass weight).

    Examples
    --------
    >>> W3 = retuned_w3(2500.0)
    >>> round(float(-W3.poles()[0].real), 6)
    2500.0
    """
    p = tuned_params()
    d, wc = p["w3_dc"], p["w3_ratio"] * p["w1_crossover"]
    if not (math.isfinite(pole) and pole > wc):
        raise InputError(f"W3 pole {pole!r} rad/s must lie above W3's crossover {wc:.4g} rad/s")
    h = math.sqrt(1.0 + (pole / wc) ** 2 * (1.0 - d * d))
    return makeweight(d, wc, h, order=int(p["order"]))


def noise_plant(G: Any, W1: Any, W2: Any, W3: Any, noise_intensity: float) -> control.StateSpace:
    """The generalized plant of the H2/H∞ trade-off (see the module docstring for its channels).

    States ``[x_G; x_W1; x_W3]``; inputs ``[w; u]``; outputs ``[z1 = W1 e; z2 = W2 u; z3 = W3 F;
    z4 = √S_n F; y = e]`` with ``F = G u`` and ``e = w − F``.  W2 must be a constant.

    Examples
    --------
    >>> import control as ct
    >>> P = noise_plant(ct.tf([1.0], [1, 1]), ct.tf([1.0], [1, 0.1]), 0.1, ct.tf([2.0, 1.0], [1, 10]), 4.0)
    >>> P.nstates, P.ninputs, P.noutputs
    (3, 2, 5)
    >>> [round(float(v), 6) for v in np.asarray(P.D)[:, 0]]
    [0.0, 0.0, 0.0, 0.0, 1.0]
    """
    Gs, W1s, W3s = (control.ss(x) for x in (G, W1, W3))
    W2s = control.ss(control.tf([float(W2)], [1.0]) if isinstance(W2, (int, float)) else W2)
    if W2s.nstates or np.asarray(W2s.D).shape != (1, 1):
        raise InputError("noise_plant: W2 must be a scalar constant (a static weight on u)")
    w2 = np.asarray(W2s.D, dtype=float)
    AG, BG, CG = (np.asarray(M, dtype=float) for M in (Gs.A, Gs.B, Gs.C))
    A1, B1, C1, D1 = (np.asarray(M, dtype=float) for M in (W1s.A, W1s.B, W1s.C, W1s.D))
    A3, B3, C3, D3 = (np.asarray(M, dtype=float) for M in (W3s.A, W3s.B, W3s.C, W3s.D))
    if np.any(np.asarray(Gs.D)):
        raise InputError("noise_plant: G must be strictly proper (the noise channel to F needs no feedthrough)")
    nG, n1, n3 = AG.shape[0], A1.shape[0], A3.shape[0]
    n = nG + n1 + n3
    g1, g3 = slice(nG, nG + n1), slice(nG + n1, n)
    A = np.zeros((n, n))
    A[:nG, :nG] = AG
    A[g1, :nG], A[g1, g1] = -B1 @ CG, A1        # W1 driven by e = w − F
    A[g3, :nG], A[g3, g3] = B3 @ CG, A3         # W3 driven by F
    B = np.zeros((n, 2))
    B[:nG, 1:2] = BG
    B[g1, 0:1] = B1
    C = np.zeros((5, n))
    D = np.zeros((5, 2))
    C[0, :nG], C[0, g1], D[0, 0] = (-D1 @ CG).ravel(), C1.ravel(), D1[0, 0]
    D[1, 1] = w2[0, 0]
    C[2, :nG], C[2, g3] = (D3 @ CG).ravel(), C3.ravel()
    C[3, :nG] = math.sqrt(noise_intensity) * CG.ravel()
    C[4, :nG], D[4, 0] = -CG.ravel(), 1.0
    return control.ss(A, B, C, D)


# ---------------------------------------------------------------------------------- results


@dataclass(frozen=True)
class DesignCase:
    """One mixed-sensitivity design (or the record of its infeasibility).

    Attributes
    ----------
    name : str
        ``tuned``, ``tuned_region``, ``retuned``, ``retuned_region`` or ``damping_<ζ>``.
    region : PoleRegion or None
    status : str
        The design's verification status, or ``"infeasible"``.
    gamma_opt, gamma_bound, gamma : float
        The LMI optimum, the bound the controller was designed for (``backoff`` × optimum) and the achieved
        ‖[W1 S; W2 KS; W3 T]‖∞ (NaN when infeasible).
    poles_in_region : bool or None
        The membership test of the closed-loop poles (None without a region or design).
    fastest_controller_pole : complex
        The controller's pole of largest modulus (NaN when infeasible).
    K : control.StateSpace or None
    closed_loop_poles : numpy.ndarray
    error : str
        Why there is no design (empty otherwise).
    """

    name: str
    region: PoleRegion | None
    status: str
    gamma_opt: float
    gamma_bound: float
    gamma: float
    poles_in_region: bool | None
    fastest_controller_pole: complex
    K: Any
    closed_loop_poles: np.ndarray
    error: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"


@dataclass(frozen=True)
class ParetoPoint:
    """One ``h2hinfsyn(objective="min_nu", gamma_max=...)`` design: LMI bounds and achieved values."""

    gamma_max: float
    status: str
    gamma_bound: float
    gamma: float
    nu_opt: float
    nu_bound: float
    nu: float
    poles_in_region: bool
    K: Any
    error: str = ""


@dataclass(frozen=True)
class SimulationCase:
    """One nonlinear simulation: its metrics and the traces the figures draw (None when it failed)."""

    case: str
    scenario: str
    result: Any
    error: str = ""


@dataclass(frozen=True)
class PoleRegionStudy:
    """Everything :func:`run_pole_region_study` computed.

    Attributes
    ----------
    config : PoleRegionConfig
    region : PoleRegion
    tuned_w3_pole, retuned_w3_pole : float
        The W3 pole magnitudes [rad/s].
    retuned_W3 : control.TransferFunction
        The re-tuned W3 (:func:`retuned_w3`).
    pareto_plant : control.StateSpace
        The generalized plant of the trade-off (:func:`noise_plant`, re-tuned W3).
    designs : dict of str to DesignCase
        ``tuned``, ``tuned_region``, ``retuned``, ``retuned_region``.
    tightening : tuple of DesignCase
        The re-tuned problem with damping ratio > ζ for each ζ of ``damping_series`` (same radius).
    gamma_min_mixed : float
        The smallest γ bound of the mixed problem (strictly proper controller; with the region if
        ``with_region``): the start of the γmax grid.
    pareto : tuple of ParetoPoint
    simulations : dict of (case, scenario) to SimulationCase
    timings : dict
    """

    config: PoleRegionConfig
    region: PoleRegion
    tuned_w3_pole: float
    retuned_w3_pole: float
    retuned_W3: Any
    pareto_plant: Any
    designs: dict
    tightening: tuple
    gamma_min_mixed: float
    pareto: tuple
    simulations: dict
    timings: dict = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every number (NaN → null, inf → "inf")."""
        return jsonable(_study_dict(self))


# ---------------------------------------------------------------------------------- computation


def _fastest(K: Any) -> complex:
    ev = np.linalg.eigvals(np.asarray(K.A)) if K.nstates else np.zeros(0, dtype=complex)
    return complex(ev[np.argmax(np.abs(ev))]) if ev.size else complex(0.0)


def _design(name: str, G: Any, W: tuple, region: PoleRegion | None, backoff: float) -> DesignCase:
    nan = float("nan")
    if region is not None:
        # weight poles are closed-loop poles whatever the controller: name the one outside the region
        for wname, Wk in zip(("W1", "W2", "W3"), W):
            out = [p for p in np.atleast_1d(control.poles(Wk)) if not region.contains([p])]
            if out:
                note = (f"{wname}'s pole {out[0].real:.6g} rad/s lies outside the region "
                        f"({region.describe()}) and is a closed-loop pole whatever the controller")
                try:
                    mixsyn(G, *W, backoff=backoff, region=region)
                except HinfLmiError as exc:
                    note += f"; the LMI solver: {exc}"
                else:  # pragma: no cover - a design cannot move a weight pole
                    note += "; the LMI solver returned a design nonetheless"
                return DesignCase(name, region, "infeasible", nan, nan, nan, None, complex(nan), None,
                                  np.zeros(0, dtype=complex), note)
    try:
        d = mixsyn(G, *W, backoff=backoff, region=region)
    except InfeasibleError as exc:
        return DesignCase(name, region, "infeasible", nan, nan, nan, None, complex(nan), None,
                          np.zeros(0, dtype=complex), str(exc))
    cl = np.linalg.eigvals(np.asarray(d.closed_loop.A))
    in_region = None if region is None else bool(region.contains(cl))
    return DesignCase(name, region, d.status, float(d.gamma_opt), float(d.gamma_b), float(d.gamma), in_region,
                      _fastest(d.K), d.K, cl)


def _pareto(P: Any, cfg: PoleRegionConfig, region: PoleRegion | None) -> tuple[float, tuple[ParetoPoint, ...]]:
    hinf, h2 = (0, [0, 1, 2]), (0, 3)
    d0 = h2hinfsyn(P, 1, 1, hinf_channel=hinf, h2_channel=h2, objective="min_gamma", region=region,
                   backoff=cfg.backoff)
    g_min = float(d0.gamma_opt)
    grid = np.geomspace(cfg.gamma_factor_min * g_min, cfg.gamma_factor_max * g_min, cfg.points)
    pts = []
    nan = float("nan")
    for gm in grid:
        try:
            d = h2hinfsyn(P, 1, 1, hinf_channel=hinf, h2_channel=h2, objective="min_nu", gamma_max=float(gm),
                          region=region, backoff=cfg.backoff)
        except HinfLmiError as exc:
            pts.append(ParetoPoint(float(gm), "infeasible" if isinstance(exc, InfeasibleError) else "error",
                                   nan, nan, nan, nan, nan, False, None, f"{type(exc).__name__}: {exc}"))
            continue
        pts.append(ParetoPoint(float(gm), d.status, float(d.gamma_bound), float(d.gamma), float(d.nu_opt),
                               float(d.nu_bound), float(d.nu), bool(d.poles_in_region), d.K,
                               d.diagnostics.get("verification", "")))
    return g_min, tuple(pts)


def run_pole_region_study(config: PoleRegionConfig | None = None) -> PoleRegionStudy:
    """Run the study: the four designs, the tightening series, the Pareto curve and the simulations.

    Parameters
    ----------
    config : PoleRegionConfig, optional
        Defaults to :class:`PoleRegionConfig` () (the values of ``experiments/configs/pole_region.toml``).

    Returns
    -------
    PoleRegionStudy

    Raises
    ------
    ConfigError
        ``config`` is not a :class:`PoleRegionConfig`.
    HinfLmiError
        A design the study needs (the re-tuned problem, with or without the region, or the smallest γ of the
        mixed problem) fails; infeasibility of the tuned problem with the region is a result, not an error.
    """
    cfg = PoleRegionConfig() if config is None else config
    if not isinstance(cfg, PoleRegionConfig):
        raise ConfigError(f"config is a {type(cfg).__name__}, not a PoleRegionConfig (use load_config)")
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    G = paper_plant_tf()
    tw = tuned_weights()
    region = cfg.region
    W3r = retuned_w3(cfg.w3_pole_fraction * cfg.radius)
    Wt = (tw["W1"], tw["W2"], tw["W3"])
    Wr = (tw["W1"], tw["W2"], W3r)
    designs = {
        "tuned": _design("tuned", G, Wt, None, cfg.backoff),
        "tuned_region": _design("tuned_region", G, Wt, region, cfg.backoff),
        "retuned": _design("retuned", G, Wr, None, cfg.backoff),
        "retuned_region": _design("retuned_region", G, Wr, region, cfg.backoff),
    }
    for k in ("tuned", "retuned", "retuned_region"):
        if not designs[k].ok:
            raise HinfLmiError(f"the {CASE_LABELS[k]} design is {designs[k].status}: {designs[k].error}")
    tightening = tuple(_design(f"damping_{z:g}", G, Wr, PoleRegion(damping=z, radius=cfg.radius), cfg.backoff)
                       for z in cfg.damping_series)
    timings["designs"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    P = noise_plant(G, tw["W1"], tw["W2"], W3r, cfg.noise_intensity)
    g_min, pareto = _pareto(P, cfg, region if cfg.with_region else None)
    timings["pareto"] = time.perf_counter() - t1
    sims: dict[tuple[str, str], SimulationCase] = {}
    if cfg.simulate:
        t2 = time.perf_counter()
        params = EHSSParams.paper_calibrated()
        scen = {s.key: s for s in scenarios(quick=cfg.quick)}
        n_points = 801 if cfg.quick else 2001
        runs = [(key, key, None) for key in SIM_SCENARIOS]
        if cfg.sampled_step:
            runs.append(("step_sampled", SIM_SCENARIOS[0], 1.0 / cfg.sample_rate_hz))
        for out_key, key, ts in runs:
            s = scen[key]
            for c in SIMULATED:
                try:
                    res = simulate(params, designs[c].K, s.reference, s.t_final, disturbance=s.disturbance,
                                   n_points=n_points, sample_time=ts)
                    sims[(c, out_key)] = SimulationCase(c, out_key, res)
                except HinfLmiError as exc:
                    sims[(c, out_key)] = SimulationCase(c, out_key, None, f"{type(exc).__name__}: {exc}")
        timings["simulations"] = time.perf_counter() - t2
    timings["total"] = time.perf_counter() - t0
    return PoleRegionStudy(config=cfg, region=region, tuned_w3_pole=float(np.max(np.abs(control.poles(tw["W3"])))),
                           retuned_w3_pole=float(np.max(np.abs(control.poles(W3r)))), retuned_W3=W3r,
                           pareto_plant=P, designs=designs,
                           tightening=tightening, gamma_min_mixed=g_min, pareto=pareto, simulations=sims,
                           timings=timings)


# ---------------------------------------------------------------------------------- dict form


def _region_dict(r: PoleRegion | None) -> dict | None:
    if r is None:
        return None
    return {"alpha": json_number(r.alpha), "radius": json_number(r.radius), "center": r.center,
            "damping": json_number(r.damping), "description": r.describe()}


def _tustin(s: complex, fs: float) -> complex:
    """The bilinear (Tustin) image ``z = (1 + s T/2)/(1 − s T/2)`` of a pole ``s`` at the sample rate ``fs``."""
    h = s / (2.0 * fs)
    return complex((1 + h) / (1 - h))


def _design_dict(d: DesignCase, fs: float) -> dict[str, Any]:
    p = d.fastest_controller_pole
    z = _tustin(p, fs)
    out = {"label": CASE_LABELS.get(d.name, d.name), "region": _region_dict(d.region), "status": d.status,
           "gamma_opt": d.gamma_opt, "gamma_bound": d.gamma_bound, "gamma": d.gamma,
           "poles_in_region": d.poles_in_region,
           "fastest_controller_pole": {"re": p.real, "im": p.imag, "abs": abs(p)},
           "fastest_controller_pole_tustin_z": {"re": z.real, "im": z.imag},
           "controller_order": None if d.K is None else int(d.K.nstates), "error": d.error}
    if d.K is not None:
        out["closed_loop_poles"] = [[float(z.real), float(z.imag)] for z in np.sort_complex(d.closed_loop_poles)]
    return out


def _metrics_dict(res: Any) -> dict[str, Any]:
    m = res.metrics
    return {"iae": m.iae, "itae": m.itae, "rms_error": m.rms_error, "overshoot": m.overshoot,
            "settling_time": m.settling_time, "steady_state_error": m.steady_state_error, "peak_u": m.peak_u,
            "flow_saturated": bool(res.any_flow_saturation)}


def _study_dict(r: PoleRegionStudy) -> dict[str, Any]:
    cfg = r.config
    sims: dict[str, Any] = {}
    for (c, key), sc in r.simulations.items():
        sims.setdefault(key, {})[c] = _metrics_dict(sc.result) if sc.result is not None else {"error": sc.error}
    return {
        "config": {f.name: getattr(cfg, f.name) for f in fields(cfg)},
        "region": _region_dict(r.region),
        "radius_rad_s": cfg.radius,
        "w3_pole_tuned_rad_s": r.tuned_w3_pole,
        "w3_pole_retuned_rad_s": r.retuned_w3_pole,
        "designs": {k: _design_dict(v, cfg.sample_rate_hz) for k, v in r.designs.items()},
        "tightening": [dict(_design_dict(d, cfg.sample_rate_hz), damping=d.region.damping) for d in r.tightening],
        "pareto": {
            "gamma_min_mixed": r.gamma_min_mixed,
            "noise_intensity_N2s": cfg.noise_intensity,
            "with_region": cfg.with_region,
            "points": [{"gamma_max": p.gamma_max, "status": p.status, "gamma_bound": p.gamma_bound,
                        "gamma": p.gamma, "nu_opt": p.nu_opt, "nu_bound": p.nu_bound, "nu": p.nu,
                        "poles_in_region": p.poles_in_region, "error": p.error} for p in r.pareto],
        },
        "simulations": sims,
        "timings_s": dict(r.timings),
    }


# ---------------------------------------------------------------------------------- output (I/O)


def _fmt(x: Any, spec: str = ".4g") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return format(x, spec)


def render_summary(result: PoleRegionStudy) -> str:
    """The ``summary.md`` text: a section ready for REPORT.md, every number read from :meth:`to_dict`."""
    d = result.to_dict()
    cfg = result.config
    reg = d["region"]["description"]
    L = [f"## Pole region for a {cfg.sample_rate_hz:g} Hz target, and the H2/H∞ trade-off", ""]
    L.append(f"Region: {reg} (radius = {cfg.radius_fraction:g} × π × {cfg.sample_rate_hz:g} Hz = "
             f"{d['radius_rad_s']:.1f} rad/s, the Nyquist frequency of the target), on the paper's Eq. 11 plant "
             f"with the tuned weights.  Weight poles are closed-loop poles in mixed sensitivity: the tuned W3 has "
             f"its pole at −{d['w3_pole_tuned_rad_s']:.0f} rad/s, outside the disk, so the tuned problem with the "
             f"region is **{d['designs']['tuned_region']['status']}** "
             f"({d['designs']['tuned_region']['error'] or 'designed'}).  The re-tuned W3 keeps the DC gain and "
             f"crossover of the tuned W3 and has its pole at −{d['w3_pole_retuned_rad_s']:.0f} rad/s "
             f"({cfg.w3_pole_fraction:g} × radius).")
    L += ["", f"| design | status | γ_opt | γ achieved | poles in region | fastest controller pole [rad/s] | "
          f"its Tustin image at {cfg.sample_rate_hz:g} Hz |", "|---|---|---|---|---|---|---|"]
    for v in d["designs"].values():
        p, z = v["fastest_controller_pole"], v["fastest_controller_pole_tustin_z"]
        pole = "–" if p["abs"] is None else f"{p['re']:.5g}{p['im']:+.4g}j"
        zz = "–" if z["re"] is None else f"z = {z['re']:.3g}{z['im']:+.3g}j"
        inr = {None: "–", True: "yes", False: "no"}[v["poles_in_region"]]
        L.append(f"| {v['label']} | {v['status']} | {_fmt(v['gamma_opt'], '.6g')} | {_fmt(v['gamma'], '.6g')} | "
                 f"{inr} | {pole} | {zz} |")
    dr, dn = d["designs"]["retuned_region"], d["designs"]["retuned"]
    L += ["", f"With the re-tuned W3 the region costs {100 * (dr['gamma_opt'] / dn['gamma_opt'] - 1):.4f} % in "
          f"γ_opt ({dn['gamma_opt']:.6g} → {dr['gamma_opt']:.6g}); the controller's fastest pole has modulus "
          f"{dn['fastest_controller_pole']['abs']:.5g} rad/s without and {dr['fastest_controller_pole']['abs']:.5g} "
          f"rad/s with the region (tuned weights: {d['designs']['tuned']['fastest_controller_pole']['abs']:.5g} "
          "rad/s, beyond the Nyquist frequency).",
          "", "Tightening the damping bound at the same radius (re-tuned W3):", "",
          "| min damping | status | γ_opt | γ achieved | fastest controller pole, modulus [rad/s] |",
          "|---|---|---|---|---|"]
    for t in d["tightening"]:
        L.append(f"| {t['damping']:g} | {t['status']} | {_fmt(t['gamma_opt'], '.6g')} | {_fmt(t['gamma'], '.6g')} | "
                 f"{_fmt(t['fastest_controller_pole']['abs'], '.5g')} |")
    if d["simulations"]:
        L += ["", "Nonlinear model (paper-calibrated), 1000 N references as in the reproduction (Fig. 10 step, "
              "Fig. 12 sine); `step_sampled`: the Fig. 10 step with the controller run at "
              f"{cfg.sample_rate_hz:g} Hz (Tustin, zero-order hold):", "",
              "| scenario | design | RMS error [N] | IAE [N·s] | overshoot [%] | settling [s] | peak abs(u) |",
              "|---|---|---|---|---|---|---|"]
        for key, row in d["simulations"].items():
            for c, m in row.items():
                if "error" in m:
                    L.append(f"| {key} | {CASE_LABELS[c]} | failed: {m['error']} | | | | |")
                else:
                    L.append(f"| {key} | {CASE_LABELS[c]} | {_fmt(m['rms_error'])} | {_fmt(m['iae'])} | "
                             f"{_fmt(m['overshoot'], '.3g')} | {_fmt(m['settling_time'], '.3g')} | "
                             f"{_fmt(m['peak_u'], '.3g')} |")
    pa = d["pareto"]
    L += ["", f"H2/H∞ trade-off ({len(pa['points'])} designs, `h2hinfsyn` min ν s.t. γ ≤ γmax"
          f"{', same region' if pa['with_region'] else ''}): ν = RMS force error [N] caused by white force-sensor "
          f"noise of intensity {pa['noise_intensity_N2s']:g} N²·s (= √S·‖T‖₂); γ = "
          f"‖[W1 S; W2 KS; W3 T]‖∞.  The smallest γ of the mixed problem (strictly proper controller) is "
          f"{pa['gamma_min_mixed']:.6g}.  One common Lyapunov matrix serves both specifications, so the LMI bounds "
          "are conservative: bound and achieved value side by side.", "",
          "| γmax | status | γ bound | γ achieved | ν bound [N] | ν achieved [N] |", "|---|---|---|---|---|---|"]
    for p in pa["points"]:
        L.append(f"| {p['gamma_max']:.4g} | {p['status']} | {_fmt(p['gamma_bound'], '.5g')} | "
                 f"{_fmt(p['gamma'], '.5g')} | {_fmt(p['nu_bound'], '.5g')} | {_fmt(p['nu'], '.5g')} |")
    L += ["", "Figures: `step_nonlinear.png`, `sine_nonlinear.png`, `step_sampled.png`, `pareto.png`.", ""]
    return "\n".join(L)


def _figures(result: PoleRegionStudy) -> dict[str, Any]:
    from matplotlib.figure import Figure

    figs: dict[str, Any] = {}
    style = {"tuned": ("tab:blue", "-"), "retuned": ("tab:orange", "--"), "retuned_region": ("tab:green", "-.")}
    titles = {"step_nonlinear": "Fig. 10 step, nonlinear EHSS (first second)",
              "sine_nonlinear": "Fig. 12 sine, nonlinear EHSS",
              "step_sampled": f"Fig. 10 step, controller sampled at {result.config.sample_rate_hz:g} Hz "
                              "(first second)"}
    keys = {"step_nonlinear": SIM_SCENARIOS[0], "sine_nonlinear": SIM_SCENARIOS[1], "step_sampled": "step_sampled"}
    for name, key in keys.items():
        cases = [(c, result.simulations.get((c, key))) for c in SIMULATED]
        cases = [(c, s) for c, s in cases if s is not None and s.result is not None]
        if not cases:
            continue
        fig = Figure(figsize=(7.0, 4.8))
        ax, axe = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1.4]})
        ax.plot(cases[0][1].result.t, cases[0][1].result.r, color="k", lw=0.8, label="reference")
        for c, s in cases:
            col, ls = style[c]
            ax.plot(s.result.t, s.result.F, color=col, ls=ls, label=CASE_LABELS[c])
            axe.plot(s.result.t, s.result.r - s.result.F, color=col, ls=ls)
        ax.set_ylabel("force F [N]")
        axe.set_ylabel("error [N]")
        axe.set_xlabel("time [s]")
        if name != "sine_nonlinear":  # the step's transient; the rest of the horizon is flat
            axe.set_xlim(0.0, min(STEP_WINDOW, float(cases[0][1].result.t[-1])))
        ax.set_title(titles[name])
        ax.legend(fontsize=8)
        fig.tight_layout()
        figs[name] = fig
    ok = [p for p in result.pareto if p.status == "ok"]
    if ok:
        fig = Figure(figsize=(6.0, 4.2))
        ax = fig.subplots()
        ax.plot([p.gamma_bound for p in ok], [p.nu_bound for p in ok], "o-", label="LMI bounds (γ, ν)")
        ax.plot([p.gamma for p in ok], [p.nu for p in ok], "s--", label="achieved (‖·‖∞, ‖·‖₂)")
        ax.set_xlabel("γ = ‖[W1 S; W2 KS; W3 T]‖∞")
        ax.set_ylabel("ν = RMS force error from sensor noise [N]")
        ax.set_title("H2/H∞ trade-off (h2hinfsyn, min ν s.t. γ ≤ γmax)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        figs["pareto"] = fig
    return figs


def write_pole_region_study(result: PoleRegionStudy, out_dir: str | os.PathLike) -> list[Path]:
    """Write ``summary.md``, ``results.json`` and the PNG figures into ``out_dir`` (created if needed).

    Returns
    -------
    list of pathlib.Path
        The files written.

    Raises
    ------
    InputError
        ``out_dir`` exists and is not a directory.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"{str(out)!r} exists and is not a directory: choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    p = out / "summary.md"
    p.write_text(render_summary(result), encoding="utf-8")
    written.append(p)
    p = out / "results.json"
    p.write_text(json.dumps(result.to_dict(), indent=1) + "\n", encoding="utf-8")
    written.append(p)
    for name, fig in _figures(result).items():
        p = out / f"{name}.png"
        fig.savefig(p, dpi=DPI, metadata={"Software": None})
        written.append(p)
    return written
