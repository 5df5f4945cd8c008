"""The worked example agent of docs/plugins.md ("Worked example: a planar arm"), run as a third party would.

Its module and suite are taken from the page itself and installed as a plugin distribution: the agent
passes ``check_agent``; its suite validates and runs ``pd`` and ``sac`` at a tiny budget; the controller
numbers the page states are re-measured; an evaluation its 500-step episodes cannot hold is refused with
the page's words.
"""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, make_plugin_dist, run_cli

from synbench.testing import check_agent

pytestmark = pytest.mark.xdist_group("agent_example")  # one worker builds the module's fixtures once

PAGE = (REPO / "docs" / "plugins.md").read_text(encoding="utf-8")


def _block(marker: str, language: str) -> str:
    found = re.search(rf"<!-- {re.escape(marker)} -->\n```{language}\n(.*?)```", PAGE, re.S)
    assert found, f"docs/plugins.md lacks the block after <!-- {marker} -->"
    return found.group(1)


MODULE = _block("agent-example: planar-arm", "python")
SUITE = _block("agent-example-suite: planar-arm", "toml")


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An installed distribution holding the example module under the entry point ``planar_arm``."""
    root = tmp_path_factory.mktemp("planar-arm") / "site"
    return make_plugin_dist(
        root, "synbench-planar-arm", {"synbench_planar_arm": MODULE}, {"planar_arm": "synbench_planar_arm"}
    )


@pytest.fixture(scope="module")
def example(site: Path):
    """The example module, imported in this process (it registers its Gymnasium id)."""
    spec = importlib.util.spec_from_file_location("synbench_planar_arm", site / "synbench_planar_arm.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["synbench_planar_arm"] = module
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop("synbench_planar_arm", None)


def test_the_example_agent_passes_check_agent(example):
    checked = check_agent(example.PlanarArm(), {})
    assert checked.capabilities == ("TrackedPoint", "TaskJacobian", "ActuatedJoints")
    assert checked.episode_steps == 500
    assert checked.render == "checked" or checked.render.startswith("skipped")
    assert check_agent(example.PlanarArm(), {"radius": 0.12}, truncation=False, render=False).render == (
        "not checked"
    )


def test_the_gains_fit_the_weak_actuators_as_the_page_states(example):
    """docs/plugins.md "Controller gains": 3 rollouts × 500 steps from reset seeds 0-2."""
    from synbench_pd.controller import PDPolicy

    from synbench.execution.collector import RolloutCollector
    from synbench.metrics.energy import rms_error, work_from_steps

    collector = RolloutCollector(example.PlanarArm().make_env({}), rollouts=3, steps=500, seed=0, dt=0.02)
    measured = {}
    for fit in (True, False):
        policy = PDPolicy({"k": 3000.0, "A": 2.0, "B": 3.0, "fit_actuators": fit})
        batch = collector.collect(policy)
        assert policy.scale == (0.04 if fit else 1.0)
        measured[fit] = (
            float(rms_error(batch.task_error).mean()),
            float(work_from_steps(batch.work).mean()),
            float(np.mean(np.abs(batch.ctrl) >= 0.999)),
        )
    (error, work, saturated), (raw_error, raw_work, raw_saturated) = measured[True], measured[False]
    assert (round(error, 3), round(work, 1), round(100 * saturated, 1)) == (0.034, 4.9, 1.4)
    assert (round(raw_error, 3), round(raw_work), round(100 * raw_saturated)) == (0.050, 129, 96)


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_the_example_suite_runs_pd_and_sac_and_renders(site, tmp_path):
    suite = tmp_path / "planar-arm.toml"
    suite.write_text(SUITE, encoding="utf-8")
    checked = run_cli("validate", str(suite), pythonpath=site)
    assert checked.returncode == 0, checked.stderr
    assert "ok, 4 cells" in checked.stdout and "note:" not in checked.stdout  # 500 steps = one episode
    out = tmp_path / "out"
    result = run_cli("run", str(suite), "--out", str(out), "--format", "json", pythonpath=site)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    (table,) = report["tables"]
    assert table["agent"] == "planar-arm" and {"performance", "ee_index"} <= set(table["columns"])
    rows = {row["algorithm"]: row["metrics"] for row in table["rows"]}
    assert rows["pd"]["performance"]["mean"] < 0.04 < rows["sac"]["performance"]["mean"]  # RMS error, m
    assert rows["pd"]["dsa"]["mean"] is None and rows["sac"]["dsa"]["mean"] is not None
    assert rows["pd"]["energy"]["mean"] > 0 and rows["pd"]["ee_index"]["mean"] > 0
    for cell in report["cells"]:
        assert all(c["window"] == [100, 300] for c in cell["checkpoints"]), cell["id"]
    pd_cell = next(c["id"] for c in report["cells"] if c["algorithm"] == "pd")
    video = tmp_path / "pd.gif"
    rendered = run_cli(
        "render", str(out), "--cell", pd_cell, "--step", "0", "--frames", "3", "--width", "64",
        "--height", "48", "-o", str(video), pythonpath=site,
    )  # fmt: skip
    if rendered.returncode == 2 and "cannot render offscreen" in rendered.stderr:
        pytest.skip(f"no OpenGL backend here: {rendered.stderr.strip()}")
    assert rendered.returncode == 0, rendered.stderr
    assert video.stat().st_size > 0 and "3 frames" in rendered.stderr
    assert "replayed joint positions within 0.0e+00 of the stored ones" in rendered.stderr


def test_episodes_too_short_for_the_window_are_refused_with_the_pages_numbers(site, tmp_path):
    quoted = re.search(
        r"`(its env ends every episode after 500 steps.*?max_episode_steps >= 700)`", PAGE, re.S
    )
    assert quoted, "docs/plugins.md no longer quotes the refusal"
    suite = tmp_path / "short.toml"
    suite.write_text(
        SUITE.replace("steps = 500", "steps = 720\nwindow = { start = 300, length = 400 }"), encoding="utf-8"
    )
    refused = run_cli("validate", str(suite), pythonpath=site)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert " ".join(quoted.group(1).split()) in refused.stderr
    assert refused.stderr.count("\n") == 1  # one line
    suite.write_text(SUITE.replace("steps = 500", "steps = 1000"), encoding="utf-8")
    noted = run_cli("validate", str(suite), pythonpath=site)
    assert noted.returncode == 0, noted.stderr
    assert "note: planar-arm: rollouts end at step 500 (the env's max_episode_steps)" in noted.stdout
