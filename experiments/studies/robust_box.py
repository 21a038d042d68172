"""Certified robustness of the EHSS force loop over a box of bulk modulus and leakage.

The seed paper (``/work/shared/seed/paper.md``, Sec. 4-5) calls its mixed-sensitivity design (its Eq. 11 plant,
``‖[W1 S; W2 K S; W3 T]‖∞ ≤ γ``) robust; the sweeps of :mod:`experiments.studies.bulk_leakage` test that on a
grid.  Here the claim is certified over the whole box ``βe ∈ [βe_min, βe_max]``, ``Ctm ∈ [Ctm_min, Ctm_max]`` with
:mod:`hinf_lmi.robust`.

Parametrisation.  In :func:`experiments.models.ehss.linearize` (the Jacobian of the corrected Eq. 6) the bulk
modulus and the leakage enter only through :math:`\\alpha = 4\\beta_e A/V_t`,
:math:`\\gamma = 4 C_d \\beta_e w/(V_t\\sqrt\\rho)`
(both proportional to βe) and :math:`\\partial \\dot x_3/\\partial x_3 = -(4\\beta_e/V_t)(C_{tm} + K_c)`; at an
equilibrium holding the force F the spool opening is :math:`x_4 = \\beta x_3/(\\gamma r)` so that
:math:`K_c = C_{tm}\\,|x_3|\\,r'/r` is proportional to :math:`C_{tm}` (r the orifice root at :math:`x_3 = F/A`,
independent of βe and Ctm).  Hence the A matrix of the rigid-load (paper-calibrated) and of the mass-load
(:meth:`~experiments.models.ehss.EHSSParams.alleyne_hedrick`) models is affine in

.. math::

    \\theta_1 = \\beta_e, \\qquad \\theta_2 = \\beta_e C_{tm},

with ``B, C, D`` constant (the valve and the force output do not involve βe or Ctm).  The image of the box is
the convex trapezoid with the four corner images as vertices: for fixed :math:`\\theta_1 = \\beta_e`,
:math:`\\theta_2` runs over the segment :math:`[\\beta_e C_{min}, \\beta_e C_{max}]` between the two rays
:math:`\\theta_2 = C_{min}\\theta_1` and :math:`\\theta_2 = C_{max}\\theta_1`.
``tests/experiments/studies/test_robust_box.py`` checks both statements against
:func:`~experiments.models.ehss.linearize` at random points.

The generalized plant is assembled here (``augw`` convention of :func:`hinf_lmi.generalized_plant`, the weights'
realisations taken from it) rather than by :func:`hinf_lmi.generalized_plant`, which balances a stable plant's
realisation: balancing depends on θ and would destroy the affine dependence.  The plant states are scaled by one
fixed power-of-two diagonal matrix (pascals vs. 1e-14 m of spool travel) common to all θ.

Robust weight tuning (:func:`robust_tune`, the ``[tune]`` table, ``hinf-lmi robust --tune``) is the box
counterpart of :func:`weights.tune.tune` (the automatic version of the paper's Sec. 4.4 weight selection): the
highest W1 bandwidth for which one controller is certified with γ_wc ≤ 1 over the whole box, with the margin spec on
a grid and the step spec on the nonlinear model, searched by :func:`weights.bisect_bandwidth`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control
import numpy as np
import scipy.linalg

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

import hinf_lmi
from experiments.jsonsafe import jsonable
from experiments.models.ehss import EHSSParams, linearize, operating_point
from experiments.models.paper import paper_weights, tuned_params, tuned_weights
from experiments.simulation.closed_loop import Reference, simulate
from hinf_lmi.errors import ConfigError, HinfLmiError, InputError, SolverError
from hinf_lmi.robust import AffinePlantFamily, box_vertices, certify, certify_union, grid_worst_case, synthesize
from weights import bisect_bandwidth, scale_bandwidth
from weights.tune import build_weights

__all__ = [
    "BULK_MODULUS_RANGE",
    "LEAKAGE_RANGE",
    "EHSSFamily",
    "RobustBoxConfig",
    "RobustStudy",
    "RobustTuneConfig",
    "RobustTuneResult",
    "box_grid",
    "box_pieces",
    "ehss_family",
    "load_robust_config",
    "parse_robust_config",
    "robust_tune",
    "run_robust_study",
    "study_from_config",
    "summary_markdown",
    "summary_record",
    "tune_from_config",
    "tune_record",
    "write_robust_report",
]

#: Default bulk-modulus range [Pa].
BULK_MODULUS_RANGE = (0.2e9, 2.0e9)
#: Default leakage range [m^3/(s Pa)].
LEAKAGE_RANGE = (1e-14, 1e-12)


# ======================================================================================================================
# configuration (experiments/configs/robust_box.toml)
# ======================================================================================================================
#: Named base parameter sets of :class:`experiments.models.ehss.EHSSParams` (classmethod names).
PLANT_BASES = ("paper_calibrated", "alleyne_hedrick")
#: Named weight sets of :mod:`experiments.models.paper` (``<name>_weights()``).
WEIGHT_SETS = ("tuned", "paper")
#: Keys of each section of the configuration file and their defaults.
CONFIG_DEFAULTS: dict[str, dict[str, Any]] = {
    "box": {"beta_e": list(BULK_MODULUS_RANGE), "ctm": list(LEAKAGE_RANGE)},
    "plant": {"base": "paper_calibrated", "force": 0.0},
    "design": {"weights": "tuned"},
    "grid": {"grid_n": 50, "map_n": 15, "lb_n": 5},
    "certificate": {"pieces_n": 2, "refine_n": 4},
    "synthesis": {"iterations": 2, "maxfev": 1500},
    "simulation": {"step_amplitude": 1000.0, "t_final": 1.0},
    "widened": {"ctm_max": 1e-11},
    "tune": {"enabled": False, "scale": [0.15, 1.0], "w3_fixed": True, "steps": 3, "w2_scale": 0.06, "iterations": 2,
             "maxfev": 1000, "pieces_n": 2,
             "margin_n": 15, "t_final": 2.0, "gamma_max": 1.0, "gm_min_db": 6.0, "pm_min_deg": 45.0,
             "overshoot_max": 0.05, "sse_max": 0.01, "settling_max": 1.5, "prefilter": True,
             "prefilter_tau": [0.01, 2.0], "prefilter_leads": [0.0, 0.25, 0.5], "w1_hf_scale": 0.66, "w3_scale": 1.17,
             "shapes": 4, "shape_seed": 0},
}
#: Upper limits of the integer settings (a typo such as grid_n = 5000 must not start hours of work).
_INT_LIMITS = {"grid_n": 200, "map_n": 60, "lb_n": 20, "pieces_n": 8, "refine_n": 8, "iterations": 50,
               "maxfev": 100_000, "steps": 10, "margin_n": 60, "shapes": 40}
#: Ranges of the shape screen of :func:`robust_tune` (``[tune] shapes``), each factor drawn log-uniformly: on W2
#: (the control-effort weight), on W1's high-frequency gain (the reciprocal of the peak |S| allowed) and on W3's
#: crossover.
SHAPE_RANGES = {"w2_scale": (0.03, 1.0), "w1_hf_scale": (0.6, 1.0), "w3_scale": (0.7, 1.5)}


@dataclass(frozen=True)
class RobustTuneConfig:
    """The ``[tune]`` table: the robust weight tuning (:func:`robust_tune`).

    Attributes
    ----------
    enabled : bool
        Run the tuning with the study (``hinf-lmi robust --tune`` runs it whatever this says).
    scale : (float, float)
        Range of the bandwidth scale ``s``: W1's crossover is ``s`` times the tuned one
        (:func:`weights.scale_bandwidth`).
    w3_fixed : bool
        Keep W3's crossover (the roll-off demanded of T) at the tuned one while W1's moves (default); False moves
        it with W1's.  The loop gain above the crossover is proportional to βe, which varies 10× over the default
        box, so the binding channel of one controller is W3·T at the stiff corners (measured: 2.13 of the 2.24
        grid worst of the worst-corner design at scale 0.5, near 300 rad/s); moving W3 with W1 keeps that ratio
        and γ_wc ≈ 1.22-1.25 at every scale tried (0.5, 1; W2 × 0.05 .. 0.2).
    steps : int
        Bisection steps in ``log s`` after the two ends (:func:`weights.bisect_bandwidth`).
    w2_scale : float
        Factor on the tuned W2 (the control-effort weight): the tuned W2 = 6.5e-7 exceeds the plant's DC gain
        4.7e-7 at Ctm = 1e-12, and ``|W2 K S(0)| ≈ W2 / |G(0)|`` then keeps γ > 1 at any bandwidth.
    w1_hf_scale, w3_scale : float
        Factors on W1's high-frequency gain (the reciprocal of the peak |S| allowed) and on W3's crossover.  The
        default shape (W2 × 0.06, W1's high-frequency gain × 0.66, W3's crossover × 1.17) is a rounded draw of a
        random screen of these three factors at bandwidth scales 0.3-0.5 on the default box: the one draw of six
        that met the whole spec; with W2 × 0.2 and the tuned W1 and W3 no bandwidth meets the step spec (the
        stiff, leaky corner settles in 1.61 s with the fastest prefilter that removes the overshoot).
    shapes : int
        Shapes screened before the bisection: the configured one (w2_scale, w1_hf_scale, w3_scale) and ``shapes``
        drawn (seed ``shape_seed``) from :data:`SHAPE_RANGES`, each evaluated at the geometric middle of ``scale``;
        the bisection then runs on the screened shape meeting the whole spec with the lowest certified γ_wc (the
        most headroom for bandwidth), else on the one meeting the robust spec and margins with the lowest γ_wc,
        else on the configured one.  0: no screen.
    shape_seed : int
        Seed of the screen.
    iterations, maxfev : int
        Robust synthesis of each candidate (:func:`hinf_lmi.robust.synthesize`).
    pieces_n : int
        Its certificates are piecewise on pieces_n × pieces_n sub-boxes (:func:`box_pieces`).
    margin_n : int
        GM and PM are required at every point of the margin_n × margin_n grid of the box.
    t_final : float
        Horizon [s] of the nonlinear steps at the four corners and the centre.
    gamma_max, gm_min_db, pm_min_deg : float
        Certified γ_wc, gain margin [dB] and phase margin [deg] limits.
    overshoot_max, sse_max : float
        Step overshoot and final error, as fractions of the step amplitude.
    settling_max : float
        2 % settling time limit [s] (``<= t_final``).
    prefilter : bool
        When a candidate meets the robust spec and the margins but not the step spec, search a reference prefilter
        ``F(s) = (a τ s + 1)/(τ s + 1)`` (two-degree-of-freedom tracking, :func:`prefilter_search`): it shapes the
        command only, so the certificate and the margins of the feedback loop are unchanged.
    prefilter_tau : (float, float)
        Range of its time constant τ [s].
    prefilter_leads : tuple of float
        Values of a tried, each in [0, 1) (0: the first-order lag ``1/(τ s + 1)``).
    """

    enabled: bool = False
    scale: tuple = (0.15, 1.0)
    w3_fixed: bool = True
    steps: int = 3
    w2_scale: float = 0.06
    iterations: int = 2
    maxfev: int = 1000
    pieces_n: int = 2
    margin_n: int = 15
    t_final: float = 2.0
    gamma_max: float = 1.0
    gm_min_db: float = 6.0
    pm_min_deg: float = 45.0
    overshoot_max: float = 0.05
    sse_max: float = 0.01
    settling_max: float = 1.5
    prefilter: bool = True
    prefilter_tau: tuple = (0.01, 2.0)
    prefilter_leads: tuple = (0.0, 0.25, 0.5)
    w1_hf_scale: float = 0.66
    w3_scale: float = 1.17
    shapes: int = 4
    shape_seed: int = 0


def _cfg_tune(v: dict[str, Any]) -> RobustTuneConfig:
    for key in ("enabled", "w3_fixed", "prefilter"):
        if not isinstance(v[f"tune.{key}"], bool):
            raise ConfigError(f"tune.{key} must be true or false, got {v[f'tune.{key}']!r}")
    scale = _cfg_range(v["tune.scale"], "tune.scale", positive=True)
    nums = {k: _cfg_number(v[f"tune.{k}"], f"tune.{k}") for k in ("w2_scale", "t_final", "gamma_max", "gm_min_db",
                                                                   "pm_min_deg", "overshoot_max", "sse_max",
                                                                   "settling_max", "w1_hf_scale", "w3_scale")}
    for k in ("w2_scale", "t_final", "gamma_max", "overshoot_max", "sse_max", "settling_max", "w1_hf_scale",
              "w3_scale"):
        if nums[k] <= 0:
            raise ConfigError(f"tune.{k} must be > 0, got {nums[k]:g}")
    if nums["settling_max"] > nums["t_final"]:
        raise ConfigError(f"tune.settling_max = {nums['settling_max']:g} s exceeds tune.t_final = "
                          f"{nums['t_final']:g} s: the steps could not show it; lengthen t_final")
    steps = v["tune.steps"]
    if isinstance(steps, bool) or not isinstance(steps, int) or not 0 <= steps <= _INT_LIMITS["steps"]:
        raise ConfigError(f"tune.steps must be an integer in [0, {_INT_LIMITS['steps']}], got {steps!r}")
    tau = _cfg_range(v["tune.prefilter_tau"], "tune.prefilter_tau", positive=True)
    leads = v["tune.prefilter_leads"]
    if not isinstance(leads, list) or not leads:
        raise ConfigError(f"tune.prefilter_leads must be a non-empty list of numbers in [0, 1), got {leads!r}")
    leads = tuple(_cfg_number(a, "tune.prefilter_leads") for a in leads)
    if not all(0.0 <= a < 1.0 for a in leads):
        raise ConfigError(f"tune.prefilter_leads must lie in [0, 1) (the prefilter's zero as a fraction of its time "
                          f"constant), got {list(leads)}")
    return RobustTuneConfig(enabled=v["tune.enabled"], scale=scale, w3_fixed=v["tune.w3_fixed"], steps=int(steps),
                            prefilter=v["tune.prefilter"], prefilter_tau=tau, prefilter_leads=leads,
                            **{k: _cfg_int(v[f"tune.{k}"], f"tune.{k}") for k in ("iterations", "maxfev", "pieces_n",
                                                                                    "margin_n")},
                            shapes=_cfg_count(v["tune.shapes"], "tune.shapes"),
                            shape_seed=_cfg_count(v["tune.shape_seed"], "tune.shape_seed", limit=2 ** 32 - 1),
                            **nums)


@dataclass(frozen=True)
class RobustBoxConfig:
    """A validated configuration of the study (build it with :func:`load_robust_config` or
    :func:`parse_robust_config`); the fields are the keys of ``experiments/configs/robust_box.toml``.

    ``weights`` holds the resolved ``(num, den)`` coefficients of W1, W2, W3 (None for an absent one);
    ``widened_ctm_max`` is 0 when the widened box is skipped.
    """

    beta_range: tuple = BULK_MODULUS_RANGE
    ctm_range: tuple = LEAKAGE_RANGE
    plant_base: str = "paper_calibrated"
    force: float = 0.0
    weights_name: str = "tuned"
    weights: tuple = ()
    grid_n: int = 50
    map_n: int = 15
    lb_n: int = 5
    pieces_n: int = 2
    refine_n: int = 4
    iterations: int = 2
    maxfev: int = 1500
    step_amplitude: float = 1000.0
    t_final: float = 1.0
    widened_ctm_max: float = 1e-11
    tune: RobustTuneConfig = RobustTuneConfig()
    source: str = field(default="", compare=False)

    def params(self) -> EHSSParams:
        """The base parameter set (βe and Ctm are replaced by the box values)."""
        return getattr(EHSSParams, self.plant_base)()

    def weight_tfs(self) -> dict[str, control.TransferFunction]:
        """``{"W1", "W2", "W3"}`` as transfer functions (absent weights left out)."""
        return {f"W{i + 1}": control.tf(list(w[0]), list(w[1])) for i, w in enumerate(self.weights)
                if w is not None}


def _cfg_number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{key} must be a finite number, got {value!r}")
    return float(value)


def _cfg_int(value: Any, key: str) -> int:
    hi = _INT_LIMITS[key.split(".")[-1]]
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= hi:
        raise ConfigError(f"{key} must be an integer in [1, {hi}], got {value!r}")
    return int(value)


def _cfg_count(value: Any, key: str, *, limit: int | None = None) -> int:
    """An integer in [0, limit] (limit: :data:`_INT_LIMITS` of the key)."""
    hi = _INT_LIMITS[key.split(".")[-1]] if limit is None else limit
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= hi:
        raise ConfigError(f"{key} must be an integer in [0, {hi}], got {value!r}")
    return int(value)


def _cfg_range(value: Any, key: str, *, positive: bool) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        what = "empty" if isinstance(value, list) and not value else repr(value)
        raise ConfigError(f"{key} must be a range [low, high] of two numbers, got {what}")
    lo, hi = (_cfg_number(v, f"{key}[{i}]") for i, v in enumerate(value))
    if lo > hi:
        raise ConfigError(f"{key} = [{lo:g}, {hi:g}] is inverted (an empty box): give [low, high] with low <= high")
    if (lo <= 0) if positive else (lo < 0):
        raise ConfigError(f"{key} starts at {lo:g}: it must be {'> 0' if positive else '>= 0'}")
    return lo, hi


def _cfg_weights(spec: Any) -> tuple[str, tuple]:
    if isinstance(spec, str):
        if spec not in WEIGHT_SETS:
            raise ConfigError(f"design.weights = {spec!r}; use one of {', '.join(WEIGHT_SETS)} or a table of W1/W2/W3")
        w = tuned_weights() if spec == "tuned" else paper_weights()
        coeffs = []
        for name in ("W1", "W2", "W3"):
            tf = control.tf(w[name]) if name in w else None
            coeffs.append(None if tf is None else (tuple(float(c) for c in np.atleast_1d(tf.num[0][0])),
                                                   tuple(float(c) for c in np.atleast_1d(tf.den[0][0]))))
        return spec, tuple(coeffs)
    if not isinstance(spec, dict):
        raise ConfigError(f"design.weights must be {' or '.join(map(repr, WEIGHT_SETS))} or a table, got {spec!r}")
    unknown = sorted(set(spec) - {"W1", "W2", "W3"})
    if unknown:
        raise ConfigError(f"design.weights: unknown key {unknown[0]!r}; allowed: W1, W2, W3")
    if "W1" not in spec:
        raise ConfigError("design.weights: W1 is required")
    coeffs = []
    for name in ("W1", "W2", "W3"):
        s = spec.get(name)
        where = f"design.weights.{name}"
        if s is None:
            coeffs.append(None)
            continue
        if isinstance(s, (int, float)) and not isinstance(s, bool):
            s = {"num": [s], "den": [1.0]}
        if not isinstance(s, dict) or set(s) != {"num", "den"}:
            raise ConfigError(f"{where} must be a number or a table {{num = [...], den = [...]}}")
        parts = []
        for part in ("num", "den"):
            v = s[part]
            if not isinstance(v, list) or not v:
                raise ConfigError(f"{where}.{part} must be a non-empty list of numbers")
            parts.append(tuple(_cfg_number(c, f"{where}.{part}[{i}]") for i, c in enumerate(v)))
        if parts[1][0] == 0:
            raise ConfigError(f"{where}.den: the leading coefficient is zero")
        coeffs.append(tuple(parts))
    return "table", tuple(coeffs)


def parse_robust_config(data: Any, source: str = "<dict>") -> RobustBoxConfig:
    """Validate the parsed TOML of the study and build a :class:`RobustBoxConfig`.

    Raises
    ------
    ConfigError
        Naming the key: an unknown section or key, a bad value, an empty or inverted box.

    Examples
    --------
    >>> cfg = parse_robust_config({"box": {"ctm": [1e-14, 1e-13]}, "grid": {"grid_n": 10}})
    >>> cfg.ctm_range, cfg.grid_n, cfg.beta_range
    ((1e-14, 1e-13), 10, (200000000.0, 2000000000.0))
    """
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: the configuration must be a table of sections")
    unknown = sorted(set(data) - set(CONFIG_DEFAULTS))
    if unknown:
        raise ConfigError(f"{source}: unknown section [{unknown[0]}]; allowed: {', '.join(CONFIG_DEFAULTS)}")
    v: dict[str, Any] = {}
    for sec, defaults in CONFIG_DEFAULTS.items():
        table = data.get(sec, {})
        if not isinstance(table, dict):
            raise ConfigError(f"{source}: [{sec}] must be a table")
        bad = sorted(set(table) - set(defaults))
        if bad:
            raise ConfigError(f"{source}: [{sec}] unknown key {bad[0]!r}; allowed: {', '.join(defaults)}")
        for key, default in defaults.items():
            v[f"{sec}.{key}"] = table.get(key, default)
    base = v["plant.base"]
    if base not in PLANT_BASES:
        raise ConfigError(f"plant.base must be one of {', '.join(PLANT_BASES)}, got {base!r}")
    wname, weights = _cfg_weights(v["design.weights"])
    amp = _cfg_number(v["simulation.step_amplitude"], "simulation.step_amplitude")
    if amp == 0:
        raise ConfigError("simulation.step_amplitude must be nonzero (N)")
    t_final = _cfg_number(v["simulation.t_final"], "simulation.t_final")
    if t_final <= 0:
        raise ConfigError(f"simulation.t_final must be > 0 (s), got {t_final:g}")
    ctm = _cfg_range(v["box.ctm"], "box.ctm", positive=False)
    wide = _cfg_number(v["widened.ctm_max"], "widened.ctm_max")
    if wide < 0 or (0 < wide <= ctm[1]):
        raise ConfigError(f"widened.ctm_max = {wide:g} must exceed box.ctm's upper end {ctm[1]:g} (or be 0: skip)")
    return RobustBoxConfig(
        beta_range=_cfg_range(v["box.beta_e"], "box.beta_e", positive=True), ctm_range=ctm, plant_base=base,
        force=_cfg_number(v["plant.force"], "plant.force"), weights_name=wname, weights=weights,
        **{k.split(".")[1]: _cfg_int(v[k], k) for k in ("grid.grid_n", "grid.map_n", "grid.lb_n",
                                                         "certificate.pieces_n", "certificate.refine_n",
                                                         "synthesis.iterations", "synthesis.maxfev")},
        step_amplitude=amp, t_final=t_final, widened_ctm_max=wide, tune=_cfg_tune(v), source=source)


def load_robust_config(path: str | os.PathLike) -> RobustBoxConfig:
    """Read and validate the study's TOML file (see ``experiments/configs/robust_box.toml``).

    Raises
    ------
    ConfigError
        The file cannot be read, is not TOML, or has an unknown key or a bad value (named).
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read the robust-study configuration {path}: {exc.strerror or exc}") from None
    try:
        data = tomllib.loads(raw.decode())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    return parse_robust_config(data, source=str(path))


def _box(beta_range: Any, ctm_range: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    try:
        b0, b1 = (float(x) for x in beta_range)
        c0, c1 = (float(x) for x in ctm_range)
    except (TypeError, ValueError):
        raise InputError(f"beta_range and ctm_range must be pairs of numbers, got {beta_range!r}, {ctm_range!r}") \
            from None
    box_vertices([b0, c0], [b1, c1])  # raises on an inverted or non-finite box
    if b0 <= 0:
        raise InputError(f"beta_range starts at {b0!r} Pa; the bulk modulus must be > 0")
    if c0 < 0:
        raise InputError(f"ctm_range starts at {c0!r}; the leakage must be >= 0")
    return (b0, b1), (c0, c1)


def _augw(G: control.StateSpace, W1: control.StateSpace, W2: control.StateSpace | None,
          W3: control.StateSpace | None) -> control.StateSpace:
    """Mixed-sensitivity generalized plant of a SISO G, inputs [r; u], outputs [z1; z2; z3; e], states [G, W1, W2,
    W3] (the ``augw`` convention of :func:`hinf_lmi.generalized_plant`, without re-realising G)."""
    blocks = [G, W1] + [W for W in (W2, W3) if W is not None]
    n = [b.nstates for b in blocks]
    off = np.concatenate([[0], np.cumsum(n)])
    N = int(off[-1])
    Ag, Bg, Cg, Dg = (np.asarray(M, dtype=float) for M in (G.A, G.B, G.C, G.D))
    Bg, Cg, Dg = Bg.reshape(-1, 1), Cg.reshape(1, -1), Dg.reshape(1, 1)
    nz = 1 + (W2 is not None) + (W3 is not None)
    A = np.zeros((N, N))
    B = np.zeros((N, 2))
    C = np.zeros((nz + 1, N))
    D = np.zeros((nz + 1, 2))
    g = slice(off[0], off[1])
    A[g, g] = Ag
    B[g, 1:] = Bg
    C[nz, g] = -Cg
    D[nz, 0] = 1.0
    D[nz, 1:] = -Dg

    def mats(W):
        return [np.asarray(M, dtype=float).reshape(s) for M, s in
                ((W.A, (W.nstates, W.nstates)), (W.B, (W.nstates, 1)), (W.C, (1, W.nstates)), (W.D, (1, 1)))]

    A1, B1, C1, D1 = mats(W1)
    s1 = slice(off[1], off[2])
    A[s1, s1] = A1
    A[s1, g] = -B1 @ Cg
    B[s1, 0:1] = B1
    B[s1, 1:] = -B1 @ Dg
    C[0, s1] = C1
    C[0:1, g] = -D1 @ Cg
    D[0, 0] = D1.item()
    D[0:1, 1:] = -D1 @ Dg
    row, k = 1, 2
    if W2 is not None:
        A2, B2, C2, D2 = mats(W2)
        s2 = slice(off[k], off[k + 1])
        A[s2, s2] = A2
        B[s2, 1:] = B2
        C[row, s2] = C2
        D[row, 1:] = D2
        row, k = row + 1, k + 1
    if W3 is not None:
        A3, B3, C3, D3 = mats(W3)
        s3 = slice(off[k], off[k + 1])
        A[s3, s3] = A3
        A[s3, g] = B3 @ Cg
        B[s3, 1:] = B3 @ Dg
        C[row, s3] = C3
        C[row:row + 1, g] = D3 @ Cg
        D[row:row + 1, 1:] = D3 @ Dg
    return control.ss(A, B, C, D)


@dataclass(frozen=True)
class EHSSFamily:
    """The EHSS mixed-sensitivity generalized plant over a (βe, Ctm) box, as an affine family in θ = (βe, βe·Ctm).

    Attributes
    ----------
    family : hinf_lmi.robust.AffinePlantFamily
        Vertices: the images of the box corners (βe_min, Ctm_min), (βe_min, Ctm_max), (βe_max, Ctm_min),
        (βe_max, Ctm_max).
    nmeas, ncon : int
        1 and 1.
    params : EHSSParams
        The base parameters (βe and Ctm replaced by the box values).
    force : float
        Operating-point force [N].
    beta_range, ctm_range : tuple of float
        The box.
    weights : dict
        W1, W2, W3 (transfer functions).
    state_scale : numpy.ndarray
        The fixed diagonal scaling of the plant states (x_scaled = x / state_scale).
    """

    family: AffinePlantFamily
    nmeas: int
    ncon: int
    params: EHSSParams
    force: float
    beta_range: tuple
    ctm_range: tuple
    weights: dict
    state_scale: np.ndarray
    _wss: tuple = field(repr=False, default=())

    def __post_init__(self) -> None:
        if self.family is None:   # the prototype ehss_family builds before fitting
            return
        (b0, b1), (c0, c1) = self.beta_range, self.ctm_range
        expected = box_vertices([b0, c0], [b1, c1]).shape[0]
        fam = self.family
        if not isinstance(fam, AffinePlantFamily) or fam.nparams != 2 or fam.vertices.shape[0] != expected:
            got = (f"{fam.vertices.shape[0]} vertices for {fam.nparams} parameters"
                   if isinstance(fam, AffinePlantFamily) else type(fam).__name__)
            raise InputError(f"the EHSS family has {got}; the box βe {list(self.beta_range)} × Ctm "
                             f"{list(self.ctm_range)} needs {expected} vertices in θ = (βe, βe·Ctm): build it with "
                             "ehss_family")

    def plant(self, beta_e: float, ctm: float) -> control.StateSpace:
        """The EHSS linearization at (βe, Ctm) in the family's scaled state coordinates (from linearize)."""
        p = dataclasses.replace(self.params, beta_e=float(beta_e), Ctm=float(ctm))
        G = linearize(p, *operating_point(p, self.force))
        sc = self.state_scale
        return control.ss(np.asarray(G.A) / sc[:, None] * sc[None, :], np.asarray(G.B) / sc[:, None],
                          np.asarray(G.C) * sc[None, :], G.D)

    def generalized(self, beta_e: float, ctm: float) -> control.StateSpace:
        """The generalized plant at (βe, Ctm) assembled from :meth:`plant` (not from the affine model)."""
        return _augw(self.plant(beta_e, ctm), *self._wss)

    @staticmethod
    def theta(beta_e: Any, ctm: Any) -> np.ndarray:
        """θ = (βe, βe·Ctm) (broadcasts; last axis holds the two coordinates)."""
        b = np.asarray(beta_e, dtype=float)
        return np.stack([b, b * np.asarray(ctm, dtype=float)], axis=-1)


def ehss_family(beta_range: Any = BULK_MODULUS_RANGE, ctm_range: Any = LEAKAGE_RANGE, *,
                params: EHSSParams | None = None, weights: dict | None = None, force: float = 0.0) -> EHSSFamily:
    """Build the affine family of the EHSS generalized plant over the (βe, Ctm) box.

    Parameters
    ----------
    beta_range, ctm_range : pair of float
        The box; default :data:`BULK_MODULUS_RANGE`, :data:`LEAKAGE_RANGE`.
    params : EHSSParams, optional
        Base parameters (default :meth:`EHSSParams.paper_calibrated`, rigid load).  A mass load gives the 4-state
        physical model.
    weights : dict, optional
        ``{"W1", "W2", "W3"}`` (default :func:`experiments.models.paper.tuned_weights`).
    force : float
        Operating-point force [N] (default 0, the paper's linearization point).

    Returns
    -------
    EHSSFamily

    Raises
    ------
    InputError
        Inverted/empty or nonphysical box; :meth:`AffinePlantFamily.fit` raises if the generalized plant turned out
        not to be affine in θ.
    """
    (b0, b1), (c0, c1) = _box(beta_range, ctm_range)
    p = EHSSParams.paper_calibrated() if params is None else params
    if not isinstance(p, EHSSParams):
        raise InputError(f"params must be an EHSSParams, got {type(p).__name__}")
    w = tuned_weights() if weights is None else dict(weights)
    missing = {"W1"} - set(w)
    if missing:
        raise InputError("weights must contain W1 (and optionally W2, W3)")
    bc, cc = math.sqrt(b0 * b1), math.sqrt(max(c0, 1e-300) * c1) if c0 > 0 else 0.5 * (c0 + c1)
    pc = dataclasses.replace(p, beta_e=bc, Ctm=cc)
    Gc = linearize(pc, *operating_point(pc, force))
    n = Gc.nstates
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = np.abs(np.asarray(Gc.A))
    M[:n, n] = np.abs(np.asarray(Gc.B)).sum(axis=1)
    M[n, :n] = np.abs(np.asarray(Gc.C)).sum(axis=0)
    _, (sc, _) = scipy.linalg.matrix_balance(M, permute=False, separate=True)
    sc = sc[:n] / sc[n]   # powers of two: balances A against B and C with unit input/output scale
    gp = hinf_lmi.generalized_plant(Gc, w["W1"], w.get("W2"), w.get("W3"))
    wss = (gp.W1, gp.W2, gp.W3)
    proto = EHSSFamily(family=None, nmeas=1, ncon=1, params=p, force=float(force), beta_range=(b0, b1),  # type: ignore
                       ctm_range=(c0, c1), weights=w, state_scale=sc, _wss=wss)

    def plant_of(theta: np.ndarray) -> control.StateSpace:
        return proto.generalized(theta[0], theta[1] / theta[0])

    corners = [(b0, c0), (b0, c1), (b1, c0), (b1, c1)]
    verts = np.unique(np.array([EHSSFamily.theta(b, c) for b, c in corners]), axis=0)
    fam = AffinePlantFamily.fit(plant_of, verts, names=("beta_e", "beta_e*Ctm"),
                                check_points=EHSSFamily.theta(math.sqrt(b0 * b1), 0.5 * (c0 + c1))[None, :])
    return dataclasses.replace(proto, family=fam)


def box_grid(ef: EHSSFamily, n: int = 50) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(beta_values, ctm_values, theta_points)``: an n×n log-spaced grid of the box (corners included) and its θ
    points in row-major order (βe index first)."""
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InputError(f"the grid size must be a positive integer, got {n!r}")
    n = int(n)
    (b0, b1), (c0, c1) = ef.beta_range, ef.ctm_range
    bv = np.geomspace(b0, b1, n) if b1 > b0 else np.array([b0])
    cv = (np.geomspace(c0, c1, n) if c0 > 0 else np.linspace(c0, c1, n)) if c1 > c0 else np.array([c0])
    B, C = np.meshgrid(bv, cv, indexing="ij")
    return bv, cv, EHSSFamily.theta(B.ravel(), C.ravel())


def box_pieces(ef: EHSSFamily, n: int = 2) -> list[AffinePlantFamily]:
    """Families of the n×n log-spaced sub-boxes of the (βe, Ctm) box.

    Their θ-images are the convex quadrilaterals with the sub-box corner images as vertices (the argument of the
    module docstring applies to each sub-box), and they cover the image of the box because the map
    (βe, Ctm) → (βe, βe·Ctm) is onto: a valid partition for :func:`hinf_lmi.robust.certify_union`.
    """
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InputError(f"the number of pieces per axis must be a positive integer, got {n!r}")
    (b0, b1), (c0, c1) = ef.beta_range, ef.ctm_range
    bs = np.geomspace(b0, b1, int(n) + 1) if b1 > b0 else np.array([b0, b0])
    cs = (np.geomspace(c0, c1, int(n) + 1) if c0 > 0 else np.linspace(c0, c1, int(n) + 1)) if c1 > c0 \
        else np.array([c0, c0])
    out = []
    for i in range(len(bs) - 1):
        for j in range(len(cs) - 1):
            corners = [(bs[i], cs[j]), (bs[i], cs[j + 1]), (bs[i + 1], cs[j]), (bs[i + 1], cs[j + 1])]
            v = np.unique(np.array([EHSSFamily.theta(b, c) for b, c in corners]), axis=0)
            out.append(AffinePlantFamily(ef.family.nominal, ef.family.coefficients, v, names=ef.family.names))
    return out


# ======================================================================================================================
# the study
# ======================================================================================================================
@dataclass(frozen=True)
class RobustStudy:
    """Result of :func:`run_robust_study` (computation only; :func:`write_robust_report` writes it).

    Attributes
    ----------
    ehss : EHSSFamily
    nominal : hinf_lmi.HinfDesign
        ``mixsyn(G0, W1, W2, W3)`` at the base parameters.
    nominal_certificates : dict
        The nominal controller's certificates over the box: ``quadratic``, ``pdlf``, ``polytopic`` (grid_n × grid_n
        grid worst included) and ``polytopic_union`` (pieces).
    corner_gamma_opt : dict
        Riccati optimal γ at each corner ``(βe, Ctm)``.
    worst_corner : tuple
        The corner with the largest optimal γ.
    worst_corner_design : hinf_lmi.HinfDesign
    worst_corner_grid_worst : float
        Grid worst case of the worst-corner design over the box.
    robust : hinf_lmi.robust.RobustDesign
        The robust synthesis result (``robust.lower_bound`` is LB, ``robust.ratio`` is γ_wc / LB).
    robust_grid_worst : float
        The robust controller's worst case over the grid_n × grid_n grid.
    robust_refined : hinf_lmi.robust.RobustCertificate
        Its piecewise certificate on refine_n × refine_n sub-boxes (finer than the synthesis used).
    grid : dict
        ``beta``, ``ctm`` axes and per-controller maps ``gamma``, ``pm_deg``, ``S0`` (arrays of shape (nβ, nC)).
    steps : dict
        ``{(controller, (βe, Ctm)): SimulationResult or error string}``: nonlinear step responses at the corners.
    widened : dict
        The widened box (Ctm up to ``widened_ctm_max``): ``ctm_range``, ``lower_bound`` (max of the per-point
        optimum over lb_n × lb_n), ``nominal_grid_worst``, ``robust_grid_worst`` (map_n × map_n); empty if skipped.
    settings : dict
        The study's settings (grid sizes, pieces, synthesis options, step).
    timings : dict
        Seconds per stage.
    tuning : RobustTuneResult or None
        The robust weight tuning (:func:`robust_tune`), None when it was not run.
    """

    ehss: EHSSFamily
    nominal: Any
    nominal_certificates: dict
    corner_gamma_opt: dict
    worst_corner: tuple
    worst_corner_design: Any
    worst_corner_grid_worst: float
    robust: Any
    robust_grid_worst: float
    robust_refined: Any
    grid: dict
    steps: dict = field(default_factory=dict)
    widened: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    tuning: Any = None

    @property
    def gamma_wc(self) -> float:
        """The robust controller's best certified γ_wc (synthesis certificates and the refined piecewise one)."""
        return float(min(self.robust.gamma_wc, self.robust_refined.gamma_wc))


def _loop_maps(ef: EHSSFamily, K: control.StateSpace, bv: np.ndarray, cv: np.ndarray) -> dict[str, np.ndarray]:
    gam = np.empty((bv.size, cv.size))
    pm = np.empty_like(gam)
    s0 = np.empty_like(gam)
    for i, b in enumerate(bv):
        for j, c in enumerate(cv):
            G = ef.plant(b, c)
            gam[i, j] = hinf_lmi.hinf_norm(hinf_lmi.closed_loop(ef.generalized(b, c), K, 1, 1))[0]
            m = hinf_lmi.margins(G, K, disk=False)
            pm[i, j] = m.pm_deg
            S = hinf_lmi.loop_functions(G, K).S
            s0[i, j] = abs(complex(np.squeeze(S(0.0)))) if m.stable else math.inf
    return {"gamma": gam, "pm_deg": pm, "S0": s0}


def _corner_steps(ef: EHSSFamily, controllers: dict, amplitude: float, t_final: float) -> dict:
    """Nonlinear step responses (paper-calibrated Eq. 6 model with βe, Ctm of each corner) of each controller."""
    (b0, b1), (c0, c1) = ef.beta_range, ef.ctm_range
    out: dict = {}
    for name, K in controllers.items():
        for bc in sorted({(b0, c0), (b0, c1), (b1, c0), (b1, c1)}):
            p = dataclasses.replace(ef.params, beta_e=float(bc[0]), Ctm=float(bc[1]))
            try:
                out[(name, bc)] = simulate(p, K, Reference("step", float(amplitude), 1.0), float(t_final))
            except HinfLmiError as exc:
                out[(name, bc)] = f"{type(exc).__name__}: {exc}"
    return out


def run_robust_study(beta_range: Any = BULK_MODULUS_RANGE, ctm_range: Any = LEAKAGE_RANGE, *, grid_n: int = 50,
                     map_n: int = 15, lb_n: int = 5, pieces_n: int = 2, refine_n: int = 4, iterations: int = 2,
                     maxfev: int = 1500, params: EHSSParams | None = None, weights: dict | None = None,
                     force: float = 0.0, step_amplitude: float | None = 1000.0, t_final: float = 1.0,
                     widened_ctm_max: float = 0.0, tune: RobustTuneConfig | None = None,
                     progress: Any = None) -> RobustStudy:
    """Certify the nominal tuned design over the box, compare with per-corner designs, synthesise a robust one.

    Parameters
    ----------
    beta_range, ctm_range : pair of float
        The box (default βe ∈ [0.2, 2] GPa, Ctm ∈ [1e-14, 1e-12] m³/(s·Pa)).
    grid_n : int
        The lower-bound grid of the certificates of the nominal and robust controllers is grid_n × grid_n
        (log-spaced, corners included).
    map_n : int
        Resolution of the γ / PM / |S(0)| maps (map_n × map_n).
    lb_n : int
        LB = max of the per-point Riccati optimum over an lb_n × lb_n grid (corners included).
    pieces_n : int
        The robust synthesis certifies on pieces_n × pieces_n sub-boxes (:func:`box_pieces`).
    refine_n : int
        The final robust controller is also certified on refine_n × refine_n sub-boxes (tighter, slower).
    iterations, maxfev : int
        Robust-synthesis rounds and evaluations per round (:func:`hinf_lmi.robust.synthesize`).
    params : EHSSParams, optional
        Base parameters (default paper-calibrated).
    weights : dict, optional
        W1, W2, W3 (default :func:`experiments.models.paper.tuned_weights`).
    force : float
        Operating-point force [N].
    step_amplitude, t_final : float
        Nonlinear step responses at the corners (amplitude in N, horizon in s); ``step_amplitude=None`` skips them.
    widened_ctm_max : float
        If > 0, also evaluate the box with Ctm up to this value: LB and both controllers' grid worst.
    tune : RobustTuneConfig, optional
        If given, also run the robust weight tuning (:func:`robust_tune`) on the box (its ``enabled`` is ignored).
    progress : callable, optional
        Receives one line per stage.

    Returns
    -------
    RobustStudy

    Raises
    ------
    InputError
        An empty, inverted or nonphysical box (one line naming the bound), bad grid sizes.
    """
    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    ef = ehss_family(beta_range, ctm_range, params=params, weights=weights, force=force)
    if widened_ctm_max and widened_ctm_max <= ef.ctm_range[1]:
        raise InputError(f"widened_ctm_max = {widened_ctm_max:g} must exceed the box's Ctm upper end "
                         f"{ef.ctm_range[1]:g} (or be 0 to skip the widened box)")
    fam = ef.family
    w = ef.weights
    base = ef.params
    G0 = linearize(base, *operating_point(base, ef.force))
    nominal = hinf_lmi.mixsyn(G0, w["W1"], w.get("W2"), w.get("W3"))
    timings["setup"] = time.perf_counter() - t0
    _, _, gpts = box_grid(ef, grid_n)
    pcs = box_pieces(ef, pieces_n)
    certs = {}
    for m in ("quadratic", "pdlf", "polytopic"):
        t = time.perf_counter()
        certs[m] = certify(nominal.K, fam, 1, 1, method=m, grid=gpts)
        timings[f"nominal_{m}"] = time.perf_counter() - t
    t = time.perf_counter()
    certs["polytopic_union"] = certify_union(nominal.K, pcs, 1, 1, method="polytopic", grid=3)
    timings["nominal_polytopic_union"] = time.perf_counter() - t
    say(f"nominal controller certified over the box ({sum(v for k, v in timings.items() if k != 'setup'):.1f} s)")
    # per-corner Riccati designs
    t = time.perf_counter()
    (b0, b1), (c0, c1) = ef.beta_range, ef.ctm_range
    corners = sorted({(b0, c0), (b0, c1), (b1, c0), (b1, c1)})
    designs = {bc: hinf_lmi.hinfsyn(ef.generalized(*bc), 1, 1, method="riccati") for bc in corners}
    copt = {bc: float(d.gamma_opt) for bc, d in designs.items()}
    worst = max(copt, key=copt.get)
    wd = designs[worst]
    wgrid = grid_worst_case(wd.K, fam, 1, 1, gpts)
    timings["corner_designs"] = time.perf_counter() - t
    # robust synthesis from the worst-corner design
    t = time.perf_counter()
    _, _, lbpts = box_grid(ef, lb_n)
    rd = synthesize(fam, 1, 1, K0=wd.K, iterations=iterations, pieces=pcs, maxfev=maxfev, grid=3,
                    lb_grid=lbpts, final_methods=("quadratic", "pdlf", "polytopic"))
    timings["robust_synthesis"] = time.perf_counter() - t
    say(f"robust synthesis: certified γ_wc = {rd.gamma_wc:.4g} ({timings['robust_synthesis']:.1f} s)")
    t = time.perf_counter()
    rgrid = grid_worst_case(rd.K, fam, 1, 1, gpts)
    timings["robust_grid"] = time.perf_counter() - t
    t = time.perf_counter()
    refined = certify_union(rd.K, box_pieces(ef, refine_n), 1, 1, method="polytopic", grid=3)
    timings["robust_refined_certificate"] = time.perf_counter() - t
    t = time.perf_counter()
    bv, cv, _ = box_grid(ef, map_n)
    maps = {"beta": bv, "ctm": cv, "nominal": _loop_maps(ef, nominal.K, bv, cv),
            "robust": _loop_maps(ef, rd.K, bv, cv)}
    timings["maps"] = time.perf_counter() - t
    steps: dict = {}
    if step_amplitude is not None:
        t = time.perf_counter()
        steps = _corner_steps(ef, {"nominal": nominal.K, "robust": rd.K}, step_amplitude, t_final)
        timings["steps"] = time.perf_counter() - t
        say(f"nonlinear step responses at the corners ({timings['steps']:.1f} s)")
    widened: dict = {}
    if widened_ctm_max:
        t = time.perf_counter()
        wf = ehss_family(ef.beta_range, (ef.ctm_range[0], float(widened_ctm_max)), params=params, weights=weights,
                         force=force)
        _, _, wl = box_grid(wf, lb_n)
        wlbs = [hinf_lmi.hinfsyn(wf.family.at(th), 1, 1, method="riccati").gamma_opt for th in wl]
        j = int(np.argmax(wlbs))
        _, _, wg = box_grid(wf, map_n)
        widened = {"ctm_range": wf.ctm_range, "lower_bound": float(wlbs[j]),
                   "lower_bound_at": (float(wl[j][0]), float(wl[j][1] / wl[j][0])),
                   "nominal_grid_worst": float(grid_worst_case(nominal.K, wf.family, 1, 1, wg).worst),
                   "robust_grid_worst": float(grid_worst_case(rd.K, wf.family, 1, 1, wg).worst),
                   "lb_n": int(lb_n), "grid_n": int(map_n)}
        timings["widened"] = time.perf_counter() - t
        say(f"widened box Ctm ≤ {widened_ctm_max:g}: LB = {widened['lower_bound']:.4g} ({timings['widened']:.1f} s)")
    tuning = None
    if tune is not None:
        t = time.perf_counter()
        tuning = robust_tune(ef.beta_range, ef.ctm_range, config=tune, params=params, force=force, lb_n=lb_n,
                             refine_n=refine_n,
                             step_amplitude=1000.0 if step_amplitude is None else step_amplitude, progress=say)
        timings["tuning"] = time.perf_counter() - t
        say(f"robust weight tuning: {tuning.message} ({timings['tuning']:.1f} s)")
    timings["total"] = time.perf_counter() - t0
    settings = {"grid_n": int(grid_n), "map_n": int(map_n), "lb_n": int(lb_n), "pieces_n": int(pieces_n),
                "refine_n": int(refine_n), "iterations": int(iterations), "maxfev": int(maxfev),
                "step_amplitude": step_amplitude, "t_final": float(t_final),
                "widened_ctm_max": float(widened_ctm_max or 0.0)}
    return RobustStudy(ehss=ef, nominal=nominal, nominal_certificates=certs, corner_gamma_opt=copt,
                       worst_corner=worst, worst_corner_design=wd, worst_corner_grid_worst=float(wgrid.worst),
                       robust=rd, robust_grid_worst=float(rgrid.worst), robust_refined=refined, grid=maps,
                       steps=steps, widened=widened, settings=settings, timings=timings, tuning=tuning)


def study_from_config(config: RobustBoxConfig, progress: Any = None, *, tune: bool | None = None) -> RobustStudy:
    """Run :func:`run_robust_study` with the settings of a :class:`RobustBoxConfig`; the robust weight tuning runs
    when ``tune`` is True, or when it is None and ``[tune] enabled = true``."""
    if not isinstance(config, RobustBoxConfig):
        raise InputError(f"config must be a RobustBoxConfig (load_robust_config), got {type(config).__name__}")
    return run_robust_study(config.beta_range, config.ctm_range, grid_n=config.grid_n, map_n=config.map_n,
                            lb_n=config.lb_n, pieces_n=config.pieces_n, refine_n=config.refine_n,
                            iterations=config.iterations, maxfev=config.maxfev, params=config.params(),
                            weights=config.weight_tfs(), force=config.force, step_amplitude=config.step_amplitude,
                            t_final=config.t_final, widened_ctm_max=config.widened_ctm_max,
                            tune=config.tune if (config.tune.enabled if tune is None else tune) else None,
                            progress=progress)


# ======================================================================================================================
# robust weight tuning
# ======================================================================================================================
@dataclass(frozen=True)
class RobustTuneResult:
    """Result of :func:`robust_tune`: the weights of highest bandwidth for which one controller meets the robust spec.

    Attributes
    ----------
    feasible : bool
        True iff the chosen candidate meets every requirement: certified γ_wc ≤ gamma_max over the box, GM and PM at
        every margin-grid point, the nonlinear step spec at the four corners and the centre.  When False the
        fields describe the **best achieved** candidate (lowest certified γ_wc among those synthesised), not a
        feasible one.
    scale : float
        Its bandwidth scale (W1's and W3's crossovers are ``scale`` times the tuned ones).
    params : dict
        Its makeweight arguments (:func:`weights.tune.build_weights` reproduces the weights).
    weights : dict
        ``{"W1", "W2", "W3"}`` transfer functions.
    K : control.StateSpace
        Its robust controller (u = K e).
    gamma_wc : float
        Its certified worst-case γ over the box (``inf`` if no certificate).
    certificate_status : str
        Status of that certificate.
    lower_bound : float
        Max over the lb_n × lb_n grid of the per-point optimal γ with these weights.
    w1_crossover : float
        W1's crossover [rad/s] (the requested bandwidth).
    bandwidth_min : float
        Smallest closed-loop bandwidth (|T| 3 dB below |T(0)|) over the margin grid [rad/s].
    gm_min_db, pm_min_deg : float
        Smallest gain and phase margins over the margin grid.
    steps : tuple of dict
        The nonlinear steps at the corners and the centre: ``beta_e, Ctm`` and metrics (or ``error``), through the
        prefilter when there is one.
    prefilter : dict or None
        The reference prefilter ``F(s) = (lead·tau·s + 1)/(tau·s + 1)`` of the chosen candidate: ``tau`` [s],
        ``lead``, and ``steps_unfiltered`` (the plain steps, which missed the step spec); None when the plain
        steps meet it or no prefilter does.
    shape : dict
        The weight shape of the bisection: ``w2_scale``, ``w1_hf_scale``, ``w3_scale`` (see
        :class:`RobustTuneConfig`).
    screen : tuple of dict
        The shapes screened (``config.shapes``), each with its evaluation at the middle scale; empty without a
        screen.
    candidates : tuple of dict
        Every candidate of the bisection, in order: scale, crossover, LB, certified γ_wc, margins, step summary,
        ``feasible`` and ``reasons`` (each requirement missed, empty when feasible).
    bracket : tuple of float
        ``(largest feasible scale, smallest infeasible one above it)`` (:class:`weights.BandwidthSearch`).
    config : RobustTuneConfig
    message : str
    timings : dict
        Seconds: ``total``.
    """

    feasible: bool
    scale: float
    params: dict
    weights: dict
    K: control.StateSpace
    gamma_wc: float
    certificate_status: str
    lower_bound: float
    w1_crossover: float
    bandwidth_min: float
    gm_min_db: float
    pm_min_deg: float
    steps: tuple
    prefilter: dict | None
    shape: dict
    screen: tuple
    candidates: tuple
    bracket: tuple
    config: RobustTuneConfig
    message: str
    timings: dict = field(default_factory=dict)


def _tune_margins(ef: EHSSFamily, K: control.StateSpace, n: int) -> dict[str, float]:
    """Smallest GM, PM and closed-loop bandwidth of the loop over the n×n grid of the box (and if all are stable)."""
    bv, cv, _ = box_grid(ef, n)
    gm, pm, bw, stable = math.inf, math.inf, math.inf, True
    for b in bv:
        for c in cv:
            m = hinf_lmi.margins(ef.plant(b, c), K, disk=False)
            stable = stable and bool(m.stable)
            gm, pm = min(gm, float(m.gm_db)), min(pm, float(m.pm_deg))
            bw = min(bw, float(m.bandwidth)) if np.isfinite(m.bandwidth) else bw
    return {"gm_min_db": gm, "pm_min_deg": pm, "bandwidth_min": bw, "stable": stable, "points": int(bv.size * cv.size)}


def _tune_steps(ef: EHSSFamily, K: control.StateSpace, amplitude: float, t_final: float,
                prefilter: tuple[float, float] | None = None) -> tuple:
    """Nonlinear steps at the four corners and the geometric centre of the box (through the prefilter
    ``(tau, lead)`` when given)."""
    ref = (Reference("step", float(amplitude), 1.0) if prefilter is None
           else Reference("filtered_step", float(amplitude), period=float(prefilter[0]), lead=float(prefilter[1])))
    (b0, b1), (c0, c1) = ef.beta_range, ef.ctm_range
    cc = math.sqrt(c0 * c1) if c0 > 0 else 0.5 * (c0 + c1)
    pts = sorted({(b0, c0), (b0, c1), (b1, c0), (b1, c1)}) + [(math.sqrt(b0 * b1), cc)]
    out = []
    for b, c in pts:
        p = dataclasses.replace(ef.params, beta_e=float(b), Ctm=float(c))
        try:
            res = simulate(p, K, ref, float(t_final))
        except HinfLmiError as exc:
            out.append({"beta_e": float(b), "Ctm": float(c), "error": f"{type(exc).__name__}: {exc}"})
            continue
        m = res.metrics
        out.append({"beta_e": float(b), "Ctm": float(c), "overshoot": float(m.overshoot),
                    "settling_time": float(m.settling_time), "steady_state_error": float(m.steady_state_error),
                    "peak_u": float(m.peak_u), "iae": float(m.iae), "flow_saturated": bool(res.any_flow_saturation)})
    return tuple(out)


def _step_reasons(steps: tuple, cfg: RobustTuneConfig, amplitude: float) -> list[str]:
    bad = []
    for s in steps:
        where = f"βe = {s['beta_e'] / 1e9:.3g} GPa, Ctm = {s['Ctm']:.3g}"
        if "error" in s:
            bad.append(f"step at {where}: {s['error']}")
            continue
        ov, sse, st = s["overshoot"], s["steady_state_error"], s["settling_time"]
        if not ov <= 100.0 * cfg.overshoot_max:
            bad.append(f"overshoot {ov:.3g} % > {100 * cfg.overshoot_max:g} % at {where}")
        if not abs(sse) <= cfg.sse_max * abs(amplitude):
            bad.append(f"final error {abs(sse):.3g} N > {cfg.sse_max * abs(amplitude):g} N at {where}")
        if not st <= cfg.settling_max:
            bad.append(f"2 % settling {st:.3g} s > {cfg.settling_max:g} s at {where}")
    return bad


#: Bisection steps in log τ of :func:`prefilter_search` (a relative resolution of τ_max/τ_min to the 2^-steps).
PREFILTER_STEPS = 12


def prefilter_search(ef: EHSSFamily, K: control.StateSpace, cfg: RobustTuneConfig, amplitude: float
                     ) -> tuple[dict | None, tuple]:
    """The reference prefilter ``F(s) = (a τ s + 1)/(τ s + 1)`` with which the nonlinear steps at the corners and
    the centre meet the step spec of ``cfg``, or None.

    The overshoot of a step through F falls as τ grows and its settling time grows with τ, so for each a of
    ``cfg.prefilter_leads`` the smallest τ in ``cfg.prefilter_tau`` with every overshoot ≤ ``overshoot_max`` is
    found by bisection in log τ (:data:`PREFILTER_STEPS`), and the steps there are checked against the whole spec.
    Of the prefilters meeting it, the one of smallest worst settling time is returned.  The prefilter acts on the
    command only (u = K (F r − y)): the feedback loop, its certificate and its margins are those of K.

    Returns
    -------
    (dict or None, tuple)
        ``{"tau", "lead", "steps"}`` of the chosen prefilter (None if none meets the spec), and every prefilter
        tried as ``(tau, lead, worst overshoot %, worst settling s, meets)``.
    """
    lo_t, hi_t = (float(x) for x in cfg.prefilter_tau)
    tried = []
    best = None

    def run(tau: float, a: float) -> tuple[tuple, list[str], float, float]:
        steps = _tune_steps(ef, K, amplitude, cfg.t_final, (tau, a))
        ok = [s_ for s_ in steps if "error" not in s_]
        ov = max((s_["overshoot"] for s_ in ok), default=math.inf) if len(ok) == len(steps) else math.inf
        st = max((s_["settling_time"] for s_ in ok), default=math.inf) if len(ok) == len(steps) else math.inf
        bad = _step_reasons(steps, cfg, amplitude)
        tried.append((tau, a, ov, st, not bad))
        return steps, bad, ov, st

    for a in cfg.prefilter_leads:
        steps, bad, ov, st = run(hi_t, a)
        if not ov <= 100.0 * cfg.overshoot_max:
            continue
        lo, hi, found = math.log(lo_t), math.log(hi_t), (hi_t, steps, bad, st)
        for _ in range(PREFILTER_STEPS):
            mid = 0.5 * (lo + hi)
            steps, bad, ov, st = run(math.exp(mid), a)
            if ov <= 100.0 * cfg.overshoot_max:
                hi, found = mid, (math.exp(mid), steps, bad, st)
            else:
                lo = mid
        tau, steps, bad, st = found
        if not bad and (best is None or st < best[3]):
            best = (tau, a, steps, st)
    if best is None:
        return None, tuple(tried)
    return {"tau": float(best[0]), "lead": float(best[1]), "steps": best[2]}, tuple(tried)


def _prefilter_tf(pf: dict) -> str:
    """The prefilter ``{"tau", "lead"}`` as text, ``F(s) = (lead·tau s + 1)/(tau s + 1)``."""
    return f"F(s) = ({_fmt(pf['lead'] * pf['tau'])} s + 1)/({_fmt(pf['tau'])} s + 1)"


def _prefilter_phrase(pf: dict | None) -> str:
    if not pf:
        return ""
    return f" with the reference prefilter {_prefilter_tf(pf)} (the plain steps miss the step spec)"


def robust_tune(beta_range: Any = BULK_MODULUS_RANGE, ctm_range: Any = LEAKAGE_RANGE, *,
                config: RobustTuneConfig | None = None, params: EHSSParams | None = None, force: float = 0.0,
                lb_n: int = 5, refine_n: int = 4, step_amplitude: float = 1000.0,
                base_params: dict | None = None, progress: Any = None) -> RobustTuneResult:
    """Robust weight tuning: the highest bandwidth scale of the tuned weights for which ONE controller is certified
    with γ_wc ≤ gamma_max over the (βe, Ctm) box, with GM/PM met at every grid point and the nonlinear step spec
    at the four corners and the centre.

    Search (:func:`weights.bisect_bandwidth`): the candidate of scale ``s`` has the weights of ``base_params``
    (default :func:`experiments.models.paper.tuned_params`) with W2 times ``config.w2_scale`` and W1's crossover
    times ``s``, W3's crossover kept (``config.w3_fixed``, see :class:`RobustTuneConfig`) or moved with it
    (:func:`weights.scale_bandwidth`); bisection in ``log s`` over ``config.scale``,
    ``config.steps`` steps after the two ends (upper end first).  Each candidate, cheapest test first:

    1. LB = max over the lb_n × lb_n grid of the per-point Riccati optimum; LB > gamma_max rejects it (no
       controller can reach γ_wc ≤ gamma_max) — except at the lower end of the range, which is always synthesised
       so that a best achieved design exists;
    2. robust synthesis (:func:`hinf_lmi.robust.synthesize` from the Riccati design at the LB point, certified on
       ``config.pieces_n`` × ``config.pieces_n`` sub-boxes; when that bound misses gamma_max but its grid does not,
       also the refine_n × refine_n piecewise certificate): certified γ_wc ≤ gamma_max;
    3. GM ≥ gm_min_db and PM ≥ pm_min_deg (and a stable loop) at every point of the margin_n × margin_n grid;
    4. nonlinear steps of ``step_amplitude`` N (horizon t_final): overshoot ≤ overshoot_max, final error ≤
       sse_max (fractions of the amplitude) and 2 % settling ≤ settling_max, at the corners and the centre;
       when plain steps miss it on a candidate that passes 1-3, through a reference prefilter
       (:func:`prefilter_search`, ``config.prefilter``), which leaves 1-3 unchanged.

    Steps 2-4 are all evaluated once a controller exists, and every requirement missed is recorded.  The bisection
    runs on 1-3 (robust performance and margins: harder as the bandwidth grows, the monotone part).  The result is
    the largest scale tried that passes 1-4; if none does, the largest passing 1-3 (``feasible=False``); if none
    does either, the candidate of lowest certified γ_wc (``feasible=False``).  The step spec is not
    bisected on: on the EHSS box its binding item, the overshoot at the soft, tight corner (βe_min, Ctm_min), where
    a controller that must also serve the 100× lower DC gain of the leaky corner acts like a PI on a near-integrator,
    *decreases* with the bandwidth (measured 21.8 % at scale 1, 26.7 % at 0.5), so lowering the bandwidth does not
    help it; every candidate's step metrics are recorded to show this.

    Returns
    -------
    RobustTuneResult
        ``feasible=False`` (with the best achieved candidate) when no candidate meets the spec — a result, not an
        exception.

    Raises
    ------
    InputError
        A bad box or argument.
    """
    say = progress or (lambda _m: None)
    cfg = RobustTuneConfig() if config is None else config
    if not isinstance(cfg, RobustTuneConfig):
        raise InputError(f"config must be a RobustTuneConfig, got {type(cfg).__name__}")
    if not (isinstance(step_amplitude, (int, float)) and math.isfinite(step_amplitude) and step_amplitude != 0):
        raise InputError(f"step_amplitude must be a nonzero number of newtons, got {step_amplitude!r}")
    box = _box(beta_range, ctm_range)
    base0 = tuned_params() if base_params is None else dict(base_params)
    t0 = time.perf_counter()
    kept: dict[float, dict] = {}
    lo_end = float(cfg.scale[0])

    def shaped(shape: dict) -> dict:
        return dict(base0, w2=float(base0["w2"]) * shape["w2_scale"],
                    w1_hf=float(base0["w1_hf"]) * shape["w1_hf_scale"],
                    w3_ratio=float(base0["w3_ratio"]) * shape["w3_scale"])

    def evaluate_shape(base: dict, scale: float, lower_end: bool) -> tuple[bool, dict]:
        tc = time.perf_counter()
        p = scale_bandwidth(base, scale, w3_follows=not cfg.w3_fixed)
        w = build_weights(p)
        ef = ehss_family(*box, params=params, weights=w, force=force)
        _, _, lbpts = box_grid(ef, lb_n)
        lbs = [hinf_lmi.hinfsyn(ef.family.at(th), 1, 1, method="riccati").gamma_opt for th in lbpts]
        j = int(np.argmax(lbs))
        lb = float(lbs[j])
        at = (float(lbpts[j][0]), float(lbpts[j][1] / lbpts[j][0]))
        rec: dict[str, Any] = {"scale": scale, "w1_crossover": p["w1_crossover"], "w2": p["w2"], "lower_bound": lb,
                               "lower_bound_at": at}
        reasons: list[str] = []
        if lb > cfg.gamma_max:
            reasons.append(f"LB = {lb:.4g} > γ_max = {cfg.gamma_max:g}: no controller reaches it")
            if not lower_end:
                rec.update(gamma_wc=math.inf, certificate_status="not attempted", robust_ok=False, feasible=False,
                           reasons=tuple(reasons), time_s=time.perf_counter() - tc)
                say(f"tune: scale {scale:.4g}: {reasons[0]}")
                return False, rec
        K0 = hinf_lmi.hinfsyn(ef.generalized(*at), 1, 1, method="riccati").K
        try:
            rd = synthesize(ef.family, 1, 1, K0=K0, iterations=cfg.iterations, maxfev=cfg.maxfev,
                            pieces=box_pieces(ef, cfg.pieces_n), grid=3, lb_grid=ef.family.vertices,
                            final_methods=("polytopic",))
            K, gwc, status = rd.K, float(rd.gamma_wc), rd.status
            if gwc > cfg.gamma_max and rd.certificate.grid_worst <= cfg.gamma_max and refine_n > cfg.pieces_n:
                ref = certify_union(K, box_pieces(ef, refine_n), 1, 1, method="polytopic", grid=3)
                if ref.certified and ref.gamma_wc < gwc:
                    gwc, status = float(ref.gamma_wc), ref.status
        except InputError as exc:   # the start design is not certified on the box
            K, gwc, status = K0, math.inf, f"start not certified: {exc}"
        if not gwc <= cfg.gamma_max:
            reasons.append(f"certified γ_wc = {gwc:.4g} > γ_max = {cfg.gamma_max:g}")
        mg = _tune_margins(ef, K, cfg.margin_n)
        if not mg["stable"]:
            reasons.append(f"the loop is unstable at a point of the {cfg.margin_n}×{cfg.margin_n} grid")
        if not mg["gm_min_db"] >= cfg.gm_min_db:
            reasons.append(f"min GM {mg['gm_min_db']:.3g} dB < {cfg.gm_min_db:g} dB")
        if not mg["pm_min_deg"] >= cfg.pm_min_deg:
            reasons.append(f"min PM {mg['pm_min_deg']:.3g}° < {cfg.pm_min_deg:g}°")
        robust_ok = not reasons
        steps = _tune_steps(ef, K, step_amplitude, cfg.t_final)
        step_bad = _step_reasons(steps, cfg, step_amplitude)
        prefilter = None
        if step_bad and robust_ok and cfg.prefilter:
            pf, tried = prefilter_search(ef, K, cfg, step_amplitude)
            rec["prefilters_tried"] = len(tried)
            if pf is not None:
                prefilter = {"tau": pf["tau"], "lead": pf["lead"], "steps_unfiltered": steps,
                             "reasons_unfiltered": tuple(step_bad)}
                steps, step_bad = pf["steps"], []
            else:
                near = [x for x in tried if x[2] <= 100.0 * cfg.overshoot_max]
                why = ""
                if near:
                    tau, a, ov, st, _ = min(near, key=lambda x: x[3])
                    why = (f"; the fastest meeting the overshoot, τ = {tau:.4g} s with lead {a:g}, settles in "
                           f"{st:.4g} s")
                step_bad.append(f"no reference prefilter (τ in {list(cfg.prefilter_tau)} s, lead in "
                                f"{list(cfg.prefilter_leads)}) meets the step spec{why}")
        reasons += step_bad
        rec["prefilter"] = None if prefilter is None else {"tau": prefilter["tau"], "lead": prefilter["lead"]}
        ok = [s for s in steps if "error" not in s]
        rec.update(gamma_wc=gwc, certificate_status=status, gm_min_db=mg["gm_min_db"], pm_min_deg=mg["pm_min_deg"],
                   bandwidth_min=mg["bandwidth_min"],
                   overshoot_max_pct=max((s["overshoot"] for s in ok), default=math.nan),
                   sse_max_abs=max((abs(s["steady_state_error"]) for s in ok), default=math.nan),
                   settling_max_s=max((s["settling_time"] for s in ok), default=math.nan),
                   robust_ok=robust_ok, feasible=not reasons, reasons=tuple(reasons), time_s=time.perf_counter() - tc)
        kept[scale] = {"K": K, "weights": w, "params": p, "steps": steps, "prefilter": prefilter}
        say(f"tune: scale {scale:.4g} (W1 crossover {p['w1_crossover']:.4g} rad/s): γ_wc = {gwc:.4g}, "
            f"{'feasible' if not reasons else reasons[0]} ({rec['time_s']:.1f} s)")
        return rec["robust_ok"], rec

    shape = {"w2_scale": cfg.w2_scale, "w1_hf_scale": cfg.w1_hf_scale, "w3_scale": cfg.w3_scale}
    screen: list[dict] = []
    if cfg.shapes:
        rng = np.random.default_rng(cfg.shape_seed)
        mid = math.sqrt(float(cfg.scale[0]) * float(cfg.scale[1]))
        shapes = [shape] + [{k: float(math.exp(rng.uniform(math.log(a), math.log(b))))
                             for k, (a, b) in SHAPE_RANGES.items()} for _ in range(cfg.shapes)]
        for sh in shapes:
            _, rec = evaluate_shape(shaped(sh), mid, True)
            screen.append({**sh, "scale": mid, "gamma_wc": rec["gamma_wc"], "lower_bound": rec["lower_bound"],
                           "robust_ok": rec["robust_ok"], "feasible": rec["feasible"],
                           "prefilter": rec.get("prefilter"), "reasons": rec["reasons"]})
            say(f"tune: shape {sh}: γ_wc = {rec['gamma_wc']:.4g}, "
                f"{'feasible' if rec['feasible'] else 'robust spec met' if rec['robust_ok'] else 'rejected'}")
        kept.clear()
        for tier in ("feasible", "robust_ok"):
            ok = [r for r in screen if r[tier]]
            if ok:
                best = min(ok, key=lambda r: r["gamma_wc"])
                shape = {k: best[k] for k in SHAPE_RANGES}
                break
    base = shaped(shape)

    def evaluate(scale: float) -> tuple[bool, dict]:
        return evaluate_shape(base, scale, scale == lo_end)

    search = bisect_bandwidth(evaluate, float(cfg.scale[0]), float(cfg.scale[1]), cfg.steps)
    cands = tuple({"feasible": False, "robust_ok": False, "reasons": (), **t.record, "scale": t.scale}
                  for t in search.trials)
    full = [c for c in cands if c["feasible"]]
    feasible = bool(full)
    if full:
        # the largest scale meeting everything (the step spec is not monotone: it need not be the bisection's best)
        chosen = max(full, key=lambda c: c["scale"])
        msg = (f"highest bandwidth meeting the spec: scale {chosen['scale']:.4g} of the tuned weights (W1 crossover "
               f"{chosen['w1_crossover']:.4g} rad/s), certified γ_wc = {chosen['gamma_wc']:.4g} ≤ {cfg.gamma_max:g}, "
               f"margins and nonlinear steps met{_prefilter_phrase(chosen.get('prefilter'))}; robust bracket "
               f"[{search.bracket[0]:.4g}, {search.bracket[1]:.4g}] after {len(cands)} candidates")
    elif search.feasible:
        chosen = dict(cands[search.best])
        msg = (f"highest certified bandwidth: scale {chosen['scale']:.4g} of the tuned weights (W1 crossover "
               f"{chosen['w1_crossover']:.4g} rad/s), certified γ_wc = {chosen['gamma_wc']:.4g} ≤ {cfg.gamma_max:g} "
               f"with the margins met; bracket [{search.bracket[0]:.4g}, {search.bracket[1]:.4g}] after "
               f"{len(cands)} candidates; but the nonlinear step spec fails: {'; '.join(chosen['reasons'])} — no "
               "candidate meets the whole spec")
    else:
        synthesised = [c for c in cands if c["scale"] in kept]
        if not synthesised:
            raise SolverError(f"robust_tune: no candidate could be designed (first: {cands[0].get('error', '?')}); "
                              "check the box and the weights")
        chosen = min(synthesised, key=lambda c: (c["gamma_wc"], -c["scale"]))
        msg = (f"no candidate of {len(cands)} meets the spec (scales {cfg.scale[0]:g} .. {cfg.scale[1]:g}); best "
               f"achieved: scale {chosen['scale']:.4g}, certified γ_wc = {chosen['gamma_wc']:.4g} (LB "
               f"{chosen['lower_bound']:.4g}); it misses: {'; '.join(chosen['reasons'])}")
    k = kept[chosen["scale"]]
    return RobustTuneResult(
        feasible=feasible, scale=float(chosen["scale"]), params=dict(k["params"]),
        weights=dict(k["weights"]), K=k["K"], gamma_wc=float(chosen["gamma_wc"]),
        certificate_status=str(chosen["certificate_status"]), lower_bound=float(chosen["lower_bound"]),
        w1_crossover=float(chosen["w1_crossover"]), bandwidth_min=float(chosen["bandwidth_min"]),
        gm_min_db=float(chosen["gm_min_db"]), pm_min_deg=float(chosen["pm_min_deg"]), steps=k["steps"],
        prefilter=k["prefilter"], shape=dict(shape), screen=tuple(screen),
        candidates=cands, bracket=tuple(float(b) for b in search.bracket), config=cfg, message=msg,
        timings={"total": time.perf_counter() - t0})


def tune_from_config(config: RobustBoxConfig, progress: Any = None) -> RobustTuneResult:
    """Run :func:`robust_tune` with the box, plant and ``[tune]`` settings of a :class:`RobustBoxConfig`."""
    if not isinstance(config, RobustBoxConfig):
        raise InputError(f"config must be a RobustBoxConfig (load_robust_config), got {type(config).__name__}")
    return robust_tune(config.beta_range, config.ctm_range, config=config.tune, params=config.params(),
                       force=config.force, lb_n=config.lb_n, refine_n=config.refine_n,
                       step_amplitude=config.step_amplitude, progress=progress)


# ======================================================================================================================
# the report
# ======================================================================================================================
def _cert_record(c: Any) -> dict[str, Any]:
    return {"status": c.status, "certified": bool(c.certified), "gamma_wc": c.gamma_wc, "grid_worst": c.grid_worst,
            "n_grid": c.n_grid, "conservatism": c.conservatism, "certified_set": c.certified_set,
            "lyapunov": _LYAPUNOV_FORM.get(c.method.removesuffix("_union"), ""), "method": c.method,
            "time_s": float(c.timings.get("total", math.nan))}


#: Lyapunov form of each certificate (see :mod:`hinf_lmi.robust`).
_LYAPUNOV_FORM = {"quadratic": "common (quadratic) X", "pdlf": "affine parameter-dependent X(θ)",
                  "polytopic": "vertex (polytopic) X(α)"}


def _step_record(res: Any) -> dict[str, Any]:
    if isinstance(res, str):
        return {"error": res}
    return {"metrics": res.metrics.as_dict(), "flow_saturated": bool(res.any_flow_saturation)}


def summary_record(r: RobustStudy) -> dict[str, Any]:
    """Every number of the study as a JSON-able dict (through :func:`experiments.jsonsafe.jsonable`)."""
    if not isinstance(r, RobustStudy):
        raise InputError(f"result must be a RobustStudy (from run_robust_study), got {type(r).__name__}")
    rd = r.robust
    maps = {ctrl: {k: {"min": float(np.nanmin(np.where(np.isfinite(v), v, np.nan))) if np.isfinite(v).any()
                       else math.inf, "max": float(np.max(v))} for k, v in r.grid[ctrl].items()}
            for ctrl in ("nominal", "robust")}
    return jsonable({
        "box": {"beta_e_Pa": list(r.ehss.beta_range), "Ctm_m3_per_s_Pa": list(r.ehss.ctm_range),
                "params": r.ehss.params.name, "force_N": r.ehss.force},
        "settings": r.settings,
        "nominal": {"gamma_nominal_plant": r.nominal.gamma, "order": int(r.nominal.K.nstates),
                    "grid_worst": r.nominal_certificates["polytopic"].grid_worst,
                    "certificates": {m: _cert_record(c) for m, c in r.nominal_certificates.items()}},
        "corner_gamma_opt": [{"beta_e": b, "Ctm": c, "gamma_opt": g} for (b, c), g in r.corner_gamma_opt.items()],
        "worst_corner": {"beta_e": r.worst_corner[0], "Ctm": r.worst_corner[1],
                         "grid_worst": r.worst_corner_grid_worst},
        "robust": {"gamma_wc": r.gamma_wc, "status": rd.status, "order": int(rd.K.nstates),
                   "certificates": dict({m: _cert_record(c) for m, c in rd.certificates.items()},
                                        refined_union=_cert_record(r.robust_refined)),
                   "grid_worst": r.robust_grid_worst, "lower_bound": rd.lower_bound,
                   "lower_bound_at": {"beta_e": float(rd.lower_bound_theta[0]),
                                      "Ctm": float(rd.lower_bound_theta[1] / rd.lower_bound_theta[0])},
                   "ratio_to_lb": r.gamma_wc / rd.lower_bound, "iterations": rd.iterations,
                   "history": list(rd.history), "timings_s": dict(rd.timings)},
        "maps": maps,
        "steps": [{"controller": name, "beta_e": bc[0], "Ctm": bc[1], **_step_record(res)}
                  for (name, bc), res in r.steps.items()],
        "widened": r.widened,
        "tuning": None if r.tuning is None else tune_record(r.tuning),
        "timings_s": r.timings,
    })


def tune_record(t: RobustTuneResult) -> dict[str, Any]:
    """The robust weight tuning as a JSON-able dict (``tuning`` of ``certificate.json``)."""
    if not isinstance(t, RobustTuneResult):
        raise InputError(f"tuning must be a RobustTuneResult (from robust_tune), got {type(t).__name__}")
    return jsonable({
        "feasible": t.feasible, "message": t.message, "scale": t.scale, "w1_crossover_rad_s": t.w1_crossover,
        "params": t.params, "gamma_wc": t.gamma_wc, "certificate_status": t.certificate_status,
        "lower_bound": t.lower_bound, "bandwidth_min_rad_s": t.bandwidth_min, "gm_min_db": t.gm_min_db,
        "pm_min_deg": t.pm_min_deg, "steps": list(t.steps),
        "prefilter": None if t.prefilter is None else {
            "tau_s": t.prefilter["tau"], "lead": t.prefilter["lead"],
            "num": [t.prefilter["lead"] * t.prefilter["tau"], 1.0], "den": [t.prefilter["tau"], 1.0],
            "steps_unfiltered": list(t.prefilter["steps_unfiltered"]),
            "reasons_unfiltered": list(t.prefilter["reasons_unfiltered"])},
        "shape": t.shape, "screen": list(t.screen),
        "candidates": list(t.candidates),
        "bracket": list(t.bracket), "settings": dataclasses.asdict(t.config), "time_s": t.timings.get("total")})


def _tune_markdown(t: RobustTuneResult | None) -> list[str]:
    if t is None:
        return ["Robust weight tuning was not run (`hinf-lmi robust --tune`, or `[tune] enabled = true`).", ""]
    c = t.config
    lo, hi = c.scale
    sh = t.shape
    screened = (f"after a screen of {len(t.screen)} weight shapes at s = {_fmt(t.screen[0]['scale'])} "
                f"({sum(bool(r['feasible']) for r in t.screen)} meeting the whole spec), "
                if t.screen else "")
    how = (f"{screened}bisection on the bandwidth scale s ∈ [{lo:g}, {hi:g}] of the tuned W1's crossover "
           f"({'W3’s crossover fixed' if c.w3_fixed else 'W3 moved with it'}; shape: W2 × {_fmt(sh['w2_scale'], 3)}, "
           f"W1's high-frequency gain × {_fmt(sh['w1_hf_scale'], 3)}, W3's crossover × {_fmt(sh['w3_scale'], 3)}), "
           f"{len(t.candidates)} candidates, each a robust synthesis certified over the box")
    spec = (f"certified γ_wc ≤ {c.gamma_max:g}, GM ≥ {c.gm_min_db:g} dB and PM ≥ {c.pm_min_deg:g}° at every point "
            f"of a {c.margin_n}×{c.margin_n} grid, nonlinear steps at the four corners and the centre with "
            f"overshoot ≤ {100 * c.overshoot_max:g} %, final error ≤ {100 * c.sse_max:g} % and 2 % settling ≤ "
            f"{c.settling_max:g} s")
    ok = [s for s in t.steps if "error" not in s]
    ov = max((s["overshoot"] for s in ok), default=math.nan)
    sse = max((abs(s["steady_state_error"]) for s in ok), default=math.nan)
    st = max((s["settling_time"] for s in ok), default=math.nan)
    numbers = (f"W1 crossover **{_fmt(t.w1_crossover)} rad/s** (s = {_fmt(t.scale)}), certified γ_wc = "
               f"**{_fmt(t.gamma_wc)}** (LB {_fmt(t.lower_bound)}), min GM {_fmt(t.gm_min_db)} dB and min PM "
               f"{_fmt(t.pm_min_deg)}° over the grid, closed-loop bandwidth ≥ {_fmt(t.bandwidth_min)} rad/s; "
               f"nonlinear steps: overshoot ≤ {_fmt(ov, 3)} %, final error ≤ {_fmt(sse, 3)} N, settling ≤ "
               f"{_fmt(st, 3)} s")
    if t.feasible and t.prefilter:
        pf = t.prefilter
        unf = [s_ for s_ in pf["steps_unfiltered"] if "error" not in s_]
        verdict = (f"**Robust weight tuning** ({how}; spec: {spec}): the highest bandwidth meeting it is {numbers}, "
                   f"with the reference prefilter {_prefilter_tf(pf)} on the force command (two-degree-of-freedom "
                   "tracking: u = K (F r − y); "
                   "the feedback loop, its certificate and margins are K's alone). Plain steps miss the step spec "
                   f"(overshoot up to {_fmt(max((s_['overshoot'] for s_ in unf), default=math.nan), 3)} %: "
                   f"{'; '.join(pf['reasons_unfiltered'])}): at the soft, tight corner the plant is nearly an "
                   "integrator and K has integral action, so the error of a plain step must change sign — a type-2 "
                   "loop overshoots any step.")
    elif t.feasible:
        verdict = f"**Robust weight tuning** ({how}; spec: {spec}): the highest bandwidth meeting it is {numbers}."
    elif any(cd.get("robust_ok") for cd in t.candidates):
        verdict = (f"**Robust weight tuning** ({how}; spec: {spec}): **no candidate meets the whole spec.** The "
                   f"highest bandwidth with a certified γ_wc ≤ {c.gamma_max:g} and the margins met has {numbers} — "
                   f"it fails the step spec: {'; '.join(t.candidates[_cand_index(t)]['reasons'])}.")
    else:
        verdict = (f"**Robust weight tuning** ({how}; spec: {spec}): **no candidate reaches a certified γ_wc ≤ "
                   f"{c.gamma_max:g}**; the best achieved has {numbers}.")
    lines = [verdict, "", "| s | W1 crossover [rad/s] | LB | certified γ_wc | min GM [dB] | min PM [deg] | "
             "max overshoot [%] | verdict |", "|---|---|---|---|---|---|---|---|"]
    for cd in t.candidates:
        why = "meets the spec" if cd.get("feasible") else "; ".join(cd.get("reasons", ())) or cd.get("error", "")
        lines.append(f"| {_fmt(cd['scale'])} | {_fmt(cd.get('w1_crossover', math.nan))} | "
                     f"{_fmt(cd.get('lower_bound', math.nan))} | {_fmt(cd.get('gamma_wc', math.inf))} | "
                     f"{_fmt(cd.get('gm_min_db', math.nan), 3)} | {_fmt(cd.get('pm_min_deg', math.nan), 3)} | "
                     f"{_fmt(cd.get('overshoot_max_pct', math.nan), 3)} | {why} |")
    if t.screen:
        lines += ["", f"Weight shapes screened at s = {_fmt(t.screen[0]['scale'])} (the first is the configured one):",
                  "", "| W2 × | W1 high-frequency gain × | W3 crossover × | LB | certified γ_wc | verdict |",
                  "|---|---|---|---|---|---|"]
        for r in t.screen:
            why = ("meets the spec" + _prefilter_phrase(r.get("prefilter")) if r["feasible"]
                   else "; ".join(r["reasons"]))
            lines.append(f"| {_fmt(r['w2_scale'], 3)} | {_fmt(r['w1_hf_scale'], 3)} | {_fmt(r['w3_scale'], 3)} | "
                         f"{_fmt(r['lower_bound'])} | {_fmt(r['gamma_wc'])} | {why} |")
    lines += ["", f"Nonlinear steps of that design (t_final = {c.t_final:g} s"
              f"{', through the prefilter' if t.prefilter else ''}):", "",
              "| βe [GPa] | Ctm | overshoot [%] | settling [s] | final error [N] | peak abs(u) |",
              "|---|---|---|---|---|---|"]
    for s_ in t.steps:
        if "error" in s_:
            lines.append(f"| {s_['beta_e'] / 1e9:.3g} | {s_['Ctm']:.3g} | {s_['error']} | | | |")
            continue
        lines.append(f"| {s_['beta_e'] / 1e9:.3g} | {s_['Ctm']:.3g} | {_fmt(s_['overshoot'], 3)} | "
                     f"{_fmt(s_['settling_time'], 3)} | "
                     f"{_fmt(s_['steady_state_error'], 3)} | {_fmt(s_['peak_u'], 3)} |")
    return lines + [""]


def _cand_index(t: RobustTuneResult) -> int:
    return next(i for i, cd in enumerate(t.candidates) if cd["scale"] == t.scale)


def _controller_record(K: control.StateSpace) -> dict[str, Any]:
    n = int(K.nstates)
    return {k: np.asarray(getattr(K, k), dtype=float).reshape(s).tolist()
            for k, s in (("A", (n, n)), ("B", (n, 1)), ("C", (1, n)), ("D", (1, 1)))}


def _fmt(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}" if np.isfinite(x) else str(x)


def summary_markdown(r: RobustStudy) -> str:
    """``summary.md``: the study's findings, every number taken from ``r``."""
    rd = r.robust
    nc = r.nominal_certificates
    (b0, b1), (c0, c1) = r.ehss.beta_range, r.ehss.ctm_range
    ok_nom = {m: c for m, c in nc.items() if c.certified}
    best_nom = min(ok_nom.values(), key=lambda c: c.gamma_wc) if ok_nom else None
    rob = dict(rd.certificates, refined_union=r.robust_refined)
    lines = [
        "# Certified robustness of the EHSS force loop over a (βe, Ctm) box", "",
        f"Box: βe ∈ [{b0 / 1e9:g}, {b1 / 1e9:g}] GPa, Ctm ∈ [{c0:g}, {c1:g}] m³/(s·Pa); plant "
        f"`{r.ehss.params.name}` linearized at {r.ehss.force:g} N; weights W1, W2, W3 of the configuration. "
        f"Generated by `hinf-lmi robust` (experiments/studies/robust_box.py) in {r.timings['total']:.0f} s.", "",
        "## Is it robust?", "",
        f"The paper calls its mixed-sensitivity design robust; its design condition is ‖[W1 S; W2 KS; W3 T]‖∞ ≤ 1. "
        f"The nominal controller (order {r.nominal.K.nstates}, γ = {_fmt(r.nominal.gamma)} on the nominal plant) "]
    if best_nom is not None:
        lines[-1] += (f"is **robustly stable** on the whole box — certified by the {best_nom.method} certificate "
                      f"({_LYAPUNOV_FORM.get(best_nom.method.removesuffix('_union'), '')}) — but its certified "
                      f"worst-case γ_wc = {_fmt(best_nom.gamma_wc)} and its grid worst "
                      f"{_fmt(nc['polytopic'].grid_worst)} ({r.settings['grid_n']}×{r.settings['grid_n']} grid) are "
                      f"far above 1: **the performance claim does not hold over the box**.")
    else:
        lines[-1] += (f"has **no certificate** on the box (statuses: "
                      f"{', '.join(f'{m} {c.status}' for m, c in nc.items())}); its grid worst is "
                      f"{_fmt(nc['polytopic'].grid_worst)}.")
    lines += ["",
              f"No controller can do better than LB = {_fmt(rd.lower_bound)} (the largest per-point optimal γ over a "
              f"{r.settings['lb_n']}×{r.settings['lb_n']} grid, attained at βe = "
              f"{rd.lower_bound_theta[0] / 1e9:.3g} GPa, Ctm = {rd.lower_bound_theta[1] / rd.lower_bound_theta[0]:.3g})"
              f"{', so γ ≤ 1 over the box is impossible with these weights' if rd.lower_bound > 1 else ''}. "
              f"The robust controller (order {rd.K.nstates}, {rd.iterations} synthesis rounds from the worst-corner "
              f"Riccati design) is certified with γ_wc = **{_fmt(r.gamma_wc)}** "
              f"(status `{r.robust_refined.status if r.robust_refined.gamma_wc <= rd.gamma_wc else rd.status}`), "
              f"grid worst {_fmt(r.robust_grid_worst)}, γ_wc / LB = **{r.gamma_wc / rd.lower_bound:.3f}**; the "
              f"worst-corner design alone has grid worst {_fmt(r.worst_corner_grid_worst)}.", ""]
    w = r.widened
    lo, hi = r.ehss.family.bounding_box()
    reach = float(hi[1] / lo[0])   # largest Ctm = θ2/θ1 in the bounding box, at the smallest βe
    if w:
        lines += [f"Widened box (Ctm up to {w['ctm_range'][1]:g}, the sweep's range): LB = "
                  f"**{_fmt(w['lower_bound'])}** ({w['lb_n']}×{w['lb_n']} grid, at βe = "
                  f"{w['lower_bound_at'][0] / 1e9:.3g} GPa, Ctm = {w['lower_bound_at'][1]:.3g}); grid worst "
                  f"({w['grid_n']}×{w['grid_n']}) of the nominal controller {_fmt(w['nominal_grid_worst'])}, of the "
                  f"robust one {_fmt(w['robust_grid_worst'])}. No certificate was computed on the widened box; "
                  f"the PDLF certificates above hold on the bounding box of the θ-image, which reaches Ctm = "
                  f"{reach:.3g} at βe = {b0 / 1e9:g} GPa (robust controller: γ_wc = "
                  f"{_fmt(rob['pdlf'].gamma_wc) if 'pdlf' in rob else 'not computed'} there too), but not the "
                  f"widened box at larger βe.", ""]
    else:
        lines += ["The widened box (Ctm up to 1e-11, the sweep's range) was not computed (widened.ctm_max = 0).", ""]
    lines += _tune_markdown(r.tuning)
    lines += ["## Certificates", "", "| controller | certificate | Lyapunov form | status | γ_wc | grid worst | "
              "conservatism | time [s] |", "|---|---|---|---|---|---|---|---|"]
    for ctrl, cs in (("nominal", nc), ("robust", rob)):
        for m, c in cs.items():
            cset = "bounding box" if c.certified_set.startswith("bounding box") else c.certified_set
            lines.append(f"| {ctrl} | {m} ({cset}) | "
                         f"{_LYAPUNOV_FORM.get(c.method.removesuffix('_union'), '')} | {c.status} | "
                         f"{_fmt(c.gamma_wc)} | {_fmt(c.grid_worst)} | {_fmt(c.conservatism)} | "
                         f"{c.timings.get('total', math.nan):.1f} |")
    lines += ["", "## Over the box (heatmaps.png)", "", "| controller | γ min .. max | PM min [deg] | max abs S(0) |",
              "|---|---|---|---|"]
    for ctrl in ("nominal", "robust"):
        g = r.grid[ctrl]
        lines.append(f"| {ctrl} | {_fmt(float(np.min(g['gamma'])))} .. {_fmt(float(np.max(g['gamma'])))} | "
                     f"{_fmt(float(np.min(g['pm_deg'])))} | {_fmt(float(np.max(g['S0'])))} |")
    if r.steps:
        lines += ["", f"## Nonlinear step responses at the corners (steps.png, {r.settings['step_amplitude']:g} N)",
                  "", "| controller | βe [GPa] | Ctm | overshoot [%] | settling [s] | steady-state error [N] | "
                  "peak abs(u) |", "|---|---|---|---|---|---|---|"]
        for (name, bc), res in r.steps.items():
            if isinstance(res, str):
                lines.append(f"| {name} | {bc[0] / 1e9:g} | {bc[1]:g} | {res} | | | |")
                continue
            m = res.metrics
            lines.append(f"| {name} | {bc[0] / 1e9:g} | {bc[1]:g} | {_fmt(m.overshoot, 3)} | "
                         f"{_fmt(m.settling_time, 3)} | {_fmt(m.steady_state_error, 3)} | {_fmt(m.peak_u, 3)} |")
    lines += ["", "## Timings [s]", "", ", ".join(f"{k} {v:.1f}" for k, v in r.timings.items()), ""]
    return "\n".join(lines)


def write_robust_report(result: RobustStudy, out_dir: str | os.PathLike) -> dict[str, Path]:
    """Write ``certificate.json`` (every number), ``controller.json`` (robust and nominal K), ``heatmaps.png``
    (γ, PM, |S(0)| over the box, nominal vs robust), ``steps.png`` (nonlinear corner steps) and ``summary.md``
    into ``out_dir`` (created if needed).  Returns the paths."""
    if not isinstance(result, RobustStudy):
        raise InputError(f"result must be a RobustStudy (from run_robust_study), got {type(result).__name__}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"out_dir {str(out)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    paths = {"json": out / "certificate.json", "controller": out / "controller.json", "maps": out / "heatmaps.png",
             "summary": out / "summary.md"}
    paths["json"].write_text(json.dumps(summary_record(result), indent=2) + "\n")
    paths["controller"].write_text(json.dumps(jsonable(
        {"robust": _controller_record(result.robust.K), "nominal": _controller_record(result.nominal.K),
         **({} if result.tuning is None else {"robust_tuned": _controller_record(result.tuning.K)}),
         **({} if result.tuning is None or result.tuning.prefilter is None else {"robust_tuned_prefilter": {
             "num": [result.tuning.prefilter["lead"] * result.tuning.prefilter["tau"], 1.0],
             "den": [result.tuning.prefilter["tau"], 1.0]}}),
         "convention": "u = K e, e = r - F (force error in N); with a prefilter, e = Fp r - F (Fp = num/den in s)"}),
        indent=1) + "\n")
    paths["summary"].write_text(summary_markdown(result))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = result.grid
    fig, axes = plt.subplots(2, 3, figsize=(12, 7), constrained_layout=True)
    panels = (("gamma", "closed-loop γ (log10)", True), ("pm_deg", "phase margin [deg]", False),
              ("S0", "|S(0)| (log10)", True))
    for row, ctrl in enumerate(("nominal", "robust")):
        for col, (key, label, log) in enumerate(panels):
            Z = np.asarray(g[ctrl][key], dtype=float)
            Z = np.where(np.isfinite(Z), Z, np.nan)
            if log:
                Z = np.log10(Z)
            ax = axes[row, col]
            im = ax.pcolormesh(g["ctm"], g["beta"] / 1e9, Z, shading="nearest", cmap="viridis")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("Ctm [m³/(s·Pa)]")
            ax.set_ylabel("βe [GPa]")
            ax.set_title(f"{ctrl}: {label}")
            fig.colorbar(im, ax=ax)
    fig.savefig(paths["maps"], dpi=80)
    plt.close(fig)
    if result.steps:
        paths["steps"] = out / "steps.png"
        corners = sorted({bc for _, bc in result.steps})
        fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True, constrained_layout=True)
        for ax, bc in zip(axes.ravel(), corners):
            for name, style in (("nominal", "-"), ("robust", "--")):
                res = result.steps.get((name, bc))
                if res is None or isinstance(res, str):
                    continue
                ax.plot(res.t, res.F, style, label=f"{name} K")
            res = next((v for (n, c), v in result.steps.items() if c == bc and not isinstance(v, str)), None)
            if res is not None:
                ax.plot(res.t, res.r, ":", color="k", label="reference")
            ax.set_title(f"βe = {bc[0] / 1e9:g} GPa, Ctm = {bc[1]:g}")
            ax.set_ylabel("F [N]")
            ax.grid(True, alpha=0.3)
        axes[1, 0].set_xlabel("t [s]")
        axes[1, 1].set_xlabel("t [s]")
        axes[0, 0].legend(loc="lower right")
        fig.suptitle("nonlinear step responses at the corners of the box")
        fig.savefig(paths["steps"], dpi=80)
        plt.close(fig)
    return paths
