"""Tests of ``hinf-lmi linearize`` (experiments.cli.linearize)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiments.cli import main
from experiments.models.ehss import EHSSParams
from experiments.models.paper import PAPER_DEN, PAPER_NUM

#: Eq. 11 through the CLI's JSON (round-trip of doubles is exact; the linearization is 1e-9).
EQ11_RTOL = 1e-9


def _run_json(capsys, argv):
    status = main(argv)
    out = capsys.readouterr().out
    assert status == 0
    return json.loads(out)



def test_linearize_paper_json_has_eq11(capsys):
    d = _run_json(capsys, ["linearize", "--model", "paper", "--json"])
    for key in ("poles", "dc_gain", "A", "B", "C", "D", "zeros", "operating_point"):
        assert key in d
    poles = sorted(complex(re, im).real for re, im in d["poles"])
    np.testing.assert_allclose(poles, sorted(np.roots(PAPER_DEN).real), rtol=EQ11_RTOL)
    assert all(im == 0.0 for _, im in d["poles"])
    assert d["dc_gain"] == pytest.approx(PAPER_NUM[0] / PAPER_DEN[2], rel=EQ11_RTOL)
    assert d["zeros"] == []
    assert np.array(d["A"]).shape == (2, 2) and np.array(d["B"]).shape == (2, 1)


def test_linearize_physical_at_a_force(capsys):
    d = _run_json(capsys, ["linearize", "--model", "physical", "--force", "1000", "--json"])
    p = EHSSParams.alleyne_hedrick()
    assert d["operating_point"]["x"][2] == pytest.approx(1000.0 / p.A, rel=1e-12)
    assert np.array(d["A"]).shape == (4, 4)
    red = d["reduced"]
    assert red["order"] == 2 and red["hinf_error"] <= red["error_bound"] * (1 + 1e-6)
    assert d["paper_eq11"]["den"] == list(PAPER_DEN)


def test_linearize_text_output(capsys):
    assert main(["linearize", "--model", "physical"]) == 0
    out = capsys.readouterr().out
    assert "poles:" in out and "DC gain" in out and "paper Eq. 11" in out
