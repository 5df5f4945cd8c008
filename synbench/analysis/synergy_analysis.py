"""The synergy analysis of one checkpoint (window, areas, curves, near-static flag) and its metrics.

The analysis runs once per checkpoint
(:attr:`synbench.analysis.checkpoint_context.CheckpointContext.analysis`); the metrics ``sa``, ``spatial_sa``,
``window_length`` and ``flagged`` are registered :class:`synbench.api.Metric` objects like any other, reading
that one analysis. ``sa`` declares the run-level values FSA, DSA and SEA (docs/metrics.md §2: SA(last),
SA(last) − SA(first), max SA − min SA over the run's checkpoints in training order).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from synbench.api import AgentInfo, Direction, EvaluationSettings, WindowSpec
from synbench.metric_table import RunLevel, SynergyMeasure
from synbench.metrics import synergy
from synbench.rollout import RolloutBatch


@dataclass
class CheckpointAnalysis:
    """Synergy analysis of one checkpoint.

    Attributes:
        window: (start, length) of the synergy window, in env steps; ``None`` where the rollouts end
            before the window does (then the checkpoint is flagged and its synergy is not applicable).
        metrics: ``sa``, ``spatial_sa`` (``None`` where undefined), ``window_length`` (steps),
            ``rollout_spread`` (``None`` for a flat signal), ``movement`` (the flag rule's mean temporal
            std of the commanded signal in the window, signal units), ``saturation`` (the share of those
            commands at the limits, |a| >= :data:`SATURATED`) and ``flagged`` (1.0 or 0.0).
        curves: ``spatiotemporal_r2`` (K,), ``spatial_r2`` (J,), ``spatial_loadings`` (J,).
        flag_reason: why the checkpoint is flagged near-static, or ``None``.
    """

    window: tuple[int, int] | None
    metrics: dict[str, float | None] = field(default_factory=dict)
    curves: dict[str, list[float]] = field(default_factory=dict)
    flag_reason: str | None = None


def analyse_synergy(batch: RolloutBatch, info: AgentInfo, settings: EvaluationSettings) -> CheckpointAnalysis:
    """Window, spatiotemporal and spatial synergy of one checkpoint, and whether it is near-static.

    A checkpoint is flagged when rollout 0 of a running task covers less than ``static_distance``
    metres, or when the windowed source signal barely moves (mean over joints and rollouts of the
    temporal standard deviation below ``static_signal_std``; under motor noise, of the commanded action:
    :func:`still_signal`): a flat signal is trivially easy to reconstruct and scores a misleadingly high
    synergy level (thesis §5.3). It is also flagged as
    degenerate when its rollouts are (nearly) identical (:func:`synergy.rollout_spread` below
    ``degenerate_spread``): then R²₁ = 1 and SA = K − 1 whatever the joints do.
    """
    window = settings.window
    signal = batch.signal(settings.signal)
    short = window_not_reached(batch.n_steps, window)
    if short is not None:  # the rollouts ended early (terminated or truncated): no window to analyse
        names = ("sa", "spatial_sa", "rollout_spread", "window_length", "movement", "saturation")
        metrics = dict.fromkeys(names)
        return CheckpointAnalysis(None, {**metrics, "flagged": 1.0}, {}, short)
    if window.kind == "distance":
        if batch.forward_velocity is None:  # refused when the suite is expanded; kept for direct callers
            raise ValueError(
                f"agent '{info.name}' declares forward_velocity unavailable, so it has no distance window; "
                "give it a fixed window"
            )
        start, length = synergy.distance_window(
            batch.forward_velocity[0], batch.dt, window.start, float(window.distance)
        )
    else:
        start, length = synergy.fixed_window(batch.n_steps, window.start, int(window.length))
    analysis = CheckpointAnalysis(window=(start, length))
    reasons = []
    if window.kind == "distance":
        travelled = float(np.sum(batch.forward_velocity[0]) * batch.dt)
        if abs(travelled) < settings.static_distance:
            reasons.append(f"rollout 0 travelled {travelled:.3g} m < {settings.static_distance:g} m")
    spread = float(signal[:, start : start + length].std(axis=1).mean())
    flat_signal, which = still_signal(batch, signal)
    still = (
        spread if flat_signal is signal else float(flat_signal[:, start : start + length].std(axis=1).mean())
    )
    analysis.metrics["movement"] = still
    at_limits = np.abs(flat_signal[:, start : start + length]) >= SATURATED
    analysis.metrics["saturation"] = float(np.mean(at_limits))
    if still < settings.static_signal_std:
        reasons.append(f"signal std {still:.3g} < {settings.static_signal_std:g}{which}")
    if spread >= settings.static_signal_std:  # a flat signal is flagged already
        between = synergy.rollout_spread(signal, start, length, settings.align)
        analysis.metrics["rollout_spread"] = between
        if between < settings.degenerate_spread:
            reasons.append(
                f"{DEGENERATE}: rollouts identical (spread {between:.3g} < {settings.degenerate_spread:g}), "
                f"so R²₁ = 1 and SA is maximal"
            )
    else:
        analysis.metrics["rollout_spread"] = None
    analysis.flag_reason = "; ".join(reasons) or None
    components = min(settings.components, batch.n_rollouts)
    try:
        st = synergy.spatiotemporal_synergy(
            signal, start, length, components, settings.variant, settings.rule, settings.align
        )
        analysis.metrics["sa"] = st.area
        analysis.curves["spatiotemporal_r2"] = st.r2.tolist()
    except ValueError as exc:  # zero-variance signal: undefined, recorded as missing and flagged
        analysis.metrics["sa"] = None
        analysis.flag_reason = analysis.flag_reason or f"synergy undefined: {exc}"
    try:
        sp = synergy.spatial_synergy(signal, start, length, settings.rule, settings.align)
        analysis.metrics["spatial_sa"] = sp.area
        analysis.curves["spatial_r2"] = sp.r2.tolist()
        analysis.curves["spatial_loadings"] = sp.loadings.tolist()
    except ValueError:
        analysis.metrics["spatial_sa"] = None
    analysis.metrics["window_length"] = float(length)
    analysis.metrics["flagged"] = float(analysis.flag_reason is not None)
    return analysis


def still_signal(batch: RolloutBatch, signal: np.ndarray) -> tuple[np.ndarray, str]:
    """The signal that flag rule 2 (a flat signal) reads, and what the flag reason adds to say which.

    The source ``signal`` (R, T, J), except under motor noise (``batch.applied_action`` recorded): then the
    policy's commanded ``action`` (R, T, A), since the added noise alone (std 0.02 of the action half-range
    already exceeds the default threshold 0.01) would lift a policy that holds still above the threshold.
    """
    if batch.applied_action is None:
        return signal, ""
    return batch.action, " (the commanded action, without the motor noise)"


SATURATED = 0.999
"""A command with |a| at or above this is at the actuator limits (±1: every agent synbench ships, and SB3's
normalised action spaces)."""

DEGENERATE = "degenerate"
"""How a degenerate checkpoint's flag reason begins (identical rollouts: SA is maximal by construction)."""


def is_degenerate(flag_reason: str | None) -> bool:
    """Whether a checkpoint's stored ``flag_reason`` includes the degenerate reason (flag rule 5)."""
    return any(reason.startswith(DEGENERATE) for reason in (flag_reason or "").split("; "))


def window_not_reached(n_steps: int, window: WindowSpec) -> str | None:
    """Why rollouts of ``n_steps`` steps cannot hold the synergy ``window``, or ``None`` if they can.

    A fixed window [s, s + L) needs ``n_steps >= s + L``; a distance window needs ``n_steps >= s + 2``
    (at least two steps after its start). This is the rule of docs/metrics.md ("Window"): rollouts that
    end early are cut to the shortest, and a checkpoint whose shortest rollout ends before the window
    does is flagged, its synergy not applicable, instead of computed on a window that does not exist.
    """
    if window.kind == "fixed":
        end = window.start + int(window.length or 0)
        if n_steps < end:
            return (
                f"rollouts too short: the shortest ended after {n_steps} steps, before the fixed synergy "
                f"window [{window.start}, {end}) ends"
            )
        return None
    if n_steps < window.start + 2:
        return (
            f"rollouts too short: the shortest ended after {n_steps} steps, before the distance window "
            f"starting at step {window.start} has 2 steps"
        )
    return None


class _Analysed(Protocol):
    """What :class:`_AnalysisMetric` reads of a :class:`synbench.CheckpointContext`.

    That class builds on this module; naming it here by its shape keeps the import one way.
    """

    @property
    def analysis(self) -> CheckpointAnalysis:
        """The checkpoint's synergy analysis."""
        ...


@dataclass(frozen=True)
class _AnalysisMetric:
    """A metric whose value is one entry of the checkpoint's synergy analysis."""

    name: str
    direction: Direction
    unit: str
    description: str
    label: str
    run_level: tuple[RunLevel, ...]
    synergy: SynergyMeasure | None = None

    def measure(self, context: _Analysed) -> float | None:
        """The analysis's value of this metric (``None`` where undefined)."""
        return context.analysis.metrics[self.name]


SURFACE_AREA = _AnalysisMetric(
    name="sa",
    direction="higher",
    unit="",
    description="spatiotemporal synergy surface area ∫₁ᴷ R² dk of the checkpoint's windowed actions",
    label="SA",
    run_level=(
        RunLevel("fsa", "final", label="FSA", description="final surface area SA(last)", respects_flags=True),
        RunLevel(
            "dsa", "delta", label="DSA", description="SA(last) − SA(first), signed", respects_flags=True
        ),
        RunLevel(
            "sea",
            "range",
            label="SEA",
            direction="lower",
            description="synergy exploration area max SA − min SA (the thesis's ASA)",
            respects_flags=True,
        ),
    ),
    synergy=SynergyMeasure("area", across_trials=True),
)
SPATIAL_SURFACE_AREA = _AnalysisMetric(
    name="spatial_sa",
    direction="higher",
    unit="",
    description="spatial synergy surface area ∫₁ᴶ R² dk (VAF over joints)",
    label="spatial SA",
    run_level=(
        RunLevel("spatial_sa", description="spatial SA at the final checkpoint: how few joint-space "
                 "directions reconstruct the movement (the synergy measure that passes its controls)"),
        RunLevel(
            "spatial_sea",
            "range",
            label="spatial SEA",
            direction="lower",
            description="max − min of the spatial SA over the run's checkpoints: SEA of the within-movement "
            "coordination, which identical rollouts do not inflate (docs/controls.md)",
        ),
    ),
    synergy=SynergyMeasure("area"),
)
WINDOW_LENGTH = _AnalysisMetric(
    name="window_length",
    direction="neither",
    unit="steps",
    description="length of the synergy window (distance windows depend on the policy's speed)",
    label="window",
    run_level=(),
)
MOVEMENT = _AnalysisMetric(
    name="movement",
    direction="neither",
    unit="",
    description="mean over joints and rollouts of the temporal std of the commanded signal in the window "
    "(the near-static flag's statistic; the scale the synergy controls are built at)",
    label="movement",
    run_level=(),
)
SATURATION = _AnalysisMetric(
    name="saturation",
    direction="neither",
    unit="",
    description="share of the commanded signal's samples in the window at the actuator limits (|a| >= 0.999)",
    label="saturation",
    run_level=(),
)
ROLLOUT_SPREAD = _AnalysisMetric(
    name="rollout_spread",
    direction="neither",
    unit="",
    description="relative spread between the rollouts in the window (0: identical rollouts, degenerate)",
    label="rollout spread",
    run_level=(RunLevel("min_rollout_spread", "min", label="min. rollout spread", column="extra"),),
)
FLAGGED = _AnalysisMetric(
    name="flagged",
    direction="lower",
    unit="",
    description="1 if the checkpoint is flagged near-static (or its synergy is undefined), else 0",
    label="flagged",
    run_level=(
        RunLevel(
            "flagged_checkpoints",
            "sum",
            label="flagged",
            description="number of checkpoints flagged near-static",
            column="extra",
        ),
    ),
)

SYNERGY_METRICS = (
    SURFACE_AREA,
    SPATIAL_SURFACE_AREA,
    WINDOW_LENGTH,
    ROLLOUT_SPREAD,
    MOVEMENT,
    SATURATION,
    FLAGGED,
)
"""Always computed: the synergy analysis is what synbench measures."""
