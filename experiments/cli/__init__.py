"""The ``hinf-lmi`` command line (console script ``experiments.cli:main``; also ``python -m experiments.cli``).

Every matrix here is tiny (tens of states): multithreaded BLAS only adds thread wake-ups, and with two sweep
workers on two cores it oversubscribes the machine (scipy's triangular solves went from 10 µs to 10 ms).
BLAS runs single-threaded unless the user asked otherwise; this must precede the first numpy import, hence it
is done here, before :mod:`experiments.cli.main` is imported.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from experiments.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
