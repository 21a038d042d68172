"""Tests of ``hinf-lmi simulate`` (experiments.cli.simulate)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from experiments.cli import main


def _run_json(capsys, argv):
    status = main(argv)
    out = capsys.readouterr().out
    assert status == 0
    return json.loads(out)


def test_simulate_pid_json_and_csv(capsys, tmp_path):
    out_csv = tmp_path / "run.csv"
    d = _run_json(capsys, ["simulate", "--model", "paper", "--controller", "pid", "--reference",
                           "square", "--amplitude", "500", "--period", "0.02", "--duration",
                           "0.05", "--points", "101", "--disturbance", "paper", "--out",
                           str(out_csv), "--json"])
    for key in ("iae", "itae", "rms_error", "overshoot", "settling_time", "steady_state_error",
                "peak_u"):
        assert key in d["metrics"]
    assert d["sim_time_s"] > 0.0
    for key in ("A", "B", "C", "D"):
        assert key in d["controller"]
    assert d["controller"]["type"] == "pid"
    assert d["disturbance"]["state_gain"] != 0.0 and d["disturbance"]["state_time"] == 0.025
    with open(out_csv, newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "r", "F", "u"]
    assert len(rows) == 102
    data = np.array(rows[1:], dtype=float)
    assert data[0, 0] == 0.0 and data[-1, 0] == pytest.approx(0.05, rel=1e-12)
    assert np.all(np.abs(data[:, 1]) == 500.0)


def test_simulate_physical_linear_with_load_and_saturation(capsys):
    d = _run_json(capsys, ["simulate", "--model", "physical", "--controller", "pid",
                           "--duration", "0.1", "--linear", "--disturbance", "load=200@0.05",
                           "--saturation", "5", "--json"])
    assert d["linear"] is True
    assert d["metrics"]["peak_u"] <= 5.0
    assert d["disturbance"]["load_force"] == 200.0 and d["disturbance"]["load_time"] == 0.05


def test_simulate_hinf_uses_the_paper_design(capsys):
    d = _run_json(capsys, ["simulate", "--model", "paper", "--controller", "hinf", "--duration",
                           "1", "--json"])
    assert d["controller"]["type"] == "hinf" and d["controller"]["status"] == "ok"
    assert np.array(d["controller"]["A"]).shape[0] >= 2
    # the paper's controller barely acts: the force stays near zero (|S(0)| ~ 0.995)
    assert d["metrics"]["steady_state_error"] > 0.9


@pytest.mark.parametrize("argv, match", [
    (["simulate", "--disturbance", "wind=3"], "--disturbance"),
    (["linearize", "--model", "physical", "--force", "1e5"], "stall force"),
    (["simulate", "--controller", "pid", "--duration", "0.01", "--rtol", "2"], "rtol"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1
