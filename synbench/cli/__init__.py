"""The ``synbench`` command line: a thin typer shell over the Python API, one module per command group.

User mistakes (the :class:`~synbench.errors.SynbenchError` family) are caught in exactly one place,
:func:`main`: the message is printed without a traceback and the exit code is 2.
"""

from __future__ import annotations

import sys
import threading

import typer
from rich.console import Console
from rich.text import Text

from synbench import __version__
from synbench.cli.help_text import Group
from synbench.errors import SynbenchError

app = typer.Typer(
    name="synbench",
    cls=Group,
    help="Benchmark reinforcement-learning algorithms by motor synergy, performance and energy.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
err_console = Console(stderr=True)
USAGE_ERROR = 2
INTERRUPTED = 130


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
    from synbench.cli import (
        agents,
        aggregate,
        algorithms,
        check,
        evaluate,
        metrics,
        plot,
        plugins,
        render,
        report,
        robustness,
        run,
        signals,
        validate,
    )

    for module in (
        run,
        evaluate,
        robustness,
        validate,
        report,
        aggregate,
        plot,
        render,
        check,
        plugins,
        agents,
        algorithms,
        metrics,
        signals,
    ):
        module.register(app)


def _add_plugin_commands() -> None:
    from synbench.plugins import load_plugins

    load_plugins().manager.hook.register_commands(app=app)


_add_commands()


TERMINATED = 128 + 15


def _terminate_on_sigterm() -> None:
    """SIGTERM (``kill``, a cluster scheduler, ``timeout``) stops a run like Ctrl-C, with exit code 143."""
    import signal

    def stop(signum: int, frame: object) -> None:
        _stop_after_interrupt(TERMINATED, "terminated")

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, stop)


def _stacks_on_sigusr1() -> None:
    """``kill -USR1 PID`` prints every thread's Python stack to stderr; the run goes on (a seeming hang)."""
    import contextlib
    import faulthandler
    import signal

    if not hasattr(signal, "SIGUSR1") or threading.current_thread() is not threading.main_thread():
        return
    # the process's own stderr (sys.stderr may be a stream without a descriptor, e.g. captured); with no
    # stderr at all (pythonw) or no descriptor there is no dump
    with contextlib.suppress(AttributeError, OSError, ValueError):
        faulthandler.register(signal.SIGUSR1, file=sys.__stderr__, all_threads=True)


def _stop_after_interrupt(code: int = 130, what: str = "interrupted") -> None:
    """Ctrl-C: stop worker processes and exit at once (130); finished cells and checkpoints are stored.

    Cells run in a background thread (and worker processes); waiting for them at interpreter exit could
    take as long as a cell, so the process ends with ``os._exit`` after terminating its children. Every
    store write is a transaction, so nothing half-written remains; unfinished cells are redone next time.
    """
    import multiprocessing
    import multiprocessing.resource_tracker
    import os

    from synbench.execution.executors import stop_all

    stop_all()  # Ray tasks do not die with this process: cancel them
    for child in multiprocessing.active_children():
        child.terminate()
    # the pool's semaphores die with this process; its resource tracker would warn about them as "leaked"
    tracker = getattr(getattr(multiprocessing, "resource_tracker", None), "_resource_tracker", None)
    if getattr(tracker, "_pid", None):
        os.kill(tracker._pid, 9)
    err_console.print(
        f"{what}: finished cells are kept in the store; re-run the same command to resume", soft_wrap=True
    )
    sys.stderr.flush()
    sys.stdout.flush()
    os._exit(code)


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point: run the app; print user errors cleanly with exit code 2."""
    _terminate_on_sigterm()
    _stacks_on_sigusr1()
    try:
        if argv is None or argv[:1] not in (["--help"], ["--version"]):
            _add_plugin_commands()
        code = app(args=argv, standalone_mode=False)  # non-standalone typer returns the Exit code
        if code == INTERRUPTED:  # typer turns Ctrl-C into Exit(130)
            _stop_after_interrupt()
        if isinstance(code, int) and code:
            sys.exit(code)
    except SynbenchError as exc:
        err_console.print(Text.assemble(("error: ", "bold red"), str(exc)), highlight=False, soft_wrap=True)
        sys.exit(USAGE_ERROR)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except (typer.Abort, KeyboardInterrupt):
        _stop_after_interrupt()
    except Exception as exc:  # typer/click usage errors carry their own exit code
        code = getattr(exc, "exit_code", None)
        show = getattr(exc, "show", None)
        if code is not None and show is not None:
            show()
            sys.exit(code)
        raise
