"""Fit a stable, minimum-phase weight to magnitude points (the MAGSHAPE / ``fitmagfrd`` job) by convex optimisation.

Method: a log-Chebyshev fit of the *squared* magnitude, a rational function whose coefficients enter linearly, by
bisection on LP feasibility problems, then spectral factorisation (S.-P. Wu, S. Boyd and L. Vandenberghe, "FIR
filter design via spectral factorization and convex optimization", in *Applied and Computational Control, Signals
and Circuits*, Birkhaeuser, 1999, for the change of variables to the squared magnitude; S. Boyd and
L. Vandenberghe, *Convex Optimization*, 2004, Sec. 4.2.5, for bisection on a quasiconvex problem):

1. Normalised units: ``x = (omega/omega0)^2`` with ``omega0`` the geometric mean of the sample frequencies, and
   magnitudes divided by their geometric mean.  This keeps the problem well conditioned over many decades.
2. The squared magnitude of a real rational ``W`` of order ``n`` and relative degree ``r`` is
   ``|W(j omega)|^2 = N(x)/D(x)`` with ``N``, ``D`` real polynomials in ``x`` of degree ``n - r`` and ``n``, both
   non-negative on ``x >= 0``; conversely every such pair is the squared magnitude of a stable, minimum-phase ``W``.
3. The fit ``min t  s.t.  mag_k^2 / t <= N(x_k)/D(x_k) <= t mag_k^2`` is quasiconvex: for fixed ``t`` the
   constraints are linear in the coefficients of ``(N, D)`` (monomial basis in ``x``).  Each bisection step solves
   the LP ``min sigma`` over the two fit inequalities relaxed by ``sigma``, an *envelope* (on a logarithmic grid
   between the samples ``|W|`` stays within ``ENVELOPE_DB`` of the log-log interpolated data, also relaxed by
   ``sigma``: no resonance the samples do not show), ``N >= 0`` and ``D >= D_MARGIN`` on a logarithmic grid
   reaching ``GRID_EXTENSION`` beyond the data (and at ``x = 0`` and ``x -> inf``), the optional bounds
   ``N <= ub^2 D`` and ``N >= lb^2 D`` as hard constraints, and the normalisation ``mean_k D(x_k)/(1+x_k)^n = 1``.
   Level ``t`` counts as feasible when the returned point satisfies the fit and envelope rows (``sigma <= 0``
   verified on the point) and the positivity rows; the LP itself is always feasible unless the bounds contradict
   each other.  The LPs are solved with Clarabel through cvxpy; ``t`` and the row scales enter as parameters, so the
   problem is compiled once.  The worst error of the fit is ``10 log10 t`` dB.
4. Scaling, which decides whether this works across 6+ decades: columns are scaled to unit max-norm; the bisection
   runs twice, first with rows scaled by ``mag_k^2 (1 + x_k)^n`` to a 0.05 dB bracket, then with every row divided
   by the size of its terms at that first solution (:meth:`_FitLP.rescale`), so that Clarabel's tolerances are
   relative to the size of ``N`` and ``D`` where they are evaluated.
5. Non-negativity holds on the grid only: where ``N`` or ``D`` has real positive roots (dips below zero between
   grid points) those points are added to the grid and the fit is repeated (at most ``MAX_REFINE`` times).
6. Spectral factorisation: each root ``x_r`` of ``N`` (resp. ``D``) gives the left-half-plane root
   ``s_r = -sqrt(-x_r)`` of ``N(-s^2)`` (resp. ``D(-s^2)``); ``W`` gets these zeros and poles and the gain that
   matches ``sqrt(N/D)`` on the samples.  Roots on the imaginary axis (an exact notch: a double root of ``N`` on
   ``x > 0``; or what remains of a dip after refinement) are moved into the left half-plane with a damping ratio
   of at least ``ZERO_SHIFT``, see :func:`_repair_axis_roots`, and counted in :attr:`MagshapeResult.moved_zeros`
   (zeros) and ``diagnostics["repaired_axis_poles"]`` (poles).  The result is therefore always stable and minimum
   phase.

The reported :attr:`MagshapeResult.max_error_db` is measured on the returned transfer function; ``lp_error_db`` is
the LP's optimum.  They agree to rounding unless roots had to be repaired.
"""

from __future__ import annotations

import math
import numbers
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import cvxpy as cp
import numpy as np

from hinf_lmi.errors import InfeasibleError, InputError, SolverError

#: A returned weight misses no hard bound by more than this (dB); the LP enforces them on its grid, and the
#: root repairs after it can move the response slightly.
BOUND_TOL_DB = 1e-3

__all__ = ["magshape", "MagshapeResult"]

#: Bisection stops when the bracket on the worst error is narrower than this (dB).
BISECTION_TOL_DB = 1e-5
#: Stage 1 of the bisection (rows as built) stops at this bracket width (dB); then rows are rescaled (_FitLP.rescale).
STAGE1_TOL_DB = 0.05
#: Smallest row scale, relative to the largest (guards against rows whose terms vanish at the stage-1 solution).
RHO_FLOOR = 1e-12
#: Two real positive roots of N closer than this (relative) are one double root: an exact notch (no grid cut).
PAIR_GAP = 1e-6
#: At most this many grid refinements (cuts where N or D dip below zero between grid points).
MAX_REFINE = 2
#: Hard cap on bisection steps (the bracket shrinks geometrically; ~25 steps are typical).
MAX_BISECTION = 80
#: Strict positivity margin of D on the grid (relative to the size of its terms): keeps the poles off the axis.
D_MARGIN = 1e-9
#: Between the samples |W| may deviate at most this much (dB) from the log-log interpolation of the data (plus the
#: fit error): forbids resonances that the samples do not show, and keeps the poles off the imaginary axis.
ENVELOPE_DB = 30.0
#: A solver point counts as non-negative on the grid if no scaled row is below -POSITIVITY_TOL (Clarabel's 1e-8).
POSITIVITY_TOL = 1e-8
#: Grid density for the positivity constraints (points per decade of omega).
GRID_PER_DECADE = 12
#: The positivity grid extends this factor beyond the lowest and highest given frequency.
GRID_EXTENSION = 100.0
#: A root s of N(-s^2) with |Re s| <= AXIS_TOL |s| counts as lying on the imaginary axis.
AXIS_TOL = 1e-7
#: Imaginary-axis roots at frequency w are moved to a damping ratio >= ZERO_SHIFT (notch depth about ZERO_SHIFT).
ZERO_SHIFT = 1e-6
#: An imaginary-axis root below this fraction of the lowest grid frequency counts as a root at s = 0.
ORIGIN_FRACTION = 1e-3
#: An imaginary-axis root of D is cancelled against a root of N closer than this (relative distance in x).
CANCEL_TOL = 1e-2
#: A leading coefficient of N contributing less than this (relative) at the top of the grid is treated as zero.
TRIM_TOL = 1e-12


@dataclass(frozen=True)
class MagshapeResult:
    """Result of :func:`magshape`.

    Attributes
    ----------
    W : control.TransferFunction
        The fitted weight: stable, minimum-phase, proper, denominator monic.
    max_error_db : float
        Worst ``|20 log10 |W(j w_k)| - 20 log10 mag_k|`` over the given samples, measured on ``W``.
    order : int
        Requested order (denominator degree of the squared-magnitude fit).
    relative_degree : int
        Requested relative degree (``order - deg N``).
    lp_error_db : float
        Optimal worst error of the squared-magnitude LP, ``10 log10 t*`` (upper end of the final bracket).
    bisection_iterations : int
        Number of LPs solved in the bisection (including the bracketing ones).
    solver_status : str
        cvxpy status of the LP that produced the returned coefficients.
    moved_zeros : int
        Number of imaginary-axis zeros moved into the left half-plane (exact notches; 0 in a regular fit).
    upper_violation_db : float
        ``max(20 log10 |W| - 20 log10 ub)`` over the upper bounds (``<= 0``: respected; ``-inf`` if none).
    lower_violation_db : float
        ``max(20 log10 lb - 20 log10 |W|)`` over the lower bounds (``<= 0``: respected; ``-inf`` if none).
    freq_scale : float
        The normalising frequency ``omega0`` (geometric mean of the sample frequencies), rad/s.
    solve_time : float
        Wall time of the whole fit, seconds.
    diagnostics : dict
        Further numbers: the final bracket (dB), the coefficients of ``N`` and ``D`` (ascending powers of the
        normalised ``x``), the gain scale, grid size and refinements, cancelled and repaired imaginary-axis roots,
        LPs whose solver status was not "optimal", numerator and denominator degrees of ``W``.
    """

    W: control.TransferFunction
    max_error_db: float
    order: int
    relative_degree: int
    lp_error_db: float
    bisection_iterations: int
    solver_status: str
    moved_zeros: int
    upper_violation_db: float
    lower_violation_db: float
    freq_scale: float
    solve_time: float
    diagnostics: dict = field(default_factory=dict)


# ----------------------------------------------------------------------------------------------------------------
# input checking


def _positive_vector(values: object, name: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"magshape: {name} must be a sequence of positive numbers ({exc})") from None
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1 or arr.size == 0:
        raise InputError(f"magshape: {name} must be a non-empty 1-D sequence, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"magshape: {name} contains NaN or inf at index {int(np.flatnonzero(~np.isfinite(arr))[0])}")
    if np.any(arr <= 0.0):
        bad = int(np.flatnonzero(arr <= 0.0)[0])
        raise InputError(f"magshape: {name} must be positive; {name}[{bad}] = {arr[bad]!r}")
    return arr


def _bounds(bounds: object, name: str) -> tuple[np.ndarray, np.ndarray]:
    if bounds is None:
        return np.empty(0), np.empty(0)
    try:
        arr = np.asarray(bounds, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"magshape: {name} must be a sequence of (freq, mag) pairs ({exc})") from None
    if arr.size == 0:
        return np.empty(0), np.empty(0)
    if arr.ndim == 1 and arr.size == 2:
        arr = arr.reshape(1, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"magshape: {name} must be a sequence of (freq, mag) pairs, got shape {arr.shape}")
    freqs = _positive_vector(arr[:, 0], f"{name} frequencies")
    mags = _positive_vector(arr[:, 1], f"{name} magnitudes")
    return freqs, mags


def _nonneg_int(value: object, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InputError(f"magshape: {name} must be an integer, got {value!r}")
    if int(value) < 0:
        raise InputError(f"magshape: {name} must be >= 0, got {int(value)}")
    return int(value)


# ----------------------------------------------------------------------------------------------------------------
# the LP


def _basis(x: np.ndarray, degree: int, order: int) -> np.ndarray:
    """Rows ``x^i / (1 + x)^order`` for i = 0..degree (row-scaled monomial basis)."""
    powers = np.arange(degree + 1)
    with np.errstate(over="ignore", under="ignore"):
        logx = np.log(x)[:, None]
        log1p = np.log1p(x)[:, None]
        return np.exp(powers[None, :] * logx - order * log1p)


class _FitLP:
    """The parametrised feasibility LP ``min sigma`` for a fixed level ``t`` (compiled once)."""

    def __init__(
        self,
        x: np.ndarray,
        m: np.ndarray,
        xg: np.ndarray,
        order: int,
        deg_n: int,
        upper: tuple[np.ndarray, np.ndarray],
        lower: tuple[np.ndarray, np.ndarray],
    ) -> None:
        n = order
        # squared target magnitude interpolated (log-log, clamped) on the grid: scales the N >= 0 rows
        order_x = np.argsort(x)
        mg2 = np.exp(np.interp(np.log(xg), np.log(x[order_x]), 2.0 * np.log(m[order_x])))
        # rows divided by s_k * m_k^2 (N) and s_k (D): both terms are ~ D_k / s_k = O(1) near the fit
        phi_n = _basis(x, deg_n, n) / (m * m)[:, None]
        phi_d = _basis(x, n, n)
        grid_n = _basis(xg, deg_n, n) / mg2[:, None]
        grid_d = _basis(xg, n, n)
        # column (Jacobi) scaling: the variables are a_i * cn_i and b_i * cd_i, so every column has unit max-norm;
        # without it the coefficients of N and D span many decades and Clarabel stalls ("inaccurate")
        self.cn = np.max(np.abs(np.vstack([phi_n, grid_n])), axis=0)
        self.cd = np.max(np.abs(np.vstack([phi_d, grid_d])), axis=0)
        self.a = cp.Variable(deg_n + 1)
        self.b = cp.Variable(n + 1)
        self.sigma = cp.Variable()
        # envelope: between the samples the fit stays within ENVELOPE_DB of the log-log interpolated data
        inside = (xg >= x.min()) & (xg <= x.max())
        self.env = 10.0 ** (ENVELOPE_DB / 10.0)
        self.fit_rows = (phi_n / self.cn, phi_d / self.cd)
        self.env_rows = (grid_n[inside] / self.cn, grid_d[inside] / self.cd)
        # positivity rows normalised to unit max-norm: the solver's tolerance is then relative to the size of the
        # terms of N(x_g) and D(x_g), also far outside the data where the rows are tiny
        gn, gd = grid_n / self.cn, grid_d / self.cd
        self.grid_rows = (
            gn / np.max(np.abs(gn), axis=1, keepdims=True),
            gd / np.max(np.abs(gd), axis=1, keepdims=True),
        )
        fit_n, fit_d = self.fit_rows[0] @ self.a, self.fit_rows[1] @ self.b
        env_n, env_d = self.env_rows[0] @ self.a, self.env_rows[1] @ self.b
        # per-row scale factors 1/rho (see rescale); t enters through p_up = t/rho and p_lo = 1/(t rho)
        k_env = int(inside.sum())
        self.inv_rho = (cp.Parameter(x.size, nonneg=True), cp.Parameter(k_env, nonneg=True))
        self.p_up = (cp.Parameter(x.size, nonneg=True), cp.Parameter(k_env, nonneg=True))
        self.p_lo = (cp.Parameter(x.size, nonneg=True), cp.Parameter(k_env, nonneg=True))
        self.rho = (np.ones(x.size), np.ones(k_env))
        self.inv_rho_grid = (
            cp.Parameter(xg.size, nonneg=True, value=np.ones(xg.size)),
            cp.Parameter(xg.size, nonneg=True, value=np.ones(xg.size)),
        )
        cons = [
            cp.multiply(self.inv_rho[0], fit_n) - cp.multiply(self.p_up[0], fit_d) <= self.sigma,
            cp.multiply(self.p_lo[0], fit_d) - cp.multiply(self.inv_rho[0], fit_n) <= self.sigma,
            cp.multiply(self.inv_rho[1], env_n) - self.env * cp.multiply(self.p_up[1], env_d) <= self.sigma,
            cp.multiply(self.p_lo[1], env_d) / self.env - cp.multiply(self.inv_rho[1], env_n) <= self.sigma,
            (np.mean(phi_d, axis=0) / self.cd) @ self.b == 1.0,
            self.sigma >= -1.0,
            # non-negativity on the grid, at x = 0 and at x -> inf
            cp.multiply(self.inv_rho_grid[0], self.grid_rows[0] @ self.a) >= 0.0,
            cp.multiply(self.inv_rho_grid[1], self.grid_rows[1] @ self.b) >= D_MARGIN,
            self.a[0] >= 0.0,
            self.a[deg_n] >= 0.0,
            self.b[0] >= D_MARGIN * self.cd[0],
            self.b[n] >= D_MARGIN * self.cd[n],
        ]
        for (xb, mb), sign in ((upper, 1.0), (lower, -1.0)):
            if xb.size:
                bn = _basis(xb, deg_n, n) / (mb * mb)[:, None] / self.cn
                bd = _basis(xb, n, n) / self.cd
                # upper: N <= ub^2 D  ->  N/(ub^2 s) - D/s <= 0 ; lower: D/s - N/(lb^2 s) <= 0
                cons.append(sign * (bn @ self.a - bd @ self.b) <= 0.0)
        self.problem = cp.Problem(cp.Minimize(self.sigma), cons)

    def rescale(self, a_scaled: np.ndarray, b_scaled: np.ndarray) -> None:
        """Divide every row by the size of its terms at a previous solution ``(a_scaled, b_scaled)``.

        The fit rows ``N/(m^2 s) - t D~`` are of the size of ``D~(x_k)``, and the positivity rows of the size of
        ``N`` and ``D`` at the grid point; both may span many decades (e.g. far outside the data, or when the
        fit is effectively of lower order).  The solver's absolute tolerance then limits how well the optimum
        ``t`` is resolved and lets ``N`` or ``D`` turn negative where they are small.  Dividing each row by
        ``sum_i |row_i coef_i|`` of a good estimate makes every row O(1), so tolerances become relative.
        Positive row scaling does not change the feasible set.
        """

        def size(rows: np.ndarray, coef: np.ndarray) -> np.ndarray:
            if rows.shape[0] == 0:
                return np.ones(0)
            d = np.abs(rows) @ np.abs(coef)
            top = float(d.max())
            return np.maximum(d, RHO_FLOOR * top) / top if top > 0.0 else np.ones(d.size)

        self.rho = (size(self.fit_rows[1], b_scaled), size(self.env_rows[1], b_scaled))
        self.inv_rho_grid[0].value = 1.0 / size(self.grid_rows[0], a_scaled)
        self.inv_rho_grid[1].value = 1.0 / size(self.grid_rows[1], b_scaled)

    def coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """Coefficients (ascending powers of x) of N and D of the last solve, unscaled."""
        return self.a.value / self.cn, self.b.value / self.cd

    def solve(self, t: float) -> tuple[bool | None, str]:
        """Is level ``t`` feasible?  ``True``/``False`` as certified, ``None`` if infeasible overall (bounds).

        Feasibility is judged on the returned point itself: the fit and envelope rows must hold with the
        computed coefficients (so an "inaccurate" solve that still gives a valid point counts), and the
        positivity rows must hold to ``POSITIVITY_TOL``.  Anything else counts as infeasible (conservative).
        """
        for k in range(2):
            inv = 1.0 / self.rho[k]
            self.inv_rho[k].value = inv
            self.p_up[k].value = t * inv
            self.p_lo[k].value = inv / t
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # cvxpy's "solution may be inaccurate": the point is checked below
                self.problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError:
            return False, "solver_error"
        status = str(self.problem.status)
        if status == cp.INFEASIBLE:
            return None, status
        if self.a.value is None or self.b.value is None:
            return False, status
        a, b = self.a.value, self.b.value
        (fn, fd), (en, ed), (gn, gd) = self.fit_rows, self.env_rows, self.grid_rows
        nk, dk = (fn @ a) / self.rho[0], (fd @ b) / self.rho[0]
        ne, de = (en @ a) / self.rho[1], (ed @ b) / self.rho[1]
        worst = max(
            float(np.max(nk - t * dk)),
            float(np.max(dk / t - nk)),
            float(np.max(ne - self.env * t * de, initial=-math.inf)),
            float(np.max(de / (t * self.env) - ne, initial=-math.inf)),
        )
        gn_v = self.inv_rho_grid[0].value * (gn @ a)
        gd_v = self.inv_rho_grid[1].value * (gd @ b)
        positive = float(np.min(gn_v)) >= -POSITIVITY_TOL and float(np.min(gd_v)) >= -POSITIVITY_TOL
        return (worst <= 0.0 and positive), status


# ----------------------------------------------------------------------------------------------------------------
# spectral factorisation


def _trim(coef: np.ndarray, x_top: float) -> np.ndarray:
    """Drop leading (highest-power) coefficients that are <= 0 or negligible up to ``x_top``."""
    c = np.array(coef, dtype=float)
    while c.size > 1:
        terms = np.abs(c) * x_top ** np.arange(c.size)
        if c[-1] <= 0.0 or terms[-1] <= TRIM_TOL * terms.sum():
            c = c[:-1]
        else:
            break
    return c


def _x_roots(coef: np.ndarray) -> np.ndarray:
    """Roots in ``x`` of ``sum coef[i] x^i``."""
    return np.roots(coef[::-1]).astype(complex) if coef.size > 1 else np.empty(0, dtype=complex)


def _on_axis(xr: np.ndarray) -> np.ndarray:
    """Mask of roots ``x_r`` whose ``s = sqrt(-x_r)`` lies on the imaginary axis (``x_r`` real, ``>= 0``)."""
    s = np.sqrt(-xr)
    return np.abs(s.real) <= AXIS_TOL * np.maximum(np.abs(s), np.finfo(float).tiny)


def _cancel_axis_poles(xn: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Cancel roots of D on ``x >= 0`` (poles on the imaginary axis) against coinciding roots of N.

    When the data want a sharp feature, the LP optimum may put a (numerically split) double root of D and one of
    N at the same frequency; ``N/D`` is then unaffected except at that point, and the pair is removed.  Roots of
    D on the axis without a coinciding root of N are left to :func:`_repair_axis_roots`.
    """
    bad = np.flatnonzero(_on_axis(xd))
    if bad.size == 0 or xn.size == 0:
        return xn, xd, 0
    keep_n = np.ones(xn.size, dtype=bool)
    cancelled_d = []
    for k in bad:
        free = np.flatnonzero(keep_n)
        if free.size == 0:
            break
        dist = np.abs(xn[free] - xd[k]) / max(abs(xd[k]), np.finfo(float).tiny)
        if dist.min() <= CANCEL_TOL:
            keep_n[free[int(np.argmin(dist))]] = False
            cancelled_d.append(k)
    if not cancelled_d:
        return xn, xd, 0
    xn_left, xd_left = xn[keep_n], np.delete(xd, cancelled_d)
    for left in (xn_left, xd_left):  # what remains must still be a real polynomial
        poly = np.poly(left) if left.size else np.array([1.0])
        if np.max(np.abs(poly.imag)) > 1e-6 * np.max(np.abs(poly)):
            return xn, xd, 0
    return xn_left, xd_left, len(cancelled_d)


def _repair_axis_roots(xr: np.ndarray, x_min: float) -> tuple[np.ndarray, int]:
    """Move roots ``x_r >= 0`` of N or D (roots of ``N(-s^2)``, ``D(-s^2)`` on the imaginary axis) off the axis.

    * A root at ``x = 0`` (far below the grid's lowest point ``x_min``) becomes ``-(ZERO_SHIFT^2 x_min)``, i.e. a
      real root ``s = -ZERO_SHIFT sqrt(x_min)``.
    * Consecutive positive roots ``x1 <= x2`` (a double root, exact or numerically split: the polynomial touches
      or dips below zero between grid points) become ``xbar +- j delta`` with ``xbar = sqrt(x1 x2)``,
      ``delta = max((x2 - x1)/2, 2 ZERO_SHIFT xbar)``: away from ``xbar`` the polynomial is unchanged to second
      order, and the s-plane roots get a damping ratio of at least ``ZERO_SHIFT``.
    * A lone positive root (a sign change near the ends of the grid) is reflected to ``-x_r``.

    Returns the repaired roots and how many roots were moved.
    """
    axis = _on_axis(xr)
    if not np.any(axis):
        return xr, 0
    pos = np.sort(np.abs(xr[axis].real))
    out = [xr[~axis]]
    origin = pos < ORIGIN_FRACTION**2 * x_min
    out.append(np.full(int(origin.sum()), -((ZERO_SHIFT**2) * x_min) + 0j))
    pos = pos[~origin]
    k = 0
    while k < pos.size:
        if k + 1 < pos.size:
            xbar = math.sqrt(pos[k] * pos[k + 1])
            delta = max(0.5 * (pos[k + 1] - pos[k]), 2.0 * ZERO_SHIFT * xbar)
            out.append(np.array([complex(xbar, delta), complex(xbar, -delta)]))
            k += 2
        else:
            out.append(np.array([complex(-pos[k], 0.0)]))
            k += 1
    return np.concatenate(out), int(axis.sum())


def _real_poly(roots: np.ndarray) -> np.ndarray:
    return np.real(np.poly(roots)) if roots.size else np.array([1.0])


def _abs_response(num: np.ndarray, den: np.ndarray, w: np.ndarray) -> np.ndarray:
    jw = 1j * w
    return np.abs(np.polyval(num, jw)) / np.abs(np.polyval(den, jw))


# ----------------------------------------------------------------------------------------------------------------


def _bisection(
    lp: _FitLP, has_bounds: bool, n: int, r: int, counts: dict[str, int]
) -> tuple[np.ndarray, np.ndarray, str, float, float]:
    """Bisection on ``log t``; returns (N coefficients, D coefficients, status, log t_lo, log t_hi)."""
    start_iterations = counts["iterations"]

    def feasible(t: float) -> bool:
        counts["iterations"] += 1
        ok, status = lp.solve(t)
        if status != cp.OPTIMAL:
            counts["unknown"] += 1
        if ok is None:
            if not has_bounds:  # without bounds the LP is always feasible: a numerical failure
                return False
            raise InfeasibleError(
                f"magshape: the upper/lower bounds cannot be met by any weight of order {n} (relative degree "
                f"{r}); check that every upper bound lies above the lower bounds, or raise the order"
            )
        return ok

    # bracket from below (large t makes the LP badly conditioned): t = 2, 4, 16, 256, ... (3 dB, 6 dB, 12 dB, ...)
    log_lo, log_hi = 0.0, math.log(2.0)
    while not feasible(math.exp(log_hi)):
        log_lo, log_hi = log_hi, 2.0 * log_hi
        if log_hi > math.log(1e30):
            if counts["unknown"]:
                raise SolverError(
                    f"magshape: Clarabel could not solve the fit LP ({counts['unknown']} of {counts['iterations']} "
                    f"attempts failed); lower the order or fit fewer decades"
                )
            raise InfeasibleError(
                f"magshape: no weight of order {n} meeting the bounds comes within 300 dB of the data; relax the "
                f"bounds or raise the order"
            )
    best = (*lp.coefficients(), str(lp.problem.status), lp.a.value.copy(), lp.b.value.copy())

    def bisect(log_lo: float, log_hi: float, tol: float) -> tuple[float, float]:
        nonlocal best
        while log_hi - log_lo > tol and counts["iterations"] - start_iterations < MAX_BISECTION:
            mid = 0.5 * (log_lo + log_hi)
            if feasible(math.exp(mid)):
                log_hi = mid
                best = (*lp.coefficients(), str(lp.problem.status), lp.a.value.copy(), lp.b.value.copy())
            else:
                log_lo = mid
        return log_lo, log_hi

    # stage 1: coarse, rows as built; stage 2: rows divided by the stage-1 denominator (see _FitLP.rescale),
    # restarted from t = 1 (stage-1 verdicts near the optimum may be noise)
    db = math.log(10.0) / 10.0
    log_lo, log_hi = bisect(log_lo, log_hi, STAGE1_TOL_DB * db)
    lp.rescale(best[3], best[4])
    log_lo, log_hi = bisect(0.0, log_hi, BISECTION_TOL_DB * db)
    return best[0], best[1], best[2], log_lo, log_hi


def _grid_cuts(a: np.ndarray, b: np.ndarray, x_lo: float, x_hi: float) -> np.ndarray:
    """Points ``x > 0`` to add to the grid: where ``D`` has real positive roots, or ``N`` distinct ones.

    A polynomial non-negative on the grid may still dip below zero between two grid points; its real positive
    roots, and the midpoints between them, are where the constraint must be added.  Near-double roots of ``N``
    (relative gap below ``PAIR_GAP``) are an exact notch, not a dip, and need no cut; roots of ``N`` outside the
    grid ``[x_lo, x_hi]`` (a numerically zero end coefficient) are handled by the factorisation instead.
    """
    cuts: list[float] = []
    for coef, gap, lo, hi in ((b, -1.0, 0.0, math.inf), (a, PAIR_GAP, x_lo, x_hi)):
        xr = _x_roots(coef)
        pos = np.sort(np.abs(xr[_on_axis(xr)].real))
        pos = pos[(pos > lo) & (pos < hi)]
        k = 0
        while k < pos.size:
            if k + 1 < pos.size and (pos[k + 1] - pos[k]) <= gap * pos[k + 1]:
                k += 2  # a double root of N: a notch
                continue
            cuts.append(float(pos[k]))
            if k + 1 < pos.size:
                cuts.extend([float(math.sqrt(pos[k] * pos[k + 1])), float(pos[k + 1])])
                k += 2
            else:
                k += 1
    return np.unique(np.array(cuts, dtype=float))


def magshape(
    freqs: Sequence[float] | np.ndarray,
    mags: Sequence[float] | np.ndarray,
    order: int,
    *,
    upper: Sequence[tuple[float, float]] | np.ndarray | None = None,
    lower: Sequence[tuple[float, float]] | np.ndarray | None = None,
    relative_degree: int | None = None,
) -> MagshapeResult:
    """Fit a stable, minimum-phase, proper weight of given order to magnitude points (log-Chebyshev sense).

    Parameters
    ----------
    freqs : sequence of float
        Sample frequencies in rad/s, positive and finite.
    mags : sequence of float
        Target magnitudes ``|W(j freqs[k])|`` (absolute values, not dB), positive and finite.
    order : int
        Order of the weight (number of poles), ``>= 0``.
    upper : sequence of (float, float), optional
        Hard upper bounds ``|W(j f)| <= ub`` at the given ``(f, ub)`` pairs.
    lower : sequence of (float, float), optional
        Hard lower bounds ``|W(j f)| >= lb`` at the given ``(f, lb)`` pairs.
    relative_degree : int, optional
        Poles minus zeros of the squared-magnitude model, ``0 <= relative_degree <= order``.  Default 0
        (biproper).  With 0 and data that roll off, the fit may place zeros far beyond the data (harmless, but
        numerically awkward); give the roll-off as ``relative_degree`` to get a strictly proper weight.

    Returns
    -------
    MagshapeResult
        The weight ``W``, its worst error in dB over the samples, and diagnostics.

    Raises
    ------
    InputError
        Non-positive or non-finite frequencies or magnitudes, mismatched lengths, a negative order or an
        out-of-range relative degree, malformed bounds.
    InfeasibleError
        The bounds cannot be met by any weight of this order (e.g. an upper bound below a lower bound).
    SolverError
        Clarabel could not solve the LPs, or the fitted squared magnitude is not positive at the samples.

    Notes
    -----
    The method (LP bisection on the squared magnitude, spectral factorisation) is described in the module
    docstring.  A weight of order ``n`` that matches the data exactly is recovered to solver precision
    (about 1e-6 dB).  The fit is optimal in the log-Chebyshev sense for the model class, subject to the
    envelope (``ENVELOPE_DB`` between samples) and the positivity grid.  Typical run time: 0.1-0.5 s
    (about 25-30 LPs of a few hundred rows).

    Examples
    --------
    >>> import control, numpy as np
    >>> w = np.logspace(-3, 2, 50)
    >>> W1 = control.tf([0.09, 1], [1, 0.2])
    >>> fit = magshape(w, np.abs(W1(1j * w)), 1)
    >>> fit.max_error_db < 1e-3
    True
    """
    start = time.perf_counter()
    w = _positive_vector(freqs, "freqs")
    m = _positive_vector(mags, "mags")
    if w.size != m.size:
        raise InputError(f"magshape: freqs and mags must have the same length, got {w.size} and {m.size}")
    n = _nonneg_int(order, "order")
    r = 0 if relative_degree is None else _nonneg_int(relative_degree, "relative_degree")
    if r > n:
        raise InputError(f"magshape: relative_degree={r} exceeds order={n}; use relative_degree <= order")
    deg_n = n - r
    up_w, up_m = _bounds(upper, "upper")
    lo_w, lo_m = _bounds(lower, "lower")

    omega0 = float(np.exp(np.mean(np.log(w))))
    g0 = float(np.exp(np.mean(np.log(m))))
    x = (w / omega0) ** 2
    mn = m / g0
    all_w = np.concatenate([w, up_w, lo_w]) / omega0
    lo_dec = math.log10(all_w.min() / GRID_EXTENSION)
    hi_dec = math.log10(all_w.max() * GRID_EXTENSION)
    n_grid = max(int(math.ceil((hi_dec - lo_dec) * GRID_PER_DECADE)), 2)
    xg = np.logspace(lo_dec, hi_dec, n_grid) ** 2
    bounds_n = (((up_w / omega0) ** 2, up_m / g0), ((lo_w / omega0) ** 2, lo_m / g0))
    counts = {"iterations": 0, "unknown": 0}
    refinements = 0
    while True:
        lp = _FitLP(x, mn, xg, n, deg_n, *bounds_n)
        a, b, status, log_lo, log_hi = _bisection(lp, bool(up_w.size or lo_w.size), n, r, counts)
        cuts = _grid_cuts(a, b, float(xg.min()), float(xg.max()))
        if cuts.size == 0 or refinements == MAX_REFINE:
            break
        # the non-negativity holds on the grid only: add the points where N or D dips below zero and refit
        refinements += 1
        xg = np.unique(np.concatenate([xg, cuts]))
    iterations, unknown = counts["iterations"], counts["unknown"]

    # spectral factorisation (normalised units), then back to rad/s
    xn = _x_roots(_trim(a, float(xg.max())))
    xd = _x_roots(b)
    xn, xd, cancelled = _cancel_axis_poles(xn, xd)
    xn, moved = _repair_axis_roots(xn, float(xg.min()))
    xd, repaired_poles = _repair_axis_roots(xd, float(xg.min()))
    zeros_n = -np.sqrt(-xn)
    poles_n = -np.sqrt(-xd)
    num = _real_poly(zeros_n * omega0)
    den = _real_poly(poles_n * omega0)
    target = np.sqrt(np.polyval(a[::-1], x) / np.polyval(b[::-1], x)) * g0
    if not np.all(np.isfinite(target)) or np.any(target <= 0.0):
        raise SolverError("magshape: the fitted squared magnitude is not positive at the samples; lower the order")
    gain = float(np.exp(np.mean(np.log(target) - np.log(_abs_response(num, den, w)))))
    W = control.tf(gain * num, den)

    fit = _abs_response(gain * num, den, w)
    err_db = 20.0 * np.log10(fit / m)

    def violation(bw: np.ndarray, bm: np.ndarray, sign: float) -> float:
        if bw.size == 0:
            return -math.inf
        return float(np.max(sign * 20.0 * np.log10(_abs_response(gain * num, den, bw) / bm)))

    up_v, lo_v = violation(up_w, up_m, 1.0), violation(lo_w, lo_m, -1.0)
    for kind, v, bw, bm, sign in (("upper", up_v, up_w, up_m, 1.0), ("lower", lo_v, lo_w, lo_m, -1.0)):
        if v > BOUND_TOL_DB:
            k = int(np.argmax(sign * 20.0 * np.log10(_abs_response(gain * num, den, bw) / bm)))
            raise InfeasibleError(
                f"magshape: the order-{n} fit misses the {kind} bound {bm[k]:.4g} at f = {bw[k]:.4g} by {v:.3g} dB "
                "(the hard bounds contradict each other or the magnitude points, or need a higher order): relax "
                "that bound or raise the order")
    return MagshapeResult(
        W=W,
        max_error_db=float(np.max(np.abs(err_db))),
        order=n,
        relative_degree=r,
        lp_error_db=10.0 * log_hi / math.log(10.0),
        bisection_iterations=iterations,
        solver_status=str(status),
        moved_zeros=int(moved),
        upper_violation_db=up_v,
        lower_violation_db=lo_v,
        freq_scale=omega0,
        solve_time=time.perf_counter() - start,
        diagnostics={
            "bracket_db": (10.0 * log_lo / math.log(10.0), 10.0 * log_hi / math.log(10.0)),
            "N_coefficients": a.tolist(),
            "D_coefficients": b.tolist(),
            "gain_scale": g0,
            "grid_points": int(xg.size),
            "grid_refinements": int(refinements),
            "cancelled_axis_pairs": int(cancelled),
            "repaired_axis_poles": int(repaired_poles),
            "denominator_degree": int(den.size - 1),
            "uncertified_lps": int(unknown),
            "numerator_degree": int(num.size - 1),
        },
    )
