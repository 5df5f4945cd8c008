"""Baselines: freeze a run's numbers for a later regression check (no rendering).

:func:`freeze` turns the latest run of a results store into a baseline (a plain dict, schema in
docs/ci.md): per cell group (agent label × algorithm) and run-level metric, the per-seed values, their
summary, the metric's unit and direction on the group's task, and a fingerprint of everything that
changes the numbers; :func:`load_baseline` reads one back, checked. Comparing a later run with it is
:mod:`synbench.gate.check`. Every unusable input raises
:class:`~synbench.errors.BaselineError` (or :class:`~synbench.errors.StoreError`) with one line.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from synbench.errors import BaselineError
from synbench.gate.tolerance import (
    parse_rule,
)
from synbench.metric_table import run_definitions_from_dicts
from synbench.store import Store

BASELINE_SCHEMA = "synbench.baseline"
BASELINE_SCHEMA_VERSION = 1

_RUN_FIELDS = ("name", "source", "reduce", "unit", "direction", "direction_by_task", "respects_flags")
_CHECKPOINT_FIELDS = ("name", "unit", "direction", "direction_by_task")
"""The fields of the metric table that change numbers or verdicts (labels and descriptions do not)."""


# --------------------------------------------------------------------------------------------------
# Fingerprint
# --------------------------------------------------------------------------------------------------
def _sha256(payload: Any) -> str:
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str)
    return "sha256:" + hashlib.sha256(text.encode("utf-8")).hexdigest()


def fingerprint(cell_ids: Sequence[str], metric_table: Mapping[str, Any]) -> dict[str, str]:
    """The hashes of what changes a run's numbers.

    A cell id already hashes the agent, its parameters, the algorithm, its hyperparameters, the seed,
    the budget, the checkpoint schedule, the evaluation settings and the device; the metric table adds
    which metrics exist, what they reduce and how, their units and directions.

    Returns:
        ``{"cells": …, "metric_table": …, "numbers": …}``, each ``"sha256:<hex>"``; ``numbers`` hashes
        the other two.
    """
    table = {
        "run": [{k: row.get(k) for k in _RUN_FIELDS} for row in metric_table.get("run", [])],
        "checkpoint": [
            {k: row.get(k) for k in _CHECKPOINT_FIELDS} for row in metric_table.get("checkpoint", [])
        ],
    }
    cells = _sha256(sorted(cell_ids))
    metrics = _sha256(table)
    return {"cells": cells, "metric_table": metrics, "numbers": _sha256({"cells": cells, "metrics": metrics})}


# --------------------------------------------------------------------------------------------------
# Freezing a run
# --------------------------------------------------------------------------------------------------
def _finite(value: Any) -> float | None:
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value) if math.isfinite(value) else None


def summarise(values: Sequence[float | None]) -> dict[str, Any]:
    """Mean, sd (ddof 1; ``None`` for n < 2) and n of the finite values of ``values``."""
    kept = [v for v in (_finite(x) for x in values) if v is not None]
    if not kept:
        return {"mean": None, "sd": None, "n": 0}
    array = np.asarray(kept, dtype=float)
    sd = float(array.std(ddof=1)) if array.size > 1 else None
    return {"mean": float(array.mean()), "sd": sd, "n": int(array.size)}


def _groups(cells: list[dict[str, Any]]) -> dict[tuple[str, str], list[dict[str, Any]]]:
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for cell in cells:
        groups.setdefault((cell["agent_label"], cell["algorithm"]), []).append(cell)
    for members in groups.values():
        members.sort(key=lambda c: c["seed"])
    return groups


def freeze(
    store: Store,
    declared_tolerances: Mapping[str, str] | None = None,
    allow_unfinished: bool = False,
    synbench_version: str | None = None,
) -> dict[str, Any]:
    """The baseline of the store's latest run.

    Args:
        store: an open results store.
        declared_tolerances: run-level metric name → the default rule its metric declares.
        allow_unfinished: freeze a run whose cells are not all done (their values are ``None``).
        synbench_version: recorded in the baseline (default: the installed synbench's).

    Raises:
        BaselineError: for an unfinished run without ``allow_unfinished``.
    """
    from synbench.version import VERSION as __version__

    run = store.latest_run()
    cells = store.cells(run["cells"])
    unfinished = [c for c in cells if c["status"] != "done"]
    if unfinished and not allow_unfinished:
        first = unfinished[0]
        raise BaselineError(
            f"{store.root}: {len(unfinished)} of the run's {len(cells)} cells are not done (e.g. "
            f"{first['id']}: {first['status']}); finish the run (re-run the same `synbench run` command) "
            f"or pass --allow-unfinished"
        )
    definitions = run_definitions_from_dicts(run["metric_table"]["run"])
    declared = dict(declared_tolerances or {})
    groups = []
    for (label, algorithm), members in _groups(cells).items():
        kind = str(members[0].get("performance", "distance"))
        values = {c["id"]: store.run_metrics(c["id"]) if c["status"] == "done" else {} for c in members}
        metrics = {}
        for d in definitions:
            series = [_finite(values[c["id"]].get(d.name)) for c in members]
            metrics[d.name] = {
                "unit": d.unit,
                "direction": d.direction_for(kind),
                "values": series,
                **summarise(series),
            }
        groups.append(
            {
                "agent": label,
                "agent_name": members[0]["agent"],
                "algorithm": algorithm,
                "performance_kind": kind,
                "cells": [{"id": c["id"], "seed": c["seed"], "status": c["status"]} for c in members],
                "metrics": metrics,
            }
        )
    suite = run["suite"]
    return {
        "schema": BASELINE_SCHEMA,
        "schema_version": BASELINE_SCHEMA_VERSION,
        "synbench_version": synbench_version or __version__,
        "suite": {
            "name": suite.get("suite", {}).get("name"),
            "profile": suite.get("profile"),
            "seeds": suite.get("seeds"),
        },
        "fingerprint": fingerprint(run["cells"], run["metric_table"]),
        "cells": sorted(run["cells"]),
        "unfinished": [c["id"] for c in unfinished],
        "metrics": [
            {
                "name": d.name,
                "source": d.source,
                "label": d.label,
                "unit": d.unit,
                "direction": d.direction,
                "direction_by_task": dict(d.direction_by_task),
                "tolerance": declared.get(d.name),
            }
            for d in definitions
        ],
        "groups": groups,
        "provenance": run["provenance"],
    }


def declared_tolerances(metrics: Any, definitions: Sequence[Mapping[str, Any]]) -> dict[str, str]:
    """Run-level metric → the default tolerance rule its registered metric declares.

    A metric declares one with the optional attribute ``check_tolerance``: a rule for all its run-level
    values, or a mapping run-level name → rule.

    Args:
        metrics: the metric registry (``Plugins.metrics``).
        definitions: the run's run-level metric table rows (``name`` and ``source``).

    Raises:
        BaselineError: for a declared rule that does not parse (naming the metric).
    """
    found = {}
    for row in definitions:
        source = row.get("source")
        if source not in metrics:
            continue
        declared = getattr(metrics.get(source), "check_tolerance", None)
        if isinstance(declared, Mapping):
            declared = declared.get(row["name"])
        if declared is None:
            continue
        try:
            parse_rule(declared)
        except ValueError as exc:
            raise BaselineError(f"metric '{source}' (plugin): check_tolerance: {exc}") from None
        found[row["name"]] = str(declared)
    return found


# --------------------------------------------------------------------------------------------------
# Reading a baseline
# --------------------------------------------------------------------------------------------------
def _require(condition: bool, path: Path, what: str) -> None:
    if not condition:
        raise BaselineError(
            f"{path}: malformed baseline: {what}; regenerate it with `synbench baseline DIR --output {path}`"
        )


def load_baseline(path: Path) -> dict[str, Any]:
    """Read and validate a baseline file.

    Raises:
        BaselineError: for a missing file, a directory, a file that is not JSON (e.g. truncated), of
            another schema, of a newer schema version, or without the fields a check needs.
    """
    path = Path(path)
    if path.is_dir():
        raise BaselineError(f"{path}: is a directory, not a baseline file (give the .json file)")
    if not path.is_file():
        raise BaselineError(
            f"{path}: no such baseline file; create one with `synbench baseline DIR --output {path}`"
        )
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise BaselineError(f"{path}: not a JSON text file ({exc.reason})") from None
    except json.JSONDecodeError as exc:
        raise BaselineError(
            f"{path}: not valid JSON (truncated or not a baseline?): {exc.msg} at line {exc.lineno} "
            f"column {exc.colno}"
        ) from None
    if not isinstance(data, dict) or data.get("schema") != BASELINE_SCHEMA:
        schema = data.get("schema") if isinstance(data, dict) else type(data).__name__
        raise BaselineError(
            f"{path}: not a synbench baseline (schema {schema!r}, expected {BASELINE_SCHEMA!r}); create one "
            f"with `synbench baseline DIR --output FILE`"
        )
    version = data.get("schema_version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise BaselineError(
            f"{path}: malformed baseline: schema_version {version!r} is not a positive integer"
        )
    if version > BASELINE_SCHEMA_VERSION:
        raise BaselineError(
            f"{path}: baseline schema_version {version} was written by a newer synbench; this synbench reads "
            f"version {BASELINE_SCHEMA_VERSION}: upgrade synbench or regenerate the baseline"
        )
    _validate_structure(data, path)
    return data


def _validate_structure(data: dict[str, Any], path: Path) -> None:
    suite, prints = data.get("suite"), data.get("fingerprint")
    _require(isinstance(suite, dict) and isinstance(suite.get("name"), str), path, "suite.name is missing")
    _require(
        isinstance(prints, dict)
        and all(isinstance(prints.get(k), str) for k in ("cells", "metric_table", "numbers")),
        path,
        "fingerprint.cells/metric_table/numbers are missing",
    )
    _require(
        isinstance(data.get("cells"), list) and all(isinstance(c, str) for c in data["cells"]),
        path,
        "cells is not a list of cell ids",
    )
    metrics = data.get("metrics")
    _require(
        isinstance(metrics, list)
        and all(isinstance(m, dict) and isinstance(m.get("name"), str) for m in metrics),
        path,
        "metrics is not a list of metrics",
    )
    groups = data.get("groups")
    _require(isinstance(groups, list), path, "groups is not a list")
    names = {m["name"] for m in metrics}
    for index, group in enumerate(groups):
        where = f"groups[{index}]"
        _require(isinstance(group, dict), path, f"{where} is not an object")
        _require(
            all(isinstance(group.get(k), str) for k in ("agent", "algorithm")),
            path,
            f"{where}: agent/algorithm",
        )
        cells = group.get("cells")
        _require(
            isinstance(cells, list)
            and all(isinstance(c, dict) and isinstance(c.get("id"), str) for c in cells),
            path,
            f"{where}.cells is not a list of cells",
        )
        entries = group.get("metrics")
        _require(isinstance(entries, dict), path, f"{where}.metrics is not an object")
        for name, entry in entries.items():
            spot = f"{where}.metrics.{name}"
            _require(name in names, path, f"{spot}: not in the baseline's metrics")
            _require(isinstance(entry, dict), path, f"{spot} is not an object")
            values = entry.get("values")
            _require(
                isinstance(values, list) and len(values) == len(cells), path, f"{spot}.values: one per cell"
            )
            _require(
                all(v is None or (_finite(v) is not None) for v in values),
                path,
                f"{spot}.values: not numbers",
            )
            _require(entry.get("direction") in ("higher", "lower", "neither"), path, f"{spot}.direction")
