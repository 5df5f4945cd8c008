"""Everything a results store holds but its timings, for comparing two stores number for number.

``python tests/store_contents.py A B`` compares two results directories (or two ``synbench robustness``
output directories: every protocol's store and ``robustness.json``) and prints the first difference.
"""

from __future__ import annotations

import json
import sqlite3
import sys
from pathlib import Path
from typing import Any

import numpy as np

TIMING_COLUMNS = {"started", "finished", "train_seconds", "eval_seconds"}
"""Columns that record when and how long, not what: left out of a store's contents."""


def _rows(db: sqlite3.Connection, table: str) -> list[dict[str, Any]]:
    cursor = db.execute(f"SELECT * FROM {table}")
    names = [d[0] for d in cursor.description]
    rows = [{k: v for k, v in zip(names, row, strict=True) if k not in TIMING_COLUMNS} for row in cursor]
    return sorted(rows, key=lambda r: json.dumps(r, sort_keys=True, default=str))


def _arrays(path: Path) -> dict[str, Any]:
    with np.load(path) as data:
        return {name: (data[name].dtype.str, data[name].shape, data[name].tobytes()) for name in data.files}


def store_contents(root: Path) -> dict[str, Any]:
    """The store's rows (its runs without their ids and start times) and its files' arrays, bit for bit."""
    root = Path(root)
    db = sqlite3.connect(f"file:{root / 'synbench.db'}?mode=ro", uri=True)
    try:
        tables = {
            table: _rows(db, table)
            for table in ("cells", "checkpoints", "checkpoint_metrics", "curves", "run_metrics")
        }
        columns = "profile, suite_json, provenance_json, metric_table_json"
        runs = db.execute(f"SELECT {columns} FROM runs ORDER BY id")
        tables["runs"] = [list(row) for row in runs.fetchall()]
        positions = db.execute("SELECT cell_id, position FROM run_cells ORDER BY run_id, position")
        tables["run_cells"] = [list(row) for row in positions.fetchall()]
    finally:
        db.close()
    files = {
        str(path.relative_to(root)): _arrays(path) for path in sorted((root / "cells").rglob("*.npz"))
    }
    suite = json.loads((root / "suite.json").read_text())
    suite.pop("run_id", None)
    return {"tables": tables, "files": files, "suite.json": suite}


def robustness_contents(out: Path) -> dict[str, Any]:
    """A ``synbench robustness --out`` directory: each protocol's store, its robustness.json but timings."""
    out = Path(out)
    document = json.loads((out / "robustness.json").read_text())
    document.pop("cell_seconds")
    for protocol in document["protocols"]:
        protocol["store"] = Path(protocol["store"]).name
    stores = {p.name: store_contents(p) for p in sorted(out.iterdir()) if (p / "synbench.db").exists()}
    return {"robustness.json": document, "stores": stores}


def first_difference(a: Any, b: Any, where: str = "") -> str | None:
    """Where ``a`` and ``b`` first differ (a path of keys), or ``None`` if they are equal."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return f"{where}: keys {sorted(set(a) ^ set(b))[:5]} in one only"
        for key in a:
            found = first_difference(a[key], b[key], f"{where}/{key}")
            if found:
                return found
        return None
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        if len(a) != len(b):
            return f"{where}: {len(a)} vs {len(b)} items"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            found = first_difference(x, y, f"{where}[{i}]")
            if found:
                return found
        return None
    return None if a == b else f"{where}: {a!r:.200} != {b!r:.200}"


if __name__ == "__main__":
    left, right = (Path(p) for p in sys.argv[1:3])
    read = robustness_contents if (left / "robustness.json").exists() else store_contents
    difference = first_difference(read(left), read(right))
    print("identical" if difference is None else f"differ at {difference}")
    sys.exit(0 if difference is None else 1)
