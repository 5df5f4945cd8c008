"""Aggregates of a report across its configurations, with stratified-bootstrap intervals.

IQM, mean, median and optimality gap, the probability of improvement of every algorithm pair, and
performance profiles.

The Python API behind ``synbench aggregate`` (docs/metrics.md §12). Each agent table of a JSON report
(:func:`synbench.leaderboard.build_report`) is one **task**, each finished cell one **run**. A metric's
run-level values are normalised per task by the min–max rule over every algorithm's runs of that task
(:func:`synbench.metrics.aggregates.min_max_normalise`), flipped where the metric is lower-is-better on
that task, so that 1 is always the task's best run; a descriptive metric (direction ``neither``) is
aggregated unflipped. Runs without a value (failed cells, not applicable) are left out and counted;
a task where some algorithm has no run is left out of that metric's aggregates and named.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from synbench.analysis.report_validity import report_metric_validity
from synbench.metrics import aggregates

DEFAULT_METRICS = ("performance", "spatial_sa", "spatial_sea", "fsa", "sea")
"""The metrics ``synbench aggregate`` aggregates unless told others."""

SAMPLE_EFFICIENCY_METRICS = ("performance", "sa")
"""The per-checkpoint metrics whose IQM over training ``aggregate_report`` draws (sample efficiency)."""

PROFILE_TAUS = np.linspace(0.0, 1.0, 21)
"""The thresholds of the performance profiles (normalised scores)."""


def _direction(definition: Mapping[str, Any], performance_kind: str) -> str:
    """The metric's direction on a task of ``performance_kind`` (``neither`` where a report states none)."""
    by_task = definition.get("direction_by_task") or {}
    return by_task.get(performance_kind) or definition.get("direction") or "neither"


def task_scores(
    report: Mapping[str, Any], metric: str
) -> tuple[list[str], dict[str, list[np.ndarray]], dict[str, int], list[str], list[str]]:
    """The raw run-level values of ``metric`` per algorithm and task.

    Returns:
        ``(tasks, scores, dropped, left_out, directions)``: the task labels kept, ``scores[algorithm][i]``
        the values of task i's finished runs, how many runs of each algorithm had no value, the tasks left
        out (some algorithm without a run), each kept task's direction (``higher``, ``lower``, ``neither``).

    Raises:
        KeyError: a metric the report has no run-level definition of.
    """
    definitions = {d["name"]: d for d in report["metrics"]}
    definition = definitions[metric]
    cells = [c for c in report["cells"] if c.get("status") == "done"]
    algorithms = list(dict.fromkeys(c["algorithm"] for c in cells))
    tasks, left_out, directions = [], [], []
    scores: dict[str, list[np.ndarray]] = {a: [] for a in algorithms}
    dropped = dict.fromkeys(algorithms, 0)
    for table in report["tables"]:
        label = table["agent"]
        members = [c for c in cells if c["agent_label"] == label]
        per_algorithm = {}
        for algorithm in algorithms:
            values = [c["run_metrics"].get(metric) for c in members if c["algorithm"] == algorithm]
            finite = [float(v) for v in values if v is not None and np.isfinite(v)]
            dropped[algorithm] += len(values) - len(finite)
            per_algorithm[algorithm] = np.asarray(finite)
        if not per_algorithm or any(v.size == 0 for v in per_algorithm.values()):  # no run, or a lacking one
            left_out.append(label)
            continue
        tasks.append(label)
        directions.append(_direction(definition, members[0].get("performance") or "distance"))
        for algorithm in algorithms:
            scores[algorithm].append(per_algorithm[algorithm])
    return tasks, scores, dropped, left_out, directions


def _normalised(
    scores: dict[str, list[np.ndarray]], directions: Sequence[str]
) -> dict[str, list[np.ndarray]]:
    """Min–max per task, each task flipped where its direction is ``lower``."""
    out: dict[str, list[np.ndarray]] = {a: [] for a in scores}
    for task, direction in enumerate(directions):
        one = {a: [scores[a][task]] for a in scores}
        scaled, _ = aggregates.min_max_normalise(one, higher_is_better=direction != "lower")
        for a in scores:
            out[a].append(scaled[a][0])
    return out


def _interval(interval: aggregates.Interval) -> dict[str, float]:
    return {"value": interval.value, "low": interval.low, "high": interval.high}


def aggregate(
    report: Mapping[str, Any],
    metric: str,
    reps: int = aggregates.DEFAULT_REPS,
    seed: int = aggregates.DEFAULT_SEED,
) -> dict[str, Any]:
    """The aggregates of one metric across the report's tasks (see the module docstring)."""
    tasks, raw, dropped, left_out, directions = task_scores(report, metric)
    out: dict[str, Any] = {
        "metric": metric,
        "validity": report_metric_validity(report, metric),  # None: not a synergy measure
        "tasks": tasks,
        "tasks_left_out": left_out,
        "directions": directions,
        "normalisation": "min-max per task over every algorithm's runs; 1 = the task's best run",
        "reps": reps,
        "seed": seed,
        "level": 0.95,
        "runs_without_value": dropped,
        "algorithms": {},
        "improvement": [],
        "profile": {"taus": PROFILE_TAUS.tolist()},
    }
    if not tasks:
        return out
    scores = _normalised(raw, directions)
    for algorithm, runs in scores.items():
        intervals, profiled = aggregates.bootstrap_all(
            runs, aggregates.AGGREGATES, reps, seed=seed, taus=PROFILE_TAUS
        )
        out["algorithms"][algorithm] = {
            "runs": int(sum(r.size for r in runs)),
            **{name: _interval(interval) for name, interval in intervals.items()},
        }
        assert profiled is not None
        profile, low, high = profiled
        out["profile"][algorithm] = {"profile": profile.tolist(), "low": low.tolist(), "high": high.tolist()}
    for x, y in itertools.permutations(scores, 2):
        interval = aggregates.improvement_interval(scores[x], scores[y], reps, seed=seed)
        out["improvement"].append({"x": x, "y": y, **_interval(interval)})
    return out


def sample_efficiency(
    report: Mapping[str, Any],
    metric: str,
    reps: int = aggregates.DEFAULT_REPS,
    seed: int = aggregates.DEFAULT_SEED,
) -> dict[str, Any]:
    """IQM of a per-checkpoint metric at each checkpoint across runs and tasks, with stratified intervals.

    Each task's checkpoint values are min–max normalised over every algorithm's checkpoints of that task
    (flipped where lower is better there). The x axis is env steps where every finished cell shares one
    checkpoint schedule, else the fraction of each cell's training budget (``"x": "fraction"``).
    """
    definitions = {d["name"]: d for d in report.get("checkpoint_metrics", [])}
    cells = [c for c in report["cells"] if c.get("status") == "done"]
    schedules = {tuple(cp["step"] for cp in c["checkpoints"]) for c in cells}
    by_steps = len(schedules) == 1
    out: dict[str, Any] = {
        "metric": metric,
        "x": "env steps" if by_steps else "fraction",
        "reps": reps,
        "curves": {},
    }
    if not cells or metric not in definitions:
        return out
    definition = definitions[metric]
    per: dict[str, dict[float, list[list[float]]]] = {}
    tasks = list(dict.fromkeys(c["agent_label"] for c in cells))
    for t, label in enumerate(tasks):
        members = [c for c in cells if c["agent_label"] == label]
        values = [cp["metrics"].get(metric) for c in members for cp in c["checkpoints"]]
        finite = [float(v) for v in values if v is not None and np.isfinite(v)]
        if not finite:
            continue
        low, high = min(finite), max(finite)
        lower = _direction(definition, members[0].get("performance") or "distance") == "lower"
        for c in members:
            total = max(1, c["checkpoints"][-1]["step"]) if c["checkpoints"] else 1
            for cp in c["checkpoints"]:
                value = cp["metrics"].get(metric)
                if value is None or not np.isfinite(value):
                    continue
                scaled = 0.5 if high == low else (float(value) - low) / (high - low)
                x = float(cp["step"]) if by_steps else round(cp["step"] / total, 3)
                grid = per.setdefault(c["algorithm"], {}).setdefault(x, [[] for _ in tasks])
                grid[t].append(1.0 - scaled if lower else scaled)
    for algorithm, points in per.items():
        curve = []
        for x in sorted(points):
            runs = [np.asarray(v) for v in points[x] if v]
            interval = aggregates.bootstrap(runs, aggregates.iqm, reps, seed=seed)
            curve.append({"x": x, "value": interval.value, "low": interval.low, "high": interval.high})
        out["curves"][algorithm] = curve
    return out


def aggregate_report(
    report: Mapping[str, Any],
    metrics: Sequence[str] = DEFAULT_METRICS,
    reps: int = aggregates.DEFAULT_REPS,
    seed: int = aggregates.DEFAULT_SEED,
) -> dict[str, Any]:
    """:func:`aggregate` for each metric the report defines (the others named in ``unknown``)."""
    known = {d["name"] for d in report["metrics"]}
    checkpoint_known = {d["name"] for d in report.get("checkpoint_metrics", [])}
    return {
        "schema": "synbench.aggregates",
        "schema_version": 1,
        "aggregates": [aggregate(report, m, reps, seed) for m in metrics if m in known],
        "sample_efficiency": [
            sample_efficiency(report, m, reps, seed)
            for m in SAMPLE_EFFICIENCY_METRICS
            if m in checkpoint_known
        ],
        "unknown": [m for m in metrics if m not in known],
    }
