"""Reading a results store: the latest run, its cells, their checkpoints and run-level metrics.

:class:`Store` is what every command that reads results opens (``Store.open(root)``: read-only, never
writing a byte); ``synbench run`` opens it with ``Store.create(root)`` and writes through
:class:`synbench.store.StoreWriter`.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from synbench.errors import StoreError
from synbench.store.database import Database, _json, legacy_metric_table_v1
from synbench.store.records import CheckpointRecord


class Store(Database):
    """A results directory. Open with :meth:`create` (for running) or :meth:`open` (for reading).

    Args:
        root: the results directory.
    """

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
        where = f"runs.{{}} of run {row[0]}"
        table = (
            _json(row[3], self.db_path, where.format("metric_table_json"), dict)
            if row[3] is not None
            else legacy_metric_table_v1()
        )
        return {
            "id": row[0],
            "suite": _json(row[1], self.db_path, where.format("suite_json"), dict),
            "provenance": _json(row[2], self.db_path, where.format("provenance_json"), dict),
            "metric_table": table,
            "cells": cells,
        }

    def cell_status(self, cell_id: str) -> str | None:
        """``"pending"``, ``"running"``, ``"done"`` or ``"failed"`` (``None`` if unknown)."""
        row = self.connection.execute("SELECT status FROM cells WHERE id = ?", (cell_id,)).fetchone()
        return row[0] if row else None

    def done_cells(self, cell_ids: Iterable[str]) -> set[str]:
        """Those of ``cell_ids`` that are finished (status ``done``): what a resumed run skips."""
        wanted = set(cell_ids)
        rows = self.connection.execute("SELECT id FROM cells WHERE status = 'done'").fetchall()
        return {row[0] for row in rows if row[0] in wanted}

    def cell_dir(self, cell_id: str) -> Path:
        """The directory of one cell's array files."""
        return self.root / "cells" / cell_id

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
            where = f"cells.{{}} of cell {cell['id']}"
            cell["agent_params"] = _json(
                cell["agent_params"], self.db_path, where.format("agent_params"), dict
            )
            cell["hyperparameters"] = _json(
                cell["hyperparameters"], self.db_path, where.format("hyperparameters"), dict
            )
            spec = _json(cell.pop("spec"), self.db_path, where.format("spec_json"), dict)
            cell["performance"] = spec.get("performance", "distance")
            cell["checkpoint_schedule"] = spec.get("checkpoints", [])
            for key, empty in (("actuators", []), ("joint_pairs", {}), ("dt", None), ("sweep", None)):
                cell[key] = spec.get(key, empty)  # recorded since schema 2
            cell["posture_joints"] = spec.get("posture_joints", [])  # indices into actuators (AgentInfo)
            cell["evaluated"] = spec.get("evaluated")  # synbench evaluate: the model files, not trained
            # the cell's own trial-to-trial variability (evaluation.variability); stores written before it
            # existed evaluated without any
            cell["variability"] = (spec.get("settings") or {}).get("variability") or {"kind": "none"}
            cell["align"] = (spec.get("settings") or {}).get("align") or "peak"  # the synergy alignment
            cell["settings"] = spec.get("settings")  # every evaluation setting (report_validity)
            by_id[cell["id"]] = cell
        order = cell_ids if cell_ids is not None else sorted(by_id)
        return [by_id[c] for c in order if c in by_id]

    def _has_train_seconds(self) -> bool:
        """Whether the checkpoints table has ``train_seconds`` (schema 3), asked once per connection."""
        known = getattr(self, "_train_seconds_column", None)
        if known is None or known[0] is not self.connection:
            columns = {r[1] for r in self.connection.execute("PRAGMA table_info(checkpoints)")}
            known = (self.connection, "train_seconds" in columns)
            self._train_seconds_column = known
        return known[1]

    def checkpoints(self, cell_id: str) -> list[dict[str, Any]]:
        """A cell's checkpoints in training order, each with its metrics and curves."""
        db = self.connection
        has_train = self._has_train_seconds()
        rows = db.execute(
            "SELECT step, window_start, window_length, flagged, flag_reason, rollout_file, model_file, "
            f"eval_seconds, {'train_seconds' if has_train else 'NULL'} FROM checkpoints WHERE cell_id = ? "
            "ORDER BY step",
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
            curves.setdefault(step, {})[kind] = _json(
                data, self.db_path, f"curves.data_json of cell {cell_id} step {step} ({kind})", list
            )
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
                "train_seconds": train_seconds,
            }
            for step, start, length, flagged, reason, rollout, model, seconds, train_seconds in rows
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
                train_seconds=c["train_seconds"],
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
