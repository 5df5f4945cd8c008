"""Cell executors: the local process pool (default) and Ray (for clusters, with the ``ray`` extra)."""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

PARENT_POLL_SECONDS = 0.2
"""How often a worker checks that its parent is alive where the OS cannot tell it (non-Linux)."""


def die_with_parent(parent_pid: int) -> None:
    """Worker initializer: end this worker as soon as the process that started it is gone.

    A worker must never outlive its ``synbench run``: once the parent is killed (SIGKILL included) its
    results-directory lock is released, and a worker still training would write checkpoints that a
    resumed run is writing too. On Linux the kernel kills the worker with the parent
    (``PR_SET_PDEATHSIG``); everywhere, a daemon thread also polls the parent pid and exits the worker
    when it changes.
    """
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if os.getppid() != parent_pid:  # the parent died before the kernel was told
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="synbench-parent-watch").start()


def threads_per_worker(workers: int, cores: int | None = None) -> int:
    """CPU threads each of ``workers`` processes may use so that workers × threads <= cores (>= 1)."""
    cores = cores or os.cpu_count() or 1
    return max(1, cores // max(1, workers))


class LocalExecutor:
    """Runs cells in this process (``workers == 1``) or in a pool of spawned processes.

    Pool workers die with this process (:func:`die_with_parent`), whatever kills it.
    """

    name = "local"
    description = "this machine: in-process for one worker, a spawn-based process pool for more"

    def map(self, function: Callable[[Any], Any], items: list[Any], workers: int) -> Iterator[Any]:
        """Apply ``function`` to each item; yields results in completion order."""
        if workers <= 1 or len(items) <= 1:
            for item in items:
                yield function(item)
            return
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(
            max_workers=min(workers, len(items)),
            mp_context=context,
            initializer=die_with_parent,
            initargs=(os.getpid(),),
        ) as pool:
            futures = [pool.submit(function, item) for item in items]
            for future in as_completed(futures):
                yield future.result()


class RayExecutor:
    """Runs cells as Ray tasks, on a local Ray instance or the cluster named by ``RAY_ADDRESS``.

    Each cell is one task holding ``job.num_threads`` CPUs (the number of torch threads the cell uses);
    at most ``workers`` cells are in flight at once. Every task writes its results into the same results
    directory, so on a multi-node cluster ``--out`` must be on storage every node sees (e.g. NFS). Needs
    the ``ray`` extra: ``pip install "synbench[ray]"``.
    """

    name = "ray"
    description = "Ray tasks: a local Ray instance, or the cluster at RAY_ADDRESS (shared --out needed)"

    def map(self, function: Callable[[Any], Any], items: list[Any], workers: int) -> Iterator[Any]:
        """Submit up to ``workers`` tasks at a time; yield results in completion order."""
        if os.environ.get("RAY_ADDRESS") == "":  # Ray rejects an empty address; empty means "local"
            del os.environ["RAY_ADDRESS"]
        try:
            import ray
        except ImportError:
            from synbench.errors import DependencyNotInstalled

            raise DependencyNotInstalled(
                'the ray executor needs Ray: run `pip install "synbench[ray]"`'
            ) from None
        if not ray.is_initialized():
            ray.init(
                address=os.environ.get("RAY_ADDRESS"),
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
        pending: list[Any] = []
        queue = list(items)
        while queue or pending:
            while queue and len(pending) < max(1, workers):
                item = queue.pop(0)
                cpus = max(1, int(getattr(item, "num_threads", 1)))
                pending.append(ray.remote(num_cpus=cpus)(function).remote(item))
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
