"""Core-hours of every standard suite per profile, from its budgets and bench_throughput.py's measurements.

For each cell of ``suites/*.toml`` with each profile (``synbench.config.suite.load_suite`` +
``synbench.execution.cells.expand_cells``, every algorithm of the suite):

    training   = total env steps / the measured steps/s of (algorithm, agent)
    evaluation = checkpoints × rollouts × rollout steps × the agent's measured seconds per rollout step

summed over cells, in core-hours: a cell runs on one core (one thread, ``--workers auto``). The SBX column
swaps ``sac`` → ``sbx-sac`` and ``td3`` → ``sbx-td3`` (other algorithms unchanged). Approximations: each
agent's rate is measured at its default parameters (a suite's dof/limb/mass variants differ somewhat), the
off-policy random warm-up (``learning_starts``) is counted at the training rate (a slight overestimate),
and a cell's start-up (a spawned worker's imports, a few seconds) is left out; that start-up dominates the
smoke profiles, so their figures are a floor.

    .venv/bin/python benchmarks/cost_model.py [--throughput synbench/planning/throughput.json] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from synbench import SynbenchError
from synbench.config.suite import load_suite
from synbench.execution.cells import expand_cells
from synbench.planning.cost import RATES_FILE, cell_seconds
from synbench.plugins import create_plugin_manager

ROOT = Path(__file__).resolve().parent.parent
PROFILES = ("paper", "quick", "smoke")
SBX = {"sac": "sbx-sac", "td3": "sbx-td3"}


def suite_cost(cells: list[Any], throughput: dict[str, Any], swap: dict[str, str]) -> dict[str, Any] | None:
    """Training and evaluation seconds of ``cells``; ``None`` when an algorithm or agent was not measured.

    The per-cell model is ``synbench.planning.cost.cell_seconds`` (what ``synbench run`` prints), on the
    rates' own machine (speed 1).
    """
    rates = {"throughput": throughput}
    train = evaluation = 0.0
    for cell in cells:
        seconds = cell_seconds(replace(cell, algorithm=swap.get(cell.algorithm, cell.algorithm)), rates)
        if seconds is None:
            return None
        train += seconds[0]
        evaluation += seconds[1]
    return {"train_s": train, "eval_s": evaluation, "core_hours": (train + evaluation) / 3600}


def table(throughput: dict[str, Any]) -> list[dict[str, Any]]:
    plugins = create_plugin_manager()
    rows = []
    for path in sorted((ROOT / "suites").glob("*.toml")):
        for profile in PROFILES:
            suite = load_suite(path, profile)
            try:
                cells = expand_cells(suite, plugins)
            except SynbenchError:  # an optional extra is absent (suites/hands.toml: gymnasium-robotics)
                cells = []
            sb3 = suite_cost(cells, throughput, {})
            applies = any(c.algorithm in SBX for c in cells)
            sbx = suite_cost(cells, throughput, SBX) if applies else None
            rows.append(
                {
                    "suite": path.stem,
                    "profile": profile,
                    "cells": len(cells),
                    "algorithms": sorted({c.algorithm for c in cells}),
                    "env_steps": sum(c.schedule.total_steps for c in cells),
                    "checkpoints": sum(len(c.schedule.checkpoints) for c in cells),
                    "sb3": sb3,
                    "sbx": sbx,
                }
            )
    return rows


def hours(value: float) -> str:
    return f"{value:,.1f}" if value >= 1 else f"{value:.3f}"


def markdown(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| suite | profile | cells | env steps | checkpoints | core-hours (SB3) | of which evaluation | "
        "core-hours (SBX) |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        sb3, sbx = r["sb3"], r["sbx"]
        sbx_text = "n/a" if r["sbx"] is None else hours(sbx["core_hours"])
        sb3_text = "not measured" if sb3 is None else hours(sb3["core_hours"])
        eval_text = "not measured" if sb3 is None else hours(sb3["eval_s"] / 3600)
        lines.append(
            f"| {r['suite']} | {r['profile']} | {r['cells']} | {r['env_steps']:,} | {r['checkpoints']:,} | "
            f"{sb3_text} | {eval_text} | {sbx_text} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--throughput", type=Path, default=RATES_FILE)
    parser.add_argument("--json", action="store_true", help="print JSON instead of a Markdown table")
    args = parser.parse_args()
    measured = json.loads(args.throughput.read_text())
    rows = table(measured["throughput"])
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print(markdown(rows))
        machine = measured["machine"]
        print(
            f"\nfrom {args.throughput.name}: {machine['cores']} cores, load average "
            f"{machine['loadavg_before']} before / {machine['loadavg_after']} after",
            file=sys.stderr,
        )


if __name__ == "__main__":
    main()
