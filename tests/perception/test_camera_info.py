"""CameraInfo (YAML and JSON, message and calibration-file forms), rigid extrinsics, undistortion."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinesym.errors import FrameError
from kinesym.perception.camera_info import (
    CameraInfo,
    check_rigid,
    load_camera_info,
    load_transform,
    undistort_frame,
)

K = [615.3, 0.0, 322.1, 0.0, 616.8, 238.4, 0.0, 0.0, 1.0]
D = [0.11, -0.23, 0.001, -0.002, 0.05]

ROS1_ECHO = f"""header:
  seq: 12
  stamp: {{secs: 1, nsecs: 5}}
  frame_id: "camera_color_optical_frame"
height: 480
width: 640
distortion_model: "plumb_bob"
D: {D}
K: {K}
R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
P: [615.3, 0.0, 322.1, 0.0, 0.0, 616.8, 238.4, 0.0, 0.0, 0.0, 1.0, 0.0]
binning_x: 0
"""

CALIBRATION_FILE = f"""image_width: 640
image_height: 480
camera_name: realsense
camera_matrix:
  rows: 3
  cols: 3
  data: {K}
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: {D}
"""


def _check(info: CameraInfo) -> None:
    np.testing.assert_array_equal(info.K, np.reshape(K, (3, 3)))
    np.testing.assert_array_equal(info.D, D)
    assert (info.width, info.height, info.distortion_model) == (640, 480, "plumb_bob")
    assert info.distorted


def test_ros1_message_yaml(tmp_path: Path) -> None:
    path = tmp_path / "camera_info.yaml"
    path.write_text(ROS1_ECHO)
    _check(load_camera_info(path))


def test_calibration_file_yaml_with_camera_matrix_data(tmp_path: Path) -> None:
    path = tmp_path / "calib.yml"
    path.write_text(CALIBRATION_FILE)
    _check(load_camera_info(path))


def test_ros2_message_json_lowercase_fields(tmp_path: Path) -> None:
    path = tmp_path / "camera_info.json"
    path.write_text(json.dumps({"header": {"frame_id": "cam"}, "height": 480, "width": 640,
                                "distortion_model": "plumb_bob", "d": D, "k": K}))
    _check(load_camera_info(path))
    path.write_text(json.dumps({"K": np.reshape(K, (3, 3)).tolist(), "width": 640, "height": 480}))
    info = load_camera_info(path)  # nested 3x3 K, no distortion
    np.testing.assert_array_equal(info.K, np.reshape(K, (3, 3)))
    assert not info.distorted


@pytest.mark.parametrize(("text", "message"), [
    ("width: 640\nheight: 480\n", "no K, k or camera_matrix"),
    ("K: [1, 2, 3]\nwidth: 640\nheight: 480\n", "9 numbers"),
    ("K: [-5, 0, 1, 0, 5, 1, 0, 0, 1]\nwidth: 640\nheight: 480\n", "not a pinhole matrix"),
    ("K: [5, 0, 1, 0, 5, 1, 0, 1, 1]\nwidth: 640\nheight: 480\n", "not a pinhole matrix"),
    ("K: [5, 0, 1, 0, 5, 1, 0, 0, 1]\nheight: 480\n", "width must be a positive integer"),
    ("K: [5, 0, 1, 0, 5, 1, 0, 0, 1]\nwidth: 64.5\nheight: 480\n", "width must be a positive integer"),
    ("K: [5, 0, 1, 0, 5, 1, 0, 0, 1]\nwidth: 640\nheight: 480\ndistortion_model: fancy\n", "not supported"),
    ("K: [5, 0, 1, 0, 5, 1, 0, 0, 1]\nwidth: 640\nheight: 480\nD: [1, 2, 3]\n", "3 distortion coefficients"),
    ("K: [5, 0, 1, 0, 5, a, 0, 0, 1]\nwidth: 640\nheight: 480\n", "must be numbers"),
    ("K: [5, 0, 1\n", "not valid YAML"),
    ("- 1\n- 2\n", "expected a mapping"),
])
def test_bad_camera_info(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(FrameError, match=message):
        load_camera_info(path)
    with pytest.raises(FrameError, match="no such file"):
        load_camera_info(tmp_path / "missing.yaml")


def _rigid(seed: int) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=seed).as_matrix()
    T[:3, 3] = np.random.default_rng(seed).normal(size=3)
    return T


def test_transform_json_and_csv_forms(tmp_path: Path) -> None:
    T = _rigid(0)
    forms = {
        "nested.json": json.dumps(T.tolist()),
        "flat.json": json.dumps(T.ravel().tolist()),
        "keyed.json": json.dumps({"T_world_camera": T.tolist()}),
        "comma.csv": "\n".join(",".join(repr(float(v)) for v in row) for row in T),
        "spaces.csv": "# camera to world\n" + "\n".join(" ".join(repr(float(v)) for v in row) for row in T),
    }
    for name, text in forms.items():
        (tmp_path / name).write_text(text)
        np.testing.assert_array_equal(load_transform(tmp_path / name), T, err_msg=name)


@pytest.mark.parametrize(("change", "message"), [
    (lambda T: T * np.diag([2.0, 2.0, 2.0, 1.0]), "not a rigid transform"),
    (lambda T: T @ np.diag([1.0, 1.0, -1.0, 1.0]), "not a rigid transform"),  # a reflection
    (lambda T: T + np.array([[0, 0, 0, 0]] * 3 + [[0, 0, 0.5, 0]]), "bottom row"),
    (lambda T: T[:3], "16 numbers"),
])
def test_non_rigid_transforms_are_refused(tmp_path: Path, change, message: str) -> None:
    path = tmp_path / "T.json"
    path.write_text(json.dumps(np.asarray(change(_rigid(1))).tolist()))
    with pytest.raises(FrameError, match=message):
        load_transform(path)
    with pytest.raises(FrameError, match="non-finite"):
        check_rigid(np.full((4, 4), np.nan), "T")


def test_undistortion_moves_features_back_to_their_pinhole_pixels() -> None:
    """Distort an image of dots with OpenCV's model, undistort it, find the dots again."""
    w, h = 320, 240
    Km = np.array([[300.0, 0, 160], [0, 300.0, 120], [0, 0, 1]])
    Dm = np.array([-0.25, 0.08, 0.0, 0.0, 0.0])
    dots = np.array([[40.0, 30.0], [280.0, 40.0], [160.0, 120.0], [60.0, 200.0], [270.0, 210.0]])
    ideal = np.zeros((h, w, 3), np.uint8)
    for u, v in dots:
        cv2.circle(ideal, (int(u), int(v)), 4, (255, 255, 255), -1)
    # the distorted image: pixel (u_d, v_d) shows the ideal image at its undistorted position
    grid = np.stack(np.meshgrid(np.arange(w), np.arange(h)), -1).reshape(-1, 1, 2).astype(np.float64)
    und = cv2.undistortPoints(grid, Km, Dm, P=Km).reshape(h, w, 2).astype(np.float32)
    distorted = cv2.remap(ideal, und[..., 0], und[..., 1], cv2.INTER_LINEAR)
    depth = np.full((h, w), 1.0, np.float32)
    info = CameraInfo(K=Km, D=Dm, width=w, height=h)
    rgb_u, depth_u = undistort_frame(distorted, depth, info)
    for u, v in dots:
        win = rgb_u[int(v) - 8:int(v) + 9, int(u) - 8:int(u) + 9, 0].astype(float)
        ys, xs = np.nonzero(win > 128)
        assert xs.size, (u, v)
        assert abs(xs.mean() - 8) < 1.0 and abs(ys.mean() - 8) < 1.0
        assert not distorted[int(v), int(u), 0] > 128 or np.hypot(u - 160, v - 120) < 20  # corners did move
    assert set(np.unique(depth_u)) <= {0.0, 1.0}  # nearest neighbour: no invented depths
    with pytest.raises(FrameError, match="320×240"):
        undistort_frame(distorted[:100], depth[:100], info)
