"""The sampled loop's I/O (experiments.simulation.closed_loop.simulate): ADC quantisation, computation delay, DAC
saturation, and one-line errors for bad digital-I/O arguments."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.models.paper import paper_plant, tuned_weights
from experiments.simulation.closed_loop import Reference, simulate
from experiments.simulation.layout import SMP_APPLIED, SMP_E, SMP_T, SMP_U
from hinf_lmi import mixsyn
from hinf_lmi.errors import InputError

TS = 1e-3
#: 16 bits on ±3276.8 N: LSB = 0.1 N exactly representable ratios, so e/LSB must be integers to round-off.
ADC_BITS, ADC_RANGE = 16, 3276.8
LSB = 2 * ADC_RANGE / 2 ** ADC_BITS
#: Round-off of e/LSB for |e| ≤ 1000 N (10⁴ LSB): a few ulps of 1e4.
INTEGER_ATOL = 1e-8
#: Two runs integrated over the same first sample interval from rest with the same held command agree to the
#: integrator's tolerance (rtol 1e-8 on ~N forces).
SHIFT_RTOL = 1e-6
STEP = Reference("step", 1000.0, 1.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def K():
    W = tuned_weights()
    d = mixsyn(paper_plant(), W["W1"], W["W2"], W["W3"], method="lmi")
    assert d.status == "ok"
    return d.K


def test_quantisation_gives_multiples_of_the_lsb(K):
    q = simulate(paper_plant(), K, STEP, 0.2, sample_time=TS, adc_bits=ADC_BITS, adc_range=ADC_RANGE, n_points=201)
    ideal = simulate(paper_plant(), K, STEP, 0.2, sample_time=TS, n_points=201)
    eq, ei = q.samples[:, SMP_E] / LSB, ideal.samples[:, SMP_E] / LSB
    assert q.samples.shape[0] == 200 and np.allclose(q.samples[:, SMP_T], TS * np.arange(200))
    assert np.max(np.abs(eq - np.round(eq))) < INTEGER_ATOL
    assert len(np.unique(np.round(eq))) > 10          # the error moves, in whole LSBs
    assert np.max(np.abs(ei - np.round(ei))) > 0.1     # without the ADC it does not
    assert q.settings["adc_range"] == (-ADC_RANGE, ADC_RANGE)


def test_adc_clamps_to_its_range(K):
    # a range below the force reached: the ADC reads at most its top code, so e never drops below r − top
    q = simulate(paper_plant(), K, STEP, 0.5, sample_time=TS, adc_bits=8, adc_range=500.0, n_points=101)
    top = 500.0 - 1000.0 / 256
    assert np.min(q.samples[:, SMP_E]) >= 1000.0 - top - 1e-9


def test_one_sample_delay_shifts_the_response(K):
    kw = dict(sample_time=TS, n_points=401)  # outputs every 0.05 ms: 20 per sample
    d0 = simulate(paper_plant(), K, STEP, 0.02, **kw)
    d1 = simulate(paper_plant(), K, STEP, 0.02, delay_samples=1, **kw)
    s0, s1 = d0.samples, d1.samples
    assert s1[0, SMP_APPLIED] == 0.0 and s0[0, SMP_APPLIED] == s0[0, SMP_U] != 0.0
    assert s1[1, SMP_APPLIED] == s1[0, SMP_U] == s0[0, SMP_U]
    assert np.array_equal(s1[1:, SMP_APPLIED], s1[:-1, SMP_U])
    first = d0.t <= TS
    assert np.all(d1.F[first & (d1.t < TS)] == 0.0) and np.max(np.abs(d0.F[first])) > 0
    shifted = np.interp(d0.t[first] + TS, d1.t, d1.F)
    assert np.allclose(shifted, d0.F[first], rtol=SHIFT_RTOL, atol=SHIFT_RTOL * np.max(np.abs(d0.F[first])))


def test_dac_saturation_clamps_the_held_command(K):
    free = simulate(paper_plant(), K, STEP, 0.2, sample_time=TS, n_points=401)
    lim = 0.3 * free.metrics.peak_u
    sat = simulate(paper_plant(), K, STEP, 0.2, sample_time=TS, saturation=lim, delay_samples=1, n_points=401)
    assert np.max(np.abs(sat.u)) <= lim and np.isclose(np.max(np.abs(sat.u)), lim)
    assert sat.n_input_saturated_steps > 0
    assert np.max(np.abs(sat.samples[:, SMP_APPLIED])) > lim   # the controller asked for more


@pytest.mark.parametrize("kw, word", [
    ({"sample_time": TS, "adc_bits": 0, "adc_range": 100.0}, "adc_bits"),
    ({"sample_time": TS, "adc_bits": 12}, "adc_range"),
    ({"sample_time": TS, "adc_bits": 12, "adc_range": (5.0, -5.0)}, "adc_range"),
    ({"sample_time": TS, "delay_samples": -1}, "delay_samples"),
    ({"sample_time": TS, "delay_samples": 0.5}, "delay_samples"),
    ({"adc_bits": 12, "adc_range": 100.0}, "sample_time"),
    ({"delay_samples": 1}, "sample_time"),
])
def test_bad_digital_io_is_one_line(K, kw, word):
    with pytest.raises(InputError, match=word) as exc:
        simulate(paper_plant(), K, STEP, 0.01, **kw)
    assert "\n" not in str(exc.value)


#: The compiled loop against an exact sampled-data recursion of the LTI plant.  The controller only sees the
#: quantised force, so its input and output are exact up to the round-off of two realisations of the same
#: controller (measured: Δe = 0, Δu / max|u| = 9e-16); the integrator's error (rtol 1e-8) would have to move a
#: force sample across a quantiser threshold to show.
RECURSION_RTOL = 1e-9


def test_sampled_lti_loop_matches_the_exact_recursion(K):
    """On a linear plant the sampled loop is exactly ZOH(G) with the Tustin controller, the quantiser, the delay
    line and the clamp: an independent recursion must give the same samples."""
    import control as ct

    bits, rng, delay, n = 10, 2000.0, 2, 300
    free = simulate(paper_plant(), K, STEP, n * TS, sample_time=TS, n_points=n + 1)
    lim = 0.5 * free.metrics.peak_u
    res = simulate(paper_plant(), K, STEP, n * TS, sample_time=TS, adc_bits=bits, adc_range=rng,
                   delay_samples=delay, saturation=lim, n_points=n + 1)
    Gd = ct.c2d(ct.ss(paper_plant()), TS, "zoh")
    Kd = ct.c2d(ct.ss(K), TS, "tustin")
    Ag, Bg, Cg = (np.asarray(M, dtype=float) for M in (Gd.A, Gd.B, Gd.C))
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float) for M in (Kd.A, Kd.B, Kd.C, Kd.D))
    lsb = 2 * rng / 2 ** bits
    x, xk, line = np.zeros(Ag.shape[0]), np.zeros(Ak.shape[0]), [0.0] * delay
    e_py, u_py = [], []
    for _ in range(res.samples.shape[0]):
        f = float((Cg @ x)[0])
        fq = min(max(-rng + lsb * np.floor((f + rng) / lsb + 0.5), -rng), rng - lsb)
        e = 1000.0 - fq
        u = float((Ck @ xk)[0] + Dk[0, 0] * e)
        xk = Ak @ xk + Bk[:, 0] * e
        line.append(u)
        applied = line.pop(0)
        e_py.append(e)
        u_py.append(applied)
        x = Ag @ x + Bg[:, 0] * min(max(applied, -lim), lim)
    e_py, u_py = np.array(e_py), np.array(u_py)
    print("max |Δe| =", np.max(np.abs(res.samples[:, SMP_E] - e_py)), "max |Δu|/max|u| =",
          np.max(np.abs(res.samples[:, SMP_APPLIED] - u_py)) / np.max(np.abs(u_py)))
    assert np.max(np.abs(res.samples[:, SMP_E] - e_py)) <= RECURSION_RTOL * 1000.0
    assert np.max(np.abs(res.samples[:, SMP_APPLIED] - u_py)) <= RECURSION_RTOL * np.max(np.abs(u_py))
    assert np.max(np.abs(u_py)) > lim    # the clamp was active
