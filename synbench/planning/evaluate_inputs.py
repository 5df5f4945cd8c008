"""``synbench evaluate``'s inputs resolved: options, ``--set`` settings, and each run's agent and algorithm.

:func:`configure` turns one found run (:class:`synbench.model_sources.SourceRun`) into a
:class:`Configured`: the agent configuration, the algorithm that loads its model files, its resolved
hyperparameters and its seed, each from the input where it says (a synbench store says all), else from the
options (``--algo``, ``--env``, ``--agent``, ``--suite``), with ``--set`` laid over them by the one overlay
rule (:func:`synbench.config.overlay.overlay`).
"""

from __future__ import annotations

import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from synbench.config.overlay import overlay
from synbench.config.suite import MAX_SEED, Suite, agent_configurations
from synbench.errors import InvalidParameterError, SynbenchError, UnknownNameError
from synbench.model_sources import SourceRun
from synbench.plugins import Plugins

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SET_PREFIXES = ("evaluation", "agent", "hyperparameters")
"""What ``--set KEY=VALUE`` may set: an ``[evaluation]`` key, an agent parameter, a hyperparameter."""

GYMNASIUM_AGENT = "gymnasium"
"""The agent that makes any registered Gymnasium id (the ``synbench_gymnasium`` plugin)."""


@dataclass(frozen=True)
class EvaluateOptions:
    """The options of ``synbench evaluate`` (see docs/evaluate.md).

    Attributes:
        algorithm: the algorithm that loads the model files (``--algo``), where the input does not say.
        env: the Gymnasium id the checkpoints were trained on (``--env``), where the input does not say.
        agent: a registered agent instead (``--agent``), with its parameters from ``agent.*`` settings.
        suite: a suite file (``--suite``) whose ``[evaluation]``, ``metrics``, hyperparameters and agent
            entries (matched by Gymnasium id, or its only entry) are used.
        profile: the suite's profile.
        sets: ``KEY=VALUE`` overrides (``--set``), KEY starting with one of :data:`SET_PREFIXES`; VALUE is a
            TOML value (a bare word is a string).
        step: the env steps of the one model file given (``--step``), where neither the file nor its name
            records them.
        label: the table label of every evaluated configuration (``--label``).
        name: the evaluation's name (the suite name of its store; default results/<name>).
        out: the results directory.
        force: recompute cells the results directory already holds.
    """

    algorithm: str | None = None
    env: str | None = None
    agent: str | None = None
    suite: Path | None = None
    profile: str | None = None
    sets: tuple[str, ...] = ()
    step: int | None = None
    label: str | None = None
    name: str = "evaluate"
    out: Path | None = None
    force: bool = False


# --------------------------------------------------------------------------------------------------
# --set KEY=VALUE
# --------------------------------------------------------------------------------------------------
def parse_settings(items: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``--set`` items as nested tables: ``{"evaluation": {...}, "agent": {...}, "hyperparameters": {...}}``.

    Raises:
        SynbenchError: an item without ``=``, a key outside :data:`SET_PREFIXES`, or a key set twice.
    """
    tables: dict[str, dict[str, Any]] = {prefix: {} for prefix in SET_PREFIXES}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        parts = key.split(".")
        if not sep or len(parts) < 2 or parts[0] not in SET_PREFIXES or not all(parts):
            raise SynbenchError(
                f"--set {item}: expected KEY=VALUE with KEY one of evaluation.<key>, agent.<parameter> or "
                "hyperparameters.<name> (e.g. --set evaluation.rollouts=5)"
            )
        node = tables[parts[0]]
        for part in parts[1:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise SynbenchError(f"--set {item}: {'.'.join(parts[:-1])} is set to a value already")
        if parts[-1] in node:
            raise SynbenchError(f"--set {item}: {key} is set twice")
        node[parts[-1]] = _value(text.strip())
    return tables


def _value(text: str) -> Any:
    """A TOML value (``5``, ``true``, ``[1, 2]``, ``{ a = 1 }``, ``"text"``); anything else is the text."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text


def suffixes(plugins: Plugins, name: str | None) -> tuple[str, ...]:
    """The model file suffixes of algorithm ``name``, or of every algorithm that loads model files."""
    algorithms = [plugins.algorithms.get(name)] if name else [r.obj for r in plugins.algorithms]
    found: list[str] = []
    for algorithm in algorithms:
        if callable(getattr(algorithm, "load_policy", None)):
            found += [s for s in getattr(algorithm, "model_suffixes", ()) if s not in found]
    return tuple(found)


@dataclass
class Configured:
    """One source run resolved: agent configuration, algorithm, hyperparameters, seed."""

    run: SourceRun
    agent: str
    label: str
    params: dict[str, Any]
    algorithm: str
    hyperparameters: dict[str, Any]
    seed: int | None
    controller: bool = False
    checkpoints: list[dict[str, Any]] = field(default_factory=list)


def _loaders(plugins: Plugins) -> list[str]:
    return [r.name for r in plugins.algorithms if callable(getattr(r.obj, "load_policy", None))]


def _algorithm_of(run: SourceRun, options: EvaluateOptions, plugins: Plugins) -> str:
    """The synbench algorithm that loads ``run``'s model files."""
    loaders = _loaders(plugins)
    if run.algorithm is not None:  # a synbench store says
        if options.algorithm not in (None, run.algorithm):
            raise SynbenchError(
                f"--algo {options.algorithm}: cell {run.details.get('cell')} of {run.origin} was trained "
                f"with '{run.algorithm}'; leave --algo out for a synbench store"
            )
        return run.algorithm
    if options.algorithm is not None:
        return options.algorithm
    if run.zoo_algorithm is not None:
        claimed = [
            r.name for r in plugins.algorithms if getattr(r.obj, "rl_zoo3_algo", None) == run.zoo_algorithm
        ]
        if len(claimed) == 1:
            return claimed[0]
        if len(claimed) > 1:
            raise SynbenchError(
                f"{run.origin}: rl-zoo3 algorithm '{run.zoo_algorithm}' is loaded by {', '.join(claimed)}; "
                "choose one with --algo"
            )
        raise SynbenchError(
            f"{run.origin}: no installed algorithm loads rl-zoo3's '{run.zoo_algorithm}' models; algorithms "
            f"that load model files: {', '.join(loaders) or 'none'} (choose one with --algo)"
        )
    claimed = _claimants(run, plugins)
    if len(claimed) == 1:
        return claimed[0]
    which = (
        f"{', '.join(claimed)} all read them"
        if claimed
        else f"none of {', '.join(loaders) or '(none)'} claims them"
    )
    raise SynbenchError(f"{run.origin}: which algorithm made these model files? {which}; give --algo")


def _claimants(run: SourceRun, plugins: Plugins) -> list[str]:
    """The algorithms whose ``claims_model_file`` says they made every file of ``run``."""
    found = []
    for registration in plugins.algorithms:
        algorithm = registration.obj
        claims = getattr(algorithm, "claims_model_file", None)
        if not callable(claims) or not callable(getattr(algorithm, "load_policy", None)):
            continue
        suffixes = tuple(getattr(algorithm, "model_suffixes", ()))
        if all(f.suffix in suffixes and claims(f) for f in run.files):
            found.append(registration.name)
    return found


def _agent_of(
    run: SourceRun, options: EvaluateOptions, suite_file: Suite | None, plugins: Plugins
) -> tuple[str, dict[str, Any], str | None]:
    """The agent name, its given parameters and the suite entry's label, for ``run``."""
    if run.agent is not None:  # a synbench store
        return run.agent, dict(run.agent_params or {}), run.agent_label
    if options.agent is not None:
        return options.agent, {}, None
    env_id = options.env or run.env_id
    if suite_file is not None:
        entry = _suite_entry(suite_file, env_id, plugins, run)
        if entry is not None:
            return entry
    if env_id is None:
        raise SynbenchError(
            f"{run.origin}: which env were these checkpoints trained on? Give --env ID (a Gymnasium id, e.g. "
            "Hopper-v5), --agent NAME, or --suite FILE with one [[agents]] entry"
        )
    for registration in plugins.agents:  # a synbench robot under its own Gymnasium id
        if registration.name == GYMNASIUM_AGENT:  # its default id would build (and probe) HalfCheetah-v5
            continue
        agent = registration.obj
        try:
            own = agent.info({}).gymnasium_id
        except SynbenchError:
            continue
        if own == env_id:
            return registration.name, dict(run.env_kwargs), None
    return GYMNASIUM_AGENT, {"id": env_id, "kwargs": dict(run.env_kwargs)}, None


def _suite_entry(
    suite: Suite, env_id: str | None, plugins: Plugins, run: SourceRun
) -> tuple[str, dict[str, Any], str | None] | None:
    """The suite's agent configuration for ``env_id`` (its Gymnasium id), or its only one."""
    configurations = agent_configurations(suite)
    if env_id is None:
        if len(configurations) == 1:
            only = configurations[0]
            return only.name, dict(only.params), only.label
        return None
    matches = []
    for config in configurations:
        try:
            info = plugins.agents.get(config.name).info(config.params)
        except (SynbenchError, UnknownNameError):
            continue
        if info.gymnasium_id == env_id:
            matches.append(config)
    if len(matches) > 1:
        labels = ", ".join(repr(m.label or m.name) for m in matches)
        raise SynbenchError(
            f"{run.origin}: {suite.source} has several agent configurations for {env_id} ({labels}); give "
            "--label and --agent, or a suite with one entry for it"
        )
    if not matches:
        return None
    match = matches[0]
    return match.name, {**dict(run.env_kwargs), **dict(match.params)}, match.label


def configure(
    run: SourceRun,
    options: EvaluateOptions,
    settings: Mapping[str, Mapping[str, Any]],
    suite_file: Suite | None,
    plugins: Plugins,
) -> Configured | None:
    """One found run resolved (its agent, algorithm, hyperparameters, seed), or ``None`` to leave it out.

    A store's cell that kept no model file is left out with a note on the run. ``--set`` settings are
    laid over the run's own agent parameters and hyperparameters.

    Raises:
        SynbenchError: an algorithm that cannot load the files, or invalid hyperparameters.
    """
    algorithm = _algorithm_of(run, options, plugins)
    try:
        algo = plugins.algorithms.get(algorithm)
    except UnknownNameError as exc:
        raise SynbenchError(f"--algo {algorithm}: {exc}") from None
    agent, params, label = _agent_of(run, options, suite_file, plugins)
    params = overlay(params, settings["agent"], "params")
    if run.hyperparameters is not None:
        given = dict(run.hyperparameters)
    elif suite_file is not None and algorithm in suite_file.algorithms:
        given = dict(suite_file.algorithms[algorithm].hyperparameters)
    else:
        given = {}
    given = overlay(given, settings["hyperparameters"], "hyperparameters")
    try:
        hyper = algo.resolve_hyperparameters(given)
    except InvalidParameterError as exc:
        raise SynbenchError(f"hyperparameters of '{algorithm}': {exc}") from None
    label = options.label or label or (params.get("id") if agent == GYMNASIUM_AGENT else None) or agent
    controller = not algo.needs_training
    if controller and run.kind != "synbench store":
        raise SynbenchError(
            f"{run.origin}: algorithm '{algorithm}' cannot load model files (it does not train, so it has no "
            f"checkpoints); algorithms that can: {', '.join(_loaders(plugins)) or 'none'}"
        )
    if not controller and not callable(getattr(algo, "load_policy", None)):
        raise SynbenchError(
            f"{run.origin}: algorithm '{algorithm}' cannot load model files (it has no load_policy); "
            f"algorithms that can: {', '.join(_loaders(plugins)) or 'none'}"
        )
    if not run.files and not controller:
        run.notes.append(f"{run.origin}: cell {run.details.get('cell')} kept no model file; left out")
        return None
    return Configured(run, agent, str(label), params, algorithm, hyper, run.seed, controller)


def assign_seeds(configured: list[Configured]) -> None:
    """A store's cells keep their seeds; every other run takes its group's next free seed from 0."""
    used: dict[tuple[str, str], set[int]] = {}
    for c in configured:
        if c.seed is not None:
            used.setdefault((c.label, c.algorithm), set()).add(c.seed)
    for c in configured:
        if c.seed is None:
            taken = used.setdefault((c.label, c.algorithm), set())
            seed = 0
            while seed in taken:
                seed += 1
            if seed > MAX_SEED:  # pragma: no cover - 2^31 runs in one group
                raise SynbenchError("synbench evaluate: too many runs in one group")
            c.seed = seed
            taken.add(seed)
