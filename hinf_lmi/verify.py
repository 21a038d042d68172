"""Independent verification of an H∞ controller, and the verified design it yields.

Every controller hinf-lmi returns — whatever method produced it — is checked here the same way, outside that
method: the closed loop ``F_l(P, K)`` is formed from the *original* generalized plant (seed paper §4.4,
``T_y1u1 = [W1 S; W2 K S; W3 T]`` for ``mixsyn``), its stability is decided on its A matrix and certified against
rounding (:func:`hinf_lmi.norms.stability`), its H∞ norm is computed by our own Bruinsma–Steinbuch routine
(:func:`hinf_lmi.norms.hinf_norm`), and the fastest controller pole is compared with the bandwidth scale.
``status == "ok"`` only when the loop is stable and certified, the achieved norm satisfies
``γ ≤ γ_b × (1 + GAMMA_VERIFY_RTOL)`` and no controller pole exceeds ``FAST_POLE_FACTOR × ω_max``
(:mod:`hinf_lmi.tolerances`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from ._linalg import block, eigvals
from .certificate import certify_hurwitz
from .errors import InputError
from .norms import hinf_norm_result, stability_and_norm_result
from .plant import PlantBlocks, split_plant
from .tolerances import FAST_POLE_FACTOR, GAMMA_VERIFY_RTOL, ILL_POSED_COND, NORM_ACCURACY_FACTOR, NORM_UPPER_RTOL

__all__ = ["HinfDesign", "Verification", "closed_loop", "closed_loop_matrices", "controller_statespace",
           "norm_upper_bound", "verify_controller"]


@dataclass(frozen=True)
class HinfDesign:
    """A verified H∞ design.

    Attributes
    ----------
    K : control.StateSpace
        The controller, ``u = K y`` (for ``mixsyn``: ``u = K e``, ``e = r − y``).
    gamma_opt : float
        The optimal γ found by the method (LMI: certified upper bound of the infimum; Riccati: SB10AD's, checked, or
        the smallest γ whose SB10FD controller verified), or the
        returned controller's norm where that is lower (it is certified stable, so the optimum is at most its norm;
        ``diagnostics["gamma_opt_source"]``).
    gamma : float
        The closed-loop H∞ norm that ``K`` achieves (our own norm routine; ``inf`` if unstable).
    closed_loop : control.StateSpace
        The closed loop from w to z.
    method : str
        The synthesis method's registry name (``"lmi"`` or ``"riccati"``).
    status : str
        ``"ok"`` only for a verified design at the requested γ_b whose γ_opt is proved near the optimum; otherwise
        ``"unstable"``, ``"unverified"`` (stability not certified, or norm above the bound), ``"fast_poles"``,
        ``"gamma_gap"`` (verified, but the independent lower bound leaves a relative gap above ``GAMMA_GAP_MAX``)
        or ``"gamma_b_raised"`` (verified, γ_opt proved near the optimum, but only at a γ_b the method had to raise
        above ``backoff·γ_opt``: ``diagnostics["gamma_b_raised"]``).
    timings : dict
        ``setup``, ``solve``, ``verify`` and ``total`` seconds (plus method-specific parts).
    diagnostics : dict
        LMI minimum eigenvalues (``lmi_min_eig_gamma``, ``lmi_min_eig_controller``), condition numbers of the
        reconstruction (``cond_T``, ``cond_R``), fastest controller pole, solver iterations and statuses
        (``gamma_solves``), ``controller_form`` (central Riccati gain or controller LMI), ``path`` (the
        full-information reduction, or the reduced problem of an unstable plant with ``n_unstable``),
        ``gamma_polish`` (when no γ solve was trusted: the certified γ before and after polishing),
        ``central_attempt`` / ``rejected_attempts`` / ``controller_lmi_error`` (see :func:`hinf_lmi.hinfsyn`),
        ``stability_certificate`` (``"eigenvalues"``, ``"lyapunov"`` or ``"eigenvector-gershgorin"``), and on failure
        ``verification`` (why the design is not "ok").
    gamma_b : float
        The γ the controller was designed and verified for: ``backoff × gamma_opt``, or larger when the method had
        to raise it (the general LMI route on singular plants; ``diagnostics["gamma_b_raised"]``).
    stable : bool
        Closed-loop stability.
    controller_order : int
        Number of controller states.
    max_controller_pole : float
        Modulus of the fastest controller pole (rad/s).
    omega_max : float
        The bandwidth scale of the fast-pole test (rad/s).
    gamma_lower : float
        A lower bound on the optimal γ obtained independently of the returned controller
        (:func:`hinf_lmi.lower_bound.gamma_lower_bound`: the frequency-wise Parrott bound or the failure of the
        Riccati existence conditions just below γ_opt).
    gamma_gap : float
        ``(gamma_opt − gamma_lower) / gamma_opt``.
    """

    K: ct.StateSpace
    gamma_opt: float
    gamma: float
    closed_loop: ct.StateSpace
    method: str
    status: str
    timings: dict = field(default_factory=dict)
    diagnostics: dict = field(default_factory=dict)
    gamma_b: float = float("nan")
    stable: bool = False
    controller_order: int = 0
    max_controller_pole: float = 0.0
    omega_max: float = 1.0
    gamma_lower: float = float("nan")
    gamma_gap: float = float("nan")

    @property
    def ok(self) -> bool:
        """True when the design passed verification."""
        return self.status == "ok"

    def __iter__(self):
        """Unpack like ``control.mixsyn``'s result: ``K, CL, (gamma, rcond) = design`` (``rcond``: SLICOT's
        reciprocal condition estimates for the Riccati route, None for the LMI route)."""
        return iter((self.K, self.closed_loop, (self.gamma, self.diagnostics.get("rcond"))))

    def __repr__(self) -> str:
        """One line: method, status, γ_opt, achieved γ, design γ and controller order (the rest is in the fields)."""
        return (f"HinfDesign(method={self.method!r}, status={self.status!r}, gamma_opt={self.gamma_opt:.6g}, "
                f"gamma={self.gamma:.6g}, gamma_b={self.gamma_b:.6g}, controller_order={self.controller_order})")


def closed_loop(P: Any, K: ct.StateSpace, nmeas: int, ncon: int) -> ct.StateSpace:
    """Lower LFT ``F_l(P, K)`` for ``u = K y`` (handles D22 ≠ 0 and DK ≠ 0).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``.
    K : control.StateSpace
        Controller from the ``nmeas`` measurements to the ``ncon`` controls.
    nmeas, ncon : int
        Numbers of measurements and controls.

    Returns
    -------
    control.StateSpace
        The closed loop from w to z, states ``[x; x_K]``.

    Raises
    ------
    InputError
        If ``I − D22 DK`` is singular (the loop is ill-posed).

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> cl = closed_loop(P, ct.ss([], [], [], [[-2.0]]), 1, 1)
    >>> float(cl.A[0, 0])
    -3.0
    """
    return ct.ss(*closed_loop_matrices(split_plant(P, nmeas, ncon), (K.A, K.B, K.C, K.D)))


def closed_loop_matrices(b: PlantBlocks, K: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of :func:`closed_loop` from the plant's blocks (:func:`hinf_lmi.plant.split_plant`) and the
    controller's ``(AK, BK, CK, DK)`` (for many controllers on one plant: no StateSpace objects).

    Raises
    ------
    InputError
        If ``I − D22 DK`` is singular (the loop is ill-posed).
    """
    nmeas, ncon = b.ny, b.nu
    A, B1, B2, C1, C2, D11, D12, D21, D22 = b.A, b.B1, b.B2, b.C1, b.C2, b.D11, b.D12, b.D21, b.D22
    AK, BK, CK, DK = (np.asarray(M, dtype=float) for M in K)
    nk = AK.shape[0]
    BK = BK.reshape(nk, nmeas)
    CK = CK.reshape(ncon, nk)
    if not D22.any():   # the general formulas below with E = I (bit-identical, a third of the products)
        Uu_x, Uu_w = DK @ C2, DK @ D21
        Acl = block([[A + B2 @ Uu_x, B2 @ CK], [BK @ C2, AK]])
        Bcl = np.vstack([B1 + B2 @ Uu_w, BK @ D21])
        Ccl = np.hstack([C1 + D12 @ Uu_x, D12 @ CK])
        return Acl, Bcl, Ccl, D11 + D12 @ Uu_w
    E = np.eye(nmeas) - D22 @ DK
    # a 1×1 E has condition number 1 unless it is 0
    if E[0, 0] == 0 if E.shape == (1, 1) else np.linalg.cond(E) > ILL_POSED_COND:
        raise InputError("the feedback loop is ill-posed: I − D22·DK is singular")
    Ei = np.linalg.inv(E)  # y = Ei (C2 x + D21 w + D22 CK xk)
    Fi = np.eye(ncon) + DK @ Ei @ D22  # u = CK xk + DK y
    # u = Fi CK xk + DK Ei (C2 x + D21 w)
    Uu_x = DK @ Ei @ C2
    Uu_k = Fi @ CK
    Uu_w = DK @ Ei @ D21
    Yx, Yk, Yw = Ei @ C2, Ei @ D22 @ CK, Ei @ D21
    Acl = block([[A + B2 @ Uu_x, B2 @ Uu_k], [BK @ Yx, AK + BK @ Yk]])
    Bcl = np.vstack([B1 + B2 @ Uu_w, BK @ Yw])
    Ccl = np.hstack([C1 + D12 @ Uu_x, D12 @ Uu_k])
    Dcl = D11 + D12 @ Uu_w
    return Acl, Bcl, Ccl, Dcl


def controller_statespace(Kt: tuple, nmeas: int, ncon: int) -> ct.StateSpace:
    """The controller ``(AK, BK, CK, DK)`` (arrays of any compatible shape) as a ``control.StateSpace``."""
    AK, BK, CK, DK = (np.atleast_2d(np.asarray(M, dtype=float)) for M in Kt)
    nk = AK.shape[0] if AK.size else 0
    return ct.ss(AK.reshape(nk, nk), BK.reshape(nk, nmeas), CK.reshape(ncon, nk), DK.reshape(ncon, nmeas))


@dataclass(frozen=True)
class Verification:
    """The outcome of :func:`verify_controller`: what the controller achieves on the original plant."""

    K: ct.StateSpace
    closed_loop: ct.StateSpace
    status: str
    stable: bool
    certified: bool
    gamma: float
    bound: float
    max_controller_pole: float
    spectral_abscissa: float
    reason: str | None
    peak_frequency: float = float("nan")
    certificate: str = "eigenvalues"

    @property
    def ok(self) -> bool:
        """True when the controller passed every check."""
        return self.status == "ok"

    def diagnostics(self) -> dict:
        """The verification's entries of a design's diagnostics."""
        out = {"max_controller_pole": self.max_controller_pole,
               "closed_loop_spectral_abscissa": self.spectral_abscissa,
               "stability_certified": self.certified, "stability_certificate": self.certificate}
        if self.reason is not None:
            out["verification"] = self.reason
        return out


def verify_controller(P: Any, nmeas: int, ncon: int, Kt: tuple | ct.StateSpace, gamma_b: float,
                      omega_max: float) -> Verification:
    """Verify a controller on the generalized plant ``P``: certified stability, achieved norm, fast poles.

    Parameters
    ----------
    P : control.StateSpace
        The original generalized plant (with its D22).
    nmeas, ncon : int
        Numbers of measurements and controls.
    Kt : tuple or control.StateSpace
        The controller ``(AK, BK, CK, DK)``.
    gamma_b : float
        The γ the controller was designed for; the achieved norm may exceed it by ``GAMMA_VERIFY_RTOL``.
    omega_max : float
        Bandwidth scale of the fast-pole test.

    Returns
    -------
    Verification
        ``status`` is ``"ok"``, ``"unstable"``, ``"unverified"`` or ``"fast_poles"``, with the reason.

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> v = verify_controller(P, 1, 1, ct.ss([], [], [], [[-2.0]]), gamma_b=0.34, omega_max=1.0)
    >>> v.status, round(v.gamma, 6)
    ('ok', 0.333333)
    """
    K = Kt if isinstance(Kt, ct.StateSpace) else controller_statespace(Kt, nmeas, ncon)
    nk = K.nstates
    cl = closed_loop(P, K, nmeas, ncon)
    # mixed-sensitivity loops repeat the weights' poles (clustered eigenvalues): the Lyapunov certificate first
    stab, res = stability_and_norm_result(cl, lyapunov_first=True)
    stable = bool(stab.stable)
    gamma = float(res.norm) if stable else float("inf")
    certified, how = bool(stab.certified), "eigenvalues"
    if stable and not certified:
        # the eigenvalue certificate's error bound grows with the order: a Lyapunov matrix, or Gershgorin discs in
        # the eigenvector basis, checked with rigorous floating-point error bounds scale (hinf_lmi.certificate)
        lyap = certify_hurwitz(np.asarray(cl.A, dtype=float))
        certified = bool(lyap.certified)
        how = ("lyapunov" if lyap.method.startswith("lyapunov") else lyap.method) if certified else "none"
    poles = eigvals(K.A) if nk else np.zeros(0)
    fastest = float(np.max(np.abs(poles))) if poles.size else 0.0
    bound = gamma_b * (1 + GAMMA_VERIFY_RTOL)
    reason = None
    if not stable:
        status = "unstable"
    elif not certified:
        status = "unverified"
        reason = ("closed-loop stability cannot be certified in floating point (poles too close to the imaginary "
                  "axis for the conditioning of the closed-loop A matrix)")
    elif not gamma <= bound:
        status = "unverified"
        reason = f"achieved γ = {gamma:.10g} exceeds the design bound {bound:.10g}"
    elif fastest > FAST_POLE_FACTOR * omega_max:
        status = "fast_poles"
        reason = (f"fastest controller pole {fastest:.3g} rad/s exceeds {FAST_POLE_FACTOR:g} × ω_max = "
                  f"{FAST_POLE_FACTOR * omega_max:.3g} rad/s")
    else:
        status = "ok"
    return Verification(K=K, closed_loop=cl, status=status, stable=stable, certified=certified,
                        gamma=gamma, bound=bound, max_controller_pole=fastest,
                        spectral_abscissa=float(stab.spectral_abscissa) if cl.nstates else 0.0, reason=reason,
                        peak_frequency=float(res.peak_frequency), certificate=how)


def norm_upper_bound(closed_loop: ct.StateSpace) -> float:
    """An upper bound on the H∞ norm of a closed loop certified stable (the caller's :func:`verify_controller`):
    the norm routine's certified level with the slack of :data:`hinf_lmi.tolerances.NORM_UPPER_RTOL` and
    ``NORM_ACCURACY_FACTOR`` times its accuracy estimate.  A controller of that loop proves the optimal γ at most
    this.

    Examples
    --------
    >>> import control as ct
    >>> b = norm_upper_bound(ct.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]]))
    >>> 2.0 <= b <= 2.0 * (1 + 1e-8)
    True
    """
    res = hinf_norm_result(closed_loop)
    return float(res.upper_bound) * (1 + NORM_UPPER_RTOL + NORM_ACCURACY_FACTOR * float(res.accuracy_estimate))
