"""Persistent collection workers: the data set is the same bytes whatever the number of workers."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.domains import make_domain
from kinesym.errors import InvalidParameterError
from kinesym.symbols import collect
from kinesym.symbols.workers import WorkerPool, check_backend


def _bytes(data, path) -> bytes:
    data.save(path)
    return path.read_bytes()


def test_playroom_data_are_byte_identical_with_one_and_two_workers(tmp_path):
    ran: dict[str, list[int]] = {}
    one = collect(make_domain("playroom"), 900, seed=5, jobs=1, episode_length=40)
    two = collect(make_domain("playroom"), 900, seed=5, jobs=2, episode_length=40,
                  on_episode=lambda i, worker: ran.setdefault(worker, []).append(i))
    assert _bytes(one, tmp_path / "one.npz") == _bytes(two, tmp_path / "two.npz")
    # every episode ran once, in worker processes (not here), each worker taking several in turn
    done = sorted(i for v in ran.values() for i in v)
    assert done == list(range(len(done))) and all(w.startswith("pid:") for w in ran)
    assert max(len(v) for v in ran.values()) >= 2


def test_episodes_are_cut_by_index_not_by_batch():
    """A shorter collection is a prefix of a longer one with the same seed (episodes by index)."""
    short = collect(make_domain("treasure"), 150, seed=3, jobs=2, episode_length=30)
    long = collect(make_domain("treasure"), 400, seed=3, jobs=1, episode_length=30)
    for key in ("s", "option", "reward", "s_next", "available", "episode"):
        np.testing.assert_array_equal(getattr(short, key), getattr(long, key)[:150])


def test_pool_runs_episodes_in_the_order_asked_and_checks_its_arguments():
    from kinesym.symbols.data import _episode

    domain = make_domain("playroom")
    with WorkerPool(domain, 2, "loky") as pool:
        out = pool.run(_episode, 1, [3, 1, 2], 20)
    assert [int(e["episode"][0]) for e in out] == [3, 1, 2]
    with pytest.raises(InvalidParameterError, match="needs backend 'ray'"):
        check_backend("loky", "auto")
    with pytest.raises(InvalidParameterError, match="HOST:PORT"):
        check_backend("ray", "localhost")
    with pytest.raises(InvalidParameterError, match="backend must be"):
        WorkerPool(domain, 2, "dask")


def test_run_prefix_returns_the_fewest_first_episodes_that_reach_the_samples():
    from kinesym.symbols.data import _episode

    domain = make_domain("playroom")
    seen: list[tuple[int, int]] = []
    with WorkerPool(domain, 2, "loky") as pool:
        eps = pool.run_prefix(_episode, 4, 25, 130, give_up_after=2, on_progress=lambda d, n: seen.append((d, n)))
    sizes = [len(e["option"]) for e in eps]
    assert [int(e["episode"][0]) for e in eps] == list(range(len(eps)))
    assert sum(sizes) >= 130 > sum(sizes[:-1])  # K is the smallest prefix that reaches the samples
    assert seen[-1][1] == 130 and all(d <= n for d, n in seen) and seen[-1][0] == 130
    with WorkerPool(domain, 1, "sequential") as pool:
        local = pool.run_prefix(_episode, 4, 25, 130, give_up_after=2)
    assert [len(e["option"]) for e in local] == sizes
