"""Names → plugin objects, one registry per kind (agent, algorithm, metric, reporter, executor).

A duplicate name is an error that names both plugins; an unknown name gets "did you mean".
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, Generic, TypeVar

from synbench.api import Registration
from synbench.errors import PluginError, unknown_name

T = TypeVar("T")


class Registry(Generic[T]):
    """The objects of one kind, by name, with the plugin that registered each.

    Args:
        kind: what the objects are, in words (``"agent"``, ``"algorithm"``, ...), for messages.
        protocol: the runtime-checkable Protocol every object must satisfy.
        older: deprecated runtime-checkable Protocols an object may satisfy instead.
    """

    def __init__(self, kind: str, protocol: type, *older: type) -> None:
        self.kind = kind
        self.protocol = protocol
        self.older = older
        """Deprecated forms of the protocol that are still registered (e.g. ``LegacyMetric``)."""
        self._entries: dict[str, Registration] = {}

    def add(self, obj: Any, plugin: str) -> None:
        """Register ``obj`` under ``obj.name`` on behalf of ``plugin``.

        Raises:
            PluginError: if ``obj`` lacks what the protocol requires, or its name is already taken.
        """
        name = getattr(obj, "name", None)
        if not isinstance(name, str) or not name:
            raise PluginError(f"plugin '{plugin}' registered a {self.kind} without a string 'name'")
        if not isinstance(obj, (self.protocol, *self.older)):
            missing = [m for m in _protocol_members(self.protocol) if not hasattr(obj, m)]
            raise PluginError(
                f"plugin '{plugin}' registered {self.kind} '{name}' that does not follow "
                f"synbench.api.{self.protocol.__name__}: missing {', '.join(missing)}"
            )
        if name in self._entries:
            other = self._entries[name].plugin
            raise PluginError(
                f"{self.kind} '{name}' is registered by two plugins: '{other}' and '{plugin}'. "
                f"Uninstall one, or block it with SYNBENCH_DISABLE_PLUGINS={plugin}."
            )
        self._entries[name] = Registration(name=name, obj=obj, plugin=plugin)

    def get(self, name: str) -> T:
        """The object registered as ``name``.

        Raises:
            UnknownNameError: listing the valid names and the closest match.
        """
        try:
            return self._entries[name].obj
        except KeyError:
            raise unknown_name(self.kind, name, self._entries) from None

    def __getitem__(self, name: str) -> T:
        """``registry[name]``: the same as :meth:`get` (an unknown name raises ``UnknownNameError``)."""
        return self.get(name)

    def plugin_of(self, name: str) -> str:
        """The plugin that registered ``name``."""
        return self._entries[name].plugin

    def names(self) -> list[str]:
        """All registered names, sorted."""
        return sorted(self._entries)

    def in_registration_order(self) -> list[T]:
        """The registered objects in the order they were registered (built-ins first, then plugins)."""
        return [entry.obj for entry in self._entries.values()]

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[Registration]:
        return iter(self._entries[name] for name in self.names())

    def __len__(self) -> int:
        return len(self._entries)


def _protocol_members(protocol: type) -> list[str]:
    members = getattr(protocol, "__protocol_attrs__", None)
    if members is None:  # Python < 3.12
        members = {n for n in dir(protocol) if not n.startswith("_") and n not in ("register",)} | set(
            getattr(protocol, "__annotations__", {})
        )
    return sorted(members)
