"""The synbench_rsl_rl plugin: rsl-rl PPO on the real synbench HalfCheetah agent at tiny budgets."""

from __future__ import annotations

import contextlib
import os
import random
import subprocess
import sys
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pluggy
import pytest
import synbench_rsl_rl
import synbench_rsl_rl.checkpoints
import torch
from synbench_rsl_rl import PPOAlgorithm
from synbench_rsl_rl.algorithm import fitting_iteration
from synbench_rsl_rl.hyperparameters import runner_config
from synbench_rsl_rl.vec_env import GymnasiumVecEnv, env_seed

import synbench.hookspecs
from synbench.api import AgentInfo, Algorithm, Policy, TrainContext, WindowSpec
from synbench.errors import InvalidParameterError, SynbenchError

pytestmark = pytest.mark.xdist_group("rsl_rl_plugin")  # one worker builds the module's fixtures once

TINY = {
    "num_envs": 2,
    "num_steps_per_env": 16,
    "num_learning_epochs": 2,
    "num_mini_batches": 2,
    "actor_hidden_dims": [32, 32],
    "critic_hidden_dims": [32, 32],
}
"""One iteration = 16 × 2 = 32 env steps and 4 gradient steps: a few iterations take well under a second."""

ITERATION = 32
CHECKPOINTS = (0, 32, 96)  # untrained, after 1 iteration, after 3
OBS = np.linspace(-0.5, 0.5, 17)  # one HalfCheetah observation (17,)


@pytest.fixture(scope="module")
def cheetah() -> tuple[Any, dict[str, Any], AgentInfo]:
    """The real synbench HalfCheetah agent (from the plugin registry), its default params and its info."""
    from synbench.plugins import load_plugins

    agent = load_plugins().agents.get("halfcheetah")
    params = agent.resolve({})
    return agent, params, agent.info(params)


def agent_info(name: str) -> AgentInfo:
    return AgentInfo(
        name=name, params={}, actuator_names=("a",), joint_names=("j",), dt=0.02,
        performance="tracking_rms", window=WindowSpec(kind="fixed", start=0, length=10),
    )  # fmt: skip


def train(
    cheetah: tuple[Any, dict[str, Any], AgentInfo],
    on_checkpoint: Callable[[int, Policy], None],
    tmp_path: Path,
    *,
    checkpoints: tuple[int, ...] = CHECKPOINTS,
    make_env: Callable[[], gym.Env] | None = None,
    seed: int = 0,
    **hyperparameters: object,
) -> None:
    agent, params, info = cheetah
    PPOAlgorithm().train(
        TrainContext(
            make_env=make_env or (lambda: agent.make_env(params)),
            agent=info,
            total_steps=checkpoints[-1],
            checkpoints=checkpoints,
            seed=seed,
            hyperparameters={**TINY, **hyperparameters},
            workdir=tmp_path,
            num_threads=1,
            on_checkpoint=on_checkpoint,
        )
    )


def weights(policy: Policy) -> dict[str, torch.Tensor]:
    """The frozen actor (normaliser statistics and MLP weights) of a checkpoint."""
    return {key: value.clone() for key, value in policy.model.state_dict().items()}


def assert_identical(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> None:
    assert a.keys() == b.keys()
    assert all(torch.equal(a[key], b[key]) for key in a)


class Recorder:
    """An on_checkpoint that keeps steps, policies, actions and saved files; optionally makes noise."""

    def __init__(self, make_env: Callable[[], gym.Env], save_dir: Path | None = None, noisy: bool = False):
        self.steps: list[int] = []
        self.policies: list[Policy] = []
        self.actions: list[np.ndarray] = []
        self.saved: list[Path] = []
        self.make_env, self.save_dir, self.noisy = make_env, save_dir, noisy

    def __call__(self, step: int, policy: Policy) -> None:
        self.steps.append(step)
        self.policies.append(policy)
        first, second = policy.act(OBS), policy.act(OBS.copy())
        np.testing.assert_array_equal(first, second)  # deterministic
        self.actions.append(first)
        if self.save_dir is not None:
            self.saved.append(policy.save(self.save_dir / f"checkpoint_{step}"))
        if self.noisy:
            self.disturb(policy)

    def disturb(self, policy: Policy) -> None:
        """What an evaluator might do: reseed and draw from every global RNG, run a rollout of its own."""
        torch.manual_seed(1234)
        np.random.seed(1234)
        random.seed(1234)
        torch.rand(100), torch.randn(7), np.random.rand(100), random.random()
        with contextlib.closing(self.make_env()) as env:
            obs, _ = env.reset(seed=99)
            for _ in range(20):
                obs, *_ = env.step(policy.act(obs))
                env.action_space.sample()

    @property
    def final(self) -> dict[str, torch.Tensor]:
        return weights(self.policies[-1])


# --------------------------------------------------------------------------------------------------
# Registration and import cost
# --------------------------------------------------------------------------------------------------
def test_registers_ppo_through_pluggy() -> None:
    manager = pluggy.PluginManager(synbench.hookspecs.PROJECT)
    manager.add_hookspecs(synbench.hookspecs)
    manager.register(synbench_rsl_rl)
    manager.check_pending()
    registered: list[object] = []
    manager.hook.register_algorithms(register=registered.append)
    assert [a.name for a in registered] == ["ppo"]
    assert isinstance(registered[0], Algorithm)
    assert registered[0].needs_training is True and registered[0].description


def test_importing_the_plugin_imports_neither_torch_nor_rsl_rl_nor_tensordict() -> None:
    code = (
        "import sys, synbench_rsl_rl; synbench_rsl_rl.PPOAlgorithm().resolve_hyperparameters({}); "
        "print(sorted(m for m in ('torch', 'rsl_rl', 'tensordict', 'gymnasium') if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


# --------------------------------------------------------------------------------------------------
# Hyperparameters
# --------------------------------------------------------------------------------------------------
def test_defaults() -> None:
    assert PPOAlgorithm().default_hyperparameters() == {
        "num_envs": 8, "num_steps_per_env": 64, "learning_rate": 1e-3, "schedule": "adaptive",
        "desired_kl": 0.01, "num_learning_epochs": 5, "num_mini_batches": 4, "clip_param": 0.2,
        "entropy_coef": 0.0, "value_loss_coef": 1.0, "use_clipped_value_loss": True, "gamma": 0.99,
        "lam": 0.95, "max_grad_norm": 1.0, "actor_hidden_dims": [256, 256], "critic_hidden_dims": [256, 256],
        "activation": "elu", "obs_normalization": True, "init_std": 1.0, "std_type": "scalar", "device": None,
    }  # fmt: skip
    algorithm = PPOAlgorithm()
    algorithm.default_hyperparameters()["actor_hidden_dims"].append(7)  # a fresh dict each call
    assert algorithm.resolve_hyperparameters({}) == algorithm.default_hyperparameters()
    assert algorithm.iteration_steps({}) == 512
    config = runner_config(algorithm.resolve_hyperparameters({"num_steps_per_env": 24, "entropy_coef": 0.01}))
    assert config["num_steps_per_env"] == 24 and config["algorithm"]["entropy_coef"] == 0.01
    assert config["actor"]["distribution_cfg"] == {
        "class_name": "GaussianDistribution", "init_std": 1.0, "std_type": "scalar",
    }  # fmt: skip


def test_unknown_hyperparameter_names_the_valid_keys(cheetah, tmp_path: Path) -> None:
    with pytest.raises(InvalidParameterError) as error:
        train(cheetah, lambda step, policy: None, tmp_path, num_step_per_env=32)
    message = str(error.value)
    assert "'num_step_per_env'" in message and "Did you mean 'num_steps_per_env'?" in message
    assert "algorithm 'ppo'" in message and "entropy_coef" in message and "desired_kl" in message


@pytest.mark.parametrize(
    ("key", "value", "words"),
    [
        ("num_envs", "8", "must be an integer"),
        ("num_envs", 0, "valid: >= 1"),
        ("num_envs", 1001, "<= 1000"),
        ("num_steps_per_env", 6.5, "must be an integer"),
        ("learning_rate", "1e-3", "must be a number"),
        ("learning_rate", 0.0, "valid: > 0.0"),
        ("obs_normalization", 1, "must be true or false"),
        ("schedule", "linear", "one of 'adaptive', 'fixed'"),
        ("activation", "leaky_relu", "'elu'"),
        ("actor_hidden_dims", 64, "non-empty list of positive integers"),
        ("critic_hidden_dims", [64, 0], "non-empty list of positive integers"),
        ("gamma", 1.5, "valid: >= 0.0 and <= 1.0"),
        ("device", 0, "torch device string"),
    ],
)
def test_wrong_hyperparameter_values_are_clear_errors(key: str, value: object, words: str) -> None:
    with pytest.raises(InvalidParameterError, match=key) as error:
        PPOAlgorithm().resolve_hyperparameters({key: value})
    assert words in str(error.value) and "'ppo'" in str(error.value)


def test_more_mini_batches_than_transitions_is_refused() -> None:
    with pytest.raises(InvalidParameterError, match="use at most 8"):
        PPOAlgorithm().resolve_hyperparameters({"num_envs": 2, "num_steps_per_env": 4, "num_mini_batches": 9})
    resolved = PPOAlgorithm().resolve_hyperparameters({"num_envs": 2.0, "num_steps_per_env": 1e2})
    assert resolved["num_envs"] == 2 and isinstance(resolved["num_steps_per_env"], int)


# --------------------------------------------------------------------------------------------------
# Compatibility and schedule
# --------------------------------------------------------------------------------------------------
def test_discrete_action_space_is_refused(cheetah, tmp_path: Path) -> None:
    with contextlib.closing(gym.make("CartPole-v1")) as cartpole:
        reason = PPOAlgorithm().incompatibility(agent_info("cartpole"), cartpole)
    assert reason is not None and "Discrete(2)" in reason and "'cartpole'" in reason and reason.endswith(".")
    agent, params, info = cheetah
    with contextlib.closing(agent.make_env(params)) as env:
        assert PPOAlgorithm().incompatibility(info, env) is None
    unbounded = types.SimpleNamespace(action_space=gym.spaces.Box(-np.inf, np.inf, (2,)))
    assert "finite action bounds" in PPOAlgorithm().incompatibility(agent_info("x"), unbounded)
    dict_obs = types.SimpleNamespace(
        action_space=gym.spaces.Box(-1, 1, (2,)),
        observation_space=gym.spaces.Dict({"a": gym.spaces.Discrete(2)}),
    )
    assert "Box observation" in PPOAlgorithm().incompatibility(agent_info("x"), dict_obs)
    with pytest.raises(SynbenchError, match="continuous action space"):
        train(cheetah, lambda step, policy: None, tmp_path, make_env=lambda: gym.make("CartPole-v1"))


def test_checkpoints_off_iteration_boundaries_are_refused_naming_the_nearest(cheetah, tmp_path) -> None:
    called: list[int] = []
    with pytest.raises(InvalidParameterError) as error:
        train(cheetah, lambda step, policy: called.append(step), tmp_path, checkpoints=(0, 50, 96))
    message = str(error.value)
    assert "2 × 16 = 32 env steps" in message and "multiples: 50 (" in message and "50 → 32 or 64" in message
    assert "checkpoint_every to multiples of 32" in message
    assert called == []  # refused before anything trained
    algorithm = PPOAlgorithm()
    assert algorithm.schedule_problem((512, 1024, 30_720), {}) is None
    assert "(and 1 more)" in algorithm.schedule_problem((1, 2, 3, 4), {})
    decimal = algorithm.schedule_problem((500, 1000, 1500), {})  # 8 × 64 = 512 does not divide them
    assert "e.g. num_envs = 10 and num_steps_per_env = 50 (500 env steps)" in decimal
    assert algorithm.schedule_problem((500, 1000, 1500), {"num_envs": 10, "num_steps_per_env": 50}) is None
    assert fitting_iteration((7919,), 8, 64) is None  # a prime: no rollout of >= 8 steps fits
    with pytest.raises(ValueError, match="ending at total_steps"):  # TrainContext itself refuses it
        context = TrainContext(
            make_env=lambda: gym.make("CartPole-v1"), agent=agent_info("x"), total_steps=96,
            checkpoints=(32, 64), seed=0, hyperparameters=TINY, workdir=tmp_path, num_threads=1,
            on_checkpoint=lambda step, policy: None,
        )  # fmt: skip
        algorithm.train(context)


# --------------------------------------------------------------------------------------------------
# The VecEnv adapter
# --------------------------------------------------------------------------------------------------
class ScriptedEnv(gym.Env):
    """Obs (t, reset seed or -1, 0) float64; ends by termination at ``terminate_at`` steps (if set)."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (3,), np.float64)
    action_space = gym.spaces.Box(-0.5, 0.5, (2,), np.float32)

    def __init__(self, terminate_at: int | None = None) -> None:
        self.terminate_at, self.t, self.seeds, self.actions = terminate_at, 0, [], []

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.t = 0
        self.seeds.append(seed)
        return np.array([0.0, -1.0 if seed is None else seed, 0.0]), {}

    def step(self, action):
        self.t += 1
        self.actions.append(np.array(action))
        terminated = self.terminate_at is not None and self.t >= self.terminate_at
        return np.array([self.t, -1.0, 0.0]), 0.5 * self.t, terminated, False, {}


def scripted(terminate_at: list[int | None], max_episode_steps: int = 4) -> Callable[[], gym.Env]:
    pending = list(terminate_at)
    return lambda: gym.wrappers.TimeLimit(ScriptedEnv(pending.pop(0)), max_episode_steps)


def test_adapter_float32_tensordict_seeds_and_attributes(cheetah) -> None:
    agent, params, _ = cheetah
    vec = GymnasiumVecEnv(lambda: agent.make_env(params), num_envs=3, seed=7)
    try:
        obs = vec.get_observations()
        assert list(obs.keys()) == ["policy"] and obs.batch_size == torch.Size([3])
        assert obs["policy"].shape == (3, 17) and obs["policy"].dtype == torch.float32
        assert vec.num_envs == 3 and vec.num_actions == 6 and vec.num_obs == 17
        assert vec.max_episode_length == 1000 and vec.episode_length_buf.tolist() == [0, 0, 0]
        assert not torch.equal(obs["policy"][0], obs["policy"][1])  # differently seeded resets
        next_obs, rewards, dones, extras = vec.step(torch.zeros(3, 6))
        assert next_obs["policy"].shape == (3, 17) and next_obs["policy"].dtype == torch.float32
        assert rewards.shape == dones.shape == extras["time_outs"].shape == (3,)
        assert rewards.dtype == torch.float32 and dones.tolist() == [0.0, 0.0, 0.0]
        assert vec.episode_length_buf.tolist() == [1, 1, 1] and vec.total_env_steps == 3
    finally:
        vec.close()
    assert env_seed(7, 2) == 7002
    vec = GymnasiumVecEnv(scripted([None, None]), num_envs=2, seed=7)
    assert [env.unwrapped.seeds for env in vec.envs] == [[7000], [7001]]
    assert vec.get_observations()["policy"][:, 1].tolist() == [7000.0, 7001.0]


def test_adapter_auto_resets_on_truncation_with_time_outs() -> None:
    vec = GymnasiumVecEnv(scripted([None, 2]), num_envs=2, seed=0)  # env 0 truncates at 4, env 1 ends at 2
    history = [vec.step(torch.zeros(2, 2)) for _ in range(4)]
    dones = [h[2].tolist() for h in history]
    time_outs = [h[3]["time_outs"].tolist() for h in history]
    assert dones == [[0, 0], [0, 1], [0, 0], [1, 1]]
    assert time_outs == [[0, 0], [0, 0], [0, 0], [1, 0]]  # termination is not a time-out
    assert vec.episode_length_buf.tolist() == [0, 0] and vec.episodes_finished == 3
    obs = history[-1][0]["policy"]
    assert obs[:, 0].tolist() == [0.0, 0.0]  # the first observation of the next episode
    assert obs[:, 1].tolist() == [-1.0, -1.0]  # later resets pass no seed (the env's stream goes on)
    assert history[2][0]["policy"][:, 0].tolist() == [3.0, 1.0]
    assert [env.unwrapped.seeds for env in vec.envs] == [[0, None], [1, None, None]]
    assert vec.step(torch.zeros(2, 2))[0]["policy"][:, 0].tolist() == [1.0, 1.0]
    assert vec.episode_length_buf.tolist() == [1, 1]


def test_adapter_truncation_of_the_real_agent(cheetah) -> None:
    agent, params, _ = cheetah
    vec = GymnasiumVecEnv(lambda: gym.make(agent.info(params).gymnasium_id, max_episode_steps=3), 2, seed=0)
    try:
        assert vec.max_episode_length == 3
        results = [vec.step(torch.zeros(2, 6)) for _ in range(3)]
        assert results[-1][2].tolist() == [1.0, 1.0] and results[-1][3]["time_outs"].tolist() == [1.0, 1.0]
        assert [r[2].sum().item() for r in results[:2]] == [0.0, 0.0]
    finally:
        vec.close()


def test_adapter_clips_actions_to_the_box() -> None:
    vec = GymnasiumVecEnv(scripted([None, None]), num_envs=2, seed=0)
    vec.step(torch.tensor([[5.0, -5.0], [0.1, -0.2]], dtype=torch.float64))
    received = [env.unwrapped.actions[-1] for env in vec.envs]
    np.testing.assert_array_equal(received[0], [0.5, -0.5])
    np.testing.assert_allclose(received[1], [0.1, -0.2], rtol=1e-6)
    assert all(action.dtype == np.float32 for action in received)


# --------------------------------------------------------------------------------------------------
# Real training: PPO on the synbench HalfCheetah agent
# --------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ppo_noisy(cheetah, tmp_path_factory: pytest.TempPathFactory) -> Recorder:
    """PPO, 96 env steps, checkpoints at 0/32/96; the callback saves and disturbs every RNG it can."""
    agent, params, _ = cheetah
    tmp_path = tmp_path_factory.mktemp("ppo")
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    recorder = Recorder(lambda: agent.make_env(params), save_dir=tmp_path / "checkpoints", noisy=True)
    threads, previous = torch.get_num_threads(), os.getcwd()
    os.chdir(cwd)
    try:
        train(cheetah, recorder, tmp_path)
    finally:
        os.chdir(previous)
    assert torch.get_num_threads() == threads  # restored after training
    assert list(cwd.iterdir()) == []  # log_dir=None: no TensorBoard events, git diffs or model files
    return recorder


def test_checkpoints_land_exactly_on_the_requested_env_steps(ppo_noisy: Recorder) -> None:
    assert ppo_noisy.steps == list(CHECKPOINTS)
    assert [policy.step for policy in ppo_noisy.policies] == list(CHECKPOINTS)
    assert [policy.iteration for policy in ppo_noisy.policies] == [0, 1, 3]


def test_policy_is_deterministic_frozen_finite_and_in_bounds(ppo_noisy: Recorder) -> None:
    for policy, action in zip(ppo_noisy.policies, ppo_noisy.actions, strict=True):
        assert action.shape == (6,) and action.dtype == np.float32 and np.all(np.isfinite(action))
        assert np.all(np.abs(action) <= 1.0)
        np.testing.assert_array_equal(policy.act(OBS), action)  # unchanged after training moved on
        extreme = policy.act(np.full(17, 1e4))
        assert np.all(np.abs(extreme) <= 1.0) and np.any(np.abs(extreme) == 1.0)  # clipped to the Box
    assert not np.array_equal(ppo_noisy.actions[0], ppo_noisy.actions[-1])  # it did learn something


def test_save_writes_a_loadable_runner_file(ppo_noisy: Recorder, cheetah) -> None:
    from rsl_rl.runners import OnPolicyRunner
    from tensordict import TensorDict

    assert [path.name for path in ppo_noisy.saved] == [f"checkpoint_{s}.pt" for s in CHECKPOINTS]
    agent, params, _ = cheetah
    hyperparameters = PPOAlgorithm().resolve_hyperparameters(TINY)
    vec = GymnasiumVecEnv(lambda: agent.make_env(params), 2, seed=5)
    with contextlib.redirect_stdout(None):
        runner = OnPolicyRunner(vec, runner_config(hyperparameters), log_dir=None, device="cpu")
    obs = TensorDict({"policy": torch.as_tensor(OBS, dtype=torch.float32)[None]}, batch_size=[1])
    for step, path, action in zip(CHECKPOINTS, ppo_noisy.saved, ppo_noisy.actions, strict=True):
        infos = runner.load(str(path))
        assert infos == {"env_steps": step} and runner.current_learning_iteration == step // ITERATION
        mean = runner.get_inference_policy(device="cpu")(obs)[0].detach().numpy()
        np.testing.assert_array_equal(np.clip(mean, -1.0, 1.0), action)
    vec.close()
    with pytest.raises(RuntimeError, match="only while on_checkpoint runs"):
        ppo_noisy.policies[-1].save(ppo_noisy.saved[0].parent / "late")


def test_evaluation_does_not_disturb_training_randomness(ppo_noisy: Recorder, cheetah, tmp_path) -> None:
    agent, params, _ = cheetah
    quiet = Recorder(lambda: agent.make_env(params))
    train(cheetah, quiet, tmp_path)
    assert quiet.steps == ppo_noisy.steps
    assert_identical(quiet.final, ppo_noisy.final)
    for a, b in zip(quiet.actions, ppo_noisy.actions, strict=True):
        np.testing.assert_array_equal(a, b)


def test_without_isolation_the_noisy_callback_would_change_training(
    ppo_noisy: Recorder, cheetah, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Control for the test above: it would catch a leak (the callback does disturb training RNGs)."""
    monkeypatch.setattr(
        synbench_rsl_rl.checkpoints, "isolated_rng", lambda runner, vec_env: contextlib.nullcontext()
    )
    agent, params, _ = cheetah
    leaky = Recorder(lambda: agent.make_env(params), noisy=True)
    train(cheetah, leaky, tmp_path)
    final = leaky.final
    assert any(not torch.equal(final[key], ppo_noisy.final[key]) for key in final)


def test_final_checkpoint_is_what_one_uninterrupted_learn_gives(ppo_noisy: Recorder, cheetah) -> None:
    """Same seeding, bare OnPolicyRunner.learn(3): bit-identical actor; a different seed differs."""
    from rsl_rl.runners import OnPolicyRunner

    agent, params, _ = cheetah
    config = {
        "num_steps_per_env": 16, "save_interval": 100,
        "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
        "algorithm": {
            "class_name": "PPO", "learning_rate": 1e-3, "schedule": "adaptive", "desired_kl": 0.01,
            "num_learning_epochs": 2, "num_mini_batches": 2, "clip_param": 0.2, "entropy_coef": 0.0,
            "value_loss_coef": 1.0, "use_clipped_value_loss": True, "gamma": 0.99, "lam": 0.95,
            "max_grad_norm": 1.0,
        },
        "actor": {
            "class_name": "MLPModel", "hidden_dims": [32, 32], "activation": "elu", "obs_normalization": True,
            "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 1.0},
        },
        "critic": {
            "class_name": "MLPModel", "hidden_dims": [32, 32], "activation": "elu", "obs_normalization": True,
        },
    }  # fmt: skip
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    torch.manual_seed(0), np.random.seed(0), random.seed(0)
    vec = GymnasiumVecEnv(lambda: agent.make_env(params), 2, seed=0)
    with contextlib.redirect_stdout(None):
        runner = OnPolicyRunner(vec, config, log_dir=None, device="cpu")
    runner.learn(3)
    vec.close()
    torch.set_num_threads(threads)
    assert_identical(dict(runner.alg.get_policy().as_jit().state_dict()), ppo_noisy.final)
    other = Recorder(lambda: agent.make_env(params))
    train(cheetah, other, Path("unused"), checkpoints=(32,), seed=1)
    assert not np.array_equal(other.actions[0], ppo_noisy.actions[1])


def test_passes_the_synbench_algorithm_conformance_kit(cheetah) -> None:
    from synbench.testing import check_algorithm

    agent, params, _ = cheetah
    seen = check_algorithm(PPOAlgorithm(), agent, params, checkpoints=(0, 32, 64), hyperparameters=TINY)
    assert seen == [0, 32, 64]


# --------------------------------------------------------------------------------------------------
# End to end: `synbench run` with ppo
# --------------------------------------------------------------------------------------------------
SUITE = """
seeds = 1

[suite]
name = "ppo-tiny"

[[agents]]
name = "halfcheetah"
label = "HC"

[algorithms.ppo]
hyperparameters = {{ num_envs = 2, num_steps_per_env = 16, num_learning_epochs = 2, num_mini_batches = 2, \
actor_hidden_dims = [32, 32], critic_hidden_dims = [32, 32] }}

[training]
steps = 96
checkpoint_every = {every}

[evaluation]
rollouts = 3
steps = 120
window = {{ start = 20, distance = 2.0 }}
"""


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_synbench_run_trains_ppo_and_refuses_a_misaligned_schedule(tmp_path: Path) -> None:
    import json

    from conftest import run_cli

    suite = tmp_path / "ppo.toml"
    suite.write_text(SUITE.format(every=32))
    result = run_cli("run", str(suite), "--out", str(tmp_path / "out"), "--format", "json")
    assert result.returncode == 0, result.stderr
    (cell,) = json.loads(result.stdout)["cells"]
    assert cell["algorithm"] == "ppo" and cell["status"] == "done"
    assert [c["step"] for c in cell["checkpoints"]] == [32, 64, 96]
    for checkpoint in cell["checkpoints"]:
        assert (tmp_path / "out" / checkpoint["model_file"]).suffix == ".pt"
        assert (tmp_path / "out" / checkpoint["model_file"]).is_file()
    suite.write_text(SUITE.format(every=48))
    refused = run_cli("run", str(suite), "--out", str(tmp_path / "bad"), "--format", "json")
    assert refused.returncode == 2 and "multiples of num_envs × num_steps_per_env" in refused.stderr
