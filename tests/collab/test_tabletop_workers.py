"""Tabletop option data: the same bytes with one worker and with two persistent workers."""

from __future__ import annotations

import pytest

from kinesym.pipeline.domains import make_domain


@pytest.fixture(scope="module")
def skills_dir():
    """The skill library, taught once into the domain's cache (``$KINESYM_CACHE``) and reused."""
    return make_domain("tabletop").skills_dir()


def test_sort_data_are_byte_identical_with_one_and_two_workers(skills_dir, tmp_path):
    from kinesym.symbols import collect

    domain = make_domain("tabletop", task="sort", skills_dir=skills_dir)
    ran: dict[str, list[int]] = {}
    one = collect(domain, 12, seed=7, jobs=1, episode_length=3)
    two = collect(domain, 12, seed=7, jobs=2, episode_length=3,
                  on_episode=lambda i, worker: ran.setdefault(worker, []).append(i))
    domain.close()
    one.save(tmp_path / "one.npz")
    two.save(tmp_path / "two.npz")
    assert (tmp_path / "one.npz").read_bytes() == (tmp_path / "two.npz").read_bytes()
    # two worker processes, each holding its world across the episodes it was handed
    assert len(ran) == 2 and sum(len(v) for v in ran.values()) >= 4
