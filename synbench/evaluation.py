"""``synbench evaluate``: checkpoints trained elsewhere (or kept by a synbench run) evaluated like ``run``'s.

The Python API behind the command: :func:`plan_evaluation` finds the runs behind its inputs
(:mod:`synbench.model_sources`), chooses each run's agent configuration, algorithm and seed, loads every
model file once through its algorithm's ``load_policy`` (so that an unreadable file is refused before
anything is written) and returns a :class:`~synbench.runner.RunPlan` whose cells carry their model files
(``Cell.evaluated``). :func:`synbench.runner.execute` then runs them exactly as it runs trained cells:
the same collector, metrics and store schema, a checkpoint per model file in training order
(:class:`synbench.cell_runner.CellRunner`).

An evaluated cell's id hashes what it measures: the agent configuration, the algorithm and its
hyperparameters, the seed, the ``[evaluation]`` table and the SHA-256 of every model file, so it never
collides with a trained cell, nor with an evaluation under other settings.
"""

from __future__ import annotations

import copy
import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from synbench.cells import (
    Cell,
    Schedule,
    _cell_id,
    check_configuration,
    configure_agent,
    id_evaluation_table,
    id_hyperparameters,
)
from synbench.errors import InvalidParameterError, SynbenchError, UnknownNameError
from synbench.model_files import load_checked, sha256_of
from synbench.model_sources import SourceRun, find_runs, step_from_name
from synbench.plugins import Plugins, create_plugin_manager
from synbench.runner import RunPlan
from synbench.store import Store, check_output_dir
from synbench.suite import MAX_SEED, Suite, load_suite, parse_suite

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


def _merged(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """``override`` over ``base``, table by table.

    A table with a ``kind`` (``evaluation.variability``) replaces the one it overrides whole, since its
    other keys depend on its kind (``std`` for motor noise, ``scale`` for policy sampling, none for none).
    """
    merged = copy.deepcopy(dict(base))
    for key, value in override.items():
        tagged = isinstance(value, Mapping) and "kind" in value
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping) and not tagged:
            merged[key] = _merged(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


# --------------------------------------------------------------------------------------------------
# The plan
# --------------------------------------------------------------------------------------------------
@dataclass
class _Configured:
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


def plan_evaluation(
    inputs: Sequence[Path], options: EvaluateOptions, plugins: Plugins | None = None
) -> RunPlan:
    """Find, check and load every checkpoint behind ``inputs``; plan their evaluation. Nothing is written.

    Raises:
        SynbenchError: a bad path, an unreadable or unloadable model file, a checkpoint without a known step,
            an unknown agent, algorithm or setting, or a results directory that cannot be written (each one
            line; nothing is written).
    """
    plugins = plugins or create_plugin_manager()
    if not inputs:
        raise SynbenchError("synbench evaluate: give at least one input (model files, directories or stores)")
    if options.step is not None and (len(inputs) != 1 or not Path(inputs[0]).is_file()):
        raise SynbenchError(
            "--step: give it with exactly one model file (other checkpoints carry their step)"
        )
    settings = parse_settings(options.sets)
    suite_file = load_suite(options.suite, options.profile) if options.suite is not None else None
    runs = find_runs(inputs, lambda name: _suffixes(plugins, name))
    out = Path(options.out) if options.out is not None else Path("results") / options.name
    _refuse_overwriting_inputs(out, runs)
    configured = [_configure(run, options, settings, suite_file, plugins) for run in runs]
    configured = [c for c in configured if c is not None]
    if not configured and any(r.kind == "synbench store" for r in runs):
        raise SynbenchError(
            "synbench evaluate: the stores given kept no model files of cells that train; run the suite with "
            "--keep-models all (or last) to keep them"
        )
    if not configured:
        raise SynbenchError(
            "synbench evaluate: no checkpoint to evaluate in the inputs (see the notes above)"
        )
    _assign_seeds(configured)
    suite = _evaluation_suite(configured, options, settings, suite_file, runs)
    cells = [_cell(c, suite, plugins, options) for c in configured]
    done: set[str] = set()
    if out.exists() and not out.is_dir():
        check_output_dir(out)
    if (out / "synbench.db").exists():
        store = Store.open(out)
        try:
            if not options.force:
                done = {c.id for c in cells if store.cell_status(c.id) == "done"}
        finally:
            store.close()
    notes = [note for run in runs for note in run.notes]
    plan = RunPlan(
        suite,
        cells,
        out,
        [c for c in cells if c.id not in done],
        [c for c in cells if c.id in done],
        provenance={
            "evaluated": {
                "not_trained": True,
                "command": "synbench evaluate",
                "inputs": [str(Path(p)) for p in inputs],
                "notes": notes,
            }
        },
        notes=notes,
    )
    return plan


def _suffixes(plugins: Plugins, name: str | None) -> tuple[str, ...]:
    """The model file suffixes of algorithm ``name``, or of every algorithm that loads model files."""
    algorithms = [plugins.algorithms.get(name)] if name else [r.obj for r in plugins.algorithms]
    found: list[str] = []
    for algorithm in algorithms:
        if callable(getattr(algorithm, "load_policy", None)):
            found += [s for s in getattr(algorithm, "model_suffixes", ()) if s not in found]
    return tuple(found)


def _refuse_overwriting_inputs(out: Path, runs: list[SourceRun]) -> None:
    target = out.resolve()
    for run in runs:
        if run.kind == "synbench store" and run.origin.resolve() == target:
            raise SynbenchError(
                f"{out}: --out is the store being re-evaluated; write the evaluation to another directory "
                "(e.g. --out results/<name>-reevaluated)"
            )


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
    from synbench.cells import agent_configurations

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


def _configure(
    run: SourceRun,
    options: EvaluateOptions,
    settings: Mapping[str, Mapping[str, Any]],
    suite_file: Suite | None,
    plugins: Plugins,
) -> _Configured | None:
    algorithm = _algorithm_of(run, options, plugins)
    try:
        algo = plugins.algorithms.get(algorithm)
    except UnknownNameError as exc:
        raise SynbenchError(f"--algo {algorithm}: {exc}") from None
    agent, params, label = _agent_of(run, options, suite_file, plugins)
    params = _merged(params, settings["agent"])
    if run.hyperparameters is not None:
        given = dict(run.hyperparameters)
    elif suite_file is not None and algorithm in suite_file.algorithms:
        given = dict(suite_file.algorithms[algorithm].hyperparameters)
    else:
        given = {}
    given = _merged(given, settings["hyperparameters"])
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
    return _Configured(run, agent, str(label), params, algorithm, hyper, run.seed, controller)


def _assign_seeds(configured: list[_Configured]) -> None:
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


def _evaluation_suite(
    configured: list[_Configured],
    options: EvaluateOptions,
    settings: Mapping[str, Mapping[str, Any]],
    suite_file: Suite | None,
    runs: list[SourceRun],
) -> Suite:
    """The suite an evaluation records: its ``[evaluation]`` (validated as a suite's), agents, algorithms."""
    source = f"synbench evaluate ({options.suite})" if options.suite is not None else "synbench evaluate"
    if suite_file is not None:
        evaluation = suite_file.evaluation.model_dump()
        metrics = list(suite_file.metrics)
    else:
        tables = [r.evaluation for r in runs if r.evaluation is not None]
        stored = [dict(t) for t in tables]
        if any(t != stored[0] for t in stored[1:]):
            raise SynbenchError(
                "synbench evaluate: the stores given were evaluated with different [evaluation] settings; "
                "choose them with --suite FILE (and --set evaluation.KEY=VALUE)"
            )
        evaluation = stored[0] if stored else {}
        lists = [r.metrics for r in runs if r.metrics is not None]
        metrics = list(lists[0]) if lists else []
    evaluation = _merged({k: v for k, v in evaluation.items() if v is not None}, settings["evaluation"])
    # a store cell's own variability (agents_evaluation) stays its own, unless --suite or
    # --set evaluation.variability chooses one for every cell
    keep_own = suite_file is None and "variability" not in settings["evaluation"]
    agents, seen = [], {}
    for c in configured:
        own = c.run.variability if keep_own else None
        key = json.dumps([c.agent, c.params, own], sort_keys=True, default=str)
        if c.label not in seen:
            seen[c.label] = (key, c.run.origin)
            entry = {"name": c.agent, "label": c.label, "params": c.params}
            agents.append({**entry, "evaluation": {"variability": own}} if own else entry)
        elif seen[c.label][0] != key:
            raise SynbenchError(
                f"synbench evaluate: label '{c.label}' would name two agent configurations "
                f"({seen[c.label][1]} and {c.run.origin} differ in agent, parameters or variability), whose "
                "results would merge into one row; evaluate them separately or give each its own --label"
            )
    steps = max([1] + [s for c in configured for s in _steps_hint(c)])
    raw = {
        "suite": {
            "name": options.name,
            "description": "checkpoints evaluated by synbench evaluate (not trained by synbench)",
        },
        "seeds": sorted({int(c.seed) for c in configured if c.seed is not None}),
        "agents": agents,
        "algorithms": {c.algorithm: {"hyperparameters": {}} for c in configured},
        "metrics": metrics,
        "training": {"steps": steps, "checkpoints": 1},
        "evaluation": evaluation,
    }
    return parse_suite(raw, source)


def _steps_hint(c: _Configured) -> list[int]:
    return [s for s in c.run.steps.values()] + [
        s for f in c.run.files if (s := step_from_name(f)) is not None
    ]


# --------------------------------------------------------------------------------------------------
# Cells
# --------------------------------------------------------------------------------------------------
def _kept_sweep(sweep: tuple[str, Any] | None, params: dict[str, Any]) -> tuple[str, Any] | None:
    """A store cell's sweep ``(param, value)``, kept while the evaluated cell has that value of it."""
    if sweep is None or params.get(sweep[0]) != sweep[1]:
        return None
    return sweep


def _cell(c: _Configured, suite: Suite, plugins: Plugins, options: EvaluateOptions) -> Cell:
    where = f"{c.run.origin} ('{c.label}')"
    entry = next(i for i, a in enumerate(suite.agents) if a.label == c.label)
    evaluation = suite.evaluation_for(entry)
    agent, params, info, settings = configure_agent(plugins, evaluation, c.agent, c.params, where, where)
    episode_steps, pairs = check_configuration(plugins, [c.algorithm], agent, info, params, settings, where)
    algorithm = plugins.algorithms.get(c.algorithm)
    if c.controller:
        schedule, checkpoints = Schedule(0, (0,)), None
    else:
        checkpoints = _checkpoints(c, algorithm, agent, params, info, options)
        steps = tuple(cp["step"] for cp in checkpoints)
        schedule = Schedule(steps[-1], steps)
    source = {"kind": c.run.kind, "origin": str(c.run.origin), **c.run.details}
    evaluated: dict[str, Any] = {"not_trained": True, "source": source}
    if checkpoints is None:
        evaluated["controller"] = True
    else:
        evaluated["checkpoints"] = checkpoints
    payload = {
        "evaluated": [[cp["step"], cp["sha256"]] for cp in checkpoints] if checkpoints else "controller",
        "agent": c.agent,
        "params": params,
        "algorithm": c.algorithm,
        "hyper": id_hyperparameters(algorithm, c.hyperparameters),
        "seed": c.seed,
        "evaluation": id_evaluation_table(evaluation),
    }
    assert c.seed is not None
    return Cell(
        id=_cell_id(c.label, c.algorithm, c.seed, payload),
        agent=c.agent,
        agent_label=c.label,
        agent_params=params,
        algorithm=c.algorithm,
        hyperparameters=c.hyperparameters,
        seed=c.seed,
        schedule=schedule,
        settings=settings,
        performance=info.performance,
        actuators=tuple(info.actuator_names),
        joint_pairs=pairs,
        dt=info.dt,
        keep_models="none",
        episode_steps=episode_steps,
        evaluated=evaluated,
        sweep=_kept_sweep(c.run.sweep, params),  # not part of the id: the same cells as before
    )


def _checkpoints(
    c: _Configured, algorithm: Any, agent: Any, params: dict[str, Any], info: Any, options: EvaluateOptions
) -> list[dict[str, Any]]:
    """Every model file of a run loaded once, with its step; in training order, one per step."""
    env = agent.make_env(params)
    found: list[dict[str, Any]] = []
    try:
        for path in c.run.files:
            policy = load_checked(algorithm, path, info, env, c.hyperparameters)
            step, source = _step(path, policy, c.run, options)
            found.append(
                {
                    "step": step,
                    "path": str(Path(path).resolve()),
                    "sha256": sha256_of(path),
                    "bytes": Path(path).stat().st_size,
                    "step_source": source,
                }
            )
    finally:
        env.close()
    return _in_order(found, c.run)


def _step(path: Path, policy: Any, run: SourceRun, options: EvaluateOptions) -> tuple[int, str]:
    """A checkpoint's env steps and where they come from."""
    if options.step is not None:
        return int(options.step), "--step"
    if path in run.steps:
        return run.steps[path], "the synbench store"
    recorded = getattr(policy, "step", None)
    if isinstance(recorded, int) and not isinstance(recorded, bool) and recorded >= 0:
        return recorded, str(getattr(policy, "step_source", None) or "the model file")
    named = step_from_name(path)
    if named is not None:
        return named, "the file name"
    raise SynbenchError(
        f"{path}: its env steps are unknown (the file does not record them and its name is not "
        "…_<steps>_steps); rename it, or give it alone with --step N"
    )


def _in_order(found: list[dict[str, Any]], run: SourceRun) -> list[dict[str, Any]]:
    """Sort by step; a run's final model that repeats a periodic checkpoint's step is left out."""
    by_step: dict[int, dict[str, Any]] = {}
    final = str(run.final.resolve()) if run.final is not None else None
    for checkpoint in found:
        other = by_step.get(checkpoint["step"])
        if other is None:
            by_step[checkpoint["step"]] = checkpoint
            continue
        if final in (checkpoint["path"], other["path"]):
            kept = other if checkpoint["path"] == final else checkpoint
            by_step[checkpoint["step"]] = kept
            run.notes.append(
                f"{final}: left out, it is at step {checkpoint['step']} as the periodic checkpoint "
                f"{kept['path']}"
            )
            continue
        raise SynbenchError(
            f"{run.origin}: {other['path']} and {checkpoint['path']} are both at step {checkpoint['step']}; "
            "a run holds one checkpoint per step (evaluate them as separate runs)"
        )
    return [by_step[step] for step in sorted(by_step)]
