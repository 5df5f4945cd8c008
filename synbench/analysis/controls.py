"""Controls with a known answer for the synergy metrics: synthetic policies of known synergy.

A metric that claims to measure synergy must rank policies whose number of synergies is known, under the
evaluation protocol and at the shape it is read at, and must not score as coordination what is not. This
module makes such policies, as hard as trained ones, for any shape (:class:`ControlShape`: joints J,
rollouts R, window length L, the policies' movement and saturation) and protocol (:class:`ControlProtocol`:
trial-to-trial variability, alignment):

- **open-loop positive controls** (:func:`latent_actions`): J joints driven by k latent oscillators
  through a fixed mixing matrix M (J × k, unit columns), the model of the thesis's eq. (1.1.1): rollout r
  commands a_r(t) = g · M · diag(c_r) · w(t), w_p(t) = sin(2π t / P_p + φ_p), with per-rollout amplitudes
  c_r,p = s_p · u_r,p, u ~ U(0.5, 1.5) (the mixing weights that change between trials). The synergies are
  of **unequal strength**, s_p = 1/p: their variances fall as 1 : 1/4 : 1/9 …, the first carrying most
  (trained SAC policies on the 7-DOF arm: median λ₂/λ₁ ≈ 0.3, λ₃/λ₂ ≈ 0.5 of their spatial PCA;
  1/p gives 0.25 and 0.44). The gain g matches the run's movement (:attr:`ControlShape.movement`), and
  the commands are **clipped at the actuator limits** [−1, 1]; a second family (``saturating``) sets g so
  that :data:`SATURATING_SHARE` of the samples (or the run's own share, if larger) hit the limits, as
  bang-bang policies do;
- **closed-loop positive controls** (:func:`closed_loop_batch`, J ≥ 4): a PD controller tracks the k
  mixed latents on the first ⌈J/2⌉ joints and holds the others at 0, each joint a damped unit mass driven
  by the applied action; under noise every command also corrects the noise it caused (feedback), so the
  commanded actions are a controller's, not a generator's;
- **negative controls**: a still policy (a ≡ 0), the same PD controller holding every joint at 0 (still,
  but reacting to the noise), and R copies of one rollout of the k = J policy (identical trials). None
  may score as coordination: the analysis must flag them (near-static, degenerate), or their value must
  not read more synergy than the k = J policy (no synergy) whose trials differ. The copies do not apply
  to a metric that reads the movement within rollouts (:attr:`synbench.api.SynergyMeasure.across_trials`):
  replicating a rollout leaves it unchanged by definition.
- **protocols** (:data:`PROTOCOLS`): the evaluation choices of the robustness grid (no variability, motor
  noise at three doses, signal-dependent noise), each with the rollouts peak-aligned or not. The noise is
  drawn as the collector draws it, from each rollout's Generator
  (:func:`synbench.variability.rollout_generator`), in the open loop through
  :func:`synbench.variability.applied_action`, in the closed loop step by step.

:mod:`synbench.analysis.validity` measures every synergy metric on these controls at a run's own shape and
protocol and decides pass or fail; docs/controls.md shows the table at the arms' shape.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from synbench.api import AgentInfo, EvaluationSettings, WindowSpec
from synbench.rollout import RolloutBatch
from synbench.variability import NO_VARIABILITY, NOISE_KINDS, Variability, applied_action, rollout_generator

SATURATING_SHARE = 0.25
"""Share of the ``saturating`` family's samples at the actuator limits (or the run's own, if larger)."""

CONTROL_SEEDS = (0, 1, 2)
"""Each control is drawn with these seeds (mixing, phases, amplitudes) and its values averaged: with 10
trials one draw of the amplitudes can swap two neighbouring k by chance."""

LEAD = 100
"""Steps simulated before the synergy window (the closed loop's transient settles in them)."""


@dataclass(frozen=True)
class ControlShape:
    """The shape of a run's synergy analysis, which the controls are built at.

    Attributes:
        joints: J, the agent's actuators.
        rollouts: R, evaluation rollouts per checkpoint.
        window: L, the synergy window's length in steps (a distance window: the run's median).
        movement: the policies' movement, the mean over joints and rollouts of the temporal standard
            deviation of the commanded action in the window (ctrl units; the same statistic as the
            near-static flag's, docs/metrics.md §3).
        saturation: the share of the policies' windowed commands at the actuator limits, in [0, 1].
        dt: seconds per env step (only recorded; periods are in steps).
    """

    joints: int = 7
    rollouts: int = 10
    window: int = 400
    movement: float = 0.15
    saturation: float = 0.0
    dt: float = 0.02

    @property
    def steps(self) -> int:
        """T of the control rollouts: :data:`LEAD` steps, then the window."""
        return LEAD + self.window

    def latents(self) -> tuple[int, ...]:
        """The k of the open-loop positive controls: 1, 2, 3 and J (those ≤ J, distinct)."""
        return tuple(sorted({k for k in (1, 2, 3, self.joints) if k <= self.joints}))

    def driven(self) -> int:
        """Joints the closed-loop controller drives (the first ⌈J/2⌉; the rest it holds)."""
        return math.ceil(self.joints / 2)

    def closed_loop_latents(self) -> tuple[int, ...]:
        """The k of the closed-loop controls: 1..3 within the driven joints; none for J < 4."""
        if self.joints < 4:
            return ()
        return tuple(k for k in (1, 2, 3) if k <= self.driven())

    def words(self) -> str:
        """The shape in words, for reports."""
        return (
            f"{self.joints} joints, {self.rollouts} rollouts, window {self.window} steps, movement std "
            f"{self.movement:.2g}, {self.saturation:.0%} of commands at the limits"
        )


ARM_SHAPE = ControlShape()
"""The shape docs/controls.md shows: the 7-DOF arm's, 10 rollouts, its fixed window of 400 steps."""


@dataclass(frozen=True)
class ControlProtocol:
    """One evaluation protocol of the controls: a variability and an alignment."""

    name: str
    variability: Variability
    align: str


def protocol_name(variability: Variability, align: str) -> str:
    """The grid's short name of a protocol, e.g. ``motor-0.02`` or ``none-noalign``."""
    base = {"motor_noise": "motor", "signal_noise": "signal"}.get(variability.kind, variability.kind)
    if variability.std is not None:
        base = f"{base}-{variability.std:g}"
    elif variability.scale is not None:
        base = f"{base}-{variability.scale:g}"
    return base if align == "peak" else f"{base}-noalign"


PROTOCOLS: tuple[ControlProtocol, ...] = tuple(
    ControlProtocol(protocol_name(variability, align), variability, align)
    for align in ("peak", "none")
    for variability in (
        NO_VARIABILITY,
        Variability("motor_noise", std=0.01),
        Variability("motor_noise", std=0.02),
        Variability("motor_noise", std=0.05),
        Variability("signal_noise", std=0.1),
    )
)
"""The protocols of :mod:`synbench.analysis.robustness`'s grid, each with and without the peak alignment."""


# --------------------------------------------------------------------------------------------------
# the policies
# --------------------------------------------------------------------------------------------------
def period(p: int) -> float:
    """The period in steps of latent oscillator p (0-based).

    The first seven as the arms' controls had them (125 steps: the arms' 0.4 Hz at dt 0.02 s), then a
    golden-ratio sequence in [45, 185).
    """
    first = (125.0, 87.0, 61.0, 173.0, 49.0, 109.0, 67.0)
    if p < len(first):
        return first[p]
    return 45.0 + 140.0 * ((p * 0.6180339887498949) % 1.0)


def strengths(k: int) -> np.ndarray:
    """s_p = 1/p, p = 1..k: the latents' amplitudes (their variances fall as 1/p²), (k,)."""
    return 1.0 / np.arange(1, k + 1)


def mixing_matrix(k: int, joints: int, seed: int = 0) -> np.ndarray:
    """A fixed J × k mixing matrix with unit-norm columns (Gaussian, then normalised)."""
    m = np.random.default_rng([seed, k]).normal(size=(joints, k))
    return m / np.linalg.norm(m, axis=0)


def latent_mixture(
    k: int, shape: ControlShape, seed: int = 0, rollouts: int | None = None, equal: bool = False
) -> np.ndarray:
    """The unscaled commands of a policy with k synergies, Σ_p M_jp c_rp w_p(t), (R, T, J).

    ``equal``: every synergy of strength 1 instead of :func:`strengths` (the synergy-set controls of
    :mod:`synbench.analysis.synergy_controls`, which ask which synergies, not how many).
    """
    if not 1 <= k <= shape.joints:
        raise ValueError(f"k must be in [1, {shape.joints}], got {k}")
    rng = np.random.default_rng([seed, k, 1])
    t = np.arange(shape.steps)
    phases = rng.uniform(0, 2 * np.pi, size=k)
    latent = np.sin(2 * np.pi * t[:, None] / np.array([period(p) for p in range(k)]) + phases)  # (T, k)
    count = shape.rollouts if rollouts is None else rollouts
    weights = np.ones(k) if equal else strengths(k)
    amplitudes = rng.uniform(0.5, 1.5, size=(count, k)) * weights  # (R, k): trial-to-trial weights
    return np.einsum("rk,tk,jk->rtj", amplitudes, latent, mixing_matrix(k, shape.joints, seed))


def movement_of(actions: np.ndarray) -> float:
    """Mean over rollouts and joints of the temporal std of ``actions`` (R, T, J) in the window."""
    return float(actions[:, LEAD:].std(axis=1).mean())


def saturation_gain(mixture: np.ndarray, share: float) -> float:
    """The gain that puts ``share`` of the window's samples of ``mixture`` beyond the limits ±1."""
    return float(1.0 / np.quantile(np.abs(mixture[:, LEAD:]), 1.0 - share))


def latent_actions(
    k: int, shape: ControlShape = ARM_SHAPE, seed: int = 0, family: str = "matched", equal: bool = False
) -> np.ndarray:
    """The commanded actions of an open-loop policy with k synergies, (R, T, J), in [−1, 1].

    Args:
        k: number of latent oscillators, 1 <= k <= J.
        shape: the run's shape.
        seed: seed of M, the phases and the per-rollout amplitudes.
        family: ``"matched"`` (the gain gives the run's movement std before the clip) or
            ``"saturating"`` (the gain puts ``max(SATURATING_SHARE, shape.saturation)`` of the samples at
            the limits).
        equal: synergies of equal strength (see :func:`latent_mixture`).
    """
    mixture = latent_mixture(k, shape, seed, equal=equal)
    if family == "saturating":
        gain = saturation_gain(mixture, max(SATURATING_SHARE, shape.saturation))
    elif family == "matched":
        gain = shape.movement / movement_of(mixture)
    else:
        raise ValueError(f"family must be 'matched' or 'saturating', got {family!r}")
    return np.clip(mixture * gain, -1.0, 1.0)


def still_actions(shape: ControlShape = ARM_SHAPE) -> np.ndarray:
    """A policy that holds still: a ≡ 0, (R, T, J)."""
    return np.zeros((shape.rollouts, shape.steps, shape.joints))


def copied_actions(shape: ControlShape = ARM_SHAPE, seed: int = 0) -> np.ndarray:
    """R copies of one rollout of the full-dimensional (k = J) matched policy, (R, T, J)."""
    one = latent_mixture(shape.joints, shape, seed, rollouts=1)
    gain = shape.movement / movement_of(latent_mixture(shape.joints, shape, seed))
    return np.repeat(np.clip(one * gain, -1.0, 1.0), shape.rollouts, axis=0)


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
    return _batch(actions, actions if applied is None else applied, applied is not None)


def _batch(commanded: np.ndarray, applied: np.ndarray, noisy: bool) -> RolloutBatch:
    rollouts, steps, _ = commanded.shape
    return RolloutBatch(
        dt=0.02,
        action=commanded,
        ctrl=applied,
        actuator_force=None,
        actuator_velocity=None,
        work=None,
        qpos=None,
        forward_velocity=None,
        reward=np.zeros((rollouts, steps)),
        applied_action=applied if noisy else None,
    )


# --------------------------------------------------------------------------------------------------
# the closed loop
# --------------------------------------------------------------------------------------------------
CLOSED_LOOP_PEAK = 0.9
"""The largest command of a closed-loop control without noise (below the limits ±1)."""

PD_FREQUENCY_HZ, PD_DAMPING, PD_SUBSTEPS = 2.0, 0.7, 5
"""The closed loop's PD controller: natural frequency 2 Hz (above the latents' 0.2–1 Hz at dt 0.02 s),
damping ratio 0.7, on a unit mass per joint, integrated in 5 substeps per control step."""


def _simulate(reference: np.ndarray, variability: Variability, seed: int, dt: float = 0.02):
    """PD tracking of ``reference`` (R, T, J) by unit masses; the commanded and the applied actions.

    The command is u = Kp (ref − q) − Kd q̇, clipped to [−1, 1]; the applied action is the command under
    ``variability`` (rollout r's normals drawn from its Generator, J per step, in step order, as the
    collector draws them), clipped again; each joint's mass is accelerated by the applied action.
    """
    rollouts, steps, joints = reference.shape
    omega = 2 * np.pi * PD_FREQUENCY_HZ
    kp, kd = omega**2, 2 * PD_DAMPING * omega
    noisy = variability.kind in NOISE_KINDS
    normals = (
        np.stack([rollout_generator(seed + r).standard_normal((steps, joints)) for r in range(rollouts)])
        if noisy
        else None
    )
    q, qd = np.zeros((rollouts, joints)), np.zeros((rollouts, joints))
    commanded, applied = np.empty_like(reference), np.empty_like(reference)
    for t in range(steps):
        u = np.clip(kp * (reference[:, t] - q) - kd * qd, -1.0, 1.0)
        if noisy:
            scale = variability.std * (np.abs(u) if variability.kind == "signal_noise" else 1.0)
            a = np.clip(u + scale * normals[:, t], -1.0, 1.0)
        else:
            a = u
        commanded[:, t], applied[:, t] = u, a
        for _ in range(PD_SUBSTEPS):
            qd = qd + a * (dt / PD_SUBSTEPS)
            q = q + qd * (dt / PD_SUBSTEPS)
    return commanded, applied


def _reference(k: int, shape: ControlShape, seed: int) -> np.ndarray:
    """The closed loop's joint references: k latents mixed into the driven joints, 0 for the held ones."""
    driven = shape.driven()
    mixture = latent_mixture(k, replace(shape, joints=driven), seed)
    reference = np.zeros((shape.rollouts, shape.steps, shape.joints))
    reference[:, :, :driven] = mixture
    return reference


def _pilot(k: int, shape: ControlShape, seed: int) -> tuple[np.ndarray, float, float]:
    """K's references and, per unit of them, the noise-free commands' movement and peak (linear loop)."""
    reference = _reference(k, shape, seed)
    pilot, _ = _simulate(reference * 1e-3, NO_VARIABILITY, seed)  # far below the clip: linear
    return reference, movement_of(pilot) / 1e-3, float(np.abs(pilot).max()) / 1e-3


def closed_loop_movement(shape: ControlShape, seed: int = 0) -> float:
    """The movement of every closed-loop control of one seed.

    The run's, or less where some k's peak would pass :data:`CLOSED_LOOP_PEAK`; the same for every k, so
    that a noise is the same share of each.
    """
    pilots = [_pilot(k, shape, seed) for k in shape.closed_loop_latents()]
    limits = [CLOSED_LOOP_PEAK * movement / peak for _, movement, peak in pilots]
    return min([shape.movement, *limits])


def closed_loop_batch(
    k: int | None,
    shape: ControlShape,
    variability: Variability,
    seed: int = 0,
    movement: float | None = None,
) -> RolloutBatch:
    """The rollouts of the PD controller tracking k mixed latents on the driven joints (``None``: hold all).

    The references are scaled so that, without noise, the commands' movement is ``movement`` (default
    :func:`closed_loop_movement`: the run's, or less where a peak would pass :data:`CLOSED_LOOP_PEAK`, so
    the loop stays linear — a clipped command integrates into a tracking error, and its structure would
    be the clip's, which the ``saturating`` family tests); the driven joints' commands have rank k in joint
    space
    (one linear controller per joint, the same for all), the held joints' are 0, and under noise every
    joint's command also corrects its own noise, independently of the others.
    """
    if k is None:
        reference = np.zeros((shape.rollouts, shape.steps, shape.joints))
    else:
        reference, unit, _ = _pilot(k, shape, seed)
        target = closed_loop_movement(shape, seed) if movement is None else movement
        reference = reference * (target / unit)
    commanded, applied = _simulate(reference, variability, seed)
    return _batch(commanded, applied, variability.kind in NOISE_KINDS)


# --------------------------------------------------------------------------------------------------
# evaluation settings of the controls
# --------------------------------------------------------------------------------------------------
def control_info(joints: int, window: int = ARM_SHAPE.window) -> AgentInfo:
    """The synthetic agent of the controls: J joints, dt 0.02 s, a fixed window [LEAD, LEAD + L)."""
    names = tuple(f"j{i}" for i in range(joints))
    window_spec = WindowSpec("fixed", LEAD, length=window)
    return AgentInfo("synthetic", {}, names, names, 0.02, "tracking_rms", window_spec)


def control_settings(
    base: EvaluationSettings | None, protocol: ControlProtocol, shape: ControlShape
) -> EvaluationSettings:
    """A run's evaluation settings (``base``; ``None``: the defaults) at the controls' shape and protocol.

    The R² variant, integration rule, components, thresholds and VAF level stay the run's; the window is
    the controls' fixed one, the signal the applied control, and nothing is excluded.
    """
    window = control_info(shape.joints, shape.window).window
    if base is None:
        return EvaluationSettings(
            rollouts=shape.rollouts,
            steps=shape.steps,
            components=shape.rollouts - 1,
            variant="reference",
            rule="simpson",
            signal="ctrl",
            align=protocol.align,  # type: ignore[arg-type]
            window=window,
            static_distance=1.0,
            static_signal_std=0.01,
            exclude_flagged=False,
            variability=protocol.variability,
        )
    return replace(
        base,
        rollouts=shape.rollouts,
        steps=shape.steps,
        components=min(base.components, shape.rollouts),
        signal="ctrl",
        align=protocol.align,  # type: ignore[arg-type]
        window=window,
        exclude_flagged=False,
        variability=protocol.variability,
        batched_rollouts=False,
    )


__all__ = [
    "ARM_SHAPE",
    "CONTROL_SEEDS",
    "LEAD",
    "PROTOCOLS",
    "SATURATING_SHARE",
    "ControlProtocol",
    "ControlShape",
    "apply_protocol",
    "closed_loop_batch",
    "control_info",
    "control_settings",
    "copied_actions",
    "latent_actions",
    "latent_mixture",
    "mixing_matrix",
    "movement_of",
    "period",
    "protocol_name",
    "still_actions",
    "strengths",
]
