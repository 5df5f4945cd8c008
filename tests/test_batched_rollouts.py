"""Lockstep (batched) rollout collection: bit-identical to the simple loop for row-wise policies."""

from __future__ import annotations

import numpy as np
import pytest

from synbench.collector import RolloutCollector
from synbench.plugins import create_plugin_manager
from synbench.testing import FakeAgent


class LinearPolicy:
    """a = clip(W·obs), row by row in act_batch exactly as in act (so rounding is the same)."""

    def __init__(self, weights: np.ndarray, low: np.ndarray, high: np.ndarray) -> None:
        self.weights, self.low, self.high = weights, low, high
        self.batch_calls = 0

    def act(self, observation: np.ndarray) -> np.ndarray:
        return np.clip(self.weights @ np.asarray(observation, dtype=float), self.low, self.high)

    def act_batch(self, observations: np.ndarray) -> np.ndarray:
        self.batch_calls += 1
        return np.stack([self.act(row) for row in observations])

    def save(self, path):
        return None


def _collect(agent, params, batched: bool, policy, rollouts=4, steps=120):
    env = agent.make_env(params)
    collector = RolloutCollector(
        env, rollouts, steps, seed=77, dt=0.05, make_env=lambda: agent.make_env(params), batched=batched
    )
    try:
        return collector.collect(policy), collector.uses_lockstep(policy)
    finally:
        collector.close()
        env.close()


AGENTS = [("halfcheetah", {}), ("arm2d", {"dof": 4}), ("ant", {}), ("fullcheetah", {"gait": "trot"})]


@pytest.mark.parametrize("name, params", AGENTS, ids=[a for a, _ in AGENTS])
def test_lockstep_collection_is_bit_identical_to_the_simple_loop(name, params):
    agent = create_plugin_manager().agents.get(name)
    env = agent.make_env(params)
    obs_dim, low, high = env.observation_space.shape[0], env.action_space.low, env.action_space.high
    env.close()
    weights = np.random.default_rng(5).normal(scale=0.3, size=(low.size, obs_dim))
    simple, lockstep_used = _collect(agent, params, False, LinearPolicy(weights, low, high))
    policy = LinearPolicy(weights, low, high)
    batched, used = _collect(agent, params, True, policy)
    assert not lockstep_used and used and policy.batch_calls > 0
    for key in ("action", "ctrl", "actuator_force", "actuator_velocity", "work", "qpos", "forward_velocity"):
        np.testing.assert_array_equal(getattr(batched, key), getattr(simple, key), err_msg=key)
    for key in ("reward", "task_error", "contacts"):
        a, b = getattr(batched, key), getattr(simple, key)
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_array_equal(a, b, err_msg=key)


def test_early_termination_cuts_every_rollout_to_the_shortest_in_both_modes():
    class Terminating:
        """FakeAgent's env, terminating rollout-dependent (after 30 + 10·(seed % 3) steps)."""

        def __init__(self):
            self.agent = FakeAgent()

        def make_env(self, params):
            env = self.agent.make_env(params)
            step, reset = env.step, env.reset

            def reset_with_seed(seed=None, options=None):
                env.limit, env.count = 30 + 10 * ((seed or 0) % 3), 0
                return reset(seed=seed, options=options)

            def counting_step(action):
                obs, reward, _, truncated, info = step(action)
                env.count += 1
                return obs, reward, env.count >= env.limit, truncated, info

            env.reset, env.step = reset_with_seed, counting_step
            return env

    agent = Terminating()
    policy = LinearPolicy(np.zeros((3, 5)), -np.ones(3), np.ones(3))
    simple, _ = _collect(agent, {"joints": 3}, False, policy)
    batched, _ = _collect(agent, {"joints": 3}, True, policy)
    assert simple.n_steps == batched.n_steps == 30
    np.testing.assert_array_equal(simple.qpos, batched.qpos)


def test_policies_without_act_batch_or_reading_the_env_use_the_simple_loop():
    class RowsOnly:
        def act(self, observation):
            return np.zeros(3)

        def save(self, path):
            return None

    class ModelBased(LinearPolicy):
        def observe_env(self, env):
            self.env = env

    agent = FakeAgent()
    for policy in (RowsOnly(), ModelBased(np.zeros((3, 5)), -np.ones(3), np.ones(3))):
        _, used = _collect(agent, {"joints": 3}, True, policy)
        assert not used, type(policy).__name__


def test_sb3_policy_act_batch_matches_act_up_to_float32_rounding():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import SAC
    from synbench_sb3.checkpoints import SB3Policy

    agent = create_plugin_manager().agents.get("halfcheetah")
    model = SAC("MlpPolicy", agent.make_env({}), seed=0, device="cpu", learning_starts=10)
    policy = SB3Policy(model, 0)
    observations = np.random.default_rng(0).normal(size=(10, 17)).astype(np.float32)
    rows = np.stack([policy.act(o) for o in observations])
    batch = policy.act_batch(observations)
    assert batch.shape == rows.shape == (10, 6)
    np.testing.assert_allclose(batch, rows, rtol=0, atol=1e-6)
