"""Planning: what a command will run, decided once, before anything is written.

Every command that runs cells ends in one :class:`Plan` and one :class:`Resources`:

- ``synbench run`` → :func:`plan_run` (a suite file expanded into cells, :mod:`synbench.cells`);
- ``synbench evaluate`` and ``synbench robustness`` → :func:`plan_evaluation` (model files resolved into
  cells, :mod:`synbench.planning.evaluate`);
- both → :func:`plan_cells` (the results directory checked, done cells skipped) and
  :func:`decide_resources` (workers and each algorithm's threads);

then the command prints :meth:`Plan.line` and hands both to :func:`synbench.runner.execute`. The cell type
and its id rule are below this package (:mod:`synbench.cell`): workers never import the planner.
"""

from __future__ import annotations

from synbench.planning.evaluate import EvaluateOptions, parse_settings, plan_evaluation
from synbench.planning.plan import Plan, plan_cells
from synbench.planning.resources import Resources, algorithm_threads, decide_resources
from synbench.planning.run import plan_run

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
