"""Watching the partner: the articulated human performs a primitive while the chest camera records.

:class:`WatchScene` holds one PyBullet world with the robot at its ready pose, the human of
:mod:`kinesym.sim.human` across the table, the chest camera, coloured objects on the partner's
side and the two tray patches. :meth:`WatchScene.watch` plays one
:class:`~kinesym.sim.partner_primitives.PrimitiveMotion`:

1. the objects stand where the :class:`~kinesym.sim.partner_primitives.PartnerTable` says; for
   ``place`` and ``offer`` the hand starts holding one (a grasp constraint made on touch);
   for ``take`` the object the robot holds out floats at the handover point;
2. every camera frame (``frame_hz``, 15–30 Hz) the hand is put on its path by IK
   (:meth:`Human.set_hand`), physics advances to the frame's time (a held object follows
   its constraint), and the camera renders; ``perceive(frame)`` returns the glove's world
   position or raises :class:`~kinesym.errors.ObjectNotFound` (a missed frame, NaN);
3. the first frame also goes to ``perceive_objects(frame)``, the objects' perceived centres.

Perception is injected (nothing here imports it). The :class:`WatchedMotion` keeps what the
camera saw and, separately, the ground truth (palm path, true phase) for labels and judges.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import pybullet as p

from kinesym.errors import InvalidParameterError, ObjectNotFound, UnreachableTarget
from kinesym.robots import RobotSpec
from kinesym.sim.backdrop import cull_unseen_links
from kinesym.sim.camera import ChestCamera
from kinesym.sim.collab_layout import OBJECT_HEIGHT_M, SHAPE_SIZE_M
from kinesym.sim.human import Human
from kinesym.sim.partner_primitives import TRAY_BOXES, PartnerTable, PrimitiveMotion, TableTargets
from kinesym.sim.world import COLORS, TABLE_TOP_Z, World
from kinesym.types import RGBDFrame

#: ``perceive(frame) -> glove xyz (3,) world`` or raises ObjectNotFound.
PerceiveGlove = Callable[[RGBDFrame], np.ndarray]
#: ``perceive_objects(frame) -> {colour: centre (3,) world}`` for the colours it finds.
PerceiveObjects = Callable[[RGBDFrame], Mapping[str, np.ndarray]]
#: Tray patch size (m) and colour (unsaturated: never an object colour).
TRAY_EXTENT_M = 0.16
TRAY_RGBA = (0.92, 0.92, 0.92, 1.0)
PATCH_Z = TABLE_TOP_Z + 0.0006


@dataclass(frozen=True, eq=False)
class WatchedMotion:
    """One primitive as the robot's camera saw it, with the ground truth kept apart.

    Attributes
    ----------
    primitive, target : str
        Labels (ground truth).
    t : ndarray, shape (n,)
        Frame times (s since the motion's clock started; the pause comes first).
    glove : ndarray, shape (n, 3)
        Perceived glove position per frame (world, m); NaN rows = glove not found.
    targets : TableTargets
        The candidate targets as perceived at the first frame (objects) and known (trays, robot).
    truth : ndarray, shape (n, 3)
        True palm position per frame (ground truth: evaluation only).
    phase : ndarray, shape (n,)
        True phase of the movement per frame (0 before it starts, 1 after it arrived).
    onset_s, arrival_s : float
        True start and end of the movement (s).
    speed_factor : float
        True speed factor.
    """

    primitive: str
    target: str
    t: np.ndarray
    glove: np.ndarray
    targets: TableTargets
    truth: np.ndarray
    phase: np.ndarray
    onset_s: float
    arrival_s: float
    speed_factor: float

    @property
    def label(self) -> tuple[str, str]:
        """``(primitive, target)``."""
        return self.primitive, self.target


class WatchScene:
    """World, human, chest camera, objects and trays for watching the partner (robot at rest).

    Parameters
    ----------
    robot : str or RobotSpec
        The robot at rest (its spec or name); the camera is on its mount.
    width, height : int
        Camera frame size (px); 160×120 finds the glove at the table's far side.
    dt : float
        Physics step (s).
    seed : int
        Seed of the camera's noise (none by default).
    """

    def __init__(self, robot: str | RobotSpec, *, width: int = 160, height: int = 120, dt: float = 1.0 / 120.0,
                 seed: int = 0) -> None:
        self.world = World(robot, dt=dt)
        self.human = Human(self.world)
        self.camera = ChestCamera.for_robot(self.world.spec, width, height, seed=seed)
        self.rest = self.human.rest_hand.copy()
        c = self.world.client
        self._patches = {}
        for name, (xr, yr) in TRAY_BOXES.items():
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[TRAY_EXTENT_M / 2, TRAY_EXTENT_M / 2, 0.0005],
                                      rgbaColor=list(TRAY_RGBA), physicsClientId=c)
            self._patches[name] = p.createMultiBody(0, -1, vis, basePosition=[np.mean(xr), np.mean(yr), PATCH_Z],
                                                    physicsClientId=c)
        self.culled = cull_unseen_links(self.world, self.camera, hide=[self.human.body])
        self._bodies: dict[str, int] = {}

    def reachable(self, palm: np.ndarray) -> bool:
        """Whether the partner's palm can be put at ``palm`` (m)."""
        return self.human.reachable(np.asarray(palm, float))

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> WatchScene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- set-up ------------------------------------------------------------------------

    def _set_objects(self, table: PartnerTable, primitive: PrimitiveMotion) -> None:
        c = self.world.client
        for body in self._bodies.values():
            p.removeBody(body, physicsClientId=c)
        self._bodies = {}
        for name, xyz in table.trays.items():
            if name in self._patches:
                p.resetBasePositionAndOrientation(self._patches[name], [xyz[0], xyz[1], PATCH_Z], [0, 0, 0, 1],
                                                  physicsClientId=c)
        for k, (color, xyz) in enumerate(sorted(table.objects.items())):
            self._bodies[color] = self._object(color, xyz, box=k % 2 == 0, mass=0.1 if color == primitive.holding else 0.0)
        if primitive.primitive == "take":
            free = next(col for col in COLORS if col not in table.objects and col != "orange")
            self._bodies[free] = self._object(free, table.handover, box=False, mass=0.0)

    def _object(self, color: str, xyz: np.ndarray, *, box: bool, mass: float) -> int:
        c, h = self.world.client, OBJECT_HEIGHT_M / 2
        if box:
            half = [SHAPE_SIZE_M["box"] / 2, SHAPE_SIZE_M["box"] / 2, h]
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=COLORS[color], physicsClientId=c)
        else:
            r = SHAPE_SIZE_M["cylinder"]
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=2 * h, physicsClientId=c)
            vis = p.createVisualShape(p.GEOM_CYLINDER, radius=r, length=2 * h, rgbaColor=COLORS[color], physicsClientId=c)
        return p.createMultiBody(mass, col, vis, basePosition=np.asarray(xyz, float).tolist(), physicsClientId=c)

    # --- one motion --------------------------------------------------------------------

    def watch(self, primitive: PrimitiveMotion, table: PartnerTable, perceive: PerceiveGlove, *,
              perceive_objects: PerceiveObjects | None = None, frame_hz: float = 15.0,
              hold_s: float = 0.3) -> WatchedMotion:
        """Play ``primitive`` at ``table`` and record the camera's view of the glove (module docstring)."""
        if not 15.0 <= frame_hz <= 30.0:
            raise InvalidParameterError(f"frame_hz must be in [15, 30], got {frame_hz!r}")
        motion, world, human = primitive.motion, self.world, self.human
        human.reset_pose()
        self._set_objects(table, primitive)
        human.set_hand(motion.start)
        if primitive.holding is not None:
            human.attach(self._bodies[primitive.holding])
        times = np.arange(0.0, motion.arrival_s + hold_s + 1e-9, 1.0 / frame_hz)
        glove, truth = np.full((times.shape[0], 3), np.nan), np.zeros((times.shape[0], 3))
        steps_done, seen = 0, None
        for i, t in enumerate(times):
            goal = motion.position(t)
            try:
                human.set_hand(goal)
            except UnreachableTarget:  # a path point just outside the arm's reach: as far as it goes
                human.reach_toward(goal)
            n = int(round(t / world.dt)) - steps_done
            if primitive.holding is not None and n > 0:
                world.step(n)
            steps_done += max(n, 0)
            frame = self.camera.render(world.client)
            if i == 0 and perceive_objects is not None:
                seen = dict(perceive_objects(frame))
            try:
                glove[i] = np.asarray(perceive(frame), dtype=float)
            except ObjectNotFound:
                pass
            truth[i] = human.hand_position()
        human.release()
        return WatchedMotion(primitive.primitive, primitive.target, times, glove,
                             table.targets(holding=primitive.holding, perceived=seen), truth, motion.phase(times),
                             motion.onset_s, motion.arrival_s, motion.speed_factor)


def path_motion(primitive: PrimitiveMotion, table: PartnerTable, *, frame_hz: float = 15.0, hold_s: float = 0.3,
                noise_m: float = 0.0, seed: int = 0) -> WatchedMotion:
    """The motion as a perfect tracker would see it, without the camera: the planned palm path + noise.

    Synthetic data for checking the maths (phase, speed) against a known truth; ``noise_m`` is
    the std of independent Gaussian noise per axis (m).
    """
    motion = primitive.motion
    times = np.arange(0.0, motion.arrival_s + hold_s + 1e-9, 1.0 / frame_hz)
    truth = motion.position(times)
    glove = truth + np.random.default_rng(seed).normal(0.0, noise_m, truth.shape)
    return WatchedMotion(primitive.primitive, primitive.target, times, glove, table.targets(holding=primitive.holding),
                         truth, motion.phase(times), motion.onset_s, motion.arrival_s, motion.speed_factor)


__all__ = ["WatchScene", "WatchedMotion", "path_motion"]
