"""Planning: what a command will run, decided once, before anything is written.

Every command that runs cells ends in one :class:`Plan` and one :class:`Resources`:

- ``synbench run`` → :func:`plan_run` (a suite file expanded into cells, :mod:`synbench.execution.cells`);
- ``synbench evaluate`` and ``synbench robustness`` → :func:`plan_evaluation` (model files resolved into
  cells, :mod:`synbench.planning.evaluate`);
- both → :func:`plan_cells` (the results directory checked, done cells skipped) and
  :func:`decide_resources` (workers and each algorithm's threads);

then the command prints :meth:`Plan.line` and hands both to :func:`synbench.runner.execute`. The cell type
and its id rule are below this package (:mod:`synbench.execution.cell`): workers never import the planner.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover - for type checkers and editors; at run time see __getattr__
    from synbench.planning.evaluate import EvaluateOptions, parse_settings, plan_evaluation
    from synbench.planning.plan import Plan, plan_cells
    from synbench.planning.resources import Resources, algorithm_threads, decide_resources
    from synbench.planning.run import plan_run

_WHERE = {
    "EvaluateOptions": "synbench.planning.evaluate",
    "parse_settings": "synbench.planning.evaluate",
    "plan_evaluation": "synbench.planning.evaluate",
    "Plan": "synbench.planning.plan",
    "plan_cells": "synbench.planning.plan",
    "Resources": "synbench.planning.resources",
    "algorithm_threads": "synbench.planning.resources",
    "decide_resources": "synbench.planning.resources",
    "plan_run": "synbench.planning.run",
}
"""Each name of the package and its module: imported when first asked for (PEP 562), so that importing one
module of the package (the runner's ``synbench.planning.resources``) does not import the others."""

__all__ = [
    "EvaluateOptions",
    "Plan",
    "Resources",
    "algorithm_threads",
    "decide_resources",
    "parse_settings",
    "plan_cells",
    "plan_evaluation",
    "plan_run",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'synbench.planning' has no attribute {name!r}")
    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
