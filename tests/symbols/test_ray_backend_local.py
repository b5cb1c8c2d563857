"""The [ray] extra: the same collection through the Ray backend on a real local Ray instance.

It runs in its own interpreter: Ray keeps its connection and authentication state per process, so
a local instance and the two-node cluster test cannot share the test session's process.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = """
import numpy as np, ray
from kinesym.domains import make_domain
from kinesym.symbols import collect
ray.init(address="local", num_cpus=2, include_dashboard=False)
try:
    a = collect(make_domain("treasure"), 400, seed=2, jobs=2, backend="ray", episode_length=40)
finally:
    ray.shutdown()
b = collect(make_domain("treasure"), 400, seed=2, jobs=1, episode_length=40)
np.testing.assert_array_equal(a.s_next, b.s_next)
np.testing.assert_array_equal(a.option, b.option)
print("identical", len(a))
"""


def test_ray_backend_gives_the_same_data_as_loky():
    pytest.importorskip("ray")  # the only optional-dependency skip: Ray is a large extra
    src = str(Path(__file__).resolve().parents[2] / "src")
    env = {**os.environ, "PYTHONPATH": src}
    done = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip().splitlines()[-1] == "identical 400"
