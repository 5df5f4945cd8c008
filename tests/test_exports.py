"""The tidy and rliable reporters: what pandas and rliable read, escaped, and the docs' snippet run."""

from __future__ import annotations

import io
import itertools
import json
import re

import pytest
from conftest import ARM_PD_SMOKE_GROUP, REPO, run_cli
from synbench_reports.exports import TIDY_COLUMNS, RliableReporter, TidyReporter

pytestmark = pytest.mark.xdist_group(ARM_PD_SMOKE_GROUP)  # one worker builds the store once


@pytest.fixture
def store(arm_pd_smoke_store):
    return arm_pd_smoke_store


@pytest.mark.slow  # slow set: the shared SAC store's run, out of the 3-minute default run
def test_the_tidy_table_holds_every_checkpoint_and_run_value_once(store, tmp_path):
    pandas = pytest.importorskip("pandas")
    path = tmp_path / "results.csv"
    assert run_cli("report", str(store), "--format", "tidy", "-o", str(path)).returncode == 0
    table = pandas.read_csv(path)
    assert tuple(table.columns) == TIDY_COLUMNS
    report = json.loads(run_cli("report", str(store), "--format", "json").stdout)
    checkpoints = sum(len(cp["metrics"]) for c in report["cells"] for cp in c["checkpoints"])
    runs = sum(len(c["run_metrics"]) for c in report["cells"])
    assert len(table) == checkpoints + runs
    assert set(table.level) == {"checkpoint", "run"} and table.run.nunique() == len(report["cells"])
    one = report["cells"][0]
    row = table[(table.run == one["id"]) & (table.level == "run") & (table.metric == "performance")]
    assert row.value.item() == pytest.approx(one["run_metrics"]["performance"])
    for cell in report["cells"]:  # wall-clock time: each checkpoint's training and evaluation, summed
        times = table[(table.run == cell["id"]) & (table.level == "checkpoint") & (table.metric == "sa")]
        spent = [cp["train_seconds"] + cp["eval_seconds"] for cp in cell["checkpoints"]]
        assert list(times.wall_seconds) == pytest.approx(list(itertools.accumulate(spent)))
        assert all(cp["train_seconds"] >= 0 for cp in cell["checkpoints"])


@pytest.mark.slow  # slow set: the shared SAC store's run, out of the 3-minute default run
def test_the_rliable_scores_are_runs_by_tasks_per_algorithm(store):
    report = json.loads(run_cli("report", str(store), "--format", "json").stdout)
    text = io.StringIO()
    RliableReporter().render(report, text)
    scores = json.loads(text.getvalue())
    assert scores["tasks"] == ["Arm3D-3dof-line", "Arm3D-7dof-circle"]
    performance = scores["metrics"]["performance"]
    assert performance["directions"] == ["lower", "lower"]  # tracking: an RMS error
    for algorithm in ("pd", "sac"):
        matrix = performance["scores"][algorithm]
        assert len(matrix) == 2 and all(len(row) == 2 for row in matrix)  # 2 seeds × 2 tasks
    assert performance["task_min"][0] == min(
        v for a in ("pd", "sac") for v in (r[0] for r in performance["scores"][a])
    )


def test_text_cells_of_the_tidy_table_cannot_start_a_formula():
    report = {
        "cells": [
            {
                "id": "=cmd|' /C calc'!A0",
                "agent": "a",
                "agent_label": "+1",
                "algorithm": "@x",
                "seed": 0,
                "checkpoints": [{"step": 5, "flagged": False, "flag_reason": None, "metrics": {"=m": 1.0}}],
                "run_metrics": {"fsa": None},
            }
        ]
    }
    text = io.StringIO()
    TidyReporter().render(report, text)
    rows = text.getvalue().splitlines()[1:]
    assert all(not cell.startswith(("=", "+", "@")) for row in rows for cell in row.split(","))
    assert rows[-1].endswith(",run,5,fsa,,,,")  # not applicable: an empty value (and no wall seconds)


@pytest.mark.slow  # slow set: the shared SAC store's run, out of the 3-minute default run
def test_the_pandas_snippet_of_docs_results_md_runs_on_a_real_export(store, tmp_path, monkeypatch):
    pytest.importorskip("pandas")
    text = (REPO / "docs" / "results.md").read_text(encoding="utf-8")
    snippet = re.search(r"<!-- pandas-example -->\n```python\n(.*?)```", text, re.S).group(1)
    assert (
        run_cli("report", str(store), "--format", "tidy", "-o", str(tmp_path / "results.csv")).returncode == 0
    )
    assert (
        run_cli("report", str(store), "--format", "rliable", "-o", str(tmp_path / "scores.json")).returncode
        == 0
    )
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(snippet, "docs/results.md", "exec"), namespace)
    assert set(namespace["arrays"]) == {"pd", "sac"} and namespace["arrays"]["pd"].shape == (2, 2)
