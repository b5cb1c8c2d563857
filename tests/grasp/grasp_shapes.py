"""Test shapes for kinesym.grasp: analytic curves and OpenCV mask contours (pixels, y down)."""

from __future__ import annotations

import cv2
import numpy as np


def circle(r: float = 30.0, n: int = 400, centre=(0.0, 0.0), ccw: bool = True) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n
    pts = np.c_[centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)]
    return pts if ccw else pts[::-1]


def ellipse(a: float = 40.0, b: float = 20.0, n: int = 1000) -> np.ndarray:
    t = 2 * np.pi * np.arange(n) / n
    return np.c_[a * np.cos(t), b * np.sin(t)]


def mask_contour(mask: np.ndarray) -> np.ndarray:
    """OpenCV's largest outer contour, shape (N, 1, 2) int32, as perception produces it."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return max(contours, key=cv2.contourArea)


def box_mask(w: int = 80, h: int = 40, angle_deg: float = 0.0, size: int = 200) -> np.ndarray:
    img = np.zeros((size, size), np.uint8)
    rect = ((size / 2, size / 2), (w, h), angle_deg)
    cv2.fillPoly(img, [np.round(cv2.boxPoints(rect)).astype(np.int32)], 1)
    return img


def l_mask() -> np.ndarray:
    img = np.zeros((200, 200), np.uint8)
    img[40:160, 40:80] = 1
    img[120:160, 40:160] = 1
    return img


def star_mask(r_out: float = 60.0, r_in: float = 25.0) -> np.ndarray:
    th = np.linspace(0, 2 * np.pi, 11)[:-1] - np.pi / 2
    rr = np.where(np.arange(10) % 2 == 0, r_out, r_in)
    poly = np.c_[100 + rr * np.cos(th), 100 + rr * np.sin(th)]
    img = np.zeros((200, 200), np.uint8)
    cv2.fillPoly(img, [np.round(poly).astype(np.int32)], 1)
    return img


def rigid(points: np.ndarray, angle: float, shift) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return points @ np.array([[c, s], [-s, c]]) + np.asarray(shift, float)


def rotation(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])
