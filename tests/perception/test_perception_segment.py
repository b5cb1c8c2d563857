"""Colour segmentation: presets, hue wrap, clean-up, components, dense contour."""

from __future__ import annotations

import colorsys

import numpy as np
import pytest

from kinesym.errors import InvalidParameterError, ObjectNotFound
from kinesym.perception.segment import PRESETS, HSVRange, color_mask, segment

HUE_DEG = {"red": 0, "orange": 30, "yellow": 60, "green": 120, "blue": 230, "purple": 290}


def _patch(hue_deg: float, value: float = 0.8) -> np.ndarray:
    r, g, b = colorsys.hsv_to_rgb(hue_deg / 360.0, 0.85, value)
    return np.array([r, g, b]) * 255


def test_each_preset_detects_its_hue_and_no_other():
    for name in PRESETS:
        for other, hue in HUE_DEG.items():
            img = np.tile(_patch(hue), (4, 4, 1)).astype(np.uint8)
            found = color_mask(img, name).all()
            assert found == (name == other), (name, other)


def test_red_wraps_around_hue_zero_and_grey_is_never_a_colour():
    img = np.stack([np.tile(_patch(h), (3, 1)) for h in (350, 5, 0)]).astype(np.uint8)
    assert color_mask(img, "red").all()
    grey = np.full((5, 5, 3), 128, np.uint8)
    assert not any(color_mask(grey, c).any() for c in PRESETS)


def test_largest_component_is_kept_and_counted():
    img = np.full((60, 80, 3), 120, np.uint8)
    img[10:40, 10:30] = _patch(120)  # 600 px
    img[45:55, 60:70] = _patch(120)  # 100 px
    img[2, 2] = _patch(120)  # speckle, removed by the opening
    seg = segment(img, "green")
    assert seg.n_components == 2
    assert 596 <= seg.area_px <= 600  # the 3x3 ellipse (a cross) may shave the 4 corners
    np.testing.assert_allclose(seg.pixel_centroid, [19.5, 24.5])
    assert seg.mask[20, 20] and not seg.mask[50, 65]


def test_contour_keeps_every_boundary_pixel():
    img = np.full((50, 50, 3), 100, np.uint8)
    yy, xx = np.mgrid[:50, :50]
    img[(xx - 25) ** 2 + (yy - 25) ** 2 <= 15**2] = _patch(230)
    c = segment(img, "blue").contour_px
    steps = np.abs(np.diff(np.vstack([c, c[:1]]), axis=0)).max(axis=1)
    assert steps.max() == 1  # CHAIN_APPROX_NONE: 8-connected, no gaps
    assert np.allclose(np.hypot(c[:, 0] - 25, c[:, 1] - 25), 15, atol=1.0)


def test_custom_range_and_bad_ranges():
    img = np.tile(_patch(180), (6, 6, 1)).astype(np.uint8)  # cyan: no preset
    assert not any(color_mask(img, c).any() for c in PRESETS)
    seg = segment(img, HSVRange(85, 95, name="cyan"), min_area_px=10)
    assert seg.color.name == "cyan" and seg.area_px == 36
    with pytest.raises(InvalidParameterError, match="h_max"):
        HSVRange(10, 200)
    with pytest.raises(InvalidParameterError, match="unknown color"):
        segment(img, "magenta")


def test_missing_colour_raises_object_not_found():
    img = np.full((20, 20, 3), 90, np.uint8)
    with pytest.raises(ObjectNotFound, match="green"):
        segment(img, "green")
