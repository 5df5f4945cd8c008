"""Profiles: a ``[profiles.<name>]`` table validated on its own, then laid over the suite it belongs to.

Every layer goes through the one overlay rule (:func:`synbench.config.overlay.overlay`); the layers of each
setting are listed in docs/suites.md ("How layers combine"). The merged tables are validated by
:mod:`synbench.config.suite` afterwards.
"""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from synbench.config.overlay import overlay
from synbench.config.suite_errors import _render_errors
from synbench.config.suite_model import Evaluation, Profile, TrainingOverride
from synbench.errors import SuiteError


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
