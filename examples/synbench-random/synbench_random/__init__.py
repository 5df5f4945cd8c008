"""synbench-random: a uniform-random reference policy and an action-jerk metric (an example plugin)."""

from __future__ import annotations

from synbench import Register, hookimpl
from synbench_random.jerk import ActionJerk
from synbench_random.random_policy import UniformRandom

__all__ = ["ActionJerk", "UniformRandom", "register_algorithms", "register_metrics"]

__version__ = "0.1.0"


@hookimpl
def register_algorithms(register: Register) -> None:
    """Register the ``random`` algorithm."""
    register(UniformRandom())


@hookimpl
def register_metrics(register: Register) -> None:
    """Register the ``action_jerk`` metric."""
    register(ActionJerk())
