"""What the skills see: chest-camera frames → object, glove and free-spot estimates (world frame).

Every skill's context is built here from a rendered RGB-D frame and the robot's own joint
state, never from the simulator's ground truth. Objects are found by colour with
:func:`kinesym.perception.object_state.perceive_object` (centroid and two planned grasp points,
the paper's 9 object dims, camera frame); the top-down grasp pose comes from
:func:`kinesym.sim.grasp_exec.grasp_pose_from_points`. The object's *bottom* is the 3rd
percentile of the heights of its back-projected pixels (robust to a few mixed pixels at the
silhouette), which tells how high above its base the gripper will hold it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinesym.errors import InvalidParameterError, KinesymError
from kinesym.perception import locate
from kinesym.perception.camera import camera_to_world, point_cloud
from kinesym.perception.object_state import perceive_hand, perceive_object
from kinesym.robots import RobotSpec
from kinesym.sim.collab_scene import (
    GLOVE_COLOR,
    OBJECT_COLORS,
    Region,
)
from kinesym.sim.grasp_exec import grasp_pose_from_points
from kinesym.sim.world import TABLE_TOP_Z
from kinesym.types import RGBDFrame


@dataclass(frozen=True, eq=False)
class ObjectPercept:
    """One perceived object.

    Attributes
    ----------
    color : str
    state9 : ndarray, shape (9,)
        Centroid and the two ordered grasp points, camera frame (m) — the paper's object dims.
    centroid : ndarray, shape (3,)
        Perceived centroid, world (m).
    grasp_target : ndarray, shape (3,)
        Top-down grasp-point target, world (m).
    yaw : float
        Gripper yaw of the grasp (rad).
    bottom_z : float
        Perceived lowest height of the object, world z (m).
    """

    color: str
    state9: np.ndarray
    centroid: np.ndarray
    grasp_target: np.ndarray
    yaw: float
    bottom_z: float


def check_color(color: str) -> str:
    """``color`` if it is an object colour, else :class:`~kinesym.errors.InvalidParameterError`."""
    if color not in OBJECT_COLORS:
        raise InvalidParameterError(f"unknown object colour {color!r} (colours: {list(OBJECT_COLORS)})")
    return color


def perceive_object_pose(frame: RGBDFrame, color: str, *, robot: RobotSpec,
                         table_z: float | None = TABLE_TOP_Z) -> ObjectPercept:
    """Locate the ``color`` object, plan its grasp for ``robot``'s gripper and estimate its bottom.

    Parameters
    ----------
    frame : RGBDFrame
    color : str
    robot : RobotSpec
        Its gripper's opening and friction bound the planned grasp; its wrist sets the yaw range.
    table_z : float or None
        Keep the grasp point above this table height (``None`` for an object held in the air).

    Raises
    ------
    ObjectNotFound, NoGraspFound, ContourError
        From perception.
    """
    state9, obs = perceive_object(frame, check_color(color), max_width_m=robot.max_opening_m,
                                  friction=robot.planner_friction)
    T = frame.T_world_camera
    centroid = camera_to_world(T, obs.centroid)
    points = camera_to_world(T, obs.grasp_points)
    kwargs = {} if table_z is not None else {"table_z": -np.inf}
    target, yaw = grasp_pose_from_points(points, robot=robot, centroid=centroid, eye=T[:3, 3], **kwargs)
    cloud, _ = point_cloud(frame.depth, frame.K, obs.mask)
    bottom = float(np.percentile(camera_to_world(T, cloud)[:, 2], 3)) if cloud.shape[0] else float(centroid[2])
    return ObjectPercept(color, state9, centroid, target, float(yaw), bottom)


def perceive_glove(frame: RGBDFrame) -> np.ndarray:
    """Perceived centroid (3,) of the partner's glove, world frame (m)."""
    _, obs = perceive_hand(frame, GLOVE_COLOR)
    return camera_to_world(frame.T_world_camera, obs.centroid)


def perceived_centroids(frame: RGBDFrame, colors: tuple[str, ...]) -> dict[str, np.ndarray]:
    """World centroids of the objects of ``colors`` that are visible (others are left out)."""
    out = {}
    for color in colors:
        try:
            out[color] = camera_to_world(frame.T_world_camera, locate(frame, color, plan=False).centroid)
        except KinesymError:
            continue
    return out


def free_spot(region: Region, occupied: list[np.ndarray], *, clearance_m: float = 0.065) -> np.ndarray:
    """A point (x, y) in ``region`` at least ``clearance_m`` from every occupied (x, y).

    Candidates: the centre, then the four inner corners of a 4.5 cm offset, the first free
    one wins; if none is free, the one farthest from its nearest neighbour.
    """
    c = np.asarray(region.centre, float)
    d = 0.045
    candidates = [c] + [c + np.array([sx * d, sy * d]) for sx in (-1, 1) for sy in (-1, 1)]
    occ = [np.asarray(o, float)[:2] for o in occupied]
    if not occ:
        return c
    gaps = [min(float(np.linalg.norm(q - o)) for o in occ) for q in candidates]
    for q, g in zip(candidates, gaps, strict=True):
        if g >= clearance_m:
            return q
    return candidates[int(np.argmax(gaps))]
