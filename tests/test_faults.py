"""Killing a run: SIGKILL / SIGTERM / SIGINT of the parent of a 2-worker run, then resume.

Deterministic whatever the machine's speed: the cells use a gated fake algorithm that, after its
first checkpoint, waits while a gate file exists, so every signal lands mid-run; removing the gate lets
a resumed run finish.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import sqlite3
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
from conftest import REPO, SYNBENCH, make_plugin_dist, run_cli
from gated_plugin import GATED_PLUGIN

SUITE = """
seeds = 2

[suite]
name = "faults"

[[agents]]
name = "fake"
sweep = { param = "joints", values = [2, 3] }

[algorithms.gated]

[training]
steps = 300
checkpoints = 3

[evaluation]
rollouts = 4
steps = 80
"""


pytestmark = pytest.mark.xdist_group("faults")  # one xdist worker: the uninterrupted run runs once


@pytest.fixture(scope="module")
def plugin(tmp_path_factory) -> tuple[Path, dict]:
    """The suite file and an environment with the gated plugin on PYTHONPATH."""
    root = tmp_path_factory.mktemp("faults")
    site = make_plugin_dist(
        root / "site", "synbench-gated", {"synbench_gated": GATED_PLUGIN}, {"gated": "synbench_gated"}
    )
    suite = root / "faults.toml"
    suite.write_text(SUITE)
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(filter(None, [str(site), os.environ.get("PYTHONPATH")])),
    }
    return suite, env


@pytest.fixture(scope="module")
def straight(plugin, tmp_path_factory) -> dict:
    """Run metrics of the suite run without interruption (no gate file: nothing holds)."""
    suite, env = plugin
    root = tmp_path_factory.mktemp("straight")
    env = {**env, "SYNBENCH_TEST_GATE": str(root / "no-gate")}
    result = run_cli("run", str(suite), "--out", str(root / "out"), "--quiet", env=env)
    assert result.returncode == 0, result.stderr
    return _run_metrics(root / "out")


@pytest.fixture
def setup(plugin, tmp_path):
    suite, env = plugin
    gate = tmp_path / "gate"
    return suite, gate, {**env, "SYNBENCH_TEST_GATE": str(gate)}


def _group_alive(pgid: int) -> list[int]:
    """Pids of live (non-zombie) processes in process group ``pgid``."""
    alive = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(int(stat.parent.name))
    return alive


def _ended(process: subprocess.Popen, after: str, timeout: float = 60) -> tuple[str, str]:
    """``process.communicate()``; if it has not ended within ``timeout`` s, fail with its threads' stacks.

    ``synbench`` prints every thread's stack on SIGUSR1 (faulthandler), so a hang says where it is.
    """
    try:
        return process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):  # it may end just now
            os.kill(process.pid, signal.SIGUSR1)
            time.sleep(2)
            os.killpg(process.pid, signal.SIGKILL)
        _, stderr = process.communicate()
        pytest.fail(f"the run had not ended {timeout:g} s after {after}; its threads then:\n{stderr}")


def _stored_checkpoints(out: Path) -> int:
    with sqlite3.connect(out / "synbench.db", timeout=30) as db:
        return db.execute("SELECT COUNT(*) FROM checkpoints").fetchone()[0]


def _start(suite: Path, out: Path, env: dict, gate: Path, stderr: Any = subprocess.PIPE) -> subprocess.Popen:
    gate.touch()
    command = [*SYNBENCH, "run", str(suite), "--out", str(out), "--workers", "2", "--quiet"]
    process = subprocess.Popen(
        command,
        cwd=REPO,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=stderr,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if process.poll() is not None:
            pytest.fail(f"the run ended before the signal: {process.stderr.read() if process.stderr else ''}")
        if (out / "synbench.db").exists():
            try:
                if _stored_checkpoints(out) >= 2:  # both workers hold at their first checkpoint
                    return process
            except sqlite3.OperationalError:
                pass
        time.sleep(0.1)
    pytest.fail("no checkpoint within 120 s")


def _run_metrics(out: Path) -> dict:
    result = run_cli("report", str(out), "--format", "json")
    assert result.returncode == 0, result.stderr
    return {c["id"]: c["run_metrics"] for c in json.loads(result.stdout)["cells"]}


@pytest.mark.parametrize(
    "sig",
    [
        pytest.param(signal.SIGKILL, marks=pytest.mark.slow),  # two real runs and a kill: the slow set
        pytest.param(signal.SIGTERM, marks=pytest.mark.slow),  # the slow set: the same path, other signals
        pytest.param(signal.SIGINT, marks=pytest.mark.slow),
    ],
)
def test_killing_the_parent_stops_every_worker_and_a_resume_equals_an_uninterrupted_run(
    setup, straight, tmp_path, sig
):
    suite, gate, env = setup
    out = tmp_path / "killed"
    process = _start(suite, out, env, gate)
    before = _stored_checkpoints(out)
    os.kill(process.pid, sig)  # the parent only: its workers must notice by themselves
    _, stderr = _ended(process, f"{sig.name} reached it")
    expected = {signal.SIGKILL: -signal.SIGKILL, signal.SIGTERM: 143, signal.SIGINT: 130}[sig]
    assert process.returncode == expected, stderr
    if sig != signal.SIGKILL:
        assert "re-run the same command to resume" in stderr and "Traceback" not in stderr
    gate.unlink()  # a surviving worker would now go on and write its remaining checkpoints
    deadline = time.monotonic() + 60  # workers die with the parent (PR_SET_PDEATHSIG): milliseconds here
    while _group_alive(process.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _group_alive(process.pid) == [], "workers outlived their parent by a minute"
    assert _stored_checkpoints(out) == before, "something was written after the parent died"

    resumed = run_cli("run", str(suite), "--out", str(out), "--workers", "2", "--quiet", env=env)
    assert resumed.returncode == 0, resumed.stderr
    assert _run_metrics(out) == straight


@pytest.mark.slow
def test_sigusr1_prints_every_threads_stack_and_the_run_goes_on(setup, tmp_path):
    suite, gate, env = setup
    log = tmp_path / "stderr.txt"
    with log.open("w") as stderr:
        process = _start(suite, tmp_path / "asked", env, gate, stderr=stderr)
        os.kill(process.pid, signal.SIGUSR1)
        deadline = time.monotonic() + 60
        while "Current thread 0x" not in log.read_text() and process.poll() is None:
            assert time.monotonic() < deadline, "no stacks within 60 s of SIGUSR1"
            time.sleep(0.05)
        assert process.poll() is None, "SIGUSR1 ended the run"
        gate.unlink()  # the run then finishes as usual
        assert process.wait(timeout=120) == 0, log.read_text()
    text = log.read_text()
    assert "Current thread 0x" in text and "(most recent call first)" in text
    assert 'synbench/runner.py", line' in text  # the main thread, relaying the cells' messages
