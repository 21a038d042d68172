"""H∞ norm of a discrete-time system through the bilinear (Möbius) map to continuous time.

For a discrete-time realisation ``(A, B, C, D)`` with sample time ``dt`` the map ``z = (1 + s)/(1 − s)``
(equivalently ``s = (z − 1)/(z + 1)``, Tustin with ``T = 2``) gives the continuous realisation

.. math::

    A_c = (A + I)^{-1}(A - I),\\quad B_c = \\sqrt{2}\\,(A + I)^{-1} B,\\quad
    C_c = \\sqrt{2}\\,C (A + I)^{-1},\\quad D_c = D - C (A + I)^{-1} B,

with ``H_c(s) = H_d((1 + s)/(1 − s))`` exactly (Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996,
§21.1; Green & Limebeer, *Linear Robust Control*, 1995, §B).  The map is a bijection of the imaginary axis
plus ``∞`` onto the unit circle (``s = jω ↦ e^{jθ}``, ``θ = 2 atan ω``, ``ω = ∞ ↦ z = −1``) and of the open
left half-plane onto the open unit disc (``|z| < 1 ⇔ Re s < 0``; the eigenvalues of ``A_c`` are the images
``(λ − 1)/(λ + 1)`` of those of ``A``).  Hence

.. math::

    \\sup_{\\theta} \\bar\\sigma(H_d(e^{j\\theta})) = \\sup_{\\omega \\in \\mathbb{R} \\cup \\{\\infty\\}}
    \\bar\\sigma(H_c(j\\omega)),

and ``A`` is Schur-stable iff ``A_c`` is Hurwitz: the discrete H∞ norm *is* the continuous H∞ norm of the
mapped system, which :func:`hinf_lmi.hinf_norm` (Bruinsma–Steinbuch 1990) computes.  The value at ``ω = ∞``
(``z = −1``, the Nyquist frequency) is ``σ̄(D_c)``, which the continuous routine includes.  An eigenvalue of
``A`` at ``−1`` makes ``A + I`` singular; it lies on the unit circle, so the system is then unstable and the
norm is ``inf``.

Schur stability is checked on ``A`` itself first (spectral radius, with the margin
:data:`SCHUR_RTOL`), so that an unstable system is never passed to the mapped computation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
import scipy.linalg

from .errors import DiscreteTimeError, InputError
from .norms import hinf_norm

#: Eigenvalues with |λ| ≥ 1 − SCHUR_RTOL count as unstable (a pole this close to the unit circle is not
#: distinguishable from one on it after rounding of a realisation with entries of order one).
SCHUR_RTOL = 1e-12
#: A + I with reciprocal condition number below this is treated as singular (a pole at z = −1).
RCOND_MIN = 1e-14

__all__ = ["DiscreteNormResult", "bilinear_to_continuous", "hinf_norm_discrete", "hinf_norm_discrete_result",
           "is_schur_stable", "spectral_radius"]


@dataclass(frozen=True)
class DiscreteNormResult:
    """The discrete H∞ norm and its diagnostics.

    Attributes
    ----------
    norm : float
        ``sup_θ σ̄(H(e^{jθ}))``, ``inf`` if the system is not Schur-stable.
    peak_frequency : float
        Frequency of the peak in rad/s (``θ / dt``, in ``[0, π/dt]``); for an unstable system the angle of
        the outermost pole divided by ``dt``.
    dt : float
        The sample time.
    stable : bool
        Schur stability of ``A`` (all eigenvalues strictly inside the unit circle, margin :data:`SCHUR_RTOL`).
    spectral_radius : float
        ``max |λ(A)|`` (0 for a static gain).
    """

    norm: float
    peak_frequency: float
    dt: float
    stable: bool
    spectral_radius: float


def _discrete_ss(sys: Any, name: str = "sys") -> ct.StateSpace:
    if isinstance(sys, ct.TransferFunction):
        sys = ct.ss(sys)
    if not isinstance(sys, ct.StateSpace):
        raise InputError(f"{name} must be a discrete-time control.StateSpace or TransferFunction, "
                         f"not {type(sys).__name__}")
    dt = sys.dt
    if dt is True:
        raise InputError(f"{name} is discrete with an unspecified sample time (dt=True): give dt in seconds "
                         "(the peak frequency depends on it)")
    if dt is None or dt == 0:
        raise DiscreteTimeError(f"{name} is continuous-time (dt={dt!r}): use hinf_lmi.hinf_norm, or discretise "
                                "it first (control.c2d) and give it a sample time dt > 0")
    if not (isinstance(dt, (int, float, np.floating, np.integer)) and np.isfinite(dt) and dt > 0):
        raise InputError(f"{name}.dt must be a finite positive sample time, got {dt!r}")
    for M in (sys.A, sys.B, sys.C, sys.D):
        if not np.all(np.isfinite(np.asarray(M, dtype=float))):
            raise InputError(f"{name} has non-finite entries: give finite numbers")
    return sys


def spectral_radius(A: Any) -> float:
    """Largest eigenvalue modulus of a square matrix (0 for an empty one).

    Examples
    --------
    >>> spectral_radius([[0.5, 1.0], [0.0, -0.8]])
    0.8
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    if A.size == 0:
        return 0.0
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def is_schur_stable(sys_or_a: Any) -> bool:
    """True if every eigenvalue of the A matrix lies strictly inside the unit circle (margin SCHUR_RTOL).

    Examples
    --------
    >>> is_schur_stable([[0.9]]), is_schur_stable([[1.0]])
    (True, False)
    """
    A = sys_or_a.A if isinstance(sys_or_a, ct.StateSpace) else sys_or_a
    return spectral_radius(A) < 1.0 - SCHUR_RTOL


def bilinear_to_continuous(sys: Any) -> ct.StateSpace:
    """The continuous system ``H_c(s) = H_d((1 + s)/(1 − s))`` (see the module docstring).

    Raises
    ------
    InputError
        ``A`` has an eigenvalue at ``−1`` (``A + I`` singular).

    Examples
    --------
    >>> import control as ct
    >>> Hc = bilinear_to_continuous(ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1))
    >>> round(float(Hc.A[0, 0]), 6), round(float(ct.dcgain(Hc)), 6)
    (-0.333333, 2.0)
    """
    sys = _discrete_ss(sys)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    if n == 0:
        return ct.ss([], [], [], D)
    E = A + np.eye(n)
    if 1.0 / np.linalg.cond(E) < RCOND_MIN:
        raise InputError("A has an eigenvalue at z = −1 (A + I is singular): the bilinear map is undefined; the "
                         "system has a pole on the unit circle (not Schur-stable)")
    EiB = np.linalg.solve(E, B)
    CEi = np.linalg.solve(E.T, C.T).T
    Ac = np.linalg.solve(E, A - np.eye(n))
    return ct.ss(Ac, np.sqrt(2.0) * EiB, np.sqrt(2.0) * CEi, D - C @ EiB)


def _diagonally_balanced(sys: ct.StateSpace) -> ct.StateSpace:
    """``sys`` in LAPACK ``dgebal``'s diagonally scaled state coordinates (the norm is unchanged): a Schur-stable
    ``A`` has no eigenvalue at −1, but a badly scaled realisation can make ``A + I`` numerically singular (a sampled
    closed loop: cond 6e14, balanced 180)."""
    A = np.asarray(sys.A, dtype=float)
    if A.size == 0:
        return sys
    _, T = scipy.linalg.matrix_balance(A, permute=False, separate=False)
    d = np.diag(T)
    return ct.ss(A * (1.0 / d)[:, None] * d[None, :], np.asarray(sys.B, dtype=float) / d[:, None],
                 np.asarray(sys.C, dtype=float) * d[None, :], np.asarray(sys.D, dtype=float), sys.dt)


def hinf_norm_discrete_result(sys: Any, tol: float = 1e-10) -> DiscreteNormResult:
    """Discrete H∞ norm with diagnostics; see :func:`hinf_norm_discrete`."""
    sys = _discrete_ss(sys)
    dt = float(sys.dt)
    A = np.asarray(sys.A, dtype=float)
    rho = spectral_radius(A)
    if A.size and rho >= 1.0 - SCHUR_RTOL:
        lam = np.linalg.eigvals(A)
        k = int(np.argmax(np.abs(lam)))
        return DiscreteNormResult(float("inf"), float(abs(np.angle(lam[k]))) / dt, dt, False, rho)
    Hc = bilinear_to_continuous(_diagonally_balanced(sys))
    norm, wc = hinf_norm(Hc, tol)
    if not np.isfinite(norm):
        # the mapped system failed the continuous stability certificate although A is Schur-stable: a pole
        # within rounding of the unit circle; report it as unstable rather than guess
        return DiscreteNormResult(float("inf"), float(2.0 * np.arctan(wc)) / dt, dt, False, rho)
    theta = np.pi if np.isinf(wc) else 2.0 * np.arctan(wc)
    return DiscreteNormResult(float(norm), float(theta) / dt, dt, True, rho)


def hinf_norm_discrete(sys: Any, tol: float = 1e-10) -> tuple[float, float]:
    """H∞ norm and peak frequency of a discrete-time system (sample time ``dt > 0``).

    The system is mapped by the bilinear transform ``z = (1 + s)/(1 − s)`` to continuous time, where the
    norm is computed by :func:`hinf_lmi.hinf_norm`; the map preserves the norm exactly and maps the open unit
    disc onto the open left half-plane (module docstring).  Schur stability is checked on ``A`` first.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        Discrete-time system, any number of inputs and outputs.
    tol : float, optional
        Relative tolerance of the continuous norm computation, in (0, 0.01].

    Returns
    -------
    norm : float
        ``sup_θ σ̄(H(e^{jθ}))`` if ``A`` is Schur-stable, else ``inf``.
    peak_frequency : float
        Frequency of the peak in rad/s, in ``[0, π/dt]`` (``π/dt`` = Nyquist).

    Raises
    ------
    DiscreteTimeError
        ``sys`` is continuous-time.
    InputError
        Not a state-space/transfer-function model, non-finite entries.

    Examples
    --------
    >>> import control as ct
    >>> g = ct.tf([0.2], [1.0, -0.8], 0.01)      # peak 1 at z = 1
    >>> n, w = hinf_norm_discrete(g)
    >>> round(n, 6), round(w, 6)
    (1.0, 0.0)
    """
    r = hinf_norm_discrete_result(sys, tol)
    return r.norm, r.peak_frequency
