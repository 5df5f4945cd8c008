"""The one overlay rule (synbench.config.overlay), tested once: every layered setting goes through it."""

from __future__ import annotations

from synbench.config.overlay import CLEARING_VALUES, EXCLUSIVE_KEYS, overlay
from synbench.config.suite import parse_suite

SUITE = {
    "suite": {"name": "layers"},
    "seeds": 1,
    "agents": [{"name": "a"}],
    "algorithms": {"x": {}},
    "training": {"steps": 100, "checkpoint_every": 50},
    "evaluation": {"rollouts": 3, "steps": 20, "variability": {"kind": "motor_noise", "std": 0.02}},
}


def test_tables_merge_key_by_key_and_values_replace():
    base = {"a": 1, "t": {"x": 1, "y": [1, 2]}, "v": 3}
    upper = {"t": {"y": [3]}, "v": {"now": "a table"}}
    assert overlay(base, upper) == {"a": 1, "t": {"x": 1, "y": [3]}, "v": {"now": "a table"}}
    assert base == {"a": 1, "t": {"x": 1, "y": [1, 2]}, "v": 3}  # neither side changes


def test_a_tagged_table_replaces_whole_and_an_untagged_one_merges_into_it():
    base = {"variability": {"kind": "policy_sampling", "scale": 0.5}}
    assert overlay(base, {"variability": {"kind": "motor_noise", "std": 0.1}}) == {
        "variability": {"kind": "motor_noise", "std": 0.1}
    }
    assert overlay(base, {"variability": {"scale": 0.2}}) == {
        "variability": {"kind": "policy_sampling", "scale": 0.2}
    }


def test_a_schedule_key_replaces_the_other_kind_of_schedule_in_a_training_table_only():
    assert EXCLUSIVE_KEYS["training"] == (frozenset({"checkpoints", "checkpoint_every"}),)
    training = {"steps": 100, "checkpoint_every": 50}
    assert overlay(training, {"checkpoints": 4}, "training") == {"steps": 100, "checkpoints": 4}
    assert overlay({"training": training}, {"training": {"checkpoints": 4}}) == {
        "training": {"steps": 100, "checkpoints": 4}
    }
    assert overlay(training, {"checkpoints": 4}) == {"steps": 100, "checkpoint_every": 50, "checkpoints": 4}


def test_no_training_clears_the_lower_tables_schedule_unless_it_gives_one():
    assert CLEARING_VALUES["training"] == (("steps", 0, frozenset({"checkpoints", "checkpoint_every"})),)
    for schedule in ({"checkpoints": 4}, {"checkpoint_every": 50}):
        training = {"steps": 100, **schedule, "device": "cpu"}
        assert overlay(training, {"steps": 0}, "training") == {"steps": 0, "device": "cpu"}
        assert overlay(training, {"steps": 0.0}, "training") == {"steps": 0.0, "device": "cpu"}
        assert overlay(training, {"steps": 0, "checkpoints": 2}, "training") == {
            "steps": 0,
            "checkpoints": 2,
            "device": "cpu",
        }  # its own schedule stays, for the model to refuse at that key
        assert overlay(training, {"steps": 50}, "training") == {**training, "steps": 50}
        assert overlay(training, {"steps": False}, "training") == {**training, "steps": False}
        assert overlay(training, {"steps": 0}) == {**training, "steps": 0}  # not a training table


def test_an_entry_or_a_profile_without_training_under_a_scheduled_suite_is_valid():
    raw = {
        **SUITE,
        "training": {"steps": 100, "checkpoints": 4},
        "agents": [{"name": "a", "training": {"steps": 0}}, {"name": "a", "label": "b"}],
        "profiles": {"none": {"training": {"steps": 0}}},
    }
    suite = parse_suite(raw, "layers.toml")
    assert suite.training_for(0).schedule() == (0,) and suite.training_for(1).schedule() == (25, 50, 75, 100)
    assert parse_suite(raw, "layers.toml", "none").training.schedule() == (0,)


def test_the_suite_layers_follow_the_rule():
    raw = {
        **SUITE,
        "agents": [{"name": "a", "training": {"steps": 80, "checkpoints": 2}}, {"name": "a", "label": "b"}],
        "profiles": {
            "p": {
                "training": {"checkpoints": 5},
                "evaluation": {"variability": {"kind": "none"}},
                "agents_training": {"b": {"steps": 60}},
            }
        },
    }
    suite = parse_suite(raw, "layers.toml", "p")
    assert suite.training.checkpoint_every is None and suite.training.checkpoints == 5
    assert suite.evaluation.variability.kind == "none"  # the tagged table replaced whole: no std left
    assert suite.training_for(0).steps == 80 and suite.training_for(0).checkpoints == 5
    assert suite.training_for(1).steps == 60 and suite.training_for(1).checkpoints == 5
