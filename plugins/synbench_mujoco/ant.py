"""Ant (thesis ICRA Paper 2, ch. 3, Fig. 3.1E/F and 3.2D; the thesis's public code): the agent ``ant``.

The model (assets/ant.xml) is the thesis's long-legged ant ``ant_run.xml``: a 3 kg sphere torso on a free
joint, four legs of density-5 capsules (0.28 m aux + 0.28 m upper leg + 1.27 m lower leg), 8 motor-driven
hinges (gear 80 N·m at the hips, 100 N·m at the ankles), timestep 0.01 s with RK4 and ``frame_skip`` 5, so
``dt = 0.05`` s. Variants are derived in code (:func:`ant_spec`): the squat tasks add a mocap target body
(visual only), and "redundant" limbs turn each hip about its ankle's horizontal axis.

Parameters (invalid values and combinations raise :class:`synbench.InvalidParameterError`, listing what is
valid, from :meth:`AntAgent.info`, :meth:`AntAgent.make_env` and ``gymnasium.make("synbench/Ant-v0", ...)``):

- ``task``: ``"run"`` (default) or ``"squat"``;
- ``limbs``: ``"regular"`` (default; hips about z, [-20, 20]°) or ``"redundant"`` (hips about the ankles'
  axes, [0, 30]° or [-30, 0]°; the thesis's AntSquaTRedundant, so valid only with ``task="squat"``).
  Valid (task, limbs): (run, regular), (squat, regular), (squat, redundant).

Action (8,), ctrl in [-1, 1], in the reference's order ``hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3,
hip_4, ankle_4`` (its ant_run/ant_squat XML actuator order and its ``joint_list``; Gymnasium's Ant starts
at leg 4 instead: hip_4, ankle_4, hip_1, ...). Leg k: 1 at (+x, +y), 2 at (−x, +y), 3 at (−x, −y),
4 at (+x, −y). Actuators are named after their joints; these names are the spatial-synergy labels.

State conventions (all tasks): the torso position is the free joint's ``qpos[0:3]`` after the step and its
orientation the rotation matrix of ``qpos[3:7]``. The reference read ``get_body_com("torso")`` (body
``xpos``) and ``geom_xmat[1]``, which MuJoCo last computed at the start of the step's final substep, i.e.
one physics substep (0.01 s) earlier; synbench scores the state that the observation reports.
Reset, as the reference (Gymnasium's v5 convention, :meth:`MujocoRobotEnv._reset_state`): ``qpos0 +
U(±0.1)`` on every coordinate (torso at z = 1.4 m, joint angles 0, so the ant drops onto the floor and the
ankle limits push the ankles into range) and ``qvel = 0.1·N(0, 1)``. No task terminates; ``gymnasium.make``
truncates at 1000 steps (50 s).

Contact forces ``cfrc_ext`` are computed after every step with ``mj_rnePostConstraint`` (as Gymnasium's
v5 envs do). The thesis ran mujoco-py 2.0.2.13 on MuJoCo 2.0, which no longer called that function by
default, so there ``cfrc_ext`` was all zeros (openai/gym#1541): the contact cost (run) and contact bonus
(squat) below were probably 0 in the thesis's training runs. synbench computes them as the code is written.

Signals beyond the base env's: ``contacts`` (4,), 1.0 where leg k's lower-leg ("ankle") capsule, whose tip
is the foot, has an active contact with the floor (a contact that MuJoCo includes in the constraint
problem: distance below the pair's margin, 0.02 m here), else 0.0; squat also ``task_error`` (1,) =
torso z − target z (m), against the target that the step's reward used.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import EzPickle

from synbench import AgentInfo, InvalidParameterError, WindowSpec, parameter
from synbench_mujoco.agent import MujocoAgent
from synbench_mujoco.env import MujocoRobotEnv
from synbench_mujoco.model import load_spec

__all__ = [
    "ACTUATOR_NAMES",
    "ANT",
    "FOOT_GEOMS",
    "GYMNASIUM_ID",
    "VALID_COMBINATIONS",
    "AntAgent",
    "AntEnv",
    "AntRunEnv",
    "AntSquatEnv",
    "ant_spec",
    "make_gymnasium_env",
]

ASSET = "ant.xml"
GYMNASIUM_ID = "synbench/Ant-v0"
MAX_EPISODE_STEPS = 1000
FRAME_SKIP = 5
DT = 0.05  # s per env step: timestep 0.01 × FRAME_SKIP (checked against the model in the tests)
TASKS = ("run", "squat")
LIMBS = ("regular", "redundant")
VALID_COMBINATIONS = (("run", "regular"), ("squat", "regular"), ("squat", "redundant"))
ACTUATOR_NAMES = ("hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3", "hip_4", "ankle_4")
JOINT_NAMES = ACTUATOR_NAMES  # each motor has its joint's name
FOOT_GEOMS = ("left_ankle_geom", "right_ankle_geom", "third_ankle_geom", "fourth_ankle_geom")
"""The lower-leg capsules of legs 1..4, whose tips are the feet (the ``contacts`` signal's order)."""
FLOOR_GEOM = "floor"
TORSO = "torso"
TARGET = "target"
REDUNDANT_HIP_RANGE = 30.0  # degrees: [0, 30] where the ankle's range is positive, else [-30, 0]

SQUAT_FLIP_STEPS = 75
SQUAT_LOW = 0.3  # m, the low target height of both squat variants
UNHEALTHY_PENALTY = -5.0


def check_combination(task: str, limbs: str, owner: str) -> None:
    """Raise :class:`InvalidParameterError` unless (task, limbs) is one of :data:`VALID_COMBINATIONS`."""
    if (task, limbs) not in VALID_COMBINATIONS:
        listed = ", ".join(f"(task={t!r}, limbs={b!r})" for t, b in VALID_COMBINATIONS)
        raise InvalidParameterError(
            f"{owner}: limbs={limbs!r} is not valid with task={task!r} (redundant limbs exist for the "
            f"squat task only, as the thesis's AntSquaTRedundant); valid combinations: {listed}."
        )


def ant_spec(task: str = "run", limbs: str = "regular") -> mujoco.MjSpec:
    """Return the Ant spec for ``task`` and ``limbs``, derived from assets/ant.xml.

    - ``limbs="redundant"`` (the reference's ``ant_squatv3.xml``): each hip ``hip_k`` gets the axis of its
      leg's ankle ``ankle_k`` (horizontal, perpendicular to the leg) and the range [0, 30]° where the
      ankle's range is positive (legs 1, 4), [-30, 0]° where it is negative (legs 2, 3).
    - ``task="squat"``: a mocap body ``target`` with a sphere site (no geom, so no physics), which the env
      moves to the current target (for rendering only).

    Args:
        task: ``"run"`` or ``"squat"``.
        limbs: ``"regular"`` or ``"redundant"``.

    Raises:
        InvalidParameterError: an unknown task or limbs, or redundant limbs with task "run".
    """
    owner = "ant_spec"
    if task not in TASKS:
        raise InvalidParameterError(f"{owner}: invalid task {task!r}; valid: {', '.join(map(repr, TASKS))}.")
    if limbs not in LIMBS:
        raise InvalidParameterError(
            f"{owner}: invalid limbs {limbs!r}; valid: {', '.join(map(repr, LIMBS))}."
        )
    check_combination(task, limbs, owner)
    spec = load_spec(ASSET)
    if limbs == "redundant":
        for leg in range(1, 5):
            hip, ankle = spec.joint(f"hip_{leg}"), spec.joint(f"ankle_{leg}")
            hip.axis = ankle.axis.copy()
            hip.range = [0.0, REDUNDANT_HIP_RANGE] if ankle.range[0] > 0 else [-REDUNDANT_HIP_RANGE, 0.0]
    if task == "squat":
        target = spec.worldbody.add_body(name=TARGET, mocap=True, pos=[0.0, 0.0, 1.2])
        target.add_site(name=TARGET, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.05, 0.05, 0.05])
        target.sites[0].rgba = [0.9, 0.2, 0.2, 1.0]
    return spec


class AntEnv(MujocoRobotEnv):
    """What the Ant tasks share: foot contacts, contact forces, torso pose and the health check.

    Not registered by itself: build :class:`AntRunEnv` or :class:`AntSquatEnv`.

    Attributes:
        healthy_z_range: the torso height range (m, inclusive) outside which a step is penalised by −5.
    """

    healthy_z_range: tuple[float, float] = (0.26, 1.5)

    def __init__(
        self, spec: mujoco.MjSpec, render_mode: str | None = None, contact_forces: str = "mujoco"
    ) -> None:
        """Compile ``spec`` (see :func:`ant_spec`) and index the feet and the floor.

        Args:
            spec: an Ant spec.
            render_mode: ``None`` or ``"rgb_array"`` (tracking camera).
            contact_forces: ``"mujoco"``: the reward's contact terms use ``cfrc_ext`` as MuJoCo computes
                it; ``"zero"``: as the thesis's runs saw them under MuJoCo 2.0 (``cfrc_ext`` all zero, so
                no contact cost or bonus).
        """
        self._zero_contact_forces = contact_forces == "zero"
        super().__init__(
            spec,
            frame_skip=FRAME_SKIP,
            forward_joint="root",
            reset_noise_scale=0.1,
            render_mode=render_mode,
            camera="track",
        )
        model = self.model
        self._floor = model.geom(FLOOR_GEOM).id
        self._foot_of_geom = np.full(model.ngeom, -1, dtype=np.intp)  # geom id → foot index, -1: not a foot
        for foot, name in enumerate(FOOT_GEOMS):
            self._foot_of_geom[model.geom(name).id] = foot
        self._cfrc_ext = self.data.cfrc_ext  # (nbody, 6) view

    # Shared pieces --------------------------------------------------------------------------------
    def torso_position(self) -> np.ndarray:
        """The torso's position (m), shape (3,): a copy of the free joint's ``qpos[0:3]``."""
        return self._qpos[0:3].copy()

    def torso_z_axis_row(self) -> np.ndarray:
        """Row 3 of the torso's rotation matrix (the world z components of its x, y, z axes), shape (3,).

        The reference's ``geom_xmat[1][6:9]`` (the torso geom sits at the body origin, unrotated), here from
        the current quaternion ``qpos[3:7]``, normalised (reset noise leaves it slightly off unit length).
        """
        w, x, y, z = self._qpos[3:7]
        n = w * w + x * x + y * y + z * z
        return np.array(
            (2.0 * (x * z - w * y) / n, 2.0 * (y * z + w * x) / n, 1.0 - 2.0 * (x * x + y * y) / n)
        )

    def is_healthy(self) -> bool:
        """Whether the torso position is finite and its height within :attr:`healthy_z_range` (inclusive)."""
        position = self._qpos[0:3]
        low, high = self.healthy_z_range
        return bool(np.isfinite(position).all() and low <= position[2] <= high)

    def foot_contacts(self) -> np.ndarray:
        """Shape (4,), 1.0 where foot k (lower-leg capsule of leg k) has an active contact with the floor."""
        contacts = np.zeros(len(FOOT_GEOMS))
        if self.data.ncon:
            contact = self.data.contact
            geoms = contact.geom
            first_is_floor = geoms[:, 0] == self._floor
            other = np.where(first_is_floor, geoms[:, 1], geoms[:, 0])
            touching = (first_is_floor | (geoms[:, 1] == self._floor)) & (
                contact.dist < contact.includemargin
            )
            feet = self._foot_of_geom[other[touching]]
            contacts[feet[feet >= 0]] = 1.0
        return contacts

    def _contact_forces(self) -> np.ndarray:
        """``cfrc_ext`` (nbody, 6) after the step (runs ``mj_rnePostConstraint``); a view into ``data``."""
        if self._zero_contact_forces:
            return np.zeros_like(self._cfrc_ext)
        mujoco.mj_rnePostConstraint(self.model, self.data)
        return self._cfrc_ext

    def _extra_signals(self, signals: dict[str, Any]) -> None:
        signals["contacts"] = self.foot_contacts()


class AntRunEnv(AntEnv, EzPickle):
    """Ant, task "run" (the thesis's AntRun, ``AntRunEnv`` with ``AntRun-Energy0-v0``'s settings).

    - reward: ``v_x − 0.5·Σa² − 5e-4·Σ clip(cfrc_ext, −1, 1)²``, plus −5 on steps where the torso height
      is outside [0.26, 1.5] m (no healthy bonus, no termination); ``v_x`` is the torso's forward
      velocity over the step (m/s), ``a`` the action as given;
    - observation (27,): ``qpos[2:]`` (torso z, torso quaternion, 8 joint angles) then ``qvel`` (14: torso
      linear and angular velocity, 8 joint velocities); obs[13] is ``v_x`` (the reference's
      ``x_speed_index``). The reference appended the clipped ``cfrc_ext`` (84 numbers, zeros under its
      MuJoCo 2.0); like Gymnasium's Ant without contact forces, synbench leaves them out.
    """

    ctrl_cost_weight = 0.5
    contact_cost_weight = 5e-4
    contact_force_range = (-1.0, 1.0)
    healthy_z_range = (0.26, 1.5)

    def __init__(self, render_mode: str | None = None, contact_forces: str = "mujoco") -> None:
        """Build the model.

        Args:
            render_mode: ``None`` or ``"rgb_array"`` (tracking camera).
            contact_forces: see :class:`AntEnv`.
        """
        EzPickle.__init__(self, render_mode=render_mode, contact_forces=contact_forces)
        self.task, self.limbs = "run", "regular"
        super().__init__(ant_spec("run", "regular"), render_mode=render_mode, contact_forces=contact_forces)

    def _get_obs(self) -> np.ndarray:
        return np.concatenate((self._qpos[2:], self._qvel))

    def _reward(self, action: np.ndarray, x_velocity: float) -> tuple[float, dict[str, Any]]:
        forces = np.clip(self._contact_forces(), *self.contact_force_range)
        ctrl_cost = self.ctrl_cost_weight * float(np.dot(action, action))
        contact_cost = self.contact_cost_weight * float(np.sum(forces * forces))
        healthy = self.is_healthy()
        unhealthy = 0.0 if healthy else UNHEALTHY_PENALTY
        reward = float(x_velocity) - ctrl_cost - contact_cost + unhealthy
        return reward, {
            "reward_forward": float(x_velocity),
            "reward_ctrl": -ctrl_cost,
            "reward_contact": -contact_cost,
            "reward_unhealthy": unhealthy,
            "is_healthy": healthy,
        }


class AntSquatEnv(AntEnv, EzPickle):
    """Ant, task "squat" (the thesis's AntSquaT, ``limbs="regular"``, and AntSquaTRedundant, ``"redundant"``).

    Target: ``(x*, y*, z*)``; z* starts at the high value (1.2 m regular, 1.3 m redundant) and flips to
    0.3 m and back after every 75 steps (steps 0–74 score against the high target, 75–149 the low one,
    ...); x*, y* are set to the torso's x, y at reset and at every flip (the reference's "FWT"), so between
    flips the torso's horizontal drift counts in the distance.

    - reward: ``−w_d·‖torso − target‖ − 0.1·Σa² + w_c·count_nonzero(clip(cfrc_ext, −1, 1)) − w_h·h``, plus
      −5 on steps where the torso height is outside the healthy range (no healthy bonus, no termination).
      The contact term is a bonus, as in the reference. ``h = |Σ([0, 0, 1] − R[2, :])|`` with R the torso's
      rotation matrix: the HalfCheetah squat's orientation term (original-code.md §4.7), which the
      reference's Ant code computes identically (``geom_xmat[1][6:9]``, geom 1 being the torso sphere).
      Weights (``AntSquaT-Energy0-v0`` / ``AntSquaTRedundant-Energy0-v0``): regular w_d 5, w_c 0.005, w_h 1,
      healthy z [0.26, 2] m; redundant w_d 10, w_c 0.1, w_h 10, healthy z [0.2, 2] m.
    - observation (33,): ``qpos[2:]`` (13), ``qvel`` (14), ``R[2, :]`` (3), ``torso − target`` (3, m,
      against the target of the next step). The reference also put the clipped ``cfrc_ext`` (90 numbers,
      zeros under its MuJoCo 2.0) before the last block; synbench leaves them out, as for "run".
    - ``task_error`` (1,): torso z − target z (m) against the target that the step's reward used.
    """

    ctrl_cost_weight = 0.1
    contact_force_range = (-1.0, 1.0)
    flip_steps = SQUAT_FLIP_STEPS
    low_height = SQUAT_LOW
    WEIGHTS: Mapping[str, Mapping[str, Any]] = {
        "regular": {
            "distance": 5.0,
            "contact": 0.005,
            "horizontal": 1.0,
            "high": 1.2,
            "healthy_z_range": (0.26, 2.0),
        },
        "redundant": {
            "distance": 10.0,
            "contact": 0.1,
            "horizontal": 10.0,
            "high": 1.3,
            "healthy_z_range": (0.2, 2.0),
        },
    }
    """Per-limbs reward weights, high target height (m) and healthy torso heights (m), from §4.8."""

    def __init__(
        self, limbs: str = "regular", render_mode: str | None = None, contact_forces: str = "mujoco"
    ) -> None:
        """Build the model.

        Args:
            limbs: ``"regular"`` (AntSquaT) or ``"redundant"`` (AntSquaTRedundant).
            render_mode: ``None`` or ``"rgb_array"`` (tracking camera).
            contact_forces: see :class:`AntEnv`.

        Raises:
            InvalidParameterError: ``limbs`` is not one of :data:`LIMBS`.
        """
        EzPickle.__init__(self, limbs=limbs, render_mode=render_mode, contact_forces=contact_forces)
        spec = ant_spec("squat", limbs)
        self.task, self.limbs = "squat", limbs
        weights = self.WEIGHTS[limbs]
        self.distance_weight = float(weights["distance"])
        self.contact_weight = float(weights["contact"])
        self.horizontal_weight = float(weights["horizontal"])
        self.high_height = float(weights["high"])
        self.healthy_z_range = tuple(weights["healthy_z_range"])
        self._target = np.array([0.0, 0.0, self.high_height])
        self._steps = 0
        super().__init__(spec, render_mode=render_mode, contact_forces=contact_forces)
        self._mocap = int(self.model.body_mocapid[self.model.body(TARGET).id])

    @property
    def target(self) -> np.ndarray:
        """The target (m), shape (3,), that the next step's reward will use (a copy)."""
        return self._target.copy()

    @property
    def steps(self) -> int:
        """Env steps since the last reset."""
        return self._steps

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Step as :meth:`MujocoRobotEnv.step`, then move the target after every ``flip_steps`` steps.

        The reward and ``task_error`` use the target from before the flip, the observation the one after
        (as the reference). ``info["target"]`` is the target the reward used (m, (3,)).
        """
        # The base step scores against self._target, which moves only after it has returned.
        observation, reward, terminated, truncated, info = super().step(action)
        info["target"] = self._target.copy()
        self._steps += 1
        if self._steps % self.flip_steps == 0:
            self._target[2] = self.high_height if self._target[2] <= self.low_height else self.low_height
            self._target[0:2] = self._qpos[0:2]
            self.data.mocap_pos[self._mocap] = self._target
            observation = self._get_obs()
        return observation, reward, terminated, truncated, info

    def _reset_state(self) -> None:
        super()._reset_state()
        self._steps = 0
        self._target[:] = (self._qpos[0], self._qpos[1], self.high_height)
        self.data.mocap_pos[self._mocap] = self._target

    def _get_obs(self) -> np.ndarray:
        return np.concatenate(
            (self._qpos[2:], self._qvel, self.torso_z_axis_row(), self._qpos[0:3] - self._target)
        )

    def horizontal_penalty(self) -> float:
        """``|Σ([0, 0, 1] − R[2, :])|``: 0 for an upright torso (see the class docstring)."""
        return abs(float(np.sum(np.array((0.0, 0.0, 1.0)) - self.torso_z_axis_row())))

    def _reward(self, action: np.ndarray, x_velocity: float) -> tuple[float, dict[str, Any]]:
        forces = np.clip(self._contact_forces(), *self.contact_force_range)
        distance = float(np.linalg.norm(self._qpos[0:3] - self._target))
        ctrl_cost = self.ctrl_cost_weight * float(np.dot(action, action))
        contact_bonus = self.contact_weight * float(np.count_nonzero(forces))
        horizontal = self.horizontal_weight * self.horizontal_penalty()
        healthy = self.is_healthy()
        unhealthy = 0.0 if healthy else UNHEALTHY_PENALTY
        reward = -self.distance_weight * distance - ctrl_cost + contact_bonus - horizontal + unhealthy
        return reward, {
            "reward_distance": -self.distance_weight * distance,
            "reward_ctrl": -ctrl_cost,
            "reward_contact": contact_bonus,
            "reward_horizontal": -horizontal,
            "reward_unhealthy": unhealthy,
            "is_healthy": healthy,
        }

    def _extra_signals(self, signals: dict[str, Any]) -> None:
        super()._extra_signals(signals)
        signals["task_error"] = np.array((self._qpos[2] - self._target[2],))


class AntAgent(MujocoAgent):
    """The agent ``ant``: the thesis's Ant running (AntRun) or squatting (AntSquaT, AntSquaTRedundant).

    Parameters:
        task: ``"run"`` (default) or ``"squat"``.
        contact_forces: ``"mujoco"`` (default) or ``"zero"``: the thesis's runs used MuJoCo 2.0, whose
            ``cfrc_ext`` was all zeros, so their contact cost (run) and contact bonus (squat) were 0;
            ``"zero"`` reproduces that.
        limbs: ``"regular"`` (default) or ``"redundant"`` (squat only). Valid (task, limbs):
            (run, regular), (squat, regular), (squat, redundant); others are refused, naming these.

    Actuators (action order, 8, ctrl in [-1, 1]): hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3, hip_4,
    ankle_4 (hips 80 N·m, ankles 100 N·m per unit ctrl). ``dt`` = 0.05 s.

    Tasks, performance and synergy window (original-code.md §1.3, §4.8):

    - run: reward ``v_x − 0.5Σa² − 5e-4Σclip(cfrc_ext)²`` (−5 when unhealthy); performance
      ``"distance"`` (m travelled along x, higher is better); window ``distance``: from step 300 until
      50 m are covered (the reference's D = 1000 Σv units × dt 0.05).
    - squat: torso height target 1.2 m (1.3 m redundant) ↔ 0.3 m every 75 steps; performance
      ``"height_rms"`` (RMS of torso z − target z, m, lower is better; signal ``task_error`` (1,)); window
      ``fixed`` [250, 800).

    Signals: the base env's, plus ``contacts`` (4,) per foot and, for squat, ``task_error`` (1,).
    """

    name = "ant"
    description = (
        "Ant (8 motors), task run (v_x − 0.5·Σa² − contact cost) or squat (torso height 1.2/1.3 ↔ 0.3 m "
        "every 75 steps); limbs redundant (squat only) turns the hips to the ankles' axes"
    )
    gymnasium_id = GYMNASIUM_ID
    max_episode_steps = MAX_EPISODE_STEPS
    parameter_specs = (
        parameter(
            name="task",
            default="run",
            kind="str",
            description="run forward, or squat to a target height",
            choices=TASKS,
        ),
        parameter(
            name="limbs",
            default="regular",
            kind="str",
            description="regular (hips about z) or redundant (hips about the ankles' axes; squat only)",
            choices=LIMBS,
        ),
        parameter(
            name="contact_forces",
            default="mujoco",
            kind="str",
            description="contact terms of the reward from MuJoCo's cfrc_ext, or zero as under the thesis's "
            "MuJoCo 2.0",
            choices=("mujoco", "zero"),
        ),
    )

    def resolve(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """Validate each parameter, then the (task, limbs) combination.

        Raises:
            synbench.InvalidParameterError: an unknown key, an invalid value, or an invalid combination; the
                message lists what is valid.
        """
        resolved = super().resolve(params)
        check_combination(resolved["task"], resolved["limbs"], f"agent '{self.name}'")
        return resolved

    def _info(self, params: dict[str, Any]) -> AgentInfo:
        if params["task"] == "run":
            performance = "distance"
            window = WindowSpec(kind="distance", start=300, distance=50.0)
        else:
            performance = "height_rms"
            window = WindowSpec(kind="fixed", start=250, length=550)
        return AgentInfo(
            name=self.name,
            params=params,
            actuator_names=ACTUATOR_NAMES,
            joint_names=JOINT_NAMES,
            dt=DT,
            performance=performance,
            window=window,
            tracked_site=None,
            gymnasium_id=self.gymnasium_id,
        )

    def _build_env(self, params: dict[str, Any], render_mode: str | None) -> AntEnv:
        if params["task"] == "run":
            return AntRunEnv(render_mode=render_mode, contact_forces=params["contact_forces"])
        return AntSquatEnv(
            limbs=params["limbs"], render_mode=render_mode, contact_forces=params["contact_forces"]
        )


ANT = AntAgent()
"""The registered ``ant`` agent."""


def make_gymnasium_env(render_mode: str | None = None, **params: Any) -> AntEnv:
    """Gymnasium entry point of ``synbench/Ant-v0``: validate ``params``, build the bare env.

    Raises:
        synbench.InvalidParameterError: an unknown parameter, invalid value or invalid (task, limbs).
    """
    return ANT.build_env(params, render_mode=render_mode)
