"""Statistics: summary, compare and holm against scipy and hand computations."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math
import warnings

import numpy as np
import pytest
from scipy import stats as sps

from synbench.metrics import stats as st

# -------------------------------------------------------------------------------------------- summary


def test_summary_mean_sd_n():
    s = st.summary([1.0, 2.0, 3.0, 4.0, 10.0])
    assert s.mean == pytest.approx(4.0)
    assert s.sd == pytest.approx(math.sqrt(50.0 / 4.0))  # deviations -3,-2,-1,0,6 → 50, ddof 1
    assert s.n == 5
    assert s.small_sample is False
    assert math.isnan(s.ci_low) and math.isnan(s.ci_high)  # no rng, no CI


def test_summary_single_value_and_small_sample():
    s = st.summary([2.5], rng=np.random.default_rng(0))
    assert (s.mean, s.n, s.small_sample) == (2.5, 1, True)
    assert math.isnan(s.sd) and math.isnan(s.ci_low) and math.isnan(s.ci_high)
    assert st.summary([1.0, 2.0, 3.0, 4.0]).small_sample is True


def test_summary_bootstrap_ci_reproducible_and_seeded():
    values = np.array([3.1, 2.4, 5.0, 4.2, 3.3, 2.9, 4.8])
    a = st.summary(values, rng=np.random.default_rng(42))
    b = st.summary(values, rng=np.random.default_rng(42))
    c = st.summary(values, rng=np.random.default_rng(43))
    assert (a.ci_low, a.ci_high) == (b.ci_low, b.ci_high)
    assert a.ci_low < a.mean < a.ci_high
    assert (a.ci_low, a.ci_high) != (c.ci_low, c.ci_high)
    # inside the data range and narrower than it
    assert values.min() < a.ci_low and a.ci_high < values.max()
    # a wider confidence gives a wider interval (same seed, same resamples)
    w = st.summary(values, rng=np.random.default_rng(42), confidence=0.99)
    assert w.ci_low <= a.ci_low and w.ci_high >= a.ci_high


def test_summary_bootstrap_matches_a_hand_bootstrap():
    values = np.array([1.0, 4.0, 2.0, 8.0])
    s = st.summary(values, rng=np.random.default_rng(5), n_boot=500, confidence=0.9)
    idx = np.random.default_rng(5).integers(0, 4, size=(500, 4))
    lo, hi = np.quantile(values[idx].mean(axis=1), [0.05, 0.95])
    assert (s.ci_low, s.ci_high) == pytest.approx((lo, hi))


def test_summary_does_not_touch_global_randomness():
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    st.summary([1.0, 2.0, 3.0], rng=np.random.default_rng(0))
    assert np.array_equal(np.random.get_state()[1], before)


def test_summary_is_frozen():
    s = st.summary([1.0, 2.0])
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.mean = 3.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"values": [1.0, np.nan]}, r"values must be finite"),
        ({"values": [1.0, np.inf]}, r"values must be finite"),
        ({"values": [[1.0, 2.0]]}, r"values must have shape \(n,\), got \(1, 2\)"),
        ({"values": []}, r"values must have shape \(n,\) with n >= 1, got n = 0"),
        ({"values": [1.0, 2.0], "confidence": 1.0}, r"confidence must be a number in \(0, 1\)"),
        ({"values": [1.0, 2.0], "n_boot": 0}, r"n_boot must be an integer >= 1"),
    ],
)
def test_summary_rejects_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        st.summary(**kwargs)


def test_summary_rejects_a_non_generator_rng():
    with pytest.raises(TypeError, match=r"rng must be a numpy.random.Generator"):
        st.summary([1.0, 2.0], rng=42)  # type: ignore[arg-type]


# -------------------------------------------------------------------------------------------- compare


@pytest.fixture
def samples():
    rng = np.random.default_rng(2024)
    return rng.normal(1.0, 1.0, size=8), rng.normal(2.0, 2.5, size=11)


@pytest.mark.parametrize(("test", "equal_var"), [("welch", False), ("student", True)])
def test_compare_t_tests_match_scipy(samples, test, equal_var):
    a, b = samples
    c = st.compare(a, b, test=test)
    ref = sps.ttest_ind(a, b, equal_var=equal_var)
    assert c.statistic == pytest.approx(ref.statistic, rel=1e-12)
    assert c.p_value == pytest.approx(ref.pvalue, rel=1e-12)
    assert (c.test, c.n_a, c.n_b) == (test, 8, 11)
    assert c.mean_a == pytest.approx(a.mean()) and c.mean_b == pytest.approx(b.mean())
    assert c.small_sample is False and c.warning is None


def test_welch_and_student_differ_with_unequal_variances(samples):
    a, b = samples
    assert st.compare(a, b, "welch").p_value != pytest.approx(st.compare(a, b, "student").p_value, rel=1e-6)


def test_compare_mannwhitney_matches_scipy(samples):
    a, b = samples
    c = st.compare(a, b, test="mannwhitney")
    ref = sps.mannwhitneyu(a, b, alternative="two-sided")
    assert c.statistic == pytest.approx(ref.statistic)
    assert c.p_value == pytest.approx(ref.pvalue, rel=1e-12)


def test_compare_default_is_welch(samples):
    a, b = samples
    assert st.compare(a, b).test == "welch"
    assert st.compare(a, b).p_value == pytest.approx(sps.ttest_ind(a, b, equal_var=False).pvalue)


def test_hedges_g_by_hand():
    a = [1.0, 2.0, 3.0, 4.0, 5.0]  # mean 3, var 2.5
    b = [3.0, 5.0, 7.0, 9.0, 11.0]  # mean 7, var 10
    pooled_sd = math.sqrt((4 * 2.5 + 4 * 10.0) / 8)  # sqrt(6.25) = 2.5
    j = 1 - 3 / (4 * 10 - 9)  # 1 - 3/31
    g = st.compare(a, b).hedges_g
    assert g == pytest.approx((3.0 - 7.0) / pooled_sd * j)  # = -1.6 · 28/31 ≈ -1.4452
    assert g == pytest.approx(-1.4451612903, rel=1e-9)
    assert st.compare(b, a).hedges_g == pytest.approx(-g)


def test_small_sample_warning_for_n3():
    with pytest.warns(st.SmallSampleWarning, match=r"little power with n < 5"):
        c = st.compare([1.0, 2.0, 3.0], [2.0, 3.0, 5.0, 6.0, 7.0])
    assert c.small_sample is True
    assert c.warning is not None and "little power with n < 5" in c.warning
    assert issubclass(st.SmallSampleWarning, UserWarning)


def test_no_small_sample_warning_at_n5():
    with warnings.catch_warnings():
        warnings.simplefilter("error", st.SmallSampleWarning)
        c = st.compare([1.0, 2.0, 3.0, 4.0, 5.0], [2.0, 3.0, 4.0, 5.0, 9.0])
    assert c.small_sample is False


@pytest.mark.parametrize("test", ["welch", "student"])
def test_equal_constant_samples_give_p_one_not_nan(test):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # no scipy precision-loss warning either
        c = st.compare([2.0] * 5, [2.0] * 6, test=test)
    assert (c.statistic, c.p_value, c.hedges_g) == (0.0, 1.0, 0.0)


def test_equal_constant_samples_mannwhitney():
    c = st.compare([2.0] * 5, [2.0] * 6, test="mannwhitney")
    assert c.p_value == 1.0
    assert c.statistic == pytest.approx(5 * 6 / 2)


def test_different_constant_samples_t_test():
    c = st.compare([1.0] * 5, [3.0] * 5)
    assert c.statistic == -math.inf and c.p_value == 0.0 and c.hedges_g == -math.inf


@pytest.mark.parametrize(
    ("a", "b", "test", "match"),
    [
        ([1.0], [1.0, 2.0], "welch", r"a must have shape \(n,\) with n >= 2, got n = 1"),
        ([1.0, 2.0], [3.0], "mannwhitney", r"b must have shape \(n,\) with n >= 2, got n = 1"),
        ([1.0, np.nan], [1.0, 2.0], "welch", r"a must be finite"),
        ([1.0, 2.0], [[1.0, 2.0]], "welch", r"b must have shape \(n,\), got \(1, 2\)"),
        ([1.0, 2.0], [1.0, 2.0], "ttest", r"test must be one of welch, student, mannwhitney"),
    ],
)
def test_compare_rejects_bad_input(a, b, test, match):
    with pytest.raises(ValueError, match=match):
        st.compare(a, b, test=test)


def test_tests_constant():
    assert st.TESTS == ("welch", "student", "mannwhitney", "permutation")


# ----------------------------------------------------------------------------------------------- holm


def test_holm_by_hand():
    np.testing.assert_allclose(st.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
    # capped at 1, and monotone step-down
    np.testing.assert_allclose(st.holm([0.4, 0.9, 0.02]), [0.8, 0.9, 0.06])
    np.testing.assert_allclose(st.holm([0.6, 0.7]), [1.0, 1.0])
    np.testing.assert_allclose(st.holm([0.02]), [0.02])


def test_holm_with_nan_excluded_from_family():
    out = st.holm([0.01, np.nan, 0.04, 0.03])
    assert np.isnan(out[1])
    np.testing.assert_allclose(out[[0, 2, 3]], [0.03, 0.06, 0.06])
    assert np.isnan(st.holm([np.nan, np.nan])).all()
    assert st.holm([]).shape == (0,)


def test_holm_rejects_bad_input():
    with pytest.raises(ValueError, match=r"p_values must have shape \(n,\), got \(1, 2\)"):
        st.holm([[0.1, 0.2]])
    with pytest.raises(ValueError, match=r"p_values .* must each be in \[0, 1\] or NaN"):
        st.holm([0.1, 1.5])
    with pytest.raises(ValueError, match=r"p_values .* must each be in \[0, 1\] or NaN"):
        st.holm([0.1, np.inf])


# ---------------------------------------------------------------------------------------- module rules


@pytest.mark.parametrize("module", ["synbench.metrics.stats", "synbench.metrics.exact"])
def test_stats_modules_import_only_numpy_scipy_stdlib_and_their_package(module):
    """The statistics import numpy, scipy, the standard library and their own package's modules, no more."""
    import importlib

    tree = ast.parse(inspect.getsource(importlib.import_module(module)))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add("synbench.metrics" if node.module == "synbench.metrics" else node.module.split(".")[0])
    stdlib = {"__future__", "math", "numbers", "warnings", "dataclasses", "typing", "itertools"}
    assert names <= {"numpy", "scipy", "synbench.metrics", *stdlib}
    assert isinstance(st.DIRECTIONS, dict)
