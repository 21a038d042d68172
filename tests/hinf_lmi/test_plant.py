"""Tests of the generalized plant (augw convention) and its input validation."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from hinf_lmi import generalized_plant
from hinf_lmi.errors import (
    DimensionError,
    DiscreteTimeError,
    ImaginaryAxisPoleError,
    ImproperWeightError,
    InputError,
    UnstableWeightError,
)

#: Frequency responses of two realizations of the same system agree to this (linear algebra on
#: balanced realizations of well-conditioned systems).
FREQRESP_RTOL = 1e-8
#: An entry that is zero in exact arithmetic comes out at the rounding level of the realisation, relative to the
#: largest entry (the paper problem's ‖A‖ ≈ 560: u·‖A‖ ≈ 1e-13; measured 3e-13, and 0 with another BLAS).
ZERO_ENTRY_RTOL = 1e-11


def test_matches_control_augw(paper_problem):
    G, W1, W2, W3 = paper_problem
    P, nmeas, ncon = generalized_plant(G, W1, W2, W3)
    P0 = ct.augw(G, W1, W2, W3)
    w = np.logspace(-4, 5, 40) * 1j
    ref = P0(w)
    np.testing.assert_allclose(P(w), ref, rtol=FREQRESP_RTOL, atol=ZERO_ENTRY_RTOL * np.abs(ref).max())
    assert (nmeas, ncon) == (1, 1)
    assert P.ninputs == 2 and P.noutputs == 4


def test_optional_weights_and_blocks(paper_problem):
    G, W1, _, _ = paper_problem
    gp = generalized_plant(G, W1, 0.5)
    assert gp.P.noutputs == 3
    assert gp.state_blocks == {"G": 2, "W1": 1, "W2": 0, "W3": 0}
    assert gp.omega_max == pytest.approx(563.33, rel=1e-3)


def test_unstable_weight_named():
    with pytest.raises(UnstableWeightError, match=r"W1 has a pole at \+0\.2"):
        generalized_plant(ct.tf([1], [1, 1]), ct.tf([1], [1, -0.2]), 0.1)


def test_integrator_rejected_then_shifted():
    G = ct.tf([1], [1, 1])
    W1 = ct.tf([1], [1, 0])
    with pytest.raises(ImaginaryAxisPoleError, match="integrator_shift"):
        generalized_plant(G, W1, 0.1)
    gp = generalized_plant(G, W1, 0.1, integrator_shift=1e-3)
    assert np.max(np.linalg.eigvals(gp.P.A).real) < 0
    assert isinstance(ImaginaryAxisPoleError("x"), ValueError)


def test_improper_discrete_nonfinite_dimension():
    G = ct.tf([1], [1, 1])
    with pytest.raises(ImproperWeightError, match="W3"):
        generalized_plant(G, 1.0, 0.1, ct.tf([1, 0, 1], [1, 1]))
    with pytest.raises(DiscreteTimeError, match="G is discrete-time"):
        generalized_plant(ct.tf([1], [1, 0.5], 0.1), 1.0, 0.1)
    with pytest.raises(InputError, match="non-finite"):
        generalized_plant(ct.tf([np.nan], [1, 1]), 1.0, 0.1)
    with pytest.raises(DimensionError, match="W1"):
        generalized_plant(G, ct.ss(-np.eye(2), np.eye(2), np.eye(2), 0 * np.eye(2)), 0.1)
    with pytest.raises(InputError, match="W1 is required"):
        generalized_plant(G, None)


#: γ_opt of two realisations of the same shifted weight: both certified LMI optima, near-exact.
SAME_PROBLEM_RTOL = 1e-6


def test_integrator_shift_statespace_jordan_block():
    """A double integrator given as a StateSpace (a Jordan block, no eigenvector basis) is shifted to a double
    pole at −eps exactly like the same weight given as a transfer function (it used to become W1 = 0)."""
    from hinf_lmi import mixsyn

    G = ct.tf([0.0119], [1, 563.33, 1.809])
    W1_ss = ct.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], 0.0)
    eps = 1e-3
    gp = generalized_plant(G, W1_ss, 0.1, integrator_shift=eps)
    W1_poles = np.sort(np.linalg.eigvals(gp.W1.A).real)
    np.testing.assert_allclose(W1_poles, [-eps, -eps], rtol=1e-6)
    assert abs(complex(np.squeeze(ct.evalfr(gp.W1, 1j))) - 1 / (1j + eps) ** 2) < 1e-9
    d_ss = mixsyn(G, W1_ss, 0.1, integrator_shift=eps)
    d_tf = mixsyn(G, ct.tf([1], [1, 0, 0]), 0.1, integrator_shift=eps)
    assert d_ss.status == d_tf.status == "ok"
    assert d_ss.gamma_opt == pytest.approx(d_tf.gamma_opt, rel=SAME_PROBLEM_RTOL)


def test_realisation_overflow_named():
    with pytest.raises(InputError, match="G's state-space realisation overflows"):
        generalized_plant(ct.tf([1e300], [1e-300, 1]), ct.tf([1], [1, 1]), 0.1)


#: Linear algebra on a 2-state weight (Schur form and one Sylvester equation).
SHIFT_ATOL = 1e-9


def test_integrator_shift_independent_of_realisation():
    """W = (s + 2)/(s (s + 5)) as a StateSpace under several similarity transforms: the shifted weight is the
    same transfer function, (2/5)/(s + eps) + (3/5)/(s + 5) (poles moved, residues kept)."""
    eps = 0.01
    W = ct.ss(ct.tf([1, 2], [1, 5, 0]))
    expected = ct.tf([0.4], [1, eps]) + ct.tf([0.6], [1, 5])
    rng = np.random.default_rng(3)
    for _ in range(3):
        Tm = rng.standard_normal((2, 2)) + 2 * np.eye(2)
        Wt = ct.ss(np.linalg.solve(Tm, W.A @ Tm), np.linalg.solve(Tm, W.B), W.C @ Tm, W.D)
        gp = generalized_plant(ct.tf([1], [1, 1]), Wt, 0.1, integrator_shift=eps)
        for s in (0.0, 0.3j, 2.0j):
            got = complex(np.squeeze(ct.evalfr(gp.W1, s)))
            want = complex(np.squeeze(ct.evalfr(expected, s)))
            assert abs(got - want) <= SHIFT_ATOL * abs(want)


#: The balanced minimal realization of a high-order transfer function matches the polynomial ratio to this
#: (relative to its peak gain): the removed states change it by ≤ 2·Σσ_removed ≤ 2·n·1e-12 (HSV_RTOL), and
#: evaluating a degree-32 polynomial ratio at jω costs ~1e-13 itself.
MINIMAL_FREQRESP_RTOL = 1e-10
#: In a balanced SISO realization |B_i| = |C_i| (equal Gramians); to this relative accuracy (the Gramian factors
#: are accurate to ~1e-12 relative to σ₁, the smallest kept σ is ~1e-12·σ₁).  The diagonally balanced companion
#: form of the same plant has max|C|/max|B| > 1e12.
BALANCED_RTOL = 1e-3


def test_high_order_tf_realised_minimal_and_balanced(scaling_problem):
    plant, W1, W2, W3 = scaling_problem
    G = plant(32, 0)
    gp = generalized_plant(G, W1, W2, W3)
    k = gp.state_blocks["G"]
    assert 0 < k < 32                               # numerically non-minimal states removed
    Gs = gp.G
    assert np.max(np.linalg.eigvals(Gs.A).real) < 0
    b, c = np.abs(np.ravel(Gs.B)), np.abs(np.ravel(Gs.C))
    np.testing.assert_allclose(b, c, rtol=BALANCED_RTOL, atol=BALANCED_RTOL * b.max())
    w = np.logspace(-2, 3, 40)
    num, den = np.asarray(G.num[0][0]), np.asarray(G.den[0][0])
    h0 = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    h = np.array([complex(Gs(1j * x)) for x in w])
    assert np.max(np.abs(h - h0)) <= MINIMAL_FREQRESP_RTOL * np.max(np.abs(h0))


def test_statespace_plant_and_low_order_tf_keep_their_order(scaling_problem):
    plant, W1, _, _ = scaling_problem
    # a user's realization keeps its order even where its Gramians are numerically singular
    assert generalized_plant(ct.tf2ss(plant(32, 0)), W1).state_blocks["G"] == 32
    assert generalized_plant(plant(6, 1), W1).state_blocks["G"] == 6


@pytest.mark.parametrize("num, den", [
    ([0.0119], [1, 563.33, 1.809]),                    # the paper's plant
    ([2.0, -3.0, 1e4], [1.0, 12.0, 300.0, 900.0]),     # finite zeros beyond the poles
    ([1.0], [1e-13, 1.0, 2.0, 1.0]),                   # a numerically zero leading coefficient (dropped)
    ([1.0, 1.0], [1.0, -2.0, 5.0]),                    # unstable: realised, not balanced
])
def test_omega_max_uses_the_plants_poles_and_zeros(num, den):
    """The plant's pole/zero scale, computed from its realisation's poles, is the one of its polynomials."""
    from hinf_lmi import plant

    G = ct.tf(num, den)
    gp = generalized_plant(G, ct.tf([0.09, 1], [1, 0.2]), 0.1)
    assert gp.omega_max == max(plant._zeros_poles_scale(G), plant._zeros_poles_scale(ct.tf([0.09, 1], [1, 0.2])))
