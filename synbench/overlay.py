"""Deprecated location of the layered-settings rule: use :mod:`synbench.config.overlay`.

The suite family moved into :mod:`synbench.config`; ``import synbench.overlay`` (docs/suites.md named it)
keeps working, as the same module, until synbench 0.2.
"""

from __future__ import annotations

import sys

from synbench.config import overlay as _moved
from synbench.deprecation import warn_deprecated

warn_deprecated("synbench.overlay is deprecated: import synbench.config.overlay", "0.2", stacklevel=2)
sys.modules[__name__] = _moved
