"""Each algorithm's checkpoint :class:`~synbench.execution.cell.Schedule` on its training, checked once.

:func:`synbench.execution.cells.expand_cells` asks :class:`Schedules` for the schedule of every (algorithm,
training table, hyperparameters) it expands; the first time, the budget is checked (``steps = 0`` only for an
algorithm that trains nothing) and so is the algorithm's own ``schedule_problem`` (e.g. PPO's whole
iterations), each refusal at the key path the user must edit: the suite's ``training`` (or the applied
profile's), an entry's own ``training``, or a hyperparameter sweep's value.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from synbench.config.suite import AgentConfiguration, Suite, Training
from synbench.errors import SuiteError
from synbench.execution.cell import Schedule

if TYPE_CHECKING:  # pragma: no cover
    from synbench.plugins import Plugins


def suite_training_location(suite: Suite, key: str | None = None) -> str:
    """Where the suite's ``[training]`` (its ``key``, if given) is set in the suite file.

    The applied profile's table if that sets it (``profiles.quick.training.steps``), else the suite's own
    (``training.steps``, or ``training.steps (with profile 'quick')`` under a profile that does not).
    """
    path = "training" + (f".{key}" if key else "")
    name = suite.profile
    if name is None or name not in suite.profiles:
        return path
    given = suite.profiles[name].training
    if (key in given) if key else bool(given):
        return f"profiles.{name}.{path}"
    return f"{path} (with profile '{name}')"


@dataclass(frozen=True)
class TrainingPlace:
    """Where a configuration's training and its own hyperparameters are in the suite file.

    ``training``: the training table's path (``training``, ``agents[2].training``); ``steps``: its budget's
    path; ``swept``: a hyperparameter sweep's value (``agents[0].sweep.values[1] (ppo.num_steps_per_env =
    64)``), ``None`` for a configuration without one.
    """

    training: str
    steps: str
    swept: str | None = None

    @classmethod
    def of(cls, suite: Suite, config: AgentConfiguration) -> TrainingPlace:
        """The place of ``config``'s training: its entry's own table, else the suite's (or its profile's)."""
        swept = config.sweep_value_location()
        if config.training is None:
            return cls(suite_training_location(suite), suite_training_location(suite, "steps"), swept)
        return cls(f"agents[{config.entry}].training", f"agents[{config.entry}].training.steps", swept)


class Schedules:
    """Each algorithm's :class:`Schedule` per training table and hyperparameters, checked once."""

    def __init__(self, suite: Suite, plugins: Plugins, hyperparameters: Mapping[str, dict[str, Any]]) -> None:
        self.suite, self.plugins, self.hyperparameters = suite, plugins, hyperparameters
        self.known: dict[tuple[str, Training, str], Schedule] = {}

    def get(
        self, name: str, training: Training, place: TrainingPlace, own: dict[str, Any] | None = None
    ) -> Schedule:
        """``name``'s schedule on ``training`` with ``own`` hyperparameters (``None``: the suite's).

        Raises:
            SuiteError: a training algorithm without steps, or a schedule it cannot checkpoint on.
        """
        hyper = own or self.hyperparameters[name]
        key = (name, training, json.dumps(hyper, sort_keys=True, default=str))
        if key not in self.known:
            algorithm = self.plugins.algorithms.get(name)
            if algorithm.needs_training and training.steps == 0:
                self._refuse_no_training(name, training, place)
            check_schedule(algorithm, self.suite, name, hyper, training, place)
            self.known[key] = Schedule.for_algorithm(algorithm, training)
        return self.known[key]

    def _refuse_no_training(self, name: str, training: Training, place: TrainingPlace) -> None:
        source = self.suite.source
        if training is self.suite.training and "training" not in self.suite.model_fields_set:
            raise SuiteError(
                f"{source}: the suite has no [training] table, but algorithm '{name}' trains; add "
                "[training] with steps = <env steps> (a suite of controllers alone, needs_training = false, "
                "may leave it out; an entry may give its own training = { steps = … })"
            )
        raise SuiteError(
            f"{source}: {place.steps}: 0 (no training), but algorithm '{name}' trains (only an algorithm "
            "with needs_training = false, a controller, runs without training); give steps > 0, or run "
            "the controllers alone (--algo)"
        )


def check_schedule(
    algorithm: Any,
    suite: Suite,
    algo_name: str,
    hyper: dict[str, Any],
    training: Training,
    place: TrainingPlace,
) -> None:
    """Ask an algorithm that has constraints on the schedule (e.g. PPO iterations) whether it fits.

    Raises:
        SuiteError: at the training table's path, with the sweep value that made it not fit, if any.
    """
    problem = getattr(algorithm, "schedule_problem", None)
    if problem is None or not algorithm.needs_training:
        return
    reason = problem(training.schedule(), hyper)
    if reason:
        where = (
            place.training if place.swept is None else f"{place.swept} on the schedule of {place.training}"
        )
        raise SuiteError(
            f"{suite.source}: {where}: algorithm '{algo_name}' cannot checkpoint on this schedule: {reason}"
        )
