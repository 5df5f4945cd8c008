"""Escaping untrusted strings for each output (suite names, labels, descriptions, plugin text).

Every string in a report that a user or a plugin wrote goes through one of these before it is written:
terminal control characters (ANSI/OSC escape sequences, bells, carriage returns) never reach a terminal
or a file, Markdown never carries raw HTML, and a CSV cell never starts a spreadsheet formula.
"""

from __future__ import annotations

import re
from typing import Any

_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")
"""C0 and C1 control characters except tab and newline (ESC, BEL, CR, CSI, OSC, ...)."""

_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def plain(value: Any) -> str:
    """``value`` as text without control characters (each replaced by U+FFFD, so it stays visible)."""
    return _CONTROL.sub("\ufffd", str(value))


def one_line(value: Any) -> str:
    """:func:`plain`, with newlines and tabs folded into spaces (for table cells and headings)."""
    return " ".join(plain(value).split())


def terminal(value: Any) -> str:
    """For rich: no control characters, and rich markup (``[bold]``, ``[link=...]``) shown as text."""
    from rich.markup import escape

    return escape(one_line(value))


def markdown(value: Any) -> str:
    """For Markdown table cells, headings and link texts: HTML, backslashes, pipes, brackets escaped.

    Brackets are escaped so that a label cannot open a link (``[click](http://…)``) or an image, nor
    close the link of a table of contents early; Markdown shows an escaped bracket as a bracket.
    """
    text = one_line(value).replace("\\", "\\\\")  # first: a user's backslash cannot undo an escape below
    text = text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return text.replace("|", "\\|").replace("[", "\\[").replace("]", "\\]")


def csv_cell(value: Any) -> str:
    """For a CSV text cell: no control characters, and a leading ``= + - @`` made inert with a quote."""
    text = plain(value)
    return "'" + text if text.startswith(_FORMULA_START) else text


def mathtext_literal(value: Any) -> str:
    """``value`` as matplotlib draws it literally: ``$`` escaped, so a label's ``$…$`` is not mathtext.

    Labels, sweep values and names in a report are the user's or a plugin's; unescaped, a pair of ``$``
    turns them into math, and one that is not valid mathtext (``$^$``) stops the whole report.
    """
    return str(value).replace("$", r"\$")
