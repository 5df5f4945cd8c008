"""What it costs that only the driver writes the store: the one-writer path against workers that write it.

The same suite, in the same process, back to back (A B B A with two repeats):

- ``driver``: ``synbench.runner.execute`` as ``synbench run`` does it: every worker sends each checkpoint
  (its rows, its rollout file, its model file) to this process, which alone writes the store;
- ``workers``: the path before it, reconstructed from the same parts: each worker opens the store itself
  and writes its own cell's rows and files (SQLite in WAL mode, concurrent writers; a shared ``--out``).

Both through the local process pool and, where Ray is installed, a local Ray instance (started once,
outside the timings). The suite is SAC on HalfCheetah with the paper profile's evaluation (10 rollouts of
1000 steps per checkpoint) and a model file per checkpoint, and little training: the checkpoints, and so
what they send, weigh as much as they can against the cells' time. Also measured: the bytes one
checkpoint sends back (its pickled message; Ray serialises the same object).

    .venv/bin/python benchmarks/bench_one_writer.py [--seeds 4] [--repeats 2] [--no-ray]
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import resource
import statistics
import sys
import tempfile
import time
from functools import partial
from pathlib import Path
from typing import Any

from synbench.execution.cell_messages import CheckpointDone
from synbench.execution.cell_runner import CellJob, run_cell
from synbench.execution.recorder import RunRecorder
from synbench.plugins import create_plugin_manager
from synbench.runner import execute, plan_run, selected_metrics
from synbench.store import CheckpointRecord, StoreWriter

HERE = Path(__file__).resolve().parent

SUITE = """
seeds = 4

[suite]
name = "one-writer"

[[agents]]
name = "halfcheetah"

[algorithms.sac]
hyperparameters = { learning_starts = 100, batch_size = 64 }

[training]
steps = 400
checkpoint_every = 200
keep_models = "all"

[evaluation]
rollouts = 10
steps = ROLLOUT_STEPS
"""


def _write_own_cell(work: tuple[CellJob, str]) -> str:
    """The path before the one writer, in a worker: open the store and write this cell into it."""
    job, root = work
    writer = StoreWriter.open(Path(root))
    try:
        recorder = RunRecorder(writer, [job.cell])
        run_cell(job, recorder.record)
        return recorder.finish()[0].status
    finally:
        writer.close()


def run_workers_write(suite: Path, seeds: int, out: Path, executor: str, workers: int) -> float:
    """Seconds of the suite with every worker writing its own cell into ``out`` (the old, shared path)."""
    plugins = create_plugin_manager()
    plan = plan_run(suite, seeds=seeds, out=out, plugins=plugins)
    started = time.perf_counter()
    metric_names = selected_metrics(plan.suite, plugins)
    writer = StoreWriter.open(out)
    writer.start_run(
        {**plan.suite.model_dump(mode="json"), "cells": [c.id for c in plan.cells]},
        {},
        [c.as_dict() for c in plan.cells],
        plugins.metric_table(metric_names).as_dict(),
    )
    writer.close()
    jobs = [
        (CellJob(c, metric_names, 1, True, plugins.selection, c.keep_models), str(out)) for c in plan.to_run
    ]
    statuses = list(plugins.executors.get(executor).map(_write_own_cell, jobs, workers))
    seconds = time.perf_counter() - started
    if statuses != ["done"] * len(jobs):
        raise RuntimeError(f"cells failed on the workers-write path: {statuses}")
    return seconds


def run_driver_writes(
    suite: Path, seeds: int, out: Path, executor: str, workers: int
) -> tuple[float, list[dict[str, int]]]:
    """Seconds of ``execute`` (the one writer), and the bytes of each checkpoint it received.

    Each checkpoint's bytes: ``message`` (pickled, all of it), ``rollout_file`` and ``model_file``.
    """
    sizes: list[dict[str, int]] = []
    original = RunRecorder.record

    def counting(self: RunRecorder, message: Any) -> None:
        if isinstance(message, CheckpointDone):
            files = {"rollout_file": message.record.rollout_file, "model_file": message.record.model_file}
            sizes.append(
                {
                    "message": len(pickle.dumps(message, protocol=5)),
                    **{kind: len(message.files[name]) if name else 0 for kind, name in files.items()},
                }
            )
        original(self, message)

    plan = plan_run(suite, seeds=seeds, out=out)
    RunRecorder.record = counting  # type: ignore[method-assign]
    try:
        started = time.perf_counter()
        outcomes = execute(plan, workers=workers, threads=1, executor=executor)
        seconds = time.perf_counter() - started
    finally:
        RunRecorder.record = original  # type: ignore[method-assign]
    if [o.status for o in outcomes] != ["done"] * len(plan.to_run):
        raise RuntimeError(f"cells failed on the driver path: {[o.error for o in outcomes]}")
    return seconds, sizes


def _cpu_seconds() -> float:
    """CPU seconds (user + system) of this process and of its children that have ended (pool workers)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def compare(
    executor: str, seeds: int, repeats: int, workers: int, rollout_steps: int = 1000, log=print
) -> dict[str, Any]:
    """Both paths on one executor, A B B A: best seconds of each, the ratio, bytes per checkpoint.

    With the local pool also the CPU seconds of each run (this process and its pool workers), which a
    busy machine disturbs far less than wall time; Ray's workers are not children of this process.
    """
    times: dict[str, list[float]] = {"driver": [], "workers": []}
    cpu: dict[str, list[float]] = {"driver": [], "workers": []}
    sizes: list[dict[str, int]] = []
    with tempfile.TemporaryDirectory(prefix="synbench-one-writer-") as tmp:
        suite = Path(tmp) / "one-writer.toml"
        suite.write_text(SUITE.replace("ROLLOUT_STEPS", str(rollout_steps)))
        for index in range(2 * repeats):
            name = ("driver", "workers", "workers", "driver")[index % 4]
            out = Path(tmp) / f"{name}-{index}"
            before = _cpu_seconds()
            if name == "driver":
                seconds, sizes = run_driver_writes(suite, seeds, out, executor, workers)
            else:
                seconds = run_workers_write(suite, seeds, out, executor, workers)
            times[name].append(seconds)
            cpu[name].append(_cpu_seconds() - before)
            log(f"one_writer: {executor} {name} writes {seconds:.1f} s")
    return {
        "executor": executor,
        "suite": f"SAC on HalfCheetah, {seeds} cells, 2 checkpoints of 10 x {rollout_steps} rollouts + model",
        "ratio": min(times["workers"]) / min(times["driver"]),
        "ratio_is": "best seconds, workers write the store / the driver writes it (>= 1: no cost)",
        "seconds": {k: [round(v, 2) for v in vs] for k, vs in times.items()},
        "load_average_1min": round(os.getloadavg()[0], 2),
        "checkpoint_bytes": {
            kind: {
                "mean": round(statistics.fmean(s[kind] for s in sizes)),
                "max": max(s[kind] for s in sizes),
            }
            for kind in ("message", "rollout_file", "model_file")
        }
        | {"checkpoints": len(sizes)},
    } | (
        {"cpu_seconds": {k: [round(v, 1) for v in vs] for k, vs in cpu.items()}}
        if executor == "local"
        else {}
    )


def _emit_copies(work: tuple[CheckpointDone, int], emit: Any) -> None:
    """A pool task that emits ``count`` copies of one checkpoint message (for :func:`transport_cost`)."""
    message, count = work
    for _ in range(count):
        emit(message)


def _write(writer: StoreWriter, message: CheckpointDone) -> None:
    writer.add_checkpoint(message.cell_id, message.record, message.files)


def transport_cost(
    count: int = 50, rollout_bytes: int = 991_050, model_bytes: int = 3_236_808
) -> dict[str, Any]:
    """Seconds per checkpoint that the one writer adds: through a pool worker to the driver, then written.

    A checkpoint message of the measured size (random bytes: the transport copies, never compresses)
    goes ``count`` times from a spawned pool worker to this process, which writes it (files and rows);
    against writing the same ``count`` checkpoints directly (what each worker did before). The pool's
    start-up is measured with zero messages and taken off.
    """
    import random

    from synbench.execution.executors import LocalExecutor

    rng = random.Random(0)
    files = {
        "cells/c/rollouts/1.npz": rng.randbytes(rollout_bytes),
        "cells/c/models/1.zip": rng.randbytes(model_bytes),
    }
    record = CheckpointRecord(
        1, (0, 10), False, None, {"sa": 1.0}, {"spatiotemporal_r2": [0.5] * 9}, None, None, 0.1
    )
    message = CheckpointDone("c", "a", record, files)
    cell = {
        "id": "c",
        "agent": "a",
        "agent_label": "a",
        "agent_params": {},
        "algorithm": "x",
        "hyperparameters": {},
    }
    seconds: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="synbench-transport-") as tmp:
        for name, messages in (("pool_startup", 0), ("through_the_driver", count), ("direct", count)):
            writer = StoreWriter.open(Path(tmp) / name)
            writer.start_run({"profile": None}, {}, [{**cell, "seed": 0}])
            started = time.perf_counter()
            if name == "direct":
                for _ in range(messages):
                    writer.add_checkpoint("c", message.record, message.files)
            else:
                work = [(message, messages // 2), (message, messages - messages // 2)]
                LocalExecutor().stream(_emit_copies, work, 2, partial(_write, writer))
            seconds[name] = time.perf_counter() - started
            writer.close()
    extra = (seconds["through_the_driver"] - seconds["pool_startup"] - seconds["direct"]) / count
    return {
        "checkpoints": count,
        "message_bytes": len(pickle.dumps(message, protocol=5)),
        "seconds": {k: round(v, 3) for k, v in seconds.items()},
        "direct_write_s_per_checkpoint": round(seconds["direct"] / count, 4),
        "extra_s_per_checkpoint": round(extra, 4),
    }


def start_local_ray() -> Any:
    """A local Ray instance whose workers can import this module; ``None`` where Ray is not installed."""
    try:
        import ray
    except ImportError:
        return None
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(HERE), os.environ.get("PYTHONPATH")]))
    ray.init(address="local", include_dashboard=False, log_to_driver=False, configure_logging=False)
    return ray


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4, help="cells (one per seed; default 4)")
    parser.add_argument("--repeats", type=int, default=2, help="A B B A blocks of two runs (default 2)")
    parser.add_argument("--workers", type=int, default=2, help="cells at once (default 2)")
    parser.add_argument("--rollout-steps", type=int, default=1000, help="steps of each of the 10 rollouts")
    parser.add_argument("--no-ray", action="store_true", help="only the local process pool")
    parser.add_argument(
        "--transport-only", action="store_true", help="only the per-checkpoint transport cost"
    )
    args = parser.parse_args()
    log = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
    sizes = (args.seeds, args.repeats, args.workers, args.rollout_steps)
    results = {"transport": transport_cost()}
    log(f"one_writer: transport {results['transport']}")
    if args.transport_only:
        print(json.dumps(results, indent=2))
        return
    results["local"] = compare("local", *sizes, log=log)
    ray = None if args.no_ray else start_local_ray()
    if ray is not None:
        try:
            results["ray"] = compare("ray", *sizes, log=log)
        finally:
            ray.shutdown()
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
