"""Reporters whose output other tools read: a tidy long table (pandas, polars, R) and rliable's score arrays.

- ``tidy`` (CSV): one row per cell × checkpoint × per-checkpoint metric and per cell × run-level metric:
  ``run, agent, configuration, algorithm, seed, level, step, metric, value, flagged, flag_reason,
  wall_seconds`` (``level`` is ``checkpoint`` or ``run``; a run-level row's ``step`` is its cell's final
  checkpoint; an empty ``value`` is not applicable; ``wall_seconds`` is the cell's training and
  evaluation time up to the end of that checkpoint, empty where the store has no training seconds).
  Text cells are escaped against spreadsheet formulas.
- ``rliable`` (JSON): per run-level metric, rliable's ``{algorithm: runs × tasks}`` score matrices (the
  configurations are the tasks, in report order; a missing run is ``null``), raw, with each task's min and
  max over every algorithm's runs so a reader can normalise as synbench aggregate does (docs/metrics.md
  §12), and the metric's direction per task.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping
from typing import Any, TextIO

from synbench_reports.escaping import csv_cell

TIDY_COLUMNS = (
    "run",
    "agent",
    "configuration",
    "algorithm",
    "seed",
    "level",
    "step",
    "metric",
    "value",
    "flagged",
    "flag_reason",
    "wall_seconds",
)
"""The columns of the ``tidy`` table, in order."""


def wall_seconds(checkpoints: list[Mapping[str, Any]]) -> list[float | None]:
    """Per checkpoint, the cell's wall seconds (training + evaluation) up to the end of its evaluation.

    ``None`` from the first checkpoint without training seconds on (a store of schema version 2, or
    model files of ``synbench evaluate``, which trained elsewhere).
    """
    total: float | None = 0.0
    out: list[float | None] = []
    for checkpoint in checkpoints:
        train, evaluate = checkpoint.get("train_seconds"), checkpoint.get("eval_seconds")
        if total is None or train is None or evaluate is None:
            total = None
        else:
            total += float(train) + float(evaluate)
        out.append(total)
    return out


def _number(value: Any) -> str:
    return "" if value is None or (isinstance(value, float) and not math.isfinite(value)) else repr(value)


class TidyReporter:
    """The report as one long table: every checkpoint's and every run's metrics, one value per row."""

    name = "tidy"
    description = "one CSV row per cell × checkpoint × metric (and per run-level metric): pandas reads it"

    def render(self, report: Mapping[str, Any], stream: TextIO) -> None:
        """Write the header (:data:`TIDY_COLUMNS`) and every row."""
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(TIDY_COLUMNS)
        for cell in report["cells"]:
            who = [csv_cell(cell["id"]), csv_cell(cell["agent"]), csv_cell(cell["agent_label"])]
            who += [csv_cell(cell["algorithm"]), cell["seed"]]
            checkpoints = cell.get("checkpoints") or []
            clock = wall_seconds(checkpoints)
            for checkpoint, seconds in zip(checkpoints, clock, strict=True):
                flagged = "true" if checkpoint.get("flagged") else "false"
                reason = csv_cell(checkpoint.get("flag_reason") or "")
                for metric, value in sorted((checkpoint.get("metrics") or {}).items()):
                    row = [
                        *who,
                        "checkpoint",
                        checkpoint["step"],
                        csv_cell(metric),
                        _number(value),
                        flagged,
                        reason,
                        _number(seconds),
                    ]
                    writer.writerow(row)
            final = checkpoints[-1]["step"] if checkpoints else ""
            total = _number(clock[-1]) if clock else ""
            for metric, value in (cell.get("run_metrics") or {}).items():
                writer.writerow([*who, "run", final, csv_cell(metric), _number(value), "", "", total])


class RliableReporter:
    """rliable's inputs: per metric, one runs × tasks score matrix per algorithm (JSON)."""

    name = "rliable"
    description = "rliable's score arrays per run-level metric: {algorithm: runs × tasks} (JSON)"

    def render(self, report: Mapping[str, Any], stream: TextIO) -> None:
        """Write ``{"schema", "tasks", "metrics": {name: {directions, task_min, task_max, scores}}}``."""
        json.dump(rliable_scores(report), stream, indent=1)
        stream.write("\n")


def rliable_scores(report: Mapping[str, Any]) -> dict[str, Any]:
    """The score matrices of every run-level metric of ``report`` (see :class:`RliableReporter`)."""
    tasks = [t["agent"] for t in report["tables"]]
    cells = [c for c in report["cells"] if c.get("status") == "done"]
    algorithms = list(dict.fromkeys(c["algorithm"] for c in cells))
    out: dict[str, Any] = {"schema": "synbench.rliable", "schema_version": 1, "tasks": tasks, "metrics": {}}
    for definition in report["metrics"]:
        name = definition["name"]
        columns = {
            a: [[c["run_metrics"].get(name) for c in cells if c["algorithm"] == a and c["agent_label"] == t]
                for t in tasks]
            for a in algorithms
        }  # fmt: skip
        runs = max((len(column) for per_task in columns.values() for column in per_task), default=0)
        scores = {
            a: [[_finite(per_task[t][r]) if r < len(per_task[t]) else None for t in range(len(tasks))]
                for r in range(runs)]
            for a, per_task in columns.items()
        }  # fmt: skip
        pooled = [
            [v for a in algorithms for v in columns[a][t] if _finite(v) is not None]
            for t in range(len(tasks))
        ]
        kinds = {c["agent_label"]: c.get("performance") or "distance" for c in cells}
        by_task = definition.get("direction_by_task") or {}
        out["metrics"][name] = {
            "directions": [by_task.get(kinds.get(t, "distance"), definition["direction"]) for t in tasks],
            "task_min": [min(p) if p else None for p in pooled],
            "task_max": [max(p) if p else None for p in pooled],
            "scores": scores,
        }
    return out


def _finite(value: Any) -> float | None:
    return float(value) if isinstance(value, int | float) and math.isfinite(value) else None
