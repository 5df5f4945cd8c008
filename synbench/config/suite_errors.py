"""Suite file errors: one line each, ``file: key.path: message``, naming the profile a key came from."""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from synbench.config.suite_model import MAX_ERROR_LINES, VARIABILITY_EXAMPLE
from synbench.config.toml_values import short_repr
from synbench.errors import SuiteError
from synbench.variability import KINDS as VARIABILITY_KINDS


def _key_path(loc: tuple[Any, ...]) -> str:
    path = ""
    for part in loc:
        path += f"[{part}]" if isinstance(part, int) else (f".{part}" if path else str(part))
    return path or "(top level)"


def _capped(lines: list[str], source: str) -> SuiteError:
    """One error for many lines: the first :data:`MAX_ERROR_LINES`, then how many more there are."""
    if len(lines) > MAX_ERROR_LINES:
        more = len(lines) - MAX_ERROR_LINES
        lines = [*lines[:MAX_ERROR_LINES], f"{source}: … and {more} more errors (fix the ones above first)"]
    return SuiteError("\n".join(lines))


def _in_table(table: Any, loc: tuple[Any, ...]) -> bool:
    """Whether the key path ``loc`` (its first part at least) is set in the TOML ``table``."""
    if not loc:
        return False
    node = table
    for depth, part in enumerate(loc):
        in_dict = isinstance(node, dict) and part in node
        in_list = isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        if not (in_dict or in_list):
            return depth > 0
        node = node[part]
    return True


def _plain_loc(loc: tuple[Any, ...]) -> tuple[Any, ...]:
    """An error's key path as the file spells it: no pydantic dict-key, validator or union-tag parts."""
    parts = [p for p in loc if p != "[key]" and not (isinstance(p, str) and p.startswith("function-"))]
    # a discriminated union puts the chosen tag into the path: evaluation.variability.motor_noise.std
    return tuple(
        p
        for i, p in enumerate(parts)
        if not (i > 0 and parts[i - 1] == "variability" and p in VARIABILITY_KINDS)
    )


_VARIABILITY_SHAPE_ERRORS = (
    "union_tag_invalid",
    "union_tag_not_found",
    "model_attributes_type",
    "model_type",
)


def _variability_message(error: Any) -> str:
    """One line for an ``evaluation.variability`` that is not a table with a valid ``kind``."""
    kinds = ", ".join(repr(k) for k in VARIABILITY_KINDS)
    given = error.get("input")
    if isinstance(given, dict):
        got = f"kind {short_repr(given['kind'])}" if "kind" in given else "a table without 'kind'"
    else:
        got = short_repr(given)
    return f"must be a table whose kind is one of {kinds} (got {got}), e.g. {VARIABILITY_EXAMPLE}"


def _render_errors(
    source: str,
    errors: list[Any],
    prefix: str = "",
    profile: tuple[str, dict[str, Any]] | None = None,
) -> SuiteError:
    """``file: key.path: message`` per error; ``profile`` (name, table): the errors of that profile applied.

    With a profile, an error at a key the profile sets is named ``profiles.<name>.<key path>``, any other
    ``<key path> (with profile '<name>')``.
    """
    lines = []
    for error in errors:
        loc = _plain_loc(error["loc"])
        path = _key_path(((prefix,) if prefix else ()) + loc)
        if profile is not None:
            name, table = profile
            path = f"profiles.{name}.{path}" if _in_table(table, loc) else f"{path} (with profile '{name}')"
        message = error["msg"].removeprefix("Value error, ")
        if error["type"] == "extra_forbidden":
            message = "unknown key; remove it or check its spelling (see docs/suites.md)"
        elif error["type"] == "missing":
            message = "required key is missing"
        elif error["type"] == "string_pattern_mismatch" and loc == ("suite", "name"):
            message = (
                f"{short_repr(error['input'])} is not a valid suite name: use 1–64 letters, digits, '.', "
                "'_' or '-', starting with a letter or digit (it names the directory results/<name>)"
            )
        elif loc and loc[-1] == "variability" and error["type"] in _VARIABILITY_SHAPE_ERRORS:
            message = _variability_message(error)
        elif error["type"] == "value_error":
            pass  # our own messages say what they got
        elif "input" in error and error["type"] not in ("missing",):
            message += f" (got {short_repr(error['input'])})"
        lines.append(f"{source}: {path}: {message}")
    return _capped(lines, source)


def _render_validation_error(source: str, exc: ValidationError, prefix: str = "") -> SuiteError:
    return _render_errors(source, exc.errors(), prefix)
