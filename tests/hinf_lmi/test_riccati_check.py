"""The Riccati route's check of SB10AD's γ (hinf_lmi.methods.riccati): where the Glover–Doyle conditions, decided
with error margins, fail just above SB10AD's γ, that γ lies below the optimum and γ_opt is where the decided
failures end; where SB10FD then fails or its controller does not verify, the upward search for the smallest γ whose
SB10FD controller verifies.  And two properties of the lower bound these designs are judged by: the X∞/Y∞-balanced
basis (HE5), and no bound above a certified optimum from a hint above it.

Plants: COMPleib EB1, EB2, EB5 and HE5 (``tests/data/compleib_regular.json``: SB10AD returns 2.449, 1.00136 and
1.3209 where the optima are 3.10408, 1.76763 and 1.79729) and problems 83 (``bench_random_problems.py --kind extreme
--seed 20240611``: SB10AD 2e-4 below the optimum) and 126 (``--seed 1``, stiff).  The reference optimum is the LMI
route's certified γ_opt with its independent lower bound.
"""

from __future__ import annotations

import json
from pathlib import Path

import control as ct
import numpy as np
import pytest

import hinf_lmi
from hinf_lmi import hinfsyn, mixsyn
from hinf_lmi.certificate import certify_hurwitz
from hinf_lmi.lower_bound import riccati_conditions
from hinf_lmi.tolerances import GAMMA_GAP_MAX, GAMMA_VERIFY_RTOL

DATA = Path(__file__).resolve().parents[1] / "data"
REGULAR = json.loads((DATA / "compleib_regular.json").read_text())

#: Agreement of the corrected γ_opt with the LMI route's certified γ_opt: both end within the bisection widths
#: (1e-9 relative) of the same optimum, on top of the LMI certificate's 1e-6 tolerance.
GAMMA_AGREE_RTOL = 1e-6
#: SB10AD's γ lies at least this far (relative) below the independent lower bound on these plants.
SB10AD_BELOW_RTOL = 1e-4
#: The upward γ search bisects to SEARCH_RTOL (1e-6) where SB10FD's controllers start to verify; the LMI route's
#: certified γ_opt lies within its own 1e-6 of the same optimum.
SEARCH_AGREE_RTOL = 1e-5
#: γ_b = backoff·γ_opt is one multiplication: equal to rounding.
PRODUCT_RTOL = 1e-12
#: The default backoff of hinfsyn.
BACKOFF = 1.01
#: EB5's optimum (1.7973) lies 36 % above SB10AD's γ (1.3209): the search must move γ_opt by more than this.
EB5_MOVE_MIN = 0.1
#: EB1 at a requested γ of 2.6 (below its optimum 3.104): γ_b must be raised by more than this.
RAISED_MIN = 1e-3
#: HE5's gap in the X∞/Y∞-balanced basis: the conditions fail at the grid's first step below SB10AD's γ (1e-7);
#: the next steps (3e-7, 1e-6) still pass this check.
HE5_BALANCED_GAP = 1e-6
#: Hints above the certified optimum of problem 126 (relative): rounding decides scattered failures of the Y
#: condition up to 1e-3 above it.
HINTS_ABOVE = (1e-5, 3e-5, 1e-4, 3e-4)


def _plant(name: str) -> tuple[ct.StateSpace, int, int]:
    e = REGULAR[name]
    return ct.ss(np.array(e["A"]), np.array(e["B"]), np.array(e["C"]), np.array(e["D"])), e["nmeas"], e["ncon"]


def _extreme_problem_83():
    from tests.benchmarks.bench_random_problems import random_extreme_problem

    rng = np.random.default_rng(20240611)
    problems = [random_extreme_problem(rng) for _ in range(84)]
    return problems[83]


def _check(riccati, lmi):
    est = riccati.diagnostics["slycot_gamma_est"]
    assert riccati.diagnostics["gamma_check"]["refuted"]
    # SB10AD's γ is refuted by the LMI route's independent lower bound too
    assert est < lmi.gamma_lower * (1 - SB10AD_BELOW_RTOL)
    assert abs(riccati.gamma_opt - lmi.gamma_opt) <= GAMMA_AGREE_RTOL * lmi.gamma_opt
    assert riccati.status == "ok" and lmi.status == "ok"


def test_eb2_sb10ad_gamma_refuted():
    P, nmeas, ncon = _plant("EB2")
    r = hinfsyn(P, nmeas, ncon, method="riccati")
    lmi = hinfsyn(P, nmeas, ncon, method="lmi")
    _check(r, lmi)
    cl = hinf_lmi.closed_loop(P, r.K, nmeas, ncon)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert hinf_lmi.hinf_norm(cl)[0] <= r.gamma_b * (1 + GAMMA_VERIFY_RTOL)


@pytest.mark.slow
def test_badly_scaled_random_problem_riccati_route_is_honest():
    """Problem 83 of the badly scaled random set: SB10AD's γ lies within 6e-5 of the optimum, below it with one
    BLAS, above it with another, and SB10FD's controllers near it fail the verification on some.  Whatever the
    rounding, the Riccati route never reports "ok" with a γ_opt the LMI route's independent lower bound refutes,
    a refuted SB10AD γ lies below that bound, and the LMI route proves its γ_opt."""
    G, W1, W2, W3 = _extreme_problem_83()
    r = mixsyn(G, W1, W2, W3, method="riccati")
    lmi = mixsyn(G, W1, W2, W3, method="lmi")
    assert lmi.status == "ok"
    if r.diagnostics["gamma_check"]["refuted"]:
        assert r.diagnostics["slycot_gamma_est"] < lmi.gamma_lower * (1 - SB10AD_BELOW_RTOL)
    assert r.gamma_opt >= lmi.gamma_lower * (1 - GAMMA_AGREE_RTOL)
    if r.status == "ok":
        assert abs(r.gamma_opt - lmi.gamma_opt) <= GAMMA_AGREE_RTOL * lmi.gamma_opt
    else:
        assert r.status == "gamma_gap" and r.gamma_gap > GAMMA_GAP_MAX
    # the conditions are decided to fail just below the optimum, in the LQR basis
    P = hinf_lmi.generalized_plant(G, W1, W2, W3).P
    below = riccati_conditions(P, 1, 1, lmi.gamma_opt * (1 - 1e-6), preconditioned=True)
    assert below["verdict"] == "fail"


@pytest.mark.parametrize("name", ["AC8", "EB4"])
def test_sb10ad_gamma_kept_where_not_refuted(name):
    P, nmeas, ncon = _plant(name)
    r = hinfsyn(P, nmeas, ncon, method="riccati")
    assert r.diagnostics["gamma_check"] == {"refuted": False}
    assert r.gamma_opt == r.diagnostics["slycot_gamma_est"]


def test_preconditioned_conditions_decide_where_the_plant_basis_does_not():
    """Problem 83 is stiff (a weight pole at 0.026 rad/s, W3's at 3e4 rad/s): in the plant's own basis the
    Hamiltonian's stable subspace is too ill-conditioned to decide the conditions below the optimum; in the LQR
    basis they are decided to fail."""
    G, W1, W2, W3 = _extreme_problem_83()
    P = hinf_lmi.generalized_plant(G, W1, W2, W3).P
    g = 4.9882      # between SB10AD's 4.98728 and the optimum 4.98828
    assert riccati_conditions(P, 1, 1, g)["verdict"] == "undecided"
    assert riccati_conditions(P, 1, 1, g, preconditioned=True)["verdict"] == "fail"


def test_a_failure_by_a_hair_above_the_optimum_does_not_move_gamma_opt():
    """Problem 126 of ``--kind extreme --seed 1``: just above its optimum (the LMI route's certified γ_opt, its gap
    1.4e-10) the LQR-basis decision reports λ_min(Y∞) = −1.2e-10 up to 3e-5 above it — rounding, not a failure
    by a wide margin.  SB10AD's γ, which agrees with the LMI route, is kept."""
    from tests.benchmarks.bench_random_problems import random_extreme_problem

    rng = np.random.default_rng(1)
    problem = [random_extreme_problem(rng) for _ in range(127)][126]
    r = mixsyn(*problem, method="riccati")
    lmi = mixsyn(*problem, method="lmi")
    assert lmi.status == "ok" and r.status == "ok"
    assert r.diagnostics["gamma_check"] == {"refuted": False}
    assert abs(r.gamma_opt - lmi.gamma_opt) <= GAMMA_AGREE_RTOL * lmi.gamma_opt
    P = hinf_lmi.generalized_plant(*problem).P
    est = r.diagnostics["slycot_gamma_est"]
    verdicts = [riccati_conditions(P, 1, 1, est * (1 + k * 1e-6), preconditioned=True) for k in range(1, 21)]
    hairs = [v for v in verdicts if v["verdict"] == "fail"]
    assert hairs and not any(v.get("clear", False) for v in hairs)


def test_decider_gives_the_verdicts_of_riccati_conditions():
    from hinf_lmi.lower_bound import riccati_decider

    P = hinf_lmi.generalized_plant(*_extreme_problem_83()).P
    for pre in (True, False):
        decide = riccati_decider(P, 1, 1, preconditioned=pre)
        for g in (4.9873, 4.9882, 5.0, 50.0):
            a, b = decide(g), riccati_conditions(P, 1, 1, g, preconditioned=pre)
            assert (a["verdict"], a.get("reason")) == (b["verdict"], b.get("reason"))


def _independent_check(P, nmeas, ncon, d):
    cl = hinf_lmi.closed_loop(P, d.K, nmeas, ncon)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert hinf_lmi.hinf_norm(cl)[0] <= d.gamma_b * (1 + GAMMA_VERIFY_RTOL)


def test_eb1_sb10fd_failure_starts_the_gamma_search():
    """EB1: SB10AD returns 2.449, SB10FD then fails at γ_b (its Y-Riccati equation is not solved) and the
    conditions cannot refute SB10AD's γ (their error bounds are ~1e14).  The search for the smallest γ whose SB10FD
    controller verifies finds the optimum the LMI route certifies (3.10408)."""
    P, nmeas, ncon = _plant("EB1")
    r = hinfsyn(P, nmeas, ncon, method="riccati")
    lmi = hinfsyn(P, nmeas, ncon, method="lmi")
    record = r.diagnostics["gamma_search"]
    assert "SB10FD failed" in record["sb10fd_error"]
    assert r.diagnostics["gamma_opt_source"].startswith("upward γ search")
    assert r.diagnostics["gamma_opt_method"] == r.diagnostics["slycot_gamma_est"]
    assert r.diagnostics["slycot_gamma_est"] < lmi.gamma_lower * (1 - SB10AD_BELOW_RTOL)
    assert r.status == "ok" and lmi.status == "ok"
    assert abs(r.gamma_opt - lmi.gamma_opt) <= SEARCH_AGREE_RTOL * lmi.gamma_opt
    assert r.gamma_b == pytest.approx(BACKOFF * r.gamma_opt, rel=PRODUCT_RTOL)
    _independent_check(P, nmeas, ncon, r)


@pytest.mark.slow
def test_eb5_unverified_controller_starts_the_gamma_search():
    """EB5 (n = 40): SB10AD's γ (1.32–1.39 with different BLAS) is refuted only a little, and there SB10FD's
    controller fails the verification (it achieves 16.4) or SB10FD fails; either way the pipeline's fallback, the
    γ search, finds γ_opt 1.7973, proved near the optimum by the independent lower bound."""
    P, nmeas, ncon = _plant("EB5")
    r = hinfsyn(P, nmeas, ncon, method="riccati")
    rejected = r.diagnostics.get("rejected_attempts", [])
    assert (rejected and rejected[0]["status"] == "unverified") or "sb10fd_error" in r.diagnostics["gamma_search"]
    assert r.diagnostics["gamma_opt_source"].startswith("upward γ search")
    assert r.diagnostics["gamma_opt_method"] < r.gamma_opt * (1 - EB5_MOVE_MIN)
    assert r.status == "ok" and r.gamma_gap <= GAMMA_GAP_MAX
    _independent_check(P, nmeas, ncon, r)


def test_gamma_search_keeps_a_requested_gamma():
    """A requested γ below what SB10FD's controllers achieve: the design is delivered at the searched level
    scaled alike, and called "gamma_b_raised", never "ok"."""
    P, nmeas, ncon = _plant("EB1")
    r = hinfsyn(P, nmeas, ncon, method="riccati", gamma=2.6)
    assert r.status == "gamma_b_raised"
    assert r.gamma_b > 2.6 * (1 + RAISED_MIN)
    _independent_check(P, nmeas, ncon, r)


def test_gamma_search_without_a_verified_controller_raises_naming_both(monkeypatch):
    from hinf_lmi.errors import SolverError
    from hinf_lmi.methods import riccati

    monkeypatch.setattr(riccati, "_verified_at", lambda problem, gamma: False)
    P, nmeas, ncon = _plant("EB1")
    with pytest.raises(SolverError) as info:
        hinfsyn(P, nmeas, ncon, method="riccati")
    msg = str(info.value)
    assert "SB10FD failed at γ_b" in msg and "no SB10FD controller verified at any γ" in msg
    assert "method='lmi'" in msg


def test_he5_riccati_design_is_proved_near_the_optimum():
    """HE5 by the Riccati route: the lower bound from SB10AD's γ, in the basis balancing X∞ and Y∞, proves γ_opt
    within 1e-6 (in the LQR basis alone it stayed 1e-3 below)."""
    P, nmeas, ncon = _plant("HE5")
    r = hinfsyn(P, nmeas, ncon, method="riccati")
    assert r.status == "ok" and r.gamma_gap <= HE5_BALANCED_GAP
    assert r.diagnostics["gamma_lower_method"] == "riccati-conditions"
    _independent_check(P, nmeas, ncon, r)


@pytest.mark.slow
def test_lower_bound_from_a_hint_above_a_stiff_optimum_stays_below_it():
    """Problem 126 of ``--kind extreme --seed 1``: from a hint in the band where rounding decides failures of the Y
    condition (λ_min(Y∞) = −1.19e-10), the bound stays at or below the LMI route's certified γ_opt — the failures
    are refuted by "pass" verdicts just below them (a genuine failure fails everywhere below).  Without that
    check it came out up to 1e-4 above the certified γ_opt."""
    from hinf_lmi.lower_bound import gamma_lower_bound
    from tests.benchmarks.bench_random_problems import random_extreme_problem

    rng = np.random.default_rng(1)
    problem = [random_extreme_problem(rng) for _ in range(127)][126]
    lmi = mixsyn(*problem, method="lmi")
    assert lmi.status == "ok"
    P = hinf_lmi.generalized_plant(*problem).P
    for k in HINTS_ABOVE:
        lb = gamma_lower_bound(P, 1, 1, lmi.gamma_opt * (1 + k))
        assert lb.gamma_lower <= lmi.gamma_opt, (k, lb.method, lb.details.get("reason"))
