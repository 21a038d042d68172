"""The sweep heatmaps of the LMI and the Riccati γ_opt share one colour scale (side by side, equal colours must
mean equal values)."""

from __future__ import annotations

from matplotlib.collections import QuadMesh
from matplotlib.figure import Figure

from experiments.sweeps.config import parse_config
from experiments.sweeps.export import write_heatmaps


def test_method_panels_share_one_colour_scale(tmp_path, monkeypatch):
    config = parse_config({"grid": {"bulk_modulus": [1e9, 2e9], "leakage": [1e-13, 1e-12]},
                           "evaluate": {"nominal_controller": False}})
    rows = []
    for i_bulk in range(2):
        for i_leak in range(2):
            for order, (method, scale) in enumerate((("lmi", 1.0), ("riccati", 30.0))):
                rows.append({"point": 2 * i_bulk + i_leak, "i_bulk": i_bulk, "i_leak": i_leak, "method": method,
                             "method_order": order, "status": "ok", "gamma_opt": scale * (1 + i_bulk + i_leak)})
    saved: dict[str, Figure] = {}
    real_savefig = Figure.savefig

    def capture(fig, path, *a, **k):
        saved[str(path)] = fig
        return real_savefig(fig, path, *a, **k)

    monkeypatch.setattr(Figure, "savefig", capture)
    paths = write_heatmaps(rows, config, tmp_path)
    fig = saved[str(paths["gamma_opt"])]
    meshes = [c for ax in fig.axes if ax.get_title().startswith("γ_opt, ") for c in ax.collections
              if isinstance(c, QuadMesh)]
    assert len(meshes) == 2
    limits = {(m.norm.vmin, m.norm.vmax) for m in meshes}
    assert limits == {(1.0, 90.0)}, limits  # the range of both methods together
