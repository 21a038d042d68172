"""Execution of sweep points: a local process pool (forked workers, single-threaded BLAS, exit with the
parent) or a ``dask.distributed`` cluster, in chunks of points, with a progress bar.

A study hands in its chunk evaluation, a pure top-level function ``task(points, config) -> list of rows per
point`` of picklable arguments, so that both back ends run the same code; see
:mod:`experiments.studies.bulk_leakage`.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing
import os
import sys
import time

from hinf_lmi.errors import ConfigError, HinfLmiError
from hinf_lmi.parallel import limit_blas_threads, restore_blas_threads

#: Default largest number of points per task handed to a worker.
MAX_CHUNK = 16


class SweepWorkerError(HinfLmiError, RuntimeError):
    """A worker process or the cluster failed (not a point: the computation could not go on)."""



def error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def chunks(points: list, size: int) -> list[list]:
    return [points[i:i + size] for i in range(0, len(points), size)]


def auto_chunk(n_points: int, n_workers: int) -> int:
    # about 4 tasks per worker for load balance, at most MAX_CHUNK points (progress, kill -9 loses <= a task)
    return max(1, min(MAX_CHUNK, math.ceil(n_points / (4 * max(n_workers, 1)))))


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


def start_pool(workers: int) -> cf.ProcessPoolExecutor:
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


def run_local(task, points, config, pool, n_workers, chunk_size, on_point):
    """Run ``task(chunk, config)`` over ``points`` on the local ``pool`` (None: in this process), handing each
    point's rows to ``on_point`` as they arrive."""
    if pool is None:  # --workers 0: in this process, for debugging and profiling
        previous = limit_blas_threads(1)
        try:
            for p in points:  # stored one by one, as with a pool
                on_point(task([p], config)[0])
        finally:
            restore_blas_threads(previous)
        return
    size = chunk_size or auto_chunk(len(points), n_workers)
    futures = [pool.submit(task, c, config) for c in chunks(points, size)]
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


def connect_dask(address: str):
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


def run_dask(task, points, config, client, chunk_size, on_point):
    """Run ``task(chunk, config)`` over ``points`` on a ``dask.distributed`` client, handing each point's rows
    to ``on_point`` as they arrive."""
    from distributed import as_completed

    size = chunk_size or auto_chunk(len(points), sum(client.nthreads().values()))
    futures = [client.submit(task, c, config, pure=False) for c in chunks(points, size)]
    try:
        for fut in as_completed(futures):
            try:
                results = fut.result()
            except Exception as exc:  # noqa: BLE001 - any failure is recorded as the result
                raise SweepWorkerError(
                    f"a Dask task failed ({error_text(exc)}); the finished points are stored: run again with --resume"
                ) from None
            for rows in results:
                on_point(rows)
    finally:
        client.cancel(futures)



def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1



def progress_bar(total: int, initial: int, failed: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    bar = tqdm(total=total, initial=initial, unit="pt", desc="sweep", file=sys.stderr, dynamic_ncols=True,
               smoothing=0.1)
    bar.set_postfix(failed=failed)
    return bar


