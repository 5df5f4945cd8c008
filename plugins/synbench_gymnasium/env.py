"""What a registered Gymnasium env offers synbench, and the wrapper that reports it every step.

:func:`describe` builds one env and says which signals it can give (:class:`EnvDescription`);
:class:`SynbenchSignals` wraps an env made by ``gymnasium.make`` and adds ``info[synbench.SIGNALS_KEY]``
after every ``reset`` and ``step``, plus the capabilities of :mod:`synbench.capabilities`.

Signals, by what the env is:

- every env: ``ctrl``, the action clipped to the action ``Box``'s finite bounds (what a bounded env
  applies); for a MuJoCo env ``data.ctrl`` after the step, clamped to the ctrl range as MuJoCo clamps it;
- a MuJoCo env (``env.unwrapped.model`` / ``.data`` are a ``mujoco.MjModel`` / ``MjData``) whose actuators
  each drive one hinge or slide joint (every Gymnasium MuJoCo locomotion env): ``qpos`` and
  ``actuator_velocity`` of the actuated joints (rad, rad/s), ``actuator_force`` = gear ·
  ``data.actuator_force`` (N·m), and the capabilities :class:`synbench.ActuatedJoints` and
  :class:`synbench.MujocoModel`;
- ``work`` (J), exact: Σ over physics substeps of Σ_j |force_j · velocity_j| · timestep, for a Gymnasium
  ``MujocoEnv`` (it steps the physics in ``_step_mujoco_simulation``; the wrapper replaces that method of
  the one env it wraps by the same calls made one substep at a time, which MuJoCo computes bit for bit as
  ``mj_step(nstep=frame_skip)``, and reads each substep's actuator power);
- ``forward_velocity`` (m/s): the env's own ``info["x_velocity"]``, where it reports one (Gymnasium's
  locomotion envs: the mean forward velocity of the root over the step, (x_after − x_before) / dt);
- ``task_score``, where the agent's performance reads the env's ``info`` (a success flag, or a named
  value: :mod:`synbench_gymnasium.performance`): the flag at this step (1.0 or 0.0), or the value itself, or
  its mean or sum over the rollout's steps so far.

What an env cannot give is declared unavailable (``AgentInfo.unavailable_signals``), never reported as 0.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import mujoco
import numpy as np

from synbench import SIGNALS_KEY, ActuatedJoints, Capability, MujocoModel, SynbenchError
from synbench_gymnasium.performance import is_number

__all__ = ["EnvDescription", "SynbenchSignals", "describe"]

_JOINT_TRANSMISSION = int(mujoco.mjtTrn.mjTRN_JOINT)
_ONE_DOF_JOINTS = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
_RK4 = int(mujoco.mjtIntegrator.mjINT_RK4)


@dataclass(frozen=True)
class EnvDescription:
    """What one Gymnasium env (one id and keyword arguments) offers.

    Attributes:
        actuator_names: one name per action dimension, action order (``A``).
        joint_names: the joint each actuator drives (MuJoCo), else the actuator names.
        dt: seconds per env step (``env.unwrapped.dt``), or ``None`` if the env does not say.
        mujoco_joints: a MuJoCo env whose actuators each drive one hinge or slide joint, action = ctrl.
        exact_work: its physics runs through ``MujocoEnv._step_mujoco_simulation``, so the wrapper
            measures the work of every substep.
        forward_velocity: the env reports ``info["x_velocity"]`` after a step.
        episode_steps: ``env.spec.max_episode_steps`` (``None``: no limit).
        unavailable: the required signals this env cannot give.
        info_keys: the keys of the env's ``info`` after a step, each with whether its value is a finite
            real scalar (a number or a flag, which ``task_score`` can report).
    """

    actuator_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    dt: float | None
    mujoco_joints: bool
    exact_work: bool
    forward_velocity: bool
    episode_steps: int | None
    unavailable: tuple[str, ...] = field(default=())
    info_keys: Mapping[str, bool] = field(default_factory=dict)


def _mujoco_handles(plant: Any) -> tuple[Any, Any] | None:
    model, data = getattr(plant, "model", None), getattr(plant, "data", None)
    if isinstance(model, mujoco.MjModel) and isinstance(data, mujoco.MjData):
        return model, data
    return None


def _joint_actuators(model: Any, action_dim: int) -> bool:
    """Whether every actuator drives one hinge or slide joint, one per action dimension."""
    if model.nu != action_dim or model.nu == 0:
        return False
    joints = model.actuator_trnid[:, 0]
    return all(
        model.actuator_trntype[i] == _JOINT_TRANSMISSION and model.jnt_type[joints[i]] in _ONE_DOF_JOINTS
        for i in range(model.nu)
    ) and bool(np.all(model.actuator_gear[:, 0] > 0))


def describe(env: gymnasium.Env) -> EnvDescription:
    """Probe ``env`` (a ``gymnasium.make`` result with a 1-D ``Box`` action space): reset, one step.

    The env is left reset-and-stepped; close it afterwards.
    """
    action_dim = int(env.action_space.shape[0])
    plant = env.unwrapped
    handles = _mujoco_handles(plant)
    joints = handles is not None and _joint_actuators(handles[0], action_dim)
    if handles is not None:
        model = handles[0]
        if joints:  # an unnamed motor (Hopper's, Walker2d's) is named after its joint
            names = tuple(model.joint(j).name or f"joint {j}" for j in model.actuator_trnid[:, 0])
            actuators = tuple(model.actuator(i).name or names[i] for i in range(model.nu))
        else:
            actuators = names = tuple(f"action {i}" for i in range(action_dim))
    else:
        actuators = names = tuple(f"action {i}" for i in range(action_dim))
    dt = getattr(plant, "dt", None)
    dt = float(dt) if isinstance(dt, int | float) and not isinstance(dt, bool) and dt > 0 else None
    wrapped = SynbenchSignals(env, joints=joints, measure_work=joints)
    wrapped.reset(seed=0)
    middle = _middle(env.action_space)
    _, _, _, _, info = wrapped.step(middle)
    exact = joints and wrapped.substeps_last_step > 0
    velocity = info.get("x_velocity")
    has_velocity = (
        isinstance(velocity, int | float | np.floating)
        and not isinstance(velocity, bool)
        and math.isfinite(velocity)
    )
    unavailable = []
    if not joints:
        unavailable += ["actuator_force", "actuator_velocity", "qpos"]
    if not exact:
        unavailable.append("work")
    if not has_velocity:
        unavailable.append("forward_velocity")
    limit = getattr(env.spec, "max_episode_steps", None) if env.spec is not None else None
    return EnvDescription(
        actuator_names=actuators,
        joint_names=names,
        dt=dt,
        mujoco_joints=joints,
        exact_work=exact,
        forward_velocity=has_velocity,
        episode_steps=limit if isinstance(limit, int) else None,
        unavailable=tuple(k for k in _ORDER if k in unavailable),
        info_keys={str(k): is_number(v) for k, v in info.items() if k != SIGNALS_KEY},
    )


_ORDER = ("actuator_force", "actuator_velocity", "work", "qpos", "forward_velocity")


def _middle(space: Any) -> np.ndarray:
    low, high = np.asarray(space.low, dtype=np.float64), np.asarray(space.high, dtype=np.float64)
    bounded = np.isfinite(low) & np.isfinite(high)
    return np.where(bounded, (low + high) / 2, 0.0).astype(space.dtype)


class SynbenchSignals(gymnasium.Wrapper):
    """Adds synbench's signals to the ``info`` of a Gymnasium env, and its capabilities.

    Args:
        env: the env from ``gymnasium.make`` (with its ``TimeLimit``); its action space is a 1-D ``Box``.
        joints: the env is a MuJoCo env whose actuators each drive one hinge or slide joint
            (:attr:`EnvDescription.mujoco_joints`): report ``qpos``, ``actuator_force`` and
            ``actuator_velocity`` and offer ActuatedJoints and MujocoModel.
        measure_work: measure each step's work substep by substep (a Gymnasium ``MujocoEnv``).
        forward_velocity: report ``info["x_velocity"]`` as ``forward_velocity``.
        score: ``(info key, mode)``: report ``task_score`` from ``info[key]`` after every step, mode
            ``"flag"`` (1.0 where it is true, else 0.0), ``"final"`` (the value), ``"mean"`` or ``"sum"``
            (over the rollout's steps so far); ``None``: no ``task_score``.

    Attributes:
        substeps_last_step: physics substeps the work measurement saw during the last step (0 where the
            env does not step its physics through ``_step_mujoco_simulation``).
    """

    def __init__(
        self,
        env: gymnasium.Env,
        *,
        joints: bool,
        measure_work: bool,
        forward_velocity: bool = False,
        score: tuple[str, str] | None = None,
    ) -> None:
        super().__init__(env)
        self._joints, self._forward, self._score = joints, forward_velocity, score
        self._score_sum, self._score_steps = 0.0, 0
        self._low = np.asarray(env.action_space.low, dtype=np.float64)
        self._high = np.asarray(env.action_space.high, dtype=np.float64)
        self.substeps_last_step = 0
        self._work = 0.0
        self._capabilities: tuple[Capability, ...] = ()
        plant = env.unwrapped
        if joints:
            model, data = _mujoco_handles(plant)  # type: ignore[misc]
            self._model, self._data = model, data
            trn = model.actuator_trnid[:, 0]
            self._qpos_index = model.jnt_qposadr[trn].astype(np.intp)
            self._dof_index = model.jnt_dofadr[trn].astype(np.intp)
            self._gear = model.actuator_gear[:, 0].copy()
            clamped = not model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CLAMPCTRL)
            limited = model.actuator_ctrllimited.astype(bool) & clamped
            self._ctrl_low = np.where(limited, model.actuator_ctrlrange[:, 0], -np.inf)
            self._ctrl_high = np.where(limited, model.actuator_ctrlrange[:, 1], np.inf)
            for array in (self._qpos_index, self._dof_index, self._gear):
                array.flags.writeable = False
            self._capabilities = self._build_capabilities()
            if measure_work and callable(getattr(plant, "_step_mujoco_simulation", None)):
                plant._step_mujoco_simulation = self._step_simulation

    # ------------------------------------------------------------------------------------ capabilities
    def _build_capabilities(self) -> tuple[Capability, ...]:
        qpos, qvel, qpos_index, dof_index = (
            self._data.qpos,
            self._data.qvel,
            self._qpos_index,
            self._dof_index,
        )
        joints = ActuatedJoints(
            positions=lambda: qpos[qpos_index],
            velocities=lambda: qvel[dof_index],
            gear=self._gear,
            ctrl_low=self._ctrl_low,
            ctrl_high=self._ctrl_high,
        )
        handles = MujocoModel(
            model=self._model,
            data=self._data,
            actuated_qpos_index=self._qpos_index,
            actuated_dof_index=self._dof_index,
            actuator_gear=self._gear,
        )
        return (joints, handles)

    def synbench_capabilities(self) -> tuple[Capability, ...]:
        """ActuatedJoints and MujocoModel for a MuJoCo env with joint actuators, else none."""
        return self._capabilities

    # ---------------------------------------------------------------------------------------- physics
    def _step_simulation(self, ctrl: np.ndarray, n_frames: int) -> None:
        """``MujocoEnv._step_mujoco_simulation``, one ``mj_step`` at a time, summing the actuator work.

        Gymnasium's own: ``data.ctrl[:] = ctrl``, ``mj_step(model, data, nstep=n_frames)``,
        ``mj_rnePostConstraint``. Per substep the power is force × velocity in actuator space (the same
        product in joint space): with Euler both come from the substep's forward pass at the state it
        started from; after an RK4 step ``data.actuator_velocity`` is the last Runge-Kutta stage's, so the
        velocity is taken from the state before the substep (gear · q̇), as synbench's own robots do.
        """
        model, data = self._model, self._data
        data.ctrl[:] = ctrl
        rk4 = int(model.opt.integrator) == _RK4
        work = 0.0
        for _ in range(int(n_frames)):
            if rk4:
                velocity = self._gear * data.qvel[self._dof_index]
                mujoco.mj_step(model, data)
                power = data.actuator_force * velocity
            else:
                mujoco.mj_step(model, data)
                power = data.actuator_force * data.actuator_velocity
            work += float(np.abs(power).sum()) * float(model.opt.timestep)
        mujoco.mj_rnePostConstraint(model, data)
        self._work += work
        self.substeps_last_step += int(n_frames)

    # ----------------------------------------------------------------------------------- Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        """Reset the env; ``info[SIGNALS_KEY]`` holds the actuated joint angles (``qpos``) where known."""
        obs, info = self.env.reset(seed=seed, options=options)
        self._score_sum, self._score_steps = 0.0, 0
        info = dict(info)
        info[SIGNALS_KEY] = {"qpos": self._data.qpos[self._qpos_index]} if self._joints else {}
        return obs, info

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict]:
        """Step the env and add this step's signals under ``info[SIGNALS_KEY]`` (float64 copies)."""
        self._work, self.substeps_last_step = 0.0, 0
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info)
        signals: dict[str, Any] = {}
        if self._joints:
            data = self._data
            signals["ctrl"] = np.minimum(np.maximum(data.ctrl, self._ctrl_low), self._ctrl_high)
            signals["actuator_force"] = self._gear * data.actuator_force
            signals["actuator_velocity"] = data.qvel[self._dof_index]
            signals["qpos"] = data.qpos[self._qpos_index]
            if self.substeps_last_step:
                signals["work"] = np.float64(self._work)
        else:
            applied = np.asarray(action, dtype=np.float64).reshape(self._low.shape)
            signals["ctrl"] = np.clip(applied, self._low, self._high)  # ±inf bounds leave it as it is
        if self._forward:
            if "x_velocity" not in info:
                where = self.env.spec.id if self.env.spec else "the env"
                raise SynbenchError(
                    f"{where}: reported info['x_velocity'] after its first step but not after this one; "
                    "synbench reads the forward velocity from it"
                )
            signals["forward_velocity"] = np.float64(info["x_velocity"])
        if self._score is not None:
            signals["task_score"] = self._task_score(info)
        info[SIGNALS_KEY] = signals
        return obs, reward, terminated, truncated, info

    def _task_score(self, info: Mapping[str, Any]) -> np.float64:
        """This step's ``task_score`` from ``info[key]`` (see ``score``)."""
        key, mode = self._score  # type: ignore[misc]
        if key not in info or not is_number(info[key]):
            where = self.env.spec.id if self.env.spec else "the env"
            raise SynbenchError(
                f"{where}: reported info[{key!r}] as a number after its first step but not after this one "
                f"(got {info.get(key, 'nothing')!r}); synbench reads the performance from it"
            )
        value = float(np.asarray(info[key], dtype=np.float64))
        if mode == "flag":
            return np.float64(1.0 if value else 0.0)
        self._score_sum += value
        self._score_steps += 1
        if mode == "sum":
            return np.float64(self._score_sum)
        return np.float64(self._score_sum / self._score_steps if mode == "mean" else value)
