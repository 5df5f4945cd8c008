"""The reporters: rich (terminal), Markdown, JSON and CSV renderings of a JSON report."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any, TextIO

from synbench_reports.aggregate_views import HEADERS as AGGREGATE_HEADERS
from synbench_reports.aggregate_views import aggregate_rows, caption, report_aggregates
from synbench_reports.escaping import csv_cell, markdown, one_line, terminal
from synbench_reports.summary import summary_lines, variability_note
from synbench_reports.synergy_tables import section_blocks
from synbench_reports.tables import (
    ADJUSTED_IN_BRACKETS,
    best_rows,
    column_title,
    comparison_rows,
    degenerate_mark,
    degenerate_note,
    fmt,
    github_anchor,
    mean_sd,
    small_sample_note,
    study_headers,
    study_rows,
)
from synbench_reports.validity_views import validity_note

_FLAG_KINDS = (
    ("travelled", "near-static"),
    ("signal std", "flat signal"),
    ("synergy undefined", "undefined synergy"),
    ("degenerate", "degenerate: identical rollouts, SA maximal"),
    ("rollouts too short", "rollouts too short: ended before the synergy window"),
)
"""What a stored ``flag_reason`` contains → how a report counts it (the reasons of ``analyse_synergy``)."""


def _flag_note(report: Mapping[str, Any], label: str) -> str | None:
    cells = [c for c in report["cells"] if c["agent_label"] == label]
    reasons = [cp["flag_reason"] or "" for c in cells for cp in c["checkpoints"] if cp["flagged"]]
    total = sum(len(c["checkpoints"]) for c in cells)
    if not reasons:
        return None
    counts = [
        f"{sum(key in r for r in reasons)} {kind}"
        for key, kind in _FLAG_KINDS
        if any(key in r for r in reasons)
    ]
    excluded = (report["suite"].get("evaluation") or {}).get("exclude_flagged")
    how = "excluded from" if excluded else "included in"
    areas = "/".join(m["label"] for m in report["metrics"] if m.get("respects_flags")) or "the synergy areas"
    return f"{len(reasons)} of {total} checkpoints flagged ({', '.join(counts)}; {how} {areas})."


def _evaluated_note(report: Mapping[str, Any], label: str) -> str | None:
    """Say so when a table's runs were evaluated by ``synbench evaluate``, not trained by synbench."""
    cells = [c for c in report["cells"] if c["agent_label"] == label and c.get("evaluated")]
    if not cells:
        return None
    kinds = sorted({str((c["evaluated"].get("source") or {}).get("kind", "unknown")) for c in cells})
    runs = sum(c["agent_label"] == label for c in report["cells"])
    return (
        f"{len(cells)} of {runs} runs evaluated from existing checkpoints ({', '.join(kinds)}) by synbench "
        "evaluate, not trained by synbench; their model files and SHA-256 are in each cell's 'evaluated' "
        "(JSON report)."
    )


def table_notes(report: Mapping[str, Any], table: Mapping[str, Any]) -> list[str]:
    """The notes under one leaderboard: synergy validity, evaluated runs, windows, flags, degenerates, n."""
    notes = (
        validity_note(table),
        _evaluated_note(report, table["agent"]),
        _windows_note(report, table["agent"]),
        _flag_note(report, table["agent"]),
        degenerate_note(table),
        small_sample_note(table),
    )
    return [n for n in notes if n]


def _windows_note(report: Mapping[str, Any], label: str) -> str | None:
    lengths = [
        cp["window"][1]
        for c in report["cells"]
        if c["agent_label"] == label
        for cp in c["checkpoints"]
        if cp["window"]
    ]
    if not lengths:
        return None
    return f"synergy windows: {min(lengths)}–{max(lengths)} steps"


class RichReporter:
    """Terminal tables: one per agent, rows algorithms, mean ± sd over seeds, p-values between algorithms."""

    name = "rich"
    description = "terminal tables (rich)"

    def render(self, report: Mapping[str, Any], stream: TextIO) -> None:
        """Print the leaderboard tables to ``stream``."""
        from rich.console import Console
        from rich.table import Table

        escape = terminal  # every user or plugin string: no markup, no control characters

        # a terminal gets its own width; a file or pipe one wide enough for the widest table's columns
        # (24 characters each: a "mean ± sd" with padding, or a heading such as "steps to 90 % [steps] ↓")
        widest = max((len(t["columns"]) + 2 for t in report["tables"]), default=0)
        width = None if getattr(stream, "isatty", lambda: False)() else max(160, 24 * widest)
        console = Console(file=stream, width=width)
        suite = report["suite"]["suite"]
        console.print(
            f"[bold]{escape(suite['name'])}[/] — profile {escape(report['suite'].get('profile') or '-')}, "
            f"{escape(report['test'])} test ({ADJUSTED_IN_BRACKETS})",
            highlight=False,
        )
        variability = variability_note(report)
        if variability:
            console.print(f"[dim]{escape(variability)}[/]", highlight=False)
        for table in report["tables"]:
            out = Table(title=escape(str(table["agent"])), title_justify="left", show_lines=False)
            out.add_column("algorithm")
            out.add_column("n", justify="right")
            for column in table["columns"]:
                out.add_column(escape(column_title(table, column, report["units"])), justify="right")
            best = {column: best_rows(table, column) for column in table["columns"]}
            for i, row in enumerate(table["rows"]):
                values = [
                    mean_sd(row["metrics"][c]) + degenerate_mark(table, row, c) for c in table["columns"]
                ]
                values = [
                    f"[bold]{v}[/]" if i in best[c] else v
                    for v, c in zip(values, table["columns"], strict=True)
                ]
                n = str(row["n"]) + (f" (+{row['pending']} pending)" if row["pending"] else "")
                out.add_row(escape(row["algorithm"]), n, *values)  # values: formatted numbers only
            for cells in comparison_rows(table):
                out.add_row(
                    f"[dim]p: {escape(cells[0])}[/]", "", *[f"[dim]{escape(c)}[/]" for c in cells[1:]]
                )
            console.print(out)
            for note in table_notes(report, table):
                console.print(f"  [dim]{escape(note)}[/]", highlight=False)
        for study in report.get("studies", []):
            out = Table(title=escape(study["title"]), title_justify="left")
            for header in study_headers(study):
                out.add_column(escape(header))
            for cells in study_rows(study):
                out.add_row(*(escape(c) for c in cells))
            console.print(out)


class MarkdownReporter:
    """GitHub-flavoured Markdown: contents, summary and study views first, then one table per agent."""

    name = "md"
    description = "Markdown tables"

    def render(self, report: Mapping[str, Any], stream: TextIO) -> None:
        """Write the report to ``stream`` in the order of the HTML report (see ``render_html``)."""
        suite = report["suite"]["suite"]
        studies = list(report.get("studies", []))
        seen: dict[str, int] = {}
        github_anchor(one_line(suite["name"]), seen)  # the h1 takes its anchor first
        github_anchor("Contents", seen)
        contents = [("Summary", github_anchor("Summary", seen))]
        contents += [(str(s["title"]), github_anchor(one_line(s["title"]), seen)) for s in studies]
        configurations = [
            (str(t["agent"]), github_anchor(one_line(t["agent"]), seen)) for t in report["tables"]
        ]
        stream.write(
            f"# {markdown(suite['name'])}\n\nProfile: {markdown(report['suite'].get('profile') or '-')}; "
            f"test: {markdown(report['test'])} ({ADJUSTED_IN_BRACKETS}). "
            "Values are mean ± sd over seeds.\n\n## Contents\n\n"
        )
        for title, anchor in contents:
            stream.write(f"- [{markdown(title)}](#{anchor})\n")
        if configurations:
            stream.write(
                "- Configurations: " + ", ".join(f"[{markdown(t)}](#{a})" for t, a in configurations)
            )
            stream.write("\n")
        stream.write("\n## Summary\n\n" + "".join(f"- {markdown(line)}\n" for line in summary_lines(report)))
        for study in studies:
            headers = study_headers(study, markdown)
            stream.write(f"\n## {markdown(study['title'])}\n\n| " + " | ".join(headers) + " |\n")
            stream.write("|" + "|".join(["---"] * len(headers)) + "|\n")
            for cells in study_rows(study):
                stream.write("| " + " | ".join(markdown(c) for c in cells) + " |\n")
        for table in report["tables"]:
            headers = ["algorithm", "n"] + [
                column_title(table, c, report["units"], markdown) for c in table["columns"]
            ]
            stream.write(f"\n## {markdown(table['agent'])}\n\n| " + " | ".join(headers) + " |\n")
            stream.write("|" + "|".join(["---"] + ["---:"] * (len(headers) - 1)) + "|\n")
            best = {column: best_rows(table, column) for column in table["columns"]}
            for i, row in enumerate(table["rows"]):
                values = [
                    mean_sd(row["metrics"][c]) + degenerate_mark(table, row, c) for c in table["columns"]
                ]
                values = [
                    f"**{v}**" if i in best[c] else v for v, c in zip(values, table["columns"], strict=True)
                ]
                stream.write("| " + " | ".join([markdown(row["algorithm"]), str(row["n"]), *values]) + " |\n")
            for cells in comparison_rows(table):
                stream.write("| " + " | ".join([f"p: {markdown(cells[0])}", "", *cells[1:]]) + " |\n")
            notes = table_notes(report, table)
            if notes:
                stream.write("\n" + "\n".join(f"- {markdown(n)}" for n in notes) + "\n")
        _aggregate_markdown(report, stream)
        _synergy_markdown(report, stream)


def _aggregate_markdown(report: Mapping[str, Any], stream: TextIO) -> None:
    """The aggregates across configurations, where the report has two algorithms or more."""
    result = report_aggregates(report)
    if result is None or not any(b["algorithms"] for b in result["aggregates"]):
        return
    stream.write("\n## Aggregates across configurations\n\n" + markdown(caption(result)) + "\n\n")
    stream.write(
        "| " + " | ".join(AGGREGATE_HEADERS) + " |\n|" + "|".join(["---"] * len(AGGREGATE_HEADERS)) + "|\n"
    )
    for row in aggregate_rows(result):
        stream.write("| " + " | ".join(markdown(c) for c in row) + " |\n")


def _synergy_markdown(report: Mapping[str, Any], stream: TextIO) -> None:
    """The synergy sets of every configuration that stored them (docs/metrics.md §11)."""
    for section in report.get("synergies", []):
        stream.write(f"\n## Synergy sets: {markdown(section['agent'])}\n")
        for title, headers, rows in section_blocks(section):
            if headers is None:
                stream.write("\n" + markdown(rows[0][0]) + "\n")
                continue
            stream.write(f"\n**{markdown(title)}**\n\n| " + " | ".join(markdown(h) for h in headers) + " |\n")
            stream.write("|" + "|".join(["---"] * len(headers)) + "|\n")
            for cells in rows:
                stream.write("| " + " | ".join(markdown(c) for c in cells) + " |\n")


class JsonReporter:
    """The JSON report itself (schema in docs/results.md)."""

    name = "json"
    description = "the JSON report (machine-readable, versioned schema)"

    def render(self, report: Mapping[str, Any], stream: TextIO) -> None:
        """Write the report as indented JSON."""
        json.dump(report, stream, indent=2, sort_keys=False, default=_jsonable)
        stream.write("\n")


class CsvReporter:
    """One row per cell: identity, status, every run-level metric and the degenerate ones (for pandas, R).

    The last column, ``degenerate``, lists (``;``-separated) the run-level metrics whose value comes only
    from degenerate checkpoints (identical rollouts: a saturated value, see ``synbench report``'s †).
    """

    name = "csv"
    description = "one CSV row per cell with its run-level metrics"

    def render(self, report: Mapping[str, Any], stream: TextIO) -> None:
        """Write the header and one row per cell of the report's run."""
        import csv

        metrics = [m["name"] for m in report["metrics"]]  # the run's metric table, in column order
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(
            [
                "cell",
                "agent",
                "agent_label",
                "agent_params",
                "algorithm",
                "seed",
                "status",
                *metrics,
                "degenerate",
            ]
        )
        for cell in report["cells"]:
            values = [
                "" if cell["run_metrics"].get(m) is None else repr(cell["run_metrics"][m]) for m in metrics
            ]
            params = json.dumps(cell["agent_params"], sort_keys=True)
            text = (cell["id"], cell["agent"], cell["agent_label"], params, cell["algorithm"])
            degenerate = csv_cell(";".join(cell.get("degenerate") or ()))
            writer.writerow(
                [*(csv_cell(t) for t in text), cell["seed"], csv_cell(cell["status"]), *values, degenerate]
            )


class CsvStudiesReporter:
    """The study views in long format: one CSV row per study row × summarised metric."""

    name = "csv-studies"
    description = "study views (sweeps, controller vs training, gaits) as long-format CSV"

    def render(self, report: Mapping[str, Any], stream: TextIO) -> None:
        """Write ``study, title, <keys as JSON>, metric, unit, mean, sd, n`` rows."""
        import csv

        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(["study", "title", "keys", "metric", "unit", "mean", "sd", "n"])
        for study in report.get("studies", []):
            summaries = [c for c in study["columns"] if c.get("summary")]
            plain = [c["key"] for c in study["columns"] if not c.get("summary")]
            for row in study["rows"]:
                keys = json.dumps({k: row.get(k) for k in plain}, sort_keys=True, default=str)
                for column in summaries:
                    value = row.get(column["key"]) or {}
                    writer.writerow(
                        [
                            *(csv_cell(t) for t in (study["kind"], study["title"], keys, column["key"])),
                            csv_cell(column.get("unit", "")),
                            *("" if value.get(k) is None else repr(value[k]) for k in ("mean", "sd")),
                            value.get("n", 0),
                        ]
                    )


def _jsonable(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


__all__ = ["CsvReporter", "CsvStudiesReporter", "JsonReporter", "MarkdownReporter", "RichReporter", "fmt"]
