"""Rollout collection: R rollouts of T steps of one policy on separate, seeded envs.

Two ways, with the same records:

- **one after another** (the default): rollout r resets the evaluation env with ``seed + r`` and calls
  ``policy.act`` once per step;
- **in lockstep** (``evaluation.batched_rollouts = true``, for a policy with ``act_batch``): R envs, reset
  with the same seeds, step together, with one batched policy call per step for all R rollouts (row b is
  rollout b), until the first of them ends — every rollout is cut to the shortest anyway. A policy whose
  ``act_batch`` maps each row as ``act`` maps it (numpy controllers, for example) gives bit-identical
  rollouts; a neural network usually does not, because a batched matrix product rounds differently from
  R single-row ones (measured for a torch MLP: up to 6e-8 in float32 actions), which a chaotic
  simulation can amplify. That is why lockstep is opt-in and changes a cell's id.

Both ways honour ``evaluation.variability`` (:mod:`synbench.variability`) identically: rollout r draws
every random number of its motor noise or action sampling from its own Generator
(:func:`synbench.variability.rollout_generator` of its reset seed), in the same order in both modes, and
a start-state spread is set on every evaluation env before its first reset. With ``none`` nothing is drawn
and nothing is set: the rollouts are those of synbench 0.1.

Both ways tell a policy which rollout starts where it asks (:class:`synbench.api.Policy`): its
``start_rollout`` hook gets each rollout's :class:`~synbench.api.RolloutStart` (index, reset seed, env)
after the reset and before the first action; a policy with only the older ``observe_env`` gets the env.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from synbench.api import OPTIONAL_SIGNALS, REQUIRED_SIGNALS, SIGNALS_KEY, Policy, RolloutStart
from synbench.capabilities import StartSpread, capabilities_of, require
from synbench.errors import SynbenchError
from synbench.rollout import RolloutBatch
from synbench.variability import (
    NO_VARIABILITY,
    NOISE_KINDS,
    Variability,
    applied_action,
    rollout_generator,
)


class _Recorder:
    """The per-step records of one rollout (lists of arrays, stacked by :meth:`RolloutCollector.collect`).

    ``readers`` are the env's capability signals (:meth:`synbench.capabilities.Capabilities.signal_readers`):
    each is called after every step and recorded under its signal name, in place of any value the env's
    info holds under that name.
    """

    def __init__(
        self,
        reset_info: dict[str, Any],
        readers: dict[str, Callable[[], Any]],
        required: tuple[str, ...],
        applied: bool = False,
    ) -> None:
        self.reset_qpos = reset_info.get(SIGNALS_KEY, {}).get("qpos")
        self.readers, self.required = readers, required
        keys = ("action", *(("applied_action",) if applied else ()), "reward", *required)
        self.record: dict[str, list[Any]] = {k: [] for k in keys}
        self.optional: dict[str, list[Any]] = {}

    def add(
        self, action: np.ndarray, reward: float, info: dict[str, Any], applied: np.ndarray | None = None
    ) -> None:
        signals = info[SIGNALS_KEY]
        # qpos index 0 is the reset state (or the first state); a missing qpos is named below
        if "qpos" in self.record and not self.record["qpos"] and "qpos" in signals:
            self.record["qpos"].append(signals["qpos"] if self.reset_qpos is None else self.reset_qpos)
        self.record["action"].append(action)
        if applied is not None:
            self.record["applied_action"].append(applied)
        self.record["reward"].append(float(reward))
        for key in self.required:
            if key not in signals:
                reported = ", ".join(sorted(signals)) or "nothing"
                raise SynbenchError(
                    f"the env reported no '{key}' signal after a step (info['{SIGNALS_KEY}'] has "
                    f"{reported}); an agent that cannot measure it declares it in "
                    "AgentInfo.unavailable_signals (docs/plugins.md#signals)"
                )
            self.record[key].append(signals[key])
        for key in OPTIONAL_SIGNALS:
            if key in signals and key not in self.readers:
                self.optional.setdefault(key, []).append(signals[key])
        for key, read in self.readers.items():
            self.optional.setdefault(key, []).append(np.array(read(), dtype=np.float64))

    def result(self) -> dict[str, list[Any]]:
        return {**self.record, **self.optional}


def _hook(policy: Any, name: str) -> Callable[..., Any] | None:
    """The policy's optional hook ``name`` (api.Policy), or ``None`` where it has none."""
    hook = getattr(policy, name, None)
    return hook if callable(hook) else None


class RolloutCollector:
    """Collects R rollouts of T steps on its own envs, seeded independently of training.

    Args:
        env: the evaluation env (never used for training).
        rollouts: R.
        steps: T.
        seed: rollout r resets with seed ``seed + r``, so every checkpoint sees the same start states.
        dt: seconds per env step.
        make_env: builds the further R − 1 envs that lockstep collection needs (built once, on first use).
        batched: collect in lockstep when the policy has ``act_batch`` (and, if it has ``observe_env``,
            ``start_rollout`` too).
        unavailable: required signals the agent declared unavailable (``AgentInfo.unavailable_signals``):
            not read, and ``None`` in the batch.
        variability: what makes the rollouts differ (``evaluation.variability``; default: nothing).
    """

    def __init__(
        self,
        env: Any,
        rollouts: int,
        steps: int,
        seed: int,
        dt: float,
        make_env: Callable[[], Any] | None = None,
        batched: bool = False,
        unavailable: tuple[str, ...] = (),
        variability: Variability = NO_VARIABILITY,
    ) -> None:
        self.env, self.rollouts, self.steps, self.seed, self.dt = env, rollouts, steps, seed, dt
        self.make_env, self.batched = make_env, batched
        self.unavailable = tuple(unavailable)
        self.required = tuple(k for k in REQUIRED_SIGNALS if k not in self.unavailable)
        self.variability = variability
        self._extra_envs: list[Any] = []
        self._signal_readers: dict[int, dict[str, Callable[[], Any]]] = {}
        self._spread_set: set[int] = set()

    def collect(self, policy: Policy) -> RolloutBatch:
        """Run the rollouts and stack them.

        Each rollout ends after ``steps`` steps or where the env ends it (``terminated`` or ``truncated``,
        e.g. Gymnasium's ``TimeLimit``); if any ends early, all are cut to the shortest length, keeping
        their first steps (docs/metrics.md, "Window").
        """
        if self.variability.kind == "policy_sampling" and not callable(getattr(policy, "sample", None)):
            raise SynbenchError(
                "evaluation.variability kind 'policy_sampling' needs a policy with sample(observation, rng, "
                f"scale) (synbench.StochasticPolicy), but this checkpoint's {type(policy).__name__} has "
                "none; an algorithm declares stochastic_policy = True only when its policies have it"
            )
        if self.uses_lockstep(policy):
            records = self._lockstep(policy)
        else:
            records = [self._one(policy, r) for r in range(self.rollouts)]
        shortest = min(len(rec["reward"]) for rec in records)
        if shortest < 2:
            raise SynbenchError(
                f"evaluation rollouts ended (terminated or truncated) after {shortest} step(s); synergy "
                "metrics need rollouts of at least 2 steps"
            )
        stacked = {
            key: np.stack([np.asarray(rec[key][: shortest + (key == "qpos")]) for rec in records])
            for key in records[0]
        }
        return RolloutBatch(dt=self.dt, **stacked, **dict.fromkeys(self.unavailable))

    def uses_lockstep(self, policy: Policy) -> bool:
        """Whether :meth:`collect` runs ``policy`` in lockstep (batched, with ``act_batch``)."""
        batch_method = "sample_batch" if self.variability.kind == "policy_sampling" else "act_batch"
        return (
            self.batched
            and self.make_env is not None
            and callable(getattr(policy, batch_method, None))
            # a controller with only observe_env reads one env at a time; start_rollout names each one
            and (getattr(policy, "observe_env", None) is None or _hook(policy, "start_rollout") is not None)
        )

    def close(self) -> None:
        """Close the envs this collector built (not the one it was given)."""
        for env in self._extra_envs:
            env.close()
        self._extra_envs = []
        self._signal_readers = {}  # ids of closed envs may be reused
        self._spread_set = set()

    def _start(self, policy: Any, index: int, env: Any) -> None:
        """Tell the policy that rollout ``index`` starts on ``env`` (its hooks of api.Policy, if any)."""
        start = _hook(policy, "start_rollout")
        if start is not None:
            start(RolloutStart(index, self.seed + index, env, self.rollouts))
            return
        observe = _hook(policy, "observe_env")
        if observe is not None:  # a model-based controller reads the plant's state (see api.Policy)
            observe(env)

    def _one(self, policy: Any, index: int) -> dict[str, list[Any]]:
        seed = self.seed + index
        self._prepare(self.env)
        obs, reset_info = self.env.reset(seed=seed)
        self._start(policy, index, self.env)
        kind, scale = self.variability.kind, self.variability.scale
        noisy = kind in NOISE_KINDS
        rng = rollout_generator(seed) if noisy or kind == "policy_sampling" else None
        recorder = _Recorder(reset_info, self._readers(self.env), self.required, applied=noisy)
        for _ in range(self.steps):
            if kind == "policy_sampling":
                action = np.asarray(policy.sample(obs, rng, scale), dtype=float)
            else:
                action = np.asarray(policy.act(obs), dtype=float)
            applied = self._noisy(self.env, action, rng) if noisy else None
            obs, reward, terminated, truncated, info = self.env.step(action if applied is None else applied)
            recorder.add(action, reward, info, applied)
            if terminated or truncated:
                break
        return recorder.result()

    def _prepare(self, env: Any) -> None:
        """Set a ``start_spread`` variability's scale on ``env`` (once per env; nothing for other kinds)."""
        if self.variability.kind != "start_spread" or id(env) in self._spread_set:
            return
        spread = require(env, StartSpread, by="evaluation.variability kind 'start_spread'")
        spread.set_scale(float(self.variability.scale or 1.0))
        self._spread_set.add(id(env))

    def _noisy(self, env: Any, action: np.ndarray, rng: Any) -> np.ndarray:
        """A noise kind's applied action: ``action`` plus the rollout's noise, clipped to the range."""
        space = env.action_space
        return applied_action(self.variability, action, space.low, space.high, rng)

    def _readers(self, env: Any) -> dict[str, Callable[[], Any]]:
        """The capability signals of ``env``, looked up once per env."""
        key = id(env)
        if key not in self._signal_readers:
            self._signal_readers[key] = capabilities_of(env).signal_readers()
        return self._signal_readers[key]

    def _lockstep(self, policy: Any) -> list[dict[str, list[Any]]]:
        assert self.make_env is not None
        while len(self._extra_envs) < self.rollouts - 1:
            self._extra_envs.append(self.make_env())
        envs = [self.env, *self._extra_envs[: self.rollouts - 1]]
        kind, scale = self.variability.kind, self.variability.scale
        noisy = kind in NOISE_KINDS
        draws = noisy or kind == "policy_sampling"
        observations, recorders, rngs = [], [], []
        for r, env in enumerate(envs):
            self._prepare(env)
            obs, reset_info = env.reset(seed=self.seed + r)
            observations.append(obs)
            recorders.append(_Recorder(reset_info, self._readers(env), self.required, applied=noisy))
            rngs.append(rollout_generator(self.seed + r) if draws else None)
        for r, env in enumerate(envs):
            self._start(policy, r, env)
        running = list(range(self.rollouts))
        for _ in range(self.steps):
            if len(running) < self.rollouts:
                # a rollout ended: every rollout is cut to the shortest (collect), so the others' further
                # steps would be dropped; stopping here keeps row b of every batch call rollout b
                break
            stacked = np.stack([observations[r] for r in running])
            if kind == "policy_sampling":
                actions = np.asarray(
                    policy.sample_batch(stacked, [rngs[r] for r in running], scale), dtype=float
                )
            else:
                actions = np.asarray(policy.act_batch(stacked), dtype=float)
            still = []
            for r, action in zip(running, actions, strict=True):
                applied = self._noisy(envs[r], action, rngs[r]) if noisy else None
                step_with = action if applied is None else applied
                observations[r], reward, terminated, truncated, info = envs[r].step(step_with)
                recorders[r].add(action, reward, info, applied)
                if not (terminated or truncated):
                    still.append(r)
            running = still
        return [recorder.result() for recorder in recorders]
