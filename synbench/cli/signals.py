"""``synbench signals``: the per-step signals an agent's env reports, from :data:`synbench.signals.SIGNALS`.

``--markdown`` prints the table that docs/plugins.md and docs/metrics.md hold verbatim (tests/test_docs.py
compares them), ``--json`` the same for machines.
"""

from __future__ import annotations

import json
from dataclasses import asdict

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from synbench.cli.help_text import Command


def signals_command(
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a table."),
    as_markdown: bool = typer.Option(False, "--markdown", help="Print the Markdown table of the docs."),
) -> None:
    """List the signals: shape per step, unit, meaning and sign, required or not, who computes each."""
    from synbench.signals import SIGNALS, markdown_table

    if as_json:
        typer.echo(
            json.dumps([{**asdict(s), "computed_by": s.who} for s in SIGNALS], indent=2, ensure_ascii=False)
        )
        return
    if as_markdown:
        typer.echo(markdown_table(), nl=False)
        return
    import sys

    table = Table(title="synbench signals (info[synbench.SIGNALS_KEY] after every step)")
    for column in ("signal", "shape", "unit", "required", "computed by", "meaning and sign"):
        table.add_column(column)
    for s in SIGNALS:
        cells = (s.name, s.shape, s.unit, s.requirement, s.who, s.meaning)
        table.add_row(*(Text(c) for c in cells))
    Console(width=None if sys.stdout.isatty() else 160).print(table)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("signals", cls=Command)(signals_command)
