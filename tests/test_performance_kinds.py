"""Performance for any env: return, success, a named info value, with their energy indices and windows.

The core's kinds (synbench.standard_metrics) on made rollouts with known answers, then the `gymnasium`
agent's `performance` parameter on Gymnasium's own envs (Hopper, Pendulum), its automatic window and its
refusals, each one line at its key.
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

from synbench import AgentInfo, RolloutBatch, WindowSpec
from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.execution.collector import RolloutCollector
from synbench.plugins import create_plugin_manager, load_plugins
from synbench.standard_metrics import EEIndex, Performance, PerformanceEnergy

NO_FALL = {"terminate_when_unhealthy": False}


def batch(reward=None, task_score=None, work=None) -> RolloutBatch:
    """Two rollouts of three steps of a one-joint agent."""
    zeros = np.zeros((2, 3, 1))
    return RolloutBatch(
        zeros, zeros, None, None, None if work is None else np.asarray(work, float), None, None,
        np.zeros((2, 3)) if reward is None else np.asarray(reward, float), 0.01,
        task_score=None if task_score is None else np.asarray(task_score, float),
    )  # fmt: skip


def measure(metric, kind: str, rollouts: RolloutBatch):
    info = AgentInfo("x", {}, ("a",), ("a",), 0.01, kind, WindowSpec("fixed", 0, length=3))
    return metric.measure(CheckpointContext(rollouts, info, _settings()))


def _settings():
    from synbench.api import EvaluationSettings

    return EvaluationSettings(
        rollouts=2, steps=3, components=1, variant="reference", rule="simpson", signal="ctrl", align="none",
        window=WindowSpec("fixed", 0, length=3), static_distance=1.0, static_signal_std=0.0,
        exclude_flagged=False,
    )  # fmt: skip


def test_each_kind_reads_its_signal_after_the_last_step_and_divides_by_the_energy():
    work = [[1.0, 1.0, 2.0], [2.0, 2.0, 4.0]]  # 4 J and 8 J
    flags = [[0, 1, 1], [1, 1, 0]]  # the first ends in success, the second does not
    assert measure(Performance(), "success", batch(task_score=flags)) == 0.5
    assert measure(PerformanceEnergy(), "success", batch(task_score=flags, work=work)) == pytest.approx(1 / 8)
    values = [[3.0, 2.0, 0.5], [1.0, 1.0, 2.0]]  # a cost: 0.5 and 2.0 after the last step
    assert measure(Performance(), "cost", batch(task_score=values)) == pytest.approx(1.25)
    assert measure(EEIndex(), "cost", batch(task_score=values, work=work)) == pytest.approx(
        (2 / 4 + 0.5 / 8) / 2
    )
    assert measure(PerformanceEnergy(), "cost", batch(task_score=values, work=work)) is None
    assert measure(Performance(), "score", batch(task_score=values)) == pytest.approx(1.25)
    reward = [[1.0, 2.0, 3.0], [0.0, 0.0, 4.0]]
    assert measure(Performance(), "return", batch(reward=reward)) == pytest.approx(5.0)
    assert measure(PerformanceEnergy(), "return", batch(reward=reward, work=work)) == pytest.approx(
        (6 / 4 + 4 / 8) / 2
    )
    negative = [[1.0, 2.0, 3.0], [0.0, 0.0, -4.0]]  # a ratio of a negative return would reward spending
    assert measure(PerformanceEnergy(), "return", batch(reward=negative, work=work)) is None
    assert measure(EEIndex(), "success", batch(task_score=flags, work=work)) is None
    with pytest.raises(ValueError, match="reports no 'task_score' signal"):
        measure(Performance(), "success", batch())


def test_the_metric_table_gives_each_kind_its_direction_label_and_unit():
    table = {d.name: d for d in create_plugin_manager().metric_table().run}
    performance, per_energy, ee = table["performance"], table["performance_energy"], table["ee_index"]
    assert [performance.direction_for(k) for k in ("return", "success", "score", "cost")] == [
        "higher", "higher", "higher", "lower",
    ]  # fmt: skip
    assert performance.label_for("success") == "success rate" and performance.unit_for("success") == ""
    assert performance.unit_for("distance") == "m" and per_energy.unit_for("success") == "1/J"
    assert (
        per_energy.shown_for("success")
        and per_energy.shown_for("return")
        and not per_energy.shown_for("cost")
    )
    assert ee.shown_for("cost") and ee.unit_for("cost") == "1/J" and ee.unit_for("tracking_rms") == "1/(m·J)"


def agent():
    return load_plugins().agents.get("gymnasium")


def test_a_return_and_a_named_info_value_are_what_the_env_reported():
    params = {"id": "Hopper-v5", "kwargs": NO_FALL, "performance": {"kind": "info", "key": "x_position",
              "direction": "higher", "reduce": "mean"}}  # fmt: skip
    info = agent().info(params)
    assert info.performance == "score" and info.window == WindowSpec("distance", 200, distance=25.0)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(30, 3))
    plain = gymnasium.make("Hopper-v5", **NO_FALL)
    plain.reset(seed=5)
    steps = [plain.step(a) for a in actions]
    env = agent().make_env(params)
    env.reset(seed=5)
    scores = [env.step(a)[4]["synbench"]["task_score"] for a in actions]
    x = np.array([s[4]["x_position"] for s in steps])
    np.testing.assert_allclose(scores, np.cumsum(x) / np.arange(1, 31))  # the running mean, bit for bit
    collector = RolloutCollector(
        agent().make_env({**params, "performance": "return"}), 2, 20, seed=0, dt=info.dt
    )

    class Replay:
        def act(self, observation):
            return actions[0]

        def save(self, path):
            return None

    rollouts = collector.collect(Replay())
    returned = agent().info({**params, "performance": "return"})
    assert measure_with(returned, rollouts) == pytest.approx(rollouts.reward.sum(axis=1).mean())


def measure_with(info, rollouts):
    return Performance().measure(CheckpointContext(rollouts, info, None))


def test_windows_follow_the_episode_and_the_locomotion_ids_keep_their_hash():
    short = agent().info({"id": "Pendulum-v1"})  # a 200-step episode, no x_velocity: a fixed window
    assert short.window == WindowSpec("fixed", 40, length=160)
    assert agent().info({"id": "Pendulum-v1", "window_start": 100}).window == WindowSpec(
        "fixed", 100, length=100
    )
    assert agent().info({"id": "Pendulum-v1", "window_length": 50}).window == WindowSpec(
        "fixed", 40, length=50
    )
    hashed = agent().id_parameters({"id": "Hopper-v5", "kwargs": NO_FALL, "window_distance": 4.0})
    assert hashed == {  # what the agent resolved before performance, posture_joints and 'auto' existed
        "id": "Hopper-v5", "kwargs": NO_FALL, "window_start": 200, "window_distance": 4.0,
        "window_length": 500, "dt": 0.0,
    }  # fmt: skip
    assert agent().id_parameters({"id": "Pendulum-v1", "performance": "return"})["window_start"] == 40


GYM = (
    'seeds = 1\n[suite]\nname = "g"\n[algorithms.sac]\n[training]\nsteps = 100\n[evaluation]\nrollouts = 2\n'
)


@pytest.mark.parametrize(
    ("params", "where", "words"),
    [
        (
            '{ id = "Hopper-v5", performance = "sucess" }',
            "agents[0].params.performance",
            "Did you mean 'success'",
        ),
        (
            '{ id = "Hopper-v5", performance = "success" }',
            "agents[0].params.performance",
            "no info['is_success']",
        ),
        (
            '{ id = "Hopper-v5", performance = { kind = "info", key = "x_position" } }',
            "agents[0].params.performance.direction",
            "must be one of 'higher', 'lower', got nothing",
        ),
        (
            '{ id = "Hopper-v5", performance = { kind = "info", key = "nope", direction = "lower" } }',
            "agents[0].params.performance.key",
            "its numeric info keys: 'reward_ctrl'",
        ),
        (
            '{ id = "Hopper-v5", performance = { kind = "return", key = "x" } }',
            "agents[0].params.performance.key",
            "takes no key 'key'",
        ),
        ('{ id = "Pendulum-v1", window_start = 300 }', "agents[0].params.window_start", "200-step episode"),
        (
            '{ id = "Hopper-v5", window_length = 0 }',
            "agents[0].params.window_length",
            "an integer >= 1 or 'auto'",
        ),
        ('{ id = "Hopper-v5", posture_joints = "(" }', "agents[0].params.posture_joints", "not a regular"),
        ('{ id = "Hopper-v5", posture_joints = "foot" }', "agents[0].params.posture_joints", "selects 1 of"),
        ('{ id = "Pendulum-v1", posture_joints = "." }', "agents[0].params.posture_joints", "not one"),
        ('{ id = "no_such_module:Foo-v0" }', "agents[0].params.id", "module 'no_such_module', which is not"),
    ],
)
def test_every_bad_choice_is_refused_in_one_line_at_its_key(params, where, words, tmp_path, capsys):
    from synbench.cli import main

    path = tmp_path / "bad.toml"
    path.write_text(GYM + f'[[agents]]\nname = "gymnasium"\nparams = {params}\n')
    with pytest.raises(SystemExit) as exited:
        main(["validate", str(path)])
    lines = capsys.readouterr().err.strip().splitlines()
    assert exited.value.code == 2 and len(lines) == 1, lines
    assert lines[0].startswith(f"error: {path}: {where} ('gymnasium'): "), lines[0]
    assert words in lines[0] and lines[0].count("agent 'gymnasium'") == 0


def test_a_leaderboard_gives_each_column_the_unit_of_its_tables_performance_kind():
    from synbench_reports.tables import column_title

    from synbench.leaderboard import table_units
    from synbench.plugins import create_plugin_manager

    definitions = create_plugin_manager(load_entrypoints=False).metric_table().run
    success = table_units(definitions, "success")
    assert success["performance"] == "" and success["performance_energy"] == "1/J"
    assert table_units(definitions, "distance")["performance_energy"] == "m/J"
    assert table_units(definitions, "success", "energy_index")["performance_energy"] == "1/ctrl²"
    table = {"directions": {"performance_energy": "higher"}, "labels": {}, "units": success}
    title = column_title(table, "performance_energy", {"performance_energy": "m/J"})
    assert title == "performance_energy [1/J] ↑"  # the table's own unit, not the report-wide one
