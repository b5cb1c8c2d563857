"""The chest RGB-D camera: registered depth that back-projects onto the scene geometry."""

from __future__ import annotations

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError
from kinesym.perception.camera import backproject
from kinesym.sim.camera import ChestCamera
from kinesym.sim.world import COLORS, TABLE_TOP_Z, ObjectSpec, Placement


def _to_world(frame, rows, cols):
    pts = backproject(cols, rows, frame.depth[rows, cols], frame.K)
    T = frame.T_world_camera
    return pts @ T[:3, :3].T + T[:3, 3]


def test_frame_layout_and_intrinsics():
    cam = ChestCamera.for_robot("baxter", 160, 120)
    assert cam.K[0, 0] == pytest.approx(cam.K[1, 1])  # square pixels
    hfov = np.degrees(2 * np.arctan(80 / cam.K[0, 0]))
    assert hfov == pytest.approx(70.6, abs=0.01)  # Kinect v2 depth camera
    with pytest.raises(InvalidParameterError, match="camera size"):
        ChestCamera.for_robot("baxter", 8, 8)


def test_depth_is_registered_and_lands_on_the_table_and_the_object(clean_world):
    body = clean_world.add_object(ObjectSpec(color="green"), Placement(0.65, -0.30, 0.0, "vertical"))
    clean_world.settle(0.05)
    frame, seg = ChestCamera.for_robot("baxter", 160, 120).render(clean_world.client, segmentation=True)
    assert frame.rgb.shape == (120, 160, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (120, 160) and frame.depth.dtype == np.float32
    rows, cols = np.nonzero((seg == clean_world.table) & (frame.depth > 0))
    table_pts = _to_world(frame, rows, cols)
    # the table box's top face is most of what is seen of it; nothing of it lies above the top
    assert np.mean(np.abs(table_pts[:, 2] - TABLE_TOP_Z) < 2e-3) > 0.5
    assert np.all(table_pts[:, 2] < TABLE_TOP_Z + 2e-3)
    rows, cols = np.nonzero(seg == body)
    assert rows.size > 10
    obj_pts = _to_world(frame, rows, cols)
    # every visible object point lies on the cylinder (radius 2 cm, 10 cm tall)
    radial = np.hypot(obj_pts[:, 0] - 0.65, obj_pts[:, 1] + 0.30)
    assert np.all(radial < 0.02 + 3e-3)
    assert np.all((obj_pts[:, 2] > TABLE_TOP_Z - 3e-3) & (obj_pts[:, 2] < TABLE_TOP_Z + 0.10 + 3e-3))
    # and it renders in its pure colour: green dominates there
    rgb = frame.rgb[rows, cols].astype(float)
    assert np.mean(rgb[:, 1] > rgb[:, 0] + 40) > 0.9
    assert COLORS["green"][1] > COLORS["green"][0]


def test_depth_noise_is_seeded(clean_world):
    a = ChestCamera.for_robot("baxter", 64, 48, depth_noise=0.002, seed=3).render(clean_world.client)
    b = ChestCamera.for_robot("baxter", 64, 48, depth_noise=0.002, seed=3).render(clean_world.client)
    c = ChestCamera.for_robot("baxter", 64, 48, depth_noise=0.0).render(clean_world.client)
    np.testing.assert_array_equal(a.depth, b.depth)
    assert np.any(a.depth != c.depth)


def test_cached_camera_reuses_a_frame_only_while_nothing_moved(clean_world):
    from kinesym.sim.camera import CachedCamera

    body = clean_world.add_object(ObjectSpec(color="green"), Placement(0.65, -0.30, 0.0, "vertical"))
    clean_world.settle(0.05)
    plain, cached = ChestCamera.for_robot("baxter", 160, 120), CachedCamera(ChestCamera.for_robot("baxter", 160, 120))
    first = cached.render(clean_world.client)
    again = cached.render(clean_world.client)
    assert again is first and (cached.renders, cached.reuses) == (1, 1)
    assert not first.rgb.flags.writeable  # a shared frame cannot be changed by one of its readers
    # a teleport (no physics step) of the object, then of the arm: each is seen at once
    import pybullet as p

    p.resetBasePositionAndOrientation(body, [0.60, -0.20, TABLE_TOP_Z + 0.05], [0, 0, 0, 1],
                                      physicsClientId=clean_world.client)
    moved = cached.render(clean_world.client)
    assert cached.renders == 2 and np.array_equal(moved.rgb, plain.render(clean_world.client).rgb)
    assert not np.array_equal(moved.rgb, first.rgb)
    q = clean_world.robot.joint_positions()
    clean_world.robot.reset_arm(q + 0.3)
    arm = cached.render(clean_world.client)
    assert cached.renders == 3 and np.array_equal(arm.depth, plain.render(clean_world.client).depth)
    clean_world.robot.reset_arm(q)
