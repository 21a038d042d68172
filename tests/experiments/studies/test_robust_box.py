"""Tests of experiments.studies.robust_box (the EHSS family over the (βe, Ctm) box and the robust study) and of
hinf_lmi.robust's certificates and synthesis on it.

Soundness is tested against an independent lower bound: the closed-loop H∞ norm (hinf_lmi.hinf_norm) on a grid
of the box; a certificate below it would be wrong.  The study and the ``hinf-lmi robust`` command run once (a
module fixture on a small configuration) and the synthesis, certificate and report tests share that run.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import control
import numpy as np
import pytest

import hinf_lmi
from experiments.models.ehss import EHSSParams, linearize, operating_point
from experiments.studies.robust_box import (
    EHSSFamily,
    box_grid,
    ehss_family,
    load_robust_config,
    parse_robust_config,
    run_robust_study,
    write_robust_report,
)
from hinf_lmi.errors import ConfigError, InputError
from hinf_lmi.robust import AffinePlantFamily, certify, grid_worst_case

#: The linearization is affine in θ = (βe, βe·Ctm): the fitted affine model must reproduce it to rounding
#: (products of a few floating-point numbers), far below this.
AFFINE_RTOL = 1e-12
#: A one-point box has γ_wc = the H∞ norm there; the certificate may exceed it by the solver's accuracy (about
#: 1e-5 relative here) and the re-check's rounding margins.
ONE_POINT_RTOL = 1e-4
#: hinf_norm's returned value is attained and within 1 + 2·1e-10 below the norm: a certified bound may not be below
#: the grid value by more than this.
NORM_RTOL = 1e-9
#: Two realisations of the same generalized plant agree in frequency response to rounding (the plant entries span
#: 1e-14 .. 1e13 before scaling).
FRESP_RTOL = 1e-8
#: The default box of the study.
BOX = ((0.2e9, 2.0e9), (1e-14, 1e-12))
#: Size of the soundness grid (per axis, log-spaced, corners included).
DENSE_N = 50
#: The published PNGs stay small (dpi <= 100).
MAX_PNG_BYTES = 300_000
#: The study's configuration file.
CONFIG = Path(__file__).resolve().parents[3] / "experiments" / "configs" / "robust_box.toml"


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)) if b.size else 0.0


@pytest.fixture(scope="module")
def ehss() -> EHSSFamily:
    return ehss_family(*BOX)


# ------------------------------------------------------------------------------------------- the affine claim
@pytest.mark.parametrize("params, force", [
    (EHSSParams.paper_calibrated(), 0.0),
    (EHSSParams.paper_calibrated(), 1500.0),
    (EHSSParams.alleyne_hedrick(), 0.0),
    (EHSSParams.alleyne_hedrick(), 1500.0),
])
def test_linearization_is_affine_in_theta(params: EHSSParams, force: float) -> None:
    """linearize() at random (βe, Ctm) of the box equals an affine function of (βe, βe·Ctm), for the rigid and
    the mass load, at zero and at a nonzero force."""
    (b0, b1), (c0, c1) = BOX

    def G(theta: np.ndarray) -> control.StateSpace:
        p = dataclasses.replace(params, beta_e=float(theta[0]), Ctm=float(theta[1] / theta[0]))
        return linearize(p, *operating_point(p, force))

    verts = np.array([[b0, b0 * c0], [b0, b0 * c1], [b1, b1 * c0], [b1, b1 * c1]])
    fam = AffinePlantFamily.fit(G, verts)
    rng = np.random.default_rng(0)
    for _ in range(25):
        b, c = rng.uniform(b0, b1), rng.uniform(c0, c1)
        p = dataclasses.replace(params, beta_e=b, Ctm=c)
        lin = linearize(p, *operating_point(p, force))
        aff = fam.matrices([b, b * c])
        for M, ref in zip(aff, (lin.A, lin.B, lin.C, lin.D)):
            assert _rel(M, np.asarray(ref)) <= AFFINE_RTOL
    # B, C, D do not depend on θ
    for coef in fam.coefficients:
        assert np.all(np.asarray(coef.B) == 0) and np.all(np.asarray(coef.C) == 0)


def test_generalized_plant_is_affine_in_theta(ehss: EHSSFamily) -> None:
    """With fixed weights the mixed-sensitivity generalized plant of linearize() is affine in θ as well."""
    (b0, b1), (c0, c1) = BOX
    rng = np.random.default_rng(2)
    for _ in range(25):
        b, c = rng.uniform(b0, b1), rng.uniform(c0, c1)
        P = ehss.generalized(b, c)
        for M, ref in zip(ehss.family.matrices(EHSSFamily.theta(b, c)), (P.A, P.B, P.C, P.D)):
            assert _rel(M, np.asarray(ref)) <= AFFINE_RTOL


def test_box_image_is_the_corner_quadrilateral(ehss: EHSSFamily) -> None:
    """Box points map into the convex hull of the 4 corner images, and points of that hull have preimages in the box."""
    (b0, b1), (c0, c1) = BOX
    rng = np.random.default_rng(1)
    pts = EHSSFamily.theta(rng.uniform(b0, b1, 40), rng.uniform(c0, c1, 40))
    assert ehss.family.contains(pts).all()
    lam = rng.dirichlet(np.ones(4), 40)
    hull_pts = lam @ ehss.family.vertices
    beta, ctm = hull_pts[:, 0], hull_pts[:, 1] / hull_pts[:, 0]
    assert np.all((beta >= b0 * (1 - 1e-12)) & (beta <= b1 * (1 + 1e-12)))
    assert np.all((ctm >= c0 * (1 - 1e-12)) & (ctm <= c1 * (1 + 1e-12)))
    # a point outside the quadrilateral (inside its bounding box) is not contained
    assert not ehss.family.contains([[b0, b1 * c1]]).any()


def test_generalized_plant_matches_hinf_lmi(ehss: EHSSFamily) -> None:
    """The family's generalized plant has the frequency response of hinf_lmi.generalized_plant on the same G."""
    w = ehss.weights
    for b, c in ((0.3e9, 2e-14), (1.5e9, 7e-13)):
        P = ehss.family.at(EHSSFamily.theta(b, c))
        ref = hinf_lmi.generalized_plant(ehss.plant(b, c), w["W1"], w["W2"], w["W3"]).P
        for om in (1e-3, 1.0, 30.0, 1e3):
            h1 = np.asarray(P(1j * om))
            h2 = np.asarray(ref(1j * om))
            assert np.max(np.abs(h1 - h2)) <= FRESP_RTOL * np.max(np.abs(h2))


# ---------------------------------------------------------------------------------------------------- soundness
@pytest.mark.slow
def test_certificates_bound_the_dense_grid(ehss: EHSSFamily) -> None:
    """For ten controllers that stabilise the box, every certificate issued (LMIs checked at the vertices only) is
    >= the closed-loop norm on the 50 × 50 grid (corners included)."""
    from tests.benchmarks.bench_robust import SOUNDNESS_DESIGNS

    _, _, pts = box_grid(ehss, DENSE_N)
    assert pts.shape[0] == DENSE_N * DENSE_N
    certified = {"quadratic": 0, "polytopic": 0}
    stabilising = 0
    for (b, c), backoff in SOUNDNESS_DESIGNS:
        K = hinf_lmi.hinfsyn(ehss.generalized(b, c), 1, 1, method="riccati", backoff=backoff).K
        ev = grid_worst_case(K, ehss.family, 1, 1, pts)
        if not np.isfinite(ev.worst):
            continue
        stabilising += 1
        for method in ("quadratic", "polytopic"):
            cert = certify(K, ehss.family, 1, 1, method=method, grid=ehss.family.vertices[:0])
            if cert.certified:
                certified[method] += 1
                assert cert.gamma_wc >= ev.worst * (1 - NORM_RTOL), (method, cert.gamma_wc, ev.worst)
            else:
                assert cert.status in ("infeasible", "solver_failed", "unverified")
    # not vacuous: measured 10 of 10 stabilising, 7 polytopic and 2 quadratic certificates (Clarabel fails on the
    # quadratic LMIs of designs at the stiff leaky corner, which are infeasible or nearly so)
    assert stabilising == 10 and certified["polytopic"] >= 6 and certified["quadratic"] >= 1, certified


@pytest.mark.parametrize("point, backoff", [
    ((0.2e9, 1e-12), 1.01),
    ((1e9, 1e-13), 1.5),
    # near-optimal loops: the solver's Lyapunov matrices alone certify 1.7e-4 above the norm at backoff 1.01;
    # blended with the BRL Riccati solution (robust._polish), 6.9e-6 at 1.01 and 2.7e-5 at 1.001 (measured)
    ((1e9, 1e-13), 1.01),
    ((1e9, 1e-13), 1.001),
])
def test_one_point_box_equals_the_norm(point, backoff) -> None:
    one = ehss_family((1e9, 1e9), (1e-13, 1e-13))
    assert one.family.vertices.shape == (1, 2)
    P = one.family.vertices_plants()[0]
    K = hinf_lmi.hinfsyn(one.generalized(*point), 1, 1, method="riccati", backoff=backoff).K
    norm = hinf_lmi.hinf_norm(hinf_lmi.closed_loop(P, K, 1, 1))[0]
    for method in ("quadratic", "polytopic", "pdlf"):
        cert = certify(K, one.family, 1, 1, method=method)
        assert cert.certified, cert.message
        assert norm * (1 - NORM_RTOL) <= cert.gamma_wc <= norm * (1 + ONE_POINT_RTOL), (method, cert.gamma_wc)


# ------------------------------------------------------------------------------------- the study and the command
#: A small configuration of the study: every stage runs, on coarse grids (the default one is the benchmark's).
SMALL_CONFIG = """
[grid]
grid_n = 10
map_n = 4
lb_n = 2
[certificate]
pieces_n = 2
refine_n = 1
[synthesis]
iterations = 1
maxfev = 30
[simulation]
t_final = 0.05
[tune]
scale = [0.15, 8.0]
steps = 0
shapes = 0
iterations = 1
maxfev = 20
pieces_n = 1
margin_n = 3
t_final = 0.3
settling_max = 0.3
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """One run of ``hinf-lmi robust`` on SMALL_CONFIG: (RobustStudy, exit status, stdout, stderr, out dir)."""
    import contextlib
    import io

    from experiments.cli import main
    from experiments.studies import robust_box

    d = tmp_path_factory.mktemp("robust")
    cfg = d / "small.toml"
    cfg.write_text(SMALL_CONFIG)
    seen = []
    run = robust_box.study_from_config
    out, err = io.StringIO(), io.StringIO()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(robust_box, "study_from_config",
                   lambda c, progress=None, tune=None: seen.append(run(c, progress, tune=tune)) or seen[-1])
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = main(["robust", "--config", str(cfg), "--out", str(d / "out"), "--json", "--tune"])
    return seen[0] if seen else None, status, out.getvalue(), err.getvalue(), d / "out"


@pytest.mark.slow
def test_command_writes_the_report(study) -> None:
    r, status, out, err, d = study
    assert status == 0, err
    line = json.loads(out.strip().splitlines()[-1])
    assert line["gamma_wc"] == r.gamma_wc and line["lower_bound"] == r.robust.lower_bound
    for name in ("certificate.json", "controller.json", "heatmaps.png", "steps.png", "summary.md"):
        assert (d / name).is_file(), name
    for name in ("heatmaps.png", "steps.png"):
        assert (d / name).stat().st_size < MAX_PNG_BYTES
    rec = json.loads((d / "certificate.json").read_text())
    assert rec["robust"]["gamma_wc"] == r.gamma_wc
    assert rec["robust"]["lower_bound"] == r.robust.lower_bound
    assert set(rec["nominal"]["certificates"]) == {"quadratic", "pdlf", "polytopic", "polytopic_union"}
    assert rec["robust"]["certificates"]["pdlf"]["lyapunov"].startswith("affine parameter-dependent")
    assert rec["widened"]["lower_bound"] == r.widened["lower_bound"]
    K = json.loads((d / "controller.json").read_text())["robust"]
    assert np.array_equal(np.array(K["A"]), np.asarray(r.robust.K.A))
    text = (d / "summary.md").read_text()
    assert "## Is it robust?" in text
    for x in (r.gamma_wc, r.robust.lower_bound, r.widened["lower_bound"], r.worst_corner_grid_worst):
        assert f"{x:.4g}" in text
    assert f"{r.gamma_wc / r.robust.lower_bound:.3f}" in text


@pytest.mark.slow
def test_study_synthesis_is_certified_and_monotone(study, ehss: EHSSFamily) -> None:
    r = study[0]
    rd = r.robust
    assert rd.ok and r.robust_refined.certified
    assert all(a >= b for a, b in zip(rd.history, rd.history[1:]))
    assert rd.gamma_wc <= rd.history[0]
    _, _, pts = box_grid(ehss, 15)
    ev = grid_worst_case(rd.K, ehss.family, 1, 1, pts)
    assert r.gamma_wc >= ev.worst * (1 - NORM_RTOL)
    assert rd.lower_bound <= ev.worst * (1 + 1e-6)   # no controller beats a per-point optimum
    assert rd.ratio == pytest.approx(rd.gamma_wc / rd.lower_bound)
    # the widened box is harder for every controller
    assert r.widened["lower_bound"] >= rd.lower_bound
    assert r.widened["robust_grid_worst"] >= r.widened["lower_bound"] * (1 - NORM_RTOL)


@pytest.mark.slow
def test_study_pdlf_and_union_bound_the_grid(study) -> None:
    c = study[0].nominal_certificates
    assert c["pdlf"].certified and c["pdlf"].certified_set.startswith("bounding box")
    assert c["pdlf"].gamma_wc >= c["pdlf"].grid_worst * (1 - NORM_RTOL)
    assert c["polytopic_union"].certified
    assert c["polytopic_union"].gamma_wc >= c["pdlf"].grid_worst * (1 - NORM_RTOL)
    assert c["polytopic_union"].gamma_wc <= c["polytopic"].gamma_wc * (1 + NORM_RTOL)


@pytest.mark.slow
def test_study_steps_at_the_corners(study) -> None:
    r = study[0]
    assert len(r.steps) == 8    # 2 controllers x 4 corners
    for (name, (b, c)), res in r.steps.items():
        assert name in ("nominal", "robust") and b in r.ehss.beta_range and c in r.ehss.ctm_range
        if not isinstance(res, str):
            assert res.t[-1] == pytest.approx(0.05) and np.all(np.isfinite(res.F))


# ---------------------------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("beta, ctm", [((2e9, 0.2e9), (1e-14, 1e-12)), ((0.2e9, 2e9), (1e-12, 1e-14)),
                                       ((-1.0, 2e9), (1e-14, 1e-12)), ((0.2e9, 2e9), (-1e-14, 1e-12)),
                                       ((0.2e9,), (1e-14, 1e-12))])
def test_ehss_family_rejects_bad_boxes(beta, ctm) -> None:
    with pytest.raises(InputError):
        ehss_family(beta, ctm)


def test_config_file_defaults() -> None:
    cfg = load_robust_config(CONFIG)
    assert cfg == parse_robust_config({}) and cfg.source.endswith("robust_box.toml")
    assert (cfg.beta_range, cfg.ctm_range) == BOX
    assert (cfg.grid_n, cfg.pieces_n, cfg.refine_n, cfg.widened_ctm_max) == (50, 2, 4, 1e-11)


@pytest.mark.parametrize("data, match", [
    ({"boxx": {}}, "unknown section"),
    ({"box": {"beta": [1e9, 2e9]}}, "unknown key 'beta'"),
    ({"box": {"beta_e": [2e9, 0.2e9]}}, "box.beta_e .* inverted"),
    ({"box": {"ctm": [1e-12, 1e-14]}}, "box.ctm .* inverted"),
    ({"box": {"beta_e": []}}, "box.beta_e .* empty"),
    ({"box": {"beta_e": [0.0, 1e9]}}, "box.beta_e starts at 0"),
    ({"box": {"ctm": [1e-14, "1e-12"]}}, r"box.ctm\[1\] must be a finite number"),
    ({"grid": {"grid_n": 0}}, "grid.grid_n must be an integer"),
    ({"grid": {"map_n": 2.5}}, "grid.map_n must be an integer"),
    ({"synthesis": {"iterations": True}}, "synthesis.iterations"),
    ({"plant": {"base": "rigid"}}, "plant.base"),
    ({"design": {"weights": "best"}}, "design.weights"),
    ({"design": {"weights": {"W2": 0.1}}}, "W1 is required"),
    ({"simulation": {"t_final": -1.0}}, "simulation.t_final"),
    ({"widened": {"ctm_max": 1e-13}}, "widened.ctm_max"),
    ({"tune": {"enabled": 1}}, "tune.enabled must be true or false"),
    ({"tune": {"scale": [2.0, 1.0]}}, "tune.scale .* inverted"),
    ({"tune": {"steps": 11}}, "tune.steps must be an integer"),
    ({"tune": {"w2_scale": 0.0}}, "tune.w2_scale must be > 0"),
    ({"tune": {"settling_max": 3.0}}, "tune.settling_max .* exceeds tune.t_final"),
    ({"tune": {"maxfev": 0}}, "tune.maxfev must be an integer"),
    ({"tune": {"speed": 1}}, r"\[tune\] unknown key 'speed'"),
    ({"tune": {"prefilter": 1}}, "tune.prefilter must be true or false"),
    ({"tune": {"shapes": -1}}, r"tune.shapes must be an integer in \[0, 40\]"),
    ({"tune": {"w3_scale": 0.0}}, "tune.w3_scale must be > 0"),
    ({"tune": {"prefilter_leads": [1.0]}}, r"tune.prefilter_leads must lie in \[0, 1\)"),
    ({"tune": {"prefilter_leads": []}}, "tune.prefilter_leads must be a non-empty list"),
    ({"tune": {"prefilter_tau": [1.0, 0.1]}}, "tune.prefilter_tau .* inverted"),
])
def test_config_rejects_bad_keys_and_values(data, match) -> None:
    with pytest.raises(ConfigError, match=match) as exc:
        parse_robust_config(data)
    assert "\n" not in str(exc.value)


def test_config_file_errors(tmp_path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        load_robust_config(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[box\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_robust_config(bad)


def test_command_reports_a_bad_config_in_one_line(tmp_path, capsys) -> None:
    from experiments.cli import main

    cfg = tmp_path / "inverted.toml"
    cfg.write_text("[box]\nbeta_e = [2e9, 0.2e9]\n")
    assert main(["robust", "--config", str(cfg), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "inverted" in err and "box.beta_e" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("beta, ctm, match", [((2e9, 0.2e9), (1e-14, 1e-12), "empty"), ((), (1e-14, 1e-12), "pairs"),
                                              ((0.2e9, 2e9), (1e-12, 1e-14), "empty")])
def test_study_rejects_an_empty_or_inverted_box(beta, ctm, match) -> None:
    with pytest.raises(InputError, match=match) as exc:
        run_robust_study(beta, ctm)
    assert "\n" not in str(exc.value)


def test_family_with_the_wrong_vertex_count_is_rejected(ehss: EHSSFamily) -> None:
    fam = ehss.family
    three = AffinePlantFamily(fam.nominal, fam.coefficients, fam.vertices[:3], names=fam.names)
    with pytest.raises(InputError, match="3 vertices for 2 parameters.*needs 4 vertices") as exc:
        dataclasses.replace(ehss, family=three)
    assert "\n" not in str(exc.value)
    # the parameters of the family must match the box's vertex coordinates as well
    with pytest.raises(InputError, match="coordinates"):
        AffinePlantFamily(fam.nominal, fam.coefficients[:1], fam.vertices)


def test_write_robust_report_rejects_other_objects(tmp_path) -> None:
    with pytest.raises(InputError, match="RobustStudy"):
        write_robust_report({"gamma": 1.0}, tmp_path)




# --------------------------------------------------------------------------------------- robust weight tuning
@pytest.mark.slow
def test_tuning_rejects_by_the_bound_then_synthesises(study) -> None:
    """SMALL_CONFIG's [tune]: the upper end (s = 8) is refused by LB alone, the lower end (s = 0.15) is synthesised
    and certified; every number of the result is checked against an independent evaluation."""
    t = study[0].tuning
    assert t is not None and len(t.candidates) == 2
    up, lo = t.candidates
    assert up["scale"] == 8.0 and up["lower_bound"] > 1.0 and up["certificate_status"] == "not attempted"
    assert up["reasons"][0].startswith("LB = ") and not up["robust_ok"] and up["gamma_wc"] == np.inf
    assert lo["scale"] == 0.15 and t.scale == 0.15 and np.isfinite(t.gamma_wc)
    # the certificate bounds the closed-loop norm on a grid of the candidate's own family
    ef = ehss_family(*BOX, weights=t.weights)
    _, _, pts = box_grid(ef, 6)
    ev = grid_worst_case(t.K, ef.family, 1, 1, pts)
    assert t.gamma_wc >= ev.worst * (1 - NORM_RTOL)
    assert t.lower_bound <= ev.worst * (1 + 1e-6)
    # the weights are the tuned ones in the configured shape, W1's crossover scaled and W3's kept (w3_fixed)
    tuned = parse_robust_config({}).tune
    assert t.w1_crossover == pytest.approx(0.15 * 14.52) and t.params["w3_ratio"] * t.w1_crossover == pytest.approx(
        8.511 * 14.52 * tuned.w3_scale)
    assert t.params["w2"] == pytest.approx(6.523e-07 * tuned.w2_scale)
    assert t.params["w1_hf"] == pytest.approx(0.5456 * tuned.w1_hf_scale)
    assert t.shape == {"w2_scale": tuned.w2_scale, "w1_hf_scale": tuned.w1_hf_scale, "w3_scale": tuned.w3_scale}
    # margins: the reported minima are attained on the 3 x 3 grid, and a reason is given iff a limit is missed
    bv, cv, _ = box_grid(ef, 3)
    pms = [hinf_lmi.margins(ef.plant(b, c), t.K, disk=False).pm_deg for b in bv for c in cv]
    assert min(pms) == pytest.approx(t.pm_min_deg)
    assert (t.pm_min_deg < 45.0) == any("min PM" in r for r in lo["reasons"])
    assert (t.gamma_wc > 1.0) == any("certified γ_wc" in r for r in lo["reasons"])
    # the steps: four corners and the centre; an overshoot above 5 % is a reason
    assert len(t.steps) == 5 and {(s["beta_e"], s["Ctm"]) for s in t.steps[:4]} == {
        (b, c) for b in BOX[0] for c in BOX[1]}
    over = [s for s in t.steps if "error" not in s and s["overshoot"] > 5.0]
    assert bool(over) == any(r.startswith("overshoot") for r in lo["reasons"])
    assert t.feasible == (not lo["reasons"])
    if not t.feasible:
        assert "no candidate" in t.message
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.scale = 1.0


@pytest.mark.slow
def test_tuning_is_in_the_outputs(study) -> None:
    r, status, out, err, d = study
    t = r.tuning
    line = json.loads(out.strip().splitlines()[-1])
    assert line["tuning"]["gamma_wc"] == t.gamma_wc and line["tuning"]["feasible"] == t.feasible
    rec = json.loads((d / "certificate.json").read_text())["tuning"]
    assert rec["scale"] == t.scale and len(rec["candidates"]) == 2 and rec["settings"]["steps"] == 0
    assert rec["pm_min_deg"] == t.pm_min_deg and len(rec["steps"]) == 5
    K = json.loads((d / "controller.json").read_text())["robust_tuned"]
    assert np.array_equal(np.array(K["A"]), np.asarray(t.K.A))
    text = (d / "summary.md").read_text()
    section = text.split("## Is it robust?")[1].split("## Certificates")[0]
    assert "**Robust weight tuning**" in section
    for x in (t.gamma_wc, t.w1_crossover, t.lower_bound):
        assert f"{x:.4g}" in section
    assert f"{t.pm_min_deg:.3g}" in section and f"{t.gm_min_db:.3g}" in section


#: Overshoot limit of the default step spec, in percent.
OVERSHOOT_MAX_PCT = 5.0


def test_prefilter_removes_the_overshoot_of_a_type_two_loop() -> None:
    """A design at the worst corner with the robust tuning's weights at s = 0.3873 overshoots a plain step by ~29 % at
    the soft, tight corner (measured); the prefilter found meets the whole step spec at the corners and the centre,
    re-simulated here independently, and it is the smallest τ of its lead that meets the overshoot (bisection)."""
    from experiments.models.paper import tuned_params
    from experiments.simulation.closed_loop import Reference, simulate
    from experiments.studies.robust_box import RobustTuneConfig, prefilter_search
    from weights import scale_bandwidth
    from weights.tune import build_weights
    base = tuned_params()
    w = build_weights(scale_bandwidth(dict(base, w2=float(base["w2"]) * 0.2), 0.3873))
    ef = ehss_family(*BOX, weights=w)
    K = hinf_lmi.hinfsyn(ef.generalized(BOX[0][0], BOX[1][1]), 1, 1, method="riccati").K
    cfg = RobustTuneConfig()
    corners = [(b, c) for b in BOX[0] for c in BOX[1]] + [(float(np.sqrt(BOX[0][0] * BOX[0][1])),
                                                           float(np.sqrt(BOX[1][0] * BOX[1][1])))]

    def steps(ref):
        return [simulate(dataclasses.replace(ef.params, beta_e=b, Ctm=c), K, ref, cfg.t_final).metrics
                for b, c in corners]

    plain = steps(Reference("step", 1000.0))
    assert max(m.overshoot for m in plain) > 20.0
    pf, tried = prefilter_search(ef, K, cfg, 1000.0)
    assert pf is not None and 0.0 <= pf["lead"] < 1.0 and cfg.prefilter_tau[0] <= pf["tau"] <= cfg.prefilter_tau[1]
    filtered = steps(Reference("filtered_step", 1000.0, period=pf["tau"], lead=pf["lead"]))
    assert all(m.overshoot <= OVERSHOOT_MAX_PCT and m.settling_time <= cfg.settling_max
               and abs(m.steady_state_error) <= cfg.sse_max * 1000.0 for m in filtered)
    assert [m.overshoot for m in filtered] == [s_["overshoot"] for s_ in pf["steps"]]
    faster = steps(Reference("filtered_step", 1000.0, period=0.8 * pf["tau"], lead=pf["lead"]))
    assert max(m.overshoot for m in faster) > OVERSHOOT_MAX_PCT
    assert any(t_[4] for t_ in tried) and all(len(t_) == 5 for t_ in tried)


@pytest.mark.slow
def test_shape_screen_picks_by_the_stated_rule() -> None:
    """The screen evaluates the configured shape and ``shapes`` seeded draws from SHAPE_RANGES at the middle scale,
    and the bisection runs on the rule's pick (the feasible shape of lowest γ_wc, else the robust one of lowest
    γ_wc, else the configured one) — checked on a cheap configuration."""
    from experiments.models.paper import tuned_params
    from experiments.studies.robust_box import SHAPE_RANGES, RobustTuneConfig, robust_tune
    cfg = RobustTuneConfig(scale=(0.15, 0.3), steps=0, iterations=1, maxfev=20, pieces_n=1, margin_n=3,
                           t_final=0.3, settling_max=0.3, shapes=2, shape_seed=3, w2_scale=0.2, w1_hf_scale=1.0,
                           w3_scale=1.0)
    t = robust_tune(config=cfg, lb_n=2, refine_n=1)
    assert len(t.screen) == 3
    first = t.screen[0]
    assert (first["w2_scale"], first["w1_hf_scale"], first["w3_scale"]) == (0.2, 1.0, 1.0)
    rng = np.random.default_rng(3)
    for r in t.screen[1:]:
        for k, (a, b) in SHAPE_RANGES.items():
            assert r[k] == pytest.approx(float(np.exp(rng.uniform(np.log(a), np.log(b)))), rel=1e-15)
        assert r["scale"] == pytest.approx(np.sqrt(0.15 * 0.3))
    for tier in ("feasible", "robust_ok"):
        ok = [r for r in t.screen if r[tier]]
        if ok:
            expect = min(ok, key=lambda r: r["gamma_wc"])
            break
    else:
        expect = first
    assert t.shape == {k: expect[k] for k in SHAPE_RANGES}
    base = tuned_params()
    assert t.params["w2"] == pytest.approx(base["w2"] * t.shape["w2_scale"])
    assert t.params["w1_hf"] == pytest.approx(base["w1_hf"] * t.shape["w1_hf_scale"])


def test_tuning_argument_checks() -> None:
    from experiments.studies.robust_box import robust_tune

    with pytest.raises(InputError, match="RobustTuneConfig"):
        robust_tune(config={"steps": 1})
    with pytest.raises(InputError, match="step_amplitude"):
        robust_tune(step_amplitude=0.0)
    with pytest.raises(InputError, match="empty"):
        robust_tune((2e9, 0.2e9))


@pytest.mark.slow
def test_tuning_report_states_each_outcome(study) -> None:
    """The "Is it robust?" paragraph says which of the three outcomes the tuning reached (the fixture reaches one;
    the others are built from it by marking its candidate)."""
    from experiments.studies.robust_box import summary_markdown

    r = study[0]
    t = r.tuning
    i = next(k for k, c in enumerate(t.candidates) if c["scale"] == t.scale)

    def section(**mark) -> str:
        cands = tuple(dict(c, **mark) if k == i else c for k, c in enumerate(t.candidates))
        tt = dataclasses.replace(t, candidates=cands, feasible=bool(mark.get("feasible")))
        return summary_markdown(dataclasses.replace(r, tuning=tt)).split("## Is it robust?")[1].split("## Cert")[0]

    ok = section(feasible=True, robust_ok=True, reasons=())
    assert "the highest bandwidth meeting it is" in ok and "no candidate" not in ok
    steps_only = section(feasible=False, robust_ok=True, reasons=("overshoot 9 % > 5 % at the corner",))
    assert "no candidate meets the whole spec" in steps_only and "overshoot 9 % > 5 % at the corner" in steps_only
    none = section(feasible=False, robust_ok=False, reasons=("certified γ_wc = 2 > γ_max = 1",))
    assert "no candidate reaches a certified γ_wc ≤ 1" in none
    no_run = summary_markdown(dataclasses.replace(r, tuning=None))
    assert "Robust weight tuning was not run" in no_run
