"""Env steps per second: synbench/HalfCheetah-v0 against Gymnasium's HalfCheetah-v5, in one process.

Both envs are made with ``gymnasium.make`` (same wrappers: TimeLimit, OrderEnforcing, PassiveEnvChecker)
and driven with the same pre-drawn random actions; repeats are interleaved so that drift in the machine's
speed hits both alike. synbench's env does more per step (substep-by-substep stepping, exact mechanical
work, the signal dict), so the ratio is the price of the signals; the target is within 10 %.

The median of the per-pair ratios and the best-against-best ratio are printed: on a shared machine the
best run of each is the least disturbed by other load.

Run: ``.venv/bin/python benchmarks/bench_agent_steps.py [--steps 3000] [--repeats 15]``
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
import warnings

import gymnasium
import numpy as np
import synbench_mujoco  # noqa: F401  (registers synbench/HalfCheetah-v0)


def steps_per_second(env: gymnasium.Env, actions: np.ndarray, seed: int) -> float:
    env.reset(seed=seed)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return len(actions) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="env steps per timed run")
    parser.add_argument("--repeats", type=int, default=15, help="interleaved timed runs per env")
    args = parser.parse_args()

    # Gymnasium's XML uses the deprecated settotalmass: silence the warning, and let MuJoCo write its
    # MUJOCO_LOG.TXT into a temporary folder rather than the working directory.
    cwd = os.getcwd()
    with warnings.catch_warnings(), tempfile.TemporaryDirectory() as scratch:
        warnings.simplefilter("ignore")
        os.chdir(scratch)
        try:
            envs = {
                "synbench/HalfCheetah-v0": gymnasium.make("synbench/HalfCheetah-v0"),
                "HalfCheetah-v5": gymnasium.make("HalfCheetah-v5"),
            }
        finally:
            os.chdir(cwd)
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(args.steps, 6)).astype(np.float32)
    for env in envs.values():  # warm-up (and the env checker's first-step checks)
        steps_per_second(env, actions[:500], seed=0)

    rates: dict[str, list[float]] = {name: [] for name in envs}
    for repeat in range(args.repeats):
        order = list(envs) if repeat % 2 == 0 else list(reversed(envs))
        for name in order:
            rates[name].append(steps_per_second(envs[name], actions, seed=repeat))

    names = list(envs)
    pair_ratios = [ours / theirs for ours, theirs in zip(rates[names[0]], rates[names[1]], strict=True)]
    for name, values in rates.items():
        print(
            f"{name:<26} median {statistics.median(values):>7.0f} steps/s, best {max(values):>7.0f} "
            f"(worst {min(values):.0f}; {len(values)} runs of {args.steps} steps)"
        )
    best = max(rates[names[0]]) / max(rates[names[1]])
    print(
        f"ratio synbench / gymnasium: {statistics.median(pair_ratios):.3f} (median of interleaved pairs), "
        f"{best:.3f} (best against best)"
    )


if __name__ == "__main__":
    main()
