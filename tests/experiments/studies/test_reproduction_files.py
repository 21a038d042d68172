"""``hinf-lmi reproduce`` writes files that do not change from run to run (wall times go to timings.json, the
numba compilation is timed apart), and a full disk is one line naming the file."""

from __future__ import annotations

import errno
import json
import zlib
from pathlib import Path

import pytest

from experiments.cli import main
from experiments.studies import reproduction
from experiments.studies.reproduction_report import write_report


@pytest.fixture(scope="module")
def quick_results():
    return reproduction.reproduce(quick=True), reproduction.reproduce(quick=True)


def test_two_runs_write_byte_identical_report_and_metrics(tmp_path, quick_results):
    for i, result in enumerate(quick_results):
        write_report(result, tmp_path / str(i), figures=False)
    for name in ("REPORT.md", "metrics.json"):
        assert (tmp_path / "0" / name).read_bytes() == (tmp_path / "1" / name).read_bytes(), name
    timings = [json.loads((tmp_path / str(i) / "timings.json").read_text()) for i in (0, 1)]
    assert set(timings[0]["run"]) >= {"numba_compile", "published", "pid", "simulations", "total"}
    assert all(v >= 0 for v in timings[0]["run"].values())
    assert "Wall time:" not in (tmp_path / "0" / "REPORT.md").read_text()


def test_timings_file_is_ignored_by_git():
    ignore = (Path(__file__).resolve().parents[3] / ".gitignore").read_text().splitlines()
    assert "paper_figures/timings.json" in ignore


@pytest.mark.parametrize("failure", ["png", "text"])
def test_full_disk_is_one_line_naming_the_file(tmp_path, monkeypatch, capsys, quick_results, failure):
    from matplotlib.figure import Figure

    monkeypatch.setattr(reproduction, "reproduce", lambda **_k: quick_results[0])
    if failure == "png":
        def savefig(*_a, **_k):
            raise zlib.error("Error -3 while compressing data")
        monkeypatch.setattr(Figure, "savefig", savefig)
        culprit = "fig07_step_lti.png"
    else:
        def write_text(self, *_a, **_k):
            raise OSError(errno.ENOSPC, "No space left on device")
        monkeypatch.setattr(Path, "write_text", write_text)
        culprit = "metrics.json"
    out = tmp_path / "out"
    assert main(["reproduce", "--quick", "--out", str(out)]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(err) == 1, err
    assert f"cannot write {out / culprit}" in err[0] and "free disk space or choose another --out" in err[0]
