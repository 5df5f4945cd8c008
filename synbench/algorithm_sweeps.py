"""What a configuration of a hyperparameter sweep runs, and the algorithms' own hyperparameter check.

A suite's ``sweep = { hyperparameter = "<algorithm>.<name>", values = [...] }`` (docs/suites.md, "Sweeps
over algorithm hyperparameters") makes one :class:`~synbench.suite.AgentConfiguration` per value; these
helpers of :func:`synbench.cells.expand_cells` say which algorithms it runs, resolve its hyperparameters
with the location of every refusal, and run an algorithm's optional ``check_hyperparameters`` on a
configuration's env.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from synbench.api import AgentInfo
from synbench.errors import InvalidParameterError, SuiteError, did_you_mean, key_suffix
from synbench.plugins import Plugins
from synbench.suite import AgentConfiguration, Suite


@dataclass(frozen=True)
class HyperparameterCheck:
    """The algorithms' ``check_hyperparameters`` on one configuration's env, errors at their key path."""

    hyperparameters: Mapping[str, Mapping[str, Any]]
    locations: Mapping[str, str]
    where: str

    def run(self, algorithm: Any, name: str, info: AgentInfo, env: Any) -> None:
        """Call ``algorithm.check_hyperparameters`` (if it has one) for ``name``'s hyperparameters.

        Raises:
            SuiteError: what it refused, at the refused key's path (or the sweep value's).
        """
        check = getattr(algorithm, "check_hyperparameters", None)
        if not callable(check) or name not in self.hyperparameters:
            return
        try:
            check(info, env, dict(self.hyperparameters[name]))
        except InvalidParameterError as exc:
            location = self.locations.get(name, f"algorithms.{name}.hyperparameters")
            if ".sweep.values[" not in location:
                location += key_suffix(exc.key)
            configuration = self.where.split(": ", 1)[-1]
            raise SuiteError(f"{location}: {exc} (with {configuration})") from None


def configuration_algorithms(suite: Suite, chosen: Sequence[str], config: AgentConfiguration) -> list[str]:
    """The algorithms a configuration runs: a hyperparameter sweep's own one (if chosen), else all chosen.

    Raises:
        SuiteError: a hyperparameter sweep of an algorithm the suite does not list.
    """
    if config.algorithm is None:
        return list(chosen)
    if config.algorithm not in suite.algorithms:
        raise SuiteError(
            f"{suite.source}: agents[{config.entry}].sweep.hyperparameter: algorithm '{config.algorithm}' is "
            f"not listed in the suite's [algorithms]; it lists {', '.join(suite.algorithms)}. Add "
            f"[algorithms.{config.algorithm}] or sweep a hyperparameter of one of those."
        )
    return [config.algorithm] if config.algorithm in chosen else []


def hyper_suffix(config: AgentConfiguration) -> str:
    """``[sac.ent_coef=0.1]`` for a hyperparameter sweep's configuration without a label, else ``""``."""
    if config.algorithm is None or config.sweep is None:
        return ""
    return f"[{config.sweep[0]}={config.sweep[1]}]"


def swept_location(suite: Suite, config: AgentConfiguration) -> str | None:
    """Where a configuration's own hyperparameter value is in the suite file (``None``: the suite's)."""
    if config.algorithm is None or config.sweep is None:
        return None
    at = f"agents[{config.entry}].sweep.values[{config.value_index}]"
    return f"{suite.source}: {at} ({config.sweep[0]} = {config.sweep[1]!r})"


def configuration_hyperparameters(
    plugins: Plugins, suite: Suite, config: AgentConfiguration, name: str
) -> dict[str, Any] | None:
    """The resolved hyperparameters a configuration gives ``name`` (a sweep value), or ``None``.

    Raises:
        SuiteError: at ``agents[i].sweep.hyperparameter`` for an unknown name, at
            ``agents[i].sweep.values[j]`` for a value the algorithm refuses.
    """
    given = config.hyperparameters.get(name)
    if given is None:
        return None
    sweep_where = f"{suite.source}: agents[{config.entry}].sweep"
    algorithm = plugins.algorithms.get(name)
    swept = config.sweep[0].split(".", 1)[1] if config.sweep else ""
    known = list(algorithm.default_hyperparameters())
    if swept not in known:
        raise SuiteError(
            f"{sweep_where}.hyperparameter: algorithm '{name}' has no hyperparameter '{swept}'; valid: "
            f"{', '.join(known)} (`synbench algorithms` lists them).{did_you_mean(swept, known)}"
        )
    try:
        return algorithm.resolve_hyperparameters(dict(given))
    except InvalidParameterError as exc:
        if exc.key and exc.key[0] == swept:
            where = f"{sweep_where}.values[{config.value_index}] ({config.sweep[0]} = {config.sweep[1]!r})"
        elif exc.key:
            where = f"{suite.source}: algorithms.{name}.hyperparameters{key_suffix(exc.key)}"
        else:
            where = f"{sweep_where}.values[{config.value_index}]"
        raise SuiteError(f"{where}: {exc}") from None
