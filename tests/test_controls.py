"""Controls with a known answer: which synergy metric ranks k latent synergies under which protocol.

The verdicts below are what synbench's own analysis gives on the synthetic policies of
synbench.controls (seeded, deterministic); docs/controls.md shows the whole table. A change that moves
one of them changes what docs/controls.md and the reports' notes may claim.
"""

from __future__ import annotations

import numpy as np
import pytest

from synbench import controls


@pytest.fixture(scope="module")
def table() -> dict[tuple[str, str], dict]:
    return {(row["metric"], row["protocol"]): row for row in controls.control_table()}


def test_the_positive_controls_have_the_synergies_they_were_built_with():
    for k in controls.LATENTS:
        actions = controls.latent_actions(k)
        assert actions.shape == (controls.ROLLOUTS, controls.STEPS, controls.JOINTS)
        assert np.sqrt(np.mean(actions**2)) == pytest.approx(controls.RMS)  # the same power for every k
        spatial = np.linalg.svd(actions.reshape(-1, controls.JOINTS), compute_uv=False)
        assert np.sum(spatial > 1e-9 * spatial[0]) == k  # joints × time: rank k
        start, length = controls.WINDOW
        across = np.linalg.svd(
            actions[:, start : start + length].reshape(controls.ROLLOUTS, -1), compute_uv=False
        )
        assert np.sum(across > 1e-9 * across[0]) == k  # trials × (time·joints): rank k


def test_every_synergy_area_ranks_k_without_noise_with_or_without_alignment(table):
    for metric in controls.METRICS:
        for protocol in ("none", "none-noalign"):
            row = table[(metric, protocol)]
            assert row["passes"], (metric, protocol, row["areas"])


def test_the_spatial_area_passes_every_control_under_every_protocol(table):
    failing = [p.name for p in controls.PROTOCOLS if not table[("spatial_sa", p.name)]["passes"]]
    assert failing == []


def test_the_reference_area_scores_copied_trials_under_noise_as_coordination(table):
    """The 1mᵀ bound: identical trials plus noise score above the policy with no synergy at all."""
    noisy = [p.name for p in controls.PROTOCOLS if p.variability.active]
    for protocol in noisy:
        row = table[("sa:reference", protocol)]
        assert not row["copies"]["ok"], protocol
        assert row["copies"]["area"] > row["areas"][controls.JOINTS]


def test_peak_alignment_makes_copied_trials_look_coordinated_for_the_centred_variants(table):
    """Aligned to joint 0's peak, noisy copies of one rollout pick different cycles and shift apart."""
    for metric in ("sa:vaf", "sa:ral"):
        for dose in ("motor-0.01", "motor-0.02", "motor-0.05", "signal-0.1"):
            assert not table[(metric, dose)]["copies"]["ok"], (metric, dose)
            assert table[(metric, f"{dose}-noalign")]["copies"]["ok"], (metric, dose)


def test_no_spatiotemporal_variant_ranks_k_at_every_motor_noise_dose(table):
    for metric in ("sa:reference", "sa:vaf", "sa:ral"):
        ranked = [
            table[(metric, f"motor-{d}{a}")]["ranked"]
            for d in ("0.01", "0.02", "0.05")
            for a in ("", "-noalign")
        ]
        assert not all(ranked), metric


def test_a_still_policy_is_flagged_under_every_protocol_and_metric(table):
    for row in table.values():
        assert row["still"]["flag"] is not None and row["still"]["ok"], (row["metric"], row["protocol"])


def test_copies_without_noise_are_flagged_degenerate(table):
    from synbench.synergy_analysis import is_degenerate

    for metric in controls.METRICS:
        assert is_degenerate(table[(metric, "none")]["copies"]["flag"]), metric


def test_the_noise_is_drawn_as_the_collector_draws_it():
    from synbench.variability import Variability, noisy_action, rollout_generator

    actions = controls.latent_actions(2, rollouts=2, steps=5)
    batch = controls.apply_protocol(actions, Variability("motor_noise", std=0.05), seed=11)
    rng = rollout_generator(12)  # rollout 1 of seed 11
    one_step_at_a_time = np.stack(
        [noisy_action(actions[1, t], 0.05, -np.ones(7), np.ones(7), rng) for t in range(5)]
    )
    np.testing.assert_array_equal(batch.applied_action[1], one_step_at_a_time)
    np.testing.assert_array_equal(batch.ctrl, batch.applied_action)
