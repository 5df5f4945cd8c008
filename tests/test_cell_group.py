"""The robustness grid's cells evaluated together (synbench.execution.cell_group): each one's numbers as if
alone.

On the fake agent (no simulator) with a fake controller, so every grid runs in seconds: a group stores
exactly what each of its cells stores when evaluated on its own, collects alike rollouts once, and a cell
that fails fails alone; ``synbench robustness`` writes every protocol's store as ``synbench evaluate`` of
that protocol alone would, and re-running it skips what is done.
"""

from __future__ import annotations

import dataclasses
import io
import json

import numpy as np
import pytest
from conftest import make_plugin_dist
from store_contents import first_difference, store_contents

from synbench.analysis.robustness import DEFAULT_GRID, robustness_table
from synbench.execution.cell_group import CellGroup, cell_group_messages, group_jobs, group_key
from synbench.execution.cell_messages import CellFailed, CellFinished, CellStarted, CheckpointDone
from synbench.execution.cell_runner import CellJob, cell_messages
from synbench.execution.collector import RolloutCollector
from synbench.plugins import load_plugins
from synbench.runner import execute, plan_run
from synbench.variability import Variability

PLUGIN = """
from synbench import hookimpl
from synbench.testing import FakeAgent, FakeAlgorithm


@hookimpl
def register_agents(register):
    register(FakeAgent())


@hookimpl
def register_algorithms(register):
    register(FakeAlgorithm())
    register(FakeAlgorithm(name="fake-ctrl", description="a fake controller", needs_training=False))
"""

SUITE = """
seeds = 2
[suite]
name = "fake-controls"
[[agents]]
name = "fake"
sweep = { param = "joints", values = [2, 4] }
[algorithms.fake-ctrl]
[evaluation]
rollouts = 4
steps = 80
"""


@pytest.fixture
def plugins(tmp_path, on_sys_path):
    site = make_plugin_dist(
        tmp_path / "site", "synbench-fake-controls", {"fake_controls": PLUGIN}, {"fc": "fake_controls"}
    )
    on_sys_path(site)
    return load_plugins(refresh=True)


@pytest.fixture
def store(plugins, tmp_path):
    """A finished run of two fake controllers' configurations × 2 seeds (4 controller cells)."""
    (tmp_path / "suite.toml").write_text(SUITE)
    plan = plan_run(tmp_path / "suite.toml", out=tmp_path / "store", plugins=plugins)
    assert [o.status for o in execute(plan, plugins=plugins)] == ["done"] * 4
    return tmp_path / "store"


def _protocols(cell, plugins):
    """The cell under four protocols, as evaluated cells of a controller (their own ids)."""
    variants = {
        "none": (Variability(), "peak"),
        "none-noalign": (Variability(), "none"),
        "motor": (Variability("motor_noise", std=0.05), "peak"),
        "sampling": (Variability("policy_sampling", scale=1.0), "peak"),  # the scripted policy cannot sample
    }
    jobs = []
    for name, (variability, align) in variants.items():
        settings = dataclasses.replace(cell.settings, variability=variability, align=align)
        evaluated = {"not_trained": True, "controller": True, "source": {"cell": cell.id}}
        variant = dataclasses.replace(cell, id=f"{cell.id}-{name}", settings=settings, evaluated=evaluated)
        metrics = selected_metrics_of(plugins)
        jobs.append(CellJob(variant, metrics, 1, plugins=plugins.selection, keep_models="none"))
    return jobs


def selected_metrics_of(plugins):
    return tuple(m.name for m in plugins.metrics.in_registration_order())


def _arrays(data: bytes) -> dict:
    with np.load(io.BytesIO(data)) as loaded:  # an .npz
        return {name: loaded[name].tobytes() for name in loaded.files}


def _comparable(messages: list) -> list:
    """A cell's messages without their tokens, hosts and timings; files as their arrays."""
    out = []
    for message in messages:
        if isinstance(message, CellStarted):
            out.append(("started",))
        elif isinstance(message, CheckpointDone):
            record = dataclasses.replace(message.record, eval_seconds=0.0, train_seconds=None)
            files = {path: _arrays(data) for path, data in message.files.items()}
            out.append(("checkpoint", json.dumps(dataclasses.asdict(record), default=str), files))
        elif isinstance(message, CellFinished):
            out.append(("finished", dict(message.run_metrics)))
        else:
            assert isinstance(message, CellFailed)
            out.append(("failed", message.error))
    return out


def test_a_group_stores_what_each_of_its_cells_stores_alone(plugins, tmp_path):
    (tmp_path / "suite.toml").write_text(SUITE)
    cell = plan_run(tmp_path / "suite.toml", out=tmp_path / "x", plugins=plugins).cells[0]
    jobs = _protocols(cell, plugins)
    assert len({group_key(job) for job in jobs}) == 1 and len(group_jobs(jobs)) == 1
    alone = {job.cell.id: _comparable(cell_messages(job)) for job in jobs}
    together = cell_group_messages(CellGroup(tuple(jobs)))
    for job in jobs:
        mine = _comparable([m for m in together if m.cell_id == job.cell.id])
        assert mine == alone[job.cell.id], job.cell.id
    kinds = {job.cell.id: alone[job.cell.id][-1][0] for job in jobs}
    assert list(kinds.values()) == ["finished", "finished", "finished", "failed"]  # sampling fails alone
    assert "needs a policy with sample" in alone[jobs[-1].cell.id][-1][1]
    none, noalign, motor = (list(alone[job.cell.id][1][2].values()) for job in jobs[:3])
    assert none[0] == noalign[0] and none[0] != motor[0]  # align changes the analysis, not the rollouts


def test_a_group_collects_alike_rollouts_once_and_controls_each_configuration_once(
    plugins, tmp_path, monkeypatch
):
    (tmp_path / "suite.toml").write_text(SUITE)
    cell = plan_run(tmp_path / "suite.toml", out=tmp_path / "x", plugins=plugins).cells[0]
    collected = []
    original = RolloutCollector.collect

    def counting(self, policy):
        collected.append(self.variability.kind)
        return original(self, policy)

    monkeypatch.setattr(RolloutCollector, "collect", counting)
    cell_group_messages(CellGroup(tuple(_protocols(cell, plugins))))
    assert collected == ["none", "motor_noise", "policy_sampling"]  # none and none-noalign: one collection


def test_the_robustness_grid_writes_each_protocol_as_its_own_evaluation(plugins, store, tmp_path):
    from synbench.cli.robustness import robustness
    from synbench.leaderboard import build_report
    from synbench.planning import EvaluateOptions, plan_evaluation
    from synbench.store import Store

    chosen = [p for p in DEFAULT_GRID if p.name in ("none-noalign", "motor-0.02", "motor-0.02-noalign")]
    names = [p.name for p in chosen]
    assert names == ["motor-0.02", "none-noalign", "motor-0.02-noalign"]
    robustness(store, tmp_path / "grid", names, "1", "local", True)
    reports = {}
    for protocol in chosen:
        options = EvaluateOptions(
            sets=protocol.sets, name=protocol.name, out=tmp_path / "alone" / protocol.name
        )
        outcomes = execute(plan_evaluation([store], options, plugins), plugins=plugins)
        assert [o.status for o in outcomes] == ["done"] * 4
        difference = first_difference(
            store_contents(tmp_path / "grid" / protocol.name),
            store_contents(tmp_path / "alone" / protocol.name),
        )
        assert difference is None, f"{protocol.name}: {difference}"
        opened = Store.open(tmp_path / "alone" / protocol.name)
        try:
            reports[protocol.name] = build_report(opened)
        finally:
            opened.close()
    document = json.loads((tmp_path / "grid" / "robustness.json").read_text())
    assert document["claims"] == json.loads(json.dumps(robustness_table(reports)))
    assert all(seconds > 0 for seconds in document["cell_seconds"].values())
    before = store_contents(tmp_path / "grid" / "motor-0.02")
    robustness(store, tmp_path / "grid", names, "1", "local", True)  # resumable: nothing evaluated twice
    assert first_difference(store_contents(tmp_path / "grid" / "motor-0.02"), before) is None
    plan = plan_evaluation(
        [store],
        EvaluateOptions(sets=chosen[0].sets, name="motor-0.02", out=tmp_path / "grid" / "motor-0.02"),
        plugins,
    )
    assert not plan.to_run and len(plan.skipped) == 4


def test_cells_that_train_are_never_grouped(plugins, tmp_path):
    (tmp_path / "suite.toml").write_text(
        SUITE.replace(
            "[algorithms.fake-ctrl]", "[algorithms.fake-algo]\n[training]\nsteps = 200\ncheckpoints = 2"
        )
    )
    cells = plan_run(tmp_path / "suite.toml", out=tmp_path / "x", plugins=plugins).cells
    jobs = [CellJob(c, selected_metrics_of(plugins), 1, plugins=plugins.selection) for c in cells]
    assert all(group_key(job) is None for job in jobs)
    assert [g.jobs for g in group_jobs(jobs)] == [(job,) for job in jobs]


REAL_SUITE = """
seeds = 1
[suite]
name = "kept-arm"
[[agents]]
name = "arm3d"
params = { dof = 3, task = "line" }
[algorithms.pd]
[algorithms.sac]
hyperparameters = { learning_starts = 50, batch_size = 16, buffer_size = 500, net_arch = [16, 16] }
[training]
steps = 200
checkpoint_every = 100
[evaluation]
rollouts = 3
steps = 60
window = { start = 10, length = 40 }
"""


@pytest.mark.slow  # slow set (CI's second step): a real SAC run, then a grid and its protocols alone, ~40 s
def test_a_grid_of_real_models_in_a_worker_pool_equals_each_protocol_evaluated_alone(tmp_path):
    """SB3 model files and the PD controller, the grid's groups sent to spawned pool workers."""
    from conftest import run_cli

    (tmp_path / "kept.toml").write_text(REAL_SUITE)
    store = tmp_path / "store"
    ran = run_cli("run", str(tmp_path / "kept.toml"), "--out", str(store), "--keep-models", "all", "-q")
    assert ran.returncode == 0, ran.stderr
    names = ("motor-0.02", "motor-0.02-noalign", "signal-0.1")
    protocol_args = [arg for name in names for arg in ("--protocol", name)]
    grid = run_cli(
        "robustness", str(store), "--out", str(tmp_path / "grid"), *protocol_args, "--workers", "2"
    )
    assert grid.returncode == 0, grid.stderr
    by_name = {p.name: p for p in DEFAULT_GRID}
    for name in names:
        sets = [arg for item in by_name[name].sets for arg in ("--set", item)]
        alone = tmp_path / "alone" / name
        evaluated = run_cli("evaluate", str(store), *sets, "--name", name, "--out", str(alone), "-q")
        assert evaluated.returncode == 0, evaluated.stderr
        difference = first_difference(store_contents(tmp_path / "grid" / name), store_contents(alone))
        assert difference is None, f"{name}: {difference}"


@pytest.mark.slow  # slow set (CI's second step): a local Ray instance, about 30 s
def test_the_grid_runs_on_ray_with_the_numbers_of_the_local_pool(plugins, store, tmp_path):
    """Each group a Ray task whose messages come back to the driver, which alone writes every store."""
    pytest.importorskip("ray")
    from conftest import run_cli

    site = tmp_path / "site"  # the fake controller plugin, for the subprocesses and Ray's workers
    names = ("none-noalign", "motor-0.02")
    protocol_args = [arg for name in names for arg in ("--protocol", name)]
    env = {"RAY_ADDRESS": "", "RAY_USAGE_STATS_ENABLED": "0"}
    for executor, out in (("ray", tmp_path / "ray"), ("local", tmp_path / "local")):
        ran = run_cli(
            "robustness", str(store), "--out", str(out), *protocol_args, "--executor", executor,
            "--workers", "2", "-q", pythonpath=site, env=env,
        )  # fmt: skip
        assert ran.returncode == 0, ran.stderr
    for name in names:
        difference = first_difference(
            store_contents(tmp_path / "ray" / name), store_contents(tmp_path / "local" / name)
        )
        assert difference is None, f"{name}: {difference}"
