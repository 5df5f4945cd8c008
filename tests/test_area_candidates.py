"""The candidate spatiotemporal areas on analytic cases: coordination absent means zero excess.

- identical copies of one rollout: every surrogate trial is the observed one, so SA − SA_shuffled = 0
  exactly;
- every joint independent across trials (each joint's trials drawn on their own): the data are already a
  draw from the surrogates' distribution, so the excess is near 0, and far below that of trials whose
  joints share one latent movement (which differs from trial to trial).
"""

from __future__ import annotations

import numpy as np
import pytest

from synbench.analysis.area_candidates import ChanceCorrected, SurrogateExcess
from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.analysis.controls import (
    ControlProtocol,
    ControlShape,
    apply_protocol,
    control_info,
    control_settings,
    copied_actions,
)
from synbench.variability import NO_VARIABILITY

SHAPE = ControlShape(joints=4, rollouts=8, window=200)


def context(actions: np.ndarray) -> CheckpointContext:
    settings = control_settings(None, ControlProtocol("none", NO_VARIABILITY, "peak"), SHAPE)
    info = control_info(SHAPE.joints, SHAPE.window)
    return CheckpointContext(apply_protocol(actions, NO_VARIABILITY), info, settings)


def independent_joints(seed: int = 0) -> np.ndarray:
    """(R, T, J): each joint a sine of its own random phase and frequency per trial, scaled to ±0.5."""
    rng = np.random.default_rng(seed)
    t = np.arange(SHAPE.steps)[None, :, None] * 0.02
    phase = rng.uniform(0, 2 * np.pi, (SHAPE.rollouts, 1, SHAPE.joints))
    freq = rng.uniform(0.5, 2.0, (SHAPE.rollouts, 1, SHAPE.joints))
    return 0.5 * np.sin(2 * np.pi * freq * t + phase)


def shared_latent(seed: int = 0) -> np.ndarray:
    """(R, T, J): one latent sine per trial (its own phase and frequency), mixed into every joint by the same
    weights: the joints move together within each trial, differently from trial to trial."""
    rng = np.random.default_rng(seed)
    t = np.arange(SHAPE.steps)[None, :, None] * 0.02
    phase = rng.uniform(0, 2 * np.pi, (SHAPE.rollouts, 1, 1))
    freq = rng.uniform(0.5, 2.0, (SHAPE.rollouts, 1, 1))
    weights = rng.uniform(0.3, 0.6, (1, 1, SHAPE.joints))
    return weights * np.sin(2 * np.pi * freq * t + phase)


def test_identical_copies_have_no_excess_over_their_surrogates():
    assert SurrogateExcess().measure(context(copied_actions(SHAPE))) == pytest.approx(0.0, abs=1e-9)


def test_independent_joints_have_about_none_and_a_shared_latent_far_more():
    independent = SurrogateExcess().measure(context(independent_joints()))
    shared = SurrogateExcess().measure(context(shared_latent()))
    assert abs(independent) < 0.1 * shared
    assert ChanceCorrected().measure(context(shared_latent())) > ChanceCorrected().measure(
        context(independent_joints())
    )
