"""Arm2D (thesis ch. 3, ICRA Paper 2; the thesis's public code): the agent ``arm2d``, line tracking.

Also home of :class:`TrackingArmEnv`, the base of both arm envs (``arm2d`` and ``arm3d``): a fingertip that
tracks a target moving once per env step, with the reward computed **before** the simulation, as the
reference code did.

The model (assets/arm2d.xml) is the thesis's vertical arm: it hangs from a shoulder pivot at
(0, 0.01, −0.005) in the x–z plane, gravity along −z, every hinge about y; timestep 0.01 s, RK4,
``frame_skip`` 2, so dt = 0.02 s. ``dof`` splits the upper arm (0.11 m, 2 kg) and the forearm (0.10 m,
1 kg) into equal links, keeping the total length and mass (reference table, §4.5):

====  =====================================  ===============  ==================
dof   upper-arm links ("shoulder" type)      forearm links    fingertip offset
====  =====================================  ===============  ==================
2     1 × 0.11 m, 2 kg                       1 × 0.10, 1      0.11 m
4     2 × 0.055 m, 1 kg                      2 × 0.05, 0.5    0.05 m
6     2 × 0.055 m, 1 kg                      4 × 0.025, 0.25  0.025 m
8     4 × 0.0275 m, 0.5 kg                   4 × 0.025, 0.25  0.025 m
====  =====================================  ===============  ==================

The fingertip offset is the distance from the last joint to the fingertip (a 0.33 kg sphere): the 2-DOF
arm's fingertip sits 1 cm past its forearm, the split arms' at the end of their last link, so the
shoulder-to-fingertip length is 0.22 m (2-DOF) or 0.21 m (4-8 DOF), as in the reference. Shoulder-type
joints: damping 1, range [−2, 0.5] rad, gear 30; elbow-type: damping 0, range [−2, 0] rad, gear 25;
armature 1; ctrl range [−1, 1].

Task "line" (reference ``VA``, ``VA4dof``, ``VA6dof``, ``VA8dof``, task ``Energy0-v0``):

- target: t += 0.02 s each step, target = (0.15, 0.01, −0.10) + [0.15·sin(1.5t)·sin 25°, 0,
  0.15·sin(1.5t)·cos 25° + 0.01]: a segment tilted 25° from vertical, centred at (0.15, 0.01, −0.09), with
  endpoints ≈ (0.213, 0.01, 0.046) and (0.087, 0.01, −0.226), ω = 1.5 rad/s (period 4.19 s). Right after a
  reset the target is the base point (0.15, 0.01, −0.10) itself, as in the reference;
- reward, computed before the simulation (the fingertip before the step against the target the previous
  step set): ``5·(−‖fingertip − target‖) − 0.05·Σ a²`` (a: the action as given);
- observation, shape (3J + 2,): cos q (J), sin q (J), q̇ (J, rad/s), (fingertip − target) along x and z (m);
- action: shape (J,), in [−1, 1], order ``shoulder, shoulder2, …, elbow, elbow2, …`` (upper arm from the
  shoulder outwards, then the forearm);
- reset: q = U(±0.1) rad, q̇ = U(±0.005) rad/s; never terminates; ``gymnasium.make`` truncates at 1000
  steps (20 s).

Performance: ``tracking_rms``, the RMS of ‖task_error‖ over a rollout (m, lower is better), where the
``task_error`` signal (3,) is fingertip − target after each step (m). Synergy window: fixed, steps
[300, 700). Capabilities (:mod:`synbench.capabilities`): the fingertip site and its target as
:class:`synbench.TrackedPoint` with task axes x and z (the arm's plane), its
:class:`synbench.TaskJacobian` (2, J) from ``mj_jacSite``, :class:`synbench.ActuatedJoints` and
:class:`synbench.MujocoModel`; synbench records ``tracked_point``, ``target`` (3,) and ``task_jacobian``
(2, J) after every step from them.

One deliberate difference from the reference: here the fingertip position is recomputed at the state
after every step (:attr:`TrackingArmEnv.refresh_kinematics`), so the observation, the reward, the
``task_error`` signal and Jacobians all describe the arm's current state. The reference read the body
position that MuJoCo's ``mj_step`` leaves behind, which lags the state (for RK4, an intermediate stage of the
last substep); the physics itself is the same.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import EzPickle

from synbench import AgentInfo, TaskJacobian, TrackedPoint, WindowSpec, parameter
from synbench_mujoco.agent import MujocoAgent
from synbench_mujoco.env import MujocoRobotEnv
from synbench_mujoco.model import load_spec

__all__ = [
    "ARM2D",
    "DOF_CHOICES",
    "GYMNASIUM_ID",
    "LINKS",
    "Arm2DAgent",
    "Arm2DLineEnv",
    "TrackingArmEnv",
    "arm2d_joint_names",
    "arm2d_spec",
    "make_gymnasium_env",
]

ASSET = "arm2d.xml"
GYMNASIUM_ID = "synbench/Arm2D-v0"
MAX_EPISODE_STEPS = 1000
FRAME_SKIP = 2
DT = 0.02  # s per env step: timestep 0.01 × FRAME_SKIP (checked against the model in the tests)
DOF_CHOICES = (2, 4, 6, 8)
LINKS: dict[int, tuple[int, int]] = {2: (1, 1), 4: (2, 2), 6: (2, 4), 8: (4, 4)}
"""dof → (number of upper-arm links, number of forearm links), as in the thesis's public code."""
WINDOW = WindowSpec(kind="fixed", start=300, length=400)
TRACKED_SITE = "fingertip"
RESET_QPOS_NOISE = 0.1  # rad: half-width of the uniform joint-angle noise at reset (both arms)
RESET_QVEL_NOISE = 0.005  # rad/s: half-width of the uniform joint-velocity noise at reset

LINE_BASE = (0.15, 0.01, -0.10)  # m: the target's base position (the reference's target site)
LINE_AMPLITUDE = 0.15  # m
LINE_OMEGA = 1.5  # rad/s
LINE_TILT = math.radians(25.0)  # from vertical
LINE_Z_OFFSET = 0.01  # m


def _link_names(kind: str, count: int) -> tuple[str, ...]:
    return tuple(kind if i == 0 else f"{kind}{i + 1}" for i in range(count))


def arm2d_joint_names(dof: int) -> tuple[str, ...]:
    """Joint (and actuator) names of the ``dof`` variant, in action order.

    Raises:
        KeyError: ``dof`` is not one of :data:`DOF_CHOICES`.
    """
    n_upper, n_fore = LINKS[dof]
    return _link_names("shoulder", n_upper) + _link_names("elbow", n_fore)


def arm2d_spec(dof: int = 2) -> mujoco.MjSpec:
    """Return the Arm2D spec with ``dof`` joints, derived from the 2-DOF base model.

    The base's arm (upper arm, forearm, fingertip) is replaced by a chain built from :data:`LINKS`: the upper
    arm's length and mass (read from the base's ``shoulder`` geom) are split equally over its links, the
    forearm's (``elbow`` geom) over its links; the links of each kind take that kind's joint and motor
    defaults (damping, range, gear). The fingertip keeps its geom and site; it sits where the base puts it
    if the forearm is one link, else at the end of the last link. ``dof = 2`` rebuilds the base model.

    Raises:
        KeyError: ``dof`` is not one of :data:`DOF_CHOICES`.
    """
    n_upper, n_fore = LINKS[dof]
    spec = load_spec(ASSET)
    pivot = spec.body("shoulder").pos.copy()
    tip_offset = float(-spec.body("fingertip").pos[2])
    tip_geom, tip_site = spec.geom("fingertip"), spec.site("fingertip")
    tip = {"type": tip_geom.type, "size": tip_geom.size.copy(), "mass": tip_geom.mass,
           "rgba": tip_geom.rgba.copy()}  # fmt: skip
    site = {"size": tip_site.size.copy(), "rgba": tip_site.rgba.copy()}
    segments = []  # (kind, name, length m, mass kg)
    for kind, count in (("shoulder", n_upper), ("elbow", n_fore)):
        geom = spec.geom(kind)
        length, mass = float(-geom.fromto[5]), float(geom.mass)
        segments += [(kind, name, length / count, mass / count) for name in _link_names(kind, count)]
    if n_fore > 1:
        tip_offset = segments[-1][2]
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    spec.delete(spec.body("shoulder"))  # the whole arm: bodies, joints, geoms, the fingertip site

    parent, pos = spec.worldbody, pivot
    for kind, name, length, mass in segments:
        default = spec.find_default(kind)
        body = parent.add_body(name=name, pos=pos)
        body.add_joint(default, name=name)
        body.add_geom(default, name=name, fromto=[0.0, 0.0, 0.0, 0.0, 0.0, -length], mass=mass)
        spec.add_actuator(default, name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        parent, pos = body, [0.0, 0.0, -length]
    body = parent.add_body(name="fingertip", pos=[0.0, 0.0, -tip_offset])
    body.add_geom(name="fingertip", **tip)
    body.add_site(name="fingertip", **site)
    return spec


class TrackingArmEnv(MujocoRobotEnv):
    """Base of the arm envs: the ``fingertip`` site tracks a target that moves once per env step.

    Per step, before the simulation (:meth:`_before_substeps`): the reward is computed from the fingertip
    before the step and the current :attr:`target`, ``distance_reward_weight · (−‖fingertip − target‖) −
    ctrl cost``; then the target clock advances by dt and the target moves to :meth:`target_at` of the new
    time (the mocap body ``target`` follows it, for rendering). After the step the kinematics are refreshed
    (:attr:`refresh_kinematics`), and the ``task_error`` signal (3,) is fingertip − target (m): the next
    step's reward uses exactly that vector. The env offers the fingertip and target as a
    :class:`synbench.TrackedPoint` (with :attr:`task_axes`) and their :class:`synbench.TaskJacobian`
    (:meth:`task_jacobian`), from which synbench records ``tracked_point``, ``target`` and
    ``task_jacobian``.

    Reset (as the thesis's public code resets its arms): the clock to 0 and the target to
    :meth:`_initial_target`; ``qpos = init_qpos + U(±0.1)``, ``qvel = U(±0.005)``, drawn in that order.

    Subclasses provide :meth:`target_at`, :meth:`_ctrl_cost` and :meth:`_get_obs`, and may override
    :meth:`_initial_target`.

    Attributes:
        target: the target's world position (3,), m: the one the next reward (and ``task_error``) uses.
        time: the target clock, s (0 at reset, + dt per step).
    """

    refresh_kinematics = True
    distance_reward_weight = 5.0
    task_axes: tuple[int, ...] = (0, 1, 2)
    """The world coordinates the task controls (its :class:`synbench.TrackedPoint`'s ``task_axes``)."""

    def __init__(self, spec: mujoco.MjSpec, *, frame_skip: int, render_mode: str | None, camera: str) -> None:
        """Compile ``spec`` (which needs a site ``fingertip`` and a mocap body ``target``).

        Args:
            spec: the arm's spec.
            frame_skip: physics substeps per env step.
            render_mode: ``None`` or ``"rgb_array"``.
            camera: camera name for rendering.
        """
        self._time = 0.0
        self._target = np.asarray(self._initial_target(), dtype=np.float64).copy()
        super().__init__(
            spec,
            frame_skip=frame_skip,
            forward_joint=None,
            reset_noise_scale=0.1,
            tracked_site=TRACKED_SITE,
            render_mode=render_mode,
            camera=camera,
        )
        self._tip = self.data.site_xpos[self.tracked_site_id]  # a view: follows the data
        self._mocap_pos = self.data.mocap_pos[self.model.body_mocapid[self.model.body("target").id]]
        self._mocap_pos[:] = self._target
        self._pending: tuple[float, dict[str, Any]] = (0.0, {})
        self._site_jacobian = np.zeros((3, self.model.nv))
        self._capabilities += (
            TrackedPoint(
                position=lambda: self._tip.copy(),
                target=lambda: self._target.copy(),
                task_axes=self.task_axes,
                name=TRACKED_SITE,
            ),
            TaskJacobian(jacobian=self.task_jacobian),
        )

    def task_jacobian(self) -> np.ndarray:
        """∂ fingertip[task_axes] / ∂ (actuated joint angles) at the current state, (E, J), m/rad.

        MuJoCo's ``mj_jacSite`` of the fingertip site, the rows of :attr:`task_axes` and the columns of the
        actuated joints' dofs (the kinematics are those of the current state: see
        :attr:`refresh_kinematics`).
        """
        mujoco.mj_jacSite(self.model, self.data, self._site_jacobian, None, self.tracked_site_id)
        return self._site_jacobian[np.ix_(self.task_axes, self.actuated_dof_index)]

    @property
    def target(self) -> np.ndarray:
        """The target's world position (3,), m, that the next reward uses (a copy)."""
        return self._target.copy()

    @property
    def time(self) -> float:
        """The target clock, s: 0 at reset, + dt per step."""
        return self._time

    @abstractmethod
    def target_at(self, time: float) -> np.ndarray:
        """The target's world position (3,), m, at ``time`` s after reset (for time > 0)."""
        ...

    def _initial_target(self) -> np.ndarray:
        """The target right after a reset, (3,) m; :meth:`target_at` of 0 unless a subclass says otherwise."""
        return self.target_at(0.0)

    @abstractmethod
    def _ctrl_cost(self, action: np.ndarray) -> float:
        """The control cost of ``action`` (positive; subtracted from the reward)."""
        ...

    # MujocoRobotEnv hooks -------------------------------------------------------------------------
    def _before_substeps(self, action: np.ndarray) -> None:
        error = self._tip - self._target
        reward_dist = -self.distance_reward_weight * math.sqrt(error.dot(error))
        ctrl_cost = self._ctrl_cost(action)
        self._pending = (reward_dist - ctrl_cost, {"reward_dist": reward_dist, "reward_ctrl": -ctrl_cost})
        self._time += self._dt
        self._target = self.target_at(self._time)
        self._mocap_pos[:] = self._target

    def _reward(self, action: np.ndarray, x_velocity: float) -> tuple[float, dict[str, Any]]:
        reward, terms = self._pending
        return reward, dict(terms)

    def _extra_signals(self, signals: dict[str, Any]) -> None:
        signals["task_error"] = self._tip - self._target  # tracked_point, target: from the capability

    def _reset_state(self) -> None:
        self._time = 0.0
        self._target = np.asarray(self._initial_target(), dtype=np.float64).copy()
        self._mocap_pos[:] = self._target
        random, spread = self.np_random, self._start_spread
        q, v = RESET_QPOS_NOISE * spread, RESET_QVEL_NOISE * spread
        self._qpos[:] = self.init_qpos + random.uniform(low=-q, high=q, size=self.model.nq)
        self._qvel[:] = self.init_qvel + random.uniform(low=-v, high=v, size=self.model.nv)

    def _start_spread_words(self) -> str:
        return f"q U(±{RESET_QPOS_NOISE:g}) rad and q̇ U(±{RESET_QVEL_NOISE:g}) rad/s about the initial pose"

    def _fingertip_error(self) -> np.ndarray:
        return self.data.site_xpos[self.tracked_site_id] - self._target


class Arm2DLineEnv(TrackingArmEnv, EzPickle):
    """Arm2D, task "line" (see the module docstring): observation (3J + 2,), action (J,) in [−1, 1].

    Build it through ``gymnasium.make("synbench/Arm2D-v0", dof=...)`` or :data:`ARM2D`; the constructor
    itself accepts only the ``dof`` values of :data:`LINKS`.
    """

    ctrl_cost_weight = 0.05
    task_axes = (0, 2)  # the arm moves in the x–z plane: the task variable is the fingertip's x and z

    def __init__(self, dof: int = 2, render_mode: str | None = None) -> None:
        """Build the model.

        Args:
            dof: number of joints, one of 2, 4, 6, 8.
            render_mode: ``None`` or ``"rgb_array"`` (side camera).
        """
        EzPickle.__init__(self, dof=dof, render_mode=render_mode)
        self.dof = int(dof)
        self._line_direction = np.array([math.sin(LINE_TILT), 0.0, math.cos(LINE_TILT)])
        super().__init__(arm2d_spec(self.dof), frame_skip=FRAME_SKIP, render_mode=render_mode, camera="side")

    def target_at(self, time: float) -> np.ndarray:
        """``(0.15, 0.01, −0.10) + [0.15·sin(1.5t)·sin 25°, 0, 0.15·sin(1.5t)·cos 25° + 0.01]`` (m)."""
        swing = LINE_AMPLITUDE * math.sin(LINE_OMEGA * time)
        return np.array(
            [
                LINE_BASE[0] + swing * self._line_direction[0],
                LINE_BASE[1],
                LINE_BASE[2] + (swing * self._line_direction[2] + LINE_Z_OFFSET),
            ]
        )

    def _initial_target(self) -> np.ndarray:
        return np.array(LINE_BASE)  # the reference starts at the base point, not at target_at(0)

    def _ctrl_cost(self, action: np.ndarray) -> float:
        return self.ctrl_cost_weight * float(action.dot(action))

    def _get_obs(self) -> np.ndarray:
        qpos = self._qpos
        error = self._fingertip_error()
        return np.concatenate((np.cos(qpos), np.sin(qpos), self._qvel, error[::2]))


class Arm2DAgent(MujocoAgent):
    """The agent ``arm2d``: the thesis's planar arm with 2, 4, 6 or 8 equidistant joints, tracking a line.

    Parameters:
        dof (int, one of 2, 4, 6, 8; default 2): number of joints; the total length (0.21-0.22 m) and mass
            (3.33 kg with the fingertip) are the same for all.

    Actuators, in action order: ``shoulder, shoulder2, …`` (the upper arm's links, gear 30 N·m) then
    ``elbow, elbow2, …`` (the forearm's, gear 25 N·m); each motor has its joint's name. dt = 0.02 s.
    Task: follow a target along a 25°-tilted segment at ω = 1.5 rad/s (module docstring). Performance:
    ``tracking_rms`` (m, lower is better). Window: fixed, steps [300, 700). Tracked site: ``fingertip``.
    """

    name = "arm2d"
    description = "Arm2D (2/4/6/8 equidistant joints, same length and mass), task: track a target on a line"
    gymnasium_id = GYMNASIUM_ID
    max_episode_steps = MAX_EPISODE_STEPS
    parameter_specs = (
        parameter(
            name="dof",
            default=2,
            kind="int",
            description="number of joints (equidistant; the same total length and mass)",
            choices=DOF_CHOICES,
        ),
    )

    def _info(self, params: dict[str, Any]) -> AgentInfo:
        names = arm2d_joint_names(params["dof"])
        return AgentInfo(
            name=self.name,
            params=params,
            actuator_names=names,
            joint_names=names,
            dt=DT,
            performance="tracking_rms",
            window=WINDOW,
            tracked_site=TRACKED_SITE,
            gymnasium_id=self.gymnasium_id,
            joint_pairs={"joint_correlation": ("shoulder", "elbow")},  # shoulder and elbow flexion
        )

    def _build_env(self, params: dict[str, Any], render_mode: str | None) -> Arm2DLineEnv:
        return Arm2DLineEnv(dof=params["dof"], render_mode=render_mode)


ARM2D = Arm2DAgent()
"""The registered ``arm2d`` agent."""


def make_gymnasium_env(render_mode: str | None = None, **params: Any) -> Arm2DLineEnv:
    """Gymnasium entry point of ``synbench/Arm2D-v0``: validate ``params``, build the bare env.

    Raises:
        synbench.InvalidParameterError: an unknown parameter or invalid value, naming what is valid.
    """
    return ARM2D.build_env(params, render_mode=render_mode)
