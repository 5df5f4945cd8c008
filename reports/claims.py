"""The statistics behind reports/README.md's claims table, recomputed from a study's store.

Each study directory's ``claims.json`` is the output of one of these commands (the README of the study
says which); they read the store through ``synbench report STORE --format json`` and use synbench's own
tests (:func:`synbench.metrics.stats.compare`, Welch's t-test unless said otherwise) and scipy for the
regressions::

    python reports/claims.py sweep STORE --param dof                 # SEA, FSA, performance along a sweep
    python reports/claims.py controller STORE --controller pd       # a controller vs a trained algorithm
    python reports/claims.py algorithms STORE --a sac --b td3       # two algorithms, agent by agent
    python reports/claims.py gait STORE [--with OTHER ...]          # gait modes, speeds, springs (ch. 4)
    python reports/claims.py protocols STORE --against OTHER        # the same models, two evaluations
    python reports/claims.py synergies STORE --a sac --b td3        # synergy counts, similarity, W1 signs
    python reports/claims.py rejudge FILE... [--write]             # a claims file's trends made exact

``--with OTHER`` (repeatable) adds the finished cells of other stores of the same suite, profile and
settings, e.g. the slices of one study run as separate stores (``--only``): the gait claims of 5 m/s
read with those of 3 m/s, the spring presets with the default one.

Means and sds are over seeds (sd with ddof 1); every p-value is two-sided; n is the number of seeds per
group. Trends are Spearman's ρ with an exact permutation p (:func:`synbench.analysis.studies.spearman_trend`,
the design's smallest attainable p beside it as ``spearman_p_min``); two-group comparisons add the exact
permutation p of the difference of means (``p_exact``) and its design floor (``p_min_exact``) beside
Welch's. **One family per file**: every p-value a claims file prints is Holm-adjusted across all of them
(:func:`adjust_family`; ``<key>_adjusted`` beside each, ``multiplicity`` at the top), and the claims
table's verdicts read the adjusted values. Flagged checkpoints are reported as counts (the degenerate
ones apart), never dropped here (the run-level values already follow the suite's ``exclude_flagged``). A
metric that is undefined for some cells (the UCM index ΔV, ``ucm``, has no value without a null space,
e.g. Arm2D with 2 joints) is claimed over the cells that have it, and the others are counted as
``undefined``. The output names the store's ``evaluation.variability`` (``"none"`` unless the suite set
one), so a claim under a variability sits next to the ``none`` claim of the same study.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats as scipy_stats

from synbench.analysis.report_validity import report_metric_validity
from synbench.analysis.studies import spearman_trend
from synbench.metric_table import reduction, steps_kept_past
from synbench.metrics import exact
from synbench.metrics.stats import compare, exact_p_min, summary

FINAL_ONLY = ("energy_ref",)  # the reference code's energy proxy Σ|a|·|Δq|: no run-level value for arms
RUN_METRICS = (
    "spatial_sa",
    "spatial_sea",
    "fsa",
    "dsa",
    "sea",
    "performance",
    "window_error",
    "energy",
    "ee_index",
    "performance_energy",
    "ucm",
    "ucm_z",
)
SWEEP_METRICS = (
    "spatial_sea",
    "spatial_sa",
    "sea",
    "fsa",
    "performance",
    "window_error",
    "convergence_steps",
    "ucm",
    "ucm_z",
    "ucm_z0",
    "ucm_excess",
)
CONTROLLER_METRICS = ("performance", "window_error", "energy", "ee_index", "fsa", "sea", "ucm", "ucm_z")


def load_report(store: str) -> dict[str, Any]:
    """The store's report as JSON (``synbench report STORE --format json``)."""
    done = subprocess.run(
        [sys.executable, "-m", "synbench", "report", store, "--format", "json"],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        sys.exit(f"claims.py: `synbench report {store}` failed (exit {done.returncode}):\n{done.stderr}")
    return json.loads(done.stdout)


SLICE_KEYS = ("cells", "agents")
"""The suite keys that may differ between slices of one study (``--only`` selects cells and agents)."""


def merge_reports(
    report: Mapping[str, Any], others: Sequence[tuple[str, Mapping[str, Any]]]
) -> dict[str, Any]:
    """``report`` with the cells of ``others`` (``(store, report)`` pairs) added: slices of one study.

    Every other store must hold the same suite (name, profile, seeds, training, evaluation, algorithms:
    every key but the selected cells and agents) and none of ``report``'s cells; otherwise exits naming
    the store and the first key that differs.
    """
    mine = {k: v for k, v in report["suite"].items() if k not in SLICE_KEYS}
    merged = dict(report)
    cells = list(report["cells"])
    for store, other in others:
        theirs = {k: v for k, v in other["suite"].items() if k not in SLICE_KEYS}
        differ = sorted(k for k in mine.keys() | theirs.keys() if mine.get(k) != theirs.get(k))
        if differ:
            sys.exit(
                f"claims.py: --with {store}: its suite differs from the first store's in '{differ[0]}'; "
                "--with joins slices of one suite and profile (the same command with another --only)"
            )
        ids = {c["id"] for c in cells if "id" in c}
        both = [c["id"] for c in other["cells"] if c.get("id") in ids]
        if both:
            sys.exit(f"claims.py: --with {store}: cell {both[0]} is in an earlier store too; give each once")
        cells += other["cells"]
    merged["cells"] = cells
    return merged


def finished(report: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    """The store's finished cells."""
    return [c for c in report["cells"] if c["status"] == "done"]


def describe(values: Iterable[float | None]) -> dict[str, Any]:
    """Mean, sd (ddof 1) and n of the finite values; ``None`` entries (undefined) are counted apart.

    The mean and sd are :func:`synbench.metrics.stats.summary`'s, as in every report.
    """
    given = list(values)
    finite = [v for v in given if v is not None and np.isfinite(v)]
    out: dict[str, Any] = {"n": len(finite)}
    if finite:
        seeds = summary(finite)
        out["mean"] = seeds.mean
        out["sd"] = seeds.sd if seeds.n > 1 else None
    if len(given) > len(finite):
        out["undefined"] = len(given) - len(finite)
    return out


def welch(a: Sequence[float | None], b: Sequence[float | None]) -> dict[str, Any] | None:
    """Welch's t-test of a vs b (two-sided) with Hedges' g; ``None`` with fewer than 2 values a side."""
    a = [v for v in a if v is not None]
    b = [v for v in b if v is not None]
    if len(a) < 2 or len(b) < 2:
        return None
    with warnings.catch_warnings():  # n < 5 per group: the note says so, the warning would repeat it
        warnings.simplefilter("ignore")
        result = compare(a, b, "welch")
    return {
        "p": result.p_value,
        "t": result.statistic,
        "hedges_g": result.hedges_g,
        "n_a": len(a),
        "n_b": len(b),
        "p_exact": exact.two_sample(a, b).p,
        "p_min_exact": exact_p_min(len(a), len(b)),
    }


def flag_counts(cells: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    """How many of the cells' checkpoints are flagged, how many of those degenerate, and how many in all."""
    checkpoints = [cp for c in cells for cp in c["checkpoints"]]
    return {
        "flagged_checkpoints": sum(bool(cp["flagged"]) for cp in checkpoints),
        "degenerate_checkpoints": sum(_degenerate(cp.get("flag_reason")) for cp in checkpoints),
        "checkpoints": len(checkpoints),
    }


def _degenerate(reason: str | None) -> bool:
    """Flag rule 5 (identical rollouts), as synergy_analysis.is_degenerate reads a flag reason."""
    return any(part.startswith("degenerate") for part in (reason or "").split("; "))


def variability(report: Mapping[str, Any]) -> dict[str, Any]:
    """The store's ``evaluation.variability`` (``{"kind": "none"}`` for a suite that does not set it).

    Agent entries with their own variability add ``"agents"``: entry label (or name) → their table.
    """
    suite = report.get("suite", {})
    out = dict((suite.get("evaluation") or {}).get("variability") or {"kind": "none"})
    own = {
        entry.get("label") or entry.get("name"): entry["evaluation"]["variability"]
        for entry in suite.get("agents") or []
        if isinstance(entry, Mapping) and entry.get("evaluation")
    }
    if own:
        out["agents"] = own
    return out


def swept_value(cell: Mapping[str, Any], param: str) -> Any:
    """The cell's value of ``param``: an agent parameter, or a swept ``<algorithm>.<name>`` hyperparameter."""
    if param in cell["agent_params"]:
        return cell["agent_params"][param]
    sweep = cell.get("sweep")
    return sweep[1] if sweep and sweep[0] == param else None


def sweep_claims(report: Mapping[str, Any], param: str) -> dict[str, Any]:
    """SEA, FSA, performance and its convergence regressed on the swept parameter (least squares, Spearman).

    ``param`` is an agent parameter or a swept algorithm hyperparameter (``sac.ent_coef``).
    ``convergence_steps`` is recomputed from the checkpoints (:func:`convergence_steps`, fraction 0.9).
    """
    cells = [c for c in finished(report) if swept_value(c, param) is not None]
    if len(cells) < 3:
        sys.exit(f"claims.py: the store has {len(cells)} finished cells with parameter '{param}'; need >= 3")
    out: dict[str, Any] = {"n_cells": len(cells), "param": param}
    for metric in SWEEP_METRICS:
        values = [(c, _gait_value(c, metric, 0.9)) for c in cells]
        defined = [(c, v) for c, v in values if v is not None]
        x = np.array([float(swept_value(c, param)) for c, _ in defined])
        y = [v for _, v in defined]
        if len(defined) < 3 or len(set(x)) < 2:
            continue  # undefined (almost) everywhere: not claimed
        fit = scipy_stats.linregress(x, y)
        rho = spearman_trend(x, y)
        out[metric] = {
            "slope": float(fit.slope),
            "intercept": float(fit.intercept),
            "r": float(fit.rvalue),
            "p_slope": float(fit.pvalue),
            "spearman_rho": None if rho is None else rho["rho"],
            "spearman_p": None if rho is None else rho["p"],
            "spearman_p_min": None if rho is None else rho["p_min"],
            "by_value": {
                f"{v:g}": describe(yi for xi, yi in zip(x, y, strict=True) if xi == v) for v in sorted(set(x))
            },
        }
        low, high = min(x), max(x)
        out[metric]["lowest_vs_highest"] = welch(
            [yi for xi, yi in zip(x, y, strict=True) if xi == low],
            [yi for xi, yi in zip(x, y, strict=True) if xi == high],
        )
        if len(defined) < len(cells):
            out[metric]["undefined"] = len(cells) - len(defined)
            out[metric]["values_of"] = sorted({f"{v:g}" for v in x})
    return out | flag_counts(cells)


def controller_claims(report: Mapping[str, Any], controller: str) -> dict[str, Any]:
    """Per agent: the controller, each trained algorithm (final and per checkpoint), Welch p."""
    cells = finished(report)
    out: dict[str, Any] = {"controller": controller, "agents": {}}
    for label in dict.fromkeys(c["agent_label"] for c in cells):
        members = [c for c in cells if c["agent_label"] == label]
        fixed = [c for c in members if c["algorithm"] == controller]
        trained = sorted({c["algorithm"] for c in members} - {controller})
        entry: dict[str, Any] = {controller: _run_values(fixed) | _final(fixed, FINAL_ONLY)}
        entry |= flag_counts(members)
        for algorithm in trained:
            chosen = [c for c in members if c["algorithm"] == algorithm]
            entry[algorithm] = _run_values(chosen) | _final(chosen, FINAL_ONLY)
            entry[algorithm]["per_checkpoint"] = _per_checkpoint(
                chosen, ("performance", "window_error", "energy", "energy_ref", "ee_index")
            )
            entry[f"{algorithm}_vs_{controller}"] = {
                m: welch([c["run_metrics"].get(m) for c in chosen], [c["run_metrics"].get(m) for c in fixed])
                for m in CONTROLLER_METRICS
            }
        out["agents"][label] = entry
    return out


def algorithms_claims(report: Mapping[str, Any], a: str, b: str) -> dict[str, Any]:
    """Per agent: algorithms a and b on every run-level metric, Welch's t-test a vs b."""
    cells = finished(report)
    out: dict[str, Any] = {"a": a, "b": b, "agents": {}}
    for label in dict.fromkeys(c["agent_label"] for c in cells):
        group = {
            alg: [c for c in cells if c["agent_label"] == label and c["algorithm"] == alg] for alg in (a, b)
        }
        if not group[a] or not group[b]:
            continue
        entry: dict[str, Any] = {
            alg: _run_values(chosen) | flag_counts(chosen) for alg, chosen in group.items()
        }
        entry[f"{a}_vs_{b}"] = {
            m: welch([c["run_metrics"].get(m) for c in group[a]], [c["run_metrics"].get(m) for c in group[b]])
            for m in RUN_METRICS
        }
        for alg, chosen in group.items():
            entry[alg]["per_checkpoint"] = _per_checkpoint(chosen, ("sa", "performance"))
        out["agents"][label] = entry
    return out


OPPOSITE_PAIRS = {
    "thighs": (("bthigh",), ("fthigh",)),
    "limbs": (("bthigh", "bshin", "bfoot"), ("fthigh", "fshin", "ffoot")),
}
"""The thesis's Fig. 2.9 rules of HalfCheetah's first spatial synergy W1 after training: the back and front
thighs of opposite signs ("thighs"), and every front-limb joint opposite to every back-limb joint
("limbs"). Under random signs a rule holds with probability 1/2 and 2/2^6 = 1/32."""


def _opposite(
    weights: Sequence[float], joints: Sequence[str], back: Sequence[str], front: Sequence[str]
) -> bool:
    signs = {j: np.sign(w) for j, w in zip(joints, weights, strict=True)}
    backs, fronts = {signs[j] for j in back}, {signs[j] for j in front}
    return len(backs) == 1 and len(fronts) == 1 and backs != fronts and 0 not in backs | fronts


def synergy_claims(report: Mapping[str, Any], store: str, a: str, b: str) -> dict[str, Any]:
    """Per agent: the synergy counts of a and b, their similarity with chance, and W1's sign rules.

    W1 (the first PCA direction) is read at each run's first and final checkpoint from the stored sets;
    each rule is tested by an exact binomial test over the runs against its probability under random
    signs (:data:`OPPOSITE_PAIRS`).
    """
    from scipy.stats import binomtest

    from synbench.analysis.synergy_extraction import load_synergy_set

    out: dict[str, Any] = {"a": a, "b": b, "agents": {}}
    cells = finished(report)
    for section in report.get("synergies", []):
        label = section["agent"]
        group = {
            alg: [c for c in cells if c["agent_label"] == label and c["algorithm"] == alg] for alg in (a, b)
        }
        if not group[a] or not group[b]:
            continue
        entry: dict[str, Any] = {"joints": section["joints"], "threshold": section["threshold"]}
        for alg in (a, b):
            seeds = section["algorithms"][alg]["seeds"]
            entry[alg] = {
                "pca_count": describe([s["pca_count"] for s in seeds]),
                "nmf_count": describe([s["nmf_count"] for s in seeds]),
                "counts_over_training": section["algorithms"][alg]["counts"],
                "along_training": section["algorithms"][alg]["along_training"],
            }
        entry[f"{a}_vs_{b}"] = {
            "pca_count": welch(
                *([s["pca_count"] for s in section["algorithms"][alg]["seeds"]] for alg in (a, b))
            ),
            "nmf_count": welch(
                *([s["nmf_count"] for s in section["algorithms"][alg]["seeds"]] for alg in (a, b))
            ),
        }
        entry["similarity"] = section["similarity"]
        joints = section["joints"]
        if all(j in joints for names in OPPOSITE_PAIRS["limbs"] for j in names):
            rules: dict[str, Any] = {}
            for rule, (back, front) in OPPOSITE_PAIRS.items():
                chance = 0.5 if rule == "thighs" else 2 / 2 ** (len(back) + len(front))
                for when in ("first", "final"):
                    held = {}
                    for alg in (a, b):
                        held[alg] = []
                        for cell in group[alg]:
                            checkpoint = cell["checkpoints"][0 if when == "first" else -1]
                            path = (
                                Path(store) / "cells" / cell["id"] / "synergies" / f"{checkpoint['step']}.npz"
                            )
                            if path.is_file():
                                held[alg].append(
                                    _opposite(load_synergy_set(path).pca[0], joints, back, front)
                                )
                    runs = held[a] + held[b]
                    test = binomtest(sum(runs), len(runs), chance) if runs else None
                    rules[f"{rule}_{when}"] = {
                        **{alg: f"{sum(v)}/{len(v)}" for alg, v in held.items()},
                        "chance": chance,
                        "p": None if test is None else float(test.pvalue),
                    }
            entry["w1_rules"] = rules
        out["agents"][label] = entry
    return out


PROTOCOL_METRICS = ("fsa", "dsa", "sea", "performance", "window_error", "ucm", "ucm_z")


def _origin(cell: Mapping[str, Any]) -> str:
    """The trained cell behind ``cell``: its ``synbench evaluate`` source cell, else its own id."""
    source = (cell.get("evaluated") or {}).get("source") or {}
    return str(source.get("cell") or cell["id"])


def protocols_claims(report: Mapping[str, Any], against: Mapping[str, Any]) -> dict[str, Any]:
    """The same trained models under two evaluation protocols (e.g. a store and ``synbench evaluate`` of it).

    Per agent label and algorithm: each protocol's flag counts (degenerate apart) and run-level values, and
    a paired t-test (scipy's ``ttest_rel``, two-sided) over the seeds, paired by the trained cell behind each
    (:func:`_origin`): ``report`` minus ``against``.
    """
    mine = {_origin(c): c for c in finished(report)}
    theirs = {_origin(c): c for c in finished(against)}
    shared = [key for key in mine if key in theirs]
    if not shared:
        sys.exit("claims.py protocols: the two stores share no trained cell (evaluate one from the other)")
    out: dict[str, Any] = {
        "protocols": [variability(report), variability(against)],
        "paired_cells": len(shared),
        "agents": {},
    }
    groups = dict.fromkeys((mine[k]["agent_label"], mine[k]["algorithm"]) for k in shared)
    for label, algorithm in groups:
        keys = [k for k in shared if (mine[k]["agent_label"], mine[k]["algorithm"]) == (label, algorithm)]
        entry: dict[str, Any] = {"seeds": [mine[k]["seed"] for k in keys]}
        for side, cells in (("store", [mine[k] for k in keys]), ("against", [theirs[k] for k in keys])):
            entry[side] = _run_values(cells) | flag_counts(cells)
        entry["paired"] = {}
        for metric in PROTOCOL_METRICS:
            pairs = [(mine[k]["run_metrics"].get(metric), theirs[k]["run_metrics"].get(metric)) for k in keys]
            pairs = [(a, b) for a, b in pairs if a is not None and b is not None]
            if len(pairs) < 2:
                continue
            a, b = (np.array(side, dtype=float) for side in zip(*pairs, strict=True))
            with warnings.catch_warnings():  # identical pairs give nan: reported as such
                warnings.simplefilter("ignore")
                test = scipy_stats.ttest_rel(a, b)
            entry["paired"][metric] = {
                "mean_difference": float(np.mean(a - b)),
                "p": None if not np.isfinite(test.pvalue) else float(test.pvalue),
                "n": len(pairs),
            }
        out["agents"][f"{label} / {algorithm}"] = entry
    return out


# ------------------------------------------------------------------------------------------ gait (ch. 4)
GAIT_METRICS = (
    "performance",
    "convergence_steps",
    "energy_index",
    "energy",
    "performance_energy",
    "gait_phase",
    "fsa",
    "sea",
)
"""The metrics of the gait claims: distance, the steps to 90 % of it, the thesis's energy (the energy
index Σa², eq. 4.2.3) and the mechanical work, performance-energy, the gait phase index and synergy."""

SPRING_ORDER = ("min", "less", "default", "more", "max")
"""The FullCheetah damping presets from the least to the most joint-spring effect (less damping)."""


FOOT_PAIRS: dict[str, tuple[tuple[int, int], ...]] = {
    "back_left_right": ((0, 2),),
    "front_left_right": ((1, 3),),
    "diagonals": ((0, 3), (1, 2)),
}
"""Pairs of FullCheetah's ``contacts`` slots (bfootL, ffootL, bfootR, ffootR) whose footfalls are compared.

A gallop (as the gait suite imposes it: each right leg mirrors its left one) sets its left and right feet
down together, r = +1 for both girdles; a trot sets the diagonal pairs down together and the two feet of
a girdle in turn, r = +1 on the diagonals and −1 within each girdle."""


def footfall_correlations(contacts: np.ndarray) -> dict[str, float | None]:
    """Pearson r of the foot contacts of each of :data:`FOOT_PAIRS`, mean over rollouts and pairs.

    Args:
        contacts: (R, T, 4), 1.0 where a foot touches the floor (the ``contacts`` signal).

    Returns:
        Pair name → r, ``None`` where no rollout has both feet's contacts vary (a foot always down or up).
    """
    out: dict[str, float | None] = {}
    for name, pairs in FOOT_PAIRS.items():
        values = [
            float(np.corrcoef(rollout[:, i], rollout[:, j])[0, 1])
            for rollout in np.asarray(contacts, dtype=float)
            for i, j in pairs
            if rollout[:, i].std() > 0 and rollout[:, j].std() > 0
        ]
        out[name] = float(np.mean(values)) if values else None
    return out


def _final_footfalls(cell: Mapping[str, Any]) -> dict[str, float | None] | None:
    """:func:`footfall_correlations` of the cell's final checkpoint's stored rollouts, if they are there."""
    from synbench_reports.figures import load_rollout  # the reports' own reader (path kept in the store)

    batch = load_rollout(cell.get("_store"), cell)
    if batch is None or batch.contacts is None or batch.contacts.shape[-1] != 4:
        return None
    return footfall_correlations(batch.contacts)


def with_store(report: Mapping[str, Any], store: str) -> dict[str, Any]:
    """``report`` whose cells say which store they are from (``_store``: its rollouts are read there)."""
    return {**report, "cells": [{**c, "_store": store} for c in report["cells"]]}


def convergence_steps(cell: Mapping[str, Any], fraction: float = 0.9) -> float | None:
    """The env steps from which the cell's performance stays past ``fraction`` of its final value.

    Recomputed from the checkpoints with synbench's own reduction (``settle:F``, the run-level
    ``convergence_steps`` of docs/metrics.md §4.1), so a store written before that metric existed gives
    the same number as one that has it.
    """
    steps, values = _performance_series(cell)
    if steps.size < 2:
        return None
    return reduction(f"settle:{fraction:g}")(steps, values)


def _performance_series(cell: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The cell's (steps (C,), performance (C,)) over its checkpoints with a finite performance."""
    series = [
        (cp["step"], cp["metrics"].get("performance"))
        for cp in cell["checkpoints"]
        if cp["metrics"].get("performance") is not None and np.isfinite(cp["metrics"]["performance"])
    ]
    if not series:
        return np.zeros(0), np.zeros(0)
    steps, values = (np.array(column, dtype=float) for column in zip(*series, strict=True))
    return steps, values


def level_steps(
    groups: Mapping[str, Sequence[Mapping[str, Any]]], fraction: float
) -> tuple[dict[str, Any] | None, dict[str, list[float | None]]]:
    """Steps to a level every group reaches: a convergence that tells runs apart that are still rising.

    The level is ``fraction`` of the weakest group's mean final distance (the group with the lowest mean
    run-level ``performance``); each cell's value is the env steps from which it keeps that level
    (:func:`synbench.metric_table.steps_kept_past`, :func:`convergence_steps`'s rule). A cell that does
    not keep it by its last checkpoint is *censored* at that checkpoint's step (a lower bound of its
    time, so a slow group looks, if anything, faster than it is). Returns the level's description
    (``None`` when no group has a positive mean final distance) and each group's values.
    """
    means = {name: describe(c["run_metrics"].get("performance") for c in m) for name, m in groups.items()}
    finals = {name: d["mean"] for name, d in means.items() if "mean" in d}
    if not finals or min(finals.values()) <= 0:
        return None, {}
    weakest = min(finals, key=finals.__getitem__)
    level = fraction * finals[weakest]
    values: dict[str, list[float | None]] = {}
    censored = 0
    for name, members in groups.items():
        values[name] = []
        for cell in members:
            steps, series = _performance_series(cell)
            if steps.size == 0:
                values[name].append(None)
                continue
            kept = steps_kept_past(steps, series, level)
            censored += kept is None
            values[name].append(float(steps[-1]) if kept is None else kept)
    described = {"performance": level, "fraction": fraction, "of_group": weakest, "censored": censored}
    return described, values


def _gait_value(cell: Mapping[str, Any], metric: str, fraction: float) -> float | None:
    """A cell's run-level ``metric``; ``convergence_steps`` recomputed from its checkpoints."""
    if metric == "convergence_steps":
        return convergence_steps(cell, fraction)
    return cell["run_metrics"].get(metric)


def _gait_group(cells: Sequence[Mapping[str, Any]], fraction: float) -> dict[str, Any]:
    out: dict[str, Any] = {
        "labels": list(dict.fromkeys(c["agent_label"] for c in cells)),
        "seeds": [c["seed"] for c in cells],
    }
    for metric in GAIT_METRICS:
        values = [_gait_value(c, metric, fraction) for c in cells]
        if any(v is not None for v in values):
            out[metric] = describe(values) | {"values": values}
    out["per_checkpoint"] = _per_checkpoint(cells, ("performance", "energy_index", "sa"))
    return out | flag_counts(cells)


def _gait_tests(
    groups: Mapping[str, Sequence[Mapping[str, Any]]], pairs: Sequence[tuple[str, str]], fraction: float
) -> dict[str, Any]:
    """Welch's t-test a vs b on every gait metric, for each pair of group names present."""
    return {
        f"{a}_vs_{b}": {
            m: welch(
                [_gait_value(c, m, fraction) for c in groups[a]],
                [_gait_value(c, m, fraction) for c in groups[b]],
            )
            for m in GAIT_METRICS
        }
        for a, b in pairs
        if groups.get(a) and groups.get(b)
    }


def _configuration(cell: Mapping[str, Any]) -> tuple[str, float, str]:
    params = cell["agent_params"]
    return (
        str(params.get("gait", "free")),
        float(params.get("target_speed", 0.0)),
        str(params.get("spring", "default")),
    )


def gait_claims(
    report: Mapping[str, Any],
    mode_speed: float = 3.0,
    speeds: Sequence[float] = (3.0, 5.0),
    spring_speed: float = 3.0,
    fraction: float = 0.9,
) -> dict[str, Any]:
    """The gait chapter's comparisons, from the cells' gait, target speed and spring parameters.

    - ``modes`` (Figs. 4.3, 4.4, 4.6): no specification (``free``) vs ``gallop`` vs ``trot`` at
      ``mode_speed`` with the default springs; every pair tested; besides each run's own convergence
      (``convergence_steps``), ``steps_to_level``: the steps to keep ``fraction`` of the weakest mode's
      mean final distance (``level``, :func:`level_steps`), which tells runs apart that are all still
      rising at the end of their budget; and, where the store's rollouts are at hand, ``footfalls``:
      :func:`footfall_correlations` of each cell's final checkpoint (the gait diagram as numbers);
    - ``speeds`` (Figs. 4.9, 4.10): gallop vs trot at each of ``speeds``;
    - ``springs`` (Figs. 4.11, 4.12): gallop at ``spring_speed`` with each spring preset present, ordered
      from the least to the most joint-spring effect; the least vs the most tested, and Spearman's ρ of
      each metric against the preset's rank (0, 1, …) over the cells;
    - ``configurations``: every (gait, target speed, spring) with its cells' values.

    ``convergence_steps`` is recomputed from each cell's checkpoints (:func:`convergence_steps`).
    """
    cells = [c for c in finished(report) if "gait" in c["agent_params"]]
    if not cells:
        sys.exit(
            "claims.py: the store has no finished cell with a 'gait' parameter (a FullCheetah gait suite)"
        )
    if len({c["agent_params"].get("body") for c in cells}) > 1:
        sys.exit("claims.py: the store mixes FullCheetah bodies; the gait claims compare one body")
    by_key: dict[tuple[str, float, str], list[Mapping[str, Any]]] = {}
    for cell in cells:
        by_key.setdefault(_configuration(cell), []).append(cell)
    out: dict[str, Any] = {
        "fraction": fraction,
        "configurations": {
            f"{gait}@{speed:g}/{spring}": {"gait": gait, "target_speed": speed, "spring": spring}
            | _gait_group(members, fraction)
            for (gait, speed, spring), members in by_key.items()
        },
    }
    modes = {g: by_key.get((g, float(mode_speed), "default"), []) for g in ("free", "gallop", "trot")}
    mode_pairs = [("gallop", "free"), ("trot", "free"), ("gallop", "trot")]
    out["modes"] = {
        "target_speed": float(mode_speed),
        "spring": "default",
        "groups": {g: _gait_group(m, fraction) for g, m in modes.items() if m},
        "tests": _gait_tests(modes, mode_pairs, fraction),
    }
    level, at_level = level_steps({g: m for g, m in modes.items() if m}, fraction)
    out["modes"]["level"] = level
    for name, values in at_level.items():
        out["modes"]["groups"][name]["steps_to_level"] = describe(values) | {"values": values}
    for name, members in modes.items():  # the footfalls of the final checkpoint (Fig. 4.6), from the store
        found = [_final_footfalls(c) for c in members]
        if members and any(f is not None for f in found):
            out["modes"]["groups"][name]["footfalls"] = {
                pair: describe(f[pair] if f else None for f in found)
                | {"values": [f[pair] if f else None for f in found]}
                for pair in FOOT_PAIRS
            }
    for a, b in mode_pairs:
        if f"{a}_vs_{b}" in out["modes"]["tests"]:
            out["modes"]["tests"][f"{a}_vs_{b}"]["steps_to_level"] = welch(at_level[a], at_level[b])
    out["speeds"] = {}
    for speed in speeds:
        pair = {g: by_key.get((g, float(speed), "default"), []) for g in ("gallop", "trot")}
        out["speeds"][f"{speed:g}"] = {
            "groups": {g: _gait_group(m, fraction) for g, m in pair.items() if m},
            "tests": _gait_tests(pair, [("gallop", "trot")], fraction),
        }
    presets = [p for p in SPRING_ORDER if by_key.get(("gallop", float(spring_speed), p))]
    springs = {p: by_key[("gallop", float(spring_speed), p)] for p in presets}
    out["springs"] = {
        "gait": "gallop",
        "target_speed": float(spring_speed),
        "order": presets,
        "groups": {p: _gait_group(m, fraction) for p, m in springs.items()},
        "tests": _gait_tests(springs, [(presets[0], presets[-1])], fraction) if len(presets) > 1 else {},
        "spearman": _spring_trends(springs, presets, fraction) if len(presets) > 1 else {},
    }
    return out


def _spring_trends(
    springs: Mapping[str, Sequence[Mapping[str, Any]]], presets: Sequence[str], fraction: float
) -> dict[str, Any]:
    """Spearman's ρ of each metric against the preset's rank (more spring effect = higher rank)."""
    out: dict[str, Any] = {}
    for metric in GAIT_METRICS:
        pairs = [
            (rank, _gait_value(c, metric, fraction))
            for rank, preset in enumerate(presets)
            for c in springs[preset]
        ]
        pairs = [(r, v) for r, v in pairs if v is not None and np.isfinite(v)]
        if len(pairs) < 3 or len({v for _, v in pairs}) < 2:
            out[metric] = None
            continue
        rho = spearman_trend([r for r, _ in pairs], [v for _, v in pairs])
        out[metric] = None if rho is None else {k: rho[k] for k in ("rho", "p", "n", "p_min")}
    return out


def _run_values(cells: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    return {
        "seeds": [c["seed"] for c in cells],
        **{m: describe(c["run_metrics"].get(m) for c in cells) for m in RUN_METRICS if _present(cells, m)},
    }


def _final(cells: Sequence[Mapping[str, Any]], metrics: Sequence[str]) -> dict[str, Any]:
    """Checkpoint metrics without a run-level value, at each cell's final checkpoint."""
    last = [c["checkpoints"][-1]["metrics"] for c in cells if c["checkpoints"]]
    return {m: describe(values.get(m) for values in last) for m in metrics}


def _present(cells: Sequence[Mapping[str, Any]], metric: str) -> bool:
    return any(c["run_metrics"].get(metric) is not None for c in cells)


def _per_checkpoint(cells: Sequence[Mapping[str, Any]], metrics: Sequence[str]) -> list[dict[str, Any]]:
    steps = sorted({cp["step"] for c in cells for cp in c["checkpoints"]})
    rows = []
    for step in steps:
        at = [cp for c in cells for cp in c["checkpoints"] if cp["step"] == step]
        rows.append(
            {
                "step": step,
                "flagged": sum(bool(cp["flagged"]) for cp in at),
                **{m: describe(cp["metrics"].get(m) for cp in at) for m in metrics},
            }
        )
    return rows


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.0 < value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be a number in (0, 1], e.g. 0.9; got {text!r}")
    return value


def parser() -> argparse.ArgumentParser:
    """The command line: one subcommand per kind of study."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="kind", required=True)
    sweep = sub.add_parser("sweep", help="SEA, FSA and performance along a swept parameter or hyperparameter")
    sweep.add_argument("store")
    sweep.add_argument("--param", required=True)
    controller = sub.add_parser("controller", help="a controller (no training) vs the trained algorithms")
    controller.add_argument("store")
    controller.add_argument("--controller", default="pd")
    algorithms = sub.add_parser("algorithms", help="two trained algorithms, agent by agent")
    algorithms.add_argument("store")
    algorithms.add_argument("--a", required=True)
    algorithms.add_argument("--b", required=True)
    gait = sub.add_parser("gait", help="gait modes, gallop vs trot per speed, spring presets (ch. 4)")
    gait.add_argument("store")
    gait.add_argument("--mode-speed", type=float, default=3.0, help="target speed of free/gallop/trot")
    gait.add_argument("--speeds", type=float, nargs="+", default=[3.0, 5.0], help="gallop vs trot speeds")
    gait.add_argument("--spring-speed", type=float, default=3.0, help="target speed of the spring presets")
    gait.add_argument("--fraction", type=_fraction, default=0.9, help="convergence: share of the final value")
    gait.add_argument(
        "--with",
        dest="with_stores",
        action="append",
        default=[],
        metavar="OTHER",
        help="another store of the same suite and profile whose cells join (a slice of the study)",
    )
    again = sub.add_parser("rejudge", help="a claims file's Spearman p made exact, its family adjusted")
    again.add_argument("files", nargs="+")
    again.add_argument("--write", action="store_true", help="rewrite the files (else print what changes)")
    synergy = sub.add_parser("synergies", help="two algorithms' synergy sets: counts, similarity, W1's signs")
    synergy.add_argument("store")
    synergy.add_argument("--a", required=True)
    synergy.add_argument("--b", required=True)
    protocols = sub.add_parser("protocols", help="the same trained models under two evaluation protocols")
    protocols.add_argument("store")
    protocols.add_argument("--against", required=True, help="the other store (e.g. synbench evaluate of it)")
    return parser


def claims_of(report: Mapping[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """The claims the parsed command line asks for, computed from ``report``, with its suite."""
    if args.kind == "sweep":
        claims = sweep_claims(report, args.param)
    elif args.kind == "controller":
        claims = controller_claims(report, args.controller)
    elif args.kind == "gait":
        report = merge_reports(
            with_store(report, args.store), [(s, with_store(load_report(s), s)) for s in args.with_stores]
        )
        claims = gait_claims(report, args.mode_speed, args.speeds, args.spring_speed, args.fraction)
        claims["stores"] = 1 + len(args.with_stores)
    elif args.kind == "protocols":
        return protocols_claims(report, load_report(args.against))
    elif args.kind == "synergies":
        claims = synergy_claims(report, args.store, args.a, args.b)
    else:
        claims = algorithms_claims(report, args.a, args.b)
    claims["variability"] = variability(report)
    claims["validity"] = validity(report)
    claims["store_suite"] = report["suite"]
    return claims


def validity(report: Mapping[str, Any]) -> dict[str, Any]:
    """Each synergy metric's validity at the store's protocol and shape, as every report shows it.

    ``{run metric: {"status", "tasks", "reasons", "protocols"}}`` (:mod:`synbench.analysis.report_validity`):
    a claim on a metric whose status is ``fail`` is not a synergy finding under the store's protocol.
    """
    found = {m["name"]: report_metric_validity(report, m["name"]) for m in report.get("metrics", [])}
    return {name: entry for name, entry in found.items() if entry is not None}


P_KEYS = ("p", "p_slope", "spearman_p", "p_exact")
"""The keys under which a claims file holds a p-value (each gets ``<key>_adjusted`` beside it)."""


def adjust_family(claims: dict[str, Any]) -> dict[str, Any]:
    """Holm-adjust every p-value of ``claims`` (keys :data:`P_KEYS`, at any depth) as one family, in place.

    Each p gets ``<key>_adjusted`` in its own table, and ``claims["multiplicity"]`` says the method, the
    family and its size. A ``None`` p is not counted.
    """
    found: list[tuple[dict[str, Any], str]] = []

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            for key in list(node):
                value = node[key]
                if key in P_KEYS and isinstance(value, int | float) and not isinstance(value, bool):
                    found.append((node, key))
                else:
                    walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk(claims)
    adjusted = exact.adjust(np.array([float(node[key]) for node, key in found]), "holm")
    for (node, key), value in zip(found, adjusted, strict=True):
        node[f"{key}_adjusted"] = float(value)
    claims["multiplicity"] = {
        "method": "holm",
        "family": "every p-value of this file (trends, regressions, group comparisons)",
        "size": len(found),
    }
    return claims


def exact_trend_p(rho: float, sizes: Sequence[int]) -> tuple[float, float]:
    """The exact two-sided p of Spearman's ρ for levels of these sizes, and the design's floor.

    The permutation null of ρ depends only on the ties: with the levels' sizes for x and untied y (ranks
    1..N, the case of a continuous metric), every arrangement of the levels against the ranks is equally
    likely. So a claims file written before the exact tests (which kept ρ at full precision, but only
    scipy's t-approximation of its p) gets its exact p from ρ and its design alone.
    """
    x = np.repeat(np.arange(len(sizes)), sizes)
    test = exact.spearman_trend(x, np.arange(x.size, dtype=float))
    rx = exact.midranks(x)
    cx, cy = rx - rx.mean(), np.arange(x.size) - (x.size - 1) / 2
    norm = float(np.sqrt((cx @ cx) * (cy @ cy)))
    levels = np.unique(cx)
    null = levels[exact.arrangements(x)] @ cy / norm
    hits = np.count_nonzero(np.abs(null) >= abs(rho) - 1e-9)
    assert test is not None
    return float(hits / null.size), test.p_min


def rejudge(claims: dict[str, Any]) -> list[dict[str, Any]]:
    """Make a claims file's Spearman p-values exact and adjust its family; what changed, per trend.

    Sweep files (``<metric>.spearman_rho`` with ``by_value`` group sizes) and gait files
    (``springs.spearman``, three seeds per preset as ``springs.groups`` says) are read; each scipy p is
    kept as ``spearman_p_approx`` (``p_approx``) beside the exact one. Then :func:`adjust_family`.
    """
    changed = []
    for metric, entry in list(claims.items()):
        if not (isinstance(entry, dict) and entry.get("spearman_rho") is not None):
            continue
        if "spearman_p_min" in entry:
            continue  # already exact
        sizes = [group["n"] for group in entry["by_value"].values()]
        p, floor = exact_trend_p(entry["spearman_rho"], sizes)
        changed.append(
            {
                "metric": metric,
                "rho": entry["spearman_rho"],
                "approx": entry["spearman_p"],
                "exact": p,
                "floor": floor,
            }
        )
        entry["spearman_p_approx"] = entry["spearman_p"]
        entry["spearman_p"], entry["spearman_p_min"] = p, floor
    springs = claims.get("springs") if isinstance(claims.get("springs"), dict) else None
    for metric, trend in ((springs or {}).get("spearman") or {}).items():
        if not trend or "p_min" in trend:
            continue
        sizes = [len(springs["groups"][g]["seeds"]) for g in springs["order"]]
        if sum(sizes) != trend["n"]:
            continue  # a metric undefined for some cells: its design is not the groups'
        p, floor = exact_trend_p(trend["rho"], sizes)
        changed.append(
            {
                "metric": f"springs.{metric}",
                "rho": trend["rho"],
                "approx": trend["p"],
                "exact": p,
                "floor": floor,
            }
        )
        trend["p_approx"], trend["p"], trend["p_min"] = trend["p"], p, floor
    adjust_family(claims)
    return changed


def dumps(claims: Mapping[str, Any]) -> str:
    """``claims.json``'s text."""
    return json.dumps(claims, indent=1) + "\n"


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the command line and print the claims as JSON."""
    args = parser().parse_args(argv)
    if args.kind == "rejudge":
        for name in args.files:
            with open(name, encoding="utf-8") as source:
                claims = json.load(source)
            for row in rejudge(claims):
                print(
                    f"{name}: {row['metric']}: rho = {row['rho']:.3f}, p {row['approx']:.2g} "
                    f"(t-approximation) -> {row['exact']:.2g} (exact; floor {row['floor']:.2g})"
                )
            if args.write:
                with open(name, "w", encoding="utf-8") as out:
                    out.write(dumps(claims))
        return
    sys.stdout.write(dumps(adjust_family(claims_of(load_report(args.store), args))))


if __name__ == "__main__":
    main()
