"""The uncontrolled-manifold (UCM) analysis of trial-to-trial joint variance: V_UCM, V_ORT and ΔV.

Pure functions on numpy arrays (numpy only; docs/metrics.md, "UCM synergy index"). The analysis of
Scholz & Schöner (1999, Exp. Brain Res. 126: 289–306) and Latash, Scholz & Schöner (2002, Exerc. Sport Sci.
Rev. 30: 26–31): at each time step, the joint configurations of R trials scatter around their mean; the
linearised task map (the task Jacobian J, E × d) splits that scatter into the part inside the null space
of J, which leaves the task variable (here: the tracked point) unchanged — the uncontrolled manifold —
and the part in its orthogonal complement, which moves it.

Notation for one step: q_r (d,) the actuated joint angles of trial r (rad), q̄ their mean over the R
trials, J (E, d) the task Jacobian for q̄ (m/rad), k = rank J, d_ORT = k, d_UCM = d − k. With an orthonormal
basis N (d × d_UCM) of the null space of J and O (d × d_ORT) of its row space:

- V_UCM = Σ_r ‖Nᵀ(q_r − q̄)‖² / (R − 1), V_ORT = Σ_r ‖Oᵀ(q_r − q̄)‖² / (R − 1), V_TOT = V_UCM + V_ORT
  (rad²; totals over each subspace, so V/d_UCM and V/d_ORT are the variances per dimension);
- ΔV = (V_UCM/d_UCM − V_ORT/d_ORT) / (V_TOT/d), in [−d/d_ORT, d/d_UCM]: > 0 when the trials vary more,
  per dimension, along the manifold than across it (a synergy stabilising the task variable), 0 for
  isotropic scatter, < 0 when they vary more in the directions that move the task variable;
- ΔVz = ½ ln((ΔV + d/d_ORT) / (d/d_UCM − ΔV)), the Fisher-type z-transform that the UCM literature
  applies to ΔV before statistics (it maps ΔV's bounded range onto the real line; for four fingers and
  their total force, d = 4, d_ORT = 1: ½ ln((4 + ΔV)/(4/3 − ΔV))). Substituting ΔV shows ΔVz = ½ ln(V_UCM /
  V_ORT), the ratio of the **totals**, so isotropic scatter gives ½ ln(d_UCM/d_ORT), not 0: ΔVz cannot be
  compared across designs with different d (0, 0.35, 0.55 for a planar arm's 4, 6, 8 joints);
- ΔVz₀ = ΔVz − ½ ln(d_UCM/d_ORT) = ½ ln((V_UCM/d_UCM) / (V_ORT/d_ORT)), the ratio of the variances **per
  dimension**: 0 for isotropic scatter whatever d_UCM and d_ORT, the form to compare across DOF;
- the shuffled-trials surrogate (Müller & Sternad 2003, Biol. Cybern. 89: 22–33, the randomisation
  method behind their "covariation" component): each joint's trajectory is reassigned to another trial,
  independently per joint, which destroys the covariation between joints and keeps each joint's variance
  (and the mean configuration, so the Jacobian) exactly. ΔV − ΔV_shuffled is what the covariation adds:
  a passive structure (noise of equal std moving light distal joints most) gives ΔV > 0 and the same
  ΔV_shuffled, so an excess of 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RANK_TOLERANCE = 1e-9
"""A singular value of J below this × its largest counts as zero (a singular configuration)."""

SHUFFLES = 200
"""Surrogate data sets of the shuffled-trials control, by default."""

SHUFFLE_SEED = 0x0C0FFEE
"""Seed of the shuffles: the same permutations for every checkpoint (common random numbers)."""

_SHUFFLE_CHUNK = 50


@dataclass(frozen=True)
class UCMResult:
    """The UCM analysis of one window.

    Attributes:
        delta_v: ΔV averaged over the window's usable steps (dimensionless).
        delta_v_z: ΔVz of that average (``±inf`` at the bounds: all variance in one subspace).
        steps_delta_v: ΔV per step, (L,), NaN where a step is not usable.
        v_ucm: V_UCM per step, (L,), rad² (a total over the d_UCM dimensions).
        v_ort: V_ORT per step, (L,), rad².
        d_ucm: the null space's dimension d − k.
        d_ort: the task space's dimension k (the rank of J).
        steps_used: steps that entered ΔV: rank k and V_TOT > 0.
        delta_v_z0: ΔVz₀ = ΔVz − ½ ln(d_UCM/d_ORT), 0 for isotropic scatter at every d (``±inf`` at the
            bounds).
        delta_v_shuffled: mean over the shuffled-trials surrogates of their ΔV (NaN without shuffles).
        shuffle_p: (1 + surrogates with ΔV >= the observed) / (1 + shuffles): how often chance covariation
            reaches the observed ΔV (NaN without shuffles).
        shuffles: the number of surrogates.
    """

    delta_v: float
    delta_v_z: float
    steps_delta_v: np.ndarray
    v_ucm: np.ndarray
    v_ort: np.ndarray
    d_ucm: int
    d_ort: int
    steps_used: int
    delta_v_z0: float = float("nan")
    delta_v_shuffled: float = float("nan")
    shuffle_p: float = float("nan")
    shuffles: int = 0

    @property
    def delta_v_excess(self) -> float:
        """ΔV − ΔV_shuffled: the part of ΔV the covariation between joints makes (NaN without shuffles)."""
        return self.delta_v - self.delta_v_shuffled


def null_offset(d_ucm: int, d_ort: int) -> float:
    """½ ln(d_UCM/d_ORT): ΔVz of isotropic scatter, which :func:`fisher_z` minus this sets to 0."""
    return float(0.5 * np.log(d_ucm / d_ort))


def delta_v_bounds(d: int, d_ucm: int, d_ort: int) -> tuple[float, float]:
    """(min, max) of ΔV: (−d/d_ORT, d/d_UCM), all variance orthogonal or all inside the manifold."""
    return -d / d_ort, d / d_ucm


def synergy_index(v_ucm: np.ndarray, v_ort: np.ndarray, d_ucm: int, d_ort: int) -> np.ndarray:
    """ΔV = (V_UCM/d_UCM − V_ORT/d_ORT) / (V_TOT/d), elementwise; NaN where V_TOT = 0.

    Args:
        v_ucm: variance inside the null space (a total over its d_UCM dimensions), any shape, >= 0.
        v_ort: variance in the orthogonal complement (total over d_ORT dimensions), same shape, >= 0.
        d_ucm: d − rank J, >= 1.
        d_ort: rank J, >= 1.
    """
    v_ucm, v_ort = np.asarray(v_ucm, dtype=float), np.asarray(v_ort, dtype=float)
    total = v_ucm + v_ort
    d = d_ucm + d_ort
    with np.errstate(divide="ignore", invalid="ignore"):
        index = (v_ucm / d_ucm - v_ort / d_ort) / (total / d)
    return np.where(total > 0, index, np.nan)


def fisher_z(delta_v: float, d_ucm: int, d_ort: int) -> float:
    """ΔVz = ½ ln((ΔV − min) / (max − ΔV)) with the bounds of :func:`delta_v_bounds`; ±inf at a bound."""
    low, high = delta_v_bounds(d_ucm + d_ort, d_ucm, d_ort)
    if delta_v >= high:
        return float("inf")
    if delta_v <= low:
        return float("-inf")
    return float(0.5 * np.log((delta_v - low) / (high - delta_v)))


def ucm_analysis(
    qpos: np.ndarray, jacobians: np.ndarray, shuffles: int = 0, seed: int = SHUFFLE_SEED
) -> UCMResult | None:
    """ΔV, ΔVz and ΔVz₀ of a window of R trials, the Jacobian taken for the trials' mean configuration.

    Args:
        qpos: joint angles, (R, L, d): trial r at window step t (rad); R >= 2.
        jacobians: the task Jacobian each trial recorded at that state, (R, L, E, d) (m/rad). The
            Jacobian **for** the mean configuration q̄_t is their mean over the trials: J(q_r) = J(q̄) +
            ∇J·(q_r − q̄) + O(‖q_r − q̄‖²), and the first-order terms cancel in the mean because the
            deviations from q̄ sum to zero, so the mean is J(q̄) up to second order in the spread (exact
            for identical trials); the Jacobian of one trial would be off at first order.
        shuffles: surrogate data sets of the shuffled-trials control (0: none). Surrogate s gives joint j
            of trial r the whole window of joint j of trial π_sj(r), π_sj a random permutation of the R
            trials drawn independently per joint; its ΔV is computed exactly as the observed one (same
            J̄, same steps: the mean configuration and every joint's variance are unchanged).
        seed: seed of the permutations.

    Returns:
        The analysis, or ``None`` where ΔV is undefined: no null space (rank J = d at every step, e.g. 3
        joints and a 3-D target) or no variance at any usable step. Steps where J loses rank (a singular
        configuration, where the linearisation fails) or the trials coincide are left out of the average.

    Raises:
        ValueError: for mismatched or non-finite inputs, or R < 2.
    """
    q = np.asarray(qpos, dtype=float)
    jac = np.asarray(jacobians, dtype=float)
    if q.ndim != 3 or jac.ndim != 4 or jac.shape[:2] != q.shape[:2] or jac.shape[3] != q.shape[2]:
        raise ValueError(
            f"qpos must be (R, L, d) and jacobians (R, L, E, d) with the same R, L and d; got {q.shape} and "
            f"{jac.shape}"
        )
    if q.shape[0] < 2:
        raise ValueError(f"the UCM analysis needs at least 2 trials, got {q.shape[0]}")
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(jac))):
        raise ValueError("qpos and jacobians must be finite")
    trials, _, d = q.shape
    deviations = q - q.mean(axis=0)  # (R, L, d)
    _, singular, vt = np.linalg.svd(jac.mean(axis=0), full_matrices=True)  # (L, E), (L, d, d)
    largest = singular.max(axis=1, keepdims=True)
    ranks = np.sum(singular > RANK_TOLERANCE * np.where(largest > 0, largest, 1.0), axis=1)  # (L,)
    rank = int(ranks.max())
    if rank == 0 or rank >= d:
        return None  # no task space, or no null space: ΔV is undefined
    coordinates = np.einsum("ljk,rlk->rlj", vt, deviations)  # deviations in the right-singular basis
    variance = np.sum(coordinates**2, axis=0) / (trials - 1)  # (L, d): along each basis vector
    v_ort = variance[:, :rank].sum(axis=1)
    v_ucm = variance[:, rank:].sum(axis=1)
    steps = synergy_index(v_ucm, v_ort, d - rank, rank)
    steps = np.where(ranks == rank, steps, np.nan)  # a singular configuration: left out
    usable = np.isfinite(steps)
    if not np.any(usable):
        return None
    mean = float(steps[usable].mean())
    surrogate = _shuffled_delta_v(deviations, vt, rank, usable, shuffles, seed) if shuffles else None
    z = fisher_z(mean, d - rank, rank)
    return UCMResult(
        delta_v=mean,
        delta_v_z=z,
        steps_delta_v=steps,
        v_ucm=v_ucm,
        v_ort=v_ort,
        d_ucm=d - rank,
        d_ort=rank,
        steps_used=int(usable.sum()),
        delta_v_z0=z - null_offset(d - rank, rank),
        delta_v_shuffled=float("nan") if surrogate is None else float(surrogate.mean()),
        shuffle_p=float("nan")
        if surrogate is None
        else float((1 + np.count_nonzero(surrogate >= mean - 1e-12)) / (1 + surrogate.size)),
        shuffles=int(shuffles),
    )


def _shuffled_delta_v(
    deviations: np.ndarray, vt: np.ndarray, rank: int, usable: np.ndarray, shuffles: int, seed: int
) -> np.ndarray:
    """ΔV (window mean over the ``usable`` steps) of each shuffled-trials surrogate, (shuffles,).

    Args:
        deviations: q − q̄, (R, L, d) rad.
        vt: right singular vectors of J̄ per step, (L, d, d); its first ``rank`` rows span the task space.
        rank: d_ORT.
        usable: (L,) bool, the steps the observed ΔV averaged over.
        shuffles: number of surrogates.
        seed: seed of the permutations.
    """
    trials, steps, d = deviations.shape
    rng = np.random.default_rng(seed)
    found = []
    for start in range(0, shuffles, _SHUFFLE_CHUNK):
        count = min(_SHUFFLE_CHUNK, shuffles - start)
        order = rng.permuted(np.broadcast_to(np.arange(trials), (count, d, trials)), axis=2)  # (S, d, R)
        shuffled = deviations[
            order.transpose(0, 2, 1)[:, :, None, :],  # (S, R, 1, d): which trial each joint is taken from
            np.arange(steps)[None, None, :, None],
            np.arange(d)[None, None, None, :],
        ]  # (S, R, L, d)
        coordinates = np.einsum("ljk,srlk->srlj", vt, shuffled)
        variance = np.sum(coordinates**2, axis=1) / (trials - 1)  # (S, L, d)
        index = synergy_index(variance[..., rank:].sum(-1), variance[..., :rank].sum(-1), d - rank, rank)
        found.append(index[:, usable].mean(axis=1))
    return np.concatenate(found)
