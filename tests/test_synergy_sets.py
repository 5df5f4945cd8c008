"""Synergy counts, synergy sets and their similarity: exact small cases, the controls, the stored sets."""

from __future__ import annotations

import importlib.util
import re

import numpy as np
import pytest
from conftest import REPO

from synbench.analysis import controls, synergy_controls
from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.analysis.synergy_extraction import (
    SYNERGY_COUNT,
    SYNERGY_COUNT_NMF,
    decompose,
    load_synergy_set,
)
from synbench.metrics import synergies

pytestmark = pytest.mark.xdist_group("synergy_sets")  # one worker builds the module's fixtures once


def test_the_count_is_the_first_k_reaching_the_threshold():
    assert synergies.count_at(np.array([0.5, 0.89, 0.9, 1.0])) == 3
    assert synergies.count_at(np.array([0.95, 1.0])) == 1
    assert synergies.count_at(np.array([0.2, 0.5]), 0.9) is None
    assert synergies.count_at(np.array([0.5, 0.8]), 0.8) == 2
    with pytest.raises(ValueError, match="threshold"):
        synergies.count_at(np.array([1.0]), 0.0)


def test_pca_synergies_are_the_principal_directions_with_their_vaf():
    rng = np.random.default_rng(0)
    latent = rng.normal(size=(500, 2)) * [3.0, 1.0]
    basis = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]]) / [[np.sqrt(2)], [1.0]]
    found, vaf = synergies.pca_synergies(latent @ basis + 5.0)  # the mean is removed
    assert synergies.subspace_similarity(found[:2], basis) == pytest.approx(1.0)
    np.testing.assert_allclose(np.abs(found[0]), basis[0], atol=0.02)
    assert vaf[1] == pytest.approx(1.0) and 0.85 < vaf[0] < 0.95  # variances 9 : 1
    assert np.all(found[np.arange(3), np.argmax(np.abs(found), axis=1)] > 0)  # sign-fixed


def test_the_sign_split_puts_each_joint_into_two_non_negative_channels():
    split = synergies.split_signed(np.array([[1.0, -2.0], [-0.5, 0.0]]))
    np.testing.assert_array_equal(split, [[1.0, 0.0, 0.0, 2.0], [0.0, 0.5, 0.0, 0.0]])


def test_matched_similarity_pairs_the_synergies_whatever_their_order_and_sign():
    a = np.eye(3)
    b = -np.eye(3)[[2, 0, 1]]
    match = synergies.matched_similarity(a, b, signed=True)
    assert match.similarity == pytest.approx(1.0)
    assert sorted(match.pairs) == [(0, 1), (1, 2), (2, 0)]
    # without the sign-free rule (NMF's non-negative synergies) an opposite vector is the worst match
    assert synergies.matched_similarity(a, b, signed=False).similarity == pytest.approx(0.0)
    assert synergies.principal_angles(np.eye(3)[:1], np.eye(3)[1:2]) == pytest.approx([90.0])


def test_the_chance_level_is_seeded_and_says_how_often_a_shuffle_is_as_similar():
    a = np.array([[1.0, 0.0, 0.0, 0.0]])
    chance = synergies.shuffled_chance(a, a, synergies.subspace_similarity, shuffles=400)
    again = synergies.shuffled_chance(a, a, synergies.subspace_similarity, shuffles=400)
    assert chance == again
    assert chance.mean == pytest.approx(0.25, abs=0.06)  # the weight lands on joint 0 one time in four
    assert chance.p == pytest.approx((1 + round(0.25 * 400)) / 401, abs=0.06)


def test_a_synergy_set_round_trips_through_its_stored_file(tmp_path):
    found = decompose(controls.latent_actions(2, equal=True)[:, controls.LEAD :].reshape(-1, 7))
    path = tmp_path / "s.npz"
    path.write_bytes(found.to_bytes())
    back = load_synergy_set(path)
    assert back.pca_count == found.pca_count == 2 and back.nmf_count == found.nmf_count
    np.testing.assert_array_equal(back.pca, found.pca)
    np.testing.assert_allclose(back.nmf_activations, found.nmf_activations)


def test_both_counts_read_one_decomposition_per_checkpoint(monkeypatch):
    import synbench.analysis.synergy_extraction as extraction

    calls = []
    real = extraction.decompose
    monkeypatch.setattr(extraction, "decompose", lambda *a, **k: calls.append(1) or real(*a, **k))
    protocol = controls.PROTOCOLS[0]
    batch = controls.apply_protocol(controls.latent_actions(3, equal=True), protocol.variability)
    settings = controls.control_settings(None, protocol, controls.ARM_SHAPE)
    context = CheckpointContext(batch, controls.control_info(7), settings)
    assert SYNERGY_COUNT.measure(context) == 3.0
    assert SYNERGY_COUNT_NMF.measure(context) == 5.0  # a signed synergy splits into two (about 2k)
    assert len(calls) == 1


def test_copies_of_one_rollout_have_no_synergy_set():
    protocol = controls.PROTOCOLS[0]
    assert synergy_controls.synergy_set(controls.copied_actions(), protocol) is None  # degenerate
    assert synergy_controls.synergy_set(controls.still_actions(), protocol) is None


@pytest.fixture(scope="module")
def validation() -> list[dict]:
    return synergy_controls.validation_table()


def test_the_controls_are_counted_and_recovered_and_an_unrelated_mixing_scores_at_chance(validation):
    for row in validation:
        where = f"{row['family']} k={row['k']} {row['protocol']}"
        if row["k"] == synergy_controls.JOINTS:  # full-dimensional: a threshold count cannot identify it
            continue
        count = row["pca_count"] if row["family"] == "signed" else row["nmf_count"]
        assert count == row["k"], where
        assert row["truth"] >= 0.99, where
        assert row["unrelated"] <= row["chance_p95"], where
        assert row["truth"] > row["chance_p95"] or (row["k"] == 1 and row["family"] == "non-negative"), where


def test_docs_controls_md_shows_the_validation_table_as_the_code_computes_it(validation):
    spec = importlib.util.spec_from_file_location("make_controls", REPO / "docs" / "make_controls.py")
    make = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make)
    text = (REPO / "docs" / "controls.md").read_text(encoding="utf-8")
    block = re.search(re.escape(make.SYNERGY_START) + r"\n(.*?)" + re.escape(make.SYNERGY_END), text, re.S)
    assert block, "docs/controls.md lacks its synergy-table markers"
    assert block.group(1) == make.synergy_table_markdown(validation), (
        "docs/controls.md's synergy table differs from synbench.analysis.synergy_controls; regenerate it "
        "with `.venv/bin/python docs/make_controls.py`"
    )


def test_a_run_stores_each_checkpoints_synergy_set_and_the_report_compares_them(tmp_path):
    """The PD controller on the 7-DOF circle: its seeds' synergy sets are one set."""
    from conftest import REPO as root
    from synbench_reports.reporters import MarkdownReporter
    from synbench_reports.synergy_figures import synergy_heatmaps, synergy_over_training

    from synbench.leaderboard import build_report
    from synbench.plugins import load_plugins
    from synbench.runner import execute, plan_run
    from synbench.store import Store

    plugins = load_plugins()
    only = ["label=Arm3D-7dof-circle", "algo=pd"]
    plan = plan_run(root / "suites" / "arm_pd.toml", profile="smoke", only=only, out=tmp_path)
    execute(plan, plugins=plugins)
    store = Store.open(tmp_path)
    try:
        for cell in plan.cells:
            (checkpoint,) = store.checkpoints(cell.id)
            stored = load_synergy_set(
                tmp_path / "cells" / cell.id / "synergies" / f"{checkpoint['step']}.npz"
            )
            assert stored.pca_count == checkpoint["metrics"]["synergy_count"]
        report = build_report(store)
    finally:
        store.close()
    (section,) = report["synergies"]
    assert section["joints"] == list(plan.cells[0].actuators)
    (diagonal, *_) = [r for r in section["similarity"] if r["method"] == "pca"]
    assert diagonal["a"] == diagonal["b"] == "pd" and diagonal["pairs"] == 1
    assert diagonal["similarity"] == pytest.approx(1.0)  # the controller's two seeds: one set of synergies
    import io

    text = io.StringIO()
    MarkdownReporter().render(report, text)
    assert "## Synergy sets: Arm3D-7dof-circle" in text.getvalue() and "| s_abduction |" in text.getvalue()
    assert synergy_heatmaps(report, "Arm3D-7dof-circle") is not None
    assert synergy_over_training(report, "Arm3D-7dof-circle") is not None
