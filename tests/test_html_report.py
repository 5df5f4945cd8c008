"""`synbench report --format html` opened in real headless Chromium, and `synbench plot`, on a real store.

The store: Arm2D swept over dof 2 and 4, the PD controller (no training) and a 300-step SAC, 2 seeds, with a
suite description that is an HTML script tag (it must render as text). About 15 s to build.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from conftest import run_cli

# one xdist worker: the store trains once; the slow set: real Chromium and a SAC store
pytestmark = [pytest.mark.xdist_group("html_report"), pytest.mark.slow]
CHROMIUM = "/usr/bin/chromium"
SCRIPT = "<script>alert(1)</script>"

SUITE = f"""
seeds = 2

[suite]
name = "html-test"
description = "{SCRIPT}"

[[agents]]
name = "arm2d"
label = "Arm2D"
sweep = {{ param = "dof", values = [2, 4] }}

[algorithms.pd]
[algorithms.sac]
hyperparameters = {{ learning_starts = 100, batch_size = 32, net_arch = [32, 32] }}

[training]
steps = 300
checkpoints = 2

[evaluation]
rollouts = 3
steps = 720
"""

# Injected into a copy of the report (the report itself has no script): records every image's decode
# state, every script element and any page error into a <pre id="probe"> that --dump-dom shows.
PROBE = """<script id="probe-script">
window.__errors = [];
window.addEventListener("error", e => window.__errors.push(String(e.message || e.type)), true);
window.addEventListener("load", () => {
  const images = [...document.images].map(i => ({alt: i.alt, ok: i.complete && i.naturalWidth > 0}));
  const scripts = [...document.scripts].map(s => s.id);
  const pre = document.createElement("pre");
  pre.id = "probe";
  pre.textContent = JSON.stringify({images, scripts, errors: window.__errors});
  document.body.appendChild(pre);
});
</script>"""


def _chromium() -> str:
    path = shutil.which("chromium") or (CHROMIUM if Path(CHROMIUM).exists() else None)
    if path is None:
        message = "chromium is not installed: apt-get install -y chromium (.ci/run installs it)"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return path


def _browse(url: str, tmp: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp / 'chromium-profile'}",
        "--enable-logging=stderr",
        "--v=0",
    ]
    return subprocess.run(
        [_chromium(), *flags, *extra, url], capture_output=True, text=True, timeout=60, check=False
    )


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("html")
    (root / "suite.toml").write_text(SUITE)
    result = run_cli(
        "run", str(root / "suite.toml"), "--out", str(root / "store"), "--workers", "2", "--quiet"
    )
    assert result.returncode == 0, result.stderr + result.stdout
    return root / "store"


@pytest.fixture(scope="module")
def html_file(store: Path) -> Path:
    out = store.parent / "report.html"
    result = run_cli("report", str(store), "--format", "html", "--output", str(out))
    assert result.returncode == 0, result.stderr
    return out


def test_html_is_self_contained_and_escapes_user_strings(html_file: Path) -> None:
    text = html_file.read_text()
    assert text.startswith("<!DOCTYPE html>")
    assert "<script" not in text and "<link" not in text  # no script, no external stylesheet
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", text)  # nothing from the network
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert re.search(r"<footer><p>synbench \d+\.\d+", text)  # the version from the provenance
    assert text.count('src="data:image/png;base64,') >= 8
    # the same numbers as the Markdown reporter: every cell of its leaderboard rows is in the html
    md = run_cli("report", str(html_file.parent / "store"), "--format", "md").stdout
    sections = {part.split("\n", 1)[0]: part for part in md.split("\n## ")[1:]}
    leaderboards = [sections[label] for label in ("Arm2D\\[dof=2\\]", "Arm2D\\[dof=4\\]")]
    rows = [line for part in leaderboards for line in part.splitlines() if re.match(r"\| (pd|sac) \|", line)]
    cells = {c.strip().strip("*") for row in rows for c in row.strip("|").split("|")}
    assert cells and [c for c in cells if c not in text] == []


def test_html_opens_with_the_answer_and_links_every_section(html_file: Path) -> None:
    """Summary, the study views and the figures across configurations first; then each configuration."""
    text = html_file.read_text()
    ids = re.findall(r'<section id="([a-z0-9-]+)"', text)
    # the sweep along dof, then pd vs training (Table 2.1) on each of the two configurations
    assert ids == ["summary", "study-1", "study-2", "study-3", "across", "config-1", "config-2", "notes"]
    assert re.findall(r'<a href="#([a-z0-9-]+)">', text) == ids
    top = text.split('<section id="config-1"', 1)[0]
    assert "arm2d: SEA and performance along dof" in top.split('<section id="study-1">', 1)[1]
    assert "(Table 2.1)" in top.split('<section id="study-3">', 1)[1]
    assert 'alt="Arm2D: SEA along dof"' in top and 'alt="performance vs SEA (tracking_rms)"' in top
    summary = text.split('<section id="summary">', 1)[1].split("</section>", 1)[0]
    assert "8 of 8 cells finished: 2 configuration(s) × 2 algorithm(s) (pd, sac)" in summary
    assert "comparisons between algorithms have p &lt; 0.05" in summary
    # two algorithms per configuration: the run-level bars stay (with one they would be a table)
    assert 'alt="Arm2D[dof=2]: run-level metrics per algorithm with p-values"' in text


def test_html_opens_in_chromium(html_file: Path, tmp_path: Path) -> None:
    probed = tmp_path / "probed.html"
    probed.write_text(html_file.read_text().replace("<head>", "<head>" + PROBE, 1))
    result = _browse(probed.as_uri(), tmp_path, "--dump-dom", "--virtual-time-budget=10000")
    assert result.returncode == 0, result.stderr[-2000:]
    match = re.search(r'<pre id="probe">(.*?)</pre>', result.stdout, re.S)
    assert match, f"the page's load handler did not run:\n{result.stdout[-2000:]}\n{result.stderr[-2000:]}"
    probe = json.loads(
        match.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
    )
    assert probe["errors"] == []
    assert len(probe["images"]) >= 8
    assert [i["alt"] for i in probe["images"] if not i["ok"]] == []  # every image decodes
    assert probe["scripts"] == ["probe-script"]  # the description made no script element
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in result.stdout  # ... it is text in the DOM
    console = [line for line in result.stderr.splitlines() if "CONSOLE" in line]
    assert console == [], console

    shot = tmp_path / "report.png"
    result = _browse(
        html_file.as_uri(), tmp_path, f"--screenshot={shot}", "--window-size=1400,3000", "--hide-scrollbars"
    )
    assert shot.is_file() and shot.stat().st_size > 10_000, result.stderr[-2000:]
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    if os.environ.get("SYNBENCH_ARTIFACTS"):
        target = Path(os.environ["SYNBENCH_ARTIFACTS"])
        target.mkdir(parents=True, exist_ok=True)
        shutil.copy(shot, target / "html_report.png")


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_plot_writes_png_and_svg_inside_out(store: Path, tmp_path: Path) -> None:
    from PIL import Image

    out = tmp_path / "figures"
    result = run_cli("plot", str(store), "--out", str(out))
    assert result.returncode == 0, result.stderr
    files = sorted(p for p in tmp_path.rglob("*") if p.is_file())
    assert files and all(p.parent == out for p in files)  # nothing outside --out
    assert all(re.fullmatch(r"[A-Za-z0-9_.-]+", p.name) and not p.name.startswith(".") for p in files)
    stems = {p.stem for p in files}
    assert {p.suffix for p in files} == {".png", ".svg"} and len(files) == 2 * len(stems)
    for key in ("Arm2D_dof_2__development", "Arm2D_dof_4__fingertip", "sweep__Arm2D__dof"):
        assert key in stems
    for path in files:
        assert f"wrote {path}" in result.stdout
        if path.suffix == ".png":
            with Image.open(path) as image:
                image.verify()
        else:
            assert ET.parse(path).getroot().tag.endswith("svg")
