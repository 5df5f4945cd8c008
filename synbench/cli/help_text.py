"""Help that reads like a CLI's: a metavar a user reads on every option, none on flags, ``SUITE`` in usage.

typer shows an option's Python type where it has no metavar (``--algo <list[str]>``, ``--force <bool>``,
``--threads <int range> [x>=1]``) and a required argument in braces (``synbench run [OPTIONS] {suite}``).
Every synbench command is built with :class:`Command` (the root with :class:`Group`), which gives each
parameter the metavar it declares, else one derived from its kind and name (:func:`metavar_of`: ``N``
for a count, ``FILE`` / ``DIR`` / ``PATH`` for a path, the option's own name for a word: ``--profile
PROFILE``), shows no metavar on a flag (``--help`` included), and writes an argument in usage as its
metavar (``SUITE``; ``[RESULTS]`` where it is optional). tests/test_cli_help.py renders every command's
help at 80 columns and refuses a Python type name in it.
"""

from __future__ import annotations

from typing import Any

from typer.core import TyperArgument, TyperCommand, TyperGroup, TyperOption

NUMBERS = {int: "N", float: "X"}
"""The metavar of a number option without one of its own."""

BY_OPTION = {
    "--out": "DIR",
    "--log-dir": "DIR",
    "--output": "FILE",
    "--baseline": "FILE",
    "--junit": "FILE",
    "--robustness": "FILE",
    "--algo": "NAME",
    "--agent": "NAME",
    "--executor": "NAME",
    "--metric": "NAME",
    "--protocol": "NAME",
    "--reporter": "NAME",
    "--cell": "ID",
    "--env": "ID",
    "--tolerance": "KEY=RULE",
}
"""The metavars that say more than an option's kind, by option name (where the option declares none)."""


def _word(param: Any) -> str:
    """The parameter's name as a metavar: the longest ``--option``'s words, or the argument's name."""
    longest = max((o for o in param.opts if o.startswith("--")), key=len, default=None)
    name = longest.removeprefix("--") if longest else str(param.name)
    return name.replace("-", "_").upper()


def metavar_of(param: Any) -> str:
    """A readable metavar for a parameter that declares none (see the module docstring)."""
    named = next((BY_OPTION[o] for o in getattr(param, "opts", ()) if o in BY_OPTION), None)
    if named is not None:
        return named
    descriptor = param.type_descriptor
    annotation = descriptor.annotation
    if descriptor.is_path:
        info = descriptor.parameter_info
        if getattr(info, "dir_okay", True) and not getattr(info, "file_okay", True):
            return "DIR"
        word = _word(param)
        return word if word in ("SUITE", "STORE", "RESULTS", "SOURCE") else "PATH"
    if annotation in NUMBERS:
        return NUMBERS[annotation]
    if descriptor.is_list:
        word = _word(param)
        return word.removesuffix("S") if word.endswith("S") and len(word) > 3 else word
    return _word(param)


def readable(params: list[Any]) -> None:
    """Give every parameter of a command its readable metavar, in place (see the module docstring)."""
    for param in params:
        if isinstance(param, TyperOption):
            if param.is_flag or param.count:
                param.metavar = ""  # a flag takes no value: nothing to show after it
            elif param.metavar is None:
                param.metavar = metavar_of(param)
        elif isinstance(param, TyperArgument):
            if param.metavar is None:
                param.metavar = _word(param)
            param._usage_display_name = _usage(param)  # SUITE, not typer's {suite}
            param.display_type_rich = _no_type  # the name column says what it is: no <path> beside it


def _no_type(ctx: Any) -> None:
    return None


def _usage(param: TyperArgument):
    def shown() -> str:
        name = param.metavar or _word(param)
        name = name if param.required else f"[{name}]"
        return name + ("..." if param.nargs != 1 else "")

    return shown


class _ReadableHelp:
    """Mixed into a click command or group: readable metavars on its options, none on its flags."""

    params: list[Any]

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        readable(self.params)

    def get_help_option(self, ctx: Any) -> Any:
        """The ``--help`` flag, without a metavar."""
        option = super().get_help_option(ctx)  # type: ignore[misc]
        if option is not None:
            option.metavar = ""
        return option


class Command(_ReadableHelp, TyperCommand):
    """A synbench command: readable metavars on its options, none on its flags (:func:`readable`)."""


class Group(_ReadableHelp, TyperGroup):
    """The ``synbench`` group: as :class:`Command` for its own options (``--version``, ``--help``)."""
