"""The results database: its schema and versions, opening it for writing or reading, transactions.

``synbench.db`` is SQLite in WAL mode. Schema versions: 2 records each run's metric table
(``runs.metric_table_json``); 3 each checkpoint's training seconds (``checkpoints.train_seconds``). An
older store is read as it is — a version-1 store's (synbench 0.1.0 before the metric table) runs get the
metric table that version computed (:data:`LEGACY_METRIC_TABLE_V1`), a version-2 store's checkpoints no
training seconds (``None``) — and is migrated in place, additive ``ALTER TABLE`` only, the first time
``synbench run`` writes to it.

Every SQLite or file-system error becomes one :class:`~synbench.errors.StoreError` line naming the
database and what to do.
"""

from __future__ import annotations

import json
import os
import sqlite3
import urllib.parse
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

from synbench.errors import StoreError
from synbench.store.files import file_error

SCHEMA_VERSION = 3
DB_NAME = "synbench.db"
_MIGRATABLE = (1, 2)

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT, started REAL NOT NULL, profile TEXT,
    suite_json TEXT NOT NULL, provenance_json TEXT NOT NULL, metric_table_json TEXT
);
CREATE TABLE IF NOT EXISTS run_cells (
    run_id INTEGER NOT NULL REFERENCES runs(id), cell_id TEXT NOT NULL, position INTEGER NOT NULL,
    PRIMARY KEY (run_id, cell_id)
);
CREATE TABLE IF NOT EXISTS cells (
    id TEXT PRIMARY KEY, agent TEXT NOT NULL, agent_label TEXT NOT NULL, agent_params TEXT NOT NULL,
    algorithm TEXT NOT NULL, hyperparameters TEXT NOT NULL, seed INTEGER NOT NULL,
    spec_json TEXT NOT NULL, status TEXT NOT NULL, started REAL, finished REAL, error TEXT,
    train_seconds REAL, eval_seconds REAL
);
CREATE TABLE IF NOT EXISTS checkpoints (
    cell_id TEXT NOT NULL REFERENCES cells(id), step INTEGER NOT NULL,
    window_start INTEGER, window_length INTEGER, flagged INTEGER NOT NULL, flag_reason TEXT,
    rollout_file TEXT, model_file TEXT, eval_seconds REAL, train_seconds REAL,
    PRIMARY KEY (cell_id, step)
);
CREATE TABLE IF NOT EXISTS checkpoint_metrics (
    cell_id TEXT NOT NULL, step INTEGER NOT NULL, metric TEXT NOT NULL, value REAL,
    PRIMARY KEY (cell_id, step, metric)
);
CREATE TABLE IF NOT EXISTS curves (
    cell_id TEXT NOT NULL, step INTEGER NOT NULL, kind TEXT NOT NULL, data_json TEXT NOT NULL,
    PRIMARY KEY (cell_id, step, kind)
);
CREATE TABLE IF NOT EXISTS run_metrics (
    cell_id TEXT NOT NULL, metric TEXT NOT NULL, value REAL, PRIMARY KEY (cell_id, metric)
);
"""


_DAMAGED = "restore the directory from a backup, or re-run the suite into a new --out directory"


def _sqlite_advice(exc: sqlite3.DatabaseError) -> str:
    text = str(exc).lower()
    if "full" in text:
        return "free some space, or choose another --out"
    if "readonly" in text or "read-only" in text:
        return "the store is read-only; copy it to writable storage, or choose another --out"
    if "unable to open" in text:
        return "check that the file exists and is readable"
    if "locked" in text or "busy" in text:
        return "another process holds the database; wait for it, or choose another --out"
    return _DAMAGED


def _version(value: object, db_path: Path) -> int:
    """A ``schema_version`` value of the meta table as an integer (anything else: a damaged store)."""
    try:
        return int(str(value).strip())
    except ValueError:
        raise StoreError(
            f"{db_path}: the meta table's schema_version is {str(value)[:40]!r}, not an integer: the store "
            f"is damaged; {_DAMAGED}"
        ) from None


_JSON_KIND = {dict: "an object", list: "an array"}


def _json(text: str | None, db_path: Path, where: str, expect: type | None = None) -> Any:
    """Decode a JSON column, naming the database, the table/row and column when it is not valid."""
    try:
        value = json.loads(text) if text is not None else None
    except (TypeError, ValueError) as exc:
        raise StoreError(f"{db_path}: {where} is not valid JSON ({exc}); {_DAMAGED}") from None
    if expect is not None and not isinstance(value, expect):
        raise StoreError(
            f"{db_path}: {where} holds a JSON {type(value).__name__}, not {_JSON_KIND[expect]}; {_DAMAGED}"
        )
    return value


_D = TypeVar("_D", bound="Database")


class Database:
    """The SQLite database of a results directory: opening, schema checks, transactions.

    Open with :meth:`create` (for running) or :meth:`open` (for reading); :class:`synbench.store.Store`
    adds the queries.

    Args:
        root: the results directory.
    """

    def __init__(self, root: Path, read_only: bool = False) -> None:
        self.root = Path(root)
        self.db_path = self.root / DB_NAME
        self.read_only = read_only
        self._connection: sqlite3.Connection | None = None

    @classmethod
    def create(cls: type[_D], root: Path) -> _D:
        """Open ``root`` for writing, creating the directory and the schema if needed."""
        store = cls(root)
        try:
            store.root.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise file_error(store.root, exc, "cannot create the results directory") from None
        with store.sqlite_errors("cannot write the results store"):
            existed = store.db_path.is_file() and store.db_path.stat().st_size > 0
            store._check_schema(allow_missing=True, allow_old=True)
            if existed:
                store._check_integrity()
            store.connection.executescript(_SCHEMA)
            with store.transaction() as db:
                row = db.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
                if row is None:
                    db.execute("INSERT INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
                elif _version(row[0], store.db_path) in _MIGRATABLE:
                    store._migrate(db, int(row[0]))
            store._check_schema()
        return store

    @classmethod
    def open(cls: type[_D], root: Path) -> _D:
        """Open an existing results directory for reading: nothing in it is written, ever.

        SQLite opens the database read-only. Where no writer has it open (no ``-wal``/``-shm`` file) or
        the directory cannot be written, it is opened ``immutable``, so no ``-wal``/``-shm`` file is
        created: a finished store can be reported from read-only media. The database's integrity is
        checked first (``PRAGMA quick_check``).

        Raises:
            StoreError: if ``root`` is not a results directory, or its database is unreadable, damaged
                or of another schema version.
        """
        store = cls(root, read_only=True)
        if store.root.exists() and not store.root.is_dir():
            raise StoreError(
                f"{store.root}: is a file, not a results directory (give the directory that --out named)"
            )
        if not store.db_path.is_file():
            raise StoreError(
                f"{store.root}: not a synbench results directory (no {DB_NAME}). "
                f"Run `synbench run SUITE --out {store.root}` first."
            )
        with store.sqlite_errors("cannot read the results store"):
            store._check_schema(allow_old=True)
            store._check_integrity()
        return store

    @contextmanager
    def sqlite_errors(self, what: str) -> Iterator[None]:
        """Turn SQLite's and the file system's errors into one :class:`StoreError` naming the database.

        ``what`` says what failed (``"cannot record the run"``); the connection is closed on an error.
        """
        try:
            yield
        except StoreError:
            self.close()
            raise
        except sqlite3.DatabaseError as exc:
            self.close()
            raise StoreError(f"{self.db_path}: {what} ({exc}); {_sqlite_advice(exc)}") from None
        except OSError as exc:
            self.close()
            raise file_error(self.db_path, exc, what) from None

    def _check_integrity(self) -> None:
        """Raise :class:`StoreError` if SQLite finds the database damaged (a garbled page, a torn write)."""
        try:
            rows = self.connection.execute("PRAGMA quick_check(1)").fetchall()
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.db_path}: the results database is damaged ({exc}); {_DAMAGED}") from None
        if rows != [("ok",)]:
            detail = " ".join(" ".join(str(r[0]) for r in rows).split())[:200]
            raise StoreError(f"{self.db_path}: the results database is damaged ({detail}); {_DAMAGED}")

    def _migrate(self, db: sqlite3.Connection, version: int) -> None:
        """Upgrade a store of an older schema version in place (additive only; inside a transaction)."""
        if version <= 1:
            columns = {row[1] for row in db.execute("PRAGMA table_info(runs)")}
            if "metric_table_json" not in columns:
                db.execute("ALTER TABLE runs ADD COLUMN metric_table_json TEXT")
        if version <= 2:
            columns = {row[1] for row in db.execute("PRAGMA table_info(checkpoints)")}
            if "train_seconds" not in columns:
                db.execute("ALTER TABLE checkpoints ADD COLUMN train_seconds REAL")
        db.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),))

    @property
    def schema_version(self) -> int | None:
        """The store's schema version (``None`` for a database without synbench's meta table)."""
        try:
            row = self.connection.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        except sqlite3.OperationalError as exc:
            if "no such table" in str(exc):
                return None
            raise StoreError(f"{self.db_path}: not a readable synbench database ({exc})") from None
        except sqlite3.DatabaseError as exc:
            raise StoreError(
                f"{self.db_path}: not a readable synbench database ({exc}); {_DAMAGED}"
            ) from None
        return _version(row[0], self.db_path) if row else None

    def _check_schema(self, allow_missing: bool = False, allow_old: bool = False) -> None:
        try:
            version = self.schema_version
        except StoreError:
            raise
        if version is None and allow_missing:
            return
        if allow_old and version in _MIGRATABLE:
            return
        if version != SCHEMA_VERSION:
            raise StoreError(
                f"{self.db_path}: results store schema version {version}, but this synbench reads "
                f"version {SCHEMA_VERSION}. Use the synbench version that wrote it, or re-run into a new "
                f"--out directory."
            )

    @property
    def connection(self) -> sqlite3.Connection:
        """The SQLite connection (60 s busy timeout, autocommit outside transactions).

        Writing (:meth:`create`): WAL mode. Reading (:meth:`open`): a read-only connection that never
        sets the journal mode; see :meth:`open`.
        """
        if self._connection is None:
            if self.read_only:
                self._connection = sqlite3.connect(
                    self._reader_uri(), timeout=60.0, isolation_level=None, uri=True
                )
            else:
                self._connection = sqlite3.connect(self.db_path, timeout=60.0, isolation_level=None)
                self._connection.execute("PRAGMA journal_mode=WAL")
            self._connection.execute("PRAGMA foreign_keys=ON")
        return self._connection

    def _reader_uri(self) -> str:
        """``file:…?mode=ro``, plus ``immutable=1`` unless a writer may be live (a ``-wal``/``-shm`` file)."""
        uri = "file:" + urllib.parse.quote(str(self.db_path.resolve())) + "?mode=ro"
        wal = self.db_path.with_name(DB_NAME + "-wal")
        shm = self.db_path.with_name(DB_NAME + "-shm")
        live = wal.exists() or shm.exists()
        if live and (os.access(self.root, os.W_OK) or shm.exists()):
            return uri  # a run may be writing: read through the WAL, with SQLite's locking
        if live and wal.stat().st_size > 0:
            raise StoreError(
                f"{wal}: the store has writes not yet merged into {DB_NAME}, and its directory is read-only; "
                f"copy the directory to writable storage and report from there"
            )
        return uri + "&immutable=1"

    def close(self) -> None:
        """Close the connection."""
        if self._connection is not None:
            self._connection.close()
            self._connection = None

    @contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """A write transaction (``BEGIN IMMEDIATE`` … ``COMMIT``, rolled back on error)."""
        db = self.connection
        db.execute("BEGIN IMMEDIATE")
        try:
            yield db
        except BaseException:
            if db.in_transaction:
                db.execute("ROLLBACK")
            raise
        db.execute("COMMIT")


def legacy_metric_table_v1() -> dict[str, Any]:
    """The metric table of every run of a version-1 store (the metrics synbench 0.1.0 computed then)."""
    return json.loads(LEGACY_METRIC_TABLE_V1.read_text(encoding="utf-8"))


LEGACY_METRIC_TABLE_V1 = Path(__file__).resolve().parent.parent / "metric_table_v1.json"
"""A frozen record (never derived from today's registry): what a version-1 run's metrics were."""
