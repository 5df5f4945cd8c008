"""The ``html`` reporter: one self-contained HTML file with the leaderboard tables, the figures and notes.

Figures are embedded as base64 PNG; there is no script, no external stylesheet and no network access, so
the file opens offline. Every string from the report (suite name, description, labels, algorithm names,
metric labels) is HTML-escaped.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Mapping
from html import escape
from pathlib import Path
from typing import Any, TextIO

from synbench_reports.aggregate_views import HEADERS as AGGREGATE_HEADERS
from synbench_reports.aggregate_views import (
    aggregate_rows,
    caption,
    profile_figure,
    report_aggregates,
    sample_efficiency_figure,
)
from synbench_reports.summary import summary_lines
from synbench_reports.synergy_tables import section_blocks
from synbench_reports.tables import (
    ADJUSTED_IN_BRACKETS,
    best_rows,
    column_title,
    comparison_rows,
    degenerate_mark,
    mean_sd,
    study_headers,
    study_rows,
)

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1300px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
tr.p td { color: #666; font-size: 0.9em; }
figure { margin: 1em 0; }
figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { color: #555; font-size: 0.9em; }
.notes { color: #555; }
nav.contents ol { margin: 0.2em 0; }
ul.summary li { margin: 0.2em 0; }
"""


def _png(figure: Any) -> str:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _table_html(report: Mapping[str, Any], table: Mapping[str, Any]) -> list[str]:
    out = ["<table>", "<tr><th>algorithm</th><th>n</th>"]
    out[-1] += "".join(
        f"<th>{escape(column_title(table, c, report['units']))}</th>" for c in table["columns"]
    )
    out[-1] += "</tr>"
    best = {column: best_rows(table, column) for column in table["columns"]}
    for i, row in enumerate(table["rows"]):
        cells = [escape(str(row["algorithm"])), escape(str(row["n"]))]
        for column in table["columns"]:
            value = escape(mean_sd(row["metrics"][column]) + degenerate_mark(table, row, column))
            cells.append(f"<strong>{value}</strong>" if i in best[column] else value)
        out.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    for cells in comparison_rows(table):
        row = [f"p: {cells[0]}", "", *cells[1:]]
        out.append('<tr class="p">' + "".join(f"<td>{escape(c)}</td>" for c in row) + "</tr>")
    out.append("</table>")
    return out


def _synergy_html(report: Mapping[str, Any], label: str) -> list[str]:
    """The configuration's synergy sets (counts, similarity, loadings), or nothing where none is stored."""
    section = next((s for s in report.get("synergies", []) if s["agent"] == label), None)
    if section is None:
        return []
    out = ["<h3>Synergy sets</h3>"]
    for title, headers, rows in section_blocks(section):
        if headers is None:
            out.append(f'<p class="notes">{escape(rows[0][0])}</p>')
            continue
        out.append(f"<h4>{escape(title)}</h4><table><tr>")
        out.extend(f"<th>{escape(h)}</th>" for h in headers)
        out.append("</tr>")
        out.extend("<tr>" + "".join(f"<td>{escape(c)}</td>" for c in cells) + "</tr>" for cells in rows)
        out.append("</table>")
    return out


def _aggregate_html(result: Mapping[str, Any] | None) -> list[str]:
    """The aggregates' table and figures (sample efficiency, profiles), or nothing for one algorithm."""
    if result is None or not any(b["algorithms"] for b in result["aggregates"]):
        return []
    out = [f'<p class="notes">{escape(caption(result))}</p>', "<table><tr>"]
    out.extend(f"<th>{escape(h)}</th>" for h in AGGREGATE_HEADERS)
    out.append("</tr>")
    out.extend(
        "<tr>" + "".join(f"<td>{escape(c)}</td>" for c in row) + "</tr>" for row in aggregate_rows(result)
    )
    out.append("</table>")
    for fig, text in (
        (sample_efficiency_figure(result), "sample efficiency: IQM over training with 95 % bands"),
        (profile_figure(result), "performance profiles with 95 % bands"),
    ):
        if fig is not None:
            out.append(
                f'<figure><img alt="{escape(text)}" src="data:image/png;base64,{_png(fig)}">'
                f"<figcaption>{escape(text)}</figcaption></figure>"
            )
    return out


def _study_table(study: Mapping[str, Any]) -> list[str]:
    out = ["<table><thead><tr>"]
    out.extend(f"<th>{escape(header)}</th>" for header in study_headers(study))
    out.append("</tr></thead><tbody>")
    for cells in study_rows(study):
        out.append("<tr>" + "".join(f"<td>{escape(cell)}</td>" for cell in cells) + "</tr>")
    out.append("</tbody></table>")
    return out


def render_html(report: Mapping[str, Any], store_root: Path | None = None) -> str:
    """The HTML document of ``report`` (figures needing rollouts only when ``store_root`` is given).

    Order: the answer first — a summary (what ran, the trends along each sweep, the comparisons with
    p < 0.05), the study views and the figures across configurations — then a section per
    configuration (its leaderboard, notes and figures), all linked from a table of contents. Section
    ids are numbered (``study-1``, ``config-1``), never made from a user string.
    """
    from synbench_reports.figures import report_figures
    from synbench_reports.reporters import table_notes

    suite = report["suite"]["suite"]
    name = escape(str(suite.get("name", "")))
    test = escape(str(report["test"]))
    profile = escape(str(report["suite"].get("profile") or "-"))
    figures: dict[str | None, list[str]] = {}
    for item in report_figures(report, store_root):
        figures.setdefault(item.section, []).append(
            f'<figure><img alt="{escape(item.caption)}" src="data:image/png;base64,{_png(item.figure)}">'
            f"<figcaption>{escape(item.caption)}</figcaption></figure>"
        )
    studies = list(report.get("studies", []))
    across = figures.pop(None, [])
    aggregated = report_aggregates(report)
    across = _aggregate_html(aggregated) + across
    contents = [("summary", "Summary")]
    contents += [(f"study-{i}", str(study["title"])) for i, study in enumerate(studies, 1)]
    if across:
        contents.append(("across", "Across configurations"))
    configurations = [(f"config-{i}", str(t["agent"])) for i, t in enumerate(report["tables"], 1)]
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{name} — synbench report</title>",
        f"<style>{_STYLE}</style></head><body>",
        f"<h1>{name}</h1>",
    ]
    if suite.get("description"):
        out.append(f'<p class="description">{escape(str(suite["description"]))}</p>')
    if suite.get("thesis"):
        out.append(f"<p>Thesis: {escape(str(suite['thesis']))}</p>")
    out.append(
        f"<p>Profile: {profile}; test: {test} ({ADJUSTED_IN_BRACKETS}). "
        "Values are mean ± sd over seeds; the best mean of each column is bold (never a degenerate value, "
        "marked †).</p>"
    )
    out.append('<nav class="contents"><h2>Contents</h2><ol>')
    out.extend(f'<li><a href="#{key}">{escape(title)}</a></li>' for key, title in contents)
    if configurations:
        out.append("<li>Configurations<ol>")
        out.extend(f'<li><a href="#{key}">{escape(title)}</a></li>' for key, title in configurations)
        out.append("</ol></li>")
    out.append('<li><a href="#notes">Notes</a></li></ol></nav>')
    out.append('<section id="summary"><h2>Summary</h2><ul class="summary">')
    out.extend(f"<li>{escape(line)}</li>" for line in summary_lines(report))
    out.append("</ul></section>")
    for i, study in enumerate(studies, 1):
        out.append(f'<section id="study-{i}"><h2>{escape(study["title"])}</h2>')
        out.extend(_study_table(study))
        out.append("</section>")
    if across:
        out.append('<section id="across"><h2>Across configurations</h2>')
        out.extend(across)
        out.append("</section>")
    for (key, label), table in zip(configurations, report["tables"], strict=True):
        out.append(f'<section id="{key}" class="configuration"><h2>{escape(label)}</h2>')
        out.extend(_table_html(report, table))
        notes = table_notes(report, table)
        if notes:
            out.append('<ul class="notes">' + "".join(f"<li>{escape(n)}</li>" for n in notes) + "</ul>")
        out.extend(figures.pop(label, []))
        out.extend(_synergy_html(report, label))
        out.append("</section>")
    rest = [f for key in list(figures) for f in figures.pop(key)]  # a figure of no table (none today)
    if rest:
        out.append("<section><h2>Other figures</h2>")
        out.extend(rest)
        out.append("</section>")
    out.append('<section id="notes" class="notes"><h2>Notes</h2><ul>')
    out.append(
        "<li>Performance vs SEA regions are split at the medians of the points shown: optimal = high "
        "performance (better than or equal to the median, whichever way is better), low SEA; redundant = "
        "high, high; underperformed = low, high; unfit = low, low.</li>"
    )
    out.append(
        "<li>A configuration run by one algorithm has no bar chart of its run-level values: its "
        "leaderboard table holds them.</li>"
    )
    if store_root is None:
        out.append("<li>Rendered without the store directory: figures from raw rollouts are left out.</li>")
    out.append("<li>Plots that do not apply to this run are left out.</li></ul></section>")
    provenance = report.get("provenance") or {}
    version = escape(
        str(provenance.get("synbench") or (provenance.get("packages") or {}).get("synbench", ""))
    )
    out.append(
        f"<footer><p>synbench {version}; report schema {escape(str(report['schema_version']))}</p></footer>"
    )
    out.append("</body></html>")
    return "\n".join(out) + "\n"


class HtmlReporter:
    """One self-contained HTML file: tables, embedded figures (PNG) and notes; opens offline."""

    name = "html"
    description = "one self-contained HTML file with tables and figures"

    def render(self, report: Mapping[str, Any], stream: TextIO, store_root: Path | None = None) -> None:
        """Write the HTML document; ``store_root`` (optional) enables the figures drawn from rollouts."""
        stream.write(render_html(report, store_root))

    def figures(self, report: Mapping[str, Any], store_root: Path | None = None) -> list[Any]:
        """The report's figures as :class:`synbench_reports.figures.FigureItem` (key, caption, figure)."""
        from synbench_reports.figures import report_figures

        return list(report_figures(report, store_root))
