"""The example third-party plugin: pip-installed, discovered through its entry point, used, uninstalled."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import REPO, run_cli

EXAMPLE = REPO / "examples" / "synbench-random"


def pip(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pip", *args], capture_output=True, text=True, check=False)


def listed_plugins() -> dict[str, dict]:
    result = run_cli("plugins", "--json")
    assert result.returncode == 0, result.stderr
    return {entry["name"]: entry for entry in json.loads(result.stdout)}


@pytest.fixture
def installed_example():
    install = pip("install", "--no-build-isolation", "--no-deps", "--quiet", str(EXAMPLE))
    assert install.returncode == 0, install.stderr
    try:
        yield
    finally:
        uninstall = pip("uninstall", "--yes", "--quiet", "synbench-random")
        assert uninstall.returncode == 0, uninstall.stderr


def test_example_plugin_is_discovered_used_and_gone_after_uninstall(installed_example, tmp_path):
    entry = listed_plugins()["random"]
    assert (entry["status"], entry["distribution"], entry["version"]) == ("ok", "synbench-random", "0.1.0")
    assert entry["registered"] == {"algorithms": ["random"], "metrics": ["action_jerk"]}

    result = run_cli("run", str(EXAMPLE / "random.toml"), "--out", str(tmp_path / "out"), "--format", "json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert len(report["cells"]) == 3
    for cell in report["cells"]:
        assert [c["step"] for c in cell["checkpoints"]] == [0]
        jerk = cell["checkpoints"][0]["metrics"]["action_jerk"]
        assert jerk == pytest.approx(4.0, rel=0.1)  # uniform in [-1, 1]: E‖Δa‖² = 6 joints × 2/3
        assert cell["run_metrics"]["dsa"] is None and cell["run_metrics"]["sea"] is None  # not applicable

    own_tests = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(EXAMPLE / "tests")],
        capture_output=True,
        text=True,
        cwd=EXAMPLE,
        check=False,
    )
    assert own_tests.returncode == 0, own_tests.stdout + own_tests.stderr


def test_example_plugin_is_absent_unless_installed():
    assert "random" not in listed_plugins()
