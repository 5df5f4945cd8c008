"""Bad files, stores and file arguments: one line naming the path and what to do, exit 2, nothing lost.

Every case of the table runs against a copy of one small real store (the fake suite), damaged or not as
the case says, and checks: exit code 2, exactly one line on stderr, that line names the path, no
traceback, and every file under the store directory byte-identical before and after.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import types
from collections.abc import Callable
from pathlib import Path

import pytest
from conftest import FAKE_PLUGIN, REPO, invoke_cli, make_plugin_dist, run_cli

pytestmark = pytest.mark.xdist_group("bad_files")  # one worker builds the module's fixtures once

FAKE_SUITE = REPO / "tests" / "suites" / "fake.toml"
PAGE = 4096


# ------------------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    return make_plugin_dist(
        tmp_path_factory.mktemp("site"),
        "synbench-fakes",
        {"synbench_fakes": FAKE_PLUGIN},
        {"fakes": "synbench_fakes"},
    )


@pytest.fixture(scope="module")
def finished_store(tmp_path_factory, site) -> Path:
    """One finished store of the fake suite (built once per module; each case works on a copy)."""
    out = tmp_path_factory.mktemp("finished") / "store"
    result = run_cli("run", str(FAKE_SUITE), "--out", str(out), "-q", pythonpath=site)
    assert result.returncode == 0, result.stderr
    assert not (out / "synbench.db-wal").exists()
    return out


def hashes(root: Path) -> dict[str, str]:
    """sha256 of every file under ``root`` (and the set of names: a new -wal file shows up too)."""
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def execute_sql(store: Path, sql: str, *args: object) -> None:
    db = sqlite3.connect(store / "synbench.db", isolation_level=None)
    db.execute(sql, args)
    db.close()


def btree_page(store: Path, table: str) -> int:
    """The page number (1-based) of the first leaf page of ``table``."""
    db = sqlite3.connect(f"file:{store / 'synbench.db'}?mode=ro", uri=True)
    root = db.execute("SELECT rootpage FROM sqlite_schema WHERE name = ?", (table,)).fetchone()[0]
    db.close()
    return int(root)


def garble(store: Path, page: int, offset: int = 0, length: int = PAGE, byte: bytes = b"\xff") -> None:
    with open(store / "synbench.db", "r+b") as handle:
        handle.seek((page - 1) * PAGE + offset)
        handle.write(byte * length)


def garble_table(table: str) -> Callable[[Path], None]:
    return lambda store: garble(store, btree_page(store, table), 0, 16)


def set_json(table: str, column: str, value: str, where: str = "1 = 1") -> Callable[[Path], None]:
    return lambda store: execute_sql(store, f"UPDATE {table} SET {column} = ? WHERE {where}", value)


def truncate_db(store: Path) -> None:
    db = store / "synbench.db"
    size = db.stat().st_size
    with open(db, "r+b") as handle:
        handle.truncate(size // 2)


def not_sqlite(store: Path) -> None:
    (store / "synbench.db").write_text("this is not a database\n" * 300)


def db_is_a_directory(store: Path) -> None:
    (store / "synbench.db").unlink()
    (store / "synbench.db").mkdir()


def nothing(store: Path) -> None:
    pass


# Each case: (id, how to damage the store copy, CLI arguments, a fragment the one stderr line must hold).
# {store} is the store copy, {tmp} a scratch directory outside it, {file} a plain file in {tmp}.
CASES: list[tuple[str, Callable[[Path], None], list[str], str]] = [
    # --- run --out that cannot be a results directory
    ("run-out-is-a-file", nothing, ["run", "{suite}", "--out", "{file}", "-q"], "{file}: --out is a file"),
    (
        "run-out-is-a-file-force",
        nothing,
        ["run", "{suite}", "--out", "{file}", "-q", "--force"],
        "{file}: --out is a file",
    ),
    ("run-out-under-a-file", nothing, ["run", "{suite}", "--out", "{file}/sub", "-q"], "which is a file"),
    ("run-out-deep-under-a-file", nothing, ["run", "{suite}", "--out", "{file}/a/b/c", "-q"], "{file}/a/b/c"),
    # --- report --output that cannot be a file
    (
        "report-output-is-a-directory",
        nothing,
        ["report", "{store}", "--output", "{tmp}"],
        "{tmp}: --output is a directory",
    ),
    (
        "report-output-is-the-store",
        nothing,
        ["report", "{store}", "-o", "{store}"],
        "--output is a directory",
    ),
    (
        "report-output-under-a-file",
        nothing,
        ["report", "{store}", "--output", "{file}/x.md"],
        "which is a file",
    ),
    (
        "report-output-full-disk",
        nothing,
        ["report", "{store}", "--format", "md", "--output", "/dev/full"],
        "/dev/full: cannot write (No space left",
    ),
    ("report-output-full-disk-no-format", nothing, ["report", "{store}", "-o", "/dev/full"], "/dev/full"),
    (
        "report-md-suffix-json-format",
        nothing,
        ["report", "{store}", "-o", "{tmp}/x.md", "--format", "json"],
        "{tmp}/x.md: the suffix .md means md",
    ),
    (
        "report-json-suffix-csv-format",
        nothing,
        ["report", "{store}", "-o", "{tmp}/x.json", "-f", "csv"],
        "suffix .json means json",
    ),
    (
        "report-html-suffix-md-format",
        nothing,
        ["report", "{store}", "-o", "{tmp}/x.html", "-f", "md"],
        "suffix .html means html",
    ),
    (
        "report-csv-suffix-rich-format",
        nothing,
        ["report", "{store}", "-o", "{tmp}/x.csv", "-f", "rich"],
        "suffix .csv means csv",
    ),
    # --- report of something that is not a store
    (
        "report-missing-directory",
        nothing,
        ["report", "{tmp}/missing"],
        "{tmp}/missing: not a synbench results directory",
    ),
    ("report-of-a-file", nothing, ["report", "{file}"], "{file}: is a file, not a results directory"),
    (
        "report-db-is-a-directory",
        db_is_a_directory,
        ["report", "{store}"],
        "{store}: not a synbench results directory",
    ),
    (
        "report-db-not-sqlite",
        not_sqlite,
        ["report", "{store}"],
        "{store}/synbench.db: not a readable synbench database",
    ),
    ("run-db-not-sqlite", not_sqlite, ["run", "{suite}", "--out", "{store}", "-q"], "{store}/synbench.db"),
    # --- garbled pages (sqlite3.DatabaseError)
    (
        "report-garbled-header-page",
        lambda s: garble(s, 1, 0, 16),
        ["report", "{store}"],
        "{store}/synbench.db: not a readable",
    ),
    (
        "report-garbled-cells-page",
        garble_table("cells"),
        ["report", "{store}"],
        "{store}/synbench.db: the results database is damaged",
    ),
    (
        "run-quiet-garbled-cells-page",
        garble_table("cells"),
        ["run", "{suite}", "--out", "{store}", "-q"],
        "database is damaged",
    ),
    (
        "run-force-garbled-cells-page",
        garble_table("cells"),
        ["run", "{suite}", "--out", "{store}", "-q", "--force"],
        "database is damaged",
    ),
    (
        "report-garbled-curves-page",
        garble_table("curves"),
        ["report", "{store}", "-f", "json"],
        "database is damaged",
    ),
    (
        "report-garbled-runs-page",
        garble_table("runs"),
        ["report", "{store}", "-f", "md"],
        "{store}/synbench.db",
    ),
    ("report-garbled-meta-page", garble_table("meta"), ["report", "{store}"], "{store}/synbench.db"),
    (
        "run-quiet-garbled-meta-page",
        garble_table("meta"),
        ["run", "{suite}", "--out", "{store}", "-q"],
        "{store}/synbench.db",
    ),
    ("report-truncated-db", truncate_db, ["report", "{store}"], "{store}/synbench.db"),
    # --- the meta table
    (
        "report-schema-version-garbage",
        set_json("meta", "value", "two", "key = 'schema_version'"),
        ["report", "{store}"],
        "schema_version is 'two', not an integer",
    ),
    (
        "report-schema-version-empty",
        set_json("meta", "value", "", "key = 'schema_version'"),
        ["report", "{store}"],
        "not an integer",
    ),
    (
        "run-schema-version-garbage",
        set_json("meta", "value", "2.0x", "key = 'schema_version'"),
        ["run", "{suite}", "--out", "{store}", "-q"],
        "not an integer",
    ),
    (
        "run-force-schema-version-garbage",
        set_json("meta", "value", "x", "key = 'schema_version'"),
        ["run", "{suite}", "--out", "{store}", "-q", "--force"],
        "not an integer",
    ),
    (
        "report-schema-version-future",
        set_json("meta", "value", "99", "key = 'schema_version'"),
        ["report", "{store}"],
        "schema version 99",
    ),
    (
        "report-no-meta-row",
        lambda s: execute_sql(s, "DELETE FROM meta"),
        ["report", "{store}"],
        "schema version None",
    ),
    # --- JSON columns of the runs and cells tables
    (
        "report-suite-json-invalid",
        set_json("runs", "suite_json", "{not json"),
        ["report", "{store}"],
        "runs.suite_json of run 1 is not valid JSON",
    ),
    (
        "report-suite-json-array",
        set_json("runs", "suite_json", "[]"),
        ["report", "{store}"],
        "runs.suite_json of run 1 holds a JSON list",
    ),
    (
        "report-provenance-json-invalid",
        set_json("runs", "provenance_json", "{'python': 3}"),
        ["report", "{store}", "-f", "md"],
        "runs.provenance_json of run 1 is not valid JSON",
    ),
    (
        "report-metric-table-json-invalid",
        set_json("runs", "metric_table_json", '{"run": [}'),
        ["report", "{store}", "-f", "json"],
        "runs.metric_table_json of run 1 is not valid JSON",
    ),
    (
        "report-metric-table-json-number",
        set_json("runs", "metric_table_json", "42"),
        ["report", "{store}"],
        "runs.metric_table_json of run 1 holds a JSON int",
    ),
    (
        "report-agent-params-invalid",
        set_json("cells", "agent_params", "{"),
        ["report", "{store}"],
        "cells.agent_params of cell",
    ),
    (
        "report-spec-json-invalid",
        set_json("cells", "spec_json", "nope"),
        ["report", "{store}", "-f", "csv"],
        "cells.spec_json of cell",
    ),
    (
        "report-curve-invalid",
        set_json("curves", "data_json", "[1, 2"),
        ["report", "{store}", "-f", "json"],
        "curves.data_json of cell",
    ),
    (
        "report-no-run",
        lambda s: execute_sql(s, "DELETE FROM runs"),
        ["report", "{store}"],
        "{store}: the store holds no run yet",
    ),
]


IN_A_FRESH_PROCESS = (
    "run-out-is-a-file",
    "report-output-full-disk",
    "report-garbled-cells-page",
    "run-quiet-garbled-meta-page",
    "report-schema-version-future",
)
"""Cases also run through ``python -m synbench`` (every case runs in-process): the real exit status and
stderr of a fresh interpreter, one of each kind (run, report, a real full device, a garbled page)."""


def _prepared(damage, args, finished_store, tmp_path) -> tuple[Path, Path, dict[str, str], list[str]]:
    """A damaged copy of the store, a scratch directory holding one file, and the case's argv."""
    store = tmp_path / "store"
    shutil.copytree(finished_store, store)
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    afile = scratch / "a-file"
    afile.write_text("not a directory\n")
    damage(store)
    names = {"store": str(store), "tmp": str(scratch), "file": str(afile), "suite": str(FAKE_SUITE)}
    return store, scratch, names, [a.format(**names) for a in args]


def _assert_refused(code, out, err, fragment, names, scratch) -> None:
    lines = err.splitlines()
    assert code == 2, (out, err)
    assert "Traceback" not in out + err
    assert len(lines) == 1, err
    assert fragment.format(**names) in lines[0], lines[0]
    assert lines[0].startswith("error: ")
    assert not (scratch / "x.md").exists() and not (scratch / "x.json").exists()
    assert sorted(p.name for p in scratch.iterdir()) == ["a-file"]


@pytest.mark.parametrize(("damage", "args", "fragment"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_a_bad_file_or_store_is_one_line_and_exit_2_and_nothing_changes(
    damage, args, fragment, finished_store, plugins_on_path, tmp_path, capsys
):
    from synbench.cli import main

    store, scratch, names, argv = _prepared(damage, args, finished_store, tmp_path)
    before = hashes(store)
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    captured = capsys.readouterr()
    _assert_refused(exit_info.value.code, captured.out, captured.err, fragment, names, scratch)
    assert hashes(store) == before


@pytest.mark.parametrize(
    ("damage", "args", "fragment"),
    [c[1:] for c in CASES if c[0] in IN_A_FRESH_PROCESS],
    ids=[c[0] for c in CASES if c[0] in IN_A_FRESH_PROCESS],
)
def test_a_bad_file_or_store_is_one_line_and_exit_2_in_a_fresh_process(
    damage, args, fragment, finished_store, site, tmp_path
):
    store, scratch, names, argv = _prepared(damage, args, finished_store, tmp_path)
    before = hashes(store)
    result = run_cli(*argv, pythonpath=site)
    _assert_refused(result.returncode, result.stdout, result.stderr, fragment, names, scratch)
    assert hashes(store) == before


def test_the_table_is_at_least_thirty_cases():
    assert len(CASES) >= 30
    assert set(IN_A_FRESH_PROCESS) <= {c[0] for c in CASES}


# ------------------------------------------------------------------ in-process: full disk, read-only
def call_main(argv: list[str], capsys) -> tuple[int, str]:
    from synbench.cli import main

    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    return int(exit_info.value.code or 0), capsys.readouterr().err


@pytest.fixture
def plugins_on_path(site, monkeypatch):
    import importlib

    from synbench import plugins

    monkeypatch.syspath_prepend(str(site))
    importlib.invalidate_caches()
    plugins._CACHED = None
    monkeypatch.setenv("COLUMNS", "300")
    yield
    plugins._CACHED = None


def _raise(error: int) -> Callable[..., None]:
    def fail(*args: object, **kwargs: object) -> None:
        raise OSError(error, os.strerror(error))

    return fail


@pytest.mark.parametrize(
    ("error", "fragment"),
    [(errno.ENOSPC, "No space left on device"), (errno.EROFS, "read-only"), (errno.EACCES, "no permission")],
)
def test_report_output_on_a_full_or_read_only_disk_is_one_line(
    error, fragment, finished_store, plugins_on_path, tmp_path, monkeypatch, capsys
):
    import synbench.store

    store = tmp_path / "store"
    shutil.copytree(finished_store, store)
    before = hashes(store)
    target = tmp_path / "out" / "report.md"
    target.parent.mkdir()
    if error == errno.ENOSPC:  # the write itself fails (the temp file exists): it must not stay behind

        class Full:
            def __init__(self, fd, *args, **kwargs):
                self.handle = open(fd, "w", closefd=True)  # noqa: SIM115

            def __enter__(self):
                return self

            def __exit__(self, *exc):
                self.handle.close()

            def fileno(self):
                return self.handle.fileno()

            def write(self, text):
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        monkeypatch.setattr(synbench.store.files.os, "fdopen", Full)
    else:  # the directory refuses the temp file
        monkeypatch.setattr(synbench.store.files.tempfile, "mkstemp", _raise(error))
    code, err = call_main(["report", str(store), "--output", str(target)], capsys)
    assert code == 2, err
    assert len(err.splitlines()) == 1 and str(target) in err and fragment in err, err
    assert "Traceback" not in err
    assert list(target.parent.iterdir()) == []  # no temp file left behind
    assert hashes(store) == before


@pytest.mark.parametrize("ro", [True, False], ids=["read-only-fs", "no-permission"])
def test_run_out_in_an_unwritable_directory_is_one_line(ro, plugins_on_path, tmp_path, monkeypatch, capsys):
    import synbench.store

    parent = tmp_path / "media"
    parent.mkdir()
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if Path(p) == parent else real_access(p, mode))
    monkeypatch.setattr(synbench.store.files, "_read_only_fs", lambda p: ro)
    out = parent / "results"
    code, err = call_main(["run", str(FAKE_SUITE), "--out", str(out), "-q"], capsys)
    assert code == 2, err
    assert len(err.splitlines()) == 1 and str(out) in err, err
    assert ("read-only" in err) == ro and "choose another --out" in err
    assert list(parent.iterdir()) == []


def test_a_full_disk_while_recording_the_run_is_one_line(plugins_on_path, tmp_path, monkeypatch, capsys):
    import synbench.store

    monkeypatch.setattr(synbench.store.files.tempfile, "mkstemp", _raise(errno.ENOSPC))  # suite.json
    out = tmp_path / "results"
    code, err = call_main(["run", str(FAKE_SUITE), "--out", str(out), "-q"], capsys)
    assert code == 2, err
    assert len(err.splitlines()) == 1 and str(out / "suite.json") in err and "No space left" in err, err


# --------------------------------------------------------------------------------- read-only stores
@pytest.mark.parametrize(
    "formats",
    [
        pytest.param(("md", "json", "csv"), id="tables"),
        # the slow set (CI's second step): the HTML report draws every figure (about 8 s on two cores)
        pytest.param(("html",), id="html", marks=pytest.mark.slow),
    ],
)
def test_a_read_only_store_is_reported_and_left_byte_identical(
    finished_store, plugins_on_path, tmp_path, formats
):
    store = tmp_path / "store"
    shutil.copytree(finished_store, store)
    before = hashes(store)
    for path in [*store.rglob("*"), store]:
        path.chmod(0o555 if path.is_dir() else 0o444)
    try:
        for fmt in formats:
            result = invoke_cli("report", str(store), "--format", fmt)
            assert result.returncode == 0, result.stderr
            if fmt == "json":
                assert json.loads(result.stdout)["cells"]
    finally:
        for path in [store, *store.rglob("*")]:
            path.chmod(0o755 if path.is_dir() else 0o644)
    assert hashes(store) == before  # no -wal, no -shm, not a byte changed


def test_store_open_never_writes_and_never_sets_the_journal_mode(finished_store, tmp_path, monkeypatch):
    from synbench.leaderboard import build_report
    from synbench.store import Store

    store = tmp_path / "store"
    shutil.copytree(finished_store, store)
    before = hashes(store)
    opened = Store.open(store)
    assert opened.read_only and "mode=ro" in opened._reader_uri()
    build_report(opened)
    with pytest.raises(sqlite3.OperationalError, match="readonly"):
        opened.connection.execute("INSERT INTO meta VALUES ('x', 'y')")
    opened.close()
    assert hashes(store) == before
    statements: list[str] = []
    real_connect = sqlite3.connect

    def spy(*args, **kwargs):
        connection = real_connect(*args, **kwargs)
        connection.set_trace_callback(statements.append)
        return connection

    monkeypatch.setattr(sqlite3, "connect", spy)
    Store.open(store).close()
    assert statements and not [s for s in statements if "journal_mode" in s]


def test_a_store_in_an_unwritable_directory_opens_immutable(finished_store, tmp_path, monkeypatch):
    import synbench.store
    from synbench.store import Store

    store = tmp_path / "store"
    shutil.copytree(finished_store, store)
    writer = Store.create(store)  # a live writer: -wal and -shm exist, readers go through them
    writer.connection.execute("INSERT INTO meta VALUES ('live', 'yes')")
    assert (store / "synbench.db-wal").exists()
    reader = Store.open(store)
    assert "immutable" not in reader._reader_uri()
    assert reader.connection.execute("SELECT value FROM meta WHERE key = 'live'").fetchone() == ("yes",)
    reader.close()
    writer.close()
    assert not (store / "synbench.db-wal").exists()
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode: False if Path(p) == store else real_access(p, mode))
    reader = Store.open(store)
    assert reader._reader_uri().endswith("?mode=ro&immutable=1")
    assert reader.latest_run()["cells"]
    reader.close()
    assert not (store / "synbench.db-wal").exists() and not (store / "synbench.db-shm").exists()
    # an unmerged -wal in a read-only directory cannot be read: said so, rather than silently ignored
    (store / "synbench.db-wal").write_bytes(b"\0" * 64)
    with pytest.raises(synbench.store.StoreError, match="read-only; copy the directory"):
        Store.open(store)


# --------------------------------------------------------------------------------------------- umask
@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_written_files_honour_the_umask(umask, mode, finished_store, site, tmp_path):
    store = tmp_path / "store"
    shutil.copytree(finished_store, store)
    script = f"""
import os, sys
os.umask({umask})
import numpy as np
from pathlib import Path
from synbench.rollout import RolloutBatch
from synbench.store import atomic_write_text
atomic_write_text(Path(sys.argv[1]) / "a.txt", "x")
z = np.zeros((1, 2, 1))
batch = RolloutBatch(dt=0.1, action=z, ctrl=z, actuator_force=z, actuator_velocity=z, work=z[..., 0],
                     qpos=np.zeros((1, 3, 1)), forward_velocity=z[..., 0], reward=z[..., 0])
batch.save(Path(sys.argv[1]) / "r.npz")
from synbench.cli import main
main(["report", sys.argv[2], "-o", str(Path(sys.argv[1]) / "report.md")])
"""
    env = {**os.environ, "PYTHONPATH": str(site)}
    result = subprocess.run(
        [sys.executable, "-c", script, str(tmp_path), str(store)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    for name in ("a.txt", "r.npz", "report.md"):
        assert (tmp_path / name).stat().st_mode & 0o777 == mode, name


def test_a_run_writes_its_files_with_the_umask(site, tmp_path):
    out = tmp_path / "results"
    result = subprocess.run(
        ["bash", "-c", f'umask 002 && exec "$0" -m synbench run {FAKE_SUITE} --out {out} -q', sys.executable],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(site)},
        check=False,
    )
    assert result.returncode == 0, result.stderr
    modes = {
        p.name: p.stat().st_mode & 0o777
        for p in out.rglob("*")
        if p.is_file() and p.suffix in (".npz", ".json")
    }
    assert modes and set(modes.values()) == {0o664}, modes


# --------------------------------------------------------------------------- report format inference
@pytest.mark.parametrize(
    ("name", "fmt", "check"),
    [
        ("x.md", "md", lambda t: t.lstrip().startswith("#") and "─" not in t and "│" not in t),
        ("x.json", "json", lambda t: json.loads(t)["schema"] == "synbench.report"),
        ("x.csv", "csv", lambda t: t.splitlines()[0].count(",") > 3),
        ("x.html", "html", lambda t: "<html" in t.lower()),
        ("x.txt", "rich", lambda t: "─" in t or "━" in t),
    ],
)
def test_report_output_takes_its_format_from_the_suffix(
    name, fmt, check, finished_store, plugins_on_path, tmp_path
):
    target = tmp_path / name
    result = invoke_cli("report", str(finished_store), "--output", str(target))
    assert result.returncode == 0, result.stderr
    assert result.stderr.strip() == f"wrote {fmt} report to {target}"
    assert check(target.read_text(encoding="utf-8"))


def test_a_matching_format_and_an_unknown_suffix_are_accepted(finished_store, plugins_on_path, tmp_path):
    result = invoke_cli("report", str(finished_store), "-o", str(tmp_path / "r.csv"), "-f", "csv-studies")
    assert result.returncode == 0 and result.stderr.strip().startswith("wrote csv-studies report to")
    result = invoke_cli("report", str(finished_store), "-o", str(tmp_path / "r.out"), "-f", "md")
    assert result.returncode == 0 and (tmp_path / "r.out").read_text().lstrip().startswith("#")


# ------------------------------------------------------------------------------------ broken plugins
BROKEN = "raise RuntimeError('the plugin could not start')\n"


@pytest.mark.parametrize("command", ["validate", "run"])
def test_run_and_validate_warn_about_each_broken_plugin_and_go_on(command, site, tmp_path):
    broken = make_plugin_dist(
        tmp_path / "broken", "synbench-broken", {"synbench_broken": BROKEN}, {"broken": "synbench_broken"}
    )
    args = [command, str(FAKE_SUITE)] + (["--out", str(tmp_path / "out"), "-q"] if command == "run" else [])
    result = run_cli(*args, pythonpath=Path(f"{broken}{os.pathsep}{site}"))
    assert result.returncode == 0, result.stderr
    warnings = [line for line in result.stderr.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1, result.stderr
    assert "plugin 'broken' is broken" in warnings[0] and "the plugin could not start" in warnings[0]
    assert "see `synbench plugins`" in warnings[0]


# ----------------------------------------------------------------------------------------- Ray tasks
class FakeRay(types.ModuleType):
    """Just enough of ``ray`` for the executor: tasks never finish until they are cancelled."""

    def __init__(self) -> None:
        super().__init__("ray")
        self.initialized = False
        self.cancelled: list[tuple[int, bool]] = []
        self.shutdowns = 0
        self.submitted = 0

    def is_initialized(self) -> bool:
        return self.initialized

    def init(self, **kwargs: object) -> None:
        self.initialized = True

    def shutdown(self) -> None:
        self.initialized = False
        self.shutdowns += 1

    def remote(self, **kwargs: object):
        ray = self

        class Remote:
            def __init__(self, function):
                self.function = function

            def remote(self, item):
                ray.submitted += 1
                return item

        return Remote

    def wait(self, pending, num_returns=1):
        if pending and pending[0] == "done":
            return pending[:1], pending[1:]
        raise KeyboardInterrupt

    def get(self, ref):
        return ref

    def cancel(self, ref, force=False):
        self.cancelled.append((ref, force))


@pytest.mark.parametrize("already_running", [False, True])
def test_ray_tasks_are_cancelled_on_interrupt_and_a_started_ray_is_shut_down(already_running, monkeypatch):
    from synbench.execution.ray_executor import RayExecutor

    ray = FakeRay()
    ray.initialized = already_running
    monkeypatch.setitem(sys.modules, "ray", ray)
    results = RayExecutor().map(lambda x: x, ["done", 1, 2, 3], workers=3)
    assert next(results) == "done"
    with pytest.raises(KeyboardInterrupt):
        next(results)
    assert sorted(ray.cancelled) == [(1, True), (2, True), (3, True)]
    assert ray.shutdowns == (0 if already_running else 1)


def test_stop_all_cancels_the_tasks_of_a_map_in_flight(monkeypatch):
    from synbench.execution import executors
    from synbench.execution.ray_executor import RayExecutor

    ray = FakeRay()
    ray.wait = lambda pending, num_returns=1: (executors.stop_all(), (pending[:1], pending[1:]))[1]
    monkeypatch.setitem(sys.modules, "ray", ray)
    results = RayExecutor().map(lambda x: x, [1, 2], workers=2)
    assert next(results) == 1  # stop_all ran inside wait, as the CLI's SIGTERM handler would
    assert sorted(ray.cancelled) == [(1, True), (2, True)] and ray.shutdowns == 1
    results.close()
    assert ray.shutdowns == 1 and not executors._STOPPERS
