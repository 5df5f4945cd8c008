"""Suite files: TOML → validated pydantic models, with errors as file → key path → message.

The format is documented in docs/suites.md. Stage 1 (this module) checks the file's structure and
types without any plugin; stage 2 (:func:`synbench.cells.expand_cells`) resolves agent and
algorithm names and parameters against the loaded plugins.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    PlainValidator,
    PrivateAttr,
    ValidationError,
    model_validator,
)

from synbench.errors import SuiteError
from synbench.overlay import overlay
from synbench.parameter_kinds import DEVICE_WORDS, is_device
from synbench.tolerance import check_key, parse_rule
from synbench.variability import KINDS as VARIABILITY_KINDS

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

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
    """A sweep over one agent parameter: one agent configuration per value."""

    param: str = Field(description="The agent parameter to sweep.")
    values: list[Any] = Field(min_length=1, description="The values, one configuration each.")


class TrainingOverride(_Strict):
    """A partial ``[training]`` table: an agent entry's own budget, or a profile's ``agents_training``.

    Every key is optional; the keys given replace those of the table below it (a ``checkpoints`` or
    ``checkpoint_every`` replaces the schedule whichever kind that table used), and the merged table is
    validated as a whole :class:`Training`.
    """

    steps: int | None = Field(None, gt=0, le=MAX_STEPS, description="Training budget in env steps (> 0).")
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

    steps: int = Field(gt=0, le=MAX_STEPS, description="Training budget per cell in env steps (> 0).")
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
        if every is not None and every > self.steps:
            raise ValueError(f"checkpoint_every ({every}) exceeds the budget steps ({self.steps})")
        if every is not None and math.ceil(self.steps / every) > MAX_CHECKPOINTS:
            raise ValueError(
                f"checkpoint_every ({every}) gives {math.ceil(self.steps / every):,} checkpoints over "
                f"{self.steps:,} steps; at most {MAX_CHECKPOINTS} are allowed"
            )
        return self

    def schedule(self) -> tuple[int, ...]:
        """Checkpoint env steps, ascending, ending at ``steps``; the first is at steps / count."""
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
        raise ValueError(f"{valid} (got {_short(value)})")
    if isinstance(value, int):
        if not 1 <= value <= MAX_SEEDS:
            raise ValueError(f"{valid} (got {value})")
        return value
    if not value or len(value) > MAX_SEEDS:
        raise ValueError(f"{valid} (got a list of {len(value)})")
    for seed in value:
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
            raise ValueError(f"{valid} (got {_short(seed)} in the list)")
    if len(set(value)) != len(value):
        raise ValueError(f"a seed list must be without repeats (got {_short(value)})")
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
    training: Training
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


# --------------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------------
def _key_path(loc: tuple[Any, ...]) -> str:
    path = ""
    for part in loc:
        path += f"[{part}]" if isinstance(part, int) else (f".{part}" if path else str(part))
    return path or "(top level)"


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to about ``limit`` characters (an error line stays one short line)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 5] + " …" + text[-2:]


def _capped(lines: list[str], source: str) -> SuiteError:
    """One error for many lines: the first :data:`MAX_ERROR_LINES`, then how many more there are."""
    if len(lines) > MAX_ERROR_LINES:
        more = len(lines) - MAX_ERROR_LINES
        lines = [*lines[:MAX_ERROR_LINES], f"{source}: … and {more} more errors (fix the ones above first)"]
    return SuiteError("\n".join(lines))


def _in_table(table: Any, loc: tuple[Any, ...]) -> bool:
    """Whether the key path ``loc`` (its first part at least) is set in the TOML ``table``."""
    if not loc:
        return False
    node = table
    for depth, part in enumerate(loc):
        in_dict = isinstance(node, dict) and part in node
        in_list = isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        if not (in_dict or in_list):
            return depth > 0
        node = node[part]
    return True


def _plain_loc(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    """An error's key path as the file spells it: no pydantic dict-key, validator or union-tag parts."""
    parts = [p for p in loc if p != "[key]" and not (isinstance(p, str) and p.startswith("function-"))]
    # a discriminated union puts the chosen tag into the path: evaluation.variability.motor_noise.std
    return tuple(
        p
        for i, p in enumerate(parts)
        if not (i > 0 and parts[i - 1] == "variability" and p in VARIABILITY_KINDS)
    )


_VARIABILITY_SHAPE_ERRORS = (
    "union_tag_invalid",
    "union_tag_not_found",
    "model_attributes_type",
    "model_type",
)


def _variability_message(error: Any) -> str:
    """One line for an ``evaluation.variability`` that is not a table with a valid ``kind``."""
    kinds = ", ".join(repr(k) for k in VARIABILITY_KINDS)
    given = error.get("input")
    if isinstance(given, dict):
        got = f"kind {_short(given['kind'])}" if "kind" in given else "a table without 'kind'"
    else:
        got = _short(given)
    return f"must be a table whose kind is one of {kinds} (got {got}), e.g. {VARIABILITY_EXAMPLE}"


def _render_errors(
    source: str,
    errors: list[Any],
    prefix: str = "",
    profile: tuple[str, dict[str, Any]] | None = None,
) -> SuiteError:
    """``file: key.path: message`` per error; ``profile`` (name, table): the errors of that profile applied.

    With a profile, an error at a key the profile sets is named ``profiles.<name>.<key path>``, any other
    ``<key path> (with profile '<name>')``.
    """
    lines = []
    for error in errors:
        loc = _plain_loc(error["loc"])
        path = _key_path(((prefix,) if prefix else ()) + loc)
        if profile is not None:
            name, table = profile
            path = f"profiles.{name}.{path}" if _in_table(table, loc) else f"{path} (with profile '{name}')"
        message = error["msg"].removeprefix("Value error, ")
        if error["type"] == "extra_forbidden":
            message = "unknown key; remove it or check its spelling (see docs/suites.md)"
        elif error["type"] == "missing":
            message = "required key is missing"
        elif error["type"] == "string_pattern_mismatch" and loc == ("suite", "name"):
            message = (
                f"{_short(error['input'])} is not a valid suite name: use 1–64 letters, digits, '.', '_' or "
                "'-', starting with a letter or digit (it names the directory results/<name>)"
            )
        elif loc and loc[-1] == "variability" and error["type"] in _VARIABILITY_SHAPE_ERRORS:
            message = _variability_message(error)
        elif error["type"] == "value_error":
            pass  # our own messages say what they got
        elif "input" in error and error["type"] not in ("missing",):
            message += f" (got {_short(error['input'])})"
        lines.append(f"{source}: {path}: {message}")
    return _capped(lines, source)


def _render_validation_error(source: str, exc: ValidationError, prefix: str = "") -> SuiteError:
    return _render_errors(source, exc.errors(), prefix)


def _too_deep(data: Any) -> str | None:
    """The key path of the first value nested deeper than :data:`MAX_DEPTH`, else ``None``."""
    stack: list[tuple[Any, tuple[Any, ...]]] = [(data, ())]
    while stack:
        node, loc = stack.pop()
        if len(loc) > MAX_DEPTH:
            return _key_path(loc)
        if isinstance(node, dict):
            stack.extend((value, (*loc, key)) for key, value in node.items())
        elif isinstance(node, list):
            stack.extend((value, (*loc, index)) for index, value in enumerate(node))
    return None


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file, with errors naming the file and the line."""
    path = Path(path)
    if not path.is_file():
        raise SuiteError(
            f"{path}: no such suite file. Standard suites live in suites/ (e.g. suites/locomotion.toml)."
        )
    too_deep = f"{path}: tables or arrays nested too deeply; a suite file nests at most {MAX_DEPTH} levels"
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SuiteError(f"{path}: TOML syntax error: {exc}") from None
    except UnicodeDecodeError as exc:
        raise SuiteError(f"{path}: not a UTF-8 text file ({exc.reason})") from None
    except RecursionError:
        raise SuiteError(too_deep) from None
    where = _too_deep(data)
    if where is not None:
        raise SuiteError(f"{too_deep} (at {where})")
    return data


def _profiles(source: str, raw: dict[str, Any]) -> dict[str, Profile]:
    """Every ``[profiles.<name>]`` table validated on its own (its keys, types and ranges)."""
    profiles_raw = raw.get("profiles", {})
    if not isinstance(profiles_raw, dict):
        raise SuiteError(f"{source}: profiles: must be a table of [profiles.<name>] tables")
    profiles: dict[str, Profile] = {}
    for name, table in profiles_raw.items():
        prefix = f"profiles.{name}"
        try:
            profiles[name] = Profile.model_validate(table)
        except ValidationError as exc:
            raise _render_errors(source, exc.errors(), prefix) from None
        errors: list[Any] = []
        for key, model in (("training", TrainingOverride), ("evaluation", Evaluation)):
            try:
                model.model_validate(table.get(key, {}))
            except ValidationError as exc:
                # a key's own type or range; checks across keys wait for the merged suite
                errors += [
                    {**e, "loc": (key, *e["loc"])} for e in exc.errors() if e["loc"] or key == "training"
                ]
        if errors:
            raise _render_errors(source, errors, prefix)
    return profiles


def _apply_profile(source: str, raw: dict[str, Any], profile: str, chosen: Profile) -> dict[str, Any]:
    """The suite's raw tables with the raw tables of ``profile`` (validated as ``chosen``) over them."""
    override = raw["profiles"][profile]
    merged = dict(raw)
    for key in ("training", "evaluation"):
        if key in override:
            base = raw.get(key, {})
            base = base if isinstance(base, dict) else {}  # a wrong type is reported without profile
            merged[key] = overlay(base, override[key], key)
    if "seeds" in override:
        merged["seeds"] = override["seeds"]
    merged["check"] = _profile_check(raw.get("check", {}), override.get("check", {}))
    merged["agents"] = _agents_with_profile_training(source, raw, profile, chosen)
    merged["agents"] = _agents_with_profile_evaluation(source, merged["agents"], override, profile, chosen)
    for algo, table in override.get("algorithms", {}).items():
        if not isinstance(raw.get("algorithms"), dict) or algo not in raw["algorithms"]:
            raise SuiteError(
                f"{source}: profiles.{profile}.algorithms.{algo}: overrides an algorithm the suite does "
                f"not list; add [algorithms.{algo}] first"
            )
        merged["algorithms"] = overlay(merged["algorithms"], {algo: table}, "algorithms")
    merged["profile"] = profile
    return merged


def _profile_check(base: Any, override: dict[str, Any]) -> Any:
    """A profile's ``check`` tolerances over the suite's ``[check]``, key by key."""
    return overlay(base, override, "check") if isinstance(base, dict) and override else base


def _agents_with_profile_evaluation(
    source: str, agents: Any, override: dict[str, Any], profile: str, chosen: Profile
) -> Any:
    """The ``[[agents]]`` entries with the profile's variability applied to each entry's ``evaluation``.

    Layers, lowest first: the suite's ``evaluation.variability``, the entry's own ``evaluation``, the
    profile's ``evaluation.variability`` (every entry: it drops the entries' own, as a profile's
    ``training`` does), then the profile's ``agents_evaluation`` matching the entry's name, then its label.
    """
    if not isinstance(agents, list) or not all(isinstance(entry, dict) for entry in agents):
        return agents  # the model reports the structural error
    keys = chosen.agents_evaluation
    _check_entry_keys(source, f"profiles.{profile}.agents_evaluation", keys, agents)
    suite_wide = isinstance(override.get("evaluation"), dict) and "variability" in override["evaluation"]
    if not keys and not suite_wide:
        return agents
    result = []
    for entry in agents:
        entry = {k: v for k, v in entry.items() if not (suite_wide and k == "evaluation")}
        for key in (entry.get("name"), entry.get("label")):
            if key in keys:
                entry["evaluation"] = keys[key].model_dump()
        result.append(entry)
    return result


def _check_entry_keys(source: str, where: str, keys: Any, agents: list[dict[str, Any]]) -> None:
    """Refuse a key of ``where`` (``agents_training``, ``agents_evaluation``) that names no entry."""
    names = {entry.get("name") for entry in agents} | {entry.get("label") for entry in agents}
    names.discard(None)
    for key in keys:
        if key not in names:
            from synbench.errors import did_you_mean

            valid = ", ".join(sorted(str(n) for n in names))
            raise SuiteError(
                f"{source}: {where}.{key}: matches no [[agents]] entry's name or "
                f"label.{did_you_mean(str(key), [str(n) for n in names])} Valid: {valid}."
            )


def _agents_with_profile_training(source: str, raw: dict[str, Any], profile: str, chosen: Profile) -> Any:
    """The ``[[agents]]`` entries with the profile's training applied to each entry's own table.

    Layers, lowest first: the suite's ``[training]``, the entry's ``training``, the profile's
    ``training`` (every entry), the profile's ``agents_training`` matching the entry's name, then its label.
    The profile's ``training`` is applied to the suite's table by the caller; here it goes over an entry's
    own table too, so a profile that sets a budget sets it for every agent.
    """
    agents = raw.get("agents")
    if not isinstance(agents, list) or not all(isinstance(entry, dict) for entry in agents):
        return agents  # the model reports the structural error
    keys = chosen.agents_training
    _check_entry_keys(source, f"profiles.{profile}.agents_training", keys, agents)
    profile_training = dict(chosen.training)
    result = []
    for entry in agents:
        layers = [keys[k].given() for k in (entry.get("name"), entry.get("label")) if k in keys]
        own = entry.get("training")
        if own is None and not layers:
            result.append(entry)
            continue
        if own is not None and not isinstance(own, dict):
            result.append(entry)  # the model reports the type error
            continue
        table = overlay(own, profile_training, "training") if own is not None else {}
        for layer in layers:
            table = overlay(table, layer, "training")
        result.append({**entry, "training": table})
    return result


def _check_agent_training(source: str, suite: Suite) -> None:
    """Validate each entry's merged training as a whole (e.g. checkpoint_every within steps)."""
    for index, entry in enumerate(suite.agents):
        if entry.training is None:
            continue
        try:
            suite.training_for(index)
        except ValidationError as exc:
            where = f"agents[{index}].training"
            if suite.profile is not None:
                where += f" (with profile '{suite.profile}')"
            messages = "; ".join(e["msg"].removeprefix("Value error, ") for e in exc.errors())
            raise SuiteError(f"{source}: {where}: {messages}") from None


def _check_seed_range(suite: Suite, where: str = "seeds") -> None:
    """Every evaluation env seed, ``evaluation.seed + 1000 · seed + rollout``, is a valid numpy seed."""
    evaluation = suite.evaluation
    highest = max(suite.seed_list())
    top = evaluation.seed + 1000 * highest + evaluation.rollouts - 1
    if top > MAX_ENV_SEED:
        limit = (MAX_ENV_SEED - evaluation.seed - evaluation.rollouts + 1) // 1000
        raise SuiteError(
            f"{suite.source}: {where}: seed {highest} gives evaluation env seeds up to {top:,} "
            f"(evaluation.seed + 1000 · seed + rollout), above numpy's largest seed {MAX_ENV_SEED:,}; "
            f"use seeds up to {limit:,} or a smaller evaluation.seed"
        )


def _validated(source: str, merged: dict[str, Any], profile: tuple[str, dict[str, Any]] | None) -> Suite:
    try:
        suite = Suite.model_validate(merged)
    except ValidationError as exc:
        raise _render_errors(source, exc.errors(), profile=profile) from None
    suite._source = source
    _check_agent_training(source, suite)
    if profile is None:
        _check_seed_range(suite)
    else:
        name, table = profile
        _check_seed_range(
            suite, f"profiles.{name}.seeds" if "seeds" in table else f"seeds (with profile '{name}')"
        )
    return suite


def parse_suite(raw: dict[str, Any], source: str, profile: str | None = None) -> Suite:
    """Validate a suite given as a dict (e.g. read from TOML), applying ``profile`` if given.

    The suite is validated without a profile and with each of its profiles applied, whichever is asked
    for: a mistake in a profile is refused before any run, with or without that profile.
    """
    if "profile" in raw:
        raise SuiteError(f"{source}: profile: unknown key; choose a profile with --profile")
    profiles = _profiles(source, raw)
    if profile is not None and profile not in profiles:
        from synbench.errors import did_you_mean

        valid = ", ".join(sorted(profiles)) or "(none defined)"
        raise SuiteError(
            f"{source}: unknown profile '{profile}'.{did_you_mean(profile, profiles)} "
            f"Profiles in this suite: {valid}."
        )
    chosen = _validated(source, raw, None)
    for name, table in profiles.items():
        applied = _validated(source, _apply_profile(source, raw, name, table), (name, raw["profiles"][name]))
        if name == profile:
            chosen = applied
    return chosen


def with_seed_count(suite: Suite, count: Any, where: str = "--seeds") -> Suite:
    """``suite`` with seeds 0..count−1 (``--seeds``), validated like a suite's ``seeds``."""
    try:
        _seeds(count)
    except ValueError as exc:
        raise SuiteError(f"{suite.source}: {where}: {exc}") from None
    changed = suite.model_copy(update={"seeds": count})
    _check_seed_range(changed, where)
    return changed


def load_suite(path: Path, profile: str | None = None) -> Suite:
    """Read and validate the suite file at ``path``, applying ``profile`` (e.g. ``"smoke"``)."""
    return parse_suite(read_toml(Path(path)), str(path), profile)
