"""``kinesym perceive`` on files written from a rendered frame."""

from __future__ import annotations

import json

import cv2
import numpy as np

from kinesym.cli import main
from kinesym.perception import locate


def _write_frame(tmp_path, frame):
    rgb = tmp_path / "rgb.png"
    cv2.imwrite(str(rgb), cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR))
    np.save(tmp_path / "depth.npy", frame.depth)
    cv2.imwrite(str(tmp_path / "depth.png"), np.round(frame.depth * 1000).astype(np.uint16))
    K = frame.K
    return rgb, f"{K[0, 0]},{K[1, 1]},{K[0, 2]},{K[1, 2]}"


def test_perceive_json_matches_locate_and_writes_the_plot(two_object_scene, tmp_path, capsys):
    frame, _ = two_object_scene.render(160, 120)
    rgb, intr = _write_frame(tmp_path, frame)
    plot = tmp_path / "overlay.png"
    code = main(["perceive", str(rgb), str(tmp_path / "depth.npy"), "--intrinsics", intr, "--color", "green",
                 "--json", "--plot", str(plot)])
    assert code == 0
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    np.testing.assert_allclose(payload["state9"], locate(frame, "green").state9(), atol=1e-6)
    assert payload["grasp"]["force_closure"] is True
    img = cv2.imread(str(plot))
    assert img is not None and img.shape[0] > 100


def test_perceive_reads_16_bit_millimetre_png(two_object_scene, tmp_path, capsys):
    frame, _ = two_object_scene.render(160, 120)
    rgb, intr = _write_frame(tmp_path, frame)
    code = main(["perceive", str(rgb), str(tmp_path / "depth.png"), "--intrinsics", intr, "--color", "red",
                 "--depth-scale", "0.001", "--json"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert np.linalg.norm(np.subtract(payload["centroid_m"], locate(frame, "red").centroid)) < 2e-3  # mm rounding


def test_perceive_bad_input_exits_2_with_one_line(two_object_scene, tmp_path, capsys):
    frame, _ = two_object_scene.render(160, 120)
    rgb, _ = _write_frame(tmp_path, frame)
    assert main(["perceive", str(rgb), str(tmp_path / "depth.npy"), "--intrinsics", "1,2,3"]) == 2
    assert "intrinsics" in capsys.readouterr().err
    assert main(["perceive", str(rgb), str(tmp_path / "depth.npy"), "--intrinsics", "100,100,80,60",
                 "--color", "blue"]) == 2
    assert "no blue object" in capsys.readouterr().err
    assert main(["perceive", str(tmp_path / "nope.png"), str(tmp_path / "depth.npy"), "--intrinsics",
                 "100,100,80,60"]) == 2
