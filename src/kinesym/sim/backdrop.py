"""A camera that draws the still part of the scene once and only what moves every frame.

TinyRenderer rasterizes every triangle of every visible shape for each image; in a handover
scene most of them belong to things that never move (floor, table, the robot's pedestal and
torso, the person's body below the moving arm). :class:`BackdropCamera` renders those once
(the *backdrop*: colour and depth buffer, everything else hidden), then every frame renders
only the moving shapes (the still ones hidden) and composites the two with the depth test
the renderer itself applies: a pixel shows the backdrop where the backdrop is nearer. With
no shadows and opaque shapes this is the image a full render gives, pixel for pixel, when
the backdrop was drawn at the still links' present poses (the tests compare them). The backdrop is drawn again whenever a still link has moved (more than
the physics' jitter, :data:`STILL_TOL`); a still link's colour must not change while the
camera is in use.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

from kinesym.sim.camera import ChestCamera
from kinesym.types import RGBDFrame

if TYPE_CHECKING:
    from kinesym.sim.world import World

#: A still link's pose may drift this far from its pose in the backdrop (m, and quaternion
#: components) before the backdrop is drawn again: physics jitters held joints by ~1e-7 m, a
#: thousandth of a pixel at a metre with a 160-pixel-wide image.
STILL_TOL = 1e-5
#: (body, link) of a visual shape; link −1 is the base.
Link = tuple[int, int]


def set_alpha(client: int, items: list, alpha: float | None) -> None:
    """Give each visual shape ``(body, link, rgba)`` of ``items`` its own colour with opacity ``alpha``
    (None: its own ``rgba``'s; 0 hides it from TinyRenderer)."""
    for body, link, rgba in items:
        p.changeVisualShape(body, link, rgbaColor=[*rgba[:3], rgba[3] if alpha is None else alpha],
                            physicsClientId=client)


def links_moving_with(client: int, body: int, joints: list[int] | set[int]) -> set[int]:
    """Link indices of ``body`` that have one of ``joints`` on their chain to the base."""
    parents = {j: p.getJointInfo(body, j, physicsClientId=client)[16]
               for j in range(p.getNumJoints(body, physicsClientId=client))}
    driven, moving = set(joints), set()
    for j in parents:
        k = j
        while k >= 0 and k not in driven:
            k = parents[k]
        if k >= 0:
            moving.add(j)
    return moving


def still_links(client: int, fixed: list[int], driven: dict[int, list[int]]) -> list[Link]:
    """Every link of the bodies ``fixed`` (fixed base, no joint moved) and of the fixed-base bodies in
    ``driven`` (body → the joints that move) except those moving with the driven joints."""
    out: list[Link] = [(b, -1) for b in fixed] + [(b, -1) for b in driven]
    for body in fixed:
        out += [(body, j) for j in range(p.getNumJoints(body, physicsClientId=client))]
    for body, joints in driven.items():
        moving = links_moving_with(client, body, joints)
        out += [(body, j) for j in range(p.getNumJoints(body, physicsClientId=client)) if j not in moving]
    return out


class BackdropCamera:
    """A :class:`~kinesym.sim.camera.ChestCamera` whose still links are drawn once (module docstring).

    Parameters
    ----------
    camera : ChestCamera
    client : int
        The PyBullet client of the scene.
    still : list of (body, link)
        Links that do not move between frames. Their visible shapes form the backdrop; every
        other visible shape of the world (including bodies added later) is drawn each frame.

    Attributes
    ----------
    backdrops : int
        Backdrops drawn so far (for profiles and tests).
    """

    def __init__(self, camera: ChestCamera, client: int, still: list[Link]) -> None:
        self.camera, self.client = camera, client
        shapes = {(b, v[1]): v[7] for b in {b for b, _ in still}
                  for v in p.getVisualShapeData(b, physicsClientId=client)}
        self._still = [(b, link, shapes[(b, link)]) for b, link in still
                       if (b, link) in shapes and shapes[(b, link)][3] > 0]
        self._poses: np.ndarray | None = None
        self._rgba: np.ndarray | None = None
        self._depth: np.ndarray | None = None
        self.backdrops = 0

    def __getattr__(self, name: str):  # width, height, K, T_world_camera, _view, ... of the camera
        if name == "camera":
            raise AttributeError(name)
        return getattr(self.camera, name)

    def forget(self) -> None:
        """Draw the backdrop anew at the next frame (a new episode: no image depends on an earlier one)."""
        self._poses = None

    def _still_poses(self) -> np.ndarray:
        c, values = self.client, []
        for body, link, _ in self._still:
            if link < 0:
                pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=c)
            else:
                pos, orn = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=c)[4:6]
            values += [*pos, *orn]
        return np.asarray(values, dtype=np.float64)

    def _moving(self) -> list:
        """Visible shapes of every body that are not still (drawn each frame)."""
        c, still = self.client, {(b, link) for b, link, _ in self._still}
        out = []
        for i in range(p.getNumBodies(physicsClientId=c)):
            body = p.getBodyUniqueId(i, physicsClientId=c)
            out += [(body, v[1], v[7]) for v in p.getVisualShapeData(body, physicsClientId=c)
                    if (body, v[1]) not in still and v[7][3] > 0]
        return out

    def _raw(self) -> tuple[np.ndarray, np.ndarray]:
        cam = self.camera
        _, _, rgba, depth_buf, _ = p.getCameraImage(cam.width, cam.height, viewMatrix=cam._view,
                                                    projectionMatrix=cam._proj, renderer=p.ER_TINY_RENDERER,
                                                    flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=self.client)
        return (np.asarray(rgba, dtype=np.uint8).reshape(cam.height, cam.width, 4),
                np.asarray(depth_buf, dtype=np.float64).reshape(cam.height, cam.width))

    def _refresh(self) -> None:
        moving = self._moving()
        set_alpha(self.client, moving, 0.0)
        try:
            self._rgba, self._depth = self._raw()
        finally:
            set_alpha(self.client, moving, None)
        self.backdrops += 1

    def render(self, client: int, *, segmentation: bool = False) -> RGBDFrame | tuple[RGBDFrame, np.ndarray]:
        """:meth:`ChestCamera.render`: the moving shapes drawn over the backdrop (depth-tested)."""
        if segmentation or client != self.client:
            return self.camera.render(client, segmentation=segmentation)
        poses = self._still_poses()
        if self._poses is None or np.max(np.abs(poses - self._poses), initial=0.0) > STILL_TOL:
            self._refresh()
            self._poses = poses
        set_alpha(self.client, self._still, 0.0)
        try:
            rgba, depth = self._raw()
        finally:
            set_alpha(self.client, self._still, None)
        back = self._depth < depth
        rgba = np.where(back[..., None], self._rgba, rgba)
        return self.camera.frame_from_buffers(rgba, np.where(back, self._depth, depth))


def cull_unseen_links(world: World, camera: ChestCamera, *, hide: list[int]) -> list[int]:
    """Stop rendering robot links the chest camera can never see (TinyRenderer draws every triangle).

    A link is culled if it does not move with the arm (no arm joint on its chain to the base,
    :meth:`~kinesym.sim.robot.Robot.arm_links`) and no pixel of it shows in a segmentation render with the arm and the ``hide`` bodies made
    invisible, i.e. it is outside the view or behind static things. Made invisible (alpha 0)
    only if a full render is pixel-identical afterwards; returns the culled link indices.
    """
    c, robot = world.client, world.robot.body
    shapes = p.getVisualShapeData(robot, physicsClientId=c)
    moving = world.robot.arm_links()
    hidden_bodies = [(b, v[1], v[7]) for b in hide for v in p.getVisualShapeData(b, physicsClientId=c)]
    hidden_bodies += [(robot, v[1], v[7]) for v in shapes if v[1] in moving]

    before = camera.render(c).rgb
    set_alpha(c, hidden_bodies, 0.0)
    _, _, _, _, seg = p.getCameraImage(camera.width, camera.height, viewMatrix=camera._view,
                                       projectionMatrix=camera._proj, renderer=p.ER_TINY_RENDERER,
                                       flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX, physicsClientId=c)
    set_alpha(c, hidden_bodies, None)
    seg = np.asarray(seg, dtype=np.int64).reshape(camera.height, camera.width)
    seen = set(((seg[(seg >= 0) & ((seg & 0xFFFFFF) == robot)] >> 24) - 1).tolist())
    cull = [(robot, v[1], v[7]) for v in shapes if v[1] not in moving and v[1] not in seen and v[1] >= 0]
    set_alpha(c, cull, 0.0)
    if not np.array_equal(camera.render(c).rgb, before):
        set_alpha(c, cull, None)
        return []
    return sorted({link for _, link, _ in cull})


@contextmanager
def culled_links_drawn(client: int, body: int, links: list[int]) -> Iterator[None]:
    """Draw the culled ``links`` of ``body`` (opaque, their own colour) while the block runs: a view
    for people (:mod:`kinesym.sim.third_person`) shows the whole robot, the robot's camera does not
    need to."""
    if not links:
        yield
        return
    wanted = set(links)
    shapes = [(body, v[1], v[7]) for v in p.getVisualShapeData(body, physicsClientId=client) if v[1] in wanted]
    set_alpha(client, shapes, 1.0)
    try:
        yield
    finally:
        set_alpha(client, shapes, 0.0)


__all__ = ["BackdropCamera", "cull_unseen_links", "culled_links_drawn", "links_moving_with", "still_links"]
