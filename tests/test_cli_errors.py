"""Bad input through the CLI: one clear message (file, key path, what is valid), exit code 2, no traceback.

Refusals run in this process (``invoke_cli``: an exception would fail the test as a traceback would); a fresh
process where the process itself is the subject: click's usage errors, ``--version``/``--help``, a suggestion
on the real suites, and a plugin found on ``PYTHONPATH``.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import REPO, invoke_cli, make_plugin_dist, pd_store, run_cli

DISCRETE_PLUGIN = """
import gymnasium
from synbench import hookimpl
from synbench.testing import FakeAgent


class DiscreteAgent(FakeAgent):
    name = "discrete"
    description = "an agent with a discrete action space"

    def make_env(self, params):
        env = super().make_env(params)
        env.action_space = gymnasium.spaces.Discrete(3)
        return env


@hookimpl
def register_agents(register):
    register(DiscreteAgent())
"""

BASE = """
[suite]
name = "bad"
[[agents]]
name = "{agent}"
{params}
[algorithms.{algo}]
[training]
steps = {steps}
"""


def suite_file(tmp_path: Path, agent="halfcheetah", algo="sac", steps=1000, params="", text=None) -> Path:
    path = tmp_path / "suite.toml"
    path.write_text(
        text if text is not None else BASE.format(agent=agent, algo=algo, steps=steps, params=params)
    )
    return path


def assert_user_error(result, *fragments: str) -> None:
    output = result.stdout + result.stderr
    assert result.returncode == 2, output
    assert "Traceback" not in output, output
    for fragment in fragments:
        assert fragment in output, (fragment, output)


@pytest.mark.parametrize("command", ["validate", "run"])
def test_missing_file(command, tmp_path):
    assert_user_error(invoke_cli(command, str(tmp_path / "missing.toml")), "missing.toml: no such suite file")


def test_toml_syntax_error_names_the_line(tmp_path):
    path = suite_file(tmp_path, text='[suite]\nname = "x"\nsteps = = 3\n')
    assert_user_error(invoke_cli("validate", str(path)), "suite.toml: TOML syntax error", "line 3")


def test_unknown_key_and_wrong_type(tmp_path):
    path = suite_file(
        tmp_path, text=BASE.format(agent="halfcheetah", algo="sac", steps=10, params="") + "bogus = 1\n"
    )
    assert_user_error(invoke_cli("validate", str(path)), "suite.toml: training.bogus: unknown key")
    path = suite_file(tmp_path, steps='"ten"')
    assert_user_error(invoke_cli("validate", str(path)), "training.steps: Input should be a valid integer")


@pytest.mark.parametrize(
    ("steps", "message"),
    [
        (0, "training.steps: 0 (no training), but algorithm"),  # 0 is for controllers alone
        (-100, "training.steps: Input should be greater than or equal to 0"),
    ],
)
def test_non_positive_budget(tmp_path, steps, message):
    assert_user_error(invoke_cli("run", str(suite_file(tmp_path, steps=steps))), message)


def test_unknown_algorithm_and_agent_get_did_you_mean(tmp_path):
    assert_user_error(
        invoke_cli("validate", str(suite_file(tmp_path, algo="sca"))),
        "Unknown algorithm 'sca'. Did you mean 'sac'?",
        "td3",
    )
    assert_user_error(
        invoke_cli("validate", str(suite_file(tmp_path, agent="halfchetah"))),
        "Unknown agent 'halfchetah'. Did you mean 'halfcheetah'?",
    )
    assert_user_error(
        run_cli("run", str(REPO / "suites" / "locomotion.toml"), "--algo", "tdd3", "--quiet"),
        "Did you mean 'td3'?",
    )


def test_invalid_agent_parameter_lists_valid_values(tmp_path):
    path = suite_file(tmp_path, params="params = { mass_scale = 0 }")
    assert_user_error(invoke_cli("validate", str(path)), "agents[0]", "mass_scale", "> 0")
    path = suite_file(tmp_path, params="params = { mas_scale = 2 }")
    assert_user_error(invoke_cli("validate", str(path)), "unknown parameter 'mas_scale'", "mass_scale")


def test_algorithm_that_cannot_drive_the_action_space(tmp_path):
    site = make_plugin_dist(
        tmp_path / "site",
        "synbench-discrete",
        {"synbench_discrete": DISCRETE_PLUGIN},
        {"discrete": "synbench_discrete"},
    )
    path = suite_file(tmp_path, agent="discrete")
    assert_user_error(
        run_cli("validate", str(path), pythonpath=site), "algorithm 'sac' cannot drive this agent", "Discrete"
    )


def test_unknown_profile_and_reporter(tmp_path):
    suite = str(REPO / "suites" / "locomotion.toml")
    assert_user_error(
        invoke_cli("run", suite, "--profile", "smok"), "unknown profile 'smok'. Did you mean 'smoke'?"
    )
    assert_user_error(
        invoke_cli("run", suite, "--profile", "smoke", "--format", "htm"), "Unknown reporter 'htm'"
    )


def test_report_of_a_directory_that_is_no_store(tmp_path):
    assert_user_error(invoke_cli("report", str(tmp_path)), "not a synbench results directory")


def test_plot_into_a_file_is_refused_before_the_store_is_read(tmp_path):
    (tmp_path / "a-file").write_text("")
    for out in ("a-file", "a-file/below"):
        assert_user_error(
            invoke_cli("plot", str(tmp_path / "no-store"), "--out", str(tmp_path / out)),
            "file, not a directory",
        )


def test_aggregate_of_a_store_without_a_finished_cell_says_so(tmp_path):
    import sqlite3

    out = pd_store(tmp_path, "none-done")
    with sqlite3.connect(out / "synbench.db") as db:  # as a run whose every cell failed leaves it
        db.execute("UPDATE cells SET status = 'failed'")
    for output in ("rich", "json"):
        assert_user_error(
            invoke_cli("aggregate", str(out), "--format", output),
            "no finished cells to aggregate (1 failed); run the suite into it again",
        )


def test_usage_errors_keep_clicks_exit_code_2():
    result = run_cli("run")
    assert result.returncode == 2 and "Traceback" not in result.stderr


def test_version_and_help():
    assert run_cli("--version").stdout.startswith("synbench ")
    help_text = run_cli("--help").stdout
    for command in ("run", "validate", "report", "plugins", "agents"):
        assert command in help_text


def test_unknown_or_invalid_hyperparameter_is_caught_before_training(tmp_path):
    text = BASE.format(agent="halfcheetah", algo="sac", steps=100, params="")
    path = suite_file(
        tmp_path,
        text=text.replace("[algorithms.sac]", "[algorithms.sac]\nhyperparameters = { learning_rat = 1 }"),
    )
    assert_user_error(
        invoke_cli("run", str(path), "--out", str(tmp_path / "o")),
        "algorithms.sac.hyperparameters",
        "learning_rat",
        "learning_rate",
    )
    assert not (tmp_path / "o").exists()
    path = suite_file(
        tmp_path,
        text=text.replace("[algorithms.sac]", "[algorithms.sac]\nhyperparameters = { batch_size = -3 }"),
    )
    assert_user_error(invoke_cli("validate", str(path)), "algorithms.sac.hyperparameters", "batch_size")
