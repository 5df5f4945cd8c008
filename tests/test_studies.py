"""Study views on a hand-made store: exact rows and regions, and the same numbers in every format."""

from __future__ import annotations

import csv
import io
import json

import pytest

from synbench.analysis.studies import region
from synbench.leaderboard import build_report
from synbench.plugins import create_plugin_manager
from synbench.store import CheckpointRecord, Store, StoreWriter

pytestmark = pytest.mark.xdist_group("studies")  # one worker builds the module's fixtures once

SWEEP = {2: (1.0, 0.05), 4: (2.0, 0.02), 6: (3.0, 0.03), 8: (4.0, 0.06)}
"""dof → (SEA, RMS error): medians 2.5 and 0.04, so 2 unfit, 4 optimal, 6 redundant, 8 underperformed."""
EXPECTED_REGIONS = {2: "unfit", 4: "optimal", 6: "redundant", 8: "underperformed"}


def _cell(cid, agent, label, params, algorithm, seed, performance, checkpoints, sweep=None):
    return {
        "id": cid,
        "agent": agent,
        "agent_label": label,
        "agent_params": params,
        "algorithm": algorithm,
        "hyperparameters": {},
        "seed": seed,
        "performance": performance,
        "checkpoints": checkpoints,
        "sweep": sweep,
    }


def _record(step, **metrics):
    return CheckpointRecord(step, (0, 10), False, None, metrics, {}, None, None, 0.0)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    root = tmp_path_factory.mktemp("studies")
    table = create_plugin_manager(load_entrypoints=False).metric_table().as_dict()
    cells, checkpoints, finals = [], {}, {}
    for dof, (sea, rms) in SWEEP.items():
        for seed, delta in ((0, -0.1), (1, 0.1)):
            cid = f"arm2d-dof{dof}-sac-s{seed}"
            cells.append(
                _cell(
                    cid,
                    "arm2d",
                    f"arm2d[dof={dof}]",
                    {"dof": dof},
                    "sac",
                    seed,
                    "tracking_rms",
                    [100],
                    ["dof", dof],
                )
            )
            checkpoints[cid] = [_record(100, performance=rms + delta / 100, sa=2.0)]
            finals[cid] = {"sea": sea + delta, "performance": rms + delta / 100, "fsa": 2.0}
    for algorithm, steps in (("pd", [0]), ("sac", [100, 200])):
        for seed in (0, 1):
            cid = f"arm3d-{algorithm}-s{seed}"
            cells.append(
                _cell(cid, "arm3d", "Arm3D-line", {"task": "line"}, algorithm, seed, "tracking_rms", steps)
            )
            checkpoints[cid] = [
                _record(
                    step,
                    performance=0.04 - step / 10_000 + seed / 1000,
                    energy=10.0 - step / 50,
                    ee_index=2.0 + step,
                )
                for step in steps
            ]
            finals[cid] = {"performance": checkpoints[cid][-1].metrics["performance"]}
    for gait, phase in (("gallop", 0.9), ("trot", -0.8)):
        cid = f"fc-{gait}-sac-s0"
        cells.append(
            _cell(
                cid,
                "fullcheetah",
                f"FC-{gait}",
                {"gait": gait, "target_speed": 2.0},
                "sac",
                0,
                "distance",
                [100],
            )
        )
        checkpoints[cid] = [_record(100, performance=5.0)]
        finals[cid] = {
            "performance": 5.0,
            "energy_index": 3.0,
            "performance_energy": 0.5,
            "gait_phase": phase,
        }
    suite = {
        "suite": {"name": "studies"},
        "profile": None,
        "seeds": 2,
        "agents": [],
        "training": {},
        "evaluation": {},
    }
    s = StoreWriter.open(root)
    s.start_run(suite, {}, cells, table)
    for cid, records in checkpoints.items():
        s.begin_cell(cid)
        for record in records:
            s.add_checkpoint(cid, record)
        s.finish_cell(cid, finals[cid], 1.0, 1.0)
    s.close()
    return root


@pytest.fixture(scope="module")
def report(store):
    opened = Store.open(store)
    try:
        return build_report(opened)
    finally:
        opened.close()


def _study(report, kind):
    return [s for s in report["studies"] if s["kind"] == kind]


def test_the_region_rule():
    assert region(1.0, 1.0, 0.5, 2.0, "higher") == "optimal"
    assert region(1.0, 3.0, 0.5, 2.0, "higher") == "redundant"
    assert region(0.1, 3.0, 0.5, 2.0, "higher") == "underperformed"
    assert region(0.1, 1.0, 0.5, 2.0, "higher") == "unfit"
    assert region(0.1, 1.0, 0.5, 2.0, "lower") == "optimal"  # an RMS error: lower is better
    assert region(0.5, 2.0, 0.5, 2.0, "higher") == "redundant"  # the medians themselves count as high


def test_the_sweep_table_has_one_row_per_value_and_algorithm_with_its_region(report):
    (sweep,) = _study(report, "sweep")
    assert sweep["param"] == "dof" and sweep["performance_direction"] == "lower"
    assert sweep["medians"] == {"performance": pytest.approx(0.04), "sea": pytest.approx(2.5)}
    assert [(r["value"], r["algorithm"]) for r in sweep["rows"]] == [(d, "sac") for d in SWEEP]
    for row in sweep["rows"]:
        sea, rms = SWEEP[row["value"]]
        assert row["sea"]["mean"] == pytest.approx(sea) and row["sea"]["n"] == 2
        assert row["sea"]["sd"] == pytest.approx(0.2 / 2**0.5)
        assert row["performance"]["mean"] == pytest.approx(rms)
        assert row["region"] == EXPECTED_REGIONS[row["value"]]
    assert [c["label"] for c in sweep["columns"]] == ["dof", "algorithm", "SEA", "RMS error", "region"]


def test_the_controller_table_lists_the_controller_and_every_training_step(report):
    (table,) = _study(report, "controller_vs_training")
    assert table["agent"] == "Arm3D-line"
    assert [(r["algorithm"], r["step"]) for r in table["rows"]] == [("pd", 0), ("sac", 100), ("sac", 200)]
    pd_row, _, last = table["rows"]
    assert pd_row["performance"]["mean"] == pytest.approx(0.0405) and pd_row["energy"]["mean"] == 10.0
    assert last["energy"]["mean"] == pytest.approx(6.0) and last["ee_index"]["mean"] == pytest.approx(202.0)


def test_the_gait_table_shows_what_varies_between_configurations(report):
    (gait,) = _study(report, "gait")
    assert [c["key"] for c in gait["columns"]] == [
        "agent",
        "param:gait",
        "algorithm",
        "performance",
        "energy_index",
        "performance_energy",
        "gait_phase",
    ]
    assert [(r["param:gait"], r["gait_phase"]["mean"]) for r in gait["rows"]] == [
        ("gallop", 0.9),
        ("trot", -0.8),
    ]


def _rendered(report, name):
    buffer = io.StringIO()
    create_plugin_manager().reporters.get(name).render(report, buffer)
    return buffer.getvalue()


def test_every_format_shows_the_same_study_numbers(report):
    markdown, rich = _rendered(report, "md"), _rendered(report, "rich")
    for text in (markdown, rich):
        assert "arm2d: SEA and performance along dof" in text
        for dof, name in EXPECTED_REGIONS.items():
            line = next(line for line in text.splitlines() if f" {dof} " in line and name in line)
            assert f"{SWEEP[dof][0]:.3g} ± 0.141" in line, line
        assert "Arm3D-line: pd vs training, per checkpoint (Table 2.1)" in " ".join(text.split())
    html = _rendered(report, "html")
    assert "arm2d: SEA and performance along dof" in html
    for dof, name in EXPECTED_REGIONS.items():
        assert f"<td>{dof}</td><td>sac</td><td>{SWEEP[dof][0]:.3g} ± 0.141</td>" in html, dof
        assert f"<td>{name}</td>" in html
    rows = list(csv.DictReader(io.StringIO(_rendered(report, "csv-studies"))))
    seas = {
        json.loads(r["keys"])["value"]: float(r["mean"])
        for r in rows
        if r["study"] == "sweep" and r["metric"] == "sea"
    }
    assert seas == pytest.approx({d: sea for d, (sea, _) in SWEEP.items()})
    assert json.loads(_rendered(report, "json"))["studies"] == json.loads(json.dumps(report["studies"]))


def test_a_numeric_sweep_carries_the_spearman_trend_of_sea_and_performance(report):
    from scipy import stats

    (sweep,) = _study(report, "sweep")
    dof = [d for d in SWEEP for _ in (0, 1)]
    sea = [SWEEP[d][0] + delta for d in SWEEP for delta in (-0.1, 0.1)]
    rms = [SWEEP[d][1] + delta / 100 for d in SWEEP for delta in (-0.1, 0.1)]
    trends = {t["metric"]: t for t in sweep["trends"]}
    assert {t["algorithm"] for t in sweep["trends"]} == {"sac"}
    assert (
        trends["sea"]["rho"] == pytest.approx(stats.spearmanr(dof, sea).statistic) and trends["sea"]["n"] == 8
    )
    assert trends["sea"]["rho"] > 0.97  # monotone in dof; below 1 only by the ties between seeds
    # exact over the 8! / (2!)^4 = 2,520 arrangements of 4 levels × 2 seeds; this one is the most extreme
    assert trends["sea"]["method"] == "exact"
    assert trends["sea"]["p"] == pytest.approx(2 / 2520) == trends["sea"]["p_min"]
    assert stats.spearmanr(dof, sea).pvalue < trends["sea"]["p_min"] / 20  # the t-approximation's p
    assert trends["performance"]["rho"] == pytest.approx(stats.spearmanr(dof, rms).statistic)


def test_a_trend_needs_three_points_two_values_and_a_varying_metric():
    from synbench.analysis.studies import spearman_trend

    assert spearman_trend([1, 2], [1.0, 2.0]) is None
    assert spearman_trend([1, 1, 1], [1.0, 2.0, 3.0]) is None
    assert spearman_trend([1, 2, 3], [2.0, 2.0, 2.0]) is None
    assert spearman_trend([1, 2, 3, 4], [1.0, None, 3.0, float("nan")]) is None  # two finite pairs
    assert spearman_trend([1, 2, 3], [3.0, 2.0, 1.0])["rho"] == pytest.approx(-1.0)


def test_markdown_opens_with_contents_summary_and_studies_then_each_configuration(report):
    text = _rendered(report, "md")
    headings = [line for line in text.splitlines() if line.startswith("## ")]
    assert headings[:3] == ["## Contents", "## Summary", "## arm2d: SEA and performance along dof"]
    first_table = headings.index("## arm2d\\[dof=2\\]")  # brackets escaped: no link from a label
    assert all(h.startswith("## ") and "(Table 2.1)" not in h for h in headings[first_table:])
    assert "- [Summary](#summary)" in text
    assert "- [arm2d: SEA and performance along dof](#arm2d-sea-and-performance-along-dof)" in text
    assert "[arm2d\\[dof=2\\]](#arm2ddof2)" in text and "[FC-gallop](#fc-gallop)" in text
    summary = text.split("## Summary\n", 1)[1].split("\n## ", 1)[0]
    assert (
        "sac: SEA rises along dof (Spearman ρ = 0.98, exact p = 7.9e-04 (adjusted 0.0024; smallest possible "
        "7.9e-04), n = 8 cells)." in summary
    )
    assert "after Holm's adjustment across the report's 3 main tests (comparisons and trends)" in summary
    assert (
        "Arm3D-line, RMS error: sac better, 0.0205 ± 7.07e-04 m vs 0.0405 ± 7.07e-04 m (pd); p = " in summary
    )
    assert "comparisons between algorithms have p &lt; 0.05" in summary  # Markdown-escaped


def test_html_has_the_same_order_and_a_contents_entry_per_section(report):
    import re

    html = _rendered(report, "html")
    ids = re.findall(r'<section id="([a-z0-9-]+)"', html)
    studies = [i for i in ids if i.startswith("study-")]
    configs = [i for i in ids if i.startswith("config-")]
    assert ids[0] == "summary" and ids[-1] == "notes" and len(configs) == len(report["tables"])
    assert ids == ["summary", *studies, *(["across"] if "across" in ids else []), *configs, "notes"]
    assert sorted(re.findall(r'<a href="#([a-z0-9-]+)">', html)) == sorted(ids)
    summary = html.split('<section id="summary">', 1)[1].split("</section>", 1)[0]
    assert "sac: SEA rises along dof" in summary
