"""Where one checkpoint's evaluation time goes: its bare rollouts against synbench's whole evaluation of it.

For each case (an agent configuration of a standard suite's ``paper`` profile, with that suite's
evaluation settings: 10 rollouts × 1000 steps, no trial-to-trial variability), in this one process, with
one SB3 SAC policy (256×256, seed 0, untrained or trained ``--train-steps`` env steps first) on 1 torch
thread:

- **bare**: the same policy and env in a plain lockstep loop, no synbench machinery: R envs made by the
  agent plugin, reset with the collector's seeds, stepped together with one ``policy.act(obs)`` per
  rollout per step — the very calls the collector makes with ``evaluation.batched_rollouts = false``
  (the suites' setting), so the two produce the same actions (checked: ``bare_action_difference``);
- **synbench**: what :meth:`synbench.execution.cell_runner.CellRunner.on_checkpoint` does for one checkpoint —
  the collector's rollouts, the :class:`~synbench.analysis.checkpoint_context.CheckpointContext`, every metric
  of the suite, the synergy set (:mod:`synbench.analysis.synergy_extraction`, PCA + NMF), the checkpoint's
  message — and the driver's write of that message (unpickled as the pool transport delivers it, written by a
  :class:`~synbench.store.StoreWriter` into a temporary store).

Split into exclusive parts (a part's seconds exclude the parts timed inside it): ``rollouts``
(``RolloutCollector.collect``), ``analysis`` (the shared synergy analysis: window, R² curves, flag),
``metric:<name>`` for each metric, ``synergy_sets`` (``extract_synergies``), ``storage`` (the rollout and
synergy files' bytes, pickling the message, the driver's write) and ``other`` (the rest of
``on_checkpoint``). **Cold** is the first checkpoint of a fresh cell runner (its envs built, the first
metric calls); the first case's cold checkpoint also pays this process's one-time imports (scikit-learn's
NMF, scipy). **Warm** is the mean of the later checkpoints, interleaved with the bare loop as
bare, synbench, synbench, bare, … so that a shared machine's load hits both alike. ``ratio_warm`` is warm
synbench seconds over bare seconds (means; ``ratio_warm_median``: medians), wall clock;
``ratio_warm_cpu`` the same of this process's CPU seconds.

``bare_batched_s`` is the same lockstep loop with one batched ``act_batch`` per step, for reference only:
a batched matrix product rounds differently from single-row ones, so its actions differ
(``batched_action_difference``) and synbench does not use it where the suite does not ask for it.

    .venv/bin/python benchmarks/bench_checkpoint_eval.py [--repeats 2] [--train-steps 0]
        [--cases arm2d arm3d-7dof halfcheetah] [--rollouts 10] [--steps 1000]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import pickle
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Case:
    """One agent configuration of a standard suite (``paper`` profile), picked by agent and parameters."""

    name: str
    suite: str
    agent: str
    params: tuple[tuple[str, Any], ...] = ()


CASES = {
    "arm2d": Case("arm2d", "redundancy", "arm2d", (("dof", 8),)),
    "arm3d-7dof": Case("arm3d-7dof", "redundancy", "arm3d", (("dof", 7),)),
    "halfcheetah": Case("halfcheetah", "locomotion", "halfcheetah", (("dof", 6),)),
}
"""The issue's three: Arm2D (its largest DOF), Arm3D 7-DOF (the DOF sweep's), HalfCheetah (6 DOF, running)."""


def log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


class Parts:
    """Exclusive seconds per part: a part timed inside another is subtracted from the outer one.

    Wall-clock seconds (``seconds``) and this process's CPU seconds (``cpu``, every thread of it).
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.cpu: dict[str, float] = {}
        self._stack: list[list[float]] = []  # [wall start, cpu start, wall inside, cpu inside]

    @contextlib.contextmanager
    def part(self, name: str) -> Iterator[None]:
        self._stack.append([time.perf_counter(), time.process_time(), 0.0, 0.0])
        try:
            yield
        finally:
            wall, cpu, wall_inside, cpu_inside = self._stack.pop()
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            self.seconds[name] = self.seconds.get(name, 0.0) + wall - wall_inside
            self.cpu[name] = self.cpu.get(name, 0.0) + cpu - cpu_inside
            if self._stack:
                self._stack[-1][2] += wall
                self._stack[-1][3] += cpu

    def wrap(self, name: str, function: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            with self.part(name):
                return function(*args, **kwargs)

        return timed

    def take(self) -> tuple[dict[str, float], dict[str, float]]:
        """The wall and CPU seconds of each part since the last call, each with its ``total``."""
        seconds, cpu = self.seconds, self.cpu
        self.seconds, self.cpu = {}, {}
        seconds["total"], cpu["total"] = sum(seconds.values()), sum(cpu.values())
        return seconds, cpu


@contextlib.contextmanager
def patched(parts: Parts) -> Iterator[None]:
    """Time the evaluation's parts by wrapping them where the cell runner calls them."""
    import synbench.analysis.checkpoint_context
    import synbench.analysis.synergy_extraction
    from synbench.analysis.synergy_extraction import SynergySet
    from synbench.execution.collector import RolloutCollector
    from synbench.rollout import RolloutBatch

    patches = [
        (RolloutCollector, "collect", "rollouts"),
        (synbench.analysis.checkpoint_context, "analyse_synergy", "analysis"),
        (synbench.analysis.synergy_extraction, "extract_synergies", "synergy_sets"),
        (RolloutBatch, "to_bytes", "storage"),
        (SynergySet, "to_bytes", "storage"),
    ]
    originals = [(owner, attribute, getattr(owner, attribute)) for owner, attribute, _ in patches]
    for owner, attribute, name in patches:
        setattr(owner, attribute, parts.wrap(name, getattr(owner, attribute)))
    try:
        yield
    finally:
        for owner, attribute, original in reversed(originals):
            setattr(owner, attribute, original)


class _TimedMetric:
    """A metric whose ``measure`` is timed as its own part (either metric contract)."""

    def __init__(self, metric: Any, parts: Parts) -> None:
        from synbench.analysis.checkpoint_context import measure

        self.name = metric.name
        self.measure = parts.wrap(f"metric:{metric.name}", lambda context: measure(metric, context))


def case_cell(case: Case, plugins: Any) -> tuple[Any, Any]:
    """The suite (``paper`` profile) and its SAC cell of the case's agent configuration (seed 0)."""
    from synbench.config.suite import load_suite
    from synbench.execution.cells import expand_cells

    suite = load_suite(ROOT / "suites" / f"{case.suite}.toml", "paper")
    want = dict(case.params)
    for cell in expand_cells(suite, plugins, ["sac"]):
        if cell.agent == case.agent and all(cell.agent_params.get(k) == v for k, v in want.items()):
            return suite, cell
    raise LookupError(f"suites/{case.suite}.toml has no SAC cell of {case.agent} with {want}")


def sac_policy(agent: Any, params: dict[str, Any], train_steps: int) -> Any:
    """An SB3 SAC checkpoint policy (seed 0) after ``train_steps`` env steps (0: untrained)."""
    from stable_baselines3 import SAC
    from synbench_sb3.checkpoints import SB3Policy

    model = SAC(
        "MlpPolicy", agent.make_env(params), seed=0, device="cpu", learning_starts=min(100, train_steps)
    )
    if train_steps:
        model.learn(train_steps)
    return SB3Policy(model, train_steps)


class Bare:
    """The bare lockstep loop: R envs, seeded as the collector seeds them, one call per rollout per step."""

    def __init__(self, envs: list[Any], seed: int, steps: int) -> None:
        self.envs, self.seed, self.steps = envs, seed, steps

    def run(self, policy: Any, batched: bool = False) -> np.ndarray:
        """Actions of every rollout, (R, T', A); T' is where the first rollout ended (at most ``steps``)."""
        observations = [env.reset(seed=self.seed + r)[0] for r, env in enumerate(self.envs)]
        actions: list[list[np.ndarray]] = [[] for _ in self.envs]
        for _ in range(self.steps):
            if batched:
                chosen = list(np.asarray(policy.act_batch(np.stack(observations)), dtype=float))
            else:
                chosen = [np.asarray(policy.act(obs), dtype=float) for obs in observations]
            ended = False
            for r, (env, action) in enumerate(zip(self.envs, chosen, strict=True)):
                observations[r], _, terminated, truncated, _ = env.step(action)
                actions[r].append(action)
                ended = ended or terminated or truncated
            if ended:
                break
        return np.asarray(actions)


def timed(function: Callable[[], Any]) -> tuple[float, float, Any]:
    """Wall and CPU seconds of ``function()``, and its result."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = function()
    return time.perf_counter() - wall, time.process_time() - cpu, result


class Evaluation:
    """synbench's evaluation of one checkpoint after another, each written into a temporary store."""

    def __init__(self, suite: Any, cell: Any, plugins: Any, parts: Parts, scratch: Path) -> None:
        from synbench.execution.cell_runner import CellJob, CellRunner
        from synbench.runner import selected_metrics
        from synbench.store import StoreWriter

        job = CellJob(cell, selected_metrics(suite, plugins), 1, save_models=False, plugins=plugins.selection)
        self.writer = StoreWriter.open(scratch / "store")
        self.writer.start_run({"profile": "paper"}, {}, [cell.as_dict()])
        self.writer.begin_cell(cell.id)
        self.parts, self.messages = parts, 0
        self.runner = CellRunner(job, plugins, "bench", scratch, self.deliver)
        self.runner.metrics = [_TimedMetric(m, parts) for m in self.runner.metrics]
        self.runner.collector = self.runner.make_collector()
        self.last_actions: np.ndarray | None = None

    def deliver(self, message: Any) -> None:
        """The driver's side: the message pickled (as a pool worker sends it), unpickled and written."""
        with self.parts.part("storage"):
            delivered = pickle.loads(pickle.dumps(message, protocol=5))
            self.writer.add_checkpoint(delivered.cell_id, delivered.record, delivered.files)
        self.messages += 1

    def checkpoint(self, step: int, policy: Any) -> tuple[dict[str, float], dict[str, float]]:
        """Evaluate ``policy`` as the checkpoint at ``step``: its parts' exclusive wall and CPU seconds."""
        from synbench.execution.collector import RolloutCollector

        collect = RolloutCollector.collect

        def keeping(collector: Any, policy: Any) -> Any:
            batch = collect(collector, policy)
            self.last_actions = batch.action
            return batch

        RolloutCollector.collect = keeping  # type: ignore[method-assign]
        try:
            with self.parts.part("other"):
                self.runner.on_checkpoint(step, policy)
        finally:
            RolloutCollector.collect = collect  # type: ignore[method-assign]
        return self.parts.take()

    def close(self) -> None:
        self.runner.collector.close()
        self.runner.collector.env.close()
        self.writer.close()


def _mean_parts(runs: list[dict[str, float]]) -> dict[str, float]:
    names = sorted({name for run in runs for name in run})
    return {name: statistics.fmean(run.get(name, 0.0) for run in runs) for name in names}


def _rounded(parts: dict[str, float]) -> dict[str, float]:
    return {name: round(value, 4) for name, value in parts.items()}


def measure_case(
    case: Case,
    plugins: Any,
    repeats: int,
    train_steps: int,
    rollouts: int | None,
    steps: int | None,
    log: Callable[[str], None] = log,
) -> dict[str, Any]:
    """Cold and warm synbench checkpoints and the bare loop of one case, interleaved (see the docstring)."""
    import dataclasses

    suite, cell = case_cell(case, plugins)
    if rollouts is not None or steps is not None:
        settings = dataclasses.replace(
            cell.settings, rollouts=rollouts or cell.settings.rollouts, steps=steps or cell.settings.steps
        )
        cell = dataclasses.replace(cell, settings=settings)
    agent = plugins.agents.get(cell.agent)
    policy = sac_policy(agent, cell.agent_params, train_steps)
    parts = Parts()
    bare_wall, bare_cpu, warm_wall, warm_cpu = [], [], [], []
    with tempfile.TemporaryDirectory(prefix="synbench-bench-") as tmp, patched(parts):
        evaluation = Evaluation(suite, cell, plugins, parts, Path(tmp))
        collector = evaluation.runner.collector
        envs = [collector.env] + [
            agent.make_env(cell.agent_params) for _ in range(cell.settings.rollouts - 1)
        ]
        bare = Bare(envs, collector.seed, cell.settings.steps)
        try:
            cold_wall, cold_cpu = evaluation.checkpoint(0, policy)
            log(f"{case.name}: cold checkpoint {cold_wall['total']:.2f} s")
            for r in range(repeats):
                for side in ("bare", "synbench") if r % 2 == 0 else ("synbench", "bare"):
                    if side == "bare":
                        wall, cpu, actions = timed(lambda: bare.run(policy))
                        bare_wall.append(wall)
                        bare_cpu.append(cpu)
                    else:
                        wall_parts, cpu_parts = evaluation.checkpoint(len(warm_wall) + 1, policy)
                        warm_wall.append(wall_parts)
                        warm_cpu.append(cpu_parts)
                        wall = wall_parts["total"]
                    log(f"{case.name}: {side} {wall:.2f} s")
            batched_wall, _, batched = timed(lambda: bare.run(policy, batched=True))
            stored = evaluation.last_actions
        finally:
            for env in envs[1:]:
                env.close()
            evaluation.close()
    wall, cpu = _mean_parts(warm_wall), _mean_parts(warm_cpu)
    bare_s, bare_cpu_s = statistics.fmean(bare_wall), statistics.fmean(bare_cpu)
    length = min(actions.shape[1], stored.shape[1])
    return {
        "cell": cell.id,
        "agent": cell.agent,
        "params": cell.agent_params,
        "rollouts": cell.settings.rollouts,
        "steps": cell.settings.steps,
        "train_steps": train_steps,
        "metrics": [m.name for m in evaluation.runner.metrics],
        "bare_s": round(bare_s, 4),
        "bare_cpu_s": round(bare_cpu_s, 4),
        "bare_runs_s": [round(s, 4) for s in bare_wall],
        "warm_runs_s": [round(run["total"], 4) for run in warm_wall],
        "cold": _rounded(cold_wall),
        "warm": _rounded(wall),
        "cold_cpu": _rounded(cold_cpu),
        "warm_cpu": _rounded(cpu),
        "ratio_warm": round(wall["total"] / bare_s, 4),
        "ratio_warm_median": round(
            statistics.median(run["total"] for run in warm_wall) / statistics.median(bare_wall), 4
        ),
        "ratio_cold": round(cold_wall["total"] / bare_s, 4),
        "ratio_warm_cpu": round(cpu["total"] / bare_cpu_s, 4),
        "warm_over_bare": {name: round(v / bare_s, 4) for name, v in wall.items()},
        "bare_action_difference": float(np.max(np.abs(actions[:, :length] - stored[:, :length]))),
        "bare_batched_s": round(batched_wall, 4),
        "batched_action_difference": float(np.max(np.abs(batched - actions[:, : batched.shape[1]]))),
        "messages": evaluation.messages,
    }


def compare(
    cases: tuple[str, ...] = tuple(CASES),
    repeats: int = 2,
    train_steps: int = 0,
    rollouts: int | None = None,
    steps: int | None = None,
    log: Callable[[str], None] = log,
) -> dict[str, Any]:
    """Every case's parts, cold and warm, against its bare loop; with the load average before and after."""
    import torch

    from synbench.plugins import load_plugins

    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    load_before = os.getloadavg()
    try:
        plugins = load_plugins()
        results = {
            name: measure_case(CASES[name], plugins, repeats, train_steps, rollouts, steps, log)
            for name in cases
        }
    finally:
        torch.set_num_threads(previous)
    return {
        "cases": results,
        "repeats": repeats,
        "order": "cold synbench checkpoint, then bare, synbench, synbench, bare, ... (ABBA)",
        "ratio_is": "mean warm synbench checkpoint wall seconds / mean bare lockstep rollout wall seconds "
        "(ratio_warm_median: of the medians, which one run disturbed by other work moves less)",
        "loadavg_1m_before_after": [round(load_before[0], 2), round(os.getloadavg()[0], 2)],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES))
    parser.add_argument("--repeats", type=int, default=2, help="warm checkpoints (and bare loops) per case")
    parser.add_argument("--train-steps", type=int, default=0, help="SAC env steps before the checkpoint")
    parser.add_argument("--rollouts", type=int, help="override the suite's evaluation.rollouts")
    parser.add_argument("--steps", type=int, help="override the suite's evaluation.steps")
    args = parser.parse_args()
    result = compare(tuple(args.cases), args.repeats, args.train_steps, args.rollouts, args.steps)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
