"""The training's own log: episode statistics of the training env, algorithm scalars, train seconds.

Real MuJoCo envs and real SB3 / rsl-rl training (a few hundred env steps); the TensorBoard files read back
with TensorBoard's ``EventAccumulator``.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from conftest import pd_store, run_cli

from synbench.store import SCHEMA_VERSION, Store
from synbench.training_log import EPISODE_LENGTH, EPISODE_RETURN, TrainingLog, episode_statistics

SUITE = """
seeds = 1
[suite]
name = "training-log"
description = "the training log of a short run"
[[agents]]
name = "gymnasium"
label = "IP"
params = {{ id = "InvertedPendulum-v5", window_start = 0, window_length = 20 }}
[algorithms.{algorithm}]
hyperparameters = {hyperparameters}
[training]
steps = 600
checkpoint_every = 300
[evaluation]
rollouts = 3
steps = 40
"""


def _suite(tmp_path: Path, algorithm: str, hyperparameters: str) -> Path:
    path = tmp_path / f"{algorithm}.toml"
    path.write_text(SUITE.format(algorithm=algorithm, hyperparameters=hyperparameters))
    return path


def _scalars(log_dir: Path) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    (run,) = sorted(log_dir.iterdir())
    events = EventAccumulator(str(run))
    events.Reload()
    return {tag: [(e.step, e.value) for e in events.Scalars(tag)] for tag in events.Tags()["scalars"]}


def test_the_log_keeps_finite_scalars_and_hands_them_over_once():
    log = TrainingLog()
    log.log_scalar("train/loss", 1.5, 10)
    log.log_scalar("train/loss", float("nan"), 11)
    log.log_scalar("train/loss", "not a number", 12)
    log.log_scalar("", 1.0, 13)
    log.log_scalar("train/loss", np.float32(2.0), 14)
    assert log.take() == (("train/loss", 10, 1.5), ("train/loss", 14, 2.0))
    assert log.take() == ()


def test_the_episode_count_passes_everything_through_and_counts_steps_over_all_its_envs():
    log = TrainingLog()
    plain = gymnasium.make("InvertedPendulum-v5")
    wrapped = [episode_statistics(gymnasium.make("InvertedPendulum-v5"), log) for _ in range(2)]
    assert all(isinstance(env, gymnasium.Env) and env.spec.id == "InvertedPendulum-v5" for env in wrapped)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-3, 3, size=(120, 1)).astype(np.float32)
    expected_returns, steps = [], 0
    for env in wrapped:  # one env after the other: the count goes on over both
        env.reset(seed=4)
        plain.reset(seed=4)
        episode_return = 0.0
        for action in actions:
            got, want = env.step(action), plain.step(action)
            steps += 1
            np.testing.assert_array_equal(got[0], want[0])
            assert got[1:4] == want[1:4]
            episode_return += want[1]
            if want[2] or want[3]:
                expected_returns.append((steps, episode_return))
                episode_return = 0.0
                env.reset(seed=5)
                plain.reset(seed=5)
    entries = log.take()
    assert log.env_steps == steps == 240
    returns = [(step, value) for tag, step, value in entries if tag == EPISODE_RETURN]
    assert returns == expected_returns and len(returns) >= 2
    lengths = [value for tag, _, value in entries if tag == EPISODE_LENGTH]
    assert sum(lengths) <= steps and all(length >= 1 for length in lengths)


class _SlottedEnv:
    """An env of a third party that takes no new attributes (``__slots__``)."""

    __slots__ = ("steps",)

    def __init__(self) -> None:
        self.steps = 0

    def reset(self, seed=None):
        self.steps = 0
        return np.zeros(1), {}

    def step(self, action):
        self.steps += 1
        return np.zeros(1), 1.0, False, self.steps == 3, {}


def test_an_env_that_takes_no_count_runs_unlogged_with_a_warning():
    log = TrainingLog()
    with pytest.warns(RuntimeWarning, match="_SlottedEnv does not take the episode count"):
        env = episode_statistics(_SlottedEnv(), log)
    assert type(env) is _SlottedEnv and env.reset()[1] == {}
    assert [env.step(0)[3] for _ in range(3)] == [False, False, True]
    assert log.take() == () and log.env_steps == 0


def _sac_runs(tmp_path: Path, logged: bool) -> Path:
    suite = _suite(tmp_path, "sac", "{ learning_starts = 100, batch_size = 32 }")
    out = tmp_path / ("logged" if logged else "plain")
    ran = run_cli("run", str(suite), *(["--tensorboard"] if logged else []), "--out", str(out), "-q")
    assert ran.returncode == 0, ran.stderr
    return out


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_a_logged_sac_run_trains_exactly_as_an_unlogged_one(tmp_path):
    logged, plain = _sac_runs(tmp_path, True), _sac_runs(tmp_path, False)
    query = "SELECT step, metric, value FROM checkpoint_metrics ORDER BY step, metric"
    with sqlite3.connect(logged / "synbench.db") as a, sqlite3.connect(plain / "synbench.db") as b:
        assert a.execute(query).fetchall() == b.execute(query).fetchall()  # same training, bit for bit


@pytest.mark.slow  # slow set: a real SAC run, out of the 3-minute default run
def test_a_logged_sac_run_logs_its_episodes_losses_and_train_seconds(tmp_path):
    logged = _sac_runs(tmp_path, True)
    scalars = _scalars(logged / "tensorboard")
    episodes = scalars[EPISODE_RETURN]
    assert len(episodes) >= 5 and all(0 < step <= 600 for step, _ in episodes)
    assert [step for step, _ in episodes] == sorted(step for step, _ in episodes)
    for tag in ("train/actor_loss", "train/critic_loss", "train/ent_coef"):
        assert tag in scalars and all(100 <= step <= 600 for step, _ in scalars[tag])  # after learning_starts
        assert scalars[tag][-1][0] == 600  # the last update's values, logged after the last checkpoint
    assert [step for step, _ in scalars["time/train_seconds"]] == [300, 600]
    store = Store.open(logged)
    (cell,) = store.cells()
    seconds = [c["train_seconds"] for c in store.checkpoints(cell["id"])]
    assert len(seconds) == 2 and all(s > 0 for s in seconds)
    assert sum(seconds) <= cell["train_seconds"] + 1e-6  # the cell's training time holds its parts


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_a_logged_ppo_run_logs_its_losses_once_per_iteration(tmp_path):
    suite = _suite(tmp_path, "ppo", "{ num_envs = 2, num_steps_per_env = 50 }")
    text = suite.read_text().replace("steps = 600", "steps = 300")
    suite.write_text(text.replace("checkpoint_every = 300", "checkpoint_every = 100"))  # its iterations
    ran = run_cli("run", str(suite), "--tensorboard", "--out", str(tmp_path / "out"), "-q")
    assert ran.returncode == 0, ran.stderr
    scalars = _scalars(tmp_path / "out" / "tensorboard")
    for name in ("value", "surrogate", "entropy"):
        assert [step for step, _ in scalars[f"train/loss_{name}"]] == [100, 200, 300]
    assert all(0 < step <= 300 for step, _ in scalars[EPISODE_LENGTH])  # both envs' steps, summed


def test_a_version_2_store_reads_without_train_seconds_and_migrates(tmp_path):
    out = pd_store(tmp_path, "v2")
    with sqlite3.connect(out / "synbench.db") as db:  # what synbench wrote before schema version 3
        db.execute("ALTER TABLE checkpoints DROP COLUMN train_seconds")
        db.execute("UPDATE meta SET value = '2' WHERE key = 'schema_version'")
    store = Store.open(out)
    assert store.schema_version == 2
    (cell,) = store.cells()
    assert [c["train_seconds"] for c in store.checkpoints(cell["id"])] == [None]
    store.close()
    store = Store.create(out)
    assert store.schema_version == SCHEMA_VERSION == 3
    assert [c["train_seconds"] for c in store.checkpoints(cell["id"])] == [None]
    store.close()


@pytest.mark.parametrize("losses", [{"value": 1.0, "surrogate": None}, None, (1.0, 2.0)])
def test_ppo_losses_are_logged_from_what_update_returns_and_returned_unchanged(losses):
    from synbench_rsl_rl.algorithm import log_losses

    class Alg:
        def update(self):
            return losses

    alg, log = Alg(), TrainingLog()
    log_losses(alg, 100, log.log_scalar)
    assert alg.update() is losses and alg.update() is losses
    logged = [("train/loss_value", 100, 1.0), ("train/loss_value", 200, 1.0)]
    assert list(log.take()) == (logged if isinstance(losses, dict) else [])


def test_sb3s_logged_values_are_forwarded_as_floats_whatever_their_array_type():
    import torch
    from synbench_sb3.scalars import ForwardingWriter

    got = []
    writer = ForwardingWriter(lambda tag, value, step: got.append((tag, value, step)))
    values = {
        "train/actor_loss": torch.tensor(1.5),
        "train/critic_loss": np.float32(2.5),
        "train/ent_coef": np.array([0.25]),
        "train/n_updates": 7,
        "train/flag": True,
        "train/many": np.ones(3),
        "train/name": "sac",
        "rollout/ep_rew_mean": 3.0,
    }
    writer.write(values, {}, step=120)
    assert got == [
        ("train/actor_loss", 1.5, 120),
        ("train/critic_loss", 2.5, 120),
        ("train/ent_coef", 0.25, 120),
        ("train/n_updates", 7.0, 120),
    ]
