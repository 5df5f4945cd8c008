"""Render a finished study's store into reports/<study>/: reports, suite, claims and a README.

Each study of reports/README.md is one entry of :data:`STUDIES`: the exact ``synbench run`` arguments,
the ``claims.py`` subcommand and the title. The runs themselves take hours and live outside the
repository; once one has finished::

    python reports/render_study.py arm3d-torque --store RESULTS/arm3d-torque
        --log RESULTS/arm3d-torque.log --queue-log RESULTS/queue.log --commit-file RESULTS/commit.txt

(one line)

writes ``reports/arm3d-torque/``: ``report.html`` and ``report.md`` (``synbench report``),
``suite.toml`` (the suite file at the run's commit, ``git show COMMIT:suites/…``), ``claims.json``
(``reports/claims.py``) and ``README.md`` with the exact command, the wall and CPU time of the run
(from its ``/usr/bin/time -v`` log; a run resumed after it was killed gives ``--log`` once per invocation,
and the README counts the killed ones), the machine's load averages recorded in the queue log while it
ran, the run's commit and headline numbers from ``claims.json``. The README's reading of the numbers
(what the claims table says) is left to a person: its "Reading" section says so until it is written.

``python reports/render_study.py --list`` prints every study's command.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Study:
    """One curated study: what ran and how its claims are computed."""

    title: str
    suite: str
    run_args: tuple[str, ...]
    claims_args: tuple[str, ...]
    run_options: tuple[str, ...] = ("--workers", "2", "--keep-models", "all")
    claims_with: tuple[str, ...] = ()
    """Other studies (slices of the same suite) whose stores join this one's in ``claims.py --with``."""
    also_swept: tuple[str, ...] = ()
    """Further sweeps of the study's cells that ``claims.json`` leaves to the report (its sweep trends)."""


STUDIES: dict[str, Study] = {
    "temperature": Study(
        "Arm3D 7-DOF circle: SAC's entropy coefficient α and the PD controller's stiffness k swept",
        "suites/temperature.toml",
        ("--profile", "quick"),
        ("sweep", "--param", "sac.ent_coef"),
        also_swept=("pd.k",),  # the controller's sweep: report.md's trend and robustness.json
    ),
    "arm3d-torque": Study(
        "Arm3D 7-DOF circle: torque sweep, evaluated with motor noise std 0.02 (SAC, thesis Fig. 3.12)",
        "suites/redundancy.toml",
        ("--profile", "quick", "--algo", "sac", "--only", "sweep=torque_scale"),
        ("sweep", "--param", "torque_scale"),
    ),
    "arm3d-reach": Study(
        "Arm3D 7-DOF circle: reach sweep, evaluated with motor noise std 0.02 (SAC, thesis Fig. 3.10)",
        "suites/redundancy.toml",
        ("--profile", "quick", "--algo", "sac", "--only", "sweep=reach"),
        ("sweep", "--param", "reach"),
    ),
    # arm2d-dof/ and arm3d-pd-sac/ hold the same commands run before the quick profiles chose motor noise
    # (variability none, each README names its commit); today's quick profiles evaluate the arms with
    # motor noise std 0.02, so these are the re-runs, kept beside the none ones (thesis claims table)
    "arm2d-dof-noise": Study(
        "Arm2D DOF sweep, evaluated with motor noise std 0.02 (SAC, thesis Figs. 3.7A, 3.14A)",
        "suites/redundancy.toml",
        ("--profile", "quick", "--algo", "sac", "--only", "agent=arm2d"),
        ("sweep", "--param", "dof"),
    ),
    "arm3d-pd-sac-noise": Study(
        "Arm3D 7-DOF circle: the Jacobian-transpose PD controller vs SAC, evaluated with motor noise std "
        "0.02 (thesis Table 2.2)",
        "suites/arm_pd.toml",
        # the redundant configuration only, where the UCM index is defined (3 joints, a 3-D target: no null
        # space); the 3-DOF cells' degeneracy under motor noise is measured in docs/metrics.md §9.1
        ("--profile", "quick", "--only", "label=Arm3D-7dof-circle"),
        ("controller",),
    ),
    "hc-sac-td3": Study(
        "HalfCheetah: SAC vs TD3 (thesis Figs. 2.13 and 2.14)",
        "suites/locomotion.toml",
        ("--profile", "quick", "--only", "label=HC"),
        ("algorithms", "--a", "sac", "--b", "td3"),
        ("--workers", "2"),
    ),
    "gait": Study(
        "Gait modes, speeds and springs on Heavy FullCheetah (SAC, thesis ch. 4)",
        "suites/gait.toml",
        ("--profile", "quick"),
        ("gait",),
    ),
    # the gait study in three slices, one per session on two cores (21 cells of 50k steps take about 4 h
    # there); together they are the 21 cells of "gait", and claims.py gait reads whatever a slice holds
    "gait-modes": Study(
        "Gait modes at 3 m/s, default springs: free vs trot vs gallop (SAC, thesis Figs. 4.3, 4.4, 4.6, 4.9)",
        "suites/gait.toml",
        ("--profile", "quick", "--only", "target_speed=3.0", "--only", "spring=default"),
        ("gait",),
    ),
    # their claims read gait-modes' cells too: gallop vs trot at 3 and 5 m/s; the min, default, max springs
    "gait-speed5": Study(
        "Gallop vs trot at 5 m/s, default springs (SAC, thesis Fig. 4.9)",
        "suites/gait.toml",
        ("--profile", "quick", "--only", "target_speed=5.0"),
        ("gait",),
        claims_with=("gait-modes",),
    ),
    "gait-springs": Study(
        "Gallop at 3 m/s with the minimum and maximum spring presets (SAC, thesis Figs. 4.11, 4.12)",
        "suites/gait.toml",
        ("--profile", "quick", "--only", "spring=min,max"),
        ("gait",),
        claims_with=("gait-modes",),
    ),
}
"""Every curated study by directory name, with the arguments its run used."""


def run_command(study: Study, store: str = "<dir>") -> str:
    """The exact ``synbench run`` command of ``study`` into ``store``."""
    return " ".join(["synbench", "run", study.suite, *study.run_args, *study.run_options, "--out", store])


def claims_command(study: Study, store: str = "<dir>", others: Sequence[str] | None = None) -> str:
    """The ``claims.py`` command that writes the study's ``claims.json``.

    ``others``: the stores of ``study.claims_with``, in that order (default ``<NAME dir>`` each).
    """
    kind, *rest = study.claims_args
    joined = others if others is not None else [f"<{name} dir>" for name in study.claims_with]
    return " ".join(["python", "reports/claims.py", kind, store, *rest, *(f"--with {o}" for o in joined)])


# ------------------------------------------------------------------------------------ the run's log
@dataclass(frozen=True)
class Timing:
    """What ``/usr/bin/time -v`` says about a run: seconds of wall, user and system time, CPU share."""

    wall_s: float
    user_s: float
    system_s: float
    cpu_percent: float | None
    exit_status: int | None

    @property
    def cpu_s(self) -> float:
        """User + system time of the run and every worker it waited for (s)."""
        return self.user_s + self.system_s


def _clock(text: str) -> float:
    """``h:mm:ss`` or ``m:ss.ss`` as seconds."""
    parts = [float(p) for p in text.strip().split(":")]
    seconds = 0.0
    for part in parts:
        seconds = seconds * 60 + part
    return seconds


TIME_REPORT = "Command being timed:"
"""The first line of a ``/usr/bin/time -v`` report; a log without it has no report (a killed run)."""


def parse_time_log(text: str) -> Timing:
    """The ``/usr/bin/time -v`` block of a run's log (the last one, if it was resumed in one log).

    Raises:
        ValueError: when the log has no complete block (the run is still going, or was not timed).
    """
    blocks = text.split(TIME_REPORT)
    if len(blocks) < 2:
        raise ValueError("no `/usr/bin/time -v` report in the log: has the run finished?")
    block = blocks[-1]

    def field(name: str) -> str | None:
        found = re.search(rf"^\s*{re.escape(name)}:\s*(.+)$", block, re.M)
        return found.group(1).strip() if found else None

    wall = field("Elapsed (wall clock) time (h:mm:ss or m:ss)")
    user, system = field("User time (seconds)"), field("System time (seconds)")
    if wall is None or user is None or system is None:
        raise ValueError("the `/usr/bin/time -v` report in the log is incomplete")
    share, status = field("Percent of CPU this job got"), field("Exit status")
    return Timing(
        wall_s=_clock(wall),
        user_s=float(user),
        system_s=float(system),
        cpu_percent=float(share.rstrip("%")) if share and share.rstrip("%").isdigit() else None,
        exit_status=int(status) if status and status.lstrip("-").isdigit() else None,
    )


def parse_time_logs(texts: Sequence[str]) -> tuple[Timing | None, int]:
    """The time reports of a study's invocations (one log each, in order) added up, and how many had none.

    A study resumed with the same command after a killed run has one log per invocation; a killed one
    has no ``/usr/bin/time -v`` report (its time is not known, so it is counted, not added). Returns
    ``(total, missing)``: the sum of the complete reports' wall, user and system time with the last
    report's exit status (``None`` when no log has a report), and the number of logs without one.
    """
    timings, missing = [], 0
    for number, text in enumerate(texts, start=1):
        if TIME_REPORT not in text:
            missing += 1
            continue
        try:
            timings.append(parse_time_log(text))
        except ValueError as exc:  # a report cut short
            raise ValueError(f"{exc} (log {number} of {len(texts)})") from None
    if not timings:
        return None, missing
    if len(timings) == 1:
        return timings[0], missing
    wall = sum(t.wall_s for t in timings)
    user, system = sum(t.user_s for t in timings), sum(t.system_s for t in timings)
    share = 100 * (user + system) / wall if wall > 0 else None
    return Timing(wall, user, system, share, timings[-1].exit_status), missing


def load_averages(queue_log: str, name: str) -> list[str]:
    """The ``load average`` lines the queue log holds from each of the study's start markers to its end.

    The queue log has ``== NAME start ISO`` and ``== NAME end ISO rc=N`` lines; ``uptime`` lines in
    between (or right after the end marker) record the machine's load while the study ran. Another
    study's markers in between (one that ran beside it) do not end the span; without an end marker (a run
    still going, or killed) it runs to the study's next start marker (a resume) or the log's end.
    """
    lines = queue_log.splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith(f"== {name} start")]
    found: list[str] = []
    for start in starts:
        ended = False
        for line in lines[start + 1 :]:
            if line.startswith(f"== {name} start"):
                break
            if line.startswith(f"== {name} end"):
                ended = True
                continue
            if ended and line.startswith("== "):
                break
            if "load average" in line:
                found.append(" ".join(line.split()))
                if ended:  # the end marker's own uptime line; later ones (a timer's) are after the study
                    break
    return found


def _duration(seconds: float) -> str:
    hours, rest = divmod(round(seconds), 3600)
    minutes = rest // 60
    return f"{hours} h {minutes} min" if hours else f"{minutes} min"


# ------------------------------------------------------------------------------- headline numbers
def _ms(entry: Mapping[str, Any] | None, digits: int = 3) -> str:
    if not entry or entry.get("mean") is None:
        return "n/a"
    mean = f"{entry['mean']:.{digits}g}"
    return mean if entry.get("sd") is None else f"{mean} ± {entry['sd']:.2g}"


def _p(test: Mapping[str, Any] | None, key: str = "p") -> str:
    """``p (adjusted)`` of a test in a claims file; a file written before the family rule has no adjusted."""
    if not test or test.get(key) is None:
        return "—"
    adjusted = test.get(f"{key}_adjusted")
    return f"{test[key]:.2g}" if adjusted is None else f"{test[key]:.2g}, adjusted {adjusted:.2g}"


def validity_words(claims: Mapping[str, Any], metric: str) -> str:
    """✓ / ✗ (with the reasons) / ? for a synergy metric, as the reports judge it; — for another metric."""
    entry = (claims.get("validity") or {}).get(metric)
    if entry is None:
        return "—"
    if entry["status"] == "fail":
        return f"✗ {'; '.join(entry['reasons'])} ({', '.join(entry['protocols'])})"
    return {"pass": "✓", "not assessed": "?"}.get(entry["status"], "?")


def headline(claims: Mapping[str, Any], kind: str) -> list[str]:
    """Markdown lines of the headline numbers in ``claims.json`` (a table per study kind)."""
    if kind == "sweep":
        param = claims["param"]
        metrics = [m for m in _claims_module().SWEEP_METRICS if m in claims]  # claims.py's list, one source
        values = list(claims[metrics[0]]["by_value"]) if metrics else []
        exact = any("spearman_p_min" in claims[m] for m in metrics)
        heading = "Spearman ρ (exact p, Holm-adjusted)" if exact else "Spearman ρ (p)"
        out = [f"| metric | {' | '.join(f'{param} = {v}' for v in values)} | {heading} | n | valid here |"]
        out.append("|---|" + "---|" * (len(values) + 3))
        for m in metrics:
            entry = claims[m]
            cells = [_ms(entry["by_value"].get(v)) for v in values]
            rho = (
                "—"
                if entry["spearman_rho"] is None
                else f"{entry['spearman_rho']:.2f} ({_p(entry, 'spearman_p')})"
            )
            n = sum(v.get("n", 0) for v in entry["by_value"].values())  # the cells where m is defined
            out.append(f"| {m} | {' | '.join(cells)} | {rho} | {n} | {validity_words(claims, m)} |")
        out.append("")
        out.append(f"{claims['flagged_checkpoints']} of {claims['checkpoints']} checkpoints flagged.")
        if exact:
            floor = next(claims[m]["spearman_p_min"] for m in metrics if claims[m].get("spearman_p_min"))
            family = claims.get("multiplicity", {})
            out.append(
                f"Exact permutation p-values; this design's smallest attainable p is {floor:.2g}. In "
                f"brackets, Holm-adjusted across the {family.get('size', '?')} p-values of the claims file."
            )
        return out
    if kind == "gait":
        metrics = ("performance", "convergence_steps", "energy_index", "performance_energy", "gait_phase")
        out = ["| configuration | n | " + " | ".join(metrics) + " |", "|---|---|" + "---|" * len(metrics)]
        for key, group in claims["configurations"].items():
            out.append(
                f"| {key} | {len(group['seeds'])} | " + " | ".join(_ms(group.get(m)) for m in metrics) + " |"
            )
        level = claims["modes"].get("level")
        if level:
            groups = claims["modes"]["groups"]
            out += [
                "",
                f"Steps to the level {level['performance']:.3g} m ({level['fraction']:g} of the "
                f"{level['of_group']} mode's mean final distance; {level['censored']} run(s) censored at "
                "their last checkpoint), `modes.groups.*.steps_to_level`: "
                + ", ".join(f"{g} {_ms(groups[g].get('steps_to_level'))}" for g in groups)
                + ".",
            ]
            metrics = (*metrics, "steps_to_level")
        feet = {g: v["footfalls"] for g, v in claims["modes"]["groups"].items() if "footfalls" in v}
        if feet:
            pairs = list(next(iter(feet.values())))
            out += [
                "",
                "Footfalls at the final checkpoint, Pearson r of the feet's contacts "
                "(`modes.groups.*.footfalls`; +1 land together, −1 in turn):",
                "",
                "| mode | " + " | ".join(p.replace("_", " ") for p in pairs) + " |",
                "|---|" + "---|" * len(pairs),
                *(f"| {g} | " + " | ".join(_ms(f.get(p), 2) for p in pairs) + " |" for g, f in feet.items()),
            ]
        trends = {m: t for m, t in (claims["springs"].get("spearman") or {}).items() if t}
        if trends:
            order = claims["springs"]["order"]
            out += [
                "",
                f"Spring presets {', '.join(order)} (least to most joint-spring effect, ranked "
                f"0–{len(order) - 1}): Spearman ρ of each metric against the rank over the cells, "
                "`springs.spearman`: "
                + ", ".join(f"{m} {t['rho']:.2f} (p = {t['p']:.2g}, n = {t['n']})" for m, t in trends.items())
                + ".",
            ]
        out += [
            "",
            "| comparison | " + " | ".join(f"p: {m}" for m in metrics) + " |",
            "|---|" + "---|" * len(metrics),
        ]
        tests = {  # the modes' tests have steps_to_level, the speeds' do not: keep both apart
            f"modes at {claims['modes']['target_speed']:g} m/s: {k}": v
            for k, v in claims["modes"]["tests"].items()
        }
        for speed, entry in claims["speeds"].items():
            tests |= {f"speed {speed}: {k}": v for k, v in entry["tests"].items()}
        tests |= {f"springs: {k}": v for k, v in claims["springs"]["tests"].items()}
        for name, by_metric in tests.items():
            out.append(f"| {name} | " + " | ".join(_p(by_metric.get(m)) for m in metrics) + " |")
        out += [
            "",
            "The imposed gaits' gait phase is ±1 by construction (the mirrored commands are the synergy "
            "signal), so its p-values between gallop and trot test nothing; the free gait's value is the "
            "finding.",
        ]
        return out
    return ["See `claims.json`."]


# ------------------------------------------------------------------------------------------ rendering
def _run(args: Sequence[str], **kwargs: Any) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(list(args), capture_output=True, text=True, check=False, cwd=REPO, **kwargs)
    if done.returncode != 0:
        sys.exit(f"render_study.py: `{' '.join(args)}` failed (exit {done.returncode}):\n{done.stderr}")
    return done


def readme(
    name: str,
    study: Study,
    report: Mapping[str, Any],
    claims: Mapping[str, Any],
    timing: Timing | None,
    loads: Sequence[str],
    commit: str,
    rendered_at: str,
    untimed: int = 0,
) -> str:
    """The study's README.md (see the module docstring)."""
    suite = report["suite"]
    training, evaluation = suite.get("training") or {}, suite.get("evaluation") or {}
    cells = report["cells"]
    done = [c for c in cells if c["status"] == "done"]
    labels = list(dict.fromkeys(c["agent_label"] for c in cells))
    algorithms = list(dict.fromkeys(c["algorithm"] for c in cells))
    schedule = max((len(c.get("checkpoint_schedule") or []) for c in cells), default=0)
    seconds = sum((c.get("train_seconds") or 0.0) + (c.get("eval_seconds") or 0.0) for c in done)
    version = (report.get("provenance") or {}).get("packages", {}).get("synbench", "?")
    cpus = ((report.get("provenance") or {}).get("machine") or {}).get("cpu_count", "?")
    profile = suite.get("profile") or "-"
    lines = [
        f"# {study.title}, `{profile}` scale",
        "",
        f"- Command: `{run_command(study)}` (the suite file used is `suite.toml` here); re-render with "
        "`synbench report <dir> --format html -o report.html` (and `--format md`); `claims.json`: "
        f"`{claims_command(study)} > claims.json`. Rendered by `python reports/render_study.py {name}`.",
        f"- Scale: {len(labels)} configuration(s) × {', '.join(algorithms)} × {suite.get('seeds')} seeds "
        f"({len(done)} of {len(cells)} cells finished), {training.get('steps', 0):,} env steps, "
        f"{schedule} checkpoints, {evaluation.get('rollouts')} rollouts × {evaluation.get('steps')} steps "
        "per checkpoint.",
    ]
    if study.claims_with:
        lines.append(
            "- `claims.json` also reads the cells of "
            + ", ".join(f"[{other}](../{other}/)" for other in study.claims_with)
            + " (`--with`, the same suite and profile), so its comparisons span both stores; the reports "
            "and the scale above are this store's alone."
        )
    killed = (
        f" {untimed} more invocation(s) of the same command have no time report (killed before they "
        "ended; the queue log's markers say when), so their time is not counted here; the work of the "
        "cells they left unfinished was redone."
        if untimed
        else ""
    )
    if timing is not None:
        share = f"; the run got {timing.cpu_percent:.0f} % of a core on average" if timing.cpu_percent else ""
        lines.append(
            f"- Wall time: {_duration(timing.wall_s)} ({timing.wall_s:,.0f} s) with `--workers 2` on a "
            f"{cpus}-core machine; {timing.cpu_s:,.0f} s of CPU time ({timing.cpu_s / 3600:.2f} core-hours) "
            f"in all{share}; the cells' own training + evaluation time adds up to {seconds:,.0f} s; exit "
            f"status {timing.exit_status}.{killed}"
        )
    else:
        lines.append(f"- Wall time: not recorded (no `/usr/bin/time -v` report given).{killed}")
    if loads:
        lines.append(
            "- Machine load while it ran (queue log, `uptime`): " + "; ".join(f"`{x}`" for x in loads) + "."
        )
    else:
        lines.append("- Machine load while it ran: not recorded in the queue log.")
    lines += [
        f"- synbench {version} at commit {commit[:7]} of this repository (the run); rendered at commit "
        f"{rendered_at[:7]}.",
        "",
        "## Headline numbers (`claims.json`)",
        "",
        *headline(claims, study.claims_args[0]),
        "",
        "Means ± sd over seeds (sd with ddof 1); p-values are two-sided (Welch t-tests, and exact "
        "permutation tests for ρ, Spearman's), Holm-adjusted across the claims file in brackets.",
        "",
        "## Reading",
        "",
        f"{PLACEHOLDER} compare the numbers above with the thesis's claim and add the row to "
        "reports/README.md's claims table.",
        "",
    ]
    return "\n".join(lines)


READING = "## Reading\n"
PLACEHOLDER = "Not written yet:"


def keep_reading(new: str, old: str) -> str:
    """``new`` README text with the "Reading" section of ``old`` when a person has written one.

    A re-render (new code, the same store) rewrites every generated line but must not drop the reading of
    the numbers, which only a person writes; the placeholder is replaced as usual.
    """
    if READING not in old or READING not in new:
        return new
    written = old.split(READING, 1)[1]
    if written.strip().startswith(PLACEHOLDER):
        return new
    return new.split(READING, 1)[0] + READING + written


def _claims_module() -> Any:
    """reports/claims.py, the script beside this one, as a module."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("synbench_reports_claims", REPO / "reports" / "claims.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _suite_name(study: Study) -> str:
    import tomllib

    return str(tomllib.loads((REPO / study.suite).read_text(encoding="utf-8"))["suite"]["name"])


def render(
    name: str,
    store: Path,
    out: Path,
    log: Path | Sequence[Path] | None,
    queue_log: Path | None,
    commit: str,
    others: Sequence[Path] = (),
    robustness: Path | None = None,
) -> list[Path]:
    """Write the study's five files into ``out``; the paths written.

    ``log``: the run's ``/usr/bin/time -v`` log, or one per invocation when it was resumed (in order).
    ``others``: the results directories of ``STUDIES[name].claims_with``, in that order (their cells join
    the claims, not the reports). ``robustness``: a ``synbench robustness`` ``robustness.json`` of the
    store, copied beside the claims and shown as a table in the README.
    """
    study = STUDIES[name]
    if len(others) != len(study.claims_with):
        sys.exit(
            f"render_study.py: study {name}'s claims read the stores of "
            f"{list(study.claims_with) or 'no other study'}: give {len(study.claims_with)} --with DIR "
            f"(got {len(others)})"
        )
    out.mkdir(parents=True, exist_ok=True)
    synbench = [sys.executable, "-m", "synbench"]
    report = json.loads(_run([*synbench, "report", str(store), "--format", "json"]).stdout)
    profile = study.run_args[study.run_args.index("--profile") + 1] if "--profile" in study.run_args else None
    if report["suite"].get("profile") != profile or report["suite"]["suite"].get("name") != _suite_name(
        study
    ):
        sys.exit(
            f"render_study.py: {store} holds suite '{report['suite']['suite'].get('name')}', profile "
            f"'{report['suite'].get('profile')}'; study {name} is suite '{_suite_name(study)}', profile "
            f"'{profile}': give that study's results directory"
        )
    if any(c["status"] != "done" for c in report["cells"]):
        pending = sum(c["status"] != "done" for c in report["cells"])
        print(f"render_study.py: warning: {pending} cell(s) of {name} are not done", file=sys.stderr)
    for fmt in ("html", "md"):
        _run([*synbench, "report", str(store), "--format", fmt, "--output", str(out / f"report.{fmt}")])
    suite_text = _run(["git", "show", f"{commit}:{study.suite}"]).stdout
    (out / "suite.toml").write_text(suite_text, encoding="utf-8")
    kind, *rest = study.claims_args
    claims = _claims_module()  # `python reports/claims.py KIND STORE ...`, on the report loaded above
    joined = [arg for other in others for arg in ("--with", str(other))]
    arguments = claims.parser().parse_args([kind, str(store), *rest, *joined])
    claims_text = claims.dumps(claims.adjust_family(claims.claims_of(report, arguments)))
    (out / "claims.json").write_text(claims_text, encoding="utf-8")
    logs = [] if log is None else [log] if isinstance(log, Path) else list(log)
    timing, untimed = parse_time_logs([path.read_text(errors="replace") for path in logs])
    loads = load_averages(queue_log.read_text(errors="replace"), name) if queue_log is not None else []
    head = _run(["git", "rev-parse", "HEAD"]).stdout.strip()
    text = readme(name, study, report, json.loads(claims_text), timing, loads, commit, head, untimed)
    written = ["report.html", "report.md", "suite.toml", "claims.json", "README.md"]
    if robustness is not None:
        document = without_machine_paths(json.loads(robustness.read_text(encoding="utf-8")))
        (out / "robustness.json").write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
        text = text.replace("## Reading\n", "\n".join(robustness_lines(document)) + "\n## Reading\n", 1)
        written.append("robustness.json")
    previous = out / "README.md"
    if previous.is_file():
        text = keep_reading(text, previous.read_text(encoding="utf-8"))
    previous.write_text(text, encoding="utf-8")
    return [out / f for f in written]


def without_machine_paths(document: dict[str, Any]) -> dict[str, Any]:
    """A robustness document with the paths of the machine it ran on replaced by their roles.

    The source store becomes ``<store>`` and each protocol's store ``<robustness>/<protocol>`` (or
    ``<store>`` where the store itself was reused): a committed study names no directory of its author's.
    """
    source = document.get("source")
    for protocol in document.get("protocols", []):
        reused = protocol.get("store") == source
        protocol["store"] = "<store>" if reused else f"<robustness>/{protocol['name']}"
    document["source"] = "<store>"
    return document


def robustness_lines(document: Mapping[str, Any]) -> list[str]:
    """Markdown of a ``synbench robustness`` document: each claim's sign and adjusted p per protocol."""
    from synbench_reports.escaping import markdown

    names = [p["name"] for p in document["protocols"]]
    out = [
        "## Robustness across evaluation protocols (`robustness.json`)",
        "",
        "The same kept models re-evaluated under each protocol of `synbench robustness` (nothing retrained): "
        "each claim's sign and, in brackets, its p adjusted across that protocol's report; the verdict needs "
        'the same sign everywhere, and for "robust" the largest adjusted p (the intersection–union test) '
        "below 0.05. ✓ / ✗: the claim's synergy metric passes / fails its controls under that protocol "
        "at the store's shape (docs/controls.md); a sign read where it fails is no synergy finding.",
        "",
        "| claim | " + " | ".join(markdown(n) for n in names) + " | largest adjusted p | verdict |",
        "|---|" + "---|" * (len(names) + 2),
    ]
    for row in document["claims"]:
        cells = []
        for name in names:
            cell = row["protocols"].get(name)
            if cell is None or cell["sign"] is None:
                cells.append("n/a")
                continue
            mark = {1: "+", -1: "−", 0: "0"}[cell["sign"]]
            p = cell.get("p_adjusted")
            valid = {"fail": " ✗", "pass": " ✓"}.get(cell.get("validity") or "", "")
            cells.append((mark if p is None else f"{mark} ({p:.2g})") + valid)
        union = "—" if row.get("p_union") is None else f"{row['p_union']:.2g}"
        out.append(
            f"| {markdown(row['label'])} | "
            + " | ".join(cells)
            + f" | {union} | {markdown(row['verdict'])} |"
        )
    cost = document.get("cell_seconds") or {}
    if cost:
        out += [
            "",
            "Cost: "
            + ", ".join(f"{markdown(k)} {v:,.0f} s" for k, v in cost.items())
            + " of the evaluated cells' own time per protocol (0: the store itself was reused).",
        ]
    return [*out, ""]


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the command line; render one study, or list every study's commands."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("study", nargs="?", choices=sorted(STUDIES), help="the study to render")
    parser.add_argument("--list", action="store_true", help="print every study's run and claims command")
    parser.add_argument("--store", type=Path, help="the study's results directory")
    parser.add_argument(
        "--log",
        type=Path,
        action="append",
        default=[],
        help="the run's log with `/usr/bin/time -v` output; once per invocation of a resumed run, in order",
    )
    parser.add_argument("--queue-log", type=Path, help="the queue log with `uptime` lines")
    commit = parser.add_mutually_exclusive_group()
    commit.add_argument("--commit", help="the commit the run used")
    commit.add_argument("--commit-file", type=Path, help="a file holding that commit")
    parser.add_argument("--out", type=Path, help="the study directory (default reports/STUDY)")
    parser.add_argument(
        "--robustness", type=Path, help="`synbench robustness`'s robustness.json of the store"
    )
    parser.add_argument(
        "--with",
        dest="with_stores",
        type=Path,
        action="append",
        default=[],
        metavar="DIR",
        help="the results directory of each study the claims also read (--list names them), in order",
    )
    args = parser.parse_args(argv)
    if args.list:
        for name, study in STUDIES.items():
            print(f"{name}:\n  {run_command(study)}\n  {claims_command(study)}")
        return
    if args.study is None or args.store is None:
        parser.error("give a study and --store DIR (or --list)")
    if not (args.store / "synbench.db").is_file():
        parser.error(f"--store {args.store}: no synbench.db there; give the study's results directory")
    sha = args.commit or (args.commit_file.read_text().strip() if args.commit_file else None)
    if not sha or not re.fullmatch(r"[0-9a-f]{7,40}", sha):
        parser.error(
            "--commit SHA or --commit-file FILE: the commit the run used (hex), e.g. from commit.txt"
        )
    try:
        written = render(
            args.study,
            args.store,
            args.out or REPO / "reports" / args.study,
            args.log,
            args.queue_log,
            sha,
            args.with_stores,
            args.robustness,
        )
    except ValueError as exc:
        sys.exit(f"render_study.py: {', '.join(map(str, args.log))}: {exc}")
    for path in written:
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
