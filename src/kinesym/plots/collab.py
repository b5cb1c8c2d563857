"""Figures of ``kinesym collab``: learned symbols on the table, keyframes and a GIF of a run.

* :func:`plot_symbol_map` — a top view of the table (trays, reach, far side, handover point)
  with every learned symbol over an object's position drawn as the cloud of its grounding
  samples, labelled with its name; symbols of "not visible" (held) positions and the other
  factors are listed beside it.
* :func:`plot_keyframes` / :func:`write_gif` — the chest-camera frames after each option of
  one executed episode, captioned with the option and its physical outcome.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kinesym.plots._common import new_figure, save_figure
from kinesym.robots import RobotSpec, get_robot_spec

if TYPE_CHECKING:
    from kinesym.collab.runner import OptionOutcome

_COLOURS = {"green": "#1a9e2a", "blue": "#1f3fe0", "yellow": "#d8b800", "purple": "#8a1bcc"}


def plot_symbol_map(model, path: str | os.PathLike[str], *, robot: RobotSpec | str) -> None:
    """Top view of the table with each position symbol's samples and name (module docstring);
    ``robot``'s reach box is drawn dashed."""
    from matplotlib.patches import Rectangle

    from kinesym.sim.collab_scene import FAR_X, FAR_Y, REGIONS
    from kinesym.sim.world import TABLE_X, TABLE_Y

    spec = get_robot_spec(robot)
    (x0, x1), (y0, y1) = spec.reach_x, spec.reach_y

    fig, (ax, side) = new_figure(1, 2, figsize=(12, 6.5), gridspec_kw={"width_ratios": [2.2, 1]})
    ax.add_patch(Rectangle((TABLE_Y[0], TABLE_X[0]), TABLE_Y[1] - TABLE_Y[0], TABLE_X[1] - TABLE_X[0],
                           color="#e8dcc4", zorder=0))
    ax.add_patch(Rectangle((y0, x0), y1 - y0, x1 - x0, fill=False, ls="--", ec="0.5", zorder=1))
    ax.text(y0 + 0.01, x1 - 0.02, f"{spec.name}'s reach", fontsize=7, color="0.4")
    ax.add_patch(Rectangle((FAR_Y[0], FAR_X[0]), FAR_Y[1] - FAR_Y[0], FAR_X[1] - FAR_X[0],
                           fill=False, ls=":", ec="0.3", zorder=1))
    ax.text(FAR_Y[0], FAR_X[1] + 0.01, "far side (human only)", fontsize=7, color="0.3")
    for r in REGIONS.values():
        (cx, cy), (ex, ey) = r.centre, r.extent
        ax.add_patch(Rectangle((cy - ey / 2, cx - ex / 2), ey, ex, fill=False, ec="k", lw=1.5, zorder=1))
        ax.text(cy, cx - ex / 2 - 0.025, r.name, ha="center", fontsize=8)
    from kinesym.collab.tasks import read_symbol

    lines = []
    names = list(model.state_names)
    for sym in model.symbols:
        var = [names[v] for v in sym.variables]
        xs = [v for v in var if v.endswith("_x")]
        ys = [v for v in var if v.endswith("_y")]
        if not xs or not ys or xs[0].startswith("hand"):
            lines.append(f"{sym.name}: {read_symbol(model, sym, spec)}")
            if not xs or not ys:
                continue
        X = sym.examples
        colour = xs[0][:-2]
        xi, yi = var.index(xs[0]), var.index(ys[0])
        on_table = X[:, xi] > 0.2
        if not on_table.any():
            lines.append(f"{sym.name}: {read_symbol(model, sym, spec)}")
            continue
        pts = X[on_table]
        ax.scatter(pts[:, yi], pts[:, xi], s=6, alpha=0.35, color=_COLOURS.get(colour, "0.3"), zorder=2)
        ax.text(float(np.median(pts[:, yi])), float(np.median(pts[:, xi])), sym.name, fontsize=6.5, zorder=3,
                ha="center", bbox={"boxstyle": "round,pad=0.15", "fc": "white", "alpha": 0.7, "lw": 0})
    ax.set_xlim(TABLE_Y[1] + 0.02, TABLE_Y[0] - 0.02)  # robot's left on the left, as seen from behind it
    ax.set_ylim(TABLE_X[0] - 0.05, TABLE_X[1] + 0.05)
    ax.set_xlabel("y (m, world)")
    ax.set_ylabel("x (m, away from the robot)")
    ax.set_aspect("equal")
    ax.set_title("learned position symbols (grounding samples)")
    side.axis("off")
    side.text(0.0, 1.0, "other symbols\n\n" + "\n".join(lines[:45]), va="top", fontsize=7, family="monospace")
    save_figure(fig, path)


def _captions(labels: Sequence[str], outcomes: Sequence[OptionOutcome]) -> list[str]:
    """Captions of the frames: ``"start"``, then each option's label and its outcome's verdict."""
    out = []
    for k, label in enumerate(labels):
        if k == 0:
            out.append("start")
            continue
        o = outcomes[k - 1] if k - 1 < len(outcomes) else None
        ok = "ok" if o is not None and o.success else ((o.reason if o is not None else "") or "failed")
        out.append(f"{k}. {label} ({ok})")
    return out


def plot_keyframes(frames: Sequence[np.ndarray], labels: Sequence[str], outcomes: Sequence[OptionOutcome],
                   path: str | os.PathLike[str], *, title: str = "") -> None:
    """A grid of chest-camera frames (H, W, 3) after each option, captioned."""
    n = len(frames)
    cols = min(4, max(n, 1))
    rows = max(1, -(-n // cols))
    fig, axes = new_figure(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, img, cap in zip(axes.ravel(), frames, _captions(labels, outcomes), strict=False):
        ax.imshow(img)
        ax.set_title(cap, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    save_figure(fig, path)


def write_gif(frames: Sequence[np.ndarray], labels: Sequence[str], outcomes: Sequence[OptionOutcome],
              path: str | os.PathLike[str], *, seconds_per_frame: float = 1.0) -> Path:
    """An animated GIF of the frames with their captions burnt in (Pillow)."""
    from PIL import Image, ImageDraw

    from kinesym.io import atomic_path

    images = []
    for img, cap in zip(frames, _captions(labels, outcomes), strict=False):
        im = Image.fromarray(np.asarray(img, np.uint8)).convert("RGB")
        draw = ImageDraw.Draw(im)
        draw.rectangle([0, 0, im.width, 14], fill=(0, 0, 0))
        draw.text((3, 1), cap, fill=(255, 255, 255))
        images.append(im)
    out = Path(path)
    with atomic_path(out) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(seconds_per_frame * 1000), loop=0)
    return out
