"""``hinf-lmi design`` on general plant entries ``{"name", "A", "B", "C", "D", "nmeas", "ncon"}``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments.cli import main
from hinf_lmi.tolerances import GAMMA_GAP_MAX

DATA = json.loads((Path(__file__).resolve().parents[2] / "data" / "general_plants.json").read_text())

#: SB10AD's γ_opt of the SLICOT SB10FD example plant (tests/data/general_plants.json) is printed to 7 digits; the
#: LMI route's certified optimum must agree within the acceptance bound of the general route.
SB10FD_GAMMA_RTOL = 1e-4
#: The lower bound must prove γ_opt within this (the acceptance bound of an "ok" design).
GAP_MAX = 1e-4


def _file(tmp_path: Path, entries: list) -> Path:
    f = tmp_path / "plants.json"
    f.write_text(json.dumps(entries))
    return f


def test_sb10fd_example_by_both_methods(tmp_path, capsys):
    ex = DATA["sb10fd_example"]
    entry = {"name": "sb10fd", **{k: ex[k] for k in ("A", "B", "C", "D", "nmeas", "ncon")}}
    assert main(["design", "--problem", str(_file(tmp_path, [entry])), "--method", "both", "--json"]) == 0
    recs = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["method"] for r in recs] == ["lmi", "riccati"]
    for r in recs:
        assert r["status"] == "ok"
        assert r["gamma_opt"] == pytest.approx(ex["gamma_opt_sb10ad"], rel=SB10FD_GAMMA_RTOL)
        assert r["gamma_lower"] <= r["gamma_opt"] and r["gamma_gap"] <= GAP_MAX
        assert r["gamma"] <= 1.01 * r["gamma_opt"] * (1 + 1e-6)


@pytest.mark.parametrize("entry, message", [
    ({"name": "p", "A": [[1.0]], "B": [[1.0, 1.0]], "C": [[1.0], [1.0]], "D": [[0, 0], [0, 0]], "nmeas": 1},
     "missing \\['ncon'\\]"),
    ({"name": "p", "A": [[1.0, 0.0]], "B": [[1.0, 1.0]], "C": [[1.0], [1.0]], "D": [[0, 0], [0, 0]], "nmeas": 1,
      "ncon": 1}, "must be square"),
    ({"name": "p", "A": [[1.0]], "B": [[1.0, 1.0]], "C": [[1.0], [1.0]], "D": [[0, 0], [0, True]], "nmeas": 1,
      "ncon": 1}, "give numbers"),
    ({"name": "p", "A": [[1.0]], "B": [[1.0, 1.0]], "C": [[1.0], [1.0]], "D": [[0, 0]], "nmeas": 1, "ncon": 1},
     "field 'D' has shape"),
    ({"name": "p", "A": [[1.0]], "B": [[1.0, 1.0]], "C": [[1.0], [1.0]], "D": [[0, 0], [0, 0]], "nmeas": 2,
      "ncon": 1}, "nmeas < 2"),
])
def test_bad_general_entries_one_line(tmp_path, capsys, entry, message):
    assert main(["design", "--problem", str(_file(tmp_path, [entry]))]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hinf-lmi design: p: ")
    import re

    assert re.search(message, err[0])


def test_gamma_opt_from_a_verified_controller(tmp_path, capsys):
    """A singular COMPleib plant (TF2, tests/data/compleib_singular.json) whose γ_opt a verified central
    controller of a regularised plant proves below the projected LMIs' γ: the record says so, and the interpolation
    bound proves it optimal (exit status 0)."""
    plant = json.loads((Path(__file__).resolve().parents[2] / "data" / "compleib_singular.json").read_text())["TF2"]
    entry = {"name": "TF2", **plant}
    assert main(["design", "--problem", str(_file(tmp_path, [entry])), "--method", "lmi", "--json"]) == 0
    (r,) = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert r["status"] == "ok" and r["gamma_gap"] <= GAMMA_GAP_MAX
    assert r["gamma_opt_source"].startswith("verified central controller of P_ε")
    assert r["gamma"] <= 1.01 * r["gamma_opt"] * (1 + 1e-6)
