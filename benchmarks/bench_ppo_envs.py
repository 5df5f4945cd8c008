"""Env steps per second of rsl-rl PPO training on CPU, by number of envs, next to SB3 SAC, in one process.

Both train on the synbench ``halfcheetah`` agent (``synbench/HalfCheetah-v0``, 1000-step TimeLimit) through
the plugins, i.e. exactly what a synbench cell runs: ``PPOAlgorithm().train(context)`` and
``SACAlgorithm().train(context)`` with the default hyperparameters (PPO: 64 steps per env per iteration,
5 epochs × 4 mini-batches, [256, 256] MLPs; SAC: the thesis's settings, [256, 256], batch 256), one
torch thread, seed 0, a no-op evaluation.

- PPO: for each N in ``--envs`` (default 1, 8, 32), ``--ppo-steps`` env steps (default 8192, a multiple of
  64 × N for every N), timed from the checkpoint at step 0 (after the runner was built) to the last one.
  ``env share`` is the part of that time spent inside the VecEnv adapter's ``step`` (MuJoCo, the signal
  dict, auto-resets, tensor packing); the rest is the policy's forward passes and the PPO updates.
- SAC: ``--sac-learning-starts`` random steps (default 1000), then ``--sac-steps`` (default 2000) steps
  with one gradient step each, timed between the checkpoints at those two steps (the training phase only).

A warm-up run of each algorithm first takes the import and first-call costs out of the timings.

Run: ``.venv/bin/python benchmarks/bench_ppo_envs.py [--envs 1 8 32] [--ppo-steps 8192] [--threads 1]``
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import synbench_rsl_rl.vec_env
import torch
from synbench_rsl_rl import PPOAlgorithm
from synbench_sb3 import SACAlgorithm

from synbench.api import Policy, TrainContext
from synbench.plugins import load_plugins


class StepTimer:
    """Wraps ``GymnasiumVecEnv.step`` to add up the seconds spent in it (patched on the class)."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.original = synbench_rsl_rl.vec_env.GymnasiumVecEnv.step

    def __enter__(self) -> StepTimer:
        original, timer = self.original, self

        def timed(vec_env: Any, actions: torch.Tensor) -> Any:
            start = time.perf_counter()
            try:
                return original(vec_env, actions)
            finally:
                timer.seconds += time.perf_counter() - start

        synbench_rsl_rl.vec_env.GymnasiumVecEnv.step = timed
        return self

    def __exit__(self, *exc: object) -> None:
        synbench_rsl_rl.vec_env.GymnasiumVecEnv.step = self.original


def run(
    algorithm: Any,
    checkpoints: tuple[int, ...],
    hyperparameters: dict,
    threads: int,
    agent_name: str = "halfcheetah",
    agent_params: dict | None = None,
    after: Callable[[int, Policy], None] | None = None,
) -> list[float]:
    """Train an agent (default halfcheetah); return ``time.perf_counter()`` at each checkpoint.

    ``after(step, policy)``, if given, is called at each checkpoint after its time was taken.
    """
    agent = load_plugins().agents.get(agent_name)
    params = agent.resolve(agent_params or {})
    stamps: list[float] = []

    def on_checkpoint(step: int, policy: Policy) -> None:
        stamps.append(time.perf_counter())
        if after is not None:
            after(step, policy)

    with tempfile.TemporaryDirectory() as workdir:
        context = TrainContext(
            make_env=lambda: agent.make_env(params), agent=agent.info(params), total_steps=checkpoints[-1],
            checkpoints=checkpoints, seed=0, hyperparameters=hyperparameters, workdir=Path(workdir),
            num_threads=threads, on_checkpoint=on_checkpoint,
        )  # fmt: skip
        algorithm.train(context)
    return stamps


def ppo_row(num_envs: int, steps: int, threads: int) -> dict[str, Any]:
    hyperparameters = {"num_envs": num_envs}
    algorithm = PPOAlgorithm()
    hp = algorithm.resolve_hyperparameters(hyperparameters)
    iteration = algorithm.iteration_steps(hp)
    if steps % iteration:
        raise SystemExit(f"--ppo-steps {steps} is not a multiple of 64 × {num_envs} = {iteration}")
    with StepTimer() as timer:
        stamps = run(algorithm, (0, steps), hyperparameters, threads)
        env_seconds = timer.seconds
    seconds = stamps[-1] - stamps[0]
    iterations = steps // iteration
    per_iteration = hp["num_learning_epochs"] * hp["num_mini_batches"]
    return {
        "run": f"rsl-rl PPO, N = {num_envs}",
        "steps": steps,
        "updates": f"{iterations} it × {per_iteration} = {iterations * per_iteration}",
        "batch": iteration // hp["num_mini_batches"],
        "seconds": seconds,
        "rate": steps / seconds,
        "env_share": env_seconds / seconds,
    }


def sac_row(learning_starts: int, steps: int, threads: int) -> dict[str, Any]:
    hyperparameters = {"learning_starts": learning_starts, "device": "cpu"}
    stamps = run(SACAlgorithm(), (learning_starts, learning_starts + steps), hyperparameters, threads)
    seconds = stamps[-1] - stamps[0]
    return {
        "run": f"SB3 SAC, after {learning_starts} random steps",
        "steps": steps,
        "updates": f"{steps} × 1 = {steps}",
        "batch": 256,
        "seconds": seconds,
        "rate": steps / seconds,
        "env_share": None,
    }


def print_table(rows: list[dict[str, Any]], threads: int) -> None:
    print(f"\nsynbench/HalfCheetah-v0, CPU, {threads} torch thread(s), training env steps per second")
    header = f"{'run':36s} {'env steps':>9s} {'gradient steps':>22s} {'batch':>5s} {'s':>7s} {'steps/s':>8s}"
    print(header + f" {'env share':>9s}")
    print("-" * (len(header) + 10))
    for row in rows:
        share = "" if row["env_share"] is None else f"{100 * row['env_share']:8.0f}%"
        print(
            f"{row['run']:36s} {row['steps']:9d} {row['updates']:>22s} {row['batch']:5d} "
            f"{row['seconds']:7.2f} {row['rate']:8.0f} {share:>9s}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, nargs="+", default=[1, 8, 32], help="PPO num_envs values")
    parser.add_argument("--ppo-steps", type=int, default=8192, help="PPO env steps per run (default 8192)")
    parser.add_argument("--sac-learning-starts", type=int, default=1000)
    parser.add_argument("--sac-steps", type=int, default=2000, help="timed SAC steps after learning_starts")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    args = parser.parse_args()

    warm_ups: list[Callable[[], object]] = [
        lambda: ppo_row(1, 128, args.threads),
        lambda: sac_row(100, 100, args.threads),
    ]
    for warm_up in warm_ups:
        warm_up()
    rows = []
    for num_envs in args.envs:
        rows.append(ppo_row(num_envs, args.ppo_steps, args.threads))
        print(f"done: PPO N = {num_envs}", flush=True)
    rows.append(sac_row(args.sac_learning_starts, args.sac_steps, args.threads))
    print_table(rows, args.threads)


if __name__ == "__main__":
    main()
