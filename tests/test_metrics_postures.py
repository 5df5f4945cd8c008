"""Postural synergies (synbench.metrics.postures, synbench.posture_metrics): known answers, made postures."""

from __future__ import annotations

import numpy as np
import pytest

from synbench import AgentInfo, RolloutBatch, WindowSpec
from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.metrics import postures
from synbench.posture_metrics import POSTURE_METRICS


def latent_postures(n: int, joints: int, k: int, noise: float, seed: int = 0) -> np.ndarray:
    """N postures (rad) driven by k latent synergies of variances 1, 1/4, 1/9 … plus isotropic noise."""
    rng = np.random.default_rng(seed)
    mixing = np.linalg.qr(rng.normal(size=(joints, k)))[0].T  # (k, J) orthonormal synergies
    scores = rng.normal(size=(n, k)) / np.arange(1, k + 1)
    return 0.3 + scores @ mixing + noise * rng.normal(size=(n, joints))


def test_two_latent_synergies_read_as_two_and_their_directions_are_found():
    P = latent_postures(57, 15, 2, noise=0.01)  # Santello et al.'s shape: 57 grasps of 15 joint angles
    found = postures.posture_synergies(P)
    assert found.vaf.shape == (15,) and found.vaf[1] > 0.99 and found.counts == {0.8: 2, 0.9: 2}
    assert found.chance[1] < found.vaf[1] - 0.4  # the same joints, varying independently
    assert found.synergies.shape == (15, 15) and np.allclose(np.linalg.norm(found.synergies, axis=1), 1.0)
    assert np.all(np.diff(found.vaf) >= -1e-12) and found.vaf[-1] == pytest.approx(1.0)


def test_independent_joints_read_at_their_chance_level():
    P = np.random.default_rng(3).normal(size=(200, 10))  # no covariation at all
    found = postures.posture_synergies(P)
    assert found.vaf[1] == pytest.approx(found.chance[1], abs=0.03)
    assert found.counts[0.8] >= 7


def test_too_few_postures_cannot_be_measured_and_the_metrics_say_so():
    assert postures.measurable(23, 22) and not postures.measurable(22, 22) and not postures.measurable(5, 1)
    P = latent_postures(10, 22, 5, noise=0.1)  # ten postures of 22 joints: rank <= 9, VAF 1 at k = 9
    assert postures.posture_synergies(P).vaf[8] == pytest.approx(1.0)
    info, batch = _agent_and_batch(P)
    assert all(m.measure(CheckpointContext(batch, info, None)) is None for m in POSTURE_METRICS)


def _agent_and_batch(final: np.ndarray) -> tuple[AgentInfo, RolloutBatch]:
    """An agent whose posture joints are all but the first of J + 1, and rollouts ending in ``final``."""
    r, j = final.shape
    names = ("wrist", *(f"f{i}" for i in range(j)))
    qpos = np.zeros((r, 4, j + 1))
    qpos[:, -1, 1:] = final
    qpos[:, -1, 0] = np.random.default_rng(1).normal(size=r) * 10  # the wrist: not part of the posture
    zeros = np.zeros((r, 3, j + 1))
    batch = RolloutBatch(zeros, zeros, None, None, None, qpos, None, np.zeros((r, 3)), 0.01)
    info = AgentInfo("hand", {}, names, names, 0.01, "return", WindowSpec("fixed", 0, length=3),
                     posture_joints=names[1:])  # fmt: skip
    return info, batch


def test_the_checkpoint_metrics_read_the_final_postures_of_the_posture_joints_only():
    P = latent_postures(30, 12, 2, noise=0.01)
    info, batch = _agent_and_batch(P)
    values = {m.name: m.measure(CheckpointContext(batch, info, None)) for m in POSTURE_METRICS}
    found = postures.posture_synergies(P)
    assert values == {
        "posture_vaf2": pytest.approx(found.vaf[1]),
        "posture_vaf2_chance": pytest.approx(found.chance[1]),
        "posture_synergies_80": 2.0,
        "posture_synergies_90": 2.0,
    }
    still = np.tile(P[:1], (30, 1))  # every rollout ends in the same posture: nothing to decompose
    info, batch = _agent_and_batch(still)
    assert all(m.measure(CheckpointContext(batch, info, None)) is None for m in POSTURE_METRICS)
    no_postures = AgentInfo("x", {}, ("a", "b"), ("a", "b"), 0.01, "return", WindowSpec("fixed", 0, length=3))
    assert all(m.measure(CheckpointContext(batch, no_postures, None)) is None for m in POSTURE_METRICS)


def test_the_chance_level_is_seeded_and_bad_input_is_named():
    P = latent_postures(30, 8, 3, noise=0.05)
    np.testing.assert_array_equal(postures.chance_vaf(P), postures.chance_vaf(P))
    with pytest.raises(ValueError, match="qpos must have shape"):
        postures.final_postures(np.zeros((3, 4)), [0])
    with pytest.raises(ValueError, match="joints must index"):
        postures.final_postures(np.zeros((3, 4, 2)), [2])
    with pytest.raises(ValueError, match="no variance"):
        postures.posture_synergies(np.ones((30, 4)))
    with pytest.raises(ValueError, match="N, J >= 2"):
        postures.posture_synergies(np.ones((30, 1)))


def test_an_agent_info_refuses_posture_joints_it_does_not_have_and_unknown_performance_kinds():
    with pytest.raises(ValueError, match="posture_joints names \\['thumb'\\]"):
        AgentInfo("x", {}, ("a", "b"), ("a", "b"), 0.01, "return", WindowSpec("fixed", 0, length=3),
                  posture_joints=("thumb",))  # fmt: skip
    with pytest.raises(ValueError, match="performance 'sucess' is not one of"):
        AgentInfo("x", {}, ("a",), ("a",), 0.01, "sucess", WindowSpec("fixed", 0, length=3))
