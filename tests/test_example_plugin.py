"""The example third-party plugin: pip-installed, discovered through its entry point, used, uninstalled.

Each test installs it into a virtual environment of its own, layered on the project's (it sees every
package installed there): the project's environment never has the plugin, so tests that run at the same
time in other pytest-xdist workers, and every later run, see the plugin list they expect.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
from conftest import REPO, run_cli

EXAMPLE = REPO / "examples" / "synbench-random"


def pip(python: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(python), "-m", "pip", *args], capture_output=True, text=True, check=False)


def listed_plugins(python: Path | None = None) -> dict[str, dict]:
    result = run_cli("plugins", "--json", python=python)
    assert result.returncode == 0, result.stderr
    return {entry["name"]: entry for entry in json.loads(result.stdout)}


@pytest.fixture
def venv(tmp_path: Path) -> Path:
    """The interpreter of a new virtual environment that also sees the project's site-packages."""
    root = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(root)], check=True)
    (site,) = (root / "lib").glob("python*/site-packages")
    parents = dict.fromkeys([sysconfig.get_path("purelib"), sysconfig.get_path("platlib")])
    (site / "_project_site.pth").write_text(
        "".join(f"import site; site.addsitedir({p!r})\n" for p in parents)
    )
    python = root / "bin" / "python"
    assert "random" not in listed_plugins(python)
    return python


@pytest.fixture
def example(tmp_path: Path) -> Path:
    """A copy of the example's source (pip builds in the source tree: build/, *.egg-info)."""
    return Path(
        shutil.copytree(
            EXAMPLE, tmp_path / "synbench-random", ignore=shutil.ignore_patterns("build", "*.egg-info")
        )
    )


@pytest.fixture
def installed_example(venv: Path, example: Path) -> Path:
    install = pip(venv, "install", "--no-build-isolation", "--no-deps", "--quiet", str(example))
    assert install.returncode == 0, install.stderr
    return venv


@pytest.mark.slow  # pip-installs and uninstalls a distribution: slow by nature (about 20 s)
def test_example_plugin_is_discovered_used_and_gone_after_uninstall(installed_example, example, tmp_path):
    python = installed_example
    entry = listed_plugins(python)["random"]
    assert (entry["status"], entry["distribution"], entry["version"]) == ("ok", "synbench-random", "0.1.0")
    assert entry["registered"] == {"algorithms": ["random"], "metrics": ["action_jerk"]}

    result = run_cli(
        "run", str(example / "random.toml"), "--out", str(tmp_path / "out"), "--format", "json", python=python
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert len(report["cells"]) == 3
    for cell in report["cells"]:
        assert [c["step"] for c in cell["checkpoints"]] == [0]
        jerk = cell["checkpoints"][0]["metrics"]["action_jerk"]
        assert jerk == pytest.approx(4.0, rel=0.1)  # uniform in [-1, 1]: E‖Δa‖² = 6 joints × 2/3
        assert cell["run_metrics"]["dsa"] is None and cell["run_metrics"]["sea"] is None  # not applicable

    own_tests = subprocess.run(
        [str(python), "-m", "pytest", "-q", "-p", "no:cacheprovider", str(example / "tests")],
        capture_output=True,
        text=True,
        cwd=example,
        check=False,
    )
    assert own_tests.returncode == 0, own_tests.stdout + own_tests.stderr

    uninstall = pip(python, "uninstall", "--yes", "--quiet", "synbench-random")
    assert uninstall.returncode == 0, uninstall.stderr
    assert "random" not in listed_plugins(python)


COMPARED_SUITE = """
seeds = 3

[suite]
name = "random-vs-sac"

[[agents]]
name = "halfcheetah"
label = "HC"

[algorithms.random]

[algorithms.sac]
hyperparameters = { learning_starts = 50, batch_size = 32, net_arch = [16, 16] }

[training]
steps = 100
checkpoints = 1

[evaluation]
rollouts = 3
steps = 120
window = { start = 10, distance = 0.5 }
"""


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_a_third_party_metric_is_a_leaderboard_column_in_every_format(installed_example, tmp_path):
    """Declared once by the plugin: column, unit, direction, mean ± sd, CI, p-value, CSV, in the store."""
    import csv
    import io

    suite = tmp_path / "compared.toml"
    suite.write_text(COMPARED_SUITE)
    out = tmp_path / "out"
    python = installed_example
    result = run_cli(
        "run", str(suite), "--out", str(out), "--workers", "2", "--format", "json", python=python
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    definition = next(m for m in report["metrics"] if m["name"] == "action_jerk")
    assert (definition["label"], definition["unit"]) == ("action jerk", "ctrl²")
    assert definition["direction"] == "lower"
    assert definition["reduce"] == "mean_last:3" and definition["source"] == "action_jerk"
    table = report["tables"][0]
    assert "action_jerk" in table["columns"] and table["directions"]["action_jerk"] == "lower"
    for row in table["rows"]:
        summary = row["metrics"]["action_jerk"]
        assert summary["n"] == 3 and summary["sd"] is not None and summary["ci"] is not None
    comparison = next(c for c in table["comparisons"] if c["metric"] == "action_jerk")
    assert (comparison["a"], comparison["b"]) == ("random", "sac") and comparison["p_value"] is not None
    assert comparison["p_holm"] is not None and comparison["holm_group"] == "columns"

    def rendered(fmt: str) -> str:
        done = run_cli("report", str(out), "--format", fmt, python=python)
        assert done.returncode == 0, done.stderr
        return done.stdout

    for fmt in ("rich", "md"):
        text = rendered(fmt)
        assert "action jerk [ctrl²] ↓" in text, fmt
        header = next(line for line in text.splitlines() if "algorithm" in line and "action jerk" in line)
        random_row = next(  # the leaderboard row (the Markdown summary's lines name random too)
            line
            for line in text.splitlines()
            if "random" in line and "±" in line and line.lstrip().startswith(("|", "│"))
        )
        cells = [c.strip() for c in random_row.replace("│", "|").strip("| ").split("|")]
        titles = [c.strip() for c in header.replace("┃", "|").strip("| ").split("|")]
        assert len(cells) == 2 + len(table["columns"]), (fmt, random_row)
        column = next(i for i, title in enumerate(titles) if "action jerk" in title)
        assert "±" in cells[column], (fmt, header, random_row)
        assert "p: random vs sac" in text
    rows = list(csv.DictReader(io.StringIO(rendered("csv"))))
    assert len(rows) == 6 and all(float(r["action_jerk"]) > 0 for r in rows)

    uninstall = pip(python, "uninstall", "--yes", "--quiet", "synbench-random")
    assert uninstall.returncode == 0, uninstall.stderr
    # the store recorded the run's metric table: the report needs no plugin
    assert "random" not in listed_plugins(python)
    assert "action jerk [ctrl²] ↓" in rendered("md")


def test_example_plugin_is_absent_unless_installed():
    assert "random" not in listed_plugins()
