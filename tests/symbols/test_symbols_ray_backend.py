"""The [ray] extra: the same collection through joblib's Ray backend (real local Ray only)."""

from __future__ import annotations

import numpy as np
import pytest


def test_ray_backend_gives_the_same_data_as_loky():
    ray = pytest.importorskip("ray")  # the only optional-dependency skip: Ray is a large extra
    from kinesym.domains import make_domain
    from kinesym.symbols import collect

    # a new local instance: never join a cluster another test (or user) left running here
    ray.init(address="local", num_cpus=2, include_dashboard=False, ignore_reinit_error=True)
    try:
        a = collect(make_domain("treasure"), 400, seed=2, jobs=2, backend="ray", episode_length=40)
    finally:
        ray.shutdown()
    b = collect(make_domain("treasure"), 400, seed=2, jobs=1, episode_length=40)
    np.testing.assert_array_equal(a.s_next, b.s_next)
    np.testing.assert_array_equal(a.option, b.option)
