"""SB3's training scalars into ``TrainContext.log_scalar``: an SB3 logger whose one output is synbench's log.

SB3 records ``train/actor_loss``, ``train/critic_loss``, ``train/ent_coef``, ``train/learning_rate``, …
as it trains and writes them (``dump``) every ``log_interval`` episodes, at ``num_timesteps`` env steps.
:func:`forwarding_logger` is an ``stable_baselines3.common.logger.Logger`` without a folder whose only
output passes each numeric ``train/*`` value on, so the values reach the run's TensorBoard files through
the cell's messages (synbench.training_log) rather than through files the worker writes. ``rollout/*``
and ``time/*`` are left out: the core logs the training env's episodes itself, and wall times are the
driver's.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from typing import Any

from stable_baselines3.common.logger import KVWriter, Logger

FORWARDED_PREFIX = "train/"


class ForwardingWriter(KVWriter):
    """An SB3 output format that hands every numeric ``train/*`` value to ``log_scalar(tag, value, step)``."""

    def __init__(self, log_scalar: Callable[[str, float, int], None]) -> None:
        self.log_scalar = log_scalar

    def write(
        self, key_values: dict[str, Any], key_excluded: dict[str, tuple[str, ...]], step: int = 0
    ) -> None:
        """Pass on the numeric ``train/*`` values of one SB3 ``dump`` at ``step`` env steps."""
        for key, value in key_values.items():
            number = scalar(value) if key.startswith(FORWARDED_PREFIX) else None
            if number is not None:
                self.log_scalar(key, number, int(step))

    def close(self) -> None:
        """Nothing to close: the log belongs to the cell."""


def scalar(value: Any) -> float | None:
    """``value`` as one float: a real number, or a one-element array or tensor (numpy, torch, JAX).

    ``None`` for anything else: a boolean, a string, an array of several values, a video or figure.
    """
    if isinstance(value, bool):
        return None
    if isinstance(value, numbers.Real):
        return float(value)
    item = getattr(value, "item", None)
    if not callable(item):
        return None
    try:
        number = item()  # a one-element array's value; several elements raise
    except (ValueError, RuntimeError, TypeError):
        return None
    return float(number) if isinstance(number, numbers.Real) and not isinstance(number, bool) else None


def silent_logger() -> Logger:
    """An SB3 logger that writes nowhere.

    Without one, every ``learn`` makes an empty ``SB3-<date-time>`` folder in the system's temporary
    directory (SB3's ``configure_logger``).
    """
    return Logger(folder=None, output_formats=[])


def forwarding_logger(log_scalar: Callable[[str, float, int], None]) -> Logger:
    """An SB3 logger for ``model.set_logger`` whose values go to ``log_scalar`` (and nowhere else)."""
    return Logger(folder=None, output_formats=[ForwardingWriter(log_scalar)])
