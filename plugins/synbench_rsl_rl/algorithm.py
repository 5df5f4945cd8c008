"""PPO from rsl-rl-lib as a synbench algorithm (:class:`synbench.Algorithm`).

Importing this module imports neither torch, tensordict nor rsl_rl; ``train`` does.

Training, in env steps (summed over the ``num_envs`` envs):

- ``torch.set_num_threads(context.num_threads)`` for the duration of ``train`` (restored afterwards);
- seeding (rsl-rl seeds nothing itself): torch's global RNG (network initialisation, action noise,
  mini-batch permutations), numpy's global RNG and Python's ``random`` with ``context.seed``; env ``i`` of
  ``num_envs`` envs from ``context.make_env()`` is reset with ``context.seed * 1000 + i``;
- ``rsl_rl.runners.OnPolicyRunner`` with ``log_dir=None`` (no TensorBoard events, git diffs or model
  files) over :class:`~synbench_rsl_rl.vec_env.GymnasiumVecEnv` on the ``device`` hyperparameter, or
  ``context.device`` when it is ``None`` (the default);
- one iteration collects ``num_steps_per_env × num_envs`` env steps (512 with the defaults) and then
  updates the policy.

Checkpoint alignment. PPO changes its policy only at iteration boundaries, and rsl-rl's rollout storage
has a fixed length, so a checkpoint can be both exact and truthful only on a boundary. ``train`` therefore
**requires** every step of ``context.checkpoints`` (and so ``total_steps``, the last one) to be a multiple
of ``num_steps_per_env × num_envs``; otherwise it raises :class:`synbench.InvalidParameterError`
before building anything, naming the nearest valid steps and how to fix the suite (including a
``num_envs`` × ``num_steps_per_env`` near the given one that divides every checkpoint, e.g. 10 × 50 = 500
for a schedule in thousands of steps). It then runs ``runner.learn(k)`` for the ``k`` iterations up to
each checkpoint and calls ``context.on_checkpoint(step, policy)`` with exactly the requested ``step``, the
policy having been trained on exactly ``step`` env steps; checkpoint 0 is the untrained policy.
Randomness is isolated (see :func:`synbench_rsl_rl.checkpoints.isolated_rng`), so evaluating never
changes what training does, and the result equals one uninterrupted
``runner.learn(total_steps / iteration)`` bit for bit.
:meth:`PPOAlgorithm.schedule_problem` makes the same check without training.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import random
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from synbench import (
    AgentInfo,
    AlgorithmBase,
    InvalidParameterError,
    SynbenchError,
    TrainContext,
    continuous_action_problem,
)
from synbench_rsl_rl.hyperparameters import (
    PPO_HYPERPARAMETERS,
    check_mini_batches,
    iteration_steps,
    runner_config,
)

if TYPE_CHECKING:  # pragma: no cover
    import gymnasium


class PPOAlgorithm(AlgorithmBase):
    """Proximal Policy Optimization (rsl-rl-lib 5.5 ``OnPolicyRunner``) over N lockstep CPU envs.

    Actor and critic are separate ELU MLPs with observation normalisation; the actor is a Gaussian with a
    learned state-independent std; the rollout policy handed out at checkpoints is its deterministic mean.
    Defaults and their sources: :mod:`synbench_rsl_rl.hyperparameters`; their handling comes from
    :class:`synbench.AlgorithmBase`.
    """

    name: ClassVar[str] = "ppo"
    description: ClassVar[str] = "Proximal Policy Optimization (rsl-rl-lib OnPolicyRunner), N lockstep envs"
    hyperparameter_specs = PPO_HYPERPARAMETERS
    stochastic_policy: ClassVar[bool] = True  # a Gaussian actor: policy_sampling may sample it
    model_suffixes: ClassVar[tuple[str, ...]] = (".pt",)
    """Model files this algorithm loads (``synbench evaluate``): ``OnPolicyRunner.save`` checkpoints."""

    def load_policy(
        self,
        model_file: Path,
        agent: AgentInfo,
        env: gymnasium.Env,
        hyperparameters: Mapping[str, Any],
        *,
        num_threads: int = 1,
    ) -> Any:
        """The frozen deterministic policy (the actor's mean) of an rsl-rl ``.pt`` (``synbench evaluate``).

        Read with ``torch.load(weights_only=True)``; the actor is built from ``hyperparameters``
        (:mod:`synbench_rsl_rl.loading`).

        Raises:
            SynbenchError: the file does not load safely, or its actor does not fit the hyperparameters.
        """
        from synbench_rsl_rl.loading import load_policy

        return load_policy(model_file, env, self.resolve_hyperparameters(hyperparameters), num_threads)

    def claims_model_file(self, model_file: Path) -> bool:
        """Whether ``model_file`` is an rsl-rl checkpoint (a ``.pt`` holding an ``actor_state_dict``)."""
        if Path(model_file).suffix != ".pt":
            return False
        from synbench_rsl_rl.loading import read_checkpoint

        try:
            read_checkpoint(Path(model_file))
        except SynbenchError:
            return False
        return True

    def resolve_hyperparameters(self, given: Mapping[str, Any]) -> dict[str, Any]:
        """Merge ``given`` over the defaults and validate them.

        Raises:
            InvalidParameterError: for an unknown key (naming the valid keys, with a "did you mean"
                hint), a wrong type, a value out of range, or more mini-batches than transitions.
        """
        resolved = super().resolve_hyperparameters(given)
        check_mini_batches(resolved, self.owner)
        return resolved

    def iteration_steps(self, hyperparameters: Mapping[str, Any]) -> int:
        """Env steps per PPO iteration, ``num_steps_per_env × num_envs``, of (partial) ``hyperparameters``."""
        return iteration_steps(self.resolve_hyperparameters(hyperparameters))

    def schedule_problem(self, checkpoints: Sequence[int], hyperparameters: Mapping[str, Any]) -> str | None:
        """Return why ``checkpoints`` (env steps) cannot be honoured exactly, or ``None`` if they can.

        Every checkpoint must be a multiple of :meth:`iteration_steps`. The message names the first ones
        that are not, their nearest valid neighbours, and a ``num_envs`` × ``num_steps_per_env`` close to
        the given one whose product divides every checkpoint (see :func:`fitting_iteration`).
        """
        hp = self.resolve_hyperparameters(hyperparameters)
        size = iteration_steps(hp)
        bad = [int(step) for step in checkpoints if int(step) % size]
        if not bad:
            return None
        nearest = "; ".join(
            f"{step} → {(step // size) * size} or {(step // size + 1) * size}" for step in bad[:3]
        )
        more = f" (and {len(bad) - 3} more)" if len(bad) > 3 else ""
        fit = fitting_iteration(checkpoints, hp["num_envs"], hp["num_steps_per_env"])
        example = (
            f", e.g. num_envs = {fit[0]} and num_steps_per_env = {fit[1]} ({fit[0] * fit[1]} env steps)"
            if fit is not None
            else ""
        )
        return (
            f"{self.owner}: checkpoints must fall on PPO iteration boundaries, i.e. be multiples of "
            f"num_envs × num_steps_per_env = {hp['num_envs']} × {hp['num_steps_per_env']} = {size} env "
            f"steps; not multiples: {', '.join(map(str, bad[:3]))}{more} (nearest valid: {nearest}). Set "
            f"training.steps and training.checkpoint_every to multiples of {size}, or set num_envs and "
            f"num_steps_per_env in the suite's algorithms.ppo.hyperparameters so that their product divides "
            f"every checkpoint{example}."
        )

    def incompatibility(self, agent: AgentInfo, env: gymnasium.Env) -> str | None:
        """Return why PPO cannot drive ``env``, or ``None``.

        rsl-rl's Gaussian policy needs a continuous action space, a ``gymnasium.spaces.Box`` with finite
        bounds (actions are clipped to them), and its MLPs need a ``Box`` observation (flattened).
        """
        from gymnasium import spaces

        problem = continuous_action_problem(
            self.name, agent.name, env.action_space, "it clips actions to them"
        )
        if problem:
            return problem
        if not isinstance(env.observation_space, spaces.Box):
            return (
                f"{self.name} needs a gymnasium.spaces.Box observation (its MLPs take a flat vector), but "
                f"agent '{agent.name}' has {env.observation_space}."
            )
        return None

    def train(self, context: TrainContext) -> None:
        """Train for ``context.total_steps`` env steps, calling ``context.on_checkpoint`` on schedule.

        Raises:
            InvalidParameterError: for invalid hyperparameters, or a checkpoint that is not a multiple of
                ``num_steps_per_env × num_envs`` (see :meth:`schedule_problem`).
            SynbenchError: if the env is incompatible (see :meth:`incompatibility`).

        The schedule itself (strictly ascending ints in [0, total_steps], ending at ``total_steps``) is
        guaranteed by :class:`synbench.TrainContext`, which refuses any other with ``ValueError``.
        """
        hyperparameters = self.resolve_hyperparameters(context.hyperparameters)
        checkpoints = context.checkpoints
        problem = self.schedule_problem(checkpoints, hyperparameters)
        if problem is not None:
            raise InvalidParameterError(problem)

        os.environ.setdefault("GIT_PYTHON_REFRESH", "quiet")  # rsl_rl imports GitPython; git is optional
        import torch

        previous_threads = torch.get_num_threads()
        torch.set_num_threads(context.num_threads)
        try:
            self._train(context, hyperparameters, checkpoints)
        finally:
            torch.set_num_threads(previous_threads)

    # Internals ----------------------------------------------------------------------------------------
    def _train(
        self, context: TrainContext, hyperparameters: dict[str, Any], checkpoints: tuple[int, ...]
    ) -> None:
        import torch
        from rsl_rl.runners import OnPolicyRunner

        from synbench_rsl_rl.checkpoints import RslRlPolicy, isolated_rng
        from synbench_rsl_rl.vec_env import GymnasiumVecEnv

        torch.manual_seed(context.seed)
        np.random.seed(context.seed)
        random.seed(context.seed)
        first = context.make_env()
        reason = self.incompatibility(context.agent, first)
        if reason is not None:
            first.close()
            raise SynbenchError(reason)
        pending = [first]  # the checked env becomes env 0

        def make_env() -> gymnasium.Env:
            return pending.pop() if pending else context.make_env()

        vec_env = GymnasiumVecEnv(make_env, hyperparameters["num_envs"], context.seed)
        try:
            device = hyperparameters["device"] or context.device
            with contextlib.redirect_stdout(io.StringIO()):  # rsl-rl prints the actor and critic modules
                runner = OnPolicyRunner(vec_env, runner_config(hyperparameters), log_dir=None, device=device)
            size = iteration_steps(hyperparameters)
            if context.logging:
                log_losses(runner.alg, size, context.log_scalar)
            done = 0
            for step in checkpoints:
                if step > done:
                    runner.learn((step - done) // size)
                    done = step
                # learn() leaves the index of its last iteration; keep the count of completed ones instead,
                # so that a saved file's "iter" is step / size and a resumed learn() numbers on from there.
                runner.current_learning_iteration = step // size
                policy = RslRlPolicy(runner, vec_env, step)
                try:
                    with isolated_rng(runner, vec_env):
                        context.on_checkpoint(step, policy)
                finally:
                    policy.expire()
        finally:
            vec_env.close()


def log_losses(alg: Any, size: int, log_scalar: Callable[[str, float, int], None]) -> None:
    """Make ``alg.update`` (rsl-rl PPO: one call per iteration, returning its mean losses) log them.

    Each loss ``name`` of the returned dict becomes ``train/loss_<name>`` at the env steps of the iteration's
    end (``size`` env steps per iteration); what ``update`` computes and returns is unchanged.
    """
    update = alg.update
    iterations = 0

    def logged_update(*args: Any, **kwargs: Any) -> Any:
        nonlocal iterations
        losses = update(*args, **kwargs)
        iterations += 1
        for name, value in (losses or {}).items() if isinstance(losses, dict) else ():
            if value is not None:
                log_scalar(f"train/loss_{name}", float(value), iterations * size)
        return losses

    alg.update = logged_update


def fitting_iteration(
    checkpoints: Sequence[int], num_envs: int, num_steps_per_env: int
) -> tuple[int, int] | None:
    """A (num_envs, num_steps_per_env) near the given pair whose product divides every checkpoint.

    Searches num_envs in [1, 64] and num_steps_per_env in [8, 1024] and returns the pair closest to the
    given one in log scale (|log(n / num_envs)| + |log(t / num_steps_per_env)|), or ``None`` if none fits
    (e.g. a prime step). With no checkpoint but 0, the given pair.

    Args:
        checkpoints: env steps.
        num_envs: the current number of envs.
        num_steps_per_env: the current rollout length per env.
    """
    common = 0
    for step in checkpoints:
        common = math.gcd(common, int(step))
    if common == 0:
        return (num_envs, num_steps_per_env)
    best: tuple[float, int, int] | None = None
    for envs in range(1, 65):
        if common % envs:
            continue
        for steps in range(8, 1025):
            if (common // envs) % steps:
                continue
            distance = abs(math.log(envs / num_envs)) + abs(math.log(steps / num_steps_per_env))
            if best is None or distance < best[0]:
                best = (distance, envs, steps)
    return None if best is None else (best[1], best[2])
