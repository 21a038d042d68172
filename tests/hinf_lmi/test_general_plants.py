"""``hinfsyn(method="lmi")`` on published general plants: SLICOT's SB10FD example (D21 is 2 × 3) and Scherer,
Gahinet & Chilali's Example 7 (tests/data/general_plants.json), with the independent lower bound."""

from __future__ import annotations

import json
from pathlib import Path

import control as ct
import pytest

from hinf_lmi import hinfsyn
from hinf_lmi.methods.lmi.general import CTRL_BOUNDS, FAST_ACCEPT_RTOL

DATA = json.loads((Path(__file__).resolve().parents[1] / "data" / "general_plants.json").read_text())

#: The acceptance bound on γ_opt against SB10AD's printed value (7 digits).
GAMMA_RTOL = 1e-4
#: An "ok" design's γ_opt is proved within this of the optimum by the lower bound.
GAP_MAX = 1e-4


@pytest.mark.parametrize("name, key", [("sb10fd_example", "gamma_opt_sb10ad"), ("scherer_ex7", "gamma_opt")])
def test_published_plants_by_lmi(name, key):
    d_ = DATA[name]
    P = ct.ss(d_["A"], d_["B"], d_["C"], d_["D"])
    d = hinfsyn(P, d_["nmeas"], d_["ncon"], method="lmi")
    assert d.status == "ok"
    assert d.gamma_opt == pytest.approx(d_[key], rel=GAMMA_RTOL)
    assert d.gamma_lower <= d.gamma_opt and d.gamma_gap <= GAP_MAX
    assert d.gamma <= d.gamma_b * (1 + 1e-6)


def test_fast_path_on_sb10fd_example():
    """With the pipeline's lower bound, SB10FD's plant takes the fast path: one margin γ solve (the LQR basis' R, S
    reach the bound ρ, the scaled plant's do not), γ_opt proved within FAST_ACCEPT_RTOL, and the controller from
    the LMI with K̂ eliminated, whose variables lie within the first size bound."""
    d_ = DATA["sb10fd_example"]
    P = ct.ss(d_["A"], d_["B"], d_["C"], d_["D"])
    d = hinfsyn(P, d_["nmeas"], d_["ncon"], method="lmi")
    assert d.status == "ok"
    tried = d.diagnostics["gamma_fast_path"]
    assert [t["accepted"] for t in tried] == [False] * (len(tried) - 1) + [True]
    fast = tried[-1]
    assert d.gamma_opt == fast["gamma_certified"]
    assert fast["gamma_certified"] - fast["gamma_lower"] <= FAST_ACCEPT_RTOL * fast["gamma_certified"]
    assert d.gamma_opt == pytest.approx(d_["gamma_opt_sb10ad"], rel=GAMMA_RTOL)
    first = d.diagnostics["controller_tries"][0]
    assert first["form"] == "K̂ eliminated" and first["verification"]["status"] == "ok"
    assert first["bound"] is None and first["size"] <= CTRL_BOUNDS[0] and first["margin"] > 0
    assert len(d.diagnostics["controller_tries"]) == 1
    assert d.diagnostics["controller_form"].endswith("K̂ eliminated")
    assert d.diagnostics["attained"]
