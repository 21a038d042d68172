"""Plots for weight design: weight magnitudes, and the mixed-sensitivity check sigma(S), sigma(KS), sigma(T).

The mixed-sensitivity problem (seed paper, Sec. 4.4, the cost ``|| [W1 S; W2 R; W3 T] ||_inf <= gamma`` with
``R = KS``) implies, frequency by frequency, ``sigma_max(S) <= gamma / |W1|``, ``sigma_max(KS) <= gamma / |W2|`` and
``sigma_max(T) <= gamma / |W3|`` (Eqs. 14, 17 and 18 of the paper for gamma = 1).  :func:`plot_sigma` draws these
three pictures; for a matrix weight the bound drawn is ``gamma / sigma_min(W)``, which the same inequality implies.

Only computation of the curves happens here, no file I/O: both functions return a
:class:`matplotlib.figure.Figure` that is *not* registered with pyplot (no global state, safe in loops and with
the Agg backend); save it with ``fig.savefig(path)`` or display it in a notebook.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import Any

import control
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hinf_lmi import loop_functions
from hinf_lmi.errors import InputError

__all__ = [
    "plot_weights",
    "plot_sigma",
    "frequency_grid",
    "sigma_max",
    "bound_magnitude",
    "sigma_label",
    "bound_label",
]

#: Points of the default frequency grid.
N_FREQ = 500
#: The default grid spans this factor beyond the slowest and fastest pole/zero of the systems plotted.
GRID_MARGIN = 100.0


def _as_lti(sys: Any, name: str) -> control.LTI:
    if isinstance(sys, bool):
        raise InputError(f"{name} must be a transfer function, state-space model or positive number, got {sys!r}")
    if isinstance(sys, numbers.Real):
        value = float(sys)
        if not math.isfinite(value):
            raise InputError(f"{name} must be finite, got {value!r}")
        return control.tf([value], [1.0])
    if isinstance(sys, (control.TransferFunction, control.StateSpace)):
        if not sys.isctime():
            raise InputError(f"{name} must be a continuous-time model (dt = 0), got dt = {sys.dt!r}")
        return sys
    raise InputError(
        f"{name} must be a control.TransferFunction, control.StateSpace or a number, got {type(sys).__name__}"
    )


def _response(sys: control.LTI, omega: np.ndarray) -> np.ndarray:
    """Frequency response as an array of shape (len(omega), outputs, inputs)."""
    resp = np.asarray(sys.horner(1j * omega), dtype=complex)
    return np.moveaxis(resp.reshape(sys.noutputs, sys.ninputs, omega.size), -1, 0)


def sigma_max(sys: Any, omega: np.ndarray) -> np.ndarray:
    """Largest singular value of ``sys(j omega)`` (``|sys(j omega)|`` for SISO).

    Parameters
    ----------
    sys : control.TransferFunction, control.StateSpace or float
        Continuous-time system.
    omega : numpy.ndarray
        Frequencies in rad/s.

    Returns
    -------
    numpy.ndarray
        ``sigma_max`` at each frequency.
    """
    resp = _response(_as_lti(sys, "sys"), np.asarray(omega, dtype=float))
    return np.linalg.svd(resp, compute_uv=False)[:, 0]


def bound_magnitude(W: Any, omega: np.ndarray) -> np.ndarray:
    """``sigma_min(W(j omega))``, the weight size that bounds a closed-loop function (``|W|`` for SISO).

    Parameters
    ----------
    W : control.TransferFunction, control.StateSpace or float
        Weight.
    omega : numpy.ndarray
        Frequencies in rad/s.

    Returns
    -------
    numpy.ndarray
        ``sigma_min`` at each frequency.
    """
    resp = _response(_as_lti(W, "W"), np.asarray(omega, dtype=float))
    return np.linalg.svd(resp, compute_uv=False)[:, -1]


def frequency_grid(*systems: Any, n: int = N_FREQ) -> np.ndarray:
    """Logarithmic grid spanning :data:`GRID_MARGIN` beyond the poles and zeros of the given systems.

    Parameters
    ----------
    *systems : control.LTI or float or None
        Systems whose dynamics should be visible; numbers and ``None`` are ignored.
    n : int, optional
        Number of points.

    Returns
    -------
    numpy.ndarray
        ``n`` frequencies in rad/s; ``[1e-3, 1e3]`` when there is no finite, non-zero pole or zero.
    """
    mags: list[float] = []
    for sys in systems:
        if isinstance(sys, (control.TransferFunction, control.StateSpace)):
            try:
                zeros = np.atleast_1d(sys.zeros())
            except NotImplementedError:  # python-control has no zeros of a MIMO transfer matrix: its entries'
                tf = control.tf(sys) if isinstance(sys, control.StateSpace) else sys
                zeros = np.concatenate([np.roots(np.atleast_1d(np.asarray(tf.num[i][j], dtype=float)))
                                        for i in range(tf.noutputs) for j in range(tf.ninputs)])
            roots = np.concatenate([np.atleast_1d(sys.poles()), zeros])
            roots = np.abs(roots[np.isfinite(roots)])
            mags.extend(roots[roots > 0.0].tolist())
    if not mags:
        return np.logspace(-3, 3, n)
    lo, hi = min(mags) / GRID_MARGIN, max(mags) * GRID_MARGIN
    return np.logspace(math.log10(lo), math.log10(hi), n)


def _check_omega(omega: Any) -> np.ndarray:
    w = np.asarray(omega, dtype=float).ravel()
    if w.size < 2 or not np.all(np.isfinite(w)) or np.any(w <= 0.0):
        raise InputError("omega must hold at least two positive, finite frequencies (rad/s)")
    return np.sort(w)


def _db(mag: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(mag)


def sigma_label(name: str) -> str:
    """Legend label of the closed-loop curve of ``name`` ("S", "KS", "T") in :func:`plot_sigma`."""
    return rf"$\bar{{\sigma}}({name})$"


def bound_label(wname: str) -> str:
    """Legend label of the bound ``gamma/|W_i|`` for weight ``wname`` ("W1", "W2", "W3") in :func:`plot_sigma`."""
    return rf"$\gamma/|W_{wname[1:]}|$"


def _new_axes(ax: Axes | None, **fig_kw: Any) -> tuple[Figure, Axes]:
    if ax is not None:
        if not isinstance(ax, Axes):
            raise InputError(f"ax must be a matplotlib Axes, got {type(ax).__name__}")
        return ax.figure, ax
    fig = Figure(layout="constrained", **fig_kw)
    return fig, fig.add_subplot(1, 1, 1)


def plot_weights(
    weights: Mapping[str, Any],
    *,
    ax: Axes | None = None,
    omega: np.ndarray | None = None,
) -> Figure:
    """Magnitude plot (dB against rad/s, logarithmic axis) of a set of weights.

    Parameters
    ----------
    weights : mapping of str to control.TransferFunction, control.StateSpace, float or None
        Weights by name (e.g. ``{"W1": W1, "W2": 0.1, "W3": W3}``); ``None`` entries are skipped.  For a matrix
        weight the largest singular value is drawn.
    ax : matplotlib.axes.Axes, optional
        Axes to draw in; default a new figure with one axes.
    omega : array_like, optional
        Frequencies (rad/s); default :func:`frequency_grid` of the weights.

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding the axes, one line per weight labelled with its name.

    Raises
    ------
    InputError
        ``weights`` is not a mapping or has no weight, a weight is not an LTI model or a number, bad ``omega``.
    """
    if not isinstance(weights, Mapping):
        raise InputError(f"weights must be a mapping name -> weight, got {type(weights).__name__}")
    items = [(str(k), _as_lti(v, f"weights[{k!r}]")) for k, v in weights.items() if v is not None]
    if not items:
        raise InputError("plot_weights: no weight to plot (all entries are None or the mapping is empty)")
    w = frequency_grid(*(v for _, v in items)) if omega is None else _check_omega(omega)
    fig, axes = _new_axes(ax, figsize=(6.4, 4.0))
    for name, sys in items:
        axes.semilogx(w, _db(sigma_max(sys, w)), label=name)
    axes.set_xlabel("Frequency (rad/s)")
    axes.set_ylabel("Magnitude (dB)")
    axes.set_title("Weights")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend()
    return fig


def plot_sigma(
    G: Any,
    K: Any,
    W1: Any,
    W2: Any = None,
    W3: Any = None,
    gamma: float = 1.0,
    *,
    title: str | None = None,
    omega: np.ndarray | None = None,
) -> Figure:
    r"""sigma(S), sigma(KS) and sigma(T) of the loop ``u = K (r - y)``, ``y = G u``, against gamma/|W1|, /|W2|, /|W3|.

    Parameters
    ----------
    G : control.TransferFunction or control.StateSpace
        Plant.
    K : control.TransferFunction or control.StateSpace
        Controller (``u = K e``, ``e = r - y``).
    W1, W2, W3 : control.TransferFunction, control.StateSpace, float or None
        Weights on ``S``, ``KS`` and ``T``; a ``None`` weight draws the closed-loop curve without its bound.
    gamma : float, optional
        Achieved (or target) H-infinity level; the bounds drawn are ``gamma / sigma_min(W)``.  Default 1.
    title : str, optional
        Figure title.  " (closed loop unstable)" is appended when the loop is not internally stable.
    omega : array_like, optional
        Frequencies (rad/s); default :func:`frequency_grid` of plant, controller and weights.

    Returns
    -------
    matplotlib.figure.Figure
        Three axes (S, KS, T), magnitudes in dB against rad/s on a logarithmic axis; the closed-loop curve is
        labelled :func:`sigma_label` (e.g. ``$\bar{\sigma}(S)$``) and the bound :func:`bound_label`
        (e.g. ``$\gamma/|W_1|$``).

    Raises
    ------
    InputError
        Bad models (see :func:`hinf_lmi.loop_functions`), ``gamma`` not positive and finite, bad ``omega``.
    """
    if isinstance(gamma, bool) or not isinstance(gamma, numbers.Real) or not (
        math.isfinite(float(gamma)) and float(gamma) > 0.0
    ):
        raise InputError(f"plot_sigma: gamma must be a positive finite number, got {gamma!r}")
    gamma = float(gamma)
    weights = {
        "W1": None if W1 is None else _as_lti(W1, "W1"),
        "W2": None if W2 is None else _as_lti(W2, "W2"),
        "W3": None if W3 is None else _as_lti(W3, "W3"),
    }
    loops = loop_functions(G, K)
    w = frequency_grid(G, K, *weights.values()) if omega is None else _check_omega(omega)
    stable = bool(np.all(np.linalg.eigvals(loops.S.A).real < 0.0)) if loops.S.nstates else True

    fig = Figure(figsize=(12.0, 3.8), layout="constrained")
    axes = fig.subplots(1, 3, sharex=True)
    panels = (("S", loops.S, "W1"), ("KS", loops.KS, "W2"), ("T", loops.T, "W3"))
    gamma_txt = f"{gamma:.4g}"
    for axis, (name, closed, wname) in zip(axes, panels):
        axis.semilogx(w, _db(sigma_max(closed, w)), label=sigma_label(name), color="C0")
        if weights[wname] is not None:
            with np.errstate(divide="ignore"):
                bound = gamma / bound_magnitude(weights[wname], w)
            axis.semilogx(w, _db(bound), "--", label=bound_label(wname), color="C3")
        axis.set_title(f"${name}$" + (rf"  ($\gamma$ = {gamma_txt})" if weights[wname] is not None else ""))
        axis.set_xlabel("Frequency (rad/s)")
        axis.grid(True, which="both", alpha=0.3)
        axis.legend()
    axes[0].set_ylabel("Magnitude (dB)")
    text = title if title is not None else "Mixed-sensitivity check"
    if not stable:
        text += " (closed loop unstable)"
    fig.suptitle(text)
    return fig
