"""Verified H∞ synthesis: ``hinfsyn`` (any generalized plant) and ``mixsyn`` (the seed paper's §4.4 problem).

The entry points dispatch on the problem: continuous time goes through the pipeline of :mod:`hinf_lmi.pipeline`
(the method registry of :mod:`hinf_lmi.methods`, verification by :mod:`hinf_lmi.verify`), a pole region through
:func:`hinf_lmi.pipeline.region_design` (:mod:`hinf_lmi.multiobjective`), discrete time through
:mod:`hinf_lmi.discrete`.  Every route returns a :class:`~hinf_lmi.verify.HinfDesign` whose controller was
verified outside the method that produced it.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import control as ct
import numpy as np

from ._linalg import trim_leading_zeros
from .discrete import hinfsyn_discrete, mixsyn_discrete
from .errors import InputError
from .pipeline import METHODS, check_arguments, continuous_hinfsyn, design_gamma, region_design
from .plant import HSV_RTOL, GeneralizedPlant, generalized_plant
from .regions import PoleRegion
from .verify import HinfDesign

__all__ = ["hinfsyn", "mixsyn", "design_gamma", "METHODS"]


def _is_discrete(S: Any) -> bool:
    """Whether ``S`` is a discrete-time python-control model (``dt > 0`` or ``dt=True``)."""
    return isinstance(S, (ct.StateSpace, ct.TransferFunction)) and ct.isdtime(S, strict=True)


def hinfsyn(P: Any, nmeas: int, ncon: int, *, method: str = "lmi", backoff: float = 1.01,
            solver: str = "CLARABEL", solver_opts: dict | None = None, gamma: float | None = None,
            check: bool = True, omega_max: float | None = None) -> HinfDesign:
    """H∞ synthesis for a generalized plant, with independent verification of the controller.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.  ``D22 ≠ 0`` is handled by the loop shift.  A
        discrete-time plant (``dt > 0``) is designed in discrete time (:func:`hinf_lmi.discrete.hinfsyn_discrete`:
        SLICOT SB10DD or the discrete bounded-real lemma), the controller sharing its ``dt``.
    nmeas, ncon : int
        Numbers of measurements ``y`` (last outputs) and controls ``u`` (last inputs).
    method : {"lmi", "riccati"}
        ``"lmi"``: cvxpy + Clarabel (see :mod:`hinf_lmi.methods.lmi`); ``"riccati"``: SLICOT SB10AD/SB10FD, SB10AD's
        γ checked against the Glover–Doyle conditions (``diagnostics["gamma_check"]``), and searched upward
        when SB10FD fails at γ_b or its controller does not verify (``diagnostics["gamma_search"]``, or
        ``diagnostics["gamma_search_error"]`` when the search finds nothing or does not apply).  The LMI
        route's full-information gain at γ_b is the central one from the R-inequality's Riccati equation; if that
        controller has needlessly fast poles, the κ-bounded controller LMI is solved instead, and if Clarabel
        fails on that, the central controller is kept.  If the central controller does not verify, SLICOT
        SB10FD's central controller at the same γ_b is tried, then the controller LMI
        (``diagnostics["controller_form"]`` says which; ``diagnostics["central_attempt"]`` records the first
        rejected design, ``diagnostics["rejected_attempts"]`` every one, and ``diagnostics["controller_lmi_error"]``
        a failed retry, the design then keeping its non-"ok" status).
    backoff : float
        The controller is designed at ``backoff × γ_opt`` (> 1; default 1 % above the optimum).
    solver : str
        Conic solver for the LMI route; only ``"CLARABEL"`` is supported (SCS is not accurate enough).
    solver_opts : dict, optional
        Options of the LMI route's solver: ``{"tol": 1e-9}`` overrides Clarabel's gap/feasibility tolerance
        (at most 1e-3).  Unknown keys, and any options with ``method="riccati"``, are rejected.
    gamma : float, optional
        Design the controller at this γ instead of ``backoff × γ_opt``.
    check : bool
        Run the assumption checks first.
    omega_max : float, optional
        Bandwidth scale for the fast-pole test (``mixsyn`` passes the plant's and weights'); default
        ``max(1, spectral radius of A)``.

    Returns
    -------
    HinfDesign
        ``status == "ok"`` only for a verified design.

    Raises
    ------
    InputError and subclasses
        Bad arguments or violated assumptions (message names the culprit and the fix).
    SolverError
        The solver failed even after its documented remedies.
    InfeasibleError
        ``gamma`` below the optimum.

    Examples
    --------
    >>> import control as ct
    >>> from hinf_lmi import generalized_plant, hinfsyn
    >>> gp = generalized_plant(ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), 0.1,
    ...                        ct.tf([2.522], [1, 0.23]))
    >>> d = hinfsyn(gp.P, gp.nmeas, gp.ncon)
    >>> round(d.gamma_opt, 4), d.status
    (4.9748, 'ok')
    """
    if _is_discrete(P):
        check_arguments(method, backoff, solver, solver_opts, gamma)
        return hinfsyn_discrete(P, nmeas, ncon, method=method, backoff=backoff, gamma=gamma)
    return continuous_hinfsyn(P, nmeas, ncon, method=method, backoff=backoff, solver=solver, solver_opts=solver_opts,
                              gamma=gamma, check=check, omega_max=omega_max)


def mixsyn(G: Any, W1: Any, W2: Any = None, W3: Any = None, *, method: str = "lmi", backoff: float = 1.01,
           solver: str = "CLARABEL", solver_opts: dict | None = None, gamma: float | None = None,
           integrator_shift: float | None = None, region: PoleRegion | None = None) -> HinfDesign:
    """Mixed-sensitivity H∞ design, minimising ``‖[W1 S; W2 K S; W3 T]‖∞`` (seed paper §4.4, Fig. 5).

    Parameters
    ----------
    G : TransferFunction or StateSpace
        The plant (e.g. the paper's Eq. 11, ``0.0119/(s² + 563.33 s + 1.809)``).  A discrete-time plant (with
        weights of the same ``dt``, or continuous weights discretised by Tustin) is designed in discrete time
        (:func:`hinf_lmi.discrete.mixsyn_discrete`).
    W1, W2, W3 : TransferFunction, StateSpace, scalar or None
        Weights on S, K·S and T (W2, W3 optional), stable and proper; see :func:`generalized_plant`.
    method, backoff, solver, solver_opts, gamma
        As for :func:`hinfsyn`.
    integrator_shift : float, optional
        Move imaginary-axis weight poles to ``-integrator_shift``.
    region : PoleRegion, optional
        Keep every closed-loop pole in this LMI region (Chilali & Gahinet 1996; ``method="lmi"`` only): the design
        is then :func:`hinf_lmi.multiobjective.hinfsyn_region`, with one common Lyapunov matrix for the H∞ bound
        and the region (conservative: γ_opt is an upper bound of the region-constrained optimum).
        ``diagnostics["poles_in_region"]`` reports the membership test and ``status`` is "ok" only when it holds.

    Returns
    -------
    HinfDesign
        ``K`` acts as ``u = K e`` with ``e = r − y``.

    Examples
    --------
    >>> import control as ct
    >>> d = mixsyn(ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), 0.1,
    ...            ct.tf([2.522], [1, 0.23]))
    >>> round(d.gamma_opt, 4), d.status
    (4.9748, 'ok')
    """
    check_arguments(method, backoff, solver, solver_opts, gamma)
    if any(_is_discrete(S) for S in (G, W1, W2, W3)):
        if region is not None or integrator_shift is not None:
            raise InputError("region and integrator_shift apply to continuous-time designs; a discrete-time G "
                             "is designed by the discrete route without them")
        return mixsyn_discrete(G, W1, W2, W3, method=method, backoff=backoff, gamma=gamma)
    if region is not None and not isinstance(region, PoleRegion):
        raise InputError(f"region must be a hinf_lmi.PoleRegion (e.g. PoleRegion.parse('damping=0.7')), "
                         f"got {type(region).__name__}")
    if region is not None and (method != "lmi" or gamma is not None or solver_opts):
        raise InputError("a pole region is an LMI constraint: use method='lmi' without gamma or solver_opts "
                         "(the region design chooses its own γ)")
    t0 = time.perf_counter()
    gp: GeneralizedPlant = generalized_plant(G, W1, W2, W3, integrator_shift=integrator_shift)
    t_aug = time.perf_counter() - t0
    if region is not None:
        return region_design(gp, region, backoff, t_aug)
    d = continuous_hinfsyn(gp.P, gp.nmeas, gp.ncon, method=method, backoff=backoff, solver=solver,
                           solver_opts=solver_opts, gamma=gamma, check=True, omega_max=gp.omega_max,
                           extra_setup=t_aug)
    order = _tf_order(G)
    if order is not None and order > gp.state_blocks.get("G", order):
        # the plant's realization dropped numerically non-minimal states (hinf_lmi.plant.HSV_RTOL): say so
        note = (f"G (order {order}) realised with {gp.state_blocks['G']} balanced states: the other "
                f"{order - gp.state_blocks['G']} have Hankel singular values ≤ {HSV_RTOL:g}·σ₁ (numerically "
                "non-minimal; the transfer function changes by ≤ 2·Σσ_removed)")
        d = dataclasses.replace(d, diagnostics={**d.diagnostics, "plant_realization": note})
    return d


def _tf_order(G: Any) -> int | None:
    """The order of a SISO transfer function's denominator (None for other models)."""
    if not (isinstance(G, ct.TransferFunction) and G.ninputs == G.noutputs == 1):
        return None
    den = trim_leading_zeros(np.atleast_1d(np.asarray(G.den[0][0], dtype=float)))
    return max(int(den.size) - 1, 0)
