"""Every deprecation states the version it goes away in, and none outlives that version.

Each one warns through synbench.warn_deprecated (synbench/deprecation.py); this file finds every call in
the sources of synbench and its first-party plugins and refuses a removal version that today's version has
reached (the alias must go), and any DeprecationWarning raised another way.
"""

from __future__ import annotations

import ast
import warnings

import pytest
from conftest import REPO

from synbench.deprecation import current_version, message, version_tuple, warn_deprecated
from synbench.moved_modules import MOVED

SOURCES = sorted([*(REPO / "synbench").rglob("*.py"), *(REPO / "plugins").rglob("*.py")])


def _calls() -> list[tuple[str, int, str]]:
    """``(file, line, removed_in)`` of every ``warn_deprecated(text, "X.Y")`` call."""
    found = []
    for path in SOURCES:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", "")) == (
                "warn_deprecated"
            ):
                version = node.args[1] if len(node.args) > 1 else None
                where = f"{path}:{node.lineno}"
                assert isinstance(version, ast.Constant), f"{where}: give removed_in as a literal"
                found.append((str(path.relative_to(REPO)), node.lineno, version.value))
    return found


def test_every_deprecation_goes_away_in_a_version_still_to_come():
    calls = _calls()
    assert len(calls) >= 6  # the metric contract, parameter specs, pd's and tracked_site's attributes, …
    today = version_tuple(current_version())
    past = [c for c in calls if version_tuple(c[2]) <= today]
    assert not past, f"deprecations past their removal version (remove them): {past}"


def test_no_deprecation_warns_another_way():
    stray = [
        f"{path.relative_to(REPO)}:{node.lineno}"
        for path in SOURCES
        if path.name != "deprecation.py"
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.Name) and node.id == "DeprecationWarning"
    ]
    assert not stray, f"warn through synbench.warn_deprecated (it states the removal version): {stray}"


def test_the_warning_says_the_version():
    expected = r"^old is deprecated: use new; it goes away in synbench 0\.9$"
    with pytest.warns(DeprecationWarning, match=expected):
        warn_deprecated("old is deprecated: use new", "0.9")
    assert message("x", "0.2") == "x; it goes away in synbench 0.2"
    assert version_tuple("0.1.0") < version_tuple("0.2") < version_tuple("0.10")


def test_the_old_planning_module_warns_and_still_works():
    import importlib
    import sys

    sys.modules.pop("synbench.evaluation", None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module("synbench.evaluation")
    assert any("synbench.evaluation is deprecated" in str(w.message) for w in caught)
    from synbench.planning import plan_evaluation

    assert module.plan_evaluation is plan_evaluation


@pytest.mark.parametrize("old, new", sorted(MOVED.items()))
def test_a_moved_module_warns_once_imported_by_its_old_name_and_is_the_same_module(old, new):
    import importlib
    import sys

    sys.modules.pop(old, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(old)
    words = [str(w.message) for w in caught]
    assert any(f"{old} is deprecated: import {new}" in text and "0.2" in text for text in words)
    assert module is importlib.import_module(new)
    sys.modules.pop(old, None)


def test_the_moved_paths_are_the_modules_that_moved():
    """Every old path is gone from the tree (the hook would hide a file there) and every new one exists."""
    for old, new in MOVED.items():
        assert not (REPO / (old.replace(".", "/") + ".py")).exists(), f"{old} is a file again: unlist it"
        assert (REPO / (new.replace(".", "/") + ".py")).exists(), f"{old} moved to {new}, which is missing"
    assert "synbench.collector" in MOVED and "synbench.validity" in MOVED  # the paths docs/*.md named


def test_an_unknown_old_path_is_still_an_import_error():
    import importlib

    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("synbench.no_such_module")
