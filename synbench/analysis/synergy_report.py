"""The report's synergy sets: per configuration, how many synergies each algorithm uses, and whose are alike.

Read from the synergy sets the evaluation stored with every checkpoint
(``cells/<cell id>/synergies/<step>.npz``, :mod:`synbench.analysis.synergy_extraction`), so a report shows and
compares them without re-running anything. For each agent table (docs/metrics.md §11):

- ``algorithms``: per algorithm, each seed's final synergy set (the PCA directions up to its count, the NMF
  synergies) and the counts over training (mean over seeds at each checkpoint step);
- ``similarity``: for every pair of algorithms, the diagonal included (seed against seed of one algorithm),
  the mean similarity of their seeds' final sets over all pairs of seeds (PCA: subspace similarity of the
  first k = max of the two counts directions; NMF: matched cosine), each pair's joint-shuffle chance level
  averaged, and how many pairs lie above their own 95th percentile of chance;
- ``along_training``: per algorithm, the subspace similarity of each checkpoint's PCA synergies to the
  same run's final ones (k = the final count), mean over seeds: when the final coordination appears.

Pure computation on numpy arrays and the stored files; no plugin is imported.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from synbench.analysis.synergy_extraction import SynergySet, load_synergy_set
from synbench.metrics import synergies

REPORT_SHUFFLES = 200
"""Shuffles of each chance level in a report (the pairs' chance levels are averaged)."""


def _sets(root: Path, cell: Mapping[str, Any]) -> list[tuple[int, SynergySet]]:
    """(step, set) of every checkpoint of ``cell`` that stored one, in training order."""
    found = []
    for checkpoint in cell.get("checkpoints", []):
        path = root / "cells" / str(cell["id"]) / "synergies" / f"{int(checkpoint['step'])}.npz"
        if path.is_file():
            found.append((int(checkpoint["step"]), load_synergy_set(path)))
    return found


def _pca(found: SynergySet, k: int) -> np.ndarray:
    return found.pca[:k]


def _nmf_similarity(a: np.ndarray, b: np.ndarray) -> float:
    return synergies.matched_similarity(a, b, signed=False).similarity


def _pair(a: SynergySet, b: SynergySet, method: str) -> dict[str, float] | None:
    """The similarity of two final sets with its chance level, or ``None`` where it cannot tell."""
    if method == "pca":
        if a.pca_count is None or b.pca_count is None:
            return None
        k = max(a.pca_count, b.pca_count)
        if k >= a.pca.shape[1]:  # the whole joint space: every set spans it
            return None
        first, second, similarity, per_joint = _pca(a, k), _pca(b, k), synergies.subspace_similarity, 1
    else:
        first, second, similarity, per_joint = a.nmf, b.nmf, _nmf_similarity, 2
    value = similarity(first, second)
    chance = synergies.shuffled_chance(
        first, second, similarity, shuffles=REPORT_SHUFFLES, channels_per_joint=per_joint
    )
    return {"similarity": value, "chance_mean": chance.mean, "chance_p95": chance.p95}


def _similarity(finals: Mapping[str, Sequence[SynergySet]], method: str) -> list[dict[str, Any]]:
    """Every algorithm pair (the diagonal: distinct seeds of one algorithm) of one method."""
    rows = []
    names = list(finals)
    for i, a in enumerate(names):
        for b in names[i:]:
            if a == b:
                pairs = list(itertools.combinations(finals[a], 2))
            else:
                pairs = list(itertools.product(finals[a], finals[b]))
            measured = [m for x, y in pairs if (m := _pair(x, y, method)) is not None]
            rows.append(
                {
                    "a": a,
                    "b": b,
                    "method": method,
                    "pairs": len(measured),
                    "similarity": _mean([m["similarity"] for m in measured]),
                    "chance_mean": _mean([m["chance_mean"] for m in measured]),
                    "chance_p95": _mean([m["chance_p95"] for m in measured]),
                    "above_chance": sum(m["similarity"] > m["chance_p95"] for m in measured),
                }
            )
    return rows


def _mean(values: Sequence[float]) -> float | None:
    return float(np.mean(values)) if values else None


def _along_training(runs: Sequence[list[tuple[int, SynergySet]]]) -> list[dict[str, Any]]:
    """Mean over runs of each checkpoint's PCA subspace similarity to its run's final set."""
    by_step: dict[int, list[float]] = {}
    for run in runs:
        final = run[-1][1] if run else None
        if final is None or final.pca_count is None or final.pca_count >= final.pca.shape[1]:
            continue
        k = final.pca_count
        for step, found in run:
            by_step.setdefault(step, []).append(synergies.subspace_similarity(_pca(found, k), _pca(final, k)))
    return [
        {"step": step, "similarity": float(np.mean(v)), "n": len(v)} for step, v in sorted(by_step.items())
    ]


def _counts(runs: Sequence[list[tuple[int, SynergySet]]]) -> list[dict[str, Any]]:
    by_step: dict[int, dict[str, list[int]]] = {}
    for run in runs:
        for step, found in run:
            entry = by_step.setdefault(step, {"pca": [], "nmf": []})
            if found.pca_count is not None:
                entry["pca"].append(found.pca_count)
            if found.nmf_count is not None:
                entry["nmf"].append(found.nmf_count)
    return [
        {"step": step, "pca": _mean(v["pca"]), "nmf": _mean(v["nmf"]), "n": len(v["pca"])}
        for step, v in sorted(by_step.items())
    ]


def synergy_sections(cells: Sequence[Mapping[str, Any]], root: Path) -> list[dict[str, Any]]:
    """The synergy sets of every agent table whose cells stored them (an empty list for an older store).

    Args:
        cells: the report's cell entries (each with ``id``, ``agent_label``, ``algorithm``, ``seed``,
            ``actuators`` and its ``checkpoints``).
        root: the store's directory.
    """
    sections = []
    for label in dict.fromkeys(c["agent_label"] for c in cells):
        members = [c for c in cells if c["agent_label"] == label and c.get("status", "done") == "done"]
        runs = {c["id"]: _sets(root, c) for c in members}
        if not any(runs.values()):
            continue
        algorithms: dict[str, dict[str, Any]] = {}
        finals: dict[str, list[SynergySet]] = {}
        for cell in sorted(members, key=lambda c: (str(c["algorithm"]), int(c["seed"]))):
            run = runs[cell["id"]]
            entry = algorithms.setdefault(str(cell["algorithm"]), {"seeds": [], "runs": []})
            entry["runs"].append(run)
            if not run:
                continue
            final = run[-1][1]
            finals.setdefault(str(cell["algorithm"]), []).append(final)
            entry["seeds"].append(
                {
                    "seed": int(cell["seed"]),
                    "step": run[-1][0],
                    "pca_count": final.pca_count,
                    "nmf_count": final.nmf_count,
                    "pca": _pca(final, final.pca_count or 0).tolist(),
                    "nmf": final.nmf.tolist(),
                }
            )
        joints = list(next(iter(members))["actuators"] or [])
        sections.append(
            {
                "agent": label,
                "joints": joints,
                "threshold": next(f for r in runs.values() for _, f in r).threshold,
                "algorithms": {
                    name: {
                        "seeds": entry["seeds"],
                        "counts": _counts(entry["runs"]),
                        "along_training": _along_training(entry["runs"]),
                    }
                    for name, entry in algorithms.items()
                },
                "similarity": _similarity(finals, "pca") + _similarity(finals, "nmf"),
            }
        )
    return sections
