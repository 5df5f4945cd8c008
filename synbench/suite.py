"""Deprecated location of the suite loader: use :mod:`synbench.config.suite`.

The suite family moved into :mod:`synbench.config`; ``import synbench.suite`` (docs/scaling.md named it)
keeps working, as the same module, until synbench 0.2.
"""

from __future__ import annotations

import sys

from synbench.config import suite as _moved
from synbench.deprecation import warn_deprecated

warn_deprecated("synbench.suite is deprecated: import synbench.config.suite", "0.2", stacklevel=2)
sys.modules[__name__] = _moved
