"""The standard kinds of parameter values (type checks) and :func:`parameter`, a typed ParameterSpec.

A kind is a name (``"int"``, ``"number"``, ...) for a pair: the words that messages use (``"an integer"``)
and a type check that returns the value to use or raises ``TypeError``. :func:`parameter` looks the kind
up and returns a :class:`~synbench.api.ParameterSpec` that checks it; agents and algorithms declare their
parameters this way (``synbench.hyperparameter`` is the same function under the name algorithms use)::

    from synbench import parameter

    SPECS = (
        parameter("dof", 6, "int", "number of motors", choices=(2, 3, 4, 5, 6)),
        parameter("mass_scale", 1.0, "number", "factor on every mass", minimum=0.0, exclusive_minimum=True),
    )

Only the standard library and synbench's API are imported here.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from typing import Any

from synbench.api import ParameterSpec

TypeCheck = Callable[[Any], Any]
"""Returns the value to use (possibly normalised, e.g. ``1e6`` → ``1000000``) or raises ``TypeError``."""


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
    """Accept an int or a finite float (not a bool, not a string); return it as a float."""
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


class KeyedTypeError(TypeError):
    """A type check's refusal of one element of a list or table: ``key`` says which (indices, keys).

    :meth:`synbench.ParameterSpec.check` names it in the message and the error's key path.
    """

    def __init__(self, key: tuple[str | int, ...]) -> None:
        super().__init__(key)
        self.key = tuple(key)


def layers(value: Any) -> list[int]:
    """Accept a non-empty list of positive layer widths; return a new list of ints."""
    if isinstance(value, str | bytes) or not isinstance(value, list | tuple) or not value:
        raise TypeError
    widths = []
    for index, width in enumerate(value):
        try:
            widths.append(integer(width))
        except TypeError:
            raise KeyedTypeError((index,)) from None
        if widths[-1] < 1:
            raise KeyedTypeError((index,))
    return widths


DEVICE_PATTERN = re.compile(r"(cpu|mps|cuda(:[0-9]{1,3})?)")
"""The torch devices a suite may name (checked without importing torch)."""
DEVICE_WORDS = "'cpu', 'cuda', 'cuda:N' (N a GPU index) or 'mps'"


def is_device(value: Any) -> bool:
    """Whether ``value`` is a torch device string synbench accepts: ``cpu``, ``cuda``, ``cuda:N``, ``mps``."""
    return isinstance(value, str) and DEVICE_PATTERN.fullmatch(value) is not None


def device(value: Any) -> str | None:
    """Accept ``None`` (use ``TrainContext.device``) or ``cpu``, ``cuda``, ``cuda:N`` or ``mps``."""
    if value is None:
        return None
    if not is_device(value):
        raise TypeError
    return value


KINDS: dict[str, tuple[str, TypeCheck]] = {
    "int": ("an integer", integer),
    "number": ("a number", number),
    "bool": ("true or false", boolean),
    "str": ("a string", string),
    "layers": ("a non-empty list of positive integers", layers),
    "device": (f"None or a torch device string: {DEVICE_WORDS}", device),
}
"""The standard kinds: name → (words for messages, type check). Plugins may pass their own."""


def parameter(
    name: str,
    default: Any,
    kind: str,
    description: str,
    kinds: Mapping[str, tuple[str, TypeCheck]] = KINDS,
    **limits: Any,
) -> ParameterSpec:
    """Describe one parameter whose values must be of ``kind``.

    Args:
        name: its key in suite files.
        default: its default value.
        kind: a key of ``kinds`` (``"int"``, ``"number"``, ``"bool"``, ``"str"``, ``"layers"``, ``"device"``).
        description: one line for listings and docs.
        kinds: the kinds to look ``kind`` up in (:data:`KINDS` plus a plugin's own).
        **limits: ``minimum``, ``maximum``, ``exclusive_minimum`` or ``choices`` of the ParameterSpec.

    Raises:
        KeyError: for a ``kind`` that is not in ``kinds`` (a mistake in the plugin, not the suite).
    """
    try:
        words, convert = kinds[kind]
    except KeyError:
        known = ", ".join(kinds)
        raise KeyError(f"parameter '{name}': unknown kind {kind!r}; known kinds: {known}") from None
    return ParameterSpec(name, default, description, **limits, kind=words, convert=convert)
