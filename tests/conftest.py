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
