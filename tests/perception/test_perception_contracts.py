"""Review hardening: odd but reasonable inputs to the public API and the CLI end in a KinesymError."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from kinesym.cli import main
from kinesym.errors import FrameError, InvalidParameterError, RecognitionError
from kinesym.perception import locate, recognize
from kinesym.perception.model import open3d
from kinesym.types import RGBDFrame

K = np.array([[150.0, 0.0, 80.0], [0.0, 150.0, 60.0], [0.0, 0.0, 1.0]])


def _frame(depth_dtype=np.float32) -> RGBDFrame:
    """A green 31 x 41 px rectangle 0.9 m away in front of a wall at 1 m, with NaN and 0 holes."""
    rgb = np.full((120, 160, 3), 128, np.uint8)
    cv2.rectangle(rgb, (60, 40), (90, 80), (20, 200, 20), -1)
    depth = np.full((120, 160), 1.0, depth_dtype)
    depth[40:81, 60:91] = 0.9
    depth[45:75:2, 62:88:2] = np.nan
    depth[46:76:2, 63:89:2] = 0.0
    return RGBDFrame(rgb, depth, K)


def test_non_numeric_intrinsics_or_pose_raise_frame_error():
    f = _frame()
    with pytest.raises(FrameError, match="K"):
        RGBDFrame(f.rgb, f.depth, "fx fy cx cy")
    with pytest.raises(FrameError, match="T_world_camera"):
        RGBDFrame(f.rgb, f.depth, K, T_world_camera=[["a"] * 4] * 4)


def test_float64_depth_with_holes_matches_float32():
    a, b = locate(_frame(np.float64), "green"), locate(_frame(np.float32), "green")
    np.testing.assert_allclose(a.state9(), b.state9(), atol=1e-6)
    assert abs(a.centroid[2] - 0.9) < 1e-6  # the object's depth, not the wall's or a hole's


def _box_points(n: int = 3000, seed: int = 0) -> np.ndarray:
    """Points on the surface of a 5 x 8 x 11 cm box centred at the origin."""
    rng = np.random.default_rng(seed)
    half = np.array([0.025, 0.04, 0.055])
    pts = rng.uniform(-1.0, 1.0, (n, 3)) * half
    rows, axis = np.arange(n), rng.integers(0, 3, n)
    pts[rows, axis] = np.sign(pts[rows, axis]) * half[axis]
    return pts


def test_recognize_takes_open3d_clouds_and_rejects_degenerate_models():
    o3d = open3d()
    model = _box_points()
    scene = model + [0.02, -0.01, 0.7]
    pose_a, fit_a = recognize(scene, model, remove_plane=False)
    pose_b, fit_b = recognize(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(scene)), model, remove_plane=False)
    np.testing.assert_allclose(pose_a, pose_b, atol=1e-9)
    assert isinstance(fit_b, float) and fit_b == pytest.approx(fit_a)
    assert np.linalg.norm(pose_a[:3, 3] - [0.02, -0.01, 0.7]) < 0.005  # the whole box is in view
    with pytest.raises(InvalidParameterError, match="degenerate"):
        recognize(scene, np.zeros((100, 3)))  # all one point: Qhull would fail deep in Open3D
    with pytest.raises(InvalidParameterError, match="degenerate"):
        recognize(scene, np.c_[np.linspace(0, 0.1, 200), np.zeros(200), np.zeros(200)])
    with pytest.raises(InvalidParameterError, match="no triangles"):
        recognize(scene, o3d.geometry.TriangleMesh())
    with pytest.raises(InvalidParameterError, match="model_points"):
        recognize(scene, "box.ply")
    table = np.c_[np.random.default_rng(1).uniform(-0.3, 0.3, (5000, 2)), np.full(5000, 0.8)]
    with pytest.raises(RecognitionError):
        recognize(table, model)  # only a table: nothing to recognise


def _write(tmp_path) -> tuple[str, str]:
    f = _frame()
    rgb = tmp_path / "rgb.png"
    cv2.imwrite(str(rgb), cv2.cvtColor(f.rgb, cv2.COLOR_RGB2BGR))
    np.save(tmp_path / "depth.npy", f.depth)
    return str(rgb), "150,150,80,60"


def test_perceive_reads_an_h_w_1_depth_array_like_h_w(tmp_path, capsys):
    rgb, intr = _write(tmp_path)
    np.save(tmp_path / "depth3.npy", np.load(tmp_path / "depth.npy")[:, :, None].astype(np.float64))
    states = []
    for name in ("depth.npy", "depth3.npy"):
        assert main(["perceive", rgb, str(tmp_path / name), "--intrinsics", intr, "--json"]) == 0
        states.append(json.loads(capsys.readouterr().out.strip().splitlines()[-1])["state9"])
    np.testing.assert_allclose(states[0], states[1], atol=1e-6)


def test_perceive_no_grasp_json_writes_nulls_not_nan(tmp_path, capsys):
    rgb, intr = _write(tmp_path)
    assert main(["perceive", rgb, str(tmp_path / "depth.npy"), "--intrinsics", intr, "--no-grasp", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert payload["grasp"] is None and payload["grasp_points_m"] == [[None] * 3] * 2
    assert payload["state9"][:3] == pytest.approx(payload["centroid_m"])


@pytest.mark.parametrize("case", ["empty_npy", "missing_rgb", "empty_png_depth", "plot_dir", "plot_format"])
def test_perceive_bad_files_exit_2_with_exactly_one_stderr_line(tmp_path, capfd, case):
    rgb, intr = _write(tmp_path)
    depth = str(tmp_path / "depth.npy")
    extra: list[str] = []
    if case == "empty_npy":
        depth = str(tmp_path / "empty.npy")
        open(depth, "wb").close()
    elif case == "missing_rgb":
        rgb = str(tmp_path / "nope.png")
    elif case == "empty_png_depth":
        depth = str(tmp_path / "empty.png")
        open(depth, "wb").close()
    elif case == "plot_dir":
        extra = ["--plot", str(tmp_path)]
    else:
        extra = ["--plot", str(tmp_path / "overlay.notaformat")]
    assert main(["perceive", rgb, depth, "--intrinsics", intr, *extra]) == 2
    err = capfd.readouterr().err.strip().splitlines()  # capfd: also OpenCV's C-level warnings
    assert len(err) == 1 and err[0].startswith("kinesym perceive: error:"), err
