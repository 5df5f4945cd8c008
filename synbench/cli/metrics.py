"""``synbench metrics``: every registered metric with unit, direction and how it becomes run-level values.

The JSON document (``--json``) is the metric table that ``synbench run`` records in the store (see
:mod:`synbench.metric_table`), plus the plugin of each metric; the listing (one block per metric) is
rendered from it, and docs/metrics.md's tables (``--markdown``) are tested against it.
"""

from __future__ import annotations

import json
from typing import Any

import typer
from rich.console import Console

from synbench.cli.help_text import Command

SCHEMA = "synbench.metrics"
SCHEMA_VERSION = 1


def describe_metrics() -> dict[str, Any]:
    """The registered metrics as one JSON-ready document.

    Schema ``synbench.metrics`` version 1: ``{"schema", "schema_version", "reductions": {name: meaning},
    "checkpoint": [{"name", "label", "unit", "direction", "description", "direction_by_task", "synergy",
    "unit_by_task", "plugin"}], "run": [{"name", "source", "reduce", "label", "unit", "direction",
    "description", "column", "tasks", "respects_flags", "label_by_task", "direction_by_task",
    "unit_by_task"}]}`` in registration (= leaderboard column) order.
    """
    from synbench.metric_table import REDUCTIONS
    from synbench.plugins import create_plugin_manager

    plugins = create_plugin_manager()
    table = plugins.metric_table().as_dict()
    for entry in table["checkpoint"]:
        entry["plugin"] = plugins.metrics.plugin_of(entry["name"])
    return {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "reductions": {name: meaning for name, (_, meaning) in REDUCTIONS.items()},
        **table,
    }


def _direction_text(entry: dict[str, Any]) -> str:
    by_task = entry.get("direction_by_task") or {}
    extra = "".join(f", {task}: {way}" for task, way in by_task.items() if way != entry["direction"])
    return entry["direction"] + extra


def _unit_text(entry: dict[str, Any]) -> str:
    """The unit, with the performance kinds that have another: ``m, success: —``."""
    by_task = entry.get("unit_by_task") or {}
    extra = "".join(f", {task}: {unit or '—'}" for task, unit in by_task.items() if unit != entry["unit"])
    return (entry["unit"] or "—") + extra


def render(document: dict[str, Any], console: Console) -> None:
    """Print the document of :func:`describe_metrics`: one block per metric, per-checkpoint then run-level.

    Readable at 80 columns; user (plugin) strings are printed literally, never as markup.
    """
    from synbench.cli.blocks import heading, print_block, title

    console.print(title("per-checkpoint metrics"))
    console.print()
    for entry in document["checkpoint"]:
        rows = [
            ("label", str(entry["label"])),
            ("unit", _unit_text(entry)),
            ("better", _direction_text(entry)),
            ("description", str(entry["description"])),
        ]
        print_block(console, heading(entry["name"], f"plugin {entry['plugin']}"), rows)
    console.print(title("run-level metrics (leaderboard columns)"))
    console.print()
    for entry in document["run"]:
        shown = "extra" if entry["column"] == "extra" else ", ".join(entry["tasks"] or ["every task"])
        rows = [
            ("label", str(entry["label"])),
            ("unit", _unit_text(entry)),
            ("better", _direction_text(entry)),
            ("from", str(entry["source"])),
            ("reduction", entry["reduce"] + (" (flags respected)" if entry["respects_flags"] else "")),
            ("shown", shown),
        ]
        print_block(console, heading(entry["name"]), rows)


def _md(text: Any) -> str:
    """A table cell: pipes escaped, newlines folded (metric descriptions are plugin text)."""
    return " ".join(str(text).split()).replace("|", "\\|")


def markdown(document: dict[str, Any]) -> str:
    """The two tables of docs/metrics.md (per-checkpoint and run-level metrics), as Markdown."""
    lines = [
        "| checkpoint metric | label | unit | better | description |",
        "|---|---|---|---|---|",
    ]
    for m in document["checkpoint"]:
        cells = [f"`{m['name']}`", _md(m["label"]), _md(_unit_text(m)), _md(_direction_text(m))]
        lines.append("| " + " | ".join([*cells, _md(m["description"])]) + " |")
    lines += [
        "",
        "| run-level metric | from | reduction | unit | better | leaderboard column |",
        "|---|---|---|---|---|---|",
    ]
    for m in document["run"]:
        shown = "extra" if m["column"] == "extra" else ", ".join(m["tasks"] or ["every task"])
        reduce = m["reduce"] + (" (flags respected)" if m["respects_flags"] else "")
        unit = _md(_unit_text(m))
        lines.append(
            f"| `{m['name']}` | `{m['source']}` | {reduce} | {unit} | {_md(_direction_text(m))} | {shown} |"
        )
    return "\n".join(lines) + "\n"


def metrics_command(
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a listing."),
    as_markdown: bool = typer.Option(False, "--markdown", help="Print Markdown tables (docs/metrics.md)."),
) -> None:
    """List metrics: unit, better direction, and how each per-checkpoint series becomes run-level values."""
    document = describe_metrics()
    if as_json:
        typer.echo(json.dumps(document, indent=2, ensure_ascii=False))
        return
    if as_markdown:
        typer.echo(markdown(document), nl=False)
        return
    render(document, Console())


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("metrics", cls=Command)(metrics_command)
