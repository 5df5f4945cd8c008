"""The core's own plugin: the standard and synergy metrics and the executors, registered like any plugin's."""

from __future__ import annotations

from synbench.executors import LocalExecutor
from synbench.hookspecs import Register, hookimpl
from synbench.ray_executor import RayExecutor
from synbench.standard_metrics import STANDARD_METRICS
from synbench.synergy_analysis import (
    FLAGGED,
    ROLLOUT_SPREAD,
    SPATIAL_SURFACE_AREA,
    SURFACE_AREA,
    WINDOW_LENGTH,
)

_BY_NAME = {metric.name: metric for metric in STANDARD_METRICS}
METRIC_ORDER = (
    *(_BY_NAME[name] for name in ("performance", "performance_energy", "ee_index")),
    *(_BY_NAME[name] for name in ("energy", "energy_ref", "energy_index")),
    SURFACE_AREA,
    SPATIAL_SURFACE_AREA,
    *(_BY_NAME[name] for name in ("ucm", "ucm_z", "ucm_z0", "ucm_excess")),
    *(_BY_NAME[name] for name in ("window_error", "joint_correlation", "gait_phase", "return")),
    FLAGGED,
    WINDOW_LENGTH,
    ROLLOUT_SPREAD,
)
"""Registration order = the order of leaderboard columns (a plugin's metrics follow these)."""


@hookimpl
def register_metrics(register: Register) -> None:
    """Register the standard metrics (performance, energy, ...) and the synergy metrics (sa, ...)."""
    for metric in METRIC_ORDER:
        register(metric)


@hookimpl
def register_executors(register: Register) -> None:
    """Register the local and the Ray executors."""
    register(LocalExecutor())
    register(RayExecutor())
