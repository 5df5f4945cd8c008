"""``synbench run SUITE``: train, evaluate every checkpoint, store, and print the leaderboard."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.text import Text

from synbench.errors import SynbenchError
from synbench.runner import Progress as RunProgress
from synbench.runner import execute, plan_run


def _format_eta(seconds: float | None) -> str:
    if seconds is None:
        return "ETA --"
    minutes, secs = divmod(int(seconds), 60)
    return f"ETA {minutes // 60}:{minutes % 60:02d}:{secs:02d}"


def run(
    suite: Path = typer.Argument(..., help="Suite file (TOML), e.g. suites/locomotion.toml."),
    algo: list[str] = typer.Option(None, "--algo", help="Run only this algorithm (repeatable)."),
    profile: str = typer.Option(None, "--profile", help="Profile: paper, quick or smoke."),
    seeds: int = typer.Option(None, "--seeds", min=1, help="Override the number of seeds (0..N−1)."),
    out: Path = typer.Option(None, "--out", help="Results directory (default results/<suite name>)."),
    workers: int = typer.Option(1, "--workers", min=1, help="Cells run in parallel processes."),
    executor: str = typer.Option("local", "--executor", help="Where cells run: local, ray, ..."),
    force: bool = typer.Option(False, "--force", help="Recompute cells that are already finished."),
    report_format: str = typer.Option("rich", "--format", help="Leaderboard format at the end."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress and no leaderboard."),
) -> None:
    """Train every cell of SUITE, evaluate each checkpoint, store the results and print the leaderboard.

    Re-running the same command skips finished cells and redoes unfinished ones.
    """
    from synbench.cli.report import render_report
    from synbench.plugins import load_plugins

    plugins = load_plugins()
    plugins.reporters.get(report_format)
    plugins.executors.get(executor)
    plan = plan_run(
        suite, profile=profile, algorithms=algo or None, seeds=seeds, out=out, force=force, plugins=plugins
    )
    console = Console(stderr=True, quiet=quiet)
    console.print(
        f"[bold]{escape(plan.suite.suite.name)}[/] ({plan.suite.profile or 'no profile'}): "
        f"{len(plan.cells)} cells, {len(plan.skipped)} already done, {len(plan.to_run)} to run "
        f"→ {plan.out}",
        highlight=False,
    )
    outcomes = []
    if plan.to_run:
        with Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("checkpoints"),
            TimeElapsedColumn(),
            TextColumn("{task.fields[eta]}"),
            console=console,
            transient=False,
            disable=quiet,
        ) as bar:
            task = bar.add_task("training", total=None, eta="ETA --")

            def show(p: RunProgress) -> None:
                running = ", ".join(f"{cid} @ {n:,} env steps" for cid, n in p.running.items()) or "starting"
                bar.update(
                    task,
                    completed=p.done_checkpoints,
                    total=p.total_checkpoints,
                    description=f"[{len(p.finished)}/{len(plan.to_run)} cells] {running}",
                    eta=_format_eta(p.eta),
                )

            outcomes = execute(plan, workers=workers, executor=executor, plugins=plugins, on_progress=show)
    failed = [o for o in outcomes if o.status != "done"]
    for outcome in failed:
        console.print(Text.assemble((f"cell {outcome.cell_id} failed: ", "red"), str(outcome.error)))
    if not quiet:
        render_report(plan.out, report_format)
    if failed:
        raise SynbenchError(
            f"{len(failed)} of {len(outcomes)} cells failed (details above and in the store); "
            f"finished cells are kept, re-run the same command to retry the others"
        )


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("run")(run)
