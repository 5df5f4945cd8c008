"""Hyperparameters of SBX's SAC and TD3: the thesis's values, one to one with the ``sac``/``td3`` tables.

Only the standard library and synbench's public API are imported here, so listing the plugin stays fast
and works without JAX.

This is a thin variant of ``synbench_sb3.hyperparameters`` (first-party plugins never import each other,
so the table is restated here, with the same names, defaults, kinds and limits): a suite can switch
``[algorithms.sac]`` to ``[algorithms.sbx-sac]`` without touching its hyperparameters. Where SBX differs:

- ``device``: SBX keeps its replay buffer (and torch) on the CPU and runs the networks on a JAX device:
  ``cpu`` (the ``jax`` extra installs CPU-only jaxlib), ``cuda``/``cuda:N`` only with a CUDA jaxlib
  (``pip install "jax[cuda12]"``), else refused when training starts; ``mps`` is refused (JAX has no MPS
  backend).
- ``policy_delay`` (TD3): SBX delays only the actor; the actor and critic targets are Polyak-updated at
  every critic update. SB3 delays the actor *and* the targets together (the thesis's TF1 code, canonical
  TD3), so with the default 2 the two plugins' TD3 are the same algorithm except for how often the
  targets move (see :class:`synbench_sbx.TD3Algorithm`).
- ``ent_coef`` (SAC): a fixed α is passed as a float (SBX asserts the type; an int would fail there).

Everything else (learning rate for every optimiser, buffer, batch, γ, τ, ``learning_starts`` of uniform
random actions, ``net_arch`` as a list or ``{"pi", "qf"}``, ``train_freq``, ``gradient_steps``,
``target_entropy``, TD3's exploration and smoothing noise) means exactly what it means for SB3, since SBX
uses SB3's own off-policy loop, replay buffer and action noise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from synbench import PARAMETER_KINDS, ParameterSpec, TypeCheck, check_layers, check_number, hyperparameter

__all__ = ["SAC_HYPERPARAMETERS", "TD3_HYPERPARAMETERS"]


def _net_arch(value: Any) -> list[int] | dict[str, list[int]]:
    """Accept a non-empty list of layer widths, or ``{"pi": [...], "qf": [...]}`` (actor, critics)."""
    if isinstance(value, Mapping):
        if set(value) != {"pi", "qf"}:
            raise TypeError
        return {key: check_layers(value[key]) for key in ("pi", "qf")}
    return check_layers(value)


def _ent_coef(value: Any) -> str | float:
    """Accept ``"auto"``, ``"auto_<initial value>"`` (learned α) or a fixed α > 0 (as a float)."""
    if isinstance(value, str):
        if value == "auto":
            return value
        if value.startswith("auto_"):
            try:
                initial = float(value[len("auto_") :])
            except ValueError:
                raise TypeError from None
            if math.isfinite(initial) and initial > 0:
                return value
        raise TypeError
    alpha = float(check_number(value))
    if alpha <= 0:
        raise TypeError
    return alpha


def _target_entropy(value: Any) -> str | float:
    """Accept ``"auto"`` (= −A, the negative action dimension) or a number (nats)."""
    if value == "auto":
        return value
    return float(check_number(value))


_KINDS: dict[str, tuple[str, TypeCheck]] = {
    **PARAMETER_KINDS,
    "net_arch": ("a non-empty list of positive integers, or {'pi': [...], 'qf': [...]}", _net_arch),
    "ent_coef": ("'auto', 'auto_<positive number>' or a positive number", _ent_coef),
    "target_entropy": ("'auto' or a number", _target_entropy),
}


def _h(name: str, default: Any, kind: str, description: str, **limits: Any) -> ParameterSpec:
    return hyperparameter(name, default, kind, description, kinds=_KINDS, **limits)


_POSITIVE = {"minimum": 0.0, "exclusive_minimum": True}

MAX_BUFFER_SIZE = 100_000_000
"""Largest ``buffer_size``, as for SB3: SBX uses SB3's ReplayBuffer, which allocates every transition's
arrays when the model is built (about 300 bytes per HalfCheetah transition, 30 GB at 1e8)."""


def _common(learning_rate: float, learning_starts: int) -> tuple[ParameterSpec, ...]:
    return (
        _h("learning_rate", learning_rate, "number", "Adam step size of every optimiser", **_POSITIVE),
        _h("batch_size", 256, "int", "transitions per gradient step", minimum=1),
        _h(
            "buffer_size",
            1_000_000,
            "int",
            "replay buffer capacity (transitions)",
            minimum=1,
            maximum=MAX_BUFFER_SIZE,
        ),
        _h("gamma", 0.99, "number", "discount factor per env step", minimum=0.0, maximum=1.0),
        _h("tau", 0.005, "number", "Polyak coefficient of the target networks", maximum=1.0, **_POSITIVE),
        _h("learning_starts", learning_starts, "int", "env steps of uniform random actions first", minimum=0),
        _h("net_arch", [256, 256], "net_arch", "hidden layer widths of actor and critics (ReLU)"),
        _h("train_freq", 1, "int", "env steps collected between training phases", minimum=1),
        _h("gradient_steps", 1, "int", "gradient steps per training phase (one jitted loop)", minimum=1),
    )


_TAIL: tuple[ParameterSpec, ...] = (
    _h(
        "device",
        None,
        "device",
        "JAX device of the networks: 'cpu', or 'cuda[:N]' with a CUDA jaxlib; None uses TrainContext.device",
    ),
    _h("verbose", 0, "int", "SBX (Stable-Baselines3) verbosity", choices=(0, 1, 2)),
)

SAC_HYPERPARAMETERS: tuple[ParameterSpec, ...] = (
    *_common(learning_rate=3e-4, learning_starts=1000),
    _h("ent_coef", "auto", "ent_coef", "entropy coefficient α: 'auto' (learned, α₀ = 1), 'auto_<α₀>' or α"),
    _h("target_entropy", "auto", "target_entropy", "entropy target of a learned α (nats); 'auto' = −A"),
    *_TAIL,
)
"""SAC: the same values as ``sac`` (lr 3e-4 for policy, Q and α; targets updated every gradient step)."""

TD3_HYPERPARAMETERS: tuple[ParameterSpec, ...] = (
    *_common(learning_rate=1e-3, learning_starts=10_000),
    _h("action_noise_std", 0.1, "number", "std of the Gaussian exploration noise (0 = none)", minimum=0.0),
    _h("target_policy_noise", 0.2, "number", "std of the target-policy smoothing noise", minimum=0.0),
    _h("target_noise_clip", 0.5, "number", "clip of the target-policy smoothing noise", minimum=0.0),
    _h(
        "policy_delay",
        2,
        "int",
        "critic updates per actor update (SBX moves the targets at every critic update)",
        minimum=1,
    ),
    *_TAIL,
)
"""TD3: the same values as ``td3``; ``policy_delay`` delays only the actor in SBX (see the module doc)."""
