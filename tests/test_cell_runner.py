"""Cell runner and runner on the fake agent/algorithm: exact numbers, schedules, resume, store contents."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import REPO

from synbench.analysis.synergy_analysis import analyse_synergy
from synbench.leaderboard import build_report
from synbench.metric_table import SeriesPoint, run_level_values
from synbench.plugins import load_plugins
from synbench.rollout import RolloutBatch
from synbench.runner import execute, plan_run
from synbench.store import Store

FAKE_SUITE = REPO / "tests" / "suites" / "fake.toml"


@pytest.fixture
def fake_plugins(fake_plugin_path, on_sys_path):
    on_sys_path(fake_plugin_path)
    return load_plugins(refresh=True)


def test_expansion_gives_stable_ids_per_agent_config_algorithm_and_seed(fake_plugins, tmp_path):
    plan = plan_run(FAKE_SUITE, out=tmp_path)
    labels = [(c.agent_label, c.seed) for c in plan.cells]
    assert labels == [
        ("F3", 0),
        ("F3", 1),
        ("fake(joints=2)", 0),
        ("fake(joints=2)", 1),
        ("fake(joints=4)", 0),
        ("fake(joints=4)", 1),
    ]
    assert [c.id for c in plan.cells] == [c.id for c in plan_run(FAKE_SUITE, out=tmp_path).cells]
    assert len({c.id for c in plan.cells}) == 6
    assert plan.cells[0].schedule.checkpoints == (100, 200, 300)
    assert plan.cells[0].schedule.total_steps == 300


def test_a_run_stores_every_checkpoint_with_exact_synergy_and_energy(fake_plugins, tmp_path):
    plan = plan_run(FAKE_SUITE, out=tmp_path)
    outcomes = execute(plan, plugins=fake_plugins)
    assert [o.status for o in outcomes] == ["done"] * 6
    store = Store.open(tmp_path)
    for cell in plan.cells:
        checkpoints = store.checkpoints(cell.id)
        assert [c["step"] for c in checkpoints] == [100, 200, 300]
        for checkpoint in checkpoints:
            metrics = checkpoint["metrics"]
            assert metrics["sa"] == pytest.approx(2.0)  # rank-one actions: R² = 1 for k = 1..3 -> area 2
            np.testing.assert_allclose(checkpoint["curves"]["spatiotemporal_r2"], 1.0, atol=1e-9)
            # 1 m/s (± 1 % noise) for 80 steps of 0.05 s
            assert metrics["performance"] == pytest.approx(4.0, rel=0.01)
            batch = RolloutBatch.load(tmp_path / checkpoint["rollout_file"])
            assert batch.ctrl.shape == (4, 80, cell.agent_params["joints"])
            work = 10.0 * np.sum(batch.ctrl**2, axis=(1, 2)) * 0.05  # gear 10: |10 a · a| dt
            assert metrics["energy"] == pytest.approx(work.mean())
            assert checkpoint["window"][0] == 5
            assert 38 <= checkpoint["window"][1] <= 42  # 2 m at ~0.05 m per step
        energies = [c["metrics"]["energy"] for c in checkpoints]
        assert energies == sorted(energies)  # the scripted policies grow with training
        finals = store.run_metrics(cell.id)
        assert finals["fsa"] == pytest.approx(2.0) and finals["sea"] == pytest.approx(0.0, abs=1e-9)
        assert finals["energy"] == pytest.approx(energies[-1])
    store.close()


def test_rerun_skips_finished_cells_and_force_recomputes(fake_plugins, tmp_path):
    execute(plan_run(FAKE_SUITE, out=tmp_path), plugins=fake_plugins)
    again = plan_run(FAKE_SUITE, out=tmp_path)
    assert again.to_run == [] and len(again.skipped) == 6
    assert execute(again, plugins=fake_plugins) == []
    forced = plan_run(FAKE_SUITE, out=tmp_path, force=True)
    assert len(forced.to_run) == 6


def test_report_json_holds_tables_cells_and_provenance(fake_plugins, tmp_path):
    execute(plan_run(FAKE_SUITE, out=tmp_path, seeds=3), plugins=fake_plugins)
    store = Store.open(tmp_path)
    report = build_report(store)
    json.dumps(report)  # serialisable
    assert report["schema"] == "synbench.report" and report["schema_version"] == 1
    assert [t["agent"] for t in report["tables"]] == ["F3", "fake(joints=2)", "fake(joints=4)"]
    row = report["tables"][0]["rows"][0]
    assert row["algorithm"] == "fake-algo" and row["n"] == 3 and row["seeds"] == [0, 1, 2]
    assert row["metrics"]["fsa"]["mean"] == pytest.approx(2.0)
    assert report["provenance"]["packages"]["numpy"] == np.__version__
    assert report["provenance"]["plugins"]["fakes"] == "0.1"
    assert len(report["cells"]) == 9 and len(report["cells"][0]["checkpoints"]) == 3


def make_batch(vx: float, signal: np.ndarray) -> RolloutBatch:
    rollouts, steps, joints = signal.shape
    zeros = np.zeros_like(signal)
    return RolloutBatch(
        action=signal,
        ctrl=signal,
        actuator_force=zeros,
        actuator_velocity=zeros,
        work=np.zeros((rollouts, steps)),
        qpos=np.zeros((rollouts, steps + 1, joints)),
        forward_velocity=np.full((rollouts, steps), vx),
        reward=np.zeros((rollouts, steps)),
        dt=0.05,
    )


def settings(**overrides):
    from synbench.api import EvaluationSettings, WindowSpec

    base = dict(
        rollouts=4,
        steps=200,
        components=3,
        variant="reference",
        rule="simpson",
        signal="ctrl",
        align="peak",
        window=WindowSpec("distance", start=20, distance=5.0),
        static_distance=1.0,
        static_signal_std=0.01,
        exclude_flagged=False,
    )
    return EvaluationSettings(**{**base, **overrides})


def test_near_static_checkpoints_are_flagged():
    from synbench.testing import FakeAgent

    info = FakeAgent().info({"joints": 3})
    rng = np.random.default_rng(0)
    moving = analyse_synergy(make_batch(2.0, rng.normal(size=(4, 200, 3))), info, settings())
    assert moving.flag_reason is None and moving.window == (20, 50)
    static = analyse_synergy(make_batch(0.0001, rng.normal(size=(4, 200, 3))), info, settings())
    assert "travelled" in static.flag_reason and static.window == (20, 179)
    flat = analyse_synergy(make_batch(2.0, 1e-4 * rng.normal(size=(4, 200, 3))), info, settings())
    assert "signal std" in flat.flag_reason


def test_a_still_policy_is_flagged_flat_under_motor_noise_by_its_commanded_action():
    from dataclasses import replace

    from synbench.testing import FakeAgent

    info = FakeAgent().info({"joints": 3})
    rng = np.random.default_rng(0)
    noise = 0.02 * rng.normal(size=(4, 200, 3))  # motor noise std 0.02: above the 0.01 threshold alone
    still = np.full((4, 200, 3), 0.3)
    batch = replace(make_batch(2.0, still + noise), action=still, applied_action=still + noise)
    flat = analyse_synergy(batch, info, settings())
    assert flat.flag_reason.endswith("< 0.01 (the commanded action, without the motor noise)")
    moving = rng.normal(size=(4, 200, 3))
    batch = replace(make_batch(2.0, moving + noise), action=moving, applied_action=moving + noise)
    assert analyse_synergy(batch, info, settings()).flag_reason is None
    # without motor noise recorded, the rule reads the source signal, as before
    assert analyse_synergy(make_batch(2.0, still + noise), info, settings()).flag_reason is None


def test_flagged_checkpoints_can_be_excluded_from_run_level_metrics():
    checkpoints = [
        SeriesPoint(1, True, {"sa": 7.79, "performance": 0.001, "flagged": 1.0}),
        SeriesPoint(2, False, {"sa": 2.66, "performance": 4.0, "flagged": 0.0}),
        SeriesPoint(3, False, {"sa": 3.21, "performance": 106.0, "flagged": 0.0}),
    ]
    table = load_plugins().metric_table()
    kept = run_level_values(table, checkpoints, exclude_flagged=False)
    assert kept["dsa"] == pytest.approx(3.21 - 7.79) and kept["sea"] == pytest.approx(7.79 - 2.66)
    excluded = run_level_values(table, checkpoints, exclude_flagged=True)
    assert excluded["dsa"] == pytest.approx(3.21 - 2.66) and excluded["sea"] == pytest.approx(0.55)
    assert excluded["fsa"] == pytest.approx(3.21) and excluded["performance"] == 106.0
    assert excluded["flagged_checkpoints"] == 1.0


def test_a_suite_can_select_which_metrics_are_computed(fake_plugins, tmp_path):
    text = FAKE_SUITE.read_text().replace(
        "seeds = 2\n", 'seeds = 1\nmetrics = ["energy", "performance"]\n', 1
    )
    suite = tmp_path / "selected.toml"
    suite.write_text(text)
    execute(plan_run(suite, out=tmp_path / "out"), plugins=fake_plugins)
    store = Store.open(tmp_path / "out")
    checkpoint = store.checkpoints(store.cells()[0]["id"])[0]
    synergy = {"sa", "spatial_sa", "window_length", "rollout_spread", "movement", "saturation", "flagged"}
    assert set(checkpoint["metrics"]) == synergy | {"energy", "performance"}
    store.close()


def test_csv_report_has_one_row_per_cell_with_run_metrics(fake_plugins, tmp_path):
    import csv
    import io

    execute(plan_run(FAKE_SUITE, out=tmp_path), plugins=fake_plugins)
    store = Store.open(tmp_path)
    report = build_report(store)
    store.close()
    buffer = io.StringIO()
    fake_plugins.reporters.get("csv").render(report, buffer)
    rows = list(csv.DictReader(io.StringIO(buffer.getvalue())))
    assert [r["cell"] for r in rows] == [c["id"] for c in report["cells"]]
    assert all(float(r["fsa"]) == pytest.approx(2.0) for r in rows)
    assert rows[2]["agent_params"] == '{"joints": 2}' and rows[0]["dsa"] != ""


def test_an_executor_that_fails_makes_the_run_fail_instead_of_leaving_cells_pending(fake_plugins, tmp_path):
    from synbench import hookimpl
    from synbench.plugins import create_plugin_manager

    class Broken:
        name = "broken"
        description = "raises"

        def map(self, function, items, workers):
            raise RuntimeError("cluster unreachable")
            yield  # a generator, like the real executors

    class Plugin:
        @hookimpl
        def register_executors(self, register):
            register(Broken())

    plugins = create_plugin_manager(extra=(Plugin(),))
    with pytest.raises(RuntimeError, match="cluster unreachable"):
        execute(plan_run(FAKE_SUITE, out=tmp_path, plugins=plugins), executor="broken", plugins=plugins)


@pytest.mark.parametrize("workers", [1, 2])
def test_the_plugin_set_given_to_execute_is_the_one_workers_use(tmp_path, monkeypatch, workers):
    """A plugin registered by hand (no entry point) reaches in-process and spawned workers alike."""
    import importlib

    from conftest import FAKE_PLUGIN

    from synbench.plugins import create_plugin_manager

    (tmp_path / "by_hand_fakes.py").write_text(FAKE_PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("by_hand_fakes")
    plugins = create_plugin_manager(load_entrypoints=False, extra=(module,))
    assert "fake" in plugins.agents and "halfcheetah" not in plugins.agents
    plan = plan_run(FAKE_SUITE, out=tmp_path / "out", seeds=1, plugins=plugins)
    outcomes = execute(plan, workers=workers, plugins=plugins)
    assert [o.status for o in outcomes] == ["done"] * 3, [o.error for o in outcomes]
