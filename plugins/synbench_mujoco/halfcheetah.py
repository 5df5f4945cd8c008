"""HalfCheetah (thesis Paper 1, reference/original-code.md §4.1): the agent ``halfcheetah``, task "run".

The model is Gymnasium's ``half_cheetah.xml`` (assets/half_cheetah.xml): a planar cheetah on the root
joints rootx (slide), rootz (slide) and rooty (hinge), with 6 motor-driven hinges. ``mass_scale`` scales
every body's mass and inertia (Heavy HalfCheetah, the thesis's HeavyHC, is ``mass_scale = 2``: 28 kg
instead of 14 kg); gears are unchanged.

Task "run", as the thesis's HalfCheetah and Gymnasium's HalfCheetah-v5 (same physics, reward, observation
and reset, checked against v5 in tests/test_mujoco_agent.py):

- action: shape (6,), in [-1, 1], order bthigh, bshin, bfoot, fthigh, fshin, ffoot (gears
  120/90/60/120/60/30 N·m per unit ctrl);
- observation: shape (17,), ``qpos[1:]`` (rootz m, rooty rad, 6 joint angles rad) then ``qvel`` (9: rootx,
  rootz m/s, rooty and the joints rad/s); obs[8] is the forward velocity;
- reward: ``v_x − 0.1 · Σ a²``, with ``v_x = Δx / dt`` over the step (m/s);
- reset: ``qpos0 + U(±0.1)``, ``qvel = 0.1 · N(0, 1)``; never terminates; ``gymnasium.make`` truncates at
  1000 steps (50 s at dt = 0.05 s).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import EzPickle

from synbench.api import AgentInfo, ParameterSpec, WindowSpec
from synbench_mujoco.agent import MujocoAgent
from synbench_mujoco.env import MujocoRobotEnv
from synbench_mujoco.model import load_spec, scale_mass

__all__ = [
    "ACTUATOR_NAMES",
    "GYMNASIUM_ID",
    "HALFCHEETAH",
    "HalfCheetahAgent",
    "HalfCheetahRunEnv",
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


def halfcheetah_spec(mass_scale: float = 1.0) -> mujoco.MjSpec:
    """Return the HalfCheetah spec with every body's mass and inertia scaled by ``mass_scale`` (> 0)."""
    spec = load_spec(ASSET)
    scale_mass(spec, float(mass_scale))
    return spec


class HalfCheetahRunEnv(MujocoRobotEnv, EzPickle):
    """HalfCheetah, task "run": reward ``v_x − 0.1 Σ a²``; observation (17,); action (6,) in [-1, 1].

    Build it through ``gymnasium.make("synbench/HalfCheetah-v0", mass_scale=...)`` or
    :data:`HALFCHEETAH`; the constructor itself does not validate ``mass_scale`` beyond ``> 0``.
    """

    ctrl_cost_weight = 0.1
    forward_reward_weight = 1.0

    def __init__(self, mass_scale: float = 1.0, render_mode: str | None = None) -> None:
        """Build the model.

        Args:
            mass_scale: factor on every body's mass and inertia (1: 14 kg; 2: Heavy HalfCheetah, 28 kg).
            render_mode: ``None`` or ``"rgb_array"`` (tracking camera).
        """
        EzPickle.__init__(self, mass_scale=mass_scale, render_mode=render_mode)
        self.mass_scale = float(mass_scale)
        super().__init__(
            halfcheetah_spec(mass_scale),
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


class HalfCheetahAgent(MujocoAgent):
    """The agent ``halfcheetah``: HalfCheetah running forward (thesis HC and HeavyHC)."""

    name = "halfcheetah"
    description = "HalfCheetah (6 motors), task run: reward v_x − 0.1·Σa²; mass_scale 2 is Heavy HalfCheetah"
    gymnasium_id = GYMNASIUM_ID
    max_episode_steps = MAX_EPISODE_STEPS
    parameter_specs = (
        ParameterSpec(
            name="mass_scale",
            default=1.0,
            description="factor on every body's mass and inertia (2.0 = Heavy HalfCheetah, 28 kg)",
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
        )

    def _build_env(self, params: dict[str, Any], render_mode: str | None) -> HalfCheetahRunEnv:
        return HalfCheetahRunEnv(mass_scale=params["mass_scale"], render_mode=render_mode)


HALFCHEETAH = HalfCheetahAgent()
"""The registered ``halfcheetah`` agent."""


def make_gymnasium_env(render_mode: str | None = None, **params: Any) -> HalfCheetahRunEnv:
    """Gymnasium entry point of ``synbench/HalfCheetah-v0``: validate ``params``, build the bare env.

    Raises:
        synbench.InvalidParameterError: an unknown parameter or invalid value, naming what is valid.
    """
    return HALFCHEETAH.build_env(params, render_mode=render_mode)
