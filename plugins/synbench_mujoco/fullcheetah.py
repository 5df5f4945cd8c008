"""FullCheetah (the thesis's public code, JiazhengChai/synergyDRL): the agent ``fullcheetah``, task "run".

The model (assets/full_cheetah.xml, §4.2) is a planar cheetah with four legs: the root joints rootx
(slide), rootz (slide) and rooty (hinge), and 12 motor-driven hinges about y, HalfCheetah's six per side
(legs at y = ±0.1 m; back thighs at x = −0.5 m, front thighs at x = +0.45 m). Box torso (half sizes
0.6 × 0.2 × 0.05 m), sphere head, capsule tail, two box ears. timestep 0.01 s, ``frame_skip`` 5: dt 0.05 s.

Parameters (all derived in code from the one XML with :class:`mujoco.MjSpec`):

- ``body``: "default" (§4.2: ``settotalmass = 14`` kg, gears 120/90/60/120/60/30 N·m per unit ctrl,
  floor friction .4) or "heavy" (§4.3, EMBC's ``full_cheetah_heavyv3.xml``: explicit geom masses torso
  30, head 3, tail 1, ears 0.02 each, thighs 3, shins 1, feet 0.5 kg, i.e. 52.04 kg in total; gears
  bthigh 85, bshin 40, bfoot 20, fthigh 70, fshin 40, ffoot 20; floor friction .8 .1 .1).
- ``gait``: "free" (12 independent commands), "gallop" (right = left: ``a[6:12] = a[0:6]``) or "trot"
  (right = −left: ``a[6:9] = −a[0:3]``, ``a[9:12] = −a[3:6]``). As in the reference (§4.4), the policy
  still outputs 12 numbers; the right half is overwritten inside the step, **before** the simulation, the
  ctrl cost and the energy, so the ``ctrl`` signal (the synergy source), ``data.ctrl``, the work and the
  ctrl cost all see the mirrored action (the reference overwrote the stored actions after collection for
  the same effect, §1.1).
- ``target_speed``: 0 (off, default) or a speed v* > 0 (m/s). Reward ``v_x − 0.1·Σa²`` when off, else
  ``−|v_x − v*| − 0.1·Σa²`` (§4.4; ``a`` is the mirrored action).
- ``spring``: joint damping preset (§4.3; the reference's "spring" variants change damping only),
  damping per joint (bthigh, bshin, bfoot, fthigh, fshin, ffoot; N·m·s/rad, same on both sides):

  =========  ==========================  ===================================
  preset     reference                   damping
  =========  ==========================  ===================================
  "min"      MinSpring, heavy v6         7.5, 6, 4.5, 6, 4.5, 3
  "less"     LessSpring, heavy v4        7, 5.5, 4, 5.5, 4, 2.5
  "default"  Energy0/Symloss, v3 (= §4.2) 6, 4.5, 3, 4.5, 3, 1.5
  "more"     MoreSpring, heavy v5        5, 3.5, 2, 3.5, 2, 0.5
  "max"      ExSpring, heavy v7          4.5, 3, 1.5, 3.5, 2, 0.5
  =========  ==========================  ===================================

  ("more spring effect" is less damping.) The presets apply to either ``body``.
- ``stiffness_scale`` (> 0, default 1): factor on every joint stiffness (240/180/120/180/120/60 N·m/rad
  per side; ``springref = 0``).

Task "run":

- action: shape (12,), in [-1, 1], order bthighL, bshinL, bfootL, fthighL, fshinL, ffootL, bthighR,
  bshinR, bfootR, fthighR, fshinR, ffootR;
- observation: ``qpos[1:]`` (14) then ``qvel`` (15), shape (29,); obs[14] is v_x (§4.2);
- reward as above, with ``v_x = Δx / dt`` over the step (m/s); reset ``qpos0 + U(±0.1)``,
  ``qvel = 0.1 · N(0, 1)`` (the reference's ``reset_noise_scale``); never terminates; ``gymnasium.make``
  truncates at 1000 steps (50 s);
- signal ``contacts`` (4,): 1.0 for each foot geom (bfootL, ffootL, bfootR, ffootR) in contact with the
  floor in the step's last physics substep, else 0.0 (for stance/gait diagrams);
- performance "distance" (Σ v_x·dt, m, higher is better; with a target speed the reward, not the
  distance, is what training optimises); synergy window: distance window from step 200 over 25 m (the
  reference's 500 Σv units at dt 0.05).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import EzPickle

from synbench import AgentInfo, WindowSpec, parameter
from synbench_mujoco.agent import MujocoAgent
from synbench_mujoco.env import MujocoRobotEnv
from synbench_mujoco.model import asset_path, freeze_inertials

__all__ = [
    "ACTUATOR_NAMES",
    "BODIES",
    "DAMPING_PRESETS",
    "FOOT_GEOMS",
    "FULLCHEETAH",
    "GAITS",
    "GYMNASIUM_ID",
    "HEAVY_GEARS",
    "HEAVY_GEOM_MASSES",
    "SPRINGS",
    "FullCheetahAgent",
    "FullCheetahEnv",
    "fullcheetah_spec",
    "make_gymnasium_env",
]

ASSET = "full_cheetah.xml"
GYMNASIUM_ID = "synbench/FullCheetah-v0"
MAX_EPISODE_STEPS = 1000
FRAME_SKIP = 5
DT = 0.05  # s per env step: timestep 0.01 × FRAME_SKIP (checked against the model in the tests)
LEG_JOINTS = ("bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot")
SIDES = ("L", "R")
ACTUATOR_NAMES = tuple(f"{joint}{side}" for side in SIDES for joint in LEG_JOINTS)
JOINT_NAMES = ACTUATOR_NAMES  # each motor has its joint's name
FOOT_GEOMS = ("bfootL", "ffootL", "bfootR", "ffootR")
"""The geoms whose floor contact the ``contacts`` signal reports, in its order."""

BODIES = ("default", "heavy")
GAITS = ("free", "gallop", "trot")
SPRINGS = ("min", "less", "default", "more", "max")

DAMPING_PRESETS: dict[str, tuple[float, ...]] = {
    "min": (7.5, 6.0, 4.5, 6.0, 4.5, 3.0),  # heavy v6 (MinSpring)
    "less": (7.0, 5.5, 4.0, 5.5, 4.0, 2.5),  # heavy v4 (LessSpring)
    "default": (6.0, 4.5, 3.0, 4.5, 3.0, 1.5),  # heavy v3 and full_cheetah.xml
    "more": (5.0, 3.5, 2.0, 3.5, 2.0, 0.5),  # heavy v5 (MoreSpring)
    "max": (4.5, 3.0, 1.5, 3.5, 2.0, 0.5),  # heavy v7 (ExSpring)
}
"""Joint damping (N·m·s/rad) per preset, in :data:`LEG_JOINTS` order, both sides (§4.3)."""

_HEAVY_LEG_MASSES = (3.0, 1.0, 0.5, 3.0, 1.0, 0.5)  # kg: thigh, shin, foot geoms, in LEG_JOINTS order
HEAVY_GEOM_MASSES: dict[str, float] = {
    "torso": 30.0,
    "head": 3.0,
    "tail": 1.0,
    "earL": 0.02,
    "earR": 0.02,
    **{
        f"{part}{side}": mass
        for side in SIDES
        for part, mass in zip(LEG_JOINTS, _HEAVY_LEG_MASSES, strict=True)
    },
}
"""FullCheetahHeavy's explicit geom masses (kg, §4.3); 52.04 kg in total."""

HEAVY_GEARS = (85.0, 40.0, 20.0, 70.0, 40.0, 20.0)
"""FullCheetahHeavy's gears (N·m per unit ctrl), in :data:`LEG_JOINTS` order, both sides (§4.3)."""
HEAVY_FLOOR_FRICTION = (0.8, 0.1, 0.1)

_MIRROR = {"free": 0.0, "gallop": 1.0, "trot": -1.0}  # right = _MIRROR · left


def fullcheetah_spec(
    body: str = "default", spring: str = "default", stiffness_scale: float = 1.0
) -> mujoco.MjSpec:
    """Return the FullCheetah spec for ``body``, damping preset ``spring`` and ``stiffness_scale``.

    Args:
        body: "default" (14 kg, HalfCheetah gears) or "heavy" (EMBC masses, gears and floor friction).
        spring: a key of :data:`DAMPING_PRESETS`.
        stiffness_scale: factor on every joint stiffness, > 0.

    Raises:
        ValueError: an unknown ``body`` or ``spring``, or a ``stiffness_scale`` that is not a finite
            number > 0; the message lists the valid values.
    """
    if body not in BODIES:
        raise ValueError(f"fullcheetah_spec: body must be one of {BODIES}, got {body!r}")
    if spring not in DAMPING_PRESETS:
        raise ValueError(f"fullcheetah_spec: spring must be one of {SPRINGS}, got {spring!r}")
    if not (np.isfinite(stiffness_scale) and stiffness_scale > 0):
        raise ValueError(
            f"fullcheetah_spec: stiffness_scale must be a finite number > 0, got {stiffness_scale!r}"
        )
    spec = mujoco.MjSpec.from_file(str(asset_path(ASSET)))
    if body == "heavy":
        # full_cheetah_heavyv3.xml: no settotalmass; inertias from the geoms with these masses.
        spec.compiler.settotalmass = -1.0
        for name, mass in HEAVY_GEOM_MASSES.items():
            spec.geom(name).mass = mass
        spec.geom("floor").friction = list(HEAVY_FLOOR_FRICTION)
        for side in SIDES:
            for joint, gear in zip(LEG_JOINTS, HEAVY_GEARS, strict=True):
                spec.actuator(f"{joint}{side}").gear = [gear, 0.0, 0.0, 0.0, 0.0, 0.0]
    for side in SIDES:
        for joint, damping in zip(LEG_JOINTS, DAMPING_PRESETS[spring], strict=True):
            spec_joint = spec.joint(f"{joint}{side}")
            spec_joint.damping = [damping, *spec_joint.damping[1:]]
    if stiffness_scale != 1.0:
        for spec_joint in spec.joints:
            spec_joint.stiffness = spec_joint.stiffness * float(stiffness_scale)
    freeze_inertials(spec)
    return spec


class FullCheetahEnv(MujocoRobotEnv, EzPickle):
    """FullCheetah, task "run" (module docstring): action (12,) in [-1, 1], observation (29,).

    Build it through ``gymnasium.make("synbench/FullCheetah-v0", ...)`` or :data:`FULLCHEETAH`, which
    validate the parameters; the constructor checks them too (``ValueError``).

    ``info`` holds ``reward_forward`` (``v_x`` or ``−|v_x − v*|``, m/s) and ``reward_ctrl``
    (``−0.1·Σa²`` of the mirrored action), besides the base env's entries.
    """

    ctrl_cost_weight = 0.1
    forward_reward_weight = 1.0

    def __init__(
        self,
        body: str = "default",
        gait: str = "free",
        target_speed: float = 0.0,
        spring: str = "default",
        stiffness_scale: float = 1.0,
        render_mode: str | None = None,
    ) -> None:
        """Build the model.

        Args:
            body: "default" or "heavy".
            gait: "free", "gallop" (right legs = left legs) or "trot" (right legs = −left legs).
            target_speed: 0 (reward v_x) or v* > 0 m/s (reward −|v_x − v*|).
            spring: damping preset, one of "min", "less", "default", "more", "max".
            stiffness_scale: factor on every joint stiffness, > 0.
            render_mode: ``None`` or ``"rgb_array"`` (tracking camera).

        Raises:
            ValueError: an invalid parameter (the message lists the valid values).
        """
        if gait not in GAITS:
            raise ValueError(f"FullCheetahEnv: gait must be one of {GAITS}, got {gait!r}")
        if not (np.isfinite(target_speed) and target_speed >= 0):
            raise ValueError(f"FullCheetahEnv: target_speed must be 0 (off) or > 0 m/s, got {target_speed!r}")
        EzPickle.__init__(
            self,
            body=body,
            gait=gait,
            target_speed=target_speed,
            spring=spring,
            stiffness_scale=stiffness_scale,
            render_mode=render_mode,
        )
        self.body, self.gait, self.spring = body, gait, spring
        self.target_speed = float(target_speed)
        self.stiffness_scale = float(stiffness_scale)
        self._mirror = _MIRROR[gait]
        self._applied = np.zeros(len(ACTUATOR_NAMES))
        super().__init__(
            fullcheetah_spec(body, spring, self.stiffness_scale),
            frame_skip=FRAME_SKIP,
            forward_joint="rootx",
            reset_noise_scale=0.1,
            render_mode=render_mode,
            camera="track",
        )
        # Contacts: geom id → slot in the contacts signal (−1: not a foot).
        self._foot_slot = np.full(self.model.ngeom, -1, dtype=np.intp)
        for slot, name in enumerate(FOOT_GEOMS):
            self._foot_slot[self.model.geom(name).id] = slot
        self._floor = self.model.geom("floor").id

    def _ctrl_from_action(self, action: np.ndarray) -> np.ndarray:
        """Overwrite the right-leg commands as the gait says (§4.4); the result is the applied action."""
        if self._mirror:
            applied = action.copy()
            applied[6:12] = self._mirror * action[0:6]
        else:
            applied = action
        self._applied = applied
        return applied

    def _get_obs(self) -> np.ndarray:
        return np.concatenate((self._qpos[1:], self._qvel))

    def _reward(self, action: np.ndarray, x_velocity: float) -> tuple[float, dict[str, Any]]:
        applied = self._applied  # the mirrored action, as the reference's ctrl cost saw it
        if self.target_speed:
            forward = -self.forward_reward_weight * abs(x_velocity - self.target_speed)
        else:
            forward = self.forward_reward_weight * x_velocity
        ctrl_cost = self.ctrl_cost_weight * np.dot(applied, applied)
        return forward - ctrl_cost, {"reward_forward": forward, "reward_ctrl": -ctrl_cost}

    def _extra_signals(self, signals: dict[str, Any]) -> None:
        contacts = np.zeros(len(FOOT_GEOMS))
        if self.data.ncon:
            pairs = self.data.contact.geom  # (ncon, 2) geom ids
            slots = self._foot_slot[pairs]
            floor = pairs == self._floor
            touching = np.where(floor[:, 0], slots[:, 1], np.where(floor[:, 1], slots[:, 0], -1))
            contacts[touching[touching >= 0]] = 1.0
        signals["contacts"] = contacts


class FullCheetahAgent(MujocoAgent):
    """The agent ``fullcheetah``: the 12-motor planar FullCheetah running, free or in a fixed gait.

    Parameters:
        body: "default" (14 kg, HalfCheetah gears) or "heavy" (EMBC: 52.04 kg, gears 85/40/20/70/40/20).
        gait: "free" (default), "gallop" (right = left) or "trot" (right = −left), applied inside the step.
        target_speed: 0 (default: reward v_x − 0.1·Σa²) or v* > 0 m/s (reward −|v_x − v*| − 0.1·Σa²).
        spring: damping preset "min", "less", "default" (default), "more" or "max" (module table).
        stiffness_scale: factor on every joint stiffness, > 0 (default 1).

    Actuator order: bthighL, bshinL, bfootL, fthighL, fshinL, ffootL, bthighR, bshinR, bfootR, fthighR,
    fshinR, ffootR. dt 0.05 s. Performance "distance" (m, higher is better); synergy window: distance
    window from step 200 over 25 m. Extra signal ``contacts`` (4,): bfootL, ffootL, bfootR, ffootR.
    """

    name = "fullcheetah"
    description = (
        "FullCheetah (12 planar motors), task run; body default/heavy (EMBC), gait free/gallop/trot, "
        "optional target speed, damping presets and stiffness scale"
    )
    gymnasium_id = GYMNASIUM_ID
    max_episode_steps = MAX_EPISODE_STEPS
    parameter_specs = (
        parameter(
            name="body",
            default="default",
            kind="str",
            description=(
                "'default' (14 kg, gears 120/90/60/120/60/30) or 'heavy' (EMBC: 52.04 kg, "
                "gears 85/40/20/70/40/20)"
            ),
            choices=BODIES,
        ),
        parameter(
            name="gait",
            default="free",
            kind="str",
            description="'free', 'gallop' (right legs = left legs) or 'trot' (right legs = −left legs)",
            choices=GAITS,
        ),
        parameter(
            name="target_speed",
            default=0.0,
            kind="number",
            description="0: reward v_x; v* > 0 (m/s): reward −|v_x − v*|",
            minimum=0.0,
        ),
        parameter(
            name="spring",
            default="default",
            kind="str",
            description="joint damping preset (min = most damping … max = least damping)",
            choices=SPRINGS,
        ),
        parameter(
            name="stiffness_scale",
            default=1.0,
            kind="number",
            description="factor on every joint stiffness",
            minimum=0.0,
            exclusive_minimum=True,
        ),
    )

    def _info(self, params: dict[str, Any]) -> AgentInfo:
        return AgentInfo(
            name=self.name,
            params=params,
            actuator_names=ACTUATOR_NAMES,
            joint_names=JOINT_NAMES,
            dt=DT,
            performance="distance",
            window=WindowSpec(kind="distance", start=200, distance=25.0),
            tracked_site=None,
            gymnasium_id=self.gymnasium_id,
            joint_pairs={"gait_phase": (JOINT_NAMES[0], JOINT_NAMES[6])},  # back thighs, left and right
        )

    def _build_env(self, params: dict[str, Any], render_mode: str | None) -> FullCheetahEnv:
        return FullCheetahEnv(
            body=params["body"],
            gait=params["gait"],
            target_speed=float(params["target_speed"]),
            spring=params["spring"],
            stiffness_scale=float(params["stiffness_scale"]),
            render_mode=render_mode,
        )


FULLCHEETAH = FullCheetahAgent()
"""The registered ``fullcheetah`` agent."""


def make_gymnasium_env(render_mode: str | None = None, **params: Any) -> FullCheetahEnv:
    """Gymnasium entry point of ``synbench/FullCheetah-v0``: validate ``params``, build the bare env.

    Raises:
        synbench.InvalidParameterError: an unknown parameter or invalid value, naming what is valid.
    """
    return FULLCHEETAH.build_env(params, render_mode=render_mode)
