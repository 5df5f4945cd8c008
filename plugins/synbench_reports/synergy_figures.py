"""Figures of the report's synergy sets: a heat map of each algorithm's synergies, their count over training.

Both read the ``synergies`` section of the JSON report (docs/metrics.md §11); each returns ``None`` where
it does not apply (no synergy set stored). Labels are drawn literally (``$`` escaped).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from synbench_reports.escaping import mathtext_literal

Report = Mapping[str, Any]


def _section(report: Report, label: str) -> Mapping[str, Any] | None:
    return next((s for s in report.get("synergies", []) if s["agent"] == label), None)


def synergy_heatmaps(report: Report, label: str) -> Figure | None:
    """Joints × PCA synergies of each algorithm's first seed at its final checkpoint."""
    section = _section(report, label)
    if section is None:
        return None
    found = {
        a: e["seeds"][0] for a, e in section["algorithms"].items() if e["seeds"] and e["seeds"][0]["pca"]
    }
    if not found:
        return None
    joints = [mathtext_literal(j) for j in section["joints"]]
    columns = min(len(found), 3)
    fig = Figure(figsize=(3.2 * columns + 1.0, 0.35 * max(len(joints), 3) + 1.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(math.ceil(len(found) / columns), columns)).ravel()
    image = None
    for ax, (algorithm, seed) in zip(axes, found.items(), strict=False):
        weights = np.asarray(seed["pca"]).T  # (J, k)
        image = ax.imshow(weights, cmap="RdBu_r", vmin=-1, vmax=1, aspect="auto")
        ax.set_xticks(range(weights.shape[1]), [f"s{i + 1}" for i in range(weights.shape[1])])
        ax.set_yticks(range(len(joints)), joints, fontsize=7)
        ax.set_title(
            f"{mathtext_literal(algorithm)}, seed {seed['seed']}: {weights.shape[1]} synergies", fontsize=9
        )
    for ax in axes[len(found) :]:
        ax.set_visible(False)
    if image is not None:
        fig.colorbar(image, ax=list(axes[: len(found)]), shrink=0.8, label="weight (unit PCA directions)")
    fig.suptitle(f"{mathtext_literal(label)}: spatial synergies at the final checkpoint (PCA)", fontsize=10)
    return fig


def synergy_over_training(report: Report, label: str) -> Figure | None:
    """Per algorithm: the PCA count over training, and each checkpoint's similarity to the final set."""
    section = _section(report, label)
    if section is None or not any(e["counts"] for e in section["algorithms"].values()):
        return None
    fig = Figure(figsize=(9.0, 3.2), layout="constrained")
    FigureCanvasAgg(fig)
    counts, similar = fig.subplots(1, 2)
    for algorithm, entry in section["algorithms"].items():
        steps = [p["step"] for p in entry["counts"] if p["pca"] is not None]
        counts.plot(steps, [p["pca"] for p in entry["counts"] if p["pca"] is not None], marker="o", ms=3,
                    label=mathtext_literal(algorithm))  # fmt: skip
        along = entry["along_training"]
        similar.plot([p["step"] for p in along], [p["similarity"] for p in along], marker="o", ms=3,
                     label=mathtext_literal(algorithm))  # fmt: skip
    counts.set_xlabel("env steps")
    counts.set_ylabel(f"PCA synergies ({section['threshold']:.0%} VAF)")
    similar.set_xlabel("env steps")
    similar.set_ylabel("similarity to the final set")
    similar.set_ylim(0, 1.05)
    counts.legend(fontsize=7)
    fig.suptitle(
        f"{mathtext_literal(label)}: how many synergies, and when the final ones appear", fontsize=10
    )
    return fig
