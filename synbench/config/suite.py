"""Suite files: TOML → validated pydantic models, with errors as file → key path → message.

The format is documented in docs/suites.md. Stage 1 (this module) checks the file's structure and
types without any plugin: :func:`load_suite` reads a file, lays the chosen profile over it
(:mod:`synbench.config.suite_profiles`, by the one overlay rule of :mod:`synbench.config.overlay`)
and validates the result against the schema (:mod:`synbench.config.suite_model`, re-exported here),
every error one line naming the key path (:mod:`synbench.config.suite_errors`); stage 2
(:func:`synbench.execution.cells.expand_cells`) resolves agent and algorithm names and parameters against the
loaded plugins.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from synbench.config.agent_configurations import AgentConfiguration, agent_configurations
from synbench.config.suite_errors import _key_path, _render_errors
from synbench.config.suite_model import (
    MAX_CHECKPOINTS,
    MAX_DEPTH,
    MAX_ENV_SEED,
    MAX_ERROR_LINES,
    MAX_EVALUATION_STEPS,
    MAX_LABEL,
    MAX_MOTOR_NOISE,
    MAX_ROLLOUT_STEPS,
    MAX_ROLLOUTS,
    MAX_SEED,
    MAX_SEEDS,
    MAX_STEPS,
    MAX_VARIABILITY_SCALE,
    PROFILES,
    SUITE_NAME_PATTERN,
    VARIABILITY_EXAMPLE,
    AgentEntry,
    AlgorithmEntry,
    CheckTable,
    Device,
    Evaluation,
    EvaluationOverride,
    KeepModels,
    MotorNoiseTable,
    NoVariabilityTable,
    PolicySamplingTable,
    Profile,
    Seeds,
    SignalNoiseTable,
    StartSpreadTable,
    Suite,
    SuiteMeta,
    Sweep,
    Training,
    TrainingOverride,
    VariabilityTable,
    WindowOverride,
    _seeds,
)
from synbench.config.suite_profiles import _apply_profile, _profiles
from synbench.errors import SuiteError

__all__ = [
    "MAX_CHECKPOINTS",
    "MAX_DEPTH",
    "MAX_ENV_SEED",
    "MAX_ERROR_LINES",
    "MAX_EVALUATION_STEPS",
    "MAX_LABEL",
    "MAX_MOTOR_NOISE",
    "MAX_ROLLOUTS",
    "MAX_ROLLOUT_STEPS",
    "MAX_SEED",
    "MAX_SEEDS",
    "MAX_STEPS",
    "MAX_VARIABILITY_SCALE",
    "PROFILES",
    "SUITE_NAME_PATTERN",
    "VARIABILITY_EXAMPLE",
    "AgentConfiguration",
    "AgentEntry",
    "AlgorithmEntry",
    "CheckTable",
    "Device",
    "Evaluation",
    "EvaluationOverride",
    "KeepModels",
    "MotorNoiseTable",
    "NoVariabilityTable",
    "PolicySamplingTable",
    "Profile",
    "Seeds",
    "SignalNoiseTable",
    "StartSpreadTable",
    "Suite",
    "SuiteMeta",
    "Sweep",
    "Training",
    "TrainingOverride",
    "VariabilityTable",
    "WindowOverride",
    "agent_configurations",
    "load_suite",
    "parse_suite",
    "read_toml",
    "with_seed_count",
]

from synbench.config.toml_depth import too_deep

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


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
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SuiteError(f"{path}: TOML syntax error: {exc}") from None
    except UnicodeDecodeError as exc:
        raise SuiteError(f"{path}: not a UTF-8 text file ({exc.reason})") from None
    except RecursionError:  # the parser recurses per level: say where from the text itself
        raise SuiteError(_too_deep_message(path, text, None)) from None
    where = _too_deep(data)
    if where is not None:
        raise SuiteError(_too_deep_message(path, text, where))
    return data


def _too_deep_message(path: Path, text: str, where: str | None) -> str:
    """One line: the line and key path where the nesting starts, the limit, and what to do."""
    found = too_deep(text, MAX_DEPTH)  # None: not found by the scan (it should not happen): the parsed path
    place = f"line {found.line}: {found.path or '(top level)'}" if found is not None else where or "(unknown)"
    return (
        f"{path}: {place}: tables or arrays nested more than {MAX_DEPTH} levels deep from here; a suite "
        "file nests at most {MAX_DEPTH} levels: give the value fewer levels (a [table] per level, or a "
        "flat table of keys)".replace("{MAX_DEPTH}", str(MAX_DEPTH))
    )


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
