"""A corpus of bad suite files and arguments: each is refused with one line, exit code 2, nothing written.

Every case goes through ``synbench validate FILE`` (or, for ``run``-only arguments, ``synbench run``) in
this process; a sample also goes through ``synbench run FILE --out DIR`` in a subprocess, against a store
a valid run of the same base suite wrote first, whose files must be byte-identical afterwards (and a fresh
``--out`` directory must not be created). Bounds and categories: docs/suites.md, "What synbench refuses".
"""

from __future__ import annotations

import importlib
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from conftest import FAKE_PLUGIN, make_plugin_dist, run_cli

pytestmark = pytest.mark.xdist_group("bad_suites")  # one worker builds the module's fixtures once

AGENT = '[[agents]]\nname = "fake"\nlabel = "F3"\n'
ALGO = "[algorithms.fake-algo]\n"
TRAINING = "[training]\nsteps = 300\ncheckpoints = 3\n"
EVALUATION = "[evaluation]\nrollouts = 4\nsteps = 80\n"
PROFILES = "[profiles.smoke]\nseeds = 1\ntraining = { steps = 100 }\n"


def suite(
    top: str = "seeds = 2\n",
    meta: str = '[suite]\nname = "strict"\n',
    agents: str = AGENT,
    algorithms: str = ALGO,
    training: str = TRAINING,
    evaluation: str = EVALUATION,
    profiles: str = PROFILES,
) -> str:
    """The valid base suite over the fake plugin, with some of its tables replaced."""
    return "\n".join([top, meta, agents, algorithms, training, evaluation, profiles])


def replaced(old: str, new: str) -> str:
    """The base suite with one piece of its text replaced."""
    text = suite()
    assert old in text, old
    return text.replace(old, new, 1)


@dataclass(frozen=True)
class Bad:
    """One bad input: the file's text (``None``: no file), extra arguments, what the message names."""

    text: str | bytes | None
    fragments: tuple[str, ...]
    args: tuple[str, ...] = ()
    command: str = "validate"
    capped: bool = False


def bad(text: str | bytes | None, *fragments: str, args: tuple[str, ...] = (), **kw: object) -> Bad:
    return Bad(text, fragments, args, **kw)  # type: ignore[arg-type]


DEEP_TABLES = "[suite]\nname = 'x'\n" + "x = " + "{ a = " * 3000 + "1" + " }" * 3000 + "\n"
DEEP_ARRAYS = "seeds = " + "[" * 3000 + "1" + "]" * 3000 + "\n"
DEEP_40 = "[[agents]]\nname = 'fake'\nparams = { p = " + "[" * 40 + "1" + "]" * 40 + " }\n"
MANY_KEYS = suite(top="seeds = 2\n" + "".join(f"unknown_{i} = {i}\n" for i in range(3000)))
LONG_LABEL = "L" * 101

CASES: dict[str, Bad] = {
    # ---- the file itself
    "file-missing": bad(None, "no such suite file"),
    "file-toml-syntax": bad(suite() + "steps = = 3\n", "TOML syntax error"),
    "file-not-utf8": bad(suite().encode() + b"\n# \xff\xfe\n", "not a UTF-8 text file"),
    # the line and key path where the nesting starts, even where the parser itself ran out of recursion
    "file-tables-nested-3000-deep": bad(DEEP_TABLES, "line 3: suite.x: tables or arrays nested more than 32"),
    "file-arrays-nested-3000-deep": bad(DEEP_ARRAYS, "line 1: seeds: tables or arrays nested more than 32"),
    "file-nested-40-deep": bad(DEEP_40, "line 3: agents[0].params: tables or arrays nested", "at most 32"),
    "file-3000-unknown-keys": bad(MANY_KEYS, "unknown_0: unknown key", "… and 2990 more", capped=True),
    "file-profile-key": bad("profile = 'smoke'\n" + suite(), "profile: unknown key"),
    # ---- unknown keys, at every level
    "unknown-top-level": bad(suite(top="seeds = 2\nbogus = 1\n"), "bogus: unknown key"),
    "unknown-suite": bad(suite(meta='[suite]\nname = "strict"\nnam = "x"\n'), "suite.nam: unknown key"),
    "unknown-agents": bad(suite(agents=AGENT + "parms = {}\n"), "agents[0].parms: unknown key"),
    "unknown-algorithms": bad(
        suite(algorithms=ALGO + "hyperparams = {}\n"), "algorithms.fake-algo.hyperparams: unknown key"
    ),
    "unknown-training": bad(suite(training=TRAINING + "stpes = 3\n"), "training.stpes: unknown key"),
    "unknown-evaluation": bad(suite(evaluation=EVALUATION + "rolouts = 3\n"), "evaluation.rolouts"),
    "unknown-evaluation-window": bad(
        suite(evaluation=EVALUATION + "window = { begin = 3 }\n"), "evaluation.window.begin: unknown key"
    ),
    "unknown-sweep": bad(
        suite(agents=AGENT + "sweep = { param = 'joints', values = [2], step = 1 }\n"),
        "agents[0].sweep.step: unknown key",
    ),
    "unknown-agent-training": bad(
        suite(agents=AGENT + "training = { stpes = 3 }\n"), "agents[0].training.stpes: unknown key"
    ),
    "unknown-profile-key": bad(
        suite(profiles="[profiles.smoke]\ntrainin = {}\n"), "profiles.smoke.trainin: unknown key"
    ),
    "unknown-profile-training-unselected": bad(
        suite(profiles="[profiles.smoke]\ntraining = { stpes = 100 }\n"),
        "profiles.smoke.training.stpes: unknown key",
    ),
    "unknown-profile-training-selected": bad(
        suite(profiles="[profiles.smoke]\ntraining = { stpes = 100 }\n"),
        "profiles.smoke.training.stpes: unknown key",
        args=("--profile", "smoke"),
    ),
    "unknown-profile-evaluation": bad(
        suite(profiles="[profiles.quick]\nevaluation = { rolouts = 3 }\n"),
        "profiles.quick.evaluation.rolouts: unknown key",
    ),
    "unknown-profile-agents-training": bad(
        suite(profiles="[profiles.smoke]\nagents_training.F3 = { stpes = 3 }\n"),
        "profiles.smoke.agents_training.F3.stpes: unknown key",
    ),
    # ---- missing required keys
    "missing-suite": bad(suite(meta=""), "suite: required key is missing"),
    "missing-suite-name": bad(suite(meta="[suite]\n"), "suite.name: required key is missing"),
    "missing-agents": bad(suite(agents=""), "agents: required key is missing"),
    "missing-algorithms": bad(suite(algorithms=""), "algorithms: required key is missing"),
    "missing-training": bad(suite(training=""), "the suite has no [training] table, but algorithm"),
    "missing-training-steps": bad(
        suite(training="[training]\ncheckpoints = 3\n"), "training.steps: required"
    ),
    # ---- wrong types of top-level keys and tables
    "type-seeds-bool": bad(suite(top="seeds = true\n"), "seeds: must be a positive count", "True"),
    "type-seeds-string": bad(suite(top="seeds = '3'\n"), "seeds: must be", "'3'"),
    "type-seeds-float": bad(suite(top="seeds = 2.0\n"), "seeds: must be", "2.0"),
    "type-seeds-list-of-bool": bad(suite(top="seeds = [1, true]\n"), "seeds: must be", "True"),
    "type-metrics": bad(suite(top="seeds = 2\nmetrics = 'all'\n"), "metrics: Input should be a valid list"),
    "type-agents": bad(suite(agents="", top="agents = 'fake'\n"), "agents: Input should be a valid list"),
    "type-algorithms": bad(
        suite(algorithms="", top="algorithms = ['fake-algo']\n"), "algorithms: Input should be a valid dict"
    ),
    "type-training": bad(suite(training="", top="training = 300\n"), "training: Input should be"),
    "type-evaluation": bad(suite(evaluation="", top="evaluation = 1\n"), "evaluation: Input should be"),
    "type-suite-name": bad(suite(meta="[suite]\nname = 5\n"), "suite.name: Input should be a valid string"),
    "type-suite-description": bad(
        suite(meta='[suite]\nname = "strict"\ndescription = 3\n'), "suite.description: Input should be"
    ),
    "type-check": bad(suite(top="seeds = 2\ncheck = 1\n"), "check: Input should be a valid dict"),
    "type-profiles": bad(suite(profiles="", top="profiles = 1\n"), "profiles: must be a table"),
    "type-profile": bad(suite(profiles="[profiles]\nsmoke = 3\n"), "profiles.smoke: Input should be"),
    # ---- wrong types in [training]
    "type-training-steps-string": bad(replaced("steps = 300", 'steps = "10"'), "training.steps", "'10'"),
    "type-training-steps-float": bad(replaced("steps = 300", "steps = 300.0"), "training.steps", "300.0"),
    "type-training-checkpoints-bool": bad(
        replaced("checkpoints = 3", "checkpoints = true"), "training.checkpoints"
    ),
    "type-training-checkpoint-every": bad(
        suite(training='[training]\nsteps = 300\ncheckpoint_every = "100"\n'), "training.checkpoint_every"
    ),
    "type-training-device": bad(suite(training=TRAINING + "device = 0\n"), "training.device"),
    # ---- wrong types in [evaluation]
    "type-evaluation-rollouts-float": bad(replaced("rollouts = 4", "rollouts = 2.0"), "evaluation.rollouts"),
    "type-evaluation-steps-string": bad(replaced("steps = 80", 'steps = "80"'), "evaluation.steps", "'80'"),
    "type-evaluation-components": bad(
        suite(evaluation=EVALUATION + "components = true\n"), "evaluation.components"
    ),
    "type-evaluation-variant": bad(suite(evaluation=EVALUATION + "variant = 1\n"), "evaluation.variant"),
    "type-evaluation-rule": bad(
        suite(evaluation=EVALUATION + "rule = 'simps'\n"), "evaluation.rule", "simpson"
    ),
    "type-evaluation-signal": bad(suite(evaluation=EVALUATION + "signal = true\n"), "evaluation.signal"),
    "type-evaluation-align": bad(suite(evaluation=EVALUATION + "align = 0\n"), "evaluation.align"),
    "type-evaluation-window": bad(suite(evaluation=EVALUATION + "window = 'peak'\n"), "evaluation.window"),
    "type-evaluation-static-distance": bad(
        suite(evaluation=EVALUATION + "static_distance = '1'\n"), "evaluation.static_distance"
    ),
    "type-evaluation-static-signal-std": bad(
        suite(evaluation=EVALUATION + "static_signal_std = true\n"), "evaluation.static_signal_std"
    ),
    "type-evaluation-exclude-flagged-int": bad(
        suite(evaluation=EVALUATION + "exclude_flagged = 1\n"), "evaluation.exclude_flagged", "valid boolean"
    ),
    "type-evaluation-energy-measure": bad(
        suite(evaluation=EVALUATION + "energy_measure = 'joules'\n"),
        "evaluation.energy_measure",
        "energy_ref",
    ),
    "type-evaluation-seed": bad(suite(evaluation=EVALUATION + "seed = '7'\n"), "evaluation.seed"),
    "type-evaluation-degenerate-spread": bad(
        suite(evaluation=EVALUATION + "degenerate_spread = false\n"), "evaluation.degenerate_spread"
    ),
    # ---- wrong types in [[agents]]
    "type-agent-name": bad(
        suite(agents="[[agents]]\nname = 3\n"), "agents[0].name: Input should be a valid string"
    ),
    "type-agent-label": bad(suite(agents="[[agents]]\nname = 'fake'\nlabel = 3\n"), "agents[0].label"),
    "type-agent-params": bad(suite(agents=AGENT + "params = 'joints=3'\n"), "agents[0].params"),
    "type-agent-sweep": bad(suite(agents=AGENT + "sweep = 'joints'\n"), "agents[0].sweep"),
    # ---- out of range
    "range-seeds-zero": bad(suite(top="seeds = 0\n"), "seeds: must be a positive count up to 10000"),
    "range-seeds-huge-count": bad(suite(top="seeds = 100000000\n"), "seeds:", "100000000"),
    "range-seeds-negative": bad(suite(top="seeds = [-1]\n"), "seeds:", "in [0, 2147483647]", "-1"),
    "range-seeds-1e23": bad(suite(top="seeds = [100000000000000000000000]\n"), "seeds:", "2147483647"),
    "range-seeds-repeated": bad(suite(top="seeds = [1, 1]\n"), "seeds: a seed list must be without repeats"),
    "range-seeds-empty": bad(suite(top="seeds = []\n"), "seeds:", "non-empty"),
    "range-seeds-env-seed-overflow": bad(suite(top="seeds = [5000000]\n"), "seeds: seed 5000000", "numpy"),
    "range-evaluation-seed-negative": bad(
        suite(evaluation=EVALUATION + "seed = -1\n"),
        "evaluation.seed: Input should be greater than or equal to 0",
    ),
    "range-evaluation-seed-1e23": bad(
        suite(evaluation=EVALUATION + "seed = 100000000000000000000000\n"), "evaluation.seed", "2147483647"
    ),
    "range-training-steps-negative": bad(
        replaced("steps = 300", "steps = -1"), "training.steps: Input should be greater than or equal to 0"
    ),
    "range-training-steps-zero-for-a-learner": bad(
        suite(training="[training]\nsteps = 0\n"), "training.steps: 0 (no training), but algorithm"
    ),
    "range-training-steps-huge": bad(
        replaced("steps = 300", "steps = 10_000_000_000"),
        "training.steps: Input should be less than or equal to 1000000000",
    ),
    "range-training-checkpoints-huge": bad(
        replaced("checkpoints = 3", "checkpoints = 5000"), "training.checkpoints", "1000"
    ),
    "range-training-checkpoint-every-too-many": bad(
        suite(training="[training]\nsteps = 1_000_000\ncheckpoint_every = 10\n"),
        "training: checkpoint_every (10) gives 100,000 checkpoints",
    ),
    "range-training-checkpoint-every-over-budget": bad(
        suite(training="[training]\nsteps = 300\ncheckpoint_every = 500\n"),
        "training: checkpoint_every (500) exceeds",
    ),
    "range-training-two-schedules": bad(
        suite(training=TRAINING + "checkpoint_every = 100\n"),
        "training: give either 'checkpoints' or 'checkpoint_every'",
    ),
    "range-training-device-bogus": bad(
        suite(training=TRAINING + "device = 'bogus:0'\n"),
        "training.device: 'bogus:0' is not a torch device",
        "cuda:N",
    ),
    "range-agent-training-device": bad(
        suite(agents=AGENT + "training = { device = 'gpu' }\n"), "agents[0].training.device", "'gpu'"
    ),
    "range-evaluation-rollouts-one": bad(
        replaced("rollouts = 4", "rollouts = 1"), "evaluation.rollouts", "2"
    ),
    "range-evaluation-rollouts-huge": bad(
        replaced("rollouts = 4", "rollouts = 5000"), "evaluation.rollouts", "1000"
    ),
    "range-evaluation-steps-huge": bad(
        replaced("steps = 80", "steps = 1_000_000"), "evaluation.steps", "100000"
    ),
    "range-evaluation-rollout-steps": bad(
        replaced("rollouts = 4\nsteps = 80", "rollouts = 1000\nsteps = 100_000"),
        "evaluation: rollouts × steps",
    ),
    "range-evaluation-components": bad(
        suite(evaluation=EVALUATION + "components = 9\n"),
        "evaluation: components (9) cannot exceed rollouts (4)",
    ),
    "range-evaluation-static-distance": bad(
        suite(evaluation=EVALUATION + "static_distance = -1\n"), "evaluation.static_distance"
    ),
    "range-evaluation-window-start": bad(
        suite(evaluation=EVALUATION + "window = { start = -1 }\n"), "evaluation.window.start"
    ),
    "range-evaluation-window-beyond-steps": bad(
        suite(evaluation=EVALUATION + "window = { start = 100 }\n"),
        "agents[0]",
        "synergy window starts at step 100",
    ),
    "range-label-too-long": bad(
        suite(agents=f"[[agents]]\nname = 'fake'\nlabel = '{LONG_LABEL}'\n"), "agents[0].label", "at most 100"
    ),
    "range-label-empty": bad(suite(agents="[[agents]]\nname = 'fake'\nlabel = ''\n"), "agents[0].label"),
    "range-suite-name-path": bad(
        suite(meta='[suite]\nname = "../x"\n'), "suite.name", "not a valid suite name"
    ),
    "range-sweep-no-values": bad(
        suite(agents=AGENT + "sweep = { param = 'joints', values = [] }\n"), "agents[0].sweep.values"
    ),
    "range-too-many-cells": bad(
        suite(
            top="seeds = 100\n",
            agents=AGENT + f"sweep = {{ param = 'joints', values = {list(range(1, 2001))} }}\n",
        ),
        "200,000 cells",
        "100,000",
    ),
    # ---- unknown names
    "name-unknown-agent": bad(
        suite(agents="[[agents]]\nname = 'fak'\n"), "agents[0].name", "Unknown agent 'fak'"
    ),
    "name-unknown-algorithm": bad(
        suite(algorithms="[algorithms.fake-alg]\n"), "algorithms.fake-alg", "Did you mean 'fake-algo'?"
    ),
    "name-unknown-metric": bad(
        suite(top="seeds = 2\nmetrics = ['nope']\n"), "metrics[0]", "Unknown metric 'nope'"
    ),
    "name-unknown-profile": bad(
        suite(), "unknown profile 'smok'", "Did you mean 'smoke'?", args=("--profile", "smok")
    ),
    "name-unknown-algo-option": bad(
        suite(), "--algo nope", "Unknown algorithm 'nope'", args=("--algo", "nope"), command="run"
    ),
    "name-unlisted-algo-option": bad(
        suite(), "--algo sac", "not listed", args=("--algo", "sac"), command="run"
    ),
    "name-profile-unlisted-algorithm": bad(
        suite(profiles="[profiles.smoke]\nalgorithms.sac.hyperparameters = {}\n"),
        "profiles.smoke.algorithms.sac",
    ),
    "name-profile-agents-training-nobody": bad(
        suite(profiles="[profiles.smoke]\nagents_training.nobody = { steps = 3 }\n"),
        "profiles.smoke.agents_training.nobody",
        "F3",
    ),
    # ---- command-line options of run
    "option-seeds-zero": bad(suite(), "--seeds", "positive count", args=("--seeds", "0"), command="run"),
    "option-seeds-huge": bad(
        suite(), "--seeds", "100000000", "10000", args=("--seeds", "100000000"), command="run"
    ),
    # ---- sweeps
    "sweep-unknown-param": bad(
        suite(agents=AGENT + "sweep = { param = 'joint', values = [2] }\n"),
        "agents[0]",
        "unknown parameter 'joint'",
    ),
    "sweep-value-out-of-range": bad(
        suite(agents=AGENT + "sweep = { param = 'joints', values = [2, 99] }\n"), "agents[0]", "joints", "99"
    ),
    "sweep-repeated-value": bad(
        suite(agents="[[agents]]\nname = 'fake'\nsweep = { param = 'joints', values = [2, 2] }\n"),
        "agents[0].sweep.values: values[1] = 2 repeats values[0] = 2: both would be the same configuration",
    ),
    "sweep-repeated-value-as-a-float": bad(
        suite(agents="[[agents]]\nname = 'fake'\nsweep = { param = 'joints', values = [2, 3, 2.0] }\n"),
        "agents[0].sweep.values: values[2] = 2.0 repeats values[0] = 2",
    ),
    # ---- agent parameters and hyperparameters
    "param-out-of-range": bad(
        suite(agents=AGENT + "params = { joints = 0 }\n"), "agents[0]", "joints", ">= 1"
    ),
    "param-unknown": bad(
        suite(agents=AGENT + "params = { joint = 3 }\n"), "agents[0]", "unknown parameter 'joint'"
    ),
    "param-wrong-type": bad(suite(agents=AGENT + "params = { joints = '3' }\n"), "agents[0]", "joints"),
    "hyper-out-of-range": bad(
        suite(algorithms=ALGO + "hyperparameters = { amplitude = -1 }\n"),
        "algorithms.fake-algo.hyperparameters",
        "amplitude",
    ),
    "hyper-unknown": bad(
        suite(algorithms=ALGO + "hyperparameters = { amp = 1 }\n"),
        "algorithms.fake-algo.hyperparameters",
        "amp",
    ),
    "hyper-sac-buffer-size-1e12": bad(
        suite(algorithms="[algorithms.sac]\nhyperparameters = { buffer_size = 1e12 }\n"),
        "algorithms.sac.hyperparameters",
        "buffer_size",
        "100000000",
    ),
    "hyper-td3-buffer-size": bad(
        suite(algorithms="[algorithms.td3]\nhyperparameters = { buffer_size = 200_000_000 }\n"),
        "algorithms.td3.hyperparameters",
        "buffer_size",
    ),
    "hyper-sac-device-bogus": bad(
        suite(algorithms="[algorithms.sac]\nhyperparameters = { device = 'bogus:0' }\n"),
        "algorithms.sac.hyperparameters",
        "device",
        "cuda:N",
    ),
    "hyper-ppo-device-bogus": bad(
        suite(algorithms="[algorithms.ppo]\nhyperparameters = { device = 'gpu0' }\n"),
        "algorithms.ppo.hyperparameters",
        "device",
    ),
    "hyper-sac-learning-rate-string": bad(
        suite(algorithms="[algorithms.sac]\nhyperparameters = { learning_rate = 'fast' }\n"),
        "algorithms.sac.hyperparameters",
        "learning_rate",
    ),
    # ---- duplicates
    "duplicate-agent-entry": bad(
        suite(agents=AGENT + "\n" + AGENT), "agents[1]: repeats agents[0]", "same parameters"
    ),
    "duplicate-label": bad(
        suite(
            agents=AGENT
            + "\n[[agents]]\nname = 'fake'\nlabel = 'F4'\n\n"
            + AGENT.replace('"F3"', '"F3"\nparams = { joints = 5 }')
        ),
        "agents[2]: label 'F3' is already the label of agents[0]",
    ),
    "duplicate-default-label": bad(
        suite(agents="[[agents]]\nname = 'fake'\n\n[[agents]]\nname = 'fake'\n"),
        "agents[1]: repeats agents[0]",
    ),
    # ---- profiles, validated whichever is selected
    "profile-seeds-bool": bad(suite(profiles="[profiles.smoke]\nseeds = true\n"), "profiles.smoke.seeds"),
    "profile-training-steps-zero": bad(
        suite(profiles="[profiles.paper]\ntraining = { steps = -1 }\n"), "profiles.paper.training.steps"
    ),
    "profile-training-device": bad(
        suite(profiles="[profiles.smoke]\ntraining = { device = 'bogus:0' }\n"),
        "profiles.smoke.training.device",
    ),
    "profile-evaluation-type": bad(
        suite(profiles="[profiles.smoke]\nevaluation = { exclude_flagged = 1 }\n"),
        "profiles.smoke.evaluation.exclude_flagged",
    ),
    "profile-merged-components": bad(
        suite(profiles="[profiles.smoke]\nevaluation = { components = 9 }\n"),
        "profiles.smoke.evaluation: components (9) cannot exceed rollouts (4)",
    ),
    "profile-merged-schedule": bad(
        suite(
            training="[training]\nsteps = 300\ncheckpoint_every = 100\n",
            profiles="[profiles.smoke]\ntraining = { steps = 50 }\n",
        ),
        "profiles.smoke.training: checkpoint_every (100) exceeds the budget steps (50)",
    ),
    "profile-seed-overflow": bad(
        suite(profiles="[profiles.smoke]\nseeds = [5000000]\n"), "profiles.smoke.seeds: seed 5000000", "numpy"
    ),
    "profile-check-rule": bad(
        suite(profiles="[profiles.smoke]\ncheck = { sa = 'nonsense' }\n"), "profiles.smoke.check"
    ),
    # ---- [check]
    "check-bad-rule": bad(suite(top="seeds = 2\n[check]\nsa = 'nonsense'\n"), "check.sa"),
}

RUN_SAMPLE = [
    "type-seeds-bool",
    "type-training-steps-string",
    "file-3000-unknown-keys",
    "file-tables-nested-3000-deep",
    "range-seeds-1e23",
    "range-training-device-bogus",
    "hyper-sac-buffer-size-1e12",
    "unknown-profile-training-unselected",
    "duplicate-agent-entry",
    "duplicate-label",
    "name-unknown-agent",
    "option-seeds-huge",
]


@pytest.fixture(scope="module")
def fake_site(tmp_path_factory: pytest.TempPathFactory):
    """The fake plugin, installed for this process (plugins reloaded) and for subprocesses."""
    from synbench import plugins

    site = make_plugin_dist(
        tmp_path_factory.mktemp("site"),
        "synbench-fakes",
        {"synbench_fakes": FAKE_PLUGIN},
        {"fakes": "synbench_fakes"},
    )
    sys.path.insert(0, str(site))
    importlib.invalidate_caches()
    plugins._CACHED = None
    yield site
    sys.path.remove(str(site))
    importlib.invalidate_caches()
    plugins._CACHED = None


@pytest.fixture(scope="module")
def store(fake_site: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A results directory written by a valid run of the base suite."""
    root = tmp_path_factory.mktemp("store")
    path = root / "suite.toml"
    path.write_text(suite())
    result = run_cli(
        "run", str(path), "--out", str(root / "out"), "--quiet", "--seeds", "1", pythonpath=fake_site
    )
    assert result.returncode == 0, result.stderr
    return root / "out"


def snapshot(root: Path) -> dict[str, bytes | None]:
    return {
        str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None) for p in sorted(root.rglob("*"))
    }


def write_case(tmp_path: Path, case: Bad) -> Path:
    path = tmp_path / "bad-suite.toml"
    if isinstance(case.text, bytes):
        path.write_bytes(case.text)
    elif case.text is not None:
        path.write_text(case.text, encoding="utf-8")
    return path


def check_refusal(code: object, stderr: str, stdout: str, path: Path, case: Bad) -> None:
    output = stdout + stderr
    assert code == 2, output[-2000:]
    assert "Traceback" not in output, output[-2000:]
    lines = stderr.strip().splitlines()
    if case.capped:
        assert len(lines) == 11 and "more errors" in lines[-1], lines
    else:
        assert len(lines) == 1, lines[:20]
    assert lines[0].startswith("error: "), lines[0]
    assert all(str(path) in line for line in lines), lines
    for fragment in case.fragments:
        assert fragment in stderr, (fragment, stderr)
    assert max(len(line) for line in lines) < 1000, "an error line stays short"


def test_the_base_suite_is_valid(fake_site, tmp_path, capsys):
    from synbench.cli import main

    path = write_case(tmp_path, Bad(suite(), ()))
    main(["validate", str(path)])  # returns: no SystemExit, no error
    captured = capsys.readouterr()
    assert "ok, 2 cells" in captured.out and "[smoke]: ok" in captured.out and not captured.err


@pytest.mark.parametrize("name", list(CASES))
def test_refused_in_process(name, fake_site, store, tmp_path, capsys):
    from synbench.cli import main

    case = CASES[name]
    path = write_case(tmp_path, case)
    before = snapshot(store)
    argv = [case.command, str(path), *case.args]
    if case.command == "run":
        argv += ["--out", str(store), "--quiet"]
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    captured = capsys.readouterr()
    check_refusal(exit_info.value.code, captured.err, captured.out, path, case)
    assert snapshot(store) == before


RUN_SAMPLE_DEFAULT = ("type-seeds-bool", "file-tables-nested-3000-deep", "range-seeds-1e23",
                      "duplicate-label")  # fmt: skip
"""One case per kind of refusal in the default run; the rest of :data:`RUN_SAMPLE` in the slow set (each
case costs two fresh interpreters; every case of the corpus also runs in-process above)."""


@pytest.mark.parametrize(
    "name", [n if n in RUN_SAMPLE_DEFAULT else pytest.param(n, marks=pytest.mark.slow) for n in RUN_SAMPLE]
)
def test_run_refuses_before_touching_the_store(name, fake_site, store, tmp_path):
    case = CASES[name]
    path = write_case(tmp_path, case)
    before = snapshot(store)
    result = run_cli("run", str(path), *case.args, "--out", str(store), "--quiet", pythonpath=fake_site)
    check_refusal(result.returncode, result.stderr, result.stdout, path, case)
    assert snapshot(store) == before
    fresh = tmp_path / "fresh"
    result = run_cli("run", str(path), *case.args, "--out", str(fresh), pythonpath=fake_site)
    check_refusal(result.returncode, result.stderr, result.stdout, path, case)
    assert not fresh.exists()


def test_the_corpus_is_large_and_covers_every_category():
    assert len(CASES) >= 60
    prefixes = {name.split("-")[0] for name in CASES}
    assert {
        "file",
        "unknown",
        "missing",
        "type",
        "range",
        "name",
        "option",
        "sweep",
        "param",
        "hyper",
    } <= prefixes
    assert {"duplicate", "profile", "check"} <= prefixes
    assert set(RUN_SAMPLE) <= set(CASES) and set(RUN_SAMPLE_DEFAULT) <= set(RUN_SAMPLE)
