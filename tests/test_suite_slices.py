"""Issue 9 (items 4, 5): per-agent training budgets in a suite, and --only slices of its cells."""

from __future__ import annotations

import copy

import pytest
from conftest import REPO

from synbench.config.suite import load_suite, parse_suite
from synbench.errors import SuiteError, SynbenchError
from synbench.execution.cells import expand_cells
from synbench.plugins import create_plugin_manager
from synbench.selection import parse_selector, select_cells

BASE = {
    "suite": {"name": "t"},
    "seeds": 2,
    "agents": [
        {"name": "arm2d", "sweep": {"param": "dof", "values": [2, 4, 8]}},
        {"name": "halfcheetah", "label": "HeavyHC", "params": {"mass_scale": 2.0}},
    ],
    "algorithms": {"sac": {}, "td3": {}},
    "training": {"steps": 900, "checkpoints": 3},
    "profiles": {"quick": {"training": {"steps": 300}}},
}


@pytest.fixture(scope="module")
def plugins():
    return create_plugin_manager()


def suite(changes: dict | None = None, profile: str | None = None, agents: dict | None = None):
    raw = copy.deepcopy(BASE)
    raw.update(changes or {})
    for index, extra in (agents or {}).items():
        raw["agents"][index].update(extra)
    return parse_suite(raw, "t.toml", profile)


# ------------------------------------------------------------------------------ per-agent training
def test_an_entry_training_table_overrides_the_suites_for_that_entry_only():
    s = suite(agents={1: {"training": {"steps": 3_000_000}}})
    assert s.training_for(0) is s.training
    own = s.training_for(1)
    assert own.steps == 3_000_000 and own.checkpoints == 3 and own.device == "cpu"
    every = suite(agents={1: {"training": {"checkpoint_every": 300}}}).training_for(1)
    assert every.checkpoints is None and every.schedule() == (300, 600, 900)  # replaces the schedule


def test_cells_of_an_entry_use_its_schedule_and_other_cells_keep_their_ids(plugins):
    before = {c.id: c for c in expand_cells(suite(), plugins)}
    after = expand_cells(suite(agents={1: {"training": {"steps": 1800, "checkpoints": 2}}}), plugins)
    for cell in after:
        if cell.agent == "halfcheetah":
            assert cell.id not in before and cell.schedule.checkpoints == (900, 1800)
        else:
            assert cell.id in before and before[cell.id].schedule == cell.schedule
    # an entry table that changes nothing keeps the ids too (the id hashes the effective budget)
    same = expand_cells(suite(agents={1: {"training": {"steps": 900}}}), plugins)
    assert [c.id for c in same] == list(before)


def test_profile_training_applies_to_every_entry_and_agents_training_to_some():
    quick = suite(profile="quick", agents={1: {"training": {"steps": 3_000_000}}})
    assert quick.training_for(1).steps == 300  # the profile's budget wins over the entry's own
    raw = copy.deepcopy(BASE)
    raw["profiles"]["paper"] = {
        "agents_training": {"halfcheetah": {"steps": 3000}, "HeavyHC": {"checkpoints": 2}}
    }
    paper = parse_suite(raw, "t.toml", "paper")
    assert paper.training_for(0) is paper.training
    assert paper.training_for(1).steps == 3000 and paper.training_for(1).schedule() == (1500, 3000)


@pytest.mark.parametrize(
    "agents, profiles, words",
    [
        ({1: {"training": {"stepz": 5}}}, {}, "t.toml: agents[1].training.stepz: unknown key"),
        ({1: {"training": {"steps": -1}}}, {}, "agents[1].training.steps: Input should be greater than"),
        ({1: {"training": {"checkpoints": 3, "checkpoint_every": 5}}}, {}, "not both"),
        (
            {1: {"training": {"checkpoint_every": 5000}}},
            {},
            "agents[1].training: checkpoint_every (5000) exceeds",
        ),
        (
            {},
            {"p": {"agents_training": {"halfcheetah": {"stpes": 1}}}},
            "profiles.p.agents_training.halfcheetah.stpes",
        ),
        ({}, {"p": {"agents_training": {"halfcheeta": {"steps": 1}}}}, "Did you mean 'halfcheetah'?"),
        ({}, {"p": {"agents_training": {"arm2d": {"checkpoint_every": 901}}}}, "with profile 'p'"),
    ],
)
def test_training_tables_are_validated_with_key_paths(agents, profiles, words):
    raw = copy.deepcopy(BASE)
    for index, extra in agents.items():
        raw["agents"][index].update(extra)
    raw["profiles"].update(profiles)
    with pytest.raises(SuiteError) as error:
        parse_suite(raw, "t.toml", next(iter(profiles), None))
    assert words in str(error.value)


def test_redundancy_paper_profile_trains_each_agent_at_the_thesis_budget(plugins):
    paper = load_suite(REPO / "suites" / "redundancy.toml", "paper")
    budgets = {}
    for cell in expand_cells(paper, plugins, ["sac"]):
        budgets.setdefault(cell.agent, set()).add((cell.schedule.total_steps, len(cell.schedule.checkpoints)))
    assert budgets == {
        "arm2d": {(90_000, 30)},
        "arm3d": {(90_000, 30)},
        "halfcheetah": {(3_000_000, 30)},
        "ant": {(500_000, 30)},
    }


# ---------------------------------------------------------------------------------------- --only
def test_selector_values_are_toml_scalars():
    assert parse_selector("dof=2,8").values == (2, 8)
    assert parse_selector("mass_scale = 2.0").values == (2.0,)
    assert parse_selector("agent=arm2d").values == ("arm2d",)
    assert parse_selector('label="a(b=1,c=2)",x').raw_values == ('"a(b=1,c=2)"', "x")
    for bad in ("dof", "=2", "dof=", "dof=2,"):
        with pytest.raises(SynbenchError, match="expected KEY=VALUE"):
            parse_selector(bad)


def test_selectors_and_together_values_or_and_ids_are_the_full_suites(plugins):
    cells = expand_cells(suite(), plugins)
    ids = {c.id for c in cells}
    two_eight = select_cells(cells, ["dof=2,8"])
    assert {c.agent_params["dof"] for c in two_eight} == {2, 8} and {c.agent for c in two_eight} == {"arm2d"}
    assert {c.id for c in two_eight} <= ids
    both = select_cells(cells, ["dof=2,8", "algo=td3", "seed=1"])
    assert [(c.agent_params["dof"], c.algorithm, c.seed) for c in both] == [(2, "td3", 1), (8, "td3", 1)]
    assert [c.agent_label for c in select_cells(cells, ["label=HeavyHC", "algo=sac"])] == ["HeavyHC"] * 2
    assert len(select_cells(cells, ["mass_scale=2"])) == 4  # 2 == 2.0; halfcheetah only (arm2d has none)
    assert select_cells(cells, None) == cells


def test_a_sweep_selector_keeps_one_sweeps_cells_and_not_the_same_configuration_elsewhere(plugins):
    """redundancy.toml has the 7-DOF Arm3D at full torque and reach 1 in three sweeps: one cell each."""
    cells = expand_cells(load_suite(REPO / "suites" / "redundancy.toml", "quick"), plugins)
    same = ["agent=arm3d", "dof=7", "torque_scale=1.0", "reach=1.0", "algo=sac", "seed=0"]
    assert sorted(c.sweep[0] for c in select_cells(cells, same)) == ["dof", "reach", "torque_scale"]
    torque = select_cells(cells, ["sweep=torque_scale", "algo=sac"])
    assert {c.sweep[0] for c in torque} == {"torque_scale"}
    assert sorted({c.agent_params["torque_scale"] for c in torque}) == [0.25, 0.5, 1.0]
    assert len(torque) == 3 * 3  # three torques × the quick profile's 3 seeds
    with pytest.raises(SynbenchError, match="sweep takes 'dof', 'limbs', 'reach', 'torque_scale'"):
        select_cells(cells, ["sweep=mass"])


@pytest.mark.parametrize(
    "only, words",
    [
        (
            ["dfo=2"],
            "no configuration of this suite has a key 'dfo'. Did you mean 'dof'? Valid keys: agent, label",
        ),
        (["dof=3"], "--only dof=3: matches no cell; dof takes 2, 4, 6, 8"),
        (["dof=true"], "matches no cell"),  # a boolean never matches a number
        (["agent=ant"], "agent takes 'arm2d', 'halfcheetah'"),
        (["dof=2", "agent=halfcheetah"], "no cell matches all of them"),
    ],
)
def test_a_selector_that_selects_nothing_is_a_user_error(plugins, only, words):
    cells = expand_cells(suite(), plugins)
    with pytest.raises(SynbenchError) as error:
        select_cells(cells, only)
    assert words in str(error.value)
