"""A plugin's parameters: their declaration (:class:`ParameterSpec`) and their resolution against a suite.

The core resolves an agent's parameters (and an algorithm's hyperparameters) with
:func:`resolve_parameters` before it calls ``info`` or ``make_env``, so both receive every parameter,
type-checked, in range and with defaults filled in. Both names are part of :mod:`synbench.api` and of the
top-level ``synbench`` package.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from synbench.errors import InvalidParameterError, key_suffix


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter of an agent or algorithm, with what values are valid.

    Attributes:
        name: the key used in suite files and ``gymnasium.make(id, **params)``.
        default: value used when the suite does not set it.
        description: one line for ``synbench agents`` and the docs.
        choices: the only valid values, if the parameter is categorical (or a fixed set of numbers).
        minimum: smallest valid value (inclusive), for numbers.
        maximum: largest valid value (inclusive), for numbers.
        exclusive_minimum: if true, ``minimum`` itself is not valid (e.g. a scale that must be > 0).
        kind: what type the value must be, in words for messages (e.g. ``"an integer"``); ``None`` (the
            default) means no type check. Given together with ``convert``; :func:`synbench.parameter` and
            :func:`synbench.hyperparameter` fill both from a kind name such as ``"int"``.
        convert: the type check: returns the value to use (possibly normalised, e.g. ``1e6`` →
            ``1000000``) or raises ``TypeError``; it runs before the range and choices checks.
    """

    name: str
    default: Any
    description: str
    choices: tuple[Any, ...] | None = None
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    kind: str | None = None
    convert: Callable[[Any], Any] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if (self.kind is None) != (self.convert is None):
            raise ValueError(
                f"ParameterSpec '{self.name}': give kind (words such as 'an integer') and convert (the type "
                "check) together, or neither for no type check"
            )

    @property
    def spec(self) -> ParameterSpec:
        """Deprecated: this spec itself (``hyperparameter(...)`` used to return an object holding it)."""
        from synbench.deprecation import warn_deprecated

        warn_deprecated(
            "ParameterSpec.spec is deprecated: synbench.hyperparameters.hyperparameter(...) now returns "
            "the ParameterSpec itself; use it directly instead of its .spec",
            "0.3",
        )
        return self

    def valid_values(self) -> str:
        """Describe the valid values in words, for error messages and listings."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        low = "" if self.minimum is None else f"{'>' if self.exclusive_minimum else '>='} {self.minimum}"
        high = "" if self.maximum is None else f"<= {self.maximum}"
        return " and ".join(p for p in (low, high) if p) or "any value"

    def check(self, value: Any, owner: str, noun: str = "parameter") -> Any:
        """Return the value to use if ``value`` is valid, else raise :class:`InvalidParameterError`.

        Args:
            value: the given value.
            owner: who is configured, for messages, e.g. ``"agent 'halfcheetah'"``.
            noun: what this is called in messages: ``"parameter"`` (agents) or ``"hyperparameter"``.

        Returns:
            ``value``, or what ``convert`` made of it (e.g. ``4`` for ``4.0`` of an ``int`` kind).

        Raises:
            InvalidParameterError: naming the parameter, what is valid and what was given.
        """
        if self.convert is not None:
            try:
                value = self.convert(value)
            except InvalidParameterError as exc:  # the check's own words, and where in the value
                raise InvalidParameterError(str(exc), (self.name, *exc.key)) from None
            except TypeError as exc:
                where = tuple(getattr(exc, "key", ()))
                words, got = self.valid_values(), _what_was_given(value, self.name, where)
                valid = (
                    f"{self.kind} (got {got})"
                    if words == "any value"
                    else f"{words} (it must be {self.kind}; got {got})"
                )
                raise InvalidParameterError(
                    f"{owner}: invalid value {value!r} for {noun} '{self.name}'; valid: {valid}.",
                    (self.name, *where),
                ) from None
        bad = InvalidParameterError(
            f"{owner}: invalid value {value!r} for {noun} '{self.name}'; valid: {self.valid_values()}.",
            (self.name,),
        )
        if self.choices is not None:
            if value not in self.choices or isinstance(value, bool) != isinstance(self.choices[0], bool):
                raise bad
            return value
        if self.minimum is not None or self.maximum is not None:
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise bad
            if self.minimum is not None and (
                value < self.minimum or (self.exclusive_minimum and value == self.minimum)
            ):
                raise bad
            if self.maximum is not None and value > self.maximum:
                raise bad
        return value


def _what_was_given(value: Any, name: str, key: tuple[str | int, ...]) -> str:
    """``list``, or ``'x' at net_arch[1]`` where a type check named the element it refused."""
    if not key:
        return type(value).__name__
    element = value
    try:
        for part in key:
            element = element[part]
    except (KeyError, IndexError, TypeError):
        return f"{type(value).__name__}, refused at {name}{key_suffix(key)}"
    return f"{element!r} at {name}{key_suffix(key)}"


def resolve_parameters(
    specs: Iterable[ParameterSpec], given: Mapping[str, Any], owner: str, noun: str = "parameter"
) -> dict[str, Any]:
    """Merge ``given`` over the defaults of ``specs`` and validate every value.

    Args:
        specs: the parameters the owner accepts.
        given: values from a suite file or ``gymnasium.make`` keyword arguments.
        owner: who is being configured (e.g. ``"agent 'halfcheetah'"``), used in error messages.
        noun: what a parameter is called in messages (algorithms pass ``"hyperparameter"``).

    Returns:
        A new dict with one entry per spec (values as the specs' type checks returned them; defaults
        copied, so callers may mutate them).

    Raises:
        InvalidParameterError: for an unknown key (with a "did you mean" hint), a value of the wrong type
            or an invalid value, naming what is valid.
    """
    import copy

    by_name = {spec.name: spec for spec in specs}
    unknown = sorted(set(given) - set(by_name))
    if unknown:
        from synbench.errors import did_you_mean

        hint = did_you_mean(unknown[0], by_name)
        raise InvalidParameterError(
            f"{owner}: unknown {noun} '{unknown[0]}'.{hint} Valid {noun}s: "
            f"{', '.join(sorted(by_name)) or '(none)'}.",
            (unknown[0],),
        )
    return {
        name: spec.check(given[name] if name in given else copy.deepcopy(spec.default), owner, noun)
        for name, spec in by_name.items()
    }
