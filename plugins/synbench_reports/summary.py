"""A report's Summary: what ran, then the findings on valid measures, then what is no synergy finding.

Every trend along a sweep and every comparison between algorithms with p < :data:`SIGNIFICANCE` is one
line. A line on a synergy metric that fails its controls under the run's protocol
(:mod:`synbench_reports.validity_views`) is not stated as a finding: it comes after the valid ones,
prefixed "not a synergy finding under this protocol (…)". When the report carries a robustness result
(``report["robustness"]``: ``synbench report --robustness FILE``, or ``robustness.json`` found beside the
store), every claim line ends with its robustness verdict across the grid's protocols.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from synbench import NO_VARIABILITY, Variability
from synbench_reports.tables import adjusted_p, fmt, mean_sd
from synbench_reports.validity_views import failure_words, finding_is_valid, report_status

SIGNIFICANCE = 0.05
"""The level below which the summary lists a comparison (every p-value stays in its table)."""


@dataclass(frozen=True)
class Finding:
    """One claim line of the Summary: its text, the metric it reads, the tables it spans, its claim key."""

    line: str
    metric: str
    labels: tuple[str, ...]
    key: str


def _metric_label(report: Mapping[str, Any], table: Mapping[str, Any] | None, metric: str) -> str:
    if table is not None and metric in table.get("labels", {}):
        return str(table["labels"][metric])
    entry = next((m for m in report.get("metrics", []) if m["name"] == metric), {})
    return str(entry.get("label") or metric)


def _with_unit(report: Mapping[str, Any], metric: str, text: str) -> str:
    unit = report.get("units", {}).get(metric, "")
    return f"{text} {unit}" if unit else text


def run_summary(report: Mapping[str, Any]) -> str:
    """One line: how many cells finished, over how many configurations, algorithms and seeds."""
    cells = report["cells"]
    done = [c for c in cells if c["status"] == "done"]
    algorithms = list(dict.fromkeys(c["algorithm"] for c in cells))
    seeds = sorted({len(r["seeds"]) for t in report["tables"] for r in t["rows"]})
    per = f"{seeds[0]}" if len(seeds) == 1 else f"{seeds[0]}–{seeds[-1]}" if seeds else "0"
    return (
        f"{len(done)} of {len(cells)} cells finished: {len(report['tables'])} configuration(s) × "
        f"{len(algorithms)} algorithm(s) ({', '.join(map(str, algorithms))}), {per} finished seed(s) each."
    )


def trend_findings(report: Mapping[str, Any]) -> list[Finding]:
    """One finding per sweep, algorithm and metric: Spearman's ρ of the metric along the swept value."""
    found = []
    for study in report.get("studies", []):
        labels = tuple(dict.fromkeys(r["agent"] for r in study.get("rows", []) if "agent" in r))
        for trend in study.get("trends", []):
            way = "rises" if trend["rho"] > 0 else "falls" if trend["rho"] < 0 else "is flat"
            label = _metric_label(report, None, trend["metric"])
            if trend["metric"] == "performance":
                label = next((c["label"] for c in study["columns"] if c["key"] == "performance"), label)
            line = (
                f"{study['agent']}, {trend['algorithm']}: {label} {way} along {study['param']} "
                f"(Spearman ρ = {fmt(trend['rho'], 2)}, {_trend_p(trend)}, n = {trend['n']} cells)"
            )
            key = f"trend | {study['title']} | {trend['algorithm']} | {trend['metric']}"
            found.append(Finding(line, trend["metric"], labels, key))
    return found


def trend_lines(report: Mapping[str, Any]) -> list[str]:
    """The trend findings as sentences (without validity or robustness)."""
    return [f"{f.line}." for f in trend_findings(report)]


def _trend_p(trend: Mapping[str, Any]) -> str:
    """``exact p = … (family-adjusted …; smallest possible …)`` of one trend; a report of old has less."""
    if "method" not in trend:  # a report written before the exact tests: scipy's approximation
        return f"p = {fmt(trend['p'], 2)}"
    word = "exact p" if trend["method"] == "exact" else "permutation p"
    parts = [f"adjusted {fmt(adjusted_p(trend), 2)}"] if adjusted_p(trend) is not None else []
    parts.append(f"smallest possible {fmt(trend['p_min'], 2)}")
    return f"{word} = {fmt(trend['p'], 2)} ({'; '.join(parts)})"


def comparison_findings(report: Mapping[str, Any]) -> tuple[list[Finding], list[str]]:
    """The leaderboards' comparisons with p < :data:`SIGNIFICANCE`, one finding each, and the count lines.

    Only the main columns' comparisons; the line names the better algorithm in the column's direction
    (or the higher one where the metric has no direction) and gives both means ± sd.
    """
    found, total, low, low_holm, floors = [], 0, 0, 0, []
    for table in report["tables"]:
        rows = {r["algorithm"]: r for r in table["rows"]}
        for c in table["comparisons"]:
            if c.get("holm_group", "columns") != "columns" or c["p_value"] is None:
                continue
            total += 1
            if c.get("p_min_exact") is not None:
                floors.append(c["p_min_exact"])
            if c["p_value"] >= SIGNIFICANCE:
                continue
            low += 1
            low_holm += adjusted_p(c) is not None and adjusted_p(c) < SIGNIFICANCE
            a, b = rows[c["a"]]["metrics"][c["metric"]], rows[c["b"]]["metrics"][c["metric"]]
            direction = table["directions"].get(c["metric"])
            a_ahead = a["mean"] < b["mean"] if direction == "lower" else a["mean"] > b["mean"]
            ahead, behind = ((c["a"], a), (c["b"], b)) if a_ahead else ((c["b"], b), (c["a"], a))
            word = "better" if direction in ("higher", "lower") else "higher"
            label = _metric_label(report, table, c["metric"])
            line = (
                f"{table['agent']}, {label}: {ahead[0]} {word}, "
                f"{_with_unit(report, c['metric'], mean_sd(ahead[1]))} vs "
                f"{_with_unit(report, c['metric'], mean_sd(behind[1]))} ({behind[0]}); "
                f"p = {fmt(c['p_value'], 2)} (adjusted {fmt(adjusted_p(c), 2)})"
            )
            key = f"comparison | {table['agent']} | {c['metric']} | {c['a']} vs {c['b']}"
            found.append(Finding(line, c["metric"], (table["agent"],), key))
    return found, _count_lines(report, total, low, low_holm, floors)


def _count_lines(report: Mapping[str, Any], total: int, low: int, low_holm: int, floors: list) -> list[str]:
    if total == 0:
        one = all(len(t["rows"]) < 2 for t in report["tables"])
        return [
            "One algorithm per configuration: no comparison between algorithms; the study views compare "
            "the configurations."
            if one
            else "No comparison between algorithms has a p-value (each needs 2 finished seeds a side)."
        ]
    lines = [
        f"{low} of {total} comparisons between algorithms have p < {SIGNIFICANCE:g} ({low_holm} after "
        f"{_family_words(report)}); every p-value is in its configuration's table."
    ]
    if floors and min(floors) >= SIGNIFICANCE:
        lines.append(
            f"With these seeds no exact two-group test can give p below {min(floors):.2g} (2 / C(n_a + "
            "n_b, n_a)): a smaller p rests on the test's normality assumption alone."
        )
    return lines


def comparison_lines(report: Mapping[str, Any]) -> list[str]:
    """The comparison findings as sentences, then the count lines (without validity or robustness)."""
    found, counts = comparison_findings(report)
    return [f"{f.line}." for f in found] + counts


def _family_words(report: Mapping[str, Any]) -> str:
    """How the report adjusted its main family, e.g. ``Holm's adjustment across the report's 23 tests``."""
    main = (report.get("multiplicity") or {}).get("families", {}).get("main")
    if main is None:
        return "Holm's adjustment within each table"
    return f"Holm's adjustment across the report's {main['size']} main tests (comparisons and trends)"


def robustness_words(report: Mapping[str, Any], key: str) -> str:
    """``"; robustness across the 7 protocols: robust in direction"`` for a claim, or ``""``."""
    robustness = report.get("robustness")
    if not robustness:
        return ""
    claim = robustness.get("claims", {}).get(key)
    if claim is None:
        return "; robustness: not in the grid's result"
    return f"; robustness across the {robustness.get('protocol_count', '?')} protocols: {claim['verdict']}"


def validity_headline(report: Mapping[str, Any]) -> str | None:
    """Which synergy measures are valid under the run's protocol(s), and which are not, in one line."""
    names = [m["name"] for m in report.get("metrics", [])]
    judged = {name: report_status(report, name) for name in names}
    passing = [n for n in names if judged[n] == "pass"]
    failing = [n for n in names if judged[n] == "fail"]
    if not passing and not failing:
        return None
    label = {m["name"]: m.get("label") or m["name"] for m in report.get("metrics", [])}
    parts = []
    if passing:
        parts.append(f"✓ {', '.join(label[n] for n in passing)}")
    if failing:
        parts.append(f"✗ {', '.join(label[n] for n in failing)} (not synergy findings here)")
    return (
        "Synergy measures checked on controls at this run's protocol and shape (docs/controls.md): "
        + "; ".join(parts)
        + "."
    )


def summary_lines(report: Mapping[str, Any]) -> list[str]:
    """The report's opening: what ran, which synergy measures are valid, then the findings.

    The findings on valid measures come first, then the comparison counts, then the lines that are not
    synergy findings under the run's protocol. What ran includes the run's trial-to-trial variability,
    unless it is ``none``.
    """
    variability = variability_note(report)
    headline = validity_headline(report)
    comparisons, counts = comparison_findings(report)
    valid, invalid = [], []
    for finding in [*trend_findings(report), *comparisons]:
        sentence = f"{finding.line}{robustness_words(report, finding.key)}."
        if finding_is_valid(report, finding.metric, list(finding.labels)):
            valid.append(sentence)
        else:
            why = failure_words(report, finding.metric, list(finding.labels))
            invalid.append(f"Not a synergy finding under this protocol ({why}): {sentence}")
    return [
        run_summary(report),
        *([variability] if variability else []),
        *([headline] if headline else []),
        *valid,
        *counts,
        *invalid,
    ]


def variability_note(report: Mapping[str, Any]) -> str | None:
    """What made the evaluation rollouts of the report's cells differ (``cells[].variability``), if anything.

    One variability is said once. Several (agent entries that set their own: ``[[agents]] evaluation``, a
    profile's ``agents_evaluation``) are each said with the agents whose cells use it; an agent whose
    cells use more than one is named by its cells' labels. A cell without the key (a report built by hand)
    has the suite's own.
    """
    suite_wide = (report["suite"].get("evaluation") or {}).get("variability") or {"kind": "none"}
    cells = report.get("cells") or []
    groups: dict[Variability, list[Mapping[str, Any]]] = {}
    for cell in cells:
        groups.setdefault(_variability(cell.get("variability") or suite_wide), []).append(cell)
    if len(groups) <= 1:
        (only,) = groups or [_variability(suite_wide)]
        return f"{_VARIABILITY_PREFIX}{only.words()}{_VARIABILITY_SUFFIX}" if only.active else None
    settings_of_agent: dict[str, set[Variability]] = {}
    for setting, members in groups.items():
        for cell in members:
            settings_of_agent.setdefault(cell["agent"], set()).add(setting)
    parts = []
    for setting in sorted(groups, key=lambda v: not v.active):  # the active ones first
        names: list[str] = []
        for cell in groups[setting]:
            name = cell["agent"] if len(settings_of_agent[cell["agent"]]) == 1 else cell["agent_label"]
            if name not in names:
                names.append(name)
        parts.append(f"{setting.words()} for {', '.join(names)}")
    return f"{_VARIABILITY_PREFIX}{'; '.join(parts)}{_VARIABILITY_SUFFIX}"


def _variability(table: Mapping[str, Any]) -> Variability:
    """A stored ``variability`` table as the setting it names (equal settings compare equal)."""
    if table.get("kind", "none") == "none":
        return NO_VARIABILITY
    return Variability(table["kind"], table.get("std"), table.get("scale"))


_VARIABILITY_PREFIX = "trial-to-trial variability: "
_VARIABILITY_SUFFIX = ", seeded per rollout (evaluation only, never training)."
