"""TensorBoard event files of a --workers 2 run, read back with TensorBoard's own reader."""

from __future__ import annotations

import json

import pytest
from conftest import ARM_PD_SMOKE_GROUP, run_cli


@pytest.mark.slow  # slow set (CI's second step): the shared store's run keeps the default run under 3 min
@pytest.mark.xdist_group(ARM_PD_SMOKE_GROUP)
def test_a_two_worker_run_writes_one_event_file_per_cell_with_every_checkpoint(arm_pd_smoke_store):
    """The shared store was run with --workers 2 --tensorboard."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out = arm_pd_smoke_store
    report = json.loads(run_cli("report", str(out), "--format", "json").stdout)
    assert sorted(p.name for p in (out / "tensorboard").iterdir()) == sorted(c["id"] for c in report["cells"])
    for cell in report["cells"]:
        events = EventAccumulator(str(out / "tensorboard" / cell["id"]))
        events.Reload()
        tags = set(events.Tags()["scalars"])
        stored = cell["checkpoints"]
        assert {f"metrics/{m}" for m, v in stored[-1]["metrics"].items() if v is not None} <= tags
        assert {"time/eval_seconds", "time/train_seconds"} <= tags
        sa = events.Scalars("metrics/sa")
        assert [e.step for e in sa] == [c["step"] for c in stored if c["metrics"]["sa"] is not None]
        assert sa[-1].value == pytest.approx(stored[-1]["metrics"]["sa"], rel=1e-6)  # float32
    if any(len(c["checkpoints"]) > 1 for c in report["cells"]):
        trained = next(c for c in report["cells"] if len(c["checkpoints"]) > 1)
        events = EventAccumulator(str(out / "tensorboard" / trained["id"]))
        events.Reload()
        assert len(events.Scalars("time/env_steps_per_s")) == len(trained["checkpoints"])
