"""Controls with a known answer, and the rule that judges a synergy metric on them
(synbench.analysis.validity).

The policies are built as synbench.analysis.controls says (rank k, unequal strengths, saturation, a closed
loop, the noise drawn as the collector draws it); the rule is tested on hand-made observations; the verdicts
at the arms' shape are what docs/controls.md claims (the whole table is in the slow set: about a minute).
"""

from __future__ import annotations

import numpy as np
import pytest

from synbench.analysis import controls, validity
from synbench.analysis.controls import ARM_SHAPE, ControlShape
from synbench.analysis.validity import Observation, judge
from synbench.metric_table import SynergyMeasure
from synbench.variability import NO_VARIABILITY, Variability, noisy_action, rollout_generator

pytestmark = pytest.mark.xdist_group("controls")  # one worker builds the module's fixtures once

AREA = SynergyMeasure("area", across_trials=True)
COUNT = SynergyMeasure("count")


def test_the_open_loop_controls_have_the_synergies_they_were_built_with():
    for k in ARM_SHAPE.latents():
        mixture = controls.latent_mixture(k, ARM_SHAPE)  # unscaled, unclipped
        assert mixture.shape == (ARM_SHAPE.rollouts, ARM_SHAPE.steps, ARM_SHAPE.joints)
        spatial = np.linalg.svd(mixture.reshape(-1, ARM_SHAPE.joints), compute_uv=False)
        assert np.sum(spatial > 1e-9 * spatial[0]) == k  # joints × time: rank k
        across = np.linalg.svd(mixture[:, controls.LEAD :].reshape(ARM_SHAPE.rollouts, -1), compute_uv=False)
        assert np.sum(across > 1e-9 * across[0]) == k  # trials × (time·joints): rank k
        matched = controls.latent_actions(k, ARM_SHAPE)
        assert np.abs(matched).max() <= 1.0  # clipped at the limits
        assert controls.movement_of(controls.latent_mixture(k, ARM_SHAPE) * 0 + matched) == pytest.approx(
            ARM_SHAPE.movement, rel=0.02
        )  # the run's movement (clipping at 0.15 barely touches it)


def test_the_synergies_are_of_unequal_strength_the_first_carrying_most():
    np.testing.assert_allclose(controls.strengths(3), [1.0, 0.5, 1 / 3])
    # equal amplitudes of every latent, then the spatial variances fall as 1/p² (up to the mixing)
    mixture = controls.latent_mixture(3, ARM_SHAPE)
    variances = np.linalg.svd(mixture.reshape(-1, ARM_SHAPE.joints), compute_uv=False) ** 2
    assert variances[0] / variances.sum() > 0.6


def test_the_saturating_family_puts_a_quarter_of_the_samples_at_the_limits():
    actions = controls.latent_actions(3, ARM_SHAPE, family="saturating")
    share = np.mean(np.abs(actions[:, controls.LEAD :]) >= 1.0 - 1e-12)
    assert share == pytest.approx(controls.SATURATING_SHARE, abs=0.01)
    busy = controls.latent_actions(3, ControlShape(saturation=0.4), family="saturating")
    assert np.mean(np.abs(busy[:, controls.LEAD :]) >= 1.0 - 1e-12) == pytest.approx(0.4, abs=0.01)
    with pytest.raises(ValueError, match="family"):
        controls.latent_actions(1, ARM_SHAPE, family="loud")


def test_the_closed_loop_drives_k_synergies_on_half_the_joints_and_holds_the_rest():
    batch = controls.closed_loop_batch(2, ARM_SHAPE, NO_VARIABILITY)
    driven = ARM_SHAPE.driven()
    assert driven == 4 and np.all(batch.action[:, :, driven:] == 0.0)  # held at 0, nothing to correct
    commands = batch.action[:, controls.LEAD :].reshape(-1, ARM_SHAPE.joints)
    spatial = np.linalg.svd(commands - commands.mean(axis=0), compute_uv=False)
    assert np.sum(spatial > 1e-6 * spatial[0]) == 2  # one linear controller per joint: rank k
    assert np.abs(batch.action).max() <= controls.CLOSED_LOOP_PEAK + 1e-9  # linear: below the clip
    assert ARM_SHAPE.closed_loop_latents() == (1, 2, 3)
    assert ControlShape(joints=3).closed_loop_latents() == ()


def test_the_closed_loop_draws_its_noise_as_the_collector_does_and_corrects_it():
    variability = Variability("motor_noise", std=0.05)
    batch = controls.closed_loop_batch(None, ARM_SHAPE, variability, seed=7)  # holding still
    rng = rollout_generator(7 + 1)  # rollout 1 of seed 7
    first = noisy_action(batch.action[1, 0], 0.05, -np.ones(7), np.ones(7), rng)
    np.testing.assert_allclose(batch.applied_action[1, 0], first)
    assert batch.action[:, 1:].std() > 0.01  # the commands react to the noise: a feedback controller


def test_the_open_loop_noise_is_drawn_as_the_collector_draws_it():
    actions = controls.latent_actions(2, ControlShape(rollouts=2, window=5))
    batch = controls.apply_protocol(actions, Variability("motor_noise", std=0.05), seed=11)
    rng = rollout_generator(12)  # rollout 1 of seed 11
    steps = actions.shape[1]
    one_step_at_a_time = np.stack(
        [noisy_action(actions[1, t], 0.05, -np.ones(7), np.ones(7), rng) for t in range(steps)]
    )
    np.testing.assert_array_equal(batch.applied_action[1], one_step_at_a_time)
    np.testing.assert_array_equal(batch.ctrl, batch.applied_action)


def test_a_protocol_is_named_as_the_robustness_grid_names_it():
    from synbench.analysis.robustness import DEFAULT_GRID

    names = {p.name for p in controls.PROTOCOLS}
    assert {p.name for p in DEFAULT_GRID} <= names
    assert controls.protocol_name(Variability("signal_noise", std=0.1), "none") == "signal-0.1-noalign"


# ------------------------------------------------------------------------------------------- the rule
def _observations(families: dict, negatives: dict | None = None) -> list:
    found = []
    for family, values in families.items():
        for k, value in values.items():
            found.append((family, k, Observation(value, None)))
    for name, (value, flag) in (negatives or {}).items():
        found.append((name, None, Observation(value, flag)))
    return found


def test_an_area_passes_when_it_falls_with_k_in_every_family_and_no_negative_reads_synergy():
    falling = {"matched": {1: 3.0, 2: 2.5, 3: 2.0, 7: 1.0}, "closed loop": {1: 3.0, 2: 2.0, 3: 1.5}}
    verdict = judge("x", AREA, _observations(falling, {"copies": (0.5, None), "still": (None, "flat")}), 7)
    assert verdict.status == "pass" and verdict.reasons == ()
    assert verdict.negatives["still"]["flagged"] and verdict.negatives["copies"]["value"] == 0.5


def test_an_area_that_ties_or_rises_does_not_rank_k_and_names_the_family():
    tie = {"matched": {1: 3.0, 2: 2.5, 3: 2.5, 7: 1.0}, "saturating": {1: 3.0, 2: 2.0, 3: 1.0, 7: 0.5}}
    verdict = judge("x", AREA, _observations(tie), 7)
    assert verdict.status == "fail" and verdict.reasons == ("does not rank k (matched)",)


def test_copies_that_read_more_synergy_than_no_synergy_fail_an_area_across_trials_only():
    families = {"matched": {1: 3.0, 2: 2.5, 3: 2.0, 7: 1.0}}
    observed = _observations(families, {"copies": (1.2, None)})
    assert judge("x", AREA, observed, 7).reasons == ("copies of one rollout score as coordination",)
    within = SynergyMeasure("area", across_trials=False)
    assert judge("x", within, observed, 7).status == "pass"  # copies leave a spatial measure unchanged


def test_a_count_must_rise_below_j_and_not_fall_at_j_and_zero_means_nothing_found():
    families = {"matched": {1: 1.0, 2: 2.0, 3: 3.0, 7: 3.0}}
    assert judge("n", COUNT, _observations(families, {"hold": (0.0, None)}), 7).status == "pass"
    one_too_few = {"matched": {1: 1.0, 2: 2.0, 3: 2.0, 7: 2.67}}
    assert judge("n", COUNT, _observations(one_too_few), 7).reasons == ("does not rank k (matched)",)
    still_counts_one = judge("n", COUNT, _observations(families, {"hold": (1.0, None)}), 7)
    assert still_counts_one.reasons == ("a PD controller holding still scores as coordination",)


def test_a_metric_without_values_on_the_controls_is_not_assessed():
    verdict = judge("ucm", AREA, _observations({"matched": {1: None, 2: None}}), 7)
    assert verdict.status == "not assessed"


# ---------------------------------------------------------------------------- verdicts at the arms' shape
@pytest.fixture(scope="module")
def arm_verdicts() -> dict:
    from synbench.plugins import load_plugins

    registered = {m.name: m for m in load_plugins().metrics.in_registration_order()}
    by_name = {p.name: p for p in controls.PROTOCOLS}
    asked = {  # the metrics each protocol's tests read (a verdict does not depend on its neighbours)
        "none": ("spatial_sa", "synergy_count", "synergy_count_pa"),
        "motor-0.02": ("spatial_sa", "sa"),  # no synergy count: the synergy set's NMF is spared
    }
    return {
        name: validity.assess([registered[m] for m in metrics], ARM_SHAPE, by_name[name])
        for name, metrics in asked.items()
    }


def test_the_spatial_area_passes_with_and_without_the_arms_motor_noise(arm_verdicts):
    for protocol in ("none", "motor-0.02"):
        assert arm_verdicts[protocol]["spatial_sa"].status == "pass", protocol


def test_the_thesis_area_fails_under_noise_and_scores_noisy_copies_as_coordination(arm_verdicts):
    verdict = arm_verdicts["motor-0.02"]["sa"]
    assert verdict.status == "fail"
    assert "copies of one rollout score as coordination" in verdict.reasons
    assert not verdict.negatives["copies"]["ok"]


def test_a_ninety_percent_count_does_not_count_the_third_of_three_unequal_synergies(arm_verdicts):
    verdict = arm_verdicts["none"]["synergy_count"]
    assert verdict.status == "fail"
    assert verdict.families["matched"][3] == pytest.approx(2.0)  # the third carries 8 % of the variance


def test_parallel_analysis_counts_the_components_above_independent_joints_only(arm_verdicts):
    matched = arm_verdicts["none"]["synergy_count_pa"].families["matched"]
    assert matched[1] == 1.0 and matched[2] == 1.0  # the second synergy carries less than one joint


@pytest.mark.slow
def test_docs_controls_md_shows_the_tables_as_the_code_computes_them():
    import importlib.util
    import re

    from conftest import REPO

    spec = importlib.util.spec_from_file_location("make_controls", REPO / "docs" / "make_controls.py")
    make = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make)
    text = (REPO / "docs" / "controls.md").read_text(encoding="utf-8")
    for start, end, rows in (
        (make.START, make.END, make.controls_rows()),
        (make.CANDIDATES_START, make.CANDIDATES_END, make.candidate_rows()),
    ):
        block = re.search(re.escape(start) + r"\n(.*?)" + re.escape(end), text, re.S)
        assert block, f"docs/controls.md lacks its {start} markers"
        assert block.group(1) == make.table_markdown(rows), (
            "docs/controls.md's table differs from the code; regenerate it with "
            "`.venv/bin/python docs/make_controls.py`"
        )
    candidates = {(r["metric"], r["protocol"]): r["status"] for r in make.candidate_rows()}
    assert all(
        any(candidates[(name, p.name)] != "pass" for p in controls.PROTOCOLS)
        for name in ("sa_excess", "sa_kappa", "sa_floor")
    )  # no chance-corrected spatiotemporal area passes every protocol (docs/controls.md)
