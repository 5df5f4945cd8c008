"""The unit of work, a cell (agent configuration × algorithm × seed), and the rule that names it.

Low in the import order on purpose: the planner (:mod:`synbench.planning`) makes cells, workers
(:mod:`synbench.execution.cell_runner`) run them, and neither needs the other for it. A cell's id is
``<label>-<algorithm>-s<seed>-<hash>``, the hash over what the cell measures: :func:`training_payload`
for a cell that trains, :func:`evaluation_payload` for one of ``synbench evaluate``. Keys added after
results were stored enter the hash only away from their defaults (:data:`ADDED_EVALUATION_KEYS`,
:func:`id_hyperparameters`), so stored results keep their ids.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

from synbench.api import Algorithm, EvaluationSettings, checked_schedule

if TYPE_CHECKING:  # pragma: no cover
    from synbench.config.suite import Evaluation, Training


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
        posture_joints: the agent's posture joints (``AgentInfo.posture_joints``) as indices into
            ``actuators`` (the columns of ``qpos``), for the postural synergy figures (not part of the id).
        dt: seconds per env step.
        sweep: ``(parameter, value)`` if this configuration is one value of a suite's sweep, else ``None``.
        keep_models: ``training.keep_models``, which model files the run keeps (not part of the id).
        episode_steps: the env's episode length (``env.spec.max_episode_steps``), which ends every
            rollout that reaches it, or ``None`` if the env has none (not part of the id).
        evaluated: ``None`` for a cell that trains; for a cell of ``synbench evaluate``, what it evaluates
            instead (:mod:`synbench.planning.evaluate`): ``not_trained`` (true), ``source`` (its kind and
            origin), and ``checkpoints``, one ``{step, path, sha256, bytes, step_source}`` per model file,
            whose SHA-256 the cell's id hashes, or ``controller`` (true) for an algorithm that does not
            train, which is run again.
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
    posture_joints: tuple[int, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (the store's ``spec_json``)."""
        data = asdict(self)
        del data["schedule"]
        data["total_steps"] = self.schedule.total_steps
        data["checkpoints"] = list(self.schedule.checkpoints)
        return data


def cell_id(label: str, algorithm: str, seed: int, payload: Mapping[str, Any]) -> str:
    """``<label>-<algorithm>-s<seed>-<10 hex digits of SHA-256(payload as sorted JSON)>``.

    The label's characters outside letters, digits and ``-_.=`` become ``_`` (the id names files).
    """
    digest = hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()[:10]
    safe = "".join(ch if ch.isalnum() or ch in "-_.=" else "_" for ch in label)
    return f"{safe}-{algorithm}-s{seed}-{digest}"


def training_payload(
    agent: str,
    params: Mapping[str, Any],
    algorithm: str,
    id_hyper: Mapping[str, Any],
    seed: int,
    training: Training,
    evaluation: Evaluation,
) -> dict[str, Any]:
    """What the id of a cell that trains hashes (an entry's own training hashes as the suite's would)."""
    return {
        "agent": agent,
        "params": dict(params),
        "algorithm": algorithm,
        "hyper": dict(id_hyper),
        "seed": seed,
        "steps": training.steps,
        "schedule": training.schedule(),
        "evaluation": id_evaluation_table(evaluation),
        "device": training.device,
    }


def evaluation_payload(
    agent: str,
    params: Mapping[str, Any],
    algorithm: str,
    id_hyper: Mapping[str, Any],
    seed: int,
    evaluation: Evaluation,
    checkpoints: Sequence[Mapping[str, Any]] | None,
) -> dict[str, Any]:
    """What the id of a cell of ``synbench evaluate`` hashes.

    Each model file's step and SHA-256 (or the controller it runs again) instead of a training budget.
    """
    evaluated: Any = [[cp["step"], cp["sha256"]] for cp in checkpoints] if checkpoints else "controller"
    return {
        "evaluated": evaluated,
        "agent": agent,
        "params": dict(params),
        "algorithm": algorithm,
        "hyper": dict(id_hyper),
        "seed": seed,
        "evaluation": id_evaluation_table(evaluation),
    }


ADDED_EVALUATION_KEYS = {
    "degenerate_spread": 1e-3,
    "batched_rollouts": False,
    "variability": {"kind": "none"},
    "synergy_vaf": 0.9,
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


def id_parameters(agent: Any, params: Mapping[str, Any]) -> dict[str, Any]:
    """An agent's resolved parameters as a cell id hashes them: its ``id_parameters(params)`` if it has one.

    An agent whose parameters were added or changed after results were stored maps them to what those
    results hashed (a parameter at a default that changes nothing left out, an automatic value given as
    the number it chose), so that existing suites keep their cell ids; by default every parameter.
    """
    convert = getattr(agent, "id_parameters", None)
    return dict(params) if not callable(convert) else dict(convert(dict(params)))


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
