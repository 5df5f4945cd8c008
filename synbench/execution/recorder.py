"""The driver's one writer: every cell's messages into the store, and the run's progress from them.

Executors carry the messages of :mod:`synbench.execution.cell_messages` from wherever cells run to the
``synbench run`` process; :class:`RunRecorder` writes them through :class:`synbench.store.StoreWriter`
and keeps what a progress display needs in memory, so nothing polls the database while a run goes on.

Rules that keep the store exact whatever the transport does:

- a :class:`CellStarted` discards what the cell had stored (an earlier, lost attempt) and makes its
  token the cell's current attempt; messages of any other attempt are dropped;
- a cell that ended in this run (done or failed) is never started again nor overwritten;
- a cell the executor gave up on (:class:`synbench.execution.executors.AttemptLost` without a retry), or never
  reported on, is marked failed with the reason.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from synbench.execution.cell import Cell
from synbench.execution.cell_messages import (
    CellFailed,
    CellFinished,
    CellMessage,
    CellStarted,
    CheckpointDone,
)
from synbench.execution.cell_runner import CellOutcome
from synbench.store import StoreWriter

NO_RESULT = "the executor ended without this cell's result; re-run the same command to retry it"


@dataclass(frozen=True)
class CellState:
    """One cell of a run as the driver last heard of it.

    Attributes:
        status: ``pending``, ``running``, ``done`` or ``failed`` (as the store records it).
        checkpoints: checkpoints stored so far; ``total_checkpoints`` those the cell will store.
        step: env steps of the latest stored checkpoint; ``total_steps`` the cell's budget.
        elapsed: seconds since the cell (its current attempt) started (its whole run once finished),
            ``None`` before it starts.
        attempts: how many times the cell started in this run (more than 1: a worker was lost).
        host: the machine its current attempt runs on.
    """

    status: str | None
    checkpoints: int
    total_checkpoints: int
    step: int
    total_steps: int
    elapsed: float | None = None
    attempts: int = 0
    host: str = ""

    @property
    def steps_per_second(self) -> float | None:
        """Env steps per second of wall time since the cell started (training and evaluation)."""
        if not self.elapsed or self.elapsed <= 0:
            return None
        return self.step / self.elapsed


@dataclass
class Progress:
    """What a progress display is told, about once per second.

    Attributes:
        done_checkpoints: checkpoints stored so far for the cells of this run that still had to run.
        total_checkpoints: checkpoints those cells will store.
        running: cell id → env steps of its latest stored checkpoint, for cells currently running.
        finished: outcomes of finished cells.
        elapsed: seconds since the run started.
        cells: cell id → :class:`CellState`, for every cell of this run that still had to run.
    """

    done_checkpoints: int
    total_checkpoints: int
    running: dict[str, int]
    finished: list[CellOutcome] = field(default_factory=list)
    elapsed: float = 0.0
    cells: dict[str, CellState] = field(default_factory=dict)

    @property
    def eta(self) -> float | None:
        """Seconds left, extrapolated from the checkpoints done so far (``None`` before the first)."""
        if self.done_checkpoints == 0:
            return None
        return self.elapsed * (self.total_checkpoints - self.done_checkpoints) / self.done_checkpoints


@dataclass
class _Tracked:
    cell: Cell
    status: str = "pending"
    attempt: str | None = None
    attempts: int = 0
    checkpoints: int = 0
    step: int = 0
    started: float | None = None
    host: str = ""


class RunRecorder:
    """Applies the messages of a run's cells to the store; the only code that writes during a run.

    Args:
        writer: the store's writer (a run already recorded with ``start_run``).
        cells: the cells this run executes.
        clock: monotonic seconds (for elapsed times).
        log: a :class:`synbench.tensorboard_log.TensorBoardLog` that gets every recorded checkpoint too
            (after the store has it), or ``None``.
    """

    def __init__(
        self, writer: StoreWriter, cells: list[Cell], clock=time.monotonic, log: Any | None = None
    ) -> None:
        self.writer, self.clock, self.log = writer, clock, log
        self.cells = {c.id: _Tracked(c) for c in cells}
        self.outcomes: list[CellOutcome] = []
        self.dropped = 0
        """Messages dropped: of a stale attempt, of a cell done already, or of a cell not in this run."""

    def record(self, message: CellMessage) -> None:
        """Write one message of a cell (or drop it, by the rules of the module docstring)."""
        tracked = self.cells.get(message.cell_id)
        if tracked is None or tracked.status in ("done", "failed"):
            self.dropped += 1
            return
        if isinstance(message, CellStarted):
            self.writer.begin_cell(tracked.cell.id)
            tracked.status, tracked.attempt, tracked.host = "running", message.attempt, message.host
            tracked.attempts += 1
            tracked.checkpoints, tracked.step, tracked.started = 0, 0, self.clock()
            if self.log is not None:
                self.log.start(tracked.cell)
            return
        if message.attempt != tracked.attempt or tracked.status != "running":
            self.dropped += 1
            return
        if isinstance(message, CheckpointDone):
            self.writer.add_checkpoint(tracked.cell.id, message.record, message.files)
            if self.log is not None:
                self.log.checkpoint(tracked.cell, message.record, message.training)
            tracked.checkpoints += 1
            tracked.step = message.record.step
        elif isinstance(message, CellFinished):
            self.writer.finish_cell(
                tracked.cell.id, message.run_metrics, message.train_seconds, message.eval_seconds
            )
            if self.log is not None and message.training:
                self.log.training(tracked.cell, message.training)
            self._end(tracked, "done", None, message.seconds)
        elif isinstance(message, CellFailed):
            self.writer.fail_cell(tracked.cell.id, message.error)
            self._end(tracked, "failed", message.error, message.seconds)

    def lost(self, cell_id: str, reason: str, retrying: bool) -> None:
        """The executor lost the cell's current attempt; unless it retries, the cell fails with ``reason``.

        A retried cell keeps its partial results until its next attempt starts (and discards them).
        """
        tracked = self.cells.get(cell_id)
        if tracked is None or tracked.status in ("done", "failed") or retrying:
            return
        self.writer.fail_cell(cell_id, reason)
        self._end(tracked, "failed", reason, self._elapsed(tracked) or 0.0)

    def finish(self) -> list[CellOutcome]:
        """After the executor returned: fail every cell it never finished; the outcomes, as they came."""
        for tracked in self.cells.values():
            if tracked.status not in ("done", "failed"):
                self.writer.fail_cell(tracked.cell.id, NO_RESULT)
                self._end(tracked, "failed", NO_RESULT, self._elapsed(tracked) or 0.0)
        return list(self.outcomes)

    def progress(self, elapsed: float) -> Progress:
        """The run's progress now (``elapsed``: seconds since it started)."""
        seconds = {o.cell_id: o.seconds for o in self.outcomes}
        states = {
            cid: CellState(
                t.status,
                t.checkpoints,
                len(t.cell.schedule.checkpoints),
                t.step,
                t.cell.schedule.total_steps,
                seconds.get(cid, self._elapsed(t)),
                t.attempts,
                t.host,
            )
            for cid, t in self.cells.items()
        }
        running = {cid: t.step for cid, t in self.cells.items() if t.status == "running"}
        total = sum(len(t.cell.schedule.checkpoints) for t in self.cells.values())
        done = sum(t.checkpoints for t in self.cells.values())
        return Progress(done, total, running, list(self.outcomes), elapsed, states)

    def _elapsed(self, tracked: _Tracked) -> float | None:
        return None if tracked.started is None else max(0.0, self.clock() - tracked.started)

    def _end(self, tracked: _Tracked, status: str, error: str | None, seconds: float) -> None:
        tracked.status = status
        self.outcomes.append(CellOutcome(tracked.cell.id, status, error, seconds))


class RecorderSet:
    """Several runs' recorders as one (``synbench robustness``: a run per protocol, each its own store).

    Each message goes to the recorder of the run its cell belongs to, so every store keeps its one
    writer, this process.

    Args:
        recorders: one per run; no cell may belong to two of them.

    Raises:
        ValueError: a cell in two runs.
    """

    def __init__(self, recorders: list[RunRecorder]) -> None:
        self.recorders = recorders
        self.owner = {cell_id: r for r in recorders for cell_id in r.cells}
        if len(self.owner) != sum(len(r.cells) for r in recorders):
            raise ValueError("a cell belongs to two of the runs recorded together")
        self.dropped = 0
        """Messages of a cell that none of the runs has."""
        self.by_run: list[list[CellOutcome]] = []
        """After :meth:`finish`: each run's outcomes, in the order of ``recorders``."""

    def record(self, message: CellMessage) -> None:
        """Write one message through the recorder of its cell's run."""
        recorder = self.owner.get(message.cell_id)
        if recorder is None:
            self.dropped += 1
        else:
            recorder.record(message)

    def lost(self, cell_id: str, reason: str, retrying: bool) -> None:
        """:meth:`RunRecorder.lost` of the cell's run."""
        recorder = self.owner.get(cell_id)
        if recorder is not None:
            recorder.lost(cell_id, reason, retrying)

    def finish(self) -> list[CellOutcome]:
        """Every run's :meth:`RunRecorder.finish`, run after run (each run's outcomes: :attr:`by_run`)."""
        self.by_run = [recorder.finish() for recorder in self.recorders]
        return [outcome for outcomes in self.by_run for outcome in outcomes]

    def progress(self, elapsed: float) -> Progress:
        """The runs' progress taken together."""
        parts = [recorder.progress(elapsed) for recorder in self.recorders]
        return Progress(
            sum(p.done_checkpoints for p in parts),
            sum(p.total_checkpoints for p in parts),
            {k: v for p in parts for k, v in p.running.items()},
            [o for p in parts for o in p.finished],
            elapsed,
            {k: v for p in parts for k, v in p.cells.items()},
        )
