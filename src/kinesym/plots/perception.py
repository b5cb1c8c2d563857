"""Perception overlay: the frame with the object's mask, contour, centroid and grasp pair."""

from __future__ import annotations

import os

import numpy as np
from matplotlib.patches import Rectangle

from kinesym.perception.camera import project
from kinesym.plots._common import new_figure, save_figure
from kinesym.types import ObjectObservation, RGBDFrame


def draw_observation(ax, frame: RGBDFrame, obs: ObjectObservation, *, title: str | None = None) -> None:
    """Draw ``obs`` over ``frame.rgb`` on a matplotlib axis.

    The mask is tinted, the contour drawn in white, the pixel centroid as a cross and the
    re-projected 3D centroid as a circle (they coincide when the depth lift is right), and
    the grasp contacts with their outward normals and the squeeze line.
    """
    ax.imshow(frame.rgb)
    tint = np.zeros((*obs.mask.shape, 4))
    tint[obs.mask] = (1.0, 0.0, 1.0, 0.35)
    ax.imshow(tint)
    c = np.asarray(obs.contour_px)
    if c.size:
        ax.plot(np.r_[c[:, 0], c[:1, 0]], np.r_[c[:, 1], c[:1, 1]], color="white", lw=1.0)
    if obs.frame == "camera" and np.all(np.isfinite(obs.centroid)):
        u, v = project(np.asarray(obs.centroid)[None, :], frame.K)[0]
        ax.plot(u, v, "o", mfc="none", mec="yellow", ms=9, mew=1.5, label="3D centroid")
    if "pixel_centroid" in obs.extra:
        pu, pv = obs.extra["pixel_centroid"]
        ax.plot(pu, pv, "+", color="yellow", ms=10, mew=1.5, label="pixel centroid")
    g = obs.grasp
    if g is not None:
        p = np.stack([g.p1, g.p2])
        n = np.stack([g.n1, g.n2])
        scale = 0.5 * max(float(g.width), 4.0) if np.isfinite(g.width) else 8.0
        ax.plot(p[:, 0], p[:, 1], "--", color="cyan", lw=1.2)
        ax.plot(p[:, 0], p[:, 1], "o", color="cyan", ms=6, label="grasp contacts")
        ax.quiver(p[:, 0], p[:, 1], n[:, 0] * scale, n[:, 1] * scale, color="cyan", angles="xy",
                  scale_units="xy", scale=1.0, width=0.004)
    ax.set_xlim(-0.5, frame.shape[1] - 0.5)
    ax.set_ylim(frame.shape[0] - 0.5, -0.5)
    ax.set_axis_off()
    if title is None:
        fc = "" if g is None else f", force closure {'yes' if g.force_closure else 'no'}"
        title = f"{obs.color}: {int(obs.mask.sum())} px{fc}"
    ax.set_title(title, fontsize=9)
    ax.legend(loc="lower right", fontsize=7, framealpha=0.6)


def plot_observation(frame: RGBDFrame, obs: ObjectObservation, path: str | os.PathLike[str], *,
                     title: str | None = None, zoom: bool = True) -> None:
    """Save the overlay of :func:`draw_observation` to ``path`` (PNG/PDF by suffix, atomic).

    With ``zoom`` and an object smaller than a quarter of the frame, a second panel shows
    the same overlay cropped to the object's bounding box (with a margin), so the contour
    and the grasp contacts stay legible on a full-size Kinect frame.
    """
    h, w = frame.shape
    rows, cols = np.nonzero(obs.mask)
    small = rows.size > 0 and (np.ptp(rows) + 1) * (np.ptp(cols) + 1) < 0.25 * h * w
    if not (zoom and small):
        fig, ax = new_figure(figsize=(6.0, 6.0 * h / w + 0.4))
        draw_observation(ax, frame, obs, title=title)
        save_figure(fig, path)
        return
    fig, (ax, ax_zoom) = new_figure(1, 2, figsize=(11.0, 5.5 * h / w + 0.4),
                                    gridspec_kw={"width_ratios": [w / h, 1.0]})
    draw_observation(ax, frame, obs, title=title)
    draw_observation(ax_zoom, frame, obs, title="zoom on the object")
    half = 0.75 * max(np.ptp(rows), np.ptp(cols), 8) + 6
    cu, cv = 0.5 * (cols.min() + cols.max()), 0.5 * (rows.min() + rows.max())
    ax_zoom.set_xlim(cu - half, cu + half)
    ax_zoom.set_ylim(cv + half, cv - half)
    ax.add_patch(Rectangle((cu - half, cv - half), 2 * half, 2 * half, fill=False, ec="white", lw=0.8))
    save_figure(fig, path)
