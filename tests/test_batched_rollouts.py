"""Lockstep (batched) rollout collection: bit-identical to the simple loop for row-wise policies."""

from __future__ import annotations

import numpy as np
import pytest

from synbench.execution.collector import RolloutCollector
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
        env,
        rollouts,
        steps,
        seed=77,
        dt=0.05,
        make_env=lambda: agent.make_env(params),
        batched=batched,
        unavailable=agent.info(params).unavailable_signals if hasattr(agent, "info") else (),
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


class RolloutAware(LinearPolicy):
    """Records every RolloutStart it is told of; acts with a per-rollout offset (index and seed)."""

    def __init__(self, *args) -> None:
        super().__init__(*args)
        self.started: list[tuple[int, int, int, int]] = []
        self.offsets: dict[int, float] = {}
        self.current = 0

    def start_rollout(self, rollout) -> None:
        assert rollout.env.unwrapped is not None  # a real env, just reset
        self.started.append((rollout.index, rollout.seed, rollout.rollouts, id(rollout.env)))
        self.offsets[rollout.index] = 0.01 * (rollout.seed % 7)
        self.current = rollout.index

    def act(self, observation):
        return np.clip(super().act(observation) + self.offsets[self.current], self.low, self.high)

    def act_batch(self, observations):
        self.batch_calls += 1
        rows = []
        for index, row in enumerate(observations):  # row b is rollout b
            self.current = index
            rows.append(self.act(row))
        return np.stack(rows)


def test_start_rollout_tells_each_rollout_its_index_seed_and_env_in_both_modes():
    agent = create_plugin_manager().agents.get("arm2d")
    env = agent.make_env({"dof": 4})
    obs_dim, low, high = env.observation_space.shape[0], env.action_space.low, env.action_space.high
    env.close()
    weights = np.random.default_rng(2).normal(scale=0.3, size=(low.size, obs_dim))
    simple_policy, batched_policy = RolloutAware(weights, low, high), RolloutAware(weights, low, high)
    simple, _ = _collect(agent, {"dof": 4}, False, simple_policy)
    batched, used = _collect(agent, {"dof": 4}, True, batched_policy)
    assert used and batched_policy.batch_calls > 0
    assert [s[:3] for s in simple_policy.started] == [(r, 77 + r, 4) for r in range(4)]
    assert [s[:3] for s in batched_policy.started] == [s[:3] for s in simple_policy.started]
    assert len({s[3] for s in simple_policy.started}) == 1  # one env, reset for each rollout
    assert len({s[3] for s in batched_policy.started}) == 4  # lockstep: each rollout its own env
    np.testing.assert_array_equal(batched.action, simple.action)
    np.testing.assert_array_equal(batched.qpos, simple.qpos)


def test_lockstep_stops_at_the_first_rollout_that_ends_with_the_records_of_the_simple_loop():
    """InvertedPendulum falls after a few steps under a strong linear policy, each start at its own time."""
    agent = create_plugin_manager().agents.get("gymnasium")
    params = {"id": "InvertedPendulum-v5", "window_start": 0, "window_length": 5}
    env = agent.make_env(params)
    obs_dim, low, high = env.observation_space.shape[0], env.action_space.low, env.action_space.high
    env.close()
    weights = np.random.default_rng(0).normal(scale=3.0, size=(low.size, obs_dim))
    simple, _ = _collect(agent, params, False, LinearPolicy(weights, low, high), rollouts=5, steps=200)
    policy = LinearPolicy(weights, low, high)
    batched, used = _collect(agent, params, True, policy, rollouts=5, steps=200)
    assert used and simple.n_steps < 200  # a rollout ended early: all are cut to it
    assert policy.batch_calls == batched.n_steps == simple.n_steps  # no batch call after the first end
    for key in ("action", "ctrl", "qpos", "reward"):
        np.testing.assert_array_equal(getattr(batched, key), getattr(simple, key), err_msg=key)


def test_the_pd_controller_gives_the_same_rollouts_in_lockstep():
    from synbench_pd.controller import PDPolicy

    plugins = create_plugin_manager()
    agent, gains = plugins.agents.get("arm3d"), plugins.algorithms.get("pd").resolve_hyperparameters({})
    params = {"dof": 7, "task": "circle"}
    simple, _ = _collect(agent, params, False, PDPolicy(gains), steps=200)
    batched, used = _collect(agent, params, True, PDPolicy(gains), steps=200)
    assert used
    for key in ("action", "ctrl", "actuator_force", "qpos", "task_error"):
        np.testing.assert_array_equal(getattr(batched, key), getattr(simple, key), err_msg=key)
