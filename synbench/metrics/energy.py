"""Energy, performance and coordination metrics: pure functions on rollout arrays.

Definitions follow docs/metrics.md §4 and the thesis (eqs. 2.2.2-2.2.4, 4.2.3, §2.3.1.3). Shapes use
R rollouts, T env steps and J actuated joints (see :mod:`synbench.rollout` for the arrays they come from).
Per-rollout metrics return a float64 array of shape ``(R,)``; a checkpoint's value is their mean.

Every metric states whether higher or lower is better, and :data:`DIRECTIONS` records the same for code
that ranks results. ``gait_phase`` is descriptive (+1 gallop, -1 trot) and ``final_score`` is a score or a
cost as the task says, so neither has a better direction of its own or is in :data:`DIRECTIONS`.

Invalid input (wrong number of dimensions, mismatched shapes, NaN or inf, non-positive ``dt``) raises
:class:`ValueError` naming the argument and the expected shape. This module imports only numpy and the
standard library, so that it stays a pure, dependency-free metric layer.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "DIRECTIONS",
    "distance",
    "ee_index",
    "energy_index",
    "energy_ref",
    "energy_ref_squat",
    "episode_return",
    "final_score",
    "gait_phase",
    "joint_correlation",
    "mechanical_work",
    "performance_energy",
    "rms_error",
    "success",
    "work_from_steps",
]

DIRECTIONS: dict[str, str] = {
    "energy": "lower",  # the suite-level name of the mechanical work (mechanical_work / work_from_steps)
    "mechanical_work": "lower",
    "energy_ref": "lower",
    "energy_ref_squat": "lower",
    "energy_index": "lower",
    "distance": "higher",
    "episode_return": "higher",
    "success": "higher",
    "rms_error": "lower",
    "performance_energy": "higher",
    "ee_index": "higher",
    "joint_correlation": "higher",
}
"""Metric name → ``"higher"`` or ``"lower"``: which way is better."""


# --------------------------------------------------------------------------------------------- helpers


def _array(x: Any, name: str, layout: str, ndim: int | None) -> np.ndarray:
    """Convert ``x`` to a finite float64 array with ``ndim`` dimensions, or raise ValueError.

    ``layout`` is the human-readable expected shape, e.g. ``"(rollouts, steps, joints)"``.
    """
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape {layout}, got {type(x).__name__}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must have shape {layout}, got {arr.shape}")
    if ndim is not None and 0 in arr.shape:
        raise ValueError(f"{name} must have shape {layout} with no empty axis, got {arr.shape}")
    bad = int(np.count_nonzero(~np.isfinite(arr)))
    if bad:
        raise ValueError(f"{name} must be finite (shape {layout}), but has {bad} NaN/inf value(s)")
    return arr


def _same_shape(a: np.ndarray, b: np.ndarray, name_a: str, name_b: str, layout: str) -> None:
    if a.shape != b.shape:
        raise ValueError(
            f"{name_a} and {name_b} must have the same shape {layout}, got {a.shape} and {b.shape}"
        )


def _dt(dt: Any) -> float:
    try:
        value = float(dt)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"dt must be a positive finite number of seconds (a scalar), got {dt!r}") from exc
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"dt must be a positive finite number of seconds (a scalar), got {dt!r}")
    return value


def _result(arr: np.ndarray) -> float | np.ndarray:
    """Return a Python float for a 0-d result, the array otherwise."""
    return float(arr) if arr.ndim == 0 else arr


# ---------------------------------------------------------------------------------------------- energy


def mechanical_work(force: Any, velocity: Any, dt: float) -> np.ndarray:
    """Mechanical work per rollout, Σ_t Σ_j |force · velocity| · dt (thesis eq. 2.2.4). Lower is better.

    Use this on per-sample actuator force and velocity; where the env already integrated the work over
    its physics substeps, use :func:`work_from_steps` instead.

    Args:
        force: actuator force, shape (rollouts, steps, joints), in N·m (hinge) or N (slide).
        velocity: actuator velocity, same shape as ``force``, in rad/s (hinge) or m/s (slide).
        dt: seconds per sample (a positive scalar).

    Returns:
        Work in joules, shape (rollouts,).

    Raises:
        ValueError: if an array is not 3-D, the shapes differ, a value is NaN/inf, or ``dt <= 0``.
    """
    layout = "(rollouts, steps, joints)"
    f = _array(force, "force", layout, 3)
    v = _array(velocity, "velocity", layout, 3)
    _same_shape(f, v, "force", "velocity", layout)
    step = _dt(dt)
    return np.abs(f * v).sum(axis=(1, 2)) * step


def work_from_steps(work_per_step: Any) -> np.ndarray:
    """Sum per-step mechanical work to work per rollout. Lower is better.

    Args:
        work_per_step: shape (rollouts, steps), in joules: each step's Σ_j |τ_j · q̇_j| · dt_physics,
            already integrated over the physics substeps by the env (so it is never negative).

    Returns:
        Work in joules, shape (rollouts,).

    Raises:
        ValueError: if the array is not 2-D, has NaN/inf, or has a negative value.
    """
    layout = "(rollouts, steps)"
    w = _array(work_per_step, "work_per_step", layout, 2)
    if np.any(w < 0):
        raise ValueError(
            f"work_per_step (shape {layout}) must be non-negative: it is Σ|τ·q̇|·dt, "
            f"but its minimum is {float(w.min())!r}"
        )
    return w.sum(axis=1)


def _check_qpos(qpos: np.ndarray, actions_shape: tuple[int, ...] | None) -> None:
    if actions_shape is not None:
        r, t, j = actions_shape
        if qpos.shape != (r, t + 1, j):
            raise ValueError(
                f"qpos must have shape (rollouts, steps + 1, joints) = {(r, t + 1, j)} for actions of shape "
                f"{actions_shape}, got {qpos.shape}"
            )
    elif qpos.shape[1] < 2:
        raise ValueError(
            f"qpos must have shape (rollouts, steps + 1, joints) with at least 2 samples on axis 1, "
            f"got {qpos.shape}"
        )


def energy_ref(actions: Any, qpos: Any) -> np.ndarray:
    """The reference code's energy proxy Σ_t Σ_j |a_j| · |Δq_j| per rollout. Lower is better.

    Δq_t = qpos[:, t + 1] − qpos[:, t]: the joint-angle change over the env step in which action t was
    applied (original code, ``info['energy']``).

    Args:
        actions: applied control, shape (rollouts, steps, joints), in actuator units (ctrl in [-1, 1],
            after gait mirroring).
        qpos: actuated joint angles, shape (rollouts, steps + 1, joints), in rad; index 0 is the state
            before the first action.

    Returns:
        Energy proxy in ctrl·rad, shape (rollouts,).

    Raises:
        ValueError: on wrong ndim, a ``qpos`` shape that is not ``(R, T + 1, J)`` for actions ``(R, T, J)``,
            or NaN/inf.
    """
    a = _array(actions, "actions", "(rollouts, steps, joints)", 3)
    q = _array(qpos, "qpos", "(rollouts, steps + 1, joints)", 3)
    _check_qpos(q, a.shape)
    return (np.abs(a) * np.abs(np.diff(q, axis=1))).sum(axis=(1, 2))


def energy_ref_squat(qpos: Any) -> np.ndarray:
    """The reference code's squat-task energy proxy Σ_t Σ_j (Δq_j)² per rollout. Lower is better.

    Args:
        qpos: actuated joint angles, shape (rollouts, steps + 1, joints), in rad (at least 2 samples on
            axis 1); index 0 is the state before the first action.

    Returns:
        Energy proxy in rad², shape (rollouts,).

    Raises:
        ValueError: on wrong ndim, fewer than 2 samples on axis 1, or NaN/inf.
    """
    q = _array(qpos, "qpos", "(rollouts, steps + 1, joints)", 3)
    _check_qpos(q, None)
    return (np.diff(q, axis=1) ** 2).sum(axis=(1, 2))


def energy_index(actions: Any) -> np.ndarray:
    """Energy index Σ_t Σ_j a_j² per rollout (thesis eq. 4.2.3). Lower is better.

    Args:
        actions: applied control, shape (rollouts, steps, joints), in actuator units (ctrl in [-1, 1]).

    Returns:
        Energy index in ctrl², shape (rollouts,).

    Raises:
        ValueError: if ``actions`` is not 3-D or has NaN/inf.
    """
    a = _array(actions, "actions", "(rollouts, steps, joints)", 3)
    return (a**2).sum(axis=(1, 2))


# ----------------------------------------------------------------------------------------- performance


def distance(vx: Any, dt: float) -> np.ndarray:
    """Distance run per rollout, Σ_t v_x · dt (thesis eq. 2.2.2). Higher is better.

    Args:
        vx: forward velocity, shape (rollouts, steps), in m/s.
        dt: seconds per env step (a positive scalar).

    Returns:
        Distance in m, shape (rollouts,) (negative when the robot moved backwards).

    Raises:
        ValueError: if ``vx`` is not 2-D or has NaN/inf, or ``dt <= 0``.
    """
    v = _array(vx, "vx", "(rollouts, steps)", 2)
    return v.sum(axis=1) * _dt(dt)


def episode_return(reward: Any) -> np.ndarray:
    """Undiscounted return per rollout, Σ_t r_t. Higher is better.

    Args:
        reward: the env's reward, shape (rollouts, steps), in the env's reward units.

    Returns:
        The return, shape (rollouts,).

    Raises:
        ValueError: if ``reward`` is not 2-D or has NaN/inf.
    """
    return _array(reward, "reward", "(rollouts, steps)", 2).sum(axis=1)


def final_score(task_score: Any) -> np.ndarray:
    """The task's score after each rollout's last step, ``task_score[:, -1]``.

    Args:
        task_score: the ``task_score`` signal, shape (rollouts, steps): the performance measure of the
            rollout so far after each step, in the task's own units.

    Returns:
        Shape (rollouts,).

    Raises:
        ValueError: if ``task_score`` is not 2-D, has no step, or has NaN/inf.
    """
    values = _array(task_score, "task_score", "(rollouts, steps)", 2)
    if values.shape[1] == 0:
        raise ValueError("task_score must have at least one step, got shape " + str(values.shape))
    return values[:, -1].copy()


def success(task_score: Any) -> np.ndarray:
    """Whether each rollout ends in success: 1.0 where its flag after the last step is 1, else 0.0.

    Args:
        task_score: success flags per step, shape (rollouts, steps), each 1 (achieved) or 0.

    Returns:
        Shape (rollouts,), 1.0 or 0.0 (a flag ≥ 0.5 counts as 1); the mean over rollouts is the success
        rate. Higher is better.

    Raises:
        ValueError: as :func:`final_score`.
    """
    return (final_score(task_score) >= 0.5).astype(np.float64)


def rms_error(error_vectors: Any) -> np.ndarray:
    """Root-mean-square tracking error per rollout, sqrt(mean_t ‖e_t‖²). Lower is better.

    Args:
        error_vectors: target minus tracked point, shape (rollouts, steps, dims), in m.

    Returns:
        RMS of the Euclidean error norm over steps, in m, shape (rollouts,).

    Raises:
        ValueError: if ``error_vectors`` is not 3-D or has NaN/inf.
    """
    e = _array(error_vectors, "error_vectors", "(rollouts, steps, dims)", 3)
    return np.sqrt((e**2).sum(axis=2).mean(axis=1))


def performance_energy(performance: Any, energy: Any) -> float | np.ndarray:
    """Performance per unit energy, performance / energy, elementwise. Higher is better.

    Args:
        performance: scalar or array (e.g. per-rollout distance in m, shape (rollouts,)).
        energy: scalar or array broadcastable with ``performance``, strictly positive (J, or the units of
            ``energy_ref`` / ``energy_index`` where a suite says so).

    Returns:
        A float when both inputs are scalars, else an array of the broadcast shape.

    Raises:
        ValueError: on NaN/inf, shapes that do not broadcast, or ``energy <= 0``.
    """
    p = _array(performance, "performance", "() or (n,) broadcastable with energy", None)
    e = _array(energy, "energy", "() or (n,) broadcastable with performance", None)
    try:
        p, e = np.broadcast_arrays(p, e)
    except ValueError as exc:
        raise ValueError(
            f"performance and energy must have broadcastable shapes, got {p.shape} and {e.shape}"
        ) from exc
    if np.any(e <= 0):
        raise ValueError(
            f"energy must be > 0 everywhere (shape {e.shape}), but its minimum is {float(e.min())!r}"
        )
    return _result(p / e)


def ee_index(rms: Any, energy: Any) -> float | np.ndarray:
    """E-E index (1 / RMS error) / energy (thesis §2.3.1.3), elementwise. Higher is better.

    The thesis's Table 2.1 gives ``ee_index(0.0406, 10.89) ≈ 2.26``.

    Args:
        rms: RMS tracking error, scalar or array, in m, strictly positive.
        energy: energy, scalar or array broadcastable with ``rms``, in J, strictly positive.

    Returns:
        The index in 1/(m·J): a float when both inputs are scalars, else an array of the broadcast shape.

    Raises:
        ValueError: on NaN/inf, shapes that do not broadcast, or a value <= 0.
    """
    r = _array(rms, "rms", "() or (n,) broadcastable with energy", None)
    e = _array(energy, "energy", "() or (n,) broadcastable with rms", None)
    try:
        r, e = np.broadcast_arrays(r, e)
    except ValueError as exc:
        raise ValueError(
            f"rms and energy must have broadcastable shapes, got {r.shape} and {e.shape}"
        ) from exc
    for name, arr in (("rms", r), ("energy", e)):
        if np.any(arr <= 0):
            raise ValueError(
                f"{name} must be > 0 everywhere (shape {arr.shape}), but its minimum is {float(arr.min())!r}"
            )
    return _result(1.0 / (r * e))


# ---------------------------------------------------------------------------------------- coordination


def _pearson(x: Any, y: Any, name_x: str, name_y: str) -> float | np.ndarray:
    """Pearson r along the last axis of two same-shape (steps,) or (rollouts, steps) arrays."""
    layout = "(steps,) or (rollouts, steps)"
    a = _array(x, name_x, layout, None)
    b = _array(y, name_y, layout, None)
    for name, arr in ((name_x, a), (name_y, b)):
        if arr.ndim not in (1, 2):
            raise ValueError(f"{name} must have shape {layout}, got {arr.shape}")
    _same_shape(a, b, name_x, name_y, layout)
    if a.shape[-1] < 2:
        raise ValueError(f"{name_x} and {name_y} need at least 2 steps (shape {layout}), got {a.shape}")
    if 0 in a.shape:
        raise ValueError(f"{name_x} and {name_y} must have shape {layout} with no empty axis, got {a.shape}")
    a2 = np.atleast_2d(a)
    b2 = np.atleast_2d(b)
    for name, arr in ((name_x, a2), (name_y, b2)):
        constant = np.all(arr == arr[:, :1], axis=1)
        if np.any(constant):
            where = "" if a.ndim == 1 else f" (rollout(s) {np.flatnonzero(constant).tolist()})"
            raise ValueError(
                f"{name} is constant{where}: the correlation is undefined for a constant signal "
                f"(zero variance); expected a varying signal of shape {layout}"
            )
    ac = a2 - a2.mean(axis=1, keepdims=True)
    bc = b2 - b2.mean(axis=1, keepdims=True)
    r = (ac * bc).sum(axis=1) / np.sqrt((ac**2).sum(axis=1) * (bc**2).sum(axis=1))
    r = np.clip(r, -1.0, 1.0)
    return float(r[0]) if a.ndim == 1 else r


def joint_correlation(q1: Any, q2: Any) -> float | np.ndarray:
    """Pearson correlation of two joint-angle series (e.g. shoulder and elbow flexion). Higher is better.

    A higher r means more tightly coupled joints, the thesis's sign of synergy (§2.3, Figs. 2.20-2.21).

    Args:
        q1: first joint angle, shape (steps,) or (rollouts, steps), in rad (steps >= 2).
        q2: second joint angle, same shape as ``q1``, in rad.

    Returns:
        r in [-1, 1] (dimensionless): a float for (steps,) input, shape (rollouts,) for
        (rollouts, steps) input, one r per rollout.

    Raises:
        ValueError: on wrong ndim, mismatched shapes, fewer than 2 steps, NaN/inf, or a constant series
            (for which the correlation is undefined).
    """
    return _pearson(q1, q2, "q1", "q2")


def gait_phase(left: Any, right: Any) -> float | np.ndarray:
    """Gait phase: Pearson correlation of the left and right thigh signals. Descriptive, no better direction.

    +1 means the two sides move together (gallop), −1 in antiphase (trot).

    Args:
        left: left thigh signal (joint angle in rad, or ctrl), shape (steps,) or (rollouts, steps).
        right: right thigh signal, same shape and units as ``left``.

    Returns:
        r in [-1, 1]: a float for (steps,) input, shape (rollouts,) for (rollouts, steps) input.

    Raises:
        ValueError: on wrong ndim, mismatched shapes, fewer than 2 steps, NaN/inf, or a constant signal.
    """
    return _pearson(left, right, "left", "right")
