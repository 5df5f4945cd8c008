"""A test plugin: a fake algorithm that holds after its first checkpoint while ``$SYNBENCH_TEST_GATE`` exists.

Shared by tests/test_faults.py and tests/test_ray_cluster.py, which install this file into a throwaway
plugin distribution as the module ``synbench_gated`` (``conftest.make_plugin_dist``, with
:data:`GATED_PLUGIN`). A test holds every cell mid-run by creating the gate file and lets them finish by
removing it, so what it observes does not depend on the machine's speed. A subclass acts when a cell
starts by overriding :meth:`GatedAlgorithm.on_start` (test_ray_cluster's marker of the node).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from synbench import hookimpl
from synbench.testing import FakeAgent, FakeAlgorithm

GATED_PLUGIN = Path(__file__).read_text(encoding="utf-8")
"""This module's source, as ``make_plugin_dist`` writes it (module ``synbench_gated``)."""


class GatedAlgorithm(FakeAlgorithm):
    """FakeAlgorithm that holds after its first checkpoint while the gate file exists."""

    def on_start(self, context) -> None:
        """Called as the cell starts training (nothing here)."""

    def train(self, context):
        """Train as FakeAlgorithm does, holding after the first checkpoint while the gate exists."""
        self.on_start(context)
        gate = Path(os.environ["SYNBENCH_TEST_GATE"])
        calls, evaluate = [], context.on_checkpoint

        def on_checkpoint(step, policy):
            evaluate(step, policy)
            calls.append(step)
            while len(calls) == 1 and gate.exists():
                time.sleep(0.05)

        context.on_checkpoint = on_checkpoint
        return super().train(context)


@hookimpl
def register_agents(register):
    """The fake agent."""
    register(FakeAgent())


@hookimpl
def register_algorithms(register):
    """The gated algorithm."""
    register(GatedAlgorithm(name="gated", description="holds at its first checkpoint while a gate exists"))
