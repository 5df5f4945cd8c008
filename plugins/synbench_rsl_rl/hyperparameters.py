"""Hyperparameters of ``ppo``: defaults, where each comes from, descriptions and validation.

Only the standard library and synbench's public API are imported here, so listing the plugin stays fast.

Units: steps are **environment steps** of one env; one PPO iteration collects ``num_steps_per_env`` steps in
each of ``num_envs`` envs, i.e. ``num_steps_per_env × num_envs`` env steps (512 with the defaults), then runs
``num_learning_epochs × num_mini_batches`` gradient steps. Rates are per optimiser step.

Where the defaults come from:

- rsl-rl-lib 5.5's own PPO defaults (``rsl_rl.algorithms.PPO.__init__``): Adam, ``learning_rate`` 1e-3 with
  the ``"adaptive"`` schedule that keeps the KL divergence near ``desired_kl`` 0.01 (the rate moves by ×1.5
  within [1e-5, 1e-2]), ``num_learning_epochs`` 5, ``num_mini_batches`` 4, ``clip_param`` 0.2,
  ``value_loss_coef`` 1.0 with the clipped value loss, ``gamma`` 0.99, ``lam`` 0.95, ``max_grad_norm`` 1.0;
  ``elu`` activations and a learned state-independent Gaussian std starting at ``init_std`` 1.0
  (``MLPModel``, ``GaussianDistribution``).
- Common MuJoCo PPO settings where rsl-rl's (tuned for thousands of GPU envs) do not fit CPU MuJoCo:
  ``entropy_coef`` 0.0 (Stable-Baselines3 PPO and CleanRL ``ppo_continuous_action``; rsl-rl uses 0.01),
  observation normalisation on (rl-baselines3-zoo's MuJoCo PPO entries use ``normalize: true``; here it is
  rsl-rl's ``obs_normalization``, stored inside the actor so every checkpoint is self-contained), hidden
  layers [256, 256] for actor and critic (rl-baselines3-zoo's tuned HalfCheetah PPO, and the thesis's
  SAC/TD3 width; rsl-rl's default is [256, 256, 256]).
- synbench's own choice for CPU throughput: ``num_envs`` 8 × ``num_steps_per_env`` 64 = 512 env steps per
  iteration (see ``benchmarks/bench_ppo_envs.py``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from synbench import InvalidParameterError, ParameterSpec, hyperparameter

MAX_NUM_ENVS = 1000
"""Env ``i`` of a cell with seed ``s`` is reset with seed ``s * 1000 + i``; at most 1000 envs keep the seeds
of different cells apart."""

ACTIVATIONS = (
    "elu", "selu", "relu", "crelu", "lrelu", "tanh", "sigmoid", "softplus", "gelu", "swish", "mish",
    "identity",
)  # fmt: skip
"""The names ``rsl_rl.utils.resolve_nn_activation`` accepts."""


_POSITIVE = {"minimum": 0.0, "exclusive_minimum": True}
_UNIT = {"minimum": 0.0, "maximum": 1.0}
_BOOLS = (True, False)
_SCHEDULES = ("adaptive", "fixed")


def _h(name: str, default: Any, kind: str, description: str, **limits: Any) -> ParameterSpec:
    return hyperparameter(name, default, kind, description, **limits)


# --------------------------------------------------------------------------------------------------
# The table (sources in the module docstring)
# --------------------------------------------------------------------------------------------------
_MINI_BATCHES = "mini-batches per pass; each holds num_envs × num_steps_per_env / this transitions"

PPO_HYPERPARAMETERS: tuple[ParameterSpec, ...] = (
    _h("num_envs", 8, "int", "envs stepped in lockstep", minimum=1, maximum=MAX_NUM_ENVS),
    _h("num_steps_per_env", 64, "int", "env steps per env per iteration (rollout length)", minimum=1),
    _h("learning_rate", 1e-3, "number", "initial Adam step size (adapted if adaptive)", **_POSITIVE),
    _h("schedule", "adaptive", "str", "'adaptive' (KL-driven learning rate) or 'fixed'", choices=_SCHEDULES),
    _h("desired_kl", 0.01, "number", "KL divergence the adaptive schedule aims for (nats)", **_POSITIVE),
    _h("num_learning_epochs", 5, "int", "passes over each rollout", minimum=1),
    _h("num_mini_batches", 4, "int", _MINI_BATCHES, minimum=1),
    _h("clip_param", 0.2, "number", "PPO ratio clip ε (also clips the value update)", **_POSITIVE),
    _h("entropy_coef", 0.0, "number", "weight of the entropy bonus", minimum=0.0),
    _h("value_loss_coef", 1.0, "number", "weight of the value loss", minimum=0.0),
    _h("use_clipped_value_loss", True, "bool", "clip the value update to ±clip_param", choices=_BOOLS),
    _h("gamma", 0.99, "number", "discount factor per env step", **_UNIT),
    _h("lam", 0.95, "number", "GAE λ", **_UNIT),
    _h("max_grad_norm", 1.0, "number", "gradient-norm clip of actor and critic", **_POSITIVE),
    _h("actor_hidden_dims", [256, 256], "layers", "hidden layer widths of the actor MLP"),
    _h("critic_hidden_dims", [256, 256], "layers", "hidden layer widths of the critic MLP"),
    _h("activation", "elu", "str", "activation of both MLPs", choices=ACTIVATIONS),
    _h("obs_normalization", True, "bool", "running mean/std normalisation of observations", choices=_BOOLS),
    _h("init_std", 1.0, "number", "initial std of the Gaussian policy (action units)", **_POSITIVE),
    _h("std_type", "scalar", "str", "parameterisation of the learned std", choices=("scalar", "log")),
    _h("device", None, "device", "torch device; None uses TrainContext.device (itself 'cpu' by default)"),
)  # fmt: skip
"""The PPO hyperparameters a suite may set (``[algorithms.ppo.hyperparameters]``)."""


def check_mini_batches(resolved: Mapping[str, Any], owner: str) -> None:
    """Refuse more mini-batches than one iteration has transitions (the one check across keys).

    Args:
        resolved: hyperparameters, each already valid on its own.
        owner: who is configured, for messages, e.g. ``"algorithm 'ppo'"``.

    Raises:
        InvalidParameterError: if ``num_mini_batches > num_envs × num_steps_per_env``.
    """
    batch = resolved["num_envs"] * resolved["num_steps_per_env"]
    if resolved["num_mini_batches"] > batch:
        raise InvalidParameterError(
            f"{owner}: hyperparameter 'num_mini_batches' is {resolved['num_mini_batches']}, but one "
            f"iteration has only num_envs × num_steps_per_env = {batch} transitions; use at most {batch}."
        )


def iteration_steps(hyperparameters: Mapping[str, Any]) -> int:
    """Env steps of one PPO iteration: ``num_steps_per_env × num_envs`` (of resolved hyperparameters)."""
    return int(hyperparameters["num_steps_per_env"]) * int(hyperparameters["num_envs"])


def runner_config(hyperparameters: Mapping[str, Any]) -> dict[str, Any]:
    """The ``train_cfg`` dict of ``rsl_rl.runners.OnPolicyRunner`` for resolved hyperparameters.

    A fresh dict on every call (the runner writes ``multi_gpu`` and ``obs_groups`` into it). The env's one
    observation group ``"policy"`` feeds both actor and critic; ``save_interval`` is irrelevant because
    synbench runs the runner without a ``log_dir`` (no TensorBoard, git or checkpoint files).
    """
    hp = hyperparameters
    algorithm_keys = (
        "learning_rate", "schedule", "desired_kl", "num_learning_epochs", "num_mini_batches", "clip_param",
        "entropy_coef", "value_loss_coef", "use_clipped_value_loss", "gamma", "lam", "max_grad_norm",
    )  # fmt: skip
    return {
        "num_steps_per_env": hp["num_steps_per_env"],
        "save_interval": 1_000_000,
        "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
        "check_for_nan": True,
        "algorithm": {"class_name": "PPO", "optimizer": "adam", **{key: hp[key] for key in algorithm_keys}},
        "actor": {
            "class_name": "MLPModel",
            "hidden_dims": list(hp["actor_hidden_dims"]),
            "activation": hp["activation"],
            "obs_normalization": hp["obs_normalization"],
            "distribution_cfg": {
                "class_name": "GaussianDistribution",
                "init_std": hp["init_std"],
                "std_type": hp["std_type"],
            },
        },
        "critic": {
            "class_name": "MLPModel",
            "hidden_dims": list(hp["critic_hidden_dims"]),
            "activation": hp["activation"],
            "obs_normalization": hp["obs_normalization"],
        },
    }
