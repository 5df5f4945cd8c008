"""Slices of a suite: ``--only KEY=V1,V2`` selectors over its cells.

A selector names a key and the values it accepts. The key is ``agent`` (agent name), ``label`` (the
configuration's table label), ``algo`` (algorithm name), ``seed``, ``sweep`` (the parameter a suite's
``sweep`` varies: ``sweep=torque_scale`` keeps that sweep's configurations and no other entry with the
same parameters), an agent parameter, matched against
each configuration's *resolved* parameters (defaults included), or an algorithm hyperparameter as
``<algorithm>.<name>`` (``sac.ent_coef=0.1``: that algorithm's cells whose resolved hyperparameter has
the value; the other algorithms' cells never match). Values are read as TOML scalars, so
``dof=2`` matches the integer 2, ``mass_scale=2.0`` the float and ``task=squat`` the string; a number
matches a number of equal value (``mass_scale=2`` matches 2.0) but never a boolean. Several selectors
AND together; the values of one OR. A slice keeps the ids of the full suite's cells, so a later full run
skips what the slice finished.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from synbench.errors import SynbenchError, did_you_mean
from synbench.execution.cell import Cell

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

CELL_KEYS = ("agent", "label", "algo", "seed", "sweep")
"""Selector keys that name a cell field; any other key is an agent parameter."""


@dataclass(frozen=True)
class Selector:
    """One ``--only KEY=V1,V2``: a cell matches if its ``key`` equals any of ``values``."""

    key: str
    values: tuple[Any, ...]
    text: str
    raw_values: tuple[str, ...] = ()
    """The values as typed (a name or label also matches its unquoted text)."""

    def matches(self, cell: Cell) -> bool:
        """Whether ``cell`` has one of the values (a cell without the parameter never matches)."""
        if self.key in ("agent", "label", "algo"):
            field = {"agent": cell.agent, "label": cell.agent_label, "algo": cell.algorithm}[self.key]
            pairs = zip(self.raw_values, self.values, strict=True)
            return any(field in (raw, str(value)) for raw, value in pairs)
        if self.key == "seed":
            return any(_same(value, cell.seed) for value in self.values)
        if self.key == "sweep":
            return cell.sweep is not None and cell.sweep[0] in self.raw_values
        hyper = _hyperparameter(cell, self.key)
        if hyper is not None:
            return any(_same(value, hyper[0]) for value in self.values)
        if self.key not in cell.agent_params:
            return False
        return any(_same(value, cell.agent_params[self.key]) for value in self.values)


def _hyperparameter(cell: Cell, key: str) -> tuple[Any] | None:
    """``(value,)`` of ``key`` = ``<algorithm>.<name>`` in the cell's hyperparameters, if it is the cell's."""
    algorithm, dot, name = key.partition(".")
    if not dot or algorithm != cell.algorithm or name not in cell.hyperparameters:
        return None
    return (cell.hyperparameters[name],)


def _hyperparameter_keys(cells: Sequence[Cell]) -> list[str]:
    """Every ``<algorithm>.<name>`` of the cells' hyperparameters, sorted."""
    return sorted({f"{c.algorithm}.{name}" for c in cells for name in c.hyperparameters})


def _scalar(text: str) -> Any:
    """``text`` read as a TOML scalar (``2``, ``2.0``, ``true``, ``"a,b"``), else the text itself."""
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
    return value if isinstance(value, (bool, int, float, str)) else text


def _same(wanted: Any, actual: Any) -> bool:
    if isinstance(wanted, bool) or isinstance(actual, bool):
        return isinstance(wanted, bool) and isinstance(actual, bool) and wanted == actual
    if isinstance(wanted, (int, float)) and isinstance(actual, (int, float)):
        return float(wanted) == float(actual)
    return str(wanted) == str(actual)


def _split(text: str) -> list[str]:
    """Split at commas outside double or single quotes (a quoted label may contain commas)."""
    parts, current, quote = [], "", ""
    for char in text:
        if quote:
            quote = "" if char == quote else quote
        elif char in "\"'":
            quote = char
        elif char == ",":
            parts.append(current.strip())
            current = ""
            continue
        current += char
    parts.append(current.strip())
    return parts


def parse_selector(text: str) -> Selector:
    """Parse one ``KEY=V1,V2`` (whitespace around the parts is ignored; quote a value holding a comma).

    Raises:
        SynbenchError: if there is no ``=``, no key or no value.
    """
    key, sep, rest = text.partition("=")
    key = key.strip()
    values = _split(rest)
    if not sep or not key or not all(values):
        raise SynbenchError(
            f"--only {text!r}: expected KEY=VALUE[,VALUE...], e.g. --only dof=2,8 or --only agent=arm2d "
            f"(KEY: {', '.join(CELL_KEYS)}, an agent parameter or an <algorithm>.<hyperparameter>)"
        )
    return Selector(key, tuple(_scalar(value) for value in values), text.strip(), tuple(values))


def _shown(values: Iterable[Any]) -> str:
    unique = sorted({repr(v) if isinstance(v, str) else str(v) for v in values}, key=lambda s: (len(s), s))
    return ", ".join(unique)


def _present(cells: Sequence[Cell], key: str) -> list[Any]:
    if key == "agent":
        return [c.agent for c in cells]
    if key == "label":
        return [c.agent_label for c in cells]
    if key == "algo":
        return [c.algorithm for c in cells]
    if key == "seed":
        return [c.seed for c in cells]
    if key == "sweep":
        return [c.sweep[0] for c in cells if c.sweep is not None]
    if key in _hyperparameter_keys(cells):
        return [found[0] for c in cells if (found := _hyperparameter(c, key)) is not None]
    return [c.agent_params[key] for c in cells if key in c.agent_params]


def select_cells(cells: Sequence[Cell], only: Sequence[str] | Sequence[Selector] | None) -> list[Cell]:
    """The cells that match every selector (all of them without selectors), in suite order.

    Args:
        cells: the suite's cells (:func:`synbench.execution.cells.expand_cells`).
        only: ``KEY=V1,V2`` strings (``--only``) or parsed :class:`Selector` objects.

    Raises:
        SynbenchError: a malformed selector, a key that no configuration has, a selector that matches no
            cell, or selectors that together match none; the message lists what is valid.
    """
    if not only:
        return list(cells)
    selectors = [s if isinstance(s, Selector) else parse_selector(s) for s in only]
    parameters = sorted({name for c in cells for name in c.agent_params})
    hyperparameters = _hyperparameter_keys(cells)
    for selector in selectors:
        if selector.key not in CELL_KEYS and selector.key not in [*parameters, *hyperparameters]:
            valid = ", ".join([*CELL_KEYS, *parameters]) + " or an <algorithm>.<hyperparameter>"
            raise SynbenchError(
                f"--only {selector.text}: no configuration of this suite has a key '{selector.key}'."
                f"{did_you_mean(selector.key, [*CELL_KEYS, *parameters, *hyperparameters])} Valid keys: "
                f"{valid}."
            )
        if not any(selector.matches(c) for c in cells):
            raise SynbenchError(
                f"--only {selector.text}: matches no cell; {selector.key} takes "
                f"{_shown(_present(cells, selector.key))} in this suite."
            )
    chosen = [c for c in cells if all(s.matches(c) for s in selectors)]
    if not chosen:
        given = " ".join(f"--only {s.text}" for s in selectors)
        raise SynbenchError(
            f"{given}: each matches some cells, but no cell matches all of them (options AND together; "
            f"the values of one option OR)."
        )
    return chosen
