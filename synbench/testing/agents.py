"""The conformance checks of an agent plugin: :func:`check_agent` and :func:`check_agent_signals`."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from synbench.api import (
    OPTIONAL_SIGNALS,
    PERFORMANCE_KINDS,
    REQUIRED_SIGNALS,
    SIGNALS_KEY,
    TASK_SCORE_KINDS,
    AgentInfo,
    ParameterSpec,
    resolve_parameters,
)
from synbench.capabilities import capabilities_of
from synbench.deprecation import warn_deprecated
from synbench.errors import InvalidParameterError
from synbench.execution.cells import episode_limit
from synbench.signals import BY_NAME


def _per_step_shape(signal: str, joints: int) -> tuple[int, ...] | None:
    """The exact per-step shape of a signal whose shape the table fixes ((), (J,), (3,)), else ``None``."""
    shape = BY_NAME[signal].shape
    return {"()": (), "(J,)": (joints,), "(3,)": (3,)}.get(shape)


def _check_step_signals(signals: Mapping[str, Any], joints: int, unavailable: tuple[str, ...] = ()) -> None:
    for key in unavailable:
        assert key not in signals, (
            f"signal '{key}' is declared unavailable (AgentInfo.unavailable_signals) but the env reports it"
        )
    for key in (k for k in REQUIRED_SIGNALS if k not in unavailable):
        assert key in signals, f"signal '{key}' missing from info['{SIGNALS_KEY}']"
        value = np.asarray(signals[key], dtype=float)
        assert np.all(np.isfinite(value)), f"signal '{key}' is not finite: {value}"
        expected = _per_step_shape(key, joints)
        assert value.shape == expected, f"signal '{key}' has shape {value.shape}, expected {expected}"
    if "work" in signals:
        assert float(signals["work"]) >= 0.0, f"signal 'work' is negative: {signals['work']}"
    for key in OPTIONAL_SIGNALS:
        if key in signals:
            value = np.asarray(signals[key], float)
            expected = _per_step_shape(key, joints)
            ok = (
                value.shape == expected
                if expected is not None
                else value.ndim == BY_NAME[key].shape.count(",")
            )
            assert ok and np.all(np.isfinite(value)), (
                f"signal '{key}' must be finite, shape {BY_NAME[key].shape}; got shape {value.shape}"
            )
    unknown = sorted(set(signals) - set(BY_NAME))
    if unknown:  # harmless today (the collector ignores them), but a later signal may take the name
        warnings.warn(
            f"info['{SIGNALS_KEY}'] holds {unknown}, which are no synbench signals (valid: "
            f"{', '.join(BY_NAME)}); put other values next to it in info",
            UserWarning,
            stacklevel=3,
        )


def check_agent_signals(agent: Any, params: Mapping[str, Any] | None = None, steps: int = 5) -> None:
    """Assert that an agent's env reports every required signal, finite and with the right shapes.

    Raises:
        AssertionError: naming the signal and what was wrong.
    """
    resolved = resolve_parameters(agent.parameters(), params or {}, f"agent '{agent.name}'")
    info = agent.info(resolved)
    env = agent.make_env(resolved)
    joints = len(info.actuator_names)
    assert env.action_space.shape == (joints,), (
        f"actuator_names has {joints} entries but the action space has shape {env.action_space.shape}"
    )
    env.reset(seed=0)
    for _ in range(steps):
        _, _, _, _, step_info = env.step(np.zeros(joints))
        assert SIGNALS_KEY in step_info, f"step info lacks '{SIGNALS_KEY}' (see synbench.api)"
        _check_step_signals(step_info[SIGNALS_KEY], joints, info.unavailable_signals)
    env.close()


def _check_info(agent: Any, info: AgentInfo) -> None:
    joints = len(info.actuator_names)
    assert joints >= 1, f"agent '{agent.name}': actuator_names is empty"
    assert len(info.joint_names) == joints, (
        f"agent '{agent.name}': {len(info.joint_names)} joint_names but {joints} actuator_names"
    )
    assert info.dt > 0, f"agent '{agent.name}': dt must be > 0 s, got {info.dt}"
    assert info.performance in PERFORMANCE_KINDS, (
        f"agent '{agent.name}': unknown performance kind {info.performance!r}"
    )
    window = info.window
    if window.kind == "distance":
        assert window.distance and window.distance > 0, f"agent '{agent.name}': distance window needs D > 0"
    else:
        assert window.length and window.length >= 1, f"agent '{agent.name}': fixed window needs a length"
    for key, pair in info.joint_pairs.items():
        for joint in pair:
            assert joint in info.joint_names, (
                f"agent '{agent.name}': joint_pairs['{key}'] names unknown {joint!r}"
            )


def _out_of_range(spec: ParameterSpec) -> list[Any]:
    """Values ``spec`` must refuse: one outside its choices or limits, and one of the wrong type if typed."""
    bad: list[Any] = []
    if spec.choices is not None:
        numbers = [c for c in spec.choices if isinstance(c, int | float) and not isinstance(c, bool)]
        bad.append(max(numbers) + 1 if numbers else "no-such-choice-x")
    if spec.minimum is not None:
        bad.append(spec.minimum if spec.exclusive_minimum else spec.minimum - 1)
    if spec.maximum is not None:
        bad.append(spec.maximum + 1)
    if spec.kind is not None:
        bad.append([])  # a list is no value of any scalar kind
    return bad


def _check_parameters(agent: Any) -> None:
    """Names unique, defaults valid, invalid values and unknown keys refused by name, the owner once."""
    owner = f"agent '{agent.name}'"
    specs = tuple(agent.parameters())
    names = [spec.name for spec in specs]
    assert len(set(names)) == len(names), f"{owner}: a parameter name is given twice: {names}"
    for spec in specs:
        try:
            spec.check(spec.default, owner)
        except InvalidParameterError as exc:
            raise AssertionError(f"{owner}: the default of '{spec.name}' is not valid: {exc}") from None
        for value in _out_of_range(spec):
            try:
                resolve_parameters(specs, {spec.name: value}, owner)
            except InvalidParameterError as exc:
                text = str(exc)
                assert f"'{spec.name}'" in text and text.count(owner) == 1, (
                    f"{owner}: refusing {spec.name}={value!r} should name the parameter and the owner once: "
                    f"{text}"
                )
            else:
                raise AssertionError(f"{owner}: parameter '{spec.name}' accepted the invalid value {value!r}")
    try:
        resolve_parameters(specs, {"no_such_parameter_x": 1}, owner)
    except InvalidParameterError:
        pass
    else:  # pragma: no cover - resolve_parameters always refuses unknown keys
        raise AssertionError(f"{owner}: an unknown parameter was accepted")


def _rollout(env: Any, seed: int, actions: np.ndarray, required: tuple[str, ...]) -> list[Any]:
    obs, _ = env.reset(seed=seed)
    readers = capabilities_of(env).signal_readers()
    trace = [np.asarray(obs, float).copy()]
    for action in actions:
        obs, reward, _, _, step_info = env.step(action)
        signals = step_info[SIGNALS_KEY]
        trace += [
            np.asarray(obs, float).copy(),
            float(reward),
            *(np.asarray(signals[k], float).copy() for k in required),
            *(np.array(read(), float) for read in readers.values()),
        ]
    return trace


@dataclass(frozen=True)
class AgentCheck:
    """What :func:`check_agent` checked.

    Attributes:
        capabilities: the capabilities the agent offers (class names).
        episode_steps: the env's episode length (``env.spec.max_episode_steps``), or ``None``.
        render: ``"checked"``, ``"not offered"``, ``"not checked"`` (``render=False``) or
            ``"skipped: <why>"`` (no renderer works on this machine).
    """

    capabilities: tuple[str, ...]
    episode_steps: int | None
    render: str


def _close(a: Any, b: Any, what: str, owner: str, atol: float = 1e-9) -> None:
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape and np.allclose(a, b, rtol=1e-9, atol=atol), (
        f"{owner}: {what}: {a} differs from {b}"
    )


def _check_tracked(
    owner: str, tracked: Any, signals: Mapping[str, Any] | None, info: AgentInfo
) -> np.ndarray:
    """One state of a TrackedPoint: shapes, finiteness, the task_error sign; its task coordinates (E,)."""
    from synbench.capabilities import TrackedPoint

    position, target = np.asarray(tracked.position(), float), np.asarray(tracked.target(), float)
    assert position.shape == target.shape == (3,), (
        f"{owner}: TrackedPoint.position() and target() must have shape (3,), got {position.shape} and "
        f"{target.shape}"
    )
    assert np.all(np.isfinite(position)) and np.all(np.isfinite(target)), f"{owner}: TrackedPoint not finite"
    if signals is not None:
        if info.performance == "tracking_rms" and np.shape(signals.get("task_error")) == (3,):
            _close(
                signals["task_error"], position - target, "task_error is not tracked point − target", owner
            )
        for name, attribute in TrackedPoint.signals.items():
            if name in signals:  # an env may report them itself too: they must agree
                _close(signals[name], getattr(tracked, attribute)(), f"the info signal '{name}'", owner)
    return position[list(tracked.task_axes)]


def _check_actuated(owner: str, actuated: Any, signals: Mapping[str, Any] | None) -> np.ndarray:
    """One state of ActuatedJoints: positions and velocities are the signals, ctrl is in range; (J,)."""
    q, qd = np.asarray(actuated.positions(), float), np.asarray(actuated.velocities(), float)
    if signals is not None:
        _close(q, signals["qpos"], "ActuatedJoints.positions() is not the qpos signal", owner)
        if "actuator_velocity" in signals:  # unless declared unavailable
            _close(qd, signals["actuator_velocity"], "ActuatedJoints.velocities() is not the signal", owner)
        ctrl = np.asarray(signals["ctrl"], float)
        assert np.all(ctrl >= actuated.ctrl_low - 1e-9) and np.all(ctrl <= actuated.ctrl_high + 1e-9), (
            f"{owner}: the ctrl signal {ctrl} lies outside ActuatedJoints' ctrl range [{actuated.ctrl_low}, "
            f"{actuated.ctrl_high}]: it must be the clamped control"
        )
    return q


def _check_handles(owner: str, handles: Any, actuated: Any, tracked: Any) -> None:
    """MujocoModel's handles agree with ActuatedJoints and TrackedPoint."""
    data = handles.data
    _close(
        np.asarray(data.qpos)[handles.actuated_qpos_index], actuated.positions(), "MujocoModel qpos", owner
    )
    _close(
        np.asarray(data.qvel)[handles.actuated_dof_index], actuated.velocities(), "MujocoModel qvel", owner
    )
    _close(
        handles.actuator_gear, actuated.gear, "MujocoModel.actuator_gear is not ActuatedJoints.gear", owner
    )
    if tracked is not None and handles.tracked_site_id is not None:
        site = np.asarray(data.site_xpos)[handles.tracked_site_id]
        _close(site, tracked.position(), "MujocoModel's tracked site is not TrackedPoint.position()", owner)


def _check_capabilities(
    owner: str, env: Any, info: AgentInfo, actions: np.ndarray, tolerance: float
) -> tuple[str, ...]:
    """Every offered capability well-formed and consistent with the signals; the Jacobian against motion."""
    from synbench.capabilities import ActuatedJoints, MujocoModel, TaskJacobian, TrackedPoint

    joints = len(info.actuator_names)
    env.reset(seed=11)
    caps = capabilities_of(env)
    tracked, task, actuated, handles = (
        caps.get(k) for k in (TrackedPoint, TaskJacobian, ActuatedJoints, MujocoModel)
    )
    if info.tracked_site is not None and tracked is None:  # a synbench 0.1 agent: pd still drives it
        warn_deprecated(
            f"{owner}: AgentInfo.tracked_site is {info.tracked_site!r} but the env offers no TrackedPoint; "
            "offer the capabilities (docs/plugins.md#trackedpoint) instead of the old attributes",
            "0.3",
            stacklevel=4,
        )
    assert task is None or actuated is not None, (
        f"{owner}: TaskJacobian is checked with ActuatedJoints, not offered"
    )
    assert handles is None or actuated is not None, f"{owner}: MujocoModel needs ActuatedJoints, not offered"
    for name in ("gear", "ctrl_low", "ctrl_high") if actuated is not None else ():
        shape = getattr(actuated, name).shape
        assert shape == (joints,), f"{owner}: ActuatedJoints.{name} has shape {shape}, expected ({joints},)"
    points, jacobians, angles = [], [], []
    signals = None
    for t in range(len(actions) + 1):
        if t:
            signals = env.step(actions[t - 1])[4][SIGNALS_KEY]
        if tracked is not None:
            points.append(_check_tracked(owner, tracked, signals, info))
        if actuated is not None:
            angles.append(_check_actuated(owner, actuated, signals))
        if handles is not None:
            _check_handles(owner, handles, actuated, tracked)
        if task is not None:
            jacobian, expected = np.asarray(task.jacobian(), float), (len(tracked.task_axes), joints)
            assert jacobian.shape == expected and np.all(np.isfinite(jacobian)), (
                f"{owner}: TaskJacobian.jacobian() must be finite, shape {expected} (E = len(task_axes), J); "
                f"got {jacobian.shape}"
            )
            jacobians.append(jacobian)
    if task is not None:
        _check_jacobian(owner, np.array(points), np.array(jacobians), np.array(angles), tolerance)
    return caps.names()


def _check_jacobian(
    owner: str, points: np.ndarray, jacobians: np.ndarray, angles: np.ndarray, tolerance: float
) -> None:
    """Δp ≈ ½(J_t + J_{t+1})·Δq over every step (a finite difference along the rollout: sign and columns).

    points (T+1, E), jacobians (T+1, E, J), angles (T+1, J). The trapezoid is second-order accurate, so on
    a smooth rollout the residual is a small fraction of the motion; a wrong sign gives twice the motion.
    """
    moved = np.diff(points, axis=0)
    predicted = np.einsum("tej,tj->te", 0.5 * (jacobians[1:] + jacobians[:-1]), np.diff(angles, axis=0))
    motion = float(np.linalg.norm(moved, axis=1).sum())
    residual = float(np.linalg.norm(moved - predicted, axis=1).sum())
    assert motion > 0, (
        f"{owner}: the tracked point did not move in the checked rollout, so TaskJacobian is unchecked"
    )
    assert residual <= tolerance * motion, (
        f"{owner}: TaskJacobian does not predict the tracked point's motion: Σ‖Δp − J·Δq‖ = {residual:.3g} m "
        f"against Σ‖Δp‖ = {motion:.3g} m (tolerance {tolerance:g}); check its sign, rows (task_axes) and "
        "columns (actuated joints in action order)"
    )


def _check_start_spread(owner: str, env: Any) -> None:
    """A :class:`~synbench.capabilities.StartSpread` scales reset offsets linearly; 1 leaves them alone."""
    from synbench.capabilities import StartSpread

    spread = capabilities_of(env).get(StartSpread)
    if spread is None:
        return

    def start(factor: float) -> np.ndarray:
        spread.set_scale(factor)
        return np.asarray(env.reset(seed=5)[1][SIGNALS_KEY]["qpos"], dtype=float)

    try:
        own = start(1.0)
        nominal, double = start(0.0), start(2.0)
        assert not np.allclose(own, nominal), (
            f"{owner}: StartSpread offered but the reset state does not vary (factor 1 equals factor 0)"
        )
        assert np.allclose(double - nominal, 2.0 * (own - nominal), rtol=1e-9, atol=1e-12), (
            f"{owner}: StartSpread.set_scale(2) must double every reset offset of the joint angles"
        )
        assert np.array_equal(start(1.0), own), (
            f"{owner}: StartSpread.set_scale(1) must restore the own spread"
        )
    finally:
        spread.set_scale(1.0)


def _check_truncation(owner: str, env: Any, limit: int, joints: int) -> None:
    """The env ends its episode (``truncated``) exactly at its declared length, and not before."""
    env.reset(seed=5)
    for t in range(1, limit + 1):
        _, _, terminated, truncated, _ = env.step(np.zeros(joints))
        if terminated:
            return  # ended by the task itself: the collector stops there too
        assert not truncated or t == limit, (
            f"{owner}: the env truncated the episode at step {t}, before its max_episode_steps = {limit}"
        )
    assert truncated, (
        f"{owner}: env.spec.max_episode_steps is {limit} but the env did not truncate at step {limit}; make "
        "it through gymnasium.make (TimeLimit) or report truncated itself"
    )


def _check_render(owner: str, agent: Any, resolved: Mapping[str, Any], env: Any, actions: np.ndarray) -> str:
    """A render env gives (height, width, 3) uint8 frames and replays ``make_env``'s physics exactly."""
    from synbench.capabilities import RenderEnv
    from synbench.errors import DependencyNotInstalled

    caps = capabilities_of(agent)
    if RenderEnv not in caps:
        return "not offered"
    try:
        render_env = caps[RenderEnv].make(resolved, width=32, height=24)
    except DependencyNotInstalled as exc:
        warnings.warn(f"{owner}: render env not checked: {exc}", stacklevel=3)
        return f"skipped: {exc}"
    try:
        render_env.reset(seed=13)
        frame = np.asarray(render_env.render())
        assert frame.shape == (24, 32, 3) and frame.dtype == np.uint8, (
            f"{owner}: make_render_env(width=32, height=24).render() must give (24, 32, 3) uint8, got "
            f"{frame.shape} {frame.dtype}"
        )
        env.reset(seed=13)
        for action in actions[:5]:
            replayed = render_env.step(action)[4][SIGNALS_KEY]["qpos"]
            original = env.step(action)[4][SIGNALS_KEY]["qpos"]
            assert np.array_equal(replayed, original), (
                f"{owner}: the render env's physics differs from make_env's (qpos {replayed} vs {original}), "
                "so synbench render would not replay stored rollouts"
            )
    finally:
        render_env.close()
    return "checked"


def check_agent(
    agent: Any,
    params: Mapping[str, Any] | None = None,
    steps: int = 20,
    *,
    jacobian_tolerance: float = 0.05,
    truncation: bool = True,
    render: bool = True,
) -> AgentCheck:
    """Conformance check for an agent plugin, for its authors' own tests (docs/plugins.md, "Testing").

    Checks:

    - **parameters**: names unique, every default valid, a value outside each parameter's choices or
      limits (and one of the wrong type) refused with an :class:`~synbench.errors.InvalidParameterError`
      naming the parameter and the agent once; ``params`` resolve;
    - **info**: actuator and joint names, dt, window, performance kind, joint pairs; the action dimension
      matches ``actuator_names``;
    - **signals** (:data:`synbench.signals.SIGNALS`): every required one after every step, finite, shaped
      (and those declared in ``AgentInfo.unavailable_signals`` not reported);
      ``task_error`` where the performance is an error, equal to tracked point − target where the env
      offers a :class:`~synbench.capabilities.TrackedPoint`; ``task_score`` where the performance is a
      success rate, a score or a cost;
    - **capabilities** (:mod:`synbench.capabilities`): well-formed (shapes, finiteness, task axes) and
      consistent with the signals (``ActuatedJoints`` positions and velocities are ``qpos`` and
      ``actuator_velocity``, ``ctrl`` inside its ctrl range, ``MujocoModel`` handles agree); the
      ``TaskJacobian`` against a finite difference along a rollout, Δp ≈ ½(J_t + J_{t+1})·Δq (its sign,
      rows and columns), within ``jacobian_tolerance`` of the motion; a ``StartSpread`` scales the reset
      offsets of the joint angles linearly (factor 2 doubles them, 1 restores the agent's own);
    - **truncation**: an env with an episode length (``env.spec.max_episode_steps``) truncates exactly there;
    - **render env**, if offered: frames of the asked size, and the same physics as ``make_env``'s (skipped
      with a warning where no renderer works on this machine);
    - **determinism**: a reset with the same seed reproduces a rollout exactly (capability signals
      included), another seed changes it.

    Args:
        agent: an object following :class:`synbench.api.Agent`.
        params: parameter values to check (defaults where omitted).
        steps: env steps per checked rollout.
        jacobian_tolerance: largest Σ‖Δp − J̄·Δq‖ / Σ‖Δp‖ accepted.
        truncation: step the env to its episode length (``False`` skips it, e.g. for the other parameter
            sets of an agent already checked once).
        render: check the render env if offered (``False`` skips it; building a renderer takes a while).

    Returns:
        What was checked (:class:`AgentCheck`).

    Raises:
        AssertionError: with a message naming what is wrong.
        InvalidParameterError: ``params`` are not valid.
    """
    owner = f"agent '{agent.name}'"
    _check_parameters(agent)
    resolved = resolve_parameters(agent.parameters(), params or {}, owner)
    info = agent.info(resolved)
    _check_info(agent, info)
    check_agent_signals(agent, resolved, steps=min(steps, 5))
    env = agent.make_env(resolved)
    try:
        joints = len(info.actuator_names)
        _, step_info = env.reset(seed=3)[0], env.step(np.zeros(joints))[4]
        needs = {"tracking_rms": "task_error", "height_rms": "task_error"}
        needs.update(dict.fromkeys(TASK_SCORE_KINDS, "task_score"))
        if info.performance in needs:
            assert needs[info.performance] in step_info[SIGNALS_KEY], (
                f"{owner}: performance '{info.performance}' needs a '{needs[info.performance]}' signal"
            )
        low, high = np.asarray(env.action_space.low, float), np.asarray(env.action_space.high, float)
        unit = np.random.default_rng(0).uniform(-1.0, 1.0, size=(steps, joints))
        bounded = np.isfinite(low) & np.isfinite(high)
        middle, half = np.where(bounded, (low + high) / 2, 0.0), np.where(bounded, (high - low) / 2, 1.0)
        actions = middle + unit * half
        # gentler actions for the finite difference: small steps keep the trapezoid rule accurate
        names = _check_capabilities(owner, env, info, middle + 0.3 * unit * half, jacobian_tolerance)
        _check_start_spread(owner, env)
        required = tuple(k for k in REQUIRED_SIGNALS if k not in info.unavailable_signals)
        first, second = _rollout(env, 7, actions, required), _rollout(env, 7, actions, required)
        for a, b in zip(first, second, strict=True):
            assert np.array_equal(a, b), f"{owner}: the same seed gave a different rollout"
        other = _rollout(env, 8, actions, required)
        assert not all(np.array_equal(a, b) for a, b in zip(first, other, strict=True)), (
            f"{owner}: different seeds gave identical rollouts (is reset seeding ignored?)"
        )
        limit = episode_limit(env)
        if truncation and limit is not None:
            _check_truncation(owner, env, limit, joints)
        rendered = _check_render(owner, agent, resolved, env, actions) if render else "not checked"
    finally:
        env.close()
    return AgentCheck(names, limit, rendered)
