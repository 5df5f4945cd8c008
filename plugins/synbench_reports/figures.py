"""The figures of a JSON report (thesis Figs. 2.3-2.20, 3.7-3.14, 4.6-4.7), on matplotlib's Agg canvas.

Every figure function takes the report dict (plus, for the figures that need raw rollouts, the store
root the report's ``rollout_file`` paths are relative to) and returns a :class:`matplotlib.figure.Figure`,
or ``None`` where the figure does not apply to the run (plots that do not apply are left out, not drawn
empty). Labels and units come from the report's ``metrics``, ``checkpoint_metrics`` and ``units``.
:func:`report_figures` lists every figure that applies, in report order. No pyplot: figures are plain
``Figure`` objects on an Agg canvas, so nothing global changes and nothing needs a display.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from synbench import RolloutBatch, TrackedPoint, region
from synbench_reports.aggregate_views import profile_figure, report_aggregates, sample_efficiency_figure
from synbench_reports.escaping import mathtext_literal
from synbench_reports.posture_figures import postural_synergies, postures_over_training
from synbench_reports.synergy_figures import synergy_heatmaps, synergy_over_training
from synbench_reports.tables import adjusted_p
from synbench_reports.validity_views import MARKS, metric_status, title_words

Report = Mapping[str, Any]
REGIONS = ("optimal", "redundant", "underperformed", "unfit")


@dataclass(frozen=True)
class FigureItem:
    """One figure of a report: a file-name-safe ``key``, a caption, the figure and its table's label.

    ``section`` is the agent label of the table the figure belongs to, or None for one across tables.
    """

    key: str
    caption: str
    figure: Figure
    section: str | None = None


def slugify(text: str, limit: int = 80) -> str:
    """``text`` reduced to the characters ``[A-Za-z0-9_.-]`` (others become ``_``), never empty or dotted."""
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(text)).strip("._-")[:limit]
    return slug or "figure"


# ------------------------------------------------------------------------------------------ helpers
def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


_literal = mathtext_literal  # every figure label drawn literally (synbench_reports.escaping)


def _fitted(fig: Figure, text: str, fontsize: float, share: float = 1.0) -> str:
    """``text`` broken into lines that fit ``share`` of the figure's width at ``fontsize`` (points).

    Titles name the user's agent labels, which can be longer than the figure and have no spaces
    (``fullcheetah(body=heavy,gait=trot,…)``): lines break after a space or a comma, a longer run of
    characters is cut. The width of a character is taken as 0.6 em (DejaVu Sans averages less).
    """
    per_line = max(12, int(fig.get_figwidth() * share * 72 / (0.6 * fontsize)))
    lines: list[str] = []
    for paragraph in text.split("\n"):
        line = ""
        for chunk in re.findall(r"[^\s,]*[\s,]*", paragraph):
            while len(chunk) > per_line:  # a run without a break point: cut it
                if line:
                    lines.append(line.rstrip())
                    line = ""
                lines.append(chunk[:per_line])
                chunk = chunk[per_line:]
            if len(line) + len(chunk.rstrip()) > per_line and line:
                lines.append(line.rstrip())
                line = ""
            line += chunk
        lines.append(line.rstrip())
    return _literal("\n".join(lines))


def _axes_share(ax: Any) -> float:
    """The share of its figure's width that ``ax``'s grid cell spans (1 for an axes of its own)."""
    spec = ax.get_subplotspec()
    return 1.0 if spec is None else len(spec.colspan) / spec.get_gridspec().ncols


def _set_title(ax: Any, text: str, fontsize: float) -> None:
    """``ax``'s title, broken to fit its axes (:func:`_fitted`) and wrapped at the figure's edge.

    The axes spans about 80 % of its grid cell (the rest holds its tick labels and axis label).
    """
    ax.set_title(_fitted(ax.figure, text, fontsize, 0.8 * _axes_share(ax)), fontsize=fontsize, wrap=True)


def _set_suptitle(fig: Figure, text: str, fontsize: float) -> None:
    """``fig``'s title, broken to fit its width (:func:`_fitted`) and wrapped at its edge."""
    fig.suptitle(_fitted(fig, text, fontsize), fontsize=fontsize, wrap=True)


def _colours(report: Report) -> dict[str, Any]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    algorithms = dict.fromkeys(c["algorithm"] for c in report["cells"])
    return {a: cmap(i % 10) for i, a in enumerate(algorithms)}


def _done(report: Report, label: str | None = None) -> list[Mapping[str, Any]]:
    return [
        c
        for c in report["cells"]
        if c["status"] == "done" and c["checkpoints"] and (label is None or c["agent_label"] == label)
    ]


def _by_algorithm(cells: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    out: dict[str, list[Mapping[str, Any]]] = {}
    for cell in sorted(cells, key=lambda c: c["seed"]):
        out.setdefault(cell["algorithm"], []).append(cell)
    return out


def _table(report: Report, label: str) -> Mapping[str, Any] | None:
    return next((t for t in report["tables"] if t["agent"] == label), None)


def _axis_label(report: Report, metric: str, label: str | None = None, run_level: bool = False) -> str:
    """``label [unit]`` of a metric: the table's task-specific label where it has one, else the metric's."""
    table = _table(report, label) if label is not None else None
    definitions = report["metrics"] if run_level else report.get("checkpoint_metrics", [])
    entry = next((m for m in definitions if m["name"] == metric), {})
    text = (table or {}).get("labels", {}).get(metric) or entry.get("label") or metric
    table_unit = (table or {}).get("units", {}).get(metric) if run_level else None
    unit = table_unit or entry.get("unit") or (report["units"].get(metric, "") if run_level else "")
    status = metric_status(report, metric, label)
    mark = "" if status is None else f" {MARKS.get(status, '?')}"
    return _literal(f"{text} [{unit}]{mark}" if unit else f"{text} [—]{mark}")


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


def _mean_sd(values: Sequence[float]) -> tuple[float, float]:
    array = np.asarray(values, dtype=float)
    return float(array.mean()), float(array.std(ddof=1)) if len(array) > 1 else 0.0


def _grid(fig: Figure, n: int, columns: int = 3) -> list[Any]:
    columns = min(columns, n)
    rows = math.ceil(n / columns)
    return [fig.add_subplot(rows, columns, i + 1) for i in range(n)]


def load_rollout(store_root: Path | None, cell: Mapping[str, Any], index: int = -1) -> RolloutBatch | None:
    """The rollouts of checkpoint ``index`` of ``cell`` (None without a store or a file inside it)."""
    if store_root is None or not cell["checkpoints"]:
        return None
    relative = cell["checkpoints"][index].get("rollout_file")
    if not relative:
        return None
    root = Path(store_root).resolve()
    path = (root / relative).resolve()
    if not path.is_relative_to(root) or not path.is_file():
        return None
    return RolloutBatch.load(path)


# ------------------------------------------------------------------------------------------ figures
def synergy_development(report: Report, label: str) -> Figure | None:
    """Spatiotemporal R² curve of every checkpoint, coloured by env step; one panel per algorithm.

    Each checkpoint's curve is the mean over the algorithm's finished seeds (thesis Figs. 2.3, 2.10).
    """
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    from matplotlib.ticker import MaxNLocator

    groups = {}
    for algorithm, cells in _by_algorithm(_done(report, label)).items():
        by_step: dict[int, list[list[float]]] = {}
        for cell in cells:
            for cp in cell["checkpoints"]:
                curve = cp["curves"].get("spatiotemporal_r2")
                if curve and all(_finite(v) for v in curve):
                    by_step.setdefault(cp["step"], []).append(curve)
        curves = {s: np.mean(np.asarray(c, dtype=float), axis=0) for s, c in sorted(by_step.items())}
        if curves:
            groups[algorithm] = curves
    if not groups:
        return None
    steps = [s for curves in groups.values() for s in curves]
    norm = Normalize(min(steps), max(max(steps), min(steps) + 1))
    cmap = colormaps["viridis"]
    fig = _figure(4.2 * min(len(groups), 3) + 1.0, 3.4 * math.ceil(len(groups) / 3))
    axes = _grid(fig, len(groups))
    for ax, (algorithm, curves) in zip(axes, groups.items(), strict=True):
        for step, curve in curves.items():
            ax.plot(np.arange(1, len(curve) + 1), curve, color=cmap(norm(step)), lw=1.4, marker=".")
        _set_title(ax, f"{label} — {algorithm}{title_words(report, 'sa', label)}", 10)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("number of spatiotemporal components k [—]")
        ax.set_ylabel("R² [—]")
        ax.set_ylim(min(0.0, *(float(c.min()) for c in curves.values())), 1.02)
    fig.colorbar(ScalarMappable(norm, cmap), ax=axes, label="env steps")
    return fig


def _training_metrics(report: Report, label: str) -> list[str]:
    table = _table(report, label) or {}
    middle = "ee_index" if "ee_index" in table.get("columns", ()) else "performance_energy"
    return ["sa", "performance", middle, "energy"]


def training_curves(report: Report, label: str) -> Figure | None:
    """SA, performance, performance-energy (E-E index for tracking) and energy over training.

    Mean over seeds with a ±sd band per algorithm, x = env steps (thesis Fig. 2.12). None unless some
    algorithm has at least two checkpoints.
    """
    groups = _by_algorithm(_done(report, label))
    if not any(len(c["checkpoints"]) > 1 for cells in groups.values() for c in cells):
        return None
    metrics = [
        m
        for m in _training_metrics(report, label)
        if any(
            _finite(cp["metrics"].get(m))
            for cells in groups.values()
            for c in cells
            for cp in c["checkpoints"]
        )
    ]
    if not metrics:
        return None
    colours = _colours(report)
    fig = _figure(4.2 * min(len(metrics), 2) + 0.5, 3.0 * math.ceil(len(metrics) / 2))
    for ax, metric in zip(_grid(fig, len(metrics), columns=2), metrics, strict=True):
        for algorithm, cells in groups.items():
            by_step: dict[int, list[float]] = {}
            for cell in cells:
                for cp in cell["checkpoints"]:
                    if _finite(cp["metrics"].get(metric)):
                        by_step.setdefault(cp["step"], []).append(float(cp["metrics"][metric]))
            if not by_step:
                continue
            steps = np.array(sorted(by_step))
            stats = np.array([_mean_sd(by_step[s]) for s in steps])
            colour = colours[algorithm]
            ax.plot(steps, stats[:, 0], color=colour, marker="o", ms=3, label=_literal(algorithm))
            ax.fill_between(
                steps, stats[:, 0] - stats[:, 1], stats[:, 0] + stats[:, 1], color=colour, alpha=0.2
            )
        ax.set_xlabel("env steps")
        ax.set_ylabel(_axis_label(report, metric, label))
        ax.legend(fontsize=8)
    _set_suptitle(fig, f"{label}: over training (mean ± sd over seeds)", 10)
    return fig


def _p_text(table: Mapping[str, Any], metric: str) -> str:
    lines = [
        f"{c['a']} vs {c['b']}: p = {c['p_value']:.2g} ({adjusted_p(c):.2g})"
        for c in table["comparisons"]
        if c["metric"] == metric and _finite(c["p_value"]) and _finite(adjusted_p(c))
    ]
    return "\n".join(lines)


def run_bars(report: Report, label: str) -> Figure | None:
    """Bars of each leaderboard column (FSA, DSA, SEA, final performance, energy, ...) per algorithm.

    Error bars are the sd over seeds; each panel is annotated with the comparison p-values (adjusted across
    the report's family in brackets) of its metric (thesis Figs. 2.13, 2.14). Columns without any value are
    left out.
    None for a table of one algorithm: one bar per panel compares nothing, and the leaderboard table
    already holds its values.
    """
    table = _table(report, label)
    if table is None or len(table["rows"]) < 2:
        return None
    columns = [c for c in table["columns"] if any(r["metrics"][c]["mean"] is not None for r in table["rows"])]
    if not columns:
        return None
    colours = _colours(report)
    fig = _figure(3.2 * min(len(columns), 3) + 0.5, 3.2 * math.ceil(len(columns) / 3))
    for ax, column in zip(_grid(fig, len(columns)), columns, strict=True):
        rows = table["rows"]
        x = np.arange(len(rows))
        means = [r["metrics"][column]["mean"] for r in rows]
        sds = [r["metrics"][column]["sd"] or 0.0 for r in rows]
        ax.bar(
            x,
            [m if m is not None else 0.0 for m in means],
            yerr=sds,
            capsize=4,
            color=[colours[r["algorithm"]] for r in rows],
        )
        for xi, mean in zip(x, means, strict=True):
            if mean is None:
                ax.text(xi, 0, "n/a", ha="center", va="bottom", fontsize=8)
        ax.set_xticks(x, [_literal(r["algorithm"]) for r in rows])
        ax.set_xlabel("algorithm")
        ax.set_ylabel(_axis_label(report, column, label, run_level=True))
        note = _p_text(table, column)
        if note:
            _set_title(ax, note, 7)
    _set_suptitle(fig, f"{label}: run-level metrics (mean ± sd over seeds; p, family-adjusted)", 10)
    return fig


def sweep_groups(report: Report) -> dict[tuple[str, str], list[Mapping[str, Any]]]:
    """Finished swept cells grouped by agent entry (agent name and fixed parameters) and swept parameter.

    The entry reads like the report's sweep section titles: ``name (k=v, …)``, its fixed parameters sorted.
    """
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for cell in _done(report):
        sweep = cell.get("sweep")
        if not sweep:
            continue
        param, value = sweep
        fixed = {k: v for k, v in cell["agent_params"].items() if k != param}
        suffix = f"[{param}={value}]"
        name = cell["agent_label"]
        name = name[: -len(suffix)] if name.endswith(suffix) else cell["agent"]
        key = (
            f"{name} ({', '.join(f'{k}={v}' for k, v in sorted(fixed.items()))})"
            if fixed and name == cell["agent"]
            else name,
            param,
        )
        groups.setdefault(key, []).append(cell)
    return groups


def sweep_sea(report: Report, group: tuple[str, str]) -> Figure | None:
    """SEA against the swept parameter's value, one line per algorithm, sd error bars (Figs. 3.7-3.12)."""
    cells = sweep_groups(report).get(group, [])
    values = list(dict.fromkeys(c["sweep"][1] for c in cells))
    if len(values) < 2:
        return None
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    position = {v: (float(v) if numeric else float(i)) for i, v in enumerate(values)}
    colours = _colours(report)
    fig = _figure(5.5, 3.6)
    ax = fig.add_subplot()
    drawn = False
    for algorithm, members in _by_algorithm(cells).items():
        points = []
        for value in values:
            sea = [c["run_metrics"].get("sea") for c in members if c["sweep"][1] == value]
            sea = [float(s) for s in sea if _finite(s)]
            if sea:
                points.append((position[value], *_mean_sd(sea)))
        if not points:
            continue
        x, mean, sd = np.array(points).T
        ax.errorbar(
            x, mean, yerr=sd, marker="o", capsize=4, color=colours[algorithm], label=_literal(algorithm)
        )
        drawn = True
    if not drawn:
        return None
    name, param = group
    ax.set_xticks([position[v] for v in values], [_literal(v) for v in values])
    ax.set_xlabel(_literal(f"{param} (swept parameter)"))
    ax.set_ylabel(_axis_label(report, "sea", run_level=True))
    _set_title(ax, f"{name}: SEA along {param} (mean ± sd over seeds){title_words(report, 'sea')}", 10)
    ax.legend(fontsize=8)
    return fig


def classify_regions(performance: Sequence[float], sea: Sequence[float], direction: str) -> list[str]:
    """The region of each point, split at the medians of the points given (rule: :func:`synbench.region`).

    "High performance" means better than or equal to the median (greater for ``direction == "higher"``,
    smaller for ``"lower"``, e.g. an RMS error); "high SEA" means SEA greater than or equal to its median.
    """
    p_median, s_median = float(np.median(performance)), float(np.median(sea))
    return [
        region(float(p), float(s), p_median, s_median, direction)
        for p, s in zip(performance, sea, strict=True)
    ]


def performance_sea_kinds(report: Report) -> list[str]:
    """The performance kinds of the report's tables, in order (one scatter figure each)."""
    return list(dict.fromkeys(t["performance_kind"] for t in report["tables"]))


def performance_sea(report: Report, kind: str) -> Figure | None:
    """Final performance against SEA of every finished cell of one performance kind, in four regions.

    The split is at the medians of the points shown (:func:`classify_regions`); for a lower-is-better
    performance the y axis is inverted, so "up" is always better (thesis Fig. 3.14).
    """
    tables = [t for t in report["tables"] if t["performance_kind"] == kind]
    labels = {t["agent"] for t in tables}
    cells = [
        c
        for c in _done(report)
        if c["agent_label"] in labels
        and _finite(c["run_metrics"].get("performance"))
        and _finite(c["run_metrics"].get("sea"))
    ]
    if len(cells) < 2:
        return None
    direction = tables[0]["directions"].get("performance", "higher")
    perf = [float(c["run_metrics"]["performance"]) for c in cells]
    sea = [float(c["run_metrics"]["sea"]) for c in cells]
    regions = classify_regions(perf, sea, direction)
    colours = _colours(report)
    markers = dict(zip(dict.fromkeys(c["agent_label"] for c in cells), "osD^v<>pPX*h", strict=False))
    fig = _figure(6.5, 4.6)
    ax = fig.add_subplot()
    for cell, x, y in zip(cells, sea, perf, strict=True):
        ax.scatter(x, y, color=colours[cell["algorithm"]], marker=markers.get(cell["agent_label"], "o"), s=36)
    p_median, s_median = float(np.median(perf)), float(np.median(sea))
    ax.axvline(s_median, color="grey", ls="--", lw=0.8)
    ax.axhline(p_median, color="grey", ls="--", lw=0.8)
    ax.margins(0.2)
    if direction == "lower":
        ax.invert_yaxis()
    for text, (hx, hy) in zip(REGIONS, ((0.02, 0.97), (0.98, 0.97), (0.98, 0.03), (0.02, 0.03)), strict=True):
        count = regions.count(text)
        ax.text(
            hx,
            hy,
            f"{text} ({count})",
            transform=ax.transAxes,
            fontsize=8,
            color="dimgrey",
            ha="left" if hx < 0.5 else "right",
            va="top" if hy > 0.5 else "bottom",
        )
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=c, marker="o", ls="", label=_literal(a))
        for a, c in colours.items()
        if any(cell["algorithm"] == a for cell in cells)
    ]
    handles += [
        Line2D([], [], color="k", marker=m, ls="", label=_fitted(fig, lab, 7, 0.3), mfc="none")
        for lab, m in markers.items()
    ]  # a legend of agent labels right of the axes: at most 30 % of the width, or the axes collapse
    ax.legend(handles=handles, fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    ax.set_xlabel(_axis_label(report, "sea", run_level=True))
    better = "lower is better, axis inverted" if direction == "lower" else "higher is better"
    ax.set_ylabel(f"{_axis_label(report, 'performance', tables[0]['agent'], run_level=True)} ({better})")
    _set_title(ax, f"performance vs SEA ({kind}); split at the medians{title_words(report, 'sea')}", 10)
    return fig


def _final_cells(report: Report, label: str) -> dict[str, Mapping[str, Any]]:
    """The first finished seed of each algorithm (seed 0 where it exists)."""
    return {a: cells[0] for a, cells in _by_algorithm(_done(report, label)).items()}


def spatial_loadings(report: Report, label: str) -> Figure | None:
    """First spatial-synergy component's loading per joint at the final checkpoint (Figs. 2.9, 4.7)."""
    found = {
        a: (c, c["checkpoints"][-1]["curves"].get("spatial_loadings"))
        for a, c in _final_cells(report, label).items()
    }
    found = {a: v for a, v in found.items() if v[1]}
    if not found:
        return None
    colours = _colours(report)
    fig = _figure(4.0 * min(len(found), 3) + 0.5, 3.4 * math.ceil(len(found) / 3))
    for ax, (algorithm, (cell, loadings)) in zip(_grid(fig, len(found)), found.items(), strict=True):
        names = list(cell.get("actuators") or []) or [f"joint {j}" for j in range(len(loadings))]
        if len(names) != len(loadings):
            names = [f"joint {j}" for j in range(len(loadings))]
        ax.bar(
            np.arange(len(loadings)), [v if _finite(v) else 0.0 for v in loadings], color=colours[algorithm]
        )
        ax.set_xticks(
            np.arange(len(loadings)),
            [_literal(n) for n in names],
            rotation=45 if len(names) > 4 else 0,
            ha="right" if len(names) > 4 else "center",
            fontsize=8,
        )
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xlabel("joint (actuator)")
        ax.set_ylabel("loading of component 1 [—]")
        _set_title(ax, f"{algorithm}, seed {cell['seed']}, step {cell['checkpoints'][-1]['step']}", 9)
    _set_suptitle(fig, f"{label}: spatial synergy loadings (final checkpoint)", 10)
    return fig


def _rollout_panels(
    report: Report,
    label: str,
    store_root: Path | None,
    usable: Callable[[RolloutBatch, Mapping[str, Any]], bool],
) -> dict[str, tuple[Mapping[str, Any], RolloutBatch]]:
    out = {}
    for algorithm, cell in _final_cells(report, label).items():
        batch = load_rollout(store_root, cell)
        if batch is not None and usable(batch, cell):
            out[algorithm] = (cell, batch)
    return out


GAIT_DIAGRAM_SECONDS = 4.0
"""How much of a rollout a stance diagram shows, its end: a few strides, each footfall visible (a whole
1000-step FullCheetah rollout, 50 s, packs about 150 strides into the figure's width)."""


def gait_diagram(report: Report, label: str, store_root: Path | None) -> Figure | None:
    """Stance diagram of rollout 0 of the final checkpoint: one row per foot, black in contact (Fig. 4.6).

    Shows its last :data:`GAIT_DIAGRAM_SECONDS` (the whole rollout when it is shorter), x in the
    rollout's own time [s].
    """
    panels = _rollout_panels(
        report, label, store_root, lambda b, _c: b.contacts is not None and b.contacts.size > 0
    )
    if not panels:
        return None
    fig = _figure(9.0, 1.2 + 1.3 * len(panels))
    for ax, (algorithm, (cell, batch)) in zip(
        _grid(fig, len(panels), columns=1), panels.items(), strict=True
    ):
        contacts = np.asarray(batch.contacts[0], dtype=float).T > 0.5  # (C, T)
        t_end = contacts.shape[1] * batch.dt
        shown = min(contacts.shape[1], max(1, round(GAIT_DIAGRAM_SECONDS / batch.dt)))
        ax.imshow(
            contacts[:, -shown:],
            aspect="auto",
            cmap="Greys",
            vmin=0,
            vmax=1,
            interpolation="nearest",
            extent=(t_end - shown * batch.dt, t_end, contacts.shape[0] - 0.5, -0.5),
        )
        ax.set_yticks(
            np.arange(contacts.shape[0]), [f"foot {k + 1}" for k in range(contacts.shape[0])], fontsize=8
        )
        ax.set_xlabel("time [s]")
        ax.set_ylabel("foot")
        _set_title(
            ax,
            f"{algorithm}, seed {cell['seed']}, step {cell['checkpoints'][-1]['step']}, rollout 0, its last "
            f"{shown * batch.dt:.3g} s (black = in contact)",
            9,
        )
    _set_suptitle(fig, f"{label}: gait stance diagram", 10)
    return fig


def phase_portrait(report: Report, label: str, store_root: Path | None) -> Figure | None:
    """The two joints of ``joint_pairs["joint_correlation"]`` against each other, rollout 0 (Fig. 2.20)."""

    def usable(batch: RolloutBatch, cell: Mapping[str, Any]) -> bool:
        pair = (cell.get("joint_pairs") or {}).get("joint_correlation")
        return bool(pair) and batch.qpos is not None and max(pair) < batch.qpos.shape[-1]

    panels = _rollout_panels(report, label, store_root, usable)
    if not panels:
        return None
    colours = _colours(report)
    fig = _figure(3.8 * min(len(panels), 3) + 0.5, 3.6 * math.ceil(len(panels) / 3))
    for ax, (algorithm, (cell, batch)) in zip(_grid(fig, len(panels)), panels.items(), strict=True):
        i, j = cell["joint_pairs"]["joint_correlation"]
        names = list(cell.get("actuators") or [])
        names += [f"joint {k}" for k in range(len(names), batch.qpos.shape[-1])]
        ax.plot(batch.qpos[0, :, i], batch.qpos[0, :, j], color=colours[algorithm], lw=0.8)
        r = cell["checkpoints"][-1]["metrics"].get("joint_correlation")
        ax.set_xlabel(_literal(f"{names[i]} angle [rad]"))
        ax.set_ylabel(_literal(f"{names[j]} angle [rad]"))
        _set_title(
            ax, f"{algorithm}, seed {cell['seed']}: r = {r:.3f}" if _finite(r) else f"{algorithm}: r = n/a", 9
        )
    _set_suptitle(fig, f"{label}: joint phase portrait (rollout 0, final checkpoint)", 10)
    return fig


def _plane(points: np.ndarray) -> tuple[int, int]:
    """The two axes along which ``points`` (n, 3) spread the most, in axis order."""
    spread = np.ptp(points, axis=0)
    a, b = sorted(np.argsort(spread)[-2:])
    return int(a), int(b)


def fingertip_path(report: Report, label: str, store_root: Path | None) -> Figure | None:
    """Tracked point's path against the target's, rollout 0 of the final checkpoint (Fig. 2.18).

    Needs the signals that an agent's :class:`synbench.TrackedPoint` capability records
    (``tracked_point``, ``target``), drawn in the plane in which they spread the most (x-z for Arm2D).
    Where the rollouts have only ``task_error`` (older stores), its components over time are drawn instead.
    """
    panels = _rollout_panels(
        report,
        label,
        store_root,
        lambda b, _c: TrackedPoint.recorded_in(b) or b.task_error is not None,
    )
    if not panels:
        return None
    colours = _colours(report)
    fig = _figure(4.2 * min(len(panels), 3) + 0.5, 3.8 * math.ceil(len(panels) / 3))
    for ax, (algorithm, (cell, batch)) in zip(_grid(fig, len(panels)), panels.items(), strict=True):
        title = f"{algorithm}, seed {cell['seed']}, step {cell['checkpoints'][-1]['step']}"
        if TrackedPoint.recorded_in(batch):
            tip, target = batch.tracked_point[0], batch.target[0]
            a, b = _plane(np.concatenate([target, tip]))
            axis = "xyz"
            ax.plot(target[:, a], target[:, b], color="k", ls="--", lw=1.0, label="target")
            ax.plot(tip[:, a], tip[:, b], color=colours[algorithm], lw=1.0, label="fingertip")
            ax.set_xlabel(f"{axis[a]} [m]")
            ax.set_ylabel(f"{axis[b]} [m]")
            ax.set_aspect("equal", adjustable="datalim")
        else:
            error = batch.task_error[0]
            t = np.arange(1, error.shape[0] + 1) * batch.dt
            for k in range(error.shape[1]):
                ax.plot(t, error[:, k], lw=0.8, label=f"error {'xyz'[k] if error.shape[1] == 3 else k}")
            ax.set_xlabel("time [s]")
            ax.set_ylabel("tracking error [m]")
        ax.legend(fontsize=7)
        _set_title(ax, title, 9)
    _set_suptitle(fig, f"{label}: fingertip path vs target (rollout 0, final checkpoint)", 10)
    return fig


# ------------------------------------------------------------------------------------------ listing
def report_figures(report: Report, store_root: Path | None = None) -> Iterator[FigureItem]:
    """Every figure that applies to the report, per table and then across tables, in a stable order."""
    for table in report["tables"]:
        label = table["agent"]
        slug = slugify(label)
        per_table: list[tuple[str, str, Figure | None]] = [
            (
                "development",
                "synergy development: spatiotemporal R² per checkpoint",
                synergy_development(report, label),
            ),
            ("training", "SA, performance and energy over training", training_curves(report, label)),
            ("run_metrics", "run-level metrics per algorithm with p-values", run_bars(report, label)),
            ("loadings", "spatial synergy loadings per joint", spatial_loadings(report, label)),
            ("synergy_sets", "spatial synergies per joint (PCA)", synergy_heatmaps(report, label)),
            (
                "synergy_counts",
                "synergy count and similarity to the final set",
                synergy_over_training(report, label),
            ),
            ("gait", "gait stance diagram", gait_diagram(report, label, store_root)),
            ("phase", "joint phase portrait", phase_portrait(report, label, store_root)),
            ("fingertip", "fingertip path vs target", fingertip_path(report, label, store_root)),
            ("postures", "postural synergies over training", postures_over_training(report, label)),
        ]
        for name, caption, fig in per_table:
            if fig is not None:
                yield FigureItem(f"{slug}__{name}", f"{label}: {caption}", fig, label)
    for group in sweep_groups(report):
        fig = sweep_sea(report, group)
        if fig is not None:
            yield FigureItem(
                f"sweep__{slugify(group[0])}__{slugify(group[1])}", f"{group[0]}: SEA along {group[1]}", fig
            )
    postural = postural_synergies(report, store_root)  # across tables: one hand's postures, every task
    if postural is not None:
        yield FigureItem("postural_synergies", "postural synergies: VAF vs components and loadings", postural)
    for kind in performance_sea_kinds(report):
        fig = performance_sea(report, kind)
        if fig is not None:
            yield FigureItem(f"performance_sea__{slugify(kind)}", f"performance vs SEA ({kind})", fig)
    aggregates = report_aggregates(report)  # two algorithms or more: across configurations
    if aggregates is not None:
        for name, caption, fig in (
            ("sample_efficiency", "sample efficiency: IQM, 95 % bands", sample_efficiency_figure),
            ("performance_profiles", "performance profiles with 95 % bands", profile_figure),
        ):
            drawn = fig(aggregates)
            if drawn is not None:
                yield FigureItem(f"aggregates__{name}", caption, drawn)


__all__ = [
    "REGIONS",
    "FigureItem",
    "classify_regions",
    "fingertip_path",
    "gait_diagram",
    "load_rollout",
    "performance_sea",
    "performance_sea_kinds",
    "phase_portrait",
    "report_figures",
    "run_bars",
    "slugify",
    "spatial_loadings",
    "sweep_groups",
    "sweep_sea",
    "synergy_development",
    "training_curves",
]
