"""The conformance check of an algorithm plugin: :func:`check_algorithm`."""

from __future__ import annotations

import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from synbench.api import (
    AgentInfo,
    TrainContext,
    resolve_parameters,
)
from synbench.errors import InvalidParameterError
from synbench.testing.fakes import FakeAgent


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
    for obs in states:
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
    policy returns, deterministically, a finite action of shape (A,) inside the action bounds; for an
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
            if getattr(algorithm, "stochastic_policy", False):
                _check_sampling(where, policy, obs, action, low, high)
        if callable(getattr(algorithm, "load_policy", None)):
            _check_reload(algorithm, info, probe, hyper, step, policy, probe_states, scratch)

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
