"""Sampling, quantified: what a digital implementation costs the seed paper's H∞ force loop.

For a continuous mixed-sensitivity design (seed paper §4, ``‖[W1 S; W2 K S; W3 T]‖∞``) and a sample rate
``f_s = 1/T``:

* the plant is sampled by zero-order hold (``control.c2d(G, T, "zoh")``: exact at the sampling instants for a
  DAC-driven actuator; Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, 3rd ed., §4.3);
* the weights by Tustin (``control.c2d(W, T, "tustin")``): the bilinear map keeps each weight stable, its
  DC gain and its H∞ norm, and puts |W(jω)| at the warped frequency ``(2/T) atan(ωT/2)``; a static weight
  stays the same number.  The generalized plant is then built from the sampled G and weights
  (:func:`hinf_lmi.discrete_generalized_plant`, the same ``augw`` structure as in continuous time);
* the continuous controller is discretised three ways (:func:`hinf_lmi.discretize_controller`): Tustin,
  Tustin prewarped at the loop's gain crossover, and ZOH; each is closed around the sampled generalized plant,
  and its discrete H∞ norm (:func:`hinf_lmi.hinf_norm_discrete`), Schur stability and margins
  (:func:`hinf_lmi.margins_discrete`) are computed;
* a controller is designed directly in discrete time at that rate on the same sampled problem
  (:func:`hinf_lmi.mixsyn_discrete`, verified by the discrete norm).

"Loses at most 10 % of γ" means ``γ_sampled ≤ 1.1 γ_continuous``; a discretised controller's ``status`` is
``"ok"`` only when its sampled loop is Schur-stable and meets that bound (``"exceeds_bound"``, ``"unstable"``,
``"unverified"`` — norm not computable — otherwise), and the lowest rate of each route is the lowest rate of the
grid where it is ``"ok"``.  The order-reduction tables are :func:`hinf_lmi.reduction_table` (balanced truncation,
each reduced controller re-verified on the full continuous plant).

The sampled nonlinear loop (:func:`experiments.simulation.closed_loop.simulate` with ``sample_time``,
``adc_bits``, ``delay_samples`` and ``saturation``) runs the paper's step and sine scenarios (Figs. 10 and 12 of
:func:`experiments.studies.reproduction.scenarios`) on the paper-calibrated model, continuous and sampled, with the
continuous design and with two discrete controllers that ``simulate`` runs at their own rate
(:func:`sim_controllers`): the Tustin discretisation prewarped at the crossover and the direct discrete design.

Designs: ``paper`` is Eq. 11 (:func:`experiments.models.paper.paper_plant_tf`) with the tuned weights
(:func:`experiments.models.paper.tuned_weights`); ``physical`` is the 4-state zero-force linearization of
:meth:`experiments.models.ehss.EHSSParams.alleyne_hedrick` (:func:`experiments.models.ehss.linearize`, as the
``tune --plant physical`` command builds it) with the same tuned weights (γ ≈ 0.59, verified).

:func:`run_sampling_study` computes, :func:`write_sampling_study` writes ``summary.md``, ``results.json`` and the
figures.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control
import numpy as np

from experiments.jsonsafe import jsonable
from experiments.models.ehss import EHSSParams, linearize
from experiments.models.paper import paper_plant_tf, tuned_weights
from experiments.simulation.closed_loop import simulate
from experiments.studies.reproduction import scenarios as paper_scenarios
from hinf_lmi import (
    closed_loop_discrete,
    discrete_generalized_plant,
    discretize_controller,
    hinf_norm_discrete,
    margins,
    margins_discrete,
    mixsyn,
    mixsyn_discrete,
    reduction_table,
)
from hinf_lmi.errors import ConfigError, HinfLmiError, InputError

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the same parser, packaged as tomli
    import tomli as tomllib

__all__ = [
    "DESIGNS",
    "DISCRETIZATIONS",
    "DesignSummary",
    "SampledPoint",
    "SampledRun",
    "SamplingConfig",
    "SIM_CONTROLLERS",
    "SamplingStudy",
    "check_sample_rate",
    "design_case",
    "evaluate_sampled",
    "load_config",
    "run_sampling_study",
    "sampled_problem",
    "sim_controllers",
    "write_sampling_study",
]

DESIGNS = ("paper", "physical")
#: Controller discretisations compared with the direct discrete design ("direct").
DISCRETIZATIONS = ("tustin", "prewarp", "zoh")
ROUTES = (*DISCRETIZATIONS, "direct")
#: The sample rate must be at least this multiple of the loop's gain crossover (in Hz): Nyquist.
MIN_RATE_CROSSOVER_FACTOR = 2.0
#: Relative slack of the γ checks (the synthesis routes' acceptance bound).
GAMMA_VERIFY_RTOL = 1e-6
#: Frequencies per decade of the grid fallback for margins the bilinear map cannot give.
GRID_POINTS_PER_DECADE = 400
#: The nonlinear-loop variants: continuous; sampled with ideal I/O; each I/O effect alone; all of them.
SIM_VARIANTS = ("continuous", "sampled_ideal", "sampled_adc", "sampled_delay", "sampled_saturation", "sampled")
#: The controllers of the nonlinear loop: the continuous design (run continuously, or discretised by simulate with
#: Tustin), and two discrete controllers run by simulate at their own rate: the design discretised by Tustin with
#: prewarp at the crossover, and the direct discrete design (:func:`hinf_lmi.mixsyn_discrete`).
SIM_CONTROLLERS = ("continuous", "prewarp", "direct")
#: Design statuses of a controller that verifies (stable, norm within its bound); "gamma_gap" only says that γ_opt is
#: not proved near the optimum, which does not matter for simulating the controller.
VERIFIED_STATUSES = ("ok", "gamma_gap")
#: The variants run with the discrete controllers (ideal I/O, and all I/O effects).
DISCRETE_SIM_VARIANTS = ("sampled_ideal", "sampled")


# ------------------------------------------------------------------------------------------------ config


def _positive(name: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
        raise ConfigError(f"{name} = {v!r} must be a finite positive number")
    return float(v)


@dataclass(frozen=True)
class SamplingConfig:
    """Parameters of the sampling study (``experiments/configs/sampling.toml`` documents each key).

    Attributes
    ----------
    designs : tuple of str
        Subset of :data:`DESIGNS`.
    rate_min_hz, rate_max_hz : float
        Ends of the log-spaced rate grid [Hz].
    n_rates : int
        Points of the grid.
    gamma_loss : float
        Accepted relative loss of γ (0.10: ``γ_sampled ≤ 1.1 γ``).
    continuous_method, direct_method : str
        Synthesis route of the continuous design (``mixsyn``) and of the direct discrete one.
    reduction : bool
        Compute the order-reduction tables.
    simulate : bool
        Run the sampled nonlinear loop.
    sim_rate_hz : float
        Its sample rate [Hz].
    adc_bits : int
        ADC resolution of the force sensor.
    adc_range_n : float
        Force sensor range ±R [N].
    delay_samples : int
        Computation delay [samples].
    valve_limit : float
        DAC / valve-driver range ±limit on the command (units of the paper's u).
    scenarios : tuple of str
        Keys of :func:`experiments.studies.reproduction.scenarios` to simulate (nonlinear ones).
    t_final : float or None
        Horizon override [s] (None: the scenario's own, 10 s).
    n_points : int
        Output samples of each simulation.
    """

    designs: tuple[str, ...] = DESIGNS
    rate_min_hz: float = 100.0
    rate_max_hz: float = 10_000.0
    n_rates: int = 15
    gamma_loss: float = 0.10
    continuous_method: str = "lmi"
    direct_method: str = "lmi"
    reduction: bool = True
    simulate: bool = True
    sim_rate_hz: float = 1000.0
    adc_bits: int = 16
    adc_range_n: float = 3500.0
    delay_samples: int = 1
    valve_limit: float = 3.0e8
    scenarios: tuple[str, ...] = ("fig10_step_nonlinear", "fig12_sine_nonlinear")
    t_final: float | None = None
    n_points: int = 2001

    def __post_init__(self) -> None:
        if not self.designs or any(d not in DESIGNS for d in self.designs):
            raise ConfigError(f"designs = {self.designs!r}: choose from {DESIGNS}")
        lo, hi = _positive("rate_min_hz", self.rate_min_hz), _positive("rate_max_hz", self.rate_max_hz)
        if lo > hi:
            raise ConfigError(f"rate_min_hz = {lo:g} is above rate_max_hz = {hi:g}")
        if isinstance(self.n_rates, bool) or not isinstance(self.n_rates, int) or not 1 <= self.n_rates <= 200:
            raise ConfigError(f"n_rates = {self.n_rates!r} must be an integer in 1..200")
        if not (isinstance(self.gamma_loss, (int, float)) and 0 < self.gamma_loss < 10):
            raise ConfigError(f"gamma_loss = {self.gamma_loss!r} must be a number in (0, 10), e.g. 0.1")
        for k in ("continuous_method", "direct_method"):
            if getattr(self, k) not in ("lmi", "riccati"):
                raise ConfigError(f"{k} = {getattr(self, k)!r} must be 'lmi' or 'riccati'")
        _positive("sim_rate_hz", self.sim_rate_hz)
        if isinstance(self.adc_bits, bool) or not isinstance(self.adc_bits, int) or not 1 <= self.adc_bits <= 32:
            raise ConfigError(f"adc_bits = {self.adc_bits!r} must be an integer in 1..32 (the ADC's resolution)")
        _positive("adc_range_n", self.adc_range_n)
        if isinstance(self.delay_samples, bool) or not isinstance(self.delay_samples, int) or not (
                0 <= self.delay_samples <= 1000):
            raise ConfigError(f"delay_samples = {self.delay_samples!r} must be a whole number of samples, 0..1000")
        _positive("valve_limit", self.valve_limit)
        known = {s.key for s in paper_scenarios() if s.model == "nonlinear"}
        if any(s not in known for s in self.scenarios):
            raise ConfigError(f"scenarios = {self.scenarios!r}: choose from {sorted(known)}")
        if self.t_final is not None:
            _positive("t_final", self.t_final)
        if isinstance(self.n_points, bool) or not isinstance(self.n_points, int) or self.n_points < 2:
            raise ConfigError(f"n_points = {self.n_points!r} must be an integer >= 2")

    @property
    def rates(self) -> np.ndarray:
        """The rate grid [Hz], log-spaced."""
        if self.n_rates == 1:
            return np.array([self.rate_min_hz])
        return np.logspace(math.log10(self.rate_min_hz), math.log10(self.rate_max_hz), self.n_rates)

    @property
    def adc_lsb(self) -> float:
        """The ADC's LSB [N]: ``2 R / 2**bits``."""
        return 2.0 * self.adc_range_n / 2.0 ** self.adc_bits

    def as_dict(self) -> dict[str, Any]:
        """The configuration as plain values."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


_TOML_KEYS = {
    "designs": ("designs", tuple),
    "rates.min_hz": ("rate_min_hz", None), "rates.max_hz": ("rate_max_hz", None), "rates.n": ("n_rates", None),
    "gamma_loss": ("gamma_loss", None),
    "methods.continuous": ("continuous_method", None), "methods.direct": ("direct_method", None),
    "reduction.enabled": ("reduction", None),
    "simulation.enabled": ("simulate", None), "simulation.rate_hz": ("sim_rate_hz", None),
    "simulation.adc_bits": ("adc_bits", None), "simulation.adc_range_n": ("adc_range_n", None),
    "simulation.delay_samples": ("delay_samples", None), "simulation.valve_limit": ("valve_limit", None),
    "simulation.scenarios": ("scenarios", tuple), "simulation.t_final": ("t_final", None),
    "simulation.n_points": ("n_points", None),
}


def load_config(path: str | os.PathLike) -> SamplingConfig:
    """Read a sampling-study TOML file (keys of ``experiments/configs/sampling.toml``).

    Raises
    ------
    ConfigError
        Missing/unreadable file, bad TOML, an unknown key or a bad value (the message names it).
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except OSError as exc:
        raise ConfigError(f"cannot read the config {str(p)!r}: {exc.strerror or exc}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: not valid TOML ({exc})") from None
    flat: dict[str, Any] = {}
    for k, v in data.items():
        if isinstance(v, dict):
            flat.update({f"{k}.{kk}": vv for kk, vv in v.items()})
        else:
            flat[k] = v
    kw: dict[str, Any] = {}
    for k, v in flat.items():
        if k not in _TOML_KEYS:
            raise ConfigError(f"{p}: unknown key {k!r}; known keys: {', '.join(sorted(_TOML_KEYS))}")
        name, cast = _TOML_KEYS[k]
        kw[name] = cast(v) if cast and isinstance(v, list) else v
    return SamplingConfig(**kw)


# ------------------------------------------------------------------------------------------------ pieces


def check_sample_rate(rate_hz: float, crossover: float, what: str) -> None:
    """Refuse a sample rate below twice the loop's gain crossover ``crossover`` [rad/s].

    Raises
    ------
    InputError
        One line naming the rate, the crossover and the least acceptable rate.

    Examples
    --------
    >>> check_sample_rate(1000.0, 17.2, "the paper design")
    >>> try:
    ...     check_sample_rate(5.0, 17.2, "the paper design")
    ... except InputError as exc:
    ...     print(str(exc).split(": ")[-1])
    sample at ≥ 5.475 Hz
    """
    need = MIN_RATE_CROSSOVER_FACTOR * crossover / (2.0 * math.pi)
    if not (isinstance(rate_hz, (int, float, np.floating)) and math.isfinite(rate_hz) and rate_hz >= need):
        raise InputError(f"sample rate {rate_hz!r} Hz is below twice the crossover of {what} "
                         f"(ωc = {crossover:.4g} rad/s = {crossover / (2 * math.pi):.4g} Hz): sample at ≥ "
                         f"{need:.4g} Hz")


@dataclass(frozen=True)
class DesignSummary:
    """The continuous design of one case and its verified numbers."""

    name: str
    G: Any
    weights: dict
    design: Any
    gamma: float
    gamma_b: float
    status: str
    gm_db: float
    pm_deg: float
    crossover: float
    order: int


def design_case(name: str, method: str = "lmi") -> DesignSummary:
    """The continuous design ``paper`` or ``physical`` (module docstring), verified.

    Raises
    ------
    InputError
        Unknown name.
    HinfLmiError
        The design fails (a study around a broken design would mean nothing).
    """
    if name == "paper":
        G = control.ss(paper_plant_tf())
    elif name == "physical":
        G = control.ss(linearize(EHSSParams.alleyne_hedrick()))
    else:
        raise InputError(f"design {name!r} is unknown: choose from {DESIGNS}")
    W = tuned_weights()
    d = mixsyn(G, W["W1"], W["W2"], W["W3"], method=method)
    if d.status != "ok":
        raise HinfLmiError(f"the continuous {name} design is not verified ({d.status}): "
                           f"{d.diagnostics.get('verification', '')}")
    m = margins(G, d.K)
    return DesignSummary(name=name, G=G, weights=W, design=d, gamma=float(d.gamma), gamma_b=float(d.gamma_b),
                         status=d.status, gm_db=float(m.gm_db), pm_deg=float(m.pm_deg), crossover=float(m.wc_gain),
                         order=int(d.K.nstates))


def _static_gain(W: Any) -> float | None:
    tf = control.tf(W)
    num, den = np.atleast_1d(np.squeeze(tf.num[0][0])), np.atleast_1d(np.squeeze(tf.den[0][0]))
    num = np.trim_zeros(num, "f")
    if num.size <= 1 and den.size == 1:
        return float(num[0] / den[0]) if num.size else 0.0
    return None


def sampled_problem(G: Any, weights: dict, rate_hz: float) -> tuple[control.StateSpace, dict, Any]:
    """The ZOH-sampled plant, the Tustin-sampled weights and their discrete generalized plant at ``rate_hz``.

    Examples
    --------
    >>> Gd, Wd, gp = sampled_problem(paper_plant_tf(), tuned_weights(), 1000.0)
    >>> Gd.dt, gp.P.nstates, round(Wd["W2"], 10)
    (0.001, 4, 6.523e-07)
    """
    Ts = 1.0 / float(rate_hz)
    Gd = control.c2d(control.ss(G), Ts, "zoh")
    Wd = {}
    for k, W in weights.items():
        if W is None:
            Wd[k] = None
            continue
        g = _static_gain(W)
        Wd[k] = g if g is not None else control.c2d(control.ss(W), Ts, "tustin")
    gp = discrete_generalized_plant(Gd, Wd.get("W1"), Wd.get("W2"), Wd.get("W3"))
    return Gd, Wd, gp


@dataclass(frozen=True)
class SampledPoint:
    """One sampled controller at one rate, verified on the sampled generalized plant.

    Attributes
    ----------
    design, route : str
        Design name; ``tustin``, ``prewarp``, ``zoh`` (the continuous controller discretised) or ``direct``
        (:func:`hinf_lmi.mixsyn_discrete`).
    rate_hz : float
    gamma : float
        Discrete H∞ norm of the sampled loop (``inf`` unstable, ``nan`` not computable).
    gamma_ratio : float
        ``gamma / γ_continuous``.
    stable : bool
        Schur stability of the sampled closed loop.
    bound : float
        ``(1 + gamma_loss) γ_continuous``; for ``direct`` also its own design bound ``γ_b`` must hold.
    status : str
        ``"ok"``, ``"exceeds_bound"``, ``"unstable"`` or ``"unverified"`` (module docstring).
    gm_db, pm_deg : float
        Margins of ``G_d K_d`` (``nan`` when not computable).
    margins_method : str
        ``"bilinear"`` (:func:`hinf_lmi.margins_discrete`) or ``"grid"`` (dense frequency grid, where the bilinear
        map is ill-conditioned) or ``"none"``.
    K : control.StateSpace
    diagnostics : dict
    """

    design: str
    route: str
    rate_hz: float
    gamma: float
    gamma_ratio: float
    stable: bool
    bound: float
    status: str
    gm_db: float
    pm_deg: float
    margins_method: str
    K: Any = field(repr=False, compare=False)
    diagnostics: dict = field(default_factory=dict, compare=False)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (without the controller)."""
        return {"design": self.design, "route": self.route, "rate_hz": self.rate_hz, "gamma": self.gamma,
                "gamma_ratio": self.gamma_ratio, "stable": self.stable, "bound": self.bound, "status": self.status,
                "gm_db": self.gm_db, "pm_deg": self.pm_deg, "margins_method": self.margins_method,
                "controller_order": int(self.K.nstates), "diagnostics": self.diagnostics}


def _grid_margins(Gd: Any, Kd: Any) -> tuple[float, float]:
    """GM [dB] and PM [deg] of ``Gd Kd`` on a dense frequency grid up to Nyquist (fallback)."""
    T = float(Gd.dt)
    w = np.logspace(-4, math.log10(math.pi / T), int(GRID_POINTS_PER_DECADE * (math.log10(math.pi / T) + 4)))
    z = np.exp(1j * w * T)
    L = np.array([complex(np.squeeze(Gd(zz)) * np.squeeze(Kd(zz))) for zz in z])
    mag, ph = np.abs(L), np.unwrap(np.angle(L))
    pm, gm = math.inf, math.inf
    for i in np.nonzero(np.diff(np.sign(mag - 1.0)))[0]:
        pm = min(pm, float(np.degrees(math.pi + ph[i]) % 360.0))
        pm = pm if pm <= 180.0 else pm - 360.0
    shifted = (ph + math.pi) / (2 * math.pi)
    for i in np.nonzero(np.diff(np.floor(shifted)))[0]:
        gm = min(gm, -20.0 * math.log10(max(mag[i], 1e-300)))
    return gm, pm


def _balanced(sys: Any) -> control.StateSpace:
    """The same system after a diagonal similarity that balances ``A`` (LAPACK ``gebal``, no permutation).

    The sampled loops mix pascals, micrometres and controller states; without it ``A + I`` of the bilinear map
    (norm and margins) is numerically singular although no pole is near ``z = −1``.
    """
    import scipy.linalg

    A = np.asarray(sys.A, dtype=float)
    if A.shape[0] == 0:
        return sys
    _, (sc, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    return control.ss(A / sc[:, None] * sc[None, :], np.asarray(sys.B, dtype=float) / sc[:, None],
                      np.asarray(sys.C, dtype=float) * sc[None, :], np.asarray(sys.D, dtype=float), sys.dt)


def evaluate_sampled(design: str, route: str, rate_hz: float, Gd: Any, gp: Any, Kd: Any, gamma_c: float,
                     gamma_loss: float, design_bound: float | None = None, diagnostics: dict | None = None
                     ) -> SampledPoint:
    """Close ``Kd`` around the sampled generalized plant ``gp`` and verify it (module docstring).

    Raises
    ------
    InputError
        ``Kd`` and the plant have different sample times (one line, from
        :func:`hinf_lmi.closed_loop_discrete`).
    """
    diag = dict(diagnostics or {})
    cl = closed_loop_discrete(gp.P, Kd, gp.nmeas, gp.ncon)
    rho = float(np.max(np.abs(np.linalg.eigvals(np.asarray(cl.A, dtype=float))))) if cl.nstates else 0.0
    stable = rho < 1.0
    diag["spectral_radius"] = rho
    try:
        gamma = float(hinf_norm_discrete(_balanced(cl))[0]) if stable else math.inf
    except HinfLmiError as exc:
        gamma = math.nan
        diag["norm_error"] = str(exc)
    bound = (1.0 + gamma_loss) * gamma_c
    if not stable:
        status = "unstable"
    elif not math.isfinite(gamma):
        status = "unverified"
    elif gamma > bound * (1 + GAMMA_VERIFY_RTOL) or (
            design_bound is not None and gamma > design_bound * (1 + GAMMA_VERIFY_RTOL)):
        status = "exceeds_bound"
    else:
        status = "ok"
    gm = pm = math.nan
    mmethod = "none"
    if stable:
        try:
            m = margins_discrete(_balanced(Gd), _balanced(Kd))
            gm, pm, mmethod = float(m.gm_db), float(m.pm_deg), "bilinear"
            diag["gain_crossovers"] = [float(w) for w in m.gain_crossovers]
        except HinfLmiError as exc:
            diag["margins_error"] = str(exc)
            gm, pm = _grid_margins(Gd, Kd)
            mmethod = "grid"
    return SampledPoint(design=design, route=route, rate_hz=float(rate_hz), gamma=gamma,
                        gamma_ratio=gamma / gamma_c, stable=stable, bound=bound, status=status, gm_db=gm, pm_deg=pm,
                        margins_method=mmethod, K=Kd, diagnostics=diag)


def _points_for(case: DesignSummary, rate: float, cfg: SamplingConfig) -> list[SampledPoint]:
    check_sample_rate(rate, case.crossover, f"the {case.name} design")
    Gd, Wd, gp = sampled_problem(case.G, case.weights, rate)
    out = []
    for route in DISCRETIZATIONS:
        Kd = discretize_controller(case.design.K, rate, route,
                                   prewarp_frequency=case.crossover if route == "prewarp" else None,
                                   bandwidth=case.crossover)
        out.append(evaluate_sampled(case.name, route, rate, Gd, gp, Kd, case.gamma, cfg.gamma_loss))
    t0 = time.perf_counter()
    try:
        dd = mixsyn_discrete(Gd, Wd.get("W1"), Wd.get("W2"), Wd.get("W3"), method=cfg.direct_method)
    except HinfLmiError as exc:
        out.append(SampledPoint(design=case.name, route="direct", rate_hz=float(rate), gamma=math.nan,
                                gamma_ratio=math.nan, stable=False, bound=(1 + cfg.gamma_loss) * case.gamma,
                                status="failed", gm_db=math.nan, pm_deg=math.nan, margins_method="none",
                                K=control.ss([], [], [], [[0.0]], 1.0 / rate),
                                diagnostics={"error": f"{type(exc).__name__}: {exc}"}))
        return out
    diag = {"design_status": dd.status, "gamma_opt": float(dd.gamma_opt), "gamma_b": float(dd.gamma_b),
            "synthesis_s": time.perf_counter() - t0, "method": cfg.direct_method}
    if "gamma_opt_warning" in dd.diagnostics:
        diag["gamma_opt_warning"] = dd.diagnostics["gamma_opt_warning"]
    p = evaluate_sampled(case.name, "direct", rate, Gd, gp, dd.K, case.gamma, cfg.gamma_loss,
                         design_bound=float(dd.gamma_b), diagnostics=diag)
    out.append(p)
    return out


def _lowest_rates(points: tuple[SampledPoint, ...], designs: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    """Per design and route: the lowest grid rate with status "ok", such that every faster rate is "ok" too."""
    res: dict[str, dict[str, Any]] = {}
    for d in designs:
        res[d] = {}
        for route in ROUTES:
            pts = sorted((p for p in points if p.design == d and p.route == route), key=lambda p: p.rate_hz)
            lowest = None
            for p in reversed(pts):
                if p.status != "ok":
                    break
                lowest = p.rate_hz
            res[d][route] = lowest
    return res


# ------------------------------------------------------------------------------------------------ simulation


@dataclass(frozen=True)
class SampledRun:
    """One simulation of the nonlinear loop: ``variant`` one of :data:`SIM_VARIANTS` — ``continuous``,
    ``sampled_ideal`` (ZOH + Tustin only), one I/O effect alone, or ``sampled`` (ADC, delay and DAC saturation);
    ``controller`` one of :data:`SIM_CONTROLLERS`."""

    scenario: str
    figure: str
    variant: str
    metrics: Any
    t: np.ndarray = field(repr=False, compare=False)
    r: np.ndarray = field(repr=False, compare=False)
    F: np.ndarray = field(repr=False, compare=False)
    u: np.ndarray = field(repr=False, compare=False)
    n_input_saturated_steps: int = 0
    sim_time_s: float = 0.0
    error: str | None = None
    controller: str = "continuous"


def sim_controllers(case: DesignSummary, rate_hz: float, method: str = "lmi") -> dict[str, Any]:
    """The controllers of the nonlinear loop at ``rate_hz`` (:data:`SIM_CONTROLLERS`): the continuous design, its
    Tustin discretisation prewarped at the crossover, and the direct discrete design on the sampled problem
    (``method`` its route), each verified.

    Raises
    ------
    HinfLmiError
        The direct design fails or its controller does not verify (status not in :data:`VERIFIED_STATUSES`).
    """
    Kp = discretize_controller(case.design.K, rate_hz, "prewarp", prewarp_frequency=case.crossover,
                               bandwidth=case.crossover)
    Gd, Wd, _ = sampled_problem(case.G, case.weights, rate_hz)
    dd = mixsyn_discrete(Gd, Wd.get("W1"), Wd.get("W2"), Wd.get("W3"), method=method)
    if dd.status not in VERIFIED_STATUSES:
        raise HinfLmiError(f"the direct discrete {case.name} design at {rate_hz:g} Hz is not verified "
                           f"({dd.status}): {dd.diagnostics.get('verification', '')}")
    return {"continuous": case.design.K, "prewarp": Kp, "direct": dd.K}


def _simulate_runs(case: DesignSummary, cfg: SamplingConfig) -> tuple[SampledRun, ...]:
    check_sample_rate(cfg.sim_rate_hz, case.crossover, f"the {case.name} design")
    params = EHSSParams.paper_calibrated()
    Ts = 1.0 / cfg.sim_rate_hz
    controllers = sim_controllers(case, cfg.sim_rate_hz, cfg.direct_method)
    runs = []
    for s in paper_scenarios():
        if s.key not in cfg.scenarios:
            continue
        tf = s.t_final if cfg.t_final is None else cfg.t_final
        adc = {"adc_bits": cfg.adc_bits, "adc_range": cfg.adc_range_n}
        kws = {"continuous": {},
               "sampled_ideal": {"sample_time": Ts},
               "sampled_adc": {"sample_time": Ts, **adc},
               "sampled_delay": {"sample_time": Ts, "delay_samples": cfg.delay_samples},
               "sampled_saturation": {"sample_time": Ts, "saturation": cfg.valve_limit},
               "sampled": {"sample_time": Ts, **adc, "delay_samples": cfg.delay_samples,
                           "saturation": cfg.valve_limit}}
        for name in SIM_CONTROLLERS:
            # the discrete controllers run at their own rate (their dt is Ts): sample_time is checked against it
            for variant in (SIM_VARIANTS if name == "continuous" else DISCRETE_SIM_VARIANTS):
                try:
                    res = simulate(params, controllers[name], s.reference, tf, disturbance=s.disturbance,
                                   n_points=cfg.n_points, **kws[variant])
                except HinfLmiError as exc:
                    runs.append(SampledRun(s.key, s.figure, variant, None, np.zeros(0), np.zeros(0), np.zeros(0),
                                           np.zeros(0), error=f"{type(exc).__name__}: {exc}", controller=name))
                    continue
                runs.append(SampledRun(s.key, s.figure, variant, res.metrics, res.t, res.r, res.F, res.u,
                                       res.n_input_saturated_steps, res.sim_time_s, controller=name))
    return tuple(runs)


# ------------------------------------------------------------------------------------------------ study


@dataclass(frozen=True)
class SamplingStudy:
    """Everything the sampling study computed (built once by :func:`run_sampling_study`).

    Attributes
    ----------
    config : SamplingConfig
    designs : dict of str to DesignSummary
    points : tuple of SampledPoint
        Every design × rate × route.
    lowest_rates : dict
        ``{design: {route: rate_hz or None}}`` — the lowest grid rate from which on every rate is ``"ok"``.
    reductions : dict of str to hinf_lmi.reduce.ReductionTable
    runs : tuple of SampledRun
        The nonlinear loop of the paper design (empty when ``config.simulate`` is false).
    timings : dict
    """

    config: SamplingConfig
    designs: dict
    points: tuple
    lowest_rates: dict
    reductions: dict
    runs: tuple
    timings: dict

    def point(self, design: str, route: str, rate_hz: float) -> SampledPoint:
        """The point nearest ``rate_hz`` of a design and route."""
        pts = [p for p in self.points if p.design == design and p.route == route]
        if not pts:
            raise InputError(f"no points for design {design!r}, route {route!r}")
        return min(pts, key=lambda p: abs(math.log(p.rate_hz / rate_hz)))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (through :func:`experiments.jsonsafe.jsonable` when written)."""
        return {
            "config": self.config.as_dict(),
            "adc_lsb_n": self.config.adc_lsb,
            "designs": {k: {"gamma": d.gamma, "gamma_b": d.gamma_b, "status": d.status, "gm_db": d.gm_db,
                            "pm_deg": d.pm_deg, "crossover_rad_s": d.crossover, "order": d.order}
                        for k, d in self.designs.items()},
            "points": [p.as_dict() for p in self.points],
            "lowest_rates_hz": self.lowest_rates,
            "reduction": {k: {"rows": t.as_dicts(), "lowest_order_within_5pct": t.lowest_order_within,
                              "full_gamma": t.full_gamma} for k, t in self.reductions.items()},
            "simulations": [{"scenario": r.scenario, "figure": r.figure, "controller": r.controller,
                             "variant": r.variant,
                             "metrics": r.metrics.as_dict() if r.metrics is not None else None,
                             "input_saturated_steps": r.n_input_saturated_steps, "sim_time_s": r.sim_time_s,
                             "error": r.error} for r in self.runs],
            "timings_s": self.timings,
        }


def run_sampling_study(config: SamplingConfig | None = None) -> SamplingStudy:
    """Run the sampling study (module docstring); no file I/O.

    Raises
    ------
    InputError
        A rate of the grid (or the simulation rate) below twice a design's crossover.
    HinfLmiError
        A continuous design fails.
    """
    cfg = config or SamplingConfig()
    if not isinstance(cfg, SamplingConfig):
        raise InputError(f"config must be a SamplingConfig, not {type(cfg).__name__}")
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    designs = {name: design_case(name, cfg.continuous_method) for name in cfg.designs}
    for case in designs.values():   # every rate is checked before any work is done
        for rate in cfg.rates:
            check_sample_rate(float(rate), case.crossover, f"the {case.name} design")
    timings["designs"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    points = tuple(p for case in designs.values() for rate in cfg.rates for p in _points_for(case, float(rate), cfg))
    timings["rate_sweep"] = time.perf_counter() - t1
    t2 = time.perf_counter()
    reductions = {}
    if cfg.reduction:
        for name, case in designs.items():
            W = case.weights
            reductions[name] = reduction_table(case.design, case.G, W["W1"], W["W2"], W["W3"])
    timings["reduction"] = time.perf_counter() - t2
    t3 = time.perf_counter()
    runs: tuple = ()
    if cfg.simulate:
        case = designs.get("paper") or design_case("paper", cfg.continuous_method)
        runs = _simulate_runs(case, cfg)
    timings["simulation"] = time.perf_counter() - t3
    timings["total"] = time.perf_counter() - t0
    return SamplingStudy(config=cfg, designs=designs, points=points,
                         lowest_rates=_lowest_rates(points, cfg.designs), reductions=reductions, runs=runs,
                         timings=timings)


# ------------------------------------------------------------------------------------------------ writing


def _fmt(x: Any, spec: str = ".4g") -> str:
    if x is None:
        return "—"
    if isinstance(x, float) and math.isnan(x):
        return "n/a"
    if isinstance(x, float) and math.isinf(x):
        return "∞"
    return format(x, spec)


ROUTE_LABELS = {"tustin": "Tustin", "prewarp": "Tustin, prewarp at ωc", "zoh": "ZOH",
                "direct": "direct discrete design"}


SIM_LABELS = {"continuous": "continuous", "prewarp": "Tustin, prewarp at ωc (discrete)",
              "direct": "direct discrete design"}


def _summary_md(s: SamplingStudy) -> str:
    cfg = s.config
    L = ["## Sampling, quantified", ""]
    L.append(f"Plant sampled by ZOH, weights by Tustin (static W2 unchanged), generalized plant rebuilt from them; "
             f"rates {cfg.rate_min_hz:g}–{cfg.rate_max_hz:g} Hz ({cfg.n_rates} log-spaced points). A sampled "
             f"controller is *ok* when its sampled loop is Schur-stable and γ ≤ {1 + cfg.gamma_loss:g}·γ_continuous "
             f"(discrete H∞ norm); the direct discrete design is `mixsyn_discrete(method=\"{cfg.direct_method}\")` "
             "and must also meet its own bound γ_b.")
    L.append("")
    L.append("| design | γ (continuous) | PM [deg] | GM [dB] | ωc [rad/s] | order |")
    L.append("|---|---|---|---|---|---|")
    for d in s.designs.values():
        L.append(f"| {d.name} | {d.gamma:.4f} | {d.pm_deg:.1f} | {_fmt(d.gm_db, '.1f')} | {d.crossover:.3g} | "
                 f"{d.order} |")
    L.append("")
    L.append(f"Lowest rate of the grid from which on γ is within {100 * cfg.gamma_loss:g} % (every faster rate "
             "too):")
    L.append("")
    L.append("| design | " + " | ".join(ROUTE_LABELS[r] for r in ROUTES) + " |")
    L.append("|---|" + "---|" * len(ROUTES))
    for d in s.designs:
        L.append(f"| {d} | " + " | ".join(f"{_fmt(s.lowest_rates[d][r], '.4g')} Hz" if s.lowest_rates[d][r]
                                           else "none" for r in ROUTES) + " |")
    for d in s.designs:
        L.append("")
        L.append(f"γ / PM [deg] against the rate, {d} design (status in brackets where not ok):")
        L.append("")
        L.append("| rate [Hz] | " + " | ".join(ROUTE_LABELS[r] for r in ROUTES) + " |")
        L.append("|---|" + "---|" * len(ROUTES))
        for rate in cfg.rates:
            cells = []
            for r in ROUTES:
                p = s.point(d, r, float(rate))
                tag = "" if p.status == "ok" else f" ({p.status})"
                cells.append(f"{_fmt(p.gamma, '.4f')} / {_fmt(p.pm_deg, '.1f')}{tag}")
            L.append(f"| {rate:.4g} | " + " | ".join(cells) + " |")
    multi: dict[tuple[str, str], list[float]] = {}
    for p in s.points:
        if len(p.diagnostics.get("gain_crossovers", ())) > 1:
            multi.setdefault((p.design, p.route), []).append(p.rate_hz)
    if multi:
        L.append("")
        L.append("Loops with more than one gain crossover (the PM is the smallest over them, "
                 "`margins_discrete`): " + "; ".join(
                     f"{d} {ROUTE_LABELS[r]} at {min(v):.4g}–{max(v):.4g} Hz ({len(v)} rates)"
                     for (d, r), v in multi.items()) + ".")
    grid = sorted({p.design for p in s.points if p.margins_method == "grid"})
    if grid:
        L.append("")
        L.append(f"Margins marked by a dense frequency grid ({', '.join(grid)}: some rates) where the bilinear map of "
                 "`margins_discrete` is ill-conditioned (controller poles near z = −1).")
    if s.reductions:
        for name, t in s.reductions.items():
            L.append("")
            L.append(f"Order reduction (balanced truncation, re-verified on the full continuous plant), {name} "
                     f"design: lowest order within 5 % of the full-order γ = {t.full_gamma:.4f}: "
                     f"{t.lowest_order_within if t.lowest_order_within is not None else 'none'}.")
            L.append("")
            L.append("| order | γ | GM [dB] | PM [deg] | status (bound γ_b) |")
            L.append("|---|---|---|---|---|")
            for r in t.rows:
                L.append(f"| {r.order} | {_fmt(r.gamma, '.4f')} | {_fmt(r.gm_db, '.1f')} | {_fmt(r.pm_deg, '.1f')} | "
                         f"{r.status} |")
    if s.runs:
        L.append("")
        L.append(f"Sampled nonlinear loop (paper design, paper-calibrated model): {cfg.sim_rate_hz:g} Hz, "
                 f"{cfg.adc_bits}-bit ADC on ±{cfg.adc_range_n:g} N (LSB {cfg.adc_lsb:.4g} N), "
                 f"{cfg.delay_samples} sample(s) computation delay, DAC/valve-driver range ±{cfg.valve_limit:.3g} "
                 "(units of u). `sampled_ideal` is the same rate without ADC, delay and saturation; `sampled_adc`, "
                 "`sampled_delay`, `sampled_saturation` add one of them; `sampled` all three. Controllers: "
                 "*continuous* is the continuous design (discretised by `simulate` with Tustin when sampled); "
                 f"*{SIM_LABELS['prewarp']}* and *{SIM_LABELS['direct']}* (`mixsyn_discrete(method="
                 f"\"{cfg.direct_method}\")` at {cfg.sim_rate_hz:g} Hz) are discrete controllers that `simulate` "
                 "runs as given, at their own rate.")
        L.append("")
        L.append("| scenario | controller | variant | IAE [N s] | RMS e [N] | overshoot [%] | settling [s] | "
                 "steady e [N] | peak u | saturated steps |")
        L.append("|---|---|---|---|---|---|---|---|---|---|")
        for r in sorted(s.runs, key=lambda r: (r.figure, SIM_VARIANTS.index(r.variant),
                                               SIM_CONTROLLERS.index(r.controller))):
            if r.metrics is None:
                L.append(f"| {r.figure} {r.scenario} | {SIM_LABELS[r.controller]} | {r.variant} | failed: {r.error} "
                         "| | | | | | |")
                continue
            m = r.metrics
            L.append(f"| {r.figure} | {SIM_LABELS[r.controller]} | {r.variant} | {m.iae:.4g} | {m.rms_error:.4g} | "
                     f"{_fmt(m.overshoot, '.3g')} | {_fmt(m.settling_time, '.3g')} | "
                     f"{_fmt(m.steady_state_error, '.4g')} | {m.peak_u:.3g} | {r.n_input_saturated_steps} |")
    L.append("")
    L.append(f"Computed in {s.timings.get('total', 0.0):.1f} s (rate sweep {s.timings.get('rate_sweep', 0.0):.1f} s, "
             f"simulations {s.timings.get('simulation', 0.0):.1f} s).")
    L.append("")
    return "\n".join(L)


def _figures(s: SamplingStudy, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    names = list(s.designs)
    fig, axes = plt.subplots(2, len(names), figsize=(5.0 * len(names), 6.0), squeeze=False, sharex=True)
    styles = {"tustin": "o-", "prewarp": "s--", "zoh": "^-", "direct": "d-"}
    for j, d in enumerate(names):
        case = s.designs[d]
        for r in ROUTES:
            pts = sorted((p for p in s.points if p.design == d and p.route == r), key=lambda p: p.rate_hz)
            x = [p.rate_hz for p in pts]
            axes[0, j].semilogx(x, [p.gamma if math.isfinite(p.gamma) else np.nan for p in pts], styles[r],
                                ms=3, label=ROUTE_LABELS[r])
            axes[1, j].semilogx(x, [p.pm_deg for p in pts], styles[r], ms=3, label=ROUTE_LABELS[r])
        axes[0, j].axhline(case.gamma, color="k", lw=0.8, label="continuous")
        axes[0, j].axhline((1 + s.config.gamma_loss) * case.gamma, color="k", ls=":", lw=0.8,
                           label=f"+{100 * s.config.gamma_loss:g} %")
        axes[1, j].axhline(case.pm_deg, color="k", lw=0.8, label="continuous")
        axes[0, j].set_title(f"{d} design")
        axes[0, j].set_ylabel("γ (discrete H∞ norm)")
        axes[1, j].set_ylabel("phase margin [deg]")
        axes[1, j].set_xlabel("sample rate [Hz]")
        top = np.nanmax([p.gamma for p in s.points if p.design == d and math.isfinite(p.gamma)] + [case.gamma])
        axes[0, j].set_ylim(0.9 * case.gamma, min(top * 1.05, 3.0 * case.gamma))
        for a in axes[:, j]:
            a.grid(True, which="both", lw=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    p = out / "gamma_pm_vs_rate.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    paths.append(p)
    if s.runs:
        scen = list(dict.fromkeys(r.scenario for r in s.runs))
        fig, axes = plt.subplots(1, len(scen), figsize=(5.5 * len(scen), 3.6), squeeze=False)
        for j, key in enumerate(scen):
            ax = axes[0, j]
            first = True
            for r in s.runs:
                if r.scenario != key or r.metrics is None:
                    continue
                if first:
                    ax.plot(r.t, r.r, "k:", lw=0.8, label="reference")
                    first = False
                if r.controller == "continuous" and r.variant in ("continuous", "sampled_ideal", "sampled"):
                    ax.plot(r.t, r.F, lw=1.0, label=r.variant)
                elif r.controller != "continuous" and r.variant == "sampled":
                    ax.plot(r.t, r.F, lw=1.0, ls="--", label=f"{SIM_LABELS[r.controller]}, {r.variant}")
            if any(r.scenario == key and "step" in key for r in s.runs):
                ax.set_xlim(0.0, min(1.0, float(s.runs[0].t[-1]) if s.runs[0].t.size else 1.0))
            ax.set_title(f"{next(r.figure for r in s.runs if r.scenario == key)}: {key}")
            ax.set_xlabel("t [s]")
            ax.set_ylabel("F [N]")
            ax.grid(True, lw=0.3)
            ax.legend(fontsize=7)
        fig.tight_layout()
        p = out / "sampled_loop.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        paths.append(p)
    return paths


def write_sampling_study(result: SamplingStudy, out_dir: str | os.PathLike) -> list[Path]:
    """Write ``summary.md``, ``results.json`` (:mod:`experiments.jsonsafe`) and the figures into ``out_dir``.

    Raises
    ------
    InputError
        ``out_dir`` exists and is not a directory.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"out_dir {str(out)!r} exists and is not a directory: give a directory")
    out.mkdir(parents=True, exist_ok=True)
    md = out / "summary.md"
    md.write_text(_summary_md(result))
    js = out / "results.json"
    js.write_text(json.dumps(jsonable(result.to_dict()), indent=1, allow_nan=False))
    return [md, js, *_figures(result, out)]
