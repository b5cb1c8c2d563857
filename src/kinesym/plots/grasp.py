"""Grasp figures: contour, EFD model coloured by curvature, normals, chosen pair, friction cones.

:func:`draw_grasp` draws onto any matplotlib axes, so perception and demo figures can
overlay a grasp on a camera image (``ax.imshow(rgb)`` first; pixel coordinates, y down).
:func:`plot_grasp` makes and saves a stand-alone figure.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import TwoSlopeNorm
from matplotlib.patches import Polygon

from kinesym.grasp.contour import as_contour
from kinesym.grasp.efd import EFD
from kinesym.plots._common import new_figure, save_figure
from kinesym.types import GraspPair


def draw_grasp(
    ax: Any,
    contour: object,
    efd: EFD,
    pair: GraspPair | None,
    friction: float,
    *,
    n_model: int = 400,
    n_normals: int = 40,
    show_contour: bool = True,
    cmap: str = "coolwarm",
) -> LineCollection:
    """Draw a contour, its EFD model and a grasp on ``ax``.

    Parameters
    ----------
    ax : matplotlib Axes
        Target axes; its limits/aspect are left to the caller except for autoscaling.
    contour : array_like, shape (N, 2) or (N, 1, 2)
        The input contour (drawn thin grey), same coordinates as the model.
    efd : EFD
        Fitted model; drawn with ``n_model`` points coloured by ``κ · R`` (R the
        equivalent radius √(area/π), so a circle is 1; red convex, blue concave).
    pair : GraspPair or None
        The chosen contacts: joining line, outward normals, and friction cones of
        half-angle ``atan(friction)`` around the inward normals.
    friction : float
        Coulomb coefficient μ used for the cones.
    n_model, n_normals : int
        Model points drawn and outward normals drawn (evenly spaced in t).
    show_contour : bool
        Draw the input contour too.
    cmap : str
        Matplotlib colormap for curvature.

    Returns
    -------
    LineCollection
        The curvature-coloured model (pass to ``fig.colorbar``).
    """
    pts = as_contour(contour)
    scale = math.sqrt(efd.area / math.pi)
    if show_contour:
        closed = np.vstack([pts, pts[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color="0.55", lw=0.8, label="contour")
    t = np.arange(n_model + 1) / n_model
    points, _, _, kappa = efd.frame(t)
    segments = np.stack([points[:-1], points[1:]], axis=1)
    kr = np.clip(kappa[:-1] * scale, -5.0, 5.0)
    lines = LineCollection(segments, cmap=cmap, norm=TwoSlopeNorm(0.0, -5.0, 5.0), linewidths=2.2)
    lines.set_array(kr)
    ax.add_collection(lines)
    tn = np.arange(n_normals) / n_normals
    pn, _, nn, _ = efd.frame(tn)
    arrow = 0.25 * scale
    ax.quiver(pn[:, 0], pn[:, 1], nn[:, 0] * arrow, nn[:, 1] * arrow, angles="xy", scale_units="xy",
              scale=1.0, width=0.003, color="0.35")
    if pair is not None:
        _draw_pair(ax, pair, friction, 0.6 * scale)
    ax.margins(0.08)
    ax.autoscale_view()
    return lines


def _draw_pair(ax: Any, pair: GraspPair, friction: float, length: float) -> None:
    """Contacts, squeeze line and friction cones (half-angle atan μ around −n)."""
    p = np.vstack([pair.p1, pair.p2])
    colour = "tab:green" if pair.force_closure else "tab:orange"
    ax.plot(p[:, 0], p[:, 1], "--", color=colour, lw=1.5,
            label=f"grasp: w={pair.width:.3g}, β={pair.score:.3f} rad², margin={math.degrees(pair.margin_rad):.1f}°")
    half = math.atan(friction)
    for point, normal in ((pair.p1, pair.n1), (pair.p2, pair.n2)):
        # friction cone: directions within atan μ of the inward normal −n, apex at the contact;
        # the pair is force-closure iff the squeeze line lies strictly inside both cones
        inward = -np.asarray(normal)
        ang = math.atan2(inward[1], inward[0])
        if half > 0:
            arc = np.linspace(ang - half, ang + half, 16)
            rim = point + length * np.column_stack([np.cos(arc), np.sin(arc)])
            ax.add_patch(Polygon(np.vstack([point, rim]), closed=True, alpha=0.3, color=colour, lw=0))
        tip = point + 0.5 * length * np.asarray(normal)
        ax.annotate("", xy=tip, xytext=point, arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.5})
        ax.update_datalim(tip[None, :])
        ax.plot(*point, "o", color=colour, ms=6, mec="k")


def plot_grasp(
    contour: object,
    efd: EFD,
    pair: GraspPair | None,
    friction: float,
    path: str | os.PathLike[str],
    *,
    y_down: bool = False,
    title: str | None = None,
) -> None:
    """Save a stand-alone grasp figure to ``path`` (format from the suffix).

    Parameters
    ----------
    contour, efd, pair, friction
        As for :func:`draw_grasp`.
    path : path-like
        Output image, written atomically.
    y_down : bool
        Flip the y axis (image coordinates).
    title : str, optional
    """
    fig, ax = new_figure(figsize=(6, 5))
    lines = draw_grasp(ax, contour, efd, pair, friction)
    fig.colorbar(lines, ax=ax, label="curvature κ·R (R = √(area/π))")
    ax.set_aspect("equal")
    if y_down:
        ax.invert_yaxis()
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), fontsize=7, frameon=False)
    if title:
        ax.set_title(title)
    save_figure(fig, path)
