"""Parameter sweeps of the EHSS force loop over effective bulk modulus and leakage.

The bulk modulus βe and the total leakage coefficient Ctm enter the servo model of the seed paper through
α = 4βe·A/Vt and β = 4·Ctm·βe/Vt (paper Eq. 6; :mod:`experiments.ehss`).  At each point of a grid over
(βe, Ctm) the sweep linearizes the physical model at its operating point and

(a) redesigns the mixed-sensitivity H∞ controller (paper §4, z = [W1·e; W2·u; W3·y]) with each requested
    synthesis method (``hinf_lmi.mixsyn``, ``method="lmi"`` or ``"riccati"``), recording the verification
    status, γ_opt, the achieved γ, the controller order, its fastest pole and the synthesis time;
(b) evaluates the *nominal* controller — designed once at the base parameters — on the point's plant:
    closed-loop stability, gain and phase margins, peak |S|, and optionally nonlinear step-tracking metrics
    (:func:`experiments.simulate.simulate`).

The point evaluation :func:`evaluate_point` is a pure top-level function of picklable arguments, so a local
process pool and a ``dask.distributed`` cluster run the same code.  Results go, one transaction per point, into
the SQLite store of :mod:`experiments.store`; ``resume=True`` computes only the missing points.  At the end the
store is exported (:func:`export`) to CSV (and Parquet when pyarrow is installed), heatmaps and ``summary.md``.

The configuration is a TOML file; see ``experiments/configs/bulk_leakage.toml`` for every key.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import dataclasses
import hashlib
import importlib
import json
import math
import multiprocessing
import os
import sys
import time
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import control
import numpy as np

from experiments.compare import CompareSummary, summarize
from experiments.store import SweepStore, open_store
from hinf_lmi.errors import ConfigError, HinfLmiError, VerificationError

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: Synthesis methods a sweep may request.
METHODS = ("lmi", "riccati")

#: Named base parameter sets of :class:`experiments.ehss.EHSSParams` (classmethod names).
PLANT_BASES = ("paper_calibrated", "alleyne_hedrick")

#: Columns of the result store and of ``results.csv``: (name, SQLite type).  One row per point and method.
ROW_COLUMNS: tuple[tuple[str, str], ...] = (
    ("point", "INTEGER"),            # flat grid index: i_bulk * n_leakage + i_leak
    ("method", "TEXT"),
    ("method_order", "INTEGER"),     # position of the method in the config (orders rows on export)
    ("i_bulk", "INTEGER"),
    ("i_leak", "INTEGER"),
    ("bulk_modulus", "REAL"),        # Pa
    ("leakage", "REAL"),             # Ctm, m^3/(s Pa)
    ("status", "TEXT"),              # design status ("ok" only when verified) or "error"
    ("error", "TEXT"),               # exception type and message for status "error"
    ("gamma_opt", "REAL"),
    ("gamma", "REAL"),               # verified closed-loop H-infinity norm of the redesigned loop
    ("stable", "INTEGER"),
    ("controller_order", "INTEGER"),
    ("max_controller_pole", "REAL"),  # rad/s
    ("synth_time_s", "REAL"),
    ("plant_dc_gain", "REAL"),       # F/u of the point's linearization at s = 0
    ("plant_max_pole", "REAL"),      # largest |pole| of the linearization, rad/s
    ("nominal_stable", "INTEGER"),   # nominal controller on this point's plant
    ("nominal_gm_db", "REAL"),
    ("nominal_pm_deg", "REAL"),
    ("nominal_peak_s", "REAL"),
    ("nominal_disk_margin", "REAL"),  # balanced disk margin alpha = 1/||S - 1/2||_inf
    ("nominal_bandwidth", "REAL"),   # closed-loop -3 dB bandwidth, rad/s
    ("nominal_error", "TEXT"),
    ("nl_iae", "REAL"),              # nonlinear step response of the nominal loop (experiments.simulate)
    ("nl_itae", "REAL"),
    ("nl_rms_error", "REAL"),
    ("nl_overshoot", "REAL"),
    ("nl_settling_time", "REAL"),
    ("nl_steady_state_error", "REAL"),
    ("nl_peak_u", "REAL"),
    ("nl_error", "TEXT"),
    ("point_time_s", "REAL"),        # wall time of the whole point evaluation
)
COLUMN_NAMES = tuple(name for name, _ in ROW_COLUMNS)

#: Default largest number of points per task handed to a worker.
MAX_CHUNK = 16


class SweepWorkerError(HinfLmiError, RuntimeError):
    """A worker process or the cluster failed (not a point: the computation could not go on)."""


# ======================================================================================================
# Configuration
# ======================================================================================================
@dataclass(frozen=True)
class SweepConfig:
    """A validated sweep configuration (build it with :func:`load_config` or :func:`parse_config`).

    Attributes
    ----------
    bulk_modulus : tuple of float
        Grid of effective bulk modulus βe, Pa.
    leakage : tuple of float
        Grid of total leakage coefficient Ctm, m³/(s·Pa).
    leakage_log, bulk_log : bool
        Whether the axis was given log-spaced (plots use a log axis).
    plant_base : str
        Name of the base parameter set (:data:`PLANT_BASES`); βe and Ctm replace its values.
    force : float or None
        Operating force of the linearization, N (None: the plant module's default).
    methods : tuple of str
        Synthesis methods to run at every point.
    weights_name : str
        ``"paper"``, ``"tuned"`` or ``"table"``.
    weights : tuple of (tuple, tuple) or None
        Resolved (num, den) coefficients of W1, W2, W3 (None for an absent W2/W3).
    backoff : float
        ``backoff`` passed to ``hinf_lmi.mixsyn``.
    nominal_method : str
        Method of the nominal controller.
    nominal_controller, nonlinear : bool
        What to evaluate at each point besides the redesign.
    step_amplitude, t_final : float
        Nonlinear step reference: amplitude (N) above the operating force, and duration (s).
    source : str
        Where the configuration came from (not part of the hash).
    """

    bulk_modulus: tuple[float, ...]
    leakage: tuple[float, ...]
    bulk_log: bool = False
    leakage_log: bool = False
    plant_base: str = "paper_calibrated"
    force: float | None = None
    methods: tuple[str, ...] = METHODS
    weights_name: str = "paper"
    weights: tuple[Any, Any, Any] = ()
    backoff: float = 1.01
    nominal_method: str = "lmi"
    nominal_controller: bool = True
    nonlinear: bool = False
    step_amplitude: float = 1000.0
    t_final: float = 1.0
    source: str = field(default="", compare=False)

    @property
    def shape(self) -> tuple[int, int]:
        """(number of bulk-modulus values, number of leakage values)."""
        return len(self.bulk_modulus), len(self.leakage)

    @property
    def n_points(self) -> int:
        """Number of grid points."""
        return len(self.bulk_modulus) * len(self.leakage)

    def canonical(self) -> dict[str, Any]:
        """Everything that determines the results, as a JSON-able dict (floats exact via ``repr``)."""
        d = dataclasses.asdict(self)
        d.pop("source")
        d["schema"] = 1
        return d

    @cached_property
    def text(self) -> str:
        """Canonical JSON text of :meth:`canonical` (stored in the sweep store)."""
        return json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))

    @cached_property
    def hash(self) -> str:
        """SHA-256 (first 16 hex digits) of :attr:`text`; a resume must match it."""
        return hashlib.sha256(self.text.encode()).hexdigest()[:16]

    def weight_tfs(self) -> tuple[control.TransferFunction | None, ...]:
        """Return W1, W2, W3 as transfer functions (None for an absent weight)."""
        return tuple(None if w is None else control.tf(list(w[0]), list(w[1])) for w in self.weights)


_SECTIONS = {
    "grid": {"bulk_modulus", "leakage"},
    "plant": {"base", "force"},
    "design": {"methods", "weights", "backoff", "nominal_method"},
    "evaluate": {"nominal_controller", "nonlinear", "step_amplitude", "t_final"},
}


def _check_keys(table: Mapping[str, Any], allowed: Iterable[str], where: str) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ConfigError(
            f"{where}: unknown key{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}; "
            f"allowed: {', '.join(sorted(allowed))}"
        )


def _number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{key} must be a finite number, got {value!r}")
    return float(value)


def _flag(value: Any, key: str) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"{key} must be true or false, got {value!r}")
    return value


def _axis(spec: Any, key: str, *, allow_zero: bool) -> tuple[tuple[float, ...], bool]:
    """Parse a grid axis: a number, a list of numbers, or {start, stop, num, log}."""
    log = False
    if isinstance(spec, Mapping):
        _check_keys(spec, {"start", "stop", "num", "log"}, key)
        missing = sorted({"start", "stop", "num"} - set(spec))
        if missing:
            raise ConfigError(f"{key}: missing {', '.join(missing)} (a range needs start, stop and num)")
        start, stop = _number(spec["start"], f"{key}.start"), _number(spec["stop"], f"{key}.stop")
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise ConfigError(f"{key}.num must be a positive integer, got {num!r}")
        log = _flag(spec.get("log", False), f"{key}.log")
        if log and (start <= 0 or stop <= 0):
            raise ConfigError(f"{key}: a log-spaced range needs start > 0 and stop > 0")
        values = np.geomspace(start, stop, num) if log else np.linspace(start, stop, num)
        if num == 1:
            values = np.array([start])
    elif isinstance(spec, list):
        if not spec:
            raise ConfigError(f"{key}: the list of values is empty")
        values = np.array([_number(v, f"{key}[{i}]") for i, v in enumerate(spec)])
    else:
        values = np.array([_number(spec, key)])
    bad = values[(values < 0) | ((values == 0) & (not allow_zero))]
    if bad.size:
        raise ConfigError(f"{key}: value {bad[0]:g} is nonphysical (must be {'>= 0' if allow_zero else '> 0'})")
    if len(set(values.tolist())) != values.size:
        raise ConfigError(f"{key}: the grid repeats a value")
    return tuple(float(v) for v in np.sort(values)), log  # ascending: grid indices follow the values


def _weights_from_table(table: Mapping[str, Any], key: str) -> tuple[Any, Any, Any]:
    _check_keys(table, {"W1", "W2", "W3"}, key)
    if "W1" not in table:
        raise ConfigError(f"{key}: W1 is required")
    out = []
    for name in ("W1", "W2", "W3"):
        spec = table.get(name)
        where = f"{key}.{name}"
        if spec is None:
            out.append(None)
            continue
        if isinstance(spec, (int, float)) and not isinstance(spec, bool):
            spec = {"num": [spec], "den": [1.0]}
        if not isinstance(spec, Mapping):
            raise ConfigError(f"{where} must be a number or a table {{num = [...], den = [...]}}")
        _check_keys(spec, {"num", "den"}, where)
        coeffs = []
        for part in ("num", "den"):
            v = spec.get(part)
            if not isinstance(v, list) or not v:
                raise ConfigError(f"{where}.{part} must be a non-empty list of numbers")
            coeffs.append(tuple(_number(c, f"{where}.{part}[{i}]") for i, c in enumerate(v)))
        if coeffs[1][0] == 0:
            raise ConfigError(f"{where}.den: the leading coefficient is zero")
        out.append(tuple(coeffs))
    return tuple(out)


def _tf_coeffs(w: Any, where: str) -> Any:
    """(num, den) tuples of a SISO transfer function given as TF/StateSpace/number/None."""
    if w is None:
        return None
    if isinstance(w, (int, float)):
        return ((float(w),), (1.0,))
    try:
        tf = control.tf(w) if not isinstance(w, control.TransferFunction) else w
        num, den = tf.num[0][0], tf.den[0][0]
    except Exception as exc:
        raise ConfigError(f"{where}: not a SISO transfer function ({exc})") from None
    return tuple(float(c) for c in np.atleast_1d(num)), tuple(float(c) for c in np.atleast_1d(den))


def _named_weights(name: str) -> tuple[Any, Any, Any]:
    """The weights ``experiments.designs.<name>_weights()`` ("paper": the seed paper's §4.4, "tuned")."""
    try:
        fn = getattr(importlib.import_module("experiments.designs"), f"{name}_weights")
    except (ImportError, AttributeError) as exc:
        raise ConfigError(
            f"design.weights = \"{name}\" needs experiments.designs.{name}_weights(), which is not available "
            f"({exc}); give a table of W1/W2/W3 instead"
        ) from None
    w = fn()
    if isinstance(w, Mapping):
        w = (w.get("W1"), w.get("W2"), w.get("W3"))
    elif not isinstance(w, (tuple, list)):  # an object with attributes
        w = (getattr(w, "W1", None), getattr(w, "W2", None), getattr(w, "W3", None))
    if len(w) != 3 or w[0] is None:
        raise ConfigError(f"experiments.designs.{name}_weights() must return W1, W2, W3 (W1 not None)")
    return tuple(_tf_coeffs(x, f"{name} weight W{i + 1}") for i, x in enumerate(w))


def parse_config(data: Mapping[str, Any], source: str = "<dict>") -> SweepConfig:
    """Validate a configuration dict (the parsed TOML) and build a :class:`SweepConfig`.

    Parameters
    ----------
    data : mapping
        Sections ``grid`` (required), ``plant``, ``design``, ``evaluate``; see
        ``experiments/configs/bulk_leakage.toml``.
    source : str
        Where it came from, for messages.

    Returns
    -------
    SweepConfig

    Raises
    ------
    ConfigError
        Naming the key for an unknown key, a missing required key or a bad value.
    """
    _check_keys(data, _SECTIONS, f"{source}: top level")
    for sec, value in data.items():
        if not isinstance(value, Mapping):
            raise ConfigError(f"{source}: [{sec}] must be a table")
        _check_keys(value, _SECTIONS[sec], f"{source}: [{sec}]")
    grid = data.get("grid", {})
    if not grid:
        raise ConfigError(f"{source}: [grid] must give bulk_modulus and/or leakage")
    plant, design, ev = data.get("plant", {}), data.get("design", {}), data.get("evaluate", {})

    base = plant.get("base", "paper_calibrated")
    if base not in PLANT_BASES:
        raise ConfigError(f"plant.base must be one of {', '.join(PLANT_BASES)}, got {base!r}")
    if "bulk_modulus" in grid:
        bulk, bulk_log = _axis(grid["bulk_modulus"], "grid.bulk_modulus", allow_zero=False)
    else:  # the axis stays at the base value
        bulk, bulk_log = (float(_base_params(base).beta_e),), False
    if "leakage" in grid:
        leak, leak_log = _axis(grid["leakage"], "grid.leakage", allow_zero=True)
    else:
        leak, leak_log = (float(_base_params(base).Ctm),), False
    force = _number(plant["force"], "plant.force") if "force" in plant else None

    methods = design.get("methods", list(METHODS))
    if not isinstance(methods, list) or not methods:
        raise ConfigError(f"design.methods must be a non-empty list drawn from {list(METHODS)}")
    for m in methods:
        if m not in METHODS:
            raise ConfigError(f"design.methods: unknown method {m!r}; choose from {list(METHODS)}")
    if len(set(methods)) != len(methods):
        raise ConfigError("design.methods lists a method twice")
    nominal_method = design.get("nominal_method", methods[0])
    if nominal_method not in METHODS:
        raise ConfigError(f"design.nominal_method must be one of {list(METHODS)}, got {nominal_method!r}")
    backoff = _number(design.get("backoff", 1.01), "design.backoff")
    if not 1.0 < backoff <= 2.0:
        raise ConfigError(f"design.backoff must lie in (1, 2] (1.01 = 1 % above the optimum; the optimum itself "
                          f"is not attained), got {backoff}")

    wspec = design.get("weights", "paper")
    if wspec in ("paper", "tuned"):
        wname, weights = wspec, _named_weights(wspec)
    elif isinstance(wspec, Mapping):
        wname, weights = "table", _weights_from_table(wspec, "design.weights")
    else:
        raise ConfigError(
            f"design.weights must be \"paper\", \"tuned\" or a table of W1/W2/W3, got {wspec!r}"
        )

    nominal = _flag(ev.get("nominal_controller", True), "evaluate.nominal_controller")
    nonlinear = _flag(ev.get("nonlinear", False), "evaluate.nonlinear")
    if nonlinear and not nominal:
        raise ConfigError(
            "evaluate.nonlinear simulates the nominal controller: set evaluate.nominal_controller = true"
        )
    step = _number(ev.get("step_amplitude", 1000.0), "evaluate.step_amplitude")
    t_final = _number(ev.get("t_final", 1.0), "evaluate.t_final")
    if step == 0:
        raise ConfigError("evaluate.step_amplitude must be nonzero (N)")
    if t_final <= 0:
        raise ConfigError(f"evaluate.t_final must be > 0 (s), got {t_final}")

    return SweepConfig(
        bulk_modulus=bulk, leakage=leak, bulk_log=bulk_log, leakage_log=leak_log,
        plant_base=base, force=force, methods=tuple(methods), weights_name=wname, weights=weights,
        backoff=backoff, nominal_method=nominal_method, nominal_controller=nominal, nonlinear=nonlinear,
        step_amplitude=step, t_final=t_final, source=source,
    )


def load_config(path: str | os.PathLike) -> SweepConfig:
    """Read and validate a sweep configuration TOML file.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    SweepConfig

    Raises
    ------
    ConfigError
        If the file cannot be read, is not TOML, or has an unknown key or a bad value (named).
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read sweep configuration {path}: {exc.strerror or exc}") from None
    try:
        data = tomllib.loads(raw.decode())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    return parse_config(data, source=str(path))


# ======================================================================================================
# Point evaluation (runs in worker processes)
# ======================================================================================================
def grid_points(config: SweepConfig) -> list[dict[str, Any]]:
    """Return every grid point as a dict: ``point`` (flat index), ``i_bulk``, ``i_leak``, the two values.

    Parameters
    ----------
    config : SweepConfig

    Returns
    -------
    list of dict
        Ordered by flat index ``i_bulk * len(config.leakage) + i_leak``.
    """
    n_leak = len(config.leakage)
    return [
        {"point": i * n_leak + j, "i_bulk": i, "i_leak": j, "bulk_modulus": b, "leakage": c}
        for i, b in enumerate(config.bulk_modulus)
        for j, c in enumerate(config.leakage)
    ]


def _base_params(name: str):
    from experiments.ehss import EHSSParams

    return getattr(EHSSParams, name)()


@dataclass(frozen=True)
class SweepContext:
    """What every point of a sweep shares, computed once per process (:func:`sweep_context`).

    Attributes
    ----------
    base_params : experiments.ehss.EHSSParams
    weights : tuple
        W1, W2, W3 as transfer functions (None when absent).
    nominal_plant : control.StateSpace
        Linearization at the base parameters.
    nominal : hinf_lmi.HinfDesign or None
        The nominal design (None when the nominal controller is not evaluated).
    """

    base_params: Any
    weights: tuple
    nominal_plant: control.StateSpace
    nominal: Any


_CONTEXTS: dict[str, SweepContext] = {}


def _linearize(params: Any, force: float | None) -> control.StateSpace:
    from experiments.ehss import linearize, operating_point

    x_op, u_op = operating_point(params) if force is None else operating_point(params, force)
    return linearize(params, x_op, u_op)


def sweep_context(config: SweepConfig) -> SweepContext:
    """Return the shared context of a sweep, designing the nominal controller on first use in a process.

    Parameters
    ----------
    config : SweepConfig

    Returns
    -------
    SweepContext

    Raises
    ------
    VerificationError
        If the nominal design at the base parameters is not verified (status other than "ok").
    """
    ctx = _CONTEXTS.get(config.hash)
    if ctx is not None:
        return ctx
    from hinf_lmi import mixsyn

    base = _base_params(config.plant_base)
    weights = config.weight_tfs()
    G0 = _linearize(base, config.force)
    nominal = None
    if config.nominal_controller:
        nominal = mixsyn(G0, *weights, method=config.nominal_method, backoff=config.backoff)
        if nominal.status != "ok":
            raise VerificationError(
                f"the nominal design ({config.nominal_method}, {config.weights_name} weights, base parameters "
                f"{config.plant_base}) is not verified: status {nominal.status!r}; choose other weights or "
                "another design.nominal_method"
            )
        if config.nonlinear:  # compiles the simulation kernel once, before workers fork, and checks it runs
            try:
                _step_simulation(base, nominal.K, config)
            except HinfLmiError as exc:
                raise type(exc)(
                    f"the nonlinear step simulation of the nominal loop fails at the base parameters ({exc}); "
                    "change evaluate.step_amplitude or evaluate.t_final"
                ) from None
    ctx = SweepContext(base_params=base, weights=weights, nominal_plant=G0, nominal=nominal)
    _CONTEXTS[config.hash] = ctx
    return ctx


def _err(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def _nominal_columns(G: control.StateSpace, params: Any, ctx: SweepContext, config: SweepConfig) -> dict:
    """Robustness of the nominal controller on the point's plant (+ nonlinear step when asked)."""
    from hinf_lmi import margins

    out: dict[str, Any] = {}
    if ctx.nominal is None:
        return out
    try:
        m = margins(G, ctx.nominal.K)
        out.update(nominal_stable=bool(m.stable), nominal_gm_db=float(m.gm_db),
                   nominal_pm_deg=float(m.pm_deg), nominal_peak_s=float(m.peak_S),
                   nominal_disk_margin=float(m.disk_margin), nominal_bandwidth=float(m.bandwidth))
    except Exception as exc:  # recorded, the point goes on
        out["nominal_error"] = _err(exc)
        return out
    if config.nonlinear:
        out.update(_nonlinear_columns(params, ctx, config))
    return out


def _step_simulation(params: Any, controller: Any, config: SweepConfig) -> Any:
    """Nonlinear step response of the loop u = K (r - F) from rest (experiments.simulate)."""
    from experiments.simulate import Reference, simulate

    return simulate(params, controller, Reference("step", amplitude=config.step_amplitude), config.t_final)


def _nonlinear_columns(params: Any, ctx: SweepContext, config: SweepConfig) -> dict:
    try:
        met = _step_simulation(params, ctx.nominal.K, config).metrics
    except Exception as exc:
        return {"nl_error": _err(exc)}
    return {
        "nl_iae": met.iae, "nl_itae": met.itae, "nl_rms_error": met.rms_error, "nl_overshoot": met.overshoot,
        "nl_settling_time": met.settling_time, "nl_steady_state_error": met.steady_state_error,
        "nl_peak_u": met.peak_u,
    }


def evaluate_point(point: Mapping[str, Any], config: SweepConfig) -> list[dict[str, Any]]:
    """Evaluate one grid point: one row per method (see :data:`ROW_COLUMNS`).

    Pure (its result depends only on its arguments) and importable by worker processes.  Nothing raises out
    of it for a point: a point whose linearization fails gets ``status="error"`` in every row, a method whose
    design raises gets ``status="error"`` in its row, a failing nominal evaluation fills ``nominal_error``
    (``nl_error`` for the simulation); the message is ``"ExceptionType: message"``.

    Parameters
    ----------
    point : mapping
        One element of :func:`grid_points`.
    config : SweepConfig

    Returns
    -------
    list of dict
        One row per method of ``config.methods``, in that order.
    """
    from hinf_lmi import mixsyn

    t0 = time.perf_counter()
    ctx = sweep_context(config)
    base = {k: point[k] for k in ("point", "i_bulk", "i_leak", "bulk_modulus", "leakage")}
    rows = [dict(base, method=m, method_order=i) for i, m in enumerate(config.methods)]
    try:
        params = dataclasses.replace(ctx.base_params, beta_e=float(point["bulk_modulus"]),
                                     Ctm=float(point["leakage"]))
        G = _linearize(params, config.force)
        poles = np.linalg.eigvals(G.A) if G.nstates else np.zeros(0)
        plant = {"plant_dc_gain": float(np.real(G.dcgain())),
                 "plant_max_pole": float(np.max(np.abs(poles))) if poles.size else 0.0}
    except Exception as exc:
        for r in rows:
            r.update(status="error", error=_err(exc), point_time_s=time.perf_counter() - t0)
        return rows
    nominal = _nominal_columns(G, params, ctx, config)
    for r in rows:
        t1 = time.perf_counter()
        try:
            d = mixsyn(G, *ctx.weights, method=r["method"], backoff=config.backoff)
            r.update(status=str(d.status), gamma_opt=float(d.gamma_opt), gamma=float(d.gamma),
                     stable=bool(d.stable), controller_order=int(d.controller_order),
                     max_controller_pole=float(d.max_controller_pole),
                     synth_time_s=float(d.timings["total"]))
        except Exception as exc:
            r.update(status="error", error=_err(exc), synth_time_s=time.perf_counter() - t1)
        r.update(plant, **nominal)
    t = time.perf_counter() - t0
    for r in rows:
        r["point_time_s"] = t
    return rows


def evaluate_chunk(points: Sequence[Mapping[str, Any]], config: SweepConfig) -> list[list[dict[str, Any]]]:
    """Evaluate several points in one task (amortizes task overhead); see :func:`evaluate_point`."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=FutureWarning, module="control")
        return [evaluate_point(p, config) for p in points]


# ======================================================================================================
# Execution
# ======================================================================================================
@dataclass(frozen=True)
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes
    ----------
    points_total : int
        Grid points.
    points_done : int
        Points in the store at the end (earlier runs included).
    points_failed : int
        Stored points where something raised (a row with status "error", or a nominal/nonlinear error).
    points_computed : int
        Points computed by this run.
    wall_time_s : float
        Wall time of this run (context, computation, storing and export).
    points_per_s : float
        ``points_computed / wall_time_s``.
    out_dir : str
    files : dict of str to str
        Exported files by kind (``store``, ``csv``, ``parquet``, ``summary``, ``heatmap_*``).
    """

    points_total: int
    points_done: int
    points_failed: int
    points_computed: int
    wall_time_s: float
    points_per_s: float
    out_dir: str
    files: dict[str, str] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The ``--json`` line."""
        return dataclasses.asdict(self)


def point_failed(rows: Iterable[Mapping[str, Any]]) -> bool:
    """Whether a point's rows record an exception (status "error", a nominal or a nonlinear error)."""
    return any(r.get("status") == "error" or r.get("nominal_error") or r.get("nl_error") for r in rows)


def _chunks(points: list, size: int) -> list[list]:
    return [points[i:i + size] for i in range(0, len(points), size)]


def _auto_chunk(n_points: int, n_workers: int) -> int:
    # about 4 tasks per worker for load balance, at most MAX_CHUNK points (progress, kill -9 loses <= a task)
    return max(1, min(MAX_CHUNK, math.ceil(n_points / (4 * max(n_workers, 1)))))


#: Entry points (setter, getter) of the thread count of an OpenBLAS build: plain, scipy-openblas, 64-bit.
_OPENBLAS_API = (
    ("openblas_set_num_threads", "openblas_get_num_threads"),
    ("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
    ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
)


def limit_blas_threads(n: int = 1) -> dict[str, int]:
    """Set every OpenBLAS loaded in this process to ``n`` threads; return the previous count of each.

    Sweep matrices are tiny (a few states), so BLAS threads never pay off, and with one worker process per
    core OpenBLAS's spinning threads oversubscribe the machine: measured here, a 100-point sweep on 2 workers
    took 0.8 s with single-threaded BLAS and from 2.5 to 28 s without.  numpy, scipy, slycot and scs each
    bundle their own OpenBLAS, so every one mapped into the process is set (Linux: found in /proc/self/maps;
    elsewhere this does nothing — set ``OPENBLAS_NUM_THREADS=1`` in the environment instead).

    Parameters
    ----------
    n : int
        Threads per library.  ``{path: count}`` as returned restores the previous state via
        :func:`restore_blas_threads`.

    Returns
    -------
    dict of str to int
        Previous thread count of each library set, by path.
    """
    import ctypes

    try:
        with open("/proc/self/maps") as fh:
            paths = {line.split()[-1] for line in fh if "openblas" in line.rsplit("/", 1)[-1].lower()}
    except OSError:
        return {}
    previous: dict[str, int] = {}
    for path in sorted(paths):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for set_name, get_name in _OPENBLAS_API:
            setter, getter = getattr(lib, set_name, None), getattr(lib, get_name, None)
            if setter is not None and getter is not None:
                previous[path] = int(getter())
                setter(ctypes.c_int(n))
                break
    return previous


def restore_blas_threads(previous: Mapping[str, int]) -> None:
    """Undo :func:`limit_blas_threads` (give it the dict it returned)."""
    import ctypes

    for path, count in previous.items():
        lib = ctypes.CDLL(path)
        for set_name, _ in _OPENBLAS_API:
            setter = getattr(lib, set_name, None)
            if setter is not None:
                setter(ctypes.c_int(count))
                break


def _worker_init(parent_pid: int) -> None:
    """Worker start-up: single-threaded BLAS (:func:`limit_blas_threads`), and exit as soon as the parent
    dies (a killed sweep must not leave orphans computing).

    A forked worker holds both ends of its task pipe, so it would never see the parent's end close; a daemon
    thread watches the parent's pid instead.
    """
    import threading

    limit_blas_threads(1)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(0.2)
        os._exit(1)

    threading.Thread(target=watch, name="sweep-parent-watch", daemon=True).start()


def _start_pool(workers: int) -> cf.ProcessPoolExecutor:
    """Start the local worker processes.

    Where the platform can ``fork``, workers are forked from this process after the nominal design: they
    start in milliseconds with every module imported and the sweep context (and the synthesis core's compiled
    problems) already built.  They are started *before* the store is opened, so that no worker inherits the
    store's connection or the directory lock.  Elsewhere they are spawned (fresh interpreters).
    """
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                                  initargs=(os.getpid(),))
    if ctx.get_start_method() == "fork":
        pool.submit(int).result()  # a fork pool launches all its workers at the first submit
    return pool


def _run_local(points, config, pool, n_workers, chunk_size, on_point):
    if pool is None:  # --workers 0: in this process, for debugging and profiling
        previous = limit_blas_threads(1)
        try:
            for p in points:  # stored one by one, as with a pool
                on_point(evaluate_chunk([p], config)[0])
        finally:
            restore_blas_threads(previous)
        return
    size = chunk_size or _auto_chunk(len(points), n_workers)
    futures = [pool.submit(evaluate_chunk, c, config) for c in _chunks(points, size)]
    try:
        for fut in cf.as_completed(futures):
            for rows in fut.result():
                on_point(rows)
    except cf.process.BrokenProcessPool as exc:
        raise SweepWorkerError(
            f"a worker process died ({exc}); the finished points are stored: run again with --resume"
        ) from None
    finally:
        for f in futures:
            f.cancel()


def _connect_dask(address: str):
    """Connect to a ``dask.distributed`` scheduler (before the store is opened: a bad address leaves no trace)."""
    try:
        from distributed import Client
    except ImportError:
        raise ConfigError(
            "--scheduler needs dask.distributed; install it with: pip install 'hinf-lmi[cluster]'"
        ) from None
    try:
        return Client(address, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {exc}") from None


def _run_dask(points, config, client, chunk_size, on_point):
    from distributed import as_completed

    size = chunk_size or _auto_chunk(len(points), sum(client.nthreads().values()))
    futures = [client.submit(evaluate_chunk, c, config, pure=False) for c in _chunks(points, size)]
    try:
        for fut in as_completed(futures):
            try:
                results = fut.result()
            except Exception as exc:
                raise SweepWorkerError(
                    f"a Dask task failed ({_err(exc)}); the finished points are stored: run again with --resume"
                ) from None
            for rows in results:
                on_point(rows)
    finally:
        client.cancel(futures)


def run_sweep(
    config: SweepConfig,
    out_dir: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    chunk_size: int | None = None,
    progress: bool = True,
    export_files: bool = True,
) -> SweepResult:
    """Run (or resume) a sweep, storing each point as it finishes, then export the results.

    Parameters
    ----------
    config : SweepConfig
    out_dir : path-like
        Output directory (created); the store is ``out_dir/sweep.sqlite``.
    workers : int, optional
        Local worker processes (default: all cores; 0 runs in this process).  Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a ``dask.distributed`` scheduler (``tcp://host:port``); the points run there.
    resume : bool
        Continue the sweep stored in ``out_dir`` (same configuration only), computing the missing points.
    chunk_size : int, optional
        Points per task (default: about four tasks per worker, at most :data:`MAX_CHUNK`).
    progress : bool
        Show a progress bar on stderr.
    export_files : bool
        Export CSV/Parquet, heatmaps and ``summary.md`` at the end.

    Returns
    -------
    SweepResult

    Raises
    ------
    ConfigError
        Bad options, an existing sweep without ``resume``, a resume with a different configuration.
    VerificationError
        The nominal design is not verified.
    SweepWorkerError
        A worker process or the cluster failed; finished points are stored.
    """
    t_start = time.perf_counter()
    if workers is not None and workers < 0:
        raise ConfigError(f"--workers must be >= 0, got {workers}")
    if chunk_size is not None and chunk_size < 1:
        raise ConfigError(f"--chunk-size must be >= 1, got {chunk_size}")
    n_workers = _default_workers() if workers is None else workers
    # more processes than points only costs start-up time (100000 workers never started a 4-point grid)
    n_workers = min(n_workers, config.n_points)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    store_path = out / "sweep.sqlite"
    # validates weights and plant, and designs the nominal controller, before anything is stored
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=FutureWarning, module="control")
        ctx = sweep_context(config)
    client = _connect_dask(scheduler) if scheduler else None
    pool = _start_pool(n_workers) if (client is None and n_workers > 0) else None
    try:
        with open_store(store_path, columns=ROW_COLUMNS, config_hash=config.hash, config_text=config.text,
                        resume=resume) as store:
            state, points_done, rows = _execute(store, config, ctx, pool, client, n_workers, chunk_size,
                                                progress, export_files)
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        if client is not None:
            client.close()
    files = {"store": str(store_path)}
    if export_files:
        files.update(export(rows, config, out, nominal=ctx.nominal))
    wall = time.perf_counter() - t_start
    return SweepResult(
        points_total=config.n_points, points_done=points_done, points_failed=state["failed"],
        points_computed=state["computed"], wall_time_s=wall,
        points_per_s=state["computed"] / wall if wall > 0 else 0.0, out_dir=str(out), files=files,
    )


def _default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _execute(store: SweepStore, config: SweepConfig, ctx: SweepContext, pool, client, n_workers: int,
             chunk_size: int | None, progress: bool, export_files: bool):
    """Compute the points missing from the store, writing each point as it arrives."""
    if ctx.nominal is not None and "nominal" not in store.meta():
        store.set_meta("nominal", json.dumps(_design_record(ctx.nominal)))
    done = store.completed_points()
    missing = [p for p in grid_points(config) if p["point"] not in done]
    failed_before = _count_failed(store)
    state = {"computed": 0, "failed": failed_before}
    bar = _progress_bar(config.n_points, len(done), failed_before, progress)

    def on_point(rows: list[dict[str, Any]]) -> None:
        if store.write_point(rows):
            state["computed"] += 1
            state["failed"] += point_failed(rows)
        if bar is not None:
            bar.update(1)
            bar.set_postfix(failed=state["failed"], refresh=False)

    try:
        if missing:
            if client is not None:
                _run_dask(missing, config, client, chunk_size, on_point)
            else:
                _run_local(missing, config, pool, n_workers, chunk_size, on_point)
    finally:
        if bar is not None:
            bar.close()
    points_done = len(store.completed_points())
    rows = store.rows() if export_files else []
    return state, points_done, rows


def _count_failed(store: SweepStore) -> int:
    by_point: dict[int, list[dict]] = {}
    for r in store.rows():
        by_point.setdefault(r["point"], []).append(r)
    return sum(point_failed(rs) for rs in by_point.values())


def _progress_bar(total: int, initial: int, failed: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    bar = tqdm(total=total, initial=initial, unit="pt", desc="sweep", file=sys.stderr, dynamic_ncols=True,
               smoothing=0.1)
    bar.set_postfix(failed=failed)
    return bar


def _design_record(d: Any) -> dict[str, Any]:
    K = d.K
    return {
        "method": d.method, "status": d.status, "gamma_opt": float(d.gamma_opt), "gamma": float(d.gamma),
        "controller_order": int(d.controller_order), "max_controller_pole": float(d.max_controller_pole),
        "controller": {k: np.asarray(getattr(K, k)).tolist() for k in ("A", "B", "C", "D")},
    }


# ======================================================================================================
# Export
# ======================================================================================================
#: Columns of ``results.csv`` (the store's, without the internal ordering column).
EXPORT_COLUMNS = tuple(c for c in COLUMN_NAMES if c != "method_order")


def export(rows: Sequence[Mapping[str, Any]], config: SweepConfig, out_dir: str | os.PathLike, *,
           nominal: Any = None) -> dict[str, str]:
    """Write ``results.csv`` (+ ``results.parquet`` if pyarrow is importable), heatmaps and ``summary.md``.

    Parameters
    ----------
    rows : sequence of mapping
        The stored rows (:meth:`experiments.store.SweepStore.rows`).
    config : SweepConfig
    out_dir : path-like
    nominal : hinf_lmi.HinfDesign, optional
        The nominal design, reported in the summary.

    Returns
    -------
    dict of str to str
        Paths written, by kind.
    """
    out = Path(out_dir)
    files = {"csv": str(write_csv(rows, out / "results.csv"))}
    parquet = write_parquet(rows, out / "results.parquet")
    if parquet is not None:
        files["parquet"] = str(parquet)
    for kind, path in write_heatmaps(rows, config, out).items():
        files[f"heatmap_{kind}"] = str(path)
    summary = summarize_sweep(rows, config)
    files["summary"] = str(write_summary(summary, config, out / "summary.md", nominal=nominal,
                                         heatmaps=[Path(p).name for k, p in files.items()
                                                   if k.startswith("heatmap_")]))
    return files


def write_csv(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """Write rows to CSV with :data:`EXPORT_COLUMNS` (missing values empty, floats exact)."""
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(EXPORT_COLUMNS)
        for r in rows:
            w.writerow(["" if r.get(c) is None else r.get(c) for c in EXPORT_COLUMNS])
    os.replace(tmp, path)
    return path


def write_parquet(rows: Sequence[Mapping[str, Any]], path: Path) -> Path | None:
    """Write rows to Parquet if pyarrow is importable; return the path, or None without pyarrow."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    types = {"INTEGER": pa.int64(), "REAL": pa.float64(), "TEXT": pa.string()}
    schema = pa.schema([(n, types[t]) for n, t in ROW_COLUMNS if n != "method_order"])
    table = pa.Table.from_pylist([{c: r.get(c) for c in EXPORT_COLUMNS} for r in rows], schema=schema)
    pq.write_table(table, path)
    return path


def _grid_array(rows: Iterable[Mapping[str, Any]], config: SweepConfig, value: Callable[[Mapping], float],
                method: str | None = None) -> np.ndarray:
    """Z[i_leak, i_bulk] of value(row) for the rows of one method (NaN where missing)."""
    Z = np.full((len(config.leakage), len(config.bulk_modulus)), np.nan)
    for r in rows:
        if method is not None and r["method"] != method:
            continue
        v = value(r)
        if v is not None:
            Z[r["i_leak"], r["i_bulk"]] = v
    return Z


def _ok_value(key: str) -> Callable[[Mapping], float | None]:
    return lambda r: r[key] if r["status"] == "ok" and r[key] is not None else None


def _edges(c: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around ascending grid values: midpoints (geometric on a log axis), half a step beyond."""
    c = np.log(c) if log else c
    if c.size == 1:
        half = 0.1 if log else 0.05 * (abs(c[0]) or 1.0)
        e = np.array([c[0] - half, c[0] + half])
    else:
        mid = 0.5 * (c[1:] + c[:-1])
        e = np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
    return np.exp(e) if log else e


def _plot_panel(fig, ax, config: SweepConfig, Z: np.ndarray, title: str, label: str, *, cmap="viridis",
                symmetric=False, log_color=False, marks: np.ndarray | None = None) -> None:
    x = np.asarray(config.bulk_modulus) / 1e9
    y = np.asarray(config.leakage)
    finite = np.isfinite(Z)
    kw: dict[str, Any] = {"cmap": cmap, "shading": "flat"}
    if symmetric and finite.any():
        vmax = float(np.max(np.abs(Z[finite]))) or 1.0
        kw.update(vmin=-vmax, vmax=vmax)
    elif log_color and finite.any() and np.min(Z[finite]) > 0 and np.max(Z[finite]) > 10 * np.min(Z[finite]):
        from matplotlib.colors import LogNorm

        kw["norm"] = LogNorm(vmin=float(np.min(Z[finite])), vmax=float(np.max(Z[finite])))
    mesh = ax.pcolormesh(_edges(x, config.bulk_log), _edges(y, config.leakage_log), np.ma.masked_invalid(Z),
                         **kw)
    ax.set_facecolor("0.85")  # missing / not ok points show grey
    fig.colorbar(mesh, ax=ax, label=label)
    if marks is not None and marks.any():
        jj, ii = np.nonzero(marks)
        ax.plot(x[ii], y[jj], "rx", ms=5, label="unstable")
        ax.legend(loc="upper right", fontsize=7)
    if config.leakage_log:
        ax.set_yscale("log")
    if config.bulk_log:
        ax.set_xscale("log")
    ax.set_xlabel("bulk modulus βe [GPa]")
    ax.set_ylabel("leakage Ctm [m³/(s·Pa)]")
    ax.set_title(title, fontsize=10)


def write_heatmaps(rows: Sequence[Mapping[str, Any]], config: SweepConfig, out_dir: Path) -> dict[str, Path]:
    """Write PNG heatmaps over the grid; return their paths by kind.

    Kinds: ``gamma_opt`` (one panel per method, status "ok" only), ``gamma_diff`` (relative LMI − Riccati
    γ_opt difference, both methods ok), ``nominal_pm`` (nominal controller's phase margin; unstable points
    crossed; grey where no crossover), ``nonlinear_error`` (RMS step-tracking error of the nominal loop).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out: dict[str, Path] = {}

    def save(fig, kind: str) -> None:
        path = out_dir / f"heatmap_{kind}.png"
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        out[kind] = path

    methods = list(config.methods)
    fig, axes = plt.subplots(1, len(methods), figsize=(5.2 * len(methods), 4.2), squeeze=False)
    for ax, m in zip(axes[0], methods):
        _plot_panel(fig, ax, config, _grid_array(rows, config, _ok_value("gamma_opt"), m),
                    f"γ_opt, {m} redesign at each point", "γ_opt", log_color=True)
    save(fig, "gamma_opt")

    if {"lmi", "riccati"} <= set(methods):
        g_l = _grid_array(rows, config, _ok_value("gamma_opt"), "lmi")
        g_r = _grid_array(rows, config, _ok_value("gamma_opt"), "riccati")
        fig, ax = plt.subplots(figsize=(5.8, 4.4))
        _plot_panel(fig, ax, config, (g_l - g_r) / g_r, "(γ_opt,LMI − γ_opt,Riccati) / γ_opt,Riccati",
                    "relative difference", cmap="RdBu_r", symmetric=True)
        save(fig, "gamma_diff")

    if config.nominal_controller:
        first = methods[0]
        pm = _grid_array(rows, config, lambda r: r["nominal_pm_deg"], first)
        pm[~np.isfinite(pm)] = np.nan
        unstable = _grid_array(rows, config, lambda r: None if r["nominal_stable"] is None
                               else float(not r["nominal_stable"]), first) == 1.0
        fig, ax = plt.subplots(figsize=(5.8, 4.4))
        _plot_panel(fig, ax, config, pm, "nominal controller: phase margin (grey: no crossover)",
                    "PM [deg]", marks=unstable)
        save(fig, "nominal_pm")

    if config.nonlinear:
        err = _grid_array(rows, config, lambda r: r["nl_rms_error"], methods[0])
        fig, ax = plt.subplots(figsize=(5.8, 4.4))
        _plot_panel(fig, ax, config, err / abs(config.step_amplitude),
                    "nominal loop, nonlinear step: RMS error / step", "relative RMS error", cmap="magma",
                    log_color=True)
        save(fig, "nonlinear_error")
    return out


@dataclass(frozen=True)
class SweepSummary:
    """Statistics of a stored sweep (:func:`summarize_sweep`).

    Attributes
    ----------
    points_total, points_done, points_failed : int
    status_counts : dict of str to dict of str to int
        Per method, how many points got each status.
    gamma_opt_range : dict of str to tuple of float
        Per method, (min, median, max) of γ_opt over "ok" points.
    median_synth_time_s : dict of str to float
    comparison : CompareSummary or None
        LMI versus Riccati over the grid points (both methods requested).
    nominal_stable : int
        Points where the nominal controller's closed loop is stable.
    nominal_pm_range : tuple of float
        (min, median, max) phase margin over points with a finite margin.
    nominal_no_crossover : int
        Points without a gain crossover (infinite phase margin).
    nonlinear_rms_range : tuple of float
        (min, median, max) nonlinear RMS tracking error (NaN if not computed).
    errors : tuple of str
        Up to 10 messages of failed points, with their coordinates.
    """

    points_total: int
    points_done: int
    points_failed: int
    status_counts: dict[str, dict[str, int]]
    gamma_opt_range: dict[str, tuple[float, float, float]]
    median_synth_time_s: dict[str, float]
    comparison: CompareSummary | None
    nominal_stable: int
    nominal_pm_range: tuple[float, float, float]
    nominal_no_crossover: int
    nonlinear_rms_range: tuple[float, float, float]
    errors: tuple[str, ...]


def _range(values: Sequence[float]) -> tuple[float, float, float]:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return (math.nan, math.nan, math.nan)
    return (float(v.min()), float(np.median(v)), float(v.max()))


def summarize_sweep(rows: Sequence[Mapping[str, Any]], config: SweepConfig) -> SweepSummary:
    """Summarize stored rows: statuses, γ ranges, LMI/Riccati agreement, nominal robustness, failures."""
    by_point: dict[int, list[Mapping[str, Any]]] = {}
    for r in rows:
        by_point.setdefault(r["point"], []).append(r)
    counts: dict[str, dict[str, int]] = {m: {} for m in config.methods}
    gam: dict[str, list[float]] = {m: [] for m in config.methods}
    times: dict[str, list[float]] = {m: [] for m in config.methods}
    for r in rows:
        m = r["method"]
        counts[m][r["status"]] = counts[m].get(r["status"], 0) + 1
        if r["status"] == "ok":
            gam[m].append(r["gamma_opt"])
        if r["synth_time_s"] is not None:
            times[m].append(r["synth_time_s"])
    comparison = None
    if {"lmi", "riccati"} <= set(config.methods):
        comparison = summarize(dict(r, name=r["point"]) for r in rows)
    first = [rs[0] for rs in by_point.values()]
    pms = [r["nominal_pm_deg"] for r in first if r["nominal_pm_deg"] is not None]
    errors = []
    for p, rs in sorted(by_point.items()):
        if point_failed(rs) and len(errors) < 10:
            msg = next(x for r in rs for x in (r["error"], r["nominal_error"], r["nl_error"]) if x)
            errors.append(f"point {p} (βe = {rs[0]['bulk_modulus']:.4g} Pa, Ctm = {rs[0]['leakage']:.4g}): {msg}")
    return SweepSummary(
        points_total=config.n_points,
        points_done=len(by_point),
        points_failed=sum(point_failed(rs) for rs in by_point.values()),
        status_counts=counts,
        gamma_opt_range={m: _range(v) for m, v in gam.items()},
        median_synth_time_s={m: float(np.median(v)) if v else math.nan for m, v in times.items()},
        comparison=comparison,
        nominal_stable=sum(bool(r["nominal_stable"]) for r in first),
        nominal_pm_range=_range(pms),
        nominal_no_crossover=sum(math.isinf(x) for x in pms),
        nonlinear_rms_range=_range([r["nl_rms_error"] for r in first]),
        errors=tuple(errors),
    )


def _fmt3(t: tuple[float, float, float], fmt: str = ".6g") -> str:
    return " / ".join(format(x, fmt) for x in t)


def write_summary(s: SweepSummary, config: SweepConfig, path: Path, *, nominal: Any = None,
                  heatmaps: Sequence[str] = ()) -> Path:
    """Write the readable ``summary.md`` of a sweep."""
    nb, nl = config.shape
    n_leak = len(config.leakage)

    def _where(point: str) -> str:
        i, j = divmod(int(point), n_leak)
        return f"{point}: βe = {config.bulk_modulus[i]:.4g} Pa, Ctm = {config.leakage[j]:.4g}"

    lines = [
        "# Sweep summary",
        "",
        f"- configuration: `{config.source or '<dict>'}` (hash `{config.hash}`)",
        f"- grid: {nb} bulk-modulus values × {nl} leakage values = {config.n_points} points; "
        f"βe {min(config.bulk_modulus):.4g}–{max(config.bulk_modulus):.4g} Pa, "
        f"Ctm {min(config.leakage):.4g}–{max(config.leakage):.4g} m³/(s·Pa); base `{config.plant_base}`",
        f"- design: methods {', '.join(config.methods)}; weights `{config.weights_name}`; "
        f"backoff {config.backoff}",
        f"- points done: {s.points_done} of {s.points_total}; points with an error: {s.points_failed}",
        "",
        "## Redesign at each point",
        "",
        "| method | statuses | γ_opt min / median / max (ok) | median synthesis time |",
        "| --- | --- | --- | --- |",
    ]
    for m in config.methods:
        st = ", ".join(f"{k}: {v}" for k, v in sorted(s.status_counts[m].items())) or "—"
        lines.append(f"| {m} | {st} | {_fmt3(s.gamma_opt_range[m])} | "
                     f"{1e3 * s.median_synth_time_s[m]:.2f} ms |")
    c = s.comparison
    if c is not None:
        lines += [
            "",
            "## LMI versus Riccati over the grid",
            "",
            f"- both verified (\"ok\") at {c.n_both_ok} of {c.n_problems} points",
            "- relative γ_opt difference |γ_LMI − γ_Riccati| / γ_Riccati: "
            f"median {c.median_rel_gamma_opt_diff:.3g}, max {c.max_rel_gamma_opt_diff:.3g}"
            + (f" (point {_where(c.worst_problem)})" if c.worst_problem else ""),
            f"- achieved γ, median relative difference: {c.median_rel_gamma_diff:.3g}; "
            f"LMI γ_opt lower at {c.lmi_below_riccati} points",
            "- not ok: " + "; ".join(f"{m} at {len(v)} points" for m, v in c.failures.items()),
            f"- speed: median LMI {1e3 * c.median_time_s['lmi']:.2f} ms, Riccati "
            f"{1e3 * c.median_time_s['riccati']:.2f} ms (ratio Riccati/LMI {c.speed_ratio:.2f})",
        ]
    if config.nominal_controller:
        lines += ["", "## Nominal controller on every point", ""]
        if nominal is not None:
            lines.append(f"- designed by {nominal.method} at the base parameters: γ_opt {nominal.gamma_opt:.6g}, "
                         f"achieved γ {nominal.gamma:.6g}, order {nominal.controller_order}")
        lines += [
            f"- closed loop stable at {s.nominal_stable} of {s.points_done} points",
            f"- phase margin min / median / max (finite): {_fmt3(s.nominal_pm_range, '.4g')} deg; "
            f"no gain crossover (infinite margin) at {s.nominal_no_crossover} points",
        ]
        if config.nonlinear:
            lines.append(f"- nonlinear step of {config.step_amplitude:g} N over {config.t_final:g} s: RMS error "
                         f"min / median / max {_fmt3(s.nonlinear_rms_range, '.4g')} N")
    if heatmaps:
        lines += ["", "## Heatmaps", ""] + [f"![{h}]({h})" for h in heatmaps]
    if s.errors:
        lines += ["", "## Failures (first 10)", ""] + [f"- {e}" for e in s.errors]
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, path)
    return path
