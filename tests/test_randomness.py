"""preserved_random_state restores numpy, random, Generators of owners and extra streams."""

import random

import numpy as np

from synbench.randomness import preserved_random_state


class Owner:
    pass


def test_every_stream_is_restored_and_new_generators_removed():
    np.random.seed(1)
    random.seed(2)
    owner, fresh = Owner(), Owner()
    owner._np_random = np.random.default_rng(3)
    fresh._np_random = None
    extra = {"state": 10}
    expected = (np.random.random(), random.random(), owner._np_random.random())
    np.random.seed(1)
    random.seed(2)
    owner._np_random = np.random.default_rng(3)
    with preserved_random_state(
        [owner, owner, fresh], [(lambda: extra["state"], lambda s: extra.update(state=s))]
    ):
        np.random.random(), random.random(), owner._np_random.random()
        fresh._np_random = np.random.default_rng(9)
        extra["state"] = 99
    assert (np.random.random(), random.random(), owner._np_random.random()) == expected
    assert fresh._np_random is None and extra["state"] == 10
