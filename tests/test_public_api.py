"""The public API that first-party plugins use: AlgorithmBase, typed ParameterSpecs, TrainContext checks.

Also that a plugin written against docs/plugins.md §3 (``synbench.hyperparameters.hyperparameter`` and
``resolve``) and one with untyped ``ParameterSpec``s keep working.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import synbench
from synbench import (
    AlgorithmBase,
    InvalidParameterError,
    ParameterSpec,
    TrainContext,
    env_rng_owners,
    hyperparameter,
    parameter,
    resolve_parameters,
)
from synbench.testing import FakeAgent, ScriptedPolicy, check_algorithm


# --------------------------------------------------------------------------------------------------
# The top-level package
# --------------------------------------------------------------------------------------------------
def test_every_public_name_is_importable_from_the_top_level_package() -> None:
    missing = [name for name in synbench.__all__ if not hasattr(synbench, name)]
    assert missing == []
    for name in (
        "AlgorithmBase", "CheckpointCallback", "InvalidParameterError", "PARAMETER_KINDS", "Register",
        "SynbenchError", "env_rng_owners", "hyperparameter", "hyperparameter_defaults", "parameter",
        "preserved_random_state", "resolve_hyperparameters", "resolve_parameters", "check_layers",
        "check_number",
    ):  # fmt: skip
        assert name in synbench.__all__


# --------------------------------------------------------------------------------------------------
# AlgorithmBase
# --------------------------------------------------------------------------------------------------
class Constant(AlgorithmBase):
    """Hands out a constant policy at every checkpoint; two typed hyperparameters."""

    name = "constant"
    description = "a constant action"
    hyperparameter_specs = (
        hyperparameter("level", 0.5, "number", "the action", minimum=-1.0, maximum=1.0),
        hyperparameter("net_arch", [8, 8], "layers", "unused widths"),
        hyperparameter("repeats", 1, "int", "unused count", minimum=1),
    )

    def incompatibility(self, agent: Any, env: Any) -> str | None:
        return None

    def train(self, context: TrainContext) -> None:
        level = self.resolve_hyperparameters(context.hyperparameters)["level"]
        joints = len(context.agent.actuator_names)
        for step in context.checkpoints:
            context.on_checkpoint(step, ScriptedPolicy(np.full(joints, level)))


def test_algorithm_base_gives_defaults_parameters_and_resolution() -> None:
    algorithm = Constant()
    assert algorithm.needs_training is True
    assert isinstance(algorithm, synbench.Algorithm)
    defaults = algorithm.default_hyperparameters()
    assert defaults == {"level": 0.5, "net_arch": [8, 8], "repeats": 1}
    defaults["net_arch"].append(16)  # a fresh copy every call
    assert algorithm.default_hyperparameters()["net_arch"] == [8, 8]
    assert algorithm.parameters() == Constant.hyperparameter_specs
    resolved = algorithm.resolve_hyperparameters({"repeats": 3.0, "level": 1})
    assert resolved == {"level": 1.0, "net_arch": [8, 8], "repeats": 3}
    assert isinstance(resolved["repeats"], int) and isinstance(resolved["level"], float)


@pytest.mark.parametrize(
    ("given", "words"),
    [
        ({"levle": 0.1}, r"algorithm 'constant': unknown hyperparameter 'levle'\. Did you mean 'level'\? "
         r"Valid hyperparameters: level, net_arch, repeats\."),
        ({"level": "0.1"}, r"algorithm 'constant': invalid value '0\.1' for hyperparameter 'level'; valid: "
         r">= -1\.0 and <= 1\.0 \(it must be a number; got str\)\."),
        ({"level": 2.0}, r"invalid value 2\.0 for hyperparameter 'level'; valid: >= -1\.0 and <= 1\.0"),
        ({"repeats": True}, r"hyperparameter 'repeats'; valid: >= 1 \(it must be an integer; got bool\)"),
        (
            {"net_arch": [8, 0]},
            r"'net_arch'; valid: a non-empty list of positive integers \(got 0 at net_arch\[1\]\)\.",
        ),
    ],
)  # fmt: skip
def test_algorithm_base_messages(given: dict[str, Any], words: str) -> None:
    with pytest.raises(InvalidParameterError, match=words):
        Constant().resolve_hyperparameters(given)


def test_algorithm_base_needs_train_and_incompatibility() -> None:
    class Incomplete(AlgorithmBase):
        name = "incomplete"
        description = "no train"

    with pytest.raises(TypeError, match="abstract"):
        Incomplete()


def test_an_algorithm_base_subclass_passes_the_conformance_check() -> None:
    assert check_algorithm(Constant(), FakeAgent(), checkpoints=(0, 5, 10)) == [0, 5, 10]


def test_the_pd_controller_refuses_a_gain_of_the_wrong_type() -> None:
    from synbench_pd import JacobianTransposePD

    pd = JacobianTransposePD()
    assert pd.needs_training is False
    assert pd.default_hyperparameters() == {"k": 3000.0, "A": 2.0, "B": 3.0, "fit_actuators": True}
    with pytest.raises(
        InvalidParameterError,
        match=r"algorithm 'pd': invalid value '3000' for hyperparameter 'k'.*must be a number",
    ):
        pd.resolve_hyperparameters({"k": "3000"})
    with pytest.raises(
        InvalidParameterError, match=r"invalid value -1\.0 for hyperparameter 'B'; valid: >= 0"
    ):
        pd.resolve_hyperparameters({"B": -1})
    with pytest.raises(
        InvalidParameterError,
        match=r"unknown hyperparameter 'a'\. Valid hyperparameters: A, B, fit_actuators, k\.",
    ):
        pd.resolve_hyperparameters({"a": 1.0})


# --------------------------------------------------------------------------------------------------
# One ParameterSpec, with optional type checks, for agents and algorithms
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("value", ["4", True, 4.5, None, [4]])
def test_an_agent_parameter_of_the_wrong_type_is_refused_by_name(value: object) -> None:
    from synbench_mujoco.halfcheetah import HALFCHEETAH

    with pytest.raises(InvalidParameterError) as error:
        HALFCHEETAH.resolve({"dof": value})
    message = str(error.value)
    assert message == (
        f"agent 'halfcheetah': invalid value {value!r} for parameter 'dof'; valid: one of 2, 4, 6 "
        f"(it must be an integer; got {type(value).__name__})."
    )


def test_agent_parameters_of_the_right_type_are_normalised() -> None:
    from synbench_mujoco.arm3d import ARM3D
    from synbench_mujoco.halfcheetah import HALFCHEETAH

    assert HALFCHEETAH.resolve({"dof": 4.0, "mass_scale": 2}) == {"mass_scale": 2.0, "dof": 4, "task": "run"}
    with pytest.raises(
        InvalidParameterError,
        match=r"invalid value 1 for parameter 'task'; valid: .*must be a string; got int",
    ):
        HALFCHEETAH.resolve({"task": 1})
    with pytest.raises(InvalidParameterError, match=r"parameter 'torque_scale'; valid: .*must be a number"):
        ARM3D.resolve({"torque_scale": "0.5"})


def test_every_first_party_agent_parameter_declares_a_kind() -> None:
    from synbench.plugins import load_plugins

    for registration in load_plugins().agents:
        if registration.plugin != "mujoco":
            continue
        for spec in registration.obj.parameters():
            assert spec.kind is not None and spec.convert is not None, (registration.name, spec.name)
            assert spec.check(spec.default, "x") == spec.default  # every default passes its own check


def test_an_untyped_third_party_parameter_spec_still_works() -> None:
    """As docs/plugins.md and the example plugin write it: no kind, no type check, same messages."""
    specs = (
        ParameterSpec("seed_offset", 0, "added to the cell's seed", minimum=0),
        ParameterSpec("label", "x", "anything goes"),
        ParameterSpec("mode", "a", "a mode", ("a", "b")),  # positional choices, as before
    )
    assert specs[0].kind is None and specs[0].convert is None
    assert resolve_parameters(specs, {}, "agent 'third'") == {"seed_offset": 0, "label": "x", "mode": "a"}
    assert resolve_parameters(specs, {"seed_offset": 3, "label": [1]}, "agent 'third'")["label"] == [1]
    with pytest.raises(
        InvalidParameterError, match=r"agent 'third': invalid value -1 for parameter 'seed_offset'"
    ):
        resolve_parameters(specs, {"seed_offset": -1}, "agent 'third'")
    with pytest.raises(InvalidParameterError, match=r"unknown parameter 'sed_offset'.*Valid parameters"):
        resolve_parameters(specs, {"sed_offset": 1}, "agent 'third'")


def test_a_parameter_spec_needs_kind_and_convert_together() -> None:
    with pytest.raises(ValueError, match="together"):
        ParameterSpec("x", 1, "d", kind="an integer")
    spec = parameter("x", 1, "int", "d", minimum=0)
    assert spec == ParameterSpec("x", 1, "d", minimum=0, kind="an integer", convert=synbench.check_int)
    with pytest.raises(KeyError, match="unknown kind 'integer'"):
        parameter("x", 1, "integer", "d")


# --------------------------------------------------------------------------------------------------
# A plugin written against docs/plugins.md §3 (synbench.hyperparameters), unchanged
# --------------------------------------------------------------------------------------------------
def test_a_plugin_written_as_the_docs_describe_still_works() -> None:
    from synbench.hyperparameters import KINDS, Checker, defaults, layers, number, resolve
    from synbench.hyperparameters import hyperparameter as documented_hyperparameter

    def positive(value: Any) -> float:
        if number(value) <= 0:
            raise TypeError
        return float(value)

    kinds: dict[str, tuple[str, Checker]] = {**KINDS, "positive": ("a positive number", positive)}
    table = (
        documented_hyperparameter("learning_rate", 3e-4, "number", "Adam step size", minimum=0.0),
        documented_hyperparameter("net_arch", [256, 256], "layers", "hidden layer widths"),
        documented_hyperparameter("alpha", 1.0, "positive", "temperature", kinds=kinds),
    )
    assert defaults(table) == {"learning_rate": 3e-4, "net_arch": [256, 256], "alpha": 1.0}
    assert resolve(table, {"learning_rate": 1e-3}, "algorithm 'mine'")["learning_rate"] == 1e-3
    assert layers((4, 4.0)) == [4, 4]
    with pytest.raises(InvalidParameterError, match=r"algorithm 'mine': unknown hyperparameter 'lr'"):
        resolve(table, {"lr": 1e-3}, "algorithm 'mine'")
    with pytest.raises(
        InvalidParameterError, match=r"hyperparameter 'alpha'; valid: a positive number \(got int\)"
    ):
        resolve(table, {"alpha": 0}, "algorithm 'mine'")
    with pytest.warns(DeprecationWarning, match=r"\.spec"):
        specs = tuple(item.spec for item in table)  # what plugins did with Hyperparameter objects
    assert specs == table and table[0].kind == "a number" and table[0].convert(1) == 1.0


def test_the_deprecated_hyperparameter_class_still_resolves() -> None:
    from synbench.hyperparameters import Hyperparameter, defaults, integer, resolve

    with pytest.warns(DeprecationWarning, match="Hyperparameter is deprecated"):
        old = Hyperparameter(ParameterSpec("batch", 8, "batch size", minimum=1), "an integer", integer)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert defaults((old,)) == {"batch": 8}
        assert resolve((old,), {"batch": 1e2}, "algorithm 'old'") == {"batch": 100}
        with pytest.raises(
            InvalidParameterError,
            match=r"hyperparameter 'batch'; valid: >= 1 \(it must be an integer; got str\)",
        ):
            resolve((old,), {"batch": "8"}, "algorithm 'old'")
    assert old.as_spec().kind == "an integer"


# --------------------------------------------------------------------------------------------------
# TrainContext: the schedule guarantees
# --------------------------------------------------------------------------------------------------
def context(tmp_path: Path, total_steps: Any, checkpoints: Any) -> TrainContext:
    return TrainContext(
        make_env=lambda: None, agent=FakeAgent().info({"joints": 3}), total_steps=total_steps,
        checkpoints=checkpoints, seed=0, hyperparameters={}, workdir=tmp_path, num_threads=1,
        on_checkpoint=lambda step, policy: None,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("total_steps", "checkpoints", "words"),
    [
        (10, (), "it is empty"),
        (10, (5, 5, 10), "not strictly ascending"),
        (10, (6, 3, 10), "not strictly ascending"),
        (10, (-5, 10), "starts below 0"),
        (10, (5, 7), "does not end at total_steps 10"),
        (10, (5.0, 10), "not every entry is an int"),
        (1, (True,), "not every entry is an int"),
        (10, "10", "must be a tuple"),
        (10.0, (10,), "total_steps must be an int"),
        (-1, (-1,), "total_steps must be an int >= 0"),
    ],
)
def test_train_context_refuses_a_broken_schedule(tmp_path: Path, total_steps, checkpoints, words) -> None:
    with pytest.raises(ValueError, match=words):
        context(tmp_path, total_steps, checkpoints)


def test_train_context_keeps_a_valid_schedule_as_a_tuple_of_ints(tmp_path: Path) -> None:
    assert context(tmp_path, 0, (0,)).checkpoints == (0,)  # a controller's single checkpoint
    normalised = context(tmp_path, 20, [np.int64(0), 10, np.int64(20)]).checkpoints
    assert normalised == (0, 10, 20) and all(type(step) is int for step in normalised)


# --------------------------------------------------------------------------------------------------
# The checkpoint helper: which objects' random generators training draws from
# --------------------------------------------------------------------------------------------------
def test_env_rng_owners_lists_envs_unwrapped_envs_and_spaces_once() -> None:
    class Env:
        def __init__(self, unwrapped: Any = None) -> None:
            self.unwrapped = unwrapped or self
            self.action_space, self.observation_space = object(), object()

    inner = Env()
    wrapper = Env(unwrapped=inner)
    owners = env_rng_owners([wrapper, inner])
    assert [id(o) for o in owners] == [
        id(wrapper), id(inner), id(wrapper.action_space), id(wrapper.observation_space),
        id(inner.action_space), id(inner.observation_space),
    ]  # fmt: skip


def test_importing_synbench_and_its_cli_loads_no_heavy_library() -> None:
    """Every `synbench` command starts by importing these: scipy.stats alone once doubled a CLI call."""
    import subprocess
    import sys

    heavy = ("scipy.stats", "scipy.optimize", "scipy.linalg", "sklearn", "pandas", "torch")
    heavy += ("stable_baselines3", "ray", "jax", "matplotlib")
    # the plugins too: every command loads them (scipy.optimize and matplotlib at import added 0.3 s a call)
    code = (
        "import sys, synbench, synbench.cli; from synbench.plugins import create_plugin_manager; "
        f"create_plugin_manager(); print([m for m in {heavy!r} if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
