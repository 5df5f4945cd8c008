"""The regression gate: ``synbench baseline`` freezes a run's numbers, ``synbench check`` compares them.

- :mod:`synbench.gate.tolerance`: the tolerance rules (``"rel:0.05,abs:1e-9"``), parsed and looked up;
- :mod:`synbench.gate.baseline`: the baseline file (its schema, freezing a store, loading one);
- :mod:`synbench.gate.check`: a store against a baseline, metric by metric in each one's direction, and
  the JUnit XML of the result.

docs/ci.md describes the commands and the baseline file's format.
"""
