"""Regenerate docs/controls.md's tables and figures from the controls, validity and co. of synbench.analysis.

    .venv/bin/python docs/make_controls.py

The tables between the markers of docs/controls.md are checked against this script's output by
tests/test_docs.py and tests/test_synergy_sets.py, so they cannot drift from the code.
"""

from __future__ import annotations

import re
import sys
from functools import cache
from pathlib import Path

from synbench.analysis import controls, synergy_controls, validity

DOCS = Path(__file__).resolve().parent
START, END = "<!-- controls-table:start -->", "<!-- controls-table:end -->"
CANDIDATES_START, CANDIDATES_END = "<!-- candidates-table:start -->", "<!-- candidates-table:end -->"
SYNERGY_START, SYNERGY_END = "<!-- synergy-table:start -->", "<!-- synergy-table:end -->"


def synergy_metrics() -> list:
    """The registered synergy metrics (each declares a SynergyMeasure), in registration order."""
    from synbench.plugins import load_plugins

    return [m for m in load_plugins().metrics.in_registration_order() if getattr(m, "synergy", None)]


@cache
def controls_rows() -> tuple[dict, ...]:
    """The verdicts at the arms' shape (every registered synergy metric, ``sa`` in each R² variant)."""
    return tuple(validity.validity_table(synergy_metrics()))


@cache
def candidate_rows() -> tuple[dict, ...]:
    """The verdicts of the chance-corrected spatiotemporal areas tried (synbench.analysis.area_candidates)."""
    from synbench.analysis.area_candidates import CANDIDATES

    return tuple(validity.validity_table(CANDIDATES, variants=("reference",)))


def _value(value: float | None) -> str:
    return "—" if value is None else f"{value:.2f}" if abs(value) >= 0.1 or value == 0 else f"{value:.3f}"


def _family(row: dict, family: str) -> str:
    values = row["families"].get(family)
    return "—" if not values else " / ".join(_value(v) for v in values.values())


def _negative(row: dict, name: str) -> str:
    entry = row["negatives"].get(name)
    if entry is None:
        return "n/a"
    mark = "ok" if entry["ok"] else "**FAIL**"
    how = "flagged" if entry["flagged"] else _value(entry["value"])
    return f"{mark} ({how})"


def table_markdown(rows: tuple[dict, ...] | list[dict]) -> str:
    """The pass/fail table: one row per metric × protocol, each family's values for k ascending."""
    shape = controls.ARM_SHAPE
    ks = ", ".join(str(k) for k in shape.latents())
    closed = ", ".join(str(k) for k in shape.closed_loop_latents())
    lines = [
        f"| metric | protocol | matched, k = {ks} | saturating, k = {ks} | closed loop, k = {closed} | "
        "still | PD hold | copies | verdict |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        verdict = "**pass**" if row["status"] == "pass" else f"{row['status']}: {'; '.join(row['reasons'])}"
        lines.append(
            f"| `{row['metric']}` | {row['protocol']} | {_family(row, 'matched')} | "
            f"{_family(row, 'saturating')} | {_family(row, 'closed loop')} | {_negative(row, 'still')} | "
            f"{_negative(row, 'hold')} | {_negative(row, 'copies')} | {verdict} |"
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
        ax.set_yticks(range(synergy_controls.JOINTS), [f"j{i}" for i in range(synergy_controls.JOINTS)])
        ax.set_title(title, fontsize=10)
    fig.colorbar(image, ax=axes, shrink=0.8, label="weight (unit vectors)")
    fig.suptitle(f"k = 3 non-negative synergies: matched cosine similarity {match.similarity:.3f}")
    fig.savefig(path, dpi=110)


def _replace(text: str, start: str, end: str, block: str) -> str:
    return re.sub(
        re.escape(start) + r"\n.*?" + re.escape(end), lambda _: f"{start}\n{block}{end}", text, flags=re.S
    )


def figure(rows: tuple[dict, ...], path: Path) -> None:
    """Each metric's value against k (matched open-loop family), one panel per metric, a line per protocol."""
    from matplotlib.figure import Figure

    metrics = list(dict.fromkeys(r["metric"] for r in rows))
    fig = Figure(figsize=(2.6 * len(metrics), 3.4), layout="constrained")
    axes = fig.subplots(1, len(metrics))
    for ax, metric in zip(axes, metrics, strict=True):
        for row in (r for r in rows if r["metric"] == metric):
            values = row["families"].get("matched") or {}
            ys = [v for v in values.values()]
            style = "-" if row["protocol"].endswith("noalign") else "--"
            ax.plot(range(len(ys)), ys, style, marker="o", ms=3, label=row["protocol"])
        latents = controls.ARM_SHAPE.latents()
        ax.set_xticks(range(len(latents)), [str(k) for k in latents])
        ax.set_xlabel("latent synergies k")
        ax.set_title(metric.replace("$", r"\$"), fontsize=9)
    axes[0].set_ylabel("value (mean over the control seeds)")
    axes[-1].legend(fontsize=6, loc="best")
    fig.suptitle("Controls of unequal strength (open loop, the run's movement): a valid area falls with k, "
                 "a valid count rises", fontsize=10)
    fig.savefig(path, dpi=100)


def main() -> int:
    """Write the tables into docs/controls.md and the figures into docs/figures/."""
    rows = controls_rows()
    page = DOCS / "controls.md"
    text = _replace(page.read_text(encoding="utf-8"), START, END, table_markdown(rows))
    text = _replace(text, CANDIDATES_START, CANDIDATES_END, table_markdown(candidate_rows()))
    text = _replace(
        text, SYNERGY_START, SYNERGY_END, synergy_table_markdown(synergy_controls.validation_table())
    )
    page.write_text(text, encoding="utf-8")
    figure(rows, DOCS / "figures" / "controls.png")
    synergy_figure(DOCS / "figures" / "synergy_sets.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
