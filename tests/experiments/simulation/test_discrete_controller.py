"""A discrete-time controller (``dt > 0``) run by experiments.simulation.closed_loop.simulate at its own rate:
against the exact sampled-data loop (ZOH plant, control.forced_response), against the same loop stepped by hand
with the ADC, the delay and the saturation, against simulate's own discretisation of a continuous controller, and
one-line errors."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from experiments.models.ehss import EHSSParams, linearize
from experiments.models.paper import paper_plant, paper_plant_tf, tuned_weights
from experiments.simulation.closed_loop import Reference, simulate, tustin_equivalent
from experiments.simulation.reference import simulate_reference
from experiments.studies.sampling import sampled_problem
from hinf_lmi import mixsyn, mixsyn_discrete
from hinf_lmi.errors import InputError

TS = 1e-3
T_FINAL = 0.2
#: The loop is linear and the plant input is held between samples, so at the sampling instants the continuous
#: simulation equals the ZOH-discretised loop exactly; the integrator (rtol 1e-10) is the only error (measured
#: 6e-15 of the peak force on the step).
EXACT_RTOL = 1e-9
#: Integrator tolerance of those runs.
RTOL = 1e-10
#: simulate discretises a continuous controller in a balanced realization; control.c2d of the design's own
#: realization is the same difference equation up to the rounding of the realization change (and rtol 1e-8 of
#: the integration on the nonlinear model, which is identical in both runs).
SAME_LOOP_RTOL = 1e-7
ADC_BITS, ADC_RANGE = 10, 2.0       # LSB 3.9e-3 N on a 1 N step: the quantisation is visible
DELAY = 1
SATURATION = 2.0e4                   # units of u; below the commands of the first samples of the 1 N step


@pytest.fixture(scope="module")
def direct():
    Gd, Wd, _ = sampled_problem(paper_plant_tf(), tuned_weights(), 1.0 / TS)
    d = mixsyn_discrete(Gd, Wd["W1"], Wd["W2"], Wd["W3"])
    assert d.status == "ok" and d.K.dt == TS
    return d.K


@pytest.fixture(scope="module")
def plant_d():
    """The paper-calibrated model's zero-force linearization, u → F, ZOH-sampled."""
    G = linearize(EHSSParams.paper_calibrated())
    return ct.c2d(ct.ss(G.A, G.B[:, :1], G.C[:1], G.D[:1, :1]), TS, "zoh")


def test_matches_the_exact_sampled_loop(direct, plant_d):
    res = simulate(EHSSParams.paper_calibrated(), direct, "step", T_FINAL, linear=True, n_points=201, rtol=RTOL)
    assert res.sample_time == TS and res.settings["discretization"] == "discrete controller"
    t = TS * np.arange(201)
    assert np.allclose(res.t, t, rtol=0, atol=1e-15)
    ref = ct.forced_response(ct.feedback(ct.series(direct, plant_d), 1), T=t, U=np.ones(t.size))
    assert np.max(np.abs(res.F - ref.outputs)) <= EXACT_RTOL * np.max(np.abs(ref.outputs))


def _by_hand(Kd, Gd, n, adc_bits, adc_range, delay, sat):
    """The sampled loop stepped by hand: F[k] = C x[k]; the ADC (mid-tread, clamped); u[k] = Kd(e[k]); the command
    applied from sample k + delay, clipped to ±sat, held until the next sample."""
    A, B, C = (np.asarray(M, dtype=float) for M in (Gd.A, Gd.B, Gd.C))
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in (Kd.A, Kd.B, Kd.C, Kd.D))
    lsb = 2 * adc_range / 2 ** adc_bits
    x, xk, queue = np.zeros(A.shape[0]), np.zeros(Ak.shape[0]), [0.0] * delay
    F = np.zeros(n)
    for k in range(n):
        F[k] = float((C @ x)[0])
        f = -adc_range + lsb * np.floor((F[k] + adc_range) / lsb + 0.5)
        f = min(max(f, -adc_range), adc_range - lsb)
        e = 1.0 - f
        u = float((Ck @ xk)[0] + Dk[0, 0] * e)
        xk = Ak @ xk + Bk[:, 0] * e
        queue.append(u)
        applied = float(np.clip(queue.pop(0), -sat, sat))
        x = A @ x + B[:, 0] * applied
    return F


def test_matches_the_loop_stepped_by_hand_with_adc_delay_and_saturation(direct, plant_d):
    res = simulate(EHSSParams.paper_calibrated(), direct, "step", T_FINAL, linear=True, n_points=201, rtol=RTOL,
                   adc_bits=ADC_BITS, adc_range=ADC_RANGE, delay_samples=DELAY, saturation=SATURATION)
    F = _by_hand(direct, plant_d, 201, ADC_BITS, ADC_RANGE, DELAY, SATURATION)
    assert res.n_input_saturated_steps > 0
    assert np.max(np.abs(res.F - F)) <= EXACT_RTOL * np.max(np.abs(F))


def test_equals_simulates_own_discretisation_on_the_nonlinear_model():
    W = tuned_weights()
    K = mixsyn(paper_plant(), W["W1"], W["W2"], W["W3"], method="lmi").K
    step = Reference("step", 1000.0, 1.0, 0.0, 0.0)
    own = simulate(EHSSParams.paper_calibrated(), K, step, T_FINAL, sample_time=TS, discretization="tustin")
    given = simulate(EHSSParams.paper_calibrated(), ct.c2d(K, TS, "tustin"), step, T_FINAL)
    assert np.max(np.abs(own.F - given.F)) <= SAME_LOOP_RTOL * np.max(np.abs(own.F))
    assert not given.linear


def test_tustin_equivalent_inverts_tustin():
    k = ct.ss([[-3.0, 1.0], [0.0, -50.0]], [[1.0], [2.0]], [[1.0, 0.5]], [[0.1]])
    back = tustin_equivalent(ct.c2d(k, TS, "tustin"))
    w = np.array([0.1, 10.0, 300.0])
    assert np.allclose(back(1j * w), k(1j * w), rtol=1e-9)


def test_one_line_errors(direct):
    p = EHSSParams.paper_calibrated()
    with pytest.raises(InputError, match="differs from the discrete controller's dt"):
        simulate(p, direct, "step", T_FINAL, sample_time=2e-3)
    with pytest.raises(InputError, match="already discrete"):
        simulate(p, direct, "step", T_FINAL, discretization="zoh")
    with pytest.raises(InputError, match="dt=True"):
        simulate(p, ct.ss(direct.A, direct.B, direct.C, direct.D, True), "step", T_FINAL)
    with pytest.raises(InputError, match="needs a continuous-time one"):
        simulate_reference(p, direct, "step", T_FINAL)
    for call in (lambda: simulate(p, direct, "step", T_FINAL, sample_time=2e-3),
                 lambda: simulate_reference(p, direct, "step", T_FINAL)):
        with pytest.raises(InputError) as exc:
            call()
        assert "\n" not in str(exc.value)
    # the same rate given explicitly is accepted
    assert simulate(p, direct, "step", 0.01, sample_time=1.0 / 1000.0, n_points=11).sample_time == TS
