"""Tests of the H∞-against-PID study (:mod:`experiments.studies.pid_vs_hinf`) and of ``hinf-lmi pid-vs-hinf``.

A small search (few candidates, the 4 s horizons of ``reproduce --quick``, three scenarios) runs end to end; its
candidates are re-checked against the limits independently of the module's own bookkeeping (margins by
:func:`hinf_lmi.margins`, stability from the closed-loop poles, the scenarios simulated again), and the verdict
is shown to follow the numbers by changing them in a copy of the result.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import numpy as np
import pytest

from experiments.cli.main import main as cli_main
from experiments.models.ehss import EHSSParams
from experiments.models.paper import paper_plant
from experiments.simulation.closed_loop import simulate
from experiments.studies import pid_vs_hinf as pv
from hinf_lmi import loop_functions, margins, mixsyn
from hinf_lmi.errors import ConfigError
from weights.tune import build_weights

#: Relative agreement required between a candidate's recorded metric and its recomputation: the same
#: deterministic code path runs twice (simulation and margins are deterministic), so only round-off differs.
RECOMPUTE_RTOL = 1e-9

SMALL = {
    "scenarios": {"keys": ["fig10_step_nonlinear", "fig12_sine_nonlinear", "fig13_square_disturbance"],
                  "quick": True, "n_points": 401},
    "objective": {"kind": "geomean"},
    "limits": {"peak_u_max": 1.6e9, "gm_min_db": 6.0, "pm_min_deg": 45.0, "ks_hf_freq": 1e4, "ks_hf_max": 1e6,
               "damping_min": 0.5},
    "hinf": {"n_candidates": 6, "seed": 1, "refine_iterations": 1, "include_baseline": True, "orders": [1, 2],
             "w1_dc": [100.0, 1e4], "w1_crossover": [3.0, 30.0], "w1_hf": [0.3, 0.7], "w3_dc": [0.1, 0.7],
             "w3_ratio": [3.0, 30.0], "w3_hf": [10.0, 1000.0], "w2": [1e-7, 1e-5]},
    "pid": {"n_candidates": 6, "seed": 1, "refine_iterations": 1, "include_baseline": False,
            "td_zero_fraction": 0.5, "kp": [2e5, 8e5], "ti": [0.05, 1.0], "td": [1e-5, 1e-3], "n": [2.0, 20.0]},
}


@pytest.fixture(scope="module")
def small_config() -> pv.PidVsHinfConfig:
    return pv.PidVsHinfConfig.from_dict(copy.deepcopy(SMALL))


@pytest.fixture(scope="module")
def small_result(small_config):
    return pv.run_pid_vs_hinf(small_config, workers=1)


def _within(a: float, b: float) -> bool:
    return abs(a - b) <= RECOMPUTE_RTOL * max(abs(a), abs(b), 1e-300)


def test_small_search_runs_end_to_end(small_result):
    r = small_result
    for s in (r.hinf, r.pid):
        assert s.n_tried == len(s.candidates) == s.n_sampled + s.n_refined
        assert s.n_feasible >= 1
        assert s.n_feasible <= s.n_verified <= s.n_tried
        assert math.isfinite(s.objective)
    assert r.hinf.n_sampled == SMALL["hinf"]["n_candidates"] + 1      # the baseline is candidate 0
    assert r.pid.n_sampled == SMALL["pid"]["n_candidates"]


def test_both_searches_share_the_limits_and_scenarios(small_config, small_result):
    r = small_result
    assert r.hinf.limits is small_config.limits and r.pid.limits is small_config.limits
    assert r.hinf.scenario_keys == r.pid.scenario_keys == tuple(SMALL["scenarios"]["keys"])
    for s in (r.hinf, r.pid):
        for c in s.candidates:
            if c["verified"]:
                assert set(c["metrics"]["runs"]) <= set(s.scenario_keys)
            if c["feasible"]:
                assert list(c["metrics"]["runs"]) == list(s.scenario_keys)
    with pytest.raises(ConfigError):
        pv.compare_winners(r.hinf, dataclasses.replace(r.pid, limits=dataclasses.replace(r.pid.limits,
                                                                                         gm_min_db=3.0)))
    with pytest.raises(ConfigError):
        pv.compare_winners(r.hinf, dataclasses.replace(r.pid, scenario_keys=r.pid.scenario_keys[:1]))


def test_every_feasible_candidate_meets_every_limit(small_config, small_result):
    r = small_result
    L = small_config.limits
    for s in (r.hinf, r.pid):
        for c in s.candidates:
            if not c["feasible"]:
                continue
            m = c["metrics"]
            assert c["verified"] and m["stable"]
            assert m["peak_u"] <= L.peak_u_max
            assert max(v["peak_u"] for v in m["runs"].values()) == m["peak_u"]
            assert m["gm_db"] >= L.gm_min_db
            assert m["pm_deg"] >= L.pm_min_deg
            assert m["ks_hf"] <= L.ks_hf_max
            assert m["damping"] >= L.damping_min
            assert m["sim_error"] is None
            assert all(v >= 0 for v in m["slacks"].values())


def test_verified_means_ok_design_or_stable_pid(small_result):
    r = small_result
    G = paper_plant()
    for c in r.hinf.candidates:
        assert c["verified"] == (c["status"] == "ok")
    for c in r.hinf.candidates[:3]:            # the status is mixsyn's own verdict: design again and compare
        d = mixsyn(G, **build_weights(c["params"]), method="lmi")
        assert d.status == c["status"]
    for c in r.pid.candidates:
        K = pv.pid_controller(c["params"])
        poles = np.linalg.eigvals(np.asarray(loop_functions(G, K).S.A))
        assert c["verified"] == bool(np.all(poles.real < 0))


def test_best_metrics_recomputed_independently(small_config, small_result):
    r = small_result
    G = paper_plant()
    plant = EHSSParams.paper_calibrated()
    scen = small_config.scenarios.build()
    for s in (r.hinf, r.pid):
        m = s.best["metrics"]
        mg = margins(G, s.controller, disk=False)
        assert _within(mg.gm_db, m["gm_db"]) or (math.isinf(mg.gm_db) and math.isinf(m["gm_db"]))
        assert _within(mg.pm_deg, m["pm_deg"])
        rms = []
        for sc in scen:
            sim = simulate(plant, s.controller, sc.reference, sc.t_final, disturbance=sc.disturbance,
                           n_points=small_config.scenarios.n_points)
            assert _within(sim.metrics.rms_error, m["runs"][sc.key]["rms_error"])
            rms.append(sim.metrics.rms_error)
        obj = pv.objective_value(rms, [sc.reference.amplitude for sc in scen], small_config.scenarios.weights)
        assert _within(obj, s.objective)
        assert all(c["objective"] >= s.objective for c in s.candidates if c["feasible"])


def test_rows_and_verdict_follow_the_numbers(small_result):
    r = small_result
    assert r.verdict == pv.verdict_text(r.rows, r.hinf, r.pid)
    keys = list(r.rows)

    def with_rms(res: pv.SearchResult, factor: float) -> pv.SearchResult:
        best = copy.deepcopy(res.best)
        for k in keys:
            best["metrics"]["runs"][k]["rms_error"] *= factor
        best["objective"] = res.objective * factor
        return dataclasses.replace(res, best=best)

    # make H-infinity ten times better than the PID everywhere, then three times worse
    scale = {k: r.rows[k]["pid"]["rms_error"] / 10.0 for k in keys}
    best = copy.deepcopy(r.hinf.best)
    for k in keys:
        best["metrics"]["runs"][k]["rms_error"] = scale[k]
    best["objective"] = r.pid.objective / 10.0
    h_good = dataclasses.replace(r.hinf, best=best)
    rows = pv.compare_winners(h_good, r.pid)
    assert all(abs(rows[k]["ratio"] - 0.1) < 1e-12 for k in keys)
    v_good = pv.verdict_text(rows, h_good, r.pid)
    assert f"H∞ better on {len(keys)} of {len(keys)} scenarios, by 90 % lower" in v_good
    assert "PID better on" not in v_good
    assert "holds on every scenario" in v_good
    p_good = with_rms(r.pid, 0.5)
    best = copy.deepcopy(r.hinf.best)
    for k in keys:
        best["metrics"]["runs"][k]["rms_error"] = r.rows[k]["pid"]["rms_error"] * 0.5 * 3.0
    best["objective"] = r.pid.objective * 0.5 * 3.0
    h_bad = dataclasses.replace(r.hinf, best=best)
    v_bad = pv.verdict_text(pv.compare_winners(h_bad, p_good), h_bad, p_good)
    assert "H∞ better on 0 of" in v_bad
    assert f"PID better on {len(keys)} of {len(keys)} scenarios, H∞'s RMS error 200 % higher" in v_bad
    assert "does not hold" in v_bad
    assert v_bad != v_good


def test_verdict_names_the_active_limit(small_result):
    r = small_result
    best = copy.deepcopy(r.hinf.best)
    best["metrics"]["slacks"] = {**best["metrics"]["slacks"], "damping": 0.001}
    h = dataclasses.replace(r.hinf, best=best)
    assert "damping" in h.active_limits
    text = pv.verdict_text(pv.compare_winners(h, r.pid), h, r.pid)
    sentence = text.split("At the H∞ optimum the active limit(s): ")[1].split(" (slack")[0]
    assert "damping" in sentence.split(", ")


def test_write_outputs(small_result, tmp_path):
    r = small_result
    paths = pv.write_pid_vs_hinf(r, tmp_path / "out")
    for p in paths.values():
        assert p.is_file() and p.stat().st_size > 0
    data = json.loads(paths["results"].read_text())
    assert data["verdict"] == r.verdict
    assert data["searches"]["hinf"]["n_tried"] == r.hinf.n_tried
    assert data["limits"]["peak_u_max"] == SMALL["limits"]["peak_u_max"]
    text = paths["summary"].read_text()
    assert str(r.hinf.n_tried) in text and str(r.pid.n_tried) in text
    assert r.verdict in text


def test_limit_slacks_sign():
    L = pv.Limits()
    ok = {"peak_u": L.peak_u_max, "gm_db": L.gm_min_db, "pm_deg": L.pm_min_deg, "ks_hf": L.ks_hf_max,
          "damping": L.damping_min}
    assert all(v == 0 for v in pv.limit_slacks(ok, L).values())
    for key, name, bump in (("peak_u", "peak_u", 1.01), ("gm_db", "gm", 0.99), ("pm_deg", "pm", 0.99),
                            ("ks_hf", "ks_hf", 1.01), ("damping", "damping", 0.99)):
        s = pv.limit_slacks({**ok, key: ok[key] * bump}, L)
        assert s[name] < 0 and all(v == 0 for k, v in s.items() if k != name)


def _bad(mutate) -> str:
    d = copy.deepcopy(SMALL)
    mutate(d)
    with pytest.raises(ConfigError) as exc:
        pv.PidVsHinfConfig.from_dict(d)
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize("mutate, needle", [
    (lambda d: d["limits"].pop("damping_min"), "damping_min"),
    (lambda d: d["limits"].update(gm_min_db=-1.0), "gm_min_db"),
    (lambda d: d["limits"].update(pm_min_dg=45.0), "pm_min_dg"),
    (lambda d: d["scenarios"].update(keys=["fig99"]), "fig99"),
    (lambda d: d["hinf"].update(w1_hf=[0.5, 2.0]), "low-pass"),
    (lambda d: d["pid"].update(kp=[1.0]), "kp"),
    (lambda d: d["pid"].update(n_candidates=0), "n_candidates"),
    (lambda d: d["objective"].update(kind="max"), "max"),
    (lambda d: d.pop("limits"), "[limits]"),
])
def test_bad_config_is_one_line_config_error(mutate, needle):
    assert needle in _bad(mutate)


def test_load_config_default_and_missing(tmp_path):
    cfg = pv.load_config("experiments/configs/pid_vs_hinf.toml")
    assert cfg.hinf.n_candidates >= 200 and cfg.pid.n_candidates >= 200
    assert not cfg.scenarios.quick
    assert all(s.model == "nonlinear" for s in cfg.scenarios.build())
    with pytest.raises(ConfigError):
        pv.load_config(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[limits\n")
    with pytest.raises(ConfigError):
        pv.load_config(bad)


def test_cli_bad_config_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[limits]\npeak_u_max = 'x'\n")
    rc = cli_main(["pid-vs-hinf", "--config", str(bad), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc != 0
    assert err.count("\n") == 1 and "error" in err


def _toml(d: dict) -> str:
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return repr(float(v)) if isinstance(v, float) else str(v)
    out = []
    for table, body in d.items():
        out.append(f"[{table}]")
        out.extend(f"{k} = {val(v)}" for k, v in body.items())
    return "\n".join(out) + "\n"


def test_cli_small_run_json(tmp_path, capsys):
    cfg = tmp_path / "small.toml"
    cfg.write_text(_toml(SMALL))
    rc = cli_main(["pid-vs-hinf", "--config", str(cfg), "--out", str(tmp_path / "o"), "--workers", "1", "--json"])
    out = capsys.readouterr().out
    assert rc == 0
    data = json.loads(out)
    assert data["verdict"].startswith("Objective (geomean")
    assert set(data["searches"]) == {"hinf", "pid"}
    assert (tmp_path / "o" / "summary.md").is_file() and (tmp_path / "o" / "pid_vs_hinf.png").is_file()


def test_at_bounds_reports_parameters_on_their_range_limits(small_result):
    r = small_result
    p = r.hinf.best["params"]
    ranges = {k: (p[k], p[k] * 10.0) if k == "w2" else (p[k] / 10.0, p[k] * 10.0) for k in pv.HINF_PARAMS}
    assert dataclasses.replace(r.hinf, ranges=ranges).at_bounds() == {"w2": "low"}
    ranges["w1_dc"] = (p["w1_dc"] / 2.0, p["w1_dc"])
    assert dataclasses.replace(r.hinf, ranges=ranges).at_bounds() == {"w2": "low", "w1_dc": "high"}
