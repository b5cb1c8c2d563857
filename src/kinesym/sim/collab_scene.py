"""The collaborative tabletop: a robot (the spec it is given), a human partner's hand, three coloured
objects, two trays.

World frame as in :mod:`kinesym.sim.world` (Baxter's base; x forward, y left, z up). The
human partner stands across the table (x ≈ 1.35 m, facing the robot) and offers a hand over
the table at a *handover point* the robot can reach. Until the articulated partner of
:mod:`kinesym.sim.human` is wired in, the partner is a :class:`StaticHand`: a small orange
glove body (visual only) at the handover point, which *closes* on an object held still within
:data:`HAND_GRASP_RADIUS_M` of it (a fixed constraint holds the object) and *lets go* when
the robot's two fingers squeeze the object it holds.

What is where — objects, trays ``"left_tray"`` / ``"right_tray"`` (:class:`Region`, reported
by name with centre and extent), the handover point — is a :class:`Layout`
(:mod:`kinesym.sim.collab_layout`, re-exported here); the arm's reach is its spec's
(:meth:`CollabScene.in_reach`). :class:`CollabScene` builds it in one PyBullet world and resets it
per episode without reloading the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError
from kinesym.robots import RobotSpec
from kinesym.sim.camera import CachedCamera, ChestCamera
from kinesym.sim.collab_layout import (  # noqa: F401  (re-exported: the scene's public names)
    FAR_X,
    FAR_Y,
    GLOVE_COLOR,
    HAND_X,
    HAND_Y,
    HAND_Z,
    NEAR_X,
    NEAR_Y,
    OBJECT_COLORS,
    OBJECT_HEIGHT_M,
    OBJECT_SHAPES,
    REGIONS,
    SHAPE_SIZE_M,
    Layout,
    ObjectLayout,
    Region,
)
from kinesym.sim.contacts import finger_contacts
from kinesym.sim.world import COLORS, TABLE_TOP_Z, World
from kinesym.types import RGBDFrame

#: The glove sits this far behind the held object's centre (towards the human), m.
GLOVE_OFFSET = (0.045, 0.0, -0.01)
GLOVE_HALF_EXTENTS = (0.02, 0.035, 0.045)
#: The hand closes on an object whose centre is this close to the handover point (m) ...
HAND_GRASP_RADIUS_M = 0.04
#: ... and has moved slower than this (m/s) for HAND_STILL_UPDATES hand updates (0.15 s): an
#: object offered and held there, not one swept past (a lift that ends near the point).
HAND_STILL_M_S = 0.05
HAND_STILL_UPDATES = 9
#: The hand reacts (:meth:`StaticHand.update`) at this rate, whatever the physics step (Hz).
HAND_UPDATE_HZ = 60.0
#: Physics of the collaborative scene (time step s, solver iterations); ``None`` = the robot spec's.
#: ``benchmarks/sim_step_bench.py`` compares the skills' outcomes at coarser settings with the spec's.
COLLAB_DT: float | None = None
COLLAB_SOLVER_ITERATIONS: int | None = None
#: Force of the hand's hold (N): holds the 0.1 kg objects, yields to the closing gripper (a hand
#: is compliant), so the fingers centre the object instead of stalling on one side.
HAND_FORCE_N = 4.0
#: The hand lets go after the robot squeezed the object for this many hand updates (1/60 s each).
SQUEEZE_UPDATES = 6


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
        self._still: dict[str, int] = {}

    def grasp(self, color: str) -> None:
        """Close the hand on the ``color`` object where it is now."""
        body = self.scene.body(color)
        self.release()
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.scene.world.client)
        self._constraint = p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], pos,
                                              childFrameOrientation=orn, physicsClientId=self.scene.world.client)
        p.changeConstraint(self._constraint, maxForce=HAND_FORCE_N, physicsClientId=self.scene.world.client)
        self.holding = color
        self._from_robot = any(self.scene.finger_contacts(color))
        self._squeeze = 0
        self._still = {}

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
        """Close on an object held still at the point (0.15 s); let go when the robot squeezes it.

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
                offered = near and still and color != self._let_go
                self._still[color] = self._still.get(color, 0) + 1 if offered else 0
                if self._still[color] >= HAND_STILL_UPDATES:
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
    robot : str or RobotSpec, optional
        The robot (a key of :data:`~kinesym.robots.ROBOT_SPECS` or a spec): the scene builds and
        owns a world with it. Give ``robot`` or ``world``, not both.
    world : World, optional
        Reuse a world (the robot loads once); its robot is the scene's.
    dt, solver_iterations : optional
        Physics of a new world (default :data:`COLLAB_DT`, :data:`COLLAB_SOLVER_ITERATIONS`);
        ignored with ``world``.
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

    def __init__(self, layout: Layout | None = None, *, robot: str | RobotSpec | None = None, width: int = 320,
                 height: int = 240, world: World | None = None, human: str = "static", dt: float | None = None,
                 solver_iterations: int | None = None) -> None:
        if human != "static":
            raise InvalidParameterError(f"human must be 'static', got {human!r}")
        if (robot is None) == (world is None):
            raise InvalidParameterError("CollabScene needs robot= (a robot spec or its name) or world=, not "
                                        f"{'both' if world is not None else 'neither'}")
        self._own_world = world is None
        self.world = world if world is not None else World(
            robot, dt=COLLAB_DT if dt is None else dt,
            solver_iterations=COLLAB_SOLVER_ITERATIONS if solver_iterations is None else solver_iterations)
        self.spec: RobotSpec = self.world.spec
        self.camera = CachedCamera(ChestCamera.for_robot(self.spec, width, height))
        #: Physics steps between two hand updates (:data:`HAND_UPDATE_HZ`).
        self.hand_every = max(1, int(round(1.0 / (HAND_UPDATE_HZ * self.world.dt))))
        self._couple_fingers()
        self.regions = dict(REGIONS)
        self._patches = [self._add_patch(r) for r in self.regions.values()]
        self._bodies: dict[str, int] = {}
        self.hand: StaticHand | None = None
        self.carry: Carry | None = None
        self._gripper_target = self.world.robot.finger_limit_m
        self._steps = 0
        self.reset(layout or Layout.random(0))

    # --- building ------------------------------------------------------------------------

    def _couple_fingers(self) -> None:
        """Gear the two finger joints together (``q_right = gear · q_left``, the spec's
        :attr:`~kinesym.robots.RobotSpec.finger_gear_ratio`), as a one-motor gripper is.

        The URDF's mimic tag is ignored by PyBullet, so the fingers are two independent,
        force-limited motors; squeezing an object, both saturate and the pair is neutrally
        stable sideways: a lateral push (the arm swinging a held object) slides the grip until
        one finger hits its limit and the object slips. Measured: an 8 N sideways push moved
        the ungeared fingers from (17.7, −17.7) mm to (30.0, −5.4) mm; geared, they stayed.
        """
        r, c = self.world.robot, self.world.client
        gear = p.createConstraint(r.body, r.fingers[0], r.body, r.fingers[1], p.JOINT_GEAR, [0, 1, 0], [0, 0, 0],
                                  [0, 0, 0], physicsClientId=c)
        # Bullet's gear holds q_B = −gearRatio · q_A (measured on both shipped grippers).
        p.changeConstraint(gear, gearRatio=-self.spec.finger_gear_ratio, maxForce=200.0, erp=0.2, physicsClientId=c)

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
        self._steps = 0  # the hand's update phase restarts with the episode: no history carried over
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

    def in_reach(self, xy: np.ndarray) -> bool:
        """Whether a table point (x, y) in metres lies in the robot's top-down reach box (its spec's)."""
        return self.spec.in_reach(xy)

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
        """Whether the left and right finger touch the ``color`` object (:func:`~kinesym.sim.contacts.finger_contacts`)."""
        return finger_contacts(self.world.robot, self.body(color))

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
        """Advance physics ``n`` steps; the hand reacts every :attr:`hand_every` steps (60 Hz)."""
        for _ in range(n):
            self.world.step()
            self._steps += 1
            if self._steps % self.hand_every == 0:
                self.hand.update()

    def render(self) -> RGBDFrame:
        """One chest-camera RGB-D frame (the last one again if nothing moved since: :class:`CachedCamera`)."""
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


__all__ = ["GLOVE_COLOR", "REGIONS", "Carry", "CollabScene", "Layout", "ObjectLayout", "Region", "StaticHand",
           "hexagonal_prism"]
