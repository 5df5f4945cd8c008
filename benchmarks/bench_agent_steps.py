"""Env steps per second of every synbench agent against Gymnasium's HalfCheetah-v5, in one process.

Part 1 times synbench/HalfCheetah-v0 against HalfCheetah-v5 head to head (the 10 % target). Part 2 times
each agent and main variant (``--all``, the default) relative to HalfCheetah-v5 timed in the same loop.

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
import synbench_mujoco  # noqa: F401  (registers the synbench/* ids)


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
    parser.add_argument("--only-halfcheetah", action="store_true", help="skip the per-agent table")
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
    if not args.only_halfcheetah:
        every_agent(envs["HalfCheetah-v5"], args.steps, repeats=3)


AGENT_VARIANTS = (
    ("synbench/HalfCheetah-v0", {}),
    ("synbench/HalfCheetah-v0", {"dof": 2}),
    ("synbench/HalfCheetah-v0", {"task": "squat"}),
    ("synbench/FullCheetah-v0", {}),
    ("synbench/FullCheetah-v0", {"body": "heavy", "gait": "trot", "target_speed": 3.0}),
    ("synbench/Arm2D-v0", {"dof": 2}),
    ("synbench/Arm2D-v0", {"dof": 8}),
    ("synbench/Arm3D-v0", {"dof": 3, "task": "line"}),
    ("synbench/Arm3D-v0", {"dof": 7}),
    ("synbench/Ant-v0", {}),
    ("synbench/Ant-v0", {"task": "squat", "limbs": "redundant"}),
)


def every_agent(reference: gymnasium.Env, steps: int, repeats: int) -> None:
    """Best-of-``repeats`` steps/s of each agent variant, next to the reference timed just before it."""
    ref_actions = np.random.default_rng(1).uniform(-1.0, 1.0, size=(steps, 6)).astype(np.float32)
    print(f"\n{'agent':<26} {'params':<48} {'steps/s':>8}  vs HalfCheetah-v5")
    for env_id, params in AGENT_VARIANTS:
        env = gymnasium.make(env_id, **params)
        actions = np.random.default_rng(1).uniform(-1.0, 1.0, size=(steps, *env.action_space.shape))
        steps_per_second(env, actions[:200], seed=0)
        ours = max(steps_per_second(env, actions, seed=r) for r in range(repeats))
        theirs = max(steps_per_second(reference, ref_actions, seed=r) for r in range(repeats))
        print(f"{env_id:<26} {params!s:<48} {ours:>8.0f}  {ours / theirs:.2f}")


if __name__ == "__main__":
    main()
