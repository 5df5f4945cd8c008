"""The ``action_jerk`` metric: how abruptly the applied control changes from step to step."""

from __future__ import annotations

import numpy as np

from synbench import CheckpointContext, RunLevel


class ActionJerk:
    """Mean over rollouts of mean_t ‖ctrl_{t+1} − ctrl_t‖² (ctrl units² per step²); lower is smoother.

    Its run-level value (a leaderboard column, with statistics like every first-party metric) is the
    mean over the last 3 checkpoints, which smooths the end of training; a run with fewer checkpoints
    averages what it has.
    """

    name = "action_jerk"
    label = "action jerk"
    direction = "lower"
    unit = "ctrl²"
    description = "mean squared step-to-step change of the applied control"
    run_level = (
        RunLevel("action_jerk", "mean_last:3", description="action jerk, mean of the last 3 checkpoints"),
    )

    def measure(self, context: CheckpointContext) -> float | None:
        """``batch.ctrl`` has shape (R, T, J); returns a float, or ``None`` for rollouts of one step."""
        batch = context.batch
        if batch.n_steps < 2:
            return None
        change = np.diff(batch.ctrl, axis=1)
        return float(np.mean(np.sum(change**2, axis=2)))
