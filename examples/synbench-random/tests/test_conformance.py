"""The plugin's own tests, written against synbench.testing as any plugin author would."""

import numpy as np
from synbench_random import ActionJerk, UniformRandom

from synbench import CheckpointContext
from synbench.testing import FakeAgent, check_algorithm


def test_random_algorithm_conforms():
    assert check_algorithm(UniformRandom(), FakeAgent()) == [0]


def test_action_jerk_by_hand():
    from synbench import RolloutBatch

    ctrl = np.array([[[0.0], [1.0], [3.0]]])  # changes 1 and 2 -> mean of squares 2.5
    zeros = np.zeros_like(ctrl)
    batch = RolloutBatch(
        action=ctrl,
        ctrl=ctrl,
        actuator_force=zeros,
        actuator_velocity=zeros,
        work=np.zeros((1, 3)),
        qpos=np.zeros((1, 4, 1)),
        forward_velocity=np.zeros((1, 3)),
        reward=np.zeros((1, 3)),
        dt=0.05,
    )
    assert ActionJerk().measure(CheckpointContext(batch, None, None)) == 2.5
