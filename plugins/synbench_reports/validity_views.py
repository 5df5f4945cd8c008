"""Validity beside every synergy number: column marks, the one line saying why, and the Summary's order.

A JSON report carries, per table, ``validity``: for each run-level column read from a synergy metric,
whether that metric passes its controls at the table's protocol and shape (``"pass"``, ``"fail"``,
``"not assessed"``) and why (synbench.analysis.report_validity). Every reporter marks the column heading
(:func:`mark`: ✓ passes, ✗ fails, ? not assessed), writes one note under the table naming the protocol and
the failures (:func:`validity_note`), never makes a failing column's value the bold "best", and the
Summary states the findings on passing metrics first (:func:`finding_is_valid`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

MARKS = {"pass": "✓", "fail": "✗", "not assessed": "?"}
"""The mark of each status on a column heading."""

LEGEND = (
    "✓ passes its synergy controls under this protocol and shape; ✗ fails them (not a synergy measure "
    "here); ? not assessed (docs/controls.md)"
)


def status(table: Mapping[str, Any], column: str) -> str | None:
    """The validity status of ``column`` in ``table``, or ``None`` for a column that is no synergy measure."""
    entry = (table.get("validity") or {}).get(column)
    return None if entry is None else str(entry["status"])


def mark(table: Mapping[str, Any], column: str) -> str:
    """``" ✓"``, ``" ✗"``, ``" ?"`` or ``""`` (not a synergy column) for a column heading."""
    found = status(table, column)
    return "" if found is None else f" {MARKS.get(found, '?')}"


def fails(table: Mapping[str, Any], column: str) -> bool:
    """Whether ``column`` is a synergy column whose metric fails its controls here."""
    return status(table, column) == "fail"


def _labels(table: Mapping[str, Any], columns: list[str]) -> str:
    labels = table.get("labels", {})
    return ", ".join(str(labels.get(c, c)) for c in columns)


def validity_note(table: Mapping[str, Any]) -> str | None:
    """One line under a table: the protocol and shape, which synergy columns pass, which fail and why."""
    validity = table.get("validity") or {}
    shown = [c for c in [*table.get("columns", []), *table.get("extra_columns", [])] if c in validity]
    if not shown:
        return None
    first = validity[shown[0]]
    passing = [c for c in shown if validity[c]["status"] == "pass"]
    failing = [c for c in shown if validity[c]["status"] == "fail"]
    unknown = [c for c in shown if validity[c]["status"] == "not assessed"]
    parts = [f"synergy controls under {first['protocol_words']} at {first['shape_words']}"]
    if first.get("shape_source", "measured") != "measured":
        parts[0] += f" ({first['shape_source']})"
    if passing:
        parts.append(f"✓ {_labels(table, passing)} pass")
    by_source: dict[str, list[str]] = {}
    for column in failing:
        by_source.setdefault(validity[column]["source"], []).append(column)
    for columns in by_source.values():
        reasons = "; ".join(validity[columns[0]]["reasons"])
        parts.append(f"✗ {_labels(table, columns)} fail: {reasons}")
    if unknown:
        parts.append(f"? {_labels(table, unknown)} not assessed: {validity[unknown[0]]['reasons'][0]}")
    return "; ".join(parts) + " (docs/controls.md)."


def report_status(report: Mapping[str, Any], metric: str) -> str | None:
    """The status of a run-level ``metric`` over a report's tables.

    ``"fail"`` if it fails in any table where it is judged, ``"pass"`` if it passes in every such table,
    ``"not assessed"`` otherwise, ``None`` when no table judges it (no synergy measure).
    """
    found = [status(t, metric) for t in report.get("tables", [])]
    found = [s for s in found if s is not None]
    if not found:
        return None
    if "fail" in found:
        return "fail"
    return "pass" if all(s == "pass" for s in found) else "not assessed"


def table_of(report: Mapping[str, Any], label: str) -> Mapping[str, Any] | None:
    """The report's table of configuration ``label``."""
    return next((t for t in report.get("tables", []) if t["agent"] == label), None)


def finding_is_valid(report: Mapping[str, Any], metric: str, labels: list[str]) -> bool:
    """Whether a finding on ``metric`` over the tables ``labels`` may be stated as a synergy finding.

    False when the metric fails its controls in any of those tables (a non-synergy metric, e.g. the
    performance, is always stated).
    """
    for label in labels:
        table = table_of(report, label)
        if table is not None and fails(table, metric):
            return False
    return True


def failure_words(report: Mapping[str, Any], metric: str, labels: list[str]) -> str:
    """Why ``metric`` is no synergy finding here: the protocol and the first reason, in a few words."""
    for label in labels:
        table = table_of(report, label)
        entry = None if table is None else (table.get("validity") or {}).get(metric)
        if entry is not None and entry["status"] == "fail":
            reason = entry["reasons"][0].split(" (")[0] if entry["reasons"] else "fails its controls"
            return f"{entry['protocol']}: {reason}"
    return "fails its controls"


def _entries(report: Mapping[str, Any], metric: str, label: str | None) -> list[Mapping[str, Any]]:
    """The validity entries of ``metric`` (a run-level name, or a per-checkpoint metric's ``source``)."""
    tables = [table_of(report, label)] if label is not None else list(report.get("tables", []))
    found = []
    for table in tables:
        validity = (table or {}).get("validity") or {}
        if metric in validity:
            found.append(validity[metric])
        else:
            found.extend([e for e in validity.values() if e.get("source") == metric][:1])
    return found


def metric_status(report: Mapping[str, Any], metric: str, label: str | None = None) -> str | None:
    """The validity of ``metric`` in one table (``label``) or over the report, as :func:`report_status`."""
    statuses = [e["status"] for e in _entries(report, metric, label)]
    if not statuses:
        return None
    if "fail" in statuses:
        return "fail"
    return "pass" if all(s == "pass" for s in statuses) else "not assessed"


def title_words(report: Mapping[str, Any], metric: str, label: str | None = None) -> str:
    """What a figure's title says of ``metric``'s validity.

    ``""`` (no synergy measure), ``" ✓"``, ``" ?"``, or ``" ✗ not a synergy measure under <protocol>"``.
    """
    found = metric_status(report, metric, label)
    if found is None:
        return ""
    if found != "fail":
        return f" {MARKS.get(found, '?')}"
    failing = [e for e in _entries(report, metric, label) if e["status"] == "fail"]
    protocols = list(dict.fromkeys(e["protocol"] for e in failing))
    return f" ✗ not a synergy measure under {', '.join(protocols)}"
