"""Bad input to the weights and experiments packages: typed errors naming the culprit, found before any work
(an audit of the user-facing behaviour; each case below used to hang, crash with a traceback, or return a result
that breaks its own contract)."""

from __future__ import annotations

import pytest

from experiments.cli import main


@pytest.mark.parametrize("argv, err", [
    (["linearize", "--order", "0"], "--order must be an integer >= 1"),
    (["simulate", "--out", "/nonexistent-dir/x.csv"], "does not exist: create it first"),
])
def test_cli_arguments_checked_first(capsys, argv, err):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and err in capsys.readouterr().err


def test_cli_output_directory_is_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(SystemExit):
        main(["reproduce", "--out", str(f)])
    assert "exists and is not a directory" in capsys.readouterr().err


def test_cli_disturbance_after_the_horizon(capsys):
    assert main(["simulate", "--disturbance", "paper@1e9"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "switch-on time 1e+09 s must lie in [0, --duration" in err[0]


def test_cli_compare_exit_status(tmp_path, capsys):
    """A problem that neither method can design makes ``compare`` exit 1 (as ``design`` does)."""
    import json

    f = tmp_path / "bad.json"
    f.write_text(json.dumps([{"name": "unstableW1", "G": {"num": [1], "den": [1, 1]},
                              "W1": {"num": [1], "den": [1, -0.2]}, "W2": {"num": [0.1], "den": [1]},
                              "W3": None}]))
    assert main(["compare", "--problem", str(f)]) == 1
    assert "1 problem(s) failed with both methods: unstableW1" in capsys.readouterr().err
