"""``synbench plot DIR --out DIR``: write the report's figures as PNG and SVG files (for papers).

The figures come from a reporter that offers them (``figures(report, store_root=...)``, by default the
``html`` reporter of the synbench_reports plugin), so the core stays free of plotting code. File names
are slugs of the figures' keys (``[A-Za-z0-9_.-]`` only) and every file is written inside ``--out``.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import typer

from synbench.cli.help_text import Command

_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")


def safe_name(key: str, taken: set[str]) -> str:
    """A file stem made of ``[A-Za-z0-9_.-]`` only, not starting with a dot, unique within ``taken``."""
    stem = _UNSAFE.sub("_", str(key)).strip("._-")[:100] or "figure"
    name, n = stem, 2
    while name in taken:
        name, n = f"{stem}_{n}", n + 1
    taken.add(name)
    return name


def write_figures(results: Path, out: Path, reporter_name: str = "html", test: str = "welch") -> list[Path]:
    """Write every figure of the store at ``results`` as ``out/<name>.png`` and ``.svg``; return the paths."""
    from synbench.cli.report import accepts_store_root
    from synbench.errors import SynbenchError
    from synbench.leaderboard import build_report
    from synbench.plugins import load_plugins
    from synbench.store import Store
    from synbench.store.files import check_output_dir

    check_output_dir(out, "--out")  # a file, under a file, read-only: refused before the store is read
    reporter: Any = load_plugins().reporters.get(reporter_name)
    figures = getattr(reporter, "figures", None)
    if figures is None:
        raise SynbenchError(f"--reporter: reporter '{reporter_name}' draws no figures (it has no figures())")
    store = Store.open(results)
    try:
        report = build_report(store, test=test)
    finally:
        store.close()
    items = figures(report, store_root=results) if accepts_store_root(figures) else figures(report)
    root = out.resolve()
    root.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    taken: set[str] = set()
    for item in items:
        stem = safe_name(item.key, taken)
        for suffix in ("png", "svg"):
            path = (root / f"{stem}.{suffix}").resolve()
            if path.parent != root:  # cannot happen with a safe name; never write outside --out
                raise SynbenchError(f"refusing to write {path}: outside {root}")
            item.figure.savefig(path, format=suffix, dpi=150)
            written.append(path)
    return written


def plot(
    results: Path = typer.Argument(..., help="Results directory written by `synbench run`."),
    out: Path = typer.Option(..., "--out", "-o", help="Directory to write the PNG and SVG files into."),
    reporter: str = typer.Option("html", "--reporter", help="Reporter whose figures to write."),
    test: str = typer.Option("welch", "--test", help="Two-sample test for the p-values shown."),
) -> None:
    """Write the figures of RESULTS as PNG and SVG files into --out (from the store alone)."""
    from synbench.errors import SynbenchError
    from synbench.metrics.stats import TESTS

    if test not in TESTS:
        raise SynbenchError(f"--test: unknown test '{test}'; valid tests: {', '.join(TESTS)}")
    written = write_figures(results, out, reporter, test)
    for path in written:
        typer.echo(f"wrote {path}")
    if not written:
        typer.echo("no figure applies to this run; nothing written")


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("plot", cls=Command)(plot)
