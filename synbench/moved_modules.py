"""Module paths that moved into packages, kept importable until synbench 0.2: one table, one import hook.

``import synbench.collector`` (the path docs/metrics.md named before the execution family became a package)
gives the very module ``synbench.execution.collector`` — the same object, so ``isinstance`` checks and
monkeypatches see one module — with a :class:`DeprecationWarning` naming the new path and the version that
removes the old one. :data:`MOVED` is the one list of moved paths; :func:`install` (called by
``synbench/__init__.py``) puts the hook on :data:`sys.meta_path`, where it answers for those names only.

Only the standard library and :mod:`synbench.deprecation` are imported here.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
from types import ModuleType

from synbench.deprecation import warn_deprecated

_FAMILIES: dict[str, tuple[str, ...]] = {
    "config": (
        "suite", "suite_model", "suite_errors", "suite_profiles", "overlay", "toml_values", "toml_depth",
        "agent_configurations", "algorithm_sweeps",
    ),
    "execution": (
        "cell", "cells", "cell_schedules", "cell_messages", "cell_runner", "cell_group", "collector",
        "recorder", "executors", "ray_executor",
    ),
    "analysis": (
        "synergy_analysis", "synergy_extraction", "synergy_report", "synergy_controls", "controls",
        "checkpoint_context", "robustness", "studies", "aggregation", "validity", "report_validity",
        "area_candidates",
    ),
}  # fmt: skip

MOVED: dict[str, str] = {
    **{f"synbench.{name}": f"synbench.{home}.{name}" for home, names in _FAMILIES.items() for name in names},
    "synbench.baseline": "synbench.gate.baseline",
    "synbench.baseline_check": "synbench.gate.check",
    "synbench.tolerance": "synbench.gate.tolerance",
}
"""Each old module path and the path it moved to (``"synbench.cells"`` → ``"synbench.execution.cells"``)."""


class _MovedModuleLoader(importlib.abc.Loader):
    """Loads an old path as the module at its new path, warning once per import of the old name."""

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> None:
        return None  # a placeholder module; exec_module puts the moved one in its place

    def exec_module(self, module: ModuleType) -> None:
        old = module.__name__
        new = MOVED[old]
        warn_deprecated(f"{old} is deprecated: import {new}", "0.2")
        sys.modules[old] = importlib.import_module(new)  # the import system returns what sys.modules holds


class MovedModuleFinder(importlib.abc.MetaPathFinder):
    """Finds the old paths of :data:`MOVED` (and nothing else) on :data:`sys.meta_path`."""

    def find_spec(self, fullname: str, path: object = None, target: object = None):
        """The spec of an old path of :data:`MOVED`; ``None`` (not ours) for every other name."""
        if fullname not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, _LOADER)


_LOADER = _MovedModuleLoader()


def install() -> None:
    """Put :class:`MovedModuleFinder` first on :data:`sys.meta_path`, once."""
    if not any(isinstance(finder, MovedModuleFinder) for finder in sys.meta_path):
        sys.meta_path.insert(0, MovedModuleFinder())


__all__ = ["MOVED", "MovedModuleFinder", "install"]
