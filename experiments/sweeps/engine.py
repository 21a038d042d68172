"""Execution of sweep points: a local process pool (forked workers, single-threaded BLAS, exit with the
parent) or a ``dask.distributed`` cluster, in chunks of points, with a progress bar.

A study hands in its chunk evaluation, a pure top-level function ``task(points, config) -> list of rows per
point`` of picklable arguments, so that both back ends run the same code; see
:mod:`experiments.studies.bulk_leakage`.
"""

from __future__ import annotations

import asyncio
import concurrent.futures as cf
import math
import multiprocessing
import os
import sys
import time

from hinf_lmi.errors import ConfigError, HinfLmiError
from hinf_lmi.parallel import limit_blas_threads, restore_blas_threads, worker_initializer

#: Default largest number of points per task handed to a worker.
MAX_CHUNK = 16
#: Default longest wait [s] for the next task of a Dask sweep to finish (``--task-timeout``): a task holds at
#: most :data:`MAX_CHUNK` points of well under 10 s each, so a longer silence means a lost or hung worker.
TASK_TIMEOUT = 300.0
#: Longest time [s] a Dask sweep waits while the cluster has no worker at all (all died or left) before it
#: gives up; a worker that is restarted or added within it takes the tasks over.
NO_WORKER_TIMEOUT = 20.0
#: How often [s] a Dask sweep checks on its tasks and on the cluster's workers.
POLL_INTERVAL = 0.5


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
    """Worker start-up: single-threaded BLAS (:func:`hinf_lmi.parallel.worker_initializer`), and exit as soon as
    the parent dies (a killed sweep must not leave orphans computing).

    A forked worker holds both ends of its task pipe, so it would never see the parent's end close; a daemon
    thread watches the parent's pid instead.
    """
    import threading

    worker_initializer()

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


#: The time-out exceptions dask.distributed raises: the builtin one, and on Python 3.10 (where they are not yet
#: aliases of it) those of asyncio and concurrent.futures.
TIMEOUTS = tuple({TimeoutError, asyncio.TimeoutError, cf.TimeoutError})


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
    except (OSError, *TIMEOUTS, ValueError) as exc:
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {exc}") from None


def run_dask(task, points, config, client, chunk_size, on_point, *, task_timeout: float | None = None,
             no_worker_timeout: float | None = None):
    """Run ``task(chunk, config)`` over ``points`` on a ``dask.distributed`` client, handing each point's rows
    to ``on_point`` as they arrive.

    Bounded: the sweep fails with :class:`SweepWorkerError` when no task has finished for ``task_timeout``
    seconds (default :data:`TASK_TIMEOUT`), or when the cluster has had no worker for ``no_worker_timeout``
    seconds (default :data:`NO_WORKER_TIMEOUT`) (a worker that died with
    its nanny is not replaced, and the scheduler would wait for one for ever).  A task whose worker died is
    retried by the scheduler on another worker (its ``allowed-failures`` setting) and fails after that.
    """
    from distributed import wait

    task_timeout = TASK_TIMEOUT if task_timeout is None else task_timeout
    no_worker_timeout = NO_WORKER_TIMEOUT if no_worker_timeout is None else no_worker_timeout
    try:
        client.run(worker_initializer)  # single-threaded BLAS in the workers present now
    except Exception:  # noqa: BLE001 - an optimisation only: a worker that refuses it still computes
        pass
    size = chunk_size or auto_chunk(len(points), max(sum(client.nthreads().values()), 1))
    futures = [client.submit(task, c, config, pure=False) for c in chunks(points, size)]
    pending = set(futures)
    clock = {"progress": time.monotonic(), "workers": time.monotonic()}
    hint = "the finished points are stored: run again with --resume"

    def check_cluster(n_left: int) -> None:
        now = time.monotonic()
        if client.nthreads():
            clock["workers"] = now
        elif now - clock["workers"] > no_worker_timeout:
            raise SweepWorkerError(
                f"the Dask cluster has had no worker for {no_worker_timeout:g} s (they died or left) with "
                f"{n_left} task(s) left; start workers, then {hint}")
        if now - clock["progress"] > task_timeout:
            raise SweepWorkerError(
                f"no Dask task finished in {task_timeout:g} s (a worker died or hangs; raise --task-timeout "
                f"if a task takes longer); {hint}")

    def result_of(fut):
        # a finished task's result can be lost with its worker: gathering it then waits for a recomputation,
        # so it is fetched in bounded steps too
        while True:
            try:
                return fut.result(timeout=POLL_INTERVAL)
            except TIMEOUTS:
                check_cluster(len(pending) + 1)
            except Exception as exc:  # noqa: BLE001 - any failure of the task ends the sweep
                raise SweepWorkerError(f"a Dask task failed ({error_text(exc)}); {hint}") from None

    try:
        while pending:
            try:
                done, pending = wait(pending, timeout=POLL_INTERVAL, return_when="FIRST_COMPLETED")
                done, pending = set(done), set(pending)
            except TIMEOUTS:  # nothing finished in this interval
                done = set()
            for fut in done:
                for rows in result_of(fut):
                    on_point(rows)
                clock["progress"] = time.monotonic()
            if pending:
                check_cluster(len(pending))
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


