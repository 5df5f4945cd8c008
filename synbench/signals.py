"""The per-step signals of an agent's env: the one table of their shapes, units, signs and sources.

Everything else derives from :data:`SIGNALS` or is tested against it: :data:`synbench.api.REQUIRED_SIGNALS`
and :data:`~synbench.api.OPTIONAL_SIGNALS`, the fields of :class:`synbench.RolloutBatch`, the shape checks
of :func:`synbench.testing.check_agent`, ``synbench signals`` and the signal tables of docs/plugins.md and
docs/metrics.md (``synbench signals --markdown``, compared verbatim by tests/test_docs.py).

Shapes are per env step. Letters: ``J`` the number of actuated joints (the action dimension), ``D`` the
dimension of a task's error vector, ``E`` the number of task coordinates of a tracked point
(``len(TrackedPoint.task_axes)``), ``C`` the number of contact sensors. In shapes ``J`` is a count; as a
unit the joule is written out ("joule (J)").

Only the standard library is imported here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

SourceKind = Literal["env", "core"]


@dataclass(frozen=True)
class Signal:
    """One per-step signal.

    Attributes:
        name: key in ``info[synbench.SIGNALS_KEY]`` and field of :class:`synbench.RolloutBatch`.
        shape: shape of one step's value, e.g. ``"(J,)"``; ``"()"`` is a scalar.
        unit: unit in words.
        meaning: what it is, including its sign convention.
        required: every env must report it after every step, unless the agent declares it unavailable.
        may_be_unavailable: an agent that cannot measure it (e.g. no joint torques: no energy) may list it
            in ``AgentInfo.unavailable_signals``; it is then recorded as absent (``None``) and the metrics
            that need it report "not applicable", never a made-up value.
        source: ``"env"``: the env reports it in ``info[SIGNALS_KEY]``; ``"core"``: synbench's rollout
            collector records it after every step from the env's capability named in ``capability``.
        capability: the capability (:mod:`synbench.capabilities`) whose presence makes it recorded.
    """

    name: str
    shape: str
    unit: str
    meaning: str
    required: bool
    source: SourceKind = "env"
    capability: str | None = None
    may_be_unavailable: bool = False

    @property
    def who(self) -> str:
        """Who computes it, in words (the table's "computed by" column)."""
        if self.source == "core":
            return f"synbench, from the env's `{self.capability}` capability"
        return "the env" if self.required else "the env, where it applies"

    @property
    def requirement(self) -> str:
        """Whether it is required, in words (the table's "required" column)."""
        if not self.required:
            return "no"
        return "yes, unless declared unavailable" if self.may_be_unavailable else "yes"


SIGNALS: tuple[Signal, ...] = (
    Signal(
        "ctrl",
        "(J,)",
        "actuator units (ctrl)",
        "control actually applied, after any mapping (e.g. gait mirroring) and the clamp to the ctrl "
        "range; the default synergy source",
        True,
    ),
    Signal(
        "actuator_force",
        "(J,)",
        "N·m (N for a slide joint)",
        "force or torque the actuator applies to its joint at the end of the step: for a MuJoCo "
        "joint-transmission actuator gear × `data.actuator_force` (= gear × ctrl for a motor)",
        True,
        may_be_unavailable=True,
    ),
    Signal(
        "actuator_velocity",
        "(J,)",
        "rad/s (m/s for a slide joint)",
        "velocity of the actuated joint at the end of the step: for MuJoCo `data.actuator_velocity` / "
        "gear = `qvel` of the joint",
        True,
        may_be_unavailable=True,
    ),
    Signal(
        "work",
        "()",
        "joule (J)",
        "mechanical work of the actuators during the step, Σ over physics substeps of "
        "Σ_j |force_j · velocity_j| · dt_physics, ≥ 0 (the product is the same in joint and actuator "
        "space)",
        True,
        may_be_unavailable=True,
    ),
    Signal(
        "qpos",
        "(J,)",
        "rad (m for a slide joint)",
        "positions of the actuated joints after the step; `reset` also returns them under "
        "`info[SIGNALS_KEY]['qpos']`",
        True,
        may_be_unavailable=True,
    ),
    Signal(
        "forward_velocity",
        "()",
        "m/s",
        "mean forward (x) velocity of the root over the step, so Σ v·dt is the distance; a fixed-base "
        "robot (an arm) reports 0.0 and has no `distance` performance",
        True,
        may_be_unavailable=True,
    ),
    Signal(
        "task_error",
        "(D,)",
        "m",
        "error vector of an error-based task after the step: tracked point − target (D = 3) or height − "
        "target height (D = 1); required by the `tracking_rms` and `height_rms` performance",
        False,
    ),
    Signal(
        "task_score",
        "()",
        "the task's own (a success flag: 1 or 0)",
        "the task's performance measure of the rollout so far, after the step: a success flag (1: the task "
        "is achieved at this step) or a value the env reports (itself, or its mean or sum over the steps so "
        "far, as the agent says); read after a rollout's last step; required by the `success`, `score` and "
        "`cost` performance",
        False,
    ),
    Signal(
        "contacts",
        "(C,)",
        "1 (touching) or 0",
        "foot contacts after the step, for gait diagrams",
        False,
    ),
    Signal(
        "tracked_point",
        "(3,)",
        "m",
        "world position of the tracked point (e.g. a fingertip) after the step",
        False,
        "core",
        "TrackedPoint",
    ),
    Signal(
        "target",
        "(3,)",
        "m",
        "world position of the target it tracks, as the next reward and `task_error` use it",
        False,
        "core",
        "TrackedPoint",
    ),
    Signal(
        "task_jacobian",
        "(E, J)",
        "m/rad (m/m for a slide joint)",
        "∂ tracked_point[task_axes] / ∂ qpos after the step: row e, column j is how fast task coordinate "
        "e moves per unit of actuated joint j (its null space leaves the task variable unchanged)",
        False,
        "core",
        "TaskJacobian",
    ),
)
"""Every signal, required ones first (the order of :class:`synbench.RolloutBatch`'s fields)."""

BY_NAME = {signal.name: signal for signal in SIGNALS}
REQUIRED = tuple(s.name for s in SIGNALS if s.required)
OPTIONAL = tuple(s.name for s in SIGNALS if not s.required)
FROM_CAPABILITIES = tuple(s.name for s in SIGNALS if s.source == "core")
MAY_BE_UNAVAILABLE = tuple(s.name for s in SIGNALS if s.may_be_unavailable)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def markdown_table() -> str:
    """The signal table as Markdown (docs/plugins.md and docs/metrics.md hold it verbatim)."""
    lines = [
        "| signal | shape per step | unit | meaning and sign | required | computed by |",
        "|---|---|---|---|---|---|",
    ]
    for s in SIGNALS:
        cells = (f"`{s.name}`", s.shape, s.unit, s.meaning, s.requirement, s.who)
        lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines) + "\n"


__all__ = [
    "BY_NAME",
    "FROM_CAPABILITIES",
    "MAY_BE_UNAVAILABLE",
    "OPTIONAL",
    "REQUIRED",
    "SIGNALS",
    "Signal",
    "markdown_table",
]
