"""`synbench evaluate`: checkpoints trained elsewhere (plain SB3, rl-zoo3, rsl-rl) and kept by a synbench run.

Every model here is real: trained in the test by plain Stable-Baselines3 (tiny budgets), or by a tiny
`synbench run` that keeps its models (SAC and rsl-rl PPO).
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import pickle
import shutil
import zipfile
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import run_cli

from synbench.config.overlay import overlay
from synbench.errors import SynbenchError
from synbench.planning import EvaluateOptions, parse_settings, plan_evaluation
from synbench.plugins import load_plugins
from synbench.rollout import RolloutBatch
from synbench.runner import execute
from synbench.store import Store

pytestmark = pytest.mark.xdist_group("evaluate")  # one xdist worker: its module fixtures train once

ENV = "Hopper-v5"
NO_FALL = "agent.kwargs.terminate_when_unhealthy=false"
EVALUATION = (
    "evaluation.rollouts=3",
    "evaluation.steps=60",
    "evaluation.window={ start = 10, distance = 0.2 }",
)


def sets(*extra: str) -> list[str]:
    return [arg for item in (*EVALUATION, *extra) for arg in ("--set", item)]


def train_sb3(algorithm: str, seed: int, folder: Path, steps: int = 200, every: int = 100) -> None:
    """A plain Stable-Baselines3 run with SB3's CheckpointCallback: rl_model_<steps>_steps.zip files."""
    import gymnasium
    import stable_baselines3
    from stable_baselines3.common.callbacks import CheckpointCallback

    env = gymnasium.make(ENV, terminate_when_unhealthy=False)
    model = getattr(stable_baselines3, algorithm.upper())(
        "MlpPolicy",
        env,
        seed=seed,
        device="cpu",
        learning_starts=50,
        batch_size=16,
        buffer_size=500,
        policy_kwargs={"net_arch": [16, 16]},
    )
    model.learn(steps, callback=CheckpointCallback(every, str(folder), name_prefix="rl_model"))
    model.save(folder / "final")  # num_timesteps = steps, the same step as rl_model_<steps>_steps.zip


def plain_sb3_runs(root: Path, seeds: tuple[int, ...]) -> Path:
    """``root/<algorithm>/run<seed>/rl_model_{100,200}_steps.zip`` from plain SB3, SAC and TD3."""
    for algorithm in ("sac", "td3"):
        for seed in seeds:
            train_sb3(algorithm, seed, root / algorithm / f"run{seed}")
            (root / algorithm / f"run{seed}" / "final.zip").unlink()
    return root


@pytest.fixture(scope="module")
def sb3_runs(tmp_path_factory) -> Path:
    """checkpoints/<algorithm>/run0/rl_model_{100,200}_steps.zip: one SAC and one TD3 run of plain SB3."""
    return plain_sb3_runs(tmp_path_factory.mktemp("sb3") / "checkpoints", seeds=(0,))


@pytest.fixture
def sb3_two_seeds(sb3_runs, tmp_path) -> Path:
    """:func:`sb3_runs` copied, with a second seed of each algorithm (run1): 2 SAC and 2 TD3 runs."""
    root = tmp_path / "checkpoints"
    shutil.copytree(sb3_runs, root)
    return plain_sb3_runs(root, seeds=(1,))


def evaluate(inputs, out: Path, *settings: str, **options) -> list:
    """Plan and run an evaluation in this process; the store's finished cells."""
    plugins = load_plugins()
    plan = plan_evaluation(
        [Path(p) for p in inputs], EvaluateOptions(sets=settings, out=out, **options), plugins
    )
    outcomes = execute(plan, workers=1, plugins=plugins)
    assert all(o.status == "done" for o in outcomes), [o.error for o in outcomes]
    store = Store.open(out)
    try:
        return [
            {**c, "checkpoints": store.checkpoints(c["id"]), "run_metrics": store.run_metrics(c["id"])}
            for c in store.cells(store.latest_run()["cells"])
        ]
    finally:
        store.close()


# --------------------------------------------------------------------------------------------------
# A directory of SB3 checkpoints made outside synbench
# --------------------------------------------------------------------------------------------------
@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_plain_sb3_checkpoints_are_evaluated_and_read_like_any_store(sb3_two_seeds, tmp_path):
    sb3_runs = sb3_two_seeds
    out = tmp_path / "evaluated"
    result = run_cli(
        "evaluate",
        str(sb3_runs),
        "--env",
        ENV,
        *sets(NO_FALL),
        "--out",
        str(out),
        "--workers",
        "1",
        "--quiet",
    )
    assert result.returncode == 0, result.stderr
    store = Store.open(out)
    try:
        cells = store.cells(store.latest_run()["cells"])
        assert sorted((c["algorithm"], c["seed"]) for c in cells) == [
            ("sac", 0),
            ("sac", 1),
            ("td3", 0),
            ("td3", 1),
        ]  # fmt: skip  (the algorithm read from each file's policy class, the seed its run's place)
        assert {c["status"] for c in cells} == {"done"} and {c["agent_label"] for c in cells} == {ENV}
        for cell in cells:
            evaluated = cell["evaluated"]
            assert evaluated["not_trained"] and evaluated["source"]["kind"] == "model files"
            assert [cp["step"] for cp in evaluated["checkpoints"]] == [100, 200]
            for checkpoint in evaluated["checkpoints"]:
                digest = hashlib.sha256(Path(checkpoint["path"]).read_bytes()).hexdigest()
                assert checkpoint["sha256"] == digest
            assert [cp["step"] for cp in store.checkpoints(cell["id"])] == [100, 200]
            assert store.run_metrics(cell["id"])["fsa"] is not None
        sac = next(c for c in cells if c["algorithm"] == "sac" and c["seed"] == 1)
        stored = RolloutBatch.load(out / store.checkpoints(sac["id"])[1]["rollout_file"])
    finally:
        store.close()
    # the stored rollouts are what plain SB3 does with the file, step for step
    from stable_baselines3 import SAC

    model = SAC.load(
        next(p for p in sac["evaluated"]["checkpoints"] if p["step"] == 200)["path"], device="cpu"
    )
    env = load_plugins().agents.get("gymnasium").make_env(sac["agent_params"])
    obs, _ = env.reset(seed=1_000_003 + 1000 * 1 + 2)  # evaluation.seed + 1000 · seed + rollout 2
    for t in range(stored.n_steps):
        action = model.predict(obs, deterministic=True)[0]
        np.testing.assert_array_equal(action, stored.action[2, t])
        obs = env.step(action)[0]
    report = run_cli("report", str(out), "--format", "md")
    assert report.returncode == 0, report.stderr
    assert "| sac | 2 |" in report.stdout and "| td3 | 2 |" in report.stdout
    assert (
        "4 of 4 runs evaluated from existing checkpoints (model files) by synbench evaluate" in report.stdout
    )
    baseline = tmp_path / "baseline.json"
    assert run_cli("baseline", str(out), "-o", str(baseline)).returncode == 0
    check = run_cli("check", str(out), "--baseline", str(baseline))
    assert check.returncode == 0, check.stdout + check.stderr


# --------------------------------------------------------------------------------------------------
# An rl-zoo3 log folder
# --------------------------------------------------------------------------------------------------
def zoo_experiment(logs: Path, algorithm: str, run: Path, config: dict | None = None) -> Path:
    """logs/<algo>/Hopper-v5_1/ as rl-zoo3's ExperimentManager writes it (yaml.dump of OrderedDicts)."""
    folder = logs / algorithm / f"{ENV}_1"
    params = folder / ENV
    params.mkdir(parents=True)
    for file in run.glob("rl_model_*_steps.zip"):
        shutil.copy(file, folder / file.name)
    shutil.copy(run / "rl_model_200_steps.zip", folder / f"{ENV}.zip")  # the final model, same step
    shutil.copy(run / "rl_model_100_steps.zip", folder / "best_model.zip")
    args = OrderedDict(
        [
            ("algo", algorithm),
            ("env", ENV),
            ("env_kwargs", {"terminate_when_unhealthy": False}),
            ("seed", 2718),
        ]
    )
    (params / "args.yml").write_text(yaml.dump(args))
    hyper = OrderedDict(
        [("learning_starts", 50), ("n_timesteps", 200.0), ("policy", "MlpPolicy"), *(config or {}).items()]
    )
    (params / "config.yml").write_text(yaml.dump(hyper))
    return folder


def test_an_rl_zoo3_log_folder_names_its_algorithm_env_and_kwargs(sb3_runs, tmp_path):
    logs = tmp_path / "logs"
    zoo_experiment(logs, "sac", sb3_runs / "sac" / "run0")
    zoo_experiment(logs, "td3", sb3_runs / "td3" / "run0")
    assert (
        "!!python/object/apply:collections.OrderedDict"
        in (logs / "sac" / f"{ENV}_1" / ENV / "args.yml").read_text()
    )
    cells = evaluate([logs], tmp_path / "out", *EVALUATION)
    assert sorted(c["algorithm"] for c in cells) == ["sac", "td3"]
    for cell in cells:
        assert cell["agent"] == "gymnasium" and cell["agent_params"]["kwargs"] == {
            "terminate_when_unhealthy": False
        }
        assert [cp["step"] for cp in cell["checkpoints"]] == [
            100,
            200,
        ]  # best_model and the final model left out
        source = cell["evaluated"]["source"]
        assert source["kind"] == "rl-zoo3" and source["training_seed"] == 2718
        assert source["rl_zoo3_config"]["policy"] == "MlpPolicy"
    plan = plan_evaluation([logs], EvaluateOptions(sets=EVALUATION, out=tmp_path / "again"), load_plugins())
    assert any("best_model.zip: left out" in note for note in plan.notes)
    assert any(f"{ENV}.zip: left out, it is at step 200" in note for note in plan.notes)


def test_an_rl_zoo3_run_with_normalised_observations_is_refused_and_nothing_is_written(sb3_runs, tmp_path):
    logs = tmp_path / "logs"
    zoo_experiment(logs, "sac", sb3_runs / "sac" / "run0", config={"normalize": True})
    out = tmp_path / "out"
    result = run_cli("evaluate", str(logs), "--out", str(out))
    assert result.returncode == 2
    assert "normalize = True; this run used observation normalisation (VecNormalize)" in result.stderr
    assert "Traceback" not in result.stderr and not out.exists()


# --------------------------------------------------------------------------------------------------
# A synbench store with kept models, re-evaluated under other settings
# --------------------------------------------------------------------------------------------------
SUITE = f"""
seeds = 2
[suite]
name = "kept"
[[agents]]
name = "gymnasium"
label = "Hopper"
params = {{ id = "{ENV}", kwargs = {{ terminate_when_unhealthy = false }} }}
evaluation = {{ variability = {{ kind = "motor_noise", std = 0.05 }} }}  # the entry's own, not the suite's
[algorithms.sac]
hyperparameters = {{ learning_starts = 50, batch_size = 16, buffer_size = 500, net_arch = [16, 16] }}
[algorithms.ppo.hyperparameters]
num_envs = 2
num_steps_per_env = 50
num_mini_batches = 2
num_learning_epochs = 1
actor_hidden_dims = [16, 16]
critic_hidden_dims = [16, 16]
[training]
steps = 200
checkpoint_every = 100
[evaluation]
rollouts = 3
steps = 60
window = {{ start = 10, distance = 0.2 }}
"""


@pytest.fixture(scope="module")
def kept_store(tmp_path_factory) -> Path:
    """A finished `synbench run` (SAC and rsl-rl PPO, 2 seeds) that kept every checkpoint's model file."""
    root = tmp_path_factory.mktemp("kept")
    (root / "kept.toml").write_text(SUITE)
    result = run_cli(
        "run", str(root / "kept.toml"), "--out", str(root / "store"), "--keep-models", "all", "--quiet"
    )
    assert result.returncode == 0, result.stderr
    return root / "store"


def _by_origin(cells: list) -> dict:
    return {c["evaluated"]["source"]["cell"]: c for c in cells}


@pytest.mark.slow  # slow set: the kept store's training, out of the 3-minute default run
def test_a_store_reevaluated_with_its_own_settings_reproduces_it_and_other_settings_make_other_cells(
    kept_store, tmp_path
):
    store = Store.open(kept_store)
    try:
        trained = {c["id"]: {**c, "checkpoints": store.checkpoints(c["id"])} for c in store.cells()}
    finally:
        store.close()
    assert {c["algorithm"] for c in trained.values()} == {"sac", "ppo"}
    same = _by_origin(evaluate([kept_store], tmp_path / "same"))
    assert same.keys() == trained.keys()
    for origin, cell in same.items():
        assert cell["id"] != origin  # evaluated, not trained: its own identity
        assert cell["seed"] == trained[origin]["seed"]
        for mine, theirs in zip(cell["checkpoints"], trained[origin]["checkpoints"], strict=True):
            assert mine["step"] == theirs["step"] and mine["metrics"] == theirs["metrics"]  # exactly
    wider = _by_origin(evaluate([kept_store], tmp_path / "wider", "evaluation.rollouts=4"))
    for origin, cell in wider.items():
        assert cell["id"] not in (origin, same[origin]["id"])
        batch = RolloutBatch.load(tmp_path / "wider" / cell["checkpoints"][-1]["rollout_file"])
        assert batch.n_rollouts == 4
        assert cell["checkpoints"][-1]["metrics"]["sa"] != same[origin]["checkpoints"][-1]["metrics"]["sa"]
    plan = plan_evaluation([kept_store], EvaluateOptions(out=tmp_path / "same"), load_plugins())
    assert len(plan.skipped) == len(trained) and not plan.to_run  # resumable: the same cells are done
    # the entry's own motor noise was kept above (or the metrics would differ); --set chooses for all
    noise = {"kind": "motor_noise", "std": 0.05, "scale": None}
    assert [_variability(tmp_path / "same", c["id"]) for c in same.values()] == [noise] * len(same)
    plain = _by_origin(evaluate([kept_store], tmp_path / "plain", 'evaluation.variability={kind="none"}'))
    for origin, cell in plain.items():
        assert _variability(tmp_path / "plain", cell["id"])["kind"] == "none"
        assert cell["checkpoints"][-1]["metrics"]["sa"] != same[origin]["checkpoints"][-1]["metrics"]["sa"]


@pytest.mark.slow  # slow set (CI's second step): two protocols' evaluations, about 25 s
def test_the_robustness_check_reevaluates_the_kept_models_under_each_protocol(kept_store, tmp_path):
    out = tmp_path / "grid"
    args = (
        "robustness",
        str(kept_store),
        "--out",
        str(out),
        "--protocol",
        "none",
        "--protocol",
        "signal-0.1",
    )
    result = run_cli(*args, "--workers", "2")
    assert result.returncode == 0, result.stderr
    document = json.loads((out / "robustness.json").read_text())
    assert [p["name"] for p in document["protocols"]] == ["none", "signal-0.1"]
    assert {p["store"] for p in document["protocols"]} == {str(out / "none"), str(out / "signal-0.1")}
    for name, kind in (("none", "none"), ("signal-0.1", "signal_noise")):
        store = Store.open(out / name)
        try:
            ids = [c["id"] for c in store.cells()]
        finally:
            store.close()
        assert len(ids) == 4 and {_variability(out / name, i)["kind"] for i in ids} == {kind}
    (claim,) = [c for c in document["claims"] if c["key"].endswith("| performance | sac vs ppo")]
    assert set(claim["protocols"]) == {"none", "signal-0.1"}
    assert claim["verdict"] in document["verdicts"]
    assert "Claims across the evaluation protocols" in result.stdout
    again = run_cli(*args)  # resumable: every cell is done, nothing is evaluated twice
    assert again.returncode == 0, again.stderr
    cost = json.loads((out / "robustness.json").read_text())["cell_seconds"]
    assert cost == document["cell_seconds"] and all(v > 0 for v in cost.values())  # the stores' own times
    refused = run_cli("robustness", str(kept_store), "--out", str(out), "--protocol", "motor-9")
    assert (
        refused.returncode == 2 and "unknown protocol 'motor-9'; the grid's protocols: none" in refused.stderr
    )


def _variability(root: Path, cell_id: str) -> dict:
    """The variability a stored cell was evaluated with (its spec's settings)."""
    store = Store.open(root)
    try:
        (text,) = store.connection.execute("SELECT spec_json FROM cells WHERE id = ?", (cell_id,)).fetchone()
    finally:
        store.close()
    return json.loads(text)["settings"]["variability"]


@pytest.mark.slow  # slow set: the kept store's training, out of the 3-minute default run
def test_the_store_itself_is_never_the_output(kept_store):
    with pytest.raises(SynbenchError, match="--out is the store being re-evaluated"):
        plan_evaluation([kept_store], EvaluateOptions(out=kept_store), load_plugins())


@pytest.mark.slow  # slow set: the kept store's training, out of the 3-minute default run
def test_rsl_rl_checkpoints_outside_a_store_take_their_step_from_the_file(kept_store, tmp_path):
    kept = sorted((kept_store / "cells").glob("Hopper-ppo-s0-*/models/*.pt"))
    assert [p.name for p in kept] == ["100.pt", "200.pt"]
    loose = tmp_path / "rsl"
    loose.mkdir()
    shutil.copy(kept[1], loose / "model_2.pt")
    import torch

    saved = torch.load(kept[0], weights_only=True)
    del saved["infos"]  # as OnPolicyRunner.save writes it without synbench's infos
    torch.save(saved, loose / "model_1.pt")
    options = EvaluateOptions(
        env=ENV,
        sets=(NO_FALL, *EVALUATION, "hyperparameters.num_envs=2", "hyperparameters.num_steps_per_env=50",
              "hyperparameters.actor_hidden_dims=[16, 16]", "hyperparameters.critic_hidden_dims=[16, 16]"),
        out=tmp_path / "out",
    )  # fmt: skip
    (cell,) = plan_evaluation([loose], options, load_plugins()).cells
    assert cell.algorithm == "ppo"  # claimed by the rsl-rl plugin: a .pt with an actor_state_dict
    checkpoints = cell.evaluated["checkpoints"]
    assert [(c["step"], Path(c["path"]).name) for c in checkpoints] == [
        (100, "model_1.pt"),
        (200, "model_2.pt"),
    ]
    assert checkpoints[0]["step_source"].startswith(
        "the checkpoint's iter × num_envs × num_steps_per_env (1 × 100)"
    )
    assert checkpoints[1]["step_source"] == "the checkpoint's infos['env_steps']"
    wrong = EvaluateOptions(env=ENV, sets=(NO_FALL, *EVALUATION), out=tmp_path / "out")  # default [256, 256]
    with pytest.raises(SynbenchError, match="its actor does not fit the hyperparameters"):
        plan_evaluation([loose], wrong, load_plugins())


# --------------------------------------------------------------------------------------------------
# Safety, refusals, settings
# --------------------------------------------------------------------------------------------------
class _MakesADirectory:
    def __init__(self, path: str) -> None:
        self.path = path

    def __reduce__(self):
        return (os.mkdir, (self.path,))


def test_a_model_file_runs_no_code_when_synbench_loads_it(sb3_runs, tmp_path):
    """A pickled entry with a payload: SB3's own load runs it; synbench's does not."""
    marker = tmp_path / "payload-ran"
    evil = tmp_path / "evil" / "rl_model_100_steps.zip"
    evil.parent.mkdir()
    with (
        zipfile.ZipFile(sb3_runs / "sac" / "run0" / "rl_model_100_steps.zip") as source,
        zipfile.ZipFile(evil, "w") as target,
    ):
        for item in source.infolist():
            content = source.read(item.filename)
            if item.filename == "data":
                data = json.loads(content)
                data["lr_schedule"][":serialized:"] = base64.b64encode(
                    pickle.dumps(_MakesADirectory(str(marker)))
                ).decode()
                content = json.dumps(data).encode()
            target.writestr(item, content)
    plan = plan_evaluation(
        [evil.parent],
        EvaluateOptions(env=ENV, sets=(NO_FALL, *EVALUATION), out=tmp_path / "o"),
        load_plugins(),
    )
    assert plan.cells[0].algorithm == "sac" and not marker.exists()
    from stable_baselines3 import SAC

    SAC.load(evil, device="cpu")  # the library's plain loader unpickles the entry
    assert marker.exists()


@pytest.mark.parametrize(
    ("inputs", "options", "message"),
    [
        (["missing"], {}, "missing: no such file or directory; give model files"),
        (["junk.zip"], {"algorithm": "sac", "env": ENV}, "junk.zip: not a Stable-Baselines3 model"),
        (["sac/run0"], {"algorithm": "td3", "env": ENV}, "the file was made by another algorithm than TD3"),
        (["sac/run0"], {"env": "Walker2d-v5"}, "trained with observation_space of shape (11,)"),
        (["sac/run0"], {}, "which env were these checkpoints trained on? Give --env ID"),
        (["sac/run0"], {"env": "CartPole-v1"}, "has the action space Discrete(2)"),
        (
            ["sac/run0"],
            {"env": ENV, "sets": ("evaluation.rollouts=1",)},
            "evaluation.rollouts: Input should be greater than or equal to 2",
        ),
        (
            ["sac/run0"],
            {"env": ENV, "sets": ("rollouts=5",)},
            "--set rollouts=5: expected KEY=VALUE with KEY one of",
        ),
        (["sac/run0"], {"env": ENV, "step": 5}, "--step: give it with exactly one model file"),
        (["sac/run0"], {"env": ENV, "algorithm": "pd"}, "algorithm 'pd' cannot load model files"),
    ],
)
def test_bad_inputs_are_refused_in_one_line(sb3_runs, tmp_path, inputs, options, message):
    (tmp_path / "junk.zip").write_bytes(b"not a zip")  # beside, not inside, the shared runs
    paths = [tmp_path / p if p in ("missing", "junk.zip") else sb3_runs / p for p in inputs]
    with pytest.raises(SynbenchError) as caught:
        plan_evaluation(paths, EvaluateOptions(out=tmp_path / "out", **options), load_plugins())
    assert message in str(caught.value) and "\n" not in str(caught.value)
    assert not (tmp_path / "out").exists()


def test_a_refusal_on_the_command_line_exits_2_and_writes_nothing(sb3_runs, tmp_path):
    out = tmp_path / "out"
    result = run_cli(
        "evaluate", str(sb3_runs / "sac"), "--env", ENV, "--set", "evaluation.steps=1", "--out", str(out)
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "evaluation.steps: Input should be greater than or equal to 2" in result.stderr
    # one line: no MuJoCo compiler warning from probing an env nobody asked for (the gymnasium agent's
    # default HalfCheetah-v5, whose XML uses the deprecated settotalmass)
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert not out.exists()


def test_sac_and_td3_pass_the_conformance_kit_with_their_model_files():
    from synbench.testing import check_algorithm

    plugins = load_plugins()
    agent, params = (
        plugins.agents.get("gymnasium"),
        {"id": ENV, "kwargs": {"terminate_when_unhealthy": False}},
    )
    tiny = {"learning_starts": 20, "batch_size": 8, "buffer_size": 100, "net_arch": [8, 8]}
    for name in ("sac", "td3"):
        assert check_algorithm(plugins.algorithms.get(name), agent, params, (20, 40), tiny) == [20, 40]


def test_settings_are_toml_values_under_three_prefixes():
    parsed = parse_settings(
        [
            "evaluation.rollouts=5",
            "agent.kwargs.reset_noise_scale=0.2",
            "evaluation.variant=vaf",
            "hyperparameters.net_arch=[8, 8]",
            "evaluation.window={ start = 3 }",
        ]
    )
    assert parsed == {
        "evaluation": {"rollouts": 5, "variant": "vaf", "window": {"start": 3}},
        "agent": {"kwargs": {"reset_noise_scale": 0.2}},
        "hyperparameters": {"net_arch": [8, 8]},
    }
    # a variability replaces the stored one whole: motor noise's std does not carry over to kind none
    stored = {"rollouts": 10, "variability": {"kind": "motor_noise", "std": 0.02}, "window": {"start": 1}}
    given = parse_settings(['evaluation.variability={kind="none"}', "evaluation.window={ length = 9 }"])
    assert overlay(stored, given["evaluation"], "evaluation") == {
        "rollouts": 10,
        "variability": {"kind": "none"},
        "window": {"start": 1, "length": 9},
    }
    with pytest.raises(SynbenchError, match=r"evaluation\.rollouts is set twice"):
        parse_settings(["evaluation.rollouts=5", "evaluation.rollouts=6"])
