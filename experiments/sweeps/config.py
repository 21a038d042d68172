"""Configuration of a bulk-modulus × leakage sweep: the TOML file, its validation and the grid.

The grid spans the effective bulk modulus βe and the total leakage coefficient Ctm, which enter the servo model
of the seed paper through α = 4βe·A/Vt and β = 4·Ctm·βe/Vt (paper Eq. 6; :mod:`experiments.models.ehss`).
The file format is documented key by key in ``experiments/configs/bulk_leakage.toml``; :data:`ROW_COLUMNS` is
the schema of one result row (one per point and method) shared by the store, the study and the export.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import control
import numpy as np

from hinf_lmi import method_names
from hinf_lmi.errors import ConfigError

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: Synthesis methods a sweep may request: every method of hinf_lmi's registry.
METHODS = method_names()

#: Named base parameter sets of :class:`experiments.models.ehss.EHSSParams` (classmethod names).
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
    ("nl_iae", "REAL"),              # nonlinear step response of the nominal loop (experiments.simulation.closed_loop)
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

#: Default largest number of grid points of one sweep (``[grid] max_points`` raises it).  The engine holds
#: every point and its rows in memory (about 300 bytes a point before the first is computed: 3e7 points took
#: 8.3 GB), and at about 0.1 s a point 1e5 points are already hours of computation.
MAX_SWEEP_POINTS = 100_000
#: Longest nonlinear step simulation of a point [s] (``evaluate.t_final``): the loop's time constants are
#: milliseconds and the integrator stops after 2e6 steps, so a longer horizon cannot finish.
MAX_T_FINAL = 1e4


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
    "grid": {"bulk_modulus", "leakage", "max_points"},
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


def _axis(spec: Any, key: str, *, allow_zero: bool, max_points: int) -> tuple[tuple[float, ...], bool]:
    """Parse a grid axis: a number, a list of numbers, or {start, stop, num, log} (num <= max_points)."""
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
        if num > max_points:
            raise ConfigError(f"{key}.num = {num} exceeds the limit of {max_points} points per sweep; "
                              "raise it with [grid] max_points = N in the configuration")
        log = _flag(spec.get("log", False), f"{key}.log")
        if log and (start <= 0 or stop <= 0):
            raise ConfigError(f"{key}: a log-spaced range needs start > 0 and stop > 0")
        values = np.geomspace(start, stop, num) if log else np.linspace(start, stop, num)
        if num == 1:
            values = np.array([start])
    elif isinstance(spec, list):
        if not spec:
            raise ConfigError(f"{key}: the list of values is empty")
        if len(spec) > max_points:
            raise ConfigError(f"{key}: {len(spec)} values exceed the limit of {max_points} points per sweep; "
                              "raise it with [grid] max_points = N in the configuration")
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
    except Exception as exc:  # noqa: BLE001 - any failure is recorded as the result
        raise ConfigError(f"{where}: not a SISO transfer function ({exc})") from None
    return tuple(float(c) for c in np.atleast_1d(num)), tuple(float(c) for c in np.atleast_1d(den))


def _named_weights(name: str) -> tuple[Any, Any, Any]:
    """The weights ``experiments.models.paper.<name>_weights()`` ("paper": the seed paper's §4.4, "tuned")."""
    try:
        fn = getattr(importlib.import_module("experiments.models.paper"), f"{name}_weights")
    except (ImportError, AttributeError) as exc:
        raise ConfigError(
            f"design.weights = \"{name}\" needs experiments.models.paper.{name}_weights(), which is not available "
            f"({exc}); give a table of W1/W2/W3 instead"
        ) from None
    w = fn()
    if isinstance(w, Mapping):
        w = (w.get("W1"), w.get("W2"), w.get("W3"))
    elif not isinstance(w, (tuple, list)):  # an object with attributes
        w = (getattr(w, "W1", None), getattr(w, "W2", None), getattr(w, "W3", None))
    if len(w) != 3 or w[0] is None:
        raise ConfigError(f"experiments.models.paper.{name}_weights() must return W1, W2, W3 (W1 not None)")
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
    if not isinstance(base, str) or base not in PLANT_BASES:
        raise ConfigError(f"plant.base must be one of {', '.join(PLANT_BASES)}, got {base!r}")
    max_points = grid.get("max_points", MAX_SWEEP_POINTS)
    if isinstance(max_points, bool) or not isinstance(max_points, int) or max_points < 1:
        raise ConfigError(f"grid.max_points must be a positive integer, got {max_points!r}")
    if "bulk_modulus" in grid:
        bulk, bulk_log = _axis(grid["bulk_modulus"], "grid.bulk_modulus", allow_zero=False,
                               max_points=max_points)
    else:  # the axis stays at the base value
        bulk, bulk_log = (float(base_params(base).beta_e),), False
    if "leakage" in grid:
        leak, leak_log = _axis(grid["leakage"], "grid.leakage", allow_zero=True, max_points=max_points)
    else:
        leak, leak_log = (float(base_params(base).Ctm),), False
    if len(bulk) * len(leak) > max_points:
        raise ConfigError(f"[grid]: {len(bulk)} x {len(leak)} = {len(bulk) * len(leak)} points exceed the limit of "
                          f"{max_points} points per sweep; raise it with [grid] max_points = N in the configuration")
    force = _number(plant["force"], "plant.force") if "force" in plant else None

    methods = design.get("methods", list(METHODS))
    if not isinstance(methods, list) or not methods:
        raise ConfigError(f"design.methods must be a non-empty list drawn from {list(METHODS)}")
    for m in methods:
        if not isinstance(m, str) or m not in METHODS:
            raise ConfigError(f"design.methods: unknown method {m!r}; choose from {list(METHODS)}")
    if len(set(methods)) != len(methods):
        raise ConfigError("design.methods lists a method twice")
    nominal_method = design.get("nominal_method", methods[0])
    if not isinstance(nominal_method, str) or nominal_method not in METHODS:
        raise ConfigError(f"design.nominal_method must be one of {list(METHODS)}, got {nominal_method!r}")
    backoff = _number(design.get("backoff", 1.01), "design.backoff")
    if not 1.0 < backoff <= 2.0:
        raise ConfigError(f"design.backoff must lie in (1, 2] (1.01 = 1 % above the optimum; the optimum itself "
                          f"is not attained), got {backoff}")

    wspec = design.get("weights", "paper")
    if isinstance(wspec, str) and wspec in ("paper", "tuned"):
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
    if not 0 < t_final <= MAX_T_FINAL:
        raise ConfigError(f"evaluate.t_final must lie in (0, {MAX_T_FINAL:g}] s, got {t_final:g}")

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


def base_params(name: str):
    """The named base parameter set (:data:`PLANT_BASES`) of :class:`experiments.models.ehss.EHSSParams`."""
    from experiments.models.ehss import EHSSParams

    return getattr(EHSSParams, name)()


def point_failed(rows: Iterable[Mapping[str, Any]]) -> bool:
    """Whether a point's rows record an exception (status "error", a nominal or a nonlinear error)."""
    return any(r.get("status") == "error" or r.get("nominal_error") or r.get("nl_error") for r in rows)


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


