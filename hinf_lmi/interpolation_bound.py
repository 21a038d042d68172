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
import scipy.linalg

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
#: realisation, whose ``A + B2 F`` carries the large gain of a cheap control, the zero at 1 of the example below
#: came out at 1 + 5e-10.
ZERO_RTOL = 1e-8
#: A rank decision is clear when the smallest singular value kept is above this many times that level.
RANK_GAP = 1e3
#: Frequencies at which a factor's size is sampled (logarithmic, three decades beyond the plant's poles).
SIZE_POINTS = 31
#: The value is lowered by this factor times the difference of its values for the two factorisations.
SPREAD = 10.0
#: Relative safety subtracted from the bound (rounding of the evaluation).
SAFETY = 1e-10
#: Points with ``Re s`` above this fraction of ``|s| + ‖A‖`` enter the Pick bounds (on the axis the kernel
#: ``1/(z + z̄)`` is infinite: boundary interpolation is not used).
PICK_AXIS_RTOL = 1e-6
#: Eigenvalues of the Pick matrix A below this fraction of its largest are dropped (its range is used).
PICK_RCOND = 1e-12
#: Relative accuracy assumed of the constraints' data (the points are computed zeros, see ZERO_RTOL).
PICK_DATA_RTOL = 1e-8
#: A vector c with ``cᴴAc`` below this fraction of ``|c|ᵀ|A||c|`` (cancellation) gives no Pick bound.
PICK_MIN_RATIO = 1e-4
#: Relative regularisation of the LQR weights of the two factorisations (D12, D21 may be rank deficient or zero).
LQR_REGS = (1e-6, 1e-2)


@dataclass(frozen=True)
class InterpolationBound:
    """The interpolation lower bound ``γ_lower ≤ γ_opt``.

    Attributes
    ----------
    gamma_lower : float
        The largest of the point values ``v(s)`` and the two Pick bounds (``-inf`` when no point could be used).
    kind : str
        Which: ``"point"`` (one point), ``"pick-left"`` or ``"pick-right"`` (the constraints of all points of the
        open right half-plane together); ``"none"`` when no point could be used.
    points : tuple of complex
        The points of the closed right half-plane it uses (one of each complex-conjugate pair).
    details : dict
        ``points`` (every point tried, with its value or why it was not used), ``pick_left`` and ``pick_right``
        (the two Pick bounds, with the number of constraints), ``reason`` when no bound was found.
    """

    gamma_lower: float
    kind: str
    points: tuple
    details: dict = field(default_factory=dict)


def interpolation_bound(P: Any, nmeas: int, ncon: int) -> InterpolationBound:
    """The interpolation lower bound on the optimal H∞ level of ``P`` (module docstring).

    Parameters
    ----------
    P : control.StateSpace
        Continuous-time generalized plant, inputs ``[w; u]``, outputs ``[z; y]``; (A, B2) stabilizable and
        (C2, A) detectable.  D12 and D21 may have any rank.
    nmeas, ncon : int
        Numbers of measurements and controls.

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
    points = [0j] + _closed_rhp(np.linalg.eigvals(A) if n else [], norm_a)
    for sys in ((A, B2, C1, D12), (A, B1, C2, D21)):
        points += _closed_rhp(_zeros(sys), norm_a)
    ws = _size_frequencies(A)
    sizes = [tuple(max(_norm2(_response(T, 1j * w)) for w in ws) for T in f[1:]) for f in facts]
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
    details: dict = {"points": tried}
    inside = [(s, c) for s, c in used if s.real > PICK_AXIS_RTOL * (abs(s) + norm_a)]
    for side in ("left", "right"):
        picks = [_pick([(s, c[i]) for s, c in inside], side) for i in range(len(facts))]
        v = _agreed(picks[0][0], picks[1][0])
        details[f"pick_{side}"] = {"value": v, "constraints": picks[0][1]}
        if v > best:
            best, kind, where = v, f"pick-{side}", tuple(s for s, _ in inside)
    return InterpolationBound(float(best), kind, where, details)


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
    tiny = np.finfo(float).tiny
    q = reg * max(float(np.trace(Q)) / max(n, 1), 1e-6 * float(np.linalg.norm(A, 2)) ** 2, tiny)
    r = reg * max(float(np.trace(R)) / max(m, 1), 1e-6 * float(np.linalg.norm(B, 2)) ** 2, tiny)
    Qr, Rr = Q + q * np.eye(n), R + r * np.eye(m)
    X = scipy.linalg.solve_continuous_are(A, B, Qr, Rr, s=S)
    F = -np.linalg.solve(Rr, B.T @ X + S.T)
    if n and np.max(np.linalg.eigvals(A + B @ F).real) >= 0:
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


def _size_frequencies(A: np.ndarray) -> np.ndarray:
    """:data:`SIZE_POINTS` frequencies, logarithmic, three decades beyond the magnitudes of the plant's poles."""
    ev = np.abs(np.linalg.eigvals(A)) if A.shape[0] else np.ones(1)
    ev = ev[ev > 0]
    lo, hi = (np.log10(ev.min()) - 3, np.log10(ev.max()) + 3) if ev.size else (-3.0, 3.0)
    return np.logspace(lo, hi, SIZE_POINTS)


def _response(T: tuple, s: complex) -> np.ndarray:
    """``T(s)`` of the system ``T = (A, B, C, D)``."""
    A, B, C, D = T
    if not A.shape[0]:
        return D.astype(complex)
    return C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B.astype(complex)) + D


def _norm2(G: np.ndarray) -> float:
    """Spectral norm (0 for an empty matrix)."""
    return float(np.linalg.norm(G, 2)) if G.size else 0.0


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

    ``left`` is an orthonormal basis of the directions x with ``xᴴ T_zw(s) = xᴴ T11(s)`` for every stabilising
    controller (the complement of the range of T12(s), or all of them where ``T21(s) = 0``), ``right`` the same
    for ``T_zw(s) v = T11(s) v`` (the kernel of T21(s), or all where ``T12(s) = 0``); ``value`` is ``v(s)``.
    """
    X = _response(factors[0], s)
    G12, G21 = _response(factors[1], s), _response(factors[2], s)
    r12, r21 = _rank(G12, sizes[0]), _rank(G21, sizes[1])
    if r12 is None or r21 is None:
        return None
    nz, nw = X.shape
    left = [np.linalg.svd(G12)[0][:, r12:]] if r12 < nz else []
    right = [np.linalg.svd(G21)[2][r21:].conj().T] if r21 < nw else []
    if r21 == 0:
        left.append(np.eye(nz))
    if r12 == 0:
        right.append(np.eye(nw))
    L = scipy.linalg.orth(np.hstack(left)) if left else np.zeros((nz, 0))
    R = scipy.linalg.orth(np.hstack(right)) if right else np.zeros((nw, 0))
    value = max(_norm2(L.conj().T @ X), _norm2(X @ R))
    return {"X": X, "left": L, "right": R, "value": value, "ranks": (r12, r21)}


def _pick(data: list, side: str) -> tuple[float, int]:
    """The Pick bound of the left (or right) constraints of the points in ``data`` (pairs of a point of the open
    right half-plane and its :func:`_constraints_at`), with their conjugates: ``(bound, number of constraints)``.

    Left constraints ``x_iᴴ T(z_i) = y_iᴴ`` (``y_i = T11(z_i)ᴴ x_i``) admit a T analytic in the right half-plane
    with ``‖T‖∞ ≤ γ`` only if ``γ² A − B ⪰ 0``, ``A_ij = x_iᴴx_j / (z_i + z̄_j)``, ``B_ij = y_iᴴy_j / (z_i + z̄_j)``
    (the Gram matrices of the kernel functions ``x_i/(s + z̄_i)`` and ``y_i/(s + z̄_i)`` in H2: ``M_Tᴴ`` maps the
    first to the second and has norm ``‖T‖∞``).  Right constraints ``T(z) v = w`` are the left ones of ``Tᵀ``
    (``x = v̄``, ``y = w̄``).  So ``γ_opt² ≥ cᴴBc / cᴴAc`` for every vector c; c is the top generalised eigenvector
    on the range of A, and the quotient is lowered by :data:`PICK_DATA_RTOL` of ``|c|ᵀ|A||c|`` and ``|c|ᵀ|B||c|``
    (the constraints' accuracy); a c with ``cᴴAc`` below :data:`PICK_MIN_RATIO` of that gives no bound.
    """
    zs, xs, ys = [], [], []
    for s, c in data:
        D = c["left"] if side == "left" else c["right"]
        for k in range(D.shape[1]):
            if side == "left":
                x, y = D[:, k], c["X"].conj().T @ D[:, k]
            else:
                x, y = D[:, k].conj(), (c["X"] @ D[:, k]).conj()
            zs.append(s)
            xs.append(x)
            ys.append(y)
            if s.imag != 0:             # T(z̄) = conj(T(z)) for a real plant
                zs.append(s.conjugate())
                xs.append(x.conj())
                ys.append(y.conj())
    m = len(zs)
    if not m:
        return -np.inf, 0
    z = np.asarray(zs)
    K = 1.0 / (z[:, None] + z.conj()[None, :])
    Xm, Ym = np.array(xs).T, np.array(ys).T
    A = (Xm.conj().T @ Xm) * K
    B = (Ym.conj().T @ Ym) * K
    w, V = np.linalg.eigh((A + A.conj().T) / 2)
    keep = w > PICK_RCOND * max(w[-1], 0.0)
    if not np.any(keep):
        return -np.inf, m
    W = V[:, keep] / np.sqrt(w[keep])
    M = W.conj().T @ B @ W
    c = W @ np.linalg.eigh((M + M.conj().T) / 2)[1][:, -1]
    ca = np.abs(c)
    den_abs, num_abs = float(ca @ np.abs(A) @ ca), float(ca @ np.abs(B) @ ca)
    den = float(np.real(c.conj() @ A @ c))
    num = float(np.real(c.conj() @ B @ c)) - PICK_DATA_RTOL * num_abs
    if not den > PICK_MIN_RATIO * den_abs:
        return -np.inf, m
    den += PICK_DATA_RTOL * den_abs
    return float(np.sqrt(max(num, 0.0) / den)), m
