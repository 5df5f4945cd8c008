"""Motor-synergy metrics: PCA R² curves of action matrices, their areas, and run-level summaries.

Pure functions on numpy arrays (numpy only; definitions in docs/metrics.md §1). Notation for one
checkpoint: R rollouts of T steps of J joints. Signals are the applied control in actuator units
(dimensionless, ctrl range [-1, 1]) unless a suite chooses actuator force (N·m).

Directions: a higher surface area (SA, FSA) means more synergy (a few components reconstruct the
motion); DSA is higher when synergy grew during training; SEA (the thesis's ASA) measures how much the
synergy level moved while learning, read as joint redundancy, and is lower in the thesis's "optimal"
region (high performance, low SEA).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

Variant = Literal["reference", "vaf", "ral"]
Rule = Literal["simpson", "trapezoid"]
Align = Literal["peak", "none"]

VARIANTS: tuple[str, ...] = ("reference", "vaf", "ral")
RULES: tuple[str, ...] = ("simpson", "trapezoid")
ALIGNS: tuple[str, ...] = ("peak", "none")

DIRECTIONS = {
    "sa": "higher",
    "spatial_sa": "higher",
    "fsa": "higher",
    "dsa": "higher",
    "sea": "lower",
}
"""Whether a higher or a lower value of each synergy metric is better."""


# --------------------------------------------------------------------------------------------------
# Validation helpers
# --------------------------------------------------------------------------------------------------
def _finite_array(name: str, value: object, ndim: int, shape_doc: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.ndim != ndim:
        raise ValueError(f"{name} must have shape {shape_doc}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or infinite values; every entry must be finite")
    return array


def _choice(name: str, value: str, valid: tuple[str, ...]) -> None:
    if value not in valid:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, valid))}, got {value!r}")


# --------------------------------------------------------------------------------------------------
# R² curves and areas
# --------------------------------------------------------------------------------------------------
def r2_curve(X: np.ndarray, n_components: int, variant: Variant = "reference") -> np.ndarray:
    """R² of the rank-k reconstruction of ``X`` for k = 1..n_components, from one SVD.

    Args:
        X: data matrix of shape (n_samples, n_features); rows are samples (rollouts for the
            spatiotemporal matrix, time samples for the spatial one).
        n_components: K, the largest k; 1 <= K <= min(n_samples, n_features).
        variant: ``"reference"``: uncentred SVD and the unsquared Frobenius ratio,
            R²_k = 1 − ‖X − X̂_k‖_F / ‖X‖_F = 1 − sqrt(1 − VAF_k), as the thesis's code computed it;
            ``"vaf"``: column-centred PCA and the squared ratio,
            R²_k = 1 − ‖X − X̂_k‖²_F / ‖X − X̄‖²_F (thesis eq. 1.1.5), i.e. the cumulative explained
            variance ratio; ``"ral"``: column-centred PCA with the unsquared ratio,
            1 − sqrt(1 − VAF_k), as the RA-L 2020 code (synergyDRL's first commit) computed it.

    Returns:
        Array of shape (n_components,), non-decreasing, in [0, 1]. Dimensionless; higher means
        fewer components reconstruct the data (more synergy).

    Raises:
        ValueError: for a non-2-D or non-finite ``X``, an invalid ``n_components`` or ``variant``, or
            an ``X`` with zero total variance (R² is undefined: nothing to reconstruct).
    """
    X = _finite_array("X", X, 2, "(n_samples, n_features)")
    _choice("variant", variant, VARIANTS)
    n_samples, n_features = X.shape
    limit = min(n_samples, n_features)
    if isinstance(n_components, bool) or not isinstance(n_components, int | np.integer):
        raise ValueError(f"n_components must be an integer, got {n_components!r}")
    if not 1 <= n_components <= limit:
        raise ValueError(
            f"n_components must be between 1 and min(n_samples, n_features) = {limit} for X of shape "
            f"{X.shape}, got {n_components}"
        )
    if variant in ("vaf", "ral"):
        X = X - X.mean(axis=0, keepdims=True)
    sigma_sq = np.linalg.svd(X, compute_uv=False) ** 2
    total = sigma_sq.sum()
    if not total > 0.0:
        raise ValueError(
            "X has zero total variance (a constant signal): the R² of its reconstruction is undefined"
        )
    vaf = np.clip(np.cumsum(sigma_sq)[:n_components] / total, 0.0, 1.0)
    if variant == "vaf":
        return vaf
    return 1.0 - np.sqrt(1.0 - vaf)


def _simpson_odd(y: np.ndarray) -> float:
    """Composite Simpson on an odd number (>= 3) of unit-spaced points."""
    return float((y[0:-2:2] + 4.0 * y[1:-1:2] + y[2::2]).sum() / 3.0)


def surface_area(r2: np.ndarray, rule: Rule = "simpson") -> float:
    """Area under an R² curve, ∫ R²(k) dk over k = 1..len(r2) (unit spacing).

    ``"simpson"`` is composite Simpson as ``scipy.integrate.simps`` computed it in SciPy 1.4 (what the
    thesis's code used): for an odd number of points the plain composite rule; for an even number the
    ``even='avg'`` rule, the mean of (Simpson on the first N−1 points + trapezoid on the last interval)
    and (trapezoid on the first interval + Simpson on the last N−1 points); for 2 points the trapezoid.
    ``"trapezoid"`` is the composite trapezoid rule.

    Args:
        r2: R² values of shape (N,), N >= 2, for k = 1..N.
        rule: ``"simpson"`` (default) or ``"trapezoid"``.

    Returns:
        The area, in "components" (dimensionless); at most N − 1. Higher means more synergy.
    """
    y = _finite_array("r2", r2, 1, "(n_components,)")
    _choice("rule", rule, RULES)
    n = y.size
    if n < 2:
        raise ValueError(f"r2 must have at least 2 points to integrate, got shape {y.shape}")
    if rule == "trapezoid" or n == 2:
        return float((y[1:] + y[:-1]).sum() / 2.0)
    if n % 2 == 1:
        return _simpson_odd(y)
    first = _simpson_odd(y[:-1]) + 0.5 * (y[-1] + y[-2])
    last = 0.5 * (y[0] + y[1]) + _simpson_odd(y[1:])
    return 0.5 * (first + last)


# --------------------------------------------------------------------------------------------------
# Windows
# --------------------------------------------------------------------------------------------------
def distance_window(vx: np.ndarray, dt: float, start: int, distance: float) -> tuple[int, int]:
    """The distance-based window of a running task: from ``start`` until ``distance`` metres are covered.

    The length L is the smallest with Σ_{t=start}^{start+L−1} vx(t)·dt >= distance, capped at
    T − start − 1 (as the reference code, which stops at step T − 1).

    Args:
        vx: forward velocity of one rollout (rollout 0 by convention), shape (T,), m/s.
        dt: seconds per env step, > 0.
        start: first step of the window, 0 <= start <= T − 2.
        distance: metres to cover, > 0.

    Returns:
        (start, length), both in env steps.
    """
    vx = _finite_array("vx", vx, 1, "(steps,)")
    n_steps = vx.size
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    if not (np.isfinite(distance) and distance > 0):
        raise ValueError(f"distance must be a positive number of metres, got {distance!r}")
    if not 0 <= start <= n_steps - 2:
        raise ValueError(
            f"start must be between 0 and steps − 2 = {n_steps - 2} for vx of shape {vx.shape}, got {start}"
        )
    cap = n_steps - start - 1
    travelled = np.cumsum(vx[start : start + cap] * dt)
    # a relative tolerance so that e.g. 50 steps of 0.1 m reach 5 m despite rounding in the sum
    reached = np.flatnonzero(travelled >= distance * (1.0 - 1e-9))
    length = int(reached[0]) + 1 if reached.size else cap
    return start, length


def fixed_window(n_steps: int, start: int, length: int) -> tuple[int, int]:
    """A fixed window [start, start + length), validated against a rollout of ``n_steps`` steps.

    Returns:
        (start, length), in env steps.
    """
    if start < 0 or length < 1 or start + length > n_steps:
        raise ValueError(
            f"window [start={start}, start+length={start + length}) must lie inside a rollout of "
            f"{n_steps} steps with length >= 1"
        )
    return start, length


def _windowed(actions: np.ndarray, start: int, length: int, align: Align) -> np.ndarray:
    """Slice the window of every rollout and optionally shift each to start at joint 0's peak."""
    actions = _finite_array("actions", actions, 3, "(rollouts, steps, joints)")
    _choice("align", align, ALIGNS)
    n_rollouts, n_steps, _ = actions.shape
    if n_rollouts < 2:
        raise ValueError(f"actions must hold at least 2 rollouts, got shape {actions.shape}")
    fixed_window(n_steps, start, length)
    window = actions[:, start : start + length, :]
    if align == "peak":
        peaks = np.argmax(window[:, :, 0], axis=1)
        index = (np.arange(length)[None, :] + peaks[:, None]) % length
        window = np.take_along_axis(window, index[:, :, None], axis=1)
    return window


def spatiotemporal_matrix(actions: np.ndarray, start: int, length: int, align: Align = "peak") -> np.ndarray:
    """The spatiotemporal synergy matrix: one row per rollout, joints concatenated joint-major.

    Steps: cut [start, start + length); optionally shift each rollout circularly to start at the
    maximum of joint 0 inside the window; remove each rollout's temporal mean per joint; then row l is
    [a_1(t_1..t_L), a_2(t_1..t_L), ..., a_J(t_1..t_L)].

    Args:
        actions: shape (R, T, J), R >= 2, in signal units.
        start: first step of the window.
        length: L, steps in the window.
        align: ``"peak"`` (the reference code's phase alignment) or ``"none"``.

    Returns:
        Array of shape (R, L·J).
    """
    window = _windowed(actions, start, length, align)
    window = window - window.mean(axis=1, keepdims=True)
    return window.transpose(0, 2, 1).reshape(window.shape[0], -1)


def rollout_spread(actions: np.ndarray, start: int, length: int, align: Align = "peak") -> float:
    """How much the R rollouts differ from each other in the window: 0 when they are identical.

    The mean over (time, joint) of the across-rollout standard deviation of the spatiotemporal matrix
    (each rollout's window, aligned and temporally centred), divided by its root mean square. When a
    deterministic policy drives every rollout onto one limit cycle (measured: Arm2D with SAC after 6k
    env steps, spread ≈ 1e-7), all rows of the matrix are equal, R²₁ = 1 and the surface area is the
    maximum K − 1 whatever the joints do: such a checkpoint says nothing about synergy.

    Args:
        actions: shape (R, T, J), R >= 2.
        start: first step of the window.
        length: steps in the window.
        align: ``"peak"`` or ``"none"``, as for :func:`spatiotemporal_matrix`.

    Returns:
        The relative spread (dimensionless, >= 0), or NaN for a window without any variation.
    """
    X = spatiotemporal_matrix(actions, start, length, align)
    scale = float(np.sqrt(np.mean(X**2)))
    if scale == 0.0:
        return float("nan")
    return float(X.std(axis=0).mean() / scale)


def spatial_matrix(actions: np.ndarray, start: int, length: int, align: Align = "peak") -> np.ndarray:
    """The spatial synergy matrix: every (rollout, time) sample is a row, one column per joint.

    Same window and alignment as :func:`spatiotemporal_matrix`, without the per-rollout temporal
    centring; instead each joint's mean over all rollouts and times is removed.

    Returns:
        Array of shape (R·L, J), rollout-major then time.
    """
    window = _windowed(actions, start, length, align)
    matrix = window.reshape(-1, window.shape[2])
    return matrix - matrix.mean(axis=0, keepdims=True)


@dataclass(frozen=True)
class SynergyCurve:
    """An R² curve and its area.

    Attributes:
        r2: shape (K,), R² for k = 1..K.
        area: surface area under ``r2``.
    """

    r2: np.ndarray
    area: float


@dataclass(frozen=True)
class SpatialSynergy:
    """Spatial synergy of one checkpoint.

    Attributes:
        r2: shape (J,), VAF R² for k = 1..J.
        area: surface area under ``r2`` (0 for J = 1, where there is nothing to integrate).
        loadings: shape (J,), the first principal component's joint loadings (unit norm, sign chosen so
            that the largest-magnitude loading is positive).
    """

    r2: np.ndarray
    area: float
    loadings: np.ndarray


def spatiotemporal_synergy(
    actions: np.ndarray,
    start: int,
    length: int,
    n_components: int | None = None,
    variant: Variant = "reference",
    rule: Rule = "simpson",
    align: Align = "peak",
) -> SynergyCurve:
    """R² curve and surface area of the spatiotemporal synergy of one checkpoint.

    Args:
        actions: shape (R, T, J).
        start: first step of the window.
        length: steps in the window.
        n_components: K (default R − 1, the thesis's 9 for 10 rollouts).
        variant: see :func:`r2_curve`.
        rule: see :func:`surface_area`.
        align: see :func:`spatiotemporal_matrix`.
    """
    X = spatiotemporal_matrix(actions, start, length, align)
    k = X.shape[0] - 1 if n_components is None else n_components
    r2 = r2_curve(X, k, variant)
    return SynergyCurve(r2=r2, area=surface_area(r2, rule) if r2.size >= 2 else 0.0)


def spatial_synergy(
    actions: np.ndarray, start: int, length: int, rule: Rule = "simpson", align: Align = "peak"
) -> SpatialSynergy:
    """VAF curve over k = 1..J, its area and the first component's joint loadings.

    Args:
        actions: shape (R, T, J).
        start: first step of the window.
        length: steps in the window.
        rule: see :func:`surface_area`.
        align: see :func:`spatiotemporal_matrix`.
    """
    X = spatial_matrix(actions, start, length, align)
    n_joints = X.shape[1]
    r2 = r2_curve(X, min(n_joints, X.shape[0]), "vaf")
    _, _, vt = np.linalg.svd(X, full_matrices=False)
    loadings = vt[0]
    loadings = loadings * (1.0 if loadings[np.argmax(np.abs(loadings))] >= 0 else -1.0)
    area = surface_area(r2, rule) if r2.size >= 2 else 0.0
    return SpatialSynergy(r2=r2, area=area, loadings=loadings)


# --------------------------------------------------------------------------------------------------
# Run level
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunAreas:
    """Run-level synergy metrics over a run's checkpoints in training order.

    Attributes:
        fsa: final surface area, SA(last). Higher: more synergy at the end of training.
        dsa: SA(last) − SA(first), signed; ``None`` with fewer than 2 checkpoints (not applicable).
        sea: synergy exploration area (the thesis's ASA), max SA − min SA, >= 0; ``None`` with fewer
            than 2 checkpoints.
    """

    fsa: float
    dsa: float | None
    sea: float | None


def run_areas(areas: np.ndarray) -> RunAreas:
    """FSA, DSA and SEA of one run.

    Args:
        areas: per-checkpoint surface areas in training order (first checkpoint first), shape (C,),
            C >= 1.
    """
    areas = _finite_array("areas", areas, 1, "(checkpoints,)")
    if areas.size < 1:
        raise ValueError("areas must hold at least one checkpoint's surface area, got shape (0,)")
    if areas.size == 1:
        return RunAreas(fsa=float(areas[-1]), dsa=None, sea=None)
    return RunAreas(
        fsa=float(areas[-1]),
        dsa=float(areas[-1] - areas[0]),
        sea=float(areas.max() - areas.min()),
    )
