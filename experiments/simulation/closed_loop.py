"""Closed-loop force-tracking simulation of the EHSS (paper Sec. 5) and its performance metrics.

The loop is the paper's Fig. 3/6 with the controller acting on the tracking error,
:math:`u = K(r - F)` (paper Eq. 13), around either the nonlinear model of
:mod:`experiments.models.ehss` (paper Eq. 6, corrected) or its linearization.  Signals (references, the load and
Sec. 5.3 disturbances) are defined in :mod:`experiments.simulation.signals`; the loop adds

* an optional valve-input saturation (the plant input is :math:`\\mathrm{sat}(u) + d`);
* an optional digital controller (``sample_time``): the controller is discretized (Tustin by
  default, or ZOH; :func:`control.sample_system`), samples :math:`e = r - F` at :math:`kT_s` and
  holds :math:`u` (zero-order hold) in between, as a real implementation would; optionally the force
  sample passes an ADC of ``adc_bits`` bits on ``adc_range`` (mid-tread quantiser, clamped to the range) and
  the command is applied ``delay_samples`` whole samples after it was computed (computation delay); the
  saturation then acts as the DAC / valve-driver range on the held command;
* or a discrete-time controller (``dt > 0``: a designed one, :func:`hinf_lmi.mixsyn_discrete`, or one discretised
  beforehand, :func:`hinf_lmi.discretize_controller`), run as given at its own rate with the same sampled I/O.

Integration: a compiled Radau IIA (order 5) integrator (:mod:`experiments.simulation.kernels`) with the
analytic Jacobian of the closed loop, restarting exactly at every discontinuity and controller
sample and reading the outputs from its dense output.  Before integration the controller is
brought to a balanced realization (cached per controller) and the states are scaled by their
expected magnitudes, so the tolerances mean the same for pascals, micrometres and controller
states.  :func:`experiments.simulation.reference.simulate_reference` solves the same loop with
:func:`scipy.integrate.solve_ivp` and the model's plain-Python functions, for verification and as the speed
baseline.

Metrics (:class:`Metrics`): IAE :math:`\\int|e|dt`, ITAE :math:`\\int (t - t_0)|e|dt`, RMS error,
overshoot and 2 % settling time (step references), steady-state error and peak :math:`|u|`.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import control
import numpy as np

from experiments.jsonsafe import json_number
from experiments.models.ehss import ORIFICE_TRANSITION, EHSSParams, linearize
from experiments.simulation import kernels
from experiments.simulation.layout import (
    AUX_D,
    AUX_F,
    AUX_LEN,
    AUX_R,
    AUX_U,
    DIO_ADC_HIGH,
    DIO_ADC_LOW,
    FST_LEN,
    MODE_LINEAR,
    MODE_NONLINEAR,
    PLANT_LEN,
    REF_KINDS,
    SAT_HIGH,
    SAT_LOW,
    SAT_ON,
    SMP_LEN,
    ST_FLOW_CLAMPED,
    ST_INPUT_SATURATED,
    ST_JAC,
    ST_LEN,
    ST_LU,
    ST_REJECTED,
    ST_RHS,
    ST_STATUS,
    ST_STEPS,
    STATUS_DIVERGED,
    STATUS_NONFINITE,
    STATUS_PRESSURE,
    STATUS_STEP_TOO_SMALL,
    STATUS_TOO_MANY_STEPS,
    digital_io_vector,
    disturbance_vector,
    saturation_vector,
)
from experiments.simulation.signals import Disturbance, Reference, section53_disturbance
from hinf_lmi import check_finite_tf
from hinf_lmi.errors import InputError, SimulationError

__all__ = [
    "ATOL_FACTOR",
    "DEFAULT_POINTS",
    "DEFAULT_RTOL",
    "PRESSURE_LIMIT_FACTOR",
    "Disturbance",
    "Metrics",
    "Reference",
    "SimulationResult",
    "as_reference",
    "check_common",
    "compute_metrics",
    "controller_statespace",
    "flow_clamped",
    "is_discrete_controller",
    "loop_prologue",
    "section53_disturbance",
    "simulate",
    "state_scales",
    "stop_grid",
    "tustin_equivalent",
    "warm_up",
]

#: Default relative tolerance of the compiled integrator: with it the 10 s paper loop agrees with
#: a Radau rtol=1e-10 reference to well below 1e-6 relative RMS in force (see the benchmark).
DEFAULT_RTOL = 1e-8
#: Absolute tolerance of each state relative to rtol times its expected magnitude (closed-loop
#: frequency-response peak times the input amplitudes).
ATOL_FACTOR = 1e-3
#: Default number of output samples over [0, t_final].
DEFAULT_POINTS = 2001
#: |P_L| beyond this multiple of the supply pressure means the chambers would have to burst or
#: cavitate: the nonlinear model has left its physical range and the simulation stops.
PRESSURE_LIMIT_FACTOR = 2.0
#: A state larger than this multiple of its expected magnitude means the loop diverges.
DIVERGENCE_FACTOR = 1e12
#: Upper bound on accepted integrator steps, beyond the one step per stop that the grid itself
#: needs (guards against a stalled integration).
MAX_STEPS = 2_000_000

_STATUS_TEXT = {
    STATUS_NONFINITE: "the state became non-finite (NaN/inf): the loop diverged",
    STATUS_PRESSURE: "the load pressure left the physical range |P_L| <= {pf:g} Ps",
    STATUS_STEP_TOO_SMALL: "the integrator step size fell below the round-off limit "
                              "(a discontinuity it cannot resolve, or a finite-time blow-up)",
    STATUS_TOO_MANY_STEPS: "more than {ms} integrator steps were needed",
    STATUS_DIVERGED: "a state exceeded 1e12 times its expected magnitude: the loop diverges",
}


# ------------------------------------------------------------------------------ metrics


@dataclass(frozen=True)
class Metrics:
    """Tracking metrics of one simulation (e = r - F).

    Attributes
    ----------
    iae : float
        :math:`\\int_0^T |e|\\,dt` [N s].
    itae : float
        :math:`\\int_0^T (t - t_0)^+ |e|\\,dt` with t_0 the reference delay [N s^2].
    rms_error : float
        :math:`\\sqrt{T^{-1}\\int_0^T e^2 dt}` [N].
    overshoot : float
        Step references: peak excursion beyond the final value in % of the step; else NaN.
    settling_time : float
        Step references: time after the step until |F - r_final| stays within 2 % of the step
        (inf if it never settles within the horizon); else NaN.
    steady_state_error : float
        Step references: r_final - F(T) [N].  Periodic references: RMS error over the last full
        period [N] (NaN if the horizon is shorter than one period after the delay).
    peak_u : float
        max |u| over the horizon.
    """

    iae: float
    itae: float
    rms_error: float
    overshoot: float
    settling_time: float
    steady_state_error: float
    peak_u: float

    def as_dict(self) -> dict[str, float | None]:
        """JSON-friendly dict (:func:`experiments.jsonsafe.json_number`: NaN -> None, ±inf -> "inf"/"-inf")."""
        return {k: json_number(getattr(self, k)) for k in ("iae", "itae", "rms_error", "overshoot", "settling_time",
                                                            "steady_state_error", "peak_u")}


def compute_metrics(t: Any, r: Any, F: Any, u: Any, reference: Reference | None = None,
                    *, settle_band: float = 0.02) -> Metrics:
    """Tracking metrics of sampled signals (trapezoidal integrals on the given grid).

    Parameters
    ----------
    t, r, F, u : array_like, shape (n,)
        Time [s], reference, force, control input.
    reference : Reference, optional
        Selects step or periodic metrics; ``None`` treats the signal as a step from r[0] to
        r[-1] at t[0].
    settle_band : float
        Settling band as a fraction of the step size (0.02 = 2 %).

    Returns
    -------
    Metrics
    """
    t, r, F, u = (np.ascontiguousarray(x, dtype=float) for x in (t, r, F, u))
    if not (t.ndim == r.ndim == F.ndim == u.ndim == 1 and t.size == r.size == F.size == u.size):
        raise InputError("t, r, F, u must be 1-D arrays of the same length")
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise InputError("t must hold at least two strictly increasing times")
    return _metrics(t, r, F, u, reference, settle_band)


def _metrics(t: np.ndarray, r: np.ndarray, F: np.ndarray, u: np.ndarray,
             reference: Reference | None, settle_band: float) -> Metrics:
    """:func:`compute_metrics` on validated float arrays (one compiled pass)."""
    if reference is None:
        is_step, t0, r_final, step, period = True, t[0], r[-1], r[-1] - r[0], 1.0
    else:
        is_step, t0, period = reference.kind in ("step", "filtered_step"), reference.delay, reference.period
        r_final, step = reference.offset + reference.amplitude, reference.amplitude
    iae, itae, rms, overshoot, settling, sse, peak_u = kernels.tracking_metrics(
        t, r, F, u, is_step, float(t0), float(r_final), float(step), float(settle_band),
        float(period))
    return Metrics(iae=iae, itae=itae, rms_error=rms, overshoot=overshoot,
                   settling_time=settling, steady_state_error=sse, peak_u=peak_u)


# ------------------------------------------------------------------------------ result


@dataclass(frozen=True)
class SimulationResult:
    """Outcome of :func:`simulate` / :func:`simulate_reference`.

    Attributes
    ----------
    t, r, F, u, d : numpy.ndarray, shape (n,)
        Time [s], reference [N], measured force [N], valve command after saturation, and the
        state-dependent input disturbance (the plant input is u + d).
    x : numpy.ndarray, shape (n, n_plant)
        Plant states (``state_names``).
    xk : numpy.ndarray, shape (n, n_controller)
        Controller states in the coordinates of the controller as given (for a digital
        controller: the states of its discretization, which have no such correspondence).
    state_names : tuple of str
    flow_saturated : numpy.ndarray of bool, shape (n,)
        Where the valve flow was saturated by the load pressure (see
        :func:`experiments.models.ehss.flow_saturated`; nonlinear model only).
    metrics : Metrics
    linear : bool
    sample_time : float or None
    n_steps, n_rejected, n_rhs, n_jac, n_lu : int
        Integrator work.
    n_flow_saturated_steps, n_input_saturated_steps : int
        Accepted steps ending with the valve flow saturated / the valve command saturated.
    first_flow_saturation : float or None
        First time the valve flow was saturated [s].
    min_step, max_step : float
        Smallest/largest accepted step [s].
    sim_time_s : float
        Wall time of the integration alone (setup excluded) [s].
    method : str
        Integrator used.
    samples : numpy.ndarray or None
        Digital controller: one row ``[t_k, e_k, u_k computed, u_k applied]`` per sample
        (:data:`experiments.simulation.layout.SMP_T` ...; ``e_k`` is the controller input after the ADC,
        the applied command is before the saturation); ``None`` for a continuous controller.
    """

    t: np.ndarray
    r: np.ndarray
    F: np.ndarray
    u: np.ndarray
    d: np.ndarray
    x: np.ndarray
    xk: np.ndarray
    state_names: tuple[str, ...]
    flow_saturated: np.ndarray
    metrics: Metrics
    linear: bool
    sample_time: float | None
    n_steps: int
    n_rejected: int
    n_rhs: int
    n_jac: int
    n_lu: int
    n_flow_saturated_steps: int
    n_input_saturated_steps: int
    first_flow_saturation: float | None
    min_step: float
    max_step: float
    sim_time_s: float
    method: str = "radau5-numba"
    settings: dict = field(default_factory=dict, compare=False)
    samples: np.ndarray | None = field(default=None, compare=False)

    @property
    def any_flow_saturation(self) -> bool:
        """True if the valve flow was saturated at any point."""
        return self.n_flow_saturated_steps > 0 or bool(np.any(self.flow_saturated))


# ------------------------------------------------------------------------------ setup


def is_discrete_controller(sys_: Any) -> bool:
    """True for a discrete-time LTI controller with a sample time (``dt > 0``)."""
    dt = getattr(sys_, "dt", None)
    return isinstance(dt, (int, float, np.integer, np.floating)) and not isinstance(dt, (bool, np.bool_)) \
        and float(dt) > 0


def controller_statespace(controller: Any, *, allow_discrete: bool = False) -> control.StateSpace:
    """Coerce a controller (StateSpace, TransferFunction, HinfDesign, PIDResult) to a SISO
    :class:`control.StateSpace` u = K e: continuous time, or — with ``allow_discrete`` — discrete time with a
    sample time (``dt > 0``, a difference equation ``x[k+1] = A x[k] + B e[k]``, ``u[k] = C x[k] + D e[k]``).

    Raises
    ------
    InputError
        For a non-LTI, MIMO, improper or non-finite controller, a discrete one without a sample time
        (``dt=True``), or a discrete one where only continuous controllers are accepted.
    """
    obj = controller
    for attr in ("K", "controller"):
        if not isinstance(obj, (control.StateSpace, control.TransferFunction)) and hasattr(obj, attr):
            obj = getattr(obj, attr)
    if isinstance(obj, (int, float)) and math.isfinite(float(obj)):
        obj = control.ss([], [], [], [[float(obj)]])
    if isinstance(obj, control.TransferFunction):
        check_finite_tf(obj, "the controller")
        try:
            obj = control.ss(obj)
        except ValueError as exc:
            raise InputError(f"the controller transfer function has no state-space realisation "
                             f"({exc}); an improper controller needs a filter pole") from None
    if not isinstance(obj, control.StateSpace):
        raise InputError(f"controller must be a control.StateSpace/TransferFunction, a HinfDesign "
                         f"(.K) or a PIDResult (.controller); got {type(controller).__name__}")
    if obj.ninputs != 1 or obj.noutputs != 1:
        raise InputError(f"the controller must be SISO (e -> u); it has {obj.ninputs} inputs and "
                         f"{obj.noutputs} outputs")
    if not obj.isctime():
        if obj.dt is True:
            raise InputError("the controller is discrete-time without a sample time (dt=True): give its dt in "
                             "seconds (control.ss(A, B, C, D, dt))")
        if not allow_discrete:
            raise InputError(f"the controller is discrete-time (dt = {obj.dt:g} s) but this needs a "
                             "continuous-time one: use simulate, which runs a discrete controller at its own rate")
    for name in ("A", "B", "C", "D"):
        if not np.all(np.isfinite(np.asarray(getattr(obj, name), dtype=float))):
            raise InputError(f"the controller's {name} matrix is not finite")
    return obj


@dataclass(frozen=True)
class _Setup:
    mode: int
    pp: np.ndarray
    Ap: np.ndarray
    Bu: np.ndarray
    Bl: np.ndarray
    Cp: np.ndarray
    load_on_output: bool
    state_names: tuple[str, ...]
    jac_lin: np.ndarray       # plant Jacobian at rest (for scaling)
    ju_lin: np.ndarray
    c_lin: np.ndarray
    params: EHSSParams | None


def _conditioned_realization(k: control.StateSpace) -> tuple[control.StateSpace, np.ndarray]:
    """A numerically benign realization of the controller and the map x_given = T x_new.

    Controllers from Riccati/LMI formulas often come in realizations whose state equations are
    sums of huge, cancelling terms (entries of 1e6 for poles of 1e3); the round-off of such a
    right-hand side then exceeds what a tight Newton tolerance asks for.  A stable controller is
    brought to balanced form (square-root method after diagonal scaling), otherwise only
    diagonally scaled (LAPACK ``gebal``); the input-output map is unchanged.
    """
    import scipy.linalg

    from experiments.models.ehss import psd_sqrt_factor

    a, b, c, d = (np.asarray(m, dtype=float) for m in (k.A, k.B, k.C, k.D))
    n = a.shape[0]
    if n == 0:
        return k, np.eye(0)
    _, (sc, _) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
    a1 = a / sc[:, None] * sc[None, :]
    b1 = b / sc[:, None]
    c1 = c * sc[None, :]
    t_map = np.diag(sc)
    if np.max(np.linalg.eigvals(a1).real) < 0.0:
        try:
            wc = scipy.linalg.solve_continuous_lyapunov(a1, -b1 @ b1.T)
            wo = scipy.linalg.solve_continuous_lyapunov(a1.T, -c1.T @ c1)
            lc, lo = psd_sqrt_factor(wc), psd_sqrt_factor(wo)
            u_, hsv, vt = np.linalg.svd(lo.T @ lc)
            if hsv[-1] > hsv[0] * 1e-12:
                srt = 1.0 / np.sqrt(hsv)
                t = lc @ vt.T * srt[None, :]
                ti = (srt[:, None] * u_.T) @ lo.T
                if np.linalg.norm(ti @ t - np.eye(n)) < 1e-6:
                    a1, b1, c1 = ti @ a1 @ t, ti @ b1, c1 @ t
                    t_map = t_map @ t
        except (np.linalg.LinAlgError, ValueError):
            pass
    return control.ss(a1, b1, c1, d), t_map


@functools.lru_cache(maxsize=128)
def _conditioned_cached(key: tuple) -> tuple[control.StateSpace, np.ndarray]:
    n, a, b, c, d = key
    k = control.ss(np.frombuffer(a).reshape(n, n), np.frombuffer(b).reshape(n, 1),
                   np.frombuffer(c).reshape(1, n), np.frombuffer(d).reshape(1, 1))
    return _conditioned_realization(k)


def _prepared_controller(k: control.StateSpace) -> tuple[control.StateSpace, np.ndarray]:
    """:func:`_conditioned_realization`, cached on the controller's matrices (sweeps and
    repeated runs reuse one controller many times)."""
    n = k.nstates
    arrs = [np.ascontiguousarray(np.asarray(m, dtype=float)) for m in (k.A, k.B, k.C, k.D)]
    return _conditioned_cached((n,) + tuple(x.tobytes() for x in arrs))


def _plant_setup(plant: Any, linear: bool) -> _Setup:
    if isinstance(plant, EHSSParams):
        return _ehss_setup(plant, bool(linear))     # cached: parameters are frozen and hashable
    return _plant_setup_uncached(plant, linear)


@functools.lru_cache(maxsize=128)
def _ehss_setup(plant: EHSSParams, linear: bool) -> _Setup:
    return _plant_setup_uncached(plant, linear)


def _plant_setup_uncached(plant: Any, linear: bool) -> _Setup:
    empty2 = np.zeros((0, 0))
    empty1 = np.zeros(0)
    if isinstance(plant, EHSSParams):
        p = plant
        if not linear:
            from experiments.models.ehss import jacobian
            jx, ju = jacobian(np.zeros(4), p)
            c = np.array([0.0, 0.0, p.A, 0.0])
            # a rigid load's clamped piston states are identically zero: the ODE leaves them out
            keep = slice(2, 4) if p.rigid else slice(0, 4)
            return _Setup(MODE_NONLINEAR, p.kernel_vector(), empty2, empty1, empty1, empty1, p.rigid,
                          tuple(p.state_names), jx[keep, keep].copy(), ju[keep].copy(),
                          c[keep].copy(), p)
        g = linearize(p, load_input=not p.rigid)
        ap = np.asarray(g.A, dtype=float)
        bu = np.asarray(g.B, dtype=float)[:, 0].copy()
        bl = np.asarray(g.B, dtype=float)[:, 1].copy() if g.ninputs > 1 else np.zeros(g.nstates)
        cp = np.asarray(g.C, dtype=float)[0].copy()
        return _Setup(MODE_LINEAR, p.kernel_vector(), ap, bu, bl, cp, p.rigid, tuple(p.state_names),
                      ap, bu, cp, p)
    if isinstance(plant, (control.StateSpace, control.TransferFunction)):
        if isinstance(plant, control.TransferFunction):
            check_finite_tf(plant, "the LTI plant")
        g = control.ss(plant) if isinstance(plant, control.TransferFunction) else plant
        for name in ("A", "B", "C", "D"):
            if not np.all(np.isfinite(np.asarray(getattr(g, name), dtype=float))):
                raise InputError(f"the LTI plant's {name} matrix is not finite")
        if g.ninputs != 1 or g.noutputs != 1:
            raise InputError("an LTI plant must be SISO (u -> F)")
        if not g.isctime():
            raise InputError("an LTI plant must be continuous-time")
        if np.any(np.asarray(g.D, dtype=float) != 0.0):
            raise InputError("the LTI plant must be strictly proper (D = 0): a feedthrough closes "
                             "an algebraic loop with the controller")
        ap = np.asarray(g.A, dtype=float)
        if ap.shape[0] == 0:
            raise InputError("the LTI plant has no states")
        bu = np.asarray(g.B, dtype=float)[:, 0].copy()
        cp = np.asarray(g.C, dtype=float)[0].copy()
        for name, m in (("A", ap), ("B", bu), ("C", cp)):
            if not np.all(np.isfinite(m)):
                raise InputError(f"the plant's {name} matrix is not finite")
        names = tuple(g.state_labels) if len(g.state_labels) == ap.shape[0] else tuple(
            f"x{i}" for i in range(ap.shape[0]))
        return _Setup(MODE_LINEAR, np.zeros(PLANT_LEN), ap, bu, np.zeros(ap.shape[0]), cp, True, names,
                      ap, bu, cp, None)
    raise InputError(f"plant must be EHSSParams or a control.StateSpace/TransferFunction, got "
                     f"{type(plant).__name__}")


@functools.lru_cache(maxsize=256)
def _unit_peaks(key: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Peak closed-loop frequency response from a unit reference / unit load force to each state."""
    npl, nk, jx, ju, c, bl, ak, bk, ck, dk, load_mode = key
    jx = np.frombuffer(jx).reshape(npl, npl)
    ju, c, bl = np.frombuffer(ju), np.frombuffer(c), np.frombuffer(bl)
    ak = np.frombuffer(ak).reshape(nk, nk)
    bk, ck = np.frombuffer(bk), np.frombuffer(ck)
    n = npl + nk
    acl = np.zeros((n, n))
    acl[:npl, :npl] = jx - dk * np.outer(ju, c)
    if nk:
        acl[:npl, npl:] = np.outer(ju, ck)
        acl[npl:, :npl] = -np.outer(bk, c)
        acl[npl:, npl:] = ak
    b_r = np.zeros(n)
    b_r[:npl] = ju * dk
    b_r[npl:] = bk
    if load_mode == 0:          # load force as an output disturbance: enters like -r
        b_l = -b_r
    else:                       # load force in the motion equation
        b_l = np.zeros(n)
        b_l[:npl] = bl
    lam = np.linalg.eigvals(acl)
    mags = np.abs(lam[np.abs(lam) > 0])
    lo = mags.min() if mags.size else 1.0
    hi = mags.max() if mags.size else 1.0
    freqs = np.geomspace(lo * 1e-3, hi * 1e2, 40)
    bmat = np.column_stack([b_r, b_l]).astype(complex)
    mats = 1j * freqs[:, None, None] * np.eye(n)[None] - acl[None]
    with np.errstate(all="ignore"):
        try:
            resp = np.abs(np.linalg.solve(mats, np.broadcast_to(bmat, (freqs.size, n, 2))))
        except np.linalg.LinAlgError:      # a closed-loop pole on the grid: no scaling
            return np.ones(n), np.zeros(n)
    resp = np.where(np.isfinite(resp), resp, 0.0)
    peaks = resp.max(axis=0)
    return peaks[:, 0].copy(), peaks[:, 1].copy()


def state_scales(setup: _Setup, k: control.StateSpace, amplitude: float,
                  load: float) -> np.ndarray:
    """Expected magnitude of each closed-loop state.

    The peak over frequency of the zero-force linearized closed loop's response from the
    reference (and the load force) to the state, times their amplitudes (cached per loop).  Used
    as the state scaling of the integrator (absolute tolerances, divergence test).
    """
    npl = setup.jac_lin.shape[0]
    nk = k.nstates
    arr = lambda m: np.ascontiguousarray(np.asarray(m, dtype=float)).tobytes()
    if setup.load_on_output:
        load_mode, bl = 0, np.zeros(npl)
    else:
        load_mode = 1
        bl = setup.Bl if setup.mode == MODE_LINEAR else np.array([0.0, -1.0 / setup.params.m, 0.0, 0.0])
    key = (npl, nk, arr(setup.jac_lin), arr(setup.ju_lin), arr(setup.c_lin), arr(bl),
           arr(np.asarray(k.A).reshape(nk, nk)), arr(np.asarray(k.B).reshape(nk)),
           arr(np.asarray(k.C).reshape(nk)), float(np.asarray(k.D)[0, 0]), load_mode)
    p_r, p_l = _unit_peaks(key)
    peak = p_r * max(amplitude, 0.0) + p_l * abs(load)
    # states the inputs cannot reach (the clamped x_p, v_p of a rigid load) stay at 0: any
    # positive scale will do for them
    return np.where(peak > 0.0, peak, 1.0)


def stop_grid(t_final: float, n_points: int, breaks: np.ndarray,
               sample_time: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integration stops (0, discontinuities, samples, t_final) with flags, and output times.

    Flag bit 1 marks a discontinuity of the reference/disturbance, bit 2 a controller sample.
    Output times within round-off of a stop are snapped onto it.  Cached (repeated runs and
    sweeps use one grid many times); the arrays returned are fresh copies.
    """
    breaks = np.ascontiguousarray(breaks, dtype=float)
    stops, flags, t_out = _stop_grid_cached(float(t_final), int(n_points), breaks.tobytes(),
                                            None if sample_time is None else float(sample_time))
    return stops.copy(), flags.copy(), t_out.copy()


@functools.lru_cache(maxsize=64)
def _stop_grid_cached(t_final: float, n_points: int, breaks_bytes: bytes,
                      sample_time: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    breaks = np.frombuffer(breaks_bytes)
    tol = 1e-12 * t_final
    t_out = np.linspace(0.0, t_final, n_points)
    cand = [np.array([0.0, t_final]), np.asarray(breaks, dtype=float)]
    fl = [np.zeros(2, dtype=np.int64), np.ones(len(breaks), dtype=np.int64)]
    if sample_time is not None:
        ts = sample_time * np.arange(math.floor(t_final / sample_time * (1 + 1e-12)) + 1)
        ts = ts[ts <= t_final + tol]
        cand.append(ts)
        fl.append(np.full(ts.size, 2, dtype=np.int64))
    allt = np.concatenate(cand)
    allf = np.concatenate(fl)
    order = np.argsort(allt, kind="stable")
    allt, allf = allt[order], allf[order]
    new_group = np.concatenate([[True], np.diff(allt) > tol])
    gid = np.cumsum(new_group) - 1
    stops = allt[new_group]
    flags = np.zeros(stops.size, dtype=np.int64)
    np.bitwise_or.at(flags, gid, allf)
    stops[-1] = t_final
    stops[0] = 0.0
    # snap outputs onto stops
    idx = np.clip(np.searchsorted(stops, t_out), 0, stops.size - 1)
    for cand_idx in (idx, np.clip(idx - 1, 0, stops.size - 1)):
        close = np.abs(stops[cand_idx] - t_out) <= tol
        t_out[close] = stops[cand_idx][close]
    return stops, flags, t_out


def _real_number(x: Any) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def check_common(t_final: float, rtol: float, n_points: int, sample_time: float | None) -> None:
    if not (_real_number(t_final) and math.isfinite(t_final) and t_final > 0):
        raise InputError(f"t_final = {t_final!r} must be a finite positive time [s]")
    if not (_real_number(rtol) and math.isfinite(rtol) and 1e-14 <= rtol < 1e-1):
        raise InputError(f"rtol = {rtol!r} must be a number in [1e-14, 0.1)")
    if not _real_number(n_points) or int(n_points) != n_points or n_points < 2:
        raise InputError(f"n_points = {n_points!r} must be an integer >= 2")
    if sample_time is not None and not (_real_number(sample_time) and math.isfinite(sample_time)
                                        and 0 < sample_time <= t_final):
        raise InputError(f"sample_time = {sample_time!r} must be a number in (0, t_final]")


def _saturation_vector(saturation: Any) -> np.ndarray:
    if saturation is None:
        return saturation_vector()
    if np.isscalar(saturation):
        s = float(saturation)
        if not (s > 0 and math.isfinite(s)):
            raise InputError(f"saturation = {saturation!r} must be a positive limit |u| <= s")
        return saturation_vector(-s, s)
    try:
        lo, hi = (float(v) for v in saturation)
    except (TypeError, ValueError):
        raise InputError(f"saturation must be a positive number or a (low, high) pair, got "
                         f"{saturation!r}") from None
    if not (lo < hi) or math.isnan(lo) or math.isnan(hi):
        raise InputError(f"saturation = {saturation!r} needs low < high")
    return saturation_vector(lo, hi)


#: Largest ADC resolution accepted (bits); beyond it double precision no longer resolves the LSB.
MAX_ADC_BITS = 32
#: Largest computation delay accepted, in samples.
MAX_DELAY_SAMPLES = 1000


def _digital_io(sample_time: float | None, adc_bits: Any, adc_range: Any, delay_samples: Any) -> np.ndarray:
    """The checked ``DIO_*`` vector of :func:`simulate`'s ADC and computation-delay arguments."""
    if not (_real_number(delay_samples) and int(delay_samples) == delay_samples
            and 0 <= delay_samples <= MAX_DELAY_SAMPLES):
        raise InputError(f"delay_samples = {delay_samples!r} must be a whole number of samples in "
                         f"0..{MAX_DELAY_SAMPLES}")
    if adc_bits is None:
        if adc_range is not None:
            raise InputError("adc_range is given without adc_bits: give the ADC's resolution too")
        lo = hi = 0.0
    else:
        if isinstance(adc_bits, (bool, np.bool_)) or not isinstance(adc_bits, (int, np.integer)) or not (
                1 <= adc_bits <= MAX_ADC_BITS):
            raise InputError(f"adc_bits = {adc_bits!r} must be an integer in 1..{MAX_ADC_BITS} (the ADC's "
                             "resolution in bits)")
        if adc_range is None:
            raise InputError("adc_bits needs adc_range: the force sensor's range [N], R for ±R or (low, high)")
        if _real_number(adc_range):
            lo, hi = -float(adc_range), float(adc_range)
        else:
            try:
                lo, hi = (float(v) for v in adc_range)
            except (TypeError, ValueError):
                raise InputError(f"adc_range must be a positive number R (±R) or a (low, high) pair, got "
                                 f"{adc_range!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InputError(f"adc_range = {adc_range!r} needs finite low < high (a positive R for ±R)")
    if sample_time is None and (adc_bits is not None or delay_samples):
        raise InputError("adc_bits and delay_samples need a digital controller: give sample_time")
    return digital_io_vector(None if adc_bits is None else int(adc_bits), lo, hi, int(delay_samples))


def as_reference(reference: Any) -> Reference:
    if isinstance(reference, Reference):
        return reference
    if isinstance(reference, str):
        return Reference(kind=reference)  # type: ignore[arg-type]
    raise InputError(f"reference must be a Reference or one of {sorted(REF_KINDS)}, got "
                     f"{reference!r}")


def _fail_message(status: int, t_fail: float, z: np.ndarray, names: tuple[str, ...],
                  npl: int) -> str:
    text = _STATUS_TEXT.get(status, f"integrator status {status}").format(
        pf=PRESSURE_LIMIT_FACTOR, ms=MAX_STEPS)
    parts = ", ".join(f"{nm}={v:.6g}" for nm, v in zip(names, z[:npl]))
    ctrl = z[npl:]
    cs = f"; controller state [{', '.join(f'{v:.6g}' for v in ctrl)}]" if ctrl.size else ""
    return (f"simulation stopped at t = {t_fail:.9g} s: {text}; plant state {parts}{cs}. "
            "Check closed-loop stability, the reference amplitude against the stall force "
            "A*Ps, or add saturation")


def flow_clamped(setup: _Setup, z: np.ndarray) -> np.ndarray:
    """Where the valve flow is saturated (:func:`experiments.models.ehss.flow_saturated`), for recorded states ``z``
    (rows = output times); all False for a linear plant."""
    if setup.mode != MODE_NONLINEAR:
        return np.zeros(z.shape[0], dtype=bool)
    npl = setup.jac_lin.shape[0]
    x3, x4 = z[:, npl - 2], z[:, npl - 1]
    ps = setup.params.Ps
    return (x4 != 0) & (ps - np.sign(x4) * x3 < ORIFICE_TRANSITION * ps)


# ------------------------------------------------------------------------------ simulate



def tustin_equivalent(kd: control.StateSpace) -> control.StateSpace:
    """The continuous controller whose Tustin discretisation at ``kd.dt`` is ``kd``:
    ``K(s) = K_d((1 + sT/2)/(1 − sT/2))``; ``A_c = (2/T)(A + I)⁻¹(A − I)``, ``B_c = (2/√T)(A + I)⁻¹B``,
    ``C_c = (2/√T) C (A + I)⁻¹``, ``D_c = D − C(A + I)⁻¹B`` (Franklin, Powell & Workman, *Digital Control of
    Dynamic Systems*, 3rd ed., §6.3.1).  ``None`` when ``kd`` has a pole at ``z = −1`` (no continuous image).

    Examples
    --------
    >>> k = tustin_equivalent(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1))
    >>> round(float(k.A[0, 0]), 6), round(float(k.dcgain()), 6)
    (-6.666667, 2.0)
    """
    a, b, c, d = (np.asarray(m, dtype=float) for m in (kd.A, kd.B, kd.C, kd.D))
    n = a.shape[0]
    if n == 0:
        return control.ss([], [], [], d)
    T = float(kd.dt)
    e = a + np.eye(n)
    if np.linalg.cond(e) > 1e12:
        return None
    eb = np.linalg.solve(e, b)
    ce = np.linalg.solve(e.T, c.T).T
    g = 2.0 / math.sqrt(T)
    return control.ss(2.0 / T * np.linalg.solve(e, a - np.eye(n)), g * eb, g * ce, d - c @ eb)


def loop_prologue(params: Any, controller: Any, linear: bool, saturation: Any) -> tuple:
    """What :func:`simulate` and :func:`simulate_reference` both need: the prepared controller (and its time
    map), the plant setup, the saturation vector, the sizes and the controller matrices as flat arrays.
    Continuous controllers only (:func:`controller_statespace`)."""
    k, t_map = _prepared_controller(controller_statespace(controller))
    lin = bool(linear) or not isinstance(params, EHSSParams)
    setup = _plant_setup(params, lin)
    satp = _saturation_vector(saturation)
    npl = setup.jac_lin.shape[0]
    nk = k.nstates
    ak = np.ascontiguousarray(np.asarray(k.A, dtype=float).reshape(nk, nk))
    bk = np.ascontiguousarray(np.asarray(k.B, dtype=float).reshape(nk))
    ck = np.ascontiguousarray(np.asarray(k.C, dtype=float).reshape(nk))
    dk = float(np.asarray(k.D, dtype=float)[0, 0])
    return k, t_map, lin, setup, satp, npl, nk, ak, bk, ck, dk


def simulate(params: EHSSParams | control.LTI, controller: Any, reference: Reference | str,
             t_final: float, *, linear: bool = False, disturbance: Disturbance | None = None,
             sample_time: float | None = None, saturation: float | tuple[float, float] | None = None,
             rtol: float = DEFAULT_RTOL, n_points: int = DEFAULT_POINTS,
             discretization: Literal["tustin", "zoh"] | None = None,
             max_step: float | None = None, adc_bits: int | None = None,
             adc_range: float | tuple[float, float] | None = None,
             delay_samples: int = 0) -> SimulationResult:
    """Simulate the force loop u = K (r - F) around the EHSS, starting at rest (zero force).

    Parameters
    ----------
    params : EHSSParams or control.StateSpace/TransferFunction
        The physical model (nonlinear Eq. 6, or its zero-force linearization with
        ``linear=True``), or directly an LTI plant F/u such as :func:`experiments.models.ehss.paper_plant`.
    controller : control.StateSpace, TransferFunction, HinfDesign or PIDResult
        SISO, acting on e = r - F: continuous time, or discrete time with a sample time (``dt > 0``, e.g.
        :func:`hinf_lmi.mixsyn_discrete`'s or :func:`hinf_lmi.discretize_controller`'s), which is run as given
        — ``u[k] = C x[k] + D e[k]``, ``x[k+1] = A x[k] + B e[k]`` at ``t = k dt`` — at its own rate.
    reference : Reference or str
        A string gives that kind with amplitude 1 N, period 1 s.
    t_final : float
        Horizon [s].
    linear : bool
        Simulate the linearization at rest instead of the nonlinear model.
    disturbance : Disturbance, optional
    sample_time : float, optional
        Run the controller digitally with this period (``discretization``) and a ZOH output.  A discrete
        controller runs at its ``dt``: ``sample_time`` may be omitted, and must equal ``dt`` if given.
    saturation : float or (float, float), optional
        Limit of the valve command: |u| <= s, or low <= u <= high.
    rtol : float
        Relative tolerance of the integrator.
    n_points : int
        Number of equally spaced output samples on [0, t_final].
    discretization : {"tustin", "zoh"}, optional
        How a continuous controller is discretised with ``sample_time`` (:func:`control.sample_system`;
        default Tustin); not for a discrete controller.
    max_step : float, optional
        Largest integrator step [s] (the output spacing bounds it anyway).
    adc_bits : int, optional
        Digital controller only: quantise the force sample with a ``2**adc_bits``-level ADC on
        ``adc_range`` (LSB = range / 2**adc_bits, mid-tread, clamped to the range).
    adc_range : float or (float, float), optional
        The force sensor's range [N]: R for ±R, or (low, high).
    delay_samples : int
        Digital controller only: computation delay, the command computed at sample k is applied from
        sample k + delay_samples (zero before).

    Returns
    -------
    SimulationResult

    Raises
    ------
    InputError
        For a bad argument, including a discrete controller with a ``sample_time`` other than its ``dt`` or
        with ``discretization``.
    SimulationError
        If the loop diverges or the nonlinear model leaves its physical range; the message names
        the time and the state.
    """
    ref = as_reference(reference)
    dist = disturbance if disturbance is not None else Disturbance()
    if not isinstance(dist, Disturbance):
        raise InputError(f"disturbance must be a Disturbance, got {type(disturbance).__name__}")
    given = controller_statespace(controller, allow_discrete=True)
    discrete = is_discrete_controller(given)
    if discrete:
        sample_time = _discrete_sample_time(given, sample_time, discretization)
    check_common(t_final, rtol, n_points, sample_time)
    t_final, rtol = float(t_final), float(rtol)
    if discretization is None:
        discretization = "tustin"
    if discretization not in ("tustin", "zoh"):
        raise InputError(f"discretization = {discretization!r}; use 'tustin' or 'zoh'")
    diop = _digital_io(sample_time, adc_bits, adc_range, delay_samples)
    if discrete:
        # the difference equation as given; its Tustin equivalent only sets the plant states' scales
        kd = given
        kc = tustin_equivalent(kd)
        k = kc if kc is not None else control.ss([], [], [], np.asarray(kd.D, dtype=float))
        lin = bool(linear) or not isinstance(params, EHSSParams)
        setup = _plant_setup(params, lin)
        satp = _saturation_vector(saturation)
        npl, nk = setup.jac_lin.shape[0], kd.nstates
        ak, bk, ck, dk = np.zeros((0, 0)), np.zeros(0), np.zeros(0), 0.0
        t_map = np.eye(nk)
    else:
        k, t_map, lin, setup, satp, npl, nk, ak, bk, ck, dk = loop_prologue(params, given, linear, saturation)
        kd = None if sample_time is None else control.sample_system(k, float(sample_time), method=discretization)
    cont = sample_time is None
    if cont:
        ad, bd, cd, dd = np.zeros((0, 0)), np.zeros(0), np.zeros(0), 0.0
    else:
        ad = np.ascontiguousarray(np.asarray(kd.A, dtype=float).reshape(nk, nk))
        bd = np.ascontiguousarray(np.asarray(kd.B, dtype=float).reshape(nk))
        cd = np.ascontiguousarray(np.asarray(kd.C, dtype=float).reshape(nk))
        dd = float(np.asarray(kd.D, dtype=float)[0, 0])
    scales = state_scales(setup, k, ref.peak, dist.load_force)
    breaks = np.unique(np.concatenate([ref.breakpoints(t_final), dist.breakpoints(t_final)]))
    stops, flags, t_rec = stop_grid(t_final, int(n_points), breaks, sample_time)
    n_out = t_rec.size
    nz = npl + (nk if cont else 0)
    z0 = np.zeros(nz)
    xk0 = np.zeros(nk)
    sc = np.ascontiguousarray(scales[:nz])
    atol = np.full(nz, ATOL_FACTOR * float(rtol))
    zmax = np.full(nz, DIVERGENCE_FACTOR)
    distp = disturbance_vector(dist.load_force, dist.load_time, dist.state_gain, dist.state_time,
                               setup.load_on_output)
    P = kernels.pack(setup.mode, setup.pp, setup.Ap, setup.Bu, setup.Bl, setup.Cp,
                ak if cont else np.zeros((0, 0)), bk if cont else np.zeros(0),
                ck if cont else np.zeros(0), dk if cont else 0.0, cont, ref.kernel_vector(), distp,
                satp, diop)
    out_z = np.zeros((n_out, npl + nk))
    out_samples = np.zeros((0 if cont else int(np.count_nonzero(flags[:-1] & 2)), SMP_LEN))
    out_aux = np.zeros((AUX_LEN, n_out))     # rows: AUX_*
    stats = np.zeros(ST_LEN, dtype=np.int64)
    fstats = np.zeros(FST_LEN)
    fail_z = np.zeros(nz)
    pmax = PRESSURE_LIMIT_FACTOR * (setup.params.Ps if setup.params is not None else np.inf)
    mstep = np.inf if max_step is None else float(max_step)
    if not mstep > 0:
        raise InputError(f"max_step = {max_step!r} must be > 0")
    t0 = time.perf_counter()
    kernels.integrate(P, ad, bd, cd, dd, sc, z0, xk0, stops, flags, t_rec, atol, float(rtol),
                 mstep, MAX_STEPS + 2 * stops.size, pmax, zmax, out_z, out_aux, stats, fstats, fail_z,
                 out_samples)
    wall = time.perf_counter() - t0
    status = int(stats[ST_STATUS])
    names = setup.state_names
    if status != 0:
        raise SimulationError(_fail_message(status, float(fstats[ST_JAC]), fail_z, names, npl))
    r_arr, f_arr, u_arr, d_arr = out_aux[AUX_R], out_aux[AUX_F], out_aux[AUX_U], out_aux[AUX_D]
    metrics = _metrics(t_rec, r_arr, f_arr, u_arr, ref, 0.02)
    result = SimulationResult(
        t=t_rec, r=r_arr, F=f_arr, u=u_arr, d=d_arr, x=out_z[:, :npl].copy(),
        xk=out_z[:, npl:] @ t_map.T if cont else out_z[:, npl:].copy(),
        state_names=tuple(names), flow_saturated=flow_clamped(setup, out_z), metrics=metrics, linear=lin,
        sample_time=None if cont else float(sample_time), n_steps=int(stats[ST_STEPS]),
        n_rejected=int(stats[ST_REJECTED]), n_rhs=int(stats[ST_RHS]), n_jac=int(stats[ST_JAC]), n_lu=int(stats[ST_LU]),
        n_flow_saturated_steps=int(stats[ST_FLOW_CLAMPED]), n_input_saturated_steps=int(stats[ST_INPUT_SATURATED]),
        first_flow_saturation=None if fstats[ST_STEPS] < 0 else float(fstats[ST_STEPS]),
        min_step=float(fstats[ST_REJECTED]), max_step=float(fstats[ST_RHS]), sim_time_s=wall,
        settings={"rtol": float(rtol), "n_points": int(n_points),
                  "discretization": "discrete controller" if discrete else discretization,
                  "saturation": None if satp[SAT_ON] == 0 else (float(satp[SAT_LOW]), float(satp[SAT_HIGH])),
                  "reference": ref, "disturbance": dist, "adc_bits": adc_bits,
                  "adc_range": None if adc_bits is None else (float(diop[DIO_ADC_LOW]), float(diop[DIO_ADC_HIGH])),
                  "delay_samples": int(delay_samples)},
        samples=None if cont else out_samples,
    )
    for arr in (result.t, result.r, result.F, result.u, result.d, result.x, result.xk,
                result.flow_saturated, *(() if cont else (out_samples,))):
        arr.setflags(write=False)
    return result


#: A requested sample time equal to a discrete controller's dt within this relative tolerance is the same rate
#: (dt = 1/rate computed two ways differs by rounding).
DT_RTOL = 1e-9


def _discrete_sample_time(kd: control.StateSpace, sample_time: Any, discretization: Any) -> float:
    """The sample time of a run of the discrete controller ``kd``: its ``dt``; a different ``sample_time`` or any
    ``discretization`` is refused (one line each)."""
    dt = float(kd.dt)
    if discretization is not None:
        raise InputError(f"discretization = {discretization!r} applies to a continuous controller; this controller is "
                         f"already discrete (dt = {dt:g} s): omit discretization")
    if sample_time is not None:
        if not (_real_number(sample_time) and math.isfinite(sample_time)
                and math.isclose(float(sample_time), dt, rel_tol=DT_RTOL)):
            raise InputError(f"sample_time = {sample_time!r} s differs from the discrete controller's dt = {dt:g} s: "
                             "a discrete controller runs at its own rate (omit sample_time, or discretise the "
                             "continuous controller at the rate you want)")
    return dt


def warm_up() -> float:
    """Load (or compile, the first time ever) the compiled kernel; return the seconds it took.

    The first :func:`simulate` call in a process pays this once; call it to keep it out of a
    timed run.
    """
    t0 = time.perf_counter()
    simulate(EHSSParams.paper_calibrated(), control.ss([], [], [], [[1.0]]), "step", 1e-3,
             n_points=2)
    return time.perf_counter() - t0
