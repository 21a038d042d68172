"""Every threshold that more than one part of hinf-lmi relies on, named once with its reason.

The verification rules of a design (seed paper §4.4 problem ``‖[W1 S; W2 K S; W3 T]‖∞ ≤ γ``, any generalized
plant for :func:`hinf_lmi.hinfsyn`) and the decisions "on the imaginary axis", "rank deficient" and "below the
optimum" are shared by the plant builder, the assumption checks, the synthesis methods and the verification;
defining them here keeps those parts consistent.  Thresholds private to one algorithm (solver tolerances of the
LMI route, the norm routine's bisection) stay in that algorithm's module.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: A pole, zero or eigenvalue λ with ``|Re λ| ≤ IMAG_AXIS_RTOL · max(1, |λ|)`` lies on the imaginary axis: a
#: weight pole there is integral action (shifted by ``integrator_shift``), a zero there makes the H∞ problem
#: singular, and an eigenvalue of ``A − B1 D21⁻¹ C2`` there is an imaginary-axis zero of P21.
IMAG_AXIS_RTOL = 1e-9


def on_imaginary_axis(values: Any) -> np.ndarray:
    """Which of the (complex) ``values`` lie on the imaginary axis: ``|Re λ| ≤ IMAG_AXIS_RTOL · max(1, |λ|)``."""
    v = np.asarray(values)
    return np.abs(v.real) <= IMAG_AXIS_RTOL * np.maximum(1.0, np.abs(v))


def not_left_of_axis(values: Any) -> np.ndarray:
    """Which of the ``values`` lie on or right of the imaginary axis (the closed right half-plane, with the
    tolerance of :func:`on_imaginary_axis`)."""
    v = np.asarray(values)
    return v.real >= -IMAG_AXIS_RTOL * np.maximum(1.0, np.abs(v))

#: Eigenvalues with ``|Re λ| ≤ AXIS_CANDIDATE_RTOL · max(1, |λ|)`` are tested (by a rank test) for being invariant
#: zeros on the axis; the candidates are deliberately many, the rank test decides.
AXIS_CANDIDATE_RTOL = 1e-6

#: Rank decisions: singular values ``≤ RANK_RTOL · max(1, σ_max)`` count as zero.
RANK_RTOL = 1e-10

#: PBH tests (stabilizability, detectability): a smallest singular value ``≤ PBH_RTOL · max(1, σ_max)`` of
#: ``[A − λI, B]`` (or ``[A − λI; C]``) makes the mode λ uncontrollable (unobservable).
PBH_RTOL = 1e-9

#: Relative slack allowed between the achieved closed-loop norm and the γ a controller was designed for: the
#: norm routine's own accuracy (1e-10) plus rounding in forming the closed loop.
GAMMA_VERIFY_RTOL = 1e-6

#: A closed loop certified stable proves the optimum at most its norm; as an upper bound its computed norm counts
#: with the relative slack ``NORM_UPPER_RTOL + NORM_ACCURACY_FACTOR × accuracy estimate``: the norm routine's
#: certified level is within 1 + 2·1e-10 of its attained value, but the frequency response itself is only as
#: accurate as the estimate (the peak's change under unit-roundoff perturbations of A), and on stiff loops its
#: computed values scatter by several times that (6× seen; 100× as the margin).
NORM_UPPER_RTOL = 1e-9
NORM_ACCURACY_FACTOR = 100.0

#: A verified controller lowers a method's γ_opt to its own norm only when that is more than this (relative) below
#: γ_opt: where the optimum is attained and γ_opt is accurate, a controller's norm is never that far below it.
GAMMA_UPPER_MIN_RTOL = 1e-6

#: Largest relative gap ``(γ_opt − γ_lower)/γ_opt`` between γ_opt and its independent lower bound for which a design
#: counts as "ok": γ_opt is then proved within 1e-4 of the optimum.
GAMMA_GAP_MAX = 1e-4

#: A method's γ_b more than this (relative, rounding only) above the requested one (``backoff·γ_opt`` or the given
#: ``gamma``) was raised by the method: the design's status is then ``"gamma_b_raised"``, never "ok".
GAMMA_B_RAISED_RTOL = 1e-12

#: A requested γ more than this (relative) below γ_opt is infeasible; within it, it is the optimum itself up to
#: the accuracy of γ_opt.
GAMMA_BELOW_OPT_RTOL = 1e-9

#: A controller pole faster than ``FAST_POLE_FACTOR × ω_max`` is needlessly fast (ω_max: the plant's and weights'
#: bandwidth scale): such a controller cannot be implemented and signals a design at the edge of the optimum.
FAST_POLE_FACTOR = 1e3

#: Condition number of ``I − D22·DK`` above which the feedback loop counts as ill-posed.
ILL_POSED_COND = 1e12

#: Eigenvalues of a Hamiltonian matrix with ``|Re λ| ≤ HAMILTONIAN_IMAG_RTOL · |λ| + HAMILTONIAN_IMAG_ATOL`` are
#: taken as imaginary by the H∞-norm routine (level crossings of σ_max); the candidates are then refined.
HAMILTONIAN_IMAG_RTOL = 1e-6
HAMILTONIAN_IMAG_ATOL = 1e-8

__all__ = [
    "IMAG_AXIS_RTOL",
    "AXIS_CANDIDATE_RTOL",
    "RANK_RTOL",
    "PBH_RTOL",
    "GAMMA_VERIFY_RTOL",
    "NORM_UPPER_RTOL",
    "NORM_ACCURACY_FACTOR",
    "GAMMA_UPPER_MIN_RTOL",
    "GAMMA_BELOW_OPT_RTOL",
    "GAMMA_GAP_MAX",
    "FAST_POLE_FACTOR",
    "ILL_POSED_COND",
    "HAMILTONIAN_IMAG_RTOL",
    "HAMILTONIAN_IMAG_ATOL",
]
