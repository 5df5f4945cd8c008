"""The ``gymnasium`` agent: any registered Gymnasium env with a continuous action space, by id and kwargs.

A suite names it like any agent::

    [[agents]]
    name = "gymnasium"
    label = "Hopper"
    params = { id = "Hopper-v5", kwargs = { terminate_when_unhealthy = false }, window_distance = 5.0 }

``make_env`` is ``gymnasium.make(id, **kwargs)`` (with the id's own ``TimeLimit``) wrapped in
:class:`~synbench_gymnasium.env.SynbenchSignals`; what the env cannot measure is declared unavailable
(:mod:`synbench_gymnasium.env` lists which signals come from where). Performance is the distance
Σ v_x·dt (m) from the env's ``x_velocity``; the synergy window is a distance window (``window_start``,
``window_distance``) where the env reports ``x_velocity``, else a fixed one (``window_start``,
``window_length``).

Only the standard library and synbench's public API are imported here; gymnasium and mujoco are imported
when an env is described or made.
"""

from __future__ import annotations

import contextlib
import copy
import difflib
import json
import re
import warnings
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from synbench import (
    PARAMETER_KINDS,
    AgentInfo,
    DependencyNotInstalled,
    InvalidParameterError,
    MissingCapability,
    ParameterSpec,
    WindowSpec,
    parameter,
    resolve_parameters,
)

if TYPE_CHECKING:  # pragma: no cover
    import gymnasium

    from synbench_gymnasium.env import EnvDescription

__all__ = ["GYMNASIUM", "GymnasiumAgent"]

DEFAULT_ID = "HalfCheetah-v5"
"""The id when a suite gives none: Gymnasium's HalfCheetah, the thesis's running robot."""


def _table(value: Any) -> dict[str, Any]:
    """Accept a table (a dict with string keys), e.g. TOML's ``{ terminate_when_unhealthy = false }``."""
    if not isinstance(value, Mapping) or not all(isinstance(key, str) for key in value):
        raise TypeError
    return copy.deepcopy(dict(value))


_KINDS = {**PARAMETER_KINDS, "table": ("a table of keyword arguments, e.g. { key = value }", _table)}

PARAMETERS: tuple[ParameterSpec, ...] = (
    parameter("id", DEFAULT_ID, "str", "registered Gymnasium id, versioned (e.g. 'Hopper-v5')"),
    parameter(
        "kwargs",
        {},
        "table",
        "keyword arguments of gymnasium.make(id, **kwargs), e.g. { terminate_when_unhealthy = false }",
        kinds=_KINDS,
    ),
    parameter("window_start", 200, "int", "first step of the synergy window", minimum=0),
    parameter(
        "window_distance",
        25.0,
        "number",
        "metres a distance window covers (envs that report x_velocity)",
        minimum=0.0,
        exclusive_minimum=True,
    ),
    parameter("window_length", 500, "int", "steps of the fixed window (envs without x_velocity)", minimum=1),
    parameter(
        "dt",
        0.0,
        "number",
        "seconds per env step for an env that does not say (0: env.unwrapped.dt)",
        minimum=0.0,
    ),
)

_DESCRIPTIONS: dict[str, EnvDescription] = {}
"""(id, kwargs) as JSON → what the env offers (probing builds an env, so it happens once per process)."""


class GymnasiumAgent:
    """Any registered Gymnasium env with a continuous (``Box``) action space, as a synbench agent."""

    name = "gymnasium"
    description = "any registered Gymnasium env with a continuous action space (id, kwargs)"

    def parameters(self) -> tuple[ParameterSpec, ...]:
        """The parameters a suite may set, with defaults and valid values."""
        return PARAMETERS

    def resolve(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """Merge ``params`` over the defaults and validate them (types and ranges; the id when described)."""
        return resolve_parameters(PARAMETERS, params, f"agent '{self.name}'")

    # ------------------------------------------------------------------------------------ description
    def describe(self, params: Mapping[str, Any]) -> EnvDescription:
        """What the env of ``params`` offers (probed once per id and kwargs).

        Raises:
            InvalidParameterError: an unknown id (with close matches), keyword arguments the env refuses,
                or an action space that is not a 1-D ``gymnasium.spaces.Box`` of floats.
            DependencyNotInstalled: the env needs a package that is not installed.
        """
        resolved = self.resolve(params)
        key = json.dumps([resolved["id"], resolved["kwargs"]], sort_keys=True, default=repr)
        if key not in _DESCRIPTIONS:
            from synbench_gymnasium.env import describe

            env = self._make_raw(resolved)
            try:
                _DESCRIPTIONS[key] = describe(env)
            finally:
                env.close()
        return _DESCRIPTIONS[key]

    def info(self, params: Mapping[str, Any]) -> AgentInfo:
        """Describe the agent for ``params``: names, dt, window and the signals it cannot measure."""
        resolved = self.resolve(params)
        found = self.describe(resolved)
        dt = self._dt(resolved, found)
        if found.forward_velocity:
            window = WindowSpec("distance", resolved["window_start"], distance=resolved["window_distance"])
        else:
            window = WindowSpec("fixed", resolved["window_start"], length=resolved["window_length"])
        return AgentInfo(
            name=self.name,
            params=resolved,
            actuator_names=found.actuator_names,
            joint_names=found.joint_names,
            dt=dt,
            performance="distance",
            window=window,
            gymnasium_id=resolved["id"],
            unavailable_signals=found.unavailable,
        )

    def _dt(self, params: Mapping[str, Any], found: EnvDescription) -> float:
        given = float(params["dt"])
        if found.dt is None and given <= 0:
            raise InvalidParameterError(
                f"agent '{self.name}': env '{params['id']}' does not say how long one step is "
                "(no env.unwrapped.dt); set params.dt to the seconds per env step"
            )
        if found.dt is not None and given > 0 and abs(given - found.dt) > 1e-12 * found.dt:
            raise InvalidParameterError(
                f"agent '{self.name}': params.dt = {given:g} s, but env '{params['id']}' steps "
                f"{found.dt:g} s (env.unwrapped.dt); leave dt at 0 for an env that says"
            )
        return found.dt if found.dt is not None else given

    # ------------------------------------------------------------------------------------------- envs
    def make_env(self, params: Mapping[str, Any]) -> gymnasium.Env:
        """``gymnasium.make(id, **kwargs)`` wrapped so that it reports synbench's signals every step."""
        resolved = self.resolve(params)
        return self._wrap(self._make_raw(resolved), resolved)

    def make_render_env(self, params: Mapping[str, Any], *, width: int, height: int) -> gymnasium.Env:
        """The env of :meth:`make_env` in ``"rgb_array"`` mode, ``render()`` giving (height, width, 3) uint8.

        Raises:
            MissingCapability: the env is not a MuJoCo env with joint actuators (whose ``qpos`` a replay
                is checked against).
            DependencyNotInstalled: no OpenGL backend for offscreen rendering works here.
        """
        resolved = self.resolve(params)
        if not self.describe(resolved).mujoco_joints:
            raise MissingCapability(
                f"agent '{self.name}' renders only MuJoCo envs whose actuators drive joints (replays are "
                f"checked against the stored joint angles); env '{resolved['id']}' is not one"
            )
        extra = {"render_mode": "rgb_array", "width": int(width), "height": int(height)}
        env = self._wrap(self._make_raw(resolved, extra), resolved)
        try:
            env.reset(seed=0)
            env.render()
        except Exception as exc:
            env.close()
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise DependencyNotInstalled(
                f"MuJoCo cannot render offscreen ({reason}); install an OpenGL backend: EGL (Debian/Ubuntu: "
                "apt-get install libegl1 libgl1-mesa-dri; MUJOCO_GL=egl) or OSMesa (libosmesa6; "
                "MUJOCO_GL=osmesa)"
            ) from None
        return env

    def _wrap(self, env: gymnasium.Env, params: Mapping[str, Any]) -> gymnasium.Env:
        from synbench_gymnasium.env import SynbenchSignals

        found = self.describe(params)
        return SynbenchSignals(
            env,
            joints=found.mujoco_joints,
            measure_work=found.exact_work,
            forward_velocity=found.forward_velocity,
        )

    def _make_raw(self, params: Mapping[str, Any], extra: Mapping[str, Any] | None = None) -> gymnasium.Env:
        """``gymnasium.make(id, **kwargs)``, with every refusal as one line naming the parameter."""
        import gymnasium
        from gymnasium import error, spaces

        env_id, kwargs = params["id"], {**params["kwargs"], **(extra or {})}
        owner = f"agent '{self.name}'"
        try:
            with mujoco_warnings_as_python(f"{owner}, env '{env_id}'"):
                env = gymnasium.make(env_id, **kwargs)
        except (
            error.NameNotFound,
            error.NamespaceNotFound,
            error.VersionNotFound,
            error.DeprecatedEnv,
        ):
            close = difflib.get_close_matches(env_id, list(gymnasium.registry), n=3)
            hint = f" Did you mean {', '.join(repr(c) for c in close)}?" if close else ""
            raise InvalidParameterError(
                f"{owner}: invalid value {env_id!r} for parameter 'id': no such Gymnasium id.{hint} Valid: a "
                "registered id (gymnasium.pprint_registry() lists them; 'module:Id-v0' imports a module that "
                "registers more).",
                ("id",),
            ) from None
        except error.DependencyNotInstalled as exc:
            raise DependencyNotInstalled(
                f"{owner}: env '{env_id}' needs a package: {_first_line(exc)}"
            ) from None
        except Exception as exc:  # the env's constructor refused its keyword arguments
            reason = _first_line(exc).split(" was raised from the environment creator")[0]
            named = re.search(r"unexpected keyword argument '([^']+)'", reason)
            raise InvalidParameterError(
                f"{owner}: invalid value {params['kwargs']!r} for parameter 'kwargs': "
                f"gymnasium.make({env_id!r}) refused it ({type(exc).__name__}: {reason}); check the keys "
                "against the env's documentation",
                ("kwargs", named.group(1)) if named else ("kwargs",),
            ) from None
        space = env.action_space

        if not isinstance(space, spaces.Box) or not np.issubdtype(space.dtype, np.floating):
            env.close()
            raise InvalidParameterError(
                f"{owner}: env '{env_id}' has the action space {space}; synbench measures the synergy of "
                "continuous actions, so it needs a gymnasium.spaces.Box of floats (choose an env with "
                "continuous actions)"
            )
        if len(space.shape) != 1:
            env.close()
            raise InvalidParameterError(
                f"{owner}: env '{env_id}' has actions of shape {space.shape}; synbench needs a flat vector, "
                "shape (A,)"
            )
        return env

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}>"


class MuJoCoWarning(UserWarning):
    """A warning MuJoCo gave while a Gymnasium env was made (e.g. a deprecated attribute in its XML)."""


@contextlib.contextmanager
def mujoco_warnings_as_python(source: str) -> Iterator[None]:
    """Turn MuJoCo's warnings inside the block into Python :class:`MuJoCoWarning` s naming ``source``.

    MuJoCo's own handler prints each warning and appends it to ``MUJOCO_LOG.TXT`` in the working
    directory, so describing an env (``synbench agents``) wrote a file wherever it was called; a Python
    warning is shown once per message and filtered like any other (``-W``, ``PYTHONWARNINGS``). The
    previous handler is restored afterwards. Without mujoco installed (a non-MuJoCo env), nothing changes.
    """
    try:
        import mujoco
    except ImportError:
        yield
        return
    given: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(given.append)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)
        for text in dict.fromkeys(given):
            warnings.warn(f"MuJoCo, while {source} was made: {text}", MuJoCoWarning, stacklevel=3)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


GYMNASIUM = GymnasiumAgent()
"""The registered agent."""
