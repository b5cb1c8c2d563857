"""Shared small fixtures for the ProMP tests."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.promp import ProMP
from kinesym.promp.synthetic import reach_demos


@pytest.fixture(scope="module")
def demos():
    return reach_demos(12, steps=(40, 60), seed=3)


@pytest.fixture(scope="module")
def model(demos):
    return ProMP(n_basis=6).fit(demos)


def _random_promp(n_dims: int = 3, n_basis: int = 4, seed: int = 0) -> ProMP:
    """A small fitted model on random smooth trajectories (generic, dense covariance)."""
    rng = np.random.default_rng(seed)
    z = np.linspace(0, 1, 30)
    trajs = []
    for _ in range(8):
        coef = rng.normal(size=(3, n_dims))
        trajs.append(np.stack([np.ones_like(z), z, z**2], axis=1) @ coef + 0.01 * rng.normal(size=(30, n_dims)))
    return ProMP(n_basis=n_basis).fit(trajs)


@pytest.fixture
def random_promp():
    """Factory ``random_promp(n_dims=3, n_basis=4, seed=0) -> ProMP``."""
    return _random_promp
