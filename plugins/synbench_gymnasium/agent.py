"""The ``gymnasium`` agent: any registered Gymnasium env with a continuous action space, by id and kwargs.

A suite names it like any agent::

    [[agents]]
    name = "gymnasium"
    label = "Hopper"
    params = { id = "Hopper-v5", kwargs = { terminate_when_unhealthy = false }, window_distance = 5.0 }

``make_env`` is ``gymnasium.make(id, **kwargs)`` (with the id's own ``TimeLimit``), its observation
flattened into one vector where it is a ``Dict`` or ``Tuple`` space
(``gymnasium.wrappers.FlattenObservation``: the subspaces in the space's own key order, each flattened as
``gymnasium.spaces.flatten`` does), wrapped in
:class:`~synbench_gymnasium.env.SynbenchSignals`; what the env cannot measure is declared unavailable
(:mod:`synbench_gymnasium.env` lists which signals come from where). Performance is ``performance``
(:mod:`synbench_gymnasium.performance`): the distance Σ v_x·dt (m) from the env's ``x_velocity`` by default,
or the return, a success rate or a named ``info`` value; the synergy window is a distance window
(``window_start``, ``window_distance``) where the env reports ``x_velocity``, else a fixed one
(``window_start``, ``window_length``), its ``"auto"`` parts chosen from the episode length. With
``posture_joints`` (a regular expression over the actuated joints' names) the postural synergy metrics
analyse those joints' angles after each rollout's last step.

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
from synbench_gymnasium.performance import (
    AUTO,
    PerformanceChoice,
    auto_window,
    check_performance,
    choice,
    length_or_auto,
    start_or_auto,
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


_KINDS = {
    **PARAMETER_KINDS,
    "table": ("a table of keyword arguments, e.g. { key = value }", _table),
    "performance": (
        "'distance', 'return', 'success' or a table { kind, key, direction, reduce }",
        check_performance,
    ),
    "start": ("an integer >= 0 or 'auto'", start_or_auto),
    "length": ("an integer >= 1 or 'auto'", length_or_auto),
}

PARAMETERS: tuple[ParameterSpec, ...] = (
    parameter("id", DEFAULT_ID, "str", "registered Gymnasium id, versioned (e.g. 'Hopper-v5')"),
    parameter(
        "kwargs",
        {},
        "table",
        "keyword arguments of gymnasium.make(id, **kwargs), e.g. { terminate_when_unhealthy = false }",
        kinds=_KINDS,
    ),
    parameter(
        "performance",
        "distance",
        "performance",
        "the task's performance: 'distance' (Σ v_x·dt, m), 'return', 'success' (info['is_success'] or "
        "info['success'] after the last step) or { kind = 'info', key, direction, reduce }",
        kinds=_KINDS,
    ),
    parameter(
        "window_start",
        AUTO,
        "start",
        "first step of the synergy window ('auto': 200, or a fifth of a shorter episode)",
        kinds=_KINDS,
    ),
    parameter(
        "window_distance",
        25.0,
        "number",
        "metres a distance window covers (envs that report x_velocity)",
        minimum=0.0,
        exclusive_minimum=True,
    ),
    parameter(
        "window_length",
        AUTO,
        "length",
        "steps of the fixed window (no x_velocity; 'auto': 500, or to the end of a shorter episode)",
        kinds=_KINDS,
    ),
    parameter(
        "posture_joints",
        "",
        "str",
        "regular expression over the actuated joints' names: the joints of the posture the postural synergy "
        "metrics analyse (e.g. '^(FF|MF|RF|LF|TH)J' for a hand's fingers; '': none)",
    ),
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
        """Describe the agent for ``params``: names, dt, performance, window and what it cannot measure.

        Raises:
            InvalidParameterError: besides :meth:`describe`'s refusals, a performance the env's ``info``
                cannot give, a window start past the episode, a ``posture_joints`` expression that is not
                valid or selects fewer than two joint angles.
        """
        resolved = self.resolve(params)
        found = self.describe(resolved)
        dt = self._dt(resolved, found)
        performance = self.performance(resolved)
        start, length = auto_window(resolved["window_start"], resolved["window_length"], found.episode_steps)
        if found.forward_velocity:
            window = WindowSpec("distance", start, distance=resolved["window_distance"])
        else:
            window = WindowSpec("fixed", start, length=length)
        return AgentInfo(
            name=self.name,
            params=resolved,
            actuator_names=found.actuator_names,
            joint_names=found.joint_names,
            dt=dt,
            performance=performance.agent_kind,  # type: ignore[arg-type]
            window=window,
            gymnasium_id=resolved["id"],
            unavailable_signals=found.unavailable,
            posture_joints=self._posture_joints(resolved, found),
        )

    def performance(self, params: Mapping[str, Any]) -> PerformanceChoice:
        """The performance of ``params`` resolved against what the env's ``info`` reports."""
        resolved = self.resolve(params)
        return choice(resolved["performance"], self.describe(resolved).info_keys, resolved["id"])

    def id_parameters(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """The parameters as a cell id hashes them (synbench.api.Agent): stored results keep their ids.

        ``performance`` at ``"distance"`` and an empty ``posture_joints`` (the agent before they existed)
        are left out; an ``"auto"`` window start or length is given as the number it chose (200 and 500 on
        every env whose episode holds them: the former defaults).
        """
        resolved = self.resolve(params)
        found = self.describe(resolved)
        start, length = auto_window(resolved["window_start"], resolved["window_length"], found.episode_steps)
        hashed = {**resolved, "window_start": start, "window_length": length}
        for key, before in (("performance", "distance"), ("posture_joints", "")):
            if hashed[key] == before:
                del hashed[key]
        return hashed

    def _posture_joints(self, params: Mapping[str, Any], found: EnvDescription) -> tuple[str, ...]:
        pattern = params["posture_joints"]
        if not pattern:
            return ()
        try:
            compiled = re.compile(pattern)
        except re.error as exc:
            raise InvalidParameterError(
                f"agent '{self.name}': posture_joints {pattern!r} is not a regular expression ({exc}); "
                "give one that matches joint names, e.g. '^(FF|MF|RF|LF|TH)J'",
                ("posture_joints",),
            ) from None
        if not found.mujoco_joints:
            raise InvalidParameterError(
                f"agent '{self.name}': posture_joints needs the joint angles of a MuJoCo env whose actuators "
                f"drive joints; env '{params['id']}' is not one (leave posture_joints empty)",
                ("posture_joints",),
            )
        chosen = tuple(name for name in found.joint_names if compiled.search(name))
        if len(chosen) < 2:
            raise InvalidParameterError(
                f"agent '{self.name}': posture_joints {pattern!r} selects {len(chosen)} of the actuated "
                f"joints of env '{params['id']}' ({', '.join(found.joint_names)}); a posture needs at least "
                "2",
                ("posture_joints",),
            )
        return chosen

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
        from gymnasium import spaces
        from gymnasium.wrappers import FlattenObservation

        from synbench_gymnasium.env import SynbenchSignals

        found = self.describe(params)
        performance = self.performance(params)
        if isinstance(env.observation_space, spaces.Dict | spaces.Tuple):
            env = FlattenObservation(env)  # one vector: every synbench algorithm's policy takes a Box
        mode = performance.score_mode
        return SynbenchSignals(
            env,
            joints=found.mujoco_joints,
            measure_work=found.exact_work,
            forward_velocity=found.forward_velocity,
            score=None if mode is None else (str(performance.key), mode),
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
        except ModuleNotFoundError as exc:
            module = env_id.partition(":")[0] if ":" in env_id else None
            missing = exc.name or getattr(exc.__cause__, "name", None)  # Gymnasium re-raises without it
            if module is None or not missing or not f"{module}.".startswith(f"{missing}."):
                raise
            robotics = module == "gymnasium_robotics"
            extra = " (Gymnasium-Robotics: pip install -e '.[robotics]')" if robotics else ""
            raise InvalidParameterError(
                f"{owner}: env {env_id!r} is registered by the module '{module}', which is not installed"
                f"{extra}; install the package that provides it",
                ("id",),
            ) from None
        except error.DependencyNotInstalled as exc:
            raise DependencyNotInstalled(
                f"{owner}: env '{env_id}' needs a package: {_first_line(exc)}"
            ) from None
        except Exception as exc:  # the env's constructor refused its keyword arguments, or failed
            reason = _first_line(exc).split(" was raised from the environment creator")[0]
            named = re.search(r"unexpected keyword argument '([^']+)'", reason)
            if not kwargs and not named:  # nothing given to refuse: the env cannot be built here
                raise InvalidParameterError(
                    f"{owner}: gymnasium.make({env_id!r}) failed while building the env "
                    f"({type(exc).__name__}{': ' + reason if str(exc).strip() else ''}, raised in "
                    f"{_raised_in(exc)}); this env cannot be built with the installed packages (the package "
                    "that registers it may not support them); choose another id",
                    ("id",),
                ) from None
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


def _raised_in(exc: BaseException) -> str:
    """Where ``exc`` was raised: ``package/module.py:line in function`` (the innermost frame)."""
    import traceback

    frames = traceback.extract_tb(exc.__traceback__)
    if not frames:
        return "an unknown place"
    last = frames[-1]
    parts = last.filename.replace("\\", "/").split("/")
    return f"{'/'.join(parts[-3:])}:{last.lineno} in {last.name}"


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


GYMNASIUM = GymnasiumAgent()
"""The registered agent."""
