"""Signals of the closed-loop simulation (paper Sec. 5): force references, the load and Sec. 5.3 disturbances.

* references (:class:`Reference`): step, sine, sawtooth, square, each with amplitude, period, offset
  and start delay (sawtooth/square follow :mod:`scipy.signal`), and the step seen through a reference prefilter
  :math:`F(s) = (a \\tau s + 1)/(\\tau s + 1)` (two-degree-of-freedom tracking: the prefilter shapes the command,
  the feedback loop and its robustness are unchanged).  :func:`reference_value` is the one scalar
  definition of r(t) used by both integrators (the compiled kernels njit it);
* disturbances (:class:`Disturbance`):

  - a step *load force* :math:`F_f` of the paper's Eq. 5.  On a mass load it pushes the piston
    (:math:`\\dot x_2 = (\\dots - F_f)/m`).  A rigid load (or a pure LTI plant) has no motion for it
    to act on, so there it is the paper's output disturbance of Eq. 12, :math:`y = F + d`: the
    measured force is :math:`F + F_f`;
  - the paper's *state-dependent disturbance at the plant input* (Sec. 5.3, which does not give
    its formula).  We define it as :math:`d(t) = g\\,F(x(t))` for :math:`t \\ge t_d`, added to the
    valve command, with :math:`F = A x_3` the actuator force (a function of the state
    :math:`x_3 = P_L`).  :func:`section53_disturbance` chooses :math:`g = \\kappa / G(0)`, so that
    :math:`d` equals the fraction :math:`\\kappa` of the command that would hold the present force
    statically.  It is switched on as a step at :math:`t_d` (the paper's "step disturbance").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import control
import numpy as np

from experiments.models.ehss import EHSSParams, linearize
from experiments.simulation.layout import (
    REF_AMPLITUDE,
    REF_CONST,
    REF_DELAY,
    REF_FILTERED_STEP,
    REF_KIND,
    REF_KINDS,
    REF_LEAD,
    REF_LEN,
    REF_OFFSET,
    REF_PERIOD,
    REF_SAWTOOTH,
    REF_SINE,
    REF_STEP,
)
from hinf_lmi.errors import InputError

__all__ = ["Disturbance", "Reference", "reference_value", "section53_disturbance"]


def reference_value(kind: int, amp: float, per: float, off: float, dly: float, lead: float, t: float,
                    tmid: float) -> float:
    """Reference r(t) of kind code ``kind`` (``REF_*`` of :mod:`experiments.simulation.layout`); the piece of a
    piecewise signal is chosen by ``tmid`` (the midpoint of the smooth segment holding ``t``).

    Before the delay every kind equals the offset.  Sawtooth and square follow ``scipy.signal`` (rising ramp
    -A..A; +A then -A).  The filtered step is the step response of ``(lead·per·s + 1)/(per·s + 1)``:
    ``off + amp (1 − (1 − lead) exp(−(t − dly)/per))``.  Plain Python written for numba:
    :mod:`experiments.simulation.kernels` njits it.

    Examples
    --------
    >>> [reference_value(REF_KINDS["square"], 2.0, 1.0, 0.5, 0.0, 0.0, t, t) for t in (0.25, 0.75)]
    [2.5, -1.5]
    >>> round(reference_value(REF_KINDS["filtered_step"], 1.0, 0.5, 0.0, 0.0, 0.0, 0.5, 0.5), 6)
    0.632121
    """
    if kind == REF_CONST or tmid < dly:
        return off
    if kind == REF_STEP:
        return off + amp
    if kind == REF_FILTERED_STEP:
        return off + amp * (1.0 - (1.0 - lead) * math.exp(-(t - dly) / per))
    if kind == REF_SINE:
        return off + amp * math.sin(2.0 * math.pi * (t - dly) / per)
    if kind == REF_SAWTOOTH:
        ph = (t - dly) / per
        k = math.floor((tmid - dly) / per)
        return off + amp * (2.0 * (ph - k) - 1.0)
    # square
    k = math.floor((tmid - dly) / (0.5 * per))
    if k % 2 == 0:
        return off + amp
    return off - amp



def _finite_fields(obj: Any, names: tuple[str, ...]) -> None:
    """Coerce the named fields of a frozen dataclass to finite floats, or raise InputError naming the field."""
    cls = type(obj).__name__
    for name in names:
        v = getattr(obj, name)
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{cls}.{name} must be a number, got {v!r}") from None
        if not math.isfinite(fv):
            raise InputError(f"{cls}.{name} = {v!r} is not finite")
        object.__setattr__(obj, name, fv)


@dataclass(frozen=True)
class Reference:
    """A force reference r(t) [N].

    Parameters
    ----------
    kind : {"step", "sine", "sawtooth", "square", "filtered_step"}
        ``step``: ``offset + amplitude`` from ``delay`` on.  ``filtered_step``: that step through the reference
        prefilter ``(lead·period·s + 1)/(period·s + 1)`` (``period`` is its time constant).  ``sine``:
        ``offset + amplitude*sin(2 pi (t - delay)/period)``.  ``sawtooth``: a ramp rising from
        ``offset - amplitude`` to ``offset + amplitude`` every period.  ``square``:
        ``offset + amplitude`` for the first half-period, ``offset - amplitude`` for the second.
        Every kind equals ``offset`` before ``delay``.
    amplitude, period, offset, delay : float
        [N], [s] (> 0), [N], [s] (>= 0).
    lead : float
        The prefilter's zero as a fraction of its time constant, in [0, 1) (``filtered_step`` only; 0 is the
        first-order lag ``1/(period·s + 1)``).

    Examples
    --------
    >>> r = Reference("filtered_step", 1000.0, period=0.2, lead=0.5)
    >>> [round(float(v), 3) for v in r.value([0.0, 0.2, 10.0])]
    [500.0, 816.06, 1000.0]
    """

    kind: Literal["step", "sine", "sawtooth", "square", "filtered_step"] = "step"
    amplitude: float = 1.0
    period: float = 1.0
    offset: float = 0.0
    delay: float = 0.0
    lead: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in REF_KINDS:
            raise InputError(f"Reference.kind = {self.kind!r}; use one of {sorted(REF_KINDS)}")
        _finite_fields(self, ("amplitude", "period", "offset", "delay", "lead"))
        if self.period <= 0.0:
            raise InputError(f"Reference.period = {self.period!r} must be > 0 s")
        if self.delay < 0.0:
            raise InputError(f"Reference.delay = {self.delay!r} must be >= 0 s")
        if not 0.0 <= self.lead < 1.0:
            raise InputError(f"Reference.lead = {self.lead!r} must be in [0, 1) (the prefilter's zero as a fraction "
                             "of its time constant)")
        if self.lead != 0.0 and self.kind != "filtered_step":
            raise InputError(f"Reference.lead = {self.lead!r} applies to kind 'filtered_step' only, not "
                             f"{self.kind!r}")

    @property
    def code(self) -> int:
        """Kernel code of :attr:`kind`."""
        return REF_KINDS[self.kind]

    def kernel_vector(self) -> np.ndarray:
        """``[kind, amplitude, period, offset, delay, lead]`` for the compiled kernel."""
        v = np.zeros(REF_LEN)
        v[REF_KIND], v[REF_AMPLITUDE], v[REF_PERIOD], v[REF_OFFSET], v[REF_DELAY], v[REF_LEAD] = (
            self.code, self.amplitude, self.period, self.offset, self.delay, self.lead)
        return v

    def breakpoints(self, t_final: float) -> np.ndarray:
        """Times in (0, t_final) where r(t) or its derivative jumps."""
        pts: list[float] = []
        if self.delay > 0.0:
            pts.append(self.delay)
        if self.kind in ("sawtooth", "square"):
            step = self.period if self.kind == "sawtooth" else 0.5 * self.period
            nmax = math.floor((t_final - self.delay) / step) + 1
            pts.extend(self.delay + step * np.arange(1, max(nmax, 0) + 1))
        arr = np.asarray(pts, dtype=float)
        return arr[(arr > 0.0) & (arr < t_final)]

    def value(self, t: Any) -> np.ndarray:
        """r(t), right-continuous at jumps (vectorised)."""
        tt = np.asarray(t, dtype=float)
        out = np.full(tt.shape, self.offset)
        on = tt >= self.delay
        ph = (tt - self.delay) / self.period
        if self.kind == "step":
            out = np.where(on, self.offset + self.amplitude, out)
        elif self.kind == "filtered_step":
            decay = np.exp(-np.maximum(tt - self.delay, 0.0) / self.period)
            out = np.where(on, self.offset + self.amplitude * (1.0 - (1.0 - self.lead) * decay), out)
        elif self.kind == "sine":
            out = np.where(on, self.offset + self.amplitude * np.sin(2 * np.pi * ph), out)
        elif self.kind == "sawtooth":
            frac = ph - np.floor(ph)
            out = np.where(on, self.offset + self.amplitude * (2 * frac - 1), out)
        else:
            half = np.floor(2 * ph) % 2 == 0
            out = np.where(on, np.where(half, self.offset + self.amplitude,
                                        self.offset - self.amplitude), out)
        return out

    @property
    def peak(self) -> float:
        """max |r(t)|."""
        return abs(self.offset) + abs(self.amplitude)


@dataclass(frozen=True)
class Disturbance:
    """Disturbances of the force loop (see the module docstring for the model).

    Parameters
    ----------
    load_force : float
        Step load force [N] (paper Eq. 5 F_f on a mass load; output disturbance of Eq. 12 on a
        rigid load or LTI plant).
    load_time : float
        When the load step occurs [s].
    state_gain : float
        g in d(t) = g F(x(t)) [units of u per N], the state-dependent input disturbance of
        Sec. 5.3.
    state_time : float
        When the state-dependent disturbance is switched on [s].
    """

    load_force: float = 0.0
    load_time: float = 0.0
    state_gain: float = 0.0
    state_time: float = 0.0

    def __post_init__(self) -> None:
        _finite_fields(self, ("load_force", "load_time", "state_gain", "state_time"))
        if self.load_time < 0.0 or self.state_time < 0.0:
            raise InputError("Disturbance.load_time and state_time must be >= 0 s")

    def breakpoints(self, t_final: float) -> np.ndarray:
        """Switching times in (0, t_final)."""
        pts = []
        if self.load_force != 0.0:
            pts.append(self.load_time)
        if self.state_gain != 0.0:
            pts.append(self.state_time)
        arr = np.asarray(pts, dtype=float)
        return arr[(arr > 0.0) & (arr < t_final)]


def _dc_gain(plant: Any) -> float:
    if isinstance(plant, EHSSParams):
        g = linearize(plant)
    elif isinstance(plant, (control.StateSpace, control.TransferFunction)):
        g = plant
    else:
        raise InputError(f"plant must be an EHSSParams or a control.StateSpace/TransferFunction (its DC gain "
                         f"scales the Sec. 5.3 disturbance), got {type(plant).__name__}")
    return float(np.real(control.dcgain(g)))


def section53_disturbance(plant: EHSSParams | control.LTI, *, fraction: float = 0.2,
                          start_time: float = 0.0, load_force: float = 0.0,
                          load_time: float = 0.0) -> Disturbance:
    """The state-dependent input disturbance of the paper's Sec. 5.3, as defined here.

    From ``start_time`` on, the valve command receives :math:`d(t) = \\kappa F(t)/G(0)`, where
    :math:`G(0)` is the DC gain F/u of the plant (linearized at rest): the fraction
    :math:`\\kappa` (``fraction``) of the command that would statically hold the present force.
    :math:`\\kappa > 0` is positive feedback (it erodes the stability margin), :math:`\\kappa < 0`
    negative.

    Parameters
    ----------
    plant : EHSSParams or LTI
        Where G(0) comes from.
    fraction : float
        :math:`\\kappa`, dimensionless.
    start_time : float
        Switch-on time [s].
    load_force, load_time : float
        An optional simultaneous step load force (see :class:`Disturbance`).

    Returns
    -------
    Disturbance
    """
    g0 = _dc_gain(plant)
    if not math.isfinite(g0) or g0 == 0.0:
        raise InputError(f"the plant's DC gain {g0!r} is not finite and nonzero; the Sec. 5.3 "
                         "disturbance is scaled by it")
    return Disturbance(load_force=load_force, load_time=load_time,
                       state_gain=float(fraction) / g0, state_time=start_time)
