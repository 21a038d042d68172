"""The 25 reference mixed-sensitivity problems sampled at 1 kHz, designed by both discrete routes.

Each problem of ``tests/data/reference_problems.json`` (continuous G, W1, W2, W3) is sampled at 1 kHz (ZOH
plant, Tustin weights) and designed by ``mixsyn_discrete`` with ``method="riccati"`` and ``"lmi"``.
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from hinf_lmi.discrete import mixsyn_discrete
from hinf_lmi.errors import HinfLmiError

from ..conftest import tf_or_none

TS = 1e-3
#: Unit-circle grid used to re-check every "ok" design's γ independently of the norm routine (a grid maximum
#: can only be below the true norm, so it must not exceed γ_b).
GRID_POINTS = 4000
#: Both routes "ok": their γ_opt agree to this on most problems (SB10DD bisection vs the certified LMI bound).
AGREE_RTOL = 1e-2
#: Measured at the time of writing: 21 of the 25 problems have both routes verified and agreeing to AGREE_RTOL;
#: the rest are an SB10DD failure (case04), SB10DD suboptimal results (case12: ×27, flagged in the diagnostics)
#: and LMI "unverified" designs (case00, case09).  A drop below this is a regression.
MIN_AGREEING = 21
#: Riccati designs with status "ok" (verified and γ_opt proved within 1e-4 by the lower bound): 15 of 25 when
#: measured.  The lower bound's Riccati conditions are checked against the delivered controller's norm (they must
#: not fail above it); on case00, case05, case08 and case12 they do, so those are "gamma_gap" (case12's γ_opt is
#: 27× the LMI route's, and was "ok" before that check).  A drop below this is a regression.
MIN_RICCATI_OK = 15


def sampled(p):
    G, W1, W2, W3 = (tf_or_none(p[k]) for k in ("G", "W1", "W2", "W3"))
    return (ct.c2d(G, TS, "zoh"),) + tuple(None if W is None else ct.c2d(W, TS, "tustin") for W in (W1, W2, W3))


def grid_gamma(cl) -> float:
    """Largest σ̄(C (zI − A)⁻¹ B + D) on the grid, each point by an LU solve of ``zI − A``: on case00's
    Riccati loop (poles within 1e-6 of z = 1) python-control's evaluation at z = 1 gives σ̄ = 8.07 where the
    exact rational evaluation of the same matrices gives 7.2217 (the LU solve: 7.2234)."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (cl.A, cl.B, cl.C, cl.D))
    n = A.shape[0]
    best = 0.0
    for z in np.exp(1j * np.linspace(0.0, np.pi, GRID_POINTS)):
        H = C @ np.linalg.solve(z * np.eye(n) - A, B) + D if n else D
        best = max(best, float(np.linalg.svd(H, compute_uv=False)[0]))
    return best


#: Verified designs: stable, achieved norm within the bound; "gamma_gap" adds that the lower bound on the
#: bilinear-mapped plant did not prove γ_opt within 1e-4 (the two routes' agreement is then the evidence).
VERIFIED = ("ok", "gamma_gap")


@pytest.mark.slow
def test_reference_problems_at_1khz(reference_problems):
    agreeing, riccati_ok, rows = 0, 0, []
    for p in reference_problems:
        res = {}
        for method in ("riccati", "lmi"):
            try:
                d = mixsyn_discrete(*sampled(p), method=method)
            except HinfLmiError as exc:  # a typed error naming the cause is an acceptable outcome
                res[method] = (None, type(exc).__name__)
                continue
            res[method] = (d, d.status)
            if d.status in VERIFIED:
                assert np.all(np.abs(np.linalg.eigvals(d.closed_loop.A)) < 1)
                assert grid_gamma(d.closed_loop) <= d.gamma_b * (1 + 1e-6)
            else:
                assert d.diagnostics.get("verification")
        (r, rs), (m, ms) = res["riccati"], res["lmi"]
        riccati_ok += rs == "ok"
        if rs in VERIFIED and ms in VERIFIED and abs(r.gamma_opt - m.gamma_opt) <= AGREE_RTOL * m.gamma_opt:
            agreeing += 1
        rows.append(f"{p['name']}: riccati {rs} {r.gamma_opt if r else float('nan'):.6g}, "
                    f"lmi {ms} {m.gamma_opt if m else float('nan'):.6g}")
    print("\n".join(rows))
    print(f"{agreeing} of {len(reference_problems)} agree; {riccati_ok} Riccati designs ok")
    assert agreeing >= MIN_AGREEING
    assert riccati_ok >= MIN_RICCATI_OK


@pytest.mark.parametrize("name", ["case00", "case12"])
def test_suboptimal_sb10dd_is_flagged(reference_problems, name):
    p = next(q for q in reference_problems if q["name"] == name)
    r = mixsyn_discrete(*sampled(p), method="riccati")
    m = mixsyn_discrete(*sampled(p), method="lmi")
    if r.gamma_opt > (1 + AGREE_RTOL) * m.gamma_opt:
        assert "gamma_opt_warning" in r.diagnostics
