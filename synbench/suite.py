"""Suite files: TOML → validated pydantic models, with errors as file → key path → message.

The format is documented in docs/suites.md. Stage 1 (this module) checks the file's structure and
types without any plugin; stage 2 (:func:`synbench.cells.expand_cells`) resolves agent and
algorithm names and parameters against the loaded plugins.
"""

from __future__ import annotations

import copy
import sys
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from synbench.errors import SuiteError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

PROFILES = ("paper", "quick", "smoke")
"""The standard profile names every standard suite defines (a suite may add others)."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SuiteMeta(_Strict):
    """The ``[suite]`` table."""

    name: str = Field(description="Suite name; the default results directory is results/<name>.")
    description: str = Field("", description="One paragraph: what the suite reproduces.")
    thesis: str = Field("", description="Where in the thesis the study comes from (e.g. 'ch. 2.2').")


class Sweep(_Strict):
    """A sweep over one agent parameter: one agent configuration per value."""

    param: str = Field(description="The agent parameter to sweep.")
    values: list[Any] = Field(min_length=1, description="The values, one configuration each.")


class AgentEntry(_Strict):
    """One ``[[agents]]`` entry."""

    name: str = Field(description="Registered agent name (see `synbench agents`).")
    label: str | None = Field(None, description="Table label; defaults to the name and parameters.")
    params: dict[str, Any] = Field(default_factory=dict, description="Agent parameters.")
    sweep: Sweep | None = Field(None, description="Sweep one parameter over several values.")


class AlgorithmEntry(_Strict):
    """One ``[algorithms.<name>]`` table."""

    hyperparameters: dict[str, Any] = Field(default_factory=dict, description="Overrides of the defaults.")


class WindowOverride(_Strict):
    """Override of the agent's synergy window."""

    kind: Literal["distance", "fixed"] | None = None
    start: int | None = Field(None, ge=0)
    distance: float | None = Field(None, gt=0)
    length: int | None = Field(None, ge=1)


class Evaluation(_Strict):
    """The ``[evaluation]`` table: how every checkpoint is evaluated."""

    rollouts: int = Field(10, ge=2, description="R deterministic rollouts per checkpoint (>= 2).")
    steps: int = Field(1000, ge=2, description="T env steps per rollout.")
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
    seed: int = Field(1_000_003, description="Seed offset of the evaluation envs (separate from training).")

    @model_validator(mode="after")
    def _components_fit(self) -> Evaluation:
        if self.components is not None and self.components > self.rollouts:
            raise ValueError(f"components ({self.components}) cannot exceed rollouts ({self.rollouts})")
        return self


class Training(_Strict):
    """The ``[training]`` table: budget and checkpoint schedule, in env steps."""

    steps: int = Field(gt=0, description="Training budget per cell in env steps (> 0).")
    checkpoints: int | None = Field(
        None, gt=0, description="Number of evenly spaced checkpoints (default 30, the thesis's grid)."
    )
    checkpoint_every: int | None = Field(None, gt=0, description="Checkpoint interval in env steps.")
    device: str = Field("cpu", description="Torch device for algorithms that use one.")

    @model_validator(mode="after")
    def _one_schedule(self) -> Training:
        if self.checkpoints is not None and self.checkpoint_every is not None:
            raise ValueError("give either 'checkpoints' or 'checkpoint_every', not both")
        every = self.checkpoint_every
        if every is not None and every > self.steps:
            raise ValueError(f"checkpoint_every ({every}) exceeds the budget steps ({self.steps})")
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


Seeds = int | list[int]


class Profile(_Strict):
    """A ``[profiles.<name>]`` table: overrides applied over the suite's own settings."""

    description: str = ""
    seeds: Seeds | None = None
    training: dict[str, Any] = Field(default_factory=dict)
    evaluation: dict[str, Any] = Field(default_factory=dict)
    algorithms: dict[str, AlgorithmEntry] = Field(default_factory=dict)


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

    @field_validator("seeds")
    @classmethod
    def _valid_seeds(cls, value: Seeds) -> Seeds:
        if isinstance(value, int) and value < 1:
            raise ValueError("seeds must be a positive count or a non-empty list of integers")
        if isinstance(value, list) and (not value or len(set(value)) != len(value)):
            raise ValueError("a seed list must be non-empty and without repeats")
        return value

    def seed_list(self) -> list[int]:
        """The seeds of every cell."""
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)


# --------------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------------
def _key_path(loc: tuple[Any, ...]) -> str:
    path = ""
    for part in loc:
        path += f"[{part}]" if isinstance(part, int) else (f".{part}" if path else str(part))
    return path or "(top level)"


def _render_validation_error(source: str, exc: ValidationError, prefix: str = "") -> SuiteError:
    lines = []
    for error in exc.errors():
        loc = tuple(p for p in error["loc"] if p not in ("function-after[_one_schedule(), Training]",))
        path = _key_path(((prefix,) if prefix else ()) + loc)
        message = error["msg"].removeprefix("Value error, ")
        if error["type"] == "extra_forbidden":
            message = "unknown key; remove it or check its spelling (see docs/suites.md)"
        elif error["type"] == "missing":
            message = "required key is missing"
        elif "input" in error and error["type"] not in ("missing",):
            message += f" (got {error['input']!r})"
        lines.append(f"{source}: {path}: {message}")
    return SuiteError("\n".join(lines))


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file, with errors naming the file and the line."""
    path = Path(path)
    if not path.is_file():
        raise SuiteError(
            f"{path}: no such suite file. Standard suites live in suites/ (e.g. suites/locomotion.toml)."
        )
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SuiteError(f"{path}: TOML syntax error: {exc}") from None
    except UnicodeDecodeError as exc:
        raise SuiteError(f"{path}: not a UTF-8 text file ({exc.reason})") from None


def _deep_merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    merged = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _deep_merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def _apply_profile(source: str, raw: dict[str, Any], profile: str | None) -> dict[str, Any]:
    profiles_raw = raw.get("profiles", {})
    if not isinstance(profiles_raw, dict):
        raise SuiteError(f"{source}: profiles: must be a table of [profiles.<name>] tables")
    profiles: dict[str, Profile] = {}
    for name, table in profiles_raw.items():
        try:
            profiles[name] = Profile.model_validate(table)
        except ValidationError as exc:
            raise _render_validation_error(source, exc, prefix=f"profiles.{name}") from None
    if profile is None:
        return raw
    if profile not in profiles:
        from synbench.errors import did_you_mean

        valid = ", ".join(sorted(profiles)) or "(none defined)"
        raise SuiteError(
            f"{source}: unknown profile '{profile}'.{did_you_mean(profile, profiles)} "
            f"Profiles in this suite: {valid}."
        )
    override = profiles_raw[profile]
    merged = dict(raw)
    for key in ("training", "evaluation"):
        if key in override:
            base = dict(raw.get(key, {}))
            if key == "training" and {"checkpoints", "checkpoint_every"} & set(override[key]):
                base.pop("checkpoints", None)  # a profile's schedule replaces the suite's, whichever kind
                base.pop("checkpoint_every", None)
            merged[key] = _deep_merge(base, override[key])
    if "seeds" in override:
        merged["seeds"] = override["seeds"]
    for algo, table in override.get("algorithms", {}).items():
        if algo not in raw.get("algorithms", {}):
            raise SuiteError(
                f"{source}: profiles.{profile}.algorithms.{algo}: overrides an algorithm the suite does "
                f"not list; add [algorithms.{algo}] first"
            )
        merged.setdefault("algorithms", {})
        merged["algorithms"] = _deep_merge(merged["algorithms"], {algo: table})
    merged["profile"] = profile
    return merged


def parse_suite(raw: dict[str, Any], source: str, profile: str | None = None) -> Suite:
    """Validate a suite given as a dict (e.g. read from TOML), applying ``profile`` if given."""
    if "profile" in raw:
        raise SuiteError(f"{source}: profile: unknown key; choose a profile with --profile")
    merged = _apply_profile(source, raw, profile)
    try:
        return Suite.model_validate(merged)
    except ValidationError as exc:
        raise _render_validation_error(source, exc) from None


def load_suite(path: Path, profile: str | None = None) -> Suite:
    """Read and validate the suite file at ``path``, applying ``profile`` (e.g. ``"smoke"``)."""
    return parse_suite(read_toml(Path(path)), str(path), profile)
