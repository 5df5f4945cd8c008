"""synbench_mujoco's ant agent on real MuJoCo: model numbers (original-code.md §4.8), tasks, signals."""

from __future__ import annotations

import copy
import math
import pickle
import warnings

import gymnasium
import mujoco
import numpy as np
import pluggy
import pytest
import synbench_mujoco
from synbench_mujoco.ant import (
    ACTUATOR_NAMES,
    ANT,
    FOOT_GEOMS,
    VALID_COMBINATIONS,
    AntRunEnv,
    AntSquatEnv,
    ant_spec,
)

import synbench.hookspecs
from synbench import InvalidParameterError
from synbench.api import REQUIRED_SIGNALS, SIGNALS_KEY, Agent, WindowSpec
from synbench.testing import check_agent_signals

ENV_ID = "synbench/Ant-v0"
DEG = math.pi / 180.0
GEARS = {"hip": 80.0, "ankle": 100.0}
ANKLE_RANGES = {1: (10.0, 50.0), 2: (-50.0, -10.0), 3: (-50.0, -10.0), 4: (10.0, 50.0)}  # degrees
ANKLE_AXES = {1: (-1, 1, 0), 2: (1, 1, 0), 3: (-1, 1, 0), 4: (1, 1, 0)}
VARIANTS = [{"task": t, "limbs": b} for t, b in VALID_COMBINATIONS]
VARIANT_IDS = [f"{t}-{b}" for t, b in VALID_COMBINATIONS]
VALID_COMBOS_MESSAGE = (
    r"valid combinations: \(task='run', limbs='regular'\), \(task='squat', limbs='regular'\), "
    r"\(task='squat', limbs='redundant'\)"
)


def make(task: str, limbs: str = "regular"):
    return AntRunEnv() if task == "run" else AntSquatEnv(limbs=limbs)


def capsule_mass(radius: float, length: float, density: float = 5.0) -> float:
    return density * (math.pi * radius**2 * length + 4.0 / 3.0 * math.pi * radius**3)


def settle(env, steps: int = 100, seed: int = 0) -> None:
    env.reset(seed=seed)
    for _ in range(steps):
        env.step(np.zeros(8))


def contacts_by_loop(env) -> np.ndarray:
    """Foot contacts recomputed contact by contact, the slow way."""
    model, data = env.model, env.data
    floor = model.geom("floor").id
    feet = [model.geom(name).id for name in FOOT_GEOMS]
    result = np.zeros(4)
    for i in range(data.ncon):
        contact = data.contact[i]
        pair = {int(contact.geom1), int(contact.geom2)}
        if floor in pair and contact.dist < contact.includemargin:
            for k, foot in enumerate(feet):
                if foot in pair:
                    result[k] = 1.0
    return result


def contact_forces_after(env) -> np.ndarray:
    shadow = copy.copy(env.data)
    mujoco.mj_rnePostConstraint(env.model, shadow)
    return shadow.cfrc_ext.copy()


def z_row(quaternion) -> np.ndarray:
    matrix = np.zeros(9)
    unit = np.asarray(quaternion, float) / np.linalg.norm(quaternion)
    mujoco.mju_quat2Mat(matrix, unit)
    return matrix[6:9]


# --------------------------------------------------------------------------------------------------
# Wiring and info
# --------------------------------------------------------------------------------------------------
def test_gymnasium_id_and_hook_register_the_agent():
    spec = gymnasium.spec(ENV_ID)
    assert spec.max_episode_steps == 1000
    assert spec.entry_point == "synbench_mujoco.ant:make_gymnasium_env"
    assert synbench_mujoco.GYMNASIUM_IDS[ENV_ID] == ("synbench_mujoco.ant:make_gymnasium_env", 1000)
    manager = pluggy.PluginManager(synbench.hookspecs.PROJECT)
    manager.add_hookspecs(synbench.hookspecs)
    manager.register(synbench_mujoco, name="mujoco")
    registered = []
    manager.hook.register_agents(register=registered.append)
    assert ANT in registered
    assert isinstance(ANT, Agent)


@pytest.mark.parametrize(
    ("params", "performance", "window"),
    [
        ({}, "distance", WindowSpec(kind="distance", start=300, distance=50.0)),
        ({"task": "squat"}, "height_rms", WindowSpec(kind="fixed", start=250, length=550)),
        (
            {"task": "squat", "limbs": "redundant"},
            "height_rms",
            WindowSpec(kind="fixed", start=250, length=550),
        ),
    ],
)
def test_agent_info(params, performance, window):
    info = ANT.info(params)
    assert info.name == "ant"
    assert info.params == {"task": "run", "limbs": "regular", "contact_forces": "mujoco", **params}
    assert info.actuator_names == (
        "hip_1",
        "ankle_1",
        "hip_2",
        "ankle_2",
        "hip_3",
        "ankle_3",
        "hip_4",
        "ankle_4",
    )
    assert info.joint_names == info.actuator_names
    assert info.dt == 0.05
    assert info.performance == performance
    assert info.window == window
    assert info.tracked_site is None
    assert info.gymnasium_id == ENV_ID
    # 50 m is the reference's D = 1000 (Σ v over steps) at dt 0.05 s.
    assert WindowSpec(kind="distance", start=300, distance=1000 * info.dt) == ANT.info({}).window
    env = ANT.make_env(params)
    assert env.unwrapped.actuator_names == info.actuator_names
    assert env.unwrapped.joint_names == info.joint_names
    assert env.unwrapped.dt == pytest.approx(info.dt, abs=1e-15)
    assert env.action_space.shape == (8,)
    env.close()


# --------------------------------------------------------------------------------------------------
# The model
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("task", "limbs"), VALID_COMBINATIONS, ids=VARIANT_IDS)
def test_model_numbers(task, limbs):
    env = make(task, limbs)
    model = env.model
    assert model.opt.timestep == 0.01
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert env.frame_skip == 5
    assert model.nq == 15 and model.nv == 14 and model.nu == 8
    # Gears and ctrl ranges, actuator k driving joint ACTUATOR_NAMES[k].
    for i, name in enumerate(ACTUATOR_NAMES):
        assert model.actuator(i).name == name
        assert model.actuator_trnid[i, 0] == model.joint(name).id
        np.testing.assert_array_equal(model.actuator_gear[i], [GEARS[name.split("_")[0]], 0, 0, 0, 0, 0])
        np.testing.assert_array_equal(model.actuator_ctrlrange[i], [-1.0, 1.0])
        dof = model.joint(name).dofadr[0]
        assert model.dof_armature[dof] == 1.0 and model.dof_damping[dof] == 1.0
    # Torso: sphere r 0.25, mass 3, starting at z = 1.4 on a free joint.
    torso = model.body("torso")
    assert torso.mass[0] == 3.0
    np.testing.assert_array_equal(model.geom("torso_geom").size, [0.25, 0, 0])
    assert model.geom("torso_geom").type[0] == mujoco.mjtGeom.mjGEOM_SPHERE
    np.testing.assert_array_equal(env.init_qpos[:7], [0, 0, 1.4, 1, 0, 0, 0])
    assert model.jnt_type[model.joint("root").id] == mujoco.mjtJoint.mjJNT_FREE
    # Legs: capsules r 0.08, 0.2·√2 (aux) + 0.2·√2 (upper) + 0.9·√2 (lower, ≈ 1.27 m), density 5.
    for leg, (aux, upper, lower) in enumerate(
        [
            ("aux_1_geom", "left_leg_geom", "left_ankle_geom"),
            ("aux_2_geom", "right_leg_geom", "right_ankle_geom"),
            ("aux_3_geom", "back_leg_geom", "third_ankle_geom"),
            ("aux_4_geom", "rightback_leg_geom", "fourth_ankle_geom"),
        ],
        start=1,
    ):
        assert lower == FOOT_GEOMS[leg - 1]
        for geom, length in (
            (aux, 0.2 * math.sqrt(2)),
            (upper, 0.2 * math.sqrt(2)),
            (lower, 0.9 * math.sqrt(2)),
        ):
            size = model.geom(geom).size
            assert size[0] == pytest.approx(0.08, abs=1e-15)
            assert 2 * size[1] == pytest.approx(length, rel=1e-12), geom
            body = model.geom_bodyid[model.geom(geom).id]
            assert model.body_mass[body] == pytest.approx(capsule_mass(0.08, length), rel=1e-12), geom
        assert 2 * model.geom(lower).size[1] == pytest.approx(1.27, abs=0.005)
    np.testing.assert_array_equal(model.geom("left_ankle_geom").friction, [1.0, 0.5, 0.5])
    total = 3.0 + 4 * (2 * capsule_mass(0.08, 0.2 * math.sqrt(2)) + capsule_mass(0.08, 0.9 * math.sqrt(2)))
    assert model.body_subtreemass[0] == pytest.approx(total, rel=1e-12)


@pytest.mark.parametrize(("task", "limbs"), VALID_COMBINATIONS, ids=VARIANT_IDS)
def test_joint_axes_and_ranges_per_limbs(task, limbs):
    model = make(task, limbs).model
    for leg in range(1, 5):
        hip, ankle = model.joint(f"hip_{leg}"), model.joint(f"ankle_{leg}")
        ankle_axis = np.array(ANKLE_AXES[leg]) / math.sqrt(2)
        np.testing.assert_allclose(ankle.axis, ankle_axis, atol=1e-15)
        np.testing.assert_allclose(ankle.range, np.array(ANKLE_RANGES[leg]) * DEG, rtol=1e-15)
        assert bool(model.jnt_limited[hip.id]) and bool(model.jnt_limited[ankle.id])
        if limbs == "regular":  # hips about the vertical axis, ±20°
            np.testing.assert_array_equal(hip.axis, [0.0, 0.0, 1.0])
            np.testing.assert_allclose(hip.range, [-20 * DEG, 20 * DEG], rtol=1e-15)
        else:  # hips about the ankle's horizontal axis, [0, 30]° or [-30, 0]° with the ankle's sign
            np.testing.assert_allclose(hip.axis, ankle_axis, atol=1e-15)
            assert hip.axis[2] == 0.0
            expected = (0.0, 30.0) if ANKLE_RANGES[leg][0] > 0 else (-30.0, 0.0)
            np.testing.assert_allclose(hip.range, np.array(expected) * DEG, rtol=1e-15)


def test_squat_model_is_the_run_model_plus_a_massless_mocap_target():
    run, squat = AntRunEnv().model, AntSquatEnv().model
    assert run.nbody == 14 and squat.nbody == 15 and squat.nmocap == 1 and run.nmocap == 0
    target = squat.body("target")
    assert target.mass[0] == 0.0 and squat.body_geomnum[target.id] == 0
    for field in (
        "body_mass",
        "body_inertia",
        "body_pos",
        "jnt_axis",
        "jnt_range",
        "geom_size",
        "actuator_gear",
    ):
        ours = getattr(squat, field)[: getattr(run, field).shape[0]]
        np.testing.assert_array_equal(ours, getattr(run, field), err_msg=field)


def test_run_with_redundant_limbs_cannot_be_built_by_spec_either():
    with pytest.raises(InvalidParameterError, match=VALID_COMBOS_MESSAGE):
        ant_spec("run", "redundant")


# --------------------------------------------------------------------------------------------------
# Squat target
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("limbs", "high"), [("regular", 1.2), ("redundant", 1.3)])
def test_squat_target_alternates_every_75_steps(limbs, high):
    env = AntSquatEnv(limbs=limbs)
    observation, _ = env.reset(seed=4)
    np.testing.assert_array_equal(env.target, [env.data.qpos[0], env.data.qpos[1], high])
    np.testing.assert_array_equal(observation[-3:], env.data.qpos[0:3] - env.target)
    heights, torso_xy = [], []
    for step in range(320):
        target_before = env.target
        observation, _, terminated, _, info = env.step(np.zeros(8))
        assert not terminated
        np.testing.assert_array_equal(info["target"], target_before)  # scored against the pre-flip target
        heights.append(info["target"][2])
        torso_xy.append(env.data.qpos[0:2].copy())
        error = info[SIGNALS_KEY]["task_error"]
        assert error.shape == (1,)
        assert error[0] == env.data.qpos[2] - info["target"][2]
        np.testing.assert_array_equal(observation[-3:], env.data.qpos[0:3] - env.target)
        if (step + 1) % 75 == 0:  # the flip: x, y of the torso after this step
            np.testing.assert_array_equal(env.target[0:2], torso_xy[-1])
        else:
            np.testing.assert_array_equal(env.target, info["target"])
    expected = ([high] * 75 + [0.3] * 75) * 2 + [high] * 20
    np.testing.assert_array_equal(heights, expected)
    assert env.steps == 320
    np.testing.assert_array_equal(env.data.mocap_pos[0], env.target)
    env.reset(seed=4)  # a reset restarts the cycle at the high target
    assert env.steps == 0 and env.target[2] == high


# --------------------------------------------------------------------------------------------------
# Rewards, health, contacts
# --------------------------------------------------------------------------------------------------
def test_run_reward_formula_on_a_hand_set_state():
    env = AntRunEnv()
    settle(env)  # all four feet on the floor: contact forces are non-zero
    env.data.qvel[0:3] = (0.8, -0.1, 0.05)
    action = np.array([0.5, -0.25, 1.0, 0.0, -0.75, 0.3, 0.1, -1.0])
    x_before = env.data.qpos[0]
    _, reward, terminated, _, info = env.step(action)
    v_x = (env.data.qpos[0] - x_before) / 0.05
    forces = np.clip(contact_forces_after(env), -1.0, 1.0)
    contact_cost = 5e-4 * np.sum(forces**2)
    assert contact_cost > 0.0
    assert 0.26 <= env.data.qpos[2] <= 1.5
    expected = v_x - 0.5 * np.sum(action**2) - contact_cost
    assert reward == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert info["reward_forward"] == pytest.approx(v_x, rel=1e-12)
    assert info["reward_ctrl"] == pytest.approx(-0.5 * np.sum(action**2), rel=1e-12)
    assert info["reward_contact"] == pytest.approx(-contact_cost, rel=1e-12)
    assert info["reward_unhealthy"] == 0.0 and info["is_healthy"] and not terminated


@pytest.mark.parametrize(
    ("limbs", "distance_weight", "contact_weight", "horizontal_weight"),
    [("regular", 5.0, 0.005, 1.0), ("redundant", 10.0, 0.1, 10.0)],
)
def test_squat_reward_formula_on_a_hand_set_state(limbs, distance_weight, contact_weight, horizontal_weight):
    env = AntSquatEnv(limbs=limbs)
    settle(env, steps=60)
    angle = 0.3  # tilt the torso about x
    env.data.qpos[3:7] = (math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0)
    action = np.array([0.2, 0.9, -0.4, -0.9, 0.6, -0.1, 0.0, 1.0])
    target = env.target
    _, reward, _, _, info = env.step(action)
    torso = env.data.qpos[0:3]
    count = np.count_nonzero(np.clip(contact_forces_after(env), -1.0, 1.0))
    assert count > 0
    horizontal = abs(np.sum(np.array([0.0, 0.0, 1.0]) - z_row(env.data.qpos[3:7])))
    assert horizontal > 0.01
    expected = (
        -distance_weight * np.linalg.norm(torso - target)
        - 0.1 * np.sum(action**2)
        + contact_weight * count
        - horizontal_weight * horizontal
    )
    assert info["is_healthy"]
    assert reward == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert info["reward_contact"] == pytest.approx(contact_weight * count, rel=1e-12)  # a bonus
    assert info["reward_horizontal"] == pytest.approx(-horizontal_weight * horizontal, rel=1e-12)
    assert info["reward_distance"] == pytest.approx(
        -distance_weight * np.linalg.norm(torso - target), rel=1e-12
    )


def test_horizontal_penalty_closed_form():
    env = AntSquatEnv()
    env.reset(seed=0)
    env.data.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
    assert env.horizontal_penalty() == 0.0
    for angle in (0.3, -0.7, 1.2):  # about x: R[2, :] = (0, sin θ, cos θ)
        env.data.qpos[3:7] = (math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0)
        assert env.horizontal_penalty() == pytest.approx(
            abs(1 - math.sin(angle) - math.cos(angle)), abs=1e-14
        )
    # about y by θ: R[2, :] = (−sin θ, 0, cos θ); a non-unit quaternion is normalised first
    env.data.qpos[3:7] = 1.1 * np.array((math.cos(0.25), 0.0, math.sin(0.25), 0.0))
    assert env.horizontal_penalty() == pytest.approx(abs(1 + math.sin(0.5) - math.cos(0.5)), abs=1e-14)


@pytest.mark.parametrize(
    ("task", "limbs", "low", "high"),
    [("run", "regular", 0.26, 1.5), ("squat", "regular", 0.26, 2.0), ("squat", "redundant", 0.2, 2.0)],
)
def test_healthy_range_per_variant(task, limbs, low, high):
    env = make(task, limbs)
    env.reset(seed=0)
    for z, healthy in (
        (low, True),
        (high, True),
        (low - 1e-9, False),
        (high + 1e-9, False),
        (0.23, low < 0.23),
    ):
        env.data.qpos[2] = z
        assert env.is_healthy() is healthy, z
    env.data.qpos[2] = float("nan")
    assert env.is_healthy() is False


@pytest.mark.parametrize(("task", "limbs"), VALID_COMBINATIONS, ids=VARIANT_IDS)
def test_unhealthy_step_costs_five_and_does_not_terminate(task, limbs):
    env = make(task, limbs)
    rewards = {}
    for z in (1.45, 2.3):  # in the air either way: no contact forces
        env.reset(seed=0)
        env.data.qpos[2] = z
        env.data.qvel[:] = 0.0
        _, reward, terminated, truncated, info = env.step(np.zeros(8))
        assert not terminated and not truncated
        assert not np.any(contact_forces_after(env))
        assert info["reward_contact"] == 0.0
        rewards[z] = (reward, info)
    (_, low_info), (high_reward, high_info) = rewards[1.45], rewards[2.3]
    assert low_info["reward_unhealthy"] == 0.0 and low_info["is_healthy"]
    assert high_info["reward_unhealthy"] == -5.0 and not high_info["is_healthy"]
    if task == "run":
        assert high_reward == pytest.approx(high_info["reward_forward"] - 5.0, abs=1e-12)
    else:
        assert high_reward == pytest.approx(
            high_info["reward_distance"] + high_info["reward_horizontal"] - 5.0, abs=1e-12
        )


@pytest.mark.parametrize(("task", "limbs"), VALID_COMBINATIONS, ids=VARIANT_IDS)
def test_contacts_are_zero_in_the_air_and_one_once_settled(task, limbs):
    env = make(task, limbs)
    env.reset(seed=2)
    history = []
    for _ in range(200):
        _, _, _, _, info = env.step(np.zeros(8))
        contacts = info[SIGNALS_KEY]["contacts"]
        assert contacts.shape == (4,) and contacts.dtype == np.float64
        assert set(np.unique(contacts)) <= {0.0, 1.0}
        np.testing.assert_array_equal(contacts, contacts_by_loop(env))
        history.append(contacts)
    np.testing.assert_array_equal(history[0], np.zeros(4))  # dropped from 1.4 m: still in the air
    # it sinks onto its feet within 60 to 140 steps (seeds 0..5), then rests on all four
    np.testing.assert_array_equal(np.array(history[160:]), np.ones((40, 4)))
    assert env.data.qpos[2] == pytest.approx(0.32, abs=0.01)  # resting on the four feet
    # each foot's lower-leg body carries its contact force
    cfrc = contact_forces_after(env)
    for name in FOOT_GEOMS:
        assert np.any(cfrc[env.model.geom_bodyid[env.model.geom(name).id]])


# --------------------------------------------------------------------------------------------------
# Observation, signals, determinism
# --------------------------------------------------------------------------------------------------
def test_observations():
    run = AntRunEnv()
    observation, _ = run.reset(seed=1)
    assert observation.shape == run.observation_space.shape == (27,)
    observation, *_ = run.step(np.full(8, 0.3))
    np.testing.assert_array_equal(observation, np.concatenate((run.data.qpos[2:], run.data.qvel)))
    assert observation[13] == run.data.qvel[0]  # the reference's x_speed_index
    squat = AntSquatEnv(limbs="redundant")
    observation, _ = squat.reset(seed=1)
    assert observation.shape == squat.observation_space.shape == (33,)
    observation, *_ = squat.step(np.full(8, 0.3))
    expected = np.concatenate(
        (
            squat.data.qpos[2:],
            squat.data.qvel,
            z_row(squat.data.qpos[3:7]),
            squat.data.qpos[0:3] - squat.target,
        )
    )
    np.testing.assert_allclose(observation, expected, rtol=0, atol=1e-15)


def test_reset_noise_as_the_reference():
    env = AntRunEnv()
    env.reset(seed=7)
    rng = np.random.default_rng(7)
    np.testing.assert_array_equal(env.data.qpos, env.init_qpos + rng.uniform(-0.1, 0.1, 15))
    np.testing.assert_array_equal(env.data.qvel, 0.1 * rng.standard_normal(14))


@pytest.mark.parametrize("params", VARIANTS, ids=VARIANT_IDS)
def test_check_agent_signals(params):
    check_agent_signals(ANT, params, steps=10)
    env = ANT.make_env(params)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(8))
    signals = info[SIGNALS_KEY]
    assert set(REQUIRED_SIGNALS) <= set(signals)
    assert signals["contacts"].shape == (4,)
    assert ("task_error" in signals) == (params["task"] == "squat")
    env.close()


def rollout(env, seed: int, actions: np.ndarray):
    observation, _ = env.reset(seed=seed)
    observations, rewards, signals = [observation], [], []
    for action in actions:
        observation, reward, _, _, info = env.step(action)
        observations.append(observation)
        rewards.append(reward)
        signals.append(np.concatenate([np.atleast_1d(v) for v in info[SIGNALS_KEY].values()]))
    return np.array(observations), np.array(rewards), np.array(signals)


@pytest.mark.parametrize("params", VARIANTS, ids=VARIANT_IDS)
def test_same_seed_same_rollout(params):
    actions = np.random.default_rng(5).uniform(-1, 1, size=(160, 8))
    env = ANT.make_env(params)
    first, second = rollout(env, 9, actions), rollout(env, 9, actions)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)
    other = rollout(env, 10, actions)
    assert not np.allclose(first[0], other[0])


def test_env_checker_and_pickle():
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # unbounded Box observation spaces warn
        check_env(AntSquatEnv(limbs="redundant"), skip_render_check=True)
    clone = pickle.loads(pickle.dumps(AntSquatEnv(limbs="redundant")))
    assert clone.limbs == "redundant" and clone.high_height == 1.3
    assert clone.model.joint("hip_1").range[1] == pytest.approx(30 * DEG)


# --------------------------------------------------------------------------------------------------
# Invalid parameters
# --------------------------------------------------------------------------------------------------
def test_run_with_redundant_limbs_is_refused():
    params = {"task": "run", "limbs": "redundant"}
    for call in (ANT.info, ANT.make_env):
        with pytest.raises(
            InvalidParameterError, match=r"agent 'ant': limbs='redundant'.*" + VALID_COMBOS_MESSAGE
        ):
            call(params)
    with pytest.raises(InvalidParameterError, match=VALID_COMBOS_MESSAGE):
        ANT.info({"limbs": "redundant"})  # task defaults to run
    with pytest.raises(InvalidParameterError, match=VALID_COMBOS_MESSAGE):
        gymnasium.make(ENV_ID, task="run", limbs="redundant")


@pytest.mark.parametrize("task", ["walk", "Run", "", 1, None])
def test_invalid_task_is_refused_with_the_valid_values(task):
    message = r"agent 'ant'.*invalid value .* for parameter 'task'; valid: one of 'run', 'squat'"
    with pytest.raises(InvalidParameterError, match=message):
        ANT.info({"task": task})
    with pytest.raises(InvalidParameterError, match=message):
        ANT.make_env({"task": task})
    with pytest.raises(InvalidParameterError, match=message):
        gymnasium.make(ENV_ID, task=task)


def test_invalid_limbs_and_unknown_parameters_are_refused():
    with pytest.raises(InvalidParameterError, match=r"'limbs'; valid: one of 'regular', 'redundant'"):
        gymnasium.make(ENV_ID, task="squat", limbs="extra")
    with pytest.raises(
        InvalidParameterError,
        match=r"unknown parameter 'limb'.*Valid parameters: contact_forces, limbs, task",
    ):
        gymnasium.make(ENV_ID, limb="redundant")


@pytest.mark.parametrize("params", [{"task": "run"}, {"task": "squat", "limbs": "redundant"}])
def test_contact_forces_zero_reproduces_the_thesis_mujoco_2_rewards(params):
    """MuJoCo 2.0's cfrc_ext was all zeros: with contact_forces='zero' the contact term vanishes."""
    import gymnasium

    rewards = {}
    for mode in ("mujoco", "zero"):
        env = gymnasium.make("synbench/Ant-v0", contact_forces=mode, **params)
        env.reset(seed=0)
        for _ in range(120):  # the ant drops and rests on the floor
            _, _, _, _, info = env.step(np.zeros(8))
        rewards[mode] = info
    assert rewards["zero"]["reward_contact"] == 0.0
    assert rewards["mujoco"]["reward_contact"] != 0.0
