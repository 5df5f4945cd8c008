"""synbench_mujoco's halfcheetah agent on real MuJoCo: model numbers, signals, exact work, parity with v5."""

from __future__ import annotations

import copy
import importlib
import importlib.metadata
import os
import pickle
import subprocess
import sys
import warnings

import gymnasium
import mujoco
import numpy as np
import pluggy
import pytest
import synbench_mujoco
from synbench_mujoco.halfcheetah import ACTUATOR_NAMES, HALFCHEETAH, HalfCheetahRunEnv
from synbench_mujoco.model import asset_path, load_spec, scale_mass

import synbench.hookspecs
from synbench import InvalidParameterError
from synbench.api import REQUIRED_SIGNALS, SIGNALS_KEY, Agent, AgentInfo, WindowSpec

ENV_ID = "synbench/HalfCheetah-v0"

# reference/original-code.md §4.1
THESIS_JOINTS = {  # name: (range, stiffness, damping, gear)
    "bthigh": ((-0.52, 1.05), 240.0, 6.0, 120.0),
    "bshin": ((-0.785, 0.785), 180.0, 4.5, 90.0),
    "bfoot": ((-0.4, 0.785), 120.0, 3.0, 60.0),
    "fthigh": ((-1.0, 0.7), 180.0, 4.5, 120.0),
    "fshin": ((-1.2, 0.87), 120.0, 3.0, 60.0),
    "ffoot": ((-0.5, 0.5), 60.0, 1.5, 30.0),
}


@pytest.fixture(autouse=True)
def _in_tmp_path(tmp_path, monkeypatch):
    # MuJoCo appends its compiler warnings (Gymnasium's XML uses the deprecated settotalmass) to
    # MUJOCO_LOG.TXT in the working directory: keep that file out of the checkout.
    monkeypatch.chdir(tmp_path)


@pytest.fixture
def env() -> HalfCheetahRunEnv:
    env = HalfCheetahRunEnv()
    yield env
    env.close()


def random_actions(n: int, seed: int = 0, scale: float = 1.0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-scale, scale, size=(n, 6))


def gymnasium_v5() -> gymnasium.Env:
    with warnings.catch_warnings():  # Gymnasium's own XML still uses the deprecated settotalmass
        warnings.simplefilter("ignore")
        return gymnasium.make("HalfCheetah-v5")


# --------------------------------------------------------------------------------------------------
# Plugin wiring
# --------------------------------------------------------------------------------------------------
def test_importing_the_plugin_builds_nothing_and_imports_no_mujoco():
    code = (
        "import sys, gymnasium, synbench_mujoco\n"
        "assert 'mujoco' not in sys.modules, 'mujoco imported'\n"
        "assert 'synbench_mujoco.halfcheetah' not in sys.modules\n"
        f"assert {ENV_ID!r} in gymnasium.registry\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_importing_twice_registers_once_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        importlib.reload(synbench_mujoco)
        synbench_mujoco.register_gymnasium_ids()
    spec = gymnasium.spec(ENV_ID)
    assert spec.max_episode_steps == 1000
    assert spec.entry_point == "synbench_mujoco.halfcheetah:make_gymnasium_env"


def test_entry_point_and_hook_register_the_agent():
    entry_points = importlib.metadata.entry_points(group="synbench")
    assert {ep.name: ep.value for ep in entry_points}["mujoco"] == "synbench_mujoco"
    manager = pluggy.PluginManager(synbench.hookspecs.PROJECT)
    manager.add_hookspecs(synbench.hookspecs)
    manager.register(synbench_mujoco, name="mujoco")
    manager.check_pending()
    registered = []
    manager.hook.register_agents(register=registered.append)
    assert HALFCHEETAH in registered
    assert isinstance(HALFCHEETAH, Agent)


def test_agent_info():
    info = HALFCHEETAH.info({})
    assert isinstance(info, AgentInfo)
    assert info.name == HALFCHEETAH.name == "halfcheetah"
    assert info.params == {"mass_scale": 1.0, "dof": 6, "task": "run"}
    assert info.actuator_names == ("bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot")
    assert info.joint_names == info.actuator_names
    assert info.dt == 0.05
    assert info.performance == "distance"
    assert info.window == WindowSpec(kind="distance", start=200, distance=25.0)
    assert info.tracked_site is None
    assert info.gymnasium_id == ENV_ID
    assert HALFCHEETAH.info({"mass_scale": 2.0}).params == {"mass_scale": 2.0, "dof": 6, "task": "run"}
    assert [p.name for p in HALFCHEETAH.parameters()] == ["mass_scale", "dof", "task"]


def test_agent_info_matches_the_model(env):
    info = HALFCHEETAH.info({})
    assert env.actuator_names == info.actuator_names
    assert env.joint_names == info.joint_names
    assert env.dt == pytest.approx(info.dt, abs=1e-15)
    assert env.metadata["render_fps"] == 20


# --------------------------------------------------------------------------------------------------
# The model
# --------------------------------------------------------------------------------------------------
def test_model_matches_the_thesis_numbers(env):
    model = env.model
    assert model.opt.timestep == 0.01
    assert env.frame_skip == 5
    assert model.nq == 9 and model.nv == 9 and model.nu == 6
    assert model.body_subtreemass[0] == pytest.approx(14.0, rel=1e-12)
    for i, name in enumerate(ACTUATOR_NAMES):
        joint_range, stiffness, damping, gear = THESIS_JOINTS[name]
        actuator, joint = model.actuator(i), model.joint(name)
        assert actuator.name == name
        assert model.actuator_trnid[i, 0] == joint.id
        np.testing.assert_array_equal(actuator.gear, [gear, 0, 0, 0, 0, 0])
        np.testing.assert_array_equal(actuator.ctrlrange, [-1.0, 1.0])
        assert bool(actuator.ctrllimited)
        np.testing.assert_array_equal(joint.range, joint_range)
        assert joint.stiffness[0] == stiffness
        assert model.dof_damping[joint.dofadr[0]] == damping
        assert model.dof_armature[joint.dofadr[0]] == 0.1
    np.testing.assert_array_equal(model.geom_friction[0], [0.4, 0.1, 0.1])


def test_spec_compiles_to_the_model_of_the_xml_file():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from_file = mujoco.MjModel.from_xml_path(str(asset_path("half_cheetah.xml")))
    from_spec = load_spec("half_cheetah.xml").compile()
    for field in ("body_mass", "body_inertia", "body_ipos", "body_iquat", "actuator_gear", "dof_M0"):
        np.testing.assert_array_equal(getattr(from_spec, field), getattr(from_file, field), err_msg=field)


def test_mass_scale_two_doubles_every_mass_and_inertia_and_keeps_the_gears(env):
    heavy = HalfCheetahRunEnv(mass_scale=2.0).model
    light = env.model
    assert light.body_subtreemass[0] == pytest.approx(14.0, rel=1e-12)
    assert heavy.body_subtreemass[0] == pytest.approx(28.0, rel=1e-12)
    np.testing.assert_allclose(heavy.body_mass, 2.0 * light.body_mass, rtol=1e-13)
    np.testing.assert_allclose(heavy.body_inertia, 2.0 * light.body_inertia, rtol=1e-13)
    np.testing.assert_array_equal(heavy.body_ipos, light.body_ipos)
    np.testing.assert_array_equal(heavy.body_iquat, light.body_iquat)
    for field in (
        "actuator_gear",
        "actuator_ctrlrange",
        "jnt_range",
        "jnt_stiffness",
        "dof_damping",
        "geom_size",
    ):
        np.testing.assert_array_equal(getattr(heavy, field), getattr(light, field), err_msg=field)


def test_mass_scale_two_is_the_thesis_heavy_halfcheetah():
    # The thesis's half_cheetah_heavy.xml differs from the base only by settotalmass = 28.
    thesis = mujoco.MjSpec.from_file(str(asset_path("half_cheetah.xml")))
    thesis.compiler.settotalmass = 28.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        thesis_model = thesis.compile()
    ours = HalfCheetahRunEnv(mass_scale=2.0).model
    np.testing.assert_allclose(ours.body_mass, thesis_model.body_mass, rtol=1e-13)
    np.testing.assert_allclose(ours.body_inertia, thesis_model.body_inertia, rtol=1e-13)


def test_scale_mass_rejects_a_non_positive_factor():
    with pytest.raises(ValueError, match="> 0"):
        scale_mass(load_spec("half_cheetah.xml"), 0.0)


def test_missing_asset_names_what_is_shipped():
    with pytest.raises(FileNotFoundError, match=r"no asset 'nope\.xml'.*half_cheetah\.xml"):
        asset_path("nope.xml")


# --------------------------------------------------------------------------------------------------
# Signals and work
# --------------------------------------------------------------------------------------------------
def test_signals_present_finite_and_shaped_every_step(env):
    env.reset(seed=3)
    shapes = {
        "ctrl": (6,),
        "actuator_force": (6,),
        "actuator_velocity": (6,),
        "work": (),
        "qpos": (6,),
        "forward_velocity": (),
    }
    assert set(shapes) == set(REQUIRED_SIGNALS)
    previous = None
    for action in random_actions(60, seed=3):
        _observation, _, _, _, info = env.step(action)
        signals = info[SIGNALS_KEY]
        assert set(REQUIRED_SIGNALS) <= set(signals)
        for key, shape in shapes.items():
            value = np.asarray(signals[key])
            assert value.shape == shape, key
            assert value.dtype == np.float64, key
            assert np.all(np.isfinite(value)), key
        assert signals["work"] >= 0.0
        np.testing.assert_array_equal(signals["ctrl"], action)
        np.testing.assert_array_equal(signals["qpos"], env.data.qpos[3:])
        np.testing.assert_array_equal(signals["actuator_velocity"], env.data.qvel[3:])
        # the step's mean velocity, so that Σ v·dt is exactly the distance travelled
        assert signals["forward_velocity"] == info["x_velocity"]
        for key in ("ctrl", "actuator_force", "actuator_velocity", "qpos"):  # copies, not views
            assert not np.shares_memory(signals[key], env.data.qpos)
            assert not np.shares_memory(signals[key], env.data.qvel)
            assert not np.shares_memory(signals[key], env.data.actuator_force)
            assert not np.shares_memory(signals[key], env.data.ctrl)
            assert previous is None or not np.shares_memory(signals[key], previous[key])
        previous = signals


def test_work_is_the_sum_over_substeps_recomputed_independently(env):
    env.reset(seed=11)
    model, gear = env.model, env.model.actuator_gear[:, 0]
    for action in random_actions(40, seed=11):
        shadow = copy.copy(env.data)  # an independent MjData in the same state
        shadow.ctrl[:] = action
        expected = 0.0
        for _ in range(5):
            mujoco.mj_step(model, shadow)
            for j in range(model.nu):
                expected += abs(shadow.actuator_force[j] * shadow.actuator_velocity[j]) * model.opt.timestep
        _, _, _, _, info = env.step(action)
        signals = info[SIGNALS_KEY]
        assert signals["work"] == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert signals["work"] >= 0.0
        np.testing.assert_array_equal(env.data.qpos, shadow.qpos)
        np.testing.assert_array_equal(env.data.qvel, shadow.qvel)
        # Joint-space signals at the end of the step: torque (N·m) and joint velocity (rad/s).
        mujoco.mj_forward(model, shadow)
        np.testing.assert_allclose(signals["actuator_velocity"], shadow.actuator_velocity / gear, rtol=1e-12)
        np.testing.assert_allclose(signals["actuator_force"], gear * shadow.actuator_force, rtol=1e-12)
        np.testing.assert_allclose(signals["actuator_force"], shadow.qfrc_actuator[3:], rtol=1e-12)


def test_work_is_zero_without_control_and_grows_with_it(env):
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(6))
    assert info[SIGNALS_KEY]["work"] == 0.0
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.ones(6))
    assert info[SIGNALS_KEY]["work"] > 0.0


def test_ctrl_signal_is_the_clamped_control(env):
    env.reset(seed=0)
    action = np.array([2.0, -3.0, 0.5, 1.0, -1.0, 0.0])
    _, reward, _, _, info = env.step(action)
    signals = info[SIGNALS_KEY]
    np.testing.assert_array_equal(signals["ctrl"], [1.0, -1.0, 0.5, 1.0, -1.0, 0.0])
    np.testing.assert_allclose(signals["actuator_force"], [120.0, -90.0, 30.0, 120.0, -60.0, 0.0])
    # The ctrl cost is on the action as given, as in Gymnasium.
    assert reward == pytest.approx(info["x_velocity"] - 0.1 * np.sum(action**2), abs=1e-12)


def test_wrong_action_shape_raises(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        env.step(np.zeros(5))


# --------------------------------------------------------------------------------------------------
# Task: reward, reset, determinism, parity with Gymnasium's HalfCheetah-v5
# --------------------------------------------------------------------------------------------------
def test_reward_is_forward_velocity_minus_ctrl_cost(env):
    env.reset(seed=5)
    for action in random_actions(50, seed=5):
        x_before = env.data.qpos[0]
        _, reward, terminated, truncated, info = env.step(action)
        v_x = (env.data.qpos[0] - x_before) / 0.05
        assert info["x_velocity"] == pytest.approx(v_x, rel=1e-12, abs=1e-12)
        assert reward == pytest.approx(v_x - 0.1 * np.sum(action**2), rel=1e-12, abs=1e-12)
        assert info["reward_forward"] - reward == pytest.approx(0.1 * np.sum(action**2), abs=1e-12)
        assert not terminated and not truncated


def test_observation_and_reset_noise(env):
    observation, info = env.reset(seed=7)
    assert observation.shape == (17,) and observation.dtype == np.float64
    assert env.observation_space.shape == (17,)
    np.testing.assert_array_equal(observation, np.concatenate((env.data.qpos[1:], env.data.qvel)))
    assert info["x_position"] == env.data.qpos[0]
    np.testing.assert_array_equal(info[SIGNALS_KEY]["qpos"], env.data.qpos[3:9])
    assert np.all(np.abs(env.data.qpos - env.init_qpos) <= 0.1)
    rng = np.random.default_rng(7)  # Gymnasium seeds np_random with PCG64(seed), as default_rng
    np.testing.assert_array_equal(env.data.qpos, env.init_qpos + rng.uniform(-0.1, 0.1, 9))
    np.testing.assert_array_equal(env.data.qvel, 0.1 * rng.standard_normal(9))


def rollout(env: gymnasium.Env, seed: int, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    observation, _ = env.reset(seed=seed)
    observations, rewards = [observation], []
    for action in actions:
        observation, reward, _, _, _ = env.step(action)
        observations.append(observation)
        rewards.append(reward)
    return np.array(observations), np.array(rewards)


def test_same_seed_same_rollout_different_seed_different(env):
    actions = random_actions(100, seed=1)
    first = rollout(env, 42, actions)
    second = rollout(env, 42, actions)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    other = rollout(env, 43, actions)
    assert not np.allclose(first[0], other[0])


@pytest.mark.parametrize("seed", [0, 123])
def test_trajectory_matches_gymnasium_halfcheetah_v5(seed):
    # float64 actions: Gymnasium squares a float32 action in float32, synbench in float64.
    actions = random_actions(300, seed=seed)
    ours = gymnasium.make(ENV_ID)
    theirs = gymnasium_v5()
    our_obs, our_rewards = rollout(ours, seed, actions)
    their_obs, their_rewards = rollout(theirs, seed, actions)
    np.testing.assert_allclose(our_obs, their_obs, rtol=0, atol=1e-8)
    np.testing.assert_allclose(our_rewards, their_rewards, rtol=0, atol=1e-8)
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space


def test_gymnasium_make_truncates_at_1000_steps_and_never_terminates():
    env = gymnasium.make(ENV_ID)
    env.reset(seed=0)
    flags = [env.step(np.zeros(6))[2:4] for _ in range(1000)]
    assert not any(terminated for terminated, _ in flags)
    assert [truncated for _, truncated in flags] == [False] * 999 + [True]


def test_agent_make_env_is_the_gymnasium_env():
    env = HALFCHEETAH.make_env({"mass_scale": 2.0})
    assert env.spec.id == ENV_ID and env.spec.max_episode_steps == 1000
    assert isinstance(env.unwrapped, HalfCheetahRunEnv)
    assert env.unwrapped.model.body_subtreemass[0] == pytest.approx(28.0, rel=1e-12)
    made = gymnasium.make(ENV_ID, mass_scale=2.0)
    assert made.unwrapped.mass_scale == 2.0


def test_env_passes_gymnasium_env_checker_and_pickles(env):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unbounded Box observation space warns, as for v5
        check_env(env, skip_render_check=True)
    clone = pickle.loads(pickle.dumps(HalfCheetahRunEnv(mass_scale=2.0)))
    assert clone.mass_scale == 2.0
    assert clone.model.body_subtreemass[0] == pytest.approx(28.0, rel=1e-12)


# --------------------------------------------------------------------------------------------------
# Invalid parameters
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("value", [0, 0.0, -1.0, float("nan"), float("inf"), True, "2"])
def test_invalid_mass_scale_raises_with_the_valid_values(value):
    with pytest.raises(InvalidParameterError, match=r"agent 'halfcheetah'.*'mass_scale'.*valid: > 0"):
        HALFCHEETAH.info({"mass_scale": value})
    with pytest.raises(InvalidParameterError, match=r"'mass_scale'.*valid: > 0"):
        HALFCHEETAH.make_env({"mass_scale": value})


def test_unknown_parameter_raises_with_the_valid_parameters():
    with pytest.raises(InvalidParameterError, match=r"unknown parameter 'mass'.*mass_scale"):
        HALFCHEETAH.info({"mass": 2.0})


def test_gymnasium_make_validates_its_kwargs():
    with pytest.raises(InvalidParameterError, match=r"'mass_scale'.*valid: > 0"):
        gymnasium.make(ENV_ID, mass_scale=-1)
    with pytest.raises(
        InvalidParameterError, match=r"unknown parameter 'masscale'.*Valid parameters: dof, mass_scale, task"
    ):
        gymnasium.make(ENV_ID, masscale=2.0)


def test_unsupported_render_mode_raises():
    with pytest.raises(ValueError, match="render_mode 'human' is not supported"):
        HalfCheetahRunEnv(render_mode="human")


def test_rgb_array_rendering():
    code = (
        "from synbench_mujoco.halfcheetah import HalfCheetahRunEnv\n"
        "env = HalfCheetahRunEnv(render_mode='rgb_array')\n"
        "env.reset(seed=0)\n"
        "image = env.render()\n"
        "assert image.shape == (480, 480, 3) and image.dtype.name == 'uint8' and image.std() > 0\n"
        "env.close()\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], env={**os.environ, "MUJOCO_GL": "egl"}, capture_output=True, text=True
    )
    if result.returncode != 0 and ("OpenGL" in result.stderr or "EGL" in result.stderr):
        pytest.skip("no OpenGL (EGL) available for offscreen rendering")
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize(("env_id", "params"), [("synbench/Ant-v0", {}), ("synbench/Arm2D-v0", {"dof": 4})])
def test_work_is_exact_for_rk4_models(env_id, params):
    """RK4: power from the state each substep starts from, recomputed independently on a copy of the data."""
    env = gymnasium.make(env_id, **params).unwrapped
    assert env.model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(5):
        action = rng.uniform(-1, 1, env.model.nu)
        shadow = copy.copy(env.data)
        shadow.ctrl[:] = action
        expected = 0.0
        dof = env.actuated_dof_index
        for _ in range(env.frame_skip):
            velocity = env.actuator_gear * shadow.qvel[dof]
            mujoco.mj_step(env.model, shadow)
            expected += float(np.sum(np.abs(shadow.actuator_force * velocity))) * env.model.opt.timestep
        _, _, _, _, info = env.step(action)
        assert info[SIGNALS_KEY]["work"] == pytest.approx(expected, rel=1e-12)
        np.testing.assert_array_equal(shadow.qpos, env.data.qpos)
