"""A suite's expansion into cells (agent configuration × algorithm × seed), each fully resolved.

Every name and parameter is resolved against the plugins here, once, before anything trains: a cell
carries the typed :class:`~synbench.api.EvaluationSettings` and the :class:`Schedule` that actually runs.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from synbench.analysis.synergy_analysis import window_not_reached
from synbench.api import AgentInfo, EvaluationSettings, WindowSpec, resolve_parameters
from synbench.capabilities import StartSpread, capabilities_of
from synbench.config.algorithm_sweeps import (
    HyperparameterCheck,
    configuration_algorithms,
    configuration_hyperparameters,
    hyper_suffix,
    hyperparameter_location,
)
from synbench.config.suite import AgentConfiguration, Evaluation, Suite, Training, agent_configurations
from synbench.errors import InvalidParameterError, SuiteError, UnknownNameError, key_suffix
from synbench.execution.cell import (
    ADDED_EVALUATION_KEYS,
    Cell,
    Schedule,
    cell_id,
    id_evaluation_table,
    id_hyperparameters,
    id_parameters,
    training_payload,
)
from synbench.execution.cell_schedules import Schedules, TrainingPlace
from synbench.variability import Variability

if TYPE_CHECKING:  # pragma: no cover
    from synbench.plugins import Plugins

__all__ = [
    "ADDED_EVALUATION_KEYS",
    "MAX_CELLS",
    "AgentConfiguration",
    "Cell",
    "Schedule",
    "agent_configurations",
    "check_configuration",
    "configure_agent",
    "episode_limit",
    "evaluation_settings",
    "expand_cells",
    "id_evaluation_table",
    "id_hyperparameters",
    "variability_setting",
]

_cell_id = cell_id  # the name it had before synbench.execution.cell (kept for code that imported it)

MAX_CELLS = 100_000
"""Most cells one suite may expand into (configurations × algorithms × seeds), so that a mistyped count
is refused instead of filling memory with cells."""


def _label(name: str, params: Mapping[str, Any], given: Mapping[str, Any]) -> str:
    if not given:
        return name
    return name + "(" + ",".join(f"{k}={params[k]}" for k in sorted(given)) + ")"


def effective_window(agent_window: WindowSpec, evaluation: Evaluation) -> WindowSpec:
    """The agent's window with the suite's ``evaluation.window`` overrides applied."""
    if evaluation.window is None:
        return agent_window
    override = {k: v for k, v in evaluation.window.model_dump().items() if v is not None}
    return replace(agent_window, **override)


def evaluation_settings(evaluation: Evaluation, info: AgentInfo) -> EvaluationSettings:
    """The typed settings of one agent configuration, from the suite's validated ``[evaluation]``."""
    return EvaluationSettings(
        rollouts=evaluation.rollouts,
        steps=evaluation.steps,
        components=evaluation.components or evaluation.rollouts - 1,
        variant=evaluation.variant,
        rule=evaluation.rule,
        signal=evaluation.signal,
        align=evaluation.align,
        window=effective_window(info.window, evaluation),
        static_distance=evaluation.static_distance,
        static_signal_std=evaluation.static_signal_std,
        exclude_flagged=evaluation.exclude_flagged,
        energy_measure=evaluation.energy_measure,
        seed=evaluation.seed,
        degenerate_spread=evaluation.degenerate_spread,
        batched_rollouts=evaluation.batched_rollouts,
        variability=variability_setting(evaluation),
        synergy_vaf=evaluation.synergy_vaf,
    )


def variability_setting(evaluation: Evaluation) -> Variability:
    """The typed :class:`~synbench.variability.Variability` of a validated ``[evaluation]`` table."""
    table = evaluation.variability
    return Variability(kind=table.kind, std=getattr(table, "std", None), scale=getattr(table, "scale", None))


def expand_cells(suite: Suite, plugins: Plugins, algorithms: Sequence[str] | None = None) -> list[Cell]:
    """Resolve names and parameters against the plugins and expand the suite into cells.

    Args:
        suite: a validated suite (profile applied).
        plugins: the loaded plugins.
        algorithms: restrict to these algorithm names (``--algo``); each must be in the suite.

    Raises:
        SynbenchError: for unknown names, invalid parameters, a schedule an algorithm cannot
            checkpoint on, or an algorithm that cannot drive an agent.
    """
    chosen = _chosen_algorithms(suite, plugins, algorithms)
    hyperparameters = {name: _resolve_hyperparameters(plugins, suite, name) for name in chosen}
    schedules = Schedules(suite, plugins, hyperparameters)
    _check_metric_names(suite, plugins)
    # what the loop needs from the suite, read once
    suite_training, suite_evaluation = suite.training, suite.evaluation
    source, seeds, configurations = suite.source, suite.seed_list(), agent_configurations(suite)
    _check_cell_count(source, len(configurations), len(chosen), len(seeds))
    labels: dict[str, tuple[str, tuple[Any, ...]]] = {}
    cells = []
    for config in configurations:
        training = config.training or suite_training
        evaluation = config.evaluation or suite_evaluation
        where = f"{source}: agents[{config.entry}] ('{config.name}')"
        entry = f"{source}: agents[{config.entry}]"
        runs = configuration_algorithms(suite, chosen, config)
        agent, params, info, settings = configure_agent(
            plugins, evaluation, config.name, config.params, where, f"{entry}.name", f"{entry}.params"
        )
        label = config.label or _label(config.name, params, config.params) + hyper_suffix(config)
        _check_unique(config, label, params, training, labels, source)
        _check_sampling(plugins, runs, settings, source)
        own = {name: configuration_hyperparameters(plugins, suite, config, name) for name in runs}
        hyper_for = {name: own[name] or hyperparameters[name] for name in runs}
        place = TrainingPlace.of(suite, config)
        episode_steps, pairs = check_configuration(
            plugins,
            runs,
            agent,
            info,
            params,
            settings,
            where,
            hyper_for,
            partial(hyperparameter_location, suite, config),
        )
        id_params = id_parameters(agent, params)
        posture = info.posture_indices
        for algo_name in runs:
            hyper = hyper_for[algo_name]
            id_hyper = id_hyperparameters(plugins.algorithms.get(algo_name), hyper)
            schedule = schedules.get(algo_name, training, place, own[algo_name])
            for seed in seeds:
                # the id hashes the suite's own tables, so ids stay stable however the settings are
                # represented (an entry's own variability is hashed as part of its evaluation table)
                payload = training_payload(
                    config.name, id_params, algo_name, id_hyper, seed, training, evaluation
                )
                cells.append(
                    Cell(
                        id=cell_id(label, algo_name, seed, payload),
                        agent=config.name,
                        agent_label=label,
                        agent_params=params,
                        algorithm=algo_name,
                        hyperparameters=hyper,
                        seed=seed,
                        schedule=schedule,
                        settings=settings,
                        performance=info.performance,
                        device=training.device,
                        actuators=tuple(info.actuator_names),
                        joint_pairs=pairs,
                        dt=info.dt,
                        sweep=config.sweep,
                        keep_models=training.keep_models,
                        episode_steps=episode_steps,
                        posture_joints=posture,
                    )
                )
    if not cells:
        raise SuiteError(
            f"{source}: no cells: the chosen algorithms ({', '.join(chosen)}) run none of the agent "
            "configurations (each of them sweeps another algorithm's hyperparameter); choose that algorithm "
            "with --algo, or give the entry an unswept configuration too"
        )
    return cells


def _check_metric_names(suite: Suite, plugins: Plugins) -> None:
    for position, metric in enumerate(suite.metrics):
        try:
            plugins.metrics.get(metric)
        except UnknownNameError as exc:
            raise SuiteError(f"{suite.source}: metrics[{position}]: {exc}") from None


def _check_cell_count(source: str, configurations: int, algorithms: int, seeds: int) -> None:
    count = configurations * algorithms * seeds
    if count > MAX_CELLS:
        raise SuiteError(
            f"{source}: the suite expands into {count:,} cells ({configurations} agent configurations "
            f"× {algorithms} algorithms × {seeds} seeds), more than {MAX_CELLS:,}; use fewer seeds or "
            "sweep values, or split the suite"
        )


def configure_agent(
    plugins: Plugins,
    evaluation: Evaluation,
    agent_name: str,
    given: Mapping[str, Any],
    where: str,
    name_where: str,
    params_where: str | None = None,
) -> tuple[Any, dict[str, Any], AgentInfo, EvaluationSettings]:
    """Resolve one agent configuration: the agent, its parameters, its info and its evaluation settings.

    Args:
        plugins: the loaded plugins.
        evaluation: the suite's validated ``[evaluation]``.
        agent_name: the registered agent.
        given: the parameters the suite (or ``synbench evaluate``) gives.
        where: the configuration's location in messages (e.g. ``suite.toml: agents[0] ('arm3d')``).
        name_where: the location of the agent's name, for an unknown name.
        params_where: the key path of the configuration's parameters (``suite.toml: agents[0].params``),
            to which an invalid value's own key is appended; ``None``: ``where`` names them.

    Raises:
        SuiteError: an unknown agent, invalid parameters, a window that does not fit the evaluation, or a
            source signal or window that needs a signal the agent declares unavailable.
    """
    try:
        agent = plugins.agents.get(agent_name)
    except UnknownNameError as exc:
        raise SuiteError(f"{name_where}: {exc}") from None
    try:
        params = resolve_parameters(agent.parameters(), given, where)
        info = agent.info(params)  # may refuse a combination of individually valid values
    except InvalidParameterError as exc:
        raise SuiteError(_located(str(exc), where, agent_name, exc.key, params_where)) from None
    settings = evaluation_settings(evaluation, info)
    _check_window(settings, where)
    _check_source_signal(settings, info, where)
    return agent, params, info, settings


def check_configuration(
    plugins: Plugins,
    algorithms: Sequence[str],
    agent: Any,
    info: AgentInfo,
    params: dict[str, Any],
    settings: EvaluationSettings,
    where: str,
    hyperparameters: Mapping[str, Mapping[str, Any]] | None = None,
    locate: Callable[[str, tuple], str] | None = None,
) -> tuple[int | None, dict[str, tuple[int, int]]]:
    """Build one env: every algorithm can drive it with its hyperparameters; its episodes reach the window.

    Args:
        plugins: the loaded plugins.
        algorithms: the algorithms the configuration runs.
        agent: the agent; ``params`` its resolved parameters, ``info`` its info.
        info: the agent's info.
        params: the resolved parameters.
        settings: the configuration's evaluation settings.
        where: the configuration's location (``suite.toml: agents[0] ('arm3d')``).
        hyperparameters: algorithm → its resolved hyperparameters for this configuration, for the
            algorithms' optional ``check_hyperparameters(agent, env, hyperparameters)``; ``None``: none.
        locate: ``locate(algorithm, key)`` is where that algorithm's hyperparameter ``key`` is in the
            suite file (``suite.toml: algorithms.sac.hyperparameters.tau``, or a sweep value's
            ``suite.toml: agents[0].sweep.values[2] (sac.tau = 0.1)``); ``None``: the algorithm's table.

    Returns:
        The env's episode length (:func:`episode_limit`) and the agent's joint pairs as action indices.

    Raises:
        SuiteError: an algorithm that cannot drive the agent or refuses its hyperparameters for it, or
            episodes too short for the window.
    """
    names = list(info.joint_names)
    pairs = {key: (names.index(a), names.index(b)) for key, (a, b) in info.joint_pairs.items()}
    hyper = HyperparameterCheck(hyperparameters or {}, locate or _table_location(where), where)
    return _check_env(plugins, algorithms, agent, info, params, settings, where, hyper), pairs


def _table_location(where: str) -> Callable[[str, tuple], str]:
    """Where an algorithm's hyperparameter is, for a configuration without a sweep of its own."""
    source = where.split(": ", 1)[0]
    return lambda name, key: f"{source}: algorithms.{name}.hyperparameters{key_suffix(key)}"


def _where(config: AgentConfiguration) -> str:
    """``agents[i]``, with the sweep value of a swept configuration."""
    where = f"agents[{config.entry}]"
    if config.sweep is not None:
        where += f" (sweep {config.sweep[0]} = {config.sweep[1]!r})"
    return where


def _check_unique(
    config: AgentConfiguration,
    label: str,
    params: Mapping[str, Any],
    training: Training,
    labels: dict[str, tuple[str, tuple[Any, ...]]],
    source: str,
) -> None:
    """Refuse a label given twice: the same configuration twice, or two configurations in one table row.

    The same configuration under two labels stays valid (e.g. one robot in two sweeps of a study).
    """
    where = _where(config)
    own = json.dumps(config.hyperparameters, sort_keys=True, default=str)  # a hyperparameter sweep's value
    key = (config.name, json.dumps(params, sort_keys=True, default=str), training, own)
    if label in labels:
        first, first_key = labels[label]
        if first_key == key:
            raise SuiteError(
                f"{source}: {where}: repeats {first} (label '{label}', agent '{config.name}' with the same "
                "parameters and training), so both would be the same cells; remove one of them"
            )
        raise SuiteError(
            f"{source}: {where}: label '{label}' is already the label of {first}, a different "
            "configuration (their results would merge into one row); give each entry its own label"
        )
    labels[label] = (where, key)


def _chosen_algorithms(suite: Suite, plugins: Plugins, algorithms: Sequence[str] | None) -> list[str]:
    chosen = list(suite.algorithms) if not algorithms else list(dict.fromkeys(algorithms))
    for name in chosen:
        if name not in suite.algorithms:
            try:
                plugins.algorithms.get(name)  # unknown everywhere: "did you mean" from the registry
            except UnknownNameError as exc:
                raise SuiteError(f"{suite.source}: --algo {name}: {exc}") from None
            raise SuiteError(
                f"{suite.source}: --algo {name}: algorithm '{name}' is not listed in the suite's "
                f"[algorithms]; it lists {', '.join(suite.algorithms)}. Add [algorithms.{name}] to the "
                "suite file to run it."
            )
    for name in suite.algorithms:
        try:
            plugins.algorithms.get(name)
        except UnknownNameError as exc:
            raise SuiteError(f"{suite.source}: algorithms.{name}: {exc}") from None
    return chosen


def _resolve_hyperparameters(plugins: Plugins, suite: Suite, algo_name: str) -> dict[str, Any]:
    given = suite.algorithms[algo_name].hyperparameters
    try:
        return plugins.algorithms.get(algo_name).resolve_hyperparameters(given)
    except InvalidParameterError as exc:
        path = f"algorithms.{algo_name}.hyperparameters{key_suffix(exc.key)}"
        raise SuiteError(f"{suite.source}: {path}: {exc}") from None


def _located(
    message: str,
    where: str,
    agent_name: str,
    key: tuple[str | int, ...] = (),
    params_where: str | None = None,
) -> str:
    """An agent's parameter error prefixed with its suite location, naming the agent once.

    ``resolve_parameters`` was given ``where`` as the owner; an agent's own ``info`` names itself
    (``agent 'x': ...``), which the location already does. With the value's ``key`` and the key path of
    the parameters (``params_where``) the location is the full key path of the bad value
    (``suite.toml: agents[0].params.kwargs.nested ('gymnasium')``).
    """
    own = f"agent '{agent_name}': "
    text = message[len(where) :].removeprefix(": ") if message.startswith(where) else message
    text = text.removeprefix(own)
    if key and params_where is not None:
        return f"{params_where}{key_suffix(key)} ('{agent_name}'): {text}"
    return f"{where}: {text}"


def episode_limit(env: Any) -> int | None:
    """The env's episode length in env steps, or ``None`` if it has none.

    Read from ``env.spec.max_episode_steps``, which ``gymnasium.make`` sets (Gymnasium's ``TimeLimit``) from
    ``gymnasium.register(..., max_episode_steps=...)``.
    """
    limit = getattr(getattr(env, "spec", None), "max_episode_steps", None)
    return int(limit) if isinstance(limit, int) and not isinstance(limit, bool) and limit > 0 else None


def _check_env(
    plugins: Plugins,
    chosen: Sequence[str],
    agent: Any,
    info: AgentInfo,
    params: dict[str, Any],
    settings: EvaluationSettings,
    where: str,
    hyper: HyperparameterCheck | None = None,
) -> int | None:
    """Build one env: every algorithm must be able to drive it, and its episodes must reach the window.

    Returns:
        The env's episode length (:func:`episode_limit`).
    """
    env = agent.make_env(params)
    try:
        limit = episode_limit(env)
        for algo_name in chosen:
            algorithm = plugins.algorithms.get(algo_name)
            reason = algorithm.incompatibility(info, env)
            if reason:
                raise SuiteError(f"{where}: algorithm '{algo_name}' cannot drive this agent: {reason}")
            if hyper is not None:
                hyper.run(algorithm, algo_name, info, env)
        _check_variability_env(settings.variability, env, info, where)
    finally:
        env.close()
    if limit is not None:
        _check_episode_length(settings, limit, where)
    return limit


def _check_episode_length(settings: EvaluationSettings, limit: int, where: str) -> None:
    """Refuse an evaluation whose rollouts, cut at the env's episode length, cannot reach the window."""
    length = min(settings.steps, limit)
    if window_not_reached(length, settings.window) is None:
        return
    window = settings.window
    if window.kind == "fixed":
        end = window.start + int(window.length or 0)
        needs = f"the fixed synergy window [{window.start}, {end}) needs {end} steps"
        fix = f"set evaluation.window so that start + length <= {limit}"
    else:
        end = window.start + 2
        needs = f"the distance window starting at step {window.start} needs at least {end} steps"
        fix = f"set evaluation.window.start below {limit - 1}"
    raise SuiteError(
        f"{where}: its env ends every episode after {limit} steps (env.spec.max_episode_steps, Gymnasium's "
        f"TimeLimit), so evaluation rollouts (evaluation.steps = {settings.steps}) end at step {length}, "
        f"but {needs}; {fix}, or register the env with max_episode_steps >= {end}"
    )


def _check_sampling(
    plugins: Plugins, chosen: Sequence[str], settings: EvaluationSettings, source: str
) -> None:
    """Refuse ``policy_sampling`` for an algorithm whose policies are deterministic (TD3, PD)."""
    if settings.variability.kind != "policy_sampling":
        return
    for algo_name in chosen:
        if not getattr(plugins.algorithms.get(algo_name), "stochastic_policy", False):
            raise SuiteError(
                f"{source}: evaluation.variability: kind 'policy_sampling' samples the policy's own action "
                f"distribution, but algorithm '{algo_name}' hands out deterministic policies; use kind "
                "'motor_noise' or 'start_spread', or leave it out with --algo"
            )


def _check_variability_env(variability: Variability, env: Any, info: AgentInfo, where: str) -> None:
    """Refuse a variability that the agent's env cannot take.

    Motor noise needs finite action bounds; a start-state spread needs the
    :class:`~synbench.capabilities.StartSpread` capability.
    """
    if variability.kind == "motor_noise":  # signal_noise scales with |a|: no range needed
        space = env.action_space
        low, high = getattr(space, "low", None), getattr(space, "high", None)
        bounded = low is not None and high is not None
        if not bounded or not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise SuiteError(
                f"{where}: evaluation.variability: motor noise is scaled to, and clipped to, the action "
                f"range, but agent '{info.name}' has the unbounded action space {space}; use kind "
                "'start_spread' or 'policy_sampling'"
            )
    if variability.kind == "start_spread" and StartSpread not in capabilities_of(env):
        raise SuiteError(
            f"{where}: evaluation.variability: kind 'start_spread' needs the StartSpread capability (a "
            f"factor on the env's reset noise, see {StartSpread.doc()}), which agent '{info.name}' does not "
            "offer; use kind 'motor_noise'"
        )


def _check_source_signal(settings: EvaluationSettings, info: AgentInfo, where: str) -> None:
    """Refuse a synergy source signal, or a distance window, that needs a signal the agent lacks."""
    if settings.signal in info.unavailable_signals:
        raise SuiteError(
            f"{where}: evaluation.signal is '{settings.signal}', which agent '{info.name}' declares "
            'unavailable (it cannot measure it); use evaluation.signal = "ctrl"'
        )
    if settings.window.kind == "distance" and "forward_velocity" in info.unavailable_signals:
        raise SuiteError(
            f"{where}: the synergy window is a distance window, but agent '{info.name}' declares "
            "forward_velocity unavailable (it cannot measure the distance); set evaluation.window = "
            '{ kind = "fixed", start = ..., length = ... } or use the agent\'s own (fixed) window'
        )


def _check_window(settings: EvaluationSettings, where: str) -> None:
    window, steps = settings.window, settings.steps
    if window.start > steps - 2:
        raise SuiteError(
            f"{where}: the synergy window starts at step {window.start}, but evaluation.steps is {steps}; "
            f"raise evaluation.steps or set evaluation.window.start below {steps - 1}"
        )
    if window.kind == "fixed" and window.start + (window.length or 0) > steps:
        raise SuiteError(
            f"{where}: the fixed synergy window [{window.start}, {window.start + (window.length or 0)}) "
            f"does not fit in evaluation.steps = {steps}; raise evaluation.steps or override "
            f"evaluation.window"
        )
