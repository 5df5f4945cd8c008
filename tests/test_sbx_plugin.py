"""The synbench_sbx plugin: SAC and TD3 from SBX (JAX), trained for real at tiny budgets."""

from __future__ import annotations

import json
import math
import os
import random
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, run_cli

from synbench.errors import DependencyNotInstalled, InvalidParameterError

pytest.importorskip("sbx")  # the jax extra, installed with the dev extra

import synbench_sbx
from synbench_sbx import SACAlgorithm, TD3Algorithm

pytestmark = pytest.mark.xdist_group("sbx_plugin")  # one xdist worker: JAX starts and compiles once
SUITE = REPO / "tests" / "suites" / "sbx_tiny.toml"
TINY = {"learning_starts": 100, "buffer_size": 5_000, "batch_size": 32, "net_arch": [32, 32]}


def halfcheetah():
    from synbench.plugins import load_plugins

    return load_plugins().agents.get("halfcheetah")


def test_registers_sbx_sac_and_sbx_td3_through_the_entry_point() -> None:
    from synbench.plugins import load_plugins

    plugins = load_plugins()
    assert isinstance(plugins.algorithms.get("sbx-sac"), SACAlgorithm)
    assert isinstance(plugins.algorithms.get("sbx-td3"), TD3Algorithm)


def test_defaults_are_the_sb3_tables_values() -> None:
    """One to one with synbench_sb3's thesis tables (the tests may import both plugins)."""
    from synbench_sb3 import SACAlgorithm as SB3SAC
    from synbench_sb3 import TD3Algorithm as SB3TD3

    assert SACAlgorithm().default_hyperparameters() == SB3SAC().default_hyperparameters()
    assert TD3Algorithm().default_hyperparameters() == SB3TD3().default_hyperparameters()


def test_unknown_and_wrong_hyperparameters_are_refused() -> None:
    with pytest.raises(InvalidParameterError, match="learning_rate"):
        SACAlgorithm().resolve_hyperparameters({"learning_rat": 1e-3})
    with pytest.raises(InvalidParameterError, match="ent_coef"):
        SACAlgorithm().resolve_hyperparameters({"ent_coef": "automatic"})
    assert SACAlgorithm().resolve_hyperparameters({"ent_coef": 1})["ent_coef"] == 1.0  # SBX wants a float


@pytest.mark.parametrize(
    "algorithm",
    [
        pytest.param(SACAlgorithm(), id="sbx-sac", marks=pytest.mark.slow),
        pytest.param(TD3Algorithm(), id="sbx-td3", marks=pytest.mark.slow),
    ],
)
def test_check_algorithm_on_halfcheetah(algorithm, tmp_path: Path) -> None:
    from synbench.testing import check_algorithm

    steps = check_algorithm(
        algorithm, halfcheetah(), checkpoints=(0, 150, 250), hyperparameters=TINY, workdir=tmp_path
    )
    assert steps == [0, 150, 250]


def _train(algorithm, on_checkpoint, tmp_path: Path, total_steps: int = 300, checkpoints=(150, 300)):
    from synbench import TrainContext

    agent = halfcheetah()
    algorithm.train(
        TrainContext(
            make_env=lambda: agent.make_env({}),
            agent=_info(agent),
            total_steps=total_steps,
            checkpoints=checkpoints,
            seed=3,
            hyperparameters=algorithm.resolve_hyperparameters(TINY),
            workdir=tmp_path,
            num_threads=1,
            on_checkpoint=on_checkpoint,
        )
    )


def _info(agent):
    from synbench import resolve_parameters

    return agent.info(resolve_parameters(agent.parameters(), {}, "halfcheetah"))


OBS = np.linspace(-0.5, 0.5, 17)


@pytest.mark.parametrize(
    "algorithm",
    [
        pytest.param(SACAlgorithm(), id="sbx-sac", marks=pytest.mark.slow),
        pytest.param(TD3Algorithm(), id="sbx-td3", marks=pytest.mark.slow),
    ],
)
def test_evaluation_does_not_disturb_training_and_policies_stay_frozen(algorithm, tmp_path: Path) -> None:
    import jax

    runs = {}
    for noisy in (False, True):
        seen = []

        def on_checkpoint(step, policy, seen=seen, noisy=noisy):
            action = policy.act(OBS)
            np.testing.assert_array_equal(action, policy.act(OBS.copy()))  # deterministic
            seen.append((step, policy, action, jax.tree_util.tree_map(np.asarray, policy.actor_params)))
            if noisy:  # what an evaluator may do: reseed, draw from every global RNG, sample the live policy
                np.random.seed(1), random.seed(1), np.random.rand(50), random.random()
                policy._model.predict(OBS, deterministic=False)  # advances the live policy's JAX noise key
                policy._model.action_space.sample()

        _train(algorithm, on_checkpoint, tmp_path)
        runs[noisy] = seen
    assert [s for s, *_ in runs[False]] == [150, 300] == [s for s, *_ in runs[True]]
    for (_, _, a_quiet, p_quiet), (_, _, a_noisy, p_noisy) in zip(runs[False], runs[True], strict=True):
        np.testing.assert_array_equal(a_quiet, a_noisy)
        jax.tree_util.tree_map(np.testing.assert_array_equal, p_quiet, p_noisy)
    (_, first, first_action, _), (*_, last_action, _) = runs[False]
    np.testing.assert_array_equal(first.act(OBS), first_action)  # frozen after training moved on
    assert not np.array_equal(first_action, last_action)
    with pytest.raises(RuntimeError, match="only while on_checkpoint"):
        first.save(tmp_path / "late")


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_save_writes_a_loadable_zip(tmp_path: Path) -> None:
    from sbx import SAC

    saved = []

    def on_checkpoint(step, policy):
        saved.append((policy.save(tmp_path / f"checkpoint_{step}"), policy.act(OBS)))

    _train(SACAlgorithm(), on_checkpoint, tmp_path, total_steps=150, checkpoints=(150,))
    path, action = saved[0]
    assert path.suffix == ".zip" and path.exists()
    np.testing.assert_allclose(SAC.load(path, device="cpu").predict(OBS, deterministic=True)[0], action, 1e-6)


def test_an_unavailable_device_is_refused_by_name(tmp_path: Path) -> None:
    from synbench import SynbenchError

    with pytest.raises(SynbenchError, match=r"device 'cuda:3'.*jax\[cuda12\]"):
        _train_device(tmp_path)


def _train_device(tmp_path: Path) -> None:
    from synbench import TrainContext

    agent = halfcheetah()
    SACAlgorithm().train(
        TrainContext(
            make_env=lambda: agent.make_env({}),
            agent=_info(agent),
            total_steps=10,
            checkpoints=(10,),
            seed=0,
            hyperparameters={**TINY, "device": "cuda:3"},
            workdir=tmp_path,
            num_threads=1,
            on_checkpoint=lambda *_: None,
        )
    )


# --------------------------------------------------------------------------------------------------
# In subprocesses: a fresh interpreter, JAX not imported yet
# --------------------------------------------------------------------------------------------------
def _python(code: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env={**os.environ, **(env or {})},
        cwd=REPO,
        timeout=300,
        check=False,
    )


def test_importing_the_plugin_imports_neither_jax_nor_sbx() -> None:
    result = _python(
        """
        import sys, synbench_sbx
        from synbench.plugins import load_plugins
        load_plugins().algorithms.get("sbx-sac")
        print(sorted(m for m in ("jax", "sbx", "flax", "torch") if m in sys.modules))
        """
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_missing_sbx_is_one_clear_line_and_the_plugin_still_lists_its_algorithms() -> None:
    result = _python(
        """
        import sys
        sys.modules["sbx"] = None  # as if sbx-rl were not installed: `import sbx` raises ImportError
        from synbench import DependencyNotInstalled, TrainContext, resolve_parameters
        from synbench.plugins import load_plugins
        from synbench.testing import FakeAgent
        plugins = load_plugins()
        algorithm = plugins.algorithms.get("sbx-td3")
        agent = FakeAgent()
        params = resolve_parameters(agent.parameters(), {}, "fake")
        try:
            algorithm.train(TrainContext(
                make_env=lambda: agent.make_env(params), agent=agent.info(params), total_steps=10,
                checkpoints=(10,), seed=0, hyperparameters={}, workdir=".", num_threads=1,
                on_checkpoint=lambda *_: None))
        except DependencyNotInstalled as error:
            print(type(error).__name__, "|", error)
        print("jax imported:", "jax" in sys.modules)
        """
    )
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert lines[0] == (
        "DependencyNotInstalled | algorithm 'sbx-td3' needs SBX and JAX, which are not installed "
        '(missing: sbx); install them with: pip install "synbench[jax]"'
    )
    assert lines[1] == "jax imported: False"
    assert issubclass(DependencyNotInstalled, ImportError)


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_jax_is_held_to_the_granted_threads() -> None:
    """XLA's intra-op pool (threads named tf_XLAEigen) has num_threads threads, not one per core."""
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("needs at least 2 CPUs to tell a limited pool from the default one")
    code = """
        import collections, json, os, sys
        from synbench_sbx.threads import limit_jax_threads
        granted = limit_jax_threads(int(sys.argv[1]))
        import jax, jax.numpy as jnp
        jax.jit(lambda a: a @ a)(jnp.ones((256, 256))).block_until_ready()
        names = collections.Counter(
            open(f"/proc/self/task/{t}/comm").read().strip() for t in os.listdir("/proc/self/task"))
        print(json.dumps({"granted": granted, "pool": names["tf_XLAEigen"],
                          "affinity": len(os.sched_getaffinity(0)), "again": limit_jax_threads(2),
                          "xla_flags": os.environ.get("XLA_FLAGS")}))
        """
    out = {}
    for n in (1, 2):
        result = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(code), str(n)], capture_output=True, text=True, timeout=120
        )
        assert result.returncode == 0, result.stderr
        out[n] = json.loads(result.stdout)
    if out[2]["pool"] == 0:
        pytest.skip("this jaxlib names its CPU pool threads differently")
    cores = len(os.sched_getaffinity(0))
    assert out[1] == {"granted": 1, "pool": 1, "affinity": cores, "again": 1, "xla_flags": None}
    assert out[2]["granted"] == 2 and out[2]["pool"] == 2


@pytest.mark.slow  # slow set (CI's second step): keeps the README's test command under 3 minutes
def test_cli_smoke_run(tmp_path: Path) -> None:
    """Both algorithms in one run, one worker: JAX is imported once for the two cells."""
    out = tmp_path / "out"
    result = run_cli("run", str(SUITE), "--workers", "1", "--out", str(out), "--format", "json")
    assert result.returncode == 0, result.stdout + result.stderr
    cells = {cell["algorithm"]: cell for cell in json.loads(result.stdout)["cells"]}
    assert sorted(cells) == ["sbx-sac", "sbx-td3"]
    for cell in cells.values():
        assert cell["status"] == "done", cell["error"]
        assert [c["step"] for c in cell["checkpoints"]] == [200, 400]
        assert all(math.isfinite(c["metrics"]["performance"]) for c in cell["checkpoints"])


def test_dependency_error_is_importable_from_synbench() -> None:
    assert synbench_sbx.algorithms.INSTALL == 'pip install "synbench[jax]"'
    assert DependencyNotInstalled.__module__ == "synbench.errors"
