"""Transactional result store of a parameter sweep (SQLite, write-ahead log).

A sweep writes every finished grid point as **one** transaction holding all of that point's rows (one per
synthesis method), so that a process killed at any instant — ``kill -9`` included — leaves the store holding
whole points only.  The table's primary key ``(point, method)`` makes a duplicate impossible, and rows are
inserted, never updated, so a resumed sweep cannot touch an earlier result.  The store also records the hash of
the configuration it was started with; :func:`open_store` refuses to resume it under a different one.

Only the parent process of a sweep writes (workers return rows); a lock file held for the whole run keeps a
second sweep from writing into the same directory.

Durability: WAL mode with ``synchronous=NORMAL`` survives the death of the writing process at any moment (the
committed transactions are in the log); after a power failure the last few commits may be rolled back, which a
``--resume`` recomputes.  See the SQLite documentation, "Write-Ahead Logging" and "PRAGMA synchronous".
"""

from __future__ import annotations

import fcntl
import math
import os
import sqlite3
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from hinf_lmi.errors import ConfigError, OutputError

#: Version of the table layout; a store written by another layout is refused.
SCHEMA_VERSION = "1"

_SQL_TYPES = {"INTEGER", "REAL", "TEXT"}


class StoreLockedError(ConfigError):
    """Another sweep is writing into the same output directory."""


def _damaged(path: Path, exc: BaseException) -> ConfigError:
    return ConfigError(f"{path} is not a sweep store or is damaged ({exc}): move it away or start in a new --out")


def _sql_value(value: Any) -> Any:
    """Convert a row value to what SQLite stores (NaN and None become NULL; numpy scalars to Python)."""
    if value is None:
        return None
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (int, str)):
        return value
    if hasattr(value, "item"):  # numpy scalar
        value = value.item()
        if isinstance(value, bool):
            return int(value)
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


class SweepStore:
    """An open sweep store (use :func:`open_store`).

    Parameters
    ----------
    conn : sqlite3.Connection
        The connection, already in WAL mode with the tables present.
    columns : sequence of str
        The column names of the ``results`` table, in order.
    lock_fd : int or None
        File descriptor of the held lock file, released by :meth:`close`.
    path : path-like
        The SQLite file (for messages).
    """

    def __init__(self, conn: sqlite3.Connection, columns: Sequence[str], lock_fd: int | None,
                 path: str | os.PathLike = "sweep.sqlite") -> None:
        self._conn = conn
        self.path = Path(path)
        self.columns = tuple(columns)
        self._lock_fd = lock_fd
        placeholders = ", ".join("?" for _ in self.columns)
        self._insert = (
            f"INSERT OR IGNORE INTO results ({', '.join(self.columns)}) VALUES ({placeholders})"
        )

    # -- metadata --------------------------------------------------------------------------------------
    def meta(self) -> dict[str, str]:
        """Return the ``meta`` table as a dict (config hash, config text, schema version, ...)."""
        return dict(self._conn.execute("SELECT key, value FROM meta"))

    def set_meta(self, key: str, value: str) -> None:
        """Set one metadata entry (its own transaction)."""
        with self._conn:
            self._conn.execute("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", (key, value))

    # -- results ---------------------------------------------------------------------------------------
    def completed_points(self, methods: Sequence[str] | None = None) -> set[int]:
        """Return the indices of the points already stored.

        Parameters
        ----------
        methods : sequence of str, optional
            The methods every point must have a row of; a point missing any of them is not complete (and a
            resume computes it again: its existing rows are kept, the missing ones added).  None: any row.
        """
        if methods is None:
            return {int(r[0]) for r in self._conn.execute("SELECT DISTINCT point FROM results")}
        methods = list(dict.fromkeys(methods))
        marks = ", ".join("?" for _ in methods)
        cur = self._conn.execute(
            f"SELECT point FROM results WHERE method IN ({marks}) GROUP BY point HAVING COUNT(*) = ?",
            (*methods, len(methods)))
        return {int(r[0]) for r in cur}

    def write_point(self, rows: Sequence[Mapping[str, Any]]) -> int:
        """Store all rows of one finished point in a single transaction.

        Parameters
        ----------
        rows : sequence of mapping
            The point's rows (one per method); every key must be a column of the store.

        Returns
        -------
        int
            The number of rows inserted (0 if the point was already stored: earlier rows are never replaced).

        Raises
        ------
        ConfigError
            If a row has a key the store has no column for.
        OutputError
            If SQLite cannot write (a full disk, a read-only file): the point is rolled back whole, every
            point stored before it is kept.
        """
        for row in rows:
            extra = set(row) - set(self.columns)
            if extra:
                raise ConfigError(
                    f"sweep store: row has columns {sorted(extra)} the store does not know; "
                    "the store was created by another version of the sweep, start a new --out"
                )
        values = [tuple(_sql_value(row.get(c)) for c in self.columns) for row in rows]
        before = self._conn.total_changes
        try:
            with self._conn:  # BEGIN ... COMMIT, or ROLLBACK on an exception
                self._conn.executemany(self._insert, values)
        except sqlite3.OperationalError as exc:
            raise OutputError(
                f"cannot store a point in {self.path} ({exc}); the points stored so far are kept: free disk "
                "space, then continue with --resume"
            ) from None
        return self._conn.total_changes - before

    def rows(self) -> list[dict[str, Any]]:
        """Return every stored row as a dict, ordered by point, then by the method's position in the config."""
        cur = self._conn.execute(
            f"SELECT {', '.join(self.columns)} FROM results ORDER BY point, method_order"
        )
        return [dict(zip(self.columns, r)) for r in cur]

    def count(self) -> int:
        """Return the number of stored rows."""
        return int(self._conn.execute("SELECT COUNT(*) FROM results").fetchone()[0])

    def integrity_ok(self) -> bool:
        """Return whether SQLite's ``PRAGMA integrity_check`` passes."""
        return self._conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"

    # -- life cycle ------------------------------------------------------------------------------------
    def close(self) -> None:
        """Close the connection and release the directory lock."""
        self._conn.close()
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # closing the descriptor releases the flock
            self._lock_fd = None

    def __enter__(self) -> SweepStore:  # noqa: PYI034 - typing.Self needs Python 3.11; 3.10 is supported
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _acquire_lock(directory: Path) -> int:
    fd = os.open(directory / "sweep.lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise StoreLockedError(
            f"another sweep is writing into {directory} (its lock file sweep.lock is held); "
            "wait for it to finish or choose another --out"
        ) from None
    return fd


def connect(path: Path) -> sqlite3.Connection:
    """Open the SQLite file of a store in WAL mode (the one place a store's connection is made)."""
    conn = sqlite3.connect(path, isolation_level="DEFERRED")
    conn.execute("PRAGMA journal_mode=WAL")
    conn.execute("PRAGMA synchronous=NORMAL")
    return conn


def open_store(
    path: str | os.PathLike,
    *,
    columns: Iterable[tuple[str, str]],
    config_hash: str,
    config_text: str,
    resume: bool,
) -> SweepStore:
    """Create a sweep store, or reopen one to resume it.

    Parameters
    ----------
    path : path-like
        The SQLite file (``DIR/sweep.sqlite``); its directory must exist.
    columns : iterable of (name, SQL type)
        The ``results`` columns; must include ``point`` (INTEGER) and ``method`` (TEXT), the primary key.
        A column ``method_order`` (INTEGER) orders the methods of a point when reading back.
    config_hash : str
        Hash of the sweep configuration, stored on creation and checked on resume.
    config_text : str
        The canonical configuration, stored for the record.
    resume : bool
        Reopen an existing store.  Without it an existing store is an error (so two different sweeps never
        mix in one directory); with it a missing store is simply created.

    Returns
    -------
    SweepStore

    Raises
    ------
    ConfigError
        If the store exists and ``resume`` is false, if it was started with another configuration hash or
        another schema, or if the file is not a sweep store.
    StoreLockedError
        If another sweep holds the directory's lock.
    """
    path = Path(path)
    columns = list(columns)
    names = [c for c, _ in columns]
    for name, sql_type in columns:
        if not name.isidentifier() or sql_type not in _SQL_TYPES:
            raise ConfigError(f"sweep store: bad column {name!r} of type {sql_type!r}")
    if "point" not in names or "method" not in names or "method_order" not in names:
        raise ConfigError("sweep store: columns must include 'point', 'method' and 'method_order'")

    lock_fd = _acquire_lock(path.parent)
    try:
        exists = path.exists() and path.stat().st_size > 0
        _inspect(path, config_hash=config_hash, resume=resume)
        try:
            conn = connect(path)
        except sqlite3.DatabaseError as exc:
            raise _damaged(path, exc) from None
        try:
            if exists:
                _check_existing(conn, path, names, config_hash)
            else:
                cols_sql = ", ".join(f"{n} {t}" for n, t in columns)
                with conn:
                    conn.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
                    conn.execute(
                        f"CREATE TABLE results ({cols_sql}, PRIMARY KEY (point, method)) WITHOUT ROWID"
                    )
                    conn.executemany(
                        "INSERT INTO meta (key, value) VALUES (?, ?)",
                        [
                            ("schema_version", SCHEMA_VERSION),
                            ("config_hash", config_hash),
                            ("config", config_text),
                        ],
                    )
        except sqlite3.OperationalError as exc:
            conn.close()
            raise OutputError(f"cannot create the sweep store {path} ({exc}): free disk space or choose "
                              "another --out") from None
        except BaseException:
            conn.close()
            raise
    except BaseException:
        os.close(lock_fd)
        raise
    return SweepStore(conn, names, lock_fd, path)


def check_store(path: str | os.PathLike, *, config_hash: str, resume: bool) -> None:
    """Refuse, before any work is started, a sweep that :func:`open_store` would refuse.

    Checks, without writing or keeping anything open: the directory's lock is free; an existing store is
    resumed (not overwritten), is a sweep store, is undamaged and has the same configuration hash.

    Raises
    ------
    ConfigError
        As :func:`open_store` (damaged store, existing store without ``resume``, other configuration).
    StoreLockedError
        If another sweep holds the directory's lock.
    """
    path = Path(path)
    if path.parent.is_dir():
        os.close(_acquire_lock(path.parent))  # taken and released: only its availability is checked
    _inspect(path, config_hash=config_hash, resume=resume)


def _inspect(path: Path, *, config_hash: str, resume: bool) -> None:
    """Read-only checks of an existing store file (nothing to check when there is none)."""
    if not (path.exists() and path.stat().st_size > 0):
        return
    try:
        conn = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    except sqlite3.DatabaseError as exc:
        raise _damaged(path, exc) from None
    try:
        try:
            meta = dict(conn.execute("SELECT key, value FROM meta"))
            conn.execute("SELECT COUNT(*) FROM results").fetchone()
        except sqlite3.DatabaseError as exc:
            raise _damaged(path, exc) from None
        if not resume:
            raise ConfigError(
                f"{path.parent} already holds a sweep ({path.name}); pass --resume to continue it, "
                "or choose a new --out"
            )
        if meta.get("config_hash") != config_hash:
            raise ConfigError(
                f"--resume refused: the sweep in {path.parent} was started with a different configuration "
                f"(stored hash {meta.get('config_hash')}, this configuration {config_hash}); resume it with "
                "the same configuration file, or choose a new --out for the new one"
            )
    finally:
        conn.close()


def _check_existing(conn: sqlite3.Connection, path: Path, names: list[str], config_hash: str) -> None:
    try:
        meta = dict(conn.execute("SELECT key, value FROM meta"))
        stored_cols = [r[1] for r in conn.execute("PRAGMA table_info(results)")]
        check = conn.execute("PRAGMA quick_check").fetchone()[0]
    except sqlite3.DatabaseError as exc:
        raise _damaged(path, exc) from None
    if check != "ok":
        raise _damaged(path, check)
    if meta.get("schema_version") != SCHEMA_VERSION or stored_cols != names:
        raise ConfigError(
            f"{path} was written by another version of the sweep (schema {meta.get('schema_version')!r}); "
            "it cannot be resumed, choose a new --out"
        )
    if meta.get("config_hash") != config_hash:
        raise ConfigError(
            f"--resume refused: the sweep in {path.parent} was started with a different configuration "
            f"(stored hash {meta.get('config_hash')}, this configuration {config_hash}); resume it with "
            "the same configuration file, or choose a new --out for the new one"
        )


def read_rows(path: str | os.PathLike) -> list[tuple]:
    """Read every results row of a store read-only, as raw tuples ordered by primary key.

    Safe while a sweep is writing (WAL readers do not block the writer).  Meant for inspection and tests.

    Parameters
    ----------
    path : path-like
        The SQLite file.

    Returns
    -------
    list of tuple
    """
    conn = sqlite3.connect(f"file:{Path(path)}?mode=ro", uri=True)
    try:
        return list(conn.execute("SELECT * FROM results ORDER BY point, method"))
    finally:
        conn.close()
