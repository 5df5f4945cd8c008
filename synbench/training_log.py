"""What a cell's training reports while it runs: episodic returns and lengths, and the algorithm's scalars.

Used only when a run logs (``synbench run --tensorboard`` / ``--log-dir``; ``CellJob.log_training``).
:class:`TrainingLog` collects ``(tag, env step, value)`` entries in the worker; the cell runner sends the
entries gathered since the previous checkpoint with that checkpoint's
:class:`~synbench.execution.cell_messages.CheckpointDone` (``training``), so they reach the driver — and its
TensorBoard event files — the way every other result does, with no storage shared with the worker.

Two sources:

- **the training env**, for every algorithm and without its cooperation: each env that
  ``TrainContext.make_env`` builds counts its steps (:func:`episode_statistics`) over
  all of them (the env steps of synbench's schedule, summed over vectorised envs) and logs
  ``train/episode_return`` (the sum of the env's rewards over the episode) and ``train/episode_length``
  (env steps) when an episode ends (``terminated`` or ``truncated``) at x = that count;
- **the algorithm**, through ``TrainContext.log_scalar(tag, value, step)`` (losses, entropy coefficients:
  ``train/<name>`` by convention), a no-op when the run does not log.

The counting passes every observation, reward, flag and info through unchanged, so a logged training is
the same training as an unlogged one (tests/test_training_log.py checks it on SB3 SAC).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

TrainingScalar = tuple[str, int, float]
"""One logged value: (tag, env steps of training when it was logged, value)."""

EPISODE_RETURN = "train/episode_return"
EPISODE_LENGTH = "train/episode_length"


def no_log(tag: str, value: float, step: int) -> None:
    """The ``TrainContext.log_scalar`` of a run that does not log: does nothing."""


class TrainingLog:
    """The entries of one cell's training, handed over (and forgotten) at each checkpoint."""

    def __init__(self) -> None:
        self.env_steps = 0
        self._entries: list[TrainingScalar] = []

    def log_scalar(self, tag: str, value: float, step: int) -> None:
        """Keep ``value`` under ``tag`` at ``step`` env steps (non-finite values and bad tags are dropped)."""
        try:
            number = float(value)
        except (TypeError, ValueError):
            return
        if isinstance(tag, str) and tag and math.isfinite(number):
            self._entries.append((tag, int(step), number))

    def take(self) -> tuple[TrainingScalar, ...]:
        """The entries since the last call, in the order they were logged."""
        entries, self._entries = tuple(self._entries), []
        return entries

    def counting(self, make_env: Callable[[], Any]) -> Callable[[], Any]:
        """``make_env`` whose envs report their episodes to this log (see :func:`episode_statistics`)."""

        def make_logged_env() -> Any:
            return episode_statistics(make_env(), self)

        return make_logged_env


def episode_statistics(env: Any, log: TrainingLog) -> Any:
    """``env``, counting its steps into ``log`` and logging each episode's return and length there.

    The counting is installed on the env object itself: its ``step`` and ``reset`` become closures around
    the originals, which they call with the same arguments and whose results they return unchanged. So
    the env keeps its type, its wrapper chain, ``unwrapped``, ``spec`` and its capabilities — all that
    Gymnasium, an algorithm (SB3 wraps it in ``Monitor``) or the core checks of it — and the core needs no
    Gymnasium import. At the end of an episode (``terminated`` or ``truncated``) it logs
    ``train/episode_return`` (the sum of the rewards) and ``train/episode_length`` (env steps) at
    ``log.env_steps``, the steps of every env of the log so far.

    An env that refuses new attributes (``__slots__``, a frozen class) is returned as it is, with a
    warning: its training runs as without ``--tensorboard``, and its episodes are not logged.
    """
    inner_step, inner_reset = env.step, env.reset
    episode = {"return": 0.0, "length": 0}

    def reset(*args: Any, **kwargs: Any) -> Any:
        episode["return"], episode["length"] = 0.0, 0
        return inner_reset(*args, **kwargs)

    def step(action: Any) -> Any:
        result = inner_step(action)
        _observation, reward, terminated, truncated, _info = result
        log.env_steps += 1
        episode["return"] += float(reward)
        episode["length"] += 1
        if terminated or truncated:
            log.log_scalar(EPISODE_RETURN, episode["return"], log.env_steps)
            log.log_scalar(EPISODE_LENGTH, episode["length"], log.env_steps)
            episode["return"], episode["length"] = 0.0, 0
        return result

    try:
        env.step = step
        try:
            env.reset = reset
        except (AttributeError, TypeError):
            env.step = inner_step  # half a count would log wrong episodes: none
            raise
    except (AttributeError, TypeError) as refusal:
        warnings.warn(
            f"the training env {type(env).__name__} does not take the episode count ({refusal}): "
            "its training episodes are not logged",
            RuntimeWarning,
            stacklevel=2,
        )
    return env
