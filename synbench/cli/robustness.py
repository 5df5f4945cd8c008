"""``synbench robustness STORE --out DIR``: re-evaluate a store's kept models under a grid of protocols.

Each protocol of the grid (:data:`synbench.robustness.DEFAULT_GRID`, or the ``--protocol`` names chosen
from it) is one ``synbench evaluate STORE --set evaluation.…`` into ``DIR/<protocol>`` (no retraining; a
protocol the store was itself evaluated with reuses the store). Then every claim of the reports (each
trend along a sweep, each comparison between algorithms on a leaderboard column) is shown with its sign
and adjusted p under each protocol and its verdict, and written to ``DIR/robustness.json``. Re-running
the same command skips the protocols' finished cells.
"""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from synbench.cli.blocks import plain
from synbench.cli.run import _workers_option
from synbench.executors import AUTO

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
    from synbench.errors import SynbenchError
    from synbench.robustness import DEFAULT_GRID, VERDICTS, robustness_table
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
    stores: dict[str, Path] = {}
    seconds: dict[str, float] = {}
    for protocol in chosen:
        if source_protocols and all(protocol.matches(own) for own in source_protocols):
            stores[protocol.name], seconds[protocol.name] = store, 0.0
            console.print(f"[bold]{protocol.name}[/]: the store's own evaluation (reused)", highlight=False)
            continue
        stores[protocol.name] = _evaluate(
            store, out / protocol.name, protocol.sets, workers, executor, console
        )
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
    store: Path, out: Path, sets: tuple[str, ...], workers: str, executor: str, console: Console
) -> Path:
    """``synbench evaluate STORE --set … --out OUT``, in this process; returns OUT."""
    from synbench.cli.run import ProgressLines, _print_line, print_plan
    from synbench.errors import SynbenchError
    from synbench.planning import EvaluateOptions, decide_resources, plan_evaluation
    from synbench.plugins import load_plugins
    from synbench.runner import execute

    plugins = load_plugins()
    plan = plan_evaluation([store], EvaluateOptions(sets=sets, name=out.name, out=out), plugins)
    resources = decide_resources(plan.to_run, plugins, workers)
    print_plan(console, plan, resources)
    if plan.to_run:
        outcomes = execute(
            plan,
            resources=resources,
            executor=executor,
            plugins=plugins,
            on_progress=None if console.quiet else ProgressLines(_print_line),
        )
        failed = [o for o in outcomes if o.status != "done"]
        if failed:
            raise SynbenchError(
                f"{out}: {len(failed)} of {len(outcomes)} cells failed ({failed[0].cell_id}: "
                f"{failed[0].error}); re-run the same command to retry them"
            )
    return out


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


def _table(rows: list[dict], names: list[str]) -> Table:
    table = Table(title="Claims across the evaluation protocols: sign (adjusted p)")
    table.add_column("claim")
    for name in names:
        table.add_column(plain(name))
    table.add_column("verdict")
    for row in rows:
        cells = []
        for name in names:
            cell = row["protocols"].get(name)
            if cell is None or cell["sign"] is None:
                cells.append(plain("n/a"))
            else:
                mark = {1: "+", -1: "−", 0: "0"}[cell["sign"]]
                adjusted = cell["p_adjusted"]
                cells.append(plain(mark if adjusted is None else f"{mark} ({adjusted:.2g})"))
        table.add_row(plain(row["label"]), *cells, plain(row["verdict"]))
    return table


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("robustness")(robustness)
