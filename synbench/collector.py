"""Rollout collection: R deterministic rollouts of T steps of one policy on a separate, seeded env."""

from __future__ import annotations

from typing import Any

import numpy as np

from synbench.api import REQUIRED_SIGNALS, SIGNALS_KEY, Policy
from synbench.errors import SynbenchError
from synbench.rollout import RolloutBatch


class RolloutCollector:
    """Collects R deterministic rollouts of T steps on its own env, seeded independently of training.

    Args:
        env: the evaluation env (never used for training).
        rollouts: R.
        steps: T.
        seed: rollout r resets with seed ``seed + r``, so every checkpoint sees the same start states.
        dt: seconds per env step.
    """

    def __init__(self, env: Any, rollouts: int, steps: int, seed: int, dt: float) -> None:
        self.env, self.rollouts, self.steps, self.seed, self.dt = env, rollouts, steps, seed, dt

    def collect(self, policy: Policy) -> RolloutBatch:
        """Run the rollouts; if any terminates early, all are cut to the shortest length."""
        records = [self._one(policy, self.seed + r) for r in range(self.rollouts)]
        shortest = min(len(rec["reward"]) for rec in records)
        if shortest < 2:
            raise SynbenchError(
                f"evaluation rollouts terminated after {shortest} step(s); synergy metrics "
                f"need rollouts of at least 2 steps"
            )
        stacked = {
            key: np.stack([np.asarray(rec[key][: shortest + (key == "qpos")]) for rec in records])
            for key in records[0]
        }
        return RolloutBatch(dt=self.dt, **stacked)

    def _one(self, policy: Policy, seed: int) -> dict[str, list[Any]]:
        obs, reset_info = self.env.reset(seed=seed)
        observe = getattr(policy, "observe_env", None)
        if observe is not None:  # a model-based controller reads the plant's state (see api.Policy)
            observe(self.env)
        record: dict[str, list[Any]] = {k: [] for k in ("action", "reward", *REQUIRED_SIGNALS)}
        reset_qpos = reset_info.get(SIGNALS_KEY, {}).get("qpos")
        optional: dict[str, list[Any]] = {}
        for _ in range(self.steps):
            action = np.asarray(policy.act(obs), dtype=float)
            obs, reward, terminated, _truncated, info = self.env.step(action)
            signals = info[SIGNALS_KEY]
            if not record["qpos"]:  # index 0 is the reset state (or the first state, if not reported)
                record["qpos"].append(signals["qpos"] if reset_qpos is None else reset_qpos)
            record["action"].append(action)
            record["reward"].append(float(reward))
            for key in REQUIRED_SIGNALS:
                record[key].append(signals[key])
            for key in ("task_error", "contacts"):
                if key in signals:
                    optional.setdefault(key, []).append(signals[key])
            if terminated:
                break
        record.update(optional)
        return record
