"""Tests of experiments.studies.bulk_leakage: point evaluation, sweeps through the store (kill -9 and resume),
local versus Dask execution, the command line and the exported files."""

from __future__ import annotations

import csv
import dataclasses
import json
import logging
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from experiments.studies import bulk_leakage as sweep
from experiments.studies.bulk_leakage import evaluate_point, run_sweep
from experiments.sweeps.config import COLUMN_NAMES, load_config, parse_config
from experiments.sweeps.store import read_rows
from hinf_lmi.errors import ConfigError, ParameterError

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[3]
CONFIGS = REPO / "experiments" / "configs"
SMALL = CONFIGS / "sweep_small.toml"

#: Grid construction is plain floating-point arithmetic (linspace/geomspace).
GRID_RTOL = 1e-12
#: LMI versus Riccati gamma_opt at a point: both routes solve the same problem to the core's stated 1e-4 accuracy.
METHOD_GAMMA_RTOL = 1e-4
#: Achieved gamma of a delivered controller versus backoff x gamma_opt (synthesis core's verification bound).
ACHIEVED_RTOL = 1e-6
#: Same code and inputs in another process (Dask vs local pool): only BLAS summation order can differ.
RUN_GAMMA_RTOL = 1e-9
#: The same deterministic simulation repeated in one process.
SAME_PROCESS_RTOL = 1e-12
#: Margins recomputed with python-control: different algorithms (frequency crossings vs. our own).
MARGIN_RTOL = 1e-6


def _toml(text: str, tmp_path: Path, name: str = "c.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _small_data() -> dict:
    return tomllib.loads(SMALL.read_text())


# ---------------------------------------------------------------------------------------------------------
# point evaluation
# ---------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def small_config():
    return load_config(SMALL)


# ---------------------------------------------------------------------------------------------------------
# command line: full run, kill -9 and resume, Dask
# ---------------------------------------------------------------------------------------------------------
def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "experiments.cli", *args], check=False, capture_output=True, text=True,
                          cwd=REPO, timeout=300, **kw)


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    proc = _cli("sweep", "--config", str(SMALL), "--out", str(out), "--workers", "2", "--json")
    return out, proc


def _points_stored(store: Path) -> int:
    try:
        conn = sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=0.1)
        try:
            return int(conn.execute("SELECT COUNT(DISTINCT point) FROM results").fetchone()[0])
        finally:
            conn.close()
    except sqlite3.OperationalError:  # not created yet, or the tables are being created
        return 0


def test_evaluate_point_at_base_parameters(small_config):
    import control

    from hinf_lmi import hinf_norm

    cfg = small_config
    ctx = sweep.sweep_context(cfg)
    base = {"point": 0, "i_bulk": 0, "i_leak": 0, "bulk_modulus": ctx.base_params.beta_e,
            "leakage": ctx.base_params.Ctm}
    rows = evaluate_point(base, cfg)
    assert [r["method"] for r in rows] == list(cfg.methods)
    assert set().union(*rows) <= set(COLUMN_NAMES)
    for r in rows:
        assert r["status"] == "ok", r
        # the redesign at the base parameters is the nominal problem again
        assert math.isclose(r["gamma_opt"], ctx.nominal.gamma_opt, rel_tol=METHOD_GAMMA_RTOL)
        assert r["gamma"] <= cfg.backoff * r["gamma_opt"] * (1 + ACHIEVED_RTOL)
        assert r["synth_time_s"] > 0 and r["controller_order"] >= 1
    assert math.isclose(rows[0]["gamma_opt"], rows[1]["gamma_opt"], rel_tol=METHOD_GAMMA_RTOL)
    # nominal evaluation, checked independently with python-control
    G, K = ctx.nominal_plant, ctx.nominal.K
    S = control.feedback(control.ss([], [], [], [[1.0]]), G * K)
    assert rows[0]["nominal_stable"] is True
    assert math.isclose(rows[0]["nominal_peak_s"], control.linfnorm(S)[0], rel_tol=MARGIN_RTOL)
    assert math.isclose(rows[0]["nominal_peak_s"], hinf_norm(S)[0], rel_tol=MARGIN_RTOL)
    _gm, pm, *_ = control.stability_margins(G * K)
    if math.isinf(pm):
        assert math.isinf(rows[0]["nominal_pm_deg"])
    else:
        assert math.isclose(rows[0]["nominal_pm_deg"], pm, rel_tol=MARGIN_RTOL)
    assert math.isclose(rows[0]["plant_dc_gain"], float(np.real(G.dcgain())), rel_tol=GRID_RTOL)


def test_evaluate_point_records_errors(small_config):
    rows = evaluate_point({"point": 7, "i_bulk": 2, "i_leak": 1, "bulk_modulus": -1.0, "leakage": 1e-12},
                          small_config)
    assert [r["status"] for r in rows] == ["error", "error"]
    assert all("beta_e" in r["error"] and r.get("gamma_opt") is None for r in rows)


def test_sweep_goes_on_after_a_failing_point(tmp_path, monkeypatch, small_config):
    real = sweep._linearize

    def flaky(params, force):
        if params.beta_e == small_config.bulk_modulus[1] and params.Ctm == small_config.leakage[2]:
            raise ParameterError("injected failure at this point")
        return real(params, force)

    monkeypatch.setattr(sweep, "_linearize", flaky)
    res = run_sweep(small_config, tmp_path / "out", workers=0, progress=False)
    assert (res.points_total, res.points_done, res.points_failed, res.points_computed) == (9, 9, 1, 9)
    rows = read_rows(tmp_path / "out" / "sweep.sqlite")
    col = {c: i for i, c in enumerate(COLUMN_NAMES)}
    failed = {r[col["point"]] for r in rows if r[col["status"]] == "error"}
    assert failed == {1 * 3 + 2}
    assert all("injected failure" in r[col["error"]] for r in rows if r[col["status"]] == "error")
    assert sum(r[col["status"]] == "ok" for r in rows) == 16
    summary = (tmp_path / "out" / "summary.md").read_text()
    assert "points with an error: 1" in summary and "injected failure" in summary


def test_nonlinear_step_metrics_are_recorded(tmp_path):
    from experiments.simulation.closed_loop import Reference, simulate

    data = _small_data()
    data["grid"] = {"bulk_modulus": [0.5e9, 1.5e9], "leakage": 1e-12}  # a list and a single value
    data["design"]["methods"] = ["lmi"]
    data["evaluate"].update(nonlinear=True, step_amplitude=500.0, t_final=0.5)
    cfg = parse_config(data)
    assert cfg.shape == (2, 1)
    res = run_sweep(cfg, tmp_path / "nl", workers=0, progress=False)
    assert (res.points_done, res.points_failed) == (2, 0)
    ctx = sweep.sweep_context(cfg)
    col = {c: i for i, c in enumerate(COLUMN_NAMES)}
    rows = read_rows(tmp_path / "nl" / "sweep.sqlite")
    assert len(rows) == 2
    for r in rows:
        params = dataclasses.replace(ctx.base_params, beta_e=r[col["bulk_modulus"]], Ctm=r[col["leakage"]])
        met = simulate(params, ctx.nominal.K, Reference("step", amplitude=500.0), 0.5).metrics
        for c in ("iae", "itae", "rms_error", "steady_state_error", "peak_u"):
            assert math.isclose(r[col[f"nl_{c}"]], getattr(met, c), rel_tol=SAME_PROCESS_RTOL), c
        assert r[col["nl_error"]] is None
    png = tmp_path / "nl" / "heatmap_nonlinear_error.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "nonlinear step of 500 N" in (tmp_path / "nl" / "summary.md").read_text()


def test_cli_sweep_outputs(local_run, small_config):
    out, proc = local_run
    assert proc.returncode == 0, proc.stderr
    final = json.loads(proc.stdout.strip().splitlines()[-1])
    assert {"points_total", "points_done", "points_failed", "wall_time_s", "points_per_s"} <= set(final)
    assert (final["points_total"], final["points_done"], final["points_computed"]) == (9, 9, 9)
    assert final["points_per_s"] > 0 and final["wall_time_s"] > 0
    assert "9/9" in proc.stderr and "failed=" in proc.stderr  # the progress bar
    with open(out / "results.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 18
    required = {"bulk_modulus", "leakage", "method", "status", "gamma_opt", "gamma", "max_controller_pole",
                "synth_time_s", "nominal_stable", "nominal_gm_db", "nominal_pm_deg"}
    assert required <= set(table[0])
    pairs = {(float(r["bulk_modulus"]), float(r["leakage"]), r["method"]) for r in table}
    assert pairs == {(b, c, m) for b in small_config.bulk_modulus for c in small_config.leakage
                     for m in small_config.methods}
    assert all(r["status"] == "ok" for r in table)
    try:  # Parquet beside the CSV exactly when pyarrow is importable
        import pyarrow.parquet as pq
    except ImportError:
        assert not (out / "results.parquet").exists() and "parquet" not in final["files"]
    else:
        pt = pq.read_table(out / "results.parquet").to_pylist()
        assert [(r["method"], repr(r["gamma_opt"])) for r in pt] == [(r["method"], r["gamma_opt"]) for r in table]
    for kind in ("gamma_opt", "gamma_diff", "nominal_pm"):
        png = out / f"heatmap_{kind}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    summary = (out / "summary.md").read_text()
    assert "points done: 9 of 9" in summary and "LMI versus Riccati" in summary


def test_cli_refuses_existing_and_different_config(local_run, tmp_path, small_config):
    out, _ = local_run
    with pytest.raises(ConfigError, match="--resume"):
        run_sweep(small_config, out, workers=0, progress=False)
    other = _toml(SMALL.read_text().replace("num = 3 }", "num = 4 }", 1), tmp_path)
    proc = _cli("sweep", "--config", str(other), "--out", str(out), "--resume", "--workers", "0")
    assert proc.returncode == 2 and "different configuration" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_kill_9_then_resume_loses_and_duplicates_nothing(tmp_path):
    # 8 x 8 points, one point per task on one worker: long enough (> 1 s) to be caught in the middle
    text = SMALL.read_text().replace("num = 3 }", "num = 8 }").replace("num = 3, log", "num = 8, log")
    cfg_path = _toml(text, tmp_path)
    total = load_config(cfg_path).n_points
    out = tmp_path / "out"
    store = out / "sweep.sqlite"
    proc = subprocess.Popen(
        [sys.executable, "-m", "experiments.cli", "sweep", "--config", str(cfg_path), "--out", str(out),
         "--workers", "1", "--chunk-size", "1", "--no-progress"],
        cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while _points_stored(store) < 2:
            assert proc.poll() is None, f"sweep ended before it could be killed: {proc.stderr.read()}"
            assert time.monotonic() < deadline, "no point stored within 120 s"
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its worker, no clean-up of any kind
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    before = read_rows(store)
    col = {c: i for i, c in enumerate(COLUMN_NAMES)}
    points_before = {r[col["point"]] for r in before}
    assert 2 <= len(points_before) < total, "the kill must land in the middle of the sweep"
    assert len(before) == 2 * len(points_before)  # whole points only: every stored point has both rows
    with sqlite3.connect(store) as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"

    res = _cli("sweep", "--config", str(cfg_path), "--out", str(out), "--resume", "--workers", "2", "--json",
               "--no-progress")
    assert res.returncode == 0, res.stderr
    final = json.loads(res.stdout.strip().splitlines()[-1])
    assert final["points_computed"] == total - len(points_before) and final["points_done"] == total
    after = read_rows(store)
    keys = [(r[col["point"]], r[col["method"]]) for r in after]
    assert len(keys) == len(set(keys)) == 2 * total  # every point and method exactly once
    assert {k[0] for k in keys} == set(range(total))
    after_by_key = {(r[col["point"]], r[col["method"]]): r for r in after}
    for r in before:  # earlier rows untouched, value for value
        assert after_by_key[(r[col["point"]], r[col["method"]])] == r


def test_dask_cluster_matches_local_run(local_run, tmp_path, small_config):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed")
    out_local, proc = local_run
    assert proc.returncode == 0, proc.stderr
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=logging.ERROR) as cluster:
        res = run_sweep(small_config, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False,
                        export_files=False)
    assert (res.points_done, res.points_computed, res.points_failed) == (9, 9, 0)
    col = {c: i for i, c in enumerate(COLUMN_NAMES)}
    local = {(r[col["point"]], r[col["method"]]): r for r in read_rows(out_local / "sweep.sqlite")}
    remote = {(r[col["point"]], r[col["method"]]): r for r in read_rows(tmp_path / "dask" / "sweep.sqlite")}
    assert local.keys() == remote.keys() and len(local) == 18
    for key, a in local.items():
        b = remote[key]
        for c in ("status", "i_bulk", "i_leak", "bulk_modulus", "leakage", "stable", "controller_order",
                  "nominal_stable"):
            assert a[col[c]] == b[col[c]], (key, c)
        for c in ("gamma_opt", "gamma", "nominal_peak_s", "nominal_gm_db", "nominal_pm_deg"):
            x, y = a[col[c]], b[col[c]]
            assert (x == y) or math.isclose(x, y, rel_tol=RUN_GAMMA_RTOL), (key, c, x, y)
