"""The command line is bounded and says one line per bad input: limits of ``simulate``, the problem-file reader,
``--version``, a closed standard output and the help texts."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from experiments.cli import build_parser, main

REPO = Path(__file__).resolve().parents[3]
PROBLEMS = REPO / "tests" / "data" / "reference_problems.json"


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize("argv, text", [
    (["--points", "100000000"], "--points 100000000 exceeds the limit of 1000000 output samples per simulation; "
                                "raise it with --max-points"),
    (["--duration", "1e300"], "--duration 1e+300 s exceeds the limit of 10000 s"),
    (["--delay", "20", "--duration", "10"], "--delay 20 s must lie in [0, --duration = 10 s)"),
    (["--delay", "-1"], "--delay -1 s must lie in [0, --duration"),
    (["--reference", "square", "--period", "1e-9"], "more than 2000000 reference switches"),
    (["--sample-time", "1e-9"], "more than 2000000 reference switches or controller samples"),
])
def test_simulate_refuses_unbounded_or_empty_runs(capsys, argv, text):
    assert main(["simulate", *argv]) == 2
    assert text in _one_error_line(capsys)


def test_simulate_max_points_raises_the_limit(capsys):
    assert main(["simulate", "--duration", "0.01", "--points", "3000", "--max-points", "2000", "--json"]) == 2
    assert "raise it with --max-points" in _one_error_line(capsys)
    assert main(["simulate", "--duration", "0.01", "--points", "3000", "--max-points", "3000", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for name, value in d["metrics"].items():  # finite numbers, or null for a metric undefined here
        if name == "settling_time" and value == "inf":  # 10 ms is too short to settle: said so in the notes
            assert "does not settle" in d["metric_notes"]["settling_time"]
            continue
        assert value is None or isinstance(value, float), (name, value)


def _problem_file(tmp_path: Path, content: bytes) -> Path:
    f = tmp_path / "p.json"
    f.write_bytes(content)
    return f


def test_problem_file_with_a_boolean_coefficient_is_refused(tmp_path, capsys):
    doc = {"name": "b", "G": {"num": [True], "den": [1, 1]}, "W1": {"num": [1], "den": [1, 1]}}
    f = _problem_file(tmp_path, json.dumps(doc).encode())
    assert main(["design", "--problem", str(f)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["hinf-lmi design: b: problem 'b', field 'G'.num[0] is True: coefficients must be numbers "
                   "(not true/false/text)"]


def test_problem_file_nested_100k_deep_is_one_line(tmp_path, capsys):
    f = _problem_file(tmp_path, b"[" * 100_000)
    assert main(["design", "--problem", str(f)]) == 2
    assert f"{f}: JSON nested deeper than 64 levels" in _one_error_line(capsys)


def test_problem_file_not_utf8_names_the_file(tmp_path, capsys):
    f = _problem_file(tmp_path, '{"name": "é"}'.encode("latin-1"))
    assert main(["design", "--problem", str(f)]) == 2
    line = _one_error_line(capsys)
    assert f"problem file {f} is not UTF-8 text" in line and "save it as UTF-8" in line


def test_problem_file_size_limit(tmp_path, monkeypatch, capsys):
    from experiments.studies import lmi_vs_riccati

    monkeypatch.setattr(lmi_vs_riccati, "MAX_PROBLEM_FILE_BYTES", 10)
    f = _problem_file(tmp_path, b'{"G": null}       ')
    assert main(["design", "--problem", str(f)]) == 2
    assert "above the limit of 10: split it into smaller files" in _one_error_line(capsys)


def test_version(capsys):
    import hinf_lmi

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"hinf-lmi {hinf_lmi.__version__}"


def test_closed_stdout_is_quiet_and_exits_zero():
    """``design --json | head -1``: the reader closed the pipe; no traceback, no "Broken pipe", exit 0."""
    cmd = (f"{sys.executable} -m experiments.cli design --problem {PROBLEMS} --method both --json | head -c 10; "
           "echo; echo status=${PIPESTATUS[0]}")
    proc = subprocess.run(["bash", "-c", cmd], cwd=REPO, capture_output=True, text=True, timeout=300,
                          env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin", "OPENBLAS_NUM_THREADS": "1"})
    assert proc.stdout.strip().splitlines()[-1] == "status=0", proc.stderr
    assert "Traceback" not in proc.stderr and "Broken pipe" not in proc.stderr and "BrokenPipe" not in proc.stderr


def _help(command: str) -> str:
    sub = next(a for a in build_parser()._actions if a.dest == "command")  # noqa: SLF001 - argparse API
    return sub.choices[command].format_help()


def test_help_gives_choices_and_defaults():
    design = " ".join(_help("design").split())
    assert "(choices: lmi, riccati, both; default: lmi)" in design
    assert "``" not in design
    sim = " ".join(_help("simulate").split())
    for text in ("(choices: paper, physical; default: paper)", "(choices: step, sawtooth, sine, square, "
                 "filtered_step; default: step)", "default: 1e-8", "limit of --points (default: 1000000)"):
        assert text in sim
    sweep = " ".join(_help("sweep").split())
    assert "--task-timeout" in sweep and "(default: 300)" in sweep
