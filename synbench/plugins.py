"""The plugin manager: loads entry points of group ``synbench``, quarantines broken ones, builds registries.

First-party plugins are declared as entry points too (pyproject.toml), so they take exactly the path a
third-party plugin takes. Two environment variables choose what loads:

- ``SYNBENCH_LOAD_PLUGINS=a,b``: load only these entry-point names (an allow-list; empty loads none);
- ``SYNBENCH_DISABLE_PLUGINS=a,b``: never load these (a block-list).

A plugin that fails to import, declares a hook that does not exist, or raises while registering is
reported (``synbench plugins`` shows it as broken) and skipped; it never stops synbench.

What was loaded is recorded as a :class:`PluginSelection` (``Plugins.selection``): a small picklable
value that rebuilds exactly the same plugin set in a worker process or a Ray task, whatever that
process's environment says.
"""

from __future__ import annotations

import importlib
import os
import traceback
import types
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from importlib import metadata
from typing import TYPE_CHECKING, Any

import pluggy

from synbench import hookspecs
from synbench.api import Agent, Algorithm, Executor, LegacyMetric, Metric, Reporter
from synbench.deprecation import warn_deprecated
from synbench.errors import PluginError
from synbench.registry import Registry

if TYPE_CHECKING:  # pragma: no cover
    from synbench.metric_table import MetricTable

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


@dataclass(frozen=True)
class ModuleRef:
    """A plugin module carried by its import name (modules cannot be pickled)."""

    name: str


@dataclass(frozen=True)
class PluginSelection:
    """Which plugins to load; :meth:`load` builds the same :class:`Plugins` in any process.

    Attributes:
        load_entrypoints: load plugins declared under the ``synbench`` entry-point group.
        allow: load only these entry-point names (``SYNBENCH_LOAD_PLUGINS``); ``None`` = all.
        block: never load these (``SYNBENCH_DISABLE_PLUGINS``).
        extra: plugin objects registered by hand (modules as :class:`ModuleRef`); picklable.
    """

    load_entrypoints: bool = True
    allow: frozenset[str] | None = None
    block: frozenset[str] = frozenset()
    extra: tuple[Any, ...] = ()

    @classmethod
    def from_environment(cls, load_entrypoints: bool = True, extra: Sequence[Any] = ()) -> PluginSelection:
        """The selection this process's ``SYNBENCH_LOAD_PLUGINS`` / ``SYNBENCH_DISABLE_PLUGINS`` ask for."""
        allow = _names_from_env("SYNBENCH_LOAD_PLUGINS")
        return cls(
            load_entrypoints=load_entrypoints,
            allow=None if allow is None else frozenset(allow),
            block=frozenset(_names_from_env("SYNBENCH_DISABLE_PLUGINS") or ()),
            extra=tuple(ModuleRef(p.__name__) if isinstance(p, types.ModuleType) else p for p in extra),
        )

    def load(self) -> Plugins:
        """Build the plugin manager and the registries of this selection."""
        return _create(self)


@dataclass
class Plugins:
    """Everything the loaded plugins registered, plus their status and the selection that loaded them."""

    manager: pluggy.PluginManager
    agents: Registry[Agent]
    algorithms: Registry[Algorithm]
    metrics: Registry[Metric]
    reporters: Registry[Reporter]
    executors: Registry[Executor]
    statuses: dict[str, PluginStatus]
    selection: PluginSelection = field(default_factory=PluginSelection)

    def metric_table(self, names: Sequence[str] | None = None) -> MetricTable:
        """The metric table of the registered metrics named ``names`` (default: all), in registration order.

        Raises:
            PluginError: if two metrics declare one run-level name, or a declaration is invalid.
        """
        from synbench.metric_table import build_metric_table

        chosen = [m for m in self.metrics.in_registration_order() if names is None or m.name in names]
        return build_metric_table(chosen, self.metrics.plugin_of)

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


def _load_entry_points(
    pm: pluggy.PluginManager, statuses: dict[str, PluginStatus], selection: PluginSelection
) -> None:
    allow, block = selection.allow, selection.block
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
    return PluginSelection.from_environment(load_entrypoints, extra).load()


def _create(selection: PluginSelection) -> Plugins:
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    statuses: dict[str, PluginStatus] = {}
    for module_name in BUILTIN_PLUGINS:
        module = __import__(module_name, fromlist=["_"])
        pm.register(module, name=module_name)
        statuses[module_name] = PluginStatus(module_name, "synbench", _synbench_version())
    if selection.load_entrypoints:
        _load_entry_points(pm, statuses, selection)
    for plugin in selection.extra:
        if isinstance(plugin, ModuleRef):
            plugin = importlib.import_module(plugin.name)
        name = pm.register(plugin)
        statuses[name] = PluginStatus(name, None, None)
    _quarantine_unknown_hooks(pm, statuses)
    return _build_registries(pm, statuses, selection)


def _build_registries(
    pm: pluggy.PluginManager, statuses: dict[str, PluginStatus], selection: PluginSelection
) -> Plugins:
    plugins = Plugins(
        manager=pm,
        agents=Registry("agent", Agent),
        algorithms=Registry("algorithm", Algorithm),
        metrics=Registry("metric", Metric, LegacyMetric),
        reporters=Registry("reporter", Reporter),
        executors=Registry("executor", Executor),
        statuses=statuses,
        selection=selection,
    )
    for hook_name, kind in _HOOK_KINDS.items():
        registry = plugins.registry(kind)
        for impl in getattr(pm.hook, hook_name).get_hookimpls():  # registration order (pluggy calls LIFO)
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
    if kind == "metrics":
        warn_if_legacy(obj, plugin)
    status.registered.setdefault(kind, []).append(obj.name)


def warn_if_legacy(metric: Any, plugin: str) -> None:
    """Warn (``DeprecationWarning``) that a metric registered by ``plugin`` has only the old ``compute``."""
    if callable(getattr(metric, "measure", None)):
        return
    warn_deprecated(
        f"plugin '{plugin}': metric '{getattr(metric, 'name', metric)}' defines compute(batch, agent, "
        "settings), which is deprecated: define measure(context) instead (context.batch, "
        'context.agent, context.settings; docs/plugins.md, "Metric")',
        "0.3",
    )


def _synbench_version() -> str:
    from synbench.version import VERSION as __version__

    return __version__


_CACHED: Plugins | None = None


def load_plugins(refresh: bool = False) -> Plugins:
    """The process-wide plugins, loaded once (``refresh=True`` loads again).

    A convenience for interactive use and tests; synbench's own run path never uses this cache: it
    passes its :class:`Plugins` (and, to workers, their :class:`PluginSelection`) explicitly.
    """
    global _CACHED
    if _CACHED is None or refresh:
        _CACHED = create_plugin_manager()
    return _CACHED
