"""SAC for a few hundred steps on every agent through `synbench run`; every metric computed and finite."""

from __future__ import annotations

import json
import math

import pytest
from conftest import REPO, run_cli

SUITE = REPO / "tests" / "suites" / "all_agents.toml"
ALWAYS = (
    "sa",
    "spatial_sa",
    "performance",
    "return",
    "energy",
    "energy_ref",
    "energy_index",
    "window_length",
)
BY_KIND = {
    "distance": ("performance_energy",),
    "tracking_rms": ("ee_index", "joint_correlation"),
    "height_rms": (),
}


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_sac_runs_on_every_agent_and_every_metric_is_finite(tmp_path):
    result = run_cli("run", str(SUITE), "--out", str(tmp_path / "out"), "--format", "json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    kinds = {}
    for cell in report["cells"]:
        assert cell["status"] == "done", cell["error"]
        assert [c["step"] for c in cell["checkpoints"]] == [150, 300]
        kinds[cell["agent_label"]] = cell["performance"]
        for checkpoint in cell["checkpoints"]:
            metrics = checkpoint["metrics"]
            for name in ALWAYS + BY_KIND[cell["performance"]]:
                if metrics[name] is None and name in ("sa", "spatial_sa", "joint_correlation"):
                    # a saturated (constant) policy output: synergy is undefined and the checkpoint flagged
                    assert "signal std 0 <" in checkpoint["flag_reason"], (cell["id"], checkpoint)
                    continue
                assert metrics[name] is not None and math.isfinite(metrics[name]), (cell["id"], name)
        areas = [c["metrics"]["sa"] for c in cell["checkpoints"] if c["metrics"]["sa"] is not None]
        # FSA is the last defined area; none where every checkpoint saturated (on an AVX2 CPU, one cell's
        # 150- and 300-step policies both did: float32 kernels differ by CPU kind, and so does training)
        assert cell["run_metrics"]["fsa"] == (areas[-1] if areas else None)
        assert (cell["run_metrics"]["sea"] is None) == (len(areas) < 2)
    assert kinds == {
        "HC-2dof": "distance",
        "HC-squat-4dof": "height_rms",
        "FC-heavy-gallop-3ms": "distance",
        "Arm2D-4dof": "tracking_rms",
        "Arm3D-7dof-circle": "tracking_rms",
        "Arm3D-3dof-line": "tracking_rms",
        "Ant-run": "distance",
        "Ant-squat-redundant": "height_rms",
    }
    gallop = next(c for c in report["cells"] if c["agent_label"] == "FC-heavy-gallop-3ms")
    assert gallop["checkpoints"][-1]["metrics"]["gait_phase"] == 1.0  # gallop: right = left
    windows = {c["agent_label"]: c["checkpoints"][-1]["window"] for c in report["cells"]}
    assert windows["Arm2D-4dof"] == [300, 400] and windows["HC-squat-4dof"] == [250, 550]
    assert windows["Ant-run"][0] == 300
