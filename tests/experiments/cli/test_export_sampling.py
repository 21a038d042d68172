"""``hinf-lmi export`` (C code that compiles and matches hinf_lmi's simulate_discrete; discrete matrices; reduction
verified or said to be unverified) and ``hinf-lmi sampling``; bad input is one line and a non-zero exit."""

from __future__ import annotations

import contextlib
import io
import json

import control as ct
import numpy as np
import pytest

from experiments.cli import main
from hinf_lmi import discretize_controller
from hinf_lmi.export import simulate_discrete
from tests.hinf_lmi.test_export import build_and_run, needs_cc

RATE_HZ = 1000.0
#: Double-precision C against the Python recursion of the same matrices (printed with 17 digits; only the
#: rounding of the coefficients differs), as in tests/hinf_lmi/test_export.py.
DOUBLE_RTOL = 1e-9

PROBLEM = {"name": "paper", "G": {"num": [0.0119], "den": [1, 563.33, 1.809]},
           "W1": {"num": [0.09, 1], "den": [1, 0.2]}, "W2": {"num": [0.1], "den": [1]},
           "W3": {"num": [2.522], "den": [1, 0.23]}}


@pytest.fixture(scope="module")
def design_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("design")
    prob = d / "problem.json"
    prob.write_text(json.dumps(PROBLEM))
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["design", "--problem", str(prob), "--json"]) == 0
    f = d / "design.json"
    f.write_text(buf.getvalue())
    return f, prob


def _controller(design_json):
    rec = json.loads(design_json.read_text().splitlines()[0])["controller"]
    return ct.ss(*(np.asarray(rec[k], dtype=float) for k in ("A", "B", "C", "D")))


@needs_cc
def test_export_c_compiles_and_matches_simulate_discrete(design_file, tmp_path, capsys):
    f, _ = design_file
    out = tmp_path / "c"
    assert main(["export", "--design", str(f), "--rate", str(RATE_HZ), "--format", "c", "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"hinf_ctrl.h", "hinf_ctrl.c", "README.md"}
    files = {p.name: p.read_text() for p in out.iterdir()}
    t = np.arange(2000) / RATE_HZ
    Kd = discretize_controller(_controller(f), RATE_HZ)
    for label, y in (("step", np.ones_like(t)), ("sine", np.sin(2 * np.pi * 5.0 * t))):
        u_c, _ = build_and_run(files, "hinf_ctrl", tmp_path / label, y)
        u_py = simulate_discrete(Kd, y)
        assert np.max(np.abs(u_c - u_py)) <= DOUBLE_RTOL * np.max(np.abs(u_py))


def test_export_json_holds_the_discrete_matrices(design_file, tmp_path):
    f, _ = design_file
    assert main(["export", "--design", str(f), "--rate", "2000", "--format", "json", "--method", "zoh",
                 "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "hinf_ctrl.json").read_text())
    Kd = discretize_controller(_controller(f), 2000.0, "zoh")
    assert doc["dt"] == pytest.approx(5e-4) and doc["reduction"]["reduced"] is False
    for k in ("A", "B", "C", "D"):
        assert np.allclose(doc[k], np.asarray(getattr(Kd, k)), rtol=1e-14, atol=0.0)


def test_export_reduced_without_problem_is_unverified(design_file, tmp_path, capsys):
    f, _ = design_file
    rc = main(["export", "--design", str(f), "--rate", "1000", "--order", "3", "--format", "json",
               "--out", str(tmp_path)])
    cap = capsys.readouterr()
    doc = json.loads((tmp_path / "hinf_ctrl.json").read_text())
    assert rc == 0 and len(doc["A"]) == 3
    assert doc["reduction"]["verified"] is False and doc["reduction"]["status"] == "unverified"
    assert "unverified" in cap.out and "unverified" in cap.err


def test_export_reduced_with_problem_is_verified(design_file, tmp_path, capsys):
    f, prob = design_file
    rc = main(["export", "--design", str(f), "--rate", "1000", "--order", "3", "--problem", str(prob),
               "--format", "json", "--out", str(tmp_path)])
    doc = json.loads((tmp_path / "hinf_ctrl.json").read_text())
    red = doc["reduction"]
    assert rc == 0 and red["verified"] is True and len(doc["A"]) == 3
    assert (red["status"] == "ok") == (red["gamma"] <= red["bound"] * (1 + 1e-6))


@pytest.mark.parametrize("extra, word", [
    (["--rate", "10"], "below twice"),
    (["--rate", "1000", "--order", "9"], "out of range"),
])
def test_export_bad_input_is_one_line(design_file, tmp_path, capsys, extra, word):
    f, _ = design_file
    rc = main(["export", "--design", str(f), "--format", "c", "--out", str(tmp_path), *extra])
    err = capsys.readouterr().err.strip()
    assert rc != 0 and word in err and len(err.splitlines()) == 1


def test_export_bad_rate_is_refused_by_the_parser(design_file, tmp_path, capsys):
    f, _ = design_file
    with pytest.raises(SystemExit) as exc:
        main(["export", "--design", str(f), "--format", "c", "--out", str(tmp_path), "--rate", "-5"])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code != 0 and "--rate must be a positive number" in err[-1]


def test_export_several_records_need_a_choice(design_file, tmp_path, capsys):
    f, _ = design_file
    two = tmp_path / "two.json"
    two.write_text(f.read_text() + f.read_text())
    rc = main(["export", "--design", str(two), "--rate", "1000", "--format", "c", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert rc != 0 and "--record" in err and len(err.splitlines()) == 1
    assert main(["export", "--design", str(two), "--record", "1", "--rate", "1000", "--format", "json",
                 "--out", str(tmp_path)]) == 0


def test_sampling_command_writes_the_study(tmp_path, capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text('designs = ["paper"]\n[rates]\nmin_hz = 500.0\nmax_hz = 500.0\nn = 1\n'
                   '[reduction]\nenabled = false\n[simulation]\nenabled = false\n')
    rc = main(["sampling", "--config", str(cfg), "--out", str(tmp_path / "o"), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and len(out["points"]) == 4
    assert (tmp_path / "o" / "summary.md").exists() and (tmp_path / "o" / "gamma_pm_vs_rate.png").exists()


def test_sampling_command_bad_config_is_one_line(tmp_path, capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text("[simulation]\nadc_bits = 0\n")
    rc = main(["sampling", "--config", str(cfg), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc != 0 and "adc_bits" in err and len(err.splitlines()) == 1
