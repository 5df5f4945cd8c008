"""What a cell sends back to the driver: that it started, each evaluated checkpoint, how it ended.

A worker — this process, a pool process or a Ray task on another machine — never opens the results
store. It emits these messages as it goes; the driver (the ``synbench run`` process) writes them
(:class:`synbench.execution.recorder.RunRecorder`). Every message is small plain data, picklable by any
transport.

``attempt`` is a token drawn afresh each time a cell starts. The driver writes a cell's checkpoints only
while they belong to the attempt it last saw start, and a new :class:`CellStarted` discards what an
earlier attempt had stored, so a cell that restarts (a lost worker, a retried task) never leaves a
checkpoint twice, nor a mix of two trainings.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from synbench.store import CheckpointRecord


@dataclass(frozen=True)
class CellStarted:
    """A cell began (an attempt of it): the driver discards the cell's partial results.

    Attributes:
        cell_id: the cell.
        attempt: a token new to this attempt.
        host: the machine that runs it (``socket.gethostname()``), ``pid`` its process.
    """

    cell_id: str
    attempt: str
    host: str = ""
    pid: int = 0


@dataclass(frozen=True)
class CheckpointDone:
    """One evaluated checkpoint, sent as soon as it is evaluated.

    Attributes:
        cell_id, attempt: as in :class:`CellStarted`.
        record: the checkpoint's rows (metrics finite or ``None``: :meth:`CheckpointRecord.as_stored`).
        files: store-relative path (``cells/<cell id>/rollouts/<step>.npz``, ``cells/<cell id>/models/
            <step>.zip``) → the file's bytes.
        training: the training's scalars logged since the previous checkpoint, ``(tag, env step,
            value)`` in the order logged (:mod:`synbench.training_log`); empty unless the run logs.
    """

    cell_id: str
    attempt: str
    record: CheckpointRecord
    files: Mapping[str, bytes] = field(default_factory=dict)
    training: tuple[tuple[str, int, float], ...] = ()

    @property
    def file_bytes(self) -> int:
        """Bytes of the files this checkpoint carries (what dominates its size on the wire)."""
        return sum(len(data) for data in self.files.values())


@dataclass(frozen=True)
class CellFinished:
    """A cell ended well: its run-level metrics and timings (seconds of wall time).

    ``training``: what the training logged after its last checkpoint (an algorithm that writes its log
    after the checkpoint's callback, as SB3 does), as in :class:`CheckpointDone`; empty unless the run logs.
    """

    cell_id: str
    attempt: str
    run_metrics: Mapping[str, float | None]
    train_seconds: float
    eval_seconds: float
    seconds: float
    training: tuple[tuple[str, int, float], ...] = ()


@dataclass(frozen=True)
class CellFailed:
    """A cell failed: ``error`` is the message of a user error, or the traceback of a bug."""

    cell_id: str
    attempt: str
    error: str
    seconds: float = 0.0


CellMessage = CellStarted | CheckpointDone | CellFinished | CellFailed
"""Any message of a cell."""
