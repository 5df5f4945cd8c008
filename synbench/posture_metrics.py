"""Postural synergy metrics of one checkpoint (docs/metrics.md §13), over its rollouts' final postures.

An agent that names its posture joints (``AgentInfo.posture_joints``, e.g. a hand's finger joints) gets,
at every checkpoint, the PCA of the R postures after the rollouts' last step
(:mod:`synbench.metrics.postures`): the VAF of the first two postural synergies, its chance level and the
number of synergies for 80 % and 90 % of the variance. They are descriptive (``direction = "neither"``:
fewer postural synergies is not a better policy) and not synergy measures in the sense of
:mod:`synbench.analysis.validity` (the action-only controls have no postures). Not applicable without posture
joints or ``qpos``, with fewer than J + 1 rollouts (the rank of R postures is at most R − 1, so any R ≤ J
postures read as few synergies), or where the postures do not vary.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from synbench.api import Direction
from synbench.metric_table import RunLevel
from synbench.metrics import postures

if TYPE_CHECKING:  # pragma: no cover
    from synbench.analysis.checkpoint_context import CheckpointContext

POSTURE_ANALYSIS = "synbench.postures"
"""The :meth:`~synbench.analysis.checkpoint_context.CheckpointContext.shared` key of the checkpoint's posture
PCA."""

POSTURE_SPREAD = 1e-6
"""Least RMS spread of the postures (rad, over joints and rollouts) below which they count as not varying:
identical rollouts (a deterministic policy from one start state) have nothing to decompose."""


def posture_analysis_of_checkpoint(context: CheckpointContext) -> postures.PostureSynergies | None:
    """The PCA of the checkpoint's final postures, or ``None`` where it does not apply (module docstring)."""
    agent, batch = context.agent, context.batch
    if not agent.posture_joints or batch.qpos is None:
        return None
    final = postures.final_postures(batch.qpos, list(agent.posture_indices))
    if not postures.measurable(*final.shape):
        return None
    if float(np.sqrt(np.mean(np.var(final, axis=0)))) < POSTURE_SPREAD:
        return None
    return postures.posture_synergies(final)


class _PostureValue(ABC):
    """A metric whose value is read from the checkpoint's posture analysis (``value``), or ``None``."""

    @abstractmethod
    def value(self, result: postures.PostureSynergies) -> float:
        """The metric's number in the analysis (each posture metric says which)."""

    def measure(self, context: CheckpointContext) -> float | None:
        """The value of the checkpoint's posture analysis, or ``None`` where it does not apply."""
        result = context.shared(POSTURE_ANALYSIS, posture_analysis_of_checkpoint)
        return None if result is None else float(self.value(result))


@dataclass(frozen=True)
class PostureVAF2(_PostureValue):
    """Share of the final postures' variance that the first two postural synergies explain."""

    name: str = "posture_vaf2"
    direction: Direction = "neither"
    unit: str = ""
    description: str = (
        "VAF of the first two postural synergies: PCA of the R joint postures after the rollouts' last step "
        "(the agent's posture joints; Santello et al. 1998: > 0.8 for human grasps)"
    )
    label: str = "posture VAF₂"
    run_level: tuple[RunLevel, ...] = (
        RunLevel("posture_vaf2", column="extra"),
        RunLevel(
            "posture_vaf2_delta",
            "delta",
            label="Δ posture VAF₂",
            description="posture VAF₂ at the last checkpoint minus at the first: > 0 when the postures "
            "become more coordinated as the policy learns",
            column="extra",
        ),
    )

    def value(self, result: postures.PostureSynergies) -> float:
        """The VAF of two components."""
        return float(result.vaf[1])


@dataclass(frozen=True)
class PostureVAF2Chance(_PostureValue):
    """The same VAF of the postures with each joint's angles permuted across rollouts (no covariation)."""

    name: str = "posture_vaf2_chance"
    direction: Direction = "neither"
    unit: str = ""
    description: str = (
        f"chance level of posture VAF₂: its mean over {postures.CHANCE_SHUFFLES} surrogates whose joints' "
        "angles are permuted independently across the rollouts (what R postures of independent joints give)"
    )
    label: str = "posture VAF₂ (chance)"
    run_level: tuple[RunLevel, ...] = (RunLevel("posture_vaf2_chance", column="extra"),)

    def value(self, result: postures.PostureSynergies) -> float:
        """The chance VAF of two components."""
        return float(result.chance[1])


@dataclass(frozen=True)
class PostureCount(_PostureValue):
    """The number of postural synergies whose VAF reaches ``level`` of the final postures' variance."""

    name: str = "posture_synergies_80"
    direction: Direction = "neither"
    unit: str = ""
    description: str = "postural synergies (PCA of the final postures) that explain 80 % of their variance"
    label: str = "postural synergies (80 %)"
    level: ClassVar[float] = 0.8
    check_tolerance: str = "abs:0.5"

    def value(self, result: postures.PostureSynergies) -> float:
        """The count at this metric's level."""
        return float(result.counts[self.level])

    @property
    def run_level(self) -> tuple[RunLevel, ...]:
        """The final checkpoint's count, an extra column."""
        return (RunLevel(self.name, column="extra"),)


@dataclass(frozen=True)
class PostureCount90(PostureCount):
    """The number of postural synergies for 90 % of the final postures' variance."""

    name: str = "posture_synergies_90"
    description: str = "postural synergies (PCA of the final postures) that explain 90 % of their variance"
    label: str = "postural synergies (90 %)"
    level: ClassVar[float] = 0.9


POSTURE_METRICS = (PostureVAF2(), PostureVAF2Chance(), PostureCount(), PostureCount90())
"""The postural synergy metrics (synbench.builtin registers them in leaderboard-column order)."""

__all__ = [
    "POSTURE_ANALYSIS",
    "POSTURE_METRICS",
    "POSTURE_SPREAD",
    "PostureCount",
    "PostureCount90",
    "PostureVAF2",
    "PostureVAF2Chance",
    "posture_analysis_of_checkpoint",
]
