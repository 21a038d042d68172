"""The lower bound from certified Lagrange multipliers of the projected LMIs (:mod:`hinf_lmi.dual_bound`).

Checked against numbers it does not produce: the norm of a plant the controller cannot act on (exact γ_opt), the
norms that independently computed controllers achieve (SLICOT SB10AD on the regularised plant, applied to the plant
itself), and the design's own verified γ.  Plants: singular COMPleib plants of ``tests/data/compleib_singular.json``,
one regular plant of ``tests/data/compleib_regular.json`` and a badly scaled mixed-sensitivity problem of
``tests/data/random_extreme_problems.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

import control as ct
import numpy as np
import pytest

import hinf_lmi
from hinf_lmi.certificate import certify_hurwitz
from hinf_lmi.dual_bound import dual_lower_bound
from hinf_lmi.methods.lmi.riccati_start import regularised_blocks

DATA = Path(__file__).resolve().parents[1] / "data"
SINGULAR = json.loads((DATA / "compleib_singular.json").read_text())
REGULAR = json.loads((DATA / "compleib_regular.json").read_text())
EXTREME = {p["name"]: p for p in json.loads((DATA / "random_extreme_problems.json").read_text())}
#: Singular plants whose gap the dual bound closes.
NAMES = ("NN2", "DIS2", "ROC6", "ROC7")
#: The acceptance limit of an "ok" design's gap (hinf_lmi.pipeline.GAMMA_GAP_MAX).
GAP_MAX = 1e-4
#: Rounding allowed when a lower bound is compared with a norm computed by another routine (the norm routine's
#: relative accuracy is ~1e-10).
SOUND_RTOL = 1e-9
#: Regularisation levels of the plant handed to SB10AD (larger ones are better conditioned).
EPSILONS = (1e-2, 1e-3, 1e-4)
#: The best independent upper bound is within this of the dual bound on the plants where SB10AD's controllers are
#: good (DIS2, ROC6, ROC7: measured 7.9e-5, 6.1e-6, 3.3e-5, at ε = 1e-4).
INDEPENDENT_GAP = 2e-4
#: An SB10AD closed loop counts as stable when its spectral abscissa is below −STABLE_MARGIN·‖A_cl‖ (far above
#: the u·‖A_cl‖ rounding of the eigenvalues; its controllers have poles up to ~1e9 rad/s, beyond what the
#: certificate of hinf_lmi.certificate takes, and the norms only serve as upper bounds here).
STABLE_MARGIN = 1e-12
#: The plant without actuator: measured gaps 2.3e-4 at worst on these seeds (the multipliers blended toward the
#: largest-margin ones lose that much).
NO_ACTUATOR_GAP = 1e-3


def _blocks(d: dict) -> tuple:
    A, B, C, D = (np.array(d[k], dtype=float) for k in "ABCD")
    ny, nu = d["nmeas"], d["ncon"]
    nw, nz = B.shape[1] - nu, C.shape[0] - ny
    return A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw]


def _ss(b: tuple) -> ct.StateSpace:
    A, B1, B2, C1, C2, D11, D12, D21 = b
    D22 = np.zeros((C2.shape[0], B2.shape[1]))
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, D22]]))


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_dual_bound_makes_singular_designs_ok(name):
    """Before the dual bound these designs were "gamma_gap": the Riccati and frequency-wise bounds left a gap of
    4.5e-3 to 0.87.  The dual bound stays below the norm the delivered controller achieves (recomputed here)."""
    d_ = SINGULAR[name]
    P = ct.ss(*(np.array(d_[k], dtype=float) for k in "ABCD"))
    d = hinf_lmi.hinfsyn(P, d_["nmeas"], d_["ncon"], method="lmi")
    assert d.diagnostics["attained"] is False
    assert d.diagnostics["gamma_lower_method"] == "lmi-dual"
    assert d.gamma_gap <= GAP_MAX
    assert d.status == "ok"
    cl = hinf_lmi.closed_loop(P, d.K, d_["nmeas"], d_["ncon"])
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert d.gamma_lower <= hinf_lmi.hinf_norm(cl)[0] * (1 + SOUND_RTOL)


@pytest.mark.parametrize("name", NAMES)
def test_dual_bound_below_independent_controllers(name):
    """Every stabilising controller's norm on P bounds γ_opt from above.  SB10AD's central controllers of the
    regularised plant P_ε, applied to P, give such norms (SB10AD's own γ is not used: on NN2 it claims 1.09 where its
    controller achieves 13.6)."""
    b = _blocks(SINGULAR[name])
    ny, nu = b[4].shape[0], b[2].shape[1]
    lower = dual_lower_bound(*b).gamma_lower
    assert np.isfinite(lower)
    P = _ss(b)
    achieved = []
    for eps in EPSILONS:
        K = ct.hinfsyn(_ss(regularised_blocks(*b, eps, eps, eps)), ny, nu)[0]
        cl = hinf_lmi.closed_loop(P, K, ny, nu)
        ev = np.linalg.eigvals(np.asarray(cl.A))
        if ev.real.max() < -STABLE_MARGIN * np.linalg.norm(np.asarray(cl.A)):
            achieved.append(hinf_lmi.hinf_norm(cl)[0])
    assert achieved
    assert lower <= min(achieved) * (1 + SOUND_RTOL)
    if name != "NN2":
        assert (min(achieved) - lower) / min(achieved) <= INDEPENDENT_GAP


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_plant_without_actuator_gives_its_own_norm(seed):
    """B2 = 0, D12 = 0: nothing a controller does reaches z, so γ_opt = ‖P11‖∞ exactly; D21 = 0 as well.  A singular
    plant whose optimum is known."""
    rng = np.random.default_rng(seed)
    n = 4
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() + 1.0) * np.eye(n)
    B1, C1, C2 = rng.standard_normal((n, 2)), rng.standard_normal((2, n)), rng.standard_normal((1, n))
    D11 = 0.1 * rng.standard_normal((2, 2))
    b = dual_lower_bound(A, B1, np.zeros((n, 1)), C1, C2, D11, np.zeros((2, 1)), np.zeros((1, 2)))
    exact = hinf_lmi.hinf_norm(ct.ss(A, B1, C1, D11))[0]
    assert b.gamma_lower <= exact * (1 + SOUND_RTOL)
    assert b.gamma_lower >= exact * (1 - NO_ACTUATOR_GAP)


def test_no_certified_multiplier_gives_minus_infinity():
    """AC8 (regular): the multipliers are forced onto faces that neither the structural reduction nor the exposing
    vectors find with a positive margin.  Then no number is returned, and the reason is given."""
    b = dual_lower_bound(*_blocks(REGULAR["AC8"]))
    assert b.gamma_lower == -np.inf
    assert "minimal" in b.details["reason"]
    assert b.details["exposed"]


@pytest.mark.slow
def test_exposed_face_gives_a_bound_where_all_others_are_zero():
    """NN3 (D12 = 0, D21 = 0): the structural face has no margin; the face exposed by the solver's multipliers does,
    and gives a positive bound where the Riccati and frequency-wise bounds give 0.  The design's bound is at least
    that (in the LQR basis it is 7.897 where the plant's basis gives 2.098), and both stay below the norm of the
    delivered controller (recomputed here)."""
    d_ = SINGULAR["NN3"]
    b = dual_lower_bound(*_blocks(d_))
    assert b.details["exposed"] and b.gamma_lower > 0
    P = ct.ss(*(np.array(d_[k], dtype=float) for k in "ABCD"))
    d = hinf_lmi.hinfsyn(P, d_["nmeas"], d_["ncon"], method="lmi")
    assert d.gamma_lower >= b.gamma_lower
    cl = hinf_lmi.closed_loop(P, d.K, d_["nmeas"], d_["ncon"])
    assert d.gamma_lower <= hinf_lmi.hinf_norm(cl)[0] * (1 + SOUND_RTOL)


def _random_plant(seed: int) -> tuple:
    """A random plant of 2–6 states whose D12 and D21 have random rank (often zero): mostly singular."""
    rng = np.random.default_rng(100 + seed)
    n, nw, nz = int(rng.integers(2, 7)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
    nu, ny = int(rng.integers(1, 3)), int(rng.integers(1, 3))
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() - rng.uniform(-1, 1)) * np.eye(n)
    B1, B2 = rng.standard_normal((n, nw)), rng.standard_normal((n, nu))
    C1, C2 = rng.standard_normal((nz, n)), rng.standard_normal((ny, n))
    D11 = 0.3 * rng.standard_normal((nz, nw)) * (rng.random() < 0.5)
    r12, r21 = int(rng.integers(0, min(nz, nu) + 1)), int(rng.integers(0, min(ny, nw) + 1))
    D12 = rng.standard_normal((nz, r12)) @ rng.standard_normal((r12, nu)) if r12 else np.zeros((nz, nu))
    D21 = rng.standard_normal((ny, r21)) @ rng.standard_normal((r21, nw)) if r21 else np.zeros((ny, nw))
    return A, B1, B2, C1, C2, D11, D12, D21


@pytest.mark.slow
def test_dual_bound_below_independent_controllers_on_random_plants():
    """Twelve random plants (ten of them singular): the dual bound never exceeds the norm an SB10AD controller of the
    regularised plant achieves on the plant, and it is informative (finite and positive) on most of them."""
    informative = 0
    for seed in range(12):
        b = _random_plant(seed)
        ny, nu = b[4].shape[0], b[2].shape[1]
        lower = dual_lower_bound(*b).gamma_lower
        P = _ss(b)
        for eps in EPSILONS[:2]:
            K = ct.hinfsyn(_ss(regularised_blocks(*b, eps, eps, eps)), ny, nu)[0]
            cl = hinf_lmi.closed_loop(P, K, ny, nu)
            ev = np.linalg.eigvals(np.asarray(cl.A))
            if ev.real.max() < -STABLE_MARGIN * np.linalg.norm(np.asarray(cl.A)):
                assert lower <= hinf_lmi.hinf_norm(cl)[0] * (1 + SOUND_RTOL), (seed, eps)
        informative += bool(np.isfinite(lower) and lower > 0)
    assert informative >= 8


@pytest.mark.slow
@pytest.mark.parametrize("name", ["AC11", "DIS3"])
def test_dual_bound_in_the_lqr_basis_closes_the_gap(name):
    """AC11 and DIS3 (D21 = 0): Clarabel's dual solutions are inaccurate in the plant's basis and the certified
    multipliers leave a gap above the acceptance limit there; in the regularised LQR basis they prove the design's
    γ_opt within it.  The bound stays below the norm the delivered controller achieves."""
    d = SINGULAR[name]
    P = ct.ss(*(np.array(d[k], dtype=float) for k in "ABCD"))
    design = hinf_lmi.hinfsyn(P, d["nmeas"], d["ncon"], method="lmi")
    assert design.status == "ok" and design.gamma_gap <= GAP_MAX
    assert design.diagnostics["gamma_lower_method"] == "lmi-dual"
    plant = dual_lower_bound(*_blocks(d)).gamma_lower
    assert plant < design.gamma_opt * (1 - GAP_MAX)
    assert design.gamma_lower <= design.gamma * (1 + SOUND_RTOL)


def _tf(d: dict | None):
    return None if d is None else ct.tf(d["num"], d["den"])


def test_frequency_scaled_dual_bound_proves_a_badly_scaled_optimum(monkeypatch):
    """Random extreme problem 157 (seed 20240611 of ``bench_random_problems.py --kind extreme``; poles from 7e-6 to
    7e3 rad/s): the Riccati conditions stay undecided (sep/‖H‖ ≈ 2e-16) and the interpolation bound and the dual
    bound in the plant's, LQR and filter coordinates leave a gap above 1e-4.  With the plant frequency-scaled the
    dual bound proves the LMI design's γ_opt within 1e-4, so the design is "ok"; the bound stays below SLICOT
    SB10AD's γ (the Riccati route's, computed independently) and the norm the delivered controller achieves
    (recomputed here)."""
    import hinf_lmi.lower_bound as lower_bound
    from hinf_lmi.plant import generalized_plant

    p = EXTREME["extreme157"]
    G, W1, W2, W3 = (_tf(p[k]) for k in ("G", "W1", "W2", "W3"))
    d = hinf_lmi.mixsyn(G, W1, W2, W3, method="lmi")
    assert d.diagnostics["gamma_lower_method"] == "lmi-dual"
    assert d.gamma_gap <= GAP_MAX and d.status == "ok"
    riccati = hinf_lmi.mixsyn(G, W1, W2, W3, method="riccati")
    assert d.gamma_lower <= riccati.gamma_opt * (1 + SOUND_RTOL)
    gp = generalized_plant(G, W1, W2, W3)
    cl = hinf_lmi.closed_loop(gp.P, d.K, gp.nmeas, gp.ncon)
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert d.gamma_lower <= hinf_lmi.hinf_norm(cl)[0] * (1 + SOUND_RTOL)

    monkeypatch.setattr(lower_bound, "DUAL_FREQUENCY_MIN_DECADES", np.inf)
    unscaled = hinf_lmi.mixsyn(G, W1, W2, W3, method="lmi")
    assert unscaled.gamma_gap > GAP_MAX and unscaled.status == "gamma_gap"
