"""Results → the JSON report: per-agent tables of algorithms × metrics with statistics (no rendering).

The report is a plain dict (schema in docs/results.md, ``schema_version`` below); every reporter renders
from it alone, so ``synbench report`` can be re-run at any time without training.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from synbench.metrics import stats
from synbench.metrics.synergy import DIRECTIONS as SYNERGY_DIRECTIONS
from synbench.standard_metrics import PERFORMANCE_DIRECTIONS, STANDARD_METRICS
from synbench.store import Store

REPORT_SCHEMA = "synbench.report"
REPORT_SCHEMA_VERSION = 1

TABLE_COLUMNS: dict[str, tuple[str, ...]] = {
    "distance": ("performance", "performance_energy", "energy", "fsa", "dsa", "sea"),
    "tracking_rms": ("performance", "ee_index", "energy", "fsa", "dsa", "sea"),
    "height_rms": ("performance", "energy", "energy_ref", "fsa", "dsa", "sea"),
}
"""Leaderboard columns per performance kind, in order (run-level metrics of each cell)."""

ALL_COLUMNS = (
    "performance",
    "performance_energy",
    "ee_index",
    "energy",
    "energy_ref",
    "energy_index",
    "fsa",
    "dsa",
    "sea",
    "spatial_sa",
    "joint_correlation",
    "gait_phase",
    "return",
    "flagged_checkpoints",
)
"""Every run-level metric summarised in the report; columns not in a table are its extra columns."""

_DIRECTIONS: dict[str, str] = {m.name: m.direction for m in STANDARD_METRICS}
_DIRECTIONS.update(SYNERGY_DIRECTIONS)
_DIRECTIONS["flagged_checkpoints"] = "lower"
_UNITS: dict[str, str] = {m.name: m.unit for m in STANDARD_METRICS}
_UNITS.update(fsa="", dsa="", sea="", spatial_sa="", flagged_checkpoints="")


def _finite(values: list[float | None]) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(v)]


def _summary(values: list[float], seed: int) -> dict[str, Any]:
    if not values:
        return {"mean": None, "sd": None, "n": 0, "ci": None, "values": []}
    s = stats.summary(np.asarray(values), rng=np.random.default_rng(seed))
    ci = None if math.isnan(s.ci_low) else [s.ci_low, s.ci_high]
    return {"mean": s.mean, "sd": None if math.isnan(s.sd) else s.sd, "n": s.n, "ci": ci, "values": values}


def _comparisons(rows: list[dict[str, Any]], columns: tuple[str, ...], test: str) -> list[dict[str, Any]]:
    found = []
    for column in columns:
        for a, b in itertools.combinations(rows, 2):
            xa, xb = a["metrics"][column]["values"], b["metrics"][column]["values"]
            entry = {
                "metric": column,
                "a": a["algorithm"],
                "b": b["algorithm"],
                "test": test,
                "p_value": None,
                "statistic": None,
                "hedges_g": None,
                "warning": None,
            }
            if len(xa) >= 2 and len(xb) >= 2:
                import warnings

                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", stats.SmallSampleWarning)  # reported in "warning"
                    warnings.simplefilter("ignore", RuntimeWarning)  # SciPy on a constant sample (e.g. PD)
                    c = stats.compare(np.asarray(xa), np.asarray(xb), test=test)
                entry.update(
                    p_value=_num(c.p_value),
                    statistic=_num(c.statistic),
                    hedges_g=_num(c.hedges_g),
                    warning=c.warning,
                )
            else:
                entry["warning"] = "needs at least 2 seeds per algorithm"
            found.append(entry)
    adjusted = stats.holm(np.array([np.nan if e["p_value"] is None else e["p_value"] for e in found]))
    for entry, p in zip(found, adjusted, strict=True):
        entry["p_holm"] = _num(p)
    return found


def _num(value: float) -> float | None:
    return float(value) if value is not None and math.isfinite(value) else None


def build_report(store: Store, test: str = "welch") -> dict[str, Any]:
    """The JSON report of the store's latest run.

    Args:
        store: an open results store.
        test: the two-sample test between algorithms (``"welch"``, ``"student"``, ``"mannwhitney"``).
    """
    run = store.latest_run()
    cells = store.cells(run["cells"])
    columns = ALL_COLUMNS
    cell_entries = []
    for cell in cells:
        checkpoints = store.checkpoints(cell["id"])
        cell_entries.append(
            {**cell, "checkpoints": checkpoints, "run_metrics": store.run_metrics(cell["id"])}
        )
    tables = []
    for label in dict.fromkeys(c["agent_label"] for c in cell_entries):
        members = [c for c in cell_entries if c["agent_label"] == label]
        rows = []
        for algorithm in dict.fromkeys(c["algorithm"] for c in members):
            done = [c for c in members if c["algorithm"] == algorithm and c["status"] == "done"]
            metrics = {
                col: _summary(_finite([c["run_metrics"].get(col) for c in done]), seed=len(rows))
                for col in columns
            }
            rows.append(
                {
                    "algorithm": algorithm,
                    "n": len(done),
                    "seeds": [c["seed"] for c in done],
                    "metrics": metrics,
                    "pending": sum(c["status"] != "done" for c in members if c["algorithm"] == algorithm),
                }
            )
        performance_kind = _performance_kind(members)
        shown = TABLE_COLUMNS.get(performance_kind, TABLE_COLUMNS["distance"])
        directions = {col: _DIRECTIONS.get(col, "higher") for col in columns}
        directions["performance"] = PERFORMANCE_DIRECTIONS.get(performance_kind, "higher")
        tables.append(
            {
                "agent": label,
                "agent_name": members[0]["agent"],
                "params": members[0]["agent_params"],
                "performance_kind": performance_kind,
                "columns": list(shown),
                "extra_columns": [c for c in ALL_COLUMNS if c not in shown],
                "directions": directions,
                "rows": rows,
                "comparisons": _comparisons(rows, shown, test),
            }
        )
    return {
        "schema": REPORT_SCHEMA,
        "schema_version": REPORT_SCHEMA_VERSION,
        "suite": {k: run["suite"].get(k) for k in ("suite", "profile", "seeds", "training", "evaluation")},
        "provenance": run["provenance"],
        "test": test,
        "units": {col: _UNITS.get(col, "") for col in columns},
        "tables": tables,
        "cells": cell_entries,
    }


def _performance_kind(members: list[dict[str, Any]]) -> str:
    return str(members[0].get("performance", "distance"))
