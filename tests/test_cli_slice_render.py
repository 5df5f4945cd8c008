"""``synbench run/validate --only`` slices and ``synbench render``, through the command line."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import REPO, invoke_cli, run_cli

from synbench.store import Store

pytestmark = pytest.mark.xdist_group("slice_render")  # one xdist worker: the store runs once
SUITE = ["suites/arm_pd.toml", "--profile", "smoke", "--algo", "pd", "--seeds", "1"]


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """A slice run (1 of the 3 PD cells), then a wider slice, which skips the first slice's cell.

    The 3-DOF arms only (the 7-DOF cell's rollouts and validity cost most, and no test here needs it).
    """
    out = tmp_path_factory.mktemp("slice") / "arm_pd"
    sliced = run_cli("run", *SUITE, "--only", "task=line", "--out", str(out), "--format", "json")
    assert sliced.returncode == 0, sliced.stderr
    assert "1 cells (--only selected 1 of 3), 0 already done, 1 to run" in sliced.stderr
    wider = run_cli("run", *SUITE, "--only", "dof=3", "--out", str(out), "--format", "json")
    assert wider.returncode == 0, wider.stderr
    assert "2 cells (--only selected 2 of 3), 1 already done, 1 to run" in wider.stderr
    return out


def cell_ids(out) -> dict[str, str]:
    db = Store.open(out)
    try:
        return {c["agent_label"]: c["id"] for c in db.cells()}
    finally:
        db.close()


def test_validate_only_lists_the_cells_a_slice_would_run(store):
    result = invoke_cli(
        "validate",
        str(REPO / "suites" / "arm_pd.toml"),
        "--profile",
        "smoke",
        "--only",
        "dof=3",
        "--only",
        "algo=pd",
    )
    assert result.returncode == 0, result.stderr
    assert "--only selects 4 of 12 cells:" in result.stdout  # dof 3: line and circle × pd × 2 seeds
    listed = [line.split()[0] for line in result.stdout.splitlines() if line.startswith("    ")]
    assert len(listed) == 4 and all("-pd-" in cid and "3dof" in cid for cid in listed)
    assert {cell_ids(store)["Arm3D-3dof-line"], cell_ids(store)["Arm3D-3dof-circle"]} <= set(listed)


@pytest.mark.parametrize(
    "only, words",
    [
        ("dfo=3", "--only dfo=3: no configuration of this suite has a key 'dfo'. Did you mean 'dof'?"),
        ("task=square", "--only task=square: matches no cell; task takes 'line', 'circle'"),
        ("dof", "expected KEY=VALUE"),
    ],
)
def test_an_only_that_selects_nothing_exits_2_with_one_line(tmp_path, only, words):
    suite = [str(REPO / SUITE[0]), *SUITE[1:]]
    result = invoke_cli("run", *suite, "--only", only, "--out", str(tmp_path / "x"))
    assert result.returncode == 2 and words in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "x").exists()


def _decoded(path) -> np.ndarray:
    import imageio.v3 as iio

    return iio.imread(path, index=None)


def test_render_replays_a_rollout_into_a_gif(store, tmp_path):
    cell = cell_ids(store)["Arm3D-3dof-circle"]
    out = tmp_path / "arm.gif"
    args = ["render", str(store), "--cell", cell, "--step", "0", "--output", str(out)]
    result = run_cli(*args, "--frames", "50", "--width", "64", "--height", "48")
    if result.returncode == 2 and "cannot render offscreen" in result.stderr:
        pytest.skip(f"no OpenGL backend here: {result.stderr.strip()}")
    assert result.returncode == 0, result.stderr
    assert "50 frames" in result.stderr and "within 0.0e+00 of the stored ones" in result.stderr
    frames = _decoded(out)
    assert frames.shape == (50, 48, 64, 3)
    assert np.abs(frames[-1].astype(int) - frames[0]).sum() > 0  # the arm moves
    assert len({frame.tobytes() for frame in frames}) > 25


@pytest.mark.parametrize(
    "args, words",
    [
        (["--cell", "nope", "--step", "0"], "no cell 'nope' in this store; its cells: Arm3D-"),
        (["--cell", "{line}", "--step", "7"], "has no checkpoint at step 7; its checkpoints: 0"),
        (["--cell", "{line}", "--step", "0", "--rollout", "99"], "no rollout 99; valid: 0..2"),
    ],
)
def test_render_refuses_an_unknown_cell_step_or_rollout(store, tmp_path, args, words):
    args = [a.replace("{line}", cell_ids(store)["Arm3D-3dof-line"]) for a in args]
    result = invoke_cli("render", str(store), *args, "--output", str(tmp_path / "x.gif"))
    assert result.returncode == 2 and words in result.stderr, result.stderr
    assert "Traceback" not in result.stderr


def test_render_without_an_opengl_backend_says_what_to_install(store, tmp_path):
    cell = cell_ids(store)["Arm3D-3dof-line"]
    args = ["render", str(store), "--cell", cell, "--step", "0", "--output", str(tmp_path / "x.gif")]
    result = run_cli(*args, env={"MUJOCO_GL": "no-such-backend"})
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "MUJOCO_GL='no-such-backend' names no OpenGL backend" in lines[0]
    assert "apt-get install libegl1" in lines[0] and "Traceback" not in result.stderr
    mp4 = run_cli(*args[:-1], str(tmp_path / "x.mp4"))
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        assert mp4.returncode == 2 and "pip install imageio-ffmpeg" in mp4.stderr, mp4.stderr


def test_the_mujoco_agent_turns_a_renderer_failure_into_a_user_error(monkeypatch):
    import mujoco

    from synbench.errors import DependencyNotInstalled
    from synbench.plugins import create_plugin_manager

    def broken(*args, **kwargs):
        raise mujoco.FatalError("an OpenGL platform library has not been loaded into this process")

    monkeypatch.setattr(mujoco, "Renderer", broken)
    agent = create_plugin_manager().agents.get("arm2d")
    with pytest.raises(
        DependencyNotInstalled, match=r"MuJoCo cannot render offscreen .*apt-get install libegl1"
    ):
        agent.make_render_env({"dof": 2}, width=32, height=32)
