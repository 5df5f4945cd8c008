"""Fakes and conformance checks for plugin authors' tests (and synbench's own core tests).

The fakes (:mod:`synbench.testing.fakes`) need no simulator and no ML library, and their metrics are
known in closed form: :class:`FakeAlgorithm` yields a policy whose every joint follows one shared
sinusoid (scaled per joint), so the actions have rank one and every R² equals 1. The conformance checks
are :func:`check_agent` and :func:`check_agent_signals` (:mod:`synbench.testing.agents`) and
:func:`check_algorithm` (:mod:`synbench.testing.algorithms`). Import them from here.
"""

from __future__ import annotations

from synbench.testing.agents import AgentCheck, check_agent, check_agent_signals
from synbench.testing.algorithms import check_algorithm
from synbench.testing.fakes import BoxSpace, FakeAgent, FakeAlgorithm, FakeEnv, ScriptedPolicy

__all__ = [
    "AgentCheck",
    "BoxSpace",
    "FakeAgent",
    "FakeAlgorithm",
    "FakeEnv",
    "ScriptedPolicy",
    "check_agent",
    "check_agent_signals",
    "check_algorithm",
]
