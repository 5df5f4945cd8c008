"""A suite's agent configurations: each ``[[agents]]`` entry, or each value of its sweep.

:func:`synbench.execution.cells.expand_cells` expands every configuration into cells (× algorithm × seed); a
hyperparameter sweep's configurations carry their own hyperparameters and run their algorithm only.
Re-exported by :mod:`synbench.config.suite`; import them from there.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from synbench.config.suite_model import Evaluation, Suite, Training


@dataclass(frozen=True)
class AgentConfiguration:
    """One agent configuration of a suite: an ``[[agents]]`` entry, or one value of its sweep."""

    name: str
    label: str | None
    params: dict[str, Any]
    sweep: tuple[str, Any] | None = None
    training: Training | None = None
    """The entry's training (its own ``training`` table over the suite's); ``None``: the suite's."""
    entry: int = 0
    """Index of the ``[[agents]]`` entry."""
    evaluation: Evaluation | None = None
    """The entry's evaluation (its own variability over the suite's); ``None``: the suite's."""
    hyperparameters: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    """Algorithm → the hyperparameters this configuration gives it (a hyperparameter sweep's value)."""
    algorithm: str | None = None
    """The only algorithm this configuration runs (a hyperparameter sweep's); ``None``: every one chosen."""
    value_index: int | None = None
    """The index of the sweep value in ``sweep.values`` (for error locations); ``None`` outside a sweep."""

    def sweep_value_location(self) -> str | None:
        """Where a hyperparameter sweep's value is: ``agents[0].sweep.values[1] (sac.ent_coef = 0.1)``.

        ``None`` for a configuration that is no hyperparameter sweep's.
        """
        if self.algorithm is None or self.sweep is None:
            return None
        return f"agents[{self.entry}].sweep.values[{self.value_index}] ({self.sweep[0]} = {self.sweep[1]!r})"


def agent_configurations(suite: Suite) -> list[AgentConfiguration]:
    """Every agent entry and sweep value, in suite order, each with its own training and evaluation."""
    configs: list[AgentConfiguration] = []
    for index, entry in enumerate(suite.agents):
        training = suite.training_for(index) if entry.training is not None else None
        evaluation = suite.evaluation_for(index) if entry.evaluation is not None else None
        if entry.sweep is None:
            configs.append(
                AgentConfiguration(
                    entry.name, entry.label, dict(entry.params), None, training, index, evaluation
                )
            )
            continue
        sweep = entry.sweep
        for position, value in enumerate(sweep.values):
            swept = (sweep.swept, value)
            label = f"{entry.label}[{sweep.swept}={value}]" if entry.label else None
            if sweep.param is not None:
                params = {**entry.params, sweep.param: value}
                configs.append(
                    AgentConfiguration(
                        entry.name, label, params, swept, training, index, evaluation, value_index=position
                    )
                )
                continue
            algorithm = str(sweep.algorithm)
            table = suite.algorithms.get(algorithm)  # an algorithm not in the suite: refused in expand_cells
            given = {**(table.hyperparameters if table is not None else {}), sweep.key: value}
            configs.append(
                AgentConfiguration(
                    entry.name,
                    label,
                    dict(entry.params),
                    swept,
                    training,
                    index,
                    evaluation,
                    hyperparameters={algorithm: given},
                    algorithm=algorithm,
                    value_index=position,
                )
            )
    return configs
