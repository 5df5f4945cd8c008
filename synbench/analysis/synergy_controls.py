"""Controls with a known answer for the synergy counts and similarities (docs/controls.md, "Synergy sets").

Two families of synthetic policies of :mod:`synbench.analysis.controls`' kind (k latent oscillators mixed into
J = 7 joints, per-rollout amplitudes), evaluated under a protocol, decomposed by
:func:`synbench.analysis.synergy_extraction.extract_synergies` exactly as a checkpoint is:

- **signed** (:func:`synbench.analysis.controls.latent_actions` with synergies of equal strength: the question
  here is which synergies, not how many): sinusoidal latents through a signed mixing matrix M; the PCA
  count must be k, and the PCA synergies must span M's columns (subspace similarity 1 against
  the truth, chance level against an unrelated M of another seed);
- **non-negative** (:func:`nonnegative_actions`): half-wave-rectified latents through a sparse
  non-negative M (:func:`sparse_mixing`: each joint driven mainly by one latent), the model NMF assumes;
  the NMF count must be k and the NMF synergies must be M's columns (matched cosine similarity 1 against
  the truth, chance level against an unrelated M).

The chance level is :func:`synbench.metrics.synergies.shuffled_chance` of the truth (its joints shuffled).
:func:`validation_table` gives the rows docs/controls.md shows; tests/test_synergy_sets.py holds them.
"""

from __future__ import annotations

import numpy as np

from synbench.analysis.checkpoint_context import CheckpointContext
from synbench.analysis.controls import (
    ARM_SHAPE,
    LEAD,
    PROTOCOLS,
    ControlProtocol,
    ControlShape,
    apply_protocol,
    control_info,
    control_settings,
    latent_actions,
    mixing_matrix,
    movement_of,
    period,
)
from synbench.analysis.synergy_extraction import SynergySet, extract_synergies
from synbench.metrics import synergies

UNRELATED_SEED = 99
"""Seed of the unrelated mixing matrices (another policy's synergies)."""

JOINTS = ARM_SHAPE.joints
"""J of the synergy-set controls (the 7-DOF arm's)."""

VALIDATION_PROTOCOLS = tuple(p for p in PROTOCOLS if p.name in ("none", "motor-0.02", "signal-0.1"))
"""The protocols of the validation table: none and two kinds of trial noise."""


def sparse_mixing(k: int, joints: int = JOINTS, seed: int = 0) -> np.ndarray:
    """A J × k non-negative mixing matrix, unit columns: joint j is driven mainly by one latent.

    Every joint gets weight 1 on its own latent (the latents share the joints out as evenly as they can)
    and 0.15 × |N(0, 1)| on every latent.
    """
    rng = np.random.default_rng([seed, k, 3])
    m = 0.15 * np.abs(rng.normal(size=(joints, k)))
    owner = rng.permutation(np.arange(joints) % k)
    m[np.arange(joints), owner] += 1.0
    return m / np.linalg.norm(m, axis=0)


def nonnegative_actions(k: int, shape: ControlShape = ARM_SHAPE, seed: int = 0) -> np.ndarray:
    """A policy of k non-negative synergies, (R, T, J) in [0, 1]: max(sin, 0) latents through a sparse M.

    As :func:`synbench.analysis.controls.latent_actions` otherwise (periods, per-rollout
    amplitudes U(0.5, 1.5), equal strengths, the shape's movement).
    """
    joints = shape.joints
    if not 1 <= k <= joints:
        raise ValueError(f"k must be in [1, {joints}], got {k}")
    rng = np.random.default_rng([seed, k, 2])
    t = np.arange(shape.steps)
    phases = rng.uniform(0, 2 * np.pi, size=k)
    latent = np.maximum(np.sin(2 * np.pi * t[:, None] / np.array([period(p) for p in range(k)]) + phases), 0)
    amplitudes = rng.uniform(0.5, 1.5, size=(shape.rollouts, k))
    actions = np.einsum("rk,tk,jk->rtj", amplitudes, latent, sparse_mixing(k, joints, seed))
    return np.clip(actions * (shape.movement / movement_of(actions)), 0.0, 1.0)


def as_channels(mixing: np.ndarray) -> np.ndarray:
    """A non-negative J × k mixing matrix as k synergies over the split channels (k × 2J, positive ones)."""
    out = np.zeros((mixing.shape[1], 2 * mixing.shape[0]))
    out[:, 0::2] = mixing.T
    return out


def synergy_set(actions: np.ndarray, protocol: ControlProtocol, seed: int = 0) -> SynergySet | None:
    """The synergy set synbench extracts from ``actions`` (R, T, J) evaluated under ``protocol``."""
    joints = actions.shape[2]
    batch = apply_protocol(actions, protocol.variability, seed)
    shape = ControlShape(joints=joints, rollouts=actions.shape[0], window=actions.shape[1] - LEAD)
    settings = control_settings(None, protocol, shape)
    return extract_synergies(CheckpointContext(batch, control_info(joints, shape.window), settings))


def _nmf_similarity(a: np.ndarray, b: np.ndarray) -> float:
    return synergies.matched_similarity(a, b, signed=False).similarity


def validation_row(family: str, k: int, protocol: ControlProtocol, seed: int = 0) -> dict:
    """One control: its counts, its similarity to the truth and to an unrelated mixing, and chance.

    ``family`` is ``"signed"`` (PCA: subspace similarity of the first ``pca_count`` directions) or
    ``"non-negative"`` (NMF: matched cosine similarity of the NMF synergies).
    """
    if family == "signed":
        found = synergy_set(latent_actions(k, seed=seed, equal=True), protocol, seed)
        truth = mixing_matrix(k, JOINTS, seed=seed).T
        unrelated = mixing_matrix(k, JOINTS, seed=UNRELATED_SEED).T
        assert found is not None and found.pca_count is not None
        mine = found.pca[: found.pca_count]
        similarity, per_joint = synergies.subspace_similarity, 1
    else:
        found = synergy_set(nonnegative_actions(k, seed=seed), protocol, seed)
        truth = as_channels(sparse_mixing(k, seed=seed))
        unrelated = as_channels(sparse_mixing(k, seed=UNRELATED_SEED))
        assert found is not None
        mine, similarity, per_joint = found.nmf, _nmf_similarity, 2
    chance = synergies.shuffled_chance(mine, truth, similarity, shuffles=200, channels_per_joint=per_joint)
    return {
        "family": family,
        "k": k,
        "protocol": protocol.name,
        "pca_count": found.pca_count,
        "nmf_count": found.nmf_count,
        "truth": similarity(mine, truth),
        "unrelated": similarity(mine, unrelated),
        "chance_mean": chance.mean,
        "chance_p95": chance.p95,
    }


def validation_table(seed: int = 0) -> list[dict]:
    """Every validation row: both families × each protocol of :data:`VALIDATION_PROTOCOLS` × each k."""
    return [
        validation_row(family, k, protocol, seed)
        for family in ("signed", "non-negative")
        for protocol in VALIDATION_PROTOCOLS
        for k in ARM_SHAPE.latents()
    ]
