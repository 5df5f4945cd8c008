"""Gymnasium-Robotics' hands through the `gymnasium` agent: Adroit, suites/hands.toml, postural synergies.

Needs the `robotics` extra (part of `dev`, so CI runs these); without it every test here is skipped.
"""

from __future__ import annotations

import json

import gymnasium
import numpy as np
import pytest
from conftest import REPO, run_cli

pytest.importorskip(
    "gymnasium_robotics",
    reason="needs the robotics extra (gymnasium-robotics): pip install -e '.[robotics]' (included in dev)",
)

from synbench import InvalidParameterError, WindowSpec
from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.config.suite import load_suite
from synbench.execution.cells import expand_cells
from synbench.execution.collector import RolloutCollector
from synbench.plugins import load_plugins
from synbench.posture_metrics import POSTURE_METRICS
from synbench.testing import check_agent

SUITE = REPO / "suites" / "hands.toml"
FINGERS = "^(FF|MF|RF|LF|TH)J"
DOOR = {"id": "gymnasium_robotics:AdroitHandDoor-v1", "performance": "success", "posture_joints": FINGERS}


def agent():
    return load_plugins().agents.get("gymnasium")


class Linear:
    """A fixed random linear tanh policy: its actions, and so the final postures, depend on the start."""

    def __init__(self, obs_dim: int, actions: int) -> None:
        self.weights = np.random.default_rng(7).normal(scale=0.3, size=(actions, obs_dim))

    def act(self, observation):
        return np.tanh(self.weights @ np.asarray(observation, dtype=float))

    def save(self, path):
        return None


def test_the_adroit_door_passes_check_agent_with_its_success_and_its_finger_postures():
    checked = check_agent(agent(), DOOR, steps=10, truncation=False, render=False)
    assert checked.capabilities == ("ActuatedJoints", "MujocoModel") and checked.episode_steps == 200
    info = agent().info(DOOR)
    assert info.performance == "success" and info.window == WindowSpec("fixed", 40, length=160)
    assert len(info.actuator_names) == 28 and info.unavailable_signals == ("forward_velocity",)
    assert (
        len(info.posture_joints) == 22
        and info.posture_joints[0] == "FFJ3"
        and "WRJ1" not in info.posture_joints
    )


def test_the_success_flag_is_the_envs_own_info_after_every_step_and_the_physics_is_unchanged():
    actions = np.random.default_rng(1).uniform(-1, 1, size=(25, 28))
    plain = gymnasium.make("gymnasium_robotics:AdroitHandDoor-v1")
    wrapped = agent().make_env(DOOR)
    plain.reset(seed=3), wrapped.reset(seed=3)
    for action in actions:
        obs, _, _, _, info = plain.step(action)
        mine, _, _, _, signals = wrapped.step(action)
        np.testing.assert_array_equal(mine, obs)
        assert signals["synbench"]["task_score"] == float(info["success"])
        assert signals["synbench"]["work"] > 0


def test_a_dict_observation_is_flattened_and_its_success_flag_read():
    params = {"id": "gymnasium_robotics:PointMaze_UMazeDense-v3", "performance": "success", "dt": 0.01}
    info = agent().info(params)
    assert info.performance == "success" and info.unavailable_signals == ("work", "forward_velocity")
    env = agent().make_env(params)
    raw = gymnasium.make("gymnasium_robotics:PointMaze_UMazeDense-v3")
    assert isinstance(raw.observation_space, gymnasium.spaces.Dict)
    assert env.observation_space.shape == (gymnasium.spaces.flatdim(raw.observation_space),) == (8,)
    obs, _ = env.reset(seed=2)
    np.testing.assert_array_equal(obs, gymnasium.spaces.flatten(raw.observation_space, raw.reset(seed=2)[0]))
    assert env.step(np.zeros(2))[4]["synbench"]["task_score"] in (0.0, 1.0)


def test_the_shadow_hand_cannot_be_built_with_mujoco_4_and_is_refused_in_one_line_naming_where():
    with pytest.raises(InvalidParameterError) as caught:
        agent().info({"id": "gymnasium_robotics:HandManipulateBlockRotateZDense-v1"})
    message = str(caught.value)
    assert caught.value.key == ("id",) and "\n" not in message
    assert "failed while building the env (AssertionError, raised in gymnasium_robotics/utils/" in message


def test_every_profile_of_the_hands_suite_gives_each_checkpoint_enough_postures():
    counts = {}
    for profile in (None, "paper", "quick", "smoke"):
        cells = expand_cells(load_suite(SUITE, profile), load_plugins())
        counts[profile] = len(cells)
        for cell in cells:
            assert cell.performance == "success" and cell.episode_steps == 200
            assert len(cell.posture_joints) == 22 and cell.settings.rollouts >= 23
            window = (10, 50) if profile == "smoke" else (40, 160)
            assert (cell.settings.window.start, cell.settings.window.length) == window
    assert counts == {None: 40, "paper": 40, "quick": 24, "smoke": 16}


def test_posture_metrics_and_figures_on_real_door_rollouts(tmp_path):
    info = agent().info(DOOR)
    env = agent().make_env(DOOR)
    policy = Linear(env.observation_space.shape[0], 28)
    rollouts = RolloutCollector(
        env, 23, 15, seed=0, dt=info.dt, unavailable=info.unavailable_signals
    ).collect(policy)
    values = {m.name: m.measure(CheckpointContext(rollouts, info, None)) for m in POSTURE_METRICS}
    assert 0 < values["posture_vaf2"] <= 1 and 0 < values["posture_vaf2_chance"] <= 1
    assert 1 <= values["posture_synergies_80"] <= values["posture_synergies_90"] <= 22
    few = RolloutCollector(env, 10, 15, seed=0, dt=info.dt, unavailable=info.unavailable_signals).collect(
        policy
    )  # 10 postures of 22 joints
    assert all(m.measure(CheckpointContext(few, info, None)) is None for m in POSTURE_METRICS)
    from synbench_reports.posture_figures import postural_synergies, postures_over_training

    rollouts.save(tmp_path / "r.npz")
    joints = [info.joint_names.index(n) for n in info.posture_joints]
    checkpoints = [{"step": 100, "rollout_file": "r.npz", "metrics": values}]
    cell = {"status": "done", "checkpoints": checkpoints, "posture_joints": joints, "seed": 0,
            "actuators": list(info.actuator_names), "algorithm": "sac", "agent_label": "Door"}  # fmt: skip
    report = {"cells": [cell]}
    figure = postural_synergies(report, tmp_path)
    assert figure is not None and len(figure.axes) == 2
    assert postures_over_training(report, "Door") is not None
    assert postural_synergies(report, None) is None  # no store: no rollouts to read


@pytest.mark.slow  # a real SAC and TD3 run on the Adroit door at smoke scale, reported and plotted
def test_the_door_at_smoke_scale_reports_success_return_energy_and_postures(tmp_path):
    out = tmp_path / "hands"
    ran = run_cli("run", str(SUITE), "--profile", "smoke", "--only", "label=Door", "--seeds", "1",
                  "--workers", "2", "--out", str(out), "--quiet")  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    report = json.loads(run_cli("report", str(out), "--format", "json").stdout)
    table = report["tables"][0]
    assert table["performance_kind"] == "success" and table["labels"]["performance"] == "success rate"
    for row in table["rows"]:
        for name in ("performance", "performance_energy", "return", "energy", "posture_vaf2"):
            assert row["metrics"][name] is not None, (row["algorithm"], name)
    plotted = run_cli("plot", str(out), "--out", str(tmp_path / "figures"))
    assert plotted.returncode == 0, plotted.stderr
    assert (tmp_path / "figures" / "postural_synergies.png").is_file()
