"""Exact permutation tests for small designs, and the adjustment of a study's family of p-values.

A study of synbench's typical size (3 levels × 3 seeds, or 3 seeds per algorithm) is too small for the
large-sample approximations that :func:`scipy.stats.spearmanr` and the t-tests use: their p-values are
anti-conservative there, and they can print values that the design cannot produce. This module tests by
permutation instead (numpy only), and says what the smallest attainable p-value of the design is:

- :func:`spearman_trend`: Spearman's ρ (midranks for ties) of y on x, its two-sided p-value over every
  distinct arrangement of x against y when there are at most :data:`MAX_EXACT` of them (3 levels × 3 seeds:
  9! / (3!·3!·3!) = 1,680; all 9! orderings give the same p, each arrangement repeated 3!·3!·3! times),
  otherwise over ``resamples`` seeded random permutations (p = (1 + hits) / (1 + resamples), so its
  resolution is 1 / (1 + resamples));
- :func:`two_sample`: the difference of two groups' means, over every split of the pooled values into
  groups of the same sizes (3 vs 3: 20 splits, so no two-sided p below 0.1 exists), or seeded random splits;
- :func:`adjust`: Holm's step-down (family-wise error) or Benjamini–Hochberg's step-up (false discovery
  rate) adjustment of one family of p-values, NaN left out of the family.

Two-sided throughout: a permutation counts when its |statistic| is at least the observed one (within a
relative 1e-9, so that ties in floating point count as ties). ``p_min`` is the p-value of the most extreme
arrangement the design has: the fraction of arrangements reaching the largest |statistic|, so a result can
be read against what its design could show at best.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "ADJUSTMENTS",
    "MAX_EXACT",
    "RESAMPLES",
    "PermutationTest",
    "adjust",
    "arrangements",
    "midranks",
    "spearman_trend",
    "two_sample",
]

MAX_EXACT = 400_000
"""Largest number of distinct arrangements enumerated; above it the test draws random permutations."""

RESAMPLES = 100_000
"""Random permutations drawn when the design has more than :data:`MAX_EXACT` arrangements."""

ADJUSTMENTS: tuple[str, ...] = ("holm", "bh")
"""Names accepted by :func:`adjust`: Holm (family-wise error rate), Benjamini–Hochberg (false discovery)."""

_TIE = 1e-9


@dataclass(frozen=True)
class PermutationTest:
    """A two-sided permutation test.

    Attributes:
        statistic: the observed statistic (Spearman's ρ; or the difference of means a − b, in a's units).
        p: two-sided p-value, in (0, 1].
        n: the number of observations used (pairs, or n_a + n_b).
        method: ``"exact"`` (every distinct arrangement) or ``"monte-carlo"`` (seeded random permutations).
        arrangements: how many arrangements the p-value counts over (enumerated, or drawn).
        p_min: the smallest p-value this design can give (exact), or 1 / (1 + resamples) (Monte Carlo).
    """

    statistic: float
    p: float
    n: int
    method: str
    arrangements: int
    p_min: float

    def as_dict(self) -> dict[str, Any]:
        """The test as plain JSON values."""
        return {
            "statistic": self.statistic,
            "p": self.p,
            "n": self.n,
            "method": self.method,
            "arrangements": self.arrangements,
            "p_min": self.p_min,
        }


def midranks(values: Any) -> np.ndarray:
    """Ranks 1..n of ``values`` (shape (n,)), tied values sharing the mean of their ranks; float64."""
    x = np.asarray(values, dtype=np.float64)
    order = np.argsort(x, kind="stable")
    ranks = np.empty(x.size)
    ranks[order] = np.arange(1, x.size + 1)
    for value in np.unique(x):
        tied = x == value
        ranks[tied] = ranks[tied].mean()
    return ranks


def arrangements(groups: Any) -> np.ndarray:
    """Every distinct arrangement of a multiset, as rows: (M, n) int, M = n! / Π (count of each value)!.

    Args:
        groups: shape (n,), integer labels (e.g. the level index of each observation).
    """
    labels = np.asarray(groups)
    values, counts = np.unique(labels, return_counts=True)
    n = labels.size
    rows = np.full((1, n), -1, dtype=np.int64)
    for value, count in zip(values, counts, strict=True):
        free = np.nonzero(rows < 0)[1].reshape(rows.shape[0], -1)  # (M, f): each row's free positions
        combos = np.array(list(itertools.combinations(range(free.shape[1]), int(count))), dtype=np.int64)
        chosen = free[:, combos].reshape(-1, int(count))  # (M·C, count): positions that take ``value``
        rows = np.repeat(rows, combos.shape[0], axis=0)
        rows[np.arange(rows.shape[0])[:, None], chosen] = value
    return rows


def _count(n: int, counts: Any) -> int:
    """Return n! / Π c!, the number of distinct arrangements of a multiset with these counts."""
    total = math.factorial(n)
    for c in counts:
        total //= math.factorial(int(c))
    return total


def _two_sided(observed: float, null: np.ndarray) -> tuple[int, int]:
    """(arrangements at least as extreme as ``observed``, arrangements as extreme as the most extreme)."""
    scale = max(1.0, float(np.max(np.abs(null))))
    hits = int(np.count_nonzero(np.abs(null) >= abs(observed) - _TIE * scale))
    extreme = int(np.count_nonzero(np.abs(null) >= np.max(np.abs(null)) - _TIE * scale))
    return hits, extreme


def _generator(seed: int | np.random.Generator) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def _exact(observed: float, null: np.ndarray, n: int) -> PermutationTest:
    """The test over every arrangement: ``null`` (M,) holds each distinct arrangement's statistic once."""
    hits, extreme = _two_sided(observed, null)
    return PermutationTest(observed, hits / null.size, n, "exact", int(null.size), extreme / null.size)


def _monte_carlo(observed: float, null: np.ndarray, n: int) -> PermutationTest:
    """The test over random permutations ``null`` (resamples,): p = (1 + hits) / (1 + resamples)."""
    hits, _ = _two_sided(observed, null)
    draws = int(null.size)
    return PermutationTest(observed, (1 + hits) / (1 + draws), n, "monte-carlo", draws, 1 / (1 + draws))


def _finite_pairs(x: Any, y: Any) -> tuple[np.ndarray, np.ndarray]:
    xs = np.asarray(x, dtype=np.float64)
    ys = np.asarray([np.nan if v is None else v for v in y], dtype=np.float64)
    if xs.ndim != 1 or ys.shape != xs.shape:
        raise ValueError(f"x and y must both have shape (n,); got {xs.shape} and {ys.shape}")
    keep = np.isfinite(xs) & np.isfinite(ys)
    return xs[keep], ys[keep]


def spearman_trend(
    x: Any,
    y: Any,
    *,
    max_exact: int = MAX_EXACT,
    resamples: int = RESAMPLES,
    seed: int | np.random.Generator = 0,
) -> PermutationTest | None:
    """Spearman's ρ of y on x and its two-sided permutation p-value (see the module docstring).

    Args:
        x: the swept parameter of each observation, (n,) (ties allowed: the levels).
        y: the metric of each observation, (n,); ``None`` or non-finite entries are left out with their x.
        max_exact: enumerate when the distinct arrangements of x number at most this.
        resamples: random permutations otherwise.
        seed: seed (or Generator) of the random permutations; unused when exact.

    Returns:
        The test (``statistic`` = ρ), or ``None`` with fewer than 3 pairs, fewer than 2 distinct x or a
        constant y (ρ undefined).
    """
    xs, ys = _finite_pairs(x, y)
    if xs.size < 3 or np.unique(xs).size < 2 or np.unique(ys).size < 2:
        return None
    rx, ry = midranks(xs), midranks(ys)
    cx, cy = rx - rx.mean(), ry - ry.mean()
    norm = math.sqrt(float(cx @ cx) * float(cy @ cy))
    rho = float(cx @ cy) / norm
    _, level, counts = np.unique(xs, return_inverse=True, return_counts=True)
    total = _count(xs.size, counts)
    if total <= max_exact:
        levels = np.unique(cx[np.argsort(level, kind="stable")])  # centred rank of each level, ascending
        return _exact(rho, levels[arrangements(level)] @ cy / norm, int(xs.size))
    shuffled = _generator(seed).permuted(np.tile(cx, (int(resamples), 1)), axis=1)
    return _monte_carlo(rho, shuffled @ cy / norm, int(xs.size))


def two_sample(
    a: Any,
    b: Any,
    *,
    max_exact: int = MAX_EXACT,
    resamples: int = RESAMPLES,
    seed: int | np.random.Generator = 0,
) -> PermutationTest:
    """The difference of means a − b and its two-sided permutation p-value over splits of the pooled values.

    Args:
        a: first group, (n_a,), n_a >= 1, finite.
        b: second group, (n_b,), n_b >= 1, finite, in the units of ``a``.
        max_exact: enumerate every split when C(n_a + n_b, n_a) is at most this.
        resamples: random splits otherwise.
        seed: seed (or Generator) of the random splits; unused when exact.

    Raises:
        ValueError: a group that is empty, not 1-D or not finite.
    """
    xa, xb = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    for name, group in (("a", xa), ("b", xb)):
        if group.ndim != 1 or group.size < 1 or not np.all(np.isfinite(group)):
            raise ValueError(f"{name} must be a finite array of shape (n,), n >= 1; got {group.tolist()}")
    pooled = np.concatenate([xa, xb])
    n_a, n = xa.size, pooled.size
    observed = float(xa.mean() - xb.mean())
    total = math.comb(n, n_a)
    if total <= max_exact:
        membership = arrangements(np.r_[np.zeros(n_a, int), np.ones(n - n_a, int)]) == 0  # (M, n): in a
        sums = membership @ pooled
        return _exact(observed, sums / n_a - (pooled.sum() - sums) / (n - n_a), int(n))
    shuffled = _generator(seed).permuted(np.tile(pooled, (int(resamples), 1)), axis=1)
    return _monte_carlo(observed, shuffled[:, :n_a].mean(axis=1) - shuffled[:, n_a:].mean(axis=1), int(n))


def adjust(p_values: Any, method: str = "holm") -> np.ndarray:
    """One family's adjusted p-values, in the order given; NaN entries stay NaN and are not counted.

    ``holm``: with the m p-values ascending, p_(i) ↦ min(1, max_{k <= i} (m − k + 1)·p_(k)) (controls the
    family-wise error rate under any dependence). ``bh``: p_(i) ↦ min(1, min_{k >= i} m·p_(k)/k) (controls
    the false discovery rate for independent or positively dependent tests).

    Args:
        p_values: shape (n,), each in [0, 1] or NaN.
        method: one of :data:`ADJUSTMENTS`.

    Raises:
        ValueError: an unknown method, or a p-value outside [0, 1].
    """
    if method not in ADJUSTMENTS:
        raise ValueError(f"method must be one of {', '.join(ADJUSTMENTS)}, got {method!r}")
    p = np.asarray(p_values, dtype=np.float64)
    if p.ndim != 1:
        raise ValueError(f"p_values must have shape (n,), got {p.shape}")
    valid = ~np.isnan(p)
    pv = p[valid]
    if np.any((pv < 0.0) | (pv > 1.0)):
        raise ValueError(f"p_values (shape (n,)) must each be in [0, 1] or NaN, got {p.tolist()}")
    out = np.full(p.shape, np.nan)
    m = pv.size
    if not m:
        return out
    order = np.argsort(pv, kind="stable")
    ranked = pv[order]
    if method == "holm":
        adjusted = np.maximum.accumulate((m - np.arange(m)) * ranked)
    else:
        adjusted = np.minimum.accumulate((m * ranked / np.arange(1, m + 1))[::-1])[::-1]
    result = np.empty(m)
    result[order] = np.minimum(adjusted, 1.0)
    out[valid] = result
    return out
