"""Turning a JSON report's tables into rows of strings (shared by the rich and Markdown reporters)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from synbench import NO_VARIABILITY, Variability


def fmt(value: float | None, digits: int = 3) -> str:
    """A number with ``digits`` significant digits, or ``n/a``."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    if value != 0 and (abs(value) >= 1e5 or abs(value) < 1e-3):
        return f"{value:.{digits - 1}e}"
    return f"{value:.{digits}g}"


def mean_sd(summary: Mapping[str, Any]) -> str:
    """``mean ± sd`` (or ``mean`` for one seed, ``n/a`` without values)."""
    if summary["mean"] is None:
        return "n/a"
    if summary["sd"] is None:
        return fmt(summary["mean"])
    return f"{fmt(summary['mean'])} ± {fmt(summary['sd'])}"


def _as_is(text: str) -> str:
    return text


def column_title(
    table: Mapping[str, Any],
    column: str,
    units: Mapping[str, str],
    escape: Callable[[str], str] = _as_is,
) -> str:
    """Column heading: the metric's label for the table's task, its unit and an arrow for the better way.

    ``escape`` is applied to the label and the unit (plugin text) but not to the brackets around the
    unit, which a Markdown escape would otherwise show with a backslash.
    """
    arrow = {"higher": "↑", "lower": "↓"}.get(table["directions"].get(column), "")
    label = escape(str(table.get("labels", {}).get(column, column)))
    unit = units.get(column, "")
    return f"{label}{f' [{escape(unit)}]' if unit else ''} {arrow}".rstrip()


def degenerate_count(table: Mapping[str, Any], row: Mapping[str, Any], column: str) -> int:
    """How many of ``row``'s seeds have a degenerate value in ``column`` (report ``tables[].degenerate``)."""
    return int((table.get("degenerate") or {}).get(row["algorithm"], {}).get(column, 0))


def degenerate_mark(table: Mapping[str, Any], row: Mapping[str, Any], column: str) -> str:
    """``""``, or `` †`` (every seed's value degenerate), or `` †k/n`` (k of the row's n seeds)."""
    count = degenerate_count(table, row, column)
    if not count:
        return ""
    return " †" if count >= row["n"] else f" †{count}/{row['n']}"


def degenerate_note(table: Mapping[str, Any]) -> str | None:
    """What † means, for a table with any degenerate value."""
    if not any(table.get("degenerate", {}).values()):
        return None
    return (
        "† degenerate: the value comes only from checkpoints whose rollouts are identical (R²₁ = 1, SA at "
        "its maximum K − 1 whatever the joints do), so it measures determinism, not synergy; †k/n: k of n "
        "seeds. Left out of the best; evaluation.variability makes the rollouts differ (docs/metrics.md)."
    )


def best_rows(table: Mapping[str, Any], column: str) -> set[int]:
    """Indices of the rows with the best mean in ``column``, among rows without a degenerate value there.

    Needs at least two rows with a mean; a row with any degenerate seed in ``column`` is never the best
    (its mean is at least partly a saturated value, not a measurement).
    """
    means = [(i, r["metrics"][column]["mean"]) for i, r in enumerate(table["rows"])]
    if sum(m is not None for _, m in means) < 2 or table["directions"].get(column) not in ("higher", "lower"):
        return set()
    rows = table["rows"]
    means = [(i, m) for i, m in means if m is not None and not degenerate_count(table, rows[i], column)]
    if not means:
        return set()
    pick = max if table["directions"].get(column) == "higher" else min
    best = pick(m for _, m in means)
    return {i for i, m in means if m == best}


ADJUSTED_IN_BRACKETS = "p Holm-adjusted across the report's family of tests in brackets"
"""How every report says what the bracketed p-values are (``p_study``, :func:`adjusted_p`)."""


def adjusted_p(test: Mapping[str, Any]) -> float | None:
    """A comparison's or trend's p-value adjusted across the report's family (``p_study``).

    A report written before families were declared has none; its within-table Holm value stands in.
    """
    return test.get("p_study", test.get("p_holm"))


def comparison_rows(table: Mapping[str, Any]) -> list[list[str]]:
    """One row per algorithm pair: ``a vs b`` then each column's p-value (family-adjusted in brackets)."""
    pairs: dict[tuple[str, str], dict[str, Any]] = {}
    for c in table["comparisons"]:
        pairs.setdefault((c["a"], c["b"]), {})[c["metric"]] = c
    rows = []
    for (a, b), by_metric in pairs.items():
        cells = [f"{a} vs {b}"]
        for column in table["columns"]:
            c = by_metric.get(column)
            if c is None or c["p_value"] is None:
                cells.append("n/a")
            else:
                cells.append(f"{fmt(c['p_value'], 2)} ({fmt(adjusted_p(c), 2)})")
        rows.append(cells)
    return rows


def small_sample_note(table: Mapping[str, Any]) -> str | None:
    """What few seeds mean for the table's tests, or ``None`` when every algorithm has 5 seeds or more.

    An algorithm with one seed has no sd and is tested against no other (a test needs 2 seeds each);
    algorithms with 2 to 4 seeds that were tested get the warning that the tests have little power.
    """
    seeds = {r["algorithm"]: r["n"] for r in table["rows"]}
    ran = [c for c in table["comparisons"] if c["p_value"] is not None]
    tested = {name for c in ran for name in (c["a"], c["b"])}
    notes = []
    single = [name for name, n in seeds.items() if n == 1]
    if single:
        notes.append(
            f"1 seed for {', '.join(single)}: no sd and no test against the other algorithms "
            "(a test needs at least 2 seeds per algorithm)"
        )
    few = [name for name, n in seeds.items() if 1 < n < 5 and name in tested]
    if few:
        kinds = "/".join(dict.fromkeys(str(c["test"]) for c in ran if c.get("test")))
        notes.append(
            f"n < 5 seeds for {', '.join(few)}: {kinds or 'the'} tests have little power; "
            "read p-values with care"
        )
    return "; ".join(notes) + "." if notes else None


def study_headers(study: Mapping[str, Any], escape: Callable[[str], str] = _as_is) -> list[str]:
    """Column headings of a study view: label and unit (``escape`` applied to each, see column_title)."""
    return [
        escape(str(c["label"])) + (f" [{escape(str(c['unit']))}]" if c.get("unit") else "")
        for c in study["columns"]
    ]


def study_rows(study: Mapping[str, Any]) -> list[list[str]]:
    """A study view's rows as strings: ``mean ± sd`` for summaries, the value itself otherwise."""
    rows = []
    for row in study["rows"]:
        cells = []
        for column in study["columns"]:
            value = row.get(column["key"])
            if column.get("summary"):
                cells.append(mean_sd(value) if value else "n/a")
            else:
                cells.append("n/a" if value is None else str(value))
        rows.append(cells)
    return rows


# -------------------------------------------------------------------------------------- the summary
SIGNIFICANCE = 0.05
"""The level below which the summary lists a comparison (every p-value stays in its table)."""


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


def trend_lines(report: Mapping[str, Any]) -> list[str]:
    """One line per sweep, algorithm and metric: Spearman's ρ of the metric along the swept value."""
    lines = []
    for study in report.get("studies", []):
        for trend in study.get("trends", []):
            way = "rises" if trend["rho"] > 0 else "falls" if trend["rho"] < 0 else "is flat"
            label = _metric_label(report, None, trend["metric"])
            if trend["metric"] == "performance":
                label = next((c["label"] for c in study["columns"] if c["key"] == "performance"), label)
            lines.append(
                f"{study['agent']}, {trend['algorithm']}: {label} {way} along {study['param']} "
                f"(Spearman ρ = {fmt(trend['rho'], 2)}, {_trend_p(trend)}, n = {trend['n']} cells)."
            )
    return lines


def _trend_p(trend: Mapping[str, Any]) -> str:
    """``exact p = … (family-adjusted …; smallest possible …)`` of one trend; a report of old has less."""
    if "method" not in trend:  # a report written before the exact tests: scipy's approximation
        return f"p = {fmt(trend['p'], 2)}"
    word = "exact p" if trend["method"] == "exact" else "permutation p"
    parts = [f"adjusted {fmt(adjusted_p(trend), 2)}"] if adjusted_p(trend) is not None else []
    parts.append(f"smallest possible {fmt(trend['p_min'], 2)}")
    return f"{word} = {fmt(trend['p'], 2)} ({'; '.join(parts)})"


def comparison_lines(report: Mapping[str, Any]) -> list[str]:
    """The leaderboards' comparisons with p < :data:`SIGNIFICANCE`, each in one line, and a count.

    Only the main columns' comparisons; the line names the better algorithm in the column's direction
    (or the higher one where the metric has no direction) and gives both means ± sd.
    """
    lines, total, low, low_holm, floors = [], 0, 0, 0, []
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
            lines.append(
                f"{table['agent']}, {label}: {ahead[0]} {word}, "
                f"{_with_unit(report, c['metric'], mean_sd(ahead[1]))} vs "
                f"{_with_unit(report, c['metric'], mean_sd(behind[1]))} ({behind[0]}); "
                f"p = {fmt(c['p_value'], 2)} (adjusted {fmt(adjusted_p(c), 2)})."
            )
    if total == 0:
        one = all(len(t["rows"]) < 2 for t in report["tables"])
        lines.append(
            "One algorithm per configuration: no comparison between algorithms; the study views compare "
            "the configurations."
            if one
            else "No comparison between algorithms has a p-value (each needs 2 finished seeds a side)."
        )
    else:
        lines.append(
            f"{low} of {total} comparisons between algorithms have p < {SIGNIFICANCE:g} ({low_holm} after "
            f"{_family_words(report)}); every p-value is in its configuration's table."
        )
        if floors and min(floors) >= SIGNIFICANCE:
            lines.append(
                f"With these seeds no exact two-group test can give p below {min(floors):.2g} (2 / C(n_a + "
                "n_b, n_a)): a smaller p rests on the test's normality assumption alone."
            )
    return lines


def _family_words(report: Mapping[str, Any]) -> str:
    """How the report adjusted its main family, e.g. ``Holm's adjustment across the report's 23 tests``."""
    main = (report.get("multiplicity") or {}).get("families", {}).get("main")
    if main is None:
        return "Holm's adjustment within each table"
    return f"Holm's adjustment across the report's {main['size']} main tests (comparisons and trends)"


def summary_lines(report: Mapping[str, Any]) -> list[str]:
    """The report's opening: what ran, the trends along each sweep and the comparisons that stand out.

    What ran includes the run's trial-to-trial variability, unless it is ``none``.
    """
    variability = variability_note(report)
    return [
        run_summary(report),
        *([variability] if variability else []),
        *trend_lines(report),
        *comparison_lines(report),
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


def github_anchor(heading: str, seen: dict[str, int]) -> str:
    """The anchor GitHub gives a Markdown heading whose rendered text is ``heading``.

    github-slugger's rule: lower case; letters, digits, ``-`` and ``_`` kept, other characters dropped;
    spaces to ``-``; ``-1``, ``-2``, … for repeats. ``seen`` counts the anchors given so far.
    """
    import unicodedata

    kept = "".join(
        ch for ch in heading.lower() if ch in " -_" or unicodedata.category(ch)[0] in ("L", "N", "M")
    )
    slug = kept.replace(" ", "-")
    count = seen.get(slug, 0)
    seen[slug] = count + 1
    return slug if count == 0 else f"{slug}-{count}"
