"""``synbench algorithms``: registered algorithms with their hyperparameters, defaults and valid values.

The JSON document (``--json``) is the single source: the listing (one block per algorithm) is rendered
from it, so the two outputs never disagree.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from typing import Any

import typer
from rich.console import Console
from rich.text import Text

from synbench.cli.help_text import Command

SCHEMA = "synbench.algorithms"
SCHEMA_VERSION = 1

_SPEC_FIELDS = ("name", "default", "description")
"""ParameterSpec attributes that every hyperparameter entry has; other public fields are copied too."""


def _json_value(value: Any) -> Any:
    """``value`` as plain JSON (tuples → lists; anything else unknown → its repr)."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, list | tuple):
        return [_json_value(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _json_value(v) for k, v in value.items()}
    return repr(value)


def _describe_spec(spec: Any) -> dict[str, Any]:
    """One hyperparameter from a ParameterSpec-like object, read defensively (third-party specs vary)."""
    entry: dict[str, Any] = {
        "name": str(getattr(spec, "name", "?")),
        "default": _json_value(getattr(spec, "default", None)),
        "description": getattr(spec, "description", None),
    }
    valid_values = getattr(spec, "valid_values", None)
    try:
        entry["valid"] = str(valid_values()) if callable(valid_values) else None
    except Exception:  # a plugin's broken spec must not break the listing
        entry["valid"] = None
    if dataclasses.is_dataclass(spec):  # choices, minimum, ... and whatever optional fields a spec adds
        for item in dataclasses.fields(spec):
            value = getattr(spec, item.name, None)
            if item.name in _SPEC_FIELDS or item.name.startswith("_") or not item.repr or callable(value):
                continue
            entry[item.name] = _json_value(value)
    return entry


def _describe_algorithm(registration: Any) -> dict[str, Any]:
    algorithm = registration.obj
    defaults = dict(algorithm.default_hyperparameters())
    parameters = getattr(algorithm, "parameters", None)
    specs = tuple(parameters()) if callable(parameters) else None
    hyperparameters = [_describe_spec(spec) for spec in specs or ()]
    described = {entry["name"] for entry in hyperparameters}
    for name, default in defaults.items():  # defaults without a spec: the value only
        if name not in described:
            hyperparameters.append(
                {"name": name, "default": _json_value(default), "description": None, "valid": None}
            )
    return {
        "name": registration.name,
        "plugin": registration.plugin,
        "description": getattr(algorithm, "description", ""),
        "needs_training": bool(getattr(algorithm, "needs_training", True)),
        "described": specs is not None,
        "hyperparameters": hyperparameters,
    }


def describe_algorithms() -> dict[str, Any]:
    """Every registered algorithm with its hyperparameters, as one JSON-ready document.

    Schema ``synbench.algorithms`` version 1: ``{"schema", "schema_version", "algorithms": [{"name",
    "plugin", "description", "needs_training", "described", "hyperparameters": [{"name", "default",
    "description", "valid", ...}]}]}``. ``described`` is false for an algorithm without ``parameters()``:
    its hyperparameters then carry defaults only (``description`` and ``valid`` are null).
    """
    from synbench.plugins import load_plugins

    return {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "algorithms": [_describe_algorithm(registration) for registration in load_plugins().algorithms],
    }


def _default_text(value: Any) -> str:
    """A default as a suite file would spell it (strings quoted, lists in brackets); ``None`` as "none"."""
    return "none" if value is None else json.dumps(value, ensure_ascii=False)


def _valid_text(hyperparameter: dict[str, Any]) -> str:
    """The valid values in words, led by the type a spec checks (its optional ``kind``), if any."""
    kind, valid = hyperparameter.get("kind"), hyperparameter.get("valid")
    if isinstance(kind, str) and kind:
        return kind if valid in (None, "any value") else f"{kind}, {valid}"
    return valid or "-"


def render(document: dict[str, Any], console: Console) -> None:
    """Print the document of :func:`describe_algorithms`, one block per algorithm (fits 80 columns).

    Each block: the name, plugin and whether it trains; the description; then one row per
    hyperparameter with its default and valid values on the first line and its description below.
    User strings are printed literally (never as markup).
    """
    from synbench.cli.blocks import heading, plain, print_block

    for entry in document["algorithms"]:
        trains = "trains" if entry["needs_training"] else "no training (controller)"
        label = "hyperparameters"
        if not entry["described"]:
            label += " (defaults only: the plugin does not describe them)"
        hyperparameters: list[tuple[str, str | Text]] = []
        for hp in entry["hyperparameters"]:
            value = plain(_default_text(hp["default"]))
            value.append("  ")
            value.append_text(plain(f"({_valid_text(hp)})", style="dim"))
            if hp["description"]:
                value.append("\n")
                value.append_text(plain(hp["description"]))
            hyperparameters.append((hp["name"], value))
        print_block(
            console,
            heading(entry["name"], f"plugin {entry['plugin']}", trains),
            [("description", str(entry["description"] or "-"))],
            [(label, hyperparameters)],
        )


def algorithms_command(
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a listing."),
) -> None:
    """List algorithms: plugin, description, whether they train, hyperparameters with defaults and ranges."""
    document = describe_algorithms()
    if as_json:
        typer.echo(json.dumps(document, indent=2))
        return
    render(document, Console())


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("algorithms", cls=Command)(algorithms_command)
