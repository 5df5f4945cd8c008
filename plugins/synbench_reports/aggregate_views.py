"""The aggregates across configurations in the reports: a table, sample-efficiency curves, profiles.

Computed from the JSON report with ``synbench.aggregate_report`` (docs/metrics.md §12) where a report has
at least two algorithms (a probability of improvement needs a pair), with :data:`REPORT_REPS` resamples;
``synbench aggregate`` gives the same numbers with as many resamples as asked.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from synbench import aggregate_report
from synbench_reports.escaping import mathtext_literal
from synbench_reports.validity_views import MARKS

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

REPORT_REPS = 1000
"""Bootstrap resamples of the reports' aggregates."""

METRICS = ("performance", "spatial_sa", "spatial_sea", "fsa", "sea")

HEADERS = ["metric", "algorithm", "runs", "IQM [95% CI]", "optimality gap", "P(better than)"]


def report_aggregates(report: Mapping[str, Any]) -> dict[str, Any] | None:
    """The aggregates of a report with two algorithms or more, else ``None``."""
    algorithms = {c["algorithm"] for c in report["cells"] if c.get("status") == "done"}
    if len(algorithms) < 2:
        return None
    return aggregate_report(report, METRICS, REPORT_REPS)


def _cell(entry: Mapping[str, float]) -> str:
    return f"{entry['value']:.2f} [{entry['low']:.2f}, {entry['high']:.2f}]"


def aggregate_rows(result: Mapping[str, Any]) -> list[list[str]]:
    """One row per metric × algorithm (plain strings; the reporter escapes them)."""
    rows = []
    for block in result["aggregates"]:
        for algorithm, entry in block["algorithms"].items():
            better = "; ".join(f"{i['y']} {_cell(i)}" for i in block["improvement"] if i["x"] == algorithm)
            validity = block.get("validity")
            name = block["metric"] + ("" if validity is None else f" {MARKS.get(validity['status'], '?')}")
            rows.append([name, algorithm, str(entry["runs"]), _cell(entry["iqm"]),
                         _cell(entry["optimality_gap"]), better or "—"])  # fmt: skip
    return rows


def caption(result: Mapping[str, Any]) -> str:
    """What the table is, in one paragraph."""
    tasks = max((len(b["tasks"]) for b in result["aggregates"]), default=0)
    return (
        f"Across {tasks} configurations (tasks) and their seeds (runs): scores min–max normalised per task "
        "(1 = the task's best run, lower-is-better metrics flipped), IQM and optimality gap with 95 % "
        f"stratified-bootstrap intervals ({REPORT_REPS} resamples), and the probability that a run of the "
        "row's algorithm beats one of the other (docs/metrics.md §12)."
    )


def sample_efficiency_figure(result: Mapping[str, Any]) -> Figure | None:
    """IQM over training with its band, one panel per per-checkpoint metric."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    curves = [s for s in result.get("sample_efficiency", []) if s["curves"]]
    if not curves:
        return None
    fig = Figure(figsize=(4.2 * len(curves), 3.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(curves), squeeze=False)[0]
    for ax, block in zip(axes, curves, strict=True):
        for algorithm, points in block["curves"].items():
            xs = [p["x"] for p in points]
            (line,) = ax.plot(xs, [p["value"] for p in points], marker="o", ms=3,
                              label=mathtext_literal(algorithm))  # fmt: skip
            ax.fill_between(xs, [p["low"] for p in points], [p["high"] for p in points],
                            color=line.get_color(), alpha=0.2)  # fmt: skip
        ax.set_xlabel(block["x"])
        ax.set_ylabel(f"IQM of normalised {block['metric']}")
        ax.set_ylim(-0.05, 1.05)
    axes[0].legend(fontsize=7)
    fig.suptitle("Sample efficiency across configurations (IQM, 95 % stratified bootstrap)", fontsize=10)
    return fig


def profile_figure(result: Mapping[str, Any]) -> Figure | None:
    """Performance profiles (fraction of runs above τ) with bands, one panel per metric."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    blocks = [b for b in result["aggregates"] if b["algorithms"]]
    if not blocks:
        return None
    fig = Figure(figsize=(4.2 * len(blocks), 3.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(blocks), squeeze=False)[0]
    for ax, block in zip(axes, blocks, strict=True):
        taus = block["profile"]["taus"]
        for algorithm in block["algorithms"]:
            curve = block["profile"][algorithm]
            (line,) = ax.plot(taus, curve["profile"], label=mathtext_literal(algorithm))
            ax.fill_between(taus, curve["low"], curve["high"], color=line.get_color(), alpha=0.2)
        ax.set_xlabel(f"normalised {block['metric']} τ")
        ax.set_ylabel("fraction of runs > τ")
    axes[0].legend(fontsize=7)
    fig.suptitle("Performance profiles across configurations", fontsize=10)
    return fig
