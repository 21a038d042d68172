"""Lower bound on the optimal H∞ level γ_opt, independent of any controller: the Riccati existence conditions.

Method
------
For a *regular* continuous-time problem — ``D12`` of full column rank, ``D21`` of full row rank, ``P12`` and
``P21`` without invariant zeros on the imaginary axis, (A, B2) stabilizable, (C2, A) detectable — a controller
with ``‖F_l(P, K)‖∞ < γ`` exists **iff** (Glover & Doyle, "State-space formulae for all stabilizing controllers
that satisfy an H∞-norm bound and relations to risk sensitivity", *Systems & Control Letters* 11 (1988)
167–172, Theorem 3; Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, Ch. 17, "general
case"; Doyle, Glover, Khargonekar & Francis, *IEEE TAC* 34 (1989) 831–847 for ``D11 = 0``):

(i)   ``γ > max(σ̄[D1111 D1112], σ̄[D1111ᵀ D1121ᵀ])`` (after normalising ``D12 = [0; I]``, ``D21 = [0 I]`` by
      orthogonal rotations of z and w and invertible changes of u and y, which leave γ unchanged);
(ii)  the Hamiltonian ``H∞ = [A 0; −C1ᵀC1 −Aᵀ] − [B; −C1ᵀD1•] R⁻¹ [D1•ᵀC1 Bᵀ]``,
      ``R = D1•ᵀD1• − diag(γ²I, 0)``, ``D1• = [D11 D12]``, ``B = [B1 B2]``, has no imaginary-axis eigenvalue
      and its stable invariant subspace ``range [X1; X2]`` has ``X1`` invertible and ``X∞ = X2 X1⁻¹ ⪰ 0``;
(iii) the same for the dual Hamiltonian ``J∞`` (data transposed: ``D•1 = [D11; D21]``, ``C = [C1; C2]``), Y∞;
(iv)  ``ρ(X∞ Y∞) < γ²``.

The conditions hold on ``(γ_opt, ∞)`` and fail below, so showing that one of them *fails* at γ proves
``γ ≤ γ_opt``.  :func:`gamma_lower_bound` tests ``γ = γ_hint (1 − ε)`` for ``ε = 1e-7, 3e-7, 1e-6, …`` and keeps
the first γ at which a failure is decided *with margins* against rounding (otherwise it moves γ down):

* (ii)/(iii) via the orthonormal basis ``[X1; X2]`` of the ordered real Schur form, without inverting X1:
  ``X1ᵀX2`` is symmetric, and if ``X1`` is invertible ``X∞ = X1⁻ᵀ (X1ᵀX2) X1⁻¹``, so ``X∞ ⪰ 0`` iff
  ``X1ᵀX2 ⪰ 0``; a negative eigenvalue of ``X1ᵀX2`` fails (ii) whether X1 is invertible or not (at γ_opt, X1
  typically becomes singular and this eigenvalue crosses zero linearly in γ).  It counts as negative when it is
  below −(error estimate) in the original and in :data:`ROTATIONS` random orthogonal state bases (the
  eigenvalues of ``X1ᵀX2`` are basis-independent in exact arithmetic).  The error estimate is the smaller of
  the first-order bound ``2‖δZ‖``, ``‖δZ‖ ≤ c·2n·u‖H‖_F / sep(T11, T22)`` (sep from LAPACK ``dtrsen``; often very
  pessimistic for stiff plants, whose sep is ~1e-10‖H‖) and :data:`SPREAD_FACTOR` times the spread of the
  recomputed eigenvalue over the rotated bases (an *empirical* estimate of the rounding errors actually made);
  imaginary-axis eigenvalues of H are never declared from rounded numbers (the test is then undecided);
* (iv) with first-order error bounds of X∞ and Y∞ from their Riccati residuals: ``δX ≤ ‖Res_X‖ ‖P_X‖``, ``P_X``
  the solution of ``A_Xᵀ P + P A_X = −I`` for the stable closed-loop matrix ``A_X`` (the inverse Lyapunov
  operator of a stable matrix is positive, so ``‖L⁻¹(E)‖ ≤ ‖E‖ ‖L⁻¹(I)‖``); (iv) fails when
  ``ρ(X∞Y∞) − γ² > MARGIN_FACTOR · (‖X‖ δY + ‖Y‖ δX + δX δY)``.

A failure decided by the first-order bound with a wide margin (:data:`CLEAR_FACTOR`) is accepted as it is; any
other is only accepted when it persists at the :data:`CONFIRM` points below it (the conditions are monotone in γ,
a numerical artefact is not) or those lie below the frequency-wise bound, and — for (ii) and (iii) — when its
condition is not decided to hold at the :data:`MONOTONE` points just below it (scattered failures by rounding
above a stiff plant's optimum are refuted so).  Where the LQR basis (and any given one) leaves a gap, the
conditions are decided once more in the basis that balances X∞ and Y∞ (:func:`_riccati_balanced_basis`); in the
further bases every failure is checked at the MONOTONE points.  Given the norm a verified
controller achieves (``achieved``), the conditions must also not fail at the :data:`ACHIEVED_FACTORS` multiples of
it, all provably feasible; where they do, their verdicts on that plant (in that basis) are refuted and the Riccati
bound is not used (on plants with poles near the imaginary axis the error estimates can miss the rounding errors: a
sampled physical EHSS design gave "fail" verdicts at scattered γ up to 1 % above the optimum).  If no basis then
brings the gap within :data:`FAST_GAP`, the first basis is tried once more with the failures' λ_min(X1ᵀX2) taken as
the rounding noise of that test on the plant: the floor below which a λ_min counts as negative is raised to
:data:`NOISE_FACTOR` times it, and the verdicts are used if no failure is decided at those points any more.  The
result is *not* a machine-checked proof: the Riccati part relies on the error estimates above.

Two bounds that hold for any plant, regular or singular, complete it (:func:`frequency_bound`): for every
controller ``T_zw(jω) = P11 + P12 M P21`` for some matrix M, so ``‖T_zw‖∞ ≥ sup_ω ‖(I − Π12(jω)) P11(jω)‖``
and ``sup_ω ‖P11(jω)(I − Π21(jω))‖`` (Π12, Π21 the orthogonal projectors onto the range of P12(jω) and the row
space of P21(jω); the frequency-wise form of Parrott's theorem, e.g. Zhou–Doyle–Glover §2.11), whose value at
``ω = ∞`` is condition (i).  On mixed-sensitivity problems whose optimum is set by one frequency (the optimal
``|W1 S|`` flat at ω = 0), this bound equals γ_opt to 1e-9.

For singular problems (rank-deficient D12 or D21) the Riccati conditions (ii)–(iv) together are not necessary,
but one side still is: every output-feedback controller is a full-information controller (``y`` is a function of
``x`` and ``w``) and a full-control one, so when D12 has full column rank the failure of (ii) alone (with the part
of (i) it involves) proves ``γ ≤ γ_opt``, and when D21 has full row rank so does the failure of (iii) (Doyle,
Glover, Khargonekar & Francis 1989, the full-information and full-control problems).  :func:`gamma_lower_bound`
finds the largest such γ by bisection between the frequency-wise bound and γ_hint.  Noise-level eigenvalues
never count as negative (:data:`W_FLOOR`, :data:`X_FLOOR`).

Where these leave a gap above :data:`FAST_GAP`, the interpolation bound of the zeros is tried
(:func:`hinf_lmi.interpolation_bound.interpolation_bound`, milliseconds): every stabilising controller's closed loop
is ``T11 + T12 Q T21`` with Q stable, so where the Youla factors T12, T21 lose rank in the closed right half-plane
(zeros of P12, P21, poles of P22) internal stability fixes part of ``T_zw(s)``, and Parrott's theorem at one point,
or the Pick matrix of all such points, bounds ``‖T_zw‖∞`` from below.  After the dual bound below, while a gap is
left, it is tried again with sampled points of the right half-plane (up to seconds).  It is not used above
``gamma_opt`` by more than :data:`DUAL_HINT_RTOL`.

Where all of these leave a gap above :data:`FAST_GAP`, the bound of weak duality for the projected LMIs of
Gahinet & Apkarian (1994) is tried (:func:`hinf_lmi.dual_bound.dual_lower_bound`): Lagrange multipliers found by
Clarabel on the dual SDP, certified by recomputing the Lagrangian's equalities and checking four matrices
semidefinite.  It needs no rank condition, so it is the bound of most singular problems.  Clarabel's solutions of
that dual SDP are often inaccurate in the plant's own basis; while a gap is left, it is solved again in the
regularised LQR bases of the control and the filter problem (:data:`DUAL_BASES`), then with the plant
frequency-scaled (``s → ω0 s``, ω0 the geometric mean of the moduli of A's eigenvalues; γ_opt is unchanged).
"""

from __future__ import annotations

import functools
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from typing import Any

import control as ct
import numpy as np
import scipy.linalg

from ._linalg import (
    block,
    eigvals,
    eigvalsh,
    hinf_hamiltonian,
    log_span,
    lqr_coordinates,
    norm2,
    regularised_lqr_basis,
    sym,
)
from .dual_bound import dual_lower_bound
from .errors import InputError, RankConditionError
from .interpolation_bound import interpolation_bound

__all__ = ["LowerBound", "frequency_bound", "frequency_bound_at", "gamma_lower_bound", "riccati_conditions",
           "riccati_decider"]

#: Relative tolerance of the rank decisions on D12 and D21.
RANK_RTOL = 1e-10
#: Unit roundoff.
UNIT_ROUNDOFF = 2.0 ** -53
#: Constant c of the backward error ``c·2n·u·‖H‖_F`` assumed for the real Schur decomposition (the QR algorithm's
#: backward error is a modest multiple of ``n u ‖H‖``).
SUBSPACE_C = 10.0
#: Safety factor on the first-order error bound of λ_min(X1ᵀX2) (covers the second-order terms).
W_MARGIN = 2.0
#: λ_min(X1ᵀX2) counts as negative only below −W_FLOOR, whatever the error estimates say: X1ᵀX2 of an orthonormal
#: basis has norm ≤ 1, and above the optimum (where it is PSD) the computed λ_min of the Y side of reference
#: plants reached −4e-12 with error estimates below that (sep-based or the rotation spread).
W_FLOOR = 1e-10
#: Where the ``X1ᵀX2`` test is decided to fail at a provably feasible γ (above a norm a verified controller
#: achieves), that λ_min measures the rounding noise of the test on this plant: the floor is raised to this factor
#: times it (like :data:`SPREAD_FACTOR` on the spread over rotated coordinates).  A plant with a structurally
#: singular X∞ (a discretised, badly scaled EHSS loop) gave λ_min = −2.8e-10 at 1.000001 × the achieved norm, with
#: a rotation spread of 4e-13, and −7e-8 at 1e-7 below γ_opt.
NOISE_FACTOR = 10.0
#: Random orthogonal state bases in which λ_min(X1ᵀX2) is recomputed, and the factor on their spread used as its
#: error estimate (an empirical estimate of the rounding errors, used when it is below the first-order bound).
ROTATIONS = 2
SPREAD_FACTOR = 10.0
#: X is "PSD" when λ_min(X) ≥ −PSD_TOL·‖X‖ (only used for the "pass" verdict, a diagnostic).
PSD_TOL = 1e-9
#: λ_min(X∞) counts as negative only below −X_FLOOR (normalised, frequency-scaled coordinates): where the true
#: solution is 0 (a reference plant's filter Riccati equation above the optimum) the computed one is ±7e-13 noise,
#: with a residual-based error bound and ‖X‖ of that same size.  A genuine failure just below γ_opt comes from an
#: eigenvalue of X∞ passing through infinity, and is large.
X_FLOOR = 1e-10
#: Safety factor on the first-order error bound of ρ(X∞Y∞).
MARGIN_FACTOR = 10.0
#: Singular values of P12(jω), P21(jω) below this fraction of the largest count as zero (range projectors).
RANGE_RTOL = 1e-14
#: Relative safety subtracted from the frequency-wise bound (rounding of the frequency response).
FREQ_SAFETY = 1e-10
#: Frequencies with cond(jωI − A) above this are skipped by the frequency-wise bound.
FREQ_MAX_COND = 1e8
#: The frequency-wise value is lowered by this factor times the difference of its values in two state bases.
FREQ_SPREAD = 10.0
#: Relative distances below γ_hint tried, in order (the first decided failure is returned).  5e-5 and 9e-5 resolve
#: gaps just inside the acceptance limit 1e-4 of an "ok" design (COMPleib HE5, whose γ_opt lies 7e-5 above the
#: optimum: the conditions fail at 9e-5 below it, where the next step would be the limit itself).
EPSILONS = (1e-7, 3e-7, 1e-6, 3e-6, 1e-5, 3e-5, 5e-5, 9e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1, 0.3)
#: The first pass tries only the first few EPSILONS (before any frequency response is computed): on a regular
#: problem whose γ_hint is optimal to ~1e-6 the Riccati conditions fail there and nothing else is needed.
QUICK_EPSILONS = 3
#: A failure is confirmed at γ·(1 − c) for each c here (monotonicity check) unless it is *clear*: λ_min(X1ᵀX2)
#: below −CLEAR_FACTOR times its first-order error bound (a margin that no rounding error of the computation
#: reaches: the bound already carries the safety factors SUBSPACE_C and W_MARGIN).
CONFIRM = (1e-3, 1e-1)
CLEAR_FACTOR = 10.0
#: A failure of (ii) or (iii) that is not clear is also refuted by a "pass" at any of these relative distances
#: below it (in the further bases every failure, of (iv) and clear ones too): the
#: conditions hold on (γ_opt, ∞), so a genuine failure at γ fails everywhere below.  Rounding can decide scattered
#: failures above the optimum: on a stiff random problem (``bench_random_problems.py --kind extreme --seed 1``,
#: problem 126) the LQR-basis decision reports λ_min(Y∞) = −1.19e-10, just beyond :data:`W_FLOOR`, at 16 of 60
#: points up to 1e-3 above the optimum; confirmed at the CONFIRM points (below the optimum) they gave "lower
#: bounds" up to 1e-4 above a certified γ_opt.  (A failure within 1e-7 above the optimum is not refuted: the bound
#: is then off by less than the LMI certificate's own tolerance.)
MONOTONE = (1e-7, 1e-6, 1e-5, 1e-4)
#: Bisection of the full-information / full-control bound of a singular problem: at most this many steps, and
#: stop when the bracket is this narrow (relative).
ONE_SIDED_STEPS = 40
ONE_SIDED_RTOL = 1e-7
#: Confirmation points at least this far below γ are compared with the frequency-wise bound before the Riccati
#: test is run there: that far below the optimum the Hamiltonian usually has eigenvalues on the axis, which rounded
#: numbers cannot decide, while the bound at ω = 0 alone is often above the point.
CONFIRM_BY_FREQUENCY = 1e-2
#: ``achieved`` check: the Riccati conditions must not fail at these multiples of a verified achieved norm (all of
#: them proved feasible); on ill-conditioned plants their wrong verdicts above the optimum come at scattered γ.
ACHIEVED_FACTORS = (1 + 1e-6, 1.01, 1.05)
#: With ``frequency=None`` the more expensive bounds (the full frequency-wise bound, a few hundred frequency
#: responses; the original coordinates after the LQR ones) are only computed while the cheaper ones leave a relative
#: gap above this: the acceptance bound of an "ok" design (the cheap bounds usually reach 1e-7).
FAST_GAP = 1e-4
#: The dual bound (:mod:`hinf_lmi.dual_bound`, one small SDP per margin) is tried while the other bounds leave a
#: relative gap above :data:`FAST_GAP`, on plants of at most this many states (its SDPs grow with n²).
DUAL_MAX_STATES = 30
#: Where the bounds above leave a relative gap above :data:`FAST_GAP` on a regular plant, the Riccati conditions are
#: tried once more in the state basis that balances X∞ and Y∞ (:func:`_riccati_balanced_basis`), solved at
#: ``γ_hint·(1 + a)`` for the first a here at which both exist (COMPleib HE5 from SB10AD's γ: in the LQR basis the
#: coupling test's error bound is 2e-2 and the bound stays 1e-3 below; balanced, the error bound is 5e-9 and the gap
#: 1e-7).
BALANCE_ABOVE = (1e-4, 1e-2)
#: X∞ and Y∞ are balanced after adding this fraction of their largest eigenvalue to their diagonals (they may be
#: singular: modes that z does not see, or that y sees exactly).
BALANCE_REG = 1e-6
#: A balancing basis of larger condition number is not used.
BALANCE_MAX_COND = 1e8
#: Where the dual bound in the plant's basis leaves a gap above :data:`FAST_GAP`, it is computed again in these
#: bases (:func:`_dual_bases`): the regularised control LQR basis, then the filter's.  Interior-point solutions of
#: the dual SDP are more accurate there (COMPleib AC11: gap 0.90 in the plant's basis, 5.1e-5 in the LQR basis;
#: DIS3: 3.7e-2 → 2.1e-5; ROC1 0.11 → 5.0e-3 in the filter's).
DUAL_BASES = ("lqr", "filter")
#: Relative regularisation of the LQR weights of those bases (D12 or D21 may be rank deficient or zero).
DUAL_LQR_REG = 1e-8
#: A basis of larger condition number is not used.
DUAL_BASIS_MAX_COND = 1e8
#: The dual bound is also computed with the plant frequency-scaled (:func:`_dual_frequency`) where the scale lies
#: at least this many decades from 1 (nearer, the data are the plant's to within rounding of the scale): Clarabel's
#: accuracy on the dual SDP changes with even a modest scale.  On a plant with poles from 7e-6 to 7e3 rad/s (random
#: problem 157 of ``bench_random_problems.py --kind extreme``) the dual bound is 0.59868 in the plant's coordinates
#: and 0.601384 scaled by 0.60, where γ_opt is 0.601419.
DUAL_FREQUENCY_MIN_DECADES = 0.05
#: No further basis is tried once the lower bound has taken this long (s).
DUAL_BASES_BUDGET = 60.0
#: A dual bound above the given ``gamma_opt`` by more than this (relative) is not used: ``gamma_opt`` is, where the
#: toolkit calls this, a certified upper bound, so such a bound would contradict it (``details["dual_unused"]``).
DUAL_HINT_RTOL = 1e-6


@dataclass(frozen=True)
class LowerBound:
    """A lower bound on the optimal H∞ level.

    Attributes
    ----------
    gamma_lower : float
        ``γ_lower ≤ γ_opt``: the largest of the Riccati bound, the frequency-wise bound, the feedthrough bound and
        (where it is tried) the dual bound.
    method : str
        Which of them: ``"riccati-conditions"``, ``"riccati-full-information"`` or ``"riccati-full-control"``
        (singular problems), ``"frequency-wise"``, ``"feedthrough"``, ``"interpolation"`` (the constraints of
        internal stability at the Youla factors' zeros, :mod:`hinf_lmi.interpolation_bound`) or ``"lmi-dual"``
        (certified multipliers of the projected LMIs, :mod:`hinf_lmi.dual_bound`).
    details : dict
        ``epsilon`` (``γ_lower = γ_hint (1 − ε)``), ``reason`` (which condition fails and by how much),
        ``riccati_bound``, ``frequency_bound`` (with its ``frequency``), ``feedthrough_bound`` (condition (i)),
        ``hint_passes`` (whether the conditions *hold* at γ_hint·(1 − 1e-7):
        then the hint is not optimal), ``tests`` (the verdicts tried) and ``time``; ``dual_bound`` and ``dual``
        (the dual bound and its diagnostics) where it was tried; ``interpolation_bound`` and ``interpolation``
        (where it was attained) where that was tried.
    """

    gamma_lower: float
    method: str
    details: dict = field(default_factory=dict)


def _split(P: Any, nmeas: int, ncon: int):
    if not isinstance(P, ct.StateSpace):
        raise InputError(f"P must be a control.StateSpace generalized plant, not {type(P).__name__}")
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    for label, k in (("nmeas", nmeas), ("ncon", ncon)):
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise InputError(f"{label} must be an integer, got {k!r}")
    if not (0 < ncon < B.shape[1] and 0 < nmeas < C.shape[0]):
        raise InputError(f"need 0 < ncon < {B.shape[1]} and 0 < nmeas < {C.shape[0]}; got ncon={ncon}, "
                         f"nmeas={nmeas}")
    if not all(np.isfinite(M).all() for M in (A, B, C, D)):
        raise InputError("P has non-finite entries: give finite numbers")
    n = A.shape[0]
    nw, nz = B.shape[1] - ncon, C.shape[0] - nmeas
    B, C = B.reshape(n, -1), C.reshape(-1, n)
    return A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw]


def _normalise(A, B1, B2, C1, C2, D11, D12, D21):
    """Rotations of z, w and changes of u, y giving ``D12 = [0; I]``, ``D21 = [0 I]`` (γ unchanged), plus a
    frequency scaling ``s → ω0 s`` for conditioning (γ unchanged)."""
    x = _rotate_x((A, B1, B2, C1, C2, D11, D12, D21))
    if x is None:
        raise RankConditionError("D12 does not have full column rank: the Riccati conditions are not necessary "
                                 "for this singular problem (no lower bound from them); the frequency-wise and "
                                 "full-control bounds still apply (gamma_lower_bound), or regularise (add a "
                                 "small penalty on u)")
    xy = _rotate_y(x)
    if xy is None:
        raise RankConditionError("D21 does not have full row rank: the Riccati conditions are not necessary for "
                                 "this singular problem (no lower bound from them); the frequency-wise and "
                                 "full-information bounds still apply (gamma_lower_bound), or add measurement "
                                 "noise")
    return _frequency_scaled(xy)


def _normalise_side(A, B1, B2, C1, C2, D11, D12, D21, side: str) -> tuple | None:
    """The blocks normalised on one side: ``"x"`` — ``D12 = [0; I]`` (rotation of z, change of u), needs D12 of full
    column rank; ``"y"`` — ``D21 = [0 I]`` (rotation of w, change of y), needs D21 of full row rank; frequency-scaled
    as in :func:`_normalise`.  None when that side's matrix is rank deficient."""
    rotated = (_rotate_x if side == "x" else _rotate_y)((A, B1, B2, C1, C2, D11, D12, D21))
    return None if rotated is None else _frequency_scaled(rotated)


def _rotate_x(blocks: tuple) -> tuple | None:
    """``D12 = [0; I]`` by ``z̃ = Tz z`` (orthogonal) and ``u = Su ũ``; None when D12 lacks full column rank."""
    A, B1, B2, C1, C2, D11, D12, D21 = blocks
    nu = D12.shape[1]
    U, s, Vt = np.linalg.svd(D12)
    if s.size < nu or s[-1] <= RANK_RTOL * max(1.0, s[0]):
        return None
    Tz, Su = np.vstack([U[:, nu:].T, U[:, :nu].T]), Vt.T / s
    return (A, B1, B2 @ Su, Tz @ C1, C2, Tz @ D11, Tz @ D12 @ Su, D21)


def _rotate_y(blocks: tuple) -> tuple | None:
    """``D21 = [0 I]`` by ``w̃ = Tw w`` (orthogonal) and ``ỹ = Sy y``; None when D21 lacks full row rank."""
    A, B1, B2, C1, C2, D11, D12, D21 = blocks
    ny = D21.shape[0]
    Uo, so, Vot = np.linalg.svd(D21)
    if so.size < ny or so[-1] <= RANK_RTOL * max(1.0, so[0]):
        return None
    Tw, Sy = np.vstack([Vot[ny:], Vot[:ny]]), (Uo / so).T
    return (A, B1 @ Tw.T, B2, C1, Sy @ C2, D11 @ Tw.T, D12, Sy @ D21 @ Tw.T)


def _frequency_scaled(blocks: tuple) -> tuple:
    """The frequency scaling ``s → ω0 s`` (ω0 the geometric mean of the extreme nonzero |eig(A)|; γ unchanged)."""
    A, B1, B2, C1, C2, D11, D12, D21 = blocks
    n = A.shape[0]
    ev = np.abs(eigvals(A)) if n else np.ones(1)
    ev = ev[ev > 0]
    w0 = float(np.sqrt(ev.max() * ev.min())) if ev.size else 1.0
    sw = np.sqrt(w0)
    return (A / w0, B1 / sw, B2 / sw, C1 / sw, C2 / sw, D11, D12, D21)


def _one_side(data: tuple, g: float, side: str, subspace_only: bool = False, keep: bool = False,
              w_floor: float = W_FLOOR) -> dict:
    """Verdict at ``g`` of the full-information condition (side ``"x"``: the feedthrough part of (i) and (ii)) or
    of the full-control one (side ``"y"``: (i) and (iii)).  Any output-feedback controller is also a
    full-information controller (``y`` is a function of ``x`` and ``w``) and a full-control one, so a failure
    proves ``γ ≤ γ_opt`` whatever the rank of the other side's matrix (Doyle, Glover, Khargonekar & Francis 1989,
    §III–IV).  ``subspace_only`` stops the Riccati test after its ``X1ᵀX2`` part; ``keep`` keeps the Riccati
    solution (``"X"``, X∞ or Y∞) in the verdict; ``w_floor`` is the noise floor of the ``X1ᵀX2`` test."""
    A, B1, B2, C1, C2, D11, D12, D21 = data
    nw, nz = B1.shape[1], C1.shape[0]
    if side == "x":
        r = nz - D12.shape[1]
        d = np.linalg.norm(D11[:r, :], 2) if r > 0 and nw > 0 else 0.0
    else:
        c = nw - D21.shape[0]
        d = np.linalg.norm(D11[:, :c], 2) if c > 0 and nz > 0 else 0.0
    if g <= d * (1 + 1e-12):
        return {"verdict": "fail" if g < d * (1 - 1e-9) else "undecided", "clear": g < d * (1 - 1e-6),
                "reason": f"γ ≤ feedthrough bound {d:.10g}"}
    if side == "x":
        out = _riccati(*hinf_hamiltonian(A, np.hstack([B1, B2]), C1, np.hstack([D11, D12]), nw, g), subspace_only,
                       w_floor)
    else:
        out = _riccati(*hinf_hamiltonian(A.T, np.vstack([C1, C2]).T, B1.T, np.vstack([D11, D21]).T, nz, g),
                       subspace_only, w_floor)
    return out if keep else {k: v for k, v in out.items() if k != "X"}


def _one_sided_bound(raw: tuple, g0: float, fb: float) -> tuple[float, dict]:
    """The largest γ below ``g0`` at which the full-information or the full-control condition of a singular
    problem is decided to fail (for the sides whose D12 / D21 has full rank): :func:`_one_sided_search` on each.
    ``(-inf, reason)`` when neither side decides."""
    best, why = -np.inf, {"reason": "no full-information / full-control failure decided below γ_hint"}
    for side, label in (("x", "full-information"), ("y", "full-control")):
        data = _normalise_side(*raw, side)
        if data is None:
            continue
        g, reason = _one_sided_search(data, side, g0, fb)
        if g > best:
            best, why = g, {"reason": f"{label} condition fails at γ = {g:.10g}: {reason}",
                            "method": f"riccati-{label}"}
    return best, why


def _one_sided_search(data: tuple, side: str, g0: float, fb: float) -> tuple[float, str]:
    """The failure of :func:`_one_side` just below ``g0``, else the largest one found by bisection between the
    frequency-wise bound ``fb`` and ``g0`` (:data:`ONE_SIDED_STEPS` steps at most: a decided "pass" moves the upper
    end down, anything else the lower end up); a failure that is not clear is only accepted when confirmed at the
    :data:`CONFIRM` points (or those lie below ``fb``)."""
    cache: dict = {}

    def verdict(g: float) -> dict:
        if g not in cache:
            cache[g] = _one_side(data, g, side)
        return cache[g]

    def accepted(g: float) -> bool:
        v = verdict(g)
        if v["verdict"] != "fail":
            return False
        return bool(v.get("clear")) or all(g * (1 - c) < fb or verdict(g * (1 - c))["verdict"] == "fail"
                                           for c in CONFIRM)

    top = g0 * (1 - EPSILONS[0])
    if accepted(top):
        return top, verdict(top).get("reason", "")
    lo, hi, g = max(fb, 0.0), top, -np.inf
    for _ in range(ONE_SIDED_STEPS):
        if hi - lo <= ONE_SIDED_RTOL * hi:
            break
        mid = 0.5 * (lo + hi)
        if verdict(mid)["verdict"] == "pass":     # the condition holds: γ_FI (or γ_FC) is below
            hi = mid
        else:                                      # fails, or undecided (eigenvalues on the axis: below it)
            lo = mid
            if accepted(mid):
                g = mid
    return g, verdict(g).get("reason", "") if np.isfinite(g) else ""


def _spectral_norm(M: np.ndarray) -> float:
    """``‖M‖₂``; a row or a column needs no SVD (its spectral norm is its Euclidean norm)."""
    if min(M.shape) == 1:
        return float(np.sqrt(np.sum(M * M)))
    return float(np.linalg.norm(M, 2))


def _feedthrough_bound(D11: np.ndarray, nu: int, ny: int) -> float:
    nz, nw = D11.shape
    r, c = nz - nu, nw - ny
    a = _spectral_norm(D11[:r, :]) if r > 0 and nw > 0 else 0.0
    b = _spectral_norm(D11[:, :c]) if c > 0 and nz > 0 else 0.0
    return float(max(a, b))


@functools.lru_cache(maxsize=128)
def _rotations(n: int, seed: int, count: int) -> tuple[np.ndarray, ...]:
    """``count`` random orthogonal n×n matrices drawn from ``seed`` (the same for every call: the tests they
    serve are then deterministic), read-only."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        Q = np.linalg.qr(rng.standard_normal((n, n)))[0] if n else np.zeros((0, 0))
        Q.setflags(write=False)
        out.append(Q)
    return tuple(out)


def _open_left(re: float, im: float) -> bool:
    return re < 0.0


def _ordered_schur(H: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Real Schur form ``H = Z T Zᵀ`` with the open-left-half-plane eigenvalues first (LAPACK ``dgees``, as
    ``scipy.linalg.schur(H, "real", sort="lhp")`` without its argument checks, which cost as much as the
    decomposition of these small matrices).

    Raises
    ------
    numpy.linalg.LinAlgError
        LAPACK could not compute or order the form (eigenvalues too close to the axis to be separated).
    """
    T, sdim, _wr, _wi, Z, _work, info = scipy.linalg.lapack.dgees(_open_left, H, compute_v=1, sort_t=1,
                                                                   overwrite_a=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"LAPACK dgees failed to compute or order the Schur form (info = {info})")
    return T, Z, int(sdim)


def _riccati(AR, QR, GR, subspace_only: bool = False, w_floor: float = W_FLOOR) -> dict:
    """:func:`_riccati_decided`, with LAPACK's refusal to order a Schur form (eigenvalues too close to the axis to
    be separated in floating point) taken as an undecided test."""
    try:
        return _riccati_decided(AR, QR, GR, subspace_only, w_floor)
    except (np.linalg.LinAlgError, ValueError) as exc:
        return {"verdict": "undecided", "reason": f"Schur ordering failed ({exc})"}


def _riccati_decided(AR, QR, GR, subspace_only: bool = False, w_floor: float = W_FLOOR) -> dict:
    """Stable-subspace analysis of ``H = [AR, −GR; −QR, −ARᵀ]`` (Riccati ``ARᵀX + XAR − XGRX + QR = 0``);
    ``subspace_only`` stops after the ``X1ᵀX2`` test (verdict ``"fail"`` or ``"undecided"``); λ_min(X1ᵀX2) counts as
    negative only below ``−w_floor`` (:data:`W_FLOOR`, or the noise measured on the plant)."""
    n = AR.shape[0]
    if n == 0:
        return {"verdict": "pass", "X": np.zeros((0, 0)), "dX": 0.0}
    H = block([[AR, -GR], [-QR, -AR.T]])
    nH = float(np.linalg.norm(H, "fro"))
    T, Z, sdim = _ordered_schur(H)
    out: dict = {}
    if sdim != n:
        out["verdict"] = "undecided"
        # a Hamiltonian's spectrum is symmetric about the axis: n computed eigenvalues in the open left half-plane
        # unless some lie on it, or so near it that rounding puts both of a ± pair on its left
        out["reason"] = (f"the Hamiltonian has {2 * n - 2 * sdim} eigenvalues on (or numerically at) the axis"
                         if sdim < n else f"{sdim} of the Hamiltonian's 2n = {2 * n} computed eigenvalues lie left "
                         "of the axis: rounding put both of a ± pair near it on the left")
        return out
    # sep(T11, T22) from LAPACK dtrsen: the first-order error of the computed invariant subspace is
    # ‖E‖/sep for a backward error ‖E‖ ≈ c·u·‖H‖ of the Schur decomposition
    select = np.zeros(2 * n, dtype=np.int32)
    select[:n] = 1
    res = scipy.linalg.lapack.dtrsen(select, T, Z, job="B", lwork=max(1, 2 * n * n), liwork=max(1, n * n))
    sep = float(res[6]) if res[-1] == 0 else 0.0
    basis_err = SUBSPACE_C * 2 * n * UNIT_ROUNDOFF * nH / sep if sep > 0 else np.inf
    out["sep_rel"] = sep / max(nH, 1e-300)
    out["basis_error"] = basis_err
    if not basis_err < 1e-2:
        out["verdict"] = "undecided"
        out["reason"] = f"ill-conditioned stable invariant subspace (sep/‖H‖ = {out['sep_rel']:.2e})"
        return out
    X1, X2 = Z[:n, :n], Z[n:, :n]
    W = X1.T @ X2
    W = 0.5 * (W + W.T)
    wmin = float(eigvalsh(W)[0])
    out["x1tx2_min_eig"] = wmin
    first_order = max(W_MARGIN * (2 * basis_err + basis_err ** 2), w_floor)
    if wmin < -first_order:
        # ‖δ(X1ᵀX2)‖ ≤ 2‖δZ‖ + ‖δZ‖² for an orthonormal basis Z: the first-order bound decides on its own
        out["verdict"] = "fail"
        out["clear"] = bool(wmin < -CLEAR_FACTOR * first_order)
        out["reason"] = f"X not PSD: λ_min(X1ᵀX2) = {wmin:.3e} (basis error bound {basis_err:.1e})"
        return out
    # the eigenvalues of X1ᵀX2 do not depend on the state basis (Q orthogonal: X1ᵀX2 → GᵀX1ᵀX2G, G orthogonal):
    # recomputed in random orthogonal coordinates, their spread measures the rounding errors actually made (only
    # needed when λ_min is negative but within the first-order bound, which is often pessimistic for stiff plants)
    wmins = [wmin]
    for Q in _rotations(n, 0, ROTATIONS) if wmin < 0 else ():
        Hq = np.block([[Q.T @ AR @ Q, -(Q.T @ GR @ Q)], [-(Q.T @ QR @ Q), -(Q.T @ AR @ Q).T]])
        _Tq, Zq, sq = _ordered_schur(Hq)
        if sq != n:
            wmins.append(np.inf)
            continue
        Wq = Zq[:n, :n].T @ Zq[n:, :n]
        wmins.append(float(eigvalsh(0.5 * (Wq + Wq.T))[0]))
    spread = float(np.max(wmins) - np.min(wmins))
    w_err = max(SPREAD_FACTOR * spread, w_floor)
    out["x1tx2_min_eig_spread"] = spread
    if max(wmins) < -min(first_order, w_err):
        out["verdict"] = "fail"
        out["reason"] = (f"X not PSD: λ_min(X1ᵀX2) = {wmin:.3e} (basis error bound {basis_err:.1e}, spread over "
                         f"rotated coordinates {spread:.1e})")
        return out
    if subspace_only:
        out["verdict"] = "undecided"
        return out
    cond1 = float(np.linalg.cond(X1))
    out["cond_X1"] = cond1
    if not np.isfinite(cond1) or cond1 > 1e10:
        out["verdict"] = "undecided"
        out["reason"] = f"X1 nearly singular (cond {cond1:.2e})"
        return out
    X = np.linalg.solve(X1.T, X2.T).T
    X = 0.5 * (X + X.T)
    Res = AR.T @ X + X @ AR - X @ GR @ X + QR
    Acl = AR - GR @ X
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)     # near-singular equation: dX is then huge anyway
            Pl = scipy.linalg.solve_continuous_lyapunov(Acl.T, -np.eye(n))
        dX = float(np.linalg.norm(Res, 2) * np.linalg.norm(Pl, 2))
    except (np.linalg.LinAlgError, ValueError):
        dX = np.inf
    out.update(X=X, dX=dX)
    xmin = float(eigvalsh(X)[0])
    if xmin < -max(MARGIN_FACTOR * dX, PSD_TOL * float(np.linalg.norm(X, 2)), X_FLOOR):
        out["verdict"] = "fail"
        out["reason"] = f"X not PSD: λ_min(X) = {xmin:.3e}"
        return out
    out["verdict"] = "pass" if xmin >= -dX else "undecided"
    return out


def _projected_gain(A, B1, B2, C1, C2, D11, D12, D21, w: float) -> float:
    """``max(‖(I − Π12) P11(jω)‖, ‖P11(jω) (I − Π21)‖)`` with Π12 the orthogonal projector onto the range of
    ``P12(jω)`` and Π21 the one onto the row space of ``P21(jω)``."""
    n = A.shape[0]
    if n:
        try:
            M = np.linalg.solve(1j * w * np.eye(n) - A, np.hstack([B1, B2]).astype(complex))
        except np.linalg.LinAlgError:
            return 0.0          # jω is a pole of P: no bound from this frequency
        if not np.isfinite(M).all():
            return 0.0
        nw = B1.shape[1]
        P11 = C1 @ M[:, :nw] + D11
        P12 = C1 @ M[:, nw:] + D12
        P21 = C2 @ M[:, :nw] + D21
    else:
        P11, P12, P21 = D11.astype(complex), D12.astype(complex), D21.astype(complex)
    vals = [0.0]
    if P12.shape[1] == 1 and P12.shape[0] > 1:
        # one control: Π12 = p pᴴ / ‖p‖², so ‖(I − Π12) P11‖ needs no decomposition
        p = P12[:, 0]
        pp = float(np.vdot(p, p).real)
        vals.append(norm2(P11 - np.outer(p, p.conj() @ P11) / pp if pp > 0 else P11))
    elif P12.shape[0] > P12.shape[1] or P12.shape[1] > 1:
        U, su, _ = np.linalg.svd(P12, full_matrices=True)
        r = int(np.sum(su > RANGE_RTOL * max(su[0], 1e-300))) if su.size else 0
        Uo = U[:, r:]
        if Uo.shape[1]:
            vals.append(norm2(Uo.conj().T @ P11))
    if P21.shape[0] == 1 and P21.shape[1] > 1:
        # one measurement: Π21 = qᴴ q / ‖q‖²
        q = P21[0]
        qq = float(np.vdot(q, q).real)
        vals.append(norm2(P11 - np.outer(P11 @ q.conj(), q) / qq if qq > 0 else P11))
    elif P21.shape[1] > P21.shape[0] or P21.shape[0] > 1:
        _, sv, Vh = np.linalg.svd(P21, full_matrices=True)
        r = int(np.sum(sv > RANGE_RTOL * max(sv[0], 1e-300))) if sv.size else 0
        Vo = Vh[r:].conj().T
        if Vo.shape[1]:
            vals.append(norm2(P11 @ Vo))
    return max(vals)


def _robust_gain(data, Q: np.ndarray, w: float) -> float:
    """:func:`_projected_gain` in the original state basis and in the basis ``x = Q x'`` (Q orthogonal; the value is
    basis-independent in exact arithmetic), lowered by FREQ_SPREAD times their difference; 0 where ``jωI − A`` is
    ill-conditioned (near a lightly damped pole the projection cancels huge terms and is not trustworthy)."""
    A, B1, B2, C1, C2, D11, D12, D21 = data
    n = A.shape[0]
    if n and np.linalg.cond(1j * w * np.eye(n) - A) > FREQ_MAX_COND:
        return 0.0
    v1 = _projected_gain(*data, w)
    if not n:
        return v1
    v2 = _projected_gain(Q.T @ A @ Q, Q.T @ B1, Q.T @ B2, C1 @ Q, C2 @ Q, D11, D12, D21, w)
    return max(0.0, min(v1, v2) - FREQ_SPREAD * abs(v1 - v2))


def frequency_bound(P: Any, nmeas: int, ncon: int, *, points: int = 400) -> tuple[float, float]:
    """The frequency-wise (Parrott) lower bound ``sup_ω max(‖(I − Π12)P11(jω)‖, ‖P11(jω)(I − Π21)‖) ≤ γ_opt``.

    For any controller, ``T_zw(jω) = P11 + P12 M P21`` for some matrix M, and ``(I − Π12) P12 = 0``, so
    ``‖T_zw(jω)‖ ≥ ‖(I − Π12(jω)) P11(jω)‖`` (and the same on the right): every frequency gives a valid bound,
    regular or singular problem alike.  Evaluated on a logarithmic grid spanning the plant's poles and refined
    around the best point.  Each value is computed in two state bases and lowered by :data:`FREQ_SPREAD` times
    their difference; frequencies where ``cond(jωI − A) > FREQ_MAX_COND`` are skipped; the result is lowered by
    :data:`FREQ_SAFETY` for the remaining rounding.

    Returns
    -------
    (bound, frequency)
    """
    return _frequency_bound(_split(P, nmeas, ncon), points)


def _frequency_bound(data: tuple, points: int = 400) -> tuple[float, float]:
    """:func:`frequency_bound` of the blocks ``(A, B1, B2, C1, C2, D11, D12, D21)``."""
    A = data[0]
    n = A.shape[0]
    Q = _rotations(n, 1, 1)[0]
    ws = np.r_[0.0, log_span(np.abs(np.linalg.eigvals(A)) if n else [], 3.0, points)]
    vals = np.array([_robust_gain(data, Q, w) for w in ws])
    k = int(np.argmax(vals))
    best, wbest = float(vals[k]), float(ws[k])
    if 0 < k < len(ws) - 1:
        import scipy.optimize

        r = scipy.optimize.minimize_scalar(lambda lw: -_robust_gain(data, Q, 10.0 ** lw),
                                           bounds=(np.log10(max(ws[k - 1], ws[1])), np.log10(ws[k + 1])),
                                           method="bounded", options={"xatol": 1e-10})
        if -r.fun > best:
            best, wbest = float(-r.fun), float(10.0 ** r.x)
    return best * (1 - FREQ_SAFETY), wbest


def frequency_bound_at(P: Any, nmeas: int, ncon: int, frequencies: Any) -> tuple[float, float]:
    """The frequency-wise bound of :func:`frequency_bound` evaluated only at the given frequencies (rad/s) and at
    ω = 0: still a valid lower bound on γ_opt (a supremum is at least each of its values), and cheap when the
    frequency that sets the optimum is known (e.g. the peak frequency of a near-optimal closed loop).

    Returns
    -------
    (bound, frequency)
    """
    return _FrequencyPoints(_split(P, nmeas, ncon), frequencies).evaluate_all()


class _FrequencyPoints:
    """The frequency-wise bound at ω = 0 and at given frequencies, evaluated one frequency at a time and only as
    far as a question needs: :meth:`exceeds` stops at the first frequency whose value is above its argument.
    :attr:`value` (at :attr:`frequency`) is the largest value computed so far, a valid lower bound on γ_opt at
    every stage (−∞ before any)."""

    def __init__(self, data: tuple, frequencies: Any) -> None:
        self._data = data
        self._Q: np.ndarray | None = None       # the second state basis, drawn at the first evaluation
        given = [] if frequencies is None else np.atleast_1d(frequencies)
        self._pending = [0.0] + [float(w) for w in given if np.isfinite(w) and w > 0]
        self.value, self.frequency = -np.inf, float("nan")

    def exceeds(self, x: float) -> bool:
        """Whether the bound is above ``x``, computing further frequencies only while it is not."""
        while self.value <= x and self._pending:
            w = self._pending.pop(0)
            if self._Q is None:
                self._Q = _rotations(self._data[0].shape[0], 1, 1)[0]
            v = _robust_gain(self._data, self._Q, w) * (1 - FREQ_SAFETY)
            if v > self.value:
                self.value, self.frequency = float(v), w
        return self.value > x

    def evaluate_all(self) -> tuple[float, float]:
        """The bound over all the frequencies: ``(value, frequency)``."""
        self.exceeds(np.inf)
        return self.value, self.frequency


def riccati_conditions(P: Any, nmeas: int, ncon: int, gamma: float, *, preconditioned: bool = False) -> dict:
    """Verdict of the Glover–Doyle conditions (i)–(iv) at ``gamma`` (module docstring).

    Parameters
    ----------
    P : control.StateSpace
        Regular generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Numbers of measurements and controls.
    gamma : float
        The level tested.
    preconditioned : bool, optional
        Decide them in the LQR state basis, as :func:`gamma_lower_bound` does first (stiff plants: the
        Hamiltonians' invariant subspaces are better conditioned there); the plant's own basis when that basis
        does not exist.  Default False: the plant's own basis.

    Returns
    -------
    dict
        ``verdict`` — ``"fail"`` (no controller achieves ``‖·‖∞ < γ``: decided with margins), ``"pass"`` (the
        conditions hold: γ > γ_opt) or ``"undecided"`` — with ``reason`` and the margins computed.

    Raises
    ------
    RankConditionError
        D12 or D21 rank deficient (the conditions are then not necessary).

    Examples
    --------
    >>> import control as ct
    >>> import hinf_lmi
    >>> gp = hinf_lmi.generalized_plant(ct.tf([1], [1, 1]), 0.5, 0.5)
    >>> riccati_conditions(gp.P, gp.nmeas, gp.ncon, 0.1)["verdict"], riccati_conditions(gp.P, 1, 1, 10)["verdict"]
    ('fail', 'pass')
    """
    return riccati_decider(P, nmeas, ncon, preconditioned=preconditioned)(gamma)


def riccati_decider(P: Any, nmeas: int, ncon: int, *, preconditioned: bool = False) -> Callable[[float], dict]:
    """:func:`riccati_conditions` as a function of γ alone: the plant is split, preconditioned and normalised once,
    for a search that decides the conditions at many γ.

    Raises
    ------
    RankConditionError
        D12 or D21 rank deficient.

    Examples
    --------
    >>> import control as ct
    >>> import hinf_lmi
    >>> gp = hinf_lmi.generalized_plant(ct.tf([1], [1, 1]), 0.5, 0.5)
    >>> decide = riccati_decider(gp.P, gp.nmeas, gp.ncon, preconditioned=True)
    >>> decide(0.1)["verdict"], decide(10)["verdict"]
    ('fail', 'pass')
    """
    raw = _split(P, nmeas, ncon)
    pre = _preconditioned(raw) if preconditioned else None
    data = _normalise(*(raw if pre is None else pre))
    dbound = _feedthrough_bound(data[5], data[6].shape[1], data[7].shape[0])
    return lambda gamma: _conditions(*data, float(gamma), dbound)


def _conditions(A, B1, B2, C1, C2, D11, D12, D21, g: float, dbound: float | None = None,
                w_floor: float = W_FLOOR) -> dict:
    """The verdict of conditions (i)–(iv) at ``g`` for the normalised blocks; ``dbound`` is condition (i)'s bound
    when the caller has it; ``w_floor`` the noise floor of the ``X1ᵀX2`` tests."""
    nu, ny = D12.shape[1], D21.shape[0]
    nw, nz = B1.shape[1], C1.shape[0]
    if dbound is None:
        dbound = _feedthrough_bound(D11, nu, ny)
    out: dict = {"gamma": g, "feedthrough_bound": dbound}
    if g <= dbound * (1 + 1e-12):
        out.update(verdict="fail" if g < dbound * (1 - 1e-9) else "undecided",
                   reason=f"γ ≤ feedthrough bound {dbound:.10g} (condition (i))")
        return out
    B = np.hstack([B1, B2])
    rx = _riccati(*hinf_hamiltonian(A, B, C1, np.hstack([D11, D12]), nw, g), w_floor=w_floor)
    out["X"] = {k: v for k, v in rx.items() if k != "X"}
    if rx["verdict"] == "fail":
        out.update(verdict="fail", reason="(ii) " + rx["reason"], clear=rx.get("clear", False))
        return out
    C = np.vstack([C1, C2])
    ry = _riccati(*hinf_hamiltonian(A.T, C.T, B1.T, np.vstack([D11, D21]).T, nz, g), w_floor=w_floor)
    out["Y"] = {k: v for k, v in ry.items() if k != "X"}
    if ry["verdict"] == "fail":
        out.update(verdict="fail", reason="(iii) " + ry["reason"], clear=ry.get("clear", False))
        return out
    if rx["verdict"] != "pass" or ry["verdict"] != "pass":
        out.update(verdict="undecided", reason="; ".join(r.get("reason", "") for r in (rx, ry) if "reason" in r))
        return out
    X, Y, dX, dY = rx["X"], ry["X"], rx["dX"], ry["dX"]
    rho = float(np.max(np.abs(np.linalg.eigvals(X @ Y)))) if X.size else 0.0
    err = MARGIN_FACTOR * (np.linalg.norm(X, 2) * dY + np.linalg.norm(Y, 2) * dX + dX * dY) if X.size else 0.0
    out.update(rho=rho, rho_error=float(err))
    if rho - g * g > err:
        out.update(verdict="fail", reason=f"(iv) ρ(X∞Y∞) = {rho:.10g} ≥ γ² = {g * g:.10g} (error bound {err:.2e})")
    elif g * g - rho > err:
        out.update(verdict="pass", reason="all conditions hold")
    else:
        out.update(verdict="undecided", reason=f"(iv) |ρ(X∞Y∞) − γ²| = {abs(rho - g * g):.2e} within error {err:.2e}")
    return out


def gamma_lower_bound(P: Any, nmeas: int, ncon: int, gamma_opt: float, *,
                      frequency: bool | None = None, frequencies: Any = None,
                      achieved: float | None = None, basis: Any = None, extra_bases: Any = ()) -> LowerBound:
    """A lower bound on the optimal γ of ``P``, just below the given (claimed optimal) ``gamma_opt``.

    Parameters
    ----------
    P : control.StateSpace
        Regular generalized plant (``D12`` full column rank, ``D21`` full row rank), inputs ``[w; u]``,
        outputs ``[z; y]``.
    nmeas, ncon : int
        Numbers of measurements and controls.
    gamma_opt : float
        The γ claimed optimal (e.g. ``hinf_lmi.hinfsyn(...).gamma_opt``); only used as the starting point.
    frequency : bool or None
        True: always compute the full frequency-wise bound; False: never; None (default): only when the cheaper
        bounds leave a relative gap above :data:`FAST_GAP`.
    frequencies : array_like, optional
        Frequencies (rad/s) at which to try the frequency-wise bound first (:func:`frequency_bound_at`), e.g. the
        peak frequency of a near-optimal closed loop: when it is within :data:`FAST_GAP` of ``gamma_opt`` nothing
        else is computed.
    achieved : float, optional
        The closed-loop norm a verified controller achieves (so ``γ_opt ≤ achieved``).  The Riccati conditions
        must then not fail at :data:`ACHIEVED_FACTORS` × ``achieved``; where they are decided to fail there, their
        verdicts on this plant are refuted (the error estimates do not cover its rounding errors, e.g. near-axis
        poles that make X∞ huge) and the Riccati bound is not used (``details["riccati_refuted"]``).  Where no
        other bound then closes the gap, the verdicts are decided once more with the noise floor those failures
        measured (``details["riccati_noise_floor"]``; see the module notes).
    basis : array_like, optional
        An invertible ``n × n`` state basis ``T`` (``x = T x̃``) to precondition the plant in, instead of the LQR
        basis computed here (:func:`_preconditioned`): e.g. the one a synthesis method already computed for the
        same plant.  γ_opt is invariant under a state similarity, so any invertible T gives a valid bound; T only
        decides how well conditioned the Hamiltonians are.
    extra_bases : sequence of array_like, optional
        Further state bases, tried in order (only the Riccati conditions, in that basis) while the bound leaves a
        relative gap above :data:`FAST_GAP`; the largest bound is returned.  E.g. the bases balanced on candidate
        LMI solutions of the plant: near a regular plant's optimum X∞ or Y∞ may be nearly singular in the LQR basis,
        and the coupling test (iv) then stays undecided far below the optimum.

    Returns
    -------
    LowerBound
        The largest of ``gamma_opt · (1 − ε)`` for the smallest ε of :data:`EPSILONS` at which the Riccati
        conditions fail with margins (and still fail at the :data:`CONFIRM` points below), the frequency-wise
        bound and the feedthrough bound.
        ``details["hint_passes"]`` is True when the conditions *hold* just below ``gamma_opt`` (it was not optimal).

    Raises
    ------
    InputError
        Bad arguments.

    Notes
    -----
    For a singular problem (rank-deficient ``D12`` or ``D21``) the Riccati conditions together are not necessary:
    the frequency-wise bound is used, and the full-information (``D12`` of full rank) or full-control (``D21`` of
    full rank) condition, whose failures still bound γ_opt (``method`` ``"riccati-full-information"`` /
    ``"riccati-full-control"``).  While a gap above :data:`FAST_GAP` is left, on plants of at most
    :data:`DUAL_MAX_STATES` states, the dual bound of the projected LMIs is tried as well (``method``
    ``"lmi-dual"``); it is not used where it lies above ``gamma_opt`` by more than :data:`DUAL_HINT_RTOL`.

    Examples
    --------
    >>> import control as ct
    >>> import hinf_lmi
    >>> gp = hinf_lmi.generalized_plant(ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), 0.1,
    ...                                 ct.tf([2.522], [1, 0.23]))
    >>> lb = gamma_lower_bound(gp.P, gp.nmeas, gp.ncon, 4.9748323)
    >>> round(lb.gamma_lower, 5), lb.details["epsilon"] <= 1e-6
    (4.97483, True)
    """
    t0 = time.perf_counter()
    if isinstance(gamma_opt, bool) or not isinstance(gamma_opt, (int, float, np.integer, np.floating)) or not (
            np.isfinite(gamma_opt) and gamma_opt > 0):
        raise InputError(f"gamma_opt must be a finite positive number, got {gamma_opt!r}")
    if achieved is not None and not (isinstance(achieved, (int, float, np.integer, np.floating))
                                     and not isinstance(achieved, bool) and achieved > 0):
        raise InputError(f"achieved must be a positive number (a verified closed-loop norm), got {achieved!r}")
    g0 = float(gamma_opt)
    ach = None if achieved is None or not np.isfinite(achieved) else float(achieved)
    raw = _split(P, nmeas, ncon)
    extra = [_basis(T, raw[0].shape[0]) for T in extra_bases]
    pre = _preconditioned(raw, _basis(basis, raw[0].shape[0]))
    if pre is not None:
        best = first = _lower_bound(pre, nmeas, ncon, g0, frequency, frequencies, t0, ach)
        if best.gamma_lower >= g0 * (1 - FAST_GAP):
            return best
        second = _lower_bound(raw, nmeas, ncon, g0, frequency, frequencies, t0, ach)
        best = best if best.gamma_lower >= second.gamma_lower else second
    else:
        best = first = _lower_bound(raw, nmeas, ncon, g0, frequency, frequencies, t0, ach)
    if best.gamma_lower < g0 * (1 - FAST_GAP):
        best = _with_interpolation(best, P, nmeas, ncon, g0, t0, samples=False)
    for T in extra:
        if best.gamma_lower >= g0 * (1 - FAST_GAP):
            break
        data = _preconditioned(raw, T)
        if data is None:
            continue
        other = _lower_bound(data, nmeas, ncon, g0, False, None, t0, ach, monotone_all=True)
        if other.gamma_lower > best.gamma_lower:
            best = other
    if best.gamma_lower < g0 * (1 - FAST_GAP):
        T = _riccati_balanced_basis(raw, g0)
        data = None if T is None else _preconditioned(raw, T)
        if data is not None:
            other = _lower_bound(data, nmeas, ncon, g0, False, None, t0, ach, monotone_all=True)
            if other.gamma_lower > best.gamma_lower:
                best = replace(other, details={**other.details, "basis": "X∞/Y∞-balanced"})
    if best.gamma_lower < g0 * (1 - FAST_GAP) and first.details.get("riccati_refuted"):
        # the first basis's verdicts failed above the achieved norm: again with the noise floor they measured
        other = _lower_bound(pre if pre is not None else raw, nmeas, ncon, g0, frequency, frequencies, t0, ach,
                             noise_floor=True)
        if other.gamma_lower > best.gamma_lower:
            best = other
    if best.gamma_lower < g0 * (1 - FAST_GAP) and raw[0].shape[0] <= DUAL_MAX_STATES:
        best = _with_dual(best, raw, g0, t0)
    if best.gamma_lower < g0 * (1 - FAST_GAP):
        best = _with_interpolation(best, P, nmeas, ncon, g0, t0, samples=True)
    return best


def _with_interpolation(best: LowerBound, P: Any, nmeas: int, ncon: int, g0: float, t0: float, *,
                        samples: bool) -> LowerBound:
    """``best``, or the interpolation bound (:mod:`hinf_lmi.interpolation_bound`, with its sampled points or with
    the zeros alone) where it is larger and not above ``g0`` by more than :data:`DUAL_HINT_RTOL`
    (``details["interpolation_unused"]`` then says so).  A failure of its linear algebra leaves ``best`` as it is
    (``details["interpolation_error"]``): the other bounds do not depend on it."""
    try:
        ib = interpolation_bound(P, nmeas, ncon, samples=samples)
    except (np.linalg.LinAlgError, ValueError) as exc:
        return replace(best, details={**best.details, "interpolation_error": f"{type(exc).__name__}: {exc}"})
    pts = ", ".join(f"{p:.6g}" for p in ib.points[:4]) + (", …" if len(ib.points) > 4 else "")
    where = f"{ib.kind} at s = {pts}"
    details = {**best.details, "interpolation_bound": ib.gamma_lower, "interpolation": where}
    value, method = best.gamma_lower, best.method
    if ib.gamma_lower > g0 * (1 + DUAL_HINT_RTOL):
        details["interpolation_unused"] = (f"the interpolation bound {ib.gamma_lower:.10g} ({where}) lies above "
                                           f"γ_hint = {g0:.10g}")
    elif ib.gamma_lower > value:
        value, method = min(ib.gamma_lower, g0), "interpolation"
        details.update(epsilon=(g0 - value) / g0, reason=f"interpolation constraints of internal stability ({where})")
    details["time"] = time.perf_counter() - t0
    return LowerBound(gamma_lower=float(value), method=method, details=details)


def _riccati_balanced_basis(raw: tuple, g0: float) -> np.ndarray | None:
    """A state basis T (``x = T x̃``) with ``TᵀX∞T = T⁻¹Y∞T⁻ᵀ`` diagonal, or None.

    X∞ is solved in the control LQR basis and Y∞ in the filter's (the LQR basis of the transposed plant), each
    where its Hamiltonian is best conditioned, at ``g0·(1 + a)`` for the first a of :data:`BALANCE_ABOVE` at which
    both exist (above the optimum they do); both are mapped to the plant's basis, regularised by
    :data:`BALANCE_REG` and balanced.  In that basis neither is large where the other is small, so the error bound
    of the coupling test ρ(X∞Y∞) < γ² is small.  Any invertible T gives a valid bound: T only conditions the test.
    None for a singular plant, where X∞ or Y∞ does not exist, or when T's condition number exceeds
    :data:`BALANCE_MAX_COND`."""
    A, B1, B2, C1, C2, D11, D12, D21 = raw
    n = A.shape[0]
    if not n:
        return None
    Tx = lqr_coordinates(A, B2, C1, D12)
    Ty = np.linalg.inv(lqr_coordinates(A.T, C2.T, B1.T, D21.T)).T
    x_side, y_side = _preconditioned(raw, Tx), _preconditioned(raw, Ty)
    if x_side is None or y_side is None:
        return None
    x_side, y_side = _normalise_side(*x_side, "x"), _normalise_side(*y_side, "y")
    if x_side is None or y_side is None:
        return None
    for a in BALANCE_ABOVE:
        g = g0 * (1 + a)
        rx, ry = _one_side(x_side, g, "x", keep=True), _one_side(y_side, g, "y", keep=True)
        if "X" in rx and "X" in ry and rx["verdict"] == ry["verdict"] == "pass":
            break
    else:
        return None
    Txi = np.linalg.inv(Tx)
    X = Txi.T @ rx["X"] @ Txi
    Y = Ty @ ry["X"] @ Ty.T
    try:
        wx, wy = np.linalg.eigvalsh(sym(X))[-1], np.linalg.eigvalsh(sym(Y))[-1]
        if not (wx > 0 and wy > 0):
            return None
        L = np.linalg.cholesky(sym(Y) + BALANCE_REG * wy * np.eye(n))
        w, U = np.linalg.eigh(sym(L.T @ (sym(X) + BALANCE_REG * wx * np.eye(n)) @ L))
    except np.linalg.LinAlgError:
        return None
    if not (w[0] > 0 and np.isfinite(w).all()):
        return None
    T = L @ U / np.sqrt(np.sqrt(w))[None, :]
    return T if np.linalg.cond(T) <= BALANCE_MAX_COND else None


def _dual_bases(raw: tuple) -> Iterator[tuple[str, tuple]]:
    """The coordinates of the dual bound and the plant blocks in them, computed as they are asked for: the plant's
    own, then the state bases of :data:`DUAL_BASES` — the regularised control LQR basis and the filter's (the LQR
    basis of the transposed plant, mapped back) — where they exist, then the plant's frequency-scaled by
    :func:`_dual_frequency` where that scale is far from 1."""
    A, B1, B2, C1, C2, D11, D12, D21 = raw
    yield "plant", raw
    for name in DUAL_BASES:
        if name == "lqr":
            T = regularised_lqr_basis(A, B2, C1, D12, *_dual_regularisation(B2, C1, D12))
        else:
            T = regularised_lqr_basis(A.T, C2.T, B1.T, D21.T, *_dual_regularisation(C2.T, B1.T, D21.T))
            T = None if T is None else np.linalg.inv(T).T
        if T is not None and np.isfinite(T).all() and np.linalg.cond(T) <= DUAL_BASIS_MAX_COND:
            Ti = np.linalg.inv(T)
            yield name, (Ti @ A @ T, Ti @ B1, Ti @ B2, C1 @ T, C2 @ T, D11, D12, D21)
    w0 = _dual_frequency(A)
    if abs(np.log10(w0)) >= DUAL_FREQUENCY_MIN_DECADES:
        r = np.sqrt(w0)
        yield f"frequency-scaled by {w0:.3g}", (A / w0, B1 / r, B2 / r, C1 / r, C2 / r, D11, D12, D21)


def _dual_frequency(A: np.ndarray) -> float:
    """The frequency scale ω0 of the dual bound's last coordinates, ``s → ω0 s`` (``A/ω0``, ``B/√ω0``, ``C/√ω0``:
    the transfer functions become ``P(ω0 s)``, whose H∞ problem has the same γ_opt): the geometric mean of the
    nonzero moduli of A's eigenvalues, 1 where there are none."""
    ev = np.abs(np.linalg.eigvals(A)) if A.size else np.zeros(0)
    ev = ev[ev > np.finfo(float).tiny]
    return float(np.exp(np.mean(np.log(ev)))) if ev.size else 1.0


def _dual_regularisation(B2: np.ndarray, C1: np.ndarray, D12: np.ndarray) -> tuple[float, float]:
    """(q_reg, r_reg) of :func:`hinf_lmi._linalg.regularised_lqr_basis`: :data:`DUAL_LQR_REG` times the mean
    diagonal of C1ᵀC1, and of D12ᵀD12 (with a floor from ‖B2‖² where D12 vanishes: a cheap-control LQR)."""
    n, nu = C1.shape[1], D12.shape[1]
    tiny = np.finfo(float).tiny
    q = max(float(np.trace(C1.T @ C1)) / max(n, 1), tiny)
    r = max(float(np.trace(D12.T @ D12)) / max(nu, 1), 1e-6 * float(np.linalg.norm(B2)) ** 2, tiny)
    return DUAL_LQR_REG * q, DUAL_LQR_REG * r


def _with_dual(best: LowerBound, raw: tuple, g0: float, t0: float) -> LowerBound:
    """``best``, or the dual bound of the plant blocks where it is larger (and not above ``g0``): in the plant's
    basis, then, while the gap stays above :data:`FAST_GAP` and within :data:`DUAL_BASES_BUDGET`, in the bases of
    :func:`_dual_bases` (the multipliers' certificate is checked in each basis; γ_opt does not depend on it)."""
    value, method = best.gamma_lower, best.method
    details = dict(best.details)
    tried: list = []
    for name, blocks in _dual_bases(raw):
        dual = dual_lower_bound(*blocks)
        gd = dual.gamma_lower
        tried.append({"basis": name, "bound": gd, "time": dual.details.get("time")})
        if len(tried) == 1:
            details.update(dual_bound=gd, dual=dual.details)
        if gd > g0 * (1 + DUAL_HINT_RTOL):
            details.setdefault("dual_unused", f"the dual bound {gd:.10g} ({name} basis) lies above γ_hint = "
                                              f"{g0:.10g}")
        elif gd > value:
            value, method = min(gd, g0), "lmi-dual"   # within the hint's rounding above it: the hint is the bound
            details.update(epsilon=(g0 - value) / g0, dual_basis=name,
                           reason=f"certified multipliers of the projected LMIs ({dual.details.get('which', '')}; "
                                  f"{name} basis)")
        if value >= g0 * (1 - FAST_GAP) or time.perf_counter() - t0 > DUAL_BASES_BUDGET:
            break                 # the next basis is not computed
    details["dual_bases"] = tried
    details["time"] = time.perf_counter() - t0
    return LowerBound(gamma_lower=float(value), method=method, details=details)


def _subspace_failure(data: tuple, g: float, w_floor: float = W_FLOOR, measure: bool = False) -> float | None:
    """How far below zero λ_min(X1ᵀX2) is where condition (i), or the ``X1ᵀX2`` test of (ii) or (iii), is decided to
    fail at ``g`` (the verdicts of :func:`_conditions` that come before the Riccati solutions are formed): the
    largest such magnitude over the sides (with ``measure``; else the first side's that fails), ``inf`` for a
    failure of condition (i); None when none fails."""
    worst = None
    for side in ("x", "y"):
        r = _one_side(data, g, side, subspace_only=True, w_floor=w_floor)
        if r["verdict"] == "fail":
            size = -float(r["x1tx2_min_eig"]) if "x1tx2_min_eig" in r else np.inf
            worst = size if worst is None else max(worst, size)
            if not measure:
                break
    return worst


def _refuted(data: tuple, achieved: float | None, w_floor: float = W_FLOOR,
             measure: bool = False) -> tuple[float, float] | None:
    """The first γ of :data:`ACHIEVED_FACTORS` × ``achieved`` (γ > a norm a verified controller achieves, hence
    feasible) at which condition (i) or the stable-subspace test of (ii)/(iii) is decided to fail, with the
    |λ_min(X1ᵀX2)| of that failure (``inf`` if (i) failed); None when none fails.  With ``measure`` every point and
    side is tested and the largest such |λ_min| returned."""
    if achieved is None:
        return None
    first, noise = None, 0.0
    for f in ACHIEVED_FACTORS:
        size = _subspace_failure(data, achieved * f, w_floor, measure)
        if size is not None:
            first = achieved * f if first is None else first
            noise = max(noise, size)
            if not measure:
                break
    return None if first is None else (first, noise)


def _noise_floor(data: tuple, achieved: float | None) -> tuple[float, float | None, float | None]:
    """``(w_floor, g_bad, measured)``: the noise floor of the ``X1ᵀX2`` tests on this plant, and where the Riccati
    verdicts are refuted.

    Failures decided at provably feasible γ (:func:`_refuted`) measure the rounding noise of λ_min(X1ᵀX2) on this
    plant.  The floor is then raised to :data:`NOISE_FACTOR` times that noise, and kept if no failure is decided at
    those γ with it; otherwise (or when condition (i) failed there) ``g_bad`` is where they still fail and the
    Riccati verdicts are not used.  ``measured`` is the noise that raised the floor (None when none did)."""
    first = _refuted(data, achieved, measure=True)
    if first is None:
        return W_FLOOR, None, None
    g_bad, noise = first
    if not np.isfinite(noise):
        return W_FLOOR, g_bad, None
    floor = max(W_FLOOR, NOISE_FACTOR * noise)
    again = _refuted(data, achieved, floor)
    return (floor, None, noise) if again is None else (W_FLOOR, again[0], None)


def _lower_bound(raw: tuple, nmeas: int, ncon: int, g0: float, frequency: bool | None, frequencies: Any,
                 t0: float, achieved: float | None = None, monotone_all: bool = False,
                 noise_floor: bool = False) -> LowerBound:
    """:func:`gamma_lower_bound` of the plant blocks ``raw = (A, B1, B2, C1, C2, D11, D12, D21)``; ``monotone_all``
    checks every Riccati failure against "pass" verdicts below it (:data:`MONOTONE`), clear ones too: in the further
    bases, whose verdicts the first ones have not confirmed.  With ``noise_floor``, Riccati verdicts that fail above
    ``achieved`` raise the floor of the ``X1ᵀX2`` tests (:func:`_noise_floor`) instead of refuting all of them."""
    try:
        data = _normalise(*raw)
    except RankConditionError:   # singular problem: only the bounds that hold for any plant
        data = None
    w_floor, g_bad, noise = W_FLOOR, None, None
    if data is not None and noise_floor:
        w_floor, g_bad, noise = _noise_floor(data, achieved)
    elif data is not None:
        refuted = _refuted(data, achieved)
        g_bad = None if refuted is None else refuted[0]
    if g_bad is not None:
        # the Riccati verdicts on this plant are not trusted: only the bounds that hold for any plant
        data = None
    fb, wf = (-np.inf, float("nan"))
    g, r, tests, hint_passes = -np.inf, {"reason": "singular problem (D12 or D21 rank deficient): Riccati "
                                                  "conditions not necessary"}, [], False
    if g_bad is not None:
        r = {"reason": f"Riccati conditions refuted on this plant: decided to fail at γ = {g_bad:.10g}, above the "
                       f"norm {achieved:.10g} a verified controller achieves"}
    cache: dict = {}
    points = None if frequency else _FrequencyPoints(raw, frequencies)
    if data is not None and not frequency:
        # the cheapest decisive test first: a Riccati failure just below γ_hint, confirmed below it by the Riccati
        # test or by the frequency-wise bound at ω = 0 (and the given frequencies, only as far as needed)
        g, r, tests, hint_passes = _riccati_bound(data, g0, points.exceeds, cache, EPSILONS[:QUICK_EPSILONS],
                                                  monotone_all, w_floor)
        if g >= g0 * (1 - FAST_GAP):
            return _result(g, r, tests, hint_passes, points.value, points.frequency, data, ncon, nmeas, g0, t0,
                           g_bad is not None, w_floor if noise is not None else None)
    if points is not None:
        fb, wf = points.evaluate_all() if frequencies is not None else (points.value, points.frequency)
    if frequency or (data is None and not fb >= g0 * (1 - FAST_GAP)):
        fb, wf = _frequency_bound(raw)
    if data is None and g_bad is None and not fb >= g0 * (1 - FAST_GAP):
        # singular problem: the Riccati condition of the side whose D12 / D21 has full rank still applies
        g, r = _one_sided_bound(raw, g0, fb)
    if data is not None and (frequency or not fb >= g0 * (1 - FAST_GAP)):
        # all of EPSILONS (the first ones from the cache), with the frequency-wise bound sparing the confirmations
        # below it
        g, r, tests, hint_passes = _riccati_bound(data, g0, _below(fb), cache, monotone_all=monotone_all,
                                                  w_floor=w_floor)
    if frequency is None and data is not None and not max(g, fb) >= g0 * (1 - FAST_GAP):
        # neither the given frequencies nor the Riccati conditions bound γ_opt closely: the full frequency-wise
        # bound, and the Riccati conditions confirmed against it
        fb, wf = _frequency_bound(raw)
        g2, r2, tests2, hint2 = _riccati_bound(data, g0, _below(fb), cache, monotone_all=monotone_all,
                                               w_floor=w_floor)
        if g2 > g:
            g, r, tests, hint_passes = g2, r2, tests2, hint2
    return _result(g, r, tests, hint_passes, fb, wf, data, ncon, nmeas, g0, t0, g_bad is not None,
                   w_floor if noise is not None else None)


def _result(g: float, r: dict, tests: list, hint_passes: bool, fb: float, wf: float, data: tuple | None,
            ncon: int, nmeas: int, g0: float, t0: float, refuted: bool = False,
            noise_floor: float | None = None) -> LowerBound:
    """The :class:`LowerBound` from the Riccati bound ``g``, the frequency-wise bound ``fb`` (at ``wf``) and the
    feedthrough bound."""
    # condition (i) needs the rotated D11 of a regular problem (the frequency-wise bound covers ω = ∞ otherwise)
    dbound = _feedthrough_bound(data[5], ncon, nmeas) if data is not None else -np.inf
    riccati = r.get("method", "riccati-conditions")
    cands = {riccati: g, "frequency-wise": fb, "feedthrough": dbound}
    method = max(cands, key=cands.get)
    glow = cands[method]
    return LowerBound(gamma_lower=float(glow), method=method,
                      details={"epsilon": (g0 - glow) / g0, "reason": r["reason"] if method == riccati
                               else f"frequency-wise bound at ω = {wf:.6g}" if method == "frequency-wise"
                               else "feedthrough (condition (i))", "riccati_bound": g, "frequency_bound": fb,
                               "frequency": wf, "feedthrough_bound": dbound, "hint_passes": hint_passes,
                               "tests": tests, "riccati_refuted": refuted, "riccati_noise_floor": noise_floor,
                               "time": time.perf_counter() - t0})


def _basis(basis: Any, n: int) -> np.ndarray | None:
    """The checked ``basis`` argument of :func:`gamma_lower_bound` (None when not given)."""
    if basis is None:
        return None
    T = np.asarray(basis, dtype=float)
    if T.shape != (n, n) or not np.isfinite(T).all():
        raise InputError(f"basis must be a finite {n}×{n} matrix (a state basis of P), got shape {T.shape}")
    return T


def _preconditioned(raw: tuple, T: np.ndarray | None = None) -> tuple | None:
    """The plant blocks in state coordinates where the H2 (LQR) cost-to-go matrix is the identity (γ_opt is
    invariant under a state similarity): on stiff plants (poles over six decades) the Hamiltonians' stable
    invariant subspaces are then well conditioned enough for the Riccati conditions to be decided.  ``T``, when
    given, is used instead of the LQR basis.  None when the coordinates do not exist (singular D12, no
    stabilising LQR solution, or a singular ``T``)."""
    A, B1, B2, C1, C2, D11, D12, D21 = raw
    s = np.linalg.svd(D12, compute_uv=False)
    if not A.shape[0] or not s.size or s[-1] <= RANK_RTOL * max(1.0, s[0]):
        return None
    if T is None:
        T = lqr_coordinates(A, B2, C1, D12)
    try:
        Ti = np.linalg.inv(T)
    except np.linalg.LinAlgError:
        return None
    return (Ti @ A @ T, Ti @ B1, Ti @ B2, C1 @ T, C2 @ T, D11, D12, D21)


def _below(fb: float) -> Any:
    """The test "x is below the frequency-wise bound ``fb``" used by :func:`_riccati_bound`."""
    return lambda x: fb > x


def _riccati_bound(data: tuple, g0: float, below: Any, cache: dict,
                   epsilons: tuple = EPSILONS, monotone_all: bool = False,
                   w_floor: float = W_FLOOR) -> tuple[float, dict, list, bool]:
    """The largest ``γ_opt·(1 − ε)``, ε in ``epsilons``, at which the Riccati conditions are decided to fail
    and the failure is confirmed at each :data:`CONFIRM` point below it, by a decided failure there or by
    ``below(γ)`` (γ below a frequency-wise bound), whichever is cheaper first (:data:`CONFIRM_BY_FREQUENCY`).
    ``cache`` keeps the verdicts by γ (they are deterministic) for a second pass with another ``below``.  A failure
    of (ii) or (iii) that is not clear, or any with ``monotone_all``, is also refuted by a "pass" at the
    :data:`MONOTONE` points below it (of its own condition, for (ii) and (iii)).  ``w_floor`` is the noise floor of
    the ``X1ᵀX2`` tests (``cache`` holds verdicts for one floor)."""

    if "feedthrough" not in cache:
        cache["feedthrough"] = _feedthrough_bound(data[5], data[6].shape[1], data[7].shape[0])

    def conditions(g: float) -> dict:
        if g not in cache:
            cache[g] = _conditions(*data, g, cache["feedthrough"], w_floor)
        return cache[g]

    def confirmed_at(g: float, c: float) -> bool:
        x = g * (1 - c)
        if c >= CONFIRM_BY_FREQUENCY:
            return below(x) or conditions(x)["verdict"] == "fail"
        return conditions(x)["verdict"] == "fail" or below(x)

    def passes_below(r: dict, x: float) -> bool:
        # a failure of (ii) or (iii) alone is refuted by that condition alone holding below it (each holds on an
        # interval (γ_X, ∞), (γ_Y, ∞)); one of (iv) by all of them holding
        reason = r.get("reason", "")
        for tag, side, key in (("(ii) ", "x", "X"), ("(iii) ", "y", "Y")):
            if reason.startswith(tag):
                # that side's verdict, from a full decision at x when one was made
                verdict = (cache[x][key] if x in cache and key in cache[x]
                           else _one_side(data, x, side, w_floor=w_floor))
                return verdict["verdict"] == "pass"
        return conditions(x)["verdict"] == "pass"

    tests = []
    hint_passes = False
    for k, eps in enumerate(epsilons):
        g = g0 * (1 - eps)
        r = conditions(g)
        tests.append({"epsilon": eps, "verdict": r["verdict"], "reason": r.get("reason", "")})
        if k == 0 and r["verdict"] == "pass":
            hint_passes = True
        if r["verdict"] != "fail":
            continue
        # a failure decided by the first-order error bound with a wide margin needs no more evidence; the others
        # (decided by the empirical spread, or by a narrow margin) must persist below
        clear = bool(r.get("clear"))
        confirmed = clear or all(confirmed_at(g, c) for c in CONFIRM)
        coupling = r.get("reason", "").startswith("(iv)")
        if confirmed and (monotone_all or not (clear or coupling)):
            confirmed = not any(passes_below(r, g * (1 - c)) for c in MONOTONE)
        tests[-1]["confirmed"] = confirmed
        if confirmed:
            return g, r, tests, hint_passes
    return -np.inf, {"reason": "no Riccati failure decided below γ_hint"}, tests, hint_passes
