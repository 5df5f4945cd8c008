"""The plugin manager: loads entry points of group ``synbench``, quarantines broken ones, builds registries.

First-party plugins are declared as entry points too (pyproject.toml), so they take exactly the path a
third-party plugin takes. Two environment variables choose what loads:

- ``SYNBENCH_LOAD_PLUGINS=a,b``: load only these entry-point names (an allow-list; empty loads none);
- ``SYNBENCH_DISABLE_PLUGINS=a,b``: never load these (a block-list).

A plugin that fails to import, declares a hook that does not exist, or raises while registering is
reported (``synbench plugins`` shows it as broken) and skipped; it never stops synbench.
"""

from __future__ import annotations

import os
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from importlib import metadata
from typing import Any

import pluggy

from synbench import hookspecs
from synbench.api import Agent, Algorithm, Executor, Metric, Reporter
from synbench.errors import PluginError
from synbench.registry import Registry

ENTRY_POINT_GROUP = "synbench"
BUILTIN_PLUGINS = ("synbench.builtin",)
"""Core modules registered as plugins (the standard metrics and the local executor)."""

_HOOK_KINDS = {
    "register_agents": "agents",
    "register_algorithms": "algorithms",
    "register_metrics": "metrics",
    "register_reporters": "reporters",
    "register_executors": "executors",
}


@dataclass
class PluginStatus:
    """One plugin as ``synbench plugins`` lists it.

    Attributes:
        name: entry-point name (or module name for built-ins).
        distribution: the distribution that provides it (``None`` for a module registered by hand).
        version: that distribution's version.
        status: ``"ok"``, ``"broken"`` or ``"disabled"``.
        error: why it is broken or disabled.
        registered: names it registered, by kind (``{"algorithms": ["sac", "td3"]}``).
    """

    name: str
    distribution: str | None
    version: str | None
    status: str = "ok"
    error: str | None = None
    registered: dict[str, list[str]] = field(default_factory=dict)


@dataclass
class Plugins:
    """Everything the loaded plugins registered, plus their status."""

    manager: pluggy.PluginManager
    agents: Registry[Agent]
    algorithms: Registry[Algorithm]
    metrics: Registry[Metric]
    reporters: Registry[Reporter]
    executors: Registry[Executor]
    statuses: dict[str, PluginStatus]

    def registry(self, kind: str) -> Registry[Any]:
        """The registry of ``kind`` (``"agents"``, ``"algorithms"``, ...)."""
        return getattr(self, kind)

    def versions(self) -> dict[str, str | None]:
        """Loaded plugin name → distribution version, for provenance."""
        return {name: s.version for name, s in self.statuses.items() if s.status == "ok"}


def _names_from_env(variable: str) -> set[str] | None:
    value = os.environ.get(variable)
    if value is None:
        return None
    return {part.strip() for part in value.split(",") if part.strip()}


def _error_text(exc: BaseException) -> str:
    last = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
    where = f" ({last[0].filename}:{last[0].lineno})" if last else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _load_entry_points(pm: pluggy.PluginManager, statuses: dict[str, PluginStatus]) -> None:
    allow = _names_from_env("SYNBENCH_LOAD_PLUGINS")
    block = _names_from_env("SYNBENCH_DISABLE_PLUGINS") or set()
    for ep in sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        dist = getattr(ep, "dist", None)
        status = PluginStatus(ep.name, dist.name if dist else None, dist.version if dist else None)
        statuses[ep.name] = status
        if ep.name in block or (allow is not None and ep.name not in allow):
            status.status = "disabled"
            status.error = (
                "blocked by SYNBENCH_DISABLE_PLUGINS"
                if ep.name in block
                else ("not in SYNBENCH_LOAD_PLUGINS")
            )
            continue
        try:
            pm.register(ep.load(), name=ep.name)
        except Exception as exc:  # a broken third-party plugin must not stop synbench
            status.status, status.error = "broken", _error_text(exc)


def _quarantine_unknown_hooks(pm: pluggy.PluginManager, statuses: dict[str, PluginStatus]) -> None:
    """Unregister plugins whose hooks have no spec (a typo), as ``check_pending`` would reject them."""
    for hook_name in list(vars(pm.hook)):
        caller = getattr(pm.hook, hook_name)
        if caller.spec is not None:
            continue
        for impl in caller.get_hookimpls():
            if impl.optionalhook:
                continue
            status = statuses[impl.plugin_name]
            status.status = "broken"
            status.error = f"implements unknown hook '{hook_name}' (valid hooks: {', '.join(_HOOK_KINDS)}, "
            status.error += "register_commands)"
            pm.unregister(name=impl.plugin_name)
    pm.check_pending()


def create_plugin_manager(load_entrypoints: bool = True, extra: tuple[Any, ...] = ()) -> Plugins:
    """Build a plugin manager and the registries of everything the plugins register.

    Args:
        load_entrypoints: load plugins declared under the ``synbench`` entry-point group.
        extra: plugin objects (modules or instances) to register by hand, e.g. fakes in tests.
    """
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    statuses: dict[str, PluginStatus] = {}
    for module_name in BUILTIN_PLUGINS:
        module = __import__(module_name, fromlist=["_"])
        pm.register(module, name=module_name)
        statuses[module_name] = PluginStatus(module_name, "synbench", _synbench_version())
    if load_entrypoints:
        _load_entry_points(pm, statuses)
    for plugin in extra:
        name = pm.register(plugin)
        statuses[name] = PluginStatus(name, None, None)
    _quarantine_unknown_hooks(pm, statuses)
    return _build_registries(pm, statuses)


def _build_registries(pm: pluggy.PluginManager, statuses: dict[str, PluginStatus]) -> Plugins:
    plugins = Plugins(
        manager=pm,
        agents=Registry("agent", Agent),
        algorithms=Registry("algorithm", Algorithm),
        metrics=Registry("metric", Metric),
        reporters=Registry("reporter", Reporter),
        executors=Registry("executor", Executor),
        statuses=statuses,
    )
    for hook_name, kind in _HOOK_KINDS.items():
        registry = plugins.registry(kind)
        for impl in reversed(getattr(pm.hook, hook_name).get_hookimpls()):  # registration order
            status = statuses[impl.plugin_name]
            if status.status != "ok":
                continue
            register = partial(_register_one, registry, impl.plugin_name, status, kind)
            try:
                impl.function(**_hook_arguments(impl, register))
            except PluginError:
                raise
            except Exception as exc:
                status.status, status.error = "broken", f"{hook_name} raised {_error_text(exc)}"
    return plugins


def _hook_arguments(impl: pluggy.HookImpl, register: Callable[[Any], None]) -> dict[str, Any]:
    return {"register": register} if "register" in impl.argnames else {}


def _register_one(registry: Registry[Any], plugin: str, status: PluginStatus, kind: str, obj: Any) -> None:
    registry.add(obj, plugin)
    status.registered.setdefault(kind, []).append(obj.name)


def _synbench_version() -> str:
    from synbench import __version__

    return __version__


_CACHED: Plugins | None = None


def load_plugins(refresh: bool = False) -> Plugins:
    """The process-wide plugins, loaded once (``refresh=True`` loads again)."""
    global _CACHED
    if _CACHED is None or refresh:
        _CACHED = create_plugin_manager()
    return _CACHED
