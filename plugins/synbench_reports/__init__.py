"""synbench_reports: the first-party reporters (rich terminal tables, Markdown, JSON)."""

from __future__ import annotations

from synbench import hookimpl


@hookimpl
def register_reporters(register) -> None:  # noqa: ANN001 - the hook's register callback
    """Register the rich, md and json reporters."""
    from synbench_reports.reporters import JsonReporter, MarkdownReporter, RichReporter

    for reporter in (RichReporter(), MarkdownReporter(), JsonReporter()):
        register(reporter)
