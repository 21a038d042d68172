"""The reproduction figures: legends outside the curves, a valve-command panel on the step figures, and the
unit of u on the |KS| panel."""

from __future__ import annotations

import pytest

from experiments.studies import reproduction
from experiments.studies.reproduction_report import U_UNIT, make_figures


@pytest.fixture(scope="module")
def figures():
    return make_figures(reproduction.reproduce(quick=True))


def test_step_figures_have_a_valve_command_panel(figures):
    for stem in ("fig07_step_lti", "fig10_step_nonlinear"):
        axes = figures[stem].axes
        assert len(axes) == 3 and axes[2].get_ylabel().startswith("Valve command |u|")
        assert U_UNIT in axes[2].get_ylabel()
        assert len(axes[2].get_lines()) >= 2  # one command per simulated controller
    assert len(figures["fig08_sawtooth_lti"].axes) == 2


@pytest.mark.parametrize("stem", ["fig08_sawtooth_lti", "fig13_square_disturbance"])
def test_legend_lies_outside_the_plot_area(figures, stem):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = figures[stem]
    renderer = FigureCanvasAgg(fig).get_renderer()
    ax = fig.axes[0]
    legend = ax.get_legend()
    assert legend is not None
    box, area = legend.get_window_extent(renderer), ax.get_window_extent(renderer)
    assert box.x0 >= area.x1  # to the right of the axes: it cannot cover a curve


def test_ks_panel_names_the_unit_of_k(figures):
    ks = figures["sigma_published"].axes[1]
    assert "u per N" in ks.get_ylabel() and U_UNIT in ks.get_ylabel()
