"""Where a paper-profile cell's wall time goes: training, rollouts, metrics, storage (SAC on HalfCheetah).

The paper cell is the first SAC cell of ``suites/locomotion.toml --profile paper`` (HalfCheetah, seed 0):
3M env steps, 30 checkpoints of 10 × 1000 deterministic rollouts with every metric. This runs that very
cell through synbench's own code path (``synbench.runner.execute``, in this process, 1 torch thread) with
a short schedule: ``--warmup`` random steps (``learning_starts``), a checkpoint, ``--train-steps`` steps
with one gradient step each, a second checkpoint. Each checkpoint is evaluated exactly as the paper cell's
(same rollouts, steps, metrics, rollout file, model file, store row). Timed, by patching the classes for
the duration of the run:

- training: the wall time between the end of the first checkpoint and the start of the second
  (env steps/s after learning_starts);
- rollouts: ``RolloutCollector.collect``;
- metrics: the checkpoint's synergy analysis (``CheckpointContext.analysis``) plus every metric's
  ``measure``, and the run-level values once per cell;
- storage: the rest of each checkpoint (its rollout ``.npz`` and model file, made and sent to the driver)
  plus the driver's ``StoreWriter.add_checkpoint`` (files and rows), and ``StoreWriter.finish_cell`` once
  per cell. The driver writes on another thread while the cell goes on; counted in full all the same.

The shares extrapolate those rates to the paper cell: training = total env steps / training steps/s,
and each of the others = checkpoints × its mean per-checkpoint seconds (+ its once-per-cell seconds).

    .venv/bin/python benchmarks/bench_checkpoint_share.py [--train-steps 1500] [--warmup 200]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import synbench.analysis.checkpoint_context
import synbench.execution.cell_runner
from synbench.analysis.checkpoint_context import measure as measure_metric
from synbench.config.suite import Suite, load_suite
from synbench.execution.cell_runner import CellRunner
from synbench.execution.cells import Cell, Schedule, expand_cells
from synbench.execution.collector import RolloutCollector
from synbench.planning import Plan
from synbench.plugins import create_plugin_manager
from synbench.runner import execute
from synbench.store import StoreWriter

SUITE = Path(__file__).resolve().parent.parent / "suites" / "locomotion.toml"


def paper_cell(
    suite_path: Path = SUITE, profile: str = "paper", agent: str = "halfcheetah", algorithm: str = "sac"
) -> tuple[Suite, Cell]:
    """The suite (profile applied) and its first cell of ``agent`` × ``algorithm``."""
    suite = load_suite(suite_path, profile)
    cells = expand_cells(suite, create_plugin_manager(), [algorithm])
    return suite, next(c for c in cells if c.agent == agent)


def _adding(totals: dict[str, float], key: str) -> Callable[[Any], Any]:
    """A patch maker: the wrapped callable adds its seconds to ``totals[key]``."""

    def make(original: Any) -> Any:
        def timed(*args: Any, **kwargs: Any) -> Any:
            started = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                totals[key] += time.perf_counter() - started

        return timed

    return make


class _TimedMetric:
    """A metric whose ``measure`` adds its seconds to ``totals["metrics"]`` (either metric contract)."""

    def __init__(self, metric: Any, totals: dict[str, float]) -> None:
        self.metric, self.name = metric, metric.name
        self.measure = _adding(totals, "metrics")(lambda context: measure_metric(metric, context))


class Phases:
    """Adds up the seconds of each phase of a cell run in this process (class attributes patched)."""

    def __init__(self) -> None:
        self.checkpoints: list[tuple[float, float]] = []  # (start, end) of each on_checkpoint
        self.per_checkpoint: dict[str, list[float]] = {"rollouts": [], "metrics": [], "storage": []}
        self.once = {"metrics": 0.0, "storage": 0.0}
        self.current = {"rollouts": 0.0, "metrics": 0.0}  # of the checkpoint being evaluated
        self.written = {"storage": 0.0}  # the driver's writes of every checkpoint

    def _init(self, original: Any) -> Any:
        def wrapped(runner: CellRunner, *args: Any) -> None:
            original(runner, *args)
            runner.metrics = [_TimedMetric(m, self.current) for m in runner.metrics]

        return wrapped

    def _on_checkpoint(self, original: Any) -> Any:
        def wrapped(runner: CellRunner, step: int, policy: Any) -> None:
            self.current.update(rollouts=0.0, metrics=0.0)
            started = time.perf_counter()
            original(runner, step, policy)  # ends with the message to the driver
            ended = time.perf_counter()
            self.checkpoints.append((started, ended))
            for kind in ("rollouts", "metrics"):
                self.per_checkpoint[kind].append(self.current[kind])
            self.per_checkpoint["storage"].append(ended - started - sum(self.current.values()))

        return wrapped

    @contextlib.contextmanager
    def patched(self) -> Iterator[Phases]:
        """Patch the classes for the duration of the ``with`` block."""
        patches = (
            (CellRunner, "__init__", self._init),
            (CellRunner, "on_checkpoint", self._on_checkpoint),
            (RolloutCollector, "collect", _adding(self.current, "rollouts")),
            (synbench.analysis.checkpoint_context, "analyse_synergy", _adding(self.current, "metrics")),
            (synbench.execution.cell_runner, "run_level_values", _adding(self.once, "metrics")),
            (StoreWriter, "add_checkpoint", _adding(self.written, "storage")),
            (StoreWriter, "finish_cell", _adding(self.once, "storage")),
        )
        originals = [(owner, name, getattr(owner, name)) for owner, name, _ in patches]
        for owner, name, make in patches:
            setattr(owner, name, make(getattr(owner, name)))
        try:
            yield self
        finally:
            for owner, name, original in reversed(originals):
                setattr(owner, name, original)


def measure(
    train_steps: int = 1500,
    warmup: int = 200,
    suite_path: Path = SUITE,
    profile: str = "paper",
    log: Callable[[str], None] = lambda line: print(line, file=sys.stderr, flush=True),
) -> dict[str, Any]:
    """Run the paper cell's evaluation twice around ``train_steps`` training steps; extrapolate shares."""
    import torch

    suite, cell = paper_cell(suite_path, profile)
    short = dataclasses.replace(
        cell,
        hyperparameters={**cell.hyperparameters, "learning_starts": warmup},
        schedule=Schedule(warmup + train_steps, (warmup, warmup + train_steps)),
    )
    previous = torch.get_num_threads()
    with tempfile.TemporaryDirectory() as tmp, Phases().patched() as phases:
        plan = Plan(suite, [short], Path(tmp) / "out", [short], [])
        outcomes = execute(plan, workers=1, threads=1)
    torch.set_num_threads(previous)
    if outcomes[0].status != "done":
        raise RuntimeError(f"the measured cell failed: {outcomes[0].error}")
    (_, first_end), (second_start, _) = phases.checkpoints
    train_sps = train_steps / (second_start - first_end)
    per = {kind: statistics.fmean(values) for kind, values in phases.per_checkpoint.items()}
    per["storage"] += phases.written["storage"] / len(phases.checkpoints)
    n = len(cell.schedule.checkpoints)
    seconds = {
        "training": cell.schedule.total_steps / train_sps,
        "rollouts": n * per["rollouts"],
        "metrics": n * per["metrics"] + phases.once["metrics"],
        "storage": n * per["storage"] + phases.once["storage"],
    }
    total = sum(seconds.values())
    log(f"checkpoint share: training {train_sps:.1f} env steps/s, one checkpoint {sum(per.values()):.2f} s")
    return {
        "cell": cell.id,
        "suite": f"{Path(suite_path).name} --profile {profile}",
        "paper_cell": {
            "total_steps": cell.schedule.total_steps,
            "checkpoints": n,
            "rollouts": cell.settings.rollouts,
            "rollout_steps": cell.settings.steps,
            "keep_models": cell.keep_models,
        },
        "measured": {
            "train_steps": train_steps,
            "learning_starts": warmup,
            "train_steps_per_s": round(train_sps, 1),
            "per_checkpoint_s": {k: round(v, 3) for k, v in per.items()},
            "once_per_cell_s": {k: round(v, 3) for k, v in phases.once.items()},
            "torch_threads": 1,
        },
        "extrapolated_s": {k: round(v, 1) for k, v in seconds.items()},
        "shares": {k: round(v / total, 5) for k, v in seconds.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train-steps", type=int, default=1500, help="timed training steps (default 1500)")
    parser.add_argument("--warmup", type=int, default=200, help="learning_starts: random steps first")
    parser.add_argument("--profile", default="paper")
    args = parser.parse_args()
    print(json.dumps(measure(args.train_steps, args.warmup, profile=args.profile), indent=2))


if __name__ == "__main__":
    main()
