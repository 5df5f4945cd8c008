"""`synbench baseline` and `synbench check`: the regression gate, its verdicts, its refusals, its JUnit XML.

One real run of the smallest SAC suite is shared by the module (about 8 s); the determinism test runs it once
more, and the gate test runs the project's own gate suite with the peak alignment switched off.
"""

from __future__ import annotations

import json
import re
import shutil
import sqlite3
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from conftest import REPO, invoke_cli, run_cli

from synbench.config.suite import parse_suite
from synbench.errors import BaselineError, SuiteError
from synbench.gate.baseline import declared_tolerances, fingerprint, load_baseline
from synbench.gate.check import compare_metric
from synbench.gate.tolerance import DEFAULT_RULE, lookup, parse_assignment, parse_rule

pytestmark = pytest.mark.xdist_group("check")  # one xdist worker: the module's run trains once
TINY = str(REPO / "tests" / "suites" / "sac_smallest.toml")
GATE_SUITE = REPO / "suites" / "arm_pd.toml"
GATE_BASELINE = REPO / "reports" / "baselines" / "arm-pd-smoke.json"
SYNERGY_SOURCES = {"sa", "spatial_sa", "window_length", "flagged", "rollout_spread"}


# --------------------------------------------------------------------------------------------------
# One real run and its baseline, shared by the module
# --------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("check")
    out = root / "results"
    result = run_cli("run", TINY, "--out", str(out), "--workers", "1", "--quiet")
    assert result.returncode == 0, result.stderr
    baseline = root / "baseline.json"
    made = invoke_cli("baseline", str(out), "--output", str(baseline))
    assert made.returncode == 0, made.stderr
    return {"root": root, "out": out, "baseline": baseline}


def copy_store(source: Path, target: Path) -> Path:
    target.mkdir(parents=True)
    for name in ("synbench.db", "synbench.db-wal", "synbench.db-shm"):
        if (source / name).exists():
            shutil.copy2(source / name, target / name)
    return target


def edit_store(out: Path, *statements: str) -> None:
    with sqlite3.connect(out / "synbench.db") as db:
        for statement in statements:
            db.execute(statement)


def check_json(out: Path, baseline: Path, *extra: str) -> tuple[int, dict]:
    result = invoke_cli("check", str(out), "--baseline", str(baseline), "--format", "json", *extra)
    assert "Traceback" not in result.stderr, result.stderr
    return result.returncode, json.loads(result.stdout) if result.stdout.strip() else {}


WORSE = (  # sea: lower is better; performance of a running task (distance): higher is better
    "UPDATE run_metrics SET value = value + abs(value) + 1 WHERE metric = 'sea'",
    "UPDATE run_metrics SET value = value - abs(value) - 1 WHERE metric = 'performance'",
)
BETTER = (
    "UPDATE run_metrics SET value = value - abs(value) - 1 WHERE metric = 'sea'",
    "UPDATE run_metrics SET value = value + abs(value) + 1 WHERE metric = 'performance'",
)


# --------------------------------------------------------------------------------------------------
# The baseline file
# --------------------------------------------------------------------------------------------------
def test_the_baseline_freezes_values_summaries_units_directions_and_a_fingerprint(tiny):
    data = load_baseline(tiny["baseline"])
    assert data["schema"] == "synbench.baseline" and data["schema_version"] == 1
    assert data["suite"] == {"name": "sac-smallest", "profile": None, "seeds": 1}
    assert data["fingerprint"]["numbers"].startswith("sha256:")
    assert data["provenance"]["python"]
    (group,) = data["groups"]
    assert (group["agent"], group["algorithm"], group["performance_kind"]) == ("HC", "sac", "distance")
    performance = group["metrics"]["performance"]
    assert performance["unit"] == "m" and performance["direction"] == "higher"
    assert group["metrics"]["sea"]["direction"] == "lower"
    assert performance["n"] == 1 and performance["mean"] == performance["values"][0]
    assert {m["name"] for m in data["metrics"]} == set(group["metrics"])


def test_baseline_refuses_an_unfinished_run_unless_allowed(tiny, tmp_path):
    out = copy_store(tiny["out"], tmp_path / "unfinished")
    edit_store(out, "UPDATE cells SET status = 'running'")
    refused = invoke_cli("baseline", str(out), "--output", str(tmp_path / "b.json"))
    assert refused.returncode == 2 and "--allow-unfinished" in refused.stderr
    assert "Traceback" not in refused.stderr
    allowed = invoke_cli("baseline", str(out), "--allow-unfinished")
    assert allowed.returncode == 0, allowed.stderr
    assert json.loads(allowed.stdout)["unfinished"] == json.loads(allowed.stdout)["cells"]


# --------------------------------------------------------------------------------------------------
# Verdicts
# --------------------------------------------------------------------------------------------------
def test_a_run_passes_against_its_own_baseline(tiny, tmp_path):
    junit = tmp_path / "junit.xml"
    result = invoke_cli("check", str(tiny["out"]), "--baseline", str(tiny["baseline"]), "--junit", str(junit))
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 regressions" in result.stdout
    suite = ET.parse(junit).getroot().find("testsuite")
    assert suite is not None and suite.get("failures") == "0"
    metrics = len(load_baseline(tiny["baseline"])["metrics"])
    assert int(suite.get("tests")) == metrics == len(suite.findall("testcase"))


def test_a_worsened_metric_is_a_regression_named_in_every_output(tiny, tmp_path):
    out = copy_store(tiny["out"], tmp_path / "worse")
    edit_store(out, *WORSE)
    junit = tmp_path / "junit.xml"
    result = invoke_cli("check", str(out), "--baseline", str(tiny["baseline"]), "--junit", str(junit))
    assert result.returncode == 1, result.stdout + result.stderr
    assert "sea" in result.stdout and "performance" in result.stdout and "regression" in result.stdout
    code, report = check_json(out, tiny["baseline"])
    assert code == 1 and not report["passed"]
    assert {r["metric"] for r in report["comparisons"] if r["regression"]} == {"sea", "performance"}
    root = ET.parse(junit).getroot()
    failed = [case.get("name") for case in root.iter("testcase") if case.find("failure") is not None]
    assert sorted(failed) == ["performance", "sea"]
    assert root.find("testsuite").get("failures") == "2"


def test_user_strings_are_printed_as_text_not_markup(tiny, tmp_path):
    out = copy_store(tiny["out"], tmp_path / "markup")
    edit_store(out, *WORSE)
    data = json.loads(tiny["baseline"].read_text())
    data["groups"][0]["agent"] = "[bold red]HC[/]"
    baseline = tmp_path / "markup.json"
    baseline.write_text(json.dumps(data))
    result = invoke_cli("check", str(out), "--baseline", str(baseline))
    assert result.returncode == 1, result.stderr
    assert "[bold red]HC[/] / sac / sea" in result.stdout


def test_an_improved_metric_is_not_a_regression(tiny, tmp_path):
    out = copy_store(tiny["out"], tmp_path / "better")
    edit_store(out, *BETTER)
    code, report = check_json(out, tiny["baseline"])
    assert code == 0, report
    verdicts = {r["metric"]: r["verdict"] for r in report["comparisons"]}
    assert verdicts["sea"] == verdicts["performance"] == "improved"


def test_tolerances_from_the_command_line_and_from_the_suite(tiny, tmp_path):
    out = copy_store(tiny["out"], tmp_path / "tolerant")
    edit_store(out, *WORSE)
    code, report = check_json(
        out, tiny["baseline"], "--tolerance", "sea=ignore", "-t", "sac.performance=abs:1e9"
    )
    assert code == 0, report
    rows = {r["metric"]: r for r in report["comparisons"]}
    assert (
        rows["sea"]["verdict"] == "changed"
        and rows["performance"]["rule_source"] == "--tolerance sac.performance"
    )
    # the run's suite [check] table (as `synbench run` recorded it) applies too, below the command line
    with sqlite3.connect(out / "synbench.db") as db:
        (suite_json,) = db.execute("SELECT suite_json FROM runs ORDER BY id DESC LIMIT 1").fetchone()
        suite = {**json.loads(suite_json), "check": {"sea": "abs:1e9", "*": "rel:1e9"}}
        db.execute("UPDATE runs SET suite_json = ?", (json.dumps(suite),))
    code, report = check_json(out, tiny["baseline"])
    assert code == 0, report
    rows = {r["metric"]: r for r in report["comparisons"]}
    assert rows["sea"]["rule_source"] == "suite sea" and rows["performance"]["rule_source"] == "suite *"
    code, report = check_json(out, tiny["baseline"], "--tolerance", "sea=abs:0")
    assert code == 1 and [r["metric"] for r in report["comparisons"] if r["regression"]] == ["sea"]


def test_allow_missing_skips_the_groups_a_partial_run_lacks(tiny, tmp_path):
    baseline = _baseline_with_an_extra_group(tiny, tmp_path)
    code, report = check_json(tiny["out"], baseline, "--allow-missing")
    assert code == 0, report
    skipped = {(r["agent"], r["algorithm"]) for r in report["comparisons"] if r["verdict"] == "skipped"}
    assert skipped == {("HC", "td3")}
    assert any("not in this run" in note for note in report["notes"])


def _baseline_with_an_extra_group(tiny, tmp_path) -> Path:
    data = json.loads(tiny["baseline"].read_text())
    extra = json.loads(json.dumps(data["groups"][0]))
    extra["algorithm"] = "td3"
    extra["cells"] = [{"id": "HC-td3-s0-0000000000", "seed": 0, "status": "done"}]
    data["groups"].append(extra)
    data["cells"] = sorted([*data["cells"], "HC-td3-s0-0000000000"])
    path = tmp_path / "extra-group.json"
    path.write_text(json.dumps(data))
    return path


# --------------------------------------------------------------------------------------------------
# Unusable input: exit 2, one line, no traceback
# --------------------------------------------------------------------------------------------------
def _edited(tiny, tmp_path, edit) -> Path:
    data = json.loads(tiny["baseline"].read_text())
    edit(data)
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(data))
    return path


def _text(tmp_path, text) -> Path:
    path = tmp_path / "baseline.json"
    path.write_text(text)
    return path


UNUSABLE = {
    "truncated baseline": (lambda t, p: _text(p, t["baseline"].read_text()[:200]), [], "not valid JSON"),
    "empty file": (lambda t, p: _text(p, ""), [], "not valid JSON"),
    "not JSON": (lambda t, p: _text(p, "hello: world\n"), [], "not valid JSON"),
    "JSON, not an object": (lambda t, p: _text(p, "[1, 2]"), [], "not a synbench baseline"),
    "wrong schema": (lambda t, p: _edited(t, p, lambda d: d.update(schema="synbench.report")), [], "schema"),
    "future schema_version": (
        lambda t, p: _edited(t, p, lambda d: d.update(schema_version=2)),
        [],
        "newer synbench",
    ),
    "malformed groups": (lambda t, p: _edited(t, p, lambda d: d.update(groups={})), [], "malformed"),
    "baseline of another suite": (
        lambda t, p: _edited(t, p, lambda d: d["suite"].update(name="locomotion")),
        [],
        "suite 'locomotion'",
    ),
    "baseline of another profile": (
        lambda t, p: _edited(t, p, lambda d: d["suite"].update(profile="smoke")),
        [],
        "profile",
    ),
    "numbers hash differs": (
        lambda t, p: _edited(t, p, lambda d: d["fingerprint"].update(numbers="sha256:0")),
        [],
        "numbers hash",
    ),
    "cells of another configuration": (
        lambda t, p: _edited(t, p, lambda d: d.update(cells=["HC-sac-s0-ffffffffff"])),
        [],
        "not in the baseline",
    ),
    "missing group": (_baseline_with_an_extra_group, [], "--allow-missing"),
    "baseline is a directory": (lambda t, p: p, [], "is a directory"),
    "missing baseline file": (lambda t, p: p / "nope.json", [], "no such baseline file"),
    "missing results directory": (lambda t, p: t["baseline"], ["RESULTS=missing"], "not a synbench results"),
    "results directory without a store": (
        lambda t, p: t["baseline"],
        ["RESULTS=empty"],
        "not a synbench results",
    ),
    "unfinished run": (lambda t, p: t["baseline"], ["RESULTS=unfinished"], "not done"),
    "bad --tolerance rule": (
        lambda t, p: t["baseline"],
        ["--tolerance", "sea=rel:abc"],
        "'abc' is not a number",
    ),
    "--tolerance without a rule": (lambda t, p: t["baseline"], ["--tolerance", "sea"], "KEY=RULE"),
    "unknown metric in --tolerance": (
        lambda t, p: t["baseline"],
        ["--tolerance", "seaa=rel:0.1"],
        "unknown metric 'seaa'. Did you mean 'sea'?",
    ),
    "unknown algorithm in --tolerance": (
        lambda t, p: t["baseline"],
        ["--tolerance", "td3.sea=rel:0.1"],
        "no algorithm 'td3'",
    ),
    "unknown --format": (lambda t, p: t["baseline"], ["--format", "xml"], "unknown format"),
}


IN_A_FRESH_PROCESS = ("truncated baseline", "unfinished run", "unknown --format")
"""Cases also run through ``python -m synbench`` (every case runs in-process): a fresh interpreter's
real exit status and stderr."""


def _unusable(case, tiny, tmp_path) -> list[str]:
    """The argv of ``synbench check`` for one case of :data:`UNUSABLE` (its files made under tmp_path)."""
    make_baseline, extra, _ = UNUSABLE[case]
    extra = list(extra)
    baseline = make_baseline(tiny, tmp_path)
    results = tiny["out"]
    if extra and extra[0].startswith("RESULTS="):
        kind = extra.pop(0).removeprefix("RESULTS=")
        results = tmp_path / kind
        if kind == "empty":
            results.mkdir()
        elif kind == "unfinished":
            copy_store(tiny["out"], results)
            edit_store(results, "UPDATE cells SET status = 'pending'")
    return ["check", str(results), "--baseline", str(baseline), *extra]


def _assert_one_line(case, code, out, err) -> None:
    assert code == 2, (case, out, err)
    assert "Traceback" not in out + err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    assert UNUSABLE[case][2] in lines[0], (UNUSABLE[case][2], lines[0])


@pytest.mark.parametrize("case", list(UNUSABLE))
def test_unusable_input_exits_2_with_one_line(case, tiny, tmp_path, capsys):
    from synbench.cli import main

    argv = _unusable(case, tiny, tmp_path)
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    captured = capsys.readouterr()
    _assert_one_line(case, exit_info.value.code, captured.out, captured.err)


@pytest.mark.parametrize("case", IN_A_FRESH_PROCESS)
def test_unusable_input_exits_2_with_one_line_in_a_fresh_process(case, tiny, tmp_path):
    result = run_cli(*_unusable(case, tiny, tmp_path))
    _assert_one_line(case, result.returncode, result.stdout, result.stderr)


# --------------------------------------------------------------------------------------------------
# Rules, pure
# --------------------------------------------------------------------------------------------------
def test_rules_parse_and_refuse_with_a_reason():
    rule = parse_rule("rel:0.1,abs:0.05")
    assert rule.allowance(2.0) == pytest.approx(0.2) and rule.allowance(0.1) == pytest.approx(0.05)
    assert parse_rule("welch:0.05").test == "welch" and parse_rule("mannwhitney:0.01,g:1.2").g == 1.2
    assert parse_assignment("sac.sea=abs:0.1")[0] == "sac.sea"
    rules = {"sea": parse_rule("abs:1"), "sac.*": parse_rule("abs:2"), "*": parse_rule("abs:3")}
    assert lookup(rules, "sac", "sea")[0] == "sea" and lookup(rules, "sac", "fsa")[0] == "sac.*"
    assert lookup(rules, "pd", "fsa")[0] == "*"
    for bad, reason in [
        ("rel:x", "not a number"),
        ("abs:-1", ">= 0"),
        ("welch:1", "(0, 1)"),
        ("t:0.05", "unknown part"),
        ("g:1", "needs welch"),
        ("ignore,abs:1", "cannot be combined"),
        ("", "empty"),
    ]:
        with pytest.raises(ValueError, match=reason.replace("(", r"\(").replace(")", r"\)")):
            parse_rule(bad)


def test_directions_statistics_and_the_fallback_to_the_relative_rule():
    default = parse_rule(DEFAULT_RULE)
    rel = parse_rule("rel:0.1")
    assert compare_metric(rel, "higher", [1.0, 1.0], [0.85, 0.85], default)["verdict"] == "regression"
    assert compare_metric(rel, "higher", [1.0, 1.0], [1.2, 1.2], default)["verdict"] == "improved"
    assert compare_metric(rel, "lower", [1.0, 1.0], [0.8, 0.8], default)["verdict"] == "improved"
    assert compare_metric(rel, "lower", [1.0], [1.05], default)["verdict"] == "ok"
    neither = compare_metric(rel, "neither", [1.0], [9.0], default)
    assert neither["verdict"] == "changed" and not neither["regression"]
    assert compare_metric(rel, "higher", [1.0], [None], default)["verdict"] == "lost"
    assert compare_metric(rel, "higher", [None], [1.0], default)["verdict"] == "new"
    welch = parse_rule("welch:0.05")
    base, worse = [1.0, 1.1, 0.9, 1.05, 0.95], [0.5, 0.6, 0.4, 0.55, 0.45]
    tested = compare_metric(welch, "higher", base, worse, default)
    assert tested["verdict"] == "regression" and tested["p_value"] < 0.05 and tested["hedges_g"] < -0.8
    noisy = compare_metric(welch, "higher", base, [0.9, 1.2, 0.8, 1.0, 1.0], default)
    assert noisy["verdict"] == "ok"  # not significant: no regression however the means moved
    few = compare_metric(welch, "higher", [1.0, 1.0], [0.5, 0.5], default)
    assert (
        few["verdict"] == "regression" and "needs >= 3 seeds" in few["note"] and few["method"] == DEFAULT_RULE
    )


def test_a_suite_check_table_is_validated_with_the_key_path():
    base = {"suite": {"name": "x"}, "agents": [{"name": "halfcheetah"}], "algorithms": {"sac": {}}}
    base["training"] = {"steps": 100}
    suite = parse_suite({**base, "check": {"sea": "rel:0.1", "sac.*": "abs:1"}}, "x.toml")
    assert suite.check == {"sea": "rel:0.1", "sac.*": "abs:1"}
    with pytest.raises(SuiteError, match=r"x.toml: check.sea: 'rel:nope'"):
        parse_suite({**base, "check": {"sea": "rel:nope"}}, "x.toml")
    with pytest.raises(SuiteError, match=r"x.toml: check.a b: tolerance key"):
        parse_suite({**base, "check": {"a b": "rel:0.1"}}, "x.toml")
    with pytest.raises(SuiteError, match=r"check\.sea: Input should be a valid string"):
        parse_suite({**base, "check": {"sea": {"rel": 0.1}}}, "x.toml")
    profiled = {**base, "check": {"sea": "rel:0.1"}, "profiles": {"smoke": {"check": {"fsa": "abs:1"}}}}
    assert parse_suite(profiled, "x.toml", "smoke").check == {"sea": "rel:0.1", "fsa": "abs:1"}
    with pytest.raises(SuiteError, match=r"profiles\.smoke\.check\.fsa"):
        parse_suite({**base, "profiles": {"smoke": {"check": {"fsa": "abs:x"}}}}, "x.toml", "smoke")


def test_a_metric_declares_its_own_default_tolerance():
    class Declaring:
        def __init__(self, rule):
            self.check_tolerance = rule

    class Registry(dict):
        def get(self, name):  # the registry's get
            return self[name]

    rows = [{"name": "fsa", "source": "sa"}, {"name": "sea", "source": "sa"}, {"name": "x", "source": "gone"}]
    assert declared_tolerances(Registry(sa=Declaring({"fsa": "abs:0.2"})), rows) == {"fsa": "abs:0.2"}
    assert declared_tolerances(Registry(sa=Declaring("rel:0.3")), rows) == {
        "fsa": "rel:0.3",
        "sea": "rel:0.3",
    }
    with pytest.raises(BaselineError, match="metric 'sa'"):
        declared_tolerances(Registry(sa=Declaring("rel:nope")), rows)


# --------------------------------------------------------------------------------------------------
# Determinism and the project's own gate
# --------------------------------------------------------------------------------------------------
@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_the_same_suite_and_seed_give_bit_identical_metrics_on_this_machine(tiny, tmp_path):
    again = tmp_path / "again"
    result = run_cli("run", TINY, "--out", str(again), "--workers", "1", "--quiet")
    assert result.returncode == 0, result.stderr
    query = "SELECT cell_id, step, metric, value FROM checkpoint_metrics ORDER BY cell_id, step, metric"
    with sqlite3.connect(tiny["out"] / "synbench.db") as a, sqlite3.connect(again / "synbench.db") as b:
        first, second = a.execute(query).fetchall(), b.execute(query).fetchall()
        runs = [db.execute("SELECT * FROM run_metrics ORDER BY cell_id, metric").fetchall() for db in (a, b)]
    assert len(first) > 10 and any(value is not None for *_, value in first)
    assert first == second  # every checkpoint metric, compared with ==
    assert runs[0] == runs[1]


def _gate_fingerprint() -> dict[str, str]:
    from synbench.plugins import create_plugin_manager
    from synbench.runner import plan_run, selected_metrics

    plugins = create_plugin_manager()
    plan = plan_run(GATE_SUITE, profile="smoke", plugins=plugins)
    table = plugins.metric_table(selected_metrics(plan.suite, plugins)).as_dict()
    return fingerprint([c.id for c in plan.cells], table)


def test_the_committed_gate_baseline_matches_the_gate_suite():
    baseline = load_baseline(GATE_BASELINE)
    assert baseline["suite"]["name"] == "arm-pd" and baseline["suite"]["profile"] == "smoke"
    assert baseline["fingerprint"] == _gate_fingerprint(), (
        "reports/baselines/arm-pd-smoke.json is stale: regenerate it (see docs/ci.md, 'This project's gate')"
    )


SITECUSTOMIZE = """
    # Switch off the peak alignment of the synergy matrices (every process: workers are spawned).
    from synbench.metrics import synergy

    _windowed = synergy._windowed


    def _unaligned(actions, start, length, align):
        return _windowed(actions, start, length, "none")


    synergy._windowed = _unaligned
"""


@pytest.mark.slow  # slow set: the gate suite's two runs, out of the 3-minute default run
def test_switching_off_the_peak_alignment_fails_the_projects_own_gate(tmp_path):
    """The gate's PD cells alone, checked with --allow-missing, already fail (and need no training).

    Each cell's numbers do not depend on which other cells run (ids, seeds and schedule are the same),
    so a regression in these cells is one in the whole gate run of .ci/run: passing here implies that
    the gate fails. (They are where it fails: docs/ci.md, "This project's gate".)
    """
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(textwrap.dedent(SITECUSTOMIZE))
    out = tmp_path / "unaligned"
    run = run_cli(
        "run", str(GATE_SUITE), "--profile", "smoke", "--only", "algo=pd", "--out", str(out), "--quiet",
        pythonpath=site,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    code, report = check_json(out, GATE_BASELINE, "--allow-missing")
    assert code == 1, report
    assert {r["algorithm"] for r in report["comparisons"] if r["verdict"] != "skipped"} == {"pd"}
    sources = {m["name"]: m["source"] for m in load_baseline(GATE_BASELINE)["metrics"]}
    regressed = {r["metric"] for r in report["comparisons"] if r["regression"]}
    assert regressed and {sources[m] for m in regressed} & SYNERGY_SOURCES, regressed


# --------------------------------------------------------------------------------------------------
# The CI recipes
# --------------------------------------------------------------------------------------------------
def _yaml_documents() -> dict[str, object]:
    yaml = pytest.importorskip("yaml")
    found = {
        path.name: yaml.safe_load(path.read_text())
        for path in sorted((REPO / "examples" / "ci").glob("*.yml"))
    }
    text = (REPO / "docs" / "ci.md").read_text(encoding="utf-8")
    for index, block in enumerate(re.findall(r"^```yaml\n(.*?)^```", text, flags=re.S | re.M)):
        found[f"docs/ci.md yaml block {index}"] = yaml.safe_load(block)
    return found


def _commands(document) -> list[str]:
    if isinstance(document, dict):
        return [c for value in document.values() for c in _commands(value)]
    if isinstance(document, list):
        return [c for value in document for c in _commands(value)]
    return [document] if isinstance(document, str) else []


def test_the_ci_recipes_parse_and_run_the_gate():
    documents = _yaml_documents()
    assert {"github-workflow.yml", "gitlab-ci.yml"} <= set(documents) and len(documents) >= 3
    for name, document in documents.items():
        commands = " ".join(_commands(document))
        assert "synbench run" in commands and "--profile smoke" in commands, name
        assert "synbench check" in commands and "--baseline" in commands and "--junit" in commands, name
        assert "synbench report" in commands and "--format html" in commands, name
    github = documents["github-workflow.yml"]
    assert {"push", "pull_request"} <= set(github.get("on", github.get(True, {})))
    (job,) = github["jobs"].values()
    uses = [step.get("uses", "") for step in job["steps"]]
    assert any(u.startswith("actions/cache") for u in uses) and any(
        u.startswith("actions/upload-artifact") for u in uses
    )
    cache = next(s for s in job["steps"] if s.get("uses", "").startswith("actions/cache"))
    assert "restore-keys" not in cache["with"] and "synbench/**" in cache["with"]["key"]
    assert all(s.get("if") == "always()" for s in job["steps"] if "report" in s.get("name", "").lower())
    for path in (job["env"]["SUITE"], job["env"]["BASELINE"]):
        assert (REPO / path).is_file(), path
    gitlab = documents["gitlab-ci.yml"]["synbench-gate"]
    assert (
        gitlab["artifacts"]["when"] == "always"
        and gitlab["artifacts"]["reports"]["junit"] == "check-junit.xml"
    )
