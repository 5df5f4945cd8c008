"""``synbench validate SUITE``: check a suite (structure, names, parameters) without training."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console


def validate(
    suite: Path = typer.Argument(..., help="Suite file (TOML)."),
    profile: list[str] = typer.Option(None, "--profile", help="Profile(s) to check (default: all)."),
) -> None:
    """Validate SUITE and every profile in it: keys, types, agent/algorithm names and parameters."""
    from synbench.cells import expand_cells
    from synbench.plugins import load_plugins
    from synbench.suite import load_suite

    plugins = load_plugins()
    base = load_suite(suite)
    console = Console()
    for name in profile or [None, *base.profiles]:
        resolved = load_suite(suite, name)
        cells = expand_cells(resolved, plugins)
        console.print(
            f"{suite} [{name or 'no profile'}]: ok, {len(cells)} cells, "
            f"{resolved.training.steps} steps, {len(resolved.training.schedule())} checkpoints",
            highlight=False,
            markup=False,
        )


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("validate")(validate)
