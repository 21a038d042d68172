"""Tests of the EHSS model (experiments.models.ehss): parameters, Eq. 6, linearization, reduction."""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest

from experiments.models.ehss import (
    ORIFICE_TRANSITION,
    EHSSParams,
    flow_coefficients,
    flow_saturated,
    jacobian,
    linearize,
    nonlinear_system,
    operating_point,
    orifice_root,
    output,
    reduce_model,
    rhs,
    scaled_realization,
)
from experiments.models.paper import PAPER_DEN, PAPER_NUM, paper_plant, paper_poles
from experiments.simulation import kernels as _sim_kernels
from hinf_lmi.errors import InputError, ParameterError

#: Linear algebra on 2x2/4x4 matrices: round-off only (Eq. 11 is required to 1e-9).
EQ11_RTOL = 1e-9
#: Exact formulas evaluated in floating point (a few ulps).
FORMULA_RTOL = 1e-12
#: Central finite differences with a relative step of 1e-6: truncation ~1e-12, round-off ~1e-10.
FD_RTOL = 1e-6
#: One-sided differences of a function that is linear on each side of x4 = 0 (round-off only).
ONE_SIDED_RTOL = 1e-7
#: H-infinity norms from hinf_lmi.norms (Bruinsma-Steinbuch, tol 1e-10) on a badly scaled model.
HINF_RTOL = 1e-6


@pytest.fixture(scope="module")
def paper() -> EHSSParams:
    return EHSSParams.paper_calibrated()


@pytest.fixture(scope="module")
def physical() -> EHSSParams:
    return EHSSParams.alleyne_hedrick()


# ------------------------------------------------------------------------------ parameters


def test_alleyne_hedrick_reproduces_the_literature_lumped_constants(physical):
    p = physical
    assert 4 * p.beta_e / p.Vt == pytest.approx(4.515e13, rel=FORMULA_RTOL)
    assert p.beta == pytest.approx(1.0, rel=FORMULA_RTOL)
    assert p.gamma == pytest.approx(1.545e9, rel=FORMULA_RTOL)
    assert p.Ps == 10_342_500.0 and p.A == 3.35e-4 and p.tau == 3e-3 and p.load == "mass"


def test_derived_coefficients_follow_the_physics_under_replace(paper):
    q = dataclasses.replace(paper, beta_e=2.0e9, Ctm=3.0 * paper.Ctm)
    assert q.alpha == pytest.approx(4 * 2.0e9 * q.A / q.Vt, rel=FORMULA_RTOL)
    assert q.beta == pytest.approx(4 * q.Ctm * 2.0e9 / q.Vt, rel=FORMULA_RTOL)
    assert q.gamma == pytest.approx(4 * q.Cd * 2.0e9 * q.w / (q.Vt * math.sqrt(q.rho)),
                                    rel=FORMULA_RTOL)
    assert q.beta == pytest.approx(6.0 * paper.beta, rel=FORMULA_RTOL)


@pytest.mark.parametrize("name, value", [("beta_e", 0.0), ("beta_e", -1e9), ("Ps", 0.0),
                                         ("tau", 0.0), ("tau", -1e-3), ("A", 0.0), ("Ctm", -1e-15),
                                         ("beta_e", float("nan")), ("K", float("inf")),
                                         ("m", 0.0), ("b", -1.0)])
def test_nonphysical_parameters_raise_naming_the_parameter(paper, name, value):
    with pytest.raises(ParameterError, match=name):
        dataclasses.replace(paper, **{name: value})


def test_bad_load_kind_raises(paper):
    with pytest.raises(ParameterError, match="load"):
        dataclasses.replace(paper, load="spring")


# ------------------------------------------------------------------------------ Eq. 11


def test_paper_calibrated_linearization_is_eq11(paper):
    x_op, u_op = operating_point(paper, 0.0)
    G = linearize(paper, x_op, u_op)
    assert G.nstates == 2 and list(G.state_labels) == ["P_L", "x_v"]
    poles = np.sort(np.linalg.eigvals(np.asarray(G.A)).real)
    expected = np.sort(np.roots(PAPER_DEN).real)
    np.testing.assert_allclose(poles, expected, rtol=EQ11_RTOL)
    dc = float(np.real(control.dcgain(G)))
    assert dc == pytest.approx(PAPER_NUM[0] / PAPER_DEN[2], rel=EQ11_RTOL)
    # relative degree 2: the leading numerator coefficient is C A B
    cab = (np.asarray(G.C) @ np.asarray(G.A) @ np.asarray(G.B)).item()
    assert cab == pytest.approx(PAPER_NUM[0], rel=EQ11_RTOL)
    fast, slow = paper_poles()
    assert 1.0 / paper.tau == pytest.approx(-fast, rel=EQ11_RTOL)
    assert paper.beta == pytest.approx(-slow, rel=EQ11_RTOL)


def test_paper_plant_is_eq11():
    G = paper_plant()
    np.testing.assert_allclose(np.asarray(G.num[0][0], float), PAPER_NUM, rtol=0)
    np.testing.assert_allclose(np.asarray(G.den[0][0], float), PAPER_DEN, rtol=0)


def test_dc_gain_of_the_rigid_model_does_not_depend_on_bulk_modulus(paper):
    for beta_e in (0.5e9, 1.5e9):
        q = dataclasses.replace(paper, beta_e=beta_e)
        dc = float(np.real(control.dcgain(linearize(q))))
        expected = q.A * q.Cd * q.w * math.sqrt(q.Ps / q.rho) * q.K / q.Ctm
        assert dc == pytest.approx(expected, rel=EQ11_RTOL)


# ------------------------------------------------------------------------------ model and Jacobian


def _fd_jacobian(x, u, p, rel=1e-6):
    scale = np.array([1e-3, 1e-2, p.Ps, 1e-4]) if not p.rigid else np.array([1, 1, p.Ps, 1e-4])
    J = np.zeros((4, 4))
    for j in range(4):
        h = rel * max(abs(x[j]), scale[j] * 1e-3)
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        J[:, j] = (rhs(xp, u, p) - rhs(xm, u, p)) / (2 * h)
    hu = rel * max(abs(u), 1.0)
    ju = (rhs(x, u + hu, p) - rhs(x, u - hu, p)) / (2 * hu)
    return J, ju


@pytest.mark.parametrize("x4", [3.0e-4, -3.0e-4])
@pytest.mark.parametrize("which", ["mass", "rigid"])
def test_analytic_jacobian_matches_finite_differences_on_both_valve_branches(physical, paper, x4,
                                                                              which):
    p = physical if which == "mass" else dataclasses.replace(physical, load="rigid")
    x = np.array([0.01, 0.05, 2.0e6, x4])
    J, ju = jacobian(x, p)
    Jfd, jufd = _fd_jacobian(x, 0.7, p)
    row_scale = np.abs(J).max(axis=1, keepdims=True)
    np.testing.assert_array_less(np.abs(J - Jfd), FD_RTOL * np.maximum(np.abs(J), row_scale) + 1e-300)
    np.testing.assert_array_less(np.abs(ju - jufd), FD_RTOL * np.abs(ju).max() + 1e-300)


@pytest.mark.parametrize("branch", [1, -1])
def test_jacobian_at_closed_valve_is_the_requested_one_sided_derivative(physical, branch):
    p = physical
    x = np.array([0.0, 0.0, 3.0e6, 0.0])
    J, _ = jacobian(x, p, valve_branch=branch)
    h = 1e-7
    xs = x.copy()
    xs[3] = branch * h
    one_sided = (rhs(xs, 0.0, p) - rhs(x, 0.0, p)) / (branch * h)
    assert J[2, 3] == pytest.approx(one_sided[2], rel=ONE_SIDED_RTOL)
    assert J[2, 3] == pytest.approx(p.gamma * math.sqrt(p.Ps - branch * 3.0e6), rel=FORMULA_RTOL)


def test_flow_clamps_instead_of_nan_beyond_the_supply_pressure(physical):
    p = physical
    for x in (np.array([0.0, 0.0, 1.2 * p.Ps, 1e-4]), np.array([0.0, 0.0, -1.3 * p.Ps, -1e-4])):
        dx = rhs(x, 1.0, p)
        assert np.all(np.isfinite(dx))
        assert dx[2] == pytest.approx(-p.beta * x[2], rel=FORMULA_RTOL)  # valve flow is zero
        assert flow_saturated(x, p)
        J, _ = jacobian(x, p)
        assert np.all(np.isfinite(J)) and J[2, 3] == 0.0
        assert flow_coefficients(p, x) == (0.0, 0.0)
    assert not flow_saturated(np.array([0.0, 0.0, 0.5 * p.Ps, 1e-4]), p)


def test_orifice_root_is_c1_and_exact_away_from_the_stall_pressure():
    ps = 1.0e7
    delta = ORIFICE_TRANSITION * ps
    below, above = orifice_root(delta * (1 - 1e-12), ps), orifice_root(delta, ps)
    assert below[0] == pytest.approx(above[0], rel=1e-9)
    assert below[1] == pytest.approx(above[1], rel=1e-9)
    assert orifice_root(0.3 * ps, ps) == (math.sqrt(0.3 * ps), 0.5 / math.sqrt(0.3 * ps))
    assert orifice_root(-1.0, ps) == (0.0, 0.0)
    assert _sim_kernels.ORIFICE_TRANSITION == ORIFICE_TRANSITION


def test_output_is_the_actuator_force(physical):
    assert output([0.0, 0.0, 1.0e6, 0.0], physical) == pytest.approx(physical.A * 1.0e6,
                                                                      rel=FORMULA_RTOL)


@pytest.mark.parametrize("which", ["mass", "rigid"])
def test_nonlinear_iosystem_agrees_with_rhs(physical, which):
    p = physical if which == "mass" else dataclasses.replace(physical, load="rigid")
    sys = nonlinear_system(p)
    x = np.array([0.02, -0.1, 1.5e6, -2e-4])
    u = [0.3, 250.0] if which == "mass" else [0.3]
    np.testing.assert_allclose(sys.dynamics(0.0, x, u),
                               rhs(x, 0.3, p, load_force=250.0), rtol=FORMULA_RTOL)
    assert sys.output(0.0, x, u)[0] == pytest.approx(p.A * x[2], rel=FORMULA_RTOL)
    assert sys.ninputs == (2 if which == "mass" else 1)


# ------------------------------------------------------------------------------ operating point


@pytest.mark.parametrize("force", [-2500.0, -1.0, 0.0, 800.0, 3000.0])
@pytest.mark.parametrize("which", ["mass", "rigid"])
def test_operating_point_is_an_equilibrium_holding_the_force(physical, force, which):
    p = physical if which == "mass" else dataclasses.replace(physical, load="rigid")
    op = operating_point(p, force)
    x_op, u_op = op
    assert output(x_op, p) == pytest.approx(force, rel=FORMULA_RTOL, abs=1e-12)
    dx = rhs(x_op, u_op, p)
    # each derivative vanishes relative to the terms that make it up
    assert abs(dx[2]) <= 1e-9 * (p.beta * abs(x_op[2]) + 1e-30)
    assert abs(dx[1]) <= 1e-9 * (p.A * abs(x_op[2]) / p.m + 1e-30)
    assert dx[3] == pytest.approx(0.0, abs=1e-9 * abs(x_op[3]) / p.tau + 1e-30)
    kq, kc = flow_coefficients(p, x_op)
    assert op.Kq == kq and op.Kc == kc


def test_operating_point_beyond_the_stall_force_raises(physical):
    with pytest.raises(InputError, match="stall force"):
        operating_point(physical, 1.01 * physical.max_force)


def test_linearization_at_a_loaded_point_uses_the_flow_pressure_coefficient(physical):
    op = operating_point(physical, 1500.0)
    G = linearize(physical, *op)
    a = np.asarray(G.A)
    four_b = 4 * physical.beta_e / physical.Vt
    assert a[2, 2] == pytest.approx(-four_b * (physical.Ctm + op.Kc), rel=FORMULA_RTOL)
    assert a[2, 3] == pytest.approx(four_b * op.Kq, rel=FORMULA_RTOL)
    assert list(G.state_labels) == ["x_p", "v_p", "P_L", "x_v"]


def test_load_input_enters_the_motion_equation(physical):
    G = linearize(physical, load_input=True)
    assert list(G.input_labels) == ["u", "F_load"]
    np.testing.assert_allclose(np.asarray(G.B)[:, 1], [0.0, -1.0 / physical.m, 0.0, 0.0])


# ------------------------------------------------------------------------------ reduction


def test_balanced_reduction_respects_its_error_bound(physical):
    from hinf_lmi import hinf_norm

    G = linearize(physical)
    for method in ("truncate", "matchdc"):
        red = reduce_model(G, 2, method=method)
        assert red.reduced.nstates == 2
        assert red.error_bound == pytest.approx(2 * red.hankel_singular_values[2:].sum(),
                                                rel=FORMULA_RTOL)
        assert red.hinf_error <= red.error_bound * (1 + HINF_RTOL)
        err = control.ss(scaled_realization(G)) - scaled_realization(red.reduced)
        assert hinf_norm(err)[0] == pytest.approx(red.hinf_error, rel=HINF_RTOL)
    red = reduce_model(G, 2, method="matchdc")
    assert float(np.real(control.dcgain(red.reduced))) == pytest.approx(
        float(np.real(control.dcgain(G))), rel=1e-8)


def test_reduction_of_a_second_order_model_is_exact(paper):
    red = reduce_model(linearize(paper), 2)
    assert red.error_bound == 0.0 and red.hinf_error == 0.0


def test_reduction_rejects_unstable_models():
    with pytest.raises(InputError, match="stable"):
        reduce_model(control.ss([[1.0, 0.0], [0.0, -2.0]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]]), 1)


def test_scaled_realization_keeps_the_transfer_function(physical):
    G = linearize(physical)
    Gs = scaled_realization(G)
    w = np.array([0.1, 7.6, 132.0, 1e3])
    np.testing.assert_allclose(Gs(1j * w), G(1j * w), rtol=1e-10)
    zeros = np.sort_complex(control.zeros(Gs))
    wn, zeta = math.sqrt(physical.k / physical.m), physical.b / (2 * math.sqrt(physical.k * physical.m))
    np.testing.assert_allclose(zeros, np.sort_complex(np.roots([1, 2 * zeta * wn, wn * wn])),
                               rtol=1e-9)
