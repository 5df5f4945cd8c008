"""Study views of a report: the questions the thesis's studies ask, as tables (no rendering).

- ``sweep`` (thesis ch. 3): one row per swept value × algorithm with SEA, performance and the region of
  the performance-vs-SEA plane (Fig. 3.13/3.14);
- ``controller_vs_training`` (Table 2.1): a controller (one checkpoint at step 0, e.g. PD) next to each
  trained algorithm at every training step, on error, energy and E-E index;
- ``gait`` (ch. 4): per agent configuration (gait × speed × spring) × algorithm, performance, energy
  index, performance-energy and the gait phase index.

A sweep over a numeric parameter also carries ``trends``: per algorithm and metric (SEA, performance),
Spearman's rank correlation of the cells' values with the parameter's value, its exact two-sided
permutation p-value (:mod:`synbench.metrics.exact`), the smallest p the design can give and the number of
cells (each seed one point), so a report can say in one line whether SEA rises along the sweep. The
report adjusts these p-values with its other tests as one family (:func:`synbench.leaderboard.build_report`).

A study appears only where it applies. Every value is a summary over seeds (mean, sd, n, values) like the
leaderboards', and every number comes from the same store, so all formats show the same figures.

**Regions** (:func:`region`): within one sweep, a row's performance is *high* when it is at least as
good as the median over the sweep's rows (in the metric's own direction: for an RMS error, lower is
better), and its SEA is *high* when it is at least the median SEA. Optimal = high performance and low
SEA; redundant = high and high; underperformed = low performance and high SEA; unfit = low and low.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from synbench.metrics import exact

REGIONS = ("optimal", "redundant", "underperformed", "unfit")

TREND_METRICS = ("sea", "spatial_sea", "performance")
"""The run-level metrics a numeric sweep tests for a trend (each where the cells have it)."""


def region(
    performance: float, sea: float, median_performance: float, median_sea: float, direction: str
) -> str:
    """The performance-vs-SEA region of one point (see the module docstring for the rule)."""
    good = performance <= median_performance if direction == "lower" else performance >= median_performance
    high_sea = sea >= median_sea
    if good:
        return "redundant" if high_sea else "optimal"
    return "underperformed" if high_sea else "unfit"


def _summary(values: Sequence[float | None]) -> dict[str, Any]:
    finite = [float(v) for v in values if v is not None and math.isfinite(v)]
    if not finite:
        return {"mean": None, "sd": None, "n": 0, "values": []}
    sd = float(np.std(finite, ddof=1)) if len(finite) > 1 else None
    return {"mean": float(np.mean(finite)), "sd": sd, "n": len(finite), "values": finite}


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def spearman_trend(x: Sequence[float], y: Sequence[float | None]) -> dict[str, Any] | None:
    """Spearman's ρ of y on x over the pairs with a finite y, its exact two-sided p, n and the design's p_min.

    The p-value is a permutation p (:func:`synbench.metrics.exact.spearman_trend`): over every distinct
    arrangement of the swept values against the cells' values where they number at most
    :data:`~synbench.metrics.exact.MAX_EXACT` (3 levels × 3 seeds: 1,680), otherwise over seeded random
    permutations. ``p_min`` is the smallest p-value the design can give (3 × 3: 2/1680 ≈ 0.0012).

    Args:
        x: the swept parameter's value of each cell, (N,).
        y: the metric of each cell, (N,); ``None`` or non-finite entries are left out.

    Returns:
        ``{"rho", "p", "n", "method", "p_min"}``, or ``None`` with fewer than 3 pairs, fewer than 2 distinct
        x, or a constant y (ρ undefined).
    """
    test = exact.spearman_trend(x, y)
    if test is None:
        return None
    return {"rho": test.statistic, "p": test.p, "n": test.n, "method": test.method, "p_min": test.p_min}


def _trends(members: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Spearman trends of SEA and performance along a numeric sweep, per algorithm (see module doc)."""
    if not all(_is_number(c["sweep"][1]) for c in members):
        return []
    found = []
    for algorithm in dict.fromkeys(c["algorithm"] for c in members):
        chosen = [c for c in members if c["algorithm"] == algorithm]
        for metric in TREND_METRICS:
            trend = spearman_trend(
                [c["sweep"][1] for c in chosen], [c["run_metrics"].get(metric) for c in chosen]
            )
            if trend is not None:
                found.append({"algorithm": algorithm, "metric": metric, **trend})
    return found


def _column(
    key: str, definitions: Mapping[str, Mapping[str, Any]], task: str | None = None
) -> dict[str, Any]:
    d = definitions.get(key, {})
    label = (d.get("label_by_task") or {}).get(task, d.get("label", key)) if task else d.get("label", key)
    return {"key": key, "label": label, "unit": d.get("unit", ""), "summary": True}


def _done(cells: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    return [c for c in cells if c["status"] == "done"]


def _sweeps(cells: Sequence[Mapping[str, Any]], definitions: Mapping[str, Mapping[str, Any]]) -> list[dict]:
    groups: dict[tuple, list[Mapping[str, Any]]] = {}
    for cell in _done(cells):
        if not cell.get("sweep"):
            continue
        param, _ = cell["sweep"]
        base = {k: v for k, v in cell["agent_params"].items() if k != param}
        key = (cell["agent"], param, tuple(sorted((k, str(v)) for k, v in base.items())))
        groups.setdefault(key, []).append(cell)
    studies = []
    for (agent, param, base), members in groups.items():
        task = members[0].get("performance", "distance")
        direction = (definitions["performance"].get("direction_by_task") or {}).get(
            task, definitions["performance"]["direction"]
        )
        rows = []
        for value in dict.fromkeys(c["sweep"][1] for c in members):
            for algorithm in dict.fromkeys(c["algorithm"] for c in members):
                chosen = [c for c in members if c["sweep"][1] == value and c["algorithm"] == algorithm]
                if not chosen:
                    continue
                rows.append(
                    {
                        "value": value,
                        "algorithm": algorithm,
                        "agent": chosen[0]["agent_label"],
                        **{
                            m: _summary([c["run_metrics"].get(m) for c in chosen])
                            for m in ("sea", "performance")
                        },
                    }
                )
        points = [(r["performance"]["mean"], r["sea"]["mean"]) for r in rows]
        usable = [(p, s) for p, s in points if p is not None and s is not None]
        if usable:
            median_p = float(np.median([p for p, _ in usable]))
            median_s = float(np.median([s for _, s in usable]))
        for row, (p, s) in zip(rows, points, strict=True):
            usable_row = p is not None and s is not None
            row["region"] = region(p, s, median_p, median_s, direction) if usable_row else None
        title = f"{agent}: SEA and performance along {param}"
        if base:
            title += " (" + ", ".join(f"{k}={v}" for k, v in base) + ")"
        studies.append(
            {
                "kind": "sweep",
                "title": title,
                "agent": agent,
                "param": param,
                "performance_direction": direction,
                "medians": {"performance": median_p, "sea": median_s} if usable else None,
                "trends": _trends(members),
                "columns": [
                    {"key": "value", "label": param, "unit": "", "summary": False},
                    {"key": "algorithm", "label": "algorithm", "unit": "", "summary": False},
                    _column("sea", definitions),
                    _column("performance", definitions, task),
                    {"key": "region", "label": "region", "unit": "", "summary": False},
                ],
                "rows": rows,
            }
        )
    return studies


_TABLE_2_1 = ("performance", "window_error", "energy", "ee_index")


def _controller_vs_training(
    cells: Sequence[Mapping[str, Any]], definitions: Mapping[str, Mapping[str, Any]]
) -> list[dict]:
    studies = []
    for label in dict.fromkeys(c["agent_label"] for c in cells):
        members = [c for c in _done(cells) if c["agent_label"] == label]
        if not members or members[0].get("performance") != "tracking_rms":
            continue
        controllers = {c["algorithm"] for c in members if c.get("checkpoint_schedule") == [0]}
        trained = [a for a in dict.fromkeys(c["algorithm"] for c in members) if a not in controllers]
        if not controllers or not trained:
            continue
        shown = [m for m in _TABLE_2_1 if m in definitions]  # a store's table lacks metrics added since
        rows = []
        for algorithm in [*sorted(controllers), *trained]:
            chosen = [c for c in members if c["algorithm"] == algorithm]
            for step in sorted({cp["step"] for c in chosen for cp in c["checkpoints"]}):
                at = [cp["metrics"] for c in chosen for cp in c["checkpoints"] if cp["step"] == step]
                rows.append(
                    {
                        "algorithm": algorithm,
                        "step": step,
                        **{m: _summary([values.get(m) for values in at]) for m in shown},
                    }
                )
        studies.append(
            {
                "kind": "controller_vs_training",
                "title": f"{label}: {', '.join(sorted(controllers))} vs training, per checkpoint (Table 2.1)",
                "agent": label,
                "columns": [
                    {"key": "algorithm", "label": "algorithm", "unit": "", "summary": False},
                    {"key": "step", "label": "env steps", "unit": "", "summary": False},
                    *(_column(m, definitions, "tracking_rms") for m in shown),
                ],
                "rows": rows,
            }
        )
    return studies


_GAIT = ("performance", "energy_index", "performance_energy", "gait_phase")


def _gait(cells: Sequence[Mapping[str, Any]], definitions: Mapping[str, Mapping[str, Any]]) -> list[dict]:
    members = [c for c in _done(cells) if c["run_metrics"].get("gait_phase") is not None]
    if not members:
        return []
    params = list(dict.fromkeys(k for c in members for k in c["agent_params"]))
    rows = []
    for label in dict.fromkeys(c["agent_label"] for c in members):
        for algorithm in dict.fromkeys(c["algorithm"] for c in members if c["agent_label"] == label):
            chosen = [c for c in members if c["agent_label"] == label and c["algorithm"] == algorithm]
            rows.append(
                {
                    "agent": label,
                    **{f"param:{k}": chosen[0]["agent_params"].get(k) for k in params},
                    "algorithm": algorithm,
                    **{m: _summary([c["run_metrics"].get(m) for c in chosen]) for m in _GAIT},
                }
            )
    varying = [k for k in params if len({str(r[f"param:{k}"]) for r in rows}) > 1]
    return [
        {
            "kind": "gait",
            "title": "Gaits: performance and energy per configuration (ch. 4)",
            "columns": [
                {"key": "agent", "label": "agent", "unit": "", "summary": False},
                *({"key": f"param:{k}", "label": k, "unit": "", "summary": False} for k in varying),
                {"key": "algorithm", "label": "algorithm", "unit": "", "summary": False},
                *(_column(m, definitions, "distance") for m in _GAIT),
            ],
            "rows": rows,
        }
    ]


def build_studies(cells: Sequence[Mapping[str, Any]], metrics: Sequence[Mapping[str, Any]]) -> list[dict]:
    """Every study view that applies to the report's cells.

    Args:
        cells: the report's cells (with ``checkpoints`` and ``run_metrics``).
        metrics: the run's run-level metric definitions (the report's ``metrics``).
    """
    definitions = {m["name"]: m for m in metrics}
    if "performance" not in definitions:
        return []
    studies = _sweeps(cells, definitions) if "sea" in definitions else []
    if all(m in definitions for m in _TABLE_2_1):
        studies += _controller_vs_training(cells, definitions)
    if all(m in definitions for m in _GAIT):
        studies += _gait(cells, definitions)
    return studies
