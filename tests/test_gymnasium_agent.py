"""The `gymnasium` agent: any registered Gymnasium env as an agent, with honest signals and refusals."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from synbench import ActuatedJoints, InvalidParameterError, MujocoModel, capabilities_of
from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.analysis.synergy_analysis import analyse_synergy
from synbench.execution.collector import RolloutCollector
from synbench.plugins import load_plugins
from synbench.standard_metrics import Energy, EnergyRef, Performance
from synbench.testing import check_agent

NO_FALL = {"terminate_when_unhealthy": False}


class Constant:
    """The same action whatever the observation."""

    def __init__(self, action):
        self.action = np.asarray(action, dtype=np.float32)

    def act(self, observation):
        return self.action

    def save(self, path):
        return None


LOCOMOTION = {
    "Hopper-v5": NO_FALL,
    "Walker2d-v5": NO_FALL,
    "Ant-v5": NO_FALL,
    "Humanoid-v5": NO_FALL,
    "HalfCheetah-v5": {},
}


def agent():
    return load_plugins().agents.get("gymnasium")


@pytest.mark.parametrize("env_id", list(LOCOMOTION))
def test_check_agent_passes_on_the_locomotion_envs(env_id):
    params = {"id": env_id, "kwargs": LOCOMOTION[env_id]}
    checked = check_agent(agent(), params, steps=10, truncation=False, render=env_id == "Hopper-v5")
    assert checked.capabilities == ("ActuatedJoints", "MujocoModel")
    assert checked.episode_steps == 1000
    info = agent().info(params)
    assert info.unavailable_signals == ()  # torques, velocities, work, angles and forward speed: all measured
    assert info.window.kind == "distance" and info.gymnasium_id == env_id


@pytest.mark.parametrize("env_id", ["Hopper-v5", "Walker2d-v5", "Ant-v5", "Humanoid-v5"])
def test_the_wrapper_leaves_gymnasiums_physics_bit_for_bit_and_reports_its_x_velocity(env_id):
    wrapped = agent().make_env({"id": env_id, "kwargs": NO_FALL})
    plain = gymnasium.make(env_id, **NO_FALL)
    rng = np.random.default_rng(0)
    a, b = wrapped.reset(seed=5)[0], plain.reset(seed=5)[0]
    assert np.array_equal(a, b)
    for _ in range(40):
        action = rng.uniform(-1, 1, size=plain.action_space.shape).astype(np.float32)
        a, ra, *_, info = wrapped.step(action)
        b, rb, *_, plain_info = plain.step(action)
        assert np.array_equal(a, b) and ra == rb
        signals = info["synbench"]
        assert signals["forward_velocity"] == plain_info["x_velocity"]
        assert signals["work"] > 0  # random torques on a moving body do work
        plant = plain.unwrapped
        trn = plant.model.actuator_trnid[:, 0]
        np.testing.assert_array_equal(signals["qpos"], plant.data.qpos[plant.model.jnt_qposadr[trn]])


def test_its_work_is_that_of_synbenchs_own_halfcheetah_the_same_physics():
    plugins = load_plugins()
    own, generic = plugins.agents.get("halfcheetah").make_env({}), agent().make_env({"id": "HalfCheetah-v5"})
    own.reset(seed=3)
    generic.reset(seed=3)
    rng = np.random.default_rng(1)
    for _ in range(100):
        action = rng.uniform(-1, 1, 6).astype(np.float32)
        mine, theirs = own.step(action)[4]["synbench"], generic.step(action)[4]["synbench"]
        for key in ("ctrl", "actuator_force", "actuator_velocity", "qpos", "forward_velocity"):
            np.testing.assert_array_equal(mine[key], theirs[key])
        np.testing.assert_allclose(theirs["work"], mine["work"], rtol=1e-12)  # summed in another order


def test_the_wrapper_offers_the_mujoco_capabilities():
    env = agent().make_env({"id": "Ant-v5", "kwargs": NO_FALL})
    env.reset(seed=0)
    caps = capabilities_of(env)
    joints, handles = caps[ActuatedJoints], caps[MujocoModel]
    assert joints.gear.shape == (8,) and np.all(joints.gear == 150)
    assert handles.model is env.unwrapped.model


def test_a_non_mujoco_env_declares_what_it_cannot_measure_and_its_metrics_are_not_applicable():
    params = {"id": "Pendulum-v1"}
    info = agent().info(params)
    assert info.unavailable_signals == (
        "actuator_force",
        "actuator_velocity",
        "work",
        "qpos",
        "forward_velocity",
    )
    assert info.window.kind == "fixed" and info.dt == 0.05 and info.actuator_names == ("action 0",)
    check_agent(agent(), params, steps=10, render=False)
    env = agent().make_env(params)
    assert capabilities_of(env).names() == ()
    batch = RolloutCollector(env, 3, 40, seed=0, dt=info.dt, unavailable=info.unavailable_signals).collect(
        Constant([3.0])
    )
    assert batch.qpos is None and batch.work is None and batch.forward_velocity is None
    np.testing.assert_array_equal(batch.ctrl, 2.0)  # the action clipped to Pendulum's Box [-2, 2]
    for metric in (Energy(), EnergyRef(), Performance()):
        assert metric.measure(CheckpointContext(batch, info, None)) is None


def test_with_termination_on_a_fallen_hopper_is_flagged_not_computed():
    params = {"id": "Hopper-v5"}  # Gymnasium's default: terminate when unhealthy
    info = agent().info(params)
    collector = RolloutCollector(agent().make_env(params), 3, 1000, seed=1_000_003, dt=info.dt)
    batch = collector.collect(Constant(np.zeros(3)))  # no torque: it falls within 200 steps
    assert batch.n_steps < 200
    from synbench.api import EvaluationSettings

    settings = EvaluationSettings(
        rollouts=3, steps=1000, components=2, variant="reference", rule="simpson", signal="ctrl",
        align="peak", window=info.window, static_distance=1.0, static_signal_std=0.01, exclude_flagged=False,
    )  # fmt: skip
    analysis = analyse_synergy(batch, info, settings)
    assert analysis.window is None and analysis.flag_reason.startswith("rollouts too short")
    alive = RolloutCollector(agent().make_env({"id": "Hopper-v5", "kwargs": NO_FALL}), 3, 300, 0, info.dt)
    assert alive.collect(Constant(np.zeros(3))).n_steps == 300  # the thesis's rule: no termination


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (
            {"id": "Hoper-v5"},
            "invalid value 'Hoper-v5' for parameter 'id': no such Gymnasium id. Did you mean",
        ),
        (
            {"id": "CartPole-v1"},
            "has the action space Discrete(2); synbench measures the synergy of continuous",
        ),
        (
            {"id": "Hopper-v5", "kwargs": {"no_such": 1}},
            "for parameter 'kwargs': gymnasium.make('Hopper-v5')",
        ),
        ({"id": "Hopper-v5", "dt": 0.01}, "params.dt = 0.01 s, but env 'Hopper-v5' steps 0.008 s"),
        ({"kwargs": [1]}, "invalid value [1] for parameter 'kwargs'"),
    ],
)
def test_refusals_name_the_parameter_and_what_is_valid(params, message):
    with pytest.raises(InvalidParameterError) as caught:
        agent().info(params)
    assert message in str(caught.value)
    assert str(caught.value).count("agent 'gymnasium'") == 1


def test_an_env_without_dt_needs_it_given():
    with pytest.raises(InvalidParameterError, match="does not say how long one step is"):
        agent().info({"id": "MountainCarContinuous-v0"})
    assert agent().info({"id": "MountainCarContinuous-v0", "dt": 1.0}).dt == 1.0


def test_mujocos_warnings_become_python_warnings_not_a_log_file_in_the_working_directory(
    tmp_path, monkeypatch
):
    import mujoco
    from synbench_gymnasium.agent import MuJoCoWarning

    if int(mujoco.__version__.split(".")[0]) < 4:
        pytest.skip(
            f"MuJoCo {mujoco.__version__}: this test's trigger is MuJoCo 4's settotalmass deprecation"
        )
    monkeypatch.chdir(tmp_path)
    before = mujoco.get_mju_user_warning()
    # Gymnasium's HalfCheetah XML uses the compiler attribute settotalmass, which MuJoCo 4 deprecates
    with pytest.warns(
        MuJoCoWarning, match="agent 'gymnasium', env 'HalfCheetah-v5' was made: .*settotalmass"
    ):
        agent().make_env({"id": "HalfCheetah-v5"}).close()
    assert list(tmp_path.iterdir()) == []  # MuJoCo's own handler appends to ./MUJOCO_LOG.TXT
    assert mujoco.get_mju_user_warning() is before
