"""reports/claims.py: the statistics of the claims table, checked against scipy on a hand-made report."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def claims():
    spec = importlib.util.spec_from_file_location("claims", REPO / "reports" / "claims.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _cell(label, algorithm, seed, params, run_metrics, checkpoints, status="done"):
    return {
        "agent_label": label,
        "algorithm": algorithm,
        "seed": seed,
        "agent_params": params,
        "status": status,
        "run_metrics": run_metrics,
        "checkpoints": [
            {"step": step, "flagged": flagged, "metrics": metrics} for step, flagged, metrics in checkpoints
        ],
    }


def test_a_sweep_regresses_sea_on_the_parameter_as_scipy_does(claims):
    dof = [2, 2, 4, 4, 8, 8]
    sea = [0.5, 0.9, 3.0, 3.2, 3.9, 3.7]
    cells = [
        _cell(
            "arm",
            "sac",
            i % 2,
            {"dof": d},
            {"sea": s, "fsa": 1.0 + s, "performance": 0.1 * d},
            [(0, i == 0, {})],
        )
        for i, (d, s) in enumerate(zip(dof, sea, strict=True))
    ]
    cells.append(_cell("arm", "sac", 9, {"dof": 6}, {"sea": 100.0}, [], status="failed"))  # ignored
    out = claims.sweep_claims({"cells": cells}, "dof")
    fit = stats.linregress(dof, sea)
    assert out["n_cells"] == 6
    assert out["sea"]["slope"] == pytest.approx(fit.slope)
    assert out["sea"]["p_slope"] == pytest.approx(fit.pvalue)
    assert out["sea"]["spearman_rho"] == pytest.approx(stats.spearmanr(dof, sea).statistic)
    assert out["sea"]["by_value"]["4"] == {
        "n": 2,
        "mean": pytest.approx(3.1),
        "sd": pytest.approx(np.std([3.0, 3.2], ddof=1)),
    }
    welch = stats.ttest_ind([0.5, 0.9], [3.9, 3.7], equal_var=False)
    assert out["sea"]["lowest_vs_highest"]["p"] == pytest.approx(welch.pvalue)
    assert "window_error" not in out  # absent from every cell: not claimed
    assert (out["flagged_checkpoints"], out["checkpoints"]) == (1, 6)


def test_a_controller_is_compared_with_each_trained_algorithm_per_agent(claims):
    pd_error = [0.040, 0.041, 0.039]
    sac_error = [0.030, 0.045, 0.038]
    cells = [
        _cell("line", "pd", s, {}, {"performance": e, "energy": 10.0 + s}, [(0, False, {"performance": e})])
        for s, e in enumerate(pd_error)
    ]
    cells += [
        _cell(
            "line",
            "sac",
            s,
            {},
            {"performance": e, "energy": 5.0, "window_error": None},
            [(1000, True, {"performance": 0.2}), (2000, False, {"performance": e})],
        )
        for s, e in enumerate(sac_error)
    ]
    out = claims.controller_claims({"cells": cells}, "pd")
    line = out["agents"]["line"]
    assert line["pd"]["performance"]["mean"] == pytest.approx(np.mean(pd_error))
    welch = stats.ttest_ind(sac_error, pd_error, equal_var=False)
    assert line["sac_vs_pd"]["performance"]["p"] == pytest.approx(welch.pvalue)
    assert line["sac_vs_pd"]["window_error"] is None  # undefined for every seed: no test
    assert "window_error" not in line["sac"] and "energy" in line["sac"]  # only metrics some seed has
    first, last = line["sac"]["per_checkpoint"]
    assert (first["step"], first["flagged"], first["performance"]["mean"]) == (1000, 3, pytest.approx(0.2))
    assert last["performance"]["mean"] == pytest.approx(np.mean(sac_error))
    assert line["flagged_checkpoints"] == 3


def test_two_algorithms_are_compared_on_every_run_level_metric_they_have(claims):
    sac, td3 = [5.1, 5.4, 5.0], [4.2, 4.0, 4.6]
    cells = [_cell("HC", "sac", s, {}, {"fsa": v}, [(5000, False, {"sa": v})]) for s, v in enumerate(sac)]
    cells += [_cell("HC", "td3", s, {}, {"fsa": v}, [(5000, False, {"sa": v})]) for s, v in enumerate(td3)]
    cells += [_cell("FC", "sac", 0, {}, {"fsa": 1.0}, [])]  # no td3 cell for FC: not compared
    out = claims.algorithms_claims({"cells": cells}, "sac", "td3")
    assert list(out["agents"]) == ["HC"]
    comparison = out["agents"]["HC"]["sac_vs_td3"]
    assert comparison["fsa"]["p"] == pytest.approx(stats.ttest_ind(sac, td3, equal_var=False).pvalue)
    assert comparison["fsa"]["hedges_g"] > 0  # sac above td3
    assert comparison["sea"] is None
    json.dumps(out)  # the command prints it as JSON


def _studies():
    return sorted(p.parent for p in (REPO / "reports").glob("*/claims.json"))


def test_every_study_linked_from_the_claims_table_is_complete():
    """reports/README.md links each study; each holds its reports, suite, claims and README."""
    table = (REPO / "reports" / "README.md").read_text(encoding="utf-8")
    studies = _studies()
    assert studies, "no study under reports/"
    for study in studies:
        assert f"]({study.name}/)" in table, f"reports/README.md does not link {study.name}/"
        for name in ("README.md", "report.html", "report.md", "suite.toml", "claims.json"):
            assert (study / name).is_file(), f"reports/{study.name}/{name} is missing"


@pytest.mark.parametrize("study", _studies(), ids=lambda p: p.name)
def test_a_studys_suite_file_still_validates_and_its_command_names_it(study):
    from synbench.suite import load_suite

    readme = (study / "README.md").read_text(encoding="utf-8")
    profile = "quick"
    assert f"--profile {profile}" in readme
    suite = load_suite(study / "suite.toml", profile)
    assert suite.suite.name == json.loads((study / "claims.json").read_text())["store_suite"]["suite"]["name"]
