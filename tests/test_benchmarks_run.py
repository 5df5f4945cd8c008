"""benchmarks/run.py's JSON structure and benchmarks/cost_model.py's table (never timing values)."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


def load(name: str):
    spec = importlib.util.spec_from_file_location(f"_synbench_{name}", BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def run():
    return load("run")


def check_entry(entry: dict) -> None:
    assert set(entry) >= {"ratio", "expected", "met", "details"}
    assert entry["expected"].startswith(">= ")
    if entry["met"] is None:
        assert entry["ratio"] is None and entry["skipped"]
    else:
        assert isinstance(entry["ratio"], float) and isinstance(entry["met"], bool)
        assert entry["met"] == (entry["ratio"] >= float(entry["expected"][3:]))


def test_report_structure_with_stubbed_heavy_entries(run):
    def stub(name, ratio, minimum):
        return lambda sizes: {name: run.entry(ratio, minimum, {"sizes": sizes})}

    def broken(sizes):
        raise RuntimeError("no such thing")

    benchmarks = {
        "r2_curve": run.bench_r2_curve,  # real, at tiny sizes
        "sb3_overhead": stub("sb3_overhead", 1.0, 0.97),
        "workers": stub("workers", 1.0, 1.8),
        "ray": broken,
    }
    sizes = {**run.SIZES["quick"], "r2_curve": {"repeats_synbench": 1, "repeats_sklearn": 1}}
    report = run.build_report(sizes, benchmarks, "test")
    assert set(report) == {"profile", "machine", "results", "seconds", "not_met", "skipped"}
    assert set(report["results"]) == {"r2_curve", "sb3_overhead", "workers", "ray"}
    for entry in report["results"].values():
        check_entry(entry)
    # r2_curve is real: whether its ratio meets its minimum depends on the machine, so only the stubbed
    # entries' verdicts are asserted; check_entry above holds r2_curve's met to its own ratio
    assert report["results"]["workers"]["met"] is False and "workers" in report["not_met"]
    assert report["results"]["sb3_overhead"]["met"] is True and "sb3_overhead" not in report["not_met"]
    assert report["not_met"] == [n for n in ("r2_curve", "workers") if report["results"][n]["met"] is False]
    assert report["skipped"] == ["ray"] and "no such thing" in report["results"]["ray"]["skipped"]
    assert report["results"]["ray"]["expected"] == ">= 0.9"
    machine = report["machine"]
    assert machine["cores"] >= 1 and len(machine["loadavg_before"]) == len(machine["loadavg_after"]) == 3
    assert machine["versions"]["python"] and machine["versions"]["torch"]
    variants = report["results"]["r2_curve"]["details"]["variants"]
    assert set(variants) == {"reference", "vaf"} and all(v["max_abs_diff"] < 1e-6 for v in variants.values())


def test_sbx_missing_is_skipped_with_the_reason(run, monkeypatch):
    monkeypatch.setitem(sys.modules, "bench_sbx", None)  # `import bench_sbx` raises ImportError
    entries = run.bench_sbx(run.SIZES["quick"]["sbx"])
    assert set(entries) == {"sbx_sac", "sbx_td3"}
    for entry in entries.values():
        check_entry(entry)
        assert entry["met"] is None and "bench_sbx.py cannot be imported" in entry["skipped"]


def test_main_prints_only_json_on_stdout(run, capfd, tmp_path):
    output = tmp_path / "artifacts" / "benchmarks.json"
    run.main(["--quick", "--only", "r2_curve", "--output", str(output)])
    out, err = capfd.readouterr()
    report = json.loads(out)  # nothing but the JSON object
    assert report["profile"] == "quick" and set(report["results"]) == {"r2_curve"}
    assert json.loads(output.read_text()) == report
    assert "--- r2_curve" in err


def test_cost_model_table_covers_every_suite_and_profile():
    cost_model = load("cost_model")
    agents = ("halfcheetah", "fullcheetah", "arm2d", "arm3d", "ant")
    throughput = {
        algo: {agent: {"steps_per_s": 100.0} for agent in agents}
        for algo in ("sac", "td3", "ppo", "sb3-ppo", "sbx-sac", "sbx-td3")
    }
    for agent in agents:
        throughput["sac"][agent]["evaluation"] = {"eval_s_per_rollout_step": 1e-4}
    rows = cost_model.table(throughput)
    suites = {p.stem for p in (BENCHMARKS.parent / "suites").glob("*.toml")}
    assert {(r["suite"], r["profile"]) for r in rows} == {(s, p) for s in suites for p in cost_model.PROFILES}
    robotics = importlib.util.find_spec("gymnasium_robotics") is not None
    for row in rows:
        if row["suite"] in ("gymnasium", "hands"):  # the gymnasium agent: no rate measured, no estimate
            if row["suite"] == "hands" and not robotics:  # without the extra its envs do not exist
                assert row["cells"] == 0
                continue
            assert row["cells"] > 0 and row["sb3"] is None and row["sbx"] is None
            continue
        assert row["cells"] > 0 and row["sb3"]["core_hours"] > 0
        assert row["sbx"] is None or row["sbx"]["core_hours"] > 0
        if row["sbx"] is not None:  # the same rate for every algorithm here: the same hours
            assert row["sbx"]["core_hours"] == pytest.approx(row["sb3"]["core_hours"])
    markdown = cost_model.markdown(rows)
    assert markdown.count("\n") == len(rows) + 1
    assert "| gymnasium | smoke |" in markdown and "not measured" in markdown


def test_the_checkpoint_evaluation_benchmark_times_every_part_against_the_same_bare_rollouts(run):
    """At a tiny size: every case's parts, warm and cold, and the bare loop stepping the very same actions."""
    entries = run.bench_checkpoint_eval({"repeats": 1, "rollouts": 2, "steps": 40})
    (entry,) = entries.values()
    check_entry(entry)
    assert entry["expected"] == ">= 0.6667"
    cases = entry["details"]["cases"]
    assert set(cases) == {"arm2d", "arm3d-7dof", "halfcheetah"}
    for case in cases.values():
        assert case["rollouts"] == 2 and case["steps"] == 40
        assert case["bare_action_difference"] == 0.0  # the bare loop makes the collector's very calls
        for kind in ("warm", "cold", "warm_cpu", "cold_cpu"):
            parts = case[kind]
            assert {"rollouts", "storage", "total"} <= set(parts)
            assert {f"metric:{name}" for name in case["metrics"]} <= set(parts)
            assert parts["total"] == pytest.approx(sum(v for k, v in parts.items() if k != "total"), abs=1e-3)
        assert case["messages"] == 2  # the cold checkpoint and one warm one, each written to the store
    assert cases["arm3d-7dof"]["params"]["dof"] == 7
    assert entry["ratio"] == pytest.approx(min(1 / c["ratio_warm_median"] for c in cases.values()), rel=1e-3)
