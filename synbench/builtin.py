"""The core's own plugin: the standard and synergy metrics and the executors, registered like any plugin's."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from synbench.analysis.synergy_analysis import SYNERGY_METRICS
from synbench.analysis.synergy_extraction import SYNERGY_COUNTS
from synbench.errors import PluginError
from synbench.execution.executors import LocalExecutor
from synbench.execution.ray_executor import RayExecutor
from synbench.hookspecs import Register, hookimpl
from synbench.posture_metrics import POSTURE_METRICS
from synbench.standard_metrics import STANDARD_METRICS

COLUMN_ORDER = (
    "performance",
    "performance_energy",
    "ee_index",
    "energy",
    "energy_ref",
    "energy_index",
    "spatial_sa",
    "sa",
    "synergy_count",
    "synergy_count_nmf",
    "synergy_count_pa",
    "posture_vaf2",
    "posture_vaf2_chance",
    "posture_synergies_80",
    "posture_synergies_90",
    "ucm",
    "ucm_z",
    "ucm_z0",
    "ucm_excess",
    "window_error",
    "joint_correlation",
    "gait_phase",
    "return",
    "flagged",
    "window_length",
    "rollout_spread",
    "movement",
    "saturation",
)
"""The core's metrics by name in registration order = the order of leaderboard columns (a plugin's
metrics follow these)."""


def in_column_order(metrics: Iterable[Any], names: Sequence[str]) -> tuple[Any, ...]:
    """``metrics`` in the order of ``names``, which must name each of them exactly once.

    Raises:
        PluginError: a metric that ``names`` leaves out (it would not be registered), or a name that is no
            metric's: the order list and the metrics disagree, so neither silently wins.
    """
    by_name = {metric.name: metric for metric in metrics}
    left_out = [name for name in by_name if name not in names]
    unknown = [name for name in names if name not in by_name]
    repeated = sorted({name for name in names if list(names).count(name) > 1})
    if left_out or unknown or repeated:
        problems = [
            f"metrics missing from the order: {', '.join(left_out)}" if left_out else "",
            f"names without a metric: {', '.join(unknown)}" if unknown else "",
            f"names given twice: {', '.join(repeated)}" if repeated else "",
        ]
        raise PluginError(
            "synbench.builtin.COLUMN_ORDER and the core's metrics disagree ("
            + "; ".join(p for p in problems if p)
            + "); list every metric exactly once"
        )
    return tuple(by_name[name] for name in names)


METRIC_ORDER = in_column_order(
    (*STANDARD_METRICS, *SYNERGY_METRICS, *SYNERGY_COUNTS, *POSTURE_METRICS), COLUMN_ORDER
)
"""The core's metric objects in :data:`COLUMN_ORDER`."""


@hookimpl
def register_metrics(register: Register) -> None:
    """Register the standard metrics (performance, energy, ...), the synergy and the postural metrics."""
    for metric in METRIC_ORDER:
        register(metric)


@hookimpl
def register_executors(register: Register) -> None:
    """Register the local and the Ray executors."""
    register(LocalExecutor())
    register(RayExecutor())
