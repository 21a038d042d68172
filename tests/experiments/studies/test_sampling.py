"""The sampling study (experiments.studies.sampling): every returned controller verified independently, the
reduced configuration fast, the outputs generated from the result, one-line errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from experiments.simulation.closed_loop import warm_up
from experiments.studies.sampling import (
    DISCRETIZATIONS,
    SamplingConfig,
    design_case,
    evaluate_sampled,
    load_config,
    run_sampling_study,
    sampled_problem,
    write_sampling_study,
)
from hinf_lmi import (
    closed_loop,
    closed_loop_discrete,
    discretize_controller,
    generalized_plant,
    hinf_norm,
    hinf_norm_discrete,
)
from hinf_lmi.errors import ConfigError, InputError

#: The study's own acceptance slack (hinf_lmi's GAMMA_VERIFY_RTOL) plus the independent norm computation's
#: tolerance (1e-10 relative each): a controller "ok" in the study must meet its bound to this.
VERIFY_RTOL = 1e-6

SMALL = SamplingConfig(rate_min_hz=150.0, rate_max_hz=3000.0, n_rates=3, scenarios=("fig10_step_nonlinear",),
                       t_final=0.3, n_points=301)


@pytest.fixture(scope="module")
def study():
    warm_up()
    return run_sampling_study(SMALL)


def _balanced_norm(cl):
    """The discrete norm of the loop after a diagonal similarity (the same transfer function)."""
    import control
    import scipy.linalg

    A = np.asarray(cl.A, dtype=float)
    _, (sc, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)

    return hinf_norm_discrete(control.ss(A / sc[:, None] * sc[None, :], np.asarray(cl.B) / sc[:, None],
                                         np.asarray(cl.C) * sc[None, :], cl.D, cl.dt))[0]


    assert len(study.points) == 2 * 3 * 4 and set(study.designs) == {"paper", "physical"}


def test_every_sampled_controller_is_verified(study):
    for p in study.points:
        case = study.designs[p.design]
        _, _, gp = sampled_problem(case.G, case.weights, p.rate_hz)
        cl = closed_loop_discrete(gp.P, p.K, gp.nmeas, gp.ncon)
        rho = float(np.max(np.abs(np.linalg.eigvals(np.asarray(cl.A, dtype=float)))))
        assert p.bound == pytest.approx((1 + SMALL.gamma_loss) * case.gamma)
        if p.status == "ok":
            g = _balanced_norm(cl)
            assert rho < 1 and g <= p.bound * (1 + VERIFY_RTOL), (p.design, p.route, p.rate_hz)
            assert g == pytest.approx(p.gamma, rel=1e-6)
            if p.route == "direct":
                assert g <= p.diagnostics["gamma_b"] * (1 + VERIFY_RTOL)
        elif p.status == "unstable":
            assert rho >= 1
        elif p.status == "exceeds_bound":
            assert rho < 1
            assert p.gamma > p.bound or p.gamma > p.diagnostics.get("gamma_b", math.inf)
        else:
            assert p.status in ("unverified", "failed")


def test_lowest_rates_follow_the_points(study):
    for d, routes in study.lowest_rates.items():
        for route, rate in routes.items():
            pts = sorted((p for p in study.points if p.design == d and p.route == route), key=lambda p: p.rate_hz)
            if rate is None:
                assert pts[-1].status != "ok"
            else:
                assert all(p.status == "ok" for p in pts if p.rate_hz >= rate)
                below = [p for p in pts if p.rate_hz < rate]
                assert not below or below[-1].status != "ok"


def test_every_reduced_controller_is_verified(study):
    for name, table in study.reductions.items():
        case = study.designs[name]
        W = case.weights
        gp = generalized_plant(case.G, W["W1"], W["W2"], W["W3"])
        for r in table.rows:
            g = float(hinf_norm(closed_loop(gp.P, r.K_red, gp.nmeas, gp.ncon))[0])
            if r.status == "ok":
                assert g <= r.bound * (1 + VERIFY_RTOL)
            elif r.status == "exceeds_bound":
                assert g > r.bound
            else:
                assert r.status == "unstable" and not math.isfinite(g)
        assert table.rows[-1].order == case.order


def test_sampled_loop_runs_continuous_and_sampled(study):
    runs = {(r.controller, r.variant): r for r in study.runs}
    assert set(runs) == {("continuous", v) for v in ("continuous", "sampled_ideal", "sampled_adc", "sampled_delay",
                                                     "sampled_saturation", "sampled")} | {
        (c, v) for c in ("prewarp", "direct") for v in ("sampled_ideal", "sampled")}
    assert all(r.error is None for r in study.runs)
    for c in ("continuous", "prewarp", "direct"):
        assert runs[(c, "sampled")].metrics.peak_u <= SMALL.valve_limit * (1 + 1e-12)


#: A run of the study and the same simulate call made here: the same computation, bit for bit up to the order of
#: floating-point reductions (none differ here).
RERUN_RTOL = 1e-12


def test_discrete_controllers_run_at_their_own_rate(study):
    """The study's prewarp and direct runs are simulate() of discrete controllers (dt = 1/sim rate), whose metrics
    differ from the continuous design's sampled run (a different difference equation)."""
    from experiments.models.ehss import EHSSParams
    from experiments.simulation.closed_loop import simulate
    from experiments.studies.reproduction import scenarios
    from experiments.studies.sampling import sim_controllers

    ctrl = sim_controllers(study.designs["paper"], SMALL.sim_rate_hz, SMALL.direct_method)
    assert ctrl["prewarp"].dt == ctrl["direct"].dt == 1.0 / SMALL.sim_rate_hz
    s = next(x for x in scenarios() if x.key == "fig10_step_nonlinear")
    for name in ("prewarp", "direct"):
        run = next(r for r in study.runs if r.controller == name and r.variant == "sampled_ideal")
        res = simulate(EHSSParams.paper_calibrated(), ctrl[name], s.reference, SMALL.t_final,
                       disturbance=s.disturbance, n_points=SMALL.n_points)
        assert np.allclose(res.F, run.F, rtol=RERUN_RTOL, atol=RERUN_RTOL * np.max(np.abs(run.F)))
    tustin = next(r for r in study.runs if r.controller == "continuous" and r.variant == "sampled_ideal")
    direct = next(r for r in study.runs if r.controller == "direct" and r.variant == "sampled_ideal")
    assert direct.metrics.iae != tustin.metrics.iae


def test_written_outputs_come_from_the_result(study, tmp_path):
    paths = write_sampling_study(study, tmp_path)
    names = {p.name for p in paths}
    assert {"summary.md", "results.json", "gamma_pm_vs_rate.png", "sampled_loop.png"} <= names
    data = json.loads((tmp_path / "results.json").read_text())
    assert len(data["points"]) == len(study.points)
    md = (tmp_path / "summary.md").read_text()
    assert f"{study.designs['paper'].gamma:.4f}" in md
    assert f"LSB {SMALL.adc_lsb:.4g} N" in md and f"{SMALL.adc_bits}-bit ADC" in md
    for p in tmp_path.glob("*.png"):
        assert p.stat().st_size < 300_000


def test_rate_below_twice_the_crossover_is_one_line():
    cfg = SamplingConfig(designs=("paper",), rate_min_hz=1.0, rate_max_hz=100.0, n_rates=2, reduction=False,
                         simulate=False)
    with pytest.raises(InputError, match="below twice the crossover") as exc:
        run_sampling_study(cfg)
    assert "\n" not in str(exc.value)


def test_plant_and_controller_with_different_dt_is_one_line():
    case = design_case("paper")
    Gd, _, gp = sampled_problem(case.G, case.weights, 1000.0)
    Kd = discretize_controller(case.design.K, 2000.0, DISCRETIZATIONS[0], bandwidth=case.crossover)
    with pytest.raises(InputError, match="different sample times") as exc:
        evaluate_sampled("paper", "tustin", 1000.0, Gd, gp, Kd, case.gamma, 0.1)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("text, word", [
    ("[simulation]\nadc_bits = 0\n", "adc_bits"),
    ("[rates]\nmin_hz = -1.0\n", "rate_min_hz"),
    ("[simulation]\nbogus = 1\n", "bogus"),
    ("designs = [\"moon\"]\n", "designs"),
    ("[simulation]\nscenarios = [\"fig07_step_lti\"]\n", "scenarios"),
])
def test_bad_config_is_one_line(tmp_path, text, word):
    f = tmp_path / "c.toml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=word) as exc:
        load_config(f)
    assert "\n" not in str(exc.value)


def test_default_config_file_loads():
    from pathlib import Path

    cfg = load_config(Path(__file__).resolve().parents[3] / "experiments" / "configs" / "sampling.toml")
    assert cfg.n_rates == 15 and cfg.rates[0] == 100.0 and cfg.rates[-1] == pytest.approx(1e4)
    assert cfg.adc_bits == 16 and cfg.delay_samples == 1 and cfg.sim_rate_hz == 1000.0


#: The stored plant was written by json (round-trip floats) from the same code: only BLAS-level differences of the
#: matrix exponential (ZOH) between machines are allowed.
DATA_RTOL = 1e-12


def test_physical_plant_data_is_the_study_problem():
    """tests/data/physical_1931hz.json (the badly scaled plant of tests/hinf_lmi/test_discrete_scaling.py) is the
    sampling study's physical design at its 10th grid rate."""
    from pathlib import Path

    data = json.loads((Path(__file__).resolve().parents[2] / "data" / "physical_1931hz.json").read_text())
    rate = float(SamplingConfig().rates[9])
    assert rate == pytest.approx(data["rate_hz"], rel=1e-15)
    case = design_case("physical")
    _, _, gp = sampled_problem(case.G, case.weights, rate)
    assert (gp.nmeas, gp.ncon, float(gp.P.dt)) == (data["nmeas"], data["ncon"], data["dt"])
    for k in "ABCD":
        M = np.asarray(getattr(gp.P, k), dtype=float)
        assert np.allclose(M, np.array(data[k]), rtol=DATA_RTOL, atol=DATA_RTOL * np.max(np.abs(M)))


#: γ above the LMI optimum at which the contradicting controller is designed (within the bound's 1e-4 claim).
ABOVE_OPT = 1 + 2e-6


def test_riccati_lower_bound_is_not_contradicted_at_100hz():
    """On the physical design sampled at 100 Hz the Riccati conditions of the Tustin image are decided to fail at
    scattered γ above the optimum; the Riccati route's lower bound (0.6788711 before they were checked against the
    delivered controller's norm) must not exceed the norm of a verified LMI controller (0.678866)."""
    from hinf_lmi import hinfsyn_discrete

    case = design_case("physical")
    _, _, gp = sampled_problem(case.G, case.weights, 100.0)
    ric = hinfsyn_discrete(gp.P, gp.nmeas, gp.ncon, method="riccati")
    lmi = hinfsyn_discrete(gp.P, gp.nmeas, gp.ncon, method="lmi")
    tight = hinfsyn_discrete(gp.P, gp.nmeas, gp.ncon, method="lmi", gamma=lmi.gamma_opt * ABOVE_OPT)
    assert tight.status in ("ok", "gamma_gap") and tight.stable      # verified: stable, norm within its γ_b
    assert tight.gamma <= tight.gamma_b * (1 + VERIFY_RTOL)
    for d in (ric, lmi):
        assert d.gamma_lower <= tight.gamma * (1 + VERIFY_RTOL)
        assert (d.status == "ok") == (d.gamma_gap <= 1e-4)
    assert ric.gamma_opt == pytest.approx(lmi.gamma_opt, rel=1e-4)
