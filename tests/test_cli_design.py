"""The ``hinf-lmi design`` command line: JSON records, tables, and one-line errors."""

from __future__ import annotations

import json

from experiments.cli import main

KEYS = {"name", "method", "status", "gamma_opt", "gamma", "stable", "controller", "controller_order",
        "max_controller_pole", "time_s"}


def _paper(tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"name": "paper", "G": {"num": [0.0119], "den": [1, 563.33, 1.809]},
                             "W1": {"num": [0.09, 1], "den": [1, 0.2]}, "W2": {"num": [0.1], "den": [1]},
                             "W3": {"num": [2.522], "den": [1, 0.23]}, "extra": 1}))
    return f


def test_design_json_both(tmp_path, capsys):
    rc = main(["design", "--problem", str(_paper(tmp_path)), "--method", "both", "--json"])
    out = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert rc == 0 and [r["method"] for r in out] == ["lmi", "riccati"]
    for r in out:
        assert KEYS <= set(r) and r["status"] == "ok" and abs(r["gamma_opt"] - 4.9748) < 1e-4
        assert set(r["controller"]) == {"A", "B", "C", "D"} and set(r["time_s"]) == {"setup", "solve", "total"}


def test_bad_problem_reported_others_designed(tmp_path, capsys):
    good = json.loads(_paper(tmp_path).read_text())
    bad = dict(good, name="badW1", W1={"num": [1], "den": [1, -0.2]})
    f = tmp_path / "two.json"
    f.write_text(json.dumps([bad, good]))
    rc = main(["design", "--problem", str(f), "--json"])
    cap = capsys.readouterr()
    assert rc != 0
    assert "badW1" in cap.err and "W1 has a pole at +0.2" in cap.err and len(cap.err.splitlines()) == 1
    assert json.loads(cap.out.splitlines()[0])["name"] == "paper"


def test_missing_and_malformed_file(tmp_path, capsys):
    assert main(["design", "--problem", str(tmp_path / "nope.json")]) == 2
    f = tmp_path / "m.json"
    f.write_text("{not json")
    assert main(["design", "--problem", str(f)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all(line.startswith("hinf-lmi design: error:") for line in err)
