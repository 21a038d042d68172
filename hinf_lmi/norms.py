"""H-infinity norm and certified stability test of continuous-time LTI systems.

**H-infinity norm.**  Our own implementation of the quadratically convergent Hamiltonian-matrix
algorithm of

    N. A. Bruinsma and M. Steinbuch, "A fast algorithm to compute the H-infinity-norm of a
    transfer function matrix", *Systems & Control Letters* 14(4):287-293, 1990,

built on the characterisation of Boyd, Balakrishnan and Kabamba (*Math. Control Signals
Systems* 2:207-219, 1989): for :math:`G(s) = C(sI-A)^{-1}B + D` without imaginary-axis poles and
:math:`\\gamma` not a singular value of :math:`D`, :math:`\\gamma` is a singular value of
:math:`G(j\\omega)` if and only if :math:`j\\omega` is an eigenvalue of

.. math::

    H(\\gamma) = \\begin{bmatrix} A - B R^{-1} D^T C & -\\gamma B R^{-1} B^T \\\\
                 \\gamma C^T S^{-1} C & -(A - B R^{-1} D^T C)^T \\end{bmatrix},
    \\quad R = D^T D - \\gamma^2 I,\\; S = D D^T - \\gamma^2 I.

Each iteration tests :math:`\\gamma = (1 + 2\\,\\mathrm{tol})\\,\\gamma_{lb}`, collects the imaginary-axis
eigenvalues :math:`j\\omega_1 < \\dots < j\\omega_k` of :math:`H(\\gamma)` and raises the lower bound to the
largest :math:`\\sigma_{\\max}(G(j m_i))` over the midpoints :math:`m_i = (\\omega_i + \\omega_{i+1})/2`.

Numerical safeguards (our choices):

* the realisation is balanced first (diagonal state similarity from LAPACK ``gebal``, exact in
  floating point, then a scalar similarity that equalises :math:`\\|B\\|` and :math:`\\|C\\|`);
* the test for imaginary-axis eigenvalues is deliberately generous (relative *and* absolute
  tolerance).  A spurious candidate only adds a midpoint at which :math:`\\sigma_{\\max}` is evaluated,
  so it cannot make the result wrong; a missed one could.  The iteration stops when no midpoint
  exceeds the tested level, which also guarantees termination in floating point;
* the starting lower bound is the maximum of :math:`\\sigma_{\\max}(G(j\\omega))` over
  :math:`\\omega \\in \\{0, \\infty\\} \\cup \\{|\\lambda_i|, |\\mathrm{Im}\\,\\lambda_i|\\}` (poles
  :math:`\\lambda_i`), a superset of the Bruinsma-Steinbuch choice; wide crossing intervals are also
  sampled at log-spaced interior points (their peak is asymmetric in linear frequency).

**Stability** (:func:`is_stable`, used by :func:`hinf_norm`) is judged on the eigenvalues of the
balanced :math:`A`: the pole :math:`\\lambda_i` counts as stable iff
:math:`\\mathrm{Re}\\,\\lambda_i < -(\\tau_r |\\lambda_i| + \\tau_a \\rho(A))`, with :math:`\\rho` the spectral
radius, :math:`\\tau_r` = :data:`STABILITY_REL_TOL` (damping-ratio floor) and :math:`\\tau_a` =
:data:`STABILITY_ABS_TOL` (round-off floor); the verdict is invariant under time and state scaling.
Computed eigenvalues can be wrong by up to :math:`\\epsilon\\,\\|A\\|\\,\\kappa_i` (eigenvalue condition
number :math:`\\kappa_i`), which matters for stiff closed loops (controller poles at 1e9 rad/s).
:func:`stability` therefore also tries to *certify* the verdict: either by first-order
perturbation bounds, :math:`\\mathrm{Re}\\,\\lambda_i + \\kappa_i\\,\\eta < 0` with
:math:`\\eta = 2(n+2)\\,\\epsilon\\,\\|A\\|_F`, or by a Lyapunov inequality: solve :math:`A^T P + P A = -I` and
check :math:`P \\succ 0` and :math:`\\|A^T P + P A + I\\|_F + 2(n+2)\\,\\epsilon\\,\\|A\\|_F\\|P\\|_F < 1` (the second
term bounds the rounding error of the residual), which proves :math:`A^T P + P A \\prec 0` for the
exact :math:`A`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg
import scipy.linalg.lapack

from ._linalg import eigh, eigvals, eigvalsh, gebal, lyap, norm2
from .checks import check_tf
from .errors import DiscreteTimeError, ImproperWeightError, InputError, SolverError

# imaginary-axis test for Hamiltonian eigenvalues, |Re| <= rel*|lambda| + abs*rho(H): generous on purpose (see the
# module docstring), false positives only cost one evaluation
from .tolerances import HAMILTONIAN_IMAG_ATOL, HAMILTONIAN_IMAG_RTOL

__all__ = [
    "HinfNormResult",
    "StabilityResult",
    "hinf_norm",
    "hinf_norm_result",
    "is_stable",
    "stability",
    "stability_and_norm",
    "stability_and_norm_result",
    "spectral_abscissa",
    "STABILITY_REL_TOL",
    "STABILITY_ABS_TOL",
]

_EPS = float(np.finfo(float).eps)
#: A pole counts as stable only if its decay rate exceeds this fraction of its modulus
#: (damping ratio above 1e-12): lightly damped resonances (zeta >= 1e-10) stay stable.
STABILITY_REL_TOL = 1e-12
#: ... plus this fraction of the spectral radius, about 4.5 machine epsilons (the round-off floor
#: of a backward-stable eigensolver): an exact integrator computed as -1e-16*rho is unstable, while
#: slow weight poles (4e-5 rad/s beside controller poles at 1e9 rad/s) remain stable.
STABILITY_ABS_TOL = 1e-15
#: Safety cap; the quadratic convergence needs 1-4 iterations in practice.
_MAX_ITER = 200
#: Interior sample points of a wide crossing interval [lo, hi] (hi > _WIDE * lo), as fractions
#: of its log-width, evaluated besides the Bruinsma-Steinbuch midpoint (lo + hi) / 2.  The peak of
#: a wide interval (first iterations) is asymmetric in linear frequency; these points reach it in
#: fewer iterations, while the midpoint keeps the quadratic convergence near the peak.  The best
#: sample is then improved by one parabolic vertex step (see _vertex_step).
_LOG_FRACTIONS = np.array([0.2, 0.35, 0.5, 0.65, 0.8])
_WIDE = 1.2
#: Interior points (fractions of the width) of narrow intervals, for the parabolic vertex step.
_LIN_FRACTIONS = np.array([0.25, 0.75])
#: At most this many successive parabolic steps; stop when a step gains less than _VERTEX_RTOL.
_VERTEX_STEPS = 3
_VERTEX_RTOL = 1e-11


@dataclass(frozen=True)
class StabilityResult:
    """Stability verdict for the eigenvalues of a state matrix, with a certification attempt.

    Attributes
    ----------
    stable : bool
        The eigenvalue test of :func:`is_stable` (what :func:`hinf_norm` uses).
    certified : bool
        ``True`` if stability is also proven despite round-off (perturbation bound or Lyapunov
        certificate, see the module docstring).  ``stable and not certified`` means the computed
        eigenvalues are stable but ill-conditioned: double precision cannot decide.
    spectral_abscissa : float
        Largest real part of the computed eigenvalues (``-inf`` for an empty matrix).
    worst_pole : complex
        The eigenvalue that violates (or is closest to violating) the test.
    abscissa_bound : float
        First-order upper bound :math:`\\max_i(\\mathrm{Re}\\,\\lambda_i + \\kappa_i\\eta)` on the spectral
        abscissa of the exact matrix (used to certify only when the perturbation discs of the
        eigenvalues are disjoint); ``nan`` when the Lyapunov certificate was tried first and decided.
    lyapunov_margin : float
        ``1 - ||R||_F - rounding bound`` of the Lyapunov certificate; positive certifies
        (``-inf`` if not attempted or ``P`` is not positive definite).
    """

    stable: bool
    certified: bool
    spectral_abscissa: float
    worst_pole: complex
    abscissa_bound: float
    lyapunov_margin: float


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
        ``0.0`` for a static gain).  If unstable, ``|Im p|`` of the worst pole ``p``.
    upper_bound : float
        Level certified by the last Hamiltonian test (no crossing): ``norm <= true norm <=
        upper_bound`` up to the accuracy of the frequency response; ``upper_bound / norm - 1
        <= 2 tol``.
    iterations : int
        Number of Hamiltonian eigenvalue problems solved.
    stable : bool
        Outcome of :func:`is_stable` on the realisation's A matrix.
    spectral_abscissa : float
        Largest real part of the computed poles (``-inf`` for a static gain).
    accuracy_estimate : float
        Relative change of the peak value when every entry of A is perturbed by one unit
        roundoff (two fixed sign patterns): the accuracy any double-precision method can reach on
        this realisation.  About 1e-15 for well-conditioned models; 1e-8..1e-3 for closed loops
        whose poles spread over 10+ decades (e.g. SLICOT SB10AD controllers with poles at
        1e9 rad/s), where SLICOT AB13DD is not more accurate either.  ``nan`` if unstable.
    """

    norm: float
    peak_frequency: float
    upper_bound: float
    iterations: int
    stable: bool
    spectral_abscissa: float
    accuracy_estimate: float


# --------------------------------------------------------------------------------------------
# input handling
# --------------------------------------------------------------------------------------------


def statespace_of(sys: Any, name: str = "sys") -> control.StateSpace:
    """Convert ``sys`` to a continuous-time ``StateSpace`` or raise a typed error."""
    if isinstance(sys, control.TransferFunction):
        if not sys.isctime():
            raise DiscreteTimeError(
                f"{name} is discrete-time (dt={sys.dt}); pass a continuous-time system (dt=0)."
            )
        check_tf(sys, name)
        try:
            sys = control.ss(sys)
        except ValueError as exc:  # improper transfer functions cannot be realised
            raise ImproperWeightError(
                f"{name} cannot be converted to state space ({exc}); it must be proper "
                "(numerator degree <= denominator degree)."
            ) from None
    elif isinstance(sys, (int, float, np.integer, np.floating, np.ndarray, list)) and not (
        isinstance(sys, bool)
    ):
        gain = np.array(sys, dtype=float)
        if gain.ndim > 2 or gain.size == 0:
            raise InputError(
                f"{name} as a static gain must be a scalar or a 2-D array, got shape {gain.shape}."
            )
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


def abcd(sys: control.StateSpace, name: str = "sys") -> tuple[np.ndarray, ...]:
    """Real float64 copies of the state-space matrices, checked to be finite."""
    mats = []
    for label, mat in zip("ABCD", (sys.A, sys.B, sys.C, sys.D)):
        arr = np.array(mat, dtype=float)
        if not np.isfinite(arr).all():
            raise InputError(f"{name}.{label} has non-finite entries (NaN or inf); fix the model.")
        mats.append(arr)
    a, b, c, d = mats
    n = a.shape[0]
    return a.reshape(n, n), b.reshape(n, d.shape[1]), c.reshape(d.shape[0], n), d


def _as_matrix_a(sys_or_a: Any, name: str) -> np.ndarray:
    """The A matrix of a system, or a square array given directly."""
    if isinstance(sys_or_a, (control.StateSpace, control.TransferFunction)):
        return abcd(statespace_of(sys_or_a, name), name)[0]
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
    if not np.isfinite(a).all():
        raise InputError(f"{name} has non-finite entries (NaN or inf).")
    return a


# --------------------------------------------------------------------------------------------
# numerical kernels (plain arrays; also used by hinf_lmi.loops)
# --------------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------------
# numerical kernels (plain arrays; also used by hinf_lmi.loops)
# --------------------------------------------------------------------------------------------


def scale_bc(b: np.ndarray, c: np.ndarray, scale: np.ndarray):
    """Apply the state scaling to B, C and equalise their norms by a scalar similarity."""
    b = b / scale[:, None]
    c = c * scale[None, :]
    nb = np.linalg.norm(b)
    nc = np.linalg.norm(c)
    if nb > 0.0 and nc > 0.0:
        t = np.sqrt(nb / nc)
        b = b / t
        c = c * t
    return b, c


def balance(a: np.ndarray, b: np.ndarray, c: np.ndarray):
    """Diagonal state similarity (gebal, no permutation) + scalar B/C equalisation."""
    ab, scale = gebal(a)
    bb, cb = scale_bc(b, c, scale)
    return ab, bb, cb


def freqresp(a, b, c, d, w: np.ndarray) -> np.ndarray:
    """``G(j w_k)`` for a vector of finite frequencies, shape ``(len(w), p, m)``."""
    n = a.shape[0]
    if n == 0:
        return np.broadcast_to(d.astype(complex), (w.shape[0],) + d.shape).copy()
    mats = (1j * w)[:, None, None] * np.eye(n) - a
    return c @ np.linalg.solve(mats, b.astype(complex)) + d


def _unstable_index(poles: np.ndarray, margin: float = 0.0) -> int:
    """Index of the pole that violates the stability test most, or -1 if all pass."""
    if poles.size == 0:
        return -1
    mod = np.abs(poles)
    excess = poles.real + STABILITY_REL_TOL * mod + STABILITY_ABS_TOL * mod.max() + margin
    i = int(np.argmax(excess))
    return i if excess[i] >= 0.0 else -1


def _lyapunov_margin(am: np.ndarray, norm_a: float) -> float:
    """``1 − ‖R‖_F − rounding bound`` of the Lyapunov certificate ``AᵀP + PA = −I + R`` (positive certifies;
    ``-inf`` when P is not numerically positive definite or the equation cannot be solved)."""
    n = am.shape[0]
    try:
        p = lyap(am.T, -np.eye(n))
    except (np.linalg.LinAlgError, ValueError):  # pragma: no cover - singular equation
        return -np.inf
    if not np.isfinite(p).all():
        return -np.inf
    p = 0.5 * (p + p.T)
    norm_p = float(np.linalg.norm(p))
    resid = am.T @ p + p @ am + np.eye(n)
    margin = 1.0 - float(np.linalg.norm(resid)) - 2 * (n + 2) * _EPS * norm_a * norm_p
    if eigvalsh(p)[0] <= (n + 2) * _EPS * norm_p:
        return -np.inf  # P is not (numerically) positive definite
    return margin


def _certify(a: np.ndarray, poles: np.ndarray, margin: float = 0.0, *,
             lyapunov_first: bool = False) -> StabilityResult:
    """Eigenvalue verdict and certification for ``a`` (balanced) with eigenvalues ``poles``.

    Either certificate suffices; ``lyapunov_first`` tries the Lyapunov one before the eigenvector bound (the
    verdict is the same; closed loops whose controller repeats the weights' poles have clustered eigenvalues,
    which the eigenvector bound never certifies, so verifying them starts with the Lyapunov matrix)."""
    n = a.shape[0]
    if n == 0:
        return StabilityResult(True, True, -np.inf, complex(np.nan, np.nan), -np.inf, np.inf)
    bad = _unstable_index(poles, margin)
    stable = bad < 0
    k = bad if bad >= 0 else int(np.argmax(poles.real))
    absc, worst = float(poles.real.max()), complex(poles[k])
    am = a + margin * np.eye(n) if margin else a
    norm_a = float(np.linalg.norm(am))
    lyap = -np.inf
    if stable and lyapunov_first:
        lyap = _lyapunov_margin(am, norm_a)
        if lyap > 0.0:
            return StabilityResult(stable, True, absc, worst, float("nan"), lyap)
    eta = 2 * (n + 2) * _EPS * norm_a
    w, vl, vr = scipy.linalg.eig(am, left=True, right=True, check_finite=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0)
        kappa = kappa / np.abs(np.sum(vl.conj() * vr, axis=0))
    radius = np.where(np.isfinite(kappa), kappa * eta, np.inf)
    bound = float(np.max(w.real + radius)) - margin
    # the first-order bounds are trusted only for isolated eigenvalues (disjoint discs); clusters
    # (near-defective eigenvalues) go to the Lyapunov certificate
    gaps = np.abs(w[:, None] - w[None, :]) - (radius[:, None] + radius[None, :])
    np.fill_diagonal(gaps, np.inf)
    certified = stable and bound + margin < 0.0 and bool(np.all(gaps > 0.0))
    if stable and not certified and not lyapunov_first:
        lyap = _lyapunov_margin(am, norm_a)
        certified = lyap > 0.0
    return StabilityResult(stable, bool(certified), absc, worst, bound, lyap)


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
        self.sigma_d = norm2(d) if not self.d_zero else 0.0
        if self.d_zero:
            self.bbt = b @ b.T
            self.ctc = c.T @ c
        elif self.p == 1 and self.m == 1:  # scalar D: no eigendecomposition needed
            ev_r = ev_s = np.array([d[0, 0] ** 2])
            u = w = np.ones((1, 1))
            self.ev_r, self.bu, self.utdc = ev_r, b @ u, u.T @ (d.T @ c)
            self.ev_s, self.ctw = ev_s, c.T @ w
        else:
            ev_r, u = eigh(d.T @ d)
            ev_s, w = eigh(d @ d.T)
            self.ev_r, self.bu, self.utdc = ev_r, b @ u, u.T @ (d.T @ c)
            self.ev_s, self.ctw = ev_s, c.T @ w

    def sigma_max(self, w: np.ndarray) -> np.ndarray:
        """Largest singular value of ``G(j w_k)``; ``w_k = inf`` gives ``sigma_max(D)``."""
        fin = w != np.inf
        if self.n == 0 or not fin.any():
            return np.full(w.shape[0], self.sigma_d)
        all_finite = fin.all()
        wf = w if all_finite else w[fin]
        mats = (1j * wf)[:, None, None] * self.eye - self.a
        g = self.c @ np.linalg.solve(mats, self.bc) + self.d
        if self.siso:
            g = g.reshape(wf.shape[0], -1)
            vals = np.sqrt((g * g.conj()).real.sum(axis=1))
        else:
            vals = np.linalg.svd(g, compute_uv=False)[:, 0]
        if all_finite:
            return vals
        out = np.full(w.shape[0], self.sigma_d)
        out[fin] = vals
        return out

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
    ev = eigvals(h)
    mod = np.abs(ev)
    rho = mod.max() if mod.size else 0.0
    on_axis = (np.abs(ev.real) <= HAMILTONIAN_IMAG_RTOL * mod + HAMILTONIAN_IMAG_ATOL * rho) & (ev.imag >= 0.0)
    # complex eigenvalues of a real matrix come in exact conjugate pairs: keep Im >= 0 only, each value once
    ws = np.sort(ev.imag[on_axis])
    return ws[np.r_[True, ws[1:] != ws[:-1]]] if ws.size > 1 else ws


def level_crossings(a, b, c, d, level: float) -> np.ndarray:
    """Candidate frequencies where a singular value of ``G(jw)`` equals ``level``.

    Eigenvalues of ``H(level)`` on the imaginary axis (generous test, so the result is a superset
    up to round-off).  Requires ``level`` not to be a singular value of ``D``; valid also for an
    unstable ``A`` (spurious candidates from imaginary-axis poles are possible).  Used by
    :mod:`hinf_lmi.loops` for crossover frequencies.
    """
    if a.shape[0] == 0:
        return np.empty(0)
    return _imag_axis_frequencies(_Realization(a, b, c, d).hamiltonian(level))


def _interval_points(ws: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Sample points of the intervals between crossings: ``(points, interval index, n_mid)``.

    The first ``n_mid = len(ws) - 1`` points are the Bruinsma-Steinbuch midpoints; then come
    interior points of every interval (log-spaced in wide ones, quartiles in narrow ones).
    """
    lo, hi = ws[:-1], ws[1:]
    nmid = lo.size
    mids = 0.5 * (lo + hi)
    wide = hi > _WIDE * lo
    inner = lo[:, None] + (hi - lo)[:, None] * _LIN_FRACTIONS
    if wide.any():
        llo = np.log(np.maximum(lo[wide], 1e-300))
        lhi = np.log(hi[wide])
        inner_w = np.exp(llo[:, None] + (lhi - llo)[:, None] * _LOG_FRACTIONS)
        idx_w = np.repeat(np.nonzero(wide)[0], _LOG_FRACTIONS.size)
        narrow = ~wide
        pts = np.concatenate((mids, inner[narrow].ravel(), inner_w.ravel()))
        ids = np.concatenate(
            (np.arange(nmid), np.repeat(np.nonzero(narrow)[0], _LIN_FRACTIONS.size), idx_w)
        )
    else:
        pts = np.concatenate((mids, inner.ravel()))
        ids = np.concatenate((np.arange(nmid), np.repeat(np.arange(nmid), _LIN_FRACTIONS.size)))
    return pts, ids, nmid


def _vertex_step(real, ws, pts, ids, vals, gamma: float) -> tuple[float, float]:
    """Best sample, improved by the vertex of a parabola through it and its neighbours.

    The crossing endpoints of the interval enter with the value ``gamma`` (exact for the largest
    singular value of a SISO system, a guess otherwise; it only steers where to evaluate).  Not
    needed for correctness: every evaluated value is a valid lower bound.  It brings the lower
    bound close enough to the peak that the next Hamiltonian test usually certifies it.
    """
    k = int(np.argmax(vals))
    best_v, best_w = float(vals[k]), float(pts[k])
    i = ids[k]
    sel = ids == i
    x = np.concatenate(([ws[i]], pts[sel], [ws[i + 1]]))
    y = np.concatenate(([gamma], vals[sel], [gamma]))
    order = np.argsort(x)
    x, y = x[order], y[order]
    j = int(np.searchsorted(x, best_w))
    if not 0 < j < x.size - 1:
        return best_v, best_w
    x0, x1, x2 = x[j - 1 : j + 2]
    y0, y1, y2 = y[j - 1 : j + 2]
    den = (x1 - x0) * (y1 - y2) - (x1 - x2) * (y1 - y0)
    if den == 0.0:
        return best_v, best_w
    wv = x1 - 0.5 * ((x1 - x0) ** 2 * (y1 - y2) - (x1 - x2) ** 2 * (y1 - y0)) / den
    if not x0 < wv < x2:
        return best_v, best_w
    # successive parabolic steps, one batched evaluation [w - h, w, w + h] each
    lo, hi = float(ws[i]), float(ws[i + 1])
    h = 0.25 * min(abs(wv - x1), x2 - x0)
    w = float(wv)
    for _ in range(_VERTEX_STEPS):
        h = min(h, 0.5 * (w - lo), 0.5 * (hi - w))
        if not h > 1e-12 * w:
            v = float(real.sigma_max(np.array([w]))[0])
            if v > best_v:
                best_v, best_w = v, w
            break
        xs = np.array([w - h, w, w + h])
        ys = real.sigma_max(xs)
        kk = int(np.argmax(ys))
        gain = ys[kk] - best_v
        if ys[kk] > best_v:
            best_v, best_w = float(ys[kk]), float(xs[kk])
        curv = ys[0] + ys[2] - 2.0 * ys[1]
        if not curv < 0.0 or gain < _VERTEX_RTOL * best_v:
            break
        step = 0.5 * h * (ys[0] - ys[2]) / curv
        if abs(step) > h:
            break
        w = w + step
        h = max(abs(step), 1e-3 * h)
    return best_v, best_w


#: Two fixed sign patterns for the componentwise perturbation of A in the accuracy estimate.
_PATTERN_RNG = np.random.default_rng(0x5EED)
_PATTERNS = _PATTERN_RNG.choice([-1.0, 1.0], size=(2, 64, 64))


def _sensitivity(a, b, c, d, w: float, value: float) -> float:
    """Relative change of ``sigma_max(G(jw))`` when every entry of ``a`` moves by one roundoff.

    ``a -> a * (1 + eps * R)`` with fixed sign patterns ``R`` (two of them).  Entrywise relative
    perturbations commute with the diagonal balancing, so this is the sensitivity of the value to
    the rounding of the given data: no double-precision method can be more accurate.
    """
    n = a.shape[0]
    if not (np.isfinite(w) and value > 0.0) or n == 0:
        return 0.0
    if n > _PATTERNS.shape[1]:
        pats = np.sign(np.sin(np.arange(1, 3)[:, None, None] * np.arange(n * n).reshape(1, n, n)))
    else:
        pats = _PATTERNS[:, :n, :n]
    mats = 1j * w * np.eye(n) - a * (1.0 + _EPS * pats)
    g = c @ np.linalg.solve(mats, b.astype(complex)) + d
    vals = np.linalg.svd(g, compute_uv=False)[:, 0]
    return float(np.max(np.abs(vals - value)) / value)


class PreparedRealization:
    """Balanced state matrix, its scaling, poles and stability test (shared by several B, C, D)."""

    __slots__ = ("a", "scale", "poles", "bad")

    def __init__(self, a: np.ndarray):
        self.a, self.scale = gebal(a)
        self.poles = eigvals(self.a) if a.shape[0] else np.empty(0, complex)
        self.bad = _unstable_index(self.poles)


def hinf_abcd(
    a, b, c, d, tol: float = 1e-10, prep: PreparedRealization | None = None, accuracy: bool = True
) -> HinfNormResult:
    """Bruinsma-Steinbuch iteration on plain matrices (see :func:`hinf_norm`).

    ``prep`` may carry the balanced ``a`` with its poles and stability test when several
    systems share the state matrix (S, T, ... of one closed loop); ``accuracy=False`` skips the
    accuracy estimate (reported as ``nan``).
    """
    n = a.shape[0]
    if n == 0:
        g = float(np.linalg.norm(d, 2)) if d.size else 0.0
        return HinfNormResult(g, 0.0, g, 0, True, -np.inf, 0.0)
    if prep is None:
        prep = PreparedRealization(a)
    poles = prep.poles
    absc = float(poles.real.max())
    if prep.bad >= 0:
        w_bad = float(abs(poles[prep.bad].imag))
        return HinfNormResult(np.inf, w_bad, np.inf, 0, False, absc, np.nan)
    bb, cb = scale_bc(b, c, prep.scale)
    real = _Realization(prep.a, bb, cb, d)

    # starting lower bound: omega in {0, inf, |p_i|, |Im p_i|}
    wcand = np.concatenate(([0.0, np.inf], np.abs(poles), np.abs(poles.imag[poles.imag > 0])))
    vals = real.sigma_max(wcand)
    k = int(np.argmax(vals))
    gamma_lb, w_peak = float(vals[k]), float(wcand[k])
    it = 0
    gamma = gamma_lb
    if gamma_lb == 0.0 and (not np.any(b) or not np.any(c)):  # G == D == 0
        return HinfNormResult(0.0, 0.0, 0.0, 0, True, absc, 0.0)
    if gamma_lb == 0.0:
        # G vanishes at every candidate but is not identically zero: probe a log grid
        mods = np.abs(poles)
        wgrid = np.logspace(np.log10(mods.min()) - 2, np.log10(mods.max()) + 2, 200)
        vals = real.sigma_max(wgrid)
        k = int(np.argmax(vals))
        gamma_lb, w_peak = float(vals[k]), float(wgrid[k])
    if gamma_lb > 0.0:
        for it in range(1, _MAX_ITER + 2):
            if it > _MAX_ITER:  # pragma: no cover - each pass raises the bound by (1 + 2 tol)
                raise SolverError(
                    f"hinf_norm: Bruinsma-Steinbuch iteration did not converge in {_MAX_ITER} "
                    f"iterations (bounds {gamma_lb:.16g}..{gamma:.16g}); pass a larger tol."
                )
            gamma = (1.0 + 2.0 * tol) * gamma_lb
            ws = _imag_axis_frequencies(real.hamiltonian(gamma))
            if ws.size < 2:
                break
            pts, ids, nmid = _interval_points(ws)
            vals = real.sigma_max(pts)
            if not vals[:nmid].max() > gamma:  # no midpoint above the level: an upper bound
                break
            gamma_lb, w_peak = _vertex_step(real, ws, pts, ids, vals, gamma)
    else:
        gamma = 0.0
    acc = _sensitivity(prep.a, bb, cb, d, w_peak, gamma_lb) if accuracy else np.nan
    return HinfNormResult(gamma_lb, w_peak, gamma, it, True, absc, float(acc))


# --------------------------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------------------------


def spectral_abscissa(sys_or_a: Any) -> float:
    """Largest real part of the eigenvalues of ``A`` (computed on the balanced matrix).

    Parameters
    ----------
    sys_or_a : control.StateSpace, control.TransferFunction or array_like
        A continuous-time system (its realisation's A matrix is used) or a square matrix.

    Returns
    -------
    float
        :math:`\\max_i \\mathrm{Re}\\,\\lambda_i(A)`; ``-inf`` for an empty matrix (static gain).
        This is the computed value, not a certified one; use :func:`stability` for a verdict.
    """
    a = _as_matrix_a(sys_or_a, "sys_or_A")
    if a.shape[0] == 0:
        return -np.inf
    return float(np.linalg.eigvals(gebal(a)[0]).real.max())


def _margin_and_matrix(sys_or_a: Any, margin: float) -> tuple[float, np.ndarray]:
    """Validate ``margin`` (finite, >= 0) and return it with the A matrix of ``sys_or_a``."""
    margin = float(margin)
    if not np.isfinite(margin) or margin < 0.0:
        raise InputError(f"margin must be a finite number >= 0, got {margin}.")
    return margin, _as_matrix_a(sys_or_a, "sys_or_A")


def stability(sys_or_a: Any, *, margin: float = 0.0) -> StabilityResult:
    """Stability verdict of :func:`is_stable` plus an attempt to certify it (module docstring).

    Parameters
    ----------
    sys_or_a : control.StateSpace, control.TransferFunction or array_like
        A continuous-time system (the A matrix of its realisation, hidden modes included) or a
        square real matrix.
    margin : float, optional
        Required decay rate in 1/s (``Re lambda < -margin``); must be finite and >= 0.

    Returns
    -------
    StabilityResult

    Raises
    ------
    InputError
        Bad type, non-square or non-finite matrix, or a negative/non-finite ``margin``.
    """
    margin, a = _margin_and_matrix(sys_or_a, margin)
    ab, _ = gebal(a)
    poles = eigvals(ab) if a.shape[0] else np.empty(0, complex)
    return _certify(ab, poles, margin)


def _norm_input(sys: Any, tol: float) -> tuple[tuple[np.ndarray, ...], float]:
    """Checked ``(A, B, C, D)`` of ``sys`` and the norm tolerance (shared by the public norm routines)."""
    tol = float(tol)
    if not (0.0 < tol <= 1e-2):
        raise InputError(f"tol must lie in (0, 0.01], got {tol}.")
    return abcd(statespace_of(sys)), tol


def stability_and_norm(sys: Any, tol: float = 1e-10) -> tuple[StabilityResult, float]:
    """:func:`stability` and :func:`hinf_norm` of one system, sharing its balancing and eigenvalues.

    What the verification of every delivered controller needs (the closed loop's certified stability and its
    H∞ norm, ``inf`` when unstable), at the cost of one eigendecomposition less.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or static gain
    tol : float, optional
        As for :func:`hinf_norm`.

    Returns
    -------
    (StabilityResult, float)
    """
    stab, res = stability_and_norm_result(sys, tol)
    return stab, float(res.norm)


def stability_and_norm_result(sys: Any, tol: float = 1e-10, *, lyapunov_first: bool = False
                              ) -> tuple[StabilityResult, HinfNormResult]:
    """:func:`stability_and_norm` with the norm's :class:`HinfNormResult` (peak frequency included).

    ``lyapunov_first`` tries the Lyapunov certificate of stability before the eigenvector bound: the same verdict,
    faster on closed loops with clustered eigenvalues (a controller that repeats the weights' poles), which the
    eigenvector bound never certifies; ``abscissa_bound`` is then ``nan`` when the Lyapunov matrix decided."""
    (a, b, c, d), tol = _norm_input(sys, tol)
    prep = PreparedRealization(a)
    stab = _certify(prep.a, prep.poles, 0.0, lyapunov_first=lyapunov_first)
    return stab, hinf_abcd(a, b, c, d, tol, prep=prep, accuracy=False)


def is_stable(sys_or_a: Any, *, margin: float = 0.0) -> bool:
    """Whether all eigenvalues of ``A`` lie in the open left half-plane (with a margin).

    The pole :math:`\\lambda_i` of the balanced ``A`` counts as stable iff

    .. math::

        \\mathrm{Re}\\,\\lambda_i < -(\\tau_r |\\lambda_i| + \\tau_a \\rho(A) + \\mathrm{margin}),

    with :math:`\\rho(A)` the spectral radius, ``tau_r = STABILITY_REL_TOL`` (1e-12, a damping-ratio
    floor) and ``tau_a = STABILITY_ABS_TOL`` (1e-15, about the round-off of a backward-stable
    eigensolver relative to :math:`\\rho`).  Multiplying ``A`` by a positive constant or applying a
    diagonal state scaling does not change the verdict (for ``margin = 0``).  An exact
    imaginary-axis pole, and a pole closer to the axis than round-off can resolve, are unstable.
    For ill-conditioned matrices the computed eigenvalues may be wrong; :func:`stability` reports
    whether the verdict can be certified.

    Parameters
    ----------
    sys_or_a : control.StateSpace, control.TransferFunction or array_like
        A continuous-time system (the A matrix of its realisation, hidden modes included) or a
        square real matrix.
    margin : float, optional
        Required decay rate in 1/s; must be finite and >= 0.

    Returns
    -------
    bool
        ``True`` if stable (a static gain is stable).

    Raises
    ------
    InputError
        Bad type, non-square or non-finite matrix, or a negative/non-finite ``margin``.
    """
    margin, a = _margin_and_matrix(sys_or_a, margin)
    if a.shape[0] == 0:
        return True
    return _unstable_index(np.linalg.eigvals(gebal(a)[0]), margin) < 0


def hinf_norm_result(sys: Any, tol: float = 1e-10) -> HinfNormResult:
    """H-infinity norm with diagnostics; see :func:`hinf_norm`.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or static gain
        Continuous-time system (any number of inputs and outputs, D may be nonzero).
    tol : float, optional
        Relative tolerance of the Bruinsma-Steinbuch iteration, in (0, 0.01].

    Returns
    -------
    HinfNormResult
    """
    abcd, tol = _norm_input(sys, tol)
    return hinf_abcd(*abcd, tol)


def hinf_norm(sys: Any, tol: float = 1e-10) -> tuple[float, float]:
    """H-infinity norm and peak frequency of a continuous-time system.

    Implements the quadratically convergent Hamiltonian algorithm of Bruinsma and Steinbuch
    (1990) on a balanced realisation; see the module docstring.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or static gain
        Continuous-time system; a transfer function is converted with ``control.ss``, a number
        or 2-D array is a static gain.  Non-square systems and nonzero feedthrough are supported.
    tol : float, optional
        Relative tolerance: the returned value is attained (it is :math:`\\sigma_{\\max}` at the
        returned frequency) and lies within a factor ``1 + 2 tol`` below the norm (up to the
        round-off of the frequency response, see ``HinfNormResult.accuracy_estimate``).

    Returns
    -------
    norm : float
        :math:`\\sup_\\omega \\sigma_{\\max}(G(j\\omega))` if the realisation's A matrix (hidden
        modes included, as internal stability of an interconnection requires) passes
        :func:`is_stable`; ``inf`` otherwise.  Unlike ``control.linfnorm`` (the L-infinity norm)
        it is infinite for an unstable system.
    peak_frequency : float
        Frequency in rad/s where the norm is attained: ``0.0`` for a static gain (as
        ``control.linfnorm``), ``inf`` if the supremum is only reached as
        :math:`\\omega \\to \\infty` (it then equals :math:`\\sigma_{\\max}(D)`).  For an unstable
        system, ``|Im p|`` of the pole ``p`` that violates the stability test most (the frequency
        of an imaginary-axis pole).

    Raises
    ------
    InputError
        ``sys`` is not a state-space, transfer-function or static-gain model, has non-finite
        entries, or ``tol`` is outside (0, 0.01].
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
    abcd, tol = _norm_input(sys, tol)
    # the accuracy estimate of hinf_norm_result is not part of this result: skip it
    res = hinf_abcd(*abcd, tol, accuracy=False)
    return res.norm, res.peak_frequency
