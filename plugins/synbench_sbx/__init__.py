"""Deprecated former import name of the SBX plugin, which is now :mod:`synbench_sb3.sbx`.

The plugin's entry point is still ``sbx`` and its algorithms are still ``sbx-sac`` and ``sbx-td3``; only
the module moved, into the SB3 family's package, so that SB3 and SBX share one training loop. This
package and its submodules (``synbench_sbx.algorithms``, ``.checkpoints``, ``.hyperparameters``,
``.threads``) are the very modules of ``synbench_sb3.sbx`` under their old names (the same classes and
functions, so ``isinstance`` checks and monkeypatching keep working); importing it warns with a
:class:`DeprecationWarning`. An environment installed before the move still has the entry point
``sbx = "synbench_sbx"`` and loads the plugin through this alias until it is installed again.
"""

from __future__ import annotations

from synbench_sb3.sbx import SACAlgorithm, TD3Algorithm, register_algorithms

from synbench import warn_deprecated
from synbench_sbx import algorithms, hyperparameters, threads

warn_deprecated(
    "synbench_sbx is deprecated: the SBX plugin is synbench_sb3.sbx (entry point 'sbx', unchanged); "
    "import from synbench_sb3.sbx",
    "0.2",
    stacklevel=2,
)

__all__ = ["SACAlgorithm", "TD3Algorithm", "algorithms", "hyperparameters", "register_algorithms", "threads"]
