"""``synbench report DIR``: render the leaderboard of a results store, without training."""

from __future__ import annotations

import inspect
import sys
from pathlib import Path
from typing import Any, TextIO

import typer

from synbench.cli.help_text import Command


def render_report(
    out: Path,
    report_format: str,
    test: str = "welch",
    output: Path | None = None,
    robustness: Path | None = None,
) -> None:
    """Build the report of the store at ``out`` and render it with the reporter ``report_format``.

    ``robustness``: a ``robustness.json`` whose verdicts every claim line of the Summary states; without
    it, one found beside the store (:func:`synbench.analysis.robustness.robustness_beside`) is used.
    """
    import sqlite3

    from synbench.analysis.robustness import read_robustness, robustness_beside
    from synbench.errors import StoreError
    from synbench.leaderboard import build_report
    from synbench.plugins import load_plugins
    from synbench.store import Store, atomic_write_text, check_output_file

    reporter = load_plugins().reporters.get(report_format)
    if output is not None:
        check_output_file(output)  # a directory or a path under a file: refused before reading anything
    store = Store.open(out)
    try:
        report = build_report(store, test=test)
    except sqlite3.DatabaseError as exc:
        raise StoreError(
            f"{store.db_path}: cannot read the results store ({exc}); restore the directory from a backup, "
            f"or re-run the suite into a new --out directory"
        ) from None
    finally:
        store.close()
    found = robustness if robustness is not None else robustness_beside(out)
    if found is not None:
        report["robustness"] = read_robustness(found)
    if output is None:
        render_with_store(reporter, report, sys.stdout, out)
        return
    import io

    buffer = io.StringIO()
    render_with_store(reporter, report, buffer, out)
    atomic_write_text(output, buffer.getvalue())


def accepts_store_root(method: Any) -> bool:
    """Whether ``method`` takes a ``store_root`` keyword (the optional extension of a reporter's methods)."""
    try:
        parameters = inspect.signature(method).parameters
    except (TypeError, ValueError):
        return False
    return "store_root" in parameters or any(p.kind is p.VAR_KEYWORD for p in parameters.values())


def render_with_store(reporter: Any, report: dict[str, Any], stream: TextIO, store_root: Path) -> None:
    """``reporter.render(report, stream)``, plus ``store_root=`` where the reporter accepts it.

    The store root is the directory that the report's ``rollout_file`` paths are relative to; reporters
    that draw from raw rollouts (``html``) take it, every other reporter keeps the plain protocol.
    """
    if accepts_store_root(reporter.render):
        reporter.render(report, stream, store_root=store_root)
    else:
        reporter.render(report, stream)


SUFFIX_FORMATS = {
    ".md": "md",
    ".markdown": "md",
    ".json": "json",
    ".csv": "csv",
    ".html": "html",
    ".htm": "html",
    ".txt": "rich",
}
"""The format ``--output FILE`` implies when ``--format`` is not given."""

_SUFFIX_ACCEPTS = {
    ".md": {"md"},
    ".markdown": {"md"},
    ".json": {"json"},
    ".csv": {"csv", "csv-studies"},
    ".html": {"html"},
    ".htm": {"html"},
    ".txt": {"rich", "md", "csv", "csv-studies"},
}
_FIRST_PARTY_FORMATS = {"rich", "md", "json", "csv", "csv-studies", "html"}


def output_format(report_format: str | None, output: Path | None) -> str:
    """The reporter to use: ``--format``, else the one ``--output``'s suffix implies, else ``rich``.

    Raises:
        SynbenchError: if the suffix says one first-party format and ``--format`` another (``x.md``
            with ``--format json``); a suffix of no known format (or none) accepts any ``--format``.
    """
    from synbench.errors import SynbenchError

    if output is None:
        return report_format or "rich"
    suffix = output.suffix.lower()
    if report_format is None:
        return SUFFIX_FORMATS.get(suffix, "rich")
    known = report_format in _FIRST_PARTY_FORMATS and suffix in _SUFFIX_ACCEPTS
    if known and report_format not in _SUFFIX_ACCEPTS[suffix]:
        raise SynbenchError(
            f"{output}: the suffix {suffix} means {SUFFIX_FORMATS[suffix]}, but --format is "
            f"{report_format}; drop --format, or name the file for that format"
        )
    return report_format


def report(
    results: Path = typer.Argument(..., help="Results directory written by `synbench run`."),
    report_format: str = typer.Option(
        None,
        "--format",
        "-f",
        help="Reporter: rich, md, json, csv, html, tidy, rliable (default: the --output suffix's, "
        "else rich).",
    ),
    test: str = typer.Option(
        "welch", "--test", help="Two-sample test: welch, student, mannwhitney or permutation (exact)."
    ),
    output: Path = typer.Option(
        None,
        "--output",
        "-o",
        help="Write to this file instead of stdout (.md, .json, .csv, .html, .txt imply the format).",
    ),
    robustness: Path = typer.Option(
        None,
        "--robustness",
        help="A robustness.json of `synbench robustness` over this store: every claim line says its "
        "verdict (default: one found in RESULTS/ or RESULTS-robustness/).",
    ),
) -> None:
    """Render the leaderboard of RESULTS (from the store alone)."""
    from synbench.errors import SynbenchError
    from synbench.metrics.stats import TESTS

    if test not in TESTS:
        raise SynbenchError(f"--test: unknown test '{test}'; valid tests: {', '.join(TESTS)}")
    chosen = output_format(report_format, output)
    render_report(results, chosen, test, output, robustness)
    if output is not None:
        typer.echo(f"wrote {chosen} report to {output}", err=True)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("report", cls=Command)(report)
