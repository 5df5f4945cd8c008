"""Aggregates across tasks with stratified bootstrap confidence intervals (Agarwal et al., NeurIPS 2021).

Pure functions on numpy arrays (numpy and scipy only; docs/metrics.md §12). The definitions are those of
the rliable library ("Deep RL at the edge of the statistical precipice"), re-implemented here because
rliable pins an old ``arch`` that does not install on current Python; tests/test_aggregates.py checks them
against independent computations (scipy's trimmed mean and Mann–Whitney U):

- a **score set** is one array of runs per task (``list`` of 1-D arrays: tasks may have different numbers of
  finished runs; NaN entries, failed or not-applicable runs, are dropped and counted);
- **IQM** = the mean of the middle 50 % of all runs' scores pooled over tasks (as
  ``scipy.stats.trim_mean(·, 0.25)``); **mean** over all runs; **median** of the per-task means;
  **optimality gap** = γ − mean(min(score, γ)), γ = 1 on normalised scores (lower is better);
- **stratified bootstrap**: each resample draws, for every task independently, as many runs as that task
  has, with replacement, from that task's runs (rliable's ``StratifiedBootstrap``; with one task it is the
  ordinary bootstrap over runs); a percentile interval of the resampled statistic;
- **probability of improvement** P(X > Y) = the mean over tasks of the Mann–Whitney probability
  P(x > y) + ½ P(x = y) between the two algorithms' runs on that task; its interval resamples X and Y
  independently, each stratified by task;
- **performance profile**: for each threshold τ, the fraction of runs with a score above τ, averaged over
  tasks (rliable's ``run_score_distribution``), with stratified-bootstrap bands.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

Scores = Sequence[np.ndarray]
"""One 1-D array of run scores per task."""

DEFAULT_REPS = 2000
"""Bootstrap resamples (rliable's default is 50,000; 2,000 keeps a report fast; ``--reps`` raises it)."""

DEFAULT_SEED = 20211206
"""Seed of every bootstrap (NeurIPS 2021's first day): an interval is reproducible."""


def clean(scores: Scores) -> tuple[list[np.ndarray], int]:
    """Each task's finite scores, and how many NaN or infinite entries were dropped."""
    kept, dropped = [], 0
    for task in scores:
        task = np.asarray(task, dtype=float).ravel()
        finite = np.isfinite(task)
        dropped += int(np.sum(~finite))
        kept.append(task[finite])
    return kept, dropped


def iqm(scores: Scores) -> float:
    """Interquartile mean of all runs' scores, pooled over tasks.

    ``scipy.stats.trim_mean(pooled, 0.25)``, written out (its argument checks cost ten times the mean in a
    bootstrap loop): the mean of the sorted scores without the ⌊n/4⌋ lowest and the ⌊n/4⌋ highest.
    """
    pooled = np.sort(np.concatenate([np.asarray(t, dtype=float) for t in scores]))
    cut = int(0.25 * pooled.size)
    return float(np.mean(pooled[cut : pooled.size - cut]))


def mean(scores: Scores) -> float:
    """Mean of all runs' scores, pooled over tasks."""
    return float(np.mean(np.concatenate([np.asarray(t, dtype=float) for t in scores])))


def median(scores: Scores) -> float:
    """Median over tasks of each task's mean score."""
    return float(np.median([np.mean(t) for t in scores]))


def optimality_gap(scores: Scores, gamma: float = 1.0) -> float:
    """γ − mean(min(score, γ)) over all runs: how far below γ the runs fall on average (lower is better)."""
    pooled = np.concatenate([np.asarray(t, dtype=float) for t in scores])
    return float(gamma - np.mean(np.minimum(pooled, gamma)))


AGGREGATES: dict[str, Callable[[Scores], float]] = {
    "iqm": iqm,
    "mean": mean,
    "median": median,
    "optimality_gap": optimality_gap,
}
"""The aggregate statistics by name (the order reports show them in)."""


def _resample(scores: Scores, rng: np.random.Generator) -> list[np.ndarray]:
    return [t[rng.integers(0, t.size, t.size)] for t in scores]


@dataclass(frozen=True)
class Interval:
    """A point estimate with its stratified-bootstrap percentile interval.

    Attributes:
        value: the statistic of the scores themselves.
        low, high: the interval's ends.
        level: its coverage (0.95).
        reps: bootstrap resamples.
    """

    value: float
    low: float
    high: float
    level: float
    reps: int


def bootstrap(
    scores: Scores,
    statistic: Callable[[Scores], float],
    reps: int = DEFAULT_REPS,
    level: float = 0.95,
    seed: int = DEFAULT_SEED,
) -> Interval:
    """``statistic(scores)`` with a stratified-bootstrap percentile interval.

    Raises:
        ValueError: a task without runs.
    """
    scores = [np.asarray(t, dtype=float) for t in scores]
    if not scores or any(t.size == 0 for t in scores):
        raise ValueError("every task needs at least one run to bootstrap")
    rng = np.random.default_rng(seed)
    values = np.array([statistic(_resample(scores, rng)) for _ in range(reps)])
    tail = 100.0 * (1.0 - level) / 2.0
    low, high = np.percentile(values, [tail, 100.0 - tail])
    return Interval(statistic(scores), float(low), float(high), level, reps)


def bootstrap_all(
    scores: Scores,
    statistics: dict[str, Callable[[Scores], float]],
    reps: int = DEFAULT_REPS,
    level: float = 0.95,
    seed: int = DEFAULT_SEED,
    taus: np.ndarray | None = None,
) -> tuple[dict[str, Interval], tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
    """Every statistic of ``statistics`` (and the profile at ``taus``) on the same stratified resamples.

    As rliable does (its ``get_interval_estimates`` takes one function returning every aggregate): one
    resampling per replicate, so the intervals of the aggregates are computed alike and at a quarter of the
    cost. With one statistic the result equals :func:`bootstrap`'s (the same draws).
    """
    scores = [np.asarray(t, dtype=float) for t in scores]
    if not scores or any(t.size == 0 for t in scores):
        raise ValueError("every task needs at least one run to bootstrap")
    rng = np.random.default_rng(seed)
    values = {name: np.empty(reps) for name in statistics}
    curves = None if taus is None else np.empty((reps, len(taus)))
    for rep in range(reps):
        resample = _resample(scores, rng)
        for name, statistic in statistics.items():
            values[name][rep] = statistic(resample)
        if curves is not None:
            curves[rep] = score_distribution(resample, taus)
    tail = 100.0 * (1.0 - level) / 2.0
    intervals = {}
    for name, statistic in statistics.items():
        low, high = np.percentile(values[name], [tail, 100.0 - tail])
        intervals[name] = Interval(statistic(scores), float(low), float(high), level, reps)
    profile = None
    if curves is not None:
        low, high = np.percentile(curves, [tail, 100.0 - tail], axis=0)
        profile = (score_distribution(scores, taus), low, high)
    return intervals, profile


def probability_of_improvement(x: Scores, y: Scores) -> float:
    """P(X > Y): the mean over tasks of P(x > y) + ½ P(x = y) between the runs of X and Y on the task."""
    if len(x) != len(y):
        raise ValueError(f"X and Y must have the same tasks, got {len(x)} and {len(y)}")
    per_task = []
    for a, b in zip(x, y, strict=True):
        a, b = np.asarray(a, dtype=float)[:, None], np.asarray(b, dtype=float)[None, :]
        per_task.append(float(np.mean((a > b) + 0.5 * (a == b))))
    return float(np.mean(per_task))


def improvement_interval(
    x: Scores, y: Scores, reps: int = DEFAULT_REPS, level: float = 0.95, seed: int = DEFAULT_SEED
) -> Interval:
    """:func:`probability_of_improvement` with an interval resampling X and Y independently, by task."""
    x = [np.asarray(t, dtype=float) for t in x]
    y = [np.asarray(t, dtype=float) for t in y]
    rng = np.random.default_rng(seed)
    values = np.array([probability_of_improvement(_resample(x, rng), _resample(y, rng)) for _ in range(reps)])
    tail = 100.0 * (1.0 - level) / 2.0
    low, high = np.percentile(values, [tail, 100.0 - tail])
    return Interval(probability_of_improvement(x, y), float(low), float(high), level, reps)


def score_distribution(scores: Scores, taus: np.ndarray) -> np.ndarray:
    """For each τ the fraction of runs scoring above τ, averaged over tasks: shape (len(taus),)."""
    taus = np.asarray(taus, dtype=float)
    return np.mean(
        [np.mean(np.asarray(t, dtype=float)[:, None] > taus[None, :], axis=0) for t in scores], axis=0
    )


def performance_profile(
    scores: Scores, taus: np.ndarray, reps: int = DEFAULT_REPS, level: float = 0.95, seed: int = DEFAULT_SEED
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`score_distribution` with stratified-bootstrap percentile bands: (profile, low, high)."""
    scores = [np.asarray(t, dtype=float) for t in scores]
    rng = np.random.default_rng(seed)
    curves = np.array([score_distribution(_resample(scores, rng), taus) for _ in range(reps)])
    tail = 100.0 * (1.0 - level) / 2.0
    low, high = np.percentile(curves, [tail, 100.0 - tail], axis=0)
    return score_distribution(scores, taus), low, high


def min_max_normalise(
    scores: dict[str, Scores], higher_is_better: bool = True
) -> tuple[dict[str, list[np.ndarray]], list[tuple[float, float]]]:
    """Scores of every algorithm scaled per task to [0, 1] by the task's min and max over all algorithms.

    A lower-is-better metric is flipped (1 − scaled), so 1 is always the best run of the task. A task whose
    runs all score alike maps to 0.5. Returns the scaled scores and each task's (min, max).
    """
    names = list(scores)
    tasks = len(scores[names[0]])
    bounds = []
    out: dict[str, list[np.ndarray]] = {name: [] for name in names}
    for task in range(tasks):
        pooled = np.concatenate([np.asarray(scores[name][task], dtype=float) for name in names])
        low, high = float(np.min(pooled)), float(np.max(pooled))
        bounds.append((low, high))
        for name in names:
            values = np.asarray(scores[name][task], dtype=float)
            scaled = np.full_like(values, 0.5) if high == low else (values - low) / (high - low)
            out[name].append(scaled if higher_is_better else 1.0 - scaled)
    return out, bounds
