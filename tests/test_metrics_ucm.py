"""The UCM synergy index on hand-made planar 3-link arms: closed-form values, bounds, not-applicable cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.api import AgentInfo, EvaluationSettings, WindowSpec
from synbench.metrics import ucm
from synbench.rollout import RolloutBatch
from synbench.standard_metrics import UCMSynergyIndex, UCMSynergyIndexZ

LINKS = np.array([0.5, 0.4, 0.3])  # m
MEAN = np.array([0.3, 0.5, 0.4])  # rad: a configuration away from singularities


def jacobian(q: np.ndarray) -> np.ndarray:
    """∂(x, y)/∂q of a planar 3-link arm's tip, (2, 3).

    x = Σ l_i cos φ_i, y = Σ l_i sin φ_i with φ_i = q_1 + … + q_i.
    """
    phi = np.cumsum(q)
    jac = np.zeros((2, 3))
    for j in range(3):
        jac[0, j] = -np.sum(LINKS[j:] * np.sin(phi[j:]))
        jac[1, j] = np.sum(LINKS[j:] * np.cos(phi[j:]))
    return jac


def bases(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The null direction n (3,) and an orthonormal row-space basis o1, o2 of the Jacobian at q."""
    _, _, vt = np.linalg.svd(jacobian(q))
    return vt[2], vt[0], vt[1]


def window(deviations: np.ndarray, steps: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """R trials at MEAN + deviations[r], the same at every step; every trial records J(MEAN)."""
    qpos = np.repeat((MEAN + deviations)[:, None, :], steps, axis=1)  # (R, L, 3)
    jac = np.broadcast_to(jacobian(MEAN), (deviations.shape[0], steps, 2, 3)).copy()
    return qpos, jac


A = np.array([1.0, -1.0, 1.0, -1.0])  # zero mean
B = np.array([1.0, 1.0, -1.0, -1.0])  # zero mean, orthogonal to A


def test_all_variance_in_the_null_space_gives_the_maximum():
    n, _, _ = bases(MEAN)
    result = ucm.ucm_analysis(*window(0.01 * A[:, None] * n))
    assert (result.d_ucm, result.d_ort) == (1, 2)
    assert result.delta_v == pytest.approx(3.0, abs=1e-9)  # d / d_UCM
    assert ucm.delta_v_bounds(3, 1, 2) == (-1.5, 3.0)
    assert result.v_ort == pytest.approx(0.0, abs=1e-18)
    assert result.delta_v_z > 20  # the z-transform diverges at the bound


def test_all_variance_in_the_task_space_gives_the_minimum():
    _, o1, o2 = bases(MEAN)
    result = ucm.ucm_analysis(*window(0.01 * (A[:, None] * o1 + B[:, None] * o2)))
    assert result.delta_v == pytest.approx(-1.5, abs=1e-9)  # −d / d_ORT
    assert result.v_ucm == pytest.approx(0.0, abs=1e-18)
    assert result.delta_v_z < -20


def test_a_mixed_case_has_its_analytic_value():
    """V_UCM = 2·V_ORT in total: ΔV = (2v/1 − v/2) / (3v/3) = 1.5, ΔVz = ½ ln((1.5 + 1.5)/(3 − 1.5))."""
    n, o1, _ = bases(MEAN)
    deviations = 0.02 * (math.sqrt(2.0) * A[:, None] * n + B[:, None] * o1)
    result = ucm.ucm_analysis(*window(deviations))
    total = np.sum(deviations**2) / 3  # Σ_r ‖q_r − q̄‖² / (R − 1)
    assert result.v_ucm == pytest.approx(np.full(4, total * 2 / 3))
    assert result.v_ort == pytest.approx(np.full(4, total / 3))
    assert result.delta_v == pytest.approx(1.5, abs=1e-12)
    assert result.delta_v_z == pytest.approx(0.5 * math.log(2.0), abs=1e-12)
    assert result.steps_used == 4


def test_isotropic_scatter_gives_zero():
    rng = np.random.default_rng(0)
    deviations = rng.standard_normal((4000, 3)) * 0.01
    deviations -= deviations.mean(axis=0)
    result = ucm.ucm_analysis(*window(deviations, steps=1))
    assert result.delta_v == pytest.approx(0.0, abs=0.05)
    assert ucm.fisher_z(0.0, 1, 2) == pytest.approx(-0.5 * math.log(2.0))


def test_the_jacobian_is_taken_for_the_mean_configuration_from_the_trials_own():
    """Each trial records J at its own configuration; their mean is J(q̄) to second order, so null-space
    scatter still reads ΔV ≈ its maximum (a single trial's Jacobian would be off at first order)."""
    n, _, _ = bases(MEAN)
    spread = 0.01 * A[:, None] * n
    qpos = (MEAN + spread)[:, None, :]
    own = np.array([jacobian(q) for q in MEAN + spread])[:, None]
    result = ucm.ucm_analysis(qpos, own)
    assert result.delta_v == pytest.approx(3.0, abs=1e-3)
    assert np.abs(own[:, 0].mean(axis=0) - jacobian(MEAN)).max() < 1e-4  # second order in 0.01
    first_trial_only = ucm.ucm_analysis(qpos, np.broadcast_to(own[:1], own.shape))
    assert abs(first_trial_only.delta_v - 3.0) > abs(result.delta_v - 3.0)


def test_no_null_space_and_no_variance_are_not_applicable():
    rng = np.random.default_rng(1)
    q = rng.standard_normal((5, 3, 3))
    full_rank = np.broadcast_to(np.eye(3), (5, 3, 3, 3))  # 3 joints, a 3-D target
    assert ucm.ucm_analysis(q, full_rank) is None
    same = np.broadcast_to(MEAN, (5, 3, 3))
    assert ucm.ucm_analysis(same, np.broadcast_to(jacobian(MEAN), (5, 3, 2, 3))) is None
    with pytest.raises(ValueError, match="at least 2 trials"):
        ucm.ucm_analysis(q[:1], full_rank[:1])
    with pytest.raises(ValueError, match="same R, L and d"):
        ucm.ucm_analysis(q, full_rank[:, :2])


def test_a_singular_step_is_left_out():
    n, o1, _ = bases(MEAN)
    qpos, jac = window(0.02 * (math.sqrt(2.0) * A[:, None] * n + B[:, None] * o1), steps=3)
    jac[:, 1] = [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]  # rank 1 at step 1
    result = ucm.ucm_analysis(qpos, jac)
    assert result.steps_used == 2 and math.isnan(result.steps_delta_v[1])
    assert result.delta_v == pytest.approx(1.5, abs=1e-12)


def _batch(task_jacobian: np.ndarray | None, qpos: np.ndarray) -> RolloutBatch:
    rollouts, steps = qpos.shape[0], qpos.shape[1] - 1
    rng = np.random.default_rng(2)
    ctrl = rng.uniform(-1, 1, (rollouts, steps, 3))
    zeros = np.zeros((rollouts, steps))
    return RolloutBatch(
        action=ctrl,
        ctrl=ctrl,
        actuator_force=ctrl,
        actuator_velocity=ctrl,
        work=zeros,
        qpos=qpos,
        forward_velocity=zeros,
        reward=zeros,
        dt=0.02,
        task_error=np.zeros((rollouts, steps, 3)),
        task_jacobian=task_jacobian,
    )


def _context() -> tuple[AgentInfo, EvaluationSettings]:
    info = AgentInfo(
        name="planar3",
        params={},
        actuator_names=("a", "b", "c"),
        joint_names=("a", "b", "c"),
        dt=0.02,
        performance="tracking_rms",
        window=WindowSpec(kind="fixed", start=2, length=4),
    )
    settings = EvaluationSettings(
        rollouts=4,
        steps=8,
        components=3,
        variant="reference",
        rule="simpson",
        signal="ctrl",
        align="peak",
        window=info.window,
        static_distance=1.0,
        static_signal_std=0.01,
        exclude_flagged=False,
    )
    return info, settings


def test_the_metric_reads_the_window_pairing_step_t_with_the_state_after_it():
    """qpos[:, t + 1] pairs with task_jacobian[:, t]; outside the window [2, 6) the data are garbage."""
    n, o1, _ = bases(MEAN)
    deviations = 0.02 * (math.sqrt(2.0) * A[:, None] * n + B[:, None] * o1)
    rng = np.random.default_rng(3)
    qpos = rng.standard_normal((4, 9, 3))  # T = 8 steps: qpos has T + 1 states
    jac = rng.standard_normal((4, 8, 2, 3))
    qpos[:, 3:7] = (MEAN + deviations)[:, None, :]  # states after steps 2..5
    jac[:, 2:6] = jacobian(MEAN)
    info, settings = _context()
    batch = _batch(jac, qpos)
    assert UCMSynergyIndex().measure(CheckpointContext(batch, info, settings)) == pytest.approx(
        1.5, abs=1e-12
    )
    assert UCMSynergyIndexZ().measure(CheckpointContext(batch, info, settings)) == pytest.approx(
        0.5 * math.log(2.0), abs=1e-12
    )


def test_the_metric_is_not_applicable_without_a_task_jacobian():
    info, settings = _context()
    batch = _batch(None, np.random.default_rng(4).standard_normal((4, 9, 3)))
    assert UCMSynergyIndex().measure(CheckpointContext(batch, info, settings)) is None
    assert UCMSynergyIndexZ().measure(CheckpointContext(batch, info, settings)) is None


def test_the_z_form_is_not_applicable_at_a_bound():
    n, _, _ = bases(MEAN)
    qpos = np.random.default_rng(5).standard_normal((4, 9, 3))
    jac = np.broadcast_to(jacobian(MEAN), (4, 8, 2, 3)).copy()
    qpos[:, 3:7] = (MEAN + 0.01 * A[:, None] * n)[:, None, :]
    info, settings = _context()
    batch = _batch(jac, qpos)
    assert UCMSynergyIndex().measure(CheckpointContext(batch, info, settings)) == pytest.approx(3.0, abs=1e-9)
    assert UCMSynergyIndexZ().measure(CheckpointContext(batch, info, settings)) is None


# --- ΔVz₀ (comparable across DOF) and the shuffled-trials surrogate -------------------------------------


def _isotropic(d: int, e: int, steps: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """2d trials at ±c along each joint axis (sample covariance exactly ∝ I), a random full-rank J (e, d)."""
    rng = np.random.default_rng(d)
    deviations = np.concatenate([0.01 * np.eye(d), -0.01 * np.eye(d)])  # (2d, d)
    qpos = np.repeat(deviations[:, None, :], steps, axis=1)
    jac = np.broadcast_to(rng.normal(size=(e, d)), (2 * d, steps, e, d)).copy()
    return qpos, jac


@pytest.mark.parametrize(("d", "e"), [(3, 2), (4, 2), (6, 2), (8, 2), (7, 3), (5, 1)])
def test_isotropic_scatter_gives_zero_for_the_dof_free_index_at_every_d(d, e):
    result = ucm.ucm_analysis(*_isotropic(d, e))
    assert (result.d_ucm, result.d_ort) == (d - e, e)
    assert result.delta_v == pytest.approx(0.0, abs=1e-12)
    assert result.delta_v_z0 == pytest.approx(0.0, abs=1e-12)
    # ΔVz reads the dimensions, not the scatter: ½ ln(d_UCM/d_ORT) (0.35 and 0.55 for a planar 6/8-DOF arm)
    assert result.delta_v_z == pytest.approx(0.5 * math.log((d - e) / e), abs=1e-12)
    assert ucm.null_offset(d - e, e) == pytest.approx(result.delta_v_z)


def test_the_dof_free_index_is_the_log_ratio_of_per_dimension_variances():
    n, o1, _ = bases(MEAN)
    result = ucm.ucm_analysis(*window(0.02 * A[:, None] * n + 0.01 * B[:, None] * o1))
    # V_UCM = 4·0.02²/3 over 1 dimension, V_ORT = 4·0.01²/3 over 2: ratio per dimension = 4 / (1/2) = 8
    assert result.delta_v_z0 == pytest.approx(0.5 * math.log(8.0))
    assert result.delta_v_z == pytest.approx(0.5 * math.log(4.0))


def test_null_space_scatter_of_independent_joints_is_not_covariation():
    """Joints 2..4 do not move the task point; independent scatter there stays in the UCM when shuffled."""
    rng = np.random.default_rng(3)
    trials, steps = 12, 5
    qpos = np.zeros((trials, steps, 4))
    qpos[:, :, 1:] = rng.normal(scale=0.01, size=(trials, steps, 3))
    jac = np.zeros((trials, steps, 1, 4))
    jac[..., 0, 0] = 1.0  # only joint 0 moves the (1-D) task variable, and it does not vary
    result = ucm.ucm_analysis(qpos, jac, shuffles=50)
    assert result.delta_v == pytest.approx(4 / 3)  # all variance in the 3-D null space: the maximum
    assert result.delta_v_shuffled == pytest.approx(result.delta_v)
    assert result.delta_v_excess == pytest.approx(0.0, abs=1e-12)
    assert result.shuffle_p == 1.0  # every surrogate reaches the observed ΔV


def test_compensating_joints_are_covariation_that_shuffling_destroys():
    """Two joints of J = [1, 1] that compensate (q2 = −q1): ΔV at its maximum, the surrogate near 0."""
    rng = np.random.default_rng(4)
    trials, steps = 20, 6
    q1 = rng.normal(scale=0.01, size=(trials, steps))
    qpos = np.stack([q1, -q1], axis=-1)
    jac = np.broadcast_to(np.array([[1.0, 1.0]]), (trials, steps, 1, 2)).copy()
    result = ucm.ucm_analysis(qpos, jac, shuffles=200)
    assert result.delta_v == pytest.approx(2.0)  # d / d_UCM
    assert abs(result.delta_v_shuffled) < 0.3  # independent joints of equal variance: isotropic on average
    assert result.delta_v_excess > 1.7
    assert result.shuffle_p == pytest.approx(1 / 201)  # no surrogate reaches it


def test_the_surrogate_is_seeded_and_keeps_each_joints_variance():
    rng = np.random.default_rng(5)
    qpos = rng.normal(scale=0.01, size=(10, 4, 3))
    jac = np.broadcast_to(jacobian(MEAN), (10, 4, 2, 3)).copy()
    first = ucm.ucm_analysis(qpos, jac, shuffles=30, seed=7)
    again = ucm.ucm_analysis(qpos, jac, shuffles=30, seed=7)
    other = ucm.ucm_analysis(qpos, jac, shuffles=30, seed=8)
    assert first.delta_v_shuffled == again.delta_v_shuffled != other.delta_v_shuffled
    assert first.delta_v == other.delta_v  # the observed index does not depend on the shuffles
    assert math.isnan(ucm.ucm_analysis(qpos, jac).delta_v_shuffled)  # no shuffles asked: none made


def test_the_four_ucm_metrics_share_one_analysis_per_checkpoint_through_the_context(monkeypatch):
    """One UCM analysis (with its 200 shuffles) per checkpoint, however many UCM metrics read it."""
    import synbench.standard_metrics as standard

    calls = []
    real = standard.ucm.ucm_analysis
    monkeypatch.setattr(standard.ucm, "ucm_analysis", lambda *a, **k: calls.append(1) or real(*a, **k))
    n, o1, _ = bases(MEAN)
    rng = np.random.default_rng(6)
    qpos = rng.standard_normal((4, 9, 3))
    jac = np.broadcast_to(jacobian(MEAN), (4, 8, 2, 3)).copy()
    qpos[:, 3:7] = (MEAN + 0.02 * (A[:, None] * n + B[:, None] * o1))[:, None, :]
    info, settings = _context()
    batch = _batch(jac, qpos)
    metrics = (UCMSynergyIndex(), UCMSynergyIndexZ(), standard.UCMSynergyIndexZ0(), standard.UCMCovariation())
    context = CheckpointContext(batch, info, settings, step=100)
    first = [m.measure(context) for m in metrics]
    assert len(calls) == 1 and all(v is not None for v in first)
    again = CheckpointContext(batch, info, settings, step=100)  # another checkpoint: nothing carried over
    assert [m.measure(again) for m in metrics] == first and len(calls) == 2
