"""What a value of a suite file means as a setting: when two are one setting, and how an error shows one.

Pure functions on the plain values TOML gives (numbers, strings, booleans, lists, tables); used by the
suite model (a sweep's values must be distinct settings) and by :mod:`synbench.config.overlay` (a
clearing value).
"""

from __future__ import annotations

from typing import Any


def same_value(a: Any, b: Any) -> bool:
    """Whether two TOML values are one setting.

    Equal values of one type, numbers by value (``100`` and ``100.0``), never a boolean and a number
    (``true`` and ``1``); lists and tables element by element (a list and a tuple alike: a plugin's
    resolved value may be a tuple where the file gave a list).
    """
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return a == b
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_value(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


def first_repeat(values: list[Any]) -> tuple[int, int] | None:
    """``(earlier, later)``: the first pair of positions holding one setting (:func:`same_value`), if any."""
    for later, value in enumerate(values):
        for earlier in range(later):
            if same_value(values[earlier], value):
                return earlier, later
    return None


def short_repr(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to about ``limit`` characters (an error line stays one short line)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 5] + " …" + text[-2:]
