"""The tabletop's layouts, tasks and plain-words symbol readings.

* :func:`draw_layout` — a seed-deterministic start (see :mod:`kinesym.collab.tabletop`);
* :class:`TabletopTask` — a goal over the *perceived* state, one condition per object;
* :func:`read_symbol` — what a learned symbol's grounding samples have in common, for reports.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinesym.collab.state import StateLayout
from kinesym.errors import DomainError
from kinesym.registry import Registry
from kinesym.robots import get_robot_spec
from kinesym.sim.collab_scene import PARTNER_REGIONS, Layout, ObjectLayout
from kinesym.sim.collab_scene import REGIONS as ROBOT_REGIONS

#: Every tray by name: the robot's (``left_tray``, ``right_tray``) and the partner's (``partner_tray``).
SCENE_REGIONS = {**ROBOT_REGIONS, **PARTNER_REGIONS}

#: Object colours and their shapes, in state order.
OBJECTS = (("green", "box"), ("blue", "cylinder"), ("yellow", "prism"))
REGIONS = ("left_tray", "right_tray")
#: The tray on the partner's side: only the partner reaches it.
PARTNER_TRAY = "partner_tray"
HUMAN = "human"
#: Sort targets per colour: every object in its tray, yellow in the partner's (so the robot must
#: hand it over when it starts in reach, and ask for the others when they start on the far side).
SORT_TARGETS = {"green": "left_tray", "blue": "right_tray", "yellow": PARTNER_TRAY}
#: Far-side start spots (world x, y; m) and their jitter.
FAR_SPOTS = ((0.965, -0.14), (0.965, -0.25))
FAR_JITTER_M = 0.008
#: Where the robot holds an object out for the partner (grasp point, world m; both reach it).
HAND_POINT = (0.68, -0.30, 0.08)
HAND_JITTER_M = 0.004
#: An object above this height is not standing on the table (m, world z).
ON_TABLE_MAX_Z = -0.08
#: Where objects in reach start and where the partner puts passed objects (world x, y; m):
#: the middle of the skills' demonstrated near zone, whose edges they miss more often.
NEAR_X, NEAR_Y = (0.58, 0.69), (-0.37, -0.19)


def draw_layout(seed_rng: random.Random, colors: tuple[str, ...] = tuple(c for c, _ in OBJECTS)):
    """A random start: near-zone spots for some objects, far spots for 1 or 2 (one if a single object).

    The layout's ``seed`` (drawn from ``seed_rng``) seeds the partner's motions in the episode.
    """
    shapes = dict(OBJECTS)
    n = len(colors)
    n_far = 1 if n < 3 or seed_rng.random() < 0.7 else 2
    far = seed_rng.sample(range(n), n_far)
    spots = seed_rng.sample(range(len(FAR_SPOTS)), n_far)
    placed: list[np.ndarray] = []
    objects = []
    for k, color in enumerate(colors):
        if k in far:
            sx, sy = FAR_SPOTS[spots[far.index(k)]]
            xy = np.array([sx + seed_rng.uniform(-1, 1) * FAR_JITTER_M, sy + seed_rng.uniform(-1, 1) * FAR_JITTER_M])
        else:
            for _ in range(200):
                xy = np.array([seed_rng.uniform(*NEAR_X), seed_rng.uniform(*NEAR_Y)])
                if all(np.linalg.norm(xy - q) >= 0.08 for q in placed):
                    break
        placed.append(xy)
        objects.append(ObjectLayout(color, shapes[color], float(xy[0]), float(xy[1]), seed_rng.uniform(-0.5, 0.5)))
    hand = tuple(h + seed_rng.uniform(-1, 1) * HAND_JITTER_M for h in HAND_POINT)
    return Layout(tuple(objects), hand=hand, seed=seed_rng.randrange(2**31))


@dataclass(frozen=True)
class TabletopTask:
    """A goal over the perceived state: each listed colour at its target tray (or ``"human"``: in the hand)."""

    name: str
    targets: dict[str, str]

    def judge(self, layout: StateLayout, s: np.ndarray) -> bool:
        """Whether every target holds in the perceived state ``s``."""
        return all(at_target(layout, s, c, t) for c, t in self.targets.items())


def at_target(layout: StateLayout, s: np.ndarray, color: str, target: str) -> bool:
    """Whether ``color`` is perceived at ``target`` (a tray: centre inside it, standing; or the hand)."""
    if target == HUMAN:
        return layout.hand_holding(s) and layout.near_hand(s, color)
    pos = layout.position(s, color)
    return layout.visible(s, color) and pos[2] < ON_TABLE_MAX_Z and SCENE_REGIONS[target].contains(pos[:2])


def _sort(colors: tuple[str, ...], serve: str) -> TabletopTask:
    return TabletopTask("sort", {c: SORT_TARGETS[c] for c in colors})


def _serve(colors: tuple[str, ...], serve: str) -> TabletopTask:
    if serve not in colors:
        raise DomainError(f"serve colour {serve!r} is not one of the objects {list(colors)}")
    return TabletopTask("serve", {serve: PARTNER_TRAY})


#: Task name → ``build(colors, serve) -> TabletopTask``: ``sort`` puts each colour at its
#: :data:`SORT_TARGETS` target, ``serve`` brings the ``serve`` colour to the partner's tray.
TASKS: Registry[Callable[[tuple[str, ...], str], TabletopTask]] = Registry(
    "tabletop task", {"sort": _sort, "serve": _serve}, error=DomainError)


def make_task(name: str, colors: tuple[str, ...], serve: str) -> TabletopTask:
    """The task called ``name`` over ``colors`` (DomainError for unknown names or colours)."""
    return TASKS[name](colors, serve)


def read_symbol(model: Any, sym: Any, robot: Any) -> str:
    """A plain-words reading of a learned symbol, from where its grounding samples lie (``robot``: the
    spec or name of the robot whose reach box tells "in reach" from "on the far side").

    Only for reports and figures: the learner named the symbol after its factor
    (``green_s2``); this says what its samples have in common ("green in right_tray").
    """
    names = [model.state_names[v] for v in sym.variables]
    cols = {n: sym.examples[:, j] for j, n in enumerate(names)}
    med = {n: float(np.median(v)) for n, v in cols.items()}
    if not sym.constrained:
        return "anything else"
    parts = []
    xs = [n for n in names if n.endswith("_x") and not n.startswith("hand")]
    if xs:
        c = xs[0][:-2]
        x, y, z = med[f"{c}_x"], med[f"{c}_y"], med[f"{c}_z"]
        if z <= -0.9:
            parts.append(f"{c} not visible (in the gripper)")
        elif np.linalg.norm(np.array([x, y, z]) - np.array(HAND_POINT)) < 0.12:
            parts.append(f"the human holds {c}")
        else:
            region = next((r for r, reg in SCENE_REGIONS.items() if reg.contains((x, y))), None)
            parts.append(f"{c} in {region}" if region else
                         f"{c} on the far side" if x > get_robot_spec(robot).reach_x[1] else
                         f"{c} on the table in reach")
    for n in names:
        if n.endswith("_visible") and not xs:
            parts.append(f"{n[:-8]} {'visible' if med[n] > 0.5 else 'not visible'}")
        elif n == "gripper_held":
            parts.append("gripper holds something" if med[n] > 0.5 else "gripper holds nothing")
        elif n == "gripper_opening":
            parts.append(f"gripper opening {100 * med[n]:.1f} cm")
        elif n == "hand_holding" and not xs:
            parts.append("the human's hand holds an object" if med[n] > 0.5 else "the human's hand is empty")
    return "; ".join(parts)
