"""``synbench baseline DIR`` and ``synbench check DIR --baseline FILE``: regression gates for CI.

Exit codes of ``check``: 0 no regression, 1 a regression, 2 unusable input (one line, no traceback).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from synbench.cli.blocks import plain
from synbench.cli.help_text import Command

REGRESSION = 1
FORMATS = ("rich", "json")
_STYLES = {"regression": "bold red", "lost": "bold red", "improved": "green", "changed": "yellow"}


def _writable(path: Path, option: str) -> None:
    from synbench.errors import BaselineError

    if path.is_dir():
        raise BaselineError(f"{option} {path}: is a directory; give a file name")


def baseline(
    results: Path = typer.Argument(..., help="Results directory written by `synbench run`."),
    output: Path = typer.Option(None, "--output", "-o", help="Write the baseline here (default: stdout)."),
    allow_unfinished: bool = typer.Option(
        False, "--allow-unfinished", help="Freeze a run whose cells are not all done."
    ),
) -> None:
    """Freeze the latest run of RESULTS as a baseline for `synbench check` (JSON)."""
    from synbench.gate.baseline import declared_tolerances, freeze
    from synbench.plugins import load_plugins
    from synbench.store import Store, atomic_write_text

    if output is not None:
        _writable(output, "--output")
    store = Store.open(results)
    try:
        run = store.latest_run()
        declared = declared_tolerances(load_plugins().metrics, run["metric_table"]["run"])
        data = freeze(store, declared, allow_unfinished=allow_unfinished)
    finally:
        store.close()
    text = json.dumps(data, indent=2, allow_nan=False) + "\n"
    if output is None:
        sys.stdout.write(text)
        return
    atomic_write_text(output, text)
    cells = len(data["cells"])
    Console(stderr=True).print(
        Text(
            f"baseline of {data['suite']['name']} ({data['suite']['profile'] or 'no profile'}): "
            f"{len(data['groups'])} groups × {len(data['metrics'])} metrics, {cells} cells → {output}"
        ),
        soft_wrap=True,
    )


def _parse_tolerances(options: list[str] | None) -> dict[str, Any]:
    from synbench.errors import BaselineError
    from synbench.gate.tolerance import parse_assignment

    rules = {}
    for option in options or []:
        try:
            key, rule = parse_assignment(option)
        except ValueError as exc:
            raise BaselineError(f"--tolerance {option!r}: {exc}") from None
        rules[key] = rule
    return rules


def _fmt(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.6g}"


def _delta(row: dict[str, Any]) -> str:
    if row["delta"] is None:
        return ""
    text = f"{row['delta']:+.4g}"
    if row["relative"] is not None:
        text += f" ({row['relative']:+.1%})"
    return text


def render_rich(report: dict[str, Any], console: Console, show_all: bool = False) -> None:
    """Print the rows of a check report that moved (every row with ``show_all``) and a summary."""
    from synbench.gate.check import moved

    rows = [r for r in report["comparisons"] if show_all or moved(r)]
    suite = report["suite"]
    title = Text(f"synbench check: {suite.get('name')} ({suite.get('profile') or 'no profile'})")
    if rows:
        table = Table(title=title, show_lines=False)
        for heading in ("group", "metric", "baseline", "now", "Δ", "rule", "verdict"):
            table.add_column(heading, justify="right" if heading in ("baseline", "now", "Δ") else "left")
        for r in rows:
            unit = f" {r['unit']}" if r["unit"] else ""
            verdict = Text(r["verdict"], style=_STYLES.get(r["verdict"], ""))
            if r.get("note"):
                verdict.append(f" ({r['note']})", style="dim")
            table.add_row(
                Text(f"{r['agent']} / {r['algorithm']}"),
                Text(f"{r['metric']} ({r['direction']})"),
                Text(_fmt(r["baseline"]["mean"]) + unit),
                Text(_fmt(r["now"]["mean"]) + unit),
                Text(_delta(r)),
                Text(f"{r['rule']} ({r['rule_source']})"),
                verdict,
            )
        console.print(table)
    else:
        console.print(title)
    for note in report["notes"]:
        console.print(Text(f"note: {note}", style="dim"), soft_wrap=True)
    shown = sum(moved(r) for r in report["comparisons"])
    summary = Text(
        f"{report['compared']} comparisons, {shown} moved, {report['regressions']} "
        f"regression{'' if report['regressions'] == 1 else 's'}",
        style="bold red" if report["regressions"] else "bold green",
    )
    if report["regressions"]:
        names = sorted(
            {
                f"{r['agent']} / {r['algorithm']} / {r['metric']}"
                for r in report["comparisons"]
                if r["regression"]
            }
        )
        summary.append(": " + ", ".join(names))
    console.print(summary, soft_wrap=True)


def check(
    results: Path = typer.Argument(..., help="Results directory written by `synbench run`."),
    baseline_file: Path = typer.Option(..., "--baseline", "-b", help="Baseline from `synbench baseline`."),
    tolerance: list[str] = typer.Option(
        None, "--tolerance", "-t", help="KEY=RULE, e.g. sea=rel:0.1 or sac.*=abs:0.05 (repeatable)."
    ),
    report_format: str = typer.Option("rich", "--format", "-f", help="Output: rich or json."),
    junit: Path = typer.Option(None, "--junit", help="Also write JUnit XML here (one test per metric)."),
    allow_missing: bool = typer.Option(
        False, "--allow-missing", help="Check a partial run: skip the baseline's cells it lacks."
    ),
    show_all: bool = typer.Option(False, "--all", help="Show every comparison, not only what moved."),
) -> None:
    """Compare the latest run of RESULTS with a baseline; exit 1 on a regression, 2 on unusable input."""
    from synbench.errors import BaselineError
    from synbench.gate.baseline import load_baseline
    from synbench.gate.check import check as run_check
    from synbench.gate.check import junit_xml, tolerances_for
    from synbench.store import Store, atomic_write_text

    if report_format not in FORMATS:
        raise BaselineError(f"--format: unknown format '{report_format}'; valid: {', '.join(FORMATS)}")
    rules = _parse_tolerances(tolerance)
    if junit is not None:
        _writable(junit, "--junit")
    frozen = load_baseline(baseline_file)
    store = Store.open(results)
    try:
        suite_check = store.latest_run()["suite"].get("check") or {}
        tolerances = tolerances_for(frozen, rules, suite_check)
        report = run_check(frozen, store, tolerances, allow_missing=allow_missing)
        report["validity"] = gated_validity(store, [m["name"] for m in frozen["metrics"]])
    finally:
        store.close()
    report["baseline"] = str(baseline_file)
    for warning in validity_warnings(report["validity"]):
        Console(stderr=True, highlight=False).print(plain(warning))
    if report_format == "json":
        sys.stdout.write(json.dumps(report, indent=2, allow_nan=False) + "\n")
    else:
        console = Console(highlight=False)
        if not console.is_terminal and "COLUMNS" not in os.environ:  # a CI log: room for the table
            console = Console(highlight=False, width=160)
        render_rich(report, console, show_all)
    if junit is not None:
        atomic_write_text(junit, junit_xml(report))
    if report["regressions"]:
        raise typer.Exit(REGRESSION)


def gated_validity(store: Any, names: list[str]) -> dict[str, Any]:
    """Each gated run-level metric that is a synergy measure: its validity at the run's protocol and shape.

    ``{metric: {"status", "tasks", "reasons", "protocols"}}`` (:func:`synbench.analysis.report_validity
    .report_metric_validity`), judged on the controls as every report judges it (docs/controls.md).
    """
    from synbench.analysis.report_validity import report_metric_validity
    from synbench.leaderboard import build_report

    report = build_report(store)
    found = {name: report_metric_validity(report, name) for name in names}
    return {name: entry for name, entry in found.items() if entry is not None}


def validity_warnings(validity: dict[str, Any]) -> list[str]:
    """One line naming the gated metrics that fail their synergy controls under the run's protocol.

    The gate still checks them (a regression in any number is a regression): the warning says that a
    change there is no change of synergy (docs/ci.md, "Gating on synergy").
    """
    failing = [name for name, entry in validity.items() if entry["status"] == "fail"]
    if not failing:
        return []
    protocols = list(dict.fromkeys(p for name in failing for p in validity[name]["protocols"]))
    return [
        f"warning: {len(failing)} gated metric(s) fail their synergy controls under {', '.join(protocols)} "
        f"at this run's shape, so a change in them is no change of synergy: {', '.join(failing)} "
        "(docs/controls.md; `--format json` has the reasons)"
    ]


def register(app: typer.Typer) -> None:
    """Add the commands to ``app``."""
    app.command("baseline", cls=Command)(baseline)
    app.command("check", cls=Command)(check)
