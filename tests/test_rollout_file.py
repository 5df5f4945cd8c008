"""A checkpoint's rollout file: the arrays numpy.savez_compressed would store, bit for bit, written faster."""

from __future__ import annotations

import io
from dataclasses import fields

import numpy as np

from synbench.rollout import RolloutBatch


def _batch() -> RolloutBatch:
    rng = np.random.default_rng(3)
    r, t, j = 3, 50, 4
    return RolloutBatch(
        action=rng.standard_normal((r, t, j)).astype(np.float32),
        ctrl=rng.standard_normal((r, t, j)),
        actuator_force=rng.standard_normal((r, t, j)),
        actuator_velocity=None,
        work=rng.standard_normal((r, t)),
        qpos=rng.standard_normal((r, t + 1, j)),
        forward_velocity=rng.standard_normal((r, t)),
        reward=rng.standard_normal((r, t)),
        dt=0.02,
        task_jacobian=rng.standard_normal((r, t, 2, j)),
    )


def test_the_rollout_file_holds_what_savez_compressed_would_and_loads_back_exactly(tmp_path):
    batch = _batch()
    arrays = {f.name: getattr(batch, f.name) for f in fields(batch) if getattr(batch, f.name) is not None}
    arrays["dt"] = np.asarray(batch.dt)
    reference = io.BytesIO()
    np.savez_compressed(reference, **arrays)
    with np.load(io.BytesIO(batch.to_bytes())) as ours, np.load(io.BytesIO(reference.getvalue())) as theirs:
        assert ours.files == theirs.files  # the same members, in the same order
        for name in ours.files:
            assert ours[name].dtype == theirs[name].dtype and ours[name].shape == theirs[name].shape
            assert ours[name].tobytes() == theirs[name].tobytes()
    loaded = RolloutBatch.load(batch.save(tmp_path / "0.npz"))
    for field in fields(batch):
        mine, back = getattr(batch, field.name), getattr(loaded, field.name)
        if isinstance(mine, np.ndarray):
            assert back.dtype == mine.dtype and np.array_equal(back, mine)
        else:
            assert back == mine
