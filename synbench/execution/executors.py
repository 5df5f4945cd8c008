"""Cell executors: where cells run, and how their messages come back to the driver.

The local executor runs cells in this process or a pool of spawned processes; the Ray executor
(:mod:`synbench.execution.ray_executor`) runs them as Ray tasks. Both carry every message a cell emits back to
the ``synbench run`` process while the cell runs (:meth:`LocalExecutor.stream`), which alone writes the store.

An executor's contract (``synbench.Executor``, docs/plugins.md) is ``map(function, items, workers)``; the
optional ``stream(function, items, workers, deliver)`` streams each cell's messages as they are made, and
the optional ``session()`` connects to the executor's resources before anything is written.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
import queue
import signal
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, NamedTuple

from synbench.errors import PluginError

PARENT_POLL_SECONDS = 0.2
"""How often a worker checks that its parent is alive where the OS cannot tell it (non-Linux)."""

_STOPPERS: dict[int, Callable[[], None]] = {}
_STOPPERS_LOCK = threading.Lock()


def stop_all() -> None:
    """Stop the work every executor has in flight (Ctrl-C, SIGTERM): called before the process exits.

    The CLI ends an interrupted run with ``os._exit``, which runs no ``finally`` and no ``atexit``; work
    that does not die with this process by itself (Ray tasks) is cancelled here. Never raises.
    """
    with _STOPPERS_LOCK:
        stoppers = list(_STOPPERS.values())
        _STOPPERS.clear()
    for stop in reversed(stoppers):  # the latest first: a map's tasks before the session they run in
        with contextlib.suppress(Exception):  # best effort on the way out
            stop()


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


AUTO = "auto"
"""``--workers auto`` / ``execute(workers="auto")``: as many workers as cores and cells allow."""


class WorkerPlan(NamedTuple):
    """How many cells run at once and how many CPU threads each may use (see :func:`worker_plan`)."""

    workers: int
    threads: int


def available_cores() -> int:
    """CPU cores this process may run on (at least 1).

    Its affinity mask where the OS has one (taskset, Slurm cpusets), else ``os.cpu_count()``.
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def worker_plan(
    requested: int | str | None, cells: int, cores: int | None = None, threads: int | None = None
) -> WorkerPlan:
    """Workers and torch/JAX threads per worker for a run of ``cells`` cells on ``cores`` cores.

    ``requested`` is ``"auto"`` (or ``None``): ``min(cores, cells)`` workers, at least 1; or a number of
    workers (>= 1), used as given. Each worker gets ``threads`` CPU threads (>= 1), by default **one**;
    :func:`cell_threads` then gives each cell its algorithm's preferred thread count where ``threads``
    was not given and the cores allow it.

    Why one thread per process, and as many processes as cores: the algorithms here train small MLPs
    at batch sizes where an intra-op thread pool buys little, and a pool of spinning threads collapses
    as soon as anything else wants the cores. Measured on a 2-core machine: the old policy (``--workers
    1`` gave its cell ``cores // workers`` = 2 threads) trained an Arm2D SAC cell at ≈ 5 env steps/s next
    to two other busy processes, while ``--workers 2`` with 1 thread each ran ≈ 36 env steps/s per cell
    under the same load; unloaded, 2 processes × 2 threads gave 16 env steps/s combined against 168
    with 1 thread each. So cells, not threads, are what a run spreads over the cores.

    Workers × threads above ``cores`` is allowed (the caller warns: see :func:`oversubscribed`).

    Raises:
        ValueError: ``requested`` is neither ``"auto"`` nor an integer >= 1, or ``threads`` < 1.
    """
    cores = cores if cores is not None else available_cores()
    if threads is None:
        threads = 1
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads per worker must be an integer >= 1 (got {threads!r})")
    if requested is None or requested == AUTO:
        return WorkerPlan(max(1, min(max(1, cores), cells)), threads)
    if isinstance(requested, str) and requested.strip().isdigit():
        requested = int(requested)
    if isinstance(requested, bool) or not isinstance(requested, int) or requested < 1:
        raise ValueError(f"workers must be 'auto' or an integer >= 1 (got {requested!r})")
    return WorkerPlan(requested, threads)


def preferred_threads(algorithm: object) -> int:
    """The CPU threads at which ``algorithm`` trains one cell fastest (its ``preferred_threads``; default 1).

    Raises:
        PluginError: the algorithm declares something other than an integer >= 1 (a plugin's bug).
    """
    preferred = getattr(algorithm, "preferred_threads", 1)
    if isinstance(preferred, bool) or not isinstance(preferred, int) or preferred < 1:
        name = getattr(algorithm, "name", type(algorithm).__name__)
        raise PluginError(
            f"algorithm '{name}': preferred_threads must be an integer >= 1 (got {preferred!r}); "
            "fix the plugin that registers it, or disable it with SYNBENCH_DISABLE_PLUGINS"
        )
    return preferred


def cell_threads(
    preferred: int, workers: int, cells: int, cores: int | None = None, threads: int | None = None
) -> int:
    """CPU threads for one cell of an algorithm that prefers ``preferred`` threads (see preferred_threads).

    ``threads`` (``--threads``) when given, for every algorithm alike. Otherwise the preference, capped at
    the cores each busy worker has to itself: ``min(preferred, cores // min(workers, cells))``, at least 1.
    So a run never asks for more threads than cores unless told to, and an algorithm whose thread pool
    collapses when the cores are shared (torch's, measured: docs/scaling.md) keeps its one thread.
    """
    if threads is not None:
        return threads
    cores = cores if cores is not None else available_cores()
    busy = max(1, min(workers, cells))
    return max(1, min(preferred, cores // busy))


def oversubscribed(plan: WorkerPlan, cores: int | None = None, cells: int | None = None) -> bool:
    """Whether ``plan`` asks for more threads than there are cores (counting at most ``cells`` workers)."""
    cores = cores if cores is not None else available_cores()
    workers = plan.workers if cells is None else min(plan.workers, max(1, cells))
    return workers * plan.threads > cores


Deliver = Callable[[Any], None]
"""Receives, in the driver, each message a worker emitted (and :class:`AttemptLost`)."""

CHANNEL_POLL_SECONDS = 0.5
"""How long the driver waits on the pool's channel before it checks whether a worker died."""


@dataclass(frozen=True)
class AttemptLost:
    """Told to ``deliver`` when an executor lost the worker running ``item`` (its process or machine died).

    Attributes:
        item: the item (a :class:`synbench.execution.cell_runner.CellJob`).
        reason: one line: what was lost.
        retrying: whether the executor runs the item again (from its start).
    """

    item: Any
    reason: str
    retrying: bool


def register_stopper(stop: Callable[[], None]) -> Callable[[], None]:
    """Have :func:`stop_all` call ``stop``; returns the function that unregisters it."""
    key = id(stop)
    with _STOPPERS_LOCK:
        _STOPPERS[key] = stop

    def unregister() -> None:
        with _STOPPERS_LOCK:
            _STOPPERS.pop(key, None)

    return unregister


class LocalExecutor:
    """Runs cells in this process (``workers == 1``) or in a pool of spawned processes.

    Pool workers die with this process (:func:`die_with_parent`), whatever kills it. With :meth:`stream`
    a pool worker sends each message of its cell through a ``multiprocessing`` queue to this process.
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

    def stream(
        self, function: Callable[[Any, Deliver], None], items: list[Any], workers: int, deliver: Deliver
    ) -> None:
        """Run ``function(item, emit)`` for every item; each emitted message goes to ``deliver`` here.

        Messages of one item arrive in the order emitted, as soon as they are; ``deliver`` is called in
        this thread. A pool worker that dies (killed, out of memory) breaks the pool: every item not yet
        finished is reported as :class:`AttemptLost` (no retry). An exception of ``deliver`` ends the
        pool's processes and propagates.
        """
        if workers <= 1 or len(items) <= 1:
            for item in items:
                function(item, deliver)
            return
        context = multiprocessing.get_context("spawn")
        channel = context.Queue()
        pool = ProcessPoolExecutor(
            max_workers=min(workers, len(items)),
            mp_context=context,
            initializer=_pool_worker_start,
            initargs=(os.getpid(), channel),
        )
        try:
            futures = {i: pool.submit(_pool_task, function, i, item) for i, item in enumerate(items)}
            _relay(channel, futures, items, deliver)
        except BaseException:
            _end_pool(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
            channel.close()


_ITEM_END = "synbench:item-end"
_CHANNEL: Any = None
"""In a pool worker: the queue to the driver (set by :func:`_pool_worker_start`)."""


def _pool_worker_start(parent_pid: int, channel: Any) -> None:
    global _CHANNEL
    _CHANNEL = channel
    die_with_parent(parent_pid)


def _pool_task(function: Callable[[Any, Deliver], None], index: int, item: Any) -> None:
    """In a pool worker: run one item, sending ``(index, message)`` for each message, then an end mark."""
    try:  # pickled here, not in the queue's feeder thread, which would only log a failure and drop it
        function(item, lambda message: _CHANNEL.put((index, pickle.dumps(message, protocol=5))))
    finally:
        _CHANNEL.put((index, _ITEM_END))


def _relay(channel: Any, futures: dict[int, Future], items: list[Any], deliver: Deliver) -> None:
    """Hand every message from the pool's channel to ``deliver`` until each item has ended."""
    open_items = set(futures)
    while open_items:
        try:
            index, message = channel.get(timeout=CHANNEL_POLL_SECONDS)
        except queue.Empty:
            broken = [i for i in open_items if futures[i].done() and _broke(futures[i])]
            if broken:  # a worker died without its end mark: the pool is gone, so is every open item
                _drain(channel, open_items, deliver)
                reason = f"its worker process died ({futures[broken[0]].exception()})"
                for i in sorted(open_items):
                    deliver(AttemptLost(items[i], reason, retrying=False))
                return
            continue
        if isinstance(message, str) and message == _ITEM_END:
            open_items.discard(index)
            futures[index].result()  # re-raises what went wrong in the worker outside the cell itself
        else:
            deliver(pickle.loads(message))


def _drain(channel: Any, open_items: set[int], deliver: Deliver) -> None:
    """Deliver what is still in the channel (of the workers that ended before the pool broke)."""
    while True:
        try:
            index, message = channel.get(timeout=CHANNEL_POLL_SECONDS)
        except queue.Empty:
            return
        if isinstance(message, str) and message == _ITEM_END:
            open_items.discard(index)
        else:
            deliver(pickle.loads(message))


def _broke(future: Future) -> bool:
    return isinstance(future.exception(), BrokenProcessPool)


def _end_pool(pool: ProcessPoolExecutor) -> None:
    """Terminate a pool's processes at once (an error in the driver: nothing of theirs is wanted)."""
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(Exception):
            process.terminate()
