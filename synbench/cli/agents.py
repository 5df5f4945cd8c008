"""``synbench agents``: registered agents with their parameters, actuators, dt and synergy window."""

from __future__ import annotations

import json
from dataclasses import asdict
from typing import Any

import typer
from rich.console import Console

from synbench.cli.help_text import Command


def describe_agents() -> list[dict[str, Any]]:
    """Every registered agent, described with its default parameters (JSON-ready)."""
    from synbench.api import resolve_parameters
    from synbench.plugins import load_plugins
    from synbench.standard_metrics import PERFORMANCE_DIRECTIONS, PERFORMANCE_UNITS

    plugins = load_plugins()
    described = []
    for registration in plugins.agents:
        agent = registration.obj
        specs = agent.parameters()
        info = agent.info(resolve_parameters(specs, {}, f"agent '{agent.name}'"))
        described.append(
            {
                "name": agent.name,
                "plugin": registration.plugin,
                "description": agent.description,
                "parameters": [_describe_parameter(p) for p in specs],
                "defaults": asdict(info),
                "performance_direction": PERFORMANCE_DIRECTIONS.get(info.performance),
                "performance_unit": PERFORMANCE_UNITS.get(info.performance),
            }
        )
    return described


def _describe_parameter(spec: Any) -> dict[str, Any]:
    """A ParameterSpec as JSON-ready fields plus its valid values in words (its type check left out)."""
    fields = {key: value for key, value in asdict(spec).items() if not callable(value)}
    return {**fields, "valid": spec.valid_values()}


def render(described: list[dict[str, Any]], console: Console) -> None:
    """Print :func:`describe_agents`'s entries, one block each (readable at 80 columns)."""
    from synbench.cli.blocks import heading, lines, print_block

    for entry in described:
        info = entry["defaults"]
        performance = info["performance"]
        if entry["performance_unit"] or entry["performance_direction"]:
            details = [
                entry["performance_unit"],
                entry["performance_direction"] and f"{entry['performance_direction']} is better",
            ]
            performance += f" ({', '.join(d for d in details if d)})"
        window = {k: v for k, v in info["window"].items() if v is not None}
        parameters = [f"{p['name']} = {p['default']!r} ({p['valid']})" for p in entry["parameters"]]
        rows = [
            ("description", entry["description"] or "-"),
            ("actuators", ", ".join(info["actuator_names"])),
            ("dt", f"{info['dt']:g} s"),
            ("performance", performance),
            ("window", ", ".join(f"{k}={v}" for k, v in window.items())),
            ("parameters", lines(parameters) if parameters else "-"),
        ]
        print_block(console, heading(entry["name"], f"plugin {entry['plugin']}"), rows)


def agents_command(
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a listing."),
) -> None:
    """List agents: parameters with valid values, actuators, dt, performance measure and window."""
    described = describe_agents()
    if as_json:
        typer.echo(json.dumps(described, indent=2, default=str))
        return
    render(described, Console())


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("agents", cls=Command)(agents_command)
