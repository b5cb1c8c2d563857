"""Correspondence grouping: known poses recovered from synthetic and rendered clouds."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinesym.errors import DependencyError, InvalidParameterError, RecognitionError
from kinesym.perception import ObjectModel, locate, recognize, recognize_detailed
from kinesym.perception.grouping import consistency_matrix, group_correspondences, rigid_fit
from kinesym.perception.model import open3d


def _pose_error(T, T_true):
    dt = np.linalg.norm(T[:3, 3] - T_true[:3, 3])
    return dt, np.rad2deg(Rotation.from_matrix(T[:3, :3].T @ T_true[:3, :3]).magnitude())


def _transform(R, t):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def test_rigid_fit_recovers_a_transform_and_grouping_rejects_outliers():
    rng = np.random.default_rng(0)
    T = _transform(Rotation.from_euler("xyz", [0.4, -0.2, 1.0]).as_matrix(), [0.1, -0.3, 0.8])
    m = rng.uniform(-0.1, 0.1, (60, 3))
    s = m @ T[:3, :3].T + T[:3, 3]
    np.testing.assert_allclose(rigid_fit(m, s), T, atol=1e-9)
    s_bad = s.copy()
    s_bad[::3] = rng.uniform(-0.5, 0.5, (20, 3)) + [0, 0, 0.8]  # a third are wrong matches
    C = consistency_matrix(m, s_bad, 0.005)
    assert C[1, 2] and not C[0, 1]
    best = group_correspondences(m, s_bad, eps=0.005, inlier_m=0.005)[0]
    assert set(best.inliers) == set(range(60)) - set(range(0, 60, 3))
    np.testing.assert_allclose(best.transform, T, atol=1e-9)


def test_recognize_finds_the_object_among_clutter(compound_model):
    rng = np.random.default_rng(1)
    T_true = _transform(Rotation.from_euler("xyz", [0.5, -0.3, 2.0]).as_matrix(), [0.05, -0.02, 0.6])
    obj = compound_model @ T_true[:3, :3].T + T_true[:3, 3]
    o3d = open3d()
    _, seen = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(obj)).hidden_point_removal(np.zeros(3), 100.0)
    obj = obj[np.asarray(seen)]  # what a sensor at the origin sees (Katz et al. 2007)
    table = np.c_[rng.uniform(-0.3, 0.3, (8000, 2)), np.full(8000, 0.75)]
    box = rng.uniform(-0.03, 0.03, (3000, 3))
    box[np.arange(3000), rng.integers(0, 3, 3000)] = 0.03 * rng.choice([-1, 1], 3000)
    scene = np.vstack([obj, table, box + [-0.15, 0.05, 0.65]]) + rng.normal(0, 5e-4, (len(obj) + 11000, 3))
    rec = recognize_detailed(scene, compound_model, voxel_size=0.004)
    dt, dr = _pose_error(rec.pose, T_true)
    assert dt <= 0.005 and dr <= 2.0
    assert rec.fitness > 0.3 and rec.n_clusters >= 1


def test_locate_with_model_recovers_the_rendered_pose(compound_scene, compound_model):
    frame, _ = compound_scene.render(320, 240)
    obs = locate(frame, "yellow", model=ObjectModel.from_points(compound_model, voxel_size=0.004), plan=False)
    T_true = np.linalg.solve(frame.T_world_camera, compound_scene.pose("compound"))
    dt, dr = _pose_error(obs.pose, T_true)
    assert dt <= 0.005 and dr <= 2.0
    np.testing.assert_allclose(obs.to_world().pose, compound_scene.pose("compound"), atol=0.01)
    assert 0 < obs.extra["n_filtered_points"] <= obs.extra["n_cloud_points"]


def test_ransac_baseline_returns_a_rigid_transform(compound_model):
    T_true = _transform(Rotation.from_euler("z", 0.3).as_matrix(), [0.0, 0.0, 0.5])
    scene = compound_model @ T_true[:3, :3].T + T_true[:3, 3]
    pose, fitness = recognize(scene, compound_model, method="ransac", voxel_size=0.005, min_fitness=0.0)
    np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-6)
    assert 0.0 <= fitness <= 1.0


def test_bad_inputs_and_impossible_scenes(compound_model):
    with pytest.raises(InvalidParameterError, match="scene_points"):
        recognize(np.zeros((10, 2)), compound_model)
    with pytest.raises(InvalidParameterError, match="method"):
        recognize(compound_model, compound_model, method="magic")
    rng = np.random.default_rng(2)
    noise = rng.uniform(-1, 1, (3000, 3)) + [0, 0, 3]  # nothing like the model
    with pytest.raises(RecognitionError):
        recognize(noise, compound_model, min_fitness=0.3)


def test_missing_open3d_names_the_library(monkeypatch, compound_model):
    monkeypatch.setitem(sys.modules, "open3d", None)  # what a failed native import looks like
    with pytest.raises(DependencyError, match="Open3D.*libusb-1.0-0"):
        recognize(compound_model, compound_model)


def test_view_based_model_normals_point_outward_and_descriptors_cover_the_object():
    rng = np.random.default_rng(3)
    sphere = rng.normal(size=(4000, 3))
    sphere = 0.05 * sphere / np.linalg.norm(sphere, axis=1, keepdims=True)
    model = ObjectModel.from_points(sphere, voxel_size=0.005, n_views=8)
    assert model.features.shape == (len(model.keypoints), 33)
    assert np.all(np.einsum("ij,ij->i", model.normals, model.keypoints) > 0)  # outward
    down = np.asarray(model.down.points)
    assert np.all(np.einsum("ij,ij->i", np.asarray(model.down.normals), down) > 0)
    assert model.radius == pytest.approx(0.05, rel=0.05)
    # together the views see (almost) the whole sphere
    covered = np.min(np.linalg.norm(down[:, None] - model.keypoints[None, ::3], axis=2), axis=1) < 0.01
    assert covered.mean() > 0.95
    with pytest.raises(InvalidParameterError, match="voxel_size"):
        ObjectModel.from_points(sphere, voxel_size=0.0)


def test_locate_recognises_a_plain_box_up_to_its_symmetry(two_object_scene):
    he = np.array([0.025, 0.035, 0.05])  # the green box's half extents
    rng = np.random.default_rng(5)
    face = rng.choice(3, 5000, p=np.array([he[1] * he[2], he[0] * he[2], he[0] * he[1]]) / 0.003875)
    pts = rng.uniform(-1, 1, (5000, 3))
    pts[np.arange(5000), face] = rng.choice([-1.0, 1.0], 5000)
    frame, _ = two_object_scene.render(640, 480)  # ~3 000 object pixels; at 320x240 (~750) it fails
    world = locate(frame, "green", model=ObjectModel.from_points(pts * he), plan=False).to_world()
    T_true = two_object_scene.pose("green_box")
    flips = (np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1]))
    dt = np.linalg.norm(world.pose[:3, 3] - T_true[:3, 3])
    dr = min(_pose_error(_transform(world.pose[:3, :3] @ S, world.pose[:3, 3]), T_true)[1] for S in flips)
    assert dt <= 0.005 and dr <= 2.0
