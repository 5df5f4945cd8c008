"""The Jacobian-transpose PD controller: the classical baseline of the thesis's arm study.

Thesis §2.3.1.2, eq. 2.3.5, for a fingertip tracking a moving target::

    τ(t) = −Jᵀ(θ) · k · Δp − A · θ − B · θ̇

- Δp = fingertip − target (3,), m: the endpoint error; −k·Δp is a task-space spring force (N);
- J(θ) (3, J): the fingertip's positional Jacobian over the actuated joints, from MuJoCo ``mj_jacSite``;
  Jᵀ maps that force to joint torques (N·m);
- A·θ and B·θ̇: a local joint-space PD (diagonal gains A in N·m/rad, B in N·m·s/rad) that keeps the
  joints near zero and damps them;
- τ is turned into the actuators' control by dividing by their gears and clipping to the ctrl range.

It needs no training: ``train`` hands out one "checkpoint" at step 0, so DSA and SEA, which need two
checkpoints or more, are reported as not applicable.

Defaults (k = 3000 N/m, A = 2 N·m/rad, B = 3 N·m·s/rad) were chosen by the grid search in
``benchmarks/tune_pd_gains.py`` (k ∈ {300, 1000, 3000, 10000}, A ∈ {0, 2}, B ∈ {1, 3, 10}; 2 rollouts ×
1000 steps each): the lowest geometric-mean RMS tracking error over Arm2D (2 DOF), Arm3D 3-DOF planar line
and Arm3D 3-DOF circle short of k = 10000, whose ~10 % lower error costs up to 20 % more work with the
actuators mostly saturated. Measured: 0.036 m (Arm2D), 0.041 m (line), 0.049 m (circle).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from synbench import AgentInfo, AlgorithmBase, SynbenchError, TrainContext, hyperparameter

# ==================================================================================================
# Hyperparameters (what is safe to change from a suite)
# ==================================================================================================
_GAIN = {"minimum": 0.0}

HYPERPARAMETERS = (
    hyperparameter("k", 3000.0, "number", "task-space stiffness of the endpoint spring (N/m)", **_GAIN),
    hyperparameter("A", 2.0, "number", "joint stiffness of the local PD, every joint (N·m/rad)", **_GAIN),
    hyperparameter("B", 3.0, "number", "joint damping of the local PD, every joint (N·m·s/rad)", **_GAIN),
)
"""``k``, ``A`` and ``B``: numbers >= 0 (a gain of 0 switches its term off)."""

_REQUIRED_ENV_ATTRIBUTES = (
    "model",
    "data",
    "tracked_site_id",
    "target",
    "actuated_qpos_index",
    "actuated_dof_index",
    "actuator_gear",
)


# ==================================================================================================
# The control law
# ==================================================================================================
def pd_torque(
    jacobian: np.ndarray,
    error: np.ndarray,
    theta: np.ndarray,
    theta_dot: np.ndarray,
    k: float,
    a: float,
    b: float,
) -> np.ndarray:
    """τ = −Jᵀ·k·Δp − A·θ − B·θ̇ (eq. 2.3.5).

    Args:
        jacobian: J, shape (3, J): fingertip velocity (m/s) per joint velocity (rad/s).
        error: Δp = fingertip − target, shape (3,), m.
        theta: joint angles, shape (J,), rad.
        theta_dot: joint velocities, shape (J,), rad/s.
        k: task-space stiffness, N/m.
        a: joint stiffness, N·m/rad.
        b: joint damping, N·m·s/rad.

    Returns:
        Joint torques, shape (J,), N·m.
    """
    return -jacobian.T @ (k * error) - a * theta - b * theta_dot


class PDPolicy:
    """Reads the plant's state (``observe_env``) and applies :func:`pd_torque` as actuator control."""

    def __init__(self, gains: Mapping[str, float]) -> None:
        self.k, self.a, self.b = float(gains["k"]), float(gains["A"]), float(gains["B"])
        self._env: Any = None
        self._jacobian: np.ndarray | None = None

    def observe_env(self, env: Any) -> None:
        """Bind to the evaluation env (called after each reset); checks what the controller needs."""
        plant = env.unwrapped
        missing = [name for name in _REQUIRED_ENV_ATTRIBUTES if not hasattr(plant, name)]
        if missing:
            raise SynbenchError(f"the pd controller needs an arm env exposing {', '.join(missing)}")
        self._env = plant
        self._jacobian = np.zeros((3, plant.model.nv))
        space = env.action_space
        self._low, self._high = np.asarray(space.low, float), np.asarray(space.high, float)

    def torque(self) -> np.ndarray:
        """The PD torques for the bound env's current state, shape (J,), N·m."""
        import mujoco

        plant = self._env
        if plant is None:
            raise SynbenchError("the pd policy acts on an env's state: call observe_env(env) first")
        mujoco.mj_jacSite(plant.model, plant.data, self._jacobian, None, plant.tracked_site_id)
        jacobian = self._jacobian[:, plant.actuated_dof_index]
        error = plant.data.site_xpos[plant.tracked_site_id] - np.asarray(plant.target, float)
        theta = plant.data.qpos[plant.actuated_qpos_index]
        theta_dot = plant.data.qvel[plant.actuated_dof_index]
        return pd_torque(jacobian, error, theta, theta_dot, self.k, self.a, self.b)

    def act(self, observation: np.ndarray) -> np.ndarray:
        """The control for the current state (the observation itself is not needed), shape (J,)."""
        return np.clip(self.torque() / self._env.actuator_gear, self._low, self._high)

    def save(self, path: Path) -> Path | None:
        """Write the gains as JSON (``<path>.json``): the whole controller."""
        import json

        target = Path(path).with_suffix(".json")
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps({"k": self.k, "A": self.a, "B": self.b}))
        return target


# ==================================================================================================
# The algorithm plugin
# ==================================================================================================
class JacobianTransposePD(AlgorithmBase):
    """Algorithm ``pd``: the Jacobian-transpose PD controller; no training, one checkpoint at step 0.

    Hyperparameters ``k``, ``A`` and ``B`` (numbers >= 0; unknown keys, wrong types and negative gains are
    refused) are handled by :class:`synbench.AlgorithmBase`.
    """

    name = "pd"
    description = "Jacobian-transpose PD controller (thesis eq. 2.3.5); arms with a tracked site only"
    needs_training = False
    hyperparameter_specs = HYPERPARAMETERS

    def incompatibility(self, agent: AgentInfo, env: Any) -> str | None:
        """Needs an agent with a tracked site and target (the arms); refuses the others."""
        if agent.tracked_site is None:
            return (
                f"pd is a model-based tracking controller: it needs an agent that exposes a tracked site "
                f"and a target (e.g. arm2d, arm3d); '{agent.name}' has none"
            )
        missing = [name for name in _REQUIRED_ENV_ATTRIBUTES if not hasattr(env.unwrapped, name)]
        if missing:
            return f"pd needs the env of '{agent.name}' to expose {', '.join(missing)}"
        return None

    def train(self, context: TrainContext) -> None:
        """Hand out the controller once, at step 0."""
        context.on_checkpoint(0, PDPolicy(self.resolve_hyperparameters(context.hyperparameters)))
