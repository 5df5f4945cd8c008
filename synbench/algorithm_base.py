"""``AlgorithmBase``: the hyperparameter half of an :class:`~synbench.api.Algorithm`, written once.

A subclass sets ``name``, ``description`` and a table of hyperparameters (``hyperparameter_specs``, built
with :func:`synbench.hyperparameter`) as class attributes, and writes ``incompatibility`` and ``train``;
``default_hyperparameters``, ``parameters`` and ``resolve_hyperparameters`` (with synbench's standard
messages: unknown key with "did you mean", wrong type, out of range) come from here::

    from synbench import AlgorithmBase, hyperparameter

    class Mine(AlgorithmBase):
        name = "mine"
        description = "my algorithm"
        hyperparameter_specs = (
            hyperparameter("learning_rate", 3e-4, "number", "Adam step size", minimum=0.0),
        )

        def incompatibility(self, agent, env): ...
        def train(self, context): ...

Only the standard library and synbench's own core are imported here.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, ClassVar

from synbench.api import AgentInfo, ParameterSpec, TrainContext
from synbench.hyperparameters import defaults, resolve

if TYPE_CHECKING:  # pragma: no cover
    import gymnasium

__all__ = ["AlgorithmBase"]


class AlgorithmBase(ABC):
    """Base class of an algorithm plugin: hyperparameter defaults, listing and validation from one table.

    Attributes:
        name: registered name.
        description: one line.
        needs_training: ``False`` for a controller that hands out one checkpoint at step 0.
        hyperparameter_specs: the hyperparameters a suite may set, each typed with
            :func:`synbench.hyperparameter`.
        added_hyperparameters: hyperparameters added after results were stored → their default: at that
            value a hyperparameter is left out of the cell id, so existing suites keep their cell ids and
            stored results (``{}``: none).
        preferred_threads: the CPU threads at which one cell trains fastest when it has a core for each;
            ``synbench run`` grants that many, capped at the cores per busy worker, unless ``--threads``
            is given (:func:`synbench.execution.executors.cell_threads`). 1 by default.
        stochastic_policy: whether the policies it hands out can sample their own actions
            (:class:`synbench.StochasticPolicy`), for ``evaluation.variability`` kind ``policy_sampling``.
    """

    name: ClassVar[str]
    description: ClassVar[str]
    needs_training: ClassVar[bool] = True
    preferred_threads: ClassVar[int] = 1
    hyperparameter_specs: ClassVar[tuple[ParameterSpec, ...]] = ()
    added_hyperparameters: ClassVar[Mapping[str, Any]] = {}
    stochastic_policy: ClassVar[bool] = False

    @property
    def owner(self) -> str:
        """Who is configured, in messages: ``"algorithm '<name>'"``."""
        return f"algorithm '{self.name}'"

    def default_hyperparameters(self) -> dict[str, Any]:
        """Hyperparameters a suite may override, with their defaults (a fresh dict on every call)."""
        return defaults(self.hyperparameter_specs)

    def parameters(self) -> tuple[ParameterSpec, ...]:
        """The hyperparameters as :class:`~synbench.api.ParameterSpec` (for listings and docs)."""
        return tuple(self.hyperparameter_specs)

    def resolve_hyperparameters(self, given: Mapping[str, Any]) -> dict[str, Any]:
        """Merge ``given`` over the defaults and validate them.

        Returns:
            A new dict with one (type-normalised) entry per hyperparameter.

        Raises:
            InvalidParameterError: for an unknown key (naming the valid keys, with a "did you mean" hint),
                a wrong type or a value out of range.
        """
        return resolve(self.hyperparameter_specs, given, self.owner)

    @abstractmethod
    def incompatibility(self, agent: AgentInfo, env: gymnasium.Env) -> str | None:
        """Return why this algorithm cannot drive ``agent`` (e.g. a discrete action space), or ``None``."""

    @abstractmethod
    def train(self, context: TrainContext) -> None:
        """Train for ``context.total_steps`` env steps, calling ``context.on_checkpoint`` on schedule."""
