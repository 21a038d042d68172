"""Controller order reduction with re-verification on the full plant (hinf_lmi.reduce)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

import hinf_lmi
from hinf_lmi.discrete import mixsyn_discrete
from hinf_lmi.errors import InputError
from hinf_lmi.reduce import coprime_factors, reduce, reduction_table
from weights.makeweight import makeweight

#: makeweight arguments of experiments/designs.py TUNED_PARAMS (copied; hinf_lmi tests do not import experiments)
TUNED = {"w1_dc": 8092.0, "w1_crossover": 14.52, "w1_hf": 0.5456, "w3_dc": 0.3904, "w3_ratio": 8.511,
         "w3_hf": 47.83, "w2": 6.523e-07}
#: Identity checks of the coprime factorisation (exact algebra, double rounding).
FACTOR_ATOL = 1e-12
#: Truncating to the full order's Hankel tail of ~1e-10 leaves γ unchanged to this.
SAME_GAMMA_RTOL = 1e-6


@pytest.fixture(scope="module")
def paper(paper_problem):
    G, W1, W2, W3 = paper_problem
    return G, W1, W2, W3, hinf_lmi.mixsyn(G, W1, W2, W3)


@pytest.fixture(scope="module")
def tuned(paper_problem):
    G = paper_problem[0]
    W1 = makeweight(TUNED["w1_dc"], TUNED["w1_crossover"], TUNED["w1_hf"])
    W3 = makeweight(TUNED["w3_dc"], TUNED["w3_ratio"] * TUNED["w1_crossover"], TUNED["w3_hf"])
    W2 = ct.tf([TUNED["w2"]], [1.0])
    return G, W1, W2, W3, hinf_lmi.mixsyn(G, W1, W2, W3)


def independent_gamma(G, W1, W2, W3, K):
    """‖[W1 S; W2 K S; W3 T]‖∞ from the loop functions, not from the generalized plant used by reduce."""
    lf = hinf_lmi.loop_functions(G, K)
    T = ct.append(ct.ss(W1) * lf.S, ct.ss(W2) * lf.KS, ct.ss(W3) * lf.T)
    return hinf_lmi.hinf_norm(ct.ss(T.A, T.B @ np.ones((3, 1)), T.C, T.D @ np.ones((3, 1))))[0]


@pytest.mark.parametrize("method", ["balanced", "coprime"])
def test_paper_problem_every_order(paper, method):
    G, W1, W2, W3, d = paper
    t = reduction_table(d, G, W1, W2, W3, method=method)
    print(f"paper problem, {method}: " + ", ".join(f"{r.order}: γ={r.gamma:.5f} GM={r.gm_db:.1f} dB "
                                                   f"PM={r.pm_deg:.1f}° {r.status}" for r in t.rows))
    assert [r.order for r in t.rows] == [1, 2, 3, 4]
    for r in t.rows:
        assert r.K_red.nstates == r.order
        g_ind = independent_gamma(G, W1, W2, W3, r.K_red)
        assert r.gamma == pytest.approx(g_ind, rel=1e-7)
        assert r.status == ("ok" if r.gamma <= d.gamma_b * (1 + 1e-6) else "exceeds_bound")
    # this design reduces to first order within its bound
    assert t.rows[0].status == "ok"
    assert t.lowest_order_within == 1
    assert t.rows[2].gamma == pytest.approx(d.gamma, rel=SAME_GAMMA_RTOL)


@pytest.mark.parametrize("method, lowest", [("balanced", 2), ("coprime", 3)])
def test_tuned_design(tuned, method, lowest):
    G, W1, W2, W3, d = tuned
    t = reduction_table(d, G, W1, W2, W3, method=method)
    print(f"tuned design, {method}: " + ", ".join(f"{r.order}: γ={r.gamma:.5f} GM={r.gm_db:.1f} dB "
                                                  f"PM={r.pm_deg:.1f}° {r.status}" for r in t.rows))
    assert t.lowest_order_within == lowest
    first = t.rows[0]
    # first order loses the guarantee: honest status with the achieved value
    assert first.status == "exceeds_bound" and first.gamma > d.gamma_b
    for r in t.rows:
        assert (r.status == "ok") == (np.isfinite(r.gamma) and r.gamma <= r.bound * (1 + 1e-6))
        assert r.gamma == pytest.approx(independent_gamma(G, W1, W2, W3, r.K_red), rel=1e-7)


def test_generalized_plant_and_statespace_arguments(paper):
    G, W1, W2, W3, d = paper
    gp = hinf_lmi.generalized_plant(G, W1, W2, W3)
    a = reduce(d, 2, P=gp)
    b = reduce(d, 2, "balanced", gp.P, gp.nmeas, gp.ncon)
    c = reduce(d, 2, G=G, W1=W1, W2=W2, W3=W3)
    assert a.gamma == pytest.approx(b.gamma, rel=1e-12) == pytest.approx(c.gamma, rel=1e-12)
    assert b.margins is None  # a bare StateSpace plant carries no G
    assert a.margins.gm_db == pytest.approx(c.margins.gm_db, rel=1e-9)


def test_coprime_factors_are_normalised_and_factor_k():
    K = ct.ss([[0.5, 1.0], [0.0, -2.0]], [[0.0], [1.0]], [[1.0, 0.3]], [[0.2]])  # unstable controller
    NM = coprime_factors(K)
    assert np.all(np.linalg.eigvals(NM.A).real < 0)
    s = 1j * np.array([0.01, 0.7, 3.0, 100.0])
    N, M = NM[0, 0](s), NM[0, 1](s)
    assert np.allclose(N / M, K(s), atol=FACTOR_ATOL, rtol=1e-10)
    assert np.allclose(np.abs(N) ** 2 + np.abs(M) ** 2, 1.0, atol=FACTOR_ATOL)


def test_discrete_design_reduction(paper_problem):
    G, W1, _, W3 = paper_problem
    Ts = 1e-3
    Gd, W1d, W3d = ct.c2d(G, Ts, "zoh"), ct.c2d(W1, Ts, "tustin"), ct.c2d(W3, Ts, "tustin")
    d = mixsyn_discrete(Gd, W1d, 0.1, W3d)
    for method in ("balanced", "coprime"):
        r = reduce(d, 2, method, G=Gd, W1=W1d, W2=0.1, W3=W3d)
        assert r.K_red.dt == Ts and r.order == 2
        assert r.status == "ok", (method, r.gamma, r.bound)
        assert np.isfinite(r.gm_db)
    t = reduction_table(d, Gd, W1d, 0.1, W3d)
    print("paper problem at 1 kHz, balanced: " + ", ".join(f"{r.order}: γ={r.gamma:.5f} GM={r.gm_db:.1f} dB "
                                                          f"{r.status}" for r in t.rows))
    assert t.rows[-1].gamma == pytest.approx(d.gamma, rel=1e-9)
    assert t.lowest_order_within == 1


# ---------------------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("order", [0, 4, 7, -1])
def test_order_out_of_range(paper, order):
    G, W1, W2, W3, d = paper
    with pytest.raises(InputError, match=r"order=.* is out of range: the controller has 4 states"):
        reduce(d, order, G=G, W1=W1, W2=W2, W3=W3)


def test_order_not_integer_and_bad_method(paper):
    G, W1, _, _, d = paper
    with pytest.raises(InputError, match="integer"):
        reduce(d, 2.0, G=G, W1=W1)
    with pytest.raises(InputError, match="method"):
        reduce(d, 2, "hankel", G=G, W1=W1)
    with pytest.raises(InputError, match="full plant is needed"):
        reduce(d, 2)


def test_plant_and_controller_with_different_dt(paper):
    G, W1, W2, W3, d = paper
    gp = hinf_lmi.generalized_plant(G, W1, W2, W3)
    Pd = ct.c2d(gp.P, 1e-3)
    with pytest.raises(InputError, match="different dt"):
        reduce(d, 2, "balanced", Pd, gp.nmeas, gp.ncon)
