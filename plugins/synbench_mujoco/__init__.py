"""synbench_mujoco: the thesis's robots and tasks on MuJoCo, as synbench agents and Gymnasium ids.

Loaded by synbench through the entry point ``mujoco = "synbench_mujoco"`` (group ``synbench``), exactly as a
third-party plugin would be. Importing this package is cheap: it registers the Gymnasium ids (lazy entry
points: no robot module, no ``mujoco`` import and no model is built) and defines the hook. The robot
modules are imported when synbench asks for the agents.

Layout, for the robots to come (FullCheetah, Arm2D, Arm3D, Ant, DOF variants, squat):

- ``model``: :func:`~synbench_mujoco.model.asset_path` (the one place that finds the shipped XML files)
  and the :class:`mujoco.MjSpec` edits that derive variants (``load_spec``, ``scale_mass``);
- ``env``: :class:`~synbench_mujoco.env.MujocoRobotEnv`, the base env (substep loop, exact work, signals);
- ``agent``: :class:`~synbench_mujoco.agent.MujocoAgent`, the base agent (parameters, validation, ids);
- one module per robot: ``halfcheetah``.
"""

from __future__ import annotations

import os
import sys

from synbench import hookimpl

if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
    # Offscreen rendering without a display: MuJoCo picks its OpenGL backend from MUJOCO_GL when it is first
    # imported (after this), and its default, GLFW, needs a display. EGL renders headless; a choice the
    # user made is kept. Training never renders, so this only matters to `synbench render`.
    os.environ.setdefault("MUJOCO_GL", "egl")

__all__ = ["GYMNASIUM_IDS", "register_agents", "register_gymnasium_ids"]

GYMNASIUM_IDS: dict[str, tuple[str, int]] = {
    "synbench/HalfCheetah-v0": ("synbench_mujoco.halfcheetah:make_gymnasium_env", 1000),
    "synbench/Arm2D-v0": ("synbench_mujoco.arm2d:make_gymnasium_env", 1000),
    "synbench/Arm3D-v0": ("synbench_mujoco.arm3d:make_gymnasium_env", 1000),
    "synbench/FullCheetah-v0": ("synbench_mujoco.fullcheetah:make_gymnasium_env", 1000),
    "synbench/Ant-v0": ("synbench_mujoco.ant:make_gymnasium_env", 1000),
}
"""Gymnasium id → (entry point, ``max_episode_steps``) for every env this plugin registers."""


def register_gymnasium_ids() -> None:
    """Register :data:`GYMNASIUM_IDS` with Gymnasium; ids that are already registered are left alone."""
    import gymnasium

    for env_id, (entry_point, max_episode_steps) in GYMNASIUM_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, max_episode_steps=max_episode_steps)


@hookimpl
def register_agents(register) -> None:
    """Register the plugin's agents (imports the robot modules, hence ``mujoco``)."""
    from synbench_mujoco.ant import ANT
    from synbench_mujoco.arm2d import ARM2D
    from synbench_mujoco.arm3d import ARM3D
    from synbench_mujoco.fullcheetah import FULLCHEETAH
    from synbench_mujoco.halfcheetah import HALFCHEETAH

    register(HALFCHEETAH)
    register(ARM2D)
    register(ARM3D)
    register(FULLCHEETAH)
    register(ANT)


register_gymnasium_ids()
