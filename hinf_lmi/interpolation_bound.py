"""Lower bound on the optimal H∞ level from the interpolation constraints of internal stability — any plant.

Method
------
Take a state feedback F with ``A + B2 F`` stable and an output injection L with ``A + L C2`` stable.  The closed
loops of *all* internally stabilising controllers are ``T_zw = T11 + T12 Q T21`` with Q stable and proper (the
Youla–Kučera parametrisation; Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, Ch. 12, the closed-loop
maps of the observer-based parametrisation, with ``D22 = 0`` after the loop transformation that removes it):

* ``T12 = (A + B2F, B2, C1 + D12F, D12)``, ``T21 = (A + LC2, B1 + LD21, C2, D21)``;
* ``T11`` the closed loop of the observer-based controller ``u = F x̂``, in the coordinates ``(x, x − x̂)``.

T_zw is analytic and bounded in the open right half-plane, so ``‖T_zw‖∞ ≥ ‖T_zw(s)‖`` at every ``s`` with
``Re s ≥ 0`` (maximum modulus), and there ``T_zw(s) = T11(s) + T12(s) M T21(s)`` for the matrix ``M = Q(s)``.
By Parrott's theorem (Zhou–Doyle–Glover §2.11) no M does better than

    ``v(s) = max(‖(I − Π12(s)) T11(s)‖, ‖T11(s) (I − Π21(s))‖)``,

Π12, Π21 the orthogonal projectors onto the range of ``T12(s)`` and the row space of ``T21(s)``.  So
``γ_opt ≥ v(s)`` for every such s, regular or singular problem alike, and whatever the controller's order.  At a
point where T12 and T21 have their normal rank ``v`` is the frequency-wise bound of
:func:`hinf_lmi.lower_bound.frequency_bound`.  Where one of them loses rank — at the closed right-half-plane
invariant zeros of ``P12`` and ``P21`` and at the closed right-half-plane poles of ``P22``, which become zeros of
the Youla factors — the constraint that internal stability puts on ``T_zw(s)`` enters, and the bound can be much
larger: e.g. ``|W1(z)|`` for ``‖W1 S‖∞`` and a plant with a right half-plane zero z, or, on COMPleib TF2, the
value 5200 that every stabilising controller gives the closed loop at ``s = 0`` (a pole of P22 there, where the
frequency-wise bound sees nothing).  :func:`interpolation_bound` evaluates ``v`` at ``s = 0`` and at the closed
right-half-plane poles of P and invariant zeros of ``P12`` and ``P21`` (SLICOT AB08ND, from the plant's blocks).

The constraints of several points bind together: with ``x_iᴴ T(z_i) = y_iᴴ`` and ``T(w_l) u_l = v_l`` (and, at a
point with both, ``x_iᴴ T'(z_i) u_l``, fixed too), an analytic T with ``‖T‖∞ ≤ γ`` exists only if a Pick matrix
built from the data is positive semidefinite (the bitangential Nevanlinna–Pick problem; :func:`_pick` gives the
derivation), and the smallest such γ bounds γ_opt from below.  On ``‖W1 S‖∞`` with two right half-plane zeros
this is the optimum; on COMPleib NN17 the two points give 2.63644 where each alone gives 1.75 and 0.22, and the
optimum is at most 2.63655.  The constraints hold at *every* point of the open right half-plane where T12 has fewer
columns than rows or T21 fewer rows than columns (the directions outside their ranges), not only at the zeros:
sampled on a grid of points together with the zeros (:data:`SAMPLE_SETS`) they bind at once the part of T_zw that
no controller moves, which the frequency-wise bound sees one frequency at a time, and the interpolation at the
zeros (COMPleib NN5: 237.874, where the frequency-wise bound gives 96.1 and the dual bound 237.594, against a
verified 237.875).

Numerics
--------
* A computed zero with ``−AXIS_RTOL·(|z| + ‖A‖) ≤ Re z < 0`` is taken to lie on the imaginary axis and the bound
  is evaluated at ``j·Im z``; zeros further left are not used (the constraint does not bind there).
* A singular value of a Youla factor at s counts as zero when it is below ``ZERO_RTOL`` times the factor's size
  (its largest singular value at s and at :data:`SIZE_POINTS` frequencies), well above the rounding level: the
  zeros are computed, with errors of their own.  A point is used only where the decided rank is clear: the
  smallest singular value kept exceeds :data:`RANK_GAP` times that level.
* ``v`` is computed with two pairs (F, L), from two LQR problems of different weights (the value is the same in
  exact arithmetic), lowered by :data:`SPREAD` times their difference and by :data:`SAFETY`; points where the two
  decide the ranks differently are not used.

A zero on the left of the axis by less than that tolerance, or a singular value below the rounding level that is
not zero in exact arithmetic, would be misread: the bound is not a machine-checked proof, like the other bounds of
:mod:`hinf_lmi.lower_bound`, which uses this one where the Riccati and frequency-wise bounds leave a gap.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from ._linalg import log_span, norm2, regularised_lqr
from .errors import InputError
from .plant import check_plant_arguments, split_plant

__all__ = ["InterpolationBound", "interpolation_bound"]

#: A computed zero this close to the left of the imaginary axis (relative to ``|z| + ‖A‖``) is taken to lie on it.
AXIS_RTOL = 1e-9
#: Singular values of a Youla factor at s below ``ZERO_RTOL·size`` count as zero, ``size`` the factor's largest
#: singular value over s and :data:`SIZE_POINTS` frequencies spanning the plant's poles (the factors' sizes differ
#: widely: with a rank-deficient D21 the filter gain is large and T21 small, ~6e-6 on COMPleib NN16).  Well above
#: the rounding level of the evaluation (~1e-16): the points are computed zeros, off the exact ones by the zeros'
#: own rounding errors (a double zero's by ~√u).  The zeros are computed from the plant's blocks: from the factor's
#: realisation, whose ``A + B2 F`` carries the large gain of a cheap control, the zero at 1 of
#: :func:`interpolation_bound`'s example came out at 1 + 5e-10.
ZERO_RTOL = 1e-8
#: A rank decision is clear when the smallest singular value kept is above this many times that level.
RANK_GAP = 1e3
#: Frequencies at which a factor's size is sampled (logarithmic, three decades beyond the plant's poles).
SIZE_POINTS = 31
#: The value is lowered by this factor times the difference of its values for the two factorisations.
SPREAD = 10.0
#: Relative safety subtracted from the bound (rounding of the evaluation).
SAFETY = 1e-10
#: Points with ``Re s`` above this fraction of ``|s| + ‖A‖`` enter the Pick bound (on the axis the kernel
#: ``1/(z + z̄)`` is infinite: boundary interpolation is not used).
PICK_AXIS_RTOL = 1e-6
#: Eigenvalues of a Gram matrix of the Pick bound below these fractions of its largest are dropped (its range is
#: used); each gives a pair α, β, and the largest safe quotient is kept (a larger cut loses a little value but keeps
#: α, β away from the cancellation of an ill-conditioned Gram matrix).
PICK_RCONDS = (1e-12, 1e-9, 1e-6, 1e-3)
#: Relative accuracy assumed of the constraints' data (the points are computed zeros, see ZERO_RTOL).
PICK_DATA_RTOL = 1e-8
#: Point sets of the Pick bound beyond the zeros: (number of radii, angles θ ≥ 0) of sample points ``r e^{jθ}``.
#: At every point of the open right half-plane the directions outside the range of T12 (and the kernel of T21) give
#: constraints, not only at the zeros; sampled together they bind the part of T_zw that no controller moves (the
#: "frequency-wise" part) and the interpolation at the zeros at once (COMPleib NN5: 237.594 by the dual bound,
#: 237.8716 with the third set, 237.8741 with the fourth, against a verified 237.875).  Denser sets make the Gram
#: matrices worse conditioned, so each set is tried and the largest bound kept.  The last set puts points close to
#: the imaginary axis (θ up to 1.56, Re s ≈ 0.01|s|) over a range widened to 1.5 decades, where a closed loop near
#: the optimum is flat: COMPleib NN7's bound rises from 3.6e-4 to 4.5e-5 below the best verified norm, ROC1's from
#: 3.7e-4 to 7e-5.  Each set: (number of radii, angles, decades beyond the pole and zero magnitudes).
SAMPLE_SETS = ((4, (0.0, 0.8), 1.0), (6, (0.0, 0.7, 1.2), 1.0), (10, (0.0, 0.5, 1.0, 1.35), 1.0),
               (16, (0.0, 0.4, 0.8, 1.15, 1.4), 1.0), (24, (0.0, 1.0, 1.4, 1.52, 1.56), 1.5))
#: A point set with more constraints than this (left and right, conjugates included) is not used: the Gram
#: matrices' eigendecompositions cost O(m³) (COMPleib ROC3's fourth set has 2086 constraints and took 30 s).
PICK_MAX_CONSTRAINTS = 800
#: Relative regularisation of the LQR weights of the two factorisations (D12, D21 may be rank deficient or zero).
LQR_REGS = (1e-6, 1e-2)


@dataclass(frozen=True)
class InterpolationBound:
    """The interpolation lower bound ``γ_lower ≤ γ_opt``.

    Attributes
    ----------
    gamma_lower : float
        The largest of the point values ``v(s)`` and the Pick bound (``-inf`` when no point could be used).
    kind : str
        Which: ``"point"`` (one point) or ``"pick"`` (the constraints of all points of the open right half-plane
        together); ``"none"`` when no point could be used.
    points : tuple of complex
        The points of the closed right half-plane it uses (one of each complex-conjugate pair).
    details : dict
        ``points`` (every point tried, with its value or why it was not used), ``pick`` (the Pick bound, with the
        numbers of left and right constraints), ``reason`` when no bound was found.
    """

    gamma_lower: float
    kind: str
    points: tuple
    details: dict = field(default_factory=dict)


def interpolation_bound(P: Any, nmeas: int, ncon: int, *, samples: bool = True) -> InterpolationBound:
    """The interpolation lower bound on the optimal H∞ level of ``P`` (module docstring).

    Parameters
    ----------
    P : control.StateSpace
        Continuous-time generalized plant, inputs ``[w; u]``, outputs ``[z; y]``; (A, B2) stabilizable and
        (C2, A) detectable.  D12 and D21 may have any rank.
    nmeas, ncon : int
        Numbers of measurements and controls.
    samples : bool
        Also the Pick bounds of the zeros with the sampled points of :data:`SAMPLE_SETS` (milliseconds to a few
        seconds); False: the zeros alone (milliseconds).

    Returns
    -------
    InterpolationBound

    Raises
    ------
    InputError
        ``P`` is not a continuous-time state-space plant with at least ``nmeas`` outputs and ``ncon`` inputs.

    Examples
    --------
    ``‖W1 S‖∞`` for ``G = (s − 1)/(s + 2)``, ``W1 = 1/(s + 0.5)``: every stabilising controller has ``S(1) = 1``,
    so ``γ_opt ≥ |W1(1)| = 2/3`` (and that is the optimum):

    >>> import control as ct
    >>> P = ct.ss(ct.tf([[[1], [-1, 1]], [[1], [-1, 1]]],
    ...                 [[[1, 0.5], [1, 2.5, 1]], [[1], [1, 2]]]))
    >>> b = interpolation_bound(P, 1, 1)
    >>> round(b.gamma_lower, 9), b.kind, [round(p.real, 6) for p in b.points]
    (0.666666667, 'point', [1.0])
    """
    A, B1, B2, C1, C2, D11, D12, D21 = _blocks(P, nmeas, ncon)
    n = A.shape[0]
    facts = []
    for reg in LQR_REGS:
        try:
            facts.append(_youla_factors(A, B1, B2, C1, C2, D11, D12, D21, reg))
        except (np.linalg.LinAlgError, ValueError) as exc:
            return InterpolationBound(-np.inf, "none", (),
                                      {"reason": f"no stabilising LQR factorisation ({exc}): the plant must have "
                                                 f"(A, B2) stabilizable and (C2, A) detectable", "points": []})
    norm_a = float(np.linalg.norm(A, 2)) if n else 0.0
    poles = np.linalg.eigvals(A) if n else np.zeros(0, dtype=complex)
    points = [0j] + _closed_rhp(poles, norm_a)
    for sys in ((A, B2, C1, D12), (A, B1, C2, D21)):
        points += _closed_rhp(_zeros(sys), norm_a)
    ws = log_span(np.abs(poles), 3.0, SIZE_POINTS)
    sizes = [tuple(max(norm2(_response(T, 1j * w)) for w in ws) for T in f[1:]) for f in facts]
    tried: list = []
    used: list = []              # (point, its constraints in each factorisation)
    best, kind, where = -np.inf, "none", ()
    for s in _distinct(points):
        cons = [_constraints_at(f, s, sz) for f, sz in zip(facts, sizes)]
        if any(c is None for c in cons) or cons[0]["ranks"] != cons[1]["ranks"]:
            tried.append({"point": s, "value": None, "reason": "rank of a Youla factor not clear"})
            continue
        v = _agreed(cons[0]["value"], cons[1]["value"])
        tried.append({"point": s, "value": v, "ranks": cons[0]["ranks"]})
        used.append((s, cons))
        if v > best:
            best, kind, where = v, "point", (s,)
    details: dict = {"points": tried, "pick": []}
    inside = [(s, c) for s, c in used if s.real > PICK_AXIS_RTOL * (abs(s) + norm_a)]
    radii = np.abs(np.asarray([z for z in points if z != 0] + list(poles), dtype=complex))
    for label, grid in [("zeros", [])] + [(f"zeros + {r}×{len(th)} samples", _grid(radii, r, th, dec))
                                          for r, th, dec in (SAMPLE_SETS if samples else ())]:
        sample = []
        for s in grid:
            cons = [_constraints_at(f, s, sz) for f, sz in zip(facts, sizes)]
            if all(c is not None for c in cons) and cons[0]["ranks"] == cons[1]["ranks"]:
                sample.append((s, cons))
        data = inside + sample
        size = sum((c[0]["left"].shape[1] + c[0]["right"].shape[1]) * (2 if s.imag else 1) for s, c in data)
        if size > PICK_MAX_CONSTRAINTS:
            details["pick"].append({"points": label, "value": None, "constraints": size,
                                    "reason": f"more than {PICK_MAX_CONSTRAINTS} constraints"})
            break                   # the next sets are larger still
        picks = [_pick([(s, c[i]) for s, c in data]) for i in range(len(facts))]
        v = _agreed(picks[0][0], picks[1][0])
        details["pick"].append({"points": label, "value": v, "constraints": picks[0][1]})
        if v > best:
            best, kind, where = v, "pick", tuple(s for s, _ in data)
    return InterpolationBound(float(best), kind, where, details)


def _grid(radii: np.ndarray, count: int, angles: tuple, decades: float) -> list:
    """Points ``r e^{jθ}`` of the open right half-plane, ``count`` radii logarithmic over the plant's pole and zero
    magnitudes widened by ``decades`` on each side, θ in ``angles`` (θ ≥ 0: the conjugates are added with the
    constraints)."""
    return [complex(rr * np.cos(t), rr * np.sin(t)) for rr in log_span(radii, decades, count) for t in angles]


def _agreed(v1: float, v2: float) -> float:
    """The value computed with the two factorisations, lowered by SPREAD times their difference and by SAFETY."""
    if not (np.isfinite(v1) and np.isfinite(v2)):
        return -np.inf
    return max(0.0, min(v1, v2) - SPREAD * abs(v1 - v2)) * (1 - SAFETY)


def _blocks(P: Any, nmeas: int, ncon: int) -> tuple:
    """``(A, B1, B2, C1, C2, D11, D12, D21)`` of the plant, checked."""
    if not isinstance(P, ct.StateSpace) or not P.isctime():
        raise InputError(f"P must be a continuous-time control.StateSpace generalized plant, got "
                         f"{type(P).__name__}{'' if not isinstance(P, ct.StateSpace) else ' in discrete time'}")
    check_plant_arguments(P, nmeas, ncon)
    b = split_plant(P, nmeas, ncon)
    return b.A, b.B1, b.B2, b.C1, b.C2, b.D11, b.D12, b.D21


def _lqr_gain(A, B, Q, R, S, reg: float) -> np.ndarray:
    """A stabilising gain ``F`` (``A + B F`` stable) of the LQR problem with weights regularised by ``reg``."""
    n, m = B.shape
    if not n:
        return np.zeros((m, 0))
    tiny = np.finfo(float).tiny
    q = reg * max(float(np.trace(Q)) / max(n, 1), 1e-6 * float(np.linalg.norm(A, 2)) ** 2, tiny)
    r = reg * max(float(np.trace(R)) / max(m, 1), 1e-6 * float(np.linalg.norm(B, 2)) ** 2, tiny)
    X = regularised_lqr(A, B, Q, R, S, q, r)
    F = -np.linalg.solve(R + r * np.eye(m), B.T @ X + S.T)
    if np.max(np.linalg.eigvals(A + B @ F).real) >= 0:
        raise ValueError("the LQR gain does not stabilise")
    return F


def _youla_factors(A, B1, B2, C1, C2, D11, D12, D21, reg: float) -> tuple:
    """``(T11, T12, T21)`` as ``(A, B, C, D)`` tuples for the LQR gain F and filter gain L of weight ``reg``."""
    n = A.shape[0]
    F = _lqr_gain(A, B2, C1.T @ C1, D12.T @ D12, C1.T @ D12, reg)
    L = _lqr_gain(A.T, C2.T, B1 @ B1.T, D21 @ D21.T, B1 @ D21.T, reg).T
    AF, AL = A + B2 @ F, A + L @ C2
    T11 = (np.block([[AF, -B2 @ F], [np.zeros((n, n)), AL]]), np.vstack([B1, B1 + L @ D21]),
           np.hstack([C1 + D12 @ F, -D12 @ F]), D11)
    return T11, (AF, B2, C1 + D12 @ F, D12), (AL, B1 + L @ D21, C2, D21)


def _zeros(T: tuple) -> np.ndarray:
    """The invariant zeros of the system ``T = (A, B, C, D)`` (SLICOT AB08ND); none where it fails."""
    if not T[0].shape[0]:
        return np.zeros(0)
    try:
        return np.atleast_1d(ct.ss(*T).zeros())
    except Exception:        # noqa: BLE001 -- AB08ND's failures vary; without zeros only s = 0 is tried
        return np.zeros(0)


def _closed_rhp(zs: Any, norm_a: float) -> list:
    """The points of ``zs`` with ``Re z ≥ 0``, those within the axis tolerance on its left moved onto it."""
    out = []
    for z in zs:
        if not np.isfinite(z):
            continue
        z = complex(z)
        if z.real >= 0:
            out.append(z)
        elif z.real >= -AXIS_RTOL * (abs(z) + norm_a):
            out.append(complex(0.0, z.imag))
    return out


def _distinct(points: list) -> list:
    """The points with one of each complex-conjugate pair (v is the same at both) and without repeats."""
    out: list = []
    for s in points:
        s = complex(s.real, abs(s.imag))
        if not any(abs(s - t) <= 1e-12 * max(1.0, abs(t)) for t in out):
            out.append(s)
    return out


def _response(T: tuple, s: complex) -> np.ndarray:
    """``T(s)`` of the system ``T = (A, B, C, D)``."""
    A, B, C, D = T
    if not A.shape[0]:
        return D.astype(complex)
    return C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B.astype(complex)) + D


def _rank(G: np.ndarray, size: float) -> int | None:
    """The numerical rank of ``G`` (singular values below ``ZERO_RTOL·size`` are zero, ``size`` at least σ_max(G)),
    or None if not clear."""
    s = np.linalg.svd(G, compute_uv=False)
    tol = ZERO_RTOL * max(size, s[0] if s.size else 0.0)
    r = int(np.sum(s > tol))
    if r and s[r - 1] <= RANK_GAP * tol:
        return None
    return r


def _constraints_at(factors: tuple, s: complex, sizes: tuple[float, float]) -> dict | None:
    """The interpolation constraints at ``s`` for one factorisation, or None where a rank is not clear.

    ``left`` is an orthonormal basis of the complement of the range of T12(s): ``xᴴ T_zw(s) = xᴴ T11(s)`` for
    every stabilising controller; ``right`` one of the kernel of T21(s): ``T_zw(s) v = T11(s) v``.  For x in the
    first and v in the second ``xᴴ T_zw'(s) v = xᴴ T11'(s) v`` too (the terms with Q or Q' vanish), ``D`` is
    ``T11'(s)``.  ``value`` is ``v(s)`` (where T21(s) = 0 the kernel is everything, and the whole of ``T_zw(s)`` is
    fixed).
    """
    X = _response(factors[0], s)
    G12, G21 = _response(factors[1], s), _response(factors[2], s)
    r12, r21 = _rank(G12, sizes[0]), _rank(G21, sizes[1])
    if r12 is None or r21 is None:
        return None
    L = np.linalg.svd(G12)[0][:, r12:]
    R = np.linalg.svd(G21)[2][r21:].conj().T
    value = max(norm2(L.conj().T @ X), norm2(X @ R))
    return {"X": X, "D": _derivative(factors[0], s), "left": L, "right": R, "value": value, "ranks": (r12, r21)}


def _derivative(T: tuple, s: complex) -> np.ndarray:
    """``T'(s) = −C (sI − A)⁻² B`` of the system ``T = (A, B, C, D)``."""
    A, B, C, D = T
    if not A.shape[0]:
        return np.zeros(D.shape, dtype=complex)
    M = s * np.eye(A.shape[0]) - A
    return -C @ np.linalg.solve(M, np.linalg.solve(M, B.astype(complex)))


def _pick(data: list) -> tuple[float, tuple[int, int]]:
    """The Pick bound of the constraints of the points in ``data`` (pairs of a point of the open right half-plane
    and its :func:`_constraints_at`), with their conjugates: ``(bound, (left constraints, right constraints))``.

    Left constraints ``x_iᴴ T(z_i) = y_iᴴ`` (``y_i = T11(z_i)ᴴ x_i``), right ones ``T(w_l) u_l = v_l``
    (``v_l = T11(w_l) u_l``) and, where ``z_i = w_l``, ``x_iᴴ T'(z_i) u_l``.  For T analytic in the right half-plane
    with ``‖T‖∞ ≤ γ``, the operator ``[[γI, M_T], [M_Tᴴ, γI]]`` on L2 ⊕ L2 is positive semidefinite (M_T the
    multiplication by T).  On ``p = Σ a_i x_i/(s + z̄_i) + Σ c_l v_l/(s − w_l)`` and ``q = Σ b_i y_i/(s + z̄_i) +
    Σ d_l u_l/(s − w_l)`` all its inner products are known from the data (the first kind of function lies in H2,
    the second in its complement, and ``T u_l/(s − w_l) − v_l/(s − w_l)`` is in H2):

    * ``⟨x_k/(s + z̄_k), x_i/(s + z̄_i)⟩ = x_iᴴx_k/(z_i + z̄_k)``, ``⟨u_l/(s − w_l), u_j/(s − w_j)⟩ = u_jᴴu_l/(w_l +
      w̄_j)``;
    * ``⟨T y_k/(s + z̄_k), x_i/(s + z̄_i)⟩ = y_iᴴy_k/(z_i + z̄_k)``, ``⟨T u_l/(s − w_l), v_j/(s − w_j)⟩ =
      v_jᴴv_l/(w_l + w̄_j)``, ``⟨T u_l/(s − w_l), x_i/(s + z̄_i)⟩ = (y_iᴴu_l − x_iᴴv_l)/(z_i − w_l)`` (its limit
      ``x_iᴴT'(z_i)u_l`` where they coincide), and 0 between H2 and its complement.

    With ``G_p``, ``G_q`` the Gram matrices of the two families and ``M`` the cross products, ``γ ≥ |αᴴMβ| /
    √(αᴴG_pα · βᴴG_qβ)`` for all α, β (Ball, Gohberg & Rodman, *Interpolation of Rational Matrix Functions*, 1990,
    the bitangential Nevanlinna–Pick problem; with left constraints alone this is the Pick matrix ``γ²A − B ⪰ 0``).
    α, β are the top singular vectors of ``G_p^{-½} M G_q^{-½}`` (on the ranges of the Gram matrices, cut at each
    of :data:`PICK_RCONDS` after scaling them to a unit diagonal — each kernel function normalised, so that the
    points near the axis, whose kernels ``1/(2 Re z)`` are large, do not decide the cut alone); the quotient is
    lowered by :data:`PICK_DATA_RTOL` of ``|α|ᵀ|M||β|``, ``|α|ᵀ|G_p||α|`` and ``|β|ᵀ|G_q||β|`` (the data's
    accuracy), and the largest of these safe quotients is kept.
    """
    zl, xs, ys, zr, us, vs, dl = [], [], [], [], [], [], []
    for s, c in data:
        for z, X, D, L, R in _with_conjugate(s, c):
            for k in range(L.shape[1]):
                zl.append(z)
                xs.append(L[:, k])
                ys.append(X.conj().T @ L[:, k])
                dl.append((z, L[:, k].conj() @ D))
            for k in range(R.shape[1]):
                zr.append(z)
                us.append(R[:, k])
                vs.append(X @ R[:, k])
    mL, mR = len(zl), len(zr)
    if not mL + mR:
        return -np.inf, (0, 0)
    z, w = np.asarray(zl, dtype=complex), np.asarray(zr, dtype=complex)
    Xm, Ym = _columns(xs), _columns(ys)
    Um, Vm = _columns(us), _columns(vs)
    kz = 1.0 / (z[:, None] + z.conj()[None, :])
    kw = 1.0 / (w[None, :] + w.conj()[:, None])
    Ax, Ay = (Xm.conj().T @ Xm) * kz, (Ym.conj().T @ Ym) * kz
    Ru, Rv = (Um.conj().T @ Um) * kw, (Vm.conj().T @ Vm) * kw
    C = np.zeros((mL, mR), dtype=complex)
    for i in range(mL):
        for j in range(mR):
            d = z[i] - w[j]
            if abs(d) <= 1e-12 * max(1.0, abs(z[i])):
                C[i, j] = dl[i][1] @ Um[:, j]
            else:
                C[i, j] = (Ym[:, i].conj() @ Um[:, j] - Xm[:, i].conj() @ Vm[:, j]) / d
    zLR = np.zeros((mL, mR))
    Gp = np.block([[Ax, zLR], [zLR.T, Rv]])
    Gq = np.block([[Ay, zLR], [zLR.T, Ru]])
    M = np.block([[Ay, C], [zLR.T, Rv]])
    sp, sq = _unit_scaling(Gp), _unit_scaling(Gq)
    ep, eq = _eigh(sp[:, None] * Gp * sp[None, :]), _eigh(sq[:, None] * Gq * sq[None, :])
    best = -np.inf
    for rcond in PICK_RCONDS:
        Wp, Wq = sp[:, None] * _range_inverse_sqrt(ep, rcond), sq[:, None] * _range_inverse_sqrt(eq, rcond)
        if Wp.shape[1] and Wq.shape[1]:
            U, _, Vh = np.linalg.svd(Wp.conj().T @ M @ Wq)
            best = max(best, _safe_quotient(Wp @ U[:, 0], Wq @ Vh[0].conj(), M, Gp, Gq))
    return best, (mL, mR)


def _unit_scaling(G: np.ndarray) -> np.ndarray:
    """``d`` with ``diag(d) G diag(d)`` of unit diagonal where G's diagonal is positive (1 elsewhere)."""
    g = np.real(np.diag(G)) if G.size else np.zeros(0)
    d = np.ones(g.shape)
    pos = g > 0
    d[pos] = 1.0 / np.sqrt(g[pos])
    return d


def _safe_quotient(a: np.ndarray, b: np.ndarray, M: np.ndarray, Gp: np.ndarray, Gq: np.ndarray) -> float:
    """``|aᴴMb| / √(aᴴG_pa · bᴴG_qb)`` lowered by :data:`PICK_DATA_RTOL` of the absolute forms (numerator down,
    denominators up); −∞ where a denominator is not positive beyond that margin."""
    aa, ab = np.abs(a), np.abs(b)
    num = abs(complex(a.conj() @ M @ b)) - PICK_DATA_RTOL * float(aa @ np.abs(M) @ ab)
    dp, dq = float(np.real(a.conj() @ Gp @ a)), float(np.real(b.conj() @ Gq @ b))
    mp, mq = PICK_DATA_RTOL * float(aa @ np.abs(Gp) @ aa), PICK_DATA_RTOL * float(ab @ np.abs(Gq) @ ab)
    if not (dp > mp and dq > mq):
        return -np.inf
    return float(max(num, 0.0) / np.sqrt((dp + mp) * (dq + mq)))


def _with_conjugate(s: complex, c: dict) -> list:
    """``(z, T11(z), T11'(z), left, right)`` at s and, for a complex s, at s̄ (``T(z̄) = conj(T(z))`` for a real
    plant, and the constraints' directions are conjugated with it)."""
    out = [(s, c["X"], c["D"], c["left"], c["right"])]
    if s.imag != 0:
        out.append((s.conjugate(), c["X"].conj(), c["D"].conj(), c["left"].conj(), c["right"].conj()))
    return out


def _columns(vectors: list) -> np.ndarray:
    """The vectors as the columns of a complex matrix (0 columns for none)."""
    return np.array(vectors, dtype=complex).T if vectors else np.zeros((0, 0), dtype=complex)


def _eigh(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and eigenvectors of the Hermitian part of G."""
    if not G.size:
        return np.zeros(0), np.zeros((G.shape[0], 0), dtype=complex)
    return np.linalg.eigh((G + G.conj().T) / 2)


def _range_inverse_sqrt(eig: tuple[np.ndarray, np.ndarray], rcond: float) -> np.ndarray:
    """``W`` with ``Wᴴ G W = I`` on the range of the PSD matrix G given by its eigendecomposition (eigenvalues below
    ``rcond`` of the largest dropped)."""
    lam, V = eig
    if not lam.size:
        return V[:, :0]
    keep = lam > rcond * max(float(lam[-1]), 0.0)
    return V[:, keep] / np.sqrt(lam[keep])
