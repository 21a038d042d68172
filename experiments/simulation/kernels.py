"""Compiled kernels of the closed-loop EHSS simulation (numba, ``cache=True``).

The integrator is the 3-stage Radau IIA method of order 5 with the step-size control, simplified
Newton iteration and embedded third-order error estimate of

    E. Hairer and G. Wanner, *Solving Ordinary Differential Equations II: Stiff and
    Differential-Algebraic Problems*, 2nd ed., Springer 1996, Sec. IV.8 (code RADAU5),

following the structure of SciPy's ``scipy.integrate.Radau`` (same coefficients, same error
estimate and step-size predictor) so that the two agree closely; only the right-hand side, its
analytic Jacobian and the LU solves are compiled here.  The time axis is cut into *segments* at
every discontinuity of the reference/disturbance and every controller sample; inside a segment
the right-hand side is smooth, and the piece of a piecewise-defined signal is selected by the
segment midpoint (so a jump at a segment end is never seen from the wrong side).  Outputs are read
from the collocation polynomial of the step covering them.

Compiled rather than Python because a 10 s closed loop with poles from 3e-3 to 4.4e3 rad/s needs
thousands of implicit steps, each with several right-hand-side and linear-solve calls: in plain
Python the interpreter overhead per call (tens of microseconds) dominates by two orders of
magnitude.  The layouts of the packed arrays are declared in :mod:`experiments.simulation.layout`; the model
(:func:`experiments.models.ehss.eq6_derivatives`, :func:`~experiments.models.ehss.eq6_jacobian`,
:func:`~experiments.models.ehss.orifice_root`) and the reference
(:func:`experiments.simulation.signals.reference_value`) are the plain-Python definitions, compiled here.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from experiments.models.ehss import C_A, C_PS, C_RIGID, ORIFICE_TRANSITION
from experiments.models.ehss import eq6_derivatives as _eq6_derivatives_py
from experiments.models.ehss import eq6_jacobian as _eq6_jacobian_py
from experiments.models.ehss import orifice_root as _orifice_root_py
from experiments.simulation.layout import (
    AUX_D,
    AUX_F,
    AUX_FLOW_CLAMPED,
    AUX_INPUT_SATURATED,
    AUX_LEN,
    AUX_R,
    AUX_U,
    DIO_ADC_HIGH,
    DIO_ADC_LOW,
    DIO_ADC_LSB,
    DIO_ADC_ON,
    DIO_DELAY,
    DIO_LEN,
    DIST_LEN,
    DIST_LOAD_FORCE,
    DIST_LOAD_TIME,
    DIST_ON_OUTPUT,
    DIST_STATE_GAIN,
    DIST_STATE_TIME,
    H_CONT,
    H_DK,
    H_MODE,
    H_NK,
    H_NPL,
    MODE_LINEAR,
    MODE_NONLINEAR,
    OFF_DIO,
    OFF_DIST,
    OFF_MAT,
    OFF_PLANT,
    OFF_REF,
    OFF_SAT,
    PLANT_LEN,
    REF_AMPLITUDE,
    REF_DELAY,
    REF_KIND,
    REF_LEAD,
    REF_LEN,
    REF_OFFSET,
    REF_PERIOD,
    SAT_HIGH,
    SAT_LEN,
    SAT_LOW,
    SAT_ON,
    SMP_APPLIED,
    SMP_E,
    SMP_T,
    SMP_U,
    ST_FLOW_CLAMPED,
    ST_INPUT_SATURATED,
    ST_JAC,
    ST_LU,
    ST_REJECTED,
    ST_RHS,
    ST_STATUS,
    ST_STEPS,
    STATUS_DIVERGED,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_PRESSURE,
    STATUS_STEP_TOO_SMALL,
    STATUS_TOO_MANY_STEPS,
)
from experiments.simulation.signals import reference_value as _reference_value_py

# --- Radau IIA (order 5) constants, Hairer & Wanner IV.8 -------------------------------
_S6 = 6.0 ** 0.5
RC = np.array([(4.0 - _S6) / 10.0, (4.0 + _S6) / 10.0, 1.0])
RE = np.array([-13.0 - 7.0 * _S6, -13.0 + 7.0 * _S6, -1.0]) / 3.0
MU_REAL = 3.0 + 3.0 ** (2.0 / 3.0) - 3.0 ** (1.0 / 3.0)
MU_COMPLEX = (3.0 + 0.5 * (3.0 ** (1.0 / 3.0) - 3.0 ** (2.0 / 3.0))
              - 0.5j * (3.0 ** (5.0 / 6.0) + 3.0 ** (7.0 / 6.0)))
RT = np.array([
    [0.09443876248897524, -0.14125529502095421, 0.03002919410514742],
    [0.25021312296533332, 0.20412935229379994, -0.38294211275726192],
    [1.0, 1.0, 0.0]])
RTI = np.array([
    [4.17871859155190428, 0.32768282076106237, 0.52337644549944951],
    [-4.17871859155190428, -0.32768282076106237, 0.47662355450055044],
    [0.50287263494578682, -2.57192694985560522, 0.59603920482822492]])
RP = np.array([
    [13.0 / 3.0 + 7.0 * _S6 / 3.0, -23.0 / 3.0 - 22.0 * _S6 / 3.0, 10.0 / 3.0 + 5.0 * _S6],
    [13.0 / 3.0 - 7.0 * _S6 / 3.0, -23.0 / 3.0 + 22.0 * _S6 / 3.0, 10.0 / 3.0 - 5.0 * _S6],
    [1.0 / 3.0, -8.0 / 3.0, 10.0 / 3.0]])
NEWTON_MAXITER = 6
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0


def pack(mode, plant, ap, bu, bl, cp, ak, bk, ck, dk, cont, refp, distp, satp, diop):
    """Build the packed parameter vector P (plain Python, called once per simulation)."""
    npl = (2 if plant[C_RIGID] > 0.5 else 4) if mode == MODE_NONLINEAR else ap.shape[0]
    nk = ak.shape[0]
    head = np.zeros(OFF_MAT)
    head[H_MODE] = mode
    head[H_NPL] = npl
    head[H_NK] = nk
    head[H_DK] = dk
    head[H_CONT] = 1.0 if cont else 0.0
    head[OFF_PLANT:OFF_PLANT + PLANT_LEN] = plant
    head[OFF_REF:OFF_REF + REF_LEN] = refp
    head[OFF_DIST:OFF_DIST + DIST_LEN] = distp
    head[OFF_SAT:OFF_SAT + SAT_LEN] = satp
    head[OFF_DIO:OFF_DIO + DIO_LEN] = diop
    parts = [head]
    if mode == MODE_LINEAR:
        parts += [np.ravel(ap), bu, bl, cp]
    parts += [np.ravel(ak), bk, ck]
    return np.ascontiguousarray(np.concatenate([np.asarray(x, dtype=np.float64) for x in parts]))


#: The regularized orifice law of :func:`experiments.models.ehss.orifice_root`, compiled (one definition of the law).
orifice_root = njit(cache=True)(_orifice_root_py)
#: Eq. 6 and its Jacobian (:mod:`experiments.models.ehss`), compiled (one definition of the model).
eq6_derivatives = njit(cache=True, inline="always")(_eq6_derivatives_py)
eq6_jacobian = njit(cache=True, inline="always")(_eq6_jacobian_py)
#: The reference r(t) of :func:`experiments.simulation.signals.reference_value`, compiled.
reference_value = njit(cache=True)(_reference_value_py)


@njit(cache=True)
def ref_value(t, tmid, P):
    """Reference r(t) from the packed vector (:func:`reference_value`)."""
    return reference_value(int(P[OFF_REF + REF_KIND]), P[OFF_REF + REF_AMPLITUDE], P[OFF_REF + REF_PERIOD],
                           P[OFF_REF + REF_OFFSET], P[OFF_REF + REF_DELAY], P[OFF_REF + REF_LEAD], t, tmid)


@njit(cache=True)
def _offsets(P):
    """Sizes and the offsets of the plant/controller matrices in ``P``."""
    mode = int(P[H_MODE])
    npl = int(P[H_NPL])
    nk = int(P[H_NK])
    o_ap = OFF_MAT
    o_bu = o_ap + (npl * npl if mode == MODE_LINEAR else 0)
    o_bl = o_bu + (npl if mode == MODE_LINEAR else 0)
    o_cp = o_bl + (npl if mode == MODE_LINEAR else 0)
    o_ak = o_cp + (npl if mode == MODE_LINEAR else 0)
    o_bk = o_ak + nk * nk
    o_ck = o_bk + nk
    return mode, npl, nk, o_ap, o_bu, o_bl, o_cp, o_ak, o_bk, o_ck


@njit(cache=True, inline="always")
def _signals(t, z, tmid, uhold, P):
    """The loop's signals at (t, z): ``(r, F_true, F_measured, e, u, d, u_plant, plant load force,
    input_saturated, state_disturbance_on)``.

    Nonlinear EHSS states are ``[x_p, v_p, P_L, x_v]`` (mass load) or ``[P_L, x_v]`` (rigid load,
    whose clamped piston states are identically zero and are left out of the ODE).
    """
    mode, npl, nk, _o_ap, _o_bu, _o_bl, o_cp, _o_ak, _o_bk, o_ck = _offsets(P)
    dk = P[H_DK]
    cont = P[H_CONT] > 0.5
    if mode == MODE_NONLINEAR:
        f_true = P[OFF_PLANT + C_A] * z[npl - 2]
    else:
        f_true = 0.0
        for i in range(npl):
            f_true += P[o_cp + i] * z[i]
    load_on = P[OFF_DIST + DIST_LOAD_FORCE] != 0.0 and tmid >= P[OFF_DIST + DIST_LOAD_TIME]
    fload = P[OFF_DIST + DIST_LOAD_FORCE] if load_on else 0.0
    on_output = P[OFF_DIST + DIST_ON_OUTPUT] > 0.5
    f_meas = f_true + (fload if on_output else 0.0)
    plant_fload = 0.0 if on_output else fload
    r = ref_value(t, tmid, P)
    e = r - f_meas
    if cont:
        uc = dk * e
        for i in range(nk):
            uc += P[o_ck + i] * z[npl + i]
    else:
        uc = uhold
    us = uc
    sat_hit = False
    if P[OFF_SAT + SAT_ON] > 0.5:
        if uc < P[OFF_SAT + SAT_LOW]:
            us = P[OFF_SAT + SAT_LOW]
            sat_hit = True
        elif uc > P[OFF_SAT + SAT_HIGH]:
            us = P[OFF_SAT + SAT_HIGH]
            sat_hit = True
    gain = P[OFF_DIST + DIST_STATE_GAIN]
    state_on = gain != 0.0 and tmid >= P[OFF_DIST + DIST_STATE_TIME]
    d = gain * f_true if state_on else 0.0
    return r, f_true, f_meas, e, us, d, us + d, plant_fload, sat_hit, state_on


@njit(cache=True, inline="always")
def loop_signals(t, z, tmid, uhold, P, aux):
    """The recorded signals (``aux`` = [r, F_measured, u, d, 0, input_saturated]) without the right-hand side.

    The flow-clamp flag (``aux[AUX_FLOW_CLAMPED]`` of :func:`_rhs`) is not evaluated here: the caller derives it from
    the recorded states, vectorised (testing it per output point cost more than the rest of the recording).
    """
    r, _, f_meas, _, us, d, _, _, sat_hit, _ = _signals(t, z, tmid, uhold, P)
    aux[AUX_R] = r
    aux[AUX_F] = f_meas
    aux[AUX_U] = us
    aux[AUX_D] = d
    aux[AUX_FLOW_CLAMPED] = 0.0
    aux[AUX_INPUT_SATURATED] = 1.0 if sat_hit else 0.0


@njit(cache=True, inline="always")
def _rhs(t, z, tmid, uhold, P, f, aux):
    """Closed-loop right-hand side ``f`` at (t, z) (inlined into the integrator's hot path).

    ``z = [plant states, controller states (continuous controller only)]``; ``P`` is the packed
    parameter vector (see :func:`pack`).  ``aux`` receives
    ``[r, F_measured, u, d, flow_clamped, input_saturated]``.
    """
    mode, npl, nk, o_ap, o_bu, o_bl, _o_cp, o_ak, o_bk, _o_ck = _offsets(P)
    i3 = npl - 2
    i4 = npl - 1
    r, _f_true, f_meas, e, us, d, up, plant_fload, sat_hit, _state_on = _signals(t, z, tmid, uhold, P)
    clamped = False
    # plant
    if mode == MODE_NONLINEAR:
        ps = P[OFF_PLANT + C_PS]
        x3 = z[i3]
        x4 = z[i4]
        s = 1.0 if x4 > 0.0 else (-1.0 if x4 < 0.0 else 0.0)
        dp = ps - s * x3
        root, _ = orifice_root(dp, ps)
        clamped = dp < ORIFICE_TRANSITION * ps and x4 != 0.0
        if P[OFF_PLANT + C_RIGID] > 0.5:    # the clamped piston states are left out of the ODE
            _, _, f[0], f[i4] = eq6_derivatives(P, OFF_PLANT, 0.0, 0.0, x3, x4, up, plant_fload, root)
        else:
            f[0], f[1], f[2], f[i4] = eq6_derivatives(P, OFF_PLANT, z[0], z[1], x3, x4, up, plant_fload, root)
    else:
        for i in range(npl):
            acc = P[o_bu + i] * up + P[o_bl + i] * plant_fload
            row = o_ap + i * npl
            for j in range(npl):
                acc += P[row + j] * z[j]
            f[i] = acc
    for i in range(nk):
        acc = P[o_bk + i] * e
        row = o_ak + i * nk
        for j in range(nk):
            acc += P[row + j] * z[npl + j]
        f[npl + i] = acc
    aux[AUX_R] = r
    aux[AUX_F] = f_meas
    aux[AUX_U] = us
    aux[AUX_D] = d
    aux[AUX_FLOW_CLAMPED] = 1.0 if clamped else 0.0
    aux[AUX_INPUT_SATURATED] = 1.0 if sat_hit else 0.0


@njit(cache=True)
def loop_jac(t, z, tmid, uhold, P, J):
    """Analytic Jacobian ``J`` of the closed-loop right-hand side at (t, z)."""
    mode, npl, nk, o_ap, o_bu, _o_bl, o_cp, o_ak, o_bk, o_ck = _offsets(P)
    dk = P[H_DK]
    cont = P[H_CONT] > 0.5
    i3 = npl - 2
    i4 = npl - 1
    _, _, _, _, _, _, _, _, sat_hit, state_on = _signals(t, z, tmid, uhold, P)
    gain = P[OFF_DIST + DIST_STATE_GAIN]
    n = npl + nk
    for i in range(n):
        for j in range(n):
            J[i, j] = 0.0
    # c = dF_true/dxp; ju = df_plant/du_p
    c = np.zeros(npl)
    ju = np.zeros(npl)
    if mode == MODE_NONLINEAR:
        c[i3] = P[OFF_PLANT + C_A]
        x3 = z[i3]
        x4 = z[i4]
        ps = P[OFF_PLANT + C_PS]
        s = 1.0 if x4 > 0.0 else (-1.0 if x4 < 0.0 else 0.0)
        root, droot = orifice_root(ps - s * x3, ps)
        j12, j21, j22, j23, j32, J[i3, i3], J[i3, i4], J[i4, i4], ju[i4] = eq6_jacobian(P, OFF_PLANT, x4, root,
                                                                                          droot)
        if P[OFF_PLANT + C_RIGID] < 0.5:
            J[0, 1] = j12
            J[1, 0] = j21
            J[1, 1] = j22
            J[1, 2] = j23
            J[2, 1] = j32
    else:
        for i in range(npl):
            c[i] = P[o_cp + i]
            ju[i] = P[o_bu + i]
            for j in range(npl):
                J[i, j] = P[o_ap + i * npl + j]
    # d u_p / d z
    dup_p = np.zeros(npl)
    if state_on:
        for j in range(npl):
            dup_p[j] += gain * c[j]
    if cont and not sat_hit:
        for j in range(npl):
            dup_p[j] += -dk * c[j]
    for i in range(npl):
        if ju[i] != 0.0:
            for j in range(npl):
                J[i, j] += ju[i] * dup_p[j]
            if not sat_hit:
                for j in range(nk):
                    J[i, npl + j] = ju[i] * P[o_ck + j]
    for i in range(nk):
        for j in range(npl):
            J[npl + i, j] = -P[o_bk + i] * c[j]
        for j in range(nk):
            J[npl + i, npl + j] = P[o_ak + i * nk + j]


@njit(cache=True, inline="always")
def _eval_inline(sc, t, y, tmid, uhold, P, f, J, want_jac, aux):
    """:func:`_rhs` (and, with ``want_jac``, :func:`loop_jac`) in scaled coordinates y = z / sc, f and J scaled
    accordingly (inlined: the Newton iteration's hot path).

    ``sc`` has length 2n: the scales, then a work buffer for the physical state.
    """
    n = y.shape[0]
    z = sc[n:]
    for i in range(n):
        z[i] = y[i] * sc[i]
    _rhs(t, z, tmid, uhold, P, f, aux)
    if want_jac:
        loop_jac(t, z, tmid, uhold, P, J)
    for i in range(n):
        f[i] /= sc[i]
    if want_jac:
        for i in range(n):
            for j in range(n):
                J[i, j] *= sc[j] / sc[i]


@njit(cache=True)
def _eval(sc, t, y, tmid, uhold, P, f, J, want_jac, aux):
    """:func:`_eval_inline` as a call (everywhere but the hot path, to keep compilation short)."""
    _eval_inline(sc, t, y, tmid, uhold, P, f, J, want_jac, aux)


@njit(cache=True)
def lu_factor(M, piv):
    """In-place LU with partial pivoting (real or complex); False if exactly singular."""
    n = M.shape[0]
    for k in range(n):
        p = k
        amax = abs(M[k, k])
        for i in range(k + 1, n):
            v = abs(M[i, k])
            if v > amax:
                amax = v
                p = i
        piv[k] = p
        if amax == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = M[k, j]
                M[k, j] = M[p, j]
                M[p, j] = tmp
        inv = 1.0 / M[k, k]
        for i in range(k + 1, n):
            lik = M[i, k] * inv
            M[i, k] = lik
            if lik != 0.0:
                for j in range(k + 1, n):
                    M[i, j] -= lik * M[k, j]
    return True


@njit(cache=True)
def lu_solve(M, piv, b):
    """Solve in place with the factors of :func:`lu_factor`."""
    n = M.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        acc = b[i]
        for j in range(i):
            acc -= M[i, j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= M[i, j] * b[j]
        b[i] = acc / M[i, i]


@njit(cache=True)
def _rms_scaled(v, scale):
    acc = 0.0
    n = v.shape[0]
    for i in range(n):
        q = v[i] / scale[i]
        acc += q * q
    return math.sqrt(acc / n)


@njit(cache=True)
def _all_finite(v):
    for i in range(v.shape[0]):
        if not math.isfinite(v[i]):
            return False
    return True


@njit(cache=True)
def _factor_pair(J, h, LUr, pivr, LUc, pivc):
    n = J.shape[0]
    mr = MU_REAL / h
    mc = MU_COMPLEX / h
    for i in range(n):
        for j in range(n):
            LUr[i, j] = -J[i, j]
            LUc[i, j] = -J[i, j]
        LUr[i, i] += mr
        LUc[i, i] += mc
    ok1 = lu_factor(LUr, pivr)
    ok2 = lu_factor(LUc, pivc)
    return ok1 and ok2


@njit(cache=True)
def _collocation(sc, t, y, h, Z0, scale, tol, LUr, pivr, LUc, pivc, tmid, uhold, P,
                 Z, F, fbuf, Jdummy, aux, stats, W, dW, ytmp, freal, fcpx):
    """Simplified Newton iteration for the Radau collocation system (Hairer-Wanner IV.8)."""
    n = y.shape[0]
    mr = MU_REAL / h
    mc = MU_COMPLEX / h
    for i in range(3):
        for j in range(n):
            acc = 0.0
            for l in range(3):
                acc += RTI[i, l] * Z0[l, j]
            W[i, j] = acc
            Z[i, j] = Z0[i, j]
    dw_norm_old = -1.0
    rate = -1.0
    converged = False
    k = 0
    for k in range(NEWTON_MAXITER):
        finite = True
        for i in range(3):
            for j in range(n):
                ytmp[j] = y[j] + Z[i, j]
            _eval_inline(sc, t + h * RC[i], ytmp, tmid, uhold, P, fbuf, Jdummy, False, aux)
            stats[ST_RHS] += 1
            for j in range(n):
                F[i, j] = fbuf[j]
            if not _all_finite(fbuf):
                finite = False
        if not finite:
            break
        for j in range(n):
            fr = RTI[0, 0] * F[0, j] + RTI[0, 1] * F[1, j] + RTI[0, 2] * F[2, j]
            fcr = RTI[1, 0] * F[0, j] + RTI[1, 1] * F[1, j] + RTI[1, 2] * F[2, j]
            fci = RTI[2, 0] * F[0, j] + RTI[2, 1] * F[1, j] + RTI[2, 2] * F[2, j]
            freal[j] = fr - mr * W[0, j]
            fcpx[j] = complex(fcr, fci) - mc * complex(W[1, j], W[2, j])
        lu_solve(LUr, pivr, freal)
        lu_solve(LUc, pivc, fcpx)
        acc = 0.0
        for j in range(n):
            dW[0, j] = freal[j]
            dW[1, j] = fcpx[j].real
            dW[2, j] = fcpx[j].imag
            for i in range(3):
                q = dW[i, j] / scale[j]
                acc += q * q
        dw_norm = math.sqrt(acc / (3 * n))
        if dw_norm_old >= 0.0:
            rate = dw_norm / dw_norm_old
        if rate >= 0.0 and (rate >= 1.0 or
                            rate ** (NEWTON_MAXITER - k) / (1.0 - rate) * dw_norm > tol):
            break
        for i in range(3):
            for j in range(n):
                W[i, j] += dW[i, j]
        for i in range(3):
            for j in range(n):
                Z[i, j] = RT[i, 0] * W[0, j] + RT[i, 1] * W[1, j] + RT[i, 2] * W[2, j]
        if dw_norm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dw_norm < tol):
            converged = True
            break
        dw_norm_old = dw_norm
    return converged, k + 1, rate


@njit(cache=True)
def _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old):
    if error_norm_old < 0.0 or h_abs_old < 0.0 or error_norm == 0.0:
        multiplier = 1.0
    else:
        multiplier = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    if error_norm == 0.0:
        return MAX_FACTOR
    return min(1.0, multiplier) * error_norm ** -0.25


@njit(cache=True)
def _initial_step(sc, t, y, f, tmid, uhold, P, atol, rtol, interval, max_step, fbuf, Jd, aux):
    """Hairer-Norsett-Wanner starting step (error order 3), as in SciPy."""
    n = y.shape[0]
    scale = np.empty(n)
    for i in range(n):
        scale[i] = atol[i] + abs(y[i]) * rtol
    d0 = _rms_scaled(y, scale)
    d1 = _rms_scaled(f, scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    y1 = np.empty(n)
    for i in range(n):
        y1[i] = y[i] + h0 * f[i]
    _eval(sc, t + h0, y1, tmid, uhold, P, fbuf, Jd, False, aux)
    acc = 0.0
    for i in range(n):
        q = (fbuf[i] - f[i]) / scale[i]
        acc += q * q
    d2 = math.sqrt(acc / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.25
    return min(100.0 * h0, h1, interval, max_step)


@njit(cache=True)
def _record(sc, j, t, tmid, y, npl, nk, cont, xkd, uhold, P, fbuf, Jd, aux, out_z, out_aux):
    _eval(sc, t, y, tmid, uhold, P, fbuf, Jd, False, aux)
    for i in range(npl):
        out_z[j, i] = y[i] * sc[i]
    for i in range(nk):
        out_z[j, npl + i] = y[npl + i] * sc[npl + i] if cont else xkd[i]
    for i in range(AUX_LEN):
        out_aux[i, j] = aux[i]


@njit(cache=True)
def integrate(P, Ad, Bd, Cd, Dd, sc, z0, xk0, stops, stop_flag, t_out, atol, rtol,
              max_step, max_steps, pmax, zmax, out_z, out_aux, stats, fstats, fail_z, out_samples):
    """Integrate the closed loop over the stop grid, recording at the times ``t_out``.

    Stops are the discontinuities (and 0, t_final); outputs between them are read from the
    collocation polynomial of the step that covers them (Radau's dense output, Hairer-Wanner
    IV.8 (8.19)), so the step size is set by accuracy alone.  An output exactly at a stop takes
    the right-continuous signals (the new reference piece, the new sample).

    The integrator works in scaled coordinates y = z / sc (``sc``: expected magnitude of each
    state), so that pascals, micrometres and controller states are equally well resolved by the
    LU solves; ``atol`` and ``zmax`` are in these scaled units, ``z0``, outputs and ``fail_z`` in
    physical ones.

    ``stop_flag`` bit 1: discontinuity (restart the step history), bit 2: controller sample
    (digital mode).  ``stats`` = [steps, rejected, rhs, jac, lu, flow-clamped steps,
    input-saturated steps, status]; ``fstats`` = [first flow-clamp time, min step, max step,
    failure time].  ``out_z`` (n_out, n) receives the states and ``out_aux`` (6, n_out) the signals r, F, u, d,
    an unused row and the input-saturated flag at the output times.

    Digital mode: at each sample the measured force passes the ADC (``DIO_*``: a mid-tread quantiser, clamped
    to its range) and the command computed there is applied ``DIO_DELAY`` samples later (zero before);
    ``out_samples`` (n_samples, ``SMP_LEN``) receives ``[t_k, e_k, u_k, u applied]`` per sample (rows beyond
    its length are not recorded).
    """
    mode = int(P[H_MODE])
    npl = int(P[H_NPL])
    cont = P[H_CONT] > 0.5
    nk_ctrl = int(P[H_NK]) if cont else Ad.shape[0]
    n = z0.shape[0]
    scw = np.empty(2 * n)
    for i in range(n):
        scw[i] = sc[i]
    sc = scw
    y = np.empty(n)
    for i in range(n):
        y[i] = z0[i] / sc[i]
    Wn = np.zeros((3, n))
    dWn = np.zeros((3, n))
    yn = np.zeros(n)
    frn = np.zeros(n)
    fcn = np.zeros(n, dtype=np.complex128)
    h_lu = -1.0
    xkd = xk0.copy()
    uhold = 0.0
    adc_on = P[OFF_DIO + DIO_ADC_ON] > 0.5
    adc_lo = P[OFF_DIO + DIO_ADC_LOW]
    adc_lsb = P[OFF_DIO + DIO_ADC_LSB]
    adc_top = P[OFF_DIO + DIO_ADC_HIGH] - adc_lsb
    n_delay = int(P[OFF_DIO + DIO_DELAY])
    ubuf = np.zeros(n_delay + 1)
    k_sample = 0
    f = np.empty(n)
    fbuf = np.empty(n)
    J = np.zeros((n, n))
    Jd = np.zeros((n, n))
    aux = np.zeros(AUX_LEN)
    LUr = np.empty((n, n))
    LUc = np.empty((n, n), dtype=np.complex128)
    pivr = np.zeros(n, dtype=np.int64)
    pivc = np.zeros(n, dtype=np.int64)
    Z = np.zeros((3, n))
    Z0 = np.zeros((3, n))
    F = np.zeros((3, n))
    Q = np.zeros((n, 3))
    y_old = np.zeros(n)
    scale = np.empty(n)
    err = np.empty(n)
    ytmp = np.empty(n)
    newton_tol = max(10.0 * 2.220446049250313e-16 / rtol, min(0.03, rtol ** 0.5))
    nstops = stops.shape[0]
    t = stops[0]
    h_abs = -1.0
    h_abs_old = -1.0
    err_old = -1.0
    sol_valid = False
    lu_valid = False
    current_jac = False
    t_old = t
    h_sol = 1.0
    fstats[ST_STEPS] = -1.0
    fstats[ST_REJECTED] = np.inf
    fstats[ST_RHS] = 0.0
    stats[ST_STATUS] = STATUS_OK
    first_flow = True
    n_out = t_out.shape[0]
    j_out = 0
    yint = np.empty(n)
    for ist in range(nstops - 1):
        ta = stops[ist]
        tb = stops[ist + 1]
        tmid = 0.5 * (ta + tb)
        flag = stop_flag[ist]
        if (flag & 2) != 0 and not cont:
            # controller sample at ta: e from the measured force with the post-jump reference
            _eval(sc, ta, y, tmid, uhold, P, fbuf, Jd, False, aux)
            f_adc = aux[AUX_F]
            if adc_on:
                f_adc = adc_lo + adc_lsb * math.floor((f_adc - adc_lo) / adc_lsb + 0.5)
                f_adc = min(max(f_adc, adc_lo), adc_top)
            e = aux[AUX_R] - f_adc
            u_new = Dd * e
            for i in range(nk_ctrl):
                u_new += Cd[i] * xkd[i]
            xn = np.empty(nk_ctrl)
            for i in range(nk_ctrl):
                acc = Bd[i] * e
                for j in range(nk_ctrl):
                    acc += Ad[i, j] * xkd[j]
                xn[i] = acc
            for i in range(nk_ctrl):
                xkd[i] = xn[i]
            ubuf[k_sample % (n_delay + 1)] = u_new
            uhold = ubuf[(k_sample + 1) % (n_delay + 1)] if n_delay > 0 else u_new
            if k_sample < out_samples.shape[0]:
                out_samples[k_sample, SMP_T] = ta
                out_samples[k_sample, SMP_E] = e
                out_samples[k_sample, SMP_U] = u_new
                out_samples[k_sample, SMP_APPLIED] = uhold
            k_sample += 1
        while j_out < n_out and t_out[j_out] <= ta:
            _record(sc, j_out, ta, tmid, y, npl, nk_ctrl, cont, xkd, uhold, P, fbuf,
                    Jd, aux, out_z, out_aux)
            j_out += 1
        if ist == 0 or (flag & 3) != 0:
            _eval(sc, ta, y, tmid, uhold, P, f, J, True, aux)
            stats[ST_RHS] += 1
            stats[ST_JAC] += 1
            current_jac = True
            lu_valid = False
            sol_valid = False
            err_old = -1.0
            h_abs_old = -1.0
            h_start = _initial_step(sc, ta, y, f, tmid, uhold, P, atol, rtol, tb - ta,
                                    max_step, fbuf, Jd, aux)
            stats[ST_RHS] += 1
            if h_abs < 0.0 or h_start < h_abs:
                h_abs = h_start
        while t < tb:
            min_step = 20.0 * 2.220446049250313e-16 * max(abs(t), 1e-10)
            if h_abs > max_step:
                h_abs = max_step
                h_abs_old = -1.0
                err_old = -1.0
            elif h_abs < min_step:
                h_abs = min_step
                h_abs_old = -1.0
                err_old = -1.0
            h_nominal = h_abs
            rejected = False
            accepted = False
            n_iter = 0
            rate = -1.0
            error_norm = 0.0
            t_new = t
            while not accepted:
                if h_abs < min_step:
                    stats[ST_STATUS] = STATUS_STEP_TOO_SMALL
                    fstats[ST_JAC] = t
                    for i in range(n):
                        fail_z[i] = y[i] * sc[i]
                    return
                if t + 1.01 * h_abs >= tb:
                    t_new = tb
                else:
                    t_new = t + h_abs
                h = t_new - t
                h_abs = h
                if sol_valid and h <= 2.0 * h_sol:
                    for i in range(3):
                        xx = (t + h * RC[i] - t_old) / h_sol
                        for j in range(n):
                            Z0[i, j] = y_old[j] + Q[j, 0] * xx + Q[j, 1] * xx * xx \
                                + Q[j, 2] * xx * xx * xx - y[j]
                else:
                    for i in range(3):
                        for j in range(n):
                            Z0[i, j] = 0.0
                for j in range(n):
                    scale[j] = atol[j] + abs(y[j]) * rtol
                converged = False
                while not converged:
                    if not lu_valid or abs(h - h_lu) > 1e-3 * h_lu:
                        _factor_pair(J, h, LUr, pivr, LUc, pivc)
                        stats[ST_LU] += 1
                        lu_valid = True
                        h_lu = h
                    converged, n_iter, rate = _collocation(
                        sc, t, y, h, Z0, scale, newton_tol, LUr, pivr, LUc, pivc, tmid, uhold,
                        P, Z, F, fbuf, Jd, aux, stats, Wn, dWn, yn, frn, fcn)
                    if not converged:
                        if current_jac:
                            break
                        _eval(sc, t, y, tmid, uhold, P, fbuf, J, True, aux)
                        stats[ST_RHS] += 1
                        stats[ST_JAC] += 1
                        current_jac = True
                        lu_valid = False
                if not converged:
                    h_abs *= 0.5
                    lu_valid = False
                    stats[ST_REJECTED] += 1
                    continue
                for j in range(n):
                    ytmp[j] = y[j] + Z[2, j]
                for j in range(n):
                    ze = (Z[0, j] * RE[0] + Z[1, j] * RE[1] + Z[2, j] * RE[2]) / h
                    err[j] = f[j] + ze
                lu_solve(LUr, pivr, err)
                for j in range(n):
                    scale[j] = atol[j] + max(abs(y[j]), abs(ytmp[j])) * rtol
                error_norm = _rms_scaled(err, scale)
                safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
                if rejected and error_norm > 1.0:
                    yerr = np.empty(n)
                    for j in range(n):
                        yerr[j] = y[j] + err[j]
                    _eval(sc, t, yerr, tmid, uhold, P, fbuf, Jd, False, aux)
                    stats[ST_RHS] += 1
                    for j in range(n):
                        ze = (Z[0, j] * RE[0] + Z[1, j] * RE[1] + Z[2, j] * RE[2]) / h
                        err[j] = fbuf[j] + ze
                    lu_solve(LUr, pivr, err)
                    error_norm = _rms_scaled(err, scale)
                if not (error_norm <= 1.0):
                    if not math.isfinite(error_norm):
                        fac = MIN_FACTOR
                    else:
                        fac = max(MIN_FACTOR,
                                  safety * _predict_factor(h_abs, h_abs_old, error_norm, err_old))
                    h_abs *= fac
                    lu_valid = False
                    rejected = True
                    stats[ST_REJECTED] += 1
                else:
                    accepted = True
            # accepted step t -> t_new
            stats[ST_STEPS] += 1
            if stats[ST_STEPS] > max_steps:
                stats[ST_STATUS] = STATUS_TOO_MANY_STEPS
                fstats[ST_JAC] = t
                for i in range(n):
                    fail_z[i] = y[i] * sc[i]
                return
            recompute_jac = n_iter > 2 and rate > 1e-3
            factor = _predict_factor(h_abs, h_abs_old, error_norm, err_old)
            factor = min(MAX_FACTOR, safety * factor)
            if not recompute_jac and factor < 1.2:
                factor = 1.0
            if recompute_jac:
                lu_valid = False
            # (a changed step size refactors lazily: see the h_lu test above)
            # step history and dense output
            for j in range(n):
                y_old[j] = y[j]
                for l in range(3):
                    Q[j, l] = Z[0, j] * RP[0, l] + Z[1, j] * RP[1, l] + Z[2, j] * RP[2, l]
            t_old = t
            h_sol = h_abs
            sol_valid = True
            fstats[ST_REJECTED] = min(fstats[ST_REJECTED], h_abs)
            fstats[ST_RHS] = max(fstats[ST_RHS], h_abs)
            # outputs inside (t_old, t_new): dense output; at t_new < tb: the new state
            while j_out < n_out and (t_out[j_out] < t_new or
                                     (t_out[j_out] == t_new and t_new < tb)):
                xx = (t_out[j_out] - t_old) / h_sol
                for j in range(n):
                    yint[j] = (y_old[j] + Q[j, 0] * xx + Q[j, 1] * xx * xx
                               + Q[j, 2] * xx * xx * xx) * sc[j]
                loop_signals(t_out[j_out], yint, tmid, uhold, P, aux)
                for i in range(npl):
                    out_z[j_out, i] = yint[i]
                for i in range(nk_ctrl):
                    out_z[j_out, npl + i] = yint[npl + i] if cont else xkd[i]
                for i in range(AUX_LEN):
                    out_aux[i, j_out] = aux[i]
                j_out += 1
            for j in range(n):
                y[j] = ytmp[j]
            t = t_new
            # physical range / divergence checks
            if not _all_finite(y):
                stats[ST_STATUS] = STATUS_NONFINITE
                fstats[ST_JAC] = t
                for i in range(n):
                    fail_z[i] = y[i] * sc[i]
                return
            if mode == MODE_NONLINEAR and abs(y[npl - 2] * sc[npl - 2]) > pmax:
                stats[ST_STATUS] = STATUS_PRESSURE
                fstats[ST_JAC] = t
                for i in range(n):
                    fail_z[i] = y[i] * sc[i]
                return
            for i in range(n):
                if abs(y[i]) > zmax[i]:
                    stats[ST_STATUS] = STATUS_DIVERGED
                    fstats[ST_JAC] = t
                    for q in range(n):
                        fail_z[q] = y[q] * sc[q]
                    return
            _eval(sc, t, y, tmid, uhold, P, f, J, recompute_jac, aux)
            stats[ST_RHS] += 1
            if recompute_jac:
                stats[ST_JAC] += 1
                current_jac = True
            else:
                current_jac = False
            if aux[AUX_FLOW_CLAMPED] > 0.5:
                stats[ST_FLOW_CLAMPED] += 1
                if first_flow:
                    fstats[ST_STEPS] = t
                    first_flow = False
            if aux[AUX_INPUT_SATURATED] > 0.5:
                stats[ST_INPUT_SATURATED] += 1
            h_abs_old = h_abs
            err_old = error_norm
            new_h = h_abs * factor
            if t_new == tb and not rejected and h_nominal > new_h:
                # the step was cut to land on a stop: keep the step the error control allowed
                new_h = h_nominal
            h_abs = new_h
    last = nstops - 1
    tl = stops[last]
    tprev = stops[last - 1] if last > 0 else tl
    while j_out < n_out:
        _record(sc, j_out, tl, 0.5 * (tl + tprev), y, npl, nk_ctrl, cont, xkd, uhold,
                P, fbuf, Jd, aux, out_z, out_aux)
        j_out += 1
    stats[ST_STATUS] = STATUS_OK


@njit(cache=True)
def tracking_metrics(t, r, F, u, is_step, t0, r_final, step, band, period):
    """Tracking metrics of sampled signals in one pass (see :func:`experiments.simulation.closed_loop.compute_metrics`).

    Trapezoidal integrals on the given grid.  Returns ``(iae, itae, rms, overshoot, settling,
    steady_state_error, peak_u)``; ``is_step`` selects step metrics (overshoot, 2 % settling time
    after ``t0``, final error) or periodic ones (RMS error over the last ``period``).
    """
    n = t.shape[0]
    iae = 0.0
    itae = 0.0
    ise = 0.0
    peak_u = abs(u[0])
    ae_prev = abs(r[0] - F[0])
    e2_prev = (r[0] - F[0]) ** 2
    w_prev = max(t[0] - t0, 0.0) * ae_prev
    for i in range(1, n):
        e = r[i] - F[i]
        ae = abs(e)
        w = max(t[i] - t0, 0.0) * ae
        dt = t[i] - t[i - 1]
        iae += 0.5 * (ae + ae_prev) * dt
        itae += 0.5 * (w + w_prev) * dt
        ise += 0.5 * (e * e + e2_prev) * dt
        ae_prev = ae
        w_prev = w
        e2_prev = e * e
        peak_u = max(peak_u, abs(u[i]))
    rms = math.sqrt(ise / (t[n - 1] - t[0]))
    overshoot = math.nan
    settling = math.nan
    if is_step:
        if step != 0.0:
            sgn = 1.0 if step > 0.0 else -1.0
            first = -1
            exc_max = -math.inf
            last_out = -1
            for i in range(n):
                if t[i] >= t0:
                    if first < 0:
                        first = i
                    dev = F[i] - r_final
                    exc_max = max(exc_max, dev * sgn)
                    if abs(dev) > band * abs(step):
                        last_out = i
            if first >= 0:
                overshoot = max(0.0, exc_max) / abs(step) * 100.0
                if last_out < 0:
                    settling = 0.0
                elif last_out == n - 1:
                    settling = math.inf
                else:
                    settling = t[last_out + 1] - t0
        sse = r_final - F[n - 1]
    else:
        sse = math.nan
        if t[n - 1] - t0 >= period * (1.0 - 1e-12):
            tstart = t[n - 1] - period
            acc = 0.0
            j0 = -1
            for i in range(n):
                if t[i] >= tstart:
                    if j0 < 0:
                        j0 = i
                    elif i > j0:
                        e1 = r[i] - F[i]
                        e0 = r[i - 1] - F[i - 1]
                        acc += 0.5 * (e1 * e1 + e0 * e0) * (t[i] - t[i - 1])
            if j0 >= 0 and j0 < n - 1:
                sse = math.sqrt(acc / (t[n - 1] - t[j0]))
    return iae, itae, rms, overshoot, settling, sse, peak_u
