"""Tests of the PID baseline (experiments.models.pid)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from experiments.models.ehss import EHSSParams, linearize
from experiments.models.paper import paper_plant
from experiments.models.pid import loop_margins, pid_statespace, tune_pid
from experiments.simulation.closed_loop import Reference, simulate
from hinf_lmi.errors import InputError

#: Frequency-response algebra and Brent root refinement (xtol 1e-14 relative).
FREQ_RTOL = 1e-9
#: Degrees: the phase condition is solved in closed form, checked by an independent evaluation.
PHASE_ATOL_DEG = 1e-6
#: The crossover bisection stops at a relative bracket of 1e-6.
CROSSOVER_RTOL = 1e-5


def _L(res, G, w):
    """L(jw) = C(jw) G(jw), each factor evaluated on its own (G from its polynomials)."""
    g = np.polyval(G.num[0][0], 1j * w) / np.polyval(G.den[0][0], 1j * w)
    return complex(control.evalfr(res.controller, 1j * w)) * g


@pytest.fixture(scope="module")
def paper_pid():
    return tune_pid(paper_plant())


@pytest.fixture(scope="module")
def physical_plant():
    return linearize(EHSSParams.alleyne_hedrick())


def test_paper_pid_meets_its_own_target(paper_pid):
    G = paper_plant()
    r = paper_pid
    fast = max(abs(np.roots([1.0, 563.33, 1.809])))
    assert r.limited_by == "max_crossover"
    assert r.crossover_target == pytest.approx(fast, rel=FREQ_RTOL)
    assert r.crossover == pytest.approx(r.crossover_target, rel=FREQ_RTOL)
    assert r.phase_margin == pytest.approx(45.0, abs=PHASE_ATOL_DEG)
    assert r.gain_margin_db >= 6.0 and r.margins.stable
    # independent check of the design equations at the crossover
    L = _L(r, G, r.crossover_target)
    assert abs(L) == pytest.approx(1.0, rel=FREQ_RTOL)
    assert math.degrees(np.angle(L)) + 180.0 == pytest.approx(45.0, abs=PHASE_ATOL_DEG)
    assert r.Td_series > 0.0      # lead needed: the valve pole sits at the crossover


def test_paper_pid_tracks_a_step_on_the_nonlinear_model(paper_pid):
    p = EHSSParams.paper_calibrated()
    res = simulate(p, paper_pid, Reference("step", amplitude=1000.0), 0.2)
    assert abs(res.metrics.steady_state_error) <= 1e-6 * 1000.0
    assert res.metrics.settling_time < 0.02
    T = control.feedback(control.series(paper_pid.controller, control.ss(paper_plant())), 1)
    assert float(np.real(control.dcgain(T))) == pytest.approx(1.0, rel=1e-12)


def test_explicit_crossover_without_lead_is_a_pi_with_at_least_the_margin():
    G = paper_plant()
    r = tune_pid(G, crossover=50.0, phase_margin=60.0)
    assert r.Td_series == 0.0 and r.Kd == 0.0 and r.controller.nstates == 1
    assert r.limited_by == "given"
    assert r.crossover == pytest.approx(50.0, rel=FREQ_RTOL)
    assert r.phase_margin >= 60.0


def test_physical_plant_pid_meets_its_target(physical_plant):
    r = tune_pid(physical_plant)
    assert r.margins.stable
    assert r.crossover == pytest.approx(r.crossover_target, rel=FREQ_RTOL)
    assert r.phase_margin >= 45.0 - PHASE_ATOL_DEG
    assert r.gain_margin_db >= 6.0


def test_input_limit_lowers_the_crossover_and_is_met(physical_plant):
    free = tune_pid(physical_plant, step_amplitude=1000.0)
    limit = 0.2 * free.peak_u
    r = tune_pid(physical_plant, u_max=limit, step_amplitude=1000.0)
    assert r.limited_by == "u_max"
    assert r.peak_u <= limit
    assert r.peak_u == pytest.approx(limit, rel=1e-3)        # the limit is active
    assert r.crossover_target < free.crossover_target
    # the reported peak is the linear loop's
    res = simulate(physical_plant, r, Reference("step", 1000.0), 0.5, n_points=20001)
    assert res.metrics.peak_u == pytest.approx(r.peak_u, rel=1e-3)


def test_gain_margin_constraint_is_enforced():
    # a plant with a delay-like lag (Pade) makes the gain margin bind
    G = control.ss(control.series(paper_plant(), control.tf(*control.pade(2e-3, 3))))
    r = tune_pid(G, gain_margin_db=10.0)
    assert r.gain_margin_db >= 10.0 - 1e-6
    assert r.limited_by == "gain_margin"
    assert r.gain_margin_db == pytest.approx(10.0, abs=1e-3)


def test_pid_statespace_realizes_the_parallel_form():
    kp, ki, kd, tf = 2.0, 30.0, 0.05, 0.002
    C = pid_statespace(kp, ki, kd, tf)
    for w in (0.1, 10.0, 500.0, 1e5):
        s = 1j * w
        expected = kp + ki / s + kd * s / (tf * s + 1)
        assert complex(control.evalfr(C, s)) == pytest.approx(expected, rel=1e-12)


def test_series_parallel_and_isa_forms_agree(paper_pid):
    r = paper_pid
    for w in (1.0, 100.0, r.crossover_target, 1e4):
        s = 1j * w
        series = r.Kc * (1 + 1 / (r.Ti_series * s)) * (1 + r.Td_series * s) / (
            1 + r.Td_series * s / r.N_series)
        isa = r.Kp * (1 + 1 / (r.Ti * s) + r.Td * s / (1 + r.Td * s / r.N))
        assert complex(control.evalfr(r.controller, s)) == pytest.approx(series, rel=1e-10)
        assert isa == pytest.approx(series, rel=1e-10)


def test_loop_margins_agree_with_a_known_loop():
    # L = 2/(s(s+1)): crossover sqrt(sqrt(5)-1)... closed form
    G = control.tf([2.0], [1.0, 1.0, 0.0])
    m = loop_margins(G, control.ss([], [], [], [[1.0]]))
    wc = math.sqrt((-1 + math.sqrt(17)) / 2)
    assert m.crossover == pytest.approx(wc, rel=FREQ_RTOL)
    assert m.phase_margin == pytest.approx(180 - 90 - math.degrees(math.atan(wc)), abs=1e-7)
    assert math.isinf(m.gain_margin_db) and m.stable


@pytest.mark.parametrize("kwargs, match", [({"phase_margin": 0.0}, "phase_margin"),
                                           ({"phase_margin": 95.0}, "phase_margin"),
                                           ({"u_max": -1.0}, "u_max"),
                                           ({"crossover": -5.0}, "crossover"),
                                           ({"derivative_filter": 1.0}, "derivative_filter")])
def test_bad_arguments(kwargs, match):
    with pytest.raises(InputError, match=match):
        tune_pid(paper_plant(), **kwargs)


def test_unreachable_input_limit_says_what_to_relax():
    # any loop with integral action needs |u| >= r/G(0) = 152 per newton on Eq. 11
    with pytest.raises(InputError, match="u_max"):
        tune_pid(paper_plant(), u_max=50.0)
