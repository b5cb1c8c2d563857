"""The collaborative tabletop: a robot (the spec it is given), the human partner, three coloured objects, trays.

World frame as in :mod:`kinesym.sim.world` (Baxter's base; x forward, y left, z up). The
partner is the articulated human of :mod:`kinesym.sim.human` standing across the table,
facing the robot (:class:`~kinesym.sim.collab_partner.CollabPartner`): its right arm moves
with its own primitives, it grasps only what its glove touches, and a policy set from the
collaborative layer decides what it does. The robot's trays are on its side; the
``partner_tray`` is on the partner's side, out of the arm's reach.

What is where — objects, trays ``"left_tray"`` / ``"right_tray"`` (:class:`Region`, reported
by name with centre and extent), the handover point — is a :class:`Layout`
(:mod:`kinesym.sim.collab_layout`, re-exported here); the arm's reach is its spec's
(:meth:`CollabScene.in_reach`). :class:`CollabScene` builds it in one PyBullet world and resets it
per episode without reloading the robot.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError
from kinesym.robots import RobotSpec
from kinesym.sim.backdrop import BackdropCamera, cull_unseen_links, culled_links_drawn, still_links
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
    PARTNER_REGIONS,
    REGIONS,
    SHAPE_SIZE_M,
    Layout,
    ObjectLayout,
    Region,
)
from kinesym.sim.collab_partner import CollabPartner
from kinesym.sim.contacts import finger_contacts
from kinesym.sim.world import COLORS, TABLE_TOP_Z, World
from kinesym.types import RGBDFrame

#: Physics of the collaborative scene (time step s, solver iterations); ``None`` = the robot spec's.
#: ``benchmarks/sim_step_bench.py`` compares the skills' outcomes at coarser settings with the spec's.
COLLAB_DT: float | None = None
COLLAB_SOLVER_ITERATIONS: int | None = None
#: The robot watching its partner (:meth:`CollabScene.watch_partner`): frame rate (Hz of simulated
#: time) and the chest camera's size for it (px).
WATCH_HZ = 15.0
WATCH_WIDTH, WATCH_HEIGHT = 160, 120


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

    Attributes
    ----------
    world : World
    camera : ChestCamera
    layout : Layout
    regions : dict of str to Region
    partner : CollabPartner
        The human across the table (its ``policy`` is set by the collaborative layer).
    carry : Carry or None
    """

    def __init__(self, layout: Layout | None = None, *, robot: str | RobotSpec | None = None, width: int = 320,
                 height: int = 240, world: World | None = None, dt: float | None = None,
                 solver_iterations: int | None = None) -> None:
        if (robot is None) == (world is None):
            raise InvalidParameterError("CollabScene needs robot= (a robot spec or its name) or world=, not "
                                        f"{'both' if world is not None else 'neither'}")
        self._own_world = world is None
        self.world = world if world is not None else World(
            robot, dt=COLLAB_DT if dt is None else dt,
            solver_iterations=COLLAB_SOLVER_ITERATIONS if solver_iterations is None else solver_iterations)
        self.spec: RobotSpec = self.world.spec
        self._couple_fingers()
        self.regions = dict(REGIONS)
        self.partner_regions = dict(PARTNER_REGIONS)
        self._patches = [self._add_patch(r) for r in (*self.regions.values(), *self.partner_regions.values())]
        self._bodies: dict[str, int] = {}
        self.partner = CollabPartner(self.world)
        #: The robot's links its camera never sees, not drawn (a third-person view draws them).
        self.culled: list[int] = []
        self.camera = CachedCamera(self._backdrop_camera(width, height))
        self.carry: Carry | None = None
        self._gripper_target = self.world.robot.finger_limit_m
        self._steps = 0
        #: > 0 while a judge or the partner reads ground truth (:meth:`judging`).
        self.judge_depth = 0
        self._view: ChestCamera | None = None
        self._watch: Callable[[float, RGBDFrame], None] | None = None
        #: Third-person frames (t, rgb) while recording (:meth:`record_view`).
        self.view_frames: list[tuple[float, np.ndarray]] = []
        #: The world as built, before any object: every reset restores it (positions, velocities, the
        #: solver's contact cache), so a world that ran other episodes starts one as a fresh one does.
        self._built = p.saveState(physicsClientId=self.world.client)
        self.reset(layout or Layout.random(0))

    # --- building ------------------------------------------------------------------------

    def _backdrop_camera(self, width: int, height: int) -> BackdropCamera:
        """The chest camera with the still scene drawn once (floor, table, region patches, the robot's
        pedestal and torso, the partner's legs) and the robot's links it never sees not drawn at all
        (:func:`~kinesym.sim.backdrop.cull_unseen_links`): the frames a full render gives, pixel for
        pixel (:class:`~kinesym.sim.backdrop.BackdropCamera`), for a fraction of the triangles."""
        w, human = self.world, self.partner.human
        camera = ChestCamera.for_robot(self.spec, width, height)
        self.culled = sorted({*self.culled, *cull_unseen_links(w, camera, hide=[human.body])})
        still = still_links(w.client, [w.floor, w.table, *self._patches],
                            {w.robot.body: w.robot.arm, human.body: human.arm})
        return BackdropCamera(camera, w.client, still)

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
        """Remove the objects, ready the arm and the partner, build ``layout`` and let it settle."""
        if not isinstance(layout, Layout):
            raise InvalidParameterError(f"reset needs a Layout, got {type(layout).__name__}")
        c = self.world.client
        self.partner.human.release()
        # last made, first removed: PyBullet hands freed ids out again last-freed first, so the new
        # objects get the ids a fresh world gives them (the solver orders its pairs by id)
        for body in reversed(list(self._bodies.values())):
            p.removeBody(body, physicsClientId=c)
        self.layout = layout
        p.restoreState(self._built, physicsClientId=c)
        self.world.reset_robot()
        self._gripper_target = self.world.robot.finger_limit_m
        self._bodies = {o.color: self._add_object(o) for o in layout.objects}
        self.partner.reset(0 if layout.seed is None else layout.seed)
        self.carry = None
        self._steps = 0  # the partner's clock restarts with the episode: no history carried over
        self.world.restart_clock()  # and so does the world's (skills time their tracking on it)
        self.camera.forget()  # and the camera's backdrop and last frame: no image depends on an earlier episode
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
        return next((n for n, r in {**self.regions, **self.partner_regions}.items() if r.contains(pos)), None)

    def finger_contacts(self, color: str) -> tuple[bool, bool]:
        """Whether the left and right finger touch the ``color`` object (:func:`~kinesym.sim.contacts.finger_contacts`)."""
        return finger_contacts(self.world.robot, self.body(color))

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
        """Advance physics ``n`` steps; the partner acts after every step."""
        bodies = list(self._bodies.values())
        for _ in range(n):
            self.world.step()
            self._steps += 1
            with self.judging():
                self.partner.step(self, bodies)
            if self._view is not None and self._steps % self._view_every == 0:
                with culled_links_drawn(self.world.client, self.world.robot.body, self.culled):
                    self.view_frames.append((self.world.time_s, self._view.render(self.world.client).rgb))
            if self._watch is not None and self._steps % self._watch_every == 0:
                self._watch(self.partner.clock, self._watch_camera.render(self.world.client))

    def watch_partner(self, on_frame: Callable[[float, RGBDFrame], None] | None, *, hz: float = WATCH_HZ,
                      width: int = WATCH_WIDTH, height: int = WATCH_HEIGHT) -> None:
        """Call ``on_frame(t, frame)`` with a chest-camera RGB-D frame every ``1/hz`` s of simulated
        time while the scene steps (None stops it).

        The robot watching its partner: the frames are what its camera sees, at the small size the
        glove's centroid needs (the skills render their own full-size frames).
        """
        if on_frame is None:
            self._watch = None
            return
        if not 1.0 <= hz <= 1.0 / self.world.dt:
            raise InvalidParameterError(f"hz must be in [1, {1.0 / self.world.dt:g}], got {hz!r}")
        self._watch_camera = self._backdrop_camera(width, height)
        self._watch_every = max(1, int(round(1.0 / (hz * self.world.dt))))
        self._watch = on_frame

    def record_view(self, on: bool) -> None:
        """Start (clearing) or stop recording the third-person view at :data:`~kinesym.sim.third_person.VIEW_HZ`.

        For people watching the report only; never an input of the robot.
        """
        from kinesym.sim.third_person import LONG_VIEW_HZ, third_person_camera

        if on:
            self._view = third_person_camera()
            self._view_every = max(1, int(round(1.0 / (LONG_VIEW_HZ * self.world.dt))))
            self.view_frames = []
        else:
            self._view = None

    @contextmanager
    def judging(self) -> Iterator[None]:
        """Marks code that may read ground truth: judges, the partner (a person sees the table).

        Robot-side code runs outside it; a test makes the ground-truth accessors raise there.
        """
        self.judge_depth += 1
        try:
            yield
        finally:
            self.judge_depth -= 1

    def signal(self, kind: str, color: str) -> None:
        """The robot signals the partner (``kind`` ``"request"``) about the ``color`` object (a gesture or a word)."""
        self.partner.hear(kind, color, self.partner.clock)

    def hold_out(self, color: str, point: np.ndarray) -> None:
        """Set-up (a teacher's or a test's): the partner holds the ``color`` object out standing on its
        hand, the palm at ``point``, and lets go when the robot's fingers squeeze it."""
        human = self.partner.human
        human.release()
        human.set_hand(np.asarray(point, float), tol_m=0.01)
        human.attach(self.body(color))
        self.partner.offering = True

    def render(self) -> RGBDFrame:
        """One chest-camera RGB-D frame (the last one again if nothing moved since: :class:`CachedCamera`)."""
        return self.camera.render(self.world.client)

    def describe(self) -> dict:
        """Regions (centre, extent), handover point and layout, for reports."""
        return {"regions": {n: r.to_dict() for n, r in {**self.regions, **self.partner_regions}.items()},
                "hand": list(self.layout.hand), "layout": self.layout.to_dict()}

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


__all__ = ["GLOVE_COLOR", "PARTNER_REGIONS", "REGIONS", "Carry", "CollabScene", "Layout", "ObjectLayout", "Region",
           "hexagonal_prism"]
