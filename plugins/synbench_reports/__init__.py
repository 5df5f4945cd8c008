"""synbench_reports: the first-party reporters (rich, Markdown, JSON, CSV, HTML, tidy CSV, rliable)."""

from __future__ import annotations

from synbench import Register, hookimpl


@hookimpl
def register_reporters(register: Register) -> None:
    """Register the rich, md, json, csv, csv-studies, html, tidy and rliable reporters."""
    from synbench_reports.exports import RliableReporter, TidyReporter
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
        TidyReporter(),
        RliableReporter(),
    ):
        register(reporter)
