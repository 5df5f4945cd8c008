"""``synbench validate SUITE``: check a suite (structure, names, parameters) without training."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer
from rich.console import Console

from synbench.cli.help_text import Command


def _budget(cells: list, default_steps: int, default_points: int) -> str:
    """``"N steps, K checkpoints"``, then each other budget with the agents whose entries use it."""
    text = f"{default_steps} steps, {default_points} checkpoints"
    others: dict[tuple[int, int], list[str]] = {}
    for cell in cells:
        budget = (cell.schedule.total_steps, len(cell.schedule.checkpoints))
        if cell.schedule.total_steps and budget != (default_steps, default_points):
            labels = others.setdefault(budget, [])
            if cell.agent not in labels:
                labels.append(cell.agent)
    for (steps, points), labels in others.items():
        text += f"; {', '.join(labels)}: {steps} steps, {points} checkpoints"
    return text


def _episode_notes(cells: list, steps: int) -> list[str]:
    """One line per agent configuration whose env ends its episodes before ``evaluation.steps``."""
    notes: dict[str, str] = {}
    for cell in cells:
        limit = cell.episode_steps
        if limit is not None and limit < steps and cell.agent_label not in notes:
            notes[cell.agent_label] = (
                f"{cell.agent_label}: rollouts end at step {limit} (the env's max_episode_steps), not at "
                f"evaluation.steps = {steps}; performance and energy cover those {limit} steps"
            )
    return list(notes.values())


def validate(
    suite: Path = typer.Argument(..., help="Suite file (TOML)."),
    profile: list[str] = typer.Option(None, "--profile", help="Profile(s) to check (default: all)."),
    only: list[str] = typer.Option(
        None, "--only", metavar="KEY=V1,V2", help="List the cells `synbench run --only ...` would run."
    ),
) -> None:
    """Validate SUITE and every profile in it: keys, types, agent/algorithm names and parameters.

    Each profile's line is followed by its predicted cost on this machine with --workers auto.
    """
    from synbench.cli.plugins import warn_broken_plugins
    from synbench.config.suite import load_suite
    from synbench.execution.cells import expand_cells, variability_setting
    from synbench.execution.executors import available_cores
    from synbench.planning.cost import machine_speed
    from synbench.plugins import load_plugins
    from synbench.selection import select_cells

    plugins = load_plugins()
    warn_broken_plugins(plugins)
    base = load_suite(suite)
    console = Console()
    cores = available_cores()
    speed = machine_speed()
    for name in profile or [None, *base.profiles]:
        resolved = load_suite(suite, name)
        cells = expand_cells(resolved, plugins)
        budget = _budget(cells, resolved.training.steps, len(resolved.training.schedule()))
        console.print(
            f"{suite} [{name or 'no profile'}]: ok, {len(cells)} cells, {budget}",
            highlight=False,
            markup=False,
        )
        _print_cost(console, cells, cores, speed)
        for note in _episode_notes(cells, resolved.evaluation.steps):
            console.print(f"  note: {note}", highlight=False, markup=False, soft_wrap=True)
        for note in _variability_notes(cells, variability_setting(resolved.evaluation)):
            console.print(f"  note: {note}", highlight=False, markup=False, soft_wrap=True)
        if only:
            chosen = select_cells(cells, only)
            console.print(
                f"  --only selects {len(chosen)} of {len(cells)} cells:", highlight=False, markup=False
            )
            for cell in chosen:
                steps = f"{cell.schedule.total_steps} steps" if cell.schedule.total_steps else "no training"
                console.print(f"    {cell.id}  ({steps})", highlight=False, markup=False)
            _print_cost(console, chosen, cores, speed, what="the slice's ")


def _print_cost(
    console: Console, cells: list, cores: int, speed: float, indent: str = "  ", what: str = ""
) -> None:
    """The predicted cost of ``cells`` with ``--workers auto`` (:mod:`synbench.planning.cost`)."""
    from synbench.planning.cost import predict_cost

    if cells:
        line = predict_cost(cells, min(cores, len(cells)), cores, speed=speed).text()
        console.print(f"{indent}{what}{line}", highlight=False, markup=False, soft_wrap=True)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("validate", cls=Command)(validate)


def _variability_notes(cells: list, suite_wide: Any) -> list[str]:
    """One note per trial-to-trial variability in use (none when every cell has ``none``).

    ``suite_wide`` is the suite's own; where agent entries set their own, each note names its agents.
    """
    by_setting: dict[Any, list[str]] = {}
    for cell in cells:
        labels = by_setting.setdefault(cell.settings.variability, [])
        if cell.agent_label not in labels:
            labels.append(cell.agent_label)
    if set(by_setting) <= {suite_wide}:
        if not suite_wide.active:
            return []
        return [f"trial-to-trial variability: {suite_wide.describe()} (evaluation only)"]
    return [
        f"trial-to-trial variability: {setting.describe()}, for {', '.join(labels)} (evaluation only)"
        for setting, labels in by_setting.items()
    ]
