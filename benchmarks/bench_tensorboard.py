"""What ``synbench run --tensorboard`` costs: the same run with and without event files, in one process.

Two cases, each run A B B A through ``synbench.runner.execute`` with ``--workers 2`` semantics, into
fresh temporary directories; prints the wall seconds of each run and the ratio with/without (medians):

- ``arm_pd``: the arm_pd suite's smoke profile (PD and SAC on three Arm3D tasks, 2 seeds, 12 cells): the
  per-checkpoint metrics, no training episode ends (600 steps of 1,000-step episodes);
- ``episodes``: SAC on Gymnasium's InvertedPendulum-v5 for 3,000 env steps, 2 seeds, whose episodes end
  every few steps while it learns: hundreds of logged episodes and SB3 log writes (``log_interval = 1``
  when logging), the worst case of the training log.

    .venv/bin/python benchmarks/bench_tensorboard.py [--repeats 2] [--case arm_pd|episodes]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from synbench.plugins import create_plugin_manager
from synbench.runner import execute, plan_run

SUITE = Path(__file__).resolve().parents[1] / "suites" / "arm_pd.toml"
EPISODES_SUITE = """
seeds = 2
[suite]
name = "bench-episodes"
description = "SAC on InvertedPendulum, whose training episodes are short"
[[agents]]
name = "gymnasium"
label = "IP"
params = { id = "InvertedPendulum-v5", window_start = 0, window_length = 20 }
[algorithms.sac]
hyperparameters = { learning_starts = 100, batch_size = 64 }
[training]
steps = 3000
checkpoint_every = 1000
[evaluation]
rollouts = 3
steps = 40
"""


def one(tensorboard: bool, plugins, case: str) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        if case == "episodes":
            suite, profile = Path(tmp) / "episodes.toml", None
            suite.write_text(EPISODES_SUITE)
        else:
            suite, profile = SUITE, "smoke"
        plan = plan_run(suite, profile=profile, out=Path(tmp) / "out", plugins=plugins)
        started = time.perf_counter()
        execute(plan, workers=2, plugins=plugins, log_dir=Path(tmp) / "tb" if tensorboard else None)
        return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--case", choices=("arm_pd", "episodes"), default="arm_pd")
    args = parser.parse_args()
    plugins = create_plugin_manager()
    seconds: dict[str, list[float]] = {"without": [], "with": []}
    for _ in range(args.repeats):
        for tensorboard in (False, True, True, False):
            seconds["with" if tensorboard else "without"].append(one(tensorboard, plugins, args.case))
    medians = {k: statistics.median(v) for k, v in seconds.items()}
    ratio = medians["with"] / medians["without"]
    print(json.dumps({"case": args.case, "seconds": seconds, "ratio_with_over_without": ratio}))


if __name__ == "__main__":
    main()
