"""The suite file's schema: pydantic models of every table, with their bounds (docs/suites.md).

:mod:`synbench.config.suite` reads a file into these models (profiles laid over by the one overlay rule) and
re-exports them; import them from there. Validation here is structural (types, ranges, keys); names and
parameters are resolved against the plugins when a suite is expanded
(:func:`synbench.execution.cells.expand_cells`).
"""

from __future__ import annotations

import math
import sys
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    PlainValidator,
    PrivateAttr,
    field_validator,
    model_validator,
)

from synbench.config.overlay import overlay
from synbench.config.toml_values import first_repeat, short_repr
from synbench.gate.tolerance import check_key, parse_rule
from synbench.parameter_kinds import DEVICE_WORDS, is_device

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass

PROFILES = ("paper", "quick", "smoke")
"""The standard profile names every standard suite defines (a suite may add others)."""


class _Strict(BaseModel):
    # strict: TOML's types as they are (no "10" → 10, no true → 1, no 2.0 → 2); an int is a valid float
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


# --------------------------------------------------------------------------------------------------
# Bounds (docs/suites.md, "What synbench refuses")
# --------------------------------------------------------------------------------------------------
MAX_SEED = 2**31 - 1
"""Largest training seed and ``evaluation.seed`` (a non-negative int32, valid for every RNG)."""
MAX_ENV_SEED = 2**32 - 1
"""Largest evaluation env seed ``evaluation.seed + 1000 · seed + rollout`` (numpy's largest seed)."""
MAX_SEEDS = 10_000
"""Most seeds a suite (or ``--seeds``) may ask for."""
MAX_STEPS = 1_000_000_000
"""Largest training budget per cell in env steps (the thesis's largest is 3M)."""
MAX_CHECKPOINTS = 1_000
"""Most checkpoints per cell, either schedule kind (each stores rollouts and a model)."""
MAX_ROLLOUTS = 1_000
"""Most rollouts per checkpoint."""
MAX_EVALUATION_STEPS = 100_000
"""Longest rollout in env steps."""
MAX_ROLLOUT_STEPS = 10_000_000
"""Most env steps of one checkpoint's rollouts (rollouts × steps), which are held in memory together."""
MAX_LABEL = 100
"""Longest ``[[agents]]`` label (it names table rows and cell ids)."""
MAX_DEPTH = 32
"""Deepest nesting of tables and arrays in a suite file."""
MAX_ERROR_LINES = 10
"""Error lines shown for one file; the rest are counted."""


def _device(value: str) -> str:
    if not is_device(value):
        raise ValueError(f"{value!r} is not a torch device: use {DEVICE_WORDS}")
    return value


Device = Annotated[str, AfterValidator(_device)]

KeepModels = Literal["all", "last", "none"]
"""``training.keep_models``: a model file per checkpoint, only the final checkpoint's, or none."""


SUITE_NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$"
"""A suite name: 1–64 letters, digits, ``.``, ``_`` or ``-``, starting with a letter or digit, so that
``results/<name>`` is always one directory inside ``results/`` (no ``/``, no ``..``, not absolute, not
empty)."""


class SuiteMeta(_Strict):
    """The ``[suite]`` table."""

    name: str = Field(
        pattern=SUITE_NAME_PATTERN,
        description="Suite name (letters, digits, . _ -; at most 64); the default results directory is "
        "results/<name>.",
    )
    description: str = Field("", description="One paragraph: what the suite reproduces.")
    thesis: str = Field("", description="Where in the thesis the study comes from (e.g. 'ch. 2.2').")


class Sweep(_Strict):
    """A sweep over one agent parameter or one algorithm hyperparameter: one configuration per value.

    ``param`` names an agent parameter; ``hyperparameter`` names an algorithm's hyperparameter as
    ``"<algorithm>.<name>"`` (``"sac.ent_coef"``), whose configurations run that algorithm only (the
    suite's other algorithms do not depend on it; they run in the entry's unswept configurations, if any).
    """

    param: str | None = Field(None, min_length=1, description="The agent parameter to sweep.")
    hyperparameter: str | None = Field(
        None,
        pattern=r"^[^.\s]+\.[^.\s]+$",
        description="The algorithm hyperparameter to sweep, as '<algorithm>.<name>' (e.g. 'sac.ent_coef').",
    )
    values: list[Any] = Field(min_length=1, description="The values, one configuration each.")

    @field_validator("values")
    @classmethod
    def _distinct(cls, values: list[Any]) -> list[Any]:
        repeat = first_repeat(values)
        if repeat is not None:
            earlier, later = repeat
            raise ValueError(
                f"values[{later}] = {short_repr(values[later])} repeats values[{earlier}] = "
                f"{short_repr(values[earlier])}: both would be the same configuration; remove one"
            )
        return values

    @model_validator(mode="after")
    def _one_target(self) -> Sweep:
        if (self.param is None) == (self.hyperparameter is None):
            raise ValueError(
                "give either 'param' (an agent parameter) or 'hyperparameter' ('<algorithm>.<name>'), "
                "exactly one"
            )
        return self

    @property
    def swept(self) -> str:
        """What the sweep varies, as reports name it: the parameter, or ``<algorithm>.<name>``."""
        return self.param if self.param is not None else str(self.hyperparameter)

    @property
    def algorithm(self) -> str | None:
        """The algorithm of a hyperparameter sweep (``None`` for an agent-parameter sweep)."""
        return None if self.hyperparameter is None else self.hyperparameter.split(".", 1)[0]

    @property
    def key(self) -> str:
        """The swept parameter's or hyperparameter's own name (without the algorithm)."""
        return self.param if self.param is not None else str(self.hyperparameter).split(".", 1)[1]


class TrainingOverride(_Strict):
    """A partial ``[training]`` table: an agent entry's own budget, or a profile's ``agents_training``.

    Every key is optional; the keys given replace those of the table below it (a ``checkpoints`` or
    ``checkpoint_every`` replaces the schedule whichever kind that table used), and the merged table is
    validated as a whole :class:`Training`.
    """

    steps: int | None = Field(
        None, ge=0, le=MAX_STEPS, description="Training budget in env steps (0: controllers only)."
    )
    checkpoints: int | None = Field(
        None, gt=0, le=MAX_CHECKPOINTS, description="Number of evenly spaced checkpoints."
    )
    checkpoint_every: int | None = Field(None, gt=0, description="Checkpoint interval in env steps.")
    device: Device | None = Field(None, description="Torch device for algorithms that use one.")
    keep_models: KeepModels | None = Field(None, description="Model files kept: all, last or none.")

    @model_validator(mode="after")
    def _one_schedule(self) -> TrainingOverride:
        if self.checkpoints is not None and self.checkpoint_every is not None:
            raise ValueError("give either 'checkpoints' or 'checkpoint_every', not both")
        return self

    def given(self) -> dict[str, Any]:
        """The keys this table sets."""
        return {k: v for k, v in self.model_dump().items() if v is not None}


class AgentEntry(_Strict):
    """One ``[[agents]]`` entry."""

    name: str = Field(description="Registered agent name (see `synbench agents`).")
    label: str | None = Field(
        None,
        min_length=1,
        max_length=MAX_LABEL,
        description="Table label (1–100 characters); defaults to the name and parameters.",
    )
    params: dict[str, Any] = Field(default_factory=dict, description="Agent parameters.")
    sweep: Sweep | None = Field(None, description="Sweep one parameter over several values.")
    training: TrainingOverride | None = Field(
        None, description="This entry's own budget/schedule, over the suite's [training] (same keys)."
    )
    evaluation: EvaluationOverride | None = Field(
        None,
        description="This entry's own evaluation.variability, over the suite's [evaluation] (only that key).",
    )


class AlgorithmEntry(_Strict):
    """One ``[algorithms.<name>]`` table."""

    hyperparameters: dict[str, Any] = Field(default_factory=dict, description="Overrides of the defaults.")


class WindowOverride(_Strict):
    """Override of the agent's synergy window."""

    kind: Literal["distance", "fixed"] | None = None
    start: int | None = Field(None, ge=0)
    distance: float | None = Field(None, gt=0)
    length: int | None = Field(None, ge=1)


MAX_MOTOR_NOISE = 1.0
"""Largest ``motor_noise`` std (a fraction of the action half-range: beyond it the clip dominates), and
largest ``signal_noise`` std (a fraction of |a|)."""
MAX_VARIABILITY_SCALE = 100.0
"""Largest ``scale`` of ``policy_sampling`` and ``start_spread``."""

VARIABILITY_EXAMPLE = 'variability = { kind = "motor_noise", std = 0.05 }'


class NoVariabilityTable(_Strict):
    """``variability = { kind = "none" }``: the thesis's protocol (the default)."""

    kind: Literal["none"]


class MotorNoiseTable(_Strict):
    """``variability = { kind = "motor_noise", std = ... }``: Gaussian noise on the applied action."""

    kind: Literal["motor_noise"]
    std: float = Field(
        gt=0,
        le=MAX_MOTOR_NOISE,
        description="Noise std as a fraction of each action dimension's half-range (> 0, <= 1).",
    )


class SignalNoiseTable(_Strict):
    """``variability = { kind = "signal_noise", std = ... }``: noise whose std grows with the command."""

    kind: Literal["signal_noise"]
    std: float = Field(
        gt=0,
        le=MAX_MOTOR_NOISE,
        description="Noise std as a fraction of each action's own magnitude |a_j| (> 0, <= 1).",
    )


class PolicySamplingTable(_Strict):
    """``variability = { kind = "policy_sampling", scale = 1.0 }``: the policy's own action distribution."""

    kind: Literal["policy_sampling"]
    scale: float = Field(
        1.0,
        gt=0,
        le=MAX_VARIABILITY_SCALE,
        description="Factor on the policy's own standard deviation (1: its own distribution).",
    )


class StartSpreadTable(_Strict):
    """``variability = { kind = "start_spread", scale = ... }``: a wider spread of the start states."""

    kind: Literal["start_spread"]
    scale: float = Field(
        gt=0, le=MAX_VARIABILITY_SCALE, description="Factor on the agent's reset noise (1: its own spread)."
    )


VariabilityTable = Annotated[
    NoVariabilityTable | MotorNoiseTable | SignalNoiseTable | PolicySamplingTable | StartSpreadTable,
    Field(discriminator="kind"),
]
"""``evaluation.variability``: one table whose ``kind`` picks the other keys (docs/suites.md)."""


class Evaluation(_Strict):
    """The ``[evaluation]`` table: how every checkpoint is evaluated."""

    rollouts: int = Field(
        10, ge=2, le=MAX_ROLLOUTS, description="R deterministic rollouts per checkpoint (>= 2)."
    )
    steps: int = Field(1000, ge=2, le=MAX_EVALUATION_STEPS, description="T env steps per rollout.")
    components: int | None = Field(None, ge=1, description="K spatiotemporal components (default R − 1).")
    variant: Literal["reference", "vaf", "ral"] = Field(
        "reference", description="R² variant: reference (thesis code), vaf (eq. 1.1.5), ral (RA-L code)."
    )
    rule: Literal["simpson", "trapezoid"] = Field("simpson", description="Area integration rule.")
    signal: Literal["ctrl", "actuator_force"] = Field("ctrl", description="Synergy source signal.")
    align: Literal["peak", "none"] = Field("peak", description="Shift rollouts to joint 0's peak.")
    window: WindowOverride | None = Field(None, description="Override the agents' windows.")
    static_distance: float = Field(
        1.0, ge=0, description="Flag a running checkpoint whose rollout 0 travels less than this (m)."
    )
    static_signal_std: float = Field(
        0.01, ge=0, description="Flag a checkpoint whose windowed source signal std is below this."
    )
    exclude_flagged: bool = Field(False, description="Leave flagged checkpoints out of FSA/DSA/SEA.")
    energy_measure: Literal["energy", "energy_ref", "energy_index"] = Field(
        "energy", description="Denominator of performance_energy: energy (J), energy_ref or energy_index."
    )
    seed: int = Field(
        1_000_003,
        ge=0,
        le=MAX_SEED,
        description="Seed offset of the evaluation envs (separate from training).",
    )
    degenerate_spread: float = Field(
        1e-3,
        ge=0,
        description="Flag a checkpoint whose rollouts differ by less than this relative spread (identical "
        "rollouts give R²₁ = 1 and the maximal SA whatever the joints do).",
    )
    batched_rollouts: bool = Field(
        False,
        description="Collect the rollouts in lockstep with one batched policy call per step (faster for "
        "neural policies; their rounding differs from single calls, so it is opt-in).",
    )
    synergy_vaf: float = Field(
        0.9,
        gt=0,
        le=1,
        description="VAF threshold of the synergy counts: the fewest spatial synergies (PCA, NMF) that "
        "reconstruct this share of the variance (docs/metrics.md §11).",
    )
    variability: VariabilityTable = Field(
        default_factory=lambda: NoVariabilityTable(kind="none"),
        description="Trial-to-trial variability of the rollouts: none (default), motor_noise, "
        "signal_noise, policy_sampling or start_spread (evaluation only; docs/metrics.md).",
    )

    @model_validator(mode="after")
    def _components_fit(self) -> Evaluation:
        if self.components is not None and self.components > self.rollouts:
            raise ValueError(f"components ({self.components}) cannot exceed rollouts ({self.rollouts})")
        if self.rollouts * self.steps > MAX_ROLLOUT_STEPS:
            raise ValueError(
                f"rollouts × steps ({self.rollouts} × {self.steps}) exceeds {MAX_ROLLOUT_STEPS:,} env steps "
                "per checkpoint (its rollouts are held in memory together)"
            )
        return self


class Training(_Strict):
    """The ``[training]`` table: budget and checkpoint schedule, in env steps."""

    steps: int = Field(
        ge=0,
        le=MAX_STEPS,
        description="Training budget per cell in env steps; 0 only where every algorithm trains nothing "
        "(needs_training = false: a controller, one checkpoint at step 0).",
    )
    checkpoints: int | None = Field(
        None,
        gt=0,
        le=MAX_CHECKPOINTS,
        description="Number of evenly spaced checkpoints (default 30, the thesis's grid).",
    )
    checkpoint_every: int | None = Field(None, gt=0, description="Checkpoint interval in env steps.")
    device: Device = Field("cpu", description="Torch device for algorithms that use one.")
    keep_models: KeepModels = Field(
        "all",
        description=(
            "Model files kept: 'all' (one per checkpoint), 'last' (the final checkpoint's) or 'none'; "
            "not part of the cell id (`synbench run --keep-models` overrides it)."
        ),
    )

    @model_validator(mode="after")
    def _one_schedule(self) -> Training:
        if self.checkpoints is not None and self.checkpoint_every is not None:
            raise ValueError("give either 'checkpoints' or 'checkpoint_every', not both")
        every = self.checkpoint_every
        if self.steps == 0 and (every is not None or self.checkpoints is not None):
            raise ValueError(
                "steps = 0 (no training) has one checkpoint, at step 0; leave out "
                f"'{'checkpoint_every' if every is not None else 'checkpoints'}'"
            )
        if every is not None and every > self.steps:
            raise ValueError(f"checkpoint_every ({every}) exceeds the budget steps ({self.steps})")
        if every is not None and math.ceil(self.steps / every) > MAX_CHECKPOINTS:
            raise ValueError(
                f"checkpoint_every ({every}) gives {math.ceil(self.steps / every):,} checkpoints over "
                f"{self.steps:,} steps; at most {MAX_CHECKPOINTS} are allowed"
            )
        return self

    def schedule(self) -> tuple[int, ...]:
        """Checkpoint env steps, ascending, ending at ``steps``; the first is at steps / count.

        A budget of 0 steps (controllers without training) has the one checkpoint ``(0,)``.
        """
        if self.steps == 0:
            return (0,)
        if self.checkpoint_every is not None:
            points = list(range(self.checkpoint_every, self.steps + 1, self.checkpoint_every))
            if points[-1] != self.steps:
                points.append(self.steps)
            return tuple(points)
        count = min(self.checkpoints or 30, self.steps)
        return tuple(sorted({round(self.steps * k / count) for k in range(1, count + 1)}))


def _seeds(value: Any) -> int | list[int]:
    """A seed count in [1, MAX_SEEDS], or a list of distinct integer seeds in [0, MAX_SEED]."""
    valid = (
        f"must be a positive count up to {MAX_SEEDS} (seeds 0..N−1) or a non-empty list of at most "
        f"{MAX_SEEDS} distinct integer seeds in [0, {MAX_SEED}]"
    )
    if isinstance(value, bool) or not isinstance(value, int | list):
        raise ValueError(f"{valid} (got {short_repr(value)})")
    if isinstance(value, int):
        if not 1 <= value <= MAX_SEEDS:
            raise ValueError(f"{valid} (got {value})")
        return value
    if not value or len(value) > MAX_SEEDS:
        raise ValueError(f"{valid} (got a list of {len(value)})")
    for seed in value:
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
            raise ValueError(f"{valid} (got {short_repr(seed)} in the list)")
    if len(set(value)) != len(value):
        raise ValueError(f"a seed list must be without repeats (got {short_repr(value)})")
    return list(value)


Seeds = Annotated[int | list[int], PlainValidator(_seeds)]


def _tolerance_rule(value: str) -> str:
    parse_rule(value)  # ValueError: pydantic reports it at check.<key>
    return value


def _tolerance_key(value: str) -> str:
    check_key(value)  # ValueError: pydantic reports it at check.<key>
    return value


CheckTable = dict[
    Annotated[str, AfterValidator(_tolerance_key)], Annotated[str, AfterValidator(_tolerance_rule)]
]
"""A ``[check]`` table: metric key → tolerance rule of ``synbench check`` (syntax in docs/ci.md)."""


class EvaluationOverride(_Strict):
    """An agent entry's own ``evaluation``, or a profile's ``agents_evaluation``: its variability only.

    The rest of ``[evaluation]`` (rollouts, steps, window, …) is the suite's for every agent, so that the
    agents of one suite are measured alike; the trial-to-trial variability may differ, because it is
    needed where a deterministic policy repeats one trajectory (the arms) and costs where the rollouts
    already differ (docs/metrics.md §9.1).
    """

    variability: VariabilityTable = Field(
        description="This entry's trial-to-trial variability, replacing the suite's evaluation.variability."
    )


AgentEntry.model_rebuild()


class Profile(_Strict):
    """A ``[profiles.<name>]`` table: overrides applied over the suite's own settings."""

    description: str = ""
    seeds: Seeds | None = None
    training: dict[str, Any] = Field(default_factory=dict)
    evaluation: dict[str, Any] = Field(default_factory=dict)
    algorithms: dict[str, AlgorithmEntry] = Field(default_factory=dict)
    agents_training: dict[str, TrainingOverride] = Field(
        default_factory=dict,
        description="Agent name or entry label → training keys for those [[agents]] entries.",
    )
    agents_evaluation: dict[str, EvaluationOverride] = Field(
        default_factory=dict,
        description="Agent name or entry label → { variability = … } for those [[agents]] entries.",
    )
    check: CheckTable = Field(default_factory=dict, description="Tolerances over the suite's [check].")


class Suite(_Strict):
    """A whole suite file after a profile was applied."""

    suite: SuiteMeta
    seeds: Seeds = Field(5, description="Seed count (seeds 0..N−1) or an explicit list of seeds.")
    agents: list[AgentEntry] = Field(min_length=1)
    algorithms: dict[str, AlgorithmEntry] = Field(min_length=1)
    metrics: list[str] = Field(
        default_factory=list,
        description=(
            "Per-checkpoint metrics to compute besides the synergy metrics (sa, spatial_sa, window_length, "
            "flagged), which are always computed; empty = every registered metric."
        ),
    )
    training: Training = Field(
        default_factory=lambda: Training(steps=0),
        description="Budget and schedule; may be left out where every algorithm is a controller (steps 0).",
    )
    evaluation: Evaluation = Field(default_factory=Evaluation)
    profiles: dict[str, Profile] = Field(default_factory=dict)
    profile: str | None = Field(None, description="The applied profile (set by the loader).")
    check: CheckTable = Field(
        default_factory=dict,
        description="Tolerances of `synbench check`: METRIC, ALGORITHM.METRIC, ALGORITHM.* or * → rule.",
    )

    _source: str | None = PrivateAttr(None)

    @property
    def source(self) -> str:
        """The file the suite was read from (as messages name it), else ``suite '<name>'``."""
        return self._source or f"suite '{self.suite.name}'"

    def seed_list(self) -> list[int]:
        """The seeds of every cell."""
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)

    def evaluation_for(self, index: int) -> Evaluation:
        """The evaluation of ``agents[index]``: the suite's, with the entry's own variability if any."""
        override = self.agents[index].evaluation
        if override is None:
            return self.evaluation
        return self.evaluation.model_copy(update={"variability": override.variability})

    def training_for(self, index: int) -> Training:
        """The training of ``agents[index]``: its own ``training`` over the suite's, else the suite's."""
        override = self.agents[index].training
        if override is None:
            return self.training
        return Training.model_validate(
            overlay(self.training.model_dump(exclude_none=True), override.given(), "training")
        )
