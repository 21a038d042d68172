"""Tests of the closed-loop simulation (experiments.simulation.closed_loop) and its metrics."""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest

from experiments.models.ehss import EHSSParams, linearize
from experiments.models.paper import paper_plant
from experiments.models.pid import tune_pid
from experiments.simulation.closed_loop import (
    Disturbance,
    Reference,
    SimulationResult,
    compute_metrics,
    controller_statespace,
    section53_disturbance,
    simulate,
)
from experiments.simulation.reference import simulate_reference
from hinf_lmi.errors import InputError, SimulationError

#: Compiled Radau (rtol 1e-8) against solve_ivp Radau (rtol 1e-10): both are ODE solutions; the
#: accuracy requirement is 1e-6 relative RMS in force.
ODE_RTOL = 1e-6
#: The linear loop against python-control's exact (matrix-exponential) step response.
LTI_RTOL = 1e-6
#: Trapezoidal integrals of smooth signals on a grid of 200 001 points (h^2 error ~1e-10).
QUADRATURE_RTOL = 1e-8
#: A ZOH/Tustin controller differs from the continuous one by O(w_c Ts); at Ts = 1e-5 s and
#: w_c ~ 300-600 rad/s that is a few 1e-3 (measured 2e-4 for Tustin, 1.5e-3 for ZOH).
DIGITAL_RTOL = 5e-3


def rel_rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2)))


@pytest.fixture(scope="module")
def paper():
    return EHSSParams.paper_calibrated()


@pytest.fixture(scope="module")
def physical():
    return EHSSParams.alleyne_hedrick()


@pytest.fixture(scope="module")
def pid_paper():
    return tune_pid(paper_plant())


@pytest.fixture(scope="module")
def pid_physical(physical):
    return tune_pid(linearize(physical))


# ------------------------------------------------------------------------------ accuracy


def test_nonlinear_simulation_matches_solve_ivp_on_a_mass_load(physical, pid_physical):
    ref = Reference("square", amplitude=1500.0, period=0.1, offset=200.0)
    dist = Disturbance(load_force=300.0, load_time=0.07)
    res = simulate(physical, pid_physical, ref, 0.15, disturbance=dist, n_points=301)
    sol = simulate_reference(physical, pid_physical, ref, 0.15, disturbance=dist, n_points=301)
    assert rel_rms(res.F, sol.F) <= ODE_RTOL
    np.testing.assert_array_equal(res.r, sol.r)
    assert rel_rms(res.u, sol.u) <= ODE_RTOL


def test_nonlinear_simulation_matches_solve_ivp_with_the_paper_disturbance(paper, pid_paper):
    ref = Reference("sawtooth", amplitude=1000.0, period=0.05)
    dist = section53_disturbance(paper, fraction=0.3, start_time=0.04)
    res = simulate(paper, pid_paper, ref, 0.1, disturbance=dist, n_points=201)
    sol = simulate_reference(paper, pid_paper, ref, 0.1, disturbance=dist, n_points=201)
    assert rel_rms(res.F, sol.F) <= ODE_RTOL
    assert rel_rms(res.d, sol.d) <= ODE_RTOL
    # d = kappa F / G(0) from the switch-on time
    g0 = float(np.real(control.dcgain(paper_plant())))
    on = res.t > 0.04
    np.testing.assert_allclose(res.d[on], 0.3 * res.F[on] / g0, rtol=1e-12)
    assert np.all(res.d[res.t < 0.04] == 0.0)


def test_linear_loop_matches_the_exact_lti_step_response(pid_paper):
    G = paper_plant()
    K = pid_paper.controller
    res = simulate(G, K, Reference("step", amplitude=2.0), 0.05, n_points=501)
    T = control.feedback(control.series(K, control.ss(G)), 1)
    exact = 2.0 * np.asarray(control.step_response(T, res.t).outputs).reshape(-1)
    assert rel_rms(res.F, exact) <= LTI_RTOL


@pytest.mark.parametrize("lead", [0.0, 0.5])
def test_filtered_step_is_the_step_through_the_prefilter(pid_paper, lead):
    """A filtered step into the linear loop equals the exact LTI step response of T(s)·F(s),
    F(s) = (lead·τ s + 1)/(τ s + 1): the prefilter is outside the feedback loop."""
    G = paper_plant()
    K = pid_paper.controller
    tau = 0.01
    res = simulate(G, K, Reference("filtered_step", amplitude=2.0, period=tau, lead=lead), 0.05, n_points=501)
    T = control.feedback(control.series(K, control.ss(G)), 1)
    F = control.tf([lead * tau, 1.0], [tau, 1.0])
    exact = 2.0 * np.asarray(control.step_response(control.series(F, T), res.t).outputs).reshape(-1)
    assert rel_rms(res.F, exact) <= LTI_RTOL
    r_exact = 2.0 * np.asarray(control.step_response(F, res.t).outputs).reshape(-1)
    np.testing.assert_allclose(res.r, r_exact, rtol=1e-12, atol=1e-12)
    assert res.metrics.overshoot == pytest.approx(max(0.0, 100.0 * (res.F.max() / 2.0 - 1.0)), abs=1e-9)


@pytest.mark.parametrize("lead", [-0.1, 1.0, math.nan])
def test_filtered_step_refuses_a_bad_lead(lead):
    with pytest.raises(InputError, match="lead"):
        Reference("filtered_step", 1.0, period=0.1, lead=lead)


def test_lead_of_another_kind_is_refused():
    with pytest.raises(InputError, match="filtered_step"):
        Reference("step", 1.0, lead=0.5)


def test_linear_flag_uses_the_zero_force_linearization(paper, pid_paper):
    ref = Reference("step", amplitude=1.0)
    a = simulate(paper, pid_paper, ref, 0.03, linear=True, n_points=301)
    b = simulate(paper_plant(), pid_paper, ref, 0.03, n_points=301)
    assert a.linear and a.state_names == ("P_L", "x_v")
    assert rel_rms(a.F, b.F) <= LTI_RTOL


# ------------------------------------------------------------------------------ digital, saturation


@pytest.mark.parametrize("method", ["tustin", "zoh"])
def test_digital_controller_converges_to_the_continuous_one(physical, pid_physical, method):
    ref = Reference("step", amplitude=1000.0)
    cont = simulate(physical, pid_physical, ref, 0.1, n_points=201)
    errs = []
    for ts in (1e-4, 1e-5):
        dig = simulate(physical, pid_physical, ref, 0.1, n_points=201, sample_time=ts,
                       discretization=method)
        assert dig.sample_time == ts
        errs.append(rel_rms(dig.F, cont.F))
    assert errs[1] <= DIGITAL_RTOL
    assert 5.0 <= errs[0] / errs[1] <= 20.0          # first order in Ts


def test_digital_controller_holds_u_between_samples(physical, pid_physical):
    res = simulate(physical, pid_physical, Reference("step", 1000.0), 0.01, n_points=1001,
                   sample_time=1e-3)
    # outputs every 1e-5 s: u only changes at multiples of 1 ms
    change = np.nonzero(np.diff(res.u) != 0.0)[0] + 1
    np.testing.assert_allclose(np.round(res.t[change] / 1e-3), res.t[change] / 1e-3, atol=1e-9)


def test_saturation_is_respected(physical, pid_physical):
    ref = Reference("step", amplitude=2000.0)
    free = simulate(physical, pid_physical, ref, 0.2)
    limit = 0.25 * free.metrics.peak_u
    sat = simulate(physical, pid_physical, ref, 0.2, saturation=limit)
    assert np.max(np.abs(sat.u)) <= limit
    assert sat.metrics.peak_u == pytest.approx(limit, rel=1e-12)
    assert sat.n_input_saturated_steps > 0
    assert rel_rms(sat.F, free.F) > 1e-3
    lohi = simulate(physical, pid_physical, ref, 0.2, saturation=(-1.0, 0.5 * limit))
    assert lohi.u.max() <= 0.5 * limit and lohi.u.min() >= -1.0


def test_flow_saturation_is_recorded_not_nan(paper, pid_paper):
    res = simulate(paper, pid_paper, Reference("step", amplitude=1.2 * paper.max_force), 0.05)
    assert res.any_flow_saturation and res.first_flow_saturation is not None
    assert np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.F))
    assert res.F.max() <= paper.max_force * (1 + 1e-9)
    assert np.any(res.flow_saturated)


# ------------------------------------------------------------------------------ signals


@pytest.mark.parametrize("kind", ["step", "sine", "sawtooth", "square", "filtered_step"])
def test_recorded_reference_matches_its_definition(paper, kind):
    ref = Reference(kind, amplitude=3.0, period=0.02, offset=-1.0, delay=0.013)
    res = simulate(paper_plant(), 0.0, ref, 0.1, n_points=1001)
    np.testing.assert_allclose(res.r, ref.value(res.t), rtol=1e-12, atol=1e-12)
    assert np.all(res.r[res.t < 0.013] == -1.0)


def test_load_force_on_a_rigid_load_is_an_output_disturbance(paper):
    res = simulate(paper, 0.0, Reference("step", amplitude=0.0), 0.1,
                   disturbance=Disturbance(load_force=50.0, load_time=0.03), n_points=101)
    np.testing.assert_allclose(res.F, np.where(res.t >= 0.03, 50.0, 0.0), atol=0.0)


def test_load_force_on_a_mass_load_pushes_the_piston(physical):
    res = simulate(physical, 0.0, Reference("step", amplitude=0.0), 2.0,
                   disturbance=Disturbance(load_force=500.0, load_time=0.0), n_points=201)
    # with the valve shut the oil column and spring share the load: piston moves back
    assert res.x[-1, 0] < 0.0 and res.F[-1] > 0.0


def test_controller_states_are_reported_in_the_given_coordinates(paper):
    # an H-infinity-like controller in a badly scaled realization (simulated in a balanced one)
    K = control.ss([[-0.2, 0.0, 0.0], [3e4, -600.0, 0.0], [0.0, 5e3, -4000.0]],
                   [[1.0], [0.0], [0.0]], [[0.0, 0.0, 2e6]], [[0.0]])
    res = simulate(paper, K, Reference("step", 1.0), 0.05, n_points=501)
    u = res.xk @ np.asarray(K.C).ravel()
    np.testing.assert_allclose(u, res.u, rtol=1e-7, atol=1e-9 * np.abs(res.u).max())


def test_result_is_frozen_with_read_only_arrays(paper, pid_paper):
    res = simulate(paper, pid_paper, "step", 0.01, n_points=11)
    assert isinstance(res, SimulationResult)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.t = None  # type: ignore[misc]
    with pytest.raises(ValueError):
        res.F[0] = 1.0


# ------------------------------------------------------------------------------ metrics


def test_metrics_of_a_first_order_step_response():
    T, tf = 0.1, 2.0
    t = np.linspace(0.0, tf, 200_001)
    F = 1.0 - np.exp(-t / T)
    m = compute_metrics(t, np.ones_like(t), F, 3.0 * np.exp(-t / T), Reference("step"))
    assert m.iae == pytest.approx(T * (1 - math.exp(-tf / T)), rel=QUADRATURE_RTOL)
    assert m.itae == pytest.approx(T * T - (T * T + T * tf) * math.exp(-tf / T),
                                   rel=QUADRATURE_RTOL)
    assert m.rms_error == pytest.approx(math.sqrt(T / 2 * (1 - math.exp(-2 * tf / T)) / tf),
                                        rel=QUADRATURE_RTOL)
    assert m.overshoot == 0.0
    assert m.settling_time == pytest.approx(T * math.log(50.0), abs=t[1] - t[0])
    assert m.steady_state_error == pytest.approx(math.exp(-tf / T), rel=1e-12)
    assert m.peak_u == 3.0


def test_overshoot_of_an_underdamped_second_order_response():
    zeta, wn = 0.3, 10.0
    t = np.linspace(0.0, 5.0, 100_001)
    G = control.tf([wn * wn], [1.0, 2 * zeta * wn, wn * wn])
    F = np.asarray(control.step_response(G, t).outputs).reshape(-1)
    m = compute_metrics(t, np.ones_like(t), F, F, Reference("step"))
    expected = 100.0 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta * zeta))
    assert m.overshoot == pytest.approx(expected, rel=1e-6)


def test_simulated_first_order_loop_has_the_analytic_metrics():
    # integrator plant 1/s with gain 1/T: closed loop 1/(T s + 1)
    T = 0.05
    res = simulate(control.tf([1.0], [1.0, 0.0]), 1.0 / T, Reference("step", 1.0), 1.0,
                   n_points=100_001)
    assert res.metrics.iae == pytest.approx(T * (1 - math.exp(-1.0 / T)), rel=1e-6)
    assert res.metrics.settling_time == pytest.approx(T * math.log(50.0), abs=2e-5)


def test_periodic_steady_state_error_is_the_last_period_rms():
    t = np.linspace(0.0, 3.0, 30_001)
    ref = Reference("sine", amplitude=1.0, period=1.0)
    r = ref.value(t)
    m = compute_metrics(t, r, 0.9 * r, r, ref)
    assert m.steady_state_error == pytest.approx(0.1 / math.sqrt(2), rel=1e-6)
    assert math.isnan(m.overshoot) and math.isnan(m.settling_time)


#: The compiled one-pass metrics against the numpy definition: the same trapezoidal sums, summed
#: in a different order (round-off only).
SUMMATION_RTOL = 1e-12
#: F = A P_L is recorded from the same state: round-off only.
RECORD_RTOL = 1e-12


def _numpy_metrics(t, r, F, u, t0, r_final, step, band):
    """The step metrics by their definitions, in plain numpy (the compiled pass must agree)."""
    trap = lambda y: float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))
    e = r - F
    after = t >= t0
    dev = F[after] - r_final
    outside = np.abs(dev) > band * abs(step)
    if not outside.any():
        settle = 0.0
    elif outside[-1]:
        settle = math.inf
    else:
        settle = float(t[after][np.nonzero(outside)[0][-1] + 1] - t0)
    return (trap(np.abs(e)), trap(np.clip(t - t0, 0.0, None) * np.abs(e)),
            math.sqrt(trap(e * e) / (t[-1] - t[0])),
            max(0.0, float(np.max(dev * np.sign(step)))) / abs(step) * 100.0, settle,
            r_final - F[-1], float(np.max(np.abs(u))))


@pytest.mark.parametrize("seed", range(5))
def test_compiled_metrics_match_their_numpy_definition(seed):
    rng = np.random.default_rng(seed)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(1e-3, 1e-2, 400))])
    ref = Reference("step", amplitude=float(rng.uniform(0.5, 2.0)), offset=float(rng.normal()),
                    delay=float(rng.uniform(0.0, 1.0)))
    r = ref.value(t)
    F = ref.offset + ref.amplitude * (1 - np.exp(-t / 0.3)) * (t >= ref.delay) \
        + 0.05 * rng.normal(size=t.size)
    u = rng.normal(size=t.size)
    m = compute_metrics(t, r, F, u, ref, settle_band=0.1)
    expected = _numpy_metrics(t, r, F, u, ref.delay, ref.offset + ref.amplitude,
                              ref.amplitude, 0.1)
    got = (m.iae, m.itae, m.rms_error, m.overshoot, m.settling_time, m.steady_state_error,
           m.peak_u)
    np.testing.assert_allclose(got, expected, rtol=SUMMATION_RTOL)


def test_rigid_load_integrates_only_pressure_and_spool(paper, pid_paper):
    res = simulate(paper, pid_paper, Reference("step", 100.0), 0.05, n_points=51)
    assert res.state_names == ("P_L", "x_v") and res.x.shape == (51, 2)
    np.testing.assert_allclose(res.F, paper.A * res.x[:, 0], rtol=RECORD_RTOL)


# ------------------------------------------------------------------------------ errors


def test_divergence_raises_naming_time_and_state():
    with pytest.raises(SimulationError, match=r"t = .* s.*x\[0\]="):
        simulate(paper_plant(), -1e9, Reference("step", 1.0), 10.0)


def test_leaving_the_physical_pressure_range_raises(physical, pid_physical):
    with pytest.raises(SimulationError, match=r"t = .*physical range.*P_L="):
        simulate(physical, pid_physical, Reference("step", 100.0), 0.5,
                 disturbance=Disturbance(load_force=-5e5, load_time=0.1))


@pytest.mark.parametrize("kwargs, match", [
    ({"t_final": -1.0}, "t_final"), ({"rtol": 0.5}, "rtol"), ({"n_points": 1}, "n_points"),
    ({"saturation": -1.0}, "saturation"), ({"sample_time": 0.0}, "sample_time"),
    ({"discretization": "foh"}, "discretization"), ({"reference": "ramp"}, "kind"),
])
def test_bad_arguments_raise_input_errors(paper, pid_paper, kwargs, match):
    args = {"reference": "step", "t_final": 0.1}
    args.update(kwargs)
    ref = args.pop("reference")
    tf = args.pop("t_final")
    with pytest.raises(InputError, match=match):
        simulate(paper, pid_paper, ref, tf, **args)


def test_bad_controllers_raise_input_errors(paper):
    with pytest.raises(InputError, match="SISO"):
        controller_statespace(control.ss([[-1.0]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]]))
    with pytest.raises(InputError, match="continuous"):
        controller_statespace(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.01))
    with pytest.raises(InputError):
        simulate(paper, "not a controller", "step", 0.1)


def test_reference_validation():
    with pytest.raises(InputError, match="period"):
        Reference("sine", period=0.0)
    with pytest.raises(InputError, match="amplitude"):
        Reference("step", amplitude=float("nan"))
