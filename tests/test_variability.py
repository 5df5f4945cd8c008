"""Trial-to-trial variability (evaluation.variability): seeded, in both collection modes, evaluation only."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from synbench import NO_VARIABILITY, StartSpread, Variability, capabilities_of
from synbench.config.suite import parse_suite
from synbench.errors import SuiteError, SynbenchError
from synbench.execution.cells import expand_cells
from synbench.execution.collector import RolloutCollector
from synbench.plugins import create_plugin_manager
from synbench.variability import noisy_action, rollout_generator, signal_noisy_action

PARAMS = {"dof": 4}


class LinearPolicy:
    """a = clip(W·obs); act_batch maps row by row exactly as act (so both modes round alike)."""

    def __init__(self, weights: np.ndarray, low: np.ndarray, high: np.ndarray, std: float = 0.2) -> None:
        self.weights, self.low, self.high, self.std = weights, low, high, std

    def act(self, observation: np.ndarray) -> np.ndarray:
        return np.clip(self.weights @ np.asarray(observation, dtype=float), self.low, self.high)

    def act_batch(self, observations: np.ndarray) -> np.ndarray:
        return np.stack([self.act(row) for row in observations])

    def save(self, path):
        return None


class GaussianPolicy(LinearPolicy):
    """A stochastic policy: clip(W·obs + scale·std·ε), ε from the collector's Generator only."""

    def sample(self, observation, rng, scale=1.0):
        mean = self.weights @ np.asarray(observation, dtype=float)
        return np.clip(mean + scale * self.std * rng.standard_normal(mean.shape), self.low, self.high)

    def sample_batch(self, observations, rngs, scale=1.0):
        return np.stack([self.sample(row, rng, scale) for row, rng in zip(observations, rngs, strict=True)])


@pytest.fixture(scope="module")
def arm():
    agent = create_plugin_manager().agents.get("arm2d")
    env = agent.make_env(PARAMS)
    weights = np.random.default_rng(5).normal(
        scale=0.3, size=(env.action_space.shape[0], env.observation_space.shape[0])
    )
    low, high = env.action_space.low.astype(float), env.action_space.high.astype(float)
    env.close()
    return agent, weights, low, high


def _collect(agent, variability, policy, batched=False, seed=77, rollouts=3, steps=60):
    env = agent.make_env(PARAMS)
    collector = RolloutCollector(
        env,
        rollouts,
        steps,
        seed=seed,
        dt=0.02,
        make_env=lambda: agent.make_env(PARAMS),
        batched=batched,
        variability=variability,
    )
    try:
        return collector.collect(policy), collector.uses_lockstep(policy)
    finally:
        collector.close()
        env.close()


def _same(a, b):
    for key in ("action", "applied_action", "ctrl", "qpos", "work", "reward", "task_jacobian"):
        x, y = getattr(a, key), getattr(b, key)
        assert (x is None) == (y is None), key
        if x is not None:
            np.testing.assert_array_equal(x, y, err_msg=key)


def test_none_perturbs_nothing(arm):
    agent, weights, low, high = arm
    batch, _ = _collect(agent, NO_VARIABILITY, LinearPolicy(weights, low, high))
    again, _ = _collect(agent, Variability(), LinearPolicy(weights, low, high))
    _same(batch, again)
    assert batch.applied_action is None
    np.testing.assert_array_equal(batch.ctrl, np.clip(batch.action, low, high))


def test_motor_noise_is_seeded_per_rollout_clipped_and_the_same_in_both_modes(arm):
    agent, weights, low, high = arm
    noise = Variability("motor_noise", std=0.3)
    simple, _ = _collect(agent, noise, LinearPolicy(weights, low, high))
    batched, used = _collect(agent, noise, LinearPolicy(weights, low, high), batched=True)
    assert used
    _same(simple, batched)
    applied = simple.applied_action
    assert applied is not None and np.all(applied >= low) and np.all(applied <= high)
    np.testing.assert_array_equal(simple.ctrl, applied)  # the env applied exactly the noisy action
    inside = (applied > low) & (applied < high)
    residual = (applied - simple.action)[inside]
    assert residual.std() == pytest.approx(0.3 * 1.0, rel=0.1)  # std × half-range (1 for [-1, 1])
    assert (~inside).any()  # the clip acted: at a bound the noisy action is the bound itself
    # rollout r draws from the Generator of its own reset seed: rollout 1 of seed 77 is rollout 0 of 78
    shifted, _ = _collect(agent, noise, LinearPolicy(weights, low, high), seed=78, rollouts=2)
    np.testing.assert_array_equal(shifted.applied_action[0], simple.applied_action[1])
    assert not np.array_equal(simple.applied_action[0], simple.applied_action[1])


def test_noisy_action_is_relative_to_the_half_range_and_clipped():
    rng, again = rollout_generator(3), rollout_generator(3)
    low, high = np.array([-2.0, 0.0]), np.array([2.0, 10.0])
    action = np.array([1.0, 5.0])
    noisy = noisy_action(action, 0.1, low, high, rng)
    np.testing.assert_allclose(noisy - action, 0.1 * np.array([2.0, 5.0]) * again.standard_normal(2))
    assert np.all(noisy_action(np.array([2.0, 10.0]), 1.0, low, high, rng) <= high)
    with pytest.raises(ValueError, match="bounded"):
        noisy_action(action, 0.1, np.array([-np.inf, 0.0]), high, rng)


def test_signal_noise_grows_with_the_command_and_is_the_same_in_both_modes(arm):
    agent, weights, low, high = arm
    noise = Variability("signal_noise", std=0.2)
    simple, _ = _collect(agent, noise, LinearPolicy(weights, low, high))
    batched, used = _collect(agent, noise, LinearPolicy(weights, low, high), batched=True)
    assert used
    _same(simple, batched)
    applied, action = simple.applied_action, simple.action
    np.testing.assert_array_equal(simple.ctrl, applied)
    inside = (applied > low) & (applied < high) & (np.abs(action) > 1e-6)
    relative = ((applied - action) / np.abs(action))[inside]  # the noise in units of the command
    assert relative.std() == pytest.approx(0.2, rel=0.1)
    # the same seeds' draws as motor noise, scaled by |a| instead of the half-range
    motor, _ = _collect(agent, Variability("motor_noise", std=0.2), LinearPolicy(weights, low, high))
    assert not np.array_equal(motor.applied_action, applied)
    assert noise.words() == "signal-dependent motor noise on the applied action, std 0.2 × |action|"


def test_signal_noisy_action_scales_with_each_commands_magnitude():
    rng, again = rollout_generator(3), rollout_generator(3)
    low, high = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    action = np.array([0.5, -0.1, 0.0])
    noisy = signal_noisy_action(action, 0.1, low, high, rng)
    np.testing.assert_allclose(noisy - action, 0.1 * np.abs(action) * again.standard_normal(3))
    assert noisy[2] == 0.0  # no command, no noise
    unbounded = signal_noisy_action(action, 0.1, np.full(3, -np.inf), np.full(3, np.inf), rng)
    assert np.all(np.isfinite(unbounded))  # needs no range, unlike motor noise


def test_policy_sampling_draws_from_the_rollouts_generators_in_both_modes(arm):
    agent, weights, low, high = arm
    sampling = Variability("policy_sampling", scale=1.5)
    simple, _ = _collect(agent, sampling, GaussianPolicy(weights, low, high))
    batched, used = _collect(agent, sampling, GaussianPolicy(weights, low, high), batched=True)
    assert used
    _same(simple, batched)
    assert simple.applied_action is None  # the env is stepped with the sampled action itself
    deterministic, _ = _collect(agent, NO_VARIABILITY, GaussianPolicy(weights, low, high))
    assert not np.array_equal(simple.action, deterministic.action)
    with pytest.raises(SynbenchError, match="needs a policy with sample"):
        _collect(agent, sampling, LinearPolicy(weights, low, high))


def test_a_start_spread_scales_the_reset_offsets_in_both_modes(arm):
    agent, weights, low, high = arm
    env = agent.make_env(PARAMS)
    nominal = env.unwrapped.init_qpos.copy()
    env.close()
    own, _ = _collect(agent, NO_VARIABILITY, LinearPolicy(weights, low, high))
    wide, _ = _collect(agent, Variability("start_spread", scale=4.0), LinearPolicy(weights, low, high))
    wide_batched, _ = _collect(
        agent, Variability("start_spread", scale=4.0), LinearPolicy(weights, low, high), True
    )
    np.testing.assert_allclose(wide.qpos[:, 0] - nominal, 4.0 * (own.qpos[:, 0] - nominal), rtol=1e-12)
    _same(wide, wide_batched)


def test_the_mujoco_envs_offer_a_start_spread_that_keeps_factor_one_exact():
    plugins = create_plugin_manager()
    for name, params in (("arm3d", {"dof": 7}), ("halfcheetah", {}), ("ant", {}), ("fullcheetah", {})):
        env = plugins.agents.get(name).make_env(params)
        try:
            first = env.reset(seed=4)[1]["synbench"]["qpos"]
            spread = capabilities_of(env)[StartSpread]
            spread.set_scale(1.0)
            np.testing.assert_array_equal(env.reset(seed=4)[1]["synbench"]["qpos"], first, err_msg=name)
            spread.set_scale(0.0)
            assert not np.array_equal(env.reset(seed=4)[1]["synbench"]["qpos"], first), name
            with pytest.raises(ValueError, match=">= 0"):
                spread.set_scale(-1.0)
        finally:
            env.close()


# ------------------------------------------------------------------------------------------------
# The suite key: validation, refusals, cell ids
# ------------------------------------------------------------------------------------------------
def _suite(variability=None, algorithms=("sac",), agent=None, profiles=None):
    raw = {
        "suite": {"name": "v"},
        "seeds": 1,
        "agents": [agent or {"name": "arm2d", "params": PARAMS}],
        "algorithms": {name: {} for name in algorithms},
        "training": {"steps": 1000, "checkpoints": 2},
        "evaluation": {} if variability is None else {"variability": variability},
    }
    if profiles:
        raw["profiles"] = profiles
    return raw


def test_none_keeps_the_cell_ids_and_any_other_setting_changes_them():
    plugins = create_plugin_manager()

    def ids(raw, profile=None):
        return [c.id for c in expand_cells(parse_suite(raw, "v.toml", profile), plugins)]

    assert ids(_suite()) == ids(_suite({"kind": "none"}))
    noisy = ids(_suite({"kind": "motor_noise", "std": 0.05}))
    assert noisy != ids(_suite()) and noisy != ids(_suite({"kind": "motor_noise", "std": 0.1}))
    cell = expand_cells(parse_suite(_suite({"kind": "motor_noise", "std": 0.05}), "v.toml"), plugins)[0]
    assert cell.settings.variability == Variability("motor_noise", std=0.05)
    assert cell.as_dict()["settings"]["variability"] == {"kind": "motor_noise", "std": 0.05, "scale": None}
    # a profile's variability replaces the suite's whole (its keys depend on the kind)
    profiles = {"quick": {"evaluation": {"variability": {"kind": "start_spread", "scale": 3.0}}}}
    raw = _suite({"kind": "motor_noise", "std": 0.05}, profiles=profiles)
    assert parse_suite(raw, "v.toml", "quick").evaluation.variability.scale == 3.0
    assert ids(raw, "quick") == ids(_suite({"kind": "start_spread", "scale": 3.0}))


def _two_agents(profiles=None, own=None):
    arm = {"name": "arm2d", "params": PARAMS, **({"evaluation": own} if own else {})}
    raw = _suite(agent=arm, profiles=profiles)
    raw["agents"].append({"name": "halfcheetah", "label": "HC", "params": {"dof": 2}})
    return raw


def test_an_agent_entry_or_a_profile_sets_one_agents_variability_and_only_its_cell_ids_move():
    plugins = create_plugin_manager()
    noise = {"kind": "motor_noise", "std": 0.02}

    def cells(raw, profile=None):
        return {c.agent: c for c in expand_cells(parse_suite(raw, "v.toml", profile), plugins)}

    plain = cells(_two_agents())
    by_profile = cells(
        _two_agents({"quick": {"agents_evaluation": {"arm2d": {"variability": noise}}}}), "quick"
    )
    by_label = cells(_two_agents({"quick": {"agents_evaluation": {"HC": {"variability": noise}}}}), "quick")
    own = cells(_two_agents(own={"variability": noise}))
    for got in (by_profile, own):
        assert got["arm2d"].settings.variability == Variability("motor_noise", std=0.02)
        assert got["halfcheetah"].settings.variability == NO_VARIABILITY
        assert got["arm2d"].id != plain["arm2d"].id and got["halfcheetah"].id == plain["halfcheetah"].id
    assert by_profile["arm2d"].id == own["arm2d"].id  # the same evaluation, however it was given
    assert (
        by_label["halfcheetah"].settings.variability.active
        and not by_label["arm2d"].settings.variability.active
    )
    # a profile's suite-wide variability is every entry's, the entries' own included (as with training)
    wide = {"quick": {"evaluation": {"variability": {"kind": "start_spread", "scale": 2.0}}}}
    got = cells(_two_agents(wide, own={"variability": noise}), "quick")
    assert {c.settings.variability.kind for c in got.values()} == {"start_spread"}


@pytest.mark.parametrize(
    "profile, own, message",
    [
        (
            {"agents_evaluation": {"arm3d": {"variability": {"kind": "none"}}}},
            None,
            "v.toml: profiles.quick.agents_evaluation.arm3d: matches no [[agents]] entry's name or label.",
        ),
        (
            {"agents_evaluation": {"arm2d": {"rollouts": 3}}},
            None,
            "agents_evaluation.arm2d.rollouts: unknown key",
        ),
        ({}, {"variability": {"kind": "motor_noise"}}, "agents[0].evaluation.variability.std: required key"),
        ({}, {"steps": 100}, "agents[0].evaluation.steps: unknown key"),
    ],
)
def test_a_bad_agent_evaluation_is_refused_with_its_key_path(profile, own, message):
    with pytest.raises(SuiteError, match=re.escape(message)):
        parse_suite(_two_agents({"quick": profile}, own=own), "v.toml", "quick")


def test_validate_and_the_reports_name_the_agents_of_each_variability():
    from synbench_reports.summary import variability_note

    from synbench.cli.validate import _variability_notes

    noise = {"kind": "motor_noise", "std": 0.02}
    suite = parse_suite(_two_agents(own={"variability": noise}), "v.toml")
    notes = _variability_notes(expand_cells(suite, create_plugin_manager()), NO_VARIABILITY)
    assert notes == [
        "trial-to-trial variability: motor noise on the applied action, std 0.02 of the action half-range, "
        "seeded per rollout, "
        "for arm2d(dof=4) (evaluation only)",
        "trial-to-trial variability: none (deterministic actions from seeded start states), for HC "
        "(evaluation only)",
    ]
    cells = [
        {"agent": c.agent, "agent_label": c.agent_label, "variability": c.settings.variability.as_dict()}
        for c in expand_cells(suite, create_plugin_manager())
    ]
    note = variability_note({"suite": suite.model_dump(mode="json"), "cells": cells})
    assert note == (
        "trial-to-trial variability: motor noise on the applied action, std 0.02 of the action half-range "
        "for arm2d; none for halfcheetah, seeded per rollout (evaluation only, never training)."
    )
    # a slice of the run (e.g. --only label=arm2d) holds only the cells with noise: said once, no agents
    arm_only = {"suite": suite.model_dump(mode="json"), "cells": [c for c in cells if c["agent"] == "arm2d"]}
    assert variability_note(arm_only) == (
        "trial-to-trial variability: motor noise on the applied action, std 0.02 of the action half-range, "
        "seeded per rollout (evaluation only, never training)."
    )
    only_hc = {"suite": suite.model_dump(mode="json"), "cells": [c for c in cells if c["agent"] != "arm2d"]}
    assert variability_note(only_hc) is None
    # one agent's cells under two variabilities (two entries of one agent): named by their labels
    two = [{**cells[0], "agent_label": "arm2d(dof=8)", "variability": {"kind": "none"}}, *cells]
    assert variability_note({"suite": suite.model_dump(mode="json"), "cells": two}) == (
        "trial-to-trial variability: motor noise on the applied action, std 0.02 of the action half-range "
        f"for {cells[0]['agent_label']}; none for arm2d(dof=8), halfcheetah, seeded per rollout (evaluation "
        "only, never training)."
    )


@pytest.mark.parametrize(
    "setting",
    [
        Variability("motor_noise", std=0.05),
        Variability("signal_noise", std=0.1),
        Variability("policy_sampling", scale=2.0),
        Variability("start_spread", scale=3.0),
    ],
)
def test_the_reports_and_validate_word_a_variability_as_the_core_does(setting):
    from synbench_reports.summary import variability_note

    report = {"suite": {"evaluation": {"variability": setting.as_dict()}}, "cells": []}
    note = variability_note(report)
    words = f"{setting.words()}, seeded per rollout"
    assert note == f"trial-to-trial variability: {words} (evaluation only, never training)."
    assert setting.describe() == f"{setting.words()}, seeded per rollout"
    assert f"{setting.scale or setting.std:g}" in setting.words() and NO_VARIABILITY.words() == "none"


@pytest.mark.parametrize(
    "variability, message",
    [
        (
            {"kind": "motor"},
            "evaluation.variability: must be a table whose kind is one of 'none', 'motor_noise'",
        ),
        ("motor_noise", "(got 'motor_noise'), e.g. variability = { kind = \"motor_noise\", std = 0.05 }"),
        ({"kind": "motor_noise"}, "evaluation.variability.std: required key is missing"),
        ({"kind": "motor_noise", "std": 0.0}, "evaluation.variability.std: Input should be greater than 0"),
        ({"kind": "start_spread", "std": 2.0}, "evaluation.variability.std: unknown key"),
        ({"kind": "signal_noise", "std": 1.5}, "evaluation.variability.std: Input should be less than"),
    ],
)
def test_a_bad_variability_is_refused_with_its_key_path(variability, message):
    with pytest.raises(SuiteError) as refused:
        parse_suite(_suite(variability), "v.toml")
    assert message in str(refused.value)
    assert str(refused.value).startswith("v.toml: evaluation.variability")


@pytest.mark.parametrize("algorithm", ["td3", "pd"])
def test_policy_sampling_is_refused_for_a_deterministic_algorithm_in_one_line(algorithm):
    raw = _suite({"kind": "policy_sampling"}, algorithms=("sac", algorithm))
    with pytest.raises(SuiteError) as refused:
        expand_cells(parse_suite(raw, "v.toml"), create_plugin_manager())
    text = str(refused.value)
    assert "\n" not in text
    assert text == (
        "v.toml: evaluation.variability: kind 'policy_sampling' samples the policy's own action "
        f"distribution, but algorithm '{algorithm}' hands out deterministic policies; use kind "
        "'motor_noise' or 'start_spread', or leave it out with --algo"
    )


def test_stochastic_algorithms_declare_it():
    algorithms = create_plugin_manager().algorithms
    declared = {
        name: bool(getattr(algorithms.get(name), "stochastic_policy", False)) for name in algorithms.names()
    }
    assert declared == {
        "sac": True,
        "sb3-ppo": True,
        "ppo": True,
        "sbx-sac": True,
        "td3": False,
        "sbx-td3": False,
        "pd": False,
    }


class _Fakes:
    """A plugin object registering the test kit's fake agent (its env offers no StartSpread)."""

    from synbench import hookimpl

    @hookimpl
    def register_agents(self, register):
        from synbench.testing import FakeAgent

        register(FakeAgent())


def test_a_start_spread_needs_the_capability():
    plugins = create_plugin_manager(extra=(_Fakes(),))
    raw = _suite({"kind": "start_spread", "scale": 2.0}, agent={"name": "fake"})
    with pytest.raises(SuiteError, match="needs the StartSpread capability"):
        expand_cells(parse_suite(raw, "v.toml"), plugins)


def test_provenance_names_each_agents_own_variability(tmp_path):
    from synbench.runner import _own_variability, plan_run

    plan = plan_run(Path("suites/redundancy.toml"), profile="quick", only=["dof=2,6"], out=tmp_path)
    own = _own_variability(plan)["evaluation_variability_by_agent"]
    noise = {"kind": "motor_noise", "std": 0.02}
    assert own == {"arm2d(dof=2)": noise, "arm2d(dof=6)": noise, "arm3d(dof=6)": noise}  # HalfCheetah: none
    assert _own_variability(plan_run(Path("suites/redundancy.toml"), profile="paper", out=tmp_path)) == {}
