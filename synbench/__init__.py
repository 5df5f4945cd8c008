"""synbench: benchmark reinforcement-learning algorithms by motor synergy.

This module is the public API: the names a plugin author imports. Everything else is internal.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("synbench")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"

from synbench.errors import (
    DependencyNotInstalled,
    InvalidParameterError,
    PluginError,
    SuiteError,
    SynbenchError,
    UnknownNameError,
)
from synbench.hookspecs import hookimpl

__all__ = [
    "DependencyNotInstalled",
    "InvalidParameterError",
    "PluginError",
    "SuiteError",
    "SynbenchError",
    "UnknownNameError",
    "__version__",
    "hookimpl",
]
