"""Leaderboards never crown a saturated value: degenerate FSA/DSA/SEA marked in every reporter, never best."""

from __future__ import annotations

import csv
import io
import json

import pytest

from synbench.leaderboard import build_report, degenerate_values
from synbench.metric_table import run_definitions_from_dicts
from synbench.plugins import create_plugin_manager
from synbench.store import CheckpointRecord, Store, StoreWriter

pytestmark = pytest.mark.xdist_group("degenerate_reports")  # one worker builds the module's fixtures once

DEGENERATE = "degenerate: rollouts identical (spread 6e-15 < 0.001), so R²₁ = 1 and SA is maximal"


def _record(step: int, sa: float, reason: str | None) -> CheckpointRecord:
    metrics = {"sa": sa, "performance": 0.05, "flagged": float(reason is not None)}
    return CheckpointRecord(step, (300, 400), reason is not None, reason, metrics, {}, None, None, 0.0)


def _cell(cid: str, algorithm: str, seed: int, steps: list[int]) -> dict:
    return {
        "id": cid,
        "agent": "arm3d",
        "agent_label": "Arm3D-3dof-line",
        "agent_params": {"dof": 3},
        "algorithm": algorithm,
        "hyperparameters": {},
        "seed": seed,
        "performance": "tracking_rms",
        "checkpoints": steps,
        "sweep": None,
    }


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """PD: one degenerate checkpoint per seed (FSA = 8, the maximum); SAC: degenerate only at its end."""
    root = tmp_path_factory.mktemp("degenerate")
    table = create_plugin_manager(load_entrypoints=False).metric_table()
    cells = [_cell(f"pd-s{s}", "pd", s, [0]) for s in range(3)]
    cells += [_cell(f"sac-s{s}", "sac", s, [100, 200]) for s in range(3)]
    store = StoreWriter.open(root)
    store.start_run({"suite": {"name": "d"}, "evaluation": {}}, {}, cells, table.as_dict())
    for s in range(3):
        store.begin_cell(f"pd-s{s}")
        store.add_checkpoint(f"pd-s{s}", _record(0, 8.0, DEGENERATE))
        store.finish_cell(f"pd-s{s}", {"fsa": 8.0, "performance": 0.05}, 1.0, 1.0)
        store.begin_cell(f"sac-s{s}")
        last = DEGENERATE if s == 0 else None  # seed 0 ends degenerate, seeds 1 and 2 do not
        store.add_checkpoint(f"sac-s{s}", _record(100, 3.0, None))
        store.add_checkpoint(f"sac-s{s}", _record(200, 8.0 if s == 0 else 4.0 + s, last))
        finals = {"fsa": 8.0 if s == 0 else 4.0 + s, "dsa": 1.0, "sea": 1.0, "performance": 0.04}
        store.finish_cell(f"sac-s{s}", finals, 1.0, 1.0)
    store.close()
    opened = Store.open(root)
    try:
        return build_report(opened)
    finally:
        opened.close()


def test_a_value_from_degenerate_checkpoints_only_is_degenerate():
    definitions = run_definitions_from_dicts(
        create_plugin_manager(load_entrypoints=False).metric_table().as_dict()["run"]
    )

    def cp(sa, reason):
        return {"flagged": reason is not None, "flag_reason": reason, "metrics": {"sa": sa}}

    late = [cp(3.0, None), cp(8.0, DEGENERATE)]
    assert degenerate_values(definitions, late, exclude_flagged=False) == ["fsa"]  # DSA, SEA: one end real
    both = [cp(8.0, DEGENERATE), cp(8.0, "signal std 0.001 < 0.01; " + DEGENERATE)]
    assert degenerate_values(definitions, both, exclude_flagged=False) == ["fsa", "dsa", "sea"]
    assert degenerate_values(definitions, late, exclude_flagged=True) == []  # flagged ones left out
    assert degenerate_values(definitions, [cp(3.0, "signal std 0.001 < 0.01")], False) == []
    single = [cp(8.0, DEGENERATE)]  # one checkpoint: DSA and SEA do not apply, so are not degenerate
    assert degenerate_values(definitions, single, False, {"fsa": 8.0, "dsa": None, "sea": None}) == ["fsa"]


def test_the_report_counts_degenerate_seeds_per_algorithm_and_column(report):
    (table,) = report["tables"]
    assert table["degenerate"] == {"pd": {"fsa": 3}, "sac": {"fsa": 1}}
    assert {c["id"]: c["degenerate"] for c in report["cells"]} == {
        "pd-s0": ["fsa"],
        "pd-s1": ["fsa"],
        "pd-s2": ["fsa"],
        "sac-s0": ["fsa"],
        "sac-s1": [],
        "sac-s2": [],
    }


def _render(report, name: str) -> str:
    stream = io.StringIO()
    create_plugin_manager().reporters.get(name).render(report, stream)
    return stream.getvalue()


def test_markdown_marks_them_and_bolds_no_degenerate_best(report):
    text = _render(report, "md")
    rows: dict[str, str] = {}
    header, fsa = "", None
    for line in text.splitlines():  # the leaderboard may be split into several tables: take FSA's
        if line.startswith("| algorithm |"):
            header = line
        elif "FSA" in header and line.startswith(("| pd |", "| sac |")):
            rows[line.split(" | ")[0][2:]] = line
            fsa = next(i for i, cell in enumerate(header.split(" | ")) if cell.startswith("FSA"))
    pd_row, sac_row = rows["pd"], rows["sac"]
    assert pd_row.split(" | ")[fsa] == "8 ± 0 †"  # every seed degenerate, not bold although highest
    assert sac_row.split(" | ")[fsa].endswith("†1/3")  # 1 of 3 seeds: a partly saturated mean, not best
    assert "**" not in sac_row.split(" | ")[fsa]
    assert "† degenerate: the value comes only from checkpoints whose rollouts are identical" in text
    assert "**0.04 ± 0**" in sac_row  # other columns keep their best


def test_rich_and_html_mark_them_too_and_never_bold_them(report):
    rich = _render(report, "rich")
    assert "8 ± 0 †" in rich and "†1/3" in rich and "† degenerate" in rich
    html = _render(report, "html")
    assert "<td>8 ± 0 †</td>" in html and "<strong>8 ± 0 †</strong>" not in html
    assert "never a degenerate value" in html


def test_csv_and_json_name_the_degenerate_values(report):
    rows = list(csv.DictReader(io.StringIO(_render(report, "csv"))))
    assert {r["cell"]: r["degenerate"] for r in rows}["pd-s0"] == "fsa"
    assert {r["cell"]: r["degenerate"] for r in rows}["sac-s1"] == ""
    data = json.loads(_render(report, "json"))
    assert data["tables"][0]["degenerate"]["pd"] == {"fsa": 3}
