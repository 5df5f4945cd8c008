"""One cell: train → checkpoints → rollouts → metrics → messages to the driver.

The cell runner imports only the core and reaches agents, algorithms and metrics through the plugin
registries, which a worker rebuilds from the job's :class:`~synbench.plugins.PluginSelection`. It never
opens the results store: everything a cell produces leaves it as :mod:`synbench.execution.cell_messages`,
handed to the ``emit`` callback as soon as it exists (the executor carries them to the driver, which writes
them). A worker needs no access to ``--out``; its scratch files live in a temporary directory of its own
machine, removed when the cell ends.

A cell of ``synbench evaluate`` (``Cell.evaluated``) does not train: its checkpoints are model files,
loaded one after another by the algorithm's ``load_policy`` and evaluated by the same
:meth:`CellRunner.on_checkpoint` (an algorithm that does not train, a controller, is run as ``run`` runs it).
"""

from __future__ import annotations

import dataclasses
import os
import socket
import tempfile
import time
import traceback
import uuid
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from synbench.analysis.checkpoint_context import CheckpointContext, measure
from synbench.analysis.synergy_extraction import SYNERGY_COUNTS, synergy_file_bytes
from synbench.api import Policy, TrainContext
from synbench.errors import SynbenchError
from synbench.execution.cell import Cell
from synbench.execution.cell_messages import (
    CellFailed,
    CellFinished,
    CellMessage,
    CellStarted,
    CheckpointDone,
)
from synbench.execution.collector import RolloutCollector
from synbench.metric_table import run_level_values
from synbench.plugins import Plugins, PluginSelection
from synbench.rollout import RolloutBatch
from synbench.store import CheckpointRecord, cell_file
from synbench.training_log import TrainingLog

SYNERGY_COUNT_NAMES = frozenset(metric.name for metric in SYNERGY_COUNTS)
"""A run that computes a synergy count also stores the checkpoint's synergy set (``synergies/<step>.npz``)."""

Emit = Callable[[CellMessage], None]
"""Where a cell's messages go (in a worker: the executor's channel back to the driver)."""


@dataclass(frozen=True)
class CellJob:
    """What a (possibly remote) worker needs to run one cell — nothing of the driver's file system.

    Attributes:
        cell: the resolved cell.
        metric_names: the per-checkpoint metrics to compute, in metric-table order.
        num_threads: CPU threads the algorithm may use.
        save_models: ``False``: no model files at all, whatever ``keep_models`` says.
        plugins: the plugin selection the worker rebuilds (the same set the run was planned with).
        keep_models: which checkpoints' model files are stored: ``"all"``, ``"last"`` (only the final
            checkpoint of the cell's schedule, decided when ``on_checkpoint`` is called, the only time a
            policy may be saved) or ``"none"``.
        log_training: gather the training's scalars (:mod:`synbench.training_log`) and send them with
            each checkpoint (``synbench run --tensorboard``); off, the training env is left untouched.
    """

    cell: Cell
    metric_names: tuple[str, ...]
    num_threads: int
    save_models: bool = True
    plugins: PluginSelection = field(default_factory=PluginSelection)
    keep_models: str = "all"
    log_training: bool = False

    def keeps_model(self, step: int) -> bool:
        """Whether the checkpoint at ``step`` env steps stores its model file."""
        if not self.save_models or self.keep_models == "none":
            return False
        return self.keep_models == "all" or step == self.cell.schedule.checkpoints[-1]


@dataclass(frozen=True)
class Collected:
    """One checkpoint's rollouts, collected for a cell by someone else (:mod:`synbench.execution.cell_group`).

    Attributes:
        batch: the rollouts (this cell's own copy: its metrics may read it as they like).
        seconds: this cell's share of the collection's wall time (counted in its ``eval_seconds``).
    """

    batch: RolloutBatch
    seconds: float = 0.0


@dataclass(frozen=True)
class CellOutcome:
    """The result of running one cell; ``error`` is the message of a user error, or the traceback of a bug."""

    cell_id: str
    status: str
    error: str | None = None
    seconds: float = 0.0


def run_cell(job: CellJob, emit: Emit) -> None:
    """Entry point of a worker: run one cell, handing each of its messages to ``emit``.

    Emits :class:`CellStarted`, one :class:`CheckpointDone` per checkpoint, then :class:`CellFinished`
    or, for a cell that failed, :class:`CellFailed`; never raises for a failed cell (an exception of
    ``emit`` itself, or an interrupt, propagates).
    """
    attempt = uuid.uuid4().hex
    started = time.perf_counter()
    emit(CellStarted(job.cell.id, attempt, socket.gethostname(), os.getpid()))
    try:
        with tempfile.TemporaryDirectory(prefix="synbench-cell-") as scratch:
            finished = CellRunner(job, job.plugins.load(), attempt, Path(scratch), emit).run()
    except Exception as exc:
        text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        detail = text if isinstance(exc, SynbenchError) else traceback.format_exc()
        emit(CellFailed(job.cell.id, attempt, detail, time.perf_counter() - started))
        return
    emit(dataclasses.replace(finished, seconds=time.perf_counter() - started))


def cell_messages(job: CellJob) -> list[CellMessage]:
    """Run one cell and return all its messages at once (for an executor that has only ``map``)."""
    messages: list[CellMessage] = []
    run_cell(job, messages.append)
    return messages


class CellRunner:
    """Trains one cell and evaluates every checkpoint, emitting each one.

    Args:
        job: the cell and how to run it.
        plugins: the loaded plugins.
        attempt: the token of this attempt (in every message).
        scratch: a private temporary directory (the algorithm's ``workdir`` and the files being sent).
        emit: where the checkpoints go.
    """

    def __init__(self, job: CellJob, plugins: Plugins, attempt: str, scratch: Path, emit: Emit) -> None:
        self.job, self.plugins, self.attempt, self.scratch, self.emit = job, plugins, attempt, scratch, emit
        cell = job.cell
        self.agent = plugins.agents.get(cell.agent)
        self.algorithm = plugins.algorithms.get(cell.algorithm)
        self.info = self.agent.info(cell.agent_params)
        self.settings = cell.settings
        self.metric_table = plugins.metric_table(job.metric_names)
        self.metrics = [plugins.metrics.get(d.name) for d in self.metric_table.checkpoint]
        self.eval_seconds = 0.0
        self.steps_seen: list[int] = []
        self.records: list[CheckpointRecord] = []
        self.training_log = TrainingLog() if job.log_training else None
        self.trained_since: float | None = None
        """When training last resumed (its start, or the end of the previous checkpoint's evaluation)."""

    def run(self) -> CellFinished:
        """Train, evaluating at each checkpoint; return the run-level metrics (``seconds`` left 0)."""
        cell: Cell = self.job.cell
        self.collector = self.make_collector()
        started = time.perf_counter()
        self.trained_since = None if cell.evaluated is not None else started
        try:
            if cell.evaluated is not None and not cell.evaluated.get("controller"):
                self.evaluate_model_files(cell.evaluated["checkpoints"])
            else:
                self.algorithm.train(self.train_context(self.on_checkpoint))
        finally:
            self.collector.close()
            self.collector.env.close()
        return self.finished(time.perf_counter() - started)

    def train_context(self, on_checkpoint: Callable[[int, Policy], None]) -> TrainContext:
        """The algorithm's :class:`TrainContext` of this cell, calling back ``on_checkpoint``."""
        cell = self.job.cell
        workdir = self.scratch / "work"
        workdir.mkdir(parents=True, exist_ok=True)

        def make_env():  # a training env (unseeded)
            return self.agent.make_env(cell.agent_params)

        log = self.training_log
        return TrainContext(
            make_env=make_env if log is None else log.counting(make_env),
            agent=self.info,
            total_steps=cell.schedule.total_steps,
            checkpoints=cell.schedule.checkpoints,
            seed=cell.seed,
            hyperparameters=dict(cell.hyperparameters),
            workdir=workdir,
            num_threads=self.job.num_threads,
            on_checkpoint=on_checkpoint,
            device=cell.device,
            **({} if log is None else {"log_scalar": log.log_scalar, "logging": True}),
        )

    def finished(self, total: float) -> CellFinished:
        """The cell's end after ``total`` seconds of training and evaluation: its run-level metrics.

        Raises:
            SynbenchError: the algorithm called back at other steps than the schedule's.
        """
        cell = self.job.cell
        if self.steps_seen != list(cell.schedule.checkpoints):
            raise SynbenchError(
                f"algorithm '{cell.algorithm}' called back at env steps {self.steps_seen}, but the "
                f"schedule asked for {list(cell.schedule.checkpoints)}"
            )
        finals = run_level_values(self.metric_table, self.records, self.settings.exclude_flagged)
        rest = () if self.training_log is None else self.training_log.take()
        return CellFinished(
            cell.id, self.attempt, finals, total - self.eval_seconds, self.eval_seconds, 0.0, rest
        )

    def make_collector(self, env: Any = None) -> RolloutCollector:
        """The cell's rollout collector, on ``env`` or a new evaluation env (the caller closes both)."""
        cell = self.job.cell
        return RolloutCollector(
            self.agent.make_env(cell.agent_params) if env is None else env,
            self.settings.rollouts,
            self.settings.steps,
            self.settings.seed + 1000 * cell.seed,
            self.info.dt,
            make_env=lambda: self.agent.make_env(cell.agent_params),
            batched=self.settings.batched_rollouts,
            unavailable=self.info.unavailable_signals,
            variability=self.settings.variability,
        )

    def evaluate_model_files(self, checkpoints: list[dict]) -> None:
        """Load each model file (``{step, path, sha256}``, training order) and evaluate it as a checkpoint.

        Raises:
            SynbenchError: a file whose bytes changed since it was planned (its SHA-256), or that its
                algorithm cannot load.
        """
        for checkpoint in checkpoints:
            self.on_checkpoint(int(checkpoint["step"]), self.load_model_file(checkpoint))

    def load_model_file(self, checkpoint: Mapping[str, Any]) -> Policy:
        """The policy of one planned model file (``{step, path, sha256}``), its SHA-256 checked first.

        Raises:
            SynbenchError: a file whose bytes changed since it was planned, or that its algorithm cannot
                load.
        """
        from synbench.model_files import load_checked, sha256_of

        cell = self.job.cell
        path = Path(checkpoint["path"])
        if sha256_of(path) != checkpoint["sha256"]:
            raise SynbenchError(
                f"{path}: the file changed after synbench evaluate planned this cell (its SHA-256 "
                "differs); re-run synbench evaluate to plan it again"
            )
        env = self.agent.make_env(cell.agent_params)
        try:
            hyperparameters, threads = cell.hyperparameters, self.job.num_threads
            return load_checked(self.algorithm, path, self.info, env, hyperparameters, threads)
        finally:
            env.close()

    def on_checkpoint(self, step: int, policy: Policy, collected: Collected | None = None) -> None:
        """Collect rollouts, compute every metric and emit the checkpoint with its files.

        ``collected``: this checkpoint's rollouts, collected already (by a collector configured as this
        cell's, from a policy equal to ``policy``: :mod:`synbench.execution.cell_group`), in place of
        collecting them. The checkpoint's ``train_seconds`` is the wall time from the end of the previous
        checkpoint's evaluation (or the start of training) to this call; ``None`` for model files evaluated by
        ``synbench evaluate``, which trained elsewhere.
        """
        started = time.perf_counter()
        train_seconds = None if self.trained_since is None else started - self.trained_since
        self.steps_seen.append(int(step))
        if collected is None:
            batch, shared_seconds = self.collector.collect(policy), 0.0
        else:
            batch, shared_seconds = collected.batch, collected.seconds
        context = CheckpointContext(batch, self.info, self.settings, int(step))
        analysis = context.analysis
        values = {metric.name: measure(metric, context) for metric in self.metrics}
        cell_id = self.job.cell.id
        rollout_file = cell_file(cell_id, "rollouts", f"{int(step)}.npz")
        files = {rollout_file: batch.to_bytes()}
        if any(metric.name in SYNERGY_COUNT_NAMES for metric in self.metrics):
            stored = synergy_file_bytes(context)  # the set its count metrics already extracted
            if stored is not None:
                files[cell_file(cell_id, "synergies", f"{int(step)}.npz")] = stored
        model_file = None
        if self.job.keeps_model(step):
            (self.scratch / "models").mkdir(exist_ok=True)
            saved = policy.save(self.scratch / "models" / f"{int(step)}")
            if saved:
                model_file = cell_file(cell_id, "models", Path(saved).name)
                files[model_file] = Path(saved).read_bytes()
                Path(saved).unlink()
        elapsed = time.perf_counter() - started + shared_seconds
        self.eval_seconds += elapsed
        record = CheckpointRecord(
            step=int(step),
            window=analysis.window,
            flagged=analysis.flag_reason is not None,
            flag_reason=analysis.flag_reason,
            metrics=values,
            curves=analysis.curves,
            rollout_file=rollout_file,
            model_file=model_file,
            eval_seconds=elapsed,
            train_seconds=train_seconds,
        ).as_stored()
        self.records.append(record)
        training = () if self.training_log is None else self.training_log.take()
        self.emit(CheckpointDone(cell_id, self.attempt, record, files, training))
        if self.trained_since is not None:
            self.trained_since = time.perf_counter()
