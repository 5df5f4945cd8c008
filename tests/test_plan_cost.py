"""The cost before commitment: synbench.planning.cost's model, exact on small cases, and the CLI's gate."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
from conftest import REPO

from synbench.config.suite import load_suite
from synbench.errors import SynbenchError
from synbench.execution.cells import expand_cells
from synbench.execution.executors import available_cores
from synbench.planning.cost import (
    CONFIRM_ABOVE_HOURS,
    RATES_FILE,
    SPEED_VARIABLE,
    cell_seconds,
    format_duration,
    machine_speed,
    measured_rates,
    predict_cost,
    wall_seconds,
)
from synbench.plugins import create_plugin_manager


@pytest.fixture(scope="module")
def smoke_cells():
    """arm_pd's smoke cells: PD (no training) and SAC on three Arm3D tasks, 2 seeds."""
    return expand_cells(load_suite(REPO / "suites" / "arm_pd.toml", "smoke"), create_plugin_manager())


RATES = {
    "throughput": {
        "sac": {"arm3d": {"steps_per_s": 100.0, "evaluation": {"eval_s_per_rollout_step": 1e-3}}},
    },
    "calibration": {"seconds_per_product": 0.5},
}


def test_longest_first_packing_and_the_cores_bound():
    assert wall_seconds([3, 2, 2], workers=2, cores=2) == 4  # 3 | 2 + 2
    assert wall_seconds([3, 2, 2], workers=1, cores=2) == 7
    assert wall_seconds([3, 2, 2], workers=4, cores=2) == 3.5  # four workers share two cores
    assert wall_seconds([], workers=2, cores=2) == 0


def test_a_cells_seconds_are_its_steps_over_the_rate_plus_its_rollout_steps(smoke_cells):
    sac = next(c for c in smoke_cells if c.algorithm == "sac")
    train, evaluation = cell_seconds(sac, RATES)
    assert train == sac.schedule.total_steps / 100.0
    rollout_steps = len(sac.schedule.checkpoints) * sac.settings.rollouts * sac.settings.steps
    assert evaluation == pytest.approx(rollout_steps * 1e-3)
    pd = next(c for c in smoke_cells if c.algorithm == "pd")  # no training, so no rate needed
    assert cell_seconds(pd, RATES)[0] == 0.0


def test_a_faster_machine_divides_every_second_and_unmeasured_cells_are_named(smoke_cells):
    rates = {"throughput": {"sac": RATES["throughput"]["sac"]}}
    sac = [c for c in smoke_cells if c.algorithm == "sac"]
    once = predict_cost(sac, workers=1, cores=1, speed=1.0, rates=rates)
    twice = predict_cost(sac, workers=1, cores=1, speed=2.0, rates=rates)
    assert twice.core_hours == pytest.approx(once.core_hours / 2)
    assert twice.wall_seconds == pytest.approx(once.wall_seconds / 2)
    assert once.wall_seconds == pytest.approx(once.core_hours * 3600)  # one worker: everything in a row
    renamed = [replace(c, algorithm="my-algo") for c in sac[:2]]
    mixed = predict_cost([*sac, *renamed], workers=1, cores=1, speed=1.0, rates=rates)
    assert mixed.cells == len(sac) and mixed.unpredicted == {"my-algo on arm3d": 2}
    assert mixed.core_hours == pytest.approx(once.core_hours)
    assert "not predicted, never measured: my-algo on arm3d (2 cells)" in mixed.text()


@pytest.mark.parametrize(
    ("seconds", "text"),
    [(0.2, "1 s"), (45, "45 s"), (60 * 12, "12 min"), (3600 * 3 + 60 * 10, "3 h 10 min"), (7200, "2 h"),
     (86400 * 9, "9 days")],
)  # fmt: skip
def test_durations_read_as_a_person_says_them(seconds, text):
    assert format_duration(seconds) == text


def test_the_speed_is_the_variable_when_set_and_a_bad_one_is_refused(monkeypatch):
    monkeypatch.setenv(SPEED_VARIABLE, "2.5")
    assert machine_speed() == 2.5
    for bad in ("fast", "0", "-1", "inf", "nan"):
        monkeypatch.setenv(SPEED_VARIABLE, bad)
        with pytest.raises(SynbenchError, match=SPEED_VARIABLE):
            machine_speed()
    monkeypatch.delenv(SPEED_VARIABLE)
    assert machine_speed(RATES) > 0  # measured: the workload ran


def test_the_packaged_rates_measure_every_first_party_algorithm_on_every_synbench_agent():
    rates = measured_rates()
    assert RATES_FILE.parent.name == "planning" and rates["calibration"]["seconds_per_product"] > 0
    for algorithm in ("sac", "td3", "ppo", "sb3-ppo", "sbx-sac", "sbx-td3"):
        for agent in ("halfcheetah", "fullcheetah", "arm2d", "arm3d", "ant"):
            assert rates["throughput"][algorithm][agent]["steps_per_s"] > 0
    assert json.loads(RATES_FILE.read_text()) == rates


def test_the_design_cards_example_asks_for_yes_names_the_cheaper_profiles_and_writes_nothing(
    monkeypatch, tmp_path, capsys
):
    from synbench.cli import main

    monkeypatch.setenv(SPEED_VARIABLE, "1")
    out = tmp_path / "loc"
    with pytest.raises(SystemExit) as exit_info:
        main(["run", str(REPO / "suites" / "locomotion.toml"), "--algo", "sac", "--out", str(out)])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and not out.exists()
    (cost,) = [x for x in err.splitlines() if x.startswith("  cost: predicted")]
    assert " core-hours, about " in cost and " days wall on " in cost  # 15 cells of millions of steps
    (line,) = [x for x in err.splitlines() if x.startswith("error:")]
    assert f"above the {CONFIRM_ABOVE_HOURS:g} h" in line and "pass --yes to start it" in line
    assert "--profile quick (about" in line and "--profile smoke (about" in line
    assert "Traceback" not in err


def test_a_plan_within_the_threshold_starts_without_yes_and_says_its_cost(monkeypatch, tmp_path, capsys):
    from synbench.cli import main

    monkeypatch.setenv(SPEED_VARIABLE, "1")
    out = tmp_path / "pd"
    suite = REPO / "suites" / "arm_pd.toml"
    main(["run", str(suite), "--profile", "smoke", "--algo", "pd", "--seeds", "1", "--only",
          "label=Arm3D-3dof-line", "--out", str(out), "--workers", "1", "--format", "json"])  # fmt: skip
    err = capsys.readouterr().err
    assert "  cost: predicted < 0.01 core-hours, about " in err and (out / "synbench.db").exists()


def test_yes_starts_a_long_plan(monkeypatch, tmp_path, capsys):
    """A machine 10⁻⁶ as fast makes the smallest plan long; --yes starts it (PD cells: seconds really)."""
    from synbench.cli import main

    monkeypatch.setenv(SPEED_VARIABLE, "1e-6")
    out = tmp_path / "pd"
    suite = str(REPO / "suites" / "arm_pd.toml")
    args = ["run", suite, "--profile", "smoke", "--algo", "pd", "--seeds", "1", "--only",
            "label=Arm3D-3dof-line", "--out", str(out), "--workers", "1", "--quiet"]  # fmt: skip
    with pytest.raises(SystemExit) as refused:
        main(args)
    assert (
        refused.value.code == 2
        and "no profile of this suite is predicted within it" in capsys.readouterr().err
    )
    main([*args, "--yes"])
    assert (out / "synbench.db").exists()


def test_validate_prints_each_profiles_cost_and_the_slices(monkeypatch, capsys):
    from synbench.cli import main

    monkeypatch.setenv(SPEED_VARIABLE, "1")
    path = REPO / "suites" / "redundancy.toml"
    main(["validate", str(path), "--profile", "paper", "--only", "agent=arm2d", "--only", "algo=sac"])
    out = capsys.readouterr().out
    cells = expand_cells(load_suite(path, "paper"), create_plugin_manager())
    chosen = [c for c in cells if c.agent == "arm2d" and c.algorithm == "sac"]
    cores = available_cores()
    expected = predict_cost(chosen, workers=min(cores, len(chosen)), cores=cores, speed=1.0)
    assert f"the slice's cost: predicted {expected.core_hours:,.1f} core-hours" in out
    assert out.count("  cost: predicted") == 1 and "slice's cost" in out


def test_the_docs_cost_table_is_the_cost_models_output():
    """docs/scaling.md's core-hours table is benchmarks/cost_model.py's Markdown for the packaged rates."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("_cost_model", REPO / "benchmarks" / "cost_model.py")
    cost_model = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cost_model)
    if importlib.util.find_spec("gymnasium_robotics") is None:
        pytest.skip("the hands suite's rows need the robotics extra (pip install -e '.[robotics]')")
    table = cost_model.markdown(cost_model.table(measured_rates()["throughput"]))
    assert table in Path(REPO / "docs" / "scaling.md").read_text()
