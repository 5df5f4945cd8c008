"""Training env steps/s of every algorithm on every agent, and each agent's checkpoint-evaluation cost.

The numbers behind docs/scaling.md's cost model (``benchmarks/cost_model.py`` reads this script's JSON).
Each algorithm trains each agent (default parameters) through its synbench plugin, exactly as a cell does
(``Algorithm.train(context)``, default hyperparameters, 1 torch/XLA thread, seed 0, a no-op evaluation;
bench_ppo_envs.py's ``run``), timed between two checkpoints:

- off-policy (``sac``, ``td3``, ``sbx-sac``, ``sbx-td3``): ``learning_starts`` = ``--learning-starts``
  random steps, ``--warmup`` untimed training steps (JAX compiles its update there), then ``--steps``
  timed steps with one gradient step each: the rate a long cell trains at;
- on-policy (``ppo`` = rsl-rl, ``sb3-ppo``): one untimed iteration (num_envs × num_steps_per_env, resp.
  n_steps env steps), then ``--iterations`` timed iterations (collection and update).

Evaluation: for each agent, one checkpoint of ``--eval-rollouts`` × ``--eval-steps`` deterministic batched
rollouts of the SAC policy just trained, the synergy analysis, every metric and the rollout file (as a cell's
checkpoint), timed; ``eval_s_per_rollout_step`` is those seconds over rollouts × steps.

    .venv/bin/python benchmarks/bench_throughput.py [--algorithms sac td3 ppo sb3-ppo sbx-sac sbx-td3]
        [--agents halfcheetah fullcheetah arm2d arm3d ant] [--output synbench/planning/throughput.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

ALGORITHMS = ("sac", "td3", "ppo", "sb3-ppo", "sbx-sac", "sbx-td3")
AGENTS = ("halfcheetah", "fullcheetah", "arm2d", "arm3d", "ant")
OFF_POLICY = {"sac", "td3", "sbx-sac", "sbx-td3"}


def log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def schedule(algorithm: Any, name: str, args: argparse.Namespace) -> tuple[tuple[int, ...], dict, int]:
    """Checkpoints, hyperparameter overrides and the timed env steps (between the last two checkpoints)."""
    if name in OFF_POLICY:
        first, second = args.learning_starts, args.learning_starts + args.warmup
        return (first, second, second + args.steps), {"learning_starts": args.learning_starts}, args.steps
    hp = algorithm.resolve_hyperparameters({})
    iteration = hp["num_envs"] * hp["num_steps_per_env"] if name == "ppo" else hp["n_steps"]
    timed = iteration * args.iterations
    return (iteration, iteration + timed), {}, timed


class Evaluation:
    """Times one checkpoint evaluation of the policy handed out at the last checkpoint (SAC's)."""

    def __init__(self, agent_name: str, rollouts: int, steps: int, last_step: int) -> None:
        self.agent_name, self.rollouts, self.steps, self.last_step = agent_name, rollouts, steps, last_step
        self.seconds: dict[str, float] | None = None

    def __call__(self, step: int, policy: Any) -> None:
        if step != self.last_step:
            return
        from synbench.analysis.checkpoint_context import CheckpointContext
        from synbench.analysis.checkpoint_context import measure as measure_metric
        from synbench.config.suite import Evaluation as EvaluationSpec
        from synbench.execution.cells import evaluation_settings
        from synbench.execution.collector import RolloutCollector
        from synbench.plugins import load_plugins

        plugins = load_plugins()
        agent = plugins.agents.get(self.agent_name)
        params = agent.resolve({})
        info = agent.info(params)
        settings = evaluation_settings(EvaluationSpec(rollouts=self.rollouts, steps=self.steps, seed=1), info)
        collector = RolloutCollector(
            agent.make_env(params), self.rollouts, self.steps, 1, info.dt,
            make_env=lambda: agent.make_env(params), batched=settings.batched_rollouts,
        )  # fmt: skip
        with tempfile.TemporaryDirectory() as tmp:
            started = time.perf_counter()
            batch = collector.collect(policy)
            rollouts_s = time.perf_counter() - started
            context = CheckpointContext(batch, info, settings, step)
            for metric in plugins.metrics.in_registration_order():
                measure_metric(metric, context)
            batch.save(Path(tmp) / "r.npz")
            total = time.perf_counter() - started
        collector.close()
        self.seconds = {"rollouts": rollouts_s, "metrics_and_file": total - rollouts_s, "total": total}


def measure(name: str, agent_name: str, args: argparse.Namespace) -> dict[str, Any]:
    import bench_ppo_envs

    from synbench.plugins import load_plugins

    algorithm = load_plugins().algorithms.get(name)
    checkpoints, overrides, timed = schedule(algorithm, name, args)
    evaluation = None
    if name == "sac" and args.eval_rollouts:
        evaluation = Evaluation(agent_name, args.eval_rollouts, args.eval_steps, checkpoints[-1])
    stamps = bench_ppo_envs.run(algorithm, checkpoints, overrides, 1, agent_name=agent_name, after=evaluation)
    row: dict[str, Any] = {
        "steps_per_s": round(timed / (stamps[-1] - stamps[-2]), 1),
        "timed_steps": timed,
        "checkpoints": list(checkpoints),
    }
    if evaluation is not None and evaluation.seconds is not None:
        row["evaluation"] = {
            "rollouts": args.eval_rollouts,
            "steps": args.eval_steps,
            "seconds": {k: round(v, 3) for k, v in evaluation.seconds.items()},
            "eval_s_per_rollout_step": evaluation.seconds["total"] / (args.eval_rollouts * args.eval_steps),
        }
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algorithms", nargs="+", default=list(ALGORITHMS))
    parser.add_argument("--agents", nargs="+", default=list(AGENTS))
    parser.add_argument("--learning-starts", type=int, default=200, help="off-policy random steps first")
    parser.add_argument("--warmup", type=int, default=50, help="untimed off-policy training steps")
    parser.add_argument("--steps", type=int, default=300, help="timed off-policy env steps")
    parser.add_argument("--iterations", type=int, default=2, help="timed on-policy iterations")
    parser.add_argument("--eval-rollouts", type=int, default=10, help="0: no evaluation timing")
    parser.add_argument("--eval-steps", type=int, default=1000)
    parser.add_argument("--output", type=Path, help="also write the JSON here")
    args = parser.parse_args()

    import torch

    torch.set_num_threads(1)
    from synbench.planning.cost import calibration_seconds

    load_before = os.getloadavg()
    calibration_before = calibration_seconds()
    started = time.perf_counter()
    results: dict[str, dict[str, Any]] = {}
    for name in args.algorithms:
        results[name] = {}
        for agent_name in args.agents:
            try:
                results[name][agent_name] = measure(name, agent_name, args)
                log(f"{name:8s} {agent_name:12s} {results[name][agent_name]['steps_per_s']:8.1f} env steps/s")
            except Exception as exc:  # e.g. SBX not installed: recorded, the rest goes on
                log(traceback.format_exc())
                results[name][agent_name] = {"skipped": f"{type(exc).__name__}: {exc}"}
    report = {
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "machine": {
            "cores": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
            "platform": platform.platform(),
            "python": platform.python_version(),
            "torch": torch.__version__,
            "loadavg_before": [round(x, 2) for x in load_before],
            "loadavg_after": [round(x, 2) for x in os.getloadavg()],
            "threads": 1,
            "device": "cpu (no GPU measured)",
        },
        "settings": {k: v for k, v in vars(args).items() if k != "output"} | {"output": str(args.output)},
        "seconds": round(time.perf_counter() - started, 1),
        "calibration": {  # synbench.planning.cost.machine_speed divides this by the user's machine's
            "seconds_per_product": (calibration_before + calibration_seconds()) / 2,
            "workload": "one 256x256 float32 matrix product on one BLAS thread, best of 5 x 40, "
            "measured before and after the rates (mean of the two)",
        },
        "throughput": results,
    }
    text = json.dumps(report, indent=2)
    if args.output:
        args.output.write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
