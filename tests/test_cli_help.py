"""Every command's ``--help`` shows its option help texts whole.

typer renders help through rich, whose markup swallows a bracketed word: a help text ``its [evaluation]
table`` printed as ``its  table``. A help text that means a literal ``[`` escapes it (``\\[``); this test
renders every command's help and finds each option's and argument's help in it, word for word.
"""

from __future__ import annotations

import re

import pytest
import typer
from typer.testing import CliRunner

from synbench.cli import app

COMMAND = typer.main.get_command(app)  # the click group typer builds (typer's own click, in new typers)
NAMES = sorted(COMMAND.commands)


def _plain(text: str) -> str:
    """Rendered help without rich's box characters and line breaks: one line of single spaces."""
    return " ".join(re.sub(r"[│╭╮╰╯─]", " ", text).split())


def _shown(help_text: str) -> str:
    """What a help text must read as on the terminal: rich's escape ``\\[`` is a literal ``[``."""
    return " ".join(help_text.replace("\\[", "[").split())


def test_every_command_is_checked():
    assert {"run", "evaluate", "report", "check", "baseline", "render"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_help_shows_every_option_help_whole(name):
    command = COMMAND.commands[name]
    result = CliRunner().invoke(app, [name, "--help"], env={"COLUMNS": "200", "TERMINAL_WIDTH": "200"})
    assert result.exit_code == 0, result.output
    shown = _plain(result.output)
    helps = [p.help for p in command.params if getattr(p, "help", None)]
    assert helps, f"synbench {name}: no option has a help text"
    for text in helps:
        assert _shown(text) in shown, f"synbench {name} --help does not show {text!r} whole:\n{result.output}"


def test_evaluate_suite_help_names_the_evaluation_table():
    """The bug this file guards against: ``[evaluation]`` was swallowed as rich markup."""
    result = CliRunner().invoke(app, ["evaluate", "--help"], env={"COLUMNS": "200", "TERMINAL_WIDTH": "200"})
    assert "Suite file: its [evaluation], metrics and agent entries." in _plain(result.output)


PYTHON_TYPES = re.compile(
    r"<(?:bool|str|int|float|path|file|dir|text|integer|datetime|uuid|choice|(?:int|float) range)>"
    r"|list\[(?:str|int|float|path)\]|Usage: \S+(?: \S+)* \{[a-z_]+\}"
)
"""What typer shows where a parameter declares no metavar: Python type names, ``{argument}`` in usage."""


@pytest.mark.parametrize("name", ["", *NAMES])
def test_every_help_reads_like_a_clis_at_80_columns(name, monkeypatch):
    import typer.rich_utils

    monkeypatch.setattr(typer.rich_utils, "MAX_WIDTH", 80)  # typer reads TERMINAL_WIDTH once, at import
    args = [name, "--help"] if name else ["--help"]
    result = CliRunner().invoke(app, args, env={"COLUMNS": "80", "TERMINAL_WIDTH": "80"})
    assert result.exit_code == 0, result.output
    found = PYTHON_TYPES.findall(result.output)
    assert not found, f"synbench {name} --help shows Python types {found}:\n{result.output}"
    assert max(len(line) for line in result.output.splitlines()) <= 80
    command = COMMAND.commands[name] if name else COMMAND
    for param in command.params:
        flag = getattr(param, "is_flag", False)
        assert (param.metavar == "") == bool(flag), (name, param.name, param.metavar)  # no metavar on a flag
    for param in command.params:
        if not getattr(param, "opts", [""])[0].startswith("--"):  # an argument: its metavar in usage
            assert param.metavar in result.output.split("Usage:", 1)[1].splitlines()[0]
