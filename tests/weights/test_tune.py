"""Tests of the automatic weight search (weights.tune), the stored designs and ``hinf-lmi tune``."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from hinf_lmi.errors import ConfigError, InfeasibleError, InputError
from weights.tune import (
    SearchSpace,
    TuneInfeasibleError,
    TuneResult,
    TuneSpec,
    step_metrics,
    tune,
)

#: Overshoot of a sampled step response: 2000 samples over 8 time constants, peak error O(dt^2).
STEP_OVERSHOOT_TOL = 1e-4
#: Settling time is read on the sample grid: one sample (8/2000 of the horizon) of slack.
STEP_GRID_FRACTION = 8.0 / 2000
#: Budget of the re-run of tune in the tests (keeps the file well under the time budget).
SMALL_BUDGET = 12

G_PAPER = control.tf([0.0119], [1.0, 563.33, 1.809])


# ----------------------------------------------------------------------------------------- spec / config


def test_spec_defaults_are_the_documented_requirements():
    s = TuneSpec()
    assert (s.gamma_max, s.gm_min_db, s.pm_min_deg, s.s0_max, s.overshoot_max) == (1.0, 6.0, 45.0, 0.01, 0.05)
    assert s.ks_max > 150.0 and s.objective == "bandwidth"


def test_spec_from_toml(tmp_path):
    f = tmp_path / "spec.toml"
    f.write_text("gamma_max = 0.9\npm_min_deg = 50\nobjective = 'settling'\n")
    s = TuneSpec.from_toml(f)
    assert s.gamma_max == 0.9 and s.pm_min_deg == 50.0 and s.objective == "settling" and s.gm_min_db == 6.0
    g = tmp_path / "nested.toml"
    g.write_text("[spec]\ns0_max = 0.02\n")
    assert TuneSpec.from_toml(g).s0_max == 0.02


def test_spec_unknown_key_is_named(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("gamma_max = 1.0\nphase_margin = 45\n")
    with pytest.raises(ConfigError, match="phase_margin"):
        TuneSpec.from_toml(f)


@pytest.mark.parametrize("kw", [{"gamma_max": -1.0}, {"s0_max": 0.0}, {"objective": "speed"},
                                {"pm_min_deg": "45"}, {"ks_max": float("nan")}])
def test_spec_bad_values(kw):
    with pytest.raises(ConfigError):
        TuneSpec(**kw)


def test_spec_missing_or_invalid_file(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        TuneSpec.from_toml(tmp_path / "nope.toml")
    f = tmp_path / "broken.toml"
    f.write_text("gamma_max = = 1\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        TuneSpec.from_toml(f)


def test_search_space_rejects_low_pass_w3_and_bad_ranges():
    with pytest.raises(InputError, match="high-pass"):
        SearchSpace(w3_dc=(0.5, 2.0))
    with pytest.raises(InputError, match="w1_crossover"):
        SearchSpace(w1_crossover=(10.0, 1.0))
    with pytest.raises(InputError, match="n_candidates"):
        SearchSpace(n_candidates=0)


def test_sample_is_deterministic_and_in_range():
    sp = SearchSpace(n_candidates=20)
    a, b, c = sp.sample(3), sp.sample(3), sp.sample(4)
    assert a == b and a != c
    for p in a:
        for name in SearchSpace._DIMS:
            lo, hi = getattr(sp, name)
            assert lo <= p[name] <= hi
    # Latin hypercube: each of the 20 strata of every (log) dimension holds exactly one sample
    lo, hi = sp.w1_crossover
    strata = sorted(int(20 * (math.log(p["w1_crossover"]) - math.log(lo)) / (math.log(hi) - math.log(lo)))
                    for p in a)
    assert strata == list(range(20))


def test_step_metrics_second_order_overshoot():
    zeta, wn = 0.5, 2.0
    T = control.tf([wn ** 2], [1.0, 2 * zeta * wn, wn ** 2])
    m = step_metrics(T)
    expected = math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    assert m["overshoot"] == pytest.approx(expected, abs=STEP_OVERSHOOT_TOL)
    assert m["final_value"] == pytest.approx(1.0, rel=1e-12)


def test_step_metrics_first_order_settling():
    T = control.tf([3.0], [1.0, 1.0])  # final value 3, 2 % settling at ln(50) s
    m = step_metrics(T)
    assert m["overshoot"] == 0.0
    assert m["final_value"] == pytest.approx(3.0, rel=1e-12)
    assert abs(m["settling_time"] - math.log(50.0)) <= 8.0 * STEP_GRID_FRACTION


@pytest.fixture(scope="module")
def small_tune() -> TuneResult:
    return tune(G_PAPER, TuneSpec(), search=SearchSpace(n_candidates=SMALL_BUDGET), seed=0)


def test_tune_rerun_finds_a_feasible_design(small_tune):
    r = small_tune
    spec = r.spec
    assert len(r.candidates) == SMALL_BUDGET and r.n_feasible >= 1
    m = r.metrics
    assert r.design.status == "ok"
    assert m["gamma"] <= spec.gamma_max and m["gm_db"] >= spec.gm_min_db and m["pm_deg"] >= spec.pm_min_deg
    assert m["s0"] <= spec.s0_max and m["overshoot"] <= spec.overshoot_max and m["ks_peak"] <= spec.ks_max
    # the choice is the feasible candidate of highest bandwidth
    feas = [c for c in r.candidates if c["feasible"]]
    assert m["bandwidth"] == max(c["metrics"]["bandwidth"] for c in feas)
    # infeasible candidates name a failed requirement
    assert all(c["failed"] is not None for c in r.candidates if not c["feasible"])
    assert set(r.timings) >= {"synthesis", "verification", "step", "total"}


def test_tune_pareto_front_is_non_dominated(small_tune):
    front = small_tune.pareto
    assert front, "at least the chosen design is on the front"
    bws = [p["bandwidth"] for p in front]
    assert bws == sorted(bws)
    for a in front:
        for b in front:
            assert not (b["bandwidth"] >= a["bandwidth"] and b["robustness"] >= a["robustness"]
                        and (b["bandwidth"] > a["bandwidth"] or b["robustness"] > a["robustness"]))
    assert max(bws) == small_tune.metrics["bandwidth"]


def test_tune_is_deterministic_for_a_seed(small_tune):
    again = tune(G_PAPER, TuneSpec(), search=SearchSpace(n_candidates=SMALL_BUDGET), seed=0)
    assert again.params == small_tune.params
    assert [c["params"] for c in again.candidates] == [c["params"] for c in small_tune.candidates]


def test_tune_parallel_equals_serial(small_tune):
    """Worker processes change the schedule, not the result: same candidates, same choice."""
    serial = tune(G_PAPER, TuneSpec(), search=SearchSpace(n_candidates=SMALL_BUDGET), seed=0, workers=1)
    parallel = tune(G_PAPER, TuneSpec(), search=SearchSpace(n_candidates=SMALL_BUDGET), seed=0, workers=2)
    assert serial.params == parallel.params
    assert [c["feasible"] for c in serial.candidates] == [c["feasible"] for c in parallel.candidates]
    assert serial.metrics["gamma_opt"] == pytest.approx(parallel.metrics["gamma_opt"], rel=1e-9)


def test_tune_infeasible_names_the_closest_requirement():
    spec = TuneSpec(s0_max=1e-12)
    with pytest.raises(TuneInfeasibleError, match=r"\|S\(0\)\|") as ei:
        tune(G_PAPER, spec, search=SearchSpace(n_candidates=4), seed=0)
    assert isinstance(ei.value, InfeasibleError)
    assert ei.value.closest_requirement == "s0" and ei.value.best is not None
    assert "candidate #" in str(ei.value)


def test_tune_rejects_bad_input():
    with pytest.raises(InputError, match="SISO"):
        tune(control.ss(np.eye(2) * -1, np.eye(2), np.eye(2), np.zeros((2, 2))))
    with pytest.raises(InputError, match="TuneSpec"):
        tune(G_PAPER, {"gamma_max": 1.0})
