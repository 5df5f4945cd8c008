"""What every metric of one checkpoint sees: its rollouts, agent and settings, and what they share.

The cell runner makes one :class:`CheckpointContext` per checkpoint and hands it to every metric's
``measure(context)`` (docs/plugins.md, "Metric"). Work that several metrics need is done once per
checkpoint and shared through the context, never through module state: the synergy analysis (window,
R² curves, flags) is :attr:`CheckpointContext.analysis`, and any other shared result (the core's UCM
analysis; a plugin's own) is :meth:`CheckpointContext.shared`. A metric written against the older
``compute(batch, agent, settings)`` keeps working through :func:`measure` (deprecated: registering one
warns, :func:`synbench.plugins.warn_if_legacy`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from synbench.analysis.synergy_analysis import CheckpointAnalysis, analyse_synergy
from synbench.api import AgentInfo, EvaluationSettings
from synbench.rollout import RolloutBatch

T = TypeVar("T")

_ANALYSIS = "synbench.analysis.synergy_analysis"


class CheckpointContext:
    """One checkpoint's rollouts and what its metrics share; made by the cell runner, one per checkpoint.

    Attributes:
        batch: the checkpoint's rollouts (R rollouts × T steps; shapes in :mod:`synbench.rollout`).
        agent: the agent configuration's :class:`~synbench.api.AgentInfo`.
        settings: the cell's :class:`~synbench.api.EvaluationSettings`.
        step: the checkpoint's env steps of training (``None`` where the caller has no checkpoint, e.g. a
            unit test of a metric).
    """

    def __init__(
        self,
        batch: RolloutBatch,
        agent: AgentInfo,
        settings: EvaluationSettings,
        step: int | None = None,
    ) -> None:
        self.batch = batch
        self.agent = agent
        self.settings = settings
        self.step = step
        self._shared: dict[str, Any] = {}

    def shared(self, key: str, compute: Callable[[CheckpointContext], T]) -> T:
        """``compute(self)``, computed once per checkpoint under ``key`` and returned to every later asker.

        Use a key of your own package's name (``"mypackage.analysis"``); ``synbench.*`` keys are the
        core's. An exception from ``compute`` propagates (nothing is stored, the next asker computes again).
        """
        if key not in self._shared:
            self._shared[key] = compute(self)
        return self._shared[key]

    @property
    def analysis(self) -> CheckpointAnalysis:
        """The checkpoint's synergy analysis (window, R² curves, areas, flag), computed once."""
        return self.shared(_ANALYSIS, lambda c: analyse_synergy(c.batch, c.agent, c.settings))

    @property
    def window(self) -> tuple[int, int] | None:
        """(start, length) of the synergy window in env steps, or ``None`` where the rollouts end first."""
        return self.analysis.window


def measure(metric: Any, context: CheckpointContext) -> float | None:
    """The value of ``metric`` at the checkpoint of ``context``, whichever contract the metric follows.

    ``metric.measure(context)`` where the metric defines it, else the deprecated
    ``metric.compute(context.batch, context.agent, context.settings)``.
    """
    own = getattr(metric, "measure", None)
    if callable(own):
        return own(context)
    return metric.compute(context.batch, context.agent, context.settings)


def measure_batch(
    metric: Any, batch: RolloutBatch, agent: AgentInfo, settings: EvaluationSettings, step: int | None = None
) -> float | None:
    """:func:`measure` on a fresh context of ``batch``: a metric's value outside a run (tests, notebooks)."""
    return measure(metric, CheckpointContext(batch, agent, settings, step))
