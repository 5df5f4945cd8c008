"""Regenerate docs/controls.md's tables and figures from synbench.controls and synbench.synergy_controls.

    .venv/bin/python docs/make_controls.py

The table between the markers of docs/controls.md is checked against this script's output by
tests/test_docs.py, so it cannot drift from the code.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from synbench import controls, synergy_controls

DOCS = Path(__file__).resolve().parent
START, END = "<!-- controls-table:start -->", "<!-- controls-table:end -->"
SYNERGY_START, SYNERGY_END = "<!-- synergy-table:start -->", "<!-- synergy-table:end -->"


def _area(value: float | None) -> str:
    return "—" if value is None else f"{value:.2f}"


def _negative(entry: dict) -> str:
    if not entry["applies"]:
        return "n/a"
    mark = "ok" if entry["ok"] else "**FAIL**"
    how = "flagged" if entry["flag"] else _area(entry["area"])
    return f"{mark} ({how})"


def table_markdown(rows: list[dict]) -> str:
    """The pass/fail table: one row per metric × protocol."""
    ks = ", ".join(str(k) for k in controls.LATENTS)
    lines = [
        f"| metric | protocol | area for k = {ks} | ranked by k | still | copies | passes |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        areas = " / ".join(_area(row["areas"][k]) for k in controls.LATENTS)
        ranked = "yes" if row["ranked"] else "**no**"
        verdict = "**pass**" if row["passes"] else "fail"
        lines.append(
            f"| `{row['metric']}` | {row['protocol']} | {areas} | {ranked} | "
            f"{_negative(row['still'])} | {_negative(row['copies'])} | {verdict} |"
        )
    return "\n".join(lines) + "\n"


def synergy_table_markdown(rows: list[dict]) -> str:
    """The synergy-set validation table: one row per family × protocol × k."""
    lines = [
        "| controls | protocol | true k | PCA count | NMF count | similarity to the truth | to an unrelated "
        "mixing | chance (mean, 95th pct) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        measure = "subspace (PCA)" if row["family"] == "signed" else "matched cosine (NMF)"
        lines.append(
            f"| {row['family']}, {measure} | {row['protocol']} | {row['k']} | {row['pca_count']} | "
            f"{row['nmf_count']} | {row['truth']:.3f} | {row['unrelated']:.3f} | "
            f"{row['chance_mean']:.3f}, {row['chance_p95']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def synergy_figure(path: Path) -> None:
    """The non-negative k = 3 control: its true mixing next to the NMF synergies synbench extracts."""
    import numpy as np
    from matplotlib.figure import Figure

    from synbench.metrics import synergies

    protocol = synergy_controls.VALIDATION_PROTOCOLS[0]
    truth = synergy_controls.sparse_mixing(3)  # (J, k)
    found = synergy_controls.synergy_set(synergy_controls.nonnegative_actions(3), protocol)
    match = synergies.matched_similarity(synergy_controls.as_channels(truth), found.nmf, signed=False)
    recovered = np.stack([found.nmf[j, 0::2] for _, j in match.pairs], axis=1)  # positive channels
    fig = Figure(figsize=(7, 3.2), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, data, title in zip(
        axes, (truth, recovered), ("true mixing M (J × k)", "NMF synergies, matched"), strict=True
    ):
        image = ax.imshow(data, cmap="viridis", vmin=0, vmax=1, aspect="auto")
        ax.set_xticks(range(3), [f"s{i + 1}" for i in range(3)])
        ax.set_yticks(range(controls.JOINTS), [f"j{i}" for i in range(controls.JOINTS)])
        ax.set_title(title, fontsize=10)
    fig.colorbar(image, ax=axes, shrink=0.8, label="weight (unit vectors)")
    fig.suptitle(f"k = 3 non-negative synergies: matched cosine similarity {match.similarity:.3f}")
    fig.savefig(path, dpi=110)


def _replace(text: str, start: str, end: str, block: str) -> str:
    return re.sub(
        re.escape(start) + r"\n.*?" + re.escape(end), lambda _: f"{start}\n{block}{end}", text, flags=re.S
    )


def figure(rows: list[dict], path: Path) -> None:
    """Area against k for every metric, one panel per metric, one line per protocol."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 3.4), layout="constrained")
    axes = fig.subplots(1, len(controls.METRICS))
    for ax, metric in zip(axes, controls.METRICS, strict=True):
        for row in (r for r in rows if r["metric"] == metric):
            ys = [row["areas"][k] for k in controls.LATENTS]
            style = "-" if row["protocol"].endswith("noalign") else "--"
            ax.plot(range(len(ys)), ys, style, marker="o", ms=3, label=row["protocol"])
        ax.set_xticks(range(len(controls.LATENTS)), [str(k) for k in controls.LATENTS])
        ax.set_xlabel("latent synergies k")
        ax.set_title(metric.replace("$", r"\$"), fontsize=10)
    axes[0].set_ylabel("synergy area")
    axes[-1].legend(fontsize=6, loc="upper right")
    fig.suptitle("Synthetic policies with k synergies: a valid area falls with k under every protocol")
    fig.savefig(path, dpi=110)


def main() -> int:
    """Write the table into docs/controls.md and the figure into docs/figures/controls.png."""
    rows = controls.control_table()
    page = DOCS / "controls.md"
    text = _replace(page.read_text(encoding="utf-8"), START, END, table_markdown(rows))
    text = _replace(
        text, SYNERGY_START, SYNERGY_END, synergy_table_markdown(synergy_controls.validation_table())
    )
    page.write_text(text, encoding="utf-8")
    figure(rows, DOCS / "figures" / "controls.png")
    synergy_figure(DOCS / "figures" / "synergy_sets.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
