"""What the reports say about their tests: no test with one seed, little power with 2-4, Holm families."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from conftest import REPO

from synbench import leaderboard
from synbench.metric_table import run_definitions_from_dicts
from synbench.metrics import stats
from synbench.plugins import create_plugin_manager

METRIC_TABLE = create_plugin_manager(load_entrypoints=False).metric_table().as_dict()
DEFINITIONS = run_definitions_from_dicts(METRIC_TABLE["run"])


def members(seeds: dict[str, int]) -> list[dict]:
    """Finished cells of one running-task table: ``seeds[algorithm]`` seeds each, every metric finite."""
    rng = np.random.default_rng(0)
    return [
        {
            "agent": "fake",
            "agent_label": "fake",
            "agent_params": {},
            "algorithm": algorithm,
            "seed": seed,
            "status": "done",
            "performance": "distance",
            "run_metrics": {d.name: float(rng.normal(1.0, 0.1)) for d in DEFINITIONS},
            "checkpoints": [],
        }
        for algorithm, n in seeds.items()
        for seed in range(n)
    ]


def table(seeds: dict[str, int]) -> dict:
    return leaderboard._table("fake", members(seeds), DEFINITIONS, "welch")


def note(seeds: dict[str, int]) -> str | None:
    from synbench_reports.tables import small_sample_note

    return small_sample_note(table(seeds))


def test_one_seed_says_no_test_ran_not_that_tests_are_weak() -> None:
    assert note({"sac": 1, "td3": 1}) == (
        "1 seed for sac, td3: no sd and no test against the other algorithms "
        "(a test needs at least 2 seeds per algorithm)."
    )
    assert "little power" not in note({"sac": 1})


def test_two_to_four_seeds_that_were_tested_have_little_power() -> None:
    assert note({"sac": 3, "td3": 2}) == (
        "n < 5 seeds for sac, td3: welch tests have little power; read p-values with care."
    )
    mixed = note({"sac": 3, "td3": 3, "pd": 1})
    assert mixed.startswith("1 seed for pd: no sd and no test") and "n < 5 seeds for sac, td3: welch" in mixed
    assert note({"sac": 3}) is None  # alone in its table: nothing was tested, and nothing is missing
    assert note({"sac": 5, "td3": 5}) is None


def report(seeds: dict[str, int]) -> dict:
    built = table(seeds)
    return {
        "schema": leaderboard.REPORT_SCHEMA,
        "schema_version": leaderboard.REPORT_SCHEMA_VERSION,
        "provenance": {},
        "suite": {"suite": {"name": "notes"}, "profile": "smoke", "evaluation": {}},
        "test": "welch",
        "units": {d.name: d.unit for d in DEFINITIONS},
        "metrics": [d.as_dict() for d in DEFINITIONS],
        "tables": [built],
        "studies": [],
        "cells": members(seeds),
    }


@pytest.mark.parametrize("name", ["rich", "md", "html"])
def test_every_reporter_says_no_test_ran_with_one_seed(name: str) -> None:
    buffer = io.StringIO()
    create_plugin_manager().reporters.get(name).render(report({"sac": 1, "td3": 1}), buffer)
    text = " ".join(buffer.getvalue().split())
    assert "no test against the other algorithms" in text
    assert "little power" not in text


def test_extra_columns_are_tested_and_holm_adjusted_as_their_own_family() -> None:
    built = table({"sac": 3, "td3": 3, "pd": 3})
    groups = {"columns": built["columns"], "extra_columns": built["extra_columns"]}
    for group, columns in groups.items():
        found = [c for c in built["comparisons"] if c["holm_group"] == group]
        assert {c["metric"] for c in found} == set(columns) and len(found) == 3 * len(columns)
        assert all(c["p_value"] is not None for c in found)
        expected = stats.holm(np.array([c["p_value"] for c in found]))
        np.testing.assert_allclose([c["p_holm"] for c in found], expected)


def test_docs_metrics_md_describes_the_two_holm_families_and_every_extra_column() -> None:
    text = (REPO / "docs" / "metrics.md").read_text(encoding="utf-8")
    section = text.split("## 6. Statistics", 1)[1].split("\n## 7.", 1)[0]
    assert "not tested" not in section
    families = dict(re.findall(r'- `"(\w+)"`: (.*?)(?=\n  - `"|\n\n)', section, re.S))
    assert set(families) == {"columns", "extra_columns"}
    extra = set(re.findall(r"`(\w+)`", families["extra_columns"].split("(those of", 1)[1]))
    main_everywhere = {m["name"] for m in METRIC_TABLE["run"] if m["column"] == "main" and m["tasks"] is None}
    assert extra == {m["name"] for m in METRIC_TABLE["run"]} - main_everywhere


def test_every_flag_reason_the_analysis_writes_is_counted_by_name() -> None:
    """A checkpoint whose rollouts ended before the window was counted as nothing: 'flagged (; ...)'."""
    from synbench_reports.reporters import _flag_note

    from synbench import WindowSpec
    from synbench.analysis.synergy_analysis import window_not_reached

    reasons = [
        "rollout 0 travelled 0.001 m < 1 m",
        "signal std 0.001 < 0.01",
        "synergy undefined: zero variance",
        "degenerate: rollouts identical (spread 1e-09 < 0.001), so R²₁ = 1 and SA is maximal",
        window_not_reached(40, WindowSpec("distance", 200, distance=25.0)),
    ]
    checkpoints = [{"step": i, "flagged": True, "flag_reason": r} for i, r in enumerate(reasons)]
    report = {
        "cells": [{"agent_label": "fake", "checkpoints": checkpoints}],
        "suite": {"evaluation": {}},
        "metrics": [],
    }
    text = _flag_note(report, "fake")
    assert text is not None and "(;" not in text
    assert text.startswith("5 of 5 checkpoints flagged (1 near-static, 1 flat signal, 1 undefined synergy, ")
    assert "1 rollouts too short: ended before the synergy window" in text


def test_the_summary_says_when_no_exact_test_could_reach_the_level() -> None:
    from synbench_reports.summary import comparison_lines

    def report(floor: float) -> dict:
        metric = {"mean": 1.0, "sd": 0.1}
        return {
            "metrics": [],
            "tables": [
                {
                    "agent": "A",
                    "rows": [
                        {"algorithm": "a", "metrics": {"fsa": metric}},
                        {"algorithm": "b", "metrics": {"fsa": metric}},
                    ],
                    "directions": {"fsa": "higher"},
                    "labels": {"fsa": "FSA"},
                    "comparisons": [
                        {
                            "metric": "fsa",
                            "a": "a",
                            "b": "b",
                            "p_value": 0.2,
                            "p_holm": 0.2,
                            "p_min_exact": floor,
                        }
                    ],
                }
            ],
        }

    assert comparison_lines(report(0.1))[-1] == (
        "With these seeds no exact two-group test can give p below 0.1 (2 / C(n_a + n_b, n_a)): a smaller p "
        "rests on the test's normality assumption alone."
    )
    assert "no exact two-group test" not in comparison_lines(report(2 / 252))[-1]  # 5 vs 5: 0.0079
