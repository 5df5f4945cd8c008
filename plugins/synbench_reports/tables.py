"""Turning a JSON report's tables into rows of strings (shared by the rich and Markdown reporters)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from synbench_reports.validity_views import fails, mark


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
    """Column heading: the metric's label for the task, its unit, an arrow for the better way, a mark.

    The mark is a synergy measure's validity (✓ / ✗ / ?, :func:`synbench_reports.validity_views.mark`).

    ``escape`` is applied to the label and the unit (plugin text) but not to the brackets around the
    unit, which a Markdown escape would otherwise show with a backslash.
    """
    arrow = {"higher": "↑", "lower": "↓"}.get(table["directions"].get(column), "")
    label = escape(str(table.get("labels", {}).get(column, column)))
    unit = (table.get("units") or {}).get(column, units.get(column, ""))  # the table's task's unit first
    return f"{label}{f' [{escape(unit)}]' if unit else ''} {arrow}".rstrip() + mark(table, column)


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
    (its mean is at least partly a saturated value, not a measurement), and a column whose synergy metric
    fails its controls under the table's protocol has none.
    """
    means = [(i, r["metrics"][column]["mean"]) for i, r in enumerate(table["rows"])]
    if sum(m is not None for _, m in means) < 2 or table["directions"].get(column) not in ("higher", "lower"):
        return set()
    if fails(table, column):  # a value that fails its synergy controls here is not ranked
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
