"""synbench_reports: the first-party reporters (rich terminal tables, Markdown, JSON, CSV, HTML)."""

from __future__ import annotations

from synbench import Register, hookimpl


@hookimpl
def register_reporters(register: Register) -> None:
    """Register the rich, md, json, csv, csv-studies and html reporters."""
    from synbench_reports.html_report import HtmlReporter
    from synbench_reports.reporters import (
        CsvReporter,
        CsvStudiesReporter,
        JsonReporter,
        MarkdownReporter,
        RichReporter,
    )

    for reporter in (
        RichReporter(),
        MarkdownReporter(),
        JsonReporter(),
        CsvReporter(),
        CsvStudiesReporter(),
        HtmlReporter(),
    ):
        register(reporter)
