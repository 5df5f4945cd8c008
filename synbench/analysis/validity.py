"""Which synergy numbers measure synergy: every synergy metric checked on controls at a run's own shape.

A synergy metric is valid for a protocol and a shape, not in general: docs/controls.md shows the
spatiotemporal areas failing under noise with peak alignment and the spatial area passing. This module
measures each metric that declares a :class:`synbench.SynergyMeasure` on the controls of
:mod:`synbench.analysis.controls`, built at a run's own shape
(:class:`~synbench.analysis.controls.ControlShape`: joints, rollouts, window, the policies' movement and
saturation) under its protocol (variability, alignment), with its own evaluation settings (R² variant, rule,
components, thresholds), through the metric's own ``measure`` — exactly as a checkpoint is measured — and
decides (:func:`judge`):

- **ranked by k**: in every family of positive controls (open loop at the run's movement, open loop
  saturating, closed loop) the value, averaged over the control seeds, falls strictly as k grows for an
  area, rises strictly over k < J for a count (and does not fall to k = J: a full-dimensional mixing
  shows only its mixing matrix's few strong directions to any covariance method);
- **negative controls ok**: a still policy, a PD controller holding still and R copies of one rollout
  (copies only for a measure across trials) are flagged by the analysis, or read no more synergy than
  the k = J policy (an area not above its; a count not below its, or 0: nothing found);
- **pass** when both hold; **fail** with the reasons (does not rank k; copies score as coordination; a
  still policy scores as coordination); **not assessed** when the metric has no value on the controls
  (it needs signals they lack, e.g. a task Jacobian).

:func:`assess` is the whole decision for one (protocol, shape); :mod:`synbench.analysis.report_validity` finds
a store's (protocol, shape) pairs, caches the verdicts beside the store and attaches them to the report.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from synbench.analysis import controls
from synbench.analysis.checkpoint_context import CheckpointContext, measure
from synbench.analysis.controls import CONTROL_SEEDS, ControlProtocol, ControlShape
from synbench.api import EvaluationSettings
from synbench.metric_table import SynergyMeasure

VALIDITY_VERSION = 1
"""Bumped whenever the controls or the rule change: verdicts cached under another version are recomputed."""

Status = Literal["pass", "fail", "not assessed"]

FAMILIES = ("matched", "saturating", "closed loop")
"""The positive controls' families, in the order reasons name them."""


@dataclass(frozen=True)
class Observation:
    """One control batch's value of one metric and whether the analysis flagged the batch."""

    value: float | None
    flag: str | None


@dataclass(frozen=True)
class Verdict:
    """Whether one metric measures synergy at one (protocol, shape), and why.

    Attributes:
        metric: the per-checkpoint metric's name.
        status: ``"pass"``, ``"fail"`` or ``"not assessed"``.
        reasons: why it fails (or is not assessed), each a short phrase; empty for a pass.
        families: family → {k: the value averaged over the control seeds, or ``None``}.
        negatives: negative control → ``{"value", "flagged", "ok"}``.
    """

    metric: str
    status: Status
    reasons: tuple[str, ...] = ()
    families: Mapping[str, Mapping[int, float | None]] = field(default_factory=dict)
    negatives: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (k as string keys)."""
        return {
            "metric": self.metric,
            "status": self.status,
            "reasons": list(self.reasons),
            "families": {f: {str(k): v for k, v in ks.items()} for f, ks in self.families.items()},
            "negatives": {n: dict(v) for n, v in self.negatives.items()},
        }


# --------------------------------------------------------------------------------------------------
# measuring the controls
# --------------------------------------------------------------------------------------------------
def control_batches(shape: ControlShape, protocol: ControlProtocol) -> Iterable[tuple[str, int | None, Any]]:
    """Every control batch of one (protocol, shape): ``(control, k, batch)``.

    ``control`` is a family of :data:`FAMILIES` (with its k) or a negative control (``"still"``,
    ``"hold"``, ``"copies"``; k ``None``); each positive control once per seed of
    :data:`~synbench.analysis.controls.CONTROL_SEEDS`, the noise of seed s drawn
    from rollout seeds 1000·s + r.
    """
    variability = protocol.variability
    for seed in CONTROL_SEEDS:
        noise = 1000 * seed
        for family in ("matched", "saturating"):
            for k in shape.latents():
                actions = controls.latent_actions(k, shape, seed, family)
                yield family, k, controls.apply_protocol(actions, variability, noise)
        if shape.closed_loop_latents():
            movement = controls.closed_loop_movement(shape, seed)
            for k in shape.closed_loop_latents():
                yield "closed loop", k, controls.closed_loop_batch(k, shape, variability, seed, movement)
        copies = controls.copied_actions(shape, seed)
        yield "copies", None, controls.apply_protocol(copies, variability, noise)
    yield "still", None, controls.apply_protocol(controls.still_actions(shape), variability, 0)
    if shape.joints >= 4:
        yield "hold", None, controls.closed_loop_batch(None, shape, variability, 0)


def observe(
    metrics: Sequence[Any], shape: ControlShape, protocol: ControlProtocol, base: EvaluationSettings | None
) -> dict[str, list[tuple[str, int | None, Observation]]]:
    """Every metric's value on every control batch: metric name → ``[(control, k, observation)]``."""
    info = controls.control_info(shape.joints, shape.window)
    settings = controls.control_settings(base, protocol, shape)
    found: dict[str, list[tuple[str, int | None, Observation]]] = {m.name: [] for m in metrics}
    for control, k, batch in control_batches(shape, protocol):
        context = CheckpointContext(batch, info, settings)
        flag = context.analysis.flag_reason
        for metric in metrics:
            try:
                value = measure(metric, context)
            except (ValueError, ArithmeticError):  # a metric undefined on a synthetic batch
                value = None
            finite = value is not None and np.isfinite(value)
            found[metric.name].append((control, k, Observation(float(value) if finite else None, flag)))
    return found


# --------------------------------------------------------------------------------------------------
# the rule
# --------------------------------------------------------------------------------------------------
def _mean(values: list[float | None]) -> float | None:
    return None if not values or any(v is None for v in values) else float(np.mean(values))


def _ranked(means: Mapping[int, float | None], kind: str, joints: int) -> bool:
    """Whether ``means`` (k ascending → value) rank k: an area strictly falling, a count rising."""
    ks = sorted(means)
    values = [means[k] for k in ks]
    if len(ks) < 2 or any(v is None for v in values):
        return False
    if kind == "area":
        return all(a > b for a, b in itertools.pairwise(values))
    below = [means[k] for k in ks if k < joints]
    rising = all(a < b for a, b in itertools.pairwise(below))
    return rising and (joints not in means or len(below) == 0 or means[joints] >= below[-1])


def _reads_synergy(value: float | None, reference: float | None, kind: str) -> bool:
    """Whether a negative control's value reads more synergy than the k = J policy's (``reference``)."""
    if value is None or reference is None:
        return False
    if kind == "area":
        return value > reference + 1e-9
    return 0 < value < reference - 1e-9


NEGATIVE_REASONS = {
    "still": "a still policy scores as coordination",
    "hold": "a PD controller holding still scores as coordination",
    "copies": "copies of one rollout score as coordination",
}
"""The reason of each failed negative control (the values are in the verdict's ``negatives``)."""


def judge(
    name: str, synergy: SynergyMeasure, observations: list[tuple[str, int | None, Observation]], joints: int
) -> Verdict:
    """The verdict of one metric from its observations on the controls (see the module docstring)."""
    if all(o.value is None for _, _, o in observations):
        return Verdict(name, "not assessed", ("no value on the controls (it needs signals they lack)",))
    families: dict[str, dict[int, float | None]] = {}
    for family in FAMILIES:
        by_k: dict[int, list[float | None]] = {}
        for control, k, o in observations:
            if control == family and k is not None:
                by_k.setdefault(k, []).append(o.value)
        if by_k:
            families[family] = {k: _mean(v) for k, v in sorted(by_k.items())}
    unranked = [f for f, means in families.items() if not _ranked(means, synergy.kind, joints)]
    reasons = [f"does not rank k ({', '.join(unranked)})"] if unranked else []
    reference = families.get("matched", {}).get(joints)
    negatives: dict[str, dict[str, Any]] = {}
    for control in ("still", "hold", "copies"):
        seen = [o for c, _, o in observations if c == control]
        if not seen or (control == "copies" and not synergy.across_trials):
            continue
        unflagged = [o.value for o in seen if o.flag is None and o.value is not None]
        value = float(np.mean(unflagged)) if unflagged else None
        ok = not _reads_synergy(value, reference, synergy.kind)
        negatives[control] = {"value": value, "flagged": len(unflagged) == 0, "ok": ok}
        if not ok:
            reasons.append(NEGATIVE_REASONS[control])
    return Verdict(name, "fail" if reasons else "pass", tuple(reasons), families, negatives)


def assess(
    metrics: Sequence[Any],
    shape: ControlShape,
    protocol: ControlProtocol,
    base: EvaluationSettings | None = None,
) -> dict[str, Verdict]:
    """The verdict of every metric of ``metrics`` that declares a synergy measure, at one (protocol, shape).

    Args:
        metrics: metric objects (:class:`synbench.api.Metric`); those without ``synergy`` are skipped.
        shape: the run's shape.
        protocol: the run's protocol.
        base: the run's evaluation settings (R² variant, rule, components, thresholds); ``None``: defaults.
    """
    chosen = [m for m in metrics if getattr(m, "synergy", None) is not None]
    if not chosen:
        return {}
    observations = observe(chosen, shape, protocol, base)
    return {m.name: judge(m.name, m.synergy, observations[m.name], shape.joints) for m in chosen}


def timed_assess(
    metrics: Sequence[Any], shape: ControlShape, protocol: ControlProtocol, base: EvaluationSettings | None
) -> tuple[dict[str, Verdict], float]:
    """:func:`assess` and the seconds it took (reports state the cost)."""
    started = time.perf_counter()
    verdicts = assess(metrics, shape, protocol, base)
    return verdicts, time.perf_counter() - started


def validity_table(
    metrics: Sequence[Any],
    shape: ControlShape = controls.ARM_SHAPE,
    protocols: Sequence[ControlProtocol] = controls.PROTOCOLS,
    variants: Sequence[str] = ("reference", "vaf", "ral"),
) -> list[dict[str, Any]]:
    """The verdicts docs/controls.md shows: every synergy metric × protocol at one shape.

    ``sa`` (the spatiotemporal area) is judged once per R² variant of ``variants`` and named
    ``sa:<variant>``; every other metric once (its value does not depend on the variant).

    Returns:
        One row per metric × protocol: ``{"metric", "protocol", **Verdict.as_dict()}`` (k as str keys).
    """
    rows = []
    for protocol in protocols:
        for variant in variants:
            base = controls.control_settings(None, protocol, shape)
            base = replace(base, variant=variant)  # type: ignore[arg-type]
            chosen = [m for m in metrics if m.name == "sa" or variant == variants[0]]
            for name, verdict in assess(chosen, shape, protocol, base).items():
                label = f"sa:{variant}" if name == "sa" else name
                rows.append({**verdict.as_dict(), "metric": label, "protocol": protocol.name})
    order = {name: i for i, name in enumerate(dict.fromkeys(r["metric"] for r in rows))}
    return sorted(rows, key=lambda r: (order[r["metric"]], [p.name for p in protocols].index(r["protocol"])))


__all__ = [
    "FAMILIES",
    "VALIDITY_VERSION",
    "Observation",
    "Verdict",
    "assess",
    "control_batches",
    "judge",
    "observe",
    "timed_assess",
    "validity_table",
]
