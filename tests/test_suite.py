"""Suite files: structure, profiles, schedules and the error messages for bad input."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import REPO

from synbench.config.suite import Training, load_suite, parse_suite
from synbench.errors import SuiteError

MINIMAL = {
    "suite": {"name": "t"},
    "agents": [{"name": "halfcheetah"}],
    "algorithms": {"sac": {}},
    "training": {"steps": 3000},
}


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "suite.toml"
    path.write_text(text)
    return path


def test_standard_suite_profiles_resolve():
    suite = load_suite(REPO / "suites" / "locomotion.toml", "paper")
    assert suite.training.steps == 3_000_000 and len(suite.training.schedule()) == 30
    assert suite.seed_list() == list(range(15))
    smoke = load_suite(REPO / "suites" / "locomotion.toml", "smoke")
    assert smoke.training.schedule() == (500, 1000, 1500)
    assert smoke.algorithms["td3"].hyperparameters["learning_starts"] == 500
    assert smoke.evaluation.window.start == 50 and smoke.evaluation.rollouts == 5


def test_default_schedule_starts_at_one_thirtieth_of_the_budget():
    schedule = Training(steps=3_000_000).schedule()
    assert schedule[0] == 100_000 and schedule[-1] == 3_000_000 and len(schedule) == 30
    assert Training(steps=1000, checkpoint_every=300).schedule() == (300, 600, 900, 1000)


def test_missing_file():
    with pytest.raises(SuiteError, match=r"nope\.toml: no such suite file"):
        load_suite(Path("nope.toml"))


def test_syntax_error_names_the_line(tmp_path):
    path = write(tmp_path, '[suite]\nname = "x"\n[training\nsteps = 1\n')
    with pytest.raises(SuiteError, match=r"suite\.toml: TOML syntax error: .*line 3"):
        load_suite(path)


def test_unknown_key_names_the_key_path():
    raw = {**MINIMAL, "training": {"steps": 10, "stpes": 3}}
    with pytest.raises(SuiteError, match=r"s\.toml: training\.stpes: unknown key"):
        parse_suite(raw, "s.toml")
    raw = {**MINIMAL, "agents": [{"name": "halfcheetah", "parms": {}}]}
    with pytest.raises(SuiteError, match=r"agents\[0\]\.parms: unknown key"):
        parse_suite(raw, "s.toml")


def test_wrong_type_and_non_positive_budget():
    with pytest.raises(SuiteError, match=r"training\.steps: Input should be a valid integer.*'many'"):
        parse_suite({**MINIMAL, "training": {"steps": "many"}}, "s.toml")
    with pytest.raises(SuiteError, match=r"training\.steps: Input should be greater than or equal to 0"):
        parse_suite({**MINIMAL, "training": {"steps": -5}}, "s.toml")
    with pytest.raises(SuiteError, match=r"training: steps = 0 \(no training\) has one checkpoint"):
        parse_suite({**MINIMAL, "training": {"steps": 0, "checkpoints": 3}}, "s.toml")
    assert parse_suite({**MINIMAL, "training": {"steps": 0}}, "s.toml").training.schedule() == (0,)
    with pytest.raises(SuiteError, match=r"evaluation\.rollouts: Input should be greater than or equal to 2"):
        parse_suite({**MINIMAL, "evaluation": {"rollouts": 1}}, "s.toml")


def test_a_suite_without_training_has_a_budget_of_zero_steps():
    """Valid for controllers alone; expand_cells refuses it for an algorithm that trains."""
    raw = {k: v for k, v in MINIMAL.items() if k != "training"}
    suite = parse_suite(raw, "s.toml")
    assert (suite.training.steps, suite.training.schedule()) == (0, (0,))
    assert "training" not in suite.model_fields_set


def test_profiles_override_and_unknown_profiles_are_named():
    raw = {**MINIMAL, "profiles": {"smoke": {"training": {"steps": 10}, "seeds": 1}}}
    suite = parse_suite(raw, "s.toml", "smoke")
    assert (suite.training.steps, suite.seed_list(), suite.profile) == (10, [0], "smoke")
    with pytest.raises(SuiteError, match=r"unknown profile 'smok'\. Did you mean 'smoke'\?"):
        parse_suite(raw, "s.toml", "smok")
    bad = {**MINIMAL, "profiles": {"smoke": {"trainin": {}}}}
    with pytest.raises(SuiteError, match=r"profiles\.smoke\.trainin: unknown key"):
        parse_suite(bad, "s.toml", "smoke")
    bad = {**MINIMAL, "profiles": {"smoke": {"training": {"steps": -1}}}}
    with pytest.raises(SuiteError, match=r"training\.steps: Input should be greater than or equal to 0"):
        parse_suite(bad, "s.toml", "smoke")


def test_schedule_conflicts_and_seeds():
    with pytest.raises(SuiteError, match="either 'checkpoints' or 'checkpoint_every'"):
        parse_suite({**MINIMAL, "training": {"steps": 10, "checkpoints": 2, "checkpoint_every": 5}}, "s")
    with pytest.raises(SuiteError, match=r"seeds: .*positive count"):
        parse_suite({**MINIMAL, "seeds": 0}, "s")
    assert parse_suite({**MINIMAL, "seeds": [7798, 4973]}, "s").seed_list() == [7798, 4973]


def test_a_profile_schedule_replaces_the_suites_schedule_of_the_other_kind():
    raw = {
        **MINIMAL,
        "training": {"steps": 3000, "checkpoints": 30},
        "profiles": {"smoke": {"training": {"steps": 600, "checkpoint_every": 200}}},
    }
    assert parse_suite(raw, "s", "smoke").training.schedule() == (200, 400, 600)
    assert len(parse_suite(raw, "s").training.schedule()) == 30


@pytest.mark.parametrize("path", sorted((REPO / "suites").glob("*.toml")), ids=lambda p: p.name)
def test_every_standard_suite_validates_under_every_profile(path):
    from synbench.execution.cells import expand_cells
    from synbench.plugins import load_plugins

    base = load_suite(path)
    assert {"paper", "quick", "smoke"} <= set(base.profiles), "standard suites define paper, quick and smoke"
    for profile in (None, *base.profiles):
        suite = load_suite(path, profile)
        cells = expand_cells(suite, load_plugins())
        assert cells and len({c.id for c in cells}) == len(cells)


@pytest.mark.parametrize(
    "name",
    ["../../escape", "/abs/path", "a/b", "", "x\x00y", ".hidden", "a" * 65, "sp ace", "a\\b", "..", "ü"],
)
def test_a_suite_name_can_never_become_a_path_outside_results(name, tmp_path):
    from synbench.config.suite import parse_suite

    raw = {
        "suite": {"name": name},
        "agents": [{"name": "halfcheetah"}],
        "algorithms": {"sac": {}},
        "training": {"steps": 10},
    }
    with pytest.raises(SuiteError, match=r"suite\.name: .* is not a valid suite name: use 1–64 letters"):
        parse_suite(raw, "s.toml")


@pytest.mark.parametrize("name", ["locomotion", "arm-pd", "v1.2_test", "A" * 64])
def test_ordinary_suite_names_are_valid(name):
    from synbench.config.suite import parse_suite

    raw = {
        "suite": {"name": name},
        "agents": [{"name": "x"}],
        "algorithms": {"sac": {}},
        "training": {"steps": 10},
    }
    assert parse_suite(raw, "s.toml").suite.name == name


NESTED = """
seeds = 1
[suite]
name = "nested"
[[agents]]
name = "{agent}"
params = {params}
[algorithms.sac]
hyperparameters = {hyper}
[training]
steps = 100
checkpoints = 1
[evaluation]
rollouts = 2
steps = 50
"""


@pytest.mark.parametrize(
    ("agent", "params", "hyper", "path"),
    [
        ("arm3d", '{ dof = "seven" }', "{}", "agents[0].params.dof ('arm3d')"),
        ("arm3d", "{ dof = 7 }", '{ net_arch = [64, "x"] }', "algorithms.sac.hyperparameters.net_arch[1]"),
        ("arm3d", "{ dof = 7 }", "{ policy_kwargs = {} }", "algorithms.sac.hyperparameters.policy_kwargs"),
        (
            "gymnasium",
            '{ id = "Hopper-v5", kwargs = { nested = 1 } }',
            "{}",
            "agents[0].params.kwargs.nested ('gymnasium')",
        ),
    ],
)
def test_an_error_in_a_nested_value_names_its_full_key_path(tmp_path, agent, params, hyper, path):
    from synbench.execution.cells import expand_cells
    from synbench.plugins import load_plugins

    suite_file = tmp_path / "nested.toml"
    suite_file.write_text(NESTED.format(agent=agent, params=params, hyper=hyper))
    with pytest.raises(SuiteError) as caught:
        expand_cells(load_suite(suite_file), load_plugins())
    assert str(caught.value).startswith(f"{suite_file}: {path}: "), str(caught.value)
