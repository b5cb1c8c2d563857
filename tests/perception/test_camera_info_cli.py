"""``kinesym perceive`` on a real-camera-style frame: 16-bit mm depth PNG, CameraInfo, extrinsics, model."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinesym.cli import main
from kinesym.perception import locate
from kinesym.perception.model import open3d

BOX_HALF = np.array([0.025, 0.035, 0.05])  # the green box of the two-object scene
#: The proper symmetries of a box with three different edges.
BOX_FLIPS = (np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1]))


def _write_frame(tmp: Path, frame) -> tuple[Path, Path, Path]:
    """colour PNG, 16-bit depth PNG in millimetres, CameraInfo YAML of ``frame``."""
    rgb, depth = tmp / "rgb.png", tmp / "depth.png"
    cv2.imwrite(str(rgb), cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR))
    mm = np.round(np.nan_to_num(frame.depth) * 1000.0).astype(np.uint16)
    cv2.imwrite(str(depth), mm)
    assert cv2.imread(str(depth), cv2.IMREAD_UNCHANGED).dtype == np.uint16
    h, w = frame.depth.shape
    info = tmp / "camera_info.yaml"
    info.write_text(f"width: {w}\nheight: {h}\ndistortion_model: plumb_bob\nD: [0, 0, 0, 0, 0]\n"
                    f"K: {frame.K.ravel().tolist()}\n")
    return rgb, depth, info


def _perceive(capsys, *args: str) -> dict:
    assert main(["perceive", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_16_bit_depth_round_trip_with_camera_info(two_object_scene, tmp_path, capsys) -> None:
    frame, _ = two_object_scene.render(160, 120)
    rgb, depth, info = _write_frame(tmp_path, frame)
    payload = _perceive(capsys, str(rgb), str(depth), "--camera-info", str(info), "--depth-scale", "0.001",
                        "--color", "red")
    ref = locate(frame, "red")
    assert payload["frame"] == "camera"
    assert np.linalg.norm(np.subtract(payload["centroid_m"], ref.centroid)) < 2e-3  # mm quantisation
    # the wrong scale is visible: metres read as millimetres put the object 1000x nearer
    wrong = _perceive(capsys, str(rgb), str(depth), "--camera-info", str(info), "--depth-scale", "0.000001",
                      "--color", "red")
    assert wrong["centroid_m"][2] == pytest.approx(ref.centroid[2] / 1000.0, rel=0.01)


@pytest.mark.parametrize("form", ["json", "csv"])
def test_extrinsics_put_the_output_in_the_world(two_object_scene, tmp_path, capsys, form: str) -> None:
    frame, _ = two_object_scene.render(160, 120)
    rgb, depth, info = _write_frame(tmp_path, frame)
    T = frame.T_world_camera
    path = tmp_path / f"T.{form}"
    path.write_text(json.dumps(T.tolist()) if form == "json" else
                    "\n".join(",".join(str(float(v)) for v in row) for row in T))
    payload = _perceive(capsys, str(rgb), str(depth), "--camera-info", str(info), "--T-world-camera", str(path),
                        "--color", "green")
    assert payload["frame"] == "world"
    np.testing.assert_allclose(payload["T_world_camera"], T)
    world = locate(frame, "green").to_world()
    assert np.linalg.norm(np.subtract(payload["centroid_m"], world.centroid)) < 2e-3
    box = two_object_scene.pose("green_box")[:3, 3]
    assert np.linalg.norm(np.subtract(payload["centroid_m"][:2], box[:2])) < 0.04  # the visible surface, near the box
    assert 0.0 < payload["centroid_m"][2] < 0.11  # on the table, not in camera coordinates (z ~ 0.5 m)


def _box_model_files(tmp: Path) -> list[Path]:
    o3d = open3d()
    rng = np.random.default_rng(5)
    area = np.array([BOX_HALF[1] * BOX_HALF[2], BOX_HALF[0] * BOX_HALF[2], BOX_HALF[0] * BOX_HALF[1]])
    face = rng.choice(3, 5000, p=area / area.sum())
    pts = rng.uniform(-1, 1, (5000, 3))
    pts[np.arange(5000), face] = rng.choice([-1.0, 1.0], 5000)
    pcd = tmp / "box.pcd"
    o3d.io.write_point_cloud(str(pcd), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts * BOX_HALF)))
    mesh = o3d.geometry.TriangleMesh.create_box(*(2 * BOX_HALF))
    mesh.translate(-BOX_HALF)
    ply = tmp / "box.ply"
    o3d.io.write_triangle_mesh(str(ply), mesh)
    return [pcd, ply]


def test_model_is_recognised_and_its_6d_pose_reported(two_object_scene, tmp_path, capsys) -> None:
    frame, _ = two_object_scene.render(640, 480)  # a plain box needs ~3 000 object pixels
    rgb, depth, info = _write_frame(tmp_path, frame)
    T_path = tmp_path / "T.json"
    T_path.write_text(json.dumps(frame.T_world_camera.tolist()))
    T_true = two_object_scene.pose("green_box")
    for model in _box_model_files(tmp_path):
        payload = _perceive(capsys, str(rgb), str(depth), "--camera-info", str(info), "--T-world-camera",
                            str(T_path), "--color", "green", "--model", str(model), "--no-grasp")
        pose = payload["pose_6d"]
        assert pose["frame"] == "world"
        R = Rotation.from_quat(pose["quaternion_xyzw"]).as_matrix()
        np.testing.assert_allclose(R, np.asarray(pose["matrix"])[:3, :3], atol=1e-9)
        dt = np.linalg.norm(np.subtract(pose["position_m"], T_true[:3, 3]))
        dr = min(np.rad2deg(Rotation.from_matrix((R @ S).T @ T_true[:3, :3]).magnitude()) for S in BOX_FLIPS)
        assert dt < 0.005 and dr < 3.0, f"{model.name}: {dt * 1e3:.1f} mm, {dr:.1f} deg"
        assert payload["fitness"] > 0.2


def test_bad_calibration_inputs_exit_2_with_one_line(two_object_scene, tmp_path, capsys) -> None:
    frame, _ = two_object_scene.render(160, 120)
    rgb, depth, info = _write_frame(tmp_path, frame)
    scaled = tmp_path / "scaled.json"
    scaled.write_text(json.dumps((2.0 * np.eye(4) + np.diag([0, 0, 0, -1.0])).tolist()))
    small = tmp_path / "small.yaml"
    small.write_text(info.read_text().replace("width: 160", "width: 320"))
    cases = [
        (["--camera-info", str(info), "--T-world-camera", str(scaled)], "not a rigid transform"),
        (["--camera-info", str(small)], "320×120 images, the frame is 160×120"),
        (["--camera-info", str(info), "--model", str(tmp_path / "none.ply")], "no such file"),
        (["--camera-info", str(info), "--model", str(rgb)], "expected a .ply or .pcd"),
        (["--intrinsics", "100,100,80,60", "--camera-info", str(info)], "not allowed with argument"),
    ]
    for extra, message in cases:
        try:
            code = main(["perceive", str(rgb), str(depth), *extra])
        except SystemExit as exc:  # argparse usage errors
            code = exc.code
        assert code == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and message in err, err
