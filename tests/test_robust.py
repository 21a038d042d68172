"""Tests of hinf_lmi.robust (certificates over a polytope, synthesis) and experiments.robust_box (the EHSS box).

Soundness is tested against an independent lower bound: the closed-loop H∞ norm (hinf_lmi.hinf_norm) on a dense
grid of the box; a certificate below it would be wrong.
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
from experiments.ehss import EHSSParams, linearize, operating_point

import hinf_lmi
from experiments.robust_box import EHSSFamily, box_grid, box_pieces, ehss_family
from hinf_lmi.errors import InputError, UnsupportedProblemError
from hinf_lmi.robust import (
    AffinePlantFamily,
    box_vertices,
    certify,
    certify_union,
    grid_worst_case,
    lattice_points,
    synthesize,
)

#: The linearization is affine in θ = (βe, βe·Ctm): the fitted affine model must reproduce it to rounding
#: (products of a few floating-point numbers), far below this.
AFFINE_RTOL = 1e-12
#: A one-point box has γ_wc = the H∞ norm there; the certificate may exceed it by the solver's accuracy (about
#: 1e-5 relative here) and the re-check's rounding margins.
ONE_POINT_RTOL = 1e-4
#: hinf_norm's returned value is attained and within 1 + 2·1e-10 below the norm: a certified bound may not be below
#: the grid value by more than this.
NORM_RTOL = 1e-9
#: Two realisations of the same generalized plant agree in frequency response to rounding (the plant entries span
#: 1e-14 .. 1e13 before scaling).
FRESP_RTOL = 1e-8
#: The default box of the study.
BOX = ((0.2e9, 2.0e9), (1e-14, 1e-12))
#: Size of the dense soundness grid (per axis); the corners are part of it.
DENSE_N = 50


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)) if b.size else 0.0


@pytest.fixture(scope="module")
def ehss() -> EHSSFamily:
    return ehss_family(*BOX)


# ------------------------------------------------------------------------------------------- the affine claim
@pytest.mark.parametrize("params, force", [
    (EHSSParams.paper_calibrated(), 0.0),
    (EHSSParams.paper_calibrated(), 1500.0),
    (EHSSParams.alleyne_hedrick(), 0.0),
    (EHSSParams.alleyne_hedrick(), 1500.0),
])
def test_linearization_is_affine_in_theta(params: EHSSParams, force: float) -> None:
    """linearize() at random (βe, Ctm) of the box equals an affine function of (βe, βe·Ctm), for the rigid and
    the mass load, at zero and at a nonzero force."""
    (b0, b1), (c0, c1) = BOX

    def G(theta: np.ndarray) -> control.StateSpace:
        p = dataclasses.replace(params, beta_e=float(theta[0]), Ctm=float(theta[1] / theta[0]))
        return linearize(p, *operating_point(p, force))

    verts = np.array([[b0, b0 * c0], [b0, b0 * c1], [b1, b1 * c0], [b1, b1 * c1]])
    fam = AffinePlantFamily.fit(G, verts)
    rng = np.random.default_rng(0)
    for _ in range(25):
        b, c = rng.uniform(b0, b1), rng.uniform(c0, c1)
        p = dataclasses.replace(params, beta_e=b, Ctm=c)
        lin = linearize(p, *operating_point(p, force))
        aff = fam.matrices([b, b * c])
        for M, ref in zip(aff, (lin.A, lin.B, lin.C, lin.D)):
            assert _rel(M, np.asarray(ref)) <= AFFINE_RTOL
    # B, C, D do not depend on θ
    for coef in fam.coefficients:
        assert np.all(np.asarray(coef.B) == 0) and np.all(np.asarray(coef.C) == 0)


def test_generalized_plant_is_affine_in_theta(ehss: EHSSFamily) -> None:
    """With fixed weights the mixed-sensitivity generalized plant of linearize() is affine in θ as well."""
    (b0, b1), (c0, c1) = BOX
    rng = np.random.default_rng(2)
    for _ in range(25):
        b, c = rng.uniform(b0, b1), rng.uniform(c0, c1)
        P = ehss.generalized(b, c)
        for M, ref in zip(ehss.family.matrices(EHSSFamily.theta(b, c)), (P.A, P.B, P.C, P.D)):
            assert _rel(M, np.asarray(ref)) <= AFFINE_RTOL


def test_box_image_is_the_corner_quadrilateral(ehss: EHSSFamily) -> None:
    """Box points map into the convex hull of the 4 corner images, and points of that hull have preimages in the box."""
    (b0, b1), (c0, c1) = BOX
    rng = np.random.default_rng(1)
    pts = EHSSFamily.theta(rng.uniform(b0, b1, 40), rng.uniform(c0, c1, 40))
    assert ehss.family.contains(pts).all()
    lam = rng.dirichlet(np.ones(4), 40)
    hull_pts = lam @ ehss.family.vertices
    beta, ctm = hull_pts[:, 0], hull_pts[:, 1] / hull_pts[:, 0]
    assert np.all((beta >= b0 * (1 - 1e-12)) & (beta <= b1 * (1 + 1e-12)))
    assert np.all((ctm >= c0 * (1 - 1e-12)) & (ctm <= c1 * (1 + 1e-12)))
    # a point outside the quadrilateral (inside its bounding box) is not contained
    assert not ehss.family.contains([[b0, b1 * c1]]).any()


def test_generalized_plant_matches_hinf_lmi(ehss: EHSSFamily) -> None:
    """The family's generalized plant has the frequency response of hinf_lmi.generalized_plant on the same G."""
    w = ehss.weights
    for b, c in ((0.3e9, 2e-14), (1.5e9, 7e-13)):
        P = ehss.family.at(EHSSFamily.theta(b, c))
        ref = hinf_lmi.generalized_plant(ehss.plant(b, c), w["W1"], w["W2"], w["W3"]).P
        for om in (1e-3, 1.0, 30.0, 1e3):
            h1 = np.asarray(P(1j * om))
            h2 = np.asarray(ref(1j * om))
            assert np.max(np.abs(h1 - h2)) <= FRESP_RTOL * np.max(np.abs(h2))


# ---------------------------------------------------------------------------------------------------- soundness
def _controllers(ehss: EHSSFamily) -> list[control.StateSpace]:
    (b0, b1), (c0, c1) = BOX
    out = []
    for (b, c), backoff in [((b0, c1), 1.01), ((b0, c1), 1.2), ((b0, c1), 2.0), ((b0, c0), 1.01),
                            ((b1, c1), 1.01), ((b1, c1), 1.5), ((5e8, 1e-13), 1.01), ((5e8, 3e-13), 1.3),
                            ((1e9, 5e-13), 1.01), ((0.3e9, 6e-13), 1.1)]:
        d = hinf_lmi.hinfsyn(ehss.generalized(b, c), 1, 1, method="riccati", backoff=backoff)
        out.append(d.K)
    return out


@pytest.mark.slow
def test_certificates_bound_the_dense_grid(ehss: EHSSFamily) -> None:
    """For 10 controllers that stabilise the box, every certificate issued is >= the 50x50 (+ corners) grid worst."""
    _, _, pts = box_grid(ehss, DENSE_N)
    certified = {"quadratic": 0, "polytopic": 0}
    for K in _controllers(ehss):
        ev = grid_worst_case(K, ehss.family, 1, 1, pts)
        if not np.isfinite(ev.worst):
            continue   # does not stabilise the whole box: not a soundness case
        for method in ("quadratic", "polytopic"):
            cert = certify(K, ehss.family, 1, 1, method=method, grid=ehss.family.vertices[:0])
            if cert.certified:
                certified[method] += 1
                assert cert.gamma_wc >= ev.worst * (1 - NORM_RTOL), (method, cert.gamma_wc, ev.worst)
            else:
                assert cert.status in ("infeasible", "solver_failed", "unverified")
    # not vacuous: measured 7 of 10 polytopic and 2 of 10 quadratic certificates (the others: Clarabel fails on
    # the quadratic LMIs, which are infeasible or nearly so for controllers designed far from the worst corner)
    assert certified["polytopic"] >= 6 and certified["quadratic"] >= 1


def test_pdlf_and_union_bound_the_grid(ehss: EHSSFamily) -> None:
    K = hinf_lmi.hinfsyn(ehss.generalized(0.2e9, 1e-12), 1, 1, method="riccati").K
    _, _, pts = box_grid(ehss, 20)
    cert = certify(K, ehss.family, 1, 1, method="pdlf", grid=pts)
    assert cert.certified
    assert cert.gamma_wc >= cert.grid_worst * (1 - NORM_RTOL)
    assert cert.certified_set.startswith("bounding box")
    union = certify_union(K, box_pieces(ehss, 2), 1, 1, method="polytopic", grid=pts)
    assert union.certified
    assert union.gamma_wc >= cert.grid_worst * (1 - NORM_RTOL)
    assert union.gamma_wc <= certify(K, ehss.family, 1, 1, method="polytopic", grid=3).gamma_wc * (1 + NORM_RTOL)


def _saddle_family() -> AffinePlantFamily:
    """A(θ) = [[-1, 10(1-θ)], [10θ, -1]]: stable at θ = 0 and 1 (triangular), unstable at θ = 1/2 (eigenvalues -1 ± 5)."""
    B = np.array([[1.0, 0.0], [0.0, 1.0]])
    C = np.array([[1.0, 0.0], [0.0, 1.0]])
    P0 = control.ss([[-1.0, 10.0], [0.0, -1.0]], B, C, np.zeros((2, 2)))
    P1 = control.ss([[0.0, -10.0], [10.0, 0.0]], np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)))
    return AffinePlantFamily(P0, [P1], [[0.0], [1.0]])


def test_destabilised_interior_point_is_never_certified() -> None:
    fam = _saddle_family()
    K = control.ss([], [], [], [[0.0]])   # u = 0: the closed loop is A(θ)
    for v in fam.vertices:
        assert hinf_lmi.is_stable(fam.at(v).A)
    assert not hinf_lmi.is_stable(fam.at([0.5]).A)
    for method in ("quadratic", "polytopic", "pdlf"):
        # with the vertices only, the grid sees no instability: the LMIs alone must refuse
        cert = certify(K, fam, 1, 1, method=method, grid=fam.vertices[:0])
        assert not cert.certified and not np.isfinite(cert.gamma_wc)
        assert cert.status in ("infeasible", "solver_failed", "unverified")
        # a grid through the interior reports the instability as a result, not an exception
        cert = certify(K, fam, 1, 1, method=method, grid=4)
        assert cert.status == "not_robustly_stable" and not cert.certified
        assert np.any(np.isclose(cert.unstable_points[:, 0], 0.5))


@pytest.mark.parametrize("point, backoff", [
    ((0.2e9, 1e-12), 1.01),
    ((1e9, 1e-13), 1.5),
    # measured 1.7e-4: Clarabel stops "inaccurate" on the near-singular BRL of this near-optimal controller
    pytest.param((1e9, 1e-13), 1.01, marks=pytest.mark.xfail(strict=True, reason="solver accuracy 1.7e-4 > 1e-4")),
])
def test_one_point_box_equals_the_norm(point, backoff) -> None:
    one = ehss_family((1e9, 1e9), (1e-13, 1e-13))
    assert one.family.vertices.shape == (1, 2)
    P = one.family.vertices_plants()[0]
    K = hinf_lmi.hinfsyn(one.generalized(*point), 1, 1, method="riccati", backoff=backoff).K
    norm = hinf_lmi.hinf_norm(hinf_lmi.closed_loop(P, K, 1, 1))[0]
    for method in ("quadratic", "polytopic", "pdlf"):
        cert = certify(K, one.family, 1, 1, method=method)
        assert cert.certified, cert.message
        assert norm * (1 - NORM_RTOL) <= cert.gamma_wc <= norm * (1 + ONE_POINT_RTOL), (method, cert.gamma_wc)


def test_unstable_at_a_vertex_is_a_result() -> None:
    fam = _saddle_family()
    fam2 = AffinePlantFamily(fam.nominal, fam.coefficients, [[0.0], [0.5]])
    cert = certify(control.ss([], [], [], [[0.0]]), fam2, 1, 1)
    assert cert.status == "not_robustly_stable" and cert.gamma_wc == np.inf


# ----------------------------------------------------------------------------------------------------- synthesis
def test_synthesis_is_certified_and_monotone(ehss: EHSSFamily) -> None:
    K0 = hinf_lmi.hinfsyn(ehss.generalized(0.2e9, 1e-12), 1, 1, method="riccati").K
    rd = synthesize(ehss.family, 1, 1, K0=K0, iterations=1, maxfev=150, final_methods=("polytopic",))
    assert rd.ok
    assert all(a >= b for a, b in zip(rd.history, rd.history[1:]))
    assert rd.gamma_wc <= rd.history[0]
    _, _, pts = box_grid(ehss, 15)
    ev = grid_worst_case(rd.K, ehss.family, 1, 1, pts)
    assert rd.gamma_wc >= ev.worst * (1 - NORM_RTOL)
    assert rd.lower_bound <= ev.worst * (1 + 1e-6)   # no controller beats a per-point optimum
    assert rd.ratio == pytest.approx(rd.gamma_wc / rd.lower_bound)


def test_synthesis_rejects_an_uncertified_start() -> None:
    with pytest.raises(InputError, match="K0 is not certified"):
        synthesize(_saddle_family(), 1, 1, K0=control.ss([], [], [], [[0.0]]), iterations=1)


# ----------------------------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("lower, upper", [((1.0, 2.0), (0.5, 3.0)), ((0.0,), (1.0, 2.0)), ((), ()),
                                          ((np.nan, 0.0), (1.0, 1.0))])
def test_box_vertices_rejects_bad_boxes(lower, upper) -> None:
    with pytest.raises(InputError):
        box_vertices(lower, upper)


def test_box_vertices_collapses_fixed_coordinates() -> None:
    assert box_vertices([1.0, 2.0], [1.0, 2.0]).shape == (1, 2)
    assert box_vertices([0.0, 2.0], [1.0, 2.0]).shape == (2, 2)


@pytest.mark.parametrize("beta, ctm", [((2e9, 0.2e9), (1e-14, 1e-12)), ((0.2e9, 2e9), (1e-12, 1e-14)),
                                       ((-1.0, 2e9), (1e-14, 1e-12)), ((0.2e9, 2e9), (-1e-14, 1e-12)),
                                       ((0.2e9,), (1e-14, 1e-12))])
def test_ehss_family_rejects_bad_boxes(beta, ctm) -> None:
    with pytest.raises(InputError):
        ehss_family(beta, ctm)


def test_family_validation() -> None:
    P0 = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 2)))
    P1 = control.ss([[-1.0]], [[0.0, 0.0]], [[0.0], [0.0]], np.zeros((2, 2)))
    with pytest.raises(InputError, match="empty polytope"):
        AffinePlantFamily(P0, [P1], np.zeros((0, 1)))
    with pytest.raises(InputError, match="coordinates"):
        AffinePlantFamily(P0, [P1], [[0.0, 1.0], [1.0, 0.0]])            # 2 coordinates, 1 parameter
    with pytest.raises(InputError, match="degenerate"):
        AffinePlantFamily(P0, [P1], [[0.0], [1.0], [0.0]])
    with pytest.raises(InputError, match="coefficients"):
        AffinePlantFamily(P0, [], [[0.0]])
    with pytest.raises(InputError, match="shape"):
        AffinePlantFamily(P0, [control.ss([[-1.0, 0], [0, 1]], np.zeros((2, 2)), np.zeros((2, 2)),
                                          np.zeros((2, 2)))], [[0.0]])
    with pytest.raises(InputError, match="finite"):
        AffinePlantFamily(P0, [P1], [[np.inf]])
    fam = AffinePlantFamily(P0, [P1], [[0.0], [1.0]])
    with pytest.raises(InputError):
        fam.at([0.0, 1.0])
    K = control.ss([], [], [], [[-1.0]])
    with pytest.raises(InputError, match="method"):
        certify(K, fam, 1, 1, method="sos")
    with pytest.raises(InputError, match="AffinePlantFamily"):
        certify(K, P0, 1, 1)
    with pytest.raises(InputError, match="inputs"):
        certify(control.ss([], [], [], [[1.0, 1.0]]), fam, 1, 1)
    with pytest.raises(InputError):
        certify(K, fam, 1, 1, grid=np.ones((3, 2)))


def test_parameter_dependent_d22_is_unsupported() -> None:
    P0 = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 2)))
    P1 = control.ss([[0.0]], [[0.0, 0.0]], [[0.0], [0.0]], [[0.0, 0.0], [0.0, 1.0]])
    fam = AffinePlantFamily(P0, [P1], [[0.0], [0.1]])
    with pytest.raises(UnsupportedProblemError, match="D22"):
        certify(control.ss([], [], [], [[-0.5]]), fam, 1, 1)


def test_lattice_contains_vertices() -> None:
    v = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    pts = lattice_points(v, 4)
    assert len(pts) == 15
    for vert in v:
        assert np.any(np.all(np.isclose(pts, vert), axis=1))


def test_write_robust_report_rejects_other_objects(tmp_path) -> None:
    from experiments.robust_box import write_robust_report

    with pytest.raises(InputError, match="RobustStudy"):
        write_robust_report({"gamma": 1.0}, tmp_path)


def test_synthesis_argument_checks(ehss: EHSSFamily) -> None:
    K0 = control.ss([], [], [], [[0.0]])
    for kwargs in ({"iterations": -1}, {"maxfev": 0}, {"method": "sos"}, {"final_methods": ()},
                   {"final_methods": ("sos",)}):
        with pytest.raises(InputError):
            synthesize(ehss.family, 1, 1, K0=K0, **kwargs)
