"""Provenance recorded with every run: versions, machine, seeds, metric variants."""

from __future__ import annotations

import os
import platform
import socket
import sys
from importlib import metadata
from typing import Any

_VERSIONED = ("synbench", "numpy", "scipy", "torch", "mujoco", "gymnasium", "stable-baselines3", "rsl-rl-lib")


def _version(distribution: str) -> str | None:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def collect(plugin_versions: dict[str, str | None]) -> dict[str, Any]:
    """Versions of Python, synbench, the ML stack and the loaded plugins, and the machine's description."""
    return {
        "python": sys.version.split()[0],
        "packages": {name: _version(name) for name in _VERSIONED},
        "plugins": plugin_versions,
        "machine": {
            "hostname": socket.gethostname(),
            "os": platform.platform(),
            "arch": platform.machine(),
            "cpu": platform.processor() or platform.machine(),
            "cpu_count": os.cpu_count(),
        },
    }
