"""A plain box (flat faces, uninformative FPFH) recognised from single views, up to its symmetry."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinesym.perception import ObjectModel, recognize_detailed
from kinesym.perception.model import open3d

#: The proper symmetries of a box with three different edges: identity and 180° about each axis.
BOX_FLIPS = (np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1]))


def _box_surface(size, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points uniform on the surface of a box of edges ``size`` (m), centred, shape (n, 3)."""
    he = np.asarray(size) / 2.0
    area = np.array([he[1] * he[2], he[0] * he[2], he[0] * he[1]])
    face = rng.choice(3, n, p=area / area.sum())
    pts = rng.uniform(-1.0, 1.0, (n, 3))
    pts[np.arange(n), face] = rng.choice([-1.0, 1.0], n)
    return pts * he


def _single_view(size, yaw: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The box standing on a table at ``yaw``, seen from 0.5 m at 45° elevation: the visible
    points (hidden-point removal, Katz et al. 2007) in the camera frame, and the true pose."""
    R = Rotation.from_euler("z", yaw).as_matrix()
    T_world_box = np.eye(4)
    T_world_box[:3, :3], T_world_box[:3, 3] = R, [0.0, 0.0, size[2] / 2.0]
    world = np.vstack([_box_surface(size, 20_000, rng) @ R.T + T_world_box[:3, 3],
                       np.c_[rng.uniform(-0.25, 0.25, (30_000, 2)), np.zeros(30_000)]])
    eye = 0.5 * np.array([np.cos(np.pi / 4) * np.cos(0.7), np.cos(np.pi / 4) * np.sin(0.7), np.sin(np.pi / 4)])
    z = -eye / np.linalg.norm(eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    T_world_cam = np.eye(4)
    T_world_cam[:3, :3], T_world_cam[:3, 3] = np.stack([x, np.cross(z, x), z], axis=1), eye
    cam = (world - eye) @ T_world_cam[:3, :3]
    o3d = open3d()
    _, seen = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cam)).hidden_point_removal(np.zeros(3), 1000.0)
    cam = cam[np.asarray(seen)]
    return cam + rng.normal(0.0, 5e-4, cam.shape), np.linalg.solve(T_world_cam, T_world_box)


@pytest.mark.parametrize("size", [(0.04, 0.06, 0.10), (0.06, 0.08, 0.12)])
def test_plain_box_is_recognised_within_5mm_across_yaws(size):
    rng = np.random.default_rng(7)
    model = ObjectModel.from_points(_box_surface(size, 5000, rng), voxel_size=0.005)
    for yaw in np.linspace(0.0, np.pi, 6, endpoint=False) + 0.1:  # a box repeats itself after 180°
        scene, T_true = _single_view(size, yaw, rng)
        rec = recognize_detailed(scene, model, min_fitness=0.0)
        dt = np.linalg.norm(rec.pose[:3, 3] - T_true[:3, 3])
        dr = min(np.rad2deg(Rotation.from_matrix((rec.pose[:3, :3] @ S).T @ T_true[:3, :3]).magnitude())
                 for S in BOX_FLIPS)
        assert dt <= 0.005 and dr <= 2.0, f"size {size}, yaw {yaw:.2f}: {1e3 * dt:.1f} mm, {dr:.1f} deg"
