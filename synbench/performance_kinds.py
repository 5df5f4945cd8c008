"""The performance measures an agent may declare (``AgentInfo.performance``) and what each reads.

docs/metrics.md §4 defines each; :mod:`synbench.standard_metrics` computes them. Only the standard library
is imported here.
"""

from __future__ import annotations

from collections.abc import Sequence

PERFORMANCE_KINDS = ("distance", "tracking_rms", "height_rms", "return", "success", "score", "cost")
"""Every performance kind: ``distance`` (m, higher; the ``forward_velocity`` signal), ``tracking_rms`` and
``height_rms`` (m, lower; ``task_error``), ``return`` (Σ r, higher), and, read from the ``task_score``
signal after a rollout's last step, ``success`` (a rate, higher), ``score`` (higher) and ``cost`` (lower)."""

TASK_SCORE_KINDS = ("success", "score", "cost")
"""The performance kinds read from the ``task_score`` signal after a rollout's last step."""


def agent_info_problem(
    name: str, performance: str, posture_joints: Sequence[str], joint_names: Sequence[str]
) -> str | None:
    """Why an ``AgentInfo`` with these values is invalid, or ``None``.

    Invalid: a performance kind not in :data:`PERFORMANCE_KINDS`, posture joints not among its joints.
    """
    if performance not in PERFORMANCE_KINDS:
        return f"agent '{name}': performance {performance!r} is not one of {', '.join(PERFORMANCE_KINDS)}"
    unknown = [joint for joint in posture_joints if joint not in joint_names]
    if unknown:
        return f"agent '{name}': posture_joints names {unknown}, which are not among its joint_names"
    return None


__all__ = ["PERFORMANCE_KINDS", "TASK_SCORE_KINDS", "agent_info_problem"]
