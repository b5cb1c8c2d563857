"""Colour segmentation of pure-coloured objects (OpenCV): HSV ranges, clean-up, largest blob, contour.

The paper (§II-A) detects pure-coloured objects by colour. A colour is an :class:`HSVRange`
in OpenCV's HSV scale (hue 0–179, i.e. degrees / 2; saturation and value 0–255); hue ranges
whose ``h_min > h_max`` wrap around 180 (red). The mask is cleaned by a morphological
opening (drops speckle) then closing (fills pin holes), reduced to its largest 8-connected
component, and traced with ``cv2.CHAIN_APPROX_NONE`` so the contour keeps every boundary
pixel (the EFD grasp planner wants a dense contour).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from kinesym.errors import InvalidParameterError, ObjectNotFound
from kinesym.validate.limits import LIMITS, check_count


@dataclass(frozen=True)
class HSVRange:
    """An inclusive box in OpenCV's HSV space; a hue range with ``h_min > h_max`` wraps past 179.

    Attributes
    ----------
    h_min, h_max : int
        Hue bounds, 0–179 (OpenCV's degrees / 2).
    s_min, s_max, v_min, v_max : int
        Saturation and value bounds, 0–255.
    name : str
        Label reported as the observation's ``color``.
    """

    h_min: int
    h_max: int
    s_min: int = 100
    s_max: int = 255
    v_min: int = 40
    v_max: int = 255
    name: str = "custom"

    def __post_init__(self) -> None:
        for attr, hi in (("h_min", 179), ("h_max", 179), ("s_min", 255), ("s_max", 255), ("v_min", 255), ("v_max", 255)):
            val = getattr(self, attr)
            if not (isinstance(val, int | np.integer) and 0 <= val <= hi):
                raise InvalidParameterError(f"HSVRange.{attr} must be an integer in [0, {hi}], got {val!r}")
        if self.s_min > self.s_max or self.v_min > self.v_max:
            raise InvalidParameterError(f"HSVRange {self.name!r}: s_min/v_min must not exceed s_max/v_max")

    @property
    def wraps(self) -> bool:
        """Whether the hue range crosses 179 → 0 (e.g. red)."""
        return self.h_min > self.h_max


#: Named presets for saturated, reasonably lit colours (hue in OpenCV units).
PRESETS: dict[str, HSVRange] = {
    "red": HSVRange(170, 9, name="red"),
    "orange": HSVRange(10, 21, name="orange"),
    "yellow": HSVRange(22, 37, name="yellow"),
    "green": HSVRange(38, 85, name="green"),
    "blue": HSVRange(95, 130, name="blue"),
    "purple": HSVRange(131, 165, name="purple"),
}


def resolve_color(color: str | HSVRange) -> HSVRange:
    """The :class:`HSVRange` for a preset name (case-insensitive) or a range itself."""
    if isinstance(color, HSVRange):
        return color
    if isinstance(color, str) and color.lower() in PRESETS:
        return PRESETS[color.lower()]
    raise InvalidParameterError(f"unknown color {color!r}; use one of {sorted(PRESETS)} or an HSVRange")


def color_mask(rgb: np.ndarray, color: str | HSVRange) -> np.ndarray:
    """Pixels of ``rgb`` inside the colour's HSV range.

    Parameters
    ----------
    rgb : ndarray, shape (H, W, 3), uint8
    color : str or HSVRange

    Returns
    -------
    mask : ndarray, shape (H, W), uint8
        255 inside the range, 0 elsewhere (OpenCV's mask convention).
    """
    rng = resolve_color(color)
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)
    if rng.wraps:
        lo = cv2.inRange(hsv, (rng.h_min, rng.s_min, rng.v_min), (179, rng.s_max, rng.v_max))
        hi = cv2.inRange(hsv, (0, rng.s_min, rng.v_min), (rng.h_max, rng.s_max, rng.v_max))
        return cv2.bitwise_or(lo, hi)
    return cv2.inRange(hsv, (rng.h_min, rng.s_min, rng.v_min), (rng.h_max, rng.s_max, rng.v_max))


def clean_mask(mask: np.ndarray, *, kernel_px: int = 3) -> np.ndarray:
    """Morphological opening then closing with a ``kernel_px`` × ``kernel_px`` ellipse (uint8 in/out)."""
    if kernel_px <= 1:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (kernel_px, kernel_px))
    opened = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
    return cv2.morphologyEx(opened, cv2.MORPH_CLOSE, kernel)


def largest_component(mask: np.ndarray, *, min_area_px: int = 1) -> tuple[np.ndarray, int]:
    """The largest 8-connected component of a uint8 mask.

    Returns
    -------
    component : ndarray, shape (H, W), uint8
        255 on the largest component.
    n_components : int
        How many components had at least ``min_area_px`` pixels.
    """
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    areas = stats[1:, cv2.CC_STAT_AREA]
    n_big = int(np.count_nonzero(areas >= min_area_px))
    if areas.size == 0 or n_big == 0:
        return np.zeros_like(mask), 0
    best = 1 + int(np.argmax(areas))
    return np.where(labels == best, np.uint8(255), np.uint8(0)), n_big


def outer_contour(mask: np.ndarray) -> np.ndarray:
    """The outer boundary of a single-blob uint8 mask, every pixel kept (``CHAIN_APPROX_NONE``).

    Returns
    -------
    contour_px : ndarray, shape (N, 2), float
        ``(x = column, y = row)`` pixel centres, in OpenCV's traversal order.
    """
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return np.zeros((0, 2))
    best = max(contours, key=len)
    return best.reshape(-1, 2).astype(float)


@dataclass(frozen=True, eq=False)
class Segmentation:
    """The result of :func:`segment`.

    Attributes
    ----------
    color : HSVRange
    mask : ndarray, shape (H, W), bool
        The largest cleaned component.
    contour_px : ndarray, shape (N, 2)
        Its outer contour, ``(x, y)`` pixels.
    pixel_centroid : ndarray, shape (2,)
        ``(u, v)`` centroid of the mask from its image moments.
    n_components : int
        Components of the requested colour found (before keeping the largest).
    area_px : int
    """

    color: HSVRange
    mask: np.ndarray
    contour_px: np.ndarray
    pixel_centroid: np.ndarray
    n_components: int
    area_px: int


def segment(rgb: np.ndarray, color: str | HSVRange, *, kernel_px: int = 3, min_area_px: int = 20) -> Segmentation:
    """Find the largest blob of ``color`` in ``rgb``.

    Parameters
    ----------
    rgb : ndarray, shape (H, W, 3), uint8
    color : str or HSVRange
        Preset name (``red``, ``green``, ``blue``, ``yellow``, ``orange``, ``purple``) or a range.
    kernel_px : int
        Size of the morphological clean-up kernel (1 disables clean-up).
    min_area_px : int
        Blobs smaller than this do not count as the object.

    Returns
    -------
    Segmentation

    Raises
    ------
    ObjectNotFound
        If no blob of at least ``min_area_px`` pixels has the colour.
    """
    rng = resolve_color(color)
    kernel_px = check_count("kernel_px", kernel_px, lo=0, hi=LIMITS.max_kernel)
    min_area_px = check_count("min_area_px", min_area_px, lo=0)
    raw = color_mask(rgb, rng)
    # clean-up and components only inside the padded bounding box of the in-range pixels
    x, y, w, h = cv2.boundingRect(raw)
    pad = max(kernel_px, 1) + 1
    r0, c0 = max(y - pad, 0), max(x - pad, 0)
    r1, c1 = min(y + h + pad, raw.shape[0]), min(x + w + pad, raw.shape[1])
    blob, n = largest_component(clean_mask(raw[r0:r1, c0:c1], kernel_px=kernel_px), min_area_px=min_area_px)
    m = cv2.moments(blob, binaryImage=True)
    if n == 0 or m["m00"] < min_area_px:
        found = int(np.count_nonzero(raw))
        raise ObjectNotFound(f"no {rng.name} object in the frame ({found} pixels in range, need a blob of {min_area_px})")
    mask = np.zeros(raw.shape, dtype=bool)
    mask[r0:r1, c0:c1] = blob > 0
    centroid = np.array([m["m10"] / m["m00"] + c0, m["m01"] / m["m00"] + r0])
    contour = outer_contour(blob) + [c0, r0]
    return Segmentation(rng, mask, contour, centroid, n, int(m["m00"]))
