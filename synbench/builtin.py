"""The core's own plugin: the standard metrics and the executors, registered like any plugin's."""

from __future__ import annotations

from synbench.executors import LocalExecutor, RayExecutor
from synbench.hookspecs import Register, hookimpl
from synbench.standard_metrics import STANDARD_METRICS


@hookimpl
def register_metrics(register: Register) -> None:
    """Register performance, return, energy, energy_ref, energy_index, performance_energy, ee_index."""
    for metric in STANDARD_METRICS:
        register(metric)


@hookimpl
def register_executors(register: Register) -> None:
    """Register the local and the Ray executors."""
    register(LocalExecutor())
    register(RayExecutor())
