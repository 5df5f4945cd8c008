"""``synbench aggregate STORE``: IQM, mean, median and optimality gap across configurations, with intervals.

The aggregates of :mod:`synbench.analysis.aggregation` (docs/metrics.md §12) for the chosen metrics, printed
as a table (``--format rich``, the default) or JSON (``json``: every number, the performance profiles
included). Each configuration of the store is one task, each finished cell one run.
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path

import typer

from synbench.cli.help_text import Command

FORMATS = ("rich", "json")


def aggregate(
    store: Path = typer.Argument(..., help="A results directory."),
    metrics: list[str] = typer.Option(
        None,
        "--metric",
        help="A run-level metric (repeatable; default: performance, spatial_sa, spatial_sea, fsa, sea).",
    ),
    reps: int = typer.Option(2000, "--reps", min=100, max=1_000_000, help="Bootstrap resamples."),
    seed: int = typer.Option(20211206, "--seed", min=0, help="Seed of the bootstrap."),
    output_format: str = typer.Option("rich", "--format", help="rich or json."),
) -> None:
    """Aggregate run-level metrics across the store's configurations (rliable's statistics)."""
    from synbench.analysis.aggregation import DEFAULT_METRICS, aggregate_report
    from synbench.errors import SynbenchError
    from synbench.leaderboard import build_report
    from synbench.store import Store

    if output_format not in FORMATS:
        raise SynbenchError(f"--format {output_format}: choose one of {', '.join(FORMATS)}")
    opened = Store.open(store)
    try:
        report = build_report(opened)
    finally:
        opened.close()
    finished = sum(c.get("status") == "done" for c in report["cells"])
    if not finished:
        states = Counter(str(c.get("status")) for c in report["cells"])
        have = ", ".join(f"{n} {state}" for state, n in sorted(states.items())) or "no cells"
        raise SynbenchError(
            f"{store}: no finished cells to aggregate ({have}); run the suite into it again (`synbench "
            "run` runs every cell not done yet, the failed ones included)"
        )
    chosen = tuple(metrics or DEFAULT_METRICS)
    result = aggregate_report(report, chosen, reps, seed)
    if result["unknown"]:
        valid = ", ".join(d["name"] for d in report["metrics"])
        raise SynbenchError(
            f"--metric {result['unknown'][0]}: not a run-level metric of {store}; valid: {valid}"
        )
    if output_format == "json":
        sys.stdout.write(json.dumps(result, indent=1) + "\n")
        return
    _print(result)


HEADERS = [
    "metric",
    "algorithm",
    "runs",
    "IQM [95% CI]",
    "mean",
    "median",
    "optimality gap",
    "P(better than)",
]


def _cell(entry: dict) -> str:
    return f"{entry['value']:.3f} [{entry['low']:.3f}, {entry['high']:.3f}]"


MARKS = {"pass": " ✓", "fail": " ✗", "not assessed": " ?"}
"""A synergy metric's validity beside its name (docs/controls.md)."""


def _metric(block: dict) -> str:
    validity = block.get("validity")
    return block["metric"] + ("" if validity is None else MARKS.get(validity["status"], ""))


def _rows(result: dict) -> list[list[str]]:
    rows = []
    for block in result["aggregates"]:
        for algorithm, entry in block["algorithms"].items():
            better = ", ".join(f"{i['y']}: {_cell(i)}" for i in block["improvement"] if i["x"] == algorithm)
            rows.append(
                [
                    _metric(block),
                    algorithm,
                    str(entry["runs"]),
                    _cell(entry["iqm"]),
                    _cell(entry["mean"]),
                    _cell(entry["median"]),
                    _cell(entry["optimality_gap"]),
                    better or "—",
                ]
            )
    return rows


def _print(result: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    from synbench.cli.blocks import plain

    table = Table(
        title="Aggregates across configurations (normalised min-max per task; 95% stratified bootstrap)"
    )
    for header in HEADERS:
        table.add_column(header)
    for row in _rows(result):
        table.add_row(*(plain(cell) for cell in row))
    console = Console()
    console.print(table)
    for block in result["aggregates"]:
        tasks = ", ".join(block["tasks"]) or "none"
        console.print(
            plain(f"{block['metric']}: tasks {tasks}; {block['reps']} resamples, seed {block['seed']}")
        )
        validity = block.get("validity")
        if validity is not None and validity["status"] == "fail":
            console.print(
                plain(
                    f"  ✗ not a synergy measure under {', '.join(validity['protocols'])} in "
                    f"{sum(s == 'fail' for s in validity['tasks'].values())} of {len(validity['tasks'])} "
                    f"tasks: {'; '.join(validity['reasons'])} (docs/controls.md)"
                )
            )
        if block["tasks_left_out"]:
            console.print(
                plain(f"  left out (an algorithm without a value): {', '.join(block['tasks_left_out'])}")
            )
        missing = {a: n for a, n in block["runs_without_value"].items() if n}
        if missing:
            console.print(plain(f"  runs without a value: {missing}"))


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("aggregate", cls=Command)(aggregate)
