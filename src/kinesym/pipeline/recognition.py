"""Recognition in the loop (``kinesym demo --recognize``): a known box model's pose → grasp and context.

The default perception takes the object's grasp from its colour mask: the contour's
narrowest antipodal pair (:mod:`kinesym.grasp`) lifted to 3D, and the centroid of the visible
surface. With recognition, the box model (its true size, known) is registered to the scene by
correspondence grouping (:func:`kinesym.perception.recognize`, the paper's §II-A step), and
the 9 object dims are derived from that 6-D pose instead:

* grasp points: the box centre ± the half-width along the body axis the fingers close on — of
  the roughly horizontal axes whose width fits the gripper, the one whose gripper yaw is
  nearest the wrist's mid-range (:attr:`RobotSpec.grasp_yaw_center_rad`);
* centroid: the point of the near face the default measures, i.e. the centre moved by half
  the width towards the camera (horizontally) and up, so that
  :func:`~kinesym.sim.grasp_exec.grasp_pose_from_points` (which undoes exactly that shift)
  places the grasp at the recognised centre.

So the teacher, the ProMP context and the trial's grasp target all use the recognised pose,
through the same code as the default. :func:`perception_errors` measures both perceptions on
the same frame against the simulator's true pose: the yaw error of the closing direction
(modulo the box's symmetry), and for the recognised pose its full rotation error up to the
box's symmetries and its centre error.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import replace
from typing import Any

import numpy as np

from kinesym.errors import NoGraspFound
from kinesym.perception import ObjectModel, locate
from kinesym.perception.camera import camera_to_world
from kinesym.pipeline.perceive import perceive_object
from kinesym.robots import RobotSpec, get_robot_spec
from kinesym.sim.world import ObjectSpec
from kinesym.types import ObjectObservation, RGBDFrame

#: A body axis closer to vertical than this (|z component| of the unit axis) is no closing axis.
MAX_AXIS_TILT = 0.5
MODEL_POINTS = 6000


def box_half_extents(spec: ObjectSpec) -> np.ndarray:
    """Half extents (3,) of a box spec in its body frame (width, depth, length / 2), metres."""
    if spec.shape != "box":
        raise NoGraspFound(f"recognition in the loop needs a box model; the object is a {spec.shape}")
    return 0.5 * np.asarray(spec.size, float)


@functools.lru_cache(maxsize=4)
def box_model(half_extents: tuple[float, float, float], voxel_size: float = 0.005, seed: int = 0) -> ObjectModel:
    """The box as a recognition model: points uniform on its surface, prepared once per size."""
    he = np.asarray(half_extents, float)
    rng = np.random.default_rng(seed)
    area = np.array([he[1] * he[2], he[0] * he[2], he[0] * he[1]])
    face = rng.choice(3, MODEL_POINTS, p=area / area.sum())
    pts = rng.uniform(-1.0, 1.0, (MODEL_POINTS, 3))
    pts[np.arange(MODEL_POINTS), face] = rng.choice([-1.0, 1.0], MODEL_POINTS)
    return ObjectModel.from_points(pts * he, voxel_size=voxel_size)


def box_symmetries(half_extents: np.ndarray, tol: float = 1e-6) -> list[np.ndarray]:
    """The proper rotations mapping the box onto itself: signed permutations with det +1 that
    permute only equal extents (4 for three different edges, 8 for a square section)."""
    he = np.asarray(half_extents, float)
    out = []
    for perm in itertools.permutations(range(3)):
        if not np.allclose(he[list(perm)], he, atol=tol):
            continue
        for signs in itertools.product((1.0, -1.0), repeat=3):
            S = np.zeros((3, 3))
            S[list(perm), range(3)] = signs
            if np.linalg.det(S) > 0:
                out.append(S)
    return out


def rotation_error_deg(R_est: np.ndarray, R_true: np.ndarray, half_extents: np.ndarray) -> float:
    """Smallest rotation angle (deg) between ``R_est`` and ``R_true`` up to the box's symmetries."""
    best = np.inf
    for S in box_symmetries(half_extents):
        c = (np.trace((R_est @ S).T @ R_true) - 1.0) / 2.0
        best = min(best, float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))))
    return best


def closing_axes(R: np.ndarray, half_extents: np.ndarray, max_opening_m: float) -> list[tuple[np.ndarray, float]]:
    """(horizontal unit direction (3,), half width m) of each body axis the fingers can close on."""
    out = []
    for i in range(3):
        axis = R[:, i]
        if abs(axis[2]) < MAX_AXIS_TILT and 2.0 * half_extents[i] <= max_opening_m:
            flat = np.array([axis[0], axis[1], 0.0])
            out.append((flat / np.linalg.norm(flat), float(half_extents[i])))
    return out


def _line_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (deg, 0..90) between the horizontal lines along ``a`` and ``b`` (sign-free)."""
    c = abs(float(a[0] * b[0] + a[1] * b[1])) / max(float(np.hypot(*a[:2]) * np.hypot(*b[:2])), 1e-12)
    return float(np.degrees(np.arccos(np.clip(c, 0.0, 1.0))))


def yaw_error_deg(direction: np.ndarray, R_true: np.ndarray, half_extents: np.ndarray, max_opening_m: float) -> float:
    """Angle (deg) between a closing direction and the nearest closing axis of the true box."""
    axes = closing_axes(R_true, half_extents, max_opening_m)
    return min((_line_angle_deg(direction, a) for a, _ in axes), default=float("nan"))


def state9_from_pose(T_world_box: np.ndarray, half_extents: np.ndarray, T_world_camera: np.ndarray,
                     robot: RobotSpec) -> np.ndarray:
    """The 9 object dims (camera frame) the recognised box implies (module docstring).

    Raises
    ------
    NoGraspFound
        If no roughly horizontal face pair of the box fits the gripper.
    """
    R, centre = T_world_box[:3, :3], T_world_box[:3, 3]
    axes = closing_axes(R, half_extents, robot.max_opening_m)
    if not axes:
        raise NoGraspFound(f"no face pair of the recognised box is horizontal and at most "
                           f"{100 * robot.max_opening_m:.1f} cm apart")

    def off_centre(axis: np.ndarray) -> float:
        yaw = robot.wrap_grasp_yaw(float(np.arctan2(axis[0], -axis[1])))  # as grasp_pose_from_points
        return abs(yaw - robot.grasp_yaw_center_rad)

    axis, half_w = min(axes, key=lambda a: off_centre(a[0]))
    points = np.stack([centre + half_w * axis, centre - half_w * axis])
    if points[0, 1] < points[1, 1]:  # grasp point 1 on the robot's left, as kinesym.pipeline.perceive orders them
        points = points[::-1]
    sight = centre - T_world_camera[:3, 3]
    sight[2] = 0.0
    surface = centre - half_w * sight / max(float(np.linalg.norm(sight)), 1e-9) + np.array([0.0, 0.0, half_w])
    world = np.vstack([surface, points])
    T_cam_world = np.linalg.inv(T_world_camera)
    return (world @ T_cam_world[:3, :3].T + T_cam_world[:3, 3]).ravel()


def perceive_recognized(frame: RGBDFrame, spec: ObjectSpec, *, robot: RobotSpec | str,
                        seed: int = 0) -> tuple[np.ndarray, ObjectObservation]:
    """The default perception, then the box's pose by correspondence grouping → the 9 dims.

    Returns
    -------
    state9 : ndarray, shape (9,)
        From the recognised pose (camera frame).
    obs : ObjectObservation
        The default observation with ``pose`` (model → camera) set and ``extra`` holding
        ``mask_state9`` (the default's 9 dims) and ``fitness``.

    Raises
    ------
    RecognitionError
        The model could not be registered; ObjectNotFound/NoGraspFound from perception.
    """
    robot = get_robot_spec(robot)
    he = box_half_extents(spec)
    mask_state9, obs = perceive_object(frame, spec.color, robot=robot)
    found = locate(frame, spec.color, model=box_model(tuple(he)), plan=False, seed=seed)
    state9 = state9_from_pose(frame.T_world_camera @ found.pose, he, frame.T_world_camera, robot)
    extra = {**obs.extra, "mask_state9": mask_state9, "fitness": found.extra["fitness"]}
    return state9, replace(obs, pose=found.pose, extra=extra)


def perception_errors(obs: ObjectObservation, state9: np.ndarray, spec: ObjectSpec, true_position: np.ndarray,
                      true_rotation: np.ndarray, *, robot: RobotSpec | str) -> dict[str, Any] | None:
    """Orientation (and centre) errors of this trial's perception against the true box pose.

    ``mask_yaw_error_deg``: the default's closing direction (its grasp points) vs the box;
    with a recognised pose also ``recognized_yaw_error_deg`` (the closing direction derived
    from it), ``recognized_rotation_error_deg`` (full 3-D, up to the box's symmetries),
    ``recognized_centre_error_m`` and ``fitness``. None for objects other than boxes.
    """
    if spec.shape != "box":
        return None
    robot = get_robot_spec(robot)
    he = 0.5 * np.asarray(spec.size, float)
    T = obs.T_world_camera
    mask9 = np.asarray(obs.extra.get("mask_state9", state9), float)
    g = camera_to_world(T, mask9[3:].reshape(2, 3))
    out: dict[str, Any] = {"mask_yaw_error_deg": yaw_error_deg(g[1] - g[0], true_rotation, he, robot.max_opening_m)}
    if obs.pose is not None:
        T_box = T @ obs.pose
        g = camera_to_world(T, np.asarray(state9, float)[3:].reshape(2, 3))
        out.update(recognized_yaw_error_deg=yaw_error_deg(g[1] - g[0], true_rotation, he, robot.max_opening_m),
                   recognized_rotation_error_deg=rotation_error_deg(T_box[:3, :3], true_rotation, he),
                   recognized_centre_error_m=float(np.linalg.norm(T_box[:3, 3] - true_position)),
                   fitness=float(obs.extra["fitness"]))
    return out


def recognition_summary(perceptions: list[dict[str, Any] | None]) -> dict[str, Any] | None:
    """Medians and maxima of :func:`perception_errors` over the trials that have them."""
    rows = [p for p in perceptions if p]
    if not rows:
        return None
    out: dict[str, Any] = {"n_trials": len(rows)}
    for key in ("mask_yaw_error_deg", "recognized_yaw_error_deg", "recognized_rotation_error_deg",
                "recognized_centre_error_m"):
        vals = [r[key] for r in rows if key in r and np.isfinite(r[key])]
        if vals:
            out[f"median_{key}"] = float(np.median(vals))
            out[f"max_{key}"] = float(np.max(vals))
    return out
