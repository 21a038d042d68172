"""Tests of weights.plot_weights and weights.plot_sigma: lines, labels, axes, and the plotted numbers themselves."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import control  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from hinf_lmi.errors import InputError  # noqa: E402
from weights import makeweight, plot_sigma, plot_weights  # noqa: E402
from weights.plots import bound_label, frequency_grid, sigma_label  # noqa: E402

#: Plotted dB values against an independent polynomial evaluation (state-space vs. polynomial arithmetic; the
#: paper's plant spans poles 0.0032..563 rad/s, so agreement is to ~1e-12 relative, i.e. ~1e-10 dB).
DB_TOL = 1e-8

G_PAPER = control.tf([0.0119], [1.0, 563.33, 1.809])  # seed paper Eq. (11)
W1_PAPER = control.tf([0.09, 1.0], [1.0, 0.2])
W3_PAPER = control.tf([2.522], [1.0, 0.23])
K_PI = control.tf([4.0e4, 2.0e4], [1.0, 0.0])  # a PI controller that makes the paper's loop act


def _resp(sys: control.TransferFunction, w: np.ndarray) -> np.ndarray:
    jw = 1j * w
    return np.polyval(sys.num[0][0], jw) / np.polyval(sys.den[0][0], jw)


def _db(x: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.abs(x))


def _lines(ax) -> dict[str, object]:
    return {line.get_label(): line for line in ax.get_lines()}


def test_plot_weights_lines_and_values() -> None:
    W1 = makeweight(5, 0.984, 0.09)
    fig = plot_weights({"W1": W1, "W2": 0.1, "W3": W3_PAPER, "unused": None})
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    lines = _lines(ax)
    assert list(lines) == ["W1", "W2", "W3"]
    assert ax.get_xscale() == "log"
    assert "rad/s" in ax.get_xlabel() and "dB" in ax.get_ylabel()
    w = lines["W1"].get_xdata()
    np.testing.assert_allclose(lines["W1"].get_ydata(), _db(_resp(W1, w)), atol=DB_TOL)
    np.testing.assert_allclose(lines["W2"].get_ydata(), 20.0 * np.log10(0.1), atol=DB_TOL)
    np.testing.assert_allclose(lines["W3"].get_ydata(), _db(_resp(W3_PAPER, w)), atol=DB_TOL)
    # the default grid shows all corners: two decades beyond the slowest and the fastest pole/zero
    corners = np.abs(np.concatenate([W1.poles(), W1.zeros(), W3_PAPER.poles()]))
    np.testing.assert_allclose([w.min(), w.max()], [corners.min() / 100.0, corners.max() * 100.0], rtol=1e-12)
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["W1", "W2", "W3"]


def test_plot_weights_on_given_axes_and_grid() -> None:
    fig = Figure()
    ax = fig.add_subplot(1, 1, 1)
    w = np.logspace(-2, 2, 17)
    out = plot_weights({"W3": W3_PAPER}, ax=ax, omega=w)
    assert out is fig
    line = _lines(ax)["W3"]
    np.testing.assert_array_equal(line.get_xdata(), w)
    np.testing.assert_allclose(line.get_ydata(), _db(_resp(W3_PAPER, w)), atol=DB_TOL)


@pytest.mark.parametrize(
    "weights, kwargs, match",
    [
        ({}, {}, "no weight"),
        ({"W1": None}, {}, "no weight"),
        ([W1_PAPER], {}, "mapping"),
        ({"W1": "fast"}, {}, "W1"),
        ({"W1": control.tf([1.0], [1.0, 0.5], 0.1)}, {}, "continuous"),
        ({"W1": W1_PAPER}, {"omega": [1.0, -1.0]}, "omega"),
        ({"W1": W1_PAPER}, {"ax": "axes"}, "Axes"),
    ],
)
def test_plot_weights_bad_input(weights: object, kwargs: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        plot_weights(weights, **kwargs)


def test_plot_sigma_paper_weights() -> None:
    gamma = 4.9748
    fig = plot_sigma(G_PAPER, K_PI, W1_PAPER, 0.1, W3_PAPER, gamma=gamma, title="paper weights")
    assert isinstance(fig, Figure)
    axes = fig.axes
    assert len(axes) == 3
    w = axes[0].get_lines()[0].get_xdata()
    g, k = _resp(G_PAPER, w), _resp(K_PI, w)
    S = 1.0 / (1.0 + g * k)
    expected = {"S": S, "KS": k * S, "T": g * k * S}
    bounds = {"W1": gamma / np.abs(_resp(W1_PAPER, w)), "W2": np.full(w.size, gamma / 0.1),
              "W3": gamma / np.abs(_resp(W3_PAPER, w))}
    for ax, name, wname in zip(axes, ("S", "KS", "T"), ("W1", "W2", "W3")):
        assert ax.get_xscale() == "log"
        lines = _lines(ax)
        assert list(lines) == [sigma_label(name), bound_label(wname)]
        np.testing.assert_array_equal(lines[sigma_label(name)].get_xdata(), w)
        np.testing.assert_allclose(lines[sigma_label(name)].get_ydata(), _db(expected[name]), atol=DB_TOL)
        np.testing.assert_allclose(lines[bound_label(wname)].get_ydata(), _db(bounds[wname]), atol=DB_TOL)
    assert fig.get_suptitle() == "paper weights"
    assert sigma_label("KS") == r"$\bar{\sigma}(KS)$" and bound_label("W3") == r"$\gamma/|W_3|$"


def test_plot_sigma_missing_weights_and_unstable_loop() -> None:
    """No weight: the curve alone; an unstable closed loop is flagged in the title."""
    G = control.tf([1.0], [1.0, -1.0])  # unstable plant, K = 0.5 does not stabilise it
    w = np.logspace(-2, 2, 50)
    fig = plot_sigma(G, control.tf([0.5], [1.0]), W1_PAPER, omega=w)
    labels = [[line.get_label() for line in ax.get_lines()] for ax in fig.axes]
    assert labels == [[sigma_label("S"), bound_label("W1")], [sigma_label("KS")], [sigma_label("T")]]
    assert "unstable" in fig.get_suptitle()
    T = _lines(fig.axes[2])[sigma_label("T")].get_ydata()
    g = _resp(G, w)
    np.testing.assert_allclose(T, _db(0.5 * g / (1.0 + 0.5 * g)), atol=DB_TOL)
    fig_ok = plot_sigma(G, control.tf([3.0], [1.0]), W1_PAPER, omega=w)  # K = 3 stabilises
    assert "unstable" not in fig_ok.get_suptitle()


@pytest.mark.parametrize("gamma", [0.0, -1.0, float("nan"), float("inf"), "1", True])
def test_plot_sigma_bad_gamma(gamma: object) -> None:
    with pytest.raises(InputError, match="gamma"):
        plot_sigma(G_PAPER, K_PI, W1_PAPER, gamma=gamma)


def test_plot_sigma_bad_weight() -> None:
    with pytest.raises(InputError, match="W3"):
        plot_sigma(G_PAPER, K_PI, W1_PAPER, W3="steep")


def test_frequency_grid_default() -> None:
    np.testing.assert_allclose(frequency_grid(0.1, None)[[0, -1]], [1e-3, 1e3])
    grid = frequency_grid(control.tf([1.0], [1.0, 10.0]))
    np.testing.assert_allclose(grid[[0, -1]], [0.1, 1000.0])


def test_frequency_grid_of_a_mimo_transfer_matrix():
    """python-control has no zeros() for a MIMO transfer function: the grid uses its entries' zeros."""
    from weights.plots import frequency_grid

    W = control.tf([[[1, 1], [0]], [[0], [1, 2]]], [[[1, 0.01], [1]], [[1], [1, 0.02]]])
    w = frequency_grid(W)
    assert w[0] <= 0.01 / 10 and w[-1] >= 2 * 10   # the slowest pole and the fastest zero, with margin
