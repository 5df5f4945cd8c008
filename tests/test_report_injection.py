"""Untrusted strings in every reporter: rich markup, terminal escapes, HTML in Markdown, CSV formulas."""

from __future__ import annotations

import csv
import io
import json

import pytest
from test_studies import _cell, _record

from synbench.leaderboard import build_report
from synbench.plugins import create_plugin_manager
from synbench.store import Store, StoreWriter

pytestmark = pytest.mark.xdist_group("report_injection")  # one worker builds the module's fixtures once

OSC_LINK = "\x1b]8;;http://evil.example\x07click\x1b]8;;\x07"
LABELS = {
    "markup": "probe[/oops] [link=http://evil.example]x[/link]",
    "ansi": f"red\x1b[31m{OSC_LINK}\x07\r",
    "html": "<img src=x onerror=alert(1)>",
    "formula": '=HYPERLINK("http://evil.example")',
    "link": "[click](http://evil.example) ![x](http://evil.example/x.png)",
    "unescape": "\\[click\\](http://evil.example)",  # a backslash must not undo the escape
}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("injection")
    table = create_plugin_manager(load_entrypoints=False).metric_table().as_dict()
    cells = [
        _cell(f"c{i}-{algo}", "fake", label, {"joints": 2}, algo, 0, "distance", [100])
        for i, label in enumerate(LABELS.values())
        for algo in ("a", "@cmd")
    ]
    suite = {
        "suite": {"name": "probe[/oops]\x1b[2J", "description": "<script>alert(1)</script>"},
        "profile": "[bold]p",
        "seeds": 1,
        "agents": [],
        "training": {},
        "evaluation": {},
    }
    store = StoreWriter.open(root)
    store.start_run(suite, {}, cells, table)
    for cell in cells:
        store.begin_cell(cell["id"])
        store.add_checkpoint(cell["id"], _record(100, performance=1.0, sa=2.0))
        store.finish_cell(cell["id"], {"performance": 1.0, "fsa": 2.0}, 1.0, 1.0)
    store.close()
    opened = Store.open(root)
    try:
        return build_report(opened)
    finally:
        opened.close()


def _render(report, name: str) -> str:
    buffer = io.StringIO()
    create_plugin_manager().reporters.get(name).render(report, buffer)
    return buffer.getvalue()


@pytest.mark.parametrize("name", ["rich", "md", "csv", "csv-studies", "json"])
def test_no_terminal_control_character_reaches_any_output(report, name):
    text = _render(report, name)
    if name == "json":
        text = json.dumps(json.loads(text), ensure_ascii=True)  # JSON escapes them; the parse must succeed
    assert "\x1b" not in text and "\x07" not in text and "\r" not in text


def test_rich_shows_markup_as_text_and_never_a_live_link(report):
    text = _render(report, "rich")  # a MarkupError here would be the bug
    assert "probe[/oops]" in text and "[link=http://evil.example]x[/link]" in text
    assert "[bold]p" in text


def test_markdown_carries_no_raw_html(report):
    text = _render(report, "md")
    assert "<img" not in text and "&lt;img src=x onerror=alert(1)&gt;" in text


def test_markdown_renders_no_link_or_image_but_its_own_contents_links(report):
    from markdown_it import MarkdownIt  # CommonMark, as rich itself parses Markdown

    tokens = MarkdownIt("commonmark").enable("table").parse(_render(report, "md"))
    inline = [child for t in tokens if t.children for child in t.children]
    assert [t for t in inline if t.type == "image"] == []
    hrefs = [t.attrs["href"] for t in inline if t.type == "link_open"]
    assert hrefs and all(h.startswith("#") and h[1:].replace("-", "").isalnum() for h in hrefs), hrefs


def test_csv_cells_never_start_a_formula(report):
    rows = list(csv.DictReader(io.StringIO(_render(report, "csv"))))
    labels = {r["agent_label"] for r in rows}
    assert "'" + LABELS["formula"] in labels
    assert {r["algorithm"] for r in rows} == {"a", "'@cmd"}
    for row in rows:
        for key in ("cell", "agent", "agent_label", "agent_params", "algorithm", "status"):
            assert not row[key].startswith(("=", "+", "-", "@")), (key, row[key])
