"""Regression: the standard suites keep their cell ids and their smoke numbers across refactors.

``tests/golden/`` was written by synbench 0.1.0 before the metric table existed (issue "one metric
contract"): the cell ids of every standard suite under every profile, and every stored number of the
smoke cells (run on a 2-core machine with ``--workers 2``, one torch thread per cell, which makes SB3
training deterministic on one kind of CPU; see :func:`_assert_same_numbers` for another kind). A change
that moves a cell id or a number fails here; a deliberate change of the numbers must regenerate the golden
files and say why in its commit.
"""

from __future__ import annotations

import json
import shutil

import pytest
from conftest import REPO, run_cli

from synbench.cells import expand_cells
from synbench.leaderboard import build_report
from synbench.plugins import create_plugin_manager
from synbench.store import SCHEMA_VERSION, Store
from synbench.suite import load_suite, read_toml

GOLDEN = REPO / "tests" / "golden"
STORE_V1 = REPO / "tests" / "data" / "store_v1"


def test_every_standard_suite_and_profile_keeps_its_cell_ids():
    golden = json.loads((GOLDEN / "cell_ids.json").read_text())
    plugins = create_plugin_manager()
    seen = {}
    for path in sorted((REPO / "suites").glob("*.toml")):
        for profile in [None, *sorted(read_toml(path).get("profiles", {}))]:
            cells = expand_cells(load_suite(path, profile), plugins)
            seen[f"{path.stem}:{profile or '-'}"] = [c.id for c in cells]
    assert seen.keys() == golden.keys()
    for key, ids in golden.items():
        assert seen[key] == ids, key


def _flagged_as_in_0_1_0(checkpoint: dict) -> bool:
    """The flag without the degenerate-rollouts reason, which synbench 0.1.0 did not have.

    Added deliberately after the golden files: PD on the 3-DOF arm drives its rollouts onto one
    trajectory (spread ~1e-14), so its SA is the maximum K − 1 by construction and is now flagged.
    """
    reasons = [r for r in (checkpoint["flag_reason"] or "").split("; ") if r]
    return any(not r.startswith("degenerate") for r in reasons)


SAME_REL = SAME_ABS = 1e-6
"""Tolerances of a golden number: a few float32 ulps (eps 1.2e-7), absolute for the run-level differences
of SA values of 1 to 8 (DSA, SEA)."""


def _same(got, want) -> bool:
    return got is None if want is None else got == pytest.approx(want, rel=SAME_REL, abs=SAME_ABS)


def _untrained(cell: dict, step: int) -> bool:
    """A checkpoint before the cell's first gradient step (a controller's, or before ``learning_starts``)."""
    return step <= int(cell["hyperparameters"].get("learning_starts", 0) or 0)


def _assert_same_numbers(golden_cells: dict, out) -> None:
    """Every golden number, or (on another kind of CPU) those of the checkpoints before any training.

    SB3 training is deterministic with one torch thread, but its float32 arithmetic follows the CPU's
    vector kernels (torch's CPU capability, e.g. AVX2 or AVX512): on an AMD EPYC (AVX2) the untrained SAC
    policies' checkpoints already differed from the golden numbers by up to 1.5e-4 relative (tiny action
    differences, grown over 720 physics steps) and the trained ones by up to 46 % (joint_correlation at
    step 400), while the PD controller's matched exactly. So the checkpoints before any gradient step
    decide: where they match, this CPU computes as the golden machine did and every number must match;
    where they do not, the controllers' numbers must still match and the test is skipped, saying why.
    """
    store = Store.open(out)
    try:
        stored = {c["id"]: c for c in store.cells()}
        assert set(golden_cells) <= set(stored)
        numbers = []  # (cell id, where, untrained?, metric, got, want)
        for cell_id, expected in golden_cells.items():
            assert stored[cell_id]["status"] == expected["status"] == "done", cell_id
            checkpoints = store.checkpoints(cell_id)
            assert [c["step"] for c in checkpoints] == [c["step"] for c in expected["checkpoints"]]
            for got, want in zip(checkpoints, expected["checkpoints"], strict=True):
                where, untrained = f"{cell_id} @ {want['step']}", _untrained(stored[cell_id], want["step"])
                if untrained:  # a trained policy's window and flags follow its numbers
                    assert got["window"] == want["window"], where
                    assert _flagged_as_in_0_1_0(got) == want["flagged"], where
                for name, value in want["metrics"].items():
                    numbers.append((cell_id, where, untrained, name, got["metrics"][name], value))
            run_metrics = store.run_metrics(cell_id)
            untrained = _untrained(stored[cell_id], max(c["step"] for c in checkpoints))
            for name, value in expected["run_metrics"].items():
                if name == "flagged_checkpoints":  # counts the new degenerate flags too
                    assert run_metrics[name] >= value, cell_id
                    continue
                numbers.append((cell_id, cell_id, untrained, name, run_metrics[name], value))
        off = [n for n in numbers if not _same(n[4], n[5])]
        if not off:
            return
        controllers = [n for n in off if max(stored[n[0]]["checkpoint_schedule"]) == 0]
        assert not controllers, controllers[:3]  # a controller computes the same on every CPU
        untrained = [n for n in off if n[2]]
        if not untrained:  # this CPU computes as the golden machine did: a number moved
            raise AssertionError(off[:3])
        first = untrained[0]
        pytest.skip(
            f"{len(off)} of {len(numbers)} golden numbers differ on this CPU kind (torch CPU capability "
            f"{_cpu_capability()}), {len(untrained)} of them before any training, e.g. {first[1]} "
            f"{first[3]} {first[4]!r} vs {first[5]!r}; the controllers' numbers all match"
        )
    finally:
        store.close()


def _cpu_capability() -> str:
    import torch

    return str(torch.backends.cpu.get_cpu_capability())


def _golden(suite: str) -> dict:
    return json.loads((GOLDEN / "smoke_metrics.json").read_text())[suite]


def test_arm_pd_smoke_cells_reproduce_the_golden_numbers(arm_pd_smoke):
    """The arm suite's smoke run (shared with tests/test_pd_plugin.py: trained once per session)."""
    _assert_same_numbers(_golden("arm_pd"), arm_pd_smoke)


@pytest.mark.slow
def test_locomotion_smoke_cells_reproduce_the_golden_numbers(locomotion_smoke):
    """The locomotion suite's smoke run (shared with tests/test_run_e2e.py's slow test)."""
    _assert_same_numbers(_golden("locomotion"), locomotion_smoke)


@pytest.mark.slow
@pytest.mark.parametrize("suite, extra", [("gait", []), ("redundancy", ["--seeds", "1"])])
def test_smoke_cells_reproduce_the_golden_numbers(suite, extra, tmp_path):
    out = tmp_path / suite
    args = ["run", f"suites/{suite}.toml", "--profile", "smoke", "--workers", "2", "--out", str(out), "-q"]
    result = run_cli(*args, *extra, timeout=1800)
    assert result.returncode == 0, result.stderr
    _assert_same_numbers(_golden(suite), out)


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
        assert _main_comparisons(got) == _main_comparisons(want)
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
    assert store.schema_version == SCHEMA_VERSION == 2
    _assert_report_matches_v1(build_report(store), golden)
    store.close()
