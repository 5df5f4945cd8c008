"""What a configuration of a hyperparameter sweep runs, and the algorithms' own hyperparameter check.

A suite's ``sweep = { hyperparameter = "<algorithm>.<name>", values = [...] }`` (docs/suites.md, "Sweeps
over algorithm hyperparameters") makes one :class:`~synbench.config.suite.AgentConfiguration` per value; these
helpers of :func:`synbench.execution.cells.expand_cells` say which algorithms it runs, resolve its
hyperparameters with the location of every refusal, and run an algorithm's optional ``check_hyperparameters``
on a configuration's env.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from synbench.api import AgentInfo
from synbench.config.suite import AgentConfiguration, Suite
from synbench.errors import InvalidParameterError, SuiteError, did_you_mean, key_suffix
from synbench.plugins import Plugins


def hyperparameter_location(suite: Suite, config: AgentConfiguration, name: str, key: tuple = ()) -> str:
    """Where ``name``'s refused hyperparameter ``key`` of a configuration is in the suite file.

    The configuration's sweep value when it sweeps that hyperparameter of ``name`` (or when the refusal
    names no key: the value is all the configuration changes), else ``algorithms.<name>.hyperparameters``
    with the key appended.
    """
    swept_at = config.sweep_value_location() if config.algorithm == name else None
    if swept_at is not None and (not key or key[0] == str(config.sweep[0]).split(".", 1)[1]):
        return f"{suite.source}: {swept_at}"
    return f"{suite.source}: algorithms.{name}.hyperparameters{key_suffix(key)}"


@dataclass(frozen=True)
class HyperparameterCheck:
    """The algorithms' ``check_hyperparameters`` on one configuration's env, errors at their key path.

    ``locate(name, key)``: where algorithm ``name``'s hyperparameter ``key`` is in the suite file
    (:func:`hyperparameter_location`).
    """

    hyperparameters: Mapping[str, Mapping[str, Any]]
    locate: Callable[[str, tuple], str]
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
            configuration = self.where.split(": ", 1)[-1]
            raise SuiteError(f"{self.locate(name, exc.key)}: {exc} (with {configuration})") from None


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
        raise SuiteError(f"{hyperparameter_location(suite, config, name, exc.key)}: {exc}") from None
