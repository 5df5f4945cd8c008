"""The Jacobian-transpose PD controller: the classical baseline of the thesis's arm study.

Thesis §2.3.1.2, eq. 2.3.5, for a tracked point (a fingertip) following a moving target::

    τ(t) = −Jᵀ(θ) · k · Δp − A · θ − B · θ̇

- Δp = tracked point − target in the task coordinates (E,), m: the endpoint error; −k·Δp is a task-space
  spring force (N);
- J(θ) (E, J): the task Jacobian over the actuated joints; Jᵀ maps that force to joint torques (N·m);
- A·θ and B·θ̇: a local joint-space PD (diagonal gains A in N·m/rad, B in N·m·s/rad) that keeps the
  joints near zero and damps them;
- τ is turned into the actuators' control by dividing by their gears and clipping to the ctrl range.

What it reads, through synbench's typed capabilities (docs/plugins.md, "Capabilities"): the env's
:class:`synbench.TrackedPoint` (Δp), :class:`synbench.TaskJacobian` (J) and
:class:`synbench.ActuatedJoints` (θ, θ̇, gears, ctrl range). An env without them is refused, naming what
is missing. An env written for synbench 0.1 that exposes the old attributes instead (``model``, ``data``,
``tracked_site_id``, ``target``, ``actuated_qpos_index``, ``actuated_dof_index``, ``actuator_gear``) still
works, with a ``DeprecationWarning``.

It needs no training: ``train`` hands out one "checkpoint" at step 0, so DSA and SEA, which need two
checkpoints or more, are reported as not applicable.

**Gains.** Defaults k = 3000 N/m, A = 2 N·m/rad, B = 3 N·m·s/rad were chosen by the grid search in
``benchmarks/tune_pd_gains.py`` (k ∈ {300, 1000, 3000, 10000}, A ∈ {0, 2}, B ∈ {1, 3, 10}; 2 rollouts ×
1000 steps each): the lowest geometric-mean RMS tracking error over Arm2D (2 DOF), Arm3D 3-DOF planar line
and Arm3D 3-DOF circle short of k = 10000, whose ~10 % lower error costs up to 20 % more work with the
actuators mostly saturated. Measured: 0.036 m (Arm2D), 0.041 m (line), 0.049 m (circle). Those arms'
weakest actuator gives :data:`REFERENCE_TORQUE` = 25 N·m. On an arm with weaker actuators the same gains
would saturate them (a bang-bang controller), so with ``fit_actuators = true`` (the default) all three
gains are multiplied by :func:`gain_scale` = min(1, τ_weakest / 25 N·m), τ_weakest = min_j gear_j ·
max|ctrl range_j|: 1 on every first-party arm, 0.04 on an arm of ±1 N·m motors. ``fit_actuators = false``
applies k, A and B as given.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from synbench import (
    ActuatedJoints,
    AgentInfo,
    AlgorithmBase,
    MissingCapability,
    RolloutStart,
    SynbenchError,
    TaskJacobian,
    TrackedPoint,
    TrainContext,
    hyperparameter,
    require,
    warn_deprecated,
)

# ==================================================================================================
# Hyperparameters (what is safe to change from a suite)
# ==================================================================================================
_GAIN = {"minimum": 0.0}

REFERENCE_TORQUE = 25.0
"""N·m: the weakest actuator of the arms the default gains were tuned on (Arm2D's elbow gear 25 × ctrl 1;
Arm3D at torque_scale 0.25: gear 25)."""

HYPERPARAMETERS = (
    hyperparameter("k", 3000.0, "number", "task-space stiffness of the endpoint spring (N/m)", **_GAIN),
    hyperparameter("A", 2.0, "number", "joint stiffness of the local PD, every joint (N·m/rad)", **_GAIN),
    hyperparameter("B", 3.0, "number", "joint damping of the local PD, every joint (N·m·s/rad)", **_GAIN),
    hyperparameter(
        "fit_actuators",
        True,
        "bool",
        f"scale k, A and B by min(1, weakest actuator torque / {REFERENCE_TORQUE:g} N·m)",
    ),
)
"""``k``, ``A`` and ``B``: numbers >= 0 (a gain of 0 switches its term off); ``fit_actuators``: a bool."""

NEEDS = (TrackedPoint, TaskJacobian, ActuatedJoints)
"""The capabilities the controller reads."""

_LEGACY_ATTRIBUTES = (
    "model",
    "data",
    "tracked_site_id",
    "target",
    "actuated_qpos_index",
    "actuated_dof_index",
    "actuator_gear",
)


def gain_scale(joints: ActuatedJoints) -> float:
    """min(1, τ_weakest / :data:`REFERENCE_TORQUE`), τ_weakest the smallest ``joints.torque_limit`` (N·m)."""
    weakest = float(np.min(joints.torque_limit))
    return min(1.0, weakest / REFERENCE_TORQUE) if np.isfinite(weakest) else 1.0


def _legacy_capabilities(env: Any) -> tuple[TrackedPoint, TaskJacobian, ActuatedJoints] | None:
    """The capabilities of an env that exposes synbench 0.1's attributes instead (deprecated), or ``None``."""
    plant = getattr(env, "unwrapped", env)
    if not all(hasattr(plant, name) for name in _LEGACY_ATTRIBUTES) or plant.tracked_site_id is None:
        return None
    import mujoco

    warn_deprecated(
        f"env {type(plant).__name__} exposes the pd controller's old attributes "
        f"({', '.join(_LEGACY_ATTRIBUTES)}); offer synbench.TrackedPoint, synbench.TaskJacobian and "
        "synbench.ActuatedJoints from synbench_capabilities() instead (docs/plugins.md#capabilities)",
        "0.3",
        stacklevel=4,
    )
    model, data, site = plant.model, plant.data, plant.tracked_site_id
    qpos_index, dof_index = np.asarray(plant.actuated_qpos_index), np.asarray(plant.actuated_dof_index)
    buffer = np.zeros((3, model.nv))

    def jacobian() -> np.ndarray:
        mujoco.mj_jacSite(model, data, buffer, None, site)
        return buffer[:, dof_index]

    space = env.action_space
    return (
        TrackedPoint(
            position=lambda: data.site_xpos[site].copy(), target=lambda: np.asarray(plant.target, float)
        ),
        TaskJacobian(jacobian=jacobian),
        ActuatedJoints(
            positions=lambda: data.qpos[qpos_index],
            velocities=lambda: data.qvel[dof_index],
            gear=plant.actuator_gear,
            ctrl_low=space.low,
            ctrl_high=space.high,
        ),
    )


def plant_capabilities(
    env: Any, owner: str | None = None
) -> tuple[TrackedPoint, TaskJacobian, ActuatedJoints]:
    """What the controller reads from ``env``: :data:`NEEDS`, in that order.

    Raises:
        MissingCapability: naming each missing capability and its section of docs/plugins.md.
    """
    try:
        return require(env, *NEEDS, by="pd (a model-based tracking controller)", owner=owner)
    except MissingCapability:
        legacy = _legacy_capabilities(env)
        if legacy is None:
            raise
        return legacy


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
        jacobian: J, shape (E, J): task-coordinate velocity (m/s) per joint velocity (rad/s).
        error: Δp = tracked point − target in the task coordinates, shape (E,), m.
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
    """Reads the plant's state and applies :func:`pd_torque` as actuator control.

    Bound to each rollout's env by ``start_rollout`` (synbench's rollout hook; ``observe_env``, the older
    one, binds the same way, for callers that only have an env). Because the hook names the rollout, the
    controller also runs in lockstep collection (``evaluation.batched_rollouts``): ``act_batch`` computes
    row b from rollout b's env, with the same arithmetic as ``act``, so both modes give the same rollouts.

    Attributes:
        scale: the factor applied to the given gains (:func:`gain_scale` with ``fit_actuators``, else 1),
            known once bound to an env.
    """

    def __init__(self, gains: Mapping[str, Any]) -> None:
        self.k, self.a, self.b = float(gains["k"]), float(gains["A"]), float(gains["B"])
        self.fit_actuators = bool(gains.get("fit_actuators", True))
        self.scale = 1.0
        self._plant: tuple[TrackedPoint, TaskJacobian, ActuatedJoints] | None = None
        self._rollouts: dict[int, tuple[Any, ...]] = {}
        """Rollout index → its binding (plant, scale, low, high), for ``act_batch``."""

    def start_rollout(self, rollout: RolloutStart) -> None:
        """Bind to the rollout's env before its first action (and remember it as row ``rollout.index``)."""
        self.observe_env(rollout.env)
        self._rollouts[rollout.index] = (self._plant, self.scale, self._low, self._high)

    def observe_env(self, env: Any) -> None:
        """Bind to the evaluation env (after its reset): read its capabilities, fit the gains.

        Raises:
            MissingCapability: the env lacks one of :data:`NEEDS`.
        """
        self._plant = plant_capabilities(env)
        self.scale = gain_scale(self._plant[2]) if self.fit_actuators else 1.0
        space = env.action_space
        self._low, self._high = np.asarray(space.low, float), np.asarray(space.high, float)

    def act_batch(self, observations: np.ndarray) -> np.ndarray:
        """Row b's control from rollout b's env (bound by ``start_rollout``), shape (B, J)."""
        rows = []
        for index in range(len(observations)):
            if index not in self._rollouts:
                raise SynbenchError(f"the pd policy has no env for row {index}: call start_rollout first")
            self._plant, self.scale, self._low, self._high = self._rollouts[index]
            rows.append(self.act(observations[index]))
        return np.stack(rows)

    def torque(self) -> np.ndarray:
        """The PD torques for the bound env's current state, shape (J,), N·m."""
        if self._plant is None:
            raise SynbenchError("the pd policy acts on an env's state: call observe_env(env) first")
        tracked, task, joints = self._plant
        scale, axes = self.scale, list(tracked.task_axes)
        # J and Δp in all three world coordinates, zero outside the task axes: the same torques as in the
        # task coordinates, and the arithmetic of synbench 0.1 (a column-major 3-row Jacobian, as slicing
        # mj_jacSite's output gave), so the first-party arms' numbers are bitwise unchanged
        jacobian = np.zeros((3, joints.gear.size), order="F")
        jacobian[axes] = task.jacobian()
        error = np.zeros(3)
        error[axes] = tracked.task_error()
        return pd_torque(
            jacobian,
            error,
            joints.positions(),
            joints.velocities(),
            self.k * scale,
            self.a * scale,
            self.b * scale,
        )

    def act(self, observation: np.ndarray) -> np.ndarray:
        """The control for the current state (the observation itself is not needed), shape (J,)."""
        assert self._plant is not None
        return np.clip(self.torque() / self._plant[2].gear, self._low, self._high)

    def save(self, path: Path) -> Path | None:
        """Write the gains as JSON (``<path>.json``): the whole controller."""
        import json

        target = Path(path).with_suffix(".json")
        target.parent.mkdir(parents=True, exist_ok=True)
        gains = {"k": self.k, "A": self.a, "B": self.b, "fit_actuators": self.fit_actuators}
        target.write_text(json.dumps({**gains, "scale": self.scale}))
        return target


# ==================================================================================================
# The algorithm plugin
# ==================================================================================================
class JacobianTransposePD(AlgorithmBase):
    """Algorithm ``pd``: the Jacobian-transpose PD controller; no training, one checkpoint at step 0.

    Hyperparameters ``k``, ``A``, ``B`` (numbers >= 0) and ``fit_actuators`` (bool; unknown keys, wrong
    types and negative gains are refused) are handled by :class:`synbench.AlgorithmBase`.
    """

    name = "pd"
    description = "Jacobian-transpose PD controller (thesis eq. 2.3.5); agents with a tracked point only"
    needs_training = False
    hyperparameter_specs = HYPERPARAMETERS
    added_hyperparameters: ClassVar[Mapping[str, Any]] = {"fit_actuators": True}  # added after 0.1

    def incompatibility(self, agent: AgentInfo, env: Any) -> str | None:
        """Needs an env offering :data:`NEEDS` (the arms); refuses the others, naming what is missing."""
        try:
            plant_capabilities(env, owner=f"agent '{agent.name}'")
        except MissingCapability as exc:
            return str(exc)
        return None

    def train(self, context: TrainContext) -> None:
        """Hand out the controller once, at step 0."""
        context.on_checkpoint(0, PDPolicy(self.resolve_hyperparameters(context.hyperparameters)))
