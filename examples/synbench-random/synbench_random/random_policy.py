"""A uniform-random policy: the zero-learning reference point of a synergy benchmark."""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from synbench import AgentInfo, ParameterSpec, TrainContext, continuous_action_problem, resolve_parameters


class RandomPolicy:
    """Uniform actions in [low, high], drawn from a generator seeded by (seed, observation bytes).

    Deterministic for a given observation (synbench's rollouts need a deterministic policy), and as
    uncoordinated as a policy can be: its synergy level is what "no synergy" looks like.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray, seed: int) -> None:
        self.low, self.high, self.seed = low, high, seed

    def act(self, observation: np.ndarray) -> np.ndarray:
        """(obs_dim,) observation → (A,) action."""
        digest = hashlib.blake2b(np.ascontiguousarray(observation, dtype=np.float64).tobytes(), digest_size=8)
        rng = np.random.default_rng([self.seed, int.from_bytes(digest.digest(), "little")])
        return rng.uniform(self.low, self.high)

    def save(self, path: Path) -> Path | None:
        """Nothing to save: the policy is its seed and bounds."""
        return None


class UniformRandom:
    """Algorithm ``random``: needs no training and yields one checkpoint, at step 0."""

    name = "random"
    description = "uniform random actions (zero-learning reference), deterministic per observation"
    needs_training = False

    _specs = (ParameterSpec("seed_offset", 0, "added to the cell's seed", minimum=0),)

    def default_hyperparameters(self) -> dict[str, Any]:
        """``seed_offset``: added to the cell's seed."""
        return {spec.name: spec.default for spec in self._specs}

    def resolve_hyperparameters(self, given: Mapping[str, Any]) -> dict[str, Any]:
        """Defaults merged with ``given``; unknown keys are refused with the valid ones."""
        return resolve_parameters(self._specs, given, f"algorithm '{self.name}'")

    def incompatibility(self, agent: AgentInfo, env: Any) -> str | None:
        """Needs bounded continuous actions."""
        return continuous_action_problem(
            self.name, agent.name, env.action_space, "it draws actions inside them"
        )

    def train(self, context: TrainContext) -> None:
        """Hand out the random policy once, at step 0."""
        env = context.make_env()
        low, high = np.asarray(env.action_space.low, float), np.asarray(env.action_space.high, float)
        env.close()
        seed = context.seed + self.resolve_hyperparameters(context.hyperparameters)["seed_offset"]
        context.on_checkpoint(0, RandomPolicy(low, high, seed))
