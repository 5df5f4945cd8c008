"""Trial-to-trial variability of the evaluation rollouts: what makes the R rollouts of a checkpoint differ.

A converged deterministic policy on a periodic task drives every evaluation rollout onto one limit cycle:
the spatiotemporal matrix then has rank one, R²₁ = 1 and SA = K − 1 whatever the joints do (such
checkpoints are flagged ``degenerate``). Motor-control research measures synergy across trials that differ
by motor noise; ``evaluation.variability`` makes the rollouts differ in one of five seeded ways
(docs/metrics.md, "Trial-to-trial variability"):

- ``none`` (the default): the thesis's protocol, deterministic actions from R seeded start states;
- ``motor_noise``: Gaussian noise on the action the env applies, ``std`` × each action dimension's
  half-range, drawn independently per rollout and step, the sum clipped to the action range;
- ``signal_noise``: signal-dependent motor noise (Harris & Wolpert 1998, Nature 394: 780–784: the noise
  of a motor command grows with its size), Gaussian with std ``std`` × |a_j| on each action dimension j,
  drawn like ``motor_noise`` and clipped to the range; a fixed-std noise is a smaller share of a larger
  command, this one the same share of every command;
- ``policy_sampling``: actions drawn from the policy's own distribution (SAC's and PPO's Gaussians), its
  standard deviation × ``scale``; only for algorithms that declare ``stochastic_policy``;
- ``start_spread``: the agent's reset noise × ``scale`` (agents that offer
  :class:`synbench.capabilities.StartSpread`).

Every draw comes from one numpy Generator per rollout, :func:`rollout_generator`, seeded from the rollout's
reset seed (``evaluation.seed + 1000 · training seed + rollout``) and a fixed stream tag: reproducible,
independent of training, of the env's own reset draws and of the other rollouts, and the same for every
checkpoint of a cell (common random numbers), in both collection modes. Variability changes evaluation
only; training never sees it.

Only numpy is imported here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

VariabilityKind = Literal["none", "motor_noise", "signal_noise", "policy_sampling", "start_spread"]

KINDS: tuple[str, ...] = ("none", "motor_noise", "signal_noise", "policy_sampling", "start_spread")
"""Every kind of ``evaluation.variability``, ``none`` first (the default)."""

NOISE_KINDS: tuple[str, ...] = ("motor_noise", "signal_noise")
"""The kinds that add noise to the applied action (each drawn from the rollout's Generator, clipped)."""

STREAM_TAG = 0x5EED_0018
"""Mixed into every rollout's seed, so variability draws never coincide with the env's reset draws."""


@dataclass(frozen=True)
class Variability:
    """One ``evaluation.variability`` setting, resolved.

    Attributes:
        kind: one of :data:`KINDS`.
        std: ``motor_noise``: noise standard deviation as a fraction of each action dimension's half-range
            ``(high − low) / 2`` (for a [−1, 1] action: in action units); ``signal_noise``: noise standard
            deviation as a fraction of each action's own magnitude |a_j|; ``None`` for other kinds.
        scale: ``policy_sampling``: factor on the policy's own standard deviation (1: its own distribution);
            ``start_spread``: factor on the agent's reset noise (1: the agent's own spread); ``None`` for
            other kinds.
    """

    kind: VariabilityKind = "none"
    std: float | None = None
    scale: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"variability kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if self.kind in NOISE_KINDS and not (self.std is not None and self.std > 0):
            raise ValueError(f"{self.kind} needs std > 0, got {self.std!r}")
        if self.kind in ("policy_sampling", "start_spread") and not (
            self.scale is not None and self.scale > 0
        ):
            raise ValueError(f"{self.kind} needs scale > 0, got {self.scale!r}")

    @property
    def active(self) -> bool:
        """Whether the rollouts are perturbed at all (any kind but ``none``)."""
        return self.kind != "none"

    def words(self) -> str:
        """The setting in words; ``"none"`` for the default.

        E.g. ``"motor noise on the applied action, std 0.05 of the action half-range"``. Every report's and
        ``synbench validate``'s wording of a variability comes from here (or :meth:`describe`).
        """
        if self.kind == "motor_noise":
            return f"motor noise on the applied action, std {self.std:g} of the action half-range"
        if self.kind == "signal_noise":
            return f"signal-dependent motor noise on the applied action, std {self.std:g} × |action|"
        if self.kind == "policy_sampling":
            return f"the policy's own action sampling, std × {self.scale:g}"
        if self.kind == "start_spread":
            return f"start-state spread × {self.scale:g} of the agent's reset noise"
        return "none"

    def describe(self) -> str:
        """One line for reports and provenance: :meth:`words` and how the draws are seeded."""
        if not self.active:
            return "none (deterministic actions from seeded start states)"
        return f"{self.words()}, seeded per rollout"

    def as_dict(self) -> dict[str, Any]:
        """The setting as the suite writes it (only the keys of its kind)."""
        data: dict[str, Any] = {"kind": self.kind}
        if self.std is not None:
            data["std"] = self.std
        if self.scale is not None:
            data["scale"] = self.scale
        return data


NO_VARIABILITY = Variability()
"""The default: today's protocol, exactly."""


def rollout_generator(rollout_seed: int) -> np.random.Generator:
    """The Generator of one rollout's variability draws.

    Args:
        rollout_seed: the seed the rollout's env is reset with (``evaluation.seed + 1000·seed + r``).
    """
    return np.random.default_rng([STREAM_TAG, int(rollout_seed)])


def half_range(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """``(high − low) / 2`` of a bounded action space, (A,), float64.

    Raises:
        ValueError: an unbounded dimension (motor noise is relative to a finite range, and clipped to it).
    """
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        raise ValueError("motor noise needs a bounded action space (finite low and high)")
    return (high - low) / 2.0


def noisy_action(
    action: np.ndarray, std: float, low: np.ndarray, high: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """``clip(action + std · half_range · ε, low, high)``, ε ~ N(0, I) from ``rng``: the applied action.

    Args:
        action: the policy's action, (A,).
        std: fraction of the half-range.
        low: the action space's lower bounds, (A,).
        high: its upper bounds, (A,).
        rng: the rollout's Generator (:func:`rollout_generator`); one draw of A normals per call.

    Returns:
        float64 array (A,), inside [low, high].
    """
    action = np.asarray(action, dtype=np.float64)
    low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    noise = std * half_range(low, high) * rng.standard_normal(action.shape)
    return np.clip(action + noise, low, high)


def signal_noisy_action(
    action: np.ndarray, std: float, low: np.ndarray, high: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """``clip(action + std · |action| · ε, low, high)``, ε ~ N(0, I) from ``rng``: signal-dependent noise.

    Args:
        action: the policy's action, (A,).
        std: the noise's std as a fraction of each dimension's own magnitude |a_j| (a coefficient of
            variation: 0.1 gives 10 % noise on every command, large or small).
        low: the action space's lower bounds, (A,).
        high: its upper bounds, (A,).
        rng: the rollout's Generator; one draw of A normals per call (as :func:`noisy_action`).

    Returns:
        float64 array (A,), inside [low, high]. A zero command stays zero.
    """
    action = np.asarray(action, dtype=np.float64)
    noise = std * np.abs(action) * rng.standard_normal(action.shape)
    return np.clip(action + noise, np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64))


def applied_action(
    variability: Variability, action: np.ndarray, low: np.ndarray, high: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """The action the env applies under a noise kind (:data:`NOISE_KINDS`) of ``variability``."""
    if variability.kind == "signal_noise":
        return signal_noisy_action(action, float(variability.std or 0.0), low, high, rng)
    return noisy_action(action, float(variability.std or 0.0), low, high, rng)
