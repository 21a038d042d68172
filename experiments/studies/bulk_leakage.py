"""Parameter sweeps of the EHSS force loop over effective bulk modulus and leakage.

The bulk modulus βe and the total leakage coefficient Ctm enter the servo model of the seed paper through
α = 4βe·A/Vt and β = 4·Ctm·βe/Vt (paper Eq. 6; :mod:`experiments.models.ehss`).  At each point of a grid over
(βe, Ctm) the sweep linearizes the physical model at its operating point and

(a) redesigns the mixed-sensitivity H∞ controller (paper §4, z = [W1·e; W2·u; W3·y]) with each requested
    synthesis method (``hinf_lmi.mixsyn``, ``method="lmi"`` or ``"riccati"``), recording the verification
    status, γ_opt, the achieved γ, the controller order, its fastest pole and the synthesis time;
(b) evaluates the *nominal* controller — designed once at the base parameters — on the point's plant:
    closed-loop stability, gain and phase margins, peak |S|, and optionally nonlinear step-tracking metrics
    (:func:`experiments.simulation.closed_loop.simulate`).

The point evaluation :func:`evaluate_point` is a pure top-level function of picklable arguments, so a local
process pool and a ``dask.distributed`` cluster run the same code.  Results go, one transaction per point, into
the SQLite store of :mod:`experiments.sweeps.store`; ``resume=True`` computes only the missing points.  At the end the
store is exported (:func:`export`) to CSV (and Parquet when pyarrow is installed), heatmaps and ``summary.md``.

The configuration is a TOML file; see ``experiments/configs/bulk_leakage.toml`` for every key.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
import warnings
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control
import numpy as np

from experiments.jsonsafe import jsonable
from experiments.sweeps.config import ROW_COLUMNS, SweepConfig, base_params, grid_points, point_failed
from experiments.sweeps.engine import (
    TASK_TIMEOUT,
    connect_dask,
    default_workers,
    error_text,
    progress_bar,
    run_dask,
    run_local,
    start_pool,
)
from experiments.sweeps.export import export
from experiments.sweeps.store import SweepStore, check_store, open_store
from hinf_lmi.errors import ConfigError, HinfLmiError, OutputError, ParameterError, VerificationError

#: Largest magnitude of an entry of a point's linearized state matrix: beyond it products of two entries
#: overflow double precision and every design fails with a misleading message (the paper-calibrated plant
#: has entries up to 1e13 at βe = 2 GPa; βe = 1e300 Pa gives 5e303).
MAX_PLANT_ENTRY = 1e150


@dataclass(frozen=True)
class SweepContext:
    """What every point of a sweep shares, computed once per process (:func:`sweep_context`).

    Attributes
    ----------
    base_params : experiments.models.ehss.EHSSParams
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
    from experiments.models.ehss import linearize, operating_point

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

    base = base_params(config.plant_base)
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
    except Exception as exc:  # noqa: BLE001 - recorded, the point goes on
        out["nominal_error"] = error_text(exc)
        return out
    if config.nonlinear:
        out.update(_nonlinear_columns(params, ctx, config))
    return out


def _step_simulation(params: Any, controller: Any, config: SweepConfig) -> Any:
    """Nonlinear step response of the loop u = K (r - F) from rest (experiments.simulation.closed_loop)."""
    from experiments.simulation.closed_loop import Reference, simulate

    return simulate(params, controller, Reference("step", amplitude=config.step_amplitude), config.t_final)


def _nonlinear_columns(params: Any, ctx: SweepContext, config: SweepConfig) -> dict:
    try:
        met = _step_simulation(params, ctx.nominal.K, config).metrics
    except Exception as exc:  # noqa: BLE001 - any failure is recorded as the result
        return {"nl_error": error_text(exc)}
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
        entry = float(np.max(np.abs(G.A))) if G.nstates else 0.0
        if not entry <= MAX_PLANT_ENTRY:
            raise ParameterError(
                f"the linearization at bulk_modulus = {point['bulk_modulus']:g} Pa, leakage = "
                f"{point['leakage']:g} m^3/(s Pa) has state-matrix entries of {entry:.3g}, beyond floating-point "
                f"range (limit {MAX_PLANT_ENTRY:g}): the point is nonphysical, restrict the grid")
        poles = np.linalg.eigvals(G.A) if G.nstates else np.zeros(0)
        plant = {"plant_dc_gain": float(np.real(G.dcgain())),
                 "plant_max_pole": float(np.max(np.abs(poles))) if poles.size else 0.0}
    except Exception as exc:  # noqa: BLE001 - any failure is recorded as the result
        for r in rows:
            r.update(status="error", error=error_text(exc), point_time_s=time.perf_counter() - t0)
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
        except Exception as exc:  # noqa: BLE001 - any failure is recorded as the result
            r.update(status="error", error=error_text(exc), synth_time_s=time.perf_counter() - t1)
        r.update(plant, **nominal)
    t = time.perf_counter() - t0
    for r in rows:
        r["point_time_s"] = t
    return rows


def evaluate_chunk(points: Sequence[Mapping[str, Any]], config: SweepConfig) -> list[list[dict[str, Any]]]:
    """Evaluate several points in one task (amortizes task overhead); see :func:`evaluate_point`.

    Numerical warnings are silenced: every failure of a point is recorded in its rows, and a warning per
    failing point would bury the progress bar and the summary.
    """
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.filterwarnings("ignore", category=FutureWarning, module="control")
        warnings.filterwarnings("ignore", category=RuntimeWarning)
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
    first_error : str
        The first stored failure (point, method and message), "" when none.
    """

    points_total: int
    points_done: int
    points_failed: int
    points_computed: int
    wall_time_s: float
    points_per_s: float
    out_dir: str
    files: dict[str, str] = field(default_factory=dict)
    first_error: str = ""

    @property
    def all_failed(self) -> bool:
        """Whether every grid point is stored and every one of them failed."""
        return self.points_total > 0 and self.points_failed == self.points_done == self.points_total

    def to_json(self) -> dict[str, Any]:
        """The ``--json`` line."""
        return jsonable(dataclasses.asdict(self))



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
    task_timeout: float | None = None,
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
    task_timeout : float, optional
        Dask only: fail when no task finishes for this many seconds (default
        :data:`experiments.sweeps.engine.TASK_TIMEOUT`); the sweep also fails when the cluster has had no
        worker for :data:`experiments.sweeps.engine.NO_WORKER_TIMEOUT` seconds.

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
    if task_timeout is not None and not task_timeout > 0:
        raise ConfigError(f"--task-timeout must be > 0 s, got {task_timeout}")
    n_workers = default_workers() if workers is None else workers
    # more processes than points only costs start-up time (100000 workers never started a 4-point grid)
    n_workers = min(n_workers, config.n_points)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    store_path = out / "sweep.sqlite"
    # an existing, damaged or locked store is refused before the nominal design and the worker pool
    check_store(store_path, config_hash=config.hash, resume=resume)
    # validates weights and plant, and designs the nominal controller, before anything is stored
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=FutureWarning, module="control")
        ctx = sweep_context(config)
    client = connect_dask(scheduler) if scheduler else None
    pool = start_pool(n_workers) if (client is None and n_workers > 0) else None
    try:
        with open_store(store_path, columns=ROW_COLUMNS, config_hash=config.hash, config_text=config.text,
                        resume=resume) as store:
            state, points_done, rows = _execute(store, config, ctx, pool, client, n_workers, chunk_size,
                                                progress, export_files, task_timeout or TASK_TIMEOUT)
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        if client is not None:
            client.close()
    files = {"store": str(store_path)}
    if export_files:
        try:
            files.update(export(rows, config, out, nominal=ctx.nominal))
        except (OSError, zlib.error) as exc:
            name = getattr(exc, "filename", None) or out
            raise OutputError(f"cannot write the sweep's exports to {name} ({getattr(exc, 'strerror', None) or exc}); "
                              f"every point is stored in {store_path}: free disk space, then run again with "
                              "--resume to export") from None
    wall = time.perf_counter() - t_start
    return SweepResult(
        points_total=config.n_points, points_done=points_done, points_failed=state["failed"],
        points_computed=state["computed"], wall_time_s=wall,
        points_per_s=state["computed"] / wall if wall > 0 else 0.0, out_dir=str(out), files=files,
        first_error=state["first_error"],
    )



def _execute(store: SweepStore, config: SweepConfig, ctx: SweepContext, pool, client, n_workers: int,
             chunk_size: int | None, progress: bool, export_files: bool, task_timeout: float):
    """Compute the points missing from the store, writing each point as it arrives."""
    if ctx.nominal is not None and "nominal" not in store.meta():
        store.set_meta("nominal", json.dumps(jsonable(_design_record(ctx.nominal))))
    done = store.completed_points(config.methods)
    missing = [p for p in grid_points(config) if p["point"] not in done]
    failed_before = _count_failed(store, done)
    state = {"computed": 0, "failed": failed_before}
    bar = progress_bar(config.n_points, len(done), failed_before, progress)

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
                run_dask(evaluate_chunk, missing, config, client, chunk_size, on_point, task_timeout=task_timeout)
            else:
                run_local(evaluate_chunk, missing, config, pool, n_workers, chunk_size, on_point)
    finally:
        if bar is not None:
            bar.close()
    points_done = len(store.completed_points(config.methods))
    rows = store.rows()
    state["first_error"] = next((f"point {r['point']} ({r['method']}): "
                                 f"{r['error'] or r['nominal_error'] or r['nl_error']}"
                                 for r in rows if point_failed([r])), "")
    return state, points_done, rows if export_files else []


def _count_failed(store: SweepStore, done: set[int]) -> int:
    by_point: dict[int, list[dict]] = {}
    for r in (r for r in store.rows() if r["point"] in done):
        by_point.setdefault(r["point"], []).append(r)
    return sum(point_failed(rs) for rs in by_point.values())



def _design_record(d: Any) -> dict[str, Any]:
    K = d.K
    return {
        "method": d.method, "status": d.status, "gamma_opt": float(d.gamma_opt), "gamma": float(d.gamma),
        "controller_order": int(d.controller_order), "max_controller_pole": float(d.max_controller_pole),
        "controller": {k: np.asarray(getattr(K, k)).tolist() for k in ("A", "B", "C", "D")},
    }


