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


def test_simulate_a_filtered_step(capsys):
    d = _run_json(capsys, ["simulate", "--model", "paper", "--controller", "pid", "--reference", "filtered_step",
                           "--period", "0.01", "--lead", "0.5", "--amplitude", "100", "--duration", "0.05",
                           "--json"])
    assert d["reference"]["kind"] == "filtered_step" and d["reference"]["lead"] == 0.5
    assert np.isfinite(d["metrics"]["overshoot"]) and np.isfinite(d["metrics"]["settling_time"])


@pytest.mark.parametrize("argv, match", [
    (["simulate", "--disturbance", "wind=3"], "--disturbance"),
    (["simulate", "--reference", "filtered_step", "--lead", "1.5", "--duration", "0.01"], "lead"),
    (["simulate", "--lead", "0.5", "--duration", "0.01"], "filtered_step"),
    (["linearize", "--model", "physical", "--force", "1e5"], "stall force"),
    (["simulate", "--controller", "pid", "--duration", "0.01", "--rtol", "2"], "rtol"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1


#: The CLI's run of a discrete controller is simulate() of the same controller: the same computation.
CLI_RTOL = 1e-12
#: hinf_lmi.discretize_controller's Tustin and simulate's (control.sample_system of a balanced realization) are the
#: same difference equation in two realizations: rounding of the realization change only.
SAME_EQUATION_RTOL = 1e-9


@pytest.mark.parametrize("method", ["direct", "tustin"])
def test_simulate_runs_a_discrete_controller_at_its_own_rate(capsys, tmp_path, method):
    """--discrete gives simulate a discrete controller (dt = --sample-time), run as given: the CSV is simulate() of
    that controller."""
    import control

    from experiments.models.ehss import EHSSParams
    from experiments.simulation.closed_loop import Reference, simulate

    out = tmp_path / f"{method}.csv"
    d = _run_json(capsys, ["simulate", "--model", "paper", "--controller", "hinf", "--duration", "0.05",
                           "--points", "51", "--sample-time", "0.001", "--discrete", method, "--out", str(out),
                           "--json"])
    assert d["sample_time"] == 0.001
    assert d["controller"]["discrete"] == method and d["controller"]["dt"] == 0.001
    K = control.ss(*(np.array(d["controller"][k]) for k in ("A", "B", "C", "D")), d["controller"]["dt"])
    res = simulate(EHSSParams.paper_calibrated(), K, Reference("step", 1.0, 1.0, 0.0, 0.0), 0.05, n_points=51)
    F = np.loadtxt(out, delimiter=",", skiprows=1)[:, 2]
    assert np.allclose(F, res.F, rtol=CLI_RTOL, atol=CLI_RTOL * np.max(np.abs(res.F)))
    if method == "tustin":
        # the same difference equation as simulate's own Tustin discretisation of the continuous controller
        own = _run_json(capsys, ["simulate", "--model", "paper", "--controller", "hinf", "--duration", "0.05",
                                 "--points", "51", "--sample-time", "0.001", "--json"])
        assert own["metrics"]["iae"] == pytest.approx(d["metrics"]["iae"], rel=SAME_EQUATION_RTOL)


@pytest.mark.parametrize("argv, words", [
    (["--discrete", "tustin"], "needs --sample-time"),
    (["--discrete", "tustin", "--sample-time", "0.001", "--discretization", "zoh"], "already discrete"),
    (["--discrete", "direct", "--sample-time", "0.001", "--controller", "pid"], "--controller hinf"),
])
def test_simulate_discrete_option_errors_are_one_line(capsys, argv, words):
    status = main(["simulate", "--duration", "0.05", *argv])
    err = capsys.readouterr().err
    assert status != 0
    assert words in err and len(err.strip().splitlines()) == 1


def test_simulate_prewarp_without_crossover_is_one_line(capsys):
    # the paper's own weights give a loop with |L| < 1 everywhere: no crossover to prewarp at
    status = main(["simulate", "--duration", "0.05", "--sample-time", "0.001", "--discrete", "prewarp"])
    err = capsys.readouterr().err
    assert status != 0 and "no gain crossover" in err and len(err.strip().splitlines()) == 1
