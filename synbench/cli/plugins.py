"""``synbench plugins``: each plugin with its version, what it registered and its status."""

from __future__ import annotations

import json
from dataclasses import asdict
from typing import TYPE_CHECKING

import typer
from rich.console import Console
from rich.table import Table

from synbench.cli.help_text import Command

if TYPE_CHECKING:  # pragma: no cover
    from synbench.plugins import Plugins


def plugins_command(
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a table."),
) -> None:
    """List installed plugins: version, registered names and status (ok, broken, disabled)."""
    from synbench.plugins import load_plugins

    statuses = list(load_plugins().statuses.values())
    if as_json:
        typer.echo(json.dumps([asdict(s) for s in statuses], indent=2))
        return
    table = Table(title="synbench plugins")
    for column in ("plugin", "distribution", "version", "status", "registered"):
        table.add_column(column)
    for s in statuses:
        registered = "; ".join(f"{kind}: {', '.join(names)}" for kind, names in s.registered.items())
        style = {"ok": "green", "broken": "red", "disabled": "yellow"}[s.status]
        status = f"[{style}]{s.status}[/]" + (f"\n{s.error}" if s.error else "")
        table.add_row(s.name, s.distribution or "-", s.version or "-", status, registered or "-")
    Console().print(table)


def warn_broken_plugins(plugins: Plugins) -> None:
    """One warning line on stderr per broken plugin (it was skipped; the command goes on)."""
    for status in plugins.statuses.values():
        if status.status == "broken":
            typer.echo(
                f"warning: plugin '{status.name}' is broken and was skipped "
                f"({' '.join(str(status.error).split())}); "
                f"see `synbench plugins`",
                err=True,
            )


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("plugins", cls=Command)(plugins_command)
