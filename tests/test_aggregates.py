"""Aggregates across tasks (synbench.metrics.aggregates, synbench.analysis.aggregation, synbench aggregate).

Checked against independent computations: scipy's trimmed mean, scipy's Mann-Whitney U, and a bootstrap
written out here by hand; and on a hand-made report with failed runs and a task one algorithm lacks.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import ARM_PD_SMOKE_GROUP, run_cli
from scipy import stats

from synbench.analysis.aggregation import aggregate, aggregate_report
from synbench.metrics import aggregates


def test_iqm_mean_median_and_optimality_gap_follow_their_definitions():
    tasks = [np.array([1.0, 2.0, 3.0, 4.0]), np.array([5.0, 6.0, 7.0, 8.0])]
    assert aggregates.iqm(tasks) == pytest.approx(stats.trim_mean(np.arange(1.0, 9.0), 0.25)) == 4.5
    assert aggregates.mean(tasks) == pytest.approx(4.5)
    assert aggregates.median([np.array([1.0]), np.array([2.0]), np.array([10.0])]) == 2.0
    assert aggregates.optimality_gap([np.array([0.5, 1.2])]) == pytest.approx(0.25)


def test_probability_of_improvement_is_the_mann_whitney_probability_averaged_over_tasks():
    rng = np.random.default_rng(0)
    x = [rng.normal(0.6, 0.1, 5), rng.integers(0, 3, 4).astype(float)]
    y = [rng.normal(0.5, 0.1, 7), rng.integers(0, 3, 6).astype(float)]  # ties in the second task
    expected = np.mean(
        [stats.mannwhitneyu(a, b).statistic / (a.size * b.size) for a, b in zip(x, y, strict=True)]
    )
    assert aggregates.probability_of_improvement(x, y) == pytest.approx(expected)
    assert aggregates.probability_of_improvement(x, y) + aggregates.probability_of_improvement(
        y, x
    ) == pytest.approx(1.0)


def test_the_bootstrap_resamples_runs_within_each_task_and_is_seeded():
    tasks = [np.array([0.1, 0.9, 0.5]), np.array([0.3, 0.4]), np.array([0.8])]
    got = aggregates.bootstrap(tasks, aggregates.mean, reps=300, seed=7)
    rng = np.random.default_rng(7)  # the same draws by hand: per task, its own size, with replacement
    by_hand = [
        np.mean(np.concatenate([t[rng.integers(0, t.size, t.size)] for t in tasks])) for _ in range(300)
    ]
    assert (got.low, got.high) == pytest.approx(tuple(np.percentile(by_hand, [2.5, 97.5])))
    assert got == aggregates.bootstrap(tasks, aggregates.mean, reps=300, seed=7)
    constant = aggregates.bootstrap([np.full(3, 0.2), np.full(2, 0.6)], aggregates.mean, reps=50)
    assert constant.low == constant.high == pytest.approx(constant.value)  # each task's runs alike
    one_task = aggregates.bootstrap([tasks[0]], aggregates.mean, reps=200, seed=3)
    rng = np.random.default_rng(3)  # one task: the ordinary bootstrap over runs
    plain = [np.mean(tasks[0][rng.integers(0, 3, 3)]) for _ in range(200)]
    assert one_task.low == pytest.approx(np.percentile(plain, 2.5))


def test_a_performance_profile_is_the_fraction_of_runs_above_each_threshold_averaged_over_tasks():
    tasks = [np.array([0.2, 0.6]), np.array([0.9, 0.9, 0.1, 0.5])]
    profile = aggregates.score_distribution(tasks, np.array([0.0, 0.5, 0.95]))
    np.testing.assert_allclose(profile, [1.0, (0.5 + 0.5) / 2, 0.0])
    curve, low, high = aggregates.performance_profile(tasks, np.array([0.5]), reps=200)
    assert low[0] <= curve[0] <= high[0]


def test_min_max_normalisation_flips_a_lower_is_better_metric_and_centres_a_constant_task():
    scaled, bounds = aggregates.min_max_normalise(
        {"a": [np.array([1.0, 3.0]), np.array([2.0])], "b": [np.array([5.0]), np.array([2.0])]},
        higher_is_better=False,
    )
    np.testing.assert_allclose(scaled["a"][0], [1.0, 0.5])
    np.testing.assert_allclose(scaled["b"][0], [0.0])
    assert scaled["a"][1][0] == scaled["b"][1][0] == 0.5 and bounds == [(1.0, 5.0), (2.0, 2.0)]


def _report():
    def cell(label, algorithm, seed, value, kind="distance", status="done"):
        return {"agent_label": label, "algorithm": algorithm, "seed": seed, "status": status,
                "performance": kind, "run_metrics": {"performance": value}}  # fmt: skip

    cells = [
        cell("run", "sac", 0, 10.0), cell("run", "sac", 1, 12.0), cell("run", "td3", 0, 8.0),
        cell("run", "td3", 1, None), cell("run", "td3", 2, 9.0, status="failed"),
        cell("arm", "sac", 0, 0.02, "tracking_rms"), cell("arm", "td3", 0, 0.04, "tracking_rms"),
        cell("only-sac", "sac", 0, 1.0),
    ]  # fmt: skip
    return {
        "cells": cells,
        "tables": [{"agent": "run"}, {"agent": "arm"}, {"agent": "only-sac"}],
        "metrics": [
            {"name": "performance", "direction": "higher", "direction_by_task": {"tracking_rms": "lower"}}
        ],
    }


def test_a_report_is_aggregated_per_task_with_directions_and_missing_runs_counted():
    result = aggregate(_report(), "performance", reps=200)
    assert result["tasks"] == ["run", "arm"] and result["tasks_left_out"] == ["only-sac"]
    assert result["directions"] == ["higher", "lower"]
    assert result["runs_without_value"] == {"sac": 0, "td3": 1}  # the failed cell is no run at all
    # run: sac 10, 12 and td3 8 -> 0.5, 1, 0; arm: lower is better, sac 0.02 -> 1, td3 0.04 -> 0
    assert result["algorithms"]["sac"]["mean"]["value"] == pytest.approx((0.5 + 1.0 + 1.0) / 3)
    assert result["algorithms"]["td3"]["iqm"]["value"] == pytest.approx(0.0)
    (sac_over_td3,) = [i for i in result["improvement"] if i["x"] == "sac"]
    assert sac_over_td3["value"] == pytest.approx(1.0)
    assert json.dumps(aggregate_report(_report(), ("performance", "nope"), reps=100))  # serialisable
    assert aggregate_report(_report(), ("nope",), reps=100)["unknown"] == ["nope"]


@pytest.mark.slow  # slow set (CI's second step): the shared store's run keeps the default run under 3 min
@pytest.mark.xdist_group(ARM_PD_SMOKE_GROUP)
def test_synbench_aggregate_prints_the_aggregates_of_a_store(arm_pd_smoke_store):
    out = arm_pd_smoke_store
    shown = run_cli("aggregate", str(out), "--metric", "performance", "--reps", "200", "--format", "json")
    assert shown.returncode == 0, shown.stderr
    (block,) = json.loads(shown.stdout)["aggregates"]
    assert block["tasks"] == ["Arm3D-3dof-line", "Arm3D-7dof-circle"] and set(block["algorithms"]) == {
        "pd",
        "sac",
    }
    table = run_cli("aggregate", str(out), "--reps", "200")
    assert table.returncode == 0 and "IQM" in table.stdout
    markdown = run_cli("report", str(out), "--format", "md")
    assert "## Aggregates across configurations" in markdown.stdout  # two algorithms: the reports show them
    from synbench_reports.aggregate_views import profile_figure, report_aggregates, sample_efficiency_figure

    result = report_aggregates(json.loads(run_cli("report", str(out), "--format", "json").stdout))
    assert sample_efficiency_figure(result) is not None and profile_figure(result) is not None  # plot's too
    wrong = run_cli("aggregate", str(out), "--metric", "nope")
    assert wrong.returncode == 2 and "--metric nope: not a run-level metric" in wrong.stderr


def test_every_aggregate_on_the_same_resamples_equals_each_bootstrapped_alone():
    tasks = [np.array([0.1, 0.9, 0.5, 0.7]), np.array([0.3, 0.4])]
    together, profile = aggregates.bootstrap_all(
        tasks, aggregates.AGGREGATES, reps=300, seed=5, taus=np.array([0.5])
    )
    for name, statistic in aggregates.AGGREGATES.items():
        assert together[name] == aggregates.bootstrap(tasks, statistic, reps=300, seed=5)
    assert profile[0] == pytest.approx(aggregates.performance_profile(tasks, np.array([0.5]), 300, seed=5)[0])


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 7, 8, 13])
def test_the_iqm_is_scipys_trimmed_mean_at_every_size(n):
    values = np.random.default_rng(n).normal(size=n)
    assert aggregates.iqm([values[: n // 2], values[n // 2 :]]) == pytest.approx(
        stats.trim_mean(values, 0.25)
    )


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
@pytest.mark.xdist_group(ARM_PD_SMOKE_GROUP)
def test_synbench_plot_writes_the_aggregate_figures_of_a_two_algorithm_store(arm_pd_smoke_store, tmp_path):
    shown = run_cli("plot", str(arm_pd_smoke_store), "--out", str(tmp_path / "figures"))
    assert shown.returncode == 0, shown.stderr
    names = {p.name for p in (tmp_path / "figures").iterdir()}
    for stem in ("aggregates__sample_efficiency", "aggregates__performance_profiles"):
        assert {f"{stem}.png", f"{stem}.svg"} <= names
        assert (tmp_path / "figures" / f"{stem}.png").stat().st_size > 1000
