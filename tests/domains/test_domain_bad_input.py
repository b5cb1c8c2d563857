"""Bad states and seeds given to the option domains raise DomainError, never numpy errors."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.domains import make_domain
from kinesym.errors import DomainError


@pytest.mark.parametrize("name", ["playroom", "treasure"])
def test_non_numeric_or_non_finite_states_are_rejected(name):
    env = make_domain(name)
    s = env.reset(0)
    for bad in ["abc", np.full(env.n_state, np.nan), np.where(np.arange(env.n_state) == 1, np.inf, s),
                [object()] * env.n_state]:
        with pytest.raises(DomainError):
            env.available(bad)
        with pytest.raises(DomainError):
            env.is_goal(bad)
    # a list or an int array of the right length is a valid state
    assert env.available(list(s)).shape == (env.n_options,)
    assert env.available(np.zeros(env.n_state, int)).dtype == bool


@pytest.mark.parametrize("seed", [-1, 1.5, "x", True])
def test_bad_seeds_are_rejected(seed):
    with pytest.raises(DomainError, match="seed"):
        make_domain("treasure").reset(seed)


def test_numpy_integer_seeds_match_python_ints():
    env = make_domain("playroom")
    assert np.array_equal(env.reset(np.int64(7)), env.reset(7))
