"""Discrete synthesis on a badly scaled plant: the physical EHSS design sampled at 1931 Hz.

``tests/data/physical_1931hz.json`` is the discrete generalized plant of the sampling study's ``physical`` design
(the Alleyne–Hedrick EHSS linearization with the tuned weights; W2 = 6.5e-7, states in m, m/s, Pa, m) at the
study's grid rate 1930.70 Hz (``tests/data/README.md``).  SB10DD fails or returns indefinite solutions everywhere
within 1e-4 of γ_opt on it, and an unguarded bisection stopped at γ = 161840 (the LMI route: 0.58882).
"""

from __future__ import annotations

import json
from pathlib import Path

import control as ct
import numpy as np
import pytest

from hinf_lmi.discrete import hinfsyn_discrete

DATA = Path(__file__).resolve().parents[1] / "data" / "physical_1931hz.json"

#: The brief's agreement between the routes' γ_opt on this plant (measured 1.8e-8).
ROUTES_RTOL = 1e-4
#: γ_opt of the LMI route, 5 digits (measured 0.5888208).
GAMMA_OPT_5 = 0.58882
#: A design is only "ok" when its lower bound leaves at most this relative gap (hinf_lmi.tolerances.GAMMA_GAP_MAX).
GAP_MAX = 1e-4
#: Grid points on [0, π] for the independent norm check; a grid maximum is below the true norm, so it must not
#: exceed γ_b (the hinf_lmi acceptance slack 1e-6 on top).
GRID_POINTS = 4000
VERIFY_RTOL = 1e-6


def load_plant() -> tuple[ct.StateSpace, int, int]:
    d = json.loads(DATA.read_text())
    return ct.ss(np.array(d["A"]), np.array(d["B"]), np.array(d["C"]), np.array(d["D"]), d["dt"]), \
        d["nmeas"], d["ncon"]


def grid_gamma(cl: ct.StateSpace) -> float:
    A, B, C, D = (np.asarray(M, dtype=float) for M in (cl.A, cl.B, cl.C, cl.D))
    n = A.shape[0]
    best = 0.0
    for z in np.exp(1j * np.linspace(0.0, np.pi, GRID_POINTS)):
        best = max(best, float(np.linalg.svd(C @ np.linalg.solve(z * np.eye(n) - A, B) + D, compute_uv=False)[0]))
    return best


@pytest.fixture(scope="module")
def designs():
    P, nmeas, ncon = load_plant()
    return {m: hinfsyn_discrete(P, nmeas, ncon, method=m) for m in ("riccati", "lmi")}


def test_routes_agree_on_the_badly_scaled_plant(designs):
    ric, lmi = designs["riccati"], designs["lmi"]
    print(f"physical at 1931 Hz: riccati {ric.gamma_opt:.8f} ({ric.diagnostics['gamma_opt_source']}, "
          f"{ric.diagnostics['sb10dd_calls']} SB10DD calls), lmi {lmi.gamma_opt:.8f}")
    assert round(lmi.gamma_opt, 5) == GAMMA_OPT_5
    assert ric.gamma_opt == pytest.approx(lmi.gamma_opt, rel=ROUTES_RTOL)
    assert "gamma_opt_warning" not in ric.diagnostics


@pytest.mark.parametrize("method", ["riccati", "lmi"])
def test_status_is_honest(designs, method):
    d = designs[method]
    other = designs["lmi" if method == "riccati" else "riccati"]
    # "ok" exactly when verified and the lower bound proves γ_opt within GAP_MAX (measured: both "ok", gap 1e-7)
    assert d.status == "ok"
    assert d.gamma_gap <= GAP_MAX
    # the lower bound is not contradicted by any controller we have: the other route's verified one included
    assert d.gamma_lower <= d.gamma_opt
    assert d.gamma_lower <= other.gamma * (1 + VERIFY_RTOL)
    assert np.max(np.abs(np.linalg.eigvals(np.asarray(d.closed_loop.A)))) < 1.0
    assert grid_gamma(d.closed_loop) <= d.gamma_b * (1 + VERIFY_RTOL)
    assert d.gamma <= d.gamma_b * (1 + VERIFY_RTOL)


#: Two norms a verified LMI controller achieved on this plant (the second from a controller whose central
#: gain's eigenvectors came from another LAPACK build: the same design to 2e-8), and two γ_opt hints.
ACHIEVED = (0.5946077442276472, 0.5946077557433334)
HINTS = (0.5888207988868283, 0.5888208108048154)


@pytest.mark.parametrize("achieved", ACHIEVED)
@pytest.mark.parametrize("hint", HINTS)
def test_lower_bound_does_not_depend_on_the_controllers_rounding(achieved, hint):
    """λ_min(X1ᵀX2) of the Tustin image's X side is rounding noise of ±3e-10 above the optimum (X∞ is nearly
    singular there), and decided "negative" at 1.000001 × the second achieved norm: that refuted the Riccati
    verdicts in every basis and left the interpolation bound, a gap of 1.2e-2.  With the noise floor those failures
    measure, the Riccati bound is the same for both controllers."""
    from hinf_lmi.discrete import tustin_to_continuous
    from hinf_lmi.lower_bound import gamma_lower_bound

    P, nmeas, ncon = load_plant()
    lb = gamma_lower_bound(tustin_to_continuous(P), nmeas, ncon, hint, achieved=achieved)
    assert lb.method == "riccati-conditions"
    assert (hint - lb.gamma_lower) / hint <= GAP_MAX
    assert lb.gamma_lower < min(ACHIEVED)
