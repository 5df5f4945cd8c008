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


def test_a_sweep_of_an_algorithm_hyperparameter_is_regressed_on_its_swept_value(claims):
    alpha = [0.01, 0.01, 0.1, 0.1, 1.0, 1.0]
    sea = [2.0, 2.2, 1.5, 1.1, 0.4, 0.6]
    cells = [
        {**_cell("arm", "sac", i % 2, {"dof": 7}, {"sea": s}, [(0, False, {})]), "sweep": ["sac.ent_coef", a]}
        for i, (a, s) in enumerate(zip(alpha, sea, strict=True))
    ]
    cells.append(_cell("arm", "pd", 0, {"dof": 7}, {"sea": 9.0}, [(0, False, {})]))  # not in the sweep
    out = claims.sweep_claims({"cells": cells}, "sac.ent_coef")
    assert out["n_cells"] == 6
    assert out["sea"]["slope"] == pytest.approx(stats.linregress(alpha, sea).slope)
    assert set(out["sea"]["by_value"]) == {"0.01", "0.1", "1"}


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


def test_the_ucm_index_is_claimed_over_the_cells_that_have_a_null_space(claims):
    """dof 2 has no null space (ΔV undefined): ΔV is regressed on dof over the redundant cells only."""
    dof = [2, 2, 4, 4, 8, 8]
    ucm = [None, None, 0.4, 0.6, 1.1, 0.9]
    degenerate = "degenerate: rollouts identical (spread 1e-07 < 0.001), so R²₁ = 1 and SA is maximal"
    cells = [
        {
            **_cell("arm", "sac", i % 2, {"dof": d}, {"sea": 1.0 + d, "ucm": u}, [(0, True, {})]),
            "checkpoints": [
                {
                    "step": 0,
                    "flagged": True,
                    "flag_reason": degenerate if d == 2 else "signal std",
                    "metrics": {},
                }
            ],
        }
        for i, (d, u) in enumerate(zip(dof, ucm, strict=True))
    ]
    out = claims.sweep_claims({"cells": cells}, "dof")
    fit = stats.linregress([4, 4, 8, 8], [0.4, 0.6, 1.1, 0.9])
    assert out["ucm"]["slope"] == pytest.approx(fit.slope) and out["ucm"]["p_slope"] == pytest.approx(
        fit.pvalue
    )
    assert (out["ucm"]["undefined"], out["ucm"]["values_of"]) == (2, ["4", "8"])
    welch = stats.ttest_ind([0.4, 0.6], [1.1, 0.9], equal_var=False)
    assert out["ucm"]["lowest_vs_highest"]["p"] == pytest.approx(welch.pvalue)  # dof 4 vs 8
    assert "undefined" not in out["sea"]
    assert (out["flagged_checkpoints"], out["degenerate_checkpoints"], out["checkpoints"]) == (6, 2, 6)
    assert claims.variability({"suite": {"evaluation": {}}}) == {"kind": "none"}
    noisy = {"suite": {"evaluation": {"variability": {"kind": "motor_noise", "std": 0.05}}}}
    assert claims.variability(noisy) == {"kind": "motor_noise", "std": 0.05}


def test_two_protocols_of_the_same_models_are_paired_by_the_trained_cell(claims):
    """A store vs `synbench evaluate` of it: seeds paired by the source cell, whatever the order."""
    degenerate = "degenerate: rollouts identical (spread 1e-07 < 0.001), so R²₁ = 1 and SA is maximal"
    noisy_sea, plain_sea = [3.1, 3.5, 2.9], [0.4, 1.6, 0.2]
    trained = [
        {**_cell("arm", "sac", s, {}, {"sea": v, "ucm": 0.5 + s}, [(0, False, {})]), "id": f"c{s}"}
        for s, v in enumerate(noisy_sea)
    ]
    evaluated = [
        {
            **_cell("arm", "sac", s, {}, {"sea": v, "ucm": None}, [(0, True, {})]),
            "id": f"e{s}",
            "evaluated": {"source": {"cell": f"c{s}"}},
        }
        for s, v in reversed(list(enumerate(plain_sea)))
    ]
    for cell in evaluated:
        cell["checkpoints"][0]["flag_reason"] = degenerate
    noise = {"evaluation": {"variability": {"kind": "motor_noise", "std": 0.02}}}
    out = claims.protocols_claims({"cells": trained, "suite": noise}, {"cells": evaluated, "suite": {}})
    entry = out["agents"]["arm / sac"]
    assert out["paired_cells"] == 3 and out["protocols"][1] == {"kind": "none"}
    paired = stats.ttest_rel(noisy_sea, plain_sea)
    assert entry["paired"]["sea"]["p"] == pytest.approx(paired.pvalue)
    difference = np.mean(np.subtract(noisy_sea, plain_sea))
    assert entry["paired"]["sea"]["mean_difference"] == pytest.approx(difference)
    assert "ucm" not in entry["paired"]  # undefined on one side: not tested
    assert (entry["store"]["degenerate_checkpoints"], entry["against"]["degenerate_checkpoints"]) == (0, 3)


def test_a_controller_and_a_trained_policy_are_compared_on_the_ucm_index(claims):
    pd_ucm, sac_ucm = [0.2, 0.25, 0.22], [0.9, 1.1, 1.0]
    cells = [_cell("7dof", "pd", s, {}, {"ucm": v}, []) for s, v in enumerate(pd_ucm)]
    cells += [_cell("7dof", "sac", s, {}, {"ucm": v}, []) for s, v in enumerate(sac_ucm)]
    out = claims.controller_claims({"cells": cells}, "pd")["agents"]["7dof"]
    assert out["sac_vs_pd"]["ucm"]["p"] == pytest.approx(
        stats.ttest_ind(sac_ucm, pd_ucm, equal_var=False).pvalue
    )
    assert out["sac"]["ucm"]["mean"] == pytest.approx(1.0) and out["sac_vs_pd"]["fsa"] is None


def _gait_cell(gait, speed, spring, seed, distances, energy_index, phase):
    """A FullCheetah cell whose performance over checkpoints 10k..40k is ``distances``."""
    params = {"body": "heavy", "gait": gait, "target_speed": speed, "spring": spring}
    checkpoints = [
        (10_000 * (i + 1), False, {"performance": d, "energy_index": energy_index, "sa": 1.0})
        for i, d in enumerate(distances)
    ]
    run = {
        "performance": distances[-1],
        "energy_index": energy_index,
        "performance_energy": distances[-1] / energy_index,
        "gait_phase": phase,
    }
    return _cell(f"{gait}-{speed:g}-{spring}", "sac", seed, params, run, checkpoints)


# gait × speed × spring → per seed (distances over 4 checkpoints, energy index, gait phase)
GAIT = {
    ("free", 3.0, "default"): [
        ([0, 20, 60, 100], 30.0, 0.2),
        ([0, 10, 50, 90], 32.0, 0.4),
        ([0, 30, 70, 100], 31.0, 0.1),
    ],
    ("gallop", 3.0, "default"): [
        ([0, 95, 98, 100], 20.0, 1.0),
        ([0, 80, 92, 96], 21.0, 1.0),
        ([0, 90, 99, 99], 19.0, 1.0),
    ],
    ("trot", 3.0, "default"): [
        ([0, 85, 101, 104], 40.0, -1.0),
        ([0, 92, 95, 103], 41.0, -1.0),
        ([0, 70, 99, 105], 39.0, -1.0),
    ],
    ("gallop", 5.0, "default"): [([0, 50, 150, 160], 50.0, 1.0), ([0, 60, 140, 150], 52.0, 1.0)],
    ("trot", 5.0, "default"): [([0, 40, 120, 140], 60.0, -1.0), ([0, 50, 110, 130], 61.0, -1.0)],
    ("gallop", 3.0, "max"): [([0, 90, 100, 110], 15.0, 1.0), ([0, 95, 105, 112], 16.0, 1.0)],
    ("gallop", 3.0, "min"): [([0, 70, 80, 90], 25.0, 1.0), ([0, 60, 85, 88], 26.0, 1.0)],
}


@pytest.fixture(scope="module")
def gait_report():
    cells = [
        _gait_cell(gait, speed, spring, seed, *values)
        for (gait, speed, spring), seeds in GAIT.items()
        for seed, values in enumerate(seeds)
    ]
    cells.append(_cell("HC", "sac", 0, {}, {"performance": 1.0}, []))  # no gait parameter: left out
    return {"cells": cells}


def _column(key, index):
    return [values[index] for values in GAIT[key]]


def test_gait_modes_compare_no_specification_gallop_and_trot_at_one_speed(claims, gait_report):
    out = claims.gait_claims(gait_report)
    modes = out["modes"]
    assert (modes["target_speed"], modes["spring"], list(modes["groups"])) == (
        3.0,
        "default",
        ["free", "gallop", "trot"],
    )
    free, gallop, trot = (("free", 3.0, "default"), ("gallop", 3.0, "default"), ("trot", 3.0, "default"))
    energy = {k: _column(k, 1) for k in (free, gallop, trot)}
    assert modes["groups"]["trot"]["energy_index"]["mean"] == pytest.approx(40.0)
    welch = stats.ttest_ind(energy[gallop], energy[trot], equal_var=False)
    assert modes["tests"]["gallop_vs_trot"]["energy_index"]["p"] == pytest.approx(welch.pvalue)
    ratio = [d[-1] / e for d, e, _ in GAIT[gallop]], [d[-1] / e for d, e, _ in GAIT[free]]
    welch = stats.ttest_ind(*ratio, equal_var=False)
    assert modes["tests"]["gallop_vs_free"]["performance_energy"]["p"] == pytest.approx(welch.pvalue)
    # the gait phase index: ±1 imposed, the free gait in between
    assert modes["groups"]["gallop"]["gait_phase"]["mean"] == 1.0
    assert modes["groups"]["free"]["gait_phase"]["mean"] == pytest.approx(np.mean([0.2, 0.4, 0.1]))
    assert set(modes["tests"]) == {"gallop_vs_free", "trot_vs_free", "gallop_vs_trot"}
    assert out["configurations"]["free@3/default"]["per_checkpoint"][1]["performance"][
        "mean"
    ] == pytest.approx(20.0)
    json.dumps(out)


def test_gait_convergence_is_recomputed_from_the_checkpoints_by_synbenchs_rule(claims, gait_report):
    modes = claims.gait_claims(gait_report)["modes"]
    # free seed 0: 0, 20, 60, 100 at 10k..40k; 90 % of 100 = 90, crossed between 60 @ 30k and 100 @ 40k
    # gallop seed 0: 0, 95, 98, 100: 90 crossed between 0 @ 10k and 95 @ 20k
    free = modes["groups"]["free"]["convergence_steps"]["values"]
    gallop = modes["groups"]["gallop"]["convergence_steps"]["values"]
    assert free[0] == pytest.approx(30_000 + 10_000 * 30 / 40)
    assert gallop[0] == pytest.approx(10_000 + 10_000 * 90 / 95)
    assert gallop[1] == pytest.approx(20_000 + 10_000 * (0.9 * 96 - 80) / 12)  # 80 @ 20k, 92 @ 30k
    welch = stats.ttest_ind(gallop, free, equal_var=False)
    assert modes["tests"]["gallop_vs_free"]["convergence_steps"]["p"] == pytest.approx(welch.pvalue)
    assert modes["tests"]["gallop_vs_free"]["convergence_steps"]["hedges_g"] < 0  # gallop earlier
    one = claims.gait_claims(gait_report, fraction=0.5)["modes"]["groups"]["free"]["convergence_steps"]
    assert one["values"][0] == pytest.approx(20_000 + 10_000 * 30 / 40)  # 50 between 20 and 60


def test_the_modes_are_compared_by_the_steps_to_the_weakest_modes_level(claims, gait_report):
    modes = claims.gait_claims(gait_report)["modes"]
    finals = {
        g: np.mean([d[-1] for d, _, _ in GAIT[(g, 3.0, "default")]]) for g in ("free", "gallop", "trot")
    }
    level = 0.9 * finals["free"]  # free is the weakest mode: 100, 90, 100 m
    assert modes["level"] == {
        "performance": pytest.approx(level),
        "fraction": 0.9,
        "of_group": "free",
        "censored": 0,
    }
    free = modes["groups"]["free"]["steps_to_level"]["values"]
    gallop = modes["groups"]["gallop"]["steps_to_level"]["values"]
    assert free[0] == pytest.approx(30_000 + 10_000 * (level - 60) / 40)  # 60 @ 30k, 100 @ 40k
    assert gallop[0] == pytest.approx(10_000 + 10_000 * level / 95)  # 0 @ 10k, 95 @ 20k
    welch = stats.ttest_ind(gallop, free, equal_var=False)
    assert modes["tests"]["gallop_vs_free"]["steps_to_level"]["p"] == pytest.approx(welch.pvalue)
    # at the whole final distance the free seed that ends at 90 m never keeps it: censored at 40k
    whole = claims.gait_claims(gait_report, fraction=1.0)["modes"]
    assert whole["level"]["censored"] == 2  # free s1 (90 m) and gallop s1 (96 m) end below 96.7 m
    assert whole["groups"]["free"]["steps_to_level"]["values"][1] == 40_000.0


def _contacts(pattern, rollouts=2, repeats=25):
    """(R, T, 4) contacts: ``pattern`` (steps × 4 feet: bfootL, ffootL, bfootR, ffootR) repeated."""
    one = np.tile(np.asarray(pattern, dtype=float), (repeats, 1))
    return np.stack([one] * rollouts)


GALLOP_FEET = [[1, 0, 1, 0], [1, 1, 1, 1], [0, 1, 0, 1], [0, 0, 0, 0]]  # each right foot with its left
TROT_FEET = [[1, 0, 0, 1], [1, 0, 0, 1], [0, 1, 1, 0], [0, 1, 1, 0]]  # diagonal pairs in turn


def test_footfalls_tell_a_gallop_from_a_trot_by_the_feet_that_land_together(claims):
    gallop = claims.footfall_correlations(_contacts(GALLOP_FEET))
    trot = claims.footfall_correlations(_contacts(TROT_FEET))
    assert gallop["back_left_right"] == pytest.approx(1.0) and gallop["front_left_right"] == pytest.approx(
        1.0
    )
    assert trot["back_left_right"] == pytest.approx(-1.0) and trot["diagonals"] == pytest.approx(1.0)
    assert gallop["diagonals"] == pytest.approx(0.0)  # back and front a quarter cycle apart
    standing = _contacts([[1, 1, 1, 1]])
    assert claims.footfall_correlations(standing) == dict.fromkeys(claims.FOOT_PAIRS)  # r undefined


def test_the_modes_footfalls_are_read_from_the_stores_final_rollouts(claims, gait_report, tmp_path):
    from synbench import RolloutBatch

    R, T = 2, 100
    rng = np.random.default_rng(0)
    cells = []
    for cell in gait_report["cells"]:
        if (
            cell["agent_params"].get("target_speed") == 3.0
            and cell["agent_params"].get("spring") == "default"
        ):
            gait = cell["agent_params"]["gait"]
            feet = {"gallop": GALLOP_FEET, "trot": TROT_FEET}.get(gait)
            contacts = _contacts(feet) if feet else (rng.random((R, T, 4)) > 0.5).astype(float)
            name = f"{gait}-{cell['seed']}.npz"
            arrays = {
                k: np.zeros((R, T, 4)) for k in ("action", "ctrl", "actuator_force", "actuator_velocity")
            }
            batch = RolloutBatch(
                **arrays,
                work=np.zeros((R, T)),
                qpos=np.zeros((R, T + 1, 4)),
                forward_velocity=np.zeros((R, T)),
                reward=np.zeros((R, T)),
                dt=0.05,
                contacts=contacts,
            )
            batch.save(tmp_path / name)
            checkpoints = [*cell["checkpoints"][:-1], {**cell["checkpoints"][-1], "rollout_file": name}]
            cell = {**cell, "checkpoints": checkpoints}
        cells.append(cell)
    report = claims.with_store({"cells": cells}, str(tmp_path))
    groups = claims.gait_claims(report)["modes"]["groups"]
    assert groups["gallop"]["footfalls"]["back_left_right"]["mean"] == pytest.approx(1.0)
    assert groups["trot"]["footfalls"]["diagonals"]["values"] == [pytest.approx(1.0)] * 3
    assert abs(groups["free"]["footfalls"]["back_left_right"]["mean"]) < 0.3  # random feet: near 0
    assert "footfalls" not in claims.gait_claims(gait_report)["modes"]["groups"]["gallop"]  # no store


def test_gallop_and_trot_are_compared_at_each_speed(claims, gait_report):
    speeds = claims.gait_claims(gait_report)["speeds"]
    assert list(speeds) == ["3", "5"]
    five = speeds["5"]
    distance = (
        [d[-1] for d, _, _ in GAIT[("gallop", 5.0, "default")]],
        [d[-1] for d, _, _ in GAIT[("trot", 5.0, "default")]],
    )
    assert five["groups"]["gallop"]["performance"]["mean"] == pytest.approx(155.0)
    assert five["tests"]["gallop_vs_trot"]["performance"]["p"] == pytest.approx(
        stats.ttest_ind(*distance, equal_var=False).pvalue
    )
    assert claims.gait_claims(gait_report, speeds=[4.0])["speeds"] == {"4": {"groups": {}, "tests": {}}}


def test_every_p_of_a_claims_file_is_adjusted_as_one_family(claims):
    out = claims.adjust_family(
        {
            "sea": {"p_slope": 0.01, "spearman_p": 0.02, "lowest_vs_highest": {"p": 0.04, "p_exact": 0.1}},
            "performance": {"spearman_p": None, "p_slope": 0.5},
        }
    )
    assert out["multiplicity"] == {
        "method": "holm",
        "family": "every p-value of this file (trends, regressions, group comparisons)",
        "size": 5,
    }
    assert out["sea"]["p_slope_adjusted"] == pytest.approx(0.05)
    assert out["sea"]["spearman_p_adjusted"] == pytest.approx(0.08)
    assert out["sea"]["lowest_vs_highest"]["p_adjusted"] == pytest.approx(0.12)
    assert out["sea"]["lowest_vs_highest"]["p_exact_adjusted"] == pytest.approx(0.2)
    assert out["performance"]["p_slope_adjusted"] == pytest.approx(0.5)
    assert "spearman_p_adjusted" not in out["performance"]


def test_spring_presets_are_ordered_by_spring_effect_and_ranked(claims, gait_report):
    springs = claims.gait_claims(gait_report)["springs"]
    assert springs["order"] == ["min", "default", "max"]  # least to most joint-spring effect
    ranks, distances = [], []
    for rank, preset in enumerate(springs["order"]):
        for d, _, _ in GAIT[("gallop", 3.0, preset)]:
            ranks.append(rank)
            distances.append(d[-1])
    rho = stats.spearmanr(ranks, distances)
    # 3 presets with 2, 3, 2 seeds: 7! / (2!·3!·2!) = 210 arrangements; this one is the most extreme
    assert springs["spearman"]["performance"] == {
        "rho": pytest.approx(rho.statistic),
        "p": pytest.approx(2 / 210),
        "n": 7,
        "p_min": pytest.approx(2 / 210),
    }
    assert rho.pvalue < 2 / 210 / 5  # the t-approximation's p, below what the design can give
    assert springs["spearman"]["gait_phase"] is None  # constant: no rank correlation
    welch = stats.ttest_ind([25.0, 26.0], [15.0, 16.0], equal_var=False)
    assert springs["tests"]["min_vs_max"]["energy_index"]["p"] == pytest.approx(welch.pvalue)


def _slice(suite, keys):
    """The cells of GAIT's ``keys`` as one store's report of ``suite``, with cell ids."""
    cells = [
        _gait_cell(gait, speed, spring, seed, *GAIT[(gait, speed, spring)][seed])
        | {"id": f"{gait}-{speed:g}-{spring}-s{seed}"}
        for gait, speed, spring in keys
        for seed in range(len(GAIT[(gait, speed, spring)]))
    ]
    return {"suite": suite, "cells": cells}


GAIT_SUITE = {"suite": {"name": "gait"}, "profile": "quick", "training": {"steps": 50_000}, "cells": []}


def test_slices_of_one_study_joined_with_with_give_the_claims_of_one_store(claims, gait_report):
    modes = [k for k in GAIT if k[1] == 3.0 and k[2] == "default"]
    rest = [k for k in GAIT if k not in modes]
    first = _slice(GAIT_SUITE | {"agents": ["the modes"], "cells": ["a"]}, modes)
    second = _slice(GAIT_SUITE | {"agents": ["the rest"], "cells": ["b"]}, rest)
    joined = claims.merge_reports(first, [("second", second)])
    assert len(joined["cells"]) == len(first["cells"]) + len(second["cells"])
    whole, parts = claims.gait_claims(gait_report), claims.gait_claims(joined)
    assert parts["springs"] == whole["springs"] and parts["speeds"] == whole["speeds"]
    assert claims.gait_claims(first)["springs"]["order"] == ["default"]  # a slice alone: one preset
    # another suite's store, or the same cell twice, is refused, naming the store and the key
    other = _slice(GAIT_SUITE | {"training": {"steps": 100_000}}, rest)
    with pytest.raises(SystemExit, match=r"--with other: its suite differs .* in 'training'"):
        claims.merge_reports(first, [("other", other)])
    with pytest.raises(SystemExit, match="--with again: cell free-3-default-s0 is in an earlier store"):
        claims.merge_reports(first, [("again", first)])


def test_gait_claims_need_a_gait_store_and_a_valid_fraction(claims, capsys):
    with pytest.raises(SystemExit, match="no finished cell with a 'gait' parameter"):
        claims.gait_claims({"cells": [_cell("HC", "sac", 0, {}, {}, [])]})
    with pytest.raises(SystemExit) as exit_info:
        claims.main(["gait", "STORE", "--fraction", "1.5"])
    assert exit_info.value.code == 2 and "must be a number in (0, 1]" in capsys.readouterr().err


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
    from synbench.config.suite import load_suite

    readme = (study / "README.md").read_text(encoding="utf-8")
    profile = "quick"
    assert f"--profile {profile}" in readme
    suite = load_suite(study / "suite.toml", profile)
    stored = json.loads((study / "claims.json").read_text())["store_suite"]["suite"]
    # a study of another study's kept models reads the store of their synbench evaluate
    evaluated = stored.get("description", "").startswith("checkpoints evaluated by synbench evaluate")
    assert suite.suite.name == stored["name"] or (evaluated and "synbench evaluate" in readme)


def test_rejudge_recovers_the_exact_p_from_rho_and_the_design_alone(claims):
    """Without ties in y the permutation null of ρ depends on the levels' sizes only."""
    from synbench.metrics import exact

    rng = np.random.default_rng(2)
    x = np.repeat([0.25, 0.5, 1.0], [3, 3, 2])
    y = rng.normal(size=8) + x
    direct = exact.spearman_trend(x, y)
    p, floor = claims.exact_trend_p(direct.statistic, [3, 3, 2])
    assert p == pytest.approx(direct.p) and floor == pytest.approx(direct.p_min)
    file = {
        "sea": {
            "spearman_rho": direct.statistic,
            "spearman_p": 0.001,
            "p_slope": 0.01,
            "by_value": {"0.25": {"n": 3}, "0.5": {"n": 3}, "1": {"n": 2}},
        }
    }
    (row,) = claims.rejudge(file)
    assert row["approx"] == 0.001 and row["exact"] == pytest.approx(direct.p)
    assert file["sea"]["spearman_p_approx"] == 0.001 and file["sea"]["spearman_p"] == pytest.approx(direct.p)
    assert file["multiplicity"]["size"] == 2 and "spearman_p_adjusted" in file["sea"]
    assert claims.rejudge(file) == []  # already exact: nothing changes twice


def test_the_synergy_claims_read_w1s_signs_from_the_stored_sets(claims, tmp_path):
    from scipy.stats import binomtest

    from synbench.analysis.synergy_extraction import SynergySet
    from synbench.analysis.synergy_report import synergy_sections

    joints = ["bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"]
    running = np.array([0.5, 0.3, 0.2, -0.5, -0.4, -0.3])  # the back limb against the front limb
    cells = []
    for algorithm in ("sac", "td3"):
        for seed in range(3):
            cell = _cell("HC", algorithm, seed, {}, {}, [(0, False, {}), (10, False, {})])
            cell.update(id=f"HC-{algorithm}-s{seed}", actuators=joints)
            for step, w1 in ((0, np.array([1.0, 1, 1, 1, 1, 1]) * (-1) ** seed), (10, running)):
                pca = np.eye(6)
                pca[0] = w1 / np.linalg.norm(w1)
                found = SynergySet(0.9, pca, np.linspace(0.5, 1, 6), 2, np.eye(12)[:2], np.ones((4, 2)),
                                   np.array([0.5, 0.95]), 2)  # fmt: skip
                path = tmp_path / "cells" / cell["id"] / "synergies" / f"{step}.npz"
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(found.to_bytes())
            cells.append(cell)
    report = {"cells": cells, "synergies": synergy_sections(cells, tmp_path)}
    rules = claims.synergy_claims(report, str(tmp_path), "sac", "td3")["agents"]["HC"]["w1_rules"]
    assert rules["limbs_final"]["sac"] == rules["limbs_final"]["td3"] == "3/3"
    assert rules["limbs_final"]["p"] == pytest.approx(binomtest(6, 6, 1 / 32).pvalue)
    assert rules["thighs_first"]["sac"] == "0/3"  # every joint of one sign: the thighs are not opposite
    assert rules["thighs_final"]["chance"] == 0.5
