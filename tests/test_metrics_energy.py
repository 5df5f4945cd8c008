"""Energy, performance and coordination metrics against hand computations and scipy."""

from __future__ import annotations

import ast
import inspect

import numpy as np
import pytest
from scipy import stats as sps

from synbench.metrics import energy as en

# ------------------------------------------------------------------------------------ mechanical work


def test_mechanical_work_constant_force_and_velocity_by_hand():
    rollouts, steps, joints, dt = 2, 5, 3, 0.01
    force = np.full((rollouts, steps, joints), 4.0)  # N·m
    velocity = np.full((rollouts, steps, joints), 2.5)  # rad/s
    work = en.mechanical_work(force, velocity, dt)
    assert work.shape == (rollouts,)
    np.testing.assert_allclose(work, [4.0 * 2.5 * 0.01 * 5 * 3] * 2)  # = 1.5 J


def test_mechanical_work_takes_abs_of_negative_power():
    force = np.full((1, 4, 2), 3.0)
    velocity = np.full((1, 4, 2), -2.0)
    velocity[0, 0, 0] = 2.0  # mixed signs: every |τ·q̇| is 6
    np.testing.assert_allclose(en.mechanical_work(force, velocity, 0.5), [6.0 * 0.5 * 8])
    # per rollout, not pooled
    force2 = np.stack([np.ones((3, 1)), 2 * np.ones((3, 1))])
    np.testing.assert_allclose(en.mechanical_work(force2, -force2, 1.0), [3.0, 12.0])


def test_work_from_steps_sums_per_rollout():
    w = np.array([[0.1, 0.2, 0.3], [1.0, 0.0, 2.0]])
    np.testing.assert_allclose(en.work_from_steps(w), [0.6, 3.0])


@pytest.mark.parametrize(
    ("force", "velocity", "dt", "match"),
    [
        (
            np.ones((3, 4)),
            np.ones((3, 4)),
            0.1,
            r"force must have shape \(rollouts, steps, joints\), got \(3, 4\)",
        ),
        (np.ones((1, 3, 4)), np.ones((1, 3, 5)), 0.1, r"force and velocity must have the same shape"),
        (np.ones((1, 3, 4)), np.full((1, 3, 4), np.nan), 0.1, r"velocity must be finite"),
        (np.ones((1, 3, 4)), np.full((1, 3, 4), np.inf), 0.1, r"velocity must be finite"),
        (np.ones((1, 3, 4)), np.ones((1, 3, 4)), 0.0, r"dt must be a positive"),
        (np.ones((1, 3, 4)), np.ones((1, 3, 4)), float("nan"), r"dt must be a positive"),
        (np.ones((1, 0, 4)), np.ones((1, 0, 4)), 0.1, r"force must have shape .* no empty axis"),
    ],
)
def test_mechanical_work_rejects_bad_input(force, velocity, dt, match):
    with pytest.raises(ValueError, match=match):
        en.mechanical_work(force, velocity, dt)


def test_work_from_steps_rejects_bad_input():
    with pytest.raises(ValueError, match=r"work_per_step must have shape \(rollouts, steps\), got \(3,\)"):
        en.work_from_steps(np.ones(3))
    with pytest.raises(ValueError, match=r"work_per_step must be finite"):
        en.work_from_steps(np.array([[1.0, np.nan]]))
    with pytest.raises(ValueError, match=r"work_per_step .* must be non-negative"):
        en.work_from_steps(np.array([[1.0, -0.5]]))


# ------------------------------------------------------------------------------------ reference energy


def test_energy_ref_by_hand():
    actions = np.array([[[0.5, -1.0], [-0.2, 0.4]]])  # (1, 2, 2)
    qpos = np.array([[[0.0, 0.0], [0.1, -0.3], [0.4, -0.1]]])  # (1, 3, 2)
    # step 0: |0.5|·0.1 + |-1|·0.3 = 0.35; step 1: 0.2·0.3 + 0.4·0.2 = 0.14
    np.testing.assert_allclose(en.energy_ref(actions, qpos), [0.49])


def test_energy_ref_uses_the_step_after_each_action():
    # an action applied while nothing moves before it, but the joint moves after it
    actions = np.array([[[1.0], [0.0]]])
    qpos = np.array([[[0.0], [2.0], [5.0]]])  # Δq = [2, 3]
    np.testing.assert_allclose(en.energy_ref(actions, qpos), [2.0])


def test_energy_ref_squat_by_hand():
    qpos = np.array([[[0.0, 1.0], [0.1, 0.8], [0.4, 0.8]], [[0.0, 0.0], [0.0, 0.0], [1.0, 2.0]]])
    # rollout 0: 0.01 + 0.04 + 0.09 + 0 = 0.14; rollout 1: 1 + 4 = 5
    np.testing.assert_allclose(en.energy_ref_squat(qpos), [0.14, 5.0])


def test_energy_index_by_hand():
    actions = np.array([[[0.5, -1.0], [0.0, 0.2]], [[1.0, 1.0], [1.0, 1.0]]])
    np.testing.assert_allclose(en.energy_index(actions), [0.25 + 1.0 + 0.04, 4.0])


def test_energy_ref_rejects_bad_input():
    a = np.zeros((2, 5, 3))
    with pytest.raises(
        ValueError, match=r"qpos must have shape \(rollouts, steps \+ 1, joints\) = \(2, 6, 3\)"
    ):
        en.energy_ref(a, np.zeros((2, 5, 3)))
    with pytest.raises(
        ValueError, match=r"actions must have shape \(rollouts, steps, joints\), got \(5, 3\)"
    ):
        en.energy_ref(np.zeros((5, 3)), np.zeros((6, 3)))
    with pytest.raises(ValueError, match=r"qpos must be finite"):
        q = np.zeros((2, 6, 3))
        q[1, 2, 0] = np.nan
        en.energy_ref(a, q)
    with pytest.raises(ValueError, match=r"qpos must have shape .* at least 2 samples"):
        en.energy_ref_squat(np.zeros((2, 1, 3)))
    with pytest.raises(
        ValueError, match=r"qpos must have shape \(rollouts, steps \+ 1, joints\), got \(4,\)"
    ):
        en.energy_ref_squat(np.zeros(4))
    with pytest.raises(
        ValueError, match=r"actions must have shape \(rollouts, steps, joints\), got \(2, 2\)"
    ):
        en.energy_index(np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"actions must be finite"):
        en.energy_index(np.full((1, 1, 1), np.inf))


# ---------------------------------------------------------------------------------------- performance


def test_distance_constant_speed():
    vx = np.array([[2.0] * 100, [-1.0] * 100])
    np.testing.assert_allclose(en.distance(vx, 0.05), [10.0, -5.0])


def test_distance_rejects_bad_input():
    with pytest.raises(ValueError, match=r"vx must have shape \(rollouts, steps\), got \(2, 3, 1\)"):
        en.distance(np.ones((2, 3, 1)), 0.05)
    with pytest.raises(ValueError, match=r"vx must be finite"):
        en.distance(np.array([[1.0, np.nan]]), 0.05)
    with pytest.raises(ValueError, match=r"dt must be a positive"):
        en.distance(np.ones((2, 3)), -0.05)
    with pytest.raises(ValueError, match=r"dt must be a positive"):
        en.distance(np.ones((2, 3)), np.array([0.05, 0.05]))


def test_rms_error_constant_vector_is_its_norm():
    e = np.tile(np.array([3.0, 4.0, 0.0]), (2, 7, 1))
    np.testing.assert_allclose(en.rms_error(e), [5.0, 5.0])


def test_rms_error_is_root_mean_square_not_mean_norm():
    e = np.zeros((1, 2, 2))
    e[0, 0] = [3.0, 4.0]  # norms 5 and 0: RMS = sqrt(25 / 2), mean norm would be 2.5
    np.testing.assert_allclose(en.rms_error(e), [np.sqrt(12.5)])


def test_rms_error_rejects_bad_input():
    with pytest.raises(
        ValueError, match=r"error_vectors must have shape \(rollouts, steps, dims\), got \(7, 3\)"
    ):
        en.rms_error(np.ones((7, 3)))
    with pytest.raises(ValueError, match=r"error_vectors must be finite"):
        en.rms_error(np.full((1, 2, 3), np.nan))


def test_performance_energy_elementwise_and_broadcast():
    assert en.performance_energy(10.0, 4.0) == pytest.approx(2.5)
    assert isinstance(en.performance_energy(10.0, 4.0), float)
    np.testing.assert_allclose(en.performance_energy([10.0, -3.0], [4.0, 2.0]), [2.5, -1.5])
    np.testing.assert_allclose(en.performance_energy([10.0, 6.0], 2.0), [5.0, 3.0])


def test_performance_energy_rejects_bad_input():
    with pytest.raises(ValueError, match=r"energy must be > 0"):
        en.performance_energy(1.0, 0.0)
    with pytest.raises(ValueError, match=r"energy must be > 0"):
        en.performance_energy([1.0, 2.0], [1.0, -1.0])
    with pytest.raises(ValueError, match=r"performance must be finite"):
        en.performance_energy(np.nan, 1.0)
    with pytest.raises(ValueError, match=r"performance and energy must have broadcastable shapes"):
        en.performance_energy([1.0, 2.0], [1.0, 2.0, 3.0])


def test_ee_index_thesis_table_2_1():
    assert en.ee_index(0.0406, 10.89) == pytest.approx(2.262, rel=1e-3)
    np.testing.assert_allclose(en.ee_index([0.1, 0.5], [2.0, 4.0]), [5.0, 0.5])


def test_ee_index_rejects_bad_input():
    with pytest.raises(ValueError, match=r"rms must be > 0"):
        en.ee_index(0.0, 1.0)
    with pytest.raises(ValueError, match=r"energy must be > 0"):
        en.ee_index(0.1, -1.0)
    with pytest.raises(ValueError, match=r"energy must be finite"):
        en.ee_index(0.1, np.inf)
    with pytest.raises(ValueError, match=r"rms and energy must have broadcastable shapes"):
        en.ee_index([0.1, 0.2], [1.0, 2.0, 3.0])


# --------------------------------------------------------------------------------------- coordination


def test_joint_correlation_linear_relations():
    q1 = np.sin(np.linspace(0, 6, 50))
    assert en.joint_correlation(q1, 2 * q1 + 1) == pytest.approx(1.0)
    assert en.joint_correlation(q1, -q1) == pytest.approx(-1.0)
    assert isinstance(en.joint_correlation(q1, q1), float)


def test_joint_correlation_matches_scipy_pearsonr():
    rng = np.random.default_rng(7)
    q1 = rng.normal(size=(4, 200))
    q2 = 0.3 * q1 + rng.normal(size=(4, 200))
    r = en.joint_correlation(q1, q2)
    assert r.shape == (4,)
    expected = [sps.pearsonr(q1[i], q2[i]).statistic for i in range(4)]
    np.testing.assert_allclose(r, expected, rtol=1e-12)
    assert en.joint_correlation(q1[2], q2[2]) == pytest.approx(expected[2], rel=1e-12)
    assert not np.allclose(r, r[0])  # per rollout, not pooled


def test_gait_phase_gallop_and_trot():
    left = np.cos(np.linspace(0, 10, 80))
    assert en.gait_phase(left, left) == pytest.approx(1.0)  # gallop: right = left
    assert en.gait_phase(left, -left) == pytest.approx(-1.0)  # trot: right = -left
    np.testing.assert_allclose(en.gait_phase(np.stack([left, left]), np.stack([left, -left])), [1.0, -1.0])


def test_correlation_rejects_bad_input():
    x = np.arange(10.0)
    with pytest.raises(ValueError, match=r"q2 is constant.*undefined for a constant signal"):
        en.joint_correlation(x, np.full(10, 0.1))
    with pytest.raises(ValueError, match=r"q1 is constant \(rollout\(s\) \[1\]\).*undefined"):
        en.joint_correlation(np.stack([x, np.ones(10)]), np.stack([x, x]))
    with pytest.raises(ValueError, match=r"q1 and q2 must have the same shape"):
        en.joint_correlation(x, np.arange(9.0))
    with pytest.raises(
        ValueError, match=r"q1 must have shape \(steps,\) or \(rollouts, steps\), got \(1, 2, 5\)"
    ):
        en.joint_correlation(np.ones((1, 2, 5)), np.ones((1, 2, 5)))
    with pytest.raises(ValueError, match=r"q1 and q2 need at least 2 steps"):
        en.joint_correlation([1.0], [2.0])
    with pytest.raises(ValueError, match=r"q1 must be finite"):
        en.joint_correlation(np.r_[x[:-1], np.nan], x)
    with pytest.raises(ValueError, match=r"right is constant"):
        en.gait_phase(x, np.zeros(10))
    with pytest.raises(ValueError, match=r"left and right must have the same shape"):
        en.gait_phase(np.ones((2, 5)), np.ones((3, 5)))


# ---------------------------------------------------------------------------------------- module rules


def test_directions_cover_the_metrics_and_are_valid():
    assert set(en.DIRECTIONS.values()) <= {"higher", "lower"}
    expected = {
        "mechanical_work": "lower",
        "energy_ref": "lower",
        "energy_ref_squat": "lower",
        "energy_index": "lower",
        "distance": "higher",
        "rms_error": "lower",
        "performance_energy": "higher",
        "ee_index": "higher",
        "joint_correlation": "higher",
    }
    for name, direction in expected.items():
        assert en.DIRECTIONS[name] == direction
        doc = inspect.getdoc(getattr(en, name))
        assert f"{direction.capitalize()} is better" in doc


def _imports(module) -> set[str]:
    tree = ast.parse(inspect.getsource(module))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_energy_module_imports_only_numpy_and_stdlib():
    allowed = {"numpy", "scipy", "__future__", "math", "typing"}
    assert _imports(en) <= allowed
