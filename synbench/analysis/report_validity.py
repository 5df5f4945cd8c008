"""The validity of a store's synergy numbers: each configuration's (protocol, shape), judged once and kept.

For every agent configuration of a run (cells sharing an ``agent_label`` and an evaluation protocol),
:func:`configuration_cases` reads the protocol (variability, alignment) and the evaluation settings from
the cells' own records, and the shape (:class:`synbench.analysis.controls.ControlShape`) from their
checkpoints: J = the actuators, R = the rollouts, L = the median synergy window, the policies' movement and
saturation as the median of the checkpoints' ``movement`` and ``saturation`` metrics (a store written
before they existed: the movement estimated from ``energy_index``, the saturation 0, and said so). The
shape is rounded (:func:`rounded_shape`) so that near-equal configurations share one judgement.

:func:`store_validity` judges each distinct case once with :func:`synbench.analysis.validity.assess` (the
metrics registered now, by the names the store's metric table declares as synergy measures) and keeps the
verdicts in ``validity.json`` beside the store (written atomically; a read-only store is judged in memory
only). ``synbench run`` writes it when a run ends, every ``synbench report`` reads it and judges what is
missing, so the verdicts always follow from the store and the controls, never from a hand-written table.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from synbench.analysis.controls import ControlProtocol, ControlShape, protocol_name
from synbench.api import EvaluationSettings, WindowSpec
from synbench.variability import NO_VARIABILITY, Variability

VALIDITY_FILE = "validity.json"
VALIDITY_SCHEMA = "synbench.validity"

LEGACY_SYNERGY = {
    "sa": {"kind": "area", "across_trials": True},
    "spatial_sa": {"kind": "area", "across_trials": False},
    "synergy_count": {"kind": "count", "across_trials": False},
    "synergy_count_nmf": {"kind": "count", "across_trials": False},
}
"""The synergy measures of a store whose metric table predates the ``synergy`` declaration."""

SHAPE_SETTINGS = ("components", "variant", "rule", "static_signal_std", "degenerate_spread", "synergy_vaf")
"""The evaluation settings that move a synergy metric's values on the controls (part of a case's key)."""

MOVEMENT_GRID = (0.01, 0.015, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8)
"""Movements a shape is rounded to (log-spaced): near-equal policies share one judgement."""


@dataclass(frozen=True)
class Case:
    """One configuration's protocol and shape, and the settings its metrics were computed with.

    Attributes:
        label: the configuration (``agent_label``).
        protocol: its variability and alignment.
        shape: the rounded shape.
        settings: the cells' evaluation settings.
        shape_source: ``"measured"`` or why it is an estimate.
    """

    label: str
    protocol: ControlProtocol
    shape: ControlShape
    settings: EvaluationSettings
    shape_source: str = "measured"

    def key(self, metrics: Sequence[str]) -> str:
        """The cache key: the validity version, protocol, shape, the settings that move metrics, metrics."""
        from synbench.analysis.validity import VALIDITY_VERSION

        payload = {
            "version": VALIDITY_VERSION,
            "protocol": [self.protocol.variability.as_dict(), self.protocol.align],
            "shape": asdict(self.shape),
            "settings": {
                k: getattr(self.settings, k)
                for k in SHAPE_SETTINGS
            },
            "metrics": sorted(metrics),
        }
        text = json.dumps(payload, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def protocol_words(self) -> str:
        """E.g. ``motor noise on the applied action, std 0.02 of the action half-range; align peak``."""
        return f"{self.protocol.variability.words()}; align {self.protocol.align}"


def settings_from_dict(data: Mapping[str, Any]) -> EvaluationSettings:
    """A cell's stored ``settings`` (``asdict`` of :class:`~synbench.api.EvaluationSettings`) rebuilt."""
    window = dict(data.get("window") or {"kind": "fixed", "start": 0, "length": 1})
    noise = {k: v for k, v in (data.get("variability") or {"kind": "none"}).items() if v is not None}
    known = set(EvaluationSettings.__dataclass_fields__)
    values = {k: v for k, v in data.items() if k in known and k not in ("window", "variability")}
    return EvaluationSettings(
        **values,
        window=WindowSpec(**{k: v for k, v in window.items() if k in WindowSpec.__dataclass_fields__}),
        variability=NO_VARIABILITY if noise.get("kind", "none") == "none" else Variability(**noise),
    )


def rounded_shape(shape: ControlShape) -> ControlShape:
    """The shape with its window to 25 steps, movement to :data:`MOVEMENT_GRID`, saturation to 5 %."""
    window = max(20, round(shape.window / 25.0) * 25)
    movement = min(MOVEMENT_GRID, key=lambda m: abs(math.log(max(shape.movement, 1e-6) / m)))
    saturation = round(round(shape.saturation / 0.05) * 0.05, 2)
    return replace(shape, window=window, movement=movement, saturation=saturation)


def _median(values: Sequence[float | None]) -> float | None:
    finite = [float(v) for v in values if v is not None and math.isfinite(v)]
    return float(np.median(finite)) if finite else None


def _shape(members: Sequence[Mapping[str, Any]], settings: EvaluationSettings) -> tuple[ControlShape, str]:
    """The (unrounded) shape of one configuration's cells, from their checkpoints."""
    checkpoints = [c for cell in members for c in cell.get("checkpoints", [])]
    joints = len(members[0].get("actuators") or []) or 1
    windows = [c["window"][1] for c in checkpoints if c.get("window")]
    window = int(_median(windows) or settings.window.length or settings.steps)
    movement = _median([c.get("metrics", {}).get("movement") for c in checkpoints])
    saturation = _median([c.get("metrics", {}).get("saturation") for c in checkpoints])
    source = "measured"
    if movement is None:
        index = _median([c.get("metrics", {}).get("energy_index") for c in checkpoints])
        movement = math.sqrt(index / (settings.steps * joints)) if index else 0.15
        source = (
            "movement estimated from energy_index (RMS of the applied control, the store predates the "
            "movement metric)"
            if index
            else "movement unknown (assumed 0.15)"
        )
    shape = ControlShape(
        joints=joints,
        rollouts=settings.rollouts,
        window=window,
        movement=float(movement),
        saturation=float(saturation or 0.0),
        dt=float(members[0].get("dt") or 0.02),
    )
    return shape, source


def configuration_cases(cells: Sequence[Mapping[str, Any]]) -> list[Case]:
    """Each configuration × protocol of a report's cell entries (with ``checkpoints``) as a :class:`Case`.

    Cells without stored ``settings`` (a report built by hand) are skipped; a configuration with no
    finished cell has no shape yet and is skipped too.
    """
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for cell in cells:
        if cell.get("status") != "done" or not cell.get("settings"):
            continue
        settings = cell["settings"]
        protocol = json.dumps([settings.get("variability"), settings.get("align")], sort_keys=True)
        groups.setdefault((cell["agent_label"], protocol), []).append(cell)
    cases = []
    for (label, _), members in groups.items():
        settings = settings_from_dict(members[0]["settings"])
        shape, source = _shape(members, settings)
        protocol = ControlProtocol(
            protocol_name(settings.variability, settings.align), settings.variability, settings.align
        )
        cases.append(Case(label, protocol, rounded_shape(shape), settings, source))
    return cases


def synergy_metric_names(metric_table: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The store's per-checkpoint synergy measures: name → ``{"kind", "across_trials"}``."""
    found = {}
    for row in metric_table.get("checkpoint", []):
        if "synergy" in row:
            if row["synergy"]:
                found[row["name"]] = row["synergy"]
        elif row["name"] in LEGACY_SYNERGY:
            found[row["name"]] = LEGACY_SYNERGY[row["name"]]
    return found


def _read_cache(root: Path | None) -> dict[str, Any]:
    if root is None:
        return {}
    try:
        data = json.loads((Path(root) / VALIDITY_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data.get("entries", {}) if isinstance(data, dict) and data.get("schema") == VALIDITY_SCHEMA else {}


def _write_cache(root: Path, entries: Mapping[str, Any]) -> None:
    """Keep the verdicts beside the store; a store that cannot be written is judged in memory only."""
    from synbench.errors import StoreError
    from synbench.store import atomic_write_text

    document = {"schema": VALIDITY_SCHEMA, "schema_version": 1, "entries": dict(entries)}
    with contextlib.suppress(OSError, StoreError):
        atomic_write_text(Path(root) / VALIDITY_FILE, json.dumps(document, indent=1, sort_keys=True) + "\n")


_MEMO: dict[str, dict[str, Any]] = {}
"""Verdicts judged in this process, by case key (a test session or a robustness grid judges each once)."""


def store_validity(
    cells: Sequence[Mapping[str, Any]],
    metric_table: Mapping[str, Any],
    root: Path | None = None,
    metrics: Sequence[Any] | None = None,
) -> list[dict[str, Any]]:
    """The verdicts of every configuration of a run, judged where they are not kept yet.

    Args:
        cells: the report's cell entries (with ``checkpoints`` and ``settings``).
        metric_table: the run's stored metric table.
        root: the results directory (``validity.json`` is read and written there); ``None``: in memory.
        metrics: the metric objects to measure (default: the registered ones).

    Returns:
        One entry per case: ``{"key", "labels", "protocol", "protocol_words", "shape", "shape_source",
        "settings", "seconds", "verdicts": {metric: verdict dict}}``; a synergy metric whose plugin is not
        installed is ``not assessed`` with that reason.
    """
    from synbench.analysis.validity import timed_assess

    wanted = synergy_metric_names(metric_table)
    cases = configuration_cases(cells)
    if not wanted or not cases:
        return []
    if metrics is None:
        from synbench.plugins import load_plugins

        metrics = load_plugins().metrics.in_registration_order()
    objects = [m for m in metrics if m.name in wanted and getattr(m, "synergy", None) is not None]
    cache, changed, entries = _read_cache(root), False, {}
    for case in cases:
        key = case.key(list(wanted))
        entry = entries.get(key) or cache.get(key) or _MEMO.get(key)
        if entry is None:
            verdicts, seconds = timed_assess(objects, case.shape, case.protocol, case.settings)
            entry = {
                "protocol": case.protocol.name,
                "protocol_words": case.protocol_words(),
                "shape": asdict(case.shape),
                "shape_words": case.shape.words(),
                "shape_source": case.shape_source,
                "settings": {"variant": case.settings.variant, "components": case.settings.components},
                "seconds": round(seconds, 3),
                "verdicts": {name: v.as_dict() for name, v in verdicts.items()},
            }
            for name in wanted:
                entry["verdicts"].setdefault(
                    name,
                    {"metric": name, "status": "not assessed", "reasons": ["its plugin is not installed"]},
                )
            _MEMO[key], changed = entry, True
        if key not in cache:
            cache[key], changed = entry, True
        labels = entries.setdefault(key, {**entry, "labels": []})["labels"]
        labels.append(case.label)
    if changed and root is not None:
        _write_cache(root, cache)
    return [{"key": key, **entry} for key, entry in entries.items()]


def column_validity(
    entries: Sequence[Mapping[str, Any]], label: str, definitions: Sequence[Any]
) -> dict[str, dict[str, Any]]:
    """One table's validity per run-level column.

    ``{run metric: {"status", "reasons", "source", "protocol", "protocol_words", "shape_words",
    "shape_source", "key"}}``. A run-level value (FSA, SEA, …) has the verdict of the per-checkpoint
    metric it reduces (``source``); columns of other metrics are absent.
    """
    entry = next((e for e in entries if label in e.get("labels", ())), None)
    if entry is None:
        return {}
    found = {}
    for definition in definitions:
        verdict = entry["verdicts"].get(definition.source)
        if verdict is None:
            continue
        found[definition.name] = {
            "status": verdict["status"],
            "reasons": list(verdict.get("reasons", [])),
            "source": definition.source,
            "protocol": entry["protocol"],
            "protocol_words": entry["protocol_words"],
            "shape_words": entry["shape_words"],
            "shape_source": entry["shape_source"],
            "key": entry["key"],
        }
    return found


def report_metric_validity(report: Mapping[str, Any], metric: str) -> dict[str, Any] | None:
    """A run-level ``metric``'s validity over a JSON report's tables, or ``None`` for no synergy measure.

    Returns:
        ``{"status", "tasks": {label: status}, "reasons": [...], "protocols": [...]}``: ``"fail"`` if it
        fails in any table that judges it, ``"pass"`` if it passes in every one, ``"not assessed"``
        otherwise; the reasons and protocols of the tables where it fails (or all, where none fails).
    """
    judged = {
        t["agent"]: t["validity"][metric] for t in report.get("tables", []) if metric in t.get("validity", {})
    }
    if not judged:
        return None
    statuses = [entry["status"] for entry in judged.values()]
    status = "pass" if all(s == "pass" for s in statuses) else "not assessed"
    status = "fail" if "fail" in statuses else status
    shown = [e for e in judged.values() if e["status"] == "fail"] or list(judged.values())
    return {
        "status": status,
        "tasks": {label: entry["status"] for label, entry in judged.items()},
        "reasons": list(dict.fromkeys(r for e in shown for r in e.get("reasons", []))),
        "protocols": list(dict.fromkeys(e["protocol"] for e in shown)),
    }
