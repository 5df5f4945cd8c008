"""Tolerance rules of ``synbench check``: how far a metric may move in its bad direction (pure parsing).

A rule is a comma-separated list of parts (documented in docs/ci.md):

- ``abs:X``: a move in the bad direction of more than ``X`` (the metric's unit) is a regression;
- ``rel:X``: more than ``X`` times the baseline's mean (absolute value);
  ``rel:X,abs:Y`` allows the larger of the two, so a baseline near zero keeps a floor;
- ``welch:ALPHA`` or ``mannwhitney:ALPHA``: a two-sided test of the per-seed values at level ``ALPHA``
  together with an effect-size floor ``g:G`` (Hedges' g, default 0.8) and the ``abs``/``rel`` parts as
  a minimum move; used when both sides have at least 3 seeds, otherwise the ``abs``/``rel`` parts (or
  the metric's default) apply instead and the check says so;
- ``ignore``: only report the metric, never a regression.

Keys (of a suite's ``[check]`` table and of ``--tolerance KEY=RULE``) name a run-level metric
(``sea``), a metric of one algorithm (``sac.sea``), every metric of one algorithm (``pd.*``) or every
metric (``*``). Only the standard library is imported here, so the suite loader can validate rules.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

TESTS = ("welch", "mannwhitney")
"""The statistical tests a rule may name."""

DEFAULT_G = 0.8
"""The default effect-size floor (|Hedges' g|) of a statistical rule: a 'large' effect."""

MIN_SEEDS_FOR_TEST = 3
"""A statistical rule is used only when both the baseline and the run have this many seeds."""

DEFAULT_RULE = "rel:0.1,abs:1e-6"
"""The rule of a metric that declares none: 10 % of the baseline's mean, at least 1e-6 in its unit."""

_NAME = r"[A-Za-z0-9_][A-Za-z0-9_-]*"
_KEY = re.compile(rf"^(?:\*|{_NAME}|{_NAME}\.(?:\*|{_NAME}))$")
RULE_SYNTAX = "abs:X, rel:X, rel:X,abs:Y, welch:ALPHA[,g:G][,rel:X][,abs:Y], mannwhitney:ALPHA[,…] or ignore"
KEY_SYNTAX = "METRIC, ALGORITHM.METRIC, ALGORITHM.* or *"


@dataclass(frozen=True)
class Rule:
    """A parsed tolerance rule.

    Attributes:
        text: the rule as written (normalised: parts joined by ``,`` without spaces).
        abs: the absolute allowance in the metric's unit (``None`` if not given).
        rel: the allowance relative to the baseline's mean (``None`` if not given).
        test: ``"welch"`` or ``"mannwhitney"`` for a statistical rule, else ``None``.
        alpha: the test's level.
        g: the effect-size floor (|Hedges' g|) of a statistical rule.
        ignore: only report, never a regression.
    """

    text: str
    abs: float | None = None
    rel: float | None = None
    test: str | None = None
    alpha: float | None = None
    g: float = DEFAULT_G
    ignore: bool = False

    @property
    def has_threshold(self) -> bool:
        """Whether the rule has an ``abs`` or ``rel`` part."""
        return self.abs is not None or self.rel is not None

    def allowance(self, baseline_mean: float) -> float:
        """The largest move in the bad direction that is not a regression, in the metric's unit."""
        allowed = 0.0
        if self.abs is not None:
            allowed = max(allowed, self.abs)
        if self.rel is not None:
            allowed = max(allowed, self.rel * abs(baseline_mean))
        return allowed

    def threshold_text(self) -> str:
        """The ``abs``/``rel`` parts alone, as written."""
        return ",".join(p for p in self.text.split(",") if p.partition(":")[0].lower() in ("abs", "rel"))


def _value(part: str, text: str, low: float, high: float | None, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"'{part}': {text!r} is not a number") from None
    if not math.isfinite(value) or value < low or (high is not None and value >= high):
        bound = f"in [{low}, {high})" if high is not None else f">= {low}"
        raise ValueError(f"'{part}': {what} must be {bound}, got {text}")
    return value


def _part(part: str, text: str) -> tuple[str, float | str | bool]:
    """One part of a rule as (field of :class:`Rule`, value)."""
    kind, _, argument = part.partition(":")
    kind = kind.strip().lower()
    if kind == "ignore" and not argument:
        return "ignore", True
    if kind in ("abs", "rel"):
        what = "an absolute tolerance" if kind == "abs" else "a relative tolerance"
        return kind, _value(part, argument, 0.0, None, what)
    if kind in TESTS:
        alpha = _value(part, argument, 0.0, None, "the test's level alpha")
        if not 0.0 < alpha < 1.0:
            raise ValueError(f"'{part}': the test's level alpha must be in (0, 1), got {argument}")
        return kind, alpha
    if kind == "g":
        return "g", _value(part, argument, 0.0, None, "the effect-size floor")
    raise ValueError(f"unknown part '{part}' in tolerance rule {text!r}; valid: {RULE_SYNTAX}")


def parse_rule(text: str) -> Rule:
    """Parse a tolerance rule (see the module docstring).

    Raises:
        ValueError: naming the bad part and the valid syntax.
    """
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"empty tolerance rule; valid: {RULE_SYNTAX}")
    parts = [p.strip() for p in text.split(",")]
    fields: dict[str, float | str | bool] = {}
    for part in parts:
        kind, value = _part(part, text)
        test = kind if kind in TESTS else None
        kind = "alpha" if test else kind
        if test and "test" in fields:
            raise ValueError(f"tolerance rule {text!r} names two tests; choose one")
        if kind in fields:
            raise ValueError(f"tolerance rule {text!r} gives '{part.partition(':')[0]}' twice")
        fields[kind] = value
        if test:
            fields["test"] = test
    if fields.get("ignore") and len(fields) > 1:
        raise ValueError(f"tolerance rule {text!r}: 'ignore' cannot be combined with other parts")
    if "g" in fields and "test" not in fields:
        raise ValueError(f"tolerance rule {text!r}: 'g:' (effect-size floor) needs welch: or mannwhitney:")
    return Rule(text=",".join(p.replace(" ", "") for p in parts), **fields)  # type: ignore[arg-type]


def check_key(key: str) -> tuple[str | None, str]:
    """Split a ``[check]`` key into (algorithm or ``None``, metric or ``*``).

    Raises:
        ValueError: for a key that is not ``METRIC``, ``ALGORITHM.METRIC``, ``ALGORITHM.*`` or ``*``.
    """
    if not isinstance(key, str) or not _KEY.match(key):
        raise ValueError(f"tolerance key {key!r} must be {KEY_SYNTAX}")
    algorithm, dot, metric = key.rpartition(".")
    return (algorithm if dot else None), metric


def parse_assignment(text: str) -> tuple[str, Rule]:
    """Parse ``KEY=RULE`` (the ``--tolerance`` option).

    Raises:
        ValueError: for a missing ``=``, a bad key or a bad rule.
    """
    key, equals, rule = text.partition("=")
    if not equals:
        raise ValueError(f"{text!r} must be KEY=RULE, e.g. sea=rel:0.1 (KEY: {KEY_SYNTAX})")
    key = key.strip()
    check_key(key)
    return key, parse_rule(rule.strip())


def lookup(rules: dict[str, Rule], algorithm: str, metric: str) -> tuple[str, Rule] | None:
    """The rule of ``rules`` that applies to ``metric`` of ``algorithm``, most specific key first."""
    for key in (f"{algorithm}.{metric}", metric, f"{algorithm}.*", "*"):
        if key in rules:
            return key, rules[key]
    return None
