"""The cost line of ``synbench run`` and ``synbench validate``, and the ``--yes`` a long run asks for."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import typer
from rich.console import Console
from rich.text import Text

from synbench.errors import SynbenchError
from synbench.planning import Plan, Resources
from synbench.planning.cost import CONFIRM_ABOVE_HOURS, Cost, format_duration, predict_cost
from synbench.plugins import Plugins


class CostNotConfirmed(SynbenchError):
    """A run predicted above :data:`~synbench.planning.cost.CONFIRM_ABOVE_HOURS` was not confirmed."""


def print_cost(console: Console, plan: Plan, resources: Resources) -> Cost:
    """Predict the cost of the plan's cells to run and print its line (nothing when none run)."""
    cost = predict_cost(plan.to_run, resources.workers, resources.cores)
    if plan.to_run:
        console.print(Text(f"  {cost.text()}"), soft_wrap=True)
    return cost


def profile_costs(
    suite_path: Path,
    plugins: Plugins,
    *,
    algorithms: list[str] | None,
    seeds: int | None,
    only: list[str] | None,
    workers: int,
    cores: int,
    speed: float,
) -> dict[str, Cost]:
    """Each profile of the suite at the same slice (``--algo``, ``--seeds``, ``--only``): its whole cost."""
    from synbench.config.suite import load_suite, with_seed_count
    from synbench.execution.cells import expand_cells
    from synbench.selection import select_cells

    costs = {}
    for name in load_suite(suite_path).profiles:
        suite = load_suite(suite_path, name)
        if seeds is not None:
            suite = with_seed_count(suite, seeds)
        cells = select_cells(expand_cells(suite, plugins, algorithms), only)
        costs[name] = predict_cost(cells, workers, cores, speed=speed)
    return costs


def confirm_cost(
    cost: Cost,
    *,
    yes: bool,
    interactive: bool,
    cheaper: Callable[[], dict[str, Cost]],
    profile: str | None,
) -> None:
    """Go on when the predicted wall time is within the threshold, ``yes`` is given, or the user says so.

    Args:
        cost: the plan's predicted cost.
        yes: ``--yes``.
        interactive: whether to ask on the terminal (stdin and stderr are terminals, not ``--quiet``).
        cheaper: every profile's cost at the same slice (:func:`profile_costs`), called only above the
            threshold (it expands every profile); those predicted within it are named.
        profile: the plan's profile.

    Raises:
        CostNotConfirmed: above the threshold, without ``yes``, and not confirmed (exit 2).
    """
    if yes or cost.wall_hours <= CONFIRM_ABOVE_HOURS:
        return
    within = [
        (name, other)
        for name, other in sorted(cheaper().items(), key=lambda item: -item[1].wall_seconds)
        if name != profile and other.cells and other.wall_hours <= CONFIRM_ABOVE_HOURS
    ]
    if within:
        options = ", ".join(
            f"--profile {name} (about {format_duration(c.wall_seconds)})" for name, c in within
        )
        instead = f"or a cheaper profile: {options}"
    else:
        instead = (
            "or a smaller slice (--only, --seeds, --algo): no profile of this suite is predicted within it"
        )
    head = (
        f"this run is predicted to take about {format_duration(cost.wall_seconds)} wall "
        f"({cost.core_hours:,.1f} core-hours), above the {CONFIRM_ABOVE_HOURS:g} h that synbench starts "
        "without asking"
    )
    if interactive:
        typer.echo(f"{head}; {instead}.", err=True)
        if typer.confirm("Start it?", default=False, err=True):
            return
    raise CostNotConfirmed(f"{head}: pass --yes to start it, {instead}")


def is_interactive(console: Console) -> bool:
    """Whether to ask on the terminal: stdin and stderr are terminals and output is not ``--quiet``."""
    return console.is_interactive and not console.quiet and sys.stdin.isatty()
