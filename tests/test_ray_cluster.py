"""Two Ray nodes on this machine, the second unable to see the results directory: the driver owns the store.

The head and a second node are started with ``ray start`` (1 CPU each), each in a private mount namespace
(``unshare -m``); the second node gets an empty tmpfs over the results directory, so nothing it runs can
read or write there. ``synbench run --executor ray --workers 2`` then runs a suite of the fake agent with a
gated algorithm that holds after its first checkpoint while a gate file exists: the first two cells must
occupy both nodes' single CPUs at once, so cells run on both nodes whatever the machine's speed. Each cell
leaves a marker (outside the results directory) naming its node and what it saw of the results directory.

The second test kills the second node (every process of its mount namespace, SIGKILL) while its cell
holds mid-run, after the driver has stored that cell's first checkpoint; the cell is run again on the
head from its start. Both runs must store every cell exactly once and equal a local run of the suite.

Skipped, with the reason, where a private mount namespace with a tmpfs cannot be made (not root, no
``unshare``, a container without the capability).

Both tests share one cluster and one xdist worker (``pytestmark``): two clusters at once on a 2-core
runner would compete for its CPUs, and a node is known by its mount namespace's inode number, which the
kernel reuses once a namespace is gone; each node therefore holds its namespace open (``RayNode.pin``)
until it is killed, and killing a node twice does nothing the second time.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from conftest import REPO, SYNBENCH, make_plugin_dist, run_cli
from gated_plugin import GATED_PLUGIN

pytest.importorskip("ray")

pytestmark = pytest.mark.xdist_group("ray_cluster")

HANG_GUARD_SECONDS = 300.0
"""Longest wait for any condition (a node up, a cell started, a run ended): a guard against a hang only."""

RAY = str(Path(sys.executable).with_name("ray"))

MARKED_PLUGIN = """
import json, os, time, uuid
from pathlib import Path

from synbench import hookimpl
from synbench.testing import FakeAgent
from synbench_gated import GatedAlgorithm


class MarkedAlgorithm(GatedAlgorithm):
    # the gated algorithm (tests/gated_plugin.py) that leaves a marker when it starts: its node and what
    # it sees of the results directory

    def on_start(self, context):
        results = Path(os.environ["SYNBENCH_TEST_RESULTS"])
        marker = {
            "joints": context.agent.params["joints"],
            "seed": context.seed,
            "node": os.environ.get("SYNBENCH_TEST_NODE", "driver"),
            "sees": sorted(os.listdir(results)) if results.is_dir() else None,
            "time": time.time(),
            "pid": os.getpid(),
        }
        markers = Path(os.environ["SYNBENCH_TEST_MARKERS"])
        (markers / f"{uuid.uuid4().hex}.json").write_text(json.dumps(marker))


@hookimpl
def register_agents(register):
    register(FakeAgent())


@hookimpl
def register_algorithms(register):
    register(MarkedAlgorithm(name="marked", description="marks its node, holds while a gate exists"))
"""

SUITE = """
seeds = 2

[suite]
name = "two-nodes"

[[agents]]
name = "fake"
sweep = { param = "joints", values = [2, 3] }

[algorithms.marked]

[training]
steps = 300
checkpoints = 3

[evaluation]
rollouts = 4
steps = 80
"""


def _namespace_problem(scratch: Path) -> str | None:
    """Why a private mount namespace with a tmpfs cannot be made here (``None``: it can)."""
    if not sys.platform.startswith("linux"):
        return "needs Linux mount namespaces"
    if os.geteuid() != 0:
        return "needs root: `unshare -m` and a tmpfs mount hide the results directory from the second node"
    unshare = shutil.which("unshare")
    if unshare is None:
        return "needs `unshare` (util-linux) to start the second node in a private mount namespace"
    probe = scratch / "probe"
    probe.mkdir()
    command = f"mount -t tmpfs synbench-probe {probe} && touch {probe}/inside"
    result = subprocess.run(
        [unshare, "-m", "--propagation", "private", "sh", "-c", command],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    if result.returncode != 0:
        return f"cannot make a private mount namespace with a tmpfs: {result.stderr.strip()[:200]}"
    if (probe / "inside").exists():
        return "a tmpfs mounted in a private mount namespace is visible outside it"
    return None


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _ports() -> list[str]:
    """Ports of one node's own servers, free now, so that two nodes on one machine do not collide."""
    names = (
        "--node-manager-port",
        "--object-manager-port",
        "--dashboard-agent-listen-port",
        "--dashboard-agent-grpc-port",
        "--runtime-env-agent-port",
        "--metrics-export-port",
    )
    return [value for name in names for value in (name, str(_free_port()))]


def wait_until(
    condition: Callable[[], bool], what: str, alive: Callable[[], str | None] = lambda: None
) -> None:
    """Poll ``condition`` until it holds; fail if ``alive`` reports a death or the hang guard passes."""
    deadline = time.monotonic() + HANG_GUARD_SECONDS
    while not condition():
        problem = alive()
        if problem:
            pytest.fail(f"{problem} while waiting for {what}")
        if time.monotonic() > deadline:
            pytest.fail(f"no {what} within {HANG_GUARD_SECONDS:.0f} s (a hang guard, not a speed limit)")
        time.sleep(0.2)


@dataclass
class RayNode:
    """One ``ray start --block`` in its own mount namespace; its log in ``log``.

    ``pin`` is an open descriptor of that namespace: while it is open the namespace lives on, so no other
    node's namespace can get its inode number (``namespace``) and be taken for this node's.
    """

    process: subprocess.Popen
    log: Path
    namespace: str
    pin: int | None = None

    def problem(self) -> str | None:
        if self.process.poll() is None:
            return None
        return f"the Ray node ended (exit {self.process.returncode}): {self.log.read_text()[-1500:]}"

    def members(self) -> list[int]:
        """Pids of every process in this node's mount namespace."""
        pids = []
        for entry in Path("/proc").glob("[0-9]*"):
            try:
                if os.readlink(entry / "ns" / "mnt") == self.namespace:
                    pids.append(int(entry.name))
            except OSError:
                continue
        return pids

    def kill(self) -> None:
        """SIGKILL every process of the node at once (a machine that dies), and wait until none is left.

        Then the namespace is let go; a second call does nothing (its inode number may be another's now).
        """
        if self.pin is None:
            return
        for pid in self.members():
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        self.process.wait(timeout=60)
        wait_until(lambda: not [p for p in self.members() if _alive(p)], "the killed node's processes gone")
        os.close(self.pin)
        self.pin = None


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def start_node(
    name: str, args: list[str], env: dict[str, str], base: Path, hide: Path | None = None
) -> RayNode:
    """``ray start ARGS --block`` in a private mount namespace (a tmpfs over ``hide``); wait until up."""
    log = base / f"{name}.log"
    ray_start = " ".join([RAY, "start", "--block", *args])
    script = f"mount -t tmpfs synbench-hidden {hide} && exec {ray_start}" if hide else f"exec {ray_start}"
    process = subprocess.Popen(
        ["unshare", "-m", "--propagation", "private", "sh", "-c", script],
        env={**env, "SYNBENCH_TEST_NODE": name},
        stdout=log.open("w"),
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    wait_until(lambda: os.path.exists(f"/proc/{process.pid}/ns/mnt"), f"node {name}'s process")
    node = RayNode(process, log, "")
    wait_until(
        lambda: process.poll() is not None or _in_own_namespace(process.pid), f"node {name}'s namespace"
    )
    try:
        pin = os.open(f"/proc/{process.pid}/ns/mnt", os.O_RDONLY)
    except OSError as error:  # it ended before its namespace was pinned
        pytest.fail(node.problem() or f"node {name}'s namespace: {error}")
    node.namespace = os.readlink(f"/proc/self/fd/{pin}")  # the pinned namespace itself, not the pid's now
    if node.namespace == os.readlink("/proc/self/ns/mnt"):
        os.close(pin)
        pytest.fail(node.problem() or f"node {name} is not in a namespace of its own")
    node.pin = pin
    wait_until(lambda: "Ray runtime started" in log.read_text(), f"node {name} up", node.problem)
    return node


def _in_own_namespace(pid: int) -> bool:
    try:
        return os.readlink(f"/proc/{pid}/ns/mnt") != os.readlink("/proc/self/ns/mnt")
    except OSError:
        return False


@dataclass
class Cluster:
    base: Path
    results: Path
    markers: Path
    gate: Path
    suite: Path
    env: dict[str, str]
    address: str
    nodes: list[RayNode]

    def add_worker(self) -> RayNode:
        args = [
            "--address",
            self.address,
            "--num-cpus",
            "1",
            "--object-store-memory",
            str(100 * 2**20),
            "--temp-dir",
            str(self.base / f"w{len(self.nodes)}"),
            *_ports(),
        ]
        node = start_node("worker", args, self.env, self.base, hide=self.results)
        self.nodes.append(node)
        return node

    def marks(self) -> list[dict]:
        return sorted(
            (json.loads(p.read_text()) for p in self.markers.glob("*.json")), key=lambda m: m["time"]
        )


@pytest.fixture(scope="module")
def cluster() -> Iterator[Cluster]:
    """A Ray head (1 CPU) in its own mount namespace, and the paths the tests share; torn down at the end."""
    base = Path(tempfile.mkdtemp(prefix="sbr", dir="/tmp"))  # short: Ray's socket paths must stay short
    nodes: list[RayNode] = []
    try:
        problem = _namespace_problem(base)
        if problem:
            pytest.skip(problem)
        results, markers = base / "results", base / "markers"
        results.mkdir()
        markers.mkdir()
        site = make_plugin_dist(
            base / "site",
            "synbench-marked",
            {"synbench_gated": GATED_PLUGIN, "synbench_marked": MARKED_PLUGIN},
            {"marked": "synbench_marked"},
        )
        suite = base / "two-nodes.toml"
        suite.write_text(SUITE)
        env = {
            **os.environ,
            "PYTHONPATH": os.pathsep.join(filter(None, [str(site), os.environ.get("PYTHONPATH")])),
            "RAY_USAGE_STATS_ENABLED": "0",
            "RAY_AUTH_TOKEN": secrets.token_hex(32),  # Ray 2.61 authenticates every cluster by default
            "SYNBENCH_TEST_RESULTS": str(results),
            "SYNBENCH_TEST_MARKERS": str(markers),
            "SYNBENCH_TEST_GATE": str(base / "gate"),
        }
        env.pop("RAY_ADDRESS", None)
        port = _free_port()
        head_args = [
            "--head",
            "--port",
            str(port),
            "--num-cpus",
            "1",
            "--include-dashboard",
            "false",
            "--disable-usage-stats",
            "--object-store-memory",
            str(100 * 2**20),
            "--temp-dir",
            str(base / "h"),
            *_ports(),
        ]
        nodes.append(start_node("head", head_args, env, base))
        yield Cluster(base, results, markers, base / "gate", suite, env, f"127.0.0.1:{port}", nodes)
    finally:
        for node in nodes:
            node.kill()
        shutil.rmtree(base, ignore_errors=True)


@pytest.fixture
def worker(cluster: Cluster) -> Iterator[RayNode]:
    """A second node (1 CPU) that cannot see the results directory; killed at the end of the test."""
    node = cluster.add_worker()
    yield node
    node.kill()
    for marker in cluster.markers.glob("*.json"):
        marker.unlink()
    cluster.gate.unlink(missing_ok=True)


@pytest.fixture(scope="module")
def local_numbers(cluster: Cluster) -> dict:
    """Every checkpoint's metrics and every cell's run-level metrics of a local run of the suite."""
    out = cluster.base / "local"
    env = {k: v for k, v in cluster.env.items() if k != "SYNBENCH_TEST_GATE"}
    env["SYNBENCH_TEST_GATE"] = str(cluster.base / "no-gate")
    result = run_cli("run", str(cluster.suite), "--out", str(out), "--workers", "1", "--quiet", env=env)
    assert result.returncode == 0, result.stderr
    for marker in cluster.markers.glob("*.json"):
        marker.unlink()
    return _numbers(out)


def _numbers(out: Path) -> dict:
    report = run_cli("report", str(out), "--format", "json")
    assert report.returncode == 0, report.stderr
    return {
        c["id"]: {
            "status": c["status"],
            "checkpoints": [(k["step"], k["metrics"], k["curves"]) for k in c["checkpoints"]],
            "run_metrics": c["run_metrics"],
        }
        for c in json.loads(report.stdout)["cells"]
    }


def _stored_checkpoints(out: Path) -> int:
    db = out / "synbench.db"
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=30) as connection:
            return connection.execute("SELECT COUNT(*) FROM checkpoints").fetchone()[0]
    except sqlite3.OperationalError:  # not created yet
        return 0


def _start_run(cluster: Cluster, out: Path, quiet: bool = True) -> subprocess.Popen:
    """``synbench run --executor ray`` of the suite into ``out``, as the driver of the cluster.

    Not ``quiet``: stderr (a pipe, not a terminal) carries the plain progress lines.
    """
    command = [*SYNBENCH, "run", str(cluster.suite), "--executor", "ray", "--workers", "2", "--out", str(out)]
    return subprocess.Popen(
        [*command, "--quiet"] if quiet else command,
        cwd=REPO,
        env={**cluster.env, "RAY_ADDRESS": cluster.address},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _both_nodes_hold_a_cell(cluster: Cluster, out: Path, run: subprocess.Popen) -> None:
    """Wait until a cell runs on each node and the driver stored the first checkpoint of both."""

    def ended() -> str | None:
        if run.poll() is None:
            return None
        return f"synbench run ended (exit {run.returncode}): {run.stderr.read()[-2000:]}"

    wait_until(
        lambda: {m["node"] for m in cluster.marks()} == {"head", "worker"} and _stored_checkpoints(out) >= 2,
        "a cell on each node with its first checkpoint stored by the driver",
        ended,
    )


def _files(out: Path) -> list[str]:
    return sorted(str(p.relative_to(out)) for p in (out / "cells").rglob("*") if p.is_file())


def _report(cluster: Cluster, title: str, out: Path, numbers: dict, extra: str = "") -> None:
    lines = [f"{title}: {len(numbers)} cells"]
    for mark in cluster.marks():
        lines.append(f"  fake(joints={mark['joints']}) seed {mark['seed']}: started on {mark['node']}")
    stored = sum(len(c["checkpoints"]) for c in numbers.values())
    lines.append(f"  store: {stored} checkpoints, {len(_files(out))} files")
    print("\n".join(lines) + extra)


def _assert_complete_and_equal(out: Path, numbers: dict, local: dict) -> None:
    assert numbers == local  # every cell done, every checkpoint's metrics and curves, every run-level metric
    assert all(
        c["status"] == "done" and [k[0] for k in c["checkpoints"]] == [100, 200, 300]
        for c in numbers.values()
    )
    expected = sorted(
        f"cells/{cid}/{kind}/{step}.{ext}"
        for cid in numbers
        for step in (100, 200, 300)
        for kind, ext in (("rollouts", "npz"), ("models", "npy"))
    )
    assert _files(out) == expected  # each checkpoint's files once, nothing left of a lost attempt


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_cells_run_on_both_nodes_and_only_the_driver_writes_the_store(cluster, local_numbers, worker):
    cluster.gate.touch()
    out = cluster.results / "both"
    run = _start_run(cluster, out)
    _both_nodes_hold_a_cell(cluster, out, run)
    cluster.gate.unlink()
    _, stderr = run.communicate(timeout=HANG_GUARD_SECONDS)
    assert run.returncode == 0, stderr
    numbers = _numbers(out)
    _report(cluster, "two nodes", out, numbers)
    marks = cluster.marks()
    assert {m["node"] for m in marks} == {"head", "worker"} and len(marks) == 4
    assert all(m["sees"] == [] for m in marks if m["node"] == "worker")  # the tmpfs: not the driver's files
    assert all("both" in m["sees"] for m in marks if m["node"] == "head")
    _assert_complete_and_equal(out, numbers, local_numbers)


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_a_node_killed_mid_cell_is_rerun_from_its_start_and_the_store_stays_exact(
    cluster, local_numbers, worker
):
    cluster.gate.touch()
    out = cluster.results / "killed"
    run = _start_run(cluster, out, quiet=False)
    _both_nodes_hold_a_cell(cluster, out, run)
    lost = next(m for m in cluster.marks() if m["node"] == "worker")
    worker.kill()  # mid-cell: its cell holds after its first checkpoint, which the driver has stored
    killed = time.time()
    cluster.gate.unlink()
    _, stderr = run.communicate(timeout=HANG_GUARD_SECONDS)
    assert run.returncode == 0, stderr
    numbers = _numbers(out)
    restarted = [line for line in stderr.splitlines() if "status=restarted" in line]
    _report(
        cluster,
        "second node killed mid-cell",
        out,
        numbers,
        f"\n  killed the second node while fake(joints={lost['joints']}) seed {lost['seed']} ran on it\n  "
        + "\n  ".join(restarted),
    )
    assert len(restarted) == 1 and restarted[0].endswith(" attempt=2")  # the run said so
    again = [m for m in cluster.marks() if (m["joints"], m["seed"]) == (lost["joints"], lost["seed"])]
    assert [m["node"] for m in again] == ["worker", "head"] and again[1][
        "time"
    ] > killed  # rerun from its start
    assert len(cluster.marks()) == 5
    _assert_complete_and_equal(out, numbers, local_numbers)


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_the_driver_killed_leaves_no_task_running_and_the_same_command_resumes(
    cluster, local_numbers, worker
):
    cluster.gate.touch()
    out = cluster.results / "driver-killed"
    run = _start_run(cluster, out)
    _both_nodes_hold_a_cell(cluster, out, run)
    tasks = [m["pid"] for m in cluster.marks()]
    stored = _stored_checkpoints(out)
    run.kill()  # SIGKILL: no finally, no atexit, no cancelling
    run.communicate(timeout=HANG_GUARD_SECONDS)
    wait_until(lambda: not any(_alive(pid) for pid in tasks), "the killed driver's tasks ended by Ray")
    cluster.gate.unlink()
    assert _stored_checkpoints(out) == stored  # nothing else writes the store
    resumed = _start_run(cluster, out)
    _, stderr = resumed.communicate(timeout=HANG_GUARD_SECONDS)
    assert resumed.returncode == 0, stderr
    numbers = _numbers(out)
    _report(cluster, "driver killed, then the same command", out, numbers)
    _assert_complete_and_equal(out, numbers, local_numbers)
