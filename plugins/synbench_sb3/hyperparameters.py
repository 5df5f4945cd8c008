"""Hyperparameters of the SAC and TD3 algorithms: defaults (the thesis's), descriptions and validation.

Only the standard library and synbench's public API are imported here, so listing the plugin stays fast.

The SAC and TD3 tables are the SB3 family's: SBX (:mod:`synbench_sb3.sbx.hyperparameters`) takes them
with a few specs :func:`revised`. Values are in the units Stable-Baselines3 uses: steps are **environment
steps** (``n_envs == 1``), rates are per optimiser step, noise scales are relative to the half-range of
the action ``Box`` (SB3 adds them in the policy's normalised action space, [-1, 1]).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

from synbench import PARAMETER_KINDS, ParameterSpec, TypeCheck, check_layers, check_number, hyperparameter

__all__ = ["MAX_BUFFER_SIZE", "PPO_HYPERPARAMETERS", "SAC_HYPERPARAMETERS", "TD3_HYPERPARAMETERS", "revised"]


# --------------------------------------------------------------------------------------------------
# Type checks of SB3's own kinds (the standard ones are synbench.PARAMETER_KINDS)
# --------------------------------------------------------------------------------------------------
def _net_arch(value: Any) -> list[int] | dict[str, list[int]]:
    """Accept a non-empty list of layer widths, or ``{"pi": [...], "qf": [...]}`` (actor, critics)."""
    if isinstance(value, Mapping):
        if set(value) != {"pi", "qf"}:
            raise TypeError
        return {key: check_layers(value[key]) for key in ("pi", "qf")}
    return check_layers(value)


def _ent_coef(value: Any) -> str | float:
    """Accept ``"auto"``, ``"auto_<initial value>"`` (learned α) or a fixed α > 0."""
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
    alpha = check_number(value)
    if alpha <= 0:
        raise TypeError
    return alpha


def _target_entropy(value: Any) -> str | float:
    """Accept ``"auto"`` (= −A, the negative action dimension) or a number (nats)."""
    if value == "auto":
        return value
    return check_number(value)


_KINDS: dict[str, tuple[str, TypeCheck]] = {
    **PARAMETER_KINDS,
    "net_arch": ("a non-empty list of positive integers, or {'pi': [...], 'qf': [...]}", _net_arch),
    "ent_coef": ("'auto', 'auto_<positive number>' or a positive number", _ent_coef),
    "target_entropy": ("'auto' or a number", _target_entropy),
}


def _h(name: str, default: Any, kind: str, description: str, **limits: Any) -> ParameterSpec:
    return hyperparameter(name, default, kind, description, kinds=_KINDS, **limits)


# --------------------------------------------------------------------------------------------------
# The tables (defaults of the thesis's public training scripts)
# --------------------------------------------------------------------------------------------------
_POSITIVE = {"minimum": 0.0, "exclusive_minimum": True}

MAX_BUFFER_SIZE = 100_000_000
"""Largest ``buffer_size``: SB3's ReplayBuffer allocates its arrays for every transition when the model is
built (observations and next observations in the observation dtype, float64 for the MuJoCo robots, plus
actions, rewards and dones): about 300 bytes per HalfCheetah transition, so 30 GB at 1e8, the most a large
workstation can reserve (100 × the thesis's 1e6; pages are only touched as transitions are stored, at most
``steps`` of them). 1e12 would ask for ~300 TB and fail at allocation after the run had started."""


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
        _h("gradient_steps", 1, "int", "gradient steps per training phase", minimum=1),
    )


_TAIL: tuple[ParameterSpec, ...] = (
    _h("device", None, "device", "torch device; None uses TrainContext.device (itself 'cpu' by default)"),
    _h("verbose", 0, "int", "Stable-Baselines3 verbosity", choices=(0, 1, 2)),
)

SAC_HYPERPARAMETERS: tuple[ParameterSpec, ...] = (
    *_common(learning_rate=3e-4, learning_starts=1000),
    _h("ent_coef", "auto", "ent_coef", "entropy coefficient α: 'auto' (learned, α₀ = 1), 'auto_<α₀>' or α"),
    _h("target_entropy", "auto", "target_entropy", "entropy target of a learned α (nats); 'auto' = −A"),
    *_TAIL,
)
"""SAC: the thesis's softlearning settings (lr 3e-4 for policy, Q and α; targets updated every step)."""

TD3_HYPERPARAMETERS: tuple[ParameterSpec, ...] = (
    *_common(learning_rate=1e-3, learning_starts=10_000),
    _h("action_noise_std", 0.1, "number", "std of the Gaussian exploration noise (0 = none)", minimum=0.0),
    _h("target_policy_noise", 0.2, "number", "std of the target-policy smoothing noise", minimum=0.0),
    _h("target_noise_clip", 0.5, "number", "clip of the target-policy smoothing noise", minimum=0.0),
    _h("policy_delay", 2, "int", "critic updates per actor-and-targets update", minimum=1),
    *_TAIL,
)
"""TD3: the thesis's settings; ``policy_delay`` 2 (see :class:`synbench_sb3.TD3Algorithm` for why)."""


PPO_HYPERPARAMETERS: tuple[ParameterSpec, ...] = (
    _h("learning_rate", 3e-4, "number", "Adam step size", **_POSITIVE),
    _h("n_steps", 2048, "int", "env steps collected per update (one env)", minimum=2),
    _h("batch_size", 64, "int", "minibatch size", minimum=2),
    _h("n_epochs", 10, "int", "passes over each rollout", minimum=1),
    _h("gamma", 0.99, "number", "discount factor per env step", minimum=0.0, maximum=1.0),
    _h("gae_lambda", 0.95, "number", "GAE λ", minimum=0.0, maximum=1.0),
    _h("clip_range", 0.2, "number", "PPO clip range", **_POSITIVE),
    _h("ent_coef", 0.0, "number", "entropy bonus coefficient", minimum=0.0),
    _h("vf_coef", 0.5, "number", "value-loss coefficient", minimum=0.0),
    _h("max_grad_norm", 0.5, "number", "gradient clipping norm", **_POSITIVE),
    _h("net_arch", [64, 64], "net_arch", "hidden layer widths of policy and value networks (tanh)"),
    *_TAIL,
)
"""SB3 PPO: Stable-Baselines3's own defaults (its MuJoCo benchmarks' starting point)."""


Revision = Mapping[str, Any] | Callable[[ParameterSpec], ParameterSpec]
"""How :func:`revised` changes one spec: new field values, or a function of the old spec."""


def revised(table: tuple[ParameterSpec, ...], **revisions: Revision) -> tuple[ParameterSpec, ...]:
    """``table`` with the named specs changed, everything else (and the order) as it is.

    ``revised(SAC_HYPERPARAMETERS, verbose={"description": "..."})`` gives the SAC table with another
    description of ``verbose``; a function instead of the dict maps the old spec to the new one.

    Raises:
        KeyError: a revision names no spec of ``table`` (so a renamed hyperparameter cannot be missed).
    """
    unknown = set(revisions) - {spec.name for spec in table}
    if unknown:
        raise KeyError(f"no such hyperparameter to revise: {', '.join(sorted(unknown))}")

    def revise(spec: ParameterSpec) -> ParameterSpec:
        revision = revisions.get(spec.name)
        if revision is None:
            return spec
        return revision(spec) if callable(revision) else dataclasses.replace(spec, **revision)

    return tuple(revise(spec) for spec in table)
