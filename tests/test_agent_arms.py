"""synbench_mujoco's arm agents (arm2d, arm3d) on real MuJoCo: model numbers, targets, rewards, signals.

Reference numbers: reference/original-code.md §4.5 (Arm2D) and §4.6 (Arm3D); thesis eqs. 2.3.2, 2.3.3, 2.3.5.
"""

from __future__ import annotations

import math
import pickle

import gymnasium
import mujoco
import numpy as np
import pytest
import synbench_mujoco
from synbench_mujoco.arm2d import ARM2D, Arm2DLineEnv, arm2d_joint_names, arm2d_spec
from synbench_mujoco.arm3d import ARM3D, DOF_JOINTS, Arm3DEnv, arm3d_spec
from synbench_mujoco.halfcheetah import HalfCheetahRunEnv
from synbench_mujoco.model import load_spec

import synbench
from synbench import InvalidParameterError
from synbench.api import SIGNALS_KEY, Agent, WindowSpec
from synbench.testing import check_agent_signals

ARM2D_ID = "synbench/Arm2D-v0"
ARM3D_ID = "synbench/Arm3D-v0"

# §4.5: dof -> (upper-arm links (length m, mass kg), forearm links, fingertip offset below the last joint m)
ARM2D_REFERENCE = {
    2: ([(0.11, 2.0)], [(0.10, 1.0)], 0.11),
    4: ([(0.055, 1.0)] * 2, [(0.05, 0.5)] * 2, 0.05),
    6: ([(0.055, 1.0)] * 2, [(0.025, 0.25)] * 4, 0.025),
    8: ([(0.0275, 0.5)] * 4, [(0.025, 0.25)] * 4, 0.025),
}
# §4.6: joint -> (axis, range, damping)
ARM3D_JOINTS = {
    "s_abduction": ((1, 0, 0), (-1.57, 0.7), 5.0),
    "s_flexion": ((0, -1, 0), (-0.85, 1.57), 5.0),
    "s_rotation": ((0, 0, 1), (-0.85, 0.85), 5.0),
    "e_flexion": ((0, -1, 0), (-1.5, 1.05), 5.0),
    "e_pronation": ((-1, 0, 0), (-1.5, 1.57), 5.0),
    "w_abduction": ((0, 0, 1), (-0.5, 0.5), 1.0),
    "w_flexion": ((0, -1, 0), (-1.05, 1.05), 1.0),
}
ARM3D_SUBSETS = {
    3: {"s_flexion", "s_rotation", "e_flexion"},
    4: {"s_flexion", "s_rotation", "e_flexion", "s_abduction"},
    5: {"s_flexion", "s_rotation", "e_flexion", "s_abduction", "w_flexion"},
    6: {"s_flexion", "s_rotation", "e_flexion", "s_abduction", "w_flexion", "w_abduction"},
    7: set(ARM3D_JOINTS),
}
ARM3D_MASSES = {"upperarm": 1.978, "forearm": 1.183, "palm": 0.445}


@pytest.fixture(autouse=True)
def _in_tmp_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # keep any MUJOCO_LOG.TXT out of the checkout


def tip(env) -> np.ndarray:
    return env.data.site_xpos[env.tracked_site_id].copy()


def targets_over(env, steps: int, seed: int = 0) -> np.ndarray:
    """The target after reset and after each of ``steps`` zero-action steps, shape (steps + 1, 3)."""
    env.reset(seed=seed)
    out = [env.target]
    for _ in range(steps):
        env.step(np.zeros(env.action_space.shape))
        out.append(env.target)
    return np.array(out)


def rollout(env, seed: int, actions: np.ndarray):
    observation, _ = env.reset(seed=seed)
    observations, rewards, errors = [observation], [], []
    for action in actions:
        observation, reward, _, _, info = env.step(action)
        observations.append(observation)
        rewards.append(reward)
        errors.append(info[SIGNALS_KEY]["task_error"])
    return np.array(observations), np.array(rewards), np.array(errors)


# --------------------------------------------------------------------------------------------------
# Registration and AgentInfo
# --------------------------------------------------------------------------------------------------
def test_gymnasium_ids_and_hook_register_both_arms():
    for env_id, module in ((ARM2D_ID, "arm2d"), (ARM3D_ID, "arm3d")):
        spec = gymnasium.spec(env_id)
        assert spec.max_episode_steps == 1000
        assert spec.entry_point == f"synbench_mujoco.{module}:make_gymnasium_env"
    registered = []
    synbench_mujoco.register_agents(register=registered.append)
    assert ARM2D in registered and ARM3D in registered
    assert isinstance(ARM2D, Agent) and isinstance(ARM3D, Agent)


@pytest.mark.parametrize("dof", [2, 4, 6, 8])
def test_arm2d_info(dof):
    info = ARM2D.info({"dof": dof})
    assert info.params == {"dof": dof}
    assert len(info.actuator_names) == dof
    assert info.actuator_names == info.joint_names
    assert info.dt == 0.02
    assert info.performance == "tracking_rms"
    assert info.window == WindowSpec(kind="fixed", start=300, length=400)
    assert info.tracked_site == "fingertip"
    assert info.gymnasium_id == ARM2D_ID
    env = Arm2DLineEnv(dof)
    assert env.actuator_names == info.actuator_names and env.joint_names == info.joint_names
    assert env.dt == pytest.approx(info.dt, abs=1e-15)
    assert ARM2D.info({}).params == {"dof": 2}


def test_arm3d_info():
    info = ARM3D.info({})
    assert info.params == {"dof": 7, "task": "circle", "torque_scale": 1.0, "mass_scale": 1.0, "reach": 1.0}
    assert info.actuator_names == (
        "s_abduction", "s_flexion", "s_rotation", "e_flexion", "e_pronation", "w_abduction", "w_flexion",
    )  # fmt: skip
    assert info.dt == 0.02
    assert info.performance == "tracking_rms"
    assert info.window == WindowSpec(kind="fixed", start=300, length=400)
    assert info.tracked_site == "fingertip"
    assert info.gymnasium_id == ARM3D_ID
    assert ARM3D.info({"dof": 3}).actuator_names == ("s_flexion", "s_rotation", "e_flexion")


# --------------------------------------------------------------------------------------------------
# Arm2D model
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("dof", [2, 4, 6, 8])
def test_arm2d_model_matches_the_reference_table(dof):
    env = Arm2DLineEnv(dof)
    model = env.model
    assert model.opt.timestep == 0.01 and env.frame_skip == 2
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    np.testing.assert_array_equal(model.opt.gravity, [0.0, 0.0, -9.81])
    upper, fore, tip_offset = ARM2D_REFERENCE[dof]
    names = arm2d_joint_names(dof)
    assert model.nq == model.nv == model.nu == model.njnt == dof
    assert names == env.actuator_names == env.joint_names
    assert [n for n in names if n.startswith("shoulder")] == ["shoulder"] + [
        f"shoulder{i}" for i in range(2, len(upper) + 1)
    ]
    links = upper + fore
    np.testing.assert_allclose(model.body("shoulder").pos, [0.0, 0.01, -0.005], atol=1e-15)
    for i, (name, (length, mass)) in enumerate(zip(names, links, strict=True)):
        shoulder_type = i < len(upper)
        joint, actuator, geom = model.joint(name), model.actuator(i), model.geom(name)
        assert actuator.name == name and model.actuator_trnid[i, 0] == joint.id
        assert joint.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_array_equal(joint.axis, [0.0, 1.0, 0.0])
        np.testing.assert_array_equal(joint.range, [-2.0, 0.5] if shoulder_type else [-2.0, 0.0])
        assert model.dof_damping[joint.dofadr[0]] == (1.0 if shoulder_type else 0.0)
        assert model.dof_armature[joint.dofadr[0]] == 1.0
        assert joint.stiffness[0] == 0.0
        assert actuator.gear[0] == (30.0 if shoulder_type else 25.0)
        np.testing.assert_array_equal(actuator.ctrlrange, [-1.0, 1.0])
        assert model.body_mass[geom.bodyid[0]] == pytest.approx(mass, rel=1e-12)
        assert 2 * geom.size[1] == pytest.approx(length, rel=1e-12)  # capsule half-length
        if i + 1 < dof:  # the next link starts where this one ends
            np.testing.assert_allclose(model.body(names[i + 1]).pos, [0, 0, -length], atol=1e-15)
    fingertip = model.body("fingertip")
    assert fingertip.mass[0] == pytest.approx(0.33, rel=1e-12)
    np.testing.assert_allclose(fingertip.pos, [0.0, 0.0, -tip_offset], atol=1e-15)
    assert model.site("fingertip").bodyid[0] == fingertip.id
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)


def test_arm2d_total_length_and_mass_are_the_same_for_every_dof():
    # Mass: exactly 2 + 1 + 0.33 kg for every dof. Length: the links always add up to 0.11 + 0.10 m; the
    # shoulder-to-fingertip distance is 0.22 m (2-DOF, fingertip 1 cm past the forearm) or 0.21 m, so
    # within the reference's rounding "≈ 0.21-0.22 m": a tolerance of 0.01 m.
    reaches = {}
    for dof in (2, 4, 6, 8):
        env = Arm2DLineEnv(dof)
        model, data = env.model, mujoco.MjData(env.model)
        assert model.body_subtreemass[model.body("shoulder").id] == pytest.approx(3.33, rel=1e-12)
        assert sum(2 * model.geom(n).size[1] for n in env.joint_names) == pytest.approx(0.21, rel=1e-12)
        mujoco.mj_kinematics(model, data)  # all angles 0: the arm hangs straight down
        reaches[dof] = np.linalg.norm(
            data.site_xpos[env.tracked_site_id] - data.xpos[model.body("shoulder").id]
        )
    assert reaches[2] == pytest.approx(0.22, abs=1e-12)
    for dof in (4, 6, 8):
        assert reaches[dof] == pytest.approx(0.21, abs=1e-12)
    assert max(reaches.values()) - min(reaches.values()) <= 0.01 + 1e-12


def test_arm2d_two_dof_rebuild_is_the_xml_model():
    base, built = load_spec("arm2d.xml").compile(), arm2d_spec(2).compile()
    for kind, names in (
        ("body", ("shoulder", "elbow", "fingertip", "target")),
        ("geom", ("shoulder", "elbow")),
    ):
        for name in names:
            a, b = getattr(base, kind)(name), getattr(built, kind)(name)
            for field in (
                ("pos", "quat", "mass", "inertia", "ipos", "size") if kind == "body" else ("size", "pos")
            ):
                if hasattr(a, field):
                    np.testing.assert_array_equal(
                        getattr(a, field), getattr(b, field), err_msg=f"{name}.{field}"
                    )
    for field in ("jnt_range", "dof_damping", "dof_armature", "actuator_gear", "actuator_ctrlrange"):
        np.testing.assert_array_equal(getattr(base, field), getattr(built, field), err_msg=field)
    data_a, data_b = mujoco.MjData(base), mujoco.MjData(built)
    data_a.ctrl[:] = data_b.ctrl[:] = [0.3, -0.7]
    for _ in range(50):
        mujoco.mj_step(base, data_a)
        mujoco.mj_step(built, data_b)
    np.testing.assert_array_equal(data_a.qpos, data_b.qpos)


# --------------------------------------------------------------------------------------------------
# Arm2D task
# --------------------------------------------------------------------------------------------------
def test_arm2d_line_target_endpoints_and_frequency():
    env = Arm2DLineEnv(2)
    targets = targets_over(env, 420)  # 8.4 s, two periods of 2π/1.5 = 4.19 s
    np.testing.assert_array_equal(targets[0], [0.15, 0.01, -0.10])  # the reference starts at the base point
    t = 0.02 * np.arange(1, 421)
    swing = 0.15 * np.sin(1.5 * t)
    expected = np.stack(
        [
            0.15 + swing * math.sin(math.radians(25)),
            np.full_like(t, 0.01),
            -0.10 + swing * math.cos(math.radians(25)) + 0.01,
        ],
        axis=1,
    )
    np.testing.assert_allclose(targets[1:], expected, rtol=0, atol=1e-12)
    top, bottom = targets[np.argmax(targets[:, 2])], targets[np.argmin(targets[:, 2])]
    np.testing.assert_allclose(top, [0.213, 0.01, 0.046], atol=6e-4)
    np.testing.assert_allclose(bottom, [0.087, 0.01, -0.226], atol=6e-4)
    # on the 25°-from-vertical segment through (0.15, 0.01, -0.09)
    offsets = targets[1:] - [0.15, 0.01, -0.09]
    np.testing.assert_allclose(
        offsets[:, 0] * math.cos(math.radians(25)), offsets[:, 2] * math.sin(math.radians(25)), atol=1e-12
    )
    # ω = 1.5 rad/s: the offset along the line is 0.15·sin(1.5t), zero at t = kπ/1.5
    along = offsets[:, 2] / math.cos(math.radians(25))
    np.testing.assert_allclose(along, 0.15 * np.sin(1.5 * t), atol=1e-12)
    assert not np.allclose(along, 0.15 * np.sin(1.4 * t), atol=1e-3)
    np.testing.assert_allclose(env.data.site_xpos[env.model.site("target").id], targets[-1], atol=1e-15)


def test_arm2d_reward_uses_the_pre_step_fingertip_and_target():
    env = Arm2DLineEnv(4)
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    differs = 0
    for _ in range(60):
        action = rng.uniform(-1, 1, 4)
        before_tip, before_target = tip(env), env.target
        _, reward, _, _, info = env.step(action)
        expected = 5.0 * -np.linalg.norm(before_tip - before_target) - 0.05 * np.sum(action**2)
        assert reward == pytest.approx(expected, rel=1e-12, abs=1e-14)
        assert info["reward_dist"] + info["reward_ctrl"] == pytest.approx(reward, rel=1e-12)
        after = 5.0 * -np.linalg.norm(info[SIGNALS_KEY]["task_error"]) - 0.05 * np.sum(action**2)
        differs += not math.isclose(after, reward, rel_tol=1e-6)
    assert differs > 50  # the post-step error would give another reward


def test_arm2d_task_error_and_observation():
    env = Arm2DLineEnv(6)
    observation, _ = env.reset(seed=1)
    assert observation.shape == env.observation_space.shape == (3 * 6 + 2,)
    rng = np.random.default_rng(1)
    for _ in range(30):
        observation, _, _, _, info = env.step(rng.uniform(-1, 1, 6))
        error = info[SIGNALS_KEY]["task_error"]
        assert error.shape == (3,) and error.dtype == np.float64
        np.testing.assert_array_equal(error, tip(env) - env.target)
        # the fingertip is at the state after the step (kinematics refreshed)
        shadow = mujoco.MjData(env.model)
        shadow.qpos[:] = env.data.qpos
        mujoco.mj_kinematics(env.model, shadow)
        np.testing.assert_allclose(error, shadow.site_xpos[env.tracked_site_id] - env.target, atol=1e-15)
        q, qd = env.data.qpos, env.data.qvel
        np.testing.assert_array_equal(observation, np.concatenate((np.cos(q), np.sin(q), qd, error[[0, 2]])))


@pytest.mark.parametrize(
    ("make", "axes"), [(lambda: Arm2DLineEnv(4), (0, 2)), (lambda: Arm3DEnv(dof=3), (0, 1, 2))]
)
def test_arms_offer_the_fingertip_its_target_and_the_task_jacobian(make, axes):
    env = make()
    env.reset(seed=2)
    tracked, task = synbench.require(env, synbench.TrackedPoint, synbench.TaskJacobian, by="test")
    assert tracked.task_axes == axes and tracked.name == "fingertip"
    rng = np.random.default_rng(2)
    full = np.zeros((3, env.model.nv))
    for _ in range(5):
        signals = env.step(rng.uniform(-1, 1, env.action_space.shape))[4][SIGNALS_KEY]
        np.testing.assert_array_equal(tracked.position(), tip(env))
        np.testing.assert_array_equal(tracked.target(), env.target)
        np.testing.assert_array_equal(tracked.error(), signals["task_error"])
        mujoco.mj_jacSite(env.model, env.data, full, None, env.tracked_site_id)  # independent
        np.testing.assert_array_equal(task.jacobian(), full[np.ix_(axes, env.actuated_dof_index)])
    assert not {"tracked_point", "target"} & set(signals)  # recorded by synbench from the capability
    # copies, not views of the simulation's state
    before = tracked.position()
    env.step(rng.uniform(-1, 1, env.action_space.shape))
    assert not np.array_equal(tracked.position(), before)


def test_the_collector_records_the_capability_signals_at_the_state_after_each_step():
    from synbench.execution.collector import RolloutCollector
    from synbench.testing import ScriptedPolicy

    env = Arm2DLineEnv(4)
    batch = RolloutCollector(env, rollouts=2, steps=6, seed=0, dt=0.02).collect(ScriptedPolicy(np.zeros(4)))
    assert batch.tracked_point.shape == batch.target.shape == (2, 6, 3)
    assert batch.task_jacobian.shape == (2, 6, 2, 4)
    np.testing.assert_array_equal(batch.tracked_point - batch.target, batch.task_error)
    # the Jacobian of step t is at qpos[:, t + 1]: recompute it there
    shadow, full = mujoco.MjData(env.model), np.zeros((3, env.model.nv))
    shadow.qpos[:] = batch.qpos[1, 4]
    mujoco.mj_kinematics(env.model, shadow)
    mujoco.mj_comPos(env.model, shadow)
    mujoco.mj_jacSite(env.model, shadow, full, None, env.tracked_site_id)
    np.testing.assert_allclose(batch.task_jacobian[1, 3], full[[0, 2]], atol=1e-12)


def test_arm2d_reset_noise():
    env = Arm2DLineEnv(8)
    env.reset(seed=7)
    rng = np.random.default_rng(7)
    np.testing.assert_array_equal(env.data.qpos, rng.uniform(-0.1, 0.1, 8))
    np.testing.assert_array_equal(env.data.qvel, rng.uniform(-0.005, 0.005, 8))
    assert env.time == 0.0


# --------------------------------------------------------------------------------------------------
# Arm3D model
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("dof", [3, 4, 5, 6, 7])
def test_arm3d_joints_ranges_damping_per_dof(dof):
    env = Arm3DEnv(dof=dof)
    model = env.model
    assert model.opt.timestep == 0.01 and env.frame_skip == 2 and env.dt == pytest.approx(0.02, abs=1e-15)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    np.testing.assert_array_equal(model.opt.gravity, [0.0, 0.0, -9.8])
    assert model.opt.iterations == 20
    assert model.njnt == model.nu == model.nq == dof
    names = [model.joint(i).name for i in range(model.njnt)]
    assert set(names) == ARM3D_SUBSETS[dof]
    assert tuple(names) == env.actuator_names == env.joint_names == DOF_JOINTS[dof]
    for i, name in enumerate(names):
        axis, joint_range, damping = ARM3D_JOINTS[name]
        joint = model.joint(name)
        assert model.actuator(i).name == name and model.actuator_trnid[i, 0] == joint.id
        np.testing.assert_array_equal(joint.axis, axis)
        np.testing.assert_array_equal(joint.range, joint_range)
        assert model.dof_damping[joint.dofadr[0]] == damping
        assert model.dof_armature[joint.dofadr[0]] == 0.1
        assert joint.stiffness[0] == 0.0
        np.testing.assert_array_equal(model.actuator(i).ctrlrange, [-1.0, 1.0])
    np.testing.assert_array_equal(model.body("upperarm").pos, [-0.15, 0.0, 0.6])
    # the fingertip 0.34 m from the elbow along the forearm at zero angles
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(
        data.site_xpos[env.tracked_site_id], [-0.15 + 0.34, 0.0, 0.6 - 0.36], atol=1e-12
    )


@pytest.mark.parametrize(("torque_scale", "gear"), [(1.0, 100.0), (0.5, 50.0), (0.25, 25.0)])
@pytest.mark.parametrize("mass_scale", [1.0, 2.5])
def test_arm3d_masses_and_gears(torque_scale, gear, mass_scale):
    model = Arm3DEnv(torque_scale=torque_scale, mass_scale=mass_scale).model
    base = arm3d_spec().compile()
    for name, mass in ARM3D_MASSES.items():
        assert model.body(name).mass[0] == pytest.approx(mass * mass_scale, rel=1e-12)
        np.testing.assert_allclose(model.body(name).inertia, mass_scale * base.body(name).inertia, rtol=1e-12)
    for name in ("finger", "fingertip"):  # density masses, unchanged
        assert model.body(name).mass[0] == pytest.approx(base.body(name).mass[0], rel=1e-15)
    assert sum(ARM3D_MASSES.values()) == pytest.approx(3.606, abs=1e-12)
    np.testing.assert_array_equal(model.actuator_gear[:, 0], np.full(7, gear))
    env = Arm3DEnv(dof=3, torque_scale=torque_scale)
    np.testing.assert_array_equal(env.actuator_gear, np.full(3, gear))


def test_arm3d_exposes_the_controller_interface():
    env = gymnasium.make(ARM3D_ID, dof=5).unwrapped
    model = env.model
    assert isinstance(env.model, mujoco.MjModel) and isinstance(env.data, mujoco.MjData)
    assert isinstance(env.tracked_site_id, int) and model.site(env.tracked_site_id).name == "fingertip"
    joints = [model.joint(name) for name in env.joint_names]
    np.testing.assert_array_equal(env.actuated_qpos_index, [j.qposadr[0] for j in joints])
    np.testing.assert_array_equal(env.actuated_dof_index, [j.dofadr[0] for j in joints])
    np.testing.assert_array_equal(env.actuator_gear, model.actuator_gear[:, 0])
    for array in (env.actuated_qpos_index, env.actuated_dof_index, env.actuator_gear):
        assert not array.flags.writeable
    target = env.target
    target[0] = 99.0  # a copy
    assert env.target[0] != 99.0
    assert HalfCheetahRunEnv().tracked_site_id is None


# --------------------------------------------------------------------------------------------------
# Arm3D targets
# --------------------------------------------------------------------------------------------------
def test_arm3d_circle_radius_period_and_plane():
    env = Arm3DEnv(dof=4)
    targets = targets_over(env, 250)
    centre = np.array([0.30, 0.01, 0.40])
    np.testing.assert_allclose(env.centre, centre, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(targets - centre, axis=1), 0.18, rtol=1e-12)
    np.testing.assert_allclose(targets[:, 2], 0.40, atol=1e-15)  # horizontal
    np.testing.assert_allclose(targets[100:], targets[:-100], atol=1e-12)  # period 2 s = 100 steps
    np.testing.assert_allclose(targets[50:150] - centre, -(targets[:100] - centre), atol=1e-12)  # half period
    np.testing.assert_allclose(
        targets[0], centre + np.array([0.0, -0.18, 0.0]), atol=1e-15
    )  # eq. 2.3.3 at t = 0
    t = 0.02 * np.arange(251)
    expected = centre + 0.18 * np.stack([-np.sin(np.pi * t), -np.cos(np.pi * t), 0 * t], axis=1)
    np.testing.assert_allclose(targets, expected, atol=1e-12)


def test_arm3d_ellipse_semi_axes_and_frequency():
    env = Arm3DEnv(task="ellipse")
    targets = targets_over(env, 300)
    np.testing.assert_array_equal(targets[0], [0.25, 0.01, 0.30])  # the reference starts at the site base
    moving = targets[1:]
    centre = np.array([0.30, 0.01, 0.40])
    np.testing.assert_allclose(moving[:, 2], 0.40, atol=1e-15)
    offsets = moving - centre
    np.testing.assert_allclose((offsets[:, 0] / 0.22) ** 2 + (offsets[:, 1] / 0.18) ** 2, 1.0, rtol=1e-12)
    assert offsets[:, 0].max() == pytest.approx(0.22, abs=2e-4) and offsets[:, 0].min() == pytest.approx(
        -0.22, abs=2e-4
    )
    assert offsets[:, 1].max() == pytest.approx(0.18, abs=2e-4) and offsets[:, 1].min() == pytest.approx(
        -0.18, abs=2e-4
    )
    np.testing.assert_allclose(moving[125:], moving[:-125], atol=1e-12)  # 0.4 Hz: period 2.5 s = 125 steps
    assert not np.allclose(moving[100:], moving[:-100], atol=1e-3)


def test_arm3d_line_endpoints_frequency_and_plane():
    env = Arm3DEnv(dof=3, task="line")
    targets = targets_over(env, 200)
    p1, p2 = np.array([0.40, 0.01, 0.55]), np.array([0.20, 0.01, 0.25])
    np.testing.assert_allclose(targets[0], (p1 + p2) / 2, atol=1e-15)
    np.testing.assert_allclose(targets[25], p1, atol=1e-12)  # sin(2π·0.5·0.5 s) = 1
    np.testing.assert_allclose(targets[75], p2, atol=1e-12)
    np.testing.assert_allclose(targets[100:], targets[:-100], atol=1e-12)  # 0.5 Hz
    np.testing.assert_allclose(targets[:, 1], 0.01, atol=1e-15)  # sagittal plane
    np.testing.assert_allclose(np.cross(targets - p2, p1 - p2), 0.0, atol=1e-12)  # on the segment


@pytest.mark.parametrize("task", ["circle", "ellipse"])
def test_arm3d_reach_moves_the_centre_along_x_in_units_of_d(task):
    # D = 0.05 m: the reference's pcx, the centre's offset along +x from A = (0.25, 0.01, 0.40).
    anchor = np.array([0.25, 0.01, 0.40])
    centres = {}
    for reach, x in ((0.2, 0.26), (1.0, 0.30), (2.0, 0.35)):
        env = Arm3DEnv(task=task, reach=reach)
        targets = targets_over(env, 250)[1:]
        centre = (targets.max(axis=0) + targets.min(axis=0)) / 2  # the middle of the swept box
        np.testing.assert_allclose(centre, [x, 0.01, 0.40], atol=5e-4)
        np.testing.assert_allclose(env.centre, [x, 0.01, 0.40], atol=1e-15)
        centres[reach] = env.centre
    for reach, centre in centres.items():
        assert centre[0] - anchor[0] == pytest.approx(reach * 0.05, abs=1e-15)
    np.testing.assert_allclose(centres[2.0] - anchor, 2 * (centres[1.0] - anchor), atol=1e-15)
    np.testing.assert_allclose(centres[0.2] - anchor, 0.2 * (centres[1.0] - anchor), atol=1e-15)


# --------------------------------------------------------------------------------------------------
# Arm3D rewards, signals, reset
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("dof", "shoulder"), [(3, [0, 1]), (7, [0, 1, 2])])
def test_arm3d_reward_uses_the_pre_step_fingertip_and_target(dof, shoulder):
    env = Arm3DEnv(dof=dof, task="ellipse")
    env.reset(seed=2)
    rng = np.random.default_rng(2)
    for _ in range(60):
        action = rng.uniform(-1, 1, dof)
        before_tip, before_target = tip(env), env.target
        _, reward, _, _, info = env.step(action)
        expected = 5.0 * -np.linalg.norm(before_tip - before_target) - np.sum(action[shoulder] ** 2)
        assert reward == pytest.approx(expected, rel=1e-12, abs=1e-14)
        np.testing.assert_array_equal(info[SIGNALS_KEY]["task_error"], tip(env) - env.target)


def test_arm3d_next_reward_is_this_steps_task_error():
    env = Arm3DEnv(dof=6)
    env.reset(seed=4)
    rng = np.random.default_rng(4)
    previous = None
    for _ in range(40):
        action = rng.uniform(-1, 1, 6)
        observation, reward, _, _, info = env.step(action)
        if previous is not None:
            assert reward == pytest.approx(-5 * np.linalg.norm(previous) - np.sum(action[:3] ** 2), rel=1e-12)
        previous = info[SIGNALS_KEY]["task_error"]
        q, qd = env.data.qpos, env.data.qvel
        np.testing.assert_array_equal(observation, np.concatenate((np.cos(q), np.sin(q), qd, previous)))
    assert observation.shape == env.observation_space.shape == (3 * 6 + 3,)


@pytest.mark.parametrize(("dof", "elbow"), [(3, 2), (7, 3)])
def test_arm3d_reset(dof, elbow):
    env = Arm3DEnv(dof=dof)
    env.reset(seed=9)
    rng = np.random.default_rng(9)
    q0 = np.zeros(dof)
    q0[elbow] = -3.142 / 2
    np.testing.assert_array_equal(env.data.qpos, q0 + rng.uniform(-0.1, 0.1, dof))
    np.testing.assert_array_equal(env.data.qvel, rng.uniform(-0.005, 0.005, dof))
    assert env.joint_names[elbow] == "e_flexion"


def every_parameter_value():
    yield ARM2D, {}
    for dof in (2, 4, 6, 8):
        yield ARM2D, {"dof": dof}
    for dof in (3, 4, 5, 6, 7):
        yield ARM3D, {"dof": dof}
    yield ARM3D, {"task": "circle"}
    yield ARM3D, {"task": "ellipse"}
    yield ARM3D, {"task": "line", "dof": 3}
    for torque_scale in (1.0, 0.5, 0.25):
        yield ARM3D, {"torque_scale": torque_scale}
    for mass_scale in (0.5, 2.0):
        yield ARM3D, {"mass_scale": mass_scale}
    for reach in (0.2, 1.0, 2.0):
        yield ARM3D, {"reach": reach, "task": "ellipse"}
        yield ARM3D, {"reach": reach}


@pytest.mark.parametrize(("agent", "params"), list(every_parameter_value()))
def test_signals_for_every_parameter_value(agent, params):
    check_agent_signals(agent, params, steps=5)
    env = agent.make_env(params)
    env.reset(seed=0)
    _, _, _, _, info = env.step(env.action_space.sample())
    signals = info[SIGNALS_KEY]
    assert signals["task_error"].shape == (3,) and np.all(np.isfinite(signals["task_error"]))
    assert signals["forward_velocity"] == 0.0 and signals["work"] >= 0.0


@pytest.mark.parametrize(
    ("env_id", "params"), [(ARM2D_ID, {"dof": 8}), (ARM3D_ID, {"dof": 7, "task": "ellipse"})]
)
def test_same_seed_same_rollout(env_id, params):
    env = gymnasium.make(env_id, **params)
    actions = np.random.default_rng(5).uniform(-1, 1, (150, *env.action_space.shape))
    first, second, other = rollout(env, 11, actions), rollout(env, 11, actions), rollout(env, 12, actions)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.allclose(first[0], other[0])


def test_envs_pickle_with_their_parameters():
    clone = pickle.loads(
        pickle.dumps(Arm3DEnv(dof=4, task="ellipse", torque_scale=0.5, mass_scale=2.0, reach=2.0))
    )
    assert (clone.dof, clone.task, clone.torque_scale, clone.mass_scale, clone.reach) == (
        4,
        "ellipse",
        0.5,
        2.0,
        2.0,
    )
    assert clone.model.actuator_gear[0, 0] == 50.0
    assert pickle.loads(pickle.dumps(Arm2DLineEnv(6))).model.nu == 6


# --------------------------------------------------------------------------------------------------
# Invalid parameters
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("agent", "env_id", "params", "message"),
    [
        (ARM2D, ARM2D_ID, {"dof": 5}, r"agent 'arm2d'.*'dof'.*valid: one of 2, 4, 6, 8"),
        (ARM2D, ARM2D_ID, {"dof": 3.5}, r"'dof'.*valid: one of 2, 4, 6, 8"),
        (ARM3D, ARM3D_ID, {"dof": 2}, r"'dof'.*valid: one of 3, 4, 5, 6, 7"),
        (ARM3D, ARM3D_ID, {"torque_scale": 0}, r"'torque_scale'.*valid: one of 1\.0, 0\.5, 0\.25"),
        (ARM3D, ARM3D_ID, {"task": "square"}, r"'task'.*valid: one of 'circle', 'ellipse', 'line'"),
        (ARM3D, ARM3D_ID, {"mass_scale": 0.0}, r"'mass_scale'.*valid: > 0"),
        (ARM3D, ARM3D_ID, {"reach": 3}, r"'reach'.*valid: one of 0\.2, 1\.0, 2\.0"),
        (
            ARM3D,
            ARM3D_ID,
            {"task": "line", "dof": 7},
            r"task 'line'.*needs dof=3, got dof=7; valid: task 'line' with dof 3",
        ),
        (
            ARM3D,
            ARM3D_ID,
            {"task": "line"},
            r"needs dof=3, got dof=7.*'circle' or 'ellipse' with dof one of 3, 4, 5, 6, 7",
        ),
        (
            ARM3D,
            ARM3D_ID,
            {"task": "line", "dof": 3, "reach": 2.0},
            r"'reach'.*does not apply to task 'line'.*valid with task 'line': 1\.0",
        ),
        (ARM3D, ARM3D_ID, {"torque": 0.5}, r"unknown parameter 'torque'.*Did you mean 'torque_scale'"),
    ],
)
def test_invalid_parameters_are_refused_with_the_valid_values(agent, env_id, params, message):
    with pytest.raises(InvalidParameterError, match=message):
        agent.info(params)
    with pytest.raises(InvalidParameterError, match=message):
        agent.make_env(params)
    with pytest.raises(InvalidParameterError, match=message):
        gymnasium.make(env_id, **params)


# --------------------------------------------------------------------------------------------------
# The exposed interface drives a model-based controller (thesis eq. 2.3.5)
# --------------------------------------------------------------------------------------------------
def test_jacobian_transpose_pd_from_the_exposed_attributes_tracks_the_circle():
    # τ = −Jᵀ(θ)·k·Δp − A·θ − B·θ̇ with k = 1000 N/m, A = 0, B = 1 N·m·s/rad, ctrl = τ / gear clipped to
    # [−1, 1]; Δp = fingertip − target, J = the fingertip's translational Jacobian (mj_jacSite), restricted
    # to the actuated dofs. Measured: RMS error ≈ 0.095 m against ≈ 0.69 m with zero torque.
    def rms_error(controlled: bool) -> float:
        env = gymnasium.make(ARM3D_ID, dof=3)
        bare = env.unwrapped
        model, data = bare.model, bare.data
        env.reset(seed=0)
        jacp = np.zeros((3, model.nv))
        errors = []
        for _ in range(300):
            ctrl = np.zeros(model.nu)
            if controlled:
                mujoco.mj_jacSite(model, data, jacp, None, bare.tracked_site_id)
                jacobian = jacp[:, bare.actuated_dof_index]
                delta = data.site_xpos[bare.tracked_site_id] - bare.target
                theta_dot = data.qvel[bare.actuated_dof_index]
                torque = (
                    -jacobian.T @ (1000.0 * delta)
                    - 0.0 * data.qpos[bare.actuated_qpos_index]
                    - 1.0 * theta_dot
                )
                ctrl = np.clip(torque / bare.actuator_gear, -1.0, 1.0)
            _, _, _, _, info = env.step(ctrl)
            errors.append(np.linalg.norm(info[SIGNALS_KEY]["task_error"]))
        return float(np.sqrt(np.mean(np.square(errors))))

    controlled, passive = rms_error(True), rms_error(False)
    assert passive > 0.5
    assert controlled < 0.25 * passive
