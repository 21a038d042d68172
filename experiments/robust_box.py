"""Certified robustness of the EHSS force loop over a box of bulk modulus and leakage.

The seed paper (``/work/shared/seed/paper.md``, Sec. 4-5) calls its mixed-sensitivity design (its Eq. 11 plant,
``‖[W1 S; W2 K S; W3 T]‖∞ ≤ γ``) robust; the sweeps of :mod:`experiments.sweep` test that on a grid.  Here the
claim is certified over the whole box ``βe ∈ [βe_min, βe_max]``, ``Ctm ∈ [Ctm_min, Ctm_max]`` with
:mod:`hinf_lmi.robust`.

Parametrisation.  In :func:`experiments.ehss.linearize` (the Jacobian of the corrected Eq. 6) the bulk modulus and
the leakage enter only through :math:`\\alpha = 4\\beta_e A/V_t`, :math:`\\gamma = 4 C_d \\beta_e w/(V_t\\sqrt\\rho)`
(both proportional to βe) and :math:`\\partial \\dot x_3/\\partial x_3 = -(4\\beta_e/V_t)(C_{tm} + K_c)`; at an
equilibrium holding the force F the spool opening is :math:`x_4 = \\beta x_3/(\\gamma r)` so that
:math:`K_c = C_{tm}\\,|x_3|\\,r'/r` is proportional to :math:`C_{tm}` (r the orifice root at :math:`x_3 = F/A`,
independent of βe and Ctm).  Hence the A matrix of the rigid-load (paper-calibrated) and of the mass-load
(:meth:`~experiments.ehss.EHSSParams.alleyne_hedrick`) models is affine in

.. math::

    \\theta_1 = \\beta_e, \\qquad \\theta_2 = \\beta_e C_{tm},

with ``B, C, D`` constant (the valve and the force output do not involve βe or Ctm).  The image of the box is
the convex trapezoid with the four corner images as vertices: for fixed :math:`\\theta_1 = \\beta_e`,
:math:`\\theta_2` runs over the segment :math:`[\\beta_e C_{min}, \\beta_e C_{max}]` between the two rays
:math:`\\theta_2 = C_{min}\\theta_1` and :math:`\\theta_2 = C_{max}\\theta_1`.  ``tests/test_robust.py`` checks both
statements against :func:`~experiments.ehss.linearize` at random points.

The generalized plant is assembled here (``augw`` convention of :func:`hinf_lmi.generalized_plant`, the weights'
realisations taken from it) rather than by :func:`hinf_lmi.generalized_plant`, which balances a stable plant's
realisation: balancing depends on θ and would destroy the affine dependence.  The plant states are scaled by one
fixed power-of-two diagonal matrix (pascals vs. 1e-14 m of spool travel) common to all θ.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control
import numpy as np
import scipy.linalg

import hinf_lmi
from experiments.designs import tuned_weights
from experiments.ehss import EHSSParams, linearize, operating_point
from hinf_lmi.errors import InputError
from hinf_lmi.robust import AffinePlantFamily, box_vertices, certify, certify_union, grid_worst_case, synthesize

__all__ = [
    "BULK_MODULUS_RANGE",
    "LEAKAGE_RANGE",
    "EHSSFamily",
    "RobustStudy",
    "box_grid",
    "box_pieces",
    "ehss_family",
    "run_robust_study",
    "write_robust_report",
]

#: Default bulk-modulus range [Pa].
BULK_MODULUS_RANGE = (0.2e9, 2.0e9)
#: Default leakage range [m^3/(s Pa)].
LEAKAGE_RANGE = (1e-14, 1e-12)


def _box(beta_range: Any, ctm_range: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    try:
        b0, b1 = (float(x) for x in beta_range)
        c0, c1 = (float(x) for x in ctm_range)
    except (TypeError, ValueError):
        raise InputError(f"beta_range and ctm_range must be pairs of numbers, got {beta_range!r}, {ctm_range!r}") \
            from None
    box_vertices([b0, c0], [b1, c1])  # raises on an inverted or non-finite box
    if b0 <= 0:
        raise InputError(f"beta_range starts at {b0!r} Pa; the bulk modulus must be > 0")
    if c0 < 0:
        raise InputError(f"ctm_range starts at {c0!r}; the leakage must be >= 0")
    return (b0, b1), (c0, c1)


def _augw(G: control.StateSpace, W1: control.StateSpace, W2: control.StateSpace | None,
          W3: control.StateSpace | None) -> control.StateSpace:
    """Mixed-sensitivity generalized plant of a SISO G, inputs [r; u], outputs [z1; z2; z3; e], states [G, W1, W2,
    W3] (the ``augw`` convention of :func:`hinf_lmi.generalized_plant`, without re-realising G)."""
    blocks = [G, W1] + [W for W in (W2, W3) if W is not None]
    n = [b.nstates for b in blocks]
    off = np.concatenate([[0], np.cumsum(n)])
    N = int(off[-1])
    Ag, Bg, Cg, Dg = (np.asarray(M, dtype=float) for M in (G.A, G.B, G.C, G.D))
    Bg, Cg, Dg = Bg.reshape(-1, 1), Cg.reshape(1, -1), Dg.reshape(1, 1)
    nz = 1 + (W2 is not None) + (W3 is not None)
    A = np.zeros((N, N))
    B = np.zeros((N, 2))
    C = np.zeros((nz + 1, N))
    D = np.zeros((nz + 1, 2))
    g = slice(off[0], off[1])
    A[g, g] = Ag
    B[g, 1:] = Bg
    C[nz, g] = -Cg
    D[nz, 0] = 1.0
    D[nz, 1:] = -Dg

    def mats(W):
        return [np.asarray(M, dtype=float).reshape(s) for M, s in
                ((W.A, (W.nstates, W.nstates)), (W.B, (W.nstates, 1)), (W.C, (1, W.nstates)), (W.D, (1, 1)))]

    A1, B1, C1, D1 = mats(W1)
    s1 = slice(off[1], off[2])
    A[s1, s1] = A1
    A[s1, g] = -B1 @ Cg
    B[s1, 0:1] = B1
    B[s1, 1:] = -B1 @ Dg
    C[0, s1] = C1
    C[0:1, g] = -D1 @ Cg
    D[0, 0] = D1.item()
    D[0:1, 1:] = -D1 @ Dg
    row, k = 1, 2
    if W2 is not None:
        A2, B2, C2, D2 = mats(W2)
        s2 = slice(off[k], off[k + 1])
        A[s2, s2] = A2
        B[s2, 1:] = B2
        C[row, s2] = C2
        D[row, 1:] = D2
        row, k = row + 1, k + 1
    if W3 is not None:
        A3, B3, C3, D3 = mats(W3)
        s3 = slice(off[k], off[k + 1])
        A[s3, s3] = A3
        A[s3, g] = B3 @ Cg
        B[s3, 1:] = B3 @ Dg
        C[row, s3] = C3
        C[row:row + 1, g] = D3 @ Cg
        D[row:row + 1, 1:] = D3 @ Dg
    return control.ss(A, B, C, D)


@dataclass(frozen=True)
class EHSSFamily:
    """The EHSS mixed-sensitivity generalized plant over a (βe, Ctm) box, as an affine family in θ = (βe, βe·Ctm).

    Attributes
    ----------
    family : hinf_lmi.robust.AffinePlantFamily
        Vertices: the images of the box corners (βe_min, Ctm_min), (βe_min, Ctm_max), (βe_max, Ctm_min),
        (βe_max, Ctm_max).
    nmeas, ncon : int
        1 and 1.
    params : EHSSParams
        The base parameters (βe and Ctm replaced by the box values).
    force : float
        Operating-point force [N].
    beta_range, ctm_range : tuple of float
        The box.
    weights : dict
        W1, W2, W3 (transfer functions).
    state_scale : numpy.ndarray
        The fixed diagonal scaling of the plant states (x_scaled = x / state_scale).
    """

    family: AffinePlantFamily
    nmeas: int
    ncon: int
    params: EHSSParams
    force: float
    beta_range: tuple
    ctm_range: tuple
    weights: dict
    state_scale: np.ndarray
    _wss: tuple = field(repr=False, default=())

    def plant(self, beta_e: float, ctm: float) -> control.StateSpace:
        """The EHSS linearization at (βe, Ctm) in the family's scaled state coordinates (from linearize)."""
        p = dataclasses.replace(self.params, beta_e=float(beta_e), Ctm=float(ctm))
        G = linearize(p, *operating_point(p, self.force))
        sc = self.state_scale
        return control.ss(np.asarray(G.A) / sc[:, None] * sc[None, :], np.asarray(G.B) / sc[:, None],
                          np.asarray(G.C) * sc[None, :], G.D)

    def generalized(self, beta_e: float, ctm: float) -> control.StateSpace:
        """The generalized plant at (βe, Ctm) assembled from :meth:`plant` (not from the affine model)."""
        return _augw(self.plant(beta_e, ctm), *self._wss)

    @staticmethod
    def theta(beta_e: Any, ctm: Any) -> np.ndarray:
        """θ = (βe, βe·Ctm) (broadcasts; last axis holds the two coordinates)."""
        b = np.asarray(beta_e, dtype=float)
        return np.stack([b, b * np.asarray(ctm, dtype=float)], axis=-1)


def ehss_family(beta_range: Any = BULK_MODULUS_RANGE, ctm_range: Any = LEAKAGE_RANGE, *,
                params: EHSSParams | None = None, weights: dict | None = None, force: float = 0.0) -> EHSSFamily:
    """Build the affine family of the EHSS generalized plant over the (βe, Ctm) box.

    Parameters
    ----------
    beta_range, ctm_range : pair of float
        The box; default :data:`BULK_MODULUS_RANGE`, :data:`LEAKAGE_RANGE`.
    params : EHSSParams, optional
        Base parameters (default :meth:`EHSSParams.paper_calibrated`, rigid load).  A mass load gives the 4-state
        physical model.
    weights : dict, optional
        ``{"W1", "W2", "W3"}`` (default :func:`experiments.designs.tuned_weights`).
    force : float
        Operating-point force [N] (default 0, the paper's linearization point).

    Returns
    -------
    EHSSFamily

    Raises
    ------
    InputError
        Inverted/empty or nonphysical box; :meth:`AffinePlantFamily.fit` raises if the generalized plant turned out
        not to be affine in θ.
    """
    (b0, b1), (c0, c1) = _box(beta_range, ctm_range)
    p = EHSSParams.paper_calibrated() if params is None else params
    if not isinstance(p, EHSSParams):
        raise InputError(f"params must be an EHSSParams, got {type(p).__name__}")
    w = tuned_weights() if weights is None else dict(weights)
    missing = {"W1"} - set(w)
    if missing:
        raise InputError("weights must contain W1 (and optionally W2, W3)")
    bc, cc = math.sqrt(b0 * b1), math.sqrt(max(c0, 1e-300) * c1) if c0 > 0 else 0.5 * (c0 + c1)
    pc = dataclasses.replace(p, beta_e=bc, Ctm=cc)
    Gc = linearize(pc, *operating_point(pc, force))
    n = Gc.nstates
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = np.abs(np.asarray(Gc.A))
    M[:n, n] = np.abs(np.asarray(Gc.B)).sum(axis=1)
    M[n, :n] = np.abs(np.asarray(Gc.C)).sum(axis=0)
    _, (sc, _) = scipy.linalg.matrix_balance(M, permute=False, separate=True)
    sc = sc[:n] / sc[n]   # powers of two: balances A against B and C with unit input/output scale
    gp = hinf_lmi.generalized_plant(Gc, w["W1"], w.get("W2"), w.get("W3"))
    wss = (gp.W1, gp.W2, gp.W3)
    proto = EHSSFamily(family=None, nmeas=1, ncon=1, params=p, force=float(force), beta_range=(b0, b1),  # type: ignore
                       ctm_range=(c0, c1), weights=w, state_scale=sc, _wss=wss)

    def plant_of(theta: np.ndarray) -> control.StateSpace:
        return proto.generalized(theta[0], theta[1] / theta[0])

    corners = [(b0, c0), (b0, c1), (b1, c0), (b1, c1)]
    verts = np.unique(np.array([EHSSFamily.theta(b, c) for b, c in corners]), axis=0)
    fam = AffinePlantFamily.fit(plant_of, verts, names=("beta_e", "beta_e*Ctm"),
                                check_points=EHSSFamily.theta(math.sqrt(b0 * b1), 0.5 * (c0 + c1))[None, :])
    return dataclasses.replace(proto, family=fam)


def box_grid(ef: EHSSFamily, n: int = 50) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(beta_values, ctm_values, theta_points)``: an n×n log-spaced grid of the box (corners included) and its θ
    points in row-major order (βe index first)."""
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InputError(f"the grid size must be a positive integer, got {n!r}")
    n = int(n)
    (b0, b1), (c0, c1) = ef.beta_range, ef.ctm_range
    bv = np.geomspace(b0, b1, n) if b1 > b0 else np.array([b0])
    cv = (np.geomspace(c0, c1, n) if c0 > 0 else np.linspace(c0, c1, n)) if c1 > c0 else np.array([c0])
    B, C = np.meshgrid(bv, cv, indexing="ij")
    return bv, cv, EHSSFamily.theta(B.ravel(), C.ravel())


def box_pieces(ef: EHSSFamily, n: int = 2) -> list[AffinePlantFamily]:
    """Families of the n×n log-spaced sub-boxes of the (βe, Ctm) box.

    Their θ-images are the convex quadrilaterals with the sub-box corner images as vertices (the argument of the
    module docstring applies to each sub-box), and they cover the image of the box because the map
    (βe, Ctm) → (βe, βe·Ctm) is onto: a valid partition for :func:`hinf_lmi.robust.certify_union`.
    """
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InputError(f"the number of pieces per axis must be a positive integer, got {n!r}")
    (b0, b1), (c0, c1) = ef.beta_range, ef.ctm_range
    bs = np.geomspace(b0, b1, int(n) + 1) if b1 > b0 else np.array([b0, b0])
    cs = (np.geomspace(c0, c1, int(n) + 1) if c0 > 0 else np.linspace(c0, c1, int(n) + 1)) if c1 > c0 \
        else np.array([c0, c0])
    out = []
    for i in range(len(bs) - 1):
        for j in range(len(cs) - 1):
            corners = [(bs[i], cs[j]), (bs[i], cs[j + 1]), (bs[i + 1], cs[j]), (bs[i + 1], cs[j + 1])]
            v = np.unique(np.array([EHSSFamily.theta(b, c) for b, c in corners]), axis=0)
            out.append(AffinePlantFamily(ef.family.nominal, ef.family.coefficients, v, names=ef.family.names))
    return out


# ======================================================================================================================
# the study
# ======================================================================================================================
@dataclass(frozen=True)
class RobustStudy:
    """Result of :func:`run_robust_study` (computation only; :func:`write_robust_report` writes it).

    Attributes
    ----------
    ehss : EHSSFamily
    nominal : hinf_lmi.HinfDesign
        ``mixsyn(G0, W1, W2, W3)`` at the base parameters.
    nominal_certificates : dict
        The nominal controller's certificates over the box: ``quadratic``, ``pdlf``, ``polytopic`` (grid_n × grid_n
        grid worst included) and ``polytopic_union`` (pieces).
    corner_gamma_opt : dict
        Riccati optimal γ at each corner ``(βe, Ctm)``.
    worst_corner : tuple
        The corner with the largest optimal γ.
    worst_corner_design : hinf_lmi.HinfDesign
    worst_corner_grid_worst : float
        Grid worst case of the worst-corner design over the box.
    robust : hinf_lmi.robust.RobustDesign
        The robust synthesis result (``robust.lower_bound`` is LB, ``robust.ratio`` is γ_wc / LB).
    robust_grid_worst : float
        The robust controller's worst case over the grid_n × grid_n grid.
    robust_refined : hinf_lmi.robust.RobustCertificate
        Its piecewise certificate on refine_n × refine_n sub-boxes (finer than the synthesis used).
    grid : dict
        ``beta``, ``ctm`` axes and per-controller maps ``gamma``, ``pm_deg``, ``S0`` (arrays of shape (nβ, nC)).
    timings : dict
        Seconds per stage.
    """

    ehss: EHSSFamily
    nominal: Any
    nominal_certificates: dict
    corner_gamma_opt: dict
    worst_corner: tuple
    worst_corner_design: Any
    worst_corner_grid_worst: float
    robust: Any
    robust_grid_worst: float
    robust_refined: Any
    grid: dict
    timings: dict


def _loop_maps(ef: EHSSFamily, K: control.StateSpace, bv: np.ndarray, cv: np.ndarray) -> dict[str, np.ndarray]:
    gam = np.empty((bv.size, cv.size))
    pm = np.empty_like(gam)
    s0 = np.empty_like(gam)
    for i, b in enumerate(bv):
        for j, c in enumerate(cv):
            G = ef.plant(b, c)
            gam[i, j] = hinf_lmi.hinf_norm(hinf_lmi.closed_loop(ef.generalized(b, c), K, 1, 1))[0]
            m = hinf_lmi.margins(G, K, disk=False)
            pm[i, j] = m.pm_deg
            S = hinf_lmi.loop_functions(G, K).S
            s0[i, j] = abs(complex(np.squeeze(S(0.0)))) if m.stable else math.inf
    return {"gamma": gam, "pm_deg": pm, "S0": s0}


def run_robust_study(beta_range: Any = BULK_MODULUS_RANGE, ctm_range: Any = LEAKAGE_RANGE, *, grid_n: int = 50,
                     map_n: int = 15, lb_n: int = 5, pieces_n: int = 2, refine_n: int = 4, iterations: int = 2,
                     maxfev: int = 1500, params: EHSSParams | None = None) -> RobustStudy:
    """Certify the nominal tuned design over the box, compare with per-corner designs, synthesise a robust one.

    Parameters
    ----------
    beta_range, ctm_range : pair of float
        The box (default βe ∈ [0.2, 2] GPa, Ctm ∈ [1e-14, 1e-12] m³/(s·Pa)).
    grid_n : int
        The lower-bound grid of the certificates of the nominal and robust controllers is grid_n × grid_n
        (log-spaced, corners included).
    map_n : int
        Resolution of the γ / PM / |S(0)| maps (map_n × map_n).
    lb_n : int
        LB = max of the per-point Riccati optimum over an lb_n × lb_n grid (corners included).
    pieces_n : int
        The robust synthesis certifies on pieces_n × pieces_n sub-boxes (:func:`box_pieces`).
    refine_n : int
        The final robust controller is also certified on refine_n × refine_n sub-boxes (tighter, slower).
    iterations, maxfev : int
        Robust-synthesis rounds and evaluations per round (:func:`hinf_lmi.robust.synthesize`).
    params : EHSSParams, optional
        Base parameters (default paper-calibrated).

    Returns
    -------
    RobustStudy
    """
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    ef = ehss_family(beta_range, ctm_range, params=params)
    fam = ef.family
    w = ef.weights
    base = ef.params
    G0 = linearize(base, *operating_point(base, ef.force))
    nominal = hinf_lmi.mixsyn(G0, w["W1"], w.get("W2"), w.get("W3"))
    timings["setup"] = time.perf_counter() - t0
    _, _, gpts = box_grid(ef, grid_n)
    pcs = box_pieces(ef, pieces_n)
    certs = {}
    for m in ("quadratic", "pdlf", "polytopic"):
        t = time.perf_counter()
        certs[m] = certify(nominal.K, fam, 1, 1, method=m, grid=gpts)
        timings[f"nominal_{m}"] = time.perf_counter() - t
    t = time.perf_counter()
    certs["polytopic_union"] = certify_union(nominal.K, pcs, 1, 1, method="polytopic", grid=3)
    timings["nominal_polytopic_union"] = time.perf_counter() - t
    # per-corner Riccati designs
    t = time.perf_counter()
    (b0, b1), (c0, c1) = ef.beta_range, ef.ctm_range
    corners = sorted({(b0, c0), (b0, c1), (b1, c0), (b1, c1)})
    designs = {bc: hinf_lmi.hinfsyn(ef.generalized(*bc), 1, 1, method="riccati") for bc in corners}
    copt = {bc: float(d.gamma_opt) for bc, d in designs.items()}
    worst = max(copt, key=copt.get)
    wd = designs[worst]
    wgrid = grid_worst_case(wd.K, fam, 1, 1, gpts)
    timings["corner_designs"] = time.perf_counter() - t
    # robust synthesis from the worst-corner design
    t = time.perf_counter()
    _, _, lbpts = box_grid(ef, lb_n)
    rd = synthesize(fam, 1, 1, K0=wd.K, iterations=iterations, pieces=pcs, maxfev=maxfev, grid=3,
                    lb_grid=lbpts, final_methods=("quadratic", "pdlf", "polytopic"))
    timings["robust_synthesis"] = time.perf_counter() - t
    t = time.perf_counter()
    rgrid = grid_worst_case(rd.K, fam, 1, 1, gpts)
    timings["robust_grid"] = time.perf_counter() - t
    t = time.perf_counter()
    refined = certify_union(rd.K, box_pieces(ef, refine_n), 1, 1, method="polytopic", grid=3)
    timings["robust_refined_certificate"] = time.perf_counter() - t
    t = time.perf_counter()
    bv, cv, _ = box_grid(ef, map_n)
    maps = {"beta": bv, "ctm": cv, "nominal": _loop_maps(ef, nominal.K, bv, cv),
            "robust": _loop_maps(ef, rd.K, bv, cv)}
    timings["maps"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    return RobustStudy(ehss=ef, nominal=nominal, nominal_certificates=certs, corner_gamma_opt=copt,
                       worst_corner=worst, worst_corner_design=wd, worst_corner_grid_worst=float(wgrid.worst),
                       robust=rd, robust_grid_worst=float(rgrid.worst), robust_refined=refined, grid=maps,
                       timings=timings)


def _summary(r: RobustStudy) -> dict[str, Any]:
    rd = r.robust

    def f(x: float) -> float | str:
        return float(x) if np.isfinite(x) else str(x)

    def cert(c: Any) -> dict[str, Any]:
        return {"status": c.status, "gamma_wc": f(c.gamma_wc), "grid_worst": f(c.grid_worst), "n_grid": c.n_grid,
                "conservatism": f(c.conservatism), "certified_set": c.certified_set,
                "time_s": float(c.timings.get("total", math.nan))}

    return {
        "box": {"beta_e_Pa": list(r.ehss.beta_range), "Ctm_m3_per_s_Pa": list(r.ehss.ctm_range),
                "params": r.ehss.params.name, "force_N": r.ehss.force},
        "nominal": {"gamma_nominal_plant": f(r.nominal.gamma),
                    "certificates": {m: cert(c) for m, c in r.nominal_certificates.items()}},
        "corner_gamma_opt": {f"{b:.4g},{c:.4g}": g for (b, c), g in r.corner_gamma_opt.items()},
        "worst_corner": list(r.worst_corner), "worst_corner_grid_worst": f(r.worst_corner_grid_worst),
        "robust": {"gamma_wc": f(min(rd.gamma_wc, r.robust_refined.gamma_wc)),
                   "certificates": dict({m: cert(c) for m, c in rd.certificates.items()},
                                        refined_union=cert(r.robust_refined)),
                   "ratio_refined_to_lb": f(min(rd.gamma_wc, r.robust_refined.gamma_wc) / rd.lower_bound),
                   "grid_worst": f(r.robust_grid_worst), "lower_bound": f(rd.lower_bound),
                   "ratio_to_lb": f(rd.ratio), "status": rd.status, "iterations": rd.iterations,
                   "history": [float(x) for x in rd.history], "controller_order": int(rd.K.nstates),
                   "timings_s": {k: float(v) for k, v in rd.timings.items()}},
        "timings_s": {k: float(v) for k, v in r.timings.items()},
    }


def write_robust_report(result: RobustStudy, out_dir: str | os.PathLike) -> dict[str, Path]:
    """Write ``robust_box.json`` (the numbers) and ``robust_maps.png`` (γ, PM, |S(0)| over the box, nominal vs
    robust controller) into ``out_dir`` (created if needed).  Returns the paths."""
    if not isinstance(result, RobustStudy):
        raise InputError(f"result must be a RobustStudy (from run_robust_study), got {type(result).__name__}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"out_dir {str(out)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    paths = {"json": out / "robust_box.json", "maps": out / "robust_maps.png"}
    paths["json"].write_text(json.dumps(_summary(result), indent=2, allow_nan=True) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = result.grid
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), constrained_layout=True)
    panels = (("gamma", "closed-loop γ (log10)", True), ("pm_deg", "phase margin [deg]", False),
              ("S0", "|S(0)| (log10)", True))
    for row, ctrl in enumerate(("nominal", "robust")):
        for col, (key, label, log) in enumerate(panels):
            Z = np.asarray(g[ctrl][key], dtype=float)
            Z = np.where(np.isfinite(Z), Z, np.nan)
            if log:
                Z = np.log10(Z)
            ax = axes[row, col]
            im = ax.pcolormesh(g["ctm"], g["beta"] / 1e9, Z, shading="nearest", cmap="viridis")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("Ctm [m³/(s·Pa)]")
            ax.set_ylabel("βe [GPa]")
            ax.set_title(f"{ctrl}: {label}")
            fig.colorbar(im, ax=ax)
    fig.savefig(paths["maps"], dpi=110)
    plt.close(fig)
    return paths
