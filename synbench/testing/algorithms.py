"""The conformance check of an algorithm plugin: :func:`check_algorithm`."""

from __future__ import annotations

import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from synbench.api import (
    AgentInfo,
    RolloutStart,
    TrainContext,
    resolve_parameters,
)
from synbench.errors import InvalidParameterError
from synbench.testing.fakes import FakeAgent

PURITY_RULE = (
    "act must be a pure function of the observation, the state of the env it observes and the rollout it "
    'was told of (synbench.Policy; docs/plugins.md, "Policies"): no count of its own calls, no clock'
)
"""The rule of the policy contract that :func:`check_algorithm` names when a policy breaks it."""

PROBE_SEEDS = (0, 1)
"""The reset seeds of the probe rollouts (rollout index i resets with ``PROBE_SEEDS[i]``)."""

PROBE_STEPS = 3
"""Env steps each probe rollout takes with the policy's own actions."""


def tell_rollout(policy: Any, index: int, seed: int, env: Any, rollouts: int) -> None:
    """Call the policy's rollout hook as the collector does: ``start_rollout``, else ``observe_env``."""
    start = getattr(policy, "start_rollout", None)
    if callable(start):
        start(RolloutStart(index, seed, env, rollouts))
        return
    observe = getattr(policy, "observe_env", None)
    if callable(observe):
        observe(env)


def _check_action(action: np.ndarray, bounds: tuple[np.ndarray, np.ndarray], where: str) -> None:
    """One action: of shape (A,), finite, inside the action bounds."""
    low, high = bounds
    assert action.shape == low.shape, f"{where}: policy returned shape {action.shape}, expected {low.shape}"
    assert np.all(np.isfinite(action)), f"{where}: policy returned a non-finite action {action}"
    assert np.all(action >= low - 1e-6) and np.all(action <= high + 1e-6), (
        f"{where}: policy returned {action} outside the action bounds [{low}, {high}]"
    )


def _probe_rollout(
    policy: Any, env: Any, index: int, where: str, bounds: tuple[np.ndarray, np.ndarray]
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Reset ``env``, tell the policy, and act for :data:`PROBE_STEPS` steps; each ``act`` is asked twice.

    Returns:
        The observations and the actions of the rollout, step by step.
    """
    seed = PROBE_SEEDS[index]
    obs = np.asarray(env.reset(seed=seed)[0])
    tell_rollout(policy, index, seed, env, len(PROBE_SEEDS))
    observations, actions = [], []
    for step in range(PROBE_STEPS):
        action = np.asarray(policy.act(obs), dtype=float)
        _check_action(action, bounds, where)
        again = np.asarray(policy.act(obs), dtype=float)
        assert np.array_equal(action, again), (
            f"{where}: rollout {index}, step {step}: act returned {action} and then {again} for the same "
            f"observation in the same state: {PURITY_RULE}"
        )
        observations.append(obs)
        actions.append(action)
        obs = np.asarray(env.step(action)[0])
    return observations, actions


def _check_policy(
    algorithm: Any, agent: Any, params: Mapping[str, Any], policy: Any, probe: Any, step: int, bounds: tuple
) -> list[np.ndarray]:
    """The policy contract at one checkpoint (shape, bounds, purity, lockstep); the first observations."""
    where = f"algorithm '{algorithm.name}', checkpoint at {step} env steps"
    low, high = bounds
    firsts, sequences = [], []
    for index in range(len(PROBE_SEEDS)):
        observations, actions = _probe_rollout(policy, probe, index, where, bounds)
        firsts.append(observations[0])
        sequences.append(actions)
    for index in range(len(PROBE_SEEDS)):  # the same rollout again: nothing of the earlier calls remains
        _, replayed = _probe_rollout(policy, probe, index, where, bounds)
        for t, (first, second) in enumerate(zip(sequences[index], replayed, strict=True)):
            assert np.array_equal(first, second), (
                f"{where}: rollout {index} started again acts differently at step {t} ({first}, then "
                f"{second}): {PURITY_RULE}"
            )
    _check_lockstep(policy, agent, params, where, sequences)
    if getattr(algorithm, "stochastic_policy", False):
        for index, obs in enumerate(firsts):
            probe.reset(seed=PROBE_SEEDS[index])
            tell_rollout(policy, index, PROBE_SEEDS[index], probe, len(PROBE_SEEDS))
            _check_sampling(where, policy, obs, sequences[index][0], low, high)
    return firsts


def _check_lockstep(
    policy: Any, agent: Any, params: Mapping[str, Any], where: str, sequences: list[list[np.ndarray]]
) -> None:
    """``act_batch`` of a policy the collector would run in lockstep: row b acts as rollout b's ``act``.

    The probe rollouts are run again in lockstep, on one env each, for :data:`PROBE_STEPS` steps; every
    row must match the action ``act`` gave that rollout at that step (within 1e-5).
    """
    batch = getattr(policy, "act_batch", None)
    if not callable(batch):
        return
    observes_only = not callable(getattr(policy, "start_rollout", None))
    if observes_only and callable(getattr(policy, "observe_env", None)):
        return  # collected one rollout after the other (api.Policy)
    envs = [agent.make_env(params) for _ in PROBE_SEEDS]
    try:
        observations = [
            np.asarray(env.reset(seed=seed)[0]) for env, seed in zip(envs, PROBE_SEEDS, strict=True)
        ]
        for index, env in enumerate(envs):
            tell_rollout(policy, index, PROBE_SEEDS[index], env, len(PROBE_SEEDS))
        for step in range(PROBE_STEPS):
            rows = np.asarray(batch(np.stack(observations)), dtype=float)
            assert rows.shape == (len(PROBE_SEEDS), *sequences[0][0].shape), (
                f"{where}: act_batch gave shape {rows.shape}"
            )
            for index, row in enumerate(rows):
                first = sequences[index][step]
                assert np.allclose(row, first, rtol=0.0, atol=1e-5), (
                    f"{where}: act_batch row {index} is {row} at step {step}, but rollout {index}'s act gave "
                    f"{first}: row b must act as act does for rollout b (lockstep collection, "
                    "evaluation.batched_rollouts)"
                )
                observations[index] = np.asarray(envs[index].step(row)[0])
    finally:
        for env in envs:
            env.close()


def _check_reload(
    algorithm: Any,
    info: AgentInfo,
    env: Any,
    hyper: Mapping[str, Any],
    step: int,
    policy: Any,
    states: list[np.ndarray],
    scratch: Path,
) -> None:
    """A checkpoint saved and loaded back with ``load_policy`` acts as the checkpoint did."""
    where = f"algorithm '{algorithm.name}', checkpoint at {step} env steps"
    suffixes = tuple(getattr(algorithm, "model_suffixes", ()))
    assert suffixes, f"algorithm '{algorithm.name}' has load_policy but no model_suffixes"
    saved = policy.save(scratch / f"{step}")
    if saved is None:
        return
    saved = Path(saved)
    assert saved.suffix in suffixes, (
        f"{where}: saved {saved.name}, not a file of its model_suffixes {suffixes}"
    )
    claims = getattr(algorithm, "claims_model_file", None)
    assert claims is None or claims(saved), f"{where}: claims_model_file does not claim its own file"
    loaded = algorithm.load_policy(saved, info, env, dict(hyper), num_threads=1)
    recorded = getattr(loaded, "step", None)
    assert recorded is None or recorded == step, (
        f"{where}: the loaded file records step {recorded}, not {step}"
    )
    for index, obs in enumerate(states):
        env.reset(seed=PROBE_SEEDS[index])
        tell_rollout(policy, index, PROBE_SEEDS[index], env, len(PROBE_SEEDS))
        tell_rollout(loaded, index, PROBE_SEEDS[index], env, len(PROBE_SEEDS))
        a, b = np.asarray(policy.act(obs), float), np.asarray(loaded.act(obs), float)
        assert np.allclose(a, b, rtol=0.0, atol=1e-6), (
            f"{where}: the policy loaded from {saved.name} acts differently: {b} instead of {a}"
        )


def _check_sampling(
    where: str, policy: Any, obs: np.ndarray, action: np.ndarray, low: np.ndarray, high: np.ndarray
) -> None:
    """A :class:`~synbench.api.StochasticPolicy`: seeded, in bounds, varying, tending to ``act``."""
    assert callable(getattr(policy, "sample", None)), (
        f"{where}: the algorithm declares stochastic_policy but its policy has no sample(observation, rng, "
        "scale)"
    )

    def draw(seed: int, scale: float = 1.0) -> np.ndarray:
        return np.asarray(policy.sample(obs, np.random.default_rng(seed), scale), dtype=float)

    first = draw(0)
    assert first.shape == low.shape and np.all(np.isfinite(first)), f"{where}: sample() gave {first}"
    assert np.all(first >= low - 1e-6) and np.all(first <= high + 1e-6), (
        f"{where}: sample() returned {first} outside the action bounds [{low}, {high}]"
    )
    assert np.array_equal(first, draw(0)), f"{where}: sample() with the same rng seed differs (global RNG?)"
    assert not np.array_equal(first, draw(1)), f"{where}: sample() ignores its rng"
    close = np.abs(draw(0, 1e-6) - action).max()
    assert close <= 1e-3 * max(1.0, float(np.max(high - low))), (
        f"{where}: sample() with scale 1e-6 is {close:.3g} away from act(); scale must multiply the std"
    )
    batch = getattr(policy, "sample_batch", None)
    if callable(batch):
        rngs = [np.random.default_rng(0), np.random.default_rng(1)]
        rows = np.asarray(batch(np.stack([obs, obs]), rngs, 1.0))
        assert rows.shape == (2, *low.shape), f"{where}: sample_batch() gave shape {rows.shape}"
        assert np.allclose(rows[0], first, atol=1e-5) and np.allclose(rows[1], draw(1), atol=1e-5), (
            f"{where}: sample_batch() row b must draw from rngs[b] as sample() does"
        )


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
    policy returns a finite action of shape (A,) inside the action bounds and keeps the policy contract
    (:data:`PURITY_RULE`): on two probe rollouts of :data:`PROBE_STEPS` steps (reset seeds
    :data:`PROBE_SEEDS`, its ``start_rollout`` or ``observe_env`` hook told as the collector tells it),
    ``act`` asked twice at every step gives the same action, and each rollout started again gives the
    same actions; a policy the collector would run in lockstep has an ``act_batch`` whose row b acts as
    rollout b's ``act`` (within 1e-5); for an
    algorithm that declares ``stochastic_policy``, that its policies sample (``sample``, ``sample_batch``)
    inside the bounds from the given rng only, and tend to ``act`` as the scale goes to 0. For an
    algorithm that loads model files (``load_policy``, ``synbench evaluate``): every checkpoint's saved
    file has one of its ``model_suffixes``, is claimed by its ``claims_model_file`` (if it has one), and
    loads back into a policy with the same actions (within 1e-6) and, where the file records it, the
    checkpoint's step.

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
    bounds = (np.asarray(probe.action_space.low, float), np.asarray(probe.action_space.high, float))
    schedule = tuple(checkpoints) if algorithm.needs_training else (0,)
    seen: list[int] = []

    def on_checkpoint(step: int, policy: Any) -> None:
        seen.append(int(step))
        firsts = _check_policy(algorithm, agent, resolved, policy, probe, step, bounds)
        if callable(getattr(algorithm, "load_policy", None)):
            _check_reload(algorithm, info, probe, hyper, step, policy, firsts, scratch)

    scratch = Path(tempfile.mkdtemp(prefix="synbench-check-models-"))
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
            shutil.rmtree(scratch, ignore_errors=True)
    assert seen == list(schedule), (
        f"algorithm '{algorithm.name}' called back at env steps {seen}, "
        f"but the schedule asked for {list(schedule)}"
    )
    return seen
