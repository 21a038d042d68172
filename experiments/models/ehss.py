"""Electro-hydraulic servo system (EHSS): physical parameters, nonlinear model, linearization.

The model is the seed paper's Eq. 6 (state-space form of its Eqs. 1-5), with its sign and unit
slips corrected from the physics of a symmetric four-way valve driving a double-acting cylinder
(Merritt, *Hydraulic Control Systems*, Wiley 1967, ch. 5; Alleyne & Hedrick, "Nonlinear adaptive
control of active suspensions", *IEEE Trans. Control Syst. Technol.* 3(1):94-101, 1995):

.. math::

    \\dot x_1 &= x_2 \\\\
    \\dot x_2 &= \\frac{1}{m}\\left(-k x_1 - b x_2 + A x_3 - F_f\\right) \\\\
    \\dot x_3 &= -\\alpha x_2 - \\beta x_3
                 + \\gamma\\, x_4 \\sqrt{P_s - \\mathrm{sgn}(x_4)\\, x_3} \\\\
    \\dot x_4 &= -\\frac{1}{\\tau} x_4 + \\frac{K}{\\tau} u

with piston position :math:`x_1` [m], velocity :math:`x_2` [m/s], load pressure
:math:`x_3 = P_L` [Pa], spool position :math:`x_4 = x_v` [m], valve command :math:`u`, external load
force :math:`F_f` [N] and measured actuator force :math:`F = A x_3` [N] (paper Eq. 5).  The flow
constants are the paper's

.. math::

    \\alpha = \\frac{4\\beta_e A}{V_t},\\quad \\beta = \\frac{4 C_{tm}\\beta_e}{V_t},\\quad
    \\gamma = \\frac{4 C_d \\beta_e w}{V_t\\sqrt{\\rho}},

always derived from the physical quantities (:class:`EHSSParams`), so a change of the bulk modulus
:math:`\\beta_e` or the leakage :math:`C_{tm}` moves every coefficient consistently.  Corrections to
the paper: the piston-flow term enters Eq. 6 with a minus sign (paper Eq. 1: flow into the chamber
is spent on moving the piston), the output is the force :math:`A x_3` alone (the paper's
``y = [1 0 1 0] x`` adds metres to pascals), and the orifice square root of Eq. 2 is
:math:`x_4\\sqrt{P_s - \\mathrm{sgn}(x_4) x_3}` (Eq. 6 prints :math:`\\sqrt{P_s - \\mathrm{sgn}(x_4)
x_3 x_4}`).

Where :math:`P_s - \\mathrm{sgn}(x_4) x_3 \\le 0` the valve cannot push oil against the load
pressure: the flow saturates at zero (the root is clamped, never NaN) and :func:`flow_saturated`
reports it.  Within :data:`ORIFICE_TRANSITION` :math:`\\cdot P_s` of that limit the root is replaced
by the C1 quadratic :math:`\\tfrac32\\Delta p/\\sqrt\\delta - \\tfrac12\\Delta p^2/\\delta^{3/2}`, a
laminar-like transition (the two-regime orifice law of J. Ellman and R. Piche, "A two regime
orifice flow formula for numerical simulation", *J. Dyn. Syst. Meas. Control* 121(4), 1999): the
turbulent law's infinite slope at :math:`\\Delta p = 0` would otherwise stall any implicit
integrator when the actuator is driven against its stall force.  It changes the flow only
within 1e-4 Ps of the stall pressure.

A *rigid* load (``load="rigid"``: the piston is clamped against a stiff environment, the usual
force-control test) removes the motion states (:math:`x_1 \\equiv x_2 \\equiv 0`); the model is then
the pressure/valve pair, whose linearization at zero force is the paper's second-order Eq. 11
exactly (:meth:`EHSSParams.paper_calibrated`).

Linearization (Merritt's valve coefficients): flow gain
:math:`K_q = \\partial Q_L/\\partial x_v = C_d w \\sqrt{(P_s - s x_3)/\\rho}` and flow-pressure
coefficient :math:`K_c = -\\partial Q_L/\\partial P_L = C_d w |x_4| / (2\\sqrt{\\rho (P_s - s x_3)})`
with :math:`s = \\mathrm{sgn}(x_4)`; in the state equation these appear as
:math:`\\partial\\dot x_3/\\partial x_4 = \\gamma\\sqrt{P_s - s x_3} = (4\\beta_e/V_t) K_q` and
:math:`\\partial\\dot x_3/\\partial x_3 = -\\beta - (4\\beta_e/V_t) K_c`.  At :math:`x_4 = 0` the
root is not differentiable unless :math:`x_3 = 0`; the caller picks the branch ``valve_branch=+1``
(flow into chamber 1, :math:`\\sqrt{P_s - x_3}`) or ``-1`` (:math:`\\sqrt{P_s + x_3}`).

Model reduction (:func:`reduce_model`) is square-root balanced truncation / singular-perturbation
approximation with the Enns/Glover bound :math:`\\|G - G_r\\|_\\infty \\le 2\\sum_{i>r}\\sigma_i`
(K. Glover, *Int. J. Control* 39(6):1115-1193, 1984).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import control
import numpy as np
import scipy.linalg

from experiments.models.paper import PAPER_NUM, paper_poles
from hinf_lmi.errors import InputError, ParameterError

__all__ = [
    "EQ6_COEFFICIENTS",
    "ORIFICE_TRANSITION",
    "EHSSParams",
    "OperatingPoint",
    "ReducedModel",
    "eq6_derivatives",
    "eq6_jacobian",
    "flow_coefficients",
    "flow_saturated",
    "jacobian",
    "linearize",
    "nonlinear_system",
    "operating_point",
    "orifice_root",
    "output",
    "psd_sqrt_factor",
    "reduce_model",
    "rhs",
    "scaled_realization",
    "state_names",
]

#: Alleyne & Hedrick (1995) lumped constants: 4 beta_e / V_t [N/m^5], leakage term
#: 4 beta_e C_tm / V_t [1/s] and flow constant 4 beta_e C_d w / (V_t sqrt(rho)) [N/(m^3.5 kg^0.5)].
_AH_FOUR_BETA_OVER_VT = 4.515e13
_AH_LEAKAGE_TERM = 1.0
_AH_FLOW_CONSTANT = 1.545e9

#: Width delta of the laminar transition of the orifice law, as a fraction of Ps (see the module
#: docstring); far below any operating point of interest (1e-4 Ps = 1 kPa for Ps = 10.3 MPa).
ORIFICE_TRANSITION = 1e-4

_MASS_STATES = ("x_p", "v_p", "P_L", "x_v")
_RIGID_STATES = ("P_L", "x_v")


@dataclass(frozen=True)
class EHSSParams:
    """Physical parameters of the electro-hydraulic servo system, SI units.

    The flow constants :attr:`alpha`, :attr:`beta`, :attr:`gamma` of the paper's Eq. 6 are derived
    properties, never stored.  Construct one of the named sets (:meth:`alleyne_hedrick`,
    :meth:`paper_calibrated`) and vary it with :func:`dataclasses.replace`; every construction is
    validated.

    Parameters
    ----------
    beta_e : float
        Effective bulk modulus of the oil [Pa], > 0.
    Vt : float
        Total actuator (both chambers plus lines) volume [m^3], > 0.
    Ctm : float
        Total leakage coefficient [m^3/(s Pa)], >= 0.
    Cd : float
        Orifice discharge coefficient [-], > 0.
    w : float
        Spool area gradient (orifice width per unit spool travel) [m], > 0.
    rho : float
        Oil density [kg/m^3], > 0.
    Ps : float
        Supply pressure [Pa], > 0 (return pressure taken as 0).
    A : float
        Piston (annulus) area [m^2], > 0.
    m : float
        Moving mass [kg], > 0 (unused for a rigid load).
    b : float
        Viscous damping [N s/m], >= 0 (unused for a rigid load).
    k : float
        Load stiffness [N/m], >= 0 (unused for a rigid load).
    tau : float
        Servo-valve time constant [s], > 0 (paper Eq. 4).
    K : float
        Servo-valve gain: steady spool travel per unit command [m per unit of u], > 0.
    load : {"mass", "rigid"}
        ``"mass"``: the piston drives the mass-spring-damper of Eq. 5 (4 states).  ``"rigid"``: the
        piston is clamped (x_p = v_p = 0; 2 dynamic states P_L, x_v).
    name : str
        A label for reports.

    Raises
    ------
    ParameterError
        If a parameter is NaN, infinite, or outside its physical range (the message names it).
    """

    beta_e: float
    Vt: float
    Ctm: float
    Cd: float
    w: float
    rho: float
    Ps: float
    A: float
    m: float
    b: float
    k: float
    tau: float
    K: float
    load: Literal["mass", "rigid"] = "mass"
    name: str = field(default="custom", compare=False)

    _POSITIVE = ("beta_e", "Vt", "Cd", "w", "rho", "Ps", "A", "m", "tau", "K")
    _NONNEGATIVE = ("Ctm", "b", "k")
    _UNITS: ClassVar[dict[str, str]] = {
        "beta_e": "Pa", "Vt": "m^3", "Ctm": "m^3/(s Pa)", "Cd": "-", "w": "m", "rho": "kg/m^3",
        "Ps": "Pa", "A": "m^2", "m": "kg", "b": "N s/m", "k": "N/m", "tau": "s",
        "K": "m per unit of u",
    }

    def __post_init__(self) -> None:
        for fname in self._POSITIVE + self._NONNEGATIVE:
            value = getattr(self, fname)
            try:
                if isinstance(value, (bool, np.bool_, str, bytes)):
                    raise TypeError   # True, "1e9": not a physical value (float() would accept them)
                v = float(value)
            except (TypeError, ValueError):
                raise ParameterError(
                    f"EHSSParams.{fname} must be a real number [{self._UNITS[fname]}], got {value!r}"
                ) from None
            if not math.isfinite(v):
                raise ParameterError(
                    f"EHSSParams.{fname} = {value!r} is not finite; give a finite value in "
                    f"{self._UNITS[fname]}"
                )
            if fname in self._POSITIVE and v <= 0.0:
                raise ParameterError(
                    f"EHSSParams.{fname} = {v!r} is nonphysical: it must be > 0 [{self._UNITS[fname]}]"
                )
            if fname in self._NONNEGATIVE and v < 0.0:
                raise ParameterError(
                    f"EHSSParams.{fname} = {v!r} is nonphysical: it must be >= 0 "
                    f"[{self._UNITS[fname]}]"
                )
            object.__setattr__(self, fname, v)
        if self.load not in ("mass", "rigid"):
            raise ParameterError(f"EHSSParams.load = {self.load!r}; use 'mass' or 'rigid'")

    # ------------------------------------------------------------------ derived coefficients
    @property
    def alpha(self) -> float:
        """Piston-flow coefficient :math:`4\\beta_e A / V_t` [Pa/m] (paper Eq. 6)."""
        return 4.0 * self.beta_e * self.A / self.Vt

    @property
    def beta(self) -> float:
        """Leakage coefficient :math:`4 C_{tm}\\beta_e / V_t` [1/s] (paper Eq. 6)."""
        return 4.0 * self.Ctm * self.beta_e / self.Vt

    @property
    def gamma(self) -> float:
        """Valve-flow coefficient :math:`4 C_d \\beta_e w / (V_t\\sqrt{\\rho})` [Pa^0.5/(m s)] (Eq. 6)."""
        return 4.0 * self.Cd * self.beta_e * self.w / (self.Vt * math.sqrt(self.rho))

    @property
    def hydraulic_stiffness(self) -> float:
        """Oil-column stiffness :math:`4\\beta_e A^2 / V_t` [N/m]."""
        return self.alpha * self.A

    @property
    def max_force(self) -> float:
        """Stall force :math:`A P_s` [N]: the largest steady force the actuator can hold."""
        return self.A * self.Ps

    @property
    def rigid(self) -> bool:
        """True for a clamped piston (``load == "rigid"``)."""
        return self.load == "rigid"

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the dynamic states of this load model (as used by :func:`linearize`)."""
        return _RIGID_STATES if self.rigid else _MASS_STATES

    @functools.cached_property
    def coefficients(self) -> tuple[float, ...]:
        """The Eq. 6 coefficients as floats in the order of :data:`EQ6_COEFFICIENTS` (rigid: 1.0 or 0.0)."""
        return tuple((1.0 if self.rigid else 0.0) if n == "rigid" else float(getattr(self, n))
                     for n in EQ6_COEFFICIENTS)

    def kernel_vector(self) -> np.ndarray:
        """Pack the coefficients for the compiled simulation kernel.

        Layout: :data:`EQ6_COEFFICIENTS`, ``[A, m, b, k, alpha, beta, gamma, Ps, tau, K, rigid]``.
        """
        return np.array(self.coefficients, dtype=float)

    # ------------------------------------------------------------------ named parameter sets
    @classmethod
    def alleyne_hedrick(cls) -> EHSSParams:
        """The literature set behind this model family (Alleyne & Hedrick 1995).

        Alleyne & Hedrick (IEEE TCST 3(1), 1995), reused by Lin & Kanellakopoulos (IEEE Control
        Syst. Mag. 17(3), 1997), give only lumped constants: :math:`4\\beta_e/V_t` = 4.515e13 N/m^5,
        leakage term :math:`4\\beta_e C_{tm}/V_t` = 1 s^-1, flow constant
        :math:`4\\beta_e C_d w/(V_t\\sqrt\\rho)` = 1.545e9, :math:`P_s` = 10 342 500 Pa (1500 psi),
        :math:`A` = 3.35e-4 m^2.  The individual quantities are split as follows (our choices):

        * :math:`\\beta_e` = 1.0e9 Pa, a typical effective bulk modulus of mineral oil with some
          entrained air; then :math:`V_t = 4\\beta_e/4.515\\mathrm{e}13` = 8.86e-5 m^3 (88.6 cm^3).
        * :math:`C_{tm} = 1/4.515\\mathrm{e}13` = 2.21e-14 m^3/(s Pa), so that :math:`\\beta` = 1 s^-1.
        * :math:`C_d` = 0.6 (sharp-edged orifice), :math:`\\rho` = 850 kg/m^3 (mineral oil); then
          :math:`w` = 1.66e-3 m reproduces the flow constant 1.545e9.
        * Load: :math:`m` = 290 kg, :math:`b` = 1000 N s/m, :math:`k` = 16 812 N/m, the sprung mass,
          suspension damper and spring of the same quarter-car studies (``load="mass"``).
        * Valve: the sources disagree on the time constant (1/30 s and 3 ms).  We take
          :math:`\\tau` = 3 ms: it is a typical servo-valve time constant (about 50 Hz bandwidth),
          and it keeps the valve pole (333 rad/s) of the same order as the paper-calibrated one
          (563 rad/s), so the physical model and the paper's Eq. 11 can be compared side by side;
          with 1/30 s the valve (30 rad/s) would sit far below the hydraulic resonance (132 rad/s)
          and dominate everything.
        * :math:`K` = 1e-4 m/V: a +/-10 V command strokes the spool +/-1 mm, i.e. a no-load flow
          of :math:`C_d w \\sqrt{P_s/\\rho}` x 1 mm = 1.1e-4 m^3/s (6.6 L/min), a small servo valve;
          u is then in volts.

        Returns
        -------
        EHSSParams
        """
        beta_e = 1.0e9
        vt = 4.0 * beta_e / _AH_FOUR_BETA_OVER_VT
        cd, rho = 0.6, 850.0
        w = _AH_FLOW_CONSTANT / _AH_FOUR_BETA_OVER_VT * math.sqrt(rho) / cd
        return cls(
            beta_e=beta_e, Vt=vt, Ctm=_AH_LEAKAGE_TERM / _AH_FOUR_BETA_OVER_VT, Cd=cd, w=w,
            rho=rho, Ps=10_342_500.0, A=3.35e-4, m=290.0, b=1000.0, k=16_812.0, tau=3.0e-3,
            K=1.0e-4, load="mass", name="alleyne_hedrick",
        )

    @classmethod
    def paper_calibrated(cls) -> EHSSParams:
        """A physical set whose linearization reproduces the paper's Eq. 11 exactly.

        Mapping.  With the piston clamped (rigid load) the model is the pressure/valve pair
        :math:`\\dot x_3 = -\\beta x_3 + \\gamma x_4\\sqrt{P_s - \\mathrm{sgn}(x_4) x_3}`,
        :math:`\\dot x_4 = (K u - x_4)/\\tau`, whose linearization at a steady force is

        .. math::

            \\frac{F(s)}{u(s)} = \\frac{A\\,(4\\beta_e/V_t)\\,K_q\\,K}{(\\tau s + 1)(s + \\beta')},
            \\qquad \\beta' = \\frac{4\\beta_e}{V_t}\\,(C_{tm} + K_c),

        the shape of Eq. 11, :math:`0.0119/((s + p_f)(s + p_s))` with :math:`p_f` = 563.3268 s^-1,
        :math:`p_s` = 0.0032113 s^-1.  We linearize at zero force (x = 0, u = 0): there the
        spool is centred, so :math:`K_c = 0` and there is no sgn branch, and
        :math:`K_q = C_d w\\sqrt{P_s/\\rho}`.  Hence

        * :math:`\\tau = 1/p_f` = 1.775 ms: the fast pole is the servo valve (a plausible one);
        * :math:`\\beta' = \\beta = 4 C_{tm}\\beta_e/V_t = p_s`: the slow pole is the pressure
          pole set by leakage alone, :math:`C_{tm} = p_s V_t/(4\\beta_e)` = 7.11e-17 m^3/(s Pa),
          an almost leak-free actuator (311 s time constant);
        * the hydraulics (:math:`\\beta_e, V_t, C_d, w, \\rho, P_s, A`) are Alleyne & Hedrick's
          (:meth:`alleyne_hedrick`), so :math:`\\gamma` = 1.545e9;
        * the numerator :math:`A\\gamma\\sqrt{P_s} K/\\tau` = 0.0119 fixes
          :math:`K = 0.0119\\,\\tau/(A\\gamma\\sqrt{P_s})` = 1.27e-14 m per unit of u.

        Units of u.  The DC gain 0.0119/1.809 = 6.58e-3 N per unit of u is only reachable if one
        unit of u moves the spool by 1.27e-14 m: on the 0.1 mm/V valve driver of
        :meth:`alleyne_hedrick` that is 1.27e-10 V, so Eq. 11's u is measured in units of about
        0.13 nV (no plausible valve gain in V, mA or m gives Eq. 11 with F in newtons).  The
        model is otherwise physical; forces of order :attr:`max_force` = 3.46 kN need u ~ 1e5-1e6.

        Away from zero force the model departs from Eq. 11 as physics dictates: :math:`K_q` falls
        as :math:`\\sqrt{1 - |F|/(A P_s)}` and :math:`K_c > 0` moves the slow pole.  Sweeps of
        :math:`\\beta_e` or :math:`C_{tm}` with :func:`dataclasses.replace` move :math:`\\beta'`
        and the high-frequency gain consistently (the DC gain
        :math:`A C_d w\\sqrt{P_s/\\rho} K / C_{tm}` does not depend on :math:`\\beta_e`).

        Returns
        -------
        EHSSParams
            ``load="rigid"``; ``m, b, k`` keep the Alleyne-Hedrick values but do not enter.
        """
        base = cls.alleyne_hedrick()
        fast, slow = paper_poles()
        tau = -1.0 / fast
        ctm = -slow * base.Vt / (4.0 * base.beta_e)
        gamma = base.gamma
        gain = PAPER_NUM[0] * tau / (base.A * gamma * math.sqrt(base.Ps))
        return dataclasses.replace(base, Ctm=ctm, tau=tau, K=gain, load="rigid",
                                   name="paper_calibrated")


# ---------------------------------------------------------------------------------- model


def _check_params(params: Any) -> EHSSParams:
    if not isinstance(params, EHSSParams):
        raise InputError(f"params must be an EHSSParams, got {type(params).__name__}")
    return params


def _state_vector(x: Any, name: str = "x") -> np.ndarray:
    arr = np.asarray(x, dtype=float).reshape(-1)
    if arr.shape != (4,):
        raise InputError(f"{name} must hold the 4 states [x_p, v_p, P_L, x_v] of Eq. 6, got shape "
                         f"{np.shape(x)}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} = {arr.tolist()} is not finite")
    return arr


def orifice_root(dp: float, ps: float) -> tuple[float, float]:
    """The orifice pressure factor and its derivative, ``(r(dp), dr/d dp)``.

    :math:`r = \\sqrt{\\Delta p}` for :math:`\\Delta p \\ge \\delta`, the C1 quadratic
    :math:`\\tfrac32\\Delta p/\\sqrt\\delta - \\tfrac12\\Delta p^2/\\delta^{3/2}` on
    :math:`[0, \\delta)` and 0 (saturated flow) below, with :math:`\\delta` =
    :data:`ORIFICE_TRANSITION` :math:`P_s`.
    """
    if dp <= 0.0:
        return 0.0, 0.0
    delta = ORIFICE_TRANSITION * ps
    if dp >= delta:
        root = math.sqrt(dp)
        return root, 0.5 / root
    sd = math.sqrt(delta)
    return 1.5 * dp / sd - 0.5 * dp * dp / (delta * sd), 1.5 / sd - dp / (delta * sd)


def _sgn(v: float) -> float:
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


#: Order of the Eq. 6 coefficients in :meth:`EHSSParams.kernel_vector` (read by the core functions below and by
#: the compiled simulation kernels): ``rigid`` is 1.0 for a rigid load, 0.0 for a mass load.
EQ6_COEFFICIENTS = ("A", "m", "b", "k", "alpha", "beta", "gamma", "Ps", "tau", "K", "rigid")
C_A, C_M, C_B, C_K, C_ALPHA, C_BETA, C_GAMMA, C_PS, C_TAU, C_KV, C_RIGID = range(len(EQ6_COEFFICIENTS))


def eq6_derivatives(c: Any, o: int, x1: float, x2: float, x3: float, x4: float, u: float, load_force: float,
                    root: float) -> tuple[float, float, float, float]:
    """Eq. 6 (corrected): dx/dt for the states [x_p, v_p, P_L, x_v], the single definition of the model.

    Plain Python written for numba (the compiled simulation kernels njit it): scalars in and out, the
    coefficients read from ``c[o + C_*]`` (:data:`EQ6_COEFFICIENTS`; ``c`` is any indexable, e.g.
    :meth:`EHSSParams.kernel_vector` or the kernels' packed vector).  ``root`` is the orifice factor
    ``orifice_root(Ps - sgn(x4) x3, Ps)[0]``, computed by the caller.  For a rigid load the first two
    derivatives are 0.

    Examples
    --------
    >>> p = EHSSParams.paper_calibrated()
    >>> c = p.kernel_vector()
    >>> d = eq6_derivatives(c, 0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, orifice_root(p.Ps, p.Ps)[0])
    >>> [float(v) for v in d[:3]], bool(d[3] == p.K / p.tau)
    ([0.0, 0.0, 0.0], True)
    """
    flow = c[o + C_GAMMA] * x4 * root
    dx4 = (-x4 + c[o + C_KV] * u) / c[o + C_TAU]
    if c[o + C_RIGID] > 0.5:
        return 0.0, 0.0, -c[o + C_BETA] * x3 + flow, dx4
    return (x2, (-c[o + C_K] * x1 - c[o + C_B] * x2 + c[o + C_A] * x3 - load_force) / c[o + C_M],
            -c[o + C_ALPHA] * x2 - c[o + C_BETA] * x3 + flow, dx4)


def eq6_jacobian(c: Any, o: int, x4: float, root: float, droot: float
                 ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The nonzero partial derivatives of :func:`eq6_derivatives`, the single definition of its Jacobian.

    Returns ``(d1/dx2, d2/dx1, d2/dx2, d2/dx3, d3/dx2, d3/dx3, d3/dx4, d4/dx4, d4/du)`` (the first five are 0
    for a rigid load), with ``(root, droot)`` = ``orifice_root(Ps - s x3, Ps)`` on the branch ``s`` chosen by
    the caller.  Plain Python written for numba, like :func:`eq6_derivatives`.
    """
    tau = c[o + C_TAU]
    j33 = -c[o + C_BETA] - c[o + C_GAMMA] * abs(x4) * droot
    j34 = c[o + C_GAMMA] * root
    j44 = -1.0 / tau
    ju4 = c[o + C_KV] / tau
    if c[o + C_RIGID] > 0.5:
        return 0.0, 0.0, 0.0, 0.0, 0.0, j33, j34, j44, ju4
    m = c[o + C_M]
    return 1.0, -c[o + C_K] / m, -c[o + C_B] / m, c[o + C_A] / m, -c[o + C_ALPHA], j33, j34, j44, ju4


def state_names(params: EHSSParams) -> tuple[str, ...]:
    """Names of the dynamic states of ``params``' load model."""
    return _check_params(params).state_names


def rhs(x: Any, u: float, params: EHSSParams, load_force: float = 0.0) -> np.ndarray:
    """Right-hand side dx/dt of Eq. 6 (corrected) for the 4 states [x_p, v_p, P_L, x_v].

    Parameters
    ----------
    x : array_like, shape (4,)
        Piston position [m], velocity [m/s], load pressure [Pa], spool position [m].
    u : float
        Valve command (units of ``1/params.K`` metres of spool travel).
    params : EHSSParams
    load_force : float, optional
        External load force :math:`F_f` [N] opposing the actuator (Eq. 5).  Ignored for a rigid
        load, whose piston is clamped.

    Returns
    -------
    numpy.ndarray, shape (4,)
        For a rigid load the first two entries are 0 and :math:`x_2` is not used.

    Notes
    -----
    Where :math:`P_s - \\mathrm{sgn}(x_4) x_3 \\le 0` the orifice flow is clamped to zero; use
    :func:`flow_saturated` to detect it.
    """
    p = _check_params(params)
    x1, x2, x3, x4 = _state_vector(x)
    root, _ = orifice_root(p.Ps - _sgn(x4) * x3, p.Ps)
    return np.array(eq6_derivatives(p.coefficients, 0, x1, x2, x3, x4, float(u), float(load_force), root))


def output(x: Any, params: EHSSParams) -> float:
    """Actuator force :math:`F = A x_3` [N] (paper Eq. 5)."""
    p = _check_params(params)
    return p.A * float(_state_vector(x)[2])


def flow_saturated(x: Any, params: EHSSParams) -> bool:
    """True where the valve flow is saturated by the load pressure.

    That is :math:`x_4 \\ne 0` and :math:`P_s - \\mathrm{sgn}(x_4) x_3 <` :data:`ORIFICE_TRANSITION`
    :math:`P_s`: the load pressure has reached the supply pressure in the direction of flow (the
    root is clamped at zero, or in the laminar transition where the flow per unit opening is below
    1 % of its no-load value).
    """
    p = _check_params(params)
    xs = _state_vector(x)
    return bool(xs[3] != 0.0 and p.Ps - _sgn(xs[3]) * xs[2] < ORIFICE_TRANSITION * p.Ps)


def _branch(x4: float, valve_branch: int | None) -> float:
    if x4 != 0.0:
        return _sgn(x4)
    if valve_branch is None:
        return 1.0
    if valve_branch not in (1, -1):
        raise InputError(f"valve_branch must be +1, -1 or None, got {valve_branch!r}")
    return float(valve_branch)


def flow_coefficients(params: EHSSParams, x: Any, *, valve_branch: int | None = None
                      ) -> tuple[float, float]:
    """Merritt's valve coefficients at state ``x``: flow gain Kq [m^2/s], flow-pressure Kc [m^3/(s Pa)].

    :math:`K_q = C_d w\\sqrt{(P_s - s x_3)/\\rho}`,
    :math:`K_c = C_d w |x_4| / (2\\sqrt{\\rho (P_s - s x_3)})`, :math:`s = \\mathrm{sgn}(x_4)`
    (``valve_branch`` at :math:`x_4 = 0`, default +1).  Both are 0 where the flow saturates.
    """
    p = _check_params(params)
    xs = _state_vector(x)
    s = _branch(xs[3], valve_branch)
    root, droot = orifice_root(p.Ps - s * xs[2], p.Ps)
    kq = p.Cd * p.w * root / math.sqrt(p.rho)
    kc = p.Cd * p.w * abs(xs[3]) * droot / math.sqrt(p.rho)
    return float(kq), float(kc)


def jacobian(x: Any, params: EHSSParams, *, valve_branch: int | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
    """Analytic Jacobian of :func:`rhs`: ``(df/dx (4x4), df/du (4,))``.

    At :math:`x_4 = 0` the derivative with respect to :math:`x_4` is one-sided; ``valve_branch``
    (+1 default, or -1) selects which side.  In the clamped region both flow derivatives are 0.
    """
    p = _check_params(params)
    xs = _state_vector(x)
    x3, x4 = xs[2], xs[3]
    s = _branch(x4, valve_branch)
    root, droot = orifice_root(p.Ps - s * x3, p.Ps)
    jx = np.zeros((4, 4))
    ju = np.zeros(4)
    j12, j21, j22, j23, j32, jx[2, 2], jx[2, 3], jx[3, 3], ju[3] = eq6_jacobian(p.coefficients, 0, x4, root, droot)
    if not p.rigid:
        jx[0, 1], jx[1, 0], jx[1, 1], jx[1, 2], jx[2, 1] = j12, j21, j22, j23, j32
    return jx, ju


def nonlinear_system(params: EHSSParams, *, name: str = "ehss") -> control.NonlinearIOSystem:
    """The model as a :class:`control.NonlinearIOSystem` (states of Eq. 6, output F = A x_3).

    Inputs are ``['u', 'F_load']`` for a mass load and ``['u']`` for a rigid load; the state is
    always the 4-vector [x_p, v_p, P_L, x_v] (constant x_p = v_p = 0 for a rigid load).
    """
    p = _check_params(params)
    inputs = ["u"] if p.rigid else ["u", "F_load"]

    def updfcn(t, x, u, _params=None):
        u = np.atleast_1d(u)
        return rhs(x, u[0], p, 0.0 if p.rigid else u[1])

    def outfcn(t, x, u, _params=None):
        return np.array([p.A * x[2]])

    return control.nlsys(updfcn, outfcn, inputs=inputs, outputs=["F"], states=list(_MASS_STATES),
                         name=name)


# ---------------------------------------------------------------------------------- linearization


@dataclass(frozen=True)
class OperatingPoint:
    """A steady state of Eq. 6 holding a constant force.

    Unpacks as ``x_op, u_op = operating_point(params, force)``.

    Attributes
    ----------
    x : numpy.ndarray, shape (4,)
        Equilibrium state [x_p, v_p, P_L, x_v].
    u : float
        Equilibrium valve command.
    force : float
        Held actuator force A P_L [N].
    Kq, Kc : float
        Merritt's flow gain and flow-pressure coefficient there.
    valve_branch : int
        sgn(x_4) branch used (+1 where x_4 = 0 unless requested otherwise).
    """

    x: np.ndarray
    u: float
    force: float
    Kq: float
    Kc: float
    valve_branch: int

    def __iter__(self) -> Iterator[Any]:
        yield self.x
        yield self.u


def operating_point(params: EHSSParams, force: float = 0.0) -> OperatingPoint:
    """Equilibrium of Eq. 6 holding the steady actuator force ``force`` [N].

    At rest (v_p = 0) the load pressure is :math:`x_3 = F/A`, the piston sits at
    :math:`x_1 = F/k` (mass load) and the valve opening balances leakage,
    :math:`\\beta x_3 = \\gamma x_4\\sqrt{P_s - \\mathrm{sgn}(x_4) x_3}`, i.e.
    :math:`x_4 = \\beta x_3/(\\gamma\\sqrt{P_s - |x_3|})` with the sign of :math:`x_3`, and
    :math:`u = x_4/K`.

    Raises
    ------
    InputError
        If the force is not finite, |force| >= A Ps (the stall force) or a mass load with k = 0
        is asked to hold a nonzero force (no static equilibrium).
    """
    p = _check_params(params)
    if isinstance(force, (bool, np.bool_)) or not isinstance(force, (int, float, np.integer, np.floating)):
        raise InputError(f"force = {force!r} must be a number [N] (the steady actuator force)")
    f = float(force)
    if not math.isfinite(f):
        raise InputError(f"force = {force!r} is not finite")
    if abs(f) >= p.max_force:
        raise InputError(
            f"force = {f:g} N cannot be held: it must be below the stall force A*Ps = "
            f"{p.max_force:g} N of these parameters"
        )
    if not p.rigid and p.k == 0.0 and f != 0.0:
        raise InputError(f"a mass load with k = 0 has no equilibrium holding force = {f:g} N; "
                         "set k > 0 or use load='rigid'")
    x3 = f / p.A
    x4 = p.beta * x3 / (p.gamma * orifice_root(p.Ps - abs(x3), p.Ps)[0])
    x1 = 0.0 if (p.rigid or f == 0.0) else f / p.k
    x = np.array([x1, 0.0, x3, x4])
    branch = int(_branch(x4, None))
    kq, kc = flow_coefficients(p, x)
    x.setflags(write=False)
    return OperatingPoint(x=x, u=x4 / p.K, force=f, Kq=kq, Kc=kc, valve_branch=branch)


def linearize(params: EHSSParams, x_op: Any = None, u_op: float = 0.0, *,
              valve_branch: int | None = None, load_input: bool = False) -> control.StateSpace:
    """Linearize Eq. 6 at ``(x_op, u_op)`` with the analytic Jacobian.

    Parameters
    ----------
    params : EHSSParams
    x_op : array_like, shape (4,), optional
        Linearization state (default: the zero-force rest point).  Usually from
        :func:`operating_point`; the affine term of a non-equilibrium point is dropped.
    u_op : float
        Linearization input (does not enter the Jacobian; kept for the ``(x_op, u_op)`` idiom).
    valve_branch : {+1, -1, None}
        sgn(x_4) branch where x_4 = 0 (see :func:`jacobian`).
    load_input : bool
        Add the load force F_f [N] as a second input ``F_load`` (mass load only).

    Returns
    -------
    control.StateSpace
        Deviation model from u to F = A P_L.  States ``['x_p','v_p','P_L','x_v']`` for a mass
        load, ``['P_L','x_v']`` for a rigid load (the clamped motion coordinates are not dynamic
        states).  At the zero-force point of :meth:`EHSSParams.paper_calibrated` it equals Eq. 11.
    """
    p = _check_params(params)
    x = np.zeros(4) if x_op is None else _state_vector(x_op, "x_op")
    if not math.isfinite(float(u_op)):
        raise InputError(f"u_op = {u_op!r} is not finite")
    jx, ju = jacobian(x, p, valve_branch=valve_branch)
    c = np.array([[0.0, 0.0, p.A, 0.0]])
    inputs = ["u"]
    b = ju.reshape(4, 1)
    if load_input:
        if p.rigid:
            raise InputError("a rigid load has no load-force input (the piston is clamped); "
                             "use load_input=False")
        b = np.hstack([b, np.array([[0.0], [-1.0 / p.m], [0.0], [0.0]])])
        inputs.append("F_load")
    if p.rigid:
        keep = [2, 3]
        jx = jx[np.ix_(keep, keep)]
        b = b[keep, :]
        c = c[:, keep]
    d = np.zeros((1, b.shape[1]))
    return control.ss(jx, b, c, d, states=list(p.state_names), inputs=inputs, outputs=["F"],
                      name=f"{p.name}_lin")


def scaled_realization(sys: Any) -> control.StateSpace:
    """A diagonally rescaled copy of ``sys`` (LAPACK ``gebal`` similarity), same transfer function.

    The physical EHSS realizations mix pascals with micrometres (entries from 1e-12 to 1e13);
    zeros, transfer-function coefficients and similar computations should use this copy.
    """
    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    if a.shape[0] == 0:
        return sys
    _, (sc, _) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
    return control.ss(a / sc[:, None] * sc[None, :], b / sc[:, None], c * sc[None, :], d,
                      inputs=sys.input_labels, outputs=sys.output_labels)


# ---------------------------------------------------------------------------------- reduction


@dataclass(frozen=True)
class ReducedModel:
    """Result of :func:`reduce_model`.

    Attributes
    ----------
    reduced : control.StateSpace
        The reduced model.
    full : control.StateSpace
        The model that was reduced.
    order : int
        Order of :attr:`reduced`.
    method : str
        ``"truncate"`` (balanced truncation) or ``"matchdc"`` (singular-perturbation
        approximation, DC gain preserved).
    hankel_singular_values : numpy.ndarray
        Hankel singular values of :attr:`full`, descending.
    error_bound : float
        :math:`2\\sum_{i>r}\\sigma_i`, a guaranteed bound on :math:`\\|G - G_r\\|_\\infty`.
    hinf_error : float
        The actual :math:`\\|G - G_r\\|_\\infty` (Bruinsma-Steinbuch, :mod:`hinf_lmi.norms`).
    relative_hinf_error : float
        :attr:`hinf_error` divided by :math:`\\|G\\|_\\infty`.
    """

    reduced: control.StateSpace
    full: control.StateSpace
    order: int
    method: str
    hankel_singular_values: np.ndarray
    error_bound: float
    hinf_error: float
    relative_hinf_error: float


def psd_sqrt_factor(w: np.ndarray) -> np.ndarray:
    """Return L with L L^T = W for a symmetric positive semidefinite W (eigenvalue clipping)."""
    w = 0.5 * (w + w.T)
    vals, vecs = np.linalg.eigh(w)
    vals = np.clip(vals, 0.0, None)
    return vecs * np.sqrt(vals)


def reduce_model(sys: Any, order: int = 2, *, method: Literal["truncate", "matchdc"] = "truncate"
                 ) -> ReducedModel:
    """Balanced reduction of a stable LTI model with the Glover error bound.

    Square-root balancing (Laub, Heath, Paige & Ward, IEEE TAC 32(2), 1987) after a diagonal
    state scaling (LAPACK ``gebal``), which the EHSS needs: its states span pascals and
    micrometres.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Stable, continuous-time.
    order : int
        Order of the reduced model, 1 <= order <= n (order >= n returns the model unchanged,
        with zero error).
    method : {"truncate", "matchdc"}
        Balanced truncation, or singular-perturbation approximation (exact DC gain).

    Returns
    -------
    ReducedModel

    Raises
    ------
    InputError
        For an unstable or discrete-time model, or a bad order/method.
    """
    from hinf_lmi import hinf_norm

    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    if not isinstance(sys, control.StateSpace):
        raise InputError(f"sys must be a control.StateSpace or TransferFunction, got "
                         f"{type(sys).__name__}")
    if not sys.isctime():
        raise InputError("reduce_model needs a continuous-time model")
    if method not in ("truncate", "matchdc"):
        raise InputError(f"method = {method!r}; use 'truncate' or 'matchdc'")
    a, b, c, d = (np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))
    n = a.shape[0]
    if int(order) != order or order < 1:
        raise InputError(f"order must be a positive integer, got {order!r}")
    order = int(order)
    poles = np.linalg.eigvals(a) if n else np.zeros(0)
    if n and np.max(poles.real) >= 0.0:
        raise InputError(f"reduce_model needs a stable model; it has poles {poles.tolist()}")
    if order >= n:
        hsv = np.zeros(0)
        return ReducedModel(reduced=sys, full=sys, order=n, method=method,
                            hankel_singular_values=hsv, error_bound=0.0, hinf_error=0.0,
                            relative_hinf_error=0.0)
    # diagonal scaling (similarity), then equalise |B| and |C|
    _, (scale, _) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
    a_s = a / scale[:, None] * scale[None, :]
    b_s = b / scale[:, None]
    c_s = c * scale[None, :]
    nb, nc = np.linalg.norm(b_s), np.linalg.norm(c_s)
    if nb > 0 and nc > 0:
        f = math.sqrt(nc / nb)
        b_s, c_s = b_s * f, c_s / f
    wc = scipy.linalg.solve_continuous_lyapunov(a_s, -b_s @ b_s.T)
    wo = scipy.linalg.solve_continuous_lyapunov(a_s.T, -c_s.T @ c_s)
    lc = psd_sqrt_factor(wc)
    lo = psd_sqrt_factor(wo)
    u_, hsv, vt = np.linalg.svd(lo.T @ lc)
    if hsv[order - 1] <= hsv[0] * 1e-14:
        raise InputError(f"the model has only {int(np.sum(hsv > hsv[0] * 1e-14))} significant "
                         f"Hankel singular values; reduce to a lower order than {order}")
    sinv = 1.0 / np.sqrt(hsv[hsv > hsv[0] * 1e-14])
    k = len(sinv)
    t = lc @ vt[:k].T * sinv[None, :]
    ti = (sinv[:, None] * u_[:, :k].T) @ lo.T
    ab = ti @ a_s @ t
    bb = ti @ b_s
    cb = c_s @ t
    r = order
    if method == "truncate":
        ar, br, cr, dr = ab[:r, :r], bb[:r], cb[:, :r], d
    else:
        a11, a12, a21, a22 = ab[:r, :r], ab[:r, r:], ab[r:, :r], ab[r:, r:]
        b1, b2, c1, c2 = bb[:r], bb[r:], cb[:, :r], cb[:, r:]
        x_a = np.linalg.solve(a22, a21)
        x_b = np.linalg.solve(a22, b2)
        ar = a11 - a12 @ x_a
        br = b1 - a12 @ x_b
        cr = c1 - c2 @ x_a
        dr = d - c2 @ x_b
    reduced = control.ss(ar, br, cr, dr, inputs=sys.input_labels, outputs=sys.output_labels,
                         name=f"{sys.name}_r{r}")
    bound = 2.0 * float(np.sum(hsv[r:]))
    err_sys = control.ss(
        scipy.linalg.block_diag(a_s, ar), np.vstack([b_s, br]), np.hstack([c_s, -cr]), d - dr)
    err, _ = hinf_norm(err_sys)
    full_norm, _ = hinf_norm(control.ss(a_s, b_s, c_s, d))
    return ReducedModel(reduced=reduced, full=sys, order=r, method=method,
                        hankel_singular_values=hsv, error_bound=bound, hinf_error=float(err),
                        relative_hinf_error=float(err / full_norm) if full_norm > 0 else 0.0)
