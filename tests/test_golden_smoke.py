"""Regression: the standard suites keep their cell ids and their smoke numbers across refactors.

``tests/golden/`` was written by synbench 0.1.0 before the metric table existed (issue "one metric
contract"): the cell ids of every standard suite under every profile, and every stored number of the
smoke cells (run on a 2-core machine with ``--workers 2``, one torch thread per cell, which makes SB3
training deterministic on one kind of machine; ``tests/golden/machines/`` holds the same numbers as other
kinds compute them, see :mod:`golden_sets`). A change that moves a cell id or a number fails here; a
deliberate change of the numbers must regenerate the golden files and say why in its commit.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
import sqlite3

import pytest
from conftest import REPO, run_cli
from golden_sets import kind_name, legacy_sets, machine_kind, numbers_like, recorded_kinds, smoke_command

from synbench.config.suite import load_suite, read_toml
from synbench.execution.cells import expand_cells
from synbench.leaderboard import build_report
from synbench.plugins import create_plugin_manager
from synbench.store import SCHEMA_VERSION, Store

GOLDEN = REPO / "tests" / "golden"
STORE_V1 = REPO / "tests" / "data" / "store_v1"


EXTRAS = {"hands": "gymnasium_robotics"}
"""Suites whose envs come with an optional extra (the module that registers them): without it, left out."""


def test_every_standard_suite_and_profile_keeps_its_cell_ids():
    golden = json.loads((GOLDEN / "cell_ids.json").read_text())
    plugins = create_plugin_manager()
    seen = {}
    absent = {s for s, module in EXTRAS.items() if importlib.util.find_spec(module) is None}
    for path in sorted((REPO / "suites").glob("*.toml")):
        if path.stem in absent:
            continue
        for profile in [None, *sorted(read_toml(path).get("profiles", {}))]:
            cells = expand_cells(load_suite(path, profile), plugins)
            seen[f"{path.stem}:{profile or '-'}"] = [c.id for c in cells]
    assert seen.keys() == {k for k in golden if k.partition(":")[0] not in absent}
    for key, ids in golden.items():
        assert seen[key] == ids, key


SAME_REL = SAME_ABS = 1e-6
"""Tolerances of a golden number on its own machine kind: a few float32 ulps (eps 1.2e-7), absolute for
the run-level differences of SA values of 1 to 8 (DSA, SEA)."""

UNTRAINED_REL = 1e-3
"""Tolerance of a checkpoint before any gradient step on any machine kind: the same initial policy, whose
float32 forward pass differs between kinds by a few ulps, grown over up to 720 physics steps into at most
1.5e-4 relative (measured: AMD EPYC, AVX2, against the legacy numbers)."""


def _same(got, want, rel: float = SAME_REL) -> bool:
    return got is None if want is None else got == pytest.approx(want, rel=rel, abs=SAME_ABS)


def _untrained(cell: dict, step: int) -> bool:
    """A checkpoint before the cell's first gradient step (a controller's, or before ``learning_starts``)."""
    return step <= int(cell["hyperparameters"].get("learning_starts", 0) or 0)


def _differences(got: dict, want: dict, legacy: bool) -> list[tuple]:
    """Where ``got`` (:func:`golden_sets.numbers_like`) differs from one recorded set of a suite.

    ``(cell id, step or "run", key, got, want)`` per difference. ``legacy``: ``want`` is synbench 0.1.0's
    set, whose ``flagged_checkpoints`` did not count the degenerate flags added since (so at least).
    """
    off = []
    for cell_id, expected in want.items():
        mine = got[cell_id]
        for have, need in zip(mine["checkpoints"], expected["checkpoints"], strict=True):
            for key in ("window", "flagged"):
                if have[key] != need[key]:
                    off.append((cell_id, need["step"], key, have[key], need[key]))
            off += [
                (cell_id, need["step"], name, have["metrics"][name], value)
                for name, value in need["metrics"].items()
                if not _same(have["metrics"][name], value)
            ]
        for name, value in expected["run_metrics"].items():
            have = mine["run_metrics"][name]
            at_least = name == "flagged_checkpoints" and legacy
            if not (have >= value if at_least else _same(have, value)):
                off.append((cell_id, "run", name, have, value))
    return off


def _assert_same_numbers(suite: str, out, only=None) -> None:
    """The smoke run in ``out`` computes the golden numbers (see :mod:`golden_sets` for the machine kinds).

    ``only``: a predicate on a legacy golden cell (its checkpoints, metrics, status); the run in ``out``
    then needs to hold only those cells (e.g. the controllers of a run with ``--algo pd``), and only they
    are compared.

    On every machine: each golden cell done with the golden checkpoint schedule, every number of a
    controller (no training: the same on every CPU) as in the legacy set, and every number of a checkpoint
    before any gradient step within :data:`UNTRAINED_REL` of it. Then, where this machine's kind is
    recorded, every number, window and flag exactly as that kind's file has it; where it is not, exactly as
    one of the recorded sets, or the test is skipped, naming the kind and how to record it (a trained
    number cannot tell a moved number from another kind's arithmetic).
    """
    legacy = {k: v for k, v in legacy_sets()[suite].items() if only is None or only(v)}
    assert legacy, f"no golden cell of {suite} is selected"
    store = Store.open(out)
    try:
        stored = {c["id"]: c for c in store.cells()}
        assert set(legacy) <= set(stored)
        for cell_id, expected in legacy.items():
            assert stored[cell_id]["status"] == expected["status"] == "done", cell_id
            steps = [c["step"] for c in store.checkpoints(cell_id)]
            assert steps == [c["step"] for c in expected["checkpoints"]], cell_id
    finally:
        store.close()
    got = numbers_like(legacy, out)
    for cell_id, expected in legacy.items():
        controller = max(stored[cell_id]["checkpoint_schedule"]) == 0
        for have, need in zip(got[cell_id]["checkpoints"], expected["checkpoints"], strict=True):
            if not _untrained(stored[cell_id], need["step"]):
                continue
            where = f"{cell_id} @ {need['step']}"
            assert (have["window"], have["flagged"]) == (need["window"], need["flagged"]), where
            rel = SAME_REL if controller else UNTRAINED_REL
            for name, value in need["metrics"].items():
                assert _same(have["metrics"][name], value, rel), (where, name, have["metrics"][name], value)
        if controller:
            assert not _differences({cell_id: got[cell_id]}, {cell_id: expected}, legacy=True), cell_id

    kind = kind_name(machine_kind())
    kinds = {
        name: {**k, "suites": {suite: {c: k["suites"][suite][c] for c in legacy}}}
        for name, k in recorded_kinds().items()
    }
    if kind in kinds:
        off = _differences(got, kinds[kind]["suites"][suite], legacy=False)
        assert not off, (f"{len(off)} numbers differ from this machine kind's ({kind}), e.g.", off[:3])
        return
    sets = {"legacy": _differences(got, legacy, legacy=True)}
    sets.update({name: _differences(got, k["suites"][suite], legacy=False) for name, k in kinds.items()})
    if any(not off for off in sets.values()):
        return
    closest = min(sets, key=lambda name: len(sets[name]))
    pytest.skip(
        f"this machine kind ({kind}) is not recorded, and its trained numbers match no recorded set "
        f"(closest: {closest}, {len(sets[closest])} differ, e.g. {sets[closest][0]}); the controllers' and "
        "the untrained checkpoints' numbers match. Record it: python tests/golden_sets.py record"
    )


def _moved(store, tmp_path, cell_id: str, step: int, metric: str, factor: float):
    """A copy of ``store`` with one checkpoint number multiplied by ``factor``."""
    copy = tmp_path / "moved"
    shutil.copytree(store, copy)
    with sqlite3.connect(copy / "synbench.db") as db:
        changed = db.execute(
            "UPDATE checkpoint_metrics SET value = value * ? WHERE cell_id = ? AND step = ? AND metric = ?",
            (factor, cell_id, step, metric),
        ).rowcount
    assert changed == 1
    return copy


def _is_controller(golden_cell: dict) -> bool:
    """A golden cell without training: one checkpoint, at step 0 (as ``checkpoint_schedule`` says above)."""
    return [c["step"] for c in golden_cell["checkpoints"]] == [0]


@pytest.mark.slow  # slow set: the controllers' store, out of the 3-minute default run
def test_the_pd_controllers_reproduce_the_golden_numbers_on_every_machine_kind(arm_pd_controllers):
    """The arm suite's smoke run with ``--algo pd`` (6 cells, a few seconds): a controller computes the
    same numbers on every CPU, so this default test holds them exactly wherever it runs; the SAC cells'
    golden numbers (which need a minute of training on two cores) are the slow test below."""
    _assert_same_numbers("arm_pd", arm_pd_controllers, only=_is_controller)


@pytest.mark.slow  # slow set: the controllers' store, out of the 3-minute default run
def test_a_moved_controller_number_fails_on_every_machine_kind(arm_pd_controllers, tmp_path):
    cell = "Arm3D-7dof-circle-pd-s1-01e2c8b1d3"
    moved = _moved(arm_pd_controllers, tmp_path, cell, 0, "energy", 1 + 1e-5)  # a few ulps more than SAME_REL
    with pytest.raises(AssertionError, match=cell):
        _assert_same_numbers("arm_pd", moved, only=_is_controller)


@pytest.mark.slow
def test_arm_pd_smoke_cells_reproduce_the_golden_numbers(arm_pd_smoke):
    """The arm suite's smoke run (shared with tests/test_pd_plugin.py: trained once per session)."""
    _assert_same_numbers("arm_pd", arm_pd_smoke)


SAC_CELL = "Arm3D-3dof-circle-sac-s0-d72912f841"
"""An arm_pd smoke SAC cell: learning_starts 200, checkpoints at 200 (untrained), 400 and 600."""


@pytest.mark.slow
def test_a_moved_untrained_number_fails_on_every_machine_kind(arm_pd_smoke, tmp_path):
    moved = _moved(arm_pd_smoke, tmp_path, SAC_CELL, 200, "sa", 1.01)  # 1 % > UNTRAINED_REL
    with pytest.raises(AssertionError, match=SAC_CELL):
        _assert_same_numbers("arm_pd", moved)


@pytest.mark.slow
def test_a_moved_trained_number_fails_where_the_machine_kind_is_recorded(arm_pd_smoke, tmp_path):
    kind = kind_name(machine_kind())
    if kind not in recorded_kinds():
        pytest.skip(f"this machine kind ({kind}) is not recorded: its trained numbers decide nothing")
    moved = _moved(arm_pd_smoke, tmp_path, SAC_CELL, 600, "energy", 1 + 1e-5)  # a few ulps more than SAME_REL
    with pytest.raises(AssertionError, match="differ from this machine kind"):
        _assert_same_numbers("arm_pd", moved)


@pytest.mark.slow
def test_locomotion_smoke_cells_reproduce_the_golden_numbers(locomotion_smoke):
    """The locomotion suite's smoke run (shared with tests/test_run_e2e.py's slow test)."""
    _assert_same_numbers("locomotion", locomotion_smoke)


@pytest.mark.slow
@pytest.mark.parametrize("suite", ["gait", "redundancy"])
def test_smoke_cells_reproduce_the_golden_numbers(suite, tmp_path):
    out = tmp_path / suite
    result = run_cli(*smoke_command(suite, out), timeout=1800)
    assert result.returncode == 0, result.stderr
    _assert_same_numbers(suite, out)


def _main_comparisons(table: dict) -> list[dict]:
    return [
        {k: v for k, v in c.items() if k != "holm_group"}
        for c in table["comparisons"]
        if c.get("holm_group", "columns") == "columns"
    ]


def _assert_report_matches_v1(report: dict, golden: dict) -> None:
    assert {k: report["units"][k] for k in golden["units"]} == golden["units"]
    assert len(report["tables"]) == len(golden["tables"])
    for got, want in zip(report["tables"], golden["tables"], strict=True):
        for key in ("agent", "performance_kind", "columns", "extra_columns", "directions", "rows"):
            assert got[key] == want[key], (want["agent"], key)
        # every number v1 reported is unchanged; keys added since (p_study, p_min_exact) are additions
        expected = _main_comparisons(want)
        found = [{k: c.get(k) for k in e} for c, e in zip(_main_comparisons(got), expected, strict=True)]
        assert found == expected
    assert {c["id"]: c["run_metrics"] for c in report["cells"]} == golden["run_metrics"]


def test_a_store_written_by_the_previous_version_reports_the_same_and_migrates(tmp_path):
    golden = json.loads((STORE_V1 / "report_v1.json").read_text())
    copy = tmp_path / "old"
    copy.mkdir()
    shutil.copy(STORE_V1 / "synbench.db", copy / "synbench.db")
    store = Store.open(copy)  # reading leaves a version-1 store as it is
    assert store.schema_version == 1
    _assert_report_matches_v1(build_report(store), golden)
    store.close()
    store = Store.create(copy)  # what `synbench run` does: an additive migration in place
    assert store.schema_version == SCHEMA_VERSION == 3
    _assert_report_matches_v1(build_report(store), golden)
    columns = {row[1] for row in store.connection.execute("PRAGMA table_info(checkpoints)")}
    assert "train_seconds" in columns  # the version-2 step of the migration ran too
    assert {c["train_seconds"] for cell in store.cells() for c in store.checkpoints(cell["id"])} == {None}
    store.close()
