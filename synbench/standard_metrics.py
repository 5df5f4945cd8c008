"""The standard per-checkpoint metrics (docs/metrics.md §4, §5, §10), as Metric objects over a RolloutBatch.

Each value is computed per rollout and then averaged over the R rollouts. The synergy areas (``sa``,
``spatial_sa``) are in :mod:`synbench.analysis.synergy_analysis`: they share one analysis of the checkpoint's
window.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from synbench.api import AgentInfo, Direction
from synbench.metric_table import RunLevel
from synbench.metrics import energy, ucm
from synbench.rollout import RolloutBatch

if TYPE_CHECKING:  # pragma: no cover
    from synbench.analysis.checkpoint_context import CheckpointContext

PERFORMANCE_DIRECTIONS: dict[str, Direction] = {
    "distance": "higher",
    "tracking_rms": "lower",
    "height_rms": "lower",
    "return": "higher",
    "success": "higher",
    "score": "higher",
    "cost": "lower",
}
"""Performance kind (``AgentInfo.performance``, :data:`synbench.api.PERFORMANCE_KINDS`) → better direction."""
PERFORMANCE_UNITS = {
    "distance": "m",
    "tracking_rms": "m",
    "height_rms": "m",
    "return": "",  # the env's reward units
    "success": "",  # a rate, 0 to 1
    "score": "",  # the task's own units
    "cost": "",
}
PERFORMANCE_LABELS = {
    "distance": "distance",
    "tracking_rms": "RMS error",
    "height_rms": "RMS error",
    "return": "return",
    "success": "success rate",
    "score": "score",
    "cost": "cost",
}
PER_ENERGY_KINDS = ("distance", "return", "success", "score")
"""The kinds whose performance per energy is ``performance_energy`` (higher is better: a distance, a
return, a success rate or a score per unit of energy)."""
EE_INDEX_KINDS = ("tracking_rms", "cost")
"""The kinds whose E-E index is (1 / performance) / energy: an error or a cost, lower is better."""
NON_NEGATIVE_KINDS = ("return", "score")
"""Kinds whose per-energy ratio applies only where every rollout's value is >= 0: a negative numerator
would rank spending more energy as better."""


def _extra(name: str) -> tuple[RunLevel, ...]:
    """The final checkpoint's value, summarised in a leaderboard's extra columns."""
    return (RunLevel(name, column="extra"),)


def performance_per_rollout(batch: RolloutBatch, agent: AgentInfo) -> np.ndarray | None:
    """The task performance of each rollout, shape (R,), per the agent's performance kind.

    ``distance`` (m), ``tracking_rms``/``height_rms`` (RMS error, m), ``return`` (Σ r, reward units),
    ``success`` (1.0 or 0.0: the ``task_score`` flag after the last step), ``score``/``cost`` (the
    ``task_score`` value after the last step). ``None`` for a ``distance`` task whose agent declares
    ``forward_velocity`` unavailable.

    Raises:
        ValueError: an error-based or score-based kind whose env reports no ``task_error`` /
            ``task_score`` signal.
    """
    kind = agent.performance
    if kind == "distance":
        if batch.forward_velocity is None:
            return None
        return energy.distance(batch.forward_velocity, batch.dt)
    if kind == "return":
        return energy.episode_return(batch.reward)
    if kind in ("success", "score", "cost"):
        if batch.task_score is None:
            raise ValueError(
                f"agent '{agent.name}' declares performance '{kind}' but its env reports no 'task_score' "
                "signal"
            )
        return energy.success(batch.task_score) if kind == "success" else energy.final_score(batch.task_score)
    if batch.task_error is None:
        raise ValueError(
            f"agent '{agent.name}' declares performance '{agent.performance}' but its env "
            f"reports no 'task_error' signal"
        )
    return energy.rms_error(batch.task_error)


@dataclass(frozen=True)
class Performance:
    """The task's performance measure (direction depends on the agent's task; see PERFORMANCE_DIRECTIONS)."""

    name: str = "performance"
    direction: Direction = "higher"
    unit: str = "m"
    description: str = (
        "running: distance Σ v_x·dt (m, higher); tracking/squat: RMS error (m, lower); else as the agent "
        "says: return Σ r, success rate, a score (higher) or a cost (lower)"
    )
    label: str = "performance"
    label_by_task: Mapping[str, str] = field(default_factory=lambda: dict(PERFORMANCE_LABELS))
    direction_by_task: Mapping[str, Direction] = field(default_factory=lambda: dict(PERFORMANCE_DIRECTIONS))
    unit_by_task: Mapping[str, str] = field(
        default_factory=lambda: {k: u for k, u in PERFORMANCE_UNITS.items() if u != "m"}
    )
    run_level: tuple[RunLevel, ...] = (
        RunLevel("performance"),
        RunLevel(
            "convergence_steps",
            "settle:0.9",
            label="steps to 90 %",
            unit="steps",
            direction="lower",
            description="env steps from which performance stays within 10 % of its final value, on the "
            "side it came from (a distance >= 0.9·final, an RMS error <= 1.1·final); interpolated",
        ),
    )

    def measure(self, context: CheckpointContext) -> float | None:
        """Mean over rollouts of the per-rollout performance; ``None`` where it was not measured."""
        batch, agent = context.batch, context.agent
        values = performance_per_rollout(batch, agent)
        return None if values is None else float(values.mean())


@dataclass(frozen=True)
class WindowError:
    """The RMS error of error-based tasks over the synergy window only: the tracking once settled.

    ``performance`` is the RMS over the whole rollout, as the thesis defines it (§2.3.1.3), so for the
    arms it includes the reset transient: the arm starts hanging, its fingertip about 0.67 m from the
    Arm3D target, and a controller that tracks within 1 cm once there still scores 4 cm over 1000 steps.
    This metric restricts the same error to the checkpoint's synergy window (arms: steps [300, 700)),
    which separates how well a policy tracks from how fast it gets there.
    """

    name: str = "window_error"
    direction: Direction = "lower"
    unit: str = "m"
    description: str = "RMS error in the synergy window (arms: steps [300, 700), after the reset transient)"
    label: str = "window RMS error"
    run_level: tuple[RunLevel, ...] = (
        RunLevel("window_error", tasks=("tracking_rms", "height_rms"), column="extra"),
    )

    def measure(self, context: CheckpointContext) -> float | None:
        """Mean over rollouts of the RMS of ‖task_error‖ over the window; ``None`` for running tasks."""
        batch, agent = context.batch, context.agent
        if agent.performance == "distance" or batch.task_error is None:
            return None
        window = context.window
        if window is None:  # the rollouts ended before the window: not applicable
            return None
        start, length = window
        return float(energy.rms_error(batch.task_error[:, start : start + length]).mean())


@dataclass(frozen=True)
class Return:
    """Undiscounted episode return Σ_t r_t."""

    name: str = "return"
    direction: Direction = "higher"
    unit: str = ""
    description: str = "undiscounted return Σ_t r_t of the env's reward"
    label: str = "return"
    run_level: tuple[RunLevel, ...] = _extra("return")

    def measure(self, context: CheckpointContext) -> float | None:
        """Mean over rollouts."""
        batch = context.batch
        return float(batch.reward.sum(axis=1).mean())


@dataclass(frozen=True)
class Energy:
    """Mechanical work Σ over physics substeps of Σ_j |τ_j·q̇_j|·dt (thesis eq. 2.2.4 done exactly)."""

    name: str = "energy"
    direction: Direction = "lower"
    unit: str = "J"
    description: str = "mechanical work Σ|τ·q̇|·dt over physics substeps (J)"
    label: str = "energy"
    run_level: tuple[RunLevel, ...] = (RunLevel("energy"),)

    def measure(self, context: CheckpointContext) -> float | None:
        """Mean over rollouts; ``None`` for an agent that declares ``work`` unavailable."""
        batch = context.batch
        if batch.work is None:
            return None
        return float(energy.work_from_steps(batch.work).mean())


def energy_ref_per_rollout(batch: RolloutBatch, agent: AgentInfo) -> np.ndarray | None:
    """The reference code's energy proxy per rollout, shape (R,): Σ|a|·|Δq|, or Σ Δq² for squat tasks.

    ``None`` for an agent that declares ``qpos`` unavailable.
    """
    if batch.qpos is None:
        return None
    if agent.performance == "height_rms":
        return energy.energy_ref_squat(batch.qpos)
    return energy.energy_ref(batch.ctrl, batch.qpos)


def energy_per_rollout(batch: RolloutBatch, agent: AgentInfo, measure: str) -> np.ndarray | None:
    """Per-rollout ``energy`` (J), ``energy_ref`` or ``energy_index``, (R,); ``None`` where not measured."""
    if measure == "energy":
        return None if batch.work is None else energy.work_from_steps(batch.work)
    if measure == "energy_ref":
        return energy_ref_per_rollout(batch, agent)
    if measure == "energy_index":
        return energy.energy_index(batch.ctrl)
    raise ValueError(f"energy measure must be 'energy', 'energy_ref' or 'energy_index', got {measure!r}")


@dataclass(frozen=True)
class EnergyRef:
    """The reference code's energy proxy Σ_t Σ_j |a_j|·|Δq_j| (ctrl units × rad); Σ Δq² for squat tasks."""

    name: str = "energy_ref"
    direction: Direction = "lower"
    unit: str = "ctrl·rad"
    description: str = "reference-code proxy Σ|a|·|Δq| of ctrl and joint angles (squat tasks: Σ Δq²)"
    label: str = "energy (ref.)"
    run_level: tuple[RunLevel, ...] = (RunLevel("energy_ref", tasks=("height_rms",)),)

    def measure(self, context: CheckpointContext) -> float | None:
        """Mean over rollouts; ``None`` for an agent that declares ``qpos`` unavailable."""
        batch, agent = context.batch, context.agent
        values = energy_ref_per_rollout(batch, agent)
        return None if values is None else float(values.mean())


@dataclass(frozen=True)
class EnergyIndex:
    """Σ_t Σ_j a_j² of the applied control (thesis eq. 4.2.3)."""

    name: str = "energy_index"
    direction: Direction = "lower"
    unit: str = "ctrl²"
    description: str = "energy index Σ a² of the applied control"
    label: str = "energy index"
    run_level: tuple[RunLevel, ...] = _extra("energy_index")

    def measure(self, context: CheckpointContext) -> float | None:
        """Mean over rollouts."""
        batch = context.batch
        return float(energy.energy_index(batch.ctrl).mean())


@dataclass(frozen=True)
class PerformanceEnergy:
    """Performance / energy where higher performance is better (:data:`PER_ENERGY_KINDS`): m/J running."""

    name: str = "performance_energy"
    direction: Direction = "higher"
    unit: str = "m/J"
    description: str = (
        "performance / energy (running: distance; also a return, success rate or score), per rollout then "
        "averaged"
    )
    label: str = "perf./energy"
    unit_by_task: Mapping[str, str] = field(
        default_factory=lambda: {k: "1/J" for k in PER_ENERGY_KINDS if k != "distance"}
    )
    run_level: tuple[RunLevel, ...] = (RunLevel("performance_energy", tasks=PER_ENERGY_KINDS),)

    def measure(self, context: CheckpointContext) -> float | None:
        """Mean over rollouts of performance / energy (``settings.energy_measure``).

        ``None`` for error-based tasks (their index is ``ee_index``), a zero energy, where the performance
        or the energy was not measured (an unavailable signal), or for a return or score that is negative
        in some rollout (:data:`NON_NEGATIVE_KINDS`).
        """
        batch, agent, settings = context.batch, context.agent, context.settings
        if agent.performance not in PER_ENERGY_KINDS:
            return None
        spent = energy_per_rollout(batch, agent, settings.energy_measure)
        performance = performance_per_rollout(batch, agent)
        if spent is None or performance is None or np.any(spent <= 0):
            return None
        if agent.performance in NON_NEGATIVE_KINDS and np.any(performance < 0):
            return None
        return float(energy.performance_energy(performance, spent).mean())


@dataclass(frozen=True)
class EEIndex:
    """E-E index (1 / RMS error) / energy for tracking tasks (thesis §2.3.1.3), (1 / cost) / energy."""

    name: str = "ee_index"
    direction: Direction = "higher"
    unit: str = "1/(m·J)"
    description: str = "(1 / RMS tracking error) / energy (tracking tasks; a cost task: (1 / cost) / energy)"
    label: str = "E-E index"
    unit_by_task: Mapping[str, str] = field(default_factory=lambda: {"cost": "1/J"})
    run_level: tuple[RunLevel, ...] = (RunLevel("ee_index", tasks=EE_INDEX_KINDS),)

    def measure(self, context: CheckpointContext) -> float | None:
        """Mean over rollouts; ``None`` for other tasks, and where an error, a cost or the work is <= 0."""
        batch, agent = context.batch, context.agent
        if agent.performance not in EE_INDEX_KINDS or batch.work is None:
            return None
        if agent.performance == "tracking_rms":
            if batch.task_error is None:
                return None
            error = energy.rms_error(batch.task_error)
        else:
            error = performance_per_rollout(batch, agent)
        work = energy.work_from_steps(batch.work)
        if error is None or np.any(work <= 0) or np.any(error <= 0):
            return None
        return float(energy.ee_index(error, work).mean())


def _pair_indices(agent: AgentInfo, key: str) -> tuple[int, int] | None:
    pair = agent.joint_pairs.get(key)
    if pair is None:
        return None
    names = list(agent.joint_names)
    return names.index(pair[0]), names.index(pair[1])


@dataclass(frozen=True)
class JointCorrelation:
    """Pearson r of the two joints named by the agent's ``joint_pairs["joint_correlation"]`` (arms)."""

    name: str = "joint_correlation"
    direction: Direction = "higher"
    unit: str = ""
    description: str = "Pearson r of shoulder and elbow flexion angles over each rollout (arms)"
    label: str = "joint r"
    run_level: tuple[RunLevel, ...] = _extra("joint_correlation")

    def measure(self, context: CheckpointContext) -> float | None:
        """Mean over rollouts; ``None`` without a declared pair, without ``qpos`` or for a constant angle."""
        batch, agent = context.batch, context.agent
        pair = _pair_indices(agent, "joint_correlation")
        if pair is None or batch.qpos is None:
            return None
        try:
            r = energy.joint_correlation(batch.qpos[:, 1:, pair[0]], batch.qpos[:, 1:, pair[1]])
        except ValueError:
            return None
        return float(np.mean(r))


@dataclass(frozen=True)
class GaitPhase:
    """Correlation of the left and right thigh signals: +1 gallop, −1 trot (descriptive, no direction)."""

    name: str = "gait_phase"
    direction: Direction = "neither"
    unit: str = ""
    description: str = "Pearson r of left and right thigh source signals (+1 gallop, −1 trot)"
    label: str = "gait phase"
    run_level: tuple[RunLevel, ...] = _extra("gait_phase")

    def measure(self, context: CheckpointContext) -> float | None:
        """Mean over rollouts; ``None`` without a declared pair or for a constant signal."""
        batch, agent, settings = context.batch, context.agent, context.settings
        pair = _pair_indices(agent, "gait_phase")
        if pair is None:
            return None
        signal = batch.signal(settings.signal)
        try:
            r = energy.gait_phase(signal[:, :, pair[0]], signal[:, :, pair[1]])
        except ValueError:
            return None
        return float(np.mean(r))


UCM_ANALYSIS = "synbench.ucm"
"""The :meth:`~synbench.analysis.checkpoint_context.CheckpointContext.shared` key of the checkpoint's UCM
analysis."""


def ucm_analysis_of_checkpoint(context: CheckpointContext) -> ucm.UCMResult | None:
    """The UCM analysis of a checkpoint's synergy window, with its shuffled-trials surrogate, or ``None``.

    Shared by the four UCM metrics through ``context.shared(UCM_ANALYSIS, …)``: one analysis (and its
    200 shuffles) per checkpoint. Trial r's joint angles at window step t are ``qpos[r, t + 1]`` (the state
    after step t) and its task Jacobian ``task_jacobian[r, t]``, recorded at that state; steps are not
    peak-aligned, since the arms' targets follow one clock in every rollout. Not applicable (``None``): no
    task Jacobian (an agent without :class:`~synbench.capabilities.TaskJacobian`), no window (rollouts too
    short), rollouts flagged degenerate (identical: their variance is rounding noise), no null space
    (rank J = J).
    """
    batch = context.batch
    if batch.task_jacobian is None:
        return None
    analysis = context.analysis
    if analysis.window is None or "degenerate" in (analysis.flag_reason or ""):
        return None
    start, length = analysis.window
    window = slice(start, start + length)
    return ucm.ucm_analysis(
        batch.qpos[:, 1:][:, window], batch.task_jacobian[:, window], shuffles=ucm.SHUFFLES
    )


class _UCMValue:
    """A metric whose value is one field of the checkpoint's UCM analysis (``result_value``), or ``None``.

    ``None`` where the analysis does not apply (:func:`ucm_analysis_of_checkpoint`) or the field is not
    finite (ΔVz at a bound: all variance in one subspace).
    """

    result_value: ClassVar[str]

    def measure(self, context: CheckpointContext) -> float | None:
        """The field of the checkpoint's UCM analysis, or ``None`` where it is not applicable."""
        result = context.shared(UCM_ANALYSIS, ucm_analysis_of_checkpoint)
        value = None if result is None else float(getattr(result, self.result_value))
        return value if value is not None and np.isfinite(value) else None


@dataclass(frozen=True)
class UCMSynergyIndex(_UCMValue):
    """ΔV of the uncontrolled-manifold analysis over the synergy window (docs/metrics.md, "UCM")."""

    name: str = "ucm"
    direction: Direction = "higher"
    unit: str = ""
    description: str = (
        "UCM synergy index ΔV: joint variance across rollouts inside vs orthogonal to the task Jacobian's "
        "null space, per dimension (window mean)"
    )
    label: str = "ΔV (UCM)"
    run_level: tuple[RunLevel, ...] = _extra("ucm")
    result_value: ClassVar[str] = "delta_v"


@dataclass(frozen=True)
class UCMSynergyIndexZ(_UCMValue):
    """ΔVz, the Fisher-type z-transform of ΔV (unbounded; for statistics across seeds)."""

    name: str = "ucm_z"
    direction: Direction = "higher"
    unit: str = ""
    description: str = "UCM synergy index ΔV, Fisher z-transformed: ½ ln((ΔV + d/d_ORT) / (d/d_UCM − ΔV))"
    label: str = "ΔVz (UCM)"
    run_level: tuple[RunLevel, ...] = _extra("ucm_z")
    result_value: ClassVar[str] = "delta_v_z"


@dataclass(frozen=True)
class UCMSynergyIndexZ0(_UCMValue):
    """ΔVz₀ = ΔVz − ½ ln(d_UCM/d_ORT): 0 for isotropic scatter at every d, so comparable across DOF."""

    name: str = "ucm_z0"
    direction: Direction = "higher"
    unit: str = ""
    description: str = (
        "UCM index comparable across DOF: ½ ln((V_UCM/d_UCM)/(V_ORT/d_ORT)) = ΔVz − ½ ln(d_UCM/d_ORT), 0 for "
        "isotropic scatter whatever the dimensions"
    )
    label: str = "ΔVz₀ (UCM)"
    run_level: tuple[RunLevel, ...] = _extra("ucm_z0")
    result_value: ClassVar[str] = "delta_v_z0"


@dataclass(frozen=True)
class UCMCovariation(_UCMValue):
    """ΔV − ΔV_shuffled: what the covariation between joints adds to ΔV (the shuffled-trials control)."""

    name: str = "ucm_excess"
    direction: Direction = "higher"
    unit: str = ""
    description: str = (
        f"ΔV minus the mean ΔV of {ucm.SHUFFLES} shuffled-trials surrogates (each joint's trajectory given "
        "to another rollout, independently per joint): 0 when the joints do not covary"
    )
    label: str = "ΔV − shuffled (UCM)"
    run_level: tuple[RunLevel, ...] = _extra("ucm_excess")
    result_value: ClassVar[str] = "delta_v_excess"


STANDARD_METRICS = (
    Performance(),
    WindowError(),
    Return(),
    Energy(),
    EnergyRef(),
    EnergyIndex(),
    PerformanceEnergy(),
    EEIndex(),
    JointCorrelation(),
    GaitPhase(),
    UCMSynergyIndex(),
    UCMSynergyIndexZ(),
    UCMSynergyIndexZ0(),
    UCMCovariation(),
)
"""The standard metrics (synbench.builtin registers them in leaderboard-column order)."""
