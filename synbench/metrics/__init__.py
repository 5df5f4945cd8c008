"""synbench's metrics: pure functions on numpy arrays (numpy and scipy only).

- :mod:`synbench.metrics.synergy`: R² curves, surface areas, windows, FSA/DSA/SEA;
- :mod:`synbench.metrics.energy`: mechanical work, energy proxies, performance indices;
- :mod:`synbench.metrics.stats`: summaries, t-tests, effect sizes, Holm correction;
- :mod:`synbench.metrics.exact`: exact permutation tests of trends and groups, a study family's adjustment;
- :mod:`synbench.metrics.ucm`: the uncontrolled-manifold analysis and its shuffled-trials surrogate.

This package imports no other synbench module, no torch and no mujoco.
"""
