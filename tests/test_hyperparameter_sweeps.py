"""Sweeps over algorithm hyperparameters: configurations, cell ids, validation, slices, reports.

The suite is real (Arm3D with SAC and the PD controller); only the PD sweep is run end to end (no
training), the rest is planning, which builds the real envs.
"""

from __future__ import annotations

import json

import pytest
from conftest import REPO, run_cli

from synbench.config.suite import parse_suite
from synbench.errors import SuiteError, SynbenchError
from synbench.execution.cells import expand_cells
from synbench.plugins import create_plugin_manager
from synbench.selection import select_cells

BASE = {
    "seeds": 2,
    "suite": {"name": "sweeps", "description": "hyperparameter sweeps"},
    "agents": [{"name": "arm3d", "label": "Arm", "params": {"dof": 3, "task": "line"}}],
    "algorithms": {"sac": {"hyperparameters": {"learning_starts": 100}}, "pd": {}},
    "training": {"steps": 600, "checkpoint_every": 200},
    "evaluation": {"rollouts": 3, "steps": 720},
}


def _with_sweep(sweep: dict, label: str | None = "Arm") -> dict:
    entry = {"name": "arm3d", "params": {"dof": 3, "task": "line"}, "sweep": sweep}
    if label is not None:
        entry["label"] = label
    return {**BASE, "agents": [*BASE["agents"], entry]}


def _cells(raw: dict):
    return expand_cells(parse_suite(raw, "s.toml"), create_plugin_manager())


def test_a_hyperparameter_sweep_adds_one_configuration_per_value_running_its_algorithm_only():
    plain = _cells(BASE)
    swept = _cells(_with_sweep({"hyperparameter": "sac.ent_coef", "values": [0.01, 0.1]}))
    assert [c.id for c in swept[: len(plain)]] == [c.id for c in plain]  # unswept cells keep their ids
    added = swept[len(plain) :]
    assert [(c.agent_label, c.algorithm, c.seed) for c in added] == [
        ("Arm[sac.ent_coef=0.01]", "sac", 0),
        ("Arm[sac.ent_coef=0.01]", "sac", 1),
        ("Arm[sac.ent_coef=0.1]", "sac", 0),
        ("Arm[sac.ent_coef=0.1]", "sac", 1),
    ]
    assert [c.hyperparameters["ent_coef"] for c in added] == [0.01, 0.01, 0.1, 0.1]
    assert all(c.hyperparameters["learning_starts"] == 100 for c in added)  # over the suite's table
    assert [c.sweep for c in added[::2]] == [("sac.ent_coef", 0.01), ("sac.ent_coef", 0.1)]
    changed = _cells(_with_sweep({"hyperparameter": "sac.ent_coef", "values": [0.01, 0.2]}))
    ids = {c.id for c in swept}
    assert [c.id in ids for c in changed[len(plain) :]] == [True, True, False, False]  # a changed value: new


def test_a_hyperparameter_sweep_without_a_label_suffixes_the_default_label_and_slices_select_it():
    cells = _cells(_with_sweep({"hyperparameter": "pd.k", "values": [1500.0, 3000.0]}, label=None))
    labels = {c.agent_label for c in cells if c.sweep}
    assert labels == {"arm3d(dof=3,task=line)[pd.k=1500.0]", "arm3d(dof=3,task=line)[pd.k=3000.0]"}
    assert {c.agent_label for c in select_cells(cells, ["sweep=pd.k"])} == labels
    chosen = select_cells(cells, ["pd.k=1500"])  # a number matches a number of equal value
    assert [c.agent_label for c in chosen] == ["arm3d(dof=3,task=line)[pd.k=1500.0]"] * 2
    assert len(select_cells(cells, ["pd.k=3000"])) == 4  # the unswept pd cells have k = 3000 too
    with pytest.raises(SynbenchError, match=r"sac\.ent_coef takes 'auto' in this suite"):
        select_cells(cells, ["sac.ent_coef=0.5"])


@pytest.mark.parametrize(
    ("sweep", "message"),
    [
        (
            {"hyperparameter": "td3.tau", "values": [0.01]},
            r"agents\[1\]\.sweep\.hyperparameter: algorithm 'td3' is not listed in the suite's",
        ),
        (
            {"hyperparameter": "sac.ent_coeff", "values": [0.01]},
            r"agents\[1\]\.sweep\.hyperparameter: algorithm 'sac' has no hyperparameter 'ent_coeff'.*Did you "
            r"mean 'ent_coef'\?",
        ),
        (
            {"hyperparameter": "sac.ent_coef", "values": [0.01, -1.0]},
            r"agents\[1\]\.sweep\.values\[1\] \(sac\.ent_coef = -1\.0\): algorithm 'sac': invalid value",
        ),
        (
            {"hyperparameter": "sac.target_entropy", "values": [-3.0, 5.0]},
            r"agents\[1\]\.sweep\.values\[1\] \(sac\.target_entropy = 5\.0\): 5\.0 exceeds the largest",
        ),
        ({"param": "dof", "hyperparameter": "sac.tau", "values": [1]}, r"give either 'param'.*exactly one"),
        (
            {"hyperparameter": "ent_coef", "values": [1]},
            r"sweep\.hyperparameter: String should match pattern",
        ),
    ],
)
def test_a_bad_hyperparameter_sweep_is_refused_at_its_key_path(sweep, message):
    with pytest.raises(SuiteError, match=message):
        _cells(_with_sweep(sweep))


def test_the_suites_own_target_entropy_is_refused_with_its_key_path():
    raw = {**BASE, "algorithms": {"sac": {"hyperparameters": {"target_entropy": 3.0}}}}
    with pytest.raises(SuiteError, match=r"s\.toml: algorithms\.sac\.hyperparameters\.target_entropy: 3\.0 "):
        _cells(raw)
    fixed = {**BASE, "algorithms": {"sac": {"hyperparameters": {"target_entropy": 3.0, "ent_coef": 0.1}}}}
    assert _cells(fixed)  # a fixed α ignores the target


ENTRY = {"name": "arm3d", "label": "Arm", "params": {"dof": 3, "task": "line"}}


def _alone(sweep: dict | None, algorithms: dict, training: dict | None, **extra) -> dict:
    """A suite of one Arm3D entry (swept by ``sweep``, if given) and ``algorithms`` only."""
    raw = {**BASE, "agents": [{**ENTRY, **({"sweep": sweep} if sweep else {})}], "algorithms": algorithms}
    if training is None:
        del raw["training"]
    else:
        raw["training"] = training
    return {**raw, **extra}


def test_a_refused_table_key_is_located_in_the_table_even_when_another_key_is_swept():
    raw = _alone(
        {"hyperparameter": "sac.ent_coef", "values": ["auto", 0.1]},
        {"sac": {"hyperparameters": {"target_entropy": 100.0}}},
        BASE["training"],
    )
    with pytest.raises(
        SuiteError, match=r"s\.toml: algorithms\.sac\.hyperparameters\.target_entropy: 100\.0 "
    ):
        _cells(raw)


def test_a_schedule_refused_for_a_sweep_value_names_the_value_and_the_schedule():
    raw = _alone(
        {"hyperparameter": "ppo.num_steps_per_env", "values": [64, 100]},
        {"ppo": {}},
        {"steps": 1024, "checkpoints": 2},
    )
    with pytest.raises(
        SuiteError,
        match=r"s\.toml: agents\[0\]\.sweep\.values\[1\] \(ppo\.num_steps_per_env = 100\) on the schedule of "
        r"training: algorithm 'ppo' cannot checkpoint",
    ):
        _cells(raw)
    raw["agents"][0]["sweep"]["values"] = [32, 64]
    assert len(_cells(raw)) == 4


@pytest.mark.parametrize("values", [[1500, 1500.0], [[64, 64], [64.0, 64]]])
def test_a_value_given_twice_as_another_type_of_number_is_refused(values):
    raw = _alone({"hyperparameter": "pd.k", "values": values}, {"pd": {}}, None)
    with pytest.raises(SuiteError, match=r"agents\[0\]\.sweep\.values: values\[1\] = .* repeats values\[0\]"):
        _cells(raw)


def test_training_given_only_by_the_entries_or_taken_away_by_a_profile_is_located_there():
    trained = _alone(None, {"sac": {}}, None)
    trained["agents"][0]["training"] = {"steps": 600, "checkpoints": 2}
    assert [c.schedule.checkpoints for c in _cells(trained)] == [(300, 600)] * 2  # no [training] needed
    profiled = _alone(None, {"sac": {}}, BASE["training"], profiles={"none": {"training": {"steps": 0}}})
    with pytest.raises(SuiteError, match=r"s\.toml: profiles\.none\.training\.steps: 0 \(no training\), but"):
        expand_cells(parse_suite(profiled, "s.toml", "none"), create_plugin_manager())
    controllers = _alone(None, {"pd": {}}, BASE["training"], profiles={"none": {"training": {"steps": 0}}})
    cells = expand_cells(parse_suite(controllers, "s.toml", "none"), create_plugin_manager())
    assert [c.schedule.checkpoints for c in cells] == [(0,)] * 2  # the suite's schedule cleared by steps = 0


def test_algorithms_that_run_no_configuration_are_refused_not_expanded_into_nothing():
    raw = _alone({"hyperparameter": "pd.k", "values": [1500.0]}, {"pd": {}, "sac": {}}, BASE["training"])
    with pytest.raises(SuiteError, match=r"no cells: the chosen algorithms \(sac\) run none"):
        expand_cells(parse_suite(raw, "s.toml"), create_plugin_manager(), ["sac"])


def _pd_sweep(tmp_path):
    """The temperature suite's controller sweep (smoke profile, no training), run into a new store."""
    out = tmp_path / "out"
    ran = run_cli(
        "run", str(REPO / "suites" / "temperature.toml"), "--profile", "smoke", "--only", "sweep=pd.k",
        "--out", str(out), "-q",
    )  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    return out


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_the_temperature_suites_controller_sweep_runs_with_its_sweep_view_and_trend(tmp_path):
    out = _pd_sweep(tmp_path)
    report = json.loads(run_cli("report", str(out), "--format", "json").stdout)
    (study,) = [s for s in report["studies"] if s["kind"] == "sweep"]
    assert study["param"] == "pd.k" and [r["value"] for r in study["rows"]] == [750.0, 1500.0, 3000.0, 6000.0]
    errors = [r["performance"]["mean"] for r in study["rows"]]
    assert errors == sorted(errors, reverse=True)  # a stiffer endpoint spring tracks the circle closer
    (trend,) = [t for t in study["trends"] if t["metric"] == "performance"]
    assert trend["algorithm"] == "pd" and trend["rho"] == pytest.approx(-1.0, abs=0.05)
    markdown = run_cli("report", str(out), "--format", "md").stdout
    assert "RMS error falls along pd.k" in markdown


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_the_robustness_grid_reads_the_trend_of_a_hyperparameter_sweep(tmp_path):
    out = _pd_sweep(tmp_path)
    grid = tmp_path / "grid"
    robust = run_cli("robustness", str(out), "--out", str(grid), "--protocol", "motor-0.02", "-q")
    assert robust.returncode == 0, robust.stderr  # the re-evaluated cells keep their hyperparameter sweep
    claims = json.loads((grid / "robustness.json").read_text())["claims"]
    (along,) = [c for c in claims if c["label"] == "performance along pd.k (pd)"]
    assert along["protocols"]["motor-0.02"]["sign"] == -1
