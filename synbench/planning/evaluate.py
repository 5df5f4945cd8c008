"""``synbench evaluate``: checkpoints trained elsewhere (or kept by a synbench run) evaluated like ``run``'s.

The Python API behind the command: :func:`plan_evaluation` finds the runs behind its inputs
(:mod:`synbench.model_sources`), chooses each run's agent configuration, algorithm and seed
(:mod:`synbench.planning.evaluate_inputs`), loads every model file once through its algorithm's
``load_policy`` (so that an unreadable file is refused before anything is written) and returns a
:class:`~synbench.planning.Plan` whose cells carry their model files (``Cell.evaluated``), through the one
:func:`~synbench.planning.plan_cells`. :func:`synbench.runner.execute` then runs them exactly as it runs
trained cells: the same collector, metrics and store schema, a checkpoint per model file in training order
(:class:`synbench.execution.cell_runner.CellRunner`).

An evaluated cell's id hashes what it measures: the agent configuration, the algorithm and its
hyperparameters, the seed, the ``[evaluation]`` table and the SHA-256 of every model file, so it never
collides with a trained cell, nor with an evaluation under other settings.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from synbench.config.overlay import overlay
from synbench.config.suite import Suite, load_suite, parse_suite
from synbench.config.toml_values import same_value
from synbench.errors import SynbenchError
from synbench.execution.cell import (
    Cell,
    Schedule,
    cell_id,
    evaluation_payload,
    id_hyperparameters,
    id_parameters,
)
from synbench.execution.cells import check_configuration, configure_agent
from synbench.model_files import load_checked, sha256_of
from synbench.model_sources import SourceRun, find_runs, step_from_name
from synbench.planning.evaluate_inputs import (
    Configured,
    EvaluateOptions,
    assign_seeds,
    configure,
    parse_settings,
    suffixes,
)
from synbench.planning.plan import Plan, plan_cells
from synbench.plugins import Plugins, create_plugin_manager

__all__ = ["EvaluateOptions", "parse_settings", "plan_evaluation"]


def plan_evaluation(
    inputs: Sequence[Path],
    options: EvaluateOptions,
    plugins: Plugins | None = None,
    checked: dict[str, dict[str, Any]] | None = None,
) -> Plan:
    """Find, check and load every checkpoint behind ``inputs``; plan their evaluation. Nothing is written.

    ``checked``: model files already loaded and checked by an earlier plan of this process (``synbench
    robustness`` plans one evaluation per protocol of the same models), filled in here; a file found in
    it is not loaded again.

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
    runs = find_runs(inputs, lambda name: suffixes(plugins, name))
    out = Path(options.out) if options.out is not None else Path("results") / options.name
    _refuse_overwriting_inputs(out, runs)
    configured = [configure(run, options, settings, suite_file, plugins) for run in runs]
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
    assign_seeds(configured)
    suite = _evaluation_suite(configured, options, settings, suite_file, runs)
    checked = {} if checked is None else checked
    cells = [_cell(c, suite, plugins, options, checked) for c in configured]
    notes = [note for run in runs for note in run.notes]
    provenance = {
        "evaluated": {
            "not_trained": True,
            "command": "synbench evaluate",
            "inputs": [str(Path(p)) for p in inputs],
            "notes": notes,
        }
    }
    return plan_cells(
        suite, cells, out, force=options.force, kind="evaluate", provenance=provenance, notes=notes
    )


def _refuse_overwriting_inputs(out: Path, runs: list[SourceRun]) -> None:
    target = out.resolve()
    for run in runs:
        if run.kind == "synbench store" and run.origin.resolve() == target:
            raise SynbenchError(
                f"{out}: --out is the store being re-evaluated; write the evaluation to another directory "
                "(e.g. --out results/<name>-reevaluated)"
            )


def _evaluation_suite(
    configured: list[Configured],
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
    evaluation = overlay(
        {k: v for k, v in evaluation.items() if v is not None}, settings["evaluation"], "evaluation"
    )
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


def _steps_hint(c: Configured) -> list[int]:
    return [s for s in c.run.steps.values()] + [
        s for f in c.run.files if (s := step_from_name(f)) is not None
    ]


# --------------------------------------------------------------------------------------------------
# Cells
# --------------------------------------------------------------------------------------------------
def _kept_sweep(
    sweep: tuple[str, Any] | None, params: dict[str, Any], algorithm: str, hyperparameters: dict[str, Any]
) -> tuple[str, Any] | None:
    """A store cell's sweep ``(param, value)``, kept while the evaluated cell has that value of it.

    ``param`` is an agent parameter, or a swept hyperparameter ``<algorithm>.<name>`` (kept while the
    evaluated cell is that algorithm's, with that value). Values compare as settings
    (:func:`~synbench.config.toml_values.same_value`: ``100`` is ``100.0``, a tuple its list).
    """
    if sweep is None:
        return None
    if sweep[0] in params:
        return sweep if same_value(params[sweep[0]], sweep[1]) else None
    owner, dot, name = str(sweep[0]).partition(".")
    if dot and owner == algorithm and name in hyperparameters and same_value(hyperparameters[name], sweep[1]):
        return sweep
    return None


def _cell(
    c: Configured,
    suite: Suite,
    plugins: Plugins,
    options: EvaluateOptions,
    checked: dict[str, dict[str, Any]],
) -> Cell:
    where = f"{c.run.origin} ('{c.label}')"
    entry = next(i for i, a in enumerate(suite.agents) if a.label == c.label)
    evaluation = suite.evaluation_for(entry)
    agent, params, info, settings = configure_agent(plugins, evaluation, c.agent, c.params, where, where)
    episode_steps, pairs = check_configuration(plugins, [c.algorithm], agent, info, params, settings, where)
    algorithm = plugins.algorithms.get(c.algorithm)
    if c.controller:
        schedule, checkpoints = Schedule(0, (0,)), None
    else:
        checkpoints = _checkpoints(c, algorithm, agent, params, info, options, checked)
        steps = tuple(cp["step"] for cp in checkpoints)
        schedule = Schedule(steps[-1], steps)
    source = {"kind": c.run.kind, "origin": str(c.run.origin), **c.run.details}
    evaluated: dict[str, Any] = {"not_trained": True, "source": source}
    if checkpoints is None:
        evaluated["controller"] = True
    else:
        evaluated["checkpoints"] = checkpoints
    assert c.seed is not None
    payload = evaluation_payload(  # hashed as synbench run's cells hash them (synbench.execution.cells)
        c.agent,
        id_parameters(agent, params),
        c.algorithm,
        id_hyperparameters(algorithm, c.hyperparameters),
        c.seed,
        evaluation,
        checkpoints,
    )
    return Cell(
        id=cell_id(c.label, c.algorithm, c.seed, payload),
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
        posture_joints=info.posture_indices,
        # not part of the id: the same cells as before
        sweep=_kept_sweep(c.run.sweep, params, c.algorithm, dict(c.hyperparameters)),
    )


def _checkpoints(
    c: Configured,
    algorithm: Any,
    agent: Any,
    params: dict[str, Any],
    info: Any,
    options: EvaluateOptions,
    checked: dict[str, dict[str, Any]],
) -> list[dict[str, Any]]:
    """Every model file of a run loaded once, with its step; in training order, one per step.

    ``checked``: what an earlier plan found of a file (keyed by all that decides it), taken as found.
    """
    env: Any = None
    found: list[dict[str, Any]] = []
    try:
        for path in c.run.files:
            decides = [str(Path(path).resolve()), c.algorithm, params, c.hyperparameters, options.step]
            key = json.dumps([*decides, c.run.steps.get(path)], sort_keys=True, default=str)
            if key not in checked:
                env = agent.make_env(params) if env is None else env
                policy = load_checked(algorithm, path, info, env, c.hyperparameters)
                step, source = _step(path, policy, c.run, options)
                checked[key] = {
                    "step": step,
                    "path": str(Path(path).resolve()),
                    "sha256": sha256_of(path),
                    "bytes": Path(path).stat().st_size,
                    "step_source": source,
                }
            found.append(dict(checked[key]))
    finally:
        if env is not None:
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
