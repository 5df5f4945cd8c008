"""How many cells run at once and with how many CPU threads each: decided once per plan.

``synbench run``, ``synbench evaluate`` and ``synbench robustness`` all end in :func:`decide_resources`,
print its :meth:`Resources.text` and hand the same :class:`Resources` to :func:`synbench.runner.execute`,
so the plan line says exactly what runs. The rules themselves are
:func:`synbench.execution.executors.worker_plan` (workers) and
:func:`synbench.execution.executors.cell_threads` (each algorithm's threads).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from synbench.execution.cell import Cell
from synbench.execution.executors import (
    AUTO,
    WorkerPlan,
    available_cores,
    cell_threads,
    oversubscribed,
    worker_plan,
)
from synbench.execution.executors import preferred_threads as _preferred_threads

if TYPE_CHECKING:  # pragma: no cover
    from synbench.plugins import Plugins


@dataclass(frozen=True)
class Resources:
    """Workers and threads of one plan's cells to run.

    Attributes:
        requested: ``--workers`` as given: ``"auto"`` or a number.
        workers: processes that run cells at once.
        threads: CPU (torch/JAX) threads of each algorithm's cells.
        cores: the cores this process may use (:func:`synbench.execution.executors.available_cores`).
        cells: cells to run.
        threads_given: whether ``--threads`` chose the threads (else each algorithm's preference).
    """

    requested: int | str
    workers: int
    threads: dict[str, int] = field(default_factory=dict)
    cores: int = 1
    cells: int = 0
    threads_given: bool = False

    def text(self) -> str:
        """The plan line's part on workers and threads.

        ``workers: auto → 2 (2 cores, 4 cells to run), 1 thread each`` when every algorithm's cells get
        the same threads, else ``workers: 1, threads: sac 1, sbx-sac 2``.
        """
        if self.requested == AUTO:
            chosen = f"auto → {self.workers} ({self.cores} cores, {self.cells} cells to run)"
        else:
            chosen = str(self.workers)
        counts = set(self.threads.values()) or {1}
        if len(counts) == 1:
            (count,) = counts
            each = f"{count} thread{'s' if count != 1 else ''} each" + (
                " (--threads)" if self.threads_given else ""
            )
        else:
            each = "threads: " + ", ".join(f"{name} {count}" for name, count in self.threads.items())
        return f"workers: {chosen}, {each}"

    def oversubscription(self) -> str | None:
        """A warning when workers × threads exceed the cores, else ``None``."""
        most = max(self.threads.values(), default=1)
        if not self.cells or not oversubscribed(WorkerPlan(self.workers, most), self.cores, self.cells):
            return None
        busy = min(self.workers, self.cells)
        plural = "s" if busy != 1 else ""
        return (
            f"warning: {busy} worker{plural} × {most} threads = {busy * most} threads on {self.cores} cores: "
            "processes will compete for cores (see docs/scaling.md)"
        )


def decide_resources(
    cells: Sequence[Cell],
    plugins: Plugins,
    workers: int | str = AUTO,
    threads: int | None = None,
    cores: int | None = None,
) -> Resources:
    """The workers and each algorithm's threads for running ``cells``.

    Args:
        cells: the cells to run.
        plugins: the loaded plugins (each algorithm's ``preferred_threads``).
        workers: ``"auto"`` (min(cores, cells)) or a number >= 1.
        threads: ``--threads`` for every cell, or ``None``: each algorithm's preference, capped at the
            cores per busy worker.
        cores: the cores to plan for (default: :func:`synbench.execution.executors.available_cores`).

    Raises:
        ValueError: an invalid ``workers`` or ``threads``.
        PluginError: an algorithm declares an invalid ``preferred_threads``.
    """
    cores = cores if cores is not None else available_cores()
    chosen = worker_plan(workers, len(cells), cores, threads)
    return Resources(
        requested=workers,
        workers=chosen.workers,
        threads=algorithm_threads(cells, chosen.workers, plugins, threads, cores),
        cores=cores,
        cells=len(cells),
        threads_given=threads is not None,
    )


def algorithm_threads(
    cells: Sequence[Cell],
    workers: int,
    plugins: Plugins,
    threads: int | None = None,
    cores: int | None = None,
) -> dict[str, int]:
    """The CPU threads of each algorithm's cells in a run of ``cells`` on ``workers`` workers.

    ``threads`` for all when given; else each algorithm's ``preferred_threads`` capped at the cores per
    busy worker (:func:`synbench.execution.executors.cell_threads`).

    Raises:
        PluginError: an algorithm declares an invalid ``preferred_threads``.
    """
    cores = cores if cores is not None else available_cores()
    names = dict.fromkeys(c.algorithm for c in cells)
    preferred = {name: _preferred_threads(plugins.algorithms.get(name)) for name in names}
    return {name: cell_threads(preferred[name], workers, len(cells), cores, threads) for name in names}
