"""Close, lift, hold and judge a grasp from physics alone.

Success: the object rose at least ``min_lift_m`` (5 cm) above where it rested and stayed
there for ``hold_s`` (1 s) of simulated time, with *both* fingers touching it and both finger
joints within their limits (the robot spec's run-time ``finger_limits``) at every check of
the hold. Nothing of the plan enters the
judgement: a too-wide object that wedges the fingers past their limits, an object that slips
out, or one held by a single finger all fail.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from kinesym.errors import InvalidParameterError, UnreachableTarget
from kinesym.perception.camera import backproject, camera_to_world
from kinesym.robots import RobotSpec, get_robot_spec
from kinesym.sim.contacts import finger_contacts, hold_failure
from kinesym.sim.min_jerk import min_jerk
from kinesym.sim.robot import quaternion_from_matrix
from kinesym.sim.world import TABLE_TOP_Z, World
from kinesym.types import RGBDFrame

#: Gap kept between the palm and the top of the grasped object (m).
PALM_CLEARANCE_M = 0.01


@dataclass(frozen=True)
class GraspResult:
    """Outcome of one close–lift–hold.

    Attributes
    ----------
    success : bool
    reason : str
        ``""`` on success, else why it failed (``"no contact"``, ``"one finger"``,
        ``"dropped"``, ``"not lifted"``, ``"finger past limit"``, ``"lift unreachable"``).
    lift_m : float
        Height gained by the object at the end of the hold (m).
    contacts : tuple of bool
        Left and right finger touching the object at the end of the hold.
    finger_q : tuple of float
        Finger joint positions at the end of the hold (m).
    """

    success: bool
    reason: str
    lift_m: float
    contacts: tuple[bool, bool]
    finger_q: tuple[float, float]

    def to_dict(self) -> dict:
        return asdict(self)


def grasp_pose_from_points(points: np.ndarray, *, robot: RobotSpec | str, centroid: np.ndarray | None = None,
                           eye: np.ndarray | None = None, table_z: float = TABLE_TOP_Z, clearance_m: float = 0.015,
                           top_z: float | None = None) -> tuple[np.ndarray, float]:
    """Top-down parallel-gripper pose from two perceived grasp points (and the object's centroid).

    *Direction*: the fingers close along the horizontal projection of ``p2 − p1``. A parallel
    gripper is symmetric under a half turn, so the yaw is wrapped into the half turn centred on
    the robot's ``grasp_yaw_center_rad`` (:meth:`RobotSpec.wrap_grasp_yaw`), where its last wrist
    joint sits mid-range over the table: Baxter's is π, [π/2, 3π/2) (``right_w2``, ±3.059 rad,
    saturates around yaw 0).

    *Position*: without ``centroid``, the contacts' midpoint. With the perceived ``centroid``
    and the camera position ``eye``, the object's centre is estimated instead: one RGB-D view
    sees only the front surface, which lies about half the object's width ``w = |p2 − p1|``
    in front of the centre, so the centroid is moved back by ``w / 2`` along the horizontal
    line of sight and lowered by ``w / 2``. (The planner's narrowest section of a lying
    cylinder is at its rounded ends; a parallel gripper squeezes a straight-sided section
    the same way anywhere, and nearest the centre of mass it holds steadiest.) Measured on
    the demo's placements (640×480): the estimate is within ~1 mm of the true axis across
    the fingers and ~4 mm (max 8 mm) along them, where closing centres the object.

    Finally the grasp point is kept at least ``clearance_m`` above the table and, given the
    object's perceived top ``top_z``, at most ``palm_height_m − PALM_CLEARANCE_M`` below it, so the
    palm stays clear of a tall standing object (the Panda's fingers are short: palm 3.5 cm above
    the grasp point; Baxter's 10 cm never binds on the demo's objects).

    Parameters
    ----------
    points : array, shape (2, 3)
        Grasp points in the world frame (m).
    centroid : array, shape (3,), optional
        Perceived object centroid, world frame (m).
    eye : array, shape (3,), optional
        Camera position, world frame (m); needed with ``centroid``.
    table_z : float
        Table height (m).
    clearance_m : float
    robot : RobotSpec or str
        The robot whose wrist sets the yaw range and whose palm height bounds the depth.
    top_z : float, optional
        Perceived height of the object's top, world frame (m); see :func:`perceived_top_z`.

    Returns
    -------
    position : ndarray, shape (3,)
        Grasp-point target (between the fingertips), world frame.
    yaw : float
        Gripper yaw for :meth:`RobotSpec.top_down_quaternion` (rad).
    """
    pts = np.asarray(points, dtype=float)
    if pts.shape != (2, 3) or not np.all(np.isfinite(pts)):
        raise InvalidParameterError(f"grasp points must be a finite (2, 3) array, got shape {pts.shape}")
    axis = pts[1] - pts[0]
    if np.hypot(axis[0], axis[1]) < 1e-6:
        raise InvalidParameterError("grasp points coincide in the horizontal plane; no finger direction")
    # Fingers close along (sin ψ, −cos ψ): solve for ψ, then wrap by the half-turn symmetry.
    spec = get_robot_spec(robot)
    yaw = spec.wrap_grasp_yaw(float(np.arctan2(axis[0], -axis[1])))
    position = pts.mean(axis=0)
    if centroid is not None:
        if eye is None:
            raise InvalidParameterError("grasp_pose_from_points: centroid needs the camera position eye")
        c = np.asarray(centroid, dtype=float)
        sight = c - np.asarray(eye, dtype=float)
        sight[2] = 0.0
        half_w = 0.5 * float(np.linalg.norm(axis))
        position = c + half_w * sight / max(float(np.linalg.norm(sight)), 1e-9)
        position[2] = c[2] - half_w
    if top_z is not None:
        position[2] = max(position[2], float(top_z) - (spec.palm_height_m - PALM_CLEARANCE_M))
    position[2] = max(position[2], table_z + clearance_m)
    return position, yaw


def perceived_top_z(frame: RGBDFrame, centre: np.ndarray, radius_m: float, *, table_z: float = TABLE_TOP_Z,
                    min_rise_m: float = 0.005) -> float | None:
    """Height of the highest depth point within ``radius_m`` (horizontally) of ``centre``, world frame (m).

    Every valid pixel of the registered depth is lifted to the world (pinhole back-projection
    with ``frame.K`` and ``frame.T_world_camera``); points less than ``min_rise_m`` above the
    table are the table. The highest of the rest is the top of the object standing there. This
    uses the depth image only (what an RGB-D sensor gives), no ground truth.

    Parameters
    ----------
    frame : RGBDFrame
    centre : array, shape (2,) or (3,)
        Estimated object centre, world frame (m); only x and y are used.
    radius_m : float
        Horizontal search radius (m), e.g. half the grasp width plus a margin.

    Returns
    -------
    float or None
        None if no point rises above the table there.
    """
    depth = np.asarray(frame.depth, dtype=float)
    v, u = np.nonzero(np.isfinite(depth) & (depth > 0))
    if u.size == 0:
        return None
    pts = camera_to_world(frame.T_world_camera, backproject(u, v, depth[v, u], frame.K))
    c = np.asarray(centre, dtype=float)
    near = (np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1]) <= radius_m) & (pts[:, 2] > table_z + min_rise_m)
    return float(pts[near, 2].max()) if near.any() else None


def grasp_target(frame: RGBDFrame, points: np.ndarray, centroid: np.ndarray, *,
                 robot: RobotSpec | str, table_z: float = TABLE_TOP_Z) -> tuple[np.ndarray, float]:
    """The top-down grasp pose for perceived grasp points and centroid (world frame) in ``frame``.

    :func:`grasp_pose_from_points` with the camera position from the frame's pose and the object's
    top from its depth (:func:`perceived_top_z` within half the grasp width plus 1.5 cm).

    Returns
    -------
    position : ndarray, shape (3,)
        Grasp-point target, world frame (m).
    yaw : float
        Gripper yaw (rad).
    """
    pts = np.asarray(points, dtype=float)
    eye = np.asarray(frame.T_world_camera, float)[:3, 3]
    position, _ = grasp_pose_from_points(pts, centroid=centroid, eye=eye, table_z=table_z, robot=robot)
    radius = 0.5 * float(np.linalg.norm(pts[1] - pts[0])) + 0.015
    top = perceived_top_z(frame, position, radius, table_z=table_z)
    return grasp_pose_from_points(pts, centroid=centroid, eye=eye, table_z=table_z, robot=robot, top_z=top)


def close_gripper(world: World, *, seconds: float = 0.6) -> None:
    """Drive both fingers towards closed with their force limit for ``seconds``."""
    world.robot.command_gripper(0.0)
    world.settle(seconds)


def lift(world: World, *, height_m: float = 0.10, seconds: float = 1.0, n_waypoints: int = 12) -> None:
    """Raise the grasp point straight up by ``height_m`` keeping the gripper's orientation.

    Raises
    ------
    UnreachableTarget
        If IK cannot follow the vertical line.
    """
    robot = world.robot
    pos, R = robot.grasp_pose()
    orn = quaternion_from_matrix(R)
    q = robot.joint_positions()
    path = [q]
    for s in np.linspace(0.0, 1.0, n_waypoints)[1:]:
        path.append(robot.ik(pos + np.array([0.0, 0.0, height_m * min_jerk(s)]), orn, seed=path[-1], tol_m=2e-3))
    t = np.linspace(0.0, seconds, n_waypoints)
    robot.track(t, np.array(path), world.step, world.dt)


def judge_hold(world: World, body: int, rest_z: float, *, min_lift_m: float = 0.05, hold_s: float = 1.0,
               n_checks: int = 5) -> GraspResult:
    """Hold the current motor targets for ``hold_s`` and judge the grasp at ``n_checks`` instants.

    Parameters
    ----------
    world : World
    body : int
        The object's body id.
    rest_z : float
        The object's centre height before the grasp (m).
    min_lift_m, hold_s : float
    n_checks : int
        Checks spread evenly over the hold (the last at its end).
    """
    robot = world.robot
    steps = max(1, int(round(hold_s / world.dt / n_checks)))
    reason = ""
    rise, contacts, fq = 0.0, (False, False), robot.finger_positions()
    for _ in range(n_checks):
        world.step(steps)
        rise = float(world.object_pose(body)[0][2] - rest_z)
        contacts = finger_contacts(robot, body)
        fq = robot.finger_positions()
        if not reason:
            reason = hold_failure(robot.spec, fq, contacts, height_m=rise, min_height_m=min_lift_m, moved_m=0.01)
    return GraspResult(success=not reason, reason=reason, lift_m=rise, contacts=contacts,
                       finger_q=(float(fq[0]), float(fq[1])))


def grasp_lift_hold(world: World, body: int, *, lift_m: float = 0.10, min_lift_m: float = 0.05,
                    hold_s: float = 1.0) -> GraspResult:
    """Close the gripper where the arm is, lift by ``lift_m``, hold ``hold_s`` and judge.

    The arm must already be at the grasp pose with the fingers open around the object.
    """
    rest_z = float(world.object_pose(body)[0][2])
    close_gripper(world)
    try:
        lift(world, height_m=lift_m)
    except UnreachableTarget:
        fq = world.robot.finger_positions()
        return GraspResult(False, "lift unreachable", 0.0, finger_contacts(world.robot, body),
                           (float(fq[0]), float(fq[1])))
    return judge_hold(world, body, rest_z, min_lift_m=min_lift_m, hold_s=hold_s)

