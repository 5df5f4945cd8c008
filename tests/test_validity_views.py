"""Validity travels with the number: cases read from a store, judged once, kept, and shown in every view."""

from __future__ import annotations

import json

import pytest
from conftest import pd_store, report_json, run_cli

from synbench.analysis import report_validity
from synbench.analysis.controls import ControlShape
from synbench.analysis.report_validity import (
    VALIDITY_FILE,
    configuration_cases,
    report_metric_validity,
    rounded_shape,
    store_validity,
)

SETTINGS = {
    "rollouts": 10, "steps": 1000, "components": 9, "variant": "reference", "rule": "simpson",
    "signal": "ctrl", "align": "peak",
    "window": {"kind": "fixed", "start": 300, "distance": None, "length": 400},
    "static_distance": 1.0, "static_signal_std": 0.01, "exclude_flagged": False, "energy_measure": "energy",
    "seed": 1000003, "degenerate_spread": 0.001, "batched_rollouts": False,
    "variability": {"kind": "motor_noise", "std": 0.02, "scale": None}, "synergy_vaf": 0.9,
}  # fmt: skip


def _cell(label: str, movement: list[float | None], windows: list[int], **extra) -> dict:
    checkpoints = [
        {"step": 1000 * (i + 1), "window": [300, w], "metrics": {"movement": m, "saturation": 0.12}}
        for i, (m, w) in enumerate(zip(movement, windows, strict=True))
    ]
    return {
        "agent_label": label, "status": "done", "settings": SETTINGS, "actuators": list("abcdefg"),
        "dt": 0.02, "checkpoints": checkpoints, **extra,
    }  # fmt: skip


def test_a_configurations_shape_is_its_checkpoints_median_rounded():
    (case,) = configuration_cases([_cell("A", [0.31, 0.4, 0.45], [390, 400, 420])])
    assert case.protocol.name == "motor-0.02" and case.protocol.align == "peak"
    assert case.shape == ControlShape(joints=7, rollouts=10, window=400, movement=0.4, saturation=0.1)
    assert case.shape_source == "measured" and case.settings.variability.std == 0.02


def test_a_store_older_than_the_movement_metric_estimates_it_from_the_energy_index_and_says_so():
    cell = _cell("A", [None], [400])
    cell["checkpoints"][0]["metrics"] = {"energy_index": 0.25**2 * 1000 * 7}  # RMS 0.25 over T·J
    (case,) = configuration_cases([cell])
    assert case.shape.movement == 0.3  # 0.25 rounded to the grid (log-nearest: 0.3)
    assert "energy_index" in case.shape_source


def test_shapes_are_rounded_so_that_near_equal_configurations_share_a_judgement():
    shape = rounded_shape(ControlShape(window=412, movement=0.162, saturation=0.137))
    assert (shape.window, shape.movement, shape.saturation) == (400, 0.15, 0.15)


def test_each_distinct_case_is_judged_once_and_kept_beside_the_store(tmp_path, monkeypatch):
    calls = []

    def fake(metrics, shape, protocol, settings):
        from synbench.analysis.validity import Verdict

        calls.append((shape, protocol.name))
        return {m.name: Verdict(m.name, "fail", ("does not rank k (matched)",)) for m in metrics}, 0.5

    monkeypatch.setattr("synbench.analysis.validity.timed_assess", fake)
    monkeypatch.setattr(report_validity, "_MEMO", {})
    table = {"checkpoint": [{"name": "sa", "synergy": {"kind": "area", "across_trials": True}}]}
    cells = [_cell("A", [0.4], [400]), _cell("B", [0.41], [401])]  # one rounded shape, one protocol
    entries = store_validity(cells, table, tmp_path)
    assert len(calls) == 1 and len(entries) == 1 and entries[0]["labels"] == ["A", "B"]
    assert entries[0]["verdicts"]["sa"]["status"] == "fail"
    kept = json.loads((tmp_path / VALIDITY_FILE).read_text())
    assert kept["schema"] == "synbench.validity" and len(kept["entries"]) == 1
    monkeypatch.setattr(report_validity, "_MEMO", {})
    store_validity(cells, table, tmp_path)  # a later report reads the kept verdicts
    assert len(calls) == 1


def test_a_metric_whose_plugin_is_gone_is_not_assessed_and_a_table_without_synergy_has_none(tmp_path):
    area = {"kind": "area", "across_trials": False}
    table = {"checkpoint": [{"name": "third_party_area", "synergy": area}]}
    (entry,) = store_validity([_cell("A", [0.4], [400])], table, None, metrics=[])
    assert entry["verdicts"]["third_party_area"]["reasons"] == ["its plugin is not installed"]
    assert store_validity([_cell("A", [0.4], [400])], {"checkpoint": [{"name": "energy"}]}, None) == []


def _report(status: str = "fail") -> dict:
    entry = {
        "status": status, "reasons": ["copies of one rollout score as coordination"], "source": "sa",
        "protocol": "motor-0.02", "protocol_words": "motor noise …; align peak", "shape_words": "7 joints",
        "shape_source": "measured", "key": "k",
    }  # fmt: skip
    spatial = {**entry, "status": "pass", "reasons": [], "source": "spatial_sa"}
    rows = [
        {"algorithm": a, "n": 3, "seeds": [0, 1, 2], "pending": 0,
         "metrics": {"sea": {"mean": m, "sd": 0.1, "n": 3, "values": [m] * 3},
                     "spatial_sea": {"mean": m, "sd": 0.1, "n": 3, "values": [m] * 3}}}
        for a, m in (("sac", 1.0), ("td3", 2.0))
    ]  # fmt: skip
    comparisons = [
        {"metric": metric, "a": "sac", "b": "td3", "p_value": 0.01, "p_study": 0.02, "holm_group": "columns"}
        for metric in ("sea", "spatial_sea")
    ]
    table = {
        "agent": "A", "columns": ["spatial_sea", "sea"], "extra_columns": [],
        "directions": {"sea": "lower", "spatial_sea": "lower"},
        "labels": {"sea": "SEA", "spatial_sea": "spatial SEA"},
        "rows": rows, "degenerate": {}, "comparisons": comparisons,
        "validity": {"sea": entry, "spatial_sea": spatial},
    }  # fmt: skip
    metrics = [{"name": "sea", "label": "SEA"}, {"name": "spatial_sea", "label": "spatial SEA"}]
    return {"tables": [table], "metrics": metrics, "units": {}, "cells": [], "studies": [],
            "suite": {"evaluation": {}}}  # fmt: skip


def test_every_synergy_column_is_marked_and_a_failing_one_has_no_best():
    from synbench_reports.tables import best_rows, column_title
    from synbench_reports.validity_views import validity_note

    report = _report()
    table = report["tables"][0]
    assert column_title(table, "sea", {}) == "SEA ↓ ✗"
    assert column_title(table, "spatial_sea", {}) == "spatial SEA ↓ ✓"
    assert best_rows(table, "sea") == set() and best_rows(table, "spatial_sea") == {0}
    note = validity_note(table)
    assert "motor noise …; align peak" in note and "✓ spatial SEA pass" in note
    assert "✗ SEA fail: copies of one rollout score as coordination" in note


def test_the_summary_states_the_valid_findings_first_and_names_the_others():
    from synbench_reports.summary import summary_lines

    lines = summary_lines(_report())
    valid = next(i for i, line in enumerate(lines) if line.startswith("A, spatial SEA"))
    invalid = next(i for i, line in enumerate(lines) if "A, SEA" in line)
    assert valid < invalid
    assert lines[invalid].startswith(
        "Not a synergy finding under this protocol (motor-0.02: copies of one rollout score as coordination)"
    )
    assert any(line.startswith("Synergy measures checked on controls") and "✗ SEA" in line for line in lines)


def test_every_claim_line_says_its_robustness_verdict_when_a_result_is_given():
    from synbench_reports.summary import summary_lines

    report = _report()
    key = "comparison | A | spatial_sea | sac vs td3"
    report["robustness"] = {"protocol_count": 7, "claims": {key: {"verdict": "robust in direction"}}}
    lines = summary_lines(report)
    assert any("spatial SEA" in line and "robustness across the 7 protocols: robust in direction" in line
               for line in lines)  # fmt: skip
    assert any("A, SEA" in line and "robustness: not in the grid's result" in line for line in lines)


def test_a_metric_fails_over_a_report_if_it_fails_in_any_table():
    report = _report()
    assert report_metric_validity(report, "sea")["status"] == "fail"
    assert report_metric_validity(report, "spatial_sea")["status"] == "pass"
    assert report_metric_validity(report, "performance") is None


@pytest.mark.slow  # slow set: a real run and its judgement, out of the 3-minute default run
@pytest.mark.xdist_group("validity-pd-store")
def test_a_real_store_keeps_its_verdicts_and_every_format_shows_them(tmp_path):
    out = pd_store(tmp_path)
    assert (out / VALIDITY_FILE).is_file()  # judged when the run ended (its leaderboard)
    report = report_json(out)
    (entry,) = report["validity"]
    assert entry["protocol"] == "none" and entry["shape"]["joints"] == 3 and entry["seconds"] > 0
    table = report["tables"][0]
    assert {"fsa", "spatial_sa", "synergy_count"} <= set(table["validity"])
    markdown = run_cli("report", str(out), "--format", "md").stdout
    assert "synergy controls under none; align peak at 3 joints, 3 rollouts" in markdown
    assert " ✓" in markdown or " ✗" in markdown
    tidy = run_cli("aggregate", str(out), "--format", "json")
    assert tidy.returncode == 0, tidy.stderr
    blocks = {b["metric"]: b for b in json.loads(tidy.stdout)["aggregates"]}
    assert blocks["spatial_sa"]["validity"]["status"] in ("pass", "fail", "not assessed")
    assert blocks["performance"]["validity"] is None


@pytest.mark.slow  # two judgements at the arms' shape (seconds each): the slow set
def test_a_run_at_the_arms_shape_is_judged_as_docs_controls_md_shows(monkeypatch):
    """The store's path (cases, settings, rounding) and docs/controls.md's table give one verdict."""
    from synbench.analysis import controls, validity
    from synbench.plugins import load_plugins

    monkeypatch.setattr(report_validity, "_MEMO", {})
    metrics = [m for m in load_plugins().metrics.in_registration_order() if getattr(m, "synergy", None)]
    cell = _cell("Arm3D-7dof", [0.15] * 3, [400] * 3)
    for checkpoint in cell["checkpoints"]:
        checkpoint["metrics"]["saturation"] = 0.0
    table = {"checkpoint": [{"name": m.name, "synergy": m.synergy.as_dict()} for m in metrics]}
    (entry,) = store_validity([cell], table, None, metrics)
    assert entry["shape"] == {**controls.ARM_SHAPE.__dict__}
    motor = next(p for p in controls.PROTOCOLS if p.name == "motor-0.02")
    rows = validity.validity_table(metrics, protocols=[motor], variants=("reference",))
    docs = {r["metric"]: r for r in rows}
    for name, verdict in entry["verdicts"].items():
        shown = docs["sa:reference" if name == "sa" else name]
        assert (verdict["status"], verdict["reasons"], verdict["families"]) == (
            shown["status"], shown["reasons"], shown["families"]
        ), name
