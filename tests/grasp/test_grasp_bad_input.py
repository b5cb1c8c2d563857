"""Bad contours and parameters raise specific KinesymErrors naming the problem."""

from __future__ import annotations

import numpy as np
import pytest
from grasp_shapes import box_mask, circle, mask_contour

from kinesym.errors import ContourError, ContourFileError, InvalidParameterError, KinesymError
from kinesym.grasp import fit_efd, plan_grasp
from kinesym.grasp.contour import as_contour, load_contour, self_crossings

SQUARE = np.array([[0, 0], [2, 0], [4, 0], [4, 4], [0, 4]], float)


@pytest.mark.parametrize(
    ("contour", "words"),
    [
        (SQUARE[:4], "at least 5"),
        (np.vstack([SQUARE[:4], SQUARE[:1], SQUARE[:1]]), "at least 5"),  # duplicates do not count
        (np.c_[np.arange(10.0), 2 * np.arange(10.0)], "collinear"),
        (np.array([[0, 0], [1, 1], [2, 0], [3, 1], [2, 0], [1, 1]], float), "zero net area"),  # out and back
        (np.where(np.arange(10)[:, None] == 3, np.nan, circle(n=10)), "NaN/inf at point 3"),
        (np.where(np.arange(10)[:, None] == 4, np.inf, circle(n=10)), "NaN/inf at point 4"),
        (circle() * 1e6, "absurd size"),
        (circle() * 1e-9, "absurd size"),
        (np.zeros((10, 3)), "shape"),
        ([["a", "b"]] * 6, "numeric"),
        (np.zeros((0, 2)), "at least 5"),
    ],
)
def test_degenerate_contours_raise_contour_error(contour, words):
    with pytest.raises(ContourError, match=words):
        as_contour(contour)
    with pytest.raises(ContourError):
        plan_grasp(contour)


def test_symmetric_figure_eight_has_zero_net_area():
    t = 2 * np.pi * (np.arange(300) + 0.5) / 300
    with pytest.raises(ContourError, match="zero net area"):
        fit_efd(np.c_[np.sin(t), np.sin(2 * t)])


def test_self_intersecting_contour_is_detected_and_rejected():
    # a lopsided figure-eight: nonzero net area, one crossing
    t = 2 * np.pi * (np.arange(400) + 0.5) / 400
    x, y = np.sin(t), np.sin(2 * t) * (1.5 + np.cos(t))
    contour = 40 * np.c_[x + 0.6 * np.sin(t) ** 2, y]
    assert self_crossings(contour).shape[0] >= 1
    with pytest.raises(ContourError, match="self-intersecting"):
        plan_grasp(contour)


def test_crossing_test_ignores_touching_edges_and_finds_a_bowtie():
    assert self_crossings(np.array([[0, 0], [1, 1], [1, 0], [0, 1.0]])).tolist() == [[0, 2]]
    assert self_crossings(circle(n=50)).shape == (0, 2)
    assert self_crossings(circle(n=1200), chunk=100).shape == (0, 2)  # chunked path agrees


@pytest.mark.parametrize("seed", range(3))
def test_sweep_crossing_test_equals_the_dense_one(seed):
    """Long polylines test only bounding-box-overlapping pairs; the result must not change."""
    rng = np.random.default_rng(seed)
    for n in (6, 40, 150):
        for pts in (rng.normal(size=(n, 2)), rng.integers(0, 6, size=(n, 2)).astype(float)):
            dense = self_crossings(pts, chunk=10**6)
            assert np.array_equal(self_crossings(pts, chunk=3), dense)
    big = circle(100.0, 20000)
    big[[5000, 15000]] = big[[15000, 5000]]  # swap two far points: four edges now cross
    assert self_crossings(big).shape[0] >= 2 and self_crossings(circle(100.0, 20000)).shape == (0, 2)


def test_model_loop_from_a_one_pixel_protrusion_is_handled_not_fatal():
    mask = box_mask(80, 40)
    mask[120:150, 100] = 1  # a hair traced out and back: the order-20 model loops, the polygon does not
    contour = mask_contour(mask)
    assert self_crossings(contour[:, 0, :].astype(float)).shape[0] == 0
    pair = plan_grasp(contour)
    assert pair.force_closure
    assert max(pair.p1[1], pair.p2[1]) < 121  # not on the hair (box rows 80..119)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"order": 0}, "order"), ({"order": 2.5}, "order"), ({"n_samples": 3}, "n_samples"),
        ({"n_samples": 10**6}, "n_samples"), ({"friction": -0.1}, "friction"),
        ({"friction": float("nan")}, "friction"), ({"min_width": -1.0}, "min_width"),
        ({"max_width": 5.0, "min_width": 10.0}, "max_width"), ({"max_width": 0.0}, "max_width"),
        ({"threshold": 0.0}, "threshold"), ({"ranking": "best"}, "ranking"),
        ({"width_tolerance": -1.0}, "width_tolerance"),
        ({"min_width": "0"}, "min_width"), ({"max_width": "50"}, "max_width"),
        ({"threshold": None}, "threshold"),
    ],
)
def test_bad_parameters_raise_invalid_parameter_error_naming_the_argument(kwargs, name):
    with pytest.raises(InvalidParameterError, match=name):
        plan_grasp(circle(), **kwargs)


def test_contour_files_are_read_or_rejected_with_the_path(tmp_path):
    csv = tmp_path / "c.csv"
    csv.write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in circle(n=20)))
    points, image = load_contour(csv)
    assert points.shape == (20, 2) and not image
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2\n3,4\n5,oops\n")
    with pytest.raises(ContourFileError, match="bad.csv:3"):
        load_contour(bad)
    wide = tmp_path / "wide.csv"
    wide.write_text("1,2,3\n")
    with pytest.raises(ContourFileError, match="2 columns"):
        load_contour(wide)
    with pytest.raises(ContourFileError, match="no such file"):
        load_contour(tmp_path / "missing.png")
    import cv2

    cv2.imwrite(str(tmp_path / "empty.png"), np.zeros((20, 20), np.uint8))
    with pytest.raises(ContourFileError, match="no foreground"):
        load_contour(tmp_path / "empty.png")
    (tmp_path / "junk.png").write_bytes(b"not an image")
    with pytest.raises(ContourFileError, match="readable"):
        load_contour(tmp_path / "junk.png")
    assert issubclass(ContourFileError, KinesymError)


def test_csv_header_naming_x_and_y_selects_those_columns(tmp_path):
    """A pandas-style ``,x,y`` header (index column first) or reordered ``y;x`` columns."""
    pts = circle(n=20)
    indexed = tmp_path / "indexed.csv"
    indexed.write_text(",x,y\n" + "\n".join(f"{i},{x},{y}" for i, (x, y) in enumerate(pts)))
    swapped = tmp_path / "swapped.csv"
    swapped.write_text('"y";"x"\n' + "\n".join(f"{y};{x}" for x, y in pts))
    for path in (indexed, swapped):
        points, _ = load_contour(path)
        np.testing.assert_array_equal(points, pts)
