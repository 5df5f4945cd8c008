"""Variability end to end: real SAC training is untouched by it, the store, provenance and reports name it."""

from __future__ import annotations

import io

import numpy as np
import pytest

from synbench.leaderboard import build_report
from synbench.plugins import create_plugin_manager
from synbench.rollout import RolloutBatch
from synbench.runner import run_suite
from synbench.store import Store

# one worker builds the module's fixtures once; the slow set: two real SAC runs
pytestmark = [pytest.mark.xdist_group("variability_run"), pytest.mark.slow]

SUITE = """
seeds = 1

[suite]
name = "variability-e2e"

[[agents]]
name = "arm2d"
params = {{ dof = 4 }}

[algorithms.sac]
hyperparameters = {{ learning_starts = 100, batch_size = 32, net_arch = [32, 32] }}

[training]
steps = 300
checkpoint_every = 150

[evaluation]
rollouts = 3
steps = 720
{variability}
"""


def _run(tmp_path, name: str, variability: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(SUITE.format(variability=variability))
    plan, outcomes = run_suite(path, out=tmp_path / name, workers=1)
    assert [o.status for o in outcomes] == ["done"], [o.error for o in outcomes]
    return plan


def _final_weights(store_dir) -> dict[str, np.ndarray]:
    from stable_baselines3 import SAC

    store = Store.open(store_dir)
    try:
        (cell,) = store.cells()
        last = store.checkpoints(cell["id"])[-1]
    finally:
        store.close()
    model = SAC.load(store_dir / last["model_file"], device="cpu")
    return {k: v.numpy().copy() for k, v in model.policy.state_dict().items()}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("variability")
    plain = _run(tmp, "none", "")
    sampled = _run(tmp, "sampled", 'variability = { kind = "policy_sampling", scale = 1.0 }')
    noisy = _run(tmp, "noisy", 'variability = { kind = "motor_noise", std = 0.1 }')
    return tmp, plain, sampled, noisy


def test_training_is_the_same_whatever_the_evaluation_variability(runs):
    tmp, plain, sampled, noisy = runs
    assert len({plain.cells[0].id, sampled.cells[0].id, noisy.cells[0].id}) == 3
    reference = _final_weights(tmp / "none")
    for name in ("sampled", "noisy"):
        weights = _final_weights(tmp / name)
        assert weights.keys() == reference.keys()
        for key, value in reference.items():
            np.testing.assert_array_equal(weights[key], value, err_msg=f"{name}: {key}")


def test_the_rollouts_differ_as_the_variability_says(runs):
    tmp = runs[0]

    def batch(name: str) -> RolloutBatch:
        store = Store.open(tmp / name)
        try:
            (cell,) = store.cells()
            return RolloutBatch.load(tmp / name / store.checkpoints(cell["id"])[-1]["rollout_file"])
        finally:
            store.close()

    plain, sampled, noisy = batch("none"), batch("sampled"), batch("noisy")
    assert plain.applied_action is None and sampled.applied_action is None
    assert not np.array_equal(sampled.action, plain.action)  # drawn from the policy's Gaussian
    np.testing.assert_array_equal(noisy.ctrl, noisy.applied_action)
    assert not np.array_equal(noisy.applied_action, noisy.action)


def test_provenance_and_every_report_name_the_variability(runs):
    tmp = runs[0]
    store = Store.open(tmp / "noisy")
    try:
        report = build_report(store)
    finally:
        store.close()
    assert report["provenance"]["evaluation_variability"] == {"kind": "motor_noise", "std": 0.1}
    assert report["suite"]["evaluation"]["variability"] == {"kind": "motor_noise", "std": 0.1}
    reporters = create_plugin_manager().reporters
    for name in ("md", "rich", "html"):
        stream = io.StringIO()
        reporters.get(name).render(report, stream)
        text = " ".join(stream.getvalue().split())
        assert "trial-to-trial variability: motor noise on the applied action, std 0.1" in text, name
    store = Store.open(tmp / "none")
    try:
        plain = build_report(store)
    finally:
        store.close()
    assert plain["provenance"]["evaluation_variability"] == {"kind": "none"}
    stream = io.StringIO()
    reporters.get("md").render(plain, stream)
    assert "trial-to-trial variability" not in stream.getvalue()  # (the suite is named variability-e2e)
