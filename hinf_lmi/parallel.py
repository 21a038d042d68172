"""Single-threaded BLAS for the worker processes hinf-lmi starts (weight search, sweeps).

Every matrix of a design is tiny (a few to a few tens of states), so BLAS threads never pay off, and with one worker
process per core OpenBLAS's spinning threads oversubscribe the machine: measured on this project's 2-core machines,
a 100-point sweep on 2 workers took 0.8 s with single-threaded BLAS and from 2.5 to 28 s without, and
``control.mixsyn`` 8.7 s instead of 27 ms.  numpy, scipy and slycot each bundle their own OpenBLAS, so every one
mapped into the process is set (Linux: found in ``/proc/self/maps``; elsewhere this does nothing — set
``OPENBLAS_NUM_THREADS=1`` in the environment instead).  :func:`worker_initializer` is the initializer of every
process pool the library starts.
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping

__all__ = ["limit_blas_threads", "restore_blas_threads", "worker_initializer"]

#: Entry points (setter, getter) of the thread count of an OpenBLAS build: plain, scipy-openblas, 64-bit.
OPENBLAS_API = (
    ("openblas_set_num_threads", "openblas_get_num_threads"),
    ("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
    ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
)


def _loaded_openblas() -> list[str]:
    try:
        with open("/proc/self/maps") as fh:
            return sorted({line.split()[-1] for line in fh if "openblas" in line.rsplit("/", 1)[-1].lower()})
    except OSError:
        return []


def limit_blas_threads(n: int = 1) -> dict[str, int]:
    """Set every OpenBLAS loaded in this process to ``n`` threads; return the previous count of each.

    Parameters
    ----------
    n : int
        Threads per library.

    Returns
    -------
    dict of str to int
        Previous thread count of each library set, by path (give it to :func:`restore_blas_threads`).

    Examples
    --------
    >>> import numpy  # loads numpy's OpenBLAS
    >>> previous = limit_blas_threads(1)
    >>> restore_blas_threads(previous)
    """
    previous: dict[str, int] = {}
    for path in _loaded_openblas():
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for set_name, get_name in OPENBLAS_API:
            setter, getter = getattr(lib, set_name, None), getattr(lib, get_name, None)
            if setter is not None and getter is not None:
                previous[path] = int(getter())
                setter(ctypes.c_int(n))
                break
    return previous


def restore_blas_threads(previous: Mapping[str, int]) -> None:
    """Undo :func:`limit_blas_threads` (give it the dict it returned)."""
    for path, count in previous.items():
        lib = ctypes.CDLL(path)
        for set_name, _ in OPENBLAS_API:
            setter = getattr(lib, set_name, None)
            if setter is not None:
                setter(ctypes.c_int(count))
                break


def worker_initializer() -> None:
    """Initializer of a worker process: single-threaded BLAS in every OpenBLAS the process has loaded."""
    limit_blas_threads(1)
