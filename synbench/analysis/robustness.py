"""The protocol-robustness check: does each verdict of a store keep its sign across evaluation protocols?

The thesis evaluated every checkpoint one way (deterministic rollouts from seeded starts, rollouts shifted
to joint 0's peak). The synergy areas depend on that choice: the ``reference`` R² is bounded below by how
alike the rollouts are, a fixed-std motor noise is a smaller share of a larger command, and a peak
alignment can make the rollouts of a clock-driven task pick different cycles. A verdict read from one
protocol may therefore read the protocol, not the policy. This module re-reads the same kept models
under a grid of protocols (each one ``synbench evaluate STORE --set …``: no retraining) and says, for
every claim of the reports, its sign and adjusted p under each protocol.

- :class:`Protocol`: one evaluation choice, as ``--set`` overrides of the store's own ``[evaluation]``;
  :data:`DEFAULT_GRID` is none, motor noise at three doses, signal-dependent noise, each of none and
  one dose with ``align = "none"``.
- :func:`claims_of`: every test of one JSON report (:func:`synbench.leaderboard.build_report`) that a
  verdict can rest on: each trend along a sweep (sign of Spearman's ρ) and each comparison between
  algorithms on a leaderboard column (sign of the difference of means), with its p-value adjusted across
  the report's family (``p_study``).
- :func:`robustness_table`: the claims of several protocols' reports side by side, each with its verdict
  (:data:`VERDICTS`). Across the grid, a claim holds when it holds under every protocol: that is an
  intersection–union test (Berger 1982, *Technometrics* 24: 295–300), whose p-value is the largest of the
  protocols' p-values, with no further adjustment.

Pure functions on report dicts; no plugin is imported.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

SIGNIFICANCE = 0.05
"""The level a claim's adjusted p-value is read at."""

VERDICTS: dict[str, str] = {
    "robust": "the same sign under every protocol, and adjusted p < 0.05 under every one (the grid's "
    "intersection–union p, the largest, is below 0.05)",
    "robust in direction": "the same sign under every protocol, but not significant under every one",
    "direction depends on the protocol": "the sign differs between protocols: the verdict reads the "
    "evaluation, not the policy",
    "inconclusive": "not testable under some protocol (no value, a constant metric, fewer than 2 seeds), or "
    "a null there (ρ or the difference exactly 0: no direction) while the other protocols agree",
}
"""The robustness verdicts, in the words the reports and the claims table use."""


@dataclass(frozen=True)
class Protocol:
    """One evaluation protocol of the grid.

    Attributes:
        name: a short name, also its results directory's name (letters, digits, ``.`` and ``-``).
        sets: ``evaluation.KEY=VALUE`` overrides (TOML values), as ``synbench evaluate --set`` takes them.
        description: one line for reports.
        variability: the ``evaluation.variability`` table it sets, or ``None`` to keep the store's.
        align: the ``evaluation.align`` it sets, or ``None`` to keep the store's.
    """

    name: str
    sets: tuple[str, ...]
    description: str
    variability: Mapping[str, Any] | None = None
    align: str | None = None

    def matches(self, evaluation: Mapping[str, Any]) -> bool:
        """Whether an evaluation with ``evaluation`` (``variability`` and ``align`` keys) is this protocol.

        ``synbench robustness`` asks it of every cell of the store (each cell's own settings); a missing
        key is the default (no variability, peak alignment).
        """
        have = evaluation.get("variability") or {"kind": "none"}
        if self.variability is not None and dict(have) != dict(self.variability):
            return False
        return self.align is None or (evaluation.get("align") or "peak") == self.align


def protocol(name: str, variability: Mapping[str, Any] | None, align: str | None, words: str) -> Protocol:
    """A :class:`Protocol` whose ``sets`` are derived from its variability and align."""
    sets = []
    if variability is not None:
        inner = ", ".join(
            f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {v!r}" for k, v in variability.items()
        )
        sets.append(f"evaluation.variability={{{inner}}}")
    if align is not None:
        sets.append(f'evaluation.align="{align}"')
    return Protocol(name, tuple(sets), words, variability, align)


DEFAULT_GRID: tuple[Protocol, ...] = (
    protocol("none", {"kind": "none"}, "peak", "none (the thesis's protocol), align peak"),
    protocol("motor-0.01", {"kind": "motor_noise", "std": 0.01}, "peak", "motor noise std 0.01, align peak"),
    protocol("motor-0.02", {"kind": "motor_noise", "std": 0.02}, "peak", "motor noise std 0.02, align peak"),
    protocol("motor-0.05", {"kind": "motor_noise", "std": 0.05}, "peak", "motor noise std 0.05, align peak"),
    protocol(
        "signal-0.1",
        {"kind": "signal_noise", "std": 0.1},
        "peak",
        "signal-dependent noise std 0.1 × |a|, align peak",
    ),
    protocol("none-noalign", {"kind": "none"}, "none", "none, align none"),
    protocol(
        "motor-0.02-noalign", {"kind": "motor_noise", "std": 0.02}, "none", "motor noise std 0.02, align none"
    ),
)
"""The default grid: the doses and kinds of trial-to-trial variability × alignment on/off where it tells."""


def _sign(value: float | None) -> int | None:
    if value is None or not math.isfinite(value):
        return None
    return (value > 0) - (value < 0)


def claims_of(report: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Every claim-bearing test of one JSON report, by a key stable across protocols.

    Returns:
        key → ``{"kind", "label", "sign", "statistic", "p", "p_adjusted", "validity"}`` (``validity``:
        ``"pass"``/``"fail"``/``"not assessed"`` of the claim's synergy metric under this protocol,
        ``None`` for another metric); a trend's key is
        ``trend | <study title> | <algorithm> | <metric>``, a comparison's ``comparison | <table> | <metric>
        | <a> vs <b>``. ``sign`` is that of ρ, or of mean(a) − mean(b); ``None`` where untestable.
    """
    found: dict[str, dict[str, Any]] = {}
    for study in report.get("studies", []):
        labels = {r.get("agent") for r in study.get("rows", [])}
        for trend in study.get("trends", []):
            key = f"trend | {study['title']} | {trend['algorithm']} | {trend['metric']}"
            found[key] = {
                "kind": "trend",
                "label": f"{trend['metric']} along {study['param']} ({trend['algorithm']})",
                "sign": _sign(trend.get("rho")),
                "statistic": trend.get("rho"),
                "p": trend.get("p"),
                "p_adjusted": trend.get("p_study", trend.get("p")),
                "validity": _validity(report, trend["metric"], labels),
            }
    for table in report.get("tables", []):
        rows = {r["algorithm"]: r for r in table["rows"]}
        for comparison in table["comparisons"]:
            if comparison.get("holm_group", "columns") != "columns":
                continue
            a, b, metric = comparison["a"], comparison["b"], comparison["metric"]
            mean_a = rows[a]["metrics"][metric]["mean"]
            mean_b = rows[b]["metrics"][metric]["mean"]
            difference = None if mean_a is None or mean_b is None else mean_a - mean_b
            testable = comparison.get("p_value") is not None
            found[f"comparison | {table['agent']} | {metric} | {a} vs {b}"] = {
                "kind": "comparison",
                "label": f"{table['agent']}: {metric}, {a} − {b}",
                "sign": _sign(difference) if testable else None,
                "statistic": difference,
                "p": comparison.get("p_value"),
                "p_adjusted": comparison.get("p_study", comparison.get("p_holm")),
                "validity": _validity(report, metric, {table["agent"]}),
            }
    return found


def _validity(report: Mapping[str, Any], metric: str, labels: set) -> str | None:
    """The claim's metric's validity under this protocol (its tables' verdicts).

    ``None`` for a metric that is no synergy measure, or a report without verdicts.
    """
    statuses = [
        t["validity"][metric]["status"]
        for t in report.get("tables", [])
        if t["agent"] in labels and metric in (t.get("validity") or {})
    ]
    if not statuses:
        return None
    return "fail" if "fail" in statuses else "pass" if all(s == "pass" for s in statuses) else "not assessed"


def verdict(signs: Sequence[int | None], adjusted: Sequence[float | None]) -> str:
    """The robustness verdict (a key of :data:`VERDICTS`) of one claim's signs and adjusted p-values."""
    if any(s is None for s in signs) or not signs:
        return "inconclusive"
    directions = {s for s in signs if s != 0}
    if len(directions) > 1:
        return "direction depends on the protocol"
    if 0 in signs:  # a null is no direction: the claim is not shown there, whatever the others say
        return "inconclusive"
    if all(p is not None and p < SIGNIFICANCE for p in adjusted):
        return "robust"
    return "robust in direction"


def robustness_table(reports: Mapping[str, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Each claim of the protocols' reports with its sign and p under every protocol, and its verdict.

    Args:
        reports: protocol name → that protocol's JSON report, in grid order.

    Returns:
        One row per claim found under any protocol, in the order first seen: ``{"key", "kind", "label",
        "protocols": {name: {"sign", "statistic", "p", "p_adjusted", "validity"} or None}, "p_union",
        "nulls", "verdict"}``.
        ``p_union`` is the largest adjusted p over the protocols (``None`` unless every one has one);
        ``nulls`` names the protocols where the sign is 0 (ρ or the difference exactly 0: no direction).
    """
    by_protocol = {name: claims_of(report) for name, report in reports.items()}
    keys = list(dict.fromkeys(k for claims in by_protocol.values() for k in claims))
    rows = []
    for key in keys:
        cells = {name: claims.get(key) for name, claims in by_protocol.items()}
        first = next(c for c in cells.values() if c is not None)
        signs = [None if c is None else c["sign"] for c in cells.values()]
        adjusted = [None if c is None else c["p_adjusted"] for c in cells.values()]
        union = max(adjusted) if adjusted and all(p is not None for p in adjusted) else None
        rows.append(
            {
                "key": key,
                "kind": first["kind"],
                "label": first["label"],
                "protocols": {
                    name: None
                    if c is None
                    else {k: c.get(k) for k in ("sign", "statistic", "p", "p_adjusted", "validity")}
                    for name, c in cells.items()
                },
                "p_union": union,
                "nulls": [name for name, c in cells.items() if c is not None and c["sign"] == 0],
                "verdict": verdict(signs, adjusted),
            }
        )
    return rows


ROBUSTNESS_FILE = "robustness.json"
"""The file ``synbench robustness`` writes into its ``--out`` directory."""


def read_robustness(path: Path) -> dict[str, Any]:
    """A ``robustness.json`` as a report carries it.

    ``{"file", "source", "protocols", "protocol_count", "claims": {key: {"verdict", "p_union", "nulls",
    "label"}}}``.

    Raises:
        SynbenchError: a file that cannot be read or is not a robustness result (one line, what to do).
    """
    from synbench.errors import SynbenchError

    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise SynbenchError(f"--robustness {path}: cannot read it ({exc.strerror or exc})") from None
    except ValueError as exc:
        raise SynbenchError(f"--robustness {path}: not valid JSON ({exc})") from None
    if not isinstance(data, dict) or data.get("schema") != "synbench.robustness":
        raise SynbenchError(
            f"--robustness {path}: not a robustness result (its schema is not 'synbench.robustness'); give "
            "the robustness.json that `synbench robustness STORE --out DIR` wrote into DIR"
        )
    names = [p.get("name") for p in data.get("protocols", []) if isinstance(p, dict)]
    return {
        "file": str(path),
        "source": data.get("source"),
        "protocols": names,
        "protocol_count": len(names),
        "claims": {
            row["key"]: {k: row.get(k) for k in ("verdict", "p_union", "nulls", "label")}
            for row in data.get("claims", [])
            if isinstance(row, dict) and "key" in row
        },
    }


def robustness_beside(store: Path) -> Path | None:
    """The robustness result found beside a store: ``STORE/robustness.json`` or ``STORE-robustness/…``.

    Only one whose ``source`` is this store counts (the same directory, however it was spelled).
    """
    store = Path(store)
    for candidate in (store / ROBUSTNESS_FILE, store.parent / f"{store.name}-robustness" / ROBUSTNESS_FILE):
        try:
            source = json.loads(candidate.read_text(encoding="utf-8")).get("source")
        except (OSError, ValueError, AttributeError):
            continue
        if source is not None and _same_directory(Path(source), store, candidate.parent):
            return candidate
    return None


def _same_directory(source: Path, store: Path, written_in: Path) -> bool:
    """Whether ``source`` (as ``synbench robustness`` recorded it) names ``store``."""
    options = [source] if source.is_absolute() else [Path.cwd() / source, written_in.parent / source]
    try:
        return any(option.resolve() == store.resolve() for option in options)
    except OSError:
        return False
