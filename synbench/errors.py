"""The one family of errors a user can cause.

Every mistake a user can make (a bad suite file, an unknown name, an invalid parameter, an old results
store) raises a :class:`SynbenchError`. The CLI catches this family in exactly one place, prints the
message and exits with code 2; any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class SynbenchError(Exception):
    """A mistake the user can fix: the message says what was wrong, where, what is valid and how to fix it."""


class SuiteError(SynbenchError):
    """A suite file that cannot be read or does not validate."""


class UnknownNameError(SynbenchError):
    """A name (algorithm, agent, metric, reporter, ...) that no loaded plugin registered."""


class PluginError(SynbenchError):
    """A plugin that misbehaves in a way the user must resolve (e.g. two plugins claim one name)."""


class InvalidParameterError(SynbenchError, ValueError):
    """A parameter value outside what an agent or algorithm accepts.

    Args:
        message: what is wrong, what is valid, what was given.
        key: where in the owner's table, as keys and list indices (``("net_arch", 1)``,
            ``("kwargs", "nested")``), so that a suite error names the full key path
            (``algorithms.sac.hyperparameters.net_arch[1]``); ``()`` where unknown. A plugin's own check
            may give it; :class:`synbench.ParameterSpec` sets at least the parameter's name.
    """

    def __init__(self, message: str = "", key: tuple[str | int, ...] = ()) -> None:
        super().__init__(message)
        self.key = tuple(key)


def key_suffix(key: tuple[str | int, ...]) -> str:
    """``("net_arch", 1)`` → ``".net_arch[1]"``, to append to a table's key path."""
    return "".join(f"[{part}]" if isinstance(part, int) else f".{part}" for part in key)


class StoreError(SynbenchError):
    """A results store that cannot be used as asked (old schema, foreign suite, missing)."""


class BaselineError(SynbenchError):
    """A baseline or check that cannot be used as asked (``synbench baseline`` / ``synbench check``)."""


class ExecutorUnavailable(SynbenchError):
    """An executor that cannot run cells as configured (e.g. no Ray cluster answers at ``RAY_ADDRESS``)."""


class DependencyNotInstalled(SynbenchError, ImportError):
    """An optional dependency that a plugin needs is missing; the message names the install command."""


def did_you_mean(name: str, valid: Iterable[str]) -> str:
    """Return ``" Did you mean 'x'?"`` for the closest valid name, or an empty string.

    Args:
        name: the name the user gave.
        valid: the names that would have been accepted.
    """
    close = difflib.get_close_matches(name, list(valid), n=1, cutoff=0.6)
    return f" Did you mean '{close[0]}'?" if close else ""


def unknown_name(kind: str, name: str, valid: Iterable[str]) -> UnknownNameError:
    """Build the standard error for an unknown ``kind`` called ``name``, listing what is valid."""
    valid = sorted(valid)
    listed = ", ".join(valid) if valid else "(none registered)"
    return UnknownNameError(
        f"Unknown {kind} '{name}'.{did_you_mean(name, valid)} Valid {kind}s: {listed}. "
        f"Run `synbench plugins` to see what each installed plugin registers."
    )
