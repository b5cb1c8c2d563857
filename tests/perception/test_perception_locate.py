"""locate() on rendered PyBullet frames: centroid vs. ray cast, grasp on the surface, holes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from kinesym.errors import FrameError, ObjectNotFound
from kinesym.perception import locate
from kinesym.types import RGBDFrame

OBJECTS = (("green", "green_box"), ("red", "red_cyl"))


def _surface_point_at_pixel_centroid(scene, frame, obs, name):
    u, v = obs.extra["pixel_centroid"]
    body, hit = scene.ray_hit(frame, u, v)
    assert body == scene.bodies[name], "the pixel centroid must see the object itself"
    return hit


@pytest.mark.parametrize(("color", "name"), OBJECTS)
def test_centroid_is_the_surface_point_at_the_pixel_centroid(two_object_scene, color, name):
    frame, seg = two_object_scene.render(160, 120)
    obs = locate(frame, color)
    hit = _surface_point_at_pixel_centroid(two_object_scene, frame, obs, name)
    assert np.linalg.norm(obs.to_world().centroid - hit) <= 0.01
    truth = seg == two_object_scene.bodies[name]
    assert (obs.mask & truth).sum() >= 0.95 * truth.sum() and (obs.mask & ~truth).sum() == 0
    assert obs.extra["n_components"] == 1


@pytest.mark.parametrize(("color", "name"), OBJECTS)
def test_grasp_points_lie_on_the_object_surface(two_object_scene, color, name):
    frame, _ = two_object_scene.render(320, 240)
    world = locate(frame, color).to_world()
    assert world.grasp is not None and world.grasp.force_closure
    assert two_object_scene.surface_distance(name, world.grasp_points).max() <= 0.01
    width = np.linalg.norm(world.grasp_points[0] - world.grasp_points[1])
    assert 0.03 <= width <= 0.09  # between the smallest side (5 cm) and a diagonal of the objects


def test_state9_and_world_frame(two_object_scene):
    frame, _ = two_object_scene.render(160, 120)
    obs = locate(frame, "green")
    s9 = obs.state9()
    assert s9.shape == (9,) and np.all(np.isfinite(s9))
    world = obs.to_world()
    assert world.frame == "world"
    np.testing.assert_allclose(world.state9()[:3], frame.T_world_camera[:3, :3] @ obs.centroid + frame.T_world_camera[:3, 3])
    # the segmented cloud's centroid is inside the object's bounding box, below the seen surface point
    T = two_object_scene.pose("green_box")
    local = T[:3, :3].T @ (world.extra["cloud_centroid"] - T[:3, 3])
    assert np.all(np.abs(local) <= np.array([0.025, 0.035, 0.05]) + 0.005)


def test_thirty_percent_depth_holes_keep_the_centroid_within_a_centimetre(two_object_scene):
    frame, _ = two_object_scene.render(160, 120)
    rng = np.random.default_rng(4)
    depth = frame.depth.copy()
    holes = rng.random(depth.shape) < 0.30
    depth[holes] = np.where(rng.random(holes.sum()) < 0.5, 0.0, np.nan)
    holed = replace(frame, depth=depth)
    for color, name in OBJECTS:
        obs = locate(holed, color)
        hit = _surface_point_at_pixel_centroid(two_object_scene, frame, obs, name)
        assert np.linalg.norm(obs.to_world().centroid - hit) <= 0.01
        assert np.all(np.isfinite(obs.grasp_points))


def test_hole_at_the_pixel_centroid_uses_the_nearest_object_depth(two_object_scene):
    frame, _ = two_object_scene.render(160, 120)
    first = locate(frame, "green", plan=False)
    u, v = np.round(first.extra["pixel_centroid"]).astype(int)
    depth = frame.depth.copy()
    depth[v - 4 : v + 5, u - 4 : u + 5] = 0.0  # a hole bigger than the median window
    obs = locate(replace(frame, depth=depth), "green", plan=False)
    assert np.linalg.norm(obs.centroid - first.centroid) <= 0.01
    assert obs.grasp is None and np.isnan(obs.grasp_points).all()


def test_two_colours_give_two_distinct_objects_and_a_missing_colour_raises(two_object_scene):
    frame, _ = two_object_scene.render(160, 120)
    green, red = locate(frame, "green", plan=False), locate(frame, "red", plan=False)
    assert not (green.mask & red.mask).any()
    assert np.linalg.norm(green.centroid - red.centroid) > 0.1
    with pytest.raises(ObjectNotFound, match="blue"):
        locate(frame, "blue")


def test_bad_frames_raise_specific_errors(two_object_scene):
    frame, _ = two_object_scene.render(160, 120)
    with pytest.raises(FrameError, match="all holes"):
        locate(replace(frame, depth=np.zeros_like(frame.depth)), "green")
    depth = frame.depth.copy()
    depth[locate(frame, "green", plan=False).mask] = np.nan
    with pytest.raises(ObjectNotFound, match="no valid depth"):
        locate(replace(frame, depth=depth), "green")
    with pytest.raises(FrameError, match="RGBDFrame"):
        locate(frame.rgb, "green")
    with pytest.raises(FrameError, match="does not match"):
        RGBDFrame(frame.rgb, frame.depth[:, :-1], frame.K)
