"""HalfCheetah (the thesis's public code): the agent ``halfcheetah``, tasks "run" and "squat".

The model is Gymnasium's ``half_cheetah.xml`` (assets/half_cheetah.xml): a planar cheetah on the root
joints rootx (slide), rootz (slide) and rooty (hinge), with up to 6 motor-driven hinges; timestep 0.01 s,
``frame_skip`` 5, so dt = 0.05 s. Every variant is derived from it in code with :class:`mujoco.MjSpec`:

- ``mass_scale`` scales every body's mass and inertia (Heavy HalfCheetah, the thesis's HeavyHC, is
  ``mass_scale = 2``: 28 kg instead of 14 kg, the reference's ``settotalmass = 28``); gears are unchanged.
- ``dof`` (2, 4 or 6) keeps a subset of the motors; the other joints (and their motors) are deleted, so
  those links become rigid, as in the reference's DOF-reduced XML files (§4.1, §4.7):

  ======  ===================================  =====================================
  dof     task "run"                           task "squat"
  ======  ===================================  =====================================
  6       all six                              all six (``half_cheetah_squat.xml``)
  4       bthigh, bshin, fthigh, fshin         bthigh, bshin, fthigh, fshin
  2       bthigh, fthigh                       **bshin, fshin** (``half_cheetah_2dofsquat.xml``)
  ======  ===================================  =====================================

  Where the reference drops the front foot (run 2 and 4 dof, squat 4 dof), the ``ffoot`` body and geom
  are removed and the ``fshin`` capsule is lengthened to ``pos (.09, 0, -.12)``, ``size (.046, .15)``; the
  reference's 2-dof squat model keeps every geom (only the joints go). The total mass stays 14 kg
  (``settotalmass``, redistributed over the remaining geoms) and the remaining gears are those of the full
  model (bthigh 120, bshin 90, bfoot 60, fthigh 120, fshin 60, ffoot 30 N·m per unit ctrl).

Task "run" (§4.1; for ``dof = 6`` the same physics, reward, observation and reset as Gymnasium's
HalfCheetah-v5, checked in tests/test_mujoco_agent.py):

- action: shape (J,), J = ``dof``, in [-1, 1], in the order of the table above;
- observation: ``qpos[1:]`` then ``qvel``, shape (2·J + 5,) (17 for 6 dof); obs[J + 2] is v_x;
- reward: ``v_x − 0.1 · Σ a²``, with ``v_x = Δx / dt`` over the step (m/s);
- performance "distance" (Σ v_x·dt, m, higher is better); synergy window: distance window from step 200
  over 25 m (the reference's 500 Σv units at dt 0.05), for every ``dof``.

Task "squat" (§4.7, the reference's ``HalfCheetahSquat{2,4,6}dof`` with its ``Energy0-v0`` weights):

- the torso target height z* alternates 0.25 ↔ 0.70 m every 75 steps, starting at 0.25 m (steps 1–75
  are scored against 0.25 m, steps 76–150 against 0.70 m, ...); its x, y follow the torso;
- reward: ``−5·|z_torso − z*| − c·Σa² − 0.1·|Σ([0, 0, 1] − R_torso[2, :])|``, and −5 more whenever the
  head geom's height is outside [0.2, 1] m; c = 0.1 (2 dof) or 0.25 (4 and 6 dof). ``z_torso`` is the
  height of the torso body's frame (the reference's ``get_body_com``, which in gym returns the body
  position, not its centre of mass) and ``R_torso[2, :]`` the last row of the torso geom's rotation matrix
  (the reference's ``geom_xmat[1][6:9]``). Like the reference (mujoco-py after ``do_simulation``), these
  positions are read as ``mj_step`` leaves them, i.e. computed at the start of the step's last physics
  substep (0.01 s before the step's end state). No termination, no healthy bonus;
- observation: ``qpos[1:]``, ``qvel``, ``R_torso[2, :]`` (3) and ``z_torso − z*`` (1), shape (2·J + 9,);
  as in the reference, the last entry is computed after the target switch of that step;
- signal ``task_error`` (1,): ``z_torso − z*`` (m) against the target that the step's reward used;
- performance "height_rms" (RMS of ``task_error``, m, lower is better); synergy window fixed [250, 800).
  A mocap body ``target`` with a site marks z* in renderings (no geom: it changes no physics).

Both tasks: reset ``qpos0 + U(±0.1)``, ``qvel = 0.1 · N(0, 1)``; never terminate; ``gymnasium.make``
truncates at 1000 steps (50 s).
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import EzPickle

from synbench import AgentInfo, WindowSpec, parameter
from synbench_mujoco.agent import MujocoAgent
from synbench_mujoco.env import MujocoRobotEnv
from synbench_mujoco.model import asset_path, freeze_inertials, load_spec, scale_mass

__all__ = [
    "ACTUATOR_NAMES",
    "DOF_CHOICES",
    "GYMNASIUM_ID",
    "HALFCHEETAH",
    "SQUAT_CTRL_COST",
    "TASKS",
    "HalfCheetahAgent",
    "HalfCheetahRunEnv",
    "HalfCheetahSquatEnv",
    "actuator_names",
    "halfcheetah_spec",
    "make_gymnasium_env",
]

ASSET = "half_cheetah.xml"
GYMNASIUM_ID = "synbench/HalfCheetah-v0"
MAX_EPISODE_STEPS = 1000
FRAME_SKIP = 5
DT = 0.05  # s per env step: timestep 0.01 × FRAME_SKIP (checked against the model in the tests)
ACTUATOR_NAMES = ("bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot")
JOINT_NAMES = ACTUATOR_NAMES  # each motor has its joint's name
DOF_CHOICES = (2, 4, 6)
TASKS = ("run", "squat")

# The motors (= joints) each reference model keeps, in action order (§4.1, §4.7).
_KEPT_JOINTS: dict[tuple[str, int], tuple[str, ...]] = {
    ("run", 6): ACTUATOR_NAMES,
    ("run", 4): ("bthigh", "bshin", "fthigh", "fshin"),
    ("run", 2): ("bthigh", "fthigh"),
    ("squat", 6): ACTUATOR_NAMES,
    ("squat", 4): ("bthigh", "bshin", "fthigh", "fshin"),
    ("squat", 2): ("bshin", "fshin"),
}
# Models without the front foot: ffoot body removed, fshin capsule lengthened (§4.1).
_NO_FRONT_FOOT = frozenset({("run", 4), ("run", 2), ("squat", 4)})
_LONG_FSHIN_POS = (0.09, 0.0, -0.12)  # m, in the fshin body frame
_LONG_FSHIN_SIZE = (0.046, 0.15)  # capsule radius, half-length (m)

SQUAT_CTRL_COST = {2: 0.1, 4: 0.25, 6: 0.25}
"""Squat ctrl-cost weight c per ``dof`` (the reference's ``Energy0-v0`` variants, §4.7)."""
SQUAT_TARGET_LOW = 0.25  # m
SQUAT_TARGET_HIGH = 0.70  # m
SQUAT_FLIP_STEPS = 75  # env steps between target switches
SQUAT_DISTANCE_WEIGHT = 5.0
SQUAT_HORIZONTAL_WEIGHT = 0.1
SQUAT_UNHEALTHY_PENALTY = 5.0
SQUAT_HEALTHY_Z = (0.2, 1.0)  # m, head geom height


def actuator_names(dof: int = 6, task: str = "run") -> tuple[str, ...]:
    """The motors of the ``dof``-joint model of ``task``, in action order (see the module table).

    Raises:
        KeyError: ``dof`` not in (2, 4, 6) or ``task`` not in ("run", "squat").
    """
    return _KEPT_JOINTS[(task, int(dof))]


def halfcheetah_spec(mass_scale: float = 1.0, dof: int = 6, task: str = "run") -> mujoco.MjSpec:
    """Return the HalfCheetah spec of ``task`` with ``dof`` motors and masses scaled by ``mass_scale``.

    The joint deletions and geometry edits are made before the inertials are frozen, so the reference's
    ``settotalmass = 14`` is applied to the edited geometry, exactly as the compiler does for the
    reference's reduced XML files; ``mass_scale`` then scales every mass and inertia.

    Args:
        mass_scale: factor on every body's mass and inertia, > 0.
        dof: 2, 4 or 6 motors (see the module table).
        task: "run" or "squat" (the squat model adds a geom-less mocap body ``target``).

    Raises:
        KeyError: an invalid ``dof`` or ``task``.
        ValueError: ``mass_scale`` is not a finite number > 0.
    """
    kept = actuator_names(dof, task)
    if kept == ACTUATOR_NAMES:
        spec = load_spec(ASSET)  # the unedited model: bit-identical to Gymnasium's HalfCheetah-v5
    else:
        spec = mujoco.MjSpec.from_file(str(asset_path(ASSET)))
        for name in ACTUATOR_NAMES:
            if name not in kept:  # the motor first: it refers to the joint
                spec.delete(spec.actuator(name))
                spec.delete(spec.joint(name))
        if (task, int(dof)) in _NO_FRONT_FOOT:
            spec.delete(spec.body("ffoot"))
            fshin = spec.geom("fshin")
            fshin.pos = list(_LONG_FSHIN_POS)
            fshin.size = [*_LONG_FSHIN_SIZE, 0.0]
        freeze_inertials(spec)
    scale_mass(spec, float(mass_scale))
    if task == "squat":
        target = spec.worldbody.add_body(name="target", pos=[0.0, 0.0, SQUAT_TARGET_LOW], mocap=True)
        target.add_site(name="target", size=[0.05, 0.05, 0.05], rgba=[0.9, 0.2, 0.2, 1.0])
    return spec


class HalfCheetahRunEnv(MujocoRobotEnv, EzPickle):
    """HalfCheetah, task "run": reward ``v_x − 0.1 Σ a²``; action (dof,) in [-1, 1].

    Build it through ``gymnasium.make("synbench/HalfCheetah-v0", mass_scale=..., dof=...)`` or
    :data:`HALFCHEETAH`; the constructor itself does not validate its arguments beyond what
    :func:`halfcheetah_spec` checks.
    """

    ctrl_cost_weight = 0.1
    forward_reward_weight = 1.0

    def __init__(self, mass_scale: float = 1.0, dof: int = 6, render_mode: str | None = None) -> None:
        """Build the model.

        Args:
            mass_scale: factor on every body's mass and inertia (1: 14 kg; 2: Heavy HalfCheetah, 28 kg).
            dof: 2, 4 or 6 motors (module table).
            render_mode: ``None`` or ``"rgb_array"`` (tracking camera).
        """
        EzPickle.__init__(self, mass_scale=mass_scale, dof=dof, render_mode=render_mode)
        self.mass_scale = float(mass_scale)
        self.dof = int(dof)
        super().__init__(
            halfcheetah_spec(mass_scale, self.dof, "run"),
            frame_skip=FRAME_SKIP,
            forward_joint="rootx",
            reset_noise_scale=0.1,
            render_mode=render_mode,
            camera="track",
        )

    def _get_obs(self) -> np.ndarray:
        return np.concatenate((self._qpos[1:], self._qvel))

    def _reward(self, action: np.ndarray, x_velocity: float) -> tuple[float, dict[str, Any]]:
        forward = self.forward_reward_weight * x_velocity
        ctrl_cost = self.ctrl_cost_weight * np.dot(action, action)
        return forward - ctrl_cost, {"reward_forward": forward, "reward_ctrl": -ctrl_cost}


class HalfCheetahSquatEnv(MujocoRobotEnv, EzPickle):
    """HalfCheetah, task "squat": follow a torso height target that switches 0.25 ↔ 0.70 m every 75 steps.

    Reward, observation and schedule are described in the module docstring (§4.7). ``info`` holds the
    weighted reward terms ``reward_dist`` (−5·|e|), ``reward_ctrl`` (−c·Σa²), ``reward_horizontal``
    (−0.1·|Σ([0, 0, 1] − R_torso[2, :])|), ``reward_unhealthy`` (0 or −5), and ``target_height`` (m), the
    z* that the step was scored against.

    Attributes:
        target: the current target position (x, y, z*), m, shape (3,).
        steps: env steps since the last reset.
    """

    distance_weight = SQUAT_DISTANCE_WEIGHT
    horizontal_weight = SQUAT_HORIZONTAL_WEIGHT

    def __init__(self, mass_scale: float = 1.0, dof: int = 6, render_mode: str | None = None) -> None:
        """Build the model.

        Args:
            mass_scale: factor on every body's mass and inertia (1: 14 kg).
            dof: 2, 4 or 6 motors (module table; 2-dof squat drives bshin and fshin).
            render_mode: ``None`` or ``"rgb_array"`` (tracking camera).
        """
        EzPickle.__init__(self, mass_scale=mass_scale, dof=dof, render_mode=render_mode)
        self.mass_scale = float(mass_scale)
        self.dof = int(dof)
        self.ctrl_cost_weight = SQUAT_CTRL_COST[self.dof]
        self.target = np.array([0.0, 0.0, SQUAT_TARGET_LOW])
        self.steps = 0
        super().__init__(
            halfcheetah_spec(mass_scale, self.dof, "squat"),
            frame_skip=FRAME_SKIP,
            forward_joint="rootx",
            reset_noise_scale=0.1,
            render_mode=render_mode,
            camera="track",
        )

    # Model indices, looked up once (the base constructor already calls _get_obs).
    @cached_property
    def _torso_body(self) -> int:
        return self.model.body("torso").id

    @cached_property
    def _torso_geom(self) -> int:
        return self.model.geom("torso").id

    @cached_property
    def _head_geom(self) -> int:
        return self.model.geom("head").id

    @cached_property
    def _target_mocap(self) -> int:
        return int(self.model.body_mocapid[self.model.body("target").id])

    def _height_error(self) -> float:
        """``z_torso − z*`` (m) at the current state and target."""
        return float(self.data.xpos[self._torso_body, 2] - self.target[2])

    def _get_obs(self) -> np.ndarray:
        return np.concatenate(
            (self._qpos[1:], self._qvel, self.data.geom_xmat[self._torso_geom, 6:9], [self._height_error()])
        )

    def _reset_state(self) -> None:
        super()._reset_state()
        mujoco.mj_kinematics(self.model, self.data)  # the torso position of the reset state
        self.steps = 0
        torso = self.data.xpos[self._torso_body]
        self.target = np.array([torso[0], torso[1], SQUAT_TARGET_LOW])
        self.data.mocap_pos[self._target_mocap] = self.target

    def _reward(self, action: np.ndarray, x_velocity: float) -> tuple[float, dict[str, Any]]:
        data = self.data
        distance = -self.distance_weight * abs(self._height_error())
        ctrl = -self.ctrl_cost_weight * np.dot(action, action)
        tilt = np.array([0.0, 0.0, 1.0]) - data.geom_xmat[self._torso_geom, 6:9]
        horizontal = -self.horizontal_weight * abs(tilt.sum())
        head_z = data.geom_xpos[self._head_geom, 2]
        low, high = SQUAT_HEALTHY_Z
        healthy = bool(np.isfinite(data.geom_xpos[self._head_geom]).all() and low <= head_z <= high)
        unhealthy = 0.0 if healthy else -SQUAT_UNHEALTHY_PENALTY
        info = {
            "reward_dist": distance,
            "reward_ctrl": ctrl,
            "reward_horizontal": horizontal,
            "reward_unhealthy": unhealthy,
            "target_height": float(self.target[2]),
        }
        return distance + ctrl + horizontal + unhealthy, info

    def _extra_signals(self, signals: dict[str, Any]) -> None:
        signals["task_error"] = np.array([self._height_error()])

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Step as :meth:`MujocoRobotEnv.step`, then advance the target schedule.

        The reward and ``task_error`` use the target before the switch; the observation (its last entry)
        uses the target after it, as in the reference.

        Returns:
            ``(observation, reward, False, False, info)``; ``info`` also holds the reward terms and
            ``target_height`` (see the class docstring).
        """
        observation, reward, terminated, truncated, info = super().step(action)
        self.steps += 1
        if self.steps % SQUAT_FLIP_STEPS == 0:
            # The reference's rule: a target at (or below) the low height goes high, and vice versa.
            high = self.target[2] <= SQUAT_TARGET_LOW
            torso = self.data.xpos[self._torso_body]
            self.target = np.array([torso[0], torso[1], SQUAT_TARGET_HIGH if high else SQUAT_TARGET_LOW])
            self.data.mocap_pos[self._target_mocap] = self.target
            observation = self._get_obs()
        return observation, reward, terminated, truncated, info


class HalfCheetahAgent(MujocoAgent):
    """The agent ``halfcheetah``: HalfCheetah running or squatting, with 2, 4 or 6 motors (HC, HeavyHC).

    Parameters:
        mass_scale: factor on every body's mass and inertia, > 0 (default 1: 14 kg; 2 = Heavy HalfCheetah).
        dof: 2, 4 or 6 motors (default 6); which joints each keeps is in the module table.
        task: "run" (default) or "squat".

    Actuator order: bthigh, bshin, bfoot, fthigh, fshin, ffoot, restricted to the kept joints (run 2 dof:
    bthigh, fthigh; run/squat 4 dof: bthigh, bshin, fthigh, fshin; squat 2 dof: bshin, fshin). dt 0.05 s.

    Performance and window: "run": "distance" (m, higher is better), distance window from step 200 over
    25 m; "squat": "height_rms" (m, lower is better), fixed window [250, 800).
    """

    name = "halfcheetah"
    description = (
        "HalfCheetah (2/4/6 motors); run: v_x − 0.1·Σa², squat: track a torso height switching "
        "0.25 ↔ 0.70 m every 75 steps; mass_scale 2 is Heavy HalfCheetah"
    )
    gymnasium_id = GYMNASIUM_ID
    max_episode_steps = MAX_EPISODE_STEPS
    parameter_specs = (
        parameter(
            name="mass_scale",
            default=1.0,
            kind="number",
            description="factor on every body's mass and inertia (2.0 = Heavy HalfCheetah, 28 kg)",
            minimum=0.0,
            exclusive_minimum=True,
        ),
        parameter(
            name="dof",
            default=6,
            kind="int",
            description="number of motors; the other joints are made rigid as in the reference models",
            choices=DOF_CHOICES,
        ),
        parameter(
            name="task",
            default="run",
            kind="str",
            description="'run' (reward v_x − 0.1·Σa²) or 'squat' (torso height 0.25 ↔ 0.70 m every 75 steps)",
            choices=TASKS,
        ),
    )

    def _info(self, params: dict[str, Any]) -> AgentInfo:
        names = actuator_names(params["dof"], params["task"])
        if params["task"] == "squat":
            performance, window = "height_rms", WindowSpec(kind="fixed", start=250, length=550)
        else:
            performance, window = "distance", WindowSpec(kind="distance", start=200, distance=25.0)
        return AgentInfo(
            name=self.name,
            params=params,
            actuator_names=names,
            joint_names=names,
            dt=DT,
            performance=performance,
            window=window,
            tracked_site=None,
            gymnasium_id=self.gymnasium_id,
        )

    def _build_env(
        self, params: dict[str, Any], render_mode: str | None
    ) -> HalfCheetahRunEnv | HalfCheetahSquatEnv:
        env_class = HalfCheetahSquatEnv if params["task"] == "squat" else HalfCheetahRunEnv
        return env_class(mass_scale=params["mass_scale"], dof=int(params["dof"]), render_mode=render_mode)


HALFCHEETAH = HalfCheetahAgent()
"""The registered ``halfcheetah`` agent."""


def make_gymnasium_env(
    render_mode: str | None = None, **params: Any
) -> HalfCheetahRunEnv | HalfCheetahSquatEnv:
    """Gymnasium entry point of ``synbench/HalfCheetah-v0``: validate ``params``, build the bare env.

    Raises:
        synbench.InvalidParameterError: an unknown parameter or invalid value, naming what is valid.
    """
    return HALFCHEETAH.build_env(params, render_mode=render_mode)
