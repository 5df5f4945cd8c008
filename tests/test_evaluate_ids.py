"""`synbench evaluate` names and describes its cells as `synbench run` does: the agent's id parameters
(``synbench.execution.cell.id_parameters``) in the id, its posture joints in the cell.

One real, tiny SB3 SAC run on Gymnasium's Hopper (the `gymnasium` agent, whose parameters gained
``performance`` and ``posture_joints`` after evaluation stores were kept), planned and evaluated for real.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from synbench.execution.cell import cell_id, evaluation_payload, id_hyperparameters
from synbench.planning import EvaluateOptions, plan_evaluation
from synbench.plugins import load_plugins
from synbench.runner import execute
from synbench.store import Store

pytestmark = pytest.mark.xdist_group("evaluate_ids")  # one xdist worker: the module fixture trains once

ENV = "Hopper-v5"
SETTINGS = (
    "evaluation.rollouts=4",
    "evaluation.steps=40",
    "evaluation.window={ start = 5, length = 30 }",
    "agent.kwargs.terminate_when_unhealthy=false",
)
LEGACY_PARAMS = {
    "id": ENV,
    "kwargs": {"terminate_when_unhealthy": False},
    "window_start": 200,
    "window_distance": 25.0,
    "window_length": 500,
    "dt": 0.0,
}
"""The `gymnasium` agent's parameters as cells hashed them before ``performance``, ``posture_joints`` and
``"auto"`` windows existed (the defaults of then): what an evaluation store kept since then holds."""


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory) -> Path:
    """run0/rl_model_60_steps.zip: a plain Stable-Baselines3 SAC run (tiny networks, a few gradient steps)."""
    import gymnasium
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import CheckpointCallback

    folder = tmp_path_factory.mktemp("sac") / "run0"
    env = gymnasium.make(ENV, terminate_when_unhealthy=False)
    model = SAC(
        "MlpPolicy", env, seed=0, device="cpu", learning_starts=40, batch_size=8, buffer_size=100,
        policy_kwargs={"net_arch": [8, 8]},
    )  # fmt: skip
    model.learn(60, callback=CheckpointCallback(60, str(folder), name_prefix="rl_model"))
    return folder


def plan(run: Path, out: Path, *extra: str):
    options = EvaluateOptions(env=ENV, sets=(*SETTINGS, *extra), out=out)
    return plan_evaluation([run], options, load_plugins())


def test_an_evaluated_gymnasium_cell_keeps_its_id_from_before_the_agent_gained_parameters(sac_run, tmp_path):
    evaluation = plan(sac_run, tmp_path / "out")
    (cell,) = evaluation.cells
    assert cell.agent_params["performance"] == "distance" and cell.agent_params["window_start"] == "auto"
    sac = load_plugins().algorithms.get("sac")
    payload = evaluation_payload(
        "gymnasium", LEGACY_PARAMS, "sac", id_hyperparameters(sac, cell.hyperparameters), 0,
        evaluation.suite.evaluation_for(0), cell.evaluated["checkpoints"],
    )  # fmt: skip
    assert cell.id == cell_id(ENV, "sac", 0, payload)
    assert cell.posture_joints == ()


def test_an_evaluated_cell_carries_its_posture_joints_into_the_store(sac_run, tmp_path):
    out = tmp_path / "postures"
    evaluation = plan(sac_run, out, "agent.posture_joints='^(thigh|leg)'")
    (cell,) = evaluation.cells
    assert cell.posture_joints == (0, 1)  # thigh_joint, leg_joint of thigh, leg, foot
    plugins = load_plugins()
    outcomes = execute(evaluation, workers=1, plugins=plugins)
    assert [o.status for o in outcomes] == ["done"], [o.error for o in outcomes]
    store = Store.open(out)
    try:
        (stored,) = store.cells()
        assert stored["posture_joints"] == [0, 1]  # what the report's postural figures read
        (checkpoint,) = store.checkpoints(stored["id"])
        assert checkpoint["metrics"]["posture_vaf2"] is not None
    finally:
        store.close()
