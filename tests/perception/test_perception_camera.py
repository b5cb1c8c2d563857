"""Pinhole maths and the OpenGL/PyBullet bridge, checked against PyBullet itself."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kinesym.errors import FrameError, InvalidParameterError
from kinesym.perception.camera import (
    T_world_camera_from_view_matrix,
    backproject,
    depth_from_opengl_buffer,
    depth_near,
    intrinsics,
    intrinsics_from_fov,
    intrinsics_from_projection,
    point_cloud,
    project,
    view_matrix_from_T_world_camera,
)
from kinesym.types import RGBDFrame


def test_fov_intrinsics_match_projection_matrix(camera_setup):
    FOV_DEG, NEAR, FAR = camera_setup["fov_deg"], camera_setup["near"], camera_setup["far"]
    for w, h in ((160, 120), (321, 200)):
        proj = p.computeProjectionMatrixFOV(FOV_DEG, w / h, NEAR, FAR)
        np.testing.assert_allclose(intrinsics_from_fov(w, h, FOV_DEG), intrinsics_from_projection(proj, w, h), atol=1e-4)
        K = intrinsics_from_fov(w, h, FOV_DEG, renderer="opengl")
        assert K[0, 2] == pytest.approx((w - 1) / 2) and K[1, 2] == pytest.approx((h - 1) / 2)


def test_depth_buffer_inverts_the_perspective_mapping(camera_setup):
    NEAR, FAR = camera_setup["near"], camera_setup["far"]
    z = np.array([[0.06, 0.5], [1.3, 2.9]])
    buf = (FAR + NEAR - 2 * FAR * NEAR / z) / (FAR - NEAR) * 0.5 + 0.5  # OpenGL window depth of z
    np.testing.assert_allclose(depth_from_opengl_buffer(buf, NEAR, FAR), z, rtol=1e-5)
    assert depth_from_opengl_buffer(np.ones((2, 2)), NEAR, FAR).max() == 0.0  # background = hole
    with pytest.raises(InvalidParameterError, match="near"):
        depth_from_opengl_buffer(buf, 1.0, 0.5)


def test_view_matrix_round_trip_and_axes(camera_setup):
    EYE, TARGET, UP = camera_setup["eye"], camera_setup["target"], camera_setup["up"]
    view = p.computeViewMatrix(EYE, TARGET, UP)
    T = T_world_camera_from_view_matrix(view)
    np.testing.assert_allclose(T[:3, 3], EYE, atol=1e-6)
    forward = np.subtract(TARGET, EYE) / np.linalg.norm(np.subtract(TARGET, EYE))
    np.testing.assert_allclose(T[:3, 2], forward, atol=1e-6)  # optical z looks at the target
    assert T[:3, 1] @ np.asarray(UP) < 0  # optical y points down
    np.testing.assert_allclose(view_matrix_from_T_world_camera(T), view, atol=1e-6)


@settings(max_examples=50, deadline=None)
@given(st.floats(-0.5, 0.5), st.floats(-0.4, 0.4), st.floats(0.1, 4.0))
def test_project_inverts_backproject(x, y, z):
    K = intrinsics(500.0, 480.0, 319.5, 241.0)
    uv = project(np.array([[x, y, z]]), K)
    np.testing.assert_allclose(backproject(uv[:, 0], uv[:, 1], np.array([z]), K), [[x, y, z]], atol=1e-9)


def test_rendered_table_pixels_back_project_onto_the_table(two_object_scene):
    frame, seg = two_object_scene.render(160, 120)
    pts, pix = point_cloud(frame.depth, frame.K, seg == two_object_scene.bodies["table"])
    world = pts @ frame.T_world_camera[:3, :3].T + frame.T_world_camera[:3, 3]
    assert len(world) > 5000
    assert np.abs(world[:, 2]).max() < 1e-3  # the table top is z = 0


def test_rendered_body_centre_projects_onto_its_pixels(two_object_scene):
    frame, seg = two_object_scene.render(160, 120)
    T = two_object_scene.pose("green_box")
    top = T[:3, 3] + T[:3, 2] * 0.05  # centre of the box's top face
    cam = np.linalg.solve(frame.T_world_camera, np.r_[top, 1.0])[:3]
    u, v = project(cam[None], frame.K)[0]
    assert seg[int(round(v)), int(round(u))] == two_object_scene.bodies["green_box"]
    body, hit = two_object_scene.ray_hit(frame, u, v)
    assert body == two_object_scene.bodies["green_box"]
    assert np.linalg.norm(hit - top) < 3e-3


def test_depth_near_uses_support_and_falls_back_to_nearest():
    depth = np.zeros((10, 10), np.float32)
    support = np.zeros((10, 10), bool)
    support[7:, 7:] = True
    depth[7:, 7:] = 2.0
    depth[0, 0] = 9.0  # valid but off the support: never used
    assert depth_near(depth, 1.0, 1.0, support, radius_px=1) == 2.0


def test_bad_intrinsics_and_frames_raise_frame_errors():
    with pytest.raises(FrameError, match="fx"):
        intrinsics(np.nan, 1.0, 0.0, 0.0)
    rgb = np.zeros((4, 5, 3), np.uint8)
    with pytest.raises(FrameError, match="does not match"):
        RGBDFrame(rgb, np.ones((4, 4), np.float32), np.eye(3))
    with pytest.raises(FrameError, match="uint8"):
        RGBDFrame(rgb.astype(float), np.ones((4, 5), np.float32), np.eye(3))
    with pytest.raises(FrameError, match="K"):
        RGBDFrame(rgb, np.ones((4, 5), np.float32), np.full((3, 3), np.inf))
    with pytest.raises(InvalidParameterError, match="projection"):
        intrinsics_from_projection(np.zeros(9), 4, 4)
