"""synbench_reports: the first-party reporters (rich terminal tables, Markdown, JSON)."""

from __future__ import annotations

from synbench import hookimpl
from synbench.hookspecs import Register


@hookimpl
def register_reporters(register: Register) -> None:
    """Register the rich, md and json reporters."""
    from synbench_reports.reporters import JsonReporter, MarkdownReporter, RichReporter

    for reporter in (RichReporter(), MarkdownReporter(), JsonReporter()):
        register(reporter)
