"""The driver's TensorBoard log (synbench.tensorboard_log): attempts, the last entries, paths, failures.

Unit tests of the core's writer on its own (a cell is known to it by its id only), read back with
TensorBoard's ``EventAccumulator``; then ``synbench run --log-dir`` refusing a path that cannot be a
directory, and a redone cell leaving only its new events, on a real PD store (no training, seconds).
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from types import SimpleNamespace

import pytest
from conftest import pd_store, run_cli

from synbench.errors import StoreError
from synbench.store import CheckpointRecord
from synbench.tensorboard_log import EVENT_FILE_PREFIX, TensorBoardLog

CELL = SimpleNamespace(id="Arm-pd-s0-0123456789")


def _record(step: int, sa: float) -> CheckpointRecord:
    return CheckpointRecord(step, (0, 10), False, None, {"sa": sa}, {}, None, None, 0.1, train_seconds=2.0)


def _scalars(run: Path) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(run))
    events.Reload()
    return {tag: [(e.step, e.value) for e in events.Scalars(tag)] for tag in events.Tags()["scalars"]}


def test_a_restarted_cell_keeps_only_its_last_attempts_events(tmp_path):
    log = TensorBoardLog(tmp_path / "tb")
    log.start(CELL)
    log.checkpoint(CELL, _record(100, 0.5), [("train/loss", 50, 9.0)])
    log.start(CELL)  # a retried attempt, or a cell redone: the store forgot the first one's rows
    (tmp_path / "tb" / CELL.id / "notes.txt").write_text("not an event file")
    log.checkpoint(CELL, _record(100, 0.75))
    log.close()
    run = tmp_path / "tb" / CELL.id
    assert len(list(run.glob(EVENT_FILE_PREFIX + "*"))) == 1 and (run / "notes.txt").exists()
    scalars = _scalars(run)
    assert scalars["metrics/sa"] == [(100, 0.75)] and "train/loss" not in scalars


def test_what_the_training_logged_after_its_last_checkpoint_is_written_too(tmp_path):
    log = TensorBoardLog(tmp_path / "tb")
    log.start(CELL)
    log.checkpoint(CELL, _record(100, 0.5), [("train/loss", 60, 2.0)])
    log.training(CELL, [("train/loss", 100, 1.0), ("train/loss", 100, float("nan"))])
    log.close()
    assert _scalars(tmp_path / "tb" / CELL.id)["train/loss"] == [(60, 2.0), (100, 1.0)]


@pytest.mark.parametrize("where", ["a-file", "a-file/below"])
def test_a_log_dir_that_cannot_be_a_directory_is_refused_before_anything_is_written(tmp_path, where):
    (tmp_path / "a-file").write_text("")
    with pytest.raises(StoreError, match=r"--log-dir .*file, not a directory"):
        TensorBoardLog(tmp_path / where)


def test_a_log_that_cannot_be_written_stops_with_one_warning_and_raises_nothing(tmp_path):
    log = TensorBoardLog(tmp_path / "tb")
    (tmp_path / "tb" / CELL.id).write_text("")  # where the cell's run directory must go
    with pytest.warns(RuntimeWarning, match="cannot write the TensorBoard log.*results are stored as before"):
        log.checkpoint(CELL, _record(100, 0.5))
    assert log.problem is not None
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no second warning, no error
        log.checkpoint(CELL, _record(200, 0.5))
        log.training(CELL, [("train/loss", 200, 1.0)])
        log.close()


@pytest.mark.slow  # slow set: two real runs, out of the 3-minute default run
def test_run_refuses_a_log_dir_that_is_a_file_and_a_redone_cell_keeps_one_event_file(tmp_path):
    out = pd_store(tmp_path, "tb")
    suite = tmp_path / "pd.toml"
    (tmp_path / "a-file").write_text("")
    refused = tmp_path / "refused"
    ran = run_cli("run", str(suite), "--out", str(refused), "--log-dir", str(tmp_path / "a-file"), "-q")
    assert ran.returncode == 2 and "Traceback" not in ran.stderr, ran.stderr
    assert "--log-dir is a file, not a directory" in ran.stderr and not refused.exists()
    logs = tmp_path / "tb"
    for _ in range(2):  # the cell redone twice, each time with its log
        ran = run_cli("run", str(suite), "--out", str(out), "--log-dir", str(logs), "-q", "--force")
        assert ran.returncode == 0, ran.stderr
    (cell,) = json.loads(run_cli("report", str(out), "--format", "json").stdout)["cells"]
    run = logs / cell["id"]
    assert len(list(run.glob(EVENT_FILE_PREFIX + "*"))) == 1  # the first run's events went with its rows
    assert _scalars(run)["metrics/sa"] == [(0, pytest.approx(cell["checkpoints"][0]["metrics"]["sa"]))]
