"""The Ray executor runs cells as Ray tasks (a local Ray instance here) with the same results."""

from __future__ import annotations

import json

import pytest
from conftest import REPO, run_cli

pytest.importorskip("ray")  # installed with the dev extra; a user without Ray gets DependencyNotInstalled

FAKE_SUITE = REPO / "tests" / "suites" / "fake.toml"


def test_a_suite_runs_on_ray_with_the_same_numbers_as_locally(tmp_path, fake_plugin_path):
    env = {"RAY_ADDRESS": "", "RAY_USAGE_STATS_ENABLED": "0"}  # empty address: a local Ray instance
    ray_run = run_cli(
        "run",
        str(FAKE_SUITE),
        "--seeds",
        "1",
        "--executor",
        "ray",
        "--workers",
        "2",
        "--out",
        str(tmp_path / "ray"),
        "--format",
        "json",
        pythonpath=fake_plugin_path,
        env=env,
    )
    assert ray_run.returncode == 0, ray_run.stderr
    local_run = run_cli(
        "run",
        str(FAKE_SUITE),
        "--seeds",
        "1",
        "--out",
        str(tmp_path / "local"),
        "--format",
        "json",
        pythonpath=fake_plugin_path,
    )
    assert local_run.returncode == 0, local_run.stderr
    on_ray, local = json.loads(ray_run.stdout), json.loads(local_run.stdout)
    assert [c["id"] for c in on_ray["cells"]] == [c["id"] for c in local["cells"]]
    for a, b in zip(on_ray["cells"], local["cells"], strict=True):
        assert a["status"] == "done"
        assert [c["metrics"] for c in a["checkpoints"]] == [c["metrics"] for c in b["checkpoints"]]


def test_an_unknown_executor_is_a_user_error():
    result = run_cli("run", str(FAKE_SUITE), "--executor", "slurm")
    assert result.returncode == 2 and "Unknown executor 'slurm'" in result.stderr and "ray" in result.stderr
