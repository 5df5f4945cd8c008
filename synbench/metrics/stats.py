"""Statistics between algorithms, per metric, over seeds (docs/metrics.md §6, "Statistics").

- :func:`summary`: mean, sd (ddof 1), n and a percentile-bootstrap CI of the mean, drawn only from the
  :class:`numpy.random.Generator` passed in (never global randomness).
- :func:`compare`: Welch's t-test (default), Student's t-test, Mann-Whitney U or an exact permutation test
  of the difference of means (:mod:`synbench.metrics.exact`), with Hedges' g, the smallest p-value an exact
  test of these group sizes can give, and a small-sample warning when a group has n < 5 (the thesis used 5
  and 3 seeds per cell).
- :func:`holm`: Holm-Bonferroni adjusted p-values within one table.

Invalid input raises :class:`ValueError` naming the argument and the expected shape. This module imports
only numpy, scipy and the standard library.
"""

from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats as _sps

from synbench.metrics import exact

__all__ = [
    "DIRECTIONS",
    "TESTS",
    "Comparison",
    "SmallSampleWarning",
    "Summary",
    "compare",
    "exact_p_min",
    "holm",
    "summary",
]

TESTS: tuple[str, ...] = ("welch", "student", "mannwhitney", "permutation")
"""Names accepted by :func:`compare`'s ``test`` argument."""

DIRECTIONS: dict[str, str] = {}
"""Metric name → better direction. Empty: this module computes statistics over metrics, not metrics."""

SMALL_N = 5
"""Groups with fewer samples than this are flagged as small (``small_sample``)."""


class SmallSampleWarning(UserWarning):
    """Warned by :func:`compare` when a group has fewer than 5 samples, so a test has little power."""


@dataclass(frozen=True)
class Summary:
    """Summary of one metric over seeds.

    Attributes:
        mean: sample mean.
        sd: sample standard deviation with ddof 1 (nan when n == 1).
        n: number of samples.
        ci_low: lower end of the percentile-bootstrap CI of the mean (nan without an rng or when n == 1).
        ci_high: upper end of that CI (nan likewise).
        small_sample: True when n < 5.
    """

    mean: float
    sd: float
    n: int
    ci_low: float
    ci_high: float
    small_sample: bool


@dataclass(frozen=True)
class Comparison:
    """Result of comparing two groups (e.g. two algorithms' per-seed values of one metric).

    Attributes:
        test: the test used, one of :data:`TESTS`.
        statistic: t (a − b) for the t-tests; U of sample ``a`` for Mann-Whitney; x̄_a − x̄_b for the
            permutation test.
        p_value: two-sided p-value.
        hedges_g: Hedges' g of a − b (bias-corrected standardized mean difference).
        n_a: size of ``a``.
        n_b: size of ``b``.
        mean_a: mean of ``a``.
        mean_b: mean of ``b``.
        small_sample: True when either group has n < 5.
        warning: a sentence about the low power when ``small_sample``, else None.
        p_min_exact: the smallest two-sided p-value an exact permutation test of these group sizes can
            give, 2 / C(n_a + n_b, n_a) (3 vs 3: 0.1): what the design could show at best, whatever the
            test (a t-test's smaller p there rests on its normality assumption alone).
    """

    test: str
    statistic: float
    p_value: float
    hedges_g: float
    n_a: int
    n_b: int
    mean_a: float
    mean_b: float
    small_sample: bool
    warning: str | None
    p_min_exact: float = math.nan


def exact_p_min(n_a: int, n_b: int) -> float:
    """2 / C(n_a + n_b, n_a), capped at 1: the smallest two-sided p of an exact two-group permutation test."""
    return min(1.0, 2.0 / math.comb(int(n_a) + int(n_b), int(n_a)))


def _sample(x: Any, name: str, min_n: int) -> np.ndarray:
    """Convert ``x`` to a finite 1-D float64 array with at least ``min_n`` values, or raise ValueError."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape (n,), got {type(x).__name__}") from exc
    if arr.ndim != 1:
        raise ValueError(f"{name} must have shape (n,), got {arr.shape}")
    bad = int(np.count_nonzero(~np.isfinite(arr)))
    if bad:
        raise ValueError(f"{name} must be finite (shape (n,)), but has {bad} NaN/inf value(s)")
    if arr.size < min_n:
        raise ValueError(f"{name} must have shape (n,) with n >= {min_n}, got n = {arr.size}")
    return arr


def summary(
    values: Any,
    rng: np.random.Generator | None = None,
    confidence: float = 0.95,
    n_boot: int = 2000,
) -> Summary:
    """Mean, sd (ddof 1), n and a percentile-bootstrap CI of the mean of one metric over seeds.

    The bootstrap draws ``n_boot`` resamples with replacement, using only ``rng``, so the same seed gives
    the same CI. Without an rng the CI is not computed (nan): no global random state is ever used. With
    n == 1 the CI is also nan, as one value says nothing about the spread.

    Args:
        values: the metric over seeds, shape (n,), n >= 1, finite, in the metric's units.
        rng: the generator for the bootstrap, or None for no CI.
        confidence: CI level, in (0, 1).
        n_boot: number of bootstrap resamples, >= 1.

    Returns:
        A :class:`Summary` (in the units of ``values``; ``small_sample`` is True when n < 5).

    Raises:
        ValueError: if ``values`` is not 1-D, empty or has NaN/inf; ``confidence`` not in (0, 1);
            ``n_boot < 1``.
        TypeError: if ``rng`` is neither None nor a :class:`numpy.random.Generator`.
    """
    x = _sample(values, "values", 1)
    if not (isinstance(confidence, numbers.Real) and 0.0 < float(confidence) < 1.0):
        raise ValueError(f"confidence must be a number in (0, 1), got {confidence!r}")
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 1:
        raise ValueError(f"n_boot must be an integer >= 1, got {n_boot!r}")
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator or None, got {type(rng).__name__}")
    n = int(x.size)
    mean = float(x.mean())
    sd = float(x.std(ddof=1)) if n > 1 else math.nan
    ci_low = ci_high = math.nan
    if rng is not None and n > 1:
        idx = rng.integers(0, n, size=(int(n_boot), n))
        means = x[idx].mean(axis=1)
        alpha = 1.0 - float(confidence)
        ci_low, ci_high = (float(v) for v in np.quantile(means, [alpha / 2.0, 1.0 - alpha / 2.0]))
    return Summary(mean=mean, sd=sd, n=n, ci_low=ci_low, ci_high=ci_high, small_sample=n < SMALL_N)


def _hedges_g(a: np.ndarray, b: np.ndarray) -> float:
    """Hedges' g of a − b: Cohen's d with the pooled sd (ddof 1) × J = 1 − 3 / (4(n_a + n_b) − 9)."""
    n_a, n_b = a.size, b.size
    diff = float(a.mean() - b.mean())
    pooled_var = ((n_a - 1) * a.var(ddof=1) + (n_b - 1) * b.var(ddof=1)) / (n_a + n_b - 2)
    j = 1.0 - 3.0 / (4.0 * (n_a + n_b) - 9.0)
    if pooled_var == 0.0:
        return 0.0 if diff == 0.0 else math.copysign(math.inf, diff)
    return diff / math.sqrt(pooled_var) * j


def compare(a: Any, b: Any, test: str = "welch") -> Comparison:
    """Compare two groups of one metric (e.g. per-seed values of two algorithms), two-sided.

    ``welch`` is :func:`scipy.stats.ttest_ind` with ``equal_var=False``, ``student`` with
    ``equal_var=True``, ``mannwhitney`` is :func:`scipy.stats.mannwhitneyu` with
    ``alternative="two-sided"`` (scipy's default method), ``permutation`` is
    :func:`synbench.metrics.exact.two_sample` (the difference of means over every split of the pooled
    values into groups of these sizes; its statistic is x̄_a − x̄_b). The effect size is Hedges' g of a − b:
    Cohen's d with the pooled sd (ddof 1) times J = 1 − 3 / (4(n_a + n_b) − 9); a positive g means a > b.
    Neither direction is "better" here: read it with the metric's own direction.

    Degenerate t-tests (both groups constant, where scipy gives nan): equal constants give
    ``statistic = 0`` and ``p_value = 1.0``, and ``hedges_g = 0``; different constants give
    ``statistic = ±inf``, ``p_value = 0.0`` and ``hedges_g = ±inf``. Mann-Whitney needs no special case:
    for equal constants scipy gives U = n_a·n_b / 2 (the value of no difference) and p = 1.0.

    When either group has n < 5, ``small_sample`` is True, ``warning`` says the test has little power, and
    a :class:`SmallSampleWarning` is emitted.

    Args:
        a: first group, shape (n_a,), n_a >= 2, finite.
        b: second group, shape (n_b,), n_b >= 2, finite, same units as ``a``.
        test: one of :data:`TESTS`.

    Returns:
        A :class:`Comparison`; a lower ``p_value`` is stronger evidence of a difference.

    Raises:
        ValueError: if ``test`` is unknown, or a group is not 1-D, has n < 2, or has NaN/inf.
    """
    if test not in TESTS:
        raise ValueError(f"test must be one of {', '.join(TESTS)}, got {test!r}")
    x = _sample(a, "a", 2)
    y = _sample(b, "b", 2)
    n_a, n_b = int(x.size), int(y.size)
    mean_a, mean_b = float(x.mean()), float(y.mean())

    if test == "mannwhitney":
        res = _sps.mannwhitneyu(x, y, alternative="two-sided")
        statistic, p_value = float(res.statistic), float(res.pvalue)
    elif test == "permutation":
        permuted = exact.two_sample(x, y)
        statistic, p_value = permuted.statistic, permuted.p
    elif np.all(x == x[0]) and np.all(y == y[0]):
        diff = mean_a - mean_b
        statistic = 0.0 if diff == 0.0 else math.copysign(math.inf, diff)
        p_value = 1.0 if diff == 0.0 else 0.0
    else:
        res = _sps.ttest_ind(x, y, equal_var=(test == "student"))
        statistic, p_value = float(res.statistic), float(res.pvalue)

    small = n_a < SMALL_N or n_b < SMALL_N
    message = None
    if small:
        message = (
            f"The {test} test has little power with n < {SMALL_N} per group (n_a = {n_a}, n_b = {n_b}): "
            f"a large p-value is not evidence of no difference."
        )
        warnings.warn(message, SmallSampleWarning, stacklevel=2)
    return Comparison(
        test=test,
        statistic=statistic,
        p_value=p_value,
        hedges_g=_hedges_g(x, y),
        n_a=n_a,
        n_b=n_b,
        mean_a=mean_a,
        mean_b=mean_b,
        small_sample=small,
        warning=message,
        p_min_exact=exact_p_min(n_a, n_b),
    )


def holm(p_values: Any) -> np.ndarray:
    """Holm-Bonferroni adjusted p-values (step-down, monotone, capped at 1), in the order given.

    With the m non-NaN p-values sorted ascending, p_(1) <= ... <= p_(m), the adjusted value of p_(i) is
    min(1, max_{k <= i} (m − k + 1) · p_(k)). NaN entries (a comparison that could not be made) stay NaN
    and do not count in the family size m. Reject where the adjusted value is below the level; lower is
    stronger evidence.

    Args:
        p_values: shape (n,), each in [0, 1] or NaN; n may be 0.

    Returns:
        Adjusted p-values, float64, shape (n,).

    Raises:
        ValueError: if ``p_values`` is not 1-D, or has inf or a value outside [0, 1].
    """
    try:
        p = np.asarray(p_values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"p_values must be a numeric array of shape (n,), got {type(p_values).__name__}"
        ) from exc
    if p.ndim != 1:
        raise ValueError(f"p_values must have shape (n,), got {p.shape}")
    valid = ~np.isnan(p)
    pv = p[valid]
    if np.any(~np.isfinite(pv)) or np.any((pv < 0.0) | (pv > 1.0)):
        raise ValueError(f"p_values (shape (n,)) must each be in [0, 1] or NaN, got {p.tolist()}")
    out = np.full(p.shape, np.nan)
    m = pv.size
    if m:
        order = np.argsort(pv, kind="stable")
        scaled = (m - np.arange(m)) * pv[order]
        adjusted = np.minimum(np.maximum.accumulate(scaled), 1.0)
        result = np.empty(m)
        result[order] = adjusted
        out[valid] = result
    return out
