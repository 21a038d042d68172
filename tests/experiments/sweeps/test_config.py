"""Tests of experiments.sweeps.config: the sweep configuration (TOML reading and validation, hash)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from experiments.sweeps.config import grid_points, load_config, parse_config
from hinf_lmi.errors import ConfigError

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[3]
CONFIGS = REPO / "experiments" / "configs"
SMALL = CONFIGS / "sweep_small.toml"
FULL = CONFIGS / "bulk_leakage.toml"

#: Grid construction is plain floating-point arithmetic (linspace/geomspace).
GRID_RTOL = 1e-12


def _toml(text: str, tmp_path: Path, name: str = "c.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _small_data() -> dict:
    return tomllib.loads(SMALL.read_text())


# ---------------------------------------------------------------------------------------------------------
# configuration
# ---------------------------------------------------------------------------------------------------------
def test_shipped_configs_parse():
    small = load_config(SMALL)
    assert small.shape == (3, 3) and small.methods == ("lmi", "riccati") and small.weights_name == "paper"
    ratios = np.diff(np.log(small.leakage))
    assert np.allclose(ratios, ratios[0], rtol=GRID_RTOL)
    cfg = load_config(FULL)
    assert cfg.shape == (50, 50) and cfg.n_points == 2500 and cfg.weights_name == "tuned"
    assert cfg.methods == ("lmi", "riccati") and cfg.nominal_controller and not cfg.nonlinear
    assert math.isclose(cfg.bulk_modulus[0], 0.2e9, rel_tol=GRID_RTOL)
    assert math.isclose(cfg.bulk_modulus[-1], 2.0e9, rel_tol=GRID_RTOL)
    assert math.isclose(cfg.leakage[0], 1e-14, rel_tol=GRID_RTOL) and cfg.leakage_log
    assert math.isclose(cfg.leakage[-1], 1e-11, rel_tol=GRID_RTOL)
    pts = grid_points(cfg)
    assert len(pts) == 2500 and [p["point"] for p in pts] == list(range(2500))
    assert pts[51]["i_bulk"] == 1 and pts[51]["i_leak"] == 1


def test_tuned_weights_come_from_designs(monkeypatch):
    import types

    import control

    data = _small_data()
    data["design"]["weights"] = "tuned"
    fake = types.ModuleType("experiments.models.paper")
    fake.tuned_weights = lambda: (control.tf([0.5, 2.0], [1.0, 0.01]), control.tf([0.2], [1.0]), None)
    monkeypatch.setitem(sys.modules, "experiments.models.paper", fake)
    cfg = parse_config(data)
    assert cfg.weights_name == "tuned"
    assert cfg.weights == (((0.5, 2.0), (1.0, 0.01)), ((0.2,), (1.0,)), None)
    monkeypatch.setitem(sys.modules, "experiments.models.paper", None)  # import fails
    with pytest.raises(ConfigError, match="experiments.models.paper.tuned_weights"):
        parse_config(data)


@pytest.mark.parametrize(
    "edit, key",
    [
        (lambda d: d.update(extra={}), "extra"),
        (lambda d: d["grid"].update(pressure=1.0), "pressure"),
        (lambda d: d["grid"]["bulk_modulus"].update(step=1), "step"),
        (lambda d: d["grid"]["bulk_modulus"].update(num=0), "grid.bulk_modulus.num"),
        (lambda d: d["grid"]["bulk_modulus"].update(start=-1e9), "grid.bulk_modulus"),
        (lambda d: d["grid"]["leakage"].update(start=0.0), "grid.leakage"),
        (lambda d: d["grid"].update(leakage=[1e-12, "x"]), "grid.leakage[1]"),
        (lambda d: d["grid"].update(leakage=[1e-12, 1e-12]), "repeats"),
        (lambda d: d["design"].update(methods=["lmi", "hinfsyn"]), "hinfsyn"),
        (lambda d: d["design"].update(methods=[]), "design.methods"),
        (lambda d: d["design"].update(weights="best"), "design.weights"),
        (lambda d: d["design"].update(weights={"W1": {"num": [1.0]}}), "design.weights.W1.den"),
        (lambda d: d["design"].update(weights={"W2": 0.1}), "W1 is required"),
        (lambda d: d["design"].update(backoff=0.9), "design.backoff"),
        (lambda d: d["evaluate"].update(nonlinear="yes"), "evaluate.nonlinear"),
        (lambda d: d["evaluate"].update(nominal_controller=False, nonlinear=True), "nominal_controller"),
        (lambda d: d["evaluate"].update(t_final=0.0), "evaluate.t_final"),
        (lambda d: d.update(plant={"base": "mine"}), "plant.base"),
    ],
)
def test_bad_config_names_the_key(edit, key):
    data = _small_data()
    edit(data)
    with pytest.raises(ConfigError) as info:
        parse_config(data)
    assert key in str(info.value)


def test_bad_toml_file(tmp_path):
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(_toml("[grid\nbulk_modulus = 1", tmp_path))
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "absent.toml")


def test_config_hash_follows_content_not_form(tmp_path):
    a = load_config(SMALL)
    reformatted = "\n".join(line.split("#")[0] for line in SMALL.read_text().splitlines()) + "\n# comment\n"
    b = load_config(_toml(reformatted, tmp_path))
    assert a.hash == b.hash and a.source != b.source
    data = _small_data()
    data["grid"]["bulk_modulus"]["num"] = 4
    assert parse_config(data).hash != a.hash
    data = _small_data()
    data["design"]["backoff"] = 1.02
    assert parse_config(data).hash != a.hash
