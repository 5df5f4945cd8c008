"""Package data (MuJoCo assets, the v1 metric table) is found from a checkout and from a wheel install."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

from conftest import REPO

PROBE = textwrap.dedent("""
    import json, synbench_mujoco
    from synbench_mujoco.model import asset_path, available_assets
    from synbench.plugins import load_plugins
    agents = load_plugins().agents
    built = {}
    for name in ("halfcheetah", "fullcheetah", "arm2d", "arm3d", "ant"):
        env = agents.get(name).make_env({})
        built[name] = int(env.unwrapped.model.nu)
    from synbench.store import legacy_metric_table_v1
    legacy = [m["name"] for m in legacy_metric_table_v1()["run"]]  # package data of the core
    print(json.dumps({"package": synbench_mujoco.__file__, "asset": str(asset_path("arm3d.xml")),
                      "assets": list(available_assets()), "nu": built, "legacy": legacy}))
""")


def probe(cwd, env=None) -> dict:
    result = subprocess.run(
        [sys.executable, "-c", PROBE],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**os.environ, **(env or {})},
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


def test_assets_from_the_checkout(tmp_path):
    found = probe(tmp_path)
    assert found["asset"].startswith(str(REPO / "plugins" / "synbench_mujoco" / "assets"))
    assert found["nu"] == {"halfcheetah": 6, "fullcheetah": 12, "arm2d": 2, "arm3d": 7, "ant": 8}
    assert found["legacy"][-1] == "flagged_checkpoints"


def test_assets_from_a_regular_wheel_install(tmp_path):
    wheels, site = tmp_path / "wheels", tmp_path / "site"
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--quiet",
            "-w",
            str(wheels),
            str(REPO),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert build.returncode == 0, build.stderr
    (wheel,) = wheels.glob("synbench-*.whl")
    install = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--quiet", "--target", str(site), str(wheel)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert install.returncode == 0, install.stderr
    found = probe(tmp_path, env={"PYTHONPATH": str(site)})
    assert found["package"].startswith(str(site)), found  # the installed copy, not the checkout
    assert found["asset"].startswith(str(site / "synbench_mujoco" / "assets"))
    assert {"half_cheetah.xml", "full_cheetah.xml", "arm2d.xml", "arm3d.xml", "ant.xml"} <= set(
        found["assets"]
    )
    assert found["nu"] == {"halfcheetah": 6, "fullcheetah": 12, "arm2d": 2, "arm3d": 7, "ant": 8}
    assert "fsa" in found["legacy"]  # the version-1 metric table ships in the wheel
