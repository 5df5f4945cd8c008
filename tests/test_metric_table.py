"""The metric table: run-level declarations, reductions, defaults and the run-level computation."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest
from conftest import run_cli

from synbench import RunLevel
from synbench.errors import PluginError
from synbench.metric_table import (
    REDUCTIONS,
    SeriesPoint,
    build_metric_table,
    reduction,
    run_level_values,
    steps_kept_past,
)
from synbench.plugins import create_plugin_manager


@dataclass(frozen=True)
class Plain:
    """A metric written against the documented protocol only: no label, no run_level."""

    name: str = "plain"
    direction: str = "lower"
    unit: str = "N"
    description: str = "a plain metric"

    def compute(self, batch, agent, settings):
        return 1.0


STEPS = np.array([100.0, 200.0, 300.0, 400.0])
VALUES = np.array([3.0, 1.0, 4.0, 2.0])


@pytest.mark.parametrize(
    "name, expected",
    [
        ("final", 2.0),
        ("first", 3.0),
        ("delta", -1.0),
        ("range", 3.0),
        ("max", 4.0),
        ("min", 1.0),
        ("mean", 2.5),
        ("sum", 10.0),
        ("mean_last:2", 3.0),
        ("mean_last:10", 2.5),
        # trapezoid over progress 0, 1/3, 2/3, 1: (3+1)/2/3 + (1+4)/2/3 + (4+2)/2/3
        ("area", (2.0 + 2.5 + 3.0) / 3),
    ],
)
def test_every_standard_reduction_in_closed_form(name, expected):
    assert reduction(name)(STEPS, VALUES) == pytest.approx(expected)


def test_reductions_of_one_checkpoint():
    one_step, one = np.array([0.0]), np.array([5.0])
    assert reduction("final")(one_step, one) == 5.0
    assert reduction("delta")(one_step, one) is None and reduction("range")(one_step, one) is None
    assert reduction("area")(one_step, one) == 5.0


TEN = np.array([10.0, 20.0, 30.0, 40.0, 50.0])


@pytest.mark.parametrize(
    "values, expected",
    [
        # a distance (higher is better), final 100: 90 % is 90, crossed between 50 @ 20 and 95 @ 30
        ([0.0, 50.0, 95.0, 92.0, 100.0], 20.0 + 10.0 * (90.0 - 50.0) / 45.0),
        # a lucky early spike that falls back does not count: kept only from the last rise
        ([0.0, 95.0, 20.0, 80.0, 100.0], 45.0),
        # an RMS error (lower is better), final 0.04: within 10 %, <= 0.044, between 0.05 @ 40 and 0.04 @ 50
        ([0.5, 0.2, 0.1, 0.05, 0.04], 40.0 + 10.0 * (0.044 - 0.05) / (0.04 - 0.05)),
        # an overshoot beyond the final value counts as converged
        ([0.0, 120.0, 100.0, 110.0, 100.0], 10.0 + 10.0 * 90.0 / 120.0),
        # already within 10 % at the first checkpoint: at (or before) it
        ([95.0, 98.0, 91.0, 99.0, 100.0], 10.0),
        # a negative final distance that rose: the scale is |final|, so >= -11
        ([-50.0, -30.0, -12.0, -10.5, -10.0], 30.0 + 10.0 * (-11.0 + 12.0) / (-10.5 + 12.0)),
    ],
)
def test_settle_is_the_step_from_which_a_series_keeps_90_percent_of_its_final_value(values, expected):
    values = np.array(values)
    assert reduction("settle:0.9")(TEN, values) == pytest.approx(expected)
    # one rule for either direction: the mirrored series converges at the same step
    assert reduction("settle:0.9")(TEN, -values) == pytest.approx(expected)


def test_settle_discriminates_and_is_undefined_without_a_change():
    slow = np.array([0.0, 10.0, 30.0, 60.0, 100.0])
    fast = np.array([0.0, 80.0, 95.0, 98.0, 100.0])
    assert reduction("settle:0.9")(TEN, fast) < reduction("settle:0.9")(TEN, slow)
    assert reduction("settle:0.5")(TEN, slow) == pytest.approx(30.0 + 10.0 * (50.0 - 30.0) / 30.0)
    assert reduction("settle:1")(TEN, slow) == 50.0
    assert reduction("settle:0.9")(TEN, np.full(5, 3.0)) is None  # did not move: nothing to converge to
    assert reduction("settle:0.9")(np.array([0.0]), np.array([1.0])) is None  # one checkpoint (PD)


def test_a_fixed_level_tells_two_runs_apart_that_are_both_still_rising():
    # neither has converged (each reaches 90 % of its own final value only at the last checkpoint), so
    # settle reads them alike; a level both keep, 20 m, says which got there first
    slow = np.array([0.0, 5.0, 10.0, 20.0, 30.0])
    fast = np.array([0.0, 30.0, 45.0, 60.0, 80.0])
    assert reduction("settle:0.9")(TEN, slow) > 40.0 and reduction("settle:0.9")(TEN, fast) > 40.0
    assert steps_kept_past(TEN, slow, 20.0) == 40.0
    assert steps_kept_past(TEN, fast, 20.0) == pytest.approx(10.0 + 10.0 * 20.0 / 30.0)
    assert steps_kept_past(TEN, slow, 31.0) is None  # not kept (not even reached) within the budget
    # the spike to 25 @ 20 falls back: kept from the crossing between 5 @ 30 and 22 @ 40
    assert steps_kept_past(TEN, np.array([0.0, 25.0, 5.0, 22.0, 30.0]), 20.0) == pytest.approx(
        30.0 + 10.0 * 15.0 / 17.0
    )
    # an error (lower is better) kept below 0.1: between 0.2 @ 20 and 0.05 @ 30
    error = np.array([0.5, 0.2, 0.05, 0.08, 0.04])
    assert steps_kept_past(TEN, error, 0.1, way=-1.0) == pytest.approx(20.0 + 10.0 * 0.1 / 0.15)
    # settle:F is this rule at F of the run's own final value
    values = np.array([0.0, 50.0, 95.0, 92.0, 100.0])
    assert reduction("settle:0.9")(TEN, values) == steps_kept_past(TEN, values, 90.0)


def test_convergence_steps_is_a_leaderboard_column_of_every_task_with_its_own_direction():
    table = create_plugin_manager(load_entrypoints=False).metric_table()
    (convergence,) = [d for d in table.run if d.name == "convergence_steps"]
    assert (convergence.source, convergence.reduce, convergence.unit) == (
        "performance",
        "settle:0.9",
        "steps",
    )
    assert convergence.direction_for("distance") == convergence.direction_for("tracking_rms") == "lower"
    points = _points(
        (1000, False, {"performance": 0.5}),
        (2000, False, {"performance": 0.05}),
        (3000, False, {"performance": 0.04}),
    )
    values = run_level_values(table, points, exclude_flagged=True)
    assert values["convergence_steps"] == pytest.approx(2000 + 1000 * (0.044 - 0.05) / (0.04 - 0.05))


@pytest.mark.parametrize(
    "bad",
    [
        "median",
        "mean_last:0",
        "mean_last:x",
        "mean_last:",
        "settle:0",
        "settle:1.5",
        "settle:x",
        "settle:nan",
    ],
)
def test_an_unknown_reduction_is_refused_naming_the_valid_ones(bad):
    with pytest.raises(ValueError, match="valid: final, first"):
        reduction(bad)

    @dataclass(frozen=True)
    class Bad(Plain):
        run_level: tuple = (RunLevel("plain", bad),)

    with pytest.raises(PluginError, match=r"metric 'plain'.*unknown reduction"):
        build_metric_table([Bad()])


def test_a_metric_without_declarations_gets_its_final_value_as_a_main_column():
    table = build_metric_table([Plain()])
    (checkpoint,) = table.checkpoint
    assert (checkpoint.name, checkpoint.label, checkpoint.unit, checkpoint.direction) == (
        "plain",
        "plain",
        "N",
        "lower",
    )
    (run,) = table.run
    assert (run.name, run.source, run.reduce, run.column) == ("plain", "plain", "final", "main")
    assert run.tasks is None
    assert run.shown_for("distance") and run.shown_for("tracking_rms") and run.direction_for("x") == "lower"


def test_two_metrics_declaring_one_run_level_name_are_refused_naming_both():
    @dataclass(frozen=True)
    class Clash(Plain):
        name: str = "clash"
        run_level: tuple = (RunLevel("plain"),)

    with pytest.raises(PluginError, match="'plain' is declared by metric 'plain' and by metric 'clash'"):
        build_metric_table([Plain(), Clash()])


def test_an_invalid_direction_is_refused():
    with pytest.raises(PluginError, match="direction must be one of higher, lower, neither"):
        build_metric_table([Plain(direction="up")])


def test_the_first_party_table_leads_with_the_valid_synergy_columns_then_the_thesiss():
    table = create_plugin_manager(load_entrypoints=False).metric_table()
    by_name = {d.name: d for d in table.run}
    shown = {
        task: [d.name for d in table.run if d.shown_for(task)]
        for task in ("distance", "tracking_rms", "height_rms")
    }
    task_columns = {
        "distance": ["performance", "convergence_steps", "performance_energy", "energy"],
        "tracking_rms": ["performance", "convergence_steps", "ee_index", "energy"],
        "height_rms": ["performance", "convergence_steps", "energy", "energy_ref"],
    }
    # the spatial SA and SEA pass their controls (docs/controls.md); FSA, DSA, SEA stay for the thesis
    synergy = ["spatial_sa", "spatial_sea", "fsa", "dsa", "sea"]
    assert shown == {task: [*names, *synergy] for task, names in task_columns.items()}
    assert not by_name["synergy_count"].shown_for("distance")  # no count ranks unequal synergies
    assert [by_name[n].reduce for n in ("fsa", "dsa", "sea")] == ["final", "delta", "range"]
    assert all(by_name[n].source == "sa" and by_name[n].respects_flags for n in ("fsa", "dsa", "sea"))
    assert by_name["sea"].direction == "lower" and by_name["fsa"].direction == "higher"
    performance = by_name["performance"]
    assert performance.direction_for("distance") == "higher"
    assert performance.direction_for("tracking_rms") == "lower"
    assert performance.label_for("distance") == "distance"
    assert performance.label_for("height_rms") == "RMS error"
    flagged = by_name["flagged_checkpoints"]
    assert (flagged.reduce, flagged.source) == ("sum", "flagged")


def _points(*rows):
    return [SeriesPoint(step, flagged, metrics) for step, flagged, metrics in rows]


def test_run_level_values_respect_flags_and_missing_values():
    table = create_plugin_manager(load_entrypoints=False).metric_table()
    points = _points(
        (100, True, {"sa": 7.0, "performance": 1.0, "flagged": 1.0}),
        (200, False, {"sa": 2.0, "performance": 2.0, "flagged": 0.0}),
        (300, True, {"sa": None, "performance": None, "flagged": 1.0}),  # synergy undefined: flagged
    )
    values = run_level_values(table, points, exclude_flagged=False)
    assert values["fsa"] == 2.0  # the last checkpoint with a defined SA
    assert values["dsa"] == pytest.approx(2.0 - 7.0) and values["sea"] == pytest.approx(5.0)
    assert values["performance"] is None  # final = the last checkpoint's value, which does not apply
    assert values["flagged_checkpoints"] == 2.0
    excluded = run_level_values(table, points, exclude_flagged=True)
    assert excluded["fsa"] == 2.0 and excluded["dsa"] is None and excluded["sea"] is None
    assert excluded["flagged_checkpoints"] == 2.0  # the count itself never drops flagged checkpoints


def test_synbench_metrics_json_lists_the_metric_table_with_plugins():
    result = run_cli("metrics", "--json")
    assert result.returncode == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["schema"] == "synbench.metrics" and document["schema_version"] == 1
    assert set(document["reductions"]) == set(REDUCTIONS)
    checkpoint = {m["name"]: m for m in document["checkpoint"]}
    assert checkpoint["energy"]["unit"] == "J" and checkpoint["energy"]["plugin"] == "synbench.builtin"
    run = {m["name"]: m for m in document["run"]}
    assert run["sea"]["reduce"] == "range" and run["sea"]["direction"] == "lower"
    table = create_plugin_manager().metric_table().as_dict()
    assert [m["name"] for m in document["run"]] == [m["name"] for m in table["run"]]
    plain = run_cli("metrics")
    assert plain.returncode == 0 and "run-level metrics" in plain.stdout and "sea" in plain.stdout
