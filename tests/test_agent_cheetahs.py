"""halfcheetah's dof/task variants (run, squat) and fullcheetah on real MuJoCo, vs original-code.md §4."""

from __future__ import annotations

import itertools
import pickle
import re
import warnings

import gymnasium
import mujoco
import numpy as np
import pluggy
import pytest
import synbench_mujoco
from synbench_mujoco.fullcheetah import (
    ACTUATOR_NAMES as FC_ACTUATORS,
)
from synbench_mujoco.fullcheetah import (
    FULLCHEETAH,
    FullCheetahEnv,
)
from synbench_mujoco.halfcheetah import (
    HALFCHEETAH,
    HalfCheetahRunEnv,
    HalfCheetahSquatEnv,
)
from synbench_mujoco.model import asset_path

import synbench.hookspecs
from synbench import InvalidParameterError
from synbench.api import SIGNALS_KEY, WindowSpec
from synbench.testing import check_agent_signals

HC_ID = "synbench/HalfCheetah-v0"
FC_ID = "synbench/FullCheetah-v0"

# original-code.md §4.1: name: (range, stiffness, damping, gear)
HC_TABLE = {
    "bthigh": ((-0.52, 1.05), 240.0, 6.0, 120.0),
    "bshin": ((-0.785, 0.785), 180.0, 4.5, 90.0),
    "bfoot": ((-0.4, 0.785), 120.0, 3.0, 60.0),
    "fthigh": ((-1.0, 0.7), 180.0, 4.5, 120.0),
    "fshin": ((-1.2, 0.87), 120.0, 3.0, 60.0),
    "ffoot": ((-0.5, 0.5), 60.0, 1.5, 30.0),
}
LEG = tuple(HC_TABLE)
# §4.1 (run) and §4.7 (squat): the joints each reference model keeps, in action order.
KEPT = {
    ("run", 6): LEG,
    ("run", 4): ("bthigh", "bshin", "fthigh", "fshin"),
    ("run", 2): ("bthigh", "fthigh"),
    ("squat", 6): LEG,
    ("squat", 4): ("bthigh", "bshin", "fthigh", "fshin"),
    ("squat", 2): ("bshin", "fshin"),
}
NO_FRONT_FOOT = {("run", 4), ("run", 2), ("squat", 4)}
SQUAT_C = {2: 0.1, 4: 0.25, 6: 0.25}  # Energy0-v0 ctrl-cost weights (§4.7)
# §4.3: damping per preset (bthigh, bshin, bfoot, fthigh, fshin, ffoot)
DAMPING = {
    "min": (7.5, 6, 4.5, 6, 4.5, 3),
    "less": (7, 5.5, 4, 5.5, 4, 2.5),
    "default": (6, 4.5, 3, 4.5, 3, 1.5),
    "more": (5, 3.5, 2, 3.5, 2, 0.5),
    "max": (4.5, 3, 1.5, 3.5, 2, 0.5),
}
HEAVY_GEARS = (85, 40, 20, 70, 40, 20)
HC_VARIANTS = list(itertools.product(("run", "squat"), (2, 4, 6)))


@pytest.fixture(autouse=True)
def _in_tmp_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo's log file (deprecation warnings) stays out of the checkout


def hc(task: str = "run", dof: int = 6, mass_scale: float = 1.0):
    cls = HalfCheetahSquatEnv if task == "squat" else HalfCheetahRunEnv
    return cls(mass_scale=mass_scale, dof=dof)


def rollout(env, seed: int, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    observation, _ = env.reset(seed=seed)
    observations, rewards, ctrls = [observation], [], []
    for action in actions:
        observation, reward, _, _, info = env.step(action)
        observations.append(observation)
        rewards.append(reward)
        ctrls.append(info[SIGNALS_KEY]["ctrl"])
    return np.array(observations), np.array(rewards), np.array(ctrls)


def reference_reduced_xml(task: str, dof: int) -> str:
    """The reference's reduced XML, made from the base file by text edits (joints and motors removed,
    front foot removed and fshin lengthened where the reference does so)."""
    text = asset_path("half_cheetah.xml").read_text()
    text = re.sub(r"<!--.*?-->", "", text, flags=re.DOTALL)
    for name in set(LEG) - set(KEPT[(task, dof)]):
        text, n_joint = re.subn(rf'<joint [^>]*name="{name}"[^>]*/>', "", text)
        text, n_motor = re.subn(rf'<motor [^>]*joint="{name}"[^>]*/>', "", text)
        assert n_joint == n_motor == 1
    if (task, dof) in NO_FRONT_FOOT:
        text, n = re.subn(r'<body name="ffoot".*?</body>', "", text, flags=re.DOTALL)
        assert n == 1
        old = 'name="fshin" pos=".065 0 -.09" rgba="0.9 0.6 0.6 1" size="0.046 .106"'
        assert old in text
        text = text.replace(old, 'name="fshin" pos=".09 0 -.12" rgba="0.9 0.6 0.6 1" size="0.046 .15"')
    return text


# --------------------------------------------------------------------------------------------------
# halfcheetah: models
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("task", "dof"), HC_VARIANTS)
def test_hc_joint_subsets_counts_gears_and_ranges(task, dof):
    env = hc(task, dof)
    model = env.model
    kept = KEPT[(task, dof)]
    assert model.nu == dof and model.nq == model.nv == 3 + dof
    assert env.actuator_names == env.joint_names == kept
    hinges = {model.joint(j).name for j in range(model.njnt)} - {"rootx", "rootz", "rooty"}
    assert hinges == set(kept)
    assert model.opt.timestep == 0.01 and env.frame_skip == 5 and env.dt == pytest.approx(0.05, abs=1e-15)
    for i, name in enumerate(kept):
        joint_range, stiffness, damping, gear = HC_TABLE[name]
        joint = model.joint(name)
        assert model.actuator(i).name == name and model.actuator_trnid[i, 0] == joint.id
        np.testing.assert_array_equal(model.actuator(i).gear, [gear, 0, 0, 0, 0, 0])
        np.testing.assert_array_equal(joint.range, joint_range)
        assert joint.stiffness[0] == stiffness
        assert model.dof_damping[joint.dofadr[0]] == damping
    info = HALFCHEETAH.info({"dof": dof, "task": task})
    assert info.actuator_names == info.joint_names == kept
    assert env.observation_space.shape == ((2 * dof + 5) if task == "run" else (2 * dof + 9),)


@pytest.mark.parametrize(("task", "dof"), HC_VARIANTS)
def test_hc_geometry_and_mass_match_the_reference_reduced_models(task, dof):
    model = hc(task, dof).model
    names = {model.geom(g).name for g in range(model.ngeom)}
    fshin = model.geom("fshin")
    if (task, dof) in NO_FRONT_FOOT:
        assert "ffoot" not in names and "ffoot" not in {model.body(b).name for b in range(model.nbody)}
        np.testing.assert_allclose(fshin.size[:2], [0.046, 0.15])
        np.testing.assert_allclose(fshin.pos, [0.09, 0.0, -0.12])
    else:
        assert "ffoot" in names
        np.testing.assert_allclose(fshin.size[:2], [0.046, 0.106])
    assert model.body_subtreemass[0] == pytest.approx(14.0, rel=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the reference XML uses the deprecated settotalmass
        reference = mujoco.MjModel.from_xml_string(reference_reduced_xml(task, dof))
    n = reference.nbody  # the squat model adds a geom-less mocap target after the robot
    assert model.nbody == n + (task == "squat")
    for field in ("body_mass", "body_inertia", "body_ipos", "body_pos"):
        np.testing.assert_allclose(
            getattr(model, field)[:n], getattr(reference, field), rtol=1e-12, err_msg=field
        )
    for field in ("geom_size", "geom_pos", "jnt_range", "dof_damping", "jnt_stiffness", "actuator_gear"):
        np.testing.assert_array_equal(getattr(model, field), getattr(reference, field), err_msg=field)


@pytest.mark.parametrize(("task", "dof"), HC_VARIANTS)
def test_heavy_hc_is_twice_the_mass_for_every_dof(task, dof):
    light, heavy = hc(task, dof).model, hc(task, dof, mass_scale=2.0).model
    assert heavy.body_subtreemass[0] == pytest.approx(2 * light.body_subtreemass[0], rel=1e-12)
    assert heavy.body_subtreemass[0] == pytest.approx(28.0, rel=1e-12)
    np.testing.assert_allclose(heavy.body_mass, 2 * light.body_mass, rtol=1e-13)
    np.testing.assert_allclose(heavy.body_inertia, 2 * light.body_inertia, rtol=1e-13)
    np.testing.assert_array_equal(heavy.actuator_gear, light.actuator_gear)


def test_hc_info_performance_and_windows():
    for dof in (2, 4, 6):
        run = HALFCHEETAH.info({"dof": dof})
        assert run.performance == "distance"
        assert run.window == WindowSpec(kind="distance", start=200, distance=25.0)
        squat = HALFCHEETAH.info({"dof": dof, "task": "squat"})
        assert squat.performance == "height_rms"
        assert squat.window == WindowSpec(kind="fixed", start=250, length=550)
        assert squat.dt == run.dt == 0.05


def test_hc_default_run_is_the_6dof_model_unchanged():
    made = gymnasium.make(HC_ID).unwrapped
    assert isinstance(made, HalfCheetahRunEnv) and made.dof == 6
    assert isinstance(gymnasium.make(HC_ID, task="squat", dof=4).unwrapped, HalfCheetahSquatEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        base = mujoco.MjModel.from_xml_path(str(asset_path("half_cheetah.xml")))
    for field in ("body_mass", "body_inertia", "actuator_gear", "geom_size"):
        np.testing.assert_array_equal(getattr(made.model, field), getattr(base, field), err_msg=field)


# --------------------------------------------------------------------------------------------------
# halfcheetah: squat task
# --------------------------------------------------------------------------------------------------
def test_squat_targets_alternate_every_75_steps_starting_at_025():
    env = hc("squat", 6)
    observation, _ = env.reset(seed=0)
    torso = env.model.body("torso").id
    assert env.target[2] == 0.25
    assert observation[-1] == pytest.approx(env.data.xpos[torso, 2] - 0.25, abs=1e-15)
    np.testing.assert_allclose(env.target[:2], env.data.xpos[torso, :2])
    heights, errors = [], []
    for step in range(1, 301):
        observation, _, _, _, info = env.step(np.zeros(6))
        heights.append(info["target_height"])
        errors.append(info[SIGNALS_KEY]["task_error"])
        z = env.data.xpos[torso, 2]
        # task_error is against the target the step was scored on; the observation against the next one
        np.testing.assert_allclose(errors[-1], [z - heights[-1]], atol=1e-15)
        assert observation[-1] == pytest.approx(z - env.target[2], abs=1e-15)
        if step % 75 == 0:
            np.testing.assert_allclose(env.target[:2], env.data.xpos[torso, :2])
    assert heights == [0.25] * 75 + [0.7] * 75 + [0.25] * 75 + [0.7] * 75
    env.reset(seed=1)
    assert env.target[2] == 0.25 and env.steps == 0
    _, _, _, _, info = env.step(np.zeros(6))
    assert info["target_height"] == 0.25
    np.testing.assert_allclose(env.data.mocap_pos[0], env.target)


@pytest.mark.parametrize("dof", [2, 4, 6])
def test_squat_reward_formula(dof):
    env = hc("squat", dof)
    env.reset(seed=dof)
    model, data = env.model, env.data
    assert model.geom(1).name == "torso"  # the reference's geom_xmat[1]
    torso, head = model.body("torso").id, model.geom("head").id
    unhealthy_seen = 0
    for step, action in enumerate(np.random.default_rng(dof).uniform(-1, 1, (200, dof))):
        if step == 100:  # lift the robot so that its head is above 1 m: the unhealthy penalty applies
            data.qpos[1] += 0.6
            mujoco.mj_forward(model, data)
        target = env.target[2]
        _, reward, terminated, _, info = env.step(action)
        error = data.xpos[torso, 2] - target
        horizontal = abs(np.sum(np.array([0, 0, 1]) - data.geom_xmat[1][6:9]))
        healthy = 0.2 <= data.geom_xpos[head, 2] <= 1.0
        expected = (
            -5 * abs(error) - SQUAT_C[dof] * np.sum(action**2) - 0.1 * horizontal - (0 if healthy else 5)
        )
        assert reward == pytest.approx(expected, abs=1e-12)
        assert info["reward_unhealthy"] == (0.0 if healthy else -5.0)
        assert not terminated
        unhealthy_seen += not healthy
    assert unhealthy_seen > 0


def test_squat_observation_layout():
    env = hc("squat", 4)
    observation, _ = env.reset(seed=3)
    data = env.data
    assert observation.shape == (17,)
    np.testing.assert_array_equal(observation[:6], data.qpos[1:])
    np.testing.assert_array_equal(observation[6:13], data.qvel)
    np.testing.assert_array_equal(observation[13:16], data.geom_xmat[1][6:9])


# --------------------------------------------------------------------------------------------------
# fullcheetah: models
# --------------------------------------------------------------------------------------------------
def test_fc_default_model_matches_the_reference_numbers():
    env = FullCheetahEnv()
    model = env.model
    assert model.opt.timestep == 0.01 and env.frame_skip == 5
    assert model.nq == model.nv == 15 and model.nu == 12
    assert env.actuator_names == env.joint_names == FC_ACTUATORS
    assert tuple(f"{j}{s}" for s in "LR" for j in LEG) == FC_ACTUATORS
    assert [model.joint(j).name for j in range(3)] == ["rootx", "rootz", "rooty"]
    assert model.body_subtreemass[0] == pytest.approx(14.0, rel=1e-12)
    for side, y in (("L", 0.1), ("R", -0.1)):
        np.testing.assert_allclose(model.body(f"bthigh{side}").pos, [-0.5, y, 0])
        np.testing.assert_allclose(model.body(f"fthigh{side}").pos, [0.45, y, 0])
    torso, head = model.geom("torso"), model.geom("head")
    assert torso.type[0] == mujoco.mjtGeom.mjGEOM_BOX
    np.testing.assert_allclose(torso.size, [0.6, 0.2, 0.05])
    assert head.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE and head.size[0] == pytest.approx(0.146)
    np.testing.assert_allclose(head.pos, [0.55, 0, 0.15])
    assert model.geom("tail").type[0] == mujoco.mjtGeom.mjGEOM_CAPSULE
    for ear in ("earL", "earR"):
        assert model.geom(ear).type[0] == mujoco.mjtGeom.mjGEOM_BOX
    for i, name in enumerate(FC_ACTUATORS):
        joint_range, stiffness, damping, gear = HC_TABLE[name[:-1]]
        joint = model.joint(name)
        assert model.actuator_trnid[i, 0] == joint.id
        np.testing.assert_array_equal(joint.axis, [0, 1, 0])
        np.testing.assert_array_equal(model.actuator(i).gear, [gear, 0, 0, 0, 0, 0])
        np.testing.assert_array_equal(model.actuator(i).ctrlrange, [-1, 1])
        np.testing.assert_array_equal(joint.range, joint_range)
        assert joint.stiffness[0] == stiffness
        assert model.dof_damping[joint.dofadr[0]] == damping
        assert model.dof_armature[joint.dofadr[0]] == 0.1
    np.testing.assert_array_equal(model.geom("floor").friction, [0.4, 0.1, 0.1])
    # the two sides are mirror images about the x-z plane
    for name in LEG:
        left, right = model.body(f"{name}L"), model.body(f"{name}R")
        assert left.mass[0] == right.mass[0]


def test_fc_heavy_masses_gears_and_friction():
    model = FullCheetahEnv(body="heavy").model
    assert model.body_subtreemass[0] == pytest.approx(52.04, rel=1e-12)
    assert model.body("torso").mass[0] == pytest.approx(30 + 3 + 1 + 0.02 + 0.02)
    for side in "LR":
        for part, mass in zip(LEG, (3, 1, 0.5, 3, 1, 0.5), strict=True):
            assert model.body(f"{part}{side}").mass[0] == pytest.approx(mass, rel=1e-12)
    np.testing.assert_array_equal(model.actuator_gear[:, 0], HEAVY_GEARS * 2)
    np.testing.assert_array_equal(model.geom("floor").friction, [0.8, 0.1, 0.1])
    for name in FC_ACTUATORS:  # joint table as HalfCheetah's (heavy v3)
        joint_range, stiffness, damping, _ = HC_TABLE[name[:-1]]
        joint = model.joint(name)
        np.testing.assert_array_equal(joint.range, joint_range)
        assert joint.stiffness[0] == stiffness and model.dof_damping[joint.dofadr[0]] == damping
        assert model.qpos_spring[joint.qposadr[0]] == 0.0


@pytest.mark.parametrize(("body", "spring"), list(itertools.product(("default", "heavy"), DAMPING)))
@pytest.mark.parametrize("stiffness_scale", [1.0, 0.5, 2.5])
def test_fc_spring_presets_and_stiffness_scale(body, spring, stiffness_scale):
    model = FullCheetahEnv(body=body, spring=spring, stiffness_scale=stiffness_scale).model
    for name in FC_ACTUATORS:
        part = name[:-1]
        joint = model.joint(name)
        assert model.dof_damping[joint.dofadr[0]] == DAMPING[spring][LEG.index(part)]
        assert joint.stiffness[0] == pytest.approx(HC_TABLE[part][1] * stiffness_scale, rel=1e-15)
    assert model.jnt_stiffness[:3].tolist() == [0, 0, 0]  # the root joints stay free


def test_fc_info():
    info = FULLCHEETAH.info({})
    assert info.params == {
        "body": "default",
        "gait": "free",
        "target_speed": 0.0,
        "spring": "default",
        "stiffness_scale": 1.0,
    }
    assert info.actuator_names == info.joint_names == FC_ACTUATORS
    assert info.dt == 0.05 and info.performance == "distance" and info.tracked_site is None
    assert info.window == WindowSpec(kind="distance", start=200, distance=25.0)
    assert info.gymnasium_id == FC_ID
    env = FULLCHEETAH.make_env({"gait": "trot"})
    assert env.spec.id == FC_ID and env.spec.max_episode_steps == 1000
    assert isinstance(env.unwrapped, FullCheetahEnv) and env.unwrapped.gait == "trot"
    assert env.observation_space.shape == (29,) and env.action_space.shape == (12,)


# --------------------------------------------------------------------------------------------------
# fullcheetah: gait, reward, contacts
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("gait", "sign"), [("free", None), ("gallop", 1.0), ("trot", -1.0)])
def test_gait_mirroring_reaches_ctrl_signal_data_ctrl_and_ctrl_cost(gait, sign):
    env = FullCheetahEnv(gait=gait)
    env.reset(seed=0)
    gear = env.model.actuator_gear[:, 0]
    for action in np.random.default_rng(1).uniform(-1, 1, (20, 12)):
        given = action.copy()
        _, reward, _, _, info = env.step(action)
        np.testing.assert_array_equal(action, given)  # the caller's array is not overwritten
        ctrl = info[SIGNALS_KEY]["ctrl"]
        applied = action if sign is None else np.concatenate((action[:6], sign * action[:6]))
        np.testing.assert_array_equal(ctrl, applied)
        np.testing.assert_array_equal(env.data.ctrl, applied)
        if sign is not None:
            np.testing.assert_array_equal(ctrl[6:12], sign * ctrl[0:6])
            np.testing.assert_array_equal(ctrl[6:9], sign * ctrl[0:3])
        np.testing.assert_allclose(info[SIGNALS_KEY]["actuator_force"], gear * applied, rtol=1e-15)
        assert reward == pytest.approx(info["x_velocity"] - 0.1 * np.sum(applied**2), abs=1e-12)


def test_gallop_and_trot_ignore_the_right_half_of_the_policy_output():
    actions = np.random.default_rng(2).uniform(-1, 1, (30, 12))
    scrambled = actions.copy()
    scrambled[:, 6:] = np.random.default_rng(3).uniform(-1, 1, (30, 6))
    for gait in ("gallop", "trot"):
        env = FullCheetahEnv(gait=gait)
        first, second = rollout(env, 5, actions), rollout(env, 5, scrambled)
        for a, b in zip(first, second, strict=True):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("speed", [0.0, 3.0, 5])
def test_target_speed_reward(speed):
    env = FullCheetahEnv(gait="gallop", target_speed=speed, body="heavy")
    env.reset(seed=4)
    for action in np.random.default_rng(4).uniform(-1, 1, (30, 12)):
        x_before = env.data.qpos[0]
        _, reward, _, _, info = env.step(action)
        v = (env.data.qpos[0] - x_before) / 0.05
        applied = np.concatenate((action[:6], action[:6]))
        forward = v if speed == 0 else -abs(v - speed)
        assert info["x_velocity"] == pytest.approx(v, abs=1e-12)
        assert info["reward_forward"] == pytest.approx(forward, abs=1e-12)
        assert reward == pytest.approx(forward - 0.1 * np.sum(applied**2), abs=1e-12)


@pytest.mark.parametrize("body", ["default", "heavy"])
def test_contacts_become_one_when_the_feet_touch_the_ground(body):
    env = FullCheetahEnv(body=body)
    env.reset(seed=0)
    model, data = env.model, env.data
    data.qpos[1] += 0.5  # drop it from 0.5 m higher: no contact at first
    data.qvel[:] = 0
    mujoco.mj_forward(model, data)
    feet = [model.geom(name).id for name in ("bfootL", "ffootL", "bfootR", "ffootR")]
    floor = model.geom("floor").id
    history = []
    for _ in range(80):
        _, _, _, _, info = env.step(np.zeros(12))
        contacts = info[SIGNALS_KEY]["contacts"]
        assert contacts.shape == (4,) and contacts.dtype == np.float64
        touching = {int(g) for pair in data.contact.geom for g in pair if floor in pair}
        np.testing.assert_array_equal(contacts, [float(f in touching) for f in feet])
        history.append(contacts)
    history = np.array(history)
    np.testing.assert_array_equal(history[0], np.zeros(4))
    np.testing.assert_array_equal(history[-10:], np.ones((10, 4)))  # standing on all four feet


# --------------------------------------------------------------------------------------------------
# Signals for every parameter value, determinism, pickling
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("task", "dof"), HC_VARIANTS)
@pytest.mark.parametrize("mass_scale", [1.0, 2.0])
def test_hc_signals_for_every_variant(task, dof, mass_scale):
    params = {"task": task, "dof": dof, "mass_scale": mass_scale}
    check_agent_signals(HALFCHEETAH, params)
    env = HALFCHEETAH.make_env(params)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(dof))
    signals = info[SIGNALS_KEY]
    assert ("task_error" in signals) == (task == "squat")
    if task == "squat":
        assert signals["task_error"].shape == (1,)
    assert "contacts" not in signals


@pytest.mark.parametrize(
    ("body", "gait", "spring"),
    list(itertools.product(("default", "heavy"), ("free", "gallop", "trot"), DAMPING)),
)
def test_fc_signals_for_every_variant(body, gait, spring):
    check_agent_signals(FULLCHEETAH, {"body": body, "gait": gait, "spring": spring})


@pytest.mark.parametrize(("target_speed", "stiffness_scale"), [(3.0, 0.5), (5.0, 2.0), (0.0, 1e-3)])
def test_fc_signals_for_target_speed_and_stiffness(target_speed, stiffness_scale):
    params = {"target_speed": target_speed, "stiffness_scale": stiffness_scale}
    check_agent_signals(FULLCHEETAH, params)
    env = FULLCHEETAH.make_env(params)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(12))
    assert info[SIGNALS_KEY]["contacts"].shape == (4,)


@pytest.mark.parametrize(
    ("env_id", "params", "width"),
    [
        (HC_ID, {"task": "squat", "dof": 4}, 4),
        (HC_ID, {"dof": 2}, 2),
        (FC_ID, {"gait": "gallop", "target_speed": 3.0}, 12),
        (FC_ID, {"body": "heavy", "spring": "max"}, 12),
    ],
)
def test_same_seed_same_rollout(env_id, params, width):
    env = gymnasium.make(env_id, **params)
    actions = np.random.default_rng(9).uniform(-1, 1, (160, width))
    first, second = rollout(env, 42, actions), rollout(env, 42, actions)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)
    other = rollout(env, 43, actions)
    assert not np.allclose(first[0], other[0])


def test_envs_pass_the_gymnasium_checker_and_pickle():
    from gymnasium.utils.env_checker import check_env

    for env in (HalfCheetahSquatEnv(dof=2), FullCheetahEnv(gait="trot", body="heavy")):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # unbounded Box observation spaces warn, as for v5
            check_env(env, skip_render_check=True)
    clone = pickle.loads(pickle.dumps(FullCheetahEnv(gait="trot", spring="min", stiffness_scale=0.5)))
    assert (clone.gait, clone.spring, clone.stiffness_scale) == ("trot", "min", 0.5)
    assert clone.model.dof_damping[clone.model.joint("bthighL").dofadr[0]] == 7.5
    squat = pickle.loads(pickle.dumps(HalfCheetahSquatEnv(dof=4, mass_scale=2.0)))
    assert squat.dof == 4 and squat.model.body_subtreemass[0] == pytest.approx(28.0, rel=1e-12)


# --------------------------------------------------------------------------------------------------
# Registration and invalid parameters
# --------------------------------------------------------------------------------------------------
def test_ids_are_registered_and_the_hook_registers_both_agents():
    for env_id, module in ((HC_ID, "halfcheetah"), (FC_ID, "fullcheetah")):
        spec = gymnasium.spec(env_id)
        assert spec.max_episode_steps == 1000
        assert spec.entry_point == f"synbench_mujoco.{module}:make_gymnasium_env"
        assert synbench_mujoco.GYMNASIUM_IDS[env_id] == (spec.entry_point, 1000)
    manager = pluggy.PluginManager(synbench.hookspecs.PROJECT)
    manager.add_hookspecs(synbench.hookspecs)
    manager.register(synbench_mujoco, name="mujoco")
    registered = []
    manager.hook.register_agents(register=registered.append)
    assert HALFCHEETAH in registered and FULLCHEETAH in registered


INVALID = [
    (HALFCHEETAH, HC_ID, {"dof": 5}, r"'dof'.*valid: one of 2, 4, 6"),
    (HALFCHEETAH, HC_ID, {"dof": "6"}, r"'dof'.*valid: one of 2, 4, 6"),
    (HALFCHEETAH, HC_ID, {"task": "jump"}, r"'task'.*valid: one of 'run', 'squat'"),
    (FULLCHEETAH, FC_ID, {"gait": "canter"}, r"'gait'.*valid: one of 'free', 'gallop', 'trot'"),
    (
        FULLCHEETAH,
        FC_ID,
        {"spring": "huge"},
        r"'spring'.*valid: one of 'min', 'less', 'default', 'more', 'max'",
    ),
    (FULLCHEETAH, FC_ID, {"stiffness_scale": 0}, r"'stiffness_scale'.*valid: > 0"),
    (FULLCHEETAH, FC_ID, {"stiffness_scale": -1.0}, r"'stiffness_scale'.*valid: > 0"),
    (FULLCHEETAH, FC_ID, {"body": "light"}, r"'body'.*valid: one of 'default', 'heavy'"),
    (FULLCHEETAH, FC_ID, {"target_speed": -1.0}, r"'target_speed'.*valid: >= 0"),
    (FULLCHEETAH, FC_ID, {"speed": 3.0}, r"unknown parameter 'speed'.*Valid parameters: body, gait, spring"),
]


@pytest.mark.parametrize(("agent", "env_id", "params", "message"), INVALID)
def test_invalid_parameters_are_refused_listing_the_valid_values(agent, env_id, params, message):
    with pytest.raises(InvalidParameterError, match=message):
        agent.info(params)
    with pytest.raises(InvalidParameterError, match=message):
        agent.make_env(params)
    with pytest.raises(InvalidParameterError, match=message):
        gymnasium.make(env_id, **params)


def test_direct_constructors_refuse_invalid_values():
    with pytest.raises(ValueError, match="gait must be one of"):
        FullCheetahEnv(gait="canter")
    with pytest.raises(ValueError, match="spring must be one of"):
        FullCheetahEnv(spring="huge")
    with pytest.raises(ValueError, match="stiffness_scale must be"):
        FullCheetahEnv(stiffness_scale=0.0)
    with pytest.raises(KeyError):
        HalfCheetahRunEnv(dof=5)
