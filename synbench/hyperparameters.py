"""Typed hyperparameter tables for algorithm plugins: defaults, descriptions, type checks, validation.

An algorithm describes each hyperparameter once — name, default, description, range or choices and what
type it must be — and gets synbench's standard messages for unknown keys ("did you mean"), wrong types
and values out of range::

    from synbench import hyperparameter, resolve_hyperparameters

    TABLE = (
        hyperparameter("learning_rate", 3e-4, "number", "Adam step size", minimum=0.0),
        hyperparameter("net_arch", [256, 256], "layers", "hidden layer widths"),
    )
    resolve_hyperparameters(TABLE, {"learning_rate": 1e-3}, "algorithm 'mine'")

A table is a tuple of :class:`~synbench.api.ParameterSpec` (the same specs agents use; ``hyperparameter``
fills in their type check), so :class:`synbench.AlgorithmBase` can hold one as a class attribute. The
names of this module (``hyperparameter``, ``resolve``, ``defaults``, ``KINDS``, the type checks) keep
working; plugins import the top-level names of :mod:`synbench` instead.

Only the standard library and synbench's API are imported here.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from synbench.api import ParameterSpec, resolve_parameters
from synbench.deprecation import warn_deprecated
from synbench.parameter_kinds import (
    KINDS,
    TypeCheck,
    boolean,
    device,
    integer,
    layers,
    number,
    parameter,
    string,
)

__all__ = [
    "KINDS",
    "Checker",
    "Hyperparameter",
    "boolean",
    "defaults",
    "device",
    "hyperparameter",
    "integer",
    "layers",
    "number",
    "resolve",
    "string",
]

Checker = TypeCheck
"""Returns the value to use (possibly normalised, e.g. ``1e6`` → ``1000000``) or raises ``TypeError``."""

hyperparameter = parameter
"""``hyperparameter(name, default, kind, description, kinds=KINDS, **limits) -> ParameterSpec``: one typed
hyperparameter (see :func:`synbench.parameter_kinds.parameter`)."""


@dataclass(frozen=True)
class Hyperparameter:
    """Deprecated: a :class:`~synbench.api.ParameterSpec` and a type check, held side by side.

    :func:`hyperparameter` now returns one ParameterSpec with ``kind`` and ``convert`` set; build that
    instead. Tables that still hold these objects keep working in :func:`resolve` and :func:`defaults`.

    Attributes:
        spec: name, default, description and numeric range or choices (checked by ``ParameterSpec.check``).
        kind: what the value must be, in words, for error messages (e.g. ``"an integer"``).
        convert: checks the type and returns the value to use; raises ``TypeError`` if it is wrong.
    """

    spec: ParameterSpec
    kind: str
    convert: Checker

    def __post_init__(self) -> None:
        warn_deprecated(
            "synbench.hyperparameters.Hyperparameter is deprecated: describe a hyperparameter with "
            "synbench.hyperparameter(name, default, kind, description, **limits), which returns a "
            "ParameterSpec with its type check",
            "0.3",
            stacklevel=4,
        )

    def as_spec(self) -> ParameterSpec:
        """The one ParameterSpec that checks both the type and the range or choices."""
        return dataclasses.replace(self.spec, kind=self.kind, convert=self.convert)


def specs_of(table: Iterable[ParameterSpec | Hyperparameter]) -> tuple[ParameterSpec, ...]:
    """The table as ParameterSpecs (deprecated :class:`Hyperparameter` items converted)."""
    return tuple(item.as_spec() if isinstance(item, Hyperparameter) else item for item in table)


def defaults(table: Iterable[ParameterSpec | Hyperparameter]) -> dict[str, Any]:
    """Return a fresh ``{name: default}`` dict (lists copied, so callers may mutate it)."""
    return {spec.name: copy.deepcopy(spec.default) for spec in specs_of(table)}


def resolve(
    table: Iterable[ParameterSpec | Hyperparameter], given: Mapping[str, Any], owner: str
) -> dict[str, Any]:
    """Merge ``given`` over the defaults of ``table`` and validate every value.

    Args:
        table: the algorithm's hyperparameters (from :func:`hyperparameter`; an untyped ParameterSpec has no
            type check).
        given: values from a suite (may be partial or already merged with the defaults).
        owner: who is configured, for messages, e.g. ``"algorithm 'sac'"``.

    Returns:
        A new dict with one (type-normalised) entry per hyperparameter.

    Raises:
        InvalidParameterError: for an unknown key (with a "did you mean" hint and the valid keys), a
            value of the wrong type, or a value out of range; the message says "hyperparameter".
    """
    return resolve_parameters(specs_of(table), given, owner, noun="hyperparameter")
