"""The training loop of the Stable-Baselines3 API family: SB3 itself, and SBX, which implements SB3's API.

Importing this module imports neither torch nor any RL library; ``train`` does.

:class:`SB3APIAlgorithm` trains one cell, in env steps (one env, ``n_envs == 1``):

- ``torch.set_num_threads(context.num_threads)`` for the duration of ``train`` (restored afterwards);
- one env from ``context.make_env()``, wrapped by SB3 as usual (``Monitor`` + ``DummyVecEnv``);
- ``seed=context.seed`` for the model, which seeds Python's ``random``, numpy, torch, the action space and
  the env's first ``reset(seed=...)`` (SB3's ``set_random_seed`` and ``VecEnv.seed``);
- device: the ``device`` hyperparameter, or ``context.device`` when it is ``None`` (the default);
- the model is ``<library>.<model_class>`` (``stable_baselines3.SAC``, ``sbx.TD3``, ...) built from the
  hyperparameters named in ``passed_through`` plus ``net_arch``, seed and device;
- ``context.on_checkpoint(step, policy)`` exactly at each step of ``context.checkpoints``, with randomness
  isolated (see :mod:`synbench_sb3.checkpoints`), so evaluating never changes what training does.

A member of the family overrides the hooks where its library differs: ``_device`` (checks and thread
limits before the library is imported; returns the device the model runs on), ``_placed`` (a context the
model is built and trained in), ``_torch_device`` (torch's side of the model) and ``_emitter`` (the SB3
callback that hands out checkpoints). :mod:`synbench_sb3.sbx` is the second member.
"""

from __future__ import annotations

import contextlib
import importlib
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from synbench import (
    AgentInfo,
    AlgorithmBase,
    CheckpointCallback,
    InvalidParameterError,
    SynbenchError,
    TrainContext,
    continuous_action_problem,
)

if TYPE_CHECKING:  # pragma: no cover
    import gymnasium
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["OFF_POLICY_KEYS", "SACTraining", "SB3APIAlgorithm", "TD3Training"]

OFF_POLICY_KEYS = (
    "learning_rate",
    "buffer_size",
    "learning_starts",
    "batch_size",
    "tau",
    "gamma",
    "train_freq",
    "gradient_steps",
    "verbose",
)
"""Hyperparameters SAC and TD3 hand to the model class under their own names."""


class SB3APIAlgorithm(AlgorithmBase):
    """An algorithm trained through Stable-Baselines3's API: compatibility and the training loop.

    Hyperparameter defaults, listing and validation come from :class:`synbench.AlgorithmBase` and the
    subclass's ``hyperparameter_specs`` table (:mod:`synbench_sb3.hyperparameters`).

    Attributes:
        library: the module that provides the model class (``"stable_baselines3"``, ``"sbx"``).
        preferred_threads: the threads one cell trains fastest with (see the attribute).
        model_class: the model class's name in it (``"SAC"``, ``"TD3"``, ``"PPO"``).
        passed_through: hyperparameters handed to the model class as they are, under their own names.
    """

    library: ClassVar[str] = "stable_baselines3"
    model_class: ClassVar[str]
    passed_through: ClassVar[tuple[str, ...]]
    preferred_threads: ClassVar[int] = 1
    """One torch thread: torch's OpenMP pool spins while it waits, and with two threads on a shared 2-core
    machine SAC on HalfCheetah fell from 14-19 to 0.7-1.5 env steps/s (docs/scaling.md)."""

    def incompatibility(self, agent: AgentInfo, env: gymnasium.Env) -> str | None:
        """Return why this algorithm cannot drive ``env``, or ``None``.

        Needs a continuous action space: a ``gymnasium.spaces.Box`` with finite bounds (the policy
        squashes or clips its output to them).
        """
        return continuous_action_problem(
            self.name, agent.name, env.action_space, "it squashes actions into them"
        )

    def train(self, context: TrainContext) -> None:
        """Train for ``context.total_steps`` env steps, calling ``context.on_checkpoint`` on schedule.

        Raises:
            InvalidParameterError: for invalid hyperparameters.
            SynbenchError: if the env is incompatible (see :meth:`incompatibility`), or what ``_device``
                refuses (a missing library, a device the library cannot use).

        The schedule itself (strictly ascending ints in [0, total_steps], ending at ``total_steps``) is
        guaranteed by :class:`synbench.TrainContext`, which refuses any other with ``ValueError``.
        """
        hyperparameters = self.resolve_hyperparameters(context.hyperparameters)
        checkpoints = context.checkpoints
        device = self._device(hyperparameters["device"] or context.device, context.num_threads)

        import torch

        previous_threads = torch.get_num_threads()
        torch.set_num_threads(context.num_threads)
        env = context.make_env()
        try:
            reason = self.incompatibility(context.agent, env)
            if reason is not None:
                raise SynbenchError(reason)
            with self._placed(device):
                model = self._build(env, hyperparameters, context.seed, device)
                from synbench_sb3.scalars import forwarding_logger, silent_logger

                if context.logging:  # SB3's train/* values into the run's TensorBoard files
                    model.set_logger(forwarding_logger(context.log_scalar))
                else:  # no empty /tmp/SB3-<date-time> folder per cell
                    model.set_logger(silent_logger())
                emitter = self._emitter(checkpoints, context.on_checkpoint)
                logged = {"log_interval": 1} if context.logging else {}  # SB3 writes its log every episode
                model.learn(total_timesteps=context.total_steps, callback=emitter, **logged)
                if context.logging:  # the last update's values, recorded after SB3's last write
                    model.logger.dump(model.num_timesteps)
        finally:
            env.close()
            torch.set_num_threads(previous_threads)
        if emitter.emitted != list(checkpoints):  # pragma: no cover - would be a bug in the emitter
            raise RuntimeError(f"{self.name}: emitted checkpoints {emitter.emitted}, expected {checkpoints}")

    # --- the hooks a member of the family overrides -------------------------------------------------

    def _device(self, device: str, num_threads: int) -> Any:
        """The device the model runs on, for the synbench device string ``device``: torch's, as given."""
        return device

    def _placed(self, device: Any) -> contextlib.AbstractContextManager[Any]:
        """The context the model is built and trained in (none for torch: the device is a keyword)."""
        return contextlib.nullcontext()

    def _torch_device(self, device: Any) -> str:
        """The ``device`` keyword of the model class (torch's device)."""
        return device

    def _emitter(self, checkpoints: Sequence[int], on_checkpoint: CheckpointCallback) -> BaseCallback:
        """The SB3 callback that hands out the checkpoints (imports torch and SB3)."""
        from synbench_sb3.checkpoints import CheckpointEmitter

        return CheckpointEmitter(checkpoints, on_checkpoint)

    # --- building the model -----------------------------------------------------------------------------

    def _build(
        self, env: gymnasium.Env, hyperparameters: dict[str, Any], seed: int, device: Any
    ) -> BaseAlgorithm:
        from gymnasium import spaces

        model_class = getattr(importlib.import_module(self.library), self.model_class)
        dict_observations = isinstance(env.observation_space, spaces.Dict)
        return model_class(
            policy="MultiInputPolicy" if dict_observations else "MlpPolicy",
            env=env,
            **{key: hyperparameters[key] for key in self.passed_through},
            **self._special_kwargs(env, hyperparameters),
            policy_kwargs={"net_arch": hyperparameters["net_arch"]},
            seed=seed,
            device=self._torch_device(device),
        )

    def _special_kwargs(self, env: gymnasium.Env, hyperparameters: dict[str, Any]) -> dict[str, Any]:
        """Keywords of the model class that are not a hyperparameter passed through (none by default)."""
        return {}


class SACTraining(SB3APIAlgorithm):
    """Soft Actor-Critic through SB3's API: the model class ``SAC`` and its keywords."""

    model_class: ClassVar[str] = "SAC"
    passed_through: ClassVar[tuple[str, ...]] = (*OFF_POLICY_KEYS, "ent_coef", "target_entropy")

    def check_hyperparameters(
        self, agent: AgentInfo, env: gymnasium.Env, hyperparameters: dict[str, Any]
    ) -> None:
        """Refuse, before anything trains, a target entropy that no policy on this agent can reach.

        SAC's squashed Gaussian lives in the normalised action box (-1, 1)^A, whose largest differential
        entropy is the uniform distribution's, A·ln 2 nats. With a learned α (``ent_coef`` 'auto…') and
        ``target_entropy`` above that, the temperature loss pushes α up at every gradient step, without
        bound, and training drowns in entropy; a fixed α ignores ``target_entropy``.

        Raises:
            InvalidParameterError: at key ``target_entropy``, naming the agent's bound.
        """
        target = hyperparameters.get("target_entropy", "auto")
        if target == "auto" or not str(hyperparameters.get("ent_coef", "auto")).startswith("auto"):
            return
        actions = int(np.prod(env.action_space.shape))
        ceiling = actions * math.log(2.0)
        if float(target) > ceiling:
            raise InvalidParameterError(
                f"{target!r} exceeds the largest entropy a policy on the {actions} actions of agent "
                f"'{agent.name}' can have ({actions}·ln 2 = {ceiling:.3g} nats, the uniform distribution's), "
                f"so the learned α would grow without bound; give a target <= {ceiling:.3g} ('auto' is "
                f"−{actions}), or a fixed ent_coef",
                key=("target_entropy",),
            )


class TD3Training(SB3APIAlgorithm):
    """Twin Delayed DDPG through SB3's API: the model class ``TD3``, its keywords and its action noise.

    Exploration adds N(0, ``action_noise_std``²) to the normalised action (clipped to [-1, 1]; none when
    the std is 0); target smoothing noise N(0, ``target_policy_noise``²) clipped to ±``target_noise_clip``.
    """

    model_class: ClassVar[str] = "TD3"
    passed_through: ClassVar[tuple[str, ...]] = (
        *OFF_POLICY_KEYS,
        "target_policy_noise",
        "target_noise_clip",
        "policy_delay",
    )

    def _special_kwargs(self, env: gymnasium.Env, hyperparameters: dict[str, Any]) -> dict[str, Any]:
        """SB3's ``NormalActionNoise`` of std ``action_noise_std`` per action dimension."""
        from stable_baselines3.common.noise import NormalActionNoise

        std = hyperparameters["action_noise_std"]
        shape = env.action_space.shape
        noise = NormalActionNoise(mean=np.zeros(shape), sigma=np.full(shape, std)) if std > 0 else None
        return {"action_noise": noise}
