"""performance_energy's unit follows evaluation.energy_measure, its denominator, in every report."""

from __future__ import annotations

import pytest

from synbench.leaderboard import build_report
from synbench.plugins import create_plugin_manager
from synbench.store import Store, StoreWriter


@pytest.mark.parametrize(
    "measure, unit",
    [(None, "m/J"), ("energy", "m/J"), ("energy_index", "m/ctrl²"), ("energy_ref", "m/(ctrl·rad)")],
)
def test_performance_energy_is_distance_over_the_chosen_energy_measure(tmp_path, measure, unit):
    table = create_plugin_manager(load_entrypoints=False).metric_table()
    evaluation = {} if measure is None else {"energy_measure": measure}
    cell = {
        "id": "c",
        "agent": "halfcheetah",
        "agent_label": "HC",
        "agent_params": {},
        "algorithm": "sac",
        "hyperparameters": {},
        "seed": 0,
        "performance": "distance",
        "checkpoints": [],
        "sweep": None,
    }
    store = StoreWriter.open(tmp_path)
    store.start_run({"suite": {"name": "u"}, "evaluation": evaluation}, {}, [cell], table.as_dict())
    store.close()
    opened = Store.open(tmp_path)
    try:
        report = build_report(opened)
    finally:
        opened.close()
    assert report["units"]["performance_energy"] == unit
    assert {m["name"]: m["unit"] for m in report["metrics"]}["performance_energy"] == unit
    checkpoint = {m["name"]: m["unit"] for m in report["checkpoint_metrics"]}
    assert checkpoint["performance_energy"] == unit
    assert (
        report["units"]["energy"] == "J" and checkpoint["energy_index"] == "ctrl²"
    )  # the others as declared
