"""``synbench report DIR``: render the leaderboard of a results store, without training."""

from __future__ import annotations

import sys
from pathlib import Path

import typer


def render_report(out: Path, report_format: str, test: str = "welch", output: Path | None = None) -> None:
    """Build the report of the store at ``out`` and render it with the reporter ``report_format``."""
    from synbench.leaderboard import build_report
    from synbench.plugins import load_plugins
    from synbench.store import Store, atomic_write_text

    reporter = load_plugins().reporters.get(report_format)
    store = Store.open(out)
    try:
        report = build_report(store, test=test)
    finally:
        store.close()
    if output is None:
        reporter.render(report, sys.stdout)
        return
    import io

    buffer = io.StringIO()
    reporter.render(report, buffer)
    atomic_write_text(output, buffer.getvalue())


def report(
    results: Path = typer.Argument(..., help="Results directory written by `synbench run`."),
    report_format: str = typer.Option("rich", "--format", "-f", help="Reporter: rich, md, json, ..."),
    test: str = typer.Option("welch", "--test", help="Two-sample test: welch, student or mannwhitney."),
    output: Path = typer.Option(None, "--output", "-o", help="Write to this file instead of stdout."),
) -> None:
    """Render the leaderboard of RESULTS (from the store alone)."""
    from synbench.errors import SynbenchError
    from synbench.metrics.stats import TESTS

    if test not in TESTS:
        raise SynbenchError(f"--test: unknown test '{test}'; valid tests: {', '.join(TESTS)}")
    render_report(results, report_format, test, output)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("report")(report)
