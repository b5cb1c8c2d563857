"""The Treasure Game (Konidaris, Kaelbling & Lozano-Pérez 2018, JAIR 61).

A side-view level (:mod:`kinesym.domains.treasure_level` holds the map and the cell
geometry with its documented choices). The player starts on the top ladder (cell (4, 0),
Gaussian noise σ = 1 px), must fetch the gold and bring it back to the top row.

State (9 values in [0, 1]): ``player_x``, ``player_y`` (pixel centre / level width or
height; y grows *downward*, row 0 at the top), ``handle1``, ``handle2`` (angles; up is
U(0.85, 1), down U(0, 0.15)), ``key_x``, ``key_y`` ((0, 0) once the key is used),
``bolt`` (1 = locked), ``gold_x``, ``gold_y``.

Options (9): ``go_left``, ``go_right``, ``up_ladder``, ``down_ladder``, ``down_left``,
``down_right``, ``jump_left``, ``jump_right``, ``interact``. Motion is made of primitive
ticks of 4 px, each covering U(2, 4) px (a move of v covers U(v/2, v)); a walk or climb
stops on the tick that would reach its target, so it ends within 4 px short of the cell
centre. Stepping off a ledge moves exactly one cell over (keeping that offset); the fall
then moves 8 px per tick and lands exactly on the row. A jump lasts 22 or 23
ticks, lands on the target row, 0-4 px short of the target column's centre.
``interact`` next to a handle flips both handles with probability 0.8 (which swaps the
open one of doors 1 and 2), otherwise re-draws that handle's angle within its band; at
the bolt while holding the key it unlocks the bolt (opening door 3) and uses up the key.
The key and the gold are picked up within 24 px and then move with the player.
Rewards: -1 per tick of walking, climbing or falling and per interaction; -5 per jump.

Data collection uses episodes of ``episode_length`` = 1200 random options: reaching the
goal ends an episode, and with 400-option episodes only 1-5 of 32 000 samples reach it
(16-23 with 1200), too few for the final partition.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinesym.domains import treasure_level as lv
from kinesym.options import OptionDomain

PICKUP_PX = 24.0
FLIP_PROBABILITY = 0.8
JUMP_REWARD = -5.0
FALL_PX = 8.0
UP_BAND = (0.85, 1.0)
DOWN_BAND = (0.0, 0.15)

_OPTIONS = ("go_left", "go_right", "up_ladder", "down_ladder", "down_left", "down_right",
            "jump_left", "jump_right", "interact")
_NAMES = ("player_x", "player_y", "handle1", "handle2", "key_x", "key_y", "bolt", "gold_x", "gold_y")
_W, _H = lv.WIDTH_PX, lv.HEIGHT_PX


def _held(ox: float, oy: float, px: float, py: float) -> bool:
    return ox > 0.0 and math.hypot(ox - px, oy - py) < PICKUP_PX


class _World:
    """Decoded state in pixels; built from a state vector, written back with ``vector``."""

    __slots__ = ("px", "py", "h1", "h2", "kx", "ky", "locked", "gx", "gy")

    def __init__(self, s: np.ndarray) -> None:
        self.px, self.py = float(s[0]) * _W, float(s[1]) * _H
        self.h1, self.h2 = float(s[2]), float(s[3])
        self.kx, self.ky = float(s[4]) * _W, float(s[5]) * _H
        self.locked = float(s[6])
        self.gx, self.gy = float(s[7]) * _W, float(s[8]) * _H

    def vector(self) -> np.ndarray:
        return np.array([self.px / _W, self.py / _H, self.h1, self.h2, self.kx / _W,
                         self.ky / _H, self.locked, self.gx / _W, self.gy / _H])

    @property
    def cell(self) -> tuple[int, int]:
        return lv.cell_of(self.px, self.py)

    def key_held(self) -> bool:
        return _held(self.kx, self.ky, self.px, self.py)

    def gold_held(self) -> bool:
        return _held(self.gx, self.gy, self.px, self.py)

    def switches(self) -> lv.Switches:
        objects = {lv.HANDLE1, lv.HANDLE2, lv.BOLT}
        if self.kx > 0.0 and not self.key_held():
            objects.add(lv.cell_of(self.kx, self.ky))
        if not self.gold_held():
            objects.add(lv.cell_of(self.gx, self.gy))
        return lv.Switches(self.h1 < 0.5, self.h2 < 0.5, self.locked < 0.5, frozenset(objects))

    def carry(self) -> None:
        """Pick up objects within reach and move held ones with the player (one tick)."""
        if self.kx > 0.0 and math.hypot(self.kx - self.px, self.ky - self.py) < PICKUP_PX:
            self.kx, self.ky = self.px, self.py
        if math.hypot(self.gx - self.px, self.gy - self.py) < PICKUP_PX:
            self.gx, self.gy = self.px, self.py


class TreasureGame(OptionDomain):
    """The Treasure Game option domain (9-dimensional state, 9 options)."""

    name = "treasure"
    options = _OPTIONS
    state_names = _NAMES
    episode_length = 1200

    def _reset(self) -> np.ndarray:
        x, y = lv.cell_center(*lv.START)
        s = np.empty(9)
        s[0] = (x + self._rng.gauss(0.0, 1.0)) / _W
        s[1] = (y + self._rng.gauss(0.0, 1.0)) / _H
        s[2] = self._rng.uniform(*UP_BAND)
        s[3] = self._rng.uniform(*DOWN_BAND)
        kx, ky = lv.cell_center(*lv.KEY)
        gx, gy = lv.cell_center(*lv.GOLD)
        s[4:9] = kx / _W, ky / _H, 1.0, gx / _W, gy / _H
        return s

    def available(self, s: np.ndarray | None = None) -> np.ndarray:
        w = _World(self.state if s is None else self.check_state(s))
        c, r = w.cell
        sw = w.switches()
        at_handle = (c, r) in (lv.HANDLE1, lv.HANDLE2)
        at_bolt = (c, r) == lv.BOLT and w.locked > 0.5 and w.key_held()
        return np.array([
            lv.walk_stop(c, r, -1, sw) is not None,
            lv.walk_stop(c, r, +1, sw) is not None,
            lv.ladder_target(c, r, up=True) is not None,
            lv.ladder_target(c, r, up=False) is not None,
            lv.fall_target(c, r, -1, sw) is not None,
            lv.fall_target(c, r, +1, sw) is not None,
            lv.jump_target(c, r, -1, sw) is not None,
            lv.jump_target(c, r, +1, sw) is not None,
            at_handle or at_bolt,
        ])

    def is_goal(self, s: np.ndarray | None = None) -> bool:
        w = _World(self.state if s is None else self.check_state(s))
        return w.cell[1] == 0 and w.gold_held()

    # --- options ------------------------------------------------------------------------
    def _run_option(self, k: int) -> tuple[float, int, dict[str, Any]]:
        w = _World(self._state)
        c, r = w.cell
        sw = w.switches()
        name = self.options[k]
        info: dict[str, Any] = {}
        if name in ("go_left", "go_right"):
            col = lv.walk_stop(c, r, -1 if name == "go_left" else 1, sw)
            steps = self._move(w, "px", lv.cell_center(col, r)[0])
            reward = -float(steps)
        elif name in ("up_ladder", "down_ladder"):
            row = lv.ladder_target(c, r, up=name == "up_ladder")
            steps = self._move(w, "py", lv.cell_center(c, row)[1])
            reward = -float(steps)
        elif name in ("down_left", "down_right"):
            direction = -1 if name == "down_left" else 1
            col, row = lv.fall_target(c, r, direction, sw)
            steps = self._move(w, "px", w.px + direction * lv.CELL_PX, snap=True)
            steps += self._fall(w, lv.cell_center(col, row)[1])
            reward = -float(steps)
        elif name in ("jump_left", "jump_right"):
            steps = self._jump(w, lv.jump_target(c, r, -1 if name == "jump_left" else 1, sw))
            reward = JUMP_REWARD
        else:
            steps, reward = 1, -1.0
            info["flipped"] = self._interact(w, (c, r))
        self._state = w.vector()
        return reward, steps, info

    def _move(self, w: _World, axis: str, target_px: float, snap: bool = False) -> int:
        """Noisy primitive moves of U(2, 4) px along ``axis`` ("px" or "py") towards ``target_px``.

        Stops when the next move would reach the target; with ``snap`` the last step lands
        exactly on it. Returns the number of primitive steps taken.
        """
        steps = 0
        while True:
            remaining = target_px - getattr(w, axis)
            v = self._rng.uniform(2.0, 4.0)
            if abs(remaining) <= v:
                if snap:
                    setattr(w, axis, target_px)
                    w.carry()
                    steps += 1
                break
            setattr(w, axis, getattr(w, axis) + math.copysign(v, remaining))
            w.carry()
            steps += 1
        return steps

    def _fall(self, w: _World, target_px: float) -> int:
        steps = 0
        while w.py < target_px:
            w.py = min(target_px, w.py + FALL_PX)
            w.carry()
            steps += 1
        return steps

    def _jump(self, w: _World, target: tuple[int, int]) -> int:
        x0, y0 = w.px, w.py
        tx, ty = lv.cell_center(*target)
        tx -= math.copysign(self._rng.uniform(0.0, 4.0), tx - x0)
        ticks = 22 + (self._rng.random() < 0.5)
        for t in range(1, ticks + 1):
            u = t / ticks
            w.px = x0 + (tx - x0) * u
            w.py = y0 + (ty - y0) * u - 4.0 * lv.CELL_PX * 0.25 * u * (1.0 - u)
            w.carry()
        w.py = ty
        w.carry()
        return ticks

    def _interact(self, w: _World, cell: tuple[int, int]) -> bool:
        if cell == lv.BOLT:
            w.locked, w.kx, w.ky = 0.0, 0.0, 0.0
            return False
        rng = self._rng
        if rng.random() < FLIP_PROBABILITY:
            h1_up = w.h1 >= 0.5
            w.h1 = rng.uniform(*(DOWN_BAND if h1_up else UP_BAND))
            w.h2 = rng.uniform(*(UP_BAND if h1_up else DOWN_BAND))
            return True
        if cell == lv.HANDLE1:
            w.h1 = rng.uniform(*(UP_BAND if w.h1 >= 0.5 else DOWN_BAND))
        else:
            w.h2 = rng.uniform(*(UP_BAND if w.h2 >= 0.5 else DOWN_BAND))
        return False
