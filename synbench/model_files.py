"""Model files of checkpoints trained elsewhere: their SHA-256, and loading one through its algorithm.

Shared by :mod:`synbench.evaluation` (which loads every file once when planning, so an unreadable file is
refused before anything is written) and :mod:`synbench.execution.cell_runner` (which loads it again in the
worker, after checking that its bytes are the ones planned).
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from synbench.errors import SynbenchError


def sha256_of(path: Path) -> str:
    """The SHA-256 of a file's bytes, hex."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:
        raise SynbenchError(f"{path}: cannot read the file ({exc.strerror or exc})") from None
    return digest.hexdigest()


def load_checked(
    algorithm: Any,
    path: Path,
    info: Any,
    env: Any,
    hyperparameters: Mapping[str, Any],
    num_threads: int = 1,
) -> Any:
    """``algorithm.load_policy(path, info, env, hyperparameters, num_threads=...)``; a failure is one line."""
    try:
        return algorithm.load_policy(Path(path), info, env, dict(hyperparameters), num_threads=num_threads)
    except SynbenchError:
        raise
    except Exception as exc:  # a loader that did not say: still one line, naming the file
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise SynbenchError(
            f"{path}: algorithm '{algorithm.name}' cannot load it ({type(exc).__name__}: {first})"
        ) from None
