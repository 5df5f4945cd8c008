"""Controls with a known answer for the synergy metrics: synthetic policies of known synergy.

A metric that claims to measure synergy must rank policies whose number of synergies is known, under
every evaluation protocol, and must not score as coordination what is not. This module makes such
policies and runs synbench's own per-checkpoint synergy analysis
(:func:`synbench.synergy_analysis.analyse_synergy`) on them:

- **positive controls** (:func:`latent_actions`): J joints driven by k latent oscillators through a fixed
  mixing matrix M (J × k), the model of the thesis's eq. (1.1.1): rollout r's action is
  a_r(t) = A · M · diag(c_r) · w(t), w_p(t) = sin(2π t / P_p + φ_p) with fixed periods and phases, and
  per-rollout amplitudes c_r,p ~ U(0.5, 1.5) (the mixing weights that change between trials), A scaled so
  that every policy has the same RMS action (:data:`RMS`, whatever k: otherwise a fixed-std noise would be
  a smaller share of the policies with more latents). The spatiotemporal matrix has rank k and the
  spatial one rank k, so a valid synergy area falls as k grows (k = 1, 2, 3, J);
- **negative controls**: a still policy (a ≡ 0: nothing moves) and R copies of one rollout (identical
  trials of the k = J policy). Neither may score as coordination: the analysis must flag them
  (near-static, degenerate), or, under a noise that moves them, their area must not exceed that of the
  k = J policy (no synergy) whose trials differ. The copies do not apply to the spatial SA, a
  within-movement measure that replicating a rollout leaves unchanged by definition;
- **protocols** (:data:`PROTOCOLS`): the evaluation choices of the robustness grid
  (:mod:`synbench.robustness`): no variability, motor noise at three doses, signal-dependent noise, each
  with the rollouts peak-aligned or not. Noise is drawn as the collector draws it
  (:func:`synbench.variability.applied_action` from each rollout's Generator).

:func:`control_table` gives, per metric × R² variant × protocol, the areas of every control and whether
the metric passes (strictly falling in k, negative controls not scored as coordination). docs/controls.md
shows the table and a figure; tests/test_controls.py holds the verdicts.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from synbench.api import AgentInfo, EvaluationSettings, WindowSpec
from synbench.rollout import RolloutBatch
from synbench.synergy_analysis import analyse_synergy
from synbench.variability import NO_VARIABILITY, NOISE_KINDS, Variability, applied_action, rollout_generator

JOINTS = 7
"""Joints of the synthetic policies (Arm3D's largest DOF)."""

LATENTS = (1, 2, 3, JOINTS)
"""The numbers of synergies of the positive controls; k = J is full-dimensional."""

ROLLOUTS, STEPS, WINDOW = 10, 700, (300, 400)
"""R rollouts of T steps, and the fixed window (start, length) the arms use."""

PERIODS = (125.0, 87.0, 61.0, 173.0, 49.0, 109.0, 67.0)
"""The latent oscillators' periods in steps (the first is the arms' 0.4 Hz at dt 0.02 s: 125 steps)."""

RMS = 0.15
"""RMS of every policy's commanded actions (SAC's Arm3D actions have a temporal std of 0.16–0.19)."""


@dataclass(frozen=True)
class ControlProtocol:
    """One evaluation protocol of the controls: a variability and an alignment."""

    name: str
    variability: Variability
    align: str


PROTOCOLS: tuple[ControlProtocol, ...] = tuple(
    ControlProtocol(f"{name}{'' if align == 'peak' else '-noalign'}", variability, align)
    for align in ("peak", "none")
    for name, variability in (
        ("none", NO_VARIABILITY),
        ("motor-0.01", Variability("motor_noise", std=0.01)),
        ("motor-0.02", Variability("motor_noise", std=0.02)),
        ("motor-0.05", Variability("motor_noise", std=0.05)),
        ("signal-0.1", Variability("signal_noise", std=0.1)),
    )
)
"""The protocols of :mod:`synbench.robustness`'s grid, each with and without the peak alignment."""

METRICS = ("sa:reference", "sa:vaf", "sa:ral", "spatial_sa")
"""The synergy areas under test: the spatiotemporal SA in each R² variant, and the spatial SA."""


def mixing_matrix(k: int, joints: int = JOINTS, seed: int = 0) -> np.ndarray:
    """A fixed J × k mixing matrix with unit-norm columns (k = J: a random rotation-like full-rank M)."""
    m = np.random.default_rng([seed, k]).normal(size=(joints, k))
    return m / np.linalg.norm(m, axis=0)


def latent_actions(
    k: int, joints: int = JOINTS, rollouts: int = ROLLOUTS, steps: int = STEPS, seed: int = 0
) -> np.ndarray:
    """The commanded actions of a policy with k synergies, (R, T, J), in [−1, 1] (see the module docstring).

    Args:
        k: number of latent oscillators, 1 <= k <= J.
        joints: J.
        rollouts: R.
        steps: T.
        seed: seed of M, the phases and the per-rollout amplitudes.
    """
    if not 1 <= k <= joints:
        raise ValueError(f"k must be in [1, {joints}], got {k}")
    rng = np.random.default_rng([seed, k, 1])
    t = np.arange(steps)
    phases = rng.uniform(0, 2 * np.pi, size=k)
    latent = np.sin(2 * np.pi * t[:, None] / np.array(PERIODS[:k]) + phases)  # (T, k)
    amplitudes = rng.uniform(0.5, 1.5, size=(rollouts, k))  # (R, k): the trial-to-trial mixing weights
    actions = np.einsum("rk,tk,jk->rtj", amplitudes, latent, mixing_matrix(k, joints, seed))
    return np.clip(actions * (RMS / np.sqrt(np.mean(actions**2))), -1.0, 1.0)


def still_actions(joints: int = JOINTS, rollouts: int = ROLLOUTS, steps: int = STEPS) -> np.ndarray:
    """A policy that holds still: a ≡ 0, (R, T, J)."""
    return np.zeros((rollouts, steps, joints))


def copied_actions(
    joints: int = JOINTS, rollouts: int = ROLLOUTS, steps: int = STEPS, seed: int = 0
) -> np.ndarray:
    """R copies of one rollout of the full-dimensional (k = J) policy, (R, T, J): identical trials."""
    one = latent_actions(joints, joints, 1, steps, seed)
    return np.repeat(one, rollouts, axis=0)


def apply_protocol(actions: np.ndarray, variability: Variability, seed: int = 0) -> RolloutBatch:
    """The rollouts as the collector would record them under ``variability``: commanded and applied.

    Rollout r draws its noise from :func:`~synbench.variability.rollout_generator` of ``seed + r``, the
    normals the collector draws one step at a time (J per step; one draw of T × J gives the same numbers),
    through :func:`~synbench.variability.applied_action`; ``ctrl`` is the applied action.
    """
    rollouts, steps, joints = actions.shape
    applied = None
    if variability.kind in NOISE_KINDS:
        low, high = -np.ones((steps, joints)), np.ones((steps, joints))
        applied = np.stack(
            [
                applied_action(variability, actions[r], low, high, rollout_generator(seed + r))
                for r in range(rollouts)
            ]
        )
    elif variability.active:
        raise ValueError(f"the controls model motor and signal noise, not {variability.kind!r}")
    ctrl = actions if applied is None else applied
    return RolloutBatch(
        dt=0.02,
        action=actions,
        ctrl=ctrl,
        actuator_force=None,
        actuator_velocity=None,
        work=None,
        qpos=None,
        forward_velocity=None,
        reward=np.zeros((rollouts, steps)),
        applied_action=applied,
    )


def control_info(joints: int) -> AgentInfo:
    """The synthetic agent of the controls: J joints, dt 0.02 s, the arms' fixed window."""
    names = tuple(f"j{i}" for i in range(joints))
    window = WindowSpec("fixed", WINDOW[0], length=WINDOW[1])
    return AgentInfo("synthetic", {}, names, names, 0.02, "tracking_rms", window)


def control_settings(metric: str, protocol: ControlProtocol, joints: int) -> EvaluationSettings:
    """The evaluation settings of ``metric`` (its R² variant) under ``protocol``."""
    variant = metric.split(":", 1)[1] if metric.startswith("sa:") else "reference"
    return EvaluationSettings(
        rollouts=ROLLOUTS,
        steps=STEPS,
        components=ROLLOUTS - 1,
        variant=variant,
        rule="simpson",
        signal="ctrl",
        align=protocol.align,
        window=control_info(joints).window,
        static_distance=1.0,
        static_signal_std=0.01,
        exclude_flagged=False,
        variability=protocol.variability,
    )


@dataclass(frozen=True)
class ControlScore:
    """One control's area under one metric and protocol, and whether the analysis flagged it."""

    area: float | None
    flag_reason: str | None

    @property
    def flagged(self) -> bool:
        """Flagged near-static or degenerate (its synergy is then not read as coordination)."""
        return self.flag_reason is not None


def score(actions: np.ndarray, metric: str, protocol: ControlProtocol, seed: int = 0) -> ControlScore:
    """The synergy area ``metric`` (:data:`METRICS`) of ``actions`` (R, T, J) evaluated under ``protocol``."""
    joints = actions.shape[2]
    batch = apply_protocol(actions, protocol.variability, seed)
    analysis = analyse_synergy(batch, control_info(joints), control_settings(metric, protocol, joints))
    name = "spatial_sa" if metric == "spatial_sa" else "sa"
    return ControlScore(analysis.metrics[name], analysis.flag_reason)


def control_row(metric: str, protocol: ControlProtocol, seed: int = 0) -> dict:
    """The controls under one metric and protocol, and the verdict.

    Returns:
        ``{"metric", "protocol", "areas": {k: area}, "ranked", "still", "copies", "negatives_ok", "passes"}``:
        ``ranked`` when the area falls strictly from k = 1 to k = J; a negative control (``still``,
        ``copies``: ``{"area", "flag"}``) is ok when it is flagged or its area does not exceed the k = J
        control's; ``passes`` = ranked and both negative controls ok.
    """
    areas = {k: score(latent_actions(k, seed=seed), metric, protocol, seed).area for k in LATENTS}
    values = [areas[k] for k in LATENTS]
    ranked = all(v is not None for v in values) and all(a > b for a, b in itertools.pairwise(values))
    floor = areas[JOINTS]
    negatives = {}
    for name, actions in (("still", still_actions()), ("copies", copied_actions(seed=seed))):
        s = score(actions, metric, protocol, seed)
        applies = not (name == "copies" and metric == "spatial_sa")
        ok = not applies or s.flagged or s.area is None or (floor is not None and s.area <= floor)
        negatives[name] = {"area": s.area, "flag": s.flag_reason, "ok": bool(ok), "applies": applies}
    negatives_ok = all(n["ok"] for n in negatives.values())
    return {
        "metric": metric,
        "protocol": protocol.name,
        "areas": areas,
        "ranked": bool(ranked),
        **negatives,
        "negatives_ok": negatives_ok,
        "passes": bool(ranked and negatives_ok),
    }


def control_table(seed: int = 0, protocols: tuple[ControlProtocol, ...] = PROTOCOLS) -> list[dict]:
    """:func:`control_row` for every metric of :data:`METRICS` under every protocol."""
    return [control_row(metric, protocol, seed) for metric in METRICS for protocol in protocols]


__all__ = [
    "JOINTS",
    "LATENTS",
    "METRICS",
    "PROTOCOLS",
    "ControlProtocol",
    "ControlScore",
    "apply_protocol",
    "control_info",
    "control_row",
    "control_settings",
    "control_table",
    "copied_actions",
    "latent_actions",
    "mixing_matrix",
    "score",
    "still_actions",
]
