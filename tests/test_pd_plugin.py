"""The PD Jacobian-transpose controller: the formula on a hand-set state, tracking, refusal, reporting."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import report_json, run_cli
from synbench_pd.controller import JacobianTransposePD, PDPolicy, pd_torque

from synbench.execution.collector import RolloutCollector
from synbench.metrics.energy import rms_error
from synbench.plugins import load_plugins
from synbench.testing import check_algorithm


@pytest.fixture(scope="module")
def plugins():
    return load_plugins()


def test_torques_equal_the_formula_on_a_hand_set_state(plugins):
    env = plugins.agents.get("arm3d").make_env({"dof": 3, "task": "circle"})
    env.reset(seed=0)
    plant = env.unwrapped
    theta = np.array([0.3, -0.2, -1.0])
    theta_dot = np.array([0.5, -0.1, 0.2])
    plant.data.qpos[plant.actuated_qpos_index] = theta
    plant.data.qvel[plant.actuated_dof_index] = theta_dot
    mujoco.mj_forward(plant.model, plant.data)
    gains = {"k": 250.0, "A": 1.5, "B": 0.7}
    policy = PDPolicy(gains)
    policy.observe_env(env)
    # independent: full Jacobian of the fingertip site, columns of the actuated joints
    jac = np.zeros((3, plant.model.nv))
    mujoco.mj_jacSite(plant.model, plant.data, jac, None, plant.tracked_site_id)
    jac = jac[:, plant.actuated_dof_index]
    error = plant.data.site_xpos[plant.tracked_site_id] - plant.target
    expected = -jac.T @ (250.0 * error) - 1.5 * theta - 0.7 * theta_dot
    np.testing.assert_allclose(policy.torque(), expected, rtol=1e-12)
    np.testing.assert_allclose(pd_torque(jac, error, theta, theta_dot, 250.0, 1.5, 0.7), expected)
    ctrl = policy.act(np.zeros(3))
    np.testing.assert_allclose(ctrl, np.clip(expected / plant.actuator_gear, -1, 1))


@pytest.mark.parametrize(
    ("name", "params", "bound"),
    [
        ("arm2d", {"dof": 2}, 0.05),
        ("arm3d", {"dof": 3, "task": "line"}, 0.06),
        ("arm3d", {"dof": 3, "task": "circle"}, 0.07),
    ],
)
def test_the_controller_tracks(plugins, name, params, bound):
    """RMS error over 1000 steps below ``bound``: measured 0.036 / 0.041 / 0.049 m with the default gains
    (benchmarks/tune_pd_gains.py); the bound leaves ~40 % margin and is far below both the target's
    amplitude (0.15-0.18 m) and the zero-torque error."""
    agent = plugins.agents.get(name)
    info = agent.info(params)
    collector = RolloutCollector(agent.make_env(params), rollouts=2, steps=1000, seed=0, dt=info.dt)
    defaults = JacobianTransposePD().default_hyperparameters()
    tracked = rms_error(collector.collect(PDPolicy(defaults)).task_error).mean()
    idle = rms_error(collector.collect(PDPolicy({"k": 0.0, "A": 0.0, "B": 0.0})).task_error).mean()
    assert tracked < bound
    assert tracked < idle / 3


def test_pd_conforms_and_yields_one_checkpoint(plugins):
    assert check_algorithm(JacobianTransposePD(), plugins.agents.get("arm3d"), {"dof": 3}) == [0]


def test_pd_is_refused_on_an_agent_without_a_tracked_site(tmp_path):
    suite = tmp_path / "s.toml"
    suite.write_text(
        '[suite]\nname = "x"\n[[agents]]\nname = "halfcheetah"\n[algorithms.pd]\n[training]\nsteps = 10\n'
    )
    result = run_cli("validate", str(suite))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "algorithm 'pd' cannot drive this agent" in result.stderr
    # the refusal names what is missing and where it is documented, one line
    assert "TrackedPoint (the tracked point and its target" in result.stderr
    assert "docs/plugins.md#trackedpoint" in result.stderr and "docs/plugins.md#taskjacobian" in result.stderr
    assert "It offers: ActuatedJoints, MujocoModel, StartSpread." in result.stderr


@pytest.mark.slow
def test_pd_next_to_sac_in_the_arm_suite(arm_pd_smoke):
    """`synbench run suites/arm_pd.toml --profile smoke` (2 seeds), shared with the golden test."""
    report = report_json(arm_pd_smoke)  # what the run printed with --format json
    line = report["tables"][0]
    assert line["agent"] == "Arm3D-3dof-line"
    assert line["columns"][:3] == ["performance", "convergence_steps", "ee_index"]
    rows = {row["algorithm"]: row for row in line["rows"]}
    pd_row, sac_row = rows["pd"], rows["sac"]
    assert pd_row["metrics"]["performance"]["mean"] < 0.06  # RMS error of the PD controller (m)
    assert pd_row["metrics"]["ee_index"]["mean"] > 0
    assert pd_row["metrics"]["dsa"]["mean"] is None and pd_row["metrics"]["sea"]["mean"] is None  # n/a
    assert sac_row["metrics"]["sea"]["mean"] is not None
    pd_cells = [c for c in report["cells"] if c["algorithm"] == "pd"]
    assert all([cp["step"] for cp in c["checkpoints"]] == [0] for c in pd_cells)
    rendered = run_cli("report", str(arm_pd_smoke), "--format", "rich")
    assert "E-E index" in rendered.stdout and "RMS error [m]" in rendered.stdout  # brackets not eaten
