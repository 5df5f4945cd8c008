"""Executing cells: the unit of work, the workers that run it and the driver that writes what they send.

- :mod:`synbench.execution.cells` (a suite's expansion into cells, each fully resolved, with
  :mod:`synbench.execution.cell_schedules`) and :mod:`synbench.execution.cell` (the cell and its id rule);
- the worker, one per cell: :mod:`synbench.execution.cell_runner` (train → checkpoints → rollouts →
  metrics), :mod:`synbench.execution.collector` (the seeded rollouts), :mod:`synbench.execution.cell_group`
  (the cells of one source evaluated together) and :mod:`synbench.execution.cell_messages` (what a cell
  sends back);
- where cells run: :mod:`synbench.execution.executors` (in-process and a local process pool) and
  :mod:`synbench.execution.ray_executor` (Ray tasks; no shared storage);
- the driver's one writer: :mod:`synbench.execution.recorder`.

:mod:`synbench.runner` joins a plan (:mod:`synbench.planning`) to these, above both. Workers never import the
planner (an import contract in pyproject.toml): a cell runs from its :class:`~synbench.execution.cell.Cell`
alone, on any machine. Nothing is imported here, so that a worker imports only the modules it runs.
"""
