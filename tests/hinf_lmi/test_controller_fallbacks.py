"""The LMI method's full-information route when its central controller does not verify: SLICOT SB10FD's central
controller at the same γ_b, then the κ-bounded controller LMI (hinf_lmi.pipeline, hinf_lmi.methods.lmi).

The real cases are full-order cascade plants of ``bench_scaling.py --cascade`` (orders 40 and 48, seed 0): the
observer built on the R-inequality's gain repeats the plant's nearly uncontrollable poles as nearly defective pairs
(eigenvector basis of condition up to 2e16), a loop no floating-point certificate may prove stable.  Which of the
forms gets a certified loop there is decided by rounding (with one BLAS order 48 goes to SB10FD's controller, with
another order 40 does and order 48 is left "unverified"), so those plants check what holds whatever the rounding;
the chain's logic is checked on the paper problem with the verification of chosen forms overridden.
"""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest

import hinf_lmi
import hinf_lmi.pipeline as pipeline
from hinf_lmi import hinf_norm, mixsyn
from hinf_lmi.certificate import certify_hurwitz
from hinf_lmi.errors import SolverError
from hinf_lmi.methods.riccati import RiccatiMethod
from hinf_lmi.tolerances import GAMMA_VERIFY_RTOL

#: Agreement of the LMI and Riccati routes' γ_opt required by the random mixed-sensitivity benchmark.
GAMMA_ROUTES_RTOL = 1e-4
#: Largest relative gap of an "ok" design (the status rule).
GAP_MAX = 1e-4
#: The Riccati γ search's bisection width (relative, ``riccati.SEARCH_RTOL``).
SEARCH_RTOL = 1e-6
#: γ_b = backoff·γ_opt is one multiplication: equal to rounding.
PRODUCT_RTOL = 1e-12
#: The default backoff of mixsyn.
BACKOFF = 1.01
#: The stand-in level from which SB10FD's controllers verify, above γ_b = 1.01·γ_opt.
LEVEL_ABOVE = 1.02

CENTRAL = "central (Riccati equation of the R-inequality)"
SB10FD = "central (SLICOT SB10FD at γ_b)"


def _check_delivered(P, d):
    """The delivered controller, checked outside the pipeline: certified stable loop, norm within γ_b."""
    cl = hinf_lmi.closed_loop(P, d.K, 1, 1)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert hinf_norm(cl)[0] <= d.gamma_b * (1 + GAMMA_VERIFY_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize("order", [40, 48])
def test_non_minimal_cascade_plant_falls_back_or_says_unverified(cascade_problem, order):
    """Each rejected form is recorded with the status it got, the first being the central controller; an "ok"
    design is certified outside the pipeline and agrees with the Riccati route; a loop that is not certified is
    called "unverified" with the reason, never "ok"."""
    plant, W1, W2, W3 = cascade_problem
    G = plant(order, 0)
    d = mixsyn(G, W1, W2, W3, method="lmi")
    rejected = d.diagnostics.get("rejected_attempts", [])
    assert all(a["status"] != "ok" for a in rejected)
    if rejected:
        assert rejected[0]["controller_form"] == CENTRAL and d.diagnostics["central_attempt"] == rejected[0]
    if d.status == "ok":
        assert d.gamma_gap <= GAP_MAX and d.diagnostics["stability_certified"]
        gp = hinf_lmi.generalized_plant(G, W1, W2, W3)
        _check_delivered(gp.P, d)
        r = mixsyn(G, W1, W2, W3, method="riccati")
        assert r.status == "ok"
        assert abs(d.gamma_opt - r.gamma_opt) <= GAMMA_ROUTES_RTOL * r.gamma_opt
    else:
        assert d.status == "unverified" and not d.diagnostics["stability_certified"]
        assert "cannot be certified" in d.diagnostics["verification"] and len(rejected) == 2


def _rejecting(monkeypatch, forms):
    """Make the pipeline's verification reject controllers whose form is in ``forms`` (as "unverified")."""
    real = pipeline._verify

    def verify(P, nmeas, ncon, sol, omega_max, D22):
        ver, t = real(P, nmeas, ncon, sol, omega_max, D22)
        if sol.diagnostics.get("controller_form") in forms:
            ver = dataclasses.replace(ver, status="unverified", reason="rejected by the test")
        return ver, t

    monkeypatch.setattr(pipeline, "_verify", verify)


def test_rejected_central_gain_gives_way_to_sb10fd(paper_problem, monkeypatch):
    G, W1, W2, W3 = paper_problem
    _rejecting(monkeypatch, {CENTRAL})
    d = mixsyn(G, W1, W2, W3, method="lmi")
    assert d.status == "ok" and d.diagnostics["controller_form"] == SB10FD
    assert [a["controller_form"] for a in d.diagnostics["rejected_attempts"]] == [CENTRAL]
    _check_delivered(hinf_lmi.generalized_plant(G, W1, W2, W3).P, d)


def test_rejected_sb10fd_controller_gives_way_to_the_controller_lmi(paper_problem, monkeypatch):
    G, W1, W2, W3 = paper_problem
    _rejecting(monkeypatch, {CENTRAL, SB10FD})
    d = mixsyn(G, W1, W2, W3, method="lmi")
    assert d.status == "ok"
    assert d.diagnostics["controller_form"] == "controller LMI (κ-bounded full information)"
    assert [a["controller_form"] for a in d.diagnostics["rejected_attempts"]] == [CENTRAL, SB10FD]
    assert d.diagnostics["central_attempt"]["controller_form"] == CENTRAL
    _check_delivered(hinf_lmi.generalized_plant(G, W1, W2, W3).P, d)


def test_failing_sb10fd_gives_way_to_the_controller_lmi(paper_problem, monkeypatch):
    G, W1, W2, W3 = paper_problem
    _rejecting(monkeypatch, {CENTRAL})

    def failing(self, problem, gamma_b, gamma_opt):
        raise SolverError(f"SLICOT SB10FD failed at γ_b = {gamma_b:.6g}: stand-in failure")

    monkeypatch.setattr(RiccatiMethod, "central_controller", failing)
    d = mixsyn(G, W1, W2, W3, method="lmi")
    assert d.status == "ok"
    assert d.diagnostics["controller_form"] == "controller LMI (κ-bounded full information)"
    assert "stand-in failure" in d.diagnostics["riccati_central_error"]
    _check_delivered(hinf_lmi.generalized_plant(G, W1, W2, W3).P, d)


def test_every_form_rejected_returns_the_last_design_with_its_status(paper_problem, monkeypatch):
    G, W1, W2, W3 = paper_problem
    lmi_form = "controller LMI (κ-bounded full information)"
    _rejecting(monkeypatch, {CENTRAL, SB10FD, lmi_form})
    d = mixsyn(G, W1, W2, W3, method="lmi")
    assert d.status == "unverified" and d.diagnostics["verification"] == "rejected by the test"
    assert d.diagnostics["controller_form"] == lmi_form
    assert len(d.diagnostics["rejected_attempts"]) == 2


@pytest.mark.slow
def test_riccati_fallback_is_the_gamma_search(paper_problem, monkeypatch):
    """The Riccati method's fallback is its upward γ search, tried once: where SB10FD's controllers verify only
    from a level 2 % above SB10AD's γ (above γ_b; a stand-in for EB5's), the search ends on that level (to its
    bisection width), γ_b moves with it, and the rejected re-design is returned with its status.  (Its controller
    achieves less than the level, which the pipeline then takes as γ_opt.)"""
    from hinf_lmi.methods import riccati

    G, W1, W2, W3 = paper_problem
    sb10ad = mixsyn(G, W1, W2, W3, method="riccati").gamma_opt
    level = LEVEL_ABOVE * sb10ad
    real = riccati._verified_at
    monkeypatch.setattr(riccati, "_verified_at", lambda problem, g: g >= level and real(problem, g))
    _rejecting(monkeypatch, {None})
    d = mixsyn(G, W1, W2, W3, method="riccati")
    assert d.status == "unverified" and len(d.diagnostics["rejected_attempts"]) == 1
    record = d.diagnostics["gamma_search"]
    assert record["from"] == sb10ad
    assert level <= record["gamma"] <= level * (1 + SEARCH_RTOL)
    assert d.gamma_b == pytest.approx(BACKOFF * record["gamma"], rel=PRODUCT_RTOL)
    assert d.gamma_opt <= record["gamma"]


@pytest.mark.parametrize("variant", ["riccati-central", "lmi"])
def test_variants_are_controllers_at_the_same_gamma(paper_problem, variant):
    """Each variant alone, through the method's interface: a controller at the requested γ_b."""
    from hinf_lmi.methods import METHODS
    from hinf_lmi.methods.base import Problem
    from hinf_lmi.plant import split_plant

    G, W1, W2, W3 = paper_problem
    P = hinf_lmi.generalized_plant(G, W1, W2, W3).P
    problem = Problem(P=P, nmeas=1, ncon=1, blocks=split_plant(P, 1, 1), omega_max=1e3, tol=None,
                      gamma_lower=None)
    m = METHODS["lmi"]
    step = m.optimal_gamma(problem)
    gb = 1.01 * step.gamma_opt
    sol = m.controller(problem, step, gb, variant=variant)
    assert sol.gamma_b == gb
    cl = hinf_lmi.closed_loop(P, ct.ss(*sol.K), 1, 1)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert hinf_norm(cl)[0] <= gb * (1 + GAMMA_VERIFY_RTOL)


def test_failing_sb10fd_and_controller_lmi_keep_the_first_design(paper_problem, monkeypatch):
    """Both fallbacks raise: the pipeline records both messages and returns the rejected central design."""
    from hinf_lmi.methods.lmi import full_information

    G, W1, W2, W3 = paper_problem
    _rejecting(monkeypatch, {CENTRAL})

    def failing_sb10fd(self, problem, gamma_b, gamma_opt):
        raise SolverError("SLICOT SB10FD failed (stand-in)")

    real_step = full_information.controller_step

    def failing_lmi(*args, controller="central", **kwargs):
        if controller == "lmi":
            raise SolverError("Clarabel could not solve the controller LMI (stand-in)")
        return real_step(*args, controller=controller, **kwargs)

    monkeypatch.setattr(RiccatiMethod, "central_controller", failing_sb10fd)
    monkeypatch.setattr(full_information, "controller_step", failing_lmi)
    d = mixsyn(G, W1, W2, W3, method="lmi")
    assert d.status == "unverified" and d.diagnostics["controller_form"] == CENTRAL
    msg = d.diagnostics["controller_lmi_error"]
    assert "SB10FD failed (stand-in)" in msg and "controller LMI (stand-in)" in msg


def test_riccati_gamma_search_declines_a_controller_rejected_for_fast_poles(paper_problem, monkeypatch):
    """A Riccati design that verifies except for its fast poles keeps its γ_opt: a larger γ does not cure them,
    so the search declines and the pipeline records why."""
    real = pipeline.verify_controller

    def fast(*args, **kwargs):
        v = real(*args, **kwargs)
        return dataclasses.replace(v, status="fast_poles", reason="fast poles (stand-in)")

    monkeypatch.setattr(pipeline, "verify_controller", fast)
    G, W1, W2, W3 = paper_problem
    d = mixsyn(G, W1, W2, W3, method="riccati")
    assert d.status == "fast_poles"
    assert "no γ search" in d.diagnostics["gamma_search_error"]
    assert "gamma_search" not in d.diagnostics and d.gamma_opt == d.diagnostics["slycot_gamma_est"]
