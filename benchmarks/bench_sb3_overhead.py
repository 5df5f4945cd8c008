"""Overhead of synbench_sb3's SAC over bare Stable-Baselines3 SAC, on gymnasium's HalfCheetah-v5.

Both sides use the thesis's SAC hyperparameters, the same seed and the same number of torch threads; the
synbench side has only its final checkpoint, handled by a no-op callback. Timed: building the env and the
model plus ``learn`` (bare) versus ``SACAlgorithm().train(context)`` (synbench). Runs alternate in ABBA
order (A = synbench, B = bare) to cancel drift. Prints steps/s of each run and the ratio synbench/bare of
the best runs and of the means (expect >= 0.97), by wall-clock and by this process's CPU time (the latter
is less sensitive to other processes on a shared machine), and whether the final weights are bit-identical.

Usage::

    .venv/bin/python benchmarks/bench_sb3_overhead.py [--steps 3000] [--learning-starts 1000]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3 import SAC
from synbench_sb3 import SACAlgorithm

from synbench.api import AgentInfo, Policy, TrainContext, WindowSpec

ENV_ID = "HalfCheetah-v5"


def hyperparameters(learning_starts: int) -> dict:
    return {**SACAlgorithm().default_hyperparameters(), "learning_starts": learning_starts, "device": "cpu"}


Timing = tuple[float, float]
"""(wall seconds, CPU seconds of this process); CPU time is less sensitive to other processes' load."""


def clock() -> Timing:
    return time.perf_counter(), time.process_time()


def since(start: Timing) -> Timing:
    wall, cpu = clock()
    return wall - start[0], cpu - start[1]


def run_synbench(steps: int, learning_starts: int, seed: int, threads: int) -> tuple[Timing, dict]:
    final: list[Policy] = []
    agent = AgentInfo(
        name="halfcheetah", params={}, actuator_names=("a",) * 6, joint_names=("j",) * 6, dt=0.05,
        performance="distance", window=WindowSpec(kind="distance", start=200, distance=25.0),
    )  # fmt: skip
    with tempfile.TemporaryDirectory() as workdir:
        context = TrainContext(
            make_env=lambda: gym.make(ENV_ID), agent=agent, total_steps=steps, checkpoints=(steps,),
            seed=seed, hyperparameters=hyperparameters(learning_starts), workdir=Path(workdir),
            num_threads=threads, on_checkpoint=lambda step, policy: final.append(policy),
        )  # fmt: skip
        start = clock()
        SACAlgorithm().train(context)
        elapsed = since(start)
    return elapsed, dict(final[0].sb3_policy.state_dict())


def run_bare(steps: int, learning_starts: int, seed: int, threads: int) -> tuple[Timing, dict]:
    hp = hyperparameters(learning_starts)
    previous = torch.get_num_threads()
    torch.set_num_threads(threads)
    start = clock()
    env = gym.make(ENV_ID)
    model = SAC(
        "MlpPolicy", env, learning_rate=hp["learning_rate"], buffer_size=hp["buffer_size"],
        learning_starts=hp["learning_starts"], batch_size=hp["batch_size"], tau=hp["tau"], gamma=hp["gamma"],
        train_freq=hp["train_freq"], gradient_steps=hp["gradient_steps"], ent_coef=hp["ent_coef"],
        target_entropy=hp["target_entropy"], policy_kwargs={"net_arch": hp["net_arch"]}, seed=seed,
        device="cpu", verbose=0,
    )  # fmt: skip
    model.learn(steps)
    env.close()
    elapsed = since(start)
    torch.set_num_threads(previous)
    return elapsed, dict(model.policy.state_dict())


def compare(
    steps: int = 3000,
    learning_starts: int = 1000,
    repeats: int = 2,
    threads: int = 1,
    seed: int = 0,
    log: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Warm up, then ``repeats`` ABBA-ordered runs of each side; steps/s, ratios and weight identity.

    Returns ``{"rates": {clock: {side: [steps/s, ...]}}, "ratio": {clock: {"best": x, "mean": y}},
    "identical": bool}`` with ``clock`` in ``wall``/``cpu`` and ``side`` in ``synbench``/``bare``.
    """
    runners = {"synbench": run_synbench, "bare": run_bare}
    for runner in runners.values():  # warm-up: imports, MuJoCo and torch first-call costs
        runner(200, 100, seed, threads)

    rates: dict[str, dict[str, list[float]]] = {clock: {n: [] for n in runners} for clock in ("wall", "cpu")}
    weights: dict[str, dict] = {}
    order = [
        name
        for r in range(repeats)
        for name in (("synbench", "bare") if r % 2 == 0 else ("bare", "synbench"))
    ]
    for name in order:
        (wall, cpu), weights[name] = runners[name](steps, learning_starts, seed, threads)
        rates["wall"][name].append(steps / wall)
        rates["cpu"][name].append(steps / cpu)
        log(f"{name:9s} {steps} steps in {wall:6.2f} s wall ({steps / wall:6.1f} steps/s), "
            f"{cpu:6.2f} s CPU ({steps / cpu:6.1f} steps/s)")  # fmt: skip

    identical = weights["synbench"].keys() == weights["bare"].keys() and all(
        torch.equal(weights["synbench"][k], weights["bare"][k]) for k in weights["bare"]
    )
    ratio = {
        kind: {
            "best": max(by_name["synbench"]) / max(by_name["bare"]),
            "mean": statistics.mean(by_name["synbench"]) / statistics.mean(by_name["bare"]),
        }
        for kind, by_name in rates.items()
    }
    return {"rates": rates, "ratio": ratio, "identical": identical}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="env steps per run (default 3000)")
    parser.add_argument("--learning-starts", type=int, default=1000, help="random steps first (default 1000)")
    parser.add_argument("--repeats", type=int, default=2, help="runs of each side (default 2)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads on both sides (default 1)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    result = compare(
        args.steps, args.learning_starts, args.repeats, args.threads, args.seed,
        log=lambda line: print(line, flush=True),
    )  # fmt: skip
    print(
        f"\n{ENV_ID}, SAC, {args.steps} steps ({args.learning_starts} random), {args.threads} torch thread(s)"
    )
    for kind, by_name in result["rates"].items():
        for name, values in by_name.items():
            print(f"{kind:4s} {name:9s} best {max(values):6.1f} steps/s, mean {statistics.mean(values):6.1f}")
        best, mean = result["ratio"][kind]["best"], result["ratio"][kind]["mean"]
        print(f"{kind:4s} ratio synbench/bare: best {best:.3f}, mean {mean:.3f} (expect >= 0.97)")
    print(f"final weights bit-identical: {result['identical']}")


if __name__ == "__main__":
    main()
