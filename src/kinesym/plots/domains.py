"""Pictures of option-domain states: the Treasure Game level and the Playroom."""

from __future__ import annotations

import os

import numpy as np
from matplotlib.patches import Circle, Rectangle

from kinesym.domains import OptionDomain, Playroom, TreasureGame
from kinesym.domains import treasure_level as lv
from kinesym.domains.playroom import EFFECTORS, OBJECTS
from kinesym.plots._common import new_figure, save_figure

_CELL_COLORS = {"/": "#555555", "L": "#b5651d", "D": "#8b0000", "d": "#8b0000"}
_OBJ_COLORS = {"light": "gold", "red": "red", "green": "green", "ball": "orange", "bell": "purple"}
_EFF_STYLE = {"eye": ("o", "tab:blue"), "hand": ("s", "tab:brown"), "marker": ("^", "black")}


def draw_treasure(ax, s: np.ndarray) -> None:
    """Draw the level and the state ``s`` (9 values) on ``ax`` (pixel axes, y down)."""
    c = lv.CELL_PX
    sw_h1_down, sw_h2_down, unlocked = s[2] < 0.5, s[3] < 0.5, s[6] < 0.5
    for r, row in enumerate(lv.LEVEL):
        for col, ch in enumerate(row):
            if ch in "/L":
                ax.add_patch(Rectangle((col * c, r * c), c, c, color=_CELL_COLORS[ch], alpha=1.0 if ch == "/" else 0.5))
    doors = ((lv.DOOR1, sw_h1_down), (lv.DOOR2, sw_h2_down), (lv.DOOR3, unlocked))
    for (col, r), is_open in doors:
        ax.add_patch(Rectangle((col * c + c * 0.35, r * c), c * 0.3, c, fill=not is_open, edgecolor="darkred",
                               facecolor="darkred", linestyle="--" if is_open else "-"))
    for (col, r), angle in ((lv.HANDLE1, s[2]), (lv.HANDLE2, s[3])):
        x0, y0 = (col + 0.5) * c, (r + 0.8) * c
        theta = np.pi * (0.25 + 0.5 * (1.0 - angle))
        ax.plot([x0, x0 + 0.4 * c * np.cos(theta)], [y0, y0 - 0.4 * c * np.sin(theta)], color="black", lw=3)
    bx, by = lv.cell_center(*lv.BOLT)
    ax.add_patch(Rectangle((bx - 10, by - 10), 20, 20, color="gray" if s[6] > 0.5 else "lightgray"))
    if s[4] > 0:
        ax.add_patch(Circle((s[4] * lv.WIDTH_PX, s[5] * lv.HEIGHT_PX), 7, color="deepskyblue"))
    ax.add_patch(Circle((s[7] * lv.WIDTH_PX, s[8] * lv.HEIGHT_PX), 9, color="gold"))
    ax.add_patch(Rectangle((s[0] * lv.WIDTH_PX - 10, s[1] * lv.HEIGHT_PX - 20), 20, 40, color="tab:green"))
    ax.set_xlim(0, lv.WIDTH_PX)
    ax.set_ylim(lv.HEIGHT_PX, 0)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def draw_playroom(ax, domain: Playroom) -> None:
    """Draw the Playroom's current objects, effectors, light and music on ``ax``."""
    s = domain.state
    ax.set_facecolor("#fffbe6" if s[31] > 0.5 else "#d9d9d9")
    for name, (x, y) in zip(OBJECTS, domain.object_positions(), strict=True):
        ax.add_patch(Rectangle((x - 0.05, y - 0.05), 0.1, 0.1, color=_OBJ_COLORS[name], alpha=0.7))
        ax.annotate(name, (x, y + 0.06), ha="center", fontsize=8)
    for name, (x, y) in zip(EFFECTORS, domain.effector_positions(), strict=True):
        marker, color = _EFF_STYLE[name]
        ax.plot(x, y, marker=marker, color=color, ms=9, label=name, ls="none")
    ax.set_title(f"light {'on' if s[31] > 0.5 else 'off'}, music {'on' if s[30] > 0.5 else 'off'}"
                 f"{', monkey cries' if s[32] > 0.5 else ''}")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=7)


def render_domain(domain: OptionDomain, path: str | os.PathLike[str]) -> None:
    """Save a picture of ``domain``'s current state to ``path`` (PNG/SVG by suffix)."""
    fig, ax = new_figure(figsize=(6, 6))
    if isinstance(domain, TreasureGame):
        draw_treasure(ax, domain.state)
    elif isinstance(domain, Playroom):
        draw_playroom(ax, domain)
    else:
        ax.plot(domain.state, marker="o")
        ax.set_xticks(range(domain.n_state), domain.state_names, rotation=90)
    ax.set_title(ax.get_title() or domain.name)
    save_figure(fig, path)
