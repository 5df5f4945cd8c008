"""The house rules of the core, measured by tools/house_rules.py: kept, so they cannot drift back."""

from __future__ import annotations

import importlib.util
import sys

from conftest import REPO

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

_spec = importlib.util.spec_from_file_location("house_rules", REPO / "tools" / "house_rules.py")
house_rules = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(house_rules)

MODULE_LIMIT = 600
FUNCTION_LIMIT = 80


def test_no_core_module_is_longer_than_the_limit():
    long = {name: lines for name, lines in house_rules.line_counts().items() if lines > MODULE_LIMIT}
    assert not long, f"split these modules (at most {MODULE_LIMIT} lines): {long}"


def test_no_core_function_is_longer_than_the_limit():
    long = house_rules.long_functions(FUNCTION_LIMIT)
    assert not long, f"split these functions (at most {FUNCTION_LIMIT} lines of body): {long}"


def test_the_metrics_purity_contract_names_every_other_core_module():
    """A new core module cannot be imported by synbench.metrics unnoticed: the contract lists it."""
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    contract = next(
        c for c in config["tool"]["importlinter"]["contracts"] if c["name"].startswith("metrics are pure")
    )
    forbidden = set(contract["forbidden_modules"])
    modules = {name for name in house_rules.core_modules() if name.count(".") == 1}
    modules |= {name.rpartition(".")[0] for name in house_rules.core_modules() if name.count(".") == 2}
    others = modules - forbidden - {"synbench"}
    missing = sorted(m for m in others if not m.startswith("synbench.metrics"))
    assert not missing, f"add to the 'metrics are pure' contract in pyproject.toml: {missing}"


def test_the_measures_of_the_tool():
    graph = {"a": {"b", "d"}, "b": {"c"}, "c": set(), "d": set(), "e": {"a"}}
    assert house_rules.longest_chain(graph) == ["e", "a", "b", "c"]
    assert house_rules.back_and_forth(["x", "y", "x", "z", "y"]) == 2


def test_the_planning_package_lists_every_name_it_serves():
    import synbench.planning as planning

    assert sorted(planning.__all__) == sorted(planning._WHERE)
    for name in planning.__all__:
        assert getattr(planning, name) is not None
