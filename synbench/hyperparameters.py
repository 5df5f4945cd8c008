"""Typed hyperparameter tables for algorithm plugins: defaults, descriptions, type checks, validation.

An algorithm describes each hyperparameter once — name, default, description, range or choices and what
type it must be — and gets synbench's standard messages for unknown keys ("did you mean"), wrong types
and values out of range::

    from synbench.hyperparameters import hyperparameter, resolve

    TABLE = (
        hyperparameter("learning_rate", 3e-4, "number", "Adam step size", minimum=0.0),
        hyperparameter("net_arch", [256, 256], "layers", "hidden layer widths"),
    )
    resolve(TABLE, {"learning_rate": 1e-3}, "algorithm 'mine'")

Only the standard library and synbench's API are imported here.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from synbench.api import ParameterSpec
from synbench.errors import InvalidParameterError, did_you_mean

Checker = Callable[[Any], Any]
"""Returns the value to use (possibly normalised, e.g. ``1e6`` → ``1000000``) or raises ``TypeError``."""


@dataclass(frozen=True)
class Hyperparameter:
    """One hyperparameter: its :class:`~synbench.api.ParameterSpec` and a type check.

    Attributes:
        spec: name, default, description and numeric range or choices (checked by ``ParameterSpec.check``).
        kind: what the value must be, in words, for error messages (e.g. ``"an integer"``).
        convert: checks the type and returns the value to use; raises ``TypeError`` if it is wrong.
    """

    spec: ParameterSpec
    kind: str
    convert: Checker


# --------------------------------------------------------------------------------------------------
# Type checks
# --------------------------------------------------------------------------------------------------
def integer(value: Any) -> int:
    """Accept an int, or an integral float such as TOML's ``1e6``; reject bools and everything else."""
    if isinstance(value, bool):
        raise TypeError
    if isinstance(value, int):
        return value
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        return int(value)
    raise TypeError


def number(value: Any) -> float:
    """Accept an int or a finite float (not a bool, not a string)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise TypeError
    return float(value)


def boolean(value: Any) -> bool:
    """Accept ``True`` or ``False`` only (not 0/1, not ``"true"``)."""
    if not isinstance(value, bool):
        raise TypeError
    return value


def string(value: Any) -> str:
    """Accept a string (its choices are checked by the spec)."""
    if not isinstance(value, str):
        raise TypeError
    return value


def layers(value: Any) -> list[int]:
    """Accept a non-empty list of positive layer widths."""
    if isinstance(value, str | bytes) or not isinstance(value, list | tuple) or not value:
        raise TypeError
    widths = [integer(width) for width in value]
    if any(width < 1 for width in widths):
        raise TypeError
    return widths


def device(value: Any) -> str | None:
    """Accept ``None`` (use ``TrainContext.device``) or a non-empty torch device string."""
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise TypeError
    return value


KINDS: dict[str, tuple[str, Checker]] = {
    "int": ("an integer", integer),
    "number": ("a number", number),
    "bool": ("true or false", boolean),
    "str": ("a string", string),
    "layers": ("a non-empty list of positive integers", layers),
    "device": ("None or a torch device string such as 'cpu' or 'cuda:0'", device),
}
"""The standard kinds: name → (words for messages, type check). Plugins may pass their own."""


def hyperparameter(
    name: str,
    default: Any,
    kind: str,
    description: str,
    kinds: Mapping[str, tuple[str, Checker]] = KINDS,
    **limits: Any,
) -> Hyperparameter:
    """Describe one hyperparameter.

    Args:
        name: its key in suite files.
        default: its default value.
        kind: a key of ``kinds`` (``"int"``, ``"number"``, ``"bool"``, ``"str"``, ``"layers"``, ``"device"``).
        description: one line for listings and docs.
        kinds: the kinds to look ``kind`` up in (:data:`KINDS` plus a plugin's own).
        **limits: ``minimum``, ``maximum``, ``exclusive_minimum`` or ``choices`` of the ParameterSpec.
    """
    words, convert = kinds[kind]
    return Hyperparameter(ParameterSpec(name, default, description, **limits), words, convert)


def defaults(table: tuple[Hyperparameter, ...]) -> dict[str, Any]:
    """Return a fresh ``{name: default}`` dict (lists copied, so callers may mutate it)."""
    return {item.spec.name: copy.deepcopy(item.spec.default) for item in table}


def resolve(table: tuple[Hyperparameter, ...], given: Mapping[str, Any], owner: str) -> dict[str, Any]:
    """Merge ``given`` over the defaults of ``table`` and validate every value.

    Args:
        table: the algorithm's hyperparameters.
        given: values from a suite (may be partial or already merged with the defaults).
        owner: who is configured, for messages, e.g. ``"algorithm 'sac'"``.

    Returns:
        A new dict with one (type-normalised) entry per hyperparameter.

    Raises:
        InvalidParameterError: for an unknown key (with a "did you mean" hint and the valid keys), a
            value of the wrong type, or a value out of range.
    """
    valid = {item.spec.name: item for item in table}
    unknown = sorted(set(given) - set(valid))
    if unknown:
        raise InvalidParameterError(
            f"{owner}: unknown hyperparameter '{unknown[0]}'.{did_you_mean(unknown[0], valid)} "
            f"Valid hyperparameters: {', '.join(sorted(valid))}."
        )
    resolved: dict[str, Any] = {}
    for name, item in valid.items():
        value = given.get(name, item.spec.default)
        try:
            converted = item.convert(value)
        except TypeError:
            raise InvalidParameterError(
                f"{owner}: hyperparameter '{name}' must be {item.kind}{_range_words(item.spec)}; "
                f"got {value!r} ({type(value).__name__})."
            ) from None
        resolved[name] = item.spec.check(converted, owner)  # numeric range / choices
    return resolved


def _range_words(spec: ParameterSpec) -> str:
    words = spec.valid_values()
    return "" if words == "any value" else f" ({words})"
