"""Discrete H∞ norm and discrete synthesis (hinf_lmi.discrete_norm, hinf_lmi.discrete)."""

from __future__ import annotations

import re
from pathlib import Path

import control as ct
import numpy as np
import pytest

import hinf_lmi
from hinf_lmi.discrete import (
    bilinear_to_discrete,
    closed_loop_discrete,
    discrete_generalized_plant,
    hinfsyn_discrete,
    margins_discrete,
    mixsyn_discrete,
    sb10dd_feasible,
)
from hinf_lmi.discrete_norm import bilinear_to_continuous, hinf_norm_discrete, hinf_norm_discrete_result
from hinf_lmi.errors import DiscreteTimeError, InfeasibleError, InputError, SolverError

DATA = Path(__file__).resolve().parents[1] / "data"

#: The dense grid (20001 points on [0, π]) misses the true peak by at most this relative amount for the
#: random 5-state systems below (peaks are at least 1e-2 wide in θ); the norm must not be below the grid maximum.
GRID_RTOL = 1e-6
#: Agreement with control.linfnorm (SLICOT AB13DD, tolerance 1e-10 there and here).
LINFNORM_RTOL = 1e-8
#: SB10DD.res prints 4 decimals: half a unit of the last printed digit.
PRINTED_ATOL = 0.5e-4
#: The brief's bound on |γ_opt(LMI) − γ_opt(SB10DD)| / γ_opt; Clarabel stops at "AlmostSolved" (gap ~1e-6) on
#: this example (measured 3.5e-5).
LMI_VS_RICCATI_RTOL = 1e-4
#: GNU Octave pkg-control inst/hinfsyn.m, optimal discrete test: controller entries within 1e-1, γ within 1e-3
#: (absolute) of 111.294.  Octave's bisection (tolgam 1e-4) ends at some γ inside a bracket of relative width
#: 1e-4 around the optimum, and the controller entries move by ~5 per unit relative γ there; our γ_opt is
#: accurate to 1e-7, so we design 1e-5 above it (inside Octave's bracket).
OCTAVE_K_ATOL = 1e-1
OCTAVE_GAMMA_ATOL = 1e-3
OCTAVE_BACKOFF = 1 + 1e-5
#: Sampling the paper problem at 1 kHz (ZOH plant, Tustin weights) moves γ_opt from the continuous one by less
#: than this: the loop's bandwidth is ~3 decades below the Nyquist frequency, and the bisection tolerances
#: (1e-7 relative) dominate (measured 5e-8).
PAPER_DISCRETE_RTOL = 1e-6
#: SB10DD calls of the Riccati route's γ search on the paper problem at 1 kHz (measured 2: SB10DD feasible at
#: est·(1 + 5e-8), not at est·(1 − 5e-8); a bisection from a grid takes 30–40).
MAX_GAMMA_SEARCH_CALLS = 5
#: Two routes on the same discrete problem agree on γ_opt to this (SB10DD bisection stops at 1e-7 relative; the
#: LMI γ is certified to ~1e-7 on this problem).
ROUTES_RTOL = 1e-6


def read_sb10dd():
    """SB10DD.dat (SLICOT-Reference examples/data) and the matrices printed in SB10DD.res."""
    toks = " ".join(DATA.joinpath("SB10DD.dat").read_text().splitlines()[1:]).split()
    n, m, p, ncon, nmeas = map(int, toks[:5])
    v = np.array(toks[5:], dtype=float)
    sizes = [(n, n), (n, m), (p, n), (p, m)]
    mats, k = [], 0
    for r, c in sizes:
        mats.append(v[k:k + r * c].reshape(r, c))
        k += r * c
    gamma, tol = v[k], v[k + 1]
    res = DATA.joinpath("SB10DD.res").read_text()
    blocks = re.split(r"The controller \w+ matrix \w+ is|The controller matrix DK is|The estimated", res)
    num = [np.array([[float(x) for x in ln.split()] for ln in b.strip().splitlines() if ln.strip()])
           for b in blocks[1:5]]
    return (n, m, p, ncon, nmeas), mats, gamma, tol, num


@pytest.fixture(scope="module")
def sb10dd_example():
    dims, (A, B, C, D), gamma, _, expected = read_sb10dd()
    return ct.ss(A, B, C, D, 1.0), dims, gamma, expected


@pytest.fixture(scope="module")
def paper_1khz(paper_problem):
    G, W1, W2, W3 = paper_problem
    Ts = 1e-3
    return (ct.c2d(G, Ts, "zoh"), ct.c2d(W1, Ts, "tustin"), float(W2.num[0][0][0] / W2.den[0][0][0]),
            ct.c2d(W3, Ts, "tustin"))


# ---------------------------------------------------------------------------------------------------------
# norm
# ---------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(6))
def test_norm_against_dense_grid_and_linfnorm(seed):
    np.random.seed(seed)
    s = ct.drss(5, 2, 3)
    s = ct.ss(s.A * 0.95, s.B, s.C, s.D, 0.01)  # keep poles off the unit circle
    norm, w = hinf_norm_discrete(s)
    th = np.linspace(0.0, np.pi, 20001)
    fr = s(np.exp(1j * th))
    grid = max(np.linalg.svd(fr[:, :, k], compute_uv=False)[0] for k in range(th.size))
    assert norm >= grid * (1 - 1e-12)
    assert norm <= grid * (1 + GRID_RTOL)
    # the peak is attained at the reported frequency
    peak = np.linalg.svd(s(np.exp(1j * w * 0.01)), compute_uv=False)[0]
    assert peak == pytest.approx(norm, rel=1e-9)
    if hasattr(ct, "linfnorm"):
        assert norm == pytest.approx(ct.linfnorm(s)[0], rel=LINFNORM_RTOL)


def test_norm_nyquist_peak_and_static_gain():
    g = ct.ss([[-0.9]], [[1.0]], [[1.0]], [[0.0]], 0.5)  # peak 10 at z = −1
    n, w = hinf_norm_discrete(g)
    assert n == pytest.approx(10.0, rel=1e-10)
    assert w == pytest.approx(np.pi / 0.5)
    assert hinf_norm_discrete(ct.ss([], [], [], [[3.0, 4.0]], 0.1))[0] == pytest.approx(5.0)


def test_norm_unstable_is_inf():
    r = hinf_norm_discrete_result(ct.ss([[1.2]], [[1.0]], [[1.0]], [[0.0]], 0.1))
    assert r.norm == np.inf and not r.stable and r.spectral_radius == pytest.approx(1.2)
    assert hinf_norm_discrete(ct.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]], 0.1))[0] == np.inf
    assert hinf_norm_discrete(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], 0.1))[0] == np.inf


def test_norm_rejects_continuous_and_unspecified_dt():
    with pytest.raises(DiscreteTimeError, match="continuous-time"):
        hinf_norm_discrete(ct.tf([1.0], [1.0, 1.0]))
    with pytest.raises(InputError, match="unspecified sample time"):
        hinf_norm_discrete(ct.tf([1.0], [1.0, 0.5], True))


def test_bilinear_round_trip():
    np.random.seed(3)
    s = ct.drss(4, 2, 2)
    s = ct.ss(s.A * 0.9, s.B, s.C, s.D, 0.2)
    back = bilinear_to_discrete(bilinear_to_continuous(s), 0.2)
    z = np.exp(1j * np.linspace(0.1, 3.0, 7))
    assert np.allclose(back(z), s(z), rtol=1e-10, atol=1e-12)


# ---------------------------------------------------------------------------------------------------------
# SB10DD example (SLICOT-Reference) and GNU Octave's discrete hinfsyn tests
# ---------------------------------------------------------------------------------------------------------
def test_sb10dd_example_matrices_to_printed_digits(sb10dd_example):
    P, (*_, ncon, nmeas), gamma, expected = sb10dd_example
    d = hinfsyn_discrete(P, nmeas, ncon, method="riccati", gamma=gamma)
    for got, exp in zip((d.K.A, d.K.B, d.K.C, d.K.D), expected):
        assert got.shape == exp.shape
        np.testing.assert_allclose(got, exp, rtol=0, atol=PRINTED_ATOL)
    assert d.status == "ok" and d.K.dt == 1.0
    assert d.gamma <= gamma


def test_sb10dd_example_gamma_opt_lmi_matches_riccati(sb10dd_example):
    P, (*_, ncon, nmeas), gamma, _ = sb10dd_example
    ric = hinfsyn_discrete(P, nmeas, ncon, method="riccati")
    lmi = hinfsyn_discrete(P, nmeas, ncon, method="lmi", lmi_form="z")
    print(f"SB10DD example: γ_opt riccati {ric.gamma_opt:.8f}, lmi(z) {lmi.gamma_opt:.8f}")
    assert lmi.gamma_opt == pytest.approx(ric.gamma_opt, rel=LMI_VS_RICCATI_RTOL)
    assert ric.status == "ok" and lmi.status == "ok"
    # the example's γ is the optimum to its printed digits
    assert ric.gamma_opt <= gamma
    assert ric.gamma_opt > 111.29


def test_sb10dd_spurious_success_is_rejected(sb10dd_example):
    """SB10DD returns a controller at γ = 50 although Z is indefinite and the loop unstable."""
    P, (*_, ncon, nmeas), _, _ = sb10dd_example
    ok, info = sb10dd_feasible(P, nmeas, ncon, 50.0)
    assert not ok and "indefinite" in info["reason"]


def test_octave_optimal_discrete_case(sb10dd_example):
    P, (*_, ncon, nmeas), _, expected = sb10dd_example
    d = hinfsyn_discrete(P, nmeas, ncon, method="riccati", backoff=OCTAVE_BACKOFF)
    for got, exp in zip((d.K.A, d.K.B, d.K.C, d.K.D), expected):
        np.testing.assert_allclose(got, exp, rtol=0, atol=OCTAVE_K_ATOL)
    assert d.gamma == pytest.approx(111.294, abs=OCTAVE_GAMMA_ATOL)


def test_gamma_below_optimum_is_infeasible(sb10dd_example):
    P, (*_, ncon, nmeas), _, _ = sb10dd_example
    with pytest.raises(InfeasibleError, match="below"):
        hinfsyn_discrete(P, nmeas, ncon, gamma=100.0)


# ---------------------------------------------------------------------------------------------------------
# paper problem at 1 kHz
# ---------------------------------------------------------------------------------------------------------
def test_paper_problem_1khz_both_routes(paper_problem, paper_1khz):
    Gd, W1d, W2, W3d = paper_1khz
    g_cont = hinf_lmi.mixsyn(*paper_problem, method="riccati").gamma_opt
    ric = mixsyn_discrete(Gd, W1d, W2, W3d, method="riccati")
    lmi = mixsyn_discrete(Gd, W1d, W2, W3d, method="lmi")
    print(f"paper problem at 1 kHz: γ_opt riccati {ric.gamma_opt:.8f}, lmi {lmi.gamma_opt:.8f} "
          f"({lmi.diagnostics['lmi_form']})")
    for d in (ric, lmi):
        assert d.status == "ok"
        assert d.K.dt == 1e-3
        assert round(d.gamma_opt, 4) == 4.9748
        assert d.gamma_opt == pytest.approx(g_cont, rel=PAPER_DISCRETE_RTOL)
        assert d.gamma <= d.gamma_b * (1 + 1e-6)
    assert lmi.gamma_opt == pytest.approx(ric.gamma_opt, rel=ROUTES_RTOL)
    # the γ search: SB10AD's estimate on the Cayley image, confirmed by SB10DD just above and refuted just below
    assert ric.diagnostics["gamma_opt_source"] == "sb10dd"
    assert ric.diagnostics["sb10dd_calls"] <= MAX_GAMMA_SEARCH_CALLS


def test_paper_problem_generalized_plant_matches_loop(paper_1khz):
    """The discrete augw plant closed with K gives [W1 S; W2 K S; W3 T] of the sampled loop."""
    Gd, W1d, W2, W3d = paper_1khz
    gp = discrete_generalized_plant(Gd, W1d, W2, W3d)
    K = ct.ss([[0.9]], [[1.0]], [[5.0]], [[2.0]], 1e-3)
    cl = closed_loop_discrete(gp.P, K, gp.nmeas, gp.ncon)
    z = np.exp(1j * np.array([0.001, 0.05, 1.0]))
    L = Gd(z) * K(z)
    S = 1.0 / (1.0 + L)
    ref = np.vstack([W1d(z) * S, W2 * K(z) * S, W3d(z) * L * S])
    assert np.allclose(cl(z)[:, 0, :], ref, rtol=1e-8)


#: margins_discrete against control.margin (frequency-response based, its own polishing: ~1e-8 relative) and
#: against the loop evaluated on the unit circle at the reported crossovers.
MARGIN_RTOL = 1e-6
#: The phase at a reported phase crossover is ±180° to this (degrees; crossovers are polished to ~1e-10 rad/s).
PHASE_ATOL_DEG = 1e-4


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:stability_margins:UserWarning")
def test_margins_discrete(paper_1khz):
    G2 = ct.c2d(ct.tf([1.0], [1.0, 1.0, 0.0]), 0.01)
    K2 = ct.c2d(ct.tf([2.0, 1.0], [1.0, 4.0]), 0.01, "tustin")
    m = margins_discrete(G2, K2)
    gm, pm, wpc, wgc = ct.margin(ct.tf(G2) * ct.tf(K2))
    assert m.gm_db == pytest.approx(20 * np.log10(gm), rel=MARGIN_RTOL)
    assert m.wc_phase == pytest.approx(wpc, rel=MARGIN_RTOL)
    assert m.pm_deg == pytest.approx(pm, rel=MARGIN_RTOL)
    assert m.wc_gain == pytest.approx(wgc, rel=MARGIN_RTOL)
    # the sampled paper loop (near pole-zero cancellations at z ≈ 1, where control.margin falls back to a grid
    # and reports a phase crossover at 0.125 rad/s with phase −118°): check against the loop itself
    Gd = paper_1khz[0]
    Kd = mixsyn_discrete(*paper_1khz).K
    m = margins_discrete(Gd, Kd)
    L = Gd(np.exp(1j * m.wc_phase * 1e-3)) * Kd(np.exp(1j * m.wc_phase * 1e-3))
    assert abs(abs(np.degrees(np.angle(L))) - 180.0) <= PHASE_ATOL_DEG
    assert m.gm_db == pytest.approx(-20 * np.log10(abs(L)), rel=MARGIN_RTOL)
    th = np.linspace(1e-5, np.pi, 200001)
    Lg = Gd(np.exp(1j * th)) * Kd(np.exp(1j * th))
    assert np.max(np.abs(Lg)) < 1.0 and m.pm_deg == np.inf  # |L| < 1 everywhere: no gain crossover
    with pytest.raises(InputError, match="different sample times"):
        margins_discrete(Gd, ct.c2d(ct.tf([1.0], [1.0, 1.0]), 2e-3))


# ---------------------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------------------
def test_continuous_plant_rejected(paper_problem):
    gp = hinf_lmi.generalized_plant(*paper_problem)
    with pytest.raises(InputError, match="unspecified sample time"):
        hinfsyn_discrete(ct.ss(gp.P.A, gp.P.B, gp.P.C, gp.P.D, True), gp.nmeas, gp.ncon)
    with pytest.raises(DiscreteTimeError, match="continuous-time"):
        hinfsyn_discrete(gp.P, gp.nmeas, gp.ncon)
    with pytest.raises(DiscreteTimeError, match="continuous-time"):
        mixsyn_discrete(*paper_problem)


def test_discrete_plant_through_the_public_entry_points(paper_1khz):
    """hinfsyn and mixsyn take discrete-time plants to the discrete route (the controller shares dt); the
    continuous pipeline itself refuses them."""
    from hinf_lmi.pipeline import continuous_hinfsyn

    gp = discrete_generalized_plant(*paper_1khz)
    d = hinf_lmi.hinfsyn(gp.P, gp.nmeas, gp.ncon)
    assert d.status == "ok" and d.K.dt == gp.P.dt
    m = hinf_lmi.mixsyn(*paper_1khz)
    assert m.status == "ok" and m.K.dt == gp.P.dt and abs(m.gamma_opt - d.gamma_opt) <= 1e-6 * d.gamma_opt
    with pytest.raises(DiscreteTimeError, match="discrete-time"):
        continuous_hinfsyn(gp.P, gp.nmeas, gp.ncon)


#: The z form's γ_opt on the SB10DD example is not certified (Clarabel stops at AlmostSolved, 3.5e-5 from SB10DD);
#: the bilinear form's is: they agree to the z form's accuracy.
FORMS_AGREEMENT_RTOL = 1e-4


@pytest.mark.slow
def test_lmi_forms(sb10dd_example, paper_1khz):
    """The bilinear form maps the plant to continuous time, where the LMI method's general projected LMIs take the
    SB10DD example's non-square D21; it agrees with the z form's γ_opt; "auto" uses the z form there."""
    P, (*_, ncon, nmeas), _, _ = sb10dd_example
    bil = hinfsyn_discrete(P, nmeas, ncon, method="lmi", lmi_form="bilinear")
    assert bil.status == "ok" and bil.diagnostics["lmi_form"] == "bilinear"
    d = hinfsyn_discrete(P, nmeas, ncon, method="lmi")
    assert abs(bil.gamma_opt - d.gamma_opt) <= FORMS_AGREEMENT_RTOL * d.gamma_opt
    assert d.diagnostics["lmi_form"] == "z" and d.status == "ok"
    # on the sampled paper problem (poles at z = 1 − 3e-6) "auto" uses the bilinear form; the z form is badly
    # conditioned there: Clarabel either fails or stops early, and whatever it returns is still verified
    gp = discrete_generalized_plant(*paper_1khz)
    assert hinfsyn_discrete(gp.P, gp.nmeas, gp.ncon, method="lmi").diagnostics["lmi_form"] == "bilinear"
    try:
        z = hinfsyn_discrete(gp.P, gp.nmeas, gp.ncon, method="lmi", lmi_form="z")
    except SolverError as exc:
        print(f"z form on the 1 kHz paper problem: {exc}")
    else:
        print(f"z form on the 1 kHz paper problem: γ_opt {z.gamma_opt:.6f} (certified: "
              f"{z.diagnostics['gamma_certified']}), status {z.status}")
        assert z.status != "ok" or z.gamma <= z.gamma_b * (1 + 1e-6)


def test_continuous_weight_rejected(paper_problem, paper_1khz):
    Gd, W1d, W2, _ = paper_1khz
    with pytest.raises(DiscreteTimeError, match="W3 is continuous-time"):
        mixsyn_discrete(Gd, W1d, W2, paper_problem[3])


def test_different_sample_times_rejected(paper_1khz):
    Gd, W1d, W2, W3d = paper_1khz
    with pytest.raises(InputError, match="sample time"):
        mixsyn_discrete(Gd, ct.c2d(ct.tf([1.0], [1.0, 1.0]), 2e-3), W2)
    gp = discrete_generalized_plant(Gd, W1d, W2, W3d)
    with pytest.raises(InputError, match="different sample times"):
        closed_loop_discrete(gp.P, ct.ss([], [], [], [[1.0]], 2e-3), 1, 1)


@pytest.mark.parametrize("kw, msg", [({"method": "h2"}, "method"), ({"backoff": 1.0}, "backoff"),
                                     ({"gamma": -1.0}, "gamma"), ({"lmi_form": "s"}, "lmi_form")])
def test_bad_options(sb10dd_example, kw, msg):
    P = sb10dd_example[0]
    with pytest.raises(InputError, match=msg):
        hinfsyn_discrete(P, 2, 2, **kw)
