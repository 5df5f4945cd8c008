"""``synbench plugins``: each plugin with its version, what it registered and its status."""

from __future__ import annotations

import json
from dataclasses import asdict

import typer
from rich.console import Console
from rich.table import Table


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


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("plugins")(plugins_command)
