"""``synbench run SUITE``: train, evaluate every checkpoint, store, and print the leaderboard."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.text import Text

from synbench.cli.help_text import Command
from synbench.errors import SynbenchError
from synbench.execution.cell_runner import CellOutcome
from synbench.execution.executors import AUTO
from synbench.planning import Plan, Resources, decide_resources, plan_run
from synbench.runner import KEEP_MODELS, execute
from synbench.runner import Progress as RunProgress

if TYPE_CHECKING:  # pragma: no cover
    from synbench.plugins import Plugins

LOG_INTERVAL_SECONDS = 30.0
"""Plain progress lines (stderr not a terminal): at most one checkpoint line per cell per this many
seconds, plus one line when each cell ends."""


def _clock(seconds: float | None) -> str:
    if seconds is None:
        return "--"
    minutes, secs = divmod(int(seconds), 60)
    return f"{minutes // 60}:{minutes % 60:02d}:{secs:02d}"


def _format_eta(seconds: float | None) -> str:
    return f"ETA {_clock(seconds)}"


class ProgressLines:
    """Progress as plain log lines, for a stderr that is not a terminal (cluster jobs, nohup, CI).

    One line per cell checkpoint, at most one per cell every ``interval`` seconds (the first checkpoint
    of a cell always gets one), and one line when a cell ends, done or failed. Each line is
    ``progress: key=value ...`` with no terminal control characters, e.g.::

        progress: cell=F3-fake-algo-s0-1a2b3c4d5e status=running steps=200/300 checkpoints=2/3 \
            steps_per_s=412.7 elapsed=0:00:01 cells_done=0/6 eta=0:00:09

    ``steps_per_s`` is env steps per second of the cell's wall time (training and evaluation); ``eta``
    is the run's, extrapolated from its checkpoints; an unknown value is ``-``. A cell that starts again
    because its worker was lost (a Ray node died) gets a ``status=restarted`` line, and its lines then
    end with ``attempt=N``.
    """

    def __init__(
        self,
        write: Callable[[str], None],
        interval: float = LOG_INTERVAL_SECONDS,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.write, self.interval, self.clock = write, interval, clock
        self.last_line: dict[str, float] = {}
        self.seen: dict[str, int] = {}
        self.ended: set[str] = set()
        self.attempts: dict[str, int] = {}

    def __call__(self, progress: RunProgress) -> None:
        """Print the lines this poll calls for."""
        now = self.clock()
        done_cells = len(progress.finished)
        for cell_id, state in progress.cells.items():  # first: a cell may have restarted and ended since
            if state.attempts > self.attempts.get(cell_id, 1):
                self.attempts[cell_id], self.seen[cell_id] = state.attempts, 0  # its worker was lost
                self.last_line.pop(cell_id, None)
                self._line(progress, cell_id, "restarted", 0, 0.0, done_cells, fresh=True)
        for outcome in progress.finished:
            if outcome.cell_id not in self.ended:
                self.ended.add(outcome.cell_id)
                state = progress.cells.get(outcome.cell_id)
                steps = (state.total_steps if outcome.status == "done" else state.step) if state else None
                self._line(progress, outcome.cell_id, outcome.status, steps, outcome.seconds, len(self.ended))
        for cell_id, state in progress.cells.items():
            if cell_id in self.ended or state.status != "running" or state.checkpoints == 0:
                continue
            if state.checkpoints <= self.seen.get(cell_id, 0):
                continue
            if now - self.last_line.get(cell_id, -float("inf")) < self.interval:
                continue
            self.seen[cell_id], self.last_line[cell_id] = state.checkpoints, now
            self._line(progress, cell_id, "running", state.step, state.elapsed, done_cells)

    def _line(
        self,
        progress: RunProgress,
        cell_id: str,
        status: str,
        steps: int | None,
        elapsed: float | None,
        done_cells: int,
        fresh: bool = False,
    ) -> None:
        """One line; ``fresh``: for an attempt that just began (no checkpoint yet, whatever came since)."""
        state = progress.cells.get(cell_id)
        total = state.total_steps if state else None
        checkpoints = f"{0 if fresh else state.checkpoints}/{state.total_checkpoints}" if state else "-"
        rate = f"{steps / elapsed:.1f}" if steps is not None and elapsed else "-"
        eta = "0:00:00" if len(progress.finished) == len(progress.cells) else _clock(progress.eta)
        eta = eta.replace("--", "-")
        attempt = f" attempt={state.attempts}" if state and state.attempts > 1 else ""
        self.write(
            f"progress: cell={cell_id} status={status} steps={'-' if steps is None else steps}/"
            f"{'-' if total is None else total} checkpoints={checkpoints} steps_per_s={rate} "
            f"elapsed={_clock(elapsed).replace('--', '-')} cells_done={done_cells}/{len(progress.cells)} "
            f"eta={eta}{attempt}"
        )


def _print_line(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _workers_option(value: str) -> str:
    if value != AUTO and not (value.isdigit() and int(value) >= 1):
        raise typer.BadParameter(f"must be 'auto' or a whole number >= 1 (got {value!r})")
    return value


def _keep_models_option(value: str | None) -> str | None:
    if value is not None and value not in KEEP_MODELS:
        raise typer.BadParameter(f"must be one of {', '.join(KEEP_MODELS)} (got {value!r})")
    return value


def run(
    suite: Path = typer.Argument(..., help="Suite file (TOML), e.g. suites/locomotion.toml."),
    algo: list[str] = typer.Option(None, "--algo", help="Run only this algorithm (repeatable)."),
    only: list[str] = typer.Option(
        None,
        "--only",
        metavar="KEY=V1,V2",
        help=(
            "Run a slice: cells whose KEY (agent, label, algo, seed, sweep or an agent parameter) is one of "
            "the values, e.g. --only dof=2,8 (repeatable; options AND, values OR)."
        ),
    ),
    profile: str = typer.Option(None, "--profile", help="Profile: paper, quick or smoke."),
    seeds: int = typer.Option(None, "--seeds", help="Override the number of seeds (0..N−1; 1 to 10000)."),
    out: Path = typer.Option(None, "--out", help="Results directory (default results/<suite name>)."),
    workers: str = typer.Option(
        AUTO,
        "--workers",
        metavar="N|auto",
        callback=_workers_option,
        help="Cells run in parallel processes; auto: one per core, at most one per cell to run.",
    ),
    threads: int = typer.Option(
        None,
        "--threads",
        min=1,
        help="Torch/JAX threads per worker (default 1; see docs/scaling.md).",
    ),
    keep_models: str = typer.Option(
        None,
        "--keep-models",
        metavar="all|last|none",
        callback=_keep_models_option,
        help="Model files kept: every checkpoint's, the last one's, or none (default: the suite's).",
    ),
    executor: str = typer.Option("local", "--executor", help="Where cells run: local, ray, ..."),
    force: bool = typer.Option(False, "--force", help="Recompute cells that are already finished."),
    tensorboard: bool = typer.Option(
        False,
        "--tensorboard",
        help="Write TensorBoard event files, one run per cell (default <out>/tensorboard).",
    ),
    log_dir: Path = typer.Option(
        None, "--log-dir", help="Where --tensorboard writes (implies --tensorboard)."
    ),
    report_format: str = typer.Option("rich", "--format", help="Leaderboard format at the end."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress and no leaderboard."),
    yes: bool = typer.Option(
        False, "--yes", "-y", help="Start even when the run is predicted to take more than 2 hours."
    ),
) -> None:
    """Train every cell of SUITE, evaluate each checkpoint, store the results and print the leaderboard.

    Re-running the same command skips finished cells and redoes unfinished ones. The plan line gives the
    predicted core-hours and wall time on this machine; a run predicted above 2 hours asks first (--yes).
    """
    from synbench.cli.plugins import warn_broken_plugins
    from synbench.plugins import load_plugins

    plugins = load_plugins()
    warn_broken_plugins(plugins)
    plugins.reporters.get(report_format)
    plugins.executors.get(executor)
    plan = plan_run(
        suite,
        profile=profile,
        algorithms=algo or None,
        seeds=seeds,
        out=out,
        force=force,
        plugins=plugins,
        only=only or None,
    )
    resources = decide_resources(plan.to_run, plugins, workers, threads)
    console = Console(stderr=True, quiet=quiet)
    print_plan(console, plan, resources)
    _confirm_cost(console, plan, resources, plugins, suite, algo, seeds, only, profile, yes)

    def go(on_progress: Callable[[RunProgress], None]) -> list[CellOutcome]:
        return execute(
            plan,
            resources=resources,
            executor=executor,
            plugins=plugins,
            on_progress=on_progress,
            keep_models=keep_models,
            log_dir=log_dir or (plan.out / "tensorboard" if tensorboard else None),
        )

    run_with_progress(plan, go, console, quiet, report_format, what="training")


def _confirm_cost(
    console: Console,
    plan: Plan,
    resources: Resources,
    plugins: Plugins,
    suite: Path,
    algo: list[str] | None,
    seeds: int | None,
    only: list[str] | None,
    profile: str | None,
    yes: bool,
) -> None:
    """Print the plan's predicted cost; above the threshold, go on only with --yes or the user's word."""
    from synbench.cli.plan_cost import confirm_cost, is_interactive, print_cost, profile_costs

    cost = print_cost(console, plan, resources)

    def cheaper() -> dict:
        return profile_costs(
            suite,
            plugins,
            algorithms=algo or None,
            seeds=seeds,
            only=only or None,
            workers=resources.workers,
            cores=resources.cores,
            speed=cost.speed,
        )

    chosen = plan.suite.profile if profile is None else profile
    confirm_cost(cost, yes=yes, interactive=is_interactive(console), cheaper=cheaper, profile=chosen)


def print_plan(console: Console, plan: Plan, resources: Resources) -> None:
    """The plan's line (names as plain text, never markup), its notes and any oversubscription warning."""
    console.print(Text(plan.line(resources.text())), soft_wrap=True)
    for note in plan.notes:
        console.print(Text(f"  note: {note}"), soft_wrap=True)
    warning = resources.oversubscription()
    if warning:
        typer.echo(warning, err=True)


def run_with_progress(
    plan: Plan,
    go: Callable[[Callable[[RunProgress], None]], list[CellOutcome]],
    console: Console,
    quiet: bool,
    report_format: str,
    what: str = "training",
) -> None:
    """Run the plan's cells through ``go`` with a progress display, then print the leaderboard.

    A live bar on a terminal, plain :class:`ProgressLines` in logs, nothing with ``quiet``.

    Raises:
        SynbenchError: if any cell failed (finished cells are kept).
    """
    from synbench.cli.report import render_report

    outcomes: list[CellOutcome] = []
    if plan.to_run and not quiet and not console.is_interactive:  # logs: plain lines, no live display
        outcomes = go(ProgressLines(_print_line))
    elif plan.to_run:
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
            task = bar.add_task(what, total=None, eta="ETA --")

            def show(p: RunProgress) -> None:
                running = ", ".join(f"{cid} @ {n:,} env steps" for cid, n in p.running.items()) or "starting"
                bar.update(
                    task,
                    completed=p.done_checkpoints,
                    total=p.total_checkpoints,
                    description=f"[{len(p.finished)}/{len(plan.to_run)} cells] {running}",
                    eta=_format_eta(p.eta),
                )

            outcomes = go(show)
    failed = [o for o in outcomes if o.status != "done"]
    for outcome in failed:
        console.print(Text.assemble((f"cell {outcome.cell_id} failed: ", "red"), str(outcome.error)))
    if not quiet:
        render_report(plan.out, report_format)  # judges the synergy metrics' validity and keeps it
    else:
        keep_validity(plan.out)
    if failed:
        raise SynbenchError(
            f"{len(failed)} of {len(outcomes)} cells failed (details above and in the store); "
            f"finished cells are kept, re-run the same command to retry the others"
        )


def keep_validity(out: Path) -> None:
    """Judge the store's synergy metrics on their controls and keep the verdicts (``validity.json``).

    What a leaderboard does on its way; a ``--quiet`` run prints none, so it does this alone, and every
    later report reads the kept verdicts (:mod:`synbench.analysis.report_validity`).
    """
    from synbench.leaderboard import build_report
    from synbench.store import Store

    store = Store.open(out)
    try:
        build_report(store)
    finally:
        store.close()


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("run", cls=Command)(run)
