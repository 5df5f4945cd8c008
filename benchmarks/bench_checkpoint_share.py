"""What share of a paper-profile cell goes to checkpoint rollouts (SAC on HalfCheetah, this machine).

A paper cell trains 3M env steps and evaluates 30 checkpoints of 10 × 1000 deterministic rollouts with
every metric. This measures, in one process: SAC's training throughput after its warm-up
(learning_starts), and the time of one full checkpoint evaluation (rollouts + synergy + energy metrics
+ rollout file) through synbench's own evaluator code, then extrapolates to the paper cell.

    .venv/bin/python benchmarks/bench_checkpoint_share.py [--train-steps 1500] [--rollouts 10] [--steps 1000]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from synbench.api import resolve_parameters
from synbench.cells import evaluation_settings
from synbench.collector import RolloutCollector
from synbench.plugins import create_plugin_manager
from synbench.suite import Evaluation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train-steps", type=int, default=1500)
    parser.add_argument("--rollouts", type=int, default=10)
    parser.add_argument("--steps", type=int, default=1000)
    args = parser.parse_args()

    import torch
    from stable_baselines3 import SAC

    torch.set_num_threads(1)
    plugins = create_plugin_manager()
    agent = plugins.agents.get("halfcheetah")
    params = resolve_parameters(agent.parameters(), {}, "halfcheetah")
    info = agent.info(params)

    model = SAC(
        "MlpPolicy",
        agent.make_env(params),
        learning_starts=100,
        batch_size=256,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [256, 256]},
    )
    model.learn(200)  # past learning_starts: every further step does a gradient update
    started = time.perf_counter()
    model.learn(args.train_steps, reset_num_timesteps=False)
    train_sps = args.train_steps / (time.perf_counter() - started)

    class Policy:
        def act(self, obs):
            return model.predict(obs, deterministic=True)[0]

        def save(self, path):
            return None

    settings = evaluation_settings(Evaluation(rollouts=args.rollouts, steps=args.steps, seed=1), info)
    collector = RolloutCollector(agent.make_env(params), args.rollouts, args.steps, 1, info.dt)
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        batch = collector.collect(Policy())
        rollout_seconds = time.perf_counter() - started
        for metric in plugins.metrics.in_registration_order():  # the synergy analysis included
            metric.compute(batch, info, settings)
        batch.save(Path(tmp) / "r.npz")
        eval_seconds = time.perf_counter() - started

    paper_train = 3_000_000 / train_sps
    paper_eval = 30 * eval_seconds
    print(f"SAC training: {train_sps:.1f} env steps/s (1 torch thread)")
    print(
        f"one checkpoint ({args.rollouts} x {args.steps} steps): {eval_seconds:.2f} s "
        f"(rollouts {rollout_seconds:.2f} s, metrics + file {eval_seconds - rollout_seconds:.2f} s)"
    )
    print(
        f"paper cell: training {paper_train / 3600:.1f} h, 30 checkpoints {paper_eval / 60:.1f} min "
        f"-> checkpoint share {paper_eval / (paper_train + paper_eval):.2%}"
    )


if __name__ == "__main__":
    main()
