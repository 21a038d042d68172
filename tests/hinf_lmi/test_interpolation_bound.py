"""The interpolation lower bound (:mod:`hinf_lmi.interpolation_bound`): internal stability fixes the closed loop, or
part of it, where the Youla factors lose rank in the closed right half-plane (and, in the directions outside their
ranges, at every point of it), and no controller does better there.

Checked against closed-form optima (``‖W1 S‖∞`` with one right half-plane plant zero a: ``|W1(a)|``; with two, the
Nevanlinna–Pick value; none with the zero on the left), against COMPleib TF2 (every stabilising controller gives the
closed loop ``0.05·1.04/1e-5 = 5200`` at s = 0, a pole of P22), against the optima of the 25 reference problems and
the verified norms of random plants, and on the COMPleib plants whose designs it proves within 1e-4 of the optimum
where the other bounds did not (``tests/data/compleib_singular.json``; COMPleib 1.1, see ``tests/data/README.md``):
each design's controller is verified again here."""

from __future__ import annotations

import json
from pathlib import Path

import control as ct
import numpy as np
import pytest

import hinf_lmi
from hinf_lmi.errors import InputError
from hinf_lmi.interpolation_bound import interpolation_bound
from hinf_lmi.lower_bound import DUAL_HINT_RTOL, gamma_lower_bound
from hinf_lmi.tolerances import GAMMA_GAP_MAX

DATA = json.loads((Path(__file__).resolve().parents[1] / "data" / "compleib_singular.json").read_text())
#: Agreement with a closed-form value: the bound's own safety (1e-10) and spread, plus rounding.
EXACT_RTOL = 1e-9
#: Agreement of the Pick bound with scipy's generalised eigenvalue: the bound is lowered by the constraints' assumed
#: accuracy (1e-8 of the absolute quadratic forms), and the Pick matrix of nearby points is ill-conditioned
#: (measured 7e-8, 1e-7).
PICK_RTOL = 1e-6
#: The bound reaches at least this fraction of the reference problems' optima (measured 0.950 at worst, case07).
REFERENCE_FRACTION = 0.9
#: A bound of 0, or a point's real part on the axis, may come out as rounding noise.
ZERO_ATOL = 1e-12
#: Agreement of an independently computed closed-loop norm with the design's (each routine's accuracy).
NORM_RTOL = 1e-6
#: How far below γ_opt the other bounds leave AC2, ROC9 and NN17 (measured 0.53, 0.27, 0.92) — at least this.
OTHER_GAP_MIN = 1e-3


def _ws_plant(a: float, b: float = 0.5) -> ct.StateSpace:
    """``z = W1 (w − G u)``, ``y = w − G u`` with ``G = (s − a)/(s + 2)``, ``W1 = 1/(s + b)``."""
    return ct.ss(ct.tf([[[1], [-1, a]], [[1], [-1, a]]],
                       [[[1, b], np.polymul([1, b], [1, 2])], [[1], [1, 2]]]))


def _ws2_plant(a1: float, a2: float, b: float = 0.5) -> ct.StateSpace:
    """As :func:`_ws_plant` with ``G = (s − a1)(s − a2)/(s + 2)²``."""
    G, W1 = ct.tf(np.polymul([1, -a1], [1, -a2]), [1, 4, 4]), ct.tf([1], [1, b])
    return ct.ss(ct.tf([[W1.num[0][0], (-W1 * G).num[0][0]], [[1], (-G).num[0][0]]],
                       [[W1.den[0][0], (-W1 * G).den[0][0]], [[1], (-G).den[0][0]]]))


def _plant(name):
    d = DATA[name]
    return ct.ss(*(np.array(d[k], dtype=float) for k in "ABCD")), d["nmeas"], d["ncon"]


@pytest.mark.parametrize("a", [1e-3, 1.0, 3.0])
def test_right_half_plane_zero(a):
    """S(a) = 1 for every stabilising controller, so ‖W1 S‖∞ ≥ |W1(a)| = 1/(a + 0.5), the optimum."""
    b = interpolation_bound(_ws_plant(a), 1, 1)
    assert b.gamma_lower == pytest.approx(1 / (a + 0.5), rel=EXACT_RTOL)
    assert b.kind == "point" and b.points[0] == pytest.approx(a, rel=EXACT_RTOL)


@pytest.mark.parametrize("a", [-1.0, -1e-3])
def test_left_half_plane_zero_gives_nothing(a):
    """With the zero on the left the infimum is 0 (S can be made small everywhere): the bound must not use it,
    however close to the axis it lies."""
    b = interpolation_bound(_ws_plant(a), 1, 1)
    assert abs(b.gamma_lower) <= ZERO_ATOL
    assert all(p["point"].real >= 0 for p in b.details["points"])


@pytest.mark.slow
@pytest.mark.parametrize("a1, a2", [(1.0, 3.0), (0.2, 0.5)])
def test_two_zeros_pick(a1, a2):
    """Two right half-plane zeros: S(a1) = S(a2) = 1, and the optimum is the Nevanlinna–Pick value, the largest
    generalised eigenvalue of ``[w_i w_j/(a_i + a_j)]`` and ``[1/(a_i + a_j)]`` (w_i = W1(a_i)), computed here by
    scipy; each zero alone gives less.  The LMI design is then "ok", proved by the Pick bound."""
    import scipy.linalg

    P = _ws2_plant(a1, a2)
    z = np.array([a1, a2])
    w = 1 / (z + 0.5)
    K = 1 / (z[:, None] + z[None, :])
    pick = float(np.sqrt(scipy.linalg.eigh(np.outer(w, w) * K, K, eigvals_only=True).max()))
    b = interpolation_bound(P, 1, 1)
    assert b.kind == "pick" and b.gamma_lower == pytest.approx(pick, rel=PICK_RTOL)
    assert b.gamma_lower <= pick and b.gamma_lower > max(w) * (1 + PICK_RTOL)
    d = hinf_lmi.hinfsyn(P, 1, 1, method="lmi")
    assert d.status == "ok" and d.diagnostics["gamma_lower_method"] == "interpolation"
    assert d.gamma_lower <= pick <= d.gamma_opt


def test_design_proved_by_the_zero():
    """The LMI design for a = 1e-3 is "ok" through this bound; its optimum is 1/0.501."""
    d = hinf_lmi.hinfsyn(_ws_plant(1e-3), 1, 1, method="lmi")
    assert d.status == "ok" and d.diagnostics["gamma_lower_method"] == "interpolation"
    assert d.gamma_lower <= 1 / 0.501 <= d.gamma_opt <= 1 / 0.501 * (1 + GAMMA_GAP_MAX)


@pytest.mark.slow
def test_pole_on_the_axis_fixes_the_loop():
    """TF2: P22 has poles at 0, and every stabilising controller gives the closed loop 5200 there, where P12, P21
    have no zero and the frequency-wise bound sees nothing (0.12)."""
    P, nmeas, ncon = _plant("TF2")
    b = interpolation_bound(P, nmeas, ncon)
    assert b.gamma_lower == pytest.approx(0.05 * 1.04 / 1e-5, rel=EXACT_RTOL) and b.points == (0,)
    fb = hinf_lmi.lower_bound.frequency_bound(P, nmeas, ncon)[0]
    assert fb < 1e-3 * b.gamma_lower


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ROC8", "ROC9"])
def test_axis_zero_designs_bounded(name):
    """ROC8 and ROC9 (P12 has zeros on the imaginary axis): the bound is the value at such a zero, and it lies below
    the delivered controller's norm, checked by SLICOT AB13DD.  Whether the LMI solves and the regularised plants'
    controllers come within 1e-4 of it depends on the rounding (the projected LMIs approach the infimum only with
    unbounded R, S: with one BLAS both designs were "ok", with another ROC9's best verified controller is 10 % above
    √5); the design is then "gamma_gap" with its gap, never "ok"."""
    P, nmeas, ncon = _plant(name)
    b = interpolation_bound(P, nmeas, ncon, samples=False)
    (p,) = b.points
    assert b.kind == "point" and abs(p.real) <= ZERO_ATOL
    d = hinf_lmi.hinfsyn(P, nmeas, ncon, method="lmi")
    assert d.diagnostics["gamma_lower_method"] == "interpolation"
    assert d.gamma_lower >= b.gamma_lower
    assert (d.status == "ok") == (d.gamma_gap <= GAMMA_GAP_MAX)
    assert d.status in ("ok", "gamma_gap")
    cl = hinf_lmi.closed_loop(P, d.K, nmeas, ncon)
    assert hinf_lmi.certificate.certify_hurwitz(np.asarray(cl.A)).certified
    assert d.gamma_lower <= float(ct.linfnorm(cl)[0]) * (1 + NORM_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["TF2", "AC2", "NN16", "REA3"])
def test_compleib_designs_proved(name):
    """Designs the other bounds left more than 1e-3 below γ_opt are "ok" by this one; the delivered controller's
    loop is certified stable and its norm is checked by SLICOT AB13DD."""
    P, nmeas, ncon = _plant(name)
    d = hinf_lmi.hinfsyn(P, nmeas, ncon, method="lmi")
    assert d.status == "ok" and d.diagnostics["gamma_lower_method"] == "interpolation"
    assert d.gamma_gap <= GAMMA_GAP_MAX
    cl = hinf_lmi.closed_loop(P, d.K, nmeas, ncon)
    assert hinf_lmi.certificate.certify_hurwitz(np.asarray(cl.A)).certified
    assert d.gamma_lower <= float(ct.linfnorm(cl)[0]) * (1 + NORM_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["AC2", "ROC9", "NN17"])
def test_other_bounds_leave_a_gap(name, monkeypatch):
    """With the interpolation bound switched off, the lower bound from the same γ_opt stays more than 1e-3 below."""
    import hinf_lmi.lower_bound as lower_bound

    P, nmeas, ncon = _plant(name)
    g = interpolation_bound(P, nmeas, ncon).gamma_lower * (1 + 1e-8)
    assert gamma_lower_bound(P, nmeas, ncon, g).method == "interpolation"
    monkeypatch.setattr(lower_bound, "_with_interpolation", lambda best, *args, **kwargs: best)
    assert gamma_lower_bound(P, nmeas, ncon, g).gamma_lower < g * (1 - OTHER_GAP_MIN)


@pytest.mark.slow
def test_nn17_needs_the_points_together():
    """NN17 (n = 3): T21 vanishes at 1.1926 and T12 loses rank at 0.7321; each alone bounds γ_opt by 1.75 and 0.22,
    the Pick matrix of both by 2.63644, within 1e-4 of the verified 2.63655.  The design is not "ok" for another
    reason: the infimum is not attained, and the controllers at γ_b = 1.01·γ_opt have poles beyond 1e3·ω_max."""
    P, nmeas, ncon = _plant("NN17")
    b = interpolation_bound(P, nmeas, ncon)
    assert b.kind == "pick" and len(b.points) >= 2
    single = max(p["value"] for p in b.details["points"] if p["value"] is not None)
    assert single < 0.7 * b.gamma_lower
    d = hinf_lmi.hinfsyn(P, nmeas, ncon, method="lmi")
    assert d.diagnostics["gamma_lower_method"] == "interpolation" and d.gamma_gap <= GAMMA_GAP_MAX
    assert d.status == "gamma_b_raised"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["HE1", "NN9", "AC6", "NN5"])
def test_sampled_points_bind(name):
    """Where T12 is tall or T21 wide, the directions outside their ranges give constraints at every point of the
    right half-plane: the Pick bound of the zeros with sampled points is within 1e-4 of the verified γ_opt, where
    the zeros alone leave more (measured 0.18, 2.7e-4, no bound, 5.7e-3); the design is then "ok"."""
    P, nmeas, ncon = _plant(name)
    b = interpolation_bound(P, nmeas, ncon)
    d = hinf_lmi.hinfsyn(P, nmeas, ncon, method="lmi")
    assert b.kind == "pick" and d.diagnostics["gamma_lower_method"] == "interpolation"
    assert d.status == "ok" and d.gamma_gap <= GAMMA_GAP_MAX
    zeros_only = b.details["pick"][0]["value"]
    assert zeros_only < d.gamma_opt * (1 - GAMMA_GAP_MAX)
    cl = hinf_lmi.closed_loop(P, d.K, nmeas, ncon)
    assert b.gamma_lower <= float(ct.linfnorm(cl)[0]) * (1 + NORM_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["NN7", "ROC1"])
def test_points_near_the_axis_bind(name):
    """The last sample set, close to the imaginary axis over a wider range: with the first four sets alone NN7's and
    ROC1's bounds stay more than 1e-4 below the verified γ_opt (measured 3.6e-4 and 3.7e-4), with it they come
    within 1e-4 (4.5e-5 and 7e-5) and the designs are "ok"."""
    P, nmeas, ncon = _plant(name)
    d = hinf_lmi.hinfsyn(P, nmeas, ncon, method="lmi")
    assert d.status == "ok" and d.diagnostics["gamma_lower_method"] == "interpolation"
    b = interpolation_bound(P, nmeas, ncon)
    values = [p["value"] for p in b.details["pick"]]
    assert values[-1] == b.gamma_lower >= d.gamma_opt * (1 - GAMMA_GAP_MAX)
    assert max(values[:-1]) < d.gamma_opt * (1 - GAMMA_GAP_MAX)
    cl = hinf_lmi.closed_loop(P, d.K, nmeas, ncon)
    assert hinf_lmi.certificate.certify_hurwitz(np.asarray(cl.A)).certified
    assert b.gamma_lower <= float(ct.linfnorm(cl)[0]) * (1 + NORM_RTOL)


@pytest.mark.slow
def test_root_five():
    """ROC9's optimum is √5 to 1e-6: P12 has zeros at ±0.618j and ±1.618j, and each of the two gives the value √5
    (which one the bound names is decided by rounding)."""
    P, nmeas, ncon = _plant("ROC9")
    b = interpolation_bound(P, nmeas, ncon)
    assert b.gamma_lower == pytest.approx(np.sqrt(5), rel=EXACT_RTOL)
    (p,) = b.points
    assert abs(p.real) <= ZERO_ATOL
    assert any(p.imag == pytest.approx((np.sqrt(5) + k) / 2, rel=EXACT_RTOL) for k in (-1, 1)), p
    values = {round(abs(q["point"].imag), 6): q["value"] for q in b.details["points"] if q["value"] is not None}
    for k in (-1, 1):
        assert values[round((np.sqrt(5) + k) / 2, 6)] == pytest.approx(np.sqrt(5), rel=EXACT_RTOL)


@pytest.mark.slow
def test_a_hint_below_the_bound_keeps_the_hint():
    """The bound is not used above the claimed optimum (there the claim is wrong, not the bound): TF2 with
    γ_hint = 100 keeps a bound ≤ 100 and says why."""
    P, nmeas, ncon = _plant("TF2")
    lb = gamma_lower_bound(P, nmeas, ncon, 100.0)
    assert lb.gamma_lower <= 100.0 * (1 + DUAL_HINT_RTOL)
    assert "interpolation_unused" in lb.details
    lb = gamma_lower_bound(P, nmeas, ncon, 5200.001)
    assert lb.method == "interpolation" and lb.gamma_lower == pytest.approx(5200, rel=EXACT_RTOL)


def _random_plant(seed):
    """A random plant of 2–4 states, one control and one measurement; D12, D21 and D11 each zero half the time,
    the plant unstable or not."""
    rng = np.random.default_rng(seed)
    n, nw, nz = int(rng.integers(2, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() - rng.uniform(-0.5, 1.5)) * np.eye(n)
    B1, B2 = rng.standard_normal((n, nw)), rng.standard_normal((n, 1))
    C1, C2 = rng.standard_normal((nz, n)), rng.standard_normal((1, n))
    D11 = 0.3 * rng.standard_normal((nz, nw)) * (rng.random() < 0.5)
    D12 = rng.standard_normal((nz, 1)) * (rng.random() < 0.5)
    D21 = rng.standard_normal((1, nw)) * (rng.random() < 0.5)
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, np.zeros((1, 1))]]))


#: Seeds of :func:`_random_plant` where the Pick bound is the interpolation bound (12 of the first 40 seeds).
PICK_SEEDS = (12, 15, 17, 18, 19, 20, 21, 26, 30, 33, 35, 36)


@pytest.mark.slow
@pytest.mark.parametrize("seed", PICK_SEEDS)
def test_pick_bound_below_a_verified_norm(seed):
    """On random plants (right half-plane zeros, unstable poles, singular or not) the bound stays below the norm a
    verified controller achieves (the LMI design's, its loop certified stable and its norm checked by SLICOT
    AB13DD); on seeds 18 and 36 it is within 1e-6 of that design's γ_opt."""
    P = _random_plant(seed)
    b = interpolation_bound(P, 1, 1)
    assert b.kind == "pick"
    d = hinf_lmi.hinfsyn(P, 1, 1, method="lmi")
    cl = hinf_lmi.closed_loop(P, d.K, 1, 1)
    assert hinf_lmi.certificate.certify_hurwitz(np.asarray(cl.A)).certified
    assert b.gamma_lower <= float(ct.linfnorm(cl)[0]) * (1 + NORM_RTOL)
    if seed in (18, 36):
        assert b.gamma_lower >= d.gamma_opt * (1 - NORM_RTOL)


@pytest.mark.slow
def test_below_the_reference_optima(reference_problems):
    """The 25 reference mixed-sensitivity problems (tests/data/reference_problems.json): the bound, with its
    sampled points (T12 is 3 × 1 there), stays below the norm SLICOT SB10AD's controller achieves (or SB10AD's
    γ), and reaches most of it (measured: within 1e-5 of it on 13 of the 25, 0.950 of it at worst)."""
    from tests.conftest import tf_or_none

    for q in reference_problems:
        G, W1, W2, W3 = (tf_or_none(q[k]) for k in ("G", "W1", "W2", "W3"))
        gp = hinf_lmi.generalized_plant(G, W1, W2, W3)
        b = interpolation_bound(gp.P, gp.nmeas, gp.ncon)
        # four of them have no achieved norm (SB10AD's own loop is unstable): SB10AD's γ, which the LMI route
        # confirms to 1e-6, is the reference there
        upper = q["gamma_slycot_achieved"] if q["gamma_slycot_achieved"] is not None else q["gamma_slycot"]
        assert b.gamma_lower <= upper * (1 + NORM_RTOL), q["name"]
        assert b.gamma_lower >= REFERENCE_FRACTION * q["gamma_slycot"], q["name"]


@pytest.mark.parametrize("args, culprit", [
    ((ct.tf([1], [1, 1]), 1, 1), "StateSpace"),
    ((ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]], 0.1), 1, 1), "discrete"),
    ((ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]]), 2, 1), "nmeas"),
])
def test_bad_input(args, culprit):
    with pytest.raises(InputError, match=culprit):
        interpolation_bound(*args)


def test_a_failing_bound_leaves_the_others(monkeypatch):
    """A linear-algebra failure inside the interpolation bound does not fail the lower bound: the others are
    returned, and the error is recorded."""
    import hinf_lmi.lower_bound as lower_bound

    def failing(*args, **kwargs):
        raise np.linalg.LinAlgError("Singular matrix (stand-in)")

    P, nmeas, ncon = _plant("TF2")
    monkeypatch.setattr(lower_bound, "interpolation_bound", failing)
    lb = gamma_lower_bound(P, nmeas, ncon, 5200.001)
    assert lb.method != "interpolation" and lb.gamma_lower < 1.0
    assert "Singular matrix" in lb.details["interpolation_error"]


def test_static_plant():
    """No states: T_zw = D11 + D12 Dk D21, and with D12 = 0 no controller changes it: the bound is ‖D11‖."""
    P = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), np.array([[0.7, 0.0], [1.0, 0.0]]))
    b = interpolation_bound(P, 1, 1)
    assert b.gamma_lower == pytest.approx(0.7, rel=EXACT_RTOL) and b.kind == "point"


def test_unstabilizable_plant_gives_no_bound():
    """No stabilising factorisation: the bound is −∞ with the reason, not an exception from the Riccati solver."""
    P = ct.ss([[1.0]], [[1.0, 0.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])     # B2 = 0, unstable mode
    b = interpolation_bound(P, 1, 1)
    assert b.gamma_lower == -np.inf and "stabilizable" in b.details["reason"]
