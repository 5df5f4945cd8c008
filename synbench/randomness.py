"""Keeping evaluation from disturbing training randomness: save and restore every random stream.

An algorithm plugin wraps its ``on_checkpoint`` call in :func:`preserved_random_state` so that whatever
the evaluator does (rollouts on another env, random draws) leaves training bit-identical. numpy's global
RNG, Python's ``random`` and the ``_np_random`` Generators of the given owners (Gymnasium envs and spaces)
are handled here; a plugin adds its own library's streams (e.g. torch's) as ``(get_state, set_state)``
pairs, since the core imports no ML library.
"""

from __future__ import annotations

import contextlib
import random
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np

StatePair = tuple[Callable[[], Any], Callable[[Any], None]]
"""``(get_state, set_state)`` of one more random stream, e.g. ``(torch.get_rng_state, torch.set_rng_state)``.
"""


def unique(owners: Iterable[Any]) -> list[Any]:
    """``owners`` without repeats (by identity), in order."""
    seen: dict[int, Any] = {}
    for owner in owners:
        seen.setdefault(id(owner), owner)
    return list(seen.values())


def env_rng_owners(envs: Iterable[Any]) -> list[Any]:
    """The objects of Gymnasium envs whose ``_np_random`` Generator training may draw from.

    For each env: the env, ``env.unwrapped`` and the env's action and observation spaces, without repeats;
    pass them as ``owners`` to :func:`preserved_random_state`. Duck-typed (no Gymnasium import).

    Args:
        envs: the training envs (e.g. ``vec_env.envs`` of a ``DummyVecEnv``).
    """
    owners: list[Any] = []
    for env in envs:
        owners += [env, getattr(env, "unwrapped", env), env.action_space, env.observation_space]
    return unique(owners)


@contextlib.contextmanager
def preserved_random_state(owners: Iterable[Any] = (), extra: Iterable[StatePair] = ()) -> Iterator[None]:
    """Run a block, then restore every random stream it may have touched.

    Args:
        owners: objects whose ``_np_random`` attribute (a numpy Generator, possibly not created yet) training
            draws from: envs, ``env.unwrapped``, action and observation spaces. A Generator created inside
            the block is removed again.
        extra: more streams as ``(get_state, set_state)`` pairs, saved before and restored after, in order.
    """
    numpy_state = np.random.get_state()
    python_state = random.getstate()
    extra = list(extra)
    extra_states = [get() for get, _ in extra]
    saved = []
    for owner in unique(owners):
        generator = getattr(owner, "_np_random", None)
        state = generator.bit_generator.state if isinstance(generator, np.random.Generator) else None
        saved.append((owner, generator, state))
    try:
        yield
    finally:
        np.random.set_state(numpy_state)
        random.setstate(python_state)
        for (_, set_state), state in zip(extra, extra_states, strict=True):
            set_state(state)
        for owner, generator, state in saved:
            if hasattr(owner, "_np_random"):
                owner._np_random = generator
            if state is not None:
                generator.bit_generator.state = state
