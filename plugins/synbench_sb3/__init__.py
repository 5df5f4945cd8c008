"""synbench_sb3: SAC and TD3 from Stable-Baselines3 (first-party synbench plugin).

Registers the algorithms ``sac`` (:class:`SACAlgorithm`), ``td3`` (:class:`TD3Algorithm`) and
``sb3-ppo`` (:class:`PPOAlgorithm`). Importing
this package imports neither torch nor Stable-Baselines3 (they are imported when training starts), so
``synbench plugins`` stays fast.
"""

from __future__ import annotations

from synbench import Register, hookimpl
from synbench_sb3.algorithms import PPOAlgorithm, SACAlgorithm, TD3Algorithm

__all__ = ["PPOAlgorithm", "SACAlgorithm", "TD3Algorithm", "register_algorithms"]


@hookimpl
def register_algorithms(register: Register) -> None:
    """Register ``sac``, ``td3`` and ``sb3-ppo``."""
    register(SACAlgorithm())
    register(TD3Algorithm())
    register(PPOAlgorithm())
