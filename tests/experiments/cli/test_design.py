"""The ``hinf-lmi design`` command line: JSON records, tables, and one-line errors."""

from __future__ import annotations

import json

import pytest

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


def test_table_and_backoff(tmp_path, capsys):
    """Without --json: a header and one row per method; --backoff sets the design γ (another controller, with
    γ ≤ backoff·γ_opt); a backoff ≤ 1 is refused by the argument parser."""
    f = _paper(tmp_path)
    assert main(["design", "--problem", str(f), "--method", "both"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:3] == ["problem", "method", "status"] and len(lines) == 3
    assert lines[1].split()[:3] == ["paper", "lmi", "ok"] and lines[2].split()[:3] == ["paper", "riccati", "ok"]
    recs = []
    for backoff in ("1.01", "1.2"):
        assert main(["design", "--problem", str(f), "--backoff", backoff, "--json"]) == 0
        recs.append(json.loads(capsys.readouterr().out))
    assert recs[1]["status"] == "ok" and recs[1]["gamma"] <= 1.2 * recs[1]["gamma_opt"] * (1 + 1e-6)
    assert recs[0]["controller"]["A"] != recs[1]["controller"]["A"]  # designed at a different γ
    with pytest.raises(SystemExit) as exc:  # argparse's own exit for a bad argument
        main(["design", "--problem", str(f), "--backoff", "1"])
    assert exc.value.code == 2
    assert "--backoff: must be a finite number > 1" in capsys.readouterr().err


def test_bad_problem_one_line_with_both_methods(tmp_path, capsys):
    """A bad problem is reported once (not once per method), also when numpy would warn on it."""
    good = json.loads(_paper(tmp_path).read_text())
    bad = dict(good, name="huge", G={"num": [1e300], "den": [1e-300, 1]})
    f = tmp_path / "b.json"
    f.write_text(json.dumps([bad]))
    assert main(["design", "--problem", str(f), "--method", "both"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err == [("hinf-lmi design: huge: G's state-space realisation overflows: its coefficients span too many "
                   "orders of magnitude for floating point; rescale G (change the time, force or length units)")]


def test_verification_failure_exit_status(tmp_path, capsys, reference_problems):
    """SB10AD's controller for case12 has needlessly fast poles: reported on stderr, exit status 1, and its JSON
    record says so; the LMI design of the same problem is "ok"."""
    case = next(p for p in reference_problems if p["name"] == "case12")
    f = tmp_path / "c.json"
    f.write_text(json.dumps(case))
    assert main(["design", "--problem", str(f), "--method", "both", "--json"]) == 1
    cap = capsys.readouterr()
    recs = {r["method"]: r for r in map(json.loads, cap.out.splitlines())}
    assert recs["lmi"]["status"] == "ok" and recs["riccati"]["status"] == "fast_poles"
    assert cap.err.splitlines() == [line for line in cap.err.splitlines() if "case12 (riccati)" in line]
    assert len(cap.err.splitlines()) == 1 and "fast_poles" in cap.err
