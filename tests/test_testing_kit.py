"""synbench.testing: the conformance checks catch broken agents with a clear message."""

from __future__ import annotations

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
