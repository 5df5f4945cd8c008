"""reports/render_study.py: the time log, the load lines, each study's command and a rendered study."""

from __future__ import annotations

import importlib.util
import json
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from test_studies import _cell, _record

from synbench.plugins import create_plugin_manager
from synbench.runner import plan_run
from synbench.store import StoreWriter

REPO = Path(__file__).resolve().parents[1]

TIME_LOG = """\
{previous}warning: something the run printed
\tCommand being timed: "nice -n 10 .venv/bin/synbench run suites/redundancy.toml --quiet"
\tUser time (seconds): 8123.45
\tSystem time (seconds): 76.55
\tPercent of CPU this job got: 183%
\tElapsed (wall clock) time (h:mm:ss or m:ss): 1:14:30
\tMaximum resident set size (kbytes): 901234
\tExit status: 0
"""

QUEUE_LOG = """\
== arm3d-torque start 2026-12-18T16:28:46+00:00
 16:28:58 up 5 min,  0 user,  load average: 1.25, 0.64, 0.27
 18:00:00 up 2:00,  0 user,  load average: 4.10, 4.02, 3.90
== arm3d-torque end 2026-12-18T19:40:00+00:00 rc=0
 19:40:05 up 3:17,  0 user,  load average: 3.00, 3.50, 3.70
== arm3d-reach start 2026-12-18T19:40:06+00:00
 19:41:00 up 3:18,  0 user,  load average: 2.00, 2.00, 2.00
"""


@pytest.fixture(scope="module")
def render():
    spec = importlib.util.spec_from_file_location("render_study", REPO / "reports" / "render_study.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["render_study"] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_the_last_time_report_of_a_log_gives_wall_and_cpu_time(render):
    earlier = TIME_LOG.format(previous="").replace("1:14:30", "0:10.50").replace("8123.45", "1.0")
    timing = render.parse_time_log(TIME_LOG.format(previous=earlier))  # resumed: the last run counts
    assert timing.wall_s == 3600 + 14 * 60 + 30
    assert timing.cpu_s == pytest.approx(8200.0) and timing.cpu_percent == 183 and timing.exit_status == 0
    assert render.parse_time_log(earlier).wall_s == pytest.approx(10.5)
    with pytest.raises(ValueError, match="has the run finished"):
        render.parse_time_log("Training cell 3 of 9 ...\n")
    with pytest.raises(ValueError, match="incomplete"):
        render.parse_time_log('\tCommand being timed: "x"\n\tUser time (seconds): 1.0\n')


def test_a_resumed_runs_logs_add_up_and_a_killed_invocation_is_counted_not_guessed(render):
    first = TIME_LOG.format(previous="").replace("1:14:30", "10:00").replace("8123.45", "1000.0")
    second = TIME_LOG.format(previous="")
    total, missing = render.parse_time_logs([first, second])
    assert total.wall_s == 600 + 4470 and total.cpu_s == pytest.approx(1076.55 + 8200.0)
    assert total.cpu_percent == pytest.approx(100 * total.cpu_s / total.wall_s) and missing == 0
    killed = ""  # `/usr/bin/time -v` wrote nothing: the process group was killed before it reported
    total, missing = render.parse_time_logs([killed, second])
    assert total == render.parse_time_log(second) and missing == 1
    assert render.parse_time_logs([killed]) == (None, 1) and render.parse_time_logs([]) == (None, 0)
    with pytest.raises(ValueError, match=r"incomplete \(log 2 of 2\)"):
        render.parse_time_logs([second, '\tCommand being timed: "x"\n'])


def test_the_load_lines_are_those_from_the_studys_start_to_its_end(render):
    assert render.load_averages(QUEUE_LOG, "arm3d-torque") == [
        "16:28:58 up 5 min, 0 user, load average: 1.25, 0.64, 0.27",
        "18:00:00 up 2:00, 0 user, load average: 4.10, 4.02, 3.90",
        "19:40:05 up 3:17, 0 user, load average: 3.00, 3.50, 3.70",
    ]
    assert render.load_averages(QUEUE_LOG, "arm3d-reach") == [
        "19:41:00 up 3:18, 0 user, load average: 2.00, 2.00, 2.00"
    ]
    assert render.load_averages(QUEUE_LOG, "gait") == []
    beside = "== a start\n load average: 1\n== b start\n load average: 2\n== a end rc=0\n load average: 3\n"
    beside += "== b end rc=0\n load average: 4\n== c start\n load average: 5\n"
    assert render.load_averages(beside, "a") == ["load average: 1", "load average: 2", "load average: 3"]
    assert render.load_averages(beside, "b") == ["load average: 2", "load average: 3", "load average: 4"]
    # a timer's uptime lines after the end marker's own are not the study's
    timer = "== a start\n load average: 1\n== a end rc=0\n load average: 2\n load average: 3\n"
    assert render.load_averages(timer, "a") == ["load average: 1", "load average: 2"]
    # a killed run (no end marker) resumed with the same command: both invocations' lines
    resumed = "== a start\n load average: 1\n== a start\n load average: 2\n== a end rc=0\n load average: 3\n"
    resumed += "== b start\n load average: 4\n"
    assert render.load_averages(resumed, "a") == ["load average: 1", "load average: 2", "load average: 3"]


def _options(args):
    pairs = list(zip(args[::2], args[1::2], strict=True))
    given = dict(pairs)
    return given.get("--profile"), given.get("--algo"), [v for k, v in pairs if k == "--only"]


STUDY_NAMES = [
    "arm3d-torque",
    "arm3d-reach",
    "arm2d-dof-noise",
    "arm3d-pd-sac-noise",
    "hc-sac-td3",
    "gait",
    "gait-modes",
    "gait-speed5",
    "gait-springs",
    "temperature",
]


def test_the_studies_tested_here_are_every_study(render):
    assert sorted(STUDY_NAMES) == sorted(render.STUDIES)


@pytest.mark.parametrize("name", STUDY_NAMES)
def test_every_studys_command_selects_cells_its_claims_can_use(render, name):
    study = render.STUDIES[name]
    profile, algorithm, only = _options(study.run_args)
    plan = plan_run(
        REPO / study.suite,
        profile=profile,
        algorithms=[algorithm] if algorithm else None,
        only=only or None,
        plugins=create_plugin_manager(),
    )
    assert plan.cells, name
    command = render.run_command(study)
    assert shlex.split(command)[:3] == ["synbench", "run", study.suite] and "--workers 2" in command
    kind, *rest = study.claims_args
    if kind == "sweep":  # every selected cell is swept over the claims' parameter
        param = rest[rest.index("--param") + 1]
        assert {c.sweep[0] for c in plan.cells if c.sweep} == {param, *study.also_swept}, name
    if kind == "gait":
        assert all("gait" in dict(c.agent_params) for c in plan.cells)


def test_a_studys_claims_join_only_slices_of_its_own_suite_and_profile(render, tmp_path):
    for name, study in render.STUDIES.items():
        for other in study.claims_with:
            assert other in render.STUDIES and other != name, name
            joined = render.STUDIES[other]
            assert (joined.suite, _options(joined.run_args)[0]) == (study.suite, _options(study.run_args)[0])
            assert f"--with <{other} dir>" in render.claims_command(study)
    speed5 = render.STUDIES["gait-speed5"]
    assert render.claims_command(speed5, "S5", ["SM"]) == "python reports/claims.py gait S5 --with SM"
    with pytest.raises(SystemExit, match=r"read the stores of \['gait-modes'\]: give 1 --with DIR \(got 0\)"):
        render.render("gait-speed5", tmp_path / "store", tmp_path / "out", None, None, "abc1234")
    assert not (tmp_path / "out").exists()


def test_every_studys_directory_and_this_script_are_tracked_not_ignored(render):
    paths = ["reports/render_study.py", *(f"reports/{name}/README.md" for name in render.STUDIES)]
    found = subprocess.run(["git", "check-ignore", *paths], cwd=REPO, capture_output=True, text=True)
    if found.returncode == 128:
        pytest.skip("not a git checkout")
    assert found.stdout.split() == []  # .gitignore ignores reports/* but these


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_a_rendered_study_has_the_five_files_and_a_readme_with_the_run(render, tmp_path):
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True)
    if commit.returncode != 0:
        pytest.skip("not a git checkout: the suite file is read from the run's commit")
    store = tmp_path / "store"
    table = create_plugin_manager(load_entrypoints=False).metric_table().as_dict()
    cells = [
        _cell(f"arm3d-t{t}-s{s}", "arm3d", f"arm3d(t={t})", {"dof": 7, "torque_scale": t}, "sac", s,
              "tracking_rms", [100, 200], ["torque_scale", t])
        for t in (0.25, 0.5, 1.0)
        for s in (0, 1)
    ]  # fmt: skip
    suite = {
        "suite": {"name": "redundancy"},
        "profile": "quick",
        "seeds": 2,
        "agents": [],
        "training": {"steps": 200},
        "evaluation": {"rollouts": 10, "steps": 1000},
    }
    opened = StoreWriter.open(store)
    opened.start_run(suite, {}, cells, table)
    for cell in cells:
        t, seed = cell["agent_params"]["torque_scale"], cell["seed"]
        opened.begin_cell(cell["id"])
        for step, error in ((100, 0.2), (200, 0.05 + 0.01 * seed)):
            opened.add_checkpoint(cell["id"], _record(step, performance=error, sa=2.0 + t * step / 100))
        opened.finish_cell(cell["id"], {"sea": t + 0.1 * seed, "performance": 0.05 + 0.01 * seed}, 1.0, 1.0)
    opened.close()
    (tmp_path / "killed.log").write_text("")  # a first invocation killed before `time` reported
    (tmp_path / "time.log").write_text(TIME_LOG.format(previous=""))
    (tmp_path / "queue.log").write_text(QUEUE_LOG)
    out = tmp_path / "arm3d-torque"
    logs = [tmp_path / "killed.log", tmp_path / "time.log"]
    written = render.render("arm3d-torque", store, out, logs, tmp_path / "queue.log", commit.stdout.strip())
    assert [p.name for p in written] == ["report.html", "report.md", "suite.toml", "claims.json", "README.md"]
    assert all(p.is_file() and p.stat().st_size > 0 for p in written)
    claims = json.loads((out / "claims.json").read_text())
    assert claims["param"] == "torque_scale" and claims["n_cells"] == 6
    assert (out / "suite.toml").read_text() == (REPO / "suites" / "redundancy.toml").read_text()
    readme = (out / "README.md").read_text()
    assert render.run_command(render.STUDIES["arm3d-torque"]) in readme
    assert "--profile quick" in readme  # what tests/test_reports_claims.py checks of every study
    assert "1 h 14 min (4,470 s)" in readme and "8,200 s of CPU time (2.28 core-hours)" in readme
    assert "1 more invocation(s) of the same command have no time report (killed" in readme
    assert "load average: 4.10, 4.02, 3.90" in readme
    assert f"at commit {commit.stdout[:7]}" in readme
    assert "| sea | 0.3 ± 0.071 | 0.55 ± 0.071 | 1.05 ± 0.071 |" in readme
    assert (out / "report.html").read_text().startswith("<!DOCTYPE html>")
    # a store of another study is refused, naming both
    with pytest.raises(SystemExit, match="study gait is suite 'gait', profile 'quick'"):
        render.render("gait", store, tmp_path / "gait", None, None, commit.stdout.strip())


def test_a_re_render_keeps_the_reading_a_person_wrote(render):
    new = "# T\n\n- numbers 2\n\n## Reading\n\nNot written yet: compare the numbers\n"
    assert render.keep_reading(new, "# T\n\n- numbers 1\n\n## Reading\n\nNot written yet: x\n") == new
    old = "# T\n\n- numbers 1\n\n## Reading\n\nGallop runs farther.\n\n- a row\n"
    assert (
        render.keep_reading(new, old)
        == "# T\n\n- numbers 2\n\n## Reading\n\nGallop runs farther.\n\n- a row\n"
    )
    assert render.keep_reading(new, "no sections") == new


def test_the_gait_headline_has_the_level_the_footfalls_the_spring_trend_and_every_test(render):
    entry = {"n": 3, "mean": 1.0, "sd": 0.5}
    group = {"seeds": [0, 1, 2], "performance": entry}
    tests = {"performance": {"p": 0.01}, "steps_to_level": {"p": 0.05}}
    claims = {
        "configurations": {"gallop@3/default": group},
        "modes": {
            "target_speed": 3.0,
            "level": {"performance": 15.3, "fraction": 0.9, "of_group": "free", "censored": 1},
            "groups": {
                "free": {"steps_to_level": entry, "footfalls": {"diagonals": entry}},
                "gallop": {"steps_to_level": entry, "footfalls": {"diagonals": entry}},
            },
            "tests": {"gallop_vs_free": tests},
        },
        "speeds": {"5": {"tests": {"gallop_vs_trot": {"performance": {"p": 0.14}}}}},
        "springs": {
            "order": ["min", "default", "max"],
            "spearman": {"performance": {"rho": 0.61, "p": 0.08, "n": 9}, "energy": None},
            "tests": {"min_vs_max": {"performance": {"p": 0.2}}},
        },
    }
    text = "\n".join(render.headline(claims, "gait"))
    assert "Steps to the level 15.3 m (0.9 of the free mode's mean final distance; 1 run(s) censored" in text
    assert "| free | 1 ± 0.5 |" in text  # the footfalls table
    assert "Spring presets min, default, max (least to most joint-spring effect, ranked 0–2)" in text
    spring_line = next(line for line in text.splitlines() if line.startswith("Spring presets"))
    assert spring_line.endswith("performance 0.61 (p = 0.08, n = 9).")  # energy: no trend, left out
    assert "| modes at 3 m/s: gallop_vs_free | 0.01 |" in text and "| 0.05 |" in text
    assert "| speed 5: gallop_vs_trot | 0.14 |" in text and "| springs: min_vs_max | 0.2 |" in text


def test_a_robustness_document_renders_as_a_table_with_escaped_labels(render):
    document = {
        "protocols": [{"name": "none"}, {"name": "motor-0.02"}],
        "cell_seconds": {"none": 120.0},
        "claims": [
            {
                "label": "sea along torque_scale (sac|<b>)",
                "protocols": {
                    "none": {"sign": 1, "p_adjusted": 0.45},
                    "motor-0.02": {"sign": -1, "p_adjusted": 0.34},
                },
                "p_union": 0.45,
                "verdict": "direction depends on the protocol",
            },
            {
                "label": "x",
                "protocols": {"none": None, "motor-0.02": {"sign": 1, "p_adjusted": None}},
                "p_union": None,
                "verdict": "inconclusive",
            },
        ],
    }
    lines = render.robustness_lines(document)
    assert "| claim | none | motor-0.02 | largest adjusted p | verdict |" in lines
    assert (
        "| sea along torque_scale (sac\\|&lt;b&gt;) | + (0.45) | − (0.34) | 0.45 | "
        "direction depends on the protocol |" in lines
    )
    assert "| x | n/a | + | — | inconclusive |" in lines
    assert any(line.startswith("Cost: none 120 s") for line in lines)


def test_a_committed_robustness_document_names_no_directory_of_the_machine(render):
    document = {
        "source": "/home/me/results/torque",
        "protocols": [
            {"name": "none", "store": "/home/me/results/torque-robustness/none"},
            {"name": "motor-0.02", "store": "/home/me/results/torque"},
        ],
    }
    clean = render.without_machine_paths(document)
    assert clean["source"] == "<store>"
    assert [p["store"] for p in clean["protocols"]] == ["<robustness>/none", "<store>"]
