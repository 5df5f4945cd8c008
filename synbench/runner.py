"""Executing a plan: run its cells on an executor, write every result as it comes, report progress.

The plan comes from :mod:`synbench.planning` (``synbench run``, ``evaluate`` and ``robustness`` alike);
:func:`run_suite` plans and executes a suite in one call. The process that calls :func:`execute` is the
store's only writer: the executor brings every cell's messages back to it, and its main thread writes them
(:class:`synbench.execution.recorder.RunRecorder`).
"""

from __future__ import annotations

import contextlib
import queue
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from synbench import provenance
from synbench.analysis.synergy_analysis import SYNERGY_METRICS
from synbench.config.suite import Suite
from synbench.execution.cell_group import CellGroup, group_jobs, item_messages, run_item
from synbench.execution.cell_runner import CellJob, CellOutcome, cell_messages, run_cell
from synbench.execution.cells import variability_setting
from synbench.execution.executors import AUTO, AttemptLost
from synbench.execution.recorder import CellState, Progress, RecorderSet, RunRecorder
from synbench.planning.plan import Plan
from synbench.planning.resources import Resources, algorithm_threads, decide_resources
from synbench.planning.run import plan_run
from synbench.plugins import Plugins, create_plugin_manager
from synbench.store import StoreWriter, check_output_dir, exclusive_run
from synbench.tensorboard_log import TensorBoardLog

__all__ = [
    "KEEP_MODELS",
    "CellState",
    "Plan",
    "Progress",
    "RunPlan",
    "algorithm_threads",
    "execute",
    "execute_together",
    "plan_run",
    "run_suite",
    "selected_metrics",
]

RunPlan = Plan
"""The name :class:`synbench.planning.Plan` had before :mod:`synbench.planning` (kept for callers)."""

KEEP_MODELS = ("all", "last", "none")
"""Values of ``training.keep_models`` and ``synbench run --keep-models``."""


def execute(
    plan: Plan,
    *,
    workers: int | str = 1,
    executor: str = "local",
    plugins: Plugins | None = None,
    on_progress: Callable[[Progress], None] | None = None,
    save_models: bool = True,
    threads: int | None = None,
    keep_models: str | None = None,
    resources: Resources | None = None,
    log_dir: Path | None = None,
) -> list[CellOutcome]:
    """Run the plan's cells and return their outcomes (a failed cell never stops the others).

    Args:
        plan: from :func:`synbench.planning.plan_run` or :func:`synbench.planning.plan_evaluation`.
        workers: cells run at once, or ``"auto"``: min(cores, cells to run) (the CLI's default); see
            :func:`synbench.execution.executors.worker_plan`. Ignored when ``resources`` is given.
        executor: the registered executor to use.
        plugins: the loaded plugins; workers rebuild exactly this set from ``plugins.selection``.
        on_progress: called about once per second with a :class:`Progress`.
        save_models: ``False``: no model files at all (as ``keep_models="none"``).
        threads: torch/JAX threads of every cell; ``None`` (the default): each algorithm's preferred
            count, capped at the cores per busy worker (:func:`synbench.execution.executors.cell_threads`).
            Ignored when ``resources`` is given.
        keep_models: ``"all"``, ``"last"`` or ``"none"`` for every cell; ``None``: each cell's
            ``training.keep_models`` from the suite.
        resources: the workers and threads decided for the plan
            (:func:`synbench.planning.decide_resources`, as the CLI prints them); default: decided here
            from ``workers`` and ``threads`` by the same rule.
        log_dir: write TensorBoard event files there, one run per cell
            (:mod:`synbench.tensorboard_log`); ``None``: none.

    Raises:
        ValueError: an invalid ``workers``, ``threads`` or ``keep_models``.
    """
    if keep_models is not None and keep_models not in KEEP_MODELS:
        raise ValueError(f"keep_models must be one of {', '.join(KEEP_MODELS)} (got {keep_models!r})")
    plugins = plugins or create_plugin_manager()
    if resources is None:
        resources = decide_resources(plan.to_run, plugins, workers, threads)
    runner = plugins.executors.get(executor)
    check_output_dir(plan.out)  # a file, under a file, read-only: refused before anything is written
    if log_dir is not None:
        check_output_dir(Path(log_dir), "--log-dir")
    session = _session(runner) if plan.to_run else contextlib.nullcontext()
    with session, exclusive_run(plan.out):  # an unreachable cluster is refused before anything is written
        log = None if log_dir is None else TensorBoardLog(Path(log_dir))
        try:
            return _execute(
                plan,
                resources.workers,
                resources.threads,
                runner,
                plugins,
                on_progress,
                save_models,
                keep_models,
                log,
            )
        finally:
            if log is not None:
                log.close()


def _session(executor: Any) -> contextlib.AbstractContextManager:
    """The executor's ``session()`` (connect before anything is written), where it has one."""
    session = getattr(executor, "session", None)
    return session() if callable(session) else contextlib.nullcontext()


_TRANSPORT_END = object()


def _execute(
    plan: Plan,
    workers: int,
    threads: dict[str, int],
    executor: Any,
    plugins: Plugins,
    on_progress: Callable[[Progress], None] | None,
    save_models: bool,
    keep: str | None,
    log: TensorBoardLog | None = None,
) -> list[CellOutcome]:
    writer = StoreWriter.open(plan.out)
    try:
        jobs = _start(writer, plan, plugins, threads, save_models, keep, log is not None)
        recorder = RunRecorder(writer, plan.to_run, log=log)
        return _record(recorder, executor, jobs, workers, on_progress)
    finally:
        writer.close()


def _start(
    writer: StoreWriter,
    plan: Plan,
    plugins: Plugins,
    threads: dict[str, int],
    save_models: bool,
    keep: str | None,
    log_training: bool,
) -> list[CellJob]:
    """Record the plan's run in its store; the jobs of its cells to run."""
    metric_names = selected_metrics(plan.suite, plugins)
    writer.start_run(
        {**plan.suite.model_dump(mode="json"), "cells": [c.id for c in plan.cells]},
        {
            **provenance.collect(plugins.versions()),
            "metric_variant": plan.suite.evaluation.variant,
            "evaluation_variability": variability_setting(plan.suite.evaluation).as_dict(),
            **_own_variability(plan),
            **plan.provenance,
        },
        [c.as_dict() for c in plan.cells],
        plugins.metric_table(metric_names).as_dict(),
    )  # StoreError (one line) on a full disk or a store that turned read-only
    return [
        CellJob(
            c,
            metric_names,
            threads[c.algorithm],
            save_models,
            plugins.selection,
            keep or c.keep_models,
            log_training=log_training,
        )
        for c in plan.to_run
    ]


def execute_together(
    plans: Sequence[Plan],
    resources: Sequence[Resources],
    *,
    workers: int | str = AUTO,
    executor: str = "local",
    plugins: Plugins | None = None,
    on_progress: Callable[[Progress], None] | None = None,
) -> list[list[CellOutcome]]:
    """Run several plans' cells at once, the cells of one source together; each plan's outcomes.

    ``synbench robustness``: a plan per protocol, each into its own results directory. The plans' cells
    that evaluate the same model files (or controller) with the same threads run in one worker
    (:class:`synbench.execution.cell_group.CellGroup`: each model read once, alike rollouts collected once),
    and every message is written into its own plan's store by this process, so each store ends exactly as
    :func:`execute` of its plan alone would leave it (apart from timings).

    Args:
        plans: the plans, each with its own ``out`` (no cell in two of them).
        resources: each plan's threads (:func:`synbench.planning.decide_resources` of the plan alone,
            as :func:`execute` would use them); their workers are not used.
        workers: groups run at once, or ``"auto"``: min(cores, groups).
        executor: the registered executor to use.
        plugins: the loaded plugins; workers rebuild exactly this set from ``plugins.selection``.
        on_progress: called about once per second with a :class:`Progress` of every plan's cells.

    Raises:
        ValueError: an invalid ``workers``, or a cell in two plans.
    """
    plugins = plugins or create_plugin_manager()
    runner = plugins.executors.get(executor)
    for plan in plans:
        check_output_dir(plan.out)
    to_run = any(plan.to_run for plan in plans)
    with contextlib.ExitStack() as stack:
        if to_run:
            stack.enter_context(_session(runner))
        for plan in plans:
            stack.enter_context(exclusive_run(plan.out))
        writers = [stack.enter_context(contextlib.closing(StoreWriter.open(p.out))) for p in plans]
        jobs, recorders = [], []
        for writer, plan, chosen in zip(writers, plans, resources, strict=True):
            jobs += _start(writer, plan, plugins, chosen.threads, True, None, False)
            recorders.append(RunRecorder(writer, plan.to_run))
        recorder = RecorderSet(recorders)
        groups = group_jobs(jobs)
        count = decide_resources([g.jobs[0].cell for g in groups], plugins, workers).workers
        _record(recorder, runner, groups, count, on_progress, (run_item, item_messages))
        return recorder.by_run


def _own_variability(plan: Plan) -> dict[str, Any]:
    """The provenance entry of the configurations whose own variability differs from the suite's.

    ``{"evaluation_variability_by_agent": {table label: variability}}`` for the entries that set their own
    (``[[agents]] evaluation``, a profile's ``agents_evaluation``); ``{}`` if none does.
    """
    suite_wide = variability_setting(plan.suite.evaluation).as_dict()
    own = {
        c.agent_label: c.settings.variability.as_dict()
        for c in plan.cells
        if c.settings.variability.as_dict() != suite_wide
    }
    return {"evaluation_variability_by_agent": own} if own else {}


def _record(
    recorder: RunRecorder | RecorderSet,
    executor: Any,
    jobs: Sequence[Any],
    workers: int,
    on_progress: Callable[[Progress], None] | None,
    functions: tuple[Callable[..., Any], Callable[..., Any]] = (run_cell, cell_messages),
) -> list[CellOutcome]:
    """Run the jobs on a transport thread; write every message here, in the calling thread, as it comes.

    ``functions``: what a worker runs on each job, streaming (``function(job, emit)``) and all at once
    (``function(job)`` → messages).
    """
    inbox: queue.Queue = queue.Queue()
    failure: list[BaseException] = []
    stopping = threading.Event()

    def deliver(message: Any) -> None:
        if stopping.is_set():  # the writer failed: end the transport at its next message
            raise _Stopped
        inbox.put(message)

    def transport() -> None:
        try:
            _transport(executor, jobs, workers, deliver, functions)
        except _Stopped:
            pass
        except BaseException as exc:  # the executor itself failed: re-raised in the calling thread
            failure.append(exc)
        finally:
            inbox.put(_TRANSPORT_END)

    thread = threading.Thread(target=transport, daemon=True, name="synbench-cells")
    started = last_shown = time.perf_counter()
    thread.start()
    try:
        for message in _messages(inbox):
            if message is not None:
                _apply(recorder, message)
            now = time.perf_counter()
            if on_progress is not None and now - last_shown >= 1.0:
                last_shown = now
                on_progress(recorder.progress(now - started))
    except BaseException:
        stopping.set()
        raise
    thread.join()
    if failure:
        raise failure[0]
    outcomes = recorder.finish()
    if on_progress is not None:
        on_progress(recorder.progress(time.perf_counter() - started))
    return outcomes


class _Stopped(BaseException):
    """Raised into the transport when the writer has failed (a BaseException: cells do not catch it)."""


def _messages(inbox: queue.Queue) -> Iterator[Any]:
    """The inbox's messages until the transport ends, and ``None`` at least once a second in between."""
    while True:
        try:
            message = inbox.get(timeout=1.0)
        except queue.Empty:
            yield None
            continue
        if message is _TRANSPORT_END:
            return
        yield message


def _apply(recorder: RunRecorder | RecorderSet, message: Any) -> None:
    if isinstance(message, AttemptLost):
        item = message.item
        for cell_id in item.cell_ids if isinstance(item, CellGroup) else (item.cell.id,):
            recorder.lost(cell_id, message.reason, message.retrying)
    else:
        recorder.record(message)


def _transport(
    executor: Any,
    jobs: Sequence[Any],
    workers: int,
    deliver: Callable[[Any], None],
    functions: tuple[Callable[..., Any], Callable[..., Any]] = (run_cell, cell_messages),
) -> None:
    """Run every job on ``executor``: messages streamed where it can (``stream``), else per cell (``map``)."""
    streaming, at_once = functions
    stream = getattr(executor, "stream", None)
    if callable(stream):
        stream(streaming, list(jobs), workers, deliver)
        return
    for messages in executor.map(at_once, list(jobs), workers):
        for message in messages:
            deliver(message)


def selected_metrics(suite: Suite, plugins: Plugins) -> tuple[str, ...]:
    """The per-checkpoint metrics a run computes, in registration (= column) order.

    The synergy metrics always; of the others, the suite's ``metrics`` list, or every registered one.
    """
    always = {m.name for m in SYNERGY_METRICS}
    chosen = set(suite.metrics) | always if suite.metrics else None
    return tuple(
        m.name for m in plugins.metrics.in_registration_order() if chosen is None or m.name in chosen
    )


def run_suite(suite_path: Path, **options: object) -> tuple[Plan, list[CellOutcome]]:
    """Plan and execute a suite in one call (keyword options of :func:`plan_run` and :func:`execute`)."""
    plan_keys = {"profile", "algorithms", "seeds", "out", "force", "only"}
    plan = plan_run(suite_path, **{k: v for k, v in options.items() if k in plan_keys})  # type: ignore[arg-type]
    outcomes = execute(plan, **{k: v for k, v in options.items() if k not in plan_keys})  # type: ignore[arg-type]
    return plan, outcomes
