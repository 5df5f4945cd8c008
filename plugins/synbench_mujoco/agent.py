"""The base of every ``synbench_mujoco`` agent: parameters, validation and the Gymnasium id, in one place.

An agent (see :class:`synbench.Agent`) is a light object: describing it (:meth:`MujocoAgent.info`)
builds no model. Its envs are made through its Gymnasium id, so ``agent.make_env(params)`` and
``gymnasium.make(agent.gymnasium_id, **params)`` give the same env (with Gymnasium's ``TimeLimit``), and
both validate ``params`` with :func:`synbench.resolve_parameters` (types, ranges and choices).

Only the standard library and synbench's public API are imported here; gymnasium is imported when an env
is made.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from synbench import AgentInfo, DependencyNotInstalled, ParameterSpec, resolve_parameters

if TYPE_CHECKING:  # pragma: no cover
    import gymnasium

__all__ = ["MujocoAgent"]

NO_GL_HINT = (
    "install an OpenGL backend for offscreen rendering: EGL (Debian/Ubuntu: apt-get install libegl1 "
    "libgl1-mesa-dri; MUJOCO_GL=egl) or OSMesa (apt-get install libosmesa6; MUJOCO_GL=osmesa)"
)


def _no_gl_message(exc: BaseException) -> str:
    import os

    backend = os.environ.get("MUJOCO_GL") or "unset (GLFW, which needs a display)"
    reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return f"MuJoCo cannot render offscreen (MUJOCO_GL={backend}: {reason}); {NO_GL_HINT}"


class MujocoAgent(ABC):
    """Base class of the plugin's agents; a subclass sets the class attributes and two methods.

    Attributes:
        name: registered agent name.
        description: one line for ``synbench agents``.
        gymnasium_id: the id registered by ``synbench_mujoco`` for this agent's env.
        max_episode_steps: the ``TimeLimit`` of that id (env steps).
        parameter_specs: the parameters a suite (or ``gymnasium.make``) may set, each with its kind
            (built with :func:`synbench.parameter`, so a wrong type is refused by name).
    """

    name: str
    description: str
    gymnasium_id: str
    max_episode_steps: int
    parameter_specs: tuple[ParameterSpec, ...] = ()

    def parameters(self) -> tuple[ParameterSpec, ...]:
        """The parameters a suite may set, with defaults and valid values."""
        return self.parameter_specs

    def resolve(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """Merge ``params`` over the defaults and validate them.

        Raises:
            synbench.InvalidParameterError: an unknown key or invalid value; the message lists what is valid.
        """
        return resolve_parameters(self.parameter_specs, params, f"agent '{self.name}'")

    def info(self, params: Mapping[str, Any]) -> AgentInfo:
        """Describe the agent for ``params`` (validated again here); builds no model."""
        return self._info(self.resolve(params))

    def make_env(self, params: Mapping[str, Any]) -> gymnasium.Env:
        """Return ``gymnasium.make(self.gymnasium_id, **params)``: the env with its ``TimeLimit``.

        Raises:
            synbench.InvalidParameterError: from :meth:`resolve`.
        """
        import gymnasium

        return gymnasium.make(self.gymnasium_id, **self.resolve(params))

    def make_render_env(self, params: Mapping[str, Any], *, width: int, height: int) -> gymnasium.Env:
        """:meth:`make_env` in ``"rgb_array"`` mode: ``render()`` gives ``(height, width, 3)`` uint8 frames.

        The physics is that of :meth:`make_env`'s env, so resetting with a rollout's seed and replaying its
        actions reproduces it (``synbench render``). A first frame is rendered here, so a missing OpenGL
        backend is reported before any work.

        Raises:
            synbench.DependencyNotInstalled: no OpenGL backend for offscreen rendering works here.
            synbench.InvalidParameterError: from :meth:`resolve`.
        """
        import gymnasium

        env = gymnasium.make(self.gymnasium_id, render_mode="rgb_array", **self.resolve(params))
        env.unwrapped.set_render_size(width, height)
        try:
            env.unwrapped.render()
        except Exception as exc:
            env.close()
            raise DependencyNotInstalled(_no_gl_message(exc)) from None
        return env

    def build_env(self, params: Mapping[str, Any], render_mode: str | None = None) -> gymnasium.Env:
        """Build the bare env (no Gymnasium wrappers) for ``params``; the Gymnasium entry point calls this.

        Raises:
            synbench.InvalidParameterError: from :meth:`resolve`.
        """
        return self._build_env(self.resolve(params), render_mode)

    # What a subclass provides -------------------------------------------------------------------
    @abstractmethod
    def _info(self, params: dict[str, Any]) -> AgentInfo: ...

    @abstractmethod
    def _build_env(self, params: dict[str, Any], render_mode: str | None) -> gymnasium.Env: ...

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}>"
