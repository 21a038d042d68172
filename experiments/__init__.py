"""The electro-hydraulic servo (EHSS) case study of the seed paper: model, simulation, sweeps, studies and the
``hinf-lmi`` command line.

Sub-packages: :mod:`experiments.models` (Eq. 6 model, the paper's Eq. 11 plant and weights, PID),
:mod:`experiments.simulation` (closed loop, reference signals, compiled kernels), :mod:`experiments.sweeps`
(configuration, execution, store, export), :mod:`experiments.studies` (bulk modulus × leakage, paper
reproduction, LMI versus Riccati) and :mod:`experiments.cli`.

The public names of the sub-packages are also attributes of this package (``experiments.EHSSParams``), and the
names of the former flat modules (``experiments.ehss``, ``experiments.simulate``, ...) resolve to the modules
that hold their code now.  Both are looked up on first use, so that importing :mod:`experiments` (as the
command line does before it sets up single-threaded BLAS) imports neither numpy nor numba.
"""

from __future__ import annotations

import importlib
from typing import Any

#: Public name -> module that defines it.
_EXPORTS = {
    "COLUMN_NAMES": "experiments.sweeps.config",
    "CONTROLLERS": "experiments.studies.reproduction",
    "CompareResult": "experiments.studies.lmi_vs_riccati",
    "CompareSummary": "experiments.studies.lmi_vs_riccati",
    "ControllerCase": "experiments.studies.reproduction",
    "DEFAULT_POINTS": "experiments.simulation.closed_loop",
    "DEFAULT_RTOL": "experiments.simulation.closed_loop",
    "Disturbance": "experiments.simulation.closed_loop",
    "EHSSParams": "experiments.models.ehss",
    "EXPORT_COLUMNS": "experiments.sweeps.export",
    "FIGURES": "experiments.studies.reproduction_report",
    "MAX_CHUNK": "experiments.sweeps.engine",
    "METHODS": "experiments.studies.lmi_vs_riccati",
    "MethodResult": "experiments.studies.lmi_vs_riccati",
    "Metrics": "experiments.simulation.closed_loop",
    "ORIFICE_TRANSITION": "experiments.models.ehss",
    "OperatingPoint": "experiments.models.ehss",
    "PAPER_ALPHA": "experiments.studies.reproduction",
    "PAPER_BETA": "experiments.studies.reproduction",
    "PAPER_GAMMA_CLAIM": "experiments.studies.reproduction",
    "PIDLoopMargins": "experiments.models.pid",
    "PIDResult": "experiments.models.pid",
    "PLANT_BASES": "experiments.sweeps.config",
    "PRESSURE_LIMIT_FACTOR": "experiments.simulation.closed_loop",
    "Problem": "experiments.studies.lmi_vs_riccati",
    "ROW_COLUMNS": "experiments.sweeps.config",
    "ReducedModel": "experiments.models.ehss",
    "Reference": "experiments.simulation.closed_loop",
    "ReproductionResult": "experiments.studies.reproduction",
    "SCHEMA_VERSION": "experiments.sweeps.store",
    "Scenario": "experiments.studies.reproduction",
    "SimulationResult": "experiments.simulation.closed_loop",
    "StoreLockedError": "experiments.sweeps.store",
    "SweepConfig": "experiments.sweeps.config",
    "SweepContext": "experiments.studies.bulk_leakage",
    "SweepResult": "experiments.studies.bulk_leakage",
    "SweepStore": "experiments.sweeps.store",
    "SweepSummary": "experiments.sweeps.export",
    "SweepWorkerError": "experiments.sweeps.engine",
    "TUNED_PARAMS": "experiments.models.paper",
    "auto_chunk": "experiments.sweeps.engine",
    "base_params": "experiments.sweeps.config",
    "chunks": "experiments.sweeps.engine",
    "compute_metrics": "experiments.simulation.closed_loop",
    "connect_dask": "experiments.sweeps.engine",
    "controller_statespace": "experiments.simulation.closed_loop",
    "default_workers": "experiments.sweeps.engine",
    "design_cases": "experiments.studies.reproduction",
    "design_one": "experiments.studies.lmi_vs_riccati",
    "error_text": "experiments.sweeps.engine",
    "evaluate_chunk": "experiments.studies.bulk_leakage",
    "evaluate_point": "experiments.studies.bulk_leakage",
    "export": "experiments.sweeps.export",
    "figure_names": "experiments.studies.reproduction_report",
    "flow_coefficients": "experiments.models.ehss",
    "flow_saturated": "experiments.models.ehss",
    "format_markdown": "experiments.studies.lmi_vs_riccati",
    "format_table": "experiments.studies.lmi_vs_riccati",
    "grid_points": "experiments.sweeps.config",
    "inconsistency_evidence": "experiments.studies.reproduction",
    "jacobian": "experiments.models.ehss",
    "limit_blas_threads": "experiments.sweeps.engine",
    "linearize": "experiments.models.ehss",
    "load_config": "experiments.sweeps.config",
    "load_problems": "experiments.studies.lmi_vs_riccati",
    "loop_margins": "experiments.models.pid",
    "make_figures": "experiments.studies.reproduction_report",
    "nonlinear_system": "experiments.models.ehss",
    "open_store": "experiments.sweeps.store",
    "operating_point": "experiments.models.ehss",
    "orifice_root": "experiments.models.ehss",
    "output": "experiments.models.ehss",
    "paper_plant_tf": "experiments.models.paper",
    "paper_weights": "experiments.models.paper",
    "parse_config": "experiments.sweeps.config",
    "pid_statespace": "experiments.models.pid",
    "point_failed": "experiments.sweeps.config",
    "problem_from_dict": "experiments.studies.lmi_vs_riccati",
    "progress_bar": "experiments.sweeps.engine",
    "psd_sqrt_factor": "experiments.models.ehss",
    "published_weights": "experiments.studies.reproduction",
    "read_problem_file": "experiments.studies.lmi_vs_riccati",
    "read_rows": "experiments.sweeps.store",
    "reduce_model": "experiments.models.ehss",
    "render_report": "experiments.studies.reproduction_report",
    "restore_blas_threads": "experiments.sweeps.engine",
    "rhs": "experiments.models.ehss",
    "run_dask": "experiments.sweeps.engine",
    "run_local": "experiments.sweeps.engine",
    "run_sweep": "experiments.studies.bulk_leakage",
    "scaled_realization": "experiments.models.ehss",
    "scenarios": "experiments.studies.reproduction",
    "section53_disturbance": "experiments.simulation.closed_loop",
    "simulate_reference": "experiments.simulation.reference",
    "start_pool": "experiments.sweeps.engine",
    "state_names": "experiments.models.ehss",
    "summarize": "experiments.studies.lmi_vs_riccati",
    "summarize_sweep": "experiments.sweeps.export",
    "sweep_context": "experiments.studies.bulk_leakage",
    "tune_pid": "experiments.models.pid",
    "tuned_params": "experiments.models.paper",
    "tuned_weights": "experiments.models.paper",
    "warm_up": "experiments.simulation.closed_loop",
    "write_csv": "experiments.sweeps.export",
    "write_figures": "experiments.studies.reproduction_report",
    "write_heatmaps": "experiments.sweeps.export",
    "write_parquet": "experiments.sweeps.export",
    "write_report": "experiments.studies.reproduction_report",
    "write_summary": "experiments.sweeps.export",
}

#: Former flat module -> the module holding its public API now (``experiments.sweep``'s configuration, engine
#: and export parts are in :mod:`experiments.sweeps`; the names it exported are attributes of this package).
_MODULES = {
    "ehss": "experiments.models.ehss",
    "designs": "experiments.models.paper",
    "pid": "experiments.models.pid",
    "simulate": "experiments.simulation.closed_loop",
    "reproduce": "experiments.studies.reproduction",
    "report": "experiments.studies.reproduction_report",
    "compare": "experiments.studies.lmi_vs_riccati",
    "sweep": "experiments.studies.bulk_leakage",
    "store": "experiments.sweeps.store",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _MODULES:
        return importlib.import_module(_MODULES[name])
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'experiments' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS) | set(_MODULES))
