"""The agent contract in the core: capabilities, the signal table, truncation, short rollouts, refusals.

Core unit tests with fakes (a kinematic planar arm on top of ``FakeEnv``); the real robots are checked in
tests/test_agent_arms.py, tests/test_agents_conformance.py and tests/test_agent_example.py.
"""

from __future__ import annotations

import dataclasses
import types
import warnings
from typing import ClassVar

import numpy as np
import pytest

import synbench
from synbench import (
    ActuatedJoints,
    AgentInfo,
    MissingCapability,
    PluginError,
    RenderEnv,
    RolloutBatch,
    TaskJacobian,
    TrackedPoint,
    WindowSpec,
    capabilities_of,
    require,
)
from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.api import OPTIONAL_SIGNALS, REQUIRED_SIGNALS
from synbench.errors import SynbenchError
from synbench.execution.cells import _located, id_hyperparameters
from synbench.execution.collector import RolloutCollector
from synbench.rollout import NOT_SIGNALS
from synbench.signals import BY_NAME, MAY_BE_UNAVAILABLE, SIGNALS, markdown_table
from synbench.standard_metrics import (
    EEIndex,
    Energy,
    EnergyIndex,
    EnergyRef,
    JointCorrelation,
    Performance,
    PerformanceEnergy,
)
from synbench.testing import FakeAgent, FakeEnv, ScriptedPolicy, check_agent

# --------------------------------------------------------------------------------------------------
# A kinematic planar arm: link lengths L, joint angles q (FakeEnv integrates q̇ = ctrl)
# --------------------------------------------------------------------------------------------------
LINKS = np.array([0.5, 0.3, 0.2])


def fingertip(q: np.ndarray) -> np.ndarray:
    """(3,) world position of the tip of a planar chain in the x-y plane."""
    angles = np.cumsum(q)
    return np.array([LINKS @ np.cos(angles), LINKS @ np.sin(angles), 0.0])


def planar_jacobian(q: np.ndarray) -> np.ndarray:
    """∂ (x, y) / ∂ q, (2, 3), in closed form."""
    angles = np.cumsum(q)
    jac = np.zeros((2, 3))
    for j in range(3):
        jac[0, j] = -(LINKS[j:] * np.sin(angles[j:])).sum()
        jac[1, j] = (LINKS[j:] * np.cos(angles[j:])).sum()
    return jac


class ArmEnv(FakeEnv):
    """FakeEnv with 3 joints whose tip tracks a fixed target; offers its capabilities (``sign`` = -1 breaks
    the Jacobian on purpose); truncates at ``limit`` steps if given."""

    def __init__(self, sign: float = 1.0, limit: int | None = None) -> None:
        super().__init__(joints=3, dt=0.05)
        self.sign, self.limit, self.target = sign, limit, np.array([0.6, 0.4, 0.0])

    def synbench_capabilities(self):
        return (
            TrackedPoint(position=lambda: fingertip(self.q), target=lambda: self.target, task_axes=(0, 1)),
            TaskJacobian(jacobian=lambda: self.sign * planar_jacobian(self.q)),
            ActuatedJoints(
                positions=lambda: self.q.copy(),
                velocities=lambda: self._velocity.copy(),
                gear=np.full(3, self.gear),
                ctrl_low=-np.ones(3),
                ctrl_high=np.ones(3),
            ),
        )

    def reset(self, seed=None, options=None):
        self._velocity = np.zeros(3)
        return super().reset(seed=seed, options=options)

    def step(self, action):
        obs, reward, terminated, _, info = super().step(action)
        self._velocity = info["synbench"]["actuator_velocity"]
        info["synbench"]["task_error"] = fingertip(self.q) - self.target
        info["synbench"]["forward_velocity"] = 0.0
        return obs, reward, terminated, self.limit is not None and self.t >= self.limit, info


class ArmAgent(FakeAgent):
    name = "fake-arm"

    def __init__(self, **env_kwargs) -> None:
        self.env_kwargs = env_kwargs

    def info(self, params):
        names = ("j0", "j1", "j2")
        return AgentInfo(
            name=self.name,
            params=dict(params),
            actuator_names=names,
            joint_names=names,
            dt=0.05,
            performance="tracking_rms",
            window=WindowSpec("fixed", start=2, length=5),
        )

    def make_env(self, params):
        return ArmEnv(**self.env_kwargs)


# --------------------------------------------------------------------------------------------------
# Capabilities
# --------------------------------------------------------------------------------------------------
def test_tracked_point_validates_its_task_axes_and_gives_errors():
    point = TrackedPoint(
        position=lambda: np.array([1.0, 2.0, 3.0]), target=lambda: np.zeros(3), task_axes=[0, 2]
    )
    assert point.task_axes == (0, 2)
    np.testing.assert_array_equal(point.error(), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(point.task_error(), [1.0, 3.0])
    for axes in ((), (2, 0), (0, 0), (3,)):
        with pytest.raises(ValueError, match="task_axes must be ascending, distinct world axes"):
            TrackedPoint(position=np.zeros, target=np.zeros, task_axes=axes)


def test_actuated_joints_freeze_copies_and_give_the_torque_limit():
    gear = np.array([30.0, 25.0])
    joints = ActuatedJoints(np.zeros, np.zeros, gear, ctrl_low=[-1.0, -0.5], ctrl_high=[1.0, 2.0])
    gear[0] = 0.0  # the capability kept its own copy
    np.testing.assert_array_equal(joints.torque_limit, [30.0, 50.0])
    with pytest.raises(ValueError):
        joints.gear[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        joints.gear = gear
    with pytest.raises(ValueError, match=r"ctrl_low must have shape \(2,\)"):
        ActuatedJoints(np.zeros, np.zeros, [1.0, 1.0], ctrl_low=[-1.0], ctrl_high=[1.0, 1.0])
    with pytest.raises(ValueError, match="gear must be finite and > 0"):
        ActuatedJoints(np.zeros, np.zeros, [1.0, 0.0], ctrl_low=[-1.0, -1.0], ctrl_high=[1.0, 1.0])
    with pytest.raises(ValueError, match="must lie below ctrl_high"):
        ActuatedJoints(np.zeros, np.zeros, [1.0], ctrl_low=[1.0], ctrl_high=[1.0])


def test_capabilities_of_an_env_and_of_an_agent():
    env = ArmEnv()
    offered = capabilities_of(env)
    assert offered.names() == ("TrackedPoint", "TaskJacobian", "ActuatedJoints") and len(offered) == 3
    assert set(offered.signal_readers()) == {"tracked_point", "target", "task_jacobian"}
    assert capabilities_of(FakeEnv()).names() == ()  # an env without synbench_capabilities offers none
    assert capabilities_of(FakeAgent()).names() == ()  # no make_render_env

    class Renders(FakeAgent):
        def make_render_env(self, params, *, width, height):
            return FakeEnv()

    agent = Renders()
    assert require(agent, RenderEnv, by="synbench render").make == agent.make_render_env


@pytest.mark.parametrize(
    ("offered", "message"),
    [
        (("fingertip",), r"synbench_capabilities\(\) returned 'fingertip'; it must return env capabilities"),
        ((RenderEnv(make=print),), r"synbench_capabilities\(\) returned RenderEnv\(.*\); it must return env"),
        (
            (TaskJacobian(jacobian=np.zeros),),
            "offers TaskJacobian without TrackedPoint, whose task_axes give the Jacobian's rows",
        ),
    ],
)
def test_malformed_capabilities_are_refused_naming_the_env(offered, message):
    env = FakeEnv()
    env.synbench_capabilities = lambda: offered
    with pytest.raises(PluginError, match=f"^env FakeEnv: {message}"):
        capabilities_of(env)
    twice = ArmEnv()
    twice.synbench_capabilities = lambda: ArmEnv().synbench_capabilities()[:1] * 2
    with pytest.raises(PluginError, match="offers TrackedPoint twice"):
        capabilities_of(twice)


def test_a_missing_capability_is_refused_naming_it_its_docs_and_what_is_offered():
    env = ArmEnv()
    tracked, task = require(env, TrackedPoint, TaskJacobian, by="x")
    assert isinstance(tracked, TrackedPoint) and isinstance(task, TaskJacobian)
    with pytest.raises(MissingCapability) as refused:
        require(FakeEnv(), TrackedPoint, ActuatedJoints, by="my controller", owner="agent 'fake'")
    assert str(refused.value) == (
        "my controller needs what agent 'fake' does not offer: TrackedPoint (the tracked point and its "
        "target, world positions in m), see docs/plugins.md#trackedpoint; ActuatedJoints (positions, "
        "velocities, gears and ctrl range of the actuated joints), see docs/plugins.md#actuatedjoints. It "
        "offers: none."
    )
    assert isinstance(refused.value, SynbenchError)
    with pytest.raises(
        MissingCapability, match=r"synbench render needs what agent 'fake' does not offer: RenderEnv"
    ):
        require(FakeAgent(), RenderEnv, by="synbench render")


def test_recorded_in_says_whether_a_batch_holds_a_capabilitys_signals():
    batch = RolloutCollector(ArmEnv(), 2, 4, seed=0, dt=0.05).collect(ScriptedPolicy(np.ones(3)))
    assert TrackedPoint.recorded_in(batch) and TaskJacobian.recorded_in(batch)
    assert not ActuatedJoints.recorded_in(batch)  # records no signal
    batch.target = None
    assert not TrackedPoint.recorded_in(batch)


# --------------------------------------------------------------------------------------------------
# The signal table is the one source
# --------------------------------------------------------------------------------------------------
def test_the_signal_table_is_what_the_api_the_batch_and_the_capabilities_use():
    assert REQUIRED_SIGNALS == (
        "ctrl",
        "actuator_force",
        "actuator_velocity",
        "work",
        "qpos",
        "forward_velocity",
    )
    assert set(OPTIONAL_SIGNALS) == {
        "task_error",
        "task_score",
        "contacts",
        "tracked_point",
        "target",
        "task_jacobian",
    }
    batch_fields = {f.name for f in dataclasses.fields(RolloutBatch)} - set(NOT_SIGNALS)
    assert batch_fields == {s.name for s in SIGNALS}
    from synbench.capabilities import CAPABILITIES

    recorded = {name: kind.__name__ for kind in CAPABILITIES for name in kind.signals}
    assert recorded == {s.name: s.capability for s in SIGNALS if s.source == "core"}
    assert MAY_BE_UNAVAILABLE == ("actuator_force", "actuator_velocity", "work", "qpos", "forward_velocity")
    assert synbench.SIGNALS is SIGNALS and BY_NAME["work"].unit == "joule (J)"
    assert "tracked point − target" in BY_NAME["task_error"].meaning  # one sign, everywhere
    assert markdown_table().count("\n") == len(SIGNALS) + 2


def test_only_measurable_signals_may_be_declared_unavailable():
    info = ArmAgent().info({})
    assert dataclasses.replace(info, unavailable_signals=["work"]).unavailable_signals == ("work",)
    with pytest.raises(ValueError, match=r"unavailable_signals names \['ctrl'\]; only actuator_force"):
        dataclasses.replace(info, unavailable_signals=("ctrl",))


# --------------------------------------------------------------------------------------------------
# Collection: truncation, ragged rollouts, capability signals, unavailable signals
# --------------------------------------------------------------------------------------------------
def test_rollouts_end_where_the_env_truncates_them_and_record_the_capability_signals():
    batch = RolloutCollector(ArmEnv(limit=7), rollouts=3, steps=20, seed=0, dt=0.05).collect(
        ScriptedPolicy(np.array([0.5, -0.2, 0.1]))
    )
    assert batch.n_steps == 7 and batch.qpos.shape == (3, 8, 3)
    assert batch.tracked_point.shape == batch.target.shape == (3, 7, 3)
    assert batch.task_jacobian.shape == (3, 7, 2, 3)
    for r in range(3):  # step t's capability signals are at the state after it, qpos[:, t + 1]
        np.testing.assert_allclose(batch.tracked_point[r, 4], fingertip(batch.qpos[r, 5]))
        np.testing.assert_allclose(batch.task_jacobian[r, 4], planar_jacobian(batch.qpos[r, 5]))
    np.testing.assert_allclose(batch.tracked_point - batch.target, batch.task_error)


def test_lockstep_collection_honours_truncation_too():
    class Batched(ScriptedPolicy):
        def act_batch(self, observations):
            return np.stack([self.act(o) for o in observations])

    make = lambda: ArmEnv(limit=6)  # noqa: E731
    collector = RolloutCollector(make(), rollouts=3, steps=20, seed=0, dt=0.05, make_env=make, batched=True)
    one_by_one = RolloutCollector(make(), rollouts=3, steps=20, seed=0, dt=0.05)
    policy = Batched(np.array([0.5, -0.2, 0.1]))
    assert collector.uses_lockstep(policy)
    lockstep, plain = collector.collect(policy), one_by_one.collect(policy)
    assert lockstep.n_steps == plain.n_steps == 6
    np.testing.assert_array_equal(lockstep.task_jacobian, plain.task_jacobian)


def test_undeclared_missing_signals_fail_and_declared_ones_are_none_and_not_applicable():
    class NoTorque(ArmEnv):
        def step(self, action):
            out = super().step(action)
            for key in MAY_BE_UNAVAILABLE:
                del out[4]["synbench"][key]
            return out

    policy = ScriptedPolicy(np.array([0.5, -0.2, 0.1]))
    with pytest.raises(SynbenchError, match="the env reported no 'actuator_force' signal after a step"):
        RolloutCollector(NoTorque(), 2, 5, seed=0, dt=0.05).collect(policy)
    batch = RolloutCollector(NoTorque(), 2, 5, seed=0, dt=0.05, unavailable=MAY_BE_UNAVAILABLE).collect(
        policy
    )
    assert batch.work is None and batch.actuator_force is None and batch.actuator_velocity is None
    assert batch.qpos is None and batch.forward_velocity is None and batch.ctrl.shape == (2, 5, 3)
    info = dataclasses.replace(ArmAgent().info({}), unavailable_signals=MAY_BE_UNAVAILABLE)
    assert Energy().measure(CheckpointContext(batch, info, None)) is None  # not applicable, never 0
    assert EEIndex().measure(CheckpointContext(batch, info, None)) is None
    assert EnergyRef().measure(CheckpointContext(batch, info, None)) is None  # needs qpos
    assert JointCorrelation().measure(CheckpointContext(batch, info, None)) is None
    assert EnergyIndex().measure(CheckpointContext(batch, info, None)) > 0  # needs only ctrl
    running = dataclasses.replace(info, performance="distance")
    assert (
        Performance().measure(CheckpointContext(batch, running, None)) is None
    )  # a distance without a velocity: n/a
    for measure in ("energy", "energy_ref", "energy_index"):  # no distance: n/a whatever the denominator
        settings = types.SimpleNamespace(energy_measure=measure)
        assert PerformanceEnergy().measure(CheckpointContext(batch, running, settings)) is None
    with pytest.raises(ValueError, match="signal 'actuator_force' was not recorded"):
        batch.signal("actuator_force")


def test_a_checkpoint_whose_rollouts_end_before_the_window_is_flagged_not_computed():
    from synbench.analysis.synergy_analysis import analyse_synergy, window_not_reached
    from synbench.api import EvaluationSettings
    from synbench.standard_metrics import WindowError

    batch = RolloutCollector(ArmEnv(limit=6), 3, 20, seed=0, dt=0.05).collect(ScriptedPolicy(np.ones(3)))
    info = ArmAgent().info({})

    def settings(window: WindowSpec) -> EvaluationSettings:
        return EvaluationSettings(
            rollouts=3, steps=20, components=2, variant="reference", rule="simpson", signal="ctrl",
            align="none", window=window, static_distance=1.0, static_signal_std=0.0, exclude_flagged=False,
        )  # fmt: skip

    fits = analyse_synergy(batch, info, settings(WindowSpec("fixed", start=2, length=4)))
    assert fits.window == (2, 4) and fits.metrics["window_length"] == 4.0
    short = settings(WindowSpec("fixed", start=2, length=5))
    analysis = analyse_synergy(batch, info, short)
    assert analysis.window is None and analysis.metrics["flagged"] == 1.0
    assert analysis.flag_reason == (
        "rollouts too short: the shortest ended after 6 steps, before the fixed synergy window [2, 7) ends"
    )
    assert all(analysis.metrics[k] is None for k in ("sa", "spatial_sa", "rollout_spread", "window_length"))
    assert WindowError().measure(CheckpointContext(batch, info, short)) is None
    assert window_not_reached(6, WindowSpec("distance", start=4, distance=1.0)) is None
    assert "before the distance window starting at step 5 has 2 steps" in window_not_reached(
        6, WindowSpec("distance", start=5, distance=1.0)
    )


def test_the_agent_check_catches_a_wrong_jacobian_sign_and_an_early_truncation():
    checked = check_agent(ArmAgent(), {}, truncation=False)
    assert checked.capabilities == ("TrackedPoint", "TaskJacobian", "ActuatedJoints")
    with pytest.raises(AssertionError, match=r"TaskJacobian does not predict the tracked point's motion"):
        check_agent(ArmAgent(sign=-1.0), {}, truncation=False)


# --------------------------------------------------------------------------------------------------
# Suite expansion: one owner in messages, stable ids
# --------------------------------------------------------------------------------------------------
def test_an_agents_own_parameter_error_names_it_once():
    where = "s.toml: agents[0] ('probe-arm')"
    message = "agent 'probe-arm': invalid value 0.4 for parameter 'reach'; valid: one of 1.0."
    assert (
        _located(message, where, "probe-arm")
        == f"{where}: invalid value 0.4 for parameter 'reach'; valid: one of 1.0."
    )
    assert _located(f"{where}: x", where, "probe-arm") == f"{where}: x"
    assert _located("combination refused", where, "probe-arm") == f"{where}: combination refused"


def test_added_hyperparameters_at_their_default_leave_the_cell_id_alone():
    class Algo:
        added_hyperparameters: ClassVar[dict] = {"fit_actuators": True}

    assert id_hyperparameters(Algo(), {"k": 1.0, "fit_actuators": True}) == {"k": 1.0}
    assert id_hyperparameters(Algo(), {"k": 1.0, "fit_actuators": False}) == {
        "k": 1.0,
        "fit_actuators": False,
    }
    assert id_hyperparameters(object(), {"k": 1.0}) == {"k": 1.0}


def test_the_legacy_attributes_still_drive_pd_with_a_deprecation_warning():
    from synbench_mujoco.arm3d import Arm3DEnv
    from synbench_pd.controller import PDPolicy

    class Old(Arm3DEnv):  # an env written for synbench 0.1: the attributes, no capabilities
        def synbench_capabilities(self):
            return ()

    gains = {"k": 3000.0, "A": 2.0, "B": 3.0}
    old, new = Old(dof=3), Arm3DEnv(dof=3)
    torques = []
    for env in (old, new):
        env.reset(seed=4)
        policy = PDPolicy(gains)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            policy.observe_env(env)
        assert [str(w.message)[:52] for w in caught if w.category is DeprecationWarning] == (
            ["env Old exposes the pd controller's old attributes ("] if env is old else []
        )
        torques.append(policy.torque())
    np.testing.assert_array_equal(torques[0], torques[1])
    with pytest.raises(MissingCapability, match="TrackedPoint"):
        PDPolicy(gains).observe_env(FakeEnv())
