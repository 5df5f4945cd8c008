"""The `gymnasium` agent's performance measure (its parameter ``performance``) and its automatic window.

``performance`` is one of::

    performance = "distance"                       # Σ v_x·dt (m) from info["x_velocity"] (the default)
    performance = "return"                         # the undiscounted return Σ r_t of the env's reward
    performance = "success"                        # success rate: info["is_success"] or info["success"]
    performance = { kind = "success", key = "goal_achieved" }     # another flag of the env's info
    performance = { kind = "info", key = "reward_dist", direction = "higher", reduce = "mean" }

and becomes the core's performance kind (``AgentInfo.performance``, docs/metrics.md §4): ``distance``,
``return``, ``success``, and for a named ``info`` value ``score`` (``direction = "higher"``) or ``cost``
(``"lower"``). A success flag or a named value reaches the core as the ``task_score`` signal after every
step (:class:`synbench_gymnasium.env.SynbenchSignals`): the flag at that step, or the value itself
(``reduce = "final"``), its mean or its sum over the rollout so far; the core reads it after the rollout's
last step.

The window parameters ``window_start`` and ``window_length`` default to ``"auto"``: the locomotion
defaults (start 200, length 500) where the env's episode (``env.spec.max_episode_steps``) holds them or has
no limit, else from the episode length E: start E // 5, to the episode's end (:func:`auto_window`).

Only the standard library, numpy and synbench's public API are imported here.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from synbench import InvalidParameterError, check_int

__all__ = [
    "AUTO",
    "KINDS",
    "REDUCTIONS",
    "SUCCESS_KEYS",
    "PerformanceChoice",
    "auto_window",
    "check_performance",
    "choice",
    "is_number",
    "length_or_auto",
    "start_or_auto",
]

OWNER = "agent 'gymnasium'"
KINDS = ("distance", "return", "success", "info")
"""What ``performance`` may name (a string, or a table's ``kind``)."""
SUCCESS_KEYS = ("is_success", "success")
"""The success flags looked for in the env's ``info``, in this order (Gymnasium-Robotics' goal envs report
``is_success``, its Adroit hands and Meta-World ``success``)."""
REDUCTIONS = ("final", "mean", "sum")
"""How a named ``info`` value becomes the rollout's: its value after the last step, or its mean or sum over
the rollout's steps."""
DIRECTIONS = ("higher", "lower")
_TABLE_KEYS = {
    "distance": ("kind",),
    "return": ("kind",),
    "success": ("kind", "key"),
    "info": ("kind", "key", "direction", "reduce"),
}
VALID = (
    "'distance', 'return', 'success', { kind = \"success\", key = \"<info flag>\" } or { kind = \"info\", "
    'key = "<info key>", direction = "higher" or "lower", reduce = "final", "mean" or "sum" }'
)

AUTO = "auto"
LOCOMOTION_WINDOW = (200, 500)
"""The window (start, length) of the locomotion tasks, kept wherever an episode holds it."""


def _refuse(message: str, *key: str) -> InvalidParameterError:
    return InvalidParameterError(f"{OWNER}: {message}", key)


def _hint(word: str, valid: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(word, valid, n=1)
    return f" Did you mean {close[0]!r}?" if close else ""


def check_performance(value: Any) -> str | dict[str, str]:
    """The type check of parameter ``performance``: a kind's name, or a table (returned with defaults).

    Raises:
        TypeError: neither a string nor a table.
        InvalidParameterError: an unknown kind, a table key that the kind does not take, a missing or
            invalid ``key``, ``direction`` or ``reduce`` (the key of the bad value in ``key``).
    """
    if isinstance(value, str):
        if value not in KINDS or value == "info":
            extra = " (a named info value needs a table: its key and direction)" if value == "info" else ""
            raise _refuse(
                f"invalid value {value!r} for parameter 'performance'{extra}; valid: {VALID}."
                + _hint(value, KINDS[:3])
            )
        return value
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise TypeError
    return _check_table(value)


def _check_table(value: Mapping[str, Any]) -> dict[str, str]:
    """A ``performance`` table, checked key by key, with the defaults of its kind filled in."""
    kind = value.get("kind")
    if not isinstance(kind, str) or kind not in KINDS:
        raise _refuse(
            f"invalid value {kind!r} for performance.kind; valid: {', '.join(repr(k) for k in KINDS)}."
            + (_hint(kind, KINDS) if isinstance(kind, str) else ""),
            "kind",
        )
    for key in value:
        if key not in _TABLE_KEYS[kind]:
            raise _refuse(
                f"performance kind {kind!r} takes no key {key!r}; its keys: {', '.join(_TABLE_KEYS[kind])}",
                key,
            )
    table = {"kind": kind}
    if kind in ("success", "info"):
        name = value.get("key", None if kind == "success" else "")
        if name is not None and (not isinstance(name, str) or not name):
            raise _refuse(
                f"performance.key must name a key of the env's info (a non-empty string), got {name!r}", "key"
            )
        if name is not None:
            table["key"] = name
    if kind == "info":
        for field, valid, default in (("direction", DIRECTIONS, None), ("reduce", REDUCTIONS, "final")):
            given = value.get(field, default)
            if given not in valid:
                words = ", ".join(repr(v) for v in valid)
                got = "nothing" if given is None else repr(given)
                raise _refuse(f"performance.{field} must be one of {words}, got {got}", field)
            table[field] = given
    return table


@dataclass(frozen=True)
class PerformanceChoice:
    """A resolved ``performance``: what the core measures and what the wrapper reports.

    Attributes:
        kind: ``"distance"``, ``"return"``, ``"success"`` or ``"info"``.
        key: the ``info`` key of a success flag or a named value (``None``: distance, return, or a success
            flag to be found among :data:`SUCCESS_KEYS`).
        direction: a named value's better direction (``"higher"``/``"lower"``).
        reduce: a named value's reduction over the rollout (:data:`REDUCTIONS`).
    """

    kind: str
    key: str | None = None
    direction: str | None = None
    reduce: str = "final"

    @property
    def agent_kind(self) -> str:
        """The core's performance kind: ``distance``, ``return``, ``success``, ``score`` or ``cost``."""
        if self.kind == "info":
            return "score" if self.direction == "higher" else "cost"
        return self.kind

    @property
    def score_mode(self) -> str | None:
        """What the wrapper reports as ``task_score``: ``"flag"``, a reduction, or ``None`` (nothing)."""
        if self.kind == "success":
            return "flag"
        return self.reduce if self.kind == "info" else None


def choice(value: str | Mapping[str, str], info_keys: Mapping[str, bool], env_id: str) -> PerformanceChoice:
    """Resolve a checked ``performance`` against the env's probed ``info`` (key → numeric scalar or not).

    Raises:
        InvalidParameterError: a success flag the env does not report, or a named key that it does not
            report as a number (listing the numeric keys it does report).
    """
    table = {"kind": value} if isinstance(value, str) else dict(value)
    kind = table["kind"]
    numeric = sorted(k for k, is_number in info_keys.items() if is_number)
    reported = ", ".join(repr(k) for k in numeric) or "none"
    if kind == "success":
        key = table.get("key") or next((k for k in SUCCESS_KEYS if info_keys.get(k)), None)
        if key is None or not info_keys.get(key):
            looked = (
                f"info[{table['key']!r}]"
                if table.get("key")
                else " nor ".join(f"info[{k!r}]" for k in SUCCESS_KEYS)
            )
            raise _refuse(
                f"performance 'success' reads a success flag, but env '{env_id}' reports no {looked} after a "
                f"step (its numeric info keys: {reported}); name its flag with performance = {{ kind = "
                '"success", key = "..." }, or choose \'return\'',
                *(("performance", "key") if table.get("key") else ("performance",)),
            )
        return PerformanceChoice("success", key)
    if kind == "info":
        key = table["key"]
        if not info_keys.get(key):
            what = "as a number" if key in info_keys else ""
            raise _refuse(
                f"performance.key {key!r}: env '{env_id}' reports no info[{key!r}] {what} after a step "
                f"(its numeric info keys: {reported})".replace("  ", " "),
                "performance",
                "key",
            )
        return PerformanceChoice("info", key, table["direction"], table["reduce"])
    return PerformanceChoice(kind)


def _steps_or_auto(value: Any, minimum: int) -> int | str:
    if value == AUTO:
        return AUTO
    number = check_int(value)  # raises TypeError for a bool, a string or a fraction
    if number < minimum:
        raise TypeError
    return number


def start_or_auto(value: Any) -> int | str:
    """The type check of ``window_start``: an integer >= 0, or ``"auto"``."""
    return _steps_or_auto(value, 0)


def length_or_auto(value: Any) -> int | str:
    """The type check of ``window_length``: an integer >= 1, or ``"auto"``."""
    return _steps_or_auto(value, 1)


def auto_window(start: int | str, length: int | str, episode_steps: int | None) -> tuple[int, int]:
    """The window (start, length) in env steps, its ``"auto"`` parts chosen from the episode length E.

    Where the env has no episode limit or E >= 700, ``"auto"`` is the locomotion default (start 200,
    length 500: E/5 and E/2 of the 1000-step MuJoCo tasks); on a shorter episode the start is E // 5 and
    the window runs to the episode's end. An automatic length after a given start runs to the end where
    500 steps would pass it.

    Raises:
        InvalidParameterError: a given start at or after the episode's end, with an automatic length.
    """
    default_start, default_length = LOCOMOTION_WINDOW
    held = episode_steps is None or episode_steps >= default_start + default_length
    chosen_start = start if start != AUTO else (default_start if held else int(episode_steps) // 5)
    if length != AUTO:
        return int(chosen_start), int(length)
    if episode_steps is None or chosen_start + default_length <= episode_steps:
        return int(chosen_start), default_length
    if chosen_start >= episode_steps:
        raise _refuse(
            f"window_start = {chosen_start} is at or after the end of the env's {episode_steps}-step "
            f"episode (env.spec.max_episode_steps); choose a start below {episode_steps}, or 'auto'",
            "window_start",
        )
    return int(chosen_start), int(episode_steps) - int(chosen_start)


def is_number(value: Any) -> bool:
    """Whether an ``info`` value is a finite real scalar (a bool counts: a flag)."""
    try:
        array = np.asarray(value)
    except Exception:  # pragma: no cover - an object numpy cannot hold
        return False
    if array.shape != ():
        return False
    if array.dtype == bool:
        return True
    real = np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)
    return bool(real) and math.isfinite(float(array))
