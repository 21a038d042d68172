"""Tests of hinf_lmi.robust on small hand-made families: validation of families and arguments, certificates that
must refuse (an interior point destabilised, an unstable vertex), unsupported closed loops, the lattice grid, and
the synthesis on a first-order family.

The EHSS box (certificates and synthesis on the case study, soundness against a dense grid) is tested in
tests/experiments/studies/test_robust_box.py.
"""

from __future__ import annotations

import control
import numpy as np
import pytest

import hinf_lmi
import hinf_lmi.robust
from hinf_lmi.errors import InputError, UnsupportedProblemError
from hinf_lmi.robust import AffinePlantFamily, box_vertices, certify, certify_union, lattice_points, synthesize

#: hinf_norm's returned value is attained and within 1 + 2·1e-10 below the norm: a certified bound may not be below
#: a grid value by more than this.
NORM_RTOL = 1e-9
#: The Riccati γ_opt behind the lower bound is a bisection result, above the optimum by up to its accuracy (the
#: EHSS tests use the same slack): here a static gain attains the optimum at θ = 1 to about 2e-9.
LB_RTOL = 1e-6

def _saddle_family() -> AffinePlantFamily:
    """A(θ) = [[-1, 10(1-θ)], [10θ, -1]]: stable at θ = 0 and 1 (triangular), unstable at θ = 1/2
    (eigenvalues -1 ± 5)."""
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


def test_failed_quadratic_certificate_says_what_was_tried_and_why() -> None:
    """The vertices of the saddle family are stable but their midpoint is not, so no common Lyapunov matrix exists:
    the message lists every coordinate system tried and the quadratic-stability diagnosis (a negative margin)."""
    fam = _saddle_family()
    cert = certify(control.ss([], [], [], [[0.0]]), fam, 1, 1, method="quadratic", grid=fam.vertices[:0])
    assert not cert.certified
    attempts = cert.margins["attempts"]
    assert len(attempts) >= 2 and f"in the {len(attempts)} coordinate systems tried" in cert.message
    for a in attempts:
        assert f"{a['coordinates']}: {a['sdp_status']}" in cert.message
    assert cert.margins["quadratic_stability_margin"] < 0
    assert "no common Lyapunov matrix" in cert.message and "method='polytopic'" in cert.message
    assert "\n" not in cert.message


def test_unstable_at_a_vertex_is_a_result() -> None:
    fam = _saddle_family()
    fam2 = AffinePlantFamily(fam.nominal, fam.coefficients, [[0.0], [0.5]])
    cert = certify(control.ss([], [], [], [[0.0]]), fam2, 1, 1)
    assert cert.status == "not_robustly_stable" and cert.gamma_wc == np.inf


def test_synthesis_rejects_an_uncertified_start() -> None:
    with pytest.raises(InputError, match="K0 is not certified"):
        synthesize(_saddle_family(), 1, 1, K0=control.ss([], [], [], [[0.0]]), iterations=1)


@pytest.mark.parametrize("lower, upper", [((1.0, 2.0), (0.5, 3.0)), ((0.0,), (1.0, 2.0)), ((), ()),
                                          ((np.nan, 0.0), (1.0, 1.0))])
def test_box_vertices_rejects_bad_boxes(lower, upper) -> None:
    with pytest.raises(InputError):
        box_vertices(lower, upper)


def test_box_vertices_collapses_fixed_coordinates() -> None:
    assert box_vertices([1.0, 2.0], [1.0, 2.0]).shape == (1, 2)
    assert box_vertices([0.0, 2.0], [1.0, 2.0]).shape == (2, 2)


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


def test_synthesis_argument_checks() -> None:
    K0 = control.ss([], [], [], [[0.0]])
    for kwargs in ({"iterations": -1}, {"maxfev": 0}, {"method": "sos"}, {"final_methods": ()},
                   {"final_methods": ("sos",)}):
        with pytest.raises(InputError):
            synthesize(_saddle_family(), 1, 1, K0=K0, **kwargs)


def _first_order_family() -> AffinePlantFamily:
    """ẋ = -θ x + w1 + u, z = [x; 0.1 u], y = x + 0.1 w2, θ ∈ [1, 3] (slowest, hardest plant at θ = 1)."""
    B = np.array([[1.0, 0.0, 1.0]])
    C = np.array([[1.0], [0.0], [1.0]])
    D = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.1], [0.0, 0.1, 0.0]])
    P0 = control.ss([[0.0]], B, C, D)
    P1 = control.ss([[-1.0]], np.zeros((1, 3)), np.zeros((3, 1)), np.zeros((3, 3)))
    return AffinePlantFamily(P0, [P1], [[1.0], [3.0]])


def test_synthesis_improves_a_poor_start_and_stays_certified() -> None:
    """From the weak static gain u = -y the minimax rounds lower the certified γ_wc to the lower bound."""
    fam = _first_order_family()
    K0 = control.ss([], [], [], [[-1.0]])
    rd = synthesize(fam, 1, 1, K0=K0, iterations=2, maxfev=200, final_methods=("polytopic", "quadratic"))
    assert rd.ok and rd.certificate.certified
    assert all(a >= b for a, b in zip(rd.history, rd.history[1:]))
    assert rd.gamma_wc < rd.history[0] * (1 - 0.1)    # the start is far from the best static gain
    pts = lattice_points(fam.vertices, 16)
    worst = max(hinf_lmi.hinf_norm(hinf_lmi.closed_loop(fam.at(p), rd.K, 1, 1))[0] for p in pts)
    assert rd.gamma_wc >= worst * (1 - NORM_RTOL)
    assert rd.lower_bound <= worst * (1 + LB_RTOL)     # no controller beats the per-vertex optimum
    # here the optimum at the hardest vertex is attained by a static gain, and the synthesis finds it: measured
    # γ_wc / LB = 1 - 8e-10 (u = -13.18 y, from γ_wc = 0.505 at u = -y)
    assert abs(rd.ratio - 1.0) <= LB_RTOL
    assert rd.ratio == pytest.approx(rd.gamma_wc / rd.lower_bound)


def _two_parameter_family() -> AffinePlantFamily:
    """ẋ = A(θ) x + [1; 0] w + [0; 1] u with A(θ) = [[-1 - θ1, 1], [-θ2, -2]], z = [x1; 0.1 u], y = x2 + 0.1 w,
    θ ∈ [0, 1] × [-0.5, 0.5]: four vertices; with a first-order controller the closed loop has three states."""
    B = np.array([[1.0, 0.0], [0.0, 1.0]])
    C = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    D = np.array([[0.0, 0.0], [0.0, 0.1], [0.1, 0.0]])
    P0 = control.ss([[-1.0, 1.0], [0.0, -2.0]], B, C, D)
    zero = (np.zeros((2, 2)), np.zeros((3, 2)), np.zeros((3, 2)))
    P1 = control.ss([[-1.0, 0.0], [0.0, 0.0]], *zero)
    P2 = control.ss([[0.0, 0.0], [-1.0, 0.0]], *zero)
    return AffinePlantFamily(P0, [P1, P2], box_vertices([0.0, -0.5], [1.0, 0.5]))


@pytest.mark.parametrize("method", ["polytopic", "quadratic"])
def test_direct_sdp_assembly_is_cvxpys_problem(method, monkeypatch) -> None:
    """Clarabel's data assembled directly are cvxpy's canonicalisation of the cvxpy formulation bit for bit: both
    routes give the same certificate — bound, Lyapunov matrices, every coordinate system's solver status and
    optimum — on a 3-state closed loop with four vertices (certified) and on the saddle family (no certificate)."""
    cases = [(control.ss([[-3.0]], [[1.0]], [[-2.0]], [[-0.5]]), _two_parameter_family(), 2),
             (control.ss([], [], [], [[0.0]]), _saddle_family(), np.zeros((0, 1)))]
    statuses = []
    for K, fam, grid in cases:
        certs = []
        for route in ("direct", "cvxpy"):
            monkeypatch.setattr(hinf_lmi.robust, "SDP_ASSEMBLY", route)
            certs.append(certify(K, fam, 1, 1, method=method, grid=grid))
        a, b = certs
        assert a.status == b.status and a.gamma_wc == b.gamma_wc
        assert len(a.lyapunov) == len(b.lyapunov)
        assert all(np.array_equal(x, y) for x, y in zip(a.lyapunov, b.lyapunov))
        attempts = [[(t["coordinates"], t["sdp_status"], t["sdp_gamma"], t["gamma_wc"]) for t in c.margins["attempts"]]
                    for c in certs]
        assert attempts[0] == attempts[1]
        statuses.append(a.status)
    assert statuses[0] == "ok" and statuses[1] != "ok"    # the saddle family: the LMIs must refuse


def test_synthesis_stops_the_certificate_of_a_candidate_that_cannot_improve() -> None:
    """Once converged, each new candidate is refuted by one piece (the incumbent's worst, certified first) without
    certifying the others; the returned γ_wc is certify_union's own for the returned controller."""
    fam = _first_order_family()
    pcs = [AffinePlantFamily(fam.nominal, fam.coefficients, [[1.0], [2.0]]),
           AffinePlantFamily(fam.nominal, fam.coefficients, [[2.0], [3.0]])]
    rd = synthesize(fam, 1, 1, K0=control.ss([], [], [], [[-1.0]]), iterations=3, maxfev=100, pieces=pcs, rtol=0.0,
                    final_methods=("polytopic",))
    records = rd.diagnostics["records"]
    accepted = [r for r in records if r["accepted"]]
    rejected = [r for r in records if "rejected_by" in r]
    assert [r["certified_gamma"] for r in accepted] == list(rd.history[1:])
    assert rejected and all(not r["accepted"] and np.isnan(r["certified_gamma"]) for r in rejected)
    assert all(r["rejected_by"].startswith(("piece ", "grid worst ")) for r in rejected)
    union = certify_union(rd.K, pcs, 1, 1, method="polytopic")
    assert rd.certificates["polytopic_union"].gamma_wc == union.gamma_wc == rd.history[-1]


@pytest.mark.parametrize("seed", range(8))
def test_rounding_bound_of_the_recheck_holds_in_exact_arithmetic(seed) -> None:
    """The re-check's BRL matrix (products in extended precision, rounded once to double) differs from the exact
    matrix of the same floating-point data by at most the elementwise bound, on badly scaled data; where long double
    is wider than double the bound is far below the double-precision one."""
    from fractions import Fraction

    rng = np.random.default_rng(seed)
    n, nw, nz = 6, 1, 2
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    X = (Q * 10.0 ** rng.uniform(-8, 8, n)) @ Q.T
    X = 0.5 * (X + X.T)
    A = rng.standard_normal((n, n)) * 10.0 ** rng.uniform(-3, 4, (n, n))
    B = rng.standard_normal((n, nw))
    C = rng.standard_normal((nz, n))
    D = rng.standard_normal((nz, nw))
    L = hinf_lmi.robust._brl(A, B, C, D, X, 1.5)
    E = hinf_lmi.robust._brl_bound((A, B, C, D), X)
    Xf = [[Fraction(v) for v in row] for row in X]
    Af = [[Fraction(v) for v in row] for row in A]
    Bf = [[Fraction(v) for v in row] for row in B]
    XA = [[sum(Xf[i][k] * Af[k][j] for k in range(n)) for j in range(n)] for i in range(n)]
    for i in range(n):
        for j in range(n):
            assert abs(Fraction(L[i, j]) - (XA[i][j] + XA[j][i])) <= Fraction(E[i, j]), (i, j)
        for j in range(nw):
            exact = sum(Xf[i][k] * Bf[k][j] for k in range(n))
            assert abs(Fraction(L[i, n + j]) - exact) <= Fraction(E[i, n + j]), (i, j)
    if np.finfo(np.longdouble).eps < 1e-18:
        Ed = hinf_lmi.robust._brl_bound((A, B, C, D), X, extended=False)
        assert np.all(E[:n, :n] <= Ed[:n, :n])
        assert np.max(E[:n, :n] / Ed[:n, :n]) < 0.6
