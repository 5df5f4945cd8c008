"""What a plan will cost before it starts: core-hours and wall time on this machine.

The model (docs/scaling.md, "Core-hours of the standard suites"): a cell's seconds are

    training   = its env steps / the measured env steps per second of (algorithm, agent)
    evaluation = checkpoints × rollouts × rollout steps × the agent's measured seconds per rollout step

from the rates in ``throughput.json`` beside this module (written by ``benchmarks/bench_throughput.py``,
one thread per cell, on the machine it names), divided by this machine's speed relative to that one
(:func:`machine_speed`: a short timed workload, or ``SYNBENCH_MACHINE_SPEED``). One cell holds one core;
the wall time is the longest of (the cells packed onto the workers, longest first) and (all core-seconds
over the cores). A cell whose (algorithm, agent) was never measured (a third-party plugin, the
``gymnasium`` agent) is counted as not predicted, never as free. A cell's start-up (a spawned worker's
imports, a few seconds) is left out, so tiny plans are a floor.
"""

from __future__ import annotations

import heapq
import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from synbench.errors import SynbenchError
from synbench.execution.cell import Cell

RATES_FILE = Path(__file__).with_name("throughput.json")
"""The measured rates (``benchmarks/bench_throughput.py --output`` writes here)."""

CONFIRM_ABOVE_HOURS = 2.0
"""``synbench run`` asks for ``--yes`` before a plan predicted to take longer than this (wall hours)."""

SPEED_VARIABLE = "SYNBENCH_MACHINE_SPEED"
"""Set to a number to skip the timed workload: how many times faster than the rates' machine this one runs
one cell (1 = the same)."""

CALIBRATION_SIZE = 256
"""The timed workload: ``float32`` products of two 256 × 256 matrices on one thread — the shape of the
off-policy algorithms' gradient steps (batch 256, 256-unit layers), which bound their training."""


@dataclass(frozen=True)
class Cost:
    """A plan's predicted cost.

    Attributes:
        train_seconds: training core-seconds of the predicted cells, on this machine.
        eval_seconds: checkpoint-evaluation core-seconds of the predicted cells, on this machine.
        wall_seconds: predicted wall time of the predicted cells on ``workers`` workers.
        workers: the workers the wall time assumes.
        speed: this machine's speed relative to the rates' machine (2 = twice as fast).
        cells: cells predicted.
        unpredicted: ``"algorithm on agent"`` of each (algorithm, agent) never measured, with its cell count.
    """

    train_seconds: float
    eval_seconds: float
    wall_seconds: float
    workers: int
    speed: float
    cells: int
    unpredicted: dict[str, int] = field(default_factory=dict)

    @property
    def core_hours(self) -> float:
        """Training and evaluation core-hours of the predicted cells."""
        return (self.train_seconds + self.eval_seconds) / 3600

    @property
    def wall_hours(self) -> float:
        """:attr:`wall_seconds` in hours."""
        return self.wall_seconds / 3600

    def text(self) -> str:
        """``cost: predicted 6.2 core-hours, about 3 h 10 min wall on 2 workers (…)``; one line."""
        if not self.cells:
            head = "cost: not predicted"
        else:
            head = (
                f"cost: predicted {format_hours(self.core_hours)} core-hours, about "
                f"{format_duration(self.wall_seconds)} wall on {self.workers} worker"
                f"{'s' if self.workers != 1 else ''} (this machine {self.speed:.2f}× the rates' machine; "
                "docs/scaling.md)"
            )
        if self.unpredicted:
            missing = ", ".join(f"{name} ({count} cells)" for name, count in self.unpredicted.items())
            head += f"; not predicted, never measured: {missing}"
        return head


def format_hours(hours: float) -> str:
    """``"6.2"``, ``"0.35"``, ``"< 0.01"``."""
    return f"{hours:,.1f}" if hours >= 1 else f"{hours:.2f}" if hours >= 0.01 else "< 0.01"


def format_duration(seconds: float) -> str:
    """``"45 s"``, ``"12 min"``, ``"3 h 10 min"``, ``"9 days"``."""
    if seconds < 60:
        return f"{max(seconds, 1):.0f} s"
    minutes = round(seconds / 60)
    if minutes < 60:
        return f"{minutes} min"
    hours, minutes = divmod(minutes, 60)
    if hours < 48:
        return f"{hours} h {minutes} min" if minutes else f"{hours} h"
    return f"{seconds / 86400:,.0f} days"


@lru_cache(maxsize=1)
def measured_rates(path: Path = RATES_FILE) -> dict[str, Any]:
    """``throughput.json``: ``{"throughput": {algorithm: {agent: {...}}}, "calibration": {...}, ...}``."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise SynbenchError(f"{path}: the measured rates cannot be read ({exc}); reinstall synbench") from exc


def calibration_seconds(repeats: int = 5, products: int = 40) -> float:
    """Seconds of one 256 × 256 ``float32`` matrix product on one BLAS thread (best of ``repeats``)."""
    from threadpoolctl import threadpool_limits

    rng = np.random.default_rng(0)
    a = rng.standard_normal((CALIBRATION_SIZE, CALIBRATION_SIZE), dtype=np.float32)
    b = rng.standard_normal((CALIBRATION_SIZE, CALIBRATION_SIZE), dtype=np.float32)
    best = float("inf")
    with threadpool_limits(limits=1):
        for _ in range(repeats):
            started = time.perf_counter()
            for _ in range(products):
                a @ b
            best = min(best, (time.perf_counter() - started) / products)
    return best


def machine_speed(rates: dict[str, Any] | None = None) -> float:
    """How many times faster than the rates' machine this machine runs one cell.

    ``SYNBENCH_MACHINE_SPEED`` when set (an empty value counts as unset); else the reference workload's
    seconds recorded in the rates over this machine's (:func:`calibration_seconds`, about 0.1 s). The
    best of five short repeats reads the cores' speed, not their load: on a machine busy with other work
    the cells run slower than predicted (measured here: 1.01× with both cores busy with a robustness
    grid, 0.94–1.0× idle).

    Raises:
        SynbenchError: ``SYNBENCH_MACHINE_SPEED`` is not a positive number.
    """
    given = os.environ.get(SPEED_VARIABLE, "").strip()
    if given:  # an empty value is unset
        try:
            speed = float(given)
        except ValueError:
            speed = -1.0
        if not speed > 0 or speed == float("inf"):
            raise SynbenchError(
                f"{SPEED_VARIABLE}={given!r}: must be a positive number (1 = as fast as the machine "
                "the rates were measured on); unset it to measure this machine"
            )
        return speed
    reference = (rates or measured_rates()).get("calibration", {}).get("seconds_per_product")
    if not reference:
        return 1.0
    return reference / calibration_seconds()


def cell_seconds(cell: Cell, rates: dict[str, Any]) -> tuple[float, float] | None:
    """(training, evaluation) core-seconds of ``cell`` on the rates' machine; ``None``: not measured.

    Evaluation uses the SAC policy's measured seconds per rollout step of the agent (the policy's share
    of a rollout step is small beside the physics and the analysis).
    """
    measured = rates.get("throughput", {})
    train = 0.0
    if cell.schedule.total_steps:
        steps_per_s = measured.get(cell.algorithm, {}).get(cell.agent, {}).get("steps_per_s")
        if not steps_per_s:
            return None
        train = cell.schedule.total_steps / steps_per_s
    evaluation = (measured.get("sac", {}).get(cell.agent, {}).get("evaluation") or {}).get(
        "eval_s_per_rollout_step"
    )
    if evaluation is None:
        return None
    rollout_steps = len(cell.schedule.checkpoints) * cell.settings.rollouts * cell.settings.steps
    return train, rollout_steps * evaluation


def wall_seconds(durations: Sequence[float], workers: int, cores: int) -> float:
    """Wall time of jobs of ``durations`` (seconds, one core each) on ``workers`` processes and ``cores``.

    The longest-first packing onto the workers, and never less than all the work over the cores (more
    workers than cores share them).
    """
    if not durations:
        return 0.0
    slots = [0.0] * max(1, workers)
    for duration in sorted(durations, reverse=True):
        heapq.heapreplace(slots, slots[0] + duration)
    return max(max(slots), sum(durations) / max(1, min(workers, cores)))


def predict_cost(
    cells: Sequence[Cell],
    workers: int,
    cores: int,
    *,
    speed: float | None = None,
    rates: dict[str, Any] | None = None,
) -> Cost:
    """The predicted cost of running ``cells`` on ``workers`` workers and ``cores`` cores.

    ``speed`` defaults to :func:`machine_speed` (measured once per call); ``rates`` to
    :func:`measured_rates`.
    """
    rates = rates if rates is not None else measured_rates()
    speed = speed if speed is not None else machine_speed(rates)
    train = evaluation = 0.0
    durations: list[float] = []
    unpredicted: dict[str, int] = {}
    for cell in cells:
        seconds = cell_seconds(cell, rates)
        if seconds is None:
            name = f"{cell.algorithm} on {cell.agent}"
            unpredicted[name] = unpredicted.get(name, 0) + 1
            continue
        train += seconds[0] / speed
        evaluation += seconds[1] / speed
        durations.append((seconds[0] + seconds[1]) / speed)
    return Cost(
        train_seconds=train,
        eval_seconds=evaluation,
        wall_seconds=wall_seconds(durations, workers, cores),
        workers=workers,
        speed=speed,
        cells=len(durations),
        unpredicted=unpredicted,
    )
