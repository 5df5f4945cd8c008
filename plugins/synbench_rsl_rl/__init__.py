"""synbench_rsl_rl: PPO from rsl-rl-lib over a VecEnv adapter of any synbench agent (first-party plugin).

Registers the algorithm ``ppo`` (:class:`PPOAlgorithm`). Importing this package imports neither torch,
tensordict nor rsl_rl (they are imported when training starts), so ``synbench plugins`` stays fast.

Modules:

- ``algorithm``: :class:`PPOAlgorithm` (schedule check, seeding, the training loop, checkpoints);
- ``hyperparameters``: the defaults, where they come from, and their validation;
- ``vec_env``: :class:`~synbench_rsl_rl.vec_env.GymnasiumVecEnv`, the ``rsl_rl.env.VecEnv`` adapter
  (imports torch);
- ``checkpoints``: the frozen deterministic policy and the RNG guard (imports torch).
"""

from __future__ import annotations

from synbench import Register, hookimpl
from synbench_rsl_rl.algorithm import PPOAlgorithm

__all__ = ["PPOAlgorithm", "register_algorithms"]


@hookimpl
def register_algorithms(register: Register) -> None:
    """Register ``ppo``."""
    register(PPOAlgorithm())
