"""The collaborative tabletop: Baxter, a human partner's hand, three coloured objects, two trays.

World frame as in :mod:`kinesym.sim.world` (Baxter's base; x forward, y left, z up). The
human partner stands across the table (x ≈ 1.35 m, facing the robot) and offers a hand over
the table at a *handover point* the robot can reach. Until the articulated partner of
:mod:`kinesym.sim.human` is wired in, the partner is a :class:`StaticHand`: a small orange
glove body (visual only) at the handover point, which *closes* on an object brought within
:data:`HAND_GRASP_RADIUS_M` of it (a fixed constraint holds the object) and *lets go* when
the robot's two fingers squeeze the object it holds.

Table regions (:class:`Region`) are flat, unsaturated patches (white, dark grey) on the
table top, so the colour segmentation of the objects never confuses them with an object:
``"left_tray"`` (robot's left, +y) and ``"right_tray"``. Objects are pure green / blue /
yellow / purple (never orange = glove, never red = Baxter); shapes ``box``, ``cylinder``
and ``prism`` (hexagonal), standing. A :class:`Layout` draws positions from a seed; some
objects start on the far side (x > 0.9 m), where only the human can reach them
(``SIM-NOTES.md``: the arm reaches nothing beyond x = 0.90 m).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError, KinesymError
from kinesym.sim.camera import ChestCamera
from kinesym.sim.world import COLORS, TABLE_TOP_Z, World
from kinesym.types import RGBDFrame

#: Object colours (no orange = glove, no red = Baxter) and shapes of the scene.
OBJECT_COLORS = ("green", "blue", "yellow", "purple")
OBJECT_SHAPES = ("box", "cylinder", "prism")
GLOVE_COLOR = "orange"
#: Height of every object (m) and its footprint: box side, cylinder radius, prism circumradius.
OBJECT_HEIGHT_M = 0.10
SHAPE_SIZE_M = {"box": 0.04, "cylinder": 0.02, "prism": 0.0225}
#: Where objects start: in the robot's reach, or on the far side (only the human reaches them).
NEAR_X, NEAR_Y = (0.55, 0.72), (-0.40, -0.15)
FAR_X, FAR_Y = (0.93, 1.00), (-0.45, -0.10)
#: Handover points the partner offers (grasp point of a held object; world, m).
HAND_X, HAND_Y, HAND_Z = (0.60, 0.70), (-0.40, -0.22), (TABLE_TOP_Z + 0.20, TABLE_TOP_Z + 0.28)
#: The glove sits this far behind the held object's centre (towards the human), m.
GLOVE_OFFSET = (0.045, 0.0, -0.01)
GLOVE_HALF_EXTENTS = (0.02, 0.035, 0.045)
#: The hand closes on an object whose centre comes this close to the handover point (m).
HAND_GRASP_RADIUS_M = 0.05
#: ... while it moves slower than this (m/s).
HAND_STILL_M_S = 0.05
#: The hand lets go after the robot squeezed the object for this many hand updates (4 steps each).
SQUEEZE_UPDATES = 6
#: The robot's table workspace for top-down grasps (SIM-NOTES, measured with Baxter.ik).
REACH_X, REACH_Y = (0.45, 0.80), (-0.65, 0.10)


def in_reach(xy: np.ndarray) -> bool:
    """Whether a table point (x, y) in metres lies in the arm's top-down workspace."""
    x, y = float(xy[0]), float(xy[1])
    return REACH_X[0] <= x <= REACH_X[1] and REACH_Y[0] <= y <= REACH_Y[1]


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
    hand: tuple[float, float, float] = (0.65, -0.30, TABLE_TOP_Z + 0.24)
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
            objects.append(ObjectLayout(color, shape, float(xy[0]), float(xy[1]), float(rng.uniform(-0.6, 0.6))))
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


class StaticHand:
    """The partner's hand as a fixed glove at the handover point (stand-in for the full human).

    The hand holds at most one object through a fixed constraint to the world at the pose the
    object had when the hand closed. :meth:`update` (called by :meth:`CollabScene.step`)
    closes the hand on an object brought near the handover point, and opens it when the
    robot's two fingers squeeze the held object.

    Attributes
    ----------
    point : ndarray, shape (3,)
        Handover point: where a held object's centre is (world, m).
    glove : int
        Body id of the orange glove (visual only).
    holding : str or None
        Colour of the held object.
    """

    def __init__(self, scene: CollabScene, point: np.ndarray) -> None:
        self.scene = scene
        self.point = np.asarray(point, float)
        c = scene.world.client
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=list(GLOVE_HALF_EXTENTS), rgbaColor=COLORS[GLOVE_COLOR],
                                  physicsClientId=c)
        self.glove = p.createMultiBody(0, -1, vis, basePosition=(self.point + GLOVE_OFFSET).tolist(), physicsClientId=c)
        self.holding: str | None = None
        self.accepting = True
        self._constraint: int | None = None
        self._let_go: str | None = None
        self._from_robot = False
        self._squeeze = 0

    def grasp(self, color: str) -> None:
        """Close the hand on the ``color`` object where it is now."""
        body = self.scene.body(color)
        self.release()
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.scene.world.client)
        self._constraint = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos,
                                              childFrameOrientation=orn, physicsClientId=self.scene.world.client)
        p.changeConstraint(self._constraint, maxForce=60.0, physicsClientId=self.scene.world.client)
        self.holding = color
        self._from_robot = any(self.scene.finger_contacts(color))
        self._squeeze = 0

    def release(self) -> None:
        """Open the hand (whatever it holds falls or stays in the robot's gripper)."""
        if self._constraint is not None:
            p.removeConstraint(self._constraint, physicsClientId=self.scene.world.client)
        self._constraint, self.holding = None, None

    def hold_at_point(self, color: str) -> None:
        """Teleport the ``color`` object into the hand (standing, centre at the point) and hold it."""
        body = self.scene.body(color)
        p.resetBasePositionAndOrientation(body, self.point.tolist(), [0, 0, 0, 1], physicsClientId=self.scene.world.client)
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.scene.world.client)
        self.grasp(color)

    def update(self) -> None:
        """Close on an object held still at the point; let go when the robot starts squeezing it.

        The hand does not close again on an object it let go of until that object has left
        the grasp radius. It lets go when the robot's fingers have squeezed the object for
        :data:`SQUEEZE_UPDATES` checks in a row — but not while the robot still touches an
        object it has just handed over (the squeeze has to start after the robot let go).
        """
        scene = self.scene
        c = scene.world.client
        if self.holding is None:
            if self._let_go is not None and np.linalg.norm(scene.object_position(self._let_go) - self.point) > HAND_GRASP_RADIUS_M:
                self._let_go = None
            if not self.accepting:
                return
            for color in scene.colors:
                near = np.linalg.norm(scene.object_position(color) - self.point) <= HAND_GRASP_RADIUS_M
                still = np.linalg.norm(p.getBaseVelocity(scene.body(color), physicsClientId=c)[0]) < HAND_STILL_M_S
                if near and still and color != self._let_go:
                    self.grasp(color)
                    return
        elif self._from_robot:
            self._from_robot = any(scene.finger_contacts(self.holding))
        else:
            self._squeeze = self._squeeze + 1 if scene.robot_squeezes(self.holding) else 0
            if self._squeeze >= SQUEEZE_UPDATES:
                self._let_go = self.holding
                self.release()


@dataclass
class Carry:
    """What the robot believes it carries (set by pick/take, cleared by place/give).

    ``grasp_height_m`` is the grasp point's height above the object's perceived bottom.
    """

    color: str
    grasp_height_m: float


class CollabScene:
    """Builds and resets the collaborative tabletop in one PyBullet world.

    Parameters
    ----------
    layout : Layout, optional
        The start (default ``Layout.random(0)``).
    width, height : int
        Chest-camera frame size (small frames keep skills fast).
    world : World, optional
        Reuse a world (Baxter loads once); the scene owns it otherwise.
    human : str
        ``"static"``: the :class:`StaticHand` glove.

    Attributes
    ----------
    world : World
    camera : ChestCamera
    layout : Layout
    regions : dict of str to Region
    hand : StaticHand
    carry : Carry or None
    """

    def __init__(self, layout: Layout | None = None, *, width: int = 320, height: int = 240,
                 world: World | None = None, human: str = "static") -> None:
        if human != "static":
            raise InvalidParameterError(f"human must be 'static', got {human!r}")
        self._own_world = world is None
        self.world = world if world is not None else World()
        self.camera = ChestCamera(width, height)
        self.regions = dict(REGIONS)
        self._patches = [self._add_patch(r) for r in self.regions.values()]
        self._bodies: dict[str, int] = {}
        self.hand: StaticHand | None = None
        self.carry: Carry | None = None
        self._gripper_target = self.world.robot.finger_limit_m
        self._steps = 0
        self.reset(layout or Layout.random(0))

    # --- building ------------------------------------------------------------------------

    def _add_patch(self, region: Region) -> int:
        half = [region.extent[0] / 2, region.extent[1] / 2, 0.0005]
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=list(region.rgba), physicsClientId=self.world.client)
        return p.createMultiBody(0, -1, vis, basePosition=[*region.centre, TABLE_TOP_Z + 0.0006],
                                 physicsClientId=self.world.client)

    def _add_object(self, obj: ObjectLayout) -> int:
        c, rgba, h = self.world.client, COLORS[obj.color], OBJECT_HEIGHT_M
        size = SHAPE_SIZE_M[obj.shape]
        if obj.shape == "box":
            half = [size / 2, size / 2, h / 2]
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=c)
        elif obj.shape == "cylinder":
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=size, height=h, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_CYLINDER, radius=size, length=h, rgbaColor=rgba, physicsClientId=c)
        else:
            verts, faces = hexagonal_prism(size, h)
            col = p.createCollisionShape(p.GEOM_MESH, vertices=verts.tolist(), physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_MESH, vertices=verts.tolist(), indices=faces.ravel().tolist(),
                                      rgbaColor=rgba, physicsClientId=c)
        body = p.createMultiBody(0.1, col, vis, basePosition=[obj.x, obj.y, TABLE_TOP_Z + h / 2],
                                 baseOrientation=p.getQuaternionFromEuler([0, 0, obj.yaw]), physicsClientId=c)
        p.changeDynamics(body, -1, lateralFriction=1.0, spinningFriction=0.001, rollingFriction=0.0005,
                         physicsClientId=c)
        return body

    def reset(self, layout: Layout) -> None:
        """Remove the objects and the hand, ready the arm, build ``layout`` and let it settle."""
        if not isinstance(layout, Layout):
            raise InvalidParameterError(f"reset needs a Layout, got {type(layout).__name__}")
        c = self.world.client
        if self.hand is not None:
            self.hand.release()
            p.removeBody(self.hand.glove, physicsClientId=c)
        for body in self._bodies.values():
            p.removeBody(body, physicsClientId=c)
        self.layout = layout
        self.world.reset_robot()
        self._gripper_target = self.world.robot.finger_limit_m
        self._bodies = {o.color: self._add_object(o) for o in layout.objects}
        self.hand = StaticHand(self, np.array(layout.hand))
        self.carry = None
        self.world.settle(0.2)

    # --- queries -------------------------------------------------------------------------

    @property
    def colors(self) -> tuple[str, ...]:
        return tuple(self._bodies)

    @property
    def region_names(self) -> tuple[str, ...]:
        return tuple(self.regions)

    def body(self, color: str) -> int:
        """Body id of the ``color`` object; :class:`KinesymError` for a colour not in the scene."""
        if color not in self._bodies:
            raise InvalidParameterError(f"no {color!r} object in the scene (colours: {list(self._bodies)})")
        return self._bodies[color]

    def region(self, name: str) -> Region:
        if name not in self.regions:
            raise InvalidParameterError(f"unknown region {name!r} (regions: {list(self.regions)})")
        return self.regions[name]

    def object_position(self, color: str) -> np.ndarray:
        """True centre of the ``color`` object (3,), world m — for judges and tests, not for skills' inputs."""
        return np.array(p.getBasePositionAndOrientation(self.body(color), physicsClientId=self.world.client)[0])

    def region_of(self, color: str) -> str | None:
        """Name of the region the object rests in (centre inside, near the table), else ``None``."""
        pos = self.object_position(color)
        if pos[2] > TABLE_TOP_Z + OBJECT_HEIGHT_M:
            return None
        return next((n for n, r in self.regions.items() if r.contains(pos)), None)

    def finger_contacts(self, color: str) -> tuple[bool, bool]:
        """Whether the left and right finger touch the ``color`` object."""
        robot, touching = self.world.robot, set()
        for cp in p.getContactPoints(bodyA=robot.body, bodyB=self.body(color), physicsClientId=self.world.client):
            touching.add(cp[3])
        left, right = robot.finger_link_sets
        return bool(touching & left), bool(touching & right)

    def robot_squeezes(self, color: str) -> bool:
        """Both fingers touch the object and the gripper is commanded closed (from joint states)."""
        robot = self.world.robot
        states = p.getJointStates(robot.body, robot.fingers, physicsClientId=self.world.client)
        closing = all(abs(s[1]) < 0.01 for s in states) and self._gripper_target < 0.5 * robot.finger_limit_m
        return closing and all(self.finger_contacts(color))

    def command_gripper(self, opening_m: float) -> None:
        """Command the fingers (each ``opening_m`` from closed) and remember the command."""
        self.world.robot.command_gripper(opening_m)
        self._gripper_target = float(opening_m)

    def held_by_robot(self) -> str | None:
        """The object both fingers touch while it is off the table (physics), else ``None``."""
        for color in self.colors:
            if all(self.finger_contacts(color)) and self.object_position(color)[2] > TABLE_TOP_Z + OBJECT_HEIGHT_M / 2 + 0.02:
                return color
        return None

    # --- time and sensing ----------------------------------------------------------------

    def step(self, n: int = 1) -> None:
        """Advance physics ``n`` steps; the hand reacts every 4 steps."""
        for _ in range(n):
            self.world.step()
            self._steps += 1
            if self._steps % 4 == 0:
                self.hand.update()

    def render(self) -> RGBDFrame:
        """One chest-camera RGB-D frame."""
        return self.camera.render(self.world.client)

    def describe(self) -> dict:
        """Regions (centre, extent), handover point and layout, for reports."""
        return {"regions": {n: r.to_dict() for n, r in self.regions.items()}, "hand": self.hand.point.tolist(),
                "layout": self.layout.to_dict()}

    def close(self) -> None:
        if self._own_world:
            self.world.close()

    def __enter__(self) -> CollabScene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def hexagonal_prism(circumradius: float, height: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (12, 3) and outward triangles (20, 3) of a hexagonal prism centred at the origin."""
    a = np.arange(6) * np.pi / 3
    ring = np.stack([circumradius * np.cos(a), circumradius * np.sin(a)], axis=1)
    verts = np.vstack([np.hstack([ring, np.full((6, 1), -height / 2)]), np.hstack([ring, np.full((6, 1), height / 2)])])
    faces = []
    for i in range(6):
        j = (i + 1) % 6
        faces += [(i, j, 6 + j), (i, 6 + j, 6 + i)]
    faces += [(0, i + 1, i) for i in range(1, 5)] + [(6, 6 + i, 6 + i + 1) for i in range(1, 5)]
    return verts, np.array(faces)


__all__ = ["GLOVE_COLOR", "REGIONS", "Carry", "CollabScene", "KinesymError", "Layout", "ObjectLayout", "Region",
           "StaticHand", "hexagonal_prism", "in_reach"]
