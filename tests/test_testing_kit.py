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


class CountsItsCalls(ScriptedPolicy):
    """Time-driven the wrong way: counts its own act calls instead of reading the env's time."""

    calls = 0

    def act(self, observation):
        self.calls += 1
        return super().act(observation) * (1.0 - 0.01 * self.calls)


class CarriesStateAcrossRollouts(ScriptedPolicy):
    """Resets nothing when a rollout starts: its gain drifts from rollout to rollout."""

    rollouts = 0

    def start_rollout(self, rollout):
        self.rollouts += 1

    def act(self, observation):
        return super().act(observation) * (1.0 - 0.01 * self.rollouts)


class PerRolloutPhase(ScriptedPolicy):
    """Pure: its action depends on the observation and the rollout it was told of (seed), nothing else."""

    gain = 1.0

    def start_rollout(self, rollout):
        self.gain = 1.0 - 0.05 * (rollout.seed % 3)

    def act(self, observation):
        return super().act(observation) * self.gain


class WrongRows(ScriptedPolicy):
    """An act_batch whose rows are not act's (a batched path with another gain)."""

    def act_batch(self, observations):
        return np.stack([0.5 * self.act(o) for o in observations])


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


@pytest.mark.parametrize(
    ("policy_class", "message"),
    [
        (
            CountsItsCalls,
            r"act returned .* and then .* for the same observation in the same state: act must be",
        ),
        (
            CarriesStateAcrossRollouts,
            r"rollout 0 started again acts differently at step \d .*: act must be a pure",
        ),
        (WrongRows, r"act_batch row 0 is .* at step \d, but rollout 0's act gave"),
    ],
)
def test_check_algorithm_names_the_policy_rule_a_policy_breaks(policy_class, message):
    with pytest.raises(AssertionError, match=message):
        check_algorithm(PolicySwap(policy_class), checkpoints=(10, 20))


def test_a_policy_that_acts_on_the_rollout_it_was_told_of_keeps_the_contract():
    assert check_algorithm(PolicySwap(PerRolloutPhase), checkpoints=(10, 20)) == [10, 20]


def test_the_fake_env_is_shaped_like_a_real_gymnasium_env():
    env = FakeEnv()
    assert env.unwrapped is env and env.spec is None and env.render_mode is None
    assert isinstance(env.metadata, dict) and env.np_random is not None


def test_check_algorithm_on_real_sb3_sac_and_halfcheetah():
    plugins = load_plugins()
    steps = check_algorithm(
        plugins.algorithms.get("sac"),
        plugins.agents.get("halfcheetah"),
        checkpoints=(60, 120),
        hyperparameters={"learning_starts": 50, "batch_size": 32},
    )
    assert steps == [60, 120]
