"""Deprecated location of ``synbench evaluate``'s planning: use :mod:`synbench.planning`.

``EvaluateOptions``, ``parse_settings`` and ``plan_evaluation`` moved to :mod:`synbench.planning`
(:mod:`synbench.planning.evaluate`); importing them from here keeps working.
"""

from __future__ import annotations

from synbench.planning.evaluate import EvaluateOptions, parse_settings, plan_evaluation
from synbench.planning.evaluate_inputs import GYMNASIUM_AGENT, SET_PREFIXES

__all__ = ["GYMNASIUM_AGENT", "SET_PREFIXES", "EvaluateOptions", "parse_settings", "plan_evaluation"]
