"""Upper bounds on a singular plant's infimum from verified controllers.

On a singular plant (rank-deficient D12 or D21) the infimum of the projected LMIs of Gahinet & Apkarian (1994) is not
attained, and the γ their solver certifies can stop well above it.  A controller whose closed loop is certified
stable proves the optimum at most its norm, so the general route's γ step also forms the central controllers of the
regularised plants P_ε (:func:`hinf_lmi.methods.lmi.general.general_gamma_step`), and the pipeline lowers γ_opt to
the delivered controller's norm when that is lower.  Every bound is checked here on the closed loop formed again:
stability by the Lyapunov certificate called directly, the norm by python-control's ``linfnorm`` (SLICOT AB13DD)
and by a frequency grid (on the stiff loop below AB13DD is 3e-5 above every value of the response, so the grid is
the check there).  Plants: ``tests/data/compleib_singular.json`` (COMPleib 1.1, see ``tests/data/README.md``) and
one random plant.
"""

from __future__ import annotations

import json
from pathlib import Path

import control as ct
import numpy as np
import pytest

import hinf_lmi
from hinf_lmi import hinfsyn
from hinf_lmi.certificate import certify_hurwitz
from hinf_lmi.interpolation_bound import interpolation_bound
from hinf_lmi.methods.lmi.general import general_gamma_step
from hinf_lmi.tolerances import FAST_POLE_FACTOR, GAMMA_GAP_MAX, GAMMA_UPPER_MIN_RTOL

DATA = json.loads((Path(__file__).resolve().parents[1] / "data" / "compleib_singular.json").read_text())
#: Agreement of SLICOT AB13DD's norm with hinf-lmi's (each routine's accuracy, 1e-10, plus rounding in forming the
#: closed loop; the same slack as the verification's).
NORM_RTOL = 1e-6
#: Frequencies of the grid check (and of its refinement around the largest value).
GRID_POINTS = 1500
#: Relative rounding allowed when comparing γ_b with backoff·γ_opt (the same product, formed twice).
GAMMA_B_RTOL = 1e-12
#: How far a verified controller lowers AC12's γ_opt at least (measured 2.7 % with the pipeline's rule alone).
AC12_MIN_GAIN = 1e-2
#: On TF2 and REA3 the verified central controllers of P_ε reach the optimum, which the interpolation bound proves
#: (at s = 0, a pole of P22), to this (measured 1.2e-9 and 1.2e-9).
AT_OPTIMUM_RTOL = 1e-6
#: AB13DD's norm of a loop that hinf-lmi computes as exactly 0 (NN10): rounding only.
ZERO_NORM_ATOL = 1e-12


def _plant(name):
    d = DATA[name]
    return ct.ss(*(np.array(d[k], dtype=float) for k in "ABCD")), d["nmeas"], d["ncon"]


def _independent_norm(P, K, nmeas, ncon):
    """Certified-stable closed loop's norm by SLICOT AB13DD (python-control), or fail."""
    cl = hinf_lmi.closed_loop(P, K, nmeas, ncon)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    return float(ct.linfnorm(cl)[0])


#: The sampled frequency-response peak of a stiff loop (central controllers of P_ε at small ε, poles up to 2e6 rad/s)
#: carries its own rounding error: measured up to 1.0e-6 above hinf_lmi's bound (ROC9, Sandybridge kernel), where
#: SLICOT AB13DD's norm moves by up to 1 % between BLAS kernels.
STIFF_PEAK_RTOL = 1e-5


def _outside_check(P, K, nmeas, ncon, bound):
    """The closed loop certified stable and its frequency response's sampled peak (:func:`_grid_peak`) within the
    bound (to STIFF_PEAK_RTOL)."""
    assert certify_hurwitz(np.asarray(hinf_lmi.closed_loop(P, K, nmeas, ncon).A)).certified
    assert _grid_peak(P, K, nmeas, ncon) <= bound * (1 + STIFF_PEAK_RTOL)


def _grid_peak(P, K, nmeas, ncon):
    """Largest σ_max of the closed loop's frequency response on a log grid over the poles' range, refined around
    its largest value: a lower estimate of the norm computed without any Hamiltonian."""
    A, B, C, D = (np.asarray(M) for M in ct.ssdata(hinf_lmi.closed_loop(P, K, nmeas, ncon)))

    def smax(w):
        return np.linalg.svd(C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B) + D, compute_uv=False)[0]

    mods = np.abs(np.linalg.eigvals(A))
    grid = np.concatenate(([0.0], np.logspace(np.log10(mods.min()) - 2, np.log10(mods.max()) + 2, GRID_POINTS)))
    vals = np.array([smax(w) for w in grid])
    k = int(np.argmax(vals))
    fine = np.linspace(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)], GRID_POINTS)
    return max(float(vals.max()), max(smax(w) for w in fine))


@pytest.mark.slow
@pytest.mark.parametrize("name", [
    # TF2's projected LMIs certify 5200.087; P_ε's central controller at ε = 1e-2 achieves 5200.000
    "TF2",
    # REA3's certify 80.04 to 86.30, depending on the rounding; P_ε's central controller at ε = 1e-6 achieves 74.2513
    "REA3",
])
def test_gamma_step_bound_from_a_verified_controller(name):
    P, nmeas, ncon = _plant(name)
    state, diag, _ = general_gamma_step(P, nmeas, ncon)
    g_lmi = diag["gamma_certified"]
    optimum = interpolation_bound(P, nmeas, ncon, samples=False).gamma_lower
    assert optimum <= state.gamma_opt <= optimum * (1 + AT_OPTIMUM_RTOL)
    assert state.gamma_opt < g_lmi * (1 - GAMMA_UPPER_MIN_RTOL)
    assert diag["gamma_opt_source"].startswith("verified central controller of P_ε")
    achieved = _independent_norm(P, state.upper_controller, nmeas, ncon)
    assert achieved <= state.gamma_opt * (1 + NORM_RTOL)
    assert state.gamma_opt == pytest.approx(achieved, rel=NORM_RTOL)
    # the bound is above every value of the frequency response (without the slack it could fall below the peak of a
    # stiff loop, whose computed values scatter)
    assert _grid_peak(P, state.upper_controller, nmeas, ncon) <= state.gamma_opt


@pytest.mark.slow
def test_half_decade_steps_above_the_threshold():
    """TF1: P_ε's Riccati threshold γ_ε is itself a little low for P at ε = 1e-5 (P's loop with the central
    controller at γ_ε (1 + 1e-5) is unstable); the central controllers at the half-decade steps above it are
    certified, and the best of them bounds γ_opt within 1e-4 of the independent lower bound (at the decades alone
    the best was 1.3e-4 above it)."""
    P, nmeas, ncon = _plant("TF1")
    state, diag, _ = general_gamma_step(P, nmeas, ncon)
    assert diag["gamma_opt_source"].startswith("verified central controller of P_ε")
    # the loop is stiff (poles up to 1e5): AB13DD's norm can lie 9e-6 above the response at its own peak
    # frequency, so the frequency grid is the independent check
    cl = hinf_lmi.closed_loop(P, state.upper_controller, nmeas, ncon)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert _grid_peak(P, state.upper_controller, nmeas, ncon) <= state.gamma_opt
    d = hinfsyn(P, nmeas, ncon, method="lmi")
    assert d.gamma_opt == pytest.approx(state.gamma_opt, rel=NORM_RTOL)
    assert d.status == "ok" and d.gamma_gap <= GAMMA_GAP_MAX


@pytest.mark.slow
def test_rea3_design_at_the_lower_gamma():
    """REA3's design: γ_opt is the verified bound, the controller is delivered at backoff·γ_opt of that bound, and
    the independent lower bound stays below it.  Against the LMIs' γ the gap would be 0.07–0.14 (depending on the
    rounding); against the verified bound it is ~1e-9 (the interpolation bound at s = 0, where P22 has a pole)."""
    P, nmeas, ncon = _plant("REA3")
    d = hinfsyn(P, nmeas, ncon, method="lmi")
    assert d.status == "ok"
    assert not d.diagnostics["gamma_b_raised"]
    assert d.gamma_b == pytest.approx(1.01 * d.gamma_opt, rel=GAMMA_B_RTOL)
    assert d.gamma_opt < (1 - GAMMA_UPPER_MIN_RTOL) * d.diagnostics["gamma_certified"]
    assert d.diagnostics["gamma_opt_source"].startswith("verified central controller of P_ε")
    assert d.gamma_lower <= d.gamma_opt and d.gamma_gap <= GAMMA_GAP_MAX
    assert _independent_norm(P, d.K, nmeas, ncon) <= d.gamma_b * (1 + NORM_RTOL)


@pytest.mark.slow
def test_delivered_controller_lowers_gamma_opt(monkeypatch):
    """The pipeline's rule alone (the γ step's bound switched off): AC12's controller, designed at 1.01 × the LMIs'
    0.2373, achieves 0.2309, and that is the design's γ_opt."""
    import hinf_lmi.methods.lmi.general as general

    monkeypatch.setattr(general, "_controller_upper_bound", lambda state: None)
    P, nmeas, ncon = _plant("AC12")
    d = hinfsyn(P, nmeas, ncon, method="lmi")
    g_method = d.diagnostics["gamma_opt_method"]
    assert d.gamma_opt < g_method * (1 - AC12_MIN_GAIN)
    assert d.diagnostics["gamma_opt_source"].startswith("verified controller")
    assert d.gamma_opt == pytest.approx(d.gamma, rel=NORM_RTOL)
    achieved = _independent_norm(P, d.K, nmeas, ncon)
    assert achieved <= d.gamma_opt * (1 + NORM_RTOL)
    assert d.gamma_lower <= d.gamma_opt


@pytest.mark.slow
def test_zero_optimum():
    """NN10 (D12 = 0, D21 = 0): central controllers of P_ε achieve norm 0, so the optimum is 0; the gap is then 0
    with no lower bound to compute.  Of the controllers of norm 0 the bound keeps the one with the slowest poles,
    which is delivered at γ_b = 0 itself (within the fast-pole rule) and achieves 0 too."""
    P, nmeas, ncon = _plant("NN10")
    d = hinfsyn(P, nmeas, ncon, method="lmi")
    assert d.gamma_opt == 0.0 and d.gamma_gap == 0.0
    assert d.diagnostics["gamma_lower_method"] == "zero optimum"
    assert d.diagnostics["gamma_certified"] > 0
    assert _independent_norm(P, d.K, nmeas, ncon) <= ZERO_NORM_ATOL
    assert not d.diagnostics["gamma_b_raised"] and d.gamma_b == 0.0
    assert d.max_controller_pole <= FAST_POLE_FACTOR * d.omega_max
    upper = d.diagnostics["gamma_upper_controller"]
    assert upper["achieved"] == 0.0 and upper["max_pole"] <= FAST_POLE_FACTOR * d.omega_max
    assert d.status == "ok"



def _random_singular_plant(seed):
    """A random plant with D12 = 0 and D21 = 0 (6 states for this seed), built as in the offline soundness sweep."""
    rng = np.random.default_rng(seed)
    n, nw, nz, nu, ny = (int(rng.integers(2, 8)), int(rng.integers(1, 4)), int(rng.integers(1, 4)),
                         int(rng.integers(1, 3)), int(rng.integers(1, 3)))
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() - rng.uniform(-1, 1)) * np.eye(n)
    B1, B2 = rng.standard_normal((n, nw)), rng.standard_normal((n, nu))
    C1, C2 = rng.standard_normal((nz, n)), rng.standard_normal((ny, n))
    D11 = 0.3 * rng.standard_normal((nz, nw)) * (rng.random() < 0.5)
    D = np.block([[D11, np.zeros((nz, nu))], [np.zeros((ny, nw)), np.zeros((ny, nu))]])
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), D), ny, nu


@pytest.mark.slow
def test_bound_covers_a_stiff_loop():
    """A stiff loop (controller poles to 7e4 rad/s, response flat to 5e-7 from 0 to 0.5 rad/s) whose computed
    frequency response scatters by about 5e-7: the norm routine's own level falls below values of the response,
    the bound with the accuracy slack does not."""
    P, nmeas, ncon = _random_singular_plant(507)
    state, diag, _ = general_gamma_step(P, nmeas, ncon)
    assert state.upper_controller is not None and state.gamma_opt < diag["gamma_certified"]
    peak = _grid_peak(P, state.upper_controller, nmeas, ncon)
    assert hinf_lmi.hinf_norm(hinf_lmi.closed_loop(P, state.upper_controller, nmeas, ncon))[0] < peak
    assert peak <= state.gamma_opt


@pytest.mark.slow
def test_a_norm_that_fails_gives_no_bound(monkeypatch):
    """Where the norm routine raises on a candidate's loop, that loop bounds nothing and the design goes on with
    the method's γ_opt (TF2 in the γ step, AC12 in the pipeline)."""
    import hinf_lmi.methods.lmi.general as general
    import hinf_lmi.pipeline as pipeline
    from hinf_lmi.errors import SolverError

    def failing(closed_loop):
        raise SolverError("hinf_norm: Bruinsma-Steinbuch iteration did not converge (stand-in)")

    monkeypatch.setattr(general, "norm_upper_bound", failing)
    monkeypatch.setattr(pipeline, "norm_upper_bound", failing)
    P, nmeas, ncon = _plant("TF2")
    state, diag, _ = general_gamma_step(P, nmeas, ncon)
    assert state.gamma_opt == diag["gamma_certified"] and state.upper_controller is None
    P, nmeas, ncon = _plant("AC12")
    d = hinfsyn(P, nmeas, ncon, method="lmi")
    assert "gamma_opt_method" not in d.diagnostics
    assert d.gamma_opt == d.diagnostics["gamma_certified"] and d.gamma < d.gamma_opt



@pytest.mark.slow
def test_unpolished_solves_do_not_change_gamma_opt(monkeypatch):
    """NN7's LQR-basis solves lie more than 1 % above the verified 33.119: they are not polished (3 s instead of
    17 s).  Polishing them (the rule switched off) gives the same γ_opt."""
    import hinf_lmi.methods.lmi.general as general

    P, nmeas, ncon = _plant("NN7")
    state, diag, _ = general_gamma_step(P, nmeas, ncon)
    assert diag["gamma_unpolished"]
    monkeypatch.setattr(general, "POLISH_SKIP_RTOL", np.inf)
    full, full_diag, _ = general_gamma_step(P, nmeas, ncon)
    assert "gamma_unpolished" not in full_diag
    assert full.gamma_opt == state.gamma_opt


@pytest.mark.slow
def test_thresholds_below_the_candidates_bound_the_optimum():
    """CSE1 (n = 20, D21 = 0): P_ε's Riccati threshold still falls fast at the Riccati stage's smallest ε (0.0220834
    at 1e-6); bisected at the smaller ε of ``UPPER_EPSILONS`` it settles at 0.0198813, and a central controller there
    bounds the optimum within 1e-4 of the independent lower bound, where the candidates' thresholds alone leave a gap
    above 1e-4 (6e-2, as the projected LMIs do).  The bound's controller is checked outside the route."""
    import dataclasses

    import hinf_lmi.methods.lmi.general as general
    from hinf_lmi.lower_bound import gamma_lower_bound

    P, nmeas, ncon = _plant("CSE1")
    A, B1, B2, C1, C2, D11, D12, D21, D22 = general._check(P, nmeas, ncon, 1.01, 1e-9)
    N = general._scale(A, B1, B2, C1, C2, D11, D12, D21)
    _best, st = general._riccati_stage(N, False)
    eps_candidates = {c.epsilon for c in st["candidates"]}
    extra = [(e, g) for e, g in st["thresholds"] if e not in eps_candidates]
    assert [e for e, _ in extra] == list(general.UPPER_EPSILONS[:len(extra)]) and extra
    assert all(g < min(c.gamma_riccati for c in st["candidates"]) for _, g in extra)
    assert len(extra) >= 2 and abs(extra[-1][1] - extra[-2][1]) <= general.THRESHOLD_SETTLED_RTOL * extra[-2][1]
    assert st["pencil_thresholds"] is None    # formed only where the Schur forms' thresholds do not settle
    state = general.GeneralState(gamma_opt=np.inf, attained=False, best={}, bases=[("scaled", N)], D22=D22,
                                 nmeas=nmeas, ncon=ncon, P=P, regularised=st)
    upper = general._controller_upper_bound(state)
    assert upper["epsilon"] in {e for e, _ in extra}
    lower = gamma_lower_bound(P, nmeas, ncon, upper["gamma_upper"]).gamma_lower
    assert upper["gamma_upper"] * (1 - GAMMA_GAP_MAX) <= lower <= upper["gamma_upper"]
    assert _independent_norm(P, upper["K"], nmeas, ncon) <= upper["gamma_upper"] * (1 + NORM_RTOL)
    only_candidates = dict(st, thresholds=tuple(t for t in st["thresholds"] if t[0] in eps_candidates))
    before = general._controller_upper_bound(dataclasses.replace(state, regularised=only_candidates))
    assert before["gamma_upper"] * (1 - GAMMA_GAP_MAX) > lower


#: AC12's lowest P_ε threshold from the extended pencils lies below the Schur forms' lowest by at least this factor
#: (measured 0.0047 against 0.23–0.25 with the Haswell, Sandybridge and default OpenBLAS kernels).
PENCIL_FACTOR_AC12 = 0.1


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ROC9", "AC12"])
def test_pencil_thresholds_add_verified_controllers_to_the_bound(name):
    """ROC9, AC12 (singular, thresholds that do not settle): at small ε the Schur forms of P_ε's Hamiltonians lose
    the stable subspace (AC12: none from ε = 1e-6 or 1e-7 on some BLAS kernels); the Riccati equations' extended
    pencils give thresholds there, far below the Schur forms' on AC12.  The upper bound over both sets is at most
    the Schur forms' alone (on this machine it is lower: ROC9 2.4537 → 2.2646, AC12 0.316 → 0.0949; with other
    BLAS kernels SB10FD's controllers at the pencils' thresholds need not verify), its controller is checked
    outside the route (certified stability and the frequency response's sampled peak), and it stays above the
    independent lower bound."""
    import dataclasses

    import hinf_lmi.methods.lmi.general as general
    from hinf_lmi.lower_bound import gamma_lower_bound

    P, nmeas, ncon = _plant(name)
    A, B1, B2, C1, C2, D11, D12, D21, D22 = general._check(P, nmeas, ncon, 1.01, 1e-9)
    N = general._scale(A, B1, B2, C1, C2, D11, D12, D21)
    _best, st = general._riccati_stage(N, False)
    pencil = st["pencil_thresholds"]
    assert pencil and all(e in (*general.EPSILONS, *general.UPPER_EPSILONS) for e, _ in pencil)
    if name == "AC12":
        assert min(g for _, g in pencil) < PENCIL_FACTOR_AC12 * min(g for _, g in st["thresholds"])
    state = general.GeneralState(gamma_opt=np.inf, attained=False, best={}, bases=[("scaled", N)], D22=D22,
                                 nmeas=nmeas, ncon=ncon, P=P, regularised=st)
    upper = general._controller_upper_bound(state)
    schur_only = general._controller_upper_bound(dataclasses.replace(
        state, regularised=dict(st, pencil_thresholds=None)))
    assert upper["gamma_upper"] <= schur_only["gamma_upper"]
    _outside_check(P, upper["K"], nmeas, ncon, upper["gamma_upper"])
    assert gamma_lower_bound(P, nmeas, ncon, upper["gamma_upper"]).gamma_lower <= upper["gamma_upper"]


@pytest.mark.slow
def test_pencil_central_controllers_bound_the_optimum_where_sb10fd_fails(monkeypatch):
    """TF3 (n = 7, D21 of rank 1 for 3 measurements): SB10FD's central controllers of P_ε fail or destabilise P from
    ε = 1e-5, so they bound the optimum only 2e-4 above the independent lower bound; the central controllers formed
    from the extended pencils' Riccati solutions at the pencils' thresholds bound it within GAMMA_GAP_MAX of it
    (measured 2.4e-6), the bound's controller is checked outside the route (certified stability and the frequency
    response's sampled peak), and the design is "ok"."""
    import hinf_lmi.methods.lmi.general as general
    from hinf_lmi.lower_bound import gamma_lower_bound

    P, nmeas, ncon = _plant("TF3")
    A, B1, B2, C1, C2, D11, D12, D21, D22 = general._check(P, nmeas, ncon, 1.01, 1e-9)
    N = general._scale(A, B1, B2, C1, C2, D11, D12, D21)
    _best, st = general._riccati_stage(N, False)
    assert st["pencil_thresholds"] is not None
    state = general.GeneralState(gamma_opt=np.inf, attained=False, best={}, bases=[("scaled", N)], D22=D22,
                                 nmeas=nmeas, ncon=ncon, P=P, regularised=st)
    upper = general._controller_upper_bound(state)
    assert upper["form"] == "extended pencils"
    lower = gamma_lower_bound(P, nmeas, ncon, upper["gamma_upper"]).gamma_lower
    assert upper["gamma_upper"] * (1 - GAMMA_GAP_MAX) <= lower <= upper["gamma_upper"]
    _outside_check(P, upper["K"], nmeas, ncon, upper["gamma_upper"])
    with monkeypatch.context() as m:
        m.setattr(general, "_pencil_gain", lambda st, eps, g: None)      # SB10FD's controllers only
        sb10fd = general._controller_upper_bound(state)
    assert sb10fd is None or sb10fd["gamma_upper"] * (1 - GAMMA_GAP_MAX) > lower
    d = hinfsyn(P, nmeas, ncon, method="lmi")
    assert d.status == "ok" and d.gamma_gap <= GAMMA_GAP_MAX, (d.status, d.gamma_gap)


def test_pencil_thresholds_equal_to_the_schur_ones_are_dropped(monkeypatch):
    """A pencils' threshold equal to the Schur forms' at its ε (within PENCIL_SAME_RTOL) is dropped, the others are
    kept (and where the pencils find none, nothing is added)."""
    from types import SimpleNamespace

    import hinf_lmi.methods.lmi.general as general

    blocks = SimpleNamespace(**dict.fromkeys(("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")))
    epsilons = (*general.EPSILONS, *general.UPPER_EPSILONS)
    values = dict(zip(epsilons, (5.0, 4.0, 3.0 * (1 + 1e-7), 2.5, None, 2.2, None)))
    monkeypatch.setattr(general, "regularised_threshold", lambda *a, **kw: values[a[8]])
    known = [(1e-2, 5.0), (1e-4, 3.0), (1e-5, 2.9)]
    assert general._pencil_thresholds(blocks, known) == [(1e-3, 4.0), (1e-5, 2.5), (1e-7, 2.2)]


def test_thresholds_that_keep_falling_are_not_used(monkeypatch):
    """Thresholds below the Riccati stage's that keep falling (COMPleib UWV: 9.1e-3 at ε = 1e-6, 4.8e-3 at 1e-7, then
    none) are not used, nor are ones that rise; ones that settle are."""
    from types import SimpleNamespace

    import hinf_lmi.methods.lmi.general as general

    def thresholds(values):
        it = iter(values)
        monkeypatch.setattr(general, "regularised_threshold", lambda *args, **kwargs: next(it))
        blocks = SimpleNamespace(**dict.fromkeys(("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")))
        return general._settled_thresholds(blocks, 1.0)

    assert thresholds([0.5, None]) == []
    assert thresholds([0.5, 0.25]) == []
    assert thresholds([1.1]) == []
    assert thresholds([0.5, 0.5 * (1 - 1e-5)]) == [(1e-7, 0.5), (1e-8, 0.5 * (1 - 1e-5))]
    assert thresholds([1.0 - 1e-5]) == [(1e-7, 1.0 - 1e-5)]


@pytest.mark.slow
def test_pencil_thresholds_reach_small_epsilon():
    """NN3 (D12 = 0, D21 = 0): P_ε's R has eigenvalues ε², beyond scipy's conditioning limit for R (1/u) at
    ε = 1e-8.  With the controls and measurements scaled to unit columns of D12, D21 the extended pencils give a
    threshold at every ε of the Riccati stage from 1e-6 and of UPPER_EPSILONS, falling with ε (towards the
    infimum) and staying above the independent lower bound of the design."""
    import hinf_lmi.methods.lmi.general as general

    P, nmeas, ncon = _plant("NN3")
    A, B1, B2, C1, C2, D11, D12, D21, _D22 = general._check(P, nmeas, ncon, 1.01, 1e-9)
    N = general._scale(A, B1, B2, C1, C2, D11, D12, D21)
    _best, st = general._riccati_stage(N, False)
    pencil = dict(st["pencil_thresholds"])
    eps = (1e-6, *general.UPPER_EPSILONS)
    assert all(e in pencil for e in eps)
    values = [pencil[e] for e in eps]
    assert all(b < a for a, b in zip(values, values[1:]))
    d = hinfsyn(P, nmeas, ncon, method="lmi")
    assert d.gamma_lower <= values[-1] and d.gamma_lower <= d.gamma_opt <= d.gamma


@pytest.mark.slow
def test_every_basis_tried_at_the_largest_raises(monkeypatch):
    """AC12 (infimum near 0: γ_opt 4.6e-6, thresholds falling tenfold a decade): no controller passes the fast-pole
    rule below about 1e4·γ_b.  There every basis of the bounded-size controller LMI is tried, not only the first
    one whose controller is verified but too fast, and the delivered controller (verified here) achieves less than
    with the first basis alone."""
    import hinf_lmi.methods.lmi.general as general

    P, nmeas, ncon = _plant("AC12")
    d = hinfsyn(P, nmeas, ncon, method="lmi")
    assert d.diagnostics["gamma_b_raised"] and d.gamma_b >= general.ALL_BASES_FACTOR * d.gamma_opt
    achieved = _independent_norm(P, d.K, nmeas, ncon)
    assert achieved <= d.gamma_b * (1 + NORM_RTOL)
    assert d.max_controller_pole <= FAST_POLE_FACTOR * d.omega_max
    monkeypatch.setattr(general, "ALL_BASES_FACTOR", np.inf)
    first_basis = hinfsyn(P, nmeas, ncon, method="lmi")
    assert achieved < first_basis.gamma
