"""LMI pole regions: intersections of a half-plane, a disk and a conic sector.

Reference: M. Chilali and P. Gahinet, "H∞ design with pole placement constraints: an LMI approach",
IEEE Trans. Automatic Control 41(3), 1996, 358–367.  An *LMI region* is a set

    D = {s ∈ ℂ : f_D(s) = L + s M + s̄ Mᵀ < 0}

with ``L`` symmetric (Definition 2.1); the eigenvalues of ``A`` lie in ``D`` iff there is ``X > 0`` with
``L ⊗ X + M ⊗ (A X) + Mᵀ ⊗ (A X)ᵀ < 0`` (Theorem 2.2).  Intersections of LMI regions are LMI regions
with block-diagonal ``L, M``.  The three elementary regions used here (Sec. II of the paper) are

* the half-plane ``Re s < −α``:                 ``L = 2α``, ``M = 1``;
* the disk ``|s + q| < r`` (centre ``−q``):     ``L = [[−r, q], [q, −r]]``, ``M = [[0, 1], [0, 0]]``;
* the sector ``|Im s| < tan θ · (−Re s)``:      ``L = 0``, ``M = [[sin θ, cos θ], [−cos θ, sin θ]]``,
  with ``θ = arccos ζ`` for a minimum damping ratio ``ζ``.

A :class:`PoleRegion` is always a *stability* region: it is the intersection of the given sets with the open
left half-plane (the synthesis demands closed-loop stability anyway), and it must be non-empty.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InputError

__all__ = ["PoleRegion"]

#: Relative margin by which :meth:`PoleRegion.shrunk` tightens a region for design (the achieved poles then pass the
#: membership test of the original region despite the solver's and the eigensolver's rounding).
DESIGN_MARGIN = 1e-4


def _finite_real(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"PoleRegion {name}={value!r} is not a real number: give a finite float")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"PoleRegion {name}={v} is not finite: give a finite float (or None for no constraint)")
    return v


@dataclass(frozen=True)
class PoleRegion:
    """Pole region ``{Re s < −alpha} ∩ {|s + center| < radius} ∩ {damping ratio > damping} ∩ {Re s < 0}``.

    Parameters
    ----------
    alpha : float or None
        Minimum decay rate: poles satisfy ``Re s < −alpha`` (``alpha ≥ 0``).  None: no half-plane constraint.
    radius : float or None
        Radius ``r > 0`` of the disk ``|s + q| < r``.  None: no disk.
    center : float
        ``q`` of the disk ``|s + q| < r``: the disk is centred at ``−q`` on the real axis (default 0, the disk
        ``|s| < r``, i.e. a bound on the natural frequency).  Only meaningful with ``radius``.
    damping : float or None
        Minimum damping ratio ``ζ ∈ [0, 1)``: the conic sector ``|arg(−s)| < θ`` with ``θ = arccos ζ``.
        None: no sector.

    Raises
    ------
    InputError
        A parameter is not finite, out of range, or the region is empty (names the culprit).

    Examples
    --------
    >>> r = PoleRegion(alpha=1.0, damping=0.7, radius=100.0)
    >>> r.contains([-2 + 1j, -2 - 1j, -50])
    True
    >>> r.contains([-0.5])
    False
    >>> [bool(b) for b in r.contains_each([-2 + 3j, -3])]
    [False, True]
    >>> PoleRegion.parse("alpha=1,damping=0.7") == PoleRegion(alpha=1.0, damping=0.7)
    True
    """

    alpha: float | None = None
    radius: float | None = None
    center: float = 0.0
    damping: float | None = None

    def __post_init__(self) -> None:
        alpha = None if self.alpha is None else _finite_real(self.alpha, "alpha")
        radius = None if self.radius is None else _finite_real(self.radius, "radius")
        center = _finite_real(self.center, "center")
        damping = None if self.damping is None else _finite_real(self.damping, "damping")
        object.__setattr__(self, "alpha", alpha)
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "damping", damping)
        if alpha is None and radius is None and damping is None:
            raise InputError("PoleRegion has no constraint: give alpha, radius or damping "
                             "(for no pole region pass region=None)")
        if alpha is not None and alpha < 0:
            raise InputError(f"PoleRegion alpha={alpha} is negative: the region must lie in the left half-plane; "
                             "give alpha >= 0")
        if damping is not None and not 0.0 <= damping < 1.0:
            raise InputError(f"PoleRegion damping={damping} is outside [0, 1): a damping ratio of 1 or more leaves "
                             "no open sector; give 0 <= damping < 1")
        if radius is None and center != 0.0:
            raise InputError(f"PoleRegion center={center} without radius: give radius as well (or drop center)")
        if radius is not None:
            if radius <= 0:
                raise InputError(f"PoleRegion radius={radius} is not positive: give radius > 0")
            # the region is convex and symmetric about the real axis, so it is non-empty iff it contains a real
            # point: (−q − r, −q + r) ∩ (−∞, −max(α, 0)) ≠ ∅  ⇔  q + r > max(α, 0)
            if center + radius <= 0:
                raise InputError(f"PoleRegion disk |s + {center:g}| < {radius:g} lies in the closed right half-plane "
                                 "(the region is empty): give center > -radius")
            if alpha is not None and center + radius <= alpha:
                raise InputError(f"PoleRegion alpha={alpha:g} >= center + radius = {center + radius:g}: the disk lies "
                                 "right of the half-plane Re s < -alpha (the region is empty); reduce alpha or "
                                 "enlarge/move the disk")

    # ------------------------------------------------------------------------------------------------------
    @classmethod
    def parse(cls, text: str) -> PoleRegion:
        """Parse the command-line form ``"alpha=1,damping=0.7,radius=3141.6,center=0"``.

        Raises
        ------
        InputError
            Unknown key, repeated key, missing ``=`` or a value that is not a number.
        """
        if not isinstance(text, str) or not text.strip():
            raise InputError(f"pole region {text!r} is empty: give e.g. 'alpha=1,damping=0.7,radius=3000'")
        keys = {"alpha", "radius", "center", "damping"}
        values: dict[str, float] = {}
        for item in text.split(","):
            item = item.strip()
            if "=" not in item:
                raise InputError(f"pole region item {item!r} has no '=': write key=value with key in {sorted(keys)}")
            key, _, val = (part.strip() for part in item.partition("="))
            if key not in keys:
                raise InputError(f"pole region key {key!r} is unknown: use {sorted(keys)}")
            if key in values:
                raise InputError(f"pole region key {key!r} is given twice")
            try:
                values[key] = float(val)
            except ValueError:
                raise InputError(f"pole region {key}={val!r} is not a number") from None
        return cls(**values)

    # ------------------------------------------------------------------------------------------------------
    @property
    def theta(self) -> float | None:
        """Half-angle ``θ = arccos(damping)`` of the sector (None without a sector)."""
        return None if self.damping is None else math.acos(self.damping)

    def characteristic(self) -> tuple[np.ndarray, np.ndarray]:
        """The LMI characteristic ``(L, M)``: the region is ``{s : L + s M + s̄ Mᵀ < 0}``.

        The open left half-plane (``L = 0, M = 1``) is included when there is no half-plane constraint.

        Examples
        --------
        >>> L, M = PoleRegion(alpha=2.0).characteristic()
        >>> L.tolist(), M.tolist()
        ([[4.0]], [[1.0]])
        """
        Ls, Ms = [np.array([[2.0 * (self.alpha or 0.0)]])], [np.array([[1.0]])]
        if self.radius is not None:
            r, q = self.radius, self.center
            Ls.append(np.array([[-r, q], [q, -r]]))
            Ms.append(np.array([[0.0, 1.0], [0.0, 0.0]]))
        if self.damping is not None:
            th = self.theta
            Ls.append(np.zeros((2, 2)))
            Ms.append(np.array([[math.sin(th), math.cos(th)], [-math.cos(th), math.sin(th)]]))
        size = sum(m.shape[0] for m in Ms)
        L, M = np.zeros((size, size)), np.zeros((size, size))
        k = 0
        for Lb, Mb in zip(Ls, Ms):
            m = Mb.shape[0]
            L[k:k + m, k:k + m], M[k:k + m, k:k + m] = Lb, Mb
            k += m
        return L, M

    def margins(self, poles: Any) -> np.ndarray:
        """Per pole, the smallest margin to the region boundary (positive inside), in the units of s.

        The margin is ``min(−Re s − α, r − |s + q|, sin θ·(−Re s) − cos θ·|Im s|)`` over the present constraints
        (the last one is the distance to the sector's edge), together with ``−Re s`` (open left half-plane).
        """
        p = np.atleast_1d(np.asarray(poles, dtype=complex)).ravel()
        m = -p.real - (self.alpha or 0.0)  # alpha >= 0, so this includes Re s < 0
        if self.radius is not None:
            m = np.minimum(m, self.radius - np.abs(p + self.center))
        if self.damping is not None:
            th = self.theta
            m = np.minimum(m, math.sin(th) * (-p.real) - math.cos(th) * np.abs(p.imag))
        return m

    def contains_each(self, poles: Any) -> np.ndarray:
        """Per-pole membership (boolean array): strictly inside the region."""
        return self.margins(poles) > 0

    def contains(self, poles: Any) -> bool:
        """True iff every pole lies strictly inside the region (an empty list is contained)."""
        return bool(np.all(self.contains_each(poles)))

    def __contains__(self, s: complex) -> bool:
        return self.contains([s])

    def shrunk(self, margin: float = DESIGN_MARGIN, scale: float = 1.0) -> PoleRegion:
        """A slightly smaller region used for design, so that rounding cannot push a pole out of ``self``.

        ``alpha`` grows by ``margin·max(alpha, scale)``, ``radius`` shrinks by the factor ``1 − margin`` and the
        damping ratio ``ζ`` grows to ``cos((1 − margin)·θ)``.  A missing half-plane becomes
        ``alpha = margin·scale`` (a small stability margin; ``scale`` is a frequency, e.g. the plant's slowest
        pole or 1).
        """
        alpha = self.alpha or 0.0
        alpha = alpha + margin * max(alpha, scale)
        if self.radius is not None and self.center + self.radius * (1 - margin) <= alpha:
            alpha = self.alpha or 0.0
        radius = None if self.radius is None else self.radius * (1 - margin)
        damping = None if self.damping is None else math.cos((1 - margin) * self.theta)
        return PoleRegion(alpha=alpha, radius=radius, center=self.center, damping=damping)

    def scaled(self, omega0: float) -> PoleRegion:
        """The region for the frequency-scaled variable ``s̃ = s / omega0`` (half-plane and disk scale, sector not)."""
        return PoleRegion(alpha=None if self.alpha is None else self.alpha / omega0,
                          radius=None if self.radius is None else self.radius / omega0,
                          center=self.center / omega0 if self.radius is not None else 0.0,
                          damping=self.damping)

    def describe(self) -> str:
        """A one-line description, e.g. ``"Re s < -1, |s| < 100, damping > 0.7"``."""
        parts = []
        if self.alpha is not None:
            parts.append(f"Re s < {-self.alpha:g}")
        if self.radius is not None:
            parts.append(f"|s + {self.center:g}| < {self.radius:g}" if self.center else f"|s| < {self.radius:g}")
        if self.damping is not None:
            parts.append(f"damping > {self.damping:g}")
        return ", ".join(parts)
