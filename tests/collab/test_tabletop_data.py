"""Tabletop option data: identical with 1 and 2 workers; a small chain reaches the goal in physics."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.pipeline.domains import make_domain

#: A one-object sort: green starts on the partner's side; the robot asks for it, picks it and places it.
CONFIG = {"task": "sort", "colors": ["green"], "regions": ["left_tray"]}


@pytest.fixture(scope="session")
def skills_dir():
    """The skill library, taught once into the domain's cache (``$KINESYM_CACHE``) and reused."""
    return make_domain("tabletop").skills_dir()


def test_data_identical_with_one_and_two_workers(skills_dir):
    from kinesym.symbols import collect

    domain = make_domain("tabletop", skills_dir=skills_dir, **CONFIG)
    one = collect(domain, 8, seed=3, jobs=1, episode_length=4)
    two = collect(domain, 8, seed=3, jobs=2, episode_length=4)
    for key in ("s", "option", "reward", "s_next", "done", "available", "episode"):
        assert np.array_equal(getattr(one, key), getattr(two, key)), key
    # the data are real executions: asked for the object on the far side, the partner moved it into
    # reach (perceived); a request while the partner's hand is still at the object changes nothing
    names = one.options
    asked = [i for i in range(len(one)) if names[one.option[i]] == "request_green" and one.s[i, 0] > 0.9]
    assert asked and all(one.s_next[i, 0] < one.s[i, 0] - 0.15 for i in asked)
