"""The scripted teacher's reach geometry: smooth, ends on the target along the approach axis."""

from __future__ import annotations

import numpy as np

from kinesym.sim.min_jerk import min_jerk
from kinesym.sim.teacher import reach_path


def test_min_jerk_starts_and_ends_at_rest():
    tau = np.linspace(0, 1, 1001)
    s = min_jerk(tau)
    assert s[0] == 0.0 and s[-1] == 1.0
    assert np.all(np.diff(s) >= 0)
    v = np.gradient(s, tau)
    assert abs(v[0]) < 1e-2 and abs(v[-1]) < 1e-2
    assert np.argmax(v) == 500  # bell-shaped speed, peak at mid-time (Flash & Hogan 1985)


def test_reach_path_ends_on_target_coming_along_the_approach_axis():
    start, target = np.array([0.30, -0.80, 0.25]), np.array([0.65, -0.30, -0.15])
    axis = np.array([0.0, 0.0, -1.0])
    pts, arc, pre_arc = reach_path(start, target, axis, approach_m=0.1, lift_m=0.05,
                                   via_offset=np.array([0.02, -0.01, 0.03]))
    np.testing.assert_allclose(pts[0], start)
    np.testing.assert_allclose(pts[-1], target)
    assert np.all(np.diff(arc) >= 0) and arc[0] == 0.0 and arc[-1] == 1.0
    assert 0.0 < pre_arc < 1.0
    final = pts[arc > pre_arc + 1e-9]
    np.testing.assert_allclose(final[:, :2], np.broadcast_to(target[:2], final[:, :2].shape), atol=1e-9)  # straight down onto the target
    # the Bézier arrives tangent to the approach axis: the last transport steps already point down
    step = pts[arc < pre_arc][-1] - pts[arc < pre_arc][-5]
    assert step @ axis / np.linalg.norm(step) > 0.95
