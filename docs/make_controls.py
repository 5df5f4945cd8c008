"""Regenerate docs/controls.md's table and docs/figures/controls.png from synbench.controls.

    .venv/bin/python docs/make_controls.py

The table between the markers of docs/controls.md is checked against this script's output by
tests/test_docs.py, so it cannot drift from the code.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from synbench import controls

DOCS = Path(__file__).resolve().parent
START, END = "<!-- controls-table:start -->", "<!-- controls-table:end -->"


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
    text = page.read_text(encoding="utf-8")
    new = re.sub(
        re.escape(START) + r"\n.*?" + re.escape(END),
        lambda _: f"{START}\n{table_markdown(rows)}{END}",
        text,
        flags=re.S,
    )
    page.write_text(new, encoding="utf-8")
    figure(rows, DOCS / "figures" / "controls.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
