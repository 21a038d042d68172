"""The LMI method: H∞ synthesis by linear matrix inequalities (cvxpy + Clarabel).

Method
------
The LMI characterisation is Gahinet & Apkarian, "A linear matrix inequality approach to H∞ control",
Int. J. Robust Nonlinear Control 4 (1994) 421–448, Theorem 4.3: a γ-suboptimal controller exists iff there are
``R, S > 0`` with

    N_Rᵀ [A R + R Aᵀ, R C1ᵀ, B1; C1 R, −γI, D11; B1ᵀ, D11ᵀ, −γI] N_R < 0,   N_R = ker [B2ᵀ D12ᵀ] ⊕ I,
    N_Sᵀ [Aᵀ S + S A, S B1, C1ᵀ; B1ᵀ S, −γI, D11ᵀ; C1, D11, −γI] N_S < 0,   N_S = ker [C2 D21] ⊕ I,
    [R I; I S] ≥ 0.

For the mixed-sensitivity problems of the seed paper (§4.4, ``T_y1u1 = [W1 S; W2 K S; W3 T]``) the measurement
``e = w − G u`` makes ``D21 = I`` square and invertible, and ``Ã = A − B1 D21⁻¹ C2`` has the poles of G and the
weights.  When Ã is Hurwitz (stable plant and weights) the S-inequality is a Lyapunov inequality that any
``S = λ P`` with λ → ∞ satisfies, the coupling constraint drops out, and the optimal γ is that of the
*full-information* problem, given by the R-inequality alone.  This is also exactly why a textbook coupled LMI is
inaccurate on these problems: its optimal S is unbounded.  We therefore solve

1. ``min γ`` subject to the (normalised) R-inequality — for γ_opt;
2. at ``γ_b = backoff × γ_opt`` a full-information gain ``u = F x + L w``.  With ``W = −C1b R − γ B2ᵀ`` and
   ``L = −D11b`` the full-information LMI in ``(R, W, L)`` *is* step 1's R-inequality, whose Riccati equation
   (a Schur complement and ``X = R⁻¹``) has a stabilising solution for γ_b > γ_opt: the central gain
   ``F = −C1b − γ_b B2ᵀ X`` (:func:`central_fi_gain`, no second conic solve).  When that controller would have
   poles faster than ``CENTRAL_POLE_FACTOR × ω_max`` (the central gain grows as γ_b nears γ_opt), the
   full-information LMI is solved instead for the well-conditioned solution that bounds ``F R Fᵀ``;
3. the controller: an observer that reconstructs ``w`` exactly from the measurement, ``ŵ = D21⁻¹(e − C2 x̂)``,
   ``x̂' = (A + B2 F) x̂ + (B1 + B2 L) ŵ``, ``u = F x̂ + L ŵ``; the closed loop equals the full-information one and
   its unobservable error dynamics are Ã.  When that closed loop does not verify, the DGKF central controller at
   γ_b (SLICOT SB10FD) is tried next, then the κ-bounded controller LMI.  On a numerically non-minimal plant
   the observer's loop repeats G's nearly uncontrollable poles (in A + B2F and in Ã) as nearly defective pairs,
   whose stability no floating-point certificate proves; the DGKF controller's estimator moves them.

Numerical conditioning (the job, per the seed's badly scaled plant): frequency scaling ``s → ω0 s``, ``D12``
normalised to ``[0; I]`` by an orthogonal rotation of z and a scaling of u, and state coordinates in which the
H2 (LQR) cost-to-go matrix is the identity, so that R is O(1).  The γ returned is *certified*: the smallest γ
for which the returned R satisfies the R-inequality, checked by eigenvalues outside the solver.  A solve is
trusted only when Clarabel reports it Solved at the requested tolerance and its own γ is certified; a solve
whose near-singular R certifies nothing is certified from the R-inequality's Riccati equation instead
(milliseconds); otherwise the problem is re-solved in coordinates recentred on the solution, then in
block-balanced coordinates, and the best certified γ is kept and polished (bisection with R from the
R-inequality's Riccati equation, each trial certified like a solver R).  When the κ-bounded controller LMI
fails, the central controller is delivered (subject to the same verification).

Both conic problems are built once per problem structure with cvxpy DPP parameters and cached; re-designs with
new numbers apply the parameters to the compiled cone program and call Clarabel directly.  The common
single-input single-output structures are compiled by cvxpy ahead of time and shipped with the package
(:mod:`hinf_lmi.methods.lmi.precompile`), because cvxpy's canonicalisation (10–15 ms) costs more than the rest
of a design.
"""

from __future__ import annotations

import numpy as np

from ...errors import SolverError
from ...tolerances import RANK_RTOL, not_left_of_axis, on_imaginary_axis
from ..base import GammaStep, Problem, Solution, SynthesisMethod
from ..riccati import RiccatiMethod
from . import full_information, general, unstable
from .compiled import SOLVER_TOL
from .scaling import tilde_a_eigenvalues

__all__ = ["LmiMethod"]


def _route(problem: Problem) -> str:
    """The route of a plant: ``"general"`` (the projected LMIs, :mod:`hinf_lmi.methods.lmi.general`, which need
    no condition) unless the mixed-sensitivity fast routes apply — ``D21`` square and invertible, ``D12`` of full
    column rank and ``Ã = A − B1 D21⁻¹ C2`` without an eigenvalue on the imaginary axis (P21 without an
    imaginary-axis zero); then ``"unstable"`` when Ã has an eigenvalue right of the axis, else
    ``"full_information"``."""
    b = problem.blocks
    if b.D21.shape[0] != b.D21.shape[1]:
        return "general"
    s21 = np.linalg.svd(b.D21, compute_uv=False)
    s12 = np.linalg.svd(b.D12, compute_uv=False)
    if not (s21.size and s21[-1] > RANK_RTOL * max(1.0, s21[0]) and s12.size == b.nu
            and s12[-1] > RANK_RTOL * max(1.0, s12[0])):
        return "general"
    ea = tilde_a_eigenvalues(b)
    if np.any(on_imaginary_axis(ea)):   # an imaginary-axis zero of P21
        return "general"
    return "unstable" if np.any(not_left_of_axis(ea)) else "full_information"


class LmiMethod(SynthesisMethod):
    """Gahinet–Apkarian LMIs for any continuous-time plant with (A, B2) stabilizable and (C2, A) detectable:
    the fast full-information and unstable-plant routes when ``D21`` is square and invertible and ``D12`` of full
    column rank (every mixed-sensitivity plant with W2), the general projected LMIs otherwise (non-square or
    singular D12/D21)."""

    name = "lmi"
    backend = "cvxpy + Clarabel"
    takes_solver_opts = True
    fallback_error_key = "controller_lmi_error"
    needs_regular = False

    def accepts(self, problem: Problem) -> None:
        """Every plant (stabilizability and detectability are checked by the pipeline's assumption checks)."""

    def optimal_gamma(self, problem: Problem) -> GammaStep:
        """Certified γ_opt: the full-information R-inequality (Ã Hurwitz), the reduced problem (Ã unstable) or
        the general projected LMIs."""
        tol = SOLVER_TOL if problem.tol is None else problem.tol
        route_name = _route(problem)
        if route_name == "general":
            state, diag, timings = general.general_gamma_step(problem.P, problem.nmeas, problem.ncon, tol=tol,
                                                              gamma_lower=problem.gamma_lower)
            return GammaStep(gamma_opt=state.gamma_opt, diagnostics=diag, state=state, extra_bases=state.lower_bases,
                             timings={"setup": timings["scaling"], "gamma_solve": timings["gamma_solve"]})
        route = unstable if route_name == "unstable" else full_information
        g, state, diag, timings = route.gamma_step(problem.blocks, tol=tol)
        return GammaStep(gamma_opt=g, diagnostics=diag, timings=timings, state=state,
                         state_basis=state.lqr_basis if route is full_information else None)

    def controller(self, problem: Problem, step: GammaStep, gamma_b: float, variant: str | None = None) -> Solution:
        """The controller at ``gamma_b``.

        Full-information route: ``variant`` None or ``"central"`` gives the central gain (falling back to the
        controller LMI when it is unreliable or needlessly fast), ``"riccati-central"`` SLICOT SB10FD's central
        controller at ``gamma_b``, ``"lmi"`` the κ-bounded controller LMI; a central gain delivered without
        trying the LMI names ``"riccati-central"`` as its fallback, which names ``"lmi"``.  General route:
        ``"lmi"`` leaves out the central controller of the regularised plant, which otherwise names ``"lmi"`` as
        its fallback.  Unstable route: the order-n_u controller from a fixed closed-loop Lyapunov matrix (no
        variants).
        """
        diag = dict(step.diagnostics)
        if isinstance(step.state, general.GeneralState):
            tol = SOLVER_TOL if problem.tol is None else problem.tol
            K, cdiag, timings = general.general_controller_step(step.state, gamma_b, tol=tol,
                                                                omega_max=problem.omega_max,
                                                                central=variant != "lmi")
            diag.update(cdiag)
            # the general route raises γ_b when no controller at the requested one passes its check; a central
            # controller of the regularised plant names the LMI controllers as its fallback
            central = str(cdiag.get("controller_form", "")).startswith("central controller")
            return Solution(K=K, gamma_b=cdiag["gamma_b"], diagnostics=diag, timings=timings,
                            fallback="lmi" if central else None)
        if isinstance(step.state, unstable.UnstableState):
            K, cdiag, timings = unstable.controller_step(problem.P, problem.nmeas, problem.ncon, step.state,
                                                         gamma_b, omega_max=problem.omega_max)
            diag.update(cdiag)
            diag["gamma_b"] = gamma_b
            return Solution(K=K, gamma_b=gamma_b, diagnostics=diag, timings=timings)
        if variant == "riccati-central":
            return self._riccati_central(problem, step, gamma_b)
        K, cdiag, timings, lmi_untried = full_information.controller_step(
            problem.blocks, step.state, gamma_b, omega_max=problem.omega_max, controller=variant or "central")
        iterations = cdiag.pop("controller_iterations")
        compile_ctrl = cdiag.pop("controller_compile_time")
        diag.update(cdiag)
        diag["solver_iterations"] = diag["solver_iterations"] + iterations
        diag["gamma_b"] = gamma_b
        diag["compile_time"] = diag["compile_time"] + compile_ctrl
        return Solution(K=K, gamma_b=gamma_b, diagnostics=diag, timings=timings,
                        fallback="riccati-central" if lmi_untried else None)

    def _riccati_central(self, problem: Problem, step: GammaStep, gamma_b: float) -> Solution:
        """Full-information route: the DGKF central controller at ``gamma_b`` (SLICOT SB10FD on the plant), the
        second closed-form candidate after the R-inequality's central gain; it names the controller LMI as its
        fallback, and gives way to it when SB10FD fails at ``gamma_b``."""
        try:
            sol = RiccatiMethod().central_controller(problem, gamma_b, step.gamma_opt)
        except SolverError as exc:
            try:
                lmi = self.controller(problem, step, gamma_b, variant="lmi")
            except SolverError as lmi_exc:
                raise SolverError(f"{exc}; the controller LMI then failed too: {lmi_exc}") from lmi_exc
            lmi.diagnostics["riccati_central_error"] = str(exc)
            return lmi
        diag = dict(step.diagnostics)
        diag.update(sol.diagnostics)
        diag["controller_form"] = "central (SLICOT SB10FD at γ_b)"
        return Solution(K=sol.K, gamma_b=gamma_b, diagnostics=diag, timings=sol.timings, fallback="lmi")
