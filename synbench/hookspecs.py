"""The plugin contract: hooks a synbench plugin may implement (pluggy, project name ``"synbench"``).

Each ``register_*`` hook receives a ``register`` callback; a plugin calls it once per object::

    from synbench import hookimpl

    @hookimpl
    def register_algorithms(register):
        register(MyAlgorithm())          # an object following synbench.api.Algorithm

Objects must have a ``name`` attribute; two plugins registering one name is an error naming both.
Hooks are called with keyword arguments only. A plugin implements any subset of them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import pluggy

if TYPE_CHECKING:  # pragma: no cover
    import typer

PROJECT = "synbench"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)

Register = Callable[[Any], None]


@hookspec
def register_agents(register: Register) -> None:
    """Register robots/tasks: objects following :class:`synbench.api.Agent`."""


@hookspec
def register_algorithms(register: Register) -> None:
    """Register policy producers: objects following :class:`synbench.api.Algorithm`."""


@hookspec
def register_metrics(register: Register) -> None:
    """Register per-checkpoint metrics: objects following :class:`synbench.api.Metric`."""


@hookspec
def register_reporters(register: Register) -> None:
    """Register report renderers: objects following :class:`synbench.api.Reporter`."""


@hookspec
def register_executors(register: Register) -> None:
    """Register cell executors: objects following :class:`synbench.api.Executor`."""


@hookspec
def register_commands(app: typer.Typer) -> None:
    """Add CLI commands or command groups to synbench's ``typer.Typer`` app."""
