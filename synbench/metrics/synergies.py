"""Which synergies a policy uses: how many, what they are, and how alike two sets of them are.

Pure functions on numpy arrays (numpy and scipy only; definitions in docs/metrics.md §11). A checkpoint's
**spatial** synergies are read from its windowed commands, every (rollout, step) sample a row of the
N × J matrix X (N = R·L samples, J joints; :func:`synbench.metrics.synergy.spatial_matrix`):

- **PCA** (of X, centred per joint): the synergies are the principal directions, unit vectors in joint
  space (k × J, sign-fixed so that each vector's largest-magnitude weight is positive); the VAF of the
  first k is the spatial R² curve of docs/metrics.md §1.5, the cumulative explained-variance ratio;
- **NMF** (of the uncentred commands split into non-negative channels, :func:`split_signed`: each joint
  j gives max(a_j, 0) and max(−a_j, 0), the established rule for signed signals): the synergies are
  non-negative vectors over the 2J channels, VAF = 1 − ‖X − WH‖²_F / ‖X‖²_F (uncentred, as in the
  muscle-synergy literature, Torres-Oviedo et al. 2006, J. Neurophysiol. 96: 1530). A signed latent
  drives both channels of a joint, so under the split one signed synergy becomes two NMF synergies.

The **count** is the smallest k whose VAF reaches a threshold (default 0.9; Tresch et al. 2006,
J. Neurophysiol. 95: 2199; d'Avella et al. 2003, Nat. Neurosci. 6: 300). Two sets are compared by the
**matched cosine similarity** (each synergy of one set paired with one of the other by the Hungarian
algorithm, maximising the summed |cos| for PCA, sign-free, or cos for NMF; the mean over the pairs) and
by the **principal angles** between the subspaces they span (degrees; 0 = the same subspace; their mean
cosine is the subspace similarity, the rotation-free comparison of PCA sets). The
**chance level** is the same similarity after each synergy of the second set has had its weights shuffled
across joints (seeded): what two sets with those weights but no shared joint structure give.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

DEFAULT_VAF = 0.9
"""The VAF threshold of the synergy count (90 % of the variance reconstructed)."""

CHANCE_SHUFFLES = 1000
"""Shuffled sets per chance level."""

CHANCE_SEED = 20061
"""Seed of the shuffles (a chance level is reproducible)."""


def count_at(vaf: np.ndarray, threshold: float = DEFAULT_VAF) -> int | None:
    """The smallest k with ``vaf[k − 1] >= threshold`` (1-based), or ``None`` if no k reaches it.

    Args:
        vaf: shape (K,), the VAF of k = 1..K synergies (non-decreasing, in [0, 1]).
        threshold: in (0, 1].
    """
    vaf = np.asarray(vaf, dtype=float)
    if not 0.0 < threshold <= 1.0:
        raise ValueError(f"threshold must be in (0, 1], got {threshold}")
    reached = np.flatnonzero(vaf >= threshold - 1e-12)
    return int(reached[0]) + 1 if reached.size else None


def unit_rows(vectors: np.ndarray) -> np.ndarray:
    """Each row scaled to unit norm (a zero row stays zero), shape unchanged (k, D)."""
    vectors = np.atleast_2d(np.asarray(vectors, dtype=float))
    norms = np.linalg.norm(vectors, axis=1, keepdims=True)
    return np.divide(vectors, norms, out=np.zeros_like(vectors), where=norms > 0)


def pca_synergies(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The principal directions of the centred N × J matrix ``X`` and their cumulative VAF.

    Returns:
        ``(synergies, vaf)``: synergies of shape (min(N, J), J), unit rows in order of explained variance,
        each sign-fixed (largest-magnitude weight positive); vaf of shape (min(N, J),), the cumulative
        explained-variance ratio of the first k.

    Raises:
        ValueError: a non-finite ``X`` or one without variance.
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or not np.all(np.isfinite(X)):
        raise ValueError(f"X must be a finite (N, J) matrix, got shape {X.shape}")
    centred = X - X.mean(axis=0, keepdims=True)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    total = float(np.sum(s**2))
    if total <= 0.0:
        raise ValueError("X has no variance: there is nothing to decompose")
    signs = np.where(vt[np.arange(len(vt)), np.argmax(np.abs(vt), axis=1)] >= 0, 1.0, -1.0)
    return vt * signs[:, None], np.minimum(np.cumsum(s**2) / total, 1.0)


def split_signed(X: np.ndarray) -> np.ndarray:
    """(N, J) signed samples → (N, 2J) non-negative channels: [max(X, 0), max(−X, 0)], joint-major pairs.

    Column 2j is joint j's positive part, column 2j + 1 its negative part.
    """
    X = np.asarray(X, dtype=float)
    out = np.empty((X.shape[0], 2 * X.shape[1]))
    out[:, 0::2] = np.maximum(X, 0.0)
    out[:, 1::2] = np.maximum(-X, 0.0)
    return out


def uncentred_vaf(X: np.ndarray) -> np.ndarray:
    """The VAF of the best rank-k approximation of ``X`` (N, D), uncentred, for k = 1..min(N, D).

    The truncated SVD's (Eckart–Young): an upper bound of every rank-k factorisation's VAF, NMF's included.
    """
    s = np.linalg.svd(np.asarray(X, dtype=float), compute_uv=False)
    total = float(np.sum(s**2))
    if total <= 0.0:
        raise ValueError("X is all zero: there is nothing to reconstruct")
    return np.minimum(np.cumsum(s**2) / total, 1.0)


def nmf_vaf(X: np.ndarray, activations: np.ndarray, synergies: np.ndarray) -> float:
    """Uncentred VAF of the reconstruction ``activations @ synergies`` of ``X``: 1 − ‖X − HW‖² / ‖X‖².

    Args:
        X: (N, D) non-negative data.
        activations: (N, k).
        synergies: (k, D).
    """
    X = np.asarray(X, dtype=float)
    total = float(np.sum(X**2))
    if total <= 0.0:
        raise ValueError("X is all zero: there is nothing to reconstruct")
    residual = X - np.asarray(activations) @ np.asarray(synergies)
    return float(1.0 - np.sum(residual**2) / total)


@dataclass(frozen=True)
class Match:
    """Two synergy sets paired one to one.

    Attributes:
        similarity: mean cosine of the matched pairs (|cos| where ``signed``), in [−1, 1] ([0, 1] signed).
        pairs: (i, j) index pairs, synergy i of the first set with synergy j of the second.
        cosines: the cosine of each pair, in the order of ``pairs``.
    """

    similarity: float
    pairs: tuple[tuple[int, int], ...]
    cosines: tuple[float, ...]


def matched_similarity(a: np.ndarray, b: np.ndarray, signed: bool = True) -> Match:
    """Pair the synergies of ``a`` (k_a × D) with those of ``b`` (k_b × D) by the Hungarian algorithm.

    ``min(k_a, k_b)`` pairs maximise the summed cosine (its absolute value where ``signed``: a PCA
    direction has no sign); the rows are compared as unit vectors.
    """
    from scipy.optimize import linear_sum_assignment  # here: scipy.optimize is slow to import

    a, b = unit_rows(a), unit_rows(b)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"synergies of {a.shape[1]} and {b.shape[1]} dimensions cannot be compared")
    cos = a @ b.T
    score = np.abs(cos) if signed else cos
    rows, cols = linear_sum_assignment(-score)
    values = tuple(float(score[i, j]) for i, j in zip(rows, cols, strict=True))
    pairs = tuple((int(i), int(j)) for i, j in zip(rows, cols, strict=True))
    return Match(float(np.mean(values)), pairs, values)


def principal_angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Principal angles (degrees, ascending) between the subspaces spanned by the rows of ``a`` and ``b``.

    ``min(k_a, k_b)`` angles; 0 where the subspaces share a direction, 90 where orthogonal.
    """
    from scipy.linalg import subspace_angles  # here: scipy.linalg is slow to import

    a, b = np.atleast_2d(a), np.atleast_2d(b)
    return np.sort(np.degrees(subspace_angles(a.T, b.T)))


def subspace_similarity(a: np.ndarray, b: np.ndarray) -> float:
    """Mean cosine of the principal angles between the spans of ``a`` and ``b``: 1 = one subspace.

    Rotation-free, so it compares PCA synergy sets whose directions turn inside a shared subspace
    (directions of near-equal variance are not identified one by one, their span is).
    """
    return float(np.mean(np.cos(np.radians(principal_angles(a, b)))))


@dataclass(frozen=True)
class Chance:
    """The chance level of a matched similarity: the second set's weights shuffled across joints.

    Attributes:
        mean: mean similarity over the shuffles.
        p95: its 95th percentile.
        p: the fraction of shuffles at least as similar as the observed pair, (1 + hits) / (1 + n).
        shuffles: n.
    """

    mean: float
    p95: float
    p: float
    shuffles: int


def shuffled_chance(
    a: np.ndarray,
    b: np.ndarray,
    similarity: Callable[[np.ndarray, np.ndarray], float],
    shuffles: int = CHANCE_SHUFFLES,
    seed: int = CHANCE_SEED,
    channels_per_joint: int = 1,
) -> Chance:
    """The chance level of ``similarity(a, b)``: the joints of each row of ``b`` permuted independently.

    A permutation keeps a synergy's weights (how concentrated it is) and destroys which joints carry them,
    so the shuffled sets say what the similarity of two such sets is without any shared structure.
    ``channels_per_joint`` = 2 for NMF synergies over the split channels: a joint's positive and negative
    channel move together (a shuffle never puts weight on a sign the data lack).
    ``similarity`` is e.g. :func:`subspace_similarity`, or :func:`matched_similarity`'s ``similarity``.
    """
    observed = similarity(a, b)
    rng = np.random.default_rng(seed)
    b = np.atleast_2d(np.asarray(b, dtype=float))
    values = np.empty(shuffles)
    for n in range(shuffles):
        shuffled = [
            row.reshape(-1, channels_per_joint)[rng.permutation(row.size // channels_per_joint)].ravel()
            for row in b
        ]
        values[n] = similarity(a, np.stack(shuffled))
    hits = int(np.sum(values >= observed - 1e-12))
    p95 = float(np.percentile(values, 95))
    return Chance(float(values.mean()), p95, (1 + hits) / (1 + shuffles), shuffles)


PA_SHUFFLES = 100
"""Surrogates of a parallel analysis (each joint's samples permuted independently)."""

PA_PERCENTILE = 95.0
"""The surrogate eigenvalues' percentile an observed eigenvalue must exceed."""

PA_SEED = 19650
"""Seed of the parallel analysis's permutations (the same surrogates for every checkpoint)."""


def parallel_analysis_count(
    X: np.ndarray, shuffles: int = PA_SHUFFLES, percentile: float = PA_PERCENTILE, seed: int = PA_SEED
) -> int:
    """Horn's parallel analysis: how many principal components carry more variance than chance.

    Horn (1965, *Psychometrika* 30: 179–185): the i-th eigenvalue of the covariance of the centred
    N × J samples ``X`` counts when it exceeds the ``percentile`` of the i-th eigenvalue of ``shuffles``
    surrogates in which every joint's N samples are permuted independently (each joint keeps its own
    values and variance, the covariation between joints is destroyed); the count is the number of leading
    components that do, so it stops at the first that does not. Covariance, not correlation: synbench
    never rescales joints (docs/metrics.md §1.1), so a surrogate's eigenvalues are about the joints' own
    variances, sorted, and a synergy counts when it carries more variance than the strongest joint would
    alone if the joints were independent. A weak synergy (the third of three whose variances fall as
    1 : 1/4 : 1/9) is therefore not counted: the count answers "how many components beat independent
    joints", with no threshold to choose, not "how many latent synergies drive the joints".

    Args:
        X: (N, J) samples, one row per (rollout, step).
        shuffles: surrogates (S).
        percentile: in (0, 100).
        seed: seed of the permutations.

    Returns:
        The count, 0..J.

    Raises:
        ValueError: a non-finite ``X`` or one without variance.
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or not np.all(np.isfinite(X)):
        raise ValueError(f"X must be a finite (N, J) matrix, got shape {X.shape}")
    centred = X - X.mean(axis=0, keepdims=True)
    n = centred.shape[0]
    observed = np.linalg.eigvalsh(centred.T @ centred / n)[::-1]
    if not observed[0] > 0.0:
        raise ValueError("X has no variance: there is nothing to count")
    rng = np.random.default_rng(seed)
    surrogate = np.empty((shuffles, centred.shape[1]))
    for s in range(shuffles):
        shuffled = rng.permuted(centred, axis=0)  # each column permuted on its own
        surrogate[s] = np.linalg.eigvalsh(shuffled.T @ shuffled / n)[::-1]
    above = observed > np.percentile(surrogate, percentile, axis=0)
    return int(above.size if above.all() else np.argmin(above))
