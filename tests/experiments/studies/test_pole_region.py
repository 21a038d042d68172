"""Tests of the pole-region study (:mod:`experiments.studies.pole_region`) and of ``hinf-lmi pole-region``.

Every design of a reduced study is re-verified here from its controller, outside the synthesis: the closed-loop
poles by the region's membership test, the achieved H∞ norm by ``hinf_lmi.hinf_norm`` and the achieved H2 norm by
``hinf_lmi.h2norm`` of the closed loop formed here.
"""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest

from experiments.cli import main
from experiments.models.paper import paper_plant_tf, tuned_weights
from experiments.studies import pole_region as prs
from hinf_lmi import PoleRegion, closed_loop, generalized_plant, h2norm, hinf_norm
from hinf_lmi.errors import ConfigError, InputError

#: Relative slack of an achieved norm over its LMI bound (the synthesis' own acceptance bound, VERIFY_RTOL).
BOUND_RTOL = 1e-6
#: Relative slack of γ comparisons between nested problems: two separate interior-point solves (gap tolerance
#: 1e-8) with the region's design margin; a looser problem may come out this much above a tighter one.
GAMMA_ORDER_RTOL = 1e-6
#: Relative slack of the Pareto curve's monotonicity (ν bounds from separate solves, tolerance 1e-8 on ν²).
PARETO_RTOL = 1e-6
#: The reduced configuration: few Pareto points, two damping ratios, quick (4 s) simulations.
REDUCED = {"region": {"damping_series": [0.5, 0.9]}, "pareto": {"points": 4},
           "simulation": {"quick": True, "sampled_step": True}}


@pytest.fixture(scope="module")
def study():
    return prs.run_pole_region_study(prs.parse_config(REDUCED))


def _mixsyn_closed_loop(W3, K):
    w = tuned_weights()
    gp = generalized_plant(paper_plant_tf(), w["W1"], w["W2"], W3)
    return closed_loop(gp.P, K, gp.nmeas, gp.ncon)


def _designed(study):
    return [d for d in (*study.designs.values(), *study.tightening) if d.status != "infeasible"]


def test_every_design_verified_here(study):
    w3 = {"tuned": tuned_weights()["W3"]}
    for d in _designed(study):
        assert d.status == "ok", d.name
        cl = _mixsyn_closed_loop(w3.get(d.name, study.retuned_W3), d.K)
        poles = np.linalg.eigvals(np.asarray(cl.A))
        if d.region is not None:
            assert d.region.contains(poles) and d.poles_in_region, d.name
        assert np.all(poles.real < 0)
        g, _ = hinf_norm(cl)
        assert g <= d.gamma_bound * (1 + BOUND_RTOL), d.name
        assert d.gamma_opt <= d.gamma_bound * (1 + BOUND_RTOL)


def test_pareto_designs_verified_here(study):
    P = study.pareto_plant
    region = study.region if study.config.with_region else None
    assert len(study.pareto) == REDUCED["pareto"]["points"]
    for p in study.pareto:
        assert p.status == "ok", p.error
        cl = closed_loop(P, p.K, 1, 1)
        poles = np.linalg.eigvals(np.asarray(cl.A))
        assert region is None or region.contains(poles)
        A, B, C = (np.asarray(M) for M in (cl.A, cl.B, cl.C))
        g, _ = hinf_norm(control.ss(A, B[:, [0]], C[[0, 1, 2]], np.asarray(cl.D)[[0, 1, 2]][:, [0]]))
        nu = h2norm(control.ss(A, B[:, [0]], C[[3]], np.zeros((1, 1))))
        assert abs(float(np.asarray(cl.D)[3, 0])) == 0.0  # strictly proper controller: finite H2 norm
        assert g <= p.gamma_bound * (1 + BOUND_RTOL) and p.gamma_bound <= p.gamma_max * (1 + BOUND_RTOL)
        assert nu <= p.nu_bound * (1 + BOUND_RTOL)


def test_pareto_curve_monotone(study):
    """A larger γmax never gives a larger H2 bound (the feasible set only grows)."""
    g = [p.gamma_max for p in study.pareto]
    nu = [p.nu_bound for p in study.pareto]
    assert all(b > a for a, b in zip(g, g[1:]))
    assert all(b <= a * (1 + PARETO_RTOL) for a, b in zip(nu, nu[1:]))
    assert nu[-1] < nu[0]  # a trade-off, not a flat line


def test_region_costs_gamma(study):
    """γ with the region ≥ γ without; a tighter region (higher damping) never gives a lower γ."""
    d = study.designs
    assert d["retuned_region"].gamma_opt >= d["retuned"].gamma_opt * (1 - GAMMA_ORDER_RTOL)
    series = [t.gamma_opt for t in study.tightening]
    assert [t.region.damping for t in study.tightening] == [0.5, 0.9]
    assert all(b >= a * (1 - GAMMA_ORDER_RTOL) for a, b in zip(series, series[1:]))
    assert series[0] >= d["retuned"].gamma_opt * (1 - GAMMA_ORDER_RTOL)


def test_tuned_w3_incompatible_with_the_region(study):
    """The tuned W3 pole lies outside |s| < π·1000: infeasible, with the pole named; the re-tuned W3's pole sits
    at w3_pole_fraction·radius and its controller's fastest pole is inside the disk (the tuned one's is not)."""
    tr = study.designs["tuned_region"]
    assert tr.status == "infeasible" and "W3's pole -6418.9" in tr.error
    assert study.tuned_w3_pole > study.region.radius
    assert math.isclose(study.retuned_w3_pole, study.config.w3_pole_fraction * math.pi * 1000, rel_tol=1e-9)
    assert abs(study.designs["tuned"].fastest_controller_pole) > study.region.radius
    assert abs(study.designs["retuned_region"].fastest_controller_pole) < study.region.radius
    # below 2·fs, the Tustin image of the fastest controller pole stays on the positive real z-axis
    z = study.to_dict()["designs"]["retuned_region"]["fastest_controller_pole_tustin_z"]
    assert 0.0 < z["re"] < 1.0 and z["im"] == 0.0
    s = study.designs["retuned_region"].fastest_controller_pole
    assert math.isclose(z["re"], ((1 + s / 2000) / (1 - s / 2000)).real, rel_tol=1e-12)


def test_retuned_w3_keeps_dc_and_crossover():
    w3 = tuned_weights()["W3"]
    new = prs.retuned_w3(2000.0)
    assert math.isclose(float(np.real(control.dcgain(new))), float(np.real(control.dcgain(w3))), rel_tol=1e-12)
    from experiments.models.paper import TUNED_PARAMS as p
    wc = p["w3_ratio"] * p["w1_crossover"]
    assert math.isclose(abs(complex(new(1j * wc))), 1.0, rel_tol=1e-9)
    with pytest.raises(InputError, match="must lie above W3's crossover"):
        prs.retuned_w3(10.0)


def test_noise_plant_channels():
    """w → z4 is √S·T and w → y is S (e = w − F) for a controller closed around the plant."""
    G, W1, W3 = control.tf([2.0], [1, 3]), control.tf([1.0], [1, 0.1]), control.tf([2.0, 1.0], [1, 10])
    P = prs.noise_plant(G, W1, 0.5, W3, 4.0)
    K = control.ss(control.tf([3.0], [1, 5]))
    cl = closed_loop(P, K, 1, 1)
    T = control.feedback(G * K, 1)
    s = 2.0j
    assert np.isclose(complex(control.ss(cl.A, cl.B, cl.C[[3]], cl.D[[3]])(s)), 2.0 * complex(T(s)))
    assert np.isclose(complex(control.ss(cl.A, cl.B, cl.C[[1]], cl.D[[1]])(s)),
                      0.5 * complex((K / (1 + G * K))(s)))


def test_study_records_and_files(study, tmp_path):
    files = prs.write_pole_region_study(study, tmp_path / "out")
    names = {f.name for f in files}
    assert {"summary.md", "results.json"} | {f"{n}.png" for n in prs.FIGURES} == names
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    assert data["designs"]["tuned_region"]["status"] == "infeasible"
    assert data["designs"]["retuned_region"]["gamma_opt"] == study.designs["retuned_region"].gamma_opt
    md = (tmp_path / "out" / "summary.md").read_text()
    # numbers of the summary come from the result
    assert f"{study.designs['retuned_region'].gamma_opt:.6g}" in md
    assert f"{study.pareto[0].nu_bound:.5g}" in md
    for key in ("fig10_step_nonlinear", "fig12_sine_nonlinear", "step_sampled"):
        for c in prs.SIMULATED:
            assert study.simulations[(c, key)].result is not None, (c, key)
    with pytest.raises(InputError, match="is not a directory"):
        prs.write_pole_region_study(study, files[0])


@pytest.mark.parametrize("data, culprit", [
    ({"region": {"dampin": 0.7}}, "unknown key 'region.dampin'"),
    ({"regions": {}}, "unknown table [regions]"),
    ({"region": {"damping": 1.0}}, "region.damping = 1 must be < 1"),
    ({"pareto": {"points": 1}}, "pareto.points = 1 must be an integer in [2, 40]"),
    ({"pareto": {"gamma_factor_min": 5.0, "gamma_factor_max": 3.0}}, "must exceed pareto.gamma_factor_min"),
    ({"region": {"damping_series": [0.9, 0.5]}}, "must be non-decreasing"),
    ({"simulation": {"enabled": 1}}, "simulation.enabled = 1 must be true or false"),
    ({"weights": {"w3_pole_fraction": 1.0}}, "weights.w3_pole_fraction = 1 must be < 1"),
])
def test_bad_config_one_line(data, culprit):
    with pytest.raises(ConfigError) as exc:
        prs.parse_config(data)
    assert culprit in str(exc.value) and "\n" not in str(exc.value)


def test_config_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        prs.load_config(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[region\n")
    with pytest.raises(ConfigError, match="is not valid TOML"):
        prs.load_config(bad)
    default = prs.load_config("experiments/configs/pole_region.toml")
    assert default == prs.PoleRegionConfig()  # the file states the defaults
    assert default.region == PoleRegion(damping=0.7, radius=math.pi * 1000)


def test_cli_bad_config_one_line(tmp_path, capsys):
    bad = tmp_path / "c.toml"
    bad.write_text("[pareto]\npoints = 'many'\n")
    assert main(["pole-region", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("hinf-lmi pole-region: error:") and "pareto.points" in err[0]


def test_cli_json(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[region]\ndamping_series = [0.7]\n[pareto]\npoints = 2\n[simulation]\nenabled = false\n")
    assert main(["pole-region", "--config", str(cfg), "--out", str(tmp_path / "o"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [p["status"] for p in out["pareto"]["points"]] == ["ok", "ok"] and out["simulations"] == {}
    assert (tmp_path / "o" / "pareto.png").is_file() and not (tmp_path / "o" / "step_nonlinear.png").exists()
