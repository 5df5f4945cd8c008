"""suites/gymnasium.toml: SAC vs TD3 on Gymnasium's Walker2d, Hopper, Ant and Humanoid, every profile."""

from __future__ import annotations

import pytest
from conftest import REPO, run_cli

from synbench.config.suite import load_suite
from synbench.execution.cells import expand_cells
from synbench.plugins import load_plugins
from synbench.store import Store

SUITE = REPO / "suites" / "gymnasium.toml"


def test_every_profile_expands_with_termination_off_and_a_distance_window():
    counts = {}
    for profile in (None, "paper", "quick", "smoke"):
        cells = expand_cells(load_suite(SUITE, profile), load_plugins())
        counts[profile] = len(cells)
        for cell in cells:
            assert cell.agent == "gymnasium" and cell.agent_params["kwargs"] == {
                "terminate_when_unhealthy": False
            }
            assert cell.settings.window.kind == "distance" and cell.episode_steps == 1000
    assert counts == {None: 40, "paper": 40, "quick": 24, "smoke": 16}
    ids = {c.agent_params["id"] for c in expand_cells(load_suite(SUITE), load_plugins())}
    assert ids == {"Walker2d-v5", "Hopper-v5", "Ant-v5", "Humanoid-v5"}


def _run_smoke(tmp_path, *only: str):
    out = tmp_path / "smoke"
    result = run_cli("run", str(SUITE), "--profile", "smoke", "--workers", "2", "--out", str(out), *only)
    assert result.returncode == 0, result.stderr
    store = Store.open(out)
    try:
        cells = store.cells(store.latest_run()["cells"])
        assert {c["status"] for c in cells} == {"done"}
        for cell in cells:
            checkpoints = store.checkpoints(cell["id"])
            assert [c["step"] for c in checkpoints] == [200, 400]
            assert all(c["metrics"]["energy"] > 0 and c["window"] is not None for c in checkpoints)
    finally:
        store.close()
    return result.stdout, cells


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_the_smoke_profile_runs_sac_and_td3_on_the_hopper(tmp_path):
    stdout, cells = _run_smoke(tmp_path, "--only", "label=Hopper")
    assert len(cells) == 4 and "Hopper" in stdout and "FSA" in stdout


@pytest.mark.slow
def test_the_whole_smoke_profile_runs(tmp_path):
    stdout, cells = _run_smoke(tmp_path)
    assert len(cells) == 16
    for label in ("Walker2d", "Hopper", "Ant", "Humanoid"):
        assert label in stdout
