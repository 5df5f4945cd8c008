"""Deprecated location of ``synbench evaluate``'s planning: use :mod:`synbench.planning`.

``EvaluateOptions``, ``parse_settings`` and ``plan_evaluation`` moved to :mod:`synbench.planning`
(:mod:`synbench.planning.evaluate`); importing them from here keeps working.
"""

from __future__ import annotations

from synbench.deprecation import warn_deprecated
from synbench.planning.evaluate import EvaluateOptions, parse_settings, plan_evaluation
from synbench.planning.evaluate_inputs import GYMNASIUM_AGENT, SET_PREFIXES

warn_deprecated("synbench.evaluation is deprecated: import from synbench.planning", "0.2", stacklevel=2)

__all__ = ["GYMNASIUM_AGENT", "SET_PREFIXES", "EvaluateOptions", "parse_settings", "plan_evaluation"]
