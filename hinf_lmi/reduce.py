"""Controller order reduction that keeps (or honestly reports the loss of) the H∞ guarantee.

Two reductions of a controller ``K`` (Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, ch. 7 and
§19.2; Obinata & Anderson, *Model Reduction for Control System Design*, 2001, ch. 3 and 5):

``"balanced"``
    Square-root balanced truncation of the stable part, the unstable part kept (SLICOT AB09MD: Tombs &
    Postlethwaite 1987, Varga 1991); error ``‖K − K_r‖∞ ≤ 2 Σ_{i>r} σ_i`` (Hankel singular values of the
    stable part).

``"coprime"``
    Balanced truncation of the normalised left coprime factors ``K = M̃⁻¹Ñ`` (McFarlane & Glover 1990;
    ZDG Thm 13.37): with ``R = I + DDᵀ``, ``R̃ = I + DᵀD`` and ``Z ⪰ 0`` the stabilising solution of
    ``(A − BR̃⁻¹DᵀC)Z + Z(A − BR̃⁻¹DᵀC)ᵀ − ZCᵀR⁻¹CZ + BR̃⁻¹Bᵀ = 0``, ``L = −(BDᵀ + ZCᵀ)R⁻¹`` and
    ``[Ñ M̃] = (A + LC, [B + LD, L], R^{-1/2}C, R^{-1/2}[D, I])``, stable for any ``K`` (unstable controllers
    included).  Its Hankel singular values are all < 1 and ``‖[Ñ − Ñ_r, M̃ − M̃_r]‖∞ ≤ 2 Σ_{i>r} σ_i``, which
    is the perturbation the closed loop tolerates when its coprime-factor stability margin exceeds it.
    ``K_r = M̃_r⁻¹Ñ_r``.  A discrete controller is mapped to continuous time by the bilinear map (which
    preserves the Hankel singular values and the H∞ norm), reduced, and mapped back.

Neither reduction *guarantees* the closed-loop γ; so every reduced controller is re-verified on the *full*
generalized plant: closed-loop stability and the achieved H∞ norm (:func:`hinf_lmi.hinf_norm`, or the discrete
norm), and ``status == "ok"`` only when it is within the stated bound (by default the design's ``gamma_b``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from .discrete import bilinear_to_discrete, closed_loop_discrete, discrete_generalized_plant, margins_discrete
from .discrete_norm import bilinear_to_continuous, hinf_norm_discrete
from .errors import InputError, SolverError
from .loops import margins
from .norms import hinf_norm
from .plant import generalized_plant
from .verify import closed_loop

#: Relative slack of the γ check (the same as the synthesis routes' acceptance bound).
GAMMA_VERIFY_RTOL = 1e-6
#: The lowest order "within 5 %" of the full-order γ (the brief's criterion).
TABLE_GAMMA_RTOL = 0.05
METHODS = ("balanced", "coprime")

__all__ = ["ReducedController", "ReductionTable", "coprime_factors", "reduce", "reduction_table"]


@dataclass(frozen=True)
class ReducedController:
    """A reduced controller, verified on the full plant.

    Attributes
    ----------
    order : int
        States of ``K_red``.
    K_red : control.StateSpace
        The reduced controller (same sample time as the design's controller).
    gamma : float
        Closed-loop H∞ norm achieved with ``K_red`` on the full plant (``inf`` if unstable).
    bound : float
        The γ it had to meet (default the design's ``gamma_b``).
    status : str
        ``"ok"`` (stable and ``gamma ≤ bound·(1 + 1e-6)``), ``"unstable"`` or ``"exceeds_bound"``.
    method : str
        ``"balanced"`` or ``"coprime"``.
    margins : hinf_lmi.LoopMargins or None
        GM/PM etc. of ``G·K_red`` (SISO mixsyn designs with ``G`` known; :func:`hinf_lmi.margins`, or
        :func:`hinf_lmi.discrete.margins_discrete` for a sampled design), else ``None``.
    hsv : tuple of float
        Hankel singular values the truncation used (of K's stable part, or of the coprime factors).
    error_bound : float
        ``2 Σ`` of the discarded Hankel singular values (see the module docstring).
    full_order : int
        States of the design's controller.
    full_gamma : float
        The design's achieved γ.
    diagnostics : dict
        ``unstable_states`` kept by AB09MD, the verification message.
    """

    order: int
    K_red: ct.StateSpace
    gamma: float
    bound: float
    status: str
    method: str
    margins: Any
    hsv: tuple
    error_bound: float
    full_order: int
    full_gamma: float
    diagnostics: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when the reduced controller meets the bound on the full plant."""
        return self.status == "ok"

    @property
    def gm_db(self) -> float:
        """Gain margin in dB (``nan`` when no margins were computed)."""
        return float(self.margins.gm_db) if self.margins is not None else float("nan")

    @property
    def pm_deg(self) -> float:
        """Phase margin in degrees (``nan`` when no margins were computed)."""
        return float(self.margins.pm_deg) if self.margins is not None else float("nan")


@dataclass(frozen=True)
class ReductionTable:
    """Reduced controllers of every order ``1 … n`` (``n`` the full order, the design itself).

    Attributes
    ----------
    rows : tuple of ReducedController
        By increasing order; the last row is the full-order controller.
    lowest_order_within : int or None
        The lowest order whose verified γ is within :data:`TABLE_GAMMA_RTOL` (5 %) of the full-order γ
        (stable rows only); ``None`` if none is.
    full_gamma : float
        The full-order γ.
    """

    rows: tuple
    lowest_order_within: int | None
    full_gamma: float

    def as_dicts(self) -> list[dict]:
        """``[{"order", "gamma", "gm_db", "pm_deg", "status"}, ...]``."""
        return [{"order": r.order, "gamma": r.gamma, "gm_db": r.gm_db, "pm_deg": r.pm_deg, "status": r.status}
                for r in self.rows]


def _is_discrete(sys: Any) -> bool:
    dt = getattr(sys, "dt", None)
    return dt is not None and dt is not True and dt is not False and float(dt) > 0


def _mats(K: ct.StateSpace) -> tuple[np.ndarray, ...]:
    return tuple(np.asarray(M, dtype=float) for M in (K.A, K.B, K.C, K.D))


def coprime_factors(K: ct.StateSpace) -> ct.StateSpace:
    """Normalised left coprime factors ``[Ñ M̃]`` of a continuous ``K`` (``K = M̃⁻¹Ñ``; module docstring).

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> NM = coprime_factors(ct.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]]))   # K = 1/(s − 1), unstable
    >>> bool(np.all(np.linalg.eigvals(NM.A).real < 0)), NM.ninputs
    (True, 2)
    """
    A, B, C, D = _mats(K)
    p, m = D.shape
    R = np.eye(p) + D @ D.T
    Rt = np.eye(m) + D.T @ D
    Ri = np.linalg.inv(R)
    Abar = A - B @ np.linalg.solve(Rt, D.T @ C)
    # filter ARE in the form of scipy's solve_continuous_are (dual: Aᵀ ↔ A, C ↔ B)
    Z = sla.solve_continuous_are(Abar.T, C.T, B @ np.linalg.solve(Rt, B.T), R)
    L = -(B @ D.T + Z @ C.T) @ Ri
    Rh = sla.sqrtm(Ri).real
    return ct.ss(A + L @ C, np.hstack([B + L @ D, L]), Rh @ C, Rh @ np.hstack([D, np.eye(p)]))


def _balanced_truncation(A, B, C, order: int, dico: str) -> tuple[tuple, tuple, int]:
    from slycot import ab09md

    n, m = B.shape
    p = C.shape[0]
    alpha = 1.0 if dico == "D" else 0.0
    try:
        nr, Ar, Br, Cr, ns, hsv = ab09md(dico, "B", "N", n, m, p, A, B, C, alpha=alpha, nr=order, tol=0.0)
    except Exception as exc:  # slycot raises its own error classes with SLICOT's INFO text
        raise SolverError(f"SLICOT AB09MD failed on the controller: {exc}") from exc
    return (Ar[:nr, :nr], Br[:nr], Cr[:, :nr]), tuple(float(h) for h in np.asarray(hsv)[:ns]), n - ns


def _reduce_matrices(K: ct.StateSpace, order: int, method: str) -> tuple[ct.StateSpace, tuple, float, dict]:
    dt = K.dt if _is_discrete(K) else None
    if method == "balanced":
        A, B, C, D = _mats(K)
        (Ar, Br, Cr), hsv, n_unst = _balanced_truncation(A, B, C, order, "D" if dt else "C")
        n_stable_kept = Ar.shape[0] - n_unst
        err = 2.0 * float(sum(hsv[max(n_stable_kept, 0):]))
        Kr = ct.ss(Ar, Br, Cr, D, dt) if dt else ct.ss(Ar, Br, Cr, D)
        return Kr, hsv, err, {"unstable_states": n_unst}
    Kc = bilinear_to_continuous(K) if dt else K
    NM = coprime_factors(Kc)
    A, B, C, D = _mats(NM)
    (Ar, Br, Cr), hsv, _ = _balanced_truncation(A, B, C, order, "C")
    m = Kc.ninputs
    Bn, Bm = Br[:, :m], Br[:, m:]
    Dn, Dm = D[:, :m], D[:, m:]
    Dmi = np.linalg.inv(Dm)
    Kr = ct.ss(Ar - Bm @ Dmi @ Cr, Bn - Bm @ Dmi @ Dn, Dmi @ Cr, Dmi @ Dn)
    if dt:
        Kr = bilinear_to_discrete(Kr, float(dt))
    err = 2.0 * float(sum(hsv[Ar.shape[0]:]))
    return Kr, hsv, err, {"coprime_hsv_max": float(max(hsv)) if hsv else 0.0}


def _full_plant(design: Any, P: Any, nmeas: Any, ncon: Any, G: Any, W1: Any, W2: Any, W3: Any):
    """The generalized plant to verify on: a StateSpace with nmeas/ncon, a GeneralizedPlant, or G, W1, W2, W3."""
    discrete = _is_discrete(design.K)
    if P is not None:
        if hasattr(P, "P") and hasattr(P, "nmeas") and hasattr(P, "ncon"):
            return P.P, P.nmeas, P.ncon, getattr(P, "G", None)
        if not isinstance(P, ct.StateSpace):
            raise InputError(f"P must be a generalized plant (control.StateSpace with nmeas, ncon, or a "
                             f"GeneralizedPlant), not {type(P).__name__}")
        if nmeas is None or ncon is None:
            raise InputError("P given as a StateSpace needs nmeas and ncon")
        return P, int(nmeas), int(ncon), G
    if G is not None and W1 is not None:
        gp = discrete_generalized_plant(G, W1, W2, W3) if discrete else generalized_plant(G, W1, W2, W3)
        return gp.P, gp.nmeas, gp.ncon, G
    raise InputError("the full plant is needed to verify the reduced controller: give P (and nmeas, ncon), a "
                     "GeneralizedPlant, or G and W1 (W2, W3) of the mixsyn design")


def _verify(P, nmeas, ncon, K: ct.StateSpace) -> float:
    if _is_discrete(K):
        if not _is_discrete(P):
            raise InputError("the controller is discrete but the plant is continuous-time: give the sampled plant")
        return float(hinf_norm_discrete(closed_loop_discrete(P, K, nmeas, ncon))[0])
    if _is_discrete(P):
        raise InputError(f"plant and controller have different dt (P.dt={P.dt}, K continuous): use the same "
                         "time base")
    return float(hinf_norm(closed_loop(P, K, nmeas, ncon))[0])


def reduce(design: Any, order: int, method: str = "balanced", P: Any = None, nmeas: int | None = None,
           ncon: int | None = None, *, G: Any = None, W1: Any = None, W2: Any = None, W3: Any = None,
           bound: float | None = None) -> ReducedController:
    """Reduce a design's controller to ``order`` states and re-verify it on the full plant.

    Parameters
    ----------
    design : hinf_lmi.HinfDesign
        The full-order design (continuous or discrete controller).
    order : int
        ``1 ≤ order < design.K.nstates``.
    method : {"balanced", "coprime"}
        See the module docstring.
    P, nmeas, ncon : optional
        The full generalized plant (StateSpace with ``nmeas``, ``ncon``, or a ``GeneralizedPlant``).
    G, W1, W2, W3 : optional
        Alternatively the mixsyn data (the plant is rebuilt with :func:`hinf_lmi.generalized_plant`, or its
        discrete counterpart for a discrete design); ``G`` also gives the loop margins.
    bound : float, optional
        The γ the reduced controller must meet; default ``design.gamma_b``.

    Returns
    -------
    ReducedController

    Raises
    ------
    InputError
        ``order`` out of range or not an integer, unknown method, no plant, plant and controller with
        different time bases.
    SolverError
        SLICOT's AB09MD failed.

    Examples
    --------
    >>> import control as ct
    >>> import hinf_lmi
    >>> G, W1, W3 = ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), ct.tf([2.522], [1, 0.23])
    >>> d = hinf_lmi.mixsyn(G, W1, 0.1, W3)
    >>> r = reduce(d, 3, G=G, W1=W1, W2=0.1, W3=W3)
    >>> r.order, r.status, round(r.gamma, 2)
    (3, 'ok', 4.99)
    """
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    K = getattr(design, "K", None)
    if not isinstance(K, ct.StateSpace):
        raise InputError(f"design must be an HinfDesign (with a StateSpace K), not {type(design).__name__}")
    n = K.nstates
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)):
        raise InputError(f"order must be an integer, got {order!r}")
    if not 1 <= order < n:
        raise InputError(f"order={order} is out of range: the controller has {n} states, so give 1 ≤ order ≤ "
                         f"{n - 1}")
    Pf, nm, nc, Gm = _full_plant(design, P, nmeas, ncon, G, W1, W2, W3)
    if _is_discrete(Pf) != _is_discrete(K) or (_is_discrete(K) and not np.isclose(float(Pf.dt), float(K.dt))):
        raise InputError(f"plant and controller have different dt (P.dt={Pf.dt!r}, K.dt={K.dt!r}): verify a "
                         "discrete controller on the sampled plant and a continuous one on the continuous plant")
    Kr, hsv, err, diag = _reduce_matrices(K, int(order), method)
    gamma = _verify(Pf, nm, nc, Kr)
    bnd = float(design.gamma_b if bound is None else bound)
    if not np.isfinite(gamma):
        status = "unstable"
        diag["verification"] = "the reduced controller does not stabilise the full plant"
    elif gamma > bnd * (1 + GAMMA_VERIFY_RTOL):
        status = "exceeds_bound"
        diag["verification"] = f"achieved γ = {gamma:.6g} exceeds the bound {bnd:.6g}"
    else:
        status = "ok"
    marg = None
    if Gm is not None and Gm.ninputs == 1 and Gm.noutputs == 1:
        marg = margins_discrete(Gm, Kr) if _is_discrete(Kr) else margins(Gm, Kr)
    return ReducedController(order=Kr.nstates, K_red=Kr, gamma=gamma, bound=bnd, status=status, method=method,
                             margins=marg, hsv=hsv, error_bound=err, full_order=n, full_gamma=float(design.gamma),
                             diagnostics=diag)


def reduction_table(design: Any, G: Any, W1: Any, W2: Any = None, W3: Any = None, *,
                    method: str = "balanced") -> ReductionTable:
    """Order → achieved γ, GM, PM for every order ``1 … n`` of a mixsyn design, and the lowest order within 5 %.

    The full-order row is the design's own controller, verified the same way.

    Examples
    --------
    >>> import control as ct
    >>> import hinf_lmi
    >>> G, W1, W3 = ct.tf([0.0119], [1, 563.33, 1.809]), ct.tf([0.09, 1], [1, 0.2]), ct.tf([2.522], [1, 0.23])
    >>> t = reduction_table(hinf_lmi.mixsyn(G, W1, 0.1, W3), G, W1, 0.1, W3)
    >>> [r.order for r in t.rows], t.lowest_order_within
    ([1, 2, 3, 4], 1)
    """
    K = design.K
    n = K.nstates
    discrete = _is_discrete(K)
    gp = discrete_generalized_plant(G, W1, W2, W3) if discrete else generalized_plant(G, W1, W2, W3)
    rows = [reduce(design, k, method, gp.P, gp.nmeas, gp.ncon, G=G) for k in range(1, n)]
    g_full = _verify(gp.P, gp.nmeas, gp.ncon, K)
    marg = margins_discrete(G, K) if discrete else margins(G, K)
    status = "ok" if np.isfinite(g_full) and g_full <= design.gamma_b * (1 + GAMMA_VERIFY_RTOL) else "exceeds_bound"
    rows.append(ReducedController(order=n, K_red=K, gamma=g_full, bound=float(design.gamma_b), status=status,
                                  method="full", margins=marg, hsv=(), error_bound=0.0, full_order=n,
                                  full_gamma=float(design.gamma)))
    within = [r.order for r in rows if np.isfinite(r.gamma) and r.gamma <= (1 + TABLE_GAMMA_RTOL) * g_full]
    return ReductionTable(rows=tuple(rows), lowest_order_within=min(within) if within else None, full_gamma=g_full)
