"""Bad arguments and ill-posed problems give typed errors naming the culprit and the fix;
the options that are accepted do what they say."""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest

from hinf_lmi import generalized_plant, hinfsyn, mixsyn
from hinf_lmi.errors import (
    ImaginaryAxisZeroError,
    InfeasibleError,
    InputError,
    StabilizabilityError,
)
from hinf_lmi.tolerances import GAMMA_VERIFY_RTOL

#: A looser Clarabel tolerance moves the certified γ_opt by about that much (interior-point accuracy).
LOOSE_TOL_GAMMA_RTOL = 1e-5
#: LMI and Riccati γ_opt on a well-conditioned MIMO problem (both near-exact).
MIMO_AGREEMENT_RTOL = 1e-6


@pytest.fixture()
def paper_gp(paper_problem):
    return generalized_plant(*paper_problem)


@pytest.mark.parametrize("kwargs, match", [
    ({"backoff": 1.0}, "backoff must be a finite number > 1"),
    ({"backoff": "1.01"}, "backoff"),
    ({"backoff": float("inf")}, "backoff"),
    ({"gamma": float("nan")}, "gamma must be a finite positive number"),
    ({"gamma": -1.0}, "gamma must be"),
    ({"method": None}, "method must be one of"),
    ({"solver": "SCS"}, "SCS is not accurate"),
    ({"solver_opts": {"max_iter": 1}}, r"unknown key\(s\) \['max_iter'\]"),
    ({"solver_opts": {"tol": -1}}, r"solver_opts\['tol'\] must be a number in \(0, 0.001\]"),
    ({"solver_opts": {"tol": "x"}}, r"solver_opts\['tol'\]"),
    ({"solver_opts": {"tol": 1.0}}, r"solver_opts\['tol'\]"),
    ({"solver_opts": [("tol", 1e-9)]}, "solver_opts must be a dict"),
    ({"solver_opts": {"tol": 1e-9}, "method": "riccati"}, "method='riccati' \\(SLICOT\\) takes none"),
])
def test_bad_options_are_input_errors(paper_problem, paper_gp, kwargs, match):
    with pytest.raises(InputError, match=match):
        mixsyn(*paper_problem, **kwargs)
    with pytest.raises(InputError, match=match):
        hinfsyn(paper_gp.P, paper_gp.nmeas, paper_gp.ncon, **kwargs)


def test_solver_tol_is_used(paper_problem):
    d_default = mixsyn(*paper_problem)
    d_loose = mixsyn(*paper_problem, solver_opts={"tol": 1e-6})
    assert d_loose.status == "ok"
    assert d_loose.gamma_opt == pytest.approx(d_default.gamma_opt, rel=LOOSE_TOL_GAMMA_RTOL)
    assert d_loose.diagnostics["gamma_solves"][0]["tol"] == 1e-6


@pytest.mark.parametrize("nmeas, ncon", [(1.5, 1), ("1", 1), (True, 1), (1, 0)])
def test_bad_channel_counts(paper_gp, nmeas, ncon):
    with pytest.raises(InputError, match="nmeas|ncon"):
        hinfsyn(paper_gp.P, nmeas, ncon)


def test_discrete_generalized_plant_is_designed_in_discrete_time(paper_gp):
    """A discrete-time generalized plant takes the discrete route: the controller shares its sample time."""
    Pd = ct.c2d(paper_gp.P, 1e-3, "zoh")
    d = hinfsyn(Pd, 1, 1)
    assert d.status == "ok" and d.K.dt == pytest.approx(1e-3)


#: Two methods' γ_opt on a small regular plant: SB10AD's bisection (1e-9) against the certified LMI optimum.
GENERAL_AGREEMENT_RTOL = 1e-6


def test_lmi_takes_a_non_square_d21():
    """A standard plant with D21 = [0 1] (1 × 2, full row rank): the LMI method's general projected LMIs design it,
    verified, with the Riccati method's γ_opt (γ_opt = √3 − 1 for this plant)."""
    A = np.array([[-1.0]])
    B = np.array([[1.0, 0.0, 1.0]])                   # w1 drives the state, w2 is measurement noise, u
    C = np.array([[1.0], [0.0], [1.0]])               # z1 = x, z2 = u, y = x + w2
    D = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    P = ct.ss(A, B, C, D)
    d = hinfsyn(P, 1, 1, method="lmi")
    r = hinfsyn(P, 1, 1, method="riccati")
    assert d.status == "ok" and r.status == "ok" and d.diagnostics["path"] == "general projected LMIs"
    assert d.gamma_opt == pytest.approx(r.gamma_opt, rel=GENERAL_AGREEMENT_RTOL)
    assert d.gamma_opt == pytest.approx(np.sqrt(3) - 1, rel=GENERAL_AGREEMENT_RTOL)


def test_unstable_pole_zero_cancellation_named():
    """G = (s − 1)/((s − 1)(s + 2)) hides an unstable mode: the message names the cancellation (not the
    integrator_shift remedy, which is for weights)."""
    with pytest.raises(StabilizabilityError, match="pole-zero cancellation in G") as info:
        mixsyn(ct.tf([1, -1], [1, 1, -2]), ct.tf([1, 1], [1, 0.01]), 0.1)
    assert "integrator_shift" not in str(info.value)


def test_undetectable_mode_named():
    """An unstable mode the measurement cannot see (general plant): (A, C2) not detectable."""
    A = np.diag([-1.0, 1.0])
    B = np.array([[1.0, 1.0], [0.0, 1.0]])            # [w, u]
    C = np.array([[1.0, 1.0], [0.0, 0.0], [1.0, 0.0]])  # z1, z2 = u, y = x1 + w
    D = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(StabilizabilityError, match="not detectable: the mode at \\+1"):
        hinfsyn(ct.ss(A, B, C, D), 1, 1)


def test_p12_imaginary_axis_zero():
    """G and W2 both vanish at s = ±j: P12 has an imaginary-axis zero (the problem is singular).  The Riccati
    route refuses it, naming P12 and the LMI route; the LMI route designs it and verifies the controller."""
    G = ct.tf([1, 0, 1], [1, 3, 3, 1])
    W2 = ct.tf([0.1, 0, 0.1], [1, 2, 1])
    with pytest.raises(ImaginaryAxisZeroError, match="P12.*method='lmi'"):
        mixsyn(G, ct.tf([1, 1], [1, 0.01]), W2, method="riccati")
    d = mixsyn(G, ct.tf([1, 1], [1, 0.01]), W2)
    assert d.status in ("ok", "gamma_gap") and d.stable, d.diagnostics.get("verification")
    assert d.gamma <= d.gamma_b * (1 + GAMMA_VERIFY_RTOL) and d.gamma_lower <= d.gamma_opt
    assert d.diagnostics["imaginary_axis_zero"].startswith("P12") and d.diagnostics["singular"]


def test_riccati_gamma_below_optimum(paper_problem):
    d = mixsyn(*paper_problem, method="riccati")
    with pytest.raises(InfeasibleError, match="below the optimal"):
        mixsyn(*paper_problem, method="riccati", gamma=0.99 * d.gamma_opt)


def test_riccati_bracket_is_finite(paper_problem):
    """SB10AD starts from a finite γ (python-control issue 152): 2‖P11‖∞ for a stable plant, 1e8 otherwise."""
    stable = mixsyn(*paper_problem, method="riccati")
    assert stable.diagnostics["gamma_start"] < 1e3 * stable.gamma_opt
    unstable = mixsyn(ct.tf([1], [1, -1]), ct.tf([1, 2], [1, 0.01]), 0.1, method="riccati")
    assert np.isfinite(unstable.diagnostics["gamma_start"]) and unstable.diagnostics["gamma_start"] <= 1e8


def test_mimo_square_weights():
    G = ct.tf([[[1], [0.5]], [[0.2], [2]]], [[[1, 1], [1, 2]], [[1, 3], [1, 1]]])
    W1 = ct.tf([[[1, 1], [0]], [[0], [1, 1]]], [[[1, 0.01], [1]], [[1], [1, 0.01]]])
    W2 = 0.1 * np.eye(2)
    d_l, d_r = mixsyn(G, W1, W2, method="lmi"), mixsyn(G, W1, W2, method="riccati")
    assert d_l.status == "ok" and d_l.K.ninputs == d_l.K.noutputs == 2
    assert d_l.gamma_opt == pytest.approx(d_r.gamma_opt, rel=MIMO_AGREEMENT_RTOL)


def test_integrator_in_w1_through_mixsyn():
    d = mixsyn(ct.tf([1], [1, 1]), ct.tf([1, 1], [1, 0]), 0.1, integrator_shift=1e-4)
    assert d.status == "ok"
    with pytest.raises(InputError, match="integrator_shift"):
        mixsyn(ct.tf([1], [1, 1]), ct.tf([1, 1], [1, 0]), 0.1)


def test_design_is_frozen_with_documented_diagnostics(paper_problem):
    d = mixsyn(*paper_problem)
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.gamma = 0.0
    for key in ("controller_form", "path", "gamma_solves", "solver_iterations", "lmi_min_eig_gamma",
                "lmi_min_eig_controller", "cond_T", "cond_R", "max_controller_pole", "compile_time"):
        assert key in d.diagnostics, key
    assert set(d.timings) >= {"setup", "solve", "total"}


def test_redesign_reuses_compiled_problem(paper_problem):
    """Same structure, new numbers: no cvxpy compilation and no loading on the second design (DPP reuse)."""
    G, W1, W2, W3 = paper_problem
    mixsyn(G, W1, W2, W3)
    d = mixsyn(ct.tf([0.013], [1, 500.0, 2.0]), W1, W2, W3)
    assert d.diagnostics["compile_time"] == 0.0
    assert all(s["compile_time"] == 0.0 for s in d.diagnostics["gamma_solves"])


def test_no_controller_retry_on_unstable_route(monkeypatch):
    """The κ-bounded retry is only for a rejected central controller: an unstable plant's design (its own
    controller construction) that fails verification is not synthesised a second time."""
    from hinf_lmi.methods import METHODS

    calls = []
    lmi = METHODS["lmi"]
    real = lmi.controller

    def counting(*args, **kwargs):
        calls.append(kwargs.get("variant"))
        return real(*args, **kwargs)

    monkeypatch.setattr(lmi, "controller", counting)
    gp = generalized_plant(ct.tf([1], [1, 1, -2]), ct.tf([0.5, 1], [1, 0.001]), 0.1)
    d = hinfsyn(gp.P, gp.nmeas, gp.ncon, omega_max=1e-9)   # every controller pole is "needlessly fast"
    assert d.status == "fast_poles" and calls == [None] and "central_attempt" not in d.diagnostics
