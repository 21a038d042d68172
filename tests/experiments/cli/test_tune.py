"""Tests of the automatic weight search (weights.tune), the stored designs and ``hinf-lmi tune``."""

from __future__ import annotations

import json

from weights.tune import (
    SearchSpace,
)

#: Budget of the re-run of tune in the tests (keeps the file well under the time budget).
SMALL_BUDGET = 12



# ----------------------------------------------------------------------------------------- spec / config


def test_cli_unknown_spec_key_exits_2(tmp_path, capsys):
    from experiments.cli import main

    f = tmp_path / "bad.toml"
    f.write_text("bandwith = 3\n")
    assert main(["tune", "--plant", "paper", "--spec", str(f)]) == 2
    assert "bandwith" in capsys.readouterr().err


def test_cli_infeasible_spec_exits_nonzero(tmp_path, capsys, monkeypatch):
    import experiments.cli.tune as cli_tune
    from experiments.cli import main

    monkeypatch.setattr(cli_tune, "_search_for", lambda name, G: SearchSpace(n_candidates=4))
    f = tmp_path / "hard.toml"
    f.write_text("overshoot_max = 0.05\ns0_max = 1e-12\n")
    assert main(["tune", "--plant", "paper", "--spec", str(f)]) == 1
    assert "closest failed requirement is |S(0)|" in capsys.readouterr().err


def test_cli_json_output(capsys, monkeypatch):
    import experiments.cli.tune as cli_tune
    from experiments.cli import main

    monkeypatch.setattr(cli_tune, "_search_for", lambda name, G: SearchSpace(n_candidates=SMALL_BUDGET))
    assert main(["tune", "--plant", "paper", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("weights", "gamma_opt", "gamma", "gm_db", "pm_deg", "bandwidth", "overshoot",
                "steady_state_error", "controller", "candidates", "time_s"):
        assert key in out
    assert set(out["weights"]) == {"W1", "W2", "W3"} and out["candidates"] == SMALL_BUDGET
    assert out["gamma"] <= 1.0 and out["steady_state_error"] <= 0.01
    assert set(out["controller"]) == {"A", "B", "C", "D"}
