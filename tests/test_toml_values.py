"""When two values of a suite file are one setting (synbench.config.toml_values), exactly."""

from __future__ import annotations

import pytest

from synbench.config.toml_values import first_repeat, same_value, short_repr


@pytest.mark.parametrize(
    ("a", "b", "same"),
    [
        (100, 100.0, True),
        (0, -0.0, True),
        (1, True, False),
        (False, 0, False),
        (True, True, True),
        ("auto", "auto", True),
        ("1", 1, False),
        ([64, 64], [64.0, 64], True),
        ([64, 64], (64, 64), True),
        ([64], [64, 64], False),
        ({"a": 1, "b": [2]}, {"b": [2.0], "a": 1.0}, True),
        ({"a": 1}, {"a": 1, "b": 2}, False),
        (None, None, True),
        (None, 0, False),
        (float("nan"), float("nan"), False),
    ],
)
def test_same_value(a, b, same):
    assert same_value(a, b) is same and same_value(b, a) is same


def test_first_repeat_names_the_first_later_position_and_its_earlier_twin():
    assert first_repeat([1, 2, 3]) == first_repeat([]) is None
    assert first_repeat([1, 2, 2.0, 1]) == (1, 2)
    assert first_repeat(["auto", 0.1, "auto"]) == (0, 2)
    assert first_repeat([True, 1]) is None


def test_short_repr_cuts_long_values_to_one_short_line():
    assert short_repr(1.5) == "1.5"
    long = short_repr(list(range(100)))
    assert len(long) <= 60 and long.startswith("[0, 1, 2") and long.endswith("9]")
