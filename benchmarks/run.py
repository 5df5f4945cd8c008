"""All of synbench's speed claims as ratios, each measured side by side in this one run; one JSON object.

Every entry compares two ways of doing the same work, timed in the same run (interleaved or back to
back, best-of-N or means as each benchmark script does), so the ratio means something on a shared
machine where absolute timings do not:

- ``sb3_overhead``: synbench's SAC over bare Stable-Baselines3 ``learn`` (bench_sb3_overhead.py), CPU time;
- ``sbx_sac``, ``sbx_td3``: SBX (JAX) over SB3 env steps/s, one thread each (bench_sbx.py's ``run``), or
  skipped;
- ``threads_sac``, ``threads_sbx_sac``: each algorithm's env steps/s at its ``preferred_threads`` over the
  other of 1 and 2 threads, through the plugins as a cell trains (bench_threads.py); its details also
  hold ``sbx-sac`` over ``sac`` with both at their preferred threads (``--workers 1`` on 2 cores);
- ``rollouts``: naive over batched (lockstep) rollouts of one checkpoint (bench_rollouts.py);
- ``r2_curve``: per-k scikit-learn refits over synbench's all-k SVD (bench_r2_curve.py);
- ``workers``: one 2-thread worker over ``workers="auto"``, a real SAC suite (tests/suites/sac_tiny.toml)
  through ``synbench.runner.plan_run``/``execute``, each into its own temporary results directory;
- ``ray``: the same suite, local ``auto`` over the Ray executor on a local Ray instance (or skipped);
- ``one_writer``, ``one_writer_ray``: workers writing the store themselves (the shared-storage path
  before) over the driver writing it alone, a SAC suite of checkpoint-heavy cells through the local
  pool and a local Ray instance (bench_one_writer.py); with the bytes each checkpoint sends back;
- ``checkpoint_share``: a paper cell's shares of wall time in training, rollouts, metrics and storage
  (bench_checkpoint_share.py); its ``ratio`` is the training share;
- ``checkpoint_eval``: one checkpoint's bare rollouts (a plain lockstep loop of the same SAC policy) over
  synbench's whole evaluation of it, warm, on Arm2D, Arm3D 7-DOF and HalfCheetah, with each part's
  seconds, warm and cold (bench_checkpoint_eval.py); its ``ratio`` is the smallest of the three.

Each entry: ``{"ratio": x, "expected": ">= y", "met": bool, "details": {...}}``; a benchmark that cannot
run here has ``"ratio": null, "met": null, "skipped": "<reason>"``. Plus ``machine`` (cores, load
average before and after, versions) and ``seconds``. Progress goes to stderr; stdout carries only the
JSON (what the benchmarks' libraries print is sent to stderr, file descriptor 1 included).

    .venv/bin/python benchmarks/run.py [--quick] [--only NAME ...] [--output FILE]

``--quick`` shrinks every measurement (a few minutes on two cores); ratios then carry more noise.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import statistics
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

WORKERS_SUITE = ROOT / "tests" / "suites" / "sac_tiny.toml"

SIZES: dict[str, dict[str, Any]] = {
    "full": {
        "sb3_overhead": {"steps": 3000, "learning_starts": 1000, "repeats": 2},
        "sbx": {"steps": 1500, "learning_starts": 500, "warmup": 100},
        "threads": {"steps": 600, "learning_starts": 500, "warmup": 100, "budget": 60.0},
        "rollouts": {"rollouts": 10, "steps": 1000, "repeats": 3},
        "r2_curve": {"repeats_synbench": 20, "repeats_sklearn": 3},
        "workers": {"seeds": 4, "repeats": 2},
        "ray": {"seeds": 4, "repeats": 2},
        "one_writer": {"seeds": 4, "repeats": 2, "rollout_steps": 1000},
        "checkpoint_share": {"train_steps": 1500, "warmup": 200},
        "checkpoint_eval": {"repeats": 2, "rollouts": None, "steps": None},
    },
    "quick": {
        "sb3_overhead": {"steps": 500, "learning_starts": 100, "repeats": 2},
        "sbx": {"steps": 250, "learning_starts": 100, "warmup": 50},
        "threads": {"steps": 200, "learning_starts": 100, "warmup": 50, "budget": 20.0},
        "rollouts": {"rollouts": 10, "steps": 300, "repeats": 2},
        "r2_curve": {"repeats_synbench": 5, "repeats_sklearn": 1},
        "workers": {"seeds": 4, "repeats": 1},
        "ray": {"seeds": 2, "repeats": 1},
        "one_writer": {"seeds": 2, "repeats": 1, "rollout_steps": 300},
        "checkpoint_share": {"train_steps": 300, "warmup": 200},
        "checkpoint_eval": {"repeats": 2, "rollouts": 3, "steps": 1000},
    },
}


def log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def entry(ratio: float, minimum: float, details: dict[str, Any]) -> dict[str, Any]:
    """A measured ratio against its expectation ``ratio >= minimum``."""
    return {
        "ratio": round(ratio, 4),
        "expected": f">= {minimum}",
        "met": bool(ratio >= minimum),
        "details": details,
    }


def skipped(minimum: float, reason: str) -> dict[str, Any]:
    """A benchmark that could not run here, and why."""
    return {"ratio": None, "expected": f">= {minimum}", "met": None, "skipped": reason, "details": {}}


# --- the benchmarks: each takes its sizes and returns one or more named entries -------------------------


def bench_sb3_overhead(sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    import bench_sb3_overhead

    result = bench_sb3_overhead.compare(
        sizes["steps"], sizes["learning_starts"], sizes["repeats"], threads=1, log=log
    )
    ratio = result["ratio"]
    details = {
        "env": bench_sb3_overhead.ENV_ID,
        **sizes,
        "torch_threads": 1,
        "order": "ABBA (A = synbench, B = bare)",
        "ratio_is": "mean CPU-time steps/s, synbench / bare",
        "ratios": {clock: {k: round(v, 4) for k, v in r.items()} for clock, r in ratio.items()},
        "steps_per_s": {
            clock: {side: [round(v, 1) for v in values] for side, values in by_side.items()}
            for clock, by_side in result["rates"].items()
        },
        "final_weights_identical": result["identical"],
    }
    return {"sb3_overhead": entry(ratio["cpu"]["mean"], 0.97, details)}


def bench_sbx(sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    try:
        import bench_sbx  # limits JAX to one XLA thread on import, before JAX is first used
    except Exception as exc:  # not installed, or the script is not finished
        reason = f"benchmarks/bench_sbx.py cannot be imported: {type(exc).__name__}: {exc}"
        return {f"sbx_{algo}": skipped(1.0, reason) for algo in ("sac", "td3")}
    import sbx
    import stable_baselines3 as sb3
    import torch

    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    out = {}
    try:
        for algo in ("sac", "td3"):
            rates: dict[str, list[tuple[float, float]]] = {"sb3": [], "sbx": []}
            for name in ("sb3", "sbx", "sbx", "sb3"):
                lib = sb3 if name == "sb3" else sbx
                rates[name].append(
                    bench_sbx.run(lib, algo, sizes["steps"], sizes["learning_starts"], sizes["warmup"])
                )
                log(f"sbx vs sb3, {algo}: {name} {rates[name][-1][0]:.1f} env steps/s (wall)")
            mean = {n: [statistics.fmean(r[i] for r in runs) for i in (0, 1)] for n, runs in rates.items()}
            details = {
                "env": bench_sbx.ENV_ID,
                **sizes,
                "threads": {"torch": 1, "xla_pool": bench_sbx.POOL},
                "order": "ABBA (A = sb3, B = sbx)",
                "ratio_is": "mean wall-clock env steps/s after learning_starts + warmup, sbx / sb3",
                "steps_per_s_wall": {n: round(m[0], 1) for n, m in mean.items()},
                "steps_per_s_cpu": {n: round(m[1], 1) for n, m in mean.items()},
                "ratio_cpu": round(mean["sbx"][1] / mean["sb3"][1], 4),
                "versions": {"sbx": sbx.__version__, "sb3": sb3.__version__},
            }
            out[f"sbx_{algo}"] = entry(mean["sbx"][0] / mean["sb3"][0], 1.0, details)
    finally:
        torch.set_num_threads(previous)
    return out


def bench_threads(sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    import bench_threads

    from synbench.execution.executors import preferred_threads
    from synbench.plugins import create_plugin_manager

    try:
        import sbx  # noqa: F401
    except ImportError as exc:
        reason = f"sbx is not installed: {exc}"
        return {"threads_sac": skipped(1.0, reason), "threads_sbx_sac": skipped(1.0, reason)}
    result = bench_threads.compare(**sizes, log=log)
    algorithms = create_plugin_manager().algorithms
    preferred = {name: preferred_threads(algorithms.get(name)) for name in bench_threads.ALGORITHMS}
    out = {}
    for name in bench_threads.ALGORITHMS:
        rates = result[name]
        best, other = str(preferred[name]), "2" if preferred[name] == 1 else "1"
        details = {
            **sizes,
            "agent": "halfcheetah (synbench), thesis hyperparameters but learning_starts",
            "preferred_threads": preferred[name],
            "order": "ABBA (A = 1 thread, B = 2 threads), each in a fresh process",
            "ratio_is": f"mean wall-clock env steps/s at {best} threads / at {other}",
            "steps_per_s": rates,
            "ratio_cpu": round(rates[best]["cpu"] / rates[other]["cpu"], 4),
        }
        ratio = rates[best]["wall"] / rates[other]["wall"]
        out[f"threads_{name.replace('-', '_')}"] = entry(ratio, 1.0, details)
    at_preferred = {name: result[name][str(preferred[name])]["wall"] for name in bench_threads.ALGORITHMS}
    out["threads_sbx_sac"]["details"]["sbx_sac_over_sac_at_preferred_threads"] = round(
        at_preferred["sbx-sac"] / at_preferred["sac"], 4
    )
    out["threads_sbx_sac"]["details"]["loadavg_1m_before_after"] = [
        round(result["load1_before"], 2),
        round(result["load1_after"], 2),
    ]
    return out


def bench_rollouts(sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    import bench_rollouts

    result = bench_rollouts.compare(sizes["rollouts"], sizes["steps"], sizes["repeats"])
    details = {
        **result,
        "ratio_is": "best-of-N seconds, naive / batched",
        "policy": "SB3 SAC 256x256, 1 thread",
    }
    return {"rollouts": entry(result["naive_s"] / result["batched_s"], 3.0, details)}


def bench_r2_curve(sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    import bench_r2_curve

    rows = bench_r2_curve.compare(sizes["repeats_synbench"], sizes["repeats_sklearn"])
    ours, theirs = sum(r["synbench_s"] for r in rows), sum(r["sklearn_s"] for r in rows)
    details = {
        **sizes,
        "ratio_is": "best-of-N seconds of both variants, per-k scikit-learn refits / synbench all-k SVD",
        "data": f"{bench_r2_curve.CHECKPOINTS} checkpoints x ({bench_r2_curve.ROLLOUTS}, "
        f"{bench_r2_curve.STEPS * bench_r2_curve.JOINTS}) matrices, k = 1..{bench_r2_curve.K}",
        "variants": {
            r["variant"]: {
                "synbench_ms": round(r["synbench_s"] * 1e3, 3),
                "sklearn_ms": round(r["sklearn_s"] * 1e3, 2),
                "ratio": round(r["sklearn_s"] / r["synbench_s"], 2),
                "max_abs_diff": r["max_abs_diff"],
            }
            for r in rows
        },
    }
    return {"r2_curve": entry(theirs / ours, 50.0, details)}


def run_suite_once(seeds: int, workers: int | str, threads: int | None, executor: str = "local") -> float:
    """Wall seconds of ``execute`` for the workers suite with ``seeds`` seeds, into a fresh directory."""
    from synbench.runner import execute, plan_run

    with tempfile.TemporaryDirectory(prefix="synbench-bench-") as tmp:
        plan = plan_run(WORKERS_SUITE, seeds=seeds, out=Path(tmp) / "out")
        started = time.perf_counter()
        outcomes = execute(plan, workers=workers, threads=threads, executor=executor, save_models=False)
        seconds = time.perf_counter() - started
    failed = [o for o in outcomes if o.status != "done"]
    if failed:
        raise RuntimeError(f"{len(failed)} cell(s) failed: {failed[0].error}")
    return seconds


def _restore_threads() -> None:
    import torch

    torch.set_num_threads(1)


def bench_workers(sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    from synbench.execution.executors import available_cores, worker_plan

    seeds, repeats = sizes["seeds"], sizes["repeats"]
    times: dict[str, list[float]] = {"one_worker_2_threads": [], "auto": []}
    order = [
        name
        for r in range(repeats)
        for name in (("one_worker_2_threads", "auto")[:: 1 if r % 2 == 0 else -1])
    ]
    for name in order:
        if name == "auto":
            seconds = run_suite_once(seeds, "auto", None)
        else:
            seconds = run_suite_once(seeds, 1, 2)  # in this process, torch with 2 threads
            _restore_threads()
        times[name].append(seconds)
        log(f"workers: {name} {seconds:.1f} s")
    auto = worker_plan("auto", seeds)
    details = {
        "suite": f"{WORKERS_SUITE.relative_to(ROOT)} with {seeds} seeds ({seeds} cells)",
        "repeats": repeats,
        "order": "ABBA (A = 1 worker x 2 threads, B = auto)" if repeats > 1 else "A then B",
        "ratio_is": "best seconds, one 2-thread worker / workers='auto' (1 thread each)",
        "auto_plan": {"workers": auto.workers, "threads": auto.threads, "cores": available_cores()},
        "seconds": {k: [round(v, 2) for v in vs] for k, vs in times.items()},
        "includes": "execute() only: the spawned workers' start-up (imports) and the store writes included",
    }
    ratio = min(times["one_worker_2_threads"]) / min(times["auto"])
    return {"workers": entry(ratio, 1.8, details)}


def bench_ray(sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    try:
        import ray
    except ImportError as exc:
        return {"ray": skipped(0.9, f"ray is not installed: {exc}")}
    seeds, repeats = sizes["seeds"], sizes["repeats"]
    local = []
    for _ in range(repeats):
        local.append(run_suite_once(seeds, "auto", None))
        log(f"ray: local auto {local[-1]:.1f} s")
    address = os.environ.get("RAY_ADDRESS") or None
    started = time.perf_counter()
    try:  # "local": never the cluster that `ray start` last recorded in Ray's temp directory
        ray.init(
            address=address or "local", include_dashboard=False, log_to_driver=False, configure_logging=False
        )
    except Exception as exc:
        return {"ray": skipped(0.9, f"Ray could not start: {type(exc).__name__}: {exc}")}
    init_s = time.perf_counter() - started
    remote = []
    try:
        resources = {k: v for k, v in ray.cluster_resources().items() if k in ("CPU", "memory")}
        for _ in range(repeats):
            remote.append(run_suite_once(seeds, "auto", None, executor="ray"))
            log(f"ray: ray executor {remote[-1]:.1f} s")
    finally:
        ray.shutdown()
    details = {
        "suite": f"{WORKERS_SUITE.relative_to(ROOT)} with {seeds} seeds ({seeds} cells)",
        "repeats": repeats,
        "ratio_is": "best seconds, local workers='auto' / Ray executor workers='auto' (Ray already started)",
        "ray_address": address or "a local Ray instance started here",
        "ray_init_s": round(init_s, 2),
        "ratio_including_ray_init": round(min(local) / (min(remote) + init_s), 4),
        "cluster_resources": resources,
        "seconds": {"local": [round(v, 2) for v in local], "ray": [round(v, 2) for v in remote]},
        "ray_version": ray.__version__,
    }
    return {"ray": entry(min(local) / min(remote), 0.9, details)}


def bench_one_writer(sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    import bench_one_writer

    sizes = {**sizes, "workers": 2}
    local = bench_one_writer.compare("local", **sizes, log=log)
    local["transport"] = bench_one_writer.transport_cost()
    entries = {"one_writer": entry(local.pop("ratio"), 0.95, local)}
    ray = bench_one_writer.start_local_ray()
    if ray is None:
        return {**entries, "one_writer_ray": skipped(0.95, "ray is not installed")}
    try:
        remote = bench_one_writer.compare("ray", **sizes, log=log)
    finally:
        ray.shutdown()
    return {**entries, "one_writer_ray": entry(remote.pop("ratio"), 0.95, remote)}


def bench_checkpoint_share(sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    import bench_checkpoint_share

    result = bench_checkpoint_share.measure(sizes["train_steps"], sizes["warmup"], log=log)
    details = {**result, "ratio_is": "the training share of the paper cell's wall time (expected >= 0.9)"}
    return {"checkpoint_share": entry(result["shares"]["training"], 0.9, details)}


def bench_checkpoint_eval(sizes: dict[str, Any]) -> dict[str, dict[str, Any]]:
    import bench_checkpoint_eval

    result = bench_checkpoint_eval.compare(
        repeats=sizes["repeats"], rollouts=sizes["rollouts"], steps=sizes["steps"], log=log
    )
    ratios = {name: case["ratio_warm_median"] for name, case in result["cases"].items()}
    details = {
        **result,
        "ratio_is": "the smallest over the cases of bare rollout seconds / warm evaluation seconds, medians "
        "of the runs (>= 1/1.5: the warm evaluation at most 1.5 × the bare rollouts)",
        "warm_over_bare": ratios,
    }
    return {"checkpoint_eval": entry(min(1.0 / r for r in ratios.values()), round(1 / 1.5, 4), details)}


BENCHMARKS: dict[str, Callable[[dict[str, Any]], dict[str, dict[str, Any]]]] = {
    "r2_curve": bench_r2_curve,
    "rollouts": bench_rollouts,
    "sb3_overhead": bench_sb3_overhead,
    "sbx": bench_sbx,
    "threads": bench_threads,
    "workers": bench_workers,
    "ray": bench_ray,
    "one_writer": bench_one_writer,
    "checkpoint_share": bench_checkpoint_share,
    "checkpoint_eval": bench_checkpoint_eval,
}
EXPECTED = {
    "r2_curve": 50.0,
    "rollouts": 3.0,
    "sb3_overhead": 0.97,
    "workers": 1.8,
    "ray": 0.9,
    "one_writer": 0.95,
    "checkpoint_eval": round(1 / 1.5, 4),
}


# --- the report -----------------------------------------------------------------------------------------


def machine() -> dict[str, Any]:
    from synbench.execution.executors import available_cores

    versions = {"python": platform.python_version()}
    for module in ("torch", "stable_baselines3", "numpy", "mujoco", "sklearn", "ray", "jax", "sbx"):
        try:
            versions[module] = __import__(module).__version__
        except Exception:  # not installed (or broken): the version is simply not reported
            versions[module] = None
    return {
        "cores": available_cores(),
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "versions": versions,
    }


def build_report(
    sizes: dict[str, dict[str, Any]],
    benchmarks: dict[str, Callable[[dict[str, Any]], dict[str, dict[str, Any]]]] | None = None,
    profile: str = "custom",
) -> dict[str, Any]:
    """Run each benchmark in order and collect its entries; a benchmark that raises is recorded as skipped."""
    benchmarks = BENCHMARKS if benchmarks is None else benchmarks
    load_before = os.getloadavg()
    started = time.perf_counter()
    results: dict[str, Any] = {}
    timings: dict[str, float] = {}
    for name, function in benchmarks.items():
        log(f"--- {name}")
        begun = time.perf_counter()
        try:
            results.update(function(sizes[name]))
        except Exception as exc:
            log(traceback.format_exc())
            results[name] = skipped(EXPECTED.get(name, 0.0), f"failed: {type(exc).__name__}: {exc}")
        timings[name] = round(time.perf_counter() - begun, 1)
    info = machine()
    info["loadavg_before"] = [round(x, 2) for x in load_before]
    info["loadavg_after"] = [round(x, 2) for x in os.getloadavg()]
    return {
        "profile": profile,
        "machine": info,
        "results": results,
        "seconds": {"total": round(time.perf_counter() - started, 1), **timings},
        "not_met": sorted(k for k, v in results.items() if v["met"] is False),
        "skipped": sorted(k for k, v in results.items() if v["met"] is None),
    }


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[int]:
    """Send file descriptor 1 (and ``sys.stdout``) to stderr; yields a descriptor of the real stdout."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        with contextlib.redirect_stdout(sys.stderr):
            yield saved
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes: a few minutes on two cores")
    parser.add_argument("--only", nargs="+", choices=list(BENCHMARKS), help="run only these benchmarks")
    parser.add_argument("--output", type=Path, help="also write the JSON to this file")
    args = parser.parse_args(argv)
    profile = "quick" if args.quick else "full"
    chosen = {name: BENCHMARKS[name] for name in (args.only or BENCHMARKS)}
    with stdout_to_stderr():
        report = build_report(SIZES[profile], chosen, profile)
    text = json.dumps(report, indent=2)
    if args.output:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(text + "\n")
    print(text, flush=True)


if __name__ == "__main__":
    main()
