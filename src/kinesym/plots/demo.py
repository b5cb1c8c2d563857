"""Figures of ``kinesym demo``: the trials on a top view of the table, and a strip of frames."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.patches import Rectangle

from kinesym.errors import InvalidParameterError
from kinesym.plots._common import new_figure, save_figure


def plot_trials(report: Any, path: str | os.PathLike[str], *,
                demo_region: tuple[tuple[float, float], tuple[float, float]] | None = None,
                demo_positions: Sequence[Sequence[float]] = ()) -> None:
    """Top view of the placements: green = grasp held, red = failed; grey = demonstrated.

    The view is the robot's: world y to the left, x away from the robot (up). Standing objects
    are circles; lying ones are bars along their long axis.

    Parameters
    ----------
    report : kinesym.pipeline.demo_report.DemoReport
        The demo report: its ``trials``' ``position``, ``orientation``, ``yaw`` and ``success``, the
        ``target``, ``reach_mode`` and ``success_rate``, read by attribute (figures sit below the
        jobs and import none of them).
    path : path-like
    demo_region : ((x_min, x_max), (y_min, y_max)), optional
        The demonstrated region, drawn dashed.
    demo_positions : sequence of (x, y)
        Demonstrated object (or hand) positions.
    """
    fig, ax = new_figure(figsize=(6.0, 5.2))
    if demo_region is not None:
        (x0, x1), (y0, y1) = demo_region
        ax.add_patch(Rectangle((-y1, x0), y1 - y0, x1 - x0, fill=False, ls="--", ec="0.4", label="demonstrated region"))
    if len(demo_positions):
        d = np.asarray(demo_positions, float)
        ax.plot(-d[:, 1], d[:, 0], "x", color="0.5", ms=6, label="demonstrations")
    for i, trial in enumerate(report.trials):
        x, y = trial.position[:2]
        color = "tab:green" if trial.success else "tab:red"
        if trial.orientation == "horizontal":
            dx, dy = 0.05 * np.cos(trial.yaw), 0.05 * np.sin(trial.yaw)
            ax.plot([-(y - dy), -(y + dy)], [x - dx, x + dx], color=color, lw=4, solid_capstyle="round")
        else:
            ax.plot(-y, x, "o", color=color, ms=9, mec="k", mew=0.5)
        ax.annotate(str(i), (-y, x), textcoords="offset points", xytext=(6, 4), fontsize=7)
    ax.plot([], [], "o", color="tab:green", label="success")
    ax.plot([], [], "o", color="tab:red", label="failure")
    ax.set_xlabel("−y (m, robot's right →)")
    ax.set_ylabel("x (m, away from the robot)")
    ax.set_aspect("equal")
    rate = report.success_rate
    ax.set_title(f"{report.target} trials, reach {report.reach_mode}: success {100 * rate:.0f} %" if rate is not None
                 else "trials")
    ax.legend(fontsize=7, loc="best", framealpha=0.7)
    ax.grid(alpha=0.3)
    save_figure(fig, path)


def plot_frame_strip(frames: Sequence[tuple[float, np.ndarray]], path: str | os.PathLike[str], *,
                     max_frames: int = 8) -> None:
    """Save a row of chest-camera frames, each titled with its time (``inf`` = after the lift).

    Parameters
    ----------
    frames : sequence of (t seconds, rgb (H, W, 3) uint8)
    path : path-like
    max_frames : int
        At most this many frames, evenly chosen.
    """
    if not frames:
        raise InvalidParameterError("plot_frame_strip: no frames to plot")
    idx = np.unique(np.linspace(0, len(frames) - 1, min(max_frames, len(frames))).round().astype(int))
    h, w = frames[0][1].shape[:2]
    fig, axes = new_figure(1, idx.size, figsize=(2.6 * idx.size, 2.6 * h / w + 0.4), squeeze=False)
    for ax, k in zip(axes[0], idx, strict=True):
        t, rgb = frames[k]
        ax.imshow(rgb)
        ax.set_title("after lift + hold" if not np.isfinite(t) else f"t = {t:.1f} s", fontsize=8)
        ax.axis("off")
    save_figure(fig, path)
