"""The cells of one source evaluated together: the robustness grid's protocols of one kept cell.

``synbench robustness`` re-evaluates a store's kept models under several evaluation protocols, each
protocol's cell a cell of its own (its own id, settings and results directory). The cells of one source
(the same model files or controller, agent configuration, algorithm, seed and threads: :func:`group_key`)
differ only in their ``[evaluation]`` settings, so a :class:`CellGroup` runs them in one worker:

- each model file is read once per checkpoint (its SHA-256 checked once) and copied for each further
  rollout configuration (``copy.deepcopy`` before any copy acts; a policy that cannot be copied is loaded
  again), so each configuration's rollouts start from the policy a cell of its own would have loaded; a
  controller (no model file) is "trained" once per rollout configuration, as each of its cells would be;
- cells whose collectors are configured alike (rollouts, steps, seed, variability, lockstep: protocols
  that differ only in ``align``) share one collection, each cell getting its own copy of the rollouts;
- each cell's analysis, metrics, synergy set and messages are its own, from its own rollouts
  (:meth:`synbench.execution.cell_runner.CellRunner.on_checkpoint`), so every number is the one that cell's
  own evaluation stores.

No policy call spans two rollout configurations: a network's batched forward pass rounds differently from
single-row calls (measured for SB3 SAC: up to 7e-7 in the actions), and every number must be the one a
protocol's own evaluation stores. A cell of the group that fails (a metric's error, a variability its
policy refuses) fails alone, with the message it would have had on its own; the others go on.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import os
import socket
import tempfile
import time
import traceback
import uuid
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from synbench.api import Policy
from synbench.errors import SynbenchError
from synbench.execution.cell_messages import CellFailed, CellMessage, CellStarted
from synbench.execution.cell_runner import CellJob, CellRunner, Collected, Emit, run_cell
from synbench.execution.collector import RolloutCollector


@dataclass(frozen=True)
class CellGroup:
    """Cells of one source (equal :func:`group_key`) evaluated in one worker; see the module docstring.

    Attributes:
        jobs: one job per cell, in the order their messages begin.
    """

    jobs: tuple[CellJob, ...]

    @property
    def num_threads(self) -> int:
        """CPU threads the group's cells use (equal for every cell of a group; what Ray reserves)."""
        return max(job.num_threads for job in self.jobs)

    @property
    def cell_ids(self) -> tuple[str, ...]:
        """The group's cells."""
        return tuple(job.cell.id for job in self.jobs)


def group_key(job: CellJob) -> str | None:
    """What the cells of one group share: all but their evaluation settings; ``None``: a cell that trains.

    Only cells of ``synbench evaluate`` (model files, or a controller) are grouped: a cell that trains
    runs on its own.
    """
    cell = job.cell
    if cell.evaluated is None:
        return None
    shared = [
        cell.agent,
        cell.agent_label,
        cell.agent_params,
        cell.algorithm,
        cell.hyperparameters,
        cell.seed,
        list(cell.schedule.checkpoints),
        cell.device,
        cell.evaluated,
        job.num_threads,
        job.save_models,
        job.keep_models,
        job.log_training,
        job.metric_names,
        dataclasses.asdict(job.plugins),
    ]
    return json.dumps(shared, sort_keys=True, default=str)


def group_jobs(jobs: list[CellJob]) -> list[CellGroup]:
    """The jobs grouped by :func:`group_key`, each group where its first job was (a training cell alone)."""
    groups: dict[Any, list[CellJob]] = {}
    for index, job in enumerate(jobs):
        key = group_key(job)
        groups.setdefault(index if key is None else key, []).append(job)
    return [CellGroup(tuple(members)) for members in groups.values()]


def run_cell_group(group: CellGroup, emit: Emit) -> None:
    """Entry point of a worker: run every cell of ``group``, handing each of their messages to ``emit``.

    A group of one cell is :func:`synbench.execution.cell_runner.run_cell`. Otherwise each cell emits what
    ``run_cell`` would (:class:`CellStarted` first, all of them at once here, then its checkpoints, then
    its end); never raises for a failed cell.
    """
    if len(group.jobs) == 1:
        run_cell(group.jobs[0], emit)
        return
    started = time.perf_counter()
    attempts = {job.cell.id: uuid.uuid4().hex for job in group.jobs}
    host, pid = socket.gethostname(), os.getpid()
    for job in group.jobs:
        emit(CellStarted(job.cell.id, attempts[job.cell.id], host, pid))
    run = _GroupRun(group, attempts, emit, started)
    try:
        with tempfile.TemporaryDirectory(prefix="synbench-cells-") as scratch:
            run.run(Path(scratch))
    except Exception as exc:  # the plugins would not load, or the scratch directory failed
        run.fail(run.open_cells(), exc)


def cell_group_messages(group: CellGroup) -> list[CellMessage]:
    """Run a group and return all its cells' messages at once (for an executor that has only ``map``)."""
    messages: list[CellMessage] = []
    run_cell_group(group, messages.append)
    return messages


def run_item(item: CellJob | CellGroup, emit: Emit) -> None:
    """:func:`run_cell_group` of a group, :func:`~synbench.execution.cell_runner.run_cell` of a single job."""
    if isinstance(item, CellGroup):
        run_cell_group(item, emit)
    else:
        run_cell(item, emit)


def item_messages(item: CellJob | CellGroup) -> list[CellMessage]:
    """:func:`run_item`'s messages, all at once."""
    messages: list[CellMessage] = []
    run_item(item, messages.append)
    return messages


def collector_key(collector: RolloutCollector) -> tuple[Any, ...]:
    """What decides a collector's rollouts of a given policy: collectors with equal keys collect alike."""
    variability = dataclasses.astuple(collector.variability)
    return (
        collector.rollouts,
        collector.steps,
        collector.seed,
        collector.dt,
        collector.batched,
        collector.unavailable,
        collector.required,
        variability,
    )


_NO_ENV = object()
"""Stands in for an env where a collector is made only to read its configuration."""


@dataclass
class _Configuration:
    """The cells of a group whose rollouts are alike: one collector for them all."""

    collector: RolloutCollector
    runners: list[CellRunner]


class _GroupRun:
    """One run of a group's cells (``run_cell_group``): their runners, and which of them are still open."""

    def __init__(self, group: CellGroup, attempts: Mapping[str, str], emit: Emit, started: float) -> None:
        self.group, self.attempts, self.emit, self.started = group, attempts, emit, started
        self.runners: dict[str, CellRunner] = {}
        self.closed: set[str] = set()
        self.overhead: dict[str, float] = {}
        """Cell id → its share of the seconds spent outside its checkpoints' evaluation (model files)."""

    def open_cells(self) -> list[str]:
        return [cell_id for cell_id in self.group.cell_ids if cell_id not in self.closed]

    def fail(self, cell_ids: list[str], exc: BaseException) -> None:
        """Each cell of ``cell_ids`` still open fails with ``exc``, as ``run_cell`` would report it."""
        text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        detail = text if isinstance(exc, SynbenchError) else traceback.format_exc()
        for cell_id in cell_ids:
            if cell_id not in self.closed:
                self.closed.add(cell_id)
                seconds = time.perf_counter() - self.started
                self.emit(CellFailed(cell_id, self.attempts[cell_id], detail, seconds))

    def guarded(self, cell_ids: list[str], action: Callable[[], Any]) -> Any:
        """``action()``; if it raises, the open cells of ``cell_ids`` fail with its error (and ``None``)."""
        try:
            return action()
        except Exception as exc:
            self.fail(cell_ids, exc)
            return None

    def live(self, runners: list[CellRunner]) -> list[CellRunner]:
        return [r for r in runners if r.job.cell.id not in self.closed]

    def run(self, scratch: Path) -> None:
        """Evaluate every checkpoint of the group's cells, then end each open cell."""
        plugins = self.group.jobs[0].plugins.load()
        for index, job in enumerate(self.group.jobs):
            cell_id, where = job.cell.id, scratch / str(index)
            attempt = self.attempts[cell_id]
            runner = self.guarded(
                [cell_id], lambda j=job, a=attempt, w=where: CellRunner(j, plugins, a, w, self.emit)
            )
            if runner is not None:
                self.runners[cell_id] = runner
                self.overhead[cell_id] = 0.0
        configurations = self.configurations()
        try:
            first = self.group.jobs[0].cell
            if first.evaluated is not None and not first.evaluated.get("controller"):
                for checkpoint in first.evaluated["checkpoints"]:
                    self.model_checkpoint(checkpoint, configurations)
            else:
                for configuration in configurations:
                    self.controller(configuration)
        finally:
            for configuration in configurations:
                configuration.collector.close()
                configuration.collector.env.close()
        for cell_id, runner in self.runners.items():
            if cell_id not in self.closed:
                seconds = runner.eval_seconds + self.overhead[cell_id]
                finished = self.guarded([cell_id], lambda r=runner, s=seconds: r.finished(s))
                if finished is not None:
                    self.closed.add(cell_id)
                    self.emit(dataclasses.replace(finished, seconds=seconds))

    def configurations(self) -> list[_Configuration]:
        """The open cells by rollout configuration (:func:`collector_key`), in the order of the group."""
        found: dict[tuple[Any, ...], _Configuration] = {}
        for cell_id, runner in self.runners.items():
            key = collector_key(runner.make_collector(env=_NO_ENV))  # its settings only: no env is built
            if key in found:
                found[key].runners.append(runner)
                continue
            collector = self.guarded([cell_id], runner.make_collector)
            if collector is not None:
                found[key] = _Configuration(collector, [runner])
        return list(found.values())

    def model_checkpoint(self, checkpoint: Mapping[str, Any], configurations: list[_Configuration]) -> None:
        """One model file read once; its copies' rollouts (a set per configuration); every cell's metrics."""
        active = [c for c in configurations if self.live(c.runners)]
        if not active:
            return
        cell_ids = [r.job.cell.id for c in active for r in self.live(c.runners)]
        loader = self.live(active[0].runners)[0]
        started = time.perf_counter()
        policy = self.guarded(cell_ids, lambda: loader.load_model_file(checkpoint))
        if policy is None:
            return
        policies = self.guarded(cell_ids, lambda: _copies(policy, len(active), checkpoint, loader))
        if policies is None:
            return
        share = (time.perf_counter() - started) / len(cell_ids)
        for cell_id in cell_ids:
            self.overhead[cell_id] += share
        for configuration, copied in zip(active, policies, strict=True):
            self.evaluate(int(checkpoint["step"]), copied, configuration)

    def controller(self, configuration: _Configuration) -> None:
        """A controller's "training" (no model file) once for the configuration, each checkpoint shared."""
        runners = self.live(configuration.runners)
        if not runners:
            return
        cell_ids = [r.job.cell.id for r in runners]
        context = runners[0].train_context(lambda step, policy: self.evaluate(step, policy, configuration))
        self.guarded(cell_ids, lambda: runners[0].algorithm.train(context))

    def evaluate(self, step: int, policy: Policy, configuration: _Configuration) -> None:
        """Collect the configuration's rollouts of ``policy`` once; each open cell evaluates its own copy."""
        runners = self.live(configuration.runners)
        if not runners:
            return
        cell_ids = [r.job.cell.id for r in runners]
        started = time.perf_counter()
        batch = self.guarded(cell_ids, lambda: configuration.collector.collect(policy))
        if batch is None:
            return
        seconds = (time.perf_counter() - started) / len(runners)
        batches = [batch] + [copy.deepcopy(batch) for _ in runners[1:]]  # before any cell reads one
        for runner, own in zip(runners, batches, strict=True):
            collected = Collected(own, seconds)
            self.guarded([runner.job.cell.id], lambda r=runner, c=collected: r.on_checkpoint(step, policy, c))


def _copies(policy: Policy, count: int, checkpoint: Mapping[str, Any], loader: CellRunner) -> list[Policy]:
    """``policy`` and ``count`` − 1 copies of it, all made before any acts (loaded again if not copyable)."""
    copies = [policy]
    for _ in range(count - 1):
        try:
            copies.append(copy.deepcopy(policy))
        except Exception:  # a policy holding something that cannot be copied: read the file again
            copies.append(loader.load_model_file(checkpoint))
    return copies
