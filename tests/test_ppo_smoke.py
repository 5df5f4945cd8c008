"""rsl-rl PPO through `synbench run` on HalfCheetah and Arm2D: checkpoints where asked, metrics finite."""

from __future__ import annotations

import json
import math

import pytest
from conftest import REPO, run_cli


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_ppo_smoke_run_on_halfcheetah_and_arm2d(tmp_path):
    out = tmp_path / "ppo"
    result = run_cli(
        "run", str(REPO / "tests" / "suites" / "ppo_smoke.toml"), "--out", str(out), "--format", "json"
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert [t["agent"] for t in report["tables"]] == ["HC", "Arm2D"]
    for cell in report["cells"]:
        assert cell["status"] == "done" and cell["algorithm"] == "ppo"
        assert [c["step"] for c in cell["checkpoints"]] == [256, 512]  # the suite's env steps exactly
        names = ["sa", "spatial_sa", "performance", "energy", "energy_ref", "energy_index", "return"]
        names += (
            ["performance_energy"] if cell["performance"] == "distance" else ["ee_index", "joint_correlation"]
        )
        for checkpoint in cell["checkpoints"]:
            for name in names:
                value = checkpoint["metrics"][name]
                assert value is not None and math.isfinite(value), (cell["agent_label"], name)
            assert (out / checkpoint["model_file"]).is_file()
        for name in ("fsa", "dsa", "sea", "performance", "energy"):
            assert math.isfinite(cell["run_metrics"][name]), name
