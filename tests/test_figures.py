"""The report figures (synbench_reports.figures): each returns a Figure where it applies and None otherwise.

The report here is built by hand (the JSON report's shape, docs/results.md) with rollout files written by
RolloutBatch.save, so no training runs; tests/test_html_report.py covers a real store.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from synbench_reports import figures as F

from synbench import RolloutBatch

pytestmark = pytest.mark.xdist_group("figures")  # one worker builds the module's fixtures once

R, T, J = 2, 40, 2


def _batch(rng: np.random.Generator, *, contacts: bool, tip: bool) -> RolloutBatch:
    arrays = {
        k: rng.normal(size=(R, T, J)) for k in ("action", "ctrl", "actuator_force", "actuator_velocity")
    }
    extra = {}
    if contacts:
        extra["contacts"] = (rng.random((R, T, 4)) > 0.5).astype(float)
    if tip:
        extra["tracked_point"] = rng.normal(size=(R, T, 3))
        extra["target"] = rng.normal(size=(R, T, 3))
    return RolloutBatch(
        **arrays,
        work=np.abs(rng.normal(size=(R, T))),
        qpos=rng.normal(size=(R, T + 1, J)),
        forward_velocity=rng.normal(size=(R, T)),
        reward=rng.normal(size=(R, T)),
        dt=0.05,
        task_error=rng.normal(size=(R, T, 3)),
        **extra,
    )


def _cell(label, algorithm, seed, steps, sweep=None, rng=None, root=None, **batch):
    cid = f"{label}-{algorithm}-s{seed}"
    checkpoints = []
    for i, step in enumerate(steps):
        rollout = f"cells/{cid}/rollouts/{step}.npz"
        if root is not None:
            _batch(rng, **batch).save(root / rollout)
        checkpoints.append(
            {
                "step": step,
                "window": [0, T],
                "flagged": False,
                "rollout_file": rollout,
                "metrics": {
                    "sa": 1.0 + 0.1 * i + 0.01 * seed,
                    "performance": 10.0 * i + seed,
                    "performance_energy": 0.5 + i,
                    "energy": 3.0 - i,
                    "joint_correlation": 0.4,
                },
                "curves": {
                    "spatiotemporal_r2": [0.5 + 0.1 * i, 0.9, 1.0],
                    "spatial_loadings": [0.8, -0.6],
                },
            }
        )
    value = 1.5 if algorithm == "a" else 0.5
    return {
        "id": cid,
        "agent": "walker",
        "agent_label": label,
        "agent_params": {} if sweep is None else {sweep[0]: sweep[1]},
        "algorithm": algorithm,
        "seed": seed,
        "status": "done",
        "actuators": ["hip", "knee"],
        "joint_pairs": {"joint_correlation": [0, 1]},
        "sweep": sweep,
        "checkpoints": checkpoints,
        "run_metrics": {"performance": 10.0 * len(steps) + seed, "sea": value + 0.1 * seed, "fsa": 1.2},
    }


def _summary(mean):
    return {"mean": mean, "sd": 0.1, "n": 2, "values": [mean, mean]}


def _table(label):
    return {
        "agent": label,
        "performance_kind": "distance",
        "columns": ["performance", "fsa", "sea"],
        "extra_columns": [],
        "directions": {"performance": "higher", "fsa": "higher", "sea": "lower"},
        "labels": {"performance": "distance", "fsa": "FSA", "sea": "SEA"},
        "rows": [
            {
                "algorithm": a,
                "n": 2,
                "seeds": [0, 1],
                "pending": 0,
                "metrics": {
                    "performance": _summary(3.0),
                    "fsa": _summary(1.2),
                    "sea": _summary(None if a == "b" else 0.4),
                },
            }
            for a in ("a", "b")
        ],
        "comparisons": [{"metric": "performance", "a": "a", "b": "b", "p_value": 0.01, "p_holm": 0.03}],
    }


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path]:
    root = tmp_path_factory.mktemp("figures")
    rng = np.random.default_rng(0)
    cells = []
    for value in (1, 2):
        label = f"W[size={value}]"
        for algorithm in ("a", "b"):
            for seed in (0, 1):
                cells.append(
                    _cell(
                        label,
                        algorithm,
                        seed,
                        [100, 200, 300],
                        ("size", value),
                        rng,
                        root,
                        contacts=True,
                        tip=algorithm == "a",
                    )
                )
    metrics = [
        {"name": n, "label": n.upper(), "unit": u}
        for n, u in (("performance", "m"), ("fsa", ""), ("sea", ""))
    ]
    checkpoint_metrics = [
        {"name": n, "label": n, "unit": u}
        for n, u in (("sa", ""), ("performance", "m"), ("performance_energy", "m/J"), ("energy", "J"))
    ]
    report = {
        "suite": {"suite": {"name": "s"}},
        "test": "welch",
        "units": {"performance": "m", "fsa": "", "sea": ""},
        "metrics": metrics,
        "checkpoint_metrics": checkpoint_metrics,
        "tables": [_table("W[size=1]"), _table("W[size=2]")],
        "cells": cells,
    }
    return report, root


def _only(report: dict, keep) -> dict:
    return {**report, "cells": [c for c in report["cells"] if keep(c)]}


def test_every_figure_applies_to_a_run_that_has_its_data(store) -> None:
    report, root = store
    label = "W[size=1]"
    for fig in (
        F.synergy_development(report, label),
        F.training_curves(report, label),
        F.run_bars(report, label),
        F.spatial_loadings(report, label),
        F.gait_diagram(report, label, root),
        F.phase_portrait(report, label, root),
        F.fingertip_path(report, label, root),
        F.sweep_sea(report, ("W", "size")),
        F.performance_sea(report, "distance"),
    ):
        assert isinstance(fig, Figure)
        for ax in fig.axes:  # every axis is labelled (colourbars included)
            assert ax.get_xlabel() or ax.get_ylabel(), ax
    keys = [item.key for item in F.report_figures(report, root)]
    assert "W_size_1__gait" in keys and "sweep__W__size" in keys and "performance_sea__distance" in keys
    assert len(keys) == len(set(keys))


def test_figures_that_do_not_apply_are_none(store, tmp_path: Path) -> None:
    report, _root = store
    label = "W[size=1]"
    # no store root, or rollouts without contacts / joint pairs: the rollout figures are left out
    for fig in (F.gait_diagram, F.phase_portrait, F.fingertip_path):
        assert fig(report, label, None) is None
    plain = _cell(label, "a", 0, [100], None, np.random.default_rng(1), tmp_path, contacts=False, tip=False)
    plain["joint_pairs"] = {}
    one = {**report, "cells": [plain]}
    assert F.gait_diagram(one, label, tmp_path) is None
    assert F.phase_portrait(one, label, tmp_path) is None
    # only task_error: the fingertip figure falls back to the error components over time
    assert isinstance(F.fingertip_path(one, label, tmp_path), Figure)
    # one checkpoint only: nothing "over training"
    assert F.training_curves(one, label) is None
    # no sweep, or one swept value: no sweep figure
    assert F.sweep_sea(_only(report, lambda c: c["sweep"][1] == 1), ("W", "size")) is None
    assert F.sweep_groups({**report, "cells": [plain]}) == {}
    # fewer than two points with SEA: no scatter
    assert F.performance_sea(_only(report, lambda c: c["id"] == "W[size=1]-a-s0"), "distance") is None
    # unknown label / no curves
    assert F.synergy_development(report, "nope") is None
    assert F.run_bars(report, "nope") is None
    # one algorithm: no one-bar charts (the leaderboard table holds its values)
    single = {**report, "tables": [{**_table(label), "rows": _table(label)["rows"][:1]}]}
    assert F.run_bars(single, label) is None
    assert f"{F.slugify(label)}__run_metrics" not in [i.key for i in F.report_figures(single)]
    assert F.spatial_loadings(_only(report, lambda c: False), label) is None
    # a rollout path that leaves the store is never read
    escaping = {**plain, "checkpoints": [{**plain["checkpoints"][0], "rollout_file": "../../etc/passwd"}]}
    assert F.load_rollout(tmp_path, escaping) is None


def test_regions_respect_the_performance_direction() -> None:
    perf, sea = [1.0, 1.0, 3.0, 3.0], [0.1, 0.9, 0.1, 0.9]
    assert F.classify_regions(perf, sea, "higher") == ["unfit", "underperformed", "optimal", "redundant"]
    # an RMS error: lower is better, so the small errors are the high performers
    assert F.classify_regions(perf, sea, "lower") == ["optimal", "redundant", "unfit", "underperformed"]


def test_slugify_keeps_only_safe_characters() -> None:
    assert F.slugify("../Arm<b>[dof=2] ü") == "Arm_b_dof_2"
    assert F.slugify("...") == "figure"


def test_the_stance_diagram_shows_the_last_seconds_of_the_rollout(store, monkeypatch) -> None:
    report, root = store
    label = "W[size=1]"
    image = F.gait_diagram(report, label, root).axes[0].images[0]
    assert image.get_extent() == [0.0, T * 0.05, 3.5, -0.5]  # 2 s: shorter than the span, all of it
    whole = np.asarray(image.get_array())
    monkeypatch.setattr(F, "GAIT_DIAGRAM_SECONDS", 0.5)  # 10 steps of 0.05 s
    image = F.gait_diagram(report, label, root).axes[0].images[0]
    assert image.get_extent() == pytest.approx([T * 0.05 - 0.5, T * 0.05, 3.5, -0.5])
    assert np.array_equal(np.asarray(image.get_array()), whole[:, -10:])  # the end, not the start


@pytest.mark.filterwarnings("error::UserWarning")  # e.g. "constrained_layout not applied": axes collapsed
def test_long_labels_wrap_inside_the_figure(store) -> None:
    """A title names the user's agent label; a long one breaks inside the figure instead of leaving it."""
    report, root = store
    # synbench's own labels have no spaces: fullcheetah(body=heavy,gait=trot,target_speed=5.0,…)
    long_label = "W(" + ",".join(f"parameter_{i}={i}.0" for i in range(8)) + ")"
    cells = [
        {**c, "agent": long_label, "agent_label": long_label}
        for c in report["cells"]
        if c["agent_label"] == "W[size=1]" or c["sweep"][1] == 2
    ]
    relabelled = {**report, "cells": cells, "tables": [_table(long_label)]}
    figures = [item.figure for item in F.report_figures(relabelled, root)]
    assert len(figures) >= 8  # the per-table figures, the sweep and the scatter
    for fig in figures:
        renderer = fig.canvas.get_renderer()
        fig.draw(renderer)
        titles = [ax.title for ax in fig.axes] + ([fig._suptitle] if fig._suptitle else [])
        for title in titles:
            if title.get_text():
                box = title.get_window_extent(renderer)
                assert fig.bbox.x0 - 1 <= box.x0 and box.x1 <= fig.bbox.x1 + 1, title.get_text()


def test_fitted_breaks_after_spaces_and_commas_and_cuts_longer_runs() -> None:
    fig = Figure(figsize=(2.0, 2.0))  # 2 in at 10 pt: 24 characters a line
    assert F._fitted(fig, "short title", 10) == "short title"
    text = "fullcheetah(body=heavy,gait=trot,target_speed=5.0): over training"
    lines = F._fitted(fig, text, 10).split("\n")
    assert all(len(line) <= 24 for line in lines) and "".join(lines).replace(" ", "") == text.replace(" ", "")
    assert lines[0] == "fullcheetah(body=heavy,"
    assert F._fitted(fig, "x" * 50, 10).split("\n") == ["x" * 24, "x" * 24, "xx"]


def test_a_sweep_entry_with_fixed_parameters_is_named_like_its_section(store) -> None:
    report, _root = store
    cells = [
        {
            **c,
            "agent_label": f"walker(mass=2,size={c['sweep'][1]})",
            "agent_params": {**c["agent_params"], "mass": 2},
        }
        for c in report["cells"]
    ]
    assert list(F.sweep_groups({**report, "cells": cells})) == [("walker (mass=2)", "size")]


def test_dollar_signs_in_labels_are_drawn_literally_not_as_mathtext(store) -> None:
    """A label's ``$…$`` would be mathtext; ``$^$`` is not valid mathtext and would stop the report."""
    import io

    report, root = store
    label = "W[$^$ size=1]"  # sweep name "W[$^$ size" is cut at "[size=…]" only when it ends with it
    cells = [
        {**c, "agent": "w$^$", "agent_label": label if c["agent_label"] == "W[size=1]" else c["agent_label"]}
        for c in report["cells"]
    ]
    for c in cells:
        c["actuators"] = ["hip $x$", "knee $^$"]
    dollars = {**report, "cells": cells, "tables": [_table(label), _table("W[size=2]")]}
    items = list(F.report_figures(dollars, root))
    assert len(items) >= 9
    for item in items:
        item.figure.savefig(io.BytesIO(), format="png")  # a mathtext parse error raises here
    development = next(i for i in items if i.key.endswith("__development")).figure
    shown = development.axes[0].title
    assert shown.get_text() == r"W[\$^\$ size=1] — a" and not shown._preprocess_math(shown.get_text())[1]
