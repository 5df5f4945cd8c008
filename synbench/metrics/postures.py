"""Postural synergies: the principal components of joint postures (numpy only; docs/metrics.md §13).

A posture is the vector of a hand's joint angles at the task's key moment, here the state after an
evaluation rollout's last step: N postures (one per rollout, or pooled over rollouts, seeds and tasks) of
J joint angles make the N × J matrix P (rad). Its PCA, centred per joint, gives the **postural
synergies** (unit vectors in joint space, sign-fixed: largest-magnitude weight positive) and the **VAF
curve**, the cumulative share of the postures' variance that the first k explain (Santello, Flanders &
Soechting 1998, J. Neurosci. 18: 10105: two components explain more than 80 % of 57 grasp postures of
15 finger joints). The number of postural synergies for a level is the smallest k whose VAF reaches it.

**What N postures can show.** The centred matrix has rank at most N − 1: with N ≤ J the VAF reaches 1 by
k = N − 1 whatever the hand does, and any N postures of independent joints read as a few synergies. So the
analysis needs N ≥ J + 1 (:func:`measurable`), and every VAF comes with its **chance level**
(:func:`chance_vaf`): the VAF of the same k after each joint's N angles are permuted independently across
the postures (each joint keeps its values, their covariation is gone), the mean over seeded shuffles. A
VAF above its chance level is coordination between the joints; near it, the sample size speaks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synbench.metrics.synergies import count_at, pca_synergies

__all__ = [
    "CHANCE_SEED",
    "CHANCE_SHUFFLES",
    "LEVELS",
    "PostureSynergies",
    "chance_vaf",
    "final_postures",
    "measurable",
    "posture_synergies",
]

LEVELS = (0.8, 0.9)
"""The VAF levels at which the number of postural synergies is counted (80 %: Santello et al.'s figure)."""

CHANCE_SHUFFLES = 100
"""Joint-permuted surrogates per chance level."""

CHANCE_SEED = 1998
"""Seed of the surrogates (a chance level is reproducible)."""


def final_postures(qpos: np.ndarray, joints: np.ndarray | tuple[int, ...]) -> np.ndarray:
    """The posture after each rollout's last step: ``qpos[:, -1, joints]``.

    Args:
        qpos: joint angles, shape (R, T + 1, J_all), rad (index 0 the reset state).
        joints: the posture's joints, indices into the last axis (J of them).

    Returns:
        Shape (R, J), rad.

    Raises:
        ValueError: ``qpos`` not 3-D with a step, an index out of range, or non-finite angles.
    """
    q = np.asarray(qpos, dtype=float)
    if q.ndim != 3 or q.shape[1] == 0:
        raise ValueError(f"qpos must have shape (R, T + 1, J), got {q.shape}")
    index = np.asarray(joints, dtype=np.intp)
    if index.ndim != 1 or index.size == 0 or index.min() < 0 or index.max() >= q.shape[2]:
        raise ValueError(f"joints must index the {q.shape[2]} joints of qpos, got {index.tolist()}")
    postures = q[:, -1, index]
    if not np.all(np.isfinite(postures)):
        raise ValueError("the postures hold NaN or inf")
    return postures


def measurable(n_postures: int, n_joints: int) -> bool:
    """Whether N postures of J joints can show how many synergies there are: N ≥ J + 1 (full rank)."""
    return n_postures >= n_joints + 1 and n_joints >= 2


@dataclass(frozen=True)
class PostureSynergies:
    """The postural synergies of N postures of J joints.

    Attributes:
        synergies: (min(N, J), J) unit rows in order of explained variance (sign-fixed), rad per unit.
        vaf: (J,) cumulative VAF of k = 1..J components, in [0, 1] (1 from k = rank on).
        counts: level → the number of components whose VAF reaches it (:data:`LEVELS`).
        chance: (J,) mean VAF of k = 1..J components over the joint-permuted surrogates.
        n_postures: N.
    """

    synergies: np.ndarray
    vaf: np.ndarray
    counts: dict[float, int]
    chance: np.ndarray
    n_postures: int


def _vaf_curve(postures: np.ndarray) -> np.ndarray:
    """(J,) cumulative VAF of the centred (N, J) postures, padded with 1 past min(N, J)."""
    _, vaf = pca_synergies(postures)
    padded = np.ones(postures.shape[1])
    padded[: vaf.size] = vaf
    return padded


def chance_vaf(postures: np.ndarray, shuffles: int = CHANCE_SHUFFLES, seed: int = CHANCE_SEED) -> np.ndarray:
    """The VAF curve of postures whose joints vary independently: (J,), the mean over surrogates.

    Each surrogate permutes every joint's N angles independently across the postures
    (``np.random.default_rng(seed)``), keeping each joint's values and variance and removing their
    covariation; a surrogate without variance is skipped.

    Raises:
        ValueError: ``postures`` not a finite (N, J) matrix with variance, or ``shuffles`` < 1.
    """
    P = np.asarray(postures, dtype=float)
    if shuffles < 1:
        raise ValueError(f"shuffles must be >= 1, got {shuffles}")
    _vaf_curve(P)  # the checks of pca_synergies
    rng = np.random.default_rng(seed)
    curves = []
    for _ in range(shuffles):
        surrogate = np.column_stack([rng.permutation(P[:, j]) for j in range(P.shape[1])])
        curves.append(_vaf_curve(surrogate))
    return np.mean(curves, axis=0)


def posture_synergies(
    postures: np.ndarray, shuffles: int = CHANCE_SHUFFLES, seed: int = CHANCE_SEED
) -> PostureSynergies:
    """PCA of the postures (N, J), rad: synergies, VAF curve, counts at :data:`LEVELS`, chance curve.

    Raises:
        ValueError: ``postures`` not a finite (N, J) matrix with J >= 2, or without variance.
    """
    P = np.asarray(postures, dtype=float)
    if P.ndim != 2 or P.shape[1] < 2 or P.shape[0] < 2:
        raise ValueError(f"postures must be an (N, J) matrix with N, J >= 2, got shape {P.shape}")
    synergies, _ = pca_synergies(P)
    vaf = _vaf_curve(P)
    counts = {level: int(count_at(vaf, level) or P.shape[1]) for level in LEVELS}
    return PostureSynergies(synergies, vaf, counts, chance_vaf(P, shuffles, seed), int(P.shape[0]))
