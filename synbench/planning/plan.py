"""A plan: the cells a command will run, those already done, and where the results go.

Every command that runs cells ends in :func:`plan_cells`: ``synbench run``
(:func:`synbench.planning.plan_run`, cells expanded from a suite), ``synbench evaluate`` and ``synbench
robustness`` (:func:`synbench.planning.plan_evaluation`, cells of kept or foreign model files). The
checks of the results directory and the done-cell rule live here once. Nothing is written.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from synbench.config.suite import Suite
from synbench.execution.cell import Cell
from synbench.store import Store, check_output_dir

PlanKind = Literal["run", "evaluate"]


@dataclass
class Plan:
    """A suite resolved into cells, with what is already done.

    Attributes:
        suite: the validated suite the store records (``synbench evaluate``: the one it builds).
        cells: every cell of the plan, in order.
        out: the results directory.
        to_run: the cells to run (all with ``force``).
        skipped: the cells the store already holds as done.
        suite_cells: cells of the whole suite (``None``: ``cells`` is the whole suite; else ``--only``
            chose a slice).
        provenance: recorded with the run's provenance (``synbench evaluate``: ``evaluated``, where
            models came from).
        notes: what planning left out, and why (shown by the CLI).
        kind: ``"run"`` (cells that train) or ``"evaluate"`` (cells of model files).
    """

    suite: Suite
    cells: list[Cell]
    out: Path
    to_run: list[Cell]
    skipped: list[Cell]
    suite_cells: int | None = None
    provenance: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    kind: PlanKind = "run"

    def line(self, resources_text: str | None = None) -> str:
        """The plan in one line of plain text, as the commands print it.

        ``locomotion (smoke): 4 cells, 0 already done, 4 to run → results/locomotion; workers: …`` for a
        run; ``evaluate NAME: 2 runs, 6 checkpoints (evaluated, not trained), 0 already done, 2 to run →
        DIR; workers: …`` for an evaluation. ``resources_text`` (:meth:`Resources.text`) is added where
        there are cells to run.
        """
        done = f"{len(self.skipped)} already done, {len(self.to_run)} to run → {self.out}"
        if self.kind == "evaluate":
            checkpoints = sum(len(c.schedule.checkpoints) for c in self.cells)
            head = (
                f"evaluate {self.suite.suite.name}: {len(self.cells)} runs, {checkpoints} checkpoints "
                "(evaluated, not trained)"
            )
        else:
            selected = (
                ""
                if self.suite_cells is None
                else f" (--only selected {len(self.cells)} of {self.suite_cells})"
            )
            profile = self.suite.profile or "no profile"
            head = f"{self.suite.suite.name} ({profile}): {len(self.cells)} cells{selected}"
        tail = f"; {resources_text}" if resources_text and self.to_run else ""
        return f"{head}, {done}{tail}"


def plan_cells(
    suite: Suite,
    cells: Sequence[Cell],
    out: Path,
    *,
    force: bool = False,
    kind: PlanKind = "run",
    suite_cells: int | None = None,
    provenance: dict[str, Any] | None = None,
    notes: Sequence[str] = (),
) -> Plan:
    """The plan of ``cells`` into the results directory ``out``: which are done already, which run.

    The directory is checked before anything is written: a file given as ``--out`` is refused, and an
    existing store is opened (schema, integrity) whether or not ``force`` recomputes its cells.

    Raises:
        StoreError: ``out`` is a file, or its store is unreadable or of another schema.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        check_output_dir(out)  # raises: --out is a file
    done: set[str] = set()
    if (out / "synbench.db").exists():
        store = Store.open(out)
        try:
            if not force:
                done = store.done_cells(c.id for c in cells)
        finally:
            store.close()
    return Plan(
        suite,
        list(cells),
        out,
        [c for c in cells if c.id not in done],
        [c for c in cells if c.id in done],
        suite_cells,
        dict(provenance or {}),
        list(notes),
        kind,
    )
