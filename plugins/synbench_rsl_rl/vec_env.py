"""An ``rsl_rl.env.VecEnv`` over N Gymnasium envs of a synbench agent, stepped in lockstep in this process.

This module imports torch, tensordict and rsl_rl at module level; :mod:`synbench_rsl_rl.algorithm` imports
it only inside ``train``.

What rsl-rl 5.5 expects of an env, and how this adapter provides it:

- the runner calls ``get_observations()`` once per ``learn`` call and then only ``step(actions)``; it never
  resets. So ``step`` **auto-resets**: an env whose episode ended (terminated or truncated) is reset at once
  and the returned observation of that env is the first observation of its new episode;
- observations are a ``TensorDict`` ``{"policy": (N, obs_dim) float32}`` with ``batch_size == [N]``
  (MuJoCo's float64 observations are cast to float32, the dtype of the MLP weights; a multi-dimensional
  ``Box`` observation is flattened);
- ``extras["time_outs"]`` (N,) float32 is 1.0 where the episode was **truncated** (e.g. Gymnasium's
  ``TimeLimit``) and not terminated: PPO then bootstraps that step's reward with γ·V(s) instead of treating
  the end as terminal; ``dones`` (N,) float32 is 1.0 where the episode ended for either reason;
- ``episode_length_buf`` (N,) int64 counts env steps of each env's current episode; ``max_episode_length``
  is the ``TimeLimit`` of the env's spec (0 when it has none; rsl-rl uses it only for
  ``learn(init_at_random_ep_len=True)``, which synbench does not use);
- actions (N, A) from the Gaussian policy are unbounded: each row is clipped to the env's action ``Box``
  before ``env.step`` (MuJoCo would clamp ``ctrl`` anyway, but a control cost would see the raw action).

Seeding: env ``i`` is reset once with ``seed = base_seed * 1000 + i`` when the adapter is built; later
resets pass no seed, so each env continues its own ``np_random`` stream. The adapter draws no other random
numbers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

if TYPE_CHECKING:  # pragma: no cover
    import gymnasium

SEED_STRIDE = 1000
"""Env ``i`` of a run with seed ``s`` is first reset with seed ``s * SEED_STRIDE + i``."""

OBS_GROUP = "policy"
"""The one observation group; ``obs_groups`` maps both ``actor`` and ``critic`` to it."""


def env_seed(base_seed: int, index: int) -> int:
    """The first reset seed of env ``index`` (0-based) of a run seeded ``base_seed``.

    ``base_seed * 1000 + index``: distinct across the envs of all runs as long as ``index < 1000``
    (``num_envs`` is at most 1000).
    """
    return base_seed * SEED_STRIDE + index


class GymnasiumVecEnv(VecEnv):
    """N Gymnasium envs as one rsl-rl ``VecEnv``, auto-resetting inside :meth:`step`.

    Args:
        make_env: builds one env (e.g. ``TrainContext.make_env``); called ``num_envs`` times.
        num_envs: N, the number of envs.
        seed: the run's seed; env ``i`` is reset with ``seed * 1000 + i`` (see :func:`env_seed`).
        device: torch device of the returned tensors (the runner moves them to its own device).

    Attributes:
        envs: the N Gymnasium envs, in index order.
        num_envs: N.
        num_actions: A, the size of the (flat) action ``Box``.
        num_obs: obs_dim, the size of the flattened observation.
        action_low: (A,) float64 lower bounds of the action ``Box`` (action units).
        action_high: (A,) float64 upper bounds of the action ``Box``.
        max_episode_length: the envs' ``TimeLimit`` in env steps, or 0 if they have none.
        episode_length_buf: (N,) int64, env steps into each env's current episode.
        device: torch device of the returned tensors.
        cfg: what rsl-rl's logger would store about the env (num_envs, seed, env id).
        total_env_steps: env steps taken so far, summed over the N envs.
        episodes_finished: episodes ended so far (terminated or truncated), summed over the N envs.

    Raises:
        ValueError: ``num_envs < 1``, an action space that is not a bounded ``Box``, or an observation space
            that is not a ``Box``.
    """

    def __init__(
        self,
        make_env: Callable[[], gymnasium.Env],
        num_envs: int,
        seed: int,
        device: str | torch.device = "cpu",
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        self.envs: list[gymnasium.Env] = []
        try:
            for _ in range(num_envs):
                self.envs.append(make_env())
            self._check_spaces(self.envs[0])
        except BaseException:
            self.close()
            raise
        first = self.envs[0]
        self.action_low = np.asarray(first.action_space.low, dtype=np.float64).reshape(-1)
        self.action_high = np.asarray(first.action_space.high, dtype=np.float64).reshape(-1)
        self._action_shape = first.action_space.shape
        self._action_dtype = first.action_space.dtype
        self.num_envs = num_envs
        self.num_actions = int(self.action_low.size)
        self.num_obs = int(np.prod(first.observation_space.shape))
        spec = getattr(first, "spec", None)
        self.max_episode_length = int(getattr(spec, "max_episode_steps", None) or 0)
        self.device = device
        self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long, device=device)
        self.cfg: dict[str, Any] = {
            "num_envs": num_envs,
            "seed": seed,
            "env_id": getattr(spec, "id", None),
        }
        self.total_env_steps = 0
        self.episodes_finished = 0
        observations = [env.reset(seed=env_seed(seed, i))[0] for i, env in enumerate(self.envs)]
        self._obs = self._pack(observations)

    @staticmethod
    def _check_spaces(env: gymnasium.Env) -> None:
        from gymnasium import spaces

        if not isinstance(env.action_space, spaces.Box):
            raise ValueError(f"the action space must be a gymnasium.spaces.Box, got {env.action_space}")
        if not (np.all(np.isfinite(env.action_space.low)) and np.all(np.isfinite(env.action_space.high))):
            raise ValueError(f"the action Box must have finite bounds, got {env.action_space}")
        if not isinstance(env.observation_space, spaces.Box):
            raise ValueError(
                f"the observation space must be a gymnasium.spaces.Box, got {env.observation_space}"
            )

    # The VecEnv interface ------------------------------------------------------------------------
    def get_observations(self) -> TensorDict:
        """The current observations: ``TensorDict({"policy": (N, obs_dim) float32}, batch_size=[N])``."""
        return self._obs

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict[str, Any]]:
        """Clip and apply one action per env, auto-resetting envs whose episode ended.

        Args:
            actions: (N, A) actions, any float dtype and device; clipped to the action ``Box``.

        Returns:
            observations: ``{"policy": (N, obs_dim) float32}``; for an env whose episode just ended, the
                first observation of its next episode.
            rewards: (N,) float32 rewards of this step.
            dones: (N,) float32, 1.0 where the episode ended (terminated or truncated).
            extras: ``{"time_outs": (N,) float32}``, 1.0 where it was truncated and not terminated.
        """
        clipped = self.clip(actions.detach().to("cpu", torch.float64).numpy().reshape(self.num_envs, -1))
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=np.float32)
        time_outs = np.zeros(self.num_envs, dtype=np.float32)
        observations = []
        for i, env in enumerate(self.envs):
            action = clipped[i].reshape(self._action_shape).astype(self._action_dtype, copy=False)
            obs, reward, terminated, truncated, _ = env.step(action)
            rewards[i] = reward
            if terminated or truncated:
                dones[i] = 1.0
                time_outs[i] = float(truncated and not terminated)
                obs, _ = env.reset()
                self.episodes_finished += 1
            observations.append(obs)
        self.total_env_steps += self.num_envs
        done_mask = torch.from_numpy(dones).to(self.device) > 0
        self.episode_length_buf += 1
        self.episode_length_buf[done_mask] = 0
        self._obs = self._pack(observations)
        extras = {"time_outs": torch.from_numpy(time_outs).to(self.device)}
        return (
            self._obs,
            torch.from_numpy(rewards).to(self.device),
            torch.from_numpy(dones).to(self.device),
            extras,
        )

    # Helpers -----------------------------------------------------------------------------------------
    def clip(self, actions: np.ndarray) -> np.ndarray:
        """Clip (N, A) or (A,) actions to the action ``Box`` bounds (float64 in, float64 out)."""
        return np.clip(actions, self.action_low, self.action_high)

    def close(self) -> None:
        """Close every env."""
        for env in self.envs:
            env.close()

    def _pack(self, observations: Sequence[np.ndarray]) -> TensorDict:
        stacked = np.stack([np.asarray(obs, dtype=np.float32).reshape(-1) for obs in observations])
        return TensorDict(
            {OBS_GROUP: torch.from_numpy(stacked).to(self.device)},
            batch_size=[self.num_envs],
            device=self.device,
        )
