"""The Treasure Game's level: the 14 x 13 cell map and its cell-level geometry.

The map is ../shared/DOMAINS.md's (``/`` wall, ``L`` ladder, ``D`` closed door, ``d`` open
door, ``H``/``h`` handle up/down, ``K`` key, ``B`` bolt, ``G`` gold). Cells are
``CELL_PX`` = 48 px; ``(col, row)`` with row 0 at the top.

Documented choices (the rules leave them open):

* A cell is *free* unless it is a wall or a closed door; the player stands in a free cell
  whose cell below is a wall, a closed door or a ladder (*standable*). Ladder cells are
  free; the topmost ladder cell of the map (row 0) is itself a standing place.
* Doors: door 1 (``D`` at (9, 1)) is open iff handle 1 is down, door 2 (``d`` at (9, 4))
  iff handle 2 is down (the handles are coupled, so exactly one of the two is open);
  door 3 (``D`` at (10, 8)) iff the bolt is unlocked.
* A walk (go_left / go_right) moves cell by cell and stops *in* the first cell that has a
  ladder above or below or holds an object (handle, bolt, key or gold not yet taken), or
  *before* a wall, a closed door or a drop (a next cell that is not standable). It is
  unavailable when it would stop where it starts.
* A ladder runs between its bottom (the standable cell below its lowest ladder cell) and
  its top (the cell above its highest ladder cell, or the row-0 ladder cell itself).
* down_left / down_right step into the next cell if it is free but not standable and fall
  to the first standable cell below.
* jump_left / jump_right land one row up, on the first standable of the cells 1 and 2
  over, if the cells flown through (the one above the player and, for 2 over, the one in
  between) are free.
"""

from __future__ import annotations

from dataclasses import dataclass

CELL_PX = 48.0
LEVEL = (
    "////L/////////",
    "/H       D ///",
    "//////////L///",
    "/    /////L///",
    "/K       d  h/",
    "/////   //////",
    "/     /      /",
    "///L//////////",
    "/  L      D G/",
    "/  L      ////",
    "/  L     /////",
    "/B      //////",
    "//////////////",
)
N_COLS = len(LEVEL[0])
N_ROWS = len(LEVEL)
WIDTH_PX = N_COLS * CELL_PX
HEIGHT_PX = N_ROWS * CELL_PX


def _find(ch: str) -> list[tuple[int, int]]:
    return [(c, r) for r, row in enumerate(LEVEL) for c, x in enumerate(row) if x == ch]


HANDLE1 = _find("H")[0]
HANDLE2 = _find("h")[0]
KEY = _find("K")[0]
BOLT = _find("B")[0]
GOLD = _find("G")[0]
DOOR1 = _find("D")[0]  # (9, 1), the first D in reading order
DOOR2 = _find("d")[0]
DOOR3 = _find("D")[1]
START = (4, 0)


@dataclass(frozen=True)
class Switches:
    """The discrete part of the world that changes the geometry."""

    door1_open: bool
    door2_open: bool
    door3_open: bool
    objects: frozenset[tuple[int, int]]  # cells holding an object that stops a walk


def is_wall(c: int, r: int) -> bool:
    """True outside the map or on a wall cell."""
    return not (0 <= c < N_COLS and 0 <= r < N_ROWS) or LEVEL[r][c] == "/"


def is_ladder(c: int, r: int) -> bool:
    """True on a ladder cell."""
    return 0 <= c < N_COLS and 0 <= r < N_ROWS and LEVEL[r][c] == "L"


def is_free(c: int, r: int, sw: Switches) -> bool:
    """A cell the player can occupy: not a wall and not a closed door."""
    if is_wall(c, r):
        return False
    if (c, r) == DOOR1:
        return sw.door1_open
    if (c, r) == DOOR2:
        return sw.door2_open
    if (c, r) == DOOR3:
        return sw.door3_open
    return True


def is_standable(c: int, r: int, sw: Switches) -> bool:
    """Free, with support below (wall, closed door or ladder), or the top ladder cell."""
    if not is_free(c, r, sw):
        return False
    if r == 0 and is_ladder(c, r):
        return True
    return not is_free(c, r + 1, sw) or is_ladder(c, r + 1)


def walk_stop(c: int, r: int, direction: int, sw: Switches) -> int | None:
    """The column where a walk from ``(c, r)`` in ``direction`` (-1/+1) stops, or None."""
    col = c
    while True:
        nxt = col + direction
        if not is_free(nxt, r, sw) or not is_standable(nxt, r, sw):
            break
        col = nxt
        if is_ladder(col, r - 1) or is_ladder(col, r + 1) or (col, r) in sw.objects:
            break
    return None if col == c else col


def ladder_target(c: int, r: int, up: bool) -> int | None:
    """The row a climb from ``(c, r)`` ends in, or None if there is no ladder that way."""
    if up:
        if not is_ladder(c, r - 1):
            return None
        top = r - 1
        while is_ladder(c, top - 1):
            top -= 1
        return top if top == 0 else top - 1
    if not is_ladder(c, r + 1) and not (r == 0 and is_ladder(c, r)):
        return None
    row = r + 1
    while is_ladder(c, row):
        row += 1
    return row


def fall_target(c: int, r: int, direction: int, sw: Switches) -> tuple[int, int] | None:
    """Landing cell of stepping off a ledge from ``(c, r)`` toward ``direction``, or None."""
    nxt = c + direction
    if not is_free(nxt, r, sw) or is_standable(nxt, r, sw) or is_ladder(c, r) and r == 0:
        return None
    row = r
    while not is_standable(nxt, row, sw):
        row += 1
        if not is_free(nxt, row, sw):
            return None
    return nxt, row


def jump_target(c: int, r: int, direction: int, sw: Switches) -> tuple[int, int] | None:
    """Landing cell of a jump from ``(c, r)`` toward ``direction``, or None."""
    if r == 0 or not is_free(c, r - 1, sw) or not is_standable(c, r, sw):
        return None
    one, two = c + direction, c + 2 * direction
    if is_standable(one, r - 1, sw):
        return one, r - 1
    if is_free(one, r - 1, sw) and is_standable(two, r - 1, sw):
        return two, r - 1
    return None


def cell_center(c: int, r: int) -> tuple[float, float]:
    """Pixel centre of cell ``(c, r)``."""
    return (c + 0.5) * CELL_PX, (r + 0.5) * CELL_PX


def cell_of(x_px: float, y_px: float) -> tuple[int, int]:
    """The cell containing pixel ``(x_px, y_px)``."""
    return int(x_px // CELL_PX), int(y_px // CELL_PX)
