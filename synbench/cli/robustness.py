"""``synbench robustness STORE --out DIR``: re-evaluate a store's kept models under a grid of protocols.

Each protocol of the grid (:data:`synbench.analysis.robustness.DEFAULT_GRID`, or the ``--protocol`` names
chosen from it) is one ``synbench evaluate STORE --set evaluation.…`` into ``DIR/<protocol>`` (no retraining;
a protocol the store was itself evaluated with reuses the store). The protocols are evaluated together:
the protocols of one kept cell run in one worker, which reads each model file once per checkpoint and
collects alike rollouts once (:mod:`synbench.execution.cell_group`), each protocol's store exactly what its
own ``synbench evaluate`` would write. Then every claim of the reports (each trend along a sweep, each
comparison between algorithms on a leaderboard column) is shown with its sign and adjusted p under each
protocol and its verdict, and written to ``DIR/robustness.json``. Re-running the same command skips the
protocols' finished cells.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from synbench.cli.blocks import plain
from synbench.cli.help_text import Command
from synbench.cli.run import _workers_option
from synbench.execution.executors import AUTO

if TYPE_CHECKING:  # pragma: no cover
    from synbench.analysis.robustness import Protocol

ROBUSTNESS_SCHEMA = "synbench.robustness"
ROBUSTNESS_SCHEMA_VERSION = 1


def robustness(
    store: Path = typer.Argument(..., help="A results directory whose models were kept (--keep-models all)."),
    out: Path = typer.Option(..., "--out", help="Directory of the protocols' stores and robustness.json."),
    protocols: list[str] = typer.Option(
        None, "--protocol", help="A protocol of the grid by name (repeatable; default: the whole grid)."
    ),
    workers: str = typer.Option(
        AUTO, "--workers", metavar="N|auto", callback=_workers_option, help="Cells evaluated in parallel."
    ),
    executor: str = typer.Option("local", "--executor", help="Where cells run: local, ray, ..."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress lines and no table."),
) -> None:
    """Re-evaluate STORE's kept models under each evaluation protocol; say which verdicts keep their sign."""
    from synbench.analysis.robustness import DEFAULT_GRID, VERDICTS, robustness_table
    from synbench.errors import SynbenchError
    from synbench.store import atomic_write_text

    by_name = {p.name: p for p in DEFAULT_GRID}
    unknown = [name for name in protocols or () if name not in by_name]
    if unknown:
        raise SynbenchError(
            f"--protocol: unknown protocol {unknown[0]!r}; the grid's protocols: {', '.join(by_name)}"
        )
    chosen = [by_name[name] for name in protocols] if protocols else list(DEFAULT_GRID)
    console = Console(stderr=True, quiet=quiet)
    source_protocols = _cell_protocols(store) if _current_metrics(store) else []
    reused = {
        p.name
        for p in chosen
        if source_protocols and all(p.matches(own) for own in source_protocols)
    }
    for name in dict.fromkeys(p.name for p in chosen if p.name in reused):
        console.print(f"[bold]{name}[/]: the store's own evaluation (reused)", highlight=False)
    pending = [by_name[name] for name in dict.fromkeys(p.name for p in chosen) if name not in reused]
    _evaluate(store, out, pending, workers, executor, console)
    stores: dict[str, Path] = {}
    seconds: dict[str, float] = {}
    for protocol in chosen:
        if protocol.name in reused:
            stores[protocol.name], seconds[protocol.name] = store, 0.0
        else:
            stores[protocol.name] = out / protocol.name
            seconds[protocol.name] = _cell_seconds(stores[protocol.name])
    reports = {name: _report(path) for name, path in stores.items()}
    rows = robustness_table(reports)
    document = {
        "schema": ROBUSTNESS_SCHEMA,
        "schema_version": ROBUSTNESS_SCHEMA_VERSION,
        "source": str(store),
        "protocols": [
            {"name": p.name, "description": p.description, "sets": list(p.sets), "store": str(stores[p.name])}
            for p in chosen
        ],
        "cell_seconds": seconds,  # per protocol, its cells' own evaluation time (0: the store reused)
        "verdicts": VERDICTS,
        "claims": rows,
    }
    atomic_write_text(out / "robustness.json", json.dumps(document, indent=1) + "\n")
    if not quiet:
        Console().print(_table(rows, [p.name for p in chosen]))
    console.print(f"wrote {escape(str(out / 'robustness.json'))}", highlight=False)


def _current_metrics(store: Path) -> bool:
    """Whether the store holds the run-level metrics an evaluation would compute now.

    A store written before a metric was added lacks its values (and its claims); reusing it for its own
    protocol would leave that claim untested there, so such a store is evaluated again like any protocol.
    """
    from synbench.plugins import load_plugins
    from synbench.store import Store

    opened = Store.open(store)
    try:
        run = opened.latest_run()
    finally:
        opened.close()
    stored = {row["name"] for row in run["metric_table"]["run"]}
    table = load_plugins().metric_table(run["suite"].get("metrics") or None).as_dict()  # [] = every metric
    return stored >= {row["name"] for row in table["run"]}


def _cell_protocols(store: Path) -> list[dict]:
    """The variability and alignment each cell of the store's latest run was evaluated with (its own)."""
    from synbench.store import Store

    opened = Store.open(store)
    try:
        cells = opened.cells(opened.latest_run()["cells"])
    finally:
        opened.close()
    return [
        {
            "variability": {k: v for k, v in cell["variability"].items() if v is not None},
            "align": cell["align"],
        }
        for cell in cells
    ]


def _evaluate(
    store: Path, out: Path, protocols: list[Protocol], workers: str, executor: str, console: Console
) -> None:
    """``synbench evaluate STORE --set … --out OUT/<protocol>`` of every protocol, together, in this process.

    Each protocol is planned as its own evaluation (its own store, its cells' own ids and settings; the
    model files loaded once for all the plans), and their cells run at once
    (:func:`synbench.runner.execute_together`): the protocols of one kept cell in one worker, each model
    file read once per checkpoint and alike rollouts collected once, each protocol's numbers its own.
    """
    from synbench.cli.run import ProgressLines, _print_line, print_plan
    from synbench.errors import SynbenchError
    from synbench.planning import EvaluateOptions, decide_resources, plan_evaluation
    from synbench.plugins import load_plugins
    from synbench.runner import execute_together

    plugins = load_plugins()
    checked: dict = {}  # every model file loaded once, for all the protocols' plans
    plans = []
    for protocol in protocols:
        options = EvaluateOptions(sets=protocol.sets, name=protocol.name, out=out / protocol.name)
        plans.append(plan_evaluation([store], options, plugins, checked))
    resources = [decide_resources(plan.to_run, plugins, workers) for plan in plans]
    for plan, chosen in zip(plans, resources, strict=True):
        print_plan(console, plan, chosen)
    running = [(plan, chosen) for plan, chosen in zip(plans, resources, strict=True) if plan.to_run]
    if not running:
        return
    outcomes = execute_together(
        [plan for plan, _ in running],
        [chosen for _, chosen in running],
        workers=workers,
        executor=executor,
        plugins=plugins,
        on_progress=None if console.quiet else ProgressLines(_print_line),
    )
    for (plan, _), found in zip(running, outcomes, strict=True):
        failed = [o for o in found if o.status != "done"]
        if failed:
            raise SynbenchError(
                f"{plan.out}: {len(failed)} of {len(found)} cells failed ({failed[0].cell_id}: "
                f"{failed[0].error}); re-run the same command to retry them"
            )


def _cell_seconds(path: Path) -> float:
    """The training + evaluation seconds the store's cells recorded (the cost of a protocol)."""
    from synbench.store import Store

    opened = Store.open(path)
    try:
        cells = opened.cells(opened.latest_run()["cells"])
    finally:
        opened.close()
    return float(sum((c.get("train_seconds") or 0.0) + (c.get("eval_seconds") or 0.0) for c in cells))


def _report(path: Path) -> dict:
    from synbench.leaderboard import build_report
    from synbench.store import Store

    opened = Store.open(path)
    try:
        return build_report(opened)
    finally:
        opened.close()


SIGNS = {1: "+", -1: "−", 0: "0"}


def _signs(row: dict, names: list[str]) -> str:
    """One character per protocol, in the grid's order: + / − / 0 (a null), · where it is untestable."""
    out = []
    for name in names:
        cell = row["protocols"].get(name)
        out.append("·" if cell is None or cell["sign"] is None else SIGNS[cell["sign"]])
    return "".join(out)


def _invalid(row: dict, names: list[str]) -> str:
    """How many protocols judge the claim's metric no synergy measure (its controls fail there)."""
    judged = [row["protocols"].get(n) for n in names]
    failing = [n for n, c in zip(names, judged, strict=True) if c is not None and c.get("validity") == "fail"]
    if not any(c is not None and c.get("validity") for c in judged):
        return "—"
    return f"✗ {len(failing)}/{len(names)}" if failing else "✓"


def _table(rows: list[dict], names: list[str]) -> Table:
    """The claims across the protocols, readable at 80 columns.

    One sign per protocol in a string whose order the caption gives, the largest adjusted p, the metric's
    validity, the verdict; long claims and verdicts wrap instead of being cut.
    """
    legend = ", ".join(f"{i + 1} {name}" for i, name in enumerate(names))
    table = Table(
        title="Claims across the evaluation protocols",
        caption=plain(
            f"signs per protocol, in order: {legend}; · untestable. valid: the claim's synergy metric "
            "fails its controls under ✗ k of the protocols (docs/controls.md), ✓ under none"
        ),
        caption_justify="left",
    )
    table.add_column("claim", overflow="fold", ratio=3)
    table.add_column("signs", no_wrap=True)
    table.add_column("max adj. p", justify="right", no_wrap=True)
    table.add_column("valid", no_wrap=True)
    table.add_column("verdict", overflow="fold", ratio=2)
    for row in rows:
        union = "—" if row.get("p_union") is None else f"{row['p_union']:.2g}"
        verdict = row["verdict"] + (f" (null under {', '.join(row['nulls'])})" if row.get("nulls") else "")
        table.add_row(
            plain(row["label"]), _signs(row, names), union, _invalid(row, names), plain(verdict)
        )
    return table


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("robustness", cls=Command)(robustness)
