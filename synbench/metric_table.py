"""The metric table: what every metric of a run is, derived once from the registered metrics.

A registered :class:`synbench.api.Metric` is the single source of truth about a metric: its name, label,
unit, direction, and — through :class:`RunLevel` entries — how its per-checkpoint series becomes
run-level values (FSA, DSA and SEA are the ``sa`` metric's run-level values). Leaderboard columns,
units, directions, CSV columns and comparisons are all read from the table built here, and the store
records each run's table, so a report of an old store renders without the plugin that defined a metric.

Only the standard library and numpy are imported here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np

from synbench.api import Direction
from synbench.errors import PluginError

DIRECTIONS: tuple[Direction, ...] = ("higher", "lower", "neither")

Reduction = Callable[[np.ndarray, np.ndarray], "float | None"]
"""``(steps, values) -> value``: steps (C,) in env steps, values (C,) finite, in training order, C >= 1."""


# --------------------------------------------------------------------------------------------------
# Reductions: a per-checkpoint series → one run-level value
# --------------------------------------------------------------------------------------------------
def _final(steps: np.ndarray, values: np.ndarray) -> float | None:
    return float(values[-1])


def _first(steps: np.ndarray, values: np.ndarray) -> float | None:
    return float(values[0])


def _delta(steps: np.ndarray, values: np.ndarray) -> float | None:
    return float(values[-1] - values[0]) if values.size >= 2 else None


def _range(steps: np.ndarray, values: np.ndarray) -> float | None:
    return float(values.max() - values.min()) if values.size >= 2 else None


def _max(steps: np.ndarray, values: np.ndarray) -> float | None:
    return float(values.max())


def _min(steps: np.ndarray, values: np.ndarray) -> float | None:
    return float(values.min())


def _mean(steps: np.ndarray, values: np.ndarray) -> float | None:
    return float(values.mean())


def _sum(steps: np.ndarray, values: np.ndarray) -> float | None:
    return float(values.sum())


def _area(steps: np.ndarray, values: np.ndarray) -> float | None:
    if values.size < 2 or steps[-1] == steps[0]:
        return float(values[0]) if values.size == 1 else None
    progress = (steps - steps[0]) / (steps[-1] - steps[0])
    return float(np.sum(np.diff(progress) * (values[1:] + values[:-1]) / 2.0))


def settle_step(steps: np.ndarray, values: np.ndarray, fraction: float) -> float | None:
    """The env steps from which a series keeps ``fraction`` of its final value: its convergence.

    The threshold is ``t = v_last − (1 − fraction)·|v_last|·d``, where d = sign(v_last − v_first) is the
    way the series moved over training: for a rising series (a distance, higher is better) ``t =
    fraction·v_last`` when v_last > 0, i.e. "reaches 90 % of its final performance"; for a falling one
    (an RMS error, lower is better) ``t = (2 − fraction)·v_last``, "comes within 10 % of its final
    error". The scale is |v_last|, the distance from zero, not from the first checkpoint, so a run that
    is already near its final value at the first checkpoint converges early instead of being measured
    against its own head start.

    Noise: the level must be *kept*. i is the first checkpoint from which every later checkpoint is on
    the far side of t (v ≥ t for d = +1, v ≤ t for d = −1); a lucky early spike that falls back again
    does not count, an overshoot beyond the last value does. The result is interpolated linearly between
    checkpoint i − 1 and i where v crosses t, so it is not rounded to the checkpoint grid; for i = 0 (the
    whole series is past t) it is steps[0], "at or before the first checkpoint".

    Args:
        steps: env steps of the checkpoints, (C,), increasing.
        values: the metric at those checkpoints, (C,), finite.
        fraction: in (0, 1], e.g. 0.9.

    Returns:
        The env steps (a float) in [steps[0], steps[-1]], or ``None`` with fewer than 2 checkpoints or
        when v_last = v_first (a series that did not move has no way to converge).
    """
    if values.size < 2 or values[-1] == values[0]:
        return None
    way = 1.0 if values[-1] > values[0] else -1.0
    threshold = values[-1] - (1.0 - fraction) * abs(values[-1]) * way
    return steps_kept_past(steps, values, float(threshold), way)


def steps_kept_past(
    steps: np.ndarray, values: np.ndarray, threshold: float, way: float = 1.0
) -> float | None:
    """The env steps from which a series stays past ``threshold``: :func:`settle_step`'s rule, any level.

    ``way`` = +1: past means ``v ≥ threshold`` (a distance), −1: ``v ≤ threshold`` (an error). i is the
    first checkpoint from which every later one is past it; the crossing between checkpoints i − 1 and
    i is interpolated linearly; ``steps[0]`` when the whole series is past it. A fixed level shared by
    several runs (e.g. 90 % of the weakest group's final distance) compares how soon each gets there
    even when none has converged to its own final value yet.

    Args:
        steps: env steps of the checkpoints, (C,), increasing.
        values: the metric at those checkpoints, (C,), finite.
        threshold: the level, in the metric's unit.
        way: +1.0 or −1.0, the side of ``threshold`` that counts as past it.

    Returns:
        The env steps (a float) in [steps[0], steps[-1]], or ``None`` when the last checkpoint is not
        past the level (the run does not keep it within its budget) or there are no checkpoints.
    """
    if values.size == 0 or way * (values[-1] - threshold) < 0:
        return None
    short = np.flatnonzero(way * (values - threshold) < 0)  # checkpoints not yet past the threshold
    if short.size == 0:
        return float(steps[0])
    i = int(short[-1]) + 1  # <= C - 1: the last value is past the threshold
    share = (threshold - values[i - 1]) / (values[i] - values[i - 1])
    return float(steps[i - 1] + share * (steps[i] - steps[i - 1]))


REDUCTIONS: dict[str, tuple[Reduction, str]] = {
    "final": (_final, "value at the last checkpoint"),
    "first": (_first, "value at the first checkpoint"),
    "delta": (_delta, "last − first (signed; needs 2 checkpoints)"),
    "range": (_range, "max − min (needs 2 checkpoints)"),
    "max": (_max, "largest value over the checkpoints"),
    "min": (_min, "smallest value over the checkpoints"),
    "mean": (_mean, "mean over the checkpoints"),
    "sum": (_sum, "sum over the checkpoints"),
    "area": (_area, "trapezoidal area under the curve over training progress 0..1 (its time average)"),
    "mean_last:K": (_mean, "mean of the last K checkpoints, e.g. mean_last:5"),
    "settle:F": (
        lambda steps, values: settle_step(steps, values, 0.9),
        "env steps from which the series stays past F (0 < F <= 1) of its last value, in the way it moved "
        "(a rising distance: >= F·last; a falling error: <= (2 − F)·last), interpolated between "
        "checkpoints, e.g. settle:0.9 (needs 2 checkpoints)",
    ),
}
"""The standard reductions by name, with their meaning (``mean_last:K`` takes any positive K,
``settle:F`` any fraction 0 < F <= 1; the entry under ``settle:F`` itself is F = 0.9)."""


def _fraction(text: str) -> float | None:
    """``text`` as a fraction in (0, 1], or ``None``."""
    try:
        value = float(text)
    except ValueError:
        return None
    return value if 0.0 < value <= 1.0 else None


def reduction(name: str) -> Reduction:
    """The reduction called ``name`` (a key of :data:`REDUCTIONS`, ``mean_last:K`` or ``settle:F``).

    Raises:
        ValueError: for an unknown name, listing the valid ones.
    """
    if name.startswith("mean_last:"):
        count = name.removeprefix("mean_last:")
        if count.isdigit() and int(count) >= 1:
            k = int(count)
            return lambda steps, values: float(values[-k:].mean())
    elif name.startswith("settle:"):
        fraction = _fraction(name.removeprefix("settle:"))
        if fraction is not None:
            return lambda steps, values: settle_step(steps, values, fraction)
    elif name in REDUCTIONS:
        return REDUCTIONS[name][0]
    raise ValueError(f"unknown reduction {name!r}; valid: {', '.join(REDUCTIONS)}")


# --------------------------------------------------------------------------------------------------
# What a metric declares
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunLevel:
    """One run-level value that a per-checkpoint metric produces, and where reports show it.

    Attributes:
        name: the run-level metric's name (a column in tables, a key of ``run_metrics``); must be unique
            across all metrics.
        reduce: how the series becomes one value: a name of :data:`REDUCTIONS` (``"final"``, ``"first"``,
            ``"delta"``, ``"range"``, ``"max"``, ``"min"``, ``"mean"``, ``"sum"``, ``"area"``,
            ``"mean_last:K"``, ``"settle:F"``) or a callable ``(steps (C,), values (C,)) -> float | None``.
        label: column heading (default: the metric's label for ``final`` or a value named like the
            metric, else ``name``).
        description: one line for listings and docs (default: the metric's description and the reduction).
        unit: unit of the value (default: the metric's unit).
        direction: ``"higher"``/``"lower"`` is better, or ``"neither"`` (default: the metric's).
        column: ``"main"`` (a leaderboard column) or ``"extra"`` (summarised in ``extra_columns`` only).
        tasks: performance kinds whose leaderboards show it as a main column (``None``: all of them).
        respects_flags: leave checkpoints flagged near-static out of the series when the suite sets
            ``evaluation.exclude_flagged``, and treat a checkpoint without a value as flagged (``final``
            is then the last checkpoint that has one); the synergy areas do this.
    """

    name: str
    reduce: str | Reduction = "final"
    label: str | None = None
    description: str | None = None
    unit: str | None = None
    direction: Direction | None = None
    column: Literal["main", "extra"] = "main"
    tasks: tuple[str, ...] | None = None
    respects_flags: bool = False


@dataclass(frozen=True)
class SynergyMeasure:
    """What a synergy metric measures, so that synbench can check it on controls of known synergy.

    A metric that declares one (its optional ``synergy`` attribute) is measured on synthetic policies with
    k = 1, 2, 3 … J synergies and on still and copied ones, at each run's own shape and protocol
    (:mod:`synbench.analysis.validity`, docs/controls.md), and every report marks its values valid or not
    there.

    Attributes:
        kind: ``"area"`` (higher = fewer components reconstruct the signal = more synergy: it must fall as
            k grows) or ``"count"`` (the number of synergies: it must rise with k).
        across_trials: it reads the variation between rollouts (the spatiotemporal areas), so R copies of
            one rollout must not score as coordination; ``False`` for a measure of the movement within
            the rollouts (spatial PCA), which replicating a rollout leaves unchanged.
    """

    kind: Literal["area", "count"]
    across_trials: bool = False

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (the store's metric table)."""
        return {"kind": self.kind, "across_trials": self.across_trials}


@dataclass(frozen=True)
class RunMetricDefinition:
    """One row of a run's metric table, fully resolved (what the store records, as a plain dict).

    Attributes:
        name, label, unit, direction, description: as declared (defaults filled in).
        source: the per-checkpoint metric whose series it reduces.
        reduce: the reduction's name (a callable's qualified name for a custom reduction).
        column, tasks, respects_flags: see :class:`RunLevel`.
        label_by_task, direction_by_task, unit_by_task: overrides per performance kind (e.g.
            ``performance`` is a distance, m, higher, for running tasks, an RMS error, m, lower, for
            tracking tasks and a success rate, dimensionless, higher, where the agent says).
    """

    name: str
    source: str
    reduce: str
    label: str
    unit: str
    direction: Direction
    description: str
    column: Literal["main", "extra"] = "main"
    tasks: tuple[str, ...] | None = None
    respects_flags: bool = False
    label_by_task: Mapping[str, str] = field(default_factory=dict)
    direction_by_task: Mapping[str, Direction] = field(default_factory=dict)
    unit_by_task: Mapping[str, str] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (the store's and the report's ``metrics`` entries)."""
        data = asdict(self)
        data["tasks"] = None if self.tasks is None else list(self.tasks)
        data["label_by_task"] = dict(self.label_by_task)
        data["direction_by_task"] = dict(self.direction_by_task)
        data["unit_by_task"] = dict(self.unit_by_task)
        return data

    def shown_for(self, task: str) -> bool:
        """Whether a leaderboard of performance kind ``task`` shows it as a main column."""
        return self.column == "main" and (self.tasks is None or task in self.tasks)

    def direction_for(self, task: str) -> Direction:
        """The direction on a task of performance kind ``task``."""
        return self.direction_by_task.get(task, self.direction)

    def label_for(self, task: str) -> str:
        """The column heading on a task of performance kind ``task``."""
        return self.label_by_task.get(task, self.label)

    def unit_for(self, task: str) -> str:
        """The unit on a task of performance kind ``task``."""
        return self.unit_by_task.get(task, self.unit)


@dataclass(frozen=True)
class CheckpointMetricDefinition:
    """A per-checkpoint metric as a run records it: name, label, unit, direction, description."""

    name: str
    label: str
    unit: str
    direction: Direction
    description: str
    direction_by_task: Mapping[str, Direction] = field(default_factory=dict)
    synergy: SynergyMeasure | None = None
    unit_by_task: Mapping[str, str] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        data = {**asdict(self), "direction_by_task": dict(self.direction_by_task)}
        data["synergy"] = None if self.synergy is None else self.synergy.as_dict()
        data["unit_by_task"] = dict(self.unit_by_task)
        return data


@dataclass(frozen=True)
class MetricTable:
    """The metrics of one run: per-checkpoint definitions and the run-level values derived from them."""

    checkpoint: tuple[CheckpointMetricDefinition, ...]
    run: tuple[RunMetricDefinition, ...]
    reducers: Mapping[str, Reduction] = field(default_factory=dict, compare=False, repr=False)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form, as the store records it."""
        return {
            "checkpoint": [d.as_dict() for d in self.checkpoint],
            "run": [d.as_dict() for d in self.run],
        }

    def run_names(self) -> list[str]:
        """The run-level metric names, in table order."""
        return [d.name for d in self.run]


def run_definitions_from_dicts(rows: Sequence[Mapping[str, Any]]) -> tuple[RunMetricDefinition, ...]:
    """Rebuild run-level definitions from their stored dicts (see :meth:`RunMetricDefinition.as_dict`)."""
    known = set(RunMetricDefinition.__dataclass_fields__)
    result = []
    for row in rows:
        data = {k: v for k, v in row.items() if k in known}
        data["tasks"] = None if data.get("tasks") is None else tuple(data["tasks"])
        result.append(RunMetricDefinition(**data))
    return tuple(result)


def _direction(value: Any, owner: str) -> Direction:
    if value not in DIRECTIONS:
        raise PluginError(f"{owner}: direction must be one of {', '.join(DIRECTIONS)}, got {value!r}")
    return value


def _reduce_name(reduce: str | Reduction, owner: str) -> tuple[str, Reduction]:
    if isinstance(reduce, str):
        try:
            return reduce, reduction(reduce)
        except ValueError as exc:
            raise PluginError(f"{owner}: {exc}") from None
    if callable(reduce):
        return "custom:" + getattr(reduce, "__qualname__", type(reduce).__name__), reduce
    raise PluginError(f"{owner}: reduce must be a reduction name or a callable, got {reduce!r}")


def declared_run_levels(metric: Any) -> tuple[RunLevel, ...]:
    """What ``metric`` declares in ``run_level``; one ``final`` value under its own name by default."""
    declared = getattr(metric, "run_level", None)
    if declared is None:
        return (RunLevel(metric.name),)
    return tuple(declared)


def build_metric_table(metrics: Iterable[Any], plugin_of: Callable[[str], str] | None = None) -> MetricTable:
    """Resolve the registered metrics (in registration order) into a run's metric table.

    Args:
        metrics: objects following :class:`synbench.api.Metric`.
        plugin_of: metric name → plugin name, for messages.

    Raises:
        PluginError: for an invalid direction or reduction, or two metrics declaring the same
            run-level name (naming both).
    """
    checkpoint, run, reducers = [], [], {}
    owners: dict[str, str] = {}
    for metric in metrics:
        plugin = f" (plugin '{plugin_of(metric.name)}')" if plugin_of else ""
        owner = f"metric '{metric.name}'{plugin}"
        direction = _direction(metric.direction, owner)
        by_task = {k: _direction(v, owner) for k, v in dict(getattr(metric, "direction_by_task", {})).items()}
        label = getattr(metric, "label", None) or metric.name
        label_by_task = dict(getattr(metric, "label_by_task", {}) or {})
        unit_by_task = {str(k): str(v) for k, v in dict(getattr(metric, "unit_by_task", {}) or {}).items()}
        synergy = getattr(metric, "synergy", None)
        if synergy is not None and not isinstance(synergy, SynergyMeasure):
            raise PluginError(f"{owner}: synergy must be a synbench.SynergyMeasure or None, got {synergy!r}")
        checkpoint.append(
            CheckpointMetricDefinition(
                metric.name, label, metric.unit, direction, metric.description, by_task, synergy, unit_by_task
            )
        )
        for level in declared_run_levels(metric):
            if not isinstance(level, RunLevel):
                raise PluginError(f"{owner}: run_level entries must be synbench.RunLevel, got {level!r}")
            if level.name in owners:
                raise PluginError(
                    f"run-level metric '{level.name}' is declared by {owners[level.name]} and by {owner}; "
                    f"rename one of them"
                )
            if level.column not in ("main", "extra"):
                raise PluginError(f"{owner}: run_level '{level.name}': column must be 'main' or 'extra'")
            owners[level.name] = owner
            name, reducer = _reduce_name(level.reduce, f"{owner}: run_level '{level.name}'")
            reducers[level.name] = reducer
            final = name == "final"
            inherits = level.direction is None
            run.append(
                RunMetricDefinition(
                    name=level.name,
                    source=metric.name,
                    reduce=name,
                    label=level.label or (label if final or level.name == metric.name else level.name),
                    unit=metric.unit if level.unit is None else level.unit,
                    direction=direction if inherits else _direction(level.direction, owner),
                    description=level.description
                    or f"{metric.description} — {REDUCTIONS.get(name, ('', name))[1] or name}",
                    column=level.column,
                    tasks=None if level.tasks is None else tuple(level.tasks),
                    respects_flags=level.respects_flags,
                    label_by_task=label_by_task if final and level.label is None else {},
                    direction_by_task=by_task if inherits else {},
                    unit_by_task=unit_by_task if level.unit is None else {},
                )
            )
    return MetricTable(tuple(checkpoint), tuple(run), reducers)


# --------------------------------------------------------------------------------------------------
# Computing a cell's run-level values
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SeriesPoint:
    """One checkpoint as the run-level computation sees it: env steps, flag and metric values."""

    step: int
    flagged: bool
    metrics: Mapping[str, float | None]


def run_level_values(
    table: MetricTable, checkpoints: Sequence[SeriesPoint], exclude_flagged: bool
) -> dict[str, float | None]:
    """Every run-level value of one cell.

    For each definition, the series is the source metric's values over the checkpoints in training
    order, leaving out — for definitions that respect flags, when ``exclude_flagged`` — flagged
    checkpoints, and then checkpoints without a finite value; an empty series gives ``None``. ``final``
    and ``first`` are the values at the last and first checkpoint, ``None`` if that checkpoint has none;
    for a definition that respects flags, an undefined value is itself a flag (an undefined synergy),
    so they take the last and first checkpoint that has a value.
    """
    result: dict[str, float | None] = {}
    for definition in table.run:
        points = [
            (c.step, c.metrics.get(definition.source))
            for c in checkpoints
            if not (exclude_flagged and definition.respects_flags and c.flagged)
        ]
        kept = [(s, float(v)) for s, v in points if v is not None and math.isfinite(v)]
        endpoint = {"final": -1, "first": 0}.get(definition.reduce)
        strict = endpoint is not None and not definition.respects_flags
        if strict and points and (not kept or kept[endpoint][0] != points[endpoint][0]):
            kept = []  # the last (first) checkpoint has no value: final (first) does not apply
        if not kept:
            result[definition.name] = None
            continue
        steps = np.array([s for s, _ in kept], dtype=float)
        values = np.array([v for _, v in kept], dtype=float)
        value = table.reducers[definition.name](steps, values)
        result[definition.name] = None if value is None or not math.isfinite(value) else float(value)
    return result
