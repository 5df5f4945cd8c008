"""Arm3D (thesis ch. 2.3 and 3; the thesis's public code): the agent ``arm3d``, target tracking.

The model (assets/arm3d.xml) is the thesis's 7-DOF human-like arm: shoulder at (−0.15, 0, 0.6), upper arm
0.345 m (1.978 kg) hanging down, forearm 0.225 m (1.183 kg) and palm 0.09 m (0.445 kg) pointing along +x at
zero angles; the fingertip is 0.34 m from the elbow. Timestep 0.01 s (Euler), ``frame_skip`` 2, dt =
0.02 s; gravity −9.8 m/s² along z; armature 0.1; damping 5 on the shoulder and elbow joints, 1 on the
wrist. Joint axes and ranges are in the XML header.

Parameters (all derived in code from the 7-DOF base with :class:`mujoco.MjSpec`, :func:`arm3d_spec`):

- ``dof`` (3..7, default 7): the reference's joint subsets; the other joints are deleted (made rigid):

  ====  ====================================================================================
  dof   joints, in action order
  ====  ====================================================================================
  3     s_flexion, s_rotation, e_flexion
  4     s_abduction, s_flexion, s_rotation, e_flexion
  5     s_abduction, s_flexion, s_rotation, e_flexion, w_flexion
  6     s_abduction, s_flexion, s_rotation, e_flexion, w_abduction, w_flexion
  7     s_abduction, s_flexion, s_rotation, e_flexion, e_pronation, w_abduction, w_flexion
  ====  ====================================================================================

- ``torque_scale`` (one of 1, 0.5, 0.25; default 1): every motor's gear is 100 × torque_scale N·m per
  unit ctrl (the reference's default, ``LessTorque`` and ``MinTorque`` arms: T, 0.5T, 0.25T in thesis
  Fig. 3.11-3.12);
- ``mass_scale`` (> 0, default 1): multiplies the masses and inertias of the upper arm, forearm and palm
  (1.978, 1.183, 0.445 kg); the fingers keep theirs (the reference's ``MoreWeight`` arms scale the same
  three masses);
- ``task`` (default ``"circle"``):

  - ``"circle"`` (thesis eq. 2.3.3, the task of thesis ch. 3): a horizontal circle of radius 0.18 m at
    f = 0.5 Hz (period 2 s): target = c + [−0.18·sin(2πft), −0.18·cos(2πft), 0], centred where the
    reference ellipse is centred, c = (0.30, 0.01, 0.40) m by default (see ``reach``);
  - ``"ellipse"`` (the reference code, which disagrees with the thesis text): target = (0.25, 0.01, 0.30)
    + [pcx − 0.22·sin(2π·0.4·t), pcy − 0.18·cos(2π·0.4·t), 0.1]: a horizontal ellipse with semi-axes
    0.22 m (x) and 0.18 m (y) at 0.4 Hz (period 2.5 s), centred at (0.25 + pcx, 0.01 + pcy, 0.40) with
    pcy = 0 and pcx = 0.05 m by default (see ``reach``). Right after a reset the target is the base point
    (0.25, 0.01, 0.30), as in the reference;
  - ``"line"`` (thesis eq. 2.3.2, the 3-DOF planar tracking of thesis ch. 2.3): target = (p1 − p2)·
    sin(2πft)/2 + (p1 + p2)/2 with f = 0.5 Hz, back and forth along a straight segment in the sagittal
    (x–z) plane. The thesis says only that p1 and p2 were "fixed manually"; here p1 = (0.40, 0.01, 0.55)
    and p2 = (0.20, 0.01, 0.25) m: 0.36 m long (the circle's diameter), centred on the circle's centre,
    well inside the 3-DOF arm's reach. Valid only with ``dof = 3`` (and ``reach = 1``);
- ``reach`` (one of 0.2, 1, 2; default 1; circle and ellipse only): the thesis's circle centres C1, C2,
  C3 "at 0.2D, D and 2D" (Fig. 3.8). D is the reference code's ``pcx``: the offset **along +x** of the
  centre from the point A = (0.25, 0.01, 0.40) (the reference's target-site base lifted by its 0.1 m),
  D = 0.05 m. So the centre is A + (reach·0.05, 0, 0): x = 0.26, 0.30 and 0.35 m for reach 0.2, 1, 2,
  exactly the reference's kinematic-feasibility variants ``pcx`` = 0.01 (v1), 0.05 (v0) and 0.1 (v2). At
  reach 2 the far side of the circle (0.53 m in x, 0.71 m from the shoulder) is just beyond the arm's
  0.70 m reach, the thesis's "can barely draw a circle".

Task (reference ``RealArm{3..7}dof``, task ``Energy0-v0``):

- reward, computed before the simulation (the fingertip before the step against the target the previous
  step set): ``5·(−‖fingertip − target‖) − 1·Σ a_s²`` over the shoulder actuators (names ``s_*``: a[0:3],
  or a[0:2] for 3-DOF); the elbow and wrist are not penalised;
- observation, shape (3J + 3,): cos q (J), sin q (J), q̇ (J, rad/s), fingertip − target (3, m);
- action: shape (J,), in [−1, 1], order as the table above;
- reset: q = q0 + U(±0.1) rad with q0 = 0 except e_flexion = −3.142/2 (the forearm hanging down; this is
  just below e_flexion's lower limit −1.5, as in the reference), q̇ = U(±0.005) rad/s; never terminates;
  ``gymnasium.make`` truncates at 1000 steps (20 s).

Performance: ``tracking_rms``, the RMS of ‖task_error‖ over a rollout (m, lower is better), where the
``task_error`` signal (3,) is fingertip − target after each step (m). Synergy window: fixed, steps
[300, 700). Capabilities: the fingertip as :class:`synbench.TrackedPoint` with task axes x, y and z (the
line task too: the arm can leave its plane), its :class:`synbench.TaskJacobian` (3, J),
:class:`synbench.ActuatedJoints` and :class:`synbench.MujocoModel` (see :mod:`synbench_mujoco.arm2d`). As
for Arm2D (see :mod:`synbench_mujoco.arm2d`), positions are recomputed at the state after every step,
where the reference read the lagging positions ``mj_step`` leaves behind.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import EzPickle

from synbench import AgentInfo, InvalidParameterError, WindowSpec, parameter
from synbench_mujoco.agent import MujocoAgent
from synbench_mujoco.arm2d import TrackingArmEnv
from synbench_mujoco.model import load_spec

__all__ = [
    "ALL_JOINTS",
    "ARM3D",
    "DOF_JOINTS",
    "GYMNASIUM_ID",
    "Arm3DAgent",
    "Arm3DEnv",
    "arm3d_spec",
    "make_gymnasium_env",
]

ASSET = "arm3d.xml"
GYMNASIUM_ID = "synbench/Arm3D-v0"
MAX_EPISODE_STEPS = 1000
FRAME_SKIP = 2
DT = 0.02  # s per env step: timestep 0.01 × FRAME_SKIP (checked against the model in the tests)
WINDOW = WindowSpec(kind="fixed", start=300, length=400)
TRACKED_SITE = "fingertip"

ALL_JOINTS = (
    "s_abduction",
    "s_flexion",
    "s_rotation",
    "e_flexion",
    "e_pronation",
    "w_abduction",
    "w_flexion",
)
DOF_JOINTS: dict[int, tuple[str, ...]] = {
    3: ("s_flexion", "s_rotation", "e_flexion"),
    4: ("s_abduction", "s_flexion", "s_rotation", "e_flexion"),
    5: ("s_abduction", "s_flexion", "s_rotation", "e_flexion", "w_flexion"),
    6: ("s_abduction", "s_flexion", "s_rotation", "e_flexion", "w_abduction", "w_flexion"),
    7: ALL_JOINTS,
}
"""dof → the actuated joints (and their motors), in action order (as the thesis's public code orders them)."""
SCALED_BODIES = ("upperarm", "forearm", "palm")
BASE_GEAR = 100.0  # N·m per unit ctrl
TASKS = ("circle", "ellipse", "line")
TORQUE_SCALES = (1.0, 0.5, 0.25)
REACHES = (0.2, 1.0, 2.0)

ELBOW_START = -3.142 / 2  # rad: e_flexion at reset, as the reference
SHOULDER_COST_WEIGHT = 1.0
CENTRE_ANCHOR = (0.25, 0.01, 0.40)  # m: A, the reference's target-site base (0.25, 0.01, 0.30) + 0.1 m in z
REACH_DISTANCE = 0.05  # m: D, the reference's default pcx (centre offset from A along +x)
ELLIPSE_BASE = (0.25, 0.01, 0.30)  # m: the reference's target-site base
ELLIPSE_AXES = (0.22, 0.18)  # m: semi-axes along x and y
ELLIPSE_FREQUENCY = 0.4  # Hz
ELLIPSE_LIFT = 0.1  # m
CIRCLE_RADIUS = 0.18  # m
CIRCLE_FREQUENCY = 0.5  # Hz
LINE_P1 = (0.40, 0.01, 0.55)  # m
LINE_P2 = (0.20, 0.01, 0.25)  # m
LINE_FREQUENCY = 0.5  # Hz


def arm3d_spec(dof: int = 7, torque_scale: float = 1.0, mass_scale: float = 1.0) -> mujoco.MjSpec:
    """Return the Arm3D spec for ``dof`` joints, gears ``100 · torque_scale`` and scaled link masses.

    The joints not in :data:`DOF_JOINTS` ``[dof]`` are deleted with their motors (their links become
    rigid); every remaining motor's gear is set to ``100 · torque_scale``; the mass and inertia of the
    upper arm, forearm and palm bodies are multiplied by ``mass_scale``.

    Raises:
        KeyError: ``dof`` is not 3..7.
        ValueError: ``torque_scale`` or ``mass_scale`` is not a finite number > 0.
    """
    keep = DOF_JOINTS[dof]
    for name, value in (("torque_scale", torque_scale), ("mass_scale", mass_scale)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"arm3d_spec: {name} must be a finite number > 0, got {value!r}")
    spec = load_spec(ASSET)  # inertials explicit, so scaling body masses scales the compiled model
    for name in ALL_JOINTS:
        if name not in keep:
            spec.delete(spec.actuator(name))
            spec.delete(spec.joint(name))
    for actuator in spec.actuators:
        actuator.gear[0] = BASE_GEAR * torque_scale
    for name in SCALED_BODIES:
        body = spec.body(name)
        body.mass = body.mass * mass_scale
        body.inertia = body.inertia * mass_scale
    return spec


class Arm3DEnv(TrackingArmEnv, EzPickle):
    """Arm3D tracking a circle, an ellipse or a line (see the module docstring).

    Observation (3J + 3,), action (J,) in [−1, 1]. Build it through ``gymnasium.make("synbench/Arm3D-v0",
    ...)`` or :data:`ARM3D`, which validate the parameters; the constructor itself does not check the
    combinations (e.g. ``task="line"`` with ``dof=7``).

    Attributes:
        centre: the centre of the task's circle, ellipse or line, (3,) m.
    """

    def __init__(
        self,
        dof: int = 7,
        task: str = "circle",
        torque_scale: float = 1.0,
        mass_scale: float = 1.0,
        reach: float = 1.0,
        render_mode: str | None = None,
    ) -> None:
        """Build the model.

        Args:
            dof: number of joints, 3..7 (the subsets of :data:`DOF_JOINTS`).
            task: ``"circle"``, ``"ellipse"`` or ``"line"``.
            torque_scale: gears are ``100 · torque_scale`` N·m per unit ctrl.
            mass_scale: factor on the upper arm, forearm and palm masses and inertias.
            reach: circle/ellipse centre offset from A = (0.25, 0.01, 0.40) along +x, in units of
                D = 0.05 m.
            render_mode: ``None`` or ``"rgb_array"`` (side camera).

        Raises:
            ValueError: an unknown ``task``.
        """
        EzPickle.__init__(
            self,
            dof=dof,
            task=task,
            torque_scale=torque_scale,
            mass_scale=mass_scale,
            reach=reach,
            render_mode=render_mode,
        )
        if task not in TASKS:
            raise ValueError(f"Arm3DEnv: task must be one of {', '.join(TASKS)}; got {task!r}")
        self.dof, self.task = int(dof), task
        self.torque_scale, self.mass_scale, self.reach = float(torque_scale), float(mass_scale), float(reach)
        anchor = np.array(CENTRE_ANCHOR)
        self.centre = anchor + np.array([self.reach * REACH_DISTANCE, 0.0, 0.0])
        if task == "line":
            self.centre = (np.array(LINE_P1) + np.array(LINE_P2)) / 2
        self._pcx = self.reach * REACH_DISTANCE
        super().__init__(
            arm3d_spec(self.dof, self.torque_scale, self.mass_scale),
            frame_skip=FRAME_SKIP,
            render_mode=render_mode,
            camera="side",
        )
        self.init_qpos[self.model.joint("e_flexion").qposadr[0]] = ELBOW_START
        shoulder = [i for i, name in enumerate(self.actuator_names) if name.startswith("s_")]
        self._shoulder = np.array(shoulder, dtype=np.intp)

    def target_at(self, time: float) -> np.ndarray:
        """The target (3,), m, at ``time`` s after reset: the task's trajectory (module docstring)."""
        if self.task == "circle":
            phase = 2.0 * math.pi * CIRCLE_FREQUENCY * time
            return self.centre + CIRCLE_RADIUS * np.array([-math.sin(phase), -math.cos(phase), 0.0])
        if self.task == "ellipse":
            phase = time * math.pi * 2 * ELLIPSE_FREQUENCY  # the reference's order of operations
            offset = [
                self._pcx + (-ELLIPSE_AXES[0] * math.sin(phase)),
                0.0 + (-ELLIPSE_AXES[1] * math.cos(phase)),
                ELLIPSE_LIFT,
            ]
            return np.array(ELLIPSE_BASE) + np.array(offset)
        p1, p2 = np.array(LINE_P1), np.array(LINE_P2)
        return (p1 - p2) * math.sin(2.0 * math.pi * LINE_FREQUENCY * time) / 2 + (p1 + p2) / 2

    def _initial_target(self) -> np.ndarray:
        if self.task == "ellipse":
            return np.array(ELLIPSE_BASE)  # the reference starts at the site's base point
        return self.target_at(0.0)

    def _ctrl_cost(self, action: np.ndarray) -> float:
        shoulder = action[self._shoulder]
        return SHOULDER_COST_WEIGHT * float(shoulder.dot(shoulder))

    def _get_obs(self) -> np.ndarray:
        qpos = self._qpos
        return np.concatenate((np.cos(qpos), np.sin(qpos), self._qvel, self._fingertip_error()))


class Arm3DAgent(MujocoAgent):
    """The agent ``arm3d``: the thesis's 7-DOF arm (or a 3- to 6-DOF subset) tracking a moving target.

    Parameters (details in the module docstring):
        dof (int, one of 3, 4, 5, 6, 7; default 7): the joint subset.
        task (str, one of "circle", "ellipse", "line"; default "circle"): circle r 0.18 m at 0.5 Hz (thesis),
            ellipse 0.22 × 0.18 m at 0.4 Hz (reference code), or the 3-DOF planar line (dof 3 only).
        torque_scale (float, one of 1.0, 0.5, 0.25; default 1.0): gears 100, 50 or 25 N·m per unit ctrl.
        mass_scale (float, > 0; default 1.0): factor on the upper-arm, forearm and palm masses.
        reach (float, one of 0.2, 1.0, 2.0; default 1.0): circle/ellipse centre at (0.25 + reach·0.05, 0.01,
            0.40) m, i.e. reach × D along +x from A = (0.25, 0.01, 0.40), D = 0.05 m; circle and ellipse
            only.

    Actuators, in action order: the joints of the subset in kinematic order (s_abduction, s_flexion,
    s_rotation, e_flexion, e_pronation, w_abduction, w_flexion); each motor has its joint's name.
    dt = 0.02 s. Performance: ``tracking_rms`` (m, lower is better). Window: fixed, steps [300, 700).
    Tracked site: ``fingertip``.
    """

    name = "arm3d"
    description = (
        "Arm3D (3-7 DOF human-like arm), task: track a circle (thesis), an ellipse (reference code) or a "
        "line (3-DOF); torque_scale, mass_scale and reach sweeps"
    )
    gymnasium_id = GYMNASIUM_ID
    max_episode_steps = MAX_EPISODE_STEPS
    parameter_specs = (
        parameter(
            name="dof",
            default=7,
            kind="int",
            description="number of joints (the reference's subsets)",
            choices=(3, 4, 5, 6, 7),
        ),
        parameter(
            name="task",
            default="circle",
            kind="str",
            description="circle (thesis: r 0.18 m, 0.5 Hz), ellipse (reference code) or line (dof 3 only)",
            choices=TASKS,
        ),
        parameter(
            name="torque_scale",
            default=1.0,
            kind="number",
            description="gear factor: gears 100 × torque_scale N·m per unit ctrl",
            choices=TORQUE_SCALES,
        ),
        parameter(
            name="mass_scale",
            default=1.0,
            kind="number",
            description="factor on the upper-arm, forearm and palm masses (1.978, 1.183, 0.445 kg)",
            minimum=0.0,
            exclusive_minimum=True,
        ),
        parameter(
            name="reach",
            default=1.0,
            kind="number",
            description="circle/ellipse centre at reach × 0.05 m along +x from (0.25, 0.01, 0.40)",
            choices=REACHES,
        ),
    )

    def resolve(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """Merge ``params`` over the defaults and validate them, including their combination.

        Raises:
            synbench.InvalidParameterError: an unknown key or invalid value, or ``task="line"`` with
                ``dof`` other than 3 or ``reach`` other than 1; the message lists what is valid.
        """
        resolved = super().resolve(params)
        if resolved["task"] == "line":
            if resolved["dof"] != 3:
                raise InvalidParameterError(
                    f"agent '{self.name}': task 'line' (the thesis's 3-DOF planar tracking) needs dof=3, got "
                    f"dof={resolved['dof']!r}; valid: task 'line' with dof 3, or task 'circle' or 'ellipse' "
                    "with dof one of 3, 4, 5, 6, 7."
                )
            if resolved["reach"] != 1.0:
                raise InvalidParameterError(
                    f"agent '{self.name}': parameter 'reach' moves the circle or ellipse centre and does "
                    f"not apply to task 'line', got reach={resolved['reach']!r}; valid with task 'line': 1.0."
                )
        return resolved

    def _info(self, params: dict[str, Any]) -> AgentInfo:
        names = DOF_JOINTS[params["dof"]]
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
            joint_pairs={"joint_correlation": ("s_flexion", "e_flexion")},  # shoulder and elbow flexion
        )

    def _build_env(self, params: dict[str, Any], render_mode: str | None) -> Arm3DEnv:
        return Arm3DEnv(render_mode=render_mode, **params)


ARM3D = Arm3DAgent()
"""The registered ``arm3d`` agent."""


def make_gymnasium_env(render_mode: str | None = None, **params: Any) -> Arm3DEnv:
    """Gymnasium entry point of ``synbench/Arm3D-v0``: validate ``params``, build the bare env.

    Raises:
        synbench.InvalidParameterError: an unknown parameter or invalid value (or combination), naming what
            is valid.
    """
    return ARM3D.build_env(params, render_mode=render_mode)
