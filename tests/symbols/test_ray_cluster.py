"""Collection on a real two-node Ray cluster (``ray start`` twice on this machine) via ``address``."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from ray_cluster import LocalCluster, ray_executable  # noqa: E402

#: A one-object serve task: short episodes, a few options each.
CONFIG = {"task": "serve", "colors": ["green"], "serve": "green"}


@pytest.fixture(scope="module")
def skills_dir():
    from kinesym.pipeline.domains import make_domain

    return make_domain("tabletop").skills_dir()


def test_tabletop_collection_spreads_over_both_nodes_and_matches_sequential(tmp_path, skills_dir, monkeypatch):
    pytest.importorskip("ray")  # the [ray] extra
    if ray_executable() is None:
        pytest.skip("the ray command is not installed")
    import kinesym
    from kinesym.pipeline.domains import make_domain
    from kinesym.symbols import collect

    src = str(Path(kinesym.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [src, os.environ.get("PYTHONPATH")]))}
    cluster = LocalCluster(tmp_path / "ray", env=env)
    try:
        cluster.start()
    except RuntimeError as exc:
        cluster.stop()
        pytest.skip(f"Ray cannot start a cluster here: {str(exc)[:300]}")
    for key, value in cluster.client_env().items():
        monkeypatch.setenv(key, value)
    ran: dict[str, list[int]] = {}
    domain = make_domain("tabletop", skills_dir=skills_dir, **CONFIG)
    try:
        on_cluster = collect(domain, 8, seed=4, jobs=2, backend="ray", address=cluster.address, episode_length=2,
                             on_episode=lambda i, worker: ran.setdefault(worker, []).append(i))
    finally:
        cluster.stop()
    assert not cluster.alive()  # both nodes' process groups are gone (and nothing else was signalled)
    assert len(ran) == 2 and all(w.startswith("node:") for w in ran)  # one actor on each node did work
    sequential = collect(domain, 8, seed=4, jobs=1, episode_length=2)
    domain.close()
    for key in ("s", "option", "reward", "s_next", "done", "available", "episode"):
        np.testing.assert_array_equal(getattr(on_cluster, key), getattr(sequential, key), err_msg=key)
