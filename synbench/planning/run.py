"""``synbench run``'s planning: a suite file, its profile and slice, expanded into cells."""

from __future__ import annotations

from pathlib import Path

from synbench.config.suite import load_suite, with_seed_count
from synbench.execution.cells import expand_cells
from synbench.planning.plan import Plan, plan_cells
from synbench.plugins import Plugins, create_plugin_manager
from synbench.selection import select_cells


def plan_run(
    suite_path: Path,
    *,
    profile: str | None = None,
    algorithms: list[str] | None = None,
    seeds: int | None = None,
    out: Path | None = None,
    force: bool = False,
    plugins: Plugins | None = None,
    only: list[str] | None = None,
) -> Plan:
    """Load, validate and expand a suite; decide which cells run (all with ``force``).

    ``only`` holds ``KEY=V1,V2`` selectors (``--only``, see :func:`synbench.selection.select_cells`): the
    plan then holds that slice of the suite's cells, with the ids they have in the whole suite. Every
    check (the file, its profiles, ``--seeds``, the cells) passes before a store is opened or created.
    """
    plugins = plugins or create_plugin_manager()
    suite = load_suite(suite_path, profile)
    if seeds is not None:
        suite = with_seed_count(suite, seeds)
    all_cells = expand_cells(suite, plugins, algorithms)
    cells = select_cells(all_cells, only)
    out = Path(out) if out is not None else Path("results") / suite.suite.name
    return plan_cells(suite, cells, out, force=force, suite_cells=len(all_cells) if only else None)
