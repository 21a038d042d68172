"""Closed-loop transfer functions and stability margins of the one-degree-of-freedom loop.

Convention (the same as MATLAB's and python-control's ``mixsyn``/``augw``): the controller acts
on the error, ``u = K e`` with ``e = r - y`` and ``y = G u``, so that

.. math::

    L = G K, \\quad S = (I + L)^{-1}, \\quad T = L S = I - S, \\quad KS = K S.

All four are built directly from the state-space data of ``G`` and ``K`` with the state vector
``[x_G; x_K]``; they share the closed-loop state matrix whose eigenvalues are the poles of the
interconnection (internal stability).

Margins (SISO) are computed without a frequency grid:

* gain-crossover frequencies, :math:`|L(j\\omega)| = 1`, are the imaginary-axis eigenvalues of the
  Hamiltonian matrix of :math:`L` at level 1 (Boyd, Balakrishnan and Kabamba 1989, the test used by
  the Bruinsma-Steinbuch algorithm, see :mod:`hinf_lmi.norms`);
* phase-crossover frequencies, :math:`\\mathrm{Im}\\,L(j\\omega) = 0`, are the imaginary-axis invariant
  zeros of the odd function :math:`L(s) - L(-s)`, realised as
  :math:`(\\mathrm{diag}(A, -A), [B; B], [C, C], 0)` and computed by the QZ algorithm;
* the bandwidth crossing :math:`|T(j\\omega)| = 10^{-3/20}|T(0)|` is again a Hamiltonian level test.

A frequency grid is not used because it misses pairs of crossings closer than its spacing (a
lightly damped resonance lifts :math:`|L|` above 1 on a band of relative width ~ damping ratio).
Every candidate is then polished on a bracket with a sign change (one secant step when the bracket
is narrower than 2.5e-9 relative, Brent's method otherwise; spurious eigenvalues are discarded), so
the reported frequencies are roots to machine precision.  Degenerate
cases (:math:`|L(j\\infty)| = 1`, :math:`L(s) \\equiv L(-s)`) fall back to a log-spaced grid adapted to
the poles of the loop, refined by Brent's method.

Gain and phase margins follow python-control's ``stability_margins`` (and MATLAB's ``margin``):
with several crossings the margin closest to instability is reported, i.e. the gain margin with the
smallest :math:`|\\mathrm{GM}_{dB}|` and the phase margin with the smallest :math:`|\\mathrm{PM}|`, with
:math:`\\mathrm{PM} = ((\\angle L(j\\omega_c) \\bmod 360^\\circ) - 180^\\circ) \\in [-180^\\circ, 180^\\circ)`.
The disk margin is the balanced (skew 0) one of Seiler, Packard and Gahinet, "An introduction to
disk margins", *IEEE Control Systems Magazine* 40(5):78-95, 2020: :math:`\\alpha = 1/\\|S - I/2\\|_\\infty`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg
import scipy.optimize

from .errors import DimensionError, InputError
from .norms import (
    PreparedRealization,
    abcd,
    balance,
    freqresp,
    hinf_abcd,
    level_crossings,
    scale_bc,
    statespace_of,
)
from .tolerances import HAMILTONIAN_IMAG_ATOL, HAMILTONIAN_IMAG_RTOL

__all__ = [
    "LoopFunctions",
    "LoopMargins",
    "loop_functions",
    "margins",
    "BANDWIDTH_DB_DROP",
]

#: MATLAB ``bandwidth`` / python-control ``bandwidth`` default: first frequency where |T| is 3 dB
#: below its DC value (a factor 10**(-3/20) = 0.7079, not 1/sqrt(2) = 0.7071).
BANDWIDTH_DB_DROP = -3.0

#: I + G(inf) K(inf) with a condition number above this makes the loop ill-posed.
_ILL_POSED_COND = 1e12
#: Relative half-widths of the brackets tried around an eigenvalue-based candidate root.
_BRACKETS = np.array([1e-11, 1e-9, 1e-7, 1e-5, 1e-3, 1e-2])
#: Brackets up to this relative width are resolved by one secant step instead of Brent's method.
_SECANT_WIDTH = 2.5e-9
#: Points per decade of the fallback grid (only for degenerate cases).
_GRID_PER_DECADE = 60


@dataclass(frozen=True)
class LoopFunctions:
    """The four closed-loop transfer functions of ``u = K (r - y)``, ``y = G u``.

    Attributes
    ----------
    S : control.StateSpace
        Sensitivity ``(I + G K)^-1`` (from r to e).
    T : control.StateSpace
        Complementary sensitivity ``G K (I + G K)^-1 = I - S`` (from r to y).
    KS : control.StateSpace
        Control sensitivity ``K (I + G K)^-1`` (from r to u).
    L : control.StateSpace
        Loop transfer function ``G K`` (series connection, states ``[x_G; x_K]``).
    """

    S: control.StateSpace
    T: control.StateSpace
    KS: control.StateSpace
    L: control.StateSpace


@dataclass(frozen=True)
class LoopMargins:
    """Classical and robust stability margins of a SISO loop ``L = G K``.

    Attributes
    ----------
    gm_db : float
        Gain margin in dB, ``-20 log10 |L(j wc_phase)|``; the phase crossover with the smallest
        ``|gm_db|`` is reported (negative for a loop that destabilises when the gain is lowered).
        ``inf`` if the Nyquist curve never crosses the negative real axis.
    pm_deg : float
        Phase margin in degrees in [-180, 180) at the gain crossover with the smallest ``|pm|``;
        ``inf`` if ``|L|`` never crosses 1.
    wc_gain : float
        Gain-crossover frequency (rad/s) belonging to ``pm_deg``; ``nan`` if none.
    wc_phase : float
        Phase-crossover frequency (rad/s) belonging to ``gm_db``; ``nan`` if none.
    peak_S, peak_T : float
        H-infinity norms of S and T (``inf`` if the closed loop is unstable).
    w_peak_S, w_peak_T : float
        Frequencies (rad/s) of those peaks.
    bandwidth : float
        First frequency (rad/s) where ``|T(jw)|`` drops :data:`BANDWIDTH_DB_DROP` (3 dB) below
        ``|T(0)|`` (MATLAB's ``bandwidth(T)``); ``inf`` if it never does (or ``T(0) = 0``);
        ``nan`` if the closed loop is unstable.
    stable : bool
        Internal stability of the loop (closed-loop A matrix, :func:`hinf_lmi.norms.is_stable`;
        use :func:`hinf_lmi.norms.stability` on ``loop_functions(G, K).S`` to certify it).
    disk_margin : float
        Balanced disk margin ``alpha = 1 / ||S - 1/2||_inf`` (0 if unstable, ``nan`` if not
        requested).
    disk_gm_db : float
        Disk-based gain margin ``20 log10((2 + alpha) / (2 - alpha))`` in dB (``inf`` if
        alpha >= 2).
    disk_pm_deg : float
        Disk-based phase margin ``2 atan(alpha / 2)`` in degrees.
    w_disk : float
        Frequency (rad/s) where ``|S - 1/2|`` peaks (``nan`` if unstable).
    gain_crossovers, phase_crossovers : tuple of float
        All crossover frequencies found (rad/s), ascending.
    pm_all_deg, gm_all_db : tuple of float
        Phase margin at every gain crossover and gain margin at every phase crossover.
    spectral_abscissa : float
        Largest real part of the closed-loop poles.
    """

    gm_db: float
    pm_deg: float
    wc_gain: float
    wc_phase: float
    peak_S: float
    peak_T: float
    w_peak_S: float
    w_peak_T: float
    bandwidth: float
    stable: bool
    disk_margin: float
    disk_gm_db: float
    disk_pm_deg: float
    w_disk: float
    gain_crossovers: tuple[float, ...]
    phase_crossovers: tuple[float, ...]
    pm_all_deg: tuple[float, ...]
    gm_all_db: tuple[float, ...]
    spectral_abscissa: float


# --------------------------------------------------------------------------------------------
# interconnection
# --------------------------------------------------------------------------------------------


def _loop_data(G: Any, K: Any) -> dict[str, np.ndarray]:
    """State-space matrices of L and of the closed loop (S, T, KS share A and B)."""
    gss = statespace_of(G, "G")
    kss = statespace_of(K, "K")
    ag, bg, cg, dg = abcd(gss, "G")
    ak, bk, ck, dk = abcd(kss, "K")
    p, m = dg.shape
    if dk.shape != (m, p):
        raise DimensionError(
            f"K must have {p} input(s) (the outputs of G) and {m} output(s) (the inputs of G); "
            f"got K with {dk.shape[1]} input(s) and {dk.shape[0]} output(s)."
        )
    ng, nk = ag.shape[0], ak.shape[0]
    n = ng + nk
    # L = G K: x = [xg; xk], input e, output y
    al = np.zeros((n, n))
    al[:ng, :ng] = ag
    al[:ng, ng:] = bg @ ck
    al[ng:, ng:] = ak
    bl = np.vstack((bg @ dk, bk))
    cl = np.hstack((cg, dg @ ck))
    dl = dg @ dk
    ipl = np.eye(p) + dl
    if np.linalg.cond(ipl) > _ILL_POSED_COND:
        raise InputError(
            "The feedback loop is ill-posed: I + G(inf) K(inf) is singular "
            f"(condition number {np.linalg.cond(ipl):.3g}); change the feedthrough of G or K."
        )
    mm = np.linalg.inv(ipl)  # M = (I + D_L)^-1
    mcl = mm @ cl
    acl = al - bl @ mcl
    bcl = bl @ mm
    ck_full = np.hstack((np.zeros((m, ng)), ck))
    return {
        "al": al, "bl": bl, "cl": cl, "dl": dl,
        "acl": acl, "bcl": bcl,
        "cs": -mcl, "ds": mm,
        "ct": mcl, "dt": np.eye(p) - mm,
        "cks": ck_full - dk @ mcl, "dks": dk @ mm,
    }  # fmt: skip


def loop_functions(G: Any, K: Any) -> LoopFunctions:
    """Sensitivity, complementary sensitivity, control sensitivity and loop transfer function.

    Parameters
    ----------
    G : control.StateSpace or control.TransferFunction
        Plant, ``p`` outputs and ``m`` inputs (continuous time).
    K : control.StateSpace or control.TransferFunction
        Controller, ``m`` outputs and ``p`` inputs, ``u = K e`` with ``e = r - y``.

    Returns
    -------
    LoopFunctions
        ``S``, ``T``, ``KS`` and ``L`` as ``control.StateSpace`` with states ``[x_G; x_K]``.

    Notes
    -----
    No ``minreal`` is applied, on purpose: a minimal-realisation step cancels nearly coincident
    poles and zeros with a tolerance, can delete hidden unstable modes (so the realisation would
    hide an internally unstable loop) and can shift lightly damped poles.  The realisations
    returned have order ``n_G + n_K`` and the closed-loop A matrix shared by S, T and KS carries
    exactly the closed-loop poles; apply ``control.minreal`` yourself for plotting if needed.

    Raises
    ------
    InputError
        Bad model type or non-finite data, or an ill-posed loop (``I + G(inf) K(inf)`` singular).
    DimensionError
        ``K`` does not fit ``G``.
    DiscreteTimeError
        A discrete-time model was given.
    """
    d = _loop_data(G, K)
    ss = control.ss
    return LoopFunctions(
        S=ss(d["acl"], d["bcl"], d["cs"], d["ds"]),
        T=ss(d["acl"], d["bcl"], d["ct"], d["dt"]),
        KS=ss(d["acl"], d["bcl"], d["cks"], d["dks"]),
        L=ss(d["al"], d["bl"], d["cl"], d["dl"]),
    )


# --------------------------------------------------------------------------------------------
# root polishing
# --------------------------------------------------------------------------------------------


def _polish(
    f: Callable[[np.ndarray], np.ndarray], candidates: np.ndarray
) -> list[float]:
    """Roots of the (vectorised, real) ``f`` near each candidate frequency.

    A candidate is kept only if ``f`` changes sign on a bracket around it no wider than half the
    distance to its neighbours; the root is then found by Brent's method.
    """
    cand = np.unique(candidates[np.isfinite(candidates) & (candidates > 0.0)])
    roots: list[float] = []
    if cand.size == 0:
        return roots
    gaps = np.diff(cand)
    left = np.concatenate(([np.inf], gaps))
    right = np.concatenate((gaps, [np.inf]))
    for w0, gl, gr in zip(cand, left, right):
        hl = np.minimum(_BRACKETS * w0, 0.5 * gl)
        hr = np.minimum(_BRACKETS * w0, 0.5 * gr)
        pts = np.concatenate(([w0], w0 - hl, w0 + hr))
        vals = f(pts)
        f0, fl, fr = vals[0], vals[1 : 1 + hl.size], vals[1 + hl.size :]
        if f0 == 0.0:
            roots.append(float(w0))
            continue
        for lo, hi, vlo, vhi in zip(w0 - hl, w0 + hr, fl, fr):
            if not (np.isfinite(vlo) and np.isfinite(vhi)):
                break
            # f is smooth: on a bracket of relative width <= 2e-9 the secant root is exact to
            # round-off (the error is O(width^2)), so Brent's method is only run on wider ones
            if vlo * f0 < 0.0 and hi - lo <= _SECANT_WIDTH * w0:
                roots.append(float(lo - vlo * (w0 - lo) / (f0 - vlo)))
                break
            if f0 * vhi < 0.0 and hi - lo <= _SECANT_WIDTH * w0:
                roots.append(float(w0 - f0 * (hi - w0) / (vhi - f0)))
                break
            if vlo * vhi < 0.0:
                root = scipy.optimize.brentq(
                    lambda w: float(f(np.array([w]))[0]), lo, hi,
                    xtol=1e-15 * w0, rtol=8.9e-16,
                )  # fmt: skip
                roots.append(float(root))
                break
    return sorted(set(roots))


def _grid_roots(f: Callable[[np.ndarray], np.ndarray], poles: np.ndarray) -> list[float]:
    """Sign changes of ``f`` on a log grid around the poles, refined by Brent's method."""
    mods = np.abs(poles)
    mods = mods[mods > 0]
    lo = np.log10(mods.min()) - 4 if mods.size else -4.0
    hi = np.log10(mods.max()) + 4 if mods.size else 4.0
    w = np.logspace(lo, hi, int((hi - lo) * _GRID_PER_DECADE) + 1)
    # extra points around lightly damped poles, where the response changes fastest
    lightly = poles[(poles.imag > 0) & (np.abs(poles.real) < 0.1 * np.abs(poles))]
    if lightly.size:
        off = np.linspace(-10.0, 10.0, 41)
        extra = np.abs(lightly)[:, None] + np.abs(lightly.real)[:, None] * off[None, :]
        w = np.unique(np.concatenate((w, extra[extra > 0])))
    v = f(w)
    ok = np.isfinite(v)
    idx = np.nonzero(ok[:-1] & ok[1:] & (v[:-1] * v[1:] < 0.0))[0]
    return [
        float(scipy.optimize.brentq(lambda x: float(f(np.array([x]))[0]), w[i], w[i + 1],
                                    xtol=1e-15 * w[i], rtol=8.9e-16))
        for i in idx
    ]  # fmt: skip


def _siso_response(a, b, c, d) -> Callable[[np.ndarray], np.ndarray]:
    """Vectorised ``w -> G(jw)`` of a SISO realisation (complex array)."""

    def resp(w: np.ndarray) -> np.ndarray:
        return freqresp(a, b, c, d, np.asarray(w, dtype=float))[:, 0, 0]

    return resp


def _phase_crossing_candidates(a, b, c, poles: np.ndarray) -> np.ndarray | None:
    """Imaginary-axis zeros of ``L(s) - L(-s)`` (``None`` if that function vanishes identically)."""
    n = a.shape[0]
    big = np.zeros((2 * n + 1, 2 * n + 1))
    big[:n, :n] = a
    big[n : 2 * n, n : 2 * n] = -a
    big[:n, -1] = b[:, 0]
    big[n : 2 * n, -1] = b[:, 0]
    big[-1, :n] = c[0]
    big[-1, n : 2 * n] = c[0]
    e = np.eye(2 * n + 1)
    e[-1, -1] = 0.0
    alpha, beta = scipy.linalg.eigvals(big, e, homogeneous_eigvals=True, check_finite=False)
    scale = max(np.abs(big).max(), 1e-300)
    if np.any((np.abs(alpha) < 1e-12 * scale) & (np.abs(beta) < 1e-12)):
        return None  # singular pencil: L is even, its Nyquist curve lies on the real axis
    finite = np.abs(beta) > 1e-14 * np.abs(alpha)
    z = alpha[finite] / beta[finite]
    if z.size == 0:
        return np.empty(0)
    mod = np.abs(z)
    rho = max(mod.max(), np.abs(poles).max() if poles.size else 0.0)
    on_axis = (np.abs(z.real) <= HAMILTONIAN_IMAG_RTOL * mod + HAMILTONIAN_IMAG_ATOL * rho) & (z.imag >= 0.0)
    return np.unique(z.imag[on_axis])


# --------------------------------------------------------------------------------------------
# margins
# --------------------------------------------------------------------------------------------


def margins(G: Any, K: Any, *, disk: bool = True) -> LoopMargins:
    """Gain, phase and disk margins, sensitivity peaks and bandwidth of a SISO loop.

    Parameters
    ----------
    G : control.StateSpace or control.TransferFunction
        SISO plant (continuous time).
    K : control.StateSpace or control.TransferFunction
        SISO controller, ``u = K (r - y)``.
    disk : bool, optional
        Compute the disk margin (one more H-infinity norm, about a quarter of the run time).
        With ``False`` the ``disk_*`` fields and ``w_disk`` are ``nan``.

    Returns
    -------
    LoopMargins
        See the class for the definition of each field.  Crossover frequencies come from
        eigenvalue problems (no grid), polished by Brent's method; see the module docstring.

    Raises
    ------
    InputError
        ``G`` or ``K`` is not SISO (classical margins are SISO-only; use ``peak_S``/``peak_T`` of
        :func:`loop_functions` with :func:`hinf_lmi.norms.hinf_norm` for MIMO loops), bad model
        data, or an ill-posed loop.
    DiscreteTimeError
        A discrete-time model was given.

    Examples
    --------
    >>> import control
    >>> m = margins(control.tf([1.0], [1.0, 1.0, 0.0]), control.tf([2.0], [1.0]))
    >>> round(m.pm_deg, 4), m.gm_db, m.stable
    (38.6683, inf, True)
    """
    for name, sys in (("G", G), ("K", K)):
        ss = sys if isinstance(sys, (control.StateSpace, control.TransferFunction)) else None
        if ss is not None and (sys.ninputs != 1 or sys.noutputs != 1):
            raise InputError(
                f"margins is SISO-only but {name} has {sys.noutputs} output(s) and "
                f"{sys.ninputs} input(s); for a MIMO loop use loop_functions(G, K) and hinf_norm "
                "of S and T (or a disk margin per loop channel)."
            )
    d = _loop_data(G, K)

    # ---- closed loop: stability, peaks of S and T, disk margin (shared A and B) -----------
    acl, bcl = d["acl"], d["bcl"]
    if acl.shape[0]:
        prep = PreparedRealization(acl)
        stable, absc = prep.bad < 0, float(prep.poles.real.max())
    else:
        prep = None
        stable, absc = True, -np.inf
    if stable:
        rs = hinf_abcd(acl, bcl, d["cs"], d["ds"], prep=prep, accuracy=False)
        rt = hinf_abcd(acl, bcl, d["ct"], d["dt"], prep=prep, accuracy=False)
        peak_s, w_s, peak_t, w_t = rs.norm, rs.peak_frequency, rt.norm, rt.peak_frequency
        if disk:
            rdisk = hinf_abcd(acl, bcl, d["cs"], d["ds"] - 0.5, prep=prep, accuracy=False)
            alpha = 1.0 / rdisk.norm if rdisk.norm > 0 else np.inf
            w_disk = rdisk.peak_frequency
        else:
            alpha = w_disk = np.nan
        bandwidth = _bandwidth(acl, bcl, d["ct"], d["dt"], prep)
    else:
        peak_s = peak_t = np.inf
        w_s = w_t = bandwidth = w_disk = np.nan
        alpha = 0.0 if disk else np.nan
    disk_gm, disk_pm = _disk_gain_phase(alpha)
    wgc, wpc, resp = _crossovers(d["al"], d["bl"], d["cl"], d["dl"])

    lgc = resp(np.array(wgc)) if wgc else np.empty(0, complex)
    lpc = resp(np.array(wpc)) if wpc else np.empty(0, complex)
    pm_all = [float(np.remainder(np.degrees(np.angle(v)), 360.0) - 180.0) for v in lgc]
    with np.errstate(divide="ignore"):
        gm_all = [float(-20.0 * np.log10(abs(v))) for v in lpc]
    if pm_all:
        i = int(np.argmin(np.abs(pm_all)))
        pm, wc_g = pm_all[i], wgc[i]
    else:
        pm, wc_g = np.inf, np.nan
    if gm_all:
        i = int(np.argmin(np.abs(gm_all)))
        gm, wc_p = gm_all[i], wpc[i]
    else:
        gm, wc_p = np.inf, np.nan

    return LoopMargins(
        gm_db=float(gm), pm_deg=float(pm), wc_gain=float(wc_g), wc_phase=float(wc_p),
        peak_S=float(peak_s), peak_T=float(peak_t), w_peak_S=float(w_s), w_peak_T=float(w_t),
        bandwidth=float(bandwidth), stable=bool(stable), disk_margin=float(alpha),
        disk_gm_db=float(disk_gm), disk_pm_deg=float(disk_pm), w_disk=float(w_disk),
        gain_crossovers=tuple(wgc), phase_crossovers=tuple(wpc),
        pm_all_deg=tuple(pm_all), gm_all_db=tuple(gm_all), spectral_abscissa=absc,
    )  # fmt: skip


def _disk_gain_phase(alpha: float) -> tuple[float, float]:
    """Disk-based gain margin (dB) and phase margin (deg) of the balanced disk ``alpha``."""
    if np.isnan(alpha):
        return np.nan, np.nan
    pm = float(np.degrees(2.0 * np.arctan(alpha / 2.0))) if np.isfinite(alpha) else 180.0
    if alpha >= 2.0:
        return np.inf, pm
    return float(20.0 * np.log10((2.0 + alpha) / (2.0 - alpha))), pm


def _crossovers(al, bl, cl, dl):
    """Gain and phase crossover frequencies of the SISO loop ``(al, bl, cl, dl)``.

    Returns ``(gain_crossovers, phase_crossovers, response)`` with ``response(w) = L(jw)``
    evaluated on the balanced realisation.
    """
    al, bl, cl = balance(al, bl, cl)
    resp = _siso_response(al, bl, cl, dl)
    lpoles = np.linalg.eigvals(al) if al.shape[0] else np.empty(0, complex)

    def log_mag(w: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(np.abs(resp(w)))

    def neg_angle(w: np.ndarray) -> np.ndarray:
        return np.angle(-resp(w))

    wgc: list[float] = []
    wpc: list[float] = []
    if al.shape[0]:
        if abs(abs(dl[0, 0]) - 1.0) > 1e-8:
            wgc = _polish(log_mag, level_crossings(al, bl, cl, dl, 1.0))
        else:  # |L(j inf)| = 1: the Hamiltonian at level 1 is undefined
            wgc = _grid_roots(log_mag, lpoles)
        cand = _phase_crossing_candidates(al, bl, cl, lpoles)
        wpc = _grid_roots(neg_angle, lpoles) if cand is None else _polish(neg_angle, cand)
        # a root of angle(-L) is a phase crossover only where L is real negative
        if wpc:
            wpc = [w for w, v in zip(wpc, resp(np.array(wpc))) if v.real < 0.0]
    # omega = 0 is a phase crossover when L(0) is finite (no pole at 0) and negative
    rho_l = np.abs(lpoles).max() if lpoles.size else 0.0
    if lpoles.size == 0 or not np.any(np.abs(lpoles) <= 1e-12 * rho_l):
        l0 = resp(np.array([0.0]))[0]
        if np.isfinite(l0) and l0.real < 0.0:
            wpc = [0.0] + wpc
    return wgc, wpc, resp


def _bandwidth(acl, bcl, ct, dt, prep) -> float:
    """First frequency where |T(jw)| < 10**(BANDWIDTH_DB_DROP/20) |T(0)| (certified stable T)."""
    if acl.shape[0] == 0:
        return np.inf
    bb, cb = scale_bc(bcl, ct, prep.scale)
    resp = _siso_response(prep.a, bb, cb, dt)
    t0 = abs(resp(np.array([0.0]))[0])
    if t0 == 0.0:
        return np.inf
    level = t0 * 10.0 ** (BANDWIDTH_DB_DROP / 20.0)
    log_level = np.log(level)

    def f(w: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(np.abs(resp(w))) - log_level

    if abs(abs(dt[0, 0]) / level - 1.0) > 1e-8:
        roots = _polish(f, level_crossings(prep.a, bb, cb, dt, level))
    else:
        roots = _grid_roots(f, prep.poles)
    return float(roots[0]) if roots else np.inf
