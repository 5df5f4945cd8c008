"""Cell executors: the local process pool (default). Ray comes as an optional executor for clusters."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any


def threads_per_worker(workers: int, cores: int | None = None) -> int:
    """CPU threads each of ``workers`` processes may use so that workers × threads <= cores (>= 1)."""
    cores = cores or os.cpu_count() or 1
    return max(1, cores // max(1, workers))


class LocalExecutor:
    """Runs cells in this process (``workers == 1``) or in a pool of spawned processes."""

    name = "local"
    description = "this machine: in-process for one worker, a spawn-based process pool for more"

    def map(self, function: Callable[[Any], Any], items: list[Any], workers: int) -> Iterator[Any]:
        """Apply ``function`` to each item; yields results in completion order."""
        if workers <= 1 or len(items) <= 1:
            for item in items:
                yield function(item)
            return
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=context) as pool:
            futures = [pool.submit(function, item) for item in items]
            for future in as_completed(futures):
                yield future.result()
