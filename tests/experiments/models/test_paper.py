"""Tests of the paper's weight sets: the published ones and the stored tuned ones."""

from __future__ import annotations

import control
import numpy as np
import pytest

from experiments.models.paper import TUNED_PARAMS, paper_plant_tf, paper_weights, tuned_weights
from weights.makeweight import makeweight
from weights.tune import (
    SearchSpace,
    TuneSpec,
    build_weights,
    evaluate_weights,
    tune,
)

#: Coefficients of a makeweight result against printed coefficients (closed-form arithmetic).
COEF_TOL = 1e-3



# ----------------------------------------------------------------------------------------- spec / config


def test_build_weights_shapes():
    w = build_weights(TUNED_PARAMS)
    p = TUNED_PARAMS
    W1, W3 = w["W1"], w["W3"]
    assert abs(control.dcgain(W1)) == pytest.approx(p["w1_dc"], rel=1e-10)
    assert abs(control.evalfr(W1, 1j * p["w1_crossover"])) == pytest.approx(1.0, rel=1e-10)
    assert abs(control.dcgain(W3)) == pytest.approx(p["w3_dc"], rel=1e-10)
    assert abs(control.evalfr(W3, 1e9j)) == pytest.approx(p["w3_hf"], rel=1e-6)  # high-pass: large at HF
    assert abs(control.evalfr(W3, 1j * p["w3_ratio"] * p["w1_crossover"])) == pytest.approx(1.0, rel=1e-10)


def test_paper_weights_are_the_published_ones():
    w = paper_weights()
    ref = makeweight(5, 0.984, 0.09)  # the paper's W1 is makeweight(5, 0.984, 0.09)
    np.testing.assert_allclose(w["W1"].num[0][0], ref.num[0][0], atol=COEF_TOL)
    np.testing.assert_allclose(w["W1"].den[0][0], ref.den[0][0], atol=COEF_TOL)
    np.testing.assert_allclose(w["W3"].num[0][0], [2.522])
    np.testing.assert_allclose(w["W3"].den[0][0], [1.0, 0.23])
    assert float(control.dcgain(w["W2"])) == 0.1


def test_stored_tuned_weights_meet_the_spec():
    spec = TuneSpec()
    w = tuned_weights()
    d, m = evaluate_weights(paper_plant_tf(), w["W1"], w["W2"], w["W3"], spec)
    assert d.status == "ok"
    assert m["gamma"] <= spec.gamma_max
    assert m["gm_db"] >= spec.gm_min_db
    assert m["pm_deg"] >= spec.pm_min_deg
    assert m["s0"] <= spec.s0_max
    assert m["overshoot"] <= spec.overshoot_max
    assert m["ks_peak"] <= spec.ks_max
    assert m["feasible"] and m["failed"] is None
    # the loop really acts now: crossover far above the paper design's (which has none)
    assert m["bandwidth"] > 1.0


def test_tune_meets_the_spec_on_the_physical_model():
    """The physical model: the 4-state linearized EHSS (Alleyne-Hedrick set) gets a verified design
    meeting every requirement, through the parallel search (a named StateSpace plant, which does not pickle)."""
    from experiments.models import ehss

    G = ehss.linearize(ehss.EHSSParams.alleyne_hedrick())
    spec = TuneSpec()
    res = tune(G, spec, search=SearchSpace(), seed=0, workers=2)
    m = res.metrics
    assert res.design.status == "ok"
    assert m["gamma"] <= spec.gamma_max
    assert m["gm_db"] >= spec.gm_min_db and m["pm_deg"] >= spec.pm_min_deg
    assert m["s0"] <= spec.s0_max and m["overshoot"] <= spec.overshoot_max
