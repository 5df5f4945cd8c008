"""Shared fixtures: throw-away plugin distributions, suite files, a CLI runner in a subprocess, and stores
of real runs that several test modules read (trained once per session).

The default test command runs in parallel (pytest-xdist, ``--dist loadgroup``; pyproject's addopts). A
session fixture runs once per xdist *worker*, so every test that uses one of :data:`SHARED_RUNS` is put
into that fixture's ``xdist_group`` (see :func:`pytest_collection_modifyitems`): one worker runs all of
them, and the run is trained once. A test module whose module-scoped fixture trains puts itself into a
group of its own (``pytestmark = pytest.mark.xdist_group(...)``) for the same reason.
"""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
    # As synbench_mujoco does when imported: MuJoCo picks its OpenGL backend when it is first imported, and
    # test modules import it before the plugin could choose EGL; check_agent renders in this process.
    os.environ.setdefault("MUJOCO_GL", "egl")

REPO = Path(__file__).resolve().parents[1]
SYNBENCH = [sys.executable, "-m", "synbench"]

FAKE_PLUGIN = """
from synbench import hookimpl
from synbench.testing import FakeAgent, FakeAlgorithm


@hookimpl
def register_agents(register):
    register(FakeAgent())


@hookimpl
def register_algorithms(register):
    register(FakeAlgorithm())
"""


def make_plugin_dist(
    root: Path, dist_name: str, modules: dict[str, str], entry_points: dict[str, str]
) -> Path:
    """Write a minimal installed distribution (modules + .dist-info with entry points) under ``root``.

    Put ``root`` on sys.path (or PYTHONPATH) and importlib.metadata finds its ``synbench`` entry points.
    """
    root.mkdir(parents=True, exist_ok=True)
    for module, source in modules.items():
        (root / f"{module}.py").write_text(textwrap.dedent(source))
    info = root / f"{dist_name.replace('-', '_')}-0.1.dist-info"  # stem = normalised name
    info.mkdir(exist_ok=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist_name}\nVersion: 0.1\n")
    lines = "\n".join(f"{name} = {target}" for name, target in entry_points.items())
    (info / "entry_points.txt").write_text(f"[synbench]\n{lines}\n")
    return root


@pytest.fixture
def fake_plugin_path(tmp_path: Path) -> Path:
    """A directory holding an installed test plugin 'fakes' that registers FakeAgent and FakeAlgorithm."""
    return make_plugin_dist(
        tmp_path / "site", "synbench-fakes", {"synbench_fakes": FAKE_PLUGIN}, {"fakes": "synbench_fakes"}
    )


@pytest.fixture
def on_sys_path(monkeypatch: pytest.MonkeyPatch):
    """Put a directory on sys.path for this test (and forget cached plugins afterwards)."""

    def add(path: Path) -> None:
        monkeypatch.syspath_prepend(str(path))
        importlib.invalidate_caches()

    yield add
    from synbench import plugins

    plugins._CACHED = None


def pd_store(tmp_path: Path, name: str = "pd") -> Path:
    """A real one-cell store: the PD controller on Arm3D 3-DOF (no training, the quickest real store).

    Run into ``tmp_path / "out"`` from the suite ``tmp_path / "pd.toml"``; returns the results directory.
    """
    suite = tmp_path / "pd.toml"
    suite.write_text(
        f'seeds = 1\n[suite]\nname = "{name}"\ndescription = "a one-cell PD store"\n[[agents]]\n'
        'name = "arm3d"\nparams = { dof = 3, task = "line" }\n[algorithms.pd]\n'
        "[evaluation]\nrollouts = 3\nsteps = 720\n"
    )
    out = tmp_path / "out"
    ran = run_cli("run", str(suite), "--out", str(out), "-q")
    assert ran.returncode == 0, ran.stderr
    return out


def run_cli(
    *args: str,
    pythonpath: Path | None = None,
    env: dict[str, str] | None = None,
    cwd: Path | None = None,
    timeout: float = 600,
    python: Path | None = None,
) -> subprocess.CompletedProcess[str]:
    """Run ``python -m synbench ARGS`` in a subprocess and capture its output.

    ``python``: the interpreter (by default this one), e.g. that of a private virtual environment.
    """
    full_env = {**os.environ, "COLUMNS": "200", **(env or {})}  # wide tables, whoever started pytest
    if pythonpath is not None:
        full_env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(pythonpath), full_env.get("PYTHONPATH")]))
    return subprocess.run(
        [*(SYNBENCH if python is None else [str(python), "-m", "synbench"]), *args],
        capture_output=True,
        text=True,
        env=full_env,
        cwd=cwd or REPO,
        timeout=timeout,
        check=False,
    )


def invoke_cli(*args: str, columns: int = 200) -> subprocess.CompletedProcess[str]:
    """``synbench ARGS`` in this process (``synbench.cli.main``), its output captured: what :func:`run_cli`
    returns, without a fresh interpreter's second or two of imports.

    For commands that run no cells in worker processes and need no other ``PYTHONPATH`` (``report``,
    ``check``, ``baseline``, ``validate``); tests of a fresh process's exit status and stderr keep
    :func:`run_cli`.
    """
    import contextlib
    import io

    from synbench.cli import main

    out, err = io.StringIO(), io.StringIO()
    code = 0
    previous = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(columns)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main(list(args))
    except SystemExit as exit_info:
        code = exit_info.code if isinstance(exit_info.code, int) else 1
    finally:
        if previous is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = previous
    return subprocess.CompletedProcess(["synbench", *args], code, out.getvalue(), err.getvalue())


# --------------------------------------------------------------------------------------------------
# pytest-xdist
# --------------------------------------------------------------------------------------------------
TERMINAL_VARIABLES = ("COLUMNS", "LINES")


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node) -> None:
    """(xdist controller) Hand each worker this process's terminal size variables."""
    node.workerinput["terminal_variables"] = {name: os.environ.get(name) for name in TERMINAL_VARIABLES}


def pytest_configure(config: pytest.Config) -> None:
    """(xdist worker) Workers start with COLUMNS=80 and LINES=24 set; restore the controller's values,
    so that a test sees the same environment with and without ``-n``."""
    variables = getattr(config, "workerinput", {}).get("terminal_variables", {})
    for name, value in variables.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


# --------------------------------------------------------------------------------------------------
# Real runs shared by several tests (each trained once per session)
# --------------------------------------------------------------------------------------------------
SHARED_RUNS = {"arm_pd_smoke": "arm_pd_smoke", "locomotion_smoke": "locomotion_smoke"}
"""Session fixture → the xdist group of every test that uses it (one worker trains it, once)."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Put each test that reads a shared run into that run's xdist group (read by ``--dist loadgroup``)."""
    for item in items:
        groups = sorted(
            {SHARED_RUNS[name] for name in getattr(item, "fixturenames", ()) if name in SHARED_RUNS}
        )
        if len(groups) > 1:
            raise pytest.UsageError(f"{item.nodeid} uses two shared runs ({groups}); give it only one")
        if not groups:
            continue
        marked = item.get_closest_marker("xdist_group")
        if marked is None:
            item.add_marker(pytest.mark.xdist_group(groups[0]))
        elif marked.args[:1] != (groups[0],):
            raise pytest.UsageError(
                f"{item.nodeid} reads the shared run {groups[0]}: not in another xdist_group"
            )


def _smoke_run(tmp_path_factory: pytest.TempPathFactory, suite: str) -> Path:
    from golden_sets import smoke_command  # the golden numbers' run (tests/golden_sets.py)

    out = tmp_path_factory.mktemp(suite) / "store"
    result = run_cli(*smoke_command(suite, out), timeout=1800)
    assert result.returncode == 0, result.stderr
    return out


@pytest.fixture(scope="session")
def arm_pd_smoke(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The store of ``synbench run suites/arm_pd.toml --profile smoke --workers 2`` (12 cells: PD and SAC
    on three Arm3D tasks, 2 seeds; the CI gate's run). Slow tests only: its SAC cells train for about a
    minute on two cores. Read it, never write to it: copy it first."""
    return _smoke_run(tmp_path_factory, "arm_pd")


@pytest.fixture(scope="session")
def arm_pd_controllers(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The store of the arm suite's smoke run with ``--algo pd`` (the 6 PD controller cells of
    :func:`arm_pd_smoke`, same ids; no training, a few seconds). Read it, never write to it."""
    from golden_sets import smoke_command

    out = tmp_path_factory.mktemp("arm_pd_controllers") / "store"
    result = run_cli(*smoke_command("arm_pd", out), "--algo", "pd", timeout=600)
    assert result.returncode == 0, result.stderr
    return out


@pytest.fixture(scope="session")
def locomotion_smoke(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The store of ``synbench run suites/locomotion.toml --profile smoke --workers 2`` (12 cells: SAC and
    TD3 on HalfCheetah, Heavy HalfCheetah and FullCheetah, 2 seeds). Slow tests only; read, never write."""
    return _smoke_run(tmp_path_factory, "locomotion")


def report_json(out: Path, *extra: str) -> dict:
    """``synbench report OUT --format json`` (what ``synbench run --format json`` prints at its end)."""
    result = run_cli("report", str(out), "--format", "json", *extra)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


ARM_PD_SMOKE_GROUP = "arm-pd-smoke-store"
"""The xdist group of the tests that read :func:`arm_pd_smoke_store` (one worker builds it once)."""


@pytest.fixture(scope="session")
def arm_pd_smoke_store(tmp_path_factory) -> Path:
    """A real store: arm_pd's smoke profile, PD and SAC on Arm3D 3-DOF line and 7-DOF circle, 2 seeds.

    Run once per session as a user would (``--workers 2 --tensorboard``), so the tests of the exports, the
    aggregates and the TensorBoard files read one real run. Mark its users with
    ``pytest.mark.xdist_group(ARM_PD_SMOKE_GROUP)``.
    """
    out = tmp_path_factory.mktemp("arm-pd-smoke") / "arm"
    only = "label=Arm3D-3dof-line,Arm3D-7dof-circle"
    ran = run_cli("run", str(REPO / "suites" / "arm_pd.toml"), "--profile", "smoke", "--seeds", "2", "--only",
                  only, "--workers", "2", "--tensorboard", "--out", str(out), "-q")  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    return out
