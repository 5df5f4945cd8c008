"""Figures of the postural synergies (docs/metrics.md §13): VAF against components, loadings, training.

- :func:`postural_synergies` (across tables): per algorithm, the VAF of k = 1..J postural synergies of the
  final checkpoint's postures (each rollout's joint angles after its last step) — one curve per task, the
  mean of its seeds' curves, and the curve of all of them pooled (every task, seed and rollout, each cell's
  postures about their own mean: separately trained policies differ in their mean posture, and two such
  means alone would read as one synergy of 100 %), with the chance curve of the pooled postures (each
  joint's angles permuted independently) and Santello, Flanders & Soechting's 80 % line — above the first
  two pooled synergies drawn as loadings on the joints;
- :func:`postures_over_training` (per table): ``posture_vaf2`` at every checkpoint, mean ± sd over seeds
  per algorithm, beside its chance level.

Both read the cells whose agent names posture joints (the cell's ``posture_joints``, indices into its
``actuators``) and return ``None`` where none does; :func:`postural_synergies` needs the store's rollouts.
Labels are drawn literally (``$`` escaped).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from synbench import RolloutBatch, final_postures, posture_synergies
from synbench_reports.escaping import mathtext_literal

Report = Mapping[str, Any]

SANTELLO_LEVEL = 0.8
"""Santello, Flanders & Soechting (1998): two postural synergies explain more than 80 % of 57 grasps."""


def _posture_cells(report: Report, label: str | None = None) -> list[Mapping[str, Any]]:
    return [
        c
        for c in report.get("cells", [])
        if c.get("status") == "done"
        and c.get("checkpoints")
        and len(c.get("posture_joints") or ()) >= 2
        and (label is None or c["agent_label"] == label)
    ]


def _final_postures(store_root: Path | None, cell: Mapping[str, Any]) -> np.ndarray | None:
    """(R, J) joint angles after each rollout's last step at the cell's final checkpoint, or ``None``."""
    relative = cell["checkpoints"][-1].get("rollout_file")
    if store_root is None or not relative:
        return None
    root = Path(store_root).resolve()
    path = (root / relative).resolve()
    if not path.is_relative_to(root) or not path.is_file():
        return None
    batch = RolloutBatch.load(path)
    if batch.qpos is None:
        return None
    return final_postures(batch.qpos, list(cell["posture_joints"]))


def _measurable(postures: np.ndarray) -> bool:
    """N postures of J joints show their synergies only with N >= J + 1 (synbench.metrics.postures)."""
    return postures.shape[0] >= postures.shape[1] + 1 and postures.shape[1] >= 2


def _joint_names(cell: Mapping[str, Any]) -> tuple[str, ...]:
    actuators = list(cell.get("actuators") or ())
    return tuple(str(actuators[i]) if i < len(actuators) else f"joint {i}" for i in cell["posture_joints"])


def _curves(report: Report, store_root: Path | None) -> dict[str, dict[str, Any]]:
    """Per algorithm: each task's mean VAF curve, the pooled postures and their joints."""
    groups: dict[str, dict[str, Any]] = {}
    for cell in _posture_cells(report):
        final = _final_postures(store_root, cell)
        if final is None or not _measurable(final) or float(np.var(final, axis=0).sum()) <= 0:
            continue
        joints = _joint_names(cell)
        entry = groups.setdefault(cell["algorithm"], {"tasks": {}, "pooled": [], "joints": joints})
        entry["tasks"].setdefault(cell["agent_label"], []).append(posture_synergies(final).vaf)
        if joints == entry["joints"]:  # pooled only over tasks whose postures are the same joints
            entry["pooled"].append(final - final.mean(axis=0))  # each cell about its own mean posture
    return groups


def postural_synergies(report: Report, store_root: Path | None = None) -> Figure | None:
    """VAF vs number of postural synergies per algorithm, and the first two pooled synergies' loadings."""
    groups = _curves(report, store_root)
    if not groups:
        return None
    from matplotlib import colormaps

    columns = len(groups)
    joints = max(len(g["joints"]) for g in groups.values())
    fig = Figure(figsize=(max(4.6, 0.24 * joints + 1.4) * columns, 7.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.asarray(fig.subplots(2, columns, squeeze=False))
    cmap = colormaps["tab10"]
    for col, (algorithm, group) in enumerate(groups.items()):
        top, bottom = axes[0, col], axes[1, col]
        for i, (task, curves) in enumerate(group["tasks"].items()):
            curve = np.mean(curves, axis=0)
            k = np.arange(1, curve.size + 1)
            top.plot(
                k,
                curve,
                marker=".",
                lw=1.0,
                color=cmap(i % 10),
                label=mathtext_literal(f"{task} (mean of {len(curves)} seeds)"),
            )
        pooled = np.concatenate(group["pooled"]) if group["pooled"] else None
        if pooled is not None and _measurable(pooled):
            found = posture_synergies(pooled)
            k = np.arange(1, found.vaf.size + 1)
            top.plot(
                k,
                found.vaf,
                color="black",
                lw=2.0,
                label=mathtext_literal(f"pooled (N = {found.n_postures})"),
            )
            top.plot(
                k, found.chance, color="black", lw=1.0, ls="--", label="pooled, joints permuted (chance)"
            )
            _loadings(bottom, found.synergies[:2], found.vaf, group["joints"])
        else:
            bottom.set_axis_off()
        top.axhline(SANTELLO_LEVEL, color="grey", lw=0.8, ls=":")
        top.annotate("human grasps: 2 PCs > 80 % (Santello et al. 1998)", (2, SANTELLO_LEVEL), fontsize=7,
                     xytext=(3, -10), textcoords="offset points", color="grey")  # fmt: skip
        top.set_ylim(0.0, 1.02)
        top.set_xlabel("number of postural synergies k [—]")
        top.set_ylabel("VAF of the final postures [—]")
        top.set_title(mathtext_literal(f"{algorithm}: postural synergies, final checkpoint"), fontsize=10)
        top.legend(fontsize=7)
    return fig


def _loadings(ax: Any, synergies: np.ndarray, vaf: np.ndarray, joints: Sequence[str]) -> None:
    """The first two synergies as bars on the joints (unit vectors, rad per unit of the synergy)."""
    x = np.arange(len(joints))
    share = np.diff(np.concatenate([[0.0], vaf]))
    for i, (synergy, offset) in enumerate(zip(synergies, (-0.2, 0.2), strict=False)):
        ax.bar(
            x + offset, synergy, width=0.4, label=f"synergy {i + 1} ({100 * share[i]:.0f} % of the variance)"
        )
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set_xticks(x, [mathtext_literal(j) for j in joints], rotation=90, fontsize=7)
    ax.set_ylabel("loading (unit vector) [—]")
    ax.set_title("the first two pooled postural synergies on the joints", fontsize=9)
    ax.legend(fontsize=7)


def postures_over_training(report: Report, label: str) -> Figure | None:
    """``posture_vaf2`` per checkpoint, mean ± sd over each algorithm's seeds, with its chance level."""
    by_algorithm: dict[str, dict[int, list[tuple[float, float]]]] = {}
    for cell in _posture_cells(report, label):
        for cp in cell["checkpoints"]:
            vaf, chance = cp["metrics"].get("posture_vaf2"), cp["metrics"].get("posture_vaf2_chance")
            if vaf is not None and chance is not None:
                by_algorithm.setdefault(cell["algorithm"], {}).setdefault(cp["step"], []).append(
                    (vaf, chance)
                )
    if not by_algorithm:
        return None
    from matplotlib import colormaps

    fig = Figure(figsize=(6.4, 3.8), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    cmap = colormaps["tab10"]
    for i, (algorithm, by_step) in enumerate(by_algorithm.items()):
        steps = np.array(sorted(by_step))
        values = [np.asarray(by_step[s]) for s in steps]
        mean = np.array([v[:, 0].mean() for v in values])
        sd = np.array([v[:, 0].std(ddof=1) if len(v) > 1 else 0.0 for v in values])
        ax.plot(steps, mean, marker="o", color=cmap(i % 10), label=mathtext_literal(algorithm))
        ax.fill_between(steps, mean - sd, mean + sd, color=cmap(i % 10), alpha=0.2)
        chance = np.array([v[:, 1].mean() for v in values])
        ax.plot(
            steps, chance, ls="--", lw=0.8, color=cmap(i % 10), label=mathtext_literal(f"{algorithm}, chance")
        )
    ax.axhline(SANTELLO_LEVEL, color="grey", lw=0.8, ls=":")
    ax.set_ylim(0.0, 1.02)
    ax.set_xlabel("env steps of training [steps]")
    ax.set_ylabel("posture VAF₂ (2 postural synergies) [—]")
    ax.set_title(
        mathtext_literal(f"{label}: postural synergies over training (mean ± sd over seeds)"), fontsize=10
    )
    ax.legend(fontsize=7)
    return fig


__all__ = ["SANTELLO_LEVEL", "postural_synergies", "postures_over_training"]
