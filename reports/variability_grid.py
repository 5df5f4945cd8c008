"""Re-evaluate kept models under each kind and strength of ``evaluation.variability`` (docs/metrics.md §9.1).

    python reports/variability_grid.py measure OUT.jsonl POLICIES.json [--label LABEL]
    python reports/variability_grid.py table OUT.jsonl [OUT2.jsonl ...]

POLICIES.json lists the checkpoints to measure: ``[{"label", "agent", "params", "store", "cell", "seed",
"steps": [...], "algorithm": "sac"}]``, ``store`` a synbench results directory that kept the cell's
models (``--keep-models all``). Each line of OUT.jsonl is one (checkpoint, setting) evaluation with the
suites' evaluation protocol (10 rollouts × 1000 steps, the agent's window): the flag, SA of the applied
control and of the commanded action, performance, window error and the UCM index ΔV. ``measure`` is
resumable (it skips the lines already in OUT.jsonl). ``table`` prints the Markdown table of §9.1 and
the per-checkpoint SA.

Models are loaded through the algorithm's ``load_policy`` (as ``synbench evaluate`` does: no unpickling).
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.analysis.synergy_analysis import is_degenerate
from synbench.config.suite import Evaluation
from synbench.execution.cells import evaluation_settings
from synbench.execution.collector import RolloutCollector
from synbench.metrics import synergy
from synbench.plugins import create_plugin_manager
from synbench.standard_metrics import performance_per_rollout, ucm_analysis_of_checkpoint

SETTINGS: list[dict[str, Any]] = [
    {"kind": "none"},
    {"kind": "motor_noise", "std": 0.02},
    {"kind": "motor_noise", "std": 0.05},
    {"kind": "motor_noise", "std": 0.1},
    {"kind": "policy_sampling", "scale": 0.5},
    {"kind": "policy_sampling", "scale": 1.0},
    {"kind": "start_spread", "scale": 3.0},
    {"kind": "start_spread", "scale": 10.0},
]
"""The variabilities measured, in table order."""


def _key(policy: dict[str, Any], step: int, setting: dict[str, Any]) -> str:
    return json.dumps([policy["label"], step, setting], sort_keys=True)


def measure_one(plugins: Any, policy: dict[str, Any], step: int, setting: dict[str, Any]) -> dict[str, Any]:
    """Evaluate one kept checkpoint under one variability; the record written to OUT.jsonl."""
    started = time.perf_counter()
    agent = plugins.agents.get(policy["agent"])
    algorithm = plugins.algorithms.get(policy.get("algorithm", "sac"))
    info = agent.info(policy["params"])
    evaluation = Evaluation.model_validate(
        {"rollouts": 10, "steps": 1000, "batched_rollouts": True, "variability": setting}
    )
    settings = evaluation_settings(evaluation, info)
    env = agent.make_env(policy["params"])
    model_file = Path(policy["store"]) / "cells" / policy["cell"] / "models" / f"{step}.zip"
    loaded = algorithm.load_policy(model_file, info, env, {}, num_threads=1)
    collector = RolloutCollector(
        env,
        settings.rollouts,
        settings.steps,
        settings.seed + 1000 * policy["seed"],
        info.dt,
        make_env=lambda: agent.make_env(policy["params"]),
        batched=True,
        variability=settings.variability,
    )
    try:
        batch = collector.collect(loaded)
    finally:
        collector.close()
        env.close()
    context = CheckpointContext(batch, info, settings, step)
    analysis = context.analysis
    start, length = analysis.window
    try:
        commanded = synergy.spatiotemporal_synergy(
            batch.action, start, length, settings.components, settings.variant, settings.rule, settings.align
        ).area
    except ValueError:  # a constant commanded action (a policy saturated at its bounds): SA undefined
        commanded = None
    window_error = None
    if batch.task_error is not None:
        error = np.linalg.norm(batch.task_error[:, start : start + length], axis=-1)
        window_error = float(np.sqrt((error**2).mean(axis=1)).mean())
    ucm = ucm_analysis_of_checkpoint(context)
    return {
        "policy": policy,
        "step": step,
        "setting": setting,
        "window": [start, length],
        "flag_reason": analysis.flag_reason,
        "degenerate": is_degenerate(analysis.flag_reason),
        "sa": analysis.metrics["sa"],
        "sa_commanded": commanded,
        "rollout_spread": analysis.metrics["rollout_spread"],
        "performance": float(performance_per_rollout(batch, info).mean()),
        "window_error": window_error,
        "ucm": None if ucm is None else ucm.delta_v,
        "seconds": time.perf_counter() - started,
    }


def measure(out: Path, policies: list[dict[str, Any]], only: str | None) -> None:
    """Append a record for every (policy, step, setting) not yet in ``out``."""
    import torch

    torch.set_num_threads(1)
    done = set()
    if out.exists():
        done = {
            _key(r["policy"], r["step"], r["setting"]) for r in map(json.loads, out.read_text().splitlines())
        }
    plugins = create_plugin_manager()
    for policy in policies:
        if only and policy["label"] != only:
            continue
        for step in policy["steps"]:
            for setting in SETTINGS:
                if _key(policy, step, setting) in done:
                    continue
                record = measure_one(plugins, policy, step, setting)
                with out.open("a", encoding="utf-8") as handle:
                    handle.write(json.dumps(record) + "\n")
                print(policy["label"], step, setting, f"{record['seconds']:.1f}s", flush=True)


def _name(setting: dict[str, Any]) -> str:
    if setting["kind"] == "none":
        return "none"
    (strength,) = [k for k in ("std", "scale") if k in setting]
    return f"{setting['kind']} {strength} {setting[strength]:g}"


def _series(got: dict[int, dict[str, Any]], steps: list[int], key: str) -> np.ndarray:
    """``key`` of each checkpoint, NaN where undefined, shape (len(steps),)."""
    return np.array([np.nan if got[s][key] is None else got[s][key] for s in steps], dtype=float)


def _num(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.2f}"


def _spread(values: np.ndarray, how: Any) -> str:
    """``how`` of the defined values, with the count left out where some checkpoints have none."""
    defined = values[np.isfinite(values)]
    if len(defined) < 2:
        return "n/a"
    text = f"{how(defined):.2f}"
    return text if len(defined) == len(values) else f"{text} ({len(defined)} of {len(values)})"


def table(rows: list[dict[str, Any]]) -> str:
    """Per agent × setting: degenerate fraction, performance against none, SA across checkpoints."""
    by: dict[tuple[str, str], dict[int, dict[str, Any]]] = defaultdict(dict)
    for r in sorted(rows, key=lambda r: r["step"]):
        by[(r["policy"]["label"], _name(r["setting"]))][r["step"]] = r
    labels = list(dict.fromkeys(r["policy"]["label"] for r in rows))
    names = [_name(s) for s in SETTINGS]
    lines = [
        "| agent | variability | degenerate | performance | vs none | SA range | SA sd | SA range, commanded "
        "| ΔV (last) |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for label in labels:
        none = by.get((label, "none"), {})
        for name in names:
            got = by.get((label, name))
            if not got:
                continue
            steps = sorted(got)
            sa = _series(got, steps, "sa")
            commanded = _series(got, steps, "sa_commanded")
            performance = np.array([got[s]["performance"] for s in steps])
            base = np.array([none[s]["performance"] for s in steps if s in none])
            cost_text = "—"
            if len(base) == len(steps):
                cost_text = f"{100 * (performance.mean() - base.mean()) / abs(base.mean()):+.1f} %"
            last = got[steps[-1]]["ucm"]
            last_text = "n/a" if last is None else f"{last:.2f}"
            lines.append(
                f"| {label} | {name} | {sum(got[s]['degenerate'] for s in steps)}/{len(steps)} | "
                f"{performance.mean():.4g} | {cost_text} | {_spread(sa, np.ptp)} | "
                f"{_spread(sa, lambda v: v.std(ddof=1))} | {_spread(commanded, np.ptp)} | {last_text} |"
            )
    lines += ["", "SA per checkpoint (applied / commanded; * degenerate):", ""]
    for label in labels:
        for name in names:
            got = by.get((label, name))
            if got:
                marks = {s: "*" if got[s]["degenerate"] else "" for s in got}
                cells = [f"{s}:{_num(got[s]['sa'])}{marks[s]}/{_num(got[s]['sa_commanded'])}" for s in got]
                lines.append(f"- {label}, {name}: " + "  ".join(cells))
    return "\n".join(lines)


def main() -> None:
    """The command line (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("measure")
    run.add_argument("out", type=Path)
    run.add_argument("policies", type=Path)
    run.add_argument("--label")
    show = commands.add_parser("table")
    show.add_argument("grids", type=Path, nargs="+")
    args = parser.parse_args()
    if args.command == "measure":
        measure(args.out, json.loads(args.policies.read_text(encoding="utf-8")), args.label)
    else:
        rows = [
            json.loads(line) for grid in args.grids for line in grid.read_text(encoding="utf-8").splitlines()
        ]
        print(table(rows))


if __name__ == "__main__":
    main()
