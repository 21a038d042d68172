"""``hinf-lmi design --region``: the pole region on the command line (parsing, refusal for Riccati, records)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiments.cli import main
from hinf_lmi import PoleRegion
from tests.experiments.cli.test_design import KEYS, _paper

#: Keys every record has beyond the original contract (null without a region).
REGION_KEYS = {"region", "poles_in_region"}
#: The paper problem's γ_opt (seed paper §4.4, the LMI optimum also asserted in test_design.py) and its tolerance
#: (Clarabel's accuracy on the region LMIs, one common Lyapunov matrix, is 1e-4 relative on this problem).
PAPER_GAMMA_OPT = 4.9748
GAMMA_ATOL = 1e-3
#: A region for the paper problem: its weight poles −0.2 and −0.23 (closed-loop poles whatever the controller)
#: lie inside, and the plant's pole at −563 must be moved inside the disk.
REGION = "alpha=0.1,damping=0.7,radius=500"


def _poles(rec: dict) -> np.ndarray:
    """Closed-loop poles of the controller of a record on the paper problem (e = r − F, u = K e)."""
    import control as ct

    K = ct.ss(*(np.array(rec["controller"][k], dtype=float) for k in ("A", "B", "C", "D")))
    G = ct.tf([0.0119], [1, 563.33, 1.809])
    return ct.poles(ct.feedback(G * K, 1))


def test_region_json_record(tmp_path, capsys):
    rc = main(["design", "--problem", str(_paper(tmp_path)), "--region", REGION, "--json"])
    rec = json.loads(capsys.readouterr().out)
    assert rc == 0 and (KEYS | REGION_KEYS) <= set(rec)
    assert rec["status"] == "ok" and rec["poles_in_region"] is True
    assert rec["region"] == {"alpha": 0.1, "radius": 500.0, "center": 0.0, "damping": 0.7}
    # the membership test redone here on the feedback loop of the returned controller
    assert PoleRegion.parse(REGION).contains(_poles(rec))
    assert rec["gamma"] <= rec["gamma_opt"] * 1.01 * (1 + 1e-6)
    # a constrained optimum is never below the unconstrained one
    assert rec["gamma_opt"] >= PAPER_GAMMA_OPT - GAMMA_ATOL


def test_no_region_null_keys(tmp_path, capsys):
    """Without --region the two keys are present and null (one schema for every record)."""
    assert main(["design", "--problem", str(_paper(tmp_path)), "--method", "both", "--json"]) == 0
    for rec in map(json.loads, capsys.readouterr().out.splitlines()):
        assert rec["region"] is None and rec["poles_in_region"] is None


def test_region_table(tmp_path, capsys):
    assert main(["design", "--problem", str(_paper(tmp_path)), "--region", REGION]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[-3:] == ["in", "region", "region"] and len(lines) == 2
    row = lines[1].split()
    assert row[:3] == ["paper", "lmi", "ok"] and row[8] == "yes"
    assert lines[1].endswith(PoleRegion.parse(REGION).describe())


@pytest.mark.parametrize("text, culprit", [("damping=0.7,foo=1", "'foo' is unknown"),
                                           ("damping=1.5", "damping=1.5 is outside [0, 1)"),
                                           ("radius=abc", "radius='abc' is not a number"),
                                           ("damping", "has no '='")])
def test_bad_region_one_line(tmp_path, capsys, text, culprit):
    assert main(["design", "--problem", str(_paper(tmp_path)), "--region", text]) == 2
    cap = capsys.readouterr()
    err = cap.err.splitlines()
    assert len(err) == 1 and err[0].startswith("hinf-lmi design: error: --region") and culprit in err[0]
    assert cap.out == ""  # refused before any design


@pytest.mark.parametrize("method", ["riccati", "both"])
def test_region_refused_for_riccati(tmp_path, capsys, method):
    assert main(["design", "--problem", str(_paper(tmp_path)), "--region", REGION, "--method", method]) == 2
    cap = capsys.readouterr()
    err = cap.err.splitlines()
    assert len(err) == 1 and "--region applies to the LMI method only" in err[0] and cap.out == ""


def test_infeasible_region_reported(tmp_path, capsys):
    """A region that excludes the weight poles −0.2 and −0.23 (closed-loop poles whatever the controller) is
    reported on stderr as infeasible for that problem, exit 1."""
    rc = main(["design", "--problem", str(_paper(tmp_path)), "--region", "alpha=0.5", "--json"])
    cap = capsys.readouterr()
    assert rc == 1 and cap.out == ""
    assert len(cap.err.splitlines()) == 1 and "paper (lmi)" in cap.err and "infeasible" in cap.err
