"""PID baseline for the EHSS force loop: loop-shaping tuning to a crossover and phase margin.

The paper compares its H-infinity controller with "conventional PID" without saying how the PID
was tuned.  The comparison is only meaningful against a PID that is as good as a PID can be on
the plant, so :func:`tune_pid` uses a stated loop-shaping rule (the frequency-domain PID design of
K. J. Astrom and T. Hagglund, *Advanced PID Control*, ISA 2006, ch. 6-7, in its series form):

.. math::

    C(s) = K_c\\,\\Bigl(1 + \\frac{1}{T_i s}\\Bigr)\\,\\frac{1 + T_d s}{1 + T_d s/N}

1. For a crossover :math:`\\omega_c` the integral corner is put a fixed factor below it,
   :math:`T_i = a/\\omega_c` (``integral_ratio`` a = 4, a phase lag of
   :math:`\\arctan(1/a)` = 14 deg at :math:`\\omega_c`).
2. The phase lead still needed for the requested phase margin,
   :math:`\\varphi = -180^\\circ + \\varphi_m - \\angle G(j\\omega_c) + \\arctan(1/a)`, is supplied
   by the filtered derivative (:math:`\\arctan(x) - \\arctan(x/N) = \\varphi`, :math:`x = \\omega_c
   T_d`, the root on the rising branch :math:`x \\le \\sqrt N`); if no lead is needed the PID is a PI
   (:math:`T_d = 0`) and the margin is at least the requested one.
3. :math:`K_c` makes :math:`|L(j\\omega_c)| = 1`.
4. Without an explicit ``crossover`` the rule takes the **highest** :math:`\\omega_c` up to
   ``max_crossover`` (default: the fastest pole or zero of G, beyond which the model is an
   extrapolation) for which the closed loop is stable, the gain margin is at least
   ``gain_margin_db`` (6 dB) and, if ``u_max`` is given, the peak :math:`|u|` of the response to a
   reference step of ``step_amplitude`` stays within ``u_max`` (e.g. the H-infinity design's).

The result reports the achieved crossover, phase and gain margins measured independently on a
dense frequency grid, so that a test can check that the PID meets its own target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
from scipy.optimize import brentq

from hinf_lmi import check_finite_tf
from hinf_lmi.errors import InputError

__all__ = ["PIDLoopMargins", "PIDResult", "loop_margins", "pid_statespace", "tune_pid"]

#: Relative tolerance of the bisection on the crossover frequency.
_CROSSOVER_RTOL = 1e-6


@dataclass(frozen=True)
class PIDLoopMargins:
    """Margins of a SISO loop L = G C measured on a dense grid with root refinement (:func:`loop_margins`).

    The PID tuning's own definitions, which differ from :class:`hinf_lmi.LoopMargins` (from
    :func:`hinf_lmi.margins`): the *highest* gain crossover, the smallest phase margin over *all* gain
    crossovers, and the gain margin over the phase crossovers with ``|L| < 1`` only.

    Attributes
    ----------
    crossover : float
        Highest gain-crossover frequency |L(jw)| = 1 [rad/s] (NaN if none).
    phase_margin : float
        Smallest phase margin over all gain crossovers [deg].
    gain_margin_db : float
        Smallest gain margin over the phase crossovers with |L| < 1 [dB] (inf if none).
    phase_crossover : float
        Where that gain margin is measured [rad/s] (NaN if none).
    peak_sensitivity : float
        max |1/(1 + L(jw))| on the grid.
    stable : bool
        Closed-loop stability from the poles of the feedback interconnection.
    """

    crossover: float
    phase_margin: float
    gain_margin_db: float
    phase_crossover: float
    peak_sensitivity: float
    stable: bool


@dataclass(frozen=True)
class PIDResult:
    """Outcome of :func:`tune_pid`.

    Attributes
    ----------
    controller : control.StateSpace
        u = C(s) e, with ``inputs=['e']``, ``outputs=['u']`` (2 states: integrator, derivative
        filter; 1 for a PI).
    Kp, Ki, Kd, Tf : float
        Parallel form :math:`K_p + K_i/s + K_d s/(T_f s + 1)`.
    Ti, Td, N : float
        Standard (ISA) form :math:`K_p(1 + 1/(T_i s) + T_d s/(1 + T_d s/N))` of the same controller.
    Kc, Ti_series, Td_series, N_series : float
        The series form the rule designs.
    crossover_target, phase_margin_target : float
        Requested (or selected) crossover [rad/s] and phase margin [deg].
    margins : PIDLoopMargins
        Achieved margins.
    peak_u : float
        Peak |u| for a reference step of ``step_amplitude`` on the linear loop.
    step_amplitude : float
    max_crossover : float
        Upper limit of the crossover search [rad/s].
    limited_by : str
        What stopped the crossover search: ``"max_crossover"``, ``"gain_margin"``, ``"u_max"``,
        ``"stability"``, ``"phase_lead"`` or ``"given"`` (explicit crossover).
    rule : str
        One-line statement of the tuning rule.
    """

    controller: control.StateSpace
    Kp: float
    Ki: float
    Kd: float
    Tf: float
    Ti: float
    Td: float
    N: float
    Kc: float
    Ti_series: float
    Td_series: float
    N_series: float
    crossover_target: float
    phase_margin_target: float
    margins: PIDLoopMargins
    peak_u: float
    step_amplitude: float
    max_crossover: float
    limited_by: str
    rule: str

    @property
    def crossover(self) -> float:
        """Achieved gain-crossover frequency [rad/s]."""
        return self.margins.crossover

    @property
    def phase_margin(self) -> float:
        """Achieved phase margin [deg]."""
        return self.margins.phase_margin

    @property
    def gain_margin_db(self) -> float:
        """Achieved gain margin [dB]."""
        return self.margins.gain_margin_db


def pid_statespace(Kp: float, Ki: float, Kd: float = 0.0, Tf: float = 0.0) -> control.StateSpace:
    """Realize :math:`K_p + K_i/s + K_d s/(T_f s + 1)` (Tf > 0 when Kd != 0) as a StateSpace.

    States: the integral of e, and the derivative filter state.
    """
    vals = (Kp, Ki, Kd, Tf)
    if not all(math.isfinite(float(v)) for v in vals):
        raise InputError(f"PID gains must be finite, got Kp={Kp}, Ki={Ki}, Kd={Kd}, Tf={Tf}")
    if Kd != 0.0 and Tf <= 0.0:
        raise InputError("a derivative term needs a filter time constant Tf > 0")
    if Kd == 0.0:
        if Ki == 0.0:
            return control.ss([], [], [], [[Kp]], inputs=["e"], outputs=["u"], name="pid")
        return control.ss([[0.0]], [[1.0]], [[Ki]], [[Kp]], inputs=["e"], outputs=["u"],
                          states=["x_i"], name="pid")
    a = np.array([[0.0, 0.0], [0.0, -1.0 / Tf]])
    b = np.array([[1.0], [1.0]])
    c = np.array([[Ki, -Kd / Tf ** 2]])
    d = np.array([[Kp + Kd / Tf]])
    return control.ss(a, b, c, d, inputs=["e"], outputs=["u"], states=["x_i", "x_f"], name="pid")


def _as_siso_ss(G: Any) -> control.StateSpace:
    if isinstance(G, control.TransferFunction):
        check_finite_tf(G, "the plant G")
        G = control.ss(G)
    if not isinstance(G, control.StateSpace):
        raise InputError(f"G must be a control.StateSpace or TransferFunction, got "
                         f"{type(G).__name__}")
    if G.ninputs != 1 or G.noutputs != 1:
        raise InputError("tune_pid needs a SISO plant")
    if not G.isctime():
        raise InputError("tune_pid needs a continuous-time plant")
    for name in ("A", "B", "C", "D"):
        if not np.all(np.isfinite(np.asarray(getattr(G, name), dtype=float))):
            raise InputError(f"the plant's {name} matrix is not finite")
    return G


def _freqresp(sys: control.StateSpace, w: np.ndarray) -> np.ndarray:
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = a.shape[0]
    if n == 0:
        return np.full(w.shape, complex(d[0, 0]))
    mats = 1j * w[:, None, None] * np.eye(n)[None] - a[None]
    x = np.linalg.solve(mats, np.broadcast_to(b.astype(complex), (w.size, n, 1)))
    return (c @ x)[:, 0, 0] + d[0, 0]


def _characteristic_freqs(sys: control.StateSpace) -> np.ndarray:
    a = np.asarray(sys.A, dtype=float)
    vals = np.abs(np.linalg.eigvals(a)) if a.size else np.zeros(0)
    try:
        z = np.abs(np.asarray(control.zeros(sys)))
    except Exception:  # noqa: BLE001 - pragma: no cover - zeros of a degenerate system
        z = np.zeros(0)
    allv = np.concatenate([vals, z])
    allv = allv[np.isfinite(allv) & (allv > 0)]
    return allv


def loop_margins(G: Any, C: Any, *, n_grid: int = 4000) -> PIDLoopMargins:
    """Crossover, phase margin, gain margin and peak sensitivity of the loop L = G C.

    Evaluated on a log grid spanning four decades beyond the poles/zeros of L, crossings refined
    with Brent's method.
    """
    g = _as_siso_ss(G)
    c = _as_siso_ss(C)
    loop = control.series(c, g)
    freqs = _characteristic_freqs(loop)
    lo = (freqs.min() if freqs.size else 1.0) * 1e-4
    hi = (freqs.max() if freqs.size else 1.0) * 1e4
    w = np.geomspace(lo, hi, n_grid)
    lw = _freqresp(loop, w)
    mag = np.abs(lw)
    phase = np.unwrap(np.angle(lw))

    def logmag(x: float) -> float:
        return math.log(abs(_freqresp(loop, np.array([x]))[0]))

    def phase_at(x: float, ref: float) -> float:
        ph = np.angle(_freqresp(loop, np.array([x]))[0])
        return ph + 2 * math.pi * round((ref - ph) / (2 * math.pi))

    crossings: list[float] = []
    lm = np.log(np.where(mag > 0, mag, 1e-300))
    for i in np.nonzero(np.sign(lm[:-1]) * np.sign(lm[1:]) < 0)[0]:
        crossings.append(brentq(logmag, w[i], w[i + 1], xtol=1e-14 * w[i], rtol=1e-14))
    pms = []
    for wc in crossings:
        ph = phase_at(wc, float(np.interp(wc, w, phase)))
        pm = math.degrees(ph) + 180.0
        pm = (pm + 180.0) % 360.0 - 180.0
        pms.append(pm)
    gms = []
    wpcs = []
    # phase crossovers: unwrapped phase crosses -180 deg + k 360 deg
    shifted = (phase + math.pi) / (2 * math.pi)
    kk = np.floor(shifted)
    for i in np.nonzero(kk[1:] != kk[:-1])[0]:
        level = max(kk[i], kk[i + 1]) * 2 * math.pi - math.pi

        def fph(x: float, level=level, ref=phase[i]) -> float:
            return phase_at(x, ref) - level

        try:
            wpc = brentq(fph, w[i], w[i + 1], xtol=1e-14 * w[i], rtol=1e-14)
        except ValueError:
            wpc = w[i]
        m = abs(_freqresp(loop, np.array([wpc]))[0])
        if m < 1.0:
            gms.append(-20.0 * math.log10(m))
            wpcs.append(wpc)
    s_mag = 1.0 / np.abs(1.0 + lw)
    cl = control.feedback(loop, 1)
    poles = np.linalg.eigvals(np.asarray(cl.A, dtype=float)) if cl.nstates else np.zeros(0)
    stable = bool(np.all(poles.real < 0))
    if gms:
        j = int(np.argmin(gms))
        gm, wpc = gms[j], wpcs[j]
    else:
        gm, wpc = float("inf"), float("nan")
    return PIDLoopMargins(
        crossover=max(crossings) if crossings else float("nan"),
        phase_margin=min(pms) if pms else float("nan"),
        gain_margin_db=gm, phase_crossover=wpc, peak_sensitivity=float(np.max(s_mag)),
        stable=stable)


def _series_at(g: control.StateSpace, wc: float, pm: float, a: float, N: float
               ) -> tuple[float, float, float] | None:
    """Series-form (Kc, Ti, Td) meeting |L(j wc)| = 1 and the phase margin, or None."""
    gj = _freqresp(g, np.array([wc]))[0]
    if gj == 0 or not np.isfinite(gj):
        return None
    theta = math.radians(-180.0 + pm) - np.angle(gj)
    theta = (theta + math.pi) % (2 * math.pi) - math.pi
    ti = a / wc
    lead = theta + math.atan(1.0 / a)
    if lead <= 0.0:
        td = 0.0
    else:
        max_lead = math.asin((N - 1.0) / (N + 1.0))
        if lead >= max_lead * (1 - 1e-9):
            return None
        tl = math.tan(lead)
        q = (1.0 - 1.0 / N)
        x = (q - math.sqrt(q * q - 4.0 * tl * tl / N)) / (2.0 * tl / N)
        td = x / wc
    c0 = (1.0 + 1.0 / (1j * wc * ti)) * (1.0 + 1j * wc * td) / (1.0 + 1j * wc * td / N)
    kc = 1.0 / abs(c0 * gj)
    return kc, ti, td


def _parallel(kc: float, ti: float, td: float, N: float) -> tuple[float, float, float, float]:
    tf = td / N
    ki = kc / ti
    kp = kc * (ti + td - tf) / ti
    kd = kc * td - kp * tf
    return kp, ki, kd, tf


def _peak_u(g: control.StateSpace, c: control.StateSpace, amplitude: float, wc: float) -> float:
    ks = control.feedback(c, g)            # r -> u
    d = float(np.asarray(ks.D, dtype=float)[0, 0])          # u(0+) per unit step
    freqs = _characteristic_freqs(ks)
    slow = freqs.min() if freqs.size else wc
    peak = abs(d)
    # a fast window resolving the crossover dynamics and a long one for the slow tail
    for horizon in (20.0 / wc, min(10.0 / max(slow, 1e-12), 1e5 / wc)):
        t = np.linspace(0.0, horizon, 2001)
        y = np.asarray(control.step_response(ks, t).outputs).reshape(-1)
        peak = max(peak, float(np.max(np.abs(y))))
    return float(abs(amplitude) * peak)


def _design(g: control.StateSpace, wc: float, pm: float, a: float, N: float):
    s = _series_at(g, wc, pm, a, N)
    if s is None:
        return None
    kc, ti, td = s
    if td > 0.0:
        kp, ki, kd, tf = _parallel(kc, ti, td, N)
    else:
        kp, ki, kd, tf = kc, kc / ti, 0.0, 0.0
    ctrl = pid_statespace(kp, ki, kd, tf)
    return (kc, ti, td), (kp, ki, kd, tf), ctrl


def tune_pid(G: Any, *, crossover: float | None = None, phase_margin: float = 45.0,
             gain_margin_db: float = 6.0, u_max: float | None = None, step_amplitude: float = 1.0,
             max_crossover: float | None = None, integral_ratio: float = 4.0,
             derivative_filter: float = 10.0, search_decades: float = 6.0,
             n_candidates: int = 80) -> PIDResult:
    """Tune a PID with derivative filter by loop shaping (rule in the module docstring).

    Parameters
    ----------
    G : control.StateSpace or TransferFunction
        SISO plant u -> F, continuous time (e.g. Eq. 11, :func:`experiments.models.ehss.paper_plant`).
    crossover : float, optional
        Gain-crossover frequency [rad/s].  ``None``: the highest admissible one (see notes).
    phase_margin : float
        Requested phase margin [deg], in (0, 90).
    gain_margin_db : float
        Smallest admissible gain margin [dB] (crossover search only).
    u_max : float, optional
        Largest admissible peak |u| for a reference step of ``step_amplitude`` (crossover search
        only).
    step_amplitude : float
        Step size used for :attr:`PIDResult.peak_u`.
    max_crossover : float, optional
        Upper limit of the crossover search [rad/s]; default: the largest |pole| or |zero| of G.
    integral_ratio : float
        a = w_c T_i (> 1).
    derivative_filter : float
        N, the derivative filter ratio (> 1).
    search_decades : float
        How many decades below ``max_crossover`` the search extends.
    n_candidates : int
        Number of log-spaced crossover candidates scanned.

    Returns
    -------
    PIDResult

    Raises
    ------
    InputError
        For a bad argument, or if no crossover satisfies the constraints (the message says
        which constraint to relax).
    """
    g = _as_siso_ss(G)
    if not (0.0 < phase_margin < 90.0):
        raise InputError(f"phase_margin = {phase_margin!r} must lie in (0, 90) degrees")
    if not integral_ratio > 1.0:
        raise InputError(f"integral_ratio = {integral_ratio!r} must be > 1")
    if not derivative_filter > 1.0:
        raise InputError(f"derivative_filter = {derivative_filter!r} must be > 1")
    if u_max is not None and not (u_max > 0 and math.isfinite(u_max)):
        raise InputError(f"u_max = {u_max!r} must be a positive number")
    if not (math.isfinite(step_amplitude) and step_amplitude != 0):
        raise InputError(f"step_amplitude = {step_amplitude!r} must be finite and nonzero")
    a, N = float(integral_ratio), float(derivative_filter)
    freqs = _characteristic_freqs(g)
    if max_crossover is None:
        if not freqs.size:
            raise InputError("G has no poles or zeros to bound the crossover; give max_crossover")
        max_crossover = float(freqs.max())
    if not (max_crossover > 0 and math.isfinite(max_crossover)):
        raise InputError(f"max_crossover = {max_crossover!r} must be a positive number")
    rule = (f"series PID, Ti = {a:g}/wc, derivative filter N = {N:g}, lead for PM = "
            f"{phase_margin:g} deg, |L(j wc)| = 1; ")

    def evaluate(wc: float):
        des = _design(g, wc, phase_margin, a, N)
        if des is None:
            return None, "phase_lead"
        series, par, ctrl = des
        mg = loop_margins(g, ctrl)
        if not mg.stable:
            return (series, par, ctrl, mg, None), "stability"
        if mg.gain_margin_db < gain_margin_db:
            return (series, par, ctrl, mg, None), "gain_margin"
        pu = None
        if u_max is not None:
            pu = _peak_u(g, ctrl, step_amplitude, wc)
            if pu > u_max:
                return (series, par, ctrl, mg, pu), "u_max"
        return (series, par, ctrl, mg, pu), None

    if crossover is not None:
        if not (crossover > 0 and math.isfinite(crossover)):
            raise InputError(f"crossover = {crossover!r} must be a positive frequency")
        des = _design(g, float(crossover), phase_margin, a, N)
        if des is None:
            raise InputError(
                f"at crossover {crossover:g} rad/s the plant needs more phase lead than a PID "
                f"with N = {N:g} gives; lower the crossover or the phase margin")
        series, par, ctrl = des
        mg = loop_margins(g, ctrl)
        wc_sel, limited = float(crossover), "given"
        rule += f"crossover given ({crossover:g} rad/s)"
    else:
        cands = np.geomspace(max_crossover, max_crossover * 10.0 ** (-float(search_decades)),
                            int(n_candidates))
        best = None
        reason_above = None
        idx = -1
        for i, wc in enumerate(cands):
            out, why = evaluate(float(wc))
            if why is None:
                best, idx = (float(wc), out), i
                break
            reason_above = why
        if best is None:
            raise InputError(
                f"no crossover in [{cands[-1]:g}, {cands[0]:g}] rad/s meets the constraints "
                f"(last failure: {reason_above}); relax u_max/gain_margin_db or phase_margin")
        wc_sel, out = best
        limited = "max_crossover"
        if idx > 0:
            # bisect between the feasible candidate and the infeasible one above it
            lo_w, hi_w = wc_sel, float(cands[idx - 1])
            limited = reason_above or "max_crossover"
            while hi_w / lo_w - 1.0 > _CROSSOVER_RTOL:
                mid = math.sqrt(lo_w * hi_w)
                o2, why2 = evaluate(mid)
                if why2 is None:
                    lo_w, out = mid, o2
                else:
                    hi_w, limited = mid, why2
            wc_sel = lo_w
        series, par, ctrl, mg, _ = out
        rule += (f"highest crossover <= {max_crossover:g} rad/s with a stable loop, "
                 f"GM >= {gain_margin_db:g} dB" + (f", peak |u| <= {u_max:g}" if u_max else ""))
    kc, ti_s, td_s = series
    kp, ki, kd, tf = par
    peak_u = _peak_u(g, ctrl, step_amplitude, wc_sel)
    ti_isa = kp / ki
    td_isa = kd / kp if kp else 0.0
    n_isa = td_isa / tf if tf > 0 else float("inf")
    return PIDResult(
        controller=ctrl, Kp=kp, Ki=ki, Kd=kd, Tf=tf, Ti=ti_isa, Td=td_isa, N=n_isa, Kc=kc,
        Ti_series=ti_s, Td_series=td_s, N_series=N if td_s > 0 else float("inf"),
        crossover_target=wc_sel, phase_margin_target=float(phase_margin), margins=mg,
        peak_u=peak_u, step_amplitude=float(step_amplitude), max_crossover=float(max_crossover),
        limited_by=limited, rule=rule)
