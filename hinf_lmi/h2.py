"""H2-optimal output-feedback synthesis: Riccati (SLICOT SB10HD) and LMI (Scherer, Gahinet & Chilali 1997).

* ``method="riccati"``: SLICOT SB10HD through ``slycot.sb10hd`` (as python-control's ``h2syn``), the H2-optimal
  controller from the two H2 Riccati equations (Zhou, Doyle & Glover, "Robust and Optimal Control", Thm 14.7);
  requires ``D11 = 0``, ``D12`` of full column rank and ``D21`` of full row rank.
* ``method="lmi"``: the output-feedback H2 LMIs of C. Scherer, P. Gahinet and M. Chilali, "Multiobjective
  output-feedback control via LMI optimization", IEEE TAC 42(7), 1997, in the change of variables
  ``(X, Y, K̂, L̂, M̂, N̂)`` with ``trace Q < ν²`` (see :mod:`hinf_lmi.multiobjective`, which solves them; the
  controller is strictly proper, ``DK = 0``, so ``Dcl = D11 + D12 DK D21 = 0`` needs ``D11 = 0``).

Convention: ``ν = ‖T_zw‖₂`` (the norm, not its square); the LMI objective is ``ν²``.  Every controller is verified
outside the method: closed-loop stability by ``hinf_lmi.is_stable`` and the achieved H2 norm by our Gramian
routine :func:`hinf_lmi.gramian.h2norm`, ``status == "ok"`` only when ``h2 ≤ bound·(1 + 1e-6)``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from .errors import InputError, RankConditionError, SolverError
from .gramian import h2norm
from .multiobjective import multiobjective_lmi, split_generalized_plant
from .norms import is_stable
from .verify import closed_loop

__all__ = ["H2_VERIFY_RTOL", "H2Design", "h2syn"]

#: Relative slack between the achieved H2 norm and the bound it was designed for.
H2_VERIFY_RTOL = 1e-6
#: Rank decisions on D12, D21 (relative to the largest singular value).
RANK_RTOL = 1e-10


@dataclass(frozen=True)
class H2Design:
    """A verified H2 design.

    Attributes
    ----------
    K : control.StateSpace
        The controller, ``u = K y``.
    nu_opt : float
        The optimum ``ν = ‖T_zw‖₂`` found by the method (LMI: stage-1 optimum; Riccati: the H2 norm of SB10HD's
        optimal controller by our Gramian routine).
    nu_bound : float
        The bound the controller was designed for (LMI: ``backoff``-relaxed stage-2 bound; Riccati: ``nu_opt``).
    h2 : float
        The achieved ``‖T_zw‖₂`` (Gramian routine; ``inf`` if unstable).
    closed_loop : control.StateSpace
    poles : numpy.ndarray
        Closed-loop poles.
    method : str
    status : str
        ``"ok"``, ``"unstable"`` or ``"bound_violated"``.
    diagnostics : dict
    timings : dict
        ``solve``, ``verify``, ``total`` seconds.
    """

    K: ct.StateSpace
    nu_opt: float
    nu_bound: float
    h2: float
    closed_loop: ct.StateSpace
    poles: np.ndarray
    method: str
    status: str
    diagnostics: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)

    @property
    def objective(self) -> float:
        """``ν_opt²``, the value of the LMI objective ``trace Q`` at the optimum."""
        return self.nu_opt ** 2

    @property
    def ok(self) -> bool:
        """True when the design passed verification."""
        return self.status == "ok"


def _rank(M: np.ndarray) -> int:
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > RANK_RTOL * max(1.0, s[0])))


def h2syn(P: Any, nmeas: int, ncon: int, *, method: str = "lmi", backoff: float = 1.0,
          recentre: int = 0, form: str = "auto") -> H2Design:
    """H2-optimal output-feedback controller for the generalized plant ``P`` (MATLAB's ``h2syn``).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w; u]``, outputs ``[z; y]``, with ``D11 = 0``.
    nmeas, ncon : int
        Numbers of measurements (last outputs) and controls (last inputs).
    method : {"lmi", "riccati"}
        See the module docstring.
    backoff : float
        LMI route only: the controller is designed for ``ν ≤ backoff·ν_opt`` (in ``[1, 2]``).  The default 1 takes
        the controller from the optimal LMI solution (one conic solve; the H2 optimum is attained, and the
        achieved norm is verified either way).
    recentre : int
        LMI route only: re-solves in coordinates centred on the previous solution (more accurate ``nu_opt``, one
        more conic solve each; see :func:`hinf_lmi.multiobjective.multiobjective_lmi`).
    form : {"auto", "sgc", "fi"}
        LMI route only: ``"sgc"`` the SGC output-feedback LMIs; ``"fi"`` the full-information LMIs with an exact
        observer (D21 invertible, A − B1 D21⁻¹ C2 stable); ``"auto"`` picks "fi" when it applies
        (``diagnostics["form"]`` says which).

    Returns
    -------
    H2Design

    Raises
    ------
    InputError
        Bad plant or arguments; ``D11 ≠ 0`` (the H2 norm of every closed loop would be infinite).
    RankConditionError
        ``method="riccati"`` and ``D12``/``D21`` rank deficient.
    SolverError, InfeasibleError
        The chosen method failed.

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0, 0], [0, 1.0], [1.0, 0]])
    >>> d1, d2 = h2syn(P, 1, 1, method="riccati"), h2syn(P, 1, 1, method="lmi")
    >>> round(d1.nu_opt, 4), round(d2.nu_opt, 4), d1.status, d2.status
    (0.6436, 0.6436, 'ok', 'ok')
    """
    t0 = time.perf_counter()
    if method not in ("lmi", "riccati"):
        raise InputError(f"method={method!r} is unknown: use 'lmi' or 'riccati'")
    data = split_generalized_plant(P, nmeas, ncon)
    if isinstance(P, ct.TransferFunction):
        P = ct.ss(P)
    n, nw, nu, nz, ny = data.dims
    if np.any(data.D11 != 0):
        i, j = np.argwhere(data.D11 != 0)[0]
        raise InputError(f"D11[{i}, {j}] = {data.D11[i, j]:g} is a direct feedthrough from w to z: the H2 norm of "
                         "every closed loop is infinite; make the performance output strictly proper in w")
    diag: dict = {}
    if method == "riccati":
        if _rank(data.D12) < nu:
            raise RankConditionError("D12 does not have full column rank (SB10HD needs a penalty on every control "
                                     "input in z)")
        if _rank(data.D21) < ny:
            raise RankConditionError("D21 does not have full row rank (SB10HD needs noise on every measurement)")
        import slycot

        A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
        try:
            AK, BK, CK, DK, rcond = slycot.sb10hd(n, nw + nu, nz + ny, nu, nmeas, A, B, C, D)
        except (ValueError, ArithmeticError) as exc:
            raise SolverError(f"SLICOT SB10HD failed: {exc}") from None
        diag["rcond"] = [float(r) for r in np.atleast_1d(rcond)]
        t_solve = time.perf_counter() - t0
        K = ct.ss(AK, BK, CK, DK)
        cl = closed_loop(P, K, nmeas, ncon)
        h2 = h2norm(cl)
        nu_opt = nu_bound = h2
        status = "ok" if is_stable(cl) and math.isfinite(h2) else "unstable"
    else:
        d = multiobjective_lmi(P, nmeas, ncon, h2_channel=(slice(None), slice(None)), objective="min_nu",
                               backoff=backoff, recentre=recentre, form=form)
        t_solve = d.timings["setup"] + d.timings["solve"]
        K, cl, nu_opt, nu_bound, h2 = d.K, d.closed_loop, d.nu_opt, d.nu_bound, d.nu
        diag.update(d.diagnostics)
        status = "ok" if d.stable else "unstable"
    t1 = time.perf_counter()
    stable = bool(is_stable(cl))
    if not stable:
        status = "unstable"
    elif not h2 <= nu_bound * (1 + H2_VERIFY_RTOL):
        status = "bound_violated"
        diag["verification"] = f"achieved ν = {h2:.6g} > bound {nu_bound:.6g}"
    poles = np.linalg.eigvals(np.asarray(cl.A)) if cl.nstates else np.zeros(0, dtype=complex)
    t_verify = time.perf_counter() - t1
    return H2Design(K=K, nu_opt=float(nu_opt), nu_bound=float(nu_bound), h2=float(h2), closed_loop=cl, poles=poles,
                    method=method, status=status, diagnostics=diag,
                    timings={"solve": t_solve, "verify": t_verify, "total": time.perf_counter() - t0})
