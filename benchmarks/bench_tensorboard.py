"""What ``synbench run --tensorboard`` costs: the same run with and without event files, in one process.

The arm_pd suite's smoke profile (PD and SAC on three Arm3D tasks, 2 seeds, 12 cells), run A B B A
through ``synbench.runner.execute`` with ``--workers 2`` semantics, into fresh temporary directories;
prints the wall seconds of each run and the ratio with/without (medians).

    .venv/bin/python benchmarks/bench_tensorboard.py [--repeats 2]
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


def one(tensorboard: bool, plugins) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        plan = plan_run(SUITE, profile="smoke", out=Path(tmp) / "out", plugins=plugins)
        started = time.perf_counter()
        execute(plan, workers=2, plugins=plugins, log_dir=Path(tmp) / "tb" if tensorboard else None)
        return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    plugins = create_plugin_manager()
    seconds: dict[str, list[float]] = {"without": [], "with": []}
    for _ in range(args.repeats):
        for tensorboard in (False, True, True, False):
            seconds["with" if tensorboard else "without"].append(one(tensorboard, plugins))
    medians = {k: statistics.median(v) for k, v in seconds.items()}
    print(json.dumps({"seconds": seconds, "ratio_with_over_without": medians["with"] / medians["without"]}))


if __name__ == "__main__":
    main()
