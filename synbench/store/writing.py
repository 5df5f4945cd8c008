"""Writing a results store: the one writer, owned by the ``synbench run`` process (the driver).

Workers never open the store: a cell's checkpoints, with their rollout and model files, come to the
driver as messages (:mod:`synbench.execution.cell_messages`), and :class:`StoreWriter` writes them. Every
write is one transaction (files: a temp file + rename, before the row that names them), and a cell is marked
``done`` only in the transaction that writes its run-level metrics, so an interrupted run never leaves a
half-finished cell that looks finished, nor a checkpoint row whose files are missing.
"""

from __future__ import annotations

import json
import re
import shutil
import time
from collections.abc import Mapping
from pathlib import Path, PurePosixPath
from typing import Any

from synbench.errors import StoreError
from synbench.store.files import atomic_write_bytes, atomic_write_text
from synbench.store.reading import Store
from synbench.store.records import CheckpointRecord, finite_or_none

CELL_FILE_KINDS = ("rollouts", "models", "synergies")
"""The sub-directories of ``cells/<cell id>/`` that hold a cell's files."""

_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._=-]{0,199}")
_WRITE = "cannot write the results store"


def cell_file(cell_id: str, kind: str, name: str) -> str:
    """The store-relative path of one of a cell's files: ``cells/<cell id>/<kind>/<name>``."""
    return f"cells/{cell_id}/{kind}/{name}"


class StoreWriter:
    """Writes runs, cells and checkpoints into a :class:`Store` opened with ``Store.create``.

    Args:
        store: the store to write (it stays readable through ``writer.store``).
    """

    def __init__(self, store: Store) -> None:
        if store.read_only:
            raise ValueError("StoreWriter needs a store opened with Store.create, not Store.open")
        self.store = store
        self.root = store.root

    @classmethod
    def open(cls, root: Path) -> StoreWriter:
        """Create or open ``root`` for writing (the schema created or migrated: ``Store.create``)."""
        return cls(Store.create(root))

    def close(self) -> None:
        """Close the database connection."""
        self.store.close()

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

        Raises:
            StoreError: if the database or ``suite.json`` cannot be written (full disk, read-only).
        """
        with self.store.sqlite_errors("cannot record the run"), self.store.transaction() as db:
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

    # ------------------------------------------------------------------------------------ cells
    def begin_cell(self, cell_id: str) -> None:
        """Discard any partial results of ``cell_id`` (rows and files) and mark it running."""
        with self.store.sqlite_errors(_WRITE), self.store.transaction() as db:
            for table in ("checkpoints", "checkpoint_metrics", "curves", "run_metrics"):
                db.execute(f"DELETE FROM {table} WHERE cell_id = ?", (cell_id,))
            db.execute(
                "UPDATE cells SET status = 'running', started = ?, finished = NULL, error = NULL "
                "WHERE id = ?",
                (time.time(), cell_id),
            )
        shutil.rmtree(self.store.cell_dir(cell_id), ignore_errors=True)

    def add_checkpoint(
        self, cell_id: str, record: CheckpointRecord, files: Mapping[str, bytes] | None = None
    ) -> None:
        """Write one checkpoint: its files (atomically), then its rows in one transaction.

        Args:
            cell_id: the cell.
            record: the checkpoint's window, flag, metrics, curves and file names.
            files: store-relative path (``cells/<cell id>/rollouts/<step>.npz``, ``…/models/…``) →
                content, written before the rows that name them.

        Raises:
            StoreError: a file path outside the cell's ``rollouts``/``models`` directories, or a write
                that failed (full disk, read-only).
        """
        targets = [(self._cell_path(cell_id, relative), data) for relative, data in (files or {}).items()]
        for path, data in targets:
            atomic_write_bytes(path, data)
        start, length = record.window if record.window else (None, None)
        with self.store.sqlite_errors(_WRITE), self.store.transaction() as db:
            db.execute(
                "INSERT OR REPLACE INTO checkpoints (cell_id, step, window_start, window_length, flagged, "
                "flag_reason, rollout_file, model_file, eval_seconds, train_seconds) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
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
                    finite_or_none(record.train_seconds),
                ),
            )
            db.executemany(
                "INSERT OR REPLACE INTO checkpoint_metrics VALUES (?, ?, ?, ?)",
                [(cell_id, record.step, name, finite_or_none(v)) for name, v in record.metrics.items()],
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
        with self.store.sqlite_errors(_WRITE), self.store.transaction() as db:
            db.executemany(
                "INSERT OR REPLACE INTO run_metrics VALUES (?, ?, ?)",
                [(cell_id, name, finite_or_none(value)) for name, value in run_metrics.items()],
            )
            db.execute(
                "UPDATE cells SET status = 'done', finished = ?, train_seconds = ?, eval_seconds = ? "
                "WHERE id = ?",
                (time.time(), train_seconds, eval_seconds, cell_id),
            )

    def fail_cell(self, cell_id: str, error: str) -> None:
        """Mark a cell failed with the error text (a done cell is never overwritten)."""
        with self.store.sqlite_errors(_WRITE), self.store.transaction() as db:
            db.execute(
                "UPDATE cells SET status = 'failed', finished = ?, error = ? "
                "WHERE id = ? AND status != 'done'",
                (time.time(), error, cell_id),
            )

    def _cell_path(self, cell_id: str, relative: str) -> Path:
        """The absolute path of a cell's file, refusing anything but ``cells/<cell id>/<kind>/<name>``."""
        parts = PurePosixPath(relative).parts
        valid = (
            len(parts) == 4
            and parts[:2] == ("cells", cell_id)
            and parts[2] in CELL_FILE_KINDS
            and _SAFE_NAME.fullmatch(parts[3]) is not None
            and cell_id not in ("", ".", "..")
            and "/" not in cell_id
        )
        if not valid:
            raise StoreError(
                f"{self.root}: refusing to write {relative!r} for cell {cell_id!r}: a cell's files go under "
                f"cells/<cell id>/{{{','.join(CELL_FILE_KINDS)}}}/<file name>"
            )
        return self.root.joinpath(*parts)
