"""Tests of hinf_lmi.loops: closed-loop transfer functions and SISO margins.

References: pointwise frequency-response identities, python-control's ``stability_margins``
(polynomial method, reliable on the low-order well-scaled loops used here), ``bandwidth`` and
``disk_margins``, closed forms, and dense-grid sign-change counts on an independent evaluation.
"""

from __future__ import annotations

import dataclasses
import warnings

import control
import numpy as np
import pytest

from hinf_lmi.errors import DimensionError, DiscreteTimeError, InputError
from hinf_lmi.loops import BANDWIDTH_DB_DROP, LoopFunctions, LoopMargins, loop_functions, margins
from hinf_lmi.norms import hinf_norm

#: Frequency-response identities (S + T = I etc.) on small well-conditioned loops: round-off.
IDENTITY_RTOL = 1e-11
#: python-control's polynomial margins come from np.roots of products of the numerator and
#: denominator polynomials: accurate to ~1e-8 relative on these low-order loops.
POLY_RTOL = 1e-7
#: Absolute tolerance on margins in dB/deg (values near 0 have no meaningful relative error).
MARGIN_ATOL = 1e-6
#: Our crossovers are roots polished to machine precision: |L| - 1 and Im L / |L| at them.
ROOT_ATOL = 1e-11
#: control.bandwidth brackets on a grid and bisects with root_scalar's default xtol (2e-12 abs).
BANDWIDTH_RTOL = 1e-8
#: Disk margins: control.disk_margins on a grid that contains our peak frequency gives the same
#: minimum up to the round-off of two evaluations and our BS tolerance (2e-10).
DISK_RTOL = 1e-9
#: Closed forms (first-order T, static loops): round-off and the 2e-10 BS tolerance.
ANALYTIC_RTOL = 1e-9

s = control.tf("s")


def freq(sys: control.StateSpace | control.TransferFunction, w: np.ndarray) -> np.ndarray:
    """Frequency response (p, m, k) through python-control (independent evaluation)."""
    return np.atleast_3d(sys(1j * w, squeeze=False))


#: Textbook SISO loops (G, K) with well-separated crossings.
TEXTBOOK = {
    "integrator-lag": (1 / (s * (s + 1)), control.tf(2, 1)),
    "triple-lag": (1 / (s + 1) ** 3, control.tf(4, 1)),
    "three-poles": (10 / ((s + 1) * (s + 2) * (s + 3)), control.tf(1, 1)),
    "type1-lead": ((s + 3) / (s * (s + 1) * (s + 10)), control.tf(20, 1)),
    "resonant-unstable-cl": (1 / ((s**2 + 0.02 * s + 1) * (s + 1)), control.tf(0.5, 1)),
    "paper-plant-PI": (0.0119 / (s**2 + 563.33 * s + 1.809), 100 * (s + 1) / (s + 0.01)),
    "unstable-plant": (1 / ((s + 1) * (s - 1)), 3 * (s + 0.5) / (s + 10)),
    "nonminimum-phase": ((1 - 0.5 * s) / ((s + 1) * (s + 2)), 1.5 * (s + 1) / s),
    "feedthrough": ((s + 2) / (s + 1), 0.4 * (s + 5) / (s + 0.1)),
    "delay-pade": (control.tf(*control.pade(0.5, 3)) / (s + 1), control.tf(2.0, 1)),
}


def random_loops(count: int, seed: int):
    """Seeded random low-order SISO loops (plant 1..3 states, PI or lead controller)."""
    rng = np.random.default_rng(seed)
    loops = []
    for _ in range(count):
        n = int(rng.integers(1, 4))
        poles = -(10 ** rng.uniform(-1, 1, n))
        g = control.tf([10 ** rng.uniform(-0.5, 1.0)], np.poly(poles))
        if rng.random() < 0.5:
            k = control.tf([rng.uniform(0.2, 3.0), rng.uniform(0.05, 1.0)], [1.0, 0.0])  # PI
        else:
            z, p = 10 ** rng.uniform(-1, 0), 10 ** rng.uniform(0.3, 1.3)
            k = rng.uniform(0.5, 5.0) * control.tf([1.0, z], [1.0, p])  # lead
        loops.append((g, k))
    return loops


# ----------------------------------------------------------------------------------------
# loop functions
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "g, k",
    [
        (control.tf([2.0], [1.0, 3.0, 2.0]), control.tf([1.0, 1.0], [1.0, 0.0])),
        (
            control.ss(control.tf([[[1.0], [2.0]], [[1.0, 1.0], [3.0]]],
                                  [[[1.0, 2.0], [1.0, 3.0]], [[1.0, 4.0, 3.0], [1.0, 1.0]]])),
            control.ss([[-1.0]], [[1.0, 0.5]], [[1.0], [-0.5]], [[0.3, 0.0], [0.1, 0.2]]),
        ),
        (  # non-square plant: 2 outputs, 3 inputs; K: 3 x 2
            control.ss(-np.diag([1.0, 2.0, 5.0]), np.arange(9.0).reshape(3, 3) / 4 + 0.1,
                       np.array([[1.0, 0.0, 1.0], [0.0, 1.0, -1.0]]), np.zeros((2, 3))),
            control.ss([], [], [], [[0.5, 0.1], [0.0, 0.3], [0.2, -0.1]]),
        ),
    ],
    ids=["siso", "mimo-2x2", "nonsquare-2x3"],
)  # fmt: skip
def test_loop_function_identities(g, k) -> None:
    lf = loop_functions(g, k)
    assert isinstance(lf, LoopFunctions)
    for tfun in (lf.S, lf.T, lf.KS, lf.L):
        assert isinstance(tfun, control.StateSpace)
    gs, ks = control.ss(g), control.ss(k)
    assert lf.S.nstates == gs.nstates + ks.nstates  # no minreal
    w = np.array([0.03, 0.7, 2.0, 45.0])
    gj, kj = freq(gs, w), freq(ks, w)
    p = gs.noutputs
    for i in range(w.size):
        lj = gj[:, :, i] @ kj[:, :, i]
        sj = np.linalg.inv(np.eye(p) + lj)
        for got, want in (
            (freq(lf.L, w)[:, :, i], lj),
            (freq(lf.S, w)[:, :, i], sj),
            (freq(lf.T, w)[:, :, i], lj @ sj),
            (freq(lf.KS, w)[:, :, i], kj[:, :, i] @ sj),
        ):
            np.testing.assert_allclose(got, want, rtol=IDENTITY_RTOL, atol=IDENTITY_RTOL)
    # closed-loop poles = those of python-control's feedback interconnection
    ref = np.sort_complex(control.feedback(gs * ks, np.eye(p)).poles())
    np.testing.assert_allclose(np.sort_complex(lf.S.poles()), ref, rtol=1e-9)


def test_loop_functions_is_frozen_and_validates() -> None:
    lf = loop_functions(control.tf([1.0], [1.0, 1.0]), 2.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        lf.S = lf.T  # type: ignore[misc]
    with pytest.raises(DimensionError, match="K must have"):
        loop_functions(control.ss(control.tf([[[1.0], [1.0]]], [[[1.0, 1.0], [1.0, 2.0]]])), 1.0)
    with pytest.raises(InputError, match="ill-posed"):
        loop_functions(control.tf([1.0], [1.0]), control.tf([-1.0], [1.0]))
    with pytest.raises(DiscreteTimeError):
        loop_functions(control.tf([1.0], [1.0, -0.5], 0.1), 1.0)
    with pytest.raises(InputError, match="StateSpace"):
        loop_functions("G", 1.0)


# ----------------------------------------------------------------------------------------
# margins against python-control
# ----------------------------------------------------------------------------------------


def _compare_with_stability_margins(g, k, m: LoopMargins, label: str) -> None:
    gm, pm, _, wpc, wgc, _ = control.stability_margins(g * k)
    gm_db = 20 * np.log10(gm) if np.isfinite(gm) else np.inf
    if np.isinf(gm_db):
        assert m.gm_db == np.inf and np.isnan(m.wc_phase), label
    else:
        assert m.gm_db == pytest.approx(gm_db, rel=POLY_RTOL, abs=MARGIN_ATOL), label
        assert m.wc_phase == pytest.approx(wpc, rel=POLY_RTOL, abs=MARGIN_ATOL), label
    if np.isinf(pm):
        assert m.pm_deg == np.inf and np.isnan(m.wc_gain), label
    else:
        assert m.pm_deg == pytest.approx(pm, rel=POLY_RTOL, abs=MARGIN_ATOL), label
        assert m.wc_gain == pytest.approx(wgc, rel=POLY_RTOL), label


@pytest.mark.parametrize("name", sorted(TEXTBOOK))
def test_margins_match_stability_margins_textbook(name: str) -> None:
    g, k = TEXTBOOK[name]
    m = margins(g, k)
    _compare_with_stability_margins(g, k, m, name)
    lf = loop_functions(g, k)
    assert m.stable == np.all(np.real(control.feedback(g * k, 1).poles()) < 0)
    if m.stable:
        assert m.peak_S == pytest.approx(hinf_norm(lf.S)[0], rel=1e-12)
        assert m.peak_T == pytest.approx(hinf_norm(lf.T)[0], rel=1e-12)
        sm = control.stability_margins(g * k)[2]  # interior minima of |1 + L| only
        if np.isfinite(sm) and sm > 0:
            assert m.peak_S == pytest.approx(1 / sm, rel=POLY_RTOL)
    else:
        assert m.peak_S == m.peak_T == np.inf and np.isnan(m.bandwidth) and m.disk_margin == 0.0


def test_margins_match_stability_margins_random_loops() -> None:
    for i, (g, k) in enumerate(random_loops(40, seed=7)):
        _compare_with_stability_margins(g, k, margins(g, k), f"random loop {i}")


@pytest.mark.parametrize(
    "loop, n_gain, n_phase",
    [
        ((0.5 / s + 4 * s / (s**2 + 2 * s + 100)) / (s / 30 + 1) ** 2, 3, 1),
        ((0.5 / s + 6 * s / (s**2 + 2 * s + 100)) / (s / 3 + 1) ** 3, 1, 3),
    ],
    ids=["three-gain-crossovers", "three-phase-crossovers"],
)
def test_all_crossings_match_returnall_and_are_roots(loop, n_gain: int, n_phase: int) -> None:
    """Multiple crossings: all are found, and the worst (smallest |margin|) is reported."""
    m = margins(loop, 1.0)
    gms, pms, _, wpcs, wgcs, _ = control.stability_margins(loop, returnall=True)
    assert len(m.gain_crossovers) == len(wgcs) == n_gain
    assert len(m.phase_crossovers) == len(wpcs) == n_phase
    np.testing.assert_allclose(m.gain_crossovers, np.sort(wgcs), rtol=POLY_RTOL)
    np.testing.assert_allclose(m.phase_crossovers, np.sort(wpcs), rtol=POLY_RTOL)
    np.testing.assert_allclose(np.sort(m.pm_all_deg), np.sort(pms), rtol=POLY_RTOL)
    np.testing.assert_allclose(np.sort(m.gm_all_db), np.sort(20 * np.log10(gms)), rtol=POLY_RTOL)
    assert abs(m.pm_deg) == pytest.approx(np.min(np.abs(pms)), rel=POLY_RTOL)
    assert abs(m.gm_db) == pytest.approx(np.min(np.abs(20 * np.log10(gms))), rel=POLY_RTOL)
    lw = freq(loop, np.array(m.gain_crossovers))[0, 0]
    np.testing.assert_allclose(np.abs(lw), 1.0, atol=ROOT_ATOL)
    lw = freq(loop, np.array(m.phase_crossovers))[0, 0]
    np.testing.assert_allclose(lw.imag / np.abs(lw), 0.0, atol=ROOT_ATOL)
    assert np.all(lw.real < 0)


@pytest.mark.parametrize("zeta", [1e-2, 1e-3, 1e-4])
def test_crossings_near_lightly_damped_resonance(zeta: float) -> None:
    """A resonance pushes |L| above 1 on a band of relative width ~zeta: a grid would miss it."""
    g = 0.2 * 400 / ((s**2 + 2 * zeta * 20 * s + 400) * (s + 1))
    k = control.tf([2.0, 1.0], [1.0, 0.0])
    m = margins(g, k)
    w = np.concatenate((np.logspace(-3, 3, 20001), 20 * (1 + zeta * np.linspace(-20, 20, 4001))))
    w = np.unique(w)
    lw = freq(g * k, w)[0, 0]
    count = int(np.sum(np.diff(np.sign(np.abs(lw) - 1.0)) != 0))
    assert len(m.gain_crossovers) == count
    pcount = int(np.sum((np.diff(np.sign(lw.imag)) != 0) & (lw.real[:-1] < 0)))
    assert len(m.phase_crossovers) == pcount
    _compare_with_stability_margins(g, k, m, f"zeta={zeta}")


# ----------------------------------------------------------------------------------------
# bandwidth and disk margins
# ----------------------------------------------------------------------------------------


def test_bandwidth_first_order_closed_form_and_control() -> None:
    # L = a/s gives T = a/(s + a): |T| = |T(0)| 10^(-3/20) at w = a sqrt(10^(0.3) - 1)
    a = 7.0
    m = margins(control.tf([a], [1.0, 0.0]), 1.0)
    assert m.bandwidth == pytest.approx(a * np.sqrt(10 ** (-BANDWIDTH_DB_DROP / 10) - 1),
                                        rel=ANALYTIC_RTOL)  # fmt: skip
    for name, (g, k) in TEXTBOOK.items():
        mm = margins(g, k)
        if mm.stable:
            ref = control.bandwidth(control.feedback(g * k, 1))
            assert mm.bandwidth == pytest.approx(ref, rel=BANDWIDTH_RTOL), name


def test_disk_margin_matches_control_disk_margins() -> None:
    for name, (g, k) in TEXTBOOK.items():
        m = margins(g, k)
        if not m.stable:
            continue
        w = np.unique(np.concatenate((np.logspace(-3, 3, 601), [m.w_disk])))
        dm, dgm, dpm = control.disk_margins(g * k, w)
        assert m.disk_margin == pytest.approx(dm, rel=DISK_RTOL), name
        assert m.disk_pm_deg == pytest.approx(dpm, rel=DISK_RTOL), name
        if np.isfinite(dgm):
            assert m.disk_gm_db == pytest.approx(dgm, rel=DISK_RTOL), name
        else:
            assert m.disk_gm_db == np.inf


# ----------------------------------------------------------------------------------------
# special cases
# ----------------------------------------------------------------------------------------


def test_disk_margin_can_be_skipped() -> None:
    g, k = TEXTBOOK["type1-lead"]
    full, fast = margins(g, k), margins(g, k, disk=False)
    assert np.isnan(fast.disk_margin) and np.isnan(fast.disk_gm_db) and np.isnan(fast.w_disk)
    assert (fast.gm_db, fast.pm_deg, fast.peak_S, fast.bandwidth) == (
        full.gm_db, full.pm_deg, full.peak_S, full.bandwidth)  # fmt: skip


def test_static_loop() -> None:
    m = margins(2.0, 3.0)
    assert m.stable and m.gm_db == np.inf and m.pm_deg == np.inf
    assert np.isnan(m.wc_gain) and np.isnan(m.wc_phase)
    assert m.peak_S == pytest.approx(1 / 7, rel=ANALYTIC_RTOL)
    assert m.peak_T == pytest.approx(6 / 7, rel=ANALYTIC_RTOL)
    assert m.bandwidth == np.inf  # |T| never drops


def test_unit_feedthrough_uses_grid_fallback() -> None:
    # L = (s^2 + s + 4)/(s^2 + 2 s + 1): |L(j inf)| = 1 (Hamiltonian at level 1 undefined);
    # |L| = 1 at w^2 = 15/9
    m = margins((s**2 + s + 4) / (s**2 + 2 * s + 1), 1.0)
    assert m.gain_crossovers == pytest.approx((np.sqrt(15) / 3,), rel=ANALYTIC_RTOL)


def test_even_loop_lies_on_real_axis() -> None:
    # L(s) = 2/(s^2 - 1) = L(-s): L(s) - L(-s) vanishes identically (singular pencil); the Nyquist
    # curve is the negative real axis, the only reported phase crossover is w = 0
    m = margins(control.tf([2.0], [1.0, 0.0, -1.0]), 1.0)
    assert m.phase_crossovers == (0.0,)
    assert m.gm_db == pytest.approx(-20 * np.log10(2.0), rel=ANALYTIC_RTOL)
    assert not m.stable


def test_paper_design_barely_acts(reference_problems) -> None:
    """The seed paper's design: |S(0)| ~ 0.995, loop gain < 0.006, so |L| never crosses 1."""
    prob = next(p for p in reference_problems if p["name"] == "paper")
    tf = {key: control.tf(prob[key]["num"], prob[key]["den"]) for key in ("G", "W1", "W2", "W3")}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        k, _, _ = control.mixsyn(tf["G"], tf["W1"], tf["W2"], tf["W3"])
    m = margins(tf["G"], k)
    assert m.stable
    assert m.pm_deg == np.inf and np.isnan(m.wc_gain) and m.gain_crossovers == ()
    assert hinf_norm(loop_functions(tf["G"], k).L)[0] < 0.006
    s0 = abs(loop_functions(tf["G"], k).S(0.0))
    assert s0 == pytest.approx(0.995, abs=1e-3)
    assert m.peak_S == pytest.approx(max(1.0, s0), rel=1e-3)


def test_margins_rejects_mimo_with_explanation() -> None:
    num = [[[1.0], [0.0]], [[0.0], [1.0]]]
    den = [[[1.0, 1.0], [1.0]], [[1.0], [1.0, 2.0]]]
    g = control.ss(control.tf(num, den))
    with pytest.raises(InputError, match="SISO-only"):
        margins(g, np.eye(2))


def test_margins_result_is_frozen() -> None:
    m = margins(control.tf([1.0], [1.0, 1.0]), 1.0)
    assert isinstance(m, LoopMargins)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.gm_db = 0.0  # type: ignore[misc]
