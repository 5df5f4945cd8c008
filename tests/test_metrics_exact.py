"""Exact permutation tests and family adjustment (synbench.metrics.exact), against brute force and scipy."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import stats as scipy_stats

from synbench.metrics import exact, stats

LEVELS_3X3 = np.repeat([0.25, 0.5, 1.0], 3)


def _abs_pearson(x, y, axis=-1):
    """|Pearson r| along ``axis``; on midranks, |Spearman ρ| (vectorised for scipy's permutation_test)."""
    x = x - x.mean(axis=axis, keepdims=True)
    y = y - y.mean(axis=axis, keepdims=True)
    return np.abs((x * y).sum(axis) / np.sqrt((x**2).sum(axis) * (y**2).sum(axis)))


def test_a_3x3_design_has_1680_arrangements_and_no_p_below_2_in_1680():
    best = exact.spearman_trend(LEVELS_3X3, np.arange(9.0))
    assert best.method == "exact" and best.arrangements == math.factorial(9) // 6**3 == 1680
    assert best.statistic == pytest.approx(math.sqrt(0.9))  # 0.949: ties in x cap |ρ| below 1
    assert best.p == best.p_min == pytest.approx(2 / 1680)
    # scipy's t-approximation prints a p the design cannot produce
    assert scipy_stats.spearmanr(LEVELS_3X3, np.arange(9.0)).pvalue < best.p_min / 10


def test_the_exact_p_is_about_twice_the_t_approximation_at_rho_079():
    """The review's case: ρ = 0.79 on 3 levels × 3 seeds gives exact p = 36/1680, scipy's t 0.011."""
    y = [4.55, 4.60, 4.50, 3.76, 3.90, 3.60, 3.71, 3.55, 3.85]  # a falling trend, one level overlapping
    test = exact.spearman_trend(LEVELS_3X3, y)
    approx = scipy_stats.spearmanr(LEVELS_3X3, y)
    assert test.statistic == pytest.approx(approx.statistic)
    assert test.statistic == pytest.approx(-0.7906, abs=1e-4)
    assert test.p == pytest.approx(0.0214, abs=1e-4) and approx.pvalue == pytest.approx(0.0112, abs=1e-4)


def test_the_exact_trend_p_equals_brute_force_over_every_ordering():
    x = np.repeat([1.0, 2.0, 3.0], [3, 3, 2])  # 8 cells
    y = np.array([0.3, 0.1, 0.5, 0.4, 0.9, 0.4, 1.2, 0.8])  # a tie in y too
    ours = exact.spearman_trend(x, y)
    rx, ry = scipy_stats.rankdata(x), scipy_stats.rankdata(y)  # ranks permute with their values
    orderings = np.array(list(itertools.permutations(range(8))))  # every one of the 8! = 40,320
    null = _abs_pearson(rx[orderings], ry[None, :])
    observed = _abs_pearson(rx, ry)
    brute_p = np.mean(null >= observed - 1e-12)
    assert ours.method == "exact" and ours.arrangements == math.factorial(8) // (6 * 6 * 2)
    assert ours.p == pytest.approx(brute_p, rel=1e-12)
    assert ours.statistic == pytest.approx(scipy_stats.spearmanr(x, y).statistic)


def test_a_large_design_falls_back_to_seeded_monte_carlo_with_its_resolution():
    x = np.repeat(np.arange(6.0), 3)  # 18! / (3!)^6 ≈ 1.4e11 arrangements
    y = np.random.default_rng(0).normal(size=18) + 0.3 * x
    first = exact.spearman_trend(x, y, resamples=2000, seed=3)
    again = exact.spearman_trend(x, y, resamples=2000, seed=3)
    assert first.method == "monte-carlo" and first.arrangements == 2000
    assert first == again
    assert first.p_min == pytest.approx(1 / 2001)
    assert first.p >= first.p_min
    assert first.p == pytest.approx(scipy_stats.spearmanr(x, y).pvalue, abs=0.03)


def test_a_trend_needs_three_pairs_two_levels_and_a_varying_metric():
    assert exact.spearman_trend([1, 2], [1.0, 2.0]) is None
    assert exact.spearman_trend([1, 1, 1], [1.0, 2.0, 3.0]) is None
    assert exact.spearman_trend([1, 2, 3], [2.0, 2.0, 2.0]) is None
    assert exact.spearman_trend([1, 2, 3, 4], [1.0, None, 3.0, float("nan")]) is None
    assert exact.spearman_trend([1, 2, 3], [3.0, 2.0, 1.0]).statistic == pytest.approx(-1.0)


def test_three_against_three_cannot_reach_p_below_one_tenth():
    test = exact.two_sample([1.0, 2.0, 3.0], [10.0, 11.0, 12.0])
    assert test.method == "exact" and test.arrangements == 20
    assert test.p == test.p_min == pytest.approx(0.1)
    assert stats.exact_p_min(3, 3) == pytest.approx(0.1)
    assert stats.exact_p_min(5, 5) == pytest.approx(2 / 252)
    # Welch's t-test on the same values: a p a hundred times smaller than the design allows
    assert stats.compare([1.0, 2.0, 3.0], [10.0, 11.0, 12.0]).p_value < 0.001


def test_the_two_sample_p_equals_scipys_exact_permutation_test():
    a = np.array([3.1, 2.4, 4.0, 3.3])
    b = np.array([2.0, 2.6, 1.9, 3.0, 2.2])
    ours = exact.two_sample(a, b)
    theirs = scipy_stats.permutation_test(
        (a, b),
        lambda u, v, axis: np.abs(np.mean(u, axis=axis) - np.mean(v, axis=axis)),
        permutation_type="independent",
        n_resamples=np.inf,
        alternative="greater",  # two-sided as |x̄_a − x̄_b| at least the observed one
        vectorized=True,
    )
    assert ours.statistic == pytest.approx(a.mean() - b.mean())
    assert ours.p == pytest.approx(theirs.pvalue, rel=1e-12)
    assert ours.arrangements == math.comb(9, 4)


def test_compare_offers_the_permutation_test_and_states_the_designs_floor():
    c = stats.compare([1.0, 2.0, 3.0], [10.0, 11.0, 12.0], test="permutation")
    assert c.test == "permutation" and c.p_value == pytest.approx(0.1)
    assert c.statistic == pytest.approx(-9.0)
    assert c.p_min_exact == pytest.approx(0.1)
    assert "permutation" in stats.TESTS


@pytest.mark.parametrize(
    "p", [[0.01, 0.04, 0.03, 0.2], [0.001, 0.5, 0.02, 0.02, 0.9, 0.04], [0.3], [1.0, 0.0, 0.5]]
)
def test_family_adjustments_equal_their_published_definitions(p):
    np.testing.assert_allclose(exact.adjust(p, "holm"), stats.holm(p))
    np.testing.assert_allclose(exact.adjust(p, "bh"), scipy_stats.false_discovery_control(p))


def test_nan_is_left_out_of_the_family():
    adjusted = exact.adjust([0.01, np.nan, 0.04], "holm")
    assert np.isnan(adjusted[1])
    np.testing.assert_allclose(adjusted[[0, 2]], [0.02, 0.04])
    with pytest.raises(ValueError, match="method must be one of holm, bh"):
        exact.adjust([0.1], "bonferroni")
    with pytest.raises(ValueError, match=r"in \[0, 1\]"):
        exact.adjust([1.5], "holm")


def test_arrangements_are_every_distinct_ordering_once():
    rows = exact.arrangements([0, 0, 1, 2, 2, 2])
    assert rows.shape == (60, 6)
    assert len({tuple(r) for r in rows}) == 60
    assert {tuple(r) for r in rows} == set(itertools.permutations([0, 0, 1, 2, 2, 2]))
    np.testing.assert_allclose(exact.midranks([3.0, 1.0, 3.0, 2.0]), [3.5, 1.0, 3.5, 2.0])
