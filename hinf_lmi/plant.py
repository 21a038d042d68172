"""The mixed-sensitivity generalized plant (augmented plant), with input validation.

Implements the augmentation used by the seed paper (Mixed Sensitivity H∞ Controller Design for Force Tracking
Control of an Electro-Hydraulic Servo System, §4.4 and its Fig. 5): the cost ``T_y1u1 = [W1·S; W2·K·S; W3·T]``
is the closed loop, from ``w = r`` to ``z = [W1·e; W2·u; W3·y]``, of the generalized plant

    z1 = W1·e,  z2 = W2·u,  z3 = W3·y,  e = w − y,  y = G·u,

with the controller ``u = K·e`` closing the loop from the measurement ``e``.  The convention is that of
MATLAB's and python-control's ``augw``/``mixsyn``.

Unlike ``control.augw`` this builds the state-space model block by block from individually *balanced*
realizations of G, W1, W2 and W3 (state order ``[G, W1, W2, W3]``), which keeps the entries of the
generalized plant within a few decades even for the seed paper's plant (poles at −563 and −0.0032,
gain 0.0119) — the first scaling step the LMI solver relies on.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from ._linalg import eigvals, gebal, lyap, poly_roots, trim_leading_zeros
from .checks import check_finite_tf, check_tf
from .errors import (
    DimensionError,
    DiscreteTimeError,
    ImaginaryAxisPoleError,
    ImproperWeightError,
    InputError,
    UnstableWeightError,
)
from .tolerances import IMAG_AXIS_RTOL, on_imaginary_axis

__all__ = ["HSV_RTOL", "GeneralizedPlant", "PlantBlocks", "as_statespace", "check_finite_tf", "check_plant_arguments",
           "generalized_plant", "plant_blocks", "split_plant"]

SystemLike = Any  # control.TransferFunction | control.StateSpace | float | numpy array


@dataclass(frozen=True)
class GeneralizedPlant:
    """The augmented plant ``P`` of a mixed-sensitivity problem and its partition.

    Attributes
    ----------
    P : control.StateSpace
        Inputs ``[w; u]`` (``w = r``), outputs ``[z1; z2; z3; e]``.  States ordered ``[G, W1, W2, W3]``.
    nmeas : int
        Number of measurements (the last ``nmeas`` outputs, ``e``).
    ncon : int
        Number of control inputs (the last ``ncon`` inputs, ``u``).
    G, W1, W2, W3 : control.StateSpace or None
        The (validated, possibly shifted) plant and weights as state-space models.
    omega_max : float
        ``max(1, largest |pole| or |zero| of G, W1, W2, W3)`` in rad/s: the bandwidth scale used to judge
        whether a controller pole is needlessly fast.
    state_blocks : dict
        Number of states of each block, ``{"G": n, "W1": n1, "W2": n2, "W3": n3}``.
    """

    P: ct.StateSpace
    nmeas: int
    ncon: int
    G: ct.StateSpace
    W1: ct.StateSpace
    W2: ct.StateSpace | None = None
    W3: ct.StateSpace | None = None
    omega_max: float = 1.0
    state_blocks: dict = field(default_factory=dict)

    def __iter__(self) -> Iterator[Any]:
        """Unpack as ``P, nmeas, ncon``."""
        return iter((self.P, self.nmeas, self.ncon))


@dataclass(frozen=True)
class PlantBlocks:
    """The partition of a generalized plant ``P`` with inputs ``[w; u]`` and outputs ``[z; y]``.

    ``ẋ = A x + B1 w + B2 u``, ``z = C1 x + D11 w + D12 u``, ``y = C2 x + D21 w + D22 u`` (float arrays).
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray

    @property
    def n(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    @property
    def nw(self) -> int:
        """Number of exogenous inputs w."""
        return self.B1.shape[1]

    @property
    def nu(self) -> int:
        """Number of control inputs u."""
        return self.B2.shape[1]

    @property
    def nz(self) -> int:
        """Number of performance outputs z."""
        return self.C1.shape[0]

    @property
    def ny(self) -> int:
        """Number of measurements y."""
        return self.C2.shape[0]

    @property
    def dims(self) -> tuple[int, int, int, int, int]:
        """``(n, nw, nu, nz, ny)``."""
        return (self.n, self.nw, self.nu, self.nz, self.ny)


def check_plant_arguments(P: Any, nmeas: Any, ncon: Any) -> None:
    """The checks every synthesis entry point makes on a generalized plant and its channel counts.

    Raises
    ------
    InputError
        Non-finite entries, non-integer counts, or counts that leave no exogenous input or performance output.
    """
    for M in (P.A, P.B, P.C, P.D):
        if not np.isfinite(np.asarray(M, dtype=float)).all():
            raise InputError("P has non-finite entries: give finite numbers")
    for label, k in (("nmeas", nmeas), ("ncon", ncon)):
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise InputError(f"{label} must be an integer (the number of measurements / controls), got {k!r}")
    if not (0 < ncon < P.ninputs and 0 < nmeas < P.noutputs):
        raise InputError(f"need 0 < ncon < {P.ninputs} and 0 < nmeas < {P.noutputs}; got ncon={ncon}, "
                         f"nmeas={nmeas}")


def split_plant(P: Any, nmeas: int, ncon: int) -> PlantBlocks:
    """Partition a generalized plant into its named blocks.

    Parameters
    ----------
    P : control.StateSpace
        Inputs ``[w; u]``, outputs ``[z; y]``.
    nmeas, ncon : int
        Numbers of measurements (last outputs) and controls (last inputs).

    Returns
    -------
    PlantBlocks

    Raises
    ------
    InputError
        If ``nmeas``/``ncon`` exceed the plant's outputs/inputs.

    Examples
    --------
    >>> import control as ct
    >>> b = split_plant(ct.ss([[-1.0]], [[1.0, 2.0]], [[1.0], [3.0]], [[0.0, 1.0], [1.0, 0.0]]), 1, 1)
    >>> b.nw, b.nu, b.nz, b.ny, float(b.B2[0, 0]), float(b.C2[0, 0])
    (1, 1, 1, 1, 2.0, 3.0)
    """
    return plant_blocks(P.A, P.B, P.C, P.D, nmeas, ncon)


def plant_blocks(A: Any, B: Any, C: Any, D: Any, nmeas: int, ncon: int) -> PlantBlocks:
    """:func:`split_plant` of the realisation ``(A, B, C, D)`` given as arrays (no ``StateSpace`` needed).

    Examples
    --------
    >>> b = plant_blocks([[-1.0]], [[1.0, 2.0]], [[1.0], [3.0]], [[0.0, 1.0], [1.0, 0.0]], 1, 1)
    >>> float(b.B2[0, 0]), float(b.D21[0, 0])
    (2.0, 1.0)
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    C = np.asarray(C, dtype=float)
    D = np.asarray(D, dtype=float)
    nw = B.shape[1] - ncon
    nz = C.shape[0] - nmeas
    if nw < 0 or nz < 0:
        raise InputError(f"nmeas={nmeas}, ncon={ncon} exceed the plant's {C.shape[0]} outputs / {B.shape[1]} inputs")
    return PlantBlocks(A=A, B1=B[:, :nw], B2=B[:, nw:], C1=C[:nz], C2=C[nz:], D11=D[:nz, :nw], D12=D[:nz, nw:],
                       D21=D[nz:, :nw], D22=D[nz:, nw:])


# ----------------------------------------------------------------------------------------------------------
# validation helpers
# ----------------------------------------------------------------------------------------------------------
def _is_continuous(sys: Any) -> bool:
    dt = getattr(sys, "dt", 0)
    return dt is None or dt == 0


def _poles_of(sys: ct.StateSpace) -> np.ndarray:
    if sys.nstates == 0:
        return np.zeros(0, dtype=complex)
    return eigvals(np.asarray(sys.A, dtype=float))


def _fmt_pole(p: complex) -> str:
    if abs(p.imag) <= 1e-12 * max(1.0, abs(p)):
        return f"{p.real:+.4g}"
    return f"{p.real:+.4g}{p.imag:+.4g}j"


def _shift_tf_poles(tf: ct.TransferFunction, eps: float, name: str) -> ct.TransferFunction:
    """Move imaginary-axis roots of every denominator of ``tf`` to real part ``-eps``."""
    nums, dens = [], []
    for i in range(tf.noutputs):
        nrow, drow = [], []
        for j in range(tf.ninputs):
            num = np.atleast_1d(np.asarray(tf.num[i][j], dtype=float))
            den = np.atleast_1d(np.asarray(tf.den[i][j], dtype=float))
            roots = np.roots(den)
            on_axis = on_imaginary_axis(roots)
            if np.any(on_axis):
                roots = np.where(on_axis, -eps + 1j * roots.imag, roots)
                den = np.real(np.poly(roots)) * den[0]
            nrow.append(num)
            drow.append(den)
        nums.append(nrow)
        dens.append(drow)
    return ct.tf(nums, dens)


def _check_proper_tf(tf: ct.TransferFunction, name: str) -> None:
    for i in range(tf.noutputs):
        for j in range(tf.ninputs):
            num = trim_leading_zeros(np.atleast_1d(np.asarray(tf.num[i][j], dtype=float)))
            den = trim_leading_zeros(np.atleast_1d(np.asarray(tf.den[i][j], dtype=float)))
            if den.size == 0:
                raise InputError(f"{name} has a zero denominator: give a valid transfer function")
            if num.size > den.size:
                raise ImproperWeightError(
                    f"{name} is improper (numerator degree {num.size - 1} > denominator degree "
                    f"{den.size - 1}): weights and plant must be proper; add poles beyond the bandwidth"
                )


def _siso_tf_matrices(tf: ct.TransferFunction) -> tuple[np.ndarray, ...]:
    """Controllable-canonical realization (A, B, C, D) of a proper SISO transfer function, diagonally balanced."""
    num = trim_leading_zeros(np.atleast_1d(np.asarray(tf.num[0][0], dtype=float)))
    den = trim_leading_zeros(np.atleast_1d(np.asarray(tf.den[0][0], dtype=float)))
    if num.size == 0:
        num = np.zeros(1)
    with np.errstate(all="ignore"):  # overflow shows as non-finite entries, reported by the caller by name
        num, den = num / den[0], den / den[0]
        n = den.size - 1
        num = np.concatenate([np.zeros(n + 1 - num.size), num])
        D = np.array([[num[0]]])
        if n == 0:
            return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), D
        A = np.zeros((n, n))
        A[0, :] = -den[1:]
        A[1:, :-1] = np.eye(n - 1)
        B = np.zeros((n, 1))
        B[0, 0] = 1.0
        C = (num[1:] - num[0] * den[1:]).reshape(1, n)
    if not all(np.isfinite(M).all() for M in (A, C, D)):
        return A, B, C, D
    # companion forms of badly scaled polynomials have entries spanning many decades: balance diagonally first
    return _diagonally_balanced(A, B, C, D)


def _diagonally_balanced(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(T⁻¹AT, T⁻¹B, CT, D)`` with T LAPACK dgebal's diagonal of powers of two (exact in floating point)."""
    Ab, t = gebal(A)
    return Ab, B / t[:, None], C * t[None, :], D


def _siso_tf_to_ss(tf: ct.TransferFunction) -> ct.StateSpace:
    """Controllable-canonical realization of a proper SISO transfer function (numpy only: fast)."""
    return ct.ss(*_siso_tf_matrices(tf))


#: Hankel singular values ``σ_i ≤ HSV_RTOL · σ_1`` mark states that are numerically non-minimal (neither
#: controllable nor observable to working precision).
HSV_RTOL = 1e-12


def _lyap_factor(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Cholesky factor L (``W = L Lᵀ``) of the solution of ``A W + W Aᵀ + B Bᵀ = 0`` (A stable), computed directly
    by Hammarling's method (SLICOT SB03OD): accurate where W is numerically singular and its Cholesky fails."""
    from slycot import sb03od

    n, m = B.shape
    Bp = np.zeros((n, max(n, m)))
    Bp[:, :m] = B
    U, scale = sb03od(n, m, A.copy(), np.zeros((n, n)), Bp, "C", trans="T")[:2]
    return np.triu(np.asarray(U)[:n, :n]) / scale


def _minimal_balanced(A: np.ndarray, B: np.ndarray, C: np.ndarray,
                      D: np.ndarray) -> tuple[np.ndarray, ...]:
    """Square-root balanced truncation (Laub et al. 1987; Antoulas 2005, §7.3) of the numerically non-minimal states.

    From Hammarling's Cholesky factors of the Gramians (:func:`_lyap_factor`), ``Loᵀ Lc = U Σ Vᵀ``; the states
    with ``σ_i > HSV_RTOL·σ_1`` are kept, balanced.  The removed states change the transfer function by at most
    ``2 Σ σ_removed ≤ 2 (n − k) · HSV_RTOL · ‖G‖∞`` (the balanced-truncation bound), i.e. at the level of the
    rounding errors of any realisation computed from the coefficients.
    """
    Lc = _lyap_factor(A, B)
    Lo = _lyap_factor(A.T, C.T)
    U, s, Vt = np.linalg.svd(Lo.T @ Lc)
    if not (s.size and s[0] > 0 and np.isfinite(s).all()):
        raise np.linalg.LinAlgError("no Hankel singular values")
    k = int(np.sum(s > HSV_RTOL * s[0]))
    sq = np.sqrt(s[:k])
    T = Lc @ Vt[:k].T / sq
    Ti = (U[:, :k] / sq).T @ Lo.T
    Ab, Bb, Cb = Ti @ A @ T, Ti @ B, C @ T
    if not (all(np.isfinite(M).all() for M in (Ab, Bb, Cb)) and np.max(eigvals(Ab).real) < 0):
        raise np.linalg.LinAlgError("truncated realisation not stable")
    return Ab, Bb, Cb, D


def _balanced_matrices(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                       poles: np.ndarray | None = None, *, minimal: bool = False) -> tuple[np.ndarray, ...]:
    """Balanced realization of a stable system, same I/O map; failing that, a diagonally balanced one.

    With ``minimal`` (a realization computed here from transfer-function coefficients) and numerically singular
    Gramians (Hankel singular values below ``HSV_RTOL·σ_1``: high-order plants, whose companion form is
    exponentially ill-conditioned and whose diagonal balancing leaves ``‖B‖·‖C‖`` spread over 10+ decades), the
    numerically non-minimal states are removed instead (:func:`_minimal_balanced`, an I/O change at rounding
    level).  A realization given by the user keeps its order.
    """
    try:
        if poles is None:
            poles = eigvals(A)
        if np.max(poles.real) >= 0:
            raise np.linalg.LinAlgError("not stable")
        Wc = lyap(A, -B @ B.T)
        Wo = lyap(A.T, -C.T @ C)
        Lc = np.linalg.cholesky((Wc + Wc.T) / 2)
        Lo = np.linalg.cholesky((Wo + Wo.T) / 2)
        U, s, Vt = np.linalg.svd(Lo.T @ Lc)
        if s[-1] <= HSV_RTOL * s[0]:
            raise np.linalg.LinAlgError("nearly non-minimal")
        sq = np.sqrt(s)
        T = Lc @ Vt.T / sq  # x = T x_bal
        Ti = (U / sq).T @ Lo.T
        return Ti @ A @ T, Ti @ B, C @ T, D
    except (np.linalg.LinAlgError, ValueError):
        pass
    if minimal and poles is not None and np.max(poles.real) < 0:
        try:
            return _minimal_balanced(A, B, C, D)
        except (np.linalg.LinAlgError, ValueError, ArithmeticError, RuntimeError):
            pass
    return _diagonally_balanced(A, B, C, D)


def _balanced(sys: ct.StateSpace) -> ct.StateSpace:
    """Balanced (or, failing that, diagonally balanced) realization of a stable system, same I/O map."""
    if sys.nstates == 0:
        return sys
    return ct.ss(*_balanced_matrices(*(np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))))


def _shift_imag_axis_eigs(A: np.ndarray, eps: float) -> np.ndarray:
    """``A − eps·P``, P the spectral projector onto the imaginary-axis eigenvalues: those move left by ``eps``
    (integrators to ``−eps``), the others and every residue stay, whatever the realisation.

    An ordered real Schur form ``A = Z [T11 T12; 0 T22] Zᵀ`` puts the imaginary-axis eigenvalues in ``T11``;
    the Sylvester equation ``T11 X − X T22 = −T12`` block-diagonalises it, and in that basis ``P`` is
    ``[I −X; 0 0]``.  Jordan blocks are shifted whole (a double integrator has no eigenvector basis, so an
    eigendecomposition would be wrong).
    """
    def on_axis(re: float, im: float) -> bool:
        return abs(re) <= IMAG_AXIS_RTOL * max(1.0, float(np.hypot(re, im)))

    T, Z, k = sla.schur(A, output="real", sort=on_axis)
    if not k:
        return A
    n = A.shape[0]
    Pt = np.zeros((n, n))
    Pt[:k, :k] = np.eye(k)
    if k < n:
        Pt[:k, k:] = -sla.solve_sylvester(T[:k, :k], -T[k:, k:], -T[:k, k:])
    return A - eps * (Z @ Pt @ Z.T)


def _check_realisation(name: str, *mats: Any) -> None:
    """A realisation computed from finite coefficients can still overflow (coefficients spanning ~600 decades)."""
    with np.errstate(all="ignore"):
        finite = all(np.isfinite(np.asarray(M, dtype=float)).all() for M in mats)
    if not finite:
        raise InputError(f"{name}'s state-space realisation overflows: its coefficients span too many orders of "
                         f"magnitude for floating point; rescale {name} (change the time, force or length units)")


def as_statespace(sys: SystemLike, name: str, *, weight: bool, integrator_shift: float | None = None
                  ) -> ct.StateSpace:
    """Validate one system (plant or weight) and return it as a continuous-time ``StateSpace``.

    Parameters
    ----------
    sys : TransferFunction, StateSpace, scalar or 2-D array
        The system; a scalar or array is a static gain.
    name : str
        Name used in error messages ("G", "W1", ...).
    weight : bool
        Weights must be stable; the plant may be unstable.
    integrator_shift : float, optional
        Move weight poles on the imaginary axis to ``-integrator_shift``.

    Returns
    -------
    control.StateSpace

    Raises
    ------
    DiscreteTimeError, ImproperWeightError, UnstableWeightError, ImaginaryAxisPoleError, InputError
    """
    if isinstance(sys, (int, float, np.integer, np.floating)) or (
        isinstance(sys, np.ndarray) and sys.ndim <= 2
    ):
        D = np.atleast_2d(np.asarray(sys, dtype=float))
        if not np.isfinite(D).all():
            raise InputError(f"{name} has non-finite entries: give finite numbers")
        return ct.ss(np.zeros((0, 0)), np.zeros((0, D.shape[1])), np.zeros((D.shape[0], 0)), D)
    if not isinstance(sys, (ct.TransferFunction, ct.StateSpace)):
        raise InputError(
            f"{name} must be a control.TransferFunction, control.StateSpace or a number, "
            f"not {type(sys).__name__}"
        )
    if not _is_continuous(sys):
        raise DiscreteTimeError(
            f"{name} is discrete-time (dt={sys.dt}): generalized_plant builds continuous-time plants; for a "
            "discrete-time design give every model the same dt to hinf_lmi.mixsyn (it designs in discrete time) or "
            "use hinf_lmi.discrete.discrete_generalized_plant"
        )
    if isinstance(sys, ct.TransferFunction):
        check_tf(sys, name)
        _check_proper_tf(sys, name)
        if weight and integrator_shift is not None:
            sys = _shift_tf_poles(sys, float(integrator_shift), name)
        if not weight and sys.ninputs == sys.noutputs == 1:
            return _siso_plant(sys, name)[0]
        ss = _siso_tf_to_ss(sys) if sys.ninputs == sys.noutputs == 1 else ct.ss(sys)
    else:
        for M in (sys.A, sys.B, sys.C, sys.D):
            if not np.isfinite(np.asarray(M, dtype=float)).all():
                raise InputError(f"{name} has non-finite state-space entries: give finite numbers")
        ss = ct.ss(sys.A, sys.B, sys.C, sys.D)
        if weight and integrator_shift is not None and ss.nstates:
            ss = ct.ss(_shift_imag_axis_eigs(np.asarray(ss.A, dtype=float), float(integrator_shift)),
                       ss.B, ss.C, ss.D)
    _check_realisation(name, ss.A, ss.B, ss.C, ss.D)
    if weight:
        for p in _poles_of(ss):
            tol = IMAG_AXIS_RTOL * max(1.0, abs(p))
            if abs(p.real) <= tol:
                raise ImaginaryAxisPoleError(
                    f"{name} has a pole on the imaginary axis at {_fmt_pole(p)}: weights must be strictly "
                    f"stable; pass integrator_shift=eps (e.g. 1e-4 × the crossover frequency) to move it to −eps"
                )
            if p.real > tol:
                raise UnstableWeightError(
                    f"{name} has a pole at {_fmt_pole(p)}: weights must be stable; mirror the pole into the "
                    "left half-plane (same magnitude response)"
                )
        ss = _balanced(ss)
    else:
        if ss.nstates and np.max(_poles_of(ss).real) < 0:
            ss = _balanced(ss)
    return ss


def _siso_plant(sys: ct.TransferFunction, name: str) -> tuple[ct.StateSpace, np.ndarray]:
    """A checked SISO plant's realisation (balanced when stable, one StateSpace: re-designs call this every time)
    and the eigenvalues of its companion matrix (the roots of the denominator)."""
    A, B, C, D = _siso_tf_matrices(sys)
    _check_realisation(name, A, B, C, D)
    poles = eigvals(A) if A.shape[0] else np.zeros(0)
    if poles.size and np.max(poles.real) < 0:
        A, B, C, D = _balanced_matrices(A, B, C, D, poles, minimal=True)
    return ct.ss(A, B, C, D), poles


def _plant_statespace(G: SystemLike) -> tuple[ct.StateSpace, float]:
    """:func:`as_statespace` of the plant and its pole/zero scale (:func:`_zeros_poles_scale`), the poles of a SISO
    transfer function computed once for both."""
    if not (isinstance(G, ct.TransferFunction) and G.ninputs == G.noutputs == 1 and _is_continuous(G)):
        return as_statespace(G, "G", weight=False), _zeros_poles_scale(G)
    check_tf(G, "G")
    _check_proper_tf(G, "G")
    Gs, poles = _siso_plant(G, "G")
    den = trim_leading_zeros(np.atleast_1d(np.asarray(G.den[0][0], dtype=float)))
    if _significant(den).size != den.size:
        return Gs, _zeros_poles_scale(G)     # a numerically zero leading coefficient: not the companion's poles
    return Gs, _roots_scale([poles, _entry_roots(G.num[0][0])])


#: Validated weights (and their pole/zero scales) by value: sweeps and weight searches re-design with the same
#: weights many times, and converting, checking and balancing a weight costs more than the rest of the plant.
_WEIGHT_CACHE: dict = {}
_WEIGHT_CACHE_SIZE = 256


def _value_key(sys: Any) -> tuple | None:
    """A hashable key for a system's *value* (coefficients or matrices), or None if it has no simple one."""
    if isinstance(sys, (int, float, np.integer, np.floating)):
        return ("gain", float(sys))
    if isinstance(sys, np.ndarray) and sys.ndim <= 2:
        return ("gain", sys.shape, np.asarray(sys, dtype=float).tobytes())
    if isinstance(sys, ct.TransferFunction):
        entries = tuple((np.asarray(sys.num[i][j], dtype=float).tobytes(),
                         np.asarray(sys.den[i][j], dtype=float).tobytes())
                        for i in range(sys.noutputs) for j in range(sys.ninputs))
        return ("tf", sys.noutputs, sys.ninputs, sys.dt, entries)
    if isinstance(sys, ct.StateSpace):
        mats = tuple((np.shape(M), np.asarray(M, dtype=float).tobytes()) for M in (sys.A, sys.B, sys.C, sys.D))
        return ("ss", sys.dt, mats)
    return None


def _weight(W: SystemLike, name: str, integrator_shift: float | None) -> tuple[ct.StateSpace, float]:
    """:func:`as_statespace` of a weight and its pole/zero scale, cached by value (errors are never cached)."""
    key = _value_key(W)
    if key is not None:
        key = (key, name, integrator_shift)
        hit = _WEIGHT_CACHE.get(key)
        if hit is not None:
            return hit
    out = (as_statespace(W, name, weight=True, integrator_shift=integrator_shift), _zeros_poles_scale(W))
    if key is not None:
        if len(_WEIGHT_CACHE) >= _WEIGHT_CACHE_SIZE:
            _WEIGHT_CACHE.pop(next(iter(_WEIGHT_CACHE)))
        _WEIGHT_CACHE[key] = out
    return out


def _is_zero_system(sys: ct.StateSpace) -> bool:
    """Whether the transfer function of ``sys`` is identically zero (no feedthrough and no controllable and
    observable path: every Markov parameter ``C Aᵏ B``, k < n, vanishes)."""
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    if D.any():
        return False
    M = B
    for _ in range(A.shape[0]):
        if (C @ M).any():
            return False
        M = A @ M
    return True


def _expand(W: ct.StateSpace | None, size: int, name: str) -> ct.StateSpace | None:
    """A 1×1 weight on a size-vector signal becomes diag(W, ..., W)."""
    if W is None:
        return None
    if W.noutputs == W.ninputs == size:
        return W
    if W.noutputs == W.ninputs == 1 and size > 1:
        return ct.append(*([W] * size))
    raise DimensionError(
        f"{name} is {W.noutputs}×{W.ninputs} but the signal it weights has {size} channel(s): "
        f"give a square {size}×{size} weight (or a scalar weight, applied to every channel)"
    )


def _significant(p: np.ndarray) -> np.ndarray:
    """The polynomial without leading coefficients below 1e-10 of its largest (numerically zero ones create spurious
    huge roots)."""
    if p.size > 1:
        big = np.max(np.abs(p))
        k = 0
        while k < p.size - 1 and abs(p[k]) <= 1e-10 * big:
            k += 1
        p = p[k:]
    return p


def _entry_roots(num: np.ndarray) -> np.ndarray:
    num = _significant(trim_leading_zeros(np.atleast_1d(np.asarray(num, dtype=float))))
    return poly_roots(num) if num.size > 1 else np.zeros(0)


def _roots_scale(roots: list) -> float:
    """``max(1, largest finite |root|)`` of the given root arrays."""
    mags = np.abs(np.concatenate(roots)) if roots else np.zeros(0)
    mags = mags[np.isfinite(mags)]
    return float(max(1.0, mags.max())) if mags.size else 1.0


def _zeros_poles_scale(*systems: Any) -> float:
    """``max(1, largest |pole| or finite |zero|)`` over the given systems (zeros of each SISO entry)."""
    scale = 1.0
    for s in systems:
        if s is None or isinstance(s, (int, float, np.integer, np.floating, np.ndarray)):
            continue
        tf = s if isinstance(s, ct.TransferFunction) else (ct.tf(s) if s.nstates else None)
        if tf is None:
            continue
        scale = max(scale, _roots_scale([_entry_roots(p) for i in range(tf.noutputs) for j in range(tf.ninputs)
                                         for p in (tf.num[i][j], tf.den[i][j])]))
    return float(scale)


def generalized_plant(G: SystemLike, W1: SystemLike, W2: SystemLike | None = None,
                      W3: SystemLike | None = None, *, integrator_shift: float | None = None
                      ) -> GeneralizedPlant:
    """Build and validate the mixed-sensitivity generalized plant (``augw`` convention).

    Parameters
    ----------
    G : TransferFunction or StateSpace
        The plant, ``y = G u``: continuous time, proper; may be unstable.  A stable SISO transfer function is
        realised balanced; when its Hankel singular values fall below ``HSV_RTOL·σ₁`` (high orders: a degree-48
        polynomial with poles over 2.5 decades keeps about 20 of them) the numerically non-minimal states are
        removed (``state_blocks["G"]`` is then below the degree; the transfer function changes by at most
        ``2·Σσ_removed``).  A StateSpace G keeps its order.
    W1 : TransferFunction, StateSpace or scalar
        Weight on the error ``e = r − y`` (shapes S); stable and proper.
    W2 : TransferFunction, StateSpace, scalar or None
        Weight on the control ``u`` (shapes K·S); stable and proper.
    W3 : TransferFunction, StateSpace, scalar or None
        Weight on the output ``y`` (shapes T); stable and proper.
    integrator_shift : float, optional
        If given, weight poles on the imaginary axis (integral action in W1) are moved to ``-integrator_shift``.
        Without it such a pole is an error: the generalized plant would not be stabilizable.

    Returns
    -------
    GeneralizedPlant
        ``P`` with inputs ``[w; u]``, outputs ``[z1; z2; z3; e]``, and ``nmeas``/``ncon``; unpacks as
        ``P, nmeas, ncon``.

    Raises
    ------
    DiscreteTimeError
        A system is discrete-time.
    ImproperWeightError
        A weight or the plant is improper.
    UnstableWeightError, ImaginaryAxisPoleError
        A weight has a pole in the closed right half-plane.
    DimensionError
        Dimensions do not match (weights must be square and match the plant's signals).
    InputError
        Non-finite coefficients, or W1 missing.

    Examples
    --------
    >>> import control as ct
    >>> G = ct.tf([0.0119], [1, 563.33, 1.809])
    >>> P, nmeas, ncon = generalized_plant(G, ct.tf([0.09, 1], [1, 0.2]), 0.1, ct.tf([2.522], [1, 0.23]))
    >>> P.ninputs, P.noutputs, nmeas, ncon
    (2, 4, 1, 1)
    """
    if W1 is None:
        raise InputError("W1 is required: mixed-sensitivity design needs a weight on S")
    if integrator_shift is not None and not (np.isfinite(integrator_shift) and integrator_shift > 0):
        raise InputError(f"integrator_shift must be a positive finite number, got {integrator_shift!r}")
    Gs, scale_g = _plant_statespace(G)
    p, m = Gs.noutputs, Gs.ninputs
    W1c, sc1 = _weight(W1, "W1", integrator_shift)
    W2c, sc2 = (None, 1.0) if W2 is None else _weight(W2, "W2", integrator_shift)
    W3c, sc3 = (None, 1.0) if W3 is None else _weight(W3, "W3", integrator_shift)
    W1s = _expand(W1c, p, "W1")
    W2s = _expand(W2c, m, "W2")
    W3s = _expand(W3c, p, "W3")
    for label, sys, remedy in (("G", Gs, "no controller can act on a plant with no input-output path: check the "
                                          "model's coefficients"),
                               ("W1", W1s, "the problem then has no tracking objective: give a weight on S that is "
                                           "large at low frequency")):
        if _is_zero_system(sys):
            raise InputError(f"{label} is identically zero: {remedy}")

    blocks = [("G", Gs), ("W1", W1s), ("W2", W2s), ("W3", W3s)]
    ns = {k: (0 if s is None else s.nstates) for k, s in blocks}
    n = sum(ns.values())
    off = {}
    acc = 0
    for k, _ in blocks:
        off[k] = acc
        acc += ns[k]
    nz1 = p
    nz2 = 0 if W2s is None else m
    nz3 = 0 if W3s is None else p
    nz = nz1 + nz2 + nz3
    A = np.zeros((n, n))
    B = np.zeros((n, p + m))  # inputs [w (p); u (m)]
    C = np.zeros((nz + p, n))
    D = np.zeros((nz + p, p + m))

    def sl(k: str) -> slice:
        return slice(off[k], off[k] + ns[k])

    Ag, Bg, Cg, Dg = (np.asarray(M, dtype=float).reshape(s) for M, s in
                      ((Gs.A, (ns["G"], ns["G"])), (Gs.B, (ns["G"], m)), (Gs.C, (p, ns["G"])), (Gs.D, (p, m))))
    w_cols = slice(0, p)
    u_cols = slice(p, p + m)
    # plant: x_g' = Ag x_g + Bg u ; y = Cg x_g + Dg u
    A[sl("G"), sl("G")] = Ag
    B[sl("G"), u_cols] = Bg
    # e = w - y = w - Cg x_g - Dg u  (measurement, last p outputs)
    C[nz:, sl("G")] = -Cg
    D[nz:, w_cols] = np.eye(p)
    D[nz:, u_cols] = -Dg
    # W1 driven by e
    A1, B1w, C1w, D1w = W1s.A, W1s.B, W1s.C, W1s.D
    A[sl("W1"), sl("W1")] = A1
    A[sl("W1"), sl("G")] = -B1w @ Cg
    B[sl("W1"), w_cols] = B1w
    B[sl("W1"), u_cols] = -B1w @ Dg
    C[0:nz1, sl("W1")] = C1w
    C[0:nz1, sl("G")] = -D1w @ Cg
    D[0:nz1, w_cols] = D1w
    D[0:nz1, u_cols] = -D1w @ Dg
    row = nz1
    if W2s is not None:
        A[sl("W2"), sl("W2")] = W2s.A
        B[sl("W2"), u_cols] = W2s.B
        C[row:row + nz2, sl("W2")] = W2s.C
        D[row:row + nz2, u_cols] = W2s.D
        row += nz2
    if W3s is not None:
        A3, B3, C3, D3 = W3s.A, W3s.B, W3s.C, W3s.D
        A[sl("W3"), sl("W3")] = A3
        A[sl("W3"), sl("G")] = B3 @ Cg
        B[sl("W3"), u_cols] = B3 @ Dg
        C[row:row + nz3, sl("W3")] = C3
        C[row:row + nz3, sl("G")] = D3 @ Cg
        D[row:row + nz3, u_cols] = D3 @ Dg
    P = ct.ss(A, B, C, D)
    return GeneralizedPlant(P=P, nmeas=p, ncon=m, G=Gs, W1=W1s, W2=W2s, W3=W3s,
                            omega_max=max(scale_g, sc1, sc2, sc3), state_blocks=ns)
