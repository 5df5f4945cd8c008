"""Regenerate docs/architecture.md's package layout from the modules' own docstrings.

    .venv/bin/python docs/make_architecture.py

One line per module of the core (``synbench/``), its docstring's first sentence. The table between the
markers of docs/architecture.md is checked against this script's output by tests/test_docs.py, so a
module cannot be added, removed or re-described without the page following.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "architecture.md"
START, END = "<!-- layout:start -->", "<!-- layout:end -->"


def module_name(path: Path) -> str:
    """``synbench/store/writing.py`` → ``synbench.store.writing``."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def summary(path: Path) -> str:
    """The first line of the module's docstring, with ``|`` escaped for a Markdown table."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    first = doc.strip().splitlines()[0] if doc.strip() else "(no docstring)"
    first = re.sub(r":[a-z]+:`~?([^`]+)`", lambda m: f"`{m.group(1).rpartition('.')[2]}`", first)
    return first.replace("``", "`").replace("|", "\\|")


def layout_markdown() -> str:
    """The table: one row per core module, in package order."""
    lines = ["| module | what it does |", "|---|---|"]
    for path in sorted((ROOT / "synbench").rglob("*.py"), key=lambda p: module_name(p)):
        lines.append(f"| `{module_name(path)}` | {summary(path)} |")
    return "\n".join(lines)


def write() -> None:
    """Replace the table between the markers of docs/architecture.md."""
    text = PAGE.read_text(encoding="utf-8")
    block = f"{START}\n{layout_markdown()}\n{END}"
    PAGE.write_text(re.sub(re.escape(START) + r".*?" + re.escape(END), lambda _: block, text, flags=re.S))


if __name__ == "__main__":
    write()
