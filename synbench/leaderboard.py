"""Results → the JSON report: per-agent tables of algorithms × metrics with statistics (no rendering).

The report is a plain dict (schema in docs/results.md, ``schema_version`` below); every reporter renders
from it alone, so ``synbench report`` can be re-run at any time without training. Which run-level metrics
exist, their labels, units, directions and which are leaderboard columns come from the run's metric
table as the store recorded it (:mod:`synbench.metric_table`), never from a list kept here.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from synbench.analysis.report_validity import column_validity, store_validity
from synbench.analysis.studies import build_studies
from synbench.analysis.synergy_analysis import is_degenerate
from synbench.analysis.synergy_report import synergy_sections
from synbench.metric_table import RunMetricDefinition, run_definitions_from_dicts
from synbench.metrics import exact, stats
from synbench.store import Store

REPORT_SCHEMA = "synbench.report"
REPORT_SCHEMA_VERSION = 1


def _finite(values: list[float | None]) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(v)]


def _summary(values: list[float], seed: int) -> dict[str, Any]:
    if not values:
        return {"mean": None, "sd": None, "n": 0, "ci": None, "values": []}
    s = stats.summary(np.asarray(values), rng=np.random.default_rng(seed))
    ci = None if math.isnan(s.ci_low) else [s.ci_low, s.ci_high]
    return {"mean": s.mean, "sd": None if math.isnan(s.sd) else s.sd, "n": s.n, "ci": ci, "values": values}


def _comparisons(
    rows: list[dict[str, Any]], columns: list[str], test: str, group: str
) -> list[dict[str, Any]]:
    """Every pair of algorithms × every column, Holm-adjusted within this group of columns."""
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
                "holm_group": group,
                "p_min_exact": None,
            }
            if len(xa) >= 2 and len(xb) >= 2:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", stats.SmallSampleWarning)  # reported in "warning"
                    warnings.simplefilter("ignore", RuntimeWarning)  # SciPy on a constant sample (e.g. PD)
                    c = stats.compare(np.asarray(xa), np.asarray(xb), test=test)
                entry.update(
                    p_value=_num(c.p_value),
                    statistic=_num(c.statistic),
                    hedges_g=_num(c.hedges_g),
                    warning=c.warning,
                    p_min_exact=_num(c.p_min_exact),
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


def _endpoints(reduce: str, count: int) -> slice:
    """Which checkpoints of a series of ``count`` a reduction reads: the last, the first, … or all."""
    if reduce == "final":
        return slice(count - 1, count)
    if reduce == "first":
        return slice(0, 1)
    if reduce.startswith("mean_last:") and reduce.removeprefix("mean_last:").isdigit():
        return slice(max(0, count - int(reduce.removeprefix("mean_last:"))), count)
    return slice(0, count)


def degenerate_values(
    definitions: tuple[RunMetricDefinition, ...],
    checkpoints: list[dict[str, Any]],
    exclude_flagged: bool,
    values: Mapping[str, float | None] | None = None,
) -> list[str]:
    """The run-level values of one cell that only degenerate checkpoints gave (saturated, not measured).

    For each definition that respects flags (the synergy areas FSA, DSA, SEA), the checkpoints its value
    was reduced from (as :func:`synbench.metric_table.run_level_values` chooses them) are found: the last
    for ``final``, the first for ``first``, both ends for ``delta``, all for the other reductions. The
    value is degenerate when every one of them is flagged degenerate (identical rollouts: R²₁ = 1 and SA =
    K − 1, the maximum, whatever the joints do), e.g. the PD controller's FSA on the 3-DOF arm. With
    ``values`` (the cell's run-level values), a value that is ``None`` (e.g. the DSA of one checkpoint) is
    not applicable, so never degenerate.
    """
    found = []
    for definition in definitions:
        if not definition.respects_flags or (values is not None and values.get(definition.name) is None):
            continue
        series = [
            c
            for c in checkpoints
            if not (exclude_flagged and c.get("flagged"))
            and _finite([c.get("metrics", {}).get(definition.source)])
        ]
        if not series:
            continue
        if definition.reduce == "delta":
            used = [series[0], series[-1]]
        else:
            used = series[_endpoints(definition.reduce, len(series))]
        if used and all(is_degenerate(c.get("flag_reason")) for c in used):
            found.append(definition.name)
    return found


def build_report(
    store: Store, test: str = "welch", validity: bool = True, metrics: Any = None
) -> dict[str, Any]:
    """The JSON report of the store's latest run.

    Args:
        store: an open results store.
        test: the two-sample test between algorithms (``"welch"``, ``"student"``, ``"mannwhitney"``).
        validity: judge every synergy metric on the controls at each configuration's protocol and shape
            (:mod:`synbench.analysis.report_validity`; kept in the store's ``validity.json``) and put the
            verdicts in ``validity`` and ``tables[].validity``; ``False``: both empty.
        metrics: the metric objects to judge (default: the registered ones).
    """
    run = store.latest_run()
    measure = (run["suite"].get("evaluation") or {}).get("energy_measure") or "energy"
    definitions = with_energy_measure_unit(run_definitions_from_dicts(run["metric_table"]["run"]), measure)
    checkpoint_metrics = [
        {**row, "unit": unit} if (unit := _unit_over(row, measure, definitions)) else row
        for row in run["metric_table"].get("checkpoint", [])
    ]
    cells = store.cells(run["cells"])
    exclude = bool((run["suite"].get("evaluation") or {}).get("exclude_flagged"))
    cell_entries = []
    for cell in cells:
        checkpoints = store.checkpoints(cell["id"])
        values = store.run_metrics(cell["id"])
        cell_entries.append(
            {
                **cell,
                "checkpoints": checkpoints,
                "run_metrics": values,
                "degenerate": degenerate_values(definitions, checkpoints, exclude, values),
            }
        )
    judged = store_validity(cell_entries, run["metric_table"], store.root, metrics) if validity else []
    tables = []
    for label in dict.fromkeys(c["agent_label"] for c in cell_entries):
        members = [c for c in cell_entries if c["agent_label"] == label]
        tables.append(_table(label, members, definitions, test))
        tables[-1]["validity"] = column_validity(judged, label, definitions)
    studies = build_studies(cell_entries, [d.as_dict() for d in definitions])
    multiplicity = adjust_study_families(tables, studies)
    return {
        "schema": REPORT_SCHEMA,
        "schema_version": REPORT_SCHEMA_VERSION,
        "suite": {
            k: run["suite"].get(k) for k in ("suite", "profile", "seeds", "agents", "training", "evaluation")
        },
        "provenance": run["provenance"],
        "test": test,
        "units": {d.name: d.unit for d in definitions},
        "metrics": [d.as_dict() for d in definitions],
        "checkpoint_metrics": checkpoint_metrics,
        "tables": tables,
        "studies": studies,
        "multiplicity": multiplicity,
        "synergies": synergy_sections(cell_entries, store.root),
        "validity": judged,
        "cells": cell_entries,
    }


STUDY_ADJUSTMENT = "holm"
"""How a report adjusts each of its families of tests (:func:`synbench.metrics.exact.adjust`)."""

STUDY_FAMILIES = {
    "main": "every comparison between algorithms on the leaderboard columns of every table, and every "
    "trend along a sweep (the tests the report's Summary reads)",
    "extra": "every comparison between algorithms on the extra columns of every table",
}
"""The report's declared families of tests: each p-value is adjusted with the others of its family."""


def adjust_study_families(tables: list[dict[str, Any]], studies: list[dict[str, Any]]) -> dict[str, Any]:
    """Adjust every p-value of the report across its family (:data:`STUDY_FAMILIES`), in place.

    Each comparison gets ``p_study`` (its family: ``main`` for a leaderboard column, ``extra`` for an extra
    column) beside its within-table ``p_holm``; each sweep trend gets ``p_study`` in ``main``. A test with
    no p-value stays ``None`` and does not count in its family's size.

    Returns:
        ``{"method", "families": {name: {"description", "size"}}}``: what the report adjusted over.
    """
    members: dict[str, list[tuple[dict[str, Any], str]]] = {name: [] for name in STUDY_FAMILIES}
    for table in tables:
        for comparison in table["comparisons"]:
            family = "main" if comparison.get("holm_group", "columns") == "columns" else "extra"
            members[family].append((comparison, "p_value"))
    for study in studies:
        for trend in study.get("trends", []):
            members["main"].append((trend, "p"))
    families = {}
    for name, entries in members.items():
        p = np.array([np.nan if e[key] is None else e[key] for e, key in entries], dtype=float)
        adjusted = exact.adjust(p, STUDY_ADJUSTMENT) if p.size else p
        for (entry, _), value in zip(entries, adjusted, strict=True):
            entry["p_study"] = _num(value)
        families[name] = {"description": STUDY_FAMILIES[name], "size": int(np.count_nonzero(~np.isnan(p)))}
    return {"method": STUDY_ADJUSTMENT, "families": families}


def table_units(
    definitions: tuple[RunMetricDefinition, ...], kind: str, measure: str = "energy"
) -> dict[str, str]:
    """Each run-level metric's unit on a table of performance kind ``kind`` (its ``unit_by_task``).

    ``performance_energy`` is the kind's performance over ``measure``'s unit (a success rate per joule:
    1/J; a distance per energy index: m/ctrl²), as :func:`with_energy_measure_unit` says it for distances.
    """
    units = {d.name: d.unit_for(kind) for d in definitions}
    if PER_ENERGY in units and measure != "energy":
        over = next((d.unit for d in definitions if d.name == measure), "")
        numerator = str(units[PER_ENERGY]).split("/", 1)[0] or "1"
        if over:
            compound = any(c in over for c in "·/*")
            units[PER_ENERGY] = f"{numerator}/({over})" if compound else f"{numerator}/{over}"
    return units


PER_ENERGY = "performance_energy"
"""The metric whose denominator is ``evaluation.energy_measure`` (docs/metrics.md §4)."""


def with_energy_measure_unit(
    definitions: tuple[RunMetricDefinition, ...], measure: str
) -> tuple[RunMetricDefinition, ...]:
    """``definitions`` with ``performance_energy``'s unit over the suite's energy measure's unit.

    ``performance_energy`` divides the distance by the measure ``evaluation.energy_measure`` names; its
    declared unit (m/J) is that of the default, ``"energy"``. With ``"energy_index"`` (Σa², ctrl²) it is
    m/ctrl², with ``"energy_ref"`` m/(ctrl·rad): the measure's own unit from the same table, so a store
    written before this rule reads right too.
    """
    return tuple(
        dataclasses.replace(d, unit=unit) if (unit := _unit_over(d.as_dict(), measure, definitions)) else d
        for d in definitions
    )


def _unit_over(
    row: Mapping[str, Any], measure: str, definitions: tuple[RunMetricDefinition, ...]
) -> str | None:
    """The unit of ``row`` (a metric table entry) when it is performance_energy over ``measure``."""
    if measure == "energy" or (row.get("name") != PER_ENERGY and row.get("source") != PER_ENERGY):
        return None
    denominator = next((d.unit for d in definitions if d.name == measure), None)
    if not denominator:
        return None
    numerator = str(row.get("unit") or "m").split("/", 1)[0]
    compound = any(sign in denominator for sign in "·/*")
    return f"{numerator}/({denominator})" if compound else f"{numerator}/{denominator}"


def _table(
    label: str, members: list[dict[str, Any]], definitions: tuple[RunMetricDefinition, ...], test: str
) -> dict[str, Any]:
    """One leaderboard: the algorithms run on one agent configuration, over their finished seeds."""
    rows = []
    for algorithm in dict.fromkeys(c["algorithm"] for c in members):
        done = [c for c in members if c["algorithm"] == algorithm and c["status"] == "done"]
        metrics = {
            d.name: _summary(_finite([c["run_metrics"].get(d.name) for c in done]), seed=len(rows))
            for d in definitions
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
    degenerate = {
        row["algorithm"]: {
            d.name: count
            for d in definitions
            if (
                count := sum(
                    d.name in c.get("degenerate", ())
                    for c in members
                    if c["algorithm"] == row["algorithm"] and c["status"] == "done"
                )
            )
        }
        for row in rows
    }
    kind = str(members[0].get("performance", "distance"))
    measure = str((members[0].get("settings") or {}).get("energy_measure") or "energy")
    shown = [d.name for d in definitions if d.shown_for(kind)]
    extra = [d.name for d in definitions if not d.shown_for(kind)]
    return {
        "agent": label,
        "agent_name": members[0]["agent"],
        "params": members[0]["agent_params"],
        "performance_kind": kind,
        "columns": shown,
        "extra_columns": extra,
        "directions": {d.name: d.direction_for(kind) for d in definitions},
        "units": table_units(definitions, kind, measure),
        "labels": {d.name: d.label_for(kind) for d in definitions},
        "rows": rows,
        "degenerate": degenerate,
        "comparisons": _comparisons(rows, shown, test, "columns")
        + _comparisons(rows, extra, test, "extra_columns"),
    }
