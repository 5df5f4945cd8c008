"""The report's synergy sets as table rows (plain strings; each reporter escapes them for its format).

Rows of the ``synergies`` section of the JSON report (docs/results.md, docs/metrics.md §11): how many
synergies each algorithm's final checkpoints use, how alike two algorithms' synergies are against their
chance level, and each algorithm's first seed's PCA synergies per joint.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

Section = Mapping[str, Any]


def _mean_sd(values: Sequence[float]) -> str:
    if not values:
        return "—"
    if len(values) == 1:
        return f"{values[0]:.3g}"
    return f"{np.mean(values):.3g} ± {np.std(values, ddof=1):.2g}"


def count_rows(section: Section) -> list[list[str]]:
    """``[algorithm, seeds, PCA count (mean ± sd, per seed), NMF count]`` per algorithm."""
    rows = []
    for algorithm, entry in section["algorithms"].items():
        seeds = entry["seeds"]
        pca = [s["pca_count"] for s in seeds if s["pca_count"] is not None]
        nmf = [s["nmf_count"] for s in seeds if s["nmf_count"] is not None]
        per_seed = ", ".join("—" if s["pca_count"] is None else str(s["pca_count"]) for s in seeds)
        rows.append([algorithm, str(len(seeds)), f"{_mean_sd(pca)} ({per_seed})", _mean_sd(nmf)])
    return rows


COUNT_HEADERS = ["algorithm", "seeds", "PCA synergies (final; per seed)", "NMF synergies"]


def similarity_headers(section: Section) -> list[str]:
    """``[method, algorithm, <every algorithm>]``."""
    return ["method", "algorithm", *section["algorithms"]]


def similarity_rows(section: Section) -> list[list[str]]:
    """One row per method × algorithm; each cell "similarity (chance mean / 95th pct; pairs above chance)".

    The matrix is symmetric; the diagonal compares an algorithm's seeds with each other.
    """
    names = list(section["algorithms"])
    by_pair = {(r["method"], r["a"], r["b"]): r for r in section["similarity"]}
    rows = []
    for method, words in (("pca", "PCA subspace"), ("nmf", "NMF matched cosine")):
        for a in names:
            cells = [words, a]
            for b in names:
                row = by_pair.get((method, a, b)) or by_pair.get((method, b, a))
                cells.append(_similarity_cell(row))
            rows.append(cells)
    return rows


def _similarity_cell(row: Mapping[str, Any] | None) -> str:
    if row is None or row["similarity"] is None:
        return "—"
    return (
        f"{row['similarity']:.2f} (chance {row['chance_mean']:.2f} / {row['chance_p95']:.2f}; "
        f"{row['above_chance']}/{row['pairs']} above)"
    )


def loading_headers(section: Section, algorithm: str) -> list[str] | None:
    """``[joint, s1, s2, …]`` for the first seed of ``algorithm``, or ``None`` without a PCA set."""
    seeds = section["algorithms"][algorithm]["seeds"]
    if not seeds or not seeds[0]["pca"]:
        return None
    return ["joint", *(f"s{i + 1}" for i in range(len(seeds[0]["pca"])))]


def loading_rows(section: Section, algorithm: str) -> list[list[str]]:
    """One row per joint: its weight in each PCA synergy of the first seed's final checkpoint."""
    seeds = section["algorithms"][algorithm]["seeds"]
    if not seeds or not seeds[0]["pca"]:
        return []
    weights = np.asarray(seeds[0]["pca"])  # (k, J)
    joints = section["joints"] or [f"joint {j}" for j in range(weights.shape[1])]
    return [[str(joint), *(f"{w:+.2f}" for w in weights[:, j])] for j, joint in enumerate(joints)]


def along_training_text(section: Section, algorithm: str) -> str:
    """The ``step: similarity to the final set`` pairs of one algorithm, or ``—``."""
    points = section["algorithms"][algorithm]["along_training"]
    return ", ".join(f"{p['step']:,}: {p['similarity']:.2f}" for p in points) or "—"


INTRO = (
    "Spatial synergies of the final checkpoints (docs/metrics.md §11): the fewest PCA directions and NMF "
    "synergies that reconstruct {threshold:.0%} of the windowed signal's variance; similarity of two "
    "algorithms' final sets over all pairs of seeds (the diagonal: one algorithm's seeds with each other) "
    "against the chance level of the same sets with their joints shuffled (mean / 95th percentile)."
)


def section_blocks(section: Section) -> list[tuple[str, list[str] | None, list[list[str]]]]:
    """The section as ``(title, headers, rows)`` blocks; a block without headers is a paragraph (rows[0])."""
    blocks: list[tuple[str, list[str] | None, list[list[str]]]] = [
        ("", None, [[INTRO.format(threshold=section["threshold"])]]),
        ("Synergy count", COUNT_HEADERS, count_rows(section)),
        ("Similarity of the final synergy sets", similarity_headers(section), similarity_rows(section)),
    ]
    for algorithm in section["algorithms"]:
        headers = loading_headers(section, algorithm)
        if headers is not None:
            seed = section["algorithms"][algorithm]["seeds"][0]
            title = f"{algorithm}: PCA synergies of seed {seed['seed']} (step {seed['step']:,})"
            blocks.append((title, headers, loading_rows(section, algorithm)))
    along = [[a, along_training_text(section, a)] for a in section["algorithms"]]
    blocks.append(
        (
            "Similarity of each checkpoint's synergies to the final ones (PCA)",
            ["algorithm", "step: similarity"],
            along,
        )
    )
    return blocks
