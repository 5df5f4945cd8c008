"""The protocols that plugins implement: Agent, Algorithm, Policy, Metric, Reporter, Executor.

Only the standard library and numpy are imported here, so a plugin author can read this module top to
bottom and know the whole contract. ``gymnasium`` appears in type hints only.

Units and shapes used throughout synbench:

- time is counted in **environment steps** (one ``env.step`` call); ``dt`` is seconds per env step;
- ``J`` is the number of actuated joints, ``A`` the action dimension (usually ``A == J``);
- angles are radians, positions metres, velocities m/s or rad/s, work joules.

Signals and capabilities
------------------------
After every ``env.step(action)`` the env's ``info[SIGNALS_KEY]`` is a dict of per-step signals; the one
table of their shapes, units, signs and sources is :data:`synbench.signals.SIGNALS` (``synbench signals``
prints it). ``env.reset()`` also returns ``info[SIGNALS_KEY] = {"qpos": (J,)}``, the joint angles at
reset, so that joint-angle increments of the first step are exact. What an agent offers beyond the signals
(a tracked point and its target, a task Jacobian, the actuated joints, a render env) are the typed
capabilities of :mod:`synbench.capabilities`.

Parameters
----------
The core resolves an agent's parameters with :func:`resolve_parameters` over ``agent.parameters()``
before it calls ``info`` or ``make_env``, so both receive every parameter, type-checked, in range and with
defaults filled in. An agent refuses a *combination* of individually valid values by raising
:class:`~synbench.errors.InvalidParameterError` from ``info``; the core prefixes the suite location.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Protocol, TextIO, runtime_checkable

import numpy as np

from synbench import signals as _signals
from synbench.parameters import ParameterSpec as ParameterSpec  # re-exported: part of the contract
from synbench.parameters import resolve_parameters as resolve_parameters
from synbench.performance_kinds import PERFORMANCE_KINDS as PERFORMANCE_KINDS
from synbench.performance_kinds import TASK_SCORE_KINDS as TASK_SCORE_KINDS
from synbench.performance_kinds import agent_info_problem
from synbench.schedule_rules import checked_schedule as checked_schedule  # re-exported: part of the contract
from synbench.variability import NO_VARIABILITY, Variability

if TYPE_CHECKING:  # pragma: no cover
    import gymnasium

    from synbench.rollout import RolloutBatch

SIGNALS_KEY = "synbench"
"""Key of the per-step signal dict in the ``info`` that an agent's env returns from ``step``."""

REQUIRED_SIGNALS = _signals.REQUIRED
"""Signals every env reports after every step (from :data:`synbench.signals.SIGNALS`)."""
OPTIONAL_SIGNALS = _signals.OPTIONAL
"""Signals an env reports where they apply, or the collector records from a capability."""

Direction = Literal["higher", "lower", "neither"]


# --------------------------------------------------------------------------------------------------
# Agents
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WindowSpec:
    """Which steps of a rollout the synergy metrics look at (docs/metrics.md §1.2, "Window").

    Attributes:
        kind: ``"distance"`` (running: length until ``distance`` metres are covered) or ``"fixed"``.
        start: first step of the window.
        distance: metres to cover, for ``kind == "distance"``.
        length: number of steps, for ``kind == "fixed"``.
    """

    kind: Literal["distance", "fixed"]
    start: int
    distance: float | None = None
    length: int | None = None


@dataclass(frozen=True)
class AgentInfo:
    """What an agent is, for one set of parameter values.

    Attributes:
        name: the registered agent name.
        params: the resolved parameter values.
        actuator_names: names in action-index order (spatial-synergy labels); ``len == J``.
        joint_names: the actuated joints, in the same order.
        dt: seconds per env step.
        performance: the task's performance measure: ``"distance"``, ``"tracking_rms"``, ``"return"``, …,
            one of :data:`PERFORMANCE_KINDS` (docs/metrics.md §4).
        window: the synergy window of its task.
        tracked_site: deprecated, informational only: the name of the tracked point. Controllers read the
            env's :class:`~synbench.capabilities.TrackedPoint` capability instead (docs/plugins.md).
        gymnasium_id: the Gymnasium id under which ``gymnasium.make`` builds it, if any (informational:
            ``synbench agents`` lists it; the core builds envs with ``make_env``).
        joint_pairs: named pairs of joints (from ``joint_names``) that coordination metrics use:
            ``"joint_correlation"`` (arms: shoulder and elbow flexion) and ``"gait_phase"``
            (quadrupeds: left and right thigh).
        unavailable_signals: required signals this agent cannot measure (only those of
            :data:`synbench.signals.MAY_BE_UNAVAILABLE`: ``actuator_force``, ``actuator_velocity``,
            ``work``, ``qpos``, ``forward_velocity``): its env does not report them, the rollouts hold
            ``None`` and the metrics built on them report "not applicable", never a made-up value:
            ``energy``, ``ee_index`` and ``performance_energy`` with ``energy_measure = "energy"``
            (``work``); ``energy_ref``, ``joint_correlation`` and ``performance_energy`` with
            ``energy_measure = "energy_ref"`` (``qpos``); a ``distance`` performance and
            ``performance_energy`` (``forward_velocity``). A ``distance`` synergy window needs
            ``forward_velocity``: such an agent declares a ``fixed`` window.
        posture_joints: the joints (from ``joint_names``) whose angles make the task's posture (a hand's
            fingers), for the postural synergy metrics (docs/metrics.md §13); ``()``: none.
    """

    name: str
    params: Mapping[str, Any]
    actuator_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    dt: float
    performance: Literal["distance", "tracking_rms", "height_rms", "return", "success", "score", "cost"]
    window: WindowSpec
    tracked_site: str | None = None
    gymnasium_id: str | None = None
    joint_pairs: Mapping[str, tuple[str, str]] = field(default_factory=dict)
    unavailable_signals: tuple[str, ...] = ()
    posture_joints: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        """Only signals that may be declared unavailable are (see :data:`synbench.signals.SIGNALS`)."""
        bad = [name for name in self.unavailable_signals if name not in _signals.MAY_BE_UNAVAILABLE]
        if bad:
            valid = ", ".join(_signals.MAY_BE_UNAVAILABLE)
            raise ValueError(
                f"agent '{self.name}': unavailable_signals names {bad}; only {valid} may be declared "
                "unavailable (docs/plugins.md#signals)"
            )
        object.__setattr__(self, "unavailable_signals", tuple(self.unavailable_signals))
        problem = agent_info_problem(self.name, self.performance, self.posture_joints, self.joint_names)
        if problem:
            raise ValueError(problem)
        object.__setattr__(self, "posture_joints", tuple(self.posture_joints))

    @property
    def posture_indices(self) -> tuple[int, ...]:
        """:attr:`posture_joints` as indices into :attr:`joint_names` (and the rollouts' ``qpos`` columns)."""
        return tuple(self.joint_names.index(name) for name in self.posture_joints)


@runtime_checkable
class Agent(Protocol):
    """A robot and task: makes Gymnasium envs that report :data:`SIGNALS_KEY` signals every step.

    Optional: ``make_render_env(params, *, width, height)``, which offers the
    :class:`~synbench.capabilities.RenderEnv` capability (``synbench render``); the env itself may offer
    capabilities through ``synbench_capabilities()`` (see :mod:`synbench.capabilities`); and
    ``id_parameters(params) -> Mapping``, the parameters as a cell id hashes them (default: all), so results
    stored before a parameter was added or changed keep their ids (``execution.cell.id_parameters``).
    """

    name: str
    description: str

    def parameters(self) -> tuple[ParameterSpec, ...]:
        """The parameters a suite may set, with defaults and valid values."""
        ...

    def info(self, params: Mapping[str, Any]) -> AgentInfo:
        """Describe the agent for ``params``, already resolved by :func:`resolve_parameters`.

        Raises:
            InvalidParameterError: a combination of values the agent does not support (the message says
                which values and what is valid; the core adds the suite location).
        """
        ...

    def make_env(self, params: Mapping[str, Any]) -> gymnasium.Env:
        """Build one env for resolved ``params``; seeding happens through ``env.reset(seed=...)``.

        The env's episode length (``env.spec.max_episode_steps``, Gymnasium's ``TimeLimit``) ends every
        rollout that reaches it: the collector stops at ``terminated`` or ``truncated``.
        """
        ...


# --------------------------------------------------------------------------------------------------
# Algorithms and policies
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RolloutStart:
    """What a policy is told when an evaluation rollout starts (:meth:`Policy.start_rollout`).

    Attributes:
        index: r, the rollout's index in the checkpoint's R rollouts (0 ≤ r < R); in lockstep collection
            also the row of the rollout in every ``act_batch``/``sample_batch`` call.
        seed: the seed its env was reset with (``evaluation.seed + 1000·training seed + r``: the same for
            rollout r at every checkpoint of a cell).
        env: the env the rollout runs on, just reset; the policy may read its state (never write it, nor
            step or reset it).
        rollouts: R, the number of rollouts of the checkpoint.
    """

    index: int
    seed: int
    env: Any
    rollouts: int


@runtime_checkable
class Policy(Protocol):
    """A frozen, deterministic policy handed out at a checkpoint (docs/plugins.md, "Policies").

    **The contract**: ``act`` is a pure function of the observation, the state of the env the policy
    observes and the rollout it was told of: called twice with the same observation in the same state
    of the same rollout, it returns the same action, and nothing it returns depends on how often it was
    called before (a count of its own calls, a clock). A time-driven controller reads the time from the
    env it observes. This is what makes rollouts reproducible, the same in both collection modes, and
    the same after a model file is loaded again; :func:`synbench.testing.check_algorithm` checks it.

    Optional hooks, each called by the rollout collector where the policy defines it:

    - ``start_rollout(rollout: RolloutStart)``: after each rollout's ``env.reset``, before its first
      action; tells the rollout's index, reset seed and env. In lockstep collection it is called for every
      rollout, in index order, before the first ``act_batch``.
    - ``observe_env(env)``: the older, narrower hook: after each reset, with the env, before the first
      ``act``; called only when the policy has no ``start_rollout``, and a policy with it (and without
      ``start_rollout``) is collected one rollout after the other.
    - ``act_batch(observations)``, (B, obs_dim) → (B, A), for lockstep collection
      (``evaluation.batched_rollouts``): row b as ``act(observations[b])`` would give it for rollout b.
    - ``sample(observation, rng, scale)`` and, for lockstep, ``sample_batch(observations, rngs, scale)``:
      for an algorithm that declares ``stochastic_policy`` (see :class:`StochasticPolicy`).
    """

    def act(self, observation: np.ndarray) -> np.ndarray:
        """Map one observation of shape (obs_dim,) to one action of shape (A,), deterministically."""
        ...

    def save(self, path: Path) -> Path | None:
        """Save the model under ``path`` (without suffix); return the written file or ``None``.

        Called at a checkpoint whose model file the run keeps, after the checkpoint's rollouts.
        """
        ...


POLICY_HOOKS = ("start_rollout", "observe_env", "act_batch", "sample", "sample_batch")
"""The optional methods of a :class:`Policy`, in the order docs/plugins.md documents them."""


@runtime_checkable
class StochasticPolicy(Protocol):
    """A policy that can also draw actions from its own distribution (SAC's and PPO's Gaussians).

    What ``evaluation.variability = { kind = "policy_sampling", scale = s }`` calls, once per step, instead
    of ``act``. Every random number must come from ``rng`` (one numpy Generator per rollout, seeded by the
    collector; never a library's global RNG), so that rollouts are reproducible, independent of each other
    and of training, and the same in both collection modes. ``scale`` multiplies the distribution's
    standard deviation: 1 is the policy's own distribution; as ``scale`` → 0 a sample tends to ``act``.
    For a squashed Gaussian (SAC): ``tanh(μ + scale·σ·ε)``, ε = ``rng.standard_normal(A)``, in the env's
    action units. An algorithm whose policies offer this sets ``stochastic_policy = True``.
    """

    def sample(self, observation: np.ndarray, rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
        """Draw one action (A,) for one observation (obs_dim,), every random number from ``rng``."""
        ...

    # Optional, for lockstep collection: ``sample_batch(observations (B, obs_dim), rngs (B Generators),
    # scale) -> (B, A)``, row b drawn from ``rngs[b]`` as ``sample(observations[b], rngs[b], scale)`` draws.


def continuous_action_problem(algorithm: str, agent: str, space: Any, bounds_use: str) -> str | None:
    """Why ``space`` is not a continuous action space with finite bounds, or ``None`` if it is one.

    Duck-typed on ``low``/``high`` (``gymnasium.spaces.Box``), so the core needs no Gymnasium import; the
    shared check behind the ``incompatibility`` of algorithms that output real-valued actions.

    Args:
        algorithm: the algorithm's name, for the message.
        agent: the agent's name, for the message.
        space: the env's ``action_space``.
        bounds_use: what the algorithm does with the bounds, e.g. ``"it clips actions to them"``.
    """
    low, high = getattr(space, "low", None), getattr(space, "high", None)
    if low is None or high is None or not np.issubdtype(np.asarray(low).dtype, np.floating):
        return (
            f"{algorithm} needs a continuous action space (a bounded gymnasium.spaces.Box), but agent "
            f"'{agent}' has {space}."
        )
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        return (
            f"{algorithm} needs finite action bounds ({bounds_use}), but agent '{agent}' has an unbounded "
            f"{space}."
        )
    return None


CheckpointCallback = Callable[[int, Policy], None]
"""Called by an algorithm at each checkpoint with (env steps so far, deterministic policy)."""


@dataclass
class TrainContext:
    """Everything an algorithm needs to train one cell.

    Attributes:
        make_env: builds a fresh training env (unseeded; the algorithm seeds it from ``seed``).
        agent: what the env is.
        total_steps: training budget in env steps.
        checkpoints: strictly ascending env-step counts (ints >= 0) at which ``on_checkpoint`` must be
            called; the last one equals ``total_steps``. Checked when the context is built (a list or
            other sequence of ints is stored as a tuple), so an algorithm can rely on it.
        seed: the cell's seed; the algorithm seeds its own RNGs (numpy, torch, env) from it.
        hyperparameters: resolved hyperparameters (defaults merged with the suite's).
        workdir: a scratch directory that belongs to this cell.
        num_threads: CPU threads the algorithm may use: ``synbench run --threads``, else the algorithm's
            ``preferred_threads`` (default 1) capped at the cores per busy worker.
        device: ``"cpu"`` or a torch device string.
        on_checkpoint: the callback.
        log_scalar: ``log_scalar(tag, value, step)`` records a training scalar (a loss, an entropy
            coefficient; tags ``train/<name>`` by convention) at ``step`` env steps, for the run's
            TensorBoard files (:mod:`synbench.training_log`); a no-op when the run does not log, so an
            algorithm may call it unconditionally. The core itself logs the training env's episodic
            return and length (``train/episode_return``, ``train/episode_length``) for every algorithm.
        logging: whether ``log_scalar`` keeps anything (an algorithm may skip the work of gathering
            scalars when it does not).
    """

    make_env: Callable[[], gymnasium.Env]
    agent: AgentInfo
    total_steps: int
    checkpoints: tuple[int, ...]
    seed: int
    hyperparameters: dict[str, Any]
    workdir: Path
    num_threads: int
    on_checkpoint: CheckpointCallback
    device: str = "cpu"
    log_scalar: Callable[[str, float, int], None] = field(default=lambda tag, value, step: None)
    logging: bool = False

    def __post_init__(self) -> None:
        """Enforce the schedule guarantees (see :func:`checked_schedule`)."""
        self.checkpoints = checked_schedule(self.total_steps, self.checkpoints, "TrainContext")


@runtime_checkable
class Algorithm(Protocol):
    """Produces policies: trains and calls back at every checkpoint (counted in env steps).

    Attributes:
        name: registered name.
        description: one line.
        needs_training: ``False`` for controllers (e.g. PD) that yield a single checkpoint at step 0.
    """

    name: str
    description: str
    needs_training: bool

    def default_hyperparameters(self) -> dict[str, Any]:
        """Hyperparameters a suite may override, with their defaults."""
        ...

    def resolve_hyperparameters(self, given: Mapping[str, Any]) -> dict[str, Any]:
        """Merge ``given`` over the defaults and validate them.

        Raises:
            InvalidParameterError: for an unknown key (naming the valid ones) or an invalid value.
        """
        ...

    def incompatibility(self, agent: AgentInfo, env: gymnasium.Env) -> str | None:
        """Return why this algorithm cannot drive ``agent`` (e.g. a discrete action space), or ``None``."""
        ...

    def train(self, context: TrainContext) -> None:
        """Train for ``context.total_steps`` env steps, calling ``context.on_checkpoint`` on schedule."""
        ...

    # Optional: ``check_hyperparameters(agent, env, hyperparameters) -> None`` refuses a combination of
    # resolved hyperparameters with one agent (its AgentInfo and a fresh env, the same as incompatibility
    # gets) by raising InvalidParameterError(message, key=(name,)); ``synbench validate`` and ``run`` call
    # it for every configuration before anything trains and report it at the key's path in the suite file.
    # Optional: ``schedule_problem(checkpoints, hyperparameters) -> str | None`` says why the algorithm
    # cannot hand out checkpoints at these env steps (e.g. PPO only between iterations); the suite check
    # calls it, so a bad schedule is refused before any training.
    # Optional: ``added_hyperparameters: Mapping[str, Any]``, hyperparameters added after results were
    # stored → their default, at which they are left out of the cell id (execution.cells.id_hyperparameters).
    # Optional: ``preferred_threads: int`` (>= 1; 1 when absent), the CPU threads at which one cell trains
    # fastest; the run grants that many, capped at the cores per busy worker, unless ``--threads`` is
    # given (synbench.execution.executors.cell_threads). ``TrainContext.num_threads`` is what was granted.
    # Optional, for ``synbench evaluate`` (checkpoints trained elsewhere; docs/plugins.md, "Loading model
    # files"), together:
    # - ``load_policy(model_file, agent, env, hyperparameters, *, num_threads=1) -> Policy``: the frozen
    #   deterministic policy of one model file, for ``env`` (an env of ``agent``, the caller closes it), the
    #   resolved ``hyperparameters`` and ``num_threads`` CPU threads to act with (as TrainContext's); its
    #   ``step`` attribute, if an int, is the env steps the file records (with an optional ``step_source``
    #   saying where from). A file it cannot read raises SynbenchError (one line); it never runs code from
    #   the file beyond what its library's own loader does.
    # - ``model_suffixes: tuple[str, ...]``: the suffixes of its model files (``(".zip",)``).
    # - ``claims_model_file(model_file) -> bool`` (optional): whether it made the file, read cheaply and
    #   without running anything from it, so that ``synbench evaluate`` needs no ``--algo`` for it.
    # Optional: ``rl_zoo3_algo: str``, its name in rl-zoo3 log folders (``logs/<algo>/``).
    # Optional: ``stochastic_policy: bool`` (default False), whether the policies it hands out are
    # StochasticPolicy objects, so that evaluation.variability kind "policy_sampling" may sample them;
    # a suite asking it of an algorithm without it is refused before anything trains.


ALGORITHM_OPTIONS = (
    "check_hyperparameters",
    "schedule_problem",
    "added_hyperparameters",
    "preferred_threads",
    "stochastic_policy",
    "load_policy",
    "model_suffixes",
    "claims_model_file",
    "rl_zoo3_algo",
)
"""The optional members of an :class:`Algorithm` (the comments above), in docs/plugins.md's order."""


# --------------------------------------------------------------------------------------------------
# Metrics, reporters, executors
# --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EvaluationSettings:
    """How checkpoints are evaluated (the suite's ``[evaluation]`` table, resolved).

    Attributes:
        rollouts: R deterministic rollouts per checkpoint.
        steps: T steps per rollout.
        components: K, the number of spatiotemporal components (default R − 1).
        variant: R² variant, ``"reference"``, ``"vaf"`` or ``"ral"`` (see synbench.metrics.synergy).
        rule: surface-area integration rule, ``"simpson"`` or ``"trapezoid"``.
        signal: synergy source signal, ``"ctrl"`` or ``"actuator_force"``.
        align: circular shift of each rollout to joint 0's peak (``"peak"``) or none (``"none"``).
        window: the agent's window, possibly overridden by the suite.
        static_distance: a checkpoint whose rollout 0 travels less than this (m) is flagged as
            near-static (running tasks only).
        static_signal_std: a checkpoint whose source signal's std is below this is flagged.
        exclude_flagged: leave flagged checkpoints out of FSA/DSA/SEA.
        energy_measure: the denominator of ``performance_energy``: ``"energy"`` (J),
            ``"energy_ref"`` or ``"energy_index"``.
        seed: seed offset of the evaluation envs; rollout r of training seed s resets with
            ``seed + 1000·s + r`` (independent of training).
        degenerate_spread: a checkpoint whose rollouts differ by less than this relative spread
            (:func:`synbench.metrics.synergy.rollout_spread`) is flagged as degenerate.
        batched_rollouts: collect the R rollouts in lockstep, one ``act_batch`` call per step, for a
            policy that has it (see :mod:`synbench.execution.collector`).
        variability: what makes the R rollouts differ (:mod:`synbench.variability`); the default
            :data:`~synbench.variability.NO_VARIABILITY` is the thesis's protocol.
        synergy_vaf: the VAF threshold of the synergy counts (:mod:`synbench.metrics.synergies`).
    """

    rollouts: int
    steps: int
    components: int
    variant: Literal["reference", "vaf", "ral"]
    rule: Literal["simpson", "trapezoid"]
    signal: Literal["ctrl", "actuator_force"]
    align: Literal["peak", "none"]
    window: WindowSpec
    static_distance: float
    static_signal_std: float
    exclude_flagged: bool
    energy_measure: Literal["energy", "energy_ref", "energy_index"] = "energy"
    seed: int = 1_000_003
    degenerate_spread: float = 1e-3
    batched_rollouts: bool = False
    variability: Variability = NO_VARIABILITY
    synergy_vaf: float = 0.9


class MetricContext(Protocol):
    """What a metric's ``measure(context)`` is handed: the shape of :class:`synbench.CheckpointContext`.

    The cell runner hands a :class:`synbench.CheckpointContext` (``synbench.analysis.checkpoint_context``,
    which builds on this module); a metric's annotation names this protocol so that the import goes one way.

    Attributes:
        batch: the checkpoint's rollouts (R rollouts × T steps; :mod:`synbench.rollout`).
        agent: the agent configuration's :class:`AgentInfo`.
        settings: the cell's :class:`EvaluationSettings`.
        step: the checkpoint's env steps of training (``None`` outside a run).
    """

    batch: RolloutBatch
    agent: AgentInfo
    settings: EvaluationSettings
    step: int | None

    def shared(self, key: str, compute: Callable[[Any], Any]) -> Any:
        """``compute(context)``, computed once per checkpoint under ``key``."""
        ...

    @property
    def analysis(self) -> Any:
        """The synergy analysis (a :class:`~synbench.analysis.synergy_analysis.CheckpointAnalysis`)."""
        ...

    @property
    def window(self) -> tuple[int, int] | None:
        """(start, length) of the synergy window in env steps, or ``None``."""
        ...


@runtime_checkable
class Metric(Protocol):
    """A per-checkpoint metric: one number from one checkpoint's rollouts.

    A registered metric is the single source of truth about itself: the store, every report, the
    statistics and ``synbench metrics`` read its declaration.

    Attributes:
        name: registered name (a key of each checkpoint's metrics).
        direction: ``"higher"`` or ``"lower"`` is better, or ``"neither"`` for a descriptive metric.
        unit: unit of the value (``""`` for dimensionless).
        description: one line.

    Optional attributes (read with defaults, so a metric without them keeps working):
        label: column heading (default ``name``).
        run_level: a tuple of :class:`synbench.RunLevel` — how the series of checkpoint values becomes
            run-level values (leaderboard columns); default: one value under ``name``, the final
            checkpoint's. ``()`` declares no run-level value.
        direction_by_task / label_by_task / unit_by_task: overrides of ``direction`` / ``label`` /
            ``unit`` per performance kind (:data:`PERFORMANCE_KINDS`).
        check_tolerance: the default tolerance rule of ``synbench check`` (docs/ci.md) for all its
            run-level values, e.g. ``"abs:0.5"``, or a mapping run-level name → rule.
        synergy: a :class:`synbench.SynergyMeasure` for a synergy metric: checked on controls of known
            synergy at each run's protocol and shape (:mod:`synbench.analysis.validity`), its columns marked.
    """

    name: str
    direction: Direction
    unit: str
    description: str

    def measure(self, context: MetricContext) -> float | None:
        """The value at one checkpoint, or ``None`` where the metric does not apply to this agent.

        ``context`` (:class:`synbench.CheckpointContext`) holds the checkpoint's rollouts
        (``context.batch``), agent (``context.agent``), settings (``context.settings``) and step, and what
        its metrics share: the synergy analysis (``context.analysis``, ``context.window``) and any result
        shared by key (``context.shared(key, compute)``), each computed once per checkpoint.
        """
        ...


@runtime_checkable
class LegacyMetric(Protocol):
    """A metric of the older contract: ``compute(batch, agent, settings)`` instead of ``measure(context)``.

    Deprecated: still registered and computed (through :func:`synbench.analysis.checkpoint_context.measure`),
    with a ``DeprecationWarning`` at registration; stops working in synbench 0.3.
    """

    name: str
    direction: Direction
    unit: str
    description: str

    def compute(self, batch: RolloutBatch, agent: AgentInfo, settings: EvaluationSettings) -> float | None:
        """Return the value, or ``None`` where the metric does not apply to this agent."""
        ...


@runtime_checkable
class Reporter(Protocol):
    """Renders a JSON report (see docs/results.md) for people or machines."""

    name: str
    description: str

    def render(self, report: Mapping[str, Any], stream: TextIO) -> None:
        """Write the rendering of ``report`` to ``stream``."""
        ...


@runtime_checkable
class Executor(Protocol):
    """Runs cells, possibly in parallel or on a cluster."""

    name: str
    description: str

    def map(self, function: Callable[[Any], Any], items: list[Any], workers: int) -> Iterator[Any]:
        """Apply ``function`` to every item, yielding results in completion order."""
        ...


@dataclass
class Registration:
    """One registered object and the plugin that registered it (for error messages and listings)."""

    name: str
    obj: Any
    plugin: str
    extra: dict[str, Any] = field(default_factory=dict)
