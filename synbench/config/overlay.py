"""The one rule by which a table is laid over another (a profile over a suite, ``--set`` over a store's).

Every layered setting of synbench goes through :func:`overlay`; the layers, lowest first, are named in
docs/suites.md ("How layers combine"). The rule, key by key of the upper table:

1. a table over a table merges, key by key, by this same rule;
2. except a **tagged** table (one with a ``kind`` key: ``evaluation.variability``,
   ``evaluation.window``), which replaces the lower one whole: its other keys depend on its kind (``std``
   for motor noise, ``scale`` for policy sampling, ``length`` for a fixed window), so merging two kinds
   would make a table neither kind has;
3. a key of an **exclusive group** (:data:`EXCLUSIVE_KEYS`: a training table's ``checkpoints`` and
   ``checkpoint_every``, two ways to give one schedule) removes the lower table's other keys of its group;
4. a key at a **clearing value** (:data:`CLEARING_VALUES`: a training table's ``steps = 0``, no
   training, whose one checkpoint is step 0) removes the lower table's keys that value cannot have
   (its schedule), unless the upper table gives them itself;
5. anything else (a value, a list, a table over a value) replaces the lower value.

Pure functions on plain dicts; nothing is validated here (the suite model does that after).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from synbench.config.toml_values import same_value

TAG = "kind"
"""The key that makes a table tagged (rule 2)."""

EXCLUSIVE_KEYS: dict[str, tuple[frozenset[str], ...]] = {
    "training": (frozenset({"checkpoints", "checkpoint_every"}),),
}
"""Table name → groups of keys of which the upper table's one replaces the lower's others (rule 3)."""

CLEARING_VALUES: dict[str, tuple[tuple[str, Any, frozenset[str]], ...]] = {
    "training": (("steps", 0, frozenset({"checkpoints", "checkpoint_every"})),),
}
"""Table name → (key, value, keys): the upper table's key at that value removes the lower's keys (rule 4)."""


def overlay(base: Mapping[str, Any], upper: Mapping[str, Any], table: str | None = None) -> dict[str, Any]:
    """``upper`` laid over ``base`` by the module's rule; neither is changed.

    Args:
        base: the lower table.
        upper: the table laid over it.
        table: the name of the table being overlaid (``"training"``, ``"evaluation"``, …), which
            selects its :data:`EXCLUSIVE_KEYS`; nested tables are named by their key.

    Returns:
        A new table (deep copies of both sides' values).
    """
    merged = copy.deepcopy(dict(base))
    for group in EXCLUSIVE_KEYS.get(table or "", ()):
        if group & set(upper):
            for key in group - set(upper):
                merged.pop(key, None)
    for key, value, cleared in CLEARING_VALUES.get(table or "", ()):
        if key in upper and same_value(upper[key], value):
            for name in cleared - set(upper):
                merged.pop(name, None)
    for key, value in upper.items():
        lower = merged.get(key)
        if isinstance(value, Mapping) and isinstance(lower, Mapping) and TAG not in value:
            merged[key] = overlay(lower, value, key)
        else:
            merged[key] = copy.deepcopy(value)
    return merged
