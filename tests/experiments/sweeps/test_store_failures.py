"""A damaged store, a full disk, partial points and a second sweep into one directory: one typed error each,
found before any work, and no stored point lost."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from experiments.cli import main
from experiments.studies import bulk_leakage
from experiments.studies.bulk_leakage import run_sweep
from experiments.sweeps import store as store_module
from experiments.sweeps.config import ROW_COLUMNS, load_config, parse_config
from experiments.sweeps.store import check_store, open_store, read_rows
from hinf_lmi.errors import ConfigError, OutputError

REPO = Path(__file__).resolve().parents[3]
SMALL = REPO / "experiments" / "configs" / "sweep_small.toml"


def _row(point: int, method: str, order: int) -> dict:
    return {"point": point, "method": method, "method_order": order, "status": "ok", "gamma_opt": 1.0}


@pytest.fixture(scope="module")
def small_store(tmp_path_factory):
    out = tmp_path_factory.mktemp("small")
    run_sweep(load_config(SMALL), out, workers=0, progress=False, export_files=False)
    return (out / "sweep.sqlite").read_bytes()


@pytest.mark.parametrize("damage", ["garbage", "truncated"])
@pytest.mark.parametrize("resume", [False, True])
def test_damaged_store_is_one_line_with_or_without_resume(tmp_path, capsys, small_store, damage, resume):
    out = tmp_path / "out"
    out.mkdir()
    data = bytes(range(256)) * 12 if damage == "garbage" else small_store[:5000]
    (out / "sweep.sqlite").write_bytes(data)
    argv = ["sweep", "--config", str(SMALL), "--out", str(out), "--workers", "0", "--no-progress"]
    assert main(argv + (["--resume"] if resume else [])) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert f"{out / 'sweep.sqlite'} is not a sweep store or is damaged" in err[0]
    assert "move it away or start in a new --out" in err[0] and "pass --resume" not in err[0]


class _FullDisk:
    """A connection whose ``executemany`` fails as SQLite does on a full disk, after ``ok`` successful calls."""

    def __init__(self, conn: sqlite3.Connection, ok: int) -> None:
        self.conn, self.ok = conn, ok

    def executemany(self, *args):
        if self.ok <= 0:
            raise sqlite3.OperationalError("database or disk is full")
        self.ok -= 1
        return self.conn.executemany(*args)

    def __getattr__(self, name):
        return getattr(self.conn, name)

    def __enter__(self):
        return self.conn.__enter__()

    def __exit__(self, *exc):
        return self.conn.__exit__(*exc)


def test_full_disk_during_a_sweep_is_one_line_and_loses_no_point(tmp_path, monkeypatch, capsys):
    real_connect = store_module.connect
    # the store's metadata, then 4 points
    monkeypatch.setattr(store_module, "connect", lambda path: _FullDisk(real_connect(path), ok=1 + 4))
    out = tmp_path / "out"
    argv = ["sweep", "--config", str(SMALL), "--out", str(out), "--workers", "0", "--no-progress"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "database or disk is full" in err[0] and "--resume" in err[0], err
    rows = read_rows(out / "sweep.sqlite")
    assert len(rows) == 2 * 4 and len({r[0] for r in rows}) == 4  # the 4 stored points, whole
    monkeypatch.setattr(store_module, "connect", real_connect)
    assert main(argv + ["--resume"]) == 0
    assert len(read_rows(out / "sweep.sqlite")) == 2 * 9


def test_resume_counts_a_point_done_only_with_every_method(tmp_path):
    path = tmp_path / "sweep.sqlite"
    with open_store(path, columns=ROW_COLUMNS, config_hash="h", config_text="{}", resume=False) as st:
        st.write_point([_row(0, "lmi", 0), _row(0, "riccati", 1)])
        st.write_point([_row(1, "lmi", 0)])  # as left by an earlier layout or a hand edit
        assert st.completed_points() == {0, 1}
        assert st.completed_points(["lmi", "riccati"]) == {0}
        assert st.completed_points(["lmi"]) == {0, 1}


def test_resume_completes_a_partial_point(tmp_path):
    cfg = load_config(SMALL)
    out = tmp_path / "out"
    run_sweep(cfg, out, workers=0, progress=False, export_files=False)
    with sqlite3.connect(out / "sweep.sqlite") as conn:
        conn.execute("DELETE FROM results WHERE point = 4 AND method = 'riccati'")
    conn.close()
    res = run_sweep(cfg, out, workers=0, resume=True, progress=False, export_files=False)
    assert (res.points_done, res.points_computed) == (9, 1)
    assert len(read_rows(out / "sweep.sqlite")) == 18


def test_second_sweep_is_refused_before_any_work(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    run_sweep(load_config(SMALL), out, workers=0, progress=False, export_files=False)

    def no_work(*_a, **_k):
        raise AssertionError("work started before the store was checked")

    monkeypatch.setattr(bulk_leakage, "start_pool", no_work)
    monkeypatch.setattr(bulk_leakage, "sweep_context", no_work)
    assert main(["sweep", "--config", str(SMALL), "--out", str(out), "--workers", "2", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pass --resume" in err[0]
    with pytest.raises(ConfigError, match="different configuration"):
        other = parse_config({"grid": {"bulk_modulus": [1e9], "leakage": [1e-13]}})
        check_store(out / "sweep.sqlite", config_hash=other.hash, resume=True)


def test_every_point_failing_exits_nonzero_with_one_line(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text('[grid]\nbulk_modulus = [1e300, 2e300]\nleakage = [1e-13]\n'
                   '[design]\nmethods = ["lmi", "riccati"]\n')
    out = tmp_path / "out"
    assert main(["sweep", "--config", str(cfg), "--out", str(out), "--workers", "0", "--no-progress"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2, err  # the run's summary line and the error line, no numerical warnings
    assert err[1].startswith("hinf-lmi sweep: error: every one of the 2 points failed")
    col = {c: i for i, (c, _) in enumerate(ROW_COLUMNS)}
    for r in read_rows(out / "sweep.sqlite"):
        assert r[col["status"]] == "error"
        assert r[col["error"]].startswith("ParameterError: the linearization at bulk_modulus = ")
        assert "beyond floating-point range" in r[col["error"]]


def test_store_write_error_is_typed(tmp_path, monkeypatch):
    real_connect = store_module.connect
    monkeypatch.setattr(store_module, "connect", lambda path: _FullDisk(real_connect(path), ok=0))
    with pytest.raises(OutputError, match="cannot create the sweep store"):
        open_store(tmp_path / "t.sqlite", columns=ROW_COLUMNS, config_hash="h", config_text="{}", resume=False)
    monkeypatch.setattr(store_module, "connect", lambda path: _FullDisk(real_connect(path), ok=1))
    with open_store(tmp_path / "s.sqlite", columns=ROW_COLUMNS, config_hash="h", config_text="{}",
                    resume=False) as st:
        with pytest.raises(OutputError, match="free disk space, then continue with --resume"):
            st.write_point([_row(0, "lmi", 0)])
        assert st.count() == 0


def test_huge_grid_is_refused_at_config_time_with_the_key_to_raise_it():
    data = {"grid": {"bulk_modulus": {"start": 1e9, "stop": 2e9, "num": 10_000_000}, "leakage": [1e-13, 1e-12, 2e-12]}}
    with pytest.raises(ConfigError, match=r"grid.bulk_modulus.num = 10000000 exceeds the limit of 100000 points per "
                                          r"sweep; raise it with \[grid\] max_points = N"):
        parse_config(data)
    data["grid"]["bulk_modulus"]["num"] = 50_000
    with pytest.raises(ConfigError, match=r"50000 x 3 = 150000 points exceed the limit of 100000"):
        parse_config(data)
    data["grid"]["max_points"] = 150_000
    assert parse_config(data).n_points == 150_000


def test_endless_step_simulation_is_refused_at_config_time():
    data = {"grid": {"bulk_modulus": [1e9], "leakage": [1e-13]}, "evaluate": {"nonlinear": True, "t_final": 1e300}}
    with pytest.raises(ConfigError, match=r"evaluate.t_final must lie in \(0, 10000\] s, got 1e\+300"):
        parse_config(data)


def test_full_disk_while_exporting_is_one_line_and_resume_exports(tmp_path, monkeypatch, capsys):
    import errno

    from experiments.sweeps import export as export_module

    def full(*_a, **_k):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "out" / "results.csv"))

    monkeypatch.setattr(bulk_leakage, "export", full)
    out = tmp_path / "out"
    argv = ["sweep", "--config", str(SMALL), "--out", str(out), "--workers", "0", "--no-progress"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"cannot write the sweep's exports to {out / 'results.csv'}" in err[0], err
    assert len(read_rows(out / "sweep.sqlite")) == 18
    monkeypatch.setattr(bulk_leakage, "export", export_module.export)
    assert main(argv + ["--resume"]) == 0 and (out / "results.csv").is_file()
