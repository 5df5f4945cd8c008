"""Deprecations, each with the version it goes away in: one function warns, one test checks them all.

Every deprecated name, module or contract of synbench and its first-party plugins warns through
:func:`warn_deprecated` (``synbench.warn_deprecated`` for plugins), which ends the message with the
synbench version that removes it. tests/test_deprecations.py finds every call in the sources and refuses
a removal version that the current version has reached (such an alias must go, not linger), and any
``DeprecationWarning`` raised another way.

Only the standard library is imported here.
"""

from __future__ import annotations

import warnings
from importlib.metadata import PackageNotFoundError, version


def current_version() -> str:
    """The installed synbench's version (``"0+unknown"`` in a source tree without install)."""
    try:
        return version("synbench")
    except PackageNotFoundError:  # pragma: no cover
        return "0+unknown"


def version_tuple(text: str) -> tuple[int, ...]:
    """``"0.3"`` or ``"0.1.0"`` as comparable integers, ``(0, 3)`` / ``(0, 1, 0)``."""
    return tuple(int(part) for part in text.split("+")[0].split(".") if part.isdigit())


def message(text: str, removed_in: str) -> str:
    """``text`` and the version that removes what it describes: ``"…; it goes away in synbench 0.3"``."""
    return f"{text}; it goes away in synbench {removed_in}"


def warn_deprecated(text: str, removed_in: str, stacklevel: int = 3) -> None:
    """Warn (:class:`DeprecationWarning`) with ``text`` (what, and what to use instead) and ``removed_in``.

    Args:
        text: what is deprecated and what to use instead, e.g. ``"synbench.evaluation is deprecated:
            import from synbench.planning"``.
        removed_in: the synbench version that removes it, e.g. ``"0.2"``: later than today's.
        stacklevel: as :func:`warnings.warn`'s (3: the caller of the function that calls this).
    """
    warnings.warn(message(text, removed_in), DeprecationWarning, stacklevel=stacklevel)


__all__ = ["current_version", "message", "version_tuple", "warn_deprecated"]
