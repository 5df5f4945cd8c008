"""A suite's expansion into cells (agent configuration × algorithm × seed), each fully resolved.

Every name and parameter is resolved against the plugins here, once, before anything trains: a cell
carries the typed :class:`~synbench.api.EvaluationSettings` and the :class:`Schedule` that actually runs.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from synbench.api import (
    AgentInfo,
    Algorithm,
    EvaluationSettings,
    WindowSpec,
    checked_schedule,
    resolve_parameters,
)
from synbench.capabilities import StartSpread, capabilities_of
from synbench.errors import InvalidParameterError, SuiteError, UnknownNameError
from synbench.plugins import Plugins
from synbench.suite import Evaluation, Suite, Training
from synbench.synergy_analysis import window_not_reached
from synbench.variability import Variability

MAX_CELLS = 100_000
"""Most cells one suite may expand into (configurations × algorithms × seeds), so that a mistyped count
is refused instead of filling memory with cells."""


@dataclass(frozen=True)
class Schedule:
    """When an algorithm hands out checkpoints, in env steps.

    Attributes:
        total_steps: training budget in env steps (0 for a controller without training).
        checkpoints: strictly ascending env steps >= 0, the last equal to ``total_steps``.

    Raises:
        ValueError: if the checkpoints break those guarantees (:func:`synbench.api.checked_schedule`, the
            same check as :class:`~synbench.api.TrainContext`'s).
    """

    total_steps: int
    checkpoints: tuple[int, ...]

    def __post_init__(self) -> None:
        checked = checked_schedule(self.total_steps, self.checkpoints, "Schedule")
        object.__setattr__(self, "checkpoints", checked)

    @classmethod
    def for_algorithm(cls, algorithm: Algorithm, training: Training) -> Schedule:
        """The suite's schedule, or one checkpoint at step 0 for an algorithm that does not train."""
        if not algorithm.needs_training:
            return cls(0, (0,))
        return cls(training.steps, training.schedule())


@dataclass(frozen=True)
class Cell:
    """One unit of work: an agent configuration × an algorithm × a seed.

    Attributes:
        id: stable id: label, algorithm, seed and a hash of everything that affects the numbers.
        agent: agent name; ``agent_params`` its resolved parameters; ``agent_label`` its table label.
        algorithm: algorithm name; ``hyperparameters`` its resolved hyperparameters (defaults merged).
        seed: training seed.
        schedule: the checkpoints this cell's algorithm hands out (env steps).
        settings: how each checkpoint is evaluated (the agent's window with the suite's overrides).
        performance: the agent's performance kind.
        device: torch device.
        actuators: actuator names in action order (``AgentInfo.actuator_names``; spatial-synergy labels).
        joint_pairs: the agent's named joint pairs as indices into ``actuators`` (e.g. ``gait_phase``).
        dt: seconds per env step.
        sweep: ``(parameter, value)`` if this configuration is one value of a suite's sweep, else ``None``.
        keep_models: ``training.keep_models``, which model files the run keeps (not part of the id).
        episode_steps: the env's episode length (``env.spec.max_episode_steps``), which ends every
            rollout that reaches it, or ``None`` if the env has none (not part of the id).
        evaluated: ``None`` for a cell that trains; for a cell of ``synbench evaluate``, what it evaluates
            instead (:mod:`synbench.evaluation`): ``not_trained`` (true), ``source`` (its kind and origin),
            and ``checkpoints``, one ``{step, path, sha256, bytes, step_source}`` per model file, whose
            SHA-256 the cell's id hashes, or ``controller`` (true) for an algorithm that does not train,
            which is run again.
    """

    id: str
    agent: str
    agent_label: str
    agent_params: dict[str, Any]
    algorithm: str
    hyperparameters: dict[str, Any]
    seed: int
    schedule: Schedule
    settings: EvaluationSettings
    performance: str = "distance"
    device: str = "cpu"
    actuators: tuple[str, ...] = ()
    joint_pairs: dict[str, tuple[int, int]] = field(default_factory=dict)
    dt: float | None = None
    sweep: tuple[str, Any] | None = None
    keep_models: str = "all"
    episode_steps: int | None = None
    evaluated: dict[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (the store's ``spec_json``)."""
        data = asdict(self)
        del data["schedule"]
        data["total_steps"] = self.schedule.total_steps
        data["checkpoints"] = list(self.schedule.checkpoints)
        return data


def _label(name: str, params: Mapping[str, Any], given: Mapping[str, Any]) -> str:
    if not given:
        return name
    return name + "(" + ",".join(f"{k}={params[k]}" for k in sorted(given)) + ")"


def _cell_id(label: str, algorithm: str, seed: int, payload: Mapping[str, Any]) -> str:
    digest = hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:10]
    safe = "".join(ch if ch.isalnum() or ch in "-_.=" else "_" for ch in label)
    return f"{safe}-{algorithm}-s{seed}-{digest}"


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


def agent_configurations(suite: Suite) -> list[AgentConfiguration]:
    """Every agent entry and sweep value, in suite order."""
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
        for value in entry.sweep.values:
            params = {**entry.params, entry.sweep.param: value}
            label = f"{entry.label}[{entry.sweep.param}={value}]" if entry.label else None
            sweep = (entry.sweep.param, value)
            configs.append(AgentConfiguration(entry.name, label, params, sweep, training, index, evaluation))
    return configs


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
    )


def variability_setting(evaluation: Evaluation) -> Variability:
    """The typed :class:`~synbench.variability.Variability` of a validated ``[evaluation]`` table."""
    table = evaluation.variability
    return Variability(kind=table.kind, std=getattr(table, "std", None), scale=getattr(table, "scale", None))


ADDED_EVALUATION_KEYS = {
    "degenerate_spread": 1e-3,
    "batched_rollouts": False,
    "variability": {"kind": "none"},
}
"""``[evaluation]`` keys added after synbench 0.1.0, with their defaults: they enter a cell's id only when a
suite sets them to another value, so the ids (and stored results) of existing suites stay valid."""


def id_evaluation_table(evaluation: Evaluation) -> dict[str, Any]:
    """The ``[evaluation]`` table as a cell id hashes it (see :data:`ADDED_EVALUATION_KEYS`)."""
    table = evaluation.model_dump()
    for key, default in ADDED_EVALUATION_KEYS.items():
        if table.get(key) == default:
            del table[key]
    return table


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
    source = suite.source
    chosen = _chosen_algorithms(suite, plugins, algorithms)
    hyperparameters = {name: _resolve_hyperparameters(plugins, suite, name) for name in chosen}
    schedules: dict[tuple[str, Training], Schedule] = {}

    def schedule_for(name: str, training: Training, where: str) -> Schedule:
        if (name, training) not in schedules:
            algorithm = plugins.algorithms.get(name)
            _check_schedule(algorithm, suite, name, hyperparameters[name], training, where)
            schedules[name, training] = Schedule.for_algorithm(algorithm, training)
        return schedules[name, training]

    for name in chosen:
        schedule_for(name, suite.training, "training")
    for position, metric in enumerate(suite.metrics):
        try:
            plugins.metrics.get(metric)
        except UnknownNameError as exc:
            raise SuiteError(f"{source}: metrics[{position}]: {exc}") from None
    configurations = agent_configurations(suite)
    count = len(configurations) * len(chosen) * len(suite.seed_list())
    if count > MAX_CELLS:
        raise SuiteError(
            f"{source}: the suite expands into {count:,} cells ({len(configurations)} agent configurations "
            f"× {len(chosen)} algorithms × {len(suite.seed_list())} seeds), more than {MAX_CELLS:,}; use "
            "fewer seeds or sweep values, or split the suite"
        )
    labels: dict[str, tuple[str, tuple[Any, ...]]] = {}
    # the id hashes the suite's own tables, so ids stay stable however the settings are represented
    # (an entry's own variability is hashed as part of its evaluation table)
    cells = []
    for config in configurations:
        agent_name, label, given = config.name, config.label, config.params
        training = config.training or suite.training
        evaluation = config.evaluation or suite.evaluation
        evaluation_table = id_evaluation_table(evaluation)
        where = f"{source}: agents[{config.entry}] ('{agent_name}')"
        agent, params, info, settings = configure_agent(
            plugins, evaluation, agent_name, given, where, f"{source}: agents[{config.entry}].name"
        )
        label = label or _label(agent_name, params, given)
        _check_unique(config, label, params, training, labels, source)
        _check_sampling(plugins, chosen, settings, source)
        episode_steps, pairs = check_configuration(plugins, chosen, agent, info, params, settings, where)
        for algo_name in chosen:
            hyper = hyperparameters[algo_name]
            id_hyper = id_hyperparameters(plugins.algorithms.get(algo_name), hyper)
            schedule = schedule_for(algo_name, training, f"agents[{config.entry}].training")
            for seed in suite.seed_list():
                # an entry without its own training hashes exactly what it always did (the suite's)
                payload = {
                    "agent": agent_name,
                    "params": params,
                    "algorithm": algo_name,
                    "hyper": id_hyper,
                    "seed": seed,
                    "steps": training.steps,
                    "schedule": training.schedule(),
                    "evaluation": evaluation_table,
                    "device": training.device,
                }
                cells.append(
                    Cell(
                        id=_cell_id(label, algo_name, seed, payload),
                        agent=agent_name,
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
                    )
                )
    return cells


def configure_agent(
    plugins: Plugins,
    evaluation: Evaluation,
    agent_name: str,
    given: Mapping[str, Any],
    where: str,
    name_where: str,
) -> tuple[Any, dict[str, Any], AgentInfo, EvaluationSettings]:
    """Resolve one agent configuration: the agent, its parameters, its info and its evaluation settings.

    Args:
        plugins: the loaded plugins.
        evaluation: the suite's validated ``[evaluation]``.
        agent_name: the registered agent.
        given: the parameters the suite (or ``synbench evaluate``) gives.
        where: the configuration's location in messages (e.g. ``suite.toml: agents[0] ('arm3d')``).
        name_where: the location of the agent's name, for an unknown name.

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
        raise SuiteError(_located(str(exc), where, agent_name)) from None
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
) -> tuple[int | None, dict[str, tuple[int, int]]]:
    """Build one env: every algorithm can drive it and its episodes reach the window.

    Returns:
        The env's episode length (:func:`episode_limit`) and the agent's joint pairs as action indices.

    Raises:
        SuiteError: an algorithm that cannot drive the agent, or episodes too short for the window.
    """
    names = list(info.joint_names)
    pairs = {key: (names.index(a), names.index(b)) for key, (a, b) in info.joint_pairs.items()}
    return _check_env(plugins, algorithms, agent, info, params, settings, where), pairs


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
    key = (config.name, json.dumps(params, sort_keys=True, default=str), training)
    if label in labels:
        first, first_key = labels[label]
        if first_key == key and config.sweep is not None and first == where:
            raise SuiteError(
                f"{source}: agents[{config.entry}].sweep.values: the value {config.sweep[1]!r} is given "
                "twice, so both would be the same cells; remove one of them"
            )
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
        raise SuiteError(f"{suite.source}: algorithms.{algo_name}.hyperparameters: {exc}") from None


def _check_schedule(
    algorithm: Algorithm,
    suite: Suite,
    algo_name: str,
    hyper: dict[str, Any],
    training: Training,
    where: str = "training",
) -> None:
    """Ask an algorithm that has constraints on the schedule (e.g. PPO iterations) whether it fits."""
    problem = getattr(algorithm, "schedule_problem", None)
    if problem is None or not algorithm.needs_training:
        return
    reason = problem(training.schedule(), hyper)
    if reason:
        raise SuiteError(
            f"{suite.source}: {where}: algorithm '{algo_name}' cannot checkpoint on this schedule: {reason}"
        )


def _located(message: str, where: str, agent_name: str) -> str:
    """An agent's parameter error prefixed with its suite location, naming the agent once.

    ``resolve_parameters`` was given ``where`` as the owner; an agent's own ``info`` names itself
    (``agent 'x': ...``), which the location already does.
    """
    if message.startswith(where):
        return message
    own = f"agent '{agent_name}': "
    return f"{where}: {message[len(own) :] if message.startswith(own) else message}"


def id_hyperparameters(algorithm: Any, hyperparameters: Mapping[str, Any]) -> dict[str, Any]:
    """The resolved hyperparameters as a cell id hashes them.

    An algorithm may declare ``added_hyperparameters``: hyperparameters added after results were stored,
    with their defaults. At those values they are left out of the id (as :data:`ADDED_EVALUATION_KEYS`),
    so that existing suites keep their cell ids and stored results.
    """
    added = dict(getattr(algorithm, "added_hyperparameters", None) or {})
    return {
        key: value
        for key, value in hyperparameters.items()
        if not (key in added and type(value) is type(added[key]) and value == added[key])
    }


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
) -> int | None:
    """Build one env: every algorithm must be able to drive it, and its episodes must reach the window.

    Returns:
        The env's episode length (:func:`episode_limit`).
    """
    env = agent.make_env(params)
    try:
        limit = episode_limit(env)
        for algo_name in chosen:
            reason = plugins.algorithms.get(algo_name).incompatibility(info, env)
            if reason:
                raise SuiteError(f"{where}: algorithm '{algo_name}' cannot drive this agent: {reason}")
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
