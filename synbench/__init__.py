"""synbench: benchmark reinforcement-learning algorithms by motor synergy.

This module is the public API: the names a plugin author imports. Everything else is internal.
"""

from __future__ import annotations

from synbench.algorithm_base import AlgorithmBase
from synbench.analysis.aggregation import aggregate_report
from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.analysis.studies import REGIONS, region
from synbench.api import (
    SIGNALS_KEY,
    Agent,
    AgentInfo,
    Algorithm,
    CheckpointCallback,
    EvaluationSettings,
    Executor,
    Metric,
    ParameterSpec,
    Policy,
    Reporter,
    RolloutStart,
    StochasticPolicy,
    TrainContext,
    WindowSpec,
    continuous_action_problem,
    resolve_parameters,
)
from synbench.capabilities import (
    ActuatedJoints,
    Capability,
    MissingCapability,
    MujocoModel,
    RenderEnv,
    StartSpread,
    TaskJacobian,
    TrackedPoint,
    capabilities_of,
    require,
)
from synbench.deprecation import warn_deprecated
from synbench.errors import (
    DependencyNotInstalled,
    InvalidParameterError,
    PluginError,
    SuiteError,
    SynbenchError,
    UnknownNameError,
)
from synbench.hookspecs import Register, hookimpl
from synbench.hyperparameters import defaults as hyperparameter_defaults
from synbench.hyperparameters import hyperparameter
from synbench.hyperparameters import resolve as resolve_hyperparameters
from synbench.metric_table import REDUCTIONS, RunLevel, SynergyMeasure
from synbench.metrics.postures import PostureSynergies, final_postures, posture_synergies
from synbench.moved_modules import install as _install_moved_modules
from synbench.parameter_kinds import KINDS as PARAMETER_KINDS
from synbench.parameter_kinds import KeyedTypeError, TypeCheck, parameter
from synbench.parameter_kinds import boolean as check_bool
from synbench.parameter_kinds import device as check_device
from synbench.parameter_kinds import integer as check_int
from synbench.parameter_kinds import layers as check_layers
from synbench.parameter_kinds import number as check_number
from synbench.parameter_kinds import string as check_str
from synbench.performance_kinds import PERFORMANCE_KINDS
from synbench.randomness import env_rng_owners, preserved_random_state
from synbench.rollout import RolloutBatch
from synbench.signals import SIGNALS, Signal
from synbench.variability import NO_VARIABILITY, Variability
from synbench.version import VERSION as __version__

_install_moved_modules()  # old module paths keep working until 0.2 (synbench.moved_modules)

__all__ = [
    "NO_VARIABILITY",
    "PARAMETER_KINDS",
    "PERFORMANCE_KINDS",
    "REDUCTIONS",
    "REGIONS",
    "SIGNALS",
    "SIGNALS_KEY",
    "ActuatedJoints",
    "Agent",
    "AgentInfo",
    "Algorithm",
    "AlgorithmBase",
    "Capability",
    "CheckpointCallback",
    "CheckpointContext",
    "DependencyNotInstalled",
    "EvaluationSettings",
    "Executor",
    "InvalidParameterError",
    "KeyedTypeError",
    "Metric",
    "MissingCapability",
    "MujocoModel",
    "ParameterSpec",
    "PluginError",
    "Policy",
    "PostureSynergies",
    "Register",
    "RenderEnv",
    "Reporter",
    "RolloutBatch",
    "RolloutStart",
    "RunLevel",
    "Signal",
    "StartSpread",
    "StochasticPolicy",
    "SuiteError",
    "SynbenchError",
    "SynergyMeasure",
    "TaskJacobian",
    "TrackedPoint",
    "TrainContext",
    "TypeCheck",
    "UnknownNameError",
    "Variability",
    "WindowSpec",
    "__version__",
    "aggregate_report",
    "capabilities_of",
    "check_bool",
    "check_device",
    "check_int",
    "check_layers",
    "check_number",
    "check_str",
    "continuous_action_problem",
    "env_rng_owners",
    "final_postures",
    "hookimpl",
    "hyperparameter",
    "hyperparameter_defaults",
    "parameter",
    "posture_synergies",
    "preserved_random_state",
    "region",
    "require",
    "resolve_hyperparameters",
    "resolve_parameters",
    "warn_deprecated",
]
