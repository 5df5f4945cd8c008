"""TensorBoard event files of a run, written by the driver from the cells' messages.

``synbench run --tensorboard`` (or ``execute(..., log_dir=…)``) gives each cell a run directory
``<log dir>/<cell id>/`` whose event file holds, at x = the checkpoint's env steps, every per-checkpoint
metric (``metrics/<name>``: the same numbers the store holds), the checkpoint's evaluation time
(``time/eval_seconds``) and the cell's env steps per second of wall time since its previous checkpoint
(``time/env_steps_per_s``, training and evaluation together), its training seconds since the previous
checkpoint (``time/train_seconds``), and what the cell's training logged since then
(:mod:`synbench.training_log`: ``train/episode_return``, ``train/episode_length``, the algorithm's
``train/*``), each at the env step it was logged at. The events are written where the store is
written, by the driver, from the messages every executor brings back (a pool worker's, a Ray node's), so
nothing assumes storage shared with the workers; their wall time is when the driver received the
checkpoint. ``tensorboard --logdir <log dir>`` shows them, one run per cell, and W&B's TensorBoard sync
(``wandb.tensorboard.patch``, or ``wandb sync --sync-tensorboard``) ingests them.

A cell that starts again (a retried attempt, a cell redone by ``--force`` or by resuming an unfinished
run) loses its earlier event files with its earlier rows in the store, so the events stay the numbers the
store holds. A log that cannot be written (the disk full, the directory taken away) stops with one
warning; the store, the results, is written on.

The files are written with TensorBoard's own event writer (the ``tensorboard`` package, which rsl-rl
already requires), so any TensorBoard, tbparse or ``EventAccumulator`` reads them.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from synbench.execution.cell import Cell
from synbench.store import CheckpointRecord
from synbench.store.files import check_output_dir, file_error

EVENT_FILE_PREFIX = "events.out.tfevents."
"""How TensorBoard's event files are named (``EventFileWriter``): the files a cell's restart removes."""


class TensorBoardLog:
    """One event file per cell under ``root``; :meth:`checkpoint` per evaluated checkpoint.

    Args:
        root: the log directory, created here (``--log-dir``).
        clock: wall-clock seconds (for the events' wall time and env steps per second).

    Raises:
        StoreError: ``root`` cannot be a directory one can write to (a file, under a file, read-only).
    """

    def __init__(self, root: Path, clock=time.time) -> None:
        self.root, self.clock = Path(root), clock
        check_output_dir(self.root, "--log-dir")
        try:
            self.root.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise file_error(self.root, exc, "cannot create the --log-dir directory") from None
        self._writers: dict[str, Any] = {}
        self._last: dict[str, tuple[int, float]] = {}
        self.problem: str | None = None
        """Why the log stopped (``None``: it did not)."""

    def start(self, cell: Cell) -> None:
        """A cell (re)started: its previous attempt's timing and event files are forgotten."""
        self._last[cell.id] = (0, self.clock())
        writer = self._writers.pop(cell.id, None)
        if writer is not None:
            writer.close()
        directory = self.root / cell.id
        if self.problem is None and directory.parent == self.root and directory.is_dir():
            self._guarded(
                lambda: [f.unlink() for f in directory.glob(EVENT_FILE_PREFIX + "*") if f.is_file()]
            )

    def checkpoint(
        self, cell: Cell, record: CheckpointRecord, training: Iterable[tuple[str, int, float]] = ()
    ) -> None:
        """Write the training's scalars at their env steps, then the checkpoint's at x = its env steps."""
        now = self.clock()
        scalars = {f"metrics/{name}": value for name, value in sorted(record.metrics.items())}
        scalars["time/eval_seconds"] = record.eval_seconds
        scalars["time/train_seconds"] = record.train_seconds
        last_step, last_time = self._last.get(cell.id, (0, now))
        if now > last_time and record.step > last_step:
            scalars["time/env_steps_per_s"] = (record.step - last_step) / (now - last_time)
        self._last[cell.id] = (record.step, now)
        entries = [*training, *((tag, record.step, value) for tag, value in scalars.items())]
        self._write(cell, entries, now)

    def training(self, cell: Cell, training: Iterable[tuple[str, int, float]]) -> None:
        """Write what the training logged after its last checkpoint, at the env steps it was logged at."""
        self._write(cell, list(training), self.clock())

    def close(self) -> None:
        """Flush and close every event file."""
        for writer in self._writers.values():
            self._guarded(writer.close)
        self._writers.clear()

    def _write(self, cell: Cell, entries: list[tuple[str, int, Any]], now: float) -> None:
        if self.problem is not None:
            return

        def write() -> None:
            writer = self._writer(cell.id)
            for tag, step, value in entries:
                if value is not None and math.isfinite(float(value)):
                    writer.add_event(_scalar_event(str(tag), float(value), int(step), now))
            writer.flush()

        self._guarded(write)

    def _guarded(self, action) -> None:
        """Run ``action``; an OSError stops the log with one warning (the store is written on)."""
        if self.problem is not None:
            return
        try:
            action()
        except OSError as exc:
            self.problem = str(file_error(self.root, exc, "cannot write the TensorBoard log"))
            warnings.warn(
                f"{self.problem}; the TensorBoard log stops here, the results are stored as before",
                RuntimeWarning,
                stacklevel=2,
            )

    def _remove_events(self, cell_id: str) -> None:
        """Delete the event files of ``<root>/<cell id>/`` (nothing else there, nothing outside it)."""
        directory = self.root / cell_id
        if directory.parent != self.root or not directory.is_dir():
            return
        for events in directory.glob(EVENT_FILE_PREFIX + "*"):
            if events.is_file():
                events.unlink()

    def _writer(self, cell_id: str) -> Any:
        if cell_id not in self._writers:
            from tensorboard.summary.writer.event_file_writer import EventFileWriter

            directory = self.root / cell_id
            directory.mkdir(parents=True, exist_ok=True)
            self._writers[cell_id] = EventFileWriter(str(directory))
        return self._writers[cell_id]


def _scalar_event(tag: str, value: float, step: int, wall_time: float) -> Any:
    from tensorboard.compat.proto import event_pb2, summary_pb2

    summary = summary_pb2.Summary(value=[summary_pb2.Summary.Value(tag=tag, simple_value=value)])
    return event_pb2.Event(wall_time=wall_time, step=int(step), summary=summary)
