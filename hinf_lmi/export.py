"""From a certified controller to code for a real-time target: discretisation and C99 code generation.

:func:`discretize_controller` samples a continuous controller by Tustin (the bilinear map
``s = (2/Ts)(z − 1)/(z + 1)``), Tustin with frequency prewarping (``s = (ω_p / tan(ω_p Ts/2))(z − 1)/(z + 1)``,
exact at ``ω_p``; MATLAB ``c2d(..., 'tustin', PrewarpFrequency)``) or zero-order hold (Franklin, Powell &
Workman, *Digital Control of Dynamic Systems*, 3rd ed., 1998, §6.3 and §4.3).

:func:`export_c` turns a discrete controller into a self-contained C99 header and source (no dynamic memory,
no library beyond ``<string.h>``), either as the state-space difference equation

    ``u[k] = C x[k] + D y[k]``,  ``x[k+1] = A x[k] + B y[k]``

or (SISO) as a cascade of second-order sections in transposed direct form II (Oppenheim & Schafer,
*Discrete-Time Signal Processing*, 3rd ed., 2010, §6.4–6.5), with poles and zeros paired by
:func:`scipy.signal.zpk2sos` (nearest pairing, which keeps each section's gain moderate).  :func:`export_c`
only computes strings; :func:`write_export` writes them.  :func:`simulate_discrete` is the Python reference
the generated code is compared with (same recursion, double precision).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import control as ct
import numpy as np
import scipy.signal as sig

from .errors import DiscreteTimeError, InputError

#: The sample rate must be at least this multiple of the controller's bandwidth (in Hz): Nyquist.
MIN_RATE_FACTOR = 2.0
DISCRETIZE_METHODS = ("tustin", "prewarp", "zoh")
PRECISIONS = ("double", "single")
FORMS = ("ss", "sos")
#: Single precision: each second-order section's DC factor ``1 + a1 + a2 = (1 − p1)(1 − p2)`` must keep this
#: relative accuracy once its coefficients are rounded to ``float``.  With a pole pair near z = 1 the factor is
#: far below the rounding of a1 and a2 (≈ 6e-8): the rounded section has another DC gain, or an integrator.
SINGLE_DC_RTOL = 1e-2

__all__ = ["ControllerBandwidth", "controller_bandwidth", "discretize_controller", "export_c", "simulate_discrete",
           "sos_coefficients", "write_export"]


@dataclass(frozen=True)
class ControllerBandwidth:
    """The fastest dynamics of a controller (what the sample rate must resolve).

    Attributes
    ----------
    omega : float
        Largest modulus of a finite pole or zero, rad/s; for a discrete controller, of its poles' images
        ``log(z)/Ts`` (zeros are left out: Tustin puts the image of ``s = ∞`` at ``z = −1``).  A discrete pole
        on the negative real axis is at or above the Nyquist frequency, the signature of a too slow rate for
        a discretised continuous controller.  0 for a static gain.
    hz : float
        ``omega / 2π``.
    min_rate_hz : float
        ``MIN_RATE_FACTOR × hz``.
    """

    omega: float
    hz: float
    min_rate_hz: float


def _is_discrete(sys: Any) -> bool:
    dt = getattr(sys, "dt", None)
    return dt is not None and dt is not True and dt is not False and float(dt) > 0


def _ss(K: Any, name: str = "K") -> ct.StateSpace:
    if isinstance(K, ct.TransferFunction):
        K = ct.ss(K)
    if not isinstance(K, ct.StateSpace):
        raise InputError(f"{name} must be a control.StateSpace or TransferFunction, not {type(K).__name__}")
    for M in (K.A, K.B, K.C, K.D):
        if not np.all(np.isfinite(np.asarray(M, dtype=float))):
            raise InputError(f"{name} has non-finite entries: give finite numbers")
    return K


def controller_bandwidth(K: Any) -> ControllerBandwidth:
    """Fastest pole/zero of a controller, in rad/s and Hz, and the least sample rate that resolves it.

    Examples
    --------
    >>> import control as ct
    >>> b = controller_bandwidth(ct.tf([1.0, 10.0], [1.0, 100.0]))
    >>> round(b.omega, 6), round(b.min_rate_hz, 4)
    (100.0, 31.831)
    """
    K = _ss(K)
    if K.nstates == 0:
        return ControllerBandwidth(0.0, 0.0, 0.0)
    roots = [np.linalg.eigvals(np.asarray(K.A, dtype=float))]
    if K.ninputs == 1 and K.noutputs == 1 and not _is_discrete(K):
        roots.append(np.atleast_1d(ct.zeros(K) if hasattr(ct, "zeros") else ct.zero(K)))
    r = np.concatenate(roots)
    r = r[np.isfinite(r)]
    if _is_discrete(K):
        r = r[np.abs(r) > 0]
        r = np.log(r.astype(complex)) / float(K.dt)
    w = float(np.max(np.abs(r))) if r.size else 0.0
    hz = w / (2.0 * math.pi)
    return ControllerBandwidth(w, hz, MIN_RATE_FACTOR * hz)


def _check_rate(rate_hz: Any, bw: ControllerBandwidth, bandwidth: float | None, what: str) -> None:
    if isinstance(rate_hz, bool) or not isinstance(rate_hz, (int, float, np.integer, np.floating)) or not (
            np.isfinite(rate_hz) and rate_hz > 0):
        raise InputError(f"rate_hz must be a finite positive sample rate in Hz, got {rate_hz!r}")
    w = bw.omega if bandwidth is None else float(bandwidth)
    need = MIN_RATE_FACTOR * w / (2.0 * math.pi)
    if rate_hz < need:
        src = "its fastest pole/zero" if bandwidth is None else "the given bandwidth"
        raise InputError(f"sample rate {rate_hz:g} Hz is below twice the controller's bandwidth for {what} "
                         f"({src}: {w:.4g} rad/s = {w / (2 * math.pi):.4g} Hz): sample at ≥ {need:.4g} Hz")


def discretize_controller(K: Any, rate_hz: float, method: str = "tustin", prewarp_frequency: float | None = None,
                          *, bandwidth: float | None = None) -> ct.StateSpace:
    """Discretise a continuous controller at ``rate_hz``.

    Parameters
    ----------
    K : control.StateSpace or TransferFunction
        Continuous-time controller.
    rate_hz : float
        Sample rate in Hz (``Ts = 1/rate_hz``); at least twice the controller's bandwidth.
    method : {"tustin", "prewarp", "zoh"}
        Bilinear, bilinear prewarped at ``prewarp_frequency`` (exact response there), or zero-order hold.
    prewarp_frequency : float, optional
        rad/s, below the Nyquist frequency ``π·rate_hz``; required by (and only used with) ``"prewarp"``.
    bandwidth : float, optional
        rad/s; the bandwidth the sample rate is checked against (e.g. the loop's crossover); default the
        controller's fastest pole or zero (:func:`controller_bandwidth`).

    Returns
    -------
    control.StateSpace
        Discrete controller with ``dt = 1/rate_hz``.

    Raises
    ------
    DiscreteTimeError
        ``K`` is already discrete.
    InputError
        Rate below twice the bandwidth, bad method, missing or out-of-range prewarp frequency.

    Examples
    --------
    >>> import control as ct
    >>> Kd = discretize_controller(ct.tf([1.0], [1.0, 1.0]), 100.0)
    >>> Kd.dt, round(float(Kd.A[0, 0]), 6)
    (0.01, 0.99005)
    """
    K = _ss(K)
    if _is_discrete(K):
        raise DiscreteTimeError(f"K is already discrete (dt={K.dt}): discretize_controller takes a continuous "
                                "controller")
    if method not in DISCRETIZE_METHODS:
        raise InputError(f"method must be one of {DISCRETIZE_METHODS}, got {method!r}")
    _check_rate(rate_hz, controller_bandwidth(K), bandwidth, "discretisation")
    Ts = 1.0 / float(rate_hz)
    if method == "prewarp":
        if prewarp_frequency is None:
            raise InputError("method='prewarp' needs prewarp_frequency (rad/s), e.g. the loop's crossover")
        wp = float(prewarp_frequency)
        if not (np.isfinite(wp) and 0 < wp < math.pi / Ts):
            raise InputError(f"prewarp_frequency must lie in (0, π·rate_hz) = (0, {math.pi / Ts:.6g}) rad/s, "
                             f"got {prewarp_frequency!r}")
        return ct.ss(ct.c2d(K, Ts, method="bilinear", prewarp_frequency=wp))
    if prewarp_frequency is not None:
        raise InputError("prewarp_frequency is only used with method='prewarp'")
    return ct.ss(ct.c2d(K, Ts, method="tustin" if method == "tustin" else "zoh"))


# ----------------------------------------------------------------------------------------------------------
# simulation (the reference for the generated code)
# ----------------------------------------------------------------------------------------------------------
def simulate_discrete(K: ct.StateSpace, y: Any) -> np.ndarray:
    """Run ``u[k] = C x[k] + D y[k]``, ``x[k+1] = A x[k] + B y[k]`` from ``x[0] = 0``.

    Parameters
    ----------
    K : control.StateSpace
        Discrete controller.
    y : array_like
        Input samples, shape ``(N,)`` (SISO) or ``(N, ny)``.

    Returns
    -------
    numpy.ndarray
        Output samples, shape ``(N,)`` (SISO) or ``(N, nu)``.

    Examples
    --------
    >>> import control as ct
    >>> simulate_discrete(ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 1.0), [1.0, 1.0, 1.0]).tolist()
    [0.0, 1.0, 1.5]
    """
    K = _ss(K)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    Y = np.asarray(y, dtype=float)
    siso = Y.ndim == 1
    Y = Y.reshape(len(Y), -1)
    x = np.zeros(A.shape[0])
    U = np.empty((Y.shape[0], C.shape[0]))
    for k in range(Y.shape[0]):
        U[k] = C @ x + D @ Y[k]
        x = A @ x + B @ Y[k]
    return U[:, 0] if siso and U.shape[1] == 1 else U


# ----------------------------------------------------------------------------------------------------------
# C code generation
# ----------------------------------------------------------------------------------------------------------
def _lit(v: float, precision: str) -> str:
    if precision == "double":
        return repr(float(v))
    return f"{float(np.float32(v))!r}f"


def _array(vals: np.ndarray, precision: str, per_line: int = 4) -> str:
    flat = [_lit(v, precision) for v in np.asarray(vals, dtype=float).ravel()]
    if not flat:
        return "{0}"
    lines = [", ".join(flat[i:i + per_line]) for i in range(0, len(flat), per_line)]
    return "{\n    " + ",\n    ".join(lines) + "\n}"


def sos_coefficients(K: ct.StateSpace) -> tuple[np.ndarray, float]:
    """Second-order sections ``[b0, b1, b2, 1, a1, a2]`` (rows, in z⁻¹) and the input gain of a SISO controller.

    Poles are the eigenvalues of A, zeros the invariant zeros (``control.zeros``), the gain comes from one
    evaluation of the frequency response.  Poles and zeros are paired by :func:`scipy.signal.zpk2sos`
    (``pairing="nearest"``), which pads a strictly proper controller with zeros at ``z = 0``, i.e. multiplies it
    by ``z^d`` (``d`` = poles − finite zeros); that advance is undone by shifting ``d`` section numerators that
    have such a zero by one sample (``b2 = 0``: ``[b0, b1, 0] → [0, b0, b1]``).  Each numerator is scaled to
    max-modulus 1 and the product of the scale factors is returned as the gain applied to the input.

    Examples
    --------
    >>> import control as ct
    >>> sos, g = sos_coefficients(ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 1.0))   # 1/(z − 0.5)
    >>> sos.tolist(), g
    ([[0.0, 1.0, 0.0, 1.0, -0.5, 0.0]], 1.0)
    """
    A, B, C, D = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    if A.shape[0] == 0:
        return np.zeros((0, 6)), float(D[0, 0])
    p = np.linalg.eigvals(A)
    z = np.atleast_1d(ct.zeros(K) if hasattr(ct, "zeros") else ct.zero(K)).astype(complex)
    z = z[np.isfinite(z)]
    # gain from one evaluation away from every pole and zero: H(z0) = k Π(z0 − z_i) / Π(z0 − p_i)
    r = max(1.0, float(np.max(np.abs(np.concatenate([p, z]))))) * 2.0
    z0 = r * np.exp(0.7j)
    h = complex((C @ np.linalg.solve(z0 * np.eye(A.shape[0]) - A, B) + D)[0, 0])
    k = float((h * np.prod(z0 - p) / np.prod(z0 - z)).real)
    if k == 0:
        return np.zeros((0, 6)), 0.0
    sos = np.array(sig.zpk2sos(z, p, k, pairing="nearest"), dtype=float)
    d = p.size - z.size
    for row in sos:
        while d > 0 and row[2] == 0.0 and (row[0] != 0.0 or row[1] != 0.0):
            row[:3] = [0.0, row[0], row[1]]
            d -= 1
    if d:
        raise InputError("cannot realise the controller's delay in second-order sections: use form='ss'")
    gain = 1.0
    for row in sos:
        bmax = float(np.max(np.abs(row[:3])))
        if bmax > 0:
            gain *= bmax
            row[:3] /= bmax
        row[3:] /= row[3]
    return sos, gain


def _header(name: str, real: str, n_state: int, ny: int, nu: int, form: str, dt: float, siso: bool) -> str:
    guard = f"{name.upper()}_H"
    step = (f"{real} {name}_step({name}_state_t *s, {real} y);" if siso else
            f"void {name}_step({name}_state_t *s, const {real} y[{name.upper()}_NY], {real} u[{name.upper()}_NU]);")
    what = ("x[k+1] = A x[k] + B y[k], u[k] = C x[k] + D y[k]" if form == "ss" else
            "cascade of second-order sections, transposed direct form II")
    return f"""/* {name}.h — discrete H-infinity controller, generated by hinf_lmi.export.
 * Form: {what}.
 * Sample time {dt!r} s ({1.0 / dt:.10g} Hz): call {name}_step exactly once per sample.
 */
#ifndef {guard}
#define {guard}

#ifdef __cplusplus
extern "C" {{
#endif

typedef {real} {name}_real_t;

#define {name.upper()}_NX {n_state}
#define {name.upper()}_NY {ny}
#define {name.upper()}_NU {nu}
#define {name.upper()}_TS {dt!r}

typedef struct {{
    {real} x[{max(n_state, 1)}];
}} {name}_state_t;

/* Set the controller state to zero (call once before the first step). */
void {name}_init({name}_state_t *s);
/* Return the controller to its initial (zero) state, e.g. after a loop interruption. */
void {name}_reset({name}_state_t *s);
/* One sample: read the measurement y[k], return u[k] and advance the state. */
{step}

#ifdef __cplusplus
}}
#endif

#endif /* {guard} */
"""


def _source_ss(name: str, real: str, K: ct.StateSpace, precision: str, siso: bool) -> str:
    if precision == "single":
        check_single_precision(K, "ss")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))
    n, ny, nu = A.shape[0], B.shape[1], C.shape[0]
    N = name.upper()
    arrays = (f"static const {real} {name}_A[{max(n * n, 1)}] = {_array(A, precision)};\n"
              f"static const {real} {name}_B[{max(n * ny, 1)}] = {_array(B, precision)};\n"
              f"static const {real} {name}_C[{max(nu * n, 1)}] = {_array(C, precision)};\n"
              f"static const {real} {name}_D[{max(nu * ny, 1)}] = {_array(D, precision)};\n")
    core = f"""    {real} xn[{max(n, 1)}];
    int i, j;
    for (i = 0; i < {N}_NU; ++i) {{
        {real} acc = 0;
        for (j = 0; j < {N}_NX; ++j) acc += {name}_C[i * {N}_NX + j] * s->x[j];
        for (j = 0; j < {N}_NY; ++j) acc += {name}_D[i * {N}_NY + j] * y[j];
        u[i] = acc;
    }}
    for (i = 0; i < {N}_NX; ++i) {{
        {real} acc = 0;
        for (j = 0; j < {N}_NX; ++j) acc += {name}_A[i * {N}_NX + j] * s->x[j];
        for (j = 0; j < {N}_NY; ++j) acc += {name}_B[i * {N}_NY + j] * y[j];
        xn[i] = acc;
    }}
    if ({N}_NX > 0) memcpy(s->x, xn, sizeof(s->x));
"""
    if siso:
        step = f"""static void {name}_step_vec({name}_state_t *s, const {real} *y, {real} *u)
{{
{core}}}

{real} {name}_step({name}_state_t *s, {real} y)
{{
    {real} u;
    {name}_step_vec(s, &y, &u);
    return u;
}}
"""
    else:
        step = f"""void {name}_step({name}_state_t *s, const {real} y[{N}_NY], {real} u[{N}_NU])
{{
{core}}}
"""
    return _source_common(name, real) + arrays + "\n" + _init_reset(name) + step


def check_single_precision(K: ct.StateSpace, form: str) -> None:
    """Refuse a single-precision realisation that rounding to ``float`` breaks.

    ``form="sos"``: every section's poles must stay inside the unit circle and its DC factor ``1 + a1 + a2``
    within :data:`SINGLE_DC_RTOL` once a1 and a2 are rounded; ``form="ss"``: the rounded A must stay Schur stable.

    Raises
    ------
    InputError
        Naming the section (or A), its poles and what to export instead.

    Examples
    --------
    >>> import control as ct
    >>> check_single_precision(ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.01), "sos")   # passes
    >>> K = ct.ss([[0.99999, 0.0], [0.0, 0.9998]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]], 0.001)
    >>> check_single_precision(K, "sos")
    Traceback (most recent call last):
        ...
    hinf_lmi.errors.InputError: second-order section 1 (poles 0.9998, 0.99999) cannot run in single precision: ...
    """
    if form == "ss":
        A = np.asarray(K.A, dtype=float)
        if A.size and not np.max(np.abs(np.linalg.eigvals(A.astype(np.float32).astype(float)))) < 1.0:
            raise InputError("the controller's A matrix rounded to single precision is not Schur stable (a pole "
                             "near z = 1 moved onto or outside the unit circle): export precision='double'")
        return
    sos, _gain = sos_coefficients(K)
    for i, row in enumerate(sos, start=1):
        a = row[3:]
        a32 = a.astype(np.float32).astype(float)
        dc, dc32 = a[0] + a[1] + a[2], a32[0] + a32[1] + a32[2]
        poles32 = np.roots(a32) if a32[2] != 0 or a32[1] != 0 else np.zeros(0)
        if abs(dc32 - dc) > SINGLE_DC_RTOL * abs(dc) or (poles32.size and np.max(np.abs(poles32)) >= 1.0):
            r = np.sort_complex(np.roots(a))
            poles = ", ".join(f"{p:.5g}" for p in (r.real if np.all(r.imag == 0) else r))
            raise InputError(f"second-order section {i} (poles {poles}) cannot run in single precision: its DC "
                             f"factor 1 + a1 + a2 = {dc:.3g} becomes {dc32:.3g} when a1, a2 are rounded to float; "
                             "export form='ss' or precision='double'")


def _source_sos(name: str, real: str, K: ct.StateSpace, precision: str) -> tuple[str, int]:
    if precision == "single":
        check_single_precision(K, "sos")
    sos, gain = sos_coefficients(K)
    ns = sos.shape[0]
    if ns == 0:
        body = f"""{real} {name}_step({name}_state_t *s, {real} y)
{{
    (void)s;
    return {_lit(gain, precision)} * y;
}}
"""
        return _source_common(name, real) + "\n" + _init_reset(name) + body, 0
    coef = f"static const {real} {name}_sos[{ns * 5}] = {_array(sos[:, [0, 1, 2, 4, 5]], precision, per_line=5)};\n"
    coef += f"static const {real} {name}_gain = {_lit(gain, precision)};\n"
    body = f"""/* section i: w = b0 v + z0;  z0 = b1 v − a1 w + z1;  z1 = b2 v − a2 w  (v: the section's input) */
{real} {name}_step({name}_state_t *s, {real} y)
{{
    {real} v = {name}_gain * y;
    int i;
    for (i = 0; i < {ns}; ++i) {{
        const {real} *c = &{name}_sos[5 * i];
        {real} w = c[0] * v + s->x[2 * i];
        s->x[2 * i] = c[1] * v - c[3] * w + s->x[2 * i + 1];
        s->x[2 * i + 1] = c[2] * v - c[4] * w;
        v = w;
    }}
    return v;
}}
"""
    return _source_common(name, real) + coef + "\n" + _init_reset(name) + body, 2 * ns


def _source_common(name: str, real: str) -> str:
    return f"""/* {name}.c — generated by hinf_lmi.export; C99, no dynamic memory. */
#include <string.h>
#include "{name}.h"

"""


def _init_reset(name: str) -> str:
    return f"""void {name}_init({name}_state_t *s)
{{
    memset(s, 0, sizeof(*s));
}}

void {name}_reset({name}_state_t *s)
{{
    memset(s->x, 0, sizeof(s->x));
}}

"""


def _readme(name: str, K: ct.StateSpace, form: str, precision: str, input_unit: str, output_unit: str,
            n_state: int) -> str:
    dt = float(K.dt)
    return f"""# {name} — generated discrete H∞ controller

Files: `{name}.h`, `{name}.c` (C99, `{precision}` precision, form `{form}`, {n_state} state variables).

Sample time: {dt!r} s ({1.0 / dt:.10g} Hz).  Call `{name}_step` exactly once per sample, at that rate; a
different rate changes the controller.

Signals:

- input `y` ({K.ninputs} value(s)): the controller's measurement in **{input_unit}** — for a mixed-sensitivity
  design the tracking error `e = r − y_plant`, in the units of the plant output the design used;
- output `u` ({K.noutputs} value(s)): the control signal in **{output_unit}** (the plant-input units of the design).

The code implements the difference equation exactly as designed (no scaling, no saturation, no anti-windup):
add the actuator limits of your target around it.

API:

```c
{name}_state_t s;
{name}_init(&s);                /* once */
u = {name}_step(&s, y);         /* every sample (SISO); MIMO: {name}_step(&s, y_vec, u_vec) */
{name}_reset(&s);               /* back to the zero state */
```
"""


def export_c(K_discrete: ct.StateSpace, name: str = "hinf_ctrl", precision: str = "double", form: str = "ss", *,
             input_unit: str = "units of the measured signal", output_unit: str = "units of the actuator command",
             bandwidth: float | None = None) -> dict[str, str]:
    """Generate a self-contained C99 implementation of a discrete controller.

    Parameters
    ----------
    K_discrete : control.StateSpace or TransferFunction
        Discrete controller (``dt > 0``), e.g. from :func:`discretize_controller`.
    name : str
        C identifier prefix: ``name_init``, ``name_step``, ``name_reset``, ``name_state_t``; file names
        ``name.h`` and ``name.c``.
    precision : {"double", "single"}
        C ``double`` or ``float`` arithmetic and coefficients.
    form : {"ss", "sos"}
        State-space difference equation (any size) or second-order sections (SISO only).
    input_unit, output_unit : str
        Units of ``y`` and ``u``, for the README.
    bandwidth : float, optional
        rad/s; the sample rate must be at least twice it (default: the controller's fastest pole/zero).

    Returns
    -------
    dict of str to str
        ``{"name.h": ..., "name.c": ..., "README.md": ...}``.

    Raises
    ------
    DiscreteTimeError
        ``K_discrete`` is continuous-time (use :func:`discretize_controller` first).
    InputError
        Bad name, precision or form; ``form="sos"`` for a MIMO controller; sample rate below twice the
        controller's bandwidth; a single-precision realisation that rounding breaks
        (:func:`check_single_precision`).

    Examples
    --------
    >>> import control as ct
    >>> files = export_c(ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.01), name="pi")
    >>> sorted(files), "pi_step" in files["pi.h"]
    (['README.md', 'pi.c', 'pi.h'], True)
    """
    K = _ss(K_discrete, "K_discrete")
    if not _is_discrete(K):
        raise DiscreteTimeError(f"K_discrete is continuous-time (dt={K.dt!r}): discretise it first with "
                                "discretize_controller(K, rate_hz)")
    if not (isinstance(name, str) and name.isidentifier() and name.isascii()):
        raise InputError(f"name must be a C identifier (letters, digits, underscores), got {name!r}")
    if precision not in PRECISIONS:
        raise InputError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    if form not in FORMS:
        raise InputError(f"form must be one of {FORMS}, got {form!r}")
    siso = K.ninputs == 1 and K.noutputs == 1
    if form == "sos" and not siso:
        raise InputError(f"form='sos' needs a SISO controller; this one has {K.ninputs} inputs and {K.noutputs} "
                         "outputs: use form='ss'")
    rate = 1.0 / float(K.dt)
    bw = controller_bandwidth(K)
    _check_rate(rate, bw, bandwidth, "export")
    real = "double" if precision == "double" else "float"
    if form == "ss":
        src = _source_ss(name, real, K, precision, siso)
        n_state = K.nstates
    else:
        src, n_state = _source_sos(name, real, K, precision)
    hdr = _header(name, real, n_state, K.ninputs, K.noutputs, form, float(K.dt), siso)
    return {f"{name}.h": hdr, f"{name}.c": src,
            "README.md": _readme(name, K, form, precision, input_unit, output_unit, n_state)}


def write_export(files: dict[str, str], out_dir: str | Path) -> list[Path]:
    """Write the files of :func:`export_c` into ``out_dir`` (created if needed); return their paths.

    Raises
    ------
    InputError
        ``files`` is not a mapping of plain file names to strings, or ``out_dir`` is an existing file.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"out_dir {str(out)!r} exists and is not a directory: give a directory path")
    if not isinstance(files, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in files.items()):
        raise InputError("files must map file names to file contents (the dict export_c returns)")
    for k in files:
        if Path(k).name != k or k in ("", ".", ".."):
            raise InputError(f"file name {k!r} must be a plain name without directories")
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, v in files.items():
        p = out / k
        p.write_text(v)
        paths.append(p)
    return paths
