"""What one evaluated checkpoint adds to the store, as the cell that evaluated it describes it."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass


def finite_or_none(value: float | None) -> float | None:
    """``value`` as a float, or ``None`` where it is missing, NaN or infinite (how the store keeps it)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


@dataclass(frozen=True)
class CheckpointRecord:
    """What one evaluated checkpoint adds to the store.

    Attributes:
        step: env steps of training at this checkpoint.
        window: (start, length) of the synergy window, in steps, or ``None`` if not computed.
        flagged: whether the checkpoint is flagged (near-static); ``flag_reason`` says why.
        metrics: metric name → value (``None`` where not applicable).
        curves: curve kind (``"spatiotemporal_r2"``, ``"spatial_r2"``, ``"spatial_loadings"``) → values.
        rollout_file, model_file: paths relative to the store root (``None`` if not written).
        eval_seconds: wall time of the checkpoint's evaluation (s).
        train_seconds: wall time of the training since the previous checkpoint (s; from the start of
            training for the first), evaluation excluded; ``None`` where the cell did not train (model
            files of ``synbench evaluate``) or the store predates schema version 3.
    """

    step: int
    window: tuple[int, int] | None
    flagged: bool
    flag_reason: str | None
    metrics: Mapping[str, float | None]
    curves: Mapping[str, list[float]]
    rollout_file: str | None
    model_file: str | None
    eval_seconds: float
    train_seconds: float | None = None

    def as_stored(self) -> CheckpointRecord:
        """The record as the store gives it back: metrics finite or ``None``, curves lists of floats."""
        return CheckpointRecord(
            step=int(self.step),
            window=None if self.window is None else (int(self.window[0]), int(self.window[1])),
            flagged=bool(self.flagged),
            flag_reason=self.flag_reason,
            metrics={name: finite_or_none(value) for name, value in sorted(self.metrics.items())},
            curves={kind: [float(v) for v in values] for kind, values in self.curves.items()},
            rollout_file=self.rollout_file,
            model_file=self.model_file,
            eval_seconds=float(self.eval_seconds),
            train_seconds=finite_or_none(self.train_seconds),
        )
