"""synbench.testing: the conformance checks catch broken agents with a clear message."""

from __future__ import annotations

import numpy as np
import pytest

from synbench.api import SIGNALS_KEY
from synbench.plugins import load_plugins
from synbench.testing import FakeAgent, FakeEnv, check_agent


class WrongDimsAgent(FakeAgent):
    def info(self, params):
        info = super().info(params)
        return type(info)(**{**info.__dict__, "actuator_names": ("a", "b"), "joint_names": ("a", "b")})


class NanEnv(FakeEnv):
    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        info[SIGNALS_KEY]["work"] = float("nan")
        return obs, reward, terminated, truncated, info


class NanAgent(FakeAgent):
    def make_env(self, params):
        return NanEnv(joints=params.get("joints", 3))


class UnseededEnv(FakeEnv):
    def reset(self, seed=None, options=None):
        return super().reset(seed=None)


class UnseededAgent(FakeAgent):
    def make_env(self, params):
        return UnseededEnv(joints=params.get("joints", 3))


class BadPairAgent(FakeAgent):
    def info(self, params):
        info = super().info(params)
        return type(info)(**{**info.__dict__, "joint_pairs": {"gait_phase": ("j0", "thigh")}})


def test_the_fake_and_the_real_halfcheetah_pass():
    check_agent(FakeAgent(), {"joints": 5})
    check_agent(load_plugins().agents.get("halfcheetah"), {"mass_scale": 2.0})


@pytest.mark.parametrize(
    ("agent", "message"),
    [
        (WrongDimsAgent(), r"actuator_names has 2 entries but the action space has shape \(3,\)"),
        (NanAgent(), "signal 'work' is not finite"),
        (UnseededAgent(), "the same seed gave a different rollout"),
        (BadPairAgent(), r"joint_pairs\['gait_phase'\] names unknown 'thigh'"),
    ],
)
def test_broken_agents_are_caught_with_a_clear_message(agent, message):
    with pytest.raises(AssertionError, match=message):
        check_agent(agent)


def test_invalid_parameters_are_refused():
    from synbench.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="'joints'; valid: >= 1 and <= 12"):
        check_agent(FakeAgent(), {"joints": 0})


# ------------------------------------------------------------------------------------ check_algorithm
from synbench.testing import FakeAlgorithm, ScriptedPolicy, check_algorithm  # noqa: E402


class WrongShapePolicy(ScriptedPolicy):
    def act(self, observation):
        return super().act(observation)[:-1]


class NanPolicy(ScriptedPolicy):
    def act(self, observation):
        return super().act(observation) * np.nan


class PolicySwap(FakeAlgorithm):
    """FakeAlgorithm whose checkpoints hand out a broken policy class."""

    def __init__(self, policy_class, **kwargs):
        super().__init__(**kwargs)
        self.policy_class = policy_class

    def train(self, context):
        original = context.on_checkpoint
        context.on_checkpoint = lambda step, policy: original(step, self.policy_class(policy.weights))
        super().train(context)


class SkipsACheckpoint(FakeAlgorithm):
    def train(self, context):
        context.checkpoints = context.checkpoints[1:]
        super().train(context)


class AcceptsAnything(FakeAlgorithm):
    def resolve_hyperparameters(self, given):
        return dict(given)


def test_check_algorithm_passes_for_a_correct_algorithm():
    assert check_algorithm(FakeAlgorithm(), checkpoints=(10, 20, 30)) == [10, 20, 30]


@pytest.mark.parametrize(
    ("algorithm", "message"),
    [
        (PolicySwap(WrongShapePolicy), r"policy returned shape \(2,\), expected \(3,\)"),
        (PolicySwap(NanPolicy), "policy returned a non-finite action"),
        (SkipsACheckpoint(), r"called back at env steps \[20\], but the schedule asked for \[10, 20\]"),
        (AcceptsAnything(), "accepted an unknown hyperparameter"),
    ],
)
def test_check_algorithm_catches_broken_algorithms(algorithm, message):
    with pytest.raises(AssertionError, match=message):
        check_algorithm(algorithm, checkpoints=(10, 20))


def test_check_algorithm_on_real_sb3_sac_and_halfcheetah():
    plugins = load_plugins()
    steps = check_algorithm(
        plugins.algorithms.get("sac"),
        plugins.agents.get("halfcheetah"),
        checkpoints=(60, 120),
        hyperparameters={"learning_starts": 50, "batch_size": 32},
    )
    assert steps == [60, 120]
