"""``hinfsyn(method="lmi")`` on singular COMPleib plants (rank-deficient D12 and D21, infimum not attained;
tests/data/compleib_singular.json): the general route delivers a controller that is verified independently here
(certified closed-loop stability, achieved norm within the promised γ_b), at ``backoff·γ_opt`` or, when it says so
in its diagnostics, at a larger γ_b."""

from __future__ import annotations

import json
from pathlib import Path

import control as ct
import numpy as np
import pytest

import hinf_lmi
from hinf_lmi import hinfsyn
from hinf_lmi.certificate import certify_hurwitz
from hinf_lmi.tolerances import FAST_POLE_FACTOR

DATA = json.loads((Path(__file__).resolve().parents[1] / "data" / "compleib_singular.json").read_text())
#: Slack allowed between the achieved norm and γ_b (the norm routine's accuracy plus rounding, as in
#: hinf_lmi's verification).
GAMMA_VERIFY_RTOL = 1e-6
#: The design's default backoff (γ_b = BACKOFF·γ_opt unless raised).
BACKOFF = 1.01
#: Relative rounding allowed when comparing γ_b with BACKOFF·γ_opt.
GAMMA_B_RTOL = 1e-12


def _plant(d):
    return ct.ss(*(np.array(d[k], dtype=float) for k in "ABCD"))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["AC12", "NN3"])
def test_singular_plant_gives_verified_controller(name):
    d_ = DATA[name]
    P = _plant(d_)
    D = np.asarray(P.D)
    nz, nw = P.noutputs - d_["nmeas"], P.ninputs - d_["ncon"]
    assert np.linalg.matrix_rank(D[:nz, nw:]) < d_["ncon"] and np.linalg.matrix_rank(D[nz:, :nw]) < d_["nmeas"]
    d = hinfsyn(P, d_["nmeas"], d_["ncon"], method="lmi")
    assert d.status in ("ok", "gamma_gap")
    assert d.diagnostics["attained"] is False
    # γ_b is backoff·γ_opt of the method, or larger and then flagged; a delivered controller certified stable whose
    # norm is below that γ_opt lowers the design's γ_opt to its norm
    g_method = d.diagnostics.get("gamma_opt_method", d.gamma_opt)
    assert d.gamma_opt <= g_method
    if d.gamma_opt < g_method:
        assert d.gamma_opt == pytest.approx(d.gamma, rel=GAMMA_VERIFY_RTOL)
    assert d.gamma_b >= BACKOFF * g_method * (1 - GAMMA_B_RTOL)
    assert d.diagnostics["gamma_b_raised"] == (d.gamma_b > BACKOFF * g_method * (1 + GAMMA_B_RTOL))
    assert d.diagnostics["gamma_b_requested"] == pytest.approx(BACKOFF * g_method, rel=GAMMA_B_RTOL)
    # independent check of the delivered controller
    cl = hinf_lmi.closed_loop(P, d.K, d_["nmeas"], d_["ncon"])
    assert certify_hurwitz(np.asarray(cl.A)).certified
    achieved = hinf_lmi.hinf_norm(cl)[0]
    assert achieved <= d.gamma_b * (1 + GAMMA_VERIFY_RTOL)
    assert d.gamma == pytest.approx(achieved, rel=GAMMA_VERIFY_RTOL)
    assert d.gamma_lower <= d.gamma_opt


@pytest.mark.slow
def test_singular_plant_at_backoff_gamma(monkeypatch):
    """AC12's controller is delivered at backoff·γ_opt itself (its fast, near-cancelled modes residualised) where
    γ_opt comes from the projected LMIs and SB10FD's central controllers (0.2308); the extended pencils' central
    controllers bound its optimum far lower (6.9e-5 on this machine), where no controller passes the fast-pole rule
    at backoff·γ_opt, so they are switched off here."""
    import hinf_lmi.methods.lmi.general as general

    monkeypatch.setattr(general, "_pencil_thresholds", lambda N, known: [])
    monkeypatch.setattr(general, "_pencil_gain", lambda st, eps, g: None)
    d_ = DATA["AC12"]
    d = hinfsyn(_plant(d_), d_["nmeas"], d_["ncon"], method="lmi")
    assert not d.diagnostics["gamma_b_raised"]
    assert d.gamma_b == pytest.approx(BACKOFF * d.diagnostics.get("gamma_opt_method", d.gamma_opt), rel=GAMMA_B_RTOL)
    assert d.max_controller_pole <= FAST_POLE_FACTOR * d.omega_max
    assert d.controller_order == len(d_["A"]) - d.diagnostics["controller_reduction"]["removed_fast_modes"]


@pytest.mark.slow
def test_raised_gamma_b_is_never_ok(monkeypatch):
    """NN3's controller verifies only at a raised γ_b.  Even with a lower bound that proves γ_opt optimal (here a
    stand-in equal to γ_opt), the design is not "ok": the requested backoff·γ_opt was not met."""
    import hinf_lmi.pipeline as pipeline
    from hinf_lmi.lower_bound import LowerBound

    monkeypatch.setattr(pipeline, "gamma_lower_bound",
                        lambda P, nmeas, ncon, g, **kw: LowerBound(gamma_lower=float(g), method="stand-in"))
    d_ = DATA["NN3"]
    d = hinfsyn(_plant(d_), d_["nmeas"], d_["ncon"], method="lmi")
    assert d.diagnostics["gamma_b_raised"] and d.gamma_gap == 0.0
    assert d.status == "gamma_b_raised" and "requested" in d.diagnostics["verification"]


@pytest.mark.slow
def test_raised_gamma_b_is_refined_below_the_raise_factors(monkeypatch):
    """NN3's controller passes only at a raised γ_b.  Between the factors of ``GAMMA_RAISE`` the raise also tries
    the central controllers at each P_ε threshold's backoff and bisects down to the passing one: it delivers a
    smaller γ_b than the factors alone, at the smallest γ of its attempts that passed, and a controller verified
    here."""
    import hinf_lmi.methods.lmi.general as general

    d_ = DATA["NN3"]
    P = _plant(d_)
    d = hinfsyn(P, d_["nmeas"], d_["ncon"], method="lmi")
    passed = [e["gamma"] for e in d.diagnostics["controller_search"]
              if e.get("verification", {}).get("status") == "ok"]
    assert d.diagnostics["gamma_b_raised"]
    assert d.gamma_b == min(passed)
    cl = hinf_lmi.closed_loop(P, d.K, d_["nmeas"], d_["ncon"])
    assert certify_hurwitz(np.asarray(cl.A)).certified
    assert hinf_lmi.hinf_norm(cl)[0] <= d.gamma_b * (1 + GAMMA_VERIFY_RTOL)
    assert d.max_controller_pole <= FAST_POLE_FACTOR * d.omega_max

    monkeypatch.setattr(general, "_threshold_raises", lambda state, gb, lo, hi: [])
    monkeypatch.setattr(general, "RAISE_BISECTIONS", 0)
    factors_only = hinfsyn(P, d_["nmeas"], d_["ncon"], method="lmi")
    assert factors_only.diagnostics["gamma_b_raised"]
    assert d.gamma_b < factors_only.gamma_b
