"""H-infinity norm and stability tests of continuous-time LTI systems.

The H-infinity norm is computed by our own implementation of the quadratically convergent
Hamiltonian-matrix algorithm of

    N. A. Bruinsma and M. Steinbuch, "A fast algorithm to compute the H-infinity-norm of a
    transfer function matrix", *Systems & Control Letters* 14(4):287-293, 1990,

which rests on the characterisation of Boyd, Balakrishnan and Kabamba (*Math. Control Signals
Systems* 2:207-219, 1989): for a stable :math:`G(s) = C(sI-A)^{-1}B + D` and
:math:`\\gamma > \\sigma_{\\max}(D)`, :math:`\\gamma` is a singular value of :math:`G(j\\omega)` if and
only if :math:`j\\omega` is an eigenvalue of the Hamiltonian matrix

.. math::

    H(\\gamma) = \\begin{bmatrix} A - B R^{-1} D^T C & -\\gamma B R^{-1} B^T \\\\
                 \\gamma C^T S^{-1} C & -(A - B R^{-1} D^T C)^T \\end{bmatrix},
    \\quad R = D^T D - \\gamma^2 I,\\; S = D D^T - \\gamma^2 I.

Each iteration tests :math:`\\gamma = (1 + 2\\,\\mathrm{tol})\\,\\gamma_{lb}`, collects the imaginary-axis
eigenvalues :math:`j\\omega_1 < \\dots < j\\omega_k` of :math:`H(\\gamma)` and raises the lower bound to the
largest :math:`\\sigma_{\\max}(G(j m_i))` over the midpoints :math:`m_i = (\\omega_i + \\omega_{i+1})/2`.

Numerical safeguards (our choices, documented in :func:`hinf_norm`):

* the realisation is balanced first (diagonal state similarity from LAPACK ``gebal``, then a scalar
  similarity that equalises :math:`\\|B\\|` and :math:`\\|C\\|`); the norm is invariant under both;
* the test for imaginary-axis eigenvalues is deliberately generous (relative *and* absolute
  tolerance).  A spurious candidate only adds a midpoint at which :math:`\\sigma_{\\max}` is evaluated,
  so it can never make the result wrong; a missed one could.  The iteration stops when no midpoint
  exceeds the tested level, which also guarantees termination in floating point;
* the starting lower bound is the maximum of :math:`\\sigma_{\\max}(G(j\\omega))` over
  :math:`\\omega \\in \\{0, \\infty\\} \\cup \\{|\\lambda_i|, |\\mathrm{Im}\\,\\lambda_i|\\}` (poles
  :math:`\\lambda_i`), a superset of the Bruinsma-Steinbuch choice.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg
import scipy.linalg.lapack

from .errors import DiscreteTimeError, ImproperWeightError, InputError, SolverError

__all__ = [
    "HinfNormResult",
    "hinf_norm",
    "hinf_norm_result",
    "is_stable",
    "spectral_abscissa",
    "STABILITY_REL_TOL",
    "STABILITY_ABS_TOL",
]

#: A pole counts as stable only if its decay rate exceeds this fraction of its modulus
#: (damping ratio above 1e-12): lightly damped resonances (zeta >= 1e-10) stay stable.
STABILITY_REL_TOL = 1e-12
#: ... plus this fraction of the spectral radius: about 4.5 machine epsilons, the round-off floor
#: of a backward-stable eigensolver, so an exact integrator computed as -1e-16*rho is unstable while
#: slow weight poles (1e-5 rad/s beside controller poles at 1e9 rad/s) remain stable.
STABILITY_ABS_TOL = 1e-15

#: Imaginary-axis test for Hamiltonian eigenvalues: |Re| <= rel*|lambda| + abs*rho(H).
#: Generous on purpose (see module docstring): false positives only cost one evaluation.
_IMAG_REL_TOL = 1e-6
_IMAG_ABS_TOL = 1e-8
#: Safety cap; the quadratic convergence needs 2-6 iterations in practice.
_MAX_ITER = 200


@dataclass(frozen=True)
class HinfNormResult:
    """H-infinity norm of a continuous-time system with diagnostics.

    Attributes
    ----------
    norm : float
        The H-infinity norm, ``inf`` for an unstable system.  It is an attained value:
        ``norm == sigma_max(G(j * peak_frequency))`` up to round-off.
    peak_frequency : float
        Frequency in rad/s where the norm is attained (``inf`` if attained only at infinity,
        ``0.0`` for a static gain).  For an unstable system, ``|Im(p)|`` of the pole ``p`` that
        violates the stability test most.
    upper_bound : float
        Level certified by the last Hamiltonian test (no crossing), ``norm <= true norm <=
        upper_bound`` in exact arithmetic; ``upper_bound / norm - 1 <= 2 * tol``.
    iterations : int
        Number of Hamiltonian eigenvalue problems solved.
    stable : bool
        Outcome of :func:`is_stable` on the realisation's A matrix.
    spectral_abscissa : float
        Largest real part of the poles (``-inf`` for a static gain).
    """

    norm: float
    peak_frequency: float
    upper_bound: float
    iterations: int
    stable: bool
    spectral_abscissa: float


# --------------------------------------------------------------------------------------------
# input handling
# --------------------------------------------------------------------------------------------


def _as_statespace(sys: Any, name: str = "sys") -> control.StateSpace:
    """Convert ``sys`` to a continuous-time ``StateSpace`` or raise a typed error."""
    if isinstance(sys, control.TransferFunction):
        if not sys.isctime():
            raise DiscreteTimeError(
                f"{name} is discrete-time (dt={sys.dt}); pass a continuous-time system (dt=0)."
            )
        try:
            sys = control.ss(sys)
        except ValueError as exc:  # improper transfer functions cannot be realised
            raise ImproperWeightError(
                f"{name} cannot be converted to state space ({exc}); it must be proper "
                "(numerator degree <= denominator degree)."
            ) from None
    elif isinstance(sys, (int, float, np.integer, np.floating, np.ndarray, list)) and not isinstance(
        sys, bool
    ):
        gain = np.array(sys, dtype=float)
        if gain.ndim > 2 or gain.size == 0:
            raise InputError(f"{name} as a static gain must be a scalar or a 2-D array, got shape {gain.shape}.")
        gain = np.atleast_2d(gain)
        p, m = gain.shape
        sys = control.StateSpace(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((p, 0)), gain)
    elif not isinstance(sys, control.StateSpace):
        raise InputError(
            f"{name} must be a control.StateSpace, control.TransferFunction or a static gain "
            f"(number or 2-D array), got {type(sys).__name__}."
        )
    if not sys.isctime():
        raise DiscreteTimeError(
            f"{name} is discrete-time (dt={sys.dt}); pass a continuous-time system (dt=0)."
        )
    return sys


def _abcd(sys: control.StateSpace, name: str = "sys") -> tuple[np.ndarray, ...]:
    """Real float64 copies of the state-space matrices, checked to be finite."""
    mats = []
    for label, mat in zip("ABCD", (sys.A, sys.B, sys.C, sys.D)):
        arr = np.array(mat, dtype=float)
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{name}.{label} has non-finite entries (NaN or inf); fix the model.")
        mats.append(arr)
    a, b, c, d = mats
    n = a.shape[0]
    return a.reshape(n, n), b.reshape(n, d.shape[1]), c.reshape(d.shape[0], n), d


def _as_matrix_a(sys_or_a: Any, name: str) -> np.ndarray:
    """The A matrix of a system, or a square array given directly."""
    if isinstance(sys_or_a, (control.StateSpace, control.TransferFunction)):
        return _abcd(_as_statespace(sys_or_a, name), name)[0]
    try:
        a = np.array(sys_or_a, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"{name} must be a StateSpace, TransferFunction or a square real matrix, "
            f"got {type(sys_or_a).__name__}."
        ) from None
    if a.ndim == 0 and a.size == 1:
        a = a.reshape(1, 1)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise InputError(f"{name} must be a square matrix, got shape {a.shape}.")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} has non-finite entries (NaN or inf).")
    return a


# --------------------------------------------------------------------------------------------
# numerical kernels (plain arrays; also used by hinf_lmi.loops)
# --------------------------------------------------------------------------------------------


def _gebal(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """LAPACK ``dgebal`` scaling only (no permutation): ``(inv(T) A T, diag(T))``."""
    ba, _, _, scale, info = scipy.linalg.lapack.dgebal(a, scale=1, permute=0)
    if info != 0:  # pragma: no cover - dgebal only fails on invalid arguments
        return a, np.ones(a.shape[0])
    return ba, scale


def _balance(a: np.ndarray, b: np.ndarray, c: np.ndarray):
    """Diagonal state similarity (gebal, no permutation) + scalar B/C equalisation."""
    if a.shape[0] == 0:
        return a, b, c
    a, scale = _gebal(a)
    b = b / scale[:, None]
    c = c * scale[None, :]
    nb = np.linalg.norm(b)
    nc = np.linalg.norm(c)
    if nb > 0.0 and nc > 0.0:
        t = np.sqrt(nb / nc)
        b = b / t
        c = c * t
    return a, b, c


def _unstable_index(poles: np.ndarray, margin: float = 0.0) -> int:
    """Index of the pole that violates the stability test most, or -1 if all pass."""
    if poles.size == 0:
        return -1
    mod = np.abs(poles)
    rho = mod.max()
    excess = poles.real + STABILITY_REL_TOL * mod + STABILITY_ABS_TOL * rho + margin
    i = int(np.argmax(excess))
    return i if excess[i] >= 0.0 else -1


def _freqresp(a, b, c, d, w: np.ndarray) -> np.ndarray:
    """``G(j w_k)`` for a vector of finite frequencies, shape ``(len(w), p, m)``."""
    n = a.shape[0]
    if n == 0:
        return np.broadcast_to(d.astype(complex), (w.shape[0],) + d.shape).copy()
    mats = (1j * w)[:, None, None] * np.eye(n) - a
    return c @ np.linalg.solve(mats, b.astype(complex)) + d


class _Realization:
    """A (balanced) realisation with the pieces of ``H(gamma)`` precomputed.

    ``R^-1 = (D^T D - gamma^2 I)^-1`` and ``S^-1`` are applied through the symmetric eigen-
    decompositions of ``D^T D`` and ``D D^T``, so that assembling ``H(gamma)`` for a new level
    costs a few small matrix products.
    """

    __slots__ = ("a", "b", "bc", "c", "d", "n", "p", "m", "eye", "siso", "sigma_d",
                 "d_zero", "bbt", "ctc", "bu", "utdc", "ev_r", "ctw", "ev_s")  # fmt: skip

    def __init__(self, a, b, c, d):
        self.a, self.b, self.c, self.d = a, b, c, d
        self.bc = b.astype(complex)
        self.n = a.shape[0]
        self.p, self.m = d.shape
        self.eye = np.eye(self.n)
        self.siso = self.p == 1 or self.m == 1
        self.d_zero = not np.any(d)
        self.sigma_d = float(np.linalg.norm(d, 2)) if d.size and not self.d_zero else 0.0
        if self.d_zero:
            self.bbt = b @ b.T
            self.ctc = c.T @ c
        else:
            ev_r, u = np.linalg.eigh(d.T @ d)
            ev_s, w = np.linalg.eigh(d @ d.T)
            self.ev_r, self.bu, self.utdc = ev_r, b @ u, u.T @ (d.T @ c)
            self.ev_s, self.ctw = ev_s, c.T @ w

    def sigma_max(self, w: np.ndarray) -> np.ndarray:
        """Largest singular value of ``G(j w_k)``; ``w_k = inf`` gives ``sigma_max(D)``."""
        inf = w == np.inf
        if inf.any():
            out = np.full(w.shape[0], self.sigma_d)
            fin = ~inf
            if fin.any():
                out[fin] = self.sigma_max(w[fin])
            return out
        if self.n == 0:
            return np.full(w.shape[0], self.sigma_d)
        mats = (1j * w)[:, None, None] * self.eye - self.a
        g = self.c @ np.linalg.solve(mats, self.bc) + self.d
        if self.siso:
            return np.sqrt(np.sum(g.real**2 + g.imag**2, axis=(1, 2)))
        return np.linalg.svd(g, compute_uv=False)[:, 0]

    def hamiltonian(self, gamma: float) -> np.ndarray:
        """The Bruinsma-Steinbuch Hamiltonian ``H(gamma)`` (``gamma`` not a singular value of D)."""
        n = self.n
        h = np.empty((2 * n, 2 * n))
        if self.d_zero:
            h11 = self.a
            h[:n, n:] = self.bbt / gamma
            h[n:, :n] = self.ctc / -gamma
        else:
            g2 = gamma * gamma
            bu_r = self.bu / (self.ev_r - g2)  # B U diag(1/(sigma^2 - gamma^2))
            h11 = self.a - bu_r @ self.utdc  # A - B R^-1 D^T C
            h[:n, n:] = -gamma * (bu_r @ self.bu.T)  # -gamma B R^-1 B^T
            h[n:, :n] = gamma * ((self.ctw / (self.ev_s - g2)) @ self.ctw.T)  # gamma C^T S^-1 C
        h[:n, :n] = h11
        h[n:, n:] = -h11.T
        return h


def _imag_axis_frequencies(h: np.ndarray) -> np.ndarray:
    """Sorted ``|Im(lambda)|`` of the eigenvalues of ``h`` that may lie on the imaginary axis."""
    ev = np.linalg.eigvals(h)
    mod = np.abs(ev)
    rho = mod.max() if mod.size else 0.0
    on_axis = (np.abs(ev.real) <= _IMAG_REL_TOL * mod + _IMAG_ABS_TOL * rho) & (ev.imag >= 0.0)
    # complex eigenvalues of a real matrix come in exact conjugate pairs: keep Im >= 0 only
    return np.unique(ev.imag[on_axis])


def _level_crossings(a, b, c, d, level: float) -> np.ndarray:
    """Candidate frequencies where a singular value of ``G(jw)`` equals ``level``.

    Eigenvalues of ``H(level)`` on the imaginary axis (generous test, so the result is a superset
    up to round-off).  Requires ``level`` not to be a singular value of ``D``; valid also for an
    unstable ``A`` (spurious candidates from imaginary-axis poles are possible).  Used by
    :mod:`hinf_lmi.loops` for crossover frequencies.
    """
    if a.shape[0] == 0:
        return np.empty(0)
    return _imag_axis_frequencies(_Realization(a, b, c, d).hamiltonian(level))


#: Interior sample points of a wide crossing interval [lo, hi] (hi > _WIDE * lo), as fractions
#: of its log-width, evaluated besides the Bruinsma-Steinbuch midpoint (lo + hi) / 2.  The peak of
#: a wide interval (first iterations) is asymmetric in linear frequency; these points reach it in
#: fewer iterations, while the midpoint keeps the quadratic convergence near the peak.
_LOG_FRACTIONS = np.array([0.2, 0.35, 0.5, 0.65, 0.8])
_WIDE = 1.2
#: Parabolic refinement of the best sample: at most this many steps, down to this relative
#: step in frequency.
_PARABOLIC_STEPS = 0
_PARABOLIC_XTOL = 1e-9


def _interval_points(ws: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Sample points of the intervals between crossings: ``(points, interval id, n_mid)``.

    The first ``n_mid = len(ws) - 1`` points are the midpoints of all intervals.
    """
    lo, hi = ws[:-1], ws[1:]
    nmid = lo.size
    wide = np.nonzero(hi > _WIDE * lo)[0]
    if wide.size == 0:
        return 0.5 * (lo + hi), np.arange(nmid), nmid
    pos = wide[lo[wide] > 0.0]
    zero = wide[lo[wide] <= 0.0]
    llo = np.log(lo[pos])
    inner_pos = np.exp(llo[:, None] + (np.log(hi[pos]) - llo)[:, None] * _LOG_FRACTIONS)
    inner_zero = lo[zero, None] + (hi - lo)[zero, None] * _LOG_FRACTIONS
    pts = np.concatenate((0.5 * (lo + hi), inner_pos.ravel(), inner_zero.ravel()))
    ids = np.concatenate(
        (np.arange(nmid), np.repeat(pos, _LOG_FRACTIONS.size), np.repeat(zero, _LOG_FRACTIONS.size))
    )
    return pts, ids, nmid


def _best_point(real: "_Realization", pts, ids, vals, ws) -> tuple[float, float]:
    """Largest sampled value, then a few safeguarded parabolic steps towards the local peak.

    Not needed for correctness (every attained value is a valid lower bound): it moves the
    lower bound to the peak at the cost of a few frequency-response evaluations, so that the
    next Hamiltonian test (the expensive step) usually certifies convergence.
    """
    k = int(np.argmax(vals))
    best_v, best_w = float(vals[k]), float(pts[k])
    lo, hi = float(ws[ids[k]]), float(ws[ids[k] + 1])
    same = pts[ids == ids[k]]
    # half-spacing of the samples around the best one
    nbr = np.abs(same - best_w)
    nbr = nbr[nbr > 0.0]
    h = 0.5 * float(nbr.min()) if nbr.size else 0.25 * (hi - lo)
    w, v = best_w, best_v
    for _ in range(_PARABOLIC_STEPS):
        h = min(h, 0.5 * (w - lo), 0.5 * (hi - w))
        if not h > _PARABOLIC_XTOL * w:
            break
        y = real.sigma_max(np.array([w - h, w + h]))
        for yy, xx in ((y[0], w - h), (y[1], w + h)):
            if yy > best_v:
                best_v, best_w = float(yy), xx
        curv = y[0] + y[1] - 2.0 * v
        if not curv < 0.0:  # not locally concave (e.g. crossing singular values): stop here
            break
        step = 0.5 * h * (y[0] - y[1]) / curv
        if abs(step) > h:  # vertex outside the sampled bracket: move to the best sample
            w, v = best_w, best_v
            continue
        w = min(max(w + step, lo), hi)
        v = float(real.sigma_max(np.array([w]))[0])
        if v > best_v:
            best_v, best_w = v, w
        h = max(abs(step), h * 1e-3)
        w, v = best_w, best_v
    return best_v, best_w


def _hinf_abcd(
    a, b, c, d, tol: float = 1e-10, *, balanced: bool = False, poles: np.ndarray | None = None
) -> HinfNormResult:
    """Bruinsma-Steinbuch iteration on plain matrices (see :func:`hinf_norm`).

    ``poles`` may pass the eigenvalues of ``a`` when already known (``a`` must then be the
    balanced matrix, ``balanced=True``).
    """
    n = a.shape[0]
    if n == 0:
        g = float(np.linalg.norm(d, 2)) if d.size else 0.0
        return HinfNormResult(g, 0.0, g, 0, True, -np.inf)
    if not balanced:
        a, b, c = _balance(a, b, c)
        poles = None
    if poles is None:
        poles = np.linalg.eigvals(a)
    absc = float(poles.real.max())
    bad = _unstable_index(poles)
    if bad >= 0:
        return HinfNormResult(np.inf, float(abs(poles[bad].imag)), np.inf, 0, False, absc)
    real = _Realization(a, b, c, d)

    # starting lower bound: omega in {0, inf, |p_i|, |Im p_i|}
    wcand = np.concatenate(([0.0, np.inf], np.abs(poles), np.abs(poles.imag[poles.imag > 0])))
    vals = real.sigma_max(wcand)
    k = int(np.argmax(vals))
    gamma_lb, w_peak = float(vals[k]), float(wcand[k])
    if gamma_lb == 0.0:
        if not np.any(b) or not np.any(c):  # G == D and sigma_max(D) == 0
            return HinfNormResult(0.0, 0.0, 0.0, 0, True, absc)
        # G vanishes at every candidate but is not identically zero: probe a log grid
        mods = np.abs(poles)
        lo, hi = np.log10(max(mods.min(), 1e-300)) - 2, np.log10(max(mods.max(), 1e-300)) + 2
        wgrid = np.logspace(lo, hi, 200)
        vals = real.sigma_max(wgrid)
        k = int(np.argmax(vals))
        gamma_lb, w_peak = float(vals[k]), float(wgrid[k])
        if gamma_lb == 0.0:
            return HinfNormResult(0.0, 0.0, 0.0, 0, True, absc)

    for it in range(1, _MAX_ITER + 1):
        gamma = (1.0 + 2.0 * tol) * gamma_lb
        ws = _imag_axis_frequencies(real.hamiltonian(gamma))
        if ws.size < 2:
            return HinfNormResult(gamma_lb, w_peak, gamma, it, True, absc)
        pts, ids, nmid = _interval_points(ws)
        vals = real.sigma_max(pts)
        if not vals[:nmid].max() > gamma:  # no midpoint above the level: gamma is an upper bound
            return HinfNormResult(gamma_lb, w_peak, gamma, it, True, absc)
        gamma_lb, w_peak = _best_point(real, pts, ids, vals, ws)
    raise SolverError(  # pragma: no cover - the iteration provably progresses by (1+2 tol)
        f"hinf_norm: Bruinsma-Steinbuch iteration did not converge in {_MAX_ITER} iterations "
        f"(last bounds {gamma_lb:.16g}..{gamma:.16g}); pass a larger tol."
    )


# --------------------------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------------------------


def spectral_abscissa(sys_or_a: Any) -> float:
    """Largest real part of the eigenvalues of ``A``.

    Parameters
    ----------
    sys_or_a : control.StateSpace, control.TransferFunction or array_like
        A continuous-time system (its realisation's A matrix is used) or a square matrix.

    Returns
    -------
    float
        :math:`\\max_i \\mathrm{Re}\\,\\lambda_i(A)`; ``-inf`` for an empty matrix (static gain).
    """
    a = _as_matrix_a(sys_or_a, "sys_or_A")
    if a.shape[0] == 0:
        return -np.inf
    return float(np.linalg.eigvals(a).real.max())


def is_stable(sys_or_a: Any, *, margin: float = 0.0) -> bool:
    """Whether all eigenvalues of ``A`` lie strictly in the open left half-plane.

    The test is robust to time scaling and to poles spread over many decades: the pole
    :math:`\\lambda_i` counts as stable iff

    .. math::

        \\mathrm{Re}\\,\\lambda_i < -(\\tau_r |\\lambda_i| + \\tau_a \\rho(A) + \\mathrm{margin}),

    with :math:`\\rho(A)` the spectral radius, ``tau_r = STABILITY_REL_TOL`` (1e-12, a damping-ratio
    floor) and ``tau_a = STABILITY_ABS_TOL`` (1e-15, about the round-off of a backward-stable
    eigensolver relative to :math:`\\rho`).  Multiplying ``A`` by any positive constant does not
    change the verdict when ``margin = 0``.  An exact imaginary-axis pole is reported unstable;
    a pole closer to the axis than round-off can resolve is also reported unstable.

    Parameters
    ----------
    sys_or_a : control.StateSpace, control.TransferFunction or array_like
        A continuous-time system (the A matrix of its realisation, hidden modes included) or a
        square real matrix.
    margin : float, optional
        Required extra decay rate in 1/s (``Re lambda < -margin``); must be finite and >= 0.

    Returns
    -------
    bool
        ``True`` if stable (a static gain is stable).

    Raises
    ------
    InputError
        Bad type, non-square or non-finite matrix, or a negative/non-finite ``margin``.
    """
    margin = float(margin)
    if not np.isfinite(margin) or margin < 0.0:
        raise InputError(f"margin must be a finite number >= 0, got {margin}.")
    a = _as_matrix_a(sys_or_a, "sys_or_A")
    if a.shape[0] == 0:
        return True
    return _unstable_index(np.linalg.eigvals(a), margin) < 0


def hinf_norm_result(sys: Any, tol: float = 1e-10) -> HinfNormResult:
    """H-infinity norm with diagnostics; see :func:`hinf_norm`.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous-time system (any number of inputs and outputs, D may be nonzero).
    tol : float, optional
        Relative tolerance of the Bruinsma-Steinbuch iteration, in (0, 0.01].

    Returns
    -------
    HinfNormResult
    """
    tol = float(tol)
    if not (0.0 < tol <= 1e-2):
        raise InputError(f"tol must lie in (0, 0.01], got {tol}.")
    ss = _as_statespace(sys)
    return _hinf_abcd(*_abcd(ss), tol)


def hinf_norm(sys: Any, tol: float = 1e-10) -> tuple[float, float]:
    """H-infinity norm and peak frequency of a continuous-time system.

    Implements the quadratically convergent Hamiltonian algorithm of Bruinsma and Steinbuch
    (1990) on a balanced realisation; see the module docstring.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Continuous-time system; a transfer function is converted with ``control.ss``.  Static
        gains (no states), non-square systems and nonzero feedthrough are supported.
    tol : float, optional
        Relative tolerance: the returned value is attained (it is :math:`\\sigma_{\\max}` at the
        returned frequency) and lies within a factor ``1 + 2 tol`` below the norm.

    Returns
    -------
    norm : float
        :math:`\\sup_\\omega \\sigma_{\\max}(G(j\\omega))` for a stable system, ``inf`` if any pole fails
        :func:`is_stable` (stability of the realisation's A matrix, hidden modes included, which is
        what internal stability of an interconnection requires).  Unlike ``control.linfnorm``
        (the L-infinity norm) this is infinite for an unstable system.
    peak_frequency : float
        Frequency in rad/s where the norm is attained: ``0.0`` for a static gain (as
        ``control.linfnorm``), ``inf`` if the supremum is only reached as :math:`\\omega \\to \\infty`
        (it then equals :math:`\\sigma_{\\max}(D)`).  For an unstable system, ``|Im(p)|`` of the
        offending pole ``p`` (the resonance frequency of an imaginary-axis pole).

    Raises
    ------
    InputError
        ``sys`` is not a state-space or transfer-function model, has non-finite entries, or
        ``tol`` is outside (0, 0.01].
    DiscreteTimeError
        ``sys`` is discrete-time.
    ImproperWeightError
        ``sys`` is an improper transfer function.

    Examples
    --------
    >>> import control
    >>> g = control.tf([1.0], [1.0, 0.2, 1.0])      # zeta = 0.1 resonance
    >>> norm, w = hinf_norm(g)
    >>> round(norm, 6), round(w, 6)
    (5.025189, 0.989949)
    """
    res = hinf_norm_result(sys, tol)
    return res.norm, res.peak_frequency
