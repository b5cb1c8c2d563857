"""``kinesym grasp`` on a mask PNG and a CSV: JSON line, figure, one-line errors."""

from __future__ import annotations

import json

import cv2
import numpy as np
from grasp_shapes import box_mask, ellipse

from kinesym.cli import main


def test_mask_png_gives_a_json_grasp_across_the_short_side_and_a_figure(tmp_path, capsys):
    mask_path, plot_path = tmp_path / "box.png", tmp_path / "grasp.png"
    cv2.imwrite(str(mask_path), 255 * box_mask(90, 36, 10))
    code = main(["grasp", str(mask_path), "--json", "--plot", str(plot_path), "--max-width", "60",
                 "--order", "18", "--n-samples", "150", "--friction", "0.4"])
    assert code == 0
    payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    grasp = payload["grasp"]
    assert payload["image_coords"] and payload["order"] == 18
    assert grasp["force_closure"] and abs(grasp["width"] - 36) < 2.5 and grasp["margin_rad"] > 0
    assert plot_path.stat().st_size > 10_000 and cv2.imread(str(plot_path)) is not None


def test_csv_contour_and_one_line_errors(tmp_path, capsys):
    csv = tmp_path / "ellipse.csv"
    np.savetxt(csv, ellipse(30, 12, 200), delimiter=",", header="x,y", comments="")
    assert main(["grasp", str(csv), "--json"]) == 0
    grasp = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["grasp"]
    assert abs(grasp["width"] - 24) < 0.5
    assert main(["grasp", str(csv), "--friction", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("kinesym grasp: error:") and "frictionless" in err[-1]
    assert main(["grasp", str(csv), "--max-width", "5"]) == 2
    assert main(["grasp", str(tmp_path / "missing.csv")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_zero_one_png_and_lossy_jpeg_masks_give_the_same_grasp_as_a_clean_png(tmp_path, capsys):
    """The object is what is brighter than half the maximum: 0/1 masks work, JPEG ringing is background."""
    mask = box_mask(90, 36, 10)
    paths = [tmp_path / "m255.png", tmp_path / "m01.png", tmp_path / "m.jpg"]
    cv2.imwrite(str(paths[0]), 255 * mask)
    cv2.imwrite(str(paths[1]), mask)
    cv2.imwrite(str(paths[2]), 255 * mask, [cv2.IMWRITE_JPEG_QUALITY, 60])
    results = []
    for path in paths:
        assert main(["grasp", str(path), "--json", "--n-samples", "100"]) == 0
        results.append(json.loads(capsys.readouterr().out.strip().splitlines()[-1]))
    assert results[0]["n_points"] == results[1]["n_points"] == results[2]["n_points"]
    for other in results[1:]:
        assert other["grasp"]["width"] == results[0]["grasp"]["width"]
