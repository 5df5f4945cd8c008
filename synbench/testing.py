"""Fakes and conformance checks for plugin authors' tests (and synbench's own core tests).

The fakes need no simulator and no ML library, and their metrics are known in closed form:
:class:`FakeAlgorithm` yields a policy whose every joint follows one shared sinusoid (scaled per
joint), so the actions have rank one and every R² equals 1.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from synbench.api import (
    OPTIONAL_SIGNALS,
    REQUIRED_SIGNALS,
    SIGNALS_KEY,
    AgentInfo,
    ParameterSpec,
    TrainContext,
    WindowSpec,
    resolve_parameters,
)


@dataclass
class BoxSpace:
    """A minimal continuous space (shape, low, high), duck-typed like ``gymnasium.spaces.Box``."""

    low: np.ndarray
    high: np.ndarray

    @property
    def shape(self) -> tuple[int, ...]:
        """The space's shape."""
        return tuple(self.low.shape)

    def sample(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """A uniform sample."""
        rng = rng or np.random.default_rng()
        return rng.uniform(self.low, self.high)


class FakeEnv:
    """A kinematic J-joint "robot": joint velocities equal the action, forward speed is 1 m/s + noise.

    Observation (shape (2 + J,)): [sin(phase), cos(phase), joint angles...], where phase advances by
    ``omega·dt`` per step. Signals follow :data:`synbench.api.SIGNALS_KEY`'s contract, with
    ``actuator_force = gear·ctrl`` and ``work = Σ|force·velocity|·dt``.
    """

    def __init__(self, joints: int = 3, dt: float = 0.05, gear: float = 10.0, omega: float = 2.0) -> None:
        self.joints, self.dt, self.gear, self.omega = joints, dt, gear, omega
        self.action_space = BoxSpace(-np.ones(joints), np.ones(joints))
        self.observation_space = BoxSpace(-np.inf * np.ones(2 + joints), np.inf * np.ones(2 + joints))
        self._rng = np.random.default_rng(0)
        self.t = 0
        self.q = np.zeros(joints)

    def _obs(self) -> np.ndarray:
        phase = self.omega * self.t * self.dt
        return np.concatenate([[np.sin(phase), np.cos(phase)], self.q])

    def reset(
        self, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset to small random angles; returns (obs, info) with the reset joint angles."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.t = 0
        self.q = self._rng.uniform(-0.1, 0.1, self.joints)
        return self._obs(), {SIGNALS_KEY: {"qpos": self.q.copy()}}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Integrate one step; returns (obs, reward, terminated, truncated, info)."""
        ctrl = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        self.q = self.q + ctrl * self.dt
        self.t += 1
        velocity = 1.0 + 0.01 * self._rng.normal()
        force = self.gear * ctrl
        signals = {
            "ctrl": ctrl.copy(),
            "actuator_force": force,
            "actuator_velocity": ctrl.copy(),
            "work": float(np.sum(np.abs(force * ctrl)) * self.dt),
            "qpos": self.q.copy(),
            "forward_velocity": velocity,
        }
        reward = velocity - 0.1 * float(np.sum(ctrl**2))
        return self._obs(), reward, False, False, {SIGNALS_KEY: signals}

    def close(self) -> None:
        """Nothing to release."""


class FakeAgent:
    """An agent around :class:`FakeEnv`, with parameter ``joints`` (1..12)."""

    name = "fake"
    description = "a kinematic fake robot for tests (no simulator)"

    def parameters(self) -> tuple[ParameterSpec, ...]:
        """``joints``: number of actuated joints."""
        return (ParameterSpec("joints", 3, "actuated joints", minimum=1, maximum=12),)

    def info(self, params: Mapping[str, Any]) -> AgentInfo:
        """A running task with a distance window of 2 m from step 5."""
        joints = int(params["joints"])
        names = tuple(f"j{i}" for i in range(joints))
        return AgentInfo(
            name=self.name,
            params=dict(params),
            actuator_names=names,
            joint_names=names,
            dt=0.05,
            performance="distance",
            window=WindowSpec("distance", start=5, distance=2.0),
        )

    def make_env(self, params: Mapping[str, Any]) -> FakeEnv:
        """A new :class:`FakeEnv`."""
        return FakeEnv(joints=int(resolve_parameters(self.parameters(), params, "agent 'fake'")["joints"]))


@dataclass
class ScriptedPolicy:
    """a_j = w_j · sin(phase): every joint follows one sinusoid (rank one), phase read from the obs."""

    weights: np.ndarray

    def act(self, observation: np.ndarray) -> np.ndarray:
        """(2 + J,) observation → (J,) action."""
        return self.weights * observation[0]

    def save(self, path: Path) -> Path | None:
        """Save the weights as ``<path>.npy``."""
        path = Path(path).with_suffix(".npy")
        path.parent.mkdir(parents=True, exist_ok=True)
        np.save(path, self.weights)
        return path


@dataclass
class FakeAlgorithm:
    """Fakes training: steps its env with random actions, hands out ScriptedPolicy checkpoints.

    The policy's weights grow with training progress, so energy rises over checkpoints while the
    synergy (rank one) stays perfect. ``calls`` records the checkpoint steps seen.
    """

    name: str = "fake-algo"
    description: str = "scripted rank-one policies for tests"
    needs_training: bool = True
    calls: list[int] = field(default_factory=list)

    def default_hyperparameters(self) -> dict[str, Any]:
        """``amplitude``: the final weight scale."""
        return {"amplitude": 0.8}

    def resolve_hyperparameters(self, given: Mapping[str, Any]) -> dict[str, Any]:
        """Defaults merged with ``given``; unknown keys are refused."""
        specs = [ParameterSpec("amplitude", 0.8, "final weight scale", minimum=0.0)]
        return resolve_parameters(specs, given, f"algorithm '{self.name}'")

    def incompatibility(self, agent: AgentInfo, env: Any) -> str | None:
        """Needs a continuous action space with a ``shape``."""
        return None if hasattr(env.action_space, "shape") and env.action_space.shape else "needs a Box space"

    def train(self, context: TrainContext) -> None:
        """Step a training env up to each checkpoint and call back."""
        params = self.resolve_hyperparameters(context.hyperparameters)
        env = context.make_env()
        rng = np.random.default_rng(context.seed)
        env.reset(seed=context.seed)
        joints = len(context.agent.actuator_names)
        base = np.linspace(1.0, 0.2, joints)
        done = 0
        for step in context.checkpoints:
            for _ in range(step - done):
                env.step(rng.uniform(-1, 1, joints))
            done = step
            self.calls.append(step)
            progress = step / max(context.total_steps, 1)
            context.on_checkpoint(step, ScriptedPolicy(params["amplitude"] * max(progress, 0.05) * base))


def _check_step_signals(signals: Mapping[str, Any], joints: int) -> None:
    for key in REQUIRED_SIGNALS:
        assert key in signals, f"signal '{key}' missing from info['{SIGNALS_KEY}']"
        value = np.asarray(signals[key], dtype=float)
        assert np.all(np.isfinite(value)), f"signal '{key}' is not finite: {value}"
        expected = () if key in ("work", "forward_velocity") else (joints,)
        assert value.shape == expected, f"signal '{key}' has shape {value.shape}, expected {expected}"
    assert float(signals["work"]) >= 0.0, f"signal 'work' is negative: {signals['work']}"
    for key in OPTIONAL_SIGNALS:
        if key in signals:
            value = np.asarray(signals[key], float)
            assert value.ndim == 1 and np.all(np.isfinite(value)), (
                f"signal '{key}' must be finite, shape (n,)"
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
        _check_step_signals(step_info[SIGNALS_KEY], joints)
    env.close()


def _check_info(agent: Any, info: AgentInfo) -> None:
    joints = len(info.actuator_names)
    assert joints >= 1, f"agent '{agent.name}': actuator_names is empty"
    assert len(info.joint_names) == joints, (
        f"agent '{agent.name}': {len(info.joint_names)} joint_names but {joints} actuator_names"
    )
    assert info.dt > 0, f"agent '{agent.name}': dt must be > 0 s, got {info.dt}"
    assert info.performance in ("distance", "tracking_rms", "height_rms"), (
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


def _rollout(env: Any, seed: int, actions: np.ndarray) -> list[Any]:
    obs, _ = env.reset(seed=seed)
    trace = [np.asarray(obs, float).copy()]
    for action in actions:
        obs, reward, _, _, step_info = env.step(action)
        signals = step_info[SIGNALS_KEY]
        trace += [
            np.asarray(obs, float).copy(),
            float(reward),
            *(np.asarray(signals[k], float).copy() for k in REQUIRED_SIGNALS),
        ]
    return trace


def check_agent(agent: Any, params: Mapping[str, Any] | None = None, steps: int = 20) -> None:
    """Conformance check for an agent plugin, for its authors' own tests.

    Checks: the parameters resolve; ``info`` is consistent (actuator and joint names, dt, window,
    performance kind, joint pairs); the action dimension matches ``actuator_names``; every step reports
    the required signals, finite and shaped (and ``task_error`` where the performance is an error);
    a reset with the same seed reproduces the same rollout exactly, and another seed changes it.

    Args:
        agent: an object following :class:`synbench.api.Agent`.
        params: parameter values to check (defaults where omitted).
        steps: env steps per checked rollout.

    Raises:
        AssertionError: with a message naming what is wrong.
    """
    resolved = resolve_parameters(agent.parameters(), params or {}, f"agent '{agent.name}'")
    info = agent.info(resolved)
    _check_info(agent, info)
    check_agent_signals(agent, resolved, steps=min(steps, 5))
    env = agent.make_env(resolved)
    joints = len(info.actuator_names)
    _, step_info = env.reset(seed=3)[0], env.step(np.zeros(joints))[4]
    if info.performance != "distance":
        assert "task_error" in step_info[SIGNALS_KEY], (
            f"agent '{agent.name}': performance '{info.performance}' needs a 'task_error' signal"
        )
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(steps, joints))
    first, second = _rollout(env, 7, actions), _rollout(env, 7, actions)
    for a, b in zip(first, second, strict=True):
        assert np.array_equal(a, b), f"agent '{agent.name}': the same seed gave a different rollout"
    other = _rollout(env, 8, actions)
    assert not all(np.array_equal(a, b) for a, b in zip(first, other, strict=True)), (
        f"agent '{agent.name}': different seeds gave identical rollouts (is reset seeding ignored?)"
    )
    env.close()


def check_algorithm(
    algorithm: Any,
    agent: Any | None = None,
    params: Mapping[str, Any] | None = None,
    checkpoints: tuple[int, ...] = (100, 200),
    hyperparameters: Mapping[str, Any] | None = None,
    workdir: Path | None = None,
) -> list[int]:
    """Conformance check for an algorithm plugin, for its authors' own tests.

    Trains ``algorithm`` on ``agent`` (default :class:`FakeAgent`) for ``checkpoints[-1]`` env steps and
    checks: hyperparameters resolve and unknown ones are refused; ``on_checkpoint`` is called exactly at
    the requested env steps (once, at step 0, for an algorithm with ``needs_training = False``); every
    policy returns, deterministically, a finite action of shape (A,) inside the action bounds.

    Args:
        algorithm: an object following :class:`synbench.api.Algorithm`.
        agent: the agent to train on (a real one for algorithms that need Gymnasium spaces).
        params: the agent's parameters.
        checkpoints: the schedule, in env steps.
        hyperparameters: overrides of the algorithm's defaults (e.g. a small ``learning_starts``).
        workdir: scratch directory (a temporary one by default).

    Returns:
        The env steps at which the algorithm called back.

    Raises:
        AssertionError: with a message naming what is wrong.
    """
    import tempfile

    from synbench.errors import InvalidParameterError

    agent = agent or FakeAgent()
    resolved = resolve_parameters(agent.parameters(), params or {}, f"agent '{agent.name}'")
    info = agent.info(resolved)
    hyper = algorithm.resolve_hyperparameters(dict(hyperparameters or {}))
    try:
        algorithm.resolve_hyperparameters({"no_such_hyperparameter_x": 1})
    except InvalidParameterError:
        pass
    else:
        raise AssertionError(f"algorithm '{algorithm.name}' accepted an unknown hyperparameter")
    probe = agent.make_env(resolved)
    reason = algorithm.incompatibility(info, probe)
    assert reason is None, f"algorithm '{algorithm.name}' says it cannot drive agent '{agent.name}': {reason}"
    low, high = np.asarray(probe.action_space.low, float), np.asarray(probe.action_space.high, float)
    probe_states = [np.asarray(probe.reset(seed=s)[0]) for s in (0, 1)]
    schedule = tuple(checkpoints) if algorithm.needs_training else (0,)
    seen: list[int] = []

    def on_checkpoint(step: int, policy: Any) -> None:
        seen.append(int(step))
        for seed, obs in zip((0, 1), probe_states, strict=True):
            probe.reset(seed=seed)
            if hasattr(policy, "observe_env"):
                policy.observe_env(probe)
            action = np.asarray(policy.act(obs), dtype=float)
            where = f"algorithm '{algorithm.name}', checkpoint at {step} env steps"
            assert action.shape == low.shape, (
                f"{where}: policy returned shape {action.shape}, expected {low.shape}"
            )
            assert np.all(np.isfinite(action)), f"{where}: policy returned a non-finite action {action}"
            assert np.all(action >= low - 1e-6) and np.all(action <= high + 1e-6), (
                f"{where}: policy returned {action} outside the action bounds [{low}, {high}]"
            )
            again = np.asarray(policy.act(obs), dtype=float)
            assert np.array_equal(action, again), f"{where}: policy is not deterministic"

    with tempfile.TemporaryDirectory() as tmp:
        context = TrainContext(
            make_env=lambda: agent.make_env(resolved),
            agent=info,
            total_steps=schedule[-1],
            checkpoints=schedule,
            seed=0,
            hyperparameters=hyper,
            workdir=Path(workdir or tmp),
            num_threads=1,
            on_checkpoint=on_checkpoint,
        )
        try:
            algorithm.train(context)
        finally:
            probe.close()
    assert seen == list(schedule), (
        f"algorithm '{algorithm.name}' called back at env steps {seen}, "
        f"but the schedule asked for {list(schedule)}"
    )
    return seen
