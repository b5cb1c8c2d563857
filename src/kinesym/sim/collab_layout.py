"""Layouts of the collaborative tabletop: objects, trays (regions), the handover point, the reach.

World frame as in :mod:`kinesym.sim.world` (Baxter's base; x forward, y left, z up). Objects
are pure green / blue / yellow / purple (never orange = the partner's glove, never red =
Baxter), shapes ``box``, ``cylinder`` and ``prism`` (hexagonal), 10 cm tall, standing. A
:class:`Layout` is drawn from a seed; some objects start on the far side (x > 0.9 m), where
only the human can reach them (``SIM-NOTES.md``: the arm reaches nothing beyond x = 0.90 m).
Regions (:class:`Region`) are flat, unsaturated patches (white, dark grey) on the table, so
colour segmentation never takes a tray for an object.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinesym.errors import InvalidParameterError
from kinesym.sim.human import GLOVE_COLOR  # noqa: F401  (the partner's glove, one colour everywhere)
from kinesym.sim.world import TABLE_TOP_Z

#: Object colours (no orange = glove, no red = Baxter) and shapes of the scene.
OBJECT_COLORS = ("green", "blue", "yellow", "purple")
OBJECT_SHAPES = ("box", "cylinder", "prism")
#: Height of every object (m) and its footprint: box side, cylinder radius, prism circumradius.
OBJECT_HEIGHT_M = 0.10
SHAPE_SIZE_M = {"box": 0.04, "cylinder": 0.02, "prism": 0.0225}
#: Where objects start: in the robot's reach, or on the far side (only the human reaches them).
NEAR_X, NEAR_Y = (0.55, 0.72), (-0.40, -0.15)
FAR_X, FAR_Y = (0.93, 1.00), (-0.45, -0.10)
#: Handover points (world, m): where the robot holds an object out for the partner (its grasp
#: point) and where the partner's palm holds one out for the robot; both reach them.
HAND_X, HAND_Y, HAND_Z = (0.64, 0.72), (-0.38, -0.22), (TABLE_TOP_Z + 0.24, TABLE_TOP_Z + 0.32)
#: The robot's table workspace for top-down grasps is its spec's (``RobotSpec.reach_x``, ``reach_y``):
#: every shipped robot reaches the near zone, the trays and the handover points above.


@dataclass(frozen=True)
class Region:
    """A marked rectangle on the table where objects can be put.

    Attributes
    ----------
    name : str
    centre : (float, float)
        World x, y of its centre (m).
    extent : (float, float)
        Full size along x and y (m).
    rgba : tuple of 4 floats
        Patch colour (unsaturated, so no object colour).
    """

    name: str
    centre: tuple[float, float]
    extent: tuple[float, float]
    rgba: tuple[float, float, float, float] = (0.95, 0.95, 0.95, 1.0)

    def contains(self, xy: np.ndarray, *, margin_m: float = 0.0) -> bool:
        """Whether world (x, y) lies inside, shrunk by ``margin_m`` on each side."""
        d = np.abs(np.asarray(xy, float)[:2] - np.asarray(self.centre))
        return bool(np.all(d <= np.asarray(self.extent) / 2 - margin_m))

    def to_dict(self) -> dict:
        return {"name": self.name, "centre": list(self.centre), "extent": list(self.extent)}


#: The scene's trays, by name.
REGIONS: dict[str, Region] = {
    "left_tray": Region("left_tray", (0.56, -0.02), (0.18, 0.18), (0.95, 0.95, 0.95, 1.0)),
    "right_tray": Region("right_tray", (0.56, -0.56), (0.18, 0.18), (0.30, 0.30, 0.32, 1.0)),
}

#: Trays on the partner's side: only the partner reaches them (the arm reaches nothing beyond x = 0.90 m).
PARTNER_REGIONS: dict[str, Region] = {
    "partner_tray": Region("partner_tray", (0.95, -0.46), (0.12, 0.14), (0.62, 0.62, 0.66, 1.0)),
}


@dataclass(frozen=True)
class ObjectLayout:
    """One object of a layout: colour, shape and standing position (world x, y, yaw)."""

    color: str
    shape: str
    x: float
    y: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if self.color not in OBJECT_COLORS:
            raise InvalidParameterError(f"object colour must be one of {OBJECT_COLORS}, got {self.color!r}")
        if self.shape not in OBJECT_SHAPES:
            raise InvalidParameterError(f"object shape must be one of {OBJECT_SHAPES}, got {self.shape!r}")
        for name in ("x", "y", "yaw"):
            if not np.isfinite(float(getattr(self, name))):
                raise InvalidParameterError(f"ObjectLayout.{name} must be finite")

    def to_dict(self) -> dict:
        return {"color": self.color, "shape": self.shape, "x": self.x, "y": self.y, "yaw": self.yaw}


@dataclass(frozen=True)
class Layout:
    """Where everything starts in one episode.

    Attributes
    ----------
    objects : tuple of ObjectLayout
        1–3 objects with distinct colours.
    hand : (float, float, float)
        Handover point offered by the partner (world, m).
    seed : int or None
        The seed it was drawn from (``None`` for hand-made layouts).
    """

    objects: tuple[ObjectLayout, ...]
    hand: tuple[float, float, float] = (0.65, -0.30, TABLE_TOP_Z + 0.28)
    seed: int | None = None

    def __post_init__(self) -> None:
        objects = tuple(self.objects)
        object.__setattr__(self, "objects", objects)
        if not 1 <= len(objects) <= len(OBJECT_COLORS):
            raise InvalidParameterError(f"a layout needs 1..{len(OBJECT_COLORS)} objects, got {len(objects)}")
        colors = [o.color for o in objects]
        if len(set(colors)) != len(colors):
            raise InvalidParameterError(f"object colours must be distinct, got {colors}")
        hand = tuple(float(v) for v in self.hand)
        if len(hand) != 3 or not all(np.isfinite(hand)):
            raise InvalidParameterError(f"Layout.hand must be 3 finite numbers, got {self.hand!r}")
        object.__setattr__(self, "hand", hand)

    @property
    def colors(self) -> tuple[str, ...]:
        return tuple(o.color for o in self.objects)

    @classmethod
    def random(cls, seed: int, *, n_objects: int = 3, n_far: int | None = None) -> Layout:
        """A seed-deterministic layout: shapes box, cylinder, prism with three of the four colours.

        ``n_far`` objects (default: 0 or 1 at random) start on the far side of the table; the
        others stand between the trays in reach, at least 8 cm apart.
        """
        if not (isinstance(seed, int | np.integer) and seed >= 0):
            raise InvalidParameterError(f"seed must be an integer >= 0, got {seed!r}")
        if not 1 <= n_objects <= 3:
            raise InvalidParameterError(f"n_objects must be 1..3, got {n_objects}")
        rng = np.random.default_rng(seed)
        colors = [OBJECT_COLORS[i] for i in rng.permutation(len(OBJECT_COLORS))[:n_objects]]
        shapes = [OBJECT_SHAPES[i] for i in rng.permutation(len(OBJECT_SHAPES))[:n_objects]]
        n_far = int(rng.integers(0, 2)) if n_far is None else int(n_far)
        if not 0 <= n_far <= n_objects:
            raise InvalidParameterError(f"n_far must be 0..{n_objects}, got {n_far}")
        placed: list[np.ndarray] = []
        objects = []
        for k, (color, shape) in enumerate(zip(colors, shapes, strict=True)):
            xr, yr = (FAR_X, FAR_Y) if k < n_far else (NEAR_X, NEAR_Y)
            for _ in range(200):
                xy = np.array([rng.uniform(*xr), rng.uniform(*yr)])
                if all(np.linalg.norm(xy - q) >= 0.08 for q in placed):
                    break
            placed.append(xy)
            objects.append(ObjectLayout(color, shape, float(xy[0]), float(xy[1]), float(rng.uniform(-0.35, 0.35))))
        hand = (rng.uniform(*HAND_X), rng.uniform(*HAND_Y), rng.uniform(*HAND_Z))
        return cls(tuple(objects), hand=hand, seed=int(seed))

    def to_dict(self) -> dict:
        return {"objects": [o.to_dict() for o in self.objects], "hand": list(self.hand), "seed": self.seed}

    @classmethod
    def from_dict(cls, d: dict) -> Layout:
        try:
            return cls(tuple(ObjectLayout(**o) for o in d["objects"]), hand=tuple(d["hand"]), seed=d.get("seed"))
        except (KeyError, TypeError) as exc:
            raise InvalidParameterError(f"not a layout dictionary: {exc}") from None
