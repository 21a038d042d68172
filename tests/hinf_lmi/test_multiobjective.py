"""Multi-objective H2/H∞/pole-region synthesis (Scherer, Gahinet & Chilali 1997): verified designs and sanity."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import control as ct
import numpy as np
import pytest

import hinf_lmi
from hinf_lmi.errors import InfeasibleError, InputError
from hinf_lmi.gramian import h2norm
from hinf_lmi.multiobjective import VERIFY_RTOL, h2hinfsyn, hinfsyn_region
from hinf_lmi.regions import PoleRegion

DATA = Path(__file__).resolve().parents[1] / "data" / "scherer_ex7.json"

#: SB10AD's γ_opt on Example 7 (tests/data/scherer_ex7.json) is reproduced by hinfsyn(method="riccati") to this.
RICCATI_RTOL = 1e-6
#: hinfsyn_region without a region vs SB10AD on Example 7: the SGC LMI optimum is computed with ‖X‖, ‖Y‖ ≤ KAPPA
#: (scaled coordinates) and Clarabel's 1e-8 tolerances; measured 4e-7 relative, accepted 1e-5.
LMI_VS_SB10AD_RTOL = 1e-5
#: The same on the seed paper's problems vs hinf_lmi.mixsyn's γ_opt (measured ≤ 3e-6 relative).
LMI_VS_MIXSYN_RTOL = 1e-4
#: "Solver tolerance" of the monotonicity checks: a relaxed problem (looser region, larger γ_max) must not be
#: worse than this relative amount (LMI optima are only accurate to about the conditioning-limited 1e-5).
MONOTONE_RTOL = 1e-4


def _ex7(channel: str) -> ct.StateSpace:
    d = json.loads(DATA.read_text())
    ch = d[channel]
    A, B1, B2, C2, D21, D22 = (np.array(d[k], dtype=float) for k in ("A", "B1", "B2", "C2", "D21", "D22"))
    C1, D11, D12 = (np.array(ch[k], dtype=float) for k in ("C1", "D11", "D12"))
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, D22]]))


def _paper():
    return (ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), 0.1, ct.tf([2.522], [1, 0.23]))


def paper_mixed_plant() -> ct.StateSpace:
    """The paper's problem ``[W1 S; W2 K S; W3 T]`` (H∞, outputs 0–2) with an extra H2 output ``S/(s + 0.2)``
    (output 3: W1 S has a feedthrough, so its H2 norm is infinite; this is its strictly proper low-pass part)."""
    G, W1, W2, W3 = _paper()
    Pa = hinf_lmi.generalized_plant(G, W1, W2, W3).P
    Pb = hinf_lmi.generalized_plant(G, ct.tf([1.0], [1.0, 0.2])).P
    na, nb = Pa.nstates, Pb.nstates
    A = np.block([[Pa.A, np.zeros((na, nb))], [np.zeros((nb, na)), Pb.A]])
    B = np.vstack([Pa.B, Pb.B])
    C = np.vstack([np.hstack([Pa.C[:3], np.zeros((3, nb))]), np.hstack([np.zeros((1, na)), Pb.C[:1]]),
                   np.hstack([Pa.C[3:], np.zeros((1, nb))])])
    D = np.vstack([Pa.D[:3], Pb.D[:1], Pa.D[3:]])
    return ct.ss(A, B, C, D)


def check_design(d, P, nmeas, ncon, hinf_channel=None, h2_channel=None):
    """The acceptance invariants, recomputed here from the controller (not taken from the design object)."""
    assert d.status == "ok", d.diagnostics.get("verification")
    cl = hinf_lmi.closed_loop(P, d.K, nmeas, ncon)
    assert hinf_lmi.is_stable(cl)
    poles = np.linalg.eigvals(np.asarray(cl.A))
    if d.region is not None:
        assert d.region.contains(poles)
        assert d.poles_in_region
    if hinf_channel is not None:
        wi, zi = hinf_channel
        sub = ct.ss(cl.A, np.asarray(cl.B)[:, wi], np.asarray(cl.C)[zi], np.asarray(cl.D)[np.ix_(zi, wi)])
        g = hinf_lmi.hinf_norm(sub)[0]
        assert g <= d.gamma_bound * (1 + VERIFY_RTOL)
        assert g == pytest.approx(d.gamma, rel=1e-6)
    if h2_channel is not None:
        wi, zi = h2_channel
        sub = ct.ss(cl.A, np.asarray(cl.B)[:, wi], np.asarray(cl.C)[zi], np.asarray(cl.D)[np.ix_(zi, wi)])
        nu = h2norm(sub)
        assert nu <= d.nu_bound * (1 + VERIFY_RTOL)
        assert nu == pytest.approx(d.nu, rel=1e-6)


# ------------------------------------------------------------------------------------------------------------
# Example 7: H∞ optimum by SB10AD and by the SGC LMIs
# ------------------------------------------------------------------------------------------------------------
def test_ex7_hinf_riccati_and_region_lmi():
    ref = json.loads(DATA.read_text())["hinf_optimum_gamma"]
    P = _ex7("hinf")
    r = hinf_lmi.hinfsyn(P, 1, 1, method="riccati")
    assert r.gamma_opt == pytest.approx(ref, rel=RICCATI_RTOL)
    d = hinfsyn_region(P, 1, 1)
    assert d.gamma_opt == pytest.approx(ref, rel=LMI_VS_SB10AD_RTOL)
    assert d.gamma_opt >= ref * (1 - LMI_VS_SB10AD_RTOL)
    check_design(d, P, 1, 1, hinf_channel=([0], [0, 1]))
    # a loose region: a decay rate far below and a disk far beyond the optimal closed loop's poles
    loose = PoleRegion(alpha=1e-3, radius=1e4)
    dl = hinfsyn_region(P, 1, 1, loose)
    assert dl.gamma_opt == pytest.approx(ref, rel=LMI_VS_SB10AD_RTOL)
    check_design(dl, P, 1, 1, hinf_channel=([0], [0, 1]))


def test_ex7_h2_and_hinf_channels_in_one_plant():
    """The two Example 7 channels stacked (z = [z∞; z2]) and the H2 optimum by h2hinfsyn's H2-only mode."""
    P_inf, P_2 = _ex7("hinf"), _ex7("h2")
    C = np.vstack([np.asarray(P_inf.C)[:2], np.asarray(P_2.C)])
    D = np.vstack([np.asarray(P_inf.D)[:2], np.asarray(P_2.D)])
    P = ct.ss(P_inf.A, P_inf.B, C, D)
    d = h2hinfsyn(P, 1, 1, h2_channel=(0, [2, 3, 4]))
    assert d.nu_opt == pytest.approx(json.loads(DATA.read_text())["h2_optimum_nu"], abs=1e-3)
    check_design(d, P, 1, 1, h2_channel=([0], [2, 3, 4]))
    dh = h2hinfsyn(P, 1, 1, hinf_channel=(0, [0, 1]))
    assert dh.gamma_opt == pytest.approx(json.loads(DATA.read_text())["hinf_optimum_gamma"], rel=LMI_VS_SB10AD_RTOL)


# ------------------------------------------------------------------------------------------------------------
# the seed paper's problem
# ------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def paper_plant():
    return hinf_lmi.generalized_plant(*_paper()).P


PAPER_REGION = PoleRegion(damping=0.7, radius=2 * np.pi * 1000 * 0.5)


def test_paper_problem_with_and_without_region(paper_plant):
    ref = hinf_lmi.mixsyn(*_paper(), method="lmi").gamma_opt
    d0 = hinfsyn_region(paper_plant, 1, 1)
    assert d0.gamma_opt == pytest.approx(4.9748, abs=1e-4)
    assert d0.gamma_opt == pytest.approx(ref, rel=LMI_VS_MIXSYN_RTOL)
    check_design(d0, paper_plant, 1, 1, hinf_channel=([0], [0, 1, 2]))
    d1 = hinfsyn_region(paper_plant, 1, 1, PAPER_REGION)
    check_design(d1, paper_plant, 1, 1, hinf_channel=([0], [0, 1, 2]))
    assert d1.gamma_opt >= d0.gamma_opt * (1 - MONOTONE_RTOL)


@pytest.mark.slow
def test_tighter_region_never_lowers_gamma(paper_plant):
    """Nested regions (decay rates below the weights' fixed poles at −0.2, −0.23) give non-decreasing γ."""
    gammas = []
    prev = None
    for alpha in (None, 0.005, 0.02, 0.1):
        region = PoleRegion(alpha=alpha, damping=0.7, radius=2 * np.pi * 500)
        if prev is not None:
            assert all(prev.contains([p]) or not region.contains([p]) for p in (-0.01, -0.05, -0.15, -1 + 1j))
        d = hinfsyn_region(paper_plant, 1, 1, region)
        check_design(d, paper_plant, 1, 1, hinf_channel=([0], [0, 1, 2]))
        gammas.append(d.gamma_opt)
        prev = region
    assert all(b >= a * (1 - MONOTONE_RTOL) for a, b in itertools.pairwise(gammas)), gammas


def test_region_excluding_a_weight_pole_is_infeasible(paper_plant):
    # W1's pole at −0.2 is a closed-loop pole whatever the controller: a decay rate 0.5 cannot be met
    with pytest.raises(InfeasibleError):
        hinfsyn_region(paper_plant, 1, 1, PoleRegion(alpha=0.5))


@pytest.mark.slow
def test_pareto_sweep_is_monotone():
    P = paper_mixed_plant()
    hinf_ch, h2_ch = ([0], [0, 1, 2]), ([0], [3])
    g0 = h2hinfsyn(P, 1, 1, hinf_channel=hinf_ch, h2_channel=h2_ch, objective="min_gamma").gamma_opt
    nus = []
    for gmax in np.geomspace(1.02, 4.0, 10) * g0:
        d = h2hinfsyn(P, 1, 1, hinf_channel=hinf_ch, h2_channel=h2_ch, objective="min_nu", gamma_max=gmax)
        check_design(d, P, 1, 1, hinf_channel=hinf_ch, h2_channel=h2_ch)
        assert d.gamma_bound <= gmax * (1 + VERIFY_RTOL)
        nus.append(d.nu_opt)
    assert all(b <= a * (1 + MONOTONE_RTOL) for a, b in itertools.pairwise(nus)), nus
    # the H2-only optimum is a lower bound of every point of the curve
    nu_h2 = h2hinfsyn(P, 1, 1, h2_channel=h2_ch).nu_opt
    assert min(nus) >= nu_h2 * (1 - MONOTONE_RTOL)


def test_weighted_and_nu_bounded_objectives_with_region():
    P = paper_mixed_plant()
    hinf_ch, h2_ch = ([0], [0, 1, 2]), ([0], [3])
    dw = h2hinfsyn(P, 1, 1, hinf_channel=hinf_ch, h2_channel=h2_ch, objective="weighted", weights=(1.0, 2.0),
                   region=PAPER_REGION)
    check_design(dw, P, 1, 1, hinf_channel=hinf_ch, h2_channel=h2_ch)
    nu_max = 1.1 * dw.nu
    dg = h2hinfsyn(P, 1, 1, hinf_channel=hinf_ch, h2_channel=h2_ch, objective="min_gamma", nu_max=nu_max,
                   region=PAPER_REGION)
    check_design(dg, P, 1, 1, hinf_channel=hinf_ch, h2_channel=h2_ch)
    assert dg.nu_bound <= nu_max * (1 + VERIFY_RTOL)


def test_tuned_weights():
    from experiments.models.paper import paper_plant_tf, tuned_weights

    w = tuned_weights()
    G = paper_plant_tf()
    P = hinf_lmi.generalized_plant(G, w["W1"], w["W2"], w["W3"]).P
    ref = hinf_lmi.mixsyn(G, w["W1"], w["W2"], w["W3"], method="lmi").gamma_opt
    d = hinfsyn_region(P, 1, 1)
    check_design(d, P, 1, 1, hinf_channel=([0], [0, 1, 2]))
    assert d.gamma_opt == pytest.approx(ref, rel=LMI_VS_MIXSYN_RTOL)
    # W3's pole at −6419 rad/s is a fixed closed-loop pole: a region must contain it
    region = PoleRegion(damping=0.7, radius=2 * np.pi * 2000)
    dr = hinfsyn_region(P, 1, 1, region)
    check_design(dr, P, 1, 1, hinf_channel=([0], [0, 1, 2]))
    assert dr.gamma_opt >= d.gamma_opt * (1 - MONOTONE_RTOL)
    with pytest.raises(InfeasibleError):
        hinfsyn_region(P, 1, 1, PoleRegion(damping=0.7, radius=2 * np.pi * 500))


# ------------------------------------------------------------------------------------------------------------
# random problems: the design region is tightened so that rounding never pushes a pole out of the region
# ------------------------------------------------------------------------------------------------------------
def _random_mixsyn(rng):
    p1, p2 = rng.uniform(0.5, 20, 2)
    k = rng.uniform(0.5, 5)
    G = ct.tf([k * p1 * p2], [1, p1 + p2, p1 * p2])
    wb = rng.uniform(0.2, 2)
    W1 = ct.tf([1 / rng.uniform(1.5, 3), wb], [1, wb * rng.uniform(1e-3, 1e-2)])
    W2 = rng.uniform(0.05, 0.5)
    W3 = ct.tf([rng.uniform(0.5, 2.0)], [1 / (10 * wb), 1])
    return hinf_lmi.generalized_plant(G, W1, W2, W3).P


def _random_noise_plant(rng):
    """ẋ = A x + Bw w1 + B2 u, z = [C x; u], y = C2 x + w2 (process and sensor noise, nw = 2 > ny = 1)."""
    n = 3
    A = rng.normal(size=(n, n)) - 1.5 * np.eye(n)
    Bw, B2 = rng.normal(size=(n, 1)), rng.normal(size=(n, 1))
    C, C2 = rng.normal(size=(1, n)), rng.normal(size=(1, n))
    B = np.hstack([Bw, np.zeros((n, 1)), B2])
    Cz = np.vstack([C, np.zeros((1, n)), C2])
    D = np.array([[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    return ct.ss(A, B, Cz, D)


@pytest.mark.parametrize("seed", range(5))
def test_random_mixsyn_regions(seed):
    rng = np.random.default_rng(seed)
    P = _random_mixsyn(rng)
    fixed = np.abs(np.linalg.eigvals(np.asarray(P.A))).max()
    region = PoleRegion(damping=float(rng.uniform(0.3, 0.8)), radius=float(3 * fixed + 10))
    d0 = hinfsyn_region(P, 1, 1)
    d = hinfsyn_region(P, 1, 1, region)
    check_design(d, P, 1, 1, hinf_channel=([0], [0, 1, 2]))
    assert d.gamma_opt >= d0.gamma_opt * (1 - MONOTONE_RTOL)
    # a damping requirement met exactly at the boundary is still met after rounding: tighten to the design's own
    # worst damping ratio and redesign
    zeta = float(np.min(-d.poles.real / np.abs(d.poles)))
    if zeta < 0.99:
        tight = PoleRegion(damping=max(zeta, region.damping), radius=region.radius)
        dt = hinfsyn_region(P, 1, 1, tight)
        check_design(dt, P, 1, 1, hinf_channel=([0], [0, 1, 2]))


@pytest.mark.parametrize("seed", range(6))
def test_random_mixed_h2_hinf_sgc_form(seed):
    rng = np.random.default_rng(100 + seed)
    P = _random_noise_plant(rng)
    hinf_ch, h2_ch = ([0, 1], [0, 1]), ([0, 1], [0, 1])
    d_inf = hinfsyn_region(P, 1, 1)
    # a region the pure H∞ design nearly meets (half its decay rate and damping, twice its fastest pole)
    p = d_inf.poles
    region = PoleRegion(alpha=float(0.5 * np.min(-p.real)), damping=float(0.5 * np.min(-p.real / np.abs(p))),
                        radius=float(2 * np.max(np.abs(p))))
    # the common Lyapunov matrix is conservative: loosen γ_max until the LMIs are feasible (seed 3 needs 10×)
    for factor in (3.0, 10.0, 30.0, 100.0):
        try:
            d = h2hinfsyn(P, 1, 1, hinf_channel=hinf_ch, h2_channel=h2_ch, objective="min_nu",
                          gamma_max=factor * d_inf.gamma_opt, region=region)
            break
        except InfeasibleError:
            continue
    else:
        pytest.fail("infeasible up to gamma_max = 100 × the H∞ optimum")
    assert d.diagnostics["form"] == "sgc"
    check_design(d, P, 1, 1, hinf_channel=hinf_ch, h2_channel=h2_ch)


# ------------------------------------------------------------------------------------------------------------
# bad input and speed
# ------------------------------------------------------------------------------------------------------------
def test_bad_input(paper_plant):
    P = paper_plant
    cases = [
        (lambda: hinfsyn_region(P, 1, 1, PoleRegion(radius=1.0, center=-3.0)), "right half-plane"),
        (lambda: h2hinfsyn(P, 1, 1, hinf_channel=(0, [0, 5])), "z index 5 is out of range"),
        (lambda: h2hinfsyn(P, 1, 1, hinf_channel=(1, 0)), "w index 1 is out of range"),
        (lambda: h2hinfsyn(P, 1, 1, h2_channel=(0, [0, 1])), r"D11\[z0, w0\]"),
        (lambda: h2hinfsyn(P, 1, 1), "no objective"),
        (lambda: h2hinfsyn(P, 1, 1, hinf_channel=(0, 0), objective="pareto"), "objective"),
        (lambda: h2hinfsyn(P, 1, 1, hinf_channel=(0, 0), gamma_max=-1.0), "gamma_max"),
        (lambda: h2hinfsyn(P, 1, 1, hinf_channel=(0, 0), nu_max=1.0), "nu_max"),
        (lambda: h2hinfsyn(P, 0, 1, hinf_channel=(0, 0)), "nmeas"),
        (lambda: hinfsyn_region(P, 1, 1, "alpha=1"), "PoleRegion"),
        (lambda: hinfsyn_region(P, 1, 1, backoff=0.5), "backoff"),
        (lambda: hinfsyn_region("P", 1, 1), "StateSpace"),
    ]
    for call, culprit in cases:
        with pytest.raises(InputError, match=culprit) as exc:
            call()
        assert "\n" not in str(exc.value)


def test_d22_loop_shift():
    """D22 ≠ 0 changes no achievable performance: same optima as with D22 = 0, and the verified loop uses D22."""
    P0 = _random_noise_plant(np.random.default_rng(100))
    D = np.asarray(P0.D).copy()
    D[2, 2] = 0.7
    P = ct.ss(P0.A, P0.B, P0.C, D)
    region = PoleRegion(damping=0.3)
    d, d0 = hinfsyn_region(P, 1, 1, region), hinfsyn_region(P0, 1, 1, region)
    check_design(d, P, 1, 1, hinf_channel=([0, 1], [0, 1]))
    assert d.gamma_opt == pytest.approx(d0.gamma_opt, rel=MONOTONE_RTOL)
    e, e0 = h2hinfsyn(P, 1, 1, h2_channel=([0, 1], [0, 1])), h2hinfsyn(P0, 1, 1, h2_channel=([0, 1], [0, 1]))
    check_design(e, P, 1, 1, h2_channel=([0, 1], [0, 1]))
    assert e.nu_opt == pytest.approx(e0.nu_opt, rel=MONOTONE_RTOL)


def test_full_information_and_sgc_forms_agree(paper_plant):
    d_fi = hinfsyn_region(paper_plant, 1, 1, PAPER_REGION, form="fi")
    d_sgc = hinfsyn_region(paper_plant, 1, 1, PAPER_REGION, form="sgc")
    assert (d_fi.diagnostics["form"], d_sgc.diagnostics["form"]) == ("fi", "sgc")
    for d in (d_fi, d_sgc):
        check_design(d, paper_plant, 1, 1, hinf_channel=([0], [0, 1, 2]))
    assert d_sgc.gamma_opt == pytest.approx(d_fi.gamma_opt, rel=LMI_VS_MIXSYN_RTOL)
    # Example 7: A − B1 D21⁻¹ C2 is unstable, so the full-information form does not apply
    with pytest.raises(InputError, match="form='fi' does not apply"):
        hinfsyn_region(_ex7("hinf"), 1, 1, form="fi")


def test_mixsyn_with_a_region_is_a_verified_design_no_better_than_without(paper_problem):
    """``mixsyn(..., region=...)``: poles in the region by the membership test, achieved γ within its bound, and
    γ_opt at least the unconstrained optimum (up to the LMI solver's tolerance)."""
    from hinf_lmi import PoleRegion, mixsyn

    region = PoleRegion(damping=0.7, radius=2 * np.pi * 500)
    plain = mixsyn(*paper_problem)
    d = mixsyn(*paper_problem, region=region)
    assert d.status == "ok" and d.diagnostics["poles_in_region"]
    assert region.contains(np.linalg.eigvals(d.closed_loop.A))
    assert d.gamma <= d.gamma_b * (1 + 1e-6)
    assert d.gamma_opt >= plain.gamma_opt * (1 - REGION_GAMMA_RTOL)


#: The region design's γ_opt and the plain LMI route's are separate conic solves, each accurate to about 1e-6.
REGION_GAMMA_RTOL = 1e-5


def test_mixsyn_region_arguments_are_checked(paper_problem):
    from hinf_lmi import PoleRegion, mixsyn

    with pytest.raises(InputError, match="region must be a hinf_lmi.PoleRegion"):
        mixsyn(*paper_problem, region="damping=0.7")
    with pytest.raises(InputError, match="method='lmi'"):
        mixsyn(*paper_problem, method="riccati", region=PoleRegion(damping=0.7))
