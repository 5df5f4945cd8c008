"""The golden smoke numbers as each kind of machine computes them, and the command that records a kind's.

A smoke cell's numbers after training follow the float32 kernels that torch (and MKL) pick for the CPU
and the versions of the numeric packages: run for run they are identical on one kind of machine (SB3 with
one torch thread per cell), but an AMD EPYC with torch CPU capability AVX2 trains other policies than the
machine that wrote ``tests/golden/smoke_metrics.json`` (synbench 0.1.0's), e.g. the gait suite's free-gait
SAC cell reads SA 0.7790 at step 200 there and 0.6960 in the legacy file, on both machines every time.

So ``tests/golden/machines/<kind>.json`` holds the legacy file's numbers (same cells, checkpoints and
metric names) as one machine kind computed them, with the kind (:func:`machine_kind`) and the commit that
recorded them. ``tests/test_golden_smoke.py`` holds a run to its own kind's file exactly where there is
one, and otherwise to whichever recorded set it reproduces. Record a kind with

    python tests/golden_sets.py record            # runs the four smoke suites (about 10 min on 2 cores)
    python tests/golden_sets.py record --stores DIR  # or reads DIR/<suite> stores of the same commands

and commit the new file, saying in the commit which machine it was.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
GOLDEN = REPO / "tests" / "golden"
LEGACY = GOLDEN / "smoke_metrics.json"
MACHINES = GOLDEN / "machines"

SMOKE_RUNS = {
    "arm_pd": [],
    "locomotion": [],
    "gait": [],
    "redundancy": ["--seeds", "1"],
}
"""The smoke runs of the golden numbers: ``synbench run suites/<suite>.toml --profile smoke --workers 2``
plus these arguments (what tests/test_golden_smoke.py and its fixtures run)."""

NUMERIC_PACKAGES = ("torch", "numpy", "mujoco", "stable-baselines3", "gymnasium")
"""The packages whose versions enter a machine kind: each can move a trained policy's float32 numbers."""


def smoke_command(suite: str, out: Path) -> list[str]:
    """The ``synbench`` arguments of suite's golden smoke run into ``out``."""
    common = ["--profile", "smoke", "--workers", "2", "--out", str(out), "-q"]
    return ["run", f"suites/{suite}.toml", *common, *SMOKE_RUNS[suite]]


def machine_kind() -> dict[str, str]:
    """What decides a trained smoke cell's numbers here: torch's CPU capability (its vector kernels), the
    CPU vendor (MKL's dispatch) and the numeric packages' versions."""
    import torch

    vendor = "unknown"
    try:
        match = re.search(r"^vendor_id\s*:\s*(\S+)", Path("/proc/cpuinfo").read_text(), re.MULTILINE)
        vendor = match.group(1) if match else vendor
    except OSError:
        pass
    kind = {"torch_cpu_capability": str(torch.backends.cpu.get_cpu_capability()), "cpu_vendor": vendor}
    kind.update({name: metadata.version(name) for name in NUMERIC_PACKAGES})
    return kind


def kind_name(kind: dict[str, str]) -> str:
    """The file stem of a machine kind, e.g. ``AVX2-AuthenticAMD-torch2.13.0+cpu-numpy2.4.6-…``."""
    parts = [kind["torch_cpu_capability"], kind["cpu_vendor"]]
    parts += [f"{name.replace('stable-baselines3', 'sb3')}{kind[name]}" for name in NUMERIC_PACKAGES]
    return re.sub(r"[^A-Za-z0-9.+_-]", "_", "-".join(parts))


def legacy_sets() -> dict[str, dict[str, Any]]:
    """The legacy golden numbers (synbench 0.1.0's machine, kind not recorded): {suite: {cell id: cell}}."""
    return json.loads(LEGACY.read_text())


def recorded_kinds() -> dict[str, dict[str, Any]]:
    """Every recorded machine kind's file: {file stem: {"kind": …, "commit": …, "suites": …}}."""
    return {path.stem: json.loads(path.read_text()) for path in sorted(MACHINES.glob("*.json"))}


def numbers_like(template: dict[str, Any], store_path: Path) -> dict[str, Any]:
    """The cells, checkpoints and metric names of ``template`` (one suite's legacy set), read from a store.

    Flags are the legacy kind (:func:`flagged_without_degenerate`); ``flagged_checkpoints`` counts every
    flag of today's rules, as the store does.
    """
    from synbench.store import Store

    store = Store.open(store_path)
    try:
        stored = {c["id"]: c for c in store.cells()}
        cells = {}
        for cell_id, want in template.items():
            checkpoints = {c["step"]: c for c in store.checkpoints(cell_id)}
            run_metrics = store.run_metrics(cell_id)
            cells[cell_id] = {
                "status": stored[cell_id]["status"],
                "checkpoints": [
                    {
                        "step": c["step"],
                        "window": checkpoints[c["step"]]["window"],
                        "flagged": flagged_without_degenerate(checkpoints[c["step"]]),
                        "metrics": {name: checkpoints[c["step"]]["metrics"][name] for name in c["metrics"]},
                    }
                    for c in want["checkpoints"]
                ],
                "run_metrics": {name: run_metrics[name] for name in want["run_metrics"]},
            }
        return cells
    finally:
        store.close()


def flagged_without_degenerate(checkpoint: dict) -> bool:
    """The flag without the degenerate-rollouts reason, which synbench 0.1.0 did not have.

    Added deliberately after the golden files: PD on the 3-DOF arm drives its rollouts onto one
    trajectory (spread ~1e-14), so its SA is the maximum K − 1 by construction and is now flagged.
    """
    reasons = [r for r in (checkpoint["flag_reason"] or "").split("; ") if r]
    return any(not r.startswith("degenerate") for r in reasons)


def record(stores: Path | None) -> Path:
    """Write ``tests/golden/machines/<this kind>.json`` from the four smoke runs (run now, or read from
    ``stores/<suite>``); returns the file."""
    legacy = legacy_sets()
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True, check=False
    ).stdout.strip()
    suites = {}
    with tempfile.TemporaryDirectory() as scratch:
        for suite in SMOKE_RUNS:
            store = (stores or Path(scratch)) / suite
            if stores is None:
                command = [sys.executable, "-m", "synbench", *smoke_command(suite, store)]
                subprocess.run(command, cwd=REPO, check=True)
            suites[suite] = numbers_like(legacy[suite], store)
    kind = machine_kind()
    MACHINES.mkdir(exist_ok=True)
    path = MACHINES / f"{kind_name(kind)}.json"
    path.write_text(json.dumps({"kind": kind, "commit": commit, "suites": suites}, indent=1) + "\n")
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record", help="record this machine kind's golden smoke numbers")
    rec.add_argument("--stores", type=Path, help="read DIR/<suite> stores of the smoke commands")
    sub.add_parser("kind", help="print this machine's kind and whether it is recorded")
    args = parser.parse_args(argv)
    if args.command == "kind":
        kind = machine_kind()
        print(json.dumps(kind, indent=1))
        print(f"{kind_name(kind)}: {'recorded' if kind_name(kind) in recorded_kinds() else 'not recorded'}")
        return 0
    print(record(args.stores))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
