"""``synbench evaluate INPUT...``: evaluate checkpoints trained elsewhere, into a results store.

Inputs are model files, directories of them, rl-zoo3 log folders and synbench results directories
(docs/evaluate.md). Every checkpoint is evaluated as ``synbench run`` evaluates its own: the same
collector, metrics and store schema, so ``report``, ``plot``, ``baseline`` and ``check`` read the result.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import typer
from rich.console import Console

from synbench.cli.help_text import Command
from synbench.cli.run import _workers_option
from synbench.execution.cell_runner import CellOutcome
from synbench.execution.executors import AUTO
from synbench.runner import Progress as RunProgress


def evaluate(
    inputs: list[Path] = typer.Argument(
        ...,
        help="Model files (.zip, .pt), directories of them, rl-zoo3 log folders or synbench results dirs.",
    ),
    algo: str = typer.Option(
        None, "--algo", help="Algorithm that loads the files (where the input does not say)."
    ),
    env: str = typer.Option(
        None, "--env", help="Gymnasium id the checkpoints were trained on, e.g. Hopper-v5."
    ),
    agent: str = typer.Option(
        None, "--agent", help="A registered agent instead of --env (parameters: --set agent.*)."
    ),
    suite: Path = typer.Option(
        None, "--suite", help="Suite file: its \\[evaluation], metrics and agent entries."
    ),
    profile: str = typer.Option(None, "--profile", help="The suite's profile."),
    settings: list[str] = typer.Option(
        None,
        "--set",
        metavar="KEY=VALUE",
        help="Override evaluation.KEY, agent.PARAM or hyperparameters.NAME (TOML value; repeatable).",
    ),
    step: int = typer.Option(None, "--step", min=0, help="Env steps of the one model file given."),
    label: str = typer.Option(None, "--label", help="Table label of the evaluated configuration."),
    name: str = typer.Option(
        "evaluate", "--name", help="Name of the evaluation (default --out: results/NAME)."
    ),
    out: Path = typer.Option(None, "--out", help="Results directory (default results/<name>)."),
    workers: str = typer.Option(
        AUTO, "--workers", metavar="N|auto", callback=_workers_option, help="Cells evaluated in parallel."
    ),
    threads: int = typer.Option(None, "--threads", min=1, help="Torch/JAX threads per worker (default 1)."),
    executor: str = typer.Option("local", "--executor", help="Where cells run: local, ray, ..."),
    force: bool = typer.Option(False, "--force", help="Recompute cells that are already finished."),
    report_format: str = typer.Option("rich", "--format", help="Leaderboard format at the end."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress and no leaderboard."),
) -> None:
    """Evaluate checkpoints trained elsewhere (or kept by a synbench run) and print the leaderboard.

    Re-running the same command skips finished cells; a re-evaluation under other settings (--suite,
    --set evaluation.KEY=VALUE) makes new cells.
    """
    from synbench.cli.plugins import warn_broken_plugins
    from synbench.cli.run import print_plan, run_with_progress
    from synbench.planning import EvaluateOptions, decide_resources, plan_evaluation
    from synbench.plugins import load_plugins
    from synbench.runner import execute

    plugins = load_plugins()
    warn_broken_plugins(plugins)
    plugins.reporters.get(report_format)
    plugins.executors.get(executor)
    options = EvaluateOptions(
        algorithm=algo,
        env=env,
        agent=agent,
        suite=suite,
        profile=profile,
        sets=tuple(settings or ()),
        step=step,
        label=label,
        name=name,
        out=out,
        force=force,
    )
    plan = plan_evaluation(inputs, options, plugins)
    resources = decide_resources(plan.to_run, plugins, workers, threads)
    console = Console(stderr=True, quiet=quiet)
    print_plan(console, plan, resources)

    def go(on_progress: Callable[[RunProgress], None]) -> list[CellOutcome]:
        return execute(
            plan,
            resources=resources,
            executor=executor,
            plugins=plugins,
            on_progress=on_progress,
        )

    run_with_progress(plan, go, console, quiet, report_format, what="evaluating")


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("evaluate", cls=Command)(evaluate)
