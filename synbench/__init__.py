"""synbench: benchmark reinforcement-learning algorithms by motor synergy.

This module is the public API: the names a plugin author imports. Everything else is internal.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("synbench")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"

from synbench.api import (
    SIGNALS_KEY,
    Agent,
    AgentInfo,
    Algorithm,
    EvaluationSettings,
    Executor,
    Metric,
    ParameterSpec,
    Policy,
    Reporter,
    TrainContext,
    WindowSpec,
    continuous_action_problem,
    resolve_parameters,
)
from synbench.errors import (
    DependencyNotInstalled,
    InvalidParameterError,
    PluginError,
    SuiteError,
    SynbenchError,
    UnknownNameError,
)
from synbench.hookspecs import Register, hookimpl
from synbench.rollout import RolloutBatch

__all__ = [
    "SIGNALS_KEY",
    "Agent",
    "AgentInfo",
    "Algorithm",
    "DependencyNotInstalled",
    "EvaluationSettings",
    "Executor",
    "InvalidParameterError",
    "Metric",
    "ParameterSpec",
    "PluginError",
    "Policy",
    "Register",
    "Reporter",
    "RolloutBatch",
    "SuiteError",
    "SynbenchError",
    "TrainContext",
    "UnknownNameError",
    "WindowSpec",
    "__version__",
    "continuous_action_problem",
    "hookimpl",
    "resolve_parameters",
]
