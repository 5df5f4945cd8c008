"""Synergy metrics against closed forms, scikit-learn and SciPy."""

import numpy as np
import pytest
from scipy import integrate
from sklearn.decomposition import PCA

from synbench.metrics import synergy


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


# ------------------------------------------------------------------------------------------ r2_curve
@pytest.mark.parametrize("variant", ["reference", "vaf", "ral"])
def test_rank_one_data_is_fully_explained_by_one_component(variant, rng):
    scores = rng.normal(size=(10, 1))
    pattern = rng.normal(size=(1, 30))
    X = scores @ pattern + (0.0 if variant == "reference" else 5.0)  # vaf/ral centre columns away
    r2 = synergy.r2_curve(X, 9, variant)
    assert r2.shape == (9,)
    np.testing.assert_allclose(r2, 1.0, atol=1e-12)


def test_vaf_curve_equals_sklearn_pca_cumulative_explained_variance(rng):
    X = rng.normal(size=(10, 40)) @ rng.normal(size=(40, 40))
    expected = np.cumsum(PCA(n_components=9).fit(X).explained_variance_ratio_)
    np.testing.assert_allclose(synergy.r2_curve(X, 9, "vaf"), expected, rtol=1e-10)


def test_reference_curve_is_one_minus_sqrt_of_unexplained_uncentred_variance(rng):
    X = rng.normal(size=(10, 60)) + 0.3
    s = np.linalg.svd(X, compute_uv=False)
    vaf_uncentred = np.cumsum(s**2)[:9] / np.sum(s**2)
    np.testing.assert_allclose(synergy.r2_curve(X, 9), 1 - np.sqrt(1 - vaf_uncentred), rtol=1e-12)


def test_ral_curve_is_centred_pca_with_the_unsquared_ratio(rng):
    X = rng.normal(size=(10, 40)) + 2.0
    vaf = np.cumsum(PCA(n_components=9).fit(X).explained_variance_ratio_)
    np.testing.assert_allclose(synergy.r2_curve(X, 9, "ral"), 1 - np.sqrt(1 - np.clip(vaf, 0, 1)), atol=1e-12)


def test_reference_curve_equals_the_explicit_frobenius_ratio_of_the_thesis_code(rng):
    X = rng.normal(size=(10, 25))
    _, _, vt = np.linalg.svd(X, full_matrices=False)
    for k, value in enumerate(synergy.r2_curve(X, 9), start=1):
        w = vt[:k].T
        residual = np.linalg.norm(X - X @ w @ w.T)
        assert value == pytest.approx(1 - residual / np.linalg.norm(X), rel=1e-10)


def test_r2_curve_rejects_bad_input(rng):
    with pytest.raises(ValueError, match="X must have shape"):
        synergy.r2_curve(np.ones(5), 1)
    with pytest.raises(ValueError, match="n_components must be between 1 and"):
        synergy.r2_curve(rng.normal(size=(4, 10)), 5)
    with pytest.raises(ValueError, match="variant must be one of"):
        synergy.r2_curve(rng.normal(size=(4, 10)), 2, "squared")
    bad = rng.normal(size=(4, 10))
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="X contains NaN"):
        synergy.r2_curve(bad, 2)
    with pytest.raises(ValueError, match="zero total variance"):
        synergy.r2_curve(np.zeros((4, 10)), 2)


# -------------------------------------------------------------------------------------- surface_area
@pytest.mark.parametrize("n", [3, 5, 9, 11])
def test_simpson_equals_scipy_for_an_odd_number_of_points(n, rng):
    y = rng.uniform(size=n)
    assert synergy.surface_area(y) == pytest.approx(integrate.simpson(y, x=np.arange(1, n + 1)), rel=1e-12)


def test_simpson_even_points_uses_scipy_1_4_even_avg():
    y = np.array([0.2, 0.5, 0.7, 0.8])
    a, b, c, d = y
    first = (a + 4 * b + c) / 3 + (c + d) / 2
    last = (a + b) / 2 + (b + 4 * c + d) / 3
    assert synergy.surface_area(y) == pytest.approx((first + last) / 2, rel=1e-14)
    # a case worked out on paper: y = k²  on k = 1..4 -> (21 + 21.5 + 21.5 + 21)/... see below
    squares = np.array([1.0, 4.0, 9.0, 16.0])
    # first: Simpson on 1,4,9 = (1+16+9)/3 = 26/3, + trapezoid (9+16)/2 = 12.5 -> 21.1666...
    # last: trapezoid (1+4)/2 = 2.5, + Simpson on 4,9,16 = (4+36+16)/3 = 56/3 -> 21.1666...
    assert synergy.surface_area(squares) == pytest.approx(26 / 3 + 12.5, rel=1e-14)


def test_two_points_and_trapezoid_rule():
    assert synergy.surface_area(np.array([0.5, 1.0])) == pytest.approx(0.75)
    y = np.array([0.1, 0.4, 0.9, 1.0, 1.0])
    assert synergy.surface_area(y, "trapezoid") == pytest.approx(np.trapezoid(y))


def test_surface_area_of_a_perfect_curve_is_its_length_minus_one():
    assert synergy.surface_area(np.ones(9)) == pytest.approx(8.0)


def test_surface_area_rejects_bad_input():
    with pytest.raises(ValueError, match="at least 2 points"):
        synergy.surface_area(np.array([1.0]))
    with pytest.raises(ValueError, match="rule must be one of"):
        synergy.surface_area(np.ones(3), "midpoint")
    with pytest.raises(ValueError, match="r2 contains NaN"):
        synergy.surface_area(np.array([0.1, np.nan, 1.0]))


# ------------------------------------------------------------------------------------------- windows
def test_distance_window_on_constant_speed():
    # 2 m/s at dt 0.05 s covers 0.1 m per step; 25 m need exactly 250 steps.
    vx = np.full(1000, 2.0)
    assert synergy.distance_window(vx, 0.05, 200, 25.0) == (200, 250)
    # 3 m/s: 0.15 m per step -> 25 / 0.15 = 166.7 -> 167 steps.
    assert synergy.distance_window(np.full(1000, 3.0), 0.05, 200, 25.0) == (200, 167)


def test_distance_window_is_not_lengthened_by_rounding():
    # 0.1 m per step sums to 4.999999999999998 after 50 steps in floating point
    assert synergy.distance_window(np.full(300, 2.0), 0.05, 20, 5.0) == (20, 50)


def test_distance_window_is_capped_for_a_slow_policy():
    assert synergy.distance_window(np.full(1000, 0.01), 0.05, 200, 25.0) == (200, 799)


def test_distance_window_rejects_bad_input():
    with pytest.raises(ValueError, match="start must be between"):
        synergy.distance_window(np.ones(100), 0.05, 99, 1.0)
    with pytest.raises(ValueError, match="dt must be a positive"):
        synergy.distance_window(np.ones(100), 0.0, 10, 1.0)
    with pytest.raises(ValueError, match="distance must be a positive"):
        synergy.distance_window(np.ones(100), 0.05, 10, -1.0)
    with pytest.raises(ValueError, match="vx must have shape"):
        synergy.distance_window(np.ones((2, 100)), 0.05, 10, 1.0)


def test_fixed_window_longer_than_the_rollout_is_refused():
    assert synergy.fixed_window(1000, 300, 400) == (300, 400)
    with pytest.raises(ValueError, match="must lie inside a rollout of 500 steps"):
        synergy.fixed_window(500, 300, 400)


# ------------------------------------------------------------------------------------------ matrices
def test_spatiotemporal_matrix_is_joint_major_and_temporally_centred():
    actions = np.arange(2 * 6 * 3, dtype=float).reshape(2, 6, 3)
    X = synergy.spatiotemporal_matrix(actions, start=1, length=4, align="none")
    assert X.shape == (2, 12)
    window = actions[:, 1:5, :]
    expected_row0 = np.concatenate([window[0, :, j] - window[0, :, j].mean() for j in range(3)])
    np.testing.assert_allclose(X[0], expected_row0)
    np.testing.assert_allclose(X.reshape(2, 3, 4).mean(axis=2), 0.0, atol=1e-12)


def test_peak_alignment_shifts_each_rollout_to_joint_zero_maximum():
    t = np.arange(8)
    base = np.stack([np.sin(2 * np.pi * t / 8), np.cos(2 * np.pi * t / 8)], axis=1)
    shifted = np.roll(base, 3, axis=0)
    actions = np.stack([base, shifted])
    X = synergy.spatiotemporal_matrix(actions, 0, 8, align="peak")
    np.testing.assert_allclose(X[0], X[1], atol=1e-12)
    # the aligned rows begin at joint 0's peak
    assert np.argmax(X[0][:8]) == 0


def test_spatial_matrix_shape_and_centring(rng):
    actions = rng.normal(size=(3, 50, 4)) + 2.0
    X = synergy.spatial_matrix(actions, 10, 20, align="none")
    assert X.shape == (60, 4)
    np.testing.assert_allclose(X.mean(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(X[:20] + actions[:, 10:30].reshape(-1, 4).mean(axis=0), actions[0, 10:30])


def test_matrices_reject_bad_actions(rng):
    with pytest.raises(ValueError, match="at least 2 rollouts"):
        synergy.spatiotemporal_matrix(rng.normal(size=(1, 100, 3)), 0, 50)
    with pytest.raises(ValueError, match=r"actions must have shape \(rollouts, steps, joints\)"):
        synergy.spatiotemporal_matrix(rng.normal(size=(100, 3)), 0, 50)
    bad = rng.normal(size=(3, 100, 2))
    bad[0, 5, 1] = np.nan
    with pytest.raises(ValueError, match="actions contains NaN"):
        synergy.spatial_matrix(bad, 0, 50)
    with pytest.raises(ValueError, match="must lie inside a rollout of 100 steps"):
        synergy.spatiotemporal_matrix(rng.normal(size=(3, 100, 2)), 50, 60)


# ----------------------------------------------------------------------------------- synergy results
def test_coordinated_joints_score_higher_than_independent_noise(rng):
    t = np.arange(1000) * 0.05
    phase = rng.uniform(0, 0.2, size=(10, 1, 1))
    coordinated = np.sin(2 * np.pi * (t[None, :, None] / 0.5 + phase)) * np.array([1.0, 0.5, -0.8])
    noise = rng.normal(size=(10, 1000, 3))
    high = synergy.spatiotemporal_synergy(coordinated, 300, 400)
    low = synergy.spatiotemporal_synergy(noise, 300, 400)
    assert high.r2.shape == (9,)
    assert high.area > low.area
    assert 0 < low.area < high.area <= 8.0


def test_spatial_synergy_of_one_shared_pattern_has_unit_first_component(rng):
    drive = rng.normal(size=(5, 200, 1))
    weights = np.array([0.6, -0.8, 0.0])
    result = synergy.spatial_synergy(drive * weights, 0, 200, align="none")
    np.testing.assert_allclose(result.r2, 1.0, atol=1e-12)
    np.testing.assert_allclose(result.loadings, -weights, atol=1e-12)  # sign: largest magnitude positive
    assert result.area == pytest.approx(2.0)


# --------------------------------------------------------------------------------------------- run
def test_run_areas_on_a_hand_made_sequence():
    result = synergy.run_areas(np.array([7.8, 2.6, 3.0, 3.6, 3.2]))
    assert result.fsa == pytest.approx(3.2)
    assert result.dsa == pytest.approx(3.2 - 7.8)
    assert result.sea == pytest.approx(7.8 - 2.6)


def test_run_areas_with_one_checkpoint_reports_dsa_and_sea_as_not_applicable():
    result = synergy.run_areas(np.array([4.2]))
    assert (result.fsa, result.dsa, result.sea) == (4.2, None, None)
    with pytest.raises(ValueError, match="at least one checkpoint"):
        synergy.run_areas(np.array([]))


def test_rollout_spread_is_zero_for_identical_rollouts_and_scale_free():
    rng = np.random.default_rng(3)
    one = rng.normal(size=(1, 60, 3))
    identical = np.repeat(one, 5, axis=0)
    assert synergy.rollout_spread(identical, 10, 40, "none") == pytest.approx(0.0, abs=1e-12)
    independent = rng.normal(size=(5, 60, 3))
    spread = synergy.rollout_spread(independent, 10, 40, "none")
    assert 0.5 < spread < 1.5  # iid rows: the across-row std is about the overall rms
    assert synergy.rollout_spread(1000.0 * independent, 10, 40, "none") == pytest.approx(spread)
    assert np.isnan(synergy.rollout_spread(np.ones((4, 60, 3)), 10, 40, "none"))
