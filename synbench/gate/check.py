"""Checking a run against a baseline: per metric, in its direction, under the tolerance rules.

:func:`check` compares the latest run of a store with a baseline (:mod:`synbench.gate.baseline`), metric by
metric, each in its own direction, under the tolerance rules of :mod:`synbench.gate.tolerance`;
:func:`junit_xml` renders its result as JUnit XML. Every unusable input raises
:class:`~synbench.errors.BaselineError` (or :class:`~synbench.errors.StoreError`) with one line.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from synbench.errors import BaselineError, did_you_mean
from synbench.gate.baseline import (
    _finite,
    fingerprint,
    summarise,
)
from synbench.gate.tolerance import (
    DEFAULT_RULE,
    MIN_SEEDS_FOR_TEST,
    Rule,
    check_key,
    lookup,
    parse_rule,
)
from synbench.metrics import stats
from synbench.store import Store

CHECK_SCHEMA = "synbench.check"


CHECK_SCHEMA_VERSION = 1


@dataclass
class Tolerances:
    """The tolerance rules of a check, by source, highest precedence first.

    Attributes:
        command_line: ``--tolerance KEY=RULE`` rules.
        suite: the run's suite ``[check]`` table (its profile's over the suite's).
        declared: run-level metric → the rule its metric declares (recorded in the baseline).
        default: the rule of everything else.
    """

    command_line: dict[str, Rule] = field(default_factory=dict)
    suite: dict[str, Rule] = field(default_factory=dict)
    declared: dict[str, Rule] = field(default_factory=dict)
    default: Rule = field(default_factory=lambda: parse_rule(DEFAULT_RULE))

    def resolve(self, algorithm: str, metric: str) -> tuple[Rule, str]:
        """The rule of ``metric`` of ``algorithm`` and where it comes from."""
        for origin, rules in (("--tolerance", self.command_line), ("suite", self.suite)):
            found = lookup(rules, algorithm, metric)
            if found:
                return found[1], f"{origin} {found[0]}"
        if metric in self.declared:
            return self.declared[metric], "metric default"
        return self.default, "default"

    def fallback(self, metric: str) -> Rule:
        """The ``abs``/``rel`` rule a statistical rule falls back to without enough seeds."""
        declared = self.declared.get(metric)
        if declared is not None and declared.has_threshold and declared.test is None:
            return declared
        return self.default


def _check_keys(rules: Mapping[str, Rule], origin: str, metrics: list[str], algorithms: list[str]) -> None:
    for key in rules:
        algorithm, metric = check_key(key)
        if metric != "*" and metric not in metrics:
            raise BaselineError(
                f"{origin} '{key}': unknown metric '{metric}'.{did_you_mean(metric, metrics)} Metrics of the "
                f"baseline: {', '.join(metrics)}"
            )
        if algorithm is not None and algorithm not in algorithms:
            raise BaselineError(
                f"{origin} '{key}': no algorithm '{algorithm}' in the baseline."
                f"{did_you_mean(algorithm, algorithms)} Algorithms: {', '.join(algorithms)}"
            )


def tolerances_for(
    baseline: Mapping[str, Any],
    command_line: Mapping[str, Rule] | None = None,
    suite_check: Mapping[str, str] | None = None,
) -> Tolerances:
    """Resolve and validate the tolerances of a check against ``baseline``.

    Raises:
        BaselineError: for a key naming a metric or an algorithm the baseline does not have, or a suite
            rule that does not parse.
    """
    metrics = [m["name"] for m in baseline["metrics"]]
    algorithms = sorted({g["algorithm"] for g in baseline["groups"]})
    suite_rules = {}
    for key, text in (suite_check or {}).items():
        try:
            suite_rules[key] = parse_rule(text)
        except ValueError as exc:
            raise BaselineError(f"suite [check] '{key}': {exc}") from None
    _check_keys(command_line or {}, "--tolerance", metrics, algorithms)
    _check_keys(suite_rules, "suite [check]", metrics, algorithms)
    declared = {}
    for m in baseline["metrics"]:
        if m.get("tolerance"):
            try:
                declared[m["name"]] = parse_rule(m["tolerance"])
            except ValueError as exc:
                raise BaselineError(f"baseline: metric '{m['name']}': tolerance: {exc}") from None
    return Tolerances(dict(command_line or {}), suite_rules, declared)


def _verify_run(
    baseline: Mapping[str, Any], run: Mapping[str, Any], cells: list[dict[str, Any]], allow_missing: bool
) -> list[str]:
    """Refuse a run the baseline does not describe; return notes about what is missing (allow_missing)."""
    suite = run["suite"]
    name, profile = suite.get("suite", {}).get("name"), suite.get("profile")
    expected = baseline["suite"]
    if name != expected["name"]:
        raise BaselineError(
            f"the baseline is of suite '{expected['name']}', the results are of suite '{name}'; check "
            f"against a baseline of this suite"
        )
    if profile != expected.get("profile"):
        raise BaselineError(
            f"the baseline is of profile {expected.get('profile')!r}, the results of profile {profile!r}; "
            f"run the suite with the baseline's profile or regenerate the baseline"
        )
    prints = fingerprint(run["cells"], run["metric_table"])
    if prints["metric_table"] != baseline["fingerprint"]["metric_table"]:
        raise BaselineError(
            "the run's metric table differs from the baseline's (metrics added, removed or redefined): "
            "regenerate the baseline with `synbench baseline`"
        )
    ours, theirs = set(run["cells"]), set(baseline["cells"])
    extra = sorted(ours - theirs)
    if extra:
        raise BaselineError(
            f"{len(extra)} of the run's cells are not in the baseline (e.g. {extra[0]}): the suite's agents, "
            f"parameters, algorithms, hyperparameters, seeds, schedule or evaluation changed since it was "
            f"made; regenerate the baseline with `synbench baseline`"
        )
    missing = sorted(theirs - ours)
    notes = []
    if missing and not allow_missing:
        raise BaselineError(
            f"the run lacks {len(missing)} of the baseline's {len(theirs)} cells (e.g. {missing[0]}); run "
            f"the whole suite, or pass --allow-missing to check the cells it has"
        )
    if not missing and prints["numbers"] != baseline["fingerprint"]["numbers"]:
        raise BaselineError(
            "the baseline's numbers hash does not match its cells and metric table (the file was edited); "
            "regenerate it with `synbench baseline`"
        )
    if missing:
        notes.append(
            f"{len(missing)} of the baseline's {len(theirs)} cells are not in this run (--allow-missing)"
        )
    unfinished = [c for c in cells if c["status"] != "done"]
    if unfinished and not allow_missing:
        raise BaselineError(
            f"{len(unfinished)} of the run's {len(cells)} cells are not done (e.g. {unfinished[0]['id']}: "
            f"{unfinished[0]['status']}); finish the run, or pass --allow-missing"
        )
    if unfinished:
        notes.append(f"{len(unfinished)} cells of this run are not done and were left out (--allow-missing)")
    return notes


def _number(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _judge_threshold(rule: Rule, bad: float, base_mean: float) -> str:
    allowed = rule.allowance(base_mean)
    if bad > allowed:
        return "regression"
    if -bad > allowed:
        return "improved"
    return "ok"


def _judge_test(rule: Rule, now: list[float], base: list[float], higher: bool) -> tuple[str, dict[str, Any]]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", stats.SmallSampleWarning)
        warnings.simplefilter("ignore", RuntimeWarning)  # SciPy on a constant sample
        result = stats.compare(np.asarray(now), np.asarray(base), test=rule.test or "welch")
    g = result.hedges_g  # now − base
    bad_g = -g if higher else g
    move = float(np.mean(now) - np.mean(base))
    bad = -move if higher else move
    allowed = rule.allowance(float(np.mean(base)))
    extra = {"p_value": _number(result.p_value), "hedges_g": _number(g)}
    significant = result.p_value < (rule.alpha or 0.05) and abs(g) >= rule.g
    if significant and bad_g > 0 and bad > allowed:
        return "regression", extra
    if significant and bad_g < 0 and -bad > allowed:
        return "improved", extra
    return "ok", extra


def compare_metric(
    rule: Rule, direction: str, base: Sequence[float | None], now: Sequence[float | None], fallback: Rule
) -> dict[str, Any]:
    """Judge one metric of one group: the verdict and how it was reached.

    Verdicts: ``ok`` (within tolerance), ``regression`` (moved in the bad direction beyond it),
    ``improved``, ``changed`` (moved, for a ``neither`` metric or an ``ignore`` rule), ``n/a`` (no value
    on either side), ``lost`` (a value before, none now: a regression unless only reported), ``new``.

    Args:
        rule: the tolerance rule.
        direction: ``"higher"``, ``"lower"`` or ``"neither"``.
        base: the per-seed values of the baseline (``None`` = not applicable).
        now: the run's values of the same seeds.
        fallback: the ``abs``/``rel`` rule a statistical rule uses when a side has fewer than 3 seeds.
    """
    b = [v for v in (_finite(x) for x in base) if v is not None]
    n = [v for v in (_finite(x) for x in now) if v is not None]
    found: dict[str, Any] = {"method": rule.text, "p_value": None, "hedges_g": None, "note": None}
    report_only = rule.ignore or direction == "neither"
    if not b or not n:
        verdict = "n/a" if not b and not n else ("new" if n else "lost")
        if verdict == "lost" and report_only:
            verdict = "changed"
        return {**found, "verdict": verdict, "regression": verdict == "lost"}
    move = float(np.mean(n) - np.mean(b))
    if report_only:
        return {**found, "verdict": "changed" if move else "ok", "regression": False}
    higher = direction == "higher"
    bad = -move if higher else move
    if rule.test is not None and len(b) >= MIN_SEEDS_FOR_TEST and len(n) >= MIN_SEEDS_FOR_TEST:
        verdict, extra = _judge_test(rule, n, b, higher)
        found.update(extra)
    elif rule.test is not None:
        threshold = rule if rule.has_threshold else fallback
        found["method"] = threshold.threshold_text()
        found["note"] = (
            f"{rule.test} needs >= {MIN_SEEDS_FOR_TEST} seeds on both sides (baseline {len(b)}, now "
            f"{len(n)}): used {threshold.threshold_text()} instead"
        )
        verdict = _judge_threshold(threshold, bad, float(np.mean(b)))
    else:
        verdict = _judge_threshold(rule, bad, float(np.mean(b)))
    return {**found, "verdict": verdict, "regression": verdict == "regression"}


def _current_values(store: Store, cells: list[dict[str, Any]]) -> dict[str, dict[str, float | None]]:
    return {c["id"]: store.run_metrics(c["id"]) for c in cells if c["status"] == "done"}


def check(
    baseline: Mapping[str, Any],
    store: Store,
    tolerances: Tolerances | None = None,
    allow_missing: bool = False,
) -> dict[str, Any]:
    """Compare the store's latest run with ``baseline``, every group × run-level metric.

    Seeds are paired by cell: a group is compared on the cells that both the baseline and the run have
    finished (all of them unless ``allow_missing``).

    Returns:
        The check report (schema in docs/ci.md): ``passed``, ``regressions``, ``notes`` and one entry per
        group × metric in ``comparisons``.

    Raises:
        BaselineError: for a run of another suite or profile, whose cells or metric table differ from the
            baseline's, or that lacks cells (without ``allow_missing``).
    """
    tolerances = tolerances or tolerances_for(baseline)
    run = store.latest_run()
    cells = store.cells(run["cells"])
    notes = _verify_run(baseline, run, cells, allow_missing)
    values = _current_values(store, cells)
    labels = {m["name"]: m.get("label", m["name"]) for m in baseline["metrics"]}
    units = {m["name"]: m.get("unit", "") for m in baseline["metrics"]}
    comparisons = []
    for group in baseline["groups"]:
        kept = [i for i, c in enumerate(group["cells"]) if c["id"] in values]
        for name, entry in group["metrics"].items():
            rule, origin = tolerances.resolve(group["algorithm"], name)
            base = [entry["values"][i] for i in kept]
            now = [values[group["cells"][i]["id"]].get(name) for i in kept]
            row = {
                "agent": group["agent"],
                "algorithm": group["algorithm"],
                "metric": name,
                "label": labels.get(name, name),
                "unit": entry.get("unit", units.get(name, "")),
                "direction": entry["direction"],
                "seeds": [group["cells"][i].get("seed") for i in kept],
                "baseline": {**summarise(base), "values": base},
                "now": {**summarise(now), "values": [_finite(v) for v in now]},
                "rule": rule.text,
                "rule_source": origin,
            }
            if not kept:
                row.update(verdict="skipped", regression=False, method=rule.text, p_value=None, hedges_g=None)
                row["note"] = "no finished cell of this group in the run (--allow-missing)"
            else:
                row.update(compare_metric(rule, entry["direction"], base, now, tolerances.fallback(name)))
            b, n = row["baseline"]["mean"], row["now"]["mean"]
            row["delta"] = None if b is None or n is None else n - b
            row["relative"] = None if row["delta"] is None or b == 0 else row["delta"] / abs(b)
            comparisons.append(row)
    skipped = sorted({(r["agent"], r["algorithm"]) for r in comparisons if r["verdict"] == "skipped"})
    if skipped:
        notes.append(f"{len(skipped)} groups have no finished cell in this run and were skipped")
    from synbench.version import VERSION as __version__

    if baseline.get("synbench_version") not in (None, __version__):
        notes.append(
            f"the baseline was made with synbench {baseline['synbench_version']}, this is {__version__}"
        )
    regressions = sum(r["regression"] for r in comparisons)
    return {
        "schema": CHECK_SCHEMA,
        "schema_version": CHECK_SCHEMA_VERSION,
        "suite": dict(baseline["suite"]),
        "results": str(store.root),
        "fingerprint": baseline["fingerprint"]["numbers"],
        "passed": regressions == 0,
        "regressions": regressions,
        "compared": sum(r["verdict"] not in ("skipped", "n/a") for r in comparisons),
        "notes": notes,
        "comparisons": comparisons,
    }


def moved(row: Mapping[str, Any]) -> bool:
    """Whether a comparison is worth showing: any verdict but ``ok``/``n/a``, or a nonzero change."""
    return row["verdict"] not in ("ok", "n/a") or bool(row.get("delta"))


def junit_xml(report: Mapping[str, Any]) -> str:
    """The check report as JUnit XML: one testcase per group × metric, a failure per regression."""
    import xml.etree.ElementTree as ET

    suite_name = f"synbench check {report['suite'].get('name')}"
    rows = report["comparisons"]
    root = ET.Element("testsuites", name=suite_name)
    suite = ET.SubElement(
        root,
        "testsuite",
        name=suite_name,
        tests=str(len(rows)),
        failures=str(sum(r["regression"] for r in rows)),
        errors="0",
        skipped=str(sum(r["verdict"] in ("skipped", "n/a") for r in rows)),
    )
    for row in rows:
        case = ET.SubElement(
            suite,
            "testcase",
            classname=f"{report['suite'].get('name')}.{row['agent']}.{row['algorithm']}",
            name=row["metric"],
        )
        text = (
            f"{row['agent']} / {row['algorithm']} / {row['metric']} ({row['direction']} is better): "
            f"baseline {_fmt(row['baseline']['mean'])}, now {_fmt(row['now']['mean'])}, "
            f"delta {_fmt(row['delta'])}; rule {row['rule']} ({row['rule_source']}); {row['verdict']}"
        )
        if row.get("note"):
            text += f"; {row['note']}"
        if row["regression"]:
            ET.SubElement(
                case, "failure", message=f"regression: {row['metric']}", type="regression"
            ).text = text
        elif row["verdict"] in ("skipped", "n/a"):
            ET.SubElement(case, "skipped", message=row["verdict"])
        else:
            ET.SubElement(case, "system-out").text = text
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _fmt(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.6g}"
