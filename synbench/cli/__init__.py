"""The ``synbench`` command line: a thin typer shell over the Python API, one module per command group.

User mistakes (the :class:`~synbench.errors.SynbenchError` family) are caught in exactly one place,
:func:`main`: the message is printed without a traceback and the exit code is 2.
"""

from __future__ import annotations

import sys

import typer
from rich.console import Console
from rich.text import Text

from synbench import __version__
from synbench.errors import SynbenchError

app = typer.Typer(
    name="synbench",
    help="Benchmark reinforcement-learning algorithms by motor synergy, performance and energy.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
err_console = Console(stderr=True)
USAGE_ERROR = 2


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"synbench {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version_callback, is_eager=True, help="Show the version and exit."
    ),
) -> None:
    """Benchmark reinforcement-learning algorithms by motor synergy, performance and energy."""


def _add_commands() -> None:
    from synbench.cli import agents, plugins, report, run, validate

    for module in (run, validate, report, plugins, agents):
        module.register(app)


def _add_plugin_commands() -> None:
    from synbench.plugins import load_plugins

    load_plugins().manager.hook.register_commands(app=app)


_add_commands()


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point: run the app; print user errors cleanly with exit code 2."""
    try:
        if argv is None or argv[:1] not in (["--help"], ["--version"]):
            _add_plugin_commands()
        app(args=argv, standalone_mode=False)
    except SynbenchError as exc:
        err_console.print(Text.assemble(("error: ", "bold red"), str(exc)), highlight=False, soft_wrap=True)
        sys.exit(USAGE_ERROR)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.Abort:
        err_console.print("aborted")
        sys.exit(130)
    except Exception as exc:  # typer/click usage errors carry their own exit code
        code = getattr(exc, "exit_code", None)
        show = getattr(exc, "show", None)
        if code is not None and show is not None:
            show()
            sys.exit(code)
        raise
