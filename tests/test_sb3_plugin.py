"""The synbench_sb3 plugin: SAC and TD3 from Stable-Baselines3, trained for real at tiny budgets."""

from __future__ import annotations

import contextlib
import random
import subprocess
import sys
import types
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import pluggy
import pytest
import synbench_sb3
import synbench_sb3.checkpoints
import torch
from synbench_sb3 import SACAlgorithm, TD3Algorithm

import synbench.hookspecs
from synbench.api import AgentInfo, Algorithm, Policy, TrainContext, WindowSpec
from synbench.errors import InvalidParameterError, SynbenchError

pytestmark = pytest.mark.xdist_group("sb3_plugin")  # one xdist worker: sac_noisy trains once
TINY = {"learning_starts": 100, "buffer_size": 5_000, "batch_size": 64, "net_arch": [32, 32]}
"""Small enough that 600 SAC steps (500 gradient steps) take about a second on one core."""

OBS = np.array([0.6, -0.8, 0.3])  # one Pendulum observation (cos θ, sin θ, θ̇)


def agent_info(name: str = "pendulum") -> AgentInfo:
    return AgentInfo(
        name=name,
        params={},
        actuator_names=("torque",),
        joint_names=("hinge",),
        dt=0.05,
        performance="tracking_rms",
        window=WindowSpec(kind="fixed", start=0, length=100),
    )


def train(
    algorithm: Algorithm,
    on_checkpoint: Callable[[int, Policy], None],
    tmp_path: Path,
    *,
    env_id: str = "Pendulum-v1",
    total_steps: int = 600,
    checkpoints: tuple[int, ...] = (200, 400, 600),
    seed: int = 0,
    **hyperparameters: object,
) -> None:
    algorithm.train(
        TrainContext(
            make_env=lambda: gym.make(env_id),
            agent=agent_info(),
            total_steps=total_steps,
            checkpoints=checkpoints,
            seed=seed,
            hyperparameters={**TINY, **hyperparameters},
            workdir=tmp_path,
            num_threads=1,
            on_checkpoint=on_checkpoint,
        )
    )


def parameters(policy: Policy) -> dict[str, torch.Tensor]:
    """Actor, critic and target-critic weights of a checkpoint's frozen SB3 policy."""
    return {key: value.clone() for key, value in policy.sb3_policy.state_dict().items()}


def assert_identical(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> None:
    assert a.keys() == b.keys()
    assert all(torch.equal(a[key], b[key]) for key in a)


class Recorder:
    """An on_checkpoint that keeps steps, policies, actions and saved files; optionally makes noise."""

    def __init__(self, save_dir: Path | None = None, noisy: bool = False, obs: np.ndarray = OBS) -> None:
        self.steps: list[int] = []
        self.policies: list[Policy] = []
        self.actions: list[np.ndarray] = []
        self.saved: list[Path] = []
        self.save_dir, self.noisy, self.obs = save_dir, noisy, obs

    def __call__(self, step: int, policy: Policy) -> None:
        self.steps.append(step)
        self.policies.append(policy)
        first, second = policy.act(self.obs), policy.act(self.obs.copy())
        np.testing.assert_array_equal(first, second)  # deterministic
        self.actions.append(first)
        if self.save_dir is not None:
            self.saved.append(policy.save(self.save_dir / f"checkpoint_{step}"))
        if self.noisy:
            disturb(policy, self.obs.shape)

    @property
    def final(self) -> dict[str, torch.Tensor]:
        return parameters(self.policies[-1])


def disturb(policy: Policy, obs_shape: tuple[int, ...]) -> None:
    """What an evaluator might do: reseed and draw from every global RNG, run rollouts on its own env."""
    torch.manual_seed(1234)
    np.random.seed(1234)
    random.seed(1234)
    torch.rand(100), torch.randn(7), np.random.rand(100), random.random()
    env_id = "Pendulum-v1" if obs_shape == (3,) else "HalfCheetah-v5"
    with contextlib.closing(gym.make(env_id)) as env:
        obs, _ = env.reset(seed=99)
        for _ in range(30):
            obs, *_ = env.step(policy.act(obs))
            env.action_space.sample()


# --------------------------------------------------------------------------------------------------
# Registration and import cost
# --------------------------------------------------------------------------------------------------
def test_registers_sac_td3_and_ppo_through_pluggy() -> None:
    manager = pluggy.PluginManager(synbench.hookspecs.PROJECT)
    manager.add_hookspecs(synbench.hookspecs)
    manager.register(synbench_sb3)
    manager.check_pending()
    registered: list[object] = []
    manager.hook.register_algorithms(register=registered.append)
    assert [a.name for a in registered] == ["sac", "td3", "sb3-ppo"]
    for algorithm in registered:
        assert isinstance(algorithm, Algorithm)
        assert algorithm.needs_training is True
        assert algorithm.description


def test_importing_the_plugin_imports_neither_torch_nor_sb3() -> None:
    code = (
        "import sys, synbench_sb3; "
        "print(sorted(m for m in ('torch', 'stable_baselines3', 'gymnasium') if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"


# --------------------------------------------------------------------------------------------------
# Hyperparameters
# --------------------------------------------------------------------------------------------------
def test_sac_defaults_are_the_thesis_values() -> None:
    assert SACAlgorithm().default_hyperparameters() == {
        "learning_rate": 3e-4, "batch_size": 256, "buffer_size": 1_000_000, "gamma": 0.99, "tau": 0.005,
        "learning_starts": 1000, "net_arch": [256, 256], "train_freq": 1, "gradient_steps": 1,
        "ent_coef": "auto", "target_entropy": "auto", "device": None, "verbose": 0,
    }  # fmt: skip


def test_td3_defaults_are_the_thesis_values() -> None:
    assert TD3Algorithm().default_hyperparameters() == {
        "learning_rate": 1e-3, "batch_size": 256, "buffer_size": 1_000_000, "gamma": 0.99, "tau": 0.005,
        "learning_starts": 10_000, "net_arch": [256, 256], "train_freq": 1, "gradient_steps": 1,
        "action_noise_std": 0.1, "target_policy_noise": 0.2, "target_noise_clip": 0.5, "policy_delay": 2,
        "device": None, "verbose": 0,
    }  # fmt: skip


def test_defaults_are_a_fresh_dict_each_call() -> None:
    algorithm = SACAlgorithm()
    algorithm.default_hyperparameters()["net_arch"].append(7)
    assert algorithm.default_hyperparameters()["net_arch"] == [256, 256]
    assert algorithm.resolve_hyperparameters({}) == algorithm.default_hyperparameters()


def test_unknown_hyperparameter_names_the_valid_keys(tmp_path: Path) -> None:
    with pytest.raises(InvalidParameterError) as error:
        train(SACAlgorithm(), lambda step, policy: None, tmp_path, lerning_rate=1e-3)
    message = str(error.value)
    assert "'lerning_rate'" in message and "Did you mean 'learning_rate'?" in message
    assert "ent_coef" in message and "target_entropy" in message and "batch_size" in message
    with pytest.raises(InvalidParameterError, match="policy_delay"):
        SACAlgorithm().resolve_hyperparameters({"policy_delay": 2})  # a TD3 key is not a SAC key


@pytest.mark.parametrize(
    ("algorithm", "key", "value", "words"),
    [
        (SACAlgorithm(), "batch_size", "256", "must be an integer"),
        (SACAlgorithm(), "batch_size", 0.5, "must be an integer"),
        (SACAlgorithm(), "learning_starts", True, "must be an integer"),
        (SACAlgorithm(), "learning_rate", "3e-4", "must be a number"),
        (SACAlgorithm(), "net_arch", 256, "non-empty list of positive integers"),
        (SACAlgorithm(), "net_arch", [256, 0], "non-empty list of positive integers"),
        (SACAlgorithm(), "ent_coef", "automatic", "'auto', 'auto_<positive number>'"),
        (SACAlgorithm(), "device", 0, "torch device string"),
        (SACAlgorithm(), "gamma", 1.5, "valid: >= 0.0 and <= 1.0"),
        (TD3Algorithm(), "policy_delay", 0, "valid: >= 1"),
        (TD3Algorithm(), "action_noise_std", [0.1], "must be a number"),
    ],
)
def test_wrong_hyperparameter_values_are_clear_errors(algorithm, key, value, words) -> None:
    with pytest.raises(InvalidParameterError, match=key) as error:
        algorithm.resolve_hyperparameters({key: value})
    assert words in str(error.value) and algorithm.name in str(error.value)


def test_integral_floats_and_learned_alpha_spellings_are_accepted() -> None:
    resolved = SACAlgorithm().resolve_hyperparameters({"buffer_size": 1e6, "ent_coef": "auto_0.1"})
    assert resolved["buffer_size"] == 1_000_000 and isinstance(resolved["buffer_size"], int)
    assert resolved["ent_coef"] == "auto_0.1"
    assert SACAlgorithm().resolve_hyperparameters({"ent_coef": 0.2})["ent_coef"] == 0.2


# --------------------------------------------------------------------------------------------------
# Compatibility and schedule
# --------------------------------------------------------------------------------------------------
def test_discrete_action_space_is_incompatible(tmp_path: Path) -> None:
    with (
        contextlib.closing(gym.make("CartPole-v1")) as cartpole,
        contextlib.closing(gym.make("Pendulum-v1")) as pendulum,
    ):
        for algorithm in (SACAlgorithm(), TD3Algorithm()):
            reason = algorithm.incompatibility(agent_info("cartpole"), cartpole)
            assert reason is not None and "Discrete(2)" in reason and "'cartpole'" in reason
            assert reason.endswith(".")
            assert algorithm.incompatibility(agent_info(), pendulum) is None
    unbounded = types.SimpleNamespace(action_space=gym.spaces.Box(-np.inf, np.inf, (2,)))
    assert "finite action bounds" in SACAlgorithm().incompatibility(agent_info(), unbounded)
    with pytest.raises(SynbenchError, match="continuous action space"):
        train(SACAlgorithm(), lambda step, policy: None, tmp_path, env_id="CartPole-v1")


def test_checkpoints_must_end_at_total_steps(tmp_path: Path) -> None:
    """synbench.TrainContext refuses a broken schedule when it is built, before the algorithm runs."""
    with pytest.raises(ValueError, match="ending at total_steps"):
        train(SACAlgorithm(), lambda step, policy: None, tmp_path, checkpoints=(200, 400))
    with pytest.raises(ValueError, match="strictly ascending"):
        train(SACAlgorithm(), lambda step, policy: None, tmp_path, checkpoints=(400, 200, 600))


# --------------------------------------------------------------------------------------------------
# Real training: SAC on Pendulum-v1
# --------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def sac_noisy(tmp_path_factory: pytest.TempPathFactory) -> Recorder:
    """SAC, 600 steps, checkpoints at 200/400/600; the callback saves and disturbs every RNG it can."""
    tmp_path = tmp_path_factory.mktemp("sac")
    recorder = Recorder(save_dir=tmp_path / "checkpoints", noisy=True)
    threads = torch.get_num_threads()
    train(SACAlgorithm(), recorder, tmp_path)
    assert torch.get_num_threads() == threads  # restored after training
    return recorder


def test_checkpoints_land_exactly_on_the_requested_steps(sac_noisy: Recorder) -> None:
    assert sac_noisy.steps == [200, 400, 600]
    assert [policy.step for policy in sac_noisy.policies] == [200, 400, 600]


def test_policy_is_deterministic_frozen_and_shaped(sac_noisy: Recorder) -> None:
    for policy, action in zip(sac_noisy.policies, sac_noisy.actions, strict=True):
        assert action.shape == (1,) and action.dtype in (np.float32, np.float64)
        assert -2.0 <= action[0] <= 2.0  # Pendulum's torque bounds (N·m)
        np.testing.assert_array_equal(policy.act(OBS), action)  # unchanged after training moved on
    assert not np.array_equal(sac_noisy.actions[0], sac_noisy.actions[-1])  # it did learn something


def test_save_writes_a_loadable_zip(sac_noisy: Recorder) -> None:
    from stable_baselines3 import SAC

    assert [path.name for path in sac_noisy.saved] == [f"checkpoint_{s}.zip" for s in (200, 400, 600)]
    for path, action in zip(sac_noisy.saved, sac_noisy.actions, strict=True):
        model = SAC.load(path, device="cpu")
        np.testing.assert_array_equal(model.predict(OBS, deterministic=True)[0], action)
    with pytest.raises(RuntimeError, match="only while on_checkpoint runs"):
        sac_noisy.policies[-1].save(sac_noisy.saved[0].parent / "late")


def test_evaluation_does_not_disturb_training_randomness(sac_noisy: Recorder, tmp_path: Path) -> None:
    quiet = Recorder()
    train(SACAlgorithm(), quiet, tmp_path)
    assert quiet.steps == sac_noisy.steps
    assert_identical(quiet.final, sac_noisy.final)
    for a, b in zip(quiet.actions, sac_noisy.actions, strict=True):
        np.testing.assert_array_equal(a, b)


def test_without_isolation_the_noisy_callback_would_change_training(
    sac_noisy: Recorder, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Control for the test above: it would catch a leak (the callback does disturb training RNGs)."""
    monkeypatch.setattr(synbench_sb3.checkpoints, "isolated_rng", lambda model: contextlib.nullcontext())
    leaky = Recorder(noisy=True)
    train(SACAlgorithm(), leaky, tmp_path)
    final = leaky.final
    assert any(not torch.equal(final[key], sac_noisy.final[key]) for key in final)


def test_final_checkpoint_is_what_bare_sb3_learns(sac_noisy: Recorder) -> None:
    """Same hyperparameters and seed, bare SB3: bit-identical weights at 400 and 600 steps."""
    from stable_baselines3 import SAC

    torch.set_num_threads(1)
    model = SAC(
        "MlpPolicy", gym.make("Pendulum-v1"), learning_rate=3e-4, buffer_size=5_000, learning_starts=100,
        batch_size=64, tau=0.005, gamma=0.99, train_freq=1, gradient_steps=1, ent_coef="auto",
        target_entropy="auto", policy_kwargs={"net_arch": [32, 32]}, seed=0, device="cpu",
    )  # fmt: skip
    model.learn(400)  # the checkpoint at 400 includes the gradient step that follows env step 400
    assert_identical(dict(model.policy.state_dict()), parameters(sac_noisy.policies[1]))
    model.learn(200, reset_num_timesteps=False)
    assert_identical(dict(model.policy.state_dict()), sac_noisy.final)


def test_training_leaves_no_empty_sb3_folder_in_the_temporary_directory(tmp_path, monkeypatch) -> None:
    """SB3's default logger makes a ``SB3-<date-time>`` folder per ``learn``; synbench's writes nowhere."""
    import tempfile

    temporary = tmp_path / "tmp"
    temporary.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temporary))
    train(SACAlgorithm(), lambda step, policy: None, tmp_path / "work", total_steps=200,
          checkpoints=(100, 200))  # fmt: skip
    assert list(temporary.iterdir()) == []


# --------------------------------------------------------------------------------------------------
# Real training: TD3 on HalfCheetah-v5 (MuJoCo; exploration noise comes from numpy's global RNG)
# --------------------------------------------------------------------------------------------------
def test_td3_on_halfcheetah_checkpoints_and_isolation(tmp_path: Path) -> None:
    obs = np.linspace(-0.5, 0.5, 17)
    runs = {}
    for noisy in (True, False):
        recorder = Recorder(save_dir=tmp_path / str(noisy) if noisy else None, noisy=noisy, obs=obs)
        train(
            TD3Algorithm(), recorder, tmp_path, env_id="HalfCheetah-v5", total_steps=300,
            checkpoints=(0, 150, 300), learning_starts=100,
        )  # fmt: skip
        runs[noisy] = recorder
    assert runs[True].steps == runs[False].steps == [0, 150, 300]
    assert runs[True].actions[-1].shape == (6,)
    assert_identical(runs[True].final, runs[False].final)
    from stable_baselines3 import TD3

    loaded = TD3.load(runs[True].saved[-1], device="cpu")
    assert loaded.policy_delay == 2 and loaded.target_policy_noise == 0.2 and loaded.target_noise_clip == 0.5
    assert loaded.action_noise is not None
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0], runs[True].actions[-1])


def test_sb3_ppo_hands_out_checkpoints_at_the_requested_env_steps():
    from synbench.plugins import load_plugins
    from synbench.testing import check_algorithm

    plugins = load_plugins()
    ppo = plugins.algorithms.get("sb3-ppo")
    steps = check_algorithm(
        ppo,
        plugins.agents.get("halfcheetah"),
        checkpoints=(0, 96, 200),
        hyperparameters={"n_steps": 64, "batch_size": 32, "n_epochs": 1},
    )
    assert steps == [0, 96, 200]
