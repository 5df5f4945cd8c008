"""Lockstep (batched) vs one-after-another rollouts of an SB3 SAC policy on HalfCheetah, same process.

One checkpoint's evaluation: R rollouts × T steps (default 10 × 1000) with a 256×256 SAC actor, 1 torch
thread, collected both ways by synbench's own RolloutCollector, interleaved, best of N repeats each.

    .venv/bin/python benchmarks/bench_rollouts.py [--rollouts 10] [--steps 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def compare(rollouts: int = 10, steps: int = 1000, repeats: int = 3) -> dict:
    """Best-of-``repeats`` seconds of one checkpoint's rollouts collected naively and batched, interleaved."""
    import torch
    from stable_baselines3 import SAC
    from synbench_sb3.checkpoints import SB3Policy

    from synbench.execution.collector import RolloutCollector
    from synbench.plugins import create_plugin_manager

    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    agent = create_plugin_manager().agents.get("halfcheetah")
    policy = SB3Policy(SAC("MlpPolicy", agent.make_env({}), seed=0, device="cpu"), 0)
    collectors = {
        mode: RolloutCollector(
            agent.make_env({}),
            rollouts,
            steps,
            1,
            0.05,
            make_env=lambda: agent.make_env({}),
            batched=mode == "batched",
        )
        for mode in ("naive", "batched")
    }
    best = {mode: float("inf") for mode in collectors}
    batches = {}
    try:
        for _ in range(repeats):
            for mode, collector in collectors.items():
                started = time.perf_counter()
                batches[mode] = collector.collect(policy)
                best[mode] = min(best[mode], time.perf_counter() - started)
    finally:
        for collector in collectors.values():
            collector.close()
        torch.set_num_threads(previous)
    deviation = float(np.max(np.abs(batches["batched"].action - batches["naive"].action)))
    return {
        "rollouts": rollouts,
        "steps": steps,
        "repeats": repeats,
        "naive_s": round(best["naive"], 3),
        "batched_s": round(best["batched"], 3),
        "speedup": round(best["naive"] / best["batched"], 2),
        "max_action_difference": deviation,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rollouts", type=int, default=10)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(json.dumps(compare(args.rollouts, args.steps, args.repeats)))


if __name__ == "__main__":
    main()
