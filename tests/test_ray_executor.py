"""The Ray executor on a local Ray instance: the same results as locally; refusals of unusable addresses."""

from __future__ import annotations

import json
import shutil
import socket
import tempfile
from pathlib import Path

import pytest
from conftest import REPO, run_cli

pytest.importorskip("ray")  # installed with the dev extra; a user without Ray gets DependencyNotInstalled

FAKE_SUITE = REPO / "tests" / "suites" / "fake.toml"


def _closed_port() -> int:
    """A local TCP port nothing listens on (bound, then released)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture
def stale_ray_tmpdir():
    """A Ray temp directory whose ``ray_current_cluster`` names a head that is gone (a dead `ray start`).

    ``ray.init()`` without an address would try to attach to it and wait for minutes; synbench must start
    its own local instance instead. Short, under /tmp: Ray's socket paths must stay short.
    """
    root = Path(tempfile.mkdtemp(prefix="sbt", dir="/tmp"))
    (root / "ray").mkdir()
    (root / "ray" / "ray_current_cluster").write_text(f"127.0.0.1:{_closed_port()}")
    yield root
    shutil.rmtree(root, ignore_errors=True)


def _cells(result) -> list[dict]:
    return json.loads(result.stdout)["cells"]


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_a_suite_runs_on_ray_with_the_same_numbers_as_locally(tmp_path, fake_plugin_path, stale_ray_tmpdir):
    env = {"RAY_ADDRESS": "", "RAY_USAGE_STATS_ENABLED": "0", "RAY_TMPDIR": str(stale_ray_tmpdir)}
    common = ("run", str(FAKE_SUITE), "--seeds", "1", "--format", "json")
    ray_run = run_cli(
        *common,
        "--executor",
        "ray",
        "--workers",
        "2",
        "--out",
        str(tmp_path / "ray"),
        pythonpath=fake_plugin_path,
        env=env,
    )
    assert ray_run.returncode == 0, ray_run.stderr
    local_run = run_cli(*common, "--out", str(tmp_path / "local"), pythonpath=fake_plugin_path)
    assert local_run.returncode == 0, local_run.stderr
    on_ray, local = _cells(ray_run), _cells(local_run)
    assert [c["id"] for c in on_ray] == [c["id"] for c in local]
    for a, b in zip(on_ray, local, strict=True):
        assert a["status"] == "done"
        assert [c["metrics"] for c in a["checkpoints"]] == [c["metrics"] for c in b["checkpoints"]]
        assert a["run_metrics"] == b["run_metrics"]
        for checkpoint in a["checkpoints"]:  # the files the tasks sent back, written by the driver
            assert (tmp_path / "ray" / checkpoint["rollout_file"]).is_file()
            assert (tmp_path / "ray" / checkpoint["model_file"]).is_file()


@pytest.mark.parametrize(
    ("address", "expected"),
    [
        ("127.0.0.1:CLOSED", "no Ray cluster answers at"),  # a closed port, chosen in the test
        ("ray://127.0.0.1:10001", "a Ray Client address"),
        ("head-node", "neither HOST:PORT"),
    ],
)
def test_an_unusable_ray_address_is_one_line_exit_2_and_nothing_written(
    tmp_path, fake_plugin_path, address, expected
):
    # the port is picked here, not at collection: pytest-xdist workers must collect the same test ids
    address = address.replace("CLOSED", str(_closed_port()))
    out = tmp_path / "out"
    result = run_cli(
        "run",
        str(FAKE_SUITE),
        "--executor",
        "ray",
        "--out",
        str(out),
        "--quiet",
        pythonpath=fake_plugin_path,
        env={"RAY_ADDRESS": address, "RAY_USAGE_STATS_ENABLED": "0"},
        timeout=120,  # a hang guard: the check itself gives up after 10 s
    )
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: RAY_ADDRESS=") and expected in lines[0], lines
    assert not out.exists()


def test_an_unknown_executor_is_a_user_error():
    result = run_cli("run", str(FAKE_SUITE), "--executor", "slurm")
    assert result.returncode == 2 and "Unknown executor 'slurm'" in result.stderr and "ray" in result.stderr
