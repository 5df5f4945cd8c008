"""One cell: train → checkpoints → rollouts → metrics → store; and a suite's expansion into cells.

The evaluator imports only the core (api, store, metrics, ...) and reaches agents and algorithms
through the plugin registries; it never imports torch, mujoco or a plugin.
"""

from __future__ import annotations

import hashlib
import json
import time
import traceback
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from synbench.api import (
    REQUIRED_SIGNALS,
    SIGNALS_KEY,
    AgentInfo,
    EvaluationSettings,
    Policy,
    TrainContext,
    WindowSpec,
    resolve_parameters,
)
from synbench.errors import InvalidParameterError, SuiteError, SynbenchError
from synbench.metrics import synergy
from synbench.plugins import Plugins, load_plugins
from synbench.rollout import RolloutBatch
from synbench.store import CheckpointRecord, Store
from synbench.suite import Suite


# --------------------------------------------------------------------------------------------------
# Suite → cells
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Cell:
    """One unit of work: an agent configuration × an algorithm × a seed.

    Attributes:
        id: stable id: label, algorithm, seed and a hash of everything that affects the numbers.
        agent: agent name; ``agent_params`` its resolved parameters; ``agent_label`` its table label.
        algorithm: algorithm name; ``hyperparameters`` its resolved hyperparameters (defaults merged).
        seed: training seed.
        total_steps: training budget in env steps; ``checkpoints`` the schedule (env steps).
        evaluation: the suite's evaluation table (as a dict).
        device: torch device.
    """

    id: str
    agent: str
    agent_label: str
    agent_params: dict[str, Any]
    algorithm: str
    hyperparameters: dict[str, Any]
    seed: int
    total_steps: int
    checkpoints: tuple[int, ...]
    evaluation: dict[str, Any]
    device: str = "cpu"
    performance: str = "distance"

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        data = asdict(self)
        data["checkpoints"] = list(self.checkpoints)
        return data


def _label(name: str, params: Mapping[str, Any], given: Mapping[str, Any]) -> str:
    if not given:
        return name
    return name + "(" + ",".join(f"{k}={params[k]}" for k in sorted(given)) + ")"


def _cell_id(label: str, algorithm: str, seed: int, payload: Mapping[str, Any]) -> str:
    digest = hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:10]
    safe = "".join(ch if ch.isalnum() or ch in "-_.=" else "_" for ch in label)
    return f"{safe}-{algorithm}-s{seed}-{digest}"


def agent_configurations(suite: Suite) -> list[tuple[str, str, dict[str, Any]]]:
    """(agent name, label, given params) for every agent entry and sweep value, in suite order."""
    configs = []
    for entry in suite.agents:
        if entry.sweep is None:
            configs.append((entry.name, entry.label, dict(entry.params)))
            continue
        for value in entry.sweep.values:
            params = {**entry.params, entry.sweep.param: value}
            label = f"{entry.label}[{entry.sweep.param}={value}]" if entry.label else None
            configs.append((entry.name, label, params))
    return configs


def expand_cells(suite: Suite, plugins: Plugins, algorithms: list[str] | None = None) -> list[Cell]:
    """Resolve names and parameters against the plugins and expand the suite into cells.

    Args:
        suite: a validated suite (profile applied).
        plugins: the loaded plugins.
        algorithms: restrict to these algorithm names (``--algo``); each must be in the suite.

    Raises:
        SynbenchError: for unknown names, invalid parameters or an algorithm that cannot drive an agent.
    """
    source = f"suite '{suite.suite.name}'"
    chosen = list(suite.algorithms) if not algorithms else list(dict.fromkeys(algorithms))
    for name in chosen:
        if name not in suite.algorithms:
            plugins.algorithms.get(name)  # unknown everywhere: "did you mean" from the registry
            raise SuiteError(
                f"{source}: algorithm '{name}' is not listed in the suite's [algorithms]; it lists "
                f"{', '.join(suite.algorithms)}. Add [algorithms.{name}] to the suite file to run it."
            )
    for name in suite.algorithms:
        plugins.algorithms.get(name)
    hyperparameters = {name: _resolve_hyperparameters(plugins, suite, name) for name in chosen}
    for name, hyper in hyperparameters.items():
        _check_schedule(plugins, suite, name, hyper)
    for metric in suite.metrics:
        plugins.metrics.get(metric)
    evaluation = suite.evaluation.model_dump()
    cells = []
    for index, (agent_name, label, given) in enumerate(agent_configurations(suite)):
        agent = plugins.agents.get(agent_name)
        where = f"{source}: agents[{index}] ('{agent_name}')"
        try:
            params = resolve_parameters(agent.parameters(), given, where)
            info = agent.info(params)  # may refuse a combination of individually valid values
        except InvalidParameterError as exc:
            message = str(exc)
            raise SuiteError(message if message.startswith(where) else f"{where}: {message}") from None
        _check_window(suite, info, where)
        label = label or _label(agent_name, params, given)
        for algo_name in chosen:
            _check_compatible(plugins, algo_name, agent, info, params, where)
            hyper = hyperparameters[algo_name]
            for seed in suite.seed_list():
                payload = {
                    "agent": agent_name,
                    "params": params,
                    "algorithm": algo_name,
                    "hyper": hyper,
                    "seed": seed,
                    "steps": suite.training.steps,
                    "schedule": suite.training.schedule(),
                    "evaluation": evaluation,
                    "device": suite.training.device,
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
                        total_steps=suite.training.steps,
                        checkpoints=suite.training.schedule(),
                        evaluation=evaluation,
                        device=suite.training.device,
                        performance=info.performance,
                    )
                )
    return cells


def _resolve_hyperparameters(plugins: Plugins, suite: Suite, algo_name: str) -> dict[str, Any]:
    given = suite.algorithms[algo_name].hyperparameters
    try:
        return plugins.algorithms.get(algo_name).resolve_hyperparameters(given)
    except InvalidParameterError as exc:
        raise SuiteError(
            f"suite '{suite.suite.name}': algorithms.{algo_name}.hyperparameters: {exc}"
        ) from None


def _check_schedule(plugins: Plugins, suite: Suite, algo_name: str, hyper: dict[str, Any]) -> None:
    """Ask an algorithm that has constraints on the schedule (e.g. PPO iterations) whether it fits."""
    algorithm = plugins.algorithms.get(algo_name)
    problem = getattr(algorithm, "schedule_problem", None)
    if problem is None or not algorithm.needs_training:
        return
    reason = problem(suite.training.schedule(), hyper)
    if reason:
        raise SuiteError(
            f"suite '{suite.suite.name}': training: algorithm '{algo_name}' cannot checkpoint on "
            f"this schedule: {reason}"
        )


def _check_compatible(
    plugins: Plugins, algo_name: str, agent: Any, info: AgentInfo, params: dict[str, Any], where: str
) -> None:
    algorithm = plugins.algorithms.get(algo_name)
    env = agent.make_env(params)
    try:
        reason = algorithm.incompatibility(info, env)
    finally:
        env.close()
    if reason:
        raise SuiteError(f"{where}: algorithm '{algo_name}' cannot drive this agent: {reason}")


def _check_window(suite: Suite, info: AgentInfo, where: str) -> None:
    window = effective_window(info.window, suite.evaluation.model_dump())
    steps = suite.evaluation.steps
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


def effective_window(agent_window: WindowSpec, evaluation: Mapping[str, Any]) -> WindowSpec:
    """The agent's window with the suite's ``evaluation.window`` overrides applied."""
    override = {k: v for k, v in (evaluation.get("window") or {}).items() if v is not None}
    return replace(agent_window, **override)


def settings_for(cell: Cell, info: AgentInfo) -> EvaluationSettings:
    """The evaluation settings of one cell."""
    ev = cell.evaluation
    return EvaluationSettings(
        rollouts=ev["rollouts"],
        steps=ev["steps"],
        components=ev["components"] or ev["rollouts"] - 1,
        variant=ev["variant"],
        rule=ev["rule"],
        signal=ev["signal"],
        align=ev["align"],
        window=effective_window(info.window, ev),
        static_distance=ev["static_distance"],
        static_signal_std=ev["static_signal_std"],
        exclude_flagged=ev["exclude_flagged"],
        energy_measure=ev.get("energy_measure", "energy"),
    )


# --------------------------------------------------------------------------------------------------
# Rollouts
# --------------------------------------------------------------------------------------------------
class RolloutCollector:
    """Collects R deterministic rollouts of T steps on its own env, seeded independently of training.

    Args:
        env: the evaluation env (never used for training).
        rollouts: R.
        steps: T.
        seed: rollout r resets with seed ``seed + r``, so every checkpoint sees the same start states.
        dt: seconds per env step.
    """

    def __init__(self, env: Any, rollouts: int, steps: int, seed: int, dt: float) -> None:
        self.env, self.rollouts, self.steps, self.seed, self.dt = env, rollouts, steps, seed, dt

    def collect(self, policy: Policy) -> RolloutBatch:
        """Run the rollouts; if any terminates early, all are cut to the shortest length."""
        records = [self._one(policy, self.seed + r) for r in range(self.rollouts)]
        shortest = min(len(rec["reward"]) for rec in records)
        if shortest < 2:
            raise SynbenchError(
                f"evaluation rollouts terminated after {shortest} step(s); synergy metrics "
                f"need rollouts of at least 2 steps"
            )
        stacked = {
            key: np.stack([np.asarray(rec[key][: shortest + (key == "qpos")]) for rec in records])
            for key in records[0]
        }
        return RolloutBatch(dt=self.dt, **stacked)

    def _one(self, policy: Policy, seed: int) -> dict[str, list[Any]]:
        obs, reset_info = self.env.reset(seed=seed)
        observe = getattr(policy, "observe_env", None)
        if observe is not None:  # a model-based controller reads the plant's state (see api.Policy)
            observe(self.env)
        record: dict[str, list[Any]] = {k: [] for k in ("action", "reward", *REQUIRED_SIGNALS)}
        reset_qpos = reset_info.get(SIGNALS_KEY, {}).get("qpos")
        optional: dict[str, list[Any]] = {}
        for _ in range(self.steps):
            action = np.asarray(policy.act(obs), dtype=float)
            obs, reward, terminated, _truncated, info = self.env.step(action)
            signals = info[SIGNALS_KEY]
            if not record["qpos"]:  # index 0 is the reset state (or the first state, if not reported)
                record["qpos"].append(signals["qpos"] if reset_qpos is None else reset_qpos)
            record["action"].append(action)
            record["reward"].append(float(reward))
            for key in REQUIRED_SIGNALS:
                record[key].append(signals[key])
            for key in ("task_error", "contacts"):
                if key in signals:
                    optional.setdefault(key, []).append(signals[key])
            if terminated:
                break
        record.update(optional)
        return record


# --------------------------------------------------------------------------------------------------
# Per-checkpoint analysis
# --------------------------------------------------------------------------------------------------
@dataclass
class CheckpointAnalysis:
    """Synergy analysis of one checkpoint: window, areas, curves and the near-static flag."""

    window: tuple[int, int]
    metrics: dict[str, float | None] = field(default_factory=dict)
    curves: dict[str, list[float]] = field(default_factory=dict)
    flag_reason: str | None = None


def analyse_synergy(batch: RolloutBatch, info: AgentInfo, settings: EvaluationSettings) -> CheckpointAnalysis:
    """Window, spatiotemporal and spatial synergy of one checkpoint, and whether it is near-static.

    A checkpoint is flagged when rollout 0 of a running task covers less than ``static_distance``
    metres, or when the windowed source signal barely moves (mean over joints and rollouts of the
    temporal standard deviation below ``static_signal_std``): a flat signal is trivially easy to
    reconstruct and scores a misleadingly high synergy level (thesis §5.3).
    """
    window = settings.window
    signal = batch.signal(settings.signal)
    if window.kind == "distance":
        start, length = synergy.distance_window(
            batch.forward_velocity[0], batch.dt, window.start, float(window.distance)
        )
    else:
        start, length = synergy.fixed_window(batch.n_steps, window.start, int(window.length))
    analysis = CheckpointAnalysis(window=(start, length))
    reasons = []
    travelled = float(np.sum(batch.forward_velocity[0]) * batch.dt)
    if window.kind == "distance" and abs(travelled) < settings.static_distance:
        reasons.append(f"rollout 0 travelled {travelled:.3g} m < {settings.static_distance:g} m")
    spread = float(signal[:, start : start + length].std(axis=1).mean())
    if spread < settings.static_signal_std:
        reasons.append(f"signal std {spread:.3g} < {settings.static_signal_std:g}")
    analysis.flag_reason = "; ".join(reasons) or None
    components = min(settings.components, batch.n_rollouts)
    try:
        st = synergy.spatiotemporal_synergy(
            signal, start, length, components, settings.variant, settings.rule, settings.align
        )
        analysis.metrics["sa"] = st.area
        analysis.curves["spatiotemporal_r2"] = st.r2.tolist()
    except ValueError as exc:  # zero-variance signal: undefined, recorded as missing and flagged
        analysis.metrics["sa"] = None
        analysis.flag_reason = analysis.flag_reason or f"synergy undefined: {exc}"
    try:
        sp = synergy.spatial_synergy(signal, start, length, settings.rule, settings.align)
        analysis.metrics["spatial_sa"] = sp.area
        analysis.curves["spatial_r2"] = sp.r2.tolist()
        analysis.curves["spatial_loadings"] = sp.loadings.tolist()
    except ValueError:
        analysis.metrics["spatial_sa"] = None
    analysis.metrics["window_length"] = float(length)
    return analysis


RUN_LEVEL_FINALS = (
    "joint_correlation",
    "gait_phase",
    "performance",
    "performance_energy",
    "energy",
    "energy_ref",
    "energy_index",
    "ee_index",
    "return",
    "spatial_sa",
)


def run_level_metrics(checkpoints: list[dict[str, Any]], exclude_flagged: bool) -> dict[str, float | None]:
    """FSA, DSA, SEA and the final checkpoint's metrics of one cell.

    Args:
        checkpoints: the cell's checkpoints in training order, as :meth:`Store.checkpoints` returns.
        exclude_flagged: leave flagged checkpoints out of FSA/DSA/SEA.
    """
    used = [c for c in checkpoints if not (exclude_flagged and c["flagged"])]
    areas = np.array([c["metrics"].get("sa") for c in used if c["metrics"].get("sa") is not None], float)
    result: dict[str, float | None] = {"fsa": None, "dsa": None, "sea": None}
    if areas.size:
        summary = synergy.run_areas(areas)
        result.update(fsa=summary.fsa, dsa=summary.dsa, sea=summary.sea)
    final = checkpoints[-1]["metrics"] if checkpoints else {}
    for name in RUN_LEVEL_FINALS:
        result[name] = final.get(name)
    result["flagged_checkpoints"] = float(sum(c["flagged"] for c in checkpoints))
    return result


# --------------------------------------------------------------------------------------------------
# One cell
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CellJob:
    """What a (possibly remote) worker needs to run one cell."""

    cell: Cell
    store_root: str
    metric_names: tuple[str, ...]
    num_threads: int
    save_models: bool = True


@dataclass(frozen=True)
class CellOutcome:
    """The result of running one cell; ``error`` is the message of a user error, or the traceback of a bug."""

    cell_id: str
    status: str
    error: str | None = None
    seconds: float = 0.0


def run_cell_job(job: CellJob) -> CellOutcome:
    """Entry point of a worker: run one cell and store its results (never raises for a failed cell)."""
    started = time.perf_counter()
    store = Store.create(Path(job.store_root))
    try:
        CellRunner(job, store, load_plugins()).run()
        return CellOutcome(job.cell.id, "done", seconds=time.perf_counter() - started)
    except KeyboardInterrupt:
        raise
    except Exception as exc:
        text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        detail = text if isinstance(exc, SynbenchError) else traceback.format_exc()
        store.fail_cell(job.cell.id, detail)
        return CellOutcome(job.cell.id, "failed", detail, time.perf_counter() - started)
    finally:
        store.close()


class CellRunner:
    """Trains one cell and evaluates every checkpoint into the store."""

    def __init__(self, job: CellJob, store: Store, plugins: Plugins) -> None:
        self.job, self.store, self.plugins = job, store, plugins
        cell = job.cell
        self.agent = plugins.agents.get(cell.agent)
        self.algorithm = plugins.algorithms.get(cell.algorithm)
        self.info = self.agent.info(cell.agent_params)
        self.settings = settings_for(cell, self.info)
        self.metrics = [plugins.metrics.get(name) for name in job.metric_names]
        self.eval_seconds = 0.0
        self.steps_seen: list[int] = []

    def run(self) -> None:
        """Train, evaluating at each checkpoint; then write the run-level metrics."""
        cell = self.job.cell
        self.store.begin_cell(cell.id)
        eval_env = self.agent.make_env(cell.agent_params)
        seed = cell.evaluation["seed"] + 1000 * cell.seed
        self.collector = RolloutCollector(
            eval_env, self.settings.rollouts, self.settings.steps, seed, self.info.dt
        )
        workdir = self.store.cell_dir(cell.id) / "scratch"
        workdir.mkdir(parents=True, exist_ok=True)
        checkpoints = cell.checkpoints if self.algorithm.needs_training else (0,)
        context = TrainContext(
            make_env=lambda: self.agent.make_env(cell.agent_params),
            agent=self.info,
            total_steps=cell.total_steps if self.algorithm.needs_training else 0,
            checkpoints=checkpoints,
            seed=cell.seed,
            hyperparameters=dict(cell.hyperparameters),
            workdir=workdir,
            num_threads=self.job.num_threads,
            on_checkpoint=self.on_checkpoint,
            device=cell.device,
        )
        started = time.perf_counter()
        try:
            self.algorithm.train(context)
        finally:
            eval_env.close()
        if self.steps_seen != list(checkpoints):
            raise SynbenchError(
                f"algorithm '{cell.algorithm}' called back at env steps {self.steps_seen}, but the "
                f"schedule asked for {list(checkpoints)}"
            )
        total = time.perf_counter() - started
        finals = run_level_metrics(self.store.checkpoints(cell.id), self.settings.exclude_flagged)
        self.store.finish_cell(cell.id, finals, total - self.eval_seconds, self.eval_seconds)

    def on_checkpoint(self, step: int, policy: Policy) -> None:
        """Collect rollouts, compute every metric and store the checkpoint."""
        started = time.perf_counter()
        self.steps_seen.append(int(step))
        batch = self.collector.collect(policy)
        analysis = analyse_synergy(batch, self.info, self.settings)
        values = dict(analysis.metrics)
        for metric in self.metrics:
            values[metric.name] = metric.compute(batch, self.info, self.settings)
        cell_dir = self.store.cell_dir(self.job.cell.id)
        rollout_file = batch.save(cell_dir / "rollouts" / f"{step}.npz")
        model_file = policy.save(cell_dir / "models" / f"{step}") if self.job.save_models else None
        elapsed = time.perf_counter() - started
        self.eval_seconds += elapsed
        self.store.add_checkpoint(
            self.job.cell.id,
            CheckpointRecord(
                step=int(step),
                window=analysis.window,
                flagged=analysis.flag_reason is not None,
                flag_reason=analysis.flag_reason,
                metrics=values,
                curves=analysis.curves,
                rollout_file=str(rollout_file.relative_to(self.store.root)),
                model_file=str(Path(model_file).relative_to(self.store.root)) if model_file else None,
                eval_seconds=elapsed,
            ),
        )
