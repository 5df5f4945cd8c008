"""The protocol-robustness check: the claims of reports side by side, their signs and verdicts."""

from __future__ import annotations

import re

import pytest

from synbench.analysis.robustness import (
    DEFAULT_GRID,
    VERDICTS,
    claims_of,
    protocol,
    robustness_table,
    verdict,
)


def _report(rho: float, p: float, sac: float, td3: float, p_cmp: float | None) -> dict:
    """A report with one sweep trend of SEA and one SAC-vs-TD3 comparison of FSA."""
    return {
        "studies": [
            {
                "title": "arm3d: SEA and performance along torque_scale",
                "param": "torque_scale",
                "trends": [
                    {"algorithm": "sac", "metric": "sea", "rho": rho, "p": p, "p_study": min(1, 2 * p)}
                ],
            }
        ],
        "tables": [
            {
                "agent": "Arm3D",
                "rows": [
                    {"algorithm": "sac", "metrics": {"fsa": {"mean": sac}}},
                    {"algorithm": "td3", "metrics": {"fsa": {"mean": td3}}},
                ],
                "comparisons": [
                    {
                        "metric": "fsa",
                        "a": "sac",
                        "b": "td3",
                        "p_value": p_cmp,
                        "p_study": p_cmp,
                        "holm_group": "columns",
                    },
                    {"metric": "ucm", "a": "sac", "b": "td3", "p_value": 0.5, "holm_group": "extra_columns"},
                ],
            }
        ],
    }


def test_claims_are_the_trends_and_the_leaderboard_comparisons_with_their_signs():
    claims = claims_of(_report(-0.79, 0.021, 5.0, 4.0, 0.03))
    assert list(claims) == [
        "trend | arm3d: SEA and performance along torque_scale | sac | sea",
        "comparison | Arm3D | fsa | sac vs td3",
    ]  # the extra columns' comparisons are exploratory: no verdict rests on them
    trend, comparison = claims.values()
    assert trend["sign"] == -1 and trend["p_adjusted"] == pytest.approx(0.042)
    assert comparison["sign"] == 1 and comparison["statistic"] == pytest.approx(1.0)


def test_a_sign_that_flips_between_protocols_is_called_protocol_dependent():
    rows = robustness_table(
        {
            "none": _report(0.6, 0.08, 5.0, 4.0, 0.01),
            "motor-0.02": _report(-0.79, 0.021, 5.2, 4.1, 0.02),
            "signal-0.1": _report(-0.5, 0.2, 5.1, 4.3, 0.04),
        }
    )
    trend, comparison = rows
    assert trend["verdict"] == "direction depends on the protocol"
    assert [c["sign"] for c in trend["protocols"].values()] == [1, -1, -1]
    assert comparison["verdict"] == "robust"
    assert comparison["p_union"] == pytest.approx(0.04)  # intersection–union: the largest


def test_the_verdict_words():
    assert verdict([1, 1, 1], [0.01, 0.02, 0.04]) == "robust"
    assert verdict([1, 1, 1], [0.01, 0.2, 0.04]) == "robust in direction"
    assert verdict([-1, 1], [0.01, 0.01]) == "direction depends on the protocol"
    assert verdict([1, None], [0.01, None]) == "inconclusive"
    # a null (ρ = 0) is no direction: not a change of sign, but not the claim either
    assert verdict([-1, -1, 0, -1], [0.01, 0.02, 1.0, 0.03]) == "inconclusive"
    assert verdict([1, 0, -1], [0.01, 1.0, 0.01]) == "direction depends on the protocol"
    assert verdict([0, 0], [1.0, 1.0]) == "inconclusive"
    assert set(VERDICTS) == {
        "robust",
        "robust in direction",
        "direction depends on the protocol",
        "inconclusive",
    }


def test_an_untestable_comparison_is_inconclusive():
    rows = robustness_table({"a": _report(0.5, 0.1, 5.0, 4.0, 0.01), "b": _report(0.5, 0.1, 5.0, 4.0, None)})
    assert rows[1]["verdict"] == "inconclusive" and rows[1]["p_union"] is None


def test_the_grid_covers_the_doses_the_kinds_and_alignment():
    names = [p.name for p in DEFAULT_GRID]
    assert names == [
        "none",
        "motor-0.01",
        "motor-0.02",
        "motor-0.05",
        "signal-0.1",
        "none-noalign",
        "motor-0.02-noalign",
    ]
    motor = DEFAULT_GRID[2]
    assert motor.sets == (
        'evaluation.variability={kind = "motor_noise", std = 0.02}',
        'evaluation.align="peak"',
    )
    assert motor.matches({"variability": {"kind": "motor_noise", "std": 0.02}})  # align peak: the default
    assert not motor.matches({"variability": {"kind": "motor_noise", "std": 0.02}, "align": "none"})
    assert DEFAULT_GRID[0].matches({})  # a suite without the keys is the thesis's protocol
    assert protocol("x", None, "none", "w").sets == ('evaluation.align="none"',)


def test_every_grid_protocol_is_a_valid_evaluate_override():
    """Each protocol's --set parses as synbench evaluate parses it (a typo would fail only at run time)."""
    import tomllib

    for p in DEFAULT_GRID:
        for item in p.sets:
            key, value = item.split("=", 1)
            assert key in ("evaluation.variability", "evaluation.align")
            parsed = tomllib.loads(f"v = {value}")["v"]
            if key == "evaluation.variability":
                assert parsed == dict(p.variability)
            else:
                assert parsed == p.align


def test_an_evaluated_cell_keeps_its_sweep_while_it_has_that_value():
    """synbench evaluate of a store keeps a cell's sweep, so the evaluated store has trends to compare."""
    from synbench.planning.evaluate import _kept_sweep

    params, sac = {"dof": 7, "torque_scale": 0.5}, {"ent_coef": 0.2}
    assert _kept_sweep(("torque_scale", 0.5), params, "sac", sac) == ("torque_scale", 0.5)
    assert _kept_sweep(("torque_scale", 0.5), {**params, "torque_scale": 1.0}, "sac", sac) is None  # --set
    assert _kept_sweep(None, params, "sac", sac) is None
    # a hyperparameter sweep: kept while the cell is that algorithm's, with that value
    assert _kept_sweep(("sac.ent_coef", 0.2), params, "sac", sac) == ("sac.ent_coef", 0.2)
    assert _kept_sweep(("sac.ent_coef", 0.2), params, "sac", {"ent_coef": 0.5}) is None
    assert _kept_sweep(("sac.ent_coef", 0.2), params, "td3", sac) is None
    # values compare as settings: a number by value, a plugin's tuple as the file's list, never a bool as 1
    assert _kept_sweep(("sac.net_arch", [64, 64]), params, "sac", {"net_arch": (64, 64)}) is not None
    assert _kept_sweep(("dof", 7.0), params, "sac", sac) == ("dof", 7.0)
    assert _kept_sweep(("sac.verbose", True), params, "sac", {"verbose": 1}) is None
    assert _kept_sweep(("sac.missing", None), params, "sac", sac) is None


def test_a_null_under_one_protocol_is_named_and_the_claim_is_inconclusive():
    """Seen on a held-out store: spatial SEA ρ = 0.000 under motor-0.05, every other protocol negative."""
    def report(rho):
        trend = {"algorithm": "sac", "metric": "spatial_sea", "rho": rho, "p": 0.5, "p_study": 0.5}
        return {"studies": [{"title": "T", "param": "dof", "trends": [trend]}], "tables": []}

    rows = robustness_table({"none": report(-0.8), "motor-0.05": report(0.0), "signal-0.1": report(-0.6)})
    assert rows[0]["verdict"] == "inconclusive"
    assert rows[0]["nulls"] == ["motor-0.05"]


def test_the_terminal_table_reads_at_80_columns_without_cutting_a_claim_or_a_verdict():
    from rich.console import Console

    from synbench.cli.robustness import _table

    names = [p.name for p in DEFAULT_GRID]
    signs = [1, -1, -1, 0, -1, 1, -1]
    row = {
        "label": "spatial_sea along torque_scale (sac)",
        "protocols": {
            n: {"sign": s, "p_adjusted": 0.5, "validity": "pass"} for n, s in zip(names, signs, strict=True)
        },
        "p_union": 1.0,
        "verdict": "direction depends on the protocol",
        "nulls": ["motor-0.05"],
    }
    console = Console(width=80, record=True)
    console.print(_table([row], names))
    text = console.export_text()
    assert max(len(line) for line in text.splitlines()) <= 80
    assert "…" not in text  # nothing cut: long cells wrap
    flat = " ".join(re.sub("[│┃┏┓┗┛━┡┩╇┳┻└┘┌┐─┼┬┴]", " ", text).split())  # the cells' words, in order
    assert "+−−0−+−" in text and "(null under motor-0.05)" in flat and "1 none, 2 motor-0.01" in flat
    assert flat.count("torque_scale (sac)") == 1
