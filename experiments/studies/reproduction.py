"""Reproduction of the seed paper's design and results (its Sec. 4.4 design, Sec. 5 Figs. 7-14).

Three controllers on the paper's LTI plant, Eq. 11, :math:`G(s) = 0.0119/(s^2 + 563.33 s + 1.809)`:

* *published*: the paper's weights :math:`W_1 = (0.09 s + 1)/(s + 0.2)`, :math:`W_2 = 0.1`,
  :math:`W_3 = 2.522/(s + 0.23)` (Sec. 4.4), synthesized by LMI (Gahinet & Apkarian 1994) and by
  Riccati (Doyle, Glover, Khargonekar & Francis 1989), through :func:`hinf_lmi.mixsyn`;
* *tuned*: the weights of :func:`experiments.models.paper.tuned_weights` (found by ``weights.tune`` for the
  paper's stated goals), by LMI;
* *PID*: :func:`experiments.models.pid.tune_pid` on the same plant.

Each is simulated (:func:`experiments.simulation.closed_loop.simulate`) on Eq. 11 itself (Figs. 7-9), on the
paper-calibrated nonlinear model (:meth:`experiments.models.ehss.EHSSParams.paper_calibrated`, Figs. 10-12)
and on the nonlinear model with the Sec. 5.3 state-dependent input disturbance
(:func:`experiments.simulation.closed_loop.section53_disturbance`, Figs. 13-14).  :func:`reproduce` returns one frozen
:class:`ReproductionResult` holding every design, simulation and metric, plus the evidence for the
seed's inconsistencies; :meth:`ReproductionResult.to_dict` is the JSON-ready form that
:mod:`experiments.studies.reproduction_report` writes as ``metrics.json`` and from which every number of
``REPORT.md`` is taken.  No file I/O happens here.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np

from experiments.jsonsafe import jsonable
from experiments.models.ehss import EHSSParams, operating_point
from experiments.models.paper import paper_plant, paper_weights, tuned_weights
from experiments.models.pid import tune_pid
from experiments.simulation.closed_loop import (
    Disturbance,
    Reference,
    SimulationResult,
    section53_disturbance,
    simulate,
    warm_up,
)
from hinf_lmi import hinf_norm, loop_functions, margins, mixsyn
from hinf_lmi.errors import ConfigError, HinfLmiError, InputError

__all__ = [
    "CONTROLLERS",
    "PAPER_ALPHA",
    "PAPER_BETA",
    "PAPER_GAMMA_CLAIM",
    "ControllerCase",
    "ReproductionResult",
    "Scenario",
    "design_cases",
    "inconsistency_evidence",
    "published_weights",
    "reproduce",
    "scenarios",
]

#: The paper's printed flow constants (Sec. 3, after Eq. 10): alpha [Pa/m] and beta [1/s].
#: Backoff of the near-optimal published controller reported beside the delivered one (1.01).
NEAR_OPTIMAL_BACKOFF = 1.0001
PAPER_ALPHA = 3.6e-11
PAPER_BETA = 7.6e8
#: The paper's H-infinity condition, ||[W1 S; W2 R; W3 T]||_inf <= 1 (Sec. 4.4).
PAPER_GAMMA_CLAIM = 1.0
#: Force amplitude of every reference [N]: about 29 % of the stall force A*Ps (3465 N) of the
#: paper-calibrated actuator, so that the nonlinear model is exercised, not just its linearization.
FORCE_AMPLITUDE = 1000.0
#: Fraction kappa of the Sec. 5.3 disturbance (d = kappa F / G(0), positive feedback at the valve).
DISTURBANCE_FRACTION = 0.2
#: Integrator tolerance on the LTI model.  A workaround: at the default 1e-8 the compiled Radau
#: integrator of :mod:`experiments.simulation.closed_loop` takes over a million rejected steps on the 10 s step
#: response of the tuned loop (about 40 s); at 1e-7 it takes ~2 s and the RMS error agrees to 1e-9
#: relative.  The nonlinear runs use the default.
LTI_RTOL = 1e-7
#: Horizon [s] of the tuned design's step response whose peak |u| is the PID's input budget.
PID_BUDGET_HORIZON = 1.0
#: Controllers simulated in every figure, in legend order.
CONTROLLERS = ("published", "tuned", "pid")
CONTROLLER_LABELS = {
    "published": "H∞, published weights (LMI)",
    "published_riccati": "H∞, published weights (Riccati)",
    "tuned": "H∞, tuned weights (LMI)",
    "pid": "PID (tune_pid)",
}
#: Frequencies (rad/s) of the loop-gain scan that finds max |L(jw)| (decades around the plant poles).
#: Marks an attribute of the PID tuning that could not be evaluated (left out of the record).
_NOT_REPORTED = object()
_LOOP_SCAN = np.logspace(-5, 6, 2201)


@dataclass(frozen=True)
class Scenario:
    """One simulation set-up, reproducing one figure of the paper.

    Attributes
    ----------
    key : str
        File stem (``fig07_step_lti`` ...); ``nodist_*`` keys are the undisturbed twins of Figs. 13-14,
        used for the disturbance-rejection numbers and not drawn.
    figure : str
        The paper's figure it reproduces (``"Fig. 7"``), empty for the twins.
    title : str
        Plot title.
    model : {"lti", "nonlinear"}
        Eq. 11 itself or the paper-calibrated nonlinear model.
    reference : Reference
    t_final : float
        Horizon [s].
    disturbance : Disturbance or None
    """

    key: str
    figure: str
    title: str
    model: str
    reference: Reference
    t_final: float
    disturbance: Disturbance | None = None


@dataclass(frozen=True)
class ControllerCase:
    """One controller with its frequency-domain verdict on Eq. 11.

    Attributes
    ----------
    name : str
        ``published``, ``published_riccati``, ``tuned`` or ``pid``.
    label : str
    K : control.StateSpace
        u = K e, e = r - F.
    design : HinfDesign or None
        The H-infinity design (None for the PID).
    weights : dict or None
        ``W1``, ``W2``, ``W3`` of an H-infinity design.
    margins : hinf_lmi.LoopMargins
        :func:`hinf_lmi.margins` of the loop on Eq. 11.
    s0 : float
        |S(0)|, the fraction of a constant reference that stays as tracking error.
    loop_gain_max : float
        max over w of |L(jw)| = |G K| (on :data:`_LOOP_SCAN` plus the DC value).
    ks_peak : float
        ||K S||_inf, the peak control effort per unit reference.
    tuning : Any
        The PID tuning result (None for H-infinity designs).
    """

    name: str
    label: str
    K: control.StateSpace
    design: Any
    weights: dict | None
    margins: Any
    s0: float
    loop_gain_max: float
    ks_peak: float
    tuning: Any = None


@dataclass(frozen=True)
class ReproductionResult:
    """Everything one :func:`reproduce` run computed.

    Attributes
    ----------
    plant : control.TransferFunction
        Eq. 11.
    params : EHSSParams
        The paper-calibrated nonlinear model.
    cases : dict of str to ControllerCase
        ``published``, ``published_riccati``, ``tuned`` and ``pid``.
    scenarios : tuple of Scenario
    runs : dict of (scenario key, controller name) to SimulationResult
    errors : dict of (scenario key, controller name) to str
        Simulations that failed (e.g. left the physical range), with the message.
    inconsistencies : dict
        Evidence numbers for the seed's inconsistencies (see :func:`inconsistency_evidence`).
    quick : bool
    timings : dict
        Wall time [s] of the kernel's numba compilation (``numba_compile``, apart from what follows it), of
        the designs, the simulations and the whole run.
    """

    plant: control.TransferFunction
    params: EHSSParams
    cases: dict
    scenarios: tuple
    runs: dict
    errors: dict
    inconsistencies: dict
    quick: bool
    timings: dict = field(default_factory=dict)

    def scenario(self, key: str) -> Scenario:
        """The scenario called ``key``."""
        for s in self.scenarios:
            if s.key == key:
                return s
        raise InputError(f"no scenario {key!r}; have {[s.key for s in self.scenarios]}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of every computed number of the run (NaN -> None, inf -> "inf"); wall times, which
        change from run to run, are in :meth:`timings_dict` instead."""
        return jsonable(_result_dict(self))

    def timings_dict(self) -> dict[str, Any]:
        """JSON-ready wall times [s]: the run's phases, each design's synthesis and each simulation."""
        return jsonable({
            "run": dict(self.timings),
            "synthesis": {k: float(c.design.timings.get("total", float("nan")))
                          for k, c in self.cases.items() if c.design is not None},
            "simulation": {f"{key}/{c}": res.sim_time_s for (key, c), res in self.runs.items()},
        })


# ---------------------------------------------------------------------------------- inputs


def published_weights() -> dict[str, control.TransferFunction]:
    """The paper's weights (Sec. 4.4), from :func:`experiments.models.paper.paper_weights`."""
    return _weights_dict(paper_weights(), "experiments.models.paper.paper_weights()")


def _weights_dict(w: Any, where: str) -> dict[str, Any]:
    if isinstance(w, Mapping):
        out = {k: w.get(k) for k in ("W1", "W2", "W3")}
    elif isinstance(w, (tuple, list)) and len(w) == 3:
        out = dict(zip(("W1", "W2", "W3"), w))
    else:
        out = {k: getattr(w, k, None) for k in ("W1", "W2", "W3")}
    if out["W1"] is None:
        raise ConfigError(f"{where} must give W1, W2, W3 (W1 not None)")
    for k, v in out.items():
        if isinstance(v, (int, float)):
            out[k] = control.tf([float(v)], [1.0])
    return out


def scenarios(*, quick: bool = False) -> tuple[Scenario, ...]:
    """The simulation set-ups of Figs. 7-14 (plus the undisturbed twins of Figs. 13-14).

    Parameters
    ----------
    quick : bool
        Shorter horizons (4 s instead of 10 s).

    Returns
    -------
    tuple of Scenario
    """
    tf = 4.0 if quick else 10.0
    a = FORCE_AMPLITUDE
    step = Reference("step", a, 1.0, 0.0, 0.0)
    saw = Reference("sawtooth", a, 2.0, 0.0, 0.0)
    sine = Reference("sine", a, 2.0, 0.0, 0.0)
    square = Reference("square", a, 2.0, 0.0, 0.0)
    params = EHSSParams.paper_calibrated()
    dist = section53_disturbance(params, fraction=DISTURBANCE_FRACTION, start_time=0.3 * tf)
    return (
        Scenario("fig07_step_lti", "Fig. 7", "step input, LTI model (Eq. 11)", "lti", step, tf),
        Scenario("fig08_sawtooth_lti", "Fig. 8", "sawtooth input, LTI model (Eq. 11)", "lti", saw, tf),
        Scenario("fig09_sine_lti", "Fig. 9", "sine input, LTI model (Eq. 11)", "lti", sine, tf),
        Scenario("fig10_step_nonlinear", "Fig. 10", "step input, nonlinear EHSS", "nonlinear", step, tf),
        Scenario("fig11_sawtooth_nonlinear", "Fig. 11", "sawtooth input, nonlinear EHSS", "nonlinear",
                 saw, tf),
        Scenario("fig12_sine_nonlinear", "Fig. 12", "sine input, nonlinear EHSS", "nonlinear", sine, tf),
        Scenario("fig13_square_disturbance", "Fig. 13",
                 "square input, nonlinear EHSS with Sec. 5.3 disturbance", "nonlinear", square, tf, dist),
        Scenario("fig14_sine_disturbance", "Fig. 14",
                 "sine input, nonlinear EHSS with Sec. 5.3 disturbance", "nonlinear", sine, tf, dist),
        Scenario("nodist_square_nonlinear", "", "square input, nonlinear EHSS, no disturbance",
                 "nonlinear", square, tf),
        Scenario("nodist_sine_nonlinear", "", "sine input, nonlinear EHSS, no disturbance",
                 "nonlinear", sine, tf),
    )


# ---------------------------------------------------------------------------------- designs


def _loop_gain_max(G: Any, K: Any) -> float:
    L = loop_functions(G, K).L
    resp = np.abs(np.asarray(L(1j * _LOOP_SCAN)).reshape(-1))
    return float(max(np.max(resp), abs(float(np.real(control.dcgain(L))))))


def _case(name: str, G: Any, K: control.StateSpace, design: Any = None, weights: dict | None = None,
          tuning: Any = None) -> ControllerCase:
    lf = loop_functions(G, K)
    s0 = abs(float(np.real(control.dcgain(lf.S))))
    ks_peak, _ = hinf_norm(lf.KS)
    return ControllerCase(name=name, label=CONTROLLER_LABELS[name], K=K, design=design,
                          weights=weights, margins=margins(G, K), s0=s0,
                          loop_gain_max=_loop_gain_max(G, K), ks_peak=float(ks_peak),
                          tuning=tuning)


def _pid_controller(tuning: Any) -> control.StateSpace:
    from experiments.simulation.closed_loop import controller_statespace

    return controller_statespace(tuning)


def design_cases(G: Any = None, *, progress: Callable[[str], None] | None = None
                 ) -> tuple[dict[str, ControllerCase], dict[str, float]]:
    """Build the controllers: published (LMI and Riccati), tuned (LMI) and PID.

    Parameters
    ----------
    G : LTI, optional
        Plant (default: Eq. 11).
    progress : callable, optional
        Receives one line per step.

    Returns
    -------
    cases : dict of str to ControllerCase
    timings : dict
        Wall time per design [s].
    """
    say = progress or (lambda _m: None)
    G = paper_plant() if G is None else G
    cases: dict[str, ControllerCase] = {}
    timings: dict[str, float] = {}
    pw = published_weights()
    for name, method in (("published", "lmi"), ("published_riccati", "riccati")):
        t0 = time.perf_counter()
        d = mixsyn(G, pw["W1"], pw["W2"], pw["W3"], method=method)
        cases[name] = _case(name, G, d.K, d, pw)
        timings[name] = time.perf_counter() - t0
        say(f"designed {name}: gamma_opt = {d.gamma_opt:.6g}, status {d.status} "
            f"({timings[name]:.2f} s)")
    t0 = time.perf_counter()
    tw = _weights_dict(tuned_weights(), "experiments.models.paper.tuned_weights()")
    d = mixsyn(G, tw["W1"], tw["W2"], tw["W3"], method="lmi")
    cases["tuned"] = _case("tuned", G, d.K, d, tw)
    timings["tuned"] = time.perf_counter() - t0
    say(f"designed tuned: gamma_opt = {d.gamma_opt:.6g}, status {d.status} ({timings['tuned']:.2f} s)")
    t0 = time.perf_counter()
    # the PID gets the same input budget as the tuned H-infinity design
    step = Reference("step", FORCE_AMPLITUDE, 1.0)
    u_max = simulate(G, cases["tuned"].K, step, PID_BUDGET_HORIZON, rtol=LTI_RTOL).metrics.peak_u
    tuning = tune_pid(G, u_max=float(u_max), step_amplitude=FORCE_AMPLITUDE)
    cases["pid"] = _case("pid", G, _pid_controller(tuning), tuning=tuning)
    timings["pid"] = time.perf_counter() - t0
    say(f"tuned PID: crossover {tuning.crossover_target:.4g} rad/s, limited by "
        f"{tuning.limited_by} ({timings['pid']:.2f} s)")
    return cases, timings


# ---------------------------------------------------------------------------------- evidence


def inconsistency_evidence(G: Any = None, published: ControllerCase | None = None) -> dict[str, Any]:
    """Numbers showing the seed's inconsistencies, computed from the models.

    * Its alpha = 3.6e-11 Pa/m and beta = 7.6e8 1/s against the physical Alleyne & Hedrick values,
      the volume and leakage they would imply, and beta against Eq. 11's slow pole.
    * Its output y = [1 0 1 0] x adds the piston position [m] to the load pressure [Pa]: at a
      1000 N operating point of the physical (mass-load) model the two terms differ by orders of
      magnitude and y is neither the force nor any physical quantity.
    * Its weights cannot produce a crossover: gamma_opt / |W1(0)| equals the |S(0)| bound, the
      maximum loop gain stays far below 1, and W3 is low-pass (|W3(inf)| = 0).

    Parameters
    ----------
    G : LTI, optional
        Eq. 11 by default.
    published : ControllerCase, optional
        The published design (needed for the weight evidence).

    Returns
    -------
    dict
    """
    G = paper_plant() if G is None else G
    ah = EHSSParams.alleyne_hedrick()
    pc = EHSSParams.paper_calibrated()
    ev: dict[str, Any] = {}
    # --- constants
    fast = -max(abs(p) for p in np.roots(G.den[0][0]))
    slow = -min(abs(p) for p in np.roots(G.den[0][0]))
    ev["constants"] = {
        "paper_alpha": PAPER_ALPHA, "paper_beta": PAPER_BETA,
        "physical_alpha": ah.alpha, "physical_beta": ah.beta,
        "alpha_ratio_physical_over_paper": ah.alpha / PAPER_ALPHA,
        "beta_ratio_paper_over_physical": PAPER_BETA / ah.beta,
        "paper_beta_time_constant_s": 1.0 / PAPER_BETA,
        "implied_Vt_m3": 4.0 * ah.beta_e * ah.A / PAPER_ALPHA,
        "physical_Vt_m3": ah.Vt,
        "implied_Ctm_m3_per_s_Pa": PAPER_BETA * ah.A / PAPER_ALPHA,
        "physical_Ctm_m3_per_s_Pa": ah.Ctm,
        "eq11_slow_pole": float(slow), "eq11_fast_pole": float(fast),
        "beta_over_eq11_slow_pole": PAPER_BETA / abs(float(slow)),
        "paper_calibrated_beta": pc.beta,
        "paper_calibrated_valve_gain_m_per_u": pc.K,
    }
    # --- output matrix
    force = FORCE_AMPLITUDE
    op = operating_point(ah, force)
    x1, x3 = float(op.x[0]), float(op.x[2])
    ev["output_matrix"] = {
        "force_N": force, "x1_position_m": x1, "x3_pressure_Pa": x3,
        "paper_y_value": x1 + x3, "true_force_N": ah.A * x3,
        "pressure_over_position_term": x3 / x1 if x1 else float("inf"),
        "paper_y_over_force": (x1 + x3) / force,
    }
    # --- weights
    if published is not None and published.weights is not None:
        W1, W2, W3 = (published.weights[k] for k in ("W1", "W2", "W3"))
        g = float(published.design.gamma_opt)
        g_ach = float(published.design.gamma)   # the bounds hold for the γ the delivered controller achieves
        w1_0 = abs(float(np.real(control.dcgain(W1))))
        w2 = abs(float(np.real(control.dcgain(W2))))
        w3_num, w3_den = W3.num[0][0], W3.den[0][0]
        w3_inf = float(w3_num[0] / w3_den[0]) if len(np.trim_zeros(w3_num, "f")) == len(w3_den) else 0.0
        g0 = abs(float(np.real(control.dcgain(G))))
        ev["weights"] = {
            "gamma_opt": g, "gamma_achieved": g_ach, "W1_dc": w1_0, "S0_bound": g_ach / w1_0,
            "S0_bound_optimum": g / w1_0, "S0_measured": published.s0,
            "W2": w2, "KS_bound": g_ach / w2, "plant_dc_gain": g0,
            "loop_gain_bound_dc": g0 * g_ach / w2 / max(1e-300, published.s0),
            "loop_gain_max": published.loop_gain_max,
            "W3_hf_gain": w3_inf, "W3_dc": abs(float(np.real(control.dcgain(W3)))),
            "has_gain_crossover": bool(published.margins.gain_crossovers),
        }
        # the delivered controller sits anywhere in the 1 %-suboptimal set; at the optimum W1(0)·S(0) = γ binds
        near = mixsyn(G, W1, W2, W3, method="lmi", backoff=NEAR_OPTIMAL_BACKOFF)
        lf = loop_functions(G, near.K)
        ev["weights"].update({
            "near_optimal_backoff": NEAR_OPTIMAL_BACKOFF, "near_optimal_status": near.status,
            "S0_near_optimal": abs(float(np.real(control.dcgain(lf.S)))),
            "loop_gain_max_near_optimal": _loop_gain_max(G, near.K),
        })
    return ev


# ---------------------------------------------------------------------------------- run


def reproduce(*, quick: bool = False, progress: Callable[[str], None] | None = None
              ) -> ReproductionResult:
    """Run the whole reproduction: designs, simulations, metrics and evidence.

    Parameters
    ----------
    quick : bool
        Shorter horizons and fewer output samples (for tests, <= 30 s).
    progress : callable, optional
        Receives one human-readable line per step (the CLI prints them on stderr).

    Returns
    -------
    ReproductionResult

    Raises
    ------
    HinfLmiError
        If a published design fails (the tuned design or PID failing is also an error: a
        reproduction with a broken controller must not be reported as if it were fine).
    """
    say = progress or (lambda _m: None)
    t_start = time.perf_counter()
    # the kernel's one-time numba compilation is timed apart, not charged to the first design that simulates
    compile_s = warm_up()
    say(f"simulation kernel loaded ({compile_s:.1f} s, numba compilation on first use)")
    G = paper_plant()
    params = EHSSParams.paper_calibrated()
    cases, timings = design_cases(G, progress=say)
    timings = {"numba_compile": compile_s, **timings}
    scen = scenarios(quick=quick)
    n_points = 801 if quick else 2001
    runs: dict[tuple[str, str], SimulationResult] = {}
    errors: dict[tuple[str, str], str] = {}
    t_sim = time.perf_counter()
    for s in scen:
        plant = G if s.model == "lti" else params
        for c in CONTROLLERS:
            if c not in cases:
                continue
            try:
                kw = {"rtol": LTI_RTOL} if s.model == "lti" else {}
                runs[(s.key, c)] = simulate(plant, cases[c].K, s.reference, s.t_final,
                                            disturbance=s.disturbance, n_points=n_points, **kw)
            except HinfLmiError as exc:
                errors[(s.key, c)] = f"{type(exc).__name__}: {exc}"
        say(f"simulated {s.key} ({', '.join(c for c in CONTROLLERS if (s.key, c) in runs)})")
    timings["simulations"] = time.perf_counter() - t_sim
    ev = inconsistency_evidence(G, cases["published"])
    timings["total"] = time.perf_counter() - t_start
    return ReproductionResult(plant=G, params=params, cases=cases, scenarios=scen, runs=runs,
                              errors=errors, inconsistencies=ev, quick=quick,
                              timings=timings)


# ---------------------------------------------------------------------------------- dict form


def _tf_dict(w: Any) -> dict[str, list[float]] | None:
    if w is None:
        return None
    tf = control.tf(w) if not isinstance(w, control.TransferFunction) else w
    return {"num": [float(c) for c in np.atleast_1d(tf.num[0][0])],
            "den": [float(c) for c in np.atleast_1d(tf.den[0][0])]}


def _case_dict(c: ControllerCase) -> dict[str, Any]:
    m = c.margins
    out: dict[str, Any] = {
        "label": c.label, "controller_order": int(c.K.nstates),
        "gm_db": m.gm_db, "pm_deg": m.pm_deg, "wc_gain": m.wc_gain, "wc_phase": m.wc_phase,
        "bandwidth": m.bandwidth, "peak_S": m.peak_S, "peak_T": m.peak_T,
        "disk_margin": m.disk_margin, "stable": bool(m.stable), "S0": c.s0,
        "loop_gain_max": c.loop_gain_max, "ks_peak": c.ks_peak,
        "gain_crossovers": list(m.gain_crossovers),
    }
    if c.design is not None:
        d = c.design
        out.update(method=d.method, gamma_opt=d.gamma_opt, gamma=d.gamma, status=d.status,
                   max_controller_pole=d.max_controller_pole,
                   weights={k: _tf_dict(v) for k, v in (c.weights or {}).items()})
    if c.tuning is not None and not isinstance(c.tuning, control.LTI):
        t = c.tuning
        tun: dict[str, Any] = {}
        for k in dir(t):
            if k.startswith("_"):
                continue
            try:
                v = getattr(t, k)
            except Exception:  # noqa: BLE001 - a property that cannot be evaluated is simply not reported
                v = _NOT_REPORTED
            if isinstance(v, (bool, int, float, str)) or v is None:
                tun[k] = v
        out["tuning"] = tun
    K = c.K
    out["K"] = {"A": np.asarray(K.A).tolist(), "B": np.asarray(K.B).tolist(),
                "C": np.asarray(K.C).tolist(), "D": np.asarray(K.D).tolist()}
    return out


def _result_dict(r: ReproductionResult) -> dict[str, Any]:
    sims: dict[str, Any] = {}
    for s in r.scenarios:
        entry: dict[str, Any] = {
            "figure": s.figure, "title": s.title, "model": s.model,
            "reference": {"kind": s.reference.kind, "amplitude": s.reference.amplitude,
                          "period": s.reference.period},
            "t_final": s.t_final,
            "disturbance": None if s.disturbance is None else {
                "state_gain": s.disturbance.state_gain, "state_time": s.disturbance.state_time,
                "fraction": DISTURBANCE_FRACTION},
            "controllers": {},
        }
        for c in CONTROLLERS:
            if (s.key, c) in r.runs:
                res = r.runs[(s.key, c)]
                met = res.metrics
                entry["controllers"][c] = {
                    "iae": met.iae, "itae": met.itae, "rms_error": met.rms_error,
                    "overshoot": met.overshoot, "settling_time": met.settling_time,
                    "steady_state_error": met.steady_state_error, "peak_u": met.peak_u,
                    "relative_rms_error": met.rms_error / s.reference.amplitude,
                    "flow_saturated": bool(res.any_flow_saturation),
                }
            elif (s.key, c) in r.errors:
                entry["controllers"][c] = {"error": r.errors[(s.key, c)]}
        sims[s.key] = entry
    # disturbance rejection: RMS error with / without the Sec. 5.3 disturbance
    rej: dict[str, Any] = {}
    for dkey, nkey in (("fig13_square_disturbance", "nodist_square_nonlinear"),
                       ("fig14_sine_disturbance", "nodist_sine_nonlinear")):
        row = {}
        for c in CONTROLLERS:
            if (dkey, c) in r.runs and (nkey, c) in r.runs:
                rd, rn = r.runs[(dkey, c)], r.runs[(nkey, c)]
                a, b = rd.metrics.rms_error, rn.metrics.rms_error
                dev = (float(np.max(np.abs(rd.F - rn.F))) if rd.F.shape == rn.F.shape
                       else float("nan"))
                row[c] = {"rms_with": a, "rms_without": b, "rms_increase": a - b,
                          "ratio": a / b if b > 0 else float("inf"),
                          "max_force_deviation": dev, "peak_d": float(np.max(np.abs(rd.d)))}
        rej[dkey] = row
    # H-infinity against PID: RMS ratio per scenario
    vs: dict[str, Any] = {}
    for s in r.scenarios:
        if (s.key, "pid") not in r.runs:
            continue
        p = r.runs[(s.key, "pid")].metrics.rms_error
        vs[s.key] = {c: r.runs[(s.key, c)].metrics.rms_error / p
                     for c in ("published", "tuned") if (s.key, c) in r.runs and p > 0}
    pub, ric = r.cases["published"].design, r.cases["published_riccati"].design
    return {
        "spec": _spec_dict(),
        "quick": r.quick,
        "plant": _tf_dict(r.plant),
        "paper_gamma_claim": PAPER_GAMMA_CLAIM,
        "force_amplitude_N": FORCE_AMPLITUDE,
        "controllers": {k: _case_dict(v) for k, v in r.cases.items()},
        "lmi_vs_riccati": {
            "gamma_opt_lmi": pub.gamma_opt, "gamma_opt_riccati": ric.gamma_opt,
            "relative_difference": abs(pub.gamma_opt - ric.gamma_opt) / ric.gamma_opt,
            "gamma_lmi": pub.gamma, "gamma_riccati": ric.gamma,
            "controller_difference_hinf": _controller_difference(pub.K, ric.K),
        },
        "simulations": sims,
        "disturbance_rejection": rej,
        "hinf_over_pid_rms": vs,
        "inconsistencies": r.inconsistencies,
    }


def _spec_dict() -> dict[str, float]:
    """The paper's goals as the tuning spec states them (:class:`weights.tune.TuneSpec` defaults)."""
    from weights.tune import TuneSpec

    t = TuneSpec()
    return {"gamma_max": t.gamma_max, "gm_min_db": t.gm_min_db, "pm_min_deg": t.pm_min_deg,
            "s0_max": t.s0_max, "overshoot_max": t.overshoot_max}


def _controller_difference(K1: Any, K2: Any) -> dict[str, float]:
    """||K1 - K2||_inf and ||K2||_inf."""
    diff = control.ss(K1) - control.ss(K2)
    try:
        dn, _ = hinf_norm(diff)
        n2, _ = hinf_norm(control.ss(K2))
    except HinfLmiError:
        return {"abs": float("nan"), "rel": float("nan")}
    return {"abs": float(dn), "rel": float(dn / n2) if n2 > 0 else float("nan")}
