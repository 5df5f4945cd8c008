"""The guarantees of a checkpoint schedule, which every algorithm may rely on (re-exported by synbench.api).

Pure: the standard library only, below every module that hands out or receives a schedule
(``synbench.api.TrainContext``, ``synbench.execution.cell.Schedule``).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


def checked_schedule(total_steps: Any, checkpoints: Any, owner: str) -> tuple[int, ...]:
    """``checkpoints`` as a tuple of ints, if it is a valid schedule for a budget of ``total_steps``.

    The guarantees every algorithm may rely on: ``total_steps`` is an int >= 0, and ``checkpoints`` a
    non-empty, strictly ascending sequence of ints >= 0 (env steps) ending at ``total_steps``.

    Raises:
        ValueError: naming ``owner`` and the broken guarantee.
    """
    import itertools
    import numbers

    def is_int(value: Any) -> bool:
        return isinstance(value, numbers.Integral) and not isinstance(value, bool)

    if not is_int(total_steps) or total_steps < 0:
        raise ValueError(f"{owner}: total_steps must be an int >= 0 (env steps); got {total_steps!r}")
    if isinstance(checkpoints, str | bytes) or not isinstance(checkpoints, Iterable):
        raise ValueError(f"{owner}: checkpoints must be a tuple of env steps; got {checkpoints!r}")
    steps = tuple(checkpoints)
    problem = None
    if not steps:
        problem = "it is empty"
    elif not all(is_int(step) for step in steps):
        problem = "not every entry is an int"
    elif steps[0] < 0:
        problem = "it starts below 0"
    elif any(b <= a for a, b in itertools.pairwise(steps)):
        problem = "it is not strictly ascending"
    elif steps[-1] != total_steps:
        problem = f"it does not end at total_steps {total_steps}"
    if problem is not None:
        raise ValueError(
            f"{owner}: checkpoints must be strictly ascending env steps (ints) in [0, {total_steps}] "
            f"ending at total_steps {total_steps}, but {problem}: got {list(steps)}."
        )
    return tuple(int(step) for step in steps)
