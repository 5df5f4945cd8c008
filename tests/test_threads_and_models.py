"""Thread policy (``--workers auto``, ``--threads``), ``keep_models`` and plain progress lines in logs."""

from __future__ import annotations

import os
import re
import subprocess

import pytest
from conftest import REPO, SYNBENCH

from synbench.config.suite import load_suite
from synbench.errors import PluginError, SuiteError
from synbench.execution.executors import (
    WorkerPlan,
    available_cores,
    cell_threads,
    oversubscribed,
    preferred_threads,
    worker_plan,
)
from synbench.plugins import create_plugin_manager, load_plugins
from synbench.runner import CellState, Progress, algorithm_threads, execute, plan_run
from synbench.store import Store

FAKE_SUITE = REPO / "tests" / "suites" / "fake.toml"
SBX_THREADS = 1  # measured: docs/scaling.md, "Threads per algorithm"
LINE = re.compile(
    r"^progress: cell=(?P<cell>[A-Za-z0-9_.=-]+) status=(?P<status>running|done|failed) "
    r"steps=(?P<steps>\d+|-)/(?P<total>\d+|-) checkpoints=(?P<checkpoints>\d+/\d+|-) "
    r"steps_per_s=(?P<rate>[\d.]+|-) elapsed=(?P<elapsed>\d+:\d\d:\d\d|-) "
    r"cells_done=(?P<done>\d+)/(?P<cells>\d+) eta=(?P<eta>\d+:\d\d:\d\d|-)$"
)


@pytest.fixture
def fake_plugins(fake_plugin_path, on_sys_path):
    on_sys_path(fake_plugin_path)
    return load_plugins(refresh=True)


# ------------------------------------------------------------------------------------ worker plan
def test_auto_runs_one_single_threaded_worker_per_core_and_never_more_than_the_cells():
    assert worker_plan("auto", cells=4, cores=2) == WorkerPlan(2, 1)
    assert worker_plan(None, cells=1, cores=16) == (1, 1)
    assert worker_plan("auto", cells=0, cores=8) == (1, 1)  # nothing to run: still a valid plan
    assert worker_plan("auto", cells=100, cores=16, threads=2) == (16, 2)
    workers, threads = worker_plan("auto", cells=3, cores=1)
    assert (workers, threads) == (1, 1)


def test_an_explicit_worker_count_is_kept_and_threads_default_to_one():
    assert worker_plan(1, cells=4, cores=2) == (1, 1)  # the old policy gave this worker 2 threads
    assert worker_plan(3, cells=4, cores=2) == (3, 1)
    assert worker_plan("2", cells=4, cores=8, threads=4) == (2, 4)


@pytest.mark.parametrize(
    ("requested", "threads"), [(0, None), (-1, None), ("many", None), (True, None), (2, 0), (2, -3), (2, 1.5)]
)
def test_invalid_workers_or_threads_are_refused(requested, threads):
    with pytest.raises(ValueError, match=r"workers|threads"):
        worker_plan(requested, cells=4, cores=2, threads=threads)


def test_oversubscription_counts_only_the_workers_that_get_a_cell():
    assert not oversubscribed(WorkerPlan(2, 1), cores=2)
    assert oversubscribed(WorkerPlan(2, 2), cores=2)
    assert oversubscribed(WorkerPlan(3, 1), cores=2)
    assert not oversubscribed(WorkerPlan(3, 1), cores=2, cells=2)  # a third worker would idle


def test_a_cell_gets_its_algorithms_preferred_threads_capped_at_the_cores_per_busy_worker():
    assert cell_threads(2, workers=1, cells=2, cores=2) == 2  # --workers 1: the worker has both cores
    assert cell_threads(2, workers=2, cells=4, cores=2) == 1  # --workers auto: one core per worker
    assert cell_threads(2, workers=2, cells=1, cores=2) == 2  # the second worker would idle
    assert cell_threads(8, workers=1, cells=1, cores=4) == 4
    assert cell_threads(1, workers=1, cells=1, cores=16) == 1  # an algorithm that wants one keeps one
    assert cell_threads(2, workers=3, cells=4, cores=2) == 1  # never below one
    assert cell_threads(1, workers=2, cells=4, cores=2, threads=3) == 3  # --threads wins, for everyone


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "2", None])
def test_a_preferred_thread_count_that_is_no_positive_integer_is_a_plugin_error(bad):
    class Odd:
        name = "odd"
        preferred_threads = bad

    assert preferred_threads(object()) == 1  # not declared: one thread
    with pytest.raises(PluginError, match=r"algorithm 'odd': preferred_threads must be an integer >= 1"):
        preferred_threads(Odd())


def test_the_sb3_family_declares_the_thread_counts_measured_fastest():
    plugins = create_plugin_manager()
    preferences = {
        name: preferred_threads(plugins.algorithms.get(name)) for name in ("sac", "td3", "sbx-sac")
    }
    assert preferences == {"sac": 1, "td3": 1, "sbx-sac": SBX_THREADS}


THREADS_PLUGIN = """
from typing import ClassVar

from synbench import hookimpl
from synbench.testing import FakeAgent, FakeAlgorithm

SEEN = []


class Greedy(FakeAlgorithm):
    preferred_threads: ClassVar[int] = 2

    def train(self, context):
        SEEN.append((self.name, context.num_threads))
        super().train(context)


class Modest(Greedy):
    preferred_threads: ClassVar[int] = 1


@hookimpl
def register_agents(register):
    register(FakeAgent())


@hookimpl
def register_algorithms(register):
    register(Greedy(name="greedy"))
    register(Modest(name="modest"))
"""


def test_execute_grants_each_algorithm_its_threads_and_the_plan_line_says_so(on_sys_path, tmp_path):
    import importlib

    from conftest import make_plugin_dist

    site = make_plugin_dist(tmp_path / "site", "synbench-threads", {"synbench_threads": THREADS_PLUGIN}, {})
    on_sys_path(site)
    module = importlib.import_module("synbench_threads")
    plugins = create_plugin_manager(load_entrypoints=False, extra=(module,))
    suite = tmp_path / "threads.toml"
    suite.write_text(
        '[suite]\nname = "threads"\n[[agents]]\nname = "fake"\n[algorithms.greedy]\n[algorithms.modest]\n'
        "[training]\nsteps = 20\ncheckpoints = 1\n[evaluation]\nrollouts = 2\nsteps = 10\n"
    )
    plan = plan_run(suite, out=tmp_path / "out", seeds=1, plugins=plugins)
    greedy = min(2, available_cores())
    assert algorithm_threads(plan.to_run, 1, plugins, cores=2) == {"greedy": 2, "modest": 1}
    assert algorithm_threads(plan.to_run, 2, plugins, cores=2) == {"greedy": 1, "modest": 1}
    assert algorithm_threads(plan.to_run, 2, plugins, threads=3, cores=2) == {"greedy": 3, "modest": 3}
    outcomes = execute(plan, workers=1, plugins=plugins)
    assert [o.status for o in outcomes] == ["done", "done"]
    assert sorted(module.SEEN) == [("greedy", greedy), ("modest", 1)]


def test_the_plan_line_names_each_algorithms_threads_where_they_differ():
    from synbench.planning import Resources

    same = Resources("auto", 2, {"sac": 1, "sbx-sac": 1}, cores=2, cells=4).text()
    assert same == "workers: auto → 2 (2 cores, 4 cells to run), 1 thread each"
    differ = Resources("1", 1, {"sac": 1, "sbx-sac": 2}, cores=2, cells=2).text()
    assert differ == "workers: 1, threads: sac 1, sbx-sac 2"
    given = Resources("1", 1, {"sac": 3}, cores=2, cells=1, threads_given=True).text()
    assert given == "workers: 1, 3 threads each (--threads)"


def test_execute_accepts_auto_and_refuses_bad_options(fake_plugins, tmp_path):
    plan = plan_run(FAKE_SUITE, out=tmp_path, seeds=1, only=["label=F3"])
    with pytest.raises(ValueError, match="threads"):
        execute(plan, threads=0, plugins=fake_plugins)
    with pytest.raises(ValueError, match="keep_models"):
        execute(plan, keep_models="some", plugins=fake_plugins)
    assert not (tmp_path / "synbench.db").exists()  # refused before the store is created
    outcomes = execute(plan, workers="auto", plugins=fake_plugins)  # 1 cell: 1 worker, in-process
    assert [o.status for o in outcomes] == ["done"]


# ------------------------------------------------------------------------------------ keep_models
def _suite_with(tmp_path, training_line: str, name: str = "keep.toml"):
    text = FAKE_SUITE.read_text().replace("[training]\n", f"[training]\n{training_line}\n", 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def test_keep_models_is_a_training_key_that_leaves_cell_ids_alone(fake_plugins, tmp_path):
    plain = plan_run(FAKE_SUITE, out=tmp_path / "a")
    for mode in ("all", "last", "none"):
        plan = plan_run(_suite_with(tmp_path, f'keep_models = "{mode}"'), out=tmp_path / "a")
        assert [c.id for c in plan.cells] == [c.id for c in plain.cells]
        assert {c.keep_models for c in plan.cells} == {mode}
    assert {c.keep_models for c in plain.cells} == {"all"}


def test_keep_models_may_be_set_by_a_profile_and_refuses_other_values(fake_plugins, tmp_path):
    path = _suite_with(tmp_path, "")
    path.write_text(path.read_text() + '\n[profiles.lean]\ntraining = { keep_models = "last" }\n')
    assert load_suite(path).training.keep_models == "all"
    assert load_suite(path, "lean").training.keep_models == "last"
    entry = '[[agents]]\nname = "fake"\nlabel = "X"\ntraining = { keep_models = "none" }\n'
    path.write_text(path.read_text().replace("[algorithms.fake-algo]", entry + "\n[algorithms.fake-algo]"))
    cells = plan_run(path, out=tmp_path / "out").cells
    assert {(c.agent_label, c.keep_models) for c in cells if c.agent_label in ("F3", "X")} == {
        ("F3", "all"),
        ("X", "none"),
    }
    with pytest.raises(SuiteError, match="keep_models"):
        load_suite(_suite_with(tmp_path, 'keep_models = "some"', "bad.toml"))
    with pytest.raises(SuiteError, match="keep_models"):
        load_suite(_suite_with(tmp_path, "keep_models = true", "bad2.toml"))


def _numbers(out) -> dict:
    store = Store.open(out)
    try:
        numbers = {}
        for cell in store.cells():
            checkpoints = store.checkpoints(cell["id"])
            numbers[cell["id"]] = (
                [(c["step"], c["metrics"], c["curves"], c["flagged"]) for c in checkpoints],
                store.run_metrics(cell["id"]),
            )
        models = {
            (cell["id"], c["step"]): c["model_file"]
            for cell in store.cells()
            for c in store.checkpoints(cell["id"])
        }
    finally:
        store.close()
    return {"numbers": numbers, "models": models}


def test_keep_models_all_last_none_store_those_files_and_identical_metrics(fake_plugins, tmp_path):
    results = {}
    for mode in ("all", "last", "none"):
        out = tmp_path / mode
        plan = plan_run(FAKE_SUITE, out=out, seeds=1)
        outcomes = execute(plan, plugins=fake_plugins, keep_models=mode)
        assert [o.status for o in outcomes] == ["done"] * 3
        results[mode] = _numbers(out)
        files = sorted(p.relative_to(out).as_posix() for p in (out / "cells").glob("*/models/*"))
        kept = {k: v for k, v in results[mode]["models"].items() if v is not None}
        assert sorted(kept.values()) == files  # the store names exactly the files on disk
        for (_, step), model in results[mode]["models"].items():
            wanted = {"all": True, "last": step == 300, "none": False}[mode]
            assert (model is not None) == wanted, (mode, step, model)
            if model is not None:
                assert model.endswith(f"/models/{step}.npy")
        assert len(files) == {"all": 9, "last": 3, "none": 0}[mode]
    assert results["all"]["numbers"] == results["last"]["numbers"] == results["none"]["numbers"]


def test_the_suite_keep_models_applies_and_execute_overrides_it(fake_plugins, tmp_path):
    suite = _suite_with(tmp_path, 'keep_models = "none"')
    execute(plan_run(suite, out=tmp_path / "suite", seeds=1), plugins=fake_plugins)
    assert not list((tmp_path / "suite" / "cells").glob("*/models/*"))
    execute(plan_run(suite, out=tmp_path / "override", seeds=1), plugins=fake_plugins, keep_models="last")
    assert len(list((tmp_path / "override" / "cells").glob("*/models/*"))) == 3


# ------------------------------------------------------------------------------------ progress lines
def _progress(cells: dict[str, CellState], finished=(), elapsed=10.0) -> Progress:
    done = sum(s.checkpoints for s in cells.values())
    total = sum(s.total_checkpoints for s in cells.values())
    running = {cid: s.step for cid, s in cells.items() if s.status == "running"}
    return Progress(done, total, running, list(finished), elapsed, cells)


def test_progress_lines_are_rate_limited_per_cell_and_every_end_gets_one():
    from synbench.cli.run import ProgressLines
    from synbench.execution.cell_runner import CellOutcome

    now = [0.0]
    lines: list[str] = []
    show = ProgressLines(lines.append, interval=30.0, clock=lambda: now[0])
    for checkpoint in range(1, 11):  # a checkpoint every 5 s
        now[0] = 5.0 * checkpoint
        show(_progress({"a": CellState("running", checkpoint, 10, 100 * checkpoint, 1000, now[0])}))
        show(
            _progress({"a": CellState("running", checkpoint, 10, 100 * checkpoint, 1000, now[0])})
        )  # no news
    assert len(lines) == 2  # at 5 s (the first checkpoint) and at 35 s
    finished = [CellOutcome("a", "done", seconds=52.0)]
    show(_progress({"a": CellState("done", 10, 10, 1000, 1000, 52.0)}, finished))
    show(_progress({"a": CellState("done", 10, 10, 1000, 1000, 52.0)}, finished))
    assert len(lines) == 3
    parsed = [LINE.match(line) for line in lines]
    assert all(parsed), lines
    assert [m["status"] for m in parsed] == ["running", "running", "done"]
    assert parsed[0]["steps"] == "100" and parsed[0]["rate"] == "20.0" and parsed[0]["eta"] == "0:01:30"
    assert parsed[2]["done"] == "1" and parsed[2]["eta"] == "0:00:00" and parsed[2]["steps"] == "1000"


def test_a_restarted_cell_gets_a_line_and_then_its_attempt_number():
    from synbench.cli.run import ProgressLines

    lines: list[str] = []
    show = ProgressLines(lines.append, interval=30.0, clock=lambda: 0.0)
    show(_progress({"a": CellState("running", 1, 3, 100, 300, 5.0, attempts=1)}))
    show(_progress({"a": CellState("running", 0, 3, 0, 300, 0.0, attempts=2)}))  # its Ray node was lost
    show(_progress({"a": CellState("running", 1, 3, 100, 300, 4.0, attempts=2)}))
    assert [line.split()[2] for line in lines] == ["status=running", "status=restarted", "status=running"]
    assert (
        not lines[0].endswith("attempt=1")
        and lines[1].endswith(" attempt=2")
        and lines[2].endswith(" attempt=2")
    )


def _plain_env(fake_plugin_path) -> dict[str, str]:
    env = {
        k: v for k, v in os.environ.items() if k not in ("FORCE_COLOR", "TTY_COMPATIBLE", "TTY_INTERACTIVE")
    }
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(fake_plugin_path), env.get("PYTHONPATH")]))
    return env


def test_run_in_a_log_prints_plain_parseable_progress_lines(fake_plugin_path, tmp_path):
    out = tmp_path / "out"
    command = [
        *SYNBENCH,
        "run",
        str(FAKE_SUITE),
        "--out",
        str(out),
        "--keep-models",
        "last",
        "--format",
        "json",
    ]
    result = subprocess.run(
        command, capture_output=True, text=True, env=_plain_env(fake_plugin_path), cwd=REPO, timeout=300
    )
    assert result.returncode == 0, result.stderr
    assert "\x1b" not in result.stderr and "\r" not in result.stderr  # no terminal control characters
    plan_line = result.stderr.splitlines()[0]
    assert re.search(
        r"6 to run → .*; workers: auto → \d+ \(\d+ cores, 6 cells to run\), 1 thread each$", plan_line
    )
    lines = [line for line in result.stderr.splitlines() if line.startswith("progress: ")]
    parsed = [LINE.match(line) for line in lines]
    assert all(parsed), lines
    ends = [m for m in parsed if m["status"] != "running"]
    assert sorted(m["cell"] for m in ends) == sorted({m["cell"] for m in parsed}) and len(ends) == 6
    assert [int(m["done"]) for m in ends] == list(range(1, 7))
    assert all(m["status"] == "done" and m["steps"] == m["total"] == "300" for m in ends)
    assert len(lines) <= 6 * 2  # a run this short: at most its first checkpoint and its end per cell
    assert len(list((out / "cells").glob("*/models/*"))) == 6  # --keep-models last: one per cell

    quiet = subprocess.run(
        [*command[:-2], "--force", "--quiet", "--workers", "1", "--threads", "3"],
        capture_output=True,
        text=True,
        env=_plain_env(fake_plugin_path),
        cwd=REPO,
        timeout=300,
    )
    assert quiet.returncode == 0, quiet.stderr
    warning = "warning: 1 worker × 3 threads = 3 threads on"
    lines = quiet.stderr.splitlines()  # --quiet: no plan line, no progress; the warning still shows
    assert len(lines) == (0 if available_cores() >= 3 else 1) and all(warning in line for line in lines)
