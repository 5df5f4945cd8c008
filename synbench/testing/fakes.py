"""Fakes for plugin authors' tests (and synbench's own core tests): no simulator, no ML library.

Their metrics are known in closed form: :class:`FakeAlgorithm` yields a policy whose every joint follows
one shared sinusoid (scaled per joint), so the actions have rank one and every R² equals 1.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from synbench.api import (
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

    spec = None
    """No registered Gymnasium id (``gymnasium.Env.spec`` is ``None`` for an env built directly)."""
    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - gymnasium.Env's class attribute
    render_mode = None

    @property
    def unwrapped(self) -> FakeEnv:
        """The env itself, as a Gymnasium env without wrappers gives it (``env.unwrapped``)."""
        return self

    @property
    def np_random(self) -> np.random.Generator:
        """The env's Generator, seeded by ``reset(seed=...)`` (as ``gymnasium.Env.np_random``)."""
        return self._rng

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
