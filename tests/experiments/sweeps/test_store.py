"""Tests of experiments.sweeps.store: the transactional result store."""

from __future__ import annotations

import sqlite3

import pytest

from experiments.sweeps.config import ROW_COLUMNS
from experiments.sweeps.store import StoreLockedError, open_store
from hinf_lmi.errors import ConfigError


# ---------------------------------------------------------------------------------------------------------
# store
# ---------------------------------------------------------------------------------------------------------
def _row(point: int, method: str, order: int, g: float) -> dict:
    return {"point": point, "method": method, "method_order": order, "status": "ok", "gamma_opt": g,
            "gamma": float("nan"), "stable": True}


def test_store_is_transactional_and_never_overwrites(tmp_path):
    path = tmp_path / "sweep.sqlite"
    with open_store(path, columns=ROW_COLUMNS, config_hash="h1", config_text="{}", resume=False) as st:
        assert st._conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert st.write_point([_row(0, "lmi", 0, 1.0), _row(0, "riccati", 1, 1.5)]) == 2
        assert st.write_point([_row(0, "lmi", 0, 9.0), _row(0, "riccati", 1, 9.5)]) == 0
        with pytest.raises(ConfigError, match="bogus"):
            st.write_point([_row(1, "lmi", 0, 2.0), dict(_row(1, "riccati", 1, 2.5), bogus=1)])
        assert st.completed_points() == {0}  # the half-bad point wrote nothing
        rows = st.rows()
        assert [(r["method"], r["gamma_opt"], r["gamma"], r["stable"]) for r in rows] == [
            ("lmi", 1.0, None, 1), ("riccati", 1.5, None, 1)]
        with pytest.raises(StoreLockedError, match="another sweep"):
            open_store(path, columns=ROW_COLUMNS, config_hash="h1", config_text="{}", resume=True)
    with pytest.raises(ConfigError, match="--resume"):
        open_store(path, columns=ROW_COLUMNS, config_hash="h1", config_text="{}", resume=False)
    with pytest.raises(ConfigError, match="different configuration"):
        open_store(path, columns=ROW_COLUMNS, config_hash="h2", config_text="{}", resume=True)
    with open_store(path, columns=ROW_COLUMNS, config_hash="h1", config_text="{}", resume=True) as st:
        assert st.count() == 2 and st.integrity_ok()
    # the primary key itself forbids duplicates
    with sqlite3.connect(path) as conn, pytest.raises(sqlite3.IntegrityError):
        conn.execute("INSERT INTO results (point, method, method_order) VALUES (0, 'lmi', 0)")
