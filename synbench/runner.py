"""Running a suite: expand it into cells, skip finished ones, execute the rest, report progress.

This is the Python API behind ``synbench run``; the CLI is a thin wrapper over :func:`run_suite`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from synbench import provenance
from synbench.cell_runner import CellJob, CellOutcome, run_cell_job
from synbench.cells import Cell, expand_cells
from synbench.executors import threads_per_worker
from synbench.plugins import Plugins, create_plugin_manager
from synbench.store import Store, exclusive_run
from synbench.suite import Suite, load_suite
from synbench.synergy_analysis import SYNERGY_METRICS


@dataclass
class RunPlan:
    """A suite resolved into cells, with what is already done."""

    suite: Suite
    cells: list[Cell]
    out: Path
    to_run: list[Cell]
    skipped: list[Cell]


@dataclass
class Progress:
    """What a progress display is told, about once per second.

    Attributes:
        done_checkpoints: checkpoints stored so far for the cells of this run that still had to run.
        total_checkpoints: checkpoints those cells will store.
        running: cell id → env steps of its latest stored checkpoint, for cells currently running.
        finished: outcomes of finished cells.
        elapsed: seconds since the run started.
    """

    done_checkpoints: int
    total_checkpoints: int
    running: dict[str, int]
    finished: list[CellOutcome] = field(default_factory=list)
    elapsed: float = 0.0

    @property
    def eta(self) -> float | None:
        """Seconds left, extrapolated from the checkpoints done so far (``None`` before the first)."""
        if self.done_checkpoints == 0:
            return None
        return self.elapsed * (self.total_checkpoints - self.done_checkpoints) / self.done_checkpoints


def plan_run(
    suite_path: Path,
    *,
    profile: str | None = None,
    algorithms: list[str] | None = None,
    seeds: int | None = None,
    out: Path | None = None,
    force: bool = False,
    plugins: Plugins | None = None,
) -> RunPlan:
    """Load, validate and expand a suite; decide which cells run (all with ``force``)."""
    plugins = plugins or create_plugin_manager()
    suite = load_suite(suite_path, profile)
    if seeds is not None:
        suite = suite.model_copy(update={"seeds": seeds})
    cells = expand_cells(suite, plugins, algorithms)
    out = Path(out) if out is not None else Path("results") / suite.suite.name
    store_path = out / "synbench.db"
    done: set[str] = set()
    if store_path.exists() and not force:
        store = Store.open(out)
        done = {c.id for c in cells if store.cell_status(c.id) == "done"}
        store.close()
    to_run = [c for c in cells if c.id not in done]
    return RunPlan(suite, cells, out, to_run, [c for c in cells if c.id in done])


def execute(
    plan: RunPlan,
    *,
    workers: int = 1,
    executor: str = "local",
    plugins: Plugins | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    save_models: bool = True,
) -> list[CellOutcome]:
    """Run the plan's cells and return their outcomes (a failed cell never stops the others).

    Args:
        plan: from :func:`plan_run`.
        workers: cells run at once; each gets ``cores // workers`` torch threads (at least 1).
        executor: the registered executor to use.
        plugins: the loaded plugins; workers rebuild exactly this set from ``plugins.selection``.
        on_progress: called about once per second with a :class:`Progress`.
        save_models: store each checkpoint's model file.
    """
    plugins = plugins or create_plugin_manager()
    with exclusive_run(plan.out):
        return _execute(plan, workers, executor, plugins, on_progress, save_models)


def _execute(
    plan: RunPlan,
    workers: int,
    executor: str,
    plugins: Plugins,
    on_progress: Callable[[Progress], None] | None,
    save_models: bool,
) -> list[CellOutcome]:
    store = Store.create(plan.out)
    metric_names = selected_metrics(plan.suite, plugins)
    store.start_run(
        {**plan.suite.model_dump(mode="json"), "cells": [c.id for c in plan.cells]},
        {**provenance.collect(plugins.versions()), "metric_variant": plan.suite.evaluation.variant},
        [c.as_dict() for c in plan.cells],
        plugins.metric_table(metric_names).as_dict(),
    )
    threads = threads_per_worker(workers)
    jobs = [
        CellJob(c, str(plan.out), metric_names, threads, save_models, plugins.selection) for c in plan.to_run
    ]
    outcomes: list[CellOutcome] = []
    failure: list[BaseException] = []
    chosen = plugins.executors.get(executor)

    def run_all() -> None:
        try:
            outcomes.extend(chosen.map(run_cell_job, jobs, workers))
        except BaseException as exc:  # the executor itself failed: re-raised in the calling thread
            failure.append(exc)

    worker = threading.Thread(target=run_all, daemon=True, name="synbench-cells")
    started = time.perf_counter()
    worker.start()
    total = sum(len(c.schedule.checkpoints) for c in plan.to_run)
    while worker.is_alive():
        worker.join(timeout=1.0)
        if on_progress is not None:
            on_progress(_progress(store, plan.to_run, total, outcomes, time.perf_counter() - started))
    store.close()
    if failure:
        raise failure[0]
    return outcomes


def selected_metrics(suite: Suite, plugins: Plugins) -> tuple[str, ...]:
    """The per-checkpoint metrics a run computes, in registration (= column) order.

    The synergy metrics always; of the others, the suite's ``metrics`` list, or every registered one.
    """
    always = {m.name for m in SYNERGY_METRICS}
    chosen = set(suite.metrics) | always if suite.metrics else None
    return tuple(
        m.name for m in plugins.metrics.in_registration_order() if chosen is None or m.name in chosen
    )


def _progress(
    store: Store, cells: list[Cell], total: int, outcomes: list[CellOutcome], elapsed: float
) -> Progress:
    progress = store.progress([c.id for c in cells])
    running = {cid: p.latest_step for cid, p in progress.items() if p.status == "running"}
    return Progress(sum(p.checkpoints for p in progress.values()), total, running, list(outcomes), elapsed)


def run_suite(suite_path: Path, **options: object) -> tuple[RunPlan, list[CellOutcome]]:
    """Plan and execute a suite in one call (keyword options of :func:`plan_run` and :func:`execute`)."""
    plan_keys = {"profile", "algorithms", "seeds", "out", "force"}
    plan = plan_run(suite_path, **{k: v for k, v in options.items() if k in plan_keys})  # type: ignore[arg-type]
    outcomes = execute(plan, **{k: v for k, v in options.items() if k not in plan_keys})  # type: ignore[arg-type]
    return plan, outcomes
