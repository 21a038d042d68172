"""A Dask sweep whose worker dies with its nanny (``kill -9``) fails within a bounded time with one message,
and ``--resume`` then completes it exactly (every point and method once)."""

from __future__ import annotations

import logging
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from experiments.cli.sweep import NO_WORKER_TIMEOUT as CLI_NO_WORKER_TIMEOUT
from experiments.cli.sweep import TASK_TIMEOUT as CLI_TASK_TIMEOUT
from experiments.studies.bulk_leakage import run_sweep
from experiments.sweeps import engine
from experiments.sweeps.config import COLUMN_NAMES, load_config
from experiments.sweeps.engine import SweepWorkerError
from experiments.sweeps.store import read_rows

REPO = Path(__file__).resolve().parents[3]
SMALL = REPO / "experiments" / "configs" / "sweep_small.toml"
#: Seconds without any worker before the sweep gives up, in this test (the default is 20 s).
TEST_NO_WORKER_TIMEOUT = 3.0
#: Seconds without a finished task before the sweep gives up, in this test (the default is 300 s): the bound
#: that holds when the scheduler still lists the dead worker (it drops a silent one after its worker-ttl).
TEST_TASK_TIMEOUT = 8.0
#: Longest the failing sweep may take in this test: both bounds above plus the cluster's own delays.
MAX_FAILING_SWEEP_S = 25.0


def test_cli_defaults_match_the_engine():
    assert (CLI_TASK_TIMEOUT, CLI_NO_WORKER_TIMEOUT) == (engine.TASK_TIMEOUT, engine.NO_WORKER_TIMEOUT)


def _points_stored(store: Path) -> int:
    try:
        conn = sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=0.1)
        try:
            return int(conn.execute("SELECT COUNT(DISTINCT point) FROM results").fetchone()[0])
        finally:
            conn.close()
    except sqlite3.OperationalError:
        return 0


def test_dead_worker_fails_in_bounded_time_then_resume_completes(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed")
    monkeypatch.setattr(engine, "NO_WORKER_TIMEOUT", TEST_NO_WORKER_TIMEOUT)
    text = SMALL.read_text().replace("num = 3 }", "num = 6 }").replace("num = 3, log", "num = 6, log")
    cfg_path = tmp_path / "c.toml"
    cfg_path.write_text(text)
    config = load_config(cfg_path)
    out = tmp_path / "out"
    store = out / "sweep.sqlite"
    env = dict(os.environ, PYTHONPATH=str(REPO), OPENBLAS_NUM_THREADS="1")
    with distributed.LocalCluster(n_workers=0, processes=True, dashboard_address=":0",
                                  silence_logs=logging.CRITICAL) as cluster:
        # a separate `dask worker`: a nanny process with its worker process, as on a real cluster
        nanny = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", cluster.scheduler_address, "--nworkers", "1",
             "--nthreads", "1", "--no-dashboard"], env=env, cwd=REPO, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, start_new_session=True)
        killed = threading.Event()

        def kill_after_two_points() -> None:
            deadline = time.monotonic() + 60
            while _points_stored(store) < 2 and time.monotonic() < deadline:
                time.sleep(0.01)
            os.kill(nanny.pid, signal.SIGKILL)  # the nanny only: its worker process dies with it
            killed.set()

        try:
            with distributed.Client(cluster.scheduler_address) as client:
                client.wait_for_workers(1, timeout=30)
            watcher = threading.Thread(target=kill_after_two_points, daemon=True)
            watcher.start()
            outcome: dict = {}

            def sweep() -> None:
                try:
                    run_sweep(config, out, scheduler=cluster.scheduler_address, chunk_size=1, progress=False,
                              export_files=False, task_timeout=TEST_TASK_TIMEOUT)
                except BaseException as exc:  # noqa: BLE001 - handed to the test's thread
                    outcome["error"] = exc

            t0 = time.monotonic()
            runner = threading.Thread(target=sweep, daemon=True)  # a hang must fail the test, not stall the suite
            runner.start()
            runner.join(timeout=MAX_FAILING_SWEEP_S + 30)
            assert not runner.is_alive(), "the sweep did not end after its worker died"
            waited = time.monotonic() - t0
        finally:
            if nanny.poll() is None:
                os.killpg(nanny.pid, signal.SIGKILL)
            nanny.wait(timeout=30)
    assert killed.is_set(), "the worker was not killed in the middle of the sweep"
    exc = outcome.get("error")
    assert isinstance(exc, SweepWorkerError), repr(exc)
    message = str(exc)
    assert ("no worker for 3 s" in message or "no Dask task finished in 8 s" in message), message
    assert "--resume" in message and "\n" not in message
    assert waited < MAX_FAILING_SWEEP_S
    stored = {r[0] for r in read_rows(store)}
    assert 2 <= len(stored) < config.n_points
    # in this process: forking workers from a process that ran a Dask client risks a child stuck on a lock
    res = run_sweep(config, out, workers=0, resume=True, progress=False, export_files=False)
    assert (res.points_done, res.points_computed) == (config.n_points, config.n_points - len(stored))
    col = {c: i for i, c in enumerate(COLUMN_NAMES)}
    keys = [(r[col["point"]], r[col["method"]]) for r in read_rows(store)]
    assert len(keys) == len(set(keys)) == len(config.methods) * config.n_points
