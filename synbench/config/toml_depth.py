"""Where a TOML text nests too deeply: the line and the key path, found without recursion.

Python's TOML parser recurses once per nested inline table or array, so a suite whose inline tables
nest thousands deep ends in a ``RecursionError`` with no position. :func:`too_deep` scans the text
itself, iteratively (strings, comments, table headers, inline tables and arrays), and says where the
nesting starts: the line of the key whose value opens the chain, and that key's path
(``agents[0].params``).

Only the standard library is imported here.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Nesting:
    """Where a value nests deeper than a limit."""

    line: int
    """1-based line of the key whose value starts the too-deep chain."""
    path: str
    """That key's path, e.g. ``agents[0].params``."""
    depth: int
    """The depth reached (header levels and inline levels together) when the limit was passed."""


@dataclass
class _State:
    header: list[str] = field(default_factory=list)
    arrays: dict[str, int] = field(default_factory=dict)  # array-of-tables path -> last index
    stack: list[list] = field(default_factory=list)  # [kind, key path, index] per open { or [
    key: list[str] = field(default_factory=list)  # the dotted key before the next '='
    starts: list[tuple[int, str]] = field(default_factory=list)  # (line, path) where each chain began


def _skip_string(text: str, i: int) -> int:
    """The index after the string starting at ``text[i]`` (one of ``"``, ``'``, triple-quoted too)."""
    quote = text[i]
    if text.startswith(quote * 3, i):
        end = text.find(quote * 3, i + 3)
        return len(text) if end < 0 else end + 3
    j = i + 1
    while j < len(text) and text[j] not in (quote, "\n"):
        j += 2 if quote == '"' and text[j] == "\\" else 1
    return j + 1


def _header(text: str, i: int, state: _State) -> int:
    """Read a ``[table]`` or ``[[array]]`` header at ``text[i]``; returns the index after it."""
    double = text.startswith("[[", i)
    end = text.find("]]" if double else "]", i)
    end = len(text) if end < 0 else end
    names = [part.strip().strip("\"'") for part in text[i + (2 if double else 1) : end].split(".")]
    path = ".".join(names)
    if double:
        state.arrays[path] = state.arrays.get(path, -1) + 1
    indexed = []
    for n, name in enumerate(names):
        prefix = ".".join(names[: n + 1])
        indexed.append(f"{name}[{state.arrays[prefix]}]" if prefix in state.arrays else name)
    state.header = indexed
    return end + (2 if double else 1)


def _path(state: _State) -> str:
    parts = list(state.header)
    for kind, key, index in state.stack:
        if key:
            parts.append(key)
        if kind == "[":
            parts[-1] = f"{parts[-1]}[{index}]" if parts else f"[{index}]"
    if state.key:
        parts.append(".".join(state.key))
    return ".".join(p for p in parts if p)


class _Scanner:
    """One pass over a TOML text; :meth:`step` reads one token and returns where it is too deep, if so."""

    def __init__(self, text: str, limit: int) -> None:
        self.text, self.limit = text, limit
        self.state, self.line, self.i, self.pending, self.at_line_start = _State(), 1, 0, "", True

    def _in_table(self) -> bool:
        """Whether a bare word or string here is a key (top level, or inside an inline table)."""
        stack = self.state.stack
        return self.pending in ("", "key") and (not stack or stack[-1][0] == "{")

    def step(self) -> Nesting | None:
        text, ch = self.text, self.text[self.i]
        if ch == "\n":
            self._newline()
        elif ch in " \t\r":
            self.i += 1
        elif ch == "#":
            end = text.find("\n", self.i)
            self.i = len(text) if end < 0 else end
        elif self.at_line_start and not self.state.stack and ch == "[":
            self.i, self.at_line_start = _header(text, self.i, self.state), False
        else:
            self.at_line_start = False
            return self._token(ch)
        return None

    def _newline(self) -> None:
        self.line, self.at_line_start, self.i = self.line + 1, True, self.i + 1
        if not self.state.stack:  # a top-level key = value ends with its line
            self.state.key, self.pending = [], ""

    def _token(self, ch: str) -> Nesting | None:
        state = self.state
        if ch in "\"'":
            end = _skip_string(self.text, self.i)
            if self._in_table():
                state.key.append(self.text[self.i + 1 : end - 1].strip("\"'"))
                self.pending = "key"
            self.line += self.text.count("\n", self.i, end)
            self.i = end
        elif ch == "=":
            self.pending, self.i = "value", self.i + 1
        elif ch in "{[":
            return self._open(ch)
        elif ch in "}]":
            if state.stack:
                state.stack.pop()
            state.key, self.pending, self.i = [], "", self.i + 1
        elif ch == ",":
            top = state.stack[-1][0] if state.stack else ""
            if top == "[":
                state.stack[-1][2] += 1
            state.key, self.i = [], self.i + 1
            self.pending = "key" if top == "{" else self.pending
        else:
            self._word()
        return None

    def _open(self, ch: str) -> Nesting | None:
        state = self.state
        if not state.stack:
            state.starts.append((self.line, _path(state)))
        state.stack.append([ch, ".".join(state.key), 0])
        state.key, self.pending, self.i = [], "key" if ch == "{" else "value", self.i + 1
        depth = len(state.header) + len(state.stack)
        if depth > self.limit:
            line, path = state.starts[-1]
            return Nesting(line, path, depth)
        return None

    def _word(self) -> None:
        start = self.i
        while self.i < len(self.text) and self.text[self.i] not in " \t\r\n=,{}[]#\"'.":
            self.i += 1
        if self.i == start:  # a dot between key parts
            self.i += 1
        elif self._in_table():
            self.state.key.append(self.text[start : self.i])
            self.pending = "key"


def too_deep(text: str, limit: int) -> Nesting | None:
    """The first place where tables and arrays nest deeper than ``limit``, or ``None``.

    Depth counts the header's levels and every open inline table or array, as the parsed value's key
    path would (``[a.b]`` then ``c = {d = [1]}`` reaches depth 4 at the 1).
    """
    scanner = _Scanner(text, limit)
    while scanner.i < len(text):
        found = scanner.step()
        if found is not None:
            return found
    return None
