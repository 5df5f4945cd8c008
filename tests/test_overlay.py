"""The one overlay rule (synbench.overlay), tested once: every layered setting goes through it."""

from __future__ import annotations

from synbench.overlay import EXCLUSIVE_KEYS, overlay
from synbench.suite import parse_suite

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
