"""synbench_reports: the first-party reporters (rich terminal tables, Markdown, JSON, CSV)."""

from __future__ import annotations

from synbench import Register, hookimpl


@hookimpl
def register_reporters(register: Register) -> None:
    """Register the rich, md, json and csv reporters."""
    from synbench_reports.reporters import CsvReporter, JsonReporter, MarkdownReporter, RichReporter

    for reporter in (RichReporter(), MarkdownReporter(), JsonReporter(), CsvReporter()):
        register(reporter)
