"""Tests of the paper reproduction (:mod:`experiments.studies.reproduction`) and of ``hinf-lmi reproduce --quick``.

The compute functions are checked against the numbers established for the seed paper's published design
(Eq. 11 plant, Sec. 4.4 weights), against the tuned design's spec (:class:`weights.tune.TuneSpec`) and against
the inconsistency evidence's own definitions; the smoke test checks that every output file is written.
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest

from experiments.models.ehss import EHSSParams
from experiments.models.paper import paper_plant
from experiments.simulation.closed_loop import simulate
from experiments.studies import reproduction as rp
from weights.tune import TuneSpec

#: The published problem's optimal gamma, both by LMI and by Riccati.
GAMMA_OPT_PAPER = 4.9748
#: Tolerance required of it (4 decimals; LMI bisection and SB10AD both converge far below that).
GAMMA_OPT_TOL = 1e-4
#: |S(0)| of the published design as established (0.995, three significant digits): a property of the
#: (near-)optimal controller, where W1(0)·S(0) = γ_opt binds.
S0_PAPER = 0.995
#: Allowed distance to it for a controller at 1.0001·γ_opt (half a unit in the third digit).
S0_TOL = 2e-3
#: The bound on the published loop gain ("never reaches 0.006"), for the near-optimal controller.
LOOP_GAIN_PAPER_MAX = 0.006
#: Backoff of the near-optimal controller the two numbers above are checked on.
NEAR_OPTIMAL_BACKOFF = 1.0001
#: The delivered controller (1.01·γ_opt) is not unique: it must still leave ≥ 98 % of a step as error and
#: keep the loop gain far below crossover.
S0_DELIVERED_MIN = 0.98
LOOP_GAIN_DELIVERED_MAX = 0.02
#: Relative slack on inequalities between verified norms (norm routine tol 1e-10 plus interior-point round-off).
NORM_REL_TOL = 1e-6
#: Linear-algebra tolerance for identities of the evidence numbers (pure floating-point arithmetic).
ALGEBRA_TOL = 1e-10
#: Step amplitude [N] for the tuned design's overshoot check, on Eq. 11 (linear: amplitude-independent).
STEP_N = 1.0


@pytest.fixture(scope="module")
def cases():
    c, _ = rp.design_cases()
    return c


def test_published_gamma_opt_lmi_and_riccati(cases):
    c = cases
    for name in ("published", "published_riccati"):
        d = c[name].design
        assert d.status == "ok", name
        assert abs(d.gamma_opt - GAMMA_OPT_PAPER) <= GAMMA_OPT_TOL, (name, d.gamma_opt)
        assert d.gamma >= d.gamma_opt * (1 - NORM_REL_TOL)


def test_published_design_barely_acts(cases):
    c = cases
    pub = c["published"]
    assert S0_DELIVERED_MIN <= pub.s0
    # the cost itself bounds |W1(0) S(0)| <= gamma (W1(0) = 5)
    w1_0 = abs(float(np.real(control.dcgain(pub.weights["W1"]))))
    assert pub.s0 <= pub.design.gamma / w1_0 * (1 + NORM_REL_TOL)
    assert pub.loop_gain_max < LOOP_GAIN_DELIVERED_MAX
    assert pub.margins.gain_crossovers == ()
    assert math.isinf(pub.margins.pm_deg)


@pytest.mark.parametrize("method", ["lmi", "riccati"])
def test_near_optimal_published_controller_matches_the_measured_numbers(method):
    """At 1.0001·γ_opt the published design has |S(0)| ≈ 0.995 and a loop gain below 0.006."""
    from hinf_lmi import mixsyn

    w = rp.published_weights()
    G = paper_plant()
    d = mixsyn(G, w["W1"], w["W2"], w["W3"], method=method, backoff=NEAR_OPTIMAL_BACKOFF)
    assert d.status == "ok"
    L = control.series(d.K, G)
    s0 = abs(float(np.real(control.dcgain(control.feedback(1, L)))))
    assert abs(s0 - S0_PAPER) <= S0_TOL
    omega = np.logspace(-5, 5, 4001)
    assert np.max(np.abs(L(1j * omega))) < LOOP_GAIN_PAPER_MAX


def test_tuned_design_meets_its_spec(cases):
    c = cases
    spec = TuneSpec()
    t = c["tuned"]
    assert t.design.status == "ok"
    assert t.design.gamma <= spec.gamma_max
    assert t.margins.gm_db >= spec.gm_min_db
    assert spec.pm_min_deg <= t.margins.pm_deg < 180.0
    assert t.s0 <= spec.s0_max
    assert t.ks_peak <= spec.ks_max
    res = simulate(paper_plant(), t.K, rp.Reference("step", STEP_N, 1.0), 5.0)
    assert res.metrics.overshoot / 100.0 <= spec.overshoot_max
    assert res.metrics.settling_time <= spec.settling_max


def test_pid_meets_its_tuning_target(cases):
    c = cases
    pid = c["pid"]
    tun = pid.tuning
    assert pid.margins.stable
    if tun.Td_series == 0.0:  # no phase lead needed: a PI, whose margin is at least the target
        assert pid.margins.pm_deg >= tun.phase_margin_target - PID_PM_TOL_DEG
    else:  # the derivative lead places the margin exactly
        assert abs(pid.margins.pm_deg - tun.phase_margin_target) <= PID_PM_TOL_DEG
    assert abs(pid.margins.wc_gain - tun.crossover_target) <= PID_WC_REL_TOL * tun.crossover_target
    assert pid.margins.gm_db >= PID_GM_MIN_DB
    if tun.limited_by == "u_max":
        assert tun.peak_u <= rp_u_budget(c) * (1 + PID_WC_REL_TOL)


def rp_u_budget(c):
    step = rp.Reference("step", rp.FORCE_AMPLITUDE, 1.0)
    return simulate(paper_plant(), c["tuned"].K, step, rp.PID_BUDGET_HORIZON, rtol=rp.LTI_RTOL).metrics.peak_u


#: tune_pid's default gain-margin floor [dB] (its crossover search keeps GM at least this).
PID_GM_MIN_DB = 6.0
#: PID phase-margin tolerance [deg]: the rule places the margin exactly; hinf_lmi.margins re-measures it
#: independently by root polishing, so only round-off separates them.
PID_PM_TOL_DEG = 1e-3
#: PID crossover relative tolerance (tune_pid's crossover bisection rtol is 1e-6).
PID_WC_REL_TOL = 1e-5


def test_inconsistency_evidence_is_consistent(cases):
    c = cases
    ev = rp.inconsistency_evidence(paper_plant(), c["published"])
    ah = EHSSParams.alleyne_hedrick()
    k = ev["constants"]
    assert k["alpha_ratio_physical_over_paper"] > 1e15  # nonphysical by many orders
    assert k["beta_ratio_paper_over_physical"] > 1e6
    assert math.isclose(k["implied_Vt_m3"] * rp.PAPER_ALPHA, 4 * ah.beta_e * ah.A, rel_tol=ALGEBRA_TOL)
    o = ev["output_matrix"]
    # y = x1 + x3 is essentially the pressure, i.e. F / A, not F
    assert math.isclose(o["true_force_N"], o["force_N"], rel_tol=1e-9)
    assert math.isclose(o["paper_y_over_force"], 1 / ah.A, rel_tol=1e-6)
    w = ev["weights"]
    assert math.isclose(w["S0_bound"], c["published"].design.gamma / 5.0, rel_tol=ALGEBRA_TOL)
    assert math.isclose(w["S0_bound_optimum"], c["published"].design.gamma_opt / 5.0, rel_tol=ALGEBRA_TOL)
    # the bound holds for the delivered controller (it did not with γ_opt: 0.9950 < 0.9961 measured)
    assert w["S0_measured"] <= w["S0_bound"]
    assert w["W3_hf_gain"] == 0.0 and not w["has_gain_crossover"]


def test_scenarios_cover_figures_7_to_14():
    keys = [s.key for s in rp.scenarios(quick=True) if s.figure]
    assert keys == ["fig07_step_lti", "fig08_sawtooth_lti", "fig09_sine_lti", "fig10_step_nonlinear",
                    "fig11_sawtooth_nonlinear", "fig12_sine_nonlinear", "fig13_square_disturbance",
                    "fig14_sine_disturbance"]
    for s in rp.scenarios(quick=True):
        assert (s.disturbance is not None) == ("disturbance" in s.key)
        assert (s.model == "lti") == s.key.endswith("_lti")


def test_quick_cli_writes_every_file(tmp_path, capsys):
    from experiments.cli import main
    from experiments.studies.reproduction_report import FIGURES

    out = tmp_path / "figs"
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.out.strip() == str(out / "REPORT.md")
    assert "simulated fig07_step_lti" in captured.err
    expected = ["REPORT.md", "metrics.json"] + [f"{f}.{e}" for f in FIGURES for e in ("png", "pdf")]
    data = json.loads((out / "metrics.json").read_text())
    if "tuned" not in data["controllers"]:
        expected = [e for e in expected if not e.startswith("sigma_tuned")]
    for name in expected:
        p = out / name
        assert p.is_file() and p.stat().st_size > 0, name
    report = (out / "REPORT.md").read_text()
    pub = data["controllers"]["published"]
    # numbers in the report are those of metrics.json
    assert f"{pub['gamma_opt']:.6f}" in report
    assert f"{pub['S0']:.4f}" in report
    assert data["quick"] is True
    for key in ("fig07_step_lti", "fig13_square_disturbance"):
        assert "published" in data["simulations"][key]["controllers"]
