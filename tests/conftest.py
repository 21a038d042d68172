"""Shared fixtures: the seed paper's problem and the reference problem set (``tests/data``)."""

from __future__ import annotations

import os

# single-threaded BLAS for tiny matrices (see experiments/cli/__init__.py); set before numpy is imported
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import json
import warnings
from pathlib import Path

import control as ct
import pytest

warnings.filterwarnings("ignore", category=FutureWarning, module="control")

DATA = Path(__file__).resolve().parent / "data"
REFERENCE = DATA / "reference_problems.json"


def tf_or_none(d):
    return None if d is None else ct.tf(d["num"], d["den"])


@pytest.fixture(scope="session")
def reference_problems():
    return json.loads(REFERENCE.read_text())


@pytest.fixture(scope="session")
def paper_problem():
    """The seed paper's Eq. 11 plant and its published weights (§4.4), from :mod:`experiments.models.paper`."""
    from experiments.models.paper import paper_plant, paper_weights

    w = paper_weights()
    return paper_plant(), w["W1"], w["W2"], w["W3"]


def scaling_plant(n: int, seed: int) -> ct.TransferFunction:
    """The random plants of ``tests/benchmarks/bench_scaling.py``: stable, order n, poles of modulus 10^[-1, 1.5]
    (real and lightly to well damped complex pairs), unit DC gain."""
    import numpy as np

    from tests.benchmarks.bench_scaling import poles_of

    poles = poles_of(n, seed)
    den = np.real(np.poly(poles))
    return ct.tf([den[-1]], den)


@pytest.fixture(scope="session")
def scaling_problem():
    """``(plant(n, seed), W1, W2, W3)`` of the scaling benchmark: W1 = (0.5s + 10)/(s + 0.01), W2 = 0.01,
    W3 = (s + 10)/(0.01s + 100)."""
    return scaling_plant, ct.tf([0.5, 10], [1, 0.01]), 0.01, ct.tf([1, 10], [0.01, 100])


@pytest.fixture(scope="session")
def cascade_problem():
    """``(plant_cascade(n, seed), W1, W2, W3)``: the scaling benchmark's plants given as full-order cascade
    StateSpace realisations (``bench_scaling.py --cascade``), numerically non-minimal above ~12 states."""
    from tests.benchmarks.bench_scaling import plant_cascade

    return plant_cascade, ct.tf([0.5, 10], [1, 0.01]), 0.01, ct.tf([1, 10], [0.01, 100])
