"""Tests of experiments.studies.lmi_vs_riccati: LMI and Riccati side by side, agreement statistics,
``hinf-lmi compare``."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from experiments.studies.lmi_vs_riccati import (
    METHODS,
    MethodResult,
    compare,
    load_problems,
    problem_from_dict,
    summarize,
)
from hinf_lmi.errors import InputError

REPO = Path(__file__).resolve().parents[3]

#: gamma_slycot is trusted as the optimum where SB10AD's own controller reaches it to this (reference README).
CONFIRMED_RTOL = 1e-5
#: Agreement of either method's gamma_opt with a confirmed gamma_slycot: the synthesis core's stated accuracy.
GAMMA_REF_RTOL = 1e-4
#: Summary statistics are recomputed here from the per-problem results: only float rounding separates them.
STAT_RTOL = 1e-12


#: A subset of the reference set that keeps this test fast: the paper's problem and cases of different
#: structure (no W3, W3 present, unstable-zero plant); the synthesis tests run the whole set.
SUBSET = ("paper", "case00", "case01", "case03")


@pytest.fixture(scope="module")
def reference_result(reference_problems):
    data = [d for d in reference_problems if d["name"] in SUBSET]
    assert [d["name"] for d in data] == list(SUBSET)
    return data, compare(data)


def test_compare_reference_set_side_by_side(reference_result):
    data, res = reference_result
    names = [d["name"] for d in data]
    assert [r.name for r in res.results] == [n for n in names for _ in METHODS]
    assert [r.method for r in res.results] == list(METHODS) * len(names)
    by = res.by_problem()
    # the paper problem is solved and verified by both routes, at gamma_opt = 4.9748 (paper, Eq. 11 + §4.3)
    for m in METHODS:
        assert by["paper"][m].status == "ok", by["paper"][m]
        assert abs(by["paper"][m].gamma_opt - 4.9748) <= 1e-4
    for d in data:
        ref = d["gamma_slycot"]
        confirmed = (d["gamma_slycot_achieved"] is not None
                     and abs(d["gamma_slycot_achieved"] - ref) <= CONFIRMED_RTOL * ref)
        for m in METHODS:
            r = by[d["name"]][m]
            if r.status != "ok":
                continue
            # a verified controller achieves its gamma, which is never below the optimum
            assert r.gamma >= r.gamma_opt * (1 - GAMMA_REF_RTOL)
            if confirmed:
                assert abs(r.gamma_opt - ref) <= GAMMA_REF_RTOL * ref, (d["name"], m, r.gamma_opt, ref)
            assert r.controller_order >= 1 and r.max_controller_pole > 0 and r.time_s > 0


def test_compare_summary_matches_results(reference_result):
    _, res = reference_result
    s = res.summary
    by = res.by_problem()
    both = [n for n, per in by.items() if all(per[m].status == "ok" for m in METHODS)]
    rel = np.array([abs(by[n]["lmi"].gamma_opt - by[n]["riccati"].gamma_opt) / by[n]["riccati"].gamma_opt
                    for n in both])
    assert s.n_problems == len(by) and s.n_both_ok == len(both)
    assert math.isclose(s.median_rel_gamma_opt_diff, float(np.median(rel)), rel_tol=STAT_RTOL, abs_tol=0)
    assert math.isclose(s.max_rel_gamma_opt_diff, float(rel.max()), rel_tol=STAT_RTOL, abs_tol=0)
    assert s.worst_problem == both[int(np.argmax(rel))]
    for m in METHODS:
        assert set(s.failures[m]) == {n for n, per in by.items() if per[m].status != "ok"}
        t = np.median([per[m].time_s for per in by.values()])
        assert math.isclose(s.median_time_s[m], float(t), rel_tol=STAT_RTOL)
    assert math.isclose(s.speed_ratio, s.median_time_s["riccati"] / s.median_time_s["lmi"], rel_tol=STAT_RTOL)


def _mr(name, method, status, g, t):
    return MethodResult(name, method, status, g, g * 1.001, 3, 10.0, t)


def test_summarize_counts_failures_and_ignores_them_in_agreement():
    results = [
        _mr("a", "lmi", "ok", 2.0, 0.001), _mr("a", "riccati", "ok", 2.002, 0.004),
        _mr("b", "lmi", "ok", 5.0, 0.003), _mr("b", "riccati", "unstable", 9.0, 0.006),
        _mr("c", "lmi", "error", math.nan, 0.002), _mr("c", "riccati", "ok", 1.0, 0.010),
        _mr("d", "lmi", "ok", 3.0, 0.002), _mr("d", "riccati", "ok", 3.0, 0.008),
    ]
    s = summarize(results)
    rel = [0.002 / 2.002, 0.0]
    assert s.n_problems == 4 and s.n_both_ok == 2
    assert math.isclose(s.median_rel_gamma_opt_diff, float(np.median(rel)), rel_tol=STAT_RTOL)
    assert math.isclose(s.max_rel_gamma_opt_diff, max(rel), rel_tol=STAT_RTOL)
    assert s.worst_problem == "a" and s.lmi_below_riccati == 1
    assert s.failures == {"lmi": ("c",), "riccati": ("b",)}
    assert math.isclose(s.speed_ratio, np.median([0.004, 0.006, 0.010, 0.008]) / np.median([0.001, 0.003, 0.002,
                                                                                              0.002]))
    # JSON-friendly: NaN and inf never reach json.dumps as bare tokens
    json.dumps(s.to_dict(), allow_nan=False)


def test_summarize_with_nothing_in_common_gives_nan():
    s = summarize([_mr("a", "lmi", "ok", 2.0, 0.001), _mr("a", "riccati", "infeasible", math.nan, 0.002)])
    assert s.n_both_ok == 0 and math.isnan(s.median_rel_gamma_opt_diff) and s.worst_problem == ""
    assert json.loads(json.dumps(s.to_dict(), allow_nan=False))["max_rel_gamma_opt_diff"] is None


def test_compare_records_a_failing_problem_and_goes_on():
    good = {"name": "good", "G": {"num": [1.0], "den": [1.0, 1.0]}, "W1": {"num": [1.0], "den": [1.0, 0.1]},
            "W2": {"num": [0.1], "den": [1.0]}, "W3": None}
    # W1 with a right-half-plane pole: the synthesis core rejects it with a typed error
    bad = dict(good, name="bad", W1={"num": [1.0], "den": [1.0, -1.0]})
    res = compare([good, bad])
    by = res.by_problem()
    for m in METHODS:
        assert by["good"][m].status == "ok"
        assert by["bad"][m].status == "error" and "W1" in by["bad"][m].error
    assert res.summary.failures == {"lmi": ("bad",), "riccati": ("bad",)}


@pytest.mark.parametrize(
    "data, fragment",
    [
        ({"name": "p", "W1": {"num": [1], "den": [1, 1]}}, "'G' is missing"),
        ({"name": "p", "G": {"num": [1], "den": [1, 1]}, "W1": {"num": [1]}}, "W1"),
        ({"name": "p", "G": {"num": [1], "den": [0, 1]}, "W1": {"num": [1], "den": [1, 1]}}, "leading"),
        ({"name": "p", "G": {"num": ["x"], "den": [1, 1]}, "W1": {"num": [1], "den": [1, 1]}}, "numbers"),
        ({"name": "p", "G": {"num": [1], "den": [1, float("nan")]}, "W1": {"num": [1], "den": [1, 1]}}, "finite"),
    ],
)
def test_bad_problem_names_the_field(data, fragment):
    with pytest.raises(InputError, match=fragment) as info:
        problem_from_dict(data)
    assert "'p'" in str(info.value)


def test_load_problems_errors(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        load_problems(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("[{\"name\": ")
    with pytest.raises(InputError, match="not valid JSON"):
        load_problems(bad)
    one = tmp_path / "one.json"
    one.write_text(json.dumps({"G": {"num": [1], "den": [1, 1]}, "W1": {"num": [1], "den": [1, 0.1]}}))
    (p,) = load_problems(one)
    assert p.name == "problem0" and p.W2 is None and p.W3 is None


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "experiments.cli", *args], check=False, capture_output=True, text=True,
                          cwd=REPO, timeout=300)


def test_cli_compare_json(tmp_path, reference_problems):
    data = reference_problems
    f = tmp_path / "two.json"
    f.write_text(json.dumps([data[0], data[1]]))
    proc = _cli("compare", "--problem", str(f), "--json")
    assert proc.returncode == 0, proc.stderr
    lines = [json.loads(x) for x in proc.stdout.splitlines()]
    assert [x.get("name") for x in lines[:2]] == [data[0]["name"], data[1]["name"]]
    for x in lines[:2]:
        for m in METHODS:
            assert set(x[m]) >= {"status", "gamma_opt", "gamma", "controller_order", "max_controller_pole", "time_s"}
    assert lines[0]["lmi"]["status"] == "ok"
    assert abs(lines[0]["lmi"]["gamma_opt"] - data[0]["gamma_slycot"]) <= GAMMA_REF_RTOL * data[0]["gamma_slycot"]
    assert lines[2]["summary"]["n_problems"] == 2


def test_cli_compare_bad_file_one_line(tmp_path):
    f = tmp_path / "bad.json"
    f.write_text("{not json")
    proc = _cli("compare", "--problem", str(f))
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "not valid JSON" in proc.stderr


def test_markdown_report_has_every_problem_and_the_findings(tmp_path):
    from experiments.cli import main

    f = tmp_path / "p.json"
    f.write_text(json.dumps([
        {"name": "paper", "G": {"num": [0.0119], "den": [1, 563.33, 1.809]},
         "W1": {"num": [0.09, 1], "den": [1, 0.2]}, "W2": {"num": [0.1], "den": [1]},
         "W3": {"num": [2.522], "den": [1, 0.23]}},
        {"name": "first", "G": {"num": [1], "den": [1, 1]}, "W1": {"num": [1, 2], "den": [1, 0.01]},
         "W2": {"num": [0.1], "den": [1]}, "W3": None}]))
    md = tmp_path / "cmp.md"
    assert main(["compare", "--problem", str(f), "--markdown", str(md)]) == 0
    text = md.read_text()
    assert "| paper | ok |" in text and "| first | ok |" in text
    assert "both methods verified" in text and "relative γ_opt difference" in text
