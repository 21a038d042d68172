"""Monotonic weighting functions with MATLAB ``makeweight`` semantics.

A weight ``W`` of order ``n`` is defined by three magnitudes: ``W(0) = dc_gain``, ``W(inf) = hf_gain`` and
``|W(j*freq)| = mag``.  MATLAB's Robust Control Toolbox ``makeweight`` places the poles and zeros of an
``n``-th order weight "in a Butterworth pattern"
(https://www.mathworks.com/help/robust/ref/makeweight.html).  The closed form used here is the one that
makes the magnitude itself a Butterworth-type interpolation between the two asymptotes,

.. math::

    |W(j\\omega)|^2 = \\frac{\\mathrm{dc}^2 + \\mathrm{hf}^2 (\\omega/\\omega_0)^{2n}}
                            {1 + (\\omega/\\omega_0)^{2n}},

which is monotonic between ``dc^2`` and ``hf^2``.  Requiring ``|W(j freq)| = mag`` gives

.. math::

    \\omega_0 = \\mathrm{freq}\\,\\Bigl(\\frac{\\mathrm{mag}^2-\\mathrm{hf}^2}
                                          {\\mathrm{dc}^2-\\mathrm{mag}^2}\\Bigr)^{1/(2n)} .

Spectral factorisation of numerator and denominator is immediate: with the normalised Butterworth
polynomial :math:`B_n(s) = \\prod_{k=1}^{n} (s - p_k)`, :math:`p_k = e^{j\\pi(2k+n-1)/(2n)}`, one has
:math:`1 + (-s^2)^n = B_n(s) B_n(-s)`, hence the stable, minimum-phase weight

.. math::

    W(s) = \\mathrm{dc}\\,\\frac{B_n(s/a)}{B_n(s/\\omega_0)}, \\qquad
    a = \\omega_0\\,(\\mathrm{dc}/\\mathrm{hf})^{1/n},

i.e. poles :math:`\\omega_0 p_k` and zeros :math:`a p_k` on two Butterworth circles.  ``W(0) = dc``,
``W(inf) = dc (omega_0/a)^n = hf`` and ``|W(j freq)| = mag`` hold exactly.  For ``n = 1`` this is the
textbook first-order weight ``W = (hf s + omega_0 dc)/(s + omega_0)`` with
``omega_0 = freq sqrt((mag^2 - hf^2)/(dc^2 - mag^2))``; e.g. MATLAB's documented ``makeweight(100, 10, 0.1)``
is ``(0.1 s + 9.95)/(s + 0.0995)``.  For ``hf = 0`` (strictly proper low-pass) the zeros move to
infinity and ``W(s) = dc / B_n(s/omega_0)``.

The seed paper's ``W1 = (0.09 s + 1)/(s + 0.2)`` (Sec. 4.4) is ``makeweight(5, 0.984, 0.09)``: the crossover is
given as a frequency, i.e. ``|W1(j 0.984)| = 1``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

import control
import numpy as np

from hinf_lmi.errors import InputError

__all__ = ["makeweight", "butterworth_poles"]


#: Highest order accepted: the Butterworth pattern's polynomial coefficients are computed from its roots, which
#: keeps the crossover exact to 1e-11 up to order 20 but not much beyond (order 50: 8e-4 off).
MAX_ORDER = 20


def butterworth_poles(order: int) -> np.ndarray:
    """Poles of the normalised (unit cut-off) analog Butterworth polynomial of the given order.

    Parameters
    ----------
    order : int
        Polynomial degree ``n >= 1``.

    Returns
    -------
    numpy.ndarray
        The ``n`` complex poles ``exp(j*pi*(2k + n - 1)/(2n))``, ``k = 1..n``; all in the open left half-plane.
    """
    k = np.arange(1, order + 1)
    return np.exp(1j * np.pi * (2 * k + order - 1) / (2 * order))


def _real_number(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"makeweight: {name} must be a real number, got {value!r} ({type(value).__name__})")
    out = float(value)
    if not math.isfinite(out):
        raise InputError(f"makeweight: {name} must be finite, got {out!r}")
    return out


def _parse_crossover(crossover: object) -> tuple[float, float]:
    if isinstance(crossover, numbers.Real) and not isinstance(crossover, bool):
        freq, mag = _real_number(crossover, "crossover"), 1.0
    elif isinstance(crossover, (Sequence, np.ndarray)) and not isinstance(crossover, (str, bytes)):
        items = (list(np.asarray(crossover, dtype=object).ravel()) if isinstance(crossover, np.ndarray)
                 else list(crossover))
        if len(items) != 2:
            raise InputError(
                f"makeweight: crossover must be a frequency wc (then |W(j wc)| = 1) or a pair (freq, mag); "
                f"got a sequence of length {len(items)}"
            )
        freq = _real_number(items[0], "crossover frequency")
        mag = _real_number(items[1], "crossover magnitude")
    else:
        raise InputError(
            f"makeweight: crossover must be a frequency wc or a pair (freq, mag), got {crossover!r}"
        )
    if freq <= 0.0:
        raise InputError(f"makeweight: the crossover frequency must be positive (rad/s), got {freq!r}")
    if mag <= 0.0:
        raise InputError(f"makeweight: the crossover magnitude must be positive, got {mag!r}")
    return freq, mag


def makeweight(
    dc_gain: float,
    crossover: float | tuple[float, float],
    hf_gain: float,
    *,
    order: int = 1,
    Ts: float | None = None,
) -> control.TransferFunction | control.StateSpace:
    """Monotonic weight with given DC gain, high-frequency gain and one magnitude crossing (MATLAB semantics).

    Parameters
    ----------
    dc_gain : float
        ``W(0)``; positive and finite.
    crossover : float or (float, float)
        Either a frequency ``wc`` in rad/s, meaning ``|W(j wc)| = 1``, or a pair ``(freq, mag)`` meaning
        ``|W(j freq)| = mag``.  ``mag`` must lie strictly between ``dc_gain`` and ``hf_gain``.
    hf_gain : float
        ``W(inf)``; positive and finite, or ``0`` for a strictly proper low-pass weight
        (then ``dc_gain > mag > 0``).
    order : int, optional
        Order ``n >= 1`` of the weight (default 1).  For ``n > 1`` poles and zeros lie on two Butterworth circles,
        see the module docstring for the closed form.
    Ts : float, optional
        Sample time in seconds: return the discrete weight ``W(z)`` with ``W(1) = dc_gain``,
        ``W(−1) = hf_gain`` and ``|W(e^{j freq Ts})| = mag`` (MATLAB's ``makeweight(dc, [freq, mag], hf, Ts)``;
        ``0 < freq < π/Ts``).  It is the continuous weight designed at the prewarped frequency
        ``(2/Ts) tan(freq Ts/2)`` and mapped by the bilinear transform ``s = (2/Ts)(z − 1)/(z + 1)`` — i.e.
        Tustin prewarped at the crossover, which maps ``e^{j freq Ts}`` onto the continuous crossover, ``z = 1``
        onto ``s = 0`` and ``z = −1`` onto ``s = ∞``.

    Returns
    -------
    control.TransferFunction or control.StateSpace
        The stable, minimum-phase weight, denominator monic.  With ``Ts``: a discrete ``StateSpace`` with
        ``dt = Ts`` — a state-space model because the z-polynomial coefficients of a transfer function cannot
        hold poles clustered within ``ω0·Ts`` of ``z = 1`` to double precision (order 3 at ``ω0·Ts = 2e-4``
        already loses 6e-7 of the DC gain), while ``I − A`` of the state-space model keeps them.

    Raises
    ------
    InputError
        If a gain is non-positive or non-finite, ``dc_gain == hf_gain``, ``mag`` is not strictly between the two
        gains, ``order`` is not an integer ``>= 1``, ``crossover`` is malformed, or ``Ts`` is not positive or puts
        the crossover frequency at or above the Nyquist frequency ``π/Ts``.

    Examples
    --------
    The seed paper's performance weight:

    >>> W1 = makeweight(5, 0.984, 0.09)     # (0.09 s + 1.00025)/(s + 0.20005)

    Its discrete counterpart at 1 kHz keeps the three magnitudes:

    >>> W1d = makeweight(5, 0.984, 0.09, Ts=1e-3)
    >>> [round(float(abs(W1d(z))), 6) for z in (1.0, np.exp(0.984j * 1e-3), -1.0)]  # W(1), |W(e^{jωTs})|, W(−1)
    [5.0, 1.0, 0.09]
    """
    dc = _real_number(dc_gain, "dc_gain")
    hf = _real_number(hf_gain, "hf_gain")
    freq, mag = _parse_crossover(crossover)
    if Ts is not None:
        Ts = _real_number(Ts, "Ts")
        if Ts <= 0.0:
            raise InputError(f"makeweight: Ts must be a positive sample time in seconds (or None for a continuous "
                             f"weight), got {Ts!r}")
        if not freq < math.pi / Ts:
            raise InputError(f"makeweight: the crossover frequency {freq!r} rad/s must lie below the Nyquist "
                             f"frequency π/Ts = {math.pi / Ts:.6g} rad/s: lower it or sample faster")
        warped = 2.0 / Ts * math.tan(freq * Ts / 2.0)
        Wc = makeweight(dc_gain, (warped, mag), hf_gain, order=order)
        return control.c2d(control.ss(Wc), Ts, method="tustin")
    if isinstance(order, bool) or not isinstance(order, numbers.Integral) or not 1 <= int(order) <= MAX_ORDER:
        raise InputError(f"makeweight: order must be an integer from 1 to {MAX_ORDER} (the Butterworth "
                         f"polynomial loses accuracy above), got {order!r}")
    n = int(order)
    if dc <= 0.0:
        raise InputError(f"makeweight: dc_gain must be positive, got {dc!r}")
    if hf < 0.0:
        raise InputError(f"makeweight: hf_gain must be positive (or 0 for a strictly proper low-pass), got {hf!r}")
    if dc == hf:
        raise InputError(
            f"makeweight: dc_gain == hf_gain == {dc!r} gives a constant weight; use the constant itself, or make "
            f"the gains differ"
        )
    lo, hi = min(dc, hf), max(dc, hf)
    if not lo < mag < hi:
        what = "hf_gain = 0 needs dc_gain > mag > 0" if hf == 0.0 else "the magnitude must be monotonic"
        raise InputError(
            f"makeweight: crossover magnitude {mag!r} must lie strictly between dc_gain={dc!r} and "
            f"hf_gain={hf!r} ({what}); move mag inside ({lo!r}, {hi!r})"
        )
    # omega0: corner of the Butterworth interpolation; exact for |W(j freq)| = mag.  Gains near the limits of
    # floating point overflow or underflow here: numpy arithmetic turns that into inf/nan, reported below.
    with np.errstate(all="ignore"):
        d, m, h = np.float64(dc), np.float64(mag), np.float64(hf)
        omega0 = float(freq * ((m * m - h * h) / (d * d - m * m)) ** (1.0 / (2 * n)))
        p = butterworth_poles(n)
        den = np.real(np.poly(omega0 * p))  # monic, constant term omega0^n
        if hf == 0.0:
            num = np.array([dc * omega0**n])
        else:
            a = omega0 * (d / h) ** (1.0 / n)
            num = hf * np.real(np.poly(a * p))  # leading hf, constant hf * a^n = dc * omega0^n
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den)) and np.all(np.isfinite([omega0]))
            and omega0 > 0):
        raise InputError(f"makeweight: dc_gain={dc!r}, mag={mag!r}, hf_gain={hf!r}, crossover={freq!r} over- or "
                         "underflow floating point (coefficients beyond 1e±308): rescale the gains or the frequency "
                         "unit")
    return control.tf(num, den)
