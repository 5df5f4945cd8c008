"""The results store: one directory per suite run, an SQLite index and compressed array files.

Layout (documented in docs/results.md)::

    <out>/
      synbench.db                    SQLite (WAL): runs, cells, checkpoints, metrics, curves
      suite.json                     the resolved suite of the latest run, with provenance
      cells/<cell id>/rollouts/<step>.npz   RolloutBatch of every checkpoint
      cells/<cell id>/models/<step>.zip     the model at every checkpoint (if the algorithm saves one)

Every write is a transaction (or temp file + rename); a cell is marked ``done`` only in the same
transaction that writes its run-level metrics, so an interrupted run never leaves a half-finished cell
that looks finished. Several worker processes may write at once (WAL, busy timeout).

Schema versions: 2 records each run's metric table (``runs.metric_table_json``). A version-1 store (synbench
0.1.0 before the metric table) is read as it is, its runs getting the metric table that version computed
(:data:`LEGACY_METRIC_TABLE_V1`), and is migrated in place — one additive ``ALTER TABLE`` — the first time
``synbench run`` writes to it.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sqlite3
import tempfile
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from synbench.errors import StoreError

SCHEMA_VERSION = 2
DB_NAME = "synbench.db"
_MIGRATABLE = (1,)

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
    rollout_file TEXT, model_file TEXT, eval_seconds REAL,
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


@dataclass(frozen=True)
class CheckpointRecord:
    """What one evaluated checkpoint adds to the store.

    Attributes:
        step: env steps of training at this checkpoint.
        window: (start, length) of the synergy window, in steps, or ``None`` if not computed.
        flagged: whether the checkpoint is flagged (near-static); ``flag_reason`` says why.
        metrics: metric name → value (``None`` where not applicable).
        curves: curve kind (``"spatiotemporal_r2"``, ``"spatial_r2"``, ``"spatial_loadings"``) → values.
        rollout_file, model_file: paths relative to the store root (``None`` if not written).
        eval_seconds: wall time of the checkpoint's evaluation.
    """

    step: int
    window: tuple[int, int] | None
    flagged: bool
    flag_reason: str | None
    metrics: Mapping[str, float | None]
    curves: Mapping[str, list[float]]
    rollout_file: str | None
    model_file: str | None
    eval_seconds: float


@dataclass(frozen=True)
class CellProgress:
    """How far one cell is: its status, checkpoints stored and the env steps of the latest one."""

    status: str | None
    checkpoints: int
    latest_step: int


def _clean(value: float | None) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (temp file in the same directory, then rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextmanager
def exclusive_run(root: Path) -> Iterator[None]:
    """Hold ``<root>/.lock`` for the duration of a run, so two runs never compute the same cells at once.

    Raises:
        StoreError: if another process holds the lock (its pid is named).
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - no advisory locks on this platform: run unguarded
        yield
        return
    root.mkdir(parents=True, exist_ok=True)
    path = root / ".lock"
    with open(path, "a+", encoding="utf-8") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise StoreError(
                f"{root}: another synbench run (pid {holder}) is writing to this results directory; wait for "
                f"it to finish, or choose another --out"
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(str(os.getpid()))
        handle.flush()
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


class Store:
    """A results directory. Open with :meth:`create` (for running) or :meth:`open` (for reading).

    Args:
        root: the results directory.
    """

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.db_path = self.root / DB_NAME
        self._connection: sqlite3.Connection | None = None

    # ---------------------------------------------------------------------------------- opening
    @classmethod
    def create(cls, root: Path) -> Store:
        """Open ``root`` for writing, creating the directory and the schema if needed."""
        store = cls(root)
        store.root.mkdir(parents=True, exist_ok=True)
        store._check_schema(allow_missing=True, allow_old=True)
        store.connection.executescript(_SCHEMA)
        with store.transaction() as db:
            row = db.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
            if row is None:
                db.execute("INSERT INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
            elif int(row[0]) in _MIGRATABLE:
                store._migrate(db, int(row[0]))
        store._check_schema()
        return store

    @classmethod
    def open(cls, root: Path) -> Store:
        """Open an existing results directory for reading."""
        store = cls(root)
        if not store.db_path.is_file():
            raise StoreError(
                f"{store.root}: not a synbench results directory (no {DB_NAME}). "
                f"Run `synbench run SUITE --out {store.root}` first."
            )
        store._check_schema(allow_old=True)
        return store

    def _migrate(self, db: sqlite3.Connection, version: int) -> None:
        """Upgrade a store of an older schema version in place (additive only; inside a transaction)."""
        if version == 1:
            columns = {row[1] for row in db.execute("PRAGMA table_info(runs)")}
            if "metric_table_json" not in columns:
                db.execute("ALTER TABLE runs ADD COLUMN metric_table_json TEXT")
        db.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION),))

    @property
    def schema_version(self) -> int | None:
        """The store's schema version (``None`` for a database without synbench's meta table)."""
        try:
            row = self.connection.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        except sqlite3.OperationalError:
            return None
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.db_path}: not a readable synbench database ({exc})") from None
        return int(row[0]) if row else None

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
        """The SQLite connection (WAL mode, 60 s busy timeout, autocommit outside transactions)."""
        if self._connection is None:
            self._connection = sqlite3.connect(self.db_path, timeout=60.0, isolation_level=None)
            self._connection.execute("PRAGMA journal_mode=WAL")
            self._connection.execute("PRAGMA foreign_keys=ON")
        return self._connection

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
            db.execute("ROLLBACK")
            raise
        db.execute("COMMIT")

    # ------------------------------------------------------------------------------------- runs
    def start_run(
        self,
        suite: Mapping[str, Any],
        provenance: Mapping[str, Any],
        cells: list[Mapping],
        metric_table: Mapping[str, Any] | None = None,
    ) -> int:
        """Record a new run of a suite with its cells and metric table; return the run id.

        Existing cells are kept. ``metric_table`` is :meth:`synbench.metric_table.MetricTable.as_dict`.
        """
        with self.transaction() as db:
            cursor = db.execute(
                "INSERT INTO runs (started, profile, suite_json, provenance_json, metric_table_json) "
                "VALUES (?, ?, ?, ?, ?)",
                (
                    time.time(),
                    suite.get("profile"),
                    json.dumps(suite),
                    json.dumps(provenance),
                    None if metric_table is None else json.dumps(metric_table),
                ),
            )
            run_id = int(cursor.lastrowid)
            for position, cell in enumerate(cells):
                db.execute(
                    "INSERT OR IGNORE INTO cells (id, agent, agent_label, agent_params, algorithm, "
                    "hyperparameters, seed, spec_json, status) VALUES (?, ?, ?, ?, ?, ?, ?, ?, 'pending')",
                    (
                        cell["id"],
                        cell["agent"],
                        cell["agent_label"],
                        json.dumps(cell["agent_params"]),
                        cell["algorithm"],
                        json.dumps(cell["hyperparameters"]),
                        cell["seed"],
                        json.dumps(cell),
                    ),
                )
                db.execute("INSERT INTO run_cells VALUES (?, ?, ?)", (run_id, cell["id"], position))
        payload = {"suite": dict(suite), "provenance": dict(provenance), "run_id": run_id}
        atomic_write_text(self.root / "suite.json", json.dumps(payload, indent=2, sort_keys=True))
        return run_id

    def latest_run(self) -> dict[str, Any]:
        """The latest run: id, suite, provenance, metric table and its cell ids in suite order.

        A run recorded by a version-1 store gets :data:`LEGACY_METRIC_TABLE_V1`, the metrics that version
        computed.
        """
        has_table = "metric_table_json" in {r[1] for r in self.connection.execute("PRAGMA table_info(runs)")}
        table_column = "metric_table_json" if has_table else "NULL"
        row = self.connection.execute(
            f"SELECT id, suite_json, provenance_json, {table_column} FROM runs ORDER BY id DESC LIMIT 1"
        ).fetchone()
        if row is None:
            raise StoreError(f"{self.root}: the store holds no run yet")
        cells = [
            r[0]
            for r in self.connection.execute(
                "SELECT cell_id FROM run_cells WHERE run_id = ? ORDER BY position", (row[0],)
            )
        ]
        table = json.loads(row[3]) if row[3] is not None else legacy_metric_table_v1()
        return {
            "id": row[0],
            "suite": json.loads(row[1]),
            "provenance": json.loads(row[2]),
            "metric_table": table,
            "cells": cells,
        }

    # ------------------------------------------------------------------------------------ cells
    def cell_status(self, cell_id: str) -> str | None:
        """``"pending"``, ``"running"``, ``"done"`` or ``"failed"`` (``None`` if unknown)."""
        row = self.connection.execute("SELECT status FROM cells WHERE id = ?", (cell_id,)).fetchone()
        return row[0] if row else None

    def progress(self, cell_ids: list[str]) -> dict[str, CellProgress]:
        """Status, stored checkpoints and latest checkpoint step of each of ``cell_ids``."""
        found = {cid: CellProgress(None, 0, 0) for cid in cell_ids}
        if not cell_ids:
            return found
        marks = ",".join("?" * len(cell_ids))
        counts = {
            cid: (count, step)
            for cid, count, step in self.connection.execute(
                f"SELECT cell_id, COUNT(*), MAX(step) FROM checkpoints WHERE cell_id IN ({marks}) "
                "GROUP BY cell_id",
                cell_ids,
            )
        }
        for cid, status in self.connection.execute(
            f"SELECT id, status FROM cells WHERE id IN ({marks})", cell_ids
        ):
            count, step = counts.get(cid, (0, 0))
            found[cid] = CellProgress(status, count, step)
        return found

    def cell_dir(self, cell_id: str) -> Path:
        """The directory of one cell's array files."""
        return self.root / "cells" / cell_id

    def begin_cell(self, cell_id: str) -> None:
        """Discard any partial results of ``cell_id`` and mark it running."""
        with self.transaction() as db:
            for table in ("checkpoints", "checkpoint_metrics", "curves", "run_metrics"):
                db.execute(f"DELETE FROM {table} WHERE cell_id = ?", (cell_id,))
            db.execute(
                "UPDATE cells SET status = 'running', started = ?, finished = NULL, error = NULL "
                "WHERE id = ?",
                (time.time(), cell_id),
            )
        shutil.rmtree(self.cell_dir(cell_id), ignore_errors=True)

    def add_checkpoint(self, cell_id: str, record: CheckpointRecord) -> None:
        """Write one checkpoint's window, flag, metrics and curves in one transaction."""
        start, length = record.window if record.window else (None, None)
        with self.transaction() as db:
            db.execute(
                "INSERT OR REPLACE INTO checkpoints VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    cell_id,
                    record.step,
                    start,
                    length,
                    int(record.flagged),
                    record.flag_reason,
                    record.rollout_file,
                    record.model_file,
                    record.eval_seconds,
                ),
            )
            db.executemany(
                "INSERT OR REPLACE INTO checkpoint_metrics VALUES (?, ?, ?, ?)",
                [(cell_id, record.step, name, _clean(value)) for name, value in record.metrics.items()],
            )
            db.executemany(
                "INSERT OR REPLACE INTO curves VALUES (?, ?, ?, ?)",
                [
                    (cell_id, record.step, kind, json.dumps([float(v) for v in values]))
                    for kind, values in record.curves.items()
                ],
            )

    def finish_cell(
        self, cell_id: str, run_metrics: Mapping[str, float | None], train_seconds: float, eval_seconds: float
    ) -> None:
        """Write the run-level metrics and mark the cell done, atomically."""
        with self.transaction() as db:
            db.executemany(
                "INSERT OR REPLACE INTO run_metrics VALUES (?, ?, ?)",
                [(cell_id, name, _clean(value)) for name, value in run_metrics.items()],
            )
            db.execute(
                "UPDATE cells SET status = 'done', finished = ?, train_seconds = ?, eval_seconds = ? "
                "WHERE id = ?",
                (time.time(), train_seconds, eval_seconds, cell_id),
            )

    def fail_cell(self, cell_id: str, error: str) -> None:
        """Mark a cell failed with the error text (a done cell is never overwritten)."""
        with self.transaction() as db:
            db.execute(
                "UPDATE cells SET status = 'failed', finished = ?, error = ? "
                "WHERE id = ? AND status != 'done'",
                (time.time(), error, cell_id),
            )

    # ---------------------------------------------------------------------------------- reading
    def cells(self, cell_ids: list[str] | None = None) -> list[dict[str, Any]]:
        """Cell rows (as dicts), in the order of ``cell_ids`` (default: all, by id)."""
        rows = self.connection.execute(
            "SELECT id, agent, agent_label, agent_params, algorithm, hyperparameters, seed, status, "
            "error, train_seconds, eval_seconds, spec_json FROM cells"
        ).fetchall()
        keys = (
            "id",
            "agent",
            "agent_label",
            "agent_params",
            "algorithm",
            "hyperparameters",
            "seed",
            "status",
            "error",
            "train_seconds",
            "eval_seconds",
            "spec",
        )
        by_id = {}
        for row in rows:
            cell = dict(zip(keys, row, strict=True))
            cell["agent_params"] = json.loads(cell["agent_params"])
            cell["hyperparameters"] = json.loads(cell["hyperparameters"])
            spec = json.loads(cell.pop("spec"))
            cell["performance"] = spec.get("performance", "distance")
            cell["checkpoint_schedule"] = spec.get("checkpoints", [])
            for key, empty in (("actuators", []), ("joint_pairs", {}), ("dt", None), ("sweep", None)):
                cell[key] = spec.get(key, empty)  # recorded since schema 2
            by_id[cell["id"]] = cell
        order = cell_ids if cell_ids is not None else sorted(by_id)
        return [by_id[c] for c in order if c in by_id]

    def checkpoints(self, cell_id: str) -> list[dict[str, Any]]:
        """A cell's checkpoints in training order, each with its metrics and curves."""
        db = self.connection
        rows = db.execute(
            "SELECT step, window_start, window_length, flagged, flag_reason, rollout_file, model_file, "
            "eval_seconds FROM checkpoints WHERE cell_id = ? ORDER BY step",
            (cell_id,),
        ).fetchall()
        metrics: dict[int, dict[str, float | None]] = {}
        for step, name, value in db.execute(
            "SELECT step, metric, value FROM checkpoint_metrics WHERE cell_id = ?", (cell_id,)
        ):
            metrics.setdefault(step, {})[name] = value
        curves: dict[int, dict[str, list[float]]] = {}
        for step, kind, data in db.execute(
            "SELECT step, kind, data_json FROM curves WHERE cell_id = ?", (cell_id,)
        ):
            curves.setdefault(step, {})[kind] = json.loads(data)
        return [
            {
                "step": step,
                "window": None if start is None else [start, length],
                "flagged": bool(flagged),
                "flag_reason": reason,
                "rollout_file": rollout,
                "model_file": model,
                "metrics": dict(sorted(metrics.get(step, {}).items())),
                "curves": curves.get(step, {}),
                "eval_seconds": seconds,
            }
            for step, start, length, flagged, reason, rollout, model, seconds in rows
        ]

    def checkpoint_records(self, cell_id: str) -> list[CheckpointRecord]:
        """A cell's checkpoints in training order, as the records that were written."""
        return [
            CheckpointRecord(
                step=c["step"],
                window=None if c["window"] is None else (c["window"][0], c["window"][1]),
                flagged=c["flagged"],
                flag_reason=c["flag_reason"],
                metrics=c["metrics"],
                curves=c["curves"],
                rollout_file=c["rollout_file"],
                model_file=c["model_file"],
                eval_seconds=c["eval_seconds"],
            )
            for c in self.checkpoints(cell_id)
        ]

    def run_metrics(self, cell_id: str) -> dict[str, float | None]:
        """A finished cell's run-level metrics."""
        return dict(
            sorted(
                self.connection.execute(
                    "SELECT metric, value FROM run_metrics WHERE cell_id = ?", (cell_id,)
                ).fetchall()
            )
        )


def legacy_metric_table_v1() -> dict[str, Any]:
    """The metric table of every run of a version-1 store (the metrics synbench 0.1.0 computed then)."""
    return json.loads(LEGACY_METRIC_TABLE_V1.read_text(encoding="utf-8"))


LEGACY_METRIC_TABLE_V1 = Path(__file__).with_name("metric_table_v1.json")
"""A frozen record (never derived from today's registry): what a version-1 run's metrics were."""
