"""The driver is the store's one writer: the recorder's rules, executors' transports, lost attempts."""

from __future__ import annotations

import os
import sys
import types

import pytest
from conftest import REPO

from synbench.execution.cell_messages import CellFailed, CellFinished, CellStarted, CheckpointDone
from synbench.execution.executors import AttemptLost, LocalExecutor
from synbench.execution.recorder import NO_RESULT, RunRecorder
from synbench.plugins import load_plugins
from synbench.runner import execute, plan_run
from synbench.store import CheckpointRecord, Store, StoreWriter

FAKE_SUITE = REPO / "tests" / "suites" / "fake.toml"


@pytest.fixture
def fake_plugins(fake_plugin_path, on_sys_path):
    on_sys_path(fake_plugin_path)
    return load_plugins(refresh=True)


def _record(step: int, sa: float) -> CheckpointRecord:
    return CheckpointRecord(step, (0, 10), False, None, {"sa": sa}, {}, None, None, 0.1)


def _checkpoint(cell_id: str, attempt: str, step: int, sa: float) -> CheckpointDone:
    name = f"cells/{cell_id}/rollouts/{step}.npz"
    return CheckpointDone(cell_id, attempt, _record(step, sa), {name: f"{attempt}:{step}".encode()})


def test_the_recorder_keeps_one_attempt_per_cell_and_never_reopens_an_ended_cell(fake_plugins, tmp_path):
    plan = plan_run(FAKE_SUITE, out=tmp_path, seeds=1)
    first, second, third = plan.cells
    writer = StoreWriter.open(tmp_path)
    writer.start_run({"profile": None}, {}, [c.as_dict() for c in plan.cells])
    recorder = RunRecorder(writer, plan.cells)
    store = writer.store

    recorder.record(CellStarted(first.id, "a1"))
    recorder.record(_checkpoint(first.id, "a1", 100, 1.0))
    assert [c["step"] for c in store.checkpoints(first.id)] == [100]
    recorder.record(CellStarted(first.id, "a2"))  # the worker was lost; the cell starts again
    assert store.checkpoints(first.id) == [] and not (tmp_path / "cells" / first.id).exists()
    recorder.record(_checkpoint(first.id, "a1", 200, 9.0))  # late, from the lost attempt: dropped
    recorder.record(_checkpoint(first.id, "a2", 100, 2.0))
    recorder.record(CellFinished(first.id, "a2", {"fsa": 2.0}, 1.0, 0.5, 1.5))
    recorder.record(CellStarted(first.id, "a3"))  # a done cell is never started again
    recorder.record(_checkpoint(first.id, "a3", 100, 7.0))
    checkpoints = store.checkpoints(first.id)
    assert [(c["step"], c["metrics"]["sa"]) for c in checkpoints] == [(100, 2.0)]
    assert (tmp_path / "cells" / first.id / "rollouts" / "100.npz").read_bytes() == b"a2:100"
    assert store.cell_status(first.id) == "done" and store.run_metrics(first.id) == {"fsa": 2.0}
    assert recorder.dropped == 3

    recorder.record(CellStarted(second.id, "b1"))
    recorder.lost(second.id, "its worker was lost (attempt 1 of 3)", retrying=True)
    assert store.cell_status(second.id) == "running"  # until the retry starts, or the run ends
    recorder.lost(second.id, "its worker was lost (attempt 3 of 3)", retrying=False)
    assert store.cell_status(second.id) == "failed"
    recorder.record(CellFailed(second.id, "b1", "late"))  # an ended cell: dropped

    progress = recorder.progress(elapsed=3.0)
    assert progress.cells[first.id].status == "done" and progress.cells[first.id].attempts == 2
    assert progress.done_checkpoints == 1 and progress.total_checkpoints == 9
    outcomes = recorder.finish()  # the third cell never came back
    assert [(o.cell_id, o.status) for o in outcomes] == [
        (first.id, "done"),
        (second.id, "failed"),
        (third.id, "failed"),
    ]
    assert outcomes[1].error == "its worker was lost (attempt 3 of 3)" and outcomes[2].error == NO_RESULT
    writer.close()


class MapOnly:
    """A third-party executor with only the documented ``map`` (no ``stream``, no ``session``)."""

    name = "map-only"
    description = "map, in this process"

    def map(self, function, items, workers):
        for item in items:
            yield function(item)


def test_an_executor_with_only_map_still_leaves_the_writing_to_the_driver(fake_plugins, tmp_path):
    from synbench import hookimpl
    from synbench.plugins import create_plugin_manager

    class Plugin:
        @hookimpl
        def register_executors(self, register):
            register(MapOnly())

    plugins = create_plugin_manager(extra=(Plugin(),))
    outcomes = execute(
        plan_run(FAKE_SUITE, out=tmp_path / "map", plugins=plugins), executor="map-only", plugins=plugins
    )
    assert [o.status for o in outcomes] == ["done"] * 6
    execute(plan_run(FAKE_SUITE, out=tmp_path / "local"), plugins=fake_plugins)
    stores = Store.open(tmp_path / "map"), Store.open(tmp_path / "local")
    for cell in stores[1].cells():
        assert stores[0].run_metrics(cell["id"]) == stores[1].run_metrics(cell["id"])
        assert len(stores[0].checkpoints(cell["id"])) == 3
    for store in stores:
        store.close()


def _emit_then_maybe_die(item, emit):
    """A pool task: emits one message; item 'die' ends its worker process the hard way."""
    emit(("hello", item))
    if item == "die":
        os._exit(1)
    emit(("done", item))


def test_a_pool_worker_that_dies_reports_its_items_lost_instead_of_raising():
    delivered = []
    LocalExecutor().stream(_emit_then_maybe_die, ["die", "x"], 2, delivered.append)
    lost = [m for m in delivered if isinstance(m, AttemptLost)]
    assert "die" in {m.item for m in lost} and all(not m.retrying for m in lost)
    assert "worker process died" in lost[0].reason
    for item in ("die", "x"):  # each item ended: done, or reported lost
        assert ("done", item) in delivered or item in {m.item for m in lost}


# ------------------------------------------------------------------------------- Ray's streams, faked
class FakeRayError(Exception):
    pass


class FakeTaskError(FakeRayError):
    pass


class FakeStream:
    """One task attempt: yields its scripted refs (a message, or an exception that ``ray.get`` raises)."""

    def __init__(self, item, script):
        self.item, self.script = item, list(script)

    def __next__(self):
        if not self.script:
            raise StopIteration
        return self.script.pop(0)


class StreamingFakeRay(types.ModuleType):
    """Just enough of ``ray`` for :meth:`RayExecutor.stream`: each submission takes the item's next script."""

    exceptions = types.SimpleNamespace(RayError=FakeRayError, RayTaskError=FakeTaskError)

    def __init__(self, scripts):
        super().__init__("ray")
        self.scripts = {item: list(attempts) for item, attempts in scripts.items()}
        self.submitted, self.cancelled = [], []

    def is_initialized(self):
        return True

    def remote(self, function):
        return self  # the remote function: options(...).remote(function, item)

    def options(self, **kwargs):
        assert kwargs["num_returns"] == "streaming" and kwargs["max_retries"] == 0
        return types.SimpleNamespace(remote=self._submit)

    def _submit(self, function, item):
        self.submitted.append(item)
        return FakeStream(item, self.scripts[item].pop(0))

    def wait(self, streams, num_returns=1, timeout=None):
        return streams[:1], streams[1:]

    def get(self, ref):
        if isinstance(ref, Exception):
            raise ref
        return ref

    def cancel(self, stream, force=False):
        self.cancelled.append(stream.item)


def test_a_lost_ray_attempt_is_rerun_from_the_start_up_to_max_attempts(monkeypatch):
    from synbench.execution.ray_executor import MAX_ATTEMPTS, RayExecutor

    lost = FakeRayError("NodeDiedError: the node running the task died")
    ray = StreamingFakeRay(
        {
            "a": [["a1-start", lost], ["a2-start", "a2-end"]],
            "b": [["b1-start", lost]] * MAX_ATTEMPTS,
            "c": [["c1-start", FakeTaskError("ValueError: in the task's own code")]],
        }
    )
    monkeypatch.setitem(sys.modules, "ray", ray)
    delivered = []
    RayExecutor().stream(lambda item, emit: None, ["a", "b", "c"], 1, delivered.append)
    of_a = [d for d in delivered if str(d).startswith("a") or getattr(d, "item", None) == "a"]
    assert of_a == ["a1-start", AttemptLost("a", of_a[1].reason, True), "a2-start", "a2-end"]
    b = [d.retrying for d in delivered if isinstance(d, AttemptLost) and d.item == "b"]
    assert b == [True] * (MAX_ATTEMPTS - 1) + [False]
    c = [d for d in delivered if isinstance(d, AttemptLost) and d.item == "c"]
    assert len(c) == 1 and not c[0].retrying and "in the task's own code" in c[0].reason
    assert (
        ray.submitted.count("a") == 2
        and ray.submitted.count("b") == MAX_ATTEMPTS
        and ray.submitted.count("c") == 1
    )
    assert "a" in ray.cancelled  # a lost attempt is cancelled before the next one starts


def test_the_docs_state_the_retry_and_connection_limits_the_code_has():
    from synbench.errors import ExecutorUnavailable
    from synbench.execution.ray_executor import CONNECT_TIMEOUT_SECONDS, MAX_ATTEMPTS, check_reachable

    scaling = (REPO / "docs" / "scaling.md").read_text(encoding="utf-8")
    results = (REPO / "docs" / "results.md").read_text(encoding="utf-8")
    assert f"up to {MAX_ATTEMPTS} attempts" in scaling and f"at most {CONNECT_TIMEOUT_SECONDS:g} s" in scaling
    assert f"within {CONNECT_TIMEOUT_SECONDS:g} s" in results and f"lost {MAX_ATTEMPTS} times" in results
    assert f"(attempt {MAX_ATTEMPTS} of {MAX_ATTEMPTS})" in results
    with pytest.raises(ExecutorUnavailable) as refused:
        check_reachable("127.0.0.1:1")  # port 1: nothing listens there
    advice = str(refused.value).split("); ", 1)[1]
    assert advice in scaling  # the example line of docs/scaling.md is the message
